// No heap allocation inside an interior-point solve once its workspace exists.
// This program replaces the global operator new and delete (it is a test
// executable of its own, so nothing else sees the replacement) and counts
// every allocation made while counting is on.
//
// Two regions are measured. The solver's core, ipm::SolveCore: Setup (the
// rows, the free tail, the objective, the bounds, the starting iterate), every
// iteration (residuals, Newton, step, the generation of rear-end rows between
// nodes) and the plan's controls, written into the workspace; before the
// workspace, the core's arrays were locals of DoSolve, sized on every solve: a
// solve in a fresh workspace shows that count. And the public entry,
// TrajectorySolver::Solve into a reused SolveResult, with everything around
// the core: validation, the pinned steps, ProblemRows (the formulation shared
// with Ipopt), the plan rebuilt from its controls in the result's own arrays
// and the re-check of every constraint (docs/design.md §6.2).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <new>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "../../controller/src/interior_point_parts.hpp"
#include "fixtures.hpp"
#include "instances/problem_io.hpp"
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

struct NamedProblem {
  std::string name;
  TrajectoryProblem problem;
};

// The first `count` problems of a file of saved instances (tests/data).
std::vector<TrajectoryProblem> Saved(const std::string& file, size_t count) {
  std::ifstream in(std::string(INTMAN_SOURCE_DIR) + "/tests/data/" + file);
  EXPECT_TRUE(in) << file;
  std::vector<TrajectoryProblem> out;
  std::string line;
  while (out.size() < count && std::getline(in, line))
    out.push_back(ProblemFromJson(nlohmann::json::parse(line).at("problem"), file));
  return out;
}

