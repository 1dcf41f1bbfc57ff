#include "pipeline/tracker.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "body/kinematics.h"
#include "core/error.h"
#include "core/field_check.h"
#include "core/text_reader.h"
#include "physics/physics_model.h"
#include "pipeline/mirror.h"

namespace psp::pipeline {

namespace {

constexpr double kDt = 1.0 / 60;  // the networks' rate (digest 0)
constexpr double kMaxStep = 0.5;  // m per frame: beyond any human root speed (30 m/s)

// pelvis height that puts the lowest heel / toe point of a pose on the floor
double standing_height(const body::BodyShape& shape, const Mat3* R_local) {
  body::FkFrame fk;
  body::forward_kinematics(shape, R_local, Vec3::Zero(), fk);
  double low = 0;
  for (const Vec3& p : body::foot_points_w(shape, fk)) low = std::min(low, p.y());
  return -low;
}

bool finite(const physics::FrameOutput& o) {
  if (!o.root_w.allFinite()) return false;
  for (const Mat3& R : o.R_local)
    if (!R.allFinite()) return false;
  return true;
}

}  // namespace

Method parse_method(const std::string& n) {
  if (n == "pip") return Method::pip;
  if (n == "pnp") return Method::pnp;
  if (n == "pnp+r") return Method::pnp_r;
  if (n == "psp") return Method::psp;
  throw Error("--method: '" + n + "' is not one of pip, pnp, pnp+r, psp");
}

const char* method_name(Method m) {
  switch (m) {
    case Method::pip:
      return "pip";
    case Method::pnp:
      return "pnp";
    case Method::pnp_r:
      return "pnp+r";
    case Method::psp:
      return "psp";
  }
  return "?";
}

std::shared_ptr<const TrackerNetworks> load_networks(const std::string& dir, Method method) {
  auto n = std::make_shared<TrackerNetworks>();
  n->method = method;
  n->estimator = nn::load_estimator(
      dir, method == Method::pip ? nn::EstimatorKind::pip : nn::EstimatorKind::pnp);
  if (method == Method::pnp_r || method == Method::psp) {
    n->ra = nn::load_fast_net((std::filesystem::path(dir) / "ra.npz").string());
    n->rv = nn::load_fast_net((std::filesystem::path(dir) / "rv.npz").string());
  }
  return n;
}

physics::OptimizerParams optimizer_params(Method method) {
  physics::OptimizerParams p;
  if (method == Method::psp) {
    p.kp_angular = 3000;
    p.kd_angular = 50;
  }
  return p;
}

TrackerModel::TrackerModel(const std::string& dir, const body::UserBody& body,
                           const TrackerParams& p)
    : TrackerModel(load_networks(dir, p.method), body, p) {}

TrackerModel::TrackerModel(std::shared_ptr<const TrackerNetworks> nets, const body::UserBody& body,
                           const TrackerParams& p)
    : params_(p),
      optimizer_(p.optimizer ? *p.optimizer : optimizer_params(p.method)),
      mirrors_(p.mirror_average.value_or(p.method == Method::psp)),
      b_mirrored_(mirror_bones(body.b)),
      body_(body),
      nets_(std::move(nets)) {
  std::string err;
  if (!optimizer_.validate(&err)) throw Error("physics parameters: " + err);
  if (!FieldCheck(&err)
           .need(p.still_gyro > 0, "still_gyro", p.still_gyro, "> 0 rad/s")
           .need(p.still_acc > 0, "still_acc", p.still_acc, "> 0 m/s^2")
           .need(p.still_delay_s >= 0, "still_delay_s", p.still_delay_s, ">= 0 s")
           .need(p.ramp_s > 0, "ramp_s", p.ramp_s, "> 0 s")
           .ok())
    throw Error("tracker parameters: " + err);
  if (!nets_ || nets_->method != p.method)
    throw Error("tracker: the networks were loaded for another method");
  if (p.physics) {
    if (p.method == Method::psp)
      phys_ = std::make_unique<physics::PhysicsModel>(body.shape, body.segments);
    else
      phys_ = std::make_unique<physics::PhysicsModel>(
          body::template_body(), body::template_segments_at(body::template_body().height));
  }
}

TrackerModel::~TrackerModel() = default;
TrackerState::TrackerState() = default;
TrackerState::~TrackerState() = default;
TrackerState::TrackerState(TrackerState&&) noexcept = default;

namespace {
// the networks' states of a stream; the mirrored one (with_rv false) has no R_v
void make_net_states(const TrackerModel& m, TrackerState& s, bool with_rv) {
  s.est = nn::make_state(m.estimator());
  if (m.retargets()) s.ra = nn::make_state(m.ra());
  if (m.retargets() && with_rv) s.rv = nn::make_state(m.rv());
}

void reset_nets(const TrackerModel& m, TrackerState& s, const Mat3* R24, bool with_rv) {
  nn::estimator_reset(m.estimator(), s.est, R24);
  if (m.retargets()) nn::fast_reset(m.ra(), s.ra);
  if (m.retargets() && with_rv) nn::fast_reset(m.rv(), s.rv);
}
}  // namespace

TrackerState make_state(const TrackerModel& m) {
  TrackerState s;
  make_net_states(m, s, true);
  if (m.mirrors()) {
    s.mirror = std::make_unique<TrackerState>();
    make_net_states(m, *s.mirror, false);
  }
  if (m.physics()) s.opt = std::make_unique<physics::OptimizerState>(*m.physics());
  tracker_reset(m, s);
  return s;
}

void tracker_reset(const TrackerModel& m, TrackerState& s, const Mat3* R_local,
                   const Vec3& root_xz) {
  std::array<Mat3, body::kNumJoints> R;
  R.fill(Mat3::Identity());
  if (R_local) std::copy(R_local, R_local + body::kNumJoints, R.begin());
  reset_nets(m, s, R.data(), true);
  if (s.mirror) {
    std::array<Mat3, body::kNumJoints> R_mirror;
    mirror_pose(R.data(), R_mirror.data());
    reset_nets(m, *s.mirror, R_mirror.data(), false);
  }
  if (s.opt) physics::optimizer_reset(*m.physics(), *s.opt, R.data(), root_xz);
  s.root_w = Vec3(root_xz.x(), standing_height(m.body().shape, R.data()), root_xz.z());
  s.frames = 0;
  s.still_frames = 0;
}

void tracker_handover(const TrackerModel& to, TrackerState& s, TrackerState& fresh,
                      const TrackerOutput& last) {
  const Vec3 root_xz(last.root_w.x(), 0, last.root_w.z());
  std::swap(s.opt, fresh.opt);
  if (s.opt) physics::optimizer_reset(*to.physics(), *s.opt, last.R_local.data(), root_xz);
  s.root_w = Vec3(root_xz.x(), standing_height(to.body().shape, last.R_local.data()), root_xz.z());
}

namespace {

// Stage 1, R_a (paper Sec. 3.1): R_a's input from a frame and the body's bones; false when a
// sample is non-finite: that stream's accelerations go on unchanged (the estimator holds them,
// nn/estimator.h)
bool ra_input(const std::array<float, body::kNumBones>& b, TrackerState& s, const ImuFrame& f) {
  for (int i = 0; i < kImus; ++i)
    for (int k = 0; k < 3; ++k)
      s.ra_in[size_t(3 * i + k)] = float(f.acc_m[size_t(i)][k]) / nn::kRaAccScale;
  std::copy(b.begin(), b.end(), s.ra_in.begin() + 3 * kImus);
  for (int k = 0; k < 3 * kImus; ++k)
    if (!std::isfinite(s.ra_in[size_t(k)])) return false;
  return true;
}

// R_a's output: the accelerations the template would measure, into s.frame
void ra_output(TrackerState& s) {
  for (int i = 0; i < kImus; ++i)
    for (int k = 0; k < 3; ++k)
      s.frame.acc_m[size_t(i)][k] = double(s.ra_out[size_t(3 * i + k)]) * nn::kRaAccScale;
}

// Stage 1 on the direct stream and, when there is one, the mirrored one (weights read once)
void retarget_accelerations(const TrackerModel& m, TrackerState& s, TrackerState* ms) {
  const bool ok = ra_input(m.body().b, s, s.frame);
  const bool ok_m = ms && ra_input(m.b_mirrored(), *ms, ms->frame);
  if (ok && ok_m) {
    nn::fast_step_pair(m.ra(), s.ra, ms->ra, s.ra_in.data(), ms->ra_in.data(), s.ra_out.data(),
                       ms->ra_out.data());
  } else {
    if (ok) nn::fast_step(m.ra(), s.ra, s.ra_in.data(), s.ra_out.data());
    if (ok_m) nn::fast_step(m.ra(), ms->ra, ms->ra_in.data(), ms->ra_out.data());
  }
  if (ok) ra_output(s);
  if (ok_m) ra_output(*ms);
}

// Stage 3, R_v (paper Sec. 3.3): the template's joint velocities (e.vel_w) to the user's body,
// in place
void retarget_velocities(const TrackerModel& m, TrackerState& s, nn::EstimatorOutput& e) {
  const Mat3& R_root = e.R_local[0];
  for (int j = 0; j < body::kNumJoints; ++j) {
    const Vec3 v = R_root.transpose() * e.vel_w[size_t(j)] / double(nn::kRvVelScale);
    for (int k = 0; k < 3; ++k) s.rv_in[size_t(3 * j + k)] = float(v[k]);
  }
  std::copy(m.body().b.begin(), m.body().b.end(), s.rv_in.begin() + 3 * body::kNumJoints);
  nn::fast_step(m.rv(), s.rv, s.rv_in.data(), s.rv_out.data());
  for (int j = 0; j < body::kNumJoints; ++j)
    e.vel_w[size_t(j)] =
        R_root *
        Vec3(s.rv_out[size_t(3 * j)], s.rv_out[size_t(3 * j + 1)], s.rv_out[size_t(3 * j + 2)]) *
        double(nn::kRvVelScale);
}

// Stage 4, the physics optimizer (paper Sec. 3.4) on the estimated pose, velocities and contacts;
// false when it diverged (non-finite, or faster than 30 m/s): the stream goes on from the
// estimator's pose at the last position
bool physics_stage(const TrackerModel& m, TrackerState& s, const nn::EstimatorOutput& e,
                   TrackerOutput& out) {
  physics::FrameInput in;
  in.R_local_ref = e.R_local.data();
  in.v_ref = &out.vel_w;
  in.contact[0] = e.contact[0];
  in.contact[1] = e.contact[1];
  physics::FrameOutput po;
  physics::optimizer_step(*m.physics(), m.optimizer(), *s.opt, in, po);
  if (finite(po) && (po.root_w - s.root_w).norm() < kMaxStep) {
    out.R_local = po.R_local;
    out.root_w = po.root_w;
    out.grf_w = po.grf;
    s.root_w = po.root_w;
    return true;
  }
  ++s.physics_fallbacks;
  physics::optimizer_reset(*m.physics(), *s.opt, e.R_local.data(),
                           Vec3(s.root_w.x(), 0, s.root_w.z()));
  return false;
}

// Without physics: the integrated root velocity, with the floor: no point below it, and a
// supporting foot on it
void integrate_root(const TrackerModel& m, TrackerState& s, const nn::EstimatorOutput& e,
                    const TrackerOutput& out) {
  const Vec3 v = out.vel_w[0];
  if (v.allFinite()) s.root_w += v * kDt;
  body::FkFrame fk;
  body::forward_kinematics(m.body().shape, e.R_local.data(), s.root_w, fk);
  double low = 1e9;
  for (const Vec3& p : body::foot_points_w(m.body().shape, fk)) low = std::min(low, p.y());
  if (low < 0 || (m.params().floor_contact && std::max(e.contact[0], e.contact[1]) > 0.5))
    s.root_w.y() -= low;
}

}  // namespace

// One frame of paper Fig. 1: R_a, the estimator (stage 2), R_v, physics
namespace {

// The standing prior (TrackerParams::standing_prior): the knee's rotation moves into the hip, so
// the shank's global orientation (measured) is kept and the leg straightens
void standing_prior(const TrackerModel& m, TrackerState& s, const ImuFrame& f,
                    nn::EstimatorOutput& e) {
  const TrackerParams& p = m.params();
  bool still = e.contact[0] > 0.5 && e.contact[1] > 0.5;
  for (int i = 0; i < kImus && still; ++i)
    if (f.gyro_m[size_t(i)].allFinite() && f.acc_m[size_t(i)].allFinite())
      still = f.gyro_m[size_t(i)].norm() < p.still_gyro && f.acc_m[size_t(i)].norm() < p.still_acc;
  s.still_frames = still ? s.still_frames + 1 : 0;
  const double fps = 60, w = std::clamp((s.still_frames - p.still_delay_s * fps) / (p.ramp_s * fps),
                                        0.0, 1.0);
  if (w <= 0) return;
  for (int leg = 0; leg < 2; ++leg) {
    Mat3& hip = e.R_local[size_t(body::kLHip + leg)];
    Mat3& knee = e.R_local[size_t(body::kLKnee + leg)];
    // the shank relative to the pelvis: the estimator's, moved to the measured one (its sensor,
    // calibrated: the bone's orientation) so that a still leg stands as the sensor says
    const Mat3& R_shank = f.R_mb[size_t(kLeftLowerLegImu + leg)];
    Quat shank(hip * knee);
    if (R_shank.allFinite())
      shank = shank.slerp(w, Quat(e.R_local[0].transpose() * R_shank).normalized());
    const Mat3 straight = Quat(knee).slerp(w, Quat::Identity()).toRotationMatrix();
    hip = shank.toRotationMatrix() * straight.transpose();
    knee = straight;
  }
}

// Stages 1-3: pose, contacts and the user body's joint velocities in e. With
// TrackerParams::mirror_average the mirrored stream runs beside the direct one (R_a and the
// estimator, their weights read once for both), and its pose and contacts, mirrored back, are
// averaged into e; its velocities are not used, so its R_v does not run.
void network_stages(const TrackerModel& m, TrackerState& s, const ImuFrame& f,
                    const TrackerOracle* oracle, nn::EstimatorOutput& e) {
  TrackerState* ms = s.mirror.get();
  s.frame = f;
  if (ms) mirror_frame(f, ms->frame);
  if (m.retargets()) retarget_accelerations(m, s, ms);
  if (oracle && oracle->acc_m) {
    s.frame.acc_m = *oracle->acc_m;
    if (ms)
      for (int i = 0; i < kImus; ++i)
        ms->frame.acc_m[size_t(i)] =
            Vec3(-1, 1, 1).cwiseProduct((*oracle->acc_m)[size_t(mirror_imu(i))]);
  }
  nn::EstimatorOutput em, back;
  if (ms)
    nn::estimator_step_pair(m.estimator(), s.est, ms->est, s.frame, ms->frame, e, em);
  else
    nn::estimator_step(m.estimator(), s.est, s.frame, e);
  if (m.retargets()) retarget_velocities(m, s, e);
  if (!ms) return;
  mirror_output(em, back);
  average_pose_into(e, back);
}

}  // namespace

void tracker_step(const TrackerModel& m, TrackerState& s, const ImuFrame& f, TrackerOutput& out,
                  const TrackerOracle* oracle) {
  nn::EstimatorOutput e;
  network_stages(m, s, f, oracle, e);
  if (m.params().standing_prior && m.params().method == Method::psp) standing_prior(m, s, f, e);
  out.contact = e.contact;
  out.vel_w = e.vel_w;
  if (oracle && oracle->R_local) e.R_local = *oracle->R_local;
  if (oracle && oracle->vel_w) out.vel_w = *oracle->vel_w;
  if (oracle && oracle->contact) out.contact = e.contact = *oracle->contact;
  ++s.frames;
  if (s.opt && physics_stage(m, s, e, out)) return;
  if (!s.opt) integrate_root(m, s, e, out);
  out.R_local = e.R_local;
  out.root_w = s.root_w;
  out.grf_w = {Vec3::Zero(), Vec3::Zero()};
}

}  // namespace psp::pipeline
