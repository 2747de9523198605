#include "run_data.hpp"

#include <fmt/format.h>
// libfccp copies file names with strncpy into a fixed buffer; GCC's
// middle-end warns about it even though it is a system header.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wstringop-truncation"
#endif
#include <libfccp/csv.h>
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <system_error>
#include <tuple>

#include "intman_check/checker.hpp"

namespace intman_check::detail {
namespace {

using Json = nlohmann::json;

// Fields are trimmed of blanks (and of a trailing '\r', which the reader
// removes itself); quoted fields are allowed.
template <unsigned N>
using CsvReader = io::CSVReader<N, io::trim_chars<' ', '\t'>, io::double_quote_escape<',', '"'>>;

void RequireFile(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    throw InputError(fmt::format("{}: missing (no such file)", file.string()));
  }
}

// Parses one CSV field; errors name the file, line and column.
class FieldParser {
 public:
  FieldParser(const std::filesystem::path& file, unsigned line) : file_(file), line_(line) {}

  [[noreturn]] void Fail(const char* column, const char* text, const char* what) const {
    throw InputError(fmt::format("{}:{}: column \"{}\": {} (\"{}\")", file_.string(), line_, column,
                                 what, text ? text : ""));
  }

  double Number(const char* column, const char* text) const {
    if (text == nullptr || *text == '\0') Fail(column, text, "empty, a number is required");
    return ParseNumber(column, text);
  }

  std::optional<double> OptionalNumber(const char* column, const char* text) const {
    if (text == nullptr || *text == '\0') return std::nullopt;
    return ParseNumber(column, text);
  }

  std::int64_t Integer(const char* column, const char* text) const {
    if (text == nullptr || *text == '\0') Fail(column, text, "empty, an integer is required");
    const char* begin = text;
    if (*begin == '+') ++begin;
    const char* end = begin + std::char_traits<char>::length(begin);
    std::int64_t value = 0;
    const auto [ptr, ec] = std::from_chars(begin, end, value);
    if (ec != std::errc() || ptr != end) Fail(column, text, "not an integer");
    return value;
  }

  std::string Text(const char* column, const char* text) const {
    if (text == nullptr || *text == '\0') Fail(column, text, "empty");
    return text;
  }

 private:
  double ParseNumber(const char* column, const char* text) const {
    const char* begin = text;
    if (*begin == '+') ++begin;
    const char* end = begin + std::char_traits<char>::length(begin);
    double value = 0.0;
    const auto [ptr, ec] = std::from_chars(begin, end, value);
    if (ec != std::errc() || ptr != end) Fail(column, text, "not a number");
    if (!std::isfinite(value)) Fail(column, text, "not a finite number");
    return value;
  }

