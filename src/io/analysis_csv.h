// The analysis table of a tracked motion (issue 15, body/joint_angles.h) as CSV, one row per
// frame: frame, time_s, pelvis_height_m, pelvis_heading_deg, hip_flexion_{l,r}_deg,
// knee_flexion_{l,r}_deg, contact_{l,r} (0/1 at probability 0.5), contact_prob_{l,r}, then every
// joint's world position <Joint>_{x,y,z} in metres (SMPL names; x left, y up, z forward).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "body/joint_angles.h"

namespace psp::io {

/// Writes atomically (a complete file or none); `contact` may be empty (columns then 0).
void write_analysis_csv(const std::string& path, const body::MotionAnalysis& a,
                        const std::vector<std::array<double, 2>>& contact, double fps);

}  // namespace psp::io
