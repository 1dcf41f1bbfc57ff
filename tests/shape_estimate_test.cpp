// The stature estimate (issue 18): honest when the motion says nothing (a still wearer: the
// population prior and its large uncertainty, with a message), informative when the body moves,
// on a network of the shipped layout (its weights do not matter for these checks).
#include "pipeline/shape_estimate.h"

#include <gtest/gtest.h>

#include <cmath>

#include "body/body_tables.h"
#include "gait_fixture.h"
#include "nn/pose_features.h"
#include "nn/rnn.h"

namespace psp {
namespace {

// a small shape network with its shipped layout (75 -> 2); its weights do not matter here
nn::FastNet tiny_shape_net() {
  nn::RnnConfig c = nn::subnet_spec(nn::SubNet::shape).config;
  c.hidden = 8;
  c.layers = 1;
  nn::Rnn net(c, 3);
  const std::string path = ::testing::TempDir() + "/shape_tiny.npz";
  net.export_npz(path);
  return nn::load_fast_net(path);
}

std::vector<ImuFrame> session(double stand_s, double walk_s) {
  test::GaitParams g;
  g.stand_s = stand_s;
  g.walk_s = walk_s;
  const synth::ImuFrames f = synth::simulate_clean(
      test::npose_then_walk(g), body::embedded_tables().template_body.imu_offsets);
  std::vector<ImuFrame> frames;
  for (int t = 0; t < f.n_frames(); ++t)
    frames.push_back({f.R_mb[size_t(t)], f.acc_m[size_t(t)], f.gyro_m[size_t(t)]});
  return frames;
}

TEST(ShapeEstimate, AStillWearerGetsThePriorWithALargeUncertaintyAndAMessage) {
  const nn::FastNet net = tiny_shape_net();
  const pipeline::ShapeEstimate e = pipeline::estimate_stature(net, session(20, 0), 60);
  EXPECT_GE(e.windows, 7);
  EXPECT_EQ(e.moving_windows, 0);
  EXPECT_FALSE(e.informative);
  EXPECT_FALSE(e.confident);
  EXPECT_GT(e.sigma_m, 0.10);
  EXPECT_NE(e.message.find("hardly moved"), std::string::npos) << e.message;
}

TEST(ShapeEstimate, WalkingWindowsAreFusedAndLostSamplesHeld) {
  const nn::FastNet net = tiny_shape_net();
  std::vector<ImuFrame> frames = session(2, 18);
  const pipeline::ShapeEstimate e = pipeline::estimate_stature(net, frames, 60);
  EXPECT_TRUE(e.informative);
  EXPECT_GE(e.moving_windows, 6);
  EXPECT_LT(e.moving_windows, e.windows + 1);
  EXPECT_TRUE(std::isfinite(e.height_m) && std::isfinite(e.sigma_m));
  EXPECT_GE(e.sigma_m, pipeline::ShapeParams{}.sigma_floor_m);
  // by default the windows of one wearer are not independent evidence: counting them as such
  // shrinks the stated sigma by about the square root of their number
  pipeline::ShapeParams independent;
  independent.independent_windows = 1e9;
  independent.sigma_floor_m = 0;
  pipeline::ShapeParams correlated = independent;
  correlated.independent_windows = 1;
  const double s_ind = pipeline::estimate_stature(net, frames, 60, independent).sigma_m,
               s_cor = pipeline::estimate_stature(net, frames, 60, correlated).sigma_m;
  EXPECT_NEAR(s_cor / s_ind, std::sqrt(double(e.moving_windows)), 1e-6 * s_cor / s_ind);
  for (size_t t = 300; t < 330; ++t) frames[t].acc_m[2] = Vec3::Constant(NAN);  // lost samples
  const pipeline::ShapeEstimate held = pipeline::estimate_stature(net, frames, 60);
  EXPECT_TRUE(std::isfinite(held.height_m) && std::isfinite(held.sigma_m));
  EXPECT_NEAR(held.height_m, e.height_m, 0.05);
  // too short to say anything
  frames.resize(20);
  EXPECT_FALSE(pipeline::estimate_stature(net, frames, 60).informative);
}

}  // namespace
}  // namespace psp
