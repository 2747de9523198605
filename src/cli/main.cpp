// intman: the command-line program. Subcommands:
//   intman run       run one stream on a backend and write a run directory
//   intman policies  list the crossing-order policies
//   intman worlds    list the worlds a run can be made in
//   intman replay    solve saved trajectory problems again
//   intman scenario generate  write SUMO scenario directories and a manifest
//   intman compare   compare policies over scenarios, rates and streams
//   intman optgap    bestseq against combined optimization (paper Table 2, Fig. 5)
//   intman capacity  the capacity bound of a junction and its robots
//   intman mocap dump  the NatNet messages of a packet capture as JSON lines
//   intman network grid  a warehouse grid of the paper's junction (SUMO network)
// Bad input is reported as one line "intman: error: ..." with exit status 2.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <CLI/CLI.hpp>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "app/builtin_worlds.hpp"
#include "cli/capacity_command.hpp"
#include "cli/compare_command.hpp"
#include "cli/mocap_command.hpp"
#include "cli/network_command.hpp"
#include "cli/optgap_command.hpp"
#include "cli/render_command.hpp"
#include "cli/scenario_command.hpp"
#include "demand/route_file.hpp"
#include "demand/stream_generator.hpp"
#include "instances/problem_io.hpp"
#include "instances/solver_comparison.hpp"
#include "intman/policy_registry.hpp"
#include "intman/precedence_policy.hpp"
#include "intman/trajectory_solver.hpp"
#include "network/sumo_network.hpp"
#include "render/video_output.hpp"
#include "run/fault_costs.hpp"
#include "run/prepared_run.hpp"
#include "run/run_loop.hpp"
#include "run/run_outputs.hpp"
#include "run/world_registry.hpp"
#include "scenario/scenario.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"
#include "util/interrupt.hpp"
#include "util/output_directory.hpp"
#include "util/output_file.hpp"
#include "world/backend.hpp"
#ifdef INTMAN_HAVE_PYTHON
#include "python_policy.hpp"
#endif

