#include "lab/lab_world.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "lab/lab_session.hpp"
#include "lab/udp_transport.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

class Lab final : public World {
 public:
  Lab(std::shared_ptr<const lab::LabConfig> config, std::string replay,
      EmulatorTransportMaker make_emulator)
      : config_(std::move(config)),
        replay_(std::move(replay)),
        make_emulator_(std::move(make_emulator)) {}
  const lab::LabConfig& config() const { return *config_; }
  void Check(const PreparedRun& run) const override;
  bool uses_stream() const override { return false; }  // the lab's robots, looping
  std::vector<int> bodies() const override {
    std::vector<int> ids;
    for (const lab::LabRobotConfig& r : config_->robots) ids.push_back(r.id);
    return ids;
  }
  void Adjust(RunSpec& spec) const override;
  std::string out_suffix() const override { return replay_.empty() ? "" : "-replay"; }
  void CheckOutput(const std::filesystem::path& out_dir) const override;
  std::unique_ptr<Backend> Start(const PreparedRun& run,
                                 const WorldContext& context) const override;
  std::unique_ptr<lab::LabBackend> Make(const PreparedRun& run,
                                        std::shared_ptr<const LabCircuit> circuit,
                                        std::unique_ptr<lab::LabTransport> transport,
                                        const std::filesystem::path& record,
                                        const lab::LabStartup& startup = {}) const;

 private:
  std::unique_ptr<lab::LabTransport> Transport(const PreparedRun& run,
                                               std::shared_ptr<const LabCircuit> circuit) const;
  std::shared_ptr<const lab::LabConfig> config_;
  std::string replay_;  // a recorded session to play instead of the lab
  EmulatorTransportMaker make_emulator_;
};

const Lab& LabOf(const PreparedRun& run) {
  const auto* lab = dynamic_cast<const Lab*>(run.world.get());
  if (!lab) throw std::logic_error("not a run prepared in the lab world");
  return *lab;
}

// What a recorded lab session must match to be replayed by this run.
lab::SessionIdentity LabSessionIdentity(const PreparedRun& run) {
  const ScenarioConfig& sc = run.scenario;
  return {sc.name,
          sc.policy,
          sc.seed,
          sc.timing.sim_step_s,
          LabConfigOf(run).settings_json,
          sc.timing.duration_s,
          sc.timing.drain_limit_s};
}

// Everything about a lab run that its configuration, the scenario and the
// session to replay already decide, checked before the run writes anything:
// the ring built on the scenario's network, the emulator's frame and bodies,
// every robot's place on the ring (apart from the others, with the scenario's
// footprint), and the header of the session to replay.
void Lab::Check(const PreparedRun& run) const {
  const ScenarioConfig& sc = run.scenario;
  const std::shared_ptr<const LabCircuit> circuit = MakeLabCircuit(run);
  if (config_->emulator) lab::CheckEmulatorFits(*config_, sc.robots.length_m, "the scenario's");
  lab::CheckPlacement(*config_, *circuit, sc.robots.length_m, sc.robots.width_m);
  if (!replay_.empty()) lab::CheckSessionIdentity(replay_, LabSessionIdentity(run));
}

// Plans from predicted states, the coordinated phase computed N_p·Δ_c + δ
// ahead (paper §VI); the world judged with the robots' own length L, not
// L + 2b.
void Lab::Adjust(RunSpec& spec) const {
  spec.plan_from_predictions = true;
  spec.coordination_lead_s =
      config_->max_provisional_robots * config_->coordinated_per_robot_s + config_->link_delay_s;
  spec.judged_tracking_bound_m = config_->tracking_error_bound_m;
  // A lab run's record cannot be made again: interrupted or failed, it stops
  // its robots and writes what it ran (docs/design.md §9.6). A replay can be
  // made again, and ends as other runs do.
  spec.record_ended_early = replay_.empty();
}

// A replay must not replace the run it replays (the session would go).
void Lab::CheckOutput(const std::filesystem::path& out_dir) const {
  if (replay_.empty()) return;
  std::error_code ec;
  const auto session_dir =
      std::filesystem::weakly_canonical(std::filesystem::absolute(replay_).parent_path(), ec);
  if (!ec &&
      session_dir == std::filesystem::weakly_canonical(std::filesystem::absolute(out_dir), ec))
    throw InputError(
        fmt::format("--out {}: holds the session to replay; give the replay another directory",
                    out_dir.string()));
}

std::unique_ptr<lab::LabTransport> Lab::Transport(const PreparedRun& run,
                                                  std::shared_ptr<const LabCircuit> circuit) const {
  const ScenarioConfig& sc = run.scenario;
  if (!replay_.empty()) return lab::MakeReplayTransport(replay_, LabSessionIdentity(run));
  if (!config_->emulator) return lab::MakeUdpTransport(*config_);
  try {
    return make_emulator_(*config_, std::move(circuit), sc.robots.length_m, sc.seed);
  } catch (const std::invalid_argument& e) {
    throw InputError(fmt::format("{}: {}", config_->source_path, e.what()));
  }
}

