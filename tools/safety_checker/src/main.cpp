// intman-check: verifies the safety of a recorded run directory.
// Exit code 0: no violations, 1: violations found, 2: bad input or options.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>

#include "intman_check/checker.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "Independent safety checker for IntMan run directories: bounds (3), dynamics, rear-end "
      "safety (6), intersection safety (4) and file consistency.\n"
      "Optional columns of trajectories.csv turn on two more checks:\n"
      "  x_plan: the planned x [m]; the report gives max |x - x_plan| (the tracking error), and "
      "--max-tracking-error makes rows above it violations (kind \"tracking\").\n"
      "  pos_x, pos_y, angle: the world pose (SUMO's Vehicle.getPosition, the front bumper "
      "centre in the network frame [m], and Vehicle.getAngle, navigational degrees: 0 = north "
      "(+y), clockwise). Each robot is then a rectangle from its front back by its length "
      "(robots.csv), as wide as its lane (geometry.json lane \"width\" [m]); every pair of "
      "robots at each time is tested with the separating-axis test, and a penetration deeper "
      "than --pose-tol is a violation (kind \"pose_overlap\", amount = depth). The report "
      "gives the number of pose pairs tested.\n"
      "world_poses.csv (the lab), when present: t, robot, pos_x, pos_y, angle, length, width of "
      "every body the world tracks, in the RoI or not; every pair at each time is tested the "
      "same way.\n"
      "Exit code 0: no violations, 1: violations found, 2: bad input."};
  std::string run_dir;
  std::string json_file;
  intman_check::CheckOptions options;
  bool no_dynamics = false;
  bool quiet = false;
  app.add_option("run_dir", run_dir, "run directory (geometry.json, robots.csv, ...)")->required();
  app.add_option("--tol", options.tol,
                 "tolerance: absolute for bounds, gaps and intervals; relative (floor 1) for the "
                 "dynamics and recorded values")
      ->capture_default_str();
  app.add_option("--json", json_file, "also write the report as JSON to this file");
  app.add_option("--max-examples", options.max_examples, "violations listed per kind")
      ->capture_default_str();
  app.add_option("--pose-tol", options.pose_tol_m,
                 "pose footprints must overlap deeper than this to count [m] (robots on adjacent "
                 "lanes touch exactly at their edges)")
      ->capture_default_str();
  double max_tracking_error = -1.0;
  app.add_option("--max-tracking-error", max_tracking_error,
                 "largest allowed |x - x_plan| [m]; without it the tracking error is only "
                 "reported")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--zone-margin", options.zone_margin_m,
                 "for worlds that track within b and plan with L + 2b (the lab: b): (4) and the "
                 "provisional phase are judged this far inside the padded zones [m]")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  bool no_poses = false;
  app.add_flag("--no-poses", no_poses,
               "skip the pose footprint test (to see the other checks of a run with a known pose "
               "overlap)");
  app.add_flag("--no-dynamics", no_dynamics,
               "skip the double-integrator check (worlds that report measured states)");
  app.add_flag("-q,--quiet", quiet, "print only the result line");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  options.check_dynamics = !no_dynamics;
  options.check_poses = !no_poses;
  if (max_tracking_error >= 0.0) options.max_tracking_error_m = max_tracking_error;

  intman_check::CheckReport report;
  try {
    report = intman_check::CheckRunDirectory(run_dir, options);
  } catch (const intman_check::InputError& e) {
    fmt::print(stderr, "intman-check: error: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "intman-check: error: {}: {}\n", run_dir, e.what());
    return 2;
  }
  if (!json_file.empty()) {
    std::ofstream out(json_file);
    out << intman_check::ReportToJson(report);
    out.close();
    if (!out) {
      fmt::print(stderr, "intman-check: error: {}: cannot write the JSON report\n", json_file);
      return 2;
    }
  }
  if (quiet) {
    if (report.ok()) {
      fmt::print("intman-check: {}: OK, no violations\n", run_dir);
    } else {
      fmt::print("intman-check: {}: FAILED, {} violations\n", run_dir, report.total_violations());
    }
  } else {
    fmt::print("{}", intman_check::FormatReport(report));
  }
  return report.ok() ? 0 : 1;
}
