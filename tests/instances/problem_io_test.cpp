#include "instances/problem_io.hpp"

#include <gtest/gtest.h>
#include <cmath>
#include <limits>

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
  p.leaders = {
      LeaderConstraint{Trajectory::FromControls(PlanNodeTimes(11.3, 20.0, 1.0), {-4.0, 0.8},
                                                {0.5, 0.5, 0.0, -0.3, 0.0, 0.2, 0.0, 0.0, 0.0}),
                       0.75}};
  p.min_wait_time = 15.37;
  p.terminal_speed_max_mps = 0.9;
  p.rear_end_check_interval_s = 0.1;
  return p;
}

TEST(ProblemIo, RoundTripGivesTheSameProblemAndOptimum) {
  const TrajectoryProblem p = Sample();
  const TrajectoryProblem q = ProblemFromJson(ProblemToJson(p), "test");
  EXPECT_EQ(q.node_times, p.node_times);
  EXPECT_EQ(q.leaders[0].trajectory.x(), p.leaders[0].trajectory.x());
  EXPECT_EQ(q.min_wait_time, p.min_wait_time);
  EXPECT_EQ(q.terminal_speed_max_mps, p.terminal_speed_max_mps);
  EXPECT_EQ(q.robot.priority, p.robot.priority);
  // Several leaders, each with its window (an open end stays open).
  TrajectoryProblem w = p;
  w.leaders.push_back(w.leaders[0]);
  w.leaders[0].active_until_s = 16.5;
  w.leaders[1].active_from_s = 14.25;
  const TrajectoryProblem wq = ProblemFromJson(ProblemToJson(w), "test");
  ASSERT_EQ(wq.leaders.size(), 2u);
  EXPECT_EQ(wq.leaders[0].active_until_s, 16.5);
  EXPECT_TRUE(std::isinf(wq.leaders[0].active_from_s));
  EXPECT_EQ(wq.leaders[1].active_from_s, 14.25);
  EXPECT_TRUE(std::isinf(wq.leaders[1].active_until_s));
  EXPECT_EQ(ProblemToJson(wq), ProblemToJson(w));
  // A window that never opens stays closed (not the default, always open).
  TrajectoryProblem never = p;
  never.leaders[0].active_from_s = std::numeric_limits<double>::infinity();
  never.leaders[0].active_until_s = std::numeric_limits<double>::infinity();
  const TrajectoryProblem nq = ProblemFromJson(ProblemToJson(never), "test");
  ASSERT_EQ(nq.leaders.size(), 1u);
  EXPECT_EQ(nq.leaders[0].active_from_s, std::numeric_limits<double>::infinity());
  EXPECT_FALSE(nq.leaders[0].ActiveAt(20.0));
  nlohmann::json bad = ProblemToJson(w);
  bad["leaders"][0]["active_until_s"] = "later";
  EXPECT_THROW(ProblemFromJson(bad, "test"), InputError);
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
