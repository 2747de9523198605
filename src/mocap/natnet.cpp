#include "mocap/natnet.hpp"

#include <bit>
#include <cstring>
#include <limits>

#include <fmt/format.h>

namespace intman::natnet {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the decoder copies NatNet's little-endian fields as they are");

// Little-endian reads within the payload; every failure names the message,
// the field and the offset (from the start of the datagram).
class Reader {
 public:
  Reader(std::span<const uint8_t> bytes, size_t base, std::string message)
      : bytes_(bytes), base_(base), message_(std::move(message)) {}

  [[noreturn]] void Fail(const std::string& field, const std::string& what) const {
    throw NatNetError(
        fmt::format("NatNet {}: {} at byte {}: {}", message_, field, base_ + at_, what));
  }
  size_t left() const { return bytes_.size() - at_; }
  size_t offset() const { return at_; }

  void Need(size_t n, const std::string& field) const {
    if (left() < n) Fail(field, fmt::format("truncated (needs {} bytes, {} left)", n, left()));
  }
  template <typename T>
  T Get(const std::string& field) {
    Need(sizeof(T), field);
    T v;
    std::memcpy(&v, bytes_.data() + at_, sizeof(T));  // the wire and this host are little-endian
    at_ += sizeof(T);
    return v;
  }
  uint8_t U8(const std::string& f) { return Get<uint8_t>(f); }
  int16_t I16(const std::string& f) { return Get<int16_t>(f); }
  uint16_t U16(const std::string& f) { return Get<uint16_t>(f); }
  int32_t I32(const std::string& f) { return Get<int32_t>(f); }
  uint32_t U32(const std::string& f) { return Get<uint32_t>(f); }
  uint64_t U64(const std::string& f) { return Get<uint64_t>(f); }
  float F32(const std::string& f) { return Get<float>(f); }
  double F64(const std::string& f) { return Get<double>(f); }
  Vec3 V3(const std::string& f) {
    Need(12, f);
    return {F32(f), F32(f), F32(f)};
  }
  Quaternion Q(const std::string& f) {
    Need(16, f);
    return {F32(f), F32(f), F32(f), F32(f)};
  }
  Version Ver(const std::string& f) {
    Need(4, f);
    return {U8(f), U8(f), U8(f), U8(f)};
  }
  // A NUL-terminated string, NUL included.
  std::string CString(const std::string& field) {
    const auto* begin = bytes_.data() + at_;
    const auto* nul = static_cast<const uint8_t*>(std::memchr(begin, 0, left()));
    if (nul == nullptr) Fail(field, "string without its terminating NUL");
    std::string s(reinterpret_cast<const char*>(begin), static_cast<size_t>(nul - begin));
    at_ += s.size() + 1;
    return s;
  }
  // A fixed-size field holding a NUL-terminated string (the rest is padding,
  // which servers do not always clear).
  std::string FixedString(size_t size, const std::string& field) {
    Need(size, field);
    const auto* begin = bytes_.data() + at_;
    const auto* nul = static_cast<const uint8_t*>(std::memchr(begin, 0, size));
    if (nul == nullptr) Fail(field, fmt::format("no NUL in its {} bytes", size));
    std::string s(reinterpret_cast<const char*>(begin), static_cast<size_t>(nul - begin));
    at_ += size;
    return s;
  }
  // A count of elements of at least `min_size` bytes each: negative counts
  // and counts the remaining bytes cannot hold are corruption.
  size_t Count(const std::string& field, size_t min_size) {
    const int32_t n = I32(field);
    if (n < 0) Fail(field, fmt::format("negative count {}", n));
    if (min_size > 0 && static_cast<size_t>(n) > left() / min_size)
      Fail(field, fmt::format("count {} needs at least {} bytes, {} left", n,
                              static_cast<size_t>(n) * min_size, left()));
    return static_cast<size_t>(n);
  }
  // NatNet 4.1's byte count of the section that follows: where it must end.
  std::optional<size_t> SectionSize(const Version& v, const std::string& field) {
    if (v < Version{4, 1, 0, 0}) return std::nullopt;
    const int32_t n = I32(field);
    if (n < 0 || static_cast<size_t>(n) > left())
      Fail(field, fmt::format("section size {} with {} bytes left", n, left()));
    return at_ + static_cast<size_t>(n);
  }
  void SectionEnd(const std::optional<size_t>& end, const std::string& field) const {
    if (end && at_ != *end)
      Fail(field, fmt::format("the section ends at byte {}, its byte count says {}", base_ + at_,
                              base_ + *end));
  }
  void Skip(size_t n, const std::string& field) {
    Need(n, field);
    at_ += n;
  }
  void ExpectEnd() const {
    if (left() != 0) Fail("end", fmt::format("{} bytes left over after the message", left()));
  }

