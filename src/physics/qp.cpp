#include "physics/qp.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

#include "core/field_check.h"

namespace psp::physics {

bool QpParams::validate(std::string* error) const {
  return FieldCheck(error)
      .need(feasibility_tol > 0 && feasibility_tol < 1e-2, "feasibility_tol", feasibility_tol,
            "in (0, 1e-2)")
      .need(max_iterations > 0, "max_iterations", max_iterations, "> 0")
      .ok();
}

const char* qp_status_name(QpStatus s) {
  switch (s) {
    case QpStatus::kOptimal:
      return "optimal";
    case QpStatus::kInfeasible:
      return "infeasible";
    case QpStatus::kNotPositiveDefinite:
      return "G not positive definite";
    case QpStatus::kMaxIterations:
      return "iteration limit";
    default:
      return "bad input";
  }
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The factorisation of the active set lives in the workspace: J = Q^T L^-T with J^T N_A = [R; 0]
// (R upper triangular), n the problem size.

// appends a constraint whose d = J^T n is in ws.d; rotates d's tail onto d[q]; false if dependent
bool active_add(QpWorkspace& ws, int n, int id, double mult, double eps, const VecX& nrm,
                double rhs) {
  auto d = ws.d.head(n);
  const int q = ws.q;
  for (int j = n - 1; j > q; --j) {
    const double h = std::hypot(d[j - 1], d[j]);
    if (h == 0) continue;
    const double c = d[j - 1] / h, s = d[j] / h;
    d[j - 1] = h;  // the reflection [c s; s -c] on columns j-1, j of J
    d[j] = 0;
    for (int k = 0; k < n; ++k) {
      const double a = ws.J(k, j - 1), b = ws.J(k, j);
      ws.J(k, j - 1) = c * a + s * b;
      ws.J(k, j) = s * a - c * b;
    }
  }
  if (std::abs(d[q]) <= eps) return false;
  ws.R.col(q).head(q + 1) = d.head(q + 1);
  ws.index.push_back(id);
  ws.u.push_back(mult);
  ws.N.col(q).head(n) = nrm.head(n);
  ws.b.push_back(rhs);
  ++ws.q;
  return true;
}

// removes active constraint at position l and restores the triangle by rotations
void active_drop(QpWorkspace& ws, int n, int l) {
  for (int c = l; c + 1 < ws.q; ++c) {
    ws.R.col(c).head(n) = ws.R.col(c + 1).head(n);
    ws.N.col(c).head(n) = ws.N.col(c + 1).head(n);
  }
  ws.R.col(ws.q - 1).head(n).setZero();
  ws.index.erase(ws.index.begin() + l);
  ws.u.erase(ws.u.begin() + l);
  ws.b.erase(ws.b.begin() + l);
  const int q = --ws.q;
  for (int j = l; j < q; ++j) {  // R(j + 1, j) is the sub-diagonal left by the removal
    const double h = std::hypot(ws.R(j, j), ws.R(j + 1, j));
    if (h == 0) continue;
    const double c = ws.R(j, j) / h, s = ws.R(j + 1, j) / h;
    for (int k = j; k < q; ++k) {
      const double a = ws.R(j, k), b = ws.R(j + 1, k);
      ws.R(j, k) = c * a + s * b;
      ws.R(j + 1, k) = s * a - c * b;
    }
    for (int k = 0; k < n; ++k) {
      const double a = ws.J(k, j), b = ws.J(k, j + 1);
      ws.J(k, j) = c * a + s * b;
      ws.J(k, j + 1) = s * a - c * b;
    }
  }
  ws.R.row(q).head(n).setZero();
}

}  // namespace

QpWorkspace::QpWorkspace(int n, int me, int mi) : n_max(n), me_max(me), mi_max(mi) {
  for (MatX* m : {&L, &J, &R, &N}) m->setZero(n, n);
  for (VecX* v : {&x, &x_unc, &d, &z, &r, &w, &nrm}) v->setZero(n);
  index.reserve(size_t(n)), u.reserve(size_t(n)), b.reserve(size_t(n)), active.reserve(size_t(n));
  eq_sign.reserve(size_t(me)), is_active.reserve(size_t(mi));
}

// Goldfarb-Idnani's dual active-set method: the unconstrained optimum, the equalities, then the
// loop that adds the most violated inequality with partial and full steps, dropping constraints;
// ~145 lines because every step shares the factorisation (J, R) and the active set, and split
// up the algorithm's order would be harder to check against the paper (issue 17).
QpStatus solve_qp(QpWorkspace& ws, const RefM& G, const RefV& a, const RefM& Ce, const RefV& be,
                  const RefM& Ci, const RefV& bi, const QpParams& params,
                  const std::vector<int>& warm_start) {
  const int n = int(G.rows()), me = int(Ce.cols()), mi = int(Ci.cols());
  ws.iterations = 0, ws.q = 0, ws.objective = 0;
  ws.index.clear(), ws.u.clear(), ws.b.clear(), ws.active.clear();
  std::string err;
  if (!params.validate(&err) || n > ws.n_max || me > ws.me_max || mi > ws.mi_max || G.cols() != n ||
      a.size() != n || (me && Ce.rows() != n) || be.size() != me || (mi && Ci.rows() != n) ||
      bi.size() != mi || !G.allFinite() || !a.allFinite())
    return QpStatus::kBadInput;
  auto L = ws.L.topLeftCorner(n, n);
  L = G;
  Eigen::Ref<MatX> Lr(L);
  Eigen::LLT<Eigen::Ref<MatX>> llt(Lr);  // in place: no buffer of its own
  if (llt.info() != Eigen::Success) return QpStatus::kNotPositiveDefinite;
  const auto Lt = L.triangularView<Eigen::Lower>();
  auto J = ws.J.topLeftCorner(n, n);
  J.setIdentity();
  Lt.transpose().solveInPlace(J);  // J = L^-T
  ws.R.topLeftCorner(n, n).setZero();
  auto x = ws.x.head(n);
  x = -a;
  Lt.solveInPlace(x);
  Lt.transpose().solveInPlace(x);  // x = -G^-1 a
  ws.x_unc.head(n) = x;
  const double eps = 1e-14 * (1 + G.norm());

  // adds the constraint in ws.nrm (rhs b); equality or inequality; false if infeasible
  auto add_constraint = [&](double b, int id, bool equality) -> bool {
    auto nrm = ws.nrm.head(n);
    if (equality && nrm.dot(x) - b > 0) {  // approach an equality from its violated side
      nrm = -nrm;
      b = -b;
    }
    double u_new = 0;
    for (int guard = 0; guard < 4 * n + 4 * (me + mi) + 10; ++guard) {
      const int q = ws.q;
      auto d = ws.d.head(n);
      d.noalias() = ws.J.topLeftCorner(n, n).transpose() * nrm;
      auto z = ws.z.head(n);
      z.noalias() = ws.J.topLeftCorner(n, n).rightCols(n - q) * d.tail(n - q);
      auto r = ws.r.head(q);
      r = d.head(q);
      ws.R.topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(r);
      // dual step: the first active inequality whose multiplier would reach zero
      double t1 = kInf;
      int l = -1;
      for (int j = 0; j < q; ++j)
        if (ws.index[size_t(j)] >= 0 && r[j] > eps && ws.u[size_t(j)] / r[j] < t1) {
          t1 = ws.u[size_t(j)] / r[j];
          l = j;
        }
      const double zn = z.dot(nrm), s = nrm.dot(x) - b;
      const double t2 = zn > eps * (1 + nrm.norm()) ? -s / zn : kInf;
      const double t = std::min(t1, t2);
      if (t == kInf) return false;  // no primal and no dual step: infeasible
      for (int j = 0; j < q; ++j) ws.u[size_t(j)] -= t * r[j];
      u_new += t;
      if (t2 == kInf) {  // dual step only
        active_drop(ws, n, l);
        continue;
      }
      x += t * z;
      if (t == t2) return active_add(ws, n, id, u_new, eps, ws.nrm, b);  // full step: now active
      active_drop(ws, n, l);  // partial step: constraint l leaves the active set
    }
    return false;
  };

  ws.eq_sign.assign(size_t(me), 1.0);
  for (int k = 0; k < me; ++k) {
    ws.eq_sign[size_t(k)] = Ce.col(k).dot(x) - be[k] > 0 ? -1.0 : 1.0;
    ws.nrm.head(n) = Ce.col(k);
    if (!add_constraint(be[k], -1 - k, true)) return QpStatus::kInfeasible;
    ++ws.iterations;
  }
  ws.is_active.assign(size_t(mi), 0);
  if (!warm_start.empty()) {
    // factor the guessed constraints in, then put x and u on their manifold:
    // u = (R^T R)^-1 (b - N^T x_unc), x = x_unc + J_1 R u (G^-1 = J J^T, J^T N = [R; 0])
    for (int i : warm_start) {
      if (i < 0 || i >= mi || ws.is_active[size_t(i)]) continue;
      ws.nrm.head(n) = Ci.col(i);
      ws.d.head(n).noalias() = ws.J.topLeftCorner(n, n).transpose() * ws.nrm.head(n);
      if (active_add(ws, n, i, 0, eps, ws.nrm, bi[i])) ws.is_active[size_t(i)] = 1;
      ++ws.iterations;  // an add costs like one iteration
    }
    for (;;) {
      const int q = ws.q;
      auto w = ws.w.head(q);
      for (int j = 0; j < q; ++j)
        w[j] = ws.b[size_t(j)] - ws.N.col(j).head(n).dot(ws.x_unc.head(n));
      const auto Rq = ws.R.topLeftCorner(q, q).triangularView<Eigen::Upper>();
      Rq.transpose().solveInPlace(w);  // w = R^-T rhs
      auto u = ws.r.head(q);
      u = w;
      Rq.solveInPlace(u);
      x = ws.x_unc.head(n);
      x.noalias() += ws.J.topLeftCorner(n, n).leftCols(q) * w;  // J_1 R u = J_1 w
      int worst = -1;
      for (int j = 0; j < q; ++j) {
        ws.u[size_t(j)] = u[j];
        if (ws.index[size_t(j)] >= 0 && u[j] < 0 && (worst < 0 || u[j] < u[worst])) worst = j;
      }
      if (worst < 0) break;
      ws.is_active[size_t(ws.index[size_t(worst)])] = 0;
      active_drop(ws, n, worst);
      ++ws.iterations;
    }
  }
  QpStatus status;
  for (;;) {
    if (ws.iterations >= params.max_iterations) {
      status = QpStatus::kMaxIterations;
      break;
    }
    // the most violated inequality
    int p = -1;
    double worst = 0;
    for (int i = 0; i < mi; ++i) {
      if (ws.is_active[size_t(i)]) continue;
      const double s = Ci.col(i).dot(x) - bi[i];
      if (s < -params.feasibility_tol * (1 + std::abs(bi[i])) && s < worst) {
        worst = s;
        p = i;
      }
    }
    if (p < 0) {
      status = QpStatus::kOptimal;
      break;
    }
    ++ws.iterations;
    ws.nrm.head(n) = Ci.col(p);
    if (!add_constraint(bi[p], p, false)) {
      status = QpStatus::kInfeasible;
      break;
    }
    std::fill(ws.is_active.begin(), ws.is_active.end(), 0);
    for (int id : ws.index)
      if (id >= 0) ws.is_active[size_t(id)] = 1;
  }
  ws.z.head(n).noalias() = G * x;  // into the workspace: no temporary
  ws.objective = 0.5 * x.dot(ws.z.head(n)) + a.dot(x);
  for (int j = 0; j < ws.q; ++j)
    if (ws.index[size_t(j)] >= 0) ws.active.push_back(ws.index[size_t(j)]);
  return status;
}

QpResult solve_qp(const MatX& G, const VecX& a, const MatX& Ce, const VecX& be, const MatX& Ci,
                  const VecX& bi, const QpParams& params, const std::vector<int>& warm_start) {
  QpResult res;
  const int n = int(G.rows()), me = int(Ce.cols()), mi = int(Ci.cols());
  if (G.cols() != n || a.size() != n || (me && Ce.rows() != n) || (mi && Ci.rows() != n))
    return res;
  QpWorkspace ws(n, me, mi);
  res.status = solve_qp(ws, G, a, Ce, be, Ci, bi, params, warm_start);
  res.iterations = ws.iterations;
  if (res.status == QpStatus::kBadInput || res.status == QpStatus::kNotPositiveDefinite) return res;
  res.x = ws.x.head(n);
  res.objective = ws.objective;
  res.lambda_eq = VecX::Zero(me);
  res.lambda_in = VecX::Zero(mi);
  for (int j = 0; j < ws.q; ++j) {
    const int id = ws.index[size_t(j)];
    if (id >= 0)
      res.lambda_in[id] = ws.u[size_t(j)];
    else
      res.lambda_eq[-1 - id] = ws.u[size_t(j)] * ws.eq_sign[size_t(-1 - id)];
  }
  res.active = ws.active;
  return res;
}

}  // namespace psp::physics
