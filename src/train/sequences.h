// The (input, target) sequences the networks train on, made from synthesized clips with the
// layouts and scalings of nn/pose_features.h (digest 1.2-1.5).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "body/user_body.h"
#include "nn/pose_features.h"
#include "synth/synth_clip.h"

namespace psp::nn {
struct EstimatorModel;
}
namespace psp::pipeline {
struct TrackerNetworks;
}

namespace psp::train {

struct SequenceOptions {
  // SubNet::kin: targets band-passed to [low, high] Hz (causal, from the clip's start, as the
  // shape estimate filters the measurement; RMS ~0.17 against the full band's 0.23, so no
  // rescaling); {0, 0}: the full band
  std::array<double, 2> kin_band_hz{0, 0};
  // SubNet::kin (psp train --kin-ratios): the sensors' relative sizes as six more inputs
  // (kKinInputsRatios, nn/pose_features.h)
  bool kin_ratios = false;
  // Simulated sensor drop-outs (psp train --gaps F): in a fraction F of the clips (chosen by a
  // hash of the clip's file name and gap_seed, so the same every epoch and wherever the data
  // folder lives) one sensor other than the pelvis is lost for gap_s seconds at a random time, as
  // psp live feeds a lost site (last orientation, zero acceleration and angular velocity;
  // live/frame_assembler.h); the targets stay the truth, so the estimators learn to ride out a gap
  // and forget it when the sensor returns.
  double gap_fraction = 0;
  std::array<double, 2> gap_s{0.3, 1.5};
  std::uint64_t gap_seed = 1;
  // Simulated held samples (psp train --holds R): every site's sample of every frame is missing
  // with probability R (a lost datagram, psp send --loss) and held as psp live's assembler holds
  // it (orientation extrapolated with the last fresh angular velocity, acceleration and angular
  // velocity kept; at most 6 frames in a row), seeded like the gap.
  double hold_rate = 0;
  // Upstream estimates (psp train --upstream DIR --upstream-gain K): at run time the PNP velocity
  // and contact networks read the joint positions of the pose the estimator itself predicted (FK
  // of its rotations, nn/estimator.h), not the truth plus white noise. With `upstream` set, that
  // estimator runs over the clip's inputs and these two networks read truth + K (estimate -
  // truth): the estimator's own, time-correlated error, amplified by K > 1 towards what motion
  // unlike the training clips gives it (on train clips the error is smaller than on any other).
  const nn::EstimatorModel* upstream = nullptr;
  double upstream_gain = 1;
  // R_v's upstream (psp train --net rv --upstream DIR): at run time R_v reads the template joint
  // velocities the PNP-style estimator predicts from R_a's retargeted signals, not the template's
  // true ones. With `upstream_rv` set (networks loaded for pnp+r), that chain runs over the clip's
  // inputs and R_v reads truth + upstream_gain (estimate - truth); its targets stay the truth.
  std::shared_ptr<const pipeline::TrackerNetworks> upstream_rv;
};

/// The joint positions (root frame, root-relative, joints 1..23 flat) of the pose `upstream`
/// predicts from the clip's inputs `in`, from the clip's first true pose on: what the PNP
/// velocity and contact networks read at run time.
std::vector<std::array<float, 69>> upstream_joints(const nn::EstimatorModel& upstream,
                                                   const synth::SynthClip& clip,
                                                   const std::vector<ImuFrame>& in);

/// The clip's target body as R_a and R_v see it: its bone lengths b, and the template scaled to
/// its stature for the rest (only the no-physics root integration reads it).
body::UserBody retarget_body(const synth::SynthClip& clip);

/// R_v's inputs (24 joints x 3: the template's joint velocities, root frame, / kRvVelScale) as
/// the pnp+r and psp trackers feed them from the clip's inputs `in` (R_a on the clip's body, then
/// the estimator, no physics), from the clip's first true pose on.
std::vector<std::array<float, 72>> upstream_rv_inputs(
    const std::shared_ptr<const pipeline::TrackerNetworks>& nets, const synth::SynthClip& clip,
    const std::vector<ImuFrame>& in);

/// The simulated gap of a clip under `options` ({site, first frame, frames}; frames 0: none).
struct SensorGap {
  int site = 0, first = 0, frames = 0;
};
SensorGap sensor_gap(const synth::SynthClip& clip, const SequenceOptions& options);

/// The target body's signals as psp live would feed the networks under `options`: the clip's
/// gap (a lost site) and its held samples; the clip's own signals when there are neither.
std::vector<ImuFrame> live_inputs(const synth::SynthClip& clip, const SequenceOptions& options);

/// The (input, target) sequence of one network for one clip. Estimators learn the template body
/// (targets tmpl_*, inputs the target body's signals: train them on template-sized data);
/// R_a / R_v map between the target body and the template.
nn::Sequence make_sequence(nn::SubNet net, const synth::SynthClip& clip,
                           const SequenceOptions& options = {});

}  // namespace psp::train
