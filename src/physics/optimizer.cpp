#include "physics/optimizer.h"

#include <mujoco/mujoco.h>

#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/field_check.h"

namespace psp::physics {

using namespace body;

bool OptimizerParams::validate(std::string* error) const {
  return FieldCheck(error)
      .need(kp_angular >= 0, "kp_angular", kp_angular, ">= 0")
      .need(kd_angular >= 0, "kd_angular", kd_angular, ">= 0")
      .need(kp_linear >= 0, "kp_linear", kp_linear, ">= 0")
      .need(kd_linear >= 0, "kd_linear", kd_linear, ">= 0")
      .need(coeff_jvel >= 0, "coeff_jvel", coeff_jvel, ">= 0")
      .need(coeff_jvel_root >= 0, "coeff_jvel_root", coeff_jvel_root, ">= 0")
      .need(coeff_lambda > 0, "coeff_lambda", coeff_lambda, "> 0")
      .need(coeff_floor >= 0, "coeff_floor", coeff_floor, ">= 0")
      .need(kp_floor >= 0, "kp_floor", kp_floor, ">= 0")
      .need(kd_floor >= 0, "kd_floor", kd_floor, ">= 0")
      .need(signorini_floor > 0, "signorini_floor", signorini_floor, "> 0")
      .need(coeff_virtual > 0, "coeff_virtual", coeff_virtual, "> 0")
      .need(coeff_tau > 0, "coeff_tau", coeff_tau, "> 0")
      .need(mu > 0, "mu", mu, "> 0")
      .need(support_half > 0, "support_half", support_half, "> 0")
      .need(dt > 0 && dt < 0.1, "dt", dt, "in (0, 0.1) s")
      .ok();
}

void set_optimizer_params(OptimizerParams& p, const std::string& list) {
  const std::pair<const char*, double*> members[] = {{"kp_angular", &p.kp_angular},
                                                     {"kd_angular", &p.kd_angular},
                                                     {"kp_linear", &p.kp_linear},
                                                     {"kd_linear", &p.kd_linear},
                                                     {"coeff_jvel", &p.coeff_jvel},
                                                     {"coeff_jvel_root", &p.coeff_jvel_root},
                                                     {"coeff_lambda", &p.coeff_lambda},
                                                     {"signorini_floor", &p.signorini_floor},
                                                     {"coeff_virtual", &p.coeff_virtual},
                                                     {"coeff_tau", &p.coeff_tau},
                                                     {"mu", &p.mu},
                                                     {"support_half", &p.support_half},
                                                     {"foot_margin", &p.foot_margin},
                                                     {"contact_threshold", &p.contact_threshold},
                                                     {"coeff_floor", &p.coeff_floor},
                                                     {"kp_floor", &p.kp_floor},
                                                     {"kd_floor", &p.kd_floor},
                                                     {"th_saturation", &p.th_saturation}};
  std::istringstream in(list);
  for (std::string item; std::getline(in, item, ',');) {
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    const std::string name = item.substr(0, eq);
    double* target = nullptr;
    for (const auto& [n, m] : members)
      if (name == n) target = m;
    if (!target) throw Error("physics parameter '" + name + "': no such parameter");
    size_t used = 0;
    const std::string value = eq == std::string::npos ? "" : item.substr(eq + 1);
    try {
      *target = std::stod(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (value.empty() || used != value.size())
      throw Error("physics parameter '" + name + "': '" + value + "' is not a number");
  }
  std::string err;
  if (!p.validate(&err)) throw Error("physics parameters: " + err);
}

namespace {
// the largest problem of a frame: rows of the least squares, variables, inequalities
int max_rows(int nv) { return 3 * kNumJoints + 3 * 22 + 2 + 3 * OptimizerState::kMaxContacts + nv; }
constexpr int kMaxInequalities = 4 * OptimizerState::kMaxContacts + 12 + 6 * 14;
}  // namespace

OptimizerState::OptimizerState(const PhysicsModel& model) : phys(model) {
  const int nv = model.nv(), nx = nv + 3 * kMaxContacts;
  qpos = Eigen::VectorXd::Zero(model.nq());
  qvel = Eigen::VectorXd::Zero(nv);
  A.setZero(max_rows(nv), nx);
  b.setZero(max_rows(nv));
  M.setZero(nv, nv), h.setZero(nv);
  G.setZero(nx, nx), a.setZero(nx), x.setZero(nx);
  C.setZero(nx, kMaxInequalities), c.setZero(kMaxInequalities);
  Jc.setZero(3 * kMaxContacts, nv);
  J3.setZero(3, nv);
  qp = std::make_unique<QpWorkspace>(nx, 0, kMaxInequalities);
  warm.reserve(size_t(kMaxInequalities));
}

namespace {

const int kFeet[2] = {kLFoot, kRFoot};

Mat3 joint_rotation(const PhysicsModel& m, const Eigen::VectorXd& qpos, int j) {
  const double* q = qpos.data() + m.qpos_adr(j) + (j == 0 ? 3 : 0);
  return Quat(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

double sole_offset(const BodyShape& s, int side) { return -s.feet[size_t(side)].toe_j.y(); }

// translational Jacobian (3 x nv, row-major) of a world point moving with a body, into J
void point_jacobian(const mjModel* m, const mjData* d, const Vec3& p, int body, double* J) {
  mj_jac(m, d, J, nullptr, p.data(), body);
}

// J-dot qdot of a body origin: accelerations with qacc = 0 (deps_eval 2: cacc carries -g)
Vec3 jdot_qdot(const mjModel* m, mjData* d, int body) {
  mjtNum res[6];
  mj_objectAcceleration(m, d, mjOBJ_BODY, body, res, 0);
  return Vec3(res[3] + m->opt.gravity[0], res[4] + m->opt.gravity[1], res[5] + m->opt.gravity[2]);
}

}  // namespace

void optimizer_reset(const PhysicsModel& model, OptimizerState& s, const Mat3* R_local,
                     const Vec3& root_xz) {
  FkFrame fk;
  forward_kinematics(model.shape(), R_local, Vec3::Zero(), fk);
  double lo = 1e9;
  for (const Vec3& q : foot_points_w(model.shape(), fk)) lo = std::min(lo, q.y());
  set_pose(model, s.phys, R_local, Vec3(root_xz.x(), -lo, root_xz.z()));
  for (int i = 0; i < model.nq(); ++i) s.qpos[i] = s.phys.mj()->qpos[i];
  s.qvel.setZero();
  s.started = true;
  s.warm.clear();
  s.warm_contacts = -1;
}

namespace {

const std::vector<int> kNoWarmStart;

// The sizes of one frame's problem: x = [qdd (nv); lambda (3 nc)], nc contact points (4 per
// support square), n_touching non-foot joints at the floor.
struct FrameSize {
  int nv = 0, nc = 0, nx = 0, n_touching = 0;
};

// The least-squares rows A x ~ b of the objective, written in place; each row scaled by sqrt(w).
struct Rows {
  Eigen::Block<Eigen::MatrixXd> A;
  Eigen::VectorBlock<Eigen::VectorXd> b;
  int row = 0;
  int next(double rhs, double w) {  // the caller fills A.row(row) scaled by sqrt(w)
    b[row] = std::sqrt(w) * rhs;
    return row++;
  }
};

// Stage 1: the simulation state of the previous frame, its mass matrix, bias and body accelerations
// at qacc = 0 (for J-dot qdot)
void load_dynamics(const PhysicsModel& model, OptimizerState& s) {
  const mjModel* m = model.mj();
  mjData* d = s.phys.mj();
  for (int i = 0; i < m->nq; ++i) d->qpos[i] = s.qpos[i];
  for (int i = 0; i < m->nv; ++i) d->qvel[i] = s.qvel[i];
  mass_matrix_and_bias(model, s.phys, s.M, s.h);  // sized already: no allocation
  for (int i = 0; i < m->nv; ++i) d->qacc[i] = 0;
  mj_rnePostConstraint(m, d);
}

// Stage 2, contacts (digest 2.4): a foot whose sole is near the floor with a confident contact
// probability, and any other candidate joint at the floor, gets a support square of 4 points,
// sized with the body; their translational Jacobians into s.Jc (rows 3k..3k+2 for point k)
void find_contacts(const PhysicsModel& model, const OptimizerParams& p, OptimizerState& s,
                   const FrameInput& in, FrameOutput& out, FrameSize& n) {
  const double scale = model.shape().height / embedded_tables().template_body.shape.height;
  const double half = p.support_half * scale;
  n.nc = 0;
  auto add_square = [&](const Vec3& centre, int body, int foot) {
    for (double dx : {-half, half})
      for (double dz : {-half, half}) {
        s.cpt[size_t(n.nc)] = Vec3(centre.x() + dx, centre.y(), centre.z() + dz);
        s.cbody[size_t(n.nc)] = body;
        s.cfoot[size_t(n.nc++)] = foot;
      }
  };
  for (int side = 0; side < 2; ++side) {
    const Vec3 pj = joint_position(model, s.phys, kFeet[side]);
    const double sole = pj.y() - sole_offset(model.shape(), side);
    out.foot_contact[size_t(side)] =
        in.contact[side] > p.contact_threshold && sole <= p.foot_margin;
    if (out.foot_contact[size_t(side)])
      add_square(Vec3(pj.x(), sole, pj.z()), model.body_id(kFeet[side]), side);
  }
  // the 14 other candidates (PIP's): a joint centre closer to the floor than a foot joint at rest
  static const int kCandidates[] = {kLHip,   kRHip,   kSpine1,    kLKnee,     kRKnee,
                                    kSpine2, kSpine3, kLShoulder, kRShoulder, kHead,
                                    kLElbow, kRElbow, kLHand,     kRHand};
  const double joint_floor = sole_offset(model.shape(), 0);
  n.n_touching = 0;
  for (int j : kCandidates) {
    const Vec3 pj = joint_position(model, s.phys, j);
    if (pj.y() > joint_floor) continue;
    s.touching[size_t(n.n_touching++)] = j;
    add_square(pj, model.body_id(j), -1);
  }
  n.nx = n.nv + 3 * n.nc;
  for (int k = 0; k < n.nc; ++k)
    point_jacobian(model.mj(), s.phys.mj(), s.cpt[size_t(k)], s.cbody[size_t(k)],
                   s.Jc.data() + size_t(3 * k * n.nv));
}

// Stage 3a: rotation PD on the root orientation and the 23 ball joints (singularity-free: log map)
void rotation_pd_rows(const PhysicsModel& model, const OptimizerParams& p, const OptimizerState& s,
                      const FrameInput& in, Rows& r) {
  for (int j = 0; j < kNumJoints; ++j) {
    const Vec3 err = so3_log(joint_rotation(model, s.qpos, j).transpose() * in.R_local_ref[j]);
    const int dof = model.dof_adr(j) + (j == 0 ? 3 : 0);
    for (int k = 0; k < 3; ++k)
      r.A(r.next(p.kp_angular * err[k] - p.kd_angular * s.qvel[dof + k], 1.0), dof + k) = 1;
  }
}

// Stage 3b: joint-position PD from the reference velocities (joints 0..21 without the feet)
void velocity_pd_rows(const PhysicsModel& model, const OptimizerParams& p, OptimizerState& s,
                      const FrameInput& in, int nv, Rows& r) {
  if (!in.v_ref || !(p.coeff_jvel > 0)) return;
  const mjModel* m = model.mj();
  mjData* d = s.phys.mj();
  for (int j = 0; j < 22; ++j) {
    if (j == kLFoot || j == kRFoot) continue;
    const int bj = model.body_id(j);
    point_jacobian(m, d, joint_position(model, s.phys, j), bj, s.J3.data());
    const Vec3 v = s.J3 * s.qvel, jd = jdot_qdot(m, d, bj);
    const Vec3 a_des = p.kp_linear * ((*in.v_ref)[size_t(j)] * p.dt) - p.kd_linear * v - jd;
    const double w = p.coeff_jvel * (j == 0 ? p.coeff_jvel_root : 1), sw = std::sqrt(w);
    for (int k = 0; k < 3; ++k) r.A.row(r.next(a_des[k], w)).head(nv) = sw * s.J3.row(k);
  }
}

// Stage 3c (ours): a foot the estimator says is in contact is pulled onto the floor, a vertical PD
// on its sole: the reference velocities' bias otherwise lifts the body a few cm per second, the
// soles leave the contact margin and the root's residual force carries the body instead
void foot_floor_rows(const PhysicsModel& model, const OptimizerParams& p, OptimizerState& s,
                     const FrameInput& in, int nv, Rows& r) {
  if (!(p.coeff_floor > 0)) return;
  for (int side = 0; side < 2; ++side) {
    if (in.contact[side] <= p.contact_threshold) continue;
    const int bf = model.body_id(kFeet[side]);
    const Vec3 pf = joint_position(model, s.phys, kFeet[side]);
    const double sole = pf.y() - sole_offset(model.shape(), side);
    point_jacobian(model.mj(), s.phys.mj(), pf, bf, s.J3.data());
    const double vy = (s.J3 * s.qvel)[1], jd = jdot_qdot(model.mj(), s.phys.mj(), bf).y();
    const double a_des = p.kp_floor * (0.0 - sole) - p.kd_floor * vy - jd;
    r.A.row(r.next(a_des, p.coeff_floor)).head(nv) = std::sqrt(p.coeff_floor) * s.J3.row(1);
  }
}

// Stage 3d: contact forces are cheap only at points touching the floor; then the torques
// tau = M qdd + h - Jc^T lambda toward 0 (the root's 6 are the residual forces), in body-relative
// units: forces per body mass, torques per m h^2. PIP's weights were set for its 40 kg body with
// 0.1 kg m^2 links (digest 2.2); normalised, the same weights balance the PD rows for a 20 kg child
// and a 90 kg adult alike
void force_and_torque_rows(const PhysicsModel& model, const OptimizerParams& p,
                           const OptimizerState& s, const FrameSize& n, Rows& r) {
  const double inv_mass = 1.0 / model.total_mass();
  for (int k = 0; k < n.nc; ++k) {
    const double w = p.coeff_lambda * std::max(s.cpt[size_t(k)].y(), p.signorini_floor);
    for (int c = 0; c < 3; ++c) r.A(r.next(0.0, w), n.nv + 3 * k + c) = std::sqrt(w) * inv_mass;
  }
  const double inv_inertia = inv_mass / (model.shape().height * model.shape().height);
  for (int i = 0; i < n.nv; ++i) {
    const double w = i < 6 ? p.coeff_virtual : p.coeff_tau,
                 k = (i < 3 ? inv_mass : inv_inertia) * std::sqrt(w);
    const int row = r.next(-(i < 3 ? inv_mass : inv_inertia) * s.h[i], w);
    r.A.row(row).head(n.nv) = k * s.M.row(i);
    if (n.nc) r.A.row(row).segment(n.nv, 3 * n.nc) = -k * s.Jc.col(i).head(3 * n.nc).transpose();
  }
}

// Stage 3: the objective's rows, then G = A^T A (lower triangle by a rank update, mirrored) and
// a = -A^T b
void build_objective(const PhysicsModel& model, const OptimizerParams& p, OptimizerState& s,
                     const FrameInput& in, const FrameSize& n) {
  const int rows =
      3 * kNumJoints + 3 * 22 + 2 + 3 * n.nc + n.nv;  // rotation, position, floor, forces, torques
  Rows r{s.A.topLeftCorner(rows, n.nx), s.b.head(rows)};
  r.A.setZero();
  r.b.setZero();
  rotation_pd_rows(model, p, s, in, r);
  velocity_pd_rows(model, p, s, in, n.nv, r);
  foot_floor_rows(model, p, s, in, n.nv, r);
  force_and_torque_rows(model, p, s, n, r);
  const auto Au = r.A.topRows(r.row);
  auto G = s.G.topLeftCorner(n.nx, n.nx);
  G.setZero();
  G.selfadjointView<Eigen::Lower>().rankUpdate(Au.transpose());
  G.triangularView<Eigen::StrictlyUpper>() = G.transpose();
  G.diagonal().array() += 1e-9;
  auto a = s.a.head(n.nx);
  a.noalias() = Au.transpose() * r.b.head(r.row);
  a = -a;
}

// lo <= v + dt J qdd <= hi for the 3 rows of s.J3, as 6 columns of C^T x >= c from `col` on
void velocity_bounds(OptimizerState& s, const OptimizerParams& p, int nv, const Vec3& v,
                     const double* lo, const double* hi, int& col) {
  for (int k = 0; k < 3; ++k) {
    s.C.col(col).head(nv) = p.dt * s.J3.row(k).transpose();
    s.c[col++] = lo[k] - v[k];
    s.C.col(col).head(nv) = -p.dt * s.J3.row(k).transpose();
    s.c[col++] = v[k] - hi[k];
  }
}

// Stage 4, inequalities C^T x >= c (digest 2.6): the friction pyramid, the foot velocity bounds
// from the contact probability, and joints at the floor neither sinking further nor sliding fast;
// returns their number
int build_inequalities(const PhysicsModel& model, const OptimizerParams& p, OptimizerState& s,
                       const FrameInput& in, const FrameSize& n) {
  const int n_in = 4 * n.nc + 12 + 6 * n.n_touching;
  auto C = s.C.topLeftCorner(n.nx, n_in);
  C.setZero();
  s.c.head(n_in).setZero();
  int col = 0;
  for (int k = 0; k < n.nc; ++k)
    for (int axis : {0, 2})
      for (double sg : {1.0, -1.0}) {
        C(n.nv + 3 * k + axis, col) = -sg * std::sqrt(2.0);
        C(n.nv + 3 * k + 1, col) = p.mu;  // mu lambda_y >= +-sqrt(2) lambda_{x,z}
        ++col;
      }
  const mjModel* m = model.mj();
  mjData* d = s.phys.mj();
  for (int side = 0; side < 2; ++side) {
    const int bf = model.body_id(kFeet[side]);
    const Vec3 pf = joint_position(model, s.phys, kFeet[side]);
    point_jacobian(m, d, pf, bf, s.J3.data());
    const Vec3 v = s.J3 * s.qvel;
    const double cp = std::min(in.contact[side], p.th_saturation - 1e-5);
    const double th = -std::log(std::max(cp, 1e-12) / p.th_saturation);
    const double th_y = (0.0 - (pf.y() - sole_offset(model.shape(), side))) / p.dt;
    const double lo[3] = {-th, th_y, -th}, hi[3] = {th, std::max(th, th_y) + 1e-6, th};
    velocity_bounds(s, p, n.nv, v, lo, hi, col);
  }
  for (int t = 0; t < n.n_touching; ++t) {
    const int j = s.touching[size_t(t)];
    point_jacobian(m, d, joint_position(model, s.phys, j), model.body_id(j), s.J3.data());
    const Vec3 v = s.J3 * s.qvel;
    const double lo[3] = {-0.1, 0.0, -0.1}, hi[3] = {0.1, 100.0, 0.1};
    velocity_bounds(s, p, n.nv, v, lo, hi, col);
  }
  return n_in;
}

// Stage 5: the QP (warm-started from the last frame's active set when the contacts are the same);
// if it fails, PIP's fallback drops the inequalities, and if that fails too, qdd = 0
void solve_frame(OptimizerState& s, const FrameSize& n, int n_in, FrameOutput& out) {
  const auto G = s.G.topLeftCorner(n.nx, n.nx);
  const auto a = s.a.head(n.nx);
  const auto C = s.C.topLeftCorner(n.nx, n_in);
  const auto c = s.c.head(n_in);
  QpWorkspace& ws = *s.qp;
  const std::vector<int>& warm = n.nc == s.warm_contacts ? s.warm : kNoWarmStart;
  const auto none = s.C.topLeftCorner(n.nx, 0);
  const auto none_b = s.c.head(0);
  QpStatus st = solve_qp(ws, G, a, none, none_b, C, c, {}, warm);
  auto x = s.x.head(n.nx);
  out.qp_ok =
      st == QpStatus::kOptimal && ws.x.head(n.nx).allFinite() && ws.x.head(n.nx).norm() < 1e5;
  if (s.keep_qp) {  // tests only: copies
    s.last_G = G;
    s.last_a = a;
    s.last_C = C;
    s.last_c = c;
    s.last_x = ws.x.head(n.nx);
  }
  out.qp_iterations = ws.iterations;
  if (out.qp_ok) {
    x = ws.x.head(n.nx);
    s.warm.assign(ws.active.begin(), ws.active.end());
    s.warm_contacts = n.nc;
    return;
  }
  ++s.qp_failures;
  st = solve_qp(ws, G, a, none, none_b, none, none_b);
  if (st == QpStatus::kOptimal && ws.x.head(n.nx).allFinite())
    x = ws.x.head(n.nx);
  else {
    ++s.fallback_failures;
    x.setZero();
  }
  s.warm.clear();
}

// Stage 6: semi-implicit Euler, then the pose, root and ground reaction forces of the frame
void integrate(const PhysicsModel& model, const OptimizerParams& p, OptimizerState& s,
               const FrameSize& n, FrameOutput& out) {
  const auto x = s.x.head(n.nx);
  mjData* d = s.phys.mj();
  s.qvel += p.dt * x.head(n.nv);
  for (int i = 0; i < n.nv; ++i) d->qvel[i] = s.qvel[i];
  mj_integratePos(model.mj(), s.qpos.data(), d->qvel, p.dt);
  out.grf = {Vec3::Zero(), Vec3::Zero()};
  for (int k = 0; k < n.nc; ++k)
    if (s.cfoot[size_t(k)] >= 0) out.grf[size_t(s.cfoot[size_t(k)])] += x.segment<3>(n.nv + 3 * k);
  for (int j = 0; j < kNumJoints; ++j) out.R_local[size_t(j)] = joint_rotation(model, s.qpos, j);
  out.root_w = Vec3(s.qpos[0], s.qpos[1], s.qpos[2]);
}

}  // namespace

// The dual PD controller + dynamics + contact QP of one frame (paper Sec. 3.4, digest 2), as its
// stages: dynamics, contacts, objective, inequalities, QP, integration
void optimizer_step(const PhysicsModel& model, const OptimizerParams& p, OptimizerState& s,
                    const FrameInput& in, FrameOutput& out) {
  if (!s.started) optimizer_reset(model, s, in.R_local_ref, Vec3::Zero());
  ++s.frames;
  FrameSize n;
  n.nv = model.nv();
  load_dynamics(model, s);
  find_contacts(model, p, s, in, out, n);
  build_objective(model, p, s, in, n);
  const int n_in = build_inequalities(model, p, s, in, n);
  solve_frame(s, n, n_in, out);
  integrate(model, p, s, n, out);
}

}  // namespace psp::physics
