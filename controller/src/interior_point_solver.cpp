// The real-time solver of problems (10) and (12): a primal-dual interior-point
// method (Mehrotra predictor-corrector) whose Newton systems are solved by a
// Riccati recursion over the plan steps, in O(N) (docs/design.md §6.2).
//
// Variables: the states s_k = (x_k, v_k), k = 0..N (s_0 fixed), and the
// controls u_k, k = 0..N-1, tied by the exact dynamics (2)
//   s_{k+1} = A_k s_k + B_k u_k,  A_k = [1 h_k; 0 1],  B_k = [h_k^2/2; h_k].
// The bounds (3) on u_k and v_k are kept as pairs, in their own arrays; every
// other constraint of the problem is a row of one step k (constraints.hpp):
//   g(x_k, v_k, u_k) = ax x_k + av v_k + au u_k + beta (v_k + s u_k)^2 / 2 - ub <= 0
// with beta = 1/|umin| for the continuous stopping distance of (6) and (9), 0
// otherwise. Each row gets a slack t = -g >= 0 and a multiplier lambda >= 0. The
// objective -J (trajectory_problem.hpp) is linear, so the Newton matrix of each
// step is Σ (lambda/t) ∇g ∇g^T + lambda ∇²g: positive definite in u_k thanks to
// the two bounds (3) on u_k, which is what the recursion pivots on (a 1x1 pivot
// per step). The iterates keep the dynamics exactly (states are re-simulated from
// the controls), so only the rows carry residuals.
//
// Structure, as HPIPM's: the solver owns one ipm::Workspace
// (interior_point_parts.hpp), sized by the problem's dimensions (its nodes and
// the rows ProblemRows poses) and reused by every later solve, which therefore
// allocates nothing from Setup to the plan's controls once it has seen a
// problem as large. The workspace holds the problem's data, the iterate
// (ipm::Iterate: controls, states, slacks, multipliers) and the Newton step,
// and offers the iteration's operations as methods, one file each:
// generation (interior_point_generation.cpp: Setup, EvaluateRows,
// ComputeResiduals, Generate, InfeasibilityBound), Newton
// (interior_point_newton.cpp: the Riccati factorization and solve) and step
// (interior_point_step.cpp: the right-hand sides, StepLength, TakeStep). This
// file holds the loop that calls them (SolveCore: Setup, then per iteration
// the residuals, the convergence test and generation, the stopping tests and
// one Mehrotra step), the outcomes that are not an optimum, and the
// TrajectorySolver around them.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "interior_point_parts.hpp"
#include "intman/constraints.hpp"
#include "intman/trajectory_solver.hpp"

