// The stature estimate (issue 18): its physics (the same motion on a body k times the size gives
// every leaf ratio ln k larger, whatever the network says), honesty when the motion says nothing
// (a still wearer: the population prior and its large uncertainty, with a message), lost samples,
// the calibration fit and its file. A small kinematic network of the shipped layout; its weights
// do not matter for these checks.
#include "pipeline/shape_estimate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "body/body_tables.h"
#include "core/error.h"
#include "gait_fixture.h"
#include "nn/pose_features.h"
#include "nn/rnn.h"
#include "pipeline/mirror.h"

namespace psp {
namespace {

// kin_band: the network is taken as trained on band-passed targets (it is compared unfiltered);
// n_in: its inputs (nn::kKinInputsRatios: the sensors' relative sizes too)
pipeline::ShapeModel tiny_model(const pipeline::ShapeCalibration& cal = {}, bool kin_band = false,
                                int n_in = nn::kKinInputs) {
  nn::RnnConfig c = nn::subnet_spec(nn::SubNet::kin).config;
  c.in = n_in;
  c.hidden = 8;
  c.layers = 1;
  nn::Rnn net(c, 3);
  const std::string path = ::testing::TempDir() + "/kin_tiny.npz";
  net.export_npz(path);
  const std::array<double, 2> band = kin_band
                                         ? std::array<double, 2>{cal.band_low_hz, cal.band_high_hz}
                                         : std::array<double, 2>{0, 0};
  return pipeline::make_shape_model(nn::load_fast_net(path), cal, 60, band);
}

// the gait fixture's session on the template scaled by k (sites and path scaled with it)
std::vector<ImuFrame> session(double stand_s, double walk_s, double k = 1) {
  test::GaitParams g;
  g.stand_s = stand_s;
  g.walk_s = walk_s;
  body::Motion m = test::npose_then_walk(g);
  m.shape = body::scale_to_height(m.shape, m.shape.height * k);
  for (Vec3& r : m.root_w) r *= k;  // the whole motion scaled: every acceleration k times
  std::array<Vec3, kImus> sites = body::embedded_tables().template_body.imu_offsets;
  for (Vec3& s : sites) s *= k;
  const synth::ImuFrames f = synth::simulate_clean(m, sites);
  std::vector<ImuFrame> frames;
  for (int t = 0; t < f.n_frames(); ++t)
    frames.push_back({f.R_mb[size_t(t)], f.acc_m[size_t(t)], f.gyro_m[size_t(t)]});
  return frames;
}

// with a full-band network (its prediction band-passed like the measurement), with one
// trained on band-passed targets (compared as it is), and with one that reads the sensors'
// relative sizes too (96 inputs)
// and with the energies weighted per segment (ShapeCalibration::segment_s), and with the mirrored
// pass (ShapeCalibration::mirror)
enum class KinVariant { full_band, band_passed, ratios, segmented, mirrored };
class ShapeScale : public ::testing::TestWithParam<KinVariant> {};

TEST_P(ShapeScale, ABodyKTimesTheSizeHasEveryRatioLnKLarger) {
  const bool kin_band = GetParam() == KinVariant::band_passed;
  const int n_in = GetParam() == KinVariant::ratios ? nn::kKinInputsRatios : nn::kKinInputs;
  const std::vector<ImuFrame> frames = session(2, 18);
  pipeline::ShapeCalibration
      cal;  // the adult at 1.7 m (an untrained network's ratios are arbitrary)
  if (GetParam() == KinVariant::segmented) cal.segment_s = 3, cal.segment_power = 4;
  cal.mirror = GetParam() == KinVariant::mirrored;
  pipeline::ShapeCalibration::Row& row = cal.rows[0];
  row.c0 = std::log(1.7);
  const pipeline::ShapeEstimate raw =
      pipeline::estimate_stature(tiny_model(cal, kin_band, n_in), frames);
  for (int i = 0; i < pipeline::kShapeFeatures; ++i)
    row.c0 -= row.w[size_t(i)] * raw.features[size_t(i)];
  const pipeline::ShapeModel m = tiny_model(cal, kin_band, n_in);
  const pipeline::ShapeEstimate adult = pipeline::estimate_stature(m, frames);
  const pipeline::ShapeEstimate child = pipeline::estimate_stature(m, session(2, 18, 0.6));
  EXPECT_NEAR(adult.height_m, 1.7, 1e-9);
  ASSERT_TRUE(adult.informative && child.informative);
  for (int i = 0; i < pipeline::kShapeFeatures; ++i)  // both estimates of every leaf sensor
    EXPECT_NEAR(child.features[size_t(i)] - adult.features[size_t(i)], std::log(0.6), 1e-3)
        << kImuNames[size_t(i % pipeline::kLeafImus)] << " feature " << i;
  double sum_w = 0;
  for (double w : m.cal.rows[0].w) sum_w += w;  // the calibration maps ln k to sum(w) ln k
  EXPECT_NEAR(child.height_m / adult.height_m, std::pow(0.6, sum_w), 1e-3);
  EXPECT_GT(adult.moving_seconds, 15);
  EXPECT_GE(adult.sigma_m, pipeline::ShapeParams{}.sigma_floor_m);
}

INSTANTIATE_TEST_SUITE_P(KinTarget, ShapeScale,
                         ::testing::Values(KinVariant::full_band, KinVariant::band_passed,
                                           KinVariant::ratios, KinVariant::segmented,
                                           KinVariant::mirrored),
                         [](const auto& i) {
                           return i.param == KinVariant::full_band     ? "FullBand"
                                  : i.param == KinVariant::band_passed ? "BandPassed"
                                  : i.param == KinVariant::ratios      ? "WithRatios"
                                  : i.param == KinVariant::segmented   ? "Segmented"
                                                                       : "Mirrored";
                         });

// ShapeCalibration::mirror: every network also on the mirrored signals, as a second source of
// features; the mirror image of a session then gives exactly the features of the session with
// left and right swapped, which one untrained network alone does not; the flag round-trips
TEST(ShapeEstimate, TheMirroredPassAnswersAMirroredSessionWithLeftAndRightSwapped) {
  const std::vector<ImuFrame> frames = session(2, 10);
  std::vector<ImuFrame> mirrored(frames.size());
  for (size_t t = 0; t < frames.size(); ++t) pipeline::mirror_frame(frames[t], mirrored[t]);
  for (bool mirror : {true, false}) {
    pipeline::ShapeCalibration cal;
    cal.mirror = mirror;
    const pipeline::ShapeModel m = tiny_model(cal);
    EXPECT_EQ(pipeline::shape_sources(m), mirror ? 2u : 1u);
    const auto a = pipeline::estimate_stature(m, frames),
               b = pipeline::estimate_stature(m, mirrored);
    ASSERT_TRUE(a.informative && b.informative);
    double worst = 0;
    for (int i = 0; i < pipeline::kShapeFeatures; ++i) {
      const int leaf = i % pipeline::kLeafImus, other = pipeline::mirror_imu(leaf);
      worst =
          std::max(worst, std::abs(b.features[size_t(i)] - a.features[size_t(i - leaf + other)]));
    }
    if (mirror)
      EXPECT_LT(worst, 1e-6);
    else
      EXPECT_GT(worst, 1e-4);
  }
  pipeline::ShapeCalibration cal;
  cal.mirror = true;
  const std::string path = ::testing::TempDir() + "/mirror_cal.json";
  pipeline::write_shape_calibration(cal, path);
  EXPECT_TRUE(pipeline::read_shape_calibration(path).mirror);
}

// The kinematic input carries no size: the same walk on a body 0.6 times the size gives the same
// 96 numbers once it moves (the shapes and the relative sizes), and the relative sizes do tell the
// sensors apart (a forearm swings more than the pelvis moves); the plain 90 are the first 90 of
// them.
TEST(ShapeEstimate, TheKinematicInputIsTheSameOnASmallerBody) {
  const std::vector<ImuFrame> adult = session(2, 10), child = session(2, 10, 0.6);
  nn::KinInputState sa, sc, s90;
  float xa[nn::kKinInputsRatios], xc[nn::kKinInputsRatios], x90[nn::kKinInputs];
  double spread = 0;
  for (size_t t = 0; t < adult.size(); ++t) {
    nn::kin_input(adult[t], 60, sa, xa, true);
    nn::kin_input(child[t], 60, sc, xc, true);
    nn::kin_input(adult[t], 60, s90, x90);
    // once walking (in the clean N-pose every acceleration is 0 and only the guard is left)
    for (int k = 0; k < nn::kKinInputsRatios && t >= 150; ++k)
      ASSERT_NEAR(xa[k], xc[k], 1e-4) << "frame " << t << " input " << k;
    for (int k = 0; k < nn::kKinInputs; ++k) ASSERT_EQ(xa[k], x90[k]) << k;
    if (t + 1 == adult.size())
      for (int i = 0; i < kImus; ++i) spread = std::max(spread, std::abs(double(xa[90 + i])));
  }
  EXPECT_GT(spread, 0.3);  // at least a factor 1.35 between a sensor's RMS and the mean
}

// A network trained on band-passed targets is compared as it is: the predicted energy is the sum
// of its squared outputs; a full-band one's outputs pass through the band first.
TEST(ShapeEstimate, ABandPassedNetworkIsComparedUnfiltered) {
  const std::vector<ImuFrame> frames = session(2, 8);
  const pipeline::ShapeModel banded = tiny_model({}, true), full = tiny_model({}, false);
  pipeline::ShapeState sb = pipeline::make_shape_state(banded),
                       sf = pipeline::make_shape_state(full);
  nn::FastState net = nn::make_state(banded.kin[0].net);
  nn::KinInputState in;
  std::array<double, pipeline::kLeafImus> want{}, want_full{};
  const BandPass q = band_pass(full.cal.band_low_hz, full.cal.band_high_hz, 60);
  std::array<BandPassState, 15> st{};
  for (size_t t = 0; t < frames.size(); ++t) {
    pipeline::shape_step(banded, sb, frames[t]);
    pipeline::shape_step(full, sf, frames[t]);
    float x[90], y[15];
    nn::kin_input(frames[t], 60, in, x);
    nn::fast_step(banded.kin[0].net, net, x, y);
    for (int k = 0; k < 15; ++k) {
      const double b = band_step(q, st[size_t(k)], double(y[k]));
      if (double(t + 1) <= banded.cal.warmup_s * 60) continue;
      want[size_t(k / 3)] += double(y[k]) * double(y[k]);
      want_full[size_t(k / 3)] += b * b;
    }
  }
  for (int i = 0; i < pipeline::kLeafImus; ++i) {
    EXPECT_NEAR(sb.kin[0].e_pp[size_t(i)], want[size_t(i)], 1e-6 * want[size_t(i)]) << i;
    EXPECT_NEAR(sf.kin[0].e_pp[size_t(i)], want_full[size_t(i)], 1e-6 * want_full[size_t(i)]) << i;
    EXPECT_GT(std::abs(want[size_t(i)] - want_full[size_t(i)]), 1e-3 * want[size_t(i)]) << i;
    EXPECT_DOUBLE_EQ(sb.e_mm[size_t(i)], sf.e_mm[size_t(i)]) << i;  // the measurement alike
  }
}

// Two networks: each gives the ten features and the estimate averages them; a model folder with
// both loads them as its calibration names them, and a missing one is named.
TEST(ShapeEstimate, TwoNetworksAverageTheirFeatures) {
  const std::string dir = ::testing::TempDir() + "/two_kin_models";
  std::filesystem::create_directories(dir);
  nn::RnnConfig c = nn::subnet_spec(nn::SubNet::kin).config;
  c.hidden = 8;
  c.layers = 1;
  nn::Rnn(c, 3).export_npz(dir + "/kin.npz");
  nn::Rnn(c, 4).export_npz(dir + "/kin_band.npz");
  std::ofstream(dir + "/kin_band.json") << R"({"target_band_hz": [0.3, 1.0]})";
  pipeline::ShapeCalibration cal;
  cal.networks = {"kin", "kin_band"};
  pipeline::write_shape_calibration(cal, dir + "/shape_calibration.json");
  const pipeline::ShapeModel both = pipeline::load_shape_model(dir, 60);
  ASSERT_EQ(both.kin.size(), 2u);
  EXPECT_FALSE(both.kin[0].band_passed);
  EXPECT_TRUE(both.kin[1].band_passed);
  const pipeline::ShapeModel a =
      pipeline::make_shape_model(nn::load_fast_net(dir + "/kin.npz"), {}, 60);
  const pipeline::ShapeModel b =
      pipeline::make_shape_model(nn::load_fast_net(dir + "/kin_band.npz"), {}, 60, {0.3, 1.0});
  const std::vector<ImuFrame> frames = session(2, 8);
  const auto ea = pipeline::estimate_stature(a, frames), eb = pipeline::estimate_stature(b, frames),
             e2 = pipeline::estimate_stature(both, frames);
  ASSERT_TRUE(ea.informative && eb.informative && e2.informative);
  for (int i = 0; i < pipeline::kShapeFeatures; ++i) {
    EXPECT_NEAR(e2.features[size_t(i)], (ea.features[size_t(i)] + eb.features[size_t(i)]) / 2, 1e-9)
        << i;
    EXPECT_GT(std::abs(ea.features[size_t(i)] - eb.features[size_t(i)]), 1e-6) << i;
  }
  std::filesystem::remove(dir + "/kin_band.npz");
  try {
    pipeline::load_shape_model(dir, 60);
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("kin_band.npz"), std::string::npos) << e.what();
  }
}

// The network's band is read from kin.json and must be the calibration's.
TEST(ShapeEstimate, TheNetworksBandIsReadAndMustBeTheCalibrations) {
  const std::string dir = ::testing::TempDir() + "/kin_band_models";
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/kin.json") << R"({"config": {}, "target_band_hz": [0.3, 1.0]})";
  EXPECT_EQ(pipeline::kin_target_band(dir), (std::array<double, 2>{0.3, 1.0}));
  std::ofstream(dir + "/kin.json") << R"({"config": {}})";  // an older, full-band network
  EXPECT_EQ(pipeline::kin_target_band(dir), (std::array<double, 2>{0, 0}));
  std::ofstream(dir + "/kin.json") << R"({"target_band_hz": [1.0]})";
  try {
    pipeline::kin_target_band(dir);
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("kin.json: target_band_hz"), std::string::npos)
        << e.what();
  }
  pipeline::ShapeCalibration cal;
  cal.band_high_hz = 2.0;  // the network predicts 0.3-1 Hz: not comparable
  try {
    tiny_model(cal, false);  // a full-band network goes with any band
    pipeline::make_shape_model(tiny_model().kin[0].net, cal, 60, {0.3, 1.0});
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("0.3-1 Hz"), std::string::npos) << e.what();
  }
}

