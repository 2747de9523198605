// intman: the command-line program. Subcommands:
//   intman run       run one stream on a backend and write a run directory
//   intman policies  list the crossing-order policies
//   intman replay    solve saved trajectory problems again
//   intman scenario generate  write SUMO scenario directories and a manifest
//   intman compare   compare policies over scenarios, rates and streams
//   intman optgap    bestseq against combined optimization (paper Table 2, Fig. 5)
//   intman mocap dump  the NatNet messages of a packet capture as JSON lines
// Bad input is reported as one line "intman: error: ..." with exit status 2.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <CLI/CLI.hpp>

#include <charconv>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>

#include "backends/backend.hpp"
#include "cli/compare_command.hpp"
#include "cli/mocap_command.hpp"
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
#include "lab/lab_backend.hpp"
#include "network/sumo_network.hpp"
#include "render/video_output.hpp"
#include "run/prepared_run.hpp"
#include "run/run_loop.hpp"
#include "run/run_outputs.hpp"
#include "scenario/baseline_policies.hpp"
#include "scenario/scenario.hpp"
#include "util/data_paths.hpp"
#include "util/input_error.hpp"
#include "util/interrupt.hpp"
#include "util/output_directory.hpp"
#include "util/output_file.hpp"

namespace intman {
namespace {

// Set by SIGINT/SIGTERM; the run loop polls it between steps and unwinds, so
// that the staging directory is removed and the backend shut down.
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void OnInterrupt(int signal) { g_interrupted = signal; }
// Set by SIGUSR1: the operator's e-stop of the lab robots.
volatile std::sig_atomic_t g_estop = 0;
extern "C" void OnEStop(int) { g_estop = 1; }

struct RunOptions {
  std::string backend = "sumo";
  std::string traci;                   // HOST:PORT of a running SUMO
  double traci_wait_s = 60.0;          // how long to wait for it [s]
  bool gui = false;                    // start sumo-gui over TraCI
  std::vector<std::string> sumo_args;  // after "--": passed to SUMO verbatim
  std::string scenario = "default";
  std::optional<std::string> policy;
  std::optional<double> rate;
  std::string lane_rates;
  std::optional<std::string> seed;  // parsed by ParseSeed: CLI11 wraps "-1" around
  std::optional<double> duration;
  std::optional<double> warmup;
  std::optional<double> plan_step;
  std::optional<double> sim_step;
  std::optional<double> horizon;
  std::string out;
  std::string video;  // render the run to this file afterwards (empty: no)
  bool quiet = false;
  std::string save_problems = "none";
  std::string solver = "ipm";
  std::string fallback_solver = "ipopt";
  std::string lab_config;
  std::string replay_session;  // a recorded lab session to play instead of the lab
};

// "7" -> 7; anything but a decimal integer in [0, 2^64 - 1] is refused (CLI11
// reads "-1" as 2^64 - 1, and the scenario files refuse it too).
uint64_t ParseSeed(const std::string& text) {
  uint64_t v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size())
    throw InputError(fmt::format("--seed: '{}' is not a seed (an integer from 0 to {})", text,
                                 std::numeric_limits<uint64_t>::max()));
  return v;
}

// "1=0.1,2=0.2" -> {1: 0.1, 2: 0.2}
std::map<int, double> ParseLaneRates(const std::string& text) {
  std::map<int, double> rates;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    try {
      if (eq == std::string::npos) throw std::invalid_argument("no '='");
      size_t used = 0;
      const int lane = std::stoi(item.substr(0, eq), &used);
      if (used != eq) throw std::invalid_argument("lane");
      const std::string r = item.substr(eq + 1);
      const double rate = std::stod(r, &used);
      if (used != r.size()) throw std::invalid_argument("rate");
      if (!rates.emplace(lane, rate).second)
        throw InputError(fmt::format("--lane-rates: lane {} is given twice", lane));
    } catch (const InputError&) {
      throw;
    } catch (const std::exception&) {
      throw InputError("--lane-rates: expected LANE=RATE[,LANE=RATE...], got '" + item + "'");
    }
  }
  return rates;
}

