// A rigid-body model of one body for the physics optimizer: MuJoCo 2.2.2 behind a small
// interface (deps_eval section 2). One body per PSP joint, a free root and 23 ball joints, link
// offsets from the body's skeleton, segment masses / centres of mass / inertias from its mass
// properties. Built from an in-memory XML through MuJoCo's VFS.
//
// Coordinates (MuJoCo): qpos = [root p_w (3), root quat wxyz (4), 23 x joint quat (4)],
// qvel = [root v_w (3), root omega in the root frame (3), 23 x omega in the joint frame (3)]:
// nq = 99, nv = 75. MuJoCo orders bodies depth first; the maps below give each PSP joint's slots.
#pragma once

#include <array>
#include <memory>
#include <string>

#include "body/body_tables.h"
#include "body/kinematics.h"
#include "body/mass_properties.h"

struct mjModel_;
struct mjData_;

namespace psp::physics {

/// The constant model (owns the mjModel).
class PhysicsModel {
 public:
  /// Builds the model of a body with given segment inertias (throws psp::Error on failure).
  PhysicsModel(const body::BodyShape& shape,
               const std::array<body::SegmentInertia, body::kNumJoints>& segments);
  ~PhysicsModel();
  PhysicsModel(const PhysicsModel&) = delete;
  PhysicsModel& operator=(const PhysicsModel&) = delete;

  const mjModel_* mj() const { return m_; }
  const body::BodyShape& shape() const { return shape_; }
  int nq() const;
  int nv() const;
  double total_mass() const;
  int body_id(int joint) const { return body_[size_t(joint)]; }   // MuJoCo body of a PSP joint
  int qpos_adr(int joint) const { return qpos_[size_t(joint)]; }  // first qpos slot of its joint
  int dof_adr(int joint) const { return dof_[size_t(joint)]; }    // first dof slot
  const std::string& xml() const { return xml_; }

 private:
  body::BodyShape shape_;
  mjModel_* m_ = nullptr;
  std::array<int, body::kNumJoints> body_{}, qpos_{}, dof_{};
  std::string xml_;
};

// segments_from_masses (a body without a mesh): body/user_body.h

/// Per-stream state (owns the mjData). Allocation-free to use after construction.
class PhysicsState {
 public:
  explicit PhysicsState(const PhysicsModel& model);
  ~PhysicsState();
  PhysicsState(const PhysicsState&) = delete;
  PhysicsState& operator=(const PhysicsState&) = delete;
  mjData_* mj() { return d_; }
  const mjData_* mj() const { return d_; }

 private:
  const PhysicsModel* model_;
  mjData_* d_ = nullptr;
};

/// Sets qpos from a pose (local rotations R_local[24], root world position) and runs kinematics.
void set_pose(const PhysicsModel& model, PhysicsState& state, const Mat3* R_local,
              const Vec3& root_w);
/// World position of a PSP joint after set_pose / a step.
Vec3 joint_position(const PhysicsModel& model, const PhysicsState& state, int joint);
/// Dense mass matrix M(q) (nv x nv) and bias h(q, qdot) = Coriolis + gravity (nv), at the state.
void mass_matrix_and_bias(const PhysicsModel& model, PhysicsState& state, Eigen::MatrixXd& M,
                          Eigen::VectorXd& h);

}  // namespace psp::physics
