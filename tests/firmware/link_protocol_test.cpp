// The robot link (firmware/link/link_protocol.h) on the host: CRC-16 and COBS
// against their published check values, every message type through Encode and
// Decode, every single-byte corruption of encoded frames rejected, and a
// byte stream with noise, a lost byte and an overlong frame split at the
// delimiters.
#include "link_protocol.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

namespace intman_link {
namespace {

std::vector<uint8_t> Cobs(std::vector<uint8_t> in) {
  std::vector<uint8_t> out(in.size() + in.size() / 254 + 2);
  out.resize(CobsEncode(in.data(), in.size(), out.data(), out.size()));
  return out;
}

TEST(LinkProtocol, Crc16IsCcittFalse) {
  const char* check = "123456789";  // the catalogue's check value
  EXPECT_EQ(Crc16(reinterpret_cast<const uint8_t*>(check), 9), 0x29b1);
  EXPECT_EQ(Crc16(nullptr, 0), 0xffff);
}

TEST(LinkProtocol, CobsMatchesThePublishedExamples) {
  using B = std::vector<uint8_t>;
  EXPECT_EQ(Cobs({0x00}), (B{0x01, 0x01}));
  EXPECT_EQ(Cobs({0x00, 0x00}), (B{0x01, 0x01, 0x01}));
  EXPECT_EQ(Cobs({0x00, 0x11, 0x00}), (B{0x01, 0x02, 0x11, 0x01}));
  EXPECT_EQ(Cobs({0x11, 0x22, 0x00, 0x33}), (B{0x03, 0x11, 0x22, 0x02, 0x33}));
  EXPECT_EQ(Cobs({0x11, 0x22, 0x33, 0x44}), (B{0x05, 0x11, 0x22, 0x33, 0x44}));
  EXPECT_EQ(Cobs({0x11, 0x00, 0x00, 0x00}), (B{0x02, 0x11, 0x01, 0x01, 0x01}));
  B run(254), run_encoded{0xff};
  for (int i = 0; i < 254; ++i) run[static_cast<size_t>(i)] = static_cast<uint8_t>(i + 1);
  run_encoded.insert(run_encoded.end(), run.begin(), run.end());
  EXPECT_EQ(Cobs(run), run_encoded);  // 01 .. FE: one full block, nothing after
  B run0 = run;
  run0.insert(run0.begin(), 0x00);
  B run0_encoded{0x01, 0xff};
  run0_encoded.insert(run0_encoded.end(), run.begin(), run.end());
  EXPECT_EQ(Cobs(run0), run0_encoded);
  B run255(255);
  for (int i = 0; i < 255; ++i) run255[static_cast<size_t>(i)] = static_cast<uint8_t>(i + 1);
  const B enc255 = Cobs(run255);  // 01 .. FF: FF 01 .. FE, then 02 FF
  ASSERT_EQ(enc255.size(), 257u);
  EXPECT_EQ(enc255[255], 0x02);
  EXPECT_EQ(enc255[256], 0xff);
  // Decoding undoes every one of them.
  for (const B& in : {B{0x00}, B{0x11, 0x00, 0x00, 0x00}, run, run0, run255, B{}}) {
    const B enc = Cobs(in);
    B back(in.size() + 1);
    const long n = CobsDecode(enc.data(), enc.size(), back.data(), back.size());
    ASSERT_EQ(n, static_cast<long>(in.size()));
    back.resize(static_cast<size_t>(n));
    EXPECT_EQ(back, in);
  }
  const B bad{0x05, 0x11, 0x22};  // a block longer than the frame
  B out(8);
  EXPECT_EQ(CobsDecode(bad.data(), bad.size(), out.data(), out.size()), -1);
}

Message Random(std::mt19937& rng, uint8_t type) {
  std::uniform_int_distribution<uint32_t> any;
  Message m;
  std::memset(&m, 0, sizeof(m));
  m.type = type;
  m.robot = static_cast<uint8_t>(any(rng));
  m.sequence = static_cast<uint16_t>(any(rng));
  switch (type) {
    case kSetpoints:
      m.setpoints.t0_ms = any(rng);
      m.setpoints.count = static_cast<uint8_t>(1 + any(rng) % kMaxSetpoints);
      for (int i = 0; i < m.setpoints.count; ++i)
        m.setpoints.samples[i] = {static_cast<uint16_t>(any(rng)), static_cast<int32_t>(any(rng)),
                                  static_cast<int16_t>(any(rng))};
      break;
    case kState:
      m.state = {any(rng), static_cast<int32_t>(any(rng)), static_cast<int16_t>(any(rng)),
                 static_cast<uint8_t>(any(rng))};
      break;
    case kHeartbeat:
      m.heartbeat = {static_cast<uint8_t>(any(rng) % 3), static_cast<uint8_t>(any(rng) % 2)};
      break;
    case kPing:
      m.ping = {any(rng), any(rng)};
      break;
    case kPong:
      m.pong = {any(rng), any(rng), any(rng)};
      break;
    case kRoute:
      m.route = {static_cast<uint8_t>(any(rng))};
      break;
  }
  return m;
}

void ExpectSame(const Message& a, const Message& b) {
  ASSERT_EQ(a.type, b.type);
  EXPECT_EQ(a.robot, b.robot);
  EXPECT_EQ(a.sequence, b.sequence);
  switch (a.type) {
    case kSetpoints:
      ASSERT_EQ(a.setpoints.count, b.setpoints.count);
      EXPECT_EQ(a.setpoints.t0_ms, b.setpoints.t0_ms);
      for (int i = 0; i < a.setpoints.count; ++i) {
        EXPECT_EQ(a.setpoints.samples[i].dt_ms, b.setpoints.samples[i].dt_ms);
        EXPECT_EQ(a.setpoints.samples[i].s_um, b.setpoints.samples[i].s_um);
        EXPECT_EQ(a.setpoints.samples[i].v_mmps, b.setpoints.samples[i].v_mmps);
      }
      break;
    case kState:
      EXPECT_EQ(a.state.t_ms, b.state.t_ms);
      EXPECT_EQ(a.state.s_um, b.state.s_um);
      EXPECT_EQ(a.state.v_mmps, b.state.v_mmps);
      EXPECT_EQ(a.state.flags, b.state.flags);
      break;
    case kHeartbeat:
      EXPECT_EQ(a.heartbeat.mode, b.heartbeat.mode);
      EXPECT_EQ(a.heartbeat.latch, b.heartbeat.latch);
      break;
    case kPing:
      EXPECT_EQ(a.ping.nonce, b.ping.nonce);
      EXPECT_EQ(a.ping.t_host_ms, b.ping.t_host_ms);
      break;
    case kPong:
      EXPECT_EQ(a.pong.nonce, b.pong.nonce);
      EXPECT_EQ(a.pong.t_host_ms, b.pong.t_host_ms);
      EXPECT_EQ(a.pong.t_robot_ms, b.pong.t_robot_ms);
      break;
    case kRoute:
      EXPECT_EQ(a.route.next_lane, b.route.next_lane);
      break;
  }
}

TEST(LinkProtocol, EveryMessageTypeSurvivesTheRoundTrip) {
  std::mt19937 rng(16);
  for (int trial = 0; trial < 2000; ++trial) {
    const Message m = Random(rng, static_cast<uint8_t>(1 + trial % 6));
    uint8_t frame[kMaxFrameSize];
    const size_t n = Encode(m, frame, sizeof(frame));
    ASSERT_GT(n, 0u);
    ASSERT_LE(n, kMaxFrameSize);
    EXPECT_EQ(frame[n - 1], 0);
    EXPECT_EQ(std::memchr(frame, 0, n - 1), nullptr);  // the delimiter is the only zero
    Message back;
    ASSERT_EQ(Decode(frame, n - 1, &back), kOk) << ToString(Decode(frame, n - 1, &back));
    ExpectSame(m, back);
  }
}

TEST(LinkProtocol, EverySingleByteCorruptionIsRejected) {
  std::mt19937 rng(3);
  int checked = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const Message m = Random(rng, static_cast<uint8_t>(1 + trial % 6));
    uint8_t frame[kMaxFrameSize];
    const size_t n = Encode(m, frame, sizeof(frame)) - 1;  // without the delimiter
    for (size_t i = 0; i < n; ++i)
      for (int v = 1; v < 256; ++v) {
        uint8_t bad[kMaxFrameSize];
        std::memcpy(bad, frame, n);
        bad[i] = static_cast<uint8_t>(bad[i] ^ v);
        Message out;
        EXPECT_NE(Decode(bad, n, &out), kOk) << "byte " << i << " ^ " << v;
        ++checked;
      }
  }
  EXPECT_GT(checked, 100000);
}

TEST(LinkProtocol, RefusesWhatDoesNotFit) {
  Message m;
  std::memset(&m, 0, sizeof(m));
  uint8_t frame[kMaxFrameSize];
  m.type = kSetpoints;
  m.setpoints.count = 0;
  EXPECT_EQ(Encode(m, frame, sizeof(frame)), 0u);
  m.setpoints.count = kMaxSetpoints + 1;
  EXPECT_EQ(Encode(m, frame, sizeof(frame)), 0u);
  m.type = 77;
  EXPECT_EQ(Encode(m, frame, sizeof(frame)), 0u);
  m.type = kPing;
  EXPECT_EQ(Encode(m, frame, 5), 0u);  // too small a buffer
  Message out;
  EXPECT_EQ(Decode(frame, 0, &out), kEmpty);
  uint8_t junk[kMaxFrameSize + 1];
  std::memset(junk, 1, sizeof(junk));
  EXPECT_EQ(Decode(junk, sizeof(junk), &out), kTooLong);
}

TEST(LinkProtocol, TheFrameReaderFindsEachMessageInANoisyStream) {
  std::mt19937 rng(5);
  std::vector<uint8_t> stream{0x13, 0x37};  // joined mid-frame
  std::vector<size_t> starts;
  for (int i = 0; i < 40; ++i) {
    const Message m = Random(rng, static_cast<uint8_t>(1 + i % 6));
    uint8_t frame[kMaxFrameSize];
    const size_t n = Encode(m, frame, sizeof(frame));
    stream.push_back(0);
    starts.push_back(stream.size());
    stream.insert(stream.end(), frame, frame + n);
  }
  // A long burst of noise without a zero inside frame 20, and a lost byte in
  // frame 5 (the later change first, so that the offsets hold).
  stream.insert(stream.begin() + static_cast<long>(starts[20] + 2), 300, 0x55);
  stream.erase(stream.begin() + static_cast<long>(starts[5] + 3));
  FrameReader reader;
  int ok = 0, bad = 0, overflows = 0;
  for (uint8_t byte : stream) {
    if (!reader.Push(byte)) continue;
    if (reader.overflowed()) {
      ++overflows;
      continue;
    }
    Message m;
    const DecodeStatus s = Decode(reader.frame(), reader.size(), &m);
    if (s == kOk)
      ++ok;
    else if (s != kEmpty)
      ++bad;
  }
  EXPECT_EQ(overflows, 1);  // the frame the noise landed in
  EXPECT_EQ(bad, 2);        // the start it joined in and the one that lost a byte
  EXPECT_EQ(ok, 40 - 2);    // every other message
}

}  // namespace
}  // namespace intman_link
