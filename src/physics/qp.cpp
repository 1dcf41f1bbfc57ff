#include "physics/qp.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

namespace psp::physics {

bool QpParams::validate(std::string* error) const {
  if (!(feasibility_tol > 0 && feasibility_tol < 1e-2 && max_iterations > 0)) {
    if (error) *error = "feasibility_tol must be in (0, 1e-2) and max_iterations positive";
    return false;
  }
  return true;
}

const char* qp_status_name(QpStatus s) {
  switch (s) {
    case QpStatus::kOptimal: return "optimal";
    case QpStatus::kInfeasible: return "infeasible";
    case QpStatus::kNotPositiveDefinite: return "G not positive definite";
    case QpStatus::kMaxIterations: return "iteration limit";
    default: return "bad input";
  }
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The factorisation of the active set: J = Q^T L^-T with J^T N_A = [R; 0] (R upper triangular).
struct ActiveSet {
  MatX J, R;
  std::vector<int> index;  // constraint id: equality k -> -1 - k, inequality i -> i
  std::vector<double> u;   // multipliers of the active constraints
  std::vector<VecX> N;     // their normals (equalities as approached: possibly flipped)
  std::vector<double> b;   // and right-hand sides
  int q = 0;

  // appends a constraint whose d = J^T n is given; rotates d's tail onto d[q]; false if dependent
  bool add(VecX d, int id, double mult, double eps, const VecX& nrm, double rhs) {
    const int n = int(J.rows());
    for (int j = n - 1; j > q; --j) {
      const double h = std::hypot(d[j - 1], d[j]);
      if (h == 0) continue;
      const double c = d[j - 1] / h, s = d[j] / h;
      d[j - 1] = h;  // the reflection [c s; s -c] on columns j-1, j of J
      d[j] = 0;
      for (int k = 0; k < n; ++k) {
        const double a = J(k, j - 1), b = J(k, j);
        J(k, j - 1) = c * a + s * b;
        J(k, j) = s * a - c * b;
      }
    }
    if (std::abs(d[q]) <= eps) return false;
    R.col(q).head(q + 1) = d.head(q + 1);
    index.push_back(id);
    u.push_back(mult);
    N.push_back(nrm);
    b.push_back(rhs);
    ++q;
    return true;
  }

  // removes active constraint at position l and restores the triangle by rotations
  void drop(int l) {
    const int n = int(J.rows());
    for (int c = l; c + 1 < q; ++c) R.col(c) = R.col(c + 1);
    R.col(q - 1).setZero();
    index.erase(index.begin() + l);
    u.erase(u.begin() + l);
    N.erase(N.begin() + l);
    b.erase(b.begin() + l);
    --q;
    for (int j = l; j < q; ++j) {  // R(j + 1, j) is the sub-diagonal left by the removal
      const double h = std::hypot(R(j, j), R(j + 1, j));
      if (h == 0) continue;
      const double c = R(j, j) / h, s = R(j + 1, j) / h;
      for (int k = j; k < q; ++k) {
        const double a = R(j, k), b = R(j + 1, k);
        R(j, k) = c * a + s * b;
        R(j + 1, k) = s * a - c * b;
      }
      for (int k = 0; k < n; ++k) {
        const double a = J(k, j), b = J(k, j + 1);
        J(k, j) = c * a + s * b;
        J(k, j + 1) = s * a - c * b;
      }
    }
    R.row(q).setZero();
  }
};

}  // namespace

QpResult solve_qp(const MatX& G, const VecX& a, const MatX& Ce, const VecX& be, const MatX& Ci, const VecX& bi,
                  const QpParams& params, const std::vector<int>& warm_start) {
  QpResult res;
  const int n = int(G.rows()), me = int(Ce.cols()), mi = int(Ci.cols());
  std::string err;
  if (!params.validate(&err) || G.cols() != n || a.size() != n || (me && Ce.rows() != n) || be.size() != me ||
      (mi && Ci.rows() != n) || bi.size() != mi || !G.allFinite() || !a.allFinite())
    return res;
  Eigen::LLT<MatX> llt(G);
  if (llt.info() != Eigen::Success) {
    res.status = QpStatus::kNotPositiveDefinite;
    return res;
  }
  ActiveSet act;
  act.J = llt.matrixU().solve(MatX::Identity(n, n));  // L^-T
  act.R = MatX::Zero(n, n);
  VecX x = -llt.solve(a);
  const double eps = 1e-14 * (1 + G.norm());

  // adds constraint (normal nrm, rhs b); equality or inequality; false if infeasible
  auto add_constraint = [&](VecX nrm, double b, int id, bool equality) -> bool {
    if (equality && nrm.dot(x) - b > 0) {  // approach an equality from its violated side
      nrm = -nrm;
      b = -b;
    }
    double u_new = 0;
    for (int guard = 0; guard < 4 * n + 4 * (me + mi) + 10; ++guard) {
      const VecX d = act.J.transpose() * nrm;
      const VecX z = act.J.rightCols(n - act.q) * d.tail(n - act.q);
      const VecX r = act.R.topLeftCorner(act.q, act.q).triangularView<Eigen::Upper>().solve(d.head(act.q));
      // dual step: the first active inequality whose multiplier would reach zero
      double t1 = kInf;
      int l = -1;
      for (int j = 0; j < act.q; ++j)
        if (act.index[size_t(j)] >= 0 && r[j] > eps && act.u[size_t(j)] / r[j] < t1) {
          t1 = act.u[size_t(j)] / r[j];
          l = j;
        }
      const double zn = z.dot(nrm), s = nrm.dot(x) - b;
      const double t2 = zn > eps * (1 + nrm.norm()) ? -s / zn : kInf;
      const double t = std::min(t1, t2);
      if (t == kInf) return false;  // no primal and no dual step: infeasible
      for (int j = 0; j < act.q; ++j) act.u[size_t(j)] -= t * r[j];
      u_new += t;
      if (t2 == kInf) {  // dual step only
        act.drop(l);
        continue;
      }
      x += t * z;
      if (t == t2) {  // full step: the constraint becomes active
        return act.add(d, id, u_new, eps, nrm, b);
      }
      act.drop(l);  // partial step: constraint l leaves the active set
    }
    return false;
  };

  std::vector<double> eq_sign(size_t(me), 1.0);
  for (int k = 0; k < me; ++k) {
    const bool flip = Ce.col(k).dot(x) - be[k] > 0;
    eq_sign[size_t(k)] = flip ? -1.0 : 1.0;
    if (!add_constraint(Ce.col(k), be[k], -1 - k, true)) {
      res.status = QpStatus::kInfeasible;
      return res;
    }
    ++res.iterations;
  }
  std::vector<bool> is_active(size_t(mi), false);
  if (!warm_start.empty()) {
    // factor the guessed constraints in, then put x and u on their manifold:
    // u = (R^T R)^-1 (b - N^T x_unc), x = x_unc + J_1 R u (G^-1 = J J^T, J^T N = [R; 0])
    const VecX x_unc = -llt.solve(a);
    for (int i : warm_start) {
      if (i < 0 || i >= mi || is_active[size_t(i)]) continue;
      if (act.add(act.J.transpose() * Ci.col(i), i, 0, eps, Ci.col(i), bi[i])) is_active[size_t(i)] = true;
      ++res.iterations;  // an add costs like one iteration
    }
    for (;;) {
      VecX rhs(act.q);
      for (int j = 0; j < act.q; ++j) rhs[j] = act.b[size_t(j)] - act.N[size_t(j)].dot(x_unc);
      const auto Rq = act.R.topLeftCorner(act.q, act.q).triangularView<Eigen::Upper>();
      const VecX w = Rq.transpose().solve(rhs);
      const VecX u = Rq.solve(w);
      x = x_unc + act.J.leftCols(act.q) * w;  // J_1 R u = J_1 w
      int worst = -1;
      for (int j = 0; j < act.q; ++j) {
        act.u[size_t(j)] = u[j];
        if (act.index[size_t(j)] >= 0 && u[j] < 0 && (worst < 0 || u[j] < u[worst])) worst = j;
      }
      if (worst < 0) break;
      is_active[size_t(act.index[size_t(worst)])] = false;
      act.drop(worst);
      ++res.iterations;
    }
  }
  for (;;) {
    if (res.iterations >= params.max_iterations) {
      res.status = QpStatus::kMaxIterations;
      break;
    }
    // the most violated inequality
    int p = -1;
    double worst = 0;
    for (int i = 0; i < mi; ++i) {
      if (is_active[size_t(i)]) continue;
      const double s = Ci.col(i).dot(x) - bi[i];
      if (s < -params.feasibility_tol * (1 + std::abs(bi[i])) && s < worst) {
        worst = s;
        p = i;
      }
    }
    if (p < 0) {
      res.status = QpStatus::kOptimal;
      break;
    }
    ++res.iterations;
    if (!add_constraint(Ci.col(p), bi[p], p, false)) {
      res.status = QpStatus::kInfeasible;
      break;
    }
    std::fill(is_active.begin(), is_active.end(), false);
    for (int id : act.index)
      if (id >= 0) is_active[size_t(id)] = true;
  }
  res.x = x;
  res.objective = 0.5 * x.dot(G * x) + a.dot(x);
  res.lambda_eq = VecX::Zero(me);
  res.lambda_in = VecX::Zero(mi);
  for (int j = 0; j < act.q; ++j) {
    const int id = act.index[size_t(j)];
    if (id >= 0) {
      res.lambda_in[id] = act.u[size_t(j)];
      res.active.push_back(id);
    } else {
      res.lambda_eq[-1 - id] = act.u[size_t(j)] * eq_sign[size_t(-1 - id)];
    }
  }
  return res;
}

}  // namespace psp::physics
