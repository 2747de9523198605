#include "network/network.hpp"

#include <fmt/format.h>

#include "network/footprint_clearance.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace intman {

const SumoIntersection* Network::Find(std::string_view id) const {
  for (const SumoIntersection& j : junctions)
    if (j.junction_id == id) return &j;
  return nullptr;
}

const SumoIntersection* Network::Entered(std::string_view edge) const {
  for (const SumoIntersection& j : junctions)
    for (const SumoLanePath& p : j.paths)
      if (EdgeOfSumoLane(p.incoming_lane) == edge) return &j;
  return nullptr;
}

const SumoLanePath& Network::PathOf(const RouteLeg& leg) const {
  const SumoIntersection* j = Find(leg.junction);
  if (!j) throw std::out_of_range(fmt::format("no managed junction '{}'", leg.junction));
  for (const SumoLanePath& p : j->paths)
    if (p.id == leg.lane) return p;
  throw std::out_of_range(fmt::format("junction '{}' has no lane {}", leg.junction, leg.lane));
}

Network LoadNetwork(const std::string& net_xml_path, const NetworkOptions& options) {
  Network network;
  network.net_file = net_xml_path;
  network.junctions = LoadSumoJunctions(net_xml_path, options.geometry, options.several_junctions);
  return network;
}

void ApplyRobotFootprint(Network& network, double robot_length_m, double robot_width_m,
                         double tracking_error_bound_m,
                         const volatile std::sig_atomic_t* interrupted) {
  const double b = tracking_error_bound_m;
  for (SumoIntersection& junction : network.junctions) {
    try {
      FootprintClearances clearances =
          ComputeFootprintClearances(junction, robot_length_m, robot_width_m, interrupted);
      for (LaneClearance& c : clearances.lanes) {
        c.entry_padding_m += b;
        c.exit_padding_m += b;
        c.rear_end_clearance_m += 2 * b;
      }
      ApplyFootprintClearances(junction, clearances);
    } catch (const std::invalid_argument& e) {
      if (network.junctions.size() == 1) throw;  // the message of one junction, as before
      throw std::invalid_argument(fmt::format("junction '{}': {}", junction.junction_id, e.what()));
    }
  }
}

Network NetworkOf(SumoIntersection intersection, std::string net_file) {
  Network network;
  network.net_file = std::move(net_file);
  network.junctions.push_back(std::move(intersection));
  return network;
}

std::string EdgeOfSumoLane(std::string_view lane_id) {
  const size_t us = lane_id.rfind('_');
  if (us == std::string_view::npos || us + 1 == lane_id.size()) return std::string(lane_id);
  for (size_t k = us + 1; k < lane_id.size(); ++k)
    if (lane_id[k] < '0' || lane_id[k] > '9') return std::string(lane_id);
  return std::string(lane_id.substr(0, us));
}

std::vector<std::string> RouteEdges(const Network& network, const std::vector<RouteLeg>& route) {
  if (route.empty()) throw std::invalid_argument("a route needs at least one leg");
  std::vector<std::string> edges{EdgeOfSumoLane(network.PathOf(route.front()).incoming_lane)};
  const SumoLanePath* previous = nullptr;
  for (const RouteLeg& leg : route) {
    const SumoLanePath& path = network.PathOf(leg);
    if (previous && previous->outgoing_lane != path.incoming_lane)
      throw std::invalid_argument(
          fmt::format("leg through junction '{}' starts on lane '{}', not on '{}' where the "
                      "previous leg ends",
                      leg.junction, path.incoming_lane, previous->outgoing_lane));
    edges.push_back(EdgeOfSumoLane(path.outgoing_lane));
    previous = &path;
  }
  return edges;
}

namespace {
bool LegBefore(const RouteLeg& a, const RouteLeg& b) {
  return a.junction != b.junction ? a.junction < b.junction : a.lane < b.lane;
}
}  // namespace

LegLinks::LegLinks(const std::vector<LegLink>& links) : links_(links) {
  std::sort(links_.begin(), links_.end(),
            [](const LegLink& a, const LegLink& b) { return LegBefore(a.from, b.from); });
  for (size_t i = 0; i + 1 < links_.size(); ++i)
    if (links_[i].from == links_[i + 1].from)
      throw std::invalid_argument(fmt::format("two links out of junction '{}' lane path {}",
                                              links_[i].from.junction, links_[i].from.lane));
}

const LegLink* LegLinks::Out(const RouteLeg& leg) const {
  const auto it = std::lower_bound(
      links_.begin(), links_.end(), leg,
      [](const LegLink& l, const RouteLeg& key) { return LegBefore(l.from, key); });
  return it != links_.end() && it->from == leg ? &*it : nullptr;
}

void LegLinks::CheckRoute(int id, const std::vector<RouteLeg>& route) const {
  for (size_t i = 0; i + 1 < route.size(); ++i) {
    const LegLink* link = Out(route[i]);
    if (link == nullptr || !(link->to == route[i + 1]))
      throw std::invalid_argument(
          fmt::format("legs {} and {} of robot {}'s route are not linked", i, i + 1, id));
  }
}

double LegLinks::Advance(const std::vector<RouteLeg>& route, size_t& leg, double& x) const {
  double moved = 0.0;
  while (leg + 1 < route.size()) {
    const LegLink* link = Out(route[leg]);
    if (link == nullptr || x < link->split_m) break;
    x -= link->offset_m;
    moved += link->offset_m;
    ++leg;
  }
  return moved;
}

}  // namespace intman
