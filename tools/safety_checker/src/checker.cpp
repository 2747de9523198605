#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <numeric>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "faults.hpp"
#include "intman_check/checker.hpp"
#include "run_data.hpp"

namespace intman_check {

std::string_view KindName(Kind kind) {
  switch (kind) {
    case Kind::kSpeedBound:
      return "speed_bound";
    case Kind::kAccelBound:
      return "accel_bound";
    case Kind::kDynamics:
      return "dynamics";
    case Kind::kOverlap:
      return "overlap";
    case Kind::kRearEnd:
      return "rear_end";
    case Kind::kAdmission:
      return "admission";
    case Kind::kIntersection:
      return "intersection";
    case Kind::kInterval:
      return "interval";
    case Kind::kEventTimes:
      return "event_times";
    case Kind::kProvisionalEntry:
      return "provisional_entry";
    case Kind::kStopping:
      return "stopping";
    case Kind::kConsistency:
      return "consistency";
    case Kind::kPoseOverlap:
      return "pose_overlap";
    case Kind::kTracking:
      return "tracking";
    case Kind::kMissingData:
      return "missing_data";
    case Kind::kClosure:
      return "closure";
    case Kind::kStillInRoi:
      return "still_in_roi";
    case Kind::kCount:
      break;
  }
  return "unknown";
}

std::string_view KindDescription(Kind kind) {
  switch (kind) {
    case Kind::kSpeedBound:
      return "speed outside [0, vmax] (3), amount in m/s";
    case Kind::kAccelBound:
      return "acceleration outside [umin, umax] (3), amount in m/s^2";
    case Kind::kDynamics:
      return "double-integrator step broken or rows missing, amount in m, m/s or steps";
    case Kind::kOverlap:
      return "footprints overlap on a lane (x_j - x_i < L_j), amount in m";
    case Kind::kRearEnd:
      return "rear-end safety (6) violated, amount in m";
    case Kind::kAdmission:
      return "rear-end safety (6) violated at RoI entry, amount in m";
    case Kind::kIntersection:
      return "conflicting robots inside the intersection at once (4), amount = depth in m";
    case Kind::kInterval:
      return "[t_enter, t_exit] of conflicting robots overlap (robots.csv), amount in s";
    case Kind::kEventTimes:
      return "t_coord/t_enter/t_exit disagree with the samples by more than a step, amount in s";
    case Kind::kProvisionalEntry:
      return "x > 0 in the provisional phase, amount in m";
    case Kind::kStopping:
      return "provisional phase (9): cannot stop before the intersection, amount in m";
    case Kind::kConsistency:
      return "files disagree with each other or with themselves";
    case Kind::kPoseOverlap:
      return "footprints from the world poses (pos_x, pos_y, angle) overlap, amount = depth in m";
    case Kind::kTracking:
      return "|x - x_plan| above the tracking limit, amount = excess in m";
    case Kind::kMissingData:
      return "the files do not cover what the run did (rows, records, poses missing): unchecked";
    case Kind::kClosure:
      return "in a closed stretch it could have stopped before when it was known, amount = depth "
             "in m";
    case Kind::kStillInRoi:
      return "still in the RoI at the run's end, its faults over, amount = distance to its end in "
             "m";
    case Kind::kCount:
      break;
  }
  return "";
}

Footprint FootprintFromPose(double front_x, double front_y, double angle_deg, double length_m,
                            double width_m) {
  // Navigational degrees: 0 = +y, 90 = +x.
  const double a = angle_deg * std::numbers::pi / 180.0;
  Footprint f;
  f.hx = std::sin(a);
  f.hy = std::cos(a);
  f.half_length = length_m / 2.0;
  f.half_width = width_m / 2.0;
  // The pose names the front; the body lies behind it.
  f.cx = front_x - f.hx * f.half_length;
  f.cy = front_y - f.hy * f.half_length;
  return f;
}

double PenetrationDepth(const Footprint& a, const Footprint& b) {
  const double dx = b.cx - a.cx, dy = b.cy - a.cy;
  // The edge normals of both rectangles: their headings and the perpendiculars.
  const double axes[4][2] = {{a.hx, a.hy}, {-a.hy, a.hx}, {b.hx, b.hy}, {-b.hy, b.hx}};
  double depth = std::numeric_limits<double>::infinity();
  for (const auto& n : axes) {
    const double ra = a.half_length * std::fabs(a.hx * n[0] + a.hy * n[1]) +
                      a.half_width * std::fabs(-a.hy * n[0] + a.hx * n[1]);
    const double rb = b.half_length * std::fabs(b.hx * n[0] + b.hy * n[1]) +
                      b.half_width * std::fabs(-b.hy * n[0] + b.hx * n[1]);
    depth = std::min(depth, ra + rb - std::fabs(dx * n[0] + dy * n[1]));
  }
  return depth;
}

std::size_t CheckReport::total_violations() const {
  std::size_t total = 0;
  for (const KindSummary& k : kinds) total += k.count;
  return total;
}

namespace {

using detail::Lane;
using detail::Robot;
using detail::Row;
using detail::RunData;

class Recorder {
 public:
  Recorder(CheckReport& report, detail::FaultLedger* faults, std::string prefix = {})
      : report_(report), faults_(faults), prefix_(std::move(prefix)) {}

  // A check of another kind that braking off the plans breaks too: counted
  // apart after the e-stop all the same.
  void AddOffThePlans(Kind kind, double t, std::int64_t robot, std::int64_t other, double amount,
                      std::string detail) {
    if (AfterEStop(t)) {
      ++report_.after_estop[static_cast<std::size_t>(kind)];
      return;
    }
    Add(kind, t, robot, other, amount, std::move(detail));
  }

  void Add(Kind kind, double t, std::int64_t robot, std::int64_t other, double amount,
           std::string detail) {
    if (AfterEStop(t) && BrakingOffThePlans(kind)) {
      ++report_.after_estop[static_cast<std::size_t>(kind)];
      return;
    }
    // A collision that a stall or lag without fault tolerance caused is
    // outside the design: reported apart, docs/design.md §12.
    if (faults_ && faults_->Outside(kind, t, robot, other, amount, detail)) return;
    if (!prefix_.empty()) detail = prefix_ + detail;
    KindSummary& s = report_.kinds[static_cast<int>(kind)];
    ++s.count;
    if (s.count == 1 || amount > s.worst) s.worst = amount;
    const std::size_t max = report_.options.max_examples;
    if (max == 0) return;
    // Keep the earliest examples in time; those without a time (about a
    // whole file: a count of summary.json, a missing column) come first.
    auto later = [](double a, double b) {
      if (std::isnan(a)) return false;
      return std::isnan(b) || a > b;
    };
    if (s.examples.size() == max && !later(s.examples.back().t, t)) return;
    Violation v{kind, t, robot, other, amount, std::move(detail)};
    auto pos =
        std::upper_bound(s.examples.begin(), s.examples.end(), v,
                         [&](const Violation& a, const Violation& b) { return later(b.t, a.t); });
    s.examples.insert(pos, std::move(v));
    if (s.examples.size() > max) s.examples.pop_back();
  }

 private:
  // Braking after the e-stop is what the e-stop asks for, docs/design.md §12:
  // from its time on what braking off the plans causes is counted apart;
  // everything else (collisions, the speed bound, the record's integrity)
  // is judged as ever.
  bool AfterEStop(double t) const {
    return report_.estop_t && std::isfinite(t) && t >= *report_.estop_t - report_.options.tol;
  }
  static bool BrakingOffThePlans(Kind kind) {
    switch (kind) {
      case Kind::kTracking:          // off the plan, by definition
      case Kind::kAccelBound:        // the e-stop brakes harder than the plans' umin
      case Kind::kRearEnd:           // (6) is a property of the plans' motion
      case Kind::kAdmission:         // ditto, at an entry during the braking
      case Kind::kStopping:          // (9) of the provisional plans
      case Kind::kProvisionalEntry:  // a robot that stops past its line
      case Kind::kIntersection:      // a robot stopped in the intersection: its
      case Kind::kInterval:          // timing (4), not a collision (the footprints are)
        return true;
      default:
        return false;
    }
  }

