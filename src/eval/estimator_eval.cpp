#include "eval/estimator_eval.h"

#include <chrono>
#include <cmath>

namespace psp::eval {

EstimatorScore score_estimator(const nn::EstimatorModel& model,
                               const std::vector<synth::SynthClip>& clips, int max_frames) {
  EstimatorScore sc;
  std::vector<PoseErrors> per;
  nn::EstimatorState st = nn::make_state(model);
  nn::EstimatorOutput out;
  long frames = 0, contact_ok = 0;
  double vel_sq = 0, seconds = 0;
  for (const synth::SynthClip& c : clips) {
    const int T = max_frames > 0 ? std::min(c.frames, max_frames) : c.frames;
    if (T < 1) continue;
    std::vector<Pose> pred(static_cast<size_t>(T)), gt(c.R_local.begin(), c.R_local.begin() + T);
    nn::estimator_reset(model, st, c.R_local[0].data());
    const auto t0 = std::chrono::steady_clock::now();
    for (int t = 0; t < T; ++t) {
      nn::estimator_step(model, st, c.tgt_imu[size_t(t)], out);
      pred[size_t(t)] = out.R_local;
      const Mat3& R_root = c.tmpl_imu[size_t(t)].R_mb[kRootImu];
      for (int j = 0; j < body::kNumJoints; ++j)
        vel_sq +=
            (out.vel_w[size_t(j)] - R_root * c.tmpl_vel_r[size_t(t)][size_t(j)]).squaredNorm();
      for (int k = 0; k < 2; ++k)
        contact_ok +=
            (out.contact[size_t(k)] > 0.5) == (c.foot_contact[size_t(t)][size_t(k)] > 0.5);
    }
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    frames += T;
    per.push_back(pose_errors(model.body, pred, gt, c.fps));
  }
  sc.pose = mean_errors(per);
  sc.nonfinite = st.nonfinite;
  if (frames) {
    sc.contact_accuracy = double(contact_ok) / double(2 * frames);
    sc.velocity_rmse = std::sqrt(vel_sq / double(frames * body::kNumJoints));
    sc.us_per_frame = seconds / double(frames) * 1e6;
  }
  return sc;
}

}  // namespace psp::eval
