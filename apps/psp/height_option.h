// --height CM | auto, shared by psp track and psp live: the wearer's stature in cm, or "auto" for
// the stature the sensors themselves show (pipeline/shape_estimate.h, docs/shape.md).
#pragma once

#include <CLI/CLI.hpp>

namespace psp::apps {

struct HeightOption {
  double cm = 0;           // > 0: given
  bool automatic = false;  // --height auto
};

void add_height_option(CLI::App& cmd, HeightOption& h, const std::string& help);

}  // namespace psp::apps
