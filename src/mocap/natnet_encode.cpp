#include "mocap/natnet_encode.hpp"

#include <bit>
#include <cstring>
#include <stdexcept>
#include <type_traits>
#include <variant>

namespace intman::natnet {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the encoder writes this host's bytes as NatNet's little-endian fields");

class Writer {
 public:
  template <typename T>
  void Put(T v) {
    const size_t at = bytes_.size();
    bytes_.resize(at + sizeof(T));
    std::memcpy(bytes_.data() + at, &v, sizeof(T));  // little-endian, as on the wire
  }
  void Count(size_t n) { Put(static_cast<int32_t>(n)); }
  void V3(const Vec3& v) {
    Put(v.x);
    Put(v.y);
    Put(v.z);
  }
  void Q(const Quaternion& q) {
    Put(q.x);
    Put(q.y);
    Put(q.z);
    Put(q.w);
  }
  void Ver(const Version& v) {
    Put(v.major);
    Put(v.minor);
    Put(v.build);
    Put(v.revision);
  }
  void CString(const std::string& s) {
    bytes_.insert(bytes_.end(), s.begin(), s.end());
    bytes_.push_back(0);
  }
  // NatNet 4.1's byte count of the section that follows: a placeholder that
  // End() fills in.
  size_t Section(const Version& v) {
    if (v < Version{4, 1, 0, 0}) return SIZE_MAX;
    Put<int32_t>(0);
    return bytes_.size();
  }
  void End(size_t start) {
    if (start == SIZE_MAX) return;
    const auto n = static_cast<int32_t>(bytes_.size() - start);
    std::memcpy(bytes_.data() + start - 4, &n, 4);
  }
  std::vector<uint8_t> Datagram(MessageId id) const {
    if (bytes_.size() > 0xffff) throw std::length_error("NatNet message over 64 KiB");
    std::vector<uint8_t> d(4 + bytes_.size());
    const auto raw = static_cast<uint16_t>(id);
    const auto size = static_cast<uint16_t>(bytes_.size());
    std::memcpy(d.data(), &raw, 2);
    std::memcpy(d.data() + 2, &size, 2);
    if (!bytes_.empty()) std::memcpy(d.data() + 4, bytes_.data(), bytes_.size());
    return d;
  }
  size_t size() const { return bytes_.size(); }

 private:
  std::vector<uint8_t> bytes_;
};

void PutRigidBody(Writer& w, const RigidBody& b) {
  w.Put(b.id);
  w.V3(b.position);
  w.Q(b.orientation);
  w.Put(b.mean_error);
  w.Put(b.params);
}

void PutDevices(Writer& w, const Version& v, const std::vector<AnalogDevice>& devices) {
  w.Count(devices.size());
  const size_t s = w.Section(v);
  for (const AnalogDevice& d : devices) {
    w.Put(d.id);
    w.Count(d.channels.size());
    for (const auto& channel : d.channels) {
      w.Count(channel.size());
      for (float x : channel) w.Put(x);
    }
  }
  w.End(s);
}

void PutRigidBodyDescription(Writer& w, const Version& v, const RigidBodyDescription& d) {
  w.CString(d.name);
  w.Put(d.id);
  w.Put(d.parent_id);
  w.V3(d.offset);
  w.Count(d.markers.size());
  for (const auto& m : d.markers) w.V3(m.offset);
  for (const auto& m : d.markers) w.Put(m.active_label);
  if (v.major >= 4)
    for (const auto& m : d.markers) w.CString(m.name);
}

// sSender: the name in a 256-byte field (NUL-padded), the two versions.
void PutSender(Writer& w, const std::string& application, const Version& app_version,
               const Version& natnet) {
  std::string name = application.substr(0, 255);
  name.resize(256, '\0');
  for (char c : name) w.Put(c);
  w.Ver(app_version);
  w.Ver(natnet);
}

std::vector<uint8_t> EncodeSender(MessageId id, const ConnectRequest& c) {
  Writer w;
  PutSender(w, c.application, c.application_version, c.natnet_version);
  if (c.subscribed_data_only || c.bitstream_version) {
    w.Put<uint8_t>(c.subscribed_data_only.value_or(false) ? 1 : 0);
    w.Ver(c.bitstream_version.value_or(Version{}));
  }
  return w.Datagram(id);
}

}  // namespace

