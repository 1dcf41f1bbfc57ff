// The torch-free parts of nn/rnn.h: parameter validation and summaries.
#include <fmt/format.h>

#include "nn/rnn.h"

namespace psp::nn {

bool RnnConfig::validate(std::string* error) const {
  if (in <= 0 || out <= 0 || hidden <= 0 || layers <= 0 || !(dropout >= 0 && dropout < 1)) {
    if (error) *error = "in, out, hidden and layers must be positive and dropout in [0, 1)";
    return false;
  }
  if (kind == NetKind::mlp && init != InitKind::none) {
    if (error) *error = "an MLP has no recurrent state to initialise";
    return false;
  }
  return true;
}

bool TrainParams::validate(std::string* error) const {
  for (float v : noise_per_input)
    if (!(v >= 0)) {
      if (error) *error = "noise_per_input must be >= 0";
      return false;
    }
  if (!(lr_final >= 0)) {
    if (error) *error = "lr_final must be >= 0";
    return false;
  }
  if (epochs <= 0 || batch <= 0 || window <= 1 || !(lr > 0) || input_noise < 0 || threads <= 0) {
    if (error) *error = "epochs, batch, threads must be positive, window > 1, lr > 0, noise >= 0";
    return false;
  }
  return true;
}

std::string TrainSummary::brief() const {
  return fmt::format("{} steps in {:.1f} s, loss {:.3g} -> {:.3g}", steps, seconds, first_loss, last_loss);
}

}  // namespace psp::nn
