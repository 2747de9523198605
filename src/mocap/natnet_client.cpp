#include "mocap/natnet_client.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>

#include "mocap/natnet_encode.hpp"
#include "util/input_error.hpp"

namespace intman::mocap {
namespace {

using Clock = std::chrono::steady_clock;

[[noreturn]] void SocketFailure(const std::string& what) {
  throw std::runtime_error(fmt::format("NatNet client: {}: {}", what, std::strerror(errno)));
}

uint32_t ParseIpv4(const std::string& text, const char* option) {
  in_addr a{};
  if (inet_pton(AF_INET, text.c_str(), &a) != 1)
    throw InputError(fmt::format("{} '{}': not an IPv4 address", option, text));
  return a.s_addr;
}

int UdpSocket() {
  const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (s < 0) SocketFailure("socket");
  const int one = 1;
  ::setsockopt(s, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  return s;
}

void Bind(int s, uint32_t address, uint16_t port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = address;
  a.sin_port = htons(port);
  if (::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0)
    SocketFailure(fmt::format("bind to port {}", port));
}

uint16_t BoundPort(int s) {
  sockaddr_in a{};
  socklen_t n = sizeof(a);
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &n);
  return ntohs(a.sin_port);
}

}  // namespace

NatNetClient::NatNetClient(const NatNetClientOptions& options) : options_(options) {
  server_address_ = ParseIpv4(options.server, "--server");
  const uint32_t local = ParseIpv4(options.local_interface, "--local-interface");
  command_socket_ = UdpSocket();
  Bind(command_socket_, INADDR_ANY, 0);

  // The handshake: a connect request until the server info answers.
  SendHello();
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(options.timeout_s));
  for (;;) {
    auto p = Receive(deadline);
    if (!p)
      throw std::runtime_error(fmt::format("NatNet client: no server info from {}:{} within {} s",
                                           options.server, options.command_port,
                                           options.timeout_s));
    if (const auto* info = std::get_if<natnet::ServerInfo>(&p->message)) {
      server_ = *info;
      break;
    }
  }
  data_port_ = options.data_port.value_or(server_.data_port.value_or(1511));
  data_socket_ = UdpSocket();
  Bind(data_socket_, INADDR_ANY, data_port_);
  data_port_ = BoundPort(data_socket_);  // port 0 asks for an ephemeral one
  if (options.multicast) {
    std::string group = options.multicast_group;
    if (group.empty() && server_.multicast_group) {
      const auto& g = *server_.multicast_group;
      group = fmt::format("{}.{}.{}.{}", g[0], g[1], g[2], g[3]);
    }
    if (group.empty()) group = "239.255.42.99";
    ip_mreq m{};
    m.imr_multiaddr.s_addr = ParseIpv4(group, "--multicast-group");
    m.imr_interface.s_addr = local;
    if (::setsockopt(data_socket_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &m, sizeof(m)) != 0)
      SocketFailure("join multicast group " + group);
  }
  last_keep_alive_ = Clock::now();
}

NatNetClient::~NatNetClient() {
  if (!options_.multicast && command_socket_ >= 0) {
    try {
      Send(natnet::MessageId::kDisconnect);
    } catch (...) {
    }
  }
  if (command_socket_ >= 0) ::close(command_socket_);
  if (data_socket_ >= 0) ::close(data_socket_);
}

void NatNetClient::Send(natnet::MessageId id, const std::vector<uint8_t>& payload) {
  std::vector<uint8_t> d(4 + payload.size());
  const auto raw = static_cast<uint16_t>(id);
  const auto size = static_cast<uint16_t>(payload.size());
  std::memcpy(d.data(), &raw, 2);
  std::memcpy(d.data() + 2, &size, 2);
  std::copy(payload.begin(), payload.end(), d.begin() + 4);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = server_address_;
  to.sin_port = htons(options_.command_port);
  if (::sendto(command_socket_, d.data(), d.size(), 0, reinterpret_cast<sockaddr*>(&to),
               sizeof(to)) < 0)
    SocketFailure("send " + natnet::to_string(id));
}