 private:
  std::span<const uint8_t> bytes_;
  size_t base_;
  std::string message_;
  size_t at_ = 0;
};

std::string Nth(const char* what, size_t i) { return fmt::format("{} {}", what, i); }

RigidBody ReadRigidBody(Reader& r, const std::string& where) {
  RigidBody b;
  b.id = r.I32(where + " id");
  b.position = r.V3(where + " position");
  b.orientation = r.Q(where + " orientation");
  b.mean_error = r.F32(where + " mean marker error");
  b.params = r.I16(where + " params");
  return b;
}

void ReadAnalogDevices(Reader& r, const Version& v, const char* what,
                       std::vector<AnalogDevice>& out) {
  const size_t n = r.Count(fmt::format("{} count", what), 8);
  const auto end = r.SectionSize(v, fmt::format("{} byte count", what));
  for (size_t i = 0; i < n; ++i) {
    const std::string where = Nth(what, i);
    AnalogDevice d;
    d.id = r.I32(where + " id");
    const size_t channels = r.Count(where + " channel count", 4);
    for (size_t c = 0; c < channels; ++c) {
      const std::string ch = fmt::format("{} channel {}", where, c);
      const size_t samples = r.Count(ch + " sample count", 4);
      std::vector<float> values;
      values.reserve(samples);
      for (size_t k = 0; k < samples; ++k) values.push_back(r.F32(ch + " sample"));
      d.channels.push_back(std::move(values));
    }
    out.push_back(std::move(d));
  }
  r.SectionEnd(end, fmt::format("{} byte count", what));
}

// Each section of a frame of data, in the order Motive sends them; each of
// a count and (from NatNet 4.1) its byte count, which SectionEnd checks.
void ReadMarkerSets(Reader& r, const Version& v, FrameOfData& f) {
  const size_t n = r.Count("marker set count", 5);
  const auto end = r.SectionSize(v, "marker set byte count");
  for (size_t i = 0; i < n; ++i) {
    const std::string where = Nth("marker set", i);
    MarkerSet s;
    s.name = r.CString(where + " name");
    const size_t markers = r.Count(where + " marker count", 12);
    for (size_t k = 0; k < markers; ++k) s.markers.push_back(r.V3(where + " marker"));
    f.marker_sets.push_back(std::move(s));
  }
  r.SectionEnd(end, "marker set byte count");
}

void ReadUnlabelledMarkers(Reader& r, const Version& v, FrameOfData& f) {
  const size_t n = r.Count("unlabelled marker count", 12);
  const auto end = r.SectionSize(v, "unlabelled marker byte count");
  for (size_t i = 0; i < n; ++i) f.other_markers.push_back(r.V3(Nth("unlabelled marker", i)));
  r.SectionEnd(end, "unlabelled marker byte count");
}

void ReadRigidBodies(Reader& r, const Version& v, FrameOfData& f) {
  const size_t n = r.Count("rigid body count", 38);
  const auto end = r.SectionSize(v, "rigid body byte count");
  for (size_t i = 0; i < n; ++i) f.rigid_bodies.push_back(ReadRigidBody(r, Nth("rigid body", i)));
  r.SectionEnd(end, "rigid body byte count");
}

void ReadSkeletons(Reader& r, const Version& v, FrameOfData& f) {
  const size_t n = r.Count("skeleton count", 8);
  const auto end = r.SectionSize(v, "skeleton byte count");
  for (size_t i = 0; i < n; ++i) {
    const std::string where = Nth("skeleton", i);
    Skeleton s;
    s.id = r.I32(where + " id");
    const size_t bones = r.Count(where + " bone count", 38);
    for (size_t k = 0; k < bones; ++k)
      s.bones.push_back(ReadRigidBody(r, fmt::format("{} bone {}", where, k)));
    f.skeletons.push_back(std::move(s));
  }
  r.SectionEnd(end, "skeleton byte count");
}

// One asset (NatNet 4.1): its rigid bodies, then its markers.
Asset ReadAsset(Reader& r, const std::string& where) {
  Asset a;
  a.id = r.I32(where + " id");
  const size_t bodies = r.Count(where + " rigid body count", 38);
  for (size_t k = 0; k < bodies; ++k) {
    const std::string b = fmt::format("{} rigid body {}", where, k);
    AssetRigidBody rb;
    rb.id = r.I32(b + " id");
    rb.position = r.V3(b + " position");
    rb.orientation = r.Q(b + " orientation");
    rb.mean_error = r.F32(b + " mean error");
    rb.params = r.I16(b + " params");
    a.rigid_bodies.push_back(rb);
  }
  const size_t markers = r.Count(where + " marker count", 26);
  for (size_t k = 0; k < markers; ++k) {
    const std::string m = fmt::format("{} marker {}", where, k);
    AssetMarker am;
    am.id = r.I32(m + " id");
    am.position = r.V3(m + " position");
    am.size = r.F32(m + " size");
    am.params = r.I16(m + " params");
    am.residual = r.F32(m + " residual");
    a.markers.push_back(am);
  }
  return a;
}

void ReadAssets(Reader& r, const Version& v, FrameOfData& f) {
  const size_t n = r.Count("asset count", 12);
  const auto end = r.SectionSize(v, "asset byte count");
  for (size_t i = 0; i < n; ++i) f.assets.push_back(ReadAsset(r, Nth("asset", i)));
  r.SectionEnd(end, "asset byte count");
}

void ReadLabelledMarkers(Reader& r, const Version& v, FrameOfData& f) {
  const size_t n = r.Count("labelled marker count", 26);
  const auto end = r.SectionSize(v, "labelled marker byte count");
  for (size_t i = 0; i < n; ++i) {
    const std::string where = Nth("labelled marker", i);
    LabeledMarker m;
    m.id = r.I32(where + " id");
    m.position = r.V3(where + " position");
    m.size = r.F32(where + " size");
    m.params = r.I16(where + " params");
    m.residual = r.F32(where + " residual");
    f.labeled_markers.push_back(m);
  }
  r.SectionEnd(end, "labelled marker byte count");
}

// The frame's timecode and timestamps, after its devices.
void ReadFrameTimes(Reader& r, const Version& v, FrameOfData& f) {
  f.timecode = r.U32("timecode");
  f.timecode_subframe = r.U32("timecode subframe");
  f.timestamp_s = r.F64("timestamp");
  f.mid_exposure_ticks = r.U64("camera mid-exposure timestamp");
  f.data_received_ticks = r.U64("camera data received timestamp");
  f.transmit_ticks = r.U64("transmit timestamp");
  if (v.major >= 4) {
    f.precision_timestamp_s = r.U32("precision timestamp seconds");
    f.precision_timestamp_fraction = r.U32("precision timestamp fraction");
  }
}

FrameOfData ReadFrame(Reader& r, const Version& v) {
  FrameOfData f;
  f.frame_number = r.U32("frame number");
  ReadMarkerSets(r, v, f);
  ReadUnlabelledMarkers(r, v, f);
  ReadRigidBodies(r, v, f);
  ReadSkeletons(r, v, f);
  if (v >= Version{4, 1, 0, 0}) ReadAssets(r, v, f);
  ReadLabelledMarkers(r, v, f);
  ReadAnalogDevices(r, v, "force plate", f.force_plates);
  ReadAnalogDevices(r, v, "device", f.devices);
  ReadFrameTimes(r, v, f);
  f.params = r.I16("frame params");
  r.I32("end-of-data tag");
  return f;
}

RigidBodyDescription ReadRigidBodyDescription(Reader& r, const Version& v,
                                              const std::string& where) {
  RigidBodyDescription d;
  d.name = r.CString(where + " name");
  d.id = r.I32(where + " id");
  d.parent_id = r.I32(where + " parent id");
  d.offset = r.V3(where + " offset");
  const size_t n = r.Count(where + " marker count", v.major >= 4 ? 17 : 16);
  d.markers.resize(n);
  for (size_t i = 0; i < n; ++i) d.markers[i].offset = r.V3(where + " marker offset");
  for (size_t i = 0; i < n; ++i) d.markers[i].active_label = r.I32(where + " marker active label");
  if (v.major >= 4)
    for (size_t i = 0; i < n; ++i) d.markers[i].name = r.CString(where + " marker name");
  return d;
}

// Reads past a description of a kind this decoder does not keep.
void SkipDescription(Reader& r, int32_t type, const std::string& where, OtherDescription& out) {
  auto strings = [&](const std::string& field) {
    const size_t n = r.Count(field + " count", 1);
    for (size_t i = 0; i < n; ++i) r.CString(field);
  };
  switch (type) {
    case 3:  // force plate
      r.I32(where + " id");
      out.name = r.CString(where + " serial number");
      r.Skip(4 + 4 + 12 + 12 * 12 * 4 + 12 * 4 + 4 + 4, where + " dimensions and calibration");
      strings(where + " channel name");
      break;
    case 4:  // device
      r.I32(where + " id");
      out.name = r.CString(where + " name");
      r.CString(where + " serial number");
      r.Skip(8, where + " device and channel data types");
      strings(where + " channel name");
      break;
    case 5:  // camera
      out.name = r.CString(where + " name");
      r.Skip(12 + 16, where + " pose");
      break;
    case 6: {  // asset
      out.name = r.CString(where + " name");
      r.Skip(8, where + " type and id");
      const size_t bodies = r.Count(where + " rigid body count", 1);
      const Version v41{4, 1, 0, 0};
      for (size_t i = 0; i < bodies; ++i) ReadRigidBodyDescription(r, v41, where + " rigid body");
      const size_t markers = r.Count(where + " marker count", 23);
      for (size_t i = 0; i < markers; ++i) {
        r.CString(where + " marker name");
        r.Skip(4 + 12 + 4 + 2, where + " marker");
      }
      break;
    }
    default:
      r.Fail(where + " type", fmt::format("unknown description type {}", type));
  }
}

ModelDefinitions ReadModelDefinitions(Reader& r, const Version& v) {
  ModelDefinitions out;
  const size_t n = r.Count("description count", 5);
  for (size_t i = 0; i < n; ++i) {
    const std::string where = Nth("description", i);
    const int32_t type = r.I32(where + " type");
    std::optional<size_t> declared, start;
    if (v >= Version{4, 1, 0, 0}) {
      const int32_t size = r.I32(where + " byte count");
      if (size < 0 || static_cast<size_t>(size) > r.left())
        r.Fail(where + " byte count", fmt::format("{} with {} bytes left", size, r.left()));
      declared = static_cast<size_t>(size);
      start = r.offset();
    }
    switch (type) {
      case 0: {
        MarkerSetDescription d;
        d.name = r.CString(where + " marker set name");
        const size_t markers = r.Count(where + " marker count", 1);
        for (size_t k = 0; k < markers; ++k) d.markers.push_back(r.CString(where + " marker name"));
        out.descriptions.emplace_back(std::move(d));
        break;
      }
      case 1:
        out.descriptions.emplace_back(ReadRigidBodyDescription(r, v, where + " rigid body"));
        break;
      case 2: {
        SkeletonDescription d;
        d.name = r.CString(where + " skeleton name");
        d.id = r.I32(where + " skeleton id");
        const size_t bones = r.Count(where + " bone count", 1);
        for (size_t k = 0; k < bones; ++k)
          d.bones.push_back(ReadRigidBodyDescription(r, v, fmt::format("{} bone {}", where, k)));
        out.descriptions.emplace_back(std::move(d));
        break;
      }
      default: {
        OtherDescription d;
        d.type = type;
        SkipDescription(r, type, where, d);
        out.descriptions.emplace_back(std::move(d));
      }
    }
    if (declared && r.offset() - *start != *declared)
      r.Fail(where + " byte count", fmt::format("declares {} bytes, the description has {}",
                                                *declared, r.offset() - *start));
  }
  return out;
}

// The sender of a connect request, a discovery and a server info
// (sSender): a 256-byte name field, the application's version and its
// NatNet version.
void ReadSender(Reader& r, std::string& application, Version& app_version, Version& natnet) {
  application = r.FixedString(256, "application name");
  app_version = r.Ver("application version");
  natnet = r.Ver("NatNet version");
}

// A connect request or a discovery: the sender, then what NatNet 4 clients
// append (sConnectionOptions: the subscribed-data-only flag and the stream
// version asked for); bytes after those are read past, as servers do.
ConnectRequest ReadConnect(Reader& r) {
  ConnectRequest c;
  ReadSender(r, c.application, c.application_version, c.natnet_version);
  if (r.left() >= 5) {
    c.subscribed_data_only = r.U8("subscribed-data-only flag") != 0;
    c.bitstream_version = r.Ver("bitstream version");
  }
  r.Skip(r.left(), "connection options");
  return c;
}

ServerInfo ReadServerInfo(Reader& r) {
  ServerInfo s;
  ReadSender(r, s.application, s.application_version, s.natnet_version);
  if (s.natnet_version.major >= 3) {  // sSender_Server's connection fields
    s.clock_frequency_hz = r.U64("high-resolution clock frequency");
    s.data_port = r.U16("data port");
    s.multicast = r.U8("multicast flag") != 0;
    r.Need(4, "multicast group");
    s.multicast_group = std::array<uint8_t, 4>{r.U8("multicast group"), r.U8("multicast group"),
                                               r.U8("multicast group"), r.U8("multicast group")};
  }
  return s;
}

// The text of a request, a message string or an unrecognized request: up to
// its NUL, or all of the payload when a sender left the NUL out.
std::string ReadText(Reader& r, std::span<const uint8_t> payload) {
  const auto* begin = reinterpret_cast<const char*>(payload.data());
  const void* nul = std::memchr(begin, 0, payload.size());
  std::string text(
      begin, nul ? static_cast<size_t>(static_cast<const char*>(nul) - begin) : payload.size());
  r.Skip(payload.size(), "text");
  return text;
}

Response ReadResponse(Reader& r, std::span<const uint8_t> payload) {
  Response out;
  if (payload.size() == 4) {
    std::memcpy(&out.value_as_float.emplace(), payload.data(), 4);
    out.value = r.I32("value");
  } else {
    out.text = ReadText(r, payload);
  }
  return out;
}

// The payload of a message of a known id, read to its end.
Message ReadMessage(Reader& r, MessageId id, std::span<const uint8_t> payload,
                    const Version& version) {
  switch (id) {
    case MessageId::kConnect:
      return ReadConnect(r);
    case MessageId::kDiscovery:
      return Discovery{ReadConnect(r)};
    case MessageId::kServerInfo:
      return ReadServerInfo(r);
    case MessageId::kModelDef:
      return ReadModelDefinitions(r, version);
    case MessageId::kFrameOfData:
      return ReadFrame(r, version);
    case MessageId::kEchoRequest:
      return EchoRequest{r.U64("client timestamp")};
    case MessageId::kEchoResponse: {
      const uint64_t client = r.U64("client timestamp");
      return EchoResponse{client, r.U64("server timestamp")};
    }
    case MessageId::kResponse:
      return ReadResponse(r, payload);
    case MessageId::kRequest:
    case MessageId::kMessageString:
    case MessageId::kUnrecognizedRequest:
      return Text{ReadText(r, payload)};
    case MessageId::kRequestModelDef:
    case MessageId::kRequestFrameOfData:
    case MessageId::kDisconnect:
    case MessageId::kKeepAlive:
    case MessageId::kDisconnectByTimeout:
      r.Skip(r.left(), "payload");  // nothing to read in it
      return Empty{};
  }
  // Decode lets only NatNet's ids through (IsMessageId).
  r.Fail("message id", fmt::format("unknown message id {}", static_cast<int>(id)));
}

}  // namespace

