#include "synth/orientation_check.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace psp::synth {

VendorComparison compare_with_vendor(const io::XImu3Recording& rec, const EskfParams& params,
                                     double warmup_s) {
  std::string err;
  if (!params.validate(&err)) throw Error("ESKF: " + err);
  if (rec.mag.empty() || rec.inertial.size() < 2) throw Error(rec.dir + ": too few samples");
  const double deg = M_PI / 180, g = params.gravity;
  EskfState s;
  std::vector<Mat3> ours;
  size_t m = 0;
  for (size_t i = 0; i < rec.inertial.size(); ++i) {
    const io::ImuSample& x = rec.inertial[i];
    // the newest magnetometer sample not after this one, used once
    const Vec3* mag = nullptr;
    while (m < rec.mag_t.size() && rec.mag_t[m] <= x.t) mag = &rec.mag[m++];
    if (!s.initialized && !mag) mag = &rec.mag.front();
    const double dt = i ? x.t - rec.inertial[i - 1].t : 0.0;
    eskf_step(params, s, x.gyro_dps * deg, x.acc_g * g, mag, dt);
    ours.push_back(s.q_ws.toRotationMatrix());
  }
  // the vendor's orientation at each inertial sample (nearest timestamp)
  std::vector<Mat3> vendor(ours.size());
  size_t q = 0;
  for (size_t i = 0; i < ours.size(); ++i) {
    const double t = rec.inertial[i].t;
    while (q + 1 < rec.quat_t.size() &&
           std::abs(rec.quat_t[q + 1] - t) <= std::abs(rec.quat_t[q] - t))
      ++q;
    vendor[i] = rec.quat[q].toRotationMatrix();
  }
  const double t0 = rec.inertial.front().t + warmup_s;
  Mat3 sum = Mat3::Zero();
  for (size_t i = 0; i < ours.size(); ++i)
    if (rec.inertial[i].t >= t0) sum += vendor[i] * ours[i].transpose();
  VendorComparison c;
  c.R_vendor_ours = nearest_rotation(sum);
  std::vector<double> e;
  for (size_t i = 0; i < ours.size(); ++i)
    if (rec.inertial[i].t >= t0)
      e.push_back(geodesic_angle(vendor[i], c.R_vendor_ours * ours[i]) / deg);
  if (e.empty()) throw Error(rec.dir + ": recording shorter than the warm-up");
  c.samples = int(e.size());
  for (double v : e) c.mean_deg += v;
  c.mean_deg /= double(e.size());
  c.max_deg = *std::max_element(e.begin(), e.end());
  std::nth_element(e.begin(), e.begin() + long(e.size() * 95 / 100), e.end());
  c.p95_deg = e[e.size() * 95 / 100];
  c.acc_updates = s.acc_updates;
  c.mag_updates = s.mag_updates;
  c.resets = s.resets;
  return c;
}

}  // namespace psp::synth
