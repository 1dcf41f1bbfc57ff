// One training / evaluation sequence: a motion on the template (ground truth) and on a sampled
// target body, their IMU signals and labels, as numpy arrays (docs/synth.md lists every key).
#pragma once

#include <cstdint>
#include <vector>

#include "body/motion.h"
#include "io/npz.h"
#include "synth/body_sampling.h"
#include "synth/contact_translation.h"
#include "synth/imu_sim.h"

namespace psp::synth {

struct SequenceParams {
  bool realistic_noise =
      false;               // target-body signals: clean or realistic (the template's are clean)
  std::uint64_t seed = 0;  // noise seed of this sequence
  ImuSimParams imu;
  NoiseParams noise;
  ContactParams contact;
  EskfParams eskf;
};

struct SequenceInfo {
  int frames = 0;
  long lifted_frames = 0, filter_resets = 0;
  double contact_fraction = 0;
};

/// Arrays for one sequence. `gt` is the motion on the template body with its own translation.
std::vector<io::NpyArray> make_sequence(const body::Motion& gt, const SampledBody& target,
                                        const SequenceParams& params, SequenceInfo* info = nullptr);

/// Sequences of one body one after the other (psp synth --series: long windows of one wearer for
/// the shape network, docs/shape.md): every per-frame array concatenated, the per-sequence ones
/// (fps, bone lengths, stature) from the first, which the others must match. Translations and
/// contacts jump at the seams: not for networks that integrate them. Throws psp::Error.
std::vector<io::NpyArray> concat_sequences(const std::vector<std::vector<io::NpyArray>>& parts);

}  // namespace psp::synth