namespace intman {
namespace {

// Set by SIGINT/SIGTERM; the run loop polls it between steps and unwinds, so
// that the staging directory is removed and the backend shut down (a lab
// run ends early instead: its robots stopped, what it ran written).
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void OnInterrupt(int signal) { g_interrupted = signal; }
// Set by SIGUSR1: the operator's e-stop of the lab robots.
volatile std::sig_atomic_t g_estop = 0;
extern "C" void OnEStop(int) { g_estop = 1; }

// A run that ended early (RunResult::ended_early: the lab's), written with
// its robots stopped first: the line that says so, and the exit status of
// the interrupt or of the failure; nullopt for the replay of a session that
// ended early, which ends there too and reports as any run.
std::optional<int> ReportEndedEarly(const EarlyEnd& e, double end_s,
                                    const std::filesystem::path& target) {
  if (e.signal != 0) {
    std::cerr << fmt::format(
        "intman: interrupted (signal {}) at t = {:.2f} s: every robot was stopped; the run up to "
        "there is written to {}\n",
        e.signal, end_s, target.string());
    return 128 + e.signal;
  }
  if (!e.failure) {
    std::cerr << fmt::format(
        "intman: warning: the session ended early at t = {:.2f} s ({}); the replay ends there "
        "too\n",
        end_s, e.reason);
    return std::nullopt;
  }
  std::string kind = "internal error";
  int status = 1;
  try {
    std::rethrow_exception(e.failure);
  } catch (const InputError&) {
    kind = "error";
    status = 2;
  } catch (const WorldError&) {
    kind = "error";
  } catch (...) {  // NOLINT(bugprone-empty-catch): an internal error, as main() says
  }
  std::cerr << fmt::format(
      "intman: {}: {}; every robot was stopped, and the run up to t = {:.2f} s is written to {}\n",
      kind, e.reason, end_s, target.string());
  return status;
}

// The summary line, and the exit status of the run.
int Report(const PreparedRun& run, const Backend& backend, const RunResult& r,
           const std::filesystem::path& target) {
  const ScenarioConfig& sc = run.scenario;
  std::cout << fmt::format(
      "{} | policy {} | backend {} | seed {} | robots {} (counted {}) | J {:.3f} m | "
      "weighted TTC {:.3f} s | throughput {:.4f} robots/s | safety violations {} | "
      "failed solves {}{} | wall {:.1f} s\n-> {}\n",
      sc.name, sc.policy, run.config.world, sc.seed, r.robots_admitted, r.metrics.counted_robots,
      r.metrics.objective, r.metrics.ttc_weighted, r.metrics.throughput, r.safety_violations,
      r.solver.failures,
      run.world_driven() ? fmt::format(" | world collisions {}", r.world_collisions)
      : backend.reports_world_state()
          ? fmt::format(" | world collisions {} | max tracking error {:.2e} m", r.world_collisions,
                        r.max_tracking_error_m)
          : std::string(),
      r.wall_time_s, target.string());
  if (r.ended_early)
    if (auto status = ReportEndedEarly(*r.ended_early, r.end_time_s, target)) return *status;
  if (r.ended_by_world) {
    // The outputs hold the run up to there (its lab session included).
    std::cerr << "intman: error: " << *r.ended_by_world << "; the run ended there\n";
    return 1;
  }
  if (!r.completed && !r.ended_early)
    std::cerr << "intman: warning: drain limit reached before every robot left\n";
  return r.safety_violations == 0 && r.world_collisions == 0 ? 0 : 3;
}

// --video, once the run is written to `target`; the exit status when an
// interrupt stops it.
std::optional<int> RenderVideo(const RunConfig& c, const std::filesystem::path& target) {
  if (c.video.empty()) return std::nullopt;
  try {
    RenderRunVideo(target, c.video, !c.show_progress, &g_interrupted);
  } catch (const Interrupted& e) {
    std::cerr << fmt::format(
        "intman: interrupted (signal {}): the run is written to {}, the "
        "video {} is not\n",
        e.signal(), target.string(), c.video);
    return 128 + e.signal();
  }
  return std::nullopt;
}

// A run of a world that keeps its record (the lab's, docs/design.md §9.6)
// whose outputs could not be written: its robots stopped, what it staged (its
// session and logs, recorded from robots, which cannot be made again) kept
// beside the target, and the error rethrown naming where.
[[noreturn]] void KeepRecord(OutputDirectory& out, std::optional<ScopedShutdown>& shutdown) {
  const std::exception_ptr failure = std::current_exception();
  try {
    if (shutdown) shutdown->Now();
  } catch (...) {  // NOLINT(bugprone-empty-catch): the first error is the one to report
  }
  const std::string kept = out.Keep().string();
  auto with_place = [&](const std::exception& e) {
    return fmt::format("{}; what the run recorded is kept in {}", e.what(), kept);
  };
  try {
    std::rethrow_exception(failure);
  } catch (const InputError& e) {
    throw InputError(with_place(e));
  } catch (const WorldError& e) {
    throw WorldError(with_place(e));
  } catch (const Interrupted&) {
    std::cerr << "intman: what the run recorded is kept in " << kept << '\n';
    throw;
  } catch (const std::exception& e) {
    throw std::runtime_error(with_place(e));
  }
}

// The run directory: --out, or runs/NAME-POLICY-seedSEED (and the world's suffix).
std::string RunDirectory(const PreparedRun& run) {
  const ScenarioConfig& sc = run.scenario;
  if (!run.config.out.empty()) return run.config.out;
  return fmt::format("runs/{}-{}-seed{}{}", sc.name, sc.policy, sc.seed, run.world->out_suffix());
}

int Run(RunConfig config, const WorldRegistry& worlds) {
  // Installed before anything starts: an interrupt while the run is prepared,
  // while SUMO starts or while intman waits for a SUMO over TraCI unwinds too
  // (the staging directory removed, the world shut down).
  std::signal(SIGINT, OnInterrupt);
  std::signal(SIGTERM, OnInterrupt);
  config.interrupted = &g_interrupted;
  NetworkCache networks(&g_interrupted);
  PreparedRun run = PrepareRun(LoadRunScenario(config), config, worlds, networks);
  const RunConfig& c = run.config;
  const std::string out_dir = RunDirectory(run);
  run.world->CheckOutput(out_dir);
  // Every check before anything is written: a refused --out or --video costs nothing.
  if (!c.video.empty())
    if (auto why = VideoOutputProblem(c.video, "--video", /*overwrite=*/false))
      throw InputError(*why);
  // What the faults cost is measured against the same stream without them,
  // run first, writing nothing (docs/design.md §17.5).
  if (run.spec.faults && !run.world_driven() && worlds.Select(c.world, run.scenario.policy).batch) {
    if (c.show_progress) std::cerr << "intman: the stream without its faults first\n";
    run.spec.fault_costs = std::make_shared<FaultCosts>(RunWithoutFaults(run, worlds, networks),
                                                        run.spec.faults, run.geometry());
  }
  OutputDirectory out(out_dir, OutputKind::kRun);
  // The world may write files of its own into the staging directory (the
  // lab's logs and session); SIGUSR1 is the operator's stop of its robots.
  const WorldContext context{out.File("x").parent_path(), &g_estop};
  const bool operator_stop = worlds.Select(c.world, run.scenario.policy).operator_stop;
  RunResult r;
  std::unique_ptr<Backend> backend;
  std::optional<ScopedShutdown> shutdown;
  bool begun = false;  // from here on a lab run has a record to keep
  try {
    ThrowIfInterrupted(&g_interrupted);
    // A peer that closes its socket (a TraCI SUMO, a lab link) is an error
    // to report, not a signal that kills the program without a word.
    std::signal(SIGPIPE, SIG_IGN);
    // Before the world starts: an operator's stop while the lab connects is
    // its e-stop at the first step, not the end of the program.
    if (operator_stop) std::signal(SIGUSR1, OnEStop);
    // An interrupt while the world starts ends its start-up (the lab stops
    // every robot it reached) and writes nothing: no run has begun.
    backend = StartBackend(run, context);
    shutdown.emplace(*backend);
    // Again: starting libsumo installs SUMO's own handlers over ours.
    std::signal(SIGINT, OnInterrupt);
    std::signal(SIGTERM, OnInterrupt);
    ThrowIfInterrupted(&g_interrupted);
    const auto outputs = RunFileOutputs(out, run.spec);
    std::vector<RunObserver*> observers;
    for (const auto& output : outputs) observers.push_back(output.get());
    if (run.spec.fault_costs) observers.push_back(run.spec.fault_costs.get());
    begun = true;
    r = RunPrepared(run, *backend, observers);
  } catch (const RunInterrupted& e) {
    if (shutdown) shutdown->Now();
    std::cerr << fmt::format(
        "intman: interrupted (signal {}): {} is not written (an earlier run there is kept)\n",
        e.signal(), out.target().string());
    return 128 + e.signal();
  } catch (...) {
    if (begun && run.spec.record_ended_early) KeepRecord(out, shutdown);
    throw;
  }
  // A run that ended early (the lab's, docs/design.md §9.6) has stopped its
  // robots already; it is written as any other, without its video.
  try {
    shutdown->Now();
    out.Commit();
  } catch (...) {
    if (run.spec.record_ended_early) KeepRecord(out, shutdown);
    throw;
  }
  if (!r.ended_early)
    if (auto status = RenderVideo(c, out.target())) return *status;
  return Report(run, *backend, r, out.target());
}

}  // namespace
}  // namespace intman

