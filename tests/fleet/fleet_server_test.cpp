// intman-fleet in real time, as a process of its own, over UDP on loopback:
// the NatNet client connects to its Motive, robot 1 is driven through its
// XBee port with heartbeats and setpoint horizons, its state frames come
// back, and the mocap frames show it moving as commanded while robot 2,
// never told to run, stays put.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>

#include "link_protocol.h"
#include "mocap/natnet_client.hpp"

namespace intman::fleet {
namespace {

using namespace intman_link;

TEST(FleetServer, DrivesARobotOverUdpAndItsMocapShowsIt) {
  FILE* fleet =
      popen((std::string(INTMAN_FLEET_EXE) + " --lanes 1,3 --duration 4 --seed 3").c_str(), "r");
  ASSERT_NE(fleet, nullptr);
  char line[4096];
  ASSERT_NE(fgets(line, sizeof(line), fleet), nullptr);
  const auto ready = nlohmann::json::parse(line);
  const int natnet_port = ready["natnet_command_port"];
  const int robot1 = ready["robot_ports"]["1"];

  mocap::NatNetClientOptions o;
  o.command_port = static_cast<uint16_t>(natnet_port);
  o.multicast = false;
  o.data_port = 0;
  mocap::NatNetClient mocap(o);
  EXPECT_EQ(mocap.server().application, "IntMan fleet");
  const auto models = mocap.RequestModelDefinitions();
  ASSERT_EQ(models.descriptions.size(), 2u);

  const int pc = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<uint16_t>(robot1));
  inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
  auto send = [&](const Message& m) {
    uint8_t frame[kMaxFrameSize];
    const size_t n = Encode(m, frame, sizeof(frame));
    ::sendto(pc, frame, n, 0, reinterpret_cast<sockaddr*>(&to), sizeof(to));
  };
  // The robot's clock: a pong tells it.
  Message ping;
  ping.type = kPing;
  ping.robot = 1;
  ping.sequence = 0;
  ping.ping = {42, 0};
  send(ping);
  uint32_t robot_clock = 0;
  int states = 0;
  uint8_t buf[256];
  auto drain = [&](int wait_ms) {
    pollfd fd{pc, POLLIN, 0};
    while (::poll(&fd, 1, wait_ms) > 0) {
      const ssize_t n = ::recv(pc, buf, sizeof(buf), 0);
      Message m;
      if (n > 1 && Decode(buf, static_cast<size_t>(n) - 1, &m) == kOk) {
        if (m.type == kPong && m.pong.nonce == 42) robot_clock = m.pong.t_robot_ms;
        if (m.type == kState) ++states;
      }
      wait_ms = 0;
    }
  };
  drain(500);
  ASSERT_GT(robot_clock, 0u);
  // 0.15 m/s for 1.5 s: every 100 ms a run heartbeat and a horizon from the
  // robot's clock (advanced by our own since the pong).
  const auto t0 = std::chrono::steady_clock::now();
  uint16_t seq = 1;
  // The newest frame: the ones queued since the last read are older.
  auto latest = [&] {
    std::map<int, std::pair<double, double>> where;
    std::optional<natnet::FrameOfData> f = mocap.NextFrame(0.5);
    while (f) {
      for (const auto& b : f->rigid_bodies) where[b.id] = {b.position.x, b.position.y};
      f = mocap.NextFrame(0.0);
    }
    return where;
  };
  const auto first = latest();
  for (int k = 0; k < 15; ++k) {
    const uint32_t now =
        robot_clock + static_cast<uint32_t>(std::chrono::duration<double, std::milli>(
                                                std::chrono::steady_clock::now() - t0)
                                                .count());
    Message hb;
    hb.type = kHeartbeat;
    hb.robot = 1;
    hb.sequence = seq++;
    hb.heartbeat = {kRun, 0};
    send(hb);
    Message sp;
    sp.type = kSetpoints;
    sp.robot = 1;
    sp.sequence = seq++;
    sp.setpoints.t0_ms = now;
    sp.setpoints.count = kMaxSetpoints;
    for (int i = 0; i < kMaxSetpoints; ++i) {
      const double t = 0.1 * (k + i);
      sp.setpoints.samples[i] = {static_cast<uint16_t>(100 * i),
                                 static_cast<int32_t>(std::lround(0.15 * t * 1e6)), 150};
    }
    send(sp);
    drain(0);
    std::this_thread::sleep_for(std::chrono::milliseconds(100) -
                                (std::chrono::steady_clock::now() - t0) %
                                    std::chrono::milliseconds(100));
  }
  drain(100);
  const auto last = latest();
  ::close(pc);
  EXPECT_GT(states, 10);  // robot 1 reports every 50 ms
  // Robot 1 moved about 0.15 m/s x 1.5 s toward the junction; robot 2 did not.
  ASSERT_TRUE(first.count(1) && first.count(2) && last.count(1) && last.count(2));
  auto moved = [&](int id) {
    return std::hypot(last.at(id).first - first.at(id).first,
                      last.at(id).second - first.at(id).second);
  };
  std::printf("robot 1 moved %.3f m, robot 2 %.3f m\n", moved(1), moved(2));
  EXPECT_GT(moved(1), 0.15);  // 0.15 m/s for 1.5 s, less the start-up
  EXPECT_LT(moved(1), 0.35);  // and at most to the end of the last horizon
  EXPECT_LT(moved(2), 1e-6);

  std::string stats_line;
  while (fgets(line, sizeof(line), fleet) != nullptr) stats_line = line;
  EXPECT_EQ(pclose(fleet), 0);
  const auto stats = nlohmann::json::parse(stats_line);
  std::printf("intman-fleet: %s", stats_line.c_str());
  EXPECT_GE(stats["steps"].get<int>(), 350);  // 4 s of 10 ms steps
  EXPECT_GT(stats["frames_published"].get<int>(), 100);
  EXPECT_GT(stats["datagrams_to_robots"].get<int>(), 30);
}

}  // namespace
}  // namespace intman::fleet