  CheckReport& report_;
  detail::FaultLedger* faults_;
  std::string prefix_;  // what each violation's text starts with (a network's junction)
};

double Scaled(double tol, double value) { return tol * std::max(1.0, std::fabs(value)); }

// The gap (6) asks of a follower at v_follower behind a leader at v_leader,
// front to front, braking at `brake` [m]: the leader's length, and the
// difference of their braking distances where the follower is faster.
double RequiredRearGap(double leader_length, double v_follower, double v_leader, double brake) {
  const double vi = std::max(v_follower, 0.0), vj = std::max(v_leader, 0.0);
  return leader_length + std::max(0.0, (vi * vi - vj * vj) / (2.0 * brake));
}

// `items` ordered stably by key(item), a dense key in [0, buckets): a counting
// sort, linear where a comparison sort of a run's million rows is not.
template <typename Key>
std::vector<std::size_t> StableBucketOrder(const std::vector<std::size_t>& items,
                                           std::size_t buckets, Key key) {
  std::vector<std::size_t> start(buckets + 1, 0);
  for (std::size_t item : items) ++start[key(item) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<std::size_t> order(items.size());
  for (std::size_t item : items) order[start[key(item)]++] = item;
  return order;
}

// Stable-sorts each run of equal `same` in order by `less`, skipping runs
// already in order (the rows of a run are written in time order).
template <typename Same, typename Less>
void SortWithinRuns(std::vector<std::size_t>& order, Same same, Less less) {
  std::size_t begin = 0;
  while (begin < order.size()) {
    std::size_t end = begin + 1;
    while (end < order.size() && same(order[begin], order[end])) ++end;
    const auto first = order.begin() + static_cast<std::ptrdiff_t>(begin);
    const auto last = order.begin() + static_cast<std::ptrdiff_t>(end);
    if (!std::is_sorted(first, last, less)) std::stable_sort(first, last, less);
    begin = end;
  }
}

std::string LaneName(const RunData& data, int lane) {
  if (lane >= 0) return data.lanes[static_cast<std::size_t>(lane)].id;
  for (const auto& [name, index] : data.unknown_lane_index) {
    if (index == lane) return name;
  }
  return "?";
}

// summary.json's counts against what the files hold.
void CheckSummaryCounts(const RunData& data, Recorder& rec) {
  constexpr double kNoTime = std::numeric_limits<double>::quiet_NaN();
  const auto& s = data.summary;
  std::int64_t exited = 0;
  for (const Robot& r : data.robots) exited += r.t_exit ? 1 : 0;
  const auto robots = static_cast<std::int64_t>(data.robots.size());
  const auto rows = static_cast<std::int64_t>(data.rows.size());
  for (const auto& [key, said, held, what] :
       {std::tuple{"robots_admitted", s.robots_admitted, robots, "rows of robots.csv"},
        std::tuple{"robots_exited", s.robots_exited, exited, "robots.csv rows with a t_exit"},
        std::tuple{"robot_steps", s.robot_steps, rows, "rows of trajectories.csv"}}) {
    if (!said || *said == held) continue;
    rec.Add(
        Kind::kMissingData, kNoTime, -1, -1, static_cast<double>(*said - held),
        fmt::format("summary.json says \"{}\": {} but there are {} {}", key, *said, held, what));
  }
}

class Checker {
 public:
  // `prefix` starts every violation's text (on a network: the junction).
  Checker(RunData& data, CheckReport& report, detail::FaultLedger* faults, std::string prefix = {})
      : data_(data),
        report_(report),
        rec_(report, faults, std::move(prefix)),
        tol_(report.options.tol),
        faults_(faults) {
    if (faults_) first_fault_known_ = FirstFaultKnown(data_);
  }

  void Run() {
    SetUp();
    RankRobots();
    AssignSteps();
    PerRobot();
    PerStep();
    Intervals();
    Tracking();
    if (report_.options.check_poses) WorldPoses();
    Completeness();
    if (faults_) Faults();
    if (dynamics_under_faults_ > 0)
      report_.notes.push_back(fmt::format(
          "dynamics (2) not judged on {} steps of robots under a stall or lag (faults.csv)",
          dynamics_under_faults_));
  }

 private:
  const Robot& RobotOf(const Row& row) const {
    return data_.robots[static_cast<std::size_t>(row.robot)];
  }
  const Lane* LaneOf(const Robot& r) const {
    return r.lane >= 0 ? &data_.lanes[static_cast<std::size_t>(r.lane)] : nullptr;
  }

  void SetUp() {
    report_.lanes = data_.lanes.size();
    report_.robots = data_.robots.size();
    report_.rows = data_.rows.size();
    const auto& s = data_.summary;
    report_.umin = s.umin.value_or(-2.0);
    report_.umax = s.umax.value_or(2.0);
    for (const std::string& from : {s.umin_from, s.umax_from})
      if (from.find('.') != std::string::npos)
        report_.notes.push_back(
            fmt::format("{} from summary.json \"{}\"", from.substr(from.rfind('.') + 1), from));
    // A run with robots gives its bounds and its end: without them (3) and
    // the braking distances would be judged against made-up bounds, and rows
    // cut off at the end of trajectories.csv would look like a run that ended.
    for (const auto& [key, given, fallback] :
         {std::tuple{"umin", s.umin.has_value(), "using -2 m/s^2"},
          std::tuple{"umax", s.umax.has_value(), "using 2 m/s^2"},
          std::tuple{"end_time_s", s.end_time.has_value(), "using the last row's time"}}) {
      if (given) continue;
      if (data_.robots.empty()) {
        report_.notes.push_back(fmt::format("summary.json has no \"{}\": {}", key, fallback));
      } else {
        rec_.Add(Kind::kMissingData, std::numeric_limits<double>::quiet_NaN(), -1, -1, 0.0,
                 fmt::format("summary.json has no \"{}\" ({}): what depends on it is not "
                             "checked against the run's own value",
                             key, fallback));
      }
    }
    brake_ = std::fabs(report_.umin);

    conflict_.assign(data_.lanes.size() * data_.lanes.size(), false);
    for (std::size_t a = 0; a < data_.lanes.size(); ++a) {
      for (int b : data_.lanes[a].conflicts) {
        conflict_[a * data_.lanes.size() + static_cast<std::size_t>(b)] = true;
      }
    }

    if (data_.has_pose && report_.options.check_poses) {
      std::string without;
      for (const Lane& lane : data_.lanes) {
        if (!lane.width) without += (without.empty() ? "" : ", ") + lane.id;
      }
      if (!without.empty()) {
        rec_.Add(Kind::kConsistency, std::numeric_limits<double>::quiet_NaN(), -1, -1, 0.0,
                 fmt::format("trajectories.csv has poses but geometry.json gives no \"width\" "
                             "for lanes {}: their robots' footprints are not checked",
                             without));
      }
    }

    for (const Robot& r : data_.robots) {
      if (r.lane < 0) {
        rec_.Add(Kind::kConsistency, r.t_arrival, r.id, -1, 0.0,
                 fmt::format("robots.csv line {}: lane {} is not in geometry.json", r.line,
                             r.lane_name));
      }
      if (r.t_arrival < r.t_tentative - Scaled(tol_, r.t_tentative)) {
        rec_.Add(Kind::kConsistency, r.t_arrival, r.id, -1, r.t_tentative - r.t_arrival,
                 fmt::format("t_arrival {} is before t_tentative {}", r.t_arrival, r.t_tentative));
      }
      if (r.v_arrival < -tol_ || r.v_arrival > r.vmax + tol_) {
        rec_.Add(Kind::kSpeedBound, r.t_arrival, r.id, -1,
                 r.v_arrival < 0 ? -r.v_arrival : r.v_arrival - r.vmax,
                 fmt::format("v_arrival {} outside [0, vmax {}]", r.v_arrival, r.vmax));
      }
      // An entry under the robot's own stall or lag was not its plan's (a lab
      // robot held from where it stands, inside its zone's padding): what
      // the robot did there is judged by the provisional phase's check.
      const bool own_fault = r.t_enter && UnderFault(r.id, *r.t_enter);
      if (r.t_enter && !r.t_coord && !own_fault) {
        rec_.Add(Kind::kConsistency, *r.t_enter, r.id, -1, 0.0,
                 "t_enter without t_coord: entered the intersection without coordination");
      }
      if (r.t_enter && r.t_coord && !own_fault &&
          *r.t_enter < *r.t_coord - Scaled(tol_, *r.t_coord)) {
        rec_.Add(Kind::kConsistency, *r.t_enter, r.id, -1, *r.t_coord - *r.t_enter,
                 fmt::format("t_enter {} before t_coord {}", *r.t_enter, *r.t_coord));
      }
      if (r.t_coord && *r.t_coord < r.t_arrival - Scaled(tol_, r.t_arrival)) {
        rec_.Add(Kind::kConsistency, *r.t_coord, r.id, -1, r.t_arrival - *r.t_coord,
                 fmt::format("t_coord {} before t_arrival {}", *r.t_coord, r.t_arrival));
      }
      if (r.t_exit && !r.t_enter) {
        rec_.Add(Kind::kConsistency, *r.t_exit, r.id, -1, 0.0, "t_exit without t_enter");
      }
      // robots.csv gives observed times only: an event after the run's end is a
      // plan, not something the run saw.
      const auto& end = data_.summary.end_time;
      for (const auto& [name, value] :
           {std::pair{"t_enter", r.t_enter}, std::pair{"t_exit", r.t_exit}}) {
        if (end && value && *value > *end + Scaled(tol_, *end)) {
          rec_.Add(Kind::kConsistency, *value, r.id, -1, *value - *end,
                   fmt::format("{} {} is after the end of the run ({} s, summary.json)", name,
                               *value, *end));
        }
      }
      if (r.t_exit && r.t_enter && *r.t_exit < *r.t_enter) {
        rec_.Add(Kind::kConsistency, *r.t_exit, r.id, -1, *r.t_enter - *r.t_exit,
                 fmt::format("t_exit {} before t_enter {}", *r.t_exit, *r.t_enter));
      }
    }
  }

  // Order of the robots on each lane: by t_arrival, then by robot id.
  void RankRobots() {
    std::vector<int> order(data_.robots.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      const Robot& ra = data_.robots[static_cast<std::size_t>(a)];
      const Robot& rb = data_.robots[static_cast<std::size_t>(b)];
      if (ra.t_arrival != rb.t_arrival) return ra.t_arrival < rb.t_arrival;
      return ra.id < rb.id;
    });
    rank_.assign(data_.robots.size(), 0);
    for (std::size_t n = 0; n < order.size(); ++n) {
      rank_[static_cast<std::size_t>(order[n])] = static_cast<int>(n);
    }
  }

  void AssignSteps() {
    auto& rows = data_.rows;
    const auto& s = data_.summary;
    if (rows.empty()) {
      dt_ = s.sim_step.value_or(0.0);
      report_.dt = dt_;
      report_.notes.push_back("trajectories.csv has no rows");
      if (s.end_time) last_observable_ = *s.end_time - dt_;
      return;
    }
    std::vector<double> times(rows.size());
    for (std::size_t n = 0; n < rows.size(); ++n) times[n] = rows[n].t;
    if (!std::is_sorted(times.begin(), times.end())) std::sort(times.begin(), times.end());
    times.erase(std::unique(times.begin(), times.end()), times.end());
    step_times_ = times;
    report_.t_first = times.front();
    report_.t_last = times.back();
    double inferred = 0.0;
    for (std::size_t n = 1; n < times.size(); ++n) {
      const double d = times[n] - times[n - 1];
      if (d > 1e-12 * std::max(1.0, std::fabs(times[n])) && (inferred == 0.0 || d < inferred)) {
        inferred = d;
      }
    }
    if (s.sim_step) {
      dt_ = *s.sim_step;
      report_.notes.push_back(fmt::format("dt = {} s from summary.json \"sim_step_s\"", dt_));
    } else if (inferred > 0.0) {
      dt_ = inferred;
      report_.notes.push_back(
          fmt::format("dt = {} s inferred from trajectories.csv (no \"sim_step_s\")", dt_));
    } else {
      dt_ = s.plan_step.value_or(0.0);
      report_.notes.push_back(
          fmt::format("dt = {} s: a single time in trajectories.csv and no \"sim_step_s\"", dt_));
    }
    report_.dt = dt_;
    // The run may end on a step it does not record: its rows reach the step
    // before end_time_s at least (without end_time_s: the last row).
    last_observable_ = s.end_time ? *s.end_time - dt_ : report_.t_last;
    const double t0 = times.front();
    std::int64_t off_grid = 0;
    double worst = 0.0, worst_t = 0.0;
    for (Row& row : rows) {
      if (dt_ <= 0.0) {
        row.k = 0;
        continue;
      }
      // Clamped: a time far off the run (an edited file) must not overflow
      // the step index; it is then reported off the grid.
      const double q = std::clamp((row.t - t0) / dt_, -1e15, 1e15);
      row.k = std::llround(q);
      const double err = std::fabs(row.t - (t0 + static_cast<double>(row.k) * dt_));
      if (err > 1e-6 * dt_ + Scaled(tol_, row.t)) {
        if (off_grid == 0 || err > worst) worst_t = row.t;
        ++off_grid;
        worst = std::max(worst, err);
      }
    }
    if (off_grid > 0) {
      rec_.Add(Kind::kConsistency, worst_t, -1, -1, worst,
               fmt::format("{} rows of trajectories.csv are off the time grid t0 + k dt "
                           "(t0 = {}, dt = {}); worst by {} s",
                           off_grid, t0, dt_, worst));
    }
    std::vector<std::int64_t> steps(rows.size());
    for (std::size_t n = 0; n < rows.size(); ++n) steps[n] = rows[n].k;
    if (!std::is_sorted(steps.begin(), steps.end())) std::sort(steps.begin(), steps.end());
    // Step indices dense enough to bucket the rows by them (PerStep).
    if (steps.front() >= 0 && steps.back() < static_cast<std::int64_t>(4 * rows.size() + 1024)) {
      step_buckets_ = static_cast<std::size_t>(steps.back()) + 1;
    }
    report_.steps =
        static_cast<std::size_t>(std::unique(steps.begin(), steps.end()) - steps.begin());
  }

  void PerRobot() {
    const auto& rows = data_.rows;
    // Rows ordered stably by robot id, then step: bucketed by the rank of the
    // robot id among the ids of robots.csv and of the rows.
    std::vector<std::int64_t> ids;
    ids.reserve(data_.robots.size());
    for (const Robot& r : data_.robots) ids.push_back(r.id);
    for (const Row& row : rows) {
      if (row.robot < 0) ids.push_back(row.robot_id);
    }
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    auto slot_of_id = [&](std::int64_t id) {
      return static_cast<std::size_t>(std::lower_bound(ids.begin(), ids.end(), id) - ids.begin());
    };
    std::vector<std::size_t> robot_slot(data_.robots.size());
    for (std::size_t n = 0; n < data_.robots.size(); ++n) {
      robot_slot[n] = slot_of_id(data_.robots[n].id);
    }
    std::vector<std::size_t> all(rows.size());
    std::iota(all.begin(), all.end(), std::size_t{0});
    std::vector<std::size_t> order = StableBucketOrder(all, ids.size(), [&](std::size_t n) {
      const Row& row = rows[n];
      return row.robot >= 0 ? robot_slot[static_cast<std::size_t>(row.robot)]
                            : slot_of_id(row.robot_id);
    });
    SortWithinRuns(
        order, [&](std::size_t a, std::size_t b) { return rows[a].robot_id == rows[b].robot_id; },
        [&](std::size_t a, std::size_t b) { return rows[a].k < rows[b].k; });
    first_k_.assign(data_.robots.size(), std::numeric_limits<std::int64_t>::max());
    std::vector<bool> seen(data_.robots.size(), false);
    std::size_t begin = 0;
    while (begin < order.size()) {
      std::size_t end = begin + 1;
      while (end < order.size() && rows[order[end]].robot_id == rows[order[begin]].robot_id) ++end;
      const Row& first = rows[order[begin]];
      if (first.robot < 0) {
        rec_.Add(Kind::kConsistency, first.t, first.robot_id, -1, 0.0,
                 fmt::format("robot {} ({} rows in trajectories.csv) is not in robots.csv",
                             first.robot_id, end - begin));
      } else {
        seen[static_cast<std::size_t>(first.robot)] = true;
        ++report_.robots_with_rows;
        OneRobot(order, begin, end);
      }
      begin = end;
    }
    // Every robot that arrived while the run recorded must have rows; with
    // no rows at all and no end_time_s, every robot of robots.csv.
    for (std::size_t n = 0; n < data_.robots.size(); ++n) {
      const Robot& r = data_.robots[n];
      if (seen[n]) continue;
      if (last_observable_ &&
          r.t_arrival > *last_observable_ + 0.5 * dt_ + Scaled(tol_, r.t_arrival)) {
        continue;  // arrived after the last step the run recorded
      }
      rec_.Add(Kind::kMissingData, r.t_arrival, r.id, -1, 0.0,
               fmt::format("robots.csv line {}: arrived at {} but has no rows in "
                           "trajectories.csv: nothing of its crossing is checked",
                           r.line, r.t_arrival));
    }
  }

  // What a robot's rows show, gathered row by row.
  struct RobotTrace {
    std::size_t lane_mismatch = 0;
    int mismatched_lane = 0;
    double mismatch_t = 0.0;
    std::optional<double> first_inside, first_out, first_coordinated, last_provisional;
    // Measured states (the lab) under the robot's own stall or lag tell no
    // event time: where an event is first seen after (or only during) such
    // rows, it happened in [window start, first seen].
    std::optional<double> fault_rows_from;  // the first of the current such rows
    std::optional<double> inside_window, out_window;
    // A run with faults: the reaction may make a coordinated robot
    // provisional again; t_coord is then its last coordination.
    bool reprovisioned = false;
    std::optional<double> last_coordination;
  };

  void OneRobot(const std::vector<std::size_t>& order, std::size_t begin, std::size_t end) {
    const auto& rows = data_.rows;
    const Row& first = rows[order[begin]];
    const Robot& r = RobotOf(first);
    const Lane* lane = LaneOf(r);
    first_k_[static_cast<std::size_t>(first.robot)] = first.k;
    CheckArrival(r, lane, first);
    RobotTrace trace;
    for (std::size_t n = begin; n < end; ++n) {
      const Row& row = rows[order[n]];
      if (row.lane != r.lane && trace.lane_mismatch++ == 0) {
        trace.mismatched_lane = row.lane;
        trace.mismatch_t = row.t;
      }
      CheckBounds(r, row);
      CheckPhase(r, row, trace);
      TraceEvents(r, lane, row, trace);
      if (n + 1 == end) break;
      CheckStep(r, row, rows[order[n + 1]]);
    }
    if (trace.lane_mismatch > 0) {
      rec_.Add(Kind::kConsistency, trace.mismatch_t, r.id, -1, 0.0,
               fmt::format("{} rows on lane {} but robots.csv says lane {}", trace.lane_mismatch,
                           LaneName(data_, trace.mismatched_lane), r.lane_name));
    }
    const Row& last = rows[order[end - 1]];
    const double slack = dt_ + Scaled(tol_, last.t);
    CheckCoordinationTime(r, trace, last, slack);
    if (!lane) return;
    // An event first seen right after rows that cannot show it, or not seen
    // by rows that end so: any time from the first of those rows on is its time.
    const auto within = [&](const std::optional<double>& sampled,
                            const std::optional<double>& window,
                            const std::optional<double>& recorded) -> std::optional<double> {
      const std::optional<double> from = sampled ? window : trace.fault_rows_from;
      const double to = sampled ? *sampled : last.t;
      if (from && recorded && *recorded >= *from - slack && *recorded <= to + slack)
        return recorded;
      return sampled;
    };
    CheckEvent(r, "t_enter", r.t_enter, within(trace.first_inside, trace.inside_window, r.t_enter),
               "x > 0", last.t, slack);
    CheckEvent(r, "t_exit", r.t_exit, within(trace.first_out, trace.out_window, r.t_exit),
               "x >= w + L", last.t, slack);
    CheckRowsReachTheEnd(r, *lane, last);
  }

  // The first row is the arrival of robots.csv: its time, at the RoI entry, its speed.
  void CheckArrival(const Robot& r, const Lane* lane, const Row& first) {
    if (r.handed_over) {
      CheckHandedOverArrival(r, lane, first);
      return;
    }
    if (std::fabs(first.t - r.t_arrival) > Scaled(tol_, r.t_arrival)) {
      rec_.Add(Kind::kConsistency, first.t, r.id, -1, std::fabs(first.t - r.t_arrival),
               fmt::format("first row at t = {} but t_arrival = {}", first.t, r.t_arrival));
    }
    // A measured x (the lab) lies near the entry; its plan starts there.
    const bool measured = !report_.options.check_dynamics && !std::isnan(first.x_plan);
    const double x0 = measured ? first.x_plan : first.x;
    if (lane && std::fabs(x0 + lane->approach) > Scaled(tol_, lane->approach)) {
      rec_.Add(Kind::kConsistency, first.t, r.id, -1, std::fabs(x0 + lane->approach),
               fmt::format("first row at {} = {}, not at the RoI entry -{}",
                           measured ? "x_plan" : "x", x0, lane->approach));
    }
    if (std::fabs(first.v - r.v_arrival) > Scaled(tol_, r.v_arrival)) {
      // A measured robot that arrives while it brakes for the e-stop is
      // slower than the speed it was commanded to enter with (v_arrival).
      std::string what = fmt::format("first row v = {} but v_arrival = {}", first.v, r.v_arrival);
      if (measured)
        rec_.AddOffThePlans(Kind::kConsistency, first.t, r.id, -1, std::fabs(first.v - r.v_arrival),
                            std::move(what));
      else
        rec_.Add(Kind::kConsistency, first.t, r.id, -1, std::fabs(first.v - r.v_arrival),
                 std::move(what));
    }
  }

  // On a network, a leg after the first: the robot came from the junction
  // behind when its front passed the split, which is this region's start, in
  // the step before its first row here. (Its motion across the hand-over is
  // judged with the network's links, NetworkChecker.)
  void CheckHandedOverArrival(const Robot& r, const Lane* lane, const Row& first) {
    if (r.t_arrival > first.t + Scaled(tol_, first.t) ||
        r.t_arrival < first.t - dt_ - Scaled(tol_, first.t)) {
      rec_.Add(Kind::kConsistency, first.t, r.id, -1, std::fabs(first.t - r.t_arrival),
               fmt::format("handed over at t_arrival = {} (legs.csv), but its first row here is "
                           "at t = {}, not within the step after it",
                           r.t_arrival, first.t));
    }
    if (!lane) return;
    const double start = -lane->approach, reach = r.vmax * dt_;
    if (first.x < start - Scaled(tol_, start) || first.x > start + reach + Scaled(tol_, start)) {
      rec_.Add(Kind::kConsistency, first.t, r.id, -1, std::fabs(first.x - start),
               fmt::format("handed over, its first row here is at x = {}, not within a step "
                           "({} m) of the region's start {}",
                           first.x, reach, start));
    }
  }

  // Bounds (3).
  void CheckBounds(const Robot& r, const Row& row) {
    if (row.v < -tol_) {
      rec_.Add(Kind::kSpeedBound, row.t, r.id, -1, -row.v, fmt::format("v = {} < 0", row.v));
    } else if (row.v > r.vmax + tol_) {
      rec_.Add(Kind::kSpeedBound, row.t, r.id, -1, row.v - r.vmax,
               fmt::format("v = {} > vmax = {}", row.v, r.vmax));
    }
    if (row.u < report_.umin - tol_) {
      rec_.Add(Kind::kAccelBound, row.t, r.id, -1, report_.umin - row.u,
               fmt::format("u = {} < umin = {}", row.u, report_.umin));
    } else if (row.u > report_.umax + tol_) {
      rec_.Add(Kind::kAccelBound, row.t, r.id, -1, row.u - report_.umax,
               fmt::format("u = {} > umax = {}", row.u, report_.umax));
    }
  }

  // Phases: never provisional again once coordinated; provisional rows stay
  // out of the intersection and able to stop before it.
  void CheckPhase(const Robot& r, const Row& row, RobotTrace& trace) {
    if (row.coordinated) {
      if (!trace.first_coordinated) trace.first_coordinated = row.t;
      if (!trace.last_coordination || trace.last_provisional > trace.last_coordination)
        trace.last_coordination = row.t;
      return;
    }
    if (trace.first_coordinated && MayBeProvisionalAgain(row.t)) {
      trace.reprovisioned = true;
    } else if (trace.first_coordinated) {
      rec_.Add(
          Kind::kConsistency, row.t, r.id, -1, row.t - *trace.first_coordinated,
          fmt::format("provisional again after being coordinated at {}", *trace.first_coordinated));
    }
    trace.last_provisional = row.t;
    if (row.x > report_.options.zone_margin_m + tol_) {
      rec_.Add(Kind::kProvisionalEntry, row.t, r.id, -1, row.x,
               fmt::format("x = {} > 0 in the provisional phase", row.x));
    }
    const double stop = row.v > 0.0 ? row.v * row.v / (2.0 * brake_) : 0.0;
    if (row.x <= tol_ && stop + row.x > report_.options.zone_margin_m + tol_) {
      rec_.Add(
          Kind::kStopping, row.t, r.id, -1, stop + row.x,
          fmt::format("stopping distance {} > distance to the intersection {}", stop, 0.0 - row.x));
    }
  }

  // Intersection entry and exit as the samples show them. Measured worlds
  // (the lab): robots.csv has the plan's event times, which its x_plan
  // samples show; x is judged by the tracking error.
  void TraceEvents(const Robot& r, const Lane* lane, const Row& row, RobotTrace& trace) const {
    if (!lane) return;
    // A world that reports measured states (the lab): the plan's x, which the
    // robot tracks within b (its measured x is noisy by millimetres). Under
    // its own stall or lag neither says when it entered or left: its plan goes
    // on without it until the fault is found, then starts again from where it
    // is, and its measured x is noise at a stop line.
    const bool measured_x = !report_.options.check_dynamics && !std::isnan(row.x_plan);
    if (measured_x && UnderFault(r.id, row.t)) {
      if (!trace.fault_rows_from) trace.fault_rows_from = row.t;
      return;
    }
    const double x = measured_x ? row.x_plan : row.x;
    if (!trace.first_inside && x > 0.0) {
      trace.first_inside = row.t;
      trace.inside_window = trace.fault_rows_from;
    }
    if (!trace.first_out && x >= lane->intersection + r.length) {
      trace.first_out = row.t;
      trace.out_window = trace.fault_rows_from;
    }
    trace.fault_rows_from.reset();
  }

  // A run with faults goes through a provisional phase again once a fault
  // is known (a closure announced or begun, a stall or lag begun): the
  // reaction, docs/design.md §12, not an inconsistency.
  // A stall or a lag of the robot is in effect over the step from t.
  bool UnderFault(std::int64_t robot, double t) const {
    if (!faults_) return false;
    for (const detail::Fault& f : data_.faults)
      if ((f.kind == "stall" || f.kind == "lag") && f.robot == robot && f.t_begin &&
          t >= *f.t_begin - tol_ && (!f.t_end || t < *f.t_end - tol_))
        return true;
    return false;
  }

  bool MayBeProvisionalAgain(double t) const {
    return first_fault_known_ && t >= *first_fault_known_ - tol_;
  }
  static std::optional<double> FirstFaultKnown(const RunData& data) {
    std::optional<double> first;
    for (const detail::Fault& f : data.faults)
      for (const auto& when : {f.t_begin, f.t_known})
        if (when && (!first || *when < *first)) first = when;
    return first;
  }

  // One step to the next row: one step apart, x not going back, and (2).
  void CheckStep(const Robot& r, const Row& row, const Row& next) {
    const std::int64_t step = next.k - row.k;
    if (step == 0) {
      rec_.Add(Kind::kConsistency, row.t, r.id, -1, 0.0, fmt::format("two rows at t = {}", row.t));
      return;
    }
    if (step > 1) {
      rec_.Add(Kind::kDynamics, row.t, r.id, -1, static_cast<double>(step - 1),
               fmt::format("rows missing: next row at t = {} after t = {} ({} steps missing)",
                           next.t, row.t, step - 1));
      return;
    }
    // A measured x may go back by its noise; the dynamics check says v >= 0.
    if (report_.options.check_dynamics && next.x < row.x - Scaled(tol_, row.x)) {
      rec_.Add(Kind::kConsistency, next.t, r.id, -1, row.x - next.x,
               fmt::format("x decreases from {} to {}", row.x, next.x));
    }
    // Under a stall or a lag a robot does what its fault makes of its
    // commands, not the u recorded (the plan's): (2) is not judged then.
    if (report_.options.check_dynamics && dt_ > 0.0 && UnderFault(r.id, row.t)) {
      ++dynamics_under_faults_;
      return;
    }
    if (report_.options.check_dynamics && dt_ > 0.0) {
      const double x_pred = row.x + row.v * dt_ + 0.5 * row.u * dt_ * dt_;
      const double v_pred = row.v + row.u * dt_;
      const double ex = std::fabs(next.x - x_pred);
      const double ev = std::fabs(next.v - v_pred);
      if (ex > Scaled(tol_, next.x) || ev > Scaled(tol_, next.v)) {
        rec_.Add(Kind::kDynamics, row.t, r.id, -1, std::max(ex, ev),
                 fmt::format("step {} -> {}: x = {} (expected {}), v = {} (expected {})", row.t,
                             next.t, next.x, x_pred, next.v, v_pred));
      }
    }
  }

  // Coordination time against the phase column.
  void CheckCoordinationTime(const Robot& r, const RobotTrace& trace, const Row& last,
                             double slack) {
    const std::optional<double>& first_coordinated =
        trace.reprovisioned ? trace.last_coordination : trace.first_coordinated;
    if (first_coordinated && !r.t_coord) {
      rec_.Add(Kind::kEventTimes, *first_coordinated, r.id, -1, 0.0,
               "coordinated rows but t_coord is empty");
    } else if (r.t_coord) {
      if (first_coordinated && std::fabs(*first_coordinated - *r.t_coord) > slack) {
        rec_.Add(Kind::kEventTimes, *first_coordinated, r.id, -1,
                 std::fabs(*first_coordinated - *r.t_coord),
                 fmt::format("first coordinated row at {} but t_coord = {}", *first_coordinated,
                             *r.t_coord));
      } else if (!first_coordinated && last.t > *r.t_coord + slack) {
        rec_.Add(
            Kind::kEventTimes, *r.t_coord, r.id, -1, last.t - *r.t_coord,
            fmt::format("t_coord = {} but rows until {} are all provisional", *r.t_coord, last.t));
      }
    }
  }

  // A robot's rows end where it leaves the RoI (x >= w + e, reached within
  // the next few steps) or where the run ends; rows that stop earlier were
  // cut off, and the rest of its crossing is unchecked.
  void CheckRowsReachTheEnd(const Robot& r, const Lane& lane, const Row& last) {
    if (!last_observable_ || last.t >= *last_observable_ - 0.5 * dt_ - Scaled(tol_, last.t)) return;
    // A measured x (the lab) and its plan: the farther of the two.
    const double x = std::isnan(last.x_plan) ? last.x : std::max(last.x, last.x_plan);
    const double roi_end = lane.intersection + lane.exit;
    // SUMO removes a robot up to two steps before its front reaches w + e.
    const double reach = 3.0 * r.vmax * dt_ + report_.options.zone_margin_m;
    if (x >= roi_end - reach - tol_) return;
    rec_.Add(Kind::kMissingData, last.t, r.id, -1, roi_end - x,
             fmt::format("its rows end at t = {} at x = {}, inside the RoI (it ends at w + e = "
                         "{}), while the run goes on to {}: the rest of its crossing is not in "
                         "trajectories.csv",
                         last.t, x, roi_end, data_.summary.end_time.value_or(*last_observable_)));
  }

  void CheckEvent(const Robot& r, const char* name, const std::optional<double>& recorded,
                  const std::optional<double>& sampled, const char* condition, double t_last,
                  double slack) {
    if (sampled && !recorded) {
      rec_.Add(
          Kind::kEventTimes, *sampled, r.id, -1, 0.0,
          fmt::format("{} is empty but the samples show {} at t = {}", name, condition, *sampled));
    } else if (sampled && recorded && std::fabs(*sampled - *recorded) > slack) {
      rec_.Add(Kind::kEventTimes, std::min(*sampled, *recorded), r.id, -1,
               std::fabs(*sampled - *recorded),
               fmt::format("{} = {} but the first sample with {} is at t = {}", name, *recorded,
                           condition, *sampled));
    } else if (!sampled && recorded && t_last > *recorded + slack) {
      rec_.Add(Kind::kEventTimes, *recorded, r.id, -1, t_last - *recorded,
               fmt::format("{} = {} but no sample until t = {} shows {}", name, *recorded, t_last,
                           condition));
    } else if (!sampled && recorded && *recorded > t_last + slack) {
      // robots.csv says it happened; the rows stop before it.
      rec_.Add(Kind::kMissingData, *recorded, r.id, -1, *recorded - t_last,
               fmt::format("{} = {} but its rows end at t = {}: the samples do not cover it", name,
                           *recorded, t_last));
    }
  }

  void PerStep() {
    const auto& rows = data_.rows;
    // Rows of robots known on a known lane, ordered by step, lane, lane order.
    std::vector<std::size_t> order;
    order.reserve(rows.size());
    for (std::size_t n = 0; n < rows.size(); ++n) {
      if (rows[n].robot >= 0 && RobotOf(rows[n]).lane >= 0) order.push_back(n);
    }
    auto lane_of = [&](std::size_t n) { return RobotOf(rows[n]).lane; };
    auto rank_of = [&](std::size_t n) { return rank_[static_cast<std::size_t>(rows[n].robot)]; };
    auto lane_then_rank = [&](std::size_t a, std::size_t b) {
      if (lane_of(a) != lane_of(b)) return lane_of(a) < lane_of(b);
      return rank_of(a) < rank_of(b);
    };
    // By step (bucketed where the steps are dense enough), then lane and rank.
    if (step_buckets_ > 0) {
      order = StableBucketOrder(order, step_buckets_,
                                [&](std::size_t n) { return static_cast<std::size_t>(rows[n].k); });
      SortWithinRuns(
          order, [&](std::size_t a, std::size_t b) { return rows[a].k == rows[b].k; },
          lane_then_rank);
    } else {
      std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        if (rows[a].k != rows[b].k) return rows[a].k < rows[b].k;
        return lane_then_rank(a, b);
      });
    }
    const std::size_t nl = data_.lanes.size();
    std::vector<std::size_t> inside;
    std::vector<std::pair<std::size_t, Footprint>> posed;
    std::size_t begin = 0;
    while (begin < order.size()) {
      std::size_t end = begin + 1;
      while (end < order.size() && rows[order[end]].k == rows[order[begin]].k) ++end;
      inside.clear();
      posed.clear();
      for (std::size_t n = begin; n < end; ++n) {
        const Row& follower = rows[order[n]];
        const Robot& rf = RobotOf(follower);
        const Lane& lane = data_.lanes[static_cast<std::size_t>(rf.lane)];
        if (follower.has_pose()) {
          ++report_.pose_rows;
          const std::optional<double> width = rf.width ? rf.width : lane.width;
          if (width && report_.options.check_poses) {
            posed.emplace_back(order[n], FootprintFromPose(follower.pos_x, follower.pos_y,
                                                           follower.angle, rf.length, *width));
          }
        }
        const double m = report_.options.zone_margin_m;
        if (follower.x > m + tol_ && follower.x < lane.intersection + rf.length - m - tol_) {
          inside.push_back(order[n]);
        }
        if (n == begin || lane_of(order[n - 1]) != rf.lane) continue;
        const Row& leader = rows[order[n - 1]];
        if (leader.robot == follower.robot) continue;  // duplicate row, reported already
        RearEnd(leader, follower);
      }
      for (std::size_t a = 0; a < inside.size(); ++a) {
        for (std::size_t b = a + 1; b < inside.size(); ++b) {
          const Row& ra = rows[inside[a]];
          const Row& rb = rows[inside[b]];
          const Robot& ia = RobotOf(ra);
          const Robot& ib = RobotOf(rb);
          if (!conflict_[static_cast<std::size_t>(ia.lane) * nl +
                         static_cast<std::size_t>(ib.lane)]) {
            continue;
          }
          const double wa = data_.lanes[static_cast<std::size_t>(ia.lane)].intersection + ia.length;
          const double wb = data_.lanes[static_cast<std::size_t>(ib.lane)].intersection + ib.length;
          const double m = report_.options.zone_margin_m;
          const double depth = std::min({ra.x - m, wa - m - ra.x, rb.x - m, wb - m - rb.x});
          rec_.Add(Kind::kIntersection, ra.t, ia.id, ib.id, depth,
                   fmt::format("robots {} (lane {}, x = {}) and {} (lane {}, x = {}) both inside",
                               ia.id, ia.lane_name, ra.x, ib.id, ib.lane_name, rb.x));
        }
      }
      PoseOverlaps(posed);
      begin = end;
    }
  }