namespace intman {
namespace {

struct ReplayOptions {
  std::string file;
  std::string solver = "ipm";
  std::string compare;     // a reference solver to check `solver` against
  std::string csv;         // per-problem comparison table
  bool overwrite = false;  // replace an existing --csv
  int every = 1;           // solve every k-th problem only
  bool quiet = false;
};

// What a replay adds up over its problems.
struct ReplayTotals {
  int n = 0, ok = 0, disagree = 0, both = 0, beaten = 0;
  double total_s = 0.0, ref_s = 0.0, worst_obj = 0.0, worst_viol = 0.0, worst_x = 0.0;
};

// Problem `line_no` solved by `solver` alone: one line unless quiet.
void ReplayProblem(const TrajectoryProblem& p, int line_no, const TrajectorySolver& solver,
                   const ReplayOptions& o, ReplayTotals& totals) {
  const SolveResult r = solver.Solve(p);
  totals.ok += r.ok() ? 1 : 0;
  totals.total_s += r.solve_time_s;
  if (!o.quiet)
    std::cout << fmt::format("{} {} robot {} ({} steps): {}\n", line_no, to_string(p.kind),
                             p.robot.id, p.num_steps(), r.Report());
}

// Problem `line_no` solved by the reference and by the solver, compared: a
// --csv row, and one line unless quiet and they agree.
void CompareOnProblem(const TrajectoryProblem& p, int line_no, const TrajectorySolver& reference,
                      const TrajectorySolver& solver, const ReplayOptions& o, std::ofstream* csv,
                      ReplayTotals& totals) {
  const SolverComparison c = CompareSolvers(p, reference, solver);
  totals.ok += c.candidate.ok() ? 1 : 0;
  totals.both += c.both_optimal() ? 1 : 0;
  totals.total_s += c.candidate.solve_time_s;
  totals.ref_s += c.reference.solve_time_s;
  const bool agrees = c.Agrees();
  const bool reference_beaten = !agrees && c.ReferenceBeaten();
  if (!reference_beaten) {  // the bars are against a reference that found the optimum
    totals.worst_obj = std::max(totals.worst_obj, c.objective_rel_diff);
    totals.worst_x = std::max(totals.worst_x, c.max_x_diff_m);
  }
  totals.worst_viol = std::max(totals.worst_viol, c.candidate_violation);
  totals.beaten += reference_beaten ? 1 : 0;
  totals.disagree += agrees || reference_beaten ? 0 : 1;
  const double h = p.node_times.size() > 2 ? p.node_times[p.node_times.size() - 1] -
                                                 p.node_times[p.node_times.size() - 2]
                                           : p.horizon_s();
  if (csv)
    *csv << fmt::format("{},{},{},{},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{},{}\n",
                        line_no, to_string(p.kind), p.num_steps(), h, to_string(c.reference.status),
                        to_string(c.candidate.status), c.objective_rel_diff, c.candidate_violation,
                        c.max_x_diff_m, c.max_v_diff_mps, c.reference.solve_time_s,
                        c.candidate.solve_time_s, c.reference.iterations, c.candidate.iterations);
  if (!o.quiet || !agrees)
    std::cout << fmt::format(
        "{} {} robot {} ({} steps): {} {} | {} {} | rel diff {:.2e}, "
        "violation {:.2e}, max |dx| {:.2e} m{}\n",
        line_no, to_string(p.kind), p.robot.id, p.num_steps(), o.compare, c.reference.Report(),
        o.solver, c.candidate.Report(), c.objective_rel_diff, c.candidate_violation, c.max_x_diff_m,
        agrees             ? ""
        : reference_beaten ? "  REFERENCE BEATEN"
                           : "  DISAGREE");
}

// The last line of a replay with --compare.
void PrintComparisonTotals(const ReplayOptions& o, const ReplayTotals& t) {
  std::cout << fmt::format(
      "{} problems | {} optimal by both | {} disagreements | {} where {} is beaten (it failed or "
      "found less, and the plan of {} meets every constraint) | max objective rel diff {:.3e} | "
      "max constraint violation {:.3e} | max |dx| {:.3e} m | {} {:.3f} s, {} {:.3f} s "
      "(x{:.1f})\n",
      t.n, t.both, t.disagree, t.beaten, o.compare, o.solver, t.worst_obj, t.worst_viol, t.worst_x,
      o.compare, t.ref_s, o.solver, t.total_s, t.total_s > 0 ? t.ref_s / t.total_s : 0.0);
}

// The saved problems' file, opened; InputError naming it otherwise.
std::ifstream OpenProblems(const std::string& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    ThrowInputError(file,
                    std::filesystem::exists(file, ec) ? "is not a regular file" : "does not exist");
  std::ifstream in(file);
  if (!in) ThrowInputError(file, "cannot open");
  return in;
}

// The problem of one line of problems.jsonl (`where`: FILE:LINE).
TrajectoryProblem ParseProblemLine(const std::string& line, const std::string& where) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(line);
  } catch (const nlohmann::json::exception& e) {
    ThrowInputError(where, std::string("not JSON: ") + e.what());
  }
  return ProblemFromJson(j.contains("problem") ? j["problem"] : j, where);
}