  const std::filesystem::path& file_;
  unsigned line_;
};

// libfccp's messages name the file (and line) already, unless the name was
// too long for them.
InputError CsvError(const std::filesystem::path& file, const io::error::base& e) {
  const std::string what = e.what();
  if (what.find(file.string()) != std::string::npos) return InputError(what);
  return InputError(fmt::format("{}: {}", file.string(), what));
}

Json ReadJson(const std::filesystem::path& file) {
  RequireFile(file);
  std::ifstream in(file);
  if (!in) throw InputError(fmt::format("{}: cannot open", file.string()));
  try {
    return Json::parse(in);
  } catch (const Json::exception& e) {
    throw InputError(fmt::format("{}: malformed JSON: {}", file.string(), e.what()));
  }
}

// A lane id in JSON: an integer or a string.
std::string LaneId(const std::filesystem::path& file, const Json& value, const std::string& where) {
  if (value.is_number_integer()) return std::to_string(value.get<std::int64_t>());
  if (value.is_number_float()) {
    const double d = value.get<double>();
    if (std::isfinite(d) && d == std::floor(d) && std::fabs(d) < 1e15) {
      return std::to_string(static_cast<std::int64_t>(d));
    }
  }
  if (value.is_string() && !value.get<std::string>().empty()) return value.get<std::string>();
  throw InputError(fmt::format("{}: {}: a lane id must be an integer or a string, got {}",
                               file.string(), where, value.dump()));
}

double JsonNumber(const std::filesystem::path& file, const Json& object, const char* key,
                  const std::string& where) {
  const auto it = object.find(key);
  if (it == object.end()) {
    throw InputError(fmt::format("{}: {}: missing \"{}\"", file.string(), where, key));
  }
  if (!it->is_number() || !std::isfinite(it->get<double>())) {
    throw InputError(fmt::format("{}: {}: \"{}\" must be a finite number, got {}", file.string(),
                                 where, key, it->dump()));
  }
  return it->get<double>();
}

// summary.json "fault_tolerance": {"enabled": bool, and its margins} (docs/design.md §12).
void ReadFaultTolerance(const std::filesystem::path& file, const Json& json, Summary& summary) {
  const auto it = json.find("fault_tolerance");
  if (it == json.end() || it->is_null()) return;
  if (!it->is_object() || !it->contains("enabled") || !(*it)["enabled"].is_boolean())
    throw InputError(
        fmt::format("{}: \"fault_tolerance\" must be an object with a boolean \"enabled\", got {}",
                    file.string(), it->dump()));
  summary.fault_tolerance_given = true;
  summary.fault_tolerance_enabled = (*it)["enabled"].get<bool>();
  for (auto [key, value] : {std::pair{"off_plan_tolerance_m", &summary.off_plan_tolerance_m},
                            std::pair{"rear_end_margin_m", &summary.rear_end_margin_m},
                            std::pair{"crossing_margin_s", &summary.crossing_margin_s}}) {
    if (!it->contains(key) || (*it)[key].is_null()) continue;
    *value = JsonNumber(file, *it, key, "fault_tolerance");
  }
}

// A closure's region: stretches LANE:FROM:TO separated by blanks (a lane id
// may hold ':', so FROM and TO are the last two fields).
std::vector<Stretch> ParseRegion(const FieldParser& p, const RunData& data, const char* text) {
  std::vector<Stretch> region;
  const std::string all = text ? text : "";
  std::size_t pos = 0;
  while (pos < all.size()) {
    const std::size_t end = std::min(all.find(' ', pos), all.size());
    const std::string item = all.substr(pos, end - pos);
    pos = end + 1;
    if (item.empty()) continue;
    const std::size_t b = item.rfind(':');
    const std::size_t a =
        b == std::string::npos || b == 0 ? std::string::npos : item.rfind(':', b - 1);
    if (a == std::string::npos || a == 0) p.Fail("region", text, "a stretch must be LANE:FROM:TO");
    Stretch s;
    s.lane_name = item.substr(0, a);
    const auto lane = data.lane_index.find(s.lane_name);
    if (lane == data.lane_index.end()) p.Fail("region", text, "names a lane not in geometry.json");
    s.lane = lane->second;
    s.from = p.Number("region", item.substr(a + 1, b - a - 1).c_str());
    s.to = p.Number("region", item.substr(b + 1).c_str());
    if (!(s.from <= s.to)) p.Fail("region", text, "a stretch must have FROM <= TO");
    region.push_back(std::move(s));
  }
  return region;
}

// One row of faults.csv, its fields in ReadFaults' column order.
Fault ParseFault(const FieldParser& p, const RunData& data, char* const* f) {
  Fault fault;
  fault.id = p.Integer("fault", f[0]);
  fault.kind = p.Text("kind", f[1]);
  if (fault.kind != "stall" && fault.kind != "lag" && fault.kind != "closure")
    p.Fail("kind", f[1], "must be stall, lag or closure");
  if (f[2] != nullptr && *f[2] != '\0') fault.robot = p.Integer("robot", f[2]);
  fault.lane = f[3] ? f[3] : "";
  fault.region_text = f[4] ? f[4] : "";
  fault.region = ParseRegion(p, data, f[4]);
  if (fault.kind == "closure" && fault.region.empty())
    p.Fail("region", f[4], "a closure needs its stretches LANE:FROM:TO");
  fault.t_begin = p.OptionalNumber("t_begin", f[5]);
  fault.t_end = p.OptionalNumber("t_end", f[6]);
  fault.t_known = p.OptionalNumber("t_known", f[7]);
  const std::string_view announced = f[8] ? f[8] : "";
  if (announced == "1" || announced == "true") {
    fault.announced = true;
  } else if (!announced.empty() && announced != "0" && announced != "false") {
    p.Fail("announced", f[8], "must be 0 or 1");
  }
  fault.fraction = p.OptionalNumber("fraction", f[9]);
  fault.origin = f[10] ? f[10] : "";
  fault.t_detected = p.OptionalNumber("t_detected", f[11]);
  if (fault.t_begin && fault.t_end && *fault.t_end < *fault.t_begin)
    p.Fail("t_end", f[6], "before t_begin");
  return fault;
}

}  // namespace

