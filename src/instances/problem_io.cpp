#include "instances/problem_io.hpp"

#include <cmath>
#include <limits>

#include "util/input_error.hpp"

namespace intman {
namespace {

nlohmann::json TrajectoryToJson(const Trajectory& t) {
  return {
      {"node_times", t.node_times()}, {"x0", t.x().front()}, {"v0", t.v().front()}, {"u", t.u()}};
}

Trajectory TrajectoryFromJson(const nlohmann::json& j) {
  return Trajectory::FromControls(j.at("node_times").get<std::vector<double>>(),
                                  {j.at("x0").get<double>(), j.at("v0").get<double>()},
                                  j.at("u").get<std::vector<double>>());
}

}  // namespace

nlohmann::json ProblemToJson(const TrajectoryProblem& p) {
  nlohmann::json j;
  j["kind"] = to_string(p.kind);
  j["robot"] = {{"id", p.robot.id},
                {"lane", p.robot.lane},
                {"length_m", p.robot.length_m},
                {"vmax_mps", p.robot.vmax_mps},
                {"umin_mps2", p.robot.umin_mps2},
                {"umax_mps2", p.robot.umax_mps2},
                {"priority", p.robot.priority}};
  j["start"] = {{"x", p.start.x}, {"v", p.start.v}};
  j["node_times"] = p.node_times;
  // One leader bound at every instant is "leader", as in the saved instances;
  // anything else "leaders", each with its window (an infinite end as the
  // string "inf" or "-inf", so that a window that never opens survives).
  const auto end_json = [](double t) {
    return std::isfinite(t) ? nlohmann::json(t) : nlohmann::json(t > 0 ? "inf" : "-inf");
  };
  const auto leader_json = [&](const LeaderConstraint& l, bool windowed) {
    nlohmann::json out = {{"length_m", l.length_m}, {"trajectory", TrajectoryToJson(l.trajectory)}};
    if (windowed) {
      out["active_from_s"] = end_json(l.active_from_s);
      out["active_until_s"] = end_json(l.active_until_s);
    }
    return out;
  };
  if (p.leaders.size() == 1 && p.leaders[0].BindsThroughout()) {
    j["leader"] = leader_json(p.leaders[0], false);
  } else if (!p.leaders.empty()) {
    j["leaders"] = nlohmann::json::array();
    for (const LeaderConstraint& l : p.leaders) j["leaders"].push_back(leader_json(l, true));
  }
  j["stop_before_intersection"] = p.stop_before_intersection;
  if (p.stop_line_m != 0.0) j["stop_line_m"] = p.stop_line_m;  // files before N1 have none
  j["grid_stopping_step_s"] = p.grid_stopping_step_s;
  if (p.min_wait_time) j["min_wait_time"] = *p.min_wait_time;
  if (p.terminal_speed_max_mps) j["terminal_speed_max_mps"] = *p.terminal_speed_max_mps;
  j["rear_end_check_interval_s"] = p.rear_end_check_interval_s;
  j["extra_rear_end_check_times"] = p.extra_rear_end_check_times;
  j["safety_margin_m"] = p.safety_margin_m;
  j["tie_break_weight"] = p.tie_break_weight;
  return j;
}

TrajectoryProblem ProblemFromJson(const nlohmann::json& j, const std::string& source) {
  try {
    TrajectoryProblem p;
    const std::string kind = j.at("kind");
    if (kind != "provisional" && kind != "coordinated")
      ThrowInputError(source, "kind: expected provisional or coordinated, got " + kind);
    p.kind = kind == "provisional" ? ProblemKind::kProvisional : ProblemKind::kCoordinated;
    const auto& r = j.at("robot");
    p.robot.id = r.at("id");
    p.robot.lane = r.at("lane");
    p.robot.length_m = r.at("length_m");
    p.robot.vmax_mps = r.at("vmax_mps");
    p.robot.umin_mps2 = r.at("umin_mps2");
    p.robot.umax_mps2 = r.at("umax_mps2");
    p.robot.priority = r.at("priority");
    p.start = {j.at("start").at("x"), j.at("start").at("v")};
    p.node_times = j.at("node_times").get<std::vector<double>>();
    const auto end_from = [&](const nlohmann::json& e, const char* field) {
      if (e.is_number()) return e.get<double>();
      if (e == "inf") return std::numeric_limits<double>::infinity();
      if (e == "-inf") return -std::numeric_limits<double>::infinity();
      ThrowInputError(source, std::string(field) + ": expected seconds, \"inf\" or \"-inf\"");
    };
    const auto leader_from = [&](const nlohmann::json& l) {
      LeaderConstraint c{TrajectoryFromJson(l.at("trajectory")), l.at("length_m").get<double>()};
      if (l.contains("active_from_s"))
        c.active_from_s = end_from(l["active_from_s"], "leaders.active_from_s");
      if (l.contains("active_until_s"))
        c.active_until_s = end_from(l["active_until_s"], "leaders.active_until_s");
      return c;
    };
    if (j.contains("leader") && j.contains("leaders"))
      ThrowInputError(source, "leader and leaders: give one of them");
    if (j.contains("leader")) p.leaders.push_back(leader_from(j["leader"]));
    if (j.contains("leaders"))
      for (const nlohmann::json& l : j.at("leaders")) p.leaders.push_back(leader_from(l));
    p.stop_before_intersection = j.at("stop_before_intersection");
    if (j.contains("stop_line_m")) p.stop_line_m = j["stop_line_m"].get<double>();
    p.grid_stopping_step_s = j.at("grid_stopping_step_s");
    if (j.contains("min_wait_time")) p.min_wait_time = j["min_wait_time"].get<double>();
    if (j.contains("terminal_speed_max_mps"))
      p.terminal_speed_max_mps = j["terminal_speed_max_mps"].get<double>();
    p.rear_end_check_interval_s = j.at("rear_end_check_interval_s");
    p.extra_rear_end_check_times = j.at("extra_rear_end_check_times").get<std::vector<double>>();
    p.safety_margin_m = j.at("safety_margin_m");
    p.tie_break_weight = j.at("tie_break_weight");
    p.Validate();
    return p;
  } catch (const nlohmann::json::exception& e) {
    ThrowInputError(source, std::string("malformed problem: ") + e.what());
  } catch (const std::invalid_argument& e) {
    ThrowInputError(source, std::string("invalid problem: ") + e.what());
  }
}

nlohmann::json SolveRecordToJson(const TrajectoryProblem& problem, const SolveResult& result) {
  return {{"problem", ProblemToJson(problem)},   {"status", to_string(result.status)},
          {"objective", result.objective},       {"iterations", result.iterations},
          {"solve_time_s", result.solve_time_s}, {"message", result.message}};
}

}  // namespace intman
