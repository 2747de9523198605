#pragma once
// Solver interface for problems (10) and (12). Outcomes are data, never
// exceptions: Solve() validates the problem, calls the implementation, and then
// re-checks the returned plan against every constraint; a plan that violates one
// by more than `feasibility_tolerance` is reported as kFailed and must not be used.
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "intman/trajectory_problem.hpp"

namespace intman {

// kNumericalError: a non-finite value appeared in the solver's iteration (the
// message names the quantity and the iteration); no plan.
enum class SolveStatus { kOptimal, kInfeasible, kFailed, kNumericalError };
std::string to_string(SolveStatus status);

struct SolveResult {
  SolveStatus status = SolveStatus::kFailed;
  std::string message;     // solver's own words on failure
  Trajectory trajectory;   // valid only when ok()
  double objective = 0.0;  // PlanObjective of the trajectory
  int iterations = 0;
  double solve_time_s = 0.0;
  bool ok() const { return status == SolveStatus::kOptimal; }
  std::string Report() const;  // one line
};

struct SolverOptions {
  double feasibility_tolerance = 1e-9;  // post-check of the rebuilt plan
  double optimality_tolerance = 1e-9;   // solver's own convergence tolerance
  int max_iterations = 3000;
};

class TrajectorySolver {
 public:
  virtual ~TrajectorySolver();
  // The result, its plan in arrays of its own.
  SolveResult Solve(const TrajectoryProblem& problem) const;
  // The same solve into `result`, bit for bit the same result, reusing its
  // storage (the plan's arrays and the message keep their capacity). The
  // solver keeps its own scratch (the rows, the check instants and the states
  // there, the controls) from solve to solve: once the solver and `result`
  // have seen a problem as large, a successful ipm solve allocates nothing
  // (docs/design.md §6.2). One solver may be shared by threads, each with its
  // own result: a solve that finds the scratch in use works in its own.
  SolveResult& Solve(const TrajectoryProblem& problem, SolveResult& result) const;
  virtual std::string name() const = 0;
  const SolverOptions& options() const { return options_; }

 protected:
  explicit TrajectorySolver(SolverOptions options);
  // Implementations return the controls (the trajectory is rebuilt from them):
  // they set result's status, message and iterations (Solve() has reset them,
  // and the trajectory is left alone) and, on kOptimal, u_0..u_{N-1} on the
  // problem's nodes in `controls` (cleared beforehand). Solve() times the
  // call, clips rounding-level excursions, rebuilds the plan by exact forward
  // simulation, sets `objective` and re-checks every constraint.
  virtual void DoSolve(const TrajectoryProblem& problem, SolveResult& result,
                       std::vector<double>& controls) const = 0;
  // True when DoSolve imposes (6) at the instants between nodes itself (for
  // example by generating them inside its own iteration); otherwise Solve()
  // generates them around DoSolve (SolveWithRearEndGeneration).
  virtual bool GeneratesRearEndInstants() const { return false; }

 private:
  struct Scratch;  // trajectory_solver.cpp
  void SolveIn(const TrajectoryProblem& problem, Scratch& scratch, SolveResult& result) const;
  // The plan of an optimal result rebuilt from its controls (scratch.controls)
  // by exact forward simulation (2), in the result's arrays, its objective, and
  // the re-check of every constraint.
  void RebuildPlan(const TrajectoryProblem& problem, Scratch& scratch, SolveResult& result) const;
  // The first steps, in which a robot at rest cannot move, taken out
  // (PinnedSteps), and the rest solved by SolveWithRearEndGeneration; the
  // controls of the whole plan go to the scratch.
  void SolveWithPinnedSteps(const TrajectoryProblem& problem, Scratch& scratch,
                            SolveResult& result) const;
  // Constraint generation for the rear-end instants between nodes (docs/design.md §4.3:
  // (6) is imposed at every simulation step): solve with (6) at the nodes only,
  // add the instants the plan violates, repeat. When no instant is violated the
  // relaxed optimum is feasible for the full problem and therefore its optimum;
  // most plans need one or two rounds instead of ten times the rows.
  void SolveWithRearEndGeneration(const TrajectoryProblem& problem, Scratch& scratch,
                                  SolveResult& result) const;

  SolverOptions options_;
  // The scratch of Solve, kept for the next solve; a solve that finds it in
  // use (another thread's, on the same solver) works in a scratch of its own.
  mutable std::mutex scratch_mutex_;
  mutable std::unique_ptr<Scratch> scratch_;
};

// The reference solver: Ipopt with exact sparse first and second derivatives.
std::unique_ptr<TrajectorySolver> MakeIpoptSolver(SolverOptions options = {});

// The real-time solver, the default: a primal-dual interior-point method with a
// Riccati recursion over the plan steps (O(N) per iteration). It poses the same
// rows as the Ipopt formulation and returns the same unique optimum (docs/design.md §4.4).
std::unique_ptr<TrajectorySolver> MakeInteriorPointSolver(SolverOptions options = {});

// The command-line names of the solvers, the default first: "ipm", "ipopt".
// The one list that --solver, --compare and --fallback-solver take.
std::vector<std::string> TrajectorySolverNames();

// A solver by its command-line name (TrajectorySolverNames()). Throws
// std::invalid_argument "unknown solver 'NAME' (known: ipm, ipopt)" for any other.
std::unique_ptr<TrajectorySolver> MakeSolver(const std::string& name, SolverOptions options = {});

}  // namespace intman
