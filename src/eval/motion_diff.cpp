#include "eval/motion_diff.h"

#include <algorithm>
#include <cmath>

namespace psp::eval {

MotionDiff diff_motions(const body::Motion& a, const std::vector<double>& a_time_s,
                        const body::Motion& b,
                        const std::vector<std::pair<double, double>>& exclude) {
  MotionDiff d;
  std::vector<double> per_frame;
  double root_sum = 0;
  for (int f = 0; f < a.n_frames(); ++f) {
    const double t = a_time_s.empty() ? f / a.fps : a_time_s[size_t(f)];
    bool skip = false;
    for (const auto& [t0, t1] : exclude) skip |= t >= t0 && t < t1;
    const long k = std::lround(t * b.fps);
    if (skip || k < 0 || k >= b.n_frames()) continue;
    double sum = 0;
    for (int j = 0; j < body::kNumJoints; ++j)
      sum += geodesic_angle(a.frame(f)[j], b.frame(int(k))[j]);
    per_frame.push_back(sum / body::kNumJoints * 180 / M_PI);
    const double r = (a.root_w[size_t(f)] - b.root_w[size_t(k)]).norm() * 100;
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
