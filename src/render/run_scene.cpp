#include "render/run_scene.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <system_error>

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
      if (!scene.lanes.count(r.lane))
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

}  // namespace

RunScene LoadRunScene(const fs::path& run_dir) {
  std::error_code ec;
  if (!fs::is_directory(run_dir, ec))
    throw InputError(fmt::format("{}: not a run directory (no such directory)", run_dir.string()));
  RunScene scene;
  scene.dir = run_dir;
  const fs::path net_file = run_dir / "network.net.xml";
  RequireFile(net_file);
  try {
    scene.net = LoadSumoIntersection(net_file.string());
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(fmt::format("{}: {}", net_file.string(), e.what()));
  }

  const fs::path geometry_file = run_dir / "geometry.json";
  const Json geometry = ReadJson(geometry_file);
  if (!geometry.contains("lanes") || !geometry.at("lanes").is_array())
    throw InputError(fmt::format("{}: \"lanes\" is missing", geometry_file.string()));
  for (const Json& l : geometry.at("lanes")) {
    if (!l.is_object() || !l.contains("id"))
      throw InputError(fmt::format("{}: lane: \"id\" is missing", geometry_file.string()));
    const int id = Id(geometry_file, l.at("id"), "lane: ");
    const std::string where = fmt::format("lane {}: ", id);
    const SumoLanePath* path = nullptr;
    for (const SumoLanePath& p : scene.net.paths)
      if (p.id == id) path = &p;
    if (path == nullptr)
      throw InputError(
          fmt::format("{}: lane {} is not in {}", geometry_file.string(), id, net_file.string()));
    SceneLane lane{id, LanePathShape(*path), 0.0, 0.0, 0.0, 0.0, 0.0, {}};
    const fs::path& g = geometry_file;
    lane.zone_entry_offset_m = Number(g, l, "zone_entry_offset", where, -kMaxLengthM, kMaxLengthM);
    lane.approach_length_m = Number(g, l, "approach_length", where, 0.0, kMaxLengthM, true);
    lane.intersection_length_m = Number(g, l, "intersection_length", where, 0.0, kMaxLengthM, true);
    lane.exit_length_m = Number(g, l, "exit_length", where, 0.0, kMaxLengthM);
    lane.width_m = Number(g, l, "width", where, 0.0, kMaxRobotSizeM, true);
    const Json conflicts = Field<Json>(g, l, "conflicts", where);
    if (!conflicts.is_array())
      throw InputError(fmt::format("{}: {}\"conflicts\" has the wrong type", g.string(), where));
    for (const Json& c : conflicts) lane.conflicts.push_back(Id(g, c, where + "conflicts: "));
    if (!scene.lanes.emplace(id, std::move(lane)).second)
      throw InputError(fmt::format("{}: lane {} appears twice", g.string(), id));
  }
  if (scene.lanes.empty()) throw InputError(fmt::format("{}: no lanes", geometry_file.string()));

  const fs::path summary_file = run_dir / "summary.json";
  const Json summary = ReadJson(summary_file);
  scene.scenario = Field<std::string>(summary_file, summary, "scenario", "");
  scene.policy = Field<std::string>(summary_file, summary, "policy", "");
  scene.backend = Field<std::string>(summary_file, summary, "backend", "");
  scene.coordination_period_s =
      Number(summary_file, summary, "coordination_period_s", "", 0.0, kMaxTimeS);
  scene.sim_step_s = Number(summary_file, summary, "sim_step_s", "", 0.0, kMaxTimeS, true);
  scene.end_time_s = Number(summary_file, summary, "end_time_s", "", 0.0, kMaxTimeS);

  ReadRobots(run_dir / "robots.csv", scene);
  ReadFaults(run_dir / "faults.csv", scene);
  return scene;
}

}  // namespace intman
