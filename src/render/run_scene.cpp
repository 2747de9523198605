#include "render/run_scene.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <system_error>

#include "network/network.hpp"
#include "render/csv_field.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

void RequireFile(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec))
    throw InputError(fmt::format("{}: missing (no such file)", file.string()));
}

Json ReadJson(const fs::path& file) {
  RequireFile(file);
  std::ifstream in(file);
  if (!in) throw InputError(fmt::format("{}: cannot open", file.string()));
  try {
    return Json::parse(in);
  } catch (const Json::exception& e) {
    throw InputError(fmt::format("{}: malformed JSON: {}", file.string(), e.what()));
  }
}

template <class T>
T Field(const fs::path& file, const Json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key))
    throw InputError(fmt::format("{}: {}\"{}\" is missing", file.string(), where, key));
  try {
    return j.at(key).get<T>();
  } catch (const Json::exception&) {
    throw InputError(fmt::format("{}: {}\"{}\" has the wrong type", file.string(), where, key));
  }
}

// A lane id: an integer JSON number (nlohmann would truncate 1.5 to 1).
int Id(const fs::path& file, const Json& value, const std::string& where) {
  if (!value.is_number_integer() || value.get<long long>() < std::numeric_limits<int>::min() ||
      value.get<long long>() > std::numeric_limits<int>::max())
    throw InputError(fmt::format("{}: {}a lane id must be an integer, got {}", file.string(), where,
                                 value.dump()));
  return value.get<int>();
}

// A number in [lo, hi] (JSON reads 1e400 as infinity).
double Number(const fs::path& file, const Json& j, const char* key, const std::string& where,
              double lo, double hi, bool lo_open = false) {
  const double v = Field<double>(file, j, key, where);
  if (!std::isfinite(v) || v < lo || (lo_open && v == lo) || v > hi)
    throw InputError(fmt::format("{}: {}\"{}\" = {}: must be in {}{}, {}]", file.string(), where,
                                 key, v, lo_open ? "(" : "[", lo, hi));
  return v;
}

// Lengths of a lane, of a robot, and times beyond any run intman writes.
constexpr double kMaxLengthM = 1e4;
constexpr double kMaxRobotSizeM = 100.0;
constexpr double kMaxTimeS = 1e9;

void ReadRobots(const fs::path& file, RunScene& scene) {
  RequireFile(file);
  try {
    render_csv::Reader<7> in(file.string());
    in.read_header(io::ignore_extra_column, "robot", "lane", "priority", "length", "t_enter",
                   "t_exit", "width");
    char* f[7] = {};
    while (in.read_row(f[0], f[1], f[2], f[3], f[4], f[5], f[6])) {
      const unsigned line = in.get_file_line();
      SceneRobot r;
      r.id = render_csv::Integer(file, line, "robot", f[0]);
      r.lane = render_csv::Integer(file, line, "lane", f[1]);
      r.priority = render_csv::Number(file, line, "priority", f[2]);
      r.length_m = render_csv::Number(file, line, "length", f[3]);
      r.t_enter = render_csv::OptionalNumber(file, line, "t_enter", f[4]);
      r.t_exit = render_csv::OptionalNumber(file, line, "t_exit", f[5]);
      r.width_m = render_csv::Number(file, line, "width", f[6]);
      for (const auto& [column, v] :
           {std::pair{"length", r.length_m}, std::pair{"width", r.width_m}})
        if (!(v > 0.0 && v <= kMaxRobotSizeM))
          throw InputError(fmt::format("{}:{}: {} {}: must be in (0, {}] m", file.string(), line,
                                       column, v, kMaxRobotSizeM));
      // A network's robots get their lanes from legs.csv (ReadLegs).
      if (scene.lane_of.empty() && !scene.lanes.count(r.lane))
        throw InputError(
            fmt::format("{}:{}: lane {} is not in geometry.json", file.string(), line, r.lane));
      if (!scene.robots.emplace(r.id, r).second)
        throw InputError(fmt::format("{}:{}: robot {} appears twice", file.string(), line, r.id));
    }
  } catch (const io::error::base& e) {
    throw render_csv::CsvError(file, e);
  }
}

SceneFaultKind FaultKind(const fs::path& file, unsigned line, const std::string& kind) {
  if (kind == "stall") return SceneFaultKind::kStall;
  if (kind == "lag") return SceneFaultKind::kLag;
  if (kind == "closure") return SceneFaultKind::kClosure;
  throw InputError(fmt::format("{}:{}: kind {}: must be stall, lag or closure", file.string(), line,
                               kind.empty() ? "''" : kind));
}

