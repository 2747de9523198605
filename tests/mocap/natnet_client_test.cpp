// The NatNet client (mocap/natnet_client.hpp) against a fake Motive on
// loopback that answers with the real Motive 2.1 datagrams of
// tests/data/natnet: the handshake, model definitions, a clock echo, frames
// in unicast mode kept alive by the client, the disconnect; the other NatNet
// messages a lab network holds among them (a message string, another
// client's discovery broadcast, a datagram of an id NatNet does not have, a
// disconnect by timeout, after which the client connects again); and a
// client with no server gives up at its timeout.
#include "mocap/natnet_client.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <thread>

#include "run_helpers.hpp"

namespace intman::mocap {
namespace {

std::vector<uint8_t> Datagram(const std::string& name) {
  std::ifstream in(std::string(INTMAN_SOURCE_DIR) + "/tests/data/natnet/" + name, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Motive's command port on 127.0.0.1: answers connect, model-definition and
// echo requests; sends a frame every 10 ms to a client it has heard a
// keep-alive from in the last 0.5 s. Before its server info it sends a
// message string, a discovery and a datagram of id 57; after its 5th frame
// it drops the client (a disconnect by timeout) until it connects again.
class FakeMotive {
 public:
  FakeMotive() {
    socket_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(socket_, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
    socklen_t n = sizeof(a);
    ::getsockname(socket_, reinterpret_cast<sockaddr*>(&a), &n);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { Serve(); });
  }
  ~FakeMotive() {
    stop_ = true;
    thread_.join();
    ::close(socket_);
  }
  uint16_t port() const { return port_; }
  std::atomic<int> keep_alives{0}, disconnects{0}, frames_sent{0}, connects{0};

 private:
  void Serve() {
    const auto info = Datagram("serverinfo_packet_v3.bin");
    const auto models = Datagram("modeldef_packet_v3.bin");
    const auto frame = Datagram("mocapframe_packet_v3.bin");
    // NatNet 8 ("hello"), 14 (sSender: a 256-byte name, two versions), 57.
    std::vector<uint8_t> text = {8, 0, 6, 0, 'h', 'e', 'l', 'l', 'o', 0};
    std::vector<uint8_t> discovery(4 + 264, 0), unknown = {57, 0, 1, 0, 7};
    discovery[0] = 14;
    discovery[2] = 8;  // 264 = 0x108
    discovery[3] = 1;
    std::memcpy(discovery.data() + 4, "MATLAB", 6);
    const std::vector<uint8_t> timeout = {11, 0, 0, 0};
    sockaddr_in client{};
    bool known = false, dropped = false;
    auto last_alive = std::chrono::steady_clock::now() - std::chrono::hours(1);
    auto send = [&](const std::vector<uint8_t>& d) {
      ::sendto(socket_, d.data(), d.size(), 0, reinterpret_cast<sockaddr*>(&client),
               sizeof(client));
    };
    std::array<uint8_t, 2048> buf{};
    while (!stop_) {
      pollfd fd{socket_, POLLIN, 0};
      if (::poll(&fd, 1, 10) > 0) {
        socklen_t n = sizeof(client);
        const ssize_t got = ::recvfrom(socket_, buf.data(), buf.size(), 0,
                                       reinterpret_cast<sockaddr*>(&client), &n);
        known = true;
        if (got < 4) continue;
        uint16_t id = 0;
        std::memcpy(&id, buf.data(), 2);
        if (id == 0) {
          for (const auto* d : {&text, &discovery, &unknown}) send(*d);
          send(info);
          dropped = false;
          ++connects;
        }
        if (id == 4) send(models);
        if (id == 9) ++disconnects;
        if (id == 10) {
          ++keep_alives;
          last_alive = std::chrono::steady_clock::now();
        }
        if (id == 12 && got == 12) {  // echo: the client's stamp and ours
          std::vector<uint8_t> r(20);
          const uint16_t rid = 13, size = 16;
          const uint64_t server_ticks = 123456789;
          std::memcpy(r.data(), &rid, 2);
          std::memcpy(r.data() + 2, &size, 2);
          std::memcpy(r.data() + 4, buf.data() + 4, 8);
          std::memcpy(r.data() + 12, &server_ticks, 8);
          send(r);
        }
      }
      if (known && !dropped &&
          std::chrono::steady_clock::now() - last_alive < std::chrono::milliseconds(500)) {
        send(frame);
        if (++frames_sent == 5) {
          send(timeout);
          dropped = true;
        }
      }
    }
  }
  int socket_ = -1;
  uint16_t port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST(NatNetClient, ConnectsRequestsModelsEchoesAndReceivesUnicastFrames) {
  FakeMotive motive;
  NatNetClientOptions o;
  o.server = "127.0.0.1";
  o.command_port = motive.port();
  o.multicast = false;
  o.data_port = 0;  // an ephemeral port, not Motive's 1511
  o.keep_alive_interval_s = 0.05;
  {
    NatNetClient client(o);
    EXPECT_EQ(client.server().application, "Motive");
    EXPECT_EQ(client.version(), (natnet::Version{3, 0, 0, 0}));
    EXPECT_NE(client.data_port(), 0);
    const natnet::ModelDefinitions models = client.RequestModelDefinitions();
    ASSERT_EQ(models.descriptions.size(), 3u);
    EXPECT_EQ(std::get<natnet::RigidBodyDescription>(models.descriptions[0]).name, "RaceQuad");
    const auto echo = client.EchoClock();
    ASSERT_TRUE(echo.has_value());
    EXPECT_EQ(echo->server_ticks, 123456789u);
    EXPECT_GE(echo->round_trip_s, 0.0);
    int frames = 0;
    for (int i = 0; i < 20; ++i) {
      const auto f = client.NextFrame(1.0);
      ASSERT_TRUE(f.has_value()) << "frame " << i;
      EXPECT_EQ(f->frame_number, 162734u);
      ASSERT_EQ(f->rigid_bodies.size(), 1u);
      EXPECT_EQ(f->rigid_bodies[0].id, 2);
      ++frames;
    }
    EXPECT_EQ(frames, 20);
    EXPECT_GT(motive.keep_alives.load(), 0);
    EXPECT_EQ(client.undecodable(), 0);
    EXPECT_GE(client.unknown_messages(), 1);  // id 57, after each connect
    EXPECT_EQ(client.reconnects(), 1);
    EXPECT_EQ(motive.connects.load(), 2);
  }
  // The destructor said goodbye.
  for (int i = 0; i < 100 && motive.disconnects.load() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_EQ(motive.disconnects.load(), 1);
}

TEST(MocapDump, PrintsALiveServersMessagesAsJsonLines) {
  FakeMotive motive;
  const auto r = testing::RunCommand(
      "{ " + testing::IntmanExe() + " mocap dump --server 127.0.0.1 --command-port " +
      std::to_string(motive.port()) + " --unicast --data-port 0 --frames 3; } 2>/dev/null");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::vector<std::string> lines;
  std::istringstream in(r.output);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 5u) << r.output;
  EXPECT_NE(lines[0].find("\"type\":\"server_info\""), std::string::npos) << lines[0];
  EXPECT_NE(lines[1].find("\"RaceQuad\""), std::string::npos) << lines[1];
  for (int i = 2; i < 5; ++i)
    EXPECT_NE(lines[static_cast<size_t>(i)].find("\"frame\":162734"), std::string::npos)
        << lines[static_cast<size_t>(i)];
}

TEST(NatNetClient, GivesUpAtItsTimeoutWithoutAServer) {
  FakeMotive motive;  // for a port that is certainly free after it
  NatNetClientOptions o;
  o.command_port = 9;  // discard: nobody answers
  o.multicast = false;
  o.data_port = 0;
  o.timeout_s = 0.2;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    NatNetClient client(o);
    FAIL() << "connected to nobody";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no server info from 127.0.0.1:9 within 0.2 s"),
              std::string::npos)
        << e.what();
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
}

}  // namespace
}  // namespace intman::mocap
