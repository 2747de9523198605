#pragma once
// NatNet messages as JSON objects (one per line in `intman mocap dump`).
//   {"type": "frame", "frame": 162734, "timestamp_s": 1356.117,
//    "latency_s": 0.00544, "rigid_bodies": [{"id": 2, "position": [x, y, z],
//    "orientation": [qx, qy, qz, qw], "valid": true, "mean_error_m": ...}],
//    "marker_sets": 0, "labeled_markers": 6, "unlabelled_markers": 5, ...}
//   {"type": "server_info", "application": "Motive", "natnet_version": "3.0.0.0", ...}
//   {"type": "model_definitions", "rigid_bodies": [{"id": 2, "name": "RaceQuad", ...}], ...}
//   {"type": "echo_request" | "echo_response" | "connect" | "text" | ...}
// Latency needs the server's clock frequency (from its server info), else it
// is left out.
#include <cstdint>
#include <optional>

#include <nlohmann/json.hpp>

#include "mocap/natnet.hpp"

namespace intman::natnet {

nlohmann::json ToJson(const Packet& packet, std::optional<uint64_t> clock_frequency_hz = {});

}  // namespace intman::natnet
