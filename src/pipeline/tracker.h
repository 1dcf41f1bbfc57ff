// The PSP tracker (paper Fig. 1) and its baselines, one calibrated IMU frame at a time:
//   pip    PIP-style estimator on the measured signals, physics on the template body
//   pnp    PNP-style estimator on the measured signals, physics on the template body
//   pnp+r  R_a (accelerations to the template) -> PNP-style estimator -> R_v (velocities back to
//   the
//          user's body), physics on the template body
//   psp    R_a -> PNP-style estimator -> R_v, physics on the user's own body (shape-aware)
// `physics = false` replaces the optimizer by the estimator's pose and the integrated root
// velocity. TrackerModel is the constant part (networks, body, physics model), TrackerState one
// stream; tracker_step never throws on numerical trouble and never emits NaN.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>

#include "body/user_body.h"
#include "nn/estimator.h"
#include "nn/fast_net.h"
#include "physics/optimizer.h"

namespace psp::pipeline {

enum class Method { pip, pnp, pnp_r, psp };
Method parse_method(const std::string& name);  // "pip", "pnp", "pnp+r", "psp"; else psp::Error
const char* method_name(Method m);

// the user's body (body::BodySpec, UserBody, make_body, load_body_file): body/user_body.h

struct TrackerParams {
  Method method = Method::psp;
  bool physics = true;
  /// Without physics: a foot in contact (p > 0.5) is put on the floor (y = 0), so the integrated
  /// root velocity cannot lift the body away; no foot point ever goes below it.
  bool floor_contact = true;
  /// psp only (the baselines stay as published): quiet standing straightens the knees. With only
  /// the shanks and the pelvis measured the thighs are unobservable, and the estimator answers a
  /// still wearer with the data's average (hips and knees bent 6-12 deg, issue 14); standing
  /// people lock their knees, so once every sensor has been still for still_delay_s with both feet
  /// down, the knee's rotation moves into the hip over ramp_s (the shank keeps its measured
  /// orientation).
  bool standing_prior = true;
  double still_gyro = 0.3, still_acc = 0.8;  // rad/s, m/s^2 (free acceleration)
  double still_delay_s = 0.25, ramp_s = 0.5;
  /// Test-time mirroring: R_a and the estimator also run on the mirror image of the signals
  /// (pipeline/mirror.h) in a second stream, and its pose and contacts, mirrored back, are averaged
  /// with the direct ones before physics; the velocities stay the direct stream's (averaging them
  /// cost dance translation on val). On the val split psp's joint error fell 2-6 %, SIP 2-3 %
  /// (docs/tracker.md, "Mirror averaging"); it doubles R_a's and the estimator's time. Empty: the
  /// method's own choice, on for psp, off for the baselines (as published).
  std::optional<bool> mirror_average;
  /// The physics optimizer's parameters; empty: the method's own (optimizer_params(method)).
  std::optional<physics::OptimizerParams> optimizer;
};

/// A method's physics parameters: the baselines keep the published gains (digest 2.5); psp tracks
/// the estimated pose more stiffly (kp 3000, kd 50 against 2400, 60), which its child-sized
/// simulation affords: chosen on the val split's children (docs/tracker.md, "Physics gains").
physics::OptimizerParams optimizer_params(Method method);

/// The networks a method needs (its estimator; R_a and R_v for pnp+r and psp), loaded once and
/// shared by every TrackerModel of that method (bodies differ, weights do not).
struct TrackerNetworks {
  Method method = Method::psp;
  nn::EstimatorModel estimator;
  nn::FastNet ra, rv;  // empty unless the method retargets
};
std::shared_ptr<const TrackerNetworks> load_networks(const std::string& model_dir, Method method);

class TrackerModel {
 public:
  /// Loads the networks from `model_dir` (ra, rv, pnp_* or pip_*) and builds the physics model.
  TrackerModel(const std::string& model_dir, const body::UserBody& body,
               const TrackerParams& params);
  /// The same with networks already loaded (for params.method).
  TrackerModel(std::shared_ptr<const TrackerNetworks> nets, const body::UserBody& body,
               const TrackerParams& params);
  ~TrackerModel();
  const TrackerParams& params() const { return params_; }
  const physics::OptimizerParams& optimizer() const { return optimizer_; }  // resolved
  bool mirrors() const { return mirrors_; }  // TrackerParams::mirror_average, resolved
  /// The mirrored body's bone lengths (R_a's input on the mirrored stream), derived once.
  const std::array<float, body::kNumBones>& b_mirrored() const { return b_mirrored_; }
  const body::UserBody& body() const { return body_; }
  const nn::EstimatorModel& estimator() const { return nets_->estimator; }
  const nn::FastNet& ra() const { return nets_->ra; }
  const nn::FastNet& rv() const { return nets_->rv; }
  bool retargets() const {
    return params_.method == Method::pnp_r || params_.method == Method::psp;
  }
  const physics::PhysicsModel* physics() const { return phys_.get(); }  // null without physics
  std::shared_ptr<const TrackerNetworks> networks() const { return nets_; }

