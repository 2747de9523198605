// The safety checker's world-pose checks (tools/safety_checker): footprint
// overlap from pos_x, pos_y, angle and the tracking error from x_plan, on
// small synthetic run directories in which nothing else is wrong.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <intman_check/checker.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "run_helpers.hpp"

namespace {

namespace fs = std::filesystem;
using intman_check::CheckOptions;
using intman_check::CheckReport;
using intman_check::CheckRunDirectory;
using intman_check::Footprint;
using intman_check::FootprintFromPose;
using intman_check::Kind;
using intman_check::PenetrationDepth;

// Lanes 1 and 2 are adjacent parallel lanes (compatible), lane 3 crosses
// both; all 0.7 m wide. Robots 0.75 m long.
constexpr double kApproach = 7.0;
constexpr double kLaneWidth = 0.7;
constexpr double kLength = 0.75;
constexpr double kDt = 0.1;
constexpr int kSteps = 3;

// A robot that stands at its RoI entry (x = -d, v = 0) for kSteps steps,
// so that every other check passes, at a world pose of our choosing.
struct Standing {
  int id;
  int lane;
  double front_x, front_y, angle_deg;
  std::optional<double> x_plan_offset;  // x_plan = x + offset at the middle step
};

void WriteFile(const fs::path& file, const std::string& text) { std::ofstream(file) << text; }

// `widths`: write the lanes' "width" into geometry.json; `columns`: the
// optional columns of trajectories.csv.
fs::path WriteRun(const std::string& name, const std::vector<Standing>& robots, bool widths = true,
                  const std::string& columns = "x_plan,pos_x,pos_y,angle") {
  const fs::path dir = intman::testing::FreshTempDir("pose_check_" + name);
  std::string lanes;
  for (int l = 1; l <= 3; ++l) {
    lanes += fmt::format(
        R"({}{{"id": {}, "approach_length": {}, "intersection_length": 2.8, "exit_length": 7,
          "conflicts": {}{}}})",
        l == 1 ? "" : ",\n", l, kApproach, l == 3 ? "[1, 2]" : "[3]",
        widths ? fmt::format(R"(, "width": {})", kLaneWidth) : "");
  }
  WriteFile(dir / "geometry.json", "{\"lanes\": [\n" + lanes + "\n]}\n");
  WriteFile(dir / "summary.json",
            fmt::format(R"({{"umin": -2, "umax": 2, "sim_step_s": {}, "end_time_s": {}}})", kDt,
                        (kSteps - 1) * kDt));
  std::string csv =
      "robot,lane,priority,vmax,length,t_tentative,t_arrival,v_arrival,t_coord,t_enter,t_exit,"
      "provisional_phases\n";
  for (const Standing& r : robots)
    csv += fmt::format("{},{},1,1.5,{},0,0,0,,,,1\n", r.id, r.lane, kLength);
  WriteFile(dir / "robots.csv", csv);
  std::string traj = "t,robot,lane,x,v,u,phase" + (columns.empty() ? "" : "," + columns) + "\n";
  for (int k = 0; k < kSteps; ++k) {
    for (const Standing& r : robots) {
      const double x = -kApproach;
      const double x_plan = x + (k == 1 && r.x_plan_offset ? *r.x_plan_offset : 0.0);
      traj += fmt::format("{},{},{},{},0,0,provisional", k * kDt, r.id, r.lane, x);
      if (columns == "x_plan,pos_x,pos_y,angle") {
        traj += fmt::format(",{},{},{},{}", x_plan, r.front_x, r.front_y, r.angle_deg);
      } else if (columns == "x_plan") {
        traj += fmt::format(",{}", x_plan);
      } else if (!columns.empty()) {
        // Any other header: the pose fields are left empty.
        for (size_t c = 0;
             c < static_cast<size_t>(std::count(columns.begin(), columns.end(), ',')) + 1; ++c)
          traj += ",";
      }
      traj += "\n";
    }
  }
  WriteFile(dir / "trajectories.csv", traj);
  return dir;
}

