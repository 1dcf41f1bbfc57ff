// Raw sensor streams from any vendor (issue 15): resampling to 60 Hz against analytic signals at
// 200 and 100 Hz, unit detection, and every check with the broken input and the message it gets.
#include "io/sensor_streams.h"

#include <gtest/gtest.h>

#include <cmath>

namespace psp::io {
namespace {

constexpr double kPi = 3.14159265358979323846;

// the slow part every test compares against (m/s^2): gravity plus motion well below 24 Hz
Vec3 slow(double t) {
  return Vec3(1.5 * std::sin(2 * kPi * 1.5 * t), 9.81 + 0.8 * std::cos(2 * kPi * 0.7 * t),
              0.6 * std::sin(2 * kPi * 3 * t + 0.3));
}

SensorStream synthetic(double rate, double seconds, double fast_hz = 0, double fast_amp = 0) {
  SensorStream s;
  s.name = "leftShank";
  for (int i = 0; i < int(rate * seconds); ++i) {
    const double t = 0.25 + i / rate;  // a clock that does not start at zero
    s.t_s.push_back(t);
    s.acc.push_back(slow(t) + Vec3::Constant(fast_amp * std::sin(2 * kPi * fast_hz * t)));
    s.gyro.push_back(Vec3(0.3 * std::sin(2 * kPi * 0.9 * t), -0.2 + 0.05 * t, 0.1 * std::cos(t)));
    s.q.push_back(Quat(Eigen::AngleAxisd(0.9 * t, Vec3(0, 1, 0))));
  }
  return s;
}

double worst_error(const SensorStream& r, double margin_s) {
  double worst = 0;
  for (size_t k = 0; k < r.t_s.size(); ++k)
    if (r.t_s[k] > r.t_s.front() + margin_s && r.t_s[k] < r.t_s.back() - margin_s)
      worst = std::max(worst, (r.acc[k] - slow(r.t_s[k])).norm());
  return worst;
}

TEST(SensorStreams, ResamplesTo60HzFrom200And100HzAgainstTheAnalyticSignal) {
  for (double rate : {200.0, 100.0}) {
    const SensorStream r = resample_stream(synthetic(rate, 6), 60);
    ASSERT_GT(r.t_s.size(), 350u);
    EXPECT_NEAR(r.t_s[1] - r.t_s[0], 1.0 / 60, 1e-12);
    EXPECT_NEAR(r.t_s.front(), 0.25, 1e-12);
    EXPECT_LT(worst_error(r, 0.2), 0.02) << rate << " Hz";  // < 1 % of the motion's amplitude
    // orientations: slerp of a constant-rate turn is exact
    for (size_t k = 0; k < r.t_s.size(); k += 37) {
      const Quat want(Eigen::AngleAxisd(0.9 * r.t_s[k], Vec3(0, 1, 0)));
      EXPECT_LT(want.angularDistance(r.q[k]), 1e-9);
    }
  }
}

TEST(SensorStreams, AntiAliasingRemovesWhat60HzCannotCarry) {
  // 45 Hz vibration (above the 30 Hz Nyquist limit of the output): sampled without a filter it
  // would fold to 15 Hz at full amplitude
  for (double rate : {200.0, 100.0}) {
    const SensorStream r = resample_stream(synthetic(rate, 6, 45, 1.0), 60);
    EXPECT_LT(worst_error(r, 0.2), 0.1) << rate << " Hz";  // at least 20 dB down
  }
}

TEST(SensorStreams, DetectsGAgainstMetresPerSecondSquared) {
  SensorStream s = synthetic(100, 4);
  EXPECT_EQ(detect_acc_unit(s), AccUnit::m_s2);
  for (Vec3& a : s.acc) a /= 9.80665;
  EXPECT_EQ(detect_acc_unit(s), AccUnit::g);
  StreamCheckParams p;
  p.declared_acc = AccUnit::m_s2;  // the recording we got: labelled m/s^2, written in g
  const auto issues = check_stream(s, p);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].message(),
            "leftShank: acc: labelled m/s^2 but reads like g (median magnitude 1)");
}

