// A wearer standing still comes out standing (issue 14: still sensors in the exact T-pose gave
// knee flexion 15 deg and hip 11 deg, in the N-pose 20 / 27 deg and the pelvis 6-12 cm low; the
// v2 networks 5 / 2 and 9 / 12 deg; with psp's standing prior (TrackerParams) below 5 deg).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "body/joint_angles.h"
#include "body/user_body.h"
#include "pipeline/offline.h"
#include "pipeline/tracker.h"

namespace psp::pipeline {
namespace {

std::string models() {
  const char* m = std::getenv("PSP_TEST_MODELS");
  return m ? m : std::string(PSP_SOURCE_DIR) + "/models";
}

io::ImuRecording still(bool npose, int frames) {
  io::ImuRecording r;
  for (int t = 0; t < frames; ++t) {
    ImuFrame f;
    for (int i = 0; i < kImus; ++i)
      f.R_mb[size_t(i)] = body::npose_bone(npose ? i : 5), f.acc_m[size_t(i)].setZero(),
      f.gyro_m[size_t(i)].setZero();
    r.frames.push_back(f);
  }
  return r;
}

class Standing : public ::testing::TestWithParam<std::tuple<double, bool, const char*>> {};

TEST_P(Standing, StillSensorsGiveAStraightUprightBody) {
  const auto [height, npose, method] = GetParam();
  TrackerParams p;
  p.method = parse_method(method);
  const body::UserBody body = body::make_body({height, -1, 'm'});
  const TrackerModel model(models(), body, p);
  const TrackResult r =
      track_recording(model, still(npose, 600), false, npose ? StartPose::npose : StartPose::tpose);
  const body::MotionAnalysis a = body::analyse_motion(r.motion);
  double hip = 0, knee = 0, low = 0;
  for (size_t t = 300; t < a.joints_w.size(); ++t)
    for (int s = 0; s < 2; ++s) {
      hip = std::max(hip, std::abs(a.hip_flexion_deg[t][size_t(s)]));
      knee = std::max(knee, std::abs(a.knee_flexion_deg[t][size_t(s)]));
      low = std::max(low, body.shape.offsets[0].y() - a.pelvis_height_m[t]);
    }
  std::printf("[ standing ] %s %.2f m %s: hip %.1f deg, knee %.1f deg, pelvis %.1f cm low\n",
              method, height, npose ? "N-pose" : "T-pose", hip, knee, low * 100);
  EXPECT_LT(hip, 5.0);
  EXPECT_LT(knee, 5.0);
  EXPECT_LT(std::abs(low), 0.03);
}

INSTANTIATE_TEST_SUITE_P(Poses, Standing,
                         ::testing::Values(std::make_tuple(1.15, false, "psp"),
                                           std::make_tuple(1.15, true, "psp"),
                                           std::make_tuple(1.75, false, "psp"),
                                           std::make_tuple(1.75, true, "psp")));
// (pnp, the baseline as published, has no standing prior: hip 12, knee 9 deg in the N-pose)

}  // namespace
}  // namespace psp::pipeline