int LaneIndex(RunData& data, const std::string& name) {
  if (const auto it = data.lane_index.find(name); it != data.lane_index.end()) return it->second;
  const auto [it, inserted] = data.unknown_lane_index.try_emplace(
      name, -2 - static_cast<int>(data.unknown_lane_index.size()));
  return it->second;
}

namespace {
void ReadGeometryJson(const std::filesystem::path& file, const Json& json, RunData& data);
}  // namespace

void ReadGeometry(const std::filesystem::path& file, RunData& data) {
  ReadGeometryJson(file, ReadJson(file), data);
}

namespace {
void ReadGeometryJson(const std::filesystem::path& file, const Json& json, RunData& data) {
  if (!json.is_object() || !json.contains("lanes") || !json["lanes"].is_array()) {
    throw InputError(fmt::format("{}: expected an object with an array \"lanes\"", file.string()));
  }
  const Json& lanes = json["lanes"];
  if (lanes.empty()) throw InputError(fmt::format("{}: \"lanes\" is empty", file.string()));
  std::vector<std::vector<std::string>> conflict_names;
  for (std::size_t n = 0; n < lanes.size(); ++n) {
    const Json& lj = lanes[n];
    std::string where = fmt::format("lanes[{}]", n);
    if (!lj.is_object())
      throw InputError(fmt::format("{}: {}: not an object", file.string(), where));
    if (!lj.contains("id"))
      throw InputError(fmt::format("{}: {}: missing \"id\"", file.string(), where));
    Lane lane;
    lane.id = LaneId(file, lj["id"], where);
    where = fmt::format("lane {}", lane.id);
    lane.approach = JsonNumber(file, lj, "approach_length", where);
    lane.intersection = JsonNumber(file, lj, "intersection_length", where);
    lane.exit = JsonNumber(file, lj, "exit_length", where);
    if (lj.contains("width")) {
      lane.width = JsonNumber(file, lj, "width", where);
      if (*lane.width <= 0.0) {
        throw InputError(fmt::format("{}: {}: \"width\" must be positive, got {}", file.string(),
                                     where, *lane.width));
      }
    }
    if (lane.approach <= 0.0 || lane.intersection <= 0.0 || lane.exit < 0.0) {
      throw InputError(
          fmt::format("{}: {}: lengths must be positive (approach {}, intersection {}, exit {})",
                      file.string(), where, lane.approach, lane.intersection, lane.exit));
    }
    const auto conflicts = lj.find("conflicts");
    if (conflicts == lj.end() || !conflicts->is_array()) {
      throw InputError(fmt::format("{}: {}: missing array \"conflicts\"", file.string(), where));
    }
    std::vector<std::string> names;
    for (const Json& c : *conflicts) names.push_back(LaneId(file, c, where + " conflicts"));
    conflict_names.push_back(std::move(names));
    if (!data.lane_index.emplace(lane.id, static_cast<int>(data.lanes.size())).second) {
      throw InputError(fmt::format("{}: lane id {} appears twice", file.string(), lane.id));
    }
    data.lanes.push_back(std::move(lane));
  }
  // Conflicts are symmetric: a pair listed on either side counts.
  std::vector<std::set<int>> sets(data.lanes.size());
  for (std::size_t a = 0; a < data.lanes.size(); ++a) {
    for (const std::string& name : conflict_names[a]) {
      const auto it = data.lane_index.find(name);
      if (it == data.lane_index.end()) {
        throw InputError(fmt::format("{}: lane {}: conflicts names unknown lane {}", file.string(),
                                     data.lanes[a].id, name));
      }
      const int b = it->second;
      if (b == static_cast<int>(a)) continue;
      sets[a].insert(b);
      sets[static_cast<std::size_t>(b)].insert(static_cast<int>(a));
    }
  }
  for (std::size_t a = 0; a < data.lanes.size(); ++a) {
    data.lanes[a].conflicts.assign(sets[a].begin(), sets[a].end());
  }
}
}  // namespace

