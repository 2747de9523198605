// The real-time solver of problems (10) and (12): a primal-dual interior-point
// method (Mehrotra predictor-corrector) whose Newton systems are solved by a
// Riccati recursion over the plan steps, in O(N) (DESIGN §4).
//
// Variables: the states s_k = (x_k, v_k), k = 0..N (s_0 fixed), and the
// controls u_k, k = 0..N-1, tied by the exact dynamics (2)
//   s_{k+1} = A_k s_k + B_k u_k,  A_k = [1 h_k; 0 1],  B_k = [h_k^2/2; h_k].
// Every constraint of the problem is a row of one step k (constraints.hpp):
//   g(x_k, v_k, u_k) = ax x_k + av v_k + au u_k + beta (v_k + s u_k)^2 / 2 - ub <= 0
// with beta = 1/|umin| for the continuous stopping distance of (6) and (9), 0
// otherwise. Each row gets a slack t = -g >= 0 and a multiplier lambda >= 0. The
// objective -J (trajectory_problem.hpp) is linear, so the Newton matrix of each
// step is Σ (lambda/t) ∇g ∇g^T + lambda ∇²g: positive definite in u_k thanks to
// the two bounds (3) on u_k, which is what the recursion pivots on (a 1x1 pivot
// per step). The iterates keep the dynamics exactly (states are re-simulated from
// the controls), so only the rows carry residuals.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "intman/constraints.hpp"
#include "intman/stopping_distance.hpp"
#include "intman/trajectory_solver.hpp"

namespace intman {
namespace {

// Convergence: rows met to kPrimalTol [m or m/s], the complementarity gap Σ λ t
// (a bound on the objective's distance to the optimum of a convex problem) and
// the reduced gradient of the Lagrangian below kGapTol and kDualTol.
constexpr double kPrimalTol = 1e-10;
constexpr double kGapTol = 1e-9;
constexpr double kDualTol = 1e-9;
constexpr double kStepToBoundary = 0.995;
// A pivot regularization far below any barrier curvature that matters; it only
// keeps the recursion defined when neither bound of u_k is near.
constexpr double kPivotRegularization = 1e-13;
// Narrowest box kept for a bound pair (a terminal speed bound of zero).
constexpr double kMinBoxWidth = 1e-10;

// Rows in structure-of-arrays form, grouped by step (CSR: begin[k]..begin[k+1]).
struct Rows {
  std::vector<double> ax, av, au, s, beta, ub;
  std::vector<int> step;
  void Add(int k, double ax_, double av_, double au_, double s_, double beta_, double ub_) {
    step.push_back(k);
    ax.push_back(ax_);
    av.push_back(av_);
    au.push_back(au_);
    s.push_back(s_);
    beta.push_back(beta_);
    ub.push_back(ub_);
  }
  size_t size() const { return step.size(); }
};

struct Stage {
  double h = 0.0;
  // Newton matrix of the step's variables (x, v, u), symmetric.
  double wxx, wxv, wxu, wvv, wvu, wuu;
  // Gradient of the step's variables in the linear recursion.
  double gx, gv, gu;
  // Riccati data kept for the second (corrector) solve.
  double re, sex, sev;
};

class InteriorPointSolver final : public TrajectorySolver {
 public:
  explicit InteriorPointSolver(SolverOptions options) : TrajectorySolver(options) {}
  std::string name() const override { return "ipm"; }