  // Every pair of footprints of one time step: all pairs, not only those of
  // conflicting lanes, since the pose is where the world says the robot is.
  void PoseOverlaps(const std::vector<std::pair<std::size_t, Footprint>>& posed) {
    const auto& rows = data_.rows;
    const double tol = report_.options.pose_tol_m;
    for (std::size_t a = 0; a < posed.size(); ++a) {
      for (std::size_t b = a + 1; b < posed.size(); ++b) {
        const Row& ra = rows[posed[a].first];
        const Row& rb = rows[posed[b].first];
        if (ra.robot == rb.robot) continue;  // duplicate row, reported already
        ++report_.pose_pairs_tested;
        const Footprint& fa = posed[a].second;
        const Footprint& fb = posed[b].second;
        // Circumscribed circles apart: no overlap, no separating-axis test needed.
        const double reach =
            std::hypot(fa.half_length, fa.half_width) + std::hypot(fb.half_length, fb.half_width);
        const double dx = fb.cx - fa.cx, dy = fb.cy - fa.cy;
        if (dx * dx + dy * dy >= reach * reach) continue;
        const double depth = PenetrationDepth(fa, fb);
        if (depth <= tol) continue;
        const Robot& ia = RobotOf(ra);
        const Robot& ib = RobotOf(rb);
        rec_.Add(Kind::kPoseOverlap, ra.t, ia.id, ib.id, depth,
                 fmt::format("robots {} (lane {}, x = {}, front ({}, {}), angle {}) and {} "
                             "(lane {}, x = {}, front ({}, {}), angle {}) overlap by {} m",
                             ia.id, ia.lane_name, ra.x, ra.pos_x, ra.pos_y, ra.angle, ib.id,
                             ib.lane_name, rb.x, rb.pos_x, rb.pos_y, rb.angle, depth));
      }
    }
  }

