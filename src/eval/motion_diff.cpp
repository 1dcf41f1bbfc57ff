#include "eval/motion_diff.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.h"
#include "io/npz.h"

namespace psp::eval {

namespace {
const io::NpyArray& key(const std::vector<io::NpyArray>& arrays, const std::string& path, const std::string& name) {
  for (const auto& a : arrays)
    if (a.name == name) {
      if (a.dtype != "<f4") throw Error(path + ": " + name + ": expected float32, got " + a.dtype);
      return a;
    }
  throw Error(path + ": " + name + ": missing");
}
std::vector<float> floats(const io::NpyArray& a) {
  std::vector<float> v(a.bytes.size() / 4);
  std::memcpy(v.data(), a.bytes.data(), v.size() * 4);
  return v;
}
}  // namespace

SmplMotion read_smpl_npz(const std::string& path) {
  const std::vector<io::NpyArray> arrays = io::read_npz(path);
  const std::vector<float> poses = floats(key(arrays, path, "poses")), trans = floats(key(arrays, path, "trans"));
  SmplMotion m;
  for (const auto& a : arrays)
    if (a.name == "mocap_framerate") m.fps = floats(key(arrays, path, "mocap_framerate")).at(0);
  const size_t n = trans.size() / 3;
  if (poses.size() != n * 72) throw Error(path + ": poses: expected " + std::to_string(n) + " x 72 (as trans), got " + std::to_string(poses.size()) + " values");
  m.R_local.resize(n), m.trans.resize(n), m.time_s.resize(n);
  bool has_time = false;
  for (const auto& a : arrays) has_time |= a.name == "time";
  const std::vector<float> t = has_time ? floats(key(arrays, path, "time")) : std::vector<float>();
  if (has_time && t.size() != n) throw Error(path + ": time: expected " + std::to_string(n) + " values");
  for (size_t f = 0; f < n; ++f) {
    for (int j = 0; j < body::kNumJoints; ++j) {
      const float* w = &poses[f * 72 + size_t(j) * 3];
      m.R_local[f][size_t(j)] = so3_exp(Vec3(w[0], w[1], w[2]));
    }
    m.trans[f] = Vec3(trans[f * 3], trans[f * 3 + 1], trans[f * 3 + 2]);
    m.time_s[f] = has_time ? t[f] : double(f) / m.fps;
  }
  return m;
}

MotionDiff diff_motions(const SmplMotion& a, const SmplMotion& b, const std::vector<std::pair<double, double>>& exclude) {
  MotionDiff d;
  std::vector<double> per_frame;
  double root_sum = 0;
  for (size_t f = 0; f < a.R_local.size(); ++f) {
    const double t = a.time_s[f];
    bool skip = false;
    for (const auto& [t0, t1] : exclude) skip |= t >= t0 && t < t1;
    const long k = std::lround(t * b.fps);
    if (skip || k < 0 || k >= long(b.R_local.size())) continue;
    double sum = 0;
    for (int j = 0; j < body::kNumJoints; ++j) sum += geodesic_angle(a.R_local[f][size_t(j)], b.R_local[size_t(k)][size_t(j)]);
    per_frame.push_back(sum / body::kNumJoints * 180 / M_PI);
    const double r = (a.trans[f] - b.trans[size_t(k)]).norm() * 100;
    root_sum += r;
    d.root_max_cm = std::max(d.root_max_cm, r);
  }
  d.frames = long(per_frame.size());
  if (per_frame.empty()) return d;
  for (double v : per_frame) d.mean_deg += v / double(per_frame.size());
  d.root_mean_cm = root_sum / double(per_frame.size());
  std::sort(per_frame.begin(), per_frame.end());
  d.p95_deg = per_frame[std::min(per_frame.size() - 1, per_frame.size() * 95 / 100)];
  d.max_deg = per_frame.back();
  return d;
}

}  // namespace psp::eval