std::string Counts(const CheckReport& report) {
  std::string out;
  for (int k = 0; k < intman_check::kNumKinds; ++k) {
    const auto kind = static_cast<Kind>(k);
    if (report.count(kind) > 0)
      out += fmt::format("{}={} ", intman_check::KindName(kind), report.count(kind));
  }
  return out.empty() ? "none" : out;
}

// Only pose overlaps (or nothing) are expected: the runs are clean otherwise.
void ExpectOnlyPoseOverlaps(const CheckReport& report, std::size_t count) {
  EXPECT_EQ(report.count(Kind::kPoseOverlap), count) << intman_check::FormatReport(report);
  EXPECT_EQ(report.total_violations(), count) << Counts(report);
}

// Two robots heading south (angle 180) side by side, centre lines `spacing` apart.
std::vector<Standing> SideBySide(double spacing) {
  return {{1, 1, 0.0, 0.0, 180.0, {}}, {2, 2, spacing, 0.0, 180.0, {}}};
}

TEST(PoseCheck, OverlapOfOneCentimetreIsCaught) {
  const CheckReport report = CheckRunDirectory(WriteRun("overlap_1cm", SideBySide(0.69)));
  ExpectOnlyPoseOverlaps(report, kSteps);  // once per time step
  EXPECT_TRUE(report.has_poses);
  EXPECT_EQ(report.pose_rows, 2u * kSteps);
  EXPECT_EQ(report.pose_pairs_tested, 1u * kSteps);
  EXPECT_NEAR(report[Kind::kPoseOverlap].worst, 0.01, 1e-9);
  const auto& ex = report[Kind::kPoseOverlap].examples.front();
  EXPECT_EQ(ex.robot, 1);
  EXPECT_EQ(ex.other, 2);
  EXPECT_DOUBLE_EQ(ex.t, 0.0);
}

TEST(PoseCheck, RobotsTouchingOnAdjacentLanesDoNotOverlap) {
  // Centre lines one lane width apart: the footprints share an edge.
  const CheckReport touching = CheckRunDirectory(WriteRun("touching", SideBySide(kLaneWidth)));
  ExpectOnlyPoseOverlaps(touching, 0);
  EXPECT_EQ(touching.pose_pairs_tested, 1u * kSteps);
  // Rounding of the poses by less than pose_tol_m is absorbed ...
  const fs::path rounded = WriteRun("touching_rounded", SideBySide(kLaneWidth - 1e-7));
  ExpectOnlyPoseOverlaps(CheckRunDirectory(rounded), 0);
  // ... because of the tolerance: without it, the same run overlaps.
  CheckOptions strict;
  strict.pose_tol_m = 0.0;
  CheckOptions off = strict;
  off.check_poses = false;  // and switched off, nothing is tested
  const CheckReport skipped = CheckRunDirectory(rounded, off);
  ExpectOnlyPoseOverlaps(skipped, 0);
  EXPECT_EQ(skipped.pose_pairs_tested, 0u);
  EXPECT_EQ(skipped.pose_rows, 2u * kSteps);
  const CheckReport report = CheckRunDirectory(rounded, strict);
  ExpectOnlyPoseOverlaps(report, kSteps);
  EXPECT_NEAR(report[Kind::kPoseOverlap].worst, 1e-7, 1e-12);
}

TEST(PoseCheck, RotatedFootprintsAreSeparatedByTheirOwnAxes) {
  // Robot 1 heads north-east (45 deg) with its front at the origin: its front
  // edge lies on x + y = 0. Robot 2 heads north on lane 3 with its rear-left
  // corner at (0.1, 0): the bounding boxes overlap, the rectangles do not.
  const auto corner = [](double x, double y) {
    return Standing{2, 3, x + kLaneWidth / 2, y + kLength, 0.0, {}};
  };
  const Standing ne{1, 1, 0.0, 0.0, 45.0, {}};
  ExpectOnlyPoseOverlaps(CheckRunDirectory(WriteRun("rotated_apart", {ne, corner(0.1, 0.0)})), 0);
  // With the corner at (-0.05, 0) it is 0.05 / sqrt(2) deep past that edge.
  const CheckReport report =
      CheckRunDirectory(WriteRun("rotated_overlap", {ne, corner(-0.05, 0.0)}));
  ExpectOnlyPoseOverlaps(report, kSteps);
  EXPECT_NEAR(report[Kind::kPoseOverlap].worst, 0.05 / std::sqrt(2.0), 1e-9);
}

