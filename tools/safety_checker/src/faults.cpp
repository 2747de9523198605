#include "faults.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace intman_check {

std::size_t FaultsReport::outside_total() const {
  std::size_t total = 0;
  for (const FaultCheck& f : faults) total += f.outside;
  return total;
}

namespace detail {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double Or(const std::optional<double>& value) { return value.value_or(kNaN); }

bool RobotFault(const FaultCheck& f) { return f.kind == "stall" || f.kind == "lag"; }

}  // namespace

FaultLedger::FaultLedger(const RunData& data, CheckReport& report) : data_(data), report_(report) {
  FaultsReport& out = report_.faults;
  out.present = data.has_faults;
  out.tolerance_given = data.summary.fault_tolerance_given;
  out.tolerance_enabled = data.summary.fault_tolerance_enabled;
  out.off_plan_tolerance_m = data.summary.off_plan_tolerance_m;
  out.rear_end_margin_m = data.summary.rear_end_margin_m;
  out.crossing_margin_s = data.summary.crossing_margin_s;
  for (const Fault& f : data.faults) {
    FaultCheck c;
    c.fault = f.id;
    c.kind = f.kind;
    c.robot = f.robot.value_or(-1);
    c.lane = f.lane;
    c.region = f.region_text;
    c.origin = f.origin;
    c.t_begin = Or(f.t_begin);
    c.t_end = Or(f.t_end);
    c.t_known = Or(f.t_known);
    c.t_detected = Or(f.t_detected);
    c.announced = f.announced;
    c.inside_design = !RobotFault(c) || out.tolerance_enabled;
    out.faults.push_back(std::move(c));
  }
  rows_.assign(data.robots.size(), {});
  for (std::size_t n = 0; n < data.rows.size(); ++n)
    if (data.rows[n].robot >= 0) rows_[static_cast<std::size_t>(data.rows[n].robot)].push_back(n);
  for (auto& rows : rows_)
    std::stable_sort(rows.begin(), rows.end(),
                     [&](std::size_t a, std::size_t b) { return data.rows[a].t < data.rows[b].t; });
}

bool FaultLedger::IsCollision(Kind kind) {
  switch (kind) {
    case Kind::kOverlap:
    case Kind::kRearEnd:
    case Kind::kAdmission:
    case Kind::kIntersection:
    case Kind::kInterval:
    case Kind::kPoseOverlap:
      return true;
    default:
      return false;
  }
}

// The stall or lag a collision at t is attributed to: one of its robots'
// begun by then, else the latest begun; none before the first began.
std::optional<std::size_t> FaultLedger::Attribute(double t, std::int64_t robot,
                                                  std::int64_t other) const {
  const auto& faults = report_.faults.faults;
  const double tol = report_.options.tol;
  std::optional<std::size_t> own, latest;
  for (std::size_t n = 0; n < faults.size(); ++n) {
    const FaultCheck& f = faults[n];
    if (!RobotFault(f) || std::isnan(f.t_begin) || !(f.t_begin <= t + tol)) continue;
    if (!latest || f.t_begin > faults[*latest].t_begin) latest = n;
    const bool mine = f.robot >= 0 && (f.robot == robot || f.robot == other);
    if (mine && (!own || f.t_begin > faults[*own].t_begin)) own = n;
  }
  return own ? own : latest;
}

std::string FaultLedger::Name(std::size_t fault) const {
  const FaultCheck& f = report_.faults.faults[fault];
  if (RobotFault(f))
    return fmt::format("fault {}, {} of robot {}", f.fault, f.kind,
                       f.robot >= 0 ? std::to_string(f.robot) : "?");
  return fmt::format("fault {}, closure of {}", f.fault, f.region);
}

void FaultLedger::Note(std::size_t fault, FaultFinding finding) {
  FaultCheck& f = report_.faults.faults[fault];
  if (finding.outside) {
    ++f.outside;
    ++f.outside_by_kind[static_cast<std::size_t>(finding.kind)];
  } else {
    ++f.violations;
  }
  const std::size_t max = report_.options.max_examples;
  if (max == 0) return;
  if (f.examples.size() == max && !(finding.t < f.examples.back().t)) return;
  const auto pos = std::upper_bound(f.examples.begin(), f.examples.end(), finding.t,
                                    [](double t, const FaultFinding& e) { return t < e.t; });
  f.examples.insert(pos, std::move(finding));
  if (f.examples.size() > max) f.examples.pop_back();
}

bool FaultLedger::Outside(Kind kind, double t, std::int64_t robot, std::int64_t other,
                          double amount, const std::string& detail) {
  if (!IsCollision(kind) || !std::isfinite(t)) return false;
  const std::optional<std::size_t> fault = Attribute(t, robot, other);
  if (!fault) return false;
  const bool outside = !report_.faults.tolerance_enabled;
  std::string why = outside ? fmt::format("outside the design ({} without fault tolerance): {}",
                                          Name(*fault), detail)
                            : fmt::format("with fault tolerance ({}): {}", Name(*fault), detail);
  Note(*fault, {kind, t, robot, other, amount, outside, std::move(why)});
  return outside;
}