NetworkData ReadJunctions(const std::filesystem::path& file) {
  const Json json = ReadJson(file);
  if (!json.is_object() || !json.contains("junctions") || !json["junctions"].is_array() ||
      !json.contains("links") || !json["links"].is_array())
    throw InputError(fmt::format("{}: expected an object with arrays \"junctions\" and \"links\"",
                                 file.string()));
  NetworkData out;
  std::unordered_map<std::string, int> index;
  for (const Json& j : json["junctions"]) {
    if (!j.is_object() || !j.contains("id") || !j["id"].is_string())
      throw InputError(fmt::format("{}: a junction without a string \"id\"", file.string()));
    const std::string id = j["id"].get<std::string>();
    if (!index.emplace(id, static_cast<int>(out.ids.size())).second)
      throw InputError(fmt::format("{}: junction {} appears twice", file.string(), id));
    out.ids.push_back(id);
    RunData lanes;
    ReadGeometryJson(fmt::format("{} (junction {})", file.string(), id), j, lanes);
    out.junctions.push_back(std::move(lanes));
  }
  for (std::size_t n = 0; n < json["links"].size(); ++n) {
    const Json& l = json["links"][n];
    const std::string where = fmt::format("links[{}]", n);
    auto junction = [&](const char* key) {
      const auto it = l.is_object() ? l.find(key) : l.end();
      if (it == l.end() || !it->is_string() || !index.count(it->get<std::string>()))
        throw InputError(fmt::format("{}: {}: \"{}\" must name a junction of the file",
                                     file.string(), where, key));
      return index.at(it->get<std::string>());
    };
    Link link;
    link.from = junction("from_junction");
    link.to = junction("to_junction");
    link.from_lane = LaneId(file, l.value("from_lane", Json()), where);
    link.to_lane = LaneId(file, l.value("to_lane", Json()), where);
    link.offset = JsonNumber(file, l, "offset", where);
    link.split = JsonNumber(file, l, "split", where);
    for (const auto& [j, lane] :
         {std::pair{link.from, link.from_lane}, std::pair{link.to, link.to_lane}})
      if (!out.junctions[static_cast<std::size_t>(j)].lane_index.count(lane))
        throw InputError(fmt::format("{}: {}: junction {} has no lane {}", file.string(), where,
                                     out.ids[static_cast<std::size_t>(j)], lane));
    out.links.push_back(std::move(link));
  }
  return out;
}

std::vector<Leg> ReadLegs(const std::filesystem::path& file) {
  RequireFile(file);
  std::vector<Leg> legs;
  try {
    CsvReader<7> in(file.string());
    in.read_header(io::ignore_extra_column, "robot", "junction", "lane", "t_arrival", "t_enter",
                   "t_exit", "t_coord");
    char* f[7] = {};
    while (in.read_row(f[0], f[1], f[2], f[3], f[4], f[5], f[6])) {
      const FieldParser p(file, in.get_file_line());
      Leg leg;
      leg.line = in.get_file_line();
      leg.robot = p.Integer("robot", f[0]);
      leg.junction = p.Text("junction", f[1]);
      leg.lane = p.Text("lane", f[2]);
      leg.t_arrival = p.Number("t_arrival", f[3]);
      leg.t_enter = p.OptionalNumber("t_enter", f[4]);
      leg.t_exit = p.OptionalNumber("t_exit", f[5]);
      leg.t_coord = p.OptionalNumber("t_coord", f[6]);
      legs.push_back(std::move(leg));
    }
  } catch (const io::error::base& e) {
    throw CsvError(file, e);
  }
  return legs;
}

