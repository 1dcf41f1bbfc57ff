// Running the optimizer on a ground-truth motion (its true pose, joint velocities and foot
// contacts) and measuring how well it follows: the acceptance experiment of docs/physics.md.
#pragma once

#include "body/motion.h"
#include "physics/optimizer.h"
#include "synth/contact_translation.h"

namespace psp::eval {

struct TrackStats {
  double end_error = 0, max_error = 0;  // horizontal root error, m (after aligning frame 0)
  double penetration = 0;               // deepest foot point below the floor, m
  double slip = 0;                      // largest horizontal foot-joint drift within a stance, m
  double travelled = 0;                 // horizontal distance of the ground truth, m
  double us_per_frame = 0;
  long qp_failures = 0;
};

/// Feeds gt (a motion on its own body, e.g. from synth::replay_on_body, with its contacts) to the
/// optimizer with `model` (the same body, or another one such as the template).
TrackStats track_ground_truth(const physics::PhysicsModel& model, const body::Motion& gt,
                              const synth::ContactTranslation& contacts,
                              const physics::OptimizerParams& params = {});

}  // namespace psp::eval
