#include "io/smpl_npz.h"

#include <map>

#include "body/kinematics.h"
#include "core/error.h"
#include "io/npz.h"

namespace psp::io {

namespace {
const Mat3 kZupToYup = (Mat3() << 1, 0, 0, 0, 0, 1, 0, -1, 0).finished();  // field_survey 4.2

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

std::string text_value(const NpyArray& a) {  // numpy '<U..' (UTF-32) or '|S..' scalar / uint8 array
  std::string out;
  if (a.dtype.rfind("<U", 0) == 0) {
    for (size_t i = 0; i + 3 < a.bytes.size(); i += 4)
      if (a.bytes[i]) out.push_back(char(a.bytes[i]));
  } else {
    for (unsigned char c : a.bytes)
      if (c) out.push_back(char(c));
  }
  return out;
}
}  // namespace

bool is_amass_motion_name(const std::string& f) {
  return ends_with(f, "_poses.npz") || ends_with(f, "_stageii.npz");
}

body::Motion read_smpl_npz_motion(const std::string& path, const SmplNpzParams& p,
                                  SmplNpzInfo* info) {
  std::map<std::string, NpyArray> a;
  for (auto& x : read_npz(path)) a[x.name] = std::move(x);
  if (!a.count("poses"))
    throw Error(path + ": poses: missing (an SMPL / AMASS motion has poses N x 72, 156 or 165)");
  if (!a.count("trans")) throw Error(path + ": trans: missing (N x 3)");
  const NpyArray& P = a["poses"];
  if (P.shape.size() != 2 || (P.shape[1] != 72 && P.shape[1] != 156 && P.shape[1] != 165))
    throw Error(path +
                ": poses: shape must be N x 72 (SMPL), N x 156 (SMPL+H) or N x 165 (SMPL-X)");
  const std::vector<double> poses = npy_doubles(P, path), trans = npy_doubles(a["trans"], path);
  const long n = P.shape[0], width = P.shape[1];
  if (a["trans"].shape.size() != 2 || a["trans"].shape[0] != n || a["trans"].shape[1] != 3)
    throw Error(path + ": trans: shape must be " + std::to_string(n) + " x 3 (as poses)");
  if (n < 1) throw Error(path + ": poses: no frames");
  double fps = 0;
  for (const char* k : {"mocap_framerate", "mocap_frame_rate", "fps"})  // SMPL+H, SMPL-X, others
    if (a.count(k) && fps == 0) {
      const auto v = npy_doubles(a[k], path);
      if (v.size() != 1 || !(v[0] >= 1 && v[0] <= 2000))
        throw Error(path + ": " + k + ": one rate within 1-2000 per second expected");
      fps = v[0];
    }
  if (fps == 0)
    throw Error(path + ": mocap_framerate: missing (also looked for mocap_frame_rate and fps)");
  bool z_up = true;
  if (a.count("up_axis")) {
    const std::string up = text_value(a["up_axis"]);
    if (up != "y" && up != "z")
      throw Error(path + ": up_axis: expected 'y' or 'z', got '" + up + "'");
    z_up = up == "z";
  }
  body::Motion m;
  m.fps = fps;
  m.shape = p.body ? *p.body : body::template_body();
  m.resize(int(n));
  for (long t = 0; t < n; ++t) {
    const double* w = &poses[size_t(t * width)];
    Mat3* R = m.frame(int(t));
    for (int j = 0; j < body::kNumJoints; ++j) {
      const bool have = j < 22 || width == 72;  // SMPL+H / X joints 22.. are jaw, eyes, fingers
      R[j] = have ? so3_exp(Vec3(w[3 * j], w[3 * j + 1], w[3 * j + 2])) : Mat3::Identity();
      if (!R[j].allFinite())
        throw Error(path + ": poses: frame " + std::to_string(t) + " is not finite");
    }
    Vec3 r(trans[size_t(t) * 3], trans[size_t(t) * 3 + 1], trans[size_t(t) * 3 + 2]);
    if (z_up) R[0] = kZupToYup * R[0], r = kZupToYup * r;
    m.root_w[size_t(t)] = r;
  }
  if (z_up && p.fit_floor) {  // pelvis height: the floor from the feet (J0 is unknown)
    double lo = 1e30;
    body::FkFrame fk;
    for (int t = 0; t < int(n); ++t) {
      body::forward_kinematics(m.shape, m.frame(t), m.root_w[size_t(t)], fk);
      for (const Vec3& q : body::foot_points_w(m.shape, fk)) lo = std::min(lo, q.y());
    }
    for (Vec3& r : m.root_w) r.y() -= lo;
  }
  if (info) {
    info->source_joints = width / 3;
    info->source_fps = fps;
    info->z_up = z_up;
    info->gender = a.count("gender") ? text_value(a["gender"]) : "";
    info->time_s = a.count("time") ? npy_doubles(a["time"], path) : std::vector<double>();
    if (!info->time_s.empty() && long(info->time_s.size()) != n)
      throw Error(path + ": time: expected " + std::to_string(n) + " values (one per frame)");
  }
  return m;
}

std::optional<body::BodySpec> smpl_npz_wearer(const std::map<std::string, NpyArray>& a,
                                              const std::string& path) {
  if (!a.count("height")) return std::nullopt;
  body::BodySpec s;
  s.height_m = npy_doubles(a.at("height"), path).at(0);
  if (a.count("age")) s.age = npy_doubles(a.at("age"), path).at(0);
  if (a.count("gender") &&
      !a.at("gender").bytes.empty())  // "female" / "male" (AMASS), or one byte 'f' / 'm' (before)
    s.sex = a.at("gender").bytes[0] == 'f' ? 'f' : 'm';
  std::string err;
  if (!s.validate(&err)) throw Error(path + ": height / age / gender: " + err);
  return s;
}

std::optional<body::BodySpec> smpl_npz_wearer(const std::string& path) {
  std::map<std::string, NpyArray> a;
  for (auto& x : read_npz(path)) a[x.name] = std::move(x);
  return smpl_npz_wearer(a, path);
}

void write_smpl_npz(const std::string& path, const body::Motion& m, const body::UserBody& b,
                    const body::BodySpec& spec, std::vector<NpyArray> extra) {
  const std::int64_t n = m.n_frames();
  std::vector<float> poses, trans, bl(b.b.begin(), b.b.end());
  poses.reserve(size_t(n) * 72), trans.reserve(size_t(n) * 3);
  for (int t = 0; t < n; ++t) {
    for (int j = 0; j < body::kNumJoints; ++j) {
      const Vec3 w = so3_log(m.R_local[size_t(t) * body::kNumJoints + size_t(j)]);
      poses.insert(poses.end(), {float(w.x()), float(w.y()), float(w.z())});
    }
    const Vec3& r = m.root_w[size_t(t)];
    trans.insert(trans.end(), {float(r.x()), float(r.y()), float(r.z())});
  }
  std::vector<NpyArray> arrays = {
      npy_f32("poses", poses, {n, 72}), npy_f32("trans", trans, {n, 3}),
      // AMASS's layout: a 0-d rate, gender as a string, betas (a placeholder:
      // PSP fits no SMPL shape, the body is in height / bone_lengths)
      npy_f32("mocap_framerate", {float(m.fps)}, {}),
      npy_f32("betas", std::vector<float>(16, 0.f), {16}),
      npy_f32("height", {float(b.shape.height)}, {1}), npy_f32("bone_lengths", bl, {23}),
      npy_f32("age", {float(spec.age)}, {1}),
      npy_str("gender", spec.sex == 'f'   ? "female"
                        : spec.sex == 'm' ? "male"
                                          : "neutral"),
      npy_u8("up_axis", {std::uint8_t('y')}, {1})};
  for (auto& e : extra) arrays.push_back(std::move(e));
  write_npz(path, arrays);
}

}  // namespace psp::io
