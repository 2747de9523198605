#pragma once
// A run prepared in-process: everything `intman run` does between reading the
// scenario and stepping the world, as functions a harness can call for
// thousands of streams in one process (the network-derived geometry is
// computed once per network and robot size, in a NetworkCache).
#include <csignal>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "demand/stream_generator.hpp"
#include "intman/coordination_strategy.hpp"
#include "intman/trajectory_solver.hpp"
#include "network/network.hpp"
#include "network/sumo_network.hpp"
#include "run/network_links.hpp"
#include "run/run_config.hpp"
#include "run/run_observer.hpp"
#include "run/run_spec.hpp"
#include "run/world_registry.hpp"
#include "scenario/scenario.hpp"
#include "world/backend.hpp"

namespace intman {

// A network's managed junctions, with the footprint clearances of one robot
// size applied (docs/design.md §2.3: the 1-D model then keeps SUMO's rectangles apart).
struct PreparedNetwork {
  std::string net_file;
  // Its junctions; on a network of several, with the regions a network run
  // plans in (ChainedRegions, docs/design.md §18.4).
  Network network;
  std::vector<ChainedLink> links;  // of the padded network; none on one junction
  bool several_junctions() const { return network.junctions.size() > 1; }
  // The only junction, for what runs on one (the first on a network).
  const SumoIntersection& intersection() const { return network.junctions.front(); }
};

// Loads `net_file` and pads its junctions for the scenario's robots, as a
// run does (docs/design.md §2.3); `several_junctions` as LoadNetwork's option.
// Throws InputError naming the scenario file, and Interrupted once
// `interrupted` is set (padding a grid of junctions takes seconds).
PreparedNetwork PrepareNetwork(const ScenarioConfig& scenario, const std::string& net_file,
                               bool several_junctions,
                               const volatile std::sig_atomic_t* interrupted = nullptr);

// Every lane's robots can stop within its approach (a robot at its speed
// bound at the RoI entry), so that (9) can hold at arrival; throws
// InputError naming the scenario file and the lane otherwise.
void CheckApproaches(const ScenarioConfig& scenario, const Geometry& geometry);

// Throws InputError (one line naming the scenario file) where the scenario's
// traffic.entry_rates cannot apply: on one junction, or to robots of a route
// file.
void CheckEntryRatesApply(const ScenarioConfig& scenario, const PreparedNetwork& network);

// Prepared networks by (network file, robot length, robot width).
class NetworkCache {
 public:
  // `interrupted`: the command's flag, which preparing a network polls.
  explicit NetworkCache(const volatile std::sig_atomic_t* interrupted = nullptr)
      : interrupted_(interrupted) {}
  // Loads and pads the scenario's network, or gives the one prepared before;
  // a network of several junctions only with `several_junctions`, its links
  // found and its regions chained. Throws InputError naming the scenario file.
  std::shared_ptr<const PreparedNetwork> Get(const ScenarioConfig& scenario,
                                             bool several_junctions = false);
  size_t size() const { return networks_.size(); }

 private:
  // By network file, robot length, width and tracking error bound.
  std::map<std::tuple<std::string, double, double, double>, std::shared_ptr<const PreparedNetwork>>
      networks_;
  const volatile std::sig_atomic_t* interrupted_;
};

// A run ready to start: its network, its robots, its controller's settings, its
// solver and its policy (single use: a policy may keep state, as random does).
struct PreparedRun {
  ScenarioConfig scenario;
  RunConfig config;
  // The world it runs in, as its entry prepared it (world_registry.hpp).
  std::shared_ptr<const World> world;
  std::shared_ptr<const PreparedNetwork> network;
  std::vector<TentativeRobot> stream;
  RunSpec spec;
  std::unique_ptr<TrajectorySolver> solver;
  // The policy, as the controller's strategy; null for a baseline that runs
  // without the controller (sumo-native).
  std::unique_ptr<CoordinationStrategy> strategy;
  const Geometry& geometry() const { return network->intersection().geometry; }
  bool world_driven() const { return !strategy; }
};

// Checks the configuration (RunConfig::Validate), the validated scenario and
// the configuration against each other and against the network, and prepares
// everything but the world's start: the world of `config.world` (or the
// world-driven entry of the scenario's policy) from `worlds`. Throws
// InputError (one line naming the file or option) on bad input.
PreparedRun PrepareRun(ScenarioConfig scenario, RunConfig config, const WorldRegistry& worlds,
                       NetworkCache& networks);

// The prepared run's world, started (WorldContext: what the world may use).
std::unique_ptr<Backend> StartBackend(const PreparedRun& run, const WorldContext& context = {});

// Shuts a world down on every way out of a scope (an exception, an
// interruption): stopping every robot is the lab's first safety rule. Now()
// shuts it down where its errors may still be reported; the destructor does it
// otherwise, and then lets no error of its own hide the one on its way out.
class ScopedShutdown {
 public:
  explicit ScopedShutdown(Backend& backend) : backend_(backend) {}
  ScopedShutdown(const ScopedShutdown&) = delete;
  ScopedShutdown& operator=(const ScopedShutdown&) = delete;
  ~ScopedShutdown();
  void Now();

 private:
  Backend& backend_;
  bool done_ = false;
};

// Runs the prepared stream on its started world: the controller's run loop
// (RunStream), or the world's own logic for sumo-native (RunWorldDrivenStream).
RunResult RunPrepared(PreparedRun& run, Backend& backend,
                      const std::vector<RunObserver*>& observers);

// Starts the world, runs the stream with the observers, and shuts the world
// down whatever happens (an exception, an interruption) before returning.
RunResult Execute(PreparedRun& run, const std::vector<RunObserver*>& observers,
                  const WorldContext& context = {});

}  // namespace intman
