// Forward kinematics on the 24-joint skeleton, and finite-difference velocities.
#pragma once

#include <vector>

#include "body/motion.h"

namespace psp::body {

/// Global joint state of one frame.
struct FkFrame {
  std::array<Mat3, kNumJoints> R_wj;  // global joint rotations R_world,joint (24 x 3 x 3)
  std::array<Vec3, kNumJoints> p_wj;  // world joint positions, metres (24 x 3)
};

/// FK of one frame: R_local (24, R_parent,joint), root_w (world pelvis position).
void forward_kinematics(const BodyShape& shape, const Mat3* R_local, const Vec3& root_w,
                        FkFrame& out);

/// World positions of the heel and toe points of both feet: {L heel, L toe, R heel, R toe}.
std::array<Vec3, 4> foot_points_w(const BodyShape& shape, const FkFrame& fk);

/// FK of every frame of a motion.
std::vector<FkFrame> forward_kinematics(const Motion& motion);

/// Joint velocities by central differences (one-sided at the ends), m/s; (n_frames x 24).
std::vector<std::array<Vec3, kNumJoints>> joint_velocities(const std::vector<FkFrame>& fk,
                                                           double fps);
/// Joint accelerations by the second difference (p[t+1] - 2 p[t] + p[t-1]) fps^2; the end
/// frames copy their neighbour; (n_frames x 24), m/s^2.
std::vector<std::array<Vec3, kNumJoints>> joint_accelerations(const std::vector<FkFrame>& fk,
                                                              double fps);

}  // namespace psp::body
