#include "io/imu_recording.h"

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <map>

#include "core/error.h"
#include "core/text_reader.h"
#include "io/npz.h"

namespace psp::io {

namespace {

const auto& kSensorNames = kImuNames;  // the CSV sensor names

constexpr double kRate = 60, kRateTolerance = 0.02;
const char* const kFields[12] = {"time", "sensor", "qw", "qx", "qy", "qz",
                                 "ax",   "ay",     "az", "gx", "gy", "gz"};

void check_rate(const std::string& path, double fps) {
  if (!(std::abs(fps - kRate) <= kRate * kRateTolerance))
    throw Error(fmt::format(
        "{}: fps: {:.4g} Hz; the networks run at 60 Hz (resample the recording first)", path, fps));
}

Mat3 from_quat(double w, double x, double y, double z, const std::string& where) {
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  if (!std::isfinite(n))
    return Mat3::Constant(std::nan(""));  // a NaN sample: kept, held downstream
  if (std::abs(n - 1) > 0.05)
    throw Error(where + ": quaternion norm " + fmt::format("{:.3f}", n) + " is not 1");
  return Quat(w / n, x / n, y / n, z / n).toRotationMatrix();
}

// ground truth and the wearer are not sensor samples: a non-finite or absurd value there is a
// corrupt file (a NaN gt_pose seeded the tracker with NaN), refused naming field and frame
void require_finite(const std::vector<double>& v, size_t per_frame, double limit,
                    const std::string& path, const char* field) {
  for (size_t i = 0; i < v.size(); ++i)
    if (!(std::abs(v[i]) <= limit))
      throw Error(fmt::format("{}: {}[{}]: {} is not a finite value within +-{:g}", path, field,
                              i / per_frame, v[i], limit));
}

std::vector<double> doubles(const NpyArray& a, const std::string& path,
                            std::vector<std::int64_t> shape_tail) {
  if (a.shape.size() != shape_tail.size() + 1 ||
      !std::equal(shape_tail.begin(), shape_tail.end(), a.shape.begin() + 1)) {
    std::string want = "N";
    for (auto d : shape_tail) want += " x " + std::to_string(d);
    throw Error(path + ": " + a.name + ": shape must be " + want);
  }
  return npy_doubles(a, path);
}

ImuRecording read_npz_recording(const std::string& path) {
  std::map<std::string, NpyArray> a;
  for (auto& x : read_npz(path)) a[x.name] = std::move(x);
  for (const char* k : {"fps", "ori", "acc", "gyro"})
    if (!a.count(k))
      throw Error(path + ": " + k + ": missing (keys: fps, ori, acc, gyro; docs/recording.md)");
  ImuRecording r;
  const auto fps = doubles(a["fps"], path, {});
  if (fps.size() != 1) throw Error(path + ": fps: one value expected");
  r.fps = fps[0];
  check_rate(path, r.fps);
  const auto ori = doubles(a["ori"], path, {6, 4}), acc = doubles(a["acc"], path, {6, 3}),
             gyr = doubles(a["gyro"], path, {6, 3});
  const size_t n = ori.size() / 24;
  if (acc.size() / 18 != n || gyr.size() / 18 != n)
    throw Error(path + ": ori, acc and gyro have different frame counts");
  if (n < 1) throw Error(path + ": no frames");
  r.frames.resize(n);
  for (size_t t = 0; t < n; ++t)
    for (int i = 0; i < kImus; ++i) {
      const double* q = &ori[t * 24 + size_t(i) * 4];
      ImuFrame& f = r.frames[t];
      f.R_mb[size_t(i)] =
          from_quat(q[0], q[1], q[2], q[3], fmt::format("{}: ori[{}][{}]", path, t, i));
      f.acc_m[size_t(i)] = Vec3(acc[t * 18 + size_t(i) * 3], acc[t * 18 + size_t(i) * 3 + 1],
                                acc[t * 18 + size_t(i) * 3 + 2]);
      f.gyro_m[size_t(i)] = Vec3(gyr[t * 18 + size_t(i) * 3], gyr[t * 18 + size_t(i) * 3 + 1],
                                 gyr[t * 18 + size_t(i) * 3 + 2]);
      r.nan_samples += !sample_finite(f, i);
    }
  if (a.count("gt_pose")) {
    const auto p = doubles(a["gt_pose"], path, {24, 3});
    if (p.size() / 72 != n) throw Error(path + ": gt_pose: frame count differs from ori");
    require_finite(p, 72, 1e3, path, "gt_pose");
    r.gt_pose.resize(n);
    for (size_t t = 0; t < n; ++t)
      for (int j = 0; j < body::kNumJoints; ++j)
        r.gt_pose[t][size_t(j)] =
            so3_exp(Vec3(p[t * 72 + size_t(j) * 3], p[t * 72 + size_t(j) * 3 + 1],
                         p[t * 72 + size_t(j) * 3 + 2]));
  }
  if (a.count("calibrated")) {
    if (a["calibrated"].dtype != "|u1" || a["calibrated"].bytes.size() != 1)
      throw Error(path + ": calibrated: one uint8 (0 or 1) expected");
    r.calibrated = a["calibrated"].bytes[0] != 0;
  }
  if (a.count("height_m")) {
    const auto h = doubles(a["height_m"], path, {});
    if (h.size() != 1 || !(h[0] >= 0.4 && h[0] <= 2.5))
      throw Error(path + ": height_m: one stature in metres (0.4-2.5) expected");
    r.height_m = h[0];
  }
  if (a.count("age")) {
    const auto g = doubles(a["age"], path, {});
    if (g.size() != 1 || !(g[0] <= 120))
      throw Error(path + ": age: one value in years (< 0: unknown) expected");
    r.age = g[0];
  }
  if (a.count("sex")) {
    if (a["sex"].dtype != "|u1" || a["sex"].bytes.size() != 1)
      throw Error(path + ": sex: one uint8 ('m' or 'f') expected");
    r.sex = char(a["sex"].bytes[0]);
    if (r.sex != 'm' && r.sex != 'f') throw Error(path + ": sex: 'm' or 'f' expected");
  }
  if (a.count("gt_trans")) {
    const auto p = doubles(a["gt_trans"], path, {3});
    if (p.size() / 3 != n) throw Error(path + ": gt_trans: frame count differs from ori");
    require_finite(p, 3, 1e5, path, "gt_trans");
    for (size_t t = 0; t < n; ++t) r.gt_trans.push_back(Vec3(p[t * 3], p[t * 3 + 1], p[t * 3 + 2]));
  }
  return r;
}

ImuRecording read_csv_recording(const std::string& path) {
  const TextFile file = TextFile::load(path);
  std::vector<std::string_view> tok;
  if (file.n_lines() < 1) throw Error(path + ": empty");
  const std::string header = "time,sensor,qw,qx,qy,qz,ax,ay,az,gx,gy,gz";
  if (std::string(file.line(0)).rfind(header, 0) != 0)
    throw Error(path + ":1: header: expected \"" + header + "\"");
  ImuRecording r;
  std::vector<double> times;
  std::array<bool, kImus> seen{};
  int in_frame = 0;
  double frame_time = 0;
  auto finish_frame = [&](int line) {
    for (int i = 0; i < kImus; ++i)
      if (!seen[size_t(i)])
        throw Error(fmt::format("{}:{}: sensor: {} missing at time {}", path, line,
                                kSensorNames[size_t(i)], frame_time));
  };
  for (int ln = 1; ln < file.n_lines(); ++ln) {
    std::string_view line = file.line(ln);
    if (line.empty()) continue;
    tok.clear();
    size_t p = 0;
    while (true) {
      const size_t c = line.find(',', p);
      tok.push_back(line.substr(p, c == std::string_view::npos ? std::string_view::npos : c - p));
      if (c == std::string_view::npos) break;
      p = c + 1;
    }
    const std::string where = fmt::format("{}:{}", path, ln + 1);
    if (tok.size() != 12)
      throw Error(where + ": " + std::to_string(tok.size()) + " fields (12 expected)");
    double v[12];
    for (int k = 0; k < 12; ++k) {
      if (k == 1) continue;
      std::string_view t = tok[size_t(k)];
      if (t == "nan" || t == "NaN" || t == "") {
        v[k] = std::nan("");
        continue;
      }
      if (!parse_double(t, v[k]))
        throw Error(where + ": " + kFields[k] + ": not a number: " + printable(t));
    }
    if (!std::isfinite(v[0])) throw Error(where + ": time: not a number");
    int sensor = -1;
    for (int i = 0; i < kImus; ++i)
      if (tok[1] == kSensorNames[size_t(i)]) sensor = i;
    if (sensor < 0)
      throw Error(where + ": sensor: unknown name " + printable(tok[1]) +
                  " (left_forearm, ..., pelvis)");
    if (in_frame == 0 || v[0] != frame_time) {
      if (in_frame) finish_frame(ln + 1);
      if (!times.empty() && !(v[0] > frame_time)) throw Error(where + ": time: not increasing");
      frame_time = v[0];
      times.push_back(v[0]);
      r.frames.emplace_back();
      seen = {};
      in_frame = 1;
    }
    if (seen[size_t(sensor)])
      throw Error(where + ": sensor: " + std::string(tok[1]) + " twice at time " +
                  fmt::format("{}", v[0]));
    seen[size_t(sensor)] = true;
    ImuFrame& f = r.frames.back();
    f.R_mb[size_t(sensor)] = from_quat(v[2], v[3], v[4], v[5], where + ": quaternion");
    f.acc_m[size_t(sensor)] = Vec3(v[6], v[7], v[8]);
    f.gyro_m[size_t(sensor)] = Vec3(v[9], v[10], v[11]);
    r.nan_samples += !sample_finite(f, sensor);
  }
  if (r.frames.empty()) throw Error(path + ": no frames");
  finish_frame(file.n_lines());
  if (times.size() >= 2) {
    r.fps = double(times.size() - 1) / (times.back() - times.front());
    check_rate(path, r.fps);
    r.fps = kRate;
  }
  return r;
}

}  // namespace

ImuRecording read_imu_recording(const std::string& path) {
  const std::string ext = path.size() >= 4 ? to_lower(path.substr(path.size() - 4)) : "";
  if (ext == ".npz") return read_npz_recording(path);
  if (ext == ".csv") return read_csv_recording(path);
  throw Error(path + ": unknown recording type (.npz or .csv; docs/recording.md)");
}

void write_imu_recording_npz(const std::string& path, const ImuRecording& r) {
  const std::int64_t n = std::int64_t(r.frames.size());
  std::vector<float> ori, acc, gyr;
  for (const auto& f : r.frames)
    for (int i = 0; i < kImus; ++i) {
      const Quat q(f.R_mb[size_t(i)]);
      ori.insert(ori.end(), {float(q.w()), float(q.x()), float(q.y()), float(q.z())});
      for (int k = 0; k < 3; ++k) acc.push_back(float(f.acc_m[size_t(i)][k]));
      for (int k = 0; k < 3; ++k) gyr.push_back(float(f.gyro_m[size_t(i)][k]));
    }
  std::vector<NpyArray> a = {npy_f32("fps", {float(r.fps)}, {1}), npy_f32("ori", ori, {n, 6, 4}),
                             npy_f32("acc", acc, {n, 6, 3}), npy_f32("gyro", gyr, {n, 6, 3})};
  if (!r.gt_pose.empty()) {
    std::vector<float> p;
    for (const auto& pose : r.gt_pose)
      for (const Mat3& R : pose) {
        const Vec3 w = so3_log(R);
        p.insert(p.end(), {float(w.x()), float(w.y()), float(w.z())});
      }
    a.push_back(npy_f32("gt_pose", p, {n, 24, 3}));
  }
  if (!r.calibrated) a.push_back(npy_u8("calibrated", {0}, {1}));
  if (r.height_m > 0) a.push_back(npy_f32("height_m", {float(r.height_m)}, {1}));
  if (r.age >= 0) a.push_back(npy_f32("age", {float(r.age)}, {1}));
  if (r.sex) a.push_back(npy_u8("sex", {std::uint8_t(r.sex)}, {1}));
  if (!r.gt_trans.empty()) {
    std::vector<float> p;
    for (const Vec3& v : r.gt_trans) p.insert(p.end(), {float(v.x()), float(v.y()), float(v.z())});
    a.push_back(npy_f32("gt_trans", p, {n, 3}));
  }
  write_npz(path, a);
}

void write_imu_recording_csv(const std::string& path, const ImuRecording& r) {
  std::string s = "time,sensor,qw,qx,qy,qz,ax,ay,az,gx,gy,gz\n";
  for (size_t t = 0; t < r.frames.size(); ++t)
    for (int i = 0; i < kImus; ++i) {
      const ImuFrame& f = r.frames[t];
      const Quat q(f.R_mb[size_t(i)]);
      const Vec3 &a = f.acc_m[size_t(i)], &g = f.gyro_m[size_t(i)];
      s += fmt::format(
          "{:.6f},{},{:.7f},{:.7f},{:.7f},{:.7f},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f}\n",
          double(t) / r.fps, kSensorNames[size_t(i)], q.w(), q.x(), q.y(), q.z(), a.x(), a.y(),
          a.z(), g.x(), g.y(), g.z());
    }
  write_text_file(path, s);
}

std::optional<body::BodySpec> recorded_wearer(const ImuRecording& r) {
  if (!(r.height_m > 0)) return std::nullopt;
  return body::BodySpec{r.height_m, r.age, r.sex ? r.sex : 'm'};
}

}  // namespace psp::io
