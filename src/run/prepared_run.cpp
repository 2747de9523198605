#include "run/prepared_run.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>

#include "backends/sumo_backend.hpp"
#include "demand/route_file.hpp"
#include "intman/policy_registry.hpp"
#include "network/footprint_clearance.hpp"
#include "run/native_run.hpp"
#include "run/run_loop.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"

namespace intman {

std::shared_ptr<const PreparedNetwork> NetworkCache::Get(const ScenarioConfig& sc) {
  const std::string net_file = ResolveNetworkPath(sc.network);
  const double b = sc.robots.tracking_error_bound_m;
  const auto key = std::make_tuple(net_file, sc.robots.length_m, sc.robots.width_m, b);
  if (auto it = networks_.find(key); it != networks_.end()) return it->second;
  auto network = std::make_shared<PreparedNetwork>();
  network->net_file = net_file;
  network->intersection = LoadSumoIntersection(net_file);
  SumoIntersection& intersection = network->intersection;
  for (const auto& lane : intersection.geometry.lanes())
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
    FootprintClearances clearances =
        ComputeFootprintClearances(intersection, sc.robots.length_m, sc.robots.width_m);
    for (LaneClearance& c : clearances.lanes) {
      c.entry_padding_m += b;
      c.exit_padding_m += b;
      c.rear_end_clearance_m += 2 * b;
    }
    ApplyFootprintClearances(intersection, clearances);
  } catch (const std::invalid_argument& e) {
    throw InputError(fmt::format("{}: robots {} m x {} m (tracking error bound {} m) on {}: {}",
                                 sc.source_path, sc.robots.length_m, sc.robots.width_m, b, net_file,
                                 e.what()));
  }
  networks_.emplace(key, network);
  return network;
}

PreparedRun PrepareRun(ScenarioConfig scenario, RunChoices choices, NetworkCache& networks) {
  PreparedRun run;
  run.scenario = std::move(scenario);
  run.choices = std::move(choices);
  const ScenarioConfig& sc = run.scenario;
  const RunChoices& c = run.choices;
  if (c.backend != "sumo" && c.backend != "kinematic") {
    if (c.backend == "lab")
      throw InputError("--backend: 'lab' is not part of this build yet (use sumo or kinematic)");
    throw InputError("--backend: unknown backend '" + c.backend + "' (known: sumo, kinematic)");
  }
  if (c.backend != "sumo" && (!c.traci.empty() || c.gui || !c.sumo_args.empty()))
    throw InputError(std::string("--") +
                     (!c.traci.empty() ? "traci"
                      : c.gui          ? "gui"
                                       : "(SUMO options after --)") +
                     ": only with --backend sumo");
  if (sc.policy == kSumoNativePolicy) {
    if (c.backend != "sumo")
      throw InputError(
          fmt::format("--policy {}: only with --backend sumo (SUMO's own logic drives the robots)",
                      kSumoNativePolicy));
  } else {
    try {
      run.strategy = MakeStrategy(sc.policy, sc.seed);
    } catch (const std::invalid_argument& e) {
      throw InputError(std::string("--policy: ") + e.what());
    }
  }

  run.network = networks.Get(sc);
  const Geometry& geometry = run.network->intersection.geometry;
  for (const auto& lane : geometry.lanes()) {
    const double v = EffectiveVmax(sc, lane);
    if (v * v > 2.0 * std::abs(sc.robots.umin_mps2) * lane.approach_length_m)
      throw InputError(
          fmt::format("{}: lane {}: a robot at {} m/s cannot stop within the approach "
                      "of {} m, so (9) cannot hold at arrival",
                      sc.source_path, lane.id, v, lane.approach_length_m));
  }
  // The robots: the scenario's route file (a generated scenario directory, or
  // one's own SUMO routes) or its traffic drawn with its seed.
  if (!sc.routes.empty() && !c.rates_option.empty())
    throw InputError(c.rates_option + ": the robots of this scenario come from its route file " +
                     sc.routes +
                     "; generate a scenario with other rates instead (intman scenario generate)");
  run.stream = LoadStream(sc, run.network->intersection);

  RunSpec& spec = run.spec;
  spec.scenario = sc.name;
  spec.policy = sc.policy;
  spec.backend = c.backend;
  spec.seed = sc.seed;
  spec.sim_step_s = sc.timing.sim_step_s;
  spec.robot_width_m = sc.robots.width_m;
  spec.duration_s = sc.timing.duration_s;
  spec.warmup_s = sc.timing.warmup_s;
  spec.drain_limit_s = sc.timing.drain_limit_s;
  spec.controller.plan_step_s = sc.timing.plan_step_s;
  spec.controller.coordination_period_s = sc.timing.coordination_period_s;
  spec.controller.horizon_s = sc.timing.horizon_s;
  spec.controller.rear_end_check_interval_s = sc.rear_end_check ? sc.timing.sim_step_s : 0.0;
  spec.scenario_echo = ScenarioToJson(sc);
  spec.net_file = run.network->net_file;
  spec.show_progress = c.show_progress;
  spec.save_problems = c.save_problems;
  spec.fallback_solver = c.fallback_solver;

  run.solver = MakeSolver(c.solver);
  return run;
}

std::unique_ptr<Backend> StartBackend(const PreparedRun& run) {
  const ScenarioConfig& sc = run.scenario;
  const RunChoices& c = run.choices;
  std::unique_ptr<Backend> backend;
  if (c.backend == "sumo") {
    SumoBackendOptions so;
    so.net_file = run.network->net_file;
    so.step_s = run.spec.sim_step_s;
    so.seed = sc.seed;
    so.robot_width_m = sc.robots.width_m;
    so.extra_args = c.sumo_args;
    if (run.world_driven()) so.native = SumoNativeVehicles{};
    if (!c.traci.empty()) {
      const auto colon = c.traci.rfind(':');
      int port = 0;
      if (colon == std::string::npos ||
          std::from_chars(c.traci.data() + colon + 1, c.traci.data() + c.traci.size(), port).ec !=
              std::errc() ||
          port <= 0 || port > 65535)
        throw InputError("--traci: expected HOST:PORT, got '" + c.traci + "'");
      so.connection = SumoConnection::kTraciAttach;
      so.traci_host = c.traci.substr(0, colon);
      so.traci_port = port;
    } else if (c.gui) {
      so.connection = SumoConnection::kTraciLaunch;
      so.sumo_binary = "sumo-gui";
    }
    backend = MakeSumoBackend(run.network->intersection, so);
  } else {
    backend = MakeKinematicBackend(run.geometry(), run.spec.sim_step_s);
  }
  return backend;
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

RunResult Execute(PreparedRun& run, const std::vector<RunObserver*>& observers) {
  std::unique_ptr<Backend> backend = StartBackend(run);
  ScopedShutdown shutdown(*backend);
  RunResult result = RunPrepared(run, *backend, observers);
  shutdown.Now();
  return result;
}

RunResult RunPrepared(PreparedRun& run, Backend& backend,
                      const std::vector<RunObserver*>& observers) {
  if (run.world_driven())
    return RunWorldDrivenStream(run.geometry(), backend, run.stream, run.spec, observers);
  return RunStream(run.geometry(), backend, *run.solver, *run.strategy, run.stream, run.spec,
                   observers);
}

}  // namespace intman
