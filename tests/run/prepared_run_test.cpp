// A run prepared and observed in-process (prepared_run.hpp): no subprocess, the
// same files as `intman run`, checked by the independent checker; the network
// prepared once per process; the world shut down on every way out.
#include "run/prepared_run.hpp"
#include "kinematic/kinematic_backend.hpp"
#include "test_worlds.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <functional>
#include <map>
#include <set>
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
  sc.timing.warmup_s = std::min(10.0, duration_s / 2);
  sc.Validate();
  return sc;
}

RunConfig Kinematic() {
  RunConfig c;
  c.world = "kinematic";
  return c;
}

TEST(PreparedRun, WritesWhatTheCommandLineWritesAndPassesTheChecker) {
  const auto dir = FreshTempDir("prepared_run");
  NetworkCache networks;
  PreparedRun run = PrepareRun(Sim2("cfifo", 0.1, 7, 60.0), Kinematic(), TestWorlds(), networks);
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
  void OnFinish(const std::map<int, RobotRecord>& records, const RunResult&) override {
    ++finishes;
    robots = static_cast<int>(records.size());
  }
  int starts = 0, solves = 0, coordinations = 0, steps = 0, finishes = 0, robots = 0;
  long long robot_steps = 0;

 private:
  double throw_at_s_;
};

