#pragma once
// geometry.json of a run directory (docs/design.md §10.2):
// {"lanes": [{"id", "approach_length", "intersection_length", "exit_length",
//             "conflicts": [ids], "incoming_lane", "internal_lane",
//             "outgoing_lane", "width"}]}, lengths in m.
#include <nlohmann/json.hpp>
#include <string>

#include "intman/geometry.hpp"

namespace intman {

nlohmann::json GeometryToJsonValue(const Geometry& geometry);
std::string GeometryToJson(const Geometry& geometry);  // pretty-printed, ends with a newline

}  // namespace intman
