#include "pipeline/standing_calibration.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <optional>

#include "core/error.h"
#include "core/field_check.h"
#include "core/percentile.h"

namespace psp::pipeline {

namespace {

constexpr double kDeg = M_PI / 180;
constexpr int kShanks[2] = {2, 3};
constexpr double kStillRadS = 0.5;  // a standing wearer's sensors turn slower than this

bool present(const RawImuFrame& f, int i) {
  return f.R_is[size_t(i)].allFinite() && f.acc_s[size_t(i)].allFinite();
}

Vec3 horizontal(const Vec3& v) { return Vec3(v.x(), 0, v.z()); }

double angle_deg(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kDeg;
}

// the body's left axis (horizontal, in the frame R_xi maps I to) from one shank's swing over
// [b, e): the principal horizontal axis of its angular velocity, signed so that the fastest 5 %
// of turns (the forward swings) are about the right; nullopt without enough samples
std::optional<Vec3> shank_left_axis(const std::vector<RawImuFrame>& f, int i, int b, int e,
                                    const Mat3& R_xi) {
  std::vector<Eigen::Vector2d> h;
  for (int t = b; t < e; ++t) {
    const Vec3 w = R_xi * f[size_t(t)].R_is[size_t(i)] * f[size_t(t)].gyro_s[size_t(i)];
    if (w.allFinite()) h.emplace_back(w.x(), w.z());
  }
  if (h.size() < 30) return std::nullopt;
  Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
  for (const auto& v : h) C += v * v.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C);
  const Eigen::Vector2d e1 = es.eigenvectors().col(1);  // the largest eigenvalue's
  std::vector<double> proj;
  for (const auto& v : h) proj.push_back(v.dot(e1));
  std::vector<double> mag(proj.size());
  for (size_t k = 0; k < proj.size(); ++k) mag[k] = std::abs(proj[k]);
  std::vector<double> sorted = mag;
  std::sort(sorted.begin(), sorted.end());
  const double cut = sorted[percentile_index(sorted.size(), 95)];
  double s = 0;
  for (size_t k = 0; k < proj.size(); ++k)
    if (mag[k] >= cut) s += proj[k];
  const Vec3 right = Vec3(e1.x(), 0, e1.y()) * (s >= 0 ? 1.0 : -1.0);
  return -right;
}

struct Swing {
  std::optional<Vec3> left;  // both shanks' mean
  double axes_deg = -1;      // between the two shanks' axes
};
Swing walk_left_axis(const std::vector<RawImuFrame>& f, int b, int e, const Mat3& R_xi) {
  Swing s;
  std::optional<Vec3> a[2];
  Vec3 sum = Vec3::Zero();
  for (int k = 0; k < 2; ++k) {
    a[k] = shank_left_axis(f, kShanks[k], b, e, R_xi);
    if (a[k]) sum += *a[k];
  }
  if (a[0] && a[1]) s.axes_deg = angle_deg(*a[0], *a[1]);
  if (sum.norm() > 1e-6) s.left = sum.normalized();
  return s;
}

// the first frame >= from where a shank turns faster than walk_rad_s, and the walk_s after it
std::pair<int, int> find_walk(const std::vector<RawImuFrame>& f, double fps, int from,
                              const StandingCalibrationParams& p) {
  for (int t = from; t < int(f.size()); ++t)
    for (int i : kShanks) {
      const Vec3& w = f[size_t(t)].gyro_s[size_t(i)];
      if (w.allFinite() && w.norm() > p.walk_rad_s)
        return {t, std::min(int(f.size()), t + int(std::lround(p.walk_s * fps)))};
    }
  return {-1, -1};
}

// the mean of a bone's horizontal forward (z) axis over [b, e), after calibration
Vec3 mean_heading(const Calibration& c, const std::vector<RawImuFrame>& f, int i, int b, int e) {
  Vec3 sum = Vec3::Zero();
  for (int t = b; t < e; ++t) {
    if (!present(f[size_t(t)], i)) continue;
    const Mat3 R_mb = c.R_mi[size_t(i)] * f[size_t(t)].R_is[size_t(i)] * c.R_sb[size_t(i)];
    const Vec3 z = horizontal(R_mb.col(2));
    if (z.norm() > 0.3) sum += z.normalized();
  }
  return sum;
}

void check_walk(const Calibration& c, const std::vector<RawImuFrame>& f, double fps,
                const bool have[kImus], const StandingCalibrationParams& p,
                StandingCalibrationReport& r) {
  const Swing sw = walk_left_axis(f, r.walk_begin, r.walk_end, c.R_mi[kRootImu]);
  r.swing_axes_deg = sw.axes_deg;
  if (!sw.left) {
    r.notes.push_back("no shank swing in the walk: segment headings unchecked");
    return;
  }
  if (sw.axes_deg > p.max_swing_axes_deg)
    r.problems.push_back(fmt::format(
        "the two shanks swing about axes {:.0f} deg apart (limit {:.0f}): the sensors do not share "
        "one heading (6-axis fusion?) or the walk was not straight",
        sw.axes_deg, p.max_swing_axes_deg));
  const Vec3 forward = sw.left->cross(Vec3::UnitY()).normalized();
  double worst = 0, best = 1e9;
  std::vector<std::pair<int, double>> off;  // sensors facing away from the walk
  for (int i = 0; i < kImus; ++i) {
    if (!have[i]) continue;
    const Vec3 h = mean_heading(c, f, i, r.walk_begin, r.walk_end);
    if (h.norm() < 1e-6) continue;
    const double a = angle_deg(h, forward);
    worst = std::max(worst, a), best = std::min(best, a);
    if (a > p.max_heading_deg) off.emplace_back(i, a);
  }
  if (!off.empty() && best > p.max_heading_deg)  // all of them: the world alignment is wrong
    r.problems.push_back(fmt::format(
        "the body faces {:.0f} deg away from the walking direction (every segment; limit {:.0f}): "
        "the heading is wrong (a wrong --pelvis-forward), or the wearer turned between standing "
        "and walking",
        off[0].second, p.max_heading_deg));
  else
    for (const auto& [i, a] : off)
      r.problems.push_back(fmt::format(
          "{} faces {:.0f} deg away from the walking direction while the others do not (limit "
          "{:.0f}): its heading disagrees (6-axis fusion, magnetic disturbance) or it is on "
          "another segment",
          kImuNames[size_t(i)], a, p.max_heading_deg));
  r.notes.push_back(fmt::format(
      "walk {:.1f}-{:.1f} s: every segment within {:.0f} deg of the walking direction{}",
      r.walk_begin / fps, r.walk_end / fps, worst,
      sw.axes_deg >= 0 ? fmt::format(", shank swing axes {:.0f} deg apart", sw.axes_deg) : ""));
}

bool still_frame(const RawImuFrame& f) {
  bool any = false;
  for (int i = 0; i < kImus; ++i) {
    const Vec3& w = f.gyro_s[size_t(i)];
    if (!w.allFinite()) continue;
    if (w.norm() >= kStillRadS) return false;
    any = true;
  }
  return any;
}

// the first run of still frames from `from` at least min_s long, cut at max_s
std::pair<int, int> find_still_run(const std::vector<RawImuFrame>& f, double fps, int from,
                                   double min_s, double max_s) {
  const int need = std::max(2, int(std::lround(min_s * fps)));
  const double most = std::max(double(need), max_s * fps);
  for (int t = std::max(0, from); t < int(f.size());) {
    int e = t;
    while (e < int(f.size()) && still_frame(f[size_t(e)])) ++e;
    if (e - t >= need) return {t, int(std::min(double(e), t + most))};
    t = e + 1;
  }
  return {-1, -1};
}

// later standing: the shanks must be roughly vertical (a tilted offset shows there)
void check_later_standing(const Calibration& c, const std::vector<RawImuFrame>& f, double fps,
                          int from, const bool have[kImus], const StandingCalibrationParams& p,
                          StandingCalibrationReport& r) {
  int checked = 0;
  for (int t = from;;) {
    const auto [b, e] = find_still_run(f, fps, t, 1, 1e9);
    if (b < 0) break;
    for (int i : kShanks) {
      if (!have[i]) continue;
      const Mat3 R_mb = c.R_mi[size_t(i)] * mean_orientation(f, i, b, e) * c.R_sb[size_t(i)];
      const double tilt = angle_deg(R_mb.col(1), Vec3::UnitY());
      if (tilt > p.max_shank_tilt_deg)
        r.problems.push_back(
            fmt::format("{} is {:.0f} deg from vertical while standing at {:.1f} s (limit {:.0f})",
                        kImuNames[size_t(i)], tilt, b / fps, p.max_shank_tilt_deg));
    }
    ++checked;
    t = e;
  }
  r.notes.push_back(checked ? fmt::format("shanks vertical in {} later standing period(s)", checked)
                            : std::string("no later standing period: shank verticality unchecked"));
}

}  // namespace

