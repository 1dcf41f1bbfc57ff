// Figures of the evaluation (PNG).
#pragma once

#include <string>

#include "nn/fast_net.h"
#include "nn/pose_features.h"
#include "synth/synth_clip.h"

namespace psp::eval {

/// Paper Fig. 3: the pelvis sensor's vertical free acceleration of the clip's (small) body, what
/// R_a makes of it, and what the template measures doing the same motion.
void plot_fig3(const nn::FastNet& ra, const synth::SynthClip& clip, const std::string& png_path);

}  // namespace psp::eval
