// The wearer's stature from the six calibrated sensors alone (issue 18, docs/shape.md): the shape
// network (nn SubNet::shape, trained on `psp synth` bodies 88-212 cm) reads windows of the
// signals and states a mean and a variance for each; the windows in which the body moves are
// fused by inverse variance. A still wearer carries no size information: the estimate then falls
// back to the population prior with its large uncertainty, and says so.
#pragma once

#include <string>
#include <vector>

#include "core/imu_frame.h"
#include "nn/fast_net.h"

namespace psp::pipeline {

struct ShapeParams {
  int window = 300;         // frames per window (5 s at 60 Hz); the network starts fresh on each
  int stride = 150;         // frames between window starts (half overlap)
  double still_gyro = 0.5;  // rad/s: a window whose fastest sensor's p90 is below is "still"
  // windows of one recording counted as independent evidence: they share the wearer and much of
  // the motion, so their errors are correlated; 1 = the fused variance is the windows' typical
  // (harmonic-mean) variance, never shrunk by their number. Calibrate on val series (docs/shape.md:
  // fusing 24 windows as independent stated 9.6 cm where the error was 23.5 cm).
  double independent_windows = 1;
  double prior_mean_m = 1.45, prior_sigma_m = 0.30;  // ages 3-60 (docs/shape.md)
  double sigma_floor_m = 0.03;                       // added in quadrature to the fused sigma
  double confident_sigma_m = 0.06;  // below: the estimate is used (psp track / live --height auto)
  bool validate(std::string* error) const;
};

struct ShapeEstimate {
  double height_m = 0, sigma_m = 0;
  int windows = 0, moving_windows = 0;
  double seconds = 0;        // of signal read
  bool informative = false;  // some window moved enough to say something about size
  bool confident = false;    // sigma_m <= confident_sigma_m
  std::string message;       // why the estimate is (not) to be trusted
};

/// Reads models/shape.npz (nn/fast_net.h); throws psp::Error naming the file.
nn::FastNet load_shape_net(const std::string& model_dir);

/// The estimate from a calibrated recording's frames (all of them; non-finite samples are held).
ShapeEstimate estimate_stature(const nn::FastNet& net, const std::vector<ImuFrame>& frames,
                               double fps, const ShapeParams& params = {});

}  // namespace psp::pipeline