std::vector<uint8_t> EncodeServerInfo(const ServerInfo& info) {
  Writer w;
  PutSender(w, info.application, info.application_version, info.natnet_version);
  if (info.natnet_version.major >= 3) {
    w.Put<uint64_t>(info.clock_frequency_hz.value_or(0));
    w.Put<uint16_t>(info.data_port.value_or(1511));
    w.Put<uint8_t>(info.multicast.value_or(true) ? 1 : 0);
    const auto g = info.multicast_group.value_or(std::array<uint8_t, 4>{239, 255, 42, 99});
    for (uint8_t b : g) w.Put(b);
  }
  return w.Datagram(MessageId::kServerInfo);
}

std::vector<uint8_t> EncodeFrame(const FrameOfData& f, Version v) {
  Writer w;
  w.Put(f.frame_number);
  w.Count(f.marker_sets.size());
  size_t s = w.Section(v);
  for (const MarkerSet& m : f.marker_sets) {
    w.CString(m.name);
    w.Count(m.markers.size());
    for (const Vec3& p : m.markers) w.V3(p);
  }
  w.End(s);
  w.Count(f.other_markers.size());
  s = w.Section(v);
  for (const Vec3& p : f.other_markers) w.V3(p);
  w.End(s);
  w.Count(f.rigid_bodies.size());
  s = w.Section(v);
  for (const RigidBody& b : f.rigid_bodies) PutRigidBody(w, b);
  w.End(s);
  w.Count(f.skeletons.size());
  s = w.Section(v);
  for (const Skeleton& k : f.skeletons) {
    w.Put(k.id);
    w.Count(k.bones.size());
    for (const RigidBody& b : k.bones) PutRigidBody(w, b);
  }
  w.End(s);
  if (v >= Version{4, 1, 0, 0}) {
    w.Count(f.assets.size());
    s = w.Section(v);
    for (const Asset& a : f.assets) {
      w.Put(a.id);
      w.Count(a.rigid_bodies.size());
      for (const AssetRigidBody& b : a.rigid_bodies) {
        w.Put(b.id);
        w.V3(b.position);
        w.Q(b.orientation);
        w.Put(b.mean_error);
        w.Put(b.params);
      }
      w.Count(a.markers.size());
      for (const AssetMarker& m : a.markers) {
        w.Put(m.id);
        w.V3(m.position);
        w.Put(m.size);
        w.Put(m.params);
        w.Put(m.residual);
      }
    }
    w.End(s);
  }
  w.Count(f.labeled_markers.size());
  s = w.Section(v);
  for (const LabeledMarker& m : f.labeled_markers) {
    w.Put(m.id);
    w.V3(m.position);
    w.Put(m.size);
    w.Put(m.params);
    w.Put(m.residual);
  }
  w.End(s);
  PutDevices(w, v, f.force_plates);
  PutDevices(w, v, f.devices);
  w.Put(f.timecode);
  w.Put(f.timecode_subframe);
  w.Put(f.timestamp_s);
  w.Put<uint64_t>(f.mid_exposure_ticks.value_or(0));
  w.Put<uint64_t>(f.data_received_ticks.value_or(0));
  w.Put<uint64_t>(f.transmit_ticks.value_or(0));
  if (v.major >= 4) {
    w.Put<uint32_t>(f.precision_timestamp_s.value_or(0));
    w.Put<uint32_t>(f.precision_timestamp_fraction.value_or(0));
  }
  w.Put(f.params);
  w.Put<int32_t>(0);  // end-of-data tag
  return w.Datagram(MessageId::kFrameOfData);
}