 private:
  TrackerParams params_;
  physics::OptimizerParams optimizer_;
  bool mirrors_ = false;
  std::array<float, body::kNumBones> b_mirrored_{};
  body::UserBody body_;
  std::shared_ptr<const TrackerNetworks> nets_;
  std::unique_ptr<physics::PhysicsModel> phys_;
};

struct TrackerOutput {
  std::array<Mat3, body::kNumJoints> R_local;  // pose (SMPL convention local rotations)
  Vec3 root_w = Vec3::Zero();                  // pelvis, world, m
  std::array<double, 2> contact{};             // left / right foot contact probability
  std::array<Vec3, body::kNumJoints> vel_w;    // joint velocities fed to physics (user's body), m/s
  std::array<Vec3, 2> grf_w{};  // ground reaction force per foot (physics), N, world; 0 without
};

struct TrackerState {
  nn::FastState ra, rv;
  nn::EstimatorState est;
  std::unique_ptr<physics::OptimizerState> opt;
  ImuFrame frame;  // the estimator's input (accelerations retargeted when R_a runs)
  // R_a's input [acc_m / 30 (6 x 3), b (23)] and output (6 x 3, template accelerations / 30);
  // R_v's input [template joint velocities, root frame / 2 (24 x 3), b (23)] and output (24 x 3)
  std::array<float, 3 * kImus + body::kNumBones> ra_in{};
  std::array<float, 3 * kImus> ra_out{};
  std::array<float, 3 * body::kNumJoints + body::kNumBones> rv_in{};
  std::array<float, 3 * body::kNumJoints> rv_out{};
  Vec3 root_w = Vec3::Zero();  // without physics: integrated root velocity
  long frames = 0;
  int still_frames = 0;        // frames every sensor has been still (the standing prior)
  long physics_fallbacks = 0;  // frames whose physics output was not finite (estimator pose used)
  /// TrackerParams::mirror_average: the mirrored stream's network states and buffers (its own
  /// ra, est, frame and R_a's arrays; its R_v does not run, nothing else of it is used), else null
  std::unique_ptr<TrackerState> mirror;
  TrackerState();
  ~TrackerState();
  TrackerState(TrackerState&&) noexcept;
};

TrackerState make_state(const TrackerModel& m);
/// Starts a stream at a pose (default T-pose) standing at root_xz.
void tracker_reset(const TrackerModel& m, TrackerState& s, const Mat3* R_local24 = nullptr,
                   const Vec3& root_xz = Vec3::Zero());
/// Diagnosis only (psp eval --oracle): the truth in place of a stage's output, to measure how much
/// of the error each stage causes (docs/tracker.md). A null member: the networks' own.
struct TrackerOracle {
  const std::array<Vec3, kImus>* acc_m = nullptr;  // the template's accelerations, for R_a's
  const std::array<Mat3, body::kNumJoints>* R_local = nullptr;  // the pose into physics
  const std::array<Vec3, body::kNumJoints>* vel_w = nullptr;    // joint velocities, world, m/s
  const std::array<double, 2>* contact = nullptr;               // left / right, 0 or 1
};

void tracker_step(const TrackerModel& m, TrackerState& s, const ImuFrame& f, TrackerOutput& out,
                  const TrackerOracle* oracle = nullptr);
/// Goes on with a stream on another body of the same networks (psp live --height auto): the
/// networks' states continue, the physics restarts on `to` at the last output's pose and
/// horizontal position, so neither pose nor position jumps. `fresh` = make_state(to), made off the
/// real-time thread (its physics state is taken; nothing is allocated here).
void tracker_handover(const TrackerModel& to, TrackerState& s, TrackerState& fresh,
                      const TrackerOutput& last);

}  // namespace psp::pipeline
