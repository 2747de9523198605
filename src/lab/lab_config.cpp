#include "lab/lab_config.hpp"

#include <arpa/inet.h>
#include <fmt/format.h>

#include <toml++/toml.h>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <initializer_list>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string_view>

#include "util/input_error.hpp"

namespace intman::lab {
namespace {

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const toml::node* at, const std::string& message) const {
    if (at && at->source().begin.line > 0)
      ThrowInputError(fmt::format("{}:{}", file_, at->source().begin.line), message);
    ThrowInputError(file_, message);
  }

  void Keys(const toml::table& t, const std::string& prefix,
            std::initializer_list<std::string_view> known) const {
    for (auto&& [key, node] : t)
      if (std::find(known.begin(), known.end(), key.str()) == known.end())
        Fail(&node, fmt::format("unknown key '{}{}' (known keys: {})", prefix, key.str(),
                                fmt::join(known, ", ")));
  }

  // A number in [lo, hi] (either may be infinite), or the default when absent.
  void Number(const toml::table& t, const std::string& prefix, std::string_view key, double& out,
              double lo, double hi, bool lo_open = false) const {
    const toml::node* n = t.get(key);
    if (!n) return;
    const std::string field = prefix + std::string(key);
    double v = 0.0;
    if (n->is_integer())
      v = static_cast<double>(n->as_integer()->get());
    else if (n->is_floating_point())
      v = n->as_floating_point()->get();
    else
      Fail(n, fmt::format("{}: expected a number", field));
    if (!std::isfinite(v) || v < lo || v > hi || (lo_open && v == lo))
      Fail(n,
           fmt::format("{}: {} is out of range {}{}, {}]", field, v, lo_open ? "(" : "[", lo, hi));
    out = v;
  }
  void Integer(const toml::table& t, const std::string& prefix, std::string_view key, int& out,
               int lo, int hi) const {
    const toml::node* n = t.get(key);
    if (!n) return;
    const std::string field = prefix + std::string(key);
    if (!n->is_integer()) Fail(n, fmt::format("{}: expected an integer", field));
    const int64_t v = n->as_integer()->get();
    if (v < lo || v > hi) Fail(n, fmt::format("{}: {} is out of range [{}, {}]", field, v, lo, hi));
    out = static_cast<int>(v);
  }
  void String(const toml::table& t, const std::string& prefix, std::string_view key,
              std::string& out) const {
    const toml::node* n = t.get(key);
    if (!n) return;
    if (!n->is_string()) Fail(n, fmt::format("{}{}: expected a string", prefix, key));
    out = n->as_string()->get();
  }
  void Bool(const toml::table& t, const std::string& prefix, std::string_view key,
            bool& out) const {
    const toml::node* n = t.get(key);
    if (!n) return;
    if (!n->is_boolean()) Fail(n, fmt::format("{}{}: expected a boolean", prefix, key));
    out = n->as_boolean()->get();
  }
  const toml::table* Table(const toml::table& t, std::string_view key) const {
    const toml::node* n = t.get(key);
    if (!n) return nullptr;
    if (!n->is_table()) Fail(n, fmt::format("{}: expected a table", key));
    return n->as_table();
  }

 private:
  std::string file_;
};

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMaxOffset_m = 1000.0;    // Motive's origin from the network's, each axis
constexpr double kFirmwareVmax_mps = 0.4;  // intman_robot::CoreConfig::vmax_mps, the emulator's

// Paper §VI: a robot's provisional plan (Δ_p + δ before its entry) and the
// k-th coordinated phase (N_p Δ_c + δ before kT_c) are computed within one
// coordination period, between the phases; a longer lead never lets a robot in.
void CheckLeads(const Reader& r, const toml::table& doc, const LabConfig& c) {
  // The first of these keys that the file gives, for the line.
  const auto node = [&](std::initializer_list<std::string_view> paths) -> const toml::node* {
    for (std::string_view path : paths)
      if (const toml::node* n = doc.at_path(path).node()) return n;
    return nullptr;
  };
  const double provisional = c.provisional_s + c.link_delay_s;
  if (!(provisional < c.coordination_period_s))
    r.Fail(node({"precompute.provisional_s", "precompute.link_delay_s", "coordination_period_s"}),
           fmt::format("precompute.provisional_s + precompute.link_delay_s = {} s must be shorter "
                       "than coordination_period_s = {} s",
                       provisional, c.coordination_period_s));
  const double coordinated = c.max_provisional_robots * c.coordinated_per_robot_s + c.link_delay_s;
  if (!(coordinated < c.coordination_period_s))
    r.Fail(node({"precompute.coordinated_per_robot_s", "precompute.max_provisional_robots",
                 "precompute.link_delay_s", "coordination_period_s"}),
           fmt::format("precompute.max_provisional_robots x precompute.coordinated_per_robot_s + "
                       "precompute.link_delay_s = {} s must be shorter than coordination_period_s "
                       "= {} s",
                       coordinated, c.coordination_period_s));
}

}  // namespace