// Re-solves every saved problem and prints one line per problem and a total;
// with --compare, checks the solver against a reference on each problem.
int Replay(const ReplayOptions& o) {
  std::ifstream in = OpenProblems(o.file);
  const auto solver = MakeSolver(o.solver);
  const auto reference = o.compare.empty() ? nullptr : MakeSolver(o.compare);
  if (!o.csv.empty() && !reference) throw InputError("--csv: only with --compare");
  // Staged beside its target and renamed at the end: a failed replay writes
  // no table, and an existing file is replaced only with --overwrite.
  std::optional<OutputFile> csv_file;
  if (!o.csv.empty()) csv_file.emplace(o.csv, "--csv", o.overwrite);
  std::ofstream* csv = csv_file ? &csv_file->stream() : nullptr;
  if (csv) {
    *csv << "index,kind,steps,plan_step_s,reference_status,candidate_status,objective_rel_diff,"
            "candidate_violation,max_x_diff_m,max_v_diff_mps,reference_time_s,candidate_time_s,"
            "reference_iterations,candidate_iterations\n";
  }
  ReplayTotals totals;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ThrowIfInterrupted(&g_interrupted);  // the staged --csv goes with it
    if (line_no++ % o.every != 0) continue;
    ++totals.n;
    const TrajectoryProblem p = ParseProblemLine(line, o.file + ":" + std::to_string(line_no));
    if (reference)
      CompareOnProblem(p, line_no, *reference, *solver, o, csv, totals);
    else
      ReplayProblem(p, line_no, *solver, o, totals);
  }
  if (!reference) {
    std::cout << fmt::format("{} problems, {} optimal, {:.3f} s in the solver\n", totals.n,
                             totals.ok, totals.total_s);
    return totals.ok == totals.n ? 0 : 1;
  }
  if (csv_file) csv_file->Commit();
  PrintComparisonTotals(o, totals);
  return totals.disagree == 0 ? 0 : 1;
}