void NatNetClient::SendHello() {
  // As NatNetLib 3.0 sends it: the sender alone, NatNet 3.0.0.0.
  natnet::ConnectRequest hello;
  hello.application = "IntMan";
  hello.application_version = {1, 0, 0, 0};
  hello.natnet_version = {3, 0, 0, 0};
  const std::vector<uint8_t> d = natnet::EncodeConnect(hello);
  Send(natnet::MessageId::kConnect, {d.begin() + 4, d.end()});
}

void NatNetClient::KeepAliveIfDue() {
  if (options_.multicast) return;
  const auto now = Clock::now();
  if (std::chrono::duration<double>(now - last_keep_alive_).count() <
      options_.keep_alive_interval_s)
    return;
  Send(natnet::MessageId::kKeepAlive);
  last_keep_alive_ = now;
}

std::optional<natnet::Packet> NatNetClient::Receive(Clock::time_point deadline) {
  std::array<uint8_t, 65536> buffer{};
  for (;;) {
    KeepAliveIfDue();
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() < 0) return std::nullopt;
    std::array<pollfd, 2> fds{{{command_socket_, POLLIN, 0}, {data_socket_, POLLIN, 0}}};
    const int nfds = data_socket_ >= 0 ? 2 : 1;
    // Wake for the keep-alive too.
    const long wait_ms = std::min<long>(left.count(), options_.multicast ? left.count() : 100);
    const int ready = ::poll(fds.data(), static_cast<nfds_t>(nfds), static_cast<int>(wait_ms));
    if (ready < 0) {
      if (errno == EINTR) continue;
      SocketFailure("poll");
    }
    for (int i = 0; i < nfds; ++i) {
      if (!(fds[static_cast<size_t>(i)].revents & POLLIN)) continue;
      const ssize_t n = ::recv(fds[static_cast<size_t>(i)].fd, buffer.data(), buffer.size(), 0);
      if (n < 0) SocketFailure("receive");
      if (auto p = Take({buffer.data(), static_cast<size_t>(n)})) return p;
    }
  }
}

std::optional<natnet::Packet> NatNetClient::Take(std::span<const uint8_t> datagram) {
  natnet::Packet p;
  try {
    p = natnet::Decode(
        datagram, server_.natnet_version.major ? server_.natnet_version : natnet::kDefaultVersion);
  } catch (const natnet::NatNetError&) {
    ++undecodable_;
    return std::nullopt;
  }
  if (std::holds_alternative<natnet::UnknownMessage>(p.message)) {
    ++unknown_;
    return std::nullopt;
  }
  // A unicast server that stopped hearing this client dropped it (its
  // frames stop): connect again, which it answers with its server info.
  if (p.id == natnet::MessageId::kDisconnectByTimeout && !options_.multicast) {
    SendHello();
    ++reconnects_;
  }
  return p;
}

natnet::ModelDefinitions NatNetClient::RequestModelDefinitions() {
  Send(natnet::MessageId::kRequestModelDef);
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(options_.timeout_s));
  while (auto p = Receive(deadline))
    if (auto* m = std::get_if<natnet::ModelDefinitions>(&p->message)) return std::move(*m);
  throw std::runtime_error(
      fmt::format("NatNet client: no model definitions within {} s", options_.timeout_s));
}

std::optional<NatNetClient::Echo> NatNetClient::EchoClock() {
  const auto sent = Clock::now();
  const auto stamp = static_cast<uint64_t>(sent.time_since_epoch().count());
  std::vector<uint8_t> payload(8);
  std::memcpy(payload.data(), &stamp, 8);
  Send(natnet::MessageId::kEchoRequest, payload);
  const auto deadline = sent + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(options_.timeout_s));
  while (auto p = Receive(deadline)) {
    const auto* r = std::get_if<natnet::EchoResponse>(&p->message);
    if (r && r->client_time == stamp)
      return Echo{std::chrono::duration<double>(Clock::now() - sent).count(), r->server_time};
  }
  return std::nullopt;
}

std::optional<natnet::FrameOfData> NatNetClient::NextFrame(double timeout_s) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(timeout_s));
  while (auto p = Receive(deadline))
    if (auto* f = std::get_if<natnet::FrameOfData>(&p->message)) return std::move(*f);
  return std::nullopt;
}

}  // namespace intman::mocap
