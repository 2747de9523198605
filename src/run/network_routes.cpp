#include "run/network_routes.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <set>
#include <utility>

#include "util/input_error.hpp"

namespace intman {
namespace {

using PathKey = std::pair<std::string, int>;  // (junction id, lane path id)

std::map<PathKey, const ChainedLink*> LinksOut(const std::vector<ChainedLink>& links) {
  std::map<PathKey, const ChainedLink*> out;
  for (const ChainedLink& l : links) out[{l.from_junction, l.from_path}] = &l;
  return out;
}

// The lane `id` of a junction's lanes, which ChainedRegions changes.
LaneGeometry& LaneOf(std::vector<LaneGeometry>& lanes, int id) {
  return *std::find_if(lanes.begin(), lanes.end(),
                       [&](const LaneGeometry& l) { return l.id == id; });
}

// The scenario as junction `j` draws its traffic: traffic.entry_rates's
// rate on each entry lane of a named edge (heterogeneous traffic with that
// lane's rate, the others' as the mode gives them).
ScenarioConfig JunctionTraffic(const ScenarioConfig& config, const SumoIntersection& j,
                               const std::set<PathKey>& entries) {
  ScenarioConfig out = config;
  TrafficConfig& t = out.traffic;
  bool changed = false;
  std::map<int, double> rates;
  for (const LaneGeometry& lane : j.geometry.lanes()) {
    if (!entries.count({j.junction_id, lane.id})) continue;
    const auto named = t.entry_rates.find(EdgeOfSumoLane(lane.incoming_lane));
    if (named == t.entry_rates.end()) continue;
    rates[lane.id] = named->second;
    changed = true;
  }
  if (!changed) return out;
  // Lanes heterogeneous traffic does not list take rate_per_lane, as
  // homogeneous traffic gives every lane.
  if (t.mode == TrafficMode::kHomogeneous) t.lane_rates.clear();
  for (const auto& [lane, rate] : rates) t.lane_rates[lane] = rate;
  t.mode = TrafficMode::kHeterogeneous;
  return out;
}

// Each edge traffic.entry_rates names is one where robots enter: else
// InputError naming the scenario file, the edge and the entry edges.
void CheckEntryRates(const ScenarioConfig& config, const Network& chained,
                     const std::vector<RouteLeg>& entries) {
  std::set<std::string> edges;
  for (const RouteLeg& e : entries) edges.insert(EdgeOfSumoLane(chained.PathOf(e).incoming_lane));
  for (const auto& [edge, rate] : config.traffic.entry_rates)
    if (!edges.count(edge)) {
      std::string known;
      for (const std::string& e : edges) known += (known.empty() ? "" : ", ") + e;
      ThrowInputError(config.source_path.empty() ? std::string("scenario") : config.source_path,
                      fmt::format("traffic.entry_rates: edge '{}' is not one where robots enter "
                                  "{} (those are {})",
                                  edge, chained.net_file, known));
    }
}

}  // namespace

std::vector<RouteLeg> EntryPaths(const Network& network, const std::vector<ChainedLink>& links) {
  std::set<PathKey> linked_into;
  for (const ChainedLink& l : links) linked_into.emplace(l.to_junction, l.to_path);
  std::vector<RouteLeg> out;
  for (const SumoIntersection& j : network.junctions)
    for (const LaneGeometry& lane : j.geometry.lanes())
      if (!linked_into.count({j.junction_id, lane.id})) out.push_back({j.junction_id, lane.id});
  return out;
}

std::vector<RouteLeg> OnwardRoute(const RouteLeg& entry, const std::vector<ChainedLink>& links) {
  const auto out = LinksOut(links);
  std::vector<RouteLeg> route{entry};
  // Links into one lane path are refused where they are built, so a chain
  // cannot come back to a path it has left; the bound guards a bad input.
  for (size_t n = 0; n <= links.size(); ++n) {
    const auto next = out.find({route.back().junction, route.back().lane});
    if (next == out.end()) return route;
    route.push_back({next->second->to_junction, next->second->to_path});
  }
  throw std::invalid_argument("the links close a cycle: no straight route leaves the network");
}

Network ChainedRegions(Network padded, const std::vector<ChainedLink>& links) {
  // The clearance of a chain of links is its largest: J's robots behind a
  // leader that has gone on to K, or on to M past it, plan with their own
  // lane's clearance, and K's and M's monitors judge them with theirs.
  std::map<PathKey, double> clearance;
  for (const ChainedLink& l : links)
    for (const PathKey& key :
         {PathKey{l.from_junction, l.from_path}, PathKey{l.to_junction, l.to_path}})
      clearance[key] = std::max(clearance[key], l.rear_end_clearance_m);
  for (bool changed = true; changed;) {
    changed = false;
    for (const ChainedLink& l : links) {
      double& a = clearance[{l.from_junction, l.from_path}];
      double& b = clearance[{l.to_junction, l.to_path}];
      if (a != b) a = b = std::max(a, b), changed = true;
    }
  }
  for (SumoIntersection& j : padded.junctions) {
    std::vector<LaneGeometry> lanes = j.geometry.lanes();
    for (const ChainedLink& l : links) {
      if (l.from_junction == j.junction_id) {
        LaneGeometry& p = LaneOf(lanes, l.from_path);
        p.exit_length_m = l.split_m - p.intersection_length_m;
        p.rear_end_clearance_m = clearance.at({l.from_junction, l.from_path});
      }
      if (l.to_junction == j.junction_id) {
        LaneGeometry& q = LaneOf(lanes, l.to_path);
        q.approach_length_m = l.approach_m;
        q.rear_end_clearance_m = clearance.at({l.to_junction, l.to_path});
      }
    }
    j.geometry = Geometry(std::move(lanes));
  }
  return padded;
}

std::vector<TentativeRobot> NetworkStream(const ScenarioConfig& config, const Network& chained,
                                          const std::vector<ChainedLink>& links, uint64_t seed,
                                          double* expected_robots) {
  const std::vector<RouteLeg> entries = EntryPaths(chained, links);
  const std::set<PathKey> entry_set = [&] {
    std::set<PathKey> s;
    for (const RouteLeg& e : entries) s.emplace(e.junction, e.lane);
    return s;
  }();
  CheckEntryRates(config, chained, entries);
  struct Drawn {
    TentativeRobot robot;
    size_t junction;
  };
  std::vector<Drawn> drawn;
  double expected = 0.0;
  for (size_t j = 0; j < chained.junctions.size(); ++j) {
    const SumoIntersection& junction = chained.junctions[j];
    const ScenarioConfig traffic = JunctionTraffic(config, junction, entry_set);
    const uint64_t junction_seed =
        SubStream(seed, static_cast<int>(j), StreamPurpose::kJunctionSeed)();
    for (const LaneGeometry& lane : junction.geometry.lanes())
      if (entry_set.count({junction.junction_id, lane.id}))
        for (const RateSegment& s :
             LaneRateSchedule(traffic.traffic, lane.id, config.timing.duration_s, junction_seed))
          expected += s.rate * (s.t1 - s.t0);
    if (expected > limits::kMaxExpectedRobots)
      ThrowInputError(config.source_path.empty() ? std::string("scenario") : config.source_path,
                      fmt::format("timing.duration_s = {} s at these rates on the {} entries of "
                                  "{} asks for more than {:.0f} robots in one stream (a shorter "
                                  "duration or lower rates)",
                                  config.timing.duration_s, entries.size(), chained.net_file,
                                  limits::kMaxExpectedRobots));
    for (TentativeRobot& r :
         GenerateStream(traffic, junction.geometry, junction_seed, junction.junction_id)) {
      if (!entry_set.count({junction.junction_id, r.params.lane})) continue;
      r.route = OnwardRoute(r.route.front(), links);
      // The lowest bound along the route; the initial speed stays uniform on [0, bound].
      double vmax = r.params.vmax_mps;
      for (const RouteLeg& leg : r.route)
        vmax = std::min(vmax,
                        EffectiveVmax(config, chained.Find(leg.junction)->geometry.lane(leg.lane)));
      if (vmax < r.params.vmax_mps) r.v_initial *= vmax / r.params.vmax_mps;
      r.params.vmax_mps = vmax;
      drawn.push_back({std::move(r), j});
    }
  }
  std::stable_sort(drawn.begin(), drawn.end(), [](const Drawn& a, const Drawn& b) {
    if (a.robot.t_tentative != b.robot.t_tentative)
      return a.robot.t_tentative < b.robot.t_tentative;
    if (a.junction != b.junction) return a.junction < b.junction;
    return a.robot.params.lane < b.robot.params.lane;
  });
  if (expected_robots) *expected_robots = expected;
  std::vector<TentativeRobot> stream;
  stream.reserve(drawn.size());
  for (Drawn& d : drawn) {
    d.robot.params.id = static_cast<int>(stream.size() + 1);
    stream.push_back(std::move(d.robot));
  }
  return stream;
}

}  // namespace intman
