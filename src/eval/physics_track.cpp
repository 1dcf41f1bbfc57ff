#include "eval/physics_track.h"

#include <chrono>

#include "body/kinematics.h"

namespace psp::eval {

using namespace body;
using namespace physics;

TrackStats track_ground_truth(const PhysicsModel& model, const Motion& gt,
                              const synth::ContactTranslation& ct, const OptimizerParams& p) {
  const auto fk = forward_kinematics(gt);
  const auto vel = joint_velocities(fk, gt.fps);
  OptimizerState s(model);
  optimizer_reset(model, s, gt.frame(0), gt.root_w[0]);
  const Vec3 offset = Vec3(s.qpos[0], s.qpos[1], s.qpos[2]) - gt.root_w[0];
  TrackStats st;
  std::array<Vec3, 2> anchor{};
  std::array<bool, 2> was{};
  FrameOutput out;
  FkFrame pf;
  const auto t0 = std::chrono::steady_clock::now();
  for (int t = 0; t < gt.n_frames(); ++t) {
    FrameInput in;
    in.R_local_ref = gt.frame(t);
    in.v_ref = &vel[size_t(t)];
    in.contact[0] = ct.contact[size_t(t)][0] || ct.contact[size_t(t)][1];  // heel or toe
    in.contact[1] = ct.contact[size_t(t)][2] || ct.contact[size_t(t)][3];
    optimizer_step(model, p, s, in, out);
    const Vec3 e = out.root_w - offset - gt.root_w[size_t(t)];
    st.end_error = Vec3(e.x(), 0, e.z()).norm();
    st.max_error = std::max(st.max_error, st.end_error);
    forward_kinematics(model.shape(), out.R_local.data(), out.root_w, pf);
    for (const Vec3& q : foot_points_w(model.shape(), pf))
      st.penetration = std::max(st.penetration, -q.y());
    for (int side = 0; side < 2; ++side) {
      const Vec3 foot = pf.p_wj[side ? kRFoot : kLFoot];
      const bool c = in.contact[side] > 0.5 && out.foot_contact[size_t(side)];
      if (c && !was[size_t(side)]) anchor[size_t(side)] = foot;
      if (c)
        st.slip =
            std::max(st.slip, Vec3(foot - anchor[size_t(side)]).cwiseProduct(Vec3(1, 0, 1)).norm());
      was[size_t(side)] = c;
    }
  }
  st.us_per_frame = 1e6 *
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() /
                    std::max(1, gt.n_frames());
  st.qp_failures = s.qp_failures;
  st.travelled = Vec3(gt.root_w.back() - gt.root_w.front()).cwiseProduct(Vec3(1, 0, 1)).norm();
  return st;
}

}  // namespace psp::eval
