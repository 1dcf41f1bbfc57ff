#include "synth/eskf.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "core/error.h"
#include "io/data_dir.h"
#include "synth/orientation_check.h"

namespace psp::synth {
namespace {

// the true world: y up, the field along +x with a 60 degree dip, so the filter's world is the true
// one
const Vec3 kGravity(0, 9.81, 0);
const Vec3 kField = Vec3(std::cos(M_PI / 3), -std::sin(M_PI / 3), 0);

TEST(Eskf, ConvergesWithinOneDegreeOnSyntheticMotion) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  Mat3 R = so3_exp(Vec3(0.4, 2.0, -0.7));
  const Vec3 bias(0.01, -0.008, 0.004);  // rad/s
  const double dt = 1.0 / 60;
  EskfParams p;
  EskfState s;
  double worst_late = 0, sum_late = 0;
  int n_late = 0;
  for (int i = 0; i < 60 * 60; ++i) {
    const double t = i * dt;
    const Vec3 w(1.5 * std::sin(0.9 * t), 0.8 * std::cos(1.3 * t), 1.1 * std::sin(0.5 * t + 1));
    R = R * so3_exp(w * dt);
    const Vec3 lin(0.4 * std::sin(3 * t), 0.25 * std::sin(2.1 * t),
                   0.3 * std::cos(2.7 * t));  // body motion
    const Vec3 acc = R.transpose() * (kGravity + lin) + 0.05 * Vec3(n(rng), n(rng), n(rng));
    const Vec3 gyro = w + bias + 0.005 * Vec3(n(rng), n(rng), n(rng));
    const Vec3 mag = R.transpose() * kField + 0.005 * Vec3(n(rng), n(rng), n(rng));
    eskf_step(p, s, gyro, acc, &mag, dt);
    if (t > 30) {
      const double e = geodesic_angle(s.q_ws.toRotationMatrix(), R);
      worst_late = std::max(worst_late, e);
      sum_late += e;
      ++n_late;
    }
  }
  // converged: within 1 degree on average with ~0.5 m/s^2 of continuous body acceleration
  EXPECT_LT(sum_late / n_late * 180 / M_PI, 1.0);
  EXPECT_LT(worst_late * 180 / M_PI, 3.0);
  EXPECT_LT((s.gyro_bias - bias).norm(), 0.005);
  EXPECT_EQ(s.resets, 0);
}

TEST(Eskf, StaticSensorStaysPut) {
  const Mat3 R = so3_exp(Vec3(-0.3, 0.9, 0.2));
  EskfParams p;
  EskfState s;
  for (int i = 0; i < 600; ++i) {
    const Vec3 acc = R.transpose() * kGravity, mag = R.transpose() * kField;
    eskf_step(p, s, Vec3::Zero(), acc, &mag, 1.0 / 60);
  }
  EXPECT_LT(geodesic_angle(s.q_ws.toRotationMatrix(), R), 1e-6);
}

TEST(Eskf, NanInputIsCountedNotPropagated) {
  EskfParams p;
  EskfState s;
  const Vec3 acc(0, 9.81, 0), mag = kField;
  eskf_step(p, s, Vec3::Zero(), acc, &mag, 1.0 / 60);
  const Vec3 bad(std::nan(""), 0, 0);
  eskf_step(p, s, bad, acc, &mag, 1.0 / 60);
  EXPECT_EQ(s.resets, 1);
  EXPECT_TRUE(s.q_ws.coeffs().allFinite());
  eskf_step(p, s, Vec3::Zero(), acc, &mag, 1.0 / 60);
  EXPECT_TRUE(s.q_ws.coeffs().allFinite());
}

TEST(Eskf, RealSensorsAgreeWithTheVendorAhrs) {
  std::string dir;
  try {
    dir = io::resolve_data_dir() + "/imu-real/xio-x-imu3-lower-body";
  } catch (const Error&) {
    GTEST_SKIP() << "shared data not found (../shared/data or PSP_DATA_DIR): skipped";
  }
  double sum = 0;
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (!e.is_directory()) continue;
    const VendorComparison c = compare_with_vendor(io::read_ximu3(e.path().string()));
    EXPECT_LT(c.mean_deg, 3.0) << e.path().filename();
    EXPECT_LT(c.max_deg, 10.0) << e.path().filename();
    sum += c.mean_deg;
    ++n;
  }
  EXPECT_EQ(n, 7);
  std::printf("[ data ] x-IMU3, 7 sensors: mean angle to the vendor AHRS %.2f deg\n", sum / n);
}

}  // namespace
}  // namespace psp::synth
