// A run prepared and observed in-process (prepared_run.hpp): no subprocess, the
// same files as `intman run`, checked by the independent checker; the network
// prepared once per process; the world shut down on every way out.
#include "run/prepared_run.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "intman_check/checker.hpp"
#include "run/run_loop.hpp"
#include "run/run_outputs.hpp"
#include "run_helpers.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"
#include "util/output_directory.hpp"

namespace intman {
namespace {

using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;

using testing::Slurp;

ScenarioConfig Sim2(const std::string& policy, double rate, uint64_t seed, double duration_s) {
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath("sim-2"));
  sc.policy = policy;
  sc.traffic.mode = TrafficMode::kHomogeneous;
  sc.traffic.rate_per_lane = rate;
  sc.seed = seed;
  sc.timing.duration_s = duration_s;
  sc.timing.warmup_s = 10.0;
  sc.Validate();
  return sc;
}

RunChoices Kinematic() {
  RunChoices c;
  c.backend = "kinematic";
  return c;
}

TEST(PreparedRun, WritesWhatTheCommandLineWritesAndPassesTheChecker) {
  const auto dir = FreshTempDir("prepared_run");
  NetworkCache networks;
  PreparedRun run = PrepareRun(Sim2("cfifo", 0.1, 7, 60.0), Kinematic(), networks);
  {
    OutputDirectory out((dir / "in_process").string(), OutputKind::kRun);
    const auto outputs = RunFileOutputs(out, run.spec);
    std::vector<RunObserver*> observers;
    for (const auto& o : outputs) observers.push_back(o.get());
    const RunResult r = Execute(run, observers);
    EXPECT_GT(r.robots_admitted, 20);
    EXPECT_EQ(r.safety_violations, 0);
    out.Commit();
  }
  const auto report = intman_check::CheckRunDirectory(dir / "in_process");
  EXPECT_EQ(report.total_violations(), 0u) << intman_check::FormatReport(report);
  // The reference: the same stream through the command line.
  const auto cli = RunCommand(IntmanExe() +
                              " run --quiet --backend kinematic --scenario sim-2 --policy cfifo "
                              "--rate 0.1 --seed 7 --duration 60 --warmup 10 --out " +
                              (dir / "cli").string());
  ASSERT_EQ(cli.exit_code, 0) << cli.output;
  for (const char* file : {"robots.csv", "trajectories.csv", "collisions.csv", "geometry.json"})
    EXPECT_EQ(Slurp(dir / "in_process" / file), Slurp(dir / "cli" / file)) << file;
}

// Counts what it is told, and can fail the run at a given time.
class Recorder final : public RunObserver {
 public:
  explicit Recorder(double throw_at_s = -1.0) : throw_at_s_(throw_at_s) {}
  void OnStart(const RunStart& s) override { starts += s.geometry != nullptr; }
  void OnSolve(const TrajectoryProblem&, const SolveResult&) override { ++solves; }
  void OnCoordination(double, const CoordinationStats&) override { ++coordinations; }
  void OnStep(const StepSample& s) override {
    ++steps;
    robot_steps += static_cast<long long>(s.robots->size());
    if (throw_at_s_ >= 0 && s.t >= throw_at_s_) throw std::runtime_error("observer gave up");
  }
  void OnFinish(const IntersectionController& c, const RunResult&) override {
    ++finishes;
    robots = static_cast<int>(c.robots().size());
  }
  int starts = 0, solves = 0, coordinations = 0, steps = 0, finishes = 0, robots = 0;
  long long robot_steps = 0;

 private:
  double throw_at_s_;
};

TEST(PreparedRun, ObserversSeeEveryStepAndTheNetworkIsPreparedOnce) {
  NetworkCache networks;
  PreparedRun a = PrepareRun(Sim2("ttr", 0.1, 1, 30.0), Kinematic(), networks);
  PreparedRun b = PrepareRun(Sim2("random", 0.05, 2, 30.0), Kinematic(), networks);
  EXPECT_EQ(networks.size(), 1u);
  EXPECT_EQ(a.network.get(), b.network.get());
  Recorder recorder;
  const RunResult r = Execute(a, {&recorder});
  EXPECT_EQ(recorder.starts, 1);
  EXPECT_EQ(recorder.finishes, 1);
  EXPECT_EQ(recorder.robots, r.robots_admitted);
  EXPECT_EQ(recorder.solves, r.solver.solves);
  EXPECT_EQ(recorder.steps, std::llround(r.end_time_s / a.spec.sim_step_s) + 1);
  EXPECT_EQ(recorder.coordinations, static_cast<int>(r.end_time_s / 6.0 + 1e-9));
  EXPECT_EQ(recorder.robot_steps, r.summary.at("robot_steps").get<long long>());
}

// A world that counts its shutdowns, on the kinematic integrator.
class CountingWorld final : public Backend {
 public:
  CountingWorld(const Geometry& g, double dt, int* shutdowns)
      : inner_(MakeKinematicBackend(g, dt)), shutdowns_(shutdowns) {}
  std::string name() const override { return "counting"; }
  double time() const override { return inner_->time(); }
  void Admit(const RobotParams& p, RobotState s) override { inner_->Admit(p, s); }
  std::vector<RobotReport> Observe() const override { return inner_->Observe(); }
  void Step(const PlanTable& plans) override { inner_->Step(plans); }
  void Shutdown() override { ++*shutdowns_; }

 private:
  std::unique_ptr<Backend> inner_;
  int* shutdowns_;
};

TEST(PreparedRun, TheWorldIsShutDownWhenTheRunFails) {
  NetworkCache networks;
  PreparedRun run = PrepareRun(Sim2("cdt", 0.1, 3, 30.0), Kinematic(), networks);
  int shutdowns = 0;
  {
    CountingWorld world(run.geometry(), run.spec.sim_step_s, &shutdowns);
    ScopedShutdown guard(world);
    Recorder failing(10.0);
    EXPECT_THROW(RunStream(run.geometry(), world, *run.solver, *run.policy, run.stream, run.spec,
                           {&failing}),
                 std::runtime_error);
  }
  EXPECT_EQ(shutdowns, 1);
  {
    CountingWorld world(run.geometry(), run.spec.sim_step_s, &shutdowns);
    ScopedShutdown guard(world);
    guard.Now();
    guard.Now();  // once only
  }
  EXPECT_EQ(shutdowns, 2);
}

TEST(PreparedRun, BadChoicesAreOneLineErrors) {
  NetworkCache networks;
  RunChoices lab = Kinematic();
  lab.backend = "lab";
  EXPECT_THROW(PrepareRun(Sim2("ttr", 0.1, 1, 30.0), lab, networks), InputError);
  RunChoices gui = Kinematic();
  gui.gui = true;
  try {
    PrepareRun(Sim2("ttr", 0.1, 1, 30.0), gui, networks);
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "--gui: only with --backend sumo");
  }
}

}  // namespace
}  // namespace intman
