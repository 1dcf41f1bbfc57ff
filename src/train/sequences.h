// The (input, target) sequences the networks train on, made from synthesized clips with the
// layouts and scalings of nn/pose_features.h (digest 1.2-1.5).
#pragma once

#include <array>

#include "nn/pose_features.h"
#include "synth/synth_clip.h"

namespace psp::train {

struct SequenceOptions {
  // SubNet::kin: targets band-passed to [low, high] Hz (causal, from the clip's start, as the
  // shape estimate filters the measurement; RMS ~0.17 against the full band's 0.23, so no
  // rescaling); {0, 0}: the full band
  std::array<double, 2> kin_band_hz{0, 0};
};

/// The (input, target) sequence of one network for one clip. Estimators learn the template body
/// (targets tmpl_*, inputs the target body's signals: train them on template-sized data);
/// R_a / R_v map between the target body and the template.
nn::Sequence make_sequence(nn::SubNet net, const synth::SynthClip& clip,
                           const SequenceOptions& options = {});

}  // namespace psp::train