void ReadSummary(const std::filesystem::path& file, RunData& data) {
  const Json json = ReadJson(file);
  if (!json.is_object()) throw InputError(fmt::format("{}: expected a JSON object", file.string()));
  auto optional = [&](const char* key) -> std::optional<double> {
    const auto it = json.find(key);
    if (it == json.end() || it->is_null()) return std::nullopt;
    if (!it->is_number() || !std::isfinite(it->get<double>())) {
      throw InputError(fmt::format("{}: \"{}\" must be a finite number, got {}", file.string(), key,
                                   it->dump()));
    }
    return it->get<double>();
  };
  data.summary.umin = optional("umin");
  data.summary.umax = optional("umax");
  // A run without them at the top (the lab's) has the scenario's bounds in
  // the effective scenario it records.
  const auto robots = json.find("scenario_config");
  if (robots != json.end() && robots->is_object() && robots->contains("robots") &&
      (*robots)["robots"].is_object()) {
    const Json& r = (*robots)["robots"];
    for (auto [key, value, from] :
         {std::tuple{"umin_mps2", &data.summary.umin, &data.summary.umin_from},
          std::tuple{"umax_mps2", &data.summary.umax, &data.summary.umax_from}}) {
      if (*value || !r.contains(key)) continue;
      if (!r[key].is_number() || !std::isfinite(r[key].get<double>())) {
        throw InputError(
            fmt::format("{}: \"scenario_config.robots.{}\" must be a finite number, "
                        "got {}",
                        file.string(), key, r[key].dump()));
      }
      *value = r[key].get<double>();
      *from = fmt::format("scenario_config.robots.{}", key);
    }
  }
  data.summary.plan_step = optional("plan_step_s");
  data.summary.sim_step = optional("sim_step_s");
  data.summary.end_time = optional("end_time_s");
  auto count = [&](const char* key) -> std::optional<std::int64_t> {
    const auto it = json.find(key);
    if (it == json.end() || it->is_null()) return std::nullopt;
    if (!it->is_number_integer() || it->get<std::int64_t>() < 0) {
      throw InputError(fmt::format("{}: \"{}\" must be an integer >= 0, got {}", file.string(), key,
                                   it->dump()));
    }
    return it->get<std::int64_t>();
  };
  data.summary.robots_admitted = count("robots_admitted");
  data.summary.robots_exited = count("robots_exited");
  data.summary.robot_steps = count("robot_steps");
  if (const auto it = json.find("backend"); it != json.end() && !it->is_null()) {
    if (!it->is_string())
      throw InputError(
          fmt::format("{}: \"backend\" must be a string, got {}", file.string(), it->dump()));
    data.summary.backend = it->get<std::string>();
  }
  ReadFaultTolerance(file, json, data.summary);
  if (data.summary.end_time && *data.summary.end_time < 0.0) {
    throw InputError(fmt::format("{}: \"end_time_s\" must be >= 0, got {}", file.string(),
                                 *data.summary.end_time));
  }
  if (data.summary.umin && *data.summary.umin >= 0.0) {
    throw InputError(
        fmt::format("{}: \"umin\" must be negative, got {}", file.string(), *data.summary.umin));
  }
  if (data.summary.umax && *data.summary.umax <= 0.0) {
    throw InputError(
        fmt::format("{}: \"umax\" must be positive, got {}", file.string(), *data.summary.umax));
  }
  for (const auto& [key, value] : {std::pair{"plan_step_s", data.summary.plan_step},
                                   std::pair{"sim_step_s", data.summary.sim_step}}) {
    if (value && *value <= 0.0) {
      throw InputError(
          fmt::format("{}: \"{}\" must be positive, got {}", file.string(), key, *value));
    }
  }
}

