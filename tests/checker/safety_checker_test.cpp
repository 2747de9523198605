// Integration tests of the independent safety checker (tools/safety_checker)
// on small synthetic run directories with exact double-integrator samples.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <intman_check/checker.hpp>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "run_helpers.hpp"

namespace {

namespace fs = std::filesystem;
using intman_check::CheckOptions;
using intman_check::CheckReport;
using intman_check::CheckRunDirectory;
using intman_check::InputError;
using intman_check::Kind;

// Geometry of the synthetic runs: lanes 1 and 2 cross (conflict), lane 3
// conflicts with nothing. d = 7, w = 2.8, e = 3; robots 0.75 m long.
constexpr double kApproach = 7.0;
constexpr double kWidth = 2.8;
constexpr double kExit = 3.0;

struct Segment {
  double t;  // from this absolute time on ...
  double u;  // ... this acceleration
};

struct RobotSpec {
  std::int64_t id;
  int lane;
  double t_arrival;
  double v0;
  double t_coord;  // rows at t >= t_coord are "coordinated"
  std::vector<Segment> u;
  double vmax = 1.5;
  double length = 0.75;
};

struct RobotRecord {
  std::int64_t id;
  int lane;
  double priority, vmax, length, t_tentative, t_arrival, v_arrival;
  std::optional<double> t_coord, t_enter, t_exit;
  int provisional_phases;
};

struct TrajRow {
  double t;
  std::int64_t robot;
  int lane;
  double x, v, u;
  bool coordinated;
};

struct SynthRun {
  double dt = 0.125;
  std::vector<RobotRecord> robots;
  std::vector<TrajRow> rows;

  RobotRecord& Robot(std::int64_t id) {
    for (RobotRecord& r : robots) {
      if (r.id == id) return r;
    }
    throw std::logic_error("no robot");
  }
  TrajRow& Row(std::int64_t id, double t) {
    for (TrajRow& r : rows) {
      if (r.robot == id && std::fabs(r.t - t) < 1e-9) return r;
    }
    throw std::logic_error("no row");
  }
};

// Exact (in the checker's sense) double-integrator samples of each robot
// from its arrival until it leaves the RoI.
SynthRun Simulate(const std::vector<RobotSpec>& specs, double dt) {
  SynthRun run;
  run.dt = dt;
  for (const RobotSpec& s : specs) {
    RobotRecord rec{s.id,        s.lane, 1.0,       s.vmax, s.length, s.t_arrival - 0.05,
                    s.t_arrival, s.v0,   s.t_coord, {},     {},       1};
    auto k = std::llround(s.t_arrival / dt);
    double x = -kApproach, v = s.v0;
    while (x < kWidth + kExit) {
      const double t = static_cast<double>(k) * dt;
      double u = 0.0;
      for (const Segment& seg : s.u) {
        if (seg.t <= t + 1e-9) u = seg.u;
      }
      if (!rec.t_enter && x > 0.0) rec.t_enter = t;
      if (!rec.t_exit && x >= kWidth + s.length) rec.t_exit = t;
      run.rows.push_back({t, s.id, s.lane, x, v, u, t >= s.t_coord - 1e-9});
      x = x + v * dt + 0.5 * u * dt * dt;
      v = v + u * dt;
      ++k;
    }
    run.robots.push_back(rec);
  }
  std::stable_sort(run.rows.begin(), run.rows.end(),
                   [](const TrajRow& a, const TrajRow& b) { return a.t < b.t; });
  return run;
}

// The clean scenario. Robot 1 (lane 1) crosses first, robot 3 (lane 2)
// second, robot 2 (lane 1, behind robot 1) waits stopped and crosses last.
// All switching times are multiples of 0.5 s so that dt = 0.1 works too.
std::vector<RobotSpec> CleanSpecs() {
  return {
      {1, 1, 0.0, 1.0, 1.0, {{0.0, 0.0}, {1.0, 1.0}, {1.5, 0.0}}},
      {2, 1, 2.0, 0.5, 14.0, {{2.0, -0.5}, {3.0, 0.0}, {14.0, 1.0}, {15.5, 0.0}}},
      {3, 2, 5.0, 1.0, 8.0, {{5.0, 0.0}}},
  };
}

std::string Num(double x) { return fmt::format("{}", x); }
std::string Opt(const std::optional<double>& x) { return x ? Num(*x) : ""; }

void WriteFile(const fs::path& file, const std::string& text) {
  std::ofstream out(file);
  out << text;
}

void WriteRun(const SynthRun& run, const fs::path& dir) {
  WriteFile(dir / "geometry.json", fmt::format(R"({{"lanes": [
  {{"id": 1, "approach_length": {0}, "intersection_length": {1}, "exit_length": {2},
    "conflicts": [2], "name": "north straight"}},
  {{"id": 2, "approach_length": {0}, "intersection_length": {1}, "exit_length": {2},
    "conflicts": [], "shape": [[0, 0], [1, 1]]}},
  {{"id": 3, "approach_length": {0}, "intersection_length": {1}, "exit_length": {2},
    "conflicts": []}}
], "source": "synthetic"}})",
                                               kApproach, kWidth, kExit));
  // The run ends with its last row (a run written by intman says so).
  double end = 0.0;
  for (const TrajRow& r : run.rows) end = std::max(end, r.t);
  WriteFile(dir / "summary.json",
            fmt::format(R"({{"scenario": "test", "policy": "cfifo", "umin": -2, "umax": 2,
"plan_step_s": 0.5, "sim_step_s": {}, "end_time_s": {}, "objective": 1.0, "safety_violations": 0}})",
                        run.dt, end));
  std::string robots =
      "robot,lane,priority,vmax,length,t_tentative,t_arrival,v_arrival,t_coord,t_enter,t_exit,"
      "provisional_phases\n";
  for (const RobotRecord& r : run.robots) {
    robots += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{}\n", r.id, r.lane, Num(r.priority),
                          Num(r.vmax), Num(r.length), Num(r.t_tentative), Num(r.t_arrival),
                          Num(r.v_arrival), Opt(r.t_coord), Opt(r.t_enter), Opt(r.t_exit),
                          r.provisional_phases);
  }
  WriteFile(dir / "robots.csv", robots);
  std::string traj = "t,robot,lane,x,v,u,phase,x_plan\n";
  for (const TrajRow& r : run.rows) {
    traj += fmt::format("{},{},{},{},{},{},{},{}\n", Num(r.t), r.robot, r.lane, Num(r.x), Num(r.v),
                        Num(r.u), r.coordinated ? "coordinated" : "provisional", Num(r.x));
  }
  WriteFile(dir / "trajectories.csv", traj);
}

