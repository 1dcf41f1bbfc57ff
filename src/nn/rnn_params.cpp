// The torch-free parts of nn/rnn.h: parameter validation and summaries.
#include <fmt/format.h>

#include "core/field_check.h"
#include "nn/rnn.h"

namespace psp::nn {

bool RnnConfig::validate(std::string* error) const {
  FieldCheck c(error);
  c.need(in > 0, "in", in, "> 0")
      .need(out > 0, "out", out, "> 0")
      .need(hidden > 0, "hidden", hidden, "> 0");
  c.need(layers > 0, "layers", layers, "> 0")
      .need(dropout >= 0 && dropout < 1, "dropout", dropout, "in [0, 1)");
  c.need(kind != NetKind::mlp || init == InitKind::none, "init", int(init),
         "none for an MLP (no recurrent state)");
  return c.ok();
}

bool TrainParams::validate(std::string* error) const {
  FieldCheck c(error);
  for (float v : noise_per_input) c.need(v >= 0, "noise_per_input", v, ">= 0");
  c.need(lr_final >= 0, "lr_final", lr_final, ">= 0").need(epochs > 0, "epochs", epochs, "> 0");
  c.need(batch > 0, "batch", batch, "> 0").need(threads > 0, "threads", threads, "> 0");
  c.need(window > 1, "window", window, "> 1").need(lr > 0, "lr", lr, "> 0");
  c.need(input_noise >= 0, "input_noise", input_noise, ">= 0");
  c.need(accumulate_to >= 1 && accumulate_to <= 2187, "accumulate_to", accumulate_to, "1..2187");
  c.need(energy_weight >= 0, "energy_weight", energy_weight, ">= 0");
  c.need(energy_weight == 0 || padded, "energy_weight", energy_weight, "0 without padded windows");
  c.need(energy_warmup >= 0, "energy_warmup", energy_warmup, ">= 0");
  c.need(energy_block >= 1 && energy_block <= 600, "energy_block", energy_block, "1..600");
  return c.ok();
}

std::string TrainSummary::brief() const {
  return fmt::format("{} steps in {:.1f} s, loss {:.3g} -> {:.3g}", steps, seconds, first_loss,
                     last_loss);
}

}  // namespace psp::nn