void ReadRobots(const std::filesystem::path& file, RunData& data) {
  RequireFile(file);
  try {
    // `width` (the body width the world simulates) is an optional extra column.
    CsvReader<13> in(file.string());
    in.read_header(io::ignore_extra_column | io::ignore_missing_column, "robot", "lane", "priority",
                   "vmax", "length", "t_tentative", "t_arrival", "v_arrival", "t_coord", "t_enter",
                   "t_exit", "provisional_phases", "width");
    for (const char* required :
         {"robot", "lane", "priority", "vmax", "length", "t_tentative", "t_arrival", "v_arrival",
          "t_coord", "t_enter", "t_exit", "provisional_phases"})
      if (!in.has_column(required))
        throw InputError(fmt::format("{}: missing column \"{}\"", file.string(), required));
    const bool has_width = in.has_column("width");
    char* f[13] = {};
    while (in.read_row(f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8], f[9], f[10], f[11],
                       f[12])) {
      const FieldParser p(file, in.get_file_line());
      Robot r;
      r.line = in.get_file_line();
      r.id = p.Integer("robot", f[0]);
      r.lane_name = p.Text("lane", f[1]);
      r.priority = p.Number("priority", f[2]);
      r.vmax = p.Number("vmax", f[3]);
      r.length = p.Number("length", f[4]);
      r.t_tentative = p.Number("t_tentative", f[5]);
      r.t_arrival = p.Number("t_arrival", f[6]);
      r.v_arrival = p.Number("v_arrival", f[7]);
      r.t_coord = p.OptionalNumber("t_coord", f[8]);
      r.t_enter = p.OptionalNumber("t_enter", f[9]);
      r.t_exit = p.OptionalNumber("t_exit", f[10]);
      (void)p.Integer("provisional_phases", f[11]);
      if (has_width && f[12] != nullptr && *f[12] != '\0') {
        r.width = p.Number("width", f[12]);
        if (!(*r.width > 0.0)) p.Fail("width", f[12], "must be positive");
      }
      if (r.vmax <= 0.0) p.Fail("vmax", f[3], "must be positive");
      if (r.length <= 0.0) p.Fail("length", f[4], "must be positive");
      r.lane = LaneIndex(data, r.lane_name);
      if (!data.robot_index.emplace(r.id, static_cast<int>(data.robots.size())).second) {
        throw InputError(fmt::format("{}:{}: robot {} appears twice", file.string(), r.line, r.id));
      }
      data.robots.push_back(std::move(r));
    }
  } catch (const io::error::base& e) {
    throw CsvError(file, e);
  }
}

void ReadWorldPoses(const std::filesystem::path& file, RunData& data) {
  RequireFile(file);
  try {
    CsvReader<7> in(file.string());
    in.read_header(io::ignore_extra_column, "t", "robot", "pos_x", "pos_y", "angle", "length",
                   "width");
    char* f[7] = {};
    double last_t = -std::numeric_limits<double>::infinity();
    while (in.read_row(f[0], f[1], f[2], f[3], f[4], f[5], f[6])) {
      const FieldParser p(file, in.get_file_line());
      WorldPose w;
      w.line = in.get_file_line();
      w.t = p.Number("t", f[0]);
      w.body = p.Integer("robot", f[1]);
      w.pos_x = p.Number("pos_x", f[2]);
      w.pos_y = p.Number("pos_y", f[3]);
      w.angle = p.Number("angle", f[4]);
      w.length = p.Number("length", f[5]);
      w.width = p.Number("width", f[6]);
      if (!(w.length > 0.0)) p.Fail("length", f[5], "must be positive");
      if (!(w.width > 0.0)) p.Fail("width", f[6], "must be positive");
      if (w.t < last_t) p.Fail("t", f[0], "earlier than the row before (rows go by time)");
      last_t = w.t;
      data.world_poses.push_back(w);
    }
    data.has_world_poses = true;
  } catch (const io::error::base& e) {
    throw CsvError(file, e);
  }
}

void ReadFaults(const std::filesystem::path& file, RunData& data) {
  RequireFile(file);
  try {
    constexpr unsigned kColumns = 12;
    static const char* const kNames[kColumns] = {"fault",     "kind",     "robot",  "lane",
                                                 "region",    "t_begin",  "t_end",  "t_known",
                                                 "announced", "fraction", "origin", "t_detected"};
    CsvReader<kColumns> in(file.string());
    in.read_header(io::ignore_extra_column | io::ignore_missing_column, kNames[0], kNames[1],
                   kNames[2], kNames[3], kNames[4], kNames[5], kNames[6], kNames[7], kNames[8],
                   kNames[9], kNames[10], kNames[11]);
    for (unsigned c = 0; c < 8; ++c)
      if (!in.has_column(kNames[c]))
        throw InputError(fmt::format("{}: missing column \"{}\"", file.string(), kNames[c]));
    char* f[kColumns] = {};
    while (true) {
      std::fill(std::begin(f), std::end(f), nullptr);
      if (!in.read_row(f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8], f[9], f[10], f[11]))
        break;
      const FieldParser p(file, in.get_file_line());
      Fault fault = ParseFault(p, data, f);
      fault.line = in.get_file_line();
      data.faults.push_back(std::move(fault));
    }
    data.has_faults = true;
  } catch (const io::error::base& e) {
    throw CsvError(file, e);
  }
}

