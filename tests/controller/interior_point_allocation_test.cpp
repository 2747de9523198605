// No heap allocation inside an interior-point solve once its workspace exists.
// This program replaces the global operator new and delete (it is a test
// executable of its own, so nothing else sees the replacement) and counts
// every allocation made while counting is on.
//
// The measured region is the solver's core, ipm::SolveCore: Setup (the rows,
// the free tail, the objective, the bounds, the starting iterate), every
// iteration (residuals, Newton, step, the generation of rear-end rows between
// nodes) and the plan's controls, written into the workspace. Outside it, and
// not measured: ProblemRows, the formulation shared with Ipopt, which returns
// its own list of rows, and what TrajectorySolver::Solve does around DoSolve
// (validation, the Trajectory value the SolveResult owns, the re-check of every
// constraint). Before the workspace, the core's arrays were locals of DoSolve,
// sized on every solve: a solve in a fresh workspace shows that count.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "../../controller/src/interior_point_parts.hpp"
#include "fixtures.hpp"
#include "intman/constraints.hpp"
#include "intman/trajectory_problem.hpp"
#include "intman/trajectory_solver.hpp"

namespace {
void* volatile sink = nullptr;  // keeps the counter's own test allocation from being elided
std::atomic<bool> counting{false};
std::atomic<long> allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return ::operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace intman {
namespace {

// Allocations made by fn.
template <class Fn>
long CountAllocations(Fn&& fn) {
  allocations = 0;
  counting = true;
  fn();
  counting = false;
  return allocations;
}

// (12) behind a leader that waits and then leaves; `shift` moves the start,
// leaving the sizes alone.
TrajectoryProblem Coordinated(double h, double shift) {
  return testing::BehindAWaitingLeader(h, 72.0, shift);
}

// A provisional problem (10): stop before the intersection, grid stopping distance.
TrajectoryProblem Provisional(double h, double shift) {
  TrajectoryProblem p;
  p.kind = ProblemKind::kProvisional;
  p.start = {-9.0 + shift, 1.0};
  p.node_times = PlanNodeTimes(3.0, 63.0, h);
  p.stop_before_intersection = true;
  p.grid_stopping_step_s = h;
  p.rear_end_check_interval_s = 0.1;
  return p;
}

TEST(InteriorPointAllocation, TheCounterCountsEveryAllocation) {
  std::vector<double> v;
  EXPECT_EQ(CountAllocations([&] {
              v.resize(10);
              sink = v.data();
            }),
            1);
}

TEST(InteriorPointAllocation, ASolveAllocatesNothingOnceItsWorkspaceExists) {
  for (double h : {1.0, 0.1}) {
    for (auto make : {&Coordinated, &Provisional}) {
      const TrajectoryProblem first = make(h, 0.0), second = make(h, 0.05);
      const std::vector<ConstraintRow> posed_first = ProblemRows(first),
                                       posed_second = ProblemRows(second);
      ASSERT_EQ(posed_first.size(), posed_second.size());  // the same dimensions
      ipm::Workspace ws;
      ASSERT_TRUE(ipm::SolveCore(first, posed_first, SolverOptions{}, ws).ok());
      SolveResult result;
      const long in_core = CountAllocations(
          [&] { result = ipm::SolveCore(second, posed_second, SolverOptions{}, ws); });
      ASSERT_TRUE(result.ok()) << result.message;
      EXPECT_GT(result.iterations, 5);
      EXPECT_EQ(in_core, 0) << "h = " << h << ", " << to_string(first.kind);
      // The same solve in a fresh workspace: what every solve allocated when
      // the arrays were sized inside DoSolve.
      ipm::Workspace fresh;
      const long fresh_count =
          CountAllocations([&] { ipm::SolveCore(second, posed_second, SolverOptions{}, fresh); });
      EXPECT_GT(fresh_count, 20);
      std::printf("h = %g, %s: %ld allocations in a fresh workspace, %ld in a reused one\n", h,
                  to_string(first.kind).c_str(), fresh_count, in_core);
    }
  }
}

TEST(InteriorPointAllocation, ASmallerProblemAfterALargerOneAllocatesNothing) {
  ipm::Workspace ws;
  const TrajectoryProblem large = Coordinated(0.1, 0.0), small = Coordinated(1.0, 0.05);
  const std::vector<ConstraintRow> posed_large = ProblemRows(large),
                                   posed_small = ProblemRows(small);
  ASSERT_TRUE(ipm::SolveCore(large, posed_large, SolverOptions{}, ws).ok());
  SolveResult result;
  EXPECT_EQ(
      CountAllocations([&] { result = ipm::SolveCore(small, posed_small, SolverOptions{}, ws); }),
      0);
  EXPECT_TRUE(result.ok()) << result.message;
}

}  // namespace
}  // namespace intman
