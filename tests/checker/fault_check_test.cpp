// The checker's faults section (docs/design.md §12): small synthetic run
// directories with faults.csv, exact double-integrator samples on lane 3 (a
// lane that conflicts with nothing), d = 7, w = 2.8, e = 3, dt = 0.125 s.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <intman_check/checker.hpp>
#include <optional>
#include <string>
#include <vector>

#include "run_helpers.hpp"

namespace {

namespace fs = std::filesystem;
using intman_check::CheckReport;
using intman_check::CheckRunDirectory;
using intman_check::Kind;

constexpr double kDt = 0.125;
constexpr double kApproach = 7.0, kWidth = 2.8, kExit = 3.0, kLength = 0.75;

struct Segment {
  double t, u;  // from time t on, acceleration u
};

struct Spec {
  std::int64_t id;
  double t_arrival, v0;
  std::vector<Segment> u;
  // Rows in [from, to) are provisional again (t_coord: to); none when to < 0.
  double provisional_from = -1.0, provisional_to = -1.0;
  int lane = 3;
};

struct SynthRun {
  std::string robots, rows;
  double end = 0.0;
};

// Samples of each robot from its arrival until it leaves the RoI or t_stop.
SynthRun Simulate(const std::vector<Spec>& specs, double t_stop) {
  SynthRun run;
  run.robots =
      "robot,lane,priority,vmax,length,t_tentative,t_arrival,v_arrival,t_coord,t_enter,t_exit,"
      "provisional_phases\n";
  run.rows = "t,robot,lane,x,v,u,phase\n";
  for (const Spec& s : specs) {
    std::optional<double> t_enter, t_exit;
    double x = -kApproach, v = s.v0;
    for (auto k = std::llround(s.t_arrival / kDt); x < kWidth + kExit; ++k) {
      const double t = static_cast<double>(k) * kDt;
      if (t > t_stop + 1e-9) break;
      double u = 0.0;
      for (const Segment& seg : s.u)
        if (seg.t <= t + 1e-9) u = seg.u;
      if (!t_enter && x > 0.0) t_enter = t;
      if (!t_exit && x >= kWidth + kLength) t_exit = t;
      const bool provisional = t >= s.provisional_from - 1e-9 && t < s.provisional_to - 1e-9;
      run.rows += fmt::format("{},{},{},{},{},{},{}\n", t, s.id, s.lane, x, v, u,
                              provisional ? "provisional" : "coordinated");
      run.end = std::max(run.end, t);
      x += v * kDt + 0.5 * u * kDt * kDt;
      v += u * kDt;
    }
    auto opt = [](const std::optional<double>& t) { return t ? fmt::format("{}", *t) : ""; };
    run.robots += fmt::format("{},{},1,1.5,{},{},{},{},{},{},{},1\n", s.id, s.lane, kLength,
                              s.t_arrival, s.t_arrival, s.v0,
                              std::max(s.t_arrival, s.provisional_to), opt(t_enter), opt(t_exit));
  }
  return run;
}

void Write(const fs::path& file, const std::string& text) { std::ofstream(file) << text; }

// The run directory, with `faults` as the rows of faults.csv and
// `tolerance` as summary.json's "fault_tolerance" (empty: none).
fs::path WriteRun(const std::string& name, const SynthRun& run, const std::string& faults,
                  const std::string& tolerance) {
  const fs::path dir = intman::testing::FreshTempDir(name);
  Write(dir / "geometry.json", fmt::format(R"({{"lanes": [
  {{"id": 1, "approach_length": {0}, "intersection_length": {1}, "exit_length": {2}, "conflicts": [2]}},
  {{"id": 2, "approach_length": {0}, "intersection_length": {1}, "exit_length": {2}, "conflicts": []}},
  {{"id": 3, "approach_length": {0}, "intersection_length": {1}, "exit_length": {2}, "conflicts": []}}
]}})",
                                           kApproach, kWidth, kExit));
  Write(dir / "summary.json",
        fmt::format(R"({{"umin": -2, "umax": 2, "plan_step_s": 0.5, "sim_step_s": {}, )"
                    R"("end_time_s": {}{}}})",
                    kDt, run.end,
                    tolerance.empty() ? "" : fmt::format(", \"fault_tolerance\": {}", tolerance)));
  Write(dir / "robots.csv", run.robots);
  Write(dir / "trajectories.csv", run.rows);
  // An extra column (t_detected) that the checker takes by its name.
  Write(dir / "faults.csv",
        fmt::format("fault,kind,robot,lane,region,t_begin,t_end,t_known,announced,fraction,origin,"
                    "t_detected\n{}",
                    faults));
  return dir;
}

