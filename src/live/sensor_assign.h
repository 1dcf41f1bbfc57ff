// Assigning sensors to the six sites interactively: for each site in turn the user is asked to
// turn that sensor; the first unassigned device that turns more than turn_deg from where it was
// when asked gets the site. The result is a SensorMap (save it with save_sensor_map).
#pragma once

#include <atomic>
#include <cstdio>

#include "live/frame_assembler.h"
#include "live/sensor_source.h"

namespace psp::live {

struct AssignParams {
  double turn_deg = 45;
  double settle_s = 1.0;   // ignore motion this long after each assignment (the hand moves on)
  double timeout_s = 120;  // per site
};

/// Throws psp::Error if a site gets no sensor within the timeout or the source ends.
SensorMap assign_sensors(SensorSource& src, const AssignParams& p, std::FILE* prompts,
                         const std::atomic<bool>* stop = nullptr);

}  // namespace psp::live
