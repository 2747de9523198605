// intman-fleet: the fleet emulator as a process of its own, in real time over
// UDP (fleet/fleet_server.hpp): lab robots on the lanes of a network, each an
// XBee at its own port, and an emulated Motive on a NatNet command port.
// Prints one JSON line with the ports once it listens, and one with its
// statistics when it ends (after --duration seconds, or SIGINT/SIGTERM),
// each robot's state then among them (what the PC last told it).
//
// Bad input (an option, the lab configuration) is one line "intman-fleet:
// error: ...", exit status 2, before any socket is bound: every option is
// checked against the bounds its help states.
#include <CLI/CLI.hpp>

#include <atomic>
#include <charconv>
#include <cmath>
#include <csignal>
#include <iostream>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "fleet/fleet_server.hpp"
#include "lab/lab_backend.hpp"
#include "lab/lab_config.hpp"
#include "network/lab_circuit.hpp"
#include "network/sumo_network.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"

namespace {

using intman::InputError;

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

// The emulated robots: the paper's 3pi+ (a 97 mm disc in 0.1 m of lane, as
// scenarios/lab.toml has them), their rigid bodies at their centres.
constexpr double kRobotLength_m = 0.1;
constexpr double kRobotWidth_m = 0.097;
constexpr double kMaxDuration_s = 86400.0;  // a day; SIGINT ends it sooner
constexpr double kMaxLinkTime_s = 10.0;     // delay, jitter (as the lab configuration's)
constexpr double kMaxMocapNoise_m = 1.0;
constexpr int kMaxRobots = 255;  // robot ids on the link are 1..255

struct Options {
  std::string network = "@lab";
  std::vector<int> lanes{1, 2, 3, 4};
  double x0_m = 0.1, duration_s = 60.0, noise_m = 0.0;
  std::string seed = "1";
  intman::fleet::LinkModel link;
  std::string address = "127.0.0.1";
  int64_t first_robot_port = 0, natnet_port = 0;
  std::string lab_config;
};

// A number in [lo, hi] (NaN is in no range).
void CheckRange(const std::string& option, double v, double lo, double hi, const char* unit) {
  if (!(v >= lo && v <= hi))
    throw InputError(fmt::format("{}: {} is out of range [{}, {}]{}", option, v, lo, hi, unit));
}

uint64_t ParseSeed(const std::string& text) {
  uint64_t v = 0;
  const char* last = text.data() + text.size();
  const auto [end, ec] = std::from_chars(text.data(), last, v);
  if (text.empty() || ec != std::errc() || end != last)
    throw InputError(
        fmt::format("--seed: expected an integer from 0 to 18446744073709551615, got '{}'", text));
  return v;
}

void CheckPort(const std::string& option, int64_t port) {
  if (port < 0 || port > 65535)
    throw InputError(
        fmt::format("{}: {} is not a UDP port (0 .. 65535; 0: ephemeral)", option, port));
}

// What every option says on its own, before the network or any file is read.
void CheckOptions(const CLI::App& app, const Options& o) {
  if (!(o.duration_s > 0.0 && o.duration_s <= kMaxDuration_s))
    throw InputError(
        fmt::format("--duration: {} s is out of range (0, {}]", o.duration_s, kMaxDuration_s));
  CheckRange("--delay", o.link.delay_s, 0.0, kMaxLinkTime_s, " s");
  CheckRange("--jitter", o.link.jitter_s, 0.0, kMaxLinkTime_s, " s");
  CheckRange("--loss", o.link.loss, 0.0, 1.0, "");
  CheckRange("--duplication", o.link.duplication, 0.0, 1.0, "");
  CheckRange("--mocap-noise", o.noise_m, 0.0, kMaxMocapNoise_m, " m");
  if (!std::isfinite(o.x0_m)) throw InputError(fmt::format("--x0: {} is not a place", o.x0_m));
  ParseSeed(o.seed);
  CheckPort("--first-robot-port", o.first_robot_port);
  CheckPort("--natnet-port", o.natnet_port);
  if (!intman::lab::IsIpv4Address(o.address))
    throw InputError(fmt::format("--address: '{}' is not an IPv4 address", o.address));
  if (!o.lab_config.empty()) {
    // The configuration places the robots and gives their ports.
    for (const char* option :
         {"--lanes", "--x0", "--address", "--first-robot-port", "--natnet-port"})
      if (app.count(option) > 0)
        throw InputError(
            fmt::format("{}: not with --lab-config (its robots' places, addresses and the mocap's "
                        "command port come from {})",
                        option, o.lab_config));
    return;
  }
  if (o.lanes.empty() || o.lanes.size() > static_cast<size_t>(kMaxRobots))
    throw InputError(fmt::format("--lanes: {} robots (1 .. {}: their ids are 1, 2, ...)",
                                 o.lanes.size(), kMaxRobots));
  const int64_t robots = static_cast<int64_t>(o.lanes.size());
  if (o.first_robot_port != 0 && o.first_robot_port + robots - 1 > 65535)
    throw InputError(fmt::format("--first-robot-port: {} + {} robots runs past port 65535",
                                 o.first_robot_port, robots));
  if (o.first_robot_port != 0 && o.natnet_port >= o.first_robot_port &&
      o.natnet_port < o.first_robot_port + robots)
    throw InputError(fmt::format("--natnet-port: {} is robot {}'s (--first-robot-port {})",
                                 o.natnet_port, o.natnet_port - o.first_robot_port + 1,
                                 o.first_robot_port));
}

// No two robots on each other at the start.
void CheckApart(const std::vector<intman::PlanePose>& fronts, const std::vector<int>& ids,
                const std::string& source) {
  for (size_t j = 0; j < fronts.size(); ++j)
    for (size_t i = 0; i < j; ++i)
      if (intman::lab::FootprintsOverlap(fronts[i], fronts[j], kRobotLength_m, kRobotWidth_m))
        throw InputError(
            fmt::format("{}: robot {} starts on robot {} (their {} m x {} m footprints overlap)",
                        source, ids[j], ids[i], kRobotLength_m, kRobotWidth_m));
}

struct Robots {
  std::vector<intman::LanePathShape> paths;           // the lane paths' shapes (--lanes)
  std::shared_ptr<const intman::LabCircuit> circuit;  // or the lab circuit (--lab-config)
  std::vector<intman::fleet::RobotSpec> specs;
  std::vector<int> ids;
};

// One robot per --lanes entry, its front x0 from the lane's RoI entry.
void OnLanes(const Options& o, const intman::SumoIntersection& net, Robots& r) {
  r.paths.reserve(o.lanes.size());
  std::vector<intman::PlanePose> fronts;
  for (size_t i = 0; i < o.lanes.size(); ++i) {
    const int lane = o.lanes[i];
    if (lane < 1 || lane > static_cast<int>(net.paths.size()))
      throw InputError(fmt::format("--lanes: lane {} is not in {} (1 .. {})", lane, o.network,
                                   net.paths.size()));
    r.paths.emplace_back(net.paths[static_cast<size_t>(lane - 1)]);
    const intman::LanePathShape& path = r.paths.back();
    const double length = path.x_max() - path.x_min();
    if (!(o.x0_m >= 0.0 && o.x0_m <= length))
      throw InputError(fmt::format(
          "--x0: {} m is not on lane {} (0 .. {:.3f} m from its RoI entry)", o.x0_m, lane, length));
    const int id = static_cast<int>(i) + 1;
    r.specs.push_back({id, &path, kRobotLength_m, path.x_min() + o.x0_m});
    r.ids.push_back(id);
    fronts.push_back(path.PoseAt(path.x_min() + o.x0_m, kRobotLength_m));
  }
  CheckApart(fronts, r.ids, "--lanes, --x0");
}

// The robots of a lab configuration, looping on the lab circuit, at the
// addresses it gives them (one host: every socket binds there).
void OnLabCircuit(const Options& o, const intman::SumoIntersection& net, Robots& r,
                  intman::fleet::FleetServerOptions& server) {
  const intman::lab::LabConfig config = intman::lab::LoadLabConfig(o.lab_config);
  try {
    r.circuit = std::make_shared<const intman::LabCircuit>(net, config.ring_spur_m);
  } catch (const std::invalid_argument& e) {
    throw InputError(fmt::format("{}: {}", o.lab_config, e.what()));
  }
  intman::lab::CheckPlacement(config, *r.circuit, kRobotLength_m, kRobotWidth_m);
  intman::lab::CheckEmulatorFits(config, kRobotLength_m, "intman-fleet's");
  std::map<int, int> robot_by_port;
  for (const intman::lab::LabRobotConfig& rc : config.robots) {
    const std::string where = intman::lab::RobotSource(config, rc);
    const auto endpoint = intman::lab::ParseIpv4Endpoint(rc.address);
    if (!endpoint)
      throw InputError(fmt::format(
          "{}: robot {}: address: expected IPV4:PORT (intman-fleet listens there), got '{}'", where,
          rc.id, rc.address));
    if (r.specs.empty()) server.address = endpoint->host;
    if (endpoint->host != server.address)
      throw InputError(fmt::format(
          "{}: robot {}: address: host {} is not robot {}'s {} (intman-fleet listens on one)",
          where, rc.id, endpoint->host, r.ids.front(), server.address));
    if (const auto [it, fresh] = robot_by_port.emplace(endpoint->port, rc.id); !fresh)
      throw InputError(fmt::format("{}: robot {}: address: port {} is robot {}'s", where, rc.id,
                                   endpoint->port, it->second));
    const auto place = r.circuit->BeforeEntry(rc.next_lane, rc.before_entry_m);
    intman::fleet::RobotSpec spec;
    spec.id = rc.id;
    spec.length_m = kRobotLength_m;
    spec.x0_m = place.x;
    spec.circuit = r.circuit.get();
    spec.lane = place.lane;
    spec.next_lane = rc.next_lane;
    r.specs.push_back(spec);
    r.ids.push_back(rc.id);
    server.robot_ports.push_back(static_cast<uint16_t>(endpoint->port));
  }
  if (config.mocap.server != server.address)
    throw InputError(
        fmt::format("{}: mocap.server: {} is not the robots' host {} (intman-fleet "
                    "serves the mocap there too)",
                    o.lab_config, config.mocap.server, server.address));
  if (const auto it = robot_by_port.find(config.mocap.command_port); it != robot_by_port.end())
    throw InputError(fmt::format("{}: mocap.command_port: {} is robot {}'s port", o.lab_config,
                                 config.mocap.command_port, it->second));
  server.natnet_command_port = static_cast<uint16_t>(config.mocap.command_port);
}

// Each robot as the PC left it: what its last heartbeat said (holding:
// hold; e-stop), whether its own watchdog stopped it, and its speed.
nlohmann::json RobotsAtTheEnd(const intman::fleet::Fleet& fleet, const std::vector<int>& ids) {
  nlohmann::json out = nlohmann::json::array();
  for (int id : ids) {
    const uint8_t status = fleet.core(id).status();
    out.push_back({{"id", id},
                   {"holding", (status & intman_link::kStatusHolding) != 0},
                   {"estop", (status & intman_link::kStatusEStop) != 0},
                   {"link_timeout", (status & intman_link::kStatusLinkTimeout) != 0},
                   {"v_mps", fleet.v(id)}});
  }
  return out;
}

int Main(int argc, char** argv) {
  CLI::App app{"Lab robots emulated in real time: XBee links over UDP and a NatNet motion capture"};
  Options o;
  app.add_option("--network", o.network, "SUMO network (@NAME: a built one)")
      ->capture_default_str();
  app.add_option("--lanes", o.lanes,
                 fmt::format("One robot per entry, on this lane (robot ids 1, 2, ...; 1 .. {} "
                             "robots, none on another)",
                             kMaxRobots))
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--x0", o.x0_m,
                 "Each robot's front, from its RoI entry [m], 0 .. the lane's length to its RoI "
                 "end")
      ->capture_default_str();
  app.add_option("--duration", o.duration_s,
                 fmt::format("Seconds to run, in (0, {}] (SIGINT or SIGTERM ends it sooner)",
                             kMaxDuration_s))
      ->capture_default_str();
  app.add_option("--seed", o.seed, "Seed of the link and mocap noise, 0 .. 2^64 - 1")
      ->capture_default_str();
  app.add_option("--delay", o.link.delay_s, fmt::format("Link delay [s], 0 .. {}", kMaxLinkTime_s))
      ->capture_default_str();
  app.add_option(
         "--jitter", o.link.jitter_s,
         fmt::format("Link jitter, uniform on top of the delay [s], 0 .. {}", kMaxLinkTime_s))
      ->capture_default_str();
  app.add_option("--loss", o.link.loss, "Probability a datagram is lost, 0 .. 1")
      ->capture_default_str();
  app.add_option("--duplication", o.link.duplication,
                 "Probability a datagram arrives twice, 0 .. 1")
      ->capture_default_str();
  app.add_option(
         "--mocap-noise", o.noise_m,
         fmt::format("Standard deviation of each mocap coordinate [m], 0 .. {}", kMaxMocapNoise_m))
      ->capture_default_str();
  app.add_option("--address", o.address, "IPv4 address every socket binds")->capture_default_str();
  app.add_option("--first-robot-port", o.first_robot_port,
                 "Robot i listens at this + i - 1, up to 65535 (0: ephemeral ports)")
      ->capture_default_str();
  app.add_option("--natnet-port", o.natnet_port, "Motive's command port, 0 .. 65535 (0: ephemeral)")
      ->capture_default_str();
  app.add_option("--lab-config", o.lab_config,
                 "Loop the robots of this lab configuration on the lab circuit instead (their "
                 "places on the ring, the ports of their addresses, the mocap's command port; "
                 "intman run --backend lab with the same file drives them)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "intman-fleet: error: " << e.what() << " (see --help)\n";
    return 2;
  }
  CheckOptions(app, o);