CheckReport Check(const SynthRun& run, const std::string& name, CheckOptions options = {}) {
  const fs::path dir = intman::testing::FreshTempDir("checker_" + name);
  WriteRun(run, dir);
  return CheckRunDirectory(dir, options);
}

// Kinds with a non-zero count, for readable failure messages.
std::string Counts(const CheckReport& report) {
  std::string out;
  for (int k = 0; k < intman_check::kNumKinds; ++k) {
    const auto kind = static_cast<Kind>(k);
    if (report.count(kind) > 0) {
      out += fmt::format("{}={} ", intman_check::KindName(kind), report.count(kind));
    }
  }
  return out.empty() ? "none" : out;
}

// Expects violations of exactly the given kinds (each at least once).
void ExpectKinds(const CheckReport& report, const std::vector<Kind>& kinds) {
  for (int k = 0; k < intman_check::kNumKinds; ++k) {
    const auto kind = static_cast<Kind>(k);
    const bool expected = std::find(kinds.begin(), kinds.end(), kind) != kinds.end();
    if (expected) {
      EXPECT_GT(report.count(kind), 0u)
          << intman_check::KindName(kind) << "; got " << Counts(report);
    } else {
      EXPECT_EQ(report.count(kind), 0u)
          << intman_check::KindName(kind) << "; got " << Counts(report) << "\n"
          << intman_check::FormatReport(report);
    }
  }
}

