#include "run/prepared_run.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <map>

#include "demand/route_file.hpp"
#include "intman/policy_registry.hpp"
#include "network/network.hpp"
#include "run/fault_injection.hpp"
#include "run/native_run.hpp"
#include "run/network_routes.hpp"
#include "run/network_run_loop.hpp"
#include "run/run_loop.hpp"
#include "scenario/policy_context.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"

namespace intman {

PreparedNetwork PrepareNetwork(const ScenarioConfig& sc, const std::string& net_file,
                               bool several_junctions,
                               const volatile std::sig_atomic_t* interrupted) {
  const double b = sc.robots.tracking_error_bound_m;
  PreparedNetwork network;
  network.net_file = net_file;
  network.network = LoadNetwork(net_file, {.several_junctions = several_junctions});
  for (const SumoIntersection& junction : network.network.junctions)
    for (const auto& lane : junction.geometry.lanes())
      if (sc.robots.width_m > lane.width_m + 1e-9)
        throw InputError(fmt::format("{}: robots.width_m: {} m is wider than lane {} ({} m)",
                                     sc.source_path, sc.robots.width_m, lane.id, lane.width_m));
  // Rigid bodies on the network's bends: pad the conflict zones and the
  // rear-end gap so that the 1-D model keeps SUMO's posed rectangles apart.
  // Tracking errors up to b (paper §VI): a robot's true front lies within b
  // of its planned one, so its true footprint stays within the planned one
  // grown by b at both ends. Planning with L̂ = L + 2b: each conflict zone
  // starts b earlier and ends b later, and (6) keeps 2b more.
  try {
    ApplyRobotFootprint(network.network, sc.robots.length_m, sc.robots.width_m, b, interrupted);
  } catch (const std::invalid_argument& e) {
    throw InputError(fmt::format("{}: robots {} m x {} m (tracking error bound {} m) on {}: {}",
                                 sc.source_path, sc.robots.length_m, sc.robots.width_m, b, net_file,
                                 e.what()));
  }
  return network;
}

void CheckApproaches(const ScenarioConfig& sc, const Geometry& geometry) {
  for (const auto& lane : geometry.lanes()) {
    const double v = EffectiveVmax(sc, lane);
    if (v * v > 2.0 * std::abs(sc.robots.umin_mps2) * lane.approach_length_m)
      throw InputError(
          fmt::format("{}: lane {}: a robot at {} m/s cannot stop within the approach "
                      "of {} m, so (9) cannot hold at arrival",
                      sc.source_path, lane.id, v, lane.approach_length_m));
  }
}

namespace {

// Two lane paths of one junction onto one lane would bring their robots
// together on the link unplanned (docs/design.md §18.3): refused in one line.
void CheckOneLinkIntoEachPath(const ScenarioConfig& sc, const PreparedNetwork& network) {
  std::map<std::pair<std::string, int>, const ChainedLink*> into;
  for (const ChainedLink& l : network.links) {
    const auto [it, added] = into.try_emplace({l.to_junction, l.to_path}, &l);
    if (!added)
      throw InputError(fmt::format(
          "{}: {}: lane paths {} and {} of junction '{}' both go onto lane '{}' into '{}': a "
          "network run needs one lane path onto each link (give each its own lane)",
          sc.source_path, network.net_file, it->second->from_path, l.from_path, l.from_junction,
          l.lane, l.to_junction));
  }
}

}  // namespace

std::shared_ptr<const PreparedNetwork> NetworkCache::Get(const ScenarioConfig& sc,
                                                         bool several_junctions) {
  const std::string net_file = ResolveNetworkPath(sc.network);
  const double b = sc.robots.tracking_error_bound_m;
  const auto key = std::make_tuple(net_file, sc.robots.length_m, sc.robots.width_m, b);
  if (auto it = networks_.find(key); it != networks_.end()) {
    if (it->second->several_junctions() && !several_junctions)
      PrepareNetwork(sc, net_file, false);  // throws the one-junction refusal
    return it->second;
  }
  auto network = std::make_shared<PreparedNetwork>(
      PrepareNetwork(sc, net_file, several_junctions, interrupted_));
  if (network->several_junctions()) {
    network->links = ChainedLinks(network->network, sc.robots.length_m);
    CheckOneLinkIntoEachPath(sc, *network);
    try {
      network->network = ChainedRegions(std::move(network->network), network->links);
    } catch (const std::invalid_argument& e) {
      throw InputError(
          fmt::format("{}: the regions of {}'s links: {}", sc.source_path, net_file, e.what()));
    }
  }
  networks_.emplace(key, network);
  return network;
}

namespace {

// The controller's strategy for the scenario's policy; none for a
// world-driven entry (its world's own logic drives the robots).
std::unique_ptr<CoordinationStrategy> MakeStrategy(const ScenarioConfig& sc,
                                                   const WorldEntry& entry) {
  if (entry.world_driven()) return nullptr;
  try {
    return BuiltinPolicies().MakeStrategy(PolicySpec::Parse(sc.policy), ScenarioPolicyContext(sc));
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("--policy: ") + e.what());
  } catch (const InputError& e) {  // a plug-in's (a Python policy's): kept nested, for its cause
    std::throw_with_nested(InputError(std::string("--policy: ") + e.what()));
  }
}

// A robot farther than b plus this from its plan is off it: far above an exact
// world's rounding (1e-13 m), far below anything a fault does in a step.
constexpr double kOffPlanTolerance_m = 1e-6;

// Each junction's coordination offset (docs/design.md §18.2): junction i of
// the network staggered at (i mod T_c/h) h, or as the scenario names them.
// Throws InputError where offsets are asked of one junction or name a
// junction the network does not manage.
std::map<std::string, double> JunctionOffsets(const ScenarioConfig& sc,
                                              const PreparedNetwork& network) {
  const CoordinationOffsets& o = sc.timing.coordination_offsets;
  if (o.mode == "in_phase") return {};
  const std::string source = sc.source_path.empty() ? "scenario" : sc.source_path;
  if (!network.several_junctions())
    throw InputError(fmt::format(
        "{}: timing.coordination_offsets: for a network of several junctions ({} has one, which "
        "coordinates at kT_c)",
        source, network.net_file));
  std::map<std::string, double> out;
  const auto& junctions = network.network.junctions;
  if (o.mode == "staggered") {
    const long per_period = std::lround(sc.timing.coordination_period_s / sc.timing.plan_step_s);
    for (size_t i = 0; i < junctions.size(); ++i)
      out[junctions[i].junction_id] =
          static_cast<double>(static_cast<long>(i) % per_period) * sc.timing.plan_step_s;
    return out;
  }
  for (const auto& [junction, offset] : o.by_junction_s) {
    const bool managed = std::any_of(junctions.begin(), junctions.end(),
                                     [&](const auto& j) { return j.junction_id == junction; });
    if (!managed)
      throw InputError(fmt::format(
          "{}: timing.coordination_offsets.{}: {} manages no junction '{}' (see intman network "
          "check)",
          source, junction, network.net_file, junction));
    out[junction] = offset;
  }
  return out;
}

// The run loop's settings: the scenario's, the configuration's, the world's.
RunSpec MakeSpec(const PreparedRun& run) {
  const ScenarioConfig& sc = run.scenario;
  const RunConfig& c = run.config;
  RunSpec spec;
  spec.scenario = sc.name;
  spec.policy = sc.policy;
  spec.backend = c.world;
  spec.seed = sc.seed;
  spec.sim_step_s = sc.timing.sim_step_s;
  spec.robot_width_m = sc.robots.width_m;
  spec.duration_s = sc.timing.duration_s;
  spec.warmup_s = sc.timing.warmup_s;
  spec.drain_limit_s = sc.timing.drain_limit_s;
  spec.controller.plan_step_s = sc.timing.plan_step_s;
  spec.controller.coordination_period_s = sc.timing.coordination_period_s;
  spec.controller.horizon_s = sc.timing.horizon_s;
  spec.coordination_offsets_s = JunctionOffsets(sc, *run.network);
  spec.controller.rear_end_check_interval_s = sc.rear_end_check ? sc.timing.sim_step_s : 0.0;
  // Off its plan beyond b, plus the rounding of an exact world (docs/design.md §17.4).
  spec.controller.fault_tolerance = {sc.fault_tolerant, sc.timing.sim_step_s,
                                     sc.robots.tracking_error_bound_m + kOffPlanTolerance_m};
  spec.scenario_echo = ScenarioToJson(sc);
  spec.net_file = run.network->net_file;
  spec.show_progress = c.show_progress;
  spec.save_problems = c.save_problems;
  spec.fallback_solver = c.fallback_solver;
  spec.interrupted = c.interrupted;
  run.world->Adjust(spec);
  return spec;
}

// What a run on a network of several junctions needs (docs/design.md §18.4):
// a world that moves robots leg by leg (the kinematic world, SUMO on routes
// of many edges, under the controller's policies or SUMO's own), no faults,
// and approaches, from the boundary and on every link, in which a robot can
// stop.
void CheckNetworkRun(const PreparedRun& run) {
  const ScenarioConfig& sc = run.scenario;
  const std::string source = sc.source_path.empty() ? "scenario" : sc.source_path;
  const bool leg_by_leg = run.config.world == "kinematic" || run.config.world == "sumo";
  if (!leg_by_leg)
    throw InputError(fmt::format(
        "--backend {}: {} has {} managed junctions, and a network of junctions runs in the "
        "kinematic world or SUMO for now (--backend kinematic or sumo)",
        run.config.world, run.network->net_file, run.network->network.junctions.size()));
  if (!sc.faults.faults.empty())
    throw InputError(source + ": faults: not on a network of several junctions yet");
  CheckBoundaryApproaches(sc, run.network->network, run.network->links);
  CheckChainedApproaches(sc, run.network->network, run.network->links);
}

// A route file's routes on a network: each starts where robots enter (a lane
// path no link leads onto) and goes on along the links until it leaves.
void CheckNetworkRoutes(const PreparedRun& run) {
  const std::vector<RouteLeg> entries = EntryPaths(run.network->network, run.network->links);
  for (const TentativeRobot& r : run.stream) {
    if (r.route.empty())
      throw InputError(fmt::format("{}: robot {}: no route", run.scenario.routes, r.params.id));
    const RouteLeg& first = r.route.front();
    const bool entry = std::find(entries.begin(), entries.end(), first) != entries.end();
    if (!entry || r.route != OnwardRoute(first, run.network->links))
      throw InputError(fmt::format(
          "{}: robot {}: its route {} junction '{}' lane path {}{} (docs/design.md §18.4: a "
          "route enters where no link leads on and goes on along the links)",
          run.scenario.routes, r.params.id, entry ? "from" : "starts at", first.junction,
          first.lane,
          entry ? " does not go on along the links to the network's boundary"
                : ", where a link leads on"));
  }
}

}  // namespace

