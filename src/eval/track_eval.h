// Running the tracker (any method) over synthesized sequences and scoring it on each sequence's own
// body: the digest 4.1 pose metrics by FK on that body, and digest 4.2 translation error.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "body/mpfb2.h"
#include "eval/contact_timing.h"
#include "eval/pose_metrics.h"
#include "eval/translation_metrics.h"
#include "nn/pose_features.h"
#include "pipeline/tracker.h"

namespace psp::eval {

/// The body of every sequence of a `psp synth` folder, from its manifest (paper or realistic mode),
/// keyed by the npz path relative to the folder ("val/clip__b0.npz"). Throws naming the file.
std::map<std::string, pipeline::BodySpec> manifest_bodies(const std::string& synth_dir);

struct TrackScore {
  PoseErrors pose;
  TranslationErrors translation;
  ContactTiming contact;                 // foot-contact onsets, predicted against labelled
  long sequences = 0, nonfinite = 0, physics_fallbacks = 0;
  double us_per_frame = 0;
  std::vector<PoseErrors> per_sequence;  // in clip order
};

/// Scores one method on the clips (bodies[i] is clips[i]'s body), started from the first
/// ground-truth frame (digest 4.1). The clips' target-body signals are the input. Clips run on
/// `threads` threads (results do not depend on it; us_per_frame is per thread). With MPFB2 assets
/// the vertex error is computed on each sequence's skinned body.
TrackScore score_tracker(const std::string& model_dir, const pipeline::TrackerParams& params,
                         const std::vector<nn::SynthClip>& clips, const std::vector<pipeline::BodySpec>& bodies,
                         bool progress = true, int threads = 2, const body::Mpfb2Assets* mesh_assets = nullptr);

/// The skinned MPFB2 body of a spec (paper mode: the template mesh scaled), for the vertex error.
body::BodyModel mesh_body(const body::Mpfb2Assets& assets, const pipeline::BodySpec& spec);

}  // namespace psp::eval
