// intman compare checks a stream's rows in memory instead of writing and
// parsing trajectories.csv (stream_check.hpp): that path must give exactly
// the report the file gives.
#include "compare/stream_check.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "intman_check/checker.hpp"
#include "run/prepared_run.hpp"
#include "run/run_loop.hpp"
#include "run/run_outputs.hpp"
#include "run_helpers.hpp"
#include "test_worlds.hpp"
#include "util/data_paths.hpp"
#include "util/output_directory.hpp"

namespace intman {
namespace {

double ReadBack(double v) {
  char buf[kTrajectoryNumberChars];
  char* end = FormatTrajectoryNumber(v, buf);
  double value = 0.0;
  const auto r = std::from_chars(buf, end, value);
  EXPECT_EQ(r.ptr, end) << std::string(buf, end);
  return value;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(StreamCheck, NumbersAsReadAreBitForBitWhatTheFileGivesBack) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> decade(-14, 22);
  int tested = 0;
  for (int n = 0; n < 200000; ++n) {
    const double v = unit(rng) * std::pow(10.0, decade(rng));
    ++tested;
    ASSERT_TRUE(SameBits(TrajectoryNumberAsRead(v), ReadBack(v))) << fmt::format("{:.17g}", v);
  }
  // Edges: zeros, the rounding boundary at 5e-12, the 2^53 limit of exact
  // scaled integers (9e4), the switch to the general form at 1e7, non-finite.
  for (const double v :
       {0.0, -0.0, 5e-12, -5e-12, 4.999999e-12, 1e-11, -1e-11, 0.1, 0.3, 90071.99254740991,
        90071.99254740993, -90072.0, 99999.99999999999, 9999999.999999, 1e7, -1e7, 1.5e300,
        std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::max()}) {
    EXPECT_TRUE(SameBits(TrajectoryNumberAsRead(v), ReadBack(v))) << fmt::format("{:.17g}", v);
  }
  EXPECT_TRUE(std::isnan(TrajectoryNumberAsRead(std::numeric_limits<double>::quiet_NaN())));
  EXPECT_EQ(tested, 200000);
}

ScenarioConfig Sim2(double rate, uint64_t seed, double duration_s,
                    const std::string& name = "sim-2") {
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath(name));
  sc.policy = "ttr";
  sc.traffic.mode = TrafficMode::kHomogeneous;
  sc.traffic.rate_per_lane = rate;
  sc.seed = seed;
  sc.timing.duration_s = duration_s;
  sc.timing.warmup_s = 10.0;
  sc.Validate();
  return sc;
}

// Runs one stream writing every file and collecting the rows, then checks
// the directory both ways.
intman_check::CheckReport ExpectSameReportBothWays(const std::string& backend,
                                                   const std::string& name,
                                                   const intman_check::CheckOptions& options,
                                                   const std::string& scenario = "sim-2") {
  const auto dir = testing::FreshTempDir(name);
  NetworkCache networks;
  RunConfig choices;
  choices.world = backend;
  PreparedRun run = PrepareRun(Sim2(scenario == "sim-2" ? 0.15 : 0.1, 5, 60.0, scenario), choices,
                               TestWorlds(), networks);
  TrajectoryRowsObserver rows;
  {
    OutputDirectory out((dir / "run").string(), OutputKind::kRun);
    const auto outputs = RunFileOutputs(out, run.spec);
    std::vector<RunObserver*> observers{&rows};
    for (const auto& o : outputs) observers.push_back(o.get());
    const RunResult r = Execute(run, observers);
    EXPECT_GT(r.robots_admitted, 20);
    out.Commit();
  }
  const auto from_file = intman_check::CheckRunDirectory(dir / "run", options);
  const auto from_memory = intman_check::CheckRunDirectory(dir / "run", rows.rows(), options);
  EXPECT_GT(from_file.rows, 10000u);
  EXPECT_EQ(intman_check::ReportToJson(from_memory), intman_check::ReportToJson(from_file));
  return from_file;
}

TEST(StreamCheck, KinematicRunGivesTheFilesReport) {
  const auto report = ExpectSameReportBothWays("kinematic", "stream_check_kinematic", {});
  EXPECT_EQ(report.total_violations(), 0u) << intman_check::FormatReport(report);
}

// SUMO's rows have x_plan and poses. A tolerance of 0 turns the 1e-11
// rounding of the written numbers into dynamics violations, so the two
// reports agree on violations too, not only on none.
TEST(StreamCheck, SumoRunGivesTheFilesReportViolationsIncluded) {
  intman_check::CheckOptions strict;
  strict.tol = 0.0;
  strict.max_tracking_error_m = 0.0;
  const auto report = ExpectSameReportBothWays("sumo", "stream_check_sumo", strict);
  EXPECT_TRUE(report.has_poses);
  EXPECT_GT(report.pose_pairs_tested, 0u);
  EXPECT_GT(report.count(intman_check::Kind::kDynamics), 100u)
      << intman_check::FormatReport(report);
}

// A network's rows carry their junction (docs/design.md §18.4): SUMO on
// the 3 x 3 grid, every junction and link judged both ways alike.
TEST(StreamCheck, ANetworksRunGivesTheFilesReportViolationsIncluded) {
  intman_check::CheckOptions strict;
  strict.tol = 0.0;
  strict.max_tracking_error_m = 0.0;
  const auto report = ExpectSameReportBothWays("sumo", "stream_check_network", strict, "grid3x3");
  EXPECT_GT(report.hand_overs, 100u);
  EXPECT_GT(report.count(intman_check::Kind::kDynamics), 100u)
      << intman_check::FormatReport(report);
}

TEST(StreamCheck, RowsFromMemoryGetTheFilesInputChecks) {
  const auto dir = testing::FreshTempDir("stream_check_bad");
  NetworkCache networks;
  RunConfig choices;
  choices.world = "kinematic";
  PreparedRun run = PrepareRun(Sim2(0.1, 2, 30.0), choices, TestWorlds(), networks);
  TrajectoryRowsObserver rows;
  {
    OutputDirectory out((dir / "run").string(), OutputKind::kRun);
    const auto outputs = RunFileOutputs(out, run.spec, {.trajectories_csv = false});
    std::vector<RunObserver*> observers{&rows};
    for (const auto& o : outputs) observers.push_back(o.get());
    Execute(run, observers);
    out.Commit();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "run" / "trajectories.csv"));
  auto bad = rows.rows();
  ASSERT_GT(bad.rows.size(), 10u);
  bad.rows[9].v = std::numeric_limits<double>::infinity();
  try {
    intman_check::CheckRunDirectory(dir / "run", bad);
    ADD_FAILURE() << "no InputError";
  } catch (const intman_check::InputError& e) {
    EXPECT_STREQ(e.what(),
                 "trajectories.csv (in memory):11: column \"v\": not a finite number (\"inf\")");
  }
  bad = rows.rows();
  bad.rows[0].lane.clear();
  EXPECT_THROW(intman_check::CheckRunDirectory(dir / "run", bad), intman_check::InputError);
  EXPECT_EQ(intman_check::CheckRunDirectory(dir / "run", rows.rows()).total_violations(), 0u);
}

}  // namespace
}  // namespace intman