  const intman::SumoIntersection net =
      intman::LoadSumoIntersection(intman::ResolveNetworkPath(o.network));
  intman::fleet::FleetServerOptions server;
  server.address = o.address;
  server.first_robot_port = static_cast<uint16_t>(o.first_robot_port);
  server.natnet_command_port = static_cast<uint16_t>(o.natnet_port);
  Robots robots;
  if (o.lab_config.empty())
    OnLanes(o, net, robots);
  else
    OnLabCircuit(o, net, robots, server);
  intman::fleet::RobotModel model;
  model.mocap_noise_m = o.noise_m;
  intman::fleet::Fleet fleet(robots.specs, model, o.link, ParseSeed(o.seed));
  std::unique_ptr<intman::fleet::FleetServer> fleet_server;
  try {
    fleet_server = std::make_unique<intman::fleet::FleetServer>(fleet, robots.ids, server);
  } catch (const std::runtime_error& e) {
    // A port in use, or an address not of this host: the options' (or the
    // configuration's) choice.
    throw InputError(fmt::format(
        "{}: {}",
        o.lab_config.empty() ? "--address, --first-robot-port, --natnet-port" : o.lab_config,
        e.what()));
  }
  nlohmann::json ready = {{"natnet_command_port", fleet_server->natnet_command_port()}};
  for (int id : robots.ids) ready["robot_ports"][std::to_string(id)] = fleet_server->robot_port(id);
  std::cout << ready.dump() << std::endl;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  const intman::fleet::FleetServerStats s = fleet_server->Run(o.duration_s, &g_stop);
  std::cout << nlohmann::json{{"steps", s.steps},
                              {"frames_published", s.frames_published},
                              {"datagrams_to_robots", s.datagrams_to_robots},
                              {"datagrams_from_robots", s.datagrams_from_robots},
                              {"max_lateness_s", s.max_lateness_s},
                              {"robots", RobotsAtTheEnd(fleet, robots.ids)}}
                   .dump()
            << std::endl;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Main(argc, argv);
  } catch (const intman::InputError& e) {
    std::cerr << "intman-fleet: error: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "intman-fleet: error: " << e.what() << '\n';
    return 1;
  }
}
