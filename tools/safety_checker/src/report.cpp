#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "intman_check/checker.hpp"

namespace intman_check {
namespace {

std::string Robots(const Violation& v) {
  if (v.robot < 0) return "-";
  if (v.other < 0) return fmt::format("{}", v.robot);
  return fmt::format("{},{}", v.robot, v.other);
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
  if (r.ok()) {
    line("  result: OK, no violations");
  } else {
    line(fmt::format("  result: FAILED, {} violations", r.total_violations()));
  }
  return out;
}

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
      {"zone_margin", number(r.options.zone_margin_m)},
      {"notes", r.notes},
      {"checks", r.checks_run},
      {"violations", kinds}};
  if (!r.estop_t) return json.dump(2) + "\n";
  Json with_estop = json;
  Json apart = Json::object();
  for (int k = 0; k < kNumKinds; ++k)
    if (r.after_estop[static_cast<std::size_t>(k)] > 0)
      apart[std::string(KindName(static_cast<Kind>(k)))] =
          r.after_estop[static_cast<std::size_t>(k)];
  with_estop["estop"] = {{"t", number(*r.estop_t)}, {"not_judged_after", apart}};
  return with_estop.dump(2) + "\n";
}

}  // namespace intman_check
