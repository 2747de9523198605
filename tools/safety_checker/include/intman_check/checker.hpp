#pragma once
// Independent safety checker for IntMan run directories (docs/design.md §12).
//
// It reads geometry.json, robots.csv, trajectories.csv and summary.json and
// verifies the bounds (3), the double-integrator dynamics, the rear-end
// safety (6) and the intersection safety (4) of the recorded run, plus the
// consistency of the files with each other. It shares no code with the
// controller, so that a bug there cannot hide itself here.
//
// Worlds that report more than the lane coordinate (SUMO, the lab) add
// optional columns to trajectories.csv, which turn on two more checks:
//  - x_plan: the planned lane coordinate [m]. The report gives the largest
//    tracking error |x - x_plan|; CheckOptions::max_tracking_error_m, when
//    set, makes every row above it a kTracking violation.
//  - pos_x, pos_y, angle: the world pose, as SUMO's Vehicle.getPosition
//    (front bumper centre, network frame [m]) and Vehicle.getAngle
//    (navigational degrees: 0 = north (+y), clockwise). Each robot's
//    footprint is then the rectangle from its front back by its length
//    (robots.csv) along the heading, as wide as its lane (geometry.json lane
//    "width" [m]), and every pair of robots sampled at the same time is
//    tested for overlap with the separating-axis test; a penetration deeper
//    than CheckOptions::pose_tol_m is a kPoseOverlap violation. This is the
//    check that holds whatever the lane coordinates say: it sees robots of
//    lanes the geometry calls compatible that still touch, e.g. a turning
//    body sticking out of its lane.
//
// The lab's e-stop (lab_log.jsonl): from its time on, what braking off the
// plans breaks is counted apart, all else judged (CheckReport::estop_t).
//
// Faults (faults.csv, when present; docs/design.md §12, §17): a collision
// (overlap, (6), (4) by samples and intervals, pose footprints) at or after
// the first stall or lag is that fault's; it is a violation when summary.json
// says "fault_tolerance": {"enabled": true}, else outside the design,
// counted apart. A robot in a closed stretch during its closure is a
// kClosure violation when it could have stopped before the stretch when the
// closure became known, else outside the design. Every robot is out of the
// RoI at the run's end (kStillInRoi), unless a fault of it, or a stall or
// closure ahead of it on its lane, lasts for good (then outside the design).
// Once a fault is known a coordinated robot may be provisional again (the
// reaction), and t_coord is then its last coordination.
//
// Missing data is a violation (Kind::kMissingData), never a pass: the files
// must cover what the run says it did. Every robot of robots.csv that arrived
// while the run recorded has rows; a robot's rows reach its leaving of the
// RoI (x >= w + e, within a few steps) or the run's end (summary.json
// "end_time_s"); t_enter/t_exit lie within its rows; summary.json's
// robots_admitted, robots_exited and robot_steps match robots.csv and
// trajectories.csv; a run with robots gives umin, umax (or the effective
// scenario's robots.umin_mps2/umax_mps2) and end_time_s; a sumo or lab run
// has its poses (and the lab its world_poses.csv, covering every step).
//
// Tolerance semantics (CheckOptions::tol, default 1e-9):
//  - absolute, in the unit of the quantity, for bounds, gaps and the
//    intersection test: v > vmax + tol, u < umin - tol, x_j - x_i < L_j - tol,
//    "inside" means tol < x < w + L - tol, intervals overlapping by > tol s;
//  - relative with a floor of 1 for values carried from step to step:
//    |x' - (x + v dt + u dt^2/2)| > tol * max(1, |x'|), the same for v, and
//    for times and initial values (t_arrival, v_arrival, x = -d);
//  - event times (t_coord, t_enter, t_exit) may differ from the first
//    sample that shows the event by up to one simulation step (dt + tol).
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace intman_check {

// A missing or malformed input file. The message names the file (and the
// line where one is known). The executable maps it to exit code 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Kind : int {
  kSpeedBound = 0,    // 0 <= v <= vmax (3)
  kAccelBound,        // umin <= u <= umax (3)
  kDynamics,          // x' = x + v dt + u dt^2/2, v' = v + u dt; no gaps in a robot's rows
  kOverlap,           // footprints of robots on one lane overlap: x_j - x_i < L_j
  kRearEnd,           // rear-end safety (6) violated (without overlap)
  kAdmission,         // (6) violated at the follower's first row (its RoI entry)
  kIntersection,      // two robots of conflicting lanes inside the intersection at once (4)
  kInterval,          // [t_enter, t_exit] of conflicting robots overlap (robots.csv)
  kEventTimes,        // t_enter / t_exit of robots.csv disagree with the samples
  kProvisionalEntry,  // x > 0 while in the provisional phase
  kStopping,          // provisional phase (9): v^2 / (2|umin|) > -x
  kConsistency,       // files disagree with each other or with themselves
  kPoseOverlap,       // footprints from the world poses (pos_x, pos_y, angle) overlap
  kTracking,          // |x - x_plan| above CheckOptions::max_tracking_error_m
  // The files do not cover what the run says it did: a robot of robots.csv
  // without rows, rows that stop while the robot is still in the RoI, counts
  // of summary.json that the files fall short of, poses or world poses that
  // a world which records them left out. What is missing was not checked, so
  // it cannot pass.
  kMissingData,
  // Faults (faults.csv, docs/design.md §12, §17): a robot in a closed
  // stretch that could have stopped before it when the closure became known.
  kClosure,
  // A robot still in the RoI at the run's end while its faults were over.
  kStillInRoi,
  kCount
};
inline constexpr int kNumKinds = static_cast<int>(Kind::kCount);

