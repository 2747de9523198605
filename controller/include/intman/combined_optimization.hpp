#pragma once
// Combined optimization (paper problem (11), docs/design.md §5.5): the coordinated
// phase of several robots of V_p(k) planned jointly, for one crossing order
// of them, as one NLP solved by Ipopt with exact derivatives.
//
// For an order σ of the robots S (each lane's robots front first), with
// variables x, v, u of every robot on the plan grid of kT_c over T_h and one
// time T_j per robot j that a later robot of σ waits for:
//   max  Σ_{i∈S} J_i                                   (J of trajectory_problem.hpp)
//   s.t. (2), (3) for every robot;
//        each robot's rows of (12) that involve V_s only: (6) behind a leader
//          of V_s, and x_i(τ_i) <= 0 for τ_i from V_s's exits;
//        (6) between a follower and a leader both in S, at the same check
//          instants as (12), and v_i(t_N) <= v_j(t_N) (both plans end at t_N);
//        x_i(t_N) >= w_i + L_i (each robot of S leaves within the horizon);
//        (4) in the order σ: x_j(T_j) >= w_j + L_j (j has left by T_j) and
//          x_i(T_j) <= 0 for every later robot i of σ on a lane in conflict.
// It is a difference-of-convex problem (the leader's -v_j^2 in (6)), solved
// locally from a start the caller gives (the sequential plans of σ, which are
// feasible). Every inequality is tightened by the margin, so that the plans
// rebuilt from the controls meet the untightened (12) of each robot: the
// caller checks them (SequentialOptimizer::VerifyJointPlans) before use.
#include <optional>
#include <string>
#include <vector>

#include "intman/coordination_state.hpp"
#include "intman/sequential_optimizer.hpp"
#include "intman/trajectory.hpp"
#include "intman/trajectory_problem.hpp"

namespace intman {

struct JointRobot {
  // Its problem (12) against V_s alone (SequentialOptimizer::CoordinatedProblem
  // on the world before V_p): start, grid, bounds, τ from V_s, and the leader
  // when that is of V_s. Every robot's grid must be the same.
  TrajectoryProblem problem;
  // Its leader's position in the set, when the leader is planned jointly too;
  // then problem.leaders and problem.terminal_speed_max_mps are not used.
  std::optional<int> leader_in_set;
  double leader_length_m = 0.0;  // L_j plus the lane's rear-end clearance [m]
  double exit_x_m = 0.0;         // w + L: where it has left the intersection [m]
  // Positions in the set of the robots it waits for by (4): those before it
  // in σ on a lane in conflict with its own.
  std::vector<int> waits_for;
  Trajectory start;  // the initial guess (its sequential plan on the grid)
};

struct JointSolution {
  bool solved = false;            // Ipopt converged (to its tolerance, or the acceptable one)
  std::vector<Trajectory> plans;  // rebuilt from the controls, in the set's order
  double objective = 0.0;         // Σ J of the rebuilt plans [m]
  int iterations = 0;
  double solve_time_s = 0.0;
  std::string message;  // Ipopt's status when not solved
};

// The joint problem of the robots that Algorithm 2 scheduled in `seq` (their
// order is σ), for V_p at t in `world` (which holds V_s's plans, none of
// V_p's), started from their sequential plans.
std::vector<JointRobot> JointProblemOf(const SequentialOptimizer& optimizer,
                                       const PlanningWorld& world, double t, double horizon_s,
                                       const std::vector<OrderEntry>& pending,
                                       const SequenceOutcome& seq);

// Solves the joint problem of `robots` (in the order σ). Throws
// std::invalid_argument when the robots' grids differ or a leader or wait
// refers outside the set or forward in it.
JointSolution SolveJointProblem(const std::vector<JointRobot>& robots, int max_iterations = 3000);

}  // namespace intman
