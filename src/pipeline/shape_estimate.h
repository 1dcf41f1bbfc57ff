// The wearer's stature from the six calibrated sensors alone (issue 18, docs/shape.md), by
// kinematic consistency. At equal timing, orientations and angular velocities do not depend on the
// body's size and accelerations scale with it. The kinematic network (nn SubNet::kin) predicts,
// from the size-free signals, the leaf-minus-root accelerations the template body would measure;
// the ratio of the measured ones to them (band-passed energies, one per leaf sensor) is the
// wearer's scale along each chain. A log-linear calibration fitted on synthesized series of the
// train split (`psp shape-fit`), one per length of motion read (the ratios of a short window are
// noisier, so they are trusted less: shrunk more towards the population), maps the five ratios to
// a stature with an uncertainty. A still wearer gives no ratio: the estimate is then the
// population prior with its large uncertainty, and says so.
//
// Streaming: ShapeModel is constant (network + calibration + filters); ShapeState is one stream's
// state (network state, filter states, energy sums); shape_step allocates nothing.
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "core/biquad.h"
#include "core/imu_frame.h"
#include "nn/fast_net.h"
#include "nn/pose_features.h"

namespace psp::pipeline {

constexpr int kLeafImus = kImus - 1;  // the ratios: every sensor against the pelvis
// per leaf sensor two estimates of ln(measured / template): [0, 5) from the band energies,
// 0.5 ln(mm / pp); [5, 10) from the cross energy, ln(mm / mp), which a prediction error
// uncorrelated with the truth does not bias (it inflates pp, not mp)
constexpr int kShapeFeatures = 2 * kLeafImus;
// the calibration's second-order terms: products of six group means of the features (both arms,
// both legs, the head; each for the energy and the cross estimate), which let the fit tell a
// body's proportions (a short-armed adult, a child) from its size; 6 * 7 / 2 products
constexpr int kShapeGroups = 6;
constexpr int kShapePairs = kShapeGroups * (kShapeGroups + 1) / 2;

/// Fitted by `psp shape-fit` (models/shape_calibration.json).
struct ShapeCalibration {
  double band_low_hz = 0.3, band_high_hz = 1.0;  // the band both accelerations are compared in
  double warmup_s = 1.0;                         // the filters settle before energies count
  double still_gyro = 0.5;  // rad/s: a frame whose fastest sensor turns slower is still
  // segments of segment_s seconds (0: off, every frame counts alike) enter a leaf sensor's
  // energies weighted by max(0, c)^segment_power (at least 1e-6), c the segment's correlation of
  // prediction and measurement (the networks' mean): motion the network predicts poorly counts
  // less
  double segment_s = 0, segment_power = 1;
  // every network also on the mirror image of the signals (pipeline/mirror.h), its prediction
  // mirrored back: one more source of the ten features per network, averaged with the others
  bool mirror = false;
  // after `moving_s` seconds of motion: ln(height_m) = c0 + sum_i w_i feature_i + sum_k q_k
  // pair_k (shape_pairs), the features first clamped to the range the fit saw (no quadratic
  // extrapolation); 1 sigma of ln height: sigma_log + sigma_slope (d - d_mean), at least half
  // sigma_log, d the mean decorrelation of the leaf sensors (shape_decorrelation: a prediction
  // that matches the measurement poorly is trusted less). Between rows the coefficients are
  // interpolated in ln(seconds), outside them the nearest row holds.
  struct Row {
    double moving_s = 10;
    double c0 = 0.5699;  // ln(1.768 m): the template's stature, before any fit
    std::array<double, kShapeFeatures> w{0.2, 0.2, 0.2, 0.2, 0.2};  // energies only
    std::array<double, kShapePairs> q{};
    std::array<double, kShapeFeatures> lo, hi;  // the fit's feature range (default: unbounded)
    double sigma_log = 0.3;
    double sigma_slope = 0, d_mean = 0;
    Row() {
      lo.fill(-HUGE_VAL);
      hi.fill(HUGE_VAL);
    }
  };
  std::vector<Row> rows{Row{}};  // ascending moving_s
  // the kinematic networks of the model folder the fit averaged the features of (NAME.npz)
  std::vector<std::string> networks{"kin"};
  std::string fitted_on;  // what the fit read, for the record
  bool validate(std::string* error) const;
};

struct ShapeParams {
  double min_moving_s = 2;                           // seconds of motion before the ratios are used
  double prior_mean_m = 1.45, prior_sigma_m = 0.30;  // ages 3-60 (docs/shape.md)
  double sigma_floor_m = 0.01;                       // added in quadrature to the stated sigma
  double confident_sigma_m = 0.06;                   // below: "confident" (the goal of issue 18)
  // below: better than the prior by half; psp live --height auto switches to the estimate
  double usable_sigma_m = 0.15;
  bool validate(std::string* error) const;
};

/// One kinematic network (SubNet::kin: 90 or 96 size-free inputs -> 15 template accelerations
/// / 20).
struct KinNetwork {
  nn::FastNet net;
  // trained on band-passed targets (psp train --net kin --kin-band, the calibration's band): its
  // outputs are compared as they are, unfiltered
  bool band_passed = false;
};

struct ShapeModel {
  // one or more (the calibration's networks): each gives the ten features, which are averaged
  // (their errors are partly independent: docs/shape.md)
  std::vector<KinNetwork> kin;
  ShapeCalibration cal;
  double fps = 60;
  BandPass band;  // the calibration's band
  // some network reads the sensors' relative sizes (96 inputs): the input they all share is the
  // wide one, whose first 90 are the plain one (nn::kin_input)
  bool kin_ratios = false;
};

/// From a network and a calibration (checks both; throws psp::Error). `kin_band_hz` (low, high):
/// the band the network's targets were filtered to, {0, 0} for the full band; it must be the
/// calibration's.
ShapeModel make_shape_model(nn::FastNet kin, const ShapeCalibration& cal, double fps,
                            std::array<double, 2> kin_band_hz = {0, 0});
/// The same for several networks (one band each), as many as cal.networks names.
ShapeModel make_shape_model(std::vector<nn::FastNet> kin,
                            const std::vector<std::array<double, 2>>& kin_band_hz,
                            const ShapeCalibration& cal, double fps);
/// The band DIR/NAME.json says the network's targets were filtered to ({0, 0}: the full band, also
/// when there is no such file).
std::array<double, 2> kin_target_band(const std::string& model_dir,
                                      const std::string& name = "kin");
/// Reads DIR/shape_calibration.json and the networks it names (DIR/NAME.npz, NAME.json's target
/// band); throws psp::Error naming the file.
ShapeModel load_shape_model(const std::string& model_dir, double fps);
/// The same with a calibration given (psp shape-fit: the one it is about to fit).
ShapeModel load_shape_model(const std::string& model_dir, const ShapeCalibration& cal, double fps);
ShapeCalibration read_shape_calibration(const std::string& json_path);
void write_shape_calibration(const ShapeCalibration& cal, const std::string& json_path);

struct ShapeState {
  nn::KinInputState kin_input, kin_input_mirror;  // the direct and (cal.mirror) mirrored signals
  // 15 channels (5 sensors x 3 axes), each through a high-pass then a low-pass section
  std::array<BandPassState, 15> measured;
  // band-passed energy of the measurement: the weighted sum of the segments so far, and the
  // current segment's (ShapeCalibration::segment_s)
  std::array<double, kLeafImus> e_mm{}, seg_mm{};
  struct Kin {  // one per network
    nn::FastState net;
    std::array<BandPassState, 15> predicted;
    // predicted, and cross energy with measured: sums so far and the current segment's
    std::array<double, kLeafImus> e_pp{}, e_mp{}, seg_pp{}, seg_mp{};
  };
  std::vector<Kin> kin;     // per source: every network, then (cal.mirror) every network mirrored
  long segment_frames = 0;  // counted frames in the current segment
  ImuFrame last;            // the last frame with every sample finite
  bool have = false;
  long frames = 0, moving_frames = 0, held_frames = 0;
};

/// The feature sources: the networks, twice with ShapeCalibration::mirror.
size_t shape_sources(const ShapeModel& model);
ShapeState make_shape_state(const ShapeModel& model);
void shape_reset(const ShapeModel& model, ShapeState& state);
/// One frame (non-finite samples: the last good frame again, counted). No allocation.
void shape_step(const ShapeModel& model, ShapeState& state, const ImuFrame& frame);

struct ShapeEstimate {
  double height_m = 0, sigma_m = 0;
  double seconds = 0, moving_seconds = 0;
  std::array<double, kShapeFeatures> features{};  // two ln(measured / template) per leaf sensor
  bool informative = false;                       // enough motion to say something about size
  bool usable = false;                            // informative and sigma_m <= usable_sigma_m
  bool confident = false;                         // sigma_m <= confident_sigma_m
  const char* message = "";  // why the estimate is (not) to be trusted (static text)
};

/// The estimate after the frames stepped so far (no allocation: the live loop asks every second).
ShapeEstimate shape_current(const ShapeModel& model, const ShapeState& state,
                            const ShapeParams& params = {});
/// The estimate from a whole recording.
ShapeEstimate estimate_stature(const ShapeModel& model, const std::vector<ImuFrame>& frames,
                               const ShapeParams& params = {});
/// One pass over a recording, the estimate read after each of `seconds` (ascending; a recording
/// shorter than one gives the estimate at its end).
std::vector<ShapeEstimate> estimates_after(const ShapeModel& model,
                                           const std::vector<ImuFrame>& frames,
                                           const std::vector<double>& seconds,
                                           const ShapeParams& params = {});

/// The calibration's second-order terms of a feature vector (kShapeGroups group means, their
/// products in upper-triangle order).
std::array<double, kShapePairs> shape_pairs(const std::array<double, kShapeFeatures>& features);
/// The leaf sensors' mean decorrelation, -mean ln(correlation of prediction and measurement) =
/// mean(cross estimate - energy estimate), >= 0 (0: the prediction matches up to scale).
double shape_decorrelation(const std::array<double, kShapeFeatures>& features);
/// ln(height) and its sigma from the features after `moving_s` seconds of motion.
double log_stature(const ShapeCalibration& cal, const std::array<double, kShapeFeatures>& features,
                   double moving_s, double* sigma_log);

/// One fitting example: a stream's features after reading `window_s` seconds (of which
/// moving_seconds moved), and the truth.
struct ShapeSample {
  std::array<double, kShapeFeatures> features{};
  double window_s = 0, moving_seconds = 0, height_m = 0;
};
/// One row per window length: least squares of ln(height) on the features and their pairs, the
/// residuals' RMS (corrected for the fit's degrees of freedom) its sigma and their absolute value
/// regressed on the decorrelation its slope, at the samples' mean seconds of motion.
/// `base` gives the band and the record. Throws with < 10 samples in a window.
ShapeCalibration fit_shape_calibration(const std::vector<ShapeSample>& samples,
                                       const ShapeCalibration& base);

}  // namespace psp::pipeline
