// How far two tracked motions are apart (e.g. a `psp live` session against offline `psp track`
// on the same data): per-frame mean joint-rotation difference over the 24 joints and root
// distance, frames matched by time, with excluded time windows (a sensor gap and its recovery).
// Files are read with io::read_smpl_npz_motion (its info carries a live session's `time` key).
#pragma once

#include <utility>
#include <vector>

#include "body/motion.h"

namespace psp::eval {

struct MotionDiff {
  long frames = 0;  // compared
  double mean_deg = 0, p95_deg = 0,
         max_deg = 0;  // per-frame mean over joints of the rotation difference
  double root_mean_cm = 0, root_max_cm = 0;
};
/// a's frames at their times a_time_s (empty: frame / fps) against b's frame round(t * b.fps);
/// frames with t in an excluded [t0, t1) window or without a partner are skipped.
MotionDiff diff_motions(const body::Motion& a, const std::vector<double>& a_time_s,
                        const body::Motion& b,
                        const std::vector<std::pair<double, double>>& exclude = {});

}  // namespace psp::eval
