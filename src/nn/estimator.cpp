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

// Up to two streams of one estimator, stepped together (estimator_step, estimator_step_pair)
struct Streams {
  int n = 1;
  EstimatorState* s[2]{};
  EstimatorOutput* out[2]{};
  // sub-network k of every stream: x[i] -> y[i] (fast_step_pair for two: the weights read once)
  void step(const EstimatorModel& m, size_t k, const float* const* x, float* const* y) const {
    if (n == 2)
      fast_step_pair(m.nets[k], s[0]->nets[k], s[1]->nets[k], x[0], x[1], y[0], y[1]);
    else
      fast_step(m.nets[k], s[0]->nets[k], x[0], y[0]);
  }
};

void velocities_and_contacts(const EstimatorModel& m, const Streams& st, size_t k,
                             const float* const* x, float vel_scale, float* const* y) {
  if (m.nets.size() < k + 2) {  // a partial model (validation while training)
    for (int i = 0; i < st.n; ++i) {
      st.out[i]->vel_w.fill(Vec3::Zero());
      st.out[i]->contact = {0.5, 0.5};
    }
    return;
  }
  st.step(m, k, x, y);
  for (int i = 0; i < st.n; ++i) {
    const Mat3& R_root = st.s[i]->last_input.R_mb[kRootImu];
    for (int j = 0; j < body::kNumJoints; ++j)
      st.out[i]->vel_w[size_t(j)] =
          R_root * Vec3(y[i][3 * j], y[i][3 * j + 1], y[i][3 * j + 2]) * double(vel_scale);
  }
  st.step(m, k + 1, x, y);
  for (int i = 0; i < st.n; ++i) st.out[i]->contact = {sigmoid(y[i][0]), sigmoid(y[i][1])};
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

namespace {

void pip_streams(const EstimatorModel& m, const Streams& st, float* const* x, float* const* y,
                 float (*j69)[69]) {
  float r90[2][90];
  float *x72[2], *j[2] = {j69[0], j69[1]}, *r[2] = {r90[0], r90[1]};
  for (int i = 0; i < st.n; ++i) {
    pip_imu_input(st.s[i]->last_input, x[i]);
    x72[i] = x[i] + 72;
  }
  st.step(m, 0, x, x72);  // leaf joints -> x[72..87)
  st.step(m, 1, x, j);    // all joints
  for (int i = 0; i < st.n; ++i) std::copy(j69[i], j69[i] + 69, x[i] + 72);
  st.step(m, 2, x, r);
  velocities_and_contacts(m, st, 3, x, kPipVelScale, y);
  for (int i = 0; i < st.n; ++i)
    assemble_pose(r90[i], st.s[i]->last_input.R_mb[kRootImu], st.out[i]->R_local.data());
}

void pnp_streams(const EstimatorModel& m, const Streams& st, float* const* x, float* const* y,
                 float (*j69)[69]) {
  PnpStatic ps[2];
  float r90[2][90];
  float *j[2] = {j69[0], j69[1]}, *r[2] = {r90[0], r90[1]}, *leaf[2];
  for (int i = 0; i < st.n; ++i) {
    EstimatorState& s = *st.s[i];
    pnp_static(s.last_input, ps[i]);
    const Vec3 w_dot = s.frames ? Vec3((ps[i].w_rr - s.w_rr_prev) * kFps) : Vec3::Zero();
    float v15[15];
    for (int k = 0; k < 15; ++k)
      v15[k] = float((s.p_rb[size_t(k)] - s.p_rb_prev[size_t(k)]) * kFps);
    pnp_fict_input(ps[i], w_dot, v15, s.p_rb.data(), x[i]);
    leaf[i] = s.p_rb.data();
  }
  st.step(m, 0, x, y);  // fictitious acceleration / 5
  for (int i = 0; i < st.n; ++i) {
    float a15[15];
    pnp_dyn_acc(ps[i], y[i], a15);
    std::copy(a15, a15 + 15, x[i]);
    std::copy(ps[i].R_sta.begin(), ps[i].R_sta.begin() + 45, x[i] + 15);
    st.s[i]->p_rb_prev = st.s[i]->p_rb;
  }
  st.step(m, 1, x, leaf);  // leaf sites (auto-regressive state)
  for (int i = 0; i < st.n; ++i) {
    std::copy(ps[i].R_sta.begin(), ps[i].R_sta.begin() + 45, x[i]);
    std::copy(st.s[i]->p_rb.begin(), st.s[i]->p_rb.end(), x[i] + 45);
  }
  st.step(m, 2, x, j);
  for (int i = 0; i < st.n; ++i) std::copy(j69[i], j69[i] + 69, x[i] + 45);
  st.step(m, 3, x, r);
  for (int i = 0; i < st.n; ++i) {
    EstimatorOutput& out = *st.out[i];
    assemble_pose(r90[i], st.s[i]->last_input.R_mb[kRootImu], out.R_local.data());
    std::copy(ps[i].a_sta.begin(), ps[i].a_sta.end(), x[i]);
    std::copy(ps[i].R_sta.begin(), ps[i].R_sta.end(), x[i] + 18);
    for (int k = 0; k < 3; ++k) x[i][72 + k] = float(ps[i].w_rr[k] / kPnpGyroScale);
    pose_joints69(m, out.R_local.data(), x[i] + 75);
  }
  velocities_and_contacts(m, st, 4, x, kPnpVelScale, y);
  for (int i = 0; i < st.n; ++i) st.s[i]->w_rr_prev = ps[i].w_rr;
}

// the joints, the frame count, and the fallback on a non-finite output: the last good output,
// networks restarted from it (never emit NaN)
void finish_stream(const EstimatorModel& m, EstimatorState& s, bool good_input, const float* j69,
                   EstimatorOutput& out) {
  out.joints_r[0].setZero();
  for (int j = 1; j < body::kNumJoints; ++j)
    out.joints_r[size_t(j)] = Vec3(j69[3 * (j - 1)], j69[3 * (j - 1) + 1], j69[3 * (j - 1) + 2]);
  ++s.frames;
  if (finite_output(out)) {
    s.last = out;
    return;
  }
  if (good_input) ++s.nonfinite;
  out = s.last;
  const long frames = s.frames, bad = s.nonfinite;
  estimator_reset(m, s, s.last.R_local.data());
  s.frames = frames;
  s.nonfinite = bad;
  s.last = out;
}

void step_streams(const EstimatorModel& m, const Streams& st, const ImuFrame* const* f) {
  bool good[2];
  float *x[2], *y[2];
  for (int i = 0; i < st.n; ++i) {
    good[i] = condition_input(*f[i], *st.s[i]);
    if (!good[i]) ++st.s[i]->nonfinite;
    x[i] = st.s[i]->x.data();
    y[i] = st.s[i]->y.data();
  }
  float j69[2][69];
  if (m.kind == EstimatorKind::pip)
    pip_streams(m, st, x, y, j69);
  else
    pnp_streams(m, st, x, y, j69);
  for (int i = 0; i < st.n; ++i) finish_stream(m, *st.s[i], good[i], j69[i], *st.out[i]);
}

}  // namespace

void estimator_step(const EstimatorModel& m, EstimatorState& s, const ImuFrame& f,
                    EstimatorOutput& out) {
  Streams st;
  st.s[0] = &s;
  st.out[0] = &out;
  const ImuFrame* fp = &f;
  step_streams(m, st, &fp);
}

void estimator_step_pair(const EstimatorModel& m, EstimatorState& s1, EstimatorState& s2,
                         const ImuFrame& f1, const ImuFrame& f2, EstimatorOutput& out1,
                         EstimatorOutput& out2) {
  Streams st;
  st.n = 2;
  st.s[0] = &s1;
  st.s[1] = &s2;
  st.out[0] = &out1;
  st.out[1] = &out2;
  const ImuFrame* fp[2] = {&f1, &f2};
  step_streams(m, st, fp);
}

}  // namespace psp::nn
