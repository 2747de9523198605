#pragma once
// A certified upper bound on combined optimization (paper problem (11),
// docs/design.md §5.6): a mixed-integer linear relaxation of (11) over all of V_p(k),
// solved to global optimality by CBC's branch and bound, whose optimum is at
// least Σ J of every outcome that combined or bestseq can return.
//
// The set it relaxes. An outcome of a coordinated phase schedules a set S of
// V_p (on each lane a front part of its queue: a robot is scheduled only if
// its leader in V_p is) in some crossing order, with plans on the grid of
// kT_c over T_h that meet each robot's problem (12) as the controller poses
// it: the dynamics (2), the bounds (3), (6) behind its leader (of V_s: a fixed
// plan; of S: a plan of the outcome), v_N no faster than the leader's at t_N,
// x(τ) <= 0 for τ from V_s's planned exits, the exit x_N >= w + L, and (4)
// between any two robots of S on conflicting lanes: the later one is still
// before the stop line when the earlier one has left. Its value is Σ_{i∈S} J_i.
//
// The relaxation, each step of which keeps every outcome feasible (so its
// optimum is an upper bound; the README gives the argument at length):
//   - one binary s_i per robot (i ∈ S), s_i <= s_leader; the value is Σ y_i
//     with y_i <= J_i and y_i <= J_max,i s_i (J_i >= 0 since x never decreases);
//     every row of robot i except (2) and (3) holds only when s_i = 1 (big-M
//     from the variables' bounds);
//   - (6) is imposed at the plan nodes only, with the follower's convex v_i^2
//     replaced by tangents (each below v_i^2) and the leader's concave -v_j^2
//     by the secant -vmax_j v_j (below it on [0, vmax_j]);
//   - (4) is imposed at check instants c (every check_step_s from kT_c, and
//     the nodes): e_{i,c} = 0 forces x_i(c) <= 0 (not yet entered), f_{i,c} = 1
//     forces x_i(c) >= w_i + L_i (left); one binary o_ij per conflicting pair
//     picks who goes first, and then e_{later,c} <= f_{earlier,c}. Any outcome
//     meets this with e = [x(c) > 0], f = [x(c) >= w + L] (x never decreases);
//   - every inequality is loosened by slack_m (1e-6 m), far above the
//     tolerances to which plans and CBC meet them.
// The bound reported is CBC's best possible objective (its proven bound, also
// when the search stops at its time limit), not its incumbent; where CBC
// wrongly declares the relaxation infeasible (it never is: scheduling nobody
// is feasible), the optimum of its LP relaxation, which is a bound as well.
//
// This file shares the controller's problem statement (CoordinatedProblem and
// its rows) but none of the solvers.
#include <string>
#include <vector>

#include "intman/coordination_state.hpp"
#include "intman/precedence_policy.hpp"
#include "intman/sequential_optimizer.hpp"

namespace intman {

struct BoundSettings {
  double check_step_s = 0.25;   // spacing of the check instants of (4) [s]
  int tangent_points = 8;       // tangents of v^2, evenly spaced on [0, vmax]
  double slack_m = 1e-6;        // every row loosened by this [m]
  double time_limit_s = 120.0;  // CBC's limit; the bound stays valid when it is hit [s]
};

struct CertifiedBound {
  bool solved = false;          // CBC ran and returned a bound
  bool proven_optimal = false;  // the search closed: bound = the relaxation's optimum
                                // (false: CBC's time limit, or the LP fallback)
  double upper_bound = 0.0;     // on Σ J over V_p [m]
  double incumbent = 0.0;       // the relaxation's best solution found [m]
  int binaries = 0, columns = 0, rows = 0;
  int nodes = 0;  // branch-and-bound nodes
  double solve_time_s = 0.0;
  std::string message;  // why not solved
};

// The bound for V_p = `pending` (lane order, front first) at t = kT_c over the
// horizon T_h, against `world` (V_s's plans, none of V_p's).
CertifiedBound CertifiedUpperBound(const SequentialOptimizer& optimizer, const PlanningWorld& world,
                                   double t, double horizon_s,
                                   const std::vector<PendingRobot>& pending,
                                   const BoundSettings& settings = {});

}  // namespace intman
