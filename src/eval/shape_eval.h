// How well the stature comes from the sensors (issue 18, docs/shape.md): bodies drawn across the
// range, each doing a seeded series of held-out clips (their IMU signals synthesized on it, with
// realistic noise, concatenated until the longest window), the estimate from the first S seconds
// for every S against the true stature.
#pragma once

#include <vector>

#include "body/growth.h"
#include "body/motion.h"
#include "pipeline/shape_estimate.h"
#include "synth/augment.h"
#include "synth/body_sampling.h"

namespace psp::eval {

struct ShapeEvalParams {
  std::vector<double> seconds = {5, 10, 20, 60};  // window lengths, ascending
  int bodies = 20;
  std::uint64_t seed = 1;
  synth::BodySamplingParams sampling;
  bool realistic_noise = true;
  synth::AugmentDraw tempo;  // playback speed of every clip (--speed-range, --froude)
  pipeline::ShapeParams shape;
  bool validate(std::string* error) const;
};

struct ShapeEvalRow {
  double true_m = 0, age = 0;
  char sex = 'm';
  std::vector<double> est_m, sigma_m;  // one per window length
};

struct ShapeEvalSummary {
  std::vector<ShapeEvalRow> rows;
  std::vector<double> mae_cm, mae_children_cm;  // per window length; children: under 130 cm
  std::vector<double> bias_cm;                  // mean signed error (estimate - truth)
  std::vector<double> within_1sigma;            // fraction of errors inside the stated sigma
  std::vector<double> mean_sigma_cm;
};

/// `clips` must be held out from the shape network's training (the test split).
ShapeEvalSummary evaluate_shape(const pipeline::ShapeModel& model,
                                const std::vector<body::Motion>& clips,
                                const ShapeEvalParams& params,
                                const body::GrowthTables* cdc = nullptr);

}  // namespace psp::eval
