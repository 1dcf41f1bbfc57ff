// Calibration from standing and walking alone (issue 15, pipeline/standing_calibration.h): random
// mountings come back within 3 deg from an N-pose and a few steps, in a world frame with z up;
// implausible results (a 162-deg-wrong heading, a sensor in another world frame, a wearer who
// turned, crouched standing, moving while standing) are refused with a message.
#include "pipeline/standing_calibration.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "gait_fixture.h"
#include "test_util.h"

namespace psp::pipeline {
namespace {

constexpr double kDeg = M_PI / 180;

Calibration random_truth(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 2 * M_PI);
  Calibration c;
  c.R_mi.fill(test::z_up_world(u(rng)));
  for (auto& R : c.R_sb) R = test::random_rotation(rng);
  return c;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + "\n";
  return s;
}

TEST(StandingCalibration, RecoversRandomMountingsFromAnNPoseAndAWalkWithinThreeDegrees) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 2 * M_PI);
  double worst = 0;
  for (int k = 0; k < 6; ++k) {
    const Calibration truth = random_truth(rng);
    test::GaitParams g;
    g.heading = u(rng);
    const auto raw = test::raw_session(test::npose_then_walk(g), truth, rng);
    const auto [s0, s1] = find_standing(raw, 60);
    ASSERT_EQ(s0, 0);
    ASSERT_GE(s1, 110);  // the 2 s of standing (the gait ramps in after them)
    StandingCalibrationReport rep;
    const Calibration c = calibrate_standing(raw, 60, s0, s1, {}, &rep);
    EXPECT_TRUE(rep.problems.empty()) << joined(rep.problems);
    for (int i = 0; i < kImus; ++i) {
      const double e = geodesic_angle(c.R_sb[size_t(i)], truth.R_sb[size_t(i)]) / kDeg;
      worst = std::max(worst, e);
      EXPECT_LT(e, 3.0) << kImuNames[size_t(i)] << " seed " << k;
    }
    // M's heading is the walk's: the truth's M turned by the walking direction
    const Mat3 expect_mi = axis_rotation(1, -g.heading) * truth.R_mi[0];
    EXPECT_LT(geodesic_angle(c.R_mi[0], expect_mi) / kDeg, 3.0);
    EXPECT_GE(rep.walk_begin, s1);
    EXPECT_LT(rep.swing_axes_deg, 5.0);
    EXPECT_LT(rep.still.p95_deg, 1.5);  // 0.3 deg sensor noise while standing
  }
  std::printf(
      "[ standing ] N-pose + walk, 6 random mountings and headings: worst R_SB error %.2f "
      "deg\n",
      worst);
}

TEST(StandingCalibration, HeadingFromThePelvisSensor) {
  std::mt19937 rng(4);
  Calibration truth = random_truth(rng);
  // a sensor flat on the lower back, tilted 10 deg with it: its -z points forward
  truth.R_sb[kRootImu] = axis_rotation(1, M_PI) * axis_rotation(0, 0.17);
  test::GaitParams g;
  g.heading = 1.0;
  const auto raw = test::raw_session(test::npose_then_walk(g), truth, rng);
  StandingCalibrationParams p;
  p.heading = HeadingFrom::pelvis;
  StandingCalibrationReport rep;
  const Calibration c = calibrate_standing(raw, 60, 0, 120, p, &rep);
  EXPECT_TRUE(rep.problems.empty()) << joined(rep.problems);
  for (int i = 0; i < kImus; ++i)
    EXPECT_LT(geodesic_angle(c.R_sb[size_t(i)], truth.R_sb[size_t(i)]) / kDeg, 3.0) << i;
  // standing only: the heading cannot be checked, and says so; from walking it cannot be found
  g.walk_s = 0;
  const auto still = test::raw_session(test::npose_then_walk(g), truth, rng);
  calibrate_standing(still, 60, 0, 120, p, &rep);
  EXPECT_NE(joined(rep.notes).find("the heading is unchecked"), std::string::npos);
  try {
    calibrate_standing(still, 60, 0, 120, {}, nullptr);
    FAIL() << "a heading from a walk that is not there";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no walking after the standing"), std::string::npos);
  }
}

