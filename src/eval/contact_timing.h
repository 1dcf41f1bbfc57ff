// When the tracker says a foot lands, against when it did (issue 14: on a real walk the predicted
// contacts lagged the heel strikes by 90-120 ms). An onset is a rise after at least 50 ms off the
// ground: labels from the synthesized heel / toe contacts, predictions where the contact
// probability crosses 0.5. Each labelled onset is matched to the nearest predicted one within
// `window_s`; lag = predicted - labelled.
#pragma once

#include <array>
#include <vector>

namespace psp::eval {

struct ContactTiming {
  long onsets = 0;             // labelled onsets
  long matched = 0;            // with a predicted onset within the window
  std::vector<double> lag_ms;  // per matched onset, predicted - labelled
  double median_ms() const;
  double mean_ms() const;
};

/// One sequence: per frame, left / right labelled contact (0/1) and predicted probability.
ContactTiming contact_timing(const std::vector<std::array<float, 2>>& label,
                             const std::vector<std::array<double, 2>>& prob, double fps,
                             double window_s = 0.3);

/// Pools sequences (lags of all of them).
ContactTiming pool_contact_timing(const std::vector<ContactTiming>& per_sequence);

}  // namespace psp::eval
