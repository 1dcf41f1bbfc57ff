#include "nn/pose_features.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <atomic>
#include <map>
#include <mutex>
#include <thread>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/progress.h"
#include "io/npz.h"
#include "io/text_reader.h"
#include "synth/imu_sim.h"

namespace psp::nn {

namespace {

using body::kNumJoints;
using Arrays = std::map<std::string, io::NpyArray>;

std::vector<float> floats(const Arrays& a, const std::string& key, const std::string& file, size_t per_frame,
                          int* frames) {
  const auto it = a.find(key);
  if (it == a.end()) throw Error(file + ": " + key + ": missing (not a psp synth file?)");
  if (it->second.dtype != "<f4") throw Error(file + ": " + key + ": not float32");
  std::vector<float> v(it->second.bytes.size() / 4);
  std::memcpy(v.data(), it->second.bytes.data(), v.size() * 4);
  if (frames) {
    if (v.size() % per_frame) throw Error(file + ": " + key + ": size is not a multiple of " + std::to_string(per_frame));
    const int n = int(v.size() / per_frame);
    if (*frames >= 0 && n != *frames) throw Error(file + ": " + key + ": frame count differs from the other arrays");
    *frames = n;
  } else if (v.size() != per_frame) {
    throw Error(file + ": " + key + ": expected " + std::to_string(per_frame) + " values");
  }
  return v;
}

Mat3 mat(const float* p) {
  Mat3 R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = p[r * 3 + c];
  return R;
}
Vec3 vec(const float* p) { return Vec3(p[0], p[1], p[2]); }
void put(const Vec3& v, float* p) {
  for (int k = 0; k < 3; ++k) p[k] = float(v[k]);
}
void put(const Mat3& R, float* p) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) p[r * 3 + c] = float(R(r, c));
}

std::vector<ImuFrame> imu(const Arrays& a, const std::string& prefix, const std::string& file, int* n) {
  const auto ori = floats(a, prefix + "imu_ori", file, 54, n), acc = floats(a, prefix + "imu_acc", file, 18, n),
             gyr = floats(a, prefix + "imu_gyro", file, 18, n);
  std::vector<ImuFrame> f(static_cast<size_t>(*n));
  for (int t = 0; t < *n; ++t)
    for (int k = 0; k < kImus; ++k) {
      f[size_t(t)].R_mb[size_t(k)] = mat(&ori[size_t(t) * 54 + size_t(k) * 9]);
      f[size_t(t)].acc_m[size_t(k)] = vec(&acc[size_t(t) * 18 + size_t(k) * 3]);
      f[size_t(t)].gyro_m[size_t(k)] = vec(&gyr[size_t(t) * 18 + size_t(k) * 3]);
    }
  return f;
}

std::vector<std::array<Vec3, kNumJoints>> joints(const Arrays& a, const std::string& key, const std::string& file,
                                                 int* n) {
  const auto v = floats(a, key, file, 72, n);
  std::vector<std::array<Vec3, kNumJoints>> out(static_cast<size_t>(*n));
  for (int t = 0; t < *n; ++t)
    for (int j = 0; j < kNumJoints; ++j) out[size_t(t)][size_t(j)] = vec(&v[size_t(t) * 72 + size_t(j) * 3]);
  return out;
}

std::vector<float> noise_for(int in, std::initializer_list<std::tuple<int, int, float>> ranges) {
  std::vector<float> v(static_cast<size_t>(in), 0.0f);
  for (const auto& [from, count, sigma] : ranges)
    for (int k = from; k < from + count; ++k) v[size_t(k)] = sigma;
  return v;
}

void append(std::vector<float>& v, const float* p, int n) { v.insert(v.end(), p, p + n); }

}  // namespace