bool StandingCalibrationParams::validate(std::string* error) const {
  return FieldCheck(error)
      .need(max_motion_deg > 0, "max_motion_deg", max_motion_deg, "> 0")
      .need(walk_rad_s > kStillRadS, "walk_rad_s", walk_rad_s, "> 0.5 (standing)")
      .need(walk_s >= 1, "walk_s", walk_s, ">= 1 s")
      .need(pelvis_forward_s.allFinite() && pelvis_forward_s.norm() > 0.5, "pelvis_forward_s",
            pelvis_forward_s.norm(), "a unit axis")
      .need(max_gravity_deg > 0, "max_gravity_deg", max_gravity_deg, "> 0")
      .need(max_heading_deg > 0, "max_heading_deg", max_heading_deg, "> 0")
      .need(max_swing_axes_deg > 0, "max_swing_axes_deg", max_swing_axes_deg, "> 0")
      .need(max_shank_tilt_deg > 0, "max_shank_tilt_deg", max_shank_tilt_deg, "> 0")
      .ok();
}

std::pair<int, int> find_standing(const std::vector<RawImuFrame>& f, double fps, double min_s,
                                  double max_s) {
  return find_still_run(f, fps, 0, min_s, max_s);
}

Calibration calibrate_standing(const std::vector<RawImuFrame>& f, double fps, int s0, int s1,
                               const StandingCalibrationParams& p,
                               StandingCalibrationReport* report) {
  std::string err;
  if (!p.validate(&err)) throw Error("standing calibration: " + err);
  if (s0 < 0 || s1 > int(f.size()) || s1 - s0 < 2)
    throw Error(
        fmt::format("calibration: the standing segment [{}, {}) is empty or outside the "
                    "{} frames",
                    s0, s1, f.size()));
  StandingCalibrationReport r;
  r.stand_begin = s0, r.stand_end = s1;
  bool have[kImus];
  std::array<Mat3, kImus> R_is;
  std::array<Vec3, kImus> up_i;  // mean specific force in I while standing
  Vec3 up_sum = Vec3::Zero();
  for (int i = 0; i < kImus; ++i) {
    have[i] = true;
    for (int t = s0; t < s1 && have[i]; ++t) have[i] = present(f[size_t(t)], i);
    if (!have[i]) continue;
    Stillness st;
    R_is[size_t(i)] = mean_orientation(f, i, s0, s1, &st);
    if (st.p95_deg > p.max_motion_deg)
      throw Error(fmt::format(
          "calibration: sensor {} moved {:.1f} deg (95th percentile; at most {:.1f}) while "
          "standing (limit {:.1f}): stand still in the {}-pose and retry",
          kImuNames[size_t(i)], st.p95_deg, st.max_deg, p.max_motion_deg, p.npose ? "N" : "T"));
    if (st.p95_deg >= r.still.p95_deg) r.still = st, r.least_still = kImuNames[size_t(i)];
    Vec3 a = Vec3::Zero();
    for (int t = s0; t < s1; ++t) a += f[size_t(t)].R_is[size_t(i)] * f[size_t(t)].acc_s[size_t(i)];
    up_i[size_t(i)] = a / double(s1 - s0);
    up_sum += up_i[size_t(i)].normalized();
  }
  if (up_sum.norm() < 1e-6) throw Error("calibration: no sensor has data while standing");
  // the sensors' mean up, then again without any sensor 15 deg off it (one whose orientation is
  // in another frame must not tilt the others: the gravity check names it)
  Vec3 up = Vec3::Zero();
  for (int i = 0; i < kImus; ++i)
    if (have[i] && angle_deg(up_i[size_t(i)], up_sum) < 15) up += up_i[size_t(i)].normalized();
  if (up.norm() < 1e-6) up = up_sum;
  const Mat3 R_tilt = Quat::FromTwoVectors(up.normalized(), Vec3::UnitY()).toRotationMatrix();
  // the walk after the stand: the heading (or its check)
  std::tie(r.walk_begin, r.walk_end) = find_walk(f, fps, s1, p);
  Vec3 forward;
  if (p.heading == HeadingFrom::walking) {
    if (r.walk_begin < 0)
      throw Error(
          "calibration: no walking after the standing (no shank turns faster than " +
          fmt::format("{:.1f}", p.walk_rad_s) +
          " rad/s): walk a few metres straight ahead after standing, or take the heading from "
          "the pelvis sensor (--heading pelvis)");
    const Swing sw = walk_left_axis(f, r.walk_begin, r.walk_end, R_tilt);
    if (!sw.left)
      throw Error("calibration: the walk has no shank data: take the heading from the pelvis");
    forward = sw.left->cross(Vec3::UnitY());
  } else {
    if (!have[kRootImu]) throw Error("calibration: --heading pelvis: no pelvis sensor data");
    forward = horizontal(R_tilt * R_is[kRootImu] * p.pelvis_forward_s.normalized());
    if (forward.norm() < 0.5)
      throw Error(
          "calibration: the pelvis sensor's forward axis is within 30 deg of vertical while "
          "standing: --pelvis-forward names the wrong axis");
  }
  forward.normalize();
  const Mat3 R_mi = axis_rotation(1, -std::atan2(forward.x(), forward.z())) * R_tilt;
  Calibration c;
  c.R_mi.fill(R_mi);
  for (int i = 0; i < kImus; ++i) {
    if (!have[i]) continue;
    c.R_sb[size_t(i)] = (R_mi * R_is[size_t(i)]).transpose() * calibration_pose_bone(i, p.npose);
    const double g = angle_deg(R_mi * up_i[size_t(i)], Vec3::UnitY());
    if (g > p.max_gravity_deg)
      r.problems.push_back(fmt::format(
          "{}: gravity {:.0f} deg from up after calibration (limit {:.0f}): its orientation does "
          "not agree with its accelerometer (another world frame, or a broken channel)",
          kImuNames[size_t(i)], g, p.max_gravity_deg));
  }
  c.motion_deg = r.still.p95_deg;
  r.notes.push_back(
      fmt::format("standing {:.1f}-{:.1f} s: least still {} ({:.1f} deg 95th "
                  "percentile, {:.1f} deg at most)",
                  s0 / fps, s1 / fps, r.least_still, r.still.p95_deg, r.still.max_deg));
  if (r.walk_begin >= 0)
    check_walk(c, f, fps, have, p, r);
  else
    r.notes.push_back("no walking after the standing: the heading is unchecked");
  check_later_standing(c, f, fps, r.walk_begin >= 0 ? r.walk_end : s1 + int(fps), have, p, r);
  if (report) *report = r;
  return c;
}

}  // namespace psp::pipeline
