// T-pose calibration (digest 6.3): unknown mountings and world alignment are recovered.
#include "pipeline/calibration.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <random>

#include "core/error.h"
#include "core/text_reader.h"

namespace psp::pipeline {
namespace {

constexpr double kDeg = M_PI / 180;

// a session: 1 s holding the reference sensor aligned with M, 2 s of T-pose, 3 s of motion;
// sensor noise of 0.5 deg on the orientations
std::vector<RawImuFrame> session(const Calibration& truth, std::mt19937& rng,
                                 std::vector<ImuFrame>* calibrated, bool npose = false) {
  std::normal_distribution<double> n(0, 0.5 * kDeg);
  std::vector<RawImuFrame> raw;
  for (int t = 0; t < 360; ++t) {
    ImuFrame f;
    for (int i = 0; i < kImus; ++i) {
      f.R_mb[size_t(i)] = t < 180 ? calibration_pose_bone(i, npose)
                                  : so3_exp(Vec3(0.3 * std::sin(0.05 * t + i), 0.2 * i, 0.1));
      f.acc_m[size_t(i)] = t < 180 ? Vec3::Zero() : Vec3(std::sin(0.1 * t), 0.5, -0.2 * i);
      f.gyro_m[size_t(i)] = t < 180 ? Vec3::Zero() : Vec3(0.1 * i, -0.3, 0.2);
    }
    RawImuFrame r = raw_from_calibrated(truth, f);
    if (t < 60) r.R_is[kRootImu] = truth.R_mi[0].transpose();  // the reference held with R_MS = I
    for (auto& R : r.R_is) R = R * so3_exp(Vec3(n(rng), n(rng), n(rng)));
    raw.push_back(r);
    if (calibrated) calibrated->push_back(f);
  }
  return raw;
}

TEST(Calibration, RecoversMountingsAndAlignmentWithinTwoDegrees) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  for (int trial = 0; trial < 5; ++trial) {
    Calibration truth;
    truth.R_mi.fill(so3_exp(Vec3(u(rng), u(rng), u(rng)).normalized() * u(rng)));
    for (auto& R : truth.R_sb) R = so3_exp(Vec3(u(rng), u(rng), u(rng)).normalized() * u(rng));
    std::vector<ImuFrame> gt;
    const auto raw = session(truth, rng, &gt);
    const Calibration c = calibrate(raw, 0, 60, 60, 180);
    EXPECT_LT(geodesic_angle(c.R_mi[3], truth.R_mi[3]) / kDeg, 2.0);
    for (int i = 0; i < kImus; ++i)
      EXPECT_LT(geodesic_angle(c.R_sb[size_t(i)], truth.R_sb[size_t(i)]) / kDeg, 2.0) << i;
    // the calibrated stream reproduces the truth: bones, free accelerations (gravity removed)
    const ImuFrame f = apply_calibration(c, raw[300]);
    for (int i = 0; i < kImus; ++i) {
      EXPECT_LT(geodesic_angle(f.R_mb[size_t(i)], gt[300].R_mb[size_t(i)]) / kDeg, 3.0);
      EXPECT_LT((f.acc_m[size_t(i)] - gt[300].acc_m[size_t(i)]).norm(),
                0.6);  // 9.81 m/s^2 x ~2 deg
    }
  }
}

TEST(Calibration, NPoseToo) {
  std::mt19937 rng(10);
  Calibration truth;
  truth.R_mi.fill(so3_exp(Vec3(0.3, -2.0, 0.4)));
  for (size_t i = 0; i < truth.R_sb.size(); ++i)
    truth.R_sb[i] = so3_exp(Vec3(0.4 * double(i), 1.0, -0.5));
  const auto raw = session(truth, rng, nullptr, true);
  CalibrationParams p;
  p.npose = true;
  const Calibration c = calibrate(raw, 0, 60, 60, 180, p);
  for (int i = 0; i < kImus; ++i)
    EXPECT_LT(geodesic_angle(c.R_sb[size_t(i)], truth.R_sb[size_t(i)]) / kDeg, 2.0) << i;
  const Calibration wrong =
      calibrate(raw, 0, 60, 60, 180);  // taken for a T-pose: forearms 90 deg off
  EXPECT_GT(geodesic_angle(wrong.R_sb[0], truth.R_sb[0]) / kDeg, 80.0);
}

TEST(Calibration, RefusesMovementWithARetryMessage) {
  std::mt19937 rng(9);
  Calibration truth;
  truth.R_mi.fill(so3_exp(Vec3(0.1, 1.0, 0)));
  for (auto& R : truth.R_sb) R = so3_exp(Vec3(0.5, 0.2, 0));
  auto raw = session(truth, rng, nullptr);
  for (int t = 100; t < 180; ++t)
    raw[size_t(t)].R_is[2] = raw[size_t(t)].R_is[2] * so3_exp(Vec3(0, 0.3, 0));  // a shank moves
  try {
    calibrate(raw, 0, 60, 60, 180);
    FAIL() << "accepted a moving T-pose";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("left_lower_leg moved"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("retry"), std::string::npos);
  }
  EXPECT_THROW(calibrate(raw, 0, 0, 60, 180), Error);
  const std::string path = ::testing::TempDir() + "/cal.json";
  const Calibration c = calibrate(raw, 0, 60, 60, 100);
  save_calibration(path, c);
  const Calibration back = load_calibration(path);
  EXPECT_LT((back.R_mi[2] - c.R_mi[2]).norm(), 1e-12);
  EXPECT_LT((back.R_sb[3] - c.R_sb[3]).norm(), 1e-12);
  // issue 16: zero, skewed and 4 x 4 matrices were accepted (the root travelled 1e4-1e19 m)
  nlohmann::json j = nlohmann::json::parse(TextFile::load(path).content());
  auto refused = [&](const char* what, auto&& change) {
    nlohmann::json k = j;
    change(k);
    const std::string bad = ::testing::TempDir() + "/cal_" + what + ".json";
    write_text_file(bad, k.dump());
    try {
      load_calibration(bad);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(refused("zero",
                    [](auto& k) {
                      k["R_sb"]["head"] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
                    })
                .find("R_sb.head: not a rotation matrix"),
            std::string::npos);
  EXPECT_NE(refused("skew",
                    [](auto& k) {
                      k["R_sb"]["pelvis"] = {{1, 0.2, 0}, {0, 1, 0}, {0, 0, 1}};
                    })
                .find("not a rotation"),
            std::string::npos);
  EXPECT_NE(refused("mirror",
                    [](auto& k) {
                      k["R_sb"]["pelvis"] = {{-1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
                    })
                .find("not a rotation"),
            std::string::npos);
  EXPECT_NE(
      refused("4x4",
              [](auto& k) {
                k["R_sb"]["pelvis"] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
              })
          .find("3 x 3"),
      std::string::npos);
}

}  // namespace
}  // namespace psp::pipeline
