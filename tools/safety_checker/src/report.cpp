#include <fmt/format.h>

#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>

#include "intman_check/checker.hpp"

namespace intman_check {
namespace {

std::string Robots(const Violation& v) {
  if (v.robot < 0) return "-";
  if (v.other < 0) return fmt::format("{}", v.robot);
  return fmt::format("{},{}", v.robot, v.other);
}

std::string Time(double t) { return std::isnan(t) ? "-" : fmt::format("{}", t); }

std::string Tolerance(const FaultsReport& f) {
  if (!f.tolerance_given) return "not enabled (summary.json has no \"fault_tolerance\")";
  if (!f.tolerance_enabled) return "not enabled";
  auto value = [](const std::optional<double>& v) { return v ? fmt::format("{}", *v) : "-"; };
  return fmt::format(
      "enabled (off-plan tolerance {} m, rear-end margin {} m, crossing margin {} s)",
      value(f.off_plan_tolerance_m), value(f.rear_end_margin_m), value(f.crossing_margin_s));
}

std::string Who(const FaultCheck& f) {
  if (f.kind == "closure")
    return fmt::format("region {}, known at {}{}", f.region, Time(f.t_known),
                       f.announced ? " (announced)" : "");
  return fmt::format("robot {}, lane {}", f.robot >= 0 ? std::to_string(f.robot) : "-",
                     f.lane.empty() ? "-" : f.lane);
}

std::string OutsideByKind(const FaultCheck& f) {
  std::string out;
  for (int k = 0; k < kNumKinds; ++k)
    if (f.outside_by_kind[static_cast<std::size_t>(k)] > 0)
      out += fmt::format("{}{} {}", out.empty() ? " (" : ", ", KindName(static_cast<Kind>(k)),
                         f.outside_by_kind[static_cast<std::size_t>(k)]);
  return out.empty() ? out : out + ")";
}

// The faults section: each fault, whether it is inside the design, what its
// checks found (docs/design.md §12).
void FormatFaults(const CheckReport& r, const std::function<void(const std::string&)>& line) {
  const FaultsReport& f = r.faults;
  line(fmt::format("  faults (faults.csv): {} faults; fault tolerance {}", f.faults.size(),
                   Tolerance(f)));
  for (const FaultCheck& c : f.faults) {
    line(fmt::format(
        "    fault {} {} ({}), t = [{}, {}){}: {}; {} violations, {} outside the "
        "design{}",
        c.fault, c.kind, Who(c), Time(c.t_begin), std::isnan(c.t_end) ? "for good" : Time(c.t_end),
        std::isnan(c.t_detected) ? "" : fmt::format(", detected at {}", c.t_detected),
        c.inside_design ? "inside the design" : "outside the design (no fault tolerance)",
        c.violations, c.outside, OutsideByKind(c)));
    for (const FaultFinding& e : c.examples)
      line(fmt::format("      {:<18} t = {:<10.6g} {}{}", KindName(e.kind), e.t,
                       e.outside ? "" : "VIOLATION ", e.detail));
  }
  line(fmt::format(
      "    robots still in the RoI at the end: {} violations, {} held by a fault for good (outside "
      "the design), {} still moving when the drain limit ended the run",
      f.still_in_roi, f.still_in_roi_outside, f.still_moving_at_drain_limit));
  line(fmt::format("    outside the design in all: {} (reported apart, not violations)",
                   f.outside_total()));
}

}  // namespace

std::string FormatReport(const CheckReport& r) {
  std::string out;
  auto line = [&out](const std::string& s) {
    out += s;
    out += '\n';
  };
  line(fmt::format("intman-check: {}", r.run_dir.string()));
  line(fmt::format("  geometry.json: {} lanes; robots.csv: {} robots", r.lanes, r.robots));
  line(fmt::format("  trajectories.csv: {} rows, {} robots, {} steps, t in [{}, {}], dt = {} s",
                   r.rows, r.robots_with_rows, r.steps, r.t_first, r.t_last, r.dt));
  line(fmt::format("  umin = {} m/s^2, umax = {} m/s^2, tol = {}", r.umin, r.umax, r.options.tol));
  if (r.tracking_rows == 0) {
    line("  tracking: no x_plan values");
  } else {
    line(fmt::format("  tracking: max |x - x_plan| = {:.6g} m (robot {} at t = {}) over {} rows{}",
                     r.max_tracking_error_m, r.max_tracking_error_robot, r.max_tracking_error_t,
                     r.tracking_rows,
                     r.options.max_tracking_error_m
                         ? fmt::format(", limit {} m", *r.options.max_tracking_error_m)
                         : std::string(", no limit")));
  }
  if (!r.has_poses) {
    line("  poses: no pos_x, pos_y, angle columns");
  } else if (!r.options.check_poses) {
    line(fmt::format("  poses: {} rows with a pose, not tested (--no-poses)", r.pose_rows));
  } else {
    line(fmt::format("  poses: {} rows with a pose, {} pose pairs tested, pose_tol = {} m",
                     r.pose_rows, r.pose_pairs_tested, r.options.pose_tol_m));
  }
  if (r.has_world_poses)
    line(fmt::format("  world poses: {} rows, {} pairs tested, pose_tol = {} m", r.world_pose_rows,
                     r.world_pose_pairs_tested, r.options.pose_tol_m));
  if (r.hand_overs > 0 || r.link_pairs_tested > 0)
    line(fmt::format("  network: {} hand-overs, {} pairs across links tested for (6)", r.hand_overs,
                     r.link_pairs_tested));
  if (r.estop_t) {
    std::string apart;
    for (int k = 0; k < kNumKinds; ++k)
      if (r.after_estop[static_cast<std::size_t>(k)] > 0)
        apart += fmt::format("{}{} {}", apart.empty() ? "" : ", ", KindName(static_cast<Kind>(k)),
                             r.after_estop[static_cast<std::size_t>(k)]);
    line(
        fmt::format("  e-stop: at t = {} s; what the braking after it breaks is not judged "
                    "({}), all else is",
                    *r.estop_t, apart.empty() ? "nothing else found" : apart));
  }
  for (const std::string& note : r.notes) line(fmt::format("  note: {}", note));
  if (r.faults.present) FormatFaults(r, line);
  line("  checks:");
  for (const std::string& check : r.checks_run) line(fmt::format("    {}", check));
  line("  violations by kind:");
  for (int k = 0; k < kNumKinds; ++k) {
    const auto kind = static_cast<Kind>(k);
    const KindSummary& s = r[kind];
    if (s.count == 0) {
      line(fmt::format("    {:<18} {:>8}", KindName(kind), 0));
    } else {
      line(fmt::format("    {:<18} {:>8}   worst {:.6g}   ({})", KindName(kind), s.count, s.worst,
                       KindDescription(kind)));
    }
  }
  if (!r.ok()) {
    line("  first violations:");
    for (int k = 0; k < kNumKinds; ++k) {
      for (const Violation& v : r.kinds[static_cast<std::size_t>(k)].examples) {
        line(fmt::format("    {:<18} t = {:<10.6g} robots {:<9} amount {:<11.6g} {}",
                         KindName(v.kind), v.t, Robots(v), v.amount, v.detail));
      }
    }
  }
  const std::string apart = r.faults.outside_total() > 0
                                ? fmt::format("; {} outside the design (faults, reported apart)",
                                              r.faults.outside_total())
                                : "";
  if (r.ok()) {
    line("  result: OK, no violations" + apart);
  } else {
    line(fmt::format("  result: FAILED, {} violations{}", r.total_violations(), apart));
  }
  return out;
}

namespace {

nlohmann::json FaultsJson(const CheckReport& r) {
  using Json = nlohmann::json;
  auto number = [](double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); };
  auto optional = [&](const std::optional<double>& x) { return x ? number(*x) : Json(nullptr); };
  const FaultsReport& f = r.faults;
  Json list = Json::array();
  for (const FaultCheck& c : f.faults) {
    Json findings = Json::array();
    for (const FaultFinding& e : c.examples) {
      Json robots = Json::array();
      if (e.robot >= 0) robots.push_back(e.robot);
      if (e.other >= 0) robots.push_back(e.other);
      findings.push_back({{"kind", std::string(KindName(e.kind))},
                          {"t", number(e.t)},
                          {"robots", robots},
                          {"amount", number(e.amount)},
                          {"outside_design", e.outside},
                          {"detail", e.detail}});
    }
    Json by_kind = Json::object();
    for (int k = 0; k < kNumKinds; ++k)
      if (c.outside_by_kind[static_cast<std::size_t>(k)] > 0)
        by_kind[std::string(KindName(static_cast<Kind>(k)))] =
            c.outside_by_kind[static_cast<std::size_t>(k)];
    list.push_back({{"fault", c.fault},
                    {"kind", c.kind},
                    {"robot", c.robot >= 0 ? Json(c.robot) : Json(nullptr)},
                    {"lane", c.lane},
                    {"region", c.region},
                    {"origin", c.origin},
                    {"t_begin", number(c.t_begin)},
                    {"t_end", number(c.t_end)},
                    {"t_known", number(c.t_known)},
                    {"t_detected", number(c.t_detected)},
                    {"announced", c.announced},
                    {"inside_design", c.inside_design},
                    {"violations", c.violations},
                    {"outside_design", c.outside},
                    {"outside_design_by_kind", by_kind},
                    {"findings", findings}});
  }
  return {{"fault_tolerance",
           {{"given", f.tolerance_given},
            {"enabled", f.tolerance_enabled},
            {"off_plan_tolerance_m", optional(f.off_plan_tolerance_m)},
            {"rear_end_margin_m", optional(f.rear_end_margin_m)},
            {"crossing_margin_s", optional(f.crossing_margin_s)}}},
          {"outside_design", f.outside_total()},
          {"still_in_roi", f.still_in_roi},
          {"still_in_roi_outside_design", f.still_in_roi_outside},
          {"still_moving_at_drain_limit", f.still_moving_at_drain_limit},
          {"list", list}};
}

}  // namespace