// Segments (ShapeCalibration::segment_s): each segment's energies enter a leaf sensor's sums
// weighted by max(0, c)^p, c the segment's correlation of prediction and measurement, and the
// unfinished segment by its own. Recomputed here from the unweighted sums read at every segment's
// end; one segment longer than the recording changes no feature (its weight cancels in each ratio).
TEST(ShapeEstimate, SegmentsWeighTheirEnergiesByThePredictionsCorrelation) {
  const std::vector<ImuFrame> frames = session(2, 15.5);  // 16.5 s counted: 5 segments and a half
  pipeline::ShapeCalibration seg;
  seg.segment_s = 3;
  seg.segment_power = 2;
  const pipeline::ShapeModel off = tiny_model(), on = tiny_model(seg);
  pipeline::ShapeState s = pipeline::make_shape_state(off);
  using Sums = std::array<double, 3 * pipeline::kLeafImus>;  // mm, pp, mp per leaf
  auto sums = [&s] {
    Sums x{};
    for (int i = 0; i < pipeline::kLeafImus; ++i) {
      x[size_t(i)] = s.e_mm[size_t(i)];
      x[size_t(5 + i)] = s.kin[0].e_pp[size_t(i)];
      x[size_t(10 + i)] = s.kin[0].e_mp[size_t(i)];
    }
    return x;
  };
  std::vector<Sums> ends;  // the unweighted sums at every segment's end, then at the last frame
  const size_t warmup = 60, per_segment = 180;
  for (size_t t = 0; t < frames.size(); ++t) {
    pipeline::shape_step(off, s, frames[t]);
    if (t + 1 > warmup && (t + 1 - warmup) % per_segment == 0) ends.push_back(sums());
  }
  ends.push_back(sums());
  ASSERT_EQ(ends.size(), 6u);
  Sums total{}, before{};
  double lowest = 1;
  for (const Sums& e : ends) {
    for (int i = 0; i < pipeline::kLeafImus; ++i) {
      const double mm = e[size_t(i)] - before[size_t(i)],
                   pp = e[size_t(5 + i)] - before[size_t(5 + i)],
                   mp = e[size_t(10 + i)] - before[size_t(10 + i)];
      const double c = std::clamp(mp / std::sqrt(mm * pp), 0.0, 1.0), w = std::max(c * c, 1e-6);
      lowest = std::min(lowest, c);
      total[size_t(i)] += w * mm;
      total[size_t(5 + i)] += w * pp;
      total[size_t(10 + i)] += w * mp;
    }
    before = e;
  }
  EXPECT_LT(lowest, 0.9);  // the weights differ: the check below is not the unweighted one
  const pipeline::ShapeEstimate e = pipeline::estimate_stature(on, frames),
                                plain = pipeline::estimate_stature(off, frames);
  ASSERT_TRUE(e.informative);
  double moved = 0;
  for (int i = 0; i < pipeline::kLeafImus; ++i) {
    const double mm = total[size_t(i)], pp = total[size_t(5 + i)],
                 mp = std::max(total[size_t(10 + i)], 0.1 * std::sqrt(mm * pp));
    EXPECT_NEAR(e.features[size_t(i)], 0.5 * std::log(mm / pp), 1e-9) << i;
    EXPECT_NEAR(e.features[size_t(5 + i)], std::log(mm / mp), 1e-9) << i;
    moved += std::abs(e.features[size_t(i)] - plain.features[size_t(i)]);
  }
  EXPECT_GT(moved, 1e-4);
  pipeline::ShapeCalibration one = seg;
  one.segment_s = 100;
  const pipeline::ShapeEstimate whole = pipeline::estimate_stature(tiny_model(one), frames);
  for (int i = 0; i < pipeline::kShapeFeatures; ++i)
    EXPECT_NEAR(whole.features[size_t(i)], plain.features[size_t(i)], 1e-9) << i;
  // the file keeps them; an older file (none) reads as off
  const std::string path = ::testing::TempDir() + "/seg_cal.json";
  pipeline::write_shape_calibration(seg, path);
  const pipeline::ShapeCalibration back = pipeline::read_shape_calibration(path);
  EXPECT_EQ(back.segment_s, 3);
  EXPECT_EQ(back.segment_power, 2);
  seg.segment_s = -1;
  std::string why;
  EXPECT_FALSE(seg.validate(&why));
  EXPECT_NE(why.find("segment_s"), std::string::npos) << why;
}

