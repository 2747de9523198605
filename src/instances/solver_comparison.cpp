#include "instances/solver_comparison.hpp"

#include <algorithm>
#include <cmath>

namespace intman {

bool SolverComparison::Agrees(double objective_rel_tol, double constraint_tol) const {
  if (reference.ok() != candidate.ok()) return false;
  if (!both_optimal()) return true;
  return objective_rel_diff <= objective_rel_tol && candidate_violation <= constraint_tol;
}

bool SolverComparison::ReferenceBeaten(double objective_rel_tol, double constraint_tol) const {
  if (!candidate.ok() || !(candidate_violation <= constraint_tol)) return false;
  if (!reference.ok()) return true;
  return (candidate.objective - reference.objective) /
             std::max(1.0, std::abs(reference.objective)) >
         objective_rel_tol;
}

SolverComparison CompareSolvers(const TrajectoryProblem& problem, const TrajectorySolver& reference,
                                const TrajectorySolver& candidate) {
  SolverComparison c;
  c.reference = reference.Solve(problem);
  c.candidate = candidate.Solve(problem);
  if (c.candidate.ok())
    c.candidate_violation = EvaluateConstraints(problem, c.candidate.trajectory).max();
  if (!c.both_optimal()) return c;
  c.objective_rel_diff = std::abs(c.candidate.objective - c.reference.objective) /
                         std::max(1.0, std::abs(c.reference.objective));
  const auto& xr = c.reference.trajectory.x();
  const auto& xc = c.candidate.trajectory.x();
  const auto& vr = c.reference.trajectory.v();
  const auto& vc = c.candidate.trajectory.v();
  for (size_t k = 0; k < xr.size() && k < xc.size(); ++k) {
    c.max_x_diff_m = std::max(c.max_x_diff_m, std::abs(xr[k] - xc[k]));
    c.max_v_diff_mps = std::max(c.max_v_diff_mps, std::abs(vr[k] - vc[k]));
  }
  return c;
}

}  // namespace intman