std::unique_ptr<lab::LabBackend> Lab::Make(const PreparedRun& run,
                                           std::shared_ptr<const LabCircuit> circuit,
                                           std::unique_ptr<lab::LabTransport> transport,
                                           const std::filesystem::path& record,
                                           const lab::LabStartup& startup) const {
  const ScenarioConfig& sc = run.scenario;
  if (!circuit) circuit = MakeLabCircuit(run);
  lab::CheckPlacement(*config_, *circuit, sc.robots.length_m, sc.robots.width_m);
  lab::LabRobotParams params;
  params.length_m = sc.robots.length_m;
  params.width_m = sc.robots.width_m;
  params.umin_mps2 = sc.robots.umin_mps2;
  params.umax_mps2 = sc.robots.umax_mps2;
  params.vmax_mps = config_->vmax_mps;
  if (sc.parameter_mode == ParameterMode::kHeterogeneous) {
    params.priorities = sc.robots.priorities;
    params.priority_probabilities = sc.robots.priority_probabilities;
  }
  params.seed = sc.seed;
  if (!transport) transport = Transport(run, circuit);
  if (!record.empty())
    transport = lab::MakeRecordingTransport(std::move(transport), record, LabSessionIdentity(run));
  auto backend =
      std::make_unique<lab::LabBackend>(*config_, run.geometry(), circuit, params,
                                        std::move(transport), run.spec.sim_step_s, startup);
  backend->SetJunction(run.network->intersection().junction_id);
  return backend;
}

// A run with an output directory records its session there, to be replayed
// (a replay does not record itself: its lab_log.jsonl is the one to compare),
// and writes its logs beside it from its first datagram on; the operator's
// stop is its e-stop, and an interrupt ends its start-up (every robot stopped).
std::unique_ptr<Backend> Lab::Start(const PreparedRun& run, const WorldContext& context) const {
  const bool record = !context.output_dir.empty() && replay_.empty();
  lab::LabStartup startup;
  startup.log_dir = context.output_dir;
  startup.interrupted = run.spec.interrupted;
  auto backend = Make(run, nullptr, nullptr,
                      record ? context.output_dir / "lab_session.jsonl.gz" : "", startup);
  if (context.operator_stop) backend->SetEStopFlag(context.operator_stop);
  return backend;
}

// The lab's parameters (paper §VII.A, or the configuration's) replace the
// scenario's; its robots are the lab's, looping, not a generated stream.
std::unique_ptr<World> PrepareLab(const RunConfig& c, ScenarioConfig& s,
                                  const EmulatorTransportMaker& make_emulator) {
  const std::string file = c.world_options.Text("lab-config");
  if (file.empty())
    throw InputError("--backend lab: needs --lab-config FILE (the robots, the mocap, the ring)");
  auto config = std::make_shared<const lab::LabConfig>(lab::LoadLabConfig(file));
  s.robots.vmax_mps = config->vmax_mps;
  for (auto& [lane, v] : s.robots.lane_vmax_mps) v = config->vmax_mps;
  s.robots.tracking_error_bound_m = config->tracking_error_bound_m;
  s.timing.coordination_period_s = config->coordination_period_s;
  s.timing.horizon_s = config->horizon_s;
  s.source_path += " (with " + file + ")";
  s.Validate();
  return std::make_unique<Lab>(std::move(config), c.world_options.Text("replay-session"),
                               make_emulator);
}

}  // namespace

WorldEntry LabWorld(EmulatorTransportMaker make_emulator) {
  WorldEntry e;
  e.name = "lab";
  e.description = "the lab robots, or the fleet emulator, as --lab-config says";
  e.operator_stop = true;
  e.options = {
      {"lab-config",
       "With --backend lab: the lab configuration (robots, their addresses and rigid bodies, the "
       "mocap, the ring; lab/README.md). SIGUSR1 or its estop_file stops every robot. The run "
       "records its session in OUT/lab_session.jsonl.gz",
       WorldOptionKind::kText},
      {"replay-session",
       "With --backend lab: play a recorded session (a run's lab_session.jsonl.gz) through the "
       "backend and the controller instead of the lab, with the options and --lab-config it ran "
       "with; fails at the first datagram or time that differs",
       WorldOptionKind::kText},
  };
  e.prepare = [make_emulator = std::move(make_emulator)](const RunConfig& c, ScenarioConfig& s) {
    return PrepareLab(c, s, make_emulator);
  };
  return e;
}

const lab::LabConfig& LabConfigOf(const PreparedRun& run) { return LabOf(run).config(); }

std::shared_ptr<const LabCircuit> MakeLabCircuit(const PreparedRun& run) {
  const lab::LabConfig& config = LabConfigOf(run);
  try {
    return std::make_shared<const LabCircuit>(run.network->intersection(), config.ring_spur_m);
  } catch (const std::invalid_argument& e) {
    throw InputError(fmt::format("{}: {}", config.source_path, e.what()));
  }
}

std::unique_ptr<lab::LabBackend> MakeLabBackend(const PreparedRun& run,
                                                std::shared_ptr<const LabCircuit> circuit,
                                                std::unique_ptr<lab::LabTransport> transport) {
  return LabOf(run).Make(run, std::move(circuit), std::move(transport), {});
}

}  // namespace intman