// a sensor swinging about a horizontal axis, as a shank does: gravity turns in the sensor frame
SensorStream swinging(double rate, bool gyro_in_deg) {
  SensorStream s;
  s.name = "rightShank";
  for (int i = 0; i < int(rate * 10); ++i) {
    const double t = i / rate, angle = 0.5 * std::sin(2 * kPi * 0.8 * t);
    const double w = 0.5 * 2 * kPi * 0.8 * std::cos(2 * kPi * 0.8 * t);  // rad/s about x
    s.t_s.push_back(t);
    s.acc.push_back(9.81 * Vec3(0, std::cos(angle), std::sin(angle)));
    s.gyro.push_back(Vec3(gyro_in_deg ? w * 180 / kPi : w, 0, 0));
  }
  return s;
}

TEST(SensorStreams, DetectsDegreesAgainstRadiansFromTheGravityDirection) {
  EXPECT_EQ(detect_gyro_unit(swinging(100, false), AccUnit::m_s2), GyroUnit::rad_s);
  EXPECT_EQ(detect_gyro_unit(swinging(100, true), AccUnit::m_s2), GyroUnit::deg_s);
  StreamCheckParams p;
  p.declared_gyro = GyroUnit::rad_s;
  const auto issues = check_stream(swinging(200, true), p);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].message(),
            "rightShank: gyro: labelled rad/s but turns like deg/s against the gravity direction "
            "the accelerometer sees");
  // a still sensor says nothing about the gyro's unit
  SensorStream still = swinging(100, false);
  for (Vec3& a : still.acc) a = Vec3(0, 9.81, 0);
  EXPECT_EQ(detect_gyro_unit(still, AccUnit::m_s2), GyroUnit::unknown);
}

TEST(SensorStreams, ChannelsThatCopyAnotherAreRefused) {
  SensorStream s = synthetic(100, 2);
  s.gyro = s.acc;  // the recording we got: gyro and magnetometer columns copied the accelerometer
  s.mag = s.acc;
  const auto issues = check_stream(s);
  ASSERT_EQ(issues.size(), 2u);
  EXPECT_EQ(issues[0].message(),
            "leftShank: gyro: an exact copy of the acc channel (a column map pointing twice at the "
            "same columns?)");
  EXPECT_EQ(issues[1].channel, "mag");
}

TEST(SensorStreams, FlatClippedAndLostChannelsAreRefused) {
  SensorStream flat = synthetic(100, 2);
  for (Vec3& w : flat.gyro) w = Vec3(0.5, 0.5, 0.5);
  auto issues = check_stream(flat);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].message(),
            "leftShank: gyro: flat: every sample is (0.5, 0.5, 0.5) (a dead channel?)");
  SensorStream stuck = synthetic(100, 2);
  for (Vec3& w : stuck.gyro) w.z() = 0.25;
  issues = check_stream(stuck);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].message(), "leftShank: gyro: axis z stuck at 0.25");

  SensorStream clipped = synthetic(100, 4);
  for (Vec3& a : clipped.acc) a.x() = std::clamp(a.x(), -1.0, 1.0);  // a +-1 m/s^2 range
  issues = check_stream(clipped);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].channel, "acc");
  EXPECT_NE(issues[0].problem.find("clipped"), std::string::npos) << issues[0].problem;
  EXPECT_NE(issues[0].problem.find("axis x at +-1"), std::string::npos) << issues[0].problem;

  SensorStream lost = synthetic(100, 4);
  for (int i = 100; i < 180; ++i) lost.acc[size_t(i)] = Vec3::Constant(std::nan(""));
  issues = check_stream(lost);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].message(),
            "leftShank: acc: 80 NaN samples in a row (0.79 s from 1.25 s): a lost sensor?");
  for (int i = 120; i < 180; ++i) lost.acc[size_t(i)] = slow(lost.t_s[size_t(i)]);  // 0.2 s: held
  EXPECT_TRUE(check_stream(lost).empty());
}

TEST(SensorStreams, TimeGoingBackIsRefused) {
  SensorStream s = synthetic(100, 2);
  s.t_s[50] = s.t_s[48];
  const auto issues = check_stream(s);
  ASSERT_FALSE(issues.empty());
  EXPECT_EQ(issues[0].message(),
            "leftShank: time: sample 51: time goes back from 0.74 s to 0.73 s");
}

TEST(SensorStreams, ToSiConvertsGAndDegrees) {
  SensorStream s;
  s.acc = {Vec3(0, 1, 0)};
  s.gyro = {Vec3(180, 0, 0)};
  to_si(s, AccUnit::g, GyroUnit::deg_s);
  EXPECT_NEAR(s.acc[0].y(), 9.80665, 1e-12);
  EXPECT_NEAR(s.gyro[0].x(), kPi, 1e-12);
}

}  // namespace
}  // namespace psp::io
