// psp make-recording SYNTH.npz OUT.npz|.csv: one `psp synth` sequence as a calibrated IMU
// recording (docs/recording.md) with its ground truth and wearer, e.g. the committed demo.
#include <fmt/format.h>

#include <filesystem>
#include <memory>

#include "apps/psp/commands.h"
#include "core/error.h"
#include "core/text_reader.h"
#include "eval/track_eval.h"
#include "io/imu_recording.h"
#include "io/output_path.h"
#include "nn/pose_features.h"
#include "synth/synth_clip.h"

namespace psp::apps {

namespace fs = std::filesystem;

namespace {

struct MakeRecordingArgs {
  std::string synth, out;
  double start = 0, seconds = 0;
};

void run_make_recording(const MakeRecordingArgs& a) {
  io::check_output(a.out, {a.synth}, "OUT", {".npz", ".csv"});
  const synth::SynthClip c = synth::load_synth_clip(a.synth);
  io::ImuRecording r;
  r.fps = c.fps;
  r.height_m = c.tgt_height;
  // the wearer's age and sex from the synth manifest (realistic mode), when it is there
  const fs::path split = fs::path(a.synth).parent_path(), root = split.parent_path();
  if (fs::exists(root / "manifest.json")) {
    const auto bodies = eval::manifest_bodies(root.string());
    const auto it = bodies.find((split.filename() / fs::path(a.synth).filename()).string());
    if (it != bodies.end() && it->second.age >= 0) {
      r.age = it->second.age;
      r.sex = it->second.sex;
    }
  }
  const int first = int(a.start * c.fps),
            count = a.seconds > 0 ? int(a.seconds * c.fps) : c.frames - first;
  if (first < 0 || first >= c.frames || count < 1)
    throw Error("--start / --seconds: outside the sequence's " + std::to_string(c.frames) +
                " frames");
  for (int t = first; t < std::min(c.frames, first + count); ++t) {
    r.frames.push_back(c.tgt_imu[size_t(t)]);
    r.gt_pose.push_back(c.R_local[size_t(t)]);
    r.gt_trans.push_back(c.tgt_trans[size_t(t)]);
  }
  if (to_lower(fs::path(a.out).extension().string()) == ".csv")
    io::write_imu_recording_csv(a.out, r);
  else
    io::write_imu_recording_npz(a.out, r);
  std::printf("wrote %s: %zu frames, wearer %.0f cm%s\n", a.out.c_str(), r.frames.size(),
              r.height_m * 100,
              r.age >= 0 ? fmt::format(", {:.1f} y, {}", r.age, r.sex).c_str() : "");
}

}  // namespace

void add_make_recording(CLI::App& app) {
  auto a = std::make_shared<MakeRecordingArgs>();
  CLI::App* cmd = app.add_subcommand(
      "make-recording", "turn a psp synth sequence into an IMU recording with ground truth");
  cmd->add_option("synth", a->synth, "a psp synth .npz")->required();
  cmd->add_option("out", a->out, "recording to write (.npz, or .csv without ground truth)")
      ->required();
  cmd->add_option("--start", a->start, "first second to keep")->capture_default_str();
  cmd->add_option("--seconds", a->seconds, "seconds to keep (0 = to the end)")
      ->capture_default_str();
  cmd->callback([a] { run_make_recording(*a); });
}

}  // namespace psp::apps
