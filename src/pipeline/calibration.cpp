#include "pipeline/calibration.h"

#include <fmt/format.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "body/imu_sites.h"
#include "core/error.h"
#include "core/field_check.h"
#include "core/percentile.h"
#include "core/text_reader.h"
#include "io/imu_recording.h"

namespace psp::pipeline {

namespace {

const Vec3 kGravityUp_m(0, 9.81, 0);  // what a still accelerometer reads, expressed in M
constexpr double kRadToDeg = 180.0 / M_PI;

}  // namespace

Mat3 mean_orientation(const std::vector<RawImuFrame>& f, int sensor, int b, int e,
                      Stillness* still) {
  Mat3 sum = Mat3::Zero();
  for (int t = b; t < e; ++t) sum += f[size_t(t)].R_is[size_t(sensor)];
  const Mat3 mean = nearest_rotation(sum);
  std::vector<double> dev;
  dev.reserve(size_t(std::max(0, e - b)));
  for (int t = b; t < e; ++t)
    dev.push_back(geodesic_angle(mean, f[size_t(t)].R_is[size_t(sensor)]) * kRadToDeg);
  if (still && !dev.empty()) {
    std::sort(dev.begin(), dev.end());
    still->p95_deg = dev[percentile_index(dev.size(), 95)];
    still->max_deg = dev.back();
  }
  return mean;
}

namespace {

// the stillness of a segment is its 95th percentile (the limit) and its largest deviation (told)
Mat3 mean_rotation(const std::vector<RawImuFrame>& f, int sensor, int b, int e, double* worst_deg,
                   double* worst_max_deg = nullptr) {
  Stillness st;
  const Mat3 mean = mean_orientation(f, sensor, b, e, &st);
  *worst_deg = std::max(*worst_deg, st.p95_deg);
  if (worst_max_deg) *worst_max_deg = std::max(*worst_max_deg, st.max_deg);
  return mean;
}

void check_segment(const char* what, int b, int e, int n) {
  if (b < 0 || e > n || e - b < 1)
    throw Error(fmt::format(
        "calibration: the {} segment [{}, {}) is empty or outside the {} frames", what, b, e, n));
}

}  // namespace

Mat3 calibration_pose_bone(int sensor, bool npose) {
  return npose ? body::npose_bone(sensor) : Mat3::Identity();
}

bool CalibrationParams::validate(std::string* error) const {
  return FieldCheck(error)
      .need(reference >= 0 && reference < kImus, "reference", reference, "a sensor index 0-5")
      .need(max_motion_deg > 0, "max_motion_deg", max_motion_deg, "> 0")
      .need(R_m_ref.allFinite() && std::abs(R_m_ref.determinant() - 1) <= 1e-6,
            "R_m_ref (determinant)", R_m_ref.determinant(), "a rotation (determinant 1)")
      .ok();
}

void align_world(Calibration& c, const std::vector<RawImuFrame>& f, int a0, int a1,
                 const CalibrationParams& p) {
  std::string err;
  if (!p.validate(&err)) throw Error("calibration: " + err);
  check_segment("alignment", a0, a1, int(f.size()));
  // step 1 (digest 6.3): R_MS = R_MI R_IS = known for the reference  =>  R_MI = R_m_ref R_IS^T;
  // 6-axis sensors: each its own, all held together
  double motion = 0;
  for (int i = 0; i < kImus; ++i) {
    const int ref = p.per_sensor ? i : p.reference;
    if (!p.per_sensor && i > 0) {
      c.R_mi[size_t(i)] = c.R_mi[0];
      continue;
    }
    double m = 0;
    c.R_mi[size_t(i)] = p.R_m_ref * mean_rotation(f, ref, a0, a1, &m).transpose();
    if (m > p.max_motion_deg)
      throw Error(fmt::format(
          "calibration: sensor {} moved {:.1f} deg during the alignment (limit {:.1f}): "
          "hold {} still against the body's axes and retry",
          kImuNames[size_t(ref)], m, p.max_motion_deg, p.per_sensor ? "the sensors" : "it"));
    motion = std::max(motion, m);
  }
  c.motion_deg = std::max(c.motion_deg, motion);
}

void calibrate_offsets(Calibration& c, const std::vector<RawImuFrame>& f, int t0, int t1,
                       const CalibrationParams& p) {
  check_segment("T-pose", t0, t1, int(f.size()));
  // step 2: the pose's known bones R_MB  =>  R_SB = (R_MI R_IS)^T R_MB (T-pose: R_MB = I)
  for (int i = 0; i < kImus; ++i) {
    double m = 0;
    c.R_sb[size_t(i)] = (c.R_mi[size_t(i)] * mean_rotation(f, i, t0, t1, &m)).transpose() *
                        calibration_pose_bone(i, p.npose);
    if (m > p.max_motion_deg)
      throw Error(fmt::format(
          "calibration: sensor {} moved {:.1f} deg during the calibration pose (limit {:.1f}): "
          "stand still in the {}-pose and retry",
          kImuNames[size_t(i)], m, p.max_motion_deg, p.npose ? "N" : "T"));
    c.motion_deg = std::max(c.motion_deg, m);
  }
}

Calibration calibrate(const std::vector<RawImuFrame>& f, int a0, int a1, int t0, int t1,
                      const CalibrationParams& p) {
  Calibration c;
  align_world(c, f, a0, a1, p);
  calibrate_offsets(c, f, t0, t1, p);
  return c;
}

double heading_reset(Calibration& c, const RawImuFrame& f, bool npose) {
  double worst = 0;
  for (int i = 0; i < kImus; ++i) {
    const Mat3 R_mb = c.R_mi[size_t(i)] * f.R_is[size_t(i)] * c.R_sb[size_t(i)];
    const Mat3 C =
        calibration_pose_bone(i, npose) * R_mb.transpose();  // the correction, on the left
    const double yaw = twist_angle(C, Vec3::UnitY());
    c.R_mi[size_t(i)] = axis_rotation(1, yaw) * c.R_mi[size_t(i)];
    worst = std::max(worst, std::abs(yaw) * kRadToDeg);
  }
  return worst;
}

ImuFrame apply_calibration(const Calibration& c, const RawImuFrame& f) {
  ImuFrame o;
  for (int i = 0; i < kImus; ++i) {
    const Mat3 R_ms = c.R_mi[size_t(i)] * f.R_is[size_t(i)];
    o.R_mb[size_t(i)] = R_ms * c.R_sb[size_t(i)];
    switch (f.acc_kind[size_t(i)]) {
      case AccKind::free_i:
        o.acc_m[size_t(i)] = c.R_mi[size_t(i)] * f.acc_s[size_t(i)];
        break;
      case AccKind::free_s:
        o.acc_m[size_t(i)] = R_ms * f.acc_s[size_t(i)];
        break;
      default:
        o.acc_m[size_t(i)] = R_ms * f.acc_s[size_t(i)] - kGravityUp_m;  // specific force in S
    }
    o.gyro_m[size_t(i)] = R_ms * f.gyro_s[size_t(i)];
  }
  return o;
}

RawImuFrame raw_from_calibrated(const Calibration& c, const ImuFrame& f) {
  RawImuFrame r;
  for (int i = 0; i < kImus; ++i) {
    const Mat3 R_ms = f.R_mb[size_t(i)] * c.R_sb[size_t(i)].transpose();
    r.R_is[size_t(i)] = c.R_mi[size_t(i)].transpose() * R_ms;
    r.acc_s[size_t(i)] = R_ms.transpose() * (f.acc_m[size_t(i)] + kGravityUp_m);
    r.gyro_s[size_t(i)] = R_ms.transpose() * f.gyro_m[size_t(i)];
  }
  return r;
}

std::vector<RawImuFrame> raw_frames(const io::ImuRecording& r) {
  std::vector<RawImuFrame> raw(r.frames.size());
  for (size_t t = 0; t < raw.size(); ++t)
    raw[t] = {r.frames[t].R_mb, r.frames[t].acc_m, r.frames[t].gyro_m, {}};
  return raw;
}

void calibrate_recording(const Calibration& c, io::ImuRecording& rec) {
  if (rec.calibrated)
    throw Error("calibration: the recording is calibrated already (calibrated = 1)");
  for (auto& f : rec.frames) f = apply_calibration(c, RawImuFrame{f.R_mb, f.acc_m, f.gyro_m, {}});
  rec.calibrated = true;
}

io::ImuRecording read_calibrated_recording(const std::string& path,
                                           const std::string& calibration_path) {
  io::ImuRecording rec = io::read_imu_recording(path);
  if (!calibration_path.empty()) {  // raw sensors: into M first (digest 6.3)
    if (rec.calibrated)
      throw Error(path + ": calibrated: already calibrated; --calibration is for raw recordings");
    calibrate_recording(load_calibration(calibration_path), rec);
  }
  if (!rec.calibrated)
    throw Error(path + ": raw sensors: run psp calibrate and pass --calibration CAL.json");
  return rec;
}

namespace {
nlohmann::json mat_json(const Mat3& R) {
  return {{R(0, 0), R(0, 1), R(0, 2)}, {R(1, 0), R(1, 1), R(1, 2)}, {R(2, 0), R(2, 1), R(2, 2)}};
}
// a 3 x 3 rotation (issue 16: zero, skewed and 4 x 4 matrices were accepted and the root travelled
// 1e4-1e19 m); the saved files have 9 significant digits, so 1e-4 is far beyond rounding
Mat3 json_mat(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3)
    throw Error(where + ": a 3 x 3 rotation matrix (3 rows) expected");
  Mat3 R;
  for (int r = 0; r < 3; ++r) {
    if (!j[size_t(r)].is_array() || j[size_t(r)].size() != 3)
      throw Error(where + ": row " + std::to_string(r) + ": 3 numbers expected");
    for (int k = 0; k < 3; ++k) R(r, k) = j[size_t(r)][size_t(k)].get<double>();
  }
  if (!R.allFinite() || (R.transpose() * R - Mat3::Identity()).norm() > 1e-4 ||
      !(R.determinant() > 0))
    throw Error(where + ": not a rotation matrix (R^T R must be I and det R = +1)");
  return R;
}
}  // namespace

