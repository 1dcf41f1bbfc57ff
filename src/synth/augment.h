// Motion augmentation before synthesis (issue 14): left-right mirroring, playback speed and
// heading. Applied to the ground-truth motion, so the simulated sensors of the augmented motion
// are physical (accelerations of a faster clip are those of the faster motion, the mirrored
// left forearm sensor is the original right one reflected).
#pragma once

#include <cstdint>
#include <string>

#include "body/motion.h"
#include "body/skeleton.h"

namespace psp::synth {

/// The motion reflected in the body's sagittal plane (x -> -x): joint j takes the rotation of its
/// mirror partner, R -> S R S with S = diag(-1, 1, 1); the root path is reflected the same way.
body::Motion mirror_motion(const body::Motion& m);

/// The motion played `factor` times faster (0.25..4), resampled back to the motion's rate
/// (slerp / Catmull-Rom, body::resample).
body::Motion change_speed(const body::Motion& m, double factor);

/// The whole motion turned by `yaw` radians about the vertical through the origin.
body::Motion turn_heading(const body::Motion& m, double yaw);

struct AugmentParams {
  bool mirror = false;           // this sequence mirrored
  double speed = 1.0;            // playback speed factor
  double yaw = 0.0;              // heading turn, radians
  std::string describe() const;  // e.g. "mirror speed 1.12 yaw 40"
  bool identity() const { return !mirror && speed == 1.0 && yaw == 0.0; }
};

/// The playback factor at which `body` moves like the template under dynamic similarity (equal
/// Froude number v^2 / (g l), l the rest hip height): sqrt(l_template / l_body). Children step
/// faster than adults (a 110 cm child about 1.3x an adult's cadence); source motion replayed at
/// the adult's timing on a child's body gives it an adult's tempo.
double froude_speed(const body::BodyShape& body);

/// What synthesis draws per sequence: speed uniform in [speed_min, speed_max] (times
/// froude_speed(body) when `froude`, clamped to 0.25..4) and a uniform heading when
/// `random_heading`, from the sequence seed (deterministic).
struct AugmentDraw {
  double speed_min = 1.0, speed_max = 1.0;
  bool random_heading = false;
  bool froude = false;
  bool validate(std::string* error) const;
};
AugmentParams draw_augment(const AugmentDraw& d, std::uint64_t seed, bool mirror,
                           const body::BodyShape& body = body::template_body());

body::Motion augment(const body::Motion& m, const AugmentParams& p);

}  // namespace psp::synth
