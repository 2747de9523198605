#pragma once
// NatNet, OptiTrack Motive's streaming protocol, decoded without the SDK.
//
// A datagram is a 4-byte header (message id, payload size; little-endian
// uint16 each) and its payload. Frames of data and model definitions depend
// on the stream's NatNet version, which the server-info message (the reply to
// a connect request) gives; this decoder reads NatNet 3.0 to 4.1 (Motive 2.x
// and 3.x), the layouts of NaturalPoint's own depacketization samples:
//   3.0  rigid bodies without their markers (those are in the labelled
//        markers), labelled-marker residuals, the three high-resolution
//        timestamps of a frame;
//   4.0  marker names in rigid-body descriptions, a precision timestamp in
//        every frame;
//   4.1  a byte count after every count of a frame's sections and of every
//        model description, and assets (trained markersets) in frames.
// Every read is bounds-checked against the declared payload, every count
// against what the remaining bytes can hold, and a message must use its
// payload exactly: a truncated or corrupted datagram gives a NatNetError
// naming the message, the field and the byte offset, never a read past the
// buffer or an allocation the datagram cannot back.
//
// Every message id of NatNetTypes.h (SDK 3.0 to 4.1) decodes, those no frame
// depends on included: the discovery broadcasts clients send to the command
// port, message strings, keep-alives, disconnects (by the client, or by the
// server's timeout), unrecognized requests. A datagram whose header holds
// together but whose id is none of these decodes to an UnknownMessage, for
// the caller to count and pass over: it is not corruption of a known message.
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace intman::natnet {

// Message ids (NatNet's NAT_* constants).
enum class MessageId : uint16_t {
  kConnect = 0,
  kServerInfo = 1,
  kRequest = 2,
  kResponse = 3,
  kRequestModelDef = 4,
  kModelDef = 5,
  kRequestFrameOfData = 6,
  kFrameOfData = 7,
  kMessageString = 8,
  kDisconnect = 9,
  kKeepAlive = 10,
  kDisconnectByTimeout = 11,  // the server to a unicast client it stopped hearing
  kEchoRequest = 12,
  kEchoResponse = 13,
  kDiscovery = 14,  // a client's broadcast to the command port, looking for servers
  kUnrecognizedRequest = 100,
};
std::string to_string(MessageId id);  // "keep-alive"; "message 57" for an id not NatNet's
// Whether `raw` is one of the message ids above.
bool IsMessageId(uint16_t raw);

class NatNetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Version {
  uint8_t major = 0, minor = 0, build = 0, revision = 0;
  auto operator<=>(const Version&) const = default;
  std::string str() const;  // "3.0.0.0"
};

struct Vec3 {
  float x = 0, y = 0, z = 0;
};
struct Quaternion {
  float x = 0, y = 0, z = 0, w = 1;
};

// --- connection messages --------------------------------------------------

// A client's hello (message 0): its sender (name, version, NatNet version),
// and from NatNet 4 on its connection options.
struct ConnectRequest {
  std::string application;
  Version application_version, natnet_version;
  std::optional<bool> subscribed_data_only;
  std::optional<Version> bitstream_version;  // the stream version it asks for (0: the server's)
};
// A client looking for servers (message 14), which answer with their server
// info: the same layout as a connect request.
struct Discovery : ConnectRequest {};
struct ServerInfo {         // message 1
  std::string application;  // e.g. "Motive"
  Version application_version, natnet_version;
  // From NatNet 3.0 on:
  std::optional<uint64_t> clock_frequency_hz;  // the server's high-resolution clock
  std::optional<uint16_t> data_port;
  std::optional<bool> multicast;
  std::optional<std::array<uint8_t, 4>> multicast_group;  // IPv4
};
struct EchoRequest {  // message 12: the client's clock
  uint64_t client_time = 0;
};
struct EchoResponse {  // message 13: the client's clock echoed, and the server's
  uint64_t client_time = 0, server_time = 0;
};
struct Text {  // requests, message strings, unrecognized requests: NUL-terminated text
  std::string text;
};
// A command's answer (message 3): a 4-byte value (a status, or a number such
// as the frame rate, whose type the command fixes: both readings are kept),
// else text, as NaturalPoint's PacketClient reads it.
struct Response {
  std::string text;
  std::optional<int32_t> value;
  std::optional<float> value_as_float;
};
// Keep-alives, disconnects (both kinds), model-definition and frame requests.
struct Empty {};
// A datagram with an id NatNet does not have: its id and payload size.
struct UnknownMessage {
  uint16_t id = 0;
  size_t payload_bytes = 0;
};

// --- frames of data (message 7) -----------------------------------------------

struct MarkerSet {
  std::string name;
  std::vector<Vec3> markers;
};
struct RigidBody {
  int32_t id = 0;
  Vec3 position;           // [m], in Motive's frame
  Quaternion orientation;  // (qx, qy, qz, qw)
  float mean_error = 0;    // mean marker error [m]
  int16_t params = 0;      // bit 0: tracking valid
  bool tracking_valid() const { return (params & 0x01) != 0; }
};
struct Skeleton {
  int32_t id = 0;
  std::vector<RigidBody> bones;
};
struct LabeledMarker {
  int32_t id = 0;  // model id << 16 | marker id
  Vec3 position;
  float size = 0;
  int16_t params = 0;  // occluded, point-cloud solved, model solved, ...
  float residual = 0;  // [m]
  int model_id() const { return static_cast<int>(static_cast<uint32_t>(id) >> 16); }
  int marker_id() const { return static_cast<int>(static_cast<uint32_t>(id) & 0xffff); }
};
struct AssetRigidBody {
  int32_t id = 0;
  Vec3 position;
  Quaternion orientation;
  float mean_error = 0;
  int16_t params = 0;
};
struct AssetMarker {
  int32_t id = 0;
  Vec3 position;
  float size = 0;
  int16_t params = 0;
  float residual = 0;
};
struct Asset {  // NatNet 4.1
  int32_t id = 0;
  std::vector<AssetRigidBody> rigid_bodies;
  std::vector<AssetMarker> markers;
};
struct AnalogDevice {  // force plates and other devices: per channel, its samples
  int32_t id = 0;
  std::vector<std::vector<float>> channels;
};
struct FrameOfData {
  uint32_t frame_number = 0;
  std::vector<MarkerSet> marker_sets;
  std::vector<Vec3> other_markers;  // unlabelled ("legacy other") markers
  std::vector<RigidBody> rigid_bodies;
  std::vector<Skeleton> skeletons;
  std::vector<Asset> assets;
  std::vector<LabeledMarker> labeled_markers;
  std::vector<AnalogDevice> force_plates, devices;
  uint32_t timecode = 0, timecode_subframe = 0;
  double timestamp_s = 0;  // the server's software clock
  // NatNet 3.0 on, in clock_frequency_hz ticks:
  std::optional<uint64_t> mid_exposure_ticks, data_received_ticks, transmit_ticks;
  // NatNet 4.0 on:
  std::optional<uint32_t> precision_timestamp_s, precision_timestamp_fraction;
  int16_t params = 0;  // bit 0: recording, bit 1: tracked models changed
  bool recording() const { return (params & 0x01) != 0; }
  bool models_changed() const { return (params & 0x02) != 0; }
};

// --- model definitions (message 5) ------------------------------------------

struct MarkerSetDescription {
  std::string name;
  std::vector<std::string> markers;
};
struct RigidBodyMarkerDescription {
  Vec3 offset;
  int32_t active_label = 0;
  std::string name;  // NatNet 4.0 on
};
struct RigidBodyDescription {
  std::string name;
  int32_t id = 0, parent_id = -1;
  Vec3 offset;
  std::vector<RigidBodyMarkerDescription> markers;  // NatNet 3.0 on
};
struct SkeletonDescription {
  std::string name;
  int32_t id = 0;
  std::vector<RigidBodyDescription> bones;
};
// A description this decoder reads past without keeping (force plates,
// devices, cameras, assets): its type and name.
struct OtherDescription {
  int32_t type = 0;
  std::string name;
};
using ModelDescription =
    std::variant<MarkerSetDescription, RigidBodyDescription, SkeletonDescription, OtherDescription>;
struct ModelDefinitions {
  std::vector<ModelDescription> descriptions;
};

using Message = std::variant<ConnectRequest, ServerInfo, ModelDefinitions, FrameOfData, EchoRequest,
                             EchoResponse, Text, Empty, Discovery, Response, UnknownMessage>;

struct Packet {
  MessageId id = MessageId::kConnect;
  Message message;
};

// The NatNet version this decoder assumes until a server says otherwise.
inline constexpr Version kDefaultVersion{3, 0, 0, 0};

// Decodes one datagram of a stream at NatNet `version` (from its ServerInfo;
// only frames and model definitions depend on it). Throws NatNetError for a
// datagram that is not a whole NatNet message (a header that does not match
// the datagram, a payload its id's layout does not fit); an id NatNet does
// not have gives an UnknownMessage.
Packet Decode(std::span<const uint8_t> datagram, Version version = kDefaultVersion);

}  // namespace intman::natnet