namespace intman {
namespace {

// Convergence: rows met to kPrimalTol [m or m/s], the complementarity gap Σ λ t
// and the reduced gradient of the Lagrangian below SolverOptions'
// optimality_tolerance (1e-9 by default), relative to the objective and to
// the largest multiplier.
constexpr double kPrimalTol = 1e-10;
// The barrier target never falls below kBarrierFloor of the gap tolerance,
// shared by every slack-multiplier pair: the iteration converges to that
// point of the central path, whose gap meets the test ten times over. Without
// the floor the centring let the gap run to 1e-20 and below while the reduced
// gradient was still at 1e-8; the Newton systems (slack/multiplier ratios of
// 1e20) were then too ill-conditioned to shrink it, and the iteration wandered
// off the optimum until the iteration limit (issue 17: 4 in 1.2 million
// problems of unseen streams, where Ipopt is optimal).
constexpr double kBarrierFloor = 0.1;
// A gap this far above the objective's scale means the multipliers diverge,
// as they do on an infeasible problem: from then on the iteration looks for a
// certificate of that (Workspace::InfeasibilityBound), and accepts one whose
// bound on every plan's violation is kCertificateMargin times the bound on its
// own rounding.
constexpr double kCertificateGap = 1e6;
constexpr double kCertificateMargin = 100;

using E = long double;

// Grid braking from the start, u_k = max(umin, -v_k / h_k), in extended
// precision, with the largest |x|, |v|, |u| and partial sums along the way and
// the tolerance on its rounding that they give.
struct Braking {
  std::vector<E> x, v, u;
  E xs = 0, vs = 0, us = 0, tolerance = 0;
};

Braking BrakeFromStart(const TrajectoryProblem& p) {
  const size_t n = p.node_times.size() - 1;
  const E umin = p.robot.umin_mps2;
  Braking b;
  b.x.assign(n + 1, 0);
  b.v.assign(n + 1, 0);
  b.u.assign(n + 1, 0);
  b.x[0] = p.start.x;
  b.v[0] = std::max(p.start.v, 0.0);
  b.xs = std::abs(b.x[0]);
  b.vs = b.v[0];
  for (size_t k = 0; k < n; ++k) {
    const E h = E(p.node_times[k + 1]) - p.node_times[k];
    b.u[k] = std::max(umin, -b.v[k] / h);
    b.x[k + 1] = b.x[k] + h * b.v[k] + h * h * b.u[k] / 2;
    b.v[k + 1] = std::max(b.v[k] + h * b.u[k], E(0));
    b.xs = std::max(
        {b.xs, std::abs(b.x[k + 1]), std::abs(b.x[k]) + h * b.v[k] + h * h * std::abs(b.u[k])});
    b.vs = std::max(b.vs, b.v[k] + h * std::abs(b.u[k]));
    b.us = std::max(b.us, std::abs(b.u[k]));
  }
  // Every quantity carries a relative error of a few ε per operation, over
  // chains n steps long: generous on purpose.
  b.tolerance =
      kCertificateMargin * 16 * (static_cast<E>(n) + 1) * std::numeric_limits<E>::epsilon();
  return b;
}

// The worst row that braking breaks, as its violation and what it is.
struct WorstBreak {
  E worst = 0;
  std::string what;
  bool Breaks(const Braking& b, E value, E magnitude) const {
    return value > b.tolerance * magnitude && value > worst;
  }
};

void BrakingBreaksRows(const TrajectoryProblem& p, const ipm::Rows& rows, const Braking& b,
                       WorstBreak& out) {
  char buf[200];
  for (size_t r = 0; r < rows.size(); ++r) {
    const double s = rows.s[r];
    // Only rows of the two forms above (all that BuildRows and generation pose).
    const bool at_instant = rows.av[r] == s && rows.au[r] == s * s / 2;
    const bool at_node = s == 0 && rows.au[r] == 0 && rows.av[r] >= 0;
    if (rows.ax[r] != 1 || rows.beta[r] < 0 || !(at_instant || at_node)) continue;
    const auto k = static_cast<size_t>(rows.step[r]);
    const E w = b.v[k] + s * b.u[k];
    const E value = b.x[k] + rows.av[r] * b.v[k] + rows.au[r] * b.u[k] +
                    E(0.5) * rows.beta[r] * w * w - rows.ub[r];
    const E ws = b.vs + std::abs(s) * b.us;
    if (out.Breaks(b, value,
                   b.xs + rows.av[r] * b.vs + rows.au[r] * b.us + E(0.5) * rows.beta[r] * ws * ws +
                       std::abs(rows.ub[r]))) {
      out.worst = value;
      std::snprintf(buf, sizeof buf,
                    "braking at umin from the start breaks a row at t = %.9g s by %.3g m",
                    p.node_times[k] + s, static_cast<double>(value));
      out.what = buf;
    }
  }
}

void BrakingBreaksPending(const TrajectoryProblem& p,
                          const std::vector<ipm::PendingInstant>& pending, const Braking& b,
                          WorstBreak& out) {
  const E beta = 1 / -E(p.robot.umin_mps2);
  char buf[200];
  for (const ipm::PendingInstant& q : pending) {
    const auto k = static_cast<size_t>(q.step);
    const E qs = q.s;
    const E xt = b.x[k] + qs * b.v[k] + qs * qs / 2 * b.u[k], vt = b.v[k] + qs * b.u[k];
    const E ws = b.vs + qs * b.us;
    const E magnitude = b.xs + qs * b.vs + qs * qs / 2 * b.us + beta / 2 * ws * ws +
                        std::max(std::abs(q.x_ub), std::abs(q.stop_ub));
    const E value = std::max(xt - q.x_ub, xt + beta / 2 * vt * vt - q.stop_ub);
    if (out.Breaks(b, value, magnitude)) {
      out.worst = value;
      std::snprintf(buf, sizeof buf,
                    "braking at umin from the start breaks rear-end safety (6) at t = %.9g s by "
                    "%.3g m",
                    p.node_times[k] + q.s, static_cast<double>(value));
      out.what = buf;
    }
  }
}

// Evidence of infeasibility for an iteration that failed: grid braking from the
// start, u_k = max(umin, -v_k / h_k), gives the least x(t) and v(t) at every
// instant of every plan that keeps the bounds (3) (x_k + s v_k + s^2/2 u_k and
// v_k + s u_k grow with x_k, v_k, and u_k >= max(umin, -v_k / h_k)). Every row is
// x(t) + c v(t) (c >= 0) or x(t) + v(t)^2 / (2|umin|) at some instant, so it
// grows with x(t) and v(t), and so does the terminal speed bound: braking meets
// them all if any plan does, and when it breaks one, every plan breaks it. The
// problems Ipopt calls infeasible are so by 1e-10 m and less, so braking is
// simulated in extended precision and its violation must exceed a bound on
// its own rounding kCertificateMargin times over. Returns what breaks worst
// (or the terminal speed bound), or "".
std::string BrakingProof(const TrajectoryProblem& p, const ipm::Rows& rows,
                         const std::vector<ipm::PendingInstant>& pending) {
  const Braking b = BrakeFromStart(p);
  WorstBreak worst;
  BrakingBreaksRows(p, rows, b, worst);
  BrakingBreaksPending(p, pending, b, worst);
  if (p.terminal_speed_max_mps) {
    const size_t n = p.node_times.size() - 1;
    const E bound =
        std::clamp(*p.terminal_speed_max_mps - p.safety_margin_m, 0.0, p.robot.vmax_mps);
    // m/s, not m: reported first, whatever the rows say.
    if (b.v[n] - bound > b.tolerance * (b.vs + bound)) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "braking at umin from the start ends at %.9g m/s, above the terminal speed "
                    "bound %.9g m/s",
                    static_cast<double>(b.v[n]), static_cast<double>(bound));
      return buf;
    }
  }
  return worst.what;
}

