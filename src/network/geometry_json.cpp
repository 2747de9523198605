#include "network/geometry_json.hpp"

#include <cmath>

namespace intman {

nlohmann::json GeometryToJsonValue(const Geometry& geometry) {
  nlohmann::json lanes = nlohmann::json::array();
  for (const LaneGeometry& l : geometry.lanes()) {
    nlohmann::json lane = {{"id", l.id},
                           {"approach_length", l.approach_length_m},
                           {"intersection_length", l.intersection_length_m},
                           {"exit_length", l.exit_length_m},
                           {"conflicts", l.conflicts},
                           {"incoming_lane", l.incoming_lane},
                           {"internal_lane", l.internal_lane},
                           {"outgoing_lane", l.outgoing_lane},
                           {"width", l.width_m},
                           // footprint clearances (geometry.hpp): x = 0 sits this far
                           // before the junction; (6) keeps this extra gap
                           {"zone_entry_offset", l.zone_entry_offset_m},
                           {"rear_end_clearance", l.rear_end_clearance_m}};
    // the lowest speed limit along the path, when the network sets one
    if (std::isfinite(l.speed_limit_mps)) lane["speed_limit"] = l.speed_limit_mps;
    lanes.push_back(std::move(lane));
  }
  return {{"lanes", std::move(lanes)}};
}

std::string GeometryToJson(const Geometry& geometry) {
  return GeometryToJsonValue(geometry).dump(2) + "\n";
}

}  // namespace intman