// --backend's help: every world with what it is.
std::string WorldsHelp(const WorldRegistry& worlds) {
  std::vector<std::string> parts;
  for (const WorldEntry& e : worlds.entries())
    if (!e.world_driven()) parts.push_back(fmt::format("{} ({})", e.name, e.description));
  std::string text = "World to run in (see intman worlds): ";
  for (size_t i = 0; i < parts.size(); ++i)
    text += (i == 0 ? "" : i + 1 == parts.size() ? " or " : ", ") + parts[i];
  return text;
}

// The policies that choose a world-driven entry (sumo-native).
std::vector<std::string> WorldDrivenPolicies(const WorldRegistry& worlds) {
  std::vector<std::string> names;
  for (const WorldEntry& e : worlds.entries())
    if (e.world_driven()) names.push_back(e.policy);
  return names;
}

// Where CLI11 writes the worlds' options (world_registry.hpp: WorldOption).
struct WorldOptionStorage {
  std::map<std::string, std::string> text;
  std::map<std::string, double> number;
  std::map<std::string, bool> flag;
  std::vector<std::string> args;
  WorldOptionValues Values() const {
    WorldOptionValues v;
    for (const auto& [name, value] : text)
      if (!value.empty()) v.text[name] = value;
    v.number = number;
    for (const auto& [name, set] : flag)
      if (set) v.flags.insert(name);
    v.args = args;
    return v;
  }
};

// `intman run --NAME` for every option of every world, and the arguments after --.
void AddWorldOptions(CLI::App& run, const WorldRegistry& worlds, WorldOptionStorage& storage) {
  for (const WorldOption& o : worlds.Options()) {
    const std::string flag = "--" + o.name;
    switch (o.kind) {
      case WorldOptionKind::kText:
        run.add_option(flag, storage.text[o.name], o.help);
        break;
      case WorldOptionKind::kNumber:
        storage.number[o.name] = o.default_number;
        run.add_option(flag, storage.number[o.name], o.help)->capture_default_str();
        break;
      case WorldOptionKind::kFlag:
        run.add_flag(flag, storage.flag[o.name], o.help);
        break;
    }
  }
  std::string help;
  for (const WorldEntry& e : worlds.entries())
    if (!e.args_help.empty() && help.find(e.args_help) == std::string::npos)
      help += (help.empty() ? "" : "; ") + e.args_help;
  if (!help.empty()) run.add_option("world_args", storage.args, help);
}

