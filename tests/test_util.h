// Helpers shared by the tests: seeded random rotations and motions, tolerances.
#pragma once

#include <gtest/gtest.h>

#include <random>

#include "body/motion.h"
#include "core/rotation.h"

namespace psp::test {

constexpr double kTight = 1e-12;
constexpr double kLoose = 1e-9;

inline Mat3 random_rotation(std::mt19937& rng, double max_angle = M_PI) {
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0, max_angle);
  Vec3 axis(n(rng), n(rng), n(rng));
  return so3_exp(axis.normalized() * u(rng));
}

/// A smooth random motion on a body: sinusoidal joint angles, a drifting root.
inline body::Motion random_motion(std::mt19937& rng, int n_frames, double fps,
                                  const body::BodyShape& shape, double amplitude = 0.6) {
  body::Motion m;
  m.fps = fps;
  m.shape = shape;
  m.resize(n_frames);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> freq(0.3, 1.5), phase(0, 2 * M_PI);
  std::vector<Vec3> a(body::kNumJoints), f(body::kNumJoints), ph(body::kNumJoints);
  for (int j = 0; j < body::kNumJoints; ++j) {
    a[j] = Vec3(g(rng), g(rng), g(rng)) * amplitude / 1.7;
    f[j] = Vec3(freq(rng), freq(rng), freq(rng));
    ph[j] = Vec3(phase(rng), phase(rng), phase(rng));
  }
  for (int t = 0; t < n_frames; ++t) {
    const double s = t / fps;
    for (int j = 0; j < body::kNumJoints; ++j) {
      Vec3 w;
      for (int k = 0; k < 3; ++k) w[k] = a[j][k] * std::sin(2 * M_PI * f[j][k] * s + ph[j][k]);
      m.frame(t)[j] = so3_exp(w);
    }
    m.root_w[t] = Vec3(0.3 * s, shape.offsets[0].y() + 0.02 * std::sin(3 * s), 0.8 * s);
  }
  return m;
}

}  // namespace psp::test