  // world_poses.csv: every pair of bodies at each time, wherever they are.
  void WorldPoses() {
    const auto& poses = data_.world_poses;
    const double tol = report_.options.pose_tol_m;
    report_.world_pose_rows = poses.size();
    std::size_t begin = 0;
    std::vector<Footprint> fp;
    while (begin < poses.size()) {
      std::size_t end = begin + 1;
      while (end < poses.size() && poses[end].t == poses[begin].t) ++end;
      fp.clear();
      for (std::size_t n = begin; n < end; ++n)
        fp.push_back(FootprintFromPose(poses[n].pos_x, poses[n].pos_y, poses[n].angle,
                                       poses[n].length, poses[n].width));
      for (std::size_t a = 0; a < fp.size(); ++a)
        for (std::size_t b = a + 1; b < fp.size(); ++b) {
          ++report_.world_pose_pairs_tested;
          const double reach = std::hypot(fp[a].half_length, fp[a].half_width) +
                               std::hypot(fp[b].half_length, fp[b].half_width);
          const double dx = fp[b].cx - fp[a].cx, dy = fp[b].cy - fp[a].cy;
          if (dx * dx + dy * dy >= reach * reach) continue;
          const double depth = PenetrationDepth(fp[a], fp[b]);
          if (depth <= tol) continue;
          const detail::WorldPose& pa = poses[begin + a];
          const detail::WorldPose& pb = poses[begin + b];
          rec_.Add(Kind::kPoseOverlap, pa.t, pa.body, pb.body, depth,
                   fmt::format("world_poses.csv:{}: bodies {} (front ({}, {}), angle {}) and {} "
                               "(front ({}, {}), angle {}) overlap by {} m",
                               pa.line, pa.body, pa.pos_x, pa.pos_y, pa.angle, pb.body, pb.pos_x,
                               pb.pos_y, pb.angle, depth));
        }
      begin = end;
    }
  }

