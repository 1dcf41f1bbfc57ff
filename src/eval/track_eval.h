// Running the tracker (any method) over synthesized sequences and scoring it on each sequence's own
// body: the digest 4.1 pose metrics by FK on that body, and digest 4.2 translation error.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "body/mpfb2.h"
#include "eval/contact_timing.h"
#include "eval/pose_metrics.h"
#include "eval/translation_metrics.h"
#include "io/imu_recording.h"
#include "nn/pose_features.h"
#include "pipeline/tracker.h"
#include "synth/synth_clip.h"

namespace psp::eval {

/// The body of every sequence of a `psp synth` folder, from its manifest (paper or realistic mode),
/// keyed by the npz path relative to the folder ("val/clip__b0.npz"). Throws naming the file.
std::map<std::string, body::BodySpec> manifest_bodies(const std::string& synth_dir);

/// A tracked recording scored against the ground truth it carries: digest 4.1 on the result's own
/// body (its shape), 4.2; each empty when the recording has no such ground truth.
struct RecordingScore {
  std::optional<PoseErrors> pose;
  std::optional<TranslationErrors> translation;
};
RecordingScore score_recording(const body::Motion& result, const io::ImuRecording& rec);

struct TrackScore {
  PoseErrors pose;
  TranslationErrors translation;
  ContactTiming contact;  // foot-contact onsets, predicted against labelled
  long sequences = 0, nonfinite = 0, physics_fallbacks = 0;
  double us_per_frame = 0;
  std::vector<PoseErrors> per_sequence;                     // in clip order
  std::vector<TranslationErrors> per_sequence_translation;  // in clip order; `translation` is
                                                            // their mean_translation
  // with ScoreOptions::keep_roots: every clip's tracked root, world frame, one per frame (m)
  std::vector<std::vector<Vec3>> per_sequence_root_w;
};

/// Diagnosis (psp eval --oracle): which stages get the truth instead of the networks' output
/// (pipeline::TrackerOracle): the template's accelerations (R_a's output), the pose, the joint
/// velocities (user's body), the foot contacts.
struct OracleStages {
  bool acc = false, pose = false, velocity = false, contact = false;
  bool any() const { return acc || pose || velocity || contact; }
};
/// "acc,pose,velocity,contact" (any subset, "" = none); else psp::Error naming the word.
OracleStages parse_oracle(const std::string& list);

struct ScoreOptions {
  bool progress = true;
  int threads = 2;  // clips run on this many threads (results do not depend on it)
  const body::Mpfb2Assets* mesh_assets = nullptr;  // with them: the vertex error
  // one per clip: the bodies the tracker is told (an estimate, a wrong stature); the scores stay
  // on the true bodies
  const std::vector<body::BodySpec>* track_bodies = nullptr;
  OracleStages oracle;
  bool keep_roots = false;  // fill TrackScore::per_sequence_root_w (diagnosis: psp eval --roots)
};

/// Scores one method on the clips (bodies[i] is clips[i]'s body), started from the first
/// ground-truth frame (digest 4.1). The clips' target-body signals are the input.
/// us_per_frame is per thread.
TrackScore score_tracker(const std::string& model_dir, const pipeline::TrackerParams& params,
                         const std::vector<synth::SynthClip>& clips,
                         const std::vector<body::BodySpec>& bodies, const ScoreOptions& opt = {});

}  // namespace psp::eval
