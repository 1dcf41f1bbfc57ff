#include "synth/augment.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/error.h"

namespace psp::synth {

using namespace body;

Motion mirror_motion(const Motion& m) {
  const Mat3 S = Vec3(-1, 1, 1).asDiagonal();
  Motion out = m;
  for (int t = 0; t < m.n_frames(); ++t) {
    const Mat3* R = m.frame(t);
    Mat3* Q = out.frame(t);
    for (int j = 0; j < kNumJoints; ++j) Q[j] = S * R[mirror_joint(j)] * S;
    out.root_w[size_t(t)] = S * m.root_w[size_t(t)];
  }
  return out;
}

Motion change_speed(const Motion& m, double factor) {
  if (!(factor >= 0.25 && factor <= 4))
    throw Error(fmt::format("speed factor {} outside [0.25, 4]", factor));
  if (factor == 1.0) return m;
  Motion fast = m;
  fast.fps = m.fps * factor;  // the same frames played faster
  ResampleParams rp;
  rp.fps = m.fps;
  return resample(fast, rp);
}

Motion turn_heading(const Motion& m, double yaw) {
  const Mat3 Ry = Eigen::AngleAxisd(yaw, Vec3::UnitY()).toRotationMatrix();
  Motion out = m;
  for (int t = 0; t < m.n_frames(); ++t) {
    out.frame(t)[0] = Ry * m.frame(t)[0];
    out.root_w[size_t(t)] = Ry * m.root_w[size_t(t)];
  }
  return out;
}

std::string AugmentParams::describe() const {
  std::string s = mirror ? "mirror" : "";
  if (speed != 1.0) s += fmt::format("{}speed {:.3f}", s.empty() ? "" : " ", speed);
  if (yaw != 0.0) s += fmt::format("{}yaw {:.0f}", s.empty() ? "" : " ", yaw * 180 / M_PI);
  return s.empty() ? "none" : s;
}

bool AugmentDraw::validate(std::string* error) const {
  if (!(speed_min >= 0.25 && speed_max <= 4 && speed_min <= speed_max)) {
    if (error) *error = "speed range: need 0.25 <= min <= max <= 4";
    return false;
  }
  return true;
}

double froude_speed(const body::BodyShape& body) {
  const double l_body = body.offsets[0].y(), l_tmpl = body::template_body().offsets[0].y();
  if (!(l_body > 0)) throw Error("froude_speed: the body's rest hip height is not positive");
  return std::sqrt(l_tmpl / l_body);
}

AugmentParams draw_augment(const AugmentDraw& d, std::uint64_t seed, bool mirror,
                           const body::BodyShape& body) {
  std::mt19937_64 rng(seed ^ 0x6a09e667f3bcc909ull);
  AugmentParams p;
  p.mirror = mirror;
  if (d.speed_max > d.speed_min)
    p.speed = std::uniform_real_distribution<double>(d.speed_min, d.speed_max)(rng);
  else
    p.speed = d.speed_min;
  if (d.froude) p.speed = std::clamp(p.speed * froude_speed(body), 0.25, 4.0);
  if (d.random_heading) p.yaw = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
  return p;
}

Motion augment(const Motion& m, const AugmentParams& p) {
  Motion out = p.mirror ? mirror_motion(m) : m;
  if (p.speed != 1.0) out = change_speed(out, p.speed);
  if (p.yaw != 0.0) out = turn_heading(out, p.yaw);
  return out;
}

}  // namespace psp::synth
