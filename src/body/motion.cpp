#include "body/motion.h"

#include <fmt/format.h>

#include <cmath>

#include "core/error.h"

namespace psp::body {

namespace {
// Catmull-Rom between p1 and p2 at u in [0, 1], with clamped end tangents
Vec3 catmull_rom(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& p3, double u) {
  const double u2 = u * u, u3 = u2 * u;
  return 0.5 * ((2 * p1) + (-p0 + p2) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u2 +
                (-p0 + 3 * p1 - 3 * p2 + p3) * u3);
}
}  // namespace

Motion resample(const Motion& in, const ResampleParams& params) {
  // 1-2000 frames per second: an infinite rate divided by zero, 0.001 asked for 8 GB
  if (!(params.fps >= 1 && params.fps <= 2000) || !(in.fps >= 1 && in.fps <= 2000))
    throw Error(fmt::format("resample: frame rates must be within 1-2000 per second (got {} -> {})",
                            in.fps, params.fps));
  const int n_in = in.n_frames();
  Motion out;
  out.fps = params.fps;
  out.shape = in.shape;
  if (n_in == 0) return out;
  if (std::abs(in.fps - params.fps) < 1e-9) return in;
  const int n_out = 1 + int(std::floor(in.duration() * params.fps + 1e-9));
  out.resize(n_out);
  for (int k = 0; k < n_out; ++k) {
    const double s = k * in.fps / params.fps;  // position in input frames
    const int i = std::min(int(std::floor(s)), n_in - 1);
    const int i1 = std::min(i + 1, n_in - 1);
    const double u = s - i;
    const Mat3* a = in.frame(i);
    const Mat3* b = in.frame(i1);
    Mat3* o = out.frame(k);
    for (int j = 0; j < kNumJoints; ++j) {
      if (u < 1e-12) {
        o[j] = a[j];
        continue;
      }
      o[j] = slerp(Quat(a[j]), Quat(b[j]), u).toRotationMatrix();
    }
    // phantom end points continue the end segments linearly, so a line stays a line
    const Vec3& p1 = in.root_w[size_t(i)];
    const Vec3& p2 = in.root_w[size_t(i1)];
    const Vec3 p0 = i > 0 ? in.root_w[size_t(i - 1)] : Vec3(2 * p1 - p2);
    const Vec3 p3 = i + 2 < n_in ? in.root_w[size_t(i + 2)] : Vec3(2 * p2 - p1);
    out.root_w[size_t(k)] = u < 1e-12 ? p1 : catmull_rom(p0, p1, p2, p3, u);
  }
  return out;
}

}  // namespace psp::body