TEST(SafetyChecker, CleanRunHasNoViolations) {
  for (const double dt : {0.125, 0.1, 0.05}) {
    SCOPED_TRACE(fmt::format("dt = {}", dt));
    const SynthRun run = Simulate(CleanSpecs(), dt);
    const CheckReport report = Check(run, "clean");
    EXPECT_EQ(report.total_violations(), 0u) << intman_check::FormatReport(report);
    EXPECT_TRUE(report.ok());
    EXPECT_EQ(report.robots, 3u);
    EXPECT_EQ(report.robots_with_rows, 3u);
    EXPECT_EQ(report.rows, run.rows.size());
    EXPECT_EQ(report.lanes, 3u);
    EXPECT_DOUBLE_EQ(report.dt, dt);
    EXPECT_DOUBLE_EQ(report.umin, -2.0);
    // The scenario really exercises what it should: robot 1 and 3 cross
    // one after the other, robot 2 stops behind robot 1.
    const SynthRun& r = run;
    ASSERT_TRUE(r.robots[0].t_exit && r.robots[2].t_enter);
    EXPECT_LT(*r.robots[0].t_exit, *r.robots[2].t_enter);
    EXPECT_LT(*r.robots[2].t_exit, *r.robots[1].t_enter);
  }
}

TEST(SafetyChecker, CleanRunWithoutSimStepInfersIt) {
  const SynthRun run = Simulate(CleanSpecs(), 0.1);
  const fs::path dir = intman::testing::FreshTempDir("checker_no_sim_step");
  WriteRun(run, dir);
  // The bounds and the end as a run writes them, but no "sim_step_s".
  WriteFile(dir / "summary.json",
            fmt::format(R"({{"policy": "cfifo", "umin": -2, "umax": 2, "end_time_s": {}}})",
                        run.rows.back().t));
  const CheckReport report = CheckRunDirectory(dir);
  EXPECT_EQ(report.total_violations(), 0u) << intman_check::FormatReport(report);
  EXPECT_NEAR(report.dt, 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(report.umin, -2.0);
  EXPECT_DOUBLE_EQ(report.umax, 2.0);
}

TEST(SafetyChecker, DetectsOverlapOnALane) {
  // Robot 2 enters the RoI 0.5 m behind robot 1's front: less than its length.
  auto specs = CleanSpecs();
  specs[1] = {2, 1, 0.5, 1.0, 0.5, {{0.5, 0.0}}};
  const CheckReport report = Check(Simulate(specs, 0.125), "overlap");
  EXPECT_GT(report.count(Kind::kOverlap), 0u) << Counts(report);
  EXPECT_EQ(report.count(Kind::kRearEnd), 0u) << Counts(report);
  const auto& ex = report[Kind::kOverlap].examples;
  ASSERT_FALSE(ex.empty());
  EXPECT_EQ(ex.front().robot, 2);
  EXPECT_EQ(ex.front().other, 1);
  EXPECT_DOUBLE_EQ(ex.front().t, 0.5);
  EXPECT_NEAR(report[Kind::kOverlap].worst, 0.25, 1e-12);
}

TEST(SafetyChecker, DetectsRearEndSafetyWithoutOverlap) {
  // Robot 1 keeps 1 m/s; robot 2 arrives 1 m behind at 1 m/s (safe), speeds
  // up to 1.5 m/s and slows down again: (6) breaks, the footprints never touch.
  auto specs = CleanSpecs();
  specs[0].u = {{0.0, 0.0}};
  specs[1] = {2, 1, 1.0, 1.0, 1.0, {{1.0, 2.0}, {1.25, -2.0}, {1.5, 0.0}}};
  const CheckReport report = Check(Simulate(specs, 0.125), "rear_end");
  ExpectKinds(report, {Kind::kRearEnd});
  EXPECT_NEAR(report[Kind::kRearEnd].worst, 1.0625 - 0.9375, 1e-12);
  EXPECT_EQ(report[Kind::kRearEnd].examples.front().robot, 2);
  EXPECT_DOUBLE_EQ(report[Kind::kRearEnd].examples.front().t, 1.25);
}

TEST(SafetyChecker, DetectsUnsafeAdmission) {
  // Robot 2 arrives 1 m behind robot 1 but faster: (6) fails at its first row.
  auto specs = CleanSpecs();
  specs[1] = {2, 1, 1.0, 1.5, 1.0, {{1.0, -1.0}, {1.5, 0.0}}};
  const CheckReport report = Check(Simulate(specs, 0.125), "admission");
  ExpectKinds(report, {Kind::kAdmission});
  EXPECT_EQ(report.count(Kind::kAdmission), 1u);
  EXPECT_DOUBLE_EQ(report[Kind::kAdmission].examples.front().t, 1.0);
}

TEST(SafetyChecker, DetectsConflictingRobotsInsideAtOnce) {
  // Robot 3 (lane 2) arrives early and fast and crosses while robot 1 is inside.
  auto specs = CleanSpecs();
  specs[2] = {3, 2, 1.0, 1.5, 1.0, {{1.0, 0.0}}};
  const CheckReport report = Check(Simulate(specs, 0.125), "intersection");
  // The recorded intervals overlap as well; nothing else is wrong.
  ExpectKinds(report, {Kind::kIntersection, Kind::kInterval});
  const auto& ex = report[Kind::kIntersection].examples.front();
  EXPECT_TRUE((ex.robot == 1 && ex.other == 3) || (ex.robot == 3 && ex.other == 1));
}

// The checker orders the rows itself (by robot and step, by step and lane):
// the order in which trajectories.csv lists them changes nothing it reports.
TEST(SafetyChecker, RowOrderDoesNotChangeTheReport) {
  auto specs = CleanSpecs();
  specs[1] = {2, 1, 0.5, 1.0, 0.5, {{0.5, 0.0}}};        // overlaps robot 1
  specs[2] = {3, 2, 1.0, 1.5, 1.0, {{1.0, 0.0}}};        // inside with robot 1
  specs.push_back({4, 3, 2.0, 1.0, 2.0, {{2.0, 2.0}}});  // above vmax
  SynthRun run = Simulate(specs, 0.125);
  run.rows.push_back({3.0, 99, 1, 0.0, 0.0, 0.0, false});  // a robot robots.csv lacks
  run.rows.push_back(run.Row(3, 2.0));                     // a duplicate row
  const CheckReport in_order = Check(run, "order_sorted");
  ASSERT_GT(in_order.total_violations(), 0u);
  std::mt19937 rng(7);
  std::shuffle(run.rows.begin(), run.rows.end(), rng);
  const CheckReport shuffled = Check(run, "order_shuffled");
  for (int k = 0; k < intman_check::kNumKinds; ++k) {
    const auto kind = static_cast<Kind>(k);
    SCOPED_TRACE(std::string(intman_check::KindName(kind)));
    EXPECT_EQ(shuffled.count(kind), in_order.count(kind));
    EXPECT_EQ(shuffled[kind].worst, in_order[kind].worst);
    ASSERT_EQ(shuffled[kind].examples.size(), in_order[kind].examples.size());
    for (std::size_t n = 0; n < in_order[kind].examples.size(); ++n) {
      EXPECT_EQ(shuffled[kind].examples[n].detail, in_order[kind].examples[n].detail);
    }
  }
  EXPECT_EQ(shuffled.steps, in_order.steps);
  EXPECT_EQ(shuffled.robots_with_rows, in_order.robots_with_rows);
}

TEST(SafetyChecker, NonConflictingLanesMayShareTheIntersection) {
  // The same timing as above on lane 3, which conflicts with nothing.
  auto specs = CleanSpecs();
  specs[2] = {3, 3, 1.0, 1.5, 1.0, {{1.0, 0.0}}};
  const CheckReport report = Check(Simulate(specs, 0.125), "no_conflict");
  EXPECT_EQ(report.total_violations(), 0u) << intman_check::FormatReport(report);
}

TEST(SafetyChecker, DetectsSpeedAboveVmax) {
  SynthRun run = Simulate(CleanSpecs(), 0.125);
  run.Robot(1).vmax = 1.4;
  const CheckReport report = Check(run, "vmax");
  ExpectKinds(report, {Kind::kSpeedBound});
  EXPECT_NEAR(report[Kind::kSpeedBound].worst, 0.1, 1e-12);
}

TEST(SafetyChecker, DetectsNegativeSpeed) {
  SynthRun run = Simulate(CleanSpecs(), 0.125);
  // Robot 2 stands still from t = 3; a tiny negative speed is within tol, a
  // real one is not (and breaks the dynamics, too).
  run.Row(2, 5.0).v = -1e-12;
  EXPECT_EQ(Check(run, "v_negative_tiny").count(Kind::kSpeedBound), 0u);
  run.Row(2, 5.0).v = -0.01;
  const CheckReport report = Check(run, "v_negative");
  EXPECT_GT(report.count(Kind::kSpeedBound), 0u) << Counts(report);
}

TEST(SafetyChecker, DetectsAccelerationOutOfBounds) {
  // Robot 1 reaches 1.5 m/s with u = 4 for one step: dynamics exact, u too large.
  auto specs = CleanSpecs();
  specs[0].u = {{0.0, 0.0}, {1.0, 4.0}, {1.125, 0.0}};
  const CheckReport report = Check(Simulate(specs, 0.125), "accel");
  ExpectKinds(report, {Kind::kAccelBound});
  EXPECT_EQ(report.count(Kind::kAccelBound), 1u);
  EXPECT_NEAR(report[Kind::kAccelBound].worst, 2.0, 1e-12);
}

TEST(SafetyChecker, DetectsBrokenDynamics) {
  SynthRun run = Simulate(CleanSpecs(), 0.125);
  run.Row(1, 3.0).x += 0.01;
  const CheckReport report = Check(run, "dynamics");
  ExpectKinds(report, {Kind::kDynamics});
  EXPECT_EQ(report.count(Kind::kDynamics), 2u);  // the step into and the step out of it
  EXPECT_NEAR(report[Kind::kDynamics].worst, 0.01, 1e-9);
  // Within tolerance is fine; --no-dynamics skips the check.
  run.Row(1, 3.0).x -= 0.01 - 1e-12;
  EXPECT_EQ(Check(run, "dynamics_tiny").total_violations(), 0u);
  run.Row(1, 3.0).x += 0.01;
  CheckOptions no_dynamics;
  no_dynamics.check_dynamics = false;
  EXPECT_EQ(Check(run, "dynamics_off", no_dynamics).total_violations(), 0u);
}

TEST(SafetyChecker, DetectsMissingRows) {
  SynthRun run = Simulate(CleanSpecs(), 0.125);
  const auto it = std::find_if(run.rows.begin(), run.rows.end(), [](const TrajRow& r) {
    return r.robot == 3 && std::fabs(r.t - 6.0) < 1e-9;
  });
  ASSERT_NE(it, run.rows.end());
  run.rows.erase(it);
  const CheckReport report = Check(run, "gap");
  ExpectKinds(report, {Kind::kDynamics});
  EXPECT_EQ(report.count(Kind::kDynamics), 1u);
}

TEST(SafetyChecker, DetectsEntryInProvisionalPhase) {
  // Robot 3 is coordinated only after it has entered the intersection.
  auto specs = CleanSpecs();
  specs[2].t_coord = 13.0;
  const CheckReport report = Check(Simulate(specs, 0.125), "provisional_entry");
  EXPECT_GT(report.count(Kind::kProvisionalEntry), 0u) << Counts(report);
  EXPECT_EQ(report[Kind::kProvisionalEntry].examples.front().robot, 3);
  EXPECT_DOUBLE_EQ(report[Kind::kProvisionalEntry].examples.front().t, 12.125);
  // It also could not have stopped in time (9), and t_enter < t_coord.
  EXPECT_GT(report.count(Kind::kStopping), 0u);
  EXPECT_GT(report.count(Kind::kConsistency), 0u);
  EXPECT_EQ(report.count(Kind::kIntersection), 0u);
}

TEST(SafetyChecker, DetectsIntervalOverlapInRobotsCsv) {
  SynthRun run = Simulate(CleanSpecs(), 0.125);
  run.Robot(1).t_exit = 13.0;  // the samples say about 7.5
  const CheckReport report = Check(run, "interval");
  // The samples are clean; robots.csv contradicts them.
  ExpectKinds(report, {Kind::kInterval, Kind::kEventTimes});
  EXPECT_EQ(report.count(Kind::kInterval), 1u);
  EXPECT_NEAR(report[Kind::kInterval].worst, 13.0 - *run.Robot(3).t_enter, 1e-12);
}

TEST(SafetyChecker, TouchingIntervalsAreFine) {
  SynthRun run = Simulate(CleanSpecs(), 0.125);
  // By the records only, robot 3 enters exactly when robot 1 exits (this
  // contradicts the samples, which the event-time check reports).
  ASSERT_DOUBLE_EQ(*run.Robot(1).t_exit, 7.5);
  run.Robot(3).t_enter = 7.5;
  EXPECT_EQ(Check(run, "touching").count(Kind::kInterval), 0u);
  run.Robot(3).t_enter = 7.5 - 1e-10;  // within tol
  EXPECT_EQ(Check(run, "touching_tol").count(Kind::kInterval), 0u);
  run.Robot(3).t_enter = 7.5 - 1e-6;
  const CheckReport report = Check(run, "touching_overlap");
  EXPECT_EQ(report.count(Kind::kInterval), 1u);
  EXPECT_NEAR(report[Kind::kInterval].worst, 1e-6, 1e-12);
}

TEST(SafetyChecker, DetectsInconsistentRecords) {
  SynthRun run = Simulate(CleanSpecs(), 0.125);
  run.Robot(2).v_arrival = 0.7;                            // first row has 0.5
  run.Robot(3).t_tentative = 6.0;                          // arrival 5.0 before tentative
  run.rows.push_back({3.0, 99, 1, 0.0, 0.0, 0.0, false});  // unknown robot
  const CheckReport report = Check(run, "consistency");
  ExpectKinds(report, {Kind::kConsistency});
  EXPECT_EQ(report.count(Kind::kConsistency), 3u) << intman_check::FormatReport(report);
}

TEST(SafetyChecker, DetectsWrongEventTimes) {
  SynthRun run = Simulate(CleanSpecs(), 0.125);
  run.Robot(3).t_enter = *run.Robot(3).t_enter + 0.5;
  const CheckReport report = Check(run, "event_times");
  ExpectKinds(report, {Kind::kEventTimes});
  // One step off is within the slack.
  run.Robot(3).t_enter = *run.Robot(3).t_enter - 0.5 - 0.125;
  EXPECT_EQ(Check(run, "event_times_ok").total_violations(), 0u);
}

TEST(SafetyChecker, ReportsReadableLinesAndJson) {
  SynthRun run = Simulate(CleanSpecs(), 0.125);
  run.Robot(1).vmax = 1.4;
  const CheckReport report = Check(run, "report");
  const std::string text = intman_check::FormatReport(report);
  EXPECT_NE(text.find("speed_bound"), std::string::npos) << text;
  EXPECT_NE(text.find("FAILED"), std::string::npos) << text;
  const auto json = nlohmann::json::parse(intman_check::ReportToJson(report));
  EXPECT_EQ(json["total_violations"].get<std::size_t>(), report.total_violations());
  EXPECT_EQ(json["violations"]["speed_bound"]["count"].get<std::size_t>(),
            report.count(Kind::kSpeedBound));
  EXPECT_FALSE(json["ok"].get<bool>());
  EXPECT_LE(report[Kind::kSpeedBound].examples.size(), CheckOptions{}.max_examples);
}

// --- bad input ----------------------------------------------------------------

// Writes a clean run, lets `spoil` damage it, and returns the InputError message.
std::string InputErrorOf(const std::string& name,
                         const std::function<void(const fs::path&)>& spoil) {
  const fs::path dir = intman::testing::FreshTempDir("checker_bad_" + name);
  WriteRun(Simulate(CleanSpecs(), 0.125), dir);
  spoil(dir);
  try {
    CheckRunDirectory(dir);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError for " << name;
  return "";
}

std::string ReadFile(const fs::path& file) {
  std::ifstream in(file);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(SafetyChecker, MissingFileIsAnInputError) {
  for (const char* file : {"geometry.json", "robots.csv", "trajectories.csv", "summary.json"}) {
    const std::string msg =
        InputErrorOf("missing", [&](const fs::path& dir) { fs::remove(dir / file); });
    EXPECT_NE(msg.find(file), std::string::npos) << msg;
  }
}

TEST(SafetyChecker, MalformedRowIsAnInputErrorWithLine) {
  const std::string msg = InputErrorOf("row", [](const fs::path& dir) {
    std::string text = ReadFile(dir / "robots.csv");
    text += "4,1,1,fast,0.75,1,2,0,,,,0\n";  // line 5
    WriteFile(dir / "robots.csv", text);
  });
  EXPECT_NE(msg.find("robots.csv:5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("vmax"), std::string::npos) << msg;

  const std::string few = InputErrorOf("few_columns", [](const fs::path& dir) {
    std::string text = ReadFile(dir / "trajectories.csv");
    text += "1.0,1,1,-6\n";
    WriteFile(dir / "trajectories.csv", text);
  });
  EXPECT_NE(few.find("trajectories.csv"), std::string::npos) << few;

  const std::string phase = InputErrorOf("phase", [](const fs::path& dir) {
    std::string text = ReadFile(dir / "trajectories.csv");
    text += "100,1,1,5,1,0,crossing,5\n";
    WriteFile(dir / "trajectories.csv", text);
  });
  EXPECT_NE(phase.find("trajectories.csv"), std::string::npos) << phase;
  EXPECT_NE(phase.find("phase"), std::string::npos) << phase;
}

TEST(SafetyChecker, MissingColumnIsAnInputError) {
  const std::string msg = InputErrorOf("column", [](const fs::path& dir) {
    std::string text = ReadFile(dir / "trajectories.csv");
    text.replace(text.find(",phase"), 6, "");
    WriteFile(dir / "trajectories.csv", text);
  });
  EXPECT_NE(msg.find("trajectories.csv"), std::string::npos) << msg;
  EXPECT_NE(msg.find("phase"), std::string::npos) << msg;
}

TEST(SafetyChecker, MalformedJsonIsAnInputError) {
  const std::string msg = InputErrorOf("json", [](const fs::path& dir) {
    WriteFile(dir / "geometry.json", R"({"lanes": [{"id": 1, "approach_length": 7,)");
  });
  EXPECT_NE(msg.find("geometry.json"), std::string::npos) << msg;
  const std::string conflicts = InputErrorOf("json_conflicts", [](const fs::path& dir) {
    WriteFile(dir / "geometry.json",
              R"({"lanes": [{"id": 1, "approach_length": 7, "intersection_length": 2.8,
                 "exit_length": 3, "conflicts": [9]}]})");
  });
  EXPECT_NE(conflicts.find("geometry.json"), std::string::npos) << conflicts;
  EXPECT_NE(conflicts.find("9"), std::string::npos) << conflicts;
}

// --- the executable -------------------------------------------------------------

TEST(SafetyChecker, ExecutableExitCodes) {
  using intman::testing::CheckerExe;
  using intman::testing::RunCommand;
  const fs::path clean = intman::testing::FreshTempDir("checker_exe_clean");
  WriteRun(Simulate(CleanSpecs(), 0.1), clean);
  const fs::path json = clean / "check.json";
  auto ok =
      RunCommand(fmt::format("'{}' '{}' --json '{}'", CheckerExe(), clean.string(), json.string()));
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("OK"), std::string::npos) << ok.output;
  ASSERT_TRUE(fs::exists(json));
  EXPECT_EQ(nlohmann::json::parse(ReadFile(json))["total_violations"].get<int>(), 0);

  const fs::path bad = intman::testing::FreshTempDir("checker_exe_violation");
  SynthRun run = Simulate(CleanSpecs(), 0.1);
  run.Robot(1).vmax = 1.4;
  WriteRun(run, bad);
  auto violated = RunCommand(fmt::format("'{}' '{}'", CheckerExe(), bad.string()));
  EXPECT_EQ(violated.exit_code, 1) << violated.output;
  EXPECT_NE(violated.output.find("speed_bound"), std::string::npos) << violated.output;

  fs::remove(bad / "robots.csv");
  auto missing = RunCommand(fmt::format("'{}' '{}'", CheckerExe(), bad.string()));
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  EXPECT_NE(missing.output.find("robots.csv"), std::string::npos) << missing.output;

  auto usage = RunCommand(fmt::format("'{}' --tol", CheckerExe()));
  EXPECT_EQ(usage.exit_code, 2) << usage.output;
}

}  // namespace