// A closure's region: stretches LANE:FROM:TO separated by blanks (docs/design.md §17.3).
std::vector<ClosedStretch> Region(const fs::path& file, unsigned line, const std::string& text,
                                  const RunScene& scene) {
  std::vector<ClosedStretch> out;
  std::istringstream in(text);
  std::string item;
  while (in >> item) {
    const auto a = item.find(':'), b = item.find(':', a == std::string::npos ? a : a + 1);
    if (a == std::string::npos || b == std::string::npos)
      throw InputError(
          fmt::format("{}:{}: region {}: a stretch is LANE:FROM:TO", file.string(), line, item));
    const std::string lane = item.substr(0, a), from = item.substr(a + 1, b - a - 1),
                      to = item.substr(b + 1);
    ClosedStretch s;
    s.lane = render_csv::Integer(file, line, "region", lane.c_str());
    s.from_m = render_csv::Number(file, line, "region", from.c_str());
    s.to_m = render_csv::Number(file, line, "region", to.c_str());
    if (!scene.lanes.count(s.lane))
      throw InputError(fmt::format("{}:{}: region {}: lane {} is not in geometry.json",
                                   file.string(), line, item, s.lane));
    if (!(s.from_m <= s.to_m))
      throw InputError(
          fmt::format("{}:{}: region {}: FROM must not exceed TO", file.string(), line, item));
    out.push_back(s);
  }
  return out;
}

// faults.csv, columns by name (others, e.g. t_detected, are ignored).
void ReadFaults(const fs::path& file, RunScene& scene) {
  std::error_code ec;
  if (!fs::exists(file, ec)) return;  // a run without faults
  RequireFile(file);
  try {
    render_csv::Reader<8> in(file.string());
    in.read_header(io::ignore_extra_column, "fault", "kind", "robot", "region", "t_begin", "t_end",
                   "t_known", "announced");
    char* f[8] = {};
    while (in.read_row(f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7])) {
      const unsigned line = in.get_file_line();
      SceneFault x;
      x.id = render_csv::Integer(file, line, "fault", f[0]);
      x.kind = FaultKind(file, line, f[1]);
      if (*f[2] != '\0') x.robot = render_csv::Integer(file, line, "robot", f[2]);
      x.region = Region(file, line, f[3], scene);
      x.t_begin = render_csv::OptionalNumber(file, line, "t_begin", f[4]);
      x.t_end = render_csv::OptionalNumber(file, line, "t_end", f[5]);
      x.t_known = render_csv::OptionalNumber(file, line, "t_known", f[6]);
      x.announced = std::string(f[7]) == "1";
      scene.faults.push_back(std::move(x));
    }
  } catch (const io::error::base& e) {
    throw render_csv::CsvError(file, e);
  }
}

// legs.csv of a network run: each robot's legs, its lane its first one's.
void ReadLegs(const fs::path& file, RunScene& scene) {
  RequireFile(file);
  try {
    render_csv::Reader<5> in(file.string());
    in.read_header(io::ignore_extra_column, "robot", "junction", "lane", "t_enter", "t_exit");
    char* f[5] = {};
    while (in.read_row(f[0], f[1], f[2], f[3], f[4])) {
      const unsigned line = in.get_file_line();
      const int robot = render_csv::Integer(file, line, "robot", f[0]);
      const int path = render_csv::Integer(file, line, "lane", f[2]);
      const auto lane = scene.lane_of.find({f[1], path});
      if (lane == scene.lane_of.end())
        throw InputError(fmt::format("{}:{}: junction {} lane {} is not in junctions.json",
                                     file.string(), line, f[1], path));
      const auto it = scene.robots.find(robot);
      if (it == scene.robots.end())
        throw InputError(
            fmt::format("{}:{}: robot {} is not in robots.csv", file.string(), line, robot));
      SceneRobot& r = it->second;
      if (r.legs.empty()) r.lane = lane->second;
      r.legs.push_back({lane->second, render_csv::OptionalNumber(file, line, "t_enter", f[3]),
                        render_csv::OptionalNumber(file, line, "t_exit", f[4])});
    }
  } catch (const io::error::base& e) {
    throw render_csv::CsvError(file, e);
  }
  for (const auto& [id, r] : scene.robots)
    if (r.legs.empty()) throw InputError(fmt::format("{}: robot {} has no leg", file.string(), id));
}

