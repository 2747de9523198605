#pragma once
// One solver checked against another on the same trajectory problem: the
// acceptance test of a fast solver against the reference (docs/design.md §6.5: same
// objective to 1e-6 relative, every constraint to 1e-9).
#include <string>

#include "intman/trajectory_problem.hpp"
#include "intman/trajectory_solver.hpp"

namespace intman {

struct SolverComparison {
  SolveResult reference;
  SolveResult candidate;
  // Both optimal: |J_c - J_r| / max(1, |J_r|).
  double objective_rel_diff = 0.0;
  // Worst violation of any constraint by the candidate's plan (EvaluateConstraints).
  double candidate_violation = 0.0;
  // Largest difference of the two plans at the nodes [m], [m/s].
  double max_x_diff_m = 0.0;
  double max_v_diff_mps = 0.0;
  bool both_optimal() const { return reference.ok() && candidate.ok(); }
  // The statuses agree and, when optimal, the objective and constraints meet the bars.
  bool Agrees(double objective_rel_tol = 1e-6, double constraint_tol = 1e-9) const;
  // The reference is beaten: it failed, or found a lower objective (beyond the
  // tolerance), while the candidate's plan meets every constraint (checked
  // independently by EvaluateConstraints). For a convex problem the reference
  // then did not find the optimum.
  bool ReferenceBeaten(double objective_rel_tol = 1e-6, double constraint_tol = 1e-9) const;
};

SolverComparison CompareSolvers(const TrajectoryProblem& problem, const TrajectorySolver& reference,
                                const TrajectorySolver& candidate);

}  // namespace intman
