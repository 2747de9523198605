#include "intman/trajectory_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

#include "intman/constraints.hpp"
#include "intman/rear_end.hpp"
#include "intman/stopping_distance.hpp"

namespace intman {

// What a solve works in besides its result, kept from solve to solve so that
// a solve no larger than an earlier one allocates nothing (docs/design.md §6.2).
struct TrajectorySolver::Scratch {
  std::vector<double> controls;                 // the plan's u_0..u_{N-1}
  std::vector<double> pinned;                   // those of the pinned steps
  std::vector<RearEndPoint> points;             // PinnedSteps' rear-end points,
  RearEndScratch rear_end;                      // and where they are found
  TrajectoryProblem rest;                       // the problem after the pinned steps
  std::vector<LeaderConstraint> spare_leaders;  // rest's leaders' arrays while it has fewer
  Trajectory braking;                           // the plan of the pinned steps
  EvaluationScratch evaluation;                 // the re-check of every constraint
};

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
// waiting at the stop line, or behind a leader that waits there. It is written
// to `plan` (its controls to `controls`), and true returned, when it meets every
// constraint; an interior-point solver has no interior there.
bool PinnedProvisionalPlan(const TrajectoryProblem& p, std::vector<double>& controls,
                           EvaluationScratch& evaluation, Trajectory& plan) {
  if (!p.stop_before_intersection || p.grid_stopping_step_s <= 0) return false;
  const double umin = p.robot.umin_mps2;
  const double at_start = p.start.x + GridStoppingDistance(p.start.v, p.grid_stopping_step_s, umin);
  double bound = p.stop_line_m;
  for (const LeaderConstraint& leader : p.leaders) {
    if (!leader.ActiveAt(p.node_times.back())) continue;
    const RobotState lead = leader.trajectory.At(p.node_times.back());
    bound = std::min(bound, lead.x + StoppingDistance(lead.v, umin) - leader.length_m);
  }
  if (at_start < bound - p.safety_margin_m - 1e-12) return false;
  GridBrakingControls(p.node_times, p.start, umin, controls);
  plan.AssignFromControls(p.node_times, p.start, controls);
  return !(EvaluateConstraints(p, plan, evaluation).max() > 1e-9);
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
// cannot handle; they are taken out of the problem (AppendPinnedControls), which
// does not change its optimum. `scratch` and `points` hold the rear-end points.
int PinnedSteps(const TrajectoryProblem& p, RearEndScratch& scratch,
                std::vector<RearEndPoint>& points) {
  if (p.start.v > kAtRestSpeed) return 0;
  const double h0 = p.node_times[1] - p.node_times[0];
  const double at_rest = p.start.x + p.start.v * h0 / 2 + kPinnedTolerance;
  // (9), tightened: x_k <= line - margin for a robot at rest, at every node.
  if (p.stop_before_intersection && p.stop_line_m - p.safety_margin_m <= at_rest)
    return p.num_steps();
  // The minimum wait of (12), tightened: x(τ) <= -margin. A robot at rest
  // already there (the previous plan left it within rounding of that point)
  // cannot move before τ: every step up to the one that holds τ is pinned. The
  // tightened problem itself may be infeasible by that rounding (x never
  // decreases), while the plan that waits keeps x(τ) <= 0.
  int waits = 0;
  if (const auto q = MinWaitPoint(p); q && -p.safety_margin_m <= at_rest)
    waits = q->step + (q->at_node() ? 0 : 1);
  if (p.leaders.empty()) return waits;
  RearEndPoints(p, scratch, points);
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

// The controls of the pinned steps, appended to u: brake to rest in the
// first, then wait.
void AppendPinnedControls(const TrajectoryProblem& p, int pinned, std::vector<double>& u) {
  const size_t first = u.size();
  u.resize(first + static_cast<size_t>(pinned), 0.0);
  if (pinned > 0) u[first] = -p.start.v / (p.node_times[1] - p.node_times[0]);
}

// to = from in to's storage: the leaders' arrays move to `spare` and back
// rather than being freed when a problem with fewer leaders comes between two
// with more.
void AssignKeepingStorage(TrajectoryProblem& to, std::vector<LeaderConstraint>& spare,
                          const TrajectoryProblem& from) {
  while (to.leaders.size() > from.leaders.size()) {
    spare.push_back(std::move(to.leaders.back()));
    to.leaders.pop_back();
  }
  while (to.leaders.size() < from.leaders.size() && !spare.empty()) {
    to.leaders.push_back(std::move(spare.back()));
    spare.pop_back();
  }
  to = from;
}

// A result as a fresh SolveResult is, its storage kept.
void ResetOutcome(SolveResult& r) {
  r.status = SolveStatus::kFailed;
  r.message.clear();
  r.trajectory.Clear();
  r.objective = 0.0;
  r.iterations = 0;
  r.solve_time_s = 0.0;
}

// Clips rounding-level excursions of the controls beyond the bounds (3).
void ClipControls(const TrajectoryProblem& problem, double feasibility_tolerance,
                  std::vector<double>& controls) {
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
    if (next > vmax && next <= vmax + feasibility_tolerance) {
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
}

double SecondsSince(std::chrono::steady_clock::time_point begin) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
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

TrajectorySolver::TrajectorySolver(SolverOptions options) : options_(options) {}

TrajectorySolver::~TrajectorySolver() = default;

void TrajectorySolver::SolveWithPinnedSteps(const TrajectoryProblem& problem, Scratch& s,
                                            SolveResult& result) const {
  // What is left after the pinned steps may have pinned steps of its own (a
  // robot that waits for τ, then for its leader): taken out in turn.
  const TrajectoryProblem* current = &problem;
  s.pinned.clear();
  while (true) {
    const int pinned = PinnedSteps(*current, s.rear_end, s.points);
    if (pinned == 0) break;
    const size_t first = s.pinned.size();
    AppendPinnedControls(*current, pinned, s.pinned);
    if (pinned == current->num_steps()) {
      result.status = SolveStatus::kOptimal;
      result.message.assign("at rest behind its leader for the whole horizon");
      s.controls.assign(s.pinned.begin(), s.pinned.end());
      return;
    }
    // The rest starts where the pinned steps leave the robot.
    const auto steps = static_cast<size_t>(pinned);
    s.braking.AssignFromControls(std::span(current->node_times).first(steps + 1), current->start,
                                 std::span(s.pinned).subspan(first));
    const RobotState start = s.braking.At(current->node_times[steps]);
    if (current != &s.rest) AssignKeepingStorage(s.rest, s.spare_leaders, *current);
    s.rest.start = start;
    s.rest.node_times.erase(s.rest.node_times.begin(), s.rest.node_times.begin() + pinned);
    current = &s.rest;
  }
  SolveWithRearEndGeneration(*current, s, result);
  if (s.pinned.empty() || !result.ok() ||
      static_cast<int>(s.controls.size()) != current->num_steps())
    return;
  s.controls.insert(s.controls.begin(), s.pinned.begin(), s.pinned.end());
}

void TrajectorySolver::SolveWithRearEndGeneration(const TrajectoryProblem& problem, Scratch& s,
                                                  SolveResult& result) const {
  const auto solve = [&](const TrajectoryProblem& p) {
    ResetOutcome(result);
    s.controls.clear();
    DoSolve(p, result, s.controls);
  };
  if (problem.leaders.empty() || problem.rear_end_check_interval_s <= 0 ||
      GeneratesRearEndInstants())
    return solve(problem);
  // Only for solvers that do not generate the instants themselves (Ipopt),
  // which allocate in any case.
  constexpr int kMaxRounds = 8;
  const std::vector<double> all_times = RearEndCheckTimes(problem);
  // An instant joins when the plan breaks its tightened constraint there.
  const double threshold = problem.safety_margin_m - 1e-9;
  TrajectoryProblem relaxed = problem;
  relaxed.rear_end_check_interval_s = 0.0;
  int iterations = 0;
  for (int round = 0; round < kMaxRounds; ++round) {
    solve(relaxed);
    iterations += result.iterations;
    result.iterations = iterations;
    if (!result.ok() || static_cast<int>(s.controls.size()) != problem.num_steps()) return;
    const Trajectory plan = Trajectory::FromControls(problem.node_times, problem.start, s.controls);
    const std::vector<double> imposed = RearEndCheckTimes(relaxed);
    std::vector<double> added;
    for (double t : all_times) {
      if (std::binary_search(imposed.begin(), imposed.end(), t)) continue;
      double slack = std::numeric_limits<double>::infinity();
      for (const LeaderConstraint& leader : problem.leaders)
        if (leader.ActiveAt(t))
          slack = std::min(slack, RearEndSlack(plan.At(t), leader.trajectory.At(t), leader.length_m,
                                               problem.robot.umin_mps2));
      if (slack < threshold) added.push_back(t);
    }
    if (added.empty()) return;
    relaxed.extra_rear_end_check_times.insert(relaxed.extra_rear_end_check_times.end(),
                                              added.begin(), added.end());
  }
  solve(problem);
  result.iterations += iterations;
}

SolveResult TrajectorySolver::Solve(const TrajectoryProblem& problem) const {
  SolveResult result;
  Solve(problem, result);
  return result;
}

SolveResult& TrajectorySolver::Solve(const TrajectoryProblem& problem, SolveResult& result) const {
  std::unique_lock lock(scratch_mutex_, std::try_to_lock);
  if (!lock.owns_lock()) {
    Scratch own;
    SolveIn(problem, own, result);
    return result;
  }
  if (!scratch_) scratch_ = std::make_unique<Scratch>();
  SolveIn(problem, *scratch_, result);
  return result;
}

void TrajectorySolver::SolveIn(const TrajectoryProblem& problem, Scratch& s,
                               SolveResult& result) const {
  ResetOutcome(result);
  try {
    problem.Validate();
  } catch (const std::invalid_argument& e) {
    result.message = std::string("invalid problem: ") + e.what();
    return;
  }
  // (12) with τ past the horizon: the robot cannot enter by t_N, whatever it does.
  if (MinWaitBeyondHorizon(problem)) {
    result.status = SolveStatus::kInfeasible;
    result.message = "minimum wait time lies beyond the plan horizon";
    return;
  }

  const auto begin = std::chrono::steady_clock::now();
  if (PinnedProvisionalPlan(problem, s.controls, s.evaluation, result.trajectory)) {
    // The only feasible plan, so the optimum (see PinnedProvisionalPlan).
    result.status = SolveStatus::kOptimal;
    result.objective = PlanObjective(problem, result.trajectory);
    result.message.assign("unique feasible plan: grid braking");
    result.solve_time_s = SecondsSince(begin);
    return;
  }
  try {
    SolveWithPinnedSteps(problem, s, result);
  } catch (const std::exception& e) {
    ResetOutcome(result);
    result.message = name() + " threw: " + e.what();
  }
  result.solve_time_s = SecondsSince(begin);
  if (!result.ok()) {
    result.trajectory.Clear();
    if (result.message.empty()) result.message = name() + " returned " + to_string(result.status);
    return;
  }
  RebuildPlan(problem, s, result);
}

void TrajectorySolver::RebuildPlan(const TrajectoryProblem& problem, Scratch& s,
                                   SolveResult& result) const {
  std::vector<double>& controls = s.controls;
  if (static_cast<int>(controls.size()) != problem.num_steps()) {
    result.status = SolveStatus::kFailed;
    result.message = name() + " returned " + std::to_string(controls.size()) + " controls for " +
                     std::to_string(problem.num_steps()) + " steps";
    result.trajectory.Clear();
    return;
  }
  ClipControls(problem, options().feasibility_tolerance, controls);
  result.trajectory.AssignFromControls(problem.node_times, problem.start, controls);
  result.objective = PlanObjective(problem, result.trajectory);

  const ConstraintViolation violation =
      EvaluateConstraints(problem, result.trajectory, s.evaluation);
  if (!(violation.max() <= options().feasibility_tolerance)) {
    result.status = SolveStatus::kFailed;
    result.message = "plan violates " + violation.Describe();
    result.trajectory.Clear();
  }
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
