// The NatNet decoder (mocap/natnet.hpp) on real Motive 2.1 datagrams
// (tests/data/natnet, values from NaturalPoint's SampleClient), on every
// truncation and on byte corruptions of them, on a NatNet 4.1 frame written
// here field by field, and on every other message id of NatNet 3.0 to 4.1
// written here from NatNetTypes.h's layouts (sSender, sSender_Server,
// sConnectionOptions, the echo stamps, NUL-terminated strings).
#include "mocap/natnet.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>

#include "mocap/natnet_json.hpp"

namespace intman::natnet {
namespace {

std::vector<uint8_t> Datagram(const std::string& name) {
  std::ifstream in(std::string(INTMAN_SOURCE_DIR) + "/tests/data/natnet/" + name, std::ios::binary);
  EXPECT_TRUE(in) << name;
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

const char* kPackets[] = {"mocapframe_packet_v3.bin",  "serverinfo_packet_v3.bin",
                          "modeldef_packet_v3.bin",    "connect_packet_v3.bin",
                          "echorequest_packet_v3.bin", "echoresponse_packet_v3.bin"};

// The expected values are SampleClient's, printed to 7 significant digits.
#define EXPECT_PRINTED(value, printed) EXPECT_NEAR(value, printed, 1e-6 * std::abs(printed) + 1e-12)

void ExpectVec(const Vec3& v, double x, double y, double z) {
  EXPECT_PRINTED(v.x, x);
  EXPECT_PRINTED(v.y, y);
  EXPECT_PRINTED(v.z, z);
}

TEST(NatNet, DecodesARealFrameOfData) {
  const Packet p = Decode(Datagram("mocapframe_packet_v3.bin"), Version{3, 0, 0, 0});
  ASSERT_EQ(p.id, MessageId::kFrameOfData);
  const auto& f = std::get<FrameOfData>(p.message);
  EXPECT_EQ(f.frame_number, 162734u);
  EXPECT_TRUE(f.marker_sets.empty());
  ASSERT_EQ(f.other_markers.size(), 5u);
  ExpectVec(f.other_markers[0], 0.1272162, 1.5050275, -0.8858284);
  ExpectVec(f.other_markers[4], 0.3213989, 1.4146513, -0.7529538);
  ASSERT_EQ(f.rigid_bodies.size(), 1u);
  const RigidBody& b = f.rigid_bodies[0];
  EXPECT_EQ(b.id, 2);
  ExpectVec(b.position, 0.1744466, 1.4471314, -0.7343040);
  EXPECT_PRINTED(b.orientation.x, -0.05459423);
  EXPECT_PRINTED(b.orientation.y, 0.5099482);
  EXPECT_PRINTED(b.orientation.z, 0.04370357);
  EXPECT_PRINTED(b.orientation.w, -0.8573577);
  EXPECT_PRINTED(b.mean_error, 0.0005152203);
  EXPECT_TRUE(b.tracking_valid());
  EXPECT_TRUE(f.skeletons.empty());
  ASSERT_EQ(f.labeled_markers.size(), 6u);
  const LabeledMarker& m0 = f.labeled_markers[0];
  EXPECT_EQ(m0.model_id(), 2);
  EXPECT_EQ(m0.marker_id(), 1);
  ExpectVec(m0.position, 0.1272162, 1.5050275, -0.8858284);
  EXPECT_PRINTED(m0.size, 0.02143982);
  EXPECT_EQ(m0.params, 10);
  EXPECT_PRINTED(m0.residual, 0.0002074828);
  const LabeledMarker& m5 = f.labeled_markers[5];
  EXPECT_EQ(m5.model_id(), 0);
  EXPECT_EQ(m5.marker_id(), 50007);
  ExpectVec(m5.position, 0.1708117, 1.5076591, -0.8402346);
  EXPECT_PRINTED(m5.size, 0.02015734);
  EXPECT_EQ(m5.params, 18);
  EXPECT_PRINTED(m5.residual, 0.0005593782);
  EXPECT_TRUE(f.force_plates.empty());
  EXPECT_TRUE(f.devices.empty());
  EXPECT_EQ(f.timecode, 0u);
  EXPECT_EQ(f.timecode_subframe, 0u);
  EXPECT_NEAR(f.timestamp_s, 1356.117, 1e-3);
  EXPECT_EQ(f.mid_exposure_ticks, 1416497730518u);
  EXPECT_EQ(f.data_received_ticks, 1416497745808u);
  EXPECT_EQ(f.transmit_ticks, 1416497748722u);
  EXPECT_FALSE(f.precision_timestamp_s.has_value());  // NatNet 4 only
  EXPECT_EQ(f.params, 0);
  EXPECT_FALSE(f.recording());
  EXPECT_FALSE(f.models_changed());
}

TEST(NatNet, DecodesRealServerInfo) {
  const Packet p = Decode(Datagram("serverinfo_packet_v3.bin"));
  ASSERT_EQ(p.id, MessageId::kServerInfo);
  const auto& s = std::get<ServerInfo>(p.message);
  EXPECT_EQ(s.application, "Motive");  // its 256 bytes hold stale bytes after the NUL
  EXPECT_EQ(s.application_version.str(), "2.1.0.0");
  EXPECT_EQ(s.natnet_version.str(), "3.0.0.0");
  EXPECT_EQ(s.clock_frequency_hz, 3312787u);
  EXPECT_EQ(s.data_port, 1511);
  EXPECT_EQ(s.multicast, true);
  ASSERT_TRUE(s.multicast_group.has_value());
  EXPECT_EQ(*s.multicast_group, (std::array<uint8_t, 4>{239, 255, 42, 99}));
}

TEST(NatNet, DecodesRealModelDefinitions) {
  const Packet p = Decode(Datagram("modeldef_packet_v3.bin"), Version{3, 0, 0, 0});
  ASSERT_EQ(p.id, MessageId::kModelDef);
  const auto& d = std::get<ModelDefinitions>(p.message).descriptions;
  ASSERT_EQ(d.size(), 3u);
  const auto& rb = std::get<RigidBodyDescription>(d[0]);
  EXPECT_EQ(rb.name, "RaceQuad");
  EXPECT_EQ(rb.id, 2);
  EXPECT_EQ(rb.parent_id, -1);
  ExpectVec(rb.offset, 0, 0, 0);
  ASSERT_EQ(rb.markers.size(), 5u);
  ExpectVec(rb.markers[0].offset, 0.16115899, 0.0350516, -0.0321813);
  const auto& quad = std::get<MarkerSetDescription>(d[1]);
  EXPECT_EQ(quad.name, "RaceQuad");
  EXPECT_EQ(quad.markers,
            (std::vector<std::string>{"Marker1", "Marker2", "Marker3", "Marker4", "Marker5"}));
  const auto& all = std::get<MarkerSetDescription>(d[2]);
  EXPECT_EQ(all.name, "all");
  EXPECT_EQ(all.markers, (std::vector<std::string>{"RaceQuad_1", "RaceQuad_2", "RaceQuad_3",
                                                   "RaceQuad_4", "RaceQuad_5"}));
}

TEST(NatNet, DecodesARealConnectRequestAndEchoPair) {
  const Packet c = Decode(Datagram("connect_packet_v3.bin"));
  ASSERT_EQ(c.id, MessageId::kConnect);
  const auto& connect = std::get<ConnectRequest>(c.message);
  EXPECT_EQ(connect.application, "NatNetLib");
  EXPECT_EQ(connect.natnet_version.str(), "3.0.0.0");
  const Packet rq = Decode(Datagram("echorequest_packet_v3.bin"));
  ASSERT_EQ(rq.id, MessageId::kEchoRequest);
  const Packet rs = Decode(Datagram("echoresponse_packet_v3.bin"));
  ASSERT_EQ(rs.id, MessageId::kEchoResponse);
  const auto& response = std::get<EchoResponse>(rs.message);
  EXPECT_EQ(response.client_time, std::get<EchoRequest>(rq.message).client_time);
  EXPECT_GT(response.server_time, 0u);
}

// Every shorter copy of every datagram, with its header's size as captured
// and with the size cut to match: an error each time, never a crash or a
// read past the buffer (the sanitizer build checks the reads).
TEST(NatNet, EveryTruncationIsAnError) {
  int checked = 0;
  for (const char* name : kPackets) {
    const std::vector<uint8_t> full = Datagram(name);
    for (size_t n = 0; n < full.size(); ++n) {
      std::vector<uint8_t> cut(full.begin(), full.begin() + static_cast<long>(n));
      EXPECT_THROW(Decode(cut), NatNetError) << name << " cut to " << n;
      if (n >= 4) {
        const auto size = static_cast<uint16_t>(n - 4);
        std::memcpy(cut.data() + 2, &size, 2);
        EXPECT_THROW(Decode(cut), NatNetError) << name << " cut to " << n << ", size fixed";
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 1100);
}

// Every byte of every datagram flipped in three ways: it decodes or it is a
// NatNetError, nothing else.
TEST(NatNet, CorruptedBytesDecodeOrGiveAnError) {
  int errors = 0, decoded = 0;
  for (const char* name : kPackets) {
    const std::vector<uint8_t> full = Datagram(name);
    for (size_t i = 0; i < full.size(); ++i)
      for (uint8_t mask : {uint8_t{0xff}, uint8_t{0x01}, uint8_t{0x80}}) {
        std::vector<uint8_t> bad = full;
        bad[i] ^= mask;
        try {
          Decode(bad);
          ++decoded;
        } catch (const NatNetError& e) {
          ++errors;
          EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
        }
      }
  }
  EXPECT_GT(errors, 200);    // counts, sizes and NULs hit by the flips
  EXPECT_GT(decoded, 1000);  // values (floats, ids, stamps) that any bytes may hold
}

TEST(NatNet, AFrameReadAtTheWrongVersionIsAnError) {
  const std::vector<uint8_t> frame = Datagram("mocapframe_packet_v3.bin");
  EXPECT_THROW(Decode(frame, Version{4, 0, 0, 0}), NatNetError);
  try {
    Decode(frame, Version{2, 9, 0, 0});
    FAIL() << "NatNet 2.9 decoded";
  } catch (const NatNetError& e) {
    EXPECT_NE(std::string(e.what()).find("NatNet 2.9.0.0 is not supported"), std::string::npos)
        << e.what();
  }
}

// A NatNet 4.1 frame: byte counts after every section's count, assets, and
// the precision timestamp.
class Writer {
 public:
  template <typename T>
  Writer& Put(T v) {
    const auto* p = reinterpret_cast<const uint8_t*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(T));
    return *this;
  }
  std::vector<uint8_t> bytes;
};

std::vector<uint8_t> Frame41() {
  Writer w;
  w.Put<uint32_t>(77);                 // frame number
  w.Put<int32_t>(0).Put<int32_t>(0);   // marker sets, bytes
  w.Put<int32_t>(0).Put<int32_t>(0);   // unlabelled markers, bytes
  w.Put<int32_t>(1).Put<int32_t>(38);  // rigid bodies, bytes
  w.Put<int32_t>(5).Put(1.0f).Put(2.0f).Put(3.0f);
  w.Put(0.0f).Put(0.0f).Put(0.0f).Put(1.0f).Put(0.001f).Put<int16_t>(1);
  w.Put<int32_t>(0).Put<int32_t>(0);        // skeletons, bytes
  w.Put<int32_t>(1).Put<int32_t>(12 + 38);  // assets, bytes
  w.Put<int32_t>(9).Put<int32_t>(1);        // asset 9, one rigid body
  w.Put<int32_t>(3).Put(0.5f).Put(0.5f).Put(0.5f);
  w.Put(0.0f).Put(0.0f).Put(0.0f).Put(1.0f).Put(0.002f).Put<int16_t>(0);
  w.Put<int32_t>(0);                              // asset markers
  w.Put<int32_t>(0).Put<int32_t>(0);              // labelled markers, bytes
  w.Put<int32_t>(0).Put<int32_t>(0);              // force plates, bytes
  w.Put<int32_t>(0).Put<int32_t>(0);              // devices, bytes
  w.Put<uint32_t>(0).Put<uint32_t>(0).Put(12.5);  // timecode, subframe, timestamp
  w.Put<uint64_t>(100).Put<uint64_t>(200).Put<uint64_t>(300);
  w.Put<uint32_t>(45).Put<uint32_t>(1u << 31);  // precision timestamp
  w.Put<int16_t>(2).Put<int32_t>(0);            // params, end tag
  Writer d;
  d.Put<uint16_t>(7).Put(static_cast<uint16_t>(w.bytes.size()));
  d.bytes.insert(d.bytes.end(), w.bytes.begin(), w.bytes.end());
  return d.bytes;
}

TEST(NatNet, DecodesANatNet41Frame) {
  const std::vector<uint8_t> bytes = Frame41();
  const auto f = std::get<FrameOfData>(Decode(bytes, Version{4, 1, 0, 0}).message);
  EXPECT_EQ(f.frame_number, 77u);
  ASSERT_EQ(f.rigid_bodies.size(), 1u);
  EXPECT_EQ(f.rigid_bodies[0].id, 5);
  ExpectVec(f.rigid_bodies[0].position, 1, 2, 3);
  ASSERT_EQ(f.assets.size(), 1u);
  EXPECT_EQ(f.assets[0].id, 9);
  ASSERT_EQ(f.assets[0].rigid_bodies.size(), 1u);
  EXPECT_EQ(f.assets[0].rigid_bodies[0].id, 3);
  EXPECT_EQ(f.precision_timestamp_s, 45u);
  EXPECT_TRUE(f.models_changed());
  // The same bytes are not a 3.0 frame; and a wrong byte count is an error.
  EXPECT_THROW(Decode(bytes, Version{3, 0, 0, 0}), NatNetError);
  std::vector<uint8_t> wrong = bytes;
  wrong[4 + 4 + 8 + 8 + 4] = 37;  // the rigid-body section's byte count
  EXPECT_THROW(Decode(wrong, Version{4, 1, 0, 0}), NatNetError);
}

// A datagram: the header (id, payload size) and the payload.
std::vector<uint8_t> Message(uint16_t id, const std::vector<uint8_t>& payload) {
  Writer d;
  d.Put(id).Put(static_cast<uint16_t>(payload.size()));
  d.bytes.insert(d.bytes.end(), payload.begin(), payload.end());
  return d.bytes;
}

// sSender: the name in a 256-byte field, the application's version, the
// NatNet version; stale bytes after the NUL, as Motive leaves them.
Writer& Sender(Writer& w, const std::string& name, std::array<uint8_t, 4> app,
               std::array<uint8_t, 4> natnet) {
  std::vector<uint8_t> field(256, 0x5a);
  std::memcpy(field.data(), name.c_str(), name.size() + 1);
  w.bytes.insert(w.bytes.end(), field.begin(), field.end());
  for (uint8_t b : app) w.Put(b);
  for (uint8_t b : natnet) w.Put(b);
  return w;
}

// A NUL-terminated string.
std::vector<uint8_t> CText(const std::string& text) {
  std::vector<uint8_t> bytes(text.begin(), text.end());
  bytes.push_back(0);
  return bytes;
}

TEST(NatNet, DecodesTheSenderMessagesFromTheirLayout) {
  Writer connect;  // a NatNet 4.1 client: the sender, then sConnectionOptions
  Sender(connect, "NatNetLib", {4, 1, 0, 0}, {4, 1, 0, 0}).Put<uint8_t>(1);
  connect.Put<uint8_t>(4).Put<uint8_t>(0).Put<uint8_t>(0).Put<uint8_t>(0);
  const Packet c = Decode(Message(0, connect.bytes));
  ASSERT_EQ(c.id, MessageId::kConnect);
  const auto& cr = std::get<ConnectRequest>(c.message);
  EXPECT_EQ(cr.application, "NatNetLib");
  EXPECT_EQ(cr.application_version.str(), "4.1.0.0");
  EXPECT_EQ(cr.natnet_version.str(), "4.1.0.0");
  EXPECT_EQ(cr.subscribed_data_only, true);
  EXPECT_EQ(cr.bitstream_version, (Version{4, 0, 0, 0}));

  Writer discovery;  // a client looking for servers: the same sender
  Sender(discovery, "NatNetLib", {4, 0, 0, 0}, {4, 0, 0, 0});
  const Packet d = Decode(Message(14, discovery.bytes));
  ASSERT_EQ(d.id, MessageId::kDiscovery);
  const auto& dr = std::get<Discovery>(d.message);
  EXPECT_EQ(dr.application, "NatNetLib");
  EXPECT_EQ(dr.natnet_version.str(), "4.0.0.0");
  EXPECT_FALSE(dr.subscribed_data_only.has_value());

  Writer info;  // sSender_Server of a NatNet 4.1 Motive
  Sender(info, "Motive", {3, 1, 0, 0}, {4, 1, 0, 0}).Put<uint64_t>(10000000);
  info.Put<uint16_t>(1511).Put<uint8_t>(0);
  for (uint8_t b : {239, 255, 42, 99}) info.Put(b);
  const auto s = std::get<ServerInfo>(Decode(Message(1, info.bytes)).message);
  EXPECT_EQ(s.application, "Motive");
  EXPECT_EQ(s.natnet_version.str(), "4.1.0.0");
  EXPECT_EQ(s.clock_frequency_hz, 10000000u);
  EXPECT_EQ(s.data_port, 1511);
  EXPECT_EQ(s.multicast, false);
}

TEST(NatNet, DecodesTheCommandMessagesFromTheirLayout) {
  EXPECT_EQ(std::get<Text>(Decode(Message(2, CText("FrameRate"))).message).text, "FrameRate");
  EXPECT_EQ(std::get<Text>(Decode(Message(8, CText("Recording"))).message).text, "Recording");
  EXPECT_EQ(std::get<Text>(Decode(Message(100, {})).message).text, "");
  Writer rate;  // a 4-byte response: FrameRate's float
  rate.Put(120.0f);
  const auto r = std::get<Response>(Decode(Message(3, rate.bytes)).message);
  EXPECT_EQ(r.value_as_float, 120.0f);
  EXPECT_EQ(r.value, 0x42f00000);
  EXPECT_EQ(std::get<Response>(Decode(Message(3, CText("OK"))).message).text, "OK");
  Writer stamp;
  stamp.Put<uint64_t>(0x1122334455667788);
  EXPECT_EQ(std::get<EchoRequest>(Decode(Message(12, stamp.bytes)).message).client_time,
            0x1122334455667788u);
  stamp.Put<uint64_t>(42);
  const auto e = std::get<EchoResponse>(Decode(Message(13, stamp.bytes)).message);
  EXPECT_EQ(e.client_time, 0x1122334455667788u);
  EXPECT_EQ(e.server_time, 42u);
  for (uint16_t id : {4, 6, 9, 10, 11}) {
    const Packet p = Decode(Message(id, {}));
    EXPECT_EQ(static_cast<uint16_t>(p.id), id);
    EXPECT_TRUE(std::holds_alternative<Empty>(p.message)) << id;
  }
  Writer none;  // model definitions with no description
  none.Put<int32_t>(0);
  EXPECT_TRUE(
      std::get<ModelDefinitions>(Decode(Message(5, none.bytes)).message).descriptions.empty());
}

// Each message id's JSON "type", as `intman mocap dump` prints it.
TEST(NatNet, EveryMessageIdHasItsJsonType) {
  const std::map<uint16_t, std::string> types = {{0, "connect"},
                                                 {1, "server_info"},
                                                 {2, "request"},
                                                 {3, "response"},
                                                 {4, "model_definitions_request"},
                                                 {5, "model_definitions"},
                                                 {6, "frame_request"},
                                                 {7, "frame"},
                                                 {8, "message_string"},
                                                 {9, "disconnect"},
                                                 {10, "keep_alive"},
                                                 {11, "disconnect_by_timeout"},
                                                 {12, "echo_request"},
                                                 {13, "echo_response"},
                                                 {14, "discovery"},
                                                 {100, "unrecognized_request"}};
  for (uint16_t id = 0; id < 300; ++id) {
    const auto it = types.find(id);
    EXPECT_EQ(IsMessageId(id), it != types.end()) << id;
    EXPECT_EQ(MessageType(static_cast<MessageId>(id)), it != types.end() ? it->second : "unknown");
  }
  Writer discovery;
  Sender(discovery, "NatNetLib", {4, 0, 0, 0}, {4, 0, 0, 0});
  const auto j = ToJson(Decode(Message(14, discovery.bytes)));
  EXPECT_EQ(j["type"], "discovery");
  EXPECT_EQ(j["application"], "NatNetLib");
  EXPECT_EQ(j["natnet_version"], "4.0.0.0");
  EXPECT_EQ(ToJson(Decode(Message(8, CText("hi"))))["text"], "hi");
  EXPECT_EQ(ToJson(Decode(Message(10, {})))["type"], "keep_alive");
}

// An id NatNet does not have, in a header that matches its datagram: an
// UnknownMessage, not an error; a header that does not match stays one.
TEST(NatNet, AnIdNatNetDoesNotHaveIsAnUnknownMessage) {
  const Packet p = Decode(Message(57, {1, 2, 3}));
  EXPECT_EQ(static_cast<uint16_t>(p.id), 57);
  const auto& u = std::get<UnknownMessage>(p.message);
  EXPECT_EQ(u.id, 57);
  EXPECT_EQ(u.payload_bytes, 3u);
  EXPECT_EQ(ToJson(p)["type"], "unknown");
  std::vector<uint8_t> lying = Message(57, {1, 2, 3});
  lying.push_back(0);
  EXPECT_THROW(Decode(lying), NatNetError);
  lying.resize(5);
  EXPECT_THROW(Decode(lying), NatNetError);
}

// Malformed payloads of the new ids are errors, like those of the others:
// every truncation of a discovery, echo stamps of the wrong size.
TEST(NatNet, MalformedDiscoveriesAndEchoesAreErrors) {
  Writer discovery;
  Sender(discovery, "NatNetLib", {4, 0, 0, 0}, {4, 0, 0, 0});
  for (size_t n = 0; n < discovery.bytes.size(); ++n)
    EXPECT_THROW(Decode(Message(14, {discovery.bytes.begin(), discovery.bytes.begin() + n})),
                 NatNetError)
        << n;
  std::vector<uint8_t> no_nul(264, 'a');  // a name that fills its 256 bytes
  EXPECT_THROW(Decode(Message(14, no_nul)), NatNetError);
  EXPECT_THROW(Decode(Message(12, std::vector<uint8_t>(9))), NatNetError);
  EXPECT_THROW(Decode(Message(13, std::vector<uint8_t>(12))), NatNetError);
}

}  // namespace
}  // namespace intman::natnet