  // |x - x_plan|: how well the world followed the plan.
  void Tracking() {
    const auto& limit = report_.options.max_tracking_error_m;
    for (const Row& row : data_.rows) {
      if (std::isnan(row.x_plan)) continue;
      ++report_.tracking_rows;
      const double error = std::fabs(row.x - row.x_plan);
      if (report_.tracking_rows == 1 || error > report_.max_tracking_error_m) {
        report_.max_tracking_error_m = error;
        report_.max_tracking_error_t = row.t;
        report_.max_tracking_error_robot = row.robot_id;
      }
      if (limit && error > *limit + tol_) {
        rec_.Add(Kind::kTracking, row.t, row.robot_id, -1, error - *limit,
                 fmt::format("x = {} but x_plan = {}: |x - x_plan| = {} > {}", row.x, row.x_plan,
                             error, *limit));
      }
    }
  }

  void RearEnd(const Row& leader, const Row& follower) {
    const Robot& rj = RobotOf(leader);
    const Robot& ri = RobotOf(follower);
    const double gap = leader.x - follower.x;
    if (gap < rj.length - tol_) {
      rec_.Add(Kind::kOverlap, follower.t, ri.id, rj.id, rj.length - gap,
               fmt::format("robot {} at x = {} overlaps leader {} at x = {} (length {})", ri.id,
                           follower.x, rj.id, leader.x, rj.length));
      return;
    }
    const double required = RequiredRearGap(rj.length, follower.v, leader.v, brake_);
    if (gap < required - tol_) {
      const bool arrival = follower.k == first_k_[static_cast<std::size_t>(follower.robot)];
      rec_.Add(arrival ? Kind::kAdmission : Kind::kRearEnd, follower.t, ri.id, rj.id,
               required - gap,
               fmt::format("{}robot {} (x = {}, v = {}) behind {} (x = {}, v = {}): gap {} < {}",
                           arrival ? "at arrival: " : "", ri.id, follower.x, follower.v, rj.id,
                           leader.x, leader.v, gap, required));
    }
  }