void save_calibration(const std::string& path, const Calibration& c) {
  nlohmann::json j;
  j["format"] = "psp-calibration-1";
  for (int i = 0; i < kImus; ++i) {
    j["R_mi"][kImuNames[size_t(i)]] = mat_json(c.R_mi[size_t(i)]);
    j["R_sb"][kImuNames[size_t(i)]] = mat_json(c.R_sb[size_t(i)]);
  }
  j["motion_deg"] = c.motion_deg;
  write_text_file(path, j.dump(2) + "\n");
}

Calibration load_calibration(const std::string& path) {
  Calibration c;
  std::string field = "R_mi";
  try {
    const nlohmann::json j = nlohmann::json::parse(TextFile::load(path).content());
    const nlohmann::json& mi = j.at("R_mi");
    for (int i = 0; i < kImus; ++i) {  // one matrix for all (format 1) or one per sensor
      field = std::string("R_mi.") + kImuNames[size_t(i)];
      c.R_mi[size_t(i)] =
          json_mat(mi.is_array() ? mi : mi.at(kImuNames[size_t(i)]), path + ": " + field);
      field = std::string("R_sb.") + kImuNames[size_t(i)];
      c.R_sb[size_t(i)] = json_mat(j.at("R_sb").at(kImuNames[size_t(i)]), path + ": " + field);
    }
    c.motion_deg = j.value("motion_deg", 0.0);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": " + field + ": " + e.what());
  }
  return c;
}

}  // namespace psp::pipeline