std::string Report(const CheckReport& r) { return intman_check::FormatReport(r); }

// Robot 1 stalls at t = 3 (brakes from 1 m/s to a stop in 0.5 s), stands
// until t = 8, then drives on; robot 2 follows at 1 m/s and runs into it.
SynthRun StallCollision() {
  return Simulate({{1, 0.0, 1.0, {{0.0, 0.0}, {3.0, -2.0}, {3.5, 0.0}, {8.0, 1.0}, {8.5, 0.0}}},
                   {2, 1.0, 1.0, {{1.0, 0.0}}}},
                  100.0);
}
const char* kStall = "1,stall,1,3,,3,8,,0,1,test faults[0],3.125\n";
const char* kTolerance =
    R"({"enabled": true, "off_plan_tolerance_m": 0.1, "rear_end_margin_m": 0.2, "crossing_margin_s": 0.5})";

TEST(FaultCheck, StallCollisionIsAViolationWithFaultTolerance) {
  const CheckReport r =
      CheckRunDirectory(WriteRun("tolerant", StallCollision(), kStall, kTolerance));
  EXPECT_GT(r.count(Kind::kOverlap), 0u) << Report(r);
  EXPECT_FALSE(r.ok());
  ASSERT_TRUE(r.faults.present);
  EXPECT_TRUE(r.faults.tolerance_enabled);
  ASSERT_EQ(r.faults.faults.size(), 1u);
  EXPECT_TRUE(r.faults.faults[0].inside_design);
  EXPECT_EQ(r.faults.faults[0].violations, r.count(Kind::kOverlap) + r.count(Kind::kRearEnd));
  EXPECT_EQ(r.faults.outside_total(), 0u) << Report(r);
  EXPECT_DOUBLE_EQ(r.faults.faults[0].t_detected, 3.125);
}

TEST(FaultCheck, StallCollisionWithoutFaultToleranceIsOutsideTheDesign) {
  const fs::path dir = WriteRun("intolerant", StallCollision(), kStall, "");
  const CheckReport r = CheckRunDirectory(dir);
  EXPECT_TRUE(r.ok()) << Report(r);
  ASSERT_EQ(r.faults.faults.size(), 1u);
  EXPECT_FALSE(r.faults.faults[0].inside_design);
  EXPECT_GT(r.faults.faults[0].outside_by_kind[static_cast<std::size_t>(Kind::kOverlap)], 0u);
  EXPECT_EQ(r.faults.faults[0].violations, 0u);
  // The program: exit status 0, the collision reported apart, never hidden.
  const auto run = intman::testing::RunCommand(intman::testing::CheckerExe() + " " + dir.string());
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("outside the design (fault 1, stall of robot 1 without fault "
                            "tolerance): robot 2"),
            std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("result: OK, no violations; "), std::string::npos) << run.output;
}

TEST(FaultCheck, CollisionBeforeTheFirstStallStaysAViolation) {
  // The stall begins only at t = 20, after the collision.
  const CheckReport r = CheckRunDirectory(
      WriteRun("before", StallCollision(), "1,stall,1,3,,20,25,,0,1,test faults[0],\n", ""));
  EXPECT_GT(r.count(Kind::kOverlap), 0u) << Report(r);
  ASSERT_TRUE(r.faults.present);
  EXPECT_EQ(r.faults.outside_total(), 0u) << Report(r);
}