  // [t_enter, t_exit] of robots on conflicting lanes, from robots.csv.
  void Intervals() {
    struct Interval {
      double a, b;
      int robot;
    };
    std::vector<Interval> intervals;
    for (std::size_t n = 0; n < data_.robots.size(); ++n) {
      const Robot& r = data_.robots[n];
      if (r.lane < 0 || !r.t_enter) continue;
      const double b = r.t_exit ? *r.t_exit : std::numeric_limits<double>::infinity();
      intervals.push_back({*r.t_enter, b, static_cast<int>(n)});
    }
    std::sort(intervals.begin(), intervals.end(),
              [](const Interval& p, const Interval& q) { return p.a < q.a; });
    const std::size_t nl = data_.lanes.size();
    for (std::size_t p = 0; p < intervals.size(); ++p) {
      const Interval& ip = intervals[p];
      const Robot& rp = data_.robots[static_cast<std::size_t>(ip.robot)];
      for (std::size_t q = p + 1; q < intervals.size() && intervals[q].a < ip.b - tol_; ++q) {
        const Interval& iq = intervals[q];
        const Robot& rq = data_.robots[static_cast<std::size_t>(iq.robot)];
        if (!conflict_[static_cast<std::size_t>(rp.lane) * nl +
                       static_cast<std::size_t>(rq.lane)]) {
          continue;
        }
        const double overlap = std::min(ip.b, iq.b) - iq.a;
        if (overlap <= tol_) continue;
        rec_.Add(Kind::kInterval, iq.a, rp.id, rq.id, overlap,
                 fmt::format("robot {} (lane {}) inside [{}, {}] and robot {} (lane {}) inside "
                             "[{}, {}]",
                             rp.id, rp.lane_name, ip.a, rp.t_exit ? fmt::format("{}", ip.b) : "-",
                             rq.id, rq.lane_name, iq.a, rq.t_exit ? fmt::format("{}", iq.b) : "-"));
      }
    }
  }

  // The closures and every robot out of the RoI at the end (docs/design.md §12).
  void Faults() {
    const detail::RunFrame frame{dt_,
                                 last_observable_,
                                 brake_,
                                 tol_,
                                 report_.options.zone_margin_m,
                                 report_.options.check_dynamics};
    faults_->CheckAfterRun(
        data_, frame,
        [this](Kind kind, double t, std::int64_t robot, std::int64_t other, double amount,
               std::string detail) { rec_.Add(kind, t, robot, other, amount, std::move(detail)); });
  }

  // What the run says it recorded against what the files hold, and the poses
  // of a world that records them.
  void Completeness() {
    constexpr double kNoTime = std::numeric_limits<double>::quiet_NaN();
    const auto& s = data_.summary;
    CheckSummaryCounts(data_, rec_);
    if (!report_.options.check_poses) return;
    // SUMO and the lab report where each robot is (README "Run outputs").
    const bool world_poses = s.backend == "sumo" || s.backend == "lab";
    if (world_poses && !data_.has_pose && !data_.rows.empty()) {
      rec_.Add(Kind::kMissingData, kNoTime, -1, -1, 0.0,
               fmt::format("summary.json says backend {}, whose runs record poses, but "
                           "trajectories.csv has no pos_x, pos_y, angle columns",
                           s.backend));
    }
    if (data_.has_pose) {
      std::size_t without = 0;
      double first_t = kNoTime;
      for (const Row& row : data_.rows) {
        if (row.has_pose()) continue;
        if (without++ == 0) first_t = row.t;
      }
      if (without > 0) {
        rec_.Add(Kind::kMissingData, first_t, -1, -1, static_cast<double>(without),
                 fmt::format("{} rows of trajectories.csv have no pose (pos_x, pos_y, angle "
                             "empty), the first at t = {}: their footprints are not checked",
                             without, first_t));
      }
    }
    if (s.backend == "lab" && !data_.has_world_poses && !data_.rows.empty()) {
      rec_.Add(Kind::kMissingData, kNoTime, -1, -1, 0.0,
               "summary.json says backend lab, whose runs record world_poses.csv, but the run "
               "directory has none");
    }
    if (data_.has_world_poses) WorldPosesCoverTheRows();
  }

  // world_poses.csv has every body at every step of the run: each step of
  // trajectories.csv has world poses within a step or two (a real-time run
  // logs them at its clock's time).
  void WorldPosesCoverTheRows() {
    std::vector<double> times;
    for (const detail::WorldPose& w : data_.world_poses)
      if (times.empty() || w.t != times.back()) times.push_back(w.t);
    const double reach = std::max(2.0 * dt_, 0.25);
    std::size_t uncovered = 0;
    double first_t = 0.0;
    for (const double t : step_times_) {
      const auto it = std::lower_bound(times.begin(), times.end(), t - reach);
      if (it != times.end() && *it <= t + reach) continue;
      if (uncovered++ == 0) first_t = t;
    }
    if (uncovered > 0) {
      rec_.Add(Kind::kMissingData, first_t, -1, -1, static_cast<double>(uncovered),
               fmt::format("world_poses.csv has no poses within {} s of {} times of "
                           "trajectories.csv, the first t = {}: the bodies there are not checked",
                           reach, uncovered, first_t));
    }
  }

  RunData& data_;
  CheckReport& report_;
  Recorder rec_;
  double tol_;
  // The last time whose rows the run records: end_time_s - dt (or the last
  // row's time without end_time_s); unset without either.
  std::optional<double> last_observable_;
  std::vector<double> step_times_;  // the distinct times of trajectories.csv, in order
  double brake_ = 2.0;
  double dt_ = 0.0;
  std::size_t step_buckets_ = 0;  // max k + 1 where every k is in [0, 4 rows + 1024), else 0
  std::vector<bool> conflict_;
  std::vector<int> rank_;
  std::vector<std::int64_t> first_k_;
  detail::FaultLedger* faults_;
  std::optional<double> first_fault_known_;  // when the run's first fault was known
  long dynamics_under_faults_ = 0;           // steps (2) was not judged on (UnderFault)
};

}  // namespace

namespace {

// A network's run (junctions.json, docs/design.md §18.4): what lies between
// its junctions, which the per-junction checks cannot see. Every robot's legs
// (legs.csv) follow the links from where robots.csv has it enter; where its
// rows go from one junction to the next, they do by a link, at its split, in
// consecutive steps and by the double integrator (2) across the change of
// coordinate; (6) holds between the last robot past a link's split and the
// first robot behind it; and summary.json's counts hold for the network.
class NetworkChecker {
 public:
  NetworkChecker(const RunData& all, const detail::NetworkData& net,
                 const std::vector<detail::Leg>& legs, CheckReport& report)
      : all_(all),
        net_(net),
        legs_(legs),
        report_(report),
        rec_(report, nullptr),
        tol_(report.options.tol) {
    for (const detail::Link& l : net_.links) {
      link_out_[{l.from, l.from_lane}] = &l;
      linked_into_.emplace(l.to, l.to_lane);
    }
    for (const Row& row : all_.rows) {
      const auto [it, added] = last_row_t_.try_emplace(row.robot_id, row.t);
      if (!added) it->second = std::max(it->second, row.t);
    }
    dt_ = all_.summary.sim_step.value_or(report.dt);
    brake_ = std::fabs(report.umin);
  }

  void Run() {
    Legs();
    HandOvers();
    LinkGaps();
    CheckSummaryCounts(all_, rec_);
  }

 private:
  using LaneKey = std::pair<int, std::string>;  // (junction index, lane id)

  const std::string& LaneName(const Row& row) const {
    static const std::string unknown = "?";
    return row.lane >= 0 ? all_.lanes[static_cast<std::size_t>(row.lane)].id : unknown;
  }
  std::int64_t Step(const Row& row) const {
    return dt_ > 0 ? std::llround((row.t - t0_) / dt_) : 0;
  }

  // Each robot's legs, in order of arrival, from its entry along the links.
  void Legs() {
    for (const detail::Leg& leg : legs_) by_robot_[leg.robot].push_back(&leg);
    for (auto& [id, legs] : by_robot_) {
      std::stable_sort(legs.begin(), legs.end(),
                       [](const auto* a, const auto* b) { return a->t_arrival < b->t_arrival; });
      const auto robot = all_.robot_index.find(id);
      if (robot == all_.robot_index.end()) {
        rec_.Add(
            Kind::kConsistency, legs.front()->t_arrival, id, -1, 0.0,
            fmt::format("legs.csv line {}: robot {} is not in robots.csv", legs.front()->line, id));
        continue;
      }
      const Robot& r = all_.robots[static_cast<std::size_t>(robot->second)];
      const detail::Leg& first = *legs.front();
      if (first.lane != r.lane_name ||
          std::fabs(first.t_arrival - r.t_arrival) > Scaled(tol_, r.t_arrival))
        rec_.Add(Kind::kConsistency, first.t_arrival, id, -1, 0.0,
                 fmt::format("legs.csv line {}: its first leg (lane {}, t_arrival {}) is not "
                             "where robots.csv has it enter (lane {}, t_arrival {})",
                             first.line, first.lane, first.t_arrival, r.lane_name, r.t_arrival));
      EntersAndLeaves(r, legs);
      for (std::size_t n = 0; n + 1 < legs.size(); ++n) {
        const auto from = Junction(*legs[n]), to = Junction(*legs[n + 1]);
        const auto link = from ? link_out_.find({*from, legs[n]->lane}) : link_out_.end();
        if (link == link_out_.end() || !to || link->second->to != *to ||
            link->second->to_lane != legs[n + 1]->lane)
          rec_.Add(Kind::kConsistency, legs[n + 1]->t_arrival, id, -1, 0.0,
                   fmt::format("legs.csv lines {} and {}: from junction {} lane {} to junction "
                               "{} lane {}, which no link of junctions.json joins",
                               legs[n]->line, legs[n + 1]->line, legs[n]->junction, legs[n]->lane,
                               legs[n + 1]->junction, legs[n + 1]->lane));
      }
    }
    for (const Robot& r : all_.robots)
      if (!by_robot_.count(r.id))
        rec_.Add(Kind::kMissingData, r.t_arrival, r.id, -1, 0.0,
                 fmt::format("robots.csv line {}: robot {} has no leg in legs.csv", r.line, r.id));
  }

