#pragma once
// The robot link: the messages between the PC and a lab robot (a Pololu 3pi+
// behind an XBee S6B in transparent mode, which writes each UDP datagram to
// the robot's UART). Shared by the PC (src/) and the robot's firmware, so it
// is portable C++14 without the standard library, exceptions or the heap:
// avr-g++ 5.4 for the ATmega32U4 compiles it as it is (tests/firmware/avr_build.cmake).
//
// A message is a header and a payload, little-endian:
//   version (1), type (1), robot id (1), sequence number (2), payload.
// On the wire it is followed by its CRC-16/CCITT-FALSE (2 bytes, little-endian),
// COBS-encoded, and ended by a 0x00 byte, so that a receiver that joins
// mid-stream or loses bytes finds the next message at the next 0x00.
//
// Units on the wire are integers: lane coordinate s in micrometres, speed in
// mm/s, times in milliseconds of the sender's clock.
#include <stddef.h>
#include <stdint.h>

namespace intman_link {

const uint8_t kProtocolVersion = 1;
const uint8_t kMaxSetpoints = 8;  // samples in one setpoints message
const size_t kHeaderSize = 5;
const size_t kMaxMessageSize = kHeaderSize + 5 + kMaxSetpoints * 8;  // the setpoints message
// COBS adds one byte per 254 and one more; then the CRC and the delimiter.
const size_t kMaxFrameSize = kMaxMessageSize + 2 + (kMaxMessageSize + 2) / 254 + 1 + 1;

enum MessageType {
  kSetpoints = 1,  // PC -> robot: a short horizon of its trajectory
  kState = 2,      // robot -> PC: where it is by its odometry, and its status
  kHeartbeat = 3,  // PC -> robot: run, hold or e-stop
  kPing = 4,       // PC -> robot: for the round trip and the clock offset
  kPong = 5,       // robot -> PC: the ping answered with the robot's clock
  kRoute = 6,      // PC -> robot: which lane to take at the next branch of the perimeter ring
};

enum Mode {
  kRun = 0,    // follow the setpoints
  kHold = 1,   // brake to a stop and stay
  kEStop = 2,  // stop now; with latch, stay stopped until power-cycled
};

// One sample of the trajectory: at t0 + dt the robot should be at s with speed v.
struct Setpoint {
  uint16_t dt_ms;
  int32_t s_um;
  int16_t v_mmps;
};
struct Setpoints {
  uint32_t t0_ms;  // the robot's clock (the PC maps its own with the offset ping/pong measure)
  uint8_t count;   // 1 .. kMaxSetpoints
  Setpoint samples[kMaxSetpoints];
};
// Status bits of State::flags.
const uint8_t kStatusHolding = 0x01;
const uint8_t kStatusEStop = 0x02;         // stopped by an e-stop
const uint8_t kStatusEStopLatched = 0x04;  // and stays so
const uint8_t kStatusLinkTimeout = 0x08;   // its watchdog stopped it: no message in time
const uint8_t kStatusNoSetpoints = 0x10;   // its horizon ran out
struct State {
  uint32_t t_ms;  // the robot's clock
  int32_t s_um;
  int16_t v_mmps;
  uint8_t flags;
};
struct Heartbeat {
  uint8_t mode;   // Mode
  uint8_t latch;  // with kEStop: latch it
};
struct Ping {
  uint32_t nonce;
  uint32_t t_host_ms;
};
struct Pong {
  uint32_t nonce;
  uint32_t t_host_ms;   // echoed
  uint32_t t_robot_ms;  // the robot's clock when it answered
};

// The lab robots loop: out of the RoI along the perimeter ring and back in on
// a lane the PC chooses. At the ring's branch to that lane's entry the line
// follower turns off; without a route it stays on the ring.
struct Route {
  uint8_t next_lane;  // lane id (1-based); 0: none, stay on the ring
};

struct Message {
  uint8_t type;  // MessageType
  uint8_t robot;
  uint16_t sequence;
  union {
    Setpoints setpoints;
    State state;
    Heartbeat heartbeat;
    Ping ping;
    Pong pong;
    Route route;
  };
};

enum DecodeStatus {
  kOk = 0,
  kEmpty,        // a frame of no bytes (two delimiters in a row)
  kTooLong,      // longer than any message
  kBadCobs,      // not a COBS encoding
  kBadCrc,       // the checksum does not match
  kBadVersion,   // another protocol version
  kUnknownType,  // a type this version does not have
  kBadLength,    // the payload's length does not fit its type
  kBadValue,     // a field out of range (a count, a mode)
};
const char* ToString(DecodeStatus status);

// The message as a frame (COBS, CRC, and the trailing 0x00) into `out`;
// returns its size, or 0 when the message is invalid (a count out of range)
// or `capacity` is too small (kMaxFrameSize always suffices).
size_t Encode(const Message& message, uint8_t* out, size_t capacity);
// One frame, without its trailing 0x00.
DecodeStatus Decode(const uint8_t* frame, size_t size, Message* out);

// The pieces, for tests and other framings.
uint16_t Crc16(const uint8_t* data, size_t size);  // CRC-16/CCITT-FALSE
// Returns the encoded size (no delimiter), or 0 if `capacity` is too small.
size_t CobsEncode(const uint8_t* in, size_t size, uint8_t* out, size_t capacity);
// Returns the decoded size, or -1 for a bad encoding or too small a capacity.
long CobsDecode(const uint8_t* in, size_t size, uint8_t* out, size_t capacity);

// Splits a byte stream (a UART) into frames at each 0x00.
class FrameReader {
 public:
  // Takes one byte; true when it completed a frame (frame(), size()).
  // Bytes of a frame longer than kMaxFrameSize are dropped up to the next
  // 0x00, and that frame is reported once with size() == 0 and overflowed().
  bool Push(uint8_t byte);
  const uint8_t* frame() const { return buffer_; }
  size_t size() const { return size_; }
  bool overflowed() const { return overflowed_; }

 private:
  uint8_t buffer_[kMaxFrameSize];
  size_t size_ = 0, fill_ = 0;
  bool overflowed_ = false, dropping_ = false;
};

}  // namespace intman_link