TEST(StandingCalibration, AHeading162DegreesWrongIsRefused) {
  std::mt19937 rng(5);
  Calibration truth = random_truth(rng);
  // the pelvis sensor's -z points 18 deg off forward; the user says +z
  truth.R_sb[kRootImu] = axis_rotation(1, M_PI + 18 * kDeg);
  const auto raw = test::raw_session(test::npose_then_walk({}), truth, rng);
  StandingCalibrationParams p;
  p.heading = HeadingFrom::pelvis;
  p.pelvis_forward_s = Vec3::UnitZ();
  StandingCalibrationReport rep;
  calibrate_standing(raw, 60, 0, 120, p, &rep);
  const std::string msg = joined(rep.problems);
  std::printf("[ standing ] refused: %s", msg.c_str());
  EXPECT_NE(msg.find("the body faces 16"), std::string::npos) << msg;  // 162 deg (+- noise)
  EXPECT_NE(msg.find("--pelvis-forward"), std::string::npos) << msg;
}

TEST(StandingCalibration, ImplausibleSessionsAreRefusedWithTheReason) {
  std::mt19937 rng(6);
  const Calibration truth = random_truth(rng);
  auto problems = [&](const test::GaitParams& g, const Calibration& t, int tamper = -1) {
    auto raw = test::raw_session(test::npose_then_walk(g), t, rng);
    if (tamper >= 0)  // this sensor's orientation in another world frame, its accelerometer not
      for (auto& f : raw) f.R_is[size_t(tamper)] = axis_rotation(0, 0.7) * f.R_is[size_t(tamper)];
    StandingCalibrationReport rep;
    calibrate_standing(raw, 60, 0, 120, {}, &rep);
    if (!rep.problems.empty()) std::printf("[ standing ] %s", joined(rep.problems).c_str());
    return joined(rep.problems);
  };
  EXPECT_EQ(problems({}, truth), "");
  EXPECT_NE(problems({}, truth, 0).find("left_forearm: gravity 4"), std::string::npos)
      << problems({}, truth, 0);  // 40 deg
  test::GaitParams turned;        // stood facing away, then turned round and walked
  turned.stand_heading = M_PI;
  EXPECT_NE(problems(turned, truth).find("the body faces 1"), std::string::npos);
  Calibration six_axis = truth;  // per-sensor headings: a shank's 60 deg off the others
  six_axis.R_mi[3] = axis_rotation(1, 60 * kDeg) * truth.R_mi[3];
  EXPECT_NE(problems({}, six_axis).find("the two shanks swing about axes"), std::string::npos)
      << problems({}, six_axis);
  test::GaitParams crouched;     // knees bent in the calibration pose, straight later
  crouched.stand_knee_deg = 50;  // shanks 25 deg forward
  crouched.stand_after_s = 2;
  EXPECT_NE(problems(crouched, truth).find("lower_leg is 2"), std::string::npos)
      << problems(crouched, truth);
  test::GaitParams upright = crouched;
  upright.stand_knee_deg = 0;
  EXPECT_EQ(problems(upright, truth), "");
}

TEST(StandingCalibration, MovingWhileStandingIsRefusedAndStillnessReported) {
  std::mt19937 rng(7);
  const Calibration truth = random_truth(rng);
  auto raw = test::raw_session(test::npose_then_walk({}), truth, rng);
  // a forearm wandering by up to 7 deg, as a real person's: accepted, and reported
  for (int t = 0; t < 120; ++t)
    raw[size_t(t)].R_is[0] =
        raw[size_t(t)].R_is[0] * axis_rotation(2, 3.5 * kDeg * std::sin(t / 19.0));
  StandingCalibrationReport rep;
  calibrate_standing(raw, 60, 0, 120, {}, &rep);
  EXPECT_EQ(rep.least_still, "left_forearm");
  EXPECT_GT(rep.still.max_deg, 3.0);
  EXPECT_LT(rep.still.max_deg, 8.0);
  EXPECT_NE(joined(rep.notes).find("least still left_forearm"), std::string::npos);
  for (int t = 60; t < 120; ++t)  // a shank turning 30 deg half-way: refused
    raw[size_t(t)].R_is[2] = raw[size_t(t)].R_is[2] * axis_rotation(0, 30 * kDeg);
  try {
    calibrate_standing(raw, 60, 0, 120, {}, nullptr);
    FAIL() << "accepted moving while standing";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("left_lower_leg moved"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("retry"), std::string::npos);
  }
}

}  // namespace
}  // namespace psp::pipeline
