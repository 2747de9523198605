// intman-fleet: the fleet emulator as a process of its own, in real time over
// UDP (fleet/fleet_server.hpp): lab robots on the lanes of a network, each an
// XBee at its own port, and an emulated Motive on a NatNet command port.
// Prints one JSON line with the ports once it listens, and one with its
// statistics when it ends (after --duration seconds, or SIGINT/SIGTERM).
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <iostream>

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

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

int Main(int argc, char** argv) {
  CLI::App app{"Lab robots emulated in real time: XBee links over UDP and a NatNet motion capture"};
  std::string network = "@lab";
  std::vector<int> lanes{1, 2, 3, 4};
  double x0_m = 0.1, duration_s = 60.0, noise_m = 0.0;
  uint64_t seed = 1;
  intman::fleet::LinkModel link;
  intman::fleet::FleetServerOptions server;
  app.add_option("--network", network, "SUMO network (@NAME: a built one)")->capture_default_str();
  app.add_option("--lanes", lanes, "One robot per entry, on this lane (robot ids 1, 2, ...)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--x0", x0_m, "Each robot's front, from its RoI entry [m]")->capture_default_str();
  app.add_option("--duration", duration_s, "Seconds to run")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--seed", seed, "Seed of the link and mocap noise")->capture_default_str();
  app.add_option("--delay", link.delay_s, "Link delay [s]")->capture_default_str();
  app.add_option("--jitter", link.jitter_s, "Link jitter, uniform on top of the delay [s]")
      ->capture_default_str();
  app.add_option("--loss", link.loss, "Probability a datagram is lost")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--duplication", link.duplication, "Probability a datagram arrives twice")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--mocap-noise", noise_m, "Standard deviation of each mocap coordinate [m]");
  app.add_option("--address", server.address, "Address every socket binds")->capture_default_str();
  app.add_option("--first-robot-port", server.first_robot_port,
                 "Robot i listens at this + i (0: ephemeral ports)")
      ->capture_default_str();
  app.add_option("--natnet-port", server.natnet_command_port,
                 "Motive's command port (0: ephemeral)")
      ->capture_default_str();
  std::string lab_config;
  app.add_option("--lab-config", lab_config,
                 "Loop the robots of this lab configuration on the lab circuit instead (their "
                 "places on the ring, the ports of their addresses, the mocap's command port; "
                 "intman run --backend lab with the same file drives them)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  const intman::SumoIntersection net =
      intman::LoadSumoIntersection(intman::ResolveNetworkPath(network));
  std::vector<intman::LanePathShape> paths;
  paths.reserve(lanes.size());
  std::vector<intman::fleet::RobotSpec> specs;
  std::vector<int> ids;
  std::shared_ptr<const intman::LabCircuit> circuit;
  if (!lab_config.empty()) {
    const intman::lab::LabConfig config = intman::lab::LoadLabConfig(lab_config);
    try {
      circuit = std::make_shared<const intman::LabCircuit>(net, config.ring_spur_m);
    } catch (const std::invalid_argument& e) {
      throw intman::InputError(fmt::format("{}: {}", lab_config, e.what()));
    }
    intman::lab::CheckPlacement(config, *circuit);
    for (const intman::lab::LabRobotConfig& rc : config.robots) {
      const auto place = circuit->BeforeEntry(rc.next_lane, rc.before_entry_m);
      intman::fleet::RobotSpec spec;
      spec.id = rc.id;
      spec.x0_m = place.x;
      spec.circuit = circuit.get();
      spec.lane = place.lane;
      spec.next_lane = rc.next_lane;
      specs.push_back(spec);
      ids.push_back(rc.id);
      const auto colon = rc.address.rfind(':');
      if (colon == std::string::npos)
        throw intman::InputError(
            fmt::format("{}: robot {}: address: expected IPV4:PORT", lab_config, rc.id));
      server.address = rc.address.substr(0, colon);
      server.robot_ports.push_back(static_cast<uint16_t>(std::stoi(rc.address.substr(colon + 1))));
    }
    server.natnet_command_port = static_cast<uint16_t>(config.mocap.command_port);
    lanes.clear();
  }
  for (size_t i = 0; i < lanes.size(); ++i) {
    const int lane = lanes[i];
    if (lane < 1 || lane > static_cast<int>(net.paths.size()))
      throw intman::InputError(
          fmt::format("--lanes: lane {} is not in {} (1 .. {})", lane, network, net.paths.size()));
    paths.emplace_back(net.paths[static_cast<size_t>(lane - 1)]);
    specs.push_back({static_cast<int>(i) + 1, &paths.back(), 0.1, paths.back().x_min() + x0_m});
    ids.push_back(static_cast<int>(i) + 1);
  }
  intman::fleet::RobotModel model;
  model.mocap_noise_m = noise_m;
  intman::fleet::Fleet fleet(specs, model, link, seed);
  intman::fleet::FleetServer fleet_server(fleet, ids, server);
  nlohmann::json ready = {{"natnet_command_port", fleet_server.natnet_command_port()}};
  for (int id : ids) ready["robot_ports"][std::to_string(id)] = fleet_server.robot_port(id);
  std::cout << ready.dump() << std::endl;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  const intman::fleet::FleetServerStats s = fleet_server.Run(duration_s, &g_stop);
  std::cout << nlohmann::json{{"steps", s.steps},
                              {"frames_published", s.frames_published},
                              {"datagrams_to_robots", s.datagrams_to_robots},
                              {"datagrams_from_robots", s.datagrams_from_robots},
                              {"max_lateness_s", s.max_lateness_s}}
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
