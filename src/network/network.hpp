#pragma once
// A network of junctions (issue 30, the seam for issue 32). Every junction of
// a SUMO network that incoming lanes cross is a managed junction, with its own
// intersection: lane paths numbered per junction, geometry, conflict zones,
// and the footprint clearances once applied. A road between two managed
// junctions is the exit lane of one and the approach lane of the next, so a
// robot's route is a list of legs, one per managed junction it crosses, each
// leg's exit lane the next leg's approach lane.
//
// Until issue 32 the run handles one junction: LoadNetwork refuses several
// with the message of the one-junction loader; the types already hold several.
#include <csignal>
#include <string>
#include <string_view>
#include <vector>

#include "network/sumo_network.hpp"

namespace intman {

// One crossing of a managed junction.
struct RouteLeg {
  std::string junction;  // SUMO junction id of a managed junction
  int lane = 0;          // the lane path taken through it (SumoLanePath::id, per junction)
  bool operator==(const RouteLeg&) const = default;
};

// Where a lane path of one junction goes on as a lane path of the next
// (docs/design.md §18.2): x_next = x − offset_m, and a robot leaves this
// junction's region for the next one's where x reaches split_m.
struct LegLink {
  RouteLeg from;
  RouteLeg to;
  double offset_m = 0.0;  // Δ [m]
  double split_m = 0.0;   // w + L [m]
};

// A network's links by the leg they leave, for a world that moves a robot
// along its route leg by leg and reports it on its current leg.
class LegLinks {
 public:
  LegLinks() = default;
  // Throws std::invalid_argument for two links out of one leg.
  explicit LegLinks(const std::vector<LegLink>& links);
  // The link out of `leg`, or null where it leaves the network.
  const LegLink* Out(const RouteLeg& leg) const;
  // Throws std::invalid_argument (naming robot `id`) where two successive
  // legs of `route` are not linked.
  void CheckRoute(int id, const std::vector<RouteLeg>& route) const;
  // A robot at x on leg `leg` of `route`: on to the leg whose region it has
  // reached, x in that leg's coordinate. Returns how far its coordinate moved
  // (the sum of the offsets passed) [m].
  double Advance(const std::vector<RouteLeg>& route, size_t& leg, double& x) const;

 private:
  std::vector<LegLink> links_;  // sorted by (from.junction, from.lane)
};

struct NetworkOptions {
  SumoNetworkOptions geometry;
  // Load a network of several managed junctions. Off (the run's setting):
  // refused in one line, as the one-junction loader does, until issue 32
  // lifts it; on, for the tests of these types.
  bool several_junctions = false;
};

struct Network {
  std::string net_file;                     // the .net.xml it was loaded from
  std::vector<SumoIntersection> junctions;  // the managed junctions, by junction id; >= 1

  // The managed junction `id`, or null.
  const SumoIntersection* Find(std::string_view id) const;
  // The managed junction that SUMO edge `edge` leads into (the edge is one of
  // its approaches), or null: an edge ends at one junction.
  const SumoIntersection* Entered(std::string_view edge) const;
  // The path of a leg; throws std::out_of_range for a junction or lane the
  // network lacks.
  const SumoLanePath& PathOf(const RouteLeg& leg) const;
};

// Loads every managed junction of a SUMO network (LoadSumoJunctions). Throws
// InputError("FILE: problem") as LoadSumoIntersection does, the refusal of
// several junctions included unless options.several_junctions.
Network LoadNetwork(const std::string& net_xml_path, const NetworkOptions& options = {});

// Pads every junction for rigid robots of this size whose true front lies
// within `tracking_error_bound_m` b of the planned one (paper §VI), as the
// run prepares its intersection: the footprint clearances of each junction
// (ComputeFootprintClearances), each conflict zone entered b earlier and left
// b later and the rear-end gap 2b longer, applied (ApplyFootprintClearances).
// Throws std::invalid_argument as those do (naming the junction, on a network
// of several), and Interrupted once `interrupted` is set.
void ApplyRobotFootprint(Network& network, double robot_length_m, double robot_width_m,
                         double tracking_error_bound_m,
                         const volatile std::sig_atomic_t* interrupted = nullptr);

// The network of one intersection loaded before (padded, for instance).
Network NetworkOf(SumoIntersection intersection, std::string net_file = {});

// "EDGE" of the SUMO lane id "EDGE_INDEX" (the id itself if it has no index).
std::string EdgeOfSumoLane(std::string_view lane_id);

// The SUMO edges of a route: its first leg's approach edge, then every leg's
// exit edge. Throws std::invalid_argument where a leg's exit lane is not the
// next leg's approach lane, or for an empty route; std::out_of_range as PathOf.
std::vector<std::string> RouteEdges(const Network& network, const std::vector<RouteLeg>& route);

}  // namespace intman