std::string Version::str() const {
  return fmt::format("{}.{}.{}.{}", major, minor, build, revision);
}

std::string to_string(MessageId id) {
  switch (id) {
    case MessageId::kConnect:
      return "connect";
    case MessageId::kServerInfo:
      return "server info";
    case MessageId::kRequest:
      return "request";
    case MessageId::kResponse:
      return "response";
    case MessageId::kRequestModelDef:
      return "model definitions request";
    case MessageId::kModelDef:
      return "model definitions";
    case MessageId::kRequestFrameOfData:
      return "frame request";
    case MessageId::kFrameOfData:
      return "frame of data";
    case MessageId::kMessageString:
      return "message string";
    case MessageId::kDisconnect:
      return "disconnect";
    case MessageId::kKeepAlive:
      return "keep-alive";
    case MessageId::kDisconnectByTimeout:
      return "disconnect by timeout";
    case MessageId::kEchoRequest:
      return "echo request";
    case MessageId::kEchoResponse:
      return "echo response";
    case MessageId::kDiscovery:
      return "discovery";
    case MessageId::kUnrecognizedRequest:
      return "unrecognized request";
  }
  return fmt::format("message {}", static_cast<int>(id));
}

bool IsMessageId(uint16_t raw) {
  return raw <= static_cast<uint16_t>(MessageId::kDiscovery) ||
         raw == static_cast<uint16_t>(MessageId::kUnrecognizedRequest);
}

Packet Decode(std::span<const uint8_t> datagram, Version version) {
  Reader header(datagram, 0, "datagram");
  const uint16_t raw_id = header.U16("message id");
  const uint16_t size = header.U16("payload size");
  if (header.left() < size)
    header.Fail("payload",
                fmt::format("declares {} bytes, the datagram carries {}", size, header.left()));
  if (header.left() > size)
    header.Fail("payload",
                fmt::format("{} bytes after the declared {}", header.left() - size, size));
  Packet p;
  p.id = static_cast<MessageId>(raw_id);
  if (!IsMessageId(raw_id)) {
    p.message = UnknownMessage{raw_id, size};
    return p;
  }
  const std::span<const uint8_t> payload = datagram.subspan(4, size);
  Reader r(payload, 4, to_string(p.id));
  const bool versioned = p.id == MessageId::kModelDef || p.id == MessageId::kFrameOfData;
  if (versioned && (version < Version{3, 0, 0, 0} || version >= Version{5, 0, 0, 0}))
    r.Fail("version", fmt::format("NatNet {} is not supported (3.0 to 4.x are)", version.str()));
  p.message = ReadMessage(r, p.id, payload, version);
  r.ExpectEnd();
  return p;
}

}  // namespace intman::natnet
