// intman-check: verifies the safety of a recorded run directory.
// Exit code 0: no violations, 1: violations found, 2: bad input or options.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <system_error>

#include "intman_check/checker.hpp"
#include "report_file.hpp"

namespace {

using intman_check::InputError;

// An option's value as the error shows it ('' for an empty one).
std::string Shown(const std::string& text) { return text.empty() ? "''" : text; }

// The documented bounds of the numeric options (--help): a tolerance or a
// margin beyond them would let violations pass as checked.
constexpr double kMaxTol = 1e-3;
constexpr double kMaxPoseTolM = 0.05;
constexpr double kMaxTrackingErrorM = 10.0;
constexpr double kMaxZoneMarginM = 1.0;
constexpr long long kMaxExamples = 1000;

// `text` as a finite number in [lo, hi], or InputError naming the option.
double Number(const char* option, const std::string& text, double lo, double hi, const char* unit) {
  const char* begin = text.data();
  const char* end = begin + text.size();
  if (begin != end && *begin == '+') ++begin;
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (begin == end || ec != std::errc() || ptr != end || !std::isfinite(value) || value < lo ||
      value > hi) {
    throw InputError(
        fmt::format("{} {}: must be a number in [{}, {}]{}", option, text, lo, hi, unit));
  }
  return value;
}

long long Integer(const char* option, const std::string& text, long long lo, long long hi) {
  const char* begin = text.data();
  const char* end = begin + text.size();
  if (begin != end && *begin == '+') ++begin;
  long long value = 0;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (begin == end || ec != std::errc() || ptr != end || value < lo || value > hi)
    throw InputError(
        fmt::format("{} {}: must be an integer in [{}, {}]", option, Shown(text), lo, hi));
  return value;
}

struct Texts {  // the numeric options as given (nullopt: not given)
  std::optional<std::string> tol, max_examples, pose_tol, max_tracking_error, zone_margin;
};

intman_check::CheckOptions Options(const Texts& t, bool no_dynamics, bool no_poses) {
  intman_check::CheckOptions o;
  if (t.tol) o.tol = Number("--tol", *t.tol, 0.0, kMaxTol, "");
  if (t.max_examples)
    o.max_examples =
        static_cast<std::size_t>(Integer("--max-examples", *t.max_examples, 0, kMaxExamples));
  if (t.pose_tol) o.pose_tol_m = Number("--pose-tol", *t.pose_tol, 0.0, kMaxPoseTolM, " m");
  if (t.max_tracking_error)
    o.max_tracking_error_m =
        Number("--max-tracking-error", *t.max_tracking_error, 0.0, kMaxTrackingErrorM, " m");
  if (t.zone_margin)
    o.zone_margin_m = Number("--zone-margin", *t.zone_margin, 0.0, kMaxZoneMarginM, " m");
  o.check_dynamics = !no_dynamics;
  o.check_poses = !no_poses;
  return o;
}

int Main(int argc, char** argv) {
  CLI::App app{
      "Independent safety checker for IntMan run directories: bounds (3), dynamics, rear-end "
      "safety (6), intersection safety (4), file consistency and coverage.\n"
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
      "lab_log.jsonl (the lab), when present: the time of its e-stop, if it had one; from then "
      "on every robot brakes off its plan, and only collisions (overlap on a lane, pose and "
      "world-pose footprints) and missing data are violations: the report gives the e-stop and "
      "counts what else it found after it apart.\n"
      "faults.csv, when present (a run with faults): a collision at or after the first stall or "
      "lag is a violation when summary.json's \"fault_tolerance\" is enabled, else outside the "
      "design (reported per fault, apart, not a violation); a robot in a closed stretch while it "
      "is closed and known is a violation (kind \"closure\") when it could have stopped before "
      "it when the closure became known, else outside the design; a robot still in the RoI at "
      "the run's end is a violation (kind \"still_in_roi\") unless a fault of it, or a stall or "
      "closure ahead of it on its lane, lasts for good. The report's faults section gives each "
      "fault's kind, whether it is inside the design, its violations and what is outside it.\n"
      "Missing data is a violation (kind \"missing_data\"), never a pass: a robot of robots.csv "
      "without rows, rows that stop while the robot is still in the RoI before the run's end "
      "(summary.json \"end_time_s\"), counts of summary.json (robots_admitted, robots_exited, "
      "robot_steps) that the files fall short of, umin/umax/end_time_s missing, and poses or "
      "world_poses.csv missing from a sumo or lab run (unless --no-poses).\n"
      "Exit code 0: no violations, 1: violations found, 2: bad input (one line "
      "\"intman-check: error: ...\", nothing written)."};
  std::string run_dir;
  std::optional<std::string> json_file;
  Texts texts;
  bool no_dynamics = false;
  bool no_poses = false;
  bool quiet = false;
  bool overwrite = false;
  app.add_option("run_dir", run_dir, "run directory (geometry.json, robots.csv, ...)")->required();
  app.add_option("--tol", texts.tol,
                 fmt::format("tolerance: absolute for bounds, gaps and intervals; relative (floor "
                             "1) for the dynamics and recorded values (default 1e-9, at most {})",
                             kMaxTol));
  app.add_option("--json", json_file,
                 "also write the report as JSON to this new file (an existing file is refused "
                 "unless --overwrite; it is written whole or not at all)");
  app.add_flag("--overwrite", overwrite, "let --json replace an existing file");
  app.add_option("--max-examples", texts.max_examples,
                 fmt::format("violations listed per kind (default 5, at most {})", kMaxExamples));
  app.add_option("--pose-tol", texts.pose_tol,
                 fmt::format("pose footprints must overlap deeper than this to count [m] (robots "
                             "on adjacent lanes touch exactly at their edges; default 1e-6, at "
                             "most {})",
                             kMaxPoseTolM));
  app.add_option("--max-tracking-error", texts.max_tracking_error,
                 fmt::format("largest allowed |x - x_plan| [m], at most {}; without it the "
                             "tracking error is only reported",
                             kMaxTrackingErrorM));
  app.add_option("--zone-margin", texts.zone_margin,
                 fmt::format("for worlds that track within b and plan with L + 2b (the lab: b): "
                             "(4) and the provisional phase are judged this far inside the padded "
                             "zones [m] (default 0, at most {}, and less than half of w + L)",
                             kMaxZoneMarginM));
  app.add_flag("--no-poses", no_poses,
               "skip the pose footprint test (to see the other checks of a run with a known pose "
               "overlap)");
  app.add_flag("--no-dynamics", no_dynamics,
               "skip the double-integrator check (worlds that report measured states)");
  app.add_flag("-q,--quiet", quiet, "print only the result line");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    throw InputError(fmt::format("{} (see --help)", e.what()));
  }
  const intman_check::CheckOptions options = Options(texts, no_dynamics, no_poses);
  // Refused before the check runs; created only once the report is complete.
  std::optional<intman_check::ReportFile> json;
  if (json_file) json.emplace(*json_file, run_dir, overwrite);

  const intman_check::CheckReport report = intman_check::CheckRunDirectory(run_dir, options);
  if (json) json->Write(intman_check::ReportToJson(report));
  if (quiet) {
    const std::size_t outside = report.faults.outside_total();
    const std::string apart =
        outside > 0 ? fmt::format("; {} outside the design (faults)", outside) : "";
    if (report.ok()) {
      fmt::print("intman-check: {}: OK, no violations{}\n", run_dir, apart);
    } else {
      fmt::print("intman-check: {}: FAILED, {} violations{}\n", run_dir, report.total_violations(),
                 apart);
    }
  } else {
    fmt::print("{}", intman_check::FormatReport(report));
  }
  return report.ok() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Main(argc, argv);
  } catch (const InputError& e) {
    fmt::print(stderr, "intman-check: error: {}\n", e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    fmt::print(stderr, "intman-check: error: out of memory reading the run directory\n");
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "intman-check: error: {}\n", e.what());
    return 2;
  }
}
