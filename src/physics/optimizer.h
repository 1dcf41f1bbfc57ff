// The per-frame physics optimizer (PIP's "dual PD controller" + contact QP, digest 2.3-2.8) on
// the body's own dynamic model. Each frame: PD targets for the joint rotations and (when given)
// the joint velocities, contacts at the feet from the contact probabilities, a QP over joint
// accelerations and contact forces with the torques eliminated (tau = M qdd + h - Jc^T lambda), the
// friction pyramid and the foot velocity bounds; semi-implicit Euler at dt.
//
// World: PSP frame, floor at y = 0 (the body's soles are on it at rest), so the floor height comes
// from the body, not from a constant tuned for one adult (PIP's floor_y = -0.87 m below the root).
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "physics/physics_model.h"
#include "physics/qp.h"

namespace psp::physics {

/// Defaults: PIP's physics_parameters.json (digest 2.8) unless noted.
struct OptimizerParams {
  double kp_angular = 2400, kd_angular = 60;  // rotation PD (digest 2.5 term 1)
  double kp_linear = 3600, kd_linear = 60;    // joint-position PD from velocities (term 2)
  double coeff_jvel = 1;                      // weight of the position PD rows
  double coeff_jvel_root = 1;      // ours: the pelvis row's weight, x coeff_jvel (its translation)
  double coeff_lambda = 10;        // Signorini-style force weight (term 3) ...
  double signorini_floor = 0.001;  // ... x max(height, this) m. PIP: 0.005, which leaves
                                   // ~6 % of the weight on the root's residual force
                                   // when standing; 0.001 leaves ~1.2 %
  double coeff_virtual = 0.1;      // root (residual) torque regularisation (term 4)
  double coeff_tau = 0.01;         // joint torque regularisation
  double mu = 0.6;                 // friction pyramid (digest 2.6)
  double support_half = 0.1;       // half side of the support square at the adult template, m
  double foot_margin = 0.03;       // contact when the sole is this close to the floor, m
  double contact_threshold = 0.5;  // foot contact probability threshold
  double coeff_floor = 10;         // ours: a foot predicted in contact is pulled onto the
  double kp_floor = 400, kd_floor = 40;  // floor (vertical PD on its sole; 0 = PIP's behaviour)
  double th_saturation = 0.85;           // th = -ln(min(c, 0.84999) / 0.85)
  double dt = 1.0 / 60;
  bool validate(std::string* error) const;
};

/// Sets members by name from "name=value,name=value" (psp eval --physics-set: tuning studies) and
/// validates the result; an unknown name, a bad number or an invalid value: psp::Error naming it.
void set_optimizer_params(OptimizerParams& p, const std::string& assignments);

/// One frame of references.
struct FrameInput {
  const Mat3* R_local_ref = nullptr;  // 24 reference local rotations (R_local[0] = root global)
  const std::array<Vec3, body::kNumJoints>* v_ref = nullptr;  // world joint velocities, or nullptr
  double contact[2] = {0, 0};  // left / right foot contact probability
};

struct FrameOutput {
  std::array<Mat3, body::kNumJoints> R_local;  // optimised pose
  Vec3 root_w = Vec3::Zero();                  // world pelvis position
  std::array<bool, 2> foot_contact{};          // feet in contact this frame
  std::array<Vec3, 2> grf{};                   // ground reaction force per foot, N, world
  int qp_iterations = 0;
  bool qp_ok = true;
};

/// Per-stream state.
struct OptimizerState {
  explicit OptimizerState(const PhysicsModel& model);
  PhysicsState phys;
  Eigen::VectorXd qpos, qvel;  // (nq), (nv)
  bool started = false;
  long frames = 0, qp_failures = 0, fallback_failures = 0;
  std::vector<int> warm;  // previous active inequality set (capacity reserved)
  int warm_contacts = -1;
  // per-frame workspaces, sized once for the most contacts a frame can have (the step allocates
  // nothing; the problem of a frame is their top-left blocks)
  static constexpr int kMaxContacts =
      4 * (2 + 14);   // support squares: 2 feet + 14 joints (digest 2.4)
  Eigen::MatrixXd A;  // least-squares rows (rows x [qdd; lambda])
  Eigen::VectorXd b;
  Eigen::MatrixXd M, G,
      C;  // mass matrix (nv x nv), QP Hessian (nx x nx), inequality normals (nx x n_in)
  Eigen::VectorXd h, a, c, x;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>
      Jc;                                                        // contact Jacobians (3 nc x nv)
  Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> J3;  // one point's (3 x nv)
  std::array<Vec3, kMaxContacts> cpt;
  std::array<int, kMaxContacts> cbody{}, cfoot{};
  std::array<int, 14> touching{};
  std::unique_ptr<QpWorkspace> qp;
  bool keep_qp = false;  // tests: keep the last QP (G, a, C, c) for an oracle
  Eigen::MatrixXd last_G, last_C;
  Eigen::VectorXd last_a, last_c, last_x;
};

/// Starts (or restarts) a stream at a pose, with the body's soles on the floor and zero velocity.
void optimizer_reset(const PhysicsModel& model, OptimizerState& s, const Mat3* R_local,
                     const Vec3& root_xz);

/// One frame. Never throws on numerical trouble: a failed QP falls back to dropping the
/// inequalities (as PIP does), then to zero acceleration; both are counted.
void optimizer_step(const PhysicsModel& model, const OptimizerParams& p, OptimizerState& s,
                    const FrameInput& in, FrameOutput& out);

}  // namespace psp::physics