std::vector<uint8_t> EncodeModelDefinitions(const ModelDefinitions& models, Version v) {
  Writer w;
  w.Count(models.descriptions.size());
  for (const ModelDescription& d : models.descriptions) {
    size_t s = SIZE_MAX;
    auto start = [&](int32_t type) {
      w.Put(type);
      s = w.Section(v);
    };
    if (const auto* ms = std::get_if<MarkerSetDescription>(&d)) {
      start(0);
      w.CString(ms->name);
      w.Count(ms->markers.size());
      for (const std::string& m : ms->markers) w.CString(m);
    } else if (const auto* rb = std::get_if<RigidBodyDescription>(&d)) {
      start(1);
      PutRigidBodyDescription(w, v, *rb);
    } else if (const auto* sk = std::get_if<SkeletonDescription>(&d)) {
      start(2);
      w.CString(sk->name);
      w.Put(sk->id);
      w.Count(sk->bones.size());
      for (const RigidBodyDescription& b : sk->bones) PutRigidBodyDescription(w, v, b);
    } else {
      throw std::invalid_argument("NatNet model definitions: cannot write a description of type " +
                                  std::to_string(std::get<OtherDescription>(d).type));
    }
    w.End(s);
  }
  return w.Datagram(MessageId::kModelDef);
}

std::vector<uint8_t> EncodeEchoResponse(const EchoResponse& echo) {
  Writer w;
  w.Put(echo.client_time);
  w.Put(echo.server_time);
  return w.Datagram(MessageId::kEchoResponse);
}

std::vector<uint8_t> EncodeEchoRequest(const EchoRequest& echo) {
  Writer w;
  w.Put(echo.client_time);
  return w.Datagram(MessageId::kEchoRequest);
}

std::vector<uint8_t> EncodeConnect(const ConnectRequest& connect) {
  return EncodeSender(MessageId::kConnect, connect);
}

std::vector<uint8_t> EncodeDiscovery(const Discovery& discovery) {
  return EncodeSender(MessageId::kDiscovery, discovery);
}

std::vector<uint8_t> EncodeText(MessageId id, const std::string& text) {
  Writer w;
  w.CString(text);
  return w.Datagram(id);
}

std::vector<uint8_t> EncodeResponse(const Response& response) {
  if (!response.value) return EncodeText(MessageId::kResponse, response.text);
  Writer w;
  w.Put(*response.value);
  return w.Datagram(MessageId::kResponse);
}

std::vector<uint8_t> EncodeEmpty(MessageId id) { return Writer().Datagram(id); }

std::vector<uint8_t> Encode(const Packet& p, Version version) {
  return std::visit(
      [&](const auto& m) -> std::vector<uint8_t> {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, ConnectRequest>) {
          return EncodeConnect(m);
        } else if constexpr (std::is_same_v<T, Discovery>) {
          return EncodeDiscovery(m);
        } else if constexpr (std::is_same_v<T, ServerInfo>) {
          return EncodeServerInfo(m);
        } else if constexpr (std::is_same_v<T, ModelDefinitions>) {
          return EncodeModelDefinitions(m, version);
        } else if constexpr (std::is_same_v<T, FrameOfData>) {
          return EncodeFrame(m, version);
        } else if constexpr (std::is_same_v<T, EchoRequest>) {
          return EncodeEchoRequest(m);
        } else if constexpr (std::is_same_v<T, EchoResponse>) {
          return EncodeEchoResponse(m);
        } else if constexpr (std::is_same_v<T, Response>) {
          return EncodeResponse(m);
        } else if constexpr (std::is_same_v<T, Text>) {
          return EncodeText(p.id, m.text);
        } else if constexpr (std::is_same_v<T, Empty>) {
          return EncodeEmpty(p.id);
        } else {
          static_assert(std::is_same_v<T, UnknownMessage>);
          Writer w;
          for (size_t i = 0; i < m.payload_bytes; ++i) w.Put<uint8_t>(0);
          return w.Datagram(static_cast<MessageId>(m.id));
        }
      },
      p.message);
}

}  // namespace intman::natnet
