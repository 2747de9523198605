// The sumo-native baseline (native_run.hpp): SUMO's own logic drives the
// robots, and the run writes the outputs of a controlled run from SUMO's
// states, which the independent checker reads like any other run.
#include "run/native_run.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "intman_check/checker.hpp"
#include "run/prepared_run.hpp"
#include "run/run_outputs.hpp"
#include "run_helpers.hpp"
#include "test_worlds.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"
#include "util/output_directory.hpp"

namespace intman {
namespace {

using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;
using testing::Slurp;

ScenarioConfig Sim2Native(double rate, uint64_t seed, double duration_s) {
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath("sim-2"));
  sc.policy = std::string(kSumoNativePolicy);
  sc.traffic.mode = TrafficMode::kHomogeneous;
  sc.traffic.rate_per_lane = rate;
  sc.seed = seed;
  sc.timing.duration_s = duration_s;
  sc.timing.warmup_s = 20.0;
  sc.timing.horizon_s = 30.0;
  sc.Validate();
  return sc;
}

// trajectories.csv as rows per robot, in time order (the file's own order).
struct Row {
  double t, x, v, u;
};
std::map<int, std::vector<Row>> RowsByRobot(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);  // header
  std::map<int, std::vector<Row>> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) f.push_back(cell);
    rows[std::stoi(f[1])].push_back(
        {std::stod(f[0]), std::stod(f[3]), std::stod(f[4]), std::stod(f[5])});
  }
  return rows;
}

// One Sim-2 stream at 0.1 robots/lane/s, run once per test process (ctest
// runs each test in a process of its own), in that test's directory.
struct NativeRun {
  std::filesystem::path dir;
  RunResult result;
  double horizon_s = 0.0;
};
const NativeRun& TheRun() {
  static const NativeRun run = [] {
    NativeRun r;
    r.dir = FreshTempDir("sumo_native");
    NetworkCache networks;
    RunConfig choices;  // the sumo backend
    PreparedRun prepared = PrepareRun(Sim2Native(0.1, 3, 90.0), choices, TestWorlds(), networks);
    EXPECT_TRUE(prepared.world_driven());
    OutputDirectory out((r.dir / "run").string(), OutputKind::kRun);
    const auto outputs = RunFileOutputs(out, prepared.spec);
    std::vector<RunObserver*> observers;
    for (const auto& o : outputs) observers.push_back(o.get());
    r.result = Execute(prepared, observers);
    out.Commit();
    r.horizon_s = prepared.spec.controller.horizon_s;
    return r;
  }();
  return run;
}

TEST(SumoNative, SumoDrivesEveryRobotOfTheStreamThroughTheIntersection) {
  const auto& [dir_, result_, horizon_s_] = TheRun();
  EXPECT_TRUE(result_.completed);
  EXPECT_GT(result_.robots_admitted, 40);
  EXPECT_EQ(result_.summary["robots_generated"], result_.robots_admitted);
  EXPECT_EQ(result_.robots_exited, result_.robots_admitted);
  EXPECT_EQ(result_.summary["solves"], 0);
  // SUMO's right of way makes robots wait: some stand still before the stop line.
  int stood = 0;
  for (const auto& [robot, rows] : RowsByRobot(dir_ / "run" / "trajectories.csv"))
    for (const Row& r : rows) stood += r.v == 0.0 && r.x < 0.0;
  EXPECT_GT(stood, 0);
}

TEST(SumoNative, TheCheckerReadsItsFilesAsAnyRunsAndFindsTheirRecordConsistent) {
  const auto& [dir_, result_, horizon_s_] = TheRun();
  const auto report = intman_check::CheckRunDirectory(dir_ / "run");
  using intman_check::Kind;
  // The files agree with themselves and with SUMO: arrival rows at the RoI
  // entry, event times from the samples, bounds (3) kept by SUMO's vTypes.
  for (Kind kind : {Kind::kConsistency, Kind::kEventTimes, Kind::kSpeedBound, Kind::kAccelBound,
                    Kind::kProvisionalEntry, Kind::kStopping, Kind::kTracking})
    EXPECT_EQ(report.count(kind), 0u) << intman_check::KindName(kind) << "\n"
                                      << intman_check::FormatReport(report);
  EXPECT_TRUE(report.has_poses);
  EXPECT_EQ(report.robots_with_rows, report.robots);
  // Whatever it counts otherwise is SUMO's doing, and the summary has it too.
  EXPECT_EQ(result_.summary["world_collisions"], result_.world_collisions);
  const std::string collisions = Slurp(dir_ / "run" / "collisions.csv");
  EXPECT_EQ(std::count(collisions.begin(), collisions.end(), '\n'), 1 + result_.world_collisions);
}

