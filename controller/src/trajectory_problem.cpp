#include "intman/trajectory_problem.hpp"

#include "intman/constraints.hpp"
#include "intman/stopping_distance.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

namespace intman {
namespace {

constexpr double kTimeTol = 1e-9;   // [s] two instants closer than this are the same
constexpr double kStartTol = 1e-9;  // [m/s] slack on the start speed's bounds (3)
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Num(double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", value);
  return buf;
}

// Validate's messages are built only on failure: it runs before every solve.
[[noreturn]] void Fail(const std::string& what) {
  throw std::invalid_argument("trajectory problem: " + what);
}

bool Finite(double value) { return std::isfinite(value); }

// A violation amount: positive part, NaN counted as infinitely violated.
double Excess(double value) {
  if (std::isnan(value)) return kInf;
  return std::max(0.0, value);
}

void Worsen(double& acc, double value) { acc = std::max(acc, Excess(value)); }

}  // namespace

std::string to_string(ProblemKind kind) {
  switch (kind) {
    case ProblemKind::kProvisional:
      return "provisional";
    case ProblemKind::kCoordinated:
      return "coordinated";
  }
  return "unknown";
}

void TrajectoryProblem::Validate() const {
  if (!(node_times.size() >= 2))
    Fail("need at least two plan nodes, got " + std::to_string(node_times.size()));
  for (size_t k = 0; k < node_times.size(); ++k) {
    if (!(Finite(node_times[k]))) Fail("node time " + std::to_string(k) + " is not finite");
    if (k > 0)
      if (!(node_times[k] > node_times[k - 1]))
        Fail("node times must increase, but t_" + std::to_string(k) + " = " + Num(node_times[k]) +
             " <= t_" + std::to_string(k - 1) + " = " + Num(node_times[k - 1]));
  }
  // Bounds (3).
  if (!(Finite(robot.vmax_mps) && robot.vmax_mps > 0))
    Fail("vmax must be positive, got " + Num(robot.vmax_mps));
  if (!(Finite(robot.umin_mps2) && robot.umin_mps2 < 0))
    Fail("umin must be negative, got " + Num(robot.umin_mps2));
  if (!(Finite(robot.umax_mps2) && robot.umax_mps2 > 0))
    Fail("umax must be positive, got " + Num(robot.umax_mps2));
  if (!(Finite(robot.length_m) && robot.length_m > 0))
    Fail("robot length must be positive, got " + Num(robot.length_m));
  if (!(Finite(robot.priority) && robot.priority > 0))
    Fail("priority must be positive, got " + Num(robot.priority));
  if (!(Finite(start.x))) Fail("start position is not finite");
  if (!(Finite(start.v) && start.v >= -kStartTol && start.v <= robot.vmax_mps + kStartTol))
    Fail("start speed " + Num(start.v) + " is outside [0, vmax = " + Num(robot.vmax_mps) + "]");
  for (const LeaderConstraint& leader : leaders) {
    if (!(!leader.trajectory.empty())) Fail("leader trajectory is empty");
    if (!(Finite(leader.length_m) && leader.length_m >= 0))
      Fail("leader length must be non-negative, got " + Num(leader.length_m));
    if (!(leader.trajectory.start_time() <= node_times.front() + kTimeTol))
      Fail("leader trajectory starts at " + Num(leader.trajectory.start_time()) +
           ", after the plan start " + Num(node_times.front()));
    if (std::isnan(leader.active_from_s) || std::isnan(leader.active_until_s) ||
        !(leader.active_from_s <= leader.active_until_s))
      Fail("leader active from " + Num(leader.active_from_s) + " until " +
           Num(leader.active_until_s) + " is not an interval");
  }
  if (!(Finite(stop_line_m))) Fail("stop line is not finite");
  if (stop_line_m != 0.0 && !stop_before_intersection)
    Fail("a stop line at " + Num(stop_line_m) + " without (9) (stop_before_intersection)");
  if (min_wait_time)
    if (!(Finite(*min_wait_time))) Fail("minimum wait time is not finite");
  if (terminal_speed_max_mps)
    if (!(Finite(*terminal_speed_max_mps) && *terminal_speed_max_mps >= 0))
      Fail("terminal speed bound must be non-negative, got " + Num(*terminal_speed_max_mps));
  if (!(Finite(rear_end_check_interval_s) && rear_end_check_interval_s >= 0))
    Fail("rear-end check interval must be non-negative, got " + Num(rear_end_check_interval_s));
  if (rear_end_check_interval_s > 0)
    if (!(horizon_s() / rear_end_check_interval_s <= 1e7))
      Fail("rear-end check interval " + Num(rear_end_check_interval_s) +
           " s is too small for the horizon");
  if (!(Finite(grid_stopping_step_s) && grid_stopping_step_s >= 0))
    Fail("grid stopping step must be non-negative, got " + Num(grid_stopping_step_s));
  if (!(Finite(safety_margin_m) && safety_margin_m >= 0))
    Fail("safety margin must be non-negative, got " + Num(safety_margin_m));
  if (!(Finite(tie_break_weight) && tie_break_weight >= 0))
    Fail("tie-break weight must be non-negative, got " + Num(tie_break_weight));
}

std::vector<double> RearEndCheckTimes(const TrajectoryProblem& problem) {
  CheckTimeScratch scratch;
  std::vector<double> times;
  RearEndCheckTimes(problem, scratch, times);
  return times;
}

void RearEndCheckTimes(const TrajectoryProblem& problem, CheckTimeScratch& scratch,
                       std::vector<double>& times) {
  const auto& nodes = problem.node_times;
  times.assign(nodes.begin() + 1, nodes.end());
  std::vector<double>& merged = scratch.merged;
  const double dt = problem.rear_end_check_interval_s;
  if (dt > 0 && nodes.size() >= 2) {
    const double t0 = nodes.front(), tn = nodes.back();
    std::vector<double>& multiples = scratch.multiples;
    multiples.clear();
    size_t node = 0;  // walks the nodes alongside the (increasing) multiples
    auto m = static_cast<long long>(std::floor(t0 / dt));
    for (;; ++m) {
      const double t = static_cast<double>(m) * dt;
      if (t <= t0 + kTimeTol) continue;
      if (t > tn + kTimeTol) break;
      // Skip instants within the tolerance of a node: the node is kept exactly.
      while (node < nodes.size() && nodes[node] < t - kTimeTol) ++node;
      if (node < nodes.size() && std::abs(nodes[node] - t) <= kTimeTol) continue;
      multiples.push_back(t);
    }
    merged.resize(times.size() + multiples.size());
    std::merge(times.begin(), times.end(), multiples.begin(), multiples.end(), merged.begin());
    times.assign(merged.begin(), merged.end());
  }
  if (!problem.extra_rear_end_check_times.empty()) {
    std::vector<double>& extra = scratch.extra;
    extra.clear();
    for (double t : problem.extra_rear_end_check_times)
      if (nodes.size() >= 2 && t > nodes.front() + kTimeTol && t <= nodes.back() + kTimeTol)
        extra.push_back(t);
    std::sort(extra.begin(), extra.end());
    merged.resize(times.size() + extra.size());
    std::merge(times.begin(), times.end(), extra.begin(), extra.end(), merged.begin());
    times.assign(merged.begin(), merged.end());
  }
  times.erase(std::unique(times.begin(), times.end(),
                          [](double a, double b) { return std::abs(a - b) <= kTimeTol; }),
              times.end());
}

namespace {
// Largest distance covered in `duration` from speed v0 when the speed grows at
// most at rate umax and never exceeds vcap >= v0.
double LargestDistance(double v0, double vcap, double umax, double duration) {
  if (duration <= 0) return 0.0;
  const double t_cap = umax > 0 ? (vcap - v0) / umax : std::numeric_limits<double>::infinity();
  if (duration <= t_cap) return v0 * duration + umax * duration * duration / 2;
  return (v0 + vcap) / 2 * t_cap + vcap * (duration - t_cap);
}
}  // namespace

UpperEnvelope::UpperEnvelope(const TrajectoryProblem& p)
    : t0_(p.node_times.front()),
      x0_(p.start.x),
      v0_(std::max(p.start.v, 0.0)),
      vcap_(std::max(v0_, p.robot.vmax_mps)),
      umax_(std::max(p.robot.umax_mps2, 0.0)),
      to_stop_(1.0 / (2 * -p.robot.umin_mps2)),
      waits_(MinWaitPoint(p).has_value()),
      tau_(waits_ ? std::min(*p.min_wait_time, p.node_times.back()) : 0.0),
      v_tau_(waits_ ? VMaxAt(tau_) : 0.0) {}

double UpperEnvelope::VMaxAt(double t) const {
  return std::min(vcap_, v0_ + umax_ * std::max(t - t0_, 0.0));
}

ReachEnvelope UpperEnvelope::At(double t) const {
  ReachEnvelope e;
  e.v_max = VMaxAt(t);
  e.x_max = x0_ + LargestDistance(v0_, vcap_, umax_, t - t0_);
  if (waits_) {
    if (t <= tau_) {
      e.x_max = std::min(e.x_max, 0.0);
      e.stop_max = std::min(e.x_max + e.v_max * e.v_max * to_stop_, v_tau_ * v_tau_ * to_stop_);
      return e;
    }
    e.x_max = std::min(e.x_max, LargestDistance(v_tau_, vcap_, umax_, t - tau_));
  }
  e.stop_max = e.x_max + e.v_max * e.v_max * to_stop_;
  return e;
}

ReachEnvelope UpperEnvelopeAt(const TrajectoryProblem& p, double t) {
  return UpperEnvelope(p).At(t);
}

double ReachBound(const TrajectoryProblem& p) {
  const double tn = p.node_times.back();
  double bound = UpperEnvelopeAt(p, tn).x_max;
  for (const LeaderConstraint& leader : p.leaders)
    if (leader.ActiveAt(tn)) bound = std::min(bound, leader.trajectory.At(tn).x - leader.length_m);
  return bound;
}

double PlanObjective(const TrajectoryProblem& problem, const Trajectory& trajectory) {
  const auto& t = trajectory.node_times();
  const auto& x = trajectory.x();
  const auto& v = trajectory.v();
  const auto& u = trajectory.u();
  if (t.size() < 2) return 0.0;
  // Exact integral of x(t) - x_0 over each piecewise-constant-u step:
  //   ∫_step x = h x_k + h^2 v_k / 2 + h^3 u_k / 6.
  double area = 0.0;
  for (size_t k = 0; k + 1 < t.size(); ++k) {
    const double h = t[k + 1] - t[k];
    area += h * (x[k] - x.front()) + h * h * v[k] / 2 + h * h * h * u[k] / 6;
  }
  const double horizon = t.back() - t.front();
  return (x.back() - x.front()) + problem.tie_break_weight / horizon * area;
}

double ConstraintViolation::max() const {
  double worst = 0.0;
  for (double value : {dynamics, bounds, rear_end, stop_line, min_wait, initial_state})
    Worsen(worst, value);
  return worst;
}

std::string ConstraintViolation::Describe() const {
  struct Item {
    double value;
    const char* what;
    const char* unit;
  };
  const Item items[] = {{dynamics, "dynamics (2)", " (m or m/s)"},
                        {bounds, "bounds (3)", " (m/s or m/s^2)"},
                        {rear_end, "rear-end (6)", " m"},
                        {stop_line, "stop before intersection (9)", " m^2/s^2"},
                        {min_wait, "minimum wait x(tau) <= 0 (12)", " m"},
                        {initial_state, "initial state", " (m or m/s)"}};
  const Item* worst = nullptr;
  for (const auto& item : items)
    if (Excess(item.value) > 0 && (!worst || Excess(item.value) > Excess(worst->value)))
      worst = &item;
  if (!worst) return "no constraint";
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s by %.3g%s", worst->what, Excess(worst->value), worst->unit);
  return buf;
}

ConstraintViolation EvaluateConstraints(const TrajectoryProblem& problem,
                                        const Trajectory& trajectory) {
  EvaluationScratch scratch;
  return EvaluateConstraints(problem, trajectory, scratch);
}

ConstraintViolation EvaluateConstraints(const TrajectoryProblem& problem,
                                        const Trajectory& trajectory, EvaluationScratch& scratch) {
  ConstraintViolation out;
  const auto& nodes = problem.node_times;
  const auto& t = trajectory.node_times();
  // The trajectory must live on the problem's nodes.
  if (trajectory.empty() || t.size() != nodes.size()) {
    out.dynamics = kInf;
    return out;
  }
  for (size_t k = 0; k < t.size(); ++k)
    if (!(std::abs(t[k] - nodes[k]) <= kTimeTol)) {
      out.dynamics = kInf;
      return out;
    }
  const auto& x = trajectory.x();
  const auto& v = trajectory.v();
  const auto& u = trajectory.u();
  const auto& robot = problem.robot;
  const double brake = -robot.umin_mps2;  // |umin|

  Worsen(out.initial_state, std::abs(x.front() - problem.start.x));
  Worsen(out.initial_state, std::abs(v.front() - problem.start.v));

  // Dynamics (2) with each step's own length.
  for (size_t k = 0; k + 1 < nodes.size(); ++k) {
    const double h = nodes[k + 1] - nodes[k];
    Worsen(out.dynamics, std::abs(x[k + 1] - (x[k] + h * v[k] + h * h * u[k] / 2)));
    Worsen(out.dynamics, std::abs(v[k + 1] - (v[k] + h * u[k])));
  }
  // Bounds (3): v at the nodes (v is linear inside a step), u on every step.
  for (double vk : v) {
    Worsen(out.bounds, -vk);
    Worsen(out.bounds, vk - robot.vmax_mps);
  }
  if (problem.terminal_speed_max_mps)
    Worsen(out.bounds, v.back() - *problem.terminal_speed_max_mps);
  for (double uk : u) {
    Worsen(out.bounds, robot.umin_mps2 - uk);
    Worsen(out.bounds, uk - robot.umax_mps2);
  }
  // Rear-end safety (6) at every check instant, both inequalities.
  for (const LeaderConstraint& leader : problem.leaders) {
    const double length = leader.length_m;
    const double grid_h = problem.grid_stopping_step_s;
    const std::vector<double>& times = scratch.times;
    RearEndCheckTimes(problem, scratch.check, scratch.times);
    const std::vector<RobotState>& mine = scratch.mine;
    const std::vector<RobotState>& lead_states = scratch.lead;
    trajectory.SampleAt(times, scratch.mine);
    leader.trajectory.SampleAt(times, scratch.lead);
    size_t node = 0;
    for (size_t i = 0; i < times.size(); ++i) {
      const double tc = times[i];
      while (node < nodes.size() && nodes[node] < tc) ++node;
      if (!leader.ActiveAt(tc)) continue;
      const RobotState me = mine[i];
      const RobotState lead = lead_states[i];
      const bool at_node = node < nodes.size() && nodes[node] == tc;
      const double my_stop = grid_h > 0 && at_node
                                 ? GridStoppingDistance(me.v, grid_h, robot.umin_mps2)
                                 : me.v * me.v / (2 * brake);
      Worsen(out.rear_end, me.x - (lead.x - length));
      Worsen(out.rear_end, (me.x + my_stop) - (lead.x + lead.v * lead.v / (2 * brake) - length));
    }
  }
  // (9): v_k^2 <= 2|umin| (line - x_k) at nodes k >= 1 (line: stop_line_m).
  // With a grid stopping step: x_k + D_h(v_k) <= line, reported in the same unit.
  if (problem.stop_before_intersection)
    for (size_t k = 1; k < nodes.size(); ++k) {
      const double stop =
          problem.grid_stopping_step_s > 0
              ? GridStoppingDistance(v[k], problem.grid_stopping_step_s, robot.umin_mps2)
              : v[k] * v[k] / (2 * brake);
      Worsen(out.stop_line, 2 * brake * (x[k] - problem.stop_line_m + stop));
    }
  // Minimum wait of (12): x(τ) <= 0, exactly at τ, when t_0 < τ <= t_N.
  if (problem.min_wait_time) {
    const double tau = *problem.min_wait_time;
    if (tau > nodes.front() && tau <= nodes.back() + kTimeTol)
      Worsen(out.min_wait, trajectory.At(std::min(tau, nodes.back())).x);
  }
  return out;
}

}  // namespace intman
