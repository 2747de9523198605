#include "intman/constraints.hpp"

#include "intman/stopping_distance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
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
  RearEndScratch scratch;
  std::vector<RearEndPoint> out;
  RearEndPoints(problem, scratch, out);
  return out;
}

void RearEndPoints(const TrajectoryProblem& problem, RearEndScratch& scratch,
                   std::vector<RearEndPoint>& out) {
  out.clear();
  if (problem.leaders.empty()) return;
  const double brake = -problem.robot.umin_mps2;  // |umin|
  const std::vector<double>& times = scratch.times;
  const std::vector<RobotState>& lead = scratch.lead;
  RearEndCheckTimes(problem, scratch.check, scratch.times);
  const auto& nodes = problem.node_times;
  out.reserve(times.size());
  size_t k = 0;  // walks the steps alongside the (increasing) instants
  constexpr double kNone = std::numeric_limits<double>::infinity();
  for (const double t : times) {
    RearEndPoint p;
    p.t = t;
    // As LocatePlanPoint: a node within the tolerance, else the step holding t.
    while (k + 1 < nodes.size() && nodes[k + 1] <= t + kTimeTol) ++k;
    if (std::abs(nodes[k] - t) <= kTimeTol)
      p.point = {static_cast<int>(k), 0.0};
    else
      p.point = {static_cast<int>(k), t - nodes[k]};
    p.x_limit_m = kNone;
    p.stop_limit_m = kNone;
    out.push_back(p);
  }
  // (6) against every leader is (6) against the smallest of their limits.
  for (const LeaderConstraint& leader : problem.leaders) {
    const double length = leader.length_m;
    leader.trajectory.SampleAt(times, scratch.lead);
    for (size_t i = 0; i < times.size(); ++i) {
      if (!leader.ActiveAt(times[i])) continue;
      RearEndPoint& p = out[i];
      p.x_limit_m = std::min(p.x_limit_m, lead[i].x - length);  // (6), first
      p.stop_limit_m =
          std::min(p.stop_limit_m, lead[i].x + lead[i].v * lead[i].v / (2 * brake) - length);
    }
  }
  // An instant at which no leader binds has no row.
  out.erase(std::remove_if(out.begin(), out.end(),
                           [](const RearEndPoint& p) { return p.x_limit_m == kNone; }),
            out.end());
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

std::vector<ConstraintRow> ProblemRows(const TrajectoryProblem& problem) {
  RowScratch scratch;
  std::vector<ConstraintRow> rows;
  ProblemRows(problem, scratch, rows);
  return rows;
}

void ProblemRows(const TrajectoryProblem& problem, RowScratch& scratch,
                 std::vector<ConstraintRow>& rows) {
  const double margin = problem.safety_margin_m;
  const double grid_h = problem.grid_stopping_step_s;
  // With a grid stopping step the nodes use D_h(v) = max over affine pieces
  // (stopping_distance.hpp): one linear row per piece.
  const std::vector<AffinePiece>& pieces = scratch.pieces;
  if (grid_h > 0)
    GridStoppingPieces(problem.robot.vmax_mps, grid_h, problem.robot.umin_mps2, scratch.pieces);
  else
    scratch.pieces.clear();
  rows.clear();
  const std::vector<RearEndPoint>& rear_end = scratch.points;
  RearEndPoints(problem, scratch.rear_end, scratch.points);
  rows.reserve(rear_end.size() * (pieces.size() + 1) +
               static_cast<size_t>(problem.num_steps()) * (pieces.size() + 1) + 1);
  using enum RowSource;
  using enum RowForm;
  // (6), both inequalities, at every check instant.
  for (const RearEndPoint& q : rear_end) {
    const double stop_upper = q.stop_limit_m - margin;
    rows.push_back({kRearEnd, kPosition, q.point, q.x_limit_m - margin});
    if (grid_h > 0 && q.point.at_node()) {
      for (const AffinePiece& piece : pieces)
        rows.push_back({kRearEnd, kAffine, q.point, stop_upper - piece.offset, piece.slope});
    } else {
      rows.push_back({kRearEnd, kStopping, q.point, stop_upper});
    }
  }
  // (9) at the nodes k >= 1: x_k + v_k^2 / (2|umin|) <= line - margin, or on
  // the grid x_k + D_h(v_k) <= line - margin (line: the stop line, 0 but for N1).
  if (problem.stop_before_intersection) {
    const double line = problem.stop_line_m;
    for (int k = 1; k <= problem.num_steps(); ++k) {
      if (grid_h > 0) {
        for (const AffinePiece& piece : pieces)
          rows.push_back({kStopLine, kAffine, {k, 0.0}, line - piece.offset - margin, piece.slope});
      } else {
        rows.push_back({kStopLine, kStopping, {k, 0.0}, line - margin});
      }
    }
  }
  // Minimum wait of (12): x(τ) <= -margin, exactly at τ.
  if (const auto q = MinWaitPoint(problem)) rows.push_back({kMinWait, kPosition, *q, -margin});
}

}  // namespace intman
