// Second-order Butterworth sections (the RBJ "Audio EQ Cookbook" forms, Q = 1/sqrt 2), run
// causally sample by sample, for band-limiting streams without allocation.
#pragma once

#include <cmath>
#include <vector>

namespace psp {

struct Biquad {
  double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;  // normalised by a0
};

struct BiquadState {
  double z1 = 0, z2 = 0;  // transposed direct form II
};

/// Low-pass (high_pass = false) or high-pass at `cutoff_hz` for `fps` samples per second.
inline Biquad butterworth(double cutoff_hz, double fps, bool high_pass) {
  const double w = 2 * M_PI * cutoff_hz / fps, c = std::cos(w),
               alpha = std::sin(w) / std::sqrt(2.0);
  const double a0 = 1 + alpha, k = high_pass ? (1 + c) / 2 : (1 - c) / 2;
  Biquad q;
  q.b0 = k / a0;
  q.b1 = (high_pass ? -2 * k : 2 * k) / a0;
  q.b2 = k / a0;
  q.a1 = -2 * c / a0;
  q.a2 = (1 - alpha) / a0;
  return q;
}

inline double biquad_step(const Biquad& q, BiquadState& s, double x) {
  const double y = q.b0 * x + s.z1;
  s.z1 = q.b1 * x - q.a1 * y + s.z2;
  s.z2 = q.b2 * x - q.a2 * y;
  return y;
}

/// A band: a high-pass at `low_hz`, then a low-pass at `high_hz` (two sections).
struct BandPass {
  Biquad high_pass, low_pass;
};
struct BandPassState {
  BiquadState high, low;
};

inline BandPass band_pass(double low_hz, double high_hz, double fps) {
  return {butterworth(low_hz, fps, true), butterworth(high_hz, fps, false)};
}

inline double band_step(const BandPass& q, BandPassState& s, double x) {
  return biquad_step(q.low_pass, s.low, biquad_step(q.high_pass, s.high, x));
}

/// The band's first n samples of impulse response (zero state): the band as a causal FIR, for
/// filtering whole windows at once (the kinematic network's energy loss, nn/rnn.h).
inline std::vector<float> band_pass_impulse(const BandPass& q, int n) {
  std::vector<float> h;
  BandPassState s;
  for (int t = 0; t < n; ++t) h.push_back(float(band_step(q, s, t == 0 ? 1.0 : 0.0)));
  return h;
}

}  // namespace psp
