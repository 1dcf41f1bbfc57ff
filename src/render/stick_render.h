// Stick-figure pictures of a motion (cairo PNG): a few key frames, front and side views.
#pragma once

#include <string>

#include "body/motion.h"

namespace psp::render {

struct StickRenderParams {
  int n_frames = 6;       // key frames, evenly spaced over the clip
  int panel_px = 260;     // size of one panel (square)
  bool side_view = true;  // a second row seen from the subject's left
  std::string title;      // printed at the top ("" = none)
};

/// Renders key frames of the motion to a PNG file; throws psp::Error if it cannot be written.
void render_stick_png(const body::Motion& motion, const std::string& png_path,
                      const StickRenderParams& params = {});

}  // namespace psp::render
