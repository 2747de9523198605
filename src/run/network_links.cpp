#include "run/network_links.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <set>
#include <utility>

#include "demand/stream_generator.hpp"
#include "intman/stopping_distance.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

// Every lane path by its approach lane (one path per incoming lane, docs/design.md §2.2).
using PathsByApproach =
    std::map<std::string, std::pair<const SumoIntersection*, const SumoLanePath*>>;
PathsByApproach ByApproach(const Network& network) {
  PathsByApproach out;
  for (const SumoIntersection& k : network.junctions)
    for (const SumoLanePath& q : k.paths) out[q.incoming_lane] = {&k, &q};
  return out;
}

}  // namespace

std::vector<ChainedLink> ChainedLinks(const Network& padded, double robot_length_m) {
  std::vector<ChainedLink> links;
  const PathsByApproach by_approach = ByApproach(padded);
  for (const SumoIntersection& j : padded.junctions)
    for (const SumoLanePath& p : j.paths) {
      const auto next = by_approach.find(p.outgoing_lane);
      if (next == by_approach.end()) continue;  // it leaves the network
      const auto [k, q] = next->second;
      const LaneGeometry& exit = j.geometry.lane(p.id);
      const LaneGeometry& approach = k->geometry.lane(q->id);
      ChainedLink l{p.outgoing_lane, j.junction_id, p.id, k->junction_id, q->id};
      l.length_m = p.exit_length_m;
      // x_J at the end of J's exit (K's drawn edge) is w_J + e_J; x_K there is a_K.
      l.offset_m = exit.intersection_length_m + exit.exit_length_m - approach.zone_entry_offset_m;
      l.split_m = exit.intersection_length_m + robot_length_m;
      l.approach_m = l.offset_m - l.split_m;
      l.rear_end_clearance_m = std::max(exit.rear_end_clearance_m, approach.rear_end_clearance_m);
      links.push_back(std::move(l));
    }
  return links;
}

std::vector<LegLink> LegLinksOf(const std::vector<ChainedLink>& links) {
  std::vector<LegLink> out;
  for (const ChainedLink& l : links)
    out.push_back(
        {{l.from_junction, l.from_path}, {l.to_junction, l.to_path}, l.offset_m, l.split_m});
  return out;
}

double NeededApproach(const ScenarioConfig& sc, const Network& padded, const ChainedLink& link) {
  // A robot may leave J at p's bound and must stop before K whatever q's is.
  const LaneGeometry& from = padded.Find(link.from_junction)->geometry.lane(link.from_path);
  const LaneGeometry& to = padded.Find(link.to_junction)->geometry.lane(link.to_path);
  const double v = std::max(EffectiveVmax(sc, from), EffectiveVmax(sc, to));
  return GridStoppingDistance(v, sc.timing.plan_step_s, sc.robots.umin_mps2);
}

void CheckBoundaryApproaches(const ScenarioConfig& sc, const Network& padded,
                             const std::vector<ChainedLink>& links) {
  std::set<std::pair<std::string, int>> chained_approaches;
  for (const ChainedLink& l : links) chained_approaches.emplace(l.to_junction, l.to_path);
  for (const SumoIntersection& j : padded.junctions)
    for (const LaneGeometry& lane : j.geometry.lanes()) {
      const bool chained = chained_approaches.count({j.junction_id, lane.id}) > 0;
      const double v = EffectiveVmax(sc, lane);
      const double need = GridStoppingDistance(v, sc.timing.plan_step_s, sc.robots.umin_mps2);
      if (!chained && lane.approach_length_m < need)
        throw InputError(fmt::format(
            "{}: junction '{}', lane {} ('{}'): its approach from the boundary is {:.3f} m, and a "
            "robot that enters at {} m/s needs {:.3f} m to stop (docs/design.md §18.2)",
            sc.source_path, j.junction_id, lane.id, lane.incoming_lane, lane.approach_length_m, v,
            need));
    }
}

void CheckChainedApproaches(const ScenarioConfig& sc, const Network& padded,
                            const std::vector<ChainedLink>& links) {
  for (const ChainedLink& l : links) {
    const double need = NeededApproach(sc, padded, l);
    if (l.approach_m < need)
      throw InputError(fmt::format(
          "{}: link '{}' from junction '{}' to '{}' ({:.3f} m): {}, and a robot at its speed "
          "bound needs {:.3f} m to stop before '{}' (docs/design.md §18.2: a longer link, or "
          "slower robots)",
          sc.source_path, l.lane, l.from_junction, l.to_junction, l.length_m,
          l.approach_m < 0
              ? fmt::format("a robot that has left '{}' is already {:.3f} m past '{}''s stop line",
                            l.from_junction, -l.approach_m, l.to_junction)
              : fmt::format("it leaves '{}' an approach of {:.3f} m once a robot has left '{}'",
                            l.to_junction, l.approach_m, l.from_junction),
          need, l.to_junction));
  }
}

}  // namespace intman