int Run(const RunOptions& o) {
  // Installed before anything starts: an interrupt while the run is prepared,
  // while SUMO starts or while intman waits for a SUMO over TraCI unwinds too
  // (the staging directory removed, the world shut down).
  std::signal(SIGINT, OnInterrupt);
  std::signal(SIGTERM, OnInterrupt);
  ScenarioConfig sc = LoadScenario(ResolveScenarioPath(o.scenario));
  if (o.policy) {
    if (auto why = PolicyProblem(*o.policy)) throw InputError("--policy: " + *why);
    sc.policy = *o.policy;
  }
  if (o.rate) {
    sc.traffic.mode = TrafficMode::kHomogeneous;
    sc.traffic.rate_per_lane = *o.rate;
  }
  if (!o.lane_rates.empty()) {
    sc.traffic.mode = TrafficMode::kHeterogeneous;
    sc.traffic.lane_rates = ParseLaneRates(o.lane_rates);
  }
  if (o.seed) sc.seed = ParseSeed(*o.seed);
  if (o.duration) sc.timing.duration_s = *o.duration;
  if (o.warmup) sc.timing.warmup_s = *o.warmup;
  if (o.plan_step) sc.timing.plan_step_s = *o.plan_step;
  if (o.sim_step) sc.timing.sim_step_s = *o.sim_step;
  if (o.horizon) sc.timing.horizon_s = *o.horizon;
  if (o.rate && !(*o.rate >= 0))
    throw InputError(fmt::format("--rate: must be a rate >= 0 [robots/lane/s], got {}", *o.rate));
  const bool overridden = o.policy || o.rate || !o.lane_rates.empty() || o.seed || o.duration ||
                          o.warmup || o.plan_step || o.sim_step || o.horizon;
  if (overridden) sc.source_path += " (with command-line options)";
  sc.Validate();

  RunChoices choices;
  choices.backend = o.backend;
  choices.solver = o.solver;
  choices.fallback_solver = o.fallback_solver;
  choices.save_problems = o.save_problems;
  choices.show_progress = !o.quiet;
  if (o.rate) choices.rates_option = "--rate";
  if (!o.lane_rates.empty()) choices.rates_option = "--lane-rates";
  choices.traci = o.traci;
  if (!(o.traci_wait_s > 0 && o.traci_wait_s <= 3600))
    throw InputError(fmt::format("--traci-wait: must be a number of seconds in (0, 3600], got {}",
                                 o.traci_wait_s));
  choices.traci_wait_s = o.traci_wait_s;
  choices.gui = o.gui;
  choices.sumo_args = o.sumo_args;
  choices.lab_config = o.lab_config;
  if (!o.replay_session.empty() && o.backend != "lab")
    throw InputError("--replay-session: only with --backend lab");
  choices.lab_session_replay = o.replay_session;
  NetworkCache networks;
  PreparedRun run = PrepareRun(sc, choices, networks);
  RunSpec& spec = run.spec;

  const std::string out_dir = !o.out.empty()
                                  ? o.out
                                  : fmt::format("runs/{}-{}-seed{}{}", sc.name, sc.policy, sc.seed,
                                                o.replay_session.empty() ? "" : "-replay");
  // A replay must not replace the run it replays (the session would go).
  if (!o.replay_session.empty()) {
    std::error_code ec;
    const auto session_dir = std::filesystem::weakly_canonical(
        std::filesystem::absolute(o.replay_session).parent_path(), ec);
    if (!ec &&
        session_dir == std::filesystem::weakly_canonical(std::filesystem::absolute(out_dir), ec))
      throw InputError(fmt::format(
          "--out {}: holds the session to replay; give the replay another directory", out_dir));
  }
  // Every check before anything is written: a refused --out or --video costs nothing.
  if (!o.video.empty())
    if (auto why = VideoOutputProblem(o.video, "--video", /*overwrite=*/false))
      throw InputError(*why);
  OutputDirectory out(out_dir, OutputKind::kRun);
  spec.interrupted = &g_interrupted;
  // A lab run records its session, to be replayed (a replay does not record
  // itself: its lab_log.jsonl is the one to compare).
  if (o.backend == "lab" && o.replay_session.empty())
    run.choices.lab_session_record = out.File("lab_session.jsonl.gz").string();
  RunResult r;
  std::unique_ptr<Backend> backend;
  std::optional<ScopedShutdown> shutdown;
  try {
    ThrowIfInterrupted(&g_interrupted);
    // A peer that closes its socket (a TraCI SUMO, a lab link) is an error
    // to report, not a signal that kills the program without a word.
    std::signal(SIGPIPE, SIG_IGN);
    backend = StartBackend(run);
    shutdown.emplace(*backend);
    // Again: starting libsumo installs SUMO's own handlers over ours.
    std::signal(SIGINT, OnInterrupt);
    std::signal(SIGTERM, OnInterrupt);
    ThrowIfInterrupted(&g_interrupted);
    if (auto* lab_backend = dynamic_cast<lab::LabBackend*>(backend.get())) {
      lab_backend->SetLogDirectory(out.File("lab_log.jsonl").parent_path());
      lab_backend->SetEStopFlag(&g_estop);
      std::signal(SIGUSR1, OnEStop);
    }
    const auto outputs = RunFileOutputs(out, spec);
    std::vector<RunObserver*> observers;
    for (const auto& output : outputs) observers.push_back(output.get());
    r = RunPrepared(run, *backend, observers);
  } catch (const RunInterrupted& e) {
    if (shutdown) shutdown->Now();
    std::cerr << fmt::format(
        "intman: interrupted (signal {}): {} is not written (an earlier run there is kept)\n",
        e.signal(), out.target().string());
    return 128 + e.signal();
  }
  shutdown->Now();
  out.Commit();
  if (!o.video.empty()) {
    try {
      RenderRunVideo(out.target(), o.video, o.quiet, &g_interrupted);
    } catch (const Interrupted& e) {
      std::cerr << fmt::format(
          "intman: interrupted (signal {}): the run is written to {}, the "
          "video {} is not\n",
          e.signal(), out.target().string(), o.video);
      return 128 + e.signal();
    }
  }

  std::cout << fmt::format(
      "{} | policy {} | backend {} | seed {} | robots {} (counted {}) | J {:.3f} m | "
      "weighted TTC {:.3f} s | throughput {:.4f} robots/s | safety violations {} | "
      "failed solves {} (executed {}){} | wall {:.1f} s\n-> {}\n",
      sc.name, sc.policy, o.backend, sc.seed, r.robots_admitted, r.metrics.counted_robots,
      r.metrics.objective, r.metrics.ttc_weighted, r.metrics.throughput, r.safety_violations,
      r.solver.failures, r.solver.failed_solves_executed,
      run.world_driven() ? fmt::format(" | world collisions {}", r.world_collisions)
      : backend->reports_world_state()
          ? fmt::format(" | world collisions {} | max tracking error {:.2e} m", r.world_collisions,
                        r.max_tracking_error_m)
          : std::string(),
      r.wall_time_s, out.target().string());
  if (r.ended_by_world) {
    // The outputs hold the run up to there (its lab session included).
    std::cerr << "intman: error: " << *r.ended_by_world << "; the run ended there\n";
    return 1;
  }
  if (!r.completed) std::cerr << "intman: warning: drain limit reached before every robot left\n";
  return r.safety_violations == 0 && r.world_collisions == 0 ? 0 : 3;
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

// Re-solves every saved problem and prints one line per problem and a total;
// with --compare, checks the solver against a reference on each problem.
int Replay(const ReplayOptions& o) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(o.file, ec))
    ThrowInputError(
        o.file, std::filesystem::exists(o.file, ec) ? "is not a regular file" : "does not exist");
  std::ifstream in(o.file);
  if (!in) ThrowInputError(o.file, "cannot open");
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
  std::string line;
  int n = 0, ok = 0, disagree = 0, both = 0, beaten = 0;
  double total_s = 0.0, ref_s = 0.0, worst_obj = 0.0, worst_viol = 0.0, worst_x = 0.0;
  int line_no = 0;
  while (std::getline(in, line)) {
    ThrowIfInterrupted(&g_interrupted);  // the staged --csv goes with it
    if (line_no++ % o.every != 0) continue;
    ++n;
    const std::string where = o.file + ":" + std::to_string(line_no);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception& e) {
      ThrowInputError(where, std::string("not JSON: ") + e.what());
    }
    const TrajectoryProblem p = ProblemFromJson(j.contains("problem") ? j["problem"] : j, where);
    if (!reference) {
      const SolveResult r = solver->Solve(p);
      ok += r.ok() ? 1 : 0;
      total_s += r.solve_time_s;
      if (!o.quiet)
        std::cout << fmt::format("{} {} robot {} ({} steps): {}\n", line_no, to_string(p.kind),
                                 p.robot.id, p.num_steps(), r.Report());
      continue;
    }
    const SolverComparison c = CompareSolvers(p, *reference, *solver);
    ok += c.candidate.ok() ? 1 : 0;
    both += c.both_optimal() ? 1 : 0;
    total_s += c.candidate.solve_time_s;
    ref_s += c.reference.solve_time_s;
    const bool agrees = c.Agrees();
    const bool reference_beaten = !agrees && c.ReferenceBeaten();
    if (!reference_beaten) {  // the bars are against a reference that found the optimum
      worst_obj = std::max(worst_obj, c.objective_rel_diff);
      worst_x = std::max(worst_x, c.max_x_diff_m);
    }
    worst_viol = std::max(worst_viol, c.candidate_violation);
    beaten += reference_beaten ? 1 : 0;
    disagree += agrees || reference_beaten ? 0 : 1;
    const double h = p.node_times.size() > 2 ? p.node_times[p.node_times.size() - 1] -
                                                   p.node_times[p.node_times.size() - 2]
                                             : p.horizon_s();
    if (csv)
      *csv << fmt::format("{},{},{},{},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{},{}\n",
                          line_no, to_string(p.kind), p.num_steps(), h,
                          to_string(c.reference.status), to_string(c.candidate.status),
                          c.objective_rel_diff, c.candidate_violation, c.max_x_diff_m,
                          c.max_v_diff_mps, c.reference.solve_time_s, c.candidate.solve_time_s,
                          c.reference.iterations, c.candidate.iterations);
    if (!o.quiet || !agrees)
      std::cout << fmt::format(
          "{} {} robot {} ({} steps): {} {} | {} {} | rel diff {:.2e}, "
          "violation {:.2e}, max |dx| {:.2e} m{}\n",
          line_no, to_string(p.kind), p.robot.id, p.num_steps(), o.compare, c.reference.Report(),
          o.solver, c.candidate.Report(), c.objective_rel_diff, c.candidate_violation,
          c.max_x_diff_m,
          agrees             ? ""
          : reference_beaten ? "  REFERENCE BEATEN"
                             : "  DISAGREE");
  }
  if (!reference) {
    std::cout << fmt::format("{} problems, {} optimal, {:.3f} s in the solver\n", n, ok, total_s);
    return ok == n ? 0 : 1;
  }
  if (csv_file) csv_file->Commit();
  std::cout << fmt::format(
      "{} problems | {} optimal by both | {} disagreements | {} where {} is beaten (it failed or "
      "found less, and the plan of {} meets every constraint) | max objective rel diff {:.3e} | "
      "max constraint violation {:.3e} | max |dx| {:.3e} m | {} {:.3f} s, {} {:.3f} s "
      "(x{:.1f})\n",
      n, both, disagree, beaten, o.compare, o.solver, worst_obj, worst_viol, worst_x, o.compare,
      ref_s, o.solver, total_s, total_s > 0 ? ref_s / total_s : 0.0);
  return disagree == 0 ? 0 : 1;
}

