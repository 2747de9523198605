// The skeleton both run loops share (run_frame.hpp): the stream's queues, the
// step loop with its end conditions, the world's collisions told and counted,
// and the summary in the result before any observer's OnFinish.
#include "run/run_frame.hpp"

#include <gtest/gtest.h>

#include <csignal>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace intman {
namespace {

TentativeRobot Robot(int id, int lane, double t_tentative) {
  TentativeRobot r{};
  r.params.id = id;
  r.params.lane = lane;
  r.t_tentative = t_tentative;
  return r;
}

TEST(StreamQueues, HandsEachLanesDueRobotsInTentativeOrderAndALaneWaitsAtARefusal) {
  const std::vector<TentativeRobot> stream = {Robot(1, 2, 3.0), Robot(2, 1, 1.0), Robot(3, 2, 1.0),
                                              Robot(4, 1, 2.0), Robot(5, 1, 9.0)};
  StreamQueues queues(stream);
  std::vector<int> offered;
  auto take_lane_1 = [&](int lane, const TentativeRobot& r) {
    offered.push_back(r.params.id);
    return lane == 1;
  };
  queues.HandOver(2.0, take_lane_1);
  // Lane 1 gives 2 and 4 (5 is not due); lane 2 refuses 3, so 1 waits behind it.
  EXPECT_EQ(offered, (std::vector<int>{2, 4, 3}));
  offered.clear();
  auto take_all = [&](int, const TentativeRobot& r) {
    offered.push_back(r.params.id);
    return true;
  };
  queues.HandOver(3.0, take_all);
  EXPECT_EQ(offered, (std::vector<int>{3, 1}));
  EXPECT_FALSE(queues.empty());
  queues.HandOver(9.0, take_all);
  EXPECT_TRUE(queues.empty());
}

// A world without robots, at the time it is stepped to: it registers a
// collision at its second step and, when asked, ends the run at a step.
class ScriptedWorld final : public Backend {
 public:
  explicit ScriptedWorld(std::optional<int> end_at_step = std::nullopt) : end_at_(end_at_step) {}
  std::string name() const override { return "scripted"; }
  WorldSample Start(const RunClock&) override { return {}; }
  RobotReport Admit(const RobotParams&, RobotState, const std::vector<RouteLeg>&) override {
    throw std::logic_error("no robot is admitted here");
  }
  WorldSample Step(const PlanTable&, double until_s) override {
    WorldSample s;
    s.t_s = until_s;
    if (++steps == 2) s.collisions.push_back({until_s, 1, 2, "collision", "lane"});
    if (end_at_ && steps == *end_at_) s.ended = "stopped";
    return s;
  }
  int steps = 0;

 private:
  std::optional<int> end_at_;
};

// Steps that are complete from `complete_s` on.
class CountingSteps final : public LoopSteps {
 public:
  explicit CountingSteps(double complete_s) : complete_s_(complete_s) {}
  bool Step(double t, WorldSample&) override {
    times.push_back(t);
    return t >= complete_s_ - 1e-9;
  }
  void BeforeWorldStep(double) override { ++before_world_steps; }
  const PlanTable& plans() const override { return plans_; }
  std::vector<double> times;
  int before_world_steps = 0;

 private:
  double complete_s_;
  PlanTable plans_;
};

class Recorder final : public RunObserver {
 public:
  void OnCollision(const WorldCollision&) override { ++collisions; }
  void OnFinish(const std::map<int, RobotRecord>&, const RunResult& result) override {
    summary = result.summary;
  }
  int collisions = 0;
  nlohmann::json summary;
};

const std::vector<TentativeRobot> kNoStream;

RunSpec Spec(double duration_s, double drain_limit_s) {
  RunSpec spec;
  spec.sim_step_s = 0.1;
  spec.duration_s = duration_s;
  spec.drain_limit_s = drain_limit_s;
  spec.scenario_echo = nlohmann::json::object();  // as a scenario's, here empty
  return spec;
}

TEST(RunFrame, EndsWhenTheStepsAreCompleteAndTheWorldStepsBetween) {
  ScriptedWorld world;
  const RunSpec spec = Spec(1.0, 0.5);
  Recorder recorder;
  RunFrame frame(world, kNoStream, spec, {&recorder});
  CountingSteps steps(0.5);
  EXPECT_EQ(frame.Drive(steps), 5);
  EXPECT_TRUE(frame.result.completed);
  EXPECT_EQ(steps.times.size(), 6u);
  EXPECT_EQ(steps.before_world_steps, 5);
  EXPECT_EQ(world.steps, 5);
  EXPECT_EQ(recorder.collisions, 1);
  EXPECT_EQ(frame.world.collisions(), 1);
}

TEST(RunFrame, EndsAtTheDrainLimit) {
  ScriptedWorld world;
  const RunSpec spec = Spec(1.0, 0.5);
  RunFrame frame(world, kNoStream, spec, {});
  CountingSteps steps(100.0);
  EXPECT_EQ(frame.Drive(steps), 15);  // (1.0 + 0.5) / 0.1
  EXPECT_FALSE(frame.result.completed);
  EXPECT_EQ(world.steps, 15);
}

TEST(RunFrame, EndsWhereTheWorldEndsIt) {
  ScriptedWorld world(3);
  const RunSpec spec = Spec(1.0, 0.5);
  RunFrame frame(world, kNoStream, spec, {});
  CountingSteps steps(100.0);
  EXPECT_EQ(frame.Drive(steps), 3);  // the world is at 0.3 s
  EXPECT_EQ(frame.result.ended_by_world, "stopped");
  EXPECT_FALSE(frame.result.completed);
}

TEST(RunFrame, AnInterruptEndsTheRunBeforeItsFirstStep) {
  ScriptedWorld world;
  RunSpec spec = Spec(1.0, 0.5);
  const volatile std::sig_atomic_t signal = SIGINT;
  spec.interrupted = &signal;
  RunFrame frame(world, kNoStream, spec, {});
  CountingSteps steps(100.0);
  EXPECT_THROW(frame.Drive(steps), RunInterrupted);
  EXPECT_TRUE(steps.times.empty());
}

TEST(RunFrame, TheObserversFinishWithTheSummaryAndItsExtras) {
  ScriptedWorld world;
  const RunSpec spec = Spec(1.0, 0.5);
  Recorder recorder;
  RunFrame frame(world, kNoStream, spec, {&recorder});
  CountingSteps steps(0.5);
  frame.Drive(steps);
  const RunResult r = frame.Finish({}, SafetyCounts{}, {{"extra_count", 4}});
  EXPECT_EQ(recorder.summary, r.summary);
  EXPECT_EQ(r.summary.at("world_collisions"), 1);
  EXPECT_EQ(r.summary.at("backend_detail"), "scripted");
  EXPECT_EQ(r.summary.at("extra_count"), 4);
}

}  // namespace
}  // namespace intman
