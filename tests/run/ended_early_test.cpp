// A run whose world keeps its record (RunSpec::record_ended_early, the lab's;
// docs/design.md §9.6) ends early at an interrupt or a failure: the world is
// told first (it stops its robots), then the observers finish with what it
// ran; any other run throws as before. On the kinematic world, with a
// failure or an interrupt at a chosen time.
#include <gtest/gtest.h>

#include <csignal>
#include <memory>
#include <string>

#include "run/prepared_run.hpp"
#include "scenario/scenario.hpp"
#include "test_worlds.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

// The kinematic world, failing at its first step from `fail_at_s` on (never
// when negative), and what the run told it.
class Failing final : public Backend {
 public:
  Failing(std::unique_ptr<Backend> world, double fail_at_s,
          std::string message = "the link to robot 3 is lost")
      : world_(std::move(world)), fail_at_s_(fail_at_s), message_(std::move(message)) {}
  std::string name() const override { return world_->name(); }
  WorldSample Start(const RunClock& clock) override { return world_->Start(clock); }
  RobotReport Admit(const RobotParams& p, RobotState s, const std::vector<RouteLeg>& r) override {
    return world_->Admit(p, s, r);
  }
  WorldSample Step(const PlanTable& plans, double until_s) override {
    if (fail_at_s_ >= 0 && until_s >= fail_at_s_) throw WorldError(message_);
    return world_->Step(plans, until_s);
  }
  void EndEarly(const std::string& reason) override {
    ++ended_early;
    why = reason;
  }
  void Shutdown() override { world_->Shutdown(); }
  int ended_early = 0;
  std::string why;

 private:
  std::unique_ptr<Backend> world_;
  double fail_at_s_;
  std::string message_;
};

// Whether the world had been told when the run finished; sets the interrupt at a time.
class Watch final : public RunObserver {
 public:
  Watch(const Failing& world, volatile std::sig_atomic_t* interrupt, double at_s)
      : world_(world), interrupt_(interrupt), at_s_(at_s) {}
  void OnStep(const StepSample& s) override {
    if (interrupt_ && s.t >= at_s_) *interrupt_ = SIGINT;
  }
  void OnFinish(const std::map<int, RobotRecord>&, const RunResult&) override {
    told_before_finish = world_.ended_early;
  }
  int told_before_finish = -1;

 private:
  const Failing& world_;
  volatile std::sig_atomic_t* interrupt_;
  double at_s_;
};

PreparedRun Prepare(bool record, const volatile std::sig_atomic_t* interrupted) {
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath("sim-2"));
  sc.timing.duration_s = 30.0;
  sc.timing.warmup_s = 0.0;
  sc.Validate();
  RunConfig c;
  c.world = "kinematic";
  c.interrupted = interrupted;
  static NetworkCache networks;
  PreparedRun run = PrepareRun(sc, c, TestWorlds(), networks);
  run.spec.record_ended_early = record;
  return run;
}

TEST(EndedEarly, AFailureTellsTheWorldFirstThenFinishesWithWhatItRan) {
  PreparedRun run = Prepare(true, nullptr);
  Failing world(StartBackend(run), 5.0);
  Watch watch(world, nullptr, 0.0);
  const RunResult r = RunPrepared(run, world, {&watch});
  ASSERT_TRUE(r.ended_early);
  EXPECT_EQ(r.ended_early->reason, "the link to robot 3 is lost");
  EXPECT_EQ(r.ended_early->signal, 0);
  ASSERT_TRUE(r.ended_early->failure);
  EXPECT_THROW(std::rethrow_exception(r.ended_early->failure), WorldError);
  EXPECT_EQ(world.ended_early, 1);
  EXPECT_EQ(world.why, r.ended_early->reason);
  EXPECT_EQ(watch.told_before_finish, 1) << "the robots must be stopped before the outputs";
  EXPECT_EQ(r.summary["ended_early"], "the link to robot 3 is lost");
  EXPECT_NEAR(r.end_time_s, 4.9, 1e-9);  // the last step it completed: 5 s failed
  EXPECT_FALSE(r.completed);
  world.Shutdown();
}

// An exception's message may hold bytes that are not UTF-8: the world is
// told, and summary.json written, with them replaced (JSON is UTF-8).
TEST(EndedEarly, AReasonThatIsNotUtf8IsToldAndWrittenWithItsBytesReplaced) {
  PreparedRun run = Prepare(true, nullptr);
  Failing world(StartBackend(run), 5.0, "robot 3 says \xff\xfe");
  const RunResult r = RunPrepared(run, world, {});
  ASSERT_TRUE(r.ended_early);
  EXPECT_EQ(world.ended_early, 1);
  EXPECT_EQ(world.why, "robot 3 says \uFFFD\uFFFD");
  EXPECT_EQ(r.ended_early->reason, world.why);
  EXPECT_NO_THROW(EXPECT_NE(r.summary.dump().find("robot 3 says"), std::string::npos));
  world.Shutdown();
}

TEST(EndedEarly, AnInterruptEndsItAtTheNextStepWithItsSignal) {
  volatile std::sig_atomic_t interrupted = 0;
  PreparedRun run = Prepare(true, &interrupted);
  Failing world(StartBackend(run), -1.0);
  Watch watch(world, &interrupted, 5.0);
  const RunResult r = RunPrepared(run, world, {&watch});
  ASSERT_TRUE(r.ended_early);
  EXPECT_EQ(r.ended_early->reason, "interrupted (signal 2)");
  EXPECT_EQ(r.ended_early->signal, SIGINT);
  EXPECT_FALSE(r.ended_early->failure);
  EXPECT_EQ(watch.told_before_finish, 1);
  EXPECT_EQ(r.summary["ended_early"], "interrupted (signal 2)");
  EXPECT_NEAR(r.end_time_s, 5.1, 1e-9);  // set at the step of 5 s, seen at the next
  world.Shutdown();
}

TEST(EndedEarly, ARunOfAnotherWorldThrowsAsBeforeAndWritesNothing) {
  PreparedRun run = Prepare(false, nullptr);
  Failing world(StartBackend(run), 5.0);
  EXPECT_THROW(RunPrepared(run, world, {}), WorldError);
  EXPECT_EQ(world.ended_early, 0);
  world.Shutdown();
}

}  // namespace
}  // namespace intman