// Robot 1 drives at 1 m/s through lane 3's conflict zone, closed from t = 5.
SynthRun ThroughTheZone() { return Simulate({{1, 0.0, 1.0, {{0.0, 0.0}}}}, 100.0); }

TEST(FaultCheck, ClosureIntrusionThatCouldStopIsAViolation) {
  // Announced at t = 2, when robot 1 is at x = -5 at 1 m/s: it could stop.
  const CheckReport r = CheckRunDirectory(WriteRun(
      "closure_stop", ThroughTheZone(), "1,closure,,,3:0:2.8,5,20,2,1,1,test faults[0],\n", ""));
  EXPECT_EQ(r.count(Kind::kClosure), 1u) << Report(r);
  EXPECT_FALSE(r.ok());
  ASSERT_EQ(r.faults.faults.size(), 1u);
  EXPECT_EQ(r.faults.faults[0].violations, 1u);
  EXPECT_EQ(r.faults.faults[0].outside, 0u);
}

// A world that tracks within b plans against zones padded by b: a robot
// standing 0.125 m into the padded zone is outside the zone itself, and with
// --zone-margin 0.2 its closure is judged there, as (4) is (docs/design.md §12).
TEST(FaultCheck, AClosedZoneIsJudgedTheZoneMarginInsideIt) {
  // Braking at 2 m/s^2 from 1 m/s at x = -0.125: at rest at x = 0.125 until t = 20.
  const SynthRun run = Simulate(
      {{1, 0.0, 1.0, {{0.0, 0.0}, {6.875, -2.0}, {7.375, 0.0}, {20.0, 1.0}, {21.5, 0.0}}}}, 100.0);
  const fs::path dir =
      WriteRun("closure_margin", run, "1,closure,,,3:0:2.8,5,20,2,1,1,test faults[0],\n", "");
  const CheckReport plain = CheckRunDirectory(dir);
  EXPECT_EQ(plain.count(Kind::kClosure), 1u) << Report(plain);
  intman_check::CheckOptions o;
  o.zone_margin_m = 0.2;
  const CheckReport margin = CheckRunDirectory(dir, o);
  EXPECT_EQ(margin.count(Kind::kClosure), 0u) << Report(margin);
  // A stretch of the approach is no padded zone: judged as it is.
  const fs::path stretch =
      WriteRun("closure_stretch", run, "1,closure,,,3:-0.1:0.05,5,20,2,1,1,test faults[0],\n", "");
  EXPECT_EQ(CheckRunDirectory(stretch, o).count(Kind::kClosure), 1u);
}

TEST(FaultCheck, ClosureIntrusionThatCouldNotStopIsOutsideTheDesign) {
  // Unannounced, found at t = 7.25 with robot 1 in it (x = 0.25): too late.
  const CheckReport r = CheckRunDirectory(WriteRun(
      "closure_late", ThroughTheZone(), "1,closure,,,3:0:2.8,5,20,7.25,0,1,test faults[0],\n", ""));
  EXPECT_EQ(r.count(Kind::kClosure), 0u) << Report(r);
  EXPECT_TRUE(r.ok()) << Report(r);
  ASSERT_EQ(r.faults.faults.size(), 1u);
  EXPECT_EQ(r.faults.faults[0].outside, 1u) << Report(r);
  EXPECT_NE(Report(r).find("outside the design (fault 1, closure of 3:0:2.8, it could not stop"),
            std::string::npos)
      << Report(r);
}

