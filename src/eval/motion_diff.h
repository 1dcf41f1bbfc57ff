// How far two tracked motions are apart (e.g. a `psp live` session against offline `psp track`
// on the same data): per-frame mean joint-rotation difference over the 24 joints and root
// distance, frames matched by time, with excluded time windows (a sensor gap and its recovery).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "body/skeleton.h"

namespace psp::eval {

struct SmplMotion {
  std::vector<std::array<Mat3, body::kNumJoints>> R_local;
  std::vector<Vec3> trans;
  std::vector<double> time_s;  // the npz `time` key, else frame / fps
  double fps = 60;
};
/// An SMPL-convention npz (poses N x 72 axis-angle, trans N x 3, optional time N); psp::Error
/// naming the file and key otherwise.
SmplMotion read_smpl_npz(const std::string& path);

struct MotionDiff {
  long frames = 0;                 // compared
  double mean_deg = 0, p95_deg = 0, max_deg = 0;  // per-frame mean over joints of the rotation difference
  double root_mean_cm = 0, root_max_cm = 0;
};
/// a's frames at their times against b's frame round(t * fps); frames with t in an excluded
/// [t0, t1) window or without a partner are skipped.
MotionDiff diff_motions(const SmplMotion& a, const SmplMotion& b, const std::vector<std::pair<double, double>>& exclude = {});

}  // namespace psp::eval