// Every path of a successful public solve: no row but the bounds (a free
// lane), a leader with rear-end instants between nodes and a minimum wait, a
// minimum wait alone, the stop line (9), a robot at rest at the stop line (the
// unique plan, grid braking), robots at rest behind a waiting leader (their
// first steps pinned) and at their minimum wait (pinned until τ).
std::vector<NamedProblem> EveryKindOfProblem() {
  std::vector<NamedProblem> out;
  for (double h : {1.0, 0.1}) {
    const std::string at = h == 1.0 ? " (h = 1 s)" : " (h = 0.1 s)";
    TrajectoryProblem free_lane = Coordinated(h, 0.0);
    free_lane.leaders.clear();
    free_lane.min_wait_time.reset();
    out.push_back({"free lane" + at, free_lane});
    out.push_back({"leader and minimum wait" + at, Coordinated(h, 0.0)});
    TrajectoryProblem wait = Coordinated(h, 0.0);
    wait.leaders.clear();
    out.push_back({"minimum wait" + at, wait});
    out.push_back({"stop line" + at, Provisional(h, 0.0)});
    TrajectoryProblem at_line = Provisional(h, 0.0);
    at_line.start = {-at_line.safety_margin_m, 0.0};
    out.push_back({"at rest at the stop line" + at, at_line});
  }
  int i = 0;
  for (TrajectoryProblem& p : Saved("pinned_instances.jsonl", 17))
    out.push_back({"pinned behind a waiting leader " + std::to_string(++i), std::move(p)});
  for (TrajectoryProblem& p : Saved("at_rest_at_the_min_wait.jsonl", 1))
    out.push_back({"at rest at its minimum wait", std::move(p)});
  return out;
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

bool SameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// The same result bit for bit, the time it took aside.
void ExpectSameResult(const SolveResult& got, const SolveResult& want, const std::string& what) {
  EXPECT_EQ(got.status, want.status) << what;
  EXPECT_EQ(got.message, want.message) << what;
  EXPECT_EQ(got.iterations, want.iterations) << what;
  EXPECT_EQ(std::memcmp(&got.objective, &want.objective, sizeof(double)), 0) << what;
  const Trajectory &a = got.trajectory, &b = want.trajectory;
  EXPECT_TRUE(SameBits(a.node_times(), b.node_times()) && SameBits(a.x(), b.x()) &&
              SameBits(a.v(), b.v()) && SameBits(a.u(), b.u()))
      << what;
}

// The public entry, TrajectorySolver::Solve, with everything it does around
// the core (validation, the pinned steps, ProblemRows, the plan rebuilt from
// its controls, the re-check of every constraint): into a reused result it
// allocates nothing from the second solve of a problem on, on every path of a
// successful solve, and gives the by-value Solve's result bit for bit. Before
// the scratch of issue 30, the same solves made 5 to 82 allocations each.
TEST(InteriorPointAllocation, APublicSolveIntoAReusedResultAllocatesNothing) {
  const std::vector<NamedProblem> problems = EveryKindOfProblem();
  std::vector<SolveResult> by_value;
  for (const NamedProblem& k : problems) {
    const auto solver = MakeInteriorPointSolver();
    SolveResult reused;
    long first = 0, later = 0;  // allocations of solve 1, and of solves 2 to 4
    for (int solve = 1; solve <= 4; ++solve) {
      const long count = CountAllocations([&] { solver->Solve(k.problem, reused); });
      ASSERT_TRUE(reused.ok()) << k.name << ": " << reused.Report();
      if (solve > 1) EXPECT_EQ(count, 0) << k.name << ", solve " << solve;
      (solve == 1 ? first : later) += count;
    }
    // By value, the solver's scratch warm: only the plan it returns allocates.
    SolveResult value;
    const long count = CountAllocations([&] { value = solver->Solve(k.problem); });
    EXPECT_LE(count, 5) << k.name;
    std::printf("%-36s %-45s reused: %ld then %ld; by value: %ld\n", k.name.c_str(),
                value.message.empty() ? "(iterated)" : value.message.c_str(), first, later, count);
    ExpectSameResult(reused, value, k.name);
    by_value.push_back(std::move(value));
  }
  // Every path was taken: no row but the bounds, grid braking at the line,
  // pinned for the whole horizon, and pinned steps before an iteration.
  auto has = [&](const char* message) {
    for (const SolveResult& r : by_value)
      if (r.message == message) return true;
    return false;
  };
  EXPECT_TRUE(has("no row but the bounds: the greatest speeds"));
  EXPECT_TRUE(has("unique feasible plan: grid braking"));
  EXPECT_TRUE(has("at rest behind its leader for the whole horizon"));
  // One solver and one result for all of them, in turn: nothing after the
  // first round, and still the same results.
  const auto solver = MakeInteriorPointSolver();
  SolveResult reused;
  for (int round = 0; round < 3; ++round)
    for (size_t i = 0; i < problems.size(); ++i) {
      const long count = CountAllocations([&] { solver->Solve(problems[i].problem, reused); });
      if (round > 0) EXPECT_EQ(count, 0) << problems[i].name << ", round " << round;
      ExpectSameResult(reused, by_value[i], problems[i].name);
    }
}

// The public Solve's scratch is the solver's: threads that share one solver
// (each with its own result) get the plans of a solver of their own.
TEST(InteriorPointAllocation, ThreadsThatShareASolverGetTheSameResults) {
  const std::vector<NamedProblem> problems = EveryKindOfProblem();
  std::vector<SolveResult> alone;
  for (const NamedProblem& k : problems)
    alone.push_back(MakeInteriorPointSolver()->Solve(k.problem));
  const auto shared = MakeInteriorPointSolver();
  std::vector<std::vector<SolveResult>> got(4, std::vector<SolveResult>(problems.size()));
  std::vector<std::thread> threads;
  for (size_t t = 0; t < got.size(); ++t)
    threads.emplace_back([&, t] {
      SolveResult reused;
      for (int round = 0; round < 3; ++round)
        for (size_t i = 0; i < problems.size(); ++i) {
          shared->Solve(problems[(i + t) % problems.size()].problem, reused);
          got[t][(i + t) % problems.size()] = reused;
        }
    });
  for (std::thread& thread : threads) thread.join();
  for (size_t t = 0; t < got.size(); ++t)
    for (size_t i = 0; i < problems.size(); ++i)
      ExpectSameResult(got[t][i], alone[i], problems[i].name + ", thread " + std::to_string(t));
}

}  // namespace
}  // namespace intman
