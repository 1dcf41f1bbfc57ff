#include "live/live_calibration.h"

#include <fmt/format.h>

#include "core/error.h"
#include "core/field_check.h"

namespace psp::live {

namespace {
constexpr double kDeg = M_PI / 180;
const Vec3 kUp(0, 1, 0);

// extends the stillness window with the newest frame, or restarts it there if a watched sensor
// (-1: all) is further than the limit from the window's mean
void extend_window(const LiveCalibrationParams& p, LiveCalibrationState& s, int sensor_or_all) {
  const int n = int(s.frames.size());
  const auto& R = s.frames.back().R_is;
  bool still = n - 1 > s.window_start;
  for (int i = 0; i < kImus && still; ++i)
    if (sensor_or_all < 0 || i == sensor_or_all)
      still = geodesic_angle(nearest_rotation(s.window_sum[size_t(i)]), R[size_t(i)]) <=
              p.calib.max_motion_deg * kDeg;
  if (!still) {
    s.window_start = n - 1;
    for (auto& m : s.window_sum) m.setZero();
  }
  for (int i = 0; i < kImus; ++i) s.window_sum[size_t(i)] += R[size_t(i)];
}

// acceptance of a finished calibration on the pose window; empty if fine
std::string check(const LiveCalibrationParams& p, const pipeline::Calibration& c,
                  const std::vector<RawImuFrame>& f, int b) {
  for (int i = 0; i < kImus; ++i) {
    Vec3 mean_acc = Vec3::Zero(), mean_force = Vec3::Zero();
    int n = 0;
    for (size_t t = size_t(b); t < f.size(); ++t, ++n) {
      mean_acc += pipeline::apply_calibration(c, f[t]).acc_m[size_t(i)];
      mean_force += c.R_mi[size_t(i)] * f[t].R_is[size_t(i)] * f[t].acc_s[size_t(i)];
    }
    mean_acc /= n, mean_force /= n;
    const char* name = kImuNames[size_t(i)];
    if (f.back().acc_kind[size_t(i)] == AccKind::specific_force_s &&
        vector_angle(mean_force, kUp) > p.max_gravity_deg * kDeg)
      return fmt::format(
          "the {} sensor's gravity points {:.0f} deg away from up (limit {:.0f}): was the "
          "reference sensor "
          "held with y up? Redo the alignment",
          name, vector_angle(mean_force, kUp) / kDeg, p.max_gravity_deg);
    if (!mean_acc.allFinite() || mean_acc.norm() > p.max_rest_acc)
      return fmt::format(
          "the {} sensor reads {:.1f} m/s^2 at rest after calibration (limit {:.1f}): check its "
          "acceleration units / kind and redo",
          name, mean_acc.norm(), p.max_rest_acc);
  }
  return {};
}

void enter(LiveCalibrationState& s, LiveCalibrationState::Phase ph) {
  s.phase = ph;
  s.frames.clear();
  s.window_start = 0;
  for (auto& m : s.window_sum) m.setZero();
}

}  // namespace

bool LiveCalibrationParams::validate(std::string* error) const {
  if (!calib.validate(error)) return false;
  return FieldCheck(error)
      .need(fps > 0, "fps", fps, "> 0")
      .need(align_s > 0, "align_s", align_s, "> 0 s")
      .need(pose_s > 0, "pose_s", pose_s, "> 0 s")
      .need(moved_deg > calib.max_motion_deg, "moved_deg", moved_deg, "> calib.max_motion_deg")
      .need(max_gravity_deg > 0, "max_gravity_deg", max_gravity_deg, "> 0")
      .need(max_rest_acc > 0, "max_rest_acc", max_rest_acc, "> 0 m/s^2")
      .ok();
}

LiveCalibrationState make_live_calibration(const LiveCalibrationParams& p) {
  std::string err;
  if (!p.validate(&err)) throw Error("live calibration: " + err);
  LiveCalibrationState s;
  for (auto& m : s.window_sum) m.setZero();
  s.frames.reserve(size_t(p.fps * 600));
  s.last_message = live_calibration_prompt(p, s);
  return s;
}

std::string live_calibration_prompt(const LiveCalibrationParams& p, const LiveCalibrationState& s) {
  const char* ref = kImuNames[size_t(p.calib.reference)];
  switch (s.phase) {
    case LiveCalibrationState::align:
      return p.calib.per_sensor ? "calibration 1/2: lay all six sensors together, axes x to your "
                                  "left, y up, z forward, and keep them still"
                                : fmt::format(
                                      "calibration 1/2: hold the {} sensor still with its x axis "
                                      "to your left, y up, z forward",
                                      ref);
    case LiveCalibrationState::wait_move:
      return "calibration 2/2: strap the sensors on, then stand still in a " +
             std::string(p.calib.npose ? "N-pose (arms down)" : "T-pose");
    case LiveCalibrationState::pose:
      return "calibration 2/2: hold the pose ...";
    default:
      return "calibrated";
  }
}

bool live_calibration_feed(const LiveCalibrationParams& p, LiveCalibrationState& s,
                           const RawImuFrame& f) {
  if (s.phase == LiveCalibrationState::done) return false;
  if (s.frames.size() + 1 >= s.frames.capacity())
    enter(s, s.phase);  // never grow: a 10-minute phase starts over
  s.frames.push_back(f);
  const int n = int(s.frames.size());
  const int ref = p.calib.reference;
  switch (s.phase) {
    case LiveCalibrationState::align: {
      extend_window(p, s, p.calib.per_sensor ? -1 : ref);
      if (n - s.window_start < int(p.align_s * p.fps)) return false;
      s.result = pipeline::Calibration{};
      try {
        pipeline::align_world(s.result, s.frames, s.window_start, n, p.calib);
      } catch (const Error&) {  // a sample at the edge of the limit: keep looking
        s.window_start = n;
        for (auto& m : s.window_sum) m.setZero();
        return false;
      }
      s.R_is_align = f.R_is[size_t(ref)];
      enter(s, LiveCalibrationState::wait_move);
      s.last_message = live_calibration_prompt(p, s);
      return true;
    }
    case LiveCalibrationState::wait_move:
      if (geodesic_angle(f.R_is[size_t(ref)], s.R_is_align) < p.moved_deg * kDeg) return false;
      enter(s, LiveCalibrationState::pose);
      return false;
    case LiveCalibrationState::pose: {
      extend_window(p, s, -1);
      if (n - s.window_start < int(p.pose_s * p.fps)) return false;
      pipeline::Calibration c = s.result;
      try {
        pipeline::calibrate_offsets(c, s.frames, s.window_start, n, p.calib);
      } catch (const Error&) {
        s.window_start = n;
        for (auto& m : s.window_sum) m.setZero();
        return false;
      }
      const std::string why = check(p, c, s.frames, s.window_start);
      if (!why.empty()) {
        ++s.retries;
        s.last_message = "calibration failed: " + why;
        enter(s, LiveCalibrationState::align);
        return true;
      }
      s.result = c;
      enter(s, LiveCalibrationState::done);
      s.last_message = "calibrated";
      return true;
    }
    default:
      return false;
  }
}

}  // namespace psp::live