TEST(FaultCheck, ProvisionalAgainOnceAFaultIsKnownIsTheReaction) {
  // Coordinated on arrival, provisional again in [2, 3) once the closure is
  // announced at t = 2, coordinated again at 3 (t_coord).
  const SynthRun run = Simulate({{1, 0.0, 1.0, {{0.0, 0.0}}, 2.0, 3.0}}, 100.0);
  const char* closure = "1,closure,,,3:0:2.8,5,20,2,1,1,test faults[0],\n";
  const fs::path dir = WriteRun("reprovisioned", run, closure, "");
  const CheckReport with_faults = CheckRunDirectory(dir);
  EXPECT_EQ(with_faults.count(Kind::kConsistency), 0u) << Report(with_faults);
  EXPECT_EQ(with_faults.count(Kind::kEventTimes), 0u) << Report(with_faults);
  // Without faults a coordinated robot never goes back.
  fs::remove(dir / "faults.csv");
  const CheckReport without = CheckRunDirectory(dir);
  EXPECT_GT(without.count(Kind::kConsistency), 0u) << Report(without);
  // Nor before the first fault is known.
  const fs::path early = WriteRun("reprovisioned_early", run,
                                  "1,closure,,,3:0:2.8,5,20,2.5,1,1,test faults[0],\n", "");
  EXPECT_GT(CheckRunDirectory(early).count(Kind::kConsistency), 0u);
}

// Robot 1 stalls at t = 3 and never moves again; the run ends at t = 10.
SynthRun Stuck() {
  return Simulate({{1, 0.0, 1.0, {{0.0, 0.0}, {3.0, -2.0}, {3.5, 0.0}}},
                   {2, 4.0, 0.5, {{4.0, -2.0}, {4.25, 0.0}}}},
                  10.0);
}

TEST(FaultCheck, RobotLeftInTheRoiAfterItsFaultEndedIsAViolation) {
  const CheckReport r =
      CheckRunDirectory(WriteRun("left", Stuck(), "1,stall,1,3,,3,5,,0,1,test faults[0],\n", ""));
  EXPECT_EQ(r.count(Kind::kStillInRoi), 2u) << Report(r);
  EXPECT_EQ(r.faults.still_in_roi, 2u);
  EXPECT_FALSE(r.ok());
}

TEST(FaultCheck, RobotLeftInTheRoiByAStallForGoodIsOutsideTheDesign) {
  // For good: robot 1 and robot 2, stopped behind it, are held by it.
  const CheckReport r =
      CheckRunDirectory(WriteRun("held", Stuck(), "1,stall,1,3,,3,,,0,1,test faults[0],\n", ""));
  EXPECT_EQ(r.count(Kind::kStillInRoi), 0u) << Report(r);
  EXPECT_EQ(r.faults.still_in_roi_outside, 2u) << Report(r);
  EXPECT_TRUE(r.ok()) << Report(r);
}

TEST(FaultCheck, ReportAndJsonHaveTheFaultsSection) {
  const CheckReport r = CheckRunDirectory(WriteRun("json", StallCollision(), kStall, kTolerance));
  const std::string text = Report(r);
  EXPECT_NE(text.find("faults (faults.csv): 1 faults; fault tolerance enabled"), std::string::npos)
      << text;
  const std::string json = intman_check::ReportToJson(r);
  EXPECT_NE(json.find("\"inside_design\": true"), std::string::npos) << json;
  EXPECT_NE(json.find("\"t_detected\": 3.125"), std::string::npos) << json;
}

TEST(FaultCheck, MalformedFaultsCsvIsAnInputError) {
  EXPECT_THROW(CheckRunDirectory(
                   WriteRun("bad_kind", ThroughTheZone(), "1,flood,,,3:0:2.8,5,20,2,1,1,x,\n", "")),
               intman_check::InputError);
  EXPECT_THROW(CheckRunDirectory(WriteRun("bad_region", ThroughTheZone(),
                                          "1,closure,,,9:0:2.8,5,20,2,1,1,x,\n", "")),
               intman_check::InputError);
}