std::string ReportToJson(const CheckReport& r) {
  using Json = nlohmann::json;
  auto number = [](double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); };
  Json kinds = Json::object();
  for (int k = 0; k < kNumKinds; ++k) {
    const auto kind = static_cast<Kind>(k);
    const KindSummary& s = r[kind];
    Json examples = Json::array();
    for (const Violation& v : s.examples) {
      Json robots = Json::array();
      if (v.robot >= 0) robots.push_back(v.robot);
      if (v.other >= 0) robots.push_back(v.other);
      examples.push_back({{"t", number(v.t)},
                          {"robots", robots},
                          {"amount", number(v.amount)},
                          {"detail", v.detail}});
    }
    kinds[std::string(KindName(kind))] = {{"count", s.count},
                                          {"worst", number(s.worst)},
                                          {"description", std::string(KindDescription(kind))},
                                          {"examples", examples}};
  }
  const Json json = {
      {"run_dir", r.run_dir.string()},
      {"ok", r.ok()},
      {"total_violations", r.total_violations()},
      {"lanes", r.lanes},
      {"robots", r.robots},
      {"robots_with_rows", r.robots_with_rows},
      {"rows", r.rows},
      {"steps", r.steps},
      {"t_first", number(r.t_first)},
      {"t_last", number(r.t_last)},
      {"dt", number(r.dt)},
      {"umin", number(r.umin)},
      {"umax", number(r.umax)},
      {"tol", number(r.options.tol)},
      {"check_dynamics", r.options.check_dynamics},
      {"tracking_rows", r.tracking_rows},
      {"max_tracking_error", r.tracking_rows ? number(r.max_tracking_error_m) : Json(nullptr)},
      {"max_tracking_error_limit",
       r.options.max_tracking_error_m ? number(*r.options.max_tracking_error_m) : Json(nullptr)},
      {"has_poses", r.has_poses},
      {"pose_rows", r.pose_rows},
      {"pose_pairs_tested", r.pose_pairs_tested},
      {"pose_tol", number(r.options.pose_tol_m)},
      {"world_pose_rows", r.world_pose_rows},
      {"world_pose_pairs_tested", r.world_pose_pairs_tested},
      {"hand_overs", r.hand_overs},
      {"link_pairs_tested", r.link_pairs_tested},
      {"zone_margin", number(r.options.zone_margin_m)},
      {"notes", r.notes},
      {"checks", r.checks_run},
      {"violations", kinds}};
  if (!r.estop_t && !r.faults.present) return json.dump(2) + "\n";
  if (!r.estop_t) {
    Json with_faults = json;
    with_faults["faults"] = FaultsJson(r);
    return with_faults.dump(2) + "\n";
  }
  Json with_estop = json;
  Json apart = Json::object();
  for (int k = 0; k < kNumKinds; ++k)
    if (r.after_estop[static_cast<std::size_t>(k)] > 0)
      apart[std::string(KindName(static_cast<Kind>(k)))] =
          r.after_estop[static_cast<std::size_t>(k)];
  with_estop["estop"] = {{"t", number(*r.estop_t)}, {"not_judged_after", apart}};
  if (r.faults.present) with_estop["faults"] = FaultsJson(r);
  return with_estop.dump(2) + "\n";
}

}  // namespace intman_check
