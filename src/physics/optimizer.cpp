#include "physics/optimizer.h"

#include <mujoco/mujoco.h>

#include <cmath>

#include "core/error.h"

namespace psp::physics {

using namespace body;

bool OptimizerParams::validate(std::string* error) const {
  if (!(kp_angular >= 0 && kd_angular >= 0 && kp_linear >= 0 && kd_linear >= 0 && coeff_jvel >= 0 &&
        coeff_lambda > 0 && coeff_floor >= 0 && kp_floor >= 0 && kd_floor >= 0 && signorini_floor > 0 && coeff_virtual > 0 && coeff_tau > 0 && mu > 0 && support_half > 0 && dt > 0 && dt < 0.1)) {
    if (error) *error = "optimizer gains and weights must be non-negative, weights, mu and dt positive";
    return false;
  }
  return true;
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

void optimizer_reset(const PhysicsModel& model, OptimizerState& s, const Mat3* R_local, const Vec3& root_xz) {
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
}

void optimizer_step(const PhysicsModel& model, const OptimizerParams& p, OptimizerState& s, const FrameInput& in,
                    FrameOutput& out) {
  const mjModel* m = model.mj();
  mjData* d = s.phys.mj();
  const int nv = m->nv;
  if (!s.started) optimizer_reset(model, s, in.R_local_ref, Vec3::Zero());
  ++s.frames;
  for (int i = 0; i < m->nq; ++i) d->qpos[i] = s.qpos[i];
  for (int i = 0; i < nv; ++i) d->qvel[i] = s.qvel[i];
  Eigen::MatrixXd& M = s.M;
  Eigen::VectorXd& h = s.h;
  mass_matrix_and_bias(model, s.phys, M, h);  // sized already: no allocation
  for (int i = 0; i < nv; ++i) d->qacc[i] = 0;
  mj_rnePostConstraint(m, d);  // body accelerations at qacc = 0, for J-dot qdot

  // contacts (digest 2.4): a foot whose sole is near the floor with a confident contact
  // probability, and any other candidate joint at the floor, gets a support square of 4 points,
  // sized with the body
  const double scale = model.shape().height / embedded_tables().template_body.shape.height;
  const double half = p.support_half * scale;
  int nc = 0;
  auto add_square = [&](const Vec3& centre, int body, int foot) {
    for (double dx : {-half, half})
      for (double dz : {-half, half}) {
        s.cpt[size_t(nc)] = Vec3(centre.x() + dx, centre.y(), centre.z() + dz);
        s.cbody[size_t(nc)] = body;
        s.cfoot[size_t(nc++)] = foot;
      }
  };
  for (int side = 0; side < 2; ++side) {
    const Vec3 pj = joint_position(model, s.phys, kFeet[side]);
    const double sole = pj.y() - sole_offset(model.shape(), side);
    out.foot_contact[size_t(side)] = in.contact[side] > p.contact_threshold && sole <= p.foot_margin;
    if (out.foot_contact[size_t(side)]) add_square(Vec3(pj.x(), sole, pj.z()), model.body_id(kFeet[side]), side);
  }
  // the 14 other candidates (PIP's): a joint centre closer to the floor than a foot joint at rest
  static const int kCandidates[] = {kLHip, kRHip, kSpine1, kLKnee, kRKnee, kSpine2, kSpine3,
                                    kLShoulder, kRShoulder, kHead, kLElbow, kRElbow, kLHand, kRHand};
  const double joint_floor = sole_offset(model.shape(), 0);
  int n_touching = 0;
  for (int j : kCandidates) {
    const Vec3 pj = joint_position(model, s.phys, j);
    if (pj.y() > joint_floor) continue;
    s.touching[size_t(n_touching++)] = j;
    add_square(pj, model.body_id(j), -1);
  }
  const int nx = nv + 3 * nc;
  auto& Jc = s.Jc;  // rows 3k..3k+2 (row-major: contiguous) for contact point k
  for (int k = 0; k < nc; ++k) point_jacobian(m, d, s.cpt[size_t(k)], s.cbody[size_t(k)], Jc.data() + size_t(3 * k * nv));
  auto& J3 = s.J3;

  // least-squares rows A x ~ b over x = [qdd (nv); lambda (3 nc)], written in place
  const int rows = 3 * kNumJoints + 3 * 22 + 2 + 3 * nc + nv;  // rotation, position, floor, forces, torques
  auto A = s.A.topLeftCorner(rows, nx);
  auto b = s.b.head(rows);
  A.setZero();
  b.setZero();
  int row = 0;
  auto next_row = [&](double rhs, double w) {  // the caller fills A.row(row) scaled by sqrt(w)
    b[row] = std::sqrt(w) * rhs;
    return row++;
  };
  // 1. rotation PD on the root orientation and the 23 ball joints (singularity-free: log map)
  for (int j = 0; j < kNumJoints; ++j) {
    const Vec3 err = so3_log(joint_rotation(model, s.qpos, j).transpose() * in.R_local_ref[j]);
    const int dof = model.dof_adr(j) + (j == 0 ? 3 : 0);
    for (int k = 0; k < 3; ++k) A(next_row(p.kp_angular * err[k] - p.kd_angular * s.qvel[dof + k], 1.0), dof + k) = 1;
  }
  // 2. joint-position PD from the reference velocities (joints 0..21 without the feet)
  if (in.v_ref && p.coeff_jvel > 0)
    for (int j = 0; j < 22; ++j) {
      if (j == kLFoot || j == kRFoot) continue;
      const int bj = model.body_id(j);
      point_jacobian(m, d, joint_position(model, s.phys, j), bj, J3.data());
      const Vec3 v = J3 * s.qvel, jd = jdot_qdot(m, d, bj);
      const Vec3 a_des = p.kp_linear * ((*in.v_ref)[size_t(j)] * p.dt) - p.kd_linear * v - jd;
      const double sw = std::sqrt(p.coeff_jvel);
      for (int k = 0; k < 3; ++k) A.row(next_row(a_des[k], p.coeff_jvel)).head(nv) = sw * J3.row(k);
    }
  // 2b. (ours) a foot the estimator says is in contact is pulled onto the floor, a vertical PD on
  // its sole: the reference velocities' bias otherwise lifts the body a few cm per second, the
  // soles leave the contact margin and the root's residual force carries the body instead
  if (p.coeff_floor > 0)
    for (int side = 0; side < 2; ++side) {
      if (in.contact[side] <= p.contact_threshold) continue;
      const int bf = model.body_id(kFeet[side]);
      const Vec3 pf = joint_position(model, s.phys, kFeet[side]);
      const double sole = pf.y() - sole_offset(model.shape(), side);
      point_jacobian(m, d, pf, bf, J3.data());
      const double vy = (J3 * s.qvel)[1], jd = jdot_qdot(m, d, bf).y();
      const double a_des = p.kp_floor * (0.0 - sole) - p.kd_floor * vy - jd;
      A.row(next_row(a_des, p.coeff_floor)).head(nv) = std::sqrt(p.coeff_floor) * J3.row(1);
    }
  // 3. contact forces are cheap only at points touching the floor; per unit of body mass, like
  // the torques below
  const double inv_mass = 1.0 / model.total_mass();
  for (int k = 0; k < nc; ++k) {
    const double w = p.coeff_lambda * std::max(s.cpt[size_t(k)].y(), p.signorini_floor);
    for (int c = 0; c < 3; ++c) A(next_row(0.0, w), nv + 3 * k + c) = std::sqrt(w) * inv_mass;
  }
  // 4. torques tau = M qdd + h - Jc^T lambda toward 0 (the root's 6 are the residual forces),
  // in body-relative units: forces per body mass, torques per m h^2. PIP's weights were set for its
  // 40 kg body with 0.1 kg m^2 links (digest 2.2); normalised, the same weights balance the PD rows
  // for a 20 kg child and a 90 kg adult alike
  const double inv_inertia = inv_mass / (model.shape().height * model.shape().height);
  for (int i = 0; i < nv; ++i) {
    const double w = i < 6 ? p.coeff_virtual : p.coeff_tau, k = (i < 3 ? inv_mass : inv_inertia) * std::sqrt(w);
    const int r = next_row(-(i < 3 ? inv_mass : inv_inertia) * h[i], w);
    A.row(r).head(nv) = k * M.row(i);
    if (nc) A.row(r).segment(nv, 3 * nc) = -k * Jc.col(i).head(3 * nc).transpose();
  }
  // G = A^T A on the lower triangle only (rank update), then mirrored
  const auto Au = A.topRows(row);
  auto G = s.G.topLeftCorner(nx, nx);
  G.setZero();
  G.selfadjointView<Eigen::Lower>().rankUpdate(Au.transpose());
  G.triangularView<Eigen::StrictlyUpper>() = G.transpose();
  G.diagonal().array() += 1e-9;
  auto a = s.a.head(nx);
  a.noalias() = Au.transpose() * b.head(row);
  a = -a;

  // inequalities C^T x >= c: friction pyramid, then the foot velocity bounds (digest 2.6)
  const int n_in = 4 * nc + 12 + 6 * n_touching;
  auto C = s.C.topLeftCorner(nx, n_in);
  auto c = s.c.head(n_in);
  C.setZero();
  c.setZero();
  int col = 0;
  for (int k = 0; k < nc; ++k)
    for (int axis : {0, 2})
      for (double sg : {1.0, -1.0}) {
        C(nv + 3 * k + axis, col) = -sg * std::sqrt(2.0);
        C(nv + 3 * k + 1, col) = p.mu;  // mu lambda_y >= +-sqrt(2) lambda_{x,z}
        ++col;
      }
  for (int side = 0; side < 2; ++side) {
    const int bf = model.body_id(kFeet[side]);
    const Vec3 pf = joint_position(model, s.phys, kFeet[side]);
    point_jacobian(m, d, pf, bf, J3.data());
    const Vec3 v = J3 * s.qvel;
    const double cp = std::min(in.contact[side], p.th_saturation - 1e-5);
    const double th = -std::log(std::max(cp, 1e-12) / p.th_saturation);
    const double th_y = (0.0 - (pf.y() - sole_offset(model.shape(), side))) / p.dt;
    const double lo[3] = {-th, th_y, -th}, hi[3] = {th, std::max(th, th_y) + 1e-6, th};
    for (int k = 0; k < 3; ++k) {  // lo <= v + dt J qdd <= hi
      C.col(col).head(nv) = p.dt * J3.row(k).transpose();
      c[col++] = lo[k] - v[k];
      C.col(col).head(nv) = -p.dt * J3.row(k).transpose();
      c[col++] = v[k] - hi[k];
    }
  }
  // a joint at the floor may not sink further, nor slide fast (digest 2.6)
  for (int t = 0; t < n_touching; ++t) {
    const int j = s.touching[size_t(t)];
    point_jacobian(m, d, joint_position(model, s.phys, j), model.body_id(j), J3.data());
    const Vec3 v = J3 * s.qvel;
    const double lo[3] = {-0.1, 0.0, -0.1}, hi[3] = {0.1, 100.0, 0.1};
    for (int k = 0; k < 3; ++k) {
      C.col(col).head(nv) = p.dt * J3.row(k).transpose();
      c[col++] = lo[k] - v[k];
      C.col(col).head(nv) = -p.dt * J3.row(k).transpose();
      c[col++] = v[k] - hi[k];
    }
  }
  QpWorkspace& ws = *s.qp;
  const std::vector<int>& warm = nc == s.warm_contacts ? s.warm : kNoWarmStart;
  const auto none = s.C.topLeftCorner(nx, 0);
  const auto none_b = s.c.head(0);
  QpStatus st = solve_qp(ws, G, a, none, none_b, C, c, {}, warm);
  auto x = s.x.head(nx);
  out.qp_ok = st == QpStatus::kOptimal && ws.x.head(nx).allFinite() && ws.x.head(nx).norm() < 1e5;
  if (s.keep_qp) {  // tests only: copies
    s.last_G = G;
    s.last_a = a;
    s.last_C = C;
    s.last_c = c;
    s.last_x = ws.x.head(nx);
  }
  out.qp_iterations = ws.iterations;
  if (out.qp_ok) {
    x = ws.x.head(nx);
    s.warm.assign(ws.active.begin(), ws.active.end());
    s.warm_contacts = nc;
  } else {  // PIP's fallback: drop the inequalities
    ++s.qp_failures;
    st = solve_qp(ws, G, a, none, none_b, none, none_b);
    if (st == QpStatus::kOptimal && ws.x.head(nx).allFinite()) x = ws.x.head(nx);
    else {
      ++s.fallback_failures;
      x.setZero();
    }
    s.warm.clear();
  }
  // semi-implicit Euler
  s.qvel += p.dt * x.head(nv);
  for (int i = 0; i < nv; ++i) d->qvel[i] = s.qvel[i];
  mj_integratePos(m, s.qpos.data(), d->qvel, p.dt);
  out.grf = {Vec3::Zero(), Vec3::Zero()};
  for (int k = 0; k < nc; ++k)
    if (s.cfoot[size_t(k)] >= 0) out.grf[size_t(s.cfoot[size_t(k)])] += x.segment<3>(nv + 3 * k);
  for (int j = 0; j < kNumJoints; ++j) out.R_local[size_t(j)] = joint_rotation(model, s.qpos, j);
  out.root_w = Vec3(s.qpos[0], s.qpos[1], s.qpos[2]);
}

}  // namespace psp::physics