// The result of an iteration that failed (what: why), kept out of the
// iteration's code: infeasible when BrakingProof proves it.
[[gnu::cold, gnu::noinline]] SolveResult FailedIteration(const TrajectoryProblem& p,
                                                         const ipm::Workspace& ws,
                                                         SolveStatus status, int it,
                                                         const char* what) {
  SolveResult result;
  result.iterations = it;
  const std::string proof = BrakingProof(p, ws.rows, ws.pending);
  if (!proof.empty()) {
    result.status = SolveStatus::kInfeasible;
    result.message = "interior point: infeasible: " + proof + " (" + what + ")";
  } else {
    result.status = status;
    result.message = std::string("interior point: ") + what;
  }
  return result;
}

// A non-finite value, where it first appeared.
[[gnu::cold, gnu::noinline]] SolveResult NonFinite(const TrajectoryProblem& p,
                                                   const ipm::Workspace& ws, int it,
                                                   const char* quantity, double value) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s is %g at iteration %d", quantity, value, it);
  return FailedIteration(p, ws, SolveStatus::kNumericalError, it, buf);
}

// Proven infeasible by the multipliers (see Workspace::InfeasibilityBound).
[[gnu::cold, gnu::noinline]] SolveResult CertifiedInfeasible(int it, double bound, double error) {
  SolveResult result;
  result.status = SolveStatus::kInfeasible;
  result.iterations = it;
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "interior point: infeasible: dual certificate at iteration %d (every plan breaks "
                "the rows weighted by the multipliers by %.3g m on average, rounding at most "
                "%.2g m)",
                it, bound, error);
  result.message = buf;
  return result;
}

[[gnu::cold, gnu::noinline]] SolveResult IterationLimit(const TrajectoryProblem& p,
                                                        const ipm::Workspace& ws, int it, double rp,
                                                        double gap, double dual) {
  // Not a proof of anything by itself: infeasibility needs evidence.
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "stopped at the iteration limit, %d iterations (primal %.2e, gap %.2e, dual %.2e)",
                it, rp, gap, dual);
  return FailedIteration(p, ws, SolveStatus::kFailed, it, buf);
}

[[gnu::cold, gnu::noinline]] SolveResult StartInfeasible() {
  SolveResult result;
  result.status = SolveStatus::kInfeasible;
  result.message = "the start state violates a constraint of the first step";
  return result;
}