// intman worlds: each world, what it is and the options it takes.
int ListWorlds(const WorldRegistry& worlds) {
  for (const WorldEntry& e : worlds.entries()) {
    const std::string name = e.world_driven() ? e.policy : e.name;
    std::cout << fmt::format("{:<12} {}\n", name, e.description);
    if (e.world_driven())
      std::cout << fmt::format("{:<12} (--backend {} --policy {})\n", "", e.name, e.policy);
    std::vector<std::string> options;
    for (const WorldOption& o : e.options) options.push_back("--" + o.name);
    if (!e.args_label.empty()) options.push_back("-- ARGS");
    if (!options.empty() && !e.world_driven())
      std::cout << fmt::format("{:<12} options: {}\n", "", fmt::join(options, ", "));
  }
  return 0;
}

// intman run's options as CLI11 fills them.
struct RunCommandOptions {
  RunConfig config;
  bool quiet = false;
  WorldOptionStorage world_options;
  RunConfig Config() const {
    RunConfig c = config;
    c.show_progress = !quiet;
    c.world_options = world_options.Values();
    return c;
  }
};

// The `run` subcommand: the run's own options and every world's.
CLI::App* AddRunCommand(CLI::App& app, const WorldRegistry& worlds, RunCommandOptions& o) {
  RunConfig& c = o.config;
  CLI::App* run = app.add_subcommand("run", "Run one stream of robots and write a run directory");
  run->add_option("--backend", c.world, WorldsHelp(worlds))->capture_default_str();
  AddWorldOptions(*run, worlds, o.world_options);
  run->add_option("--scenario", c.scenario,
                  "Scenario TOML file, generated scenario directory or preset name (default, sim-1 "
                  "... sim-9, lab, long-approach, grid3x3, grid3x3-heterogeneous, grid3x3-hotspot, "
                  "grid3x3-staggered)")
      ->capture_default_str();
  run->add_option("--policy", c.overrides.policy,
                  fmt::format("Crossing-order policy: NAME or NAME:KEY=VALUE,... ({}; see intman "
                              "policies), or the baseline {}",
                              fmt::join(BuiltinPolicies().Names(), ", "),
                              fmt::join(WorldDrivenPolicies(worlds), ", ")));
  auto* rate =
      run->add_option("--rate", c.overrides.rate, "Homogeneous arrival rate [robots/lane/s]");
  run->add_option("--lane-rates", c.overrides.lane_rates,
                  "Per-lane rates, e.g. 1=0.1,2=0.05 [robots/lane/s]")
      ->excludes(rate);
  run->add_option("--seed", c.overrides.seed,
                  "Seed of every random stream (an integer from 0 to 2^64 - 1)");
  run->add_option("--duration", c.overrides.duration_s, "Arrival window [s]");
  run->add_option("--warmup", c.overrides.warmup_s,
                  "Robots arriving before this are not counted [s]");
  run->add_option("--plan-step", c.overrides.plan_step_s, "Plan step h [s]; must divide T_c");
  run->add_option("--sim-step", c.overrides.sim_step_s, "Simulation step [s]; must divide h");
  run->add_option("--horizon", c.overrides.horizon_s, "Coordinated horizon T_h [s]");
  run->add_option("--coordination-offsets", c.overrides.coordination_offsets,
                  "On a network of several junctions, when each coordinates (the scenario's "
                  "timing.coordination_offsets): in_phase (every junction at kT_c), staggered "
                  "(the i-th junction at (i mod T_c/h) h + kT_c) or JUNCTION=SECONDS,... (the "
                  "rest at 0); docs/design.md §18.2");
  run->add_option("--network", c.overrides.network,
                  "SUMO network (.net.xml, or @NAME of a built-in one) in place of the scenario's; "
                  "one of several junctions runs each of them (docs/design.md §18)");
  run->add_option("--out", c.out, "Run directory to write (replaced if it exists)");
  run->add_flag("--fault-tolerant", c.overrides.fault_tolerant,
                "Plan with the margins that make a stall or a lag of any robot safe (the "
                "scenario's fault_tolerant = true; docs/design.md §17.4)");
  run->add_option("--faults", c.faults_file,
                  "TOML file of [[faults]] (stalls, lags, closures, random) injected after the "
                  "scenario's (docs/design.md §17)");
  run->add_flag("--quiet", o.quiet, "No progress lines");
  run->add_option(
      "--video", c.video,
      "Also render the run as this video (.mp4) once it is written (see intman render)");
  const std::vector<std::string> solvers = TrajectorySolverNames();
  std::vector<std::string> fallbacks = solvers;
  fallbacks.emplace_back("none");
  run->add_option("--solver", c.solver,
                  "Trajectory solver: ipm (interior point with a Riccati recursion, the default) "
                  "or ipopt (the reference)")
      ->check(CLI::IsMember(solvers))
      ->capture_default_str();
  run->add_option("--fallback-solver", c.fallback_solver,
                  "Solver that retries a problem the trajectory solver fails on, before the robot "
                  "falls back or is deferred: ipopt (the default) or none")
      ->check(CLI::IsMember(fallbacks))
      ->capture_default_str();
  run->add_option("--save-problems", c.save_problems,
                  "Save trajectory problems to problems.jsonl: none, failed, slow, all")
      ->check(CLI::IsMember({"none", "failed", "slow", "all"}))
      ->capture_default_str();
  return run;
}