TEST(SumoNative, EachRowsAccelerationIsTheStepToTheNextRow) {
  const auto& [dir_, result_, horizon_s_] = TheRun();
  // SUMO's ballistic update is the double integrator, except in a step where
  // a robot comes to a stop (SUMO stops it inside the step).
  const double dt = 0.1;
  int checked = 0;
  for (const auto& [robot, rows] : RowsByRobot(dir_ / "run" / "trajectories.csv")) {
    for (size_t k = 0; k + 1 < rows.size(); ++k) {
      const Row& a = rows[k];
      const Row& b = rows[k + 1];
      ASSERT_NEAR(b.t - a.t, dt, 1e-9) << robot;
      EXPECT_NEAR(b.v, a.v + a.u * dt, 1e-9) << robot << " t = " << a.t;
      if (b.v == 0.0) continue;
      EXPECT_NEAR(b.x, a.x + a.v * dt + 0.5 * a.u * dt * dt, 1e-9) << robot << " t = " << a.t;
      ++checked;
    }
    EXPECT_EQ(rows.back().u, 0.0) << robot;  // its last row: no step follows
  }
  EXPECT_GT(checked, 10000);
}

TEST(SumoNative, ItsObjectiveIsWhatTheRowsShow) {
  const auto& [dir_, result_, horizon_s_] = TheRun();
  // J = Σ r_i (x_i(t_A + T_h) - x_i(t_A)) over the robots arriving in
  // [warmup, duration), recomputed here from the files.
  const auto rows = RowsByRobot(dir_ / "run" / "trajectories.csv");
  std::ifstream in(dir_ / "run" / "robots.csv");
  std::string line;
  std::getline(in, line);
  double objective = 0.0;
  int counted = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) f.push_back(cell);
    const int robot = std::stoi(f[0]);
    const double priority = std::stod(f[2]), t_arrival = std::stod(f[6]);
    if (t_arrival < 20.0 || t_arrival >= 90.0) continue;
    ++counted;
    const auto& r = rows.at(robot);
    const double t_h = t_arrival + horizon_s_;
    double x_h = r.back().x + r.back().v * (t_h - r.back().t);
    for (const Row& row : r)
      if (std::abs(row.t - t_h) < 1e-6) x_h = row.x;
    objective += priority * (x_h - r.front().x);
  }
  EXPECT_EQ(counted, result_.metrics.counted_robots);
  EXPECT_NEAR(objective, result_.metrics.objective, 1e-6);
  EXPECT_GT(result_.metrics.objective, 0.0);
}

TEST(SumoNativeInput, IsRefusedOnTheKinematicBackendWithOneLine) {
  const auto dir = FreshTempDir("sumo_native_bad");
  const auto run = RunCommand(IntmanExe() +
                              " run --backend kinematic --scenario sim-2 --policy sumo-native "
                              "--duration 100 --out " +
                              (dir / "out").string());
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("--policy sumo-native: only with --backend sumo"), std::string::npos)
      << run.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  const auto compare = RunCommand(IntmanExe() +
                                  " compare --scenario sim-2 --policies ttr,sumo-native "
                                  "--rates 0.1 --streams 1 --backend kinematic --out " +
                                  (dir / "cmp").string());
  EXPECT_EQ(compare.exit_code, 2) << compare.output;
  EXPECT_NE(compare.output.find("--policies sumo-native: only with --backend sumo"),
            std::string::npos)
      << compare.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "cmp"));
}

}  // namespace
}  // namespace intman