void FaultLedger::CheckAfterRun(const RunData& data, const RunFrame& frame,
                                const ViolationSink& violation) {
  for (std::size_t n = 0; n < report_.faults.faults.size(); ++n)
    if (report_.faults.faults[n].kind == "closure") CheckClosure(data, frame, n, violation);
  CheckStillInRoi(data, frame, violation);
}

// The first of robot r's rows at or after t (nullptr: none).
const Row* FaultLedger::FirstRowFrom(const RunData& data, std::size_t r, double t,
                                     double tol) const {
  for (std::size_t n : rows_[r])
    if (data.rows[n].t >= t - tol) return &data.rows[n];
  return nullptr;
}

// A body in a closed stretch while it is closed and known
// (docs/design.md §12): a violation when the robot could have stopped before it when it
// became known, at its first sample then.
void FaultLedger::CheckClosure(const RunData& data, const RunFrame& frame, std::size_t fault,
                               const ViolationSink& violation) {
  const Fault& closure = data.faults[fault];
  if (!closure.t_begin) return;  // never took effect
  const double t_eff = std::max(*closure.t_begin, closure.t_known.value_or(*closure.t_begin));
  const double t_end = closure.t_end.value_or(std::numeric_limits<double>::infinity());
  const double tol = frame.tol;
  for (std::size_t r = 0; r < data.robots.size(); ++r) {
    const Robot& robot = data.robots[r];
    for (const Stretch& closed : closure.region) {
      if (closed.lane != robot.lane) continue;
      // A closed conflict zone ([0, w] of its lane) is entered the zone
      // margin inside it, as (4) is judged: a world that tracks within b
      // plans with zones padded by b. Whether the robot could stop is judged
      // before the padded zone, which its plan must keep out of (docs/design.md §12).
      Stretch s = closed;
      const double w = data.lanes[static_cast<std::size_t>(s.lane)].intersection;
      if (std::abs(s.from) <= tol && std::abs(s.to - w) <= 1e-6 && frame.zone_margin > 0) {
        s.from += frame.zone_margin;
        s.to -= frame.zone_margin;
      }
      const Row* first = nullptr;
      double depth = 0.0;
      for (std::size_t n : rows_[r]) {
        const Row& row = data.rows[n];
        if (row.t < t_eff - tol || row.t >= t_end - tol) continue;
        const double in = std::min(row.x - s.from, s.to - (row.x - robot.length));
        if (in <= tol) continue;
        if (!first) first = &row;
        depth = std::max(depth, in);
      }
      if (!first) continue;
      const Row* known = closure.t_known ? FirstRowFrom(data, r, *closure.t_known, tol) : nullptr;
      // Measured rows (the lab): where its plan had it, which it tracks within
      // b; its measured x is noisy (at rest at a stop line, millimetres past it).
      const double x_known = !known                                              ? kNaN
                             : std::isnan(known->x_plan) || frame.judge_dynamics ? known->x
                                                                                 : known->x_plan;
      const double v = known ? std::max(known->v, 0.0) : 0.0;
      const double stop = known ? x_known + v * v / (2.0 * frame.brake) : kNaN;
      // A robot its own stall or lag holds in the stretch did not enter it:
      // that fault put it there, not a plan (outside the design).
      const bool own_fault =
          std::any_of(data.faults.begin(), data.faults.end(), [&](const Fault& f) {
            return (f.kind == "stall" || f.kind == "lag") && f.robot == robot.id && f.t_begin &&
                   *f.t_begin <= first->t + tol && (!f.t_end || first->t < *f.t_end - tol);
          });
      const bool could_stop =
          !own_fault && known && x_known <= closed.from + tol && stop <= closed.from + tol;
      const std::string what = fmt::format(
          "robot {} (lane {}) in closed stretch {}:{}:{} at t = {} (x = {}, L = {}), {} m deep",
          robot.id, robot.lane_name, s.lane_name, s.from, s.to, first->t, first->x, robot.length,
          depth);
      const std::string when =
          !known ? std::string("the closure was never known")
                 : fmt::format("when it became known (t = {}): x = {}, v = {}, stops at x = {}",
                               known->t, known->x, known->v, stop);
      std::string detail =
          could_stop
              ? fmt::format("{} ({}): it could have stopped before {} {}", what, Name(fault),
                            closed.from, when)
              : fmt::format("outside the design ({}, {}: {}): {}", Name(fault),
                            own_fault ? std::string("its own stall or lag holds it there")
                                      : fmt::format("it could not stop before {}", closed.from),
                            when, what);
      Note(fault, {Kind::kClosure, first->t, robot.id, -1, depth, !could_stop, detail});
      if (could_stop) violation(Kind::kClosure, first->t, robot.id, -1, depth, std::move(detail));
    }
  }
}

