// Packet captures (mocap/pcap_capture.hpp) and `intman mocap dump`: the real
// NatNet datagrams of tests/data/natnet written into a pcap file with
// libpcap, Ethernet/IPv4/UDP around them as Motive sends them (server info
// on the command port, frames to the multicast group), with an ARP packet and
// a datagram the snap length cut short among them; and captures of a lab
// network with every other NatNet message id in them (clients' discovery
// broadcasts to the command port, message strings, keep-alives, ...), written
// here from NatNet's layouts, and datagrams of ids NatNet does not have.
#include "mocap/pcap_capture.hpp"

#include <gtest/gtest.h>
#include <pcap/pcap.h>

#include <fstream>
#include <iterator>
#include <sstream>

#include <nlohmann/json.hpp>

#include "run_helpers.hpp"

namespace intman::mocap {
namespace {

using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;

std::vector<uint8_t> Datagram(const std::string& name) {
  std::ifstream in(std::string(INTMAN_SOURCE_DIR) + "/tests/data/natnet/" + name, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void Put16(std::vector<uint8_t>& b, uint16_t v) {
  b.push_back(static_cast<uint8_t>(v >> 8));
  b.push_back(static_cast<uint8_t>(v));
}

// An Ethernet frame with an IPv4/UDP datagram (checksums left 0: not checked).
std::vector<uint8_t> UdpFrame(std::array<uint8_t, 4> src, uint16_t sport,
                              std::array<uint8_t, 4> dst, uint16_t dport,
                              const std::vector<uint8_t>& payload) {
  std::vector<uint8_t> f(12, 0x02);  // MAC addresses
  Put16(f, 0x0800);
  f.push_back(0x45);
  f.push_back(0);
  Put16(f, static_cast<uint16_t>(20 + 8 + payload.size()));
  Put16(f, 0);
  Put16(f, 0x4000);  // don't fragment
  f.push_back(64);
  f.push_back(17);
  Put16(f, 0);
  f.insert(f.end(), src.begin(), src.end());
  f.insert(f.end(), dst.begin(), dst.end());
  Put16(f, sport);
  Put16(f, dport);
  Put16(f, static_cast<uint16_t>(8 + payload.size()));
  Put16(f, 0);
  f.insert(f.end(), payload.begin(), payload.end());
  return f;
}

// Writes the capture; returns its path.
std::filesystem::path WriteCapture(const std::filesystem::path& dir) {
  const auto path = dir / "natnet.pcap";
  pcap_t* dead = pcap_open_dead(DLT_EN10MB, 65535);
  pcap_dumper_t* out = pcap_dump_open(dead, path.c_str());
  EXPECT_NE(out, nullptr) << pcap_geterr(dead);
  const std::array<uint8_t, 4> motive{192, 168, 1, 10}, client{192, 168, 1, 20},
      group{239, 255, 42, 99};
  long usec = 0;
  auto put = [&](const std::vector<uint8_t>& frame, size_t caplen) {
    pcap_pkthdr h{};
    h.ts.tv_sec = 1700000000;
    h.ts.tv_usec = usec += 8333;
    h.caplen = static_cast<bpf_u_int32>(caplen);
    h.len = static_cast<bpf_u_int32>(frame.size());
    pcap_dump(reinterpret_cast<u_char*>(out), &h, frame.data());
  };
  auto udp = [&](auto src, uint16_t sp, auto dst, uint16_t dp, const char* name) {
    const auto f = UdpFrame(src, sp, dst, dp, Datagram(name));
    put(f, f.size());
  };
  udp(client, 50000, motive, 1510, "connect_packet_v3.bin");
  udp(motive, 1510, client, 50000, "serverinfo_packet_v3.bin");
  std::vector<uint8_t> arp(42, 0);
  arp[12] = 0x08;
  arp[13] = 0x06;
  put(arp, arp.size());
  udp(motive, 1510, client, 50000, "modeldef_packet_v3.bin");
  udp(motive, 1511, group, 1511, "mocapframe_packet_v3.bin");
  const auto cut = UdpFrame(motive, 1511, group, 1511, Datagram("mocapframe_packet_v3.bin"));
  put(cut, 100);  // the snap length cut it
  udp(client, 50000, motive, 1510, "echorequest_packet_v3.bin");
  udp(motive, 1510, client, 50000, "echoresponse_packet_v3.bin");
  pcap_dump_close(out);
  pcap_close(dead);
  return path;
}

TEST(PcapCapture, GivesEveryUdpDatagramOfTheCaptureByteForByte) {
  const auto dir = FreshTempDir("pcap_capture");
  const Capture c = ReadUdpCapture(WriteCapture(dir));
  EXPECT_EQ(c.packets, 8);
  EXPECT_EQ(c.not_udp, 1);    // the ARP packet
  EXPECT_EQ(c.truncated, 1);  // the cut frame
  ASSERT_EQ(c.datagrams.size(), 6u);
  EXPECT_EQ(c.datagrams[3].payload, Datagram("mocapframe_packet_v3.bin"));
  EXPECT_EQ(Ipv4String(c.datagrams[3].destination_ip), "239.255.42.99");
  EXPECT_EQ(c.datagrams[3].destination_port, 1511);
  EXPECT_EQ(c.datagrams[1].payload, Datagram("serverinfo_packet_v3.bin"));
  EXPECT_NEAR(c.datagrams[0].time_s, 1700000000.008333, 1e-6);
  // Only the data port.
  const Capture data = ReadUdpCapture(dir / "natnet.pcap", 1511);
  ASSERT_EQ(data.datagrams.size(), 1u);
  EXPECT_EQ(data.truncated, 1);
}

TEST(MocapDump, PrintsEachMessageAsAJsonLine) {
  const auto dir = FreshTempDir("mocap_dump");
  const auto capture = WriteCapture(dir);
  // stdout alone: the summary goes to a file (the group's 2>&1 then has nothing).
  const auto r = RunCommand("{ " + IntmanExe() + " mocap dump --pcap " + capture.string() + " 2>" +
                            (dir / "err.txt").string() + "; }");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream lines(r.output);
  std::vector<nlohmann::json> out;
  for (std::string line; std::getline(lines, line);) out.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(out.size(), 6u);
  EXPECT_EQ(out[0]["type"], "connect");
  EXPECT_EQ(out[1]["type"], "server_info");
  EXPECT_EQ(out[1]["natnet_version"], "3.0.0.0");
  EXPECT_EQ(out[1]["multicast_group"], "239.255.42.99");
  EXPECT_EQ(out[2]["type"], "model_definitions");
  EXPECT_EQ(out[2]["rigid_bodies"][0]["name"], "RaceQuad");
  const nlohmann::json& f = out[3];
  EXPECT_EQ(f["type"], "frame");
  EXPECT_EQ(f["frame"], 162734);
  EXPECT_EQ(f["source"], "192.168.1.10:1511");
  ASSERT_EQ(f["rigid_bodies"].size(), 1u);
  EXPECT_EQ(f["rigid_bodies"][0]["id"], 2);
  EXPECT_NEAR(f["rigid_bodies"][0]["position"][0].get<double>(), 0.1744466, 1e-6);
  EXPECT_NEAR(f["rigid_bodies"][0]["orientation"][3].get<double>(), -0.8573577, 1e-6);
  EXPECT_EQ(f["rigid_bodies"][0]["valid"], true);
  EXPECT_EQ(f["labeled_markers"], 6);
  EXPECT_EQ(f["unlabelled_markers"], 5);
  // (transmit - mid-exposure) / 3312787 Hz, with the server info's clock.
  EXPECT_NEAR(f["latency_s"].get<double>(), (1416497748722.0 - 1416497730518.0) / 3312787.0, 1e-9);
  EXPECT_EQ(out[5]["type"], "echo_response");
  std::ifstream err(dir / "err.txt");
  const std::string summary((std::istreambuf_iterator<char>(err)), {});
  EXPECT_NE(summary.find("8 packets, 6 UDP datagrams, 1 frames of data, 0 undecodable, 1 cut"),
            std::string::npos)
      << summary;

  const auto frames =
      RunCommand(IntmanExe() + " mocap dump --frames-only --pcap " + capture.string());
  EXPECT_EQ(std::count(frames.output.begin(), frames.output.end(), '\n'), 2)  // + the summary
      << frames.output;
}

TEST(MocapDump, BadInputIsOneLine) {
  const auto dir = FreshTempDir("mocap_dump_bad");
  std::ofstream(dir / "not.pcap") << "not a capture";
  const auto r = RunCommand(IntmanExe() + " mocap dump --pcap " + (dir / "not.pcap").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("not.pcap: not a readable packet capture"), std::string::npos)
      << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  // A stream read at the wrong version: the datagram is named, exit 2; with
  // --skip-bad a warning and exit 3.
  const auto capture = WriteCapture(dir);
  const auto wrong = RunCommand(
      IntmanExe() + " mocap dump --port 1511 --natnet-version 4.1 --pcap " + capture.string());
  EXPECT_EQ(wrong.exit_code, 2) << wrong.output;
  EXPECT_NE(
      wrong.output.find("UDP datagram 1 (192.168.1.10:1511 -> 239.255.42.99:1511, 336 bytes)"),
      std::string::npos)
      << wrong.output;
  const auto skipped =
      RunCommand(IntmanExe() + " mocap dump --skip-bad --port 1511 --natnet-version 4.1 --pcap " +
                 capture.string());
  EXPECT_EQ(skipped.exit_code, 3) << skipped.output;
  const auto version =
      RunCommand(IntmanExe() + " mocap dump --natnet-version x --pcap " + capture.string());
  EXPECT_EQ(version.exit_code, 2);
  EXPECT_NE(version.output.find("--natnet-version x"), std::string::npos) << version.output;
}

struct Udp {
  std::array<uint8_t, 4> src;
  uint16_t sport;
  std::array<uint8_t, 4> dst;
  uint16_t dport;
  std::vector<uint8_t> payload;
};

std::filesystem::path WritePcap(const std::filesystem::path& path, const std::vector<Udp>& all) {
  pcap_t* dead = pcap_open_dead(DLT_EN10MB, 65535);
  pcap_dumper_t* out = pcap_dump_open(dead, path.c_str());
  EXPECT_NE(out, nullptr) << pcap_geterr(dead);
  long usec = 0;
  for (const Udp& u : all) {
    const auto f = UdpFrame(u.src, u.sport, u.dst, u.dport, u.payload);
    pcap_pkthdr h{};
    h.ts.tv_sec = 1700000000;
    h.ts.tv_usec = usec += 1000;
    h.caplen = h.len = static_cast<bpf_u_int32>(f.size());
    pcap_dump(reinterpret_cast<u_char*>(out), &h, f.data());
  }
  pcap_dump_close(out);
  pcap_close(dead);
  return path;
}

// A NatNet datagram: the message id, the payload size, the payload (all
// little-endian).
std::vector<uint8_t> NatNet(uint16_t id, const std::vector<uint8_t>& payload) {
  std::vector<uint8_t> d(4 + payload.size());
  d[0] = static_cast<uint8_t>(id);
  d[1] = static_cast<uint8_t>(id >> 8);
  d[2] = static_cast<uint8_t>(payload.size());
  d[3] = static_cast<uint8_t>(payload.size() >> 8);
  for (size_t i = 0; i < payload.size(); ++i) d[4 + i] = payload[i];
  return d;
}

// A discovery (message 14): sSender, the client's name in 256 bytes, its
// version and its NatNet version.
std::vector<uint8_t> Discovery(const std::string& name, uint8_t natnet_major) {
  std::vector<uint8_t> p(256, 0);
  std::copy(name.begin(), name.end(), p.begin());
  for (uint8_t b : {natnet_major, uint8_t{0}, uint8_t{0}, uint8_t{0}}) p.push_back(b);
  for (uint8_t b : {natnet_major, uint8_t{1}, uint8_t{0}, uint8_t{0}}) p.push_back(b);
  return NatNet(14, p);
}

std::vector<uint8_t> NulText(const std::string& text) {
  std::vector<uint8_t> p(text.begin(), text.end());
  p.push_back(0);
  return p;
}

struct Dumped {
  int exit_code = 0;
  std::vector<nlohmann::json> lines;
  std::string err;
};

Dumped Dump(const std::filesystem::path& capture, const std::string& options = "") {
  const auto err = capture.parent_path() / "err.txt";
  const auto r = RunCommand("{ " + IntmanExe() + " mocap dump " + options + " --pcap " +
                            capture.string() + " 2>" + err.string() + "; }");
  Dumped d;
  d.exit_code = r.exit_code;
  std::istringstream lines(r.output);
  for (std::string line; std::getline(lines, line);)
    d.lines.push_back(nlohmann::json::parse(line, nullptr, false));
  std::ifstream in(err);
  d.err.assign(std::istreambuf_iterator<char>(in), {});
  return d;
}

const std::array<uint8_t, 4> kMotive{192, 168, 1, 10}, kClient{192, 168, 1, 20},
    kOther{192, 168, 1, 30}, kBroadcast{255, 255, 255, 255}, kSubnet{192, 168, 1, 255},
    kGroup{239, 255, 42, 99};

// Two clients look for a server by broadcasts to the command port, one
// connects in unicast; Motive answers and streams; the rest of the
// conversation has a message of every other id. Before NatNet's other ids
// were decoded, the first discovery stopped the dump (`unknown message id
// 14`, exit status 2).
TEST(MocapDump, ACaptureWithDiscoveryBroadcastsDumpsWithStatus0) {
  const auto dir = FreshTempDir("mocap_dump_discovery");
  const auto frame = Datagram("mocapframe_packet_v3.bin");
  std::vector<uint8_t> rate = {0, 0, 0xf0, 0x42};  // FrameRate's answer: 120.0f
  const auto capture = WritePcap(
      dir / "lab.pcap", {{kClient, 50001, kBroadcast, 1510, Discovery("NatNetLib", 4)},
                         {kOther, 50002, kSubnet, 1510, Discovery("MATLAB", 3)},
                         {kMotive, 1510, kClient, 50001, Datagram("serverinfo_packet_v3.bin")},
                         {kMotive, 1511, kGroup, 1511, frame},
                         {kClient, 50001, kMotive, 1510, NatNet(10, {})},
                         {kClient, 50001, kMotive, 1510, NatNet(2, NulText("FrameRate"))},
                         {kMotive, 1510, kClient, 50001, NatNet(3, rate)},
                         {kMotive, 1510, kClient, 50001, NatNet(8, NulText("Recording started"))},
                         {kClient, 50001, kMotive, 1510, NatNet(2, NulText("Nonsense"))},
                         {kMotive, 1510, kClient, 50001, NatNet(100, {})},
                         {kClient, 50001, kMotive, 1510, NatNet(6, {})},
                         {kMotive, 1511, kGroup, 1511, frame},
                         {kMotive, 1510, kOther, 50002, NatNet(11, {})},
                         {kClient, 50001, kMotive, 1510, NatNet(9, {})}});
  const Dumped d = Dump(capture);
  ASSERT_EQ(d.exit_code, 0) << d.err;
  std::vector<std::string> types;
  for (const auto& j : d.lines) types.push_back(j.value("type", "?"));
  EXPECT_EQ(types, (std::vector<std::string>{"discovery", "discovery", "server_info", "frame",
                                             "keep_alive", "request", "response", "message_string",
                                             "request", "unrecognized_request", "frame_request",
                                             "frame", "disconnect_by_timeout", "disconnect"}));
  ASSERT_EQ(d.lines.size(), 14u);
  EXPECT_EQ(d.lines[0]["application"], "NatNetLib");
  EXPECT_EQ(d.lines[0]["natnet_version"], "4.1.0.0");
  EXPECT_EQ(d.lines[0]["source"], "192.168.1.20:50001");
  EXPECT_EQ(d.lines[1]["application"], "MATLAB");
  EXPECT_EQ(d.lines[1]["application_version"], "3.0.0.0");
  EXPECT_EQ(d.lines[3]["frame"], 162734);
  EXPECT_EQ(d.lines[5]["text"], "FrameRate");
  EXPECT_EQ(d.lines[6]["value_as_float"], 120.0);
  EXPECT_EQ(d.lines[7]["text"], "Recording started");
  EXPECT_NE(d.err.find("14 UDP datagrams, 2 frames of data, 0 undecodable"), std::string::npos)
      << d.err;
  EXPECT_EQ(d.err.find("warning"), std::string::npos) << d.err;
}

// Datagrams of ids NatNet does not have: one warning per id with its count
// and first datagram, the rest dumped, exit status 0.
TEST(MocapDump, AnIdNatNetDoesNotHaveWarnsOnceWithItsCount) {
  const auto dir = FreshTempDir("mocap_dump_unknown");
  const auto frame = Datagram("mocapframe_packet_v3.bin");
  const auto capture =
      WritePcap(dir / "unknown.pcap", {{kMotive, 1511, kGroup, 1511, frame},
                                       {kClient, 50001, kMotive, 1510, NatNet(57, {1, 2, 3})},
                                       {kMotive, 1511, kGroup, 1511, frame},
                                       {kClient, 50001, kMotive, 1510, NatNet(57, {})},
                                       {kClient, 50001, kMotive, 1510, NatNet(200, {9})},
                                       {kClient, 50001, kMotive, 1510, NatNet(57, {4})},
                                       {kMotive, 1511, kGroup, 1511, frame}});
  for (const char* options : {"", "--skip-bad"}) {
    const Dumped d = Dump(capture, options);
    EXPECT_EQ(d.exit_code, 0) << options << d.err;
    ASSERT_EQ(d.lines.size(), 3u) << options;
    for (const auto& j : d.lines) EXPECT_EQ(j["type"], "frame");
    EXPECT_EQ(std::count(d.err.begin(), d.err.end(), '\n'), 3) << d.err;  // 2 warnings, summary
    EXPECT_NE(d.err.find("unknown.pcap: 3 datagrams of message id 57 (first: UDP datagram 2)"),
              std::string::npos)
        << d.err;
    EXPECT_NE(d.err.find("1 datagram of message id 200 (first: UDP datagram 5)"), std::string::npos)
        << d.err;
    EXPECT_NE(d.err.find("3 frames of data, 0 undecodable"), std::string::npos) << d.err;
  }
}

// A message of a known id whose payload does not fit its layout stays an
// error naming the capture and the datagram (a warning and exit 3 with
// --skip-bad).
TEST(MocapDump, AMalformedDiscoveryIsAnError) {
  const auto dir = FreshTempDir("mocap_dump_bad_discovery");
  auto cut = Discovery("NatNetLib", 4);
  cut.resize(4 + 100);
  cut[2] = 100;
  cut[3] = 0;
  const auto capture =
      WritePcap(dir / "cut.pcap", {{kClient, 50001, kBroadcast, 1510, cut},
                                   {kClient, 50001, kBroadcast, 1510, Discovery("NatNetLib", 4)}});
  const Dumped d = Dump(capture);
  EXPECT_EQ(d.exit_code, 2);
  EXPECT_TRUE(d.lines.empty());
  EXPECT_EQ(std::count(d.err.begin(), d.err.end(), '\n'), 1) << d.err;
  EXPECT_NE(d.err.find("cut.pcap: UDP datagram 1 (192.168.1.20:50001 -> 255.255.255.255:1510, "
                       "104 bytes): NatNet discovery: application name"),
            std::string::npos)
      << d.err;
  const Dumped skipped = Dump(capture, "--skip-bad");
  EXPECT_EQ(skipped.exit_code, 3);
  ASSERT_EQ(skipped.lines.size(), 1u);
  EXPECT_EQ(skipped.lines[0]["type"], "discovery");
}

}  // namespace
}  // namespace intman::mocap
