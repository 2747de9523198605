#include "intman/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace intman {

Geometry::Geometry(std::vector<LaneGeometry> lanes) : lanes_(std::move(lanes)) {
  if (lanes_.empty()) throw std::invalid_argument("geometry: no lanes");
  int max_id = 0;
  for (const auto& l : lanes_) {
    if (l.id <= 0)
      throw std::invalid_argument("geometry: lane id must be positive, got " +
                                  std::to_string(l.id));
    if (!(l.approach_length_m > 0) || !(l.intersection_length_m > 0) || !(l.exit_length_m >= 0))
      throw std::invalid_argument("geometry: lane " + std::to_string(l.id) +
                                  " has a non-positive length");
    if (!(l.speed_limit_mps > 0))
      throw std::invalid_argument("geometry: lane " + std::to_string(l.id) +
                                  " has a speed limit that is not positive");
    max_id = std::max(max_id, l.id);
  }
  index_of_id_.assign(static_cast<size_t>(max_id) + 1, -1);
  for (size_t i = 0; i < lanes_.size(); ++i) {
    auto& slot = index_of_id_[static_cast<size_t>(lanes_[i].id)];
    if (slot != -1)
      throw std::invalid_argument("geometry: duplicate lane id " + std::to_string(lanes_[i].id));
    slot = static_cast<int>(i);
  }
  conflict_.assign(lanes_.size(), std::vector<bool>(lanes_.size(), false));
  for (size_t i = 0; i < lanes_.size(); ++i) {
    for (int other : lanes_[i].conflicts) {
      if (!has_lane(other))
        throw std::invalid_argument("geometry: lane " + std::to_string(lanes_[i].id) +
                                    " conflicts with unknown lane " + std::to_string(other));
      if (other == lanes_[i].id)
        throw std::invalid_argument("geometry: lane " + std::to_string(other) +
                                    " conflicts with itself");
      conflict_[i][static_cast<size_t>(index_of_id_[static_cast<size_t>(other)])] = true;
    }
  }
  for (size_t i = 0; i < lanes_.size(); ++i)
    for (size_t j = 0; j < lanes_.size(); ++j)
      if (conflict_[i][j] != conflict_[j][i])
        throw std::invalid_argument("geometry: conflict between lanes " +
                                    std::to_string(lanes_[i].id) + " and " +
                                    std::to_string(lanes_[j].id) + " is not symmetric");
  for (auto& l : lanes_) std::sort(l.conflicts.begin(), l.conflicts.end());
  // Lanes that share an approach or an exit share its robots: (4) must keep
  // them apart inside the zone (docs/design.md §18.6), and one queue on an
  // approach needs one approach length.
  for (const LaneGeometry& a : lanes_)
    for (const LaneGeometry& b : lanes_) {
      if (a.id >= b.id) continue;
      const bool approach = SharesApproach(a.id, b.id), exit = SharesExit(a.id, b.id);
      const std::string pair = "lanes " + std::to_string(a.id) + " and " + std::to_string(b.id);
      if ((approach || exit) && !Conflict(a.id, b.id))
        throw std::invalid_argument(
            "geometry: " + pair + " share " +
            (approach ? "approach '" + a.incoming_lane : "exit '" + a.outgoing_lane) +
            "' but do not conflict");
      if (approach && std::abs((a.approach_length_m + a.zone_entry_offset_m) -
                               (b.approach_length_m + b.zone_entry_offset_m)) > 1e-6)
        throw std::invalid_argument("geometry: " + pair + " share approach '" + a.incoming_lane +
                                    "' but not its length");
    }
}

bool Geometry::SharesApproach(int lane_a, int lane_b) const {
  if (lane_a == lane_b) return has_lane(lane_a);
  const LaneGeometry &a = lane(lane_a), &b = lane(lane_b);
  return !a.incoming_lane.empty() && a.incoming_lane == b.incoming_lane;
}

bool Geometry::SharesExit(int lane_a, int lane_b) const {
  if (lane_a == lane_b) return has_lane(lane_a);
  const LaneGeometry &a = lane(lane_a), &b = lane(lane_b);
  return !a.outgoing_lane.empty() && a.outgoing_lane == b.outgoing_lane;
}

double Geometry::ApproachShift(int follower, int leader) const {
  if (!SharesApproach(follower, leader))
    throw std::invalid_argument("geometry: lanes " + std::to_string(follower) + " and " +
                                std::to_string(leader) + " share no approach");
  return lane(leader).approach_length_m - lane(follower).approach_length_m;
}

bool Geometry::has_lane(int id) const {
  return id > 0 && static_cast<size_t>(id) < index_of_id_.size() &&
         index_of_id_[static_cast<size_t>(id)] >= 0;
}

const LaneGeometry& Geometry::lane(int id) const {
  if (!has_lane(id)) throw std::out_of_range("geometry: unknown lane " + std::to_string(id));
  return lanes_[static_cast<size_t>(index_of_id_[static_cast<size_t>(id)])];
}

bool Geometry::Conflict(int lane_a, int lane_b) const {
  if (lane_a == lane_b) return false;
  return conflict_[static_cast<size_t>(index_of_id_.at(static_cast<size_t>(lane_a)))]
                  [static_cast<size_t>(index_of_id_.at(static_cast<size_t>(lane_b)))];
}

}  // namespace intman