TEST(PoseCheck, FootprintFollowsSumosPoseConvention) {
  // Front at (1, 2), heading east (90 deg): the body lies west of the front.
  const Footprint f = FootprintFromPose(1.0, 2.0, 90.0, 0.8, 0.4);
  EXPECT_NEAR(f.hx, 1.0, 1e-12);
  EXPECT_NEAR(f.hy, 0.0, 1e-12);
  EXPECT_NEAR(f.cx, 0.6, 1e-12);
  EXPECT_NEAR(f.cy, 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(f.half_length, 0.4);
  EXPECT_DOUBLE_EQ(f.half_width, 0.2);
  // Nose to tail on one line: touching gives 0, a gap a negative depth.
  const Footprint behind = FootprintFromPose(0.2, 2.0, 90.0, 0.8, 0.4);
  EXPECT_NEAR(PenetrationDepth(f, behind), 0.0, 1e-12);
  EXPECT_NEAR(PenetrationDepth(f, FootprintFromPose(0.1, 2.0, 90.0, 0.8, 0.4)), -0.1, 1e-12);
  EXPECT_NEAR(PenetrationDepth(f, FootprintFromPose(0.3, 2.0, 90.0, 0.8, 0.4)), 0.1, 1e-12);
  // Symmetric.
  const Footprint tilted = FootprintFromPose(0.5, 2.3, 30.0, 0.8, 0.4);
  EXPECT_NEAR(PenetrationDepth(f, tilted), PenetrationDepth(tilted, f), 1e-12);
}

TEST(PoseCheck, TrackingErrorIsReportedAndOptionallyLimited) {
  std::vector<Standing> robots = SideBySide(1.0);
  robots[1].x_plan_offset = 0.03;  // robot 2 is 3 cm behind its plan at t = 0.1
  const fs::path dir = WriteRun("tracking", robots);
  const CheckReport info = CheckRunDirectory(dir);
  EXPECT_EQ(info.total_violations(), 0u) << Counts(info);
  EXPECT_EQ(info.tracking_rows, 2u * kSteps);
  EXPECT_NEAR(info.max_tracking_error_m, 0.03, 1e-12);
  EXPECT_EQ(info.max_tracking_error_robot, 2);
  EXPECT_NEAR(info.max_tracking_error_t, 0.1, 1e-12);
  CheckOptions limited;
  limited.max_tracking_error_m = 0.02;
  const CheckReport report = CheckRunDirectory(dir, limited);
  EXPECT_EQ(report.count(Kind::kTracking), 1u) << Counts(report);
  EXPECT_EQ(report.total_violations(), 1u) << Counts(report);
  EXPECT_NEAR(report[Kind::kTracking].worst, 0.01, 1e-12);  // the excess over the limit
  EXPECT_EQ(report[Kind::kTracking].examples.front().robot, 2);
  limited.max_tracking_error_m = 0.05;
  EXPECT_EQ(CheckRunDirectory(dir, limited).total_violations(), 0u);
}

TEST(PoseCheck, RunsWithoutTheOptionalColumnsSkipBothChecks) {
  const CheckReport report = CheckRunDirectory(WriteRun("no_columns", SideBySide(0.5), true, ""));
  EXPECT_EQ(report.total_violations(), 0u) << Counts(report);
  EXPECT_FALSE(report.has_poses);
  EXPECT_EQ(report.pose_pairs_tested, 0u);
  EXPECT_EQ(report.tracking_rows, 0u);
  // x_plan alone: tracking, no poses.
  const CheckReport plan_only =
      CheckRunDirectory(WriteRun("x_plan_only", SideBySide(0.5), true, "x_plan"));
  EXPECT_FALSE(plan_only.has_poses);
  EXPECT_EQ(plan_only.tracking_rows, 2u * kSteps);
  // Columns present, fields empty: no pose for those rows, which are then
  // unchecked footprints: missing data, not a pass.
  const CheckReport empty = CheckRunDirectory(
      WriteRun("empty_fields", SideBySide(0.5), true, "x_plan,pos_x,pos_y,angle,extra"));
  EXPECT_TRUE(empty.has_poses);
  EXPECT_EQ(empty.pose_rows, 0u);
  EXPECT_EQ(empty.tracking_rows, 0u);
  EXPECT_EQ(empty.count(Kind::kMissingData), 1u) << Counts(empty);
  EXPECT_EQ(empty.total_violations(), 1u) << Counts(empty);
  // --no-poses: the footprints were not asked for.
  CheckOptions no_poses;
  no_poses.check_poses = false;
  EXPECT_EQ(CheckRunDirectory(WriteRun("empty_fields_no_poses", SideBySide(0.5), true,
                                       "x_plan,pos_x,pos_y,angle,extra"),
                              no_poses)
                .total_violations(),
            0u);
}

TEST(PoseCheck, PosesWithoutLaneWidthsAreAnInconsistency) {
  const CheckReport report = CheckRunDirectory(WriteRun("no_width", SideBySide(0.5), false));
  EXPECT_EQ(report.count(Kind::kConsistency), 1u) << intman_check::FormatReport(report);
  EXPECT_EQ(report.count(Kind::kPoseOverlap), 0u);
  EXPECT_EQ(report.pose_pairs_tested, 0u);
}

TEST(PoseCheck, IncompletePosesAreInputErrors) {
  const fs::path partial_header = WriteRun("partial_header", SideBySide(1.0), true, "pos_x,pos_y");
  try {
    CheckRunDirectory(partial_header);
    ADD_FAILURE() << "no error for a header with pos_x, pos_y but no angle";
  } catch (const intman_check::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("trajectories.csv"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("angle"), std::string::npos) << e.what();
  }
  const fs::path dir = WriteRun("partial_row", SideBySide(1.0));
  std::ifstream in(dir / "trajectories.csv");
  std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  text += "0.3,1,1,-7,0,0,provisional,-7,0,0,\n";  // line 8: no angle
  WriteFile(dir / "trajectories.csv", text);
  try {
    CheckRunDirectory(dir);
    ADD_FAILURE() << "no error for a row without angle";
  } catch (const intman_check::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("trajectories.csv:8"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("angle"), std::string::npos) << e.what();
  }
  CheckOptions bad;
  bad.pose_tol_m = -1.0;
  EXPECT_THROW(CheckRunDirectory(dir, bad), intman_check::InputError);
}

TEST(PoseCheck, ExecutableDocumentsAndReportsThePoseChecks) {
  using intman::testing::CheckerExe;
  using intman::testing::RunCommand;
  const auto help = RunCommand(fmt::format("'{}' --help", CheckerExe()));
  EXPECT_EQ(help.exit_code, 0) << help.output;
  for (const char* word : {"x_plan", "pos_x", "pos_y", "angle", "--pose-tol", "--no-poses",
                           "--max-tracking-error", "pose_overlap", "tracking", "width"})
    EXPECT_NE(help.output.find(word), std::string::npos) << word << "\n" << help.output;

  const fs::path dir = WriteRun("exe", SideBySide(0.69));
  const auto run = RunCommand(fmt::format("'{}' '{}'", CheckerExe(), dir.string()));
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("pose_overlap"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find(fmt::format("{} pose pairs tested", kSteps)), std::string::npos)
      << run.output;
  // A tolerance above the 1 cm overlap lets it pass; a tracking limit below
  // the (zero) tracking error of this run changes nothing.
  const auto loose = RunCommand(
      fmt::format("'{}' '{}' --pose-tol 0.02 --max-tracking-error 0", CheckerExe(), dir.string()));
  EXPECT_EQ(loose.exit_code, 0) << loose.output;
  EXPECT_NE(loose.output.find("max |x - x_plan| = 0 m"), std::string::npos) << loose.output;
  const auto json_path = dir / "check.json";
  RunCommand(fmt::format("'{}' '{}' --json '{}'", CheckerExe(), dir.string(), json_path.string()));
  std::ifstream in(json_path);
  const auto json = nlohmann::json::parse(in);
  EXPECT_EQ(json["pose_pairs_tested"].get<int>(), kSteps);
  EXPECT_EQ(json["violations"]["pose_overlap"]["count"].get<int>(), kSteps);
}

}  // namespace