// A fault that keeps robot `robot` (its front at x) in the RoI for good,
// none over before the run's end: its own stall or lag, a stall of a robot
// ahead of it on its lane, a stall of a robot in the intersection of a
// conflicting lane while it has not entered its own, or a closure of its
// lane ahead of its rear (docs/design.md §12).
std::optional<std::size_t> FaultLedger::HeldForGood(const RunData& data, const RunFrame& frame,
                                                    int robot, double x) const {
  const Robot& r = data.robots[static_cast<std::size_t>(robot)];
  auto for_good = [&](const Fault& f) {
    return f.t_begin && (!f.t_end || (frame.last_observable && *f.t_end > *frame.last_observable));
  };
  for (std::size_t n = 0; n < data.faults.size(); ++n) {
    const Fault& f = data.faults[n];
    if (!for_good(f)) continue;
    if (f.kind != "closure" && f.robot && *f.robot == r.id) return n;
    if (f.kind == "closure")
      for (const Stretch& s : f.region)
        if (s.lane == r.lane && s.to > x - r.length) return n;
    if (f.kind != "stall" || !f.robot) continue;
    const auto it = data.robot_index.find(*f.robot);
    if (it == data.robot_index.end() || rows_[static_cast<std::size_t>(it->second)].empty())
      continue;
    const Robot& other = data.robots[static_cast<std::size_t>(it->second)];
    const double other_x = data.rows[rows_[static_cast<std::size_t>(it->second)].back()].x;
    if (other.lane == r.lane && other_x > x) return n;
    if (other.lane < 0 || r.lane < 0 || x > frame.tol) continue;
    const Lane& lane = data.lanes[static_cast<std::size_t>(other.lane)];
    const bool inside = other_x > frame.tol && other_x < lane.intersection + other.length;
    const auto& conflicts = lane.conflicts;
    if (inside && std::find(conflicts.begin(), conflicts.end(), r.lane) != conflicts.end())
      return n;
  }
  return std::nullopt;
}

// Every robot has left the RoI by the run's end (docs/design.md §12): those
// still in it, front first on each lane, are held by a fault for good or
// behind one that is, else violations.
void FaultLedger::CheckStillInRoi(const RunData& data, const RunFrame& frame,
                                  const ViolationSink& violation) {
  if (!frame.last_observable) return;
  std::vector<std::pair<std::size_t, const Row*>> still;
  for (std::size_t r = 0; r < data.robots.size(); ++r) {
    const Robot& robot = data.robots[r];
    if (rows_[r].empty() || robot.lane < 0) continue;
    const Row& last = data.rows[rows_[r].back()];
    // Rows that stop earlier inside the RoI are missing data, checked apart.
    if (last.t < *frame.last_observable - 0.5 * frame.dt - frame.tol) continue;
    const Lane& lane = data.lanes[static_cast<std::size_t>(robot.lane)];
    // As the coverage check: a world removes a robot up to a few steps early.
    const double reach = 3.0 * robot.vmax * frame.dt + frame.zone_margin;
    if (last.x < lane.intersection + lane.exit - reach - frame.tol) still.emplace_back(r, &last);
  }
  std::stable_sort(still.begin(), still.end(), [&](const auto& a, const auto& b) {
    const int la = data.robots[a.first].lane, lb = data.robots[b.first].lane;
    return la != lb ? la < lb : a.second->x > b.second->x;
  });
  // What holds the robot ahead on the lane (kNone: nothing).
  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  std::size_t ahead = kNone;
  for (std::size_t n = 0; n < still.size(); ++n) {
    const auto [r, last] = still[n];
    const Robot& robot = data.robots[r];
    if (n == 0 || data.robots[still[n - 1].first].lane != robot.lane) ahead = kNone;
    const Lane& lane = data.lanes[static_cast<std::size_t>(robot.lane)];
    const double roi_end = lane.intersection + lane.exit;
    const std::string what = fmt::format(
        "robot {} (lane {}) still in the RoI at the run's end: x = {} at t = {} (the RoI ends at "
        "w + e = {})",
        robot.id, robot.lane_name, last->x, last->t, roi_end);
    const auto held = HeldForGood(data, frame, static_cast<int>(r), last->x);
    if (held) ahead = *held;
    if (ahead == kNone && last->v > 1e-6) {
      ++report_.faults.still_moving_at_drain_limit;
      continue;
    }
    if (ahead == kNone) {
      ++report_.faults.still_in_roi;
      violation(Kind::kStillInRoi, last->t, robot.id, -1, roi_end - last->x,
                what + ", though its faults were over");
      continue;
    }
    ++report_.faults.still_in_roi_outside;
    Note(ahead, {Kind::kStillInRoi, last->t, robot.id, -1, roi_end - last->x, true,
                 fmt::format("outside the design ({} lasts for good{}): {}", Name(ahead),
                             held ? "" : ", ahead of it", what)});
  }
}

}  // namespace detail
}  // namespace intman_check
