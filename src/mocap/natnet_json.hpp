#pragma once
// NatNet messages as JSON objects (one per line in `intman mocap dump`).
//   {"type": "frame", "frame": 162734, "timestamp_s": 1356.117,
//    "latency_s": 0.00544, "rigid_bodies": [{"id": 2, "position": [x, y, z],
//    "orientation": [qx, qy, qz, qw], "valid": true, "mean_error_m": ...}],
//    "marker_sets": 0, "labeled_markers": 6, "unlabelled_markers": 5, ...}
//   {"type": "server_info", "application": "Motive", "natnet_version": "3.0.0.0", ...}
//   {"type": "model_definitions", "rigid_bodies": [{"id": 2, "name": "RaceQuad", ...}], ...}
//   {"type": "connect" | "discovery", "application": "NatNetLib", "natnet_version": "3.0.0.0", ...}
//   {"type": "echo_request", "client_time": ...}, {"type": "echo_response", ...}
//   {"type": "request" | "message_string" | "unrecognized_request", "text": "..."}
//   {"type": "response", "value": 0, "value_as_float": 0.0} or {"type": "response", "text": "..."}
//   {"type": "keep_alive" | "disconnect" | "disconnect_by_timeout" | "frame_request" |
//    "model_definitions_request"}
//   {"type": "unknown", "message_id": 57, "payload_bytes": 12}  (an id NatNet does not have)
// "type" names the message id (MessageType). Latency needs the server's clock
// frequency (from its server info), else it is left out.
#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "mocap/natnet.hpp"

namespace intman::natnet {

// The "type" of a message id's lines: "frame", "server_info", "keep_alive", ...;
// "unknown" for an id NatNet does not have.
std::string MessageType(MessageId id);

nlohmann::json ToJson(const Packet& packet, std::optional<uint64_t> clock_frequency_hz = {});

}  // namespace intman::natnet