TEST(ShapeEstimate, AStillWearerGetsThePriorWithALargeUncertaintyAndAMessage) {
  const pipeline::ShapeModel m = tiny_model();
  const pipeline::ShapeEstimate e = pipeline::estimate_stature(m, session(20, 0));
  EXPECT_NEAR(e.seconds, 20, 0.1);
  EXPECT_EQ(e.moving_seconds, 0);
  EXPECT_FALSE(e.informative);
  EXPECT_FALSE(e.confident);
  EXPECT_GT(e.sigma_m, 0.10);
  EXPECT_NE(std::string(e.message).find("hardly moved"), std::string::npos) << e.message;
  std::vector<ImuFrame> brief = session(2, 18);
  brief.resize(20);
  EXPECT_FALSE(pipeline::estimate_stature(m, brief).informative);
}

TEST(ShapeEstimate, LostSamplesAreHeldAndCounted) {
  const pipeline::ShapeModel m = tiny_model();
  std::vector<ImuFrame> frames = session(2, 18);
  const pipeline::ShapeEstimate e = pipeline::estimate_stature(m, frames);
  for (size_t t = 300; t < 330; ++t) frames[t].acc_m[2] = Vec3::Constant(NAN);
  pipeline::ShapeState st = pipeline::make_shape_state(m);
  for (const ImuFrame& f : frames) pipeline::shape_step(m, st, f);
  EXPECT_EQ(st.held_frames, 30);
  const pipeline::ShapeEstimate held = pipeline::shape_current(m, st);
  EXPECT_TRUE(std::isfinite(held.height_m) && std::isfinite(held.sigma_m));
  EXPECT_NEAR(held.height_m, e.height_m, 0.05);
  // a sensor that never delivers (a lower-body set): no estimate, and it says why
  for (ImuFrame& f : frames) f.acc_m[0] = Vec3::Constant(NAN);
  const pipeline::ShapeEstimate none = pipeline::estimate_stature(m, frames);
  EXPECT_FALSE(none.informative);
  EXPECT_GT(none.sigma_m, 0.10);
  EXPECT_NE(std::string(none.message).find("all six"), std::string::npos) << none.message;
}