  // A robot enters on a lane no link leads onto, and its last leg leaves the
  // network, unless the run ended first: rows that end at a split with no leg
  // after it would leave the rest of its way unchecked.
  void EntersAndLeaves(const Robot& r, const std::vector<const detail::Leg*>& legs) {
    const auto first = Junction(*legs.front()), last = Junction(*legs.back());
    if (first && linked_into_.count({*first, legs.front()->lane}))
      rec_.Add(Kind::kConsistency, legs.front()->t_arrival, r.id, -1, 0.0,
               fmt::format("legs.csv line {}: its first leg, junction {} lane {}, is where a "
                           "link leads on, not where robots enter",
                           legs.front()->line, legs.front()->junction, legs.front()->lane));
    if (!last || !link_out_.count({*last, legs.back()->lane})) return;
    const auto& end = all_.summary.end_time;
    const auto it = last_row_t_.find(r.id);
    const double last_row = it == last_row_t_.end() ? r.t_arrival : it->second;
    if (end && last_row < *end - 1.5 * dt_ - Scaled(tol_, *end))
      rec_.Add(Kind::kMissingData, last_row, r.id, -1, 0.0,
               fmt::format("its last leg, junction {} lane {}, goes on along a link, but its rows "
                           "end at t = {} while the run goes on to {}: the rest of its way is "
                           "not in the files",
                           legs.back()->junction, legs.back()->lane, last_row, *end));
  }

  std::optional<int> Junction(const detail::Leg& leg) const {
    const auto it = all_.junction_index.find(leg.junction);
    if (it == all_.junction_index.end()) return std::nullopt;
    return it->second;
  }

  // Rows of each robot in step order; where the junction changes, a link's hand-over.
  void HandOvers() {
    if (all_.rows.empty()) return;
    t0_ = all_.rows.front().t;
    for (const Row& row : all_.rows) t0_ = std::min(t0_, row.t);
    std::vector<std::size_t> order(all_.rows.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      const Row& ra = all_.rows[a];
      const Row& rb = all_.rows[b];
      return ra.robot_id != rb.robot_id ? ra.robot_id < rb.robot_id : ra.t < rb.t;
    });
    for (std::size_t n = 0; n + 1 < order.size(); ++n) {
      const Row& row = all_.rows[order[n]];
      const Row& next = all_.rows[order[n + 1]];
      if (row.robot_id != next.robot_id || row.junction == next.junction) continue;
      HandOver(row, next);
    }
  }

  void HandOver(const Row& row, const Row& next) {
    const auto link = link_out_.find({row.junction, LaneName(row)});
    if (link == link_out_.end() || link->second->to != next.junction ||
        link->second->to_lane != LaneName(next)) {
      rec_.Add(
          Kind::kConsistency, next.t, row.robot_id, -1, 0.0,
          fmt::format("from junction {} lane {} at t = {} to junction {} lane {} at t = {}, "
                      "which no link of junctions.json joins",
                      net_.ids[static_cast<std::size_t>(row.junction)], LaneName(row), row.t,
                      net_.ids[static_cast<std::size_t>(next.junction)], LaneName(next), next.t));
      return;
    }
    const detail::Link& l = *link->second;
    ++report_.hand_overs;
    if (Step(next) - Step(row) != 1) {
      rec_.Add(Kind::kDynamics, row.t, row.robot_id, -1, 0.0,
               fmt::format("handed from junction {} to {}: rows at t = {} and {}, not one step "
                           "apart",
                           net_.ids[static_cast<std::size_t>(l.from)],
                           net_.ids[static_cast<std::size_t>(l.to)], row.t, next.t));
      return;
    }
    // In the coordinate of the junction behind, by (2): x_to + offset.
    const double x_next = next.x + l.offset;
    const double x_pred = row.x + row.v * dt_ + 0.5 * row.u * dt_ * dt_;
    const double v_pred = row.v + row.u * dt_;
    const double ex = std::fabs(x_next - x_pred), ev = std::fabs(next.v - v_pred);
    if (ex > Scaled(tol_, x_next) || ev > Scaled(tol_, next.v))
      rec_.Add(Kind::kDynamics, row.t, row.robot_id, -1, std::max(ex, ev),
               fmt::format("handed from junction {} to {} (offset {}): x = {} (expected {} in "
                           "{}'s coordinate), v = {} (expected {})",
                           net_.ids[static_cast<std::size_t>(l.from)],
                           net_.ids[static_cast<std::size_t>(l.to)], l.offset, x_next, x_pred,
                           net_.ids[static_cast<std::size_t>(l.from)], next.v, v_pred));
    // At the split: before it at the last row behind, past it at the first ahead.
    if (row.x >= l.split + Scaled(tol_, l.split) || x_next < l.split - Scaled(tol_, l.split))
      rec_.Add(Kind::kConsistency, next.t, row.robot_id, -1, 0.0,
               fmt::format("handed from junction {} to {} between x = {} and {} (in {}'s "
                           "coordinate), not where it passes the split {}",
                           net_.ids[static_cast<std::size_t>(l.from)],
                           net_.ids[static_cast<std::size_t>(l.to)], row.x, x_next,
                           net_.ids[static_cast<std::size_t>(l.from)], l.split));
  }

  // (6) across each link: the robot past the split that is last on the lane
  // ahead leads the first robot behind it on the link.
  void LinkGaps() {
    std::map<std::int64_t, std::vector<std::size_t>> by_step;
    for (std::size_t n = 0; n < all_.rows.size(); ++n) by_step[Step(all_.rows[n])].push_back(n);
    std::map<LaneKey, std::pair<std::size_t, std::size_t>> ends;  // (rearmost, frontmost) rows
    for (const auto& [k, rows] : by_step) {
      ends.clear();
      for (std::size_t n : rows) {
        const Row& row = all_.rows[n];
        auto [it, added] = ends.try_emplace({row.junction, LaneName(row)}, n, n);
        if (added) continue;
        if (row.x < all_.rows[it->second.first].x) it->second.first = n;
        if (row.x > all_.rows[it->second.second].x) it->second.second = n;
      }
      for (const detail::Link& l : net_.links) {
        const auto ahead = ends.find({l.to, l.to_lane});
        const auto behind = ends.find({l.from, l.from_lane});
        if (ahead == ends.end() || behind == ends.end()) continue;
        ++report_.link_pairs_tested;
        Gap(all_.rows[ahead->second.first], all_.rows[behind->second.second], l);
      }
    }
  }

  void Gap(const Row& leader, const Row& follower, const detail::Link& l) {
    if (leader.robot < 0 || follower.robot < 0) return;  // reported as not in robots.csv
    const Robot& rj = all_.robots[static_cast<std::size_t>(leader.robot)];
    const Robot& ri = all_.robots[static_cast<std::size_t>(follower.robot)];
    const double gap = leader.x + l.offset - follower.x;
    const double required = RequiredRearGap(rj.length, follower.v, leader.v, brake_);
    if (gap >= required - tol_) return;
    rec_.Add(gap < rj.length - tol_ ? Kind::kOverlap : Kind::kRearEnd, follower.t, ri.id, rj.id,
             required - gap,
             fmt::format("across the link from junction {} to {}: robot {} (x = {}, v = {}) "
                         "behind {} (x = {} in {}'s coordinate, v = {}): gap {} < {}",
                         net_.ids[static_cast<std::size_t>(l.from)],
                         net_.ids[static_cast<std::size_t>(l.to)], ri.id, follower.x, follower.v,
                         rj.id, leader.x + l.offset, net_.ids[static_cast<std::size_t>(l.from)],
                         leader.v, gap, required));
  }

  const RunData& all_;
  const detail::NetworkData& net_;
  const std::vector<detail::Leg>& legs_;
  CheckReport& report_;
  Recorder rec_;
  double tol_;
  double dt_ = 0.0, t0_ = 0.0, brake_ = 2.0;
  std::map<LaneKey, const detail::Link*> link_out_;
  std::set<LaneKey> linked_into_;
  std::map<std::int64_t, double> last_row_t_;  // each robot's last row [s]
  std::map<std::int64_t, std::vector<const detail::Leg*>> by_robot_;
};

// Junction j's part of a network's run, as a run of its own: its lanes, each
// robot's leg there as one of its robots (the first leg as robots.csv has it,
// a later one handed over), and the rows in its region.
// A network's legs and rows by junction, and each robot's first arrival:
// sorted out once for every JunctionRun.
struct ByJunction {
  ByJunction(const RunData& all, const std::vector<detail::Leg>& all_legs, std::size_t junctions)
      : legs(junctions), rows(junctions) {
    for (const detail::Leg& leg : all_legs) {
      const auto [it, added] = first_arrival.try_emplace(leg.robot, leg.t_arrival);
      if (!added) it->second = std::min(it->second, leg.t_arrival);
      if (const auto j = all.junction_index.find(leg.junction); j != all.junction_index.end())
        legs[static_cast<std::size_t>(j->second)].push_back(&leg);
    }
    for (std::size_t n = 0; n < all.rows.size(); ++n)
      rows[static_cast<std::size_t>(all.rows[n].junction)].push_back(n);
  }
  std::map<std::int64_t, double> first_arrival;
  std::vector<std::vector<const detail::Leg*>> legs;  // by junction index
  std::vector<std::vector<std::size_t>> rows;         // indices into RunData::rows
};

RunData JunctionRun(const RunData& all, const detail::NetworkData& net, const ByJunction& parts,
                    int j) {
  RunData sub = net.junctions[static_cast<std::size_t>(j)];
  sub.summary = all.summary;
  sub.summary.robots_admitted.reset();  // counted for the network (NetworkChecker)
  sub.summary.robots_exited.reset();
  sub.summary.robot_steps.reset();
  sub.has_x_plan = all.has_x_plan;
  sub.has_pose = all.has_pose;
  for (const detail::Leg* in_legs : parts.legs[static_cast<std::size_t>(j)]) {
    const detail::Leg& leg = *in_legs;
    const auto in_all = all.robot_index.find(leg.robot);
    if (in_all == all.robot_index.end()) continue;  // NetworkChecker reports it
    Robot r = all.robots[static_cast<std::size_t>(in_all->second)];
    r.handed_over = leg.t_arrival > parts.first_arrival.at(leg.robot);
    r.lane_name = leg.lane;
    r.lane = LaneIndex(sub, leg.lane);
    r.t_arrival = leg.t_arrival;
    if (r.handed_over) r.t_tentative = leg.t_arrival;
    r.t_coord = leg.t_coord;
    r.t_enter = leg.t_enter;
    r.t_exit = leg.t_exit;
    r.line = leg.line;
    if (!sub.robot_index.emplace(r.id, static_cast<int>(sub.robots.size())).second)
      throw InputError(fmt::format("legs.csv line {}: robot {} crosses junction {} twice", leg.line,
                                   leg.robot, leg.junction));
    sub.robots.push_back(std::move(r));
  }
  for (std::size_t n : parts.rows[static_cast<std::size_t>(j)]) {
    const Row& row = all.rows[n];
    Row mine = row;
    const auto robot = sub.robot_index.find(row.robot_id);
    mine.robot = robot == sub.robot_index.end() ? -1 : robot->second;
    mine.lane =
        row.lane >= 0 ? LaneIndex(sub, all.lanes[static_cast<std::size_t>(row.lane)].id) : row.lane;
    sub.rows.push_back(mine);
  }
  return sub;
}

