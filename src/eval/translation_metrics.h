// Translation error against distance travelled (digest 4.2, PIP evaluate.py / PNP test.py): for
// each window W = 1..7 m of ground-truth path length, frame pairs (s, e) where the path from s
// first reaches W metres; error = |(gt(e) - gt(s)) - (pred(e) - pred(s))| / (d(e) - d(s)) x W.
#pragma once

#include <array>
#include <vector>

#include "core/rotation.h"

namespace psp::eval {

struct TranslationErrors {
  std::array<double, 7> error_m{};  // mean error at W = 1..7 m (0 where no pair exists)
  std::array<long, 7> pairs{};
  double per_metre = 0;    // mean over all pairs of error / W (m per m travelled)
  double travelled_m = 0;  // ground-truth path length
  /// The same pairs' error split along the true displacement and across it, per metre of path:
  /// along is signed (< 0: the prediction moved less far that way, a shrunk velocity), across
  /// unsigned (a turned one). Pairs whose true displacement is under a tenth of their path (back
  /// and forth) have no direction and count in neither.
  double along_per_metre = 0, across_per_metre = 0;
};

TranslationErrors translation_errors(const std::vector<Vec3>& pred, const std::vector<Vec3>& gt);
/// Unweighted mean over sequences of the per-window means (sequences without pairs left out).
TranslationErrors mean_translation(const std::vector<TranslationErrors>& per_sequence);

}  // namespace psp::eval