// The policies subcommand: every crossing-order policy with its parameters,
// and the world-driven baselines (--names: the policies' names alone).
struct PoliciesCommand {
  CLI::App* app = nullptr;
  bool names_only = false;
};
void AddPoliciesCommand(CLI::App& app, const WorldRegistry& worlds, PoliciesCommand& c) {
  c.app = app.add_subcommand("policies", "List the crossing-order policies, with what each does");
  c.app->add_flag("--names", c.names_only,
                  fmt::format("Print the crossing-order policies' names only, one per line "
                              "(not the baseline {})",
                              fmt::join(WorldDrivenPolicies(worlds), ", ")));
}
int ListPolicies(const WorldRegistry& worlds, bool names_only) {
  const PolicyRegistry registry = BuiltinPolicies();
  for (const PolicyEntry& e : registry.entries()) {
    if (names_only) {
      std::cout << e.name << '\n';
      continue;
    }
    std::cout << fmt::format("{:<8} {}\n", e.name, e.description);
    for (const auto& [key, what] : e.parameters)
      std::cout << fmt::format("{:>10}=  {}\n", key, what);
  }
  if (!names_only) {
    std::cout << "\nBaseline without IntMan's controller:\n";
    for (const WorldEntry& e : worlds.entries())
      if (e.world_driven()) std::cout << fmt::format("{} {}\n", e.policy, e.description);
  }
  return 0;
}

CLI::App* AddReplayCommand(CLI::App& app, ReplayOptions& ro) {
  const std::vector<std::string> solvers = TrajectorySolverNames();
  auto* replay =
      app.add_subcommand("replay", "Solve saved trajectory problems (problems.jsonl) again");
  replay->add_option("file", ro.file, "A problems.jsonl written by run --save-problems")
      ->required();
  replay->add_option("--solver", ro.solver, "Solver: ipm (the default) or ipopt")
      ->check(CLI::IsMember(solvers))
      ->capture_default_str();
  replay
      ->add_option("--compare", ro.compare,
                   "Check the solver against this reference solver on every problem "
                   "(objective within 1e-6 relative, constraints within 1e-9)")
      ->check(CLI::IsMember(solvers));
  replay->add_option("--csv", ro.csv, "With --compare: write one row per problem to this CSV");
  replay->add_flag("--overwrite", ro.overwrite, "Replace an existing --csv file");
  replay->add_option("--every", ro.every, "Solve every k-th problem of the file only")
      ->check(CLI::PositiveNumber);
  replay->add_flag("--quiet", ro.quiet, "Print only disagreements and the total");
  return replay;
}

// CLI11 answers a mistyped command with "A subcommand is required": name it,
// with the commands there are (false: every command word is one of them).
bool RefusedUnknownCommand(CLI::App& app, int argc, char** argv) {
  CLI::App* level = &app;
  std::string path = "intman";
  for (int i = 1; i < argc && argv[i][0] != '-'; ++i) {
    const auto subs = level->get_subcommands([](CLI::App*) { return true; });
    if (subs.empty()) break;
    CLI::App* found = nullptr;
    std::vector<std::string> names;
    for (CLI::App* sub : subs) {
      names.push_back(sub->get_name());
      if (sub->check_name(argv[i])) found = sub;
    }
    if (!found) {
      std::cerr << fmt::format(
          "intman: error: unknown command '{}' (commands of {}: {}; see {} --help)\n", argv[i],
          path, fmt::join(names, ", "), path);
      return true;
    }
    level = found;
    path += " " + found->get_name();
  }
  return false;
}