SynthClip load_synth_clip(const std::string& path) {
  Arrays a;
  for (auto& x : io::read_npz(path)) a[x.name] = std::move(x);
  SynthClip c;
  c.path = path;
  int n = -1;
  c.fps = floats(a, "fps", path, 1, nullptr)[0];
  if (!(c.fps > 0)) throw Error(path + ": fps: not positive");
  c.tgt_imu = imu(a, "tgt_", path, &n);
  c.tmpl_imu = imu(a, "tmpl_", path, &n);
  const auto pos = floats(a, "tmpl_imu_pos", path, 18, &n);
  const auto r6 = floats(a, "pose_r6d", path, 144, &n);
  c.frames = n;
  c.tmpl_imu_pos.resize(size_t(n));
  c.R_local.resize(size_t(n));
  for (int t = 0; t < n; ++t) {
    for (int k = 0; k < kImus; ++k) c.tmpl_imu_pos[size_t(t)][size_t(k)] = vec(&pos[size_t(t) * 18 + size_t(k) * 3]);
    for (int j = 0; j < kNumJoints; ++j) {
      Vec6 r;
      for (int q = 0; q < 6; ++q) r[q] = r6[size_t(t) * 144 + size_t(j) * 6 + size_t(q)];
      c.R_local[size_t(t)][size_t(j)] = matrix_from_r6d(r);
    }
  }
  c.tmpl_joints_r = joints(a, "tmpl_joints_r", path, &n);
  c.tgt_joints_r = joints(a, "tgt_joints_r", path, &n);
  c.tmpl_vel_r = joints(a, "tmpl_vel_r", path, &n);
  c.tgt_vel_r = joints(a, "tgt_vel_r", path, &n);
  const auto tr = floats(a, "tgt_trans", path, 3, &n);
  for (int t = 0; t < n; ++t) c.tgt_trans.push_back(vec(&tr[size_t(t) * 3]));
  const auto it = a.find("contact");
  if (it == a.end() || it->second.dtype != "|u1" || it->second.bytes.size() != size_t(n) * 4)
    throw Error(path + ": contact: missing or not N x 4 uint8");
  c.foot_contact.resize(size_t(n));
  for (int t = 0; t < n; ++t) {
    const unsigned char* q = &it->second.bytes[size_t(t) * 4];  // L heel, L toe, R heel, R toe
    c.foot_contact[size_t(t)] = {float(q[0] || q[1]), float(q[2] || q[3])};
  }
  const auto tb = floats(a, "tgt_bone_lengths", path, 23, nullptr), mb = floats(a, "tmpl_bone_lengths", path, 23, nullptr);
  std::copy(tb.begin(), tb.end(), c.tgt_b.begin());
  std::copy(mb.begin(), mb.end(), c.tmpl_b.begin());
  c.tgt_height = floats(a, "tgt_height", path, 1, nullptr)[0];
  return c;
}

