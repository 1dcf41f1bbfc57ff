// A dense convex QP solver: Goldfarb-Idnani's dual active-set method (Goldfarb & Idnani 1983,
// "A numerically stable dual method for solving strictly convex quadratic programs"), the
// algorithm of R's quadprog that PIP uses (deps_eval section 3).
//
//   minimise   1/2 x^T G x + a^T x
//   subject to C_eq^T x  = b_eq      (columns of C_eq are constraint normals)
//              C_in^T x >= b_in
//
// G must be symmetric positive definite. A workspace struct holds every buffer, sized once.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <string>
#include <vector>

namespace psp::physics {

using MatX = Eigen::MatrixXd;
using VecX = Eigen::VectorXd;

struct QpParams {
  double feasibility_tol = 1e-10;  // a constraint counts as violated below -tol (relative)
  int max_iterations = 1000;
  bool validate(std::string* error) const;
};

enum class QpStatus { kOptimal, kInfeasible, kNotPositiveDefinite, kMaxIterations, kBadInput };
const char* qp_status_name(QpStatus s);

struct QpResult {
  QpStatus status = QpStatus::kBadInput;
  VecX x;                     // solution
  double objective = 0;       // 1/2 x^T G x + a^T x
  VecX lambda_eq, lambda_in;  // Lagrange multipliers (>= 0 for the inequalities)
  std::vector<int> active;    // active inequality indices at the solution
  int iterations = 0;
};

/// Every buffer solve_qp needs, sized once for at most n_max variables, me_max equalities and
/// mi_max inequalities (the per-frame path then allocates nothing; GEMM blocking stays on the stack
/// below EIGEN_STACK_ALLOCATION_LIMIT, which the build raises).
struct QpWorkspace {
  QpWorkspace(int n_max, int me_max, int mi_max);
  int n_max = 0, me_max = 0, mi_max = 0;
  MatX L, J, R, N;  // n_max x n_max: Cholesky factor, J = Q^T L^-T, R, active normals
  VecX x, x_unc, d, z, r, w, nrm;  // n_max
  std::vector<int> index;          // active constraints: equality k -> -1 - k, inequality i -> i
  std::vector<double> u, b, eq_sign;
  std::vector<char> is_active;
  std::vector<int> active;  // active inequality indices at the solution
  int q = 0, iterations = 0;
  double objective = 0;
};

using RefM = Eigen::Ref<const MatX>;
using RefV = Eigen::Ref<const VecX>;

/// The allocation-free solve: the solution in ws.x.head(n), the active inequalities in ws.active,
/// their multipliers in ws.u (by ws.index); problems larger than the workspace are kBadInput.
/// `warm_start`: inequality indices expected to be active (e.g. the previous frame's): they are
/// made active first, those with negative multipliers dropped, then the method goes on as usual,
/// so a wrong guess costs iterations, never correctness.
QpStatus solve_qp(QpWorkspace& ws, const RefM& G, const RefV& a, const RefM& C_eq, const RefV& b_eq,
                  const RefM& C_in, const RefV& b_in, const QpParams& params = {},
                  const std::vector<int>& warm_start = {});

/// The same with a workspace of its own and the full result (allocates; for tests and tools).
/// Never throws on numerical trouble: the status says what happened.
QpResult solve_qp(const MatX& G, const VecX& a, const MatX& C_eq, const VecX& b_eq,
                  const MatX& C_in, const VecX& b_in, const QpParams& params = {},
                  const std::vector<int>& warm_start = {});

}  // namespace psp::physics
