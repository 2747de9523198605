#pragma once
// A NatNet client over UDP, without the SDK: the server-info handshake
// (connect -> server info, which fixes the stream's NatNet version), model
// definitions on request, clock echoes, and frames of data, by multicast or
// unicast.
//
// Sockets: commands go from an ephemeral command socket to the server's
// command port, and the server answers there; frames come to the data port,
// joined to the multicast group in multicast mode. In unicast mode the
// server sends frames to the client (either socket is read) for as long as
// it hears a keep-alive from it, which the client sends every
// keep_alive_interval_s while it waits; told it was dropped anyway (a
// disconnect by timeout), the client connects again.
//
// Every wait takes what it waits for and passes over the rest: the other
// NatNet messages on the sockets (message strings, other clients' discovery
// broadcasts, responses, ...), datagrams of ids NatNet does not have
// (counted in unknown_messages()) and datagrams that do not decode (counted
// in undecodable()).
#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "mocap/natnet.hpp"

namespace intman::mocap {

struct NatNetClientOptions {
  std::string server = "127.0.0.1";  // Motive's address
  uint16_t command_port = 1510;
  bool multicast = true;
  std::string multicast_group;              // empty: the one the server announces
  std::optional<uint16_t> data_port;        // empty: the one the server announces
  std::string local_interface = "0.0.0.0";  // for the multicast membership
  double timeout_s = 2.0;                   // for each answer of the handshake
  double keep_alive_interval_s = 1.0;       // unicast
};

class NatNetClient {
 public:
  // Connects: sends a connect request and waits for the server info. Throws
  // InputError for a bad address, std::runtime_error when no server answers
  // within the timeout or a socket fails.
  explicit NatNetClient(const NatNetClientOptions& options);
  ~NatNetClient();  // says disconnect in unicast mode
  NatNetClient(const NatNetClient&) = delete;
  NatNetClient& operator=(const NatNetClient&) = delete;

  const natnet::ServerInfo& server() const { return server_; }
  natnet::Version version() const { return server_.natnet_version; }
  uint16_t data_port() const { return data_port_; }  // the one bound

  // Requests the model definitions and waits for them (frames arriving in
  // the meantime are dropped).
  natnet::ModelDefinitions RequestModelDefinitions();

  // One clock echo: the round trip [s] and the server's clock at its middle
  // [ticks]. Empty when no answer comes within the timeout.
  struct Echo {
    double round_trip_s = 0;
    uint64_t server_ticks = 0;
  };
  std::optional<Echo> EchoClock();

  // The next frame of data, or nothing when none comes within `timeout_s`.
  // Datagrams that do not decode are counted in undecodable() and skipped.
  std::optional<natnet::FrameOfData> NextFrame(double timeout_s);
  int undecodable() const { return undecodable_; }
  int unknown_messages() const { return unknown_; }
  int reconnects() const { return reconnects_; }  // after a disconnect by timeout

 private:
  // The next decoded message on either socket before the deadline.
  std::optional<natnet::Packet> Receive(std::chrono::steady_clock::time_point deadline);
  // A received datagram decoded, or nothing for one to pass over (which is
  // counted); reconnects after a disconnect by timeout.
  std::optional<natnet::Packet> Take(std::span<const uint8_t> datagram);
  void Send(natnet::MessageId id, const std::vector<uint8_t>& payload = {});
  void SendHello();
  void KeepAliveIfDue();

  NatNetClientOptions options_;
  int command_socket_ = -1, data_socket_ = -1;
  uint32_t server_address_ = 0;  // network order
  natnet::ServerInfo server_;
  uint16_t data_port_ = 0;
  int undecodable_ = 0, unknown_ = 0, reconnects_ = 0;
  std::chrono::steady_clock::time_point last_keep_alive_{};
};

}  // namespace intman::mocap