// The policy "python" (docs/design.md §7.5): policies written in Python when
// the program embeds the interpreter (INTMAN_BUILD_PYTHON), else an entry
// that says why there are none.
PolicyEntry PythonPolicies() {
#ifdef INTMAN_HAVE_PYTHON
  return python::PythonPolicyEntry(&g_interrupted);
#else
  PolicyEntry e;
  e.name = kPathPolicyName;
  e.description = "a policy written in Python (not in this build: INTMAN_BUILD_PYTHON=OFF)";
  e.parameters = {{kPathPolicyParameter, "the dotted path MODULE.FUNCTION"},
                  {"timeout_s", "the limit of one call [s]"}};
  e.make = [](const PolicySpec&, const PolicyContext&) -> std::unique_ptr<PrecedencePolicy> {
    throw std::invalid_argument(
        "policy 'python': this intman is built without Python (INTMAN_BUILD_PYTHON=OFF)");
  };
  return e;
#endif
}

int Main(int argc, char** argv) {
  AddBuiltinPolicy(PythonPolicies());
  CLI::App app{"IntMan: unsignalized intersection management of robot traffic"};
  app.require_subcommand(1);
  const WorldRegistry worlds = BuiltinWorlds();
  RunCommandOptions o;
  AddRunCommand(app, worlds, o);
  PoliciesCommand policies;
  AddPoliciesCommand(app, worlds, policies);
  auto* worlds_cmd = app.add_subcommand(
      "worlds", "List the worlds a run can be made in (--backend), with what each is");
  ReplayOptions ro;
  CLI::App* replay = AddReplayCommand(app, ro);
  const ScenarioCommand scenario_cmd = AddScenarioCommand(app, &g_interrupted);
  const RenderCommand render_cmd = AddRenderCommand(app, &g_interrupted);
  const CompareCommand compare_cmd = AddCompareCommand(app, worlds);
  const OptGapCommand optgap_cmd = AddOptGapCommand(app, worlds);
  const CapacityCommand capacity_cmd = AddCapacityCommand(app);
  const MocapCommand mocap_cmd = AddMocapCommand(app);
  const NetworkCommand network_cmd = AddNetworkCommand(app, &g_interrupted);

  if (RefusedUnknownCommand(app, argc, argv)) return 2;
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "intman: error: " << e.what() << " (see --help)\n";
    return 2;
  }
  if (*policies.app) return ListPolicies(worlds, policies.names_only);
  if (*worlds_cmd) return ListWorlds(worlds);
  // The commands that stage outputs poll the interrupt and unwind, removing
  // what they staged (run does so itself; compare and optgap install their
  // own handlers, which also end their workers; mocap dump writes only to
  // stdout and ends at an interrupt as any program does).
  if (*replay || *scenario_cmd.app || *render_cmd.app || *network_cmd.app) {
    std::signal(SIGINT, OnInterrupt);
    std::signal(SIGTERM, OnInterrupt);
  }
  if (*replay) return Replay(ro);
  if (*scenario_cmd.app) return scenario_cmd.run();
  if (*render_cmd.app) return render_cmd.run();
  if (*compare_cmd.app) return compare_cmd.run();
  if (*optgap_cmd.app) return optgap_cmd.run();
  if (*capacity_cmd.app) return capacity_cmd.run();
  if (*mocap_cmd.app) return mocap_cmd.run();
  if (*network_cmd.app) return network_cmd.run();
  return Run(o.Config(), worlds);
}

}  // namespace
}  // namespace intman

// The one place where exceptions become exit codes: bad input is one line and
// status 2, a world that fails during the run (SUMO refusing a command) one
// line and status 1, anything else an internal error with status 1.
int main(int argc, char** argv) {
  try {
    return intman::Main(argc, argv);
  } catch (const intman::InputError& e) {
    std::cerr << "intman: error: " << e.what() << '\n';
    return 2;
  } catch (const intman::Interrupted& e) {
    // What the command staged was removed while the exception unwound.
    std::cerr << "intman: interrupted (signal " << e.signal() << "): nothing is written\n";
    return 128 + e.signal();
  } catch (const intman::WorldError& e) {
    std::cerr << "intman: error: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "intman: internal error: " << e.what() << '\n';
    return 1;
  } catch (...) {
    std::cerr << "intman: internal error\n";
    return 1;
  }
}