std::vector<SynthClip> load_synth_clips(const std::vector<std::string>& files, const std::string& what) {
  std::vector<SynthClip> clips(files.size());
  Progress bar("load " + what, long(files.size()));
  std::atomic<size_t> next{0};
  std::exception_ptr fail;
  std::mutex m;
  auto work = [&] {
    for (size_t i; (i = next++) < files.size();) {
      try {
        clips[i] = load_synth_clip(files[i]);
      } catch (...) {
        std::lock_guard<std::mutex> lock(m);
        if (!fail) fail = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(m);
      bar.tick();
    }
  };
  std::thread a(work), b(work);
  a.join();
  b.join();
  bar.done();
  if (fail) std::rethrow_exception(fail);
  return clips;
}

void pip_imu_input(const ImuFrame& f, float* x) {
  const Mat3 Rt = f.R_mb[kRootImu].transpose();
  for (int i = 0; i < kImus; ++i) {
    const Vec3 a = i == kRootImu ? Vec3(Rt * f.acc_m[size_t(i)]) : Vec3(Rt * (f.acc_m[size_t(i)] - f.acc_m[kRootImu]));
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

void pnp_fict_input(const PnpStatic& s, const Vec3& w_dot, const float* v_rb, const float* p_rb, float* x) {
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
      a15[3 * i + k] = s.a_sta[size_t(3 * i + k)] - s.a_sta[size_t(3 * kRootImu + k)] - fict[3 * i + k] * kPnpFictScale / kPnpAccScale;
}

void leaf_imu_positions(const std::array<Vec3, kImus>& pos_w, const Mat3& R_root, float* p15) {
  for (int i = 0; i < 5; ++i) put(Vec3(R_root.transpose() * (pos_w[size_t(i)] - pos_w[kRootImu])), p15 + 3 * i);
}

void reduced_r6d(const std::array<Mat3, kNumJoints>& R_local, float* r90) {
  std::array<Mat3, kNumJoints> G;  // root-frame globals: root = identity
  G[0] = Mat3::Identity();
  for (int j = 1; j < kNumJoints; ++j) G[size_t(j)] = G[size_t(body::kParents[size_t(j)])] * R_local[size_t(j)];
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
  for (int j = 1; j < kNumJoints; ++j) R_local[j] = G[size_t(body::kParents[size_t(j)])].transpose() * G[size_t(j)];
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
    case SubNet::ra: set("ra", 18 + 23, 18); break;
    case SubNet::rv:
      set("rv", 72 + 23, 72);
      s.noise = noise_for(c.in, {{0, 72, 0.02f}});
      break;
    // PIP (digest 1.4): every input starts with the 72 IMU values; noise on upstream estimates (TransPose)
    case SubNet::pip_leaf: set("pip_leaf", 72, 15); c.init = InitKind::output; break;
    case SubNet::pip_joint: set("pip_joint", 87, 69); s.noise = noise_for(87, {{72, 15, 0.04f}}); break;
    case SubNet::pip_rot: set("pip_rot", 141, 90); s.noise = noise_for(141, {{72, 69, 0.025f}}); break;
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
  if (e == "pip") return {SubNet::pip_leaf, SubNet::pip_joint, SubNet::pip_rot, SubNet::pip_vel, SubNet::pip_contact};
  if (e == "pnp")
    return {SubNet::pnp_fict, SubNet::pnp_leaf, SubNet::pnp_joint, SubNet::pnp_rot, SubNet::pnp_vel, SubNet::pnp_contact};
  throw Error("--net: '" + e + "' is not one of ra, rv, pip, pnp");
}

namespace {

// the PNP leaf-site trajectory of a clip (root frame), and the fictitious part of the measured
// relative accelerations: fict = R^T (a_i - a_root) - d2/dt2 p_rb (digest 1.5 [derived])
void pnp_leaf_kinematics(const SynthClip& c, std::vector<std::array<float, 15>>& p_rb,
                         std::vector<std::array<float, 15>>& fict) {
  const int T = c.frames;
  p_rb.resize(size_t(T));
  fict.resize(size_t(T));
  std::array<std::vector<Vec3>, 5> p, p_dd;
  for (int t = 0; t < T; ++t) {
    leaf_imu_positions(c.tmpl_imu_pos[size_t(t)], c.tmpl_imu[size_t(t)].R_mb[kRootImu], p_rb[size_t(t)].data());
    for (int i = 0; i < 5; ++i) p[size_t(i)].push_back(vec(&p_rb[size_t(t)][size_t(3 * i)]));
  }
  // the simulator's own second difference (docs/synth.md), so that it cancels exactly
  for (int i = 0; i < 5; ++i) p_dd[size_t(i)] = synth::free_acceleration(p[size_t(i)], c.fps, synth::ImuSimParams{}.acc_smoothing);
  for (int t = 0; t < T; ++t) {
    const ImuFrame& f = c.tmpl_imu[size_t(t)];
    const Mat3 Rt = f.R_mb[kRootImu].transpose();
    for (int i = 0; i < 5; ++i) {
      const Vec3 rel = Rt * (f.acc_m[size_t(i)] - f.acc_m[kRootImu]);
      put(Vec3((rel - p_dd[size_t(i)][size_t(t)]) / kPnpFictScale), &fict[size_t(t)][size_t(3 * i)]);
    }
  }
}

void joints_flat(const std::array<Vec3, body::kNumJoints>& j, float* x69) {
  for (int k = 1; k < body::kNumJoints; ++k) put(j[size_t(k)], x69 + 3 * (k - 1));
}

}  // namespace

Sequence make_sequence(SubNet net, const SynthClip& c) {
  Sequence s;
  s.frames = c.frames;
  const SubNetSpec spec = subnet_spec(net);
  s.x.reserve(size_t(c.frames) * size_t(spec.config.in));
  s.y.reserve(size_t(c.frames) * size_t(spec.config.out));
  std::vector<std::array<float, 15>> p_rb, fict;
  if (net == SubNet::pnp_fict || net == SubNet::pnp_leaf || net == SubNet::pnp_joint) pnp_leaf_kinematics(c, p_rb, fict);
  float imu72[72], j69[69], r90[90], v72[72], buf[108];
  PnpStatic st, prev;
  for (int t = 0; t < c.frames; ++t) {
    const ImuFrame& in = c.tgt_imu[size_t(t)];
    const auto& jr = c.tmpl_joints_r[size_t(t)];
    joints_flat(jr, j69);
    switch (net) {
      case SubNet::ra:
        for (int i = 0; i < kImus; ++i)
          for (int k = 0; k < 3; ++k) {
            s.x.push_back(float(in.acc_m[size_t(i)][k]) / kRaAccScale);
            s.y.push_back(float(c.tmpl_imu[size_t(t)].acc_m[size_t(i)][k]) / kRaAccScale);
          }
        append(s.x, c.tgt_b.data(), 23);
        break;
      case SubNet::rv:
        for (int j = 0; j < body::kNumJoints; ++j)
          for (int k = 0; k < 3; ++k) {
            s.x.push_back(float(c.tmpl_vel_r[size_t(t)][size_t(j)][k]) / kRvVelScale);
            s.y.push_back(float(c.tgt_vel_r[size_t(t)][size_t(j)][k]) / kRvVelScale);
          }
        append(s.x, c.tgt_b.data(), 23);
        break;
      case SubNet::pip_leaf:
      case SubNet::pip_joint:
      case SubNet::pip_rot:
      case SubNet::pip_vel:
      case SubNet::pip_contact: {
        pip_imu_input(in, imu72);
        append(s.x, imu72, 72);
        float leaf[15];
        for (int i = 0; i < 5; ++i) put(jr[size_t(kLeafJoints[size_t(i)])], leaf + 3 * i);
        if (net == SubNet::pip_leaf) {
          append(s.y, leaf, 15);
        } else if (net == SubNet::pip_joint) {
          append(s.x, leaf, 15);
          append(s.y, j69, 69);
        } else {
          append(s.x, j69, 69);
          if (net == SubNet::pip_rot) {
            reduced_r6d(c.R_local[size_t(t)], r90);
            append(s.y, r90, 90);
          } else if (net == SubNet::pip_vel) {
            for (int j = 0; j < body::kNumJoints; ++j) put(Vec3(c.tmpl_vel_r[size_t(t)][size_t(j)] / kPipVelScale), v72 + 3 * j);
            append(s.y, v72, 72);
          } else {
            append(s.y, c.foot_contact[size_t(t)].data(), 2);
          }
        }
        break;
      }
      default: {  // PNP
        pnp_static(in, st);
        const float* leafR = &st.R_sta[0];  // the five leaf orientations, R_sta[0..44]
        if (net == SubNet::pnp_fict) {
          // as at inference: p_rb and v_rb are the previous frame's (PL-A runs before PL-s1)
          const Vec3 w_dot = t ? Vec3((st.w_rr - prev.w_rr) * c.fps) : Vec3::Zero();
          const size_t a = size_t(std::max(t - 1, 0)), b = size_t(std::max(t - 2, 0));
          float v15[15];
          for (int k = 0; k < 15; ++k) v15[k] = float((p_rb[a][size_t(k)] - p_rb[b][size_t(k)]) * c.fps);
          pnp_fict_input(st, w_dot, v15, p_rb[a].data(), buf);
          append(s.x, buf, 108);
          append(s.y, fict[size_t(t)].data(), 15);
        } else if (net == SubNet::pnp_leaf) {
          pnp_dyn_acc(st, fict[size_t(t)].data(), buf);  // the true fictitious part removed
          append(s.x, buf, 15);
          append(s.x, leafR, 45);
          append(s.y, p_rb[size_t(t)].data(), 15);
        } else if (net == SubNet::pnp_joint) {
          append(s.x, leafR, 45);
          append(s.x, p_rb[size_t(t)].data(), 15);
          append(s.y, j69, 69);
        } else if (net == SubNet::pnp_rot) {
          append(s.x, leafR, 45);
          append(s.x, j69, 69);
          reduced_r6d(c.R_local[size_t(t)], r90);
          append(s.y, r90, 90);
        } else {
          append(s.x, st.a_sta.data(), 18);
          append(s.x, st.R_sta.data(), 54);
          put(Vec3(st.w_rr / kPnpGyroScale), buf);
          append(s.x, buf, 3);
          append(s.x, j69, 69);
          if (net == SubNet::pnp_vel) {
            for (int j = 0; j < body::kNumJoints; ++j) put(Vec3(c.tmpl_vel_r[size_t(t)][size_t(j)] / kPnpVelScale), v72 + 3 * j);
            append(s.y, v72, 72);
          } else {
            append(s.y, c.foot_contact[size_t(t)].data(), 2);
          }
        }
        prev = st;
        break;
      }
    }
  }
  return s;
}

std::vector<std::string> synth_files(const std::string& folder, const char* split) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path root = folder;
  std::string want = split;
  if (!fs::exists(root / "manifest.json", ec) && fs::exists(root.parent_path() / "manifest.json", ec) &&
      (root.filename() == "train" || root.filename() == "val" || root.filename() == "test")) {
    want = root.filename().string();
    root = root.parent_path();
  }
  const fs::path manifest = root / "manifest.json";
  if (!fs::exists(manifest, ec)) {
    const fs::path sub = root / split;
    return npz_files(fs::is_directory(sub, ec) ? sub.string() : folder);
  }
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(io::TextFile::load(manifest.string()).content());
  } catch (const nlohmann::json::exception& e) {
    throw Error(manifest.string() + ": not valid JSON: " + e.what());
  }
  if (!j.value("complete", true))
    throw Error(manifest.string() + ": complete: false (the synthesis was interrupted); run psp synth again into a new folder");
  std::vector<std::string> f;
  for (const auto& e : j.value("sequences", nlohmann::json::array())) {
    if (e.value("split", std::string()) != want) continue;
    const fs::path p = root / e.value("npz", std::string());
    if (!fs::exists(p, ec)) throw Error(manifest.string() + ": lists " + p.string() + ", which is missing");
    f.push_back(p.string());
  }
  std::sort(f.begin(), f.end());
  return f;
}

std::vector<std::string> npz_files(const std::string& dir) {
  std::vector<std::string> f;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return f;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".npz") f.push_back(e.path().string());
  std::sort(f.begin(), f.end());
  return f;
}

}  // namespace psp::nn