// The lanes of one junction (geometry.json's "lanes", or a junction's of
// junctions.json) onto the scene, numbered by `scene_id` (the lane path's id
// on one junction).
void ReadLanes(const fs::path& g, const Json& lanes, const SumoIntersection& net,
               const fs::path& net_file, const std::function<int(int)>& scene_id, RunScene& scene) {
  // Messages name the junction on a network.
  const std::string junction = scene.lane_of.empty() ? "" : "junction " + net.junction_id + ": ";
  if (!lanes.is_array()) throw InputError(fmt::format("{}: \"lanes\" is missing", g.string()));
  std::vector<std::pair<int, std::vector<int>>> conflicts;  // scene lane, conflicting paths
  for (const Json& l : lanes) {
    if (!l.is_object() || !l.contains("id"))
      throw InputError(fmt::format("{}: lane: \"id\" is missing", g.string()));
    const int id = Id(g, l.at("id"), "lane: ");
    const std::string where = fmt::format("{}lane {}: ", junction, id);
    const SumoLanePath* path = nullptr;
    for (const SumoLanePath& p : net.paths)
      if (p.id == id) path = &p;
    if (path == nullptr)
      throw InputError(
          fmt::format("{}: {}lane {} is not in {}", g.string(), junction, id, net_file.string()));
    SceneLane lane{
        scene_id(id), net.junction_id, id, LanePathShape(*path), 0.0, 0.0, 0.0, 0.0, 0.0, {}};
    lane.zone_entry_offset_m = Number(g, l, "zone_entry_offset", where, -kMaxLengthM, kMaxLengthM);
    lane.approach_length_m = Number(g, l, "approach_length", where, 0.0, kMaxLengthM, true);
    lane.intersection_length_m = Number(g, l, "intersection_length", where, 0.0, kMaxLengthM, true);
    lane.exit_length_m = Number(g, l, "exit_length", where, 0.0, kMaxLengthM);
    lane.width_m = Number(g, l, "width", where, 0.0, kMaxRobotSizeM, true);
    const Json c = Field<Json>(g, l, "conflicts", where);
    if (!c.is_array())
      throw InputError(fmt::format("{}: {}\"conflicts\" has the wrong type", g.string(), where));
    std::vector<int> paths;
    for (const Json& x : c) paths.push_back(Id(g, x, where + "conflicts: "));
    conflicts.emplace_back(lane.id, std::move(paths));
    if (!scene.lanes.emplace(lane.id, std::move(lane)).second)
      throw InputError(fmt::format("{}: {}lane {} appears twice", g.string(), junction, id));
  }
  for (auto& [lane, paths] : conflicts)
    for (const int p : paths) scene.lanes.at(lane).conflicts.push_back(scene_id(p));
}

// A network run's junctions and their lanes (network.net.xml, junctions.json).
void ReadNetworkLanes(const fs::path& net_file, const fs::path& g, RunScene& scene) {
  Network network;
  try {
    NetworkOptions options;
    options.several_junctions = true;
    network = LoadNetwork(net_file.string(), options);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(fmt::format("{}: {}", net_file.string(), e.what()));
  }
  const Json j = ReadJson(g);
  const Json junctions = Field<Json>(g, j, "junctions", "");
  if (!junctions.is_array() || junctions.empty())
    throw InputError(fmt::format("{}: \"junctions\" is not a list of junctions", g.string()));
  for (const Json& junction : junctions) {
    const std::string id = Field<std::string>(g, junction, "id", "junction: ");
    const SumoIntersection* net = network.Find(id);
    if (net == nullptr)
      throw InputError(
          fmt::format("{}: junction {} is not in {}", g.string(), id, net_file.string()));
    scene.junctions.push_back({id, net->junction_shape});
    // Scene lane ids in the order of junctions.json, from 1.
    std::map<int, int> ids;
    for (const Json& l : Field<Json>(g, junction, "lanes", "junction " + id + ": "))
      if (l.is_object() && l.contains("id")) {
        const int path = Id(g, l.at("id"), "junction " + id + ": lane: ");
        const int scene_id = static_cast<int>(scene.lane_of.size()) + 1;
        if (scene.lane_of.emplace(std::make_pair(id, path), scene_id).second) ids[path] = scene_id;
      }
    ReadLanes(
        g, junction.at("lanes"), *net, net_file,
        [&](int path) {
          const auto it = ids.find(path);
          if (it == ids.end())
            throw InputError(
                fmt::format("{}: junction {}: a lane's conflicts name lane {}, which it lacks",
                            g.string(), id, path));
          return it->second;
        },
        scene);
  }
}

}  // namespace

std::optional<int> SceneLaneOf(const RunScene& scene, const std::string& junction, int lane) {
  if (scene.lane_of.empty())
    return scene.lanes.count(lane) ? std::optional<int>(lane) : std::nullopt;
  const auto it = scene.lane_of.find({junction, lane});
  return it == scene.lane_of.end() ? std::nullopt : std::optional<int>(it->second);
}

std::optional<double> EnterTimeOn(const SceneRobot& robot, int lane) {
  if (robot.legs.empty()) return robot.t_enter;
  for (const SceneLeg& leg : robot.legs)
    if (leg.lane == lane) return leg.t_enter;
  return std::nullopt;
}

