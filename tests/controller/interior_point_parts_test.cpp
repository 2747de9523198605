// The interior-point solver's parts on their own (interior_point_parts.hpp):
// generation gives the residuals of a known iterate and adds exactly the
// rear-end instants a plan breaks, the Newton step solves the KKT system (against
// a dense solve with Eigen), the step length keeps every slack and multiplier
// positive by the fraction to the boundary, and a reused workspace gives
// bitwise the plan of a fresh one.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "../../controller/src/interior_point_parts.hpp"
#include "fixtures.hpp"
#include "intman/constraints.hpp"
#include "intman/trajectory_problem.hpp"

namespace intman {
namespace {

using testing::BehindAWaitingLeader;

ipm::Workspace& ReadyWorkspace(const TrajectoryProblem& p, ipm::Workspace& ws) {
  EXPECT_EQ(ws.Setup(p, ProblemRows(p)), ipm::SetupOutcome::kReady);
  return ws;
}

TEST(InteriorPointParts, EvaluateRowsGivesTheResidualsOfAKnownIterate) {
  const TrajectoryProblem p = BehindAWaitingLeader(1.0, 20.0);
  ipm::Workspace ws;
  ReadyWorkspace(p, ws);
  ASSERT_FALSE(ws.dims.cut);
  const size_t N = ws.dims.steps, m = ws.rows.size();
  ASSERT_GT(m, 0u);
  // A known plan: brake, then accelerate, inside (3).
  std::vector<double> u(N);
  for (size_t k = 0; k < N; ++k) u[k] = k < 3 ? -0.4 : 0.2;
  std::copy(u.begin(), u.end(), ws.it.u.begin());
  ws.Simulate();
  ws.EvaluateRows();
  const Trajectory plan = Trajectory::FromControls(p.node_times, p.start, u);
  for (size_t k = 0; k <= N; ++k) {
    EXPECT_NEAR(ws.it.x[k], plan.At(p.node_times[k]).x, 1e-12);
    EXPECT_NEAR(ws.it.v[k], plan.At(p.node_times[k]).v, 1e-12);
  }
  size_t checked = 0;
  for (size_t r = 0; r < m; ++r) {
    const double s = ws.rows.s[r];
    const auto k = static_cast<size_t>(ws.rows.step[r]);
    if (ws.rows.av[r] != s || ws.rows.au[r] != s * s / 2) continue;  // x(t) + β v(t)^2 / 2 forms
    const RobotState at = plan.At(p.node_times[k] + s);
    const double value = at.x + 0.5 * ws.rows.beta[r] * at.v * at.v - ws.rows.ub[r];
    EXPECT_NEAR(ws.g[r], value, 1e-9) << "row " << r;
    EXPECT_NEAR(ws.gv[r], s + ws.rows.beta[r] * at.v, 1e-12);
    ++checked;
  }
  EXPECT_GT(checked, 0u);
  // Residuals: with every slack at 0.5, rp is the largest |g + 0.5| or a bound's.
  std::fill(ws.it.t.begin(), ws.it.t.end(), 0.5);
  const ipm::Residuals res = ws.ComputeResiduals();
  double rp = 0.0, gap = 0.0;
  for (size_t r = 0; r < m; ++r) {
    rp = std::max(rp, std::abs(ws.g[r] + 0.5));
    gap += ws.it.lam[r] * 0.5;
  }
  for (const ipm::BoundPair* b : {&ws.ub, &ws.vb}) {
    const double* z = b == &ws.ub ? ws.it.u.data() : ws.it.v.data();
    for (size_t k = b->first; k < b->last; ++k) {
      rp = std::max(
          {rp, std::abs(z[k] - b->hi[k] + b->th[k]), std::abs(b->lo[k] - z[k] + b->tl[k])});
      gap += b->lh[k] * b->th[k] + b->ll[k] * b->tl[k];
    }
  }
  EXPECT_DOUBLE_EQ(res.rp, rp);
  EXPECT_NEAR(res.gap, gap, 1e-12 * gap);
  // f = -J without its constant terms in x_0: -J = f + x_0 (1 + c T).
  const double c = p.tie_break_weight / p.horizon_s();
  EXPECT_NEAR(res.f + p.start.x * (1 + c * p.horizon_s()), -PlanObjective(p, plan), 1e-9);
}

TEST(InteriorPointParts, GenerateAddsTheRearEndInstantsThePlanBreaks) {
  const TrajectoryProblem p = BehindAWaitingLeader(1.0, 20.0);
  ipm::Workspace ws;
  ReadyWorkspace(p, ws);
  ASSERT_FALSE(ws.pending.empty());
  // Braking to rest at once breaks no instant: nothing joins.
  std::fill(ws.it.u.begin(), ws.it.u.end(), 0.0);
  ws.it.u[0] = -p.start.v / 1.0;
  ws.Simulate();
  EXPECT_FALSE(ws.Generate());
  // Coasting at the start speed runs into the waiting leader between nodes.
  const size_t m0 = ws.rows.size();
  std::fill(ws.it.u.begin(), ws.it.u.end(), 0.0);
  ws.Simulate();
  size_t broken = 0;
  for (const ipm::PendingInstant& q : ws.pending) {
    const auto k = static_cast<size_t>(q.step);
    const double xt = ws.it.x[k] + q.s * ws.it.v[k], vt = ws.it.v[k];
    broken += !q.x_joined && xt - q.x_ub > ipm::kGenerationThreshold;
    broken +=
        !q.stop_joined && xt + 0.5 * ws.beta * vt * vt - q.stop_ub > ipm::kGenerationThreshold;
  }
  ASSERT_GT(broken, 0u);
  EXPECT_TRUE(ws.Generate());
  ASSERT_EQ(ws.rows.size(), m0 + broken);
  ASSERT_EQ(ws.it.t.size(), ws.rows.size());
  ASSERT_EQ(ws.g.size(), ws.rows.size());
  // Still sorted by step, every slack and multiplier off its boundary.
  for (size_t k = 0; k <= ws.dims.steps; ++k)
    for (int r = ws.begin[k]; r < ws.begin[k + 1]; ++r)
      EXPECT_EQ(ws.rows.step[static_cast<size_t>(r)], static_cast<int>(k));
  EXPECT_EQ(ws.begin[ws.dims.steps + 1], static_cast<int>(ws.rows.size()));
  for (size_t r = 0; r < ws.rows.size(); ++r) {
    EXPECT_GE(ws.it.t[r], ipm::kFreshSlack);
    EXPECT_GE(ws.it.lam[r], ipm::kFreshMultiplier);
  }
  // The same plan again: every broken instant is among the rows already.
  EXPECT_FALSE(ws.Generate());
  EXPECT_EQ(ws.rows.size(), m0 + broken);
}

// The Newton system of the iteration, written out densely: the quadratic model
// Σ_k ½ z_k' W_k z_k + g_k' z_k of each step's variables z_k = (dx_k, dv_k, du_k),
// with W_k and g_k formed here from the rows, bounds and objective, subject to
// the dynamics (2) and dx_0 = dv_0 = 0, as one KKT matrix solved by Eigen.
struct DenseKkt {
  Eigen::MatrixXd K;
  Eigen::VectorXd rhs;
};

DenseKkt BuildDenseKkt(const ipm::Workspace& ws) {
  const size_t N = ws.dims.steps, n = 3 * N;
  auto index = [N](size_t k, int var) -> long {  // var 0 x, 1 v, 2 u; -1 when fixed or absent
    if (var == 2) return k < N ? static_cast<long>(k) : -1;
    if (k == 0) return -1;
    return static_cast<long>(N * static_cast<size_t>(var + 1) + k - 1);
  };
  DenseKkt d{Eigen::MatrixXd::Zero(static_cast<long>(n + 2 * N), static_cast<long>(n + 2 * N)),
             Eigen::VectorXd::Zero(static_cast<long>(n + 2 * N))};
  for (size_t k = 0; k <= N; ++k) {
    Eigen::Matrix3d W = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g(ws.fx[k], ws.fv[k], ws.fu[k]);
    const double u = ws.it.u[k], v = ws.it.v[k];
    if (k < N) {
      const ipm::BoundPair& b = ws.ub;
      W(2, 2) += b.lh[k] / b.th[k] + b.ll[k] / b.tl[k] + ipm::kPivotRegularization;
      g(2) +=
          b.lh[k] * (u - b.hi[k] + b.th[k]) / b.th[k] - b.ll[k] * (b.lo[k] - u + b.tl[k]) / b.tl[k];
    }
    if (k > 0) {
      const ipm::BoundPair& b = ws.vb;
      W(1, 1) += b.lh[k] / b.th[k] + b.ll[k] / b.tl[k];
      g(1) +=
          b.lh[k] * (v - b.hi[k] + b.th[k]) / b.th[k] - b.ll[k] * (b.lo[k] - v + b.tl[k]) / b.tl[k];
    }
    for (size_t r = 0; r < ws.rows.size(); ++r) {
      if (static_cast<size_t>(ws.rows.step[r]) != k) continue;
      const double s = ws.rows.s[r], beta = ws.rows.beta[r], w = v + s * u;
      const Eigen::Vector3d grad(ws.rows.ax[r], ws.rows.av[r] + beta * w,
                                 ws.rows.au[r] + beta * w * s);
      const double lam = ws.it.lam[r], t = ws.it.t[r];
      W += lam / t * grad * grad.transpose();
      Eigen::Matrix3d hess = Eigen::Matrix3d::Zero();
      hess(1, 1) = 1, hess(1, 2) = hess(2, 1) = s, hess(2, 2) = s * s;
      W += lam * beta * hess;
      g += lam * (ws.g[r] + t) / t * grad;
    }
    for (int a = 0; a < 3; ++a) {
      const long ia = index(k, a);
      if (ia < 0) continue;
      d.rhs(ia) -= g(a);
      for (int b = 0; b < 3; ++b)
        if (const long ib = index(k, b); ib >= 0) d.K(ia, ib) += W(a, b);
    }
  }
  for (size_t k = 0; k < N; ++k) {  // z_{k+1} = A z_k + B du_k
    const double h = ws.st[k].h;
    const long row_x = static_cast<long>(n + 2 * k), row_v = row_x + 1;
    auto put = [&](long row, long col, double value) {
      if (col < 0) return;
      d.K(row, col) += value;
      d.K(col, row) += value;
    };
    put(row_x, index(k + 1, 0), 1.0);
    put(row_x, index(k, 0), -1.0);
    put(row_x, index(k, 1), -h);
    put(row_x, index(k, 2), -h * h / 2);
    put(row_v, index(k + 1, 1), 1.0);
    put(row_v, index(k, 1), -1.0);
    put(row_v, index(k, 2), -h);
  }
  return d;
}

TEST(InteriorPointParts, NewtonStepSolvesTheKktSystem) {
  for (double h : {1.0, 0.5}) {
    const TrajectoryProblem p = BehindAWaitingLeader(h, 20.0);
    ipm::Workspace ws;
    ReadyWorkspace(p, ws);
    const size_t N = ws.dims.steps;
    ws.PredictorRhs();
    ws.Newton(true);
    const DenseKkt kkt = BuildDenseKkt(ws);
    const Eigen::VectorXd z = kkt.K.fullPivLu().solve(kkt.rhs);
    double scale = 0.0;
    for (size_t k = 0; k < N; ++k) scale = std::max(scale, std::abs(z(static_cast<long>(k))));
    ASSERT_GT(scale, 0.0);
    for (size_t k = 0; k < N; ++k) {
      EXPECT_NEAR(ws.du[k], z(static_cast<long>(k)), 1e-7 * scale) << "h = " << h << ", k = " << k;
      EXPECT_NEAR(ws.dx[k + 1], z(static_cast<long>(N + k)), 1e-7 * scale * p.horizon_s());
      EXPECT_NEAR(ws.dv[k + 1], z(static_cast<long>(2 * N + k)), 1e-7 * scale);
    }
    // The rows' changes are those of the step: dg = ∇g dz, dq = β dw^2 / 2.
    for (size_t r = 0; r < ws.rows.size(); ++r) {
      const auto k = static_cast<size_t>(ws.rows.step[r]);
      const double dw = ws.dv[k] + ws.rows.s[r] * ws.du[k];
      EXPECT_DOUBLE_EQ(ws.dq[r], 0.5 * ws.rows.beta[r] * dw * dw);
      EXPECT_NEAR(ws.dg[r], ws.rows.ax[r] * ws.dx[k] + ws.gv[r] * ws.dv[k] + ws.gu[r] * ws.du[k],
                  1e-12 * (1 + std::abs(ws.dg[r])));
    }
  }
}

TEST(InteriorPointParts, StepLengthKeepsSlacksAndMultipliersPositiveByTheFractionToTheBoundary) {
  const TrajectoryProblem p = BehindAWaitingLeader(0.5, 20.0);
  ipm::Workspace ws;
  ReadyWorkspace(p, ws);
  for (int iteration = 0; iteration < 5; ++iteration) {
    ws.PredictorRhs();
    ws.Newton(true);
    const double a = ws.StepLength<false>();
    ASSERT_GT(a, 0.0);
    ASSERT_LE(a, 1.0);
    // At the full step a every slack and multiplier is >= 0, and when a < 1 one of them is 0.
    double least = 1.0;
    for (size_t r = 0; r < ws.rows.size(); ++r) {
      const double t = ws.it.t[r] + a * ws.dt[r] - a * a * ws.dq[r];
      const double lam = ws.it.lam[r] + a * ws.dlam[r];
      least = std::min({least, t / ws.it.t[r], lam / ws.it.lam[r]});
    }
    for (const ipm::BoundPair* b : {&ws.ub, &ws.vb})
      for (size_t k = b->first; k < b->last; ++k)
        least = std::min(
            {least, (b->th[k] + a * b->dth[k]) / b->th[k], (b->tl[k] + a * b->dtl[k]) / b->tl[k],
             (b->lh[k] + a * b->dlh[k]) / b->lh[k], (b->ll[k] + a * b->dll[k]) / b->ll[k]});
    EXPECT_GE(least, -1e-9);
    if (a < 1.0) EXPECT_LE(least, 1e-9);
    // The fraction to the boundary: each keeps at least 1 - kStepToBoundary of itself,
    // and every row's residual g + t shrinks by the factor 1 - alpha.
    const double alpha = std::min(1.0, ipm::kStepToBoundary * a);
    const std::vector<double> t0 = ws.it.t, lam0 = ws.it.lam, g0 = ws.g;
    ws.TakeStep(alpha);
    const double keep = (1 - ipm::kStepToBoundary) * (1 - 1e-9);
    for (size_t r = 0; r < ws.rows.size(); ++r) {
      EXPECT_GE(ws.it.t[r], keep * t0[r]) << "row " << r;
      EXPECT_GE(ws.it.lam[r], keep * lam0[r]) << "row " << r;
      EXPECT_NEAR(ws.g[r] + ws.it.t[r], (1 - alpha) * (g0[r] + t0[r]),
                  1e-9 * (1 + std::abs(g0[r]) + t0[r]));
    }
  }
}

TEST(InteriorPointParts, AReusedWorkspaceGivesBitwiseThePlanOfAFreshOne) {
  const TrajectoryProblem large = BehindAWaitingLeader(0.1, 72.0);
  const TrajectoryProblem small = BehindAWaitingLeader(1.0, 40.0);
  auto fresh = [](const TrajectoryProblem& p) {
    ipm::Workspace ws;
    const SolveResult r = ipm::SolveCore(p, ProblemRows(p), SolverOptions{}, ws);
    EXPECT_TRUE(r.ok()) << r.message;
    return std::make_pair(ws.controls, r.iterations);
  };
  const auto want_large = fresh(large), want_small = fresh(small);
  ipm::Workspace ws;
  for (const TrajectoryProblem* p : {&small, &large, &small, &large}) {
    const SolveResult r = ipm::SolveCore(*p, ProblemRows(*p), SolverOptions{}, ws);
    ASSERT_TRUE(r.ok()) << r.message;
    const auto& want = p == &large ? want_large : want_small;
    ASSERT_EQ(ws.controls.size(), want.first.size());
    EXPECT_EQ(
        std::memcmp(ws.controls.data(), want.first.data(), want.first.size() * sizeof(double)), 0);
    EXPECT_EQ(r.iterations, want.second);
  }
}

}  // namespace
}  // namespace intman
