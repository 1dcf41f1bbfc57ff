// psp physics-track: the physics optimizer fed a clip's true pose, joint velocities and foot
// contacts on bodies of several heights, with the body's own (shape-aware) model and with the
// template model: translation error, foot penetration, stance-foot slip, speed.
#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <memory>

#include "apps/psp/commands.h"
#include "body/kinematics.h"
#include "core/error.h"
#include "eval/physics_track.h"
#include "retarget/motion_file.h"
#include "synth/contact_translation.h"

namespace psp::apps {

namespace {

struct TrackArgs {
  std::string motion;
  std::vector<double> heights = {110, 177};
  bool tpose_first = false;
};

void run_track(const TrackArgs& a) {
  retarget::MotionLoadParams lp;
  if (a.tpose_first) retarget::use_tpose_first_frame(lp);
  const body::Motion src = retarget::load_motion(a.motion, lp);
  const body::BodyTables& t = body::embedded_tables();
  const physics::PhysicsModel tmpl(t.template_body.shape, t.template_segments);
  std::printf(
      "| body | model | duration (s) | travelled (m) | translation error at end (cm) | max (cm) | "
      "penetration (cm) | stance slip (cm) | QP failures | us/frame "
      "|\n|---|---|---|---|---|---|---|---|---|---|\n");
  for (double h_cm : a.heights) {
    const double h = h_cm / 100;
    const body::BodyShape shape = body::scale_to_height(t.template_body.shape, h);
    synth::ContactTranslation ct;
    const body::Motion gt = synth::replay_on_body(src, shape, {}, &ct);
    const physics::PhysicsModel own(shape, body::template_segments_at(h));
    for (const physics::PhysicsModel* m : {&own, &tmpl}) {
      if (m == &tmpl && std::abs(h - t.template_body.shape.height) < 0.01) continue;
      const eval::TrackStats st = eval::track_ground_truth(*m, gt, ct);
      std::printf("| %.0f cm | %s | %.1f | %.2f | %.2f | %.2f | %.2f | %.2f | %ld | %.0f |\n", h_cm,
                  m == &own ? "shape-aware" : "template", gt.duration(), st.travelled,
                  100 * st.end_error, 100 * st.max_error, 100 * st.penetration, 100 * st.slip,
                  st.qp_failures, st.us_per_frame);
    }
  }
}

}  // namespace

void add_physics_track(CLI::App& app) {
  auto a = std::make_shared<TrackArgs>();
  CLI::App* cmd = app.add_subcommand(
      "physics-track", "run the physics optimizer on a clip's ground truth on several bodies");
  cmd->add_option("MOTION", a->motion, "motion file")->required()->check(CLI::ExistingFile);
  cmd->add_option("--heights", a->heights, "statures in cm (template scaled)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_flag("--tpose-first", a->tpose_first, "frame 0 is a T-pose (CMU iClone)");
  cmd->callback([a] { run_track(*a); });
}

}  // namespace psp::apps