RunScene JunctionScene(const RunScene& scene, const std::string& junction) {
  RunScene out;
  out.dir = scene.dir;
  out.scenario = scene.scenario;
  out.policy = scene.policy;
  out.backend = scene.backend;
  out.coordination_period_s = scene.coordination_period_s;
  out.sim_step_s = scene.sim_step_s;
  out.end_time_s = scene.end_time_s;
  out.faults = scene.faults;
  out.focus = junction;
  std::string known;
  for (const SceneJunction& j : scene.junctions) {
    known += (known.empty() ? "" : ", ") + j.id;
    if (j.id == junction) out.junctions.push_back(j);
  }
  if (out.junctions.empty())
    throw InputError(fmt::format("--junction {}: not a junction of the run ({})", junction, known));
  if (scene.lane_of.empty()) {  // one junction: the scene itself, its rows name no junction
    RunScene same = scene;
    same.focus = junction;
    return same;
  }
  std::map<int, int> path_of;  // scene lane -> its path
  for (const auto& [id, lane] : scene.lanes)
    if (lane.junction == junction) path_of[id] = lane.path;
  for (const auto& [id, lane] : scene.lanes) {
    if (lane.junction != junction) continue;
    SceneLane l = lane;
    l.id = lane.path;
    l.conflicts.clear();
    for (const int c : lane.conflicts) l.conflicts.push_back(path_of.at(c));
    out.lanes.emplace(l.id, std::move(l));
    out.lane_of[{junction, lane.path}] = lane.path;
  }
  for (const auto& [id, robot] : scene.robots) {
    if (robot.legs.empty()) {  // one junction: the scene itself
      out.robots.emplace(id, robot);
      continue;
    }
    for (const SceneLeg& leg : robot.legs)
      if (path_of.count(leg.lane)) {
        SceneRobot r = robot;
        r.lane = path_of.at(leg.lane);
        r.t_enter = leg.t_enter;
        r.t_exit = leg.t_exit;
        r.legs.clear();
        out.robots.emplace(id, std::move(r));
      }
  }
  return out;
}

RunScene LoadRunScene(const fs::path& run_dir) {
  std::error_code ec;
  if (!fs::is_directory(run_dir, ec))
    throw InputError(fmt::format("{}: not a run directory (no such directory)", run_dir.string()));
  RunScene scene;
  scene.dir = run_dir;
  const fs::path net_file = run_dir / "network.net.xml";
  RequireFile(net_file);
  const fs::path junctions_file = run_dir / "junctions.json";
  const bool network = fs::exists(junctions_file, ec);
  if (network) {
    ReadNetworkLanes(net_file, junctions_file, scene);
  } else {
    SumoIntersection net;
    try {
      net = LoadSumoIntersection(net_file.string());
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& e) {
      throw InputError(fmt::format("{}: {}", net_file.string(), e.what()));
    }
    scene.junctions.push_back({net.junction_id, net.junction_shape});
    const fs::path geometry_file = run_dir / "geometry.json";
    const Json geometry = ReadJson(geometry_file);
    if (!geometry.contains("lanes") || !geometry.at("lanes").is_array())
      throw InputError(fmt::format("{}: \"lanes\" is missing", geometry_file.string()));
    ReadLanes(
        geometry_file, geometry.at("lanes"), net, net_file, [](int path) { return path; }, scene);
  }
  if (scene.lanes.empty())
    throw InputError(fmt::format("{}: no lanes",
                                 (network ? junctions_file : run_dir / "geometry.json").string()));

  const fs::path summary_file = run_dir / "summary.json";
  const Json summary = ReadJson(summary_file);
  scene.scenario = Field<std::string>(summary_file, summary, "scenario", "");
  scene.policy = Field<std::string>(summary_file, summary, "policy", "");
  scene.backend = Field<std::string>(summary_file, summary, "backend", "");
  // A run SUMO drives (sumo-native) has no coordination instants, and a
  // network's junctions with offsets each have their own: the frame names
  // the next only where every junction shares it.
  if (summary.contains("coordination_period_s") && !summary.contains("coordination_offsets_s"))
    scene.coordination_period_s =
        Number(summary_file, summary, "coordination_period_s", "", 0.0, kMaxTimeS);
  scene.sim_step_s = Number(summary_file, summary, "sim_step_s", "", 0.0, kMaxTimeS, true);
  scene.end_time_s = Number(summary_file, summary, "end_time_s", "", 0.0, kMaxTimeS);

  ReadRobots(run_dir / "robots.csv", scene);
  if (network) ReadLegs(run_dir / "legs.csv", scene);
  ReadFaults(run_dir / "faults.csv", scene);
  return scene;
}

}  // namespace intman