 protected:
  SolveResult DoSolve(const TrajectoryProblem& problem) const override;
};

// Builds the rows of the problem, tightened by its safety margin (as the Ipopt
// formulation of ipopt_tnlp.hpp does: the two solvers pose the same problem).
// Returns false when a row that no variable can change is violated.
bool BuildRows(const TrajectoryProblem& p, Rows& rows, std::vector<int>& begin) {
  const int n = p.num_steps();
  const double margin = p.safety_margin_m;
  const double umin = p.robot.umin_mps2, umax = p.robot.umax_mps2;
  const double vmax = p.robot.vmax_mps;
  const double beta = 1.0 / -umin;
  const double grid_h = p.grid_stopping_step_s;
  const std::vector<AffinePiece> pieces =
      grid_h > 0 ? GridStoppingPieces(vmax, grid_h, umin) : std::vector<AffinePiece>{};
  Rows all;
  // Bounds (3).
  for (int k = 0; k < n; ++k) {
    all.Add(k, 0, 0, 1, 0, 0, umax);
    all.Add(k, 0, 0, -1, 0, 0, -umin);
  }
  for (int k = 1; k <= n; ++k) {
    double upper = vmax;
    if (k == n && p.terminal_speed_max_mps)
      upper = std::clamp(*p.terminal_speed_max_mps - margin, 0.0, vmax);
    all.Add(k, 0, 1, 0, 0, 0, std::max(upper, kMinBoxWidth));
    all.Add(k, 0, -1, 0, 0, 0, 0.0);
  }
  // Rear-end safety (6), both inequalities, at every check instant.
  for (const RearEndPoint& q : RearEndPoints(p)) {
    const int k = q.point.step;
    const double s = q.point.offset_s;
    all.Add(k, 1, s, s * s / 2, s, 0, q.x_limit_m - margin);
    if (grid_h > 0 && q.point.at_node()) {
      for (const AffinePiece& piece : pieces)
        all.Add(k, 1, piece.slope, 0, 0, 0, q.stop_limit_m - piece.offset - margin);
    } else {
      all.Add(k, 1, s, s * s / 2, s, beta, q.stop_limit_m - margin);
    }
  }
  // (9) at the nodes k >= 1.
  if (p.stop_before_intersection)
    for (int k = 1; k <= n; ++k) {
      if (grid_h > 0) {
        for (const AffinePiece& piece : pieces) all.Add(k, 1, piece.slope, 0, 0, 0, -piece.offset - margin);
      } else {
        all.Add(k, 1, 0, 0, 0, beta, -margin);
      }
    }
  // Minimum wait of (12): x(τ) <= -margin, exactly at τ.
  if (const auto q = MinWaitPoint(p)) {
    const double s = q->offset_s;
    all.Add(q->step, 1, s, s * s / 2, s, 0, -margin);
  }

  // Rows of step 0 that do not involve u_0 are data: check them and drop them.
  const double x0 = p.start.x, v0 = p.start.v;
  std::vector<size_t> order;
  order.reserve(all.size());
  for (size_t r = 0; r < all.size(); ++r) {
    if (all.step[r] == 0 && all.au[r] == 0 && (all.beta[r] == 0 || all.s[r] == 0)) {
      const double g = all.ax[r] * x0 + all.av[r] * v0 + all.beta[r] * v0 * v0 / 2 - all.ub[r];
      if (g > 0) return false;
      continue;
    }
    order.push_back(r);
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return all.step[a] < all.step[b]; });
  rows = Rows{};
  for (size_t r : order)
    rows.Add(all.step[r], all.ax[r], all.av[r], all.au[r], all.s[r], all.beta[r], all.ub[r]);
  begin.assign(static_cast<size_t>(n) + 2, 0);
  for (int k : rows.step) ++begin[static_cast<size_t>(k) + 1];
  for (size_t k = 1; k < begin.size(); ++k) begin[k] += begin[k - 1];
  return true;
}

SolveResult InteriorPointSolver::DoSolve(const TrajectoryProblem& p) const {
  SolveResult result;
  const int n = p.num_steps();
  const auto N = static_cast<size_t>(n);
  Rows rows;
  std::vector<int> begin;
  if (!BuildRows(p, rows, begin)) {
    result.status = SolveStatus::kInfeasible;
    result.message = "the start state violates a constraint of the first step";
    return result;
  }
  const size_t m = rows.size();

  std::vector<Stage> st(N + 1);
  for (size_t k = 0; k < N; ++k) st[k].h = p.node_times[k + 1] - p.node_times[k];

  // Objective f = -J, linear: f = -(x_N - x_0) - c Σ (h x_k + h^2 v_k / 2 + h^3 u_k / 6).
  const double c = p.tie_break_weight / p.horizon_s();
  std::vector<double> fx(N + 1, 0.0), fv(N + 1, 0.0), fu(N, 0.0);
  for (size_t k = 0; k < N; ++k) {
    const double h = st[k].h;
    fx[k] = -c * h;
    fv[k] = -c * h * h / 2;
    fu[k] = -c * h * h * h / 6;
  }
  fx[N] = -1.0;

  // Primal iterate: controls and the states they produce.
  std::vector<double> x(N + 1), v(N + 1), u(N, 0.0);
  const double umin = p.robot.umin_mps2, umax = p.robot.umax_mps2;
  auto simulate = [&](const std::vector<double>& controls) {
    x[0] = p.start.x;
    v[0] = p.start.v;
    for (size_t k = 0; k < N; ++k) {
      const double h = st[k].h;
      x[k + 1] = x[k] + h * v[k] + h * h * controls[k] / 2;
      v[k + 1] = v[k] + h * controls[k];
    }
  };
  // Start: coast, clipped so that the speed stays inside (3).
  {
    double vk = p.start.v;
    for (size_t k = 0; k < N; ++k) {
      const double h = st[k].h;
      const double lo = std::max(umin, -vk / h), hi = std::min(umax, (p.robot.vmax_mps - vk) / h);
      u[k] = std::clamp(0.0, std::min(lo, hi), std::max(lo, hi));
      vk += h * u[k];
    }
  }
  simulate(u);

  std::vector<double> g(m), t(m), lam(m), dg(m), dt(m), dlam(m), rc(m), ltil(m), dq(m);
  auto eval_rows = [&](const std::vector<double>& xs, const std::vector<double>& vs,
                       const std::vector<double>& us, std::vector<double>& out) {
    for (size_t r = 0; r < m; ++r) {
      const auto k = static_cast<size_t>(rows.step[r]);
      const double uk = k < N ? us[k] : 0.0;
      const double w = vs[k] + rows.s[r] * uk;
      out[r] = rows.ax[r] * xs[k] + rows.av[r] * vs[k] + rows.au[r] * uk +
               0.5 * rows.beta[r] * w * w - rows.ub[r];
    }
  };
  eval_rows(x, v, u, g);
  for (size_t r = 0; r < m; ++r) {
    t[r] = std::max(-g[r], 1.0);
    lam[r] = 1.0 / t[r];
  }

  std::vector<double> dx(N + 1), dv(N + 1), du(N);
  // Row gradient at the current point: (ax, av + beta w, au + beta s w).
  auto grad_v = [&](size_t r) {
    const auto k = static_cast<size_t>(rows.step[r]);
    const double uk = k < N ? u[k] : 0.0;
    return rows.av[r] + rows.beta[r] * (v[k] + rows.s[r] * uk);
  };
  auto grad_u = [&](size_t r) {
    const auto k = static_cast<size_t>(rows.step[r]);
    const double uk = k < N ? u[k] : 0.0;
    return rows.au[r] + rows.beta[r] * rows.s[r] * (v[k] + rows.s[r] * uk);
  };

  // Solves the Newton system for the gradient Σ ∇g ltil + ∇f with the factored
  // matrices (factor = true first computes the Riccati pivots).
  auto newton = [&](bool factor) {
    for (size_t k = 0; k <= N; ++k) {
      Stage& S = st[k];
      S.gx = fx[k];
      S.gv = fv[k];
      S.gu = k < N ? fu[k] : 0.0;
      if (factor) S.wxx = S.wxv = S.wxu = S.wvv = S.wvu = S.wuu = 0.0;
      for (int r = begin[k]; r < begin[k + 1]; ++r) {
        const auto ri = static_cast<size_t>(r);
        const double ax = rows.ax[ri], av = grad_v(ri), au = grad_u(ri);
        S.gx += ax * ltil[ri];
        S.gv += av * ltil[ri];
        S.gu += au * ltil[ri];
        if (factor) {
          const double d = lam[ri] / t[ri];
          S.wxx += d * ax * ax;
          S.wxv += d * ax * av;
          S.wxu += d * ax * au;
          S.wvv += d * av * av;
          S.wvu += d * av * au;
          S.wuu += d * au * au;
          if (rows.beta[ri] != 0) {  // λ ∇²g = λ beta (0,1,s)(0,1,s)^T
            const double b = lam[ri] * rows.beta[ri], s = rows.s[ri];
            S.wvv += b;
            S.wvu += b * s;
            S.wuu += b * s * s;
          }
        }
      }
    }
    // Backward recursion: P (value Hessian), p (value gradient) of the states.
    double pxx = st[N].wxx, pxv = st[N].wxv, pvv = st[N].wvv;
    double px = st[N].gx, pv = st[N].gv;
    for (size_t kk = N; kk-- > 0;) {
      Stage& S = st[kk];
      const double h = S.h, h2 = h * h / 2;
      if (factor) {
        const double pb1 = pxx * h2 + pxv * h, pb2 = pxv * h2 + pvv * h;  // P B
        S.re = S.wuu + h2 * pb1 + h * pb2 + kPivotRegularization;
        S.sex = S.wxu + pb1;
        S.sev = S.wvu + pb1 * h + pb2;
        // Qe = Q + A^T P A, then P <- Qe - Se^T Se / Re.
        const double qxx = S.wxx + pxx;
        const double qxv = S.wxv + pxx * h + pxv;
        const double qvv = S.wvv + pxx * h * h + 2 * pxv * h + pvv;
        pxx = qxx - S.sex * S.sex / S.re;
        pxv = qxv - S.sex * S.sev / S.re;
        pvv = qvv - S.sev * S.sev / S.re;
      }
      const double re = S.gu + h2 * px + h * pv;  // r + B^T p
      const double qx = S.gx + px, qv = S.gv + h * px + pv;
      px = qx - S.sex * re / S.re;
      pv = qv - S.sev * re / S.re;
      S.gu = re;  // keep r + B^T p for the forward pass
    }
    dx[0] = dv[0] = 0.0;
    for (size_t k = 0; k < N; ++k) {
      const Stage& S = st[k];
      du[k] = -(S.sex * dx[k] + S.sev * dv[k] + S.gu) / S.re;
      const double h = S.h;
      dx[k + 1] = dx[k] + h * dv[k] + h * h * du[k] / 2;
      dv[k + 1] = dv[k] + h * du[k];
    }
    for (size_t r = 0; r < m; ++r) {
      const auto k = static_cast<size_t>(rows.step[r]);
      dg[r] = rows.ax[r] * dx[k] + grad_v(r) * dv[k] + (k < N ? grad_u(r) * du[k] : 0.0);
      const double dw = dv[k] + (k < N ? rows.s[r] * du[k] : 0.0);
      dq[r] = 0.5 * rows.beta[r] * dw * dw;  // g(z + a dz) = g + a dg + a^2 dq, exactly
    }
  };
  auto max_step = [&](const std::vector<double>& val, const std::vector<double>& dir) {
    double alpha = 1.0;
    for (size_t r = 0; r < m; ++r)
      if (dir[r] < 0) alpha = std::min(alpha, -val[r] / dir[r]);
    return alpha;
  };
  // The slack of a curved row moves as t + a dt - a^2 dq (see the update below):
  // the largest a <= 1 at which it stays positive.
  auto max_slack_step = [&]() {
    double alpha = 1.0;
    for (size_t r = 0; r < m; ++r) {
      if (dq[r] > 0) {
        // Positive root of t + a dt - a^2 dq, in the form without cancellation.
        const double sq = std::sqrt(dt[r] * dt[r] + 4 * dq[r] * t[r]);
        const double root = dt[r] < 0 ? 2 * t[r] / (sq - dt[r]) : (dt[r] + sq) / (2 * dq[r]);
        alpha = std::min(alpha, root);
      } else if (dt[r] < 0) {
        alpha = std::min(alpha, -t[r] / dt[r]);
      }
    }
    return alpha;
  };

  const double grad_scale = 1.0;
  std::vector<double> xn(N + 1), vn(N + 1), un(N), gn(m);
  int it = 0;
  for (;; ++it) {
    // Convergence test.
    double rp = 0.0, gap = 0.0;
    for (size_t r = 0; r < m; ++r) {
      rp = std::max(rp, std::abs(g[r] + t[r]));
      gap += lam[r] * t[r];
    }
    // Reduced gradient of f + Σ λ g through the dynamics (adjoint recursion).
    double dual = 0.0;
    {
      double ax_ = fx[N], av_ = fv[N];
      for (int r = begin[N]; r < begin[N + 1]; ++r) {
        const auto ri = static_cast<size_t>(r);
        ax_ += rows.ax[ri] * lam[ri];
        av_ += grad_v(ri) * lam[ri];
      }
      for (size_t kk = N; kk-- > 0;) {
        double gx = fx[kk], gv = fv[kk], gu = fu[kk];
        for (int r = begin[kk]; r < begin[kk + 1]; ++r) {
          const auto ri = static_cast<size_t>(r);
          gx += rows.ax[ri] * lam[ri];
          gv += grad_v(ri) * lam[ri];
          gu += grad_u(ri) * lam[ri];
        }
        const double h = st[kk].h;
        dual = std::max(dual, std::abs(gu + h * h / 2 * ax_ + h * av_));
        const double nx = gx + ax_, nv = gv + h * ax_ + av_;
        ax_ = nx;
        av_ = nv;
      }
    }
    if (std::getenv("INTMAN_IPM_TRACE"))
      std::fprintf(stderr, "it %3d m %zu rp %.2e gap %.2e dual %.2e\n", it, m, rp, gap, dual);
    if (rp <= kPrimalTol && gap <= kGapTol && dual <= kDualTol * grad_scale) break;
    if (it >= options().max_iterations || !std::isfinite(gap) || !std::isfinite(rp)) {
      result.status = rp > 1e-6 ? SolveStatus::kInfeasible : SolveStatus::kFailed;
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    "interior point: no convergence in %d iterations (primal %.2e, gap %.2e, "
                    "dual %.2e)",
                    it, rp, gap, dual);
      result.message = buf;
      result.iterations = it;
      return result;
    }
    const double mu = gap / static_cast<double>(m);

    // Predictor (affine scaling): ltil = λ (g + t) / t.
    for (size_t r = 0; r < m; ++r) ltil[r] = lam[r] * (g[r] + t[r]) / t[r];
    newton(true);
    for (size_t r = 0; r < m; ++r) {
      dt[r] = -(g[r] + t[r]) - dg[r];
      dlam[r] = lam[r] * (dg[r] + g[r]) / t[r];
    }
    const double a_aff = std::min(max_slack_step(), max_step(lam, dlam));
    double mu_aff = 0.0;
    for (size_t r = 0; r < m; ++r)
      mu_aff += (lam[r] + a_aff * dlam[r]) * (t[r] + a_aff * dt[r] - a_aff * a_aff * dq[r]);
    mu_aff /= static_cast<double>(m);
    const double sigma = std::pow(std::clamp(mu_aff / mu, 0.0, 1.0), 3);

    // Corrector: complementarity target σμ with the second-order term.
    for (size_t r = 0; r < m; ++r) {
      rc[r] = lam[r] * t[r] + dt[r] * dlam[r] - sigma * mu;
      ltil[r] = lam[r] + (lam[r] * (g[r] + t[r]) - rc[r]) / t[r];
    }
    newton(false);
    for (size_t r = 0; r < m; ++r) {
      dt[r] = -(g[r] + t[r]) - dg[r];
      dlam[r] = (lam[r] * (dg[r] + g[r] + t[r]) - rc[r]) / t[r];
    }
    const double alpha =
        std::min(1.0, kStepToBoundary * std::min(max_slack_step(), max_step(lam, dlam)));
    if (std::getenv("INTMAN_IPM_TRACE")) {
      double mdu = 0, mre = 1e300;
      size_t kk = 0;
      for (size_t k = 0; k < N; ++k) {
        if (std::abs(du[k]) > mdu) mdu = std::abs(du[k]), kk = k;
        mre = std::min(mre, st[k].re);
      }
      std::fprintf(stderr, "   alpha %.3e a_aff %.3e sigma %.2e max|du| %.2e at %zu min re %.2e\n",
                   alpha, a_aff, sigma, mdu, kk, mre);
    }
    for (size_t k = 0; k < N; ++k) u[k] += alpha * du[k];
    simulate(u);
    eval_rows(x, v, u, g);
    // A curved row's slack absorbs the exact second-order change of g, so that
    // every row's residual g + t shrinks by the factor (1 - alpha), as a linear
    // row's does; otherwise the curvature of (6) stalls the iteration.
    // The step to the boundary keeps both above (1 - kStepToBoundary) of their
    // old values in exact arithmetic; the floor keeps rounding from reaching 0.
    for (size_t r = 0; r < m; ++r) {
      t[r] = std::max(t[r] + alpha * dt[r] - alpha * alpha * dq[r], 1e-3 * t[r]);
      lam[r] = std::max(lam[r] + alpha * dlam[r], 1e-3 * lam[r]);
    }
  }
  result.status = SolveStatus::kOptimal;
  result.iterations = it;
  result.trajectory = Trajectory::FromControls(p.node_times, p.start, u);
  return result;
}

}  // namespace

std::unique_ptr<TrajectorySolver> MakeInteriorPointSolver(SolverOptions options) {
  return std::make_unique<InteriorPointSolver>(options);
}

}  // namespace intman
