#include "intman/trajectory_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include "intman/constraints.hpp"
#include "intman/rear_end.hpp"
#include "intman/stopping_distance.hpp"

namespace intman {
namespace {

// Controls outside [umin, umax] by at most this much are rounding, and clipped;
// anything further out is left for the post-check to reject. [m/s^2]
constexpr double kClipTol = 1e-12;

// The grid-braking plan u_k = max(umin, -v_k / h_k) keeps x + D_h(v) constant and
// any other control increases it (stopping_distance.hpp). In problem (10) with
// the grid forms of (9) and (6), x_k + D_h(v_k) is bounded at every node by the
// stop line and by the leader's stopping point (non-decreasing in time, so at
// most its value at t_N). When the start already reaches the smaller of these
// bounds, grid braking is the only feasible plan, hence the optimum: a robot
// waiting at the stop line, or behind a leader that waits there. It is returned
// when it meets every constraint; an interior-point solver has no interior there.
std::optional<Trajectory> PinnedProvisionalPlan(const TrajectoryProblem& p) {
  if (!p.stop_before_intersection || p.grid_stopping_step_s <= 0) return std::nullopt;
  const double umin = p.robot.umin_mps2;
  const double at_start = p.start.x + GridStoppingDistance(p.start.v, p.grid_stopping_step_s, umin);
  double bound = 0.0;
  if (p.leader) {
    const RobotState lead = p.leader->trajectory.At(p.node_times.back());
    bound = std::min(bound, lead.x + StoppingDistance(lead.v, umin) - p.leader->length_m);
  }
  if (at_start < bound - p.safety_margin_m - 1e-12) return std::nullopt;
  Trajectory plan = GridBrakingPlan(p.node_times, p.start, umin);
  if (EvaluateConstraints(p, plan).max() > 1e-9) return std::nullopt;
  return plan;
}

// A robot at rest whose rear-end limit is within this of its position cannot
// move in that step: forcing it to wait loses at most this much progress [m].
constexpr double kPinnedTolerance = 1e-9;
// A robot this slow is at rest up to the rounding of its world [m/s].
constexpr double kAtRestSpeed = 1e-9;

// Number of leading steps in which a robot (nearly) at rest cannot move at all:
// from its position after braking to rest in the first step, its tightened
// rear-end limits there, or the stop line of (9), are not ahead of it. Any
// control other than that braking would cross them, and v >= 0 rules out less
// (a follower waiting right behind a waiting leader, or at the stop line). The
// feasible set has no interior in these steps, which interior-point solvers
// cannot handle; they are taken out of the problem (PinnedControls), which does
// not change its optimum.
int PinnedSteps(const TrajectoryProblem& p) {
  if (p.start.v > kAtRestSpeed) return 0;
  const double h0 = p.node_times[1] - p.node_times[0];
  const double at_rest = p.start.x + p.start.v * h0 / 2 + kPinnedTolerance;
  // (9), tightened: x_k <= -margin for a robot at rest, at every node.
  if (p.stop_before_intersection && -p.safety_margin_m <= at_rest) return p.num_steps();
  // The minimum wait of (12), tightened: x(τ) <= -margin. A robot at rest
  // already there (the previous plan left it within rounding of that point)
  // cannot move before τ: every step up to the one that holds τ is pinned. The
  // tightened problem itself may be infeasible by that rounding (x never
  // decreases), while the plan that waits keeps x(τ) <= 0.
  int waits = 0;
  if (const auto q = MinWaitPoint(p); q && -p.safety_margin_m <= at_rest)
    waits = q->step + (q->at_node() ? 0 : 1);
  if (!p.leader) return waits;
  const auto points = RearEndPoints(p);
  int k = 0;
  size_t i = 0;
  while (k < p.num_steps()) {
    // The smallest limit of step k: its interior instants and node k + 1.
    double limit = std::numeric_limits<double>::infinity();
    for (; i < points.size() && points[i].point.step <= k + 1; ++i) {
      const auto& q = points[i];
      if (q.point.step == k + 1 && !q.point.at_node()) break;
      limit = std::min({limit, q.x_limit_m, q.stop_limit_m});
      if (q.point.step == k + 1) {
        ++i;
        break;
      }
    }
    if (limit - p.safety_margin_m > at_rest) break;
    ++k;
  }
  return std::max(k, waits);
}

// The controls of the pinned steps: brake to rest in the first, then wait.
std::vector<double> PinnedControls(const TrajectoryProblem& p, int pinned) {
  std::vector<double> u(static_cast<size_t>(pinned), 0.0);
  if (pinned > 0) u[0] = -p.start.v / (p.node_times[1] - p.node_times[0]);
  return u;
}

}  // namespace

std::string to_string(SolveStatus status) {
  switch (status) {
    case SolveStatus::kOptimal:
      return "optimal";
    case SolveStatus::kInfeasible:
      return "infeasible";
    case SolveStatus::kFailed:
      return "failed";
    case SolveStatus::kNumericalError:
      return "numerical_error";
  }
  return "unknown";
}

std::string SolveResult::Report() const {
  char buf[128];
  std::snprintf(buf, sizeof buf, "%s: objective %.9g, %d iterations, %.3f ms",
                to_string(status).c_str(), objective, iterations, solve_time_s * 1e3);
  std::string line = buf;
  if (!message.empty()) line += " (" + message + ")";
  return line;
}

SolveResult TrajectorySolver::SolveWithRearEndGeneration(const TrajectoryProblem& problem) const {
  if (const int pinned = PinnedSteps(problem); pinned > 0) {
    if (pinned == problem.num_steps()) {
      SolveResult r;
      r.status = SolveStatus::kOptimal;
      r.trajectory = Trajectory::FromControls(problem.node_times, problem.start,
                                              PinnedControls(problem, pinned));
      r.message = "at rest behind its leader for the whole horizon";
      return r;
    }
    std::vector<double> u = PinnedControls(problem, pinned);
    TrajectoryProblem rest = problem;
    rest.start =
        Trajectory::FromControls(std::vector<double>(problem.node_times.begin(),
                                                     problem.node_times.begin() + pinned + 1),
                                 problem.start, u)
            .At(problem.node_times[static_cast<size_t>(pinned)]);
    rest.node_times.erase(rest.node_times.begin(), rest.node_times.begin() + pinned);
    SolveResult r = SolveWithRearEndGeneration(rest);
    if (!r.ok() || static_cast<int>(r.trajectory.u().size()) != rest.num_steps()) return r;
    u.insert(u.end(), r.trajectory.u().begin(), r.trajectory.u().end());
    r.trajectory = Trajectory::FromControls(problem.node_times, problem.start, std::move(u));
    return r;
  }
  if (!problem.leader || problem.rear_end_check_interval_s <= 0 || GeneratesRearEndInstants())
    return DoSolve(problem);
  constexpr int kMaxRounds = 8;
  const std::vector<double> all_times = RearEndCheckTimes(problem);
  const double length = problem.leader->length_m;
  // An instant joins when the plan breaks its tightened constraint there.
  const double threshold = problem.safety_margin_m - 1e-9;
  TrajectoryProblem relaxed = problem;
  relaxed.rear_end_check_interval_s = 0.0;
  int iterations = 0;
  for (int round = 0; round < kMaxRounds; ++round) {
    SolveResult r = DoSolve(relaxed);
    iterations += r.iterations;
    r.iterations = iterations;
    if (!r.ok() || static_cast<int>(r.trajectory.u().size()) != problem.num_steps()) return r;
    const Trajectory plan =
        Trajectory::FromControls(problem.node_times, problem.start, r.trajectory.u());
    const std::vector<double> imposed = RearEndCheckTimes(relaxed);
    std::vector<double> added;
    for (double t : all_times) {
      if (std::binary_search(imposed.begin(), imposed.end(), t)) continue;
      const double slack = RearEndSlack(plan.At(t), problem.leader->trajectory.At(t), length,
                                        problem.robot.umin_mps2);
      if (slack < threshold) added.push_back(t);
    }
    if (added.empty()) return r;
    relaxed.extra_rear_end_check_times.insert(relaxed.extra_rear_end_check_times.end(),
                                              added.begin(), added.end());
  }
  SolveResult r = DoSolve(problem);
  r.iterations += iterations;
  return r;
}

SolveResult TrajectorySolver::Solve(const TrajectoryProblem& problem) const {
  SolveResult result;
  try {
    problem.Validate();
  } catch (const std::invalid_argument& e) {
    result.status = SolveStatus::kFailed;
    result.message = std::string("invalid problem: ") + e.what();
    return result;
  }
  // (12) with τ past the horizon: the robot cannot enter by t_N, whatever it does.
  if (MinWaitBeyondHorizon(problem)) {
    result.status = SolveStatus::kInfeasible;
    result.message = "minimum wait time lies beyond the plan horizon";
    return result;
  }

  const auto begin = std::chrono::steady_clock::now();
  if (auto pinned = PinnedProvisionalPlan(problem)) {
    // The only feasible plan, so the optimum (see PinnedProvisionalPlan).
    result.status = SolveStatus::kOptimal;
    result.trajectory = std::move(*pinned);
    result.objective = PlanObjective(problem, result.trajectory);
    result.message = "unique feasible plan: grid braking";
    result.solve_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    return result;
  }
  try {
    result = SolveWithRearEndGeneration(problem);
  } catch (const std::exception& e) {
    result = SolveResult{};
    result.status = SolveStatus::kFailed;
    result.message = name() + " threw: " + e.what();
  }
  result.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  if (!result.ok()) {
    result.trajectory = Trajectory{};
    if (result.message.empty()) result.message = name() + " returned " + to_string(result.status);
    return result;
  }

  // Rebuild the plan from its controls by exact forward simulation (2).
  std::vector<double> controls = result.trajectory.u();
  if (static_cast<int>(controls.size()) != problem.num_steps()) {
    result.status = SolveStatus::kFailed;
    result.message = name() + " returned " + std::to_string(controls.size()) + " controls for " +
                     std::to_string(problem.num_steps()) + " steps";
    result.trajectory = Trajectory{};
    return result;
  }
  const double umin = problem.robot.umin_mps2, umax = problem.robot.umax_mps2;
  for (double& u : controls) {
    if (u < umin && u >= umin - kClipTol) u = umin;
    if (u > umax && u <= umax + kClipTol) u = umax;
  }
  // The solvers meet v <= vmax (3) to their tolerance: a node's speed may come
  // out at vmax + 1e-10. Trim such a step's control so that the speed is vmax
  // (as FromControls computes it), never more: vmax is also at most the lane's
  // speed limit, which a robot must not exceed.
  const double vmax = problem.robot.vmax_mps;
  double v = problem.start.v;
  for (size_t k = 0; k < controls.size(); ++k) {
    const double h = problem.node_times[k + 1] - problem.node_times[k];
    double next = v + h * controls[k];
    if (next > vmax && next <= vmax + options().feasibility_tolerance) {
      controls[k] = std::max(umin, (vmax - v) / h);
      next = v + h * controls[k];
      // (vmax - v) / h * h may round to one ulp above vmax - v.
      if (next > vmax && controls[k] > umin) {
        controls[k] = std::nextafter(controls[k], umin);
        next = v + h * controls[k];
      }
    }
    v = next;
  }
  result.trajectory =
      Trajectory::FromControls(problem.node_times, problem.start, std::move(controls));
  result.objective = PlanObjective(problem, result.trajectory);

  const ConstraintViolation violation = EvaluateConstraints(problem, result.trajectory);
  if (!(violation.max() <= options().feasibility_tolerance)) {
    result.status = SolveStatus::kFailed;
    result.message = "plan violates " + violation.Describe();
    result.trajectory = Trajectory{};
  }
  return result;
}

}  // namespace intman

namespace intman {

namespace {

// Every solver by its command-line name, the default first: the one list.
struct NamedSolver {
  const char* name;
  std::unique_ptr<TrajectorySolver> (*make)(SolverOptions);
};
constexpr NamedSolver kSolvers[] = {{"ipm", MakeInteriorPointSolver}, {"ipopt", MakeIpoptSolver}};

}  // namespace

std::vector<std::string> TrajectorySolverNames() {
  std::vector<std::string> names;
  for (const NamedSolver& s : kSolvers) names.emplace_back(s.name);
  return names;
}

std::unique_ptr<TrajectorySolver> MakeSolver(const std::string& name, SolverOptions options) {
  for (const NamedSolver& s : kSolvers)
    if (name == s.name) return s.make(options);
  std::string known;
  for (const NamedSolver& s : kSolvers) known += (known.empty() ? "" : ", ") + std::string(s.name);
  throw std::invalid_argument("unknown solver '" + name + "' (known: " + known + ")");
}

}  // namespace intman
