#include "instances/problem_io.hpp"

#include <gtest/gtest.h>

#include "util/input_error.hpp"

namespace intman {
namespace {

TrajectoryProblem Sample() {
  TrajectoryProblem p;
  p.kind = ProblemKind::kCoordinated;
  p.robot.id = 4;
  p.robot.lane = 2;
  p.robot.vmax_mps = 1.0;
  p.robot.priority = 2.0;
  p.start = {-6.5, 0.4};
  p.node_times = PlanNodeTimes(12.0, 24.0, 1.0);
  p.leader =
      LeaderConstraint{Trajectory::FromControls(PlanNodeTimes(11.3, 20.0, 1.0), {-4.0, 0.8},
                                                {0.5, 0.5, 0.0, -0.3, 0.0, 0.2, 0.0, 0.0, 0.0}),
                       0.75};
  p.min_wait_time = 15.37;
  p.terminal_speed_max_mps = 0.9;
  p.rear_end_check_interval_s = 0.1;
  return p;
}

TEST(ProblemIo, RoundTripGivesTheSameProblemAndOptimum) {
  const TrajectoryProblem p = Sample();
  const TrajectoryProblem q = ProblemFromJson(ProblemToJson(p), "test");
  EXPECT_EQ(q.node_times, p.node_times);
  EXPECT_EQ(q.leader->trajectory.x(), p.leader->trajectory.x());
  EXPECT_EQ(q.min_wait_time, p.min_wait_time);
  EXPECT_EQ(q.terminal_speed_max_mps, p.terminal_speed_max_mps);
  EXPECT_EQ(q.robot.priority, p.robot.priority);
  auto solver = MakeIpoptSolver();
  const SolveResult a = solver->Solve(p), b = solver->Solve(q);
  ASSERT_TRUE(a.ok()) << a.Report();
  EXPECT_EQ(a.trajectory.u(), b.trajectory.u());  // same input, bitwise the same output
  const auto record = SolveRecordToJson(p, a);
  EXPECT_EQ(record["status"], "optimal");
  EXPECT_DOUBLE_EQ(record["objective"].get<double>(), a.objective);
}

TEST(ProblemIo, MalformedProblemNamesTheSource) {
  auto j = ProblemToJson(Sample());
  j.erase("node_times");
  try {
    ProblemFromJson(j, "problems.jsonl:3");
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("problems.jsonl:3"), std::string::npos) << e.what();
  }
  j = ProblemToJson(Sample());
  j["kind"] = "combined";
  EXPECT_THROW(ProblemFromJson(j, "x"), InputError);
}

}  // namespace
}  // namespace intman