int Main(int argc, char** argv) {
  CLI::App app{"IntMan: unsignalized intersection management of robot traffic"};
  app.require_subcommand(1);
  RunOptions o;
  auto* run = app.add_subcommand("run", "Run one stream of robots and write a run directory");
  run->add_option("--backend", o.backend,
                  "World to run in: sumo (SUMO through libsumo, headless), kinematic (the exact "
                  "double integrator) or lab (the lab robots, or the fleet emulator, as "
                  "--lab-config says)")
      ->capture_default_str();
  run->add_option("--lab-config", o.lab_config,
                  "With --backend lab: the lab configuration (robots, their addresses and rigid "
                  "bodies, the mocap, the ring; lab/README.md). SIGUSR1 or its estop_file stops "
                  "every robot. The run records its session in OUT/lab_session.jsonl.gz");
  run->add_option("--replay-session", o.replay_session,
                  "With --backend lab: play a recorded session (a run's lab_session.jsonl.gz) "
                  "through the backend and the controller instead of the lab, with the options "
                  "and --lab-config it ran with; fails at the first datagram or time that differs");
  run->add_option("--traci", o.traci,
                  "With --backend sumo: drive a SUMO started separately with --remote-port, at "
                  "HOST:PORT (over TraCI instead of libsumo)");
  run->add_option("--traci-wait", o.traci_wait_s,
                  "With --traci: how long to wait for SUMO to answer at HOST:PORT [s], at most "
                  "3600; an interrupt stops the wait at once")
      ->capture_default_str();
  run->add_flag("--gui", o.gui, "With --backend sumo: start sumo-gui and watch the run live");
  run->add_option("sumo_args", o.sumo_args,
                  "After --: options passed to SUMO verbatim, e.g. -- --fcd-output fcd.xml "
                  "--tripinfo-output tripinfo.xml");
  run->add_option("--scenario", o.scenario,
                  "Scenario TOML file, generated scenario directory or preset name (default, sim-1 "
                  "... sim-9, lab, long-approach)")
      ->capture_default_str();
  run->add_option("--policy", o.policy,
                  fmt::format("Crossing-order policy: NAME or NAME:KEY=VALUE,... ({}; see intman "
                              "policies), or the baseline {}",
                              fmt::join(BuiltinPolicies().Names(), ", "), kSumoNativePolicy));
  auto* rate = run->add_option("--rate", o.rate, "Homogeneous arrival rate [robots/lane/s]");
  run->add_option("--lane-rates", o.lane_rates, "Per-lane rates, e.g. 1=0.1,2=0.05 [robots/lane/s]")
      ->excludes(rate);
  run->add_option("--seed", o.seed, "Seed of every random stream (an integer from 0 to 2^64 - 1)");
  run->add_option("--duration", o.duration, "Arrival window [s]");
  run->add_option("--warmup", o.warmup, "Robots arriving before this are not counted [s]");
  run->add_option("--plan-step", o.plan_step, "Plan step h [s]; must divide T_c");
  run->add_option("--sim-step", o.sim_step, "Simulation step [s]; must divide h");
  run->add_option("--horizon", o.horizon, "Coordinated horizon T_h [s]");
  run->add_option("--out", o.out, "Run directory to write (replaced if it exists)");
  run->add_flag("--quiet", o.quiet, "No progress lines");
  run->add_option(
      "--video", o.video,
      "Also render the run as this video (.mp4) once it is written (see intman render)");
  run->add_option("--solver", o.solver,
                  "Trajectory solver: ipm (interior point with a Riccati recursion, the default) "
                  "or ipopt (the reference)")
      ->check(CLI::IsMember({"ipm", "ipopt"}))
      ->capture_default_str();
  run->add_option("--fallback-solver", o.fallback_solver,
                  "Solver that retries a problem the trajectory solver fails on, before the robot "
                  "falls back or is deferred: ipopt (the default) or none")
      ->check(CLI::IsMember({"ipopt", "none"}))
      ->capture_default_str();
  run->add_option("--save-problems", o.save_problems,
                  "Save trajectory problems to problems.jsonl: none, failed, slow, all")
      ->check(CLI::IsMember({"none", "failed", "slow", "all"}))
      ->capture_default_str();
  auto* policies =
      app.add_subcommand("policies", "List the crossing-order policies, with what each does");
  bool policy_names_only = false;
  policies->add_flag("--names", policy_names_only,
                     fmt::format("Print the crossing-order policies' names only, one per line "
                                 "(not the baseline {})",
                                 kSumoNativePolicy));
  ReplayOptions ro;
  auto* replay =
      app.add_subcommand("replay", "Solve saved trajectory problems (problems.jsonl) again");
  replay->add_option("file", ro.file, "A problems.jsonl written by run --save-problems")
      ->required();
  replay->add_option("--solver", ro.solver, "Solver: ipm (the default) or ipopt")
      ->check(CLI::IsMember({"ipm", "ipopt"}))
      ->capture_default_str();
  replay
      ->add_option("--compare", ro.compare,
                   "Check the solver against this reference solver on every problem "
                   "(objective within 1e-6 relative, constraints within 1e-9)")
      ->check(CLI::IsMember({"ipm", "ipopt"}));
  replay->add_option("--csv", ro.csv, "With --compare: write one row per problem to this CSV");
  replay->add_flag("--overwrite", ro.overwrite, "Replace an existing --csv file");
  replay->add_option("--every", ro.every, "Solve every k-th problem of the file only")
      ->check(CLI::PositiveNumber);
  replay->add_flag("--quiet", ro.quiet, "Print only disagreements and the total");
  const ScenarioCommand scenario_cmd = AddScenarioCommand(app, &g_interrupted);
  const RenderCommand render_cmd = AddRenderCommand(app, &g_interrupted);
  const CompareCommand compare_cmd = AddCompareCommand(app);
  const OptGapCommand optgap_cmd = AddOptGapCommand(app);
  const MocapCommand mocap_cmd = AddMocapCommand(app);

  // CLI11 answers a mistyped command with "A subcommand is required": name it.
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
      return 2;
    }
    level = found;
    path += " " + found->get_name();
  }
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
  if (*policies) {
    const PolicyRegistry registry = BuiltinPolicies();
    for (const PolicyEntry& e : registry.entries()) {
      if (policy_names_only) {
        std::cout << e.name << '\n';
        continue;
      }
      std::cout << fmt::format("{:<8} {}\n", e.name, e.description);
      for (const auto& [key, what] : e.parameters)
        std::cout << fmt::format("{:>10}=  {}\n", key, what);
    }
    if (!policy_names_only)
      std::cout << fmt::format("\nBaseline without IntMan's controller:\n{} {}\n",
                               kSumoNativePolicy, kSumoNativeDescription);
    return 0;
  }
  // The commands that stage outputs poll the interrupt and unwind, removing
  // what they staged (run does so itself; compare and optgap install their
  // own handlers, which also end their workers; mocap dump writes only to
  // stdout and ends at an interrupt as any program does).
  if (*replay || *scenario_cmd.app || *render_cmd.app) {
    std::signal(SIGINT, OnInterrupt);
    std::signal(SIGTERM, OnInterrupt);
  }
  if (*replay) return Replay(ro);
  if (*scenario_cmd.app) return scenario_cmd.run();
  if (*render_cmd.app) return render_cmd.run();
  if (*compare_cmd.app) return compare_cmd.run();
  if (*optgap_cmd.app) return optgap_cmd.run();
  if (*mocap_cmd.app) return mocap_cmd.run();
  return Run(o);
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