// A problem with no row left but the bounds (3) and the terminal speed bound
// (every row of (6) and (9) implied, no minimum wait): the greatest speeds of
// FindFreeTail from the start are its optimum (they bound every feasible plan's
// speeds node by node, and J grows with each of them). There is no interior-point
// iteration to run: without a row it would only chase the bounds' own barrier.
// When even they end above the terminal speed bound, braking at umin from the
// start does too, which proves the problem infeasible. The controls go to
// ws.controls, the outcome to `result` (its message in the storage it has).
void SolveBoundsOnly(const TrajectoryProblem& p, ipm::Workspace& ws, SolveResult& result) {
  ipm::FreeTail all;
  all.head_steps = 0;
  all.tail_speed = p.robot.vmax_mps;
  if (p.terminal_speed_max_mps)
    all.tail_speed =
        std::clamp(*p.terminal_speed_max_mps - p.safety_margin_m, 0.0, p.robot.vmax_mps);
  result.iterations = 0;
  std::vector<double>& u = ws.controls;
  ipm::FreeTailControls(p, all, p.start.v, u);
  double v = p.start.v;
  for (size_t k = 0; k < u.size(); ++k) v += (p.node_times[k + 1] - p.node_times[k]) * u[k];
  if (p.terminal_speed_max_mps && v > all.tail_speed + 1e-9) {
    result.status = SolveStatus::kInfeasible;
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "interior point: braking at umin from the start ends at %.9g m/s, above the "
                  "terminal speed bound %.9g m/s",
                  v, all.tail_speed);
    result.message = buf;
    return;
  }
  result.status = SolveStatus::kOptimal;
  result.message.assign("no row but the bounds: the greatest speeds");
}

// The outcome of `from` (status, message, iterations) in `result`, whose
// trajectory and storage stay: an optimum has no message, so nothing is
// allocated for it.
void Adopt(SolveResult&& from, SolveResult& result) {
  result.status = from.status;
  result.iterations = from.iterations;
  if (from.message.empty())
    result.message.clear();
  else
    result.message = std::move(from.message);
}

// One Mehrotra step: the predictor (affine scaling) gives the centring σ, the
// corrector aims at the complementarity target σμ with the predictor's
// second-order term, and the iterate moves by the fraction kStepToBoundary of
// the corrector's step to the boundary. False, with the predictor's gap in
// `predictor_gap`, when that gap is not finite.
bool MehrotraStep(ipm::Workspace& ws, const ipm::Residuals& res, double tol,
                  double& predictor_gap) {
  const double m_all = ws.all_rows();
  const double mu = res.gap / m_all;
  ws.PredictorRhs();
  ws.Newton(true);
  const double a_aff = ws.StepLength<false>();
  double mu_aff = ws.AffineGap(a_aff);
  predictor_gap = mu_aff;
  if (!std::isfinite(mu_aff)) [[unlikely]]
    return false;
  mu_aff /= m_all;
  const double sigma = std::pow(std::clamp(mu_aff / mu, 0.0, 1.0), 3);
  const double target = std::max(sigma * mu, kBarrierFloor * tol * res.rel / m_all);
  ws.CorrectorRhs(target);
  ws.Newton(false);
  const double alpha = std::min(1.0, ipm::kStepToBoundary * ws.StepLength<true>());
  ws.TakeStep(alpha);
  return true;
}

// Why the iteration cannot go on at this iterate, if it cannot: a dual
// certificate of infeasibility once the multipliers diverge (before they
// overflow), a non-finite value, or the iteration limit.
[[gnu::always_inline]] inline bool Stops(const TrajectoryProblem& p, const ipm::Workspace& ws,
                                         const SolverOptions& options, const ipm::Residuals& res,
                                         int it, double last_dual, SolveResult& out) {
  if (res.gap > kCertificateGap * res.rel) [[unlikely]] {
    const ipm::Certificate cert = ws.InfeasibilityBound();
    if (cert.bound > kCertificateMargin * cert.error && cert.error > 0) [[unlikely]] {
      out = CertifiedInfeasible(it, cert.bound, cert.error);
      return true;
    }
  }
  // f sums every state and control (0 * NaN is NaN), the gap every slack and
  // multiplier: a non-finite value in the iterate shows in one of them.
  if (!std::isfinite(res.f)) [[unlikely]]
    out = NonFinite(p, ws, it, "objective (the plan's states or controls)", res.f);
  else if (!std::isfinite(res.gap)) [[unlikely]]
    out = NonFinite(p, ws, it, "complementarity gap", res.gap);
  else if (!std::isfinite(res.rp)) [[unlikely]]
    out = NonFinite(p, ws, it, "primal residual", res.rp);
  else if (it >= options.max_iterations) [[unlikely]]
    out = IterationLimit(p, ws, it, res.rp, res.gap, last_dual);
  else
    return false;
  return true;
}

