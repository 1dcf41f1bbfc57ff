// The QP solver: KKT conditions on random problems, small known problems, failure statuses, and
// R quadprog (the same algorithm, Fortran qpgen2_) as an oracle when r-cran-quadprog is installed.
#include "physics/qp.h"

#include <dlfcn.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "body/body_tables.h"
#include "physics/optimizer.h"

namespace psp::physics {
namespace {

struct Problem {
  MatX G, Ce, Ci;
  VecX a, be, bi;
};

// random strictly convex problem with a feasible point x0 (so it is feasible by construction)
Problem random_problem(std::mt19937& rng, int n, int me, int mi) {
  std::normal_distribution<double> g(0, 1);
  Problem p;
  MatX M = MatX::NullaryExpr(n, n, [&] { return g(rng); });
  p.G = M * M.transpose() + 0.1 * MatX::Identity(n, n);
  p.a = VecX::NullaryExpr(n, [&] { return g(rng); });
  const VecX x0 = VecX::NullaryExpr(n, [&] { return g(rng); });
  p.Ce = MatX::NullaryExpr(n, me, [&] { return g(rng); });
  p.be = p.Ce.transpose() * x0;
  p.Ci = MatX::NullaryExpr(n, mi, [&] { return g(rng); });
  p.bi = p.Ci.transpose() * x0 - VecX::NullaryExpr(mi, [&] { return std::abs(g(rng)); });
  return p;
}

void expect_kkt(const Problem& p, const QpResult& r, double tol) {
  ASSERT_EQ(r.status, QpStatus::kOptimal);
  // primal feasibility
  if (p.be.size()) EXPECT_LT((p.Ce.transpose() * r.x - p.be).cwiseAbs().maxCoeff(), tol);
  if (p.bi.size()) EXPECT_GT((p.Ci.transpose() * r.x - p.bi).minCoeff(), -tol);
  // dual feasibility, complementarity, stationarity G x + a = Ce le + Ci li
  if (p.bi.size()) EXPECT_GT(r.lambda_in.minCoeff(), -tol);
  for (int i = 0; i < p.bi.size(); ++i)
    EXPECT_LT(std::abs(r.lambda_in[i] * (p.Ci.col(i).dot(r.x) - p.bi[i])), tol) << i;
  VecX grad = p.G * r.x + p.a;
  if (p.be.size()) grad -= p.Ce * r.lambda_eq;
  if (p.bi.size()) grad -= p.Ci * r.lambda_in;
  EXPECT_LT(grad.cwiseAbs().maxCoeff(), tol);
}

TEST(Qp, UnconstrainedAndOneConstraint) {
  MatX G = MatX::Identity(2, 2);
  VecX a(2);
  a << -1, -1;  // minimum at (1, 1)
  QpResult r = solve_qp(G, a, MatX(2, 0), VecX(0), MatX(2, 0), VecX(0));
  ASSERT_EQ(r.status, QpStatus::kOptimal);
  EXPECT_LT((r.x - VecX::Ones(2)).norm(), 1e-12);
  // x0 + x1 <= 1  ->  -x0 - x1 >= -1: the solution is (0.5, 0.5) with multiplier 0.5
  MatX Ci(2, 1);
  Ci << -1, -1;
  VecX bi(1);
  bi << -1;
  r = solve_qp(G, a, MatX(2, 0), VecX(0), Ci, bi);
  ASSERT_EQ(r.status, QpStatus::kOptimal);
  EXPECT_LT((r.x - VecX::Constant(2, 0.5)).norm(), 1e-12);
  EXPECT_NEAR(r.lambda_in[0], 0.5, 1e-12);
  EXPECT_EQ(r.active, std::vector<int>{0});
}

TEST(Qp, RandomProblemsSatisfyKkt) {
  std::mt19937 rng(71);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 2 + trial % 30, me = trial % 3 == 0 ? 0 : std::min(n - 1, 1 + trial % 4),
              mi = 1 + trial % 40;
    const Problem p = random_problem(rng, n, me, mi);
    const QpResult r = solve_qp(p.G, p.a, p.Ce, p.be, p.Ci, p.bi);
    expect_kkt(p, r, 1e-8);
  }
}

TEST(Qp, WarmStartGivesTheSameSolutionInFewerIterations) {
  std::mt19937 rng(73);
  int cold_it = 0, warm_it = 0;
  for (int trial = 0; trial < 50; ++trial) {
    Problem p = random_problem(rng, 20 + trial % 20, trial % 2, 30 + trial % 20);
    const QpResult cold = solve_qp(p.G, p.a, p.Ce, p.be, p.Ci, p.bi);
    ASSERT_EQ(cold.status, QpStatus::kOptimal);
    // the next "frame": a slightly changed problem, warm-started from this active set
    std::normal_distribution<double> g(0, 1e-3);
    for (int i = 0; i < p.a.size(); ++i) p.a[i] += g(rng);
    const QpResult warm = solve_qp(p.G, p.a, p.Ce, p.be, p.Ci, p.bi, {}, cold.active);
    const QpResult ref = solve_qp(p.G, p.a, p.Ce, p.be, p.Ci, p.bi);
    expect_kkt(p, warm, 1e-8);
    EXPECT_LT((warm.x - ref.x).cwiseAbs().maxCoeff(), 1e-8);
    cold_it += ref.iterations;
    warm_it += warm.iterations;
    // a wrong guess still gives the right answer
    std::vector<int> junk;
    for (int i = 0; i < p.bi.size(); i += 2) junk.push_back(i);
    const QpResult bad = solve_qp(p.G, p.a, p.Ce, p.be, p.Ci, p.bi, {}, junk);
    EXPECT_LT((bad.x - ref.x).cwiseAbs().maxCoeff(), 1e-8);
  }
  // adds and drops of the warm start count as iterations too
  EXPECT_LT(warm_it, cold_it) << "warm " << warm_it << " cold " << cold_it;
  std::printf("[ qp ] 50 perturbed problems: %d iterations cold, %d warm-started\n", cold_it,
              warm_it);
}

TEST(Qp, ReportsInfeasibleAndNotPositiveDefinite) {
  MatX G = MatX::Identity(1, 1);
  VecX a = VecX::Zero(1);
  MatX Ci(1, 2);
  Ci << 1, -1;  // x >= 1 and -x >= 0
  VecX bi(2);
  bi << 1, 0;
  EXPECT_EQ(solve_qp(G, a, MatX(1, 0), VecX(0), Ci, bi).status, QpStatus::kInfeasible);
  MatX bad = -MatX::Identity(1, 1);
  EXPECT_EQ(solve_qp(bad, a, MatX(1, 0), VecX(0), Ci, bi).status, QpStatus::kNotPositiveDefinite);
  EXPECT_EQ(solve_qp(G, VecX::Zero(3), MatX(1, 0), VecX(0), Ci, bi).status, QpStatus::kBadInput);
}

// R quadprog's Fortran entry point (deps_eval section 3)
using Qpgen2 = void (*)(double*, double*, int*, int*, double*, double*, double*, double*, double*,
                        int*, int*, int*, int*, int*, int*, double*, int*);

TEST(Qp, AgreesWithRQuadprog) {
  void* lib = dlopen("/usr/lib/R/site-library/quadprog/libs/quadprog.so", RTLD_NOW);
  if (!lib)
    GTEST_SKIP() << "r-cran-quadprog not installed: oracle test skipped (" << dlerror() << ")";
  auto qpgen2 = reinterpret_cast<Qpgen2>(dlsym(lib, "qpgen2_"));
  ASSERT_NE(qpgen2, nullptr);
  std::mt19937 rng(72);
  double worst = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const int n = 3 + trial % 40, me = trial % 2 ? 2 : 0, mi = 5 + trial % 60;
    const Problem p = random_problem(rng, n, me, mi);
    const QpResult r = solve_qp(p.G, p.a, p.Ce, p.be, p.Ci, p.bi);
    ASSERT_EQ(r.status, QpStatus::kOptimal);
    // quadprog: min 1/2 x'Dx - d'x, A'x >= b0 with the first meq rows equalities
    MatX D = p.G;
    VecX d = -p.a;
    MatX A(n, me + mi);
    A << p.Ce, p.Ci;
    VecX b0(me + mi);
    b0 << p.be, p.bi;
    int nn = n, q = me + mi, meq = me, ierr = 0, nact = 0, r_ = std::min(n, q);
    VecX sol(n), lagr(q);
    double crval = 0;
    Eigen::VectorXi iact(q), iter(2);
    VecX work(2 * n + r_ * (r_ + 5) / 2 + 2 * q + 1);
    qpgen2(D.data(), d.data(), &nn, &nn, sol.data(), lagr.data(), &crval, A.data(), b0.data(), &nn,
           &q, &meq, iact.data(), &nact, iter.data(), work.data(), &ierr);
    ASSERT_EQ(ierr, 0);
    worst = std::max(worst, (sol - r.x).cwiseAbs().maxCoeff());
    EXPECT_LT((sol - r.x).cwiseAbs().maxCoeff(), 1e-8) << trial;
    EXPECT_NEAR(crval, r.objective, 1e-8 * (1 + std::abs(crval)));
  }
  std::printf(
      "[ oracle ] 100 random QPs (n 3-42, up to 64 inequalities): max |x - x_quadprog| = %.2e\n",
      worst);
  // PIP-like problems: the optimizer's own QPs while standing on both feet and pushed sideways
  const body::BodyTables& t = body::embedded_tables();
  const PhysicsModel model(t.template_body.shape, t.template_segments);
  OptimizerState st(model);
  st.keep_qp = true;
  std::array<Mat3, body::kNumJoints> rest;
  rest.fill(Mat3::Identity());
  optimizer_reset(model, st, rest.data(), Vec3::Zero());
  std::array<Vec3, body::kNumJoints> v;
  double worst_pip = 0;
  for (int f = 0; f < 30; ++f) {
    v.fill(Vec3(0.3 * std::sin(f * 0.2), 0, 0.2));
    FrameInput in;
    in.R_local_ref = rest.data();
    in.v_ref = &v;
    in.contact[0] = in.contact[1] = f % 10 < 8 ? 1.0 : 0.3;
    FrameOutput out;
    optimizer_step(model, {}, st, in, out);
    const int n = int(st.last_G.rows()), q = int(st.last_C.cols());
    MatX D = st.last_G, A = st.last_C;
    VecX d = -st.last_a, b0 = st.last_c, sol(n), lagr(q),
         work(2 * n + std::min(n, q) * (std::min(n, q) + 5) / 2 + 2 * q + 1);
    int nn = n, qq = q, meq = 0, ierr = 0, nact = 0;
    double crval = 0;
    Eigen::VectorXi iact(q), iter(2);
    qpgen2(D.data(), d.data(), &nn, &nn, sol.data(), lagr.data(), &crval, A.data(), b0.data(), &nn,
           &qq, &meq, iact.data(), &nact, iter.data(), work.data(), &ierr);
    ASSERT_EQ(ierr, 0);
    worst_pip = std::max(worst_pip,
                         (sol - st.last_x).cwiseAbs().maxCoeff() / (1 + sol.cwiseAbs().maxCoeff()));
  }
  EXPECT_LT(worst_pip, 1e-8);
  std::printf(
      "[ oracle ] 30 optimizer QPs (n 75-99, 12-44 inequalities): max relative |x - x_quadprog| = "
      "%.2e\n",
      worst_pip);
  dlclose(lib);
}

}  // namespace
}  // namespace psp::physics
