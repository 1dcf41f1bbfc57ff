#include "nn/pose_features.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.h"
#include "core/flat.h"

namespace psp::nn {

namespace {

using body::kNumJoints;

std::vector<float> noise_for(int in, std::initializer_list<std::tuple<int, int, float>> ranges) {
  std::vector<float> v(static_cast<size_t>(in), 0.0f);
  for (const auto& [from, count, sigma] : ranges)
    for (int k = from; k < from + count; ++k) v[size_t(k)] = sigma;
  return v;
}

}  // namespace

void pip_imu_input(const ImuFrame& f, float* x) {
  const Mat3 Rt = f.R_mb[kRootImu].transpose();
  for (int i = 0; i < kImus; ++i) {
    const Vec3 a = i == kRootImu ? Vec3(Rt * f.acc_m[size_t(i)])
                                 : Vec3(Rt * (f.acc_m[size_t(i)] - f.acc_m[kRootImu]));
    const Mat3 R = i == kRootImu ? f.R_mb[kRootImu] : Mat3(Rt * f.R_mb[size_t(i)]);
    put(a, x + 3 * i);
    put(R, x + 18 + 9 * i);
  }
}

void pnp_static(const ImuFrame& f, PnpStatic& s) {
  const Mat3 Rt = f.R_mb[kRootImu].transpose();
  for (int i = 0; i < kImus; ++i) {
    put(Vec3(Rt * f.acc_m[size_t(i)] / kPnpAccScale), &s.a_sta[size_t(3 * i)]);
    put(Mat3(Rt * f.R_mb[size_t(i)]), &s.R_sta[size_t(9 * i)]);
  }
  s.w_rr = Rt * f.gyro_m[kRootImu];
}

void kin_input(const ImuFrame& f, double fps, KinInputState& st, float* x, bool relative_sizes) {
  const Mat3 Rt = f.R_mb[kRootImu].transpose();
  const double alpha = 1 - std::exp(-1 / (kKinRmsSeconds * fps));  // EMA of |a|^2
  for (int i = 0; i < kImus; ++i) {
    put(Mat3(Rt * f.R_mb[size_t(i)]), x + 9 * i);
    put(Vec3(Rt * f.gyro_m[size_t(i)] / kPnpGyroScale), x + 54 + 3 * i);
    const Vec3 a = i == kRootImu ? Vec3(Rt * f.acc_m[size_t(i)])
                                 : Vec3(Rt * (f.acc_m[size_t(i)] - f.acc_m[kRootImu]));
    double& ms = st.mean_sq[size_t(i)];
    ms = st.started ? ms + alpha * (a.squaredNorm() - ms) : a.squaredNorm();
    // a scale-free shape: a body k times the size gives the same. 1e-10 m^2/s^4 only guards
    // 0 / 0 (a sensor's noise alone is ~1e-4); larger, it would leak size in stillness (tested)
    put(Vec3(a / std::sqrt(ms + 1e-10)), x + 72 + 3 * i);
  }
  st.started = true;
  if (!relative_sizes) return;
  double mean = 0;
  for (double ms : st.mean_sq) mean += ms / kImus;
  for (int i = 0; i < kImus; ++i)
    x[kKinInputs + i] = float(0.5 * std::log((st.mean_sq[size_t(i)] + 1e-10) / (mean + 1e-10)));
}

void relative_acc(const ImuFrame& f, float* a15) {
  const Mat3 Rt = f.R_mb[kRootImu].transpose();
  for (int i = 0; i < 5; ++i)
    put(Vec3(Rt * (f.acc_m[size_t(i)] - f.acc_m[kRootImu]) / kPnpAccScale), a15 + 3 * i);
}

void pnp_fict_input(const PnpStatic& s, const Vec3& w_dot, const float* v_rb, const float* p_rb,
                    float* x) {
  std::copy(s.a_sta.begin(), s.a_sta.end(), x);
  std::copy(s.R_sta.begin(), s.R_sta.end(), x + 18);
  put(Vec3(s.w_rr / kPnpGyroScale), x + 72);
  put(Vec3(w_dot / kPnpGyroDotScale), x + 75);
  for (int k = 0; k < 15; ++k) x[78 + k] = v_rb[k] / kPnpVelScale;
  std::copy(p_rb, p_rb + 15, x + 93);
}

void pnp_dyn_acc(const PnpStatic& s, const float* fict, float* a15) {
  for (int i = 0; i < 5; ++i)
    for (int k = 0; k < 3; ++k)
      a15[3 * i + k] = s.a_sta[size_t(3 * i + k)] - s.a_sta[size_t(3 * kRootImu + k)] -
                       fict[3 * i + k] * kPnpFictScale / kPnpAccScale;
}

void leaf_imu_positions(const std::array<Vec3, kImus>& pos_w, const Mat3& R_root, float* p15) {
  for (int i = 0; i < 5; ++i)
    put(Vec3(R_root.transpose() * (pos_w[size_t(i)] - pos_w[kRootImu])), p15 + 3 * i);
}

void reduced_r6d(const std::array<Mat3, kNumJoints>& R_local, float* r90) {
  std::array<Mat3, kNumJoints> G;  // root-frame globals: root = identity
  G[0] = Mat3::Identity();
  for (int j = 1; j < kNumJoints; ++j)
    G[size_t(j)] = G[size_t(body::kParents[size_t(j)])] * R_local[size_t(j)];
  for (size_t k = 0; k < kReducedJoints.size(); ++k) {
    const Vec6 r = r6d_from_matrix(G[size_t(kReducedJoints[k])]);
    for (int q = 0; q < 6; ++q) r90[6 * k + size_t(q)] = float(r[q]);
  }
}

void assemble_pose(const float* r90, const Mat3& R_root, Mat3* R_local) {
  std::array<Mat3, kNumJoints> G;
  G.fill(Mat3::Identity());
  for (size_t k = 0; k < kReducedJoints.size(); ++k) {
    Vec6 r;
    for (int q = 0; q < 6; ++q) r[q] = r90[6 * k + size_t(q)];
    G[size_t(kReducedJoints[k])] = matrix_from_r6d(r);
  }
  // joints without a prediction inherit their parent's global rotation (identity local)
  std::array<bool, kNumJoints> known{};
  for (int j : kReducedJoints) known[size_t(j)] = true;
  for (int j = 1; j < kNumJoints; ++j)
    if (!known[size_t(j)]) G[size_t(j)] = G[size_t(body::kParents[size_t(j)])];
  R_local[0] = R_root;
  for (int j = 1; j < kNumJoints; ++j)
    R_local[j] = G[size_t(body::kParents[size_t(j)])].transpose() * G[size_t(j)];
  for (int j : kIgnoredJoints)
    if (j) R_local[j] = Mat3::Identity();
}

SubNetSpec subnet_spec(SubNet net) {
  SubNetSpec s{net, "", {}, Loss::mse, {}};
  RnnConfig& c = s.config;
  c.dropout = 0.2;
  auto set = [&](const char* name, int in, int out) {
    s.name = name;
    c.in = in;
    c.out = out;
  };
  switch (net) {
    case SubNet::ra:
      set("ra", 18 + 23, 18);
      break;
    case SubNet::rv:
      set("rv", 72 + 23, 72);
      s.noise = noise_for(c.in, {{0, 72, 0.02f}});
      break;
    // PIP (digest 1.4): every input starts with the 72 IMU values; noise on upstream estimates
    // (TransPose)
    case SubNet::pip_leaf:
      set("pip_leaf", 72, 15);
      c.init = InitKind::output;
      break;
    case SubNet::pip_joint:
      set("pip_joint", 87, 69);
      s.noise = noise_for(87, {{72, 15, 0.04f}});
      break;
    case SubNet::pip_rot:
      set("pip_rot", 141, 90);
      s.noise = noise_for(141, {{72, 69, 0.025f}});
      break;
    case SubNet::pip_vel:
      set("pip_vel", 141, 72);
      c.init = InitKind::zero;
      s.loss = Loss::accumulated;
      s.noise = noise_for(141, {{72, 69, 0.025f}});
      break;
    case SubNet::pip_contact:
      set("pip_contact", 141, 2);
      c.hidden = 64;
      s.loss = Loss::bce;
      s.noise = noise_for(141, {{72, 69, 0.025f}});
      break;
    // PNP (digest 1.5): LSTMs take the raw input
    case SubNet::pnp_fict:
      set("pnp_fict", 108, 15);
      c.kind = NetKind::mlp;
      c.layers = 3;
      s.noise = noise_for(108, {{78, 15, 0.05f}, {93, 15, 0.02f}});
      break;
    case SubNet::pnp_leaf:
      set("pnp_leaf", 60, 15);
      c.init = InitKind::output;
      c.input_linear = false;
      s.noise = noise_for(60, {{0, 15, 0.01f}});
      break;
    case SubNet::pnp_joint:
      set("pnp_joint", 60, 69);
      c.input_linear = false;
      s.noise = noise_for(60, {{45, 15, 0.04f}});
      break;
    case SubNet::pnp_rot:
      set("pnp_rot", 114, 90);
      c.input_linear = false;
      s.noise = noise_for(114, {{45, 69, 0.025f}});
      break;
    case SubNet::pnp_vel:
      set("pnp_vel", 144, 72);
      c.input_linear = false;
      s.loss = Loss::accumulated;
      s.noise = noise_for(144, {{75, 69, 0.025f}});
      break;
    case SubNet::kin:  // orientations and gyros in, the template's relative accelerations out
      set("kin", 90, 15);
      break;
    case SubNet::pnp_contact:
      set("pnp_contact", 144, 2);
      c.input_linear = false;
      c.hidden = 64;
      s.loss = Loss::bce;
      s.noise = noise_for(144, {{75, 69, 0.025f}});
      break;
  }
  return s;
}

std::vector<SubNet> subnets_of(const std::string& e) {
  if (e == "ra") return {SubNet::ra};
  if (e == "rv") return {SubNet::rv};
  if (e == "kin") return {SubNet::kin};
  if (e == "pip")
    return {SubNet::pip_leaf, SubNet::pip_joint, SubNet::pip_rot, SubNet::pip_vel,
            SubNet::pip_contact};
  if (e == "pnp")
    return {SubNet::pnp_fict, SubNet::pnp_leaf, SubNet::pnp_joint,
            SubNet::pnp_rot,  SubNet::pnp_vel,  SubNet::pnp_contact};
  throw Error("--net: '" + e + "' is not one of ra, rv, pip, pnp, kin");
}

}  // namespace psp::nn
