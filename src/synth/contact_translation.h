// Root translation of a motion replayed on another body, from foot contacts (paper Eqs. 2-4).
//
// The rule (docs/synth.md):
// - contacts come from the ground-truth motion (the source pose on its own body with its own
//   translation): a heel or toe point is in contact in frame i when it moved less than
//   `move_threshold` since frame i-1 and is within `height_threshold` of the floor;
// - on the target body (same local rotations, other bones), while a point stays in contact the root
//   moves so that it stays fixed: tran_i = tran_{i-1} - (r_i - r_{i-1}), r the point relative to
//   the root (Eqs. 2-3). The anchor is the point in contact longest; the contact points are then
//   put on the floor (y = 0);
// - with no point in contact the root follows the ground-truth translation change (Eq. 4), so
//   flight phases keep the source's ballistics and a small body lands when the template does;
// - no foot point ever goes below the floor.
#pragma once

#include <array>
#include <vector>

#include "body/motion.h"

namespace psp::synth {

struct ContactParams {
  double move_threshold = 0.005;   // m per frame at 60 Hz (issue 4: 0.5 cm)
  double height_threshold = 0.05;  // m above the floor, on the ground-truth body
  bool validate(std::string* error) const;
};

struct ContactTranslation {
  std::vector<Vec3> root_w;                  // (n_frames) target-body world root positions
  std::vector<std::array<bool, 4>> contact;  // (n_frames) L heel, L toe, R heel, R toe
  long lifted_frames = 0;                    // frames where penetration had to be removed
};

/// Translation of `gt.R_local` on `target` given the ground-truth motion `gt` (its own body and
/// root). Both at the same frame rate (60 Hz inside PSP).
ContactTranslation contact_translation(const body::Motion& gt, const body::BodyShape& target,
                                       const ContactParams& params = {});

/// The motion on the target body with the contact-consistent translation.
body::Motion replay_on_body(const body::Motion& gt, const body::BodyShape& target,
                            const ContactParams& params = {}, ContactTranslation* info = nullptr);

}  // namespace psp::synth
