#include "intman/constraints.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace intman {
namespace {
constexpr double kTimeTol = 1e-9;  // [s]
}  // namespace

PlanPoint LocatePlanPoint(const std::vector<double>& node_times, double t) {
  if (node_times.empty() || !(t >= node_times.front() - kTimeTol) ||
      !(t <= node_times.back() + kTimeTol))
    throw std::invalid_argument("plan point " + std::to_string(t) + " s lies outside the plan");
  // Nearest node within the tolerance: the point is that node.
  const auto it = std::lower_bound(node_times.begin(), node_times.end(), t - kTimeTol);
  if (it != node_times.end() && std::abs(*it - t) <= kTimeTol)
    return {static_cast<int>(it - node_times.begin()), 0.0};
  // Otherwise t lies strictly inside step k: t_k < t < t_{k+1}.
  const auto next = std::upper_bound(node_times.begin(), node_times.end(), t);
  const int k = static_cast<int>(next - node_times.begin()) - 1;
  return {k, t - node_times[static_cast<size_t>(k)]};
}

std::vector<RearEndPoint> RearEndPoints(const TrajectoryProblem& problem) {
  std::vector<RearEndPoint> out;
  if (!problem.leader) return out;
  const double brake = -problem.robot.umin_mps2;  // |umin|
  const double length = problem.leader->length_m;
  const std::vector<double> times = RearEndCheckTimes(problem);
  const std::vector<RobotState> lead = problem.leader->trajectory.SampleAt(times);
  const auto& nodes = problem.node_times;
  out.reserve(times.size());
  size_t k = 0;  // walks the steps alongside the (increasing) instants
  for (size_t i = 0; i < times.size(); ++i) {
    const double t = times[i];
    RearEndPoint p;
    p.t = t;
    // As LocatePlanPoint: a node within the tolerance, else the step holding t.
    while (k + 1 < nodes.size() && nodes[k + 1] <= t + kTimeTol) ++k;
    if (std::abs(nodes[k] - t) <= kTimeTol)
      p.point = {static_cast<int>(k), 0.0};
    else
      p.point = {static_cast<int>(k), t - nodes[k]};
    p.x_limit_m = lead[i].x - length;                                           // (6), first
    p.stop_limit_m = lead[i].x + lead[i].v * lead[i].v / (2 * brake) - length;  // (6), second
    out.push_back(p);
  }
  return out;
}

std::optional<PlanPoint> MinWaitPoint(const TrajectoryProblem& problem) {
  if (!problem.min_wait_time) return std::nullopt;
  const double tau = *problem.min_wait_time;
  if (!(tau > problem.node_times.front())) return std::nullopt;  // ignored when τ <= t_0
  if (tau > problem.node_times.back() + kTimeTol) return std::nullopt;
  return LocatePlanPoint(problem.node_times, std::min(tau, problem.node_times.back()));
}

bool MinWaitBeyondHorizon(const TrajectoryProblem& problem) {
  return problem.min_wait_time && *problem.min_wait_time > problem.node_times.back() + kTimeTol;
}

}  // namespace intman
