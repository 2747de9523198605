// The NatNet encoder (mocap/natnet_encode.hpp): re-encoding the real Motive
// datagrams gives their bytes back, what it writes at NatNet 4.0 and 4.1
// decodes to what it was given, and so does a message of every other id.
#include "mocap/natnet_encode.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

namespace intman::natnet {
namespace {

std::vector<uint8_t> Datagram(const std::string& name) {
  std::ifstream in(std::string(INTMAN_SOURCE_DIR) + "/tests/data/natnet/" + name, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(NatNetEncode, ReEncodingRealDatagramsGivesTheirBytesBack) {
  const auto frame = Datagram("mocapframe_packet_v3.bin");
  EXPECT_EQ(EncodeFrame(std::get<FrameOfData>(Decode(frame).message), {3, 0, 0, 0}), frame);
  const auto models = Datagram("modeldef_packet_v3.bin");
  EXPECT_EQ(
      EncodeModelDefinitions(std::get<ModelDefinitions>(Decode(models).message), {3, 0, 0, 0}),
      models);
  const auto echo = Datagram("echoresponse_packet_v3.bin");
  EXPECT_EQ(EncodeEchoResponse(std::get<EchoResponse>(Decode(echo).message)), echo);
  // Motive leaves stale bytes after the name's NUL in its 256; the rest is equal.
  const auto info = Datagram("serverinfo_packet_v3.bin");
  const auto again = EncodeServerInfo(std::get<ServerInfo>(Decode(info).message));
  ASSERT_EQ(again.size(), info.size());
  EXPECT_TRUE(std::equal(again.begin(), again.begin() + 4 + 7, info.begin()));  // "Motive\0"
  EXPECT_TRUE(std::equal(again.begin() + 4 + 256, again.end(), info.begin() + 4 + 256));
}

TEST(NatNetEncode, WritesNatNet4FramesAndModelsThatDecodeBack) {
  FrameOfData f = std::get<FrameOfData>(Decode(Datagram("mocapframe_packet_v3.bin")).message);
  Asset a;
  a.id = 4;
  a.rigid_bodies.push_back({11, {1, 2, 3}, {0, 0, 0, 1}, 0.001f, 1});
  a.markers.push_back({12, {4, 5, 6}, 0.02f, 3, 0.0001f});
  f.assets.push_back(a);
  f.precision_timestamp_s = 99;
  f.precision_timestamp_fraction = 5;
  f.force_plates.push_back({3, {{1.0f, 2.0f}, {3.0f}}});
  for (const Version v : {Version{4, 0, 0, 0}, Version{4, 1, 0, 0}}) {
    const auto bytes = EncodeFrame(f, v);
    const auto back = std::get<FrameOfData>(Decode(bytes, v).message);
    EXPECT_EQ(back.frame_number, f.frame_number);
    ASSERT_EQ(back.rigid_bodies.size(), 1u);
    EXPECT_EQ(back.rigid_bodies[0].position.y, f.rigid_bodies[0].position.y);
    EXPECT_EQ(back.labeled_markers.size(), 6u);
    EXPECT_EQ(back.precision_timestamp_s, 99u);
    ASSERT_EQ(back.force_plates.size(), 1u);
    EXPECT_EQ(back.force_plates[0].channels[1][0], 3.0f);
    if (v == Version{4, 1, 0, 0}) {
      ASSERT_EQ(back.assets.size(), 1u);
      EXPECT_EQ(back.assets[0].markers[0].position.z, 6.0f);
    } else {
      EXPECT_TRUE(back.assets.empty());  // 4.0 has no assets
    }
    EXPECT_THROW(Decode(bytes, {3, 0, 0, 0}), NatNetError);
  }
  ModelDefinitions m =
      std::get<ModelDefinitions>(Decode(Datagram("modeldef_packet_v3.bin")).message);
  auto& rb = std::get<RigidBodyDescription>(m.descriptions[0]);
  for (size_t i = 0; i < rb.markers.size(); ++i) rb.markers[i].name = "m" + std::to_string(i);
  for (const Version v : {Version{4, 0, 0, 0}, Version{4, 1, 0, 0}}) {
    const auto back = std::get<ModelDefinitions>(Decode(EncodeModelDefinitions(m, v), v).message);
    ASSERT_EQ(back.descriptions.size(), 3u);
    EXPECT_EQ(std::get<RigidBodyDescription>(back.descriptions[0]).markers[4].name, "m4");
    EXPECT_EQ(std::get<MarkerSetDescription>(back.descriptions[2]).markers[4], "RaceQuad_5");
  }
}

// One message of each id NatNet has that frames and models do not cover:
// written, decoded, written again, the same bytes; and the real connect
// request re-encodes to its bytes.
TEST(NatNetEncode, EveryOtherMessageIdDecodesBackToItsBytes) {
  ConnectRequest hello{"NatNetLib", {4, 1, 0, 0}, {4, 1, 0, 0}, true, Version{4, 0, 0, 0}};
  Discovery looking;
  looking.application = "NatNetLib";
  looking.natnet_version = {4, 0, 0, 0};
  const std::vector<Packet> packets = {
      {MessageId::kConnect, hello},
      {MessageId::kDiscovery, looking},
      {MessageId::kRequest, Text{"FrameRate"}},
      {MessageId::kResponse, Response{"", 0x42f00000, 120.0f}},
      {MessageId::kResponse, Response{"Unrecognized request", {}, {}}},
      {MessageId::kMessageString, Text{"Recording started"}},
      {MessageId::kUnrecognizedRequest, Text{""}},
      {MessageId::kEchoRequest, EchoRequest{77}},
      {MessageId::kRequestModelDef, Empty{}},
      {MessageId::kRequestFrameOfData, Empty{}},
      {MessageId::kDisconnect, Empty{}},
      {MessageId::kKeepAlive, Empty{}},
      {MessageId::kDisconnectByTimeout, Empty{}},
      {static_cast<MessageId>(57), UnknownMessage{57, 3}}};
  for (const Packet& p : packets) {
    const std::vector<uint8_t> bytes = Encode(p, {4, 1, 0, 0});
    const Packet back = Decode(bytes, {4, 1, 0, 0});
    EXPECT_EQ(back.id, p.id) << to_string(p.id);
    EXPECT_EQ(back.message.index(), p.message.index()) << to_string(p.id);
    EXPECT_EQ(Encode(back, {4, 1, 0, 0}), bytes) << to_string(p.id);
  }
  const auto c = std::get<ConnectRequest>(Decode(EncodeConnect(hello)).message);
  EXPECT_EQ(c.application, "NatNetLib");
  EXPECT_EQ(c.bitstream_version, (Version{4, 0, 0, 0}));
  EXPECT_EQ(c.subscribed_data_only, true);
  EXPECT_EQ(std::get<Response>(Decode(EncodeResponse({"", 7, {}})).message).value, 7);
  const auto real = Datagram("connect_packet_v3.bin");
  EXPECT_EQ(EncodeConnect(std::get<ConnectRequest>(Decode(real).message)), real);
}

}  // namespace
}  // namespace intman::natnet
