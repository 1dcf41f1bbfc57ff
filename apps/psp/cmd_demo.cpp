// psp demo: the README's main job. The shipped networks on the committed recording of a child
// (samples/demo_child.npz: a Bandai-2 test walk on a 5.4-year-old girl, 114 cm, with realistic
// sensor noise, synthesized by the project), every method, metrics against the ground truth; the
// PSP result as BVH and a preview image. Needs nothing outside the repository.
#include <fmt/format.h>

#include <filesystem>
#include <memory>

#include "apps/psp/commands.h"
#include "core/error.h"
#include "eval/track_eval.h"
#include "io/bvh.h"
#include "io/data_dir.h"
#include "io/imu_recording.h"
#include "io/smpl_npz.h"
#include "pipeline/offline.h"
#include "render/stick_render.h"

namespace psp::apps {

namespace fs = std::filesystem;

namespace {

struct DemoArgs {
  std::string recording, out = "out", models;
};

void run_demo(const DemoArgs& a) {
  const std::string path =
      a.recording.empty() ? io::repo_file("samples/demo_child.npz") : a.recording;
  const io::ImuRecording rec = io::read_imu_recording(path);
  const auto [spec, body] = body::choose_body({}, io::recorded_wearer(rec));
  const std::string models = io::resolve_model_dir(a.models);
  fs::create_directories(a.out);
  std::printf("%s: %zu frames (%.1f s) of a %s\n\n", path.c_str(), rec.frames.size(),
              double(rec.frames.size()) / rec.fps, body.describe.c_str());
  std::printf(
      "| method | SIP err (deg) | angular err (deg) | joint err (cm) | jitter (km/s^3) | "
      "translation (cm/m) | median us/frame |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const char* name : {"pip", "pnp", "pnp+r", "psp"}) {
    pipeline::TrackerParams p;
    p.method = pipeline::parse_method(name);
    const pipeline::TrackerModel model(models, body, p);
    const pipeline::TrackResult r = pipeline::track_recording(model, rec, false);
    const eval::RecordingScore sc = eval::score_recording(r.motion, rec);
    std::printf("| %s | %.2f | %.2f | %.2f | %.3f | %.1f | %.0f |\n", name,
                sc.pose ? sc.pose->sip_deg : 0.0, sc.pose ? sc.pose->angle_deg : 0.0,
                sc.pose ? sc.pose->joint_cm : 0.0, sc.pose ? sc.pose->jitter_kms3 : 0.0,
                sc.translation ? sc.translation->per_metre * 100 : 0.0, r.median_us);
    std::string file =
        std::string("demo_") + (p.method == pipeline::Method::pnp_r ? "pnp_r" : name) + ".npz";
    io::write_smpl_npz((fs::path(a.out) / file).string(), r.motion, body, spec,
                       pipeline::result_extras(r));
    if (p.method == pipeline::Method::psp) {
      io::write_bvh_file((fs::path(a.out) / "demo_psp.bvh").string(), r.motion);
      render::render_stick_png(r.motion, (fs::path(a.out) / "demo_psp.png").string());
    }
  }
  if (!rec.gt_pose.empty()) {  // the ground truth too, for psp view --gt
    body::Motion gt;
    gt.fps = rec.fps;
    gt.shape = body.shape;
    gt.resize(int(rec.gt_pose.size()));
    for (int t = 0; t < gt.n_frames(); ++t) {
      std::copy(rec.gt_pose[size_t(t)].begin(), rec.gt_pose[size_t(t)].end(), gt.frame(t));
      gt.root_w[size_t(t)] = rec.gt_trans.empty() ? Vec3::Zero() : rec.gt_trans[size_t(t)];
    }
    io::write_smpl_npz((fs::path(a.out) / "demo_gt.npz").string(), gt, body, spec);
  }
  std::printf(
      "\nwrote %s/demo_psp.bvh and %s/demo_psp.png (PSP on the child's own body), "
      "demo_{pip,pnp,pnp_r,psp,gt}.npz\n"
      "see them: ./build/bin/psp view %s/demo_gt.npz %s/demo_pnp.npz %s/demo_psp.npz --gt "
      "%s/demo_gt.npz\n",
      a.out.c_str(), a.out.c_str(), a.out.c_str(), a.out.c_str(), a.out.c_str(), a.out.c_str());
}

}  // namespace

void add_demo(CLI::App& app) {
  auto a = std::make_shared<DemoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "demo", "the shipped tracker on the committed child recording, every method, metrics");
  cmd->add_option("--recording", a->recording,
                  "another recording with ground truth (docs/recording.md)");
  cmd->add_option("--out", a->out, "output folder")->capture_default_str();
  cmd->add_option("--models", a->models, "network folder (default: the shipped models/)");
  cmd->callback([a] { run_demo(*a); });
}

}  // namespace psp::apps