namespace {

// Lane and robot indices of trajectory rows. Rows usually repeat the lane of
// the previous row; the last lookup is cached to keep a million rows fast.
class RowIndexer {
 public:
  explicit RowIndexer(RunData& data) : data_(data) {}
  int Lane(std::string_view name) {
    if (name != last_name_) {
      last_name_ = name;
      last_lane_ = LaneIndex(data_, last_name_);
    }
    return last_lane_;
  }
  int Robot(std::int64_t id) const {
    const auto it = data_.robot_index.find(id);
    return it == data_.robot_index.end() ? -1 : it->second;
  }

 private:
  RunData& data_;
  std::string last_name_;
  int last_lane_ = -1;
};

}  // namespace

void ReadTrajectories(const std::filesystem::path& file, RunData& data) {
  RequireFile(file);
  try {
    // The first 7 columns are required (docs/design.md §10.2); x_plan and the pose
    // columns are optional extras of the sumo and lab backends.
    // On a network, `junction` names the junction whose region the row is in.
    constexpr unsigned kColumns = 12;
    static const char* const kNames[kColumns] = {"t",     "robot", "lane",  "x",
                                                 "v",     "u",     "phase", "x_plan",
                                                 "pos_x", "pos_y", "angle", "junction"};
    CsvReader<kColumns> in(file.string());
    in.read_header(io::ignore_extra_column | io::ignore_missing_column, kNames[0], kNames[1],
                   kNames[2], kNames[3], kNames[4], kNames[5], kNames[6], kNames[7], kNames[8],
                   kNames[9], kNames[10], kNames[11]);
    const bool network = !data.junction_index.empty();
    if (network != in.has_column("junction"))
      throw InputError(file.string() + (network ? ": a network's rows need the column \"junction\""
                                                : ": a column \"junction\" but no junctions.json"));
    for (unsigned c = 0; c < 7; ++c) {
      if (!in.has_column(kNames[c])) {
        throw InputError(
            fmt::format("{}: missing column \"{}\" in the header", file.string(), kNames[c]));
      }
    }
    data.has_x_plan = in.has_column("x_plan");
    const int pose_columns = static_cast<int>(in.has_column("pos_x")) +
                             static_cast<int>(in.has_column("pos_y")) +
                             static_cast<int>(in.has_column("angle"));
    if (pose_columns != 0 && pose_columns != 3) {
      throw InputError(fmt::format(
          "{}: the pose columns pos_x, pos_y, angle go together; the header has only {} of them",
          file.string(), pose_columns));
    }
    data.has_pose = pose_columns == 3;
    char* f[kColumns] = {};
    RowIndexer index(data);
    while (true) {
      std::fill(std::begin(f), std::end(f), nullptr);  // a missing column leaves its field alone
      if (!in.read_row(f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8], f[9], f[10], f[11]))
        break;
      const FieldParser p(file, in.get_file_line());
      Row row;
      row.t = p.Number("t", f[0]);
      row.robot_id = p.Integer("robot", f[1]);
      const char* lane = f[2];
      if (lane == nullptr || *lane == '\0') p.Fail("lane", lane, "empty");
      row.lane = index.Lane(lane);
      row.x = p.Number("x", f[3]);
      row.v = p.Number("v", f[4]);
      row.u = p.Number("u", f[5]);
      const std::string_view phase = f[6] ? f[6] : "";
      if (phase == "coordinated") {
        row.coordinated = true;
      } else if (phase != "provisional") {
        p.Fail("phase", f[6], "must be \"provisional\" or \"coordinated\"");
      }
      // An empty field: the world had no value there (e.g. no plan yet).
      if (const auto x_plan = p.OptionalNumber("x_plan", f[7])) row.x_plan = *x_plan;
      const auto pos_x = p.OptionalNumber("pos_x", f[8]);
      const auto pos_y = p.OptionalNumber("pos_y", f[9]);
      const auto angle = p.OptionalNumber("angle", f[10]);
      if (pos_x && pos_y && angle) {
        row.pos_x = *pos_x;
        row.pos_y = *pos_y;
        row.angle = *angle;
      } else if (pos_x || pos_y || angle) {
        p.Fail(!pos_x   ? "pos_x"
               : !pos_y ? "pos_y"
                        : "angle",
               "", "empty while other pose columns of the row are set; a pose needs all three");
      }
      row.robot = index.Robot(row.robot_id);
      if (network) {
        const auto j = data.junction_index.find(p.Text("junction", f[11]));
        if (j == data.junction_index.end())
          p.Fail("junction", f[11], "not a junction of junctions.json");
        row.junction = j->second;
      }
      data.rows.push_back(row);
    }
  } catch (const io::error::base& e) {
    throw CsvError(file, e);
  }
}