// Samples from a known calibration: per window, ln h linear in the features plus the pairs' terms,
// its noise growing with the features' decorrelation by a known slope.
struct ShapeTruth {
  double window_s, moving_s, c0, sigma, slope;
  std::array<double, pipeline::kShapeFeatures> w;
  std::array<double, pipeline::kShapePairs> q;
};

std::vector<pipeline::ShapeSample> samples_of_truth(const std::vector<ShapeTruth>& truth, int n) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01(0, 1);
  std::vector<pipeline::ShapeSample> samples;
  for (const ShapeTruth& t : truth)
    for (int k = 0; k < n; ++k) {
      pipeline::ShapeSample s;
      for (double& x : s.features) x = 0.3 * n01(rng);
      const auto pairs = pipeline::shape_pairs(s.features);
      double log_h = t.c0;
      for (size_t i = 0; i < s.features.size(); ++i) log_h += t.w[i] * s.features[i];
      for (size_t i = 0; i < pairs.size(); ++i) log_h += t.q[i] * pairs[i];
      const double d = pipeline::shape_decorrelation(s.features);  // mean 0 here
      s.window_s = t.window_s;
      s.moving_seconds = t.moving_s;
      s.height_m = std::exp(log_h + (t.sigma + t.slope * d) * n01(rng));
      samples.push_back(s);
    }
  return samples;
}

