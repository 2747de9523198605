#include "mocap/natnet_json.hpp"

#include <fmt/format.h>

namespace intman::natnet {
namespace {

using nlohmann::json;

json Array(const Vec3& v) { return json::array({v.x, v.y, v.z}); }
json Array(const Quaternion& q) { return json::array({q.x, q.y, q.z, q.w}); }

json FrameJson(const FrameOfData& f, std::optional<uint64_t> clock_hz) {
  json bodies = json::array();
  for (const RigidBody& b : f.rigid_bodies)
    bodies.push_back({{"id", b.id},
                      {"position", Array(b.position)},
                      {"orientation", Array(b.orientation)},
                      {"valid", b.tracking_valid()},
                      {"mean_error_m", b.mean_error}});
  json j = {{"type", "frame"},
            {"frame", f.frame_number},
            {"timestamp_s", f.timestamp_s},
            {"rigid_bodies", bodies},
            {"marker_sets", f.marker_sets.size()},
            {"labeled_markers", f.labeled_markers.size()},
            {"unlabelled_markers", f.other_markers.size()},
            {"skeletons", f.skeletons.size()},
            {"assets", f.assets.size()},
            {"recording", f.recording()},
            {"models_changed", f.models_changed()}};
  if (f.transmit_ticks && f.mid_exposure_ticks && clock_hz && *clock_hz > 0)
    j["latency_s"] =
        (static_cast<double>(*f.transmit_ticks) - static_cast<double>(*f.mid_exposure_ticks)) /
        static_cast<double>(*clock_hz);
  return j;
}

json ModelsJson(const ModelDefinitions& m) {
  json rigid_bodies = json::array(), marker_sets = json::array(), skeletons = json::array(),
       others = json::array();
  for (const ModelDescription& d : m.descriptions) {
    if (const auto* rb = std::get_if<RigidBodyDescription>(&d)) {
      rigid_bodies.push_back({{"id", rb->id},
                              {"name", rb->name},
                              {"parent_id", rb->parent_id},
                              {"markers", rb->markers.size()}});
    } else if (const auto* ms = std::get_if<MarkerSetDescription>(&d)) {
      marker_sets.push_back({{"name", ms->name}, {"markers", ms->markers}});
    } else if (const auto* sk = std::get_if<SkeletonDescription>(&d)) {
      skeletons.push_back({{"id", sk->id}, {"name", sk->name}, {"bones", sk->bones.size()}});
    } else {
      const auto& o = std::get<OtherDescription>(d);
      others.push_back({{"type", o.type}, {"name", o.name}});
    }
  }
  return {{"type", "model_definitions"},
          {"rigid_bodies", rigid_bodies},
          {"marker_sets", marker_sets},
          {"skeletons", skeletons},
          {"others", others}};
}

json ServerInfoJson(const ServerInfo& m) {
  json j = {{"type", "server_info"},
            {"application", m.application},
            {"application_version", m.application_version.str()},
            {"natnet_version", m.natnet_version.str()}};
  if (m.clock_frequency_hz) j["clock_frequency_hz"] = *m.clock_frequency_hz;
  if (m.data_port) j["data_port"] = *m.data_port;
  if (m.multicast) j["multicast"] = *m.multicast;
  if (m.multicast_group) {
    const auto& g = *m.multicast_group;
    j["multicast_group"] = fmt::format("{}.{}.{}.{}", g[0], g[1], g[2], g[3]);
  }
  return j;
}

// A connect request or a discovery: the client's sender and options.
json SenderJson(const char* type, const ConnectRequest& m) {
  json j = {{"type", type},
            {"application", m.application},
            {"application_version", m.application_version.str()},
            {"natnet_version", m.natnet_version.str()}};
  if (m.subscribed_data_only) j["subscribed_data_only"] = *m.subscribed_data_only;
  if (m.bitstream_version) j["bitstream_version"] = m.bitstream_version->str();
  return j;
}

json ResponseJson(const Response& m) {
  if (!m.value) return {{"type", "response"}, {"text", m.text}};
  return {{"type", "response"}, {"value", *m.value}, {"value_as_float", *m.value_as_float}};
}

}  // namespace

std::string MessageType(MessageId id) {
  switch (id) {
    case MessageId::kConnect:
      return "connect";
    case MessageId::kServerInfo:
      return "server_info";
    case MessageId::kRequest:
      return "request";
    case MessageId::kResponse:
      return "response";
    case MessageId::kRequestModelDef:
      return "model_definitions_request";
    case MessageId::kModelDef:
      return "model_definitions";
    case MessageId::kRequestFrameOfData:
      return "frame_request";
    case MessageId::kFrameOfData:
      return "frame";
    case MessageId::kMessageString:
      return "message_string";
    case MessageId::kDisconnect:
      return "disconnect";
    case MessageId::kKeepAlive:
      return "keep_alive";
    case MessageId::kDisconnectByTimeout:
      return "disconnect_by_timeout";
    case MessageId::kEchoRequest:
      return "echo_request";
    case MessageId::kEchoResponse:
      return "echo_response";
    case MessageId::kDiscovery:
      return "discovery";
    case MessageId::kUnrecognizedRequest:
      return "unrecognized_request";
  }
  return "unknown";
}

json ToJson(const Packet& packet, std::optional<uint64_t> clock_frequency_hz) {
  return std::visit(
      [&](const auto& m) -> json {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, FrameOfData>) {
          return FrameJson(m, clock_frequency_hz);
        } else if constexpr (std::is_same_v<T, ModelDefinitions>) {
          return ModelsJson(m);
        } else if constexpr (std::is_same_v<T, ServerInfo>) {
          return ServerInfoJson(m);
        } else if constexpr (std::is_same_v<T, ConnectRequest>) {
          return SenderJson("connect", m);
        } else if constexpr (std::is_same_v<T, Discovery>) {
          return SenderJson("discovery", m);
        } else if constexpr (std::is_same_v<T, EchoRequest>) {
          return {{"type", "echo_request"}, {"client_time", m.client_time}};
        } else if constexpr (std::is_same_v<T, EchoResponse>) {
          return {{"type", "echo_response"},
                  {"client_time", m.client_time},
                  {"server_time", m.server_time}};
        } else if constexpr (std::is_same_v<T, Response>) {
          return ResponseJson(m);
        } else if constexpr (std::is_same_v<T, Text>) {
          return {{"type", MessageType(packet.id)}, {"text", m.text}};
        } else if constexpr (std::is_same_v<T, UnknownMessage>) {
          return {{"type", "unknown"}, {"message_id", m.id}, {"payload_bytes", m.payload_bytes}};
        } else {
          return {{"type", MessageType(packet.id)}};
        }
      },
      packet.message);
}

}  // namespace intman::natnet