PreparedRun PrepareRun(ScenarioConfig scenario, RunConfig config, const WorldRegistry& worlds,
                       NetworkCache& networks) {
  config.Validate(worlds);
  PreparedRun run;
  run.scenario = std::move(scenario);
  run.config = std::move(config);
  const ScenarioConfig& sc = run.scenario;
  const RunConfig& c = run.config;
  const WorldEntry& entry = worlds.Select(c.world, sc.policy);
  run.world = entry.prepare(c, run.scenario);  // may adjust the scenario (the lab's values)
  run.strategy = MakeStrategy(sc, entry);
  run.network = networks.Get(sc, /*several_junctions=*/true);
  run.world->Check(run);
  if (run.network->several_junctions()) {
    CheckNetworkRun(run);
  } else {
    CheckApproaches(sc, run.geometry());
  }
  CheckEntryRatesApply(sc, *run.network);
  // The robots: the scenario's route file (a generated scenario directory, or
  // one's own SUMO routes) or its traffic drawn with its seed.
  const std::string rates_option = c.RatesOption();
  if (!sc.routes.empty() && !rates_option.empty())
    throw InputError(rates_option + ": the robots of this scenario come from its route file " +
                     sc.routes +
                     "; generate a scenario with other rates instead (intman scenario generate)");
  if (run.world->uses_stream())
    run.stream = run.network->several_junctions() && sc.routes.empty()
                     ? NetworkStream(sc, run.network->network, run.network->links, sc.seed)
                     : LoadStream(sc, run.network->network);
  if (run.network->several_junctions() && !sc.routes.empty()) CheckNetworkRoutes(run);
  run.spec = MakeSpec(run);
  if (!sc.faults.faults.empty()) {
    // Faults change what a robot does with its plan; a world-driven run has none.
    if (run.world_driven())
      throw InputError(
          fmt::format("{}: faults: not with --policy {}, whose world drives the robots",
                      sc.source_path.empty() ? "scenario" : sc.source_path, sc.policy));
    CheckFaults(sc.faults, run.geometry(), run.world->uses_stream() ? &run.stream : nullptr,
                run.world->bodies());
    run.spec.faults =
        std::make_shared<FaultInjection>(sc.faults, FaultSeed(sc.faults, sc.seed), run.geometry());
  }
  try {
    run.solver = MakeSolver(c.solver);
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("--solver: ") + e.what());
  }
  return run;
}

