#include "lab/udp_transport.hpp"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstring>

#include "mocap/natnet_client.hpp"
#include "util/input_error.hpp"

namespace intman::lab {
namespace {

class UdpTransport : public LabTransport {
 public:
  explicit UdpTransport(const LabConfig& config) : start_(std::chrono::steady_clock::now()) {
    for (const LabRobotConfig& rc : config.robots) {
      const auto colon = rc.address.rfind(':');
      int port = 0;
      sockaddr_in to{};
      to.sin_family = AF_INET;
      const std::string host = colon == std::string::npos ? "" : rc.address.substr(0, colon);
      if (colon == std::string::npos ||
          std::from_chars(rc.address.data() + colon + 1, rc.address.data() + rc.address.size(),
                          port)
                  .ec != std::errc() ||
          port <= 0 || port > 65535 || inet_pton(AF_INET, host.c_str(), &to.sin_addr) != 1)
        ThrowInputError(
            config.source_path,
            fmt::format("robot {}: address: expected IPV4:PORT, got '{}'", rc.id, rc.address));
      to.sin_port = htons(static_cast<uint16_t>(port));
      const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
      if (fd < 0 || connect(fd, reinterpret_cast<const sockaddr*>(&to), sizeof(to)) != 0) {
        if (fd >= 0) close(fd);
        throw WorldError(fmt::format("lab: robot {}: cannot open a socket to {}: {}", rc.id,
                                     rc.address, std::strerror(errno)));
      }
      robots_.push_back({rc.id, fd});
    }
    mocap::NatNetClientOptions o;
    o.server = config.mocap.server;
    o.command_port = static_cast<uint16_t>(config.mocap.command_port);
    o.multicast = config.mocap.multicast;
    try {
      client_ = std::make_unique<mocap::NatNetClient>(o);
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& e) {
      throw WorldError(fmt::format("lab: mocap at {}:{}: {}", o.server, o.command_port, e.what()));
    }
  }
  ~UdpTransport() override {
    for (const auto& r : robots_) close(r.fd);
  }

  std::string name() const override { return "UDP"; }
  ClockKind clock() const override { return ClockKind::kSteady; }
  double Now() const override {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  void AdvanceTo(double t_s) override {
    for (;;) {
      Drain();
      const double left = t_s - Now();
      if (left <= 0) break;
      if (auto f = client_->NextFrame(std::min(left, 0.001))) frames_.push_back(std::move(*f));
    }
  }
  void SendToRobot(int robot, const std::vector<uint8_t>& datagram) override {
    for (const auto& r : robots_)
      if (r.id == robot) (void)send(r.fd, datagram.data(), datagram.size(), 0);
  }
  std::vector<LinkDatagram> ReceiveFromRobots() override {
    Drain();
    std::vector<LinkDatagram> out;
    out.swap(received_);
    return out;
  }
  std::vector<natnet::FrameOfData> ReceiveFrames() override {
    std::vector<natnet::FrameOfData> out;
    out.swap(frames_);
    return out;
  }

 private:
  void Drain() {
    uint8_t buffer[2048];
    for (const auto& r : robots_)
      for (;;) {
        const ssize_t n = recv(r.fd, buffer, sizeof(buffer), 0);
        if (n <= 0) break;  // nothing more, or an ICMP refusal (the robot is away)
        received_.push_back({r.id, std::vector<uint8_t>(buffer, buffer + n)});
      }
  }
  struct RobotSocket {
    int id;
    int fd;
  };
  std::chrono::steady_clock::time_point start_;
  std::vector<RobotSocket> robots_;
  std::unique_ptr<mocap::NatNetClient> client_;
  std::vector<LinkDatagram> received_;
  std::vector<natnet::FrameOfData> frames_;
};

}  // namespace

std::unique_ptr<LabTransport> MakeUdpTransport(const LabConfig& config) {
  return std::make_unique<UdpTransport>(config);
}

}  // namespace intman::lab