// The iteration from the workspace's starting iterate: Mehrotra steps until
// the convergence test passes with no rear-end instant left to generate.
SolveResult RunIteration(const TrajectoryProblem& p, const SolverOptions& options,
                         ipm::Workspace& ws) {
  const double tol = options.optimality_tolerance;
  double last_dual = 0.0;
  for (int it = 0;; ++it) {
    const ipm::Residuals res = ws.ComputeResiduals();
    if (res.rp <= kPrimalTol && res.gap <= tol * res.rel) {
      const double dual = ws.ReducedGradient();
      last_dual = dual;
      if (dual <= tol * (1.0 + ws.LargestMultiplier())) {
        if (ws.Generate()) continue;
        ws.ExtractControls(p);
        SolveResult result;
        result.status = SolveStatus::kOptimal;
        result.iterations = it;
        return result;
      }
    }
    SolveResult stopped;
    if (Stops(p, ws, options, res, it, last_dual, stopped)) return stopped;
    double predictor_gap = 0.0;
    if (!MehrotraStep(ws, res, tol, predictor_gap)) [[unlikely]]
      return NonFinite(p, ws, it, "predictor step", predictor_gap);
  }
}

class InteriorPointSolver final : public TrajectorySolver {
 public:
  explicit InteriorPointSolver(SolverOptions options) : TrajectorySolver(options) {}
  std::string name() const override { return "ipm"; }

 protected:
  // The rear-end instants between nodes are generated inside the iteration
  // (Workspace::Generate), which then continues from where it was instead of
  // restarting.
  bool GeneratesRearEndInstants() const override { return true; }
  void DoSolve(const TrajectoryProblem& problem, SolveResult& result,
               std::vector<double>& controls) const override;

 private:
  // The workspace and the rows ProblemRows poses, in storage of their own.
  struct Storage {
    ipm::Workspace workspace;
    RowScratch row_scratch;
    std::vector<ConstraintRow> posed;
  };
  static void SolveIn(const TrajectoryProblem& p, const SolverOptions& options, Storage& s,
                      SolveResult& result, std::vector<double>& controls);
  // One storage for every solve, sized by the largest problem so far. A solve
  // that finds it in use (another thread's solve on the same solver) works in
  // a storage of its own instead.
  mutable std::mutex storage_mutex_;
  mutable Storage storage_;
};

void InteriorPointSolver::SolveIn(const TrajectoryProblem& p, const SolverOptions& options,
                                  Storage& s, SolveResult& result, std::vector<double>& controls) {
  ProblemRows(p, s.row_scratch, s.posed);
  ipm::SolveCore(p, s.posed, options, s.workspace, result);
  if (result.ok()) controls.assign(s.workspace.controls.begin(), s.workspace.controls.end());
}

void InteriorPointSolver::DoSolve(const TrajectoryProblem& p, SolveResult& result,
                                  std::vector<double>& controls) const {
  std::unique_lock lock(storage_mutex_, std::try_to_lock);
  if (lock.owns_lock()) return SolveIn(p, options(), storage_, result, controls);
  Storage own;
  SolveIn(p, options(), own, result, controls);
}

}  // namespace

void ipm::SolveCore(const TrajectoryProblem& p, const std::vector<ConstraintRow>& posed,
                    const SolverOptions& options, Workspace& ws, SolveResult& result) {
  switch (ws.Setup(p, posed)) {
    case SetupOutcome::kStartInfeasible:
      return Adopt(StartInfeasible(), result);
    case SetupOutcome::kBoundsOnly:
      return SolveBoundsOnly(p, ws, result);
    case SetupOutcome::kReady:
      break;
  }
  Adopt(RunIteration(p, options, ws), result);
}

SolveResult ipm::SolveCore(const TrajectoryProblem& p, const std::vector<ConstraintRow>& posed,
                           const SolverOptions& options, Workspace& ws) {
  SolveResult result;
  SolveCore(p, posed, options, ws, result);
  return result;
}

std::unique_ptr<TrajectorySolver> MakeInteriorPointSolver(SolverOptions options) {
  return std::make_unique<InteriorPointSolver>(options);
}

}  // namespace intman
