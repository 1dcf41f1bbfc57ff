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
  VecX x;                    // solution
  double objective = 0;      // 1/2 x^T G x + a^T x
  VecX lambda_eq, lambda_in; // Lagrange multipliers (>= 0 for the inequalities)
  std::vector<int> active;   // active inequality indices at the solution
  int iterations = 0;
};

/// Solves the QP. Never throws on numerical trouble: the status says what happened.
/// `warm_start`: inequality indices expected to be active (e.g. the previous frame's): they are
/// made active first, those with negative multipliers dropped, then the method goes on as usual,
/// so a wrong guess costs iterations, never correctness.
QpResult solve_qp(const MatX& G, const VecX& a, const MatX& C_eq, const VecX& b_eq, const MatX& C_in,
                  const VecX& b_in, const QpParams& params = {}, const std::vector<int>& warm_start = {});

}  // namespace psp::physics