// The lane names of every junction, for reading robots.csv and trajectories.csv
// (their geometry is each junction's, JunctionRun), and the junctions by name.
void UnionOfLanes(const detail::NetworkData& network, RunData& data) {
  for (std::size_t j = 0; j < network.ids.size(); ++j) {
    data.junction_index.emplace(network.ids[j], static_cast<int>(j));
    for (const Lane& lane : network.junctions[j].lanes)
      if (data.lane_index.emplace(lane.id, static_cast<int>(data.lanes.size())).second) {
        data.lanes.push_back(lane);
        data.lanes.back().conflicts.clear();
      }
  }
}

void RequireAnInsideForEveryRobot(const detail::RunData& data, const CheckOptions& options);

// Every junction judged as a run of its own, then what lies between them.
void CheckNetwork(const RunData& all, const detail::NetworkData& network,
                  const std::vector<detail::Leg>& legs, const CheckOptions& options,
                  CheckReport& report) {
  report.checks_run.push_back(
      fmt::format("network of {} junctions, {} links (junctions.json): each junction judged as "
                  "a run of its own (violations name it); legs along the links, hand-overs at "
                  "the split by (2), (6) across every link, summary.json's counts",
                  network.ids.size(), network.links.size()));
  const ByJunction parts(all, legs, network.ids.size());
  std::size_t lanes = 0;
  for (std::size_t j = 0; j < network.ids.size(); ++j) {
    RunData sub = JunctionRun(all, network, parts, static_cast<int>(j));
    RequireAnInsideForEveryRobot(sub, options);
    Checker(sub, report, nullptr, fmt::format("junction {}: ", network.ids[j])).Run();
    lanes += sub.lanes.size();
  }
  NetworkChecker(all, network, legs, report).Run();
  report.lanes = lanes;
  report.robots = all.robots.size();
  report.rows = all.rows.size();
  std::set<std::int64_t> with_rows;
  std::set<double> times;
  for (const Row& row : all.rows) {
    with_rows.insert(row.robot_id);
    times.insert(row.t);
  }
  report.robots_with_rows = with_rows.size();
  report.steps = times.size();
  if (!times.empty()) report.t_first = *times.begin(), report.t_last = *times.rbegin();
  std::vector<std::string> notes;
  for (std::string& note : report.notes)
    if (std::find(notes.begin(), notes.end(), note) == notes.end())
      notes.push_back(std::move(note));
  report.notes = std::move(notes);
}

// A zone margin m judges a robot inside its lane's zone while m < x < w + L - m:
// with 2 m >= w + L nothing is ever inside, and (4) would pass unchecked.
void RequireAnInsideForEveryRobot(const detail::RunData& data, const CheckOptions& options) {
  const double m = options.zone_margin_m;
  if (m == 0.0) return;
  for (const Robot& r : data.robots) {
    if (r.lane < 0) continue;
    const double zone = data.lanes[static_cast<std::size_t>(r.lane)].intersection + r.length;
    if (2.0 * m < zone) continue;
    throw InputError(fmt::format(
        "zone margin {} m (--zone-margin) leaves nothing of the zone of lane {} inside (w + L = "
        "{} m for robot {}): it must be less than half of that",
        m, r.lane_name, zone, r.id));
  }
}

// The time of the lab's e-stop in `file` (lab_log.jsonl: one JSON object a
// line, {"t":T,"event":"estop"}), if it has one.
std::optional<double> ReadEStop(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(fmt::format("{}: cannot open", file.string()));
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.find("\"estop\"") == std::string::npos) continue;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception&) {
      throw InputError(fmt::format("{}:{}: not JSON", file.filename().string(), n));
    }
    if (!j.is_object() || j.value("event", "") != "estop") continue;
    if (!j.contains("t") || !j["t"].is_number() || !std::isfinite(j["t"].get<double>()))
      throw InputError(
          fmt::format("{}:{}: an e-stop without its time t", file.filename().string(), n));
    return j["t"].get<double>();
  }
  return std::nullopt;
}

CheckReport Check(const std::filesystem::path& run_dir, const TrajectoryRows* trajectories,
                  const CheckOptions& options) {
  if (!(options.tol >= 0.0) || !std::isfinite(options.tol)) {
    throw InputError(fmt::format("tolerance must be a finite number >= 0, got {}", options.tol));
  }
  if (!(options.pose_tol_m >= 0.0) || !std::isfinite(options.pose_tol_m)) {
    throw InputError(
        fmt::format("pose tolerance must be a finite number >= 0, got {}", options.pose_tol_m));
  }
  if (options.max_tracking_error_m &&
      (!(*options.max_tracking_error_m >= 0.0) || !std::isfinite(*options.max_tracking_error_m))) {
    throw InputError(fmt::format("tracking error limit must be a finite number >= 0, got {}",
                                 *options.max_tracking_error_m));
  }
  // NaN would make every "inside" test false: (4) and the provisional phase
  // would pass unchecked.
  if (!(options.zone_margin_m >= 0.0) || !std::isfinite(options.zone_margin_m)) {
    throw InputError(
        fmt::format("zone margin must be a finite number >= 0, got {}", options.zone_margin_m));
  }
  std::error_code ec;
  if (!std::filesystem::is_directory(run_dir, ec)) {
    throw InputError(fmt::format("{}: not a run directory (no such directory)", run_dir.string()));
  }
  detail::RunData data;
  std::optional<detail::NetworkData> network;
  if (std::filesystem::exists(run_dir / "junctions.json")) {
    network = detail::ReadJunctions(run_dir / "junctions.json");
    UnionOfLanes(*network, data);
  } else {
    detail::ReadGeometry(run_dir / "geometry.json", data);
  }
  detail::ReadSummary(run_dir / "summary.json", data);
  detail::ReadRobots(run_dir / "robots.csv", data);
  if (!network) RequireAnInsideForEveryRobot(data, options);
  if (trajectories) {
    detail::TakeTrajectories(*trajectories, data);
  } else {
    detail::ReadTrajectories(run_dir / "trajectories.csv", data);
  }

  CheckReport report;
  report.run_dir = run_dir;
  report.options = options;
  report.checks_run = {"bounds (3): speed, acceleration",
                       options.check_dynamics ? "dynamics (double integrator), continuity"
                                              : "continuity (dynamics skipped)",
                       "footprint overlap on a lane",
                       "rear-end safety (6), also at arrival",
                       "intersection safety (4) on samples",
                       "intersection intervals [t_enter, t_exit] (robots.csv)",
                       "event times t_coord/t_enter/t_exit vs samples",
                       "provisional phase: no entry, stopping condition (9)",
                       "consistency of the files",
                       "coverage: rows for every robot from arrival to leaving the RoI or the "
                       "run's end; summary.json's counts"};
  // The lab's mocap poses of every body, in the RoI or not.
  if (std::filesystem::exists(run_dir / "world_poses.csv")) {
    detail::ReadWorldPoses(run_dir / "world_poses.csv", data);
  }
  report.has_world_poses = data.has_world_poses;
  if (std::filesystem::exists(run_dir / "lab_log.jsonl")) {
    report.estop_t = ReadEStop(run_dir / "lab_log.jsonl");
    if (report.estop_t)
      report.checks_run.push_back(fmt::format(
          "after the e-stop at t = {} s (lab_log.jsonl): what braking off the plans breaks "
          "(tracking, acceleration, (6), (9), (4), a measured arrival speed) counted apart; "
          "collisions, speed, dynamics and the record's integrity judged",
          *report.estop_t));
  }
  if (data.has_world_poses && options.check_poses)
    report.checks_run.push_back("world poses (world_poses.csv): every pair of bodies per time");
  if (options.zone_margin_m > 0)
    report.checks_run.push_back(fmt::format(
        "(4) and the provisional phase judged {} m inside the padded zones (--zone-margin)",
        options.zone_margin_m));
  report.has_poses = data.has_pose;
  report.checks_run.push_back(
      !data.has_pose        ? "pose footprints skipped (no pos_x, pos_y, angle columns)"
      : options.check_poses ? "pose footprints (pos_x, pos_y, angle), every pair per step"
                            : "pose footprints skipped (--no-poses)");
  if (!data.has_x_plan) {
    report.checks_run.push_back("tracking error skipped (no x_plan column)");
  } else if (options.max_tracking_error_m) {
    report.checks_run.push_back(
        fmt::format("tracking error |x - x_plan| <= {} m", *options.max_tracking_error_m));
  } else {
    report.checks_run.push_back("tracking error |x - x_plan| (reported, no limit)");
  }
  std::optional<detail::FaultLedger> faults;
  if (std::filesystem::exists(run_dir / "faults.csv")) {
    detail::ReadFaults(run_dir / "faults.csv", data);
    faults.emplace(data, report);
    report.checks_run.push_back(fmt::format(
        "faults (faults.csv, docs/design.md §12): collisions at or after the first stall or lag "
        "{}; closed stretches entered by robots that could stop before them; every robot out of "
        "the RoI at the end",
        data.summary.fault_tolerance_enabled
            ? "judged (fault tolerance enabled)"
            : "outside the design, counted apart (fault tolerance not enabled)"));
  }
  if (network) {
    if (faults)
      throw InputError(
          fmt::format("{}: faults.csv on a network's run: not judged yet", run_dir.string()));
    CheckNetwork(data, *network, detail::ReadLegs(run_dir / "legs.csv"), options, report);
    return report;
  }
  Checker(data, report, faults ? &*faults : nullptr).Run();
  return report;
}

}  // namespace

CheckReport CheckRunDirectory(const std::filesystem::path& run_dir, const CheckOptions& options) {
  return Check(run_dir, nullptr, options);
}

CheckReport CheckRunDirectory(const std::filesystem::path& run_dir,
                              const TrajectoryRows& trajectories, const CheckOptions& options) {
  return Check(run_dir, &trajectories, options);
}

}  // namespace intman_check