bool IsIpv4Address(const std::string& text) {
  in_addr a{};
  return inet_pton(AF_INET, text.c_str(), &a) == 1;
}

std::optional<Ipv4Endpoint> ParseIpv4Endpoint(const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos) return std::nullopt;
  Ipv4Endpoint e{text.substr(0, colon), 0};
  const char* first = text.data() + colon + 1;
  const char* last = text.data() + text.size();
  const auto [end, ec] = std::from_chars(first, last, e.port);
  if (ec != std::errc() || end != last || first == last || e.port < 1 || e.port > 65535 ||
      !IsIpv4Address(e.host))
    return std::nullopt;
  return e;
}

std::string RobotSource(const LabConfig& config, const LabRobotConfig& robot) {
  return robot.source_line > 0 ? fmt::format("{}:{}", config.source_path, robot.source_line)
                               : config.source_path;
}

namespace {

// The file parsed; its syntax errors as InputError at their line.
toml::table ParseLabToml(const std::string& path) {
  try {
    return toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    if (e.source().begin.line > 0)
      ThrowInputError(fmt::format("{}:{}", path, e.source().begin.line),
                      std::string(e.description()));
    ThrowInputError(path, std::string(e.description()));
  }
}

// The configuration as it was given, in one line of JSON (for the session's
// header).
std::string SettingsJson(const toml::table& doc) {
  std::ostringstream settings;
  settings << toml::json_formatter{doc};
  return nlohmann::json::parse(settings.str()).dump();
}

// The top-level keys: the model's bounds and the coordination's periods.
void ReadTopLevel(const Reader& r, const toml::table& doc, LabConfig& c) {
  r.Keys(doc, "",
         {"tracking_error_bound_m", "vmax_mps", "coordination_period_s", "horizon_s", "precompute",
          "ring", "safety", "mocap", "robot", "emulator"});
  r.Number(doc, "", "tracking_error_bound_m", c.tracking_error_bound_m, 0.0, 1.0);
  r.Number(doc, "", "vmax_mps", c.vmax_mps, 0.0, 10.0, true);
  r.Number(doc, "", "coordination_period_s", c.coordination_period_s, 0.0, 3600.0, true);
  r.Number(doc, "", "horizon_s", c.horizon_s, 0.0, 3600.0, true);
}

// [precompute]: the leads the plans are computed with (CheckLeads).
void ReadPrecompute(const Reader& r, const toml::table& doc, LabConfig& c) {
  const toml::table* t = r.Table(doc, "precompute");
  if (!t) return;
  r.Keys(*t, "precompute.",
         {"provisional_s", "coordinated_per_robot_s", "max_provisional_robots", "link_delay_s"});
  r.Number(*t, "precompute.", "provisional_s", c.provisional_s, 0.0, 10.0);
  r.Number(*t, "precompute.", "coordinated_per_robot_s", c.coordinated_per_robot_s, 0.0, 10.0);
  r.Integer(*t, "precompute.", "max_provisional_robots", c.max_provisional_robots, 1, 255);
  r.Number(*t, "precompute.", "link_delay_s", c.link_delay_s, 0.0, 10.0);
}

// [ring]: how the robots come back round to their next lane.
void ReadRing(const Reader& r, const toml::table& doc, LabConfig& c) {
  const toml::table* t = r.Table(doc, "ring");
  if (!t) return;
  r.Keys(*t, "ring.",
         {"spur_m", "speed_mps", "brake_mps2", "gap_m", "entry_queue", "crossings_per_robot"});
  r.Integer(*t, "ring.", "crossings_per_robot", c.crossings_per_robot, 0, 1 << 30);
  r.Number(*t, "ring.", "spur_m", c.ring_spur_m, 0.0, 100.0, true);
  r.Number(*t, "ring.", "speed_mps", c.ring_speed_mps, 0.0, 10.0, true);
  r.Number(*t, "ring.", "brake_mps2", c.ring_brake_mps2, 0.0, 100.0, true);
  r.Number(*t, "ring.", "gap_m", c.ring_gap_m, 0.0, 10.0);
  r.Integer(*t, "ring.", "entry_queue", c.entry_queue, 1, 255);
}

// [safety]: when a robot is held for a silent link or a stale mocap.
void ReadSafety(const Reader& r, const toml::table& doc, LabConfig& c) {
  const toml::table* t = r.Table(doc, "safety");
  if (!t) return;
  r.Keys(*t, "safety.", {"link_timeout_s", "mocap_stale_s", "setpoint_horizon_s", "estop_file"});
  // Shorter than two of the robots' state periods, every robot would be
  // held for a silent link between two reports.
  r.Number(*t, "safety.", "link_timeout_s", c.link_timeout_s, 2 * kStatePeriod_s, 60.0);
  r.Number(*t, "safety.", "mocap_stale_s", c.mocap_stale_s, 0.0, 60.0, true);
  // Its 8 samples at least 7 ms apart on the link's millisecond clock, and
  // at least one step of the robots' state period ahead.
  r.Number(*t, "safety.", "setpoint_horizon_s", c.setpoint_horizon_s, kStatePeriod_s, 10.0);
  r.String(*t, "safety.", "estop_file", c.estop_file);
}

// mocap.offset_m = [x, y]: Motive's origin in the network's frame [m].
void ReadMocapOffset(const Reader& r, const toml::table& t, LabConfig& c) {
  const toml::node* n = t.get("offset_m");
  if (!n) return;
  const toml::array* a = n->as_array();
  if (!a || a->size() != 2 || !(*a)[0].is_number() || !(*a)[1].is_number())
    r.Fail(n, "mocap.offset_m: expected [x, y] in metres");
  c.mocap.offset_x_m = (*a)[0].value<double>().value_or(0.0);
  c.mocap.offset_y_m = (*a)[1].value<double>().value_or(0.0);
  for (const double v : {c.mocap.offset_x_m, c.mocap.offset_y_m})
    if (!(std::abs(v) <= kMaxOffset_m))
      r.Fail(n, fmt::format("mocap.offset_m: {} is out of range [{}, {}] m", v, -kMaxOffset_m,
                            kMaxOffset_m));
}

// [mocap]: the NatNet server and how its frame maps onto the network's.
void ReadMocap(const Reader& r, const toml::table& doc, LabConfig& c) {
  const toml::table* t = r.Table(doc, "mocap");
  if (!t) return;
  r.Keys(*t, "mocap.",
         {"server", "command_port", "multicast", "z_up", "yaw_deg", "offset_m", "body_to_front_m"});
  r.String(*t, "mocap.", "server", c.mocap.server);
  if (!IsIpv4Address(c.mocap.server))
    r.Fail(t->get("server"),
           fmt::format("mocap.server: expected an IPv4 address, got '{}'", c.mocap.server));
  r.Integer(*t, "mocap.", "command_port", c.mocap.command_port, 1, 65535);
  r.Bool(*t, "mocap.", "multicast", c.mocap.multicast);
  r.Bool(*t, "mocap.", "z_up", c.mocap.z_up);
  r.Number(*t, "mocap.", "yaw_deg", c.mocap.yaw_deg, -360.0, 360.0);
  r.Number(*t, "mocap.", "body_to_front_m", c.mocap.body_to_front_m, -1.0, 1.0);
  ReadMocapOffset(r, *t, c);
}

// The robots enter the ring no faster than they may cross.
void CheckRingSpeed(const Reader& r, const toml::table& doc, const LabConfig& c) {
  if (c.ring_speed_mps > c.vmax_mps)
    r.Fail(doc.at_path("ring.speed_mps").node() ? doc.at_path("ring.speed_mps").node()
                                                : doc.get("vmax_mps"),
           fmt::format("ring.speed_mps: {} m/s is faster than vmax_mps = {} m/s (the robots would "
                       "enter faster than they may cross)",
                       c.ring_speed_mps, c.vmax_mps));
}

// What the robots read so far have taken: ids, rigid bodies, addresses.
struct TakenByRobots {
  std::set<int> ids, bodies;
  std::map<std::string, int> addresses;  // robot by address
};

// One [[robot]] table, the `index`-th.
LabRobotConfig ReadRobot(const Reader& r, const toml::node& n, size_t index, TakenByRobots& taken) {
  const toml::table& t = *n.as_table();
  const std::string prefix = fmt::format("robot[{}].", index);
  r.Keys(t, prefix, {"id", "rigid_body", "address", "next_lane", "before_entry_m"});
  LabRobotConfig rc;
  for (const char* key : {"id", "next_lane", "before_entry_m"})
    if (!t.get(key)) r.Fail(&n, fmt::format("{}{}: missing", prefix, key));
  r.Integer(t, prefix, "id", rc.id, 1, 255);
  rc.rigid_body = rc.id;
  r.Integer(t, prefix, "rigid_body", rc.rigid_body, 0, 1 << 30);
  rc.source_line = static_cast<int>(n.source().begin.line);
  r.String(t, prefix, "address", rc.address);
  if (t.get("address")) {
    if (!ParseIpv4Endpoint(rc.address))
      r.Fail(t.get("address"),
             fmt::format("robot {}: address: expected IPV4:PORT, got '{}'", rc.id, rc.address));
    if (const auto [it, fresh] = taken.addresses.emplace(rc.address, rc.id); !fresh)
      r.Fail(t.get("address"),
             fmt::format("robot {}: address: {} is robot {}'s", rc.id, rc.address, it->second));
  }
  r.Integer(t, prefix, "next_lane", rc.next_lane, 1, 255);
  r.Number(t, prefix, "before_entry_m", rc.before_entry_m, 0.0, kInf);
  if (!taken.ids.insert(rc.id).second)
    r.Fail(&n, fmt::format("{}id: robot {} is listed twice", prefix, rc.id));
  if (!taken.bodies.insert(rc.rigid_body).second)
    r.Fail(&n, fmt::format("{}rigid_body: {} is another robot's", prefix, rc.rigid_body));
  return rc;
}

// The [[robot]] tables (at least one), into c.robots; their array.
const toml::array& ReadRobots(const Reader& r, const toml::table& doc, LabConfig& c) {
  const toml::node* robots = doc.get("robot");
  if (!robots || !robots->is_array_of_tables())
    r.Fail(robots, "robot: expected one [[robot]] table per robot");
  TakenByRobots taken;
  for (const toml::node& n : *robots->as_array())
    c.robots.push_back(ReadRobot(r, n, c.robots.size(), taken));
  if (c.robots.empty()) r.Fail(robots, "robot: no robots");
  // A robot's XBee where the mocap answers: one of them would not be reached.
  const std::string mocap_endpoint = fmt::format("{}:{}", c.mocap.server, c.mocap.command_port);
  for (size_t i = 0; i < c.robots.size(); ++i)
    if (c.robots[i].address == mocap_endpoint)
      r.Fail((*robots->as_array())[i].as_table()->get("address"),
             fmt::format("robot {}: address: {} is the mocap's (mocap.server, mocap.command_port)",
                         c.robots[i].id, mocap_endpoint));
  return *robots->as_array();
}

// [emulator]'s keys: the emulated link, mocap and motors.
EmulatorConfig ReadEmulatorKeys(const Reader& r, const toml::table& t) {
  EmulatorConfig e;
  r.Keys(t, "emulator.",
         {"seed", "delay_s", "jitter_s", "loss", "duplication", "mocap_noise_m", "motor_lag_s",
          "saturation_mps", "step_s", "cut_robot", "cut_at_s"});
  if (t.get("seed")) {
    int seed = 1;
    r.Integer(t, "emulator.", "seed", seed, 0, std::numeric_limits<int>::max());
    e.seed = static_cast<uint64_t>(seed);
  }
  r.Number(t, "emulator.", "delay_s", e.delay_s, 0.0, 10.0);
  r.Number(t, "emulator.", "jitter_s", e.jitter_s, 0.0, 10.0);
  r.Number(t, "emulator.", "loss", e.loss, 0.0, 1.0);
  r.Number(t, "emulator.", "duplication", e.duplication, 0.0, 1.0);
  r.Number(t, "emulator.", "mocap_noise_m", e.mocap_noise_m, 0.0, 1.0);
  r.Number(t, "emulator.", "motor_lag_s", e.motor_lag_s, 0.0, 10.0, true);
  r.Number(t, "emulator.", "saturation_mps", e.saturation_mps, 0.0, 10.0, true);
  r.Number(t, "emulator.", "step_s", e.step_s, kMinEmulatorStep_s, kMaxEmulatorStep_s);
  return e;
}

// The emulated robots can follow plans at vmax_mps.
void CheckEmulatedSpeeds(const Reader& r, const toml::table& doc, const toml::table& t,
                         const LabConfig& c, const EmulatorConfig& e) {
  if (c.vmax_mps > kFirmwareVmax_mps)
    r.Fail(doc.get("vmax_mps"),
           fmt::format("vmax_mps: {} m/s is faster than the emulated robots' firmware goes ({} "
                       "m/s, firmware/core/robot_core.h)",
                       c.vmax_mps, kFirmwareVmax_mps));
  if (e.saturation_mps < c.vmax_mps)
    r.Fail(t.get("saturation_mps") ? t.get("saturation_mps") : doc.get("vmax_mps"),
           fmt::format("emulator.saturation_mps: {} m/s is slower than vmax_mps = {} m/s (the "
                       "emulated robots could not follow their plans)",
                       e.saturation_mps, c.vmax_mps));
}

// [emulator], with what it asks of the robots (`robots`: their tables).
EmulatorConfig ReadEmulator(const Reader& r, const toml::table& doc, const toml::table& t,
                            const LabConfig& c, const toml::array& robots) {
  EmulatorConfig e = ReadEmulatorKeys(r, t);
  CheckEmulatedSpeeds(r, doc, t, c, e);
  r.Integer(t, "emulator.", "cut_robot", e.cut_robot, 0, 255);
  r.Number(t, "emulator.", "cut_at_s", e.cut_at_s, 0.0, kInf);
  const auto is_robot = [&](int id) {
    return std::any_of(c.robots.begin(), c.robots.end(),
                       [&](const LabRobotConfig& rc) { return rc.id == id; });
  };
  if (e.cut_robot != 0 && !is_robot(e.cut_robot))
    r.Fail(t.get("cut_robot"), fmt::format("emulator.cut_robot: no robot {}", e.cut_robot));
  // The emulator's mocap knows the robots by their ids.
  for (size_t i = 0; i < c.robots.size(); ++i) {
    const LabRobotConfig& rc = c.robots[i];
    if (rc.rigid_body != rc.id)
      r.Fail(robots[i].as_table()->get("rigid_body"),
             fmt::format("robot[{}].rigid_body: {} with [emulator], whose rigid bodies are the "
                         "robot ids (robot {})",
                         i, rc.rigid_body, rc.id));
  }
  return e;
}

// Without the emulator, every robot's XBee has an address.
void CheckAddresses(const LabConfig& c) {
  for (const LabRobotConfig& rc : c.robots)
    if (rc.address.empty())
      ThrowInputError(RobotSource(c, rc),
                      fmt::format("robot {}: address: missing (HOST:PORT of its XBee; or "
                                  "add an [emulator] table to run on the fleet emulator)",
                                  rc.id));
}

}  // namespace

LabConfig LoadLabConfig(const std::string& path) {
  const toml::table doc = ParseLabToml(path);
  Reader r(path);
  LabConfig c;
  c.source_path = path;
  c.settings_json = SettingsJson(doc);
  ReadTopLevel(r, doc, c);
  ReadPrecompute(r, doc, c);
  ReadRing(r, doc, c);
  ReadSafety(r, doc, c);
  ReadMocap(r, doc, c);
  CheckLeads(r, doc, c);
  CheckRingSpeed(r, doc, c);
  const toml::array& robots = ReadRobots(r, doc, c);
  if (const toml::table* t = r.Table(doc, "emulator"))
    c.emulator = ReadEmulator(r, doc, *t, c, robots);
  else
    CheckAddresses(c);
  return c;
}

}  // namespace intman::lab