std::string_view KindName(Kind kind);         // "speed_bound", "overlap", ...
std::string_view KindDescription(Kind kind);  // one line for people

struct Violation {
  Kind kind = Kind::kConsistency;
  double t = 0.0;           // simulation time of the violation (NaN when none applies)
  std::int64_t robot = -1;  // robot ids from robots.csv; -1 when not applicable
  std::int64_t other = -1;  // second robot (leader, conflicting robot), -1 if none
  double amount = 0.0;      // by how much (m, m/s, m/s^2 or s; see KindDescription)
  std::string detail;       // readable description
};

struct KindSummary {
  std::size_t count = 0;
  double worst = 0.0;               // largest amount among all violations of this kind
  std::vector<Violation> examples;  // the earliest ones in time, at most max_examples
};

struct CheckOptions {
  double tol = 1e-9;
  std::size_t max_examples = 5;  // per kind
  bool check_dynamics = true;    // off for worlds that report measured states (lab)
  // Test the pose footprints where trajectories.csv has poses. Off only to
  // look at a run's other checks while a known pose overlap is being fixed.
  bool check_poses = true;
  // Pose footprints must overlap deeper than this to count [m]: robots on
  // adjacent parallel lanes of width w have centre lines exactly w apart and
  // touch along their edges; the rounding of the poses must not make that a
  // violation.
  double pose_tol_m = 1e-6;
  // When set, a row with |x - x_plan| above it is a kTracking violation [m];
  // unset, the tracking error is only reported.
  std::optional<double> max_tracking_error_m;
  // Worlds whose robots track their plans within b and plan with L + 2b (the
  // lab): a robot counts as inside the intersection (4), and as having
  // entered it in its provisional phase, only when its front is more than
  // this past the zone's padded start and before its padded end [m].
  double zone_margin_m = 0.0;
};

// What the check of a fault found: a violation, or outside the design
// (reported apart, never counted as a violation).
struct FaultFinding {
  Kind kind = Kind::kConsistency;
  double t = 0.0;
  std::int64_t robot = -1, other = -1;
  double amount = 0.0;
  bool outside = false;  // outside the design
  std::string detail;
};

// One row of faults.csv and what its check found (docs/design.md §12).
struct FaultCheck {
  std::int64_t fault = 0;  // its number in faults.csv
  std::string kind;        // "stall", "lag" or "closure"
  std::int64_t robot = -1;
  std::string lane, region, origin;
  // NaN where faults.csv leaves the field blank (t_end: for good).
  double t_begin = std::numeric_limits<double>::quiet_NaN();
  double t_end = std::numeric_limits<double>::quiet_NaN();
  double t_known = std::numeric_limits<double>::quiet_NaN();
  double t_detected = std::numeric_limits<double>::quiet_NaN();
  bool announced = false;
  // A stall or lag is inside the design only with fault tolerance; a closure
  // is a constraint of the plans, each intrusion judged by whether the robot
  // could stop before it.
  bool inside_design = true;
  std::size_t violations = 0;
  std::size_t outside = 0;
  std::array<std::size_t, kNumKinds> outside_by_kind{};
  std::vector<FaultFinding> examples;  // the earliest, at most max_examples
};

// The faults section: present when the run directory has faults.csv.
struct FaultsReport {
  bool present = false;
  bool tolerance_enabled = false;  // summary.json "fault_tolerance.enabled"
  bool tolerance_given = false;    // summary.json has "fault_tolerance"
  std::optional<double> off_plan_tolerance_m, rear_end_margin_m, crossing_margin_s;
  std::vector<FaultCheck> faults;
  // Robots still in the RoI at the run's end: violations and apart.
  std::size_t still_in_roi = 0, still_in_roi_outside = 0;
  // Still moving when the drain limit ended the run (a stream that had not
  // drained, not a robot held): reported, never a violation.
  std::size_t still_moving_at_drain_limit = 0;
  std::size_t outside_total() const;
};

struct CheckReport {
  std::filesystem::path run_dir;
  CheckOptions options;

