#include "fleet/fleet_server.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>

#include "mocap/natnet_encode.hpp"

namespace intman::fleet {
namespace {

using Clock = std::chrono::steady_clock;

int BoundUdp(const std::string& address, uint16_t port, uint16_t* bound) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) throw std::runtime_error(fmt::format("fleet: socket: {}", std::strerror(errno)));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  if (inet_pton(AF_INET, address.c_str(), &a.sin_addr) != 1) {
    ::close(fd);
    throw std::invalid_argument(fmt::format("fleet: '{}' is not an IPv4 address", address));
  }
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    throw std::runtime_error(fmt::format("fleet: bind {}:{}: {}", address, port, why));
  }
  socklen_t n = sizeof(a);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  *bound = ntohs(a.sin_port);
  return fd;
}

std::vector<uint8_t> AsBytes(const sockaddr_in& a) {
  const auto* p = reinterpret_cast<const uint8_t*>(&a);
  return {p, p + sizeof(a)};
}

void SendTo(int fd, const std::vector<uint8_t>& peer, const std::vector<uint8_t>& datagram) {
  ::sendto(fd, datagram.data(), datagram.size(), 0, reinterpret_cast<const sockaddr*>(peer.data()),
           static_cast<socklen_t>(peer.size()));
}

}  // namespace

FleetServer::FleetServer(Fleet& fleet, const std::vector<int>& robot_ids,
                         const FleetServerOptions& options)
    : fleet_(fleet), options_(options) {
  try {
    for (size_t i = 0; i < robot_ids.size(); ++i) {
      RobotSocket r{robot_ids[i], -1, 0, false, {}};
      const uint16_t want = i < options.robot_ports.size() ? options.robot_ports[i]
                            : options.first_robot_port
                                ? static_cast<uint16_t>(options.first_robot_port + i)
                                : 0;
      r.fd = BoundUdp(options.address, want, &r.port);
      robots_.push_back(r);
    }
    natnet_fd_ = BoundUdp(options.address, options.natnet_command_port, &natnet_port_);
  } catch (...) {
    for (const RobotSocket& r : robots_) ::close(r.fd);
    throw;
  }
}

FleetServer::~FleetServer() {
  for (const RobotSocket& r : robots_) ::close(r.fd);
  if (natnet_fd_ >= 0) ::close(natnet_fd_);
}

uint16_t FleetServer::robot_port(int id) const {
  for (const RobotSocket& r : robots_)
    if (r.id == id) return r.port;
  throw std::invalid_argument(fmt::format("fleet: no robot {}", id));
}

void FleetServer::ServeNatNet() {
  std::array<uint8_t, 2048> buf{};
  for (;;) {
    sockaddr_in from{};
    socklen_t n = sizeof(from);
    const ssize_t got = ::recvfrom(natnet_fd_, buf.data(), buf.size(), MSG_DONTWAIT,
                                   reinterpret_cast<sockaddr*>(&from), &n);
    if (got < 4) return;
    uint16_t id = 0;
    std::memcpy(&id, buf.data(), 2);
    const std::vector<uint8_t> peer = AsBytes(from);
    switch (static_cast<natnet::MessageId>(id)) {
      case natnet::MessageId::kConnect: {
        natnet::ServerInfo info;
        info.application = "IntMan fleet";
        info.application_version = {1, 0, 0, 0};
        info.natnet_version = {3, 0, 0, 0};
        info.clock_frequency_hz = 1000000;  // frames' ticks are microseconds
        info.data_port = 0;                 // frames come to the client's command socket
        info.multicast = false;
        SendTo(natnet_fd_, peer, natnet::EncodeServerInfo(info));
        bool known = false;
        for (const auto& c : mocap_clients_) known |= c == peer;
        if (!known) mocap_clients_.push_back(peer);
        break;
      }
      case natnet::MessageId::kRequestModelDef: {
        natnet::ModelDefinitions m;
        for (const RobotSocket& r : robots_) {
          natnet::RigidBodyDescription d;
          d.name = fmt::format("robot{}", r.id);
          d.id = r.id;
          m.descriptions.emplace_back(d);
        }
        SendTo(natnet_fd_, peer, natnet::EncodeModelDefinitions(m, {3, 0, 0, 0}));
        break;
      }
      case natnet::MessageId::kEchoRequest:
        if (got == 12) {
          natnet::EchoResponse e;
          std::memcpy(&e.client_time, buf.data() + 4, 8);
          e.server_time = static_cast<uint64_t>(fleet_.now_s() * 1e6);
          SendTo(natnet_fd_, peer, natnet::EncodeEchoResponse(e));
        }
        break;
      case natnet::MessageId::kDisconnect:
        std::erase(mocap_clients_, peer);
        break;
      default:
        break;  // keep-alives and the rest need no answer
    }
  }
}

FleetServerStats FleetServer::Run(double duration_s, const std::atomic<bool>* stop) {
  const auto start = Clock::now();
  const auto step =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options_.step_s));
  const int frame_every =
      std::max(1, static_cast<int>(1.0 / (options_.mocap_rate_hz * options_.step_s) + 0.5));
  std::array<uint8_t, 2048> buf{};
  auto next = start + step;
  while (std::chrono::duration<double>(Clock::now() - start).count() < duration_s &&
         !(stop && stop->load())) {
    // Until the next step is due: take what arrives.
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(next - Clock::now());
      std::vector<pollfd> fds;
      for (const RobotSocket& r : robots_) fds.push_back({r.fd, POLLIN, 0});
      fds.push_back({natnet_fd_, POLLIN, 0});
      const int ready = ::poll(fds.data(), static_cast<nfds_t>(fds.size()),
                               static_cast<int>(std::max<long>(0, left.count())));
      if (ready <= 0) break;
      for (size_t i = 0; i < robots_.size(); ++i) {
        if (!(fds[i].revents & POLLIN)) continue;
        sockaddr_in from{};
        socklen_t n = sizeof(from);
        const ssize_t got = ::recvfrom(robots_[i].fd, buf.data(), buf.size(), 0,
                                       reinterpret_cast<sockaddr*>(&from), &n);
        if (got <= 0) continue;
        robots_[i].peer = AsBytes(from);
        robots_[i].has_peer = true;
        fleet_.SendToRobot(robots_[i].id, {buf.data(), buf.data() + got});
        ++stats_.datagrams_to_robots;
      }
      if (fds.back().revents & POLLIN) ServeNatNet();
    }
    const double late = std::chrono::duration<double>(Clock::now() - next).count();
    stats_.max_lateness_s = std::max(stats_.max_lateness_s, late);
    fleet_.Step(options_.step_s);
    ++stats_.steps;
    next += step;
    for (const Fleet::FromRobot& d : fleet_.ReceiveFromRobots())
      for (const RobotSocket& r : robots_)
        if (r.id == d.robot && r.has_peer) {
          SendTo(r.fd, r.peer, d.datagram);
          ++stats_.datagrams_from_robots;
        }
    if (stats_.steps % frame_every == 0 && !mocap_clients_.empty()) {
      const std::vector<uint8_t> frame = fleet_.MocapFrame();
      for (const auto& c : mocap_clients_) SendTo(natnet_fd_, c, frame);
      ++stats_.frames_published;
    }
  }
  return stats_;
}

}  // namespace intman::fleet
