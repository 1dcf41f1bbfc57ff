// psp shape RECORDING [--seconds S] [--json F]: the wearer's stature from the six sensors alone
// (issue 18, docs/shape.md), with its uncertainty, and the body it implies as a body file that
// `psp track --body` / `psp live --body` read.
#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "apps/psp/commands.h"
#include "body/user_body.h"
#include "core/error.h"
#include "core/text_reader.h"
#include "io/data_dir.h"
#include "io/imu_recording.h"
#include "io/output_path.h"
#include "pipeline/calibration.h"
#include "pipeline/shape_estimate.h"

namespace psp::apps {

namespace {

struct ShapeArgs {
  std::string recording, calibration, json, models;
  double seconds = 0;
  pipeline::ShapeParams params;
};

void run_shape(const ShapeArgs& a) {
  if (!a.json.empty()) io::check_output(a.json, {a.recording, a.calibration}, "--json", {".json"});
  io::ImuRecording rec = pipeline::read_calibrated_recording(a.recording, a.calibration);
  if (a.seconds > 0 && rec.frames.size() > size_t(a.seconds * rec.fps))
    rec.frames.resize(size_t(a.seconds * rec.fps));
  const pipeline::ShapeModel model =
      pipeline::load_shape_model(io::resolve_model_dir(a.models), rec.fps);
  const pipeline::ShapeEstimate e = pipeline::estimate_stature(model, rec.frames, a.params);
  const body::UserBody body = body::make_body({e.height_m, -1, 'm'});
  std::printf("stature %.1f cm +- %.1f cm (1 sigma) from %.1f s, %.1f s of it moving: %s\n",
              e.height_m * 100, e.sigma_m * 100, e.seconds, e.moving_seconds, e.message);
  if (rec.height_m > 0)
    std::printf("the recording names the wearer's stature: %.1f cm (error %+.1f cm)\n",
                rec.height_m * 100, (e.height_m - rec.height_m) * 100);
  if (a.json.empty()) return;
  const nlohmann::json estimate = {{"height_m", e.height_m},   {"sigma_m", e.sigma_m},
                                   {"seconds", e.seconds},     {"moving_seconds", e.moving_seconds},
                                   {"features", e.features},   {"informative", e.informative},
                                   {"confident", e.confident}, {"message", e.message},
                                   {"recording", a.recording}};
  nlohmann::json j =
      body::body_file_json(body.shape, body.segments, "psp shape " + a.recording, estimate);
  j["estimate"] = estimate;
  j["b"] = body.b;
  write_text_file(a.json, j.dump(2) + "\n");
  std::printf("wrote %s (the body: %s; psp track --body reads it)\n", a.json.c_str(),
              body.describe.c_str());
}

}  // namespace

void add_shape(CLI::App& app) {
  auto a = std::make_shared<ShapeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "shape", "estimate the wearer's stature from the sensors alone (docs/shape.md)");
  cmd->add_option("recording", a->recording, "recording (.npz or .csv)")->required();
  cmd->add_option("--calibration", a->calibration, "a psp calibrate file, for a raw recording");
  cmd->add_option("--seconds", a->seconds, "use only the first S seconds (0 = all)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--json", a->json,
                  "write the estimate and the body it implies (a body file for psp track --body)");
  cmd->add_option("--models", a->models, "network folder (default: the shipped models/)");
  cmd->callback([a] { run_shape(*a); });
}

}  // namespace psp::apps