  std::size_t lanes = 0;
  std::size_t robots = 0;            // rows of robots.csv
  std::size_t robots_with_rows = 0;  // robots that appear in trajectories.csv
  std::size_t rows = 0;              // rows of trajectories.csv
  std::size_t steps = 0;             // distinct simulation steps
  double t_first = 0.0, t_last = 0.0;
  double dt = 0.0;  // simulation step used (0 when it cannot be known)
  double umin = -2.0, umax = 2.0;
  // Tracking error |x - x_plan| over the rows that have x_plan (none: 0 rows).
  std::size_t tracking_rows = 0;
  double max_tracking_error_m = 0.0;
  double max_tracking_error_t = 0.0;           // where it is largest [s]
  std::int64_t max_tracking_error_robot = -1;  // and of which robot
  // Pose footprints: rows with pos_x, pos_y, angle and robot pairs tested.
  bool has_poses = false;  // trajectories.csv has the pose columns
  std::size_t pose_rows = 0;
  std::size_t pose_pairs_tested = 0;
  // world_poses.csv (the lab: every body the world tracks, in the RoI or not).
  bool has_world_poses = false;
  std::size_t world_pose_rows = 0;
  std::size_t world_pose_pairs_tested = 0;
  // A network's run (junctions.json): robots handed from one junction to the
  // next, and (leader past a split, follower behind it) pairs tested for (6).
  std::size_t hand_overs = 0;
  std::size_t link_pairs_tested = 0;
  // The lab's e-stop (lab_log.jsonl, "event":"estop"), when the run had one
  // [s]. From then on every robot brakes off its plan to a stop: what that
  // breaks (tracking, acceleration, (6), (9), (4), a measured arrival speed)
  // is counted here by kind, apart; collisions, the speed bound, the
  // dynamics and the record's integrity are judged (docs/design.md §12).
  std::optional<double> estop_t;
  std::array<std::size_t, kNumKinds> after_estop{};
  std::vector<std::string> notes;       // where values came from, defaults used
  std::vector<std::string> checks_run;  // names of the checks that ran
  std::array<KindSummary, kNumKinds> kinds{};
  FaultsReport faults;

  const KindSummary& operator[](Kind kind) const { return kinds[static_cast<int>(kind)]; }
  std::size_t count(Kind kind) const { return (*this)[kind].count; }
  std::size_t total_violations() const;
  bool ok() const { return total_violations() == 0; }
};

// A robot's footprint in the network frame: an oriented rectangle.
struct Footprint {
  double cx = 0.0, cy = 0.0;  // centre [m]
  double hx = 0.0, hy = 1.0;  // unit heading, rear to front
  double half_length = 0.0;   // along the heading [m]
  double half_width = 0.0;    // across it [m]
};

// The footprint of a robot whose front bumper centre is at (front_x,
// front_y) [m], heading `angle_deg` (navigational: 0 = north (+y),
// clockwise, as SUMO's Vehicle.getAngle), `length_m` long and `width_m` wide.
Footprint FootprintFromPose(double front_x, double front_y, double angle_deg, double length_m,
                            double width_m);

// Separating-axis test on the four edge normals of two rectangles. Overlapping:
// the penetration depth, the shortest translation that separates them (> 0).
// Otherwise minus the widest gap along those normals (<= 0; touching gives 0).
double PenetrationDepth(const Footprint& a, const Footprint& b);

// Reads and verifies a run directory. Throws InputError for missing or
// malformed files and for options that cannot be checked with (a tolerance
// or margin that is negative or not finite, a zone margin of half a zone or
// more); violations are counted in the report, never thrown.
CheckReport CheckRunDirectory(const std::filesystem::path& run_dir,
                              const CheckOptions& options = {});

// One row of trajectories.csv as values: NaN stands for an empty field.
struct TrajectoryRow {
  double t = 0.0;
  std::int64_t robot = 0;
  std::string lane;
  double x = 0.0, v = 0.0, u = 0.0;
  bool coordinated = false;  // the phase column
  double x_plan = std::numeric_limits<double>::quiet_NaN();
  double pos_x = std::numeric_limits<double>::quiet_NaN();
  double pos_y = std::numeric_limits<double>::quiet_NaN();
  double angle = std::numeric_limits<double>::quiet_NaN();
  std::string junction;  // on a network (junctions.json): the junction column
};

// The rows of trajectories.csv, and which optional columns its header has.
struct TrajectoryRows {
  bool has_x_plan = false;
  bool has_pose = false;  // pos_x, pos_y and angle
  std::vector<TrajectoryRow> rows;
};

// The same checks, with `trajectories` in place of run_dir/trajectories.csv
// (which is not read): for a caller that ran the stream in its own process and
// holds the rows as the file would (intman compare), so that the run's largest
// file need not be written and parsed again. The rows get the file's checks
// (finite numbers, a lane, complete poses); errors name "trajectories.csv
// (in memory)" and the row.
CheckReport CheckRunDirectory(const std::filesystem::path& run_dir,
                              const TrajectoryRows& trajectories, const CheckOptions& options = {});

// The report for people (several lines) and as a JSON document.
std::string FormatReport(const CheckReport& report);
std::string ReportToJson(const CheckReport& report);

}  // namespace intman_check
