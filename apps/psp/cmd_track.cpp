// psp track RECORDING --height CM [--age Y --sex S] [--method M] --out FILE.bvh|.npz: the tracker
// on a calibrated IMU recording (docs/recording.md); BVH at the body's size or SMPL-convention npz,
// a preview PNG, a latency summary on stderr, and metrics when the recording has ground truth.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>

#include "apps/psp/commands.h"
#include "apps/psp/height_option.h"
#include "body/joint_angles.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/text_reader.h"
#include "eval/pose_metrics.h"
#include "eval/track_eval.h"
#include "eval/translation_metrics.h"
#include "io/analysis_csv.h"
#include "io/bvh.h"
#include "io/data_dir.h"
#include "io/imu_recording.h"
#include "io/npz.h"
#include "io/output_path.h"
#include "io/smpl_npz.h"
#include "pipeline/calibration.h"
#include "pipeline/offline.h"
#include "pipeline/shape_estimate.h"
#include "pipeline/tracker.h"
#include "render/plot.h"
#include "render/stick_render.h"

namespace psp::apps {

namespace fs = std::filesystem;

namespace {

struct TrackArgs {
  std::string recording, out, preview, models, method = "psp", body_file, calibration,
                                               out_unit = "cm", start = "auto", csv, plot;
  HeightOption height;
  double age = -1;
  std::string sex = "m";
  bool no_physics = false, no_mirror = false, quiet = false, tpose_start = false;
};

// --csv / --plot: joint positions and clinical angles (body/joint_angles.h) as a table and a plot
void write_analysis(const TrackArgs& a, const pipeline::TrackResult& r,
                    const body::MotionAnalysis& an) {
  if (!a.csv.empty()) {
    io::write_analysis_csv(a.csv, an, r.contact, r.motion.fps);
    std::printf("wrote %s (%zu frames: pelvis, hip and knee flexion, contacts, joint positions)\n",
                a.csv.c_str(), an.joints_w.size());
  }
  if (a.plot.empty()) return;
  std::vector<render::Series> s(6);
  const char* names[6] = {"hip L", "hip R", "knee L", "knee R", "contact L", "contact R"};
  const double colour[6][3] = {{0.1, 0.3, 0.9}, {0.9, 0.3, 0.1}, {0.2, 0.6, 1.0},
                               {1.0, 0.6, 0.2}, {0.1, 0.3, 0.9}, {0.9, 0.3, 0.1}};
  for (int k = 0; k < 6; ++k) {
    s[size_t(k)].label = names[k];
    s[size_t(k)].r = colour[k][0], s[size_t(k)].g = colour[k][1], s[size_t(k)].b = colour[k][2];
  }
  for (size_t t = 0; t < an.joints_w.size(); ++t) {
    const double time = double(t) / r.motion.fps;
    for (int k = 0; k < 6; ++k) s[size_t(k)].x.push_back(time);
    for (int side = 0; side < 2; ++side) {
      s[size_t(side)].y.push_back(an.hip_flexion_deg[t][size_t(side)]);
      s[size_t(2 + side)].y.push_back(an.knee_flexion_deg[t][size_t(side)]);
      // contacts as bars below the angles: -6 / -12 deg when the foot is down
      const bool down = t < r.contact.size() && r.contact[t][size_t(side)] >= 0.5;
      s[size_t(4 + side)].y.push_back(down ? -6.0 - 6 * side : std::nan(""));
    }
  }
  render::PlotParams pp;
  pp.title = "joint angles and foot contacts (bars: foot down)";
  pp.x_label = "time (s)", pp.y_label = "flexion (deg)";
  render::plot_png(s, a.plot, pp);
  std::printf("wrote %s\n", a.plot.c_str());
}

// --height auto (or no body at all): the stature the recording itself shows, read whole before
// tracking (offline, the whole recording is the best evidence; docs/shape.md)
body::BodySpec estimated_wearer(const TrackArgs& a, const io::ImuRecording& rec, char sex) {
  const pipeline::ShapeModel m =
      pipeline::load_shape_model(io::resolve_model_dir(a.models), rec.fps);
  const pipeline::ShapeEstimate e = pipeline::estimate_stature(m, rec.frames);
  std::fprintf(stderr,
               "psp track: stature from the sensors %.1f cm +- %.1f cm (%.0f s moving): %s\n",
               e.height_m * 100, e.sigma_m * 100, e.moving_seconds, e.message);
  body::BodySpec spec;
  spec.height_m = e.height_m;
  spec.sex = sex;
  return spec;
}

void run_track(const TrackArgs& a) {
  // before any work: a bad --out must not cost a tracking run, and no output replaces an input
  const std::vector<std::string> inputs = {a.recording, a.calibration, a.body_file};
  io::check_output(a.out, inputs, "--out", {".bvh", ".npz"});
  const std::string preview_path =
      a.preview.empty() ? fs::path(a.out).replace_extension(".png").string() : a.preview;
  io::check_output(preview_path, inputs, "--preview", {".png"});
  if (!a.csv.empty()) io::check_output(a.csv, inputs, "--csv", {".csv"});
  if (!a.plot.empty()) io::check_output(a.plot, inputs, "--plot", {".png"});
  io::BvhWriteParams bvh_unit;
  bvh_unit.unit = io::parse_length_unit(a.out_unit);
  if (bvh_unit.unit == io::LengthUnit::kAuto) throw Error("--out-unit must be m, cm, mm or in");
  io::ImuRecording rec = pipeline::read_calibrated_recording(a.recording, a.calibration);
  const char sex = a.sex.empty() ? 'm' : a.sex[0];
  std::optional<body::BodySpec> wearer = io::recorded_wearer(rec);
  if (a.height.automatic || (a.body_file.empty() && a.height.cm <= 0 && !wearer))
    wearer = estimated_wearer(a, rec, sex);
  const auto [spec, body] = body::choose_body(
      {a.body_file, a.height.automatic ? 0 : a.height.cm / 100, a.age, sex}, wearer);
  pipeline::TrackerParams p;
  p.method = pipeline::parse_method(a.method);
  p.physics = !a.no_physics;
  if (a.no_mirror) p.mirror_average = false;
  const pipeline::TrackerModel model(io::resolve_model_dir(a.models), body, p);
  const pipeline::StartPose start =
      a.tpose_start ? pipeline::StartPose::tpose : pipeline::parse_start_pose(a.start);
  const pipeline::TrackResult r = pipeline::track_recording(model, rec, true, start);
  const std::string ext = to_lower(fs::path(a.out).extension().string());
  const bool analysis = ext == ".npz" || !a.csv.empty() || !a.plot.empty();
  const body::MotionAnalysis an =
      analysis ? body::analyse_motion(r.motion) : body::MotionAnalysis{};
  if (ext == ".bvh")
    io::write_bvh_file(a.out, r.motion, bvh_unit);
  else if (ext == ".npz")
    io::write_smpl_npz(a.out, r.motion, body, spec, pipeline::result_extras(r, an));
  else
    throw Error("--out " + a.out + ": .bvh or .npz expected");
  const std::string& preview = preview_path;
  render::render_stick_png(r.motion, preview);
  if (!a.csv.empty() || !a.plot.empty()) write_analysis(a, r, an);
  std::fprintf(
      stderr,
      "psp track: %s on %s, %d frames; per frame median %.0f us, p99 %.0f us (1 thread); "
      "%ld frames with missing samples (held; a sensor gone > 0.5 s rides with the pelvis), %ld "
      "physics fallbacks\n",
      pipeline::method_name(p.method), body.describe.c_str(), r.motion.n_frames(), r.median_us,
      r.p99_us, r.nonfinite, r.physics_fallbacks);
  std::printf("wrote %s and %s\n", a.out.c_str(), preview.c_str());
  const eval::RecordingScore sc = eval::score_recording(r.motion, rec);
  if (sc.pose) {
    std::printf(
        "against the ground truth: SIP error %.2f deg, angular error %.2f deg, joint error %.2f "
        "cm, jitter %.3f km/s^3",
        sc.pose->sip_deg, sc.pose->angle_deg, sc.pose->joint_cm, sc.pose->jitter_kms3);
    if (sc.translation)
      std::printf(", translation %.1f cm per m travelled (%.1f m)", sc.translation->per_metre * 100,
                  sc.translation->travelled_m);
    std::printf("\n");
  }
}

}  // namespace

void add_track(CLI::App& app) {
  auto a = std::make_shared<TrackArgs>();
  CLI::App* cmd = app.add_subcommand(
      "track", "track a calibrated IMU recording (docs/recording.md) on a body of any size");
  cmd->add_option("recording", a->recording, "recording (.npz or .csv)")->required();
  add_height_option(*cmd, a->height,
                    "stature in cm, or auto: estimated from the sensors (default: the recording's "
                    "wearer, else auto)");
  cmd->add_option("--age", a->age,
                  "age in years: the MPFB2 body of that age (realistic), else the template scaled "
                  "(paper Eq. 1)");
  cmd->add_option("--sex", a->sex, "m or f (with --age)")->check(CLI::IsMember({"m", "f"}));
  cmd->add_option("--calibration", a->calibration, "a psp calibrate file, for a raw recording");
  cmd->add_option("--body", a->body_file,
                  "a body file written by psp body --json (instead of --height/--age)");
  cmd->add_option("--method", a->method, "pip, pnp, pnp+r or psp")->capture_default_str();
  cmd->add_flag("--no-physics", a->no_physics,
                "the estimator's pose and integrated root velocity, no physics optimizer");
  cmd->add_flag("--no-mirror-average", a->no_mirror,
                "psp: skip the mirrored network pass (half the network time, 2-6 % more joint "
                "error on val; docs/tracker.md)");
  cmd->add_option("--start", a->start,
                  "the pose tracking starts from: auto (the ground truth's first frame, else "
                  "standing), gt, tpose, npose (arms down), standing (as the first frame's "
                  "sensors show it)")
      ->capture_default_str();
  cmd->add_flag("--tpose-start", a->tpose_start, "the same as --start tpose");
  cmd->add_option("--models", a->models, "network folder (default: the shipped models/)");
  cmd->add_option("--out", a->out,
                  "output: .bvh (24-joint skeleton at the body's size) or .npz (SMPL convention)")
      ->required();
  cmd->add_option("--preview", a->preview, "preview PNG (default: OUT with .png)");
  cmd->add_option("--csv", a->csv,
                  "also write the analysis table: pelvis height and heading, hip and knee "
                  "flexion, foot contacts and joint positions per frame (.csv)");
  cmd->add_option("--plot", a->plot, "also plot hip and knee flexion and foot contacts (.png)");
  cmd->add_option("--out-unit", a->out_unit, "length unit of a BVH output: m (Blender), cm, mm, in")
      ->capture_default_str();
  cmd->callback([a] { run_track(*a); });
}

}  // namespace psp::apps