TEST(ShapeEstimate, TheFitRecoversAKnownCalibrationPerWindowAndItsFileRoundTrips) {
  std::array<double, pipeline::kShapePairs> q{};
  q[0] = 0.5;   // arms x arms
  q[7] = -0.4;  // legs x legs-cross
  const std::vector<ShapeTruth> truth{
      ShapeTruth{5, 4, 0.40, 0.10, 0.0, {0.2, 0.1, 0.1, 0.1, 0.0, 0.1, 0.0, -0.1, 0.0, 0.05}, {}},
      ShapeTruth{40, 36, 0.55, 0.02, 0.02, {0.3, 0.3, 0.2, 0.2, 0.1, 0.0, 0.1, 0.0, 0.2, 0.0}, q}};
  const std::vector<pipeline::ShapeSample> samples = samples_of_truth(truth, 4000);
  const pipeline::ShapeCalibration c = pipeline::fit_shape_calibration(samples, {});
  ASSERT_EQ(c.rows.size(), 2u);
  for (size_t r = 0; r < 2; ++r) {
    EXPECT_NEAR(c.rows[r].moving_s, truth[r].moving_s, 1e-9);
    EXPECT_NEAR(c.rows[r].c0, truth[r].c0, 0.01);
    EXPECT_NEAR(c.rows[r].sigma_log, truth[r].sigma, 0.1 * truth[r].sigma);
    EXPECT_NEAR(c.rows[r].sigma_slope, truth[r].slope, 0.2 * truth[r].sigma + 0.005);
    for (int i = 0; i < pipeline::kShapeFeatures; ++i)
      EXPECT_NEAR(c.rows[r].w[size_t(i)], truth[r].w[size_t(i)], 0.03) << i;
    for (int i = 0; i < pipeline::kShapePairs; ++i)
      EXPECT_NEAR(c.rows[r].q[size_t(i)], truth[r].q[size_t(i)], 0.1) << "pair " << i;
    EXPECT_LT(c.rows[r].lo[2], -0.8);  // the range seen: +-3.5 sigma of 0.3 at 4,000 samples
    EXPECT_GT(c.rows[r].hi[2], 0.8);
  }
  // at a row's seconds that row; between rows interpolated in ln(seconds); beyond them the ends
  const std::array<double, pipeline::kShapeFeatures> x{0.1, -0.2, 0.3,  0.0, 0.1,
                                                       0.2, 0.0,  -0.1, 0.1, 0.0};
  double s4 = 0, s12 = 0, s100 = 0;
  const double y4 = pipeline::log_stature(c, x, 4, &s4),
               y100 = pipeline::log_stature(c, x, 100, &s100);
  const double y12 = pipeline::log_stature(c, x, 12, &s12);  // ln 12 halfway between ln 4, ln 36
  const double d = pipeline::shape_decorrelation(x);
  EXPECT_NEAR(d, (0.2 + 0.2 - 0.4 - 0.0 - 0.1) / 5, 1e-12);
  EXPECT_NEAR(s4, c.rows[0].sigma_log + c.rows[0].sigma_slope * (d - c.rows[0].d_mean), 1e-12);
  EXPECT_NEAR(s100, c.rows[1].sigma_log + c.rows[1].sigma_slope * (d - c.rows[1].d_mean), 1e-12);
  EXPECT_NEAR(y12, (y4 + y100) / 2, 1e-9);
  EXPECT_NEAR(s12, (s4 + s100) / 2, 1e-9);
  EXPECT_NEAR(pipeline::log_stature(c, x, 1, nullptr), y4, 1e-12);
  // features beyond the fit's range are clamped to it: no quadratic extrapolation
  std::array<double, pipeline::kShapeFeatures> far = x, edge = x;
  far[0] = 50, edge[0] = c.rows[1].hi[0];
  EXPECT_NEAR(pipeline::log_stature(c, far, 36, nullptr),
              pipeline::log_stature(c, edge, 36, nullptr), 1e-12);
  // a worse match between prediction and measurement is never more confident
  std::array<double, pipeline::kShapeFeatures> poor = x;
  for (int i = 0; i < pipeline::kLeafImus; ++i) poor[size_t(pipeline::kLeafImus + i)] += 1;
  double s_poor = 0;
  pipeline::log_stature(c, poor, 36, &s_poor);
  EXPECT_GT(s_poor, s100 + 0.9 * c.rows[1].sigma_slope);
  const std::string path = ::testing::TempDir() + "/shape_calibration.json";
  pipeline::write_shape_calibration(c, path);
  const pipeline::ShapeCalibration back = pipeline::read_shape_calibration(path);
  ASSERT_EQ(back.rows.size(), 2u);
  EXPECT_DOUBLE_EQ(back.rows[1].c0, c.rows[1].c0);
  EXPECT_DOUBLE_EQ(back.rows[0].w[3], c.rows[0].w[3]);
  EXPECT_DOUBLE_EQ(back.rows[0].w[8], c.rows[0].w[8]);
  EXPECT_DOUBLE_EQ(back.rows[1].q[7], c.rows[1].q[7]);
  EXPECT_DOUBLE_EQ(back.rows[1].hi[0], c.rows[1].hi[0]);
  EXPECT_DOUBLE_EQ(back.rows[1].sigma_log, c.rows[1].sigma_log);
  EXPECT_DOUBLE_EQ(back.rows[1].sigma_slope, c.rows[1].sigma_slope);
  EXPECT_DOUBLE_EQ(back.rows[1].d_mean, c.rows[1].d_mean);
  EXPECT_THROW(pipeline::fit_shape_calibration({samples.begin(), samples.begin() + 5}, {}), Error);
}

