// Outputs for analysis (issue 15): global joint positions and the clinical angles gait and
// rehabilitation users ask for, from a motion on the 24-joint skeleton (SMPL conventions: x left,
// y up, z forward; in the rest pose every joint frame is the world's).
//   hip flexion   the thigh's direction in the pelvis frame, in its sagittal (y-z) plane:
//                 + forward (flexion), - backward (extension);
//   knee flexion  the shank's direction in the thigh frame, in its sagittal plane: + bent back;
//   pelvis height above the floor (y = 0), metres; pelvis heading: the pelvis's forward (z) axis
//                 about the vertical from +z, degrees, + towards +x (the body's left).
#pragma once

#include <array>
#include <vector>

#include "body/motion.h"

namespace psp::body {

double hip_flexion_deg(const Mat3& R_hip_local);
double knee_flexion_deg(const Mat3& R_knee_local);
double heading_deg(const Mat3& R_w);

struct MotionAnalysis {
  std::vector<std::array<Vec3, kNumJoints>> joints_w;       // (N x 24 x 3) world positions, m
  std::vector<std::array<double, 2>> hip_flexion_deg;       // (N x 2) left, right
  std::vector<std::array<double, 2>> knee_flexion_deg;      // (N x 2) left, right
  std::vector<double> pelvis_height_m, pelvis_heading_deg;  // (N)
};

MotionAnalysis analyse_motion(const Motion& m);

}  // namespace psp::body
