// Packet captures (mocap/pcap_capture.hpp) and `intman mocap dump`: the real
// NatNet datagrams of tests/data/natnet written into a pcap file with
// libpcap, Ethernet/IPv4/UDP around them as Motive sends them (server info
// on the command port, frames to the multicast group), with an ARP packet and
// a datagram the snap length cut short among them.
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

}  // namespace
}  // namespace intman::mocap
