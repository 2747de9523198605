#pragma once
// The fleet emulator in real time, over UDP on this host, speaking the lab's
// own protocols: each robot is an XBee at its own port (datagrams to it are
// written to its UART; its replies go back to whoever last wrote to it), and
// an emulated Motive answers NatNet commands (connect -> server info, model
// definitions, echo) on its command port and sends a frame of data of the
// robots' poses to every client that connected, at the mocap rate.
// `intman-fleet` runs it as a separate process.
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "fleet/fleet.hpp"

namespace intman::fleet {

struct FleetServerOptions {
  std::string address = "127.0.0.1";  // where every socket is bound
  uint16_t first_robot_port = 0;      // robot i at this + i; 0: ephemeral ports
  std::vector<uint16_t> robot_ports;  // else, when given: one per robot, in order
  uint16_t natnet_command_port = 0;   // 0: ephemeral
  double step_s = 0.01;               // the robots' control period
  double mocap_rate_hz = 100.0;
};

struct FleetServerStats {
  int steps = 0;
  int frames_published = 0;
  int datagrams_to_robots = 0, datagrams_from_robots = 0;
  double max_lateness_s = 0.0;  // how late a step ran against the wall clock
};

class FleetServer {
 public:
  FleetServer(Fleet& fleet, const std::vector<int>& robot_ids, const FleetServerOptions& options);
  ~FleetServer();
  FleetServer(const FleetServer&) = delete;
  FleetServer& operator=(const FleetServer&) = delete;

  uint16_t robot_port(int id) const;
  uint16_t natnet_command_port() const { return natnet_port_; }
  // Runs in wall-clock time for `duration_s` (or until `stop` is set).
  FleetServerStats Run(double duration_s, const std::atomic<bool>* stop = nullptr);

 private:
  struct RobotSocket {
    int id;
    int fd;
    uint16_t port;
    bool has_peer = false;
    std::vector<uint8_t> peer;  // sockaddr_in of the last sender
  };
  void ServeNatNet();
  Fleet& fleet_;
  FleetServerOptions options_;
  std::vector<RobotSocket> robots_;
  int natnet_fd_ = -1;
  uint16_t natnet_port_ = 0;
  std::vector<std::vector<uint8_t>> mocap_clients_;  // sockaddr_in each
  FleetServerStats stats_;
};

}  // namespace intman::fleet
