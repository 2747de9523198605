#include "run/prepared_run.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>

#include "backends/sumo_backend.hpp"
#include "demand/route_file.hpp"
#include "fleet/fleet_transport.hpp"
#include "intman/policy_registry.hpp"
#include "lab/lab_backend.hpp"
#include "lab/lab_session.hpp"
#include "lab/udp_transport.hpp"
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

namespace {

// What a recorded lab session must match to be replayed by this run.
lab::SessionIdentity LabSessionIdentity(const PreparedRun& run) {
  const ScenarioConfig& sc = run.scenario;
  return {sc.name,
          sc.policy,
          sc.seed,
          sc.timing.sim_step_s,
          run.lab->settings_json,
          sc.timing.duration_s,
          sc.timing.drain_limit_s};
}

// Everything about a lab run that its configuration, the scenario and the
// session to replay already decide, checked before the run writes anything:
// the ring built on the scenario's network, the emulator's frame and bodies,
// every robot's place on the ring (apart from the others, with the scenario's
// footprint), and the header of the session to replay.
void CheckLabRun(const PreparedRun& run) {
  const ScenarioConfig& sc = run.scenario;
  const lab::LabConfig& config = *run.lab;
  const std::shared_ptr<const LabCircuit> circuit = MakeLabCircuit(run);
  if (config.emulator) lab::CheckEmulatorFits(config, sc.robots.length_m, "the scenario's");
  lab::CheckPlacement(config, *circuit, sc.robots.length_m, sc.robots.width_m);
  if (!run.choices.lab_session_replay.empty())
    lab::CheckSessionIdentity(run.choices.lab_session_replay, LabSessionIdentity(run));
}

}  // namespace

PreparedRun PrepareRun(ScenarioConfig scenario, RunChoices choices, NetworkCache& networks) {
  PreparedRun run;
  run.scenario = std::move(scenario);
  run.choices = std::move(choices);
  const ScenarioConfig& sc = run.scenario;
  const RunChoices& c = run.choices;
  if (c.backend != "sumo" && c.backend != "kinematic" && c.backend != "lab")
    throw InputError("--backend: unknown backend '" + c.backend +
                     "' (known: sumo, kinematic, lab)");
  if (c.backend == "lab") {
    if (c.lab_config.empty())
      throw InputError("--backend lab: needs --lab-config FILE (the robots, the mocap, the ring)");
    run.lab = std::make_shared<const lab::LabConfig>(lab::LoadLabConfig(c.lab_config));
    // The lab's parameters (paper §VII.A, or the configuration's) replace the
    // scenario's; its robots are the lab's, looping, not a generated stream.
    ScenarioConfig& s = run.scenario;
    s.robots.vmax_mps = run.lab->vmax_mps;
    for (auto& [lane, v] : s.robots.lane_vmax_mps) v = run.lab->vmax_mps;
    s.robots.tracking_error_bound_m = run.lab->tracking_error_bound_m;
    s.timing.coordination_period_s = run.lab->coordination_period_s;
    s.timing.horizon_s = run.lab->horizon_s;
    s.source_path += " (with " + c.lab_config + ")";
    s.Validate();
  } else if (!c.lab_config.empty()) {
    throw InputError("--lab-config: only with --backend lab");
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
      run.strategy = BuiltinPolicies().MakeStrategy(PolicySpec::Parse(sc.policy),
                                                    {sc.seed, sc.policy_file});
    } catch (const std::invalid_argument& e) {
      throw InputError(std::string("--policy: ") + e.what());
    }
  }

  run.network = networks.Get(sc);
  if (run.lab) CheckLabRun(run);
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
  if (c.backend != "lab") run.stream = LoadStream(sc, run.network->intersection);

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
  if (run.lab) {
    // Plans from predicted states, the coordinated phase computed
    // N_p·Δ_c + δ ahead (paper §VI); the world judged with the robots' own
    // length L, not L + 2b.
    spec.plan_from_predictions = true;
    spec.coordination_lead_s =
        run.lab->max_provisional_robots * run.lab->coordinated_per_robot_s + run.lab->link_delay_s;
    spec.judged_tracking_bound_m = run.lab->tracking_error_bound_m;
  }

  run.solver = MakeSolver(c.solver);
  return run;
}

std::shared_ptr<const LabCircuit> MakeLabCircuit(const PreparedRun& run) {
  try {
    return std::make_shared<const LabCircuit>(run.network->intersection, run.lab->ring_spur_m);
  } catch (const std::invalid_argument& e) {
    throw InputError(fmt::format("{}: {}", run.lab->source_path, e.what()));
  }
}

std::unique_ptr<lab::LabBackend> MakeLabBackend(const PreparedRun& run,
                                                std::shared_ptr<const LabCircuit> circuit,
                                                std::unique_ptr<lab::LabTransport> transport) {
  const ScenarioConfig& sc = run.scenario;
  const lab::LabConfig& config = *run.lab;
  if (!circuit) circuit = MakeLabCircuit(run);
  lab::CheckPlacement(config, *circuit, sc.robots.length_m, sc.robots.width_m);
  lab::LabRobotParams params;
  params.length_m = sc.robots.length_m;
  params.width_m = sc.robots.width_m;
  params.umin_mps2 = sc.robots.umin_mps2;
  params.umax_mps2 = sc.robots.umax_mps2;
  params.vmax_mps = config.vmax_mps;
  if (sc.parameter_mode == ParameterMode::kHeterogeneous) {
    params.priorities = sc.robots.priorities;
    params.priority_probabilities = sc.robots.priority_probabilities;
  }
  params.seed = sc.seed;
  const RunChoices& c = run.choices;
  const lab::SessionIdentity identity = LabSessionIdentity(run);
  if (transport) {
  } else if (!c.lab_session_replay.empty()) {
    transport = lab::MakeReplayTransport(c.lab_session_replay, identity);
  } else if (config.emulator) {
    try {
      transport =
          std::make_unique<fleet::FleetTransport>(config, circuit, sc.robots.length_m, sc.seed);
    } catch (const std::invalid_argument& e) {
      throw InputError(fmt::format("{}: {}", config.source_path, e.what()));
    }
  } else {
    transport = lab::MakeUdpTransport(config);
  }
  if (!c.lab_session_record.empty())
    transport = lab::MakeRecordingTransport(std::move(transport), c.lab_session_record, identity);
  return std::make_unique<lab::LabBackend>(config, run.geometry(), circuit, params,
                                           std::move(transport), run.spec.sim_step_s);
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
    so.interrupted = run.spec.interrupted;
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
      so.traci_wait_s = c.traci_wait_s;
    } else if (c.gui) {
      so.connection = SumoConnection::kTraciLaunch;
      so.sumo_binary = "sumo-gui";
    }
    backend = MakeSumoBackend(run.network->intersection, so);
  } else if (c.backend == "lab") {
    backend = MakeLabBackend(run, nullptr, nullptr);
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
