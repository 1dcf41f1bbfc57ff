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
#include "io/motion_file.h"
#include "physics/optimizer.h"
#include "synth/contact_translation.h"

namespace psp::apps {

namespace {

struct TrackArgs {
  std::string motion;
  std::vector<double> heights = {110, 177};
  bool tpose_first = false;
};

struct TrackStats {
  double end_error = 0, max_error = 0, penetration = 0, slip = 0, us_per_frame = 0;
  long qp_failures = 0;
  double travelled = 0;
};

// runs the optimizer with `model` on the ground truth `gt` (a motion on its own body)
TrackStats track(const physics::PhysicsModel& model, const body::Motion& gt, const synth::ContactTranslation& ct) {
  const auto fk = body::forward_kinematics(gt);
  const auto vel = body::joint_velocities(fk, gt.fps);
  physics::OptimizerParams p;
  physics::OptimizerState s(model);
  physics::optimizer_reset(model, s, gt.frame(0), gt.root_w[0]);
  TrackStats st;
  std::array<Vec3, 2> anchor{};
  std::array<bool, 2> was{};
  physics::FrameOutput out;
  body::FkFrame pf;
  const auto t0 = std::chrono::steady_clock::now();
  const Vec3 offset0 = Vec3(s.qpos[0], s.qpos[1], s.qpos[2]) - gt.root_w[0];
  for (int t = 0; t < gt.n_frames(); ++t) {
    physics::FrameInput in;
    in.R_local_ref = gt.frame(t);
    in.v_ref = &vel[size_t(t)];
    in.contact[0] = ct.contact[size_t(t)][0] || ct.contact[size_t(t)][1];
    in.contact[1] = ct.contact[size_t(t)][2] || ct.contact[size_t(t)][3];
    physics::optimizer_step(model, p, s, in, out);
    const Vec3 e = out.root_w - offset0 - gt.root_w[size_t(t)];
    st.max_error = std::max(st.max_error, Vec3(e.x(), 0, e.z()).norm());
    st.end_error = Vec3(e.x(), 0, e.z()).norm();
    body::forward_kinematics(model.shape(), out.R_local.data(), out.root_w, pf);
    const auto pts = body::foot_points_w(model.shape(), pf);
    for (const Vec3& q : pts) st.penetration = std::max(st.penetration, -q.y());
    for (int side = 0; side < 2; ++side) {
      const Vec3 foot = pf.p_wj[side ? body::kRFoot : body::kLFoot];
      if (in.contact[side] > 0.5 && out.foot_contact[size_t(side)]) {
        if (!was[size_t(side)]) anchor[size_t(side)] = foot;
        st.slip = std::max(st.slip, Vec3(foot - anchor[size_t(side)]).cwiseProduct(Vec3(1, 0, 1)).norm());
        was[size_t(side)] = true;
      } else {
        was[size_t(side)] = false;
      }
    }
  }
  st.us_per_frame = 1e6 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / gt.n_frames();
  st.qp_failures = s.qp_failures;
  st.travelled = Vec3(gt.root_w.back() - gt.root_w.front()).cwiseProduct(Vec3(1, 0, 1)).norm();
  return st;
}

void run_track(const TrackArgs& a) {
  io::MotionLoadParams lp;
  if (a.tpose_first) {
    lp.retarget.rest_frame = 0;
    lp.skip_frames = 1;
  }
  const body::Motion src = io::load_motion(a.motion, lp);
  const body::BodyTables& t = body::embedded_tables();
  const physics::PhysicsModel tmpl(t.template_body.shape, t.template_segments);
  std::printf("| body | model | duration (s) | travelled (m) | translation error at end (cm) | max (cm) | "
              "penetration (cm) | stance slip (cm) | QP failures | us/frame |\n|---|---|---|---|---|---|---|---|---|---|\n");
  for (double h_cm : a.heights) {
    const double h = h_cm / 100;
    const body::BodyShape shape = body::scale_to_height(t.template_body.shape, h);
    synth::ContactTranslation ct;
    const body::Motion gt = synth::replay_on_body(src, shape, {}, &ct);
    const physics::PhysicsModel own(shape, body::template_segments_at(h));
    for (const physics::PhysicsModel* m : {&own, &tmpl}) {
      if (m == &tmpl && std::abs(h - t.template_body.shape.height) < 0.01) continue;
      const TrackStats st = track(*m, gt, ct);
      std::printf("| %.0f cm | %s | %.1f | %.2f | %.2f | %.2f | %.2f | %.2f | %ld | %.0f |\n", h_cm,
                  m == &own ? "shape-aware" : "template", gt.duration(), st.travelled, 100 * st.end_error,
                  100 * st.max_error, 100 * st.penetration, 100 * st.slip, st.qp_failures, st.us_per_frame);
    }
  }
}

}  // namespace

void add_physics_track(CLI::App& app) {
  auto a = std::make_shared<TrackArgs>();
  CLI::App* cmd = app.add_subcommand("physics-track", "run the physics optimizer on a clip's ground truth on several bodies");
  cmd->add_option("MOTION", a->motion, "motion file")->required()->check(CLI::ExistingFile);
  cmd->add_option("--heights", a->heights, "statures in cm (template scaled)")->delimiter(',')->capture_default_str();
  cmd->add_flag("--tpose-first", a->tpose_first, "frame 0 is a T-pose (CMU iClone)");
  cmd->callback([a] { run_track(*a); });
}

}  // namespace psp::apps
