#pragma once
// SUMO scenario files of a scenario's robots (docs/design.md §3.3): the demand as a
// SUMO route file in two forms, the .sumocfg that runs it with plain SUMO, and
// the self-contained scenario directory that `intman scenario generate` writes.
//
// - Explicit vehicles: one <vehicle> per robot of GenerateStream, with its
//   tentative time, lane, initial speed, bounds and priority. Every backend
//   reads this very file (ReadVehicleRouteFile), so a stream is reproducible
//   across backends; every double is written so that it reads back bitwise.
// - SUMO-native flows: per lane and per piece of the piecewise-constant rate
//   λ_l(t), a Poisson <flow period="exp(λ)">; SUMO draws the arrivals itself,
//   so SUMO's own tools run it (sumo -c scenario.sumocfg); intman run reads the explicit form.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "demand/stream_generator.hpp"
#include "network/network.hpp"
#include "network/sumo_network.hpp"
#include "scenario/scenario.hpp"

namespace intman {

enum class DemandForm {
  kVehicles,  // "vehicles": explicit <vehicle> elements
  kFlows,     // "flows": SUMO-native Poisson <flow> elements
};
std::string_view to_string(DemandForm form);
// Throws InputError listing the accepted names for anything else.
DemandForm ParseDemandForm(std::string_view text);

// The priority r_i of a vehicle or vType, as a <param> (SUMO has no such attribute).
inline constexpr std::string_view kPriorityParam = "intman.priority";

// --- explicit vehicles -------------------------------------------------------

// A <routes> document: one <vType> per distinct robot class (length, width =
// lane width, vmax, umax, umin), one <route id="laneN"> per lane and the
// robots as <vehicle id="rID"> in order of tentative time (ties by lane).
// Throws InputError if a robot's lane is not in `net`.
std::string VehicleRouteFileText(const ScenarioConfig& config, const SumoIntersection& net,
                                 const std::vector<TentativeRobot>& robots);
// The same on a network: with one junction the text above; a robot whose
// route crosses several junctions, or any robot of a network of several
// junctions (lane ids are per junction), gets its edges as a nested <route>
// (RouteEdges of its route).
std::string VehicleRouteFileText(const ScenarioConfig& config, const Network& network,
                                 const std::vector<TentativeRobot>& robots);

// Reads the robots of an explicit-vehicles route file: vTypes, routes (by
// reference or nested), vehicles. A robot's lane is the path of `net` that
// starts on the route's first edge at departLane and ends on its last edge;
// vmax = maxSpeed capped by the lowest speed limit along that path (so
// departSpeed must not exceed it either), L = length, umax = accel, umin = -decel, r = the
// intman.priority param (of the vehicle, else of its vType, else 1), t_tentative
// = depart (in [0, config.timing.duration_s)), v_initial = departSpeed. Robot
// ids come from vehicle ids "rN" or "N". Returns the robots sorted like
// GenerateStream (by t_tentative, ties by lane). Every problem, <flow>
// elements included, is an InputError "PATH:LINE: vehicle 'r17': field: problem".
// Each robot's route is the one leg through `net`.
std::vector<TentativeRobot> ReadVehicleRouteFile(const std::string& path,
                                                 const SumoIntersection& net,
                                                 const ScenarioConfig& config);
// The same on a network: a route lists any number of edges, the approach of
// a managed junction, then at every junction crossed an exit that the
// vehicle's lane leads to, which is the route's last edge or the approach of
// the next junction (legs: one per junction crossed, the first on
// departLane, each next one on the lane the previous one ends on). A route
// not connected so is refused in one line naming the route and its first
// break. With one junction, a route is its approach and its exit, as above.
// vmax is capped by the lowest speed limit along the route.
std::vector<TentativeRobot> ReadVehicleRouteFile(const std::string& path, const Network& network,
                                                 const ScenarioConfig& config);

// --- SUMO-native flows -----------------------------------------------------

// Per lane and per piece of LaneRateSchedule(config.traffic, lane,
// duration_s, seed) with a rate > 0, a <flow id="laneN_K"> (K the piece's
// index) of rate λ over the piece, departSpeed="random" (uniform on [0, vmax]).
// Each lane's type is a <vTypeDistribution> of one vType per priority with
// its probability (one of priority 1 with homogeneous parameters), all at
// the lane's vmax (EffectiveVmax: the scenario's, capped by the path's speed
// limit): SUMO draws the priorities, and the lane fixes vmax.
// Validates the config and its lane maps against `net` (InputError).
std::string FlowRouteFileText(const ScenarioConfig& config, const SumoIntersection& net,
                              uint64_t seed);

struct FlowSpec {
  std::string id;
  int lane = 0;        // lane id of `net`
  double begin_s = 0;  // [s]
  double end_s = 0;    // [s]
  double rate = 0;     // Poisson rate λ [robots/lane/s]
  std::string type;    // vType or vTypeDistribution id
};
// The flows of a flows-form route file, in file order, after checking the
// whole file (vTypes, vTypeDistributions, routes, flows; lanes against `net`).
// Throws InputError "PATH:LINE: flow 'lane1_0': field: problem".
std::vector<FlowSpec> ReadFlowRouteFile(const std::string& path, const SumoIntersection& net);
// ReadFlowRouteFile, for its checks only.
void ValidateFlowRouteFile(const std::string& path, const SumoIntersection& net);

// --- streams and scenario directories --------------------------------------

// The robots of a scenario: ReadVehicleRouteFile(config.routes) when routes is
// set, else GenerateStream(config, net.geometry, config.seed, net.junction_id).
std::vector<TentativeRobot> LoadStream(const ScenarioConfig& config, const SumoIntersection& net);
// The same on a network; generated robots need one junction until issue 32
// (InputError naming the scenario otherwise).
std::vector<TentativeRobot> LoadStream(const ScenarioConfig& config, const Network& network);

// A .sumocfg running `net_file` with `route_files` (paths as SUMO should see
// them, relative to the .sumocfg's directory) from 0 to duration + drain
// limit, at the scenario's simulation step, with the ballistic update,
// junction collision checks (warn only), no teleporting and the scenario's
// seed (reduced to SUMO's 31-bit seed range).
std::string SumoConfigText(const ScenarioConfig& config, const std::string& net_file,
                           const std::string& route_files);

// The files of a scenario directory.
inline constexpr std::string_view kScenarioToml = "scenario.toml";
inline constexpr std::string_view kScenarioSumocfg = "scenario.sumocfg";
inline constexpr std::string_view kRobotsRouteFile = "robots.rou.xml";

struct ScenarioDirectoryInfo {
  std::filesystem::path dir;   // where it was written
  std::string net_file;        // the network copy's file name, e.g. "warehouse.net.xml"
  size_t robots = 0;           // robots written (vehicles form); 0 for flows
  double expected_robots = 0;  // ExpectedRobots, or the robots read from config.routes
};
// Writes a self-contained SUMO scenario directory: NAME.net.xml (a copy of the
// resolved network), robots.rou.xml (the demand in `form`), scenario.sumocfg
// and scenario.toml (the effective scenario, network and routes pointing at
// the copies), atomically: the directory appears complete or not at all
// (replacing one that was there). Throws InputError for a bad scenario, a
// network that does not load, lane maps naming lanes the network lacks, or
// the flows form of a scenario whose robots come from a routes file.
ScenarioDirectoryInfo WriteScenarioDirectory(const std::filesystem::path& dir,
                                             const ScenarioConfig& config, DemandForm form);

// The same for a network of several junctions, in the vehicles form: the
// robots drawn on it by the caller (their routes of many edges), `expected`
// of them on average.
ScenarioDirectoryInfo WriteNetworkScenarioDirectory(const std::filesystem::path& dir,
                                                    const ScenarioConfig& config,
                                                    const Network& network,
                                                    const std::vector<TentativeRobot>& robots,
                                                    double expected_robots);

}  // namespace intman