// Robot 1 (lane 1) stalls in the intersection at t = 7.5; robot 2 (lane 2,
// which conflicts with lane 1) waits before it, robot 3 behind robot 2.
SynthRun StalledInTheIntersection() {
  return Simulate({{1, 0.0, 1.0, {{0.0, 0.0}, {7.5, -2.0}, {8.0, 0.0}}, -1, -1, 1},
                   {2, 0.0, 1.0, {{0.0, 0.0}, {5.0, -2.0}, {5.5, 0.0}}, -1, -1, 2},
                   {3, 2.0, 1.0, {{2.0, 0.0}, {3.0, -2.0}, {3.5, 0.0}}, -1, -1, 2}},
                  15.0);
}

TEST(FaultCheck, StallForGoodInTheIntersectionHoldsConflictingLanes) {
  const CheckReport held = CheckRunDirectory(WriteRun(
      "zone_held", StalledInTheIntersection(), "1,stall,1,1,,7.5,,,0,1,test faults[0],\n", ""));
  EXPECT_EQ(held.count(Kind::kStillInRoi), 0u) << Report(held);
  EXPECT_EQ(held.faults.still_in_roi_outside, 3u) << Report(held);
  EXPECT_TRUE(held.ok()) << Report(held);
  // Over at t = 12: nothing holds them any longer.
  const CheckReport over = CheckRunDirectory(WriteRun(
      "zone_over", StalledInTheIntersection(), "1,stall,1,1,,7.5,12,,0,1,test faults[0],\n", ""));
  EXPECT_EQ(over.count(Kind::kStillInRoi), 3u) << Report(over);
}

// Robot 1 crosses lane 3's zone at 1 m/s and stalls in it at t = 7.5 (x = 0.5)
// until t = 9; the zone is closed from t = 8, announced at t = 2, when it
// could have stopped.
SynthRun StalledBeforeTheClosure() {
  return Simulate({{1, 0.0, 1.0, {{0.0, 0.0}, {7.5, -2.0}, {8.0, 0.0}, {9.0, 1.0}, {9.5, 0.0}}}},
                  100.0);
}

TEST(FaultCheck, AClosedStretchHeldByTheRobotsOwnStallIsOutsideTheDesign) {
  const std::string closure = "1,closure,,,3:0:2.8,8,20,2,1,1,test faults[0],\n";
  const CheckReport stalled = CheckRunDirectory(
      WriteRun("closure_own_stall", StalledBeforeTheClosure(),
               closure + "2,stall,1,3,,7.5,9,,0,1,test faults[1],7.625\n", kTolerance));
  EXPECT_EQ(stalled.count(Kind::kClosure), 0u) << Report(stalled);
  EXPECT_TRUE(stalled.ok()) << Report(stalled);
  // The same motion without the stall in faults.csv: it entered a closure it could avoid.
  const CheckReport entered = CheckRunDirectory(
      WriteRun("closure_no_stall", StalledBeforeTheClosure(), closure, kTolerance));
  EXPECT_EQ(entered.count(Kind::kClosure), 1u) << Report(entered);
}

TEST(FaultCheck, ARobotStillMovingWhenTheRunEndsIsReportedNotAViolation) {
  // Robot 2 drives at 1 m/s and the run ends at t = 6 with it on its way.
  const SynthRun run =
      Simulate({{1, 0.0, 1.0, {{0.0, 0.0}, {3.0, -2.0}, {3.5, 0.0}, {4.0, 1.0}, {4.5, 0.0}}},
                {2, 1.0, 1.0, {{1.0, 0.0}}, -1.0, -1.0, 1}},
               6.0);
  const CheckReport r =
      CheckRunDirectory(WriteRun("moving", run, "1,stall,1,3,,3,4,,0,1,test faults[0],\n", ""));
  EXPECT_EQ(r.count(Kind::kStillInRoi), 0u) << Report(r);
  EXPECT_EQ(r.faults.still_moving_at_drain_limit, 2u) << Report(r);
}

}  // namespace