std::unique_ptr<Backend> StartBackend(const PreparedRun& run, const WorldContext& context) {
  std::unique_ptr<Backend> world = run.world->Start(run, context);
  // The same faults under every world: a layer on the contract (docs/design.md §17).
  if (run.spec.faults) return WithFaults(std::move(world), run.spec.faults);
  return world;
}

ScopedShutdown::~ScopedShutdown() {
  if (done_) return;
  try {
    backend_.Shutdown();
  } catch (...) {  // NOLINT(bugprone-empty-catch): the error on its way out wins
  }
}

void ScopedShutdown::Now() {
  if (done_) return;
  done_ = true;
  backend_.Shutdown();
}

RunResult Execute(PreparedRun& run, const std::vector<RunObserver*>& observers,
                  const WorldContext& context) {
  std::unique_ptr<Backend> backend = StartBackend(run, context);
  ScopedShutdown shutdown(*backend);
  RunResult result = RunPrepared(run, *backend, observers);
  shutdown.Now();
  return result;
}

RunResult RunPrepared(PreparedRun& run, Backend& backend,
                      const std::vector<RunObserver*>& observers) {
  if (run.world_driven())
    return RunWorldDrivenStream(run.network->network, run.network->links, backend, run.stream,
                                run.spec, observers);
  if (run.network->several_junctions())
    return RunNetworkStream(run.network->network, run.network->links, backend, *run.solver,
                            *run.strategy, run.stream, run.spec, observers);
  return RunStream(run.network->network, backend, *run.solver, *run.strategy, run.stream, run.spec,
                   observers);
}

void CheckEntryRatesApply(const ScenarioConfig& sc, const PreparedNetwork& network) {
  if (sc.traffic.entry_rates.empty()) return;
  const std::string source = sc.source_path.empty() ? "scenario" : sc.source_path;
  if (!network.several_junctions())
    throw InputError(fmt::format(
        "{}: traffic.entry_rates: for a network of several junctions ({} has one: give its "
        "lanes' rates in traffic.lane_rates)",
        source, network.net_file));
  if (!sc.routes.empty())
    throw InputError(fmt::format(
        "{}: traffic.entry_rates: the robots come from the route file {}, which entry rates do "
        "not change",
        source, sc.routes));
}

}  // namespace intman