TEST(PreparedRun, ObserversSeeEveryStepAndTheNetworkIsPreparedOnce) {
  NetworkCache networks;
  PreparedRun a = PrepareRun(Sim2("ttr", 0.1, 1, 30.0), Kinematic(), TestWorlds(), networks);
  PreparedRun b = PrepareRun(Sim2("random", 0.05, 2, 30.0), Kinematic(), TestWorlds(), networks);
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

// The smallest gap x_j - x_i - L of same-lane neighbours over every step [m].
class RearEndGap final : public RunObserver {
 public:
  explicit RearEndGap(double length_m) : length_m_(length_m) {}
  void OnStep(const StepSample& s) override {
    std::map<int, std::vector<double>> by_lane;
    for (const StepRobot& r : *s.robots) by_lane[r.report->lane].push_back(r.report->state.x);
    for (auto& [lane, xs] : by_lane) {
      std::sort(xs.begin(), xs.end());
      for (size_t i = 1; i < xs.size(); ++i) {
        min_gap_m = std::min(min_gap_m, xs[i] - xs[i - 1] - length_m_);
        ++pairs;
      }
    }
  }
  double min_gap_m = 1e9;
  long pairs = 0;

 private:
  double length_m_;
};

TEST(PreparedRun, ATrackingErrorBoundPlansWithTheRobotLengthOfSectionSix) {
  // b of paper §VI: every constraint plans with L̂ = L + 2b.
  NetworkCache networks;
  ScenarioConfig exact = Sim2("ttr", 0.2, 3, 120.0);
  ScenarioConfig tracked = exact;
  tracked.robots.tracking_error_bound_m = 0.1;
  PreparedRun a = PrepareRun(exact, Kinematic(), TestWorlds(), networks);
  PreparedRun b = PrepareRun(tracked, Kinematic(), TestWorlds(), networks);
  EXPECT_EQ(networks.size(), 2u);
  for (const LaneGeometry& l : a.geometry().lanes()) {
    SCOPED_TRACE(l.id);
    const LaneGeometry& m = b.geometry().lane(l.id);
    EXPECT_NEAR(m.approach_length_m, l.approach_length_m - 0.1,
                1e-12);  // the zone starts b earlier
    EXPECT_NEAR(m.zone_entry_offset_m, l.zone_entry_offset_m + 0.1, 1e-12);
    EXPECT_NEAR(m.intersection_length_m, l.intersection_length_m + 0.2, 1e-12);  // and ends b later
    EXPECT_NEAR(m.exit_length_m, l.exit_length_m - 0.1, 1e-12);
    EXPECT_NEAR(m.rear_end_clearance_m, l.rear_end_clearance_m + 0.2, 1e-12);  // (6) with L + 2b
  }
  // The runs keep those gaps, pass the checker, and the bound costs throughput.
  double g0 = 1e9;
  for (const LaneGeometry& l : a.geometry().lanes()) g0 = std::min(g0, l.rear_end_clearance_m);
  RearEndGap gap_a(exact.robots.length_m), gap_b(exact.robots.length_m);
  const RunResult ra = Execute(a, {&gap_a});
  const RunResult rb = Execute(b, {&gap_b});
  EXPECT_EQ(ra.safety_violations, 0);
  EXPECT_EQ(rb.safety_violations, 0);
  EXPECT_GT(gap_b.pairs, 1000);
  EXPECT_GE(gap_a.min_gap_m, g0 - 1e-6);
  EXPECT_GE(gap_b.min_gap_m, g0 + 0.2 - 1e-6);
  EXPECT_LT(gap_a.min_gap_m, g0 + 0.2 - 1e-3);  // at 0.2 robots/lane/s, queues form
  EXPECT_LE(rb.summary.at("throughput").get<double>(), ra.summary.at("throughput").get<double>());
  // A negative bound is refused in one line naming the key.
  ScenarioConfig bad = exact;
  bad.robots.tracking_error_bound_m = -0.01;
  try {
    bad.Validate();
    ADD_FAILURE() << "a negative bound was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("robots.tracking_error_bound_m"), std::string::npos)
        << e.what();
  }
}

// A world that counts its shutdowns, on the kinematic integrator.
class CountingWorld final : public Backend {
 public:
  CountingWorld(const Geometry& g, double dt, int* shutdowns)
      : inner_(MakeKinematicBackend(g, dt)), shutdowns_(shutdowns) {}
  std::string name() const override { return "counting"; }
  WorldSample Start(const RunClock& c) override { return inner_->Start(c); }
  RobotReport Admit(const RobotParams& p, RobotState s,
                    const std::vector<RouteLeg>& route) override {
    return inner_->Admit(p, s, route);
  }
  WorldSample Step(const PlanTable& plans, double until_s) override {
    return inner_->Step(plans, until_s);
  }
  void Shutdown() override { ++*shutdowns_; }

 private:
  std::unique_ptr<Backend> inner_;
  int* shutdowns_;
};

// A world whose robots arrive on their own, as lab robots do: it lets each
// robot of a stream into the RoI at its tentative time or, when the one ahead
// is still too close for (6), as soon as it is not, and reports it as an
// arrival. The run loop never calls Admit.
class SelfArrivingWorld final : public Backend {
 public:
  SelfArrivingWorld(const Geometry& g, double dt, std::vector<TentativeRobot> stream)
      : geometry_(g), inner_(MakeKinematicBackend(g, dt)), queue_(std::move(stream)) {
    std::stable_sort(queue_.begin(), queue_.end(),
                     [](const auto& a, const auto& b) { return a.t_tentative < b.t_tentative; });
  }
  std::string name() const override { return "self-arriving"; }
  WorldSample Start(const RunClock& c) override { return inner_->Start(c); }
  RobotReport Admit(const RobotParams&, RobotState, const std::vector<RouteLeg>&) override {
    throw std::logic_error("robots arrive on their own here");
  }
  WorldSample Step(const PlanTable& plans, double until_s) override {
    WorldSample s = inner_->Step(plans, until_s);
    std::set<int> lanes_taken;
    for (auto it = queue_.begin(); it != queue_.end();) {
      if (it->t_tentative > s.t_s + 1e-9) break;
      const int lane = it->params.lane;
      const double d = geometry_.lane(lane).approach_length_m;
      const double brake = -it->params.umin_mps2;
      // The last robot on the lane must be ahead by L + v^2 / (2|umin|):
      // enough for (6) whatever its speed.
      bool clear = !lanes_taken.count(lane);
      for (const RobotReport& r : s.robots)
        if (r.lane == lane && r.state.x + d < it->params.length_m +
                                                  it->v_initial * it->v_initial / (2 * brake) +
                                                  0.05)
          clear = false;
      if (!clear) {
        lanes_taken.insert(lane);  // the lane keeps its order
        ++it;
        continue;
      }
      const RobotReport rep = inner_->Admit(it->params, {-d, it->v_initial}, it->route);
      s.robots.push_back(rep);
      s.arrivals.push_back({it->params, rep.state});
      lanes_taken.insert(lane);
      ++arrived;
      it = queue_.erase(it);
    }
    return s;
  }
  int arrived = 0;

 private:
  const Geometry& geometry_;
  std::unique_ptr<Backend> inner_;
  std::vector<TentativeRobot> queue_;
};

TEST(WorldContract, RobotsThatArriveOnTheirOwnArePlannedForAndKeptSafe) {
  const auto dir = FreshTempDir("self_arriving");
  NetworkCache networks;
  PreparedRun run = PrepareRun(Sim2("cdt", 0.05, 3, 90.0), Kinematic(), TestWorlds(), networks);
  ASSERT_GT(run.stream.size(), 20u);
  SelfArrivingWorld world(run.geometry(), run.spec.sim_step_s, run.stream);
  RunResult r;
  {
    OutputDirectory out((dir / "run").string(), OutputKind::kRun);
    const auto outputs = RunFileOutputs(out, run.spec);
    std::vector<RunObserver*> observers;
    for (const auto& o : outputs) observers.push_back(o.get());
    // No stream for the run loop to admit: every robot comes by itself.
    r = RunStream(run.network->network, world, *run.solver, *run.strategy, {}, run.spec, observers);
    out.Commit();
  }
  EXPECT_EQ(r.robots_admitted, world.arrived);
  EXPECT_GT(world.arrived, 20);
  EXPECT_EQ(r.robots_exited, r.robots_admitted);
  EXPECT_EQ(r.safety_violations, 0);
  EXPECT_EQ(r.summary.at("clock"), "simulated");
  const auto report = intman_check::CheckRunDirectory(dir / "run");
  EXPECT_EQ(report.total_violations(), 0u) << intman_check::FormatReport(report);
}

// The kinematic integrator on a steady clock: each step waits for its time
// and is stamped when it was taken, as a lab world's mocap frames are.
class SteadyWorld final : public Backend {
 public:
  SteadyWorld(const Geometry& g, double dt) : inner_(MakeKinematicBackend(g, dt)) {}
  std::string name() const override { return "steady"; }
  ClockKind clock() const override { return ClockKind::kSteady; }
  WorldSample Start(const RunClock& c) override {
    clock_ = &c;
    WorldSample s = inner_->Start(c);
    s.t_s = c.elapsed_s();
    return s;
  }
  RobotReport Admit(const RobotParams& p, RobotState s,
                    const std::vector<RouteLeg>& route) override {
    return inner_->Admit(p, s, route);
  }
  WorldSample Step(const PlanTable& plans, double until_s) override {
    WorldSample s = inner_->Step(plans, until_s);
    clock_->WaitUntil(until_s);
    s.t_s = clock_->elapsed_s();
    stamps.push_back({until_s, s.t_s});
    return s;
  }
  std::vector<std::pair<double, double>> stamps;  // (deadline, sample time)

 private:
  std::unique_ptr<Backend> inner_;
  const RunClock* clock_ = nullptr;
};

TEST(WorldContract, ASteadyClockRunsInWallTimeAndReportsItsLateness) {
  NetworkCache networks;
  PreparedRun run = PrepareRun(Sim2("fcfs", 0.05, 3, 1.5), Kinematic(), TestWorlds(), networks);
  SteadyWorld world(run.geometry(), run.spec.sim_step_s);
  const RunResult r =
      RunStream(run.network->network, world, *run.solver, *run.strategy, {}, run.spec, {});
  EXPECT_TRUE(r.completed);
  ASSERT_EQ(world.stamps.size(), static_cast<size_t>(std::llround(1.5 / run.spec.sim_step_s)));
  for (const auto& [deadline, stamp] : world.stamps) EXPECT_GE(stamp, deadline);
  EXPECT_GE(r.wall_time_s, 1.5);
  EXPECT_EQ(r.summary.at("clock"), "steady");
  EXPECT_GE(r.summary.at("max_step_lateness_s").get<double>(), 0.0);
  EXPECT_TRUE(r.summary.contains("missed_deadlines"));
}

// A simulated world must be at the run's time after every step.
class SlippingWorld final : public Backend {
 public:
  SlippingWorld(const Geometry& g, double dt) : inner_(MakeKinematicBackend(g, dt)) {}
  std::string name() const override { return "slipping"; }
  WorldSample Start(const RunClock& c) override { return inner_->Start(c); }
  RobotReport Admit(const RobotParams& p, RobotState s,
                    const std::vector<RouteLeg>& route) override {
    return inner_->Admit(p, s, route);
  }
  WorldSample Step(const PlanTable& plans, double until_s) override {
    WorldSample s = inner_->Step(plans, until_s);
    if (++steps == 5) s.t_s += 0.1;  // something else stepped it once
    return s;
  }
  int steps = 0;

 private:
  std::unique_ptr<Backend> inner_;
};

TEST(WorldContract, ASimulatedWorldOffTheRunsTimeIsAOneLineError) {
  NetworkCache networks;
  PreparedRun run = PrepareRun(Sim2("fcfs", 0.1, 3, 10.0), Kinematic(), TestWorlds(), networks);
  SlippingWorld world(run.geometry(), run.spec.sim_step_s);
  try {
    RunStream(run.network->network, world, *run.solver, *run.strategy, run.stream, run.spec, {});
    FAIL() << "expected an error";
  } catch (const WorldError& e) {
    EXPECT_EQ(std::string(e.what()),
              "slipping: the world is at t = 0.6 s, the run at 0.5 s (did something else step "
              "it?)");
  }
}

TEST(PreparedRun, TheWorldIsShutDownWhenTheRunFails) {
  NetworkCache networks;
  PreparedRun run = PrepareRun(Sim2("cdt", 0.1, 3, 30.0), Kinematic(), TestWorlds(), networks);
  int shutdowns = 0;
  {
    CountingWorld world(run.geometry(), run.spec.sim_step_s, &shutdowns);
    ScopedShutdown guard(world);
    Recorder failing(10.0);
    EXPECT_THROW(RunStream(run.network->network, world, *run.solver, *run.strategy, run.stream,
                           run.spec, {&failing}),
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
  RunConfig lab = Kinematic();
  lab.world = "lab";
  EXPECT_THROW(PrepareRun(Sim2("ttr", 0.1, 1, 30.0), lab, TestWorlds(), networks), InputError);
  RunConfig gui = Kinematic();
  gui.world_options.flags.insert("gui");
  try {
    PrepareRun(Sim2("ttr", 0.1, 1, 30.0), gui, TestWorlds(), networks);
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "--gui: only with --backend sumo");
  }
}

// Item 2 of issue 30: a library caller fills RunConfig as the command line
// does, and every bad value is refused in one line naming the option (an
// unknown solver was a null solver, dereferenced later).
TEST(PreparedRun, EveryBadValueOfTheConfigurationIsAnInputErrorNamingItsOption) {
  NetworkCache networks;
  std::vector<std::pair<RunConfig, std::string>> table;
  const auto add = [&](const std::function<void(RunConfig&)>& set, const std::string& what) {
    RunConfig c = Kinematic();
    set(c);
    table.emplace_back(c, what);
  };
  add([](RunConfig& c) { c.solver = "x"; }, "--solver: unknown solver 'x' (known: ipm, ipopt)");
  add([](RunConfig& c) { c.fallback_solver = "x"; },
      "--fallback-solver: unknown solver 'x' (known: ipm, ipopt, none)");
  add([](RunConfig& c) { c.save_problems = "x"; },
      "--save-problems: unknown value 'x' (known: none, failed, slow, all)");
  add([](RunConfig& c) { c.world = "x"; },
      "--backend: unknown backend 'x' (known: sumo, kinematic, lab)");
  add([](RunConfig& c) { c.world_options.number["traci-wait"] = 0; },
      "--traci-wait: must be a number of seconds in (0, 3600], got 0");
  add([](RunConfig& c) { c.world_options.text["traci"] = "localhost:1"; },
      "--traci: only with --backend sumo");
  add(
      [](RunConfig& c) {
        c.world_options.args = {"--fcd-output", "f.xml"};
      },
      "--(SUMO options after --): only with --backend sumo");
  add([](RunConfig& c) { c.world_options.text["lab-config"] = "lab.toml"; },
      "--lab-config: only with --backend lab");
  add(
      [](RunConfig& c) {
        c.world = "sumo";
        c.world_options.text["replay-session"] = "s.jsonl.gz";
      },
      "--replay-session: only with --backend lab");
  add(
      [](RunConfig& c) {
        c.world = "sumo";
        c.world_options.text["traci"] = "x";
      },
      "--traci: expected HOST:PORT, got 'x'");
  add([](RunConfig& c) { c.world = "lab"; },
      "--backend lab: needs --lab-config FILE (the robots, the mocap, the ring)");
  for (const auto& [config, what] : table) {
    try {
      PrepareRun(Sim2("ttr", 0.1, 1, 30.0), config, TestWorlds(), networks);
      ADD_FAILURE() << "expected " << what;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), what);
    }
  }
  // A world-driven policy with another world.
  try {
    PrepareRun(Sim2("sumo-native", 0.1, 1, 30.0), Kinematic(), TestWorlds(), networks);
    ADD_FAILURE() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "--policy sumo-native: only with --backend sumo (SUMO's own logic drives the "
              "robots)");
  }
}

}  // namespace
}  // namespace intman
