// The IMU recording format (docs/recording.md): round trips, and clear errors for bad files.
#include "io/imu_recording.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/error.h"

namespace psp::io {
namespace {

ImuRecording sample(int frames) {
  ImuRecording r;
  r.height_m = 1.12;
  r.age = 6;
  r.sex = 'f';
  for (int t = 0; t < frames; ++t) {
    ImuFrame f;
    for (int i = 0; i < kImus; ++i) {
      f.R_mb[size_t(i)] = so3_exp(Vec3(0.01 * t, 0.2 * i, -0.1));
      f.acc_m[size_t(i)] = Vec3(0.1 * t, i, -1);
      f.gyro_m[size_t(i)] = Vec3(0.5, -0.25 * i, 0.125);
    }
    r.frames.push_back(f);
    std::array<Mat3, body::kNumJoints> pose;
    pose.fill(so3_exp(Vec3(0.1, 0, 0.02 * t)));
    r.gt_pose.push_back(pose);
    r.gt_trans.push_back(Vec3(0, 0.6, 0.01 * t));
  }
  return r;
}

std::string write(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

std::string error_of(const std::string& path) {
  try {
    read_imu_recording(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ImuRecording, NpzAndCsvRoundTrip) {
  const ImuRecording r = sample(20);
  const std::string npz = ::testing::TempDir() + "/rec.npz",
                    csv = ::testing::TempDir() + "/rec.csv";
  write_imu_recording_npz(npz, r);
  write_imu_recording_csv(csv, r);
  for (const std::string& p : {npz, csv}) {
    const ImuRecording b = read_imu_recording(p);
    ASSERT_EQ(b.frames.size(), 20u) << p;
    EXPECT_NEAR(b.fps, 60, 1e-9);
    for (int t = 0; t < 20; ++t)
      for (int i = 0; i < kImus; ++i) {
        EXPECT_LT(
            (b.frames[size_t(t)].R_mb[size_t(i)] - r.frames[size_t(t)].R_mb[size_t(i)]).norm(),
            1e-5);
        EXPECT_LT(
            (b.frames[size_t(t)].acc_m[size_t(i)] - r.frames[size_t(t)].acc_m[size_t(i)]).norm(),
            1e-4);
        EXPECT_LT(
            (b.frames[size_t(t)].gyro_m[size_t(i)] - r.frames[size_t(t)].gyro_m[size_t(i)]).norm(),
            1e-4);
      }
  }
  const ImuRecording b = read_imu_recording(npz);  // ground truth and wearer travel in the npz
  ASSERT_EQ(b.gt_pose.size(), 20u);
  EXPECT_LT((b.gt_pose[7][3] - r.gt_pose[7][3]).norm(), 1e-5);
  EXPECT_LT((b.gt_trans[9] - r.gt_trans[9]).norm(), 1e-6);
  EXPECT_NEAR(b.height_m, 1.12, 1e-6);
  EXPECT_NEAR(b.age, 6, 1e-6);
  EXPECT_EQ(b.sex, 'f');
}

// Issue 16: a NaN ground truth seeded the tracker with NaN (8,280 of 8,640 outputs NaN, exit 0)
TEST(ImuRecording, NonFiniteGroundTruthAndAbsurdWearerAreRefused) {
  const std::string path = ::testing::TempDir() + "/bad_gt.npz";
  ImuRecording r = sample(10);
  r.gt_pose[3][5] = Mat3::Constant(std::nan(""));
  write_imu_recording_npz(path, r);
  EXPECT_NE(error_of(path).find("gt_pose[3]: nan is not a finite value"), std::string::npos)
      << error_of(path);
  r = sample(10);
  r.gt_trans[7].y() = HUGE_VAL;
  write_imu_recording_npz(path, r);
  EXPECT_NE(error_of(path).find("gt_trans[7]: inf"), std::string::npos) << error_of(path);
  r = sample(10);
  r.height_m = 1e300;
  write_imu_recording_npz(path, r);
  EXPECT_NE(error_of(path).find("height_m: one stature in metres"), std::string::npos)
      << error_of(path);
}

TEST(ImuRecording, CsvErrorsNameLineAndField) {
  const std::string h = "time,sensor,qw,qx,qy,qz,ax,ay,az,gx,gy,gz\n";
  std::string frame;
  const char* names[] = {"left_forearm",    "right_forearm", "left_lower_leg",
                         "right_lower_leg", "head",          "pelvis"};
  for (const char* n : names) frame += std::string("0,") + n + ",1,0,0,0,0,0,0,0,0,0\n";
  EXPECT_NE(error_of(write("a.csv", "time,sensor\n")).find("a.csv:1: header"), std::string::npos);
  EXPECT_NE(
      error_of(write("b.csv", h + frame.substr(0, frame.rfind("0,pelvis")))).find("pelvis missing"),
      std::string::npos);
  EXPECT_NE(error_of(write("c.csv", h + "0,left_forearm,1,0,0,0,x,0,0,0,0,0\n"))
                .find("c.csv:2: ax: not a number"),
            std::string::npos);
  EXPECT_NE(error_of(write("d.csv", h + "0,left_knee,1,0,0,0,0,0,0,0,0,0\n"))
                .find("d.csv:2: sensor: unknown"),
            std::string::npos);
  EXPECT_NE(error_of(write("e.csv", h + "0,head,2,0,0,0,0,0,0,0,0,0\n")).find("quaternion norm"),
            std::string::npos);
  std::string slow;  // 100 Hz
  for (int t = 0; t < 3; ++t)
    for (const char* n : names)
      slow += std::to_string(t * 0.01) + "," + n + ",1,0,0,0,0,0,0,0,0,0\n";
  EXPECT_NE(error_of(write("f.csv", h + slow)).find("60 Hz"), std::string::npos);
  EXPECT_NE(error_of(write("g.txt", h)).find("unknown recording type"), std::string::npos);
  // a NaN sample is kept and counted, not an error
  std::string second;
  for (const char* n : names)
    second += std::string("0.0166667,") + n + ",1,0,0,0," + (n == names[2] ? "nan" : "0") +
              ",0,0,0,0,0\n";
  const ImuRecording r = read_imu_recording(write("h.csv", h + frame + second));
  EXPECT_EQ(r.frames.size(), 2u);
  EXPECT_EQ(r.nan_samples, 1);
  EXPECT_TRUE(std::isnan(r.frames[1].acc_m[2].x()));
}

}  // namespace
}  // namespace psp::io
