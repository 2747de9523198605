#include "link_protocol.h"

namespace intman_link {
namespace {

// Little-endian writes and reads, bounds-checked by the callers' lengths.
struct Out {
  uint8_t* p;
  size_t n;
  void U8(uint8_t v) { p[n++] = v; }
  void U16(uint16_t v) {
    U8(static_cast<uint8_t>(v));
    U8(static_cast<uint8_t>(v >> 8));
  }
  void U32(uint32_t v) {
    U16(static_cast<uint16_t>(v));
    U16(static_cast<uint16_t>(v >> 16));
  }
};
struct In {
  const uint8_t* p;
  size_t n;
  uint8_t U8() { return p[n++]; }
  uint16_t U16() {
    const uint16_t lo = U8();
    return static_cast<uint16_t>(lo | static_cast<uint16_t>(U8()) << 8);
  }
  uint32_t U32() {
    const uint32_t lo = U16();
    return lo | static_cast<uint32_t>(U16()) << 16;
  }
};

size_t PayloadSize(const Message& m) {
  switch (m.type) {
    case kSetpoints:
      return 5 + static_cast<size_t>(m.setpoints.count) * 8;
    case kState:
      return 11;
    case kHeartbeat:
      return 2;
    case kPing:
      return 8;
    case kPong:
      return 12;
    case kRoute:
      return 1;
    default:
      return 0;
  }
}

}  // namespace

const char* ToString(DecodeStatus s) {
  switch (s) {
    case kOk:
      return "ok";
    case kEmpty:
      return "empty frame";
    case kTooLong:
      return "frame too long";
    case kBadCobs:
      return "bad COBS encoding";
    case kBadCrc:
      return "CRC mismatch";
    case kBadVersion:
      return "other protocol version";
    case kUnknownType:
      return "unknown message type";
    case kBadLength:
      return "payload length does not fit the type";
    case kBadValue:
      return "field out of range";
  }
  return "unknown status";
}

uint16_t Crc16(const uint8_t* data, size_t size) {
  uint16_t crc = 0xffff;
  for (size_t i = 0; i < size; ++i) {
    crc = static_cast<uint16_t>(crc ^ static_cast<uint16_t>(data[i]) << 8);
    for (int b = 0; b < 8; ++b)
      crc = (crc & 0x8000) ? static_cast<uint16_t>(crc << 1 ^ 0x1021)
                           : static_cast<uint16_t>(crc << 1);
  }
  return crc;
}

size_t CobsEncode(const uint8_t* in, size_t size, uint8_t* out, size_t capacity) {
  // Blocks of up to 254 non-zero bytes, each led by its length + 1; a block
  // shorter than 254 bytes stands for a zero after it (none after the last).
  if (capacity < 1) return 0;
  size_t code_at = 0, n = 1;
  uint8_t code = 1;
  bool open = true;  // a block is waiting for its code byte
  for (size_t i = 0; i < size; ++i) {
    if (in[i] == 0) {
      out[code_at] = code;
      if (n >= capacity) return 0;
      code_at = n++;
      code = 1;
      continue;
    }
    if (n >= capacity) return 0;
    out[n++] = in[i];
    if (++code == 0xff) {  // a full block: no zero after it
      out[code_at] = code;
      if (i + 1 < size) {
        if (n >= capacity) return 0;
        code_at = n++;
        code = 1;
      } else {
        open = false;
      }
    }
  }
  if (open) out[code_at] = code;
  return n;
}

long CobsDecode(const uint8_t* in, size_t size, uint8_t* out, size_t capacity) {
  size_t i = 0, n = 0;
  while (i < size) {
    const uint8_t code = in[i++];
    if (code == 0) return -1;  // no zeros inside a frame
    for (uint8_t k = 1; k < code; ++k) {
      if (i >= size || in[i] == 0 || n >= capacity) return -1;
      out[n++] = in[i++];
    }
    if (code != 0xff && i < size) {  // a zero between blocks
      if (n >= capacity) return -1;
      out[n++] = 0;
    }
  }
  return static_cast<long>(n);
}

size_t Encode(const Message& m, uint8_t* out, size_t capacity) {
  if (m.type == kSetpoints && (m.setpoints.count < 1 || m.setpoints.count > kMaxSetpoints))
    return 0;
  if (m.type == kHeartbeat && m.heartbeat.mode > kEStop) return 0;
  const size_t payload = PayloadSize(m);
  if (payload == 0) return 0;
  uint8_t raw[kMaxMessageSize + 2];
  Out w{raw, 0};
  w.U8(kProtocolVersion);
  w.U8(m.type);
  w.U8(m.robot);
  w.U16(m.sequence);
  switch (m.type) {
    case kSetpoints:
      w.U32(m.setpoints.t0_ms);
      w.U8(m.setpoints.count);
      for (uint8_t i = 0; i < m.setpoints.count; ++i) {
        w.U16(m.setpoints.samples[i].dt_ms);
        w.U32(static_cast<uint32_t>(m.setpoints.samples[i].s_um));
        w.U16(static_cast<uint16_t>(m.setpoints.samples[i].v_mmps));
      }
      break;
    case kState:
      w.U32(m.state.t_ms);
      w.U32(static_cast<uint32_t>(m.state.s_um));
      w.U16(static_cast<uint16_t>(m.state.v_mmps));
      w.U8(m.state.flags);
      break;
    case kHeartbeat:
      w.U8(m.heartbeat.mode);
      w.U8(m.heartbeat.latch);
      break;
    case kPing:
      w.U32(m.ping.nonce);
      w.U32(m.ping.t_host_ms);
      break;
    case kPong:
      w.U32(m.pong.nonce);
      w.U32(m.pong.t_host_ms);
      w.U32(m.pong.t_robot_ms);
      break;
    case kRoute:
      w.U8(m.route.next_lane);
      break;
  }
  w.U16(Crc16(raw, w.n));
  if (capacity < 1) return 0;
  const size_t n = CobsEncode(raw, w.n, out, capacity - 1);
  if (n == 0) return 0;
  out[n] = 0;
  return n + 1;
}

DecodeStatus Decode(const uint8_t* frame, size_t size, Message* out) {
  if (size == 0) return kEmpty;
  if (size > kMaxFrameSize) return kTooLong;
  uint8_t raw[kMaxFrameSize];
  const long n = CobsDecode(frame, size, raw, sizeof(raw));
  if (n < 0) return kBadCobs;
  const size_t len = static_cast<size_t>(n);
  if (len < kHeaderSize + 2) return kBadLength;
  const uint16_t crc = static_cast<uint16_t>(raw[len - 2] | raw[len - 1] << 8);
  if (Crc16(raw, len - 2) != crc) return kBadCrc;
  In r{raw, 0};
  if (r.U8() != kProtocolVersion) return kBadVersion;
  Message m;
  m.type = r.U8();
  m.robot = r.U8();
  m.sequence = r.U16();
  const size_t payload = len - 2 - kHeaderSize;
  switch (m.type) {
    case kSetpoints: {
      if (payload < 5) return kBadLength;
      m.setpoints.t0_ms = r.U32();
      m.setpoints.count = r.U8();
      if (m.setpoints.count < 1 || m.setpoints.count > kMaxSetpoints) return kBadValue;
      if (payload != 5 + static_cast<size_t>(m.setpoints.count) * 8) return kBadLength;
      for (uint8_t i = 0; i < m.setpoints.count; ++i) {
        m.setpoints.samples[i].dt_ms = r.U16();
        m.setpoints.samples[i].s_um = static_cast<int32_t>(r.U32());
        m.setpoints.samples[i].v_mmps = static_cast<int16_t>(r.U16());
      }
      break;
    }
    case kState:
      if (payload != 11) return kBadLength;
      m.state.t_ms = r.U32();
      m.state.s_um = static_cast<int32_t>(r.U32());
      m.state.v_mmps = static_cast<int16_t>(r.U16());
      m.state.flags = r.U8();
      break;
    case kHeartbeat:
      if (payload != 2) return kBadLength;
      m.heartbeat.mode = r.U8();
      m.heartbeat.latch = r.U8();
      if (m.heartbeat.mode > kEStop) return kBadValue;
      break;
    case kPing:
      if (payload != 8) return kBadLength;
      m.ping.nonce = r.U32();
      m.ping.t_host_ms = r.U32();
      break;
    case kPong:
      if (payload != 12) return kBadLength;
      m.pong.nonce = r.U32();
      m.pong.t_host_ms = r.U32();
      m.pong.t_robot_ms = r.U32();
      break;
    case kRoute:
      if (payload != 1) return kBadLength;
      m.route.next_lane = r.U8();
      break;
    default:
      return kUnknownType;
  }
  *out = m;
  return kOk;
}

bool FrameReader::Push(uint8_t byte) {
  if (byte == 0) {
    const bool was_dropping = dropping_;
    overflowed_ = was_dropping;
    size_ = was_dropping ? 0 : fill_;
    fill_ = 0;
    dropping_ = false;
    return true;
  }
  if (dropping_) return false;
  if (fill_ >= sizeof(buffer_)) {
    dropping_ = true;
    return false;
  }
  buffer_[fill_++] = byte;
  return false;
}

}  // namespace intman_link