void TakeTrajectories(const TrajectoryRows& trajectories, RunData& data) {
  data.has_x_plan = trajectories.has_x_plan;
  data.has_pose = trajectories.has_pose;
  data.rows.reserve(trajectories.rows.size());
  RowIndexer index(data);
  const std::filesystem::path name = "trajectories.csv (in memory)";
  const bool network = !data.junction_index.empty();
  unsigned line = 1;  // as in the file: the header is line 1
  for (const TrajectoryRow& in : trajectories.rows) {
    ++line;
    auto fail = [&](const char* column, double value, const char* what) {
      throw InputError(fmt::format("{}:{}: column \"{}\": {} (\"{}\")", name.string(), line, column,
                                   what, value));
    };
    auto finite = [&](const char* column, double value) {
      if (!std::isfinite(value)) fail(column, value, "not a finite number");
      return value;
    };
    auto optional = [&](const char* column, double value, bool has_column) {
      if (!has_column) return std::numeric_limits<double>::quiet_NaN();
      if (std::isinf(value)) fail(column, value, "not a finite number");
      return value;
    };
    Row row;
    row.t = finite("t", in.t);
    row.robot_id = in.robot;
    if (in.lane.empty()) {
      throw InputError(fmt::format("{}:{}: column \"lane\": empty (\"\")", name.string(), line));
    }
    row.lane = index.Lane(in.lane);
    row.x = finite("x", in.x);
    row.v = finite("v", in.v);
    row.u = finite("u", in.u);
    row.coordinated = in.coordinated;
    row.x_plan = optional("x_plan", in.x_plan, trajectories.has_x_plan);
    row.pos_x = optional("pos_x", in.pos_x, trajectories.has_pose);
    row.pos_y = optional("pos_y", in.pos_y, trajectories.has_pose);
    row.angle = optional("angle", in.angle, trajectories.has_pose);
    const int poses = static_cast<int>(!std::isnan(row.pos_x)) +
                      static_cast<int>(!std::isnan(row.pos_y)) +
                      static_cast<int>(!std::isnan(row.angle));
    if (poses != 0 && poses != 3) {
      throw InputError(fmt::format(
          "{}:{}: a pose needs all three of pos_x, pos_y, angle; the row has {} of them",
          name.string(), line, poses));
    }
    row.robot = index.Robot(row.robot_id);
    if (network) {
      const auto j = data.junction_index.find(in.junction);
      if (j == data.junction_index.end())
        throw InputError(
            fmt::format("{}:{}: column \"junction\": not a junction of "
                        "junctions.json (\"{}\")",
                        name.string(), line, in.junction));
      row.junction = j->second;
    } else if (!in.junction.empty()) {
      throw InputError(
          fmt::format("{}:{}: column \"junction\" but no junctions.json", name.string(), line));
    }
    data.rows.push_back(row);
  }
}

}  // namespace intman_check::detail