// A calibration of the previous format (linear rows, constant sigma) still reads, and means that.
TEST(ShapeEstimate, ALinearCalibrationOfTheOlderFormatReadsAsLinear) {
  const std::string path = ::testing::TempDir() + "/shape_calibration_3.json";
  std::ofstream(path) << R"({"format": "psp-shape-calibration-3", "band_low_hz": 0.3,
    "band_high_hz": 1, "warmup_s": 1, "still_gyro": 0.5, "rows": [{"moving_s": 5, "c0": 0.5,
    "w": [0.1, 0, 0, 0, 0, 0, 0, 0, 0, 0], "sigma_log": 0.05}]})";
  const pipeline::ShapeCalibration c = pipeline::read_shape_calibration(path);
  std::array<double, pipeline::kShapeFeatures> x{};
  x[0] = 30, x[5] = 10;  // far out and poorly matched: neither clamped nor less trusted
  double sigma = 0;
  EXPECT_NEAR(pipeline::log_stature(c, x, 5, &sigma), 0.5 + 0.1 * 30, 1e-12);
  EXPECT_NEAR(sigma, 0.05, 1e-12);
  EXPECT_EQ(c.networks, std::vector<std::string>{"kin"});
  EXPECT_EQ(c.segment_s, 0);  // every frame alike
}

TEST(ShapeEstimate, ABadCalibrationFileNamesTheFileAndTheField) {
  const std::string path = ::testing::TempDir() + "/bad_shape_calibration.json";
  std::ofstream(path) << R"({"format": "psp-shape-calibration-3", "band_low_hz": 0.3,
    "band_high_hz": 1, "warmup_s": 1, "still_gyro": 0.5,
    "rows": [{"moving_s": 5, "c0": 0.5, "w": [0, 0, 0, 0, 0, 0, 0, 0, 0, 0], "sigma_log": "x"}]})";
  try {
    pipeline::read_shape_calibration(path);
    FAIL() << "accepted";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("rows[0]"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace psp
