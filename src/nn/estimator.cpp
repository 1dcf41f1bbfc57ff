#include "nn/estimator.h"

#include <cmath>
#include <filesystem>

#include "body/body_tables.h"
#include "body/imu_sites.h"
#include "body/kinematics.h"
#include "core/error.h"

namespace psp::nn {

namespace {

constexpr double kFps = 60;  // the networks' rate (digest 0)

float sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

bool finite_output(const EstimatorOutput& o) {
  for (int j = 0; j < body::kNumJoints; ++j)
    if (!o.R_local[size_t(j)].allFinite() || !o.vel_w[size_t(j)].allFinite() ||
        !o.joints_r[size_t(j)].allFinite())
      return false;
  return std::isfinite(o.contact[0]) && std::isfinite(o.contact[1]);
}

void velocities_and_contacts(const EstimatorModel& m, EstimatorState& s, size_t k, const float* x,
                             float vel_scale, const Mat3& R_root, float* y, EstimatorOutput& out) {
  if (m.nets.size() < k + 2) {  // a partial model (validation while training)
    out.vel_w.fill(Vec3::Zero());
    out.contact = {0.5, 0.5};
    return;
  }
  const FastNet &vel = m.nets[k], &con = m.nets[k + 1];
  FastState &sv = s.nets[k], &sc = s.nets[k + 1];
  fast_step(vel, sv, x, y);
  for (int j = 0; j < body::kNumJoints; ++j)
    out.vel_w[size_t(j)] = R_root * Vec3(y[3 * j], y[3 * j + 1], y[3 * j + 2]) * double(vel_scale);
  fast_step(con, sc, x, y);
  out.contact = {sigmoid(y[0]), sigmoid(y[1])};
}

}  // namespace

void pose_joints69(const EstimatorModel& m, const Mat3* R_local, float* x69) {
  body::FkFrame fk;
  body::forward_kinematics(m.body, R_local, Vec3::Zero(), fk);
  const Mat3 Rt = fk.R_wj[0].transpose();
  for (int j = 1; j < body::kNumJoints; ++j) {
    const Vec3 p = Rt * (fk.p_wj[size_t(j)] - fk.p_wj[0]);
    for (int k = 0; k < 3; ++k) x69[3 * (j - 1) + k] = float(p[k]);
  }
}

EstimatorKind estimator_kind(const std::string& name) {
  if (name == "pip") return EstimatorKind::pip;
  if (name == "pnp") return EstimatorKind::pnp;
  throw Error("estimator: '" + name + "' is not pip or pnp");
}

EstimatorModel load_estimator(const std::string& dir, EstimatorKind kind, bool partial) {
  EstimatorModel m;
  m.kind = kind;
  for (SubNet n : subnets_of(kind == EstimatorKind::pip ? "pip" : "pnp")) {
    const SubNetSpec spec = subnet_spec(n);
    const std::string path =
        (std::filesystem::path(dir) / (std::string(spec.name) + ".npz")).string();
    if (!std::filesystem::exists(path)) {
      if (partial && (n == SubNet::pip_vel || n == SubNet::pip_contact || n == SubNet::pnp_vel ||
                      n == SubNet::pnp_contact))
        break;
      throw Error(path + ": missing (train it with psp train, or use the shipped models/)");
    }
    FastNet net = load_fast_net(path);
    const RnnConfig& c = net.config;
    if (c.in != spec.config.in || c.out != spec.config.out || c.kind != spec.config.kind ||
        c.init != spec.config.init)
      throw Error(path + ": the network's inputs / outputs are not those of " + spec.name);
    m.nets.push_back(std::move(net));
  }
  m.body = body::template_body();
  m.imu_offsets_j = body::embedded_tables().template_imu_offsets;
  return m;
}

EstimatorState make_state(const EstimatorModel& m) {
  EstimatorState s;
  size_t width = 144;  // the widest input layout (PNP velocity net), whatever nets are loaded
  for (const FastNet& n : m.nets) {
    s.nets.push_back(make_state(n));
    width = std::max({width, size_t(n.config.in), size_t(n.config.out)});
  }
  for (int i = 0; i < kImus; ++i) {
    s.last_input.R_mb[size_t(i)].setIdentity();
    s.last_input.acc_m[size_t(i)].setZero();
    s.last_input.gyro_m[size_t(i)].setZero();
  }
  s.x.assign(width, 0.0f);
  s.y.assign(width, 0.0f);
  estimator_reset(m, s);
  return s;
}

void estimator_reset(const EstimatorModel& m, EstimatorState& s, const Mat3* R_local24) {
  std::array<Mat3, body::kNumJoints> R;
  R.fill(Mat3::Identity());
  if (R_local24) std::copy(R_local24, R_local24 + body::kNumJoints, R.begin());
  R[0] = Mat3::Identity();  // the initial state is root-relative
  body::FkFrame fk;
  body::forward_kinematics(m.body, R.data(), Vec3::Zero(), fk);
  float init[15];
  if (m.kind == EstimatorKind::pip) {
    for (int i = 0; i < 5; ++i)
      for (int k = 0; k < 3; ++k)
        init[3 * i + k] = float(fk.p_wj[size_t(kLeafJoints[size_t(i)])][k]);
  } else {
    std::array<Vec3, kImus> site;
    for (int i = 0; i < kImus; ++i) {
      const int j = body::kImuJoints[size_t(i)];
      site[size_t(i)] = fk.p_wj[size_t(j)] + fk.R_wj[size_t(j)] * m.imu_offsets_j[size_t(i)];
    }
    leaf_imu_positions(site, Mat3::Identity(), init);
    std::copy(init, init + 15, s.p_rb.begin());
    s.p_rb_prev = s.p_rb;
  }
  for (size_t k = 0; k < m.nets.size(); ++k)
    fast_reset(m.nets[k], s.nets[k], m.nets[k].config.init == InitKind::output ? init : nullptr);
  s.w_rr_prev.setZero();
  s.missing.fill(0);
  s.frames = 0;
  s.last.R_local = R;
  s.last.joints_r.fill(Vec3::Zero());
  s.last.vel_w.fill(Vec3::Zero());
  s.last.contact = {0.5, 0.5};
}

namespace {

// The networks' input from a frame with possibly non-finite samples (a NaN would poison the
// recurrent states for good): a lost sample is held (the sensor's last good one); a sensor gone
// for longer than kHoldFrames, or never there (a partial sensor set: x-IMU3's lower body), rides
// with the pelvis in the N-pose, so arms hang and the head stays upright as the body moves.
// Without a pelvis sample everything is held. Returns false if any sample was non-finite.
bool condition_input(const ImuFrame& f, EstimatorState& s) {
  bool all = true;
  for (int i = 0; i < kImus; ++i) {
    const bool ok = sample_finite(f, i);
    all &= ok;
    s.missing[size_t(i)] = ok ? 0 : s.missing[size_t(i)] + 1;
    if (!ok) continue;
    s.last_input.R_mb[size_t(i)] = f.R_mb[size_t(i)];
    s.last_input.acc_m[size_t(i)] = f.acc_m[size_t(i)];
    s.last_input.gyro_m[size_t(i)] = f.gyro_m[size_t(i)];
  }
  if (s.missing[kRootImu] > 0) return all;
  for (int i = 0; i < kImus; ++i) {
    if (i == kRootImu || s.missing[size_t(i)] <= kHoldFrames) continue;
    s.last_input.R_mb[size_t(i)] = f.R_mb[kRootImu] * body::npose_bone(i);
    s.last_input.acc_m[size_t(i)] = f.acc_m[kRootImu];
    s.last_input.gyro_m[size_t(i)] = f.gyro_m[kRootImu];
  }
  return all;
}

}  // namespace

void estimator_step(const EstimatorModel& m, EstimatorState& s, const ImuFrame& f_in,
                    EstimatorOutput& out) {
  const bool good_input = condition_input(f_in, s);
  if (!good_input) ++s.nonfinite;
  const ImuFrame& f = s.last_input;
  float* x = s.x.data();
  float* y = s.y.data();
  const Mat3& R_root = f.R_mb[kRootImu];
  float j69[69], r90[90];
  if (m.kind == EstimatorKind::pip) {
    pip_imu_input(f, x);
    fast_step(m.nets[0], s.nets[0], x, x + 72);  // leaf joints -> x[72..87)
    fast_step(m.nets[1], s.nets[1], x, j69);     // all joints
    std::copy(j69, j69 + 69, x + 72);
    fast_step(m.nets[2], s.nets[2], x, r90);
    velocities_and_contacts(m, s, 3, x, kPipVelScale, R_root, y, out);
    assemble_pose(r90, R_root, out.R_local.data());
  } else {
    PnpStatic st;
    pnp_static(f, st);
    const Vec3 w_dot = s.frames ? Vec3((st.w_rr - s.w_rr_prev) * kFps) : Vec3::Zero();
    float v15[15], a15[15];
    for (int k = 0; k < 15; ++k)
      v15[k] = float((s.p_rb[size_t(k)] - s.p_rb_prev[size_t(k)]) * kFps);
    pnp_fict_input(st, w_dot, v15, s.p_rb.data(), x);
    fast_step(m.nets[0], s.nets[0], x, y);  // fictitious acceleration / 5
    pnp_dyn_acc(st, y, a15);
    std::copy(a15, a15 + 15, x);
    std::copy(st.R_sta.begin(), st.R_sta.begin() + 45, x + 15);
    s.p_rb_prev = s.p_rb;
    fast_step(m.nets[1], s.nets[1], x, s.p_rb.data());  // leaf sites (auto-regressive state)
    std::copy(st.R_sta.begin(), st.R_sta.begin() + 45, x);
    std::copy(s.p_rb.begin(), s.p_rb.end(), x + 45);
    fast_step(m.nets[2], s.nets[2], x, j69);
    std::copy(j69, j69 + 69, x + 45);
    fast_step(m.nets[3], s.nets[3], x, r90);
    assemble_pose(r90, R_root, out.R_local.data());
    std::copy(st.a_sta.begin(), st.a_sta.end(), x);
    std::copy(st.R_sta.begin(), st.R_sta.end(), x + 18);
    for (int k = 0; k < 3; ++k) x[72 + k] = float(st.w_rr[k] / kPnpGyroScale);
    pose_joints69(m, out.R_local.data(), x + 75);
    velocities_and_contacts(m, s, 4, x, kPnpVelScale, R_root, y, out);
    s.w_rr_prev = st.w_rr;
  }
  out.joints_r[0].setZero();
  for (int j = 1; j < body::kNumJoints; ++j)
    out.joints_r[size_t(j)] = Vec3(j69[3 * (j - 1)], j69[3 * (j - 1) + 1], j69[3 * (j - 1) + 2]);
  ++s.frames;
  if (finite_output(out)) {
    s.last = out;
  } else {  // numerical trouble: the last good output, networks restarted from it (never emit NaN)
    if (good_input) ++s.nonfinite;
    out = s.last;
    const long frames = s.frames, bad = s.nonfinite;
    estimator_reset(m, s, s.last.R_local.data());
    s.frames = frames;
    s.nonfinite = bad;
    s.last = out;
  }
}

}  // namespace psp::nn
