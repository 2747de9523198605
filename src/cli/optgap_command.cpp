#include "cli/optgap_command.hpp"

#include <CLI/CLI.hpp>

#include <csignal>
#include <iostream>
#include <memory>
#include <string>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "compare/compare_jobs.hpp"
#include "compare/optgap.hpp"
#include "run/world_registry.hpp"
#include "util/input_error.hpp"
#include "util/interrupt.hpp"
#include "util/output_directory.hpp"

namespace intman {
namespace {

struct OptGapOptions {
  OptGapSettings settings;
  std::string first_seed = "1";  // parsed by ParseSeedOption: CLI11 wraps "-1" around
  int jobs = 0;                  // 0: one per core
  std::string out;
  bool quiet = false;
};

// Set by SIGINT/SIGTERM (to its number); RunOptGap polls it and ends its
// workers, and the staging directory of --out goes with the unwinding.
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void OnOptGapSignal(int signal) { g_interrupted = signal; }

int OptGap(const OptGapOptions& o) {
  if (o.jobs < 0) throw InputError(fmt::format("-j {}: at least 1 (0: every core)", o.jobs));
  OptGapSettings settings = o.settings;
  settings.first_seed = ParseSeedOption(o.first_seed, "--first-seed");
  settings.jobs =
      o.jobs > 0 ? o.jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  settings.Validate();
  settings.show_progress = !o.quiet;
  settings.interrupted = &g_interrupted;
  std::signal(SIGINT, OnOptGapSignal);
  std::signal(SIGTERM, OnOptGapSignal);
  // Before the work: a refused --out costs nothing.
  OutputDirectory out(o.out, OutputKind::kOptGap);
  std::vector<OptGapInstance> instances;
  std::optional<std::string> plot_problem;
  try {
    instances = RunOptGap(settings);
    plot_problem = WriteOptGap(out, settings, instances);
    ThrowIfInterrupted(&g_interrupted);  // asked for while the outputs were written
  } catch (const Interrupted& e) {
    std::cerr << fmt::format(
        "intman: interrupted (signal {}): {} is not written (an earlier output there is kept)\n",
        e.signal(), o.out);
    return 128 + e.signal();
  }
  out.Commit();

  // The order that must hold: bound >= combined >= bestseq >= ttr. Combined
  // and bestseq are compared to 1e-9 relative (combined >= bestseq by
  // construction), the bound to 1e-6 relative (CBC's tolerances).
  int ub_below_co = 0, co_below_bs = 0, bs_below_ttr = 0, ub_open = 0;
  for (const OptGapInstance& in : instances) {
    const double tol = 1e-9 * std::max(1.0, std::abs(in.c_bs));
    if (in.has_ub) {
      ub_below_co += in.c_ub < in.c_co - 1e-6 * std::max(1.0, std::abs(in.c_co));
      ub_open += !in.ub_proven;
    }
    co_below_bs += in.c_co < in.c_bs - tol;
    bs_below_ttr += in.c_bs < in.c_ttr - tol;
  }
  std::cout << fmt::format("{:>5} {:>9} {:>12} {:>12}   {:>9} {:>8} {:>8}   {:>14} {:>14}\n",
                           "|V_p|", "instances", "gap mean %", "gap p90 %", "(paper)", "mean %",
                           "p90 %", "to bound mean %", "to bound p90 %");
  for (const OptGapRow& r : TabulateOptGap(instances, settings.max_vp))
    std::cout << fmt::format(
        "{:>5} {:>9} {:>12.4f} {:>12.4f}   {:>9} {:>8} {:>8}   {:>14} {:>14}\n", r.n_vp, r.count,
        r.gap_mean_percent, r.gap_p90_percent,
        r.paper_count ? fmt::format("{}", *r.paper_count) : "",
        r.paper_mean_percent ? fmt::format("{:.2f}", *r.paper_mean_percent) : "",
        r.paper_p90_percent ? fmt::format("{:.2f}", *r.paper_p90_percent) : "",
        r.bound_count ? fmt::format("{:.4f}", r.bound_gap_mean_percent) : "",
        r.bound_count ? fmt::format("{:.4f}", r.bound_gap_p90_percent) : "");
  std::cout << fmt::format(
      "{} instances; bound < combined on {}, combined < bestseq on {}, bestseq < ttr on {}; "
      "bound searches not closed (CBC's time limit or its LP fallback): {}\n-> {}\n",
      instances.size(), ub_below_co, co_below_bs, bs_below_ttr, ub_open, out.target().string());
  if (plot_problem) std::cerr << "intman: warning: " << *plot_problem << "\n";
  return ub_below_co == 0 && co_below_bs == 0 && bs_below_ttr == 0 ? 0 : 3;
}

}  // namespace

OptGapCommand AddOptGapCommand(CLI::App& app, const WorldRegistry& worlds) {
  auto o = std::make_shared<OptGapOptions>();
  o->settings.worlds = &worlds;
  CLI::App* c = app.add_subcommand(
      "optgap",
      "Optimality gap of bestseq to combined optimization on the coordinated phases of "
      "bestseq runs (paper Table 2, Fig. 5)");
  OptGapSettings& s = o->settings;
  c->add_option("--scenario", s.scenario, "Scenario: preset, TOML file or scenario directory")
      ->capture_default_str();
  c->add_option("--rate", s.rate,
                "Arrival rate [robots/lane/s] (the scenario's bounds: scenarios/README.md)")
      ->capture_default_str();
  c->add_option("--streams", s.streams,
                fmt::format("Streams (stream i has seed first seed + i; at most {})", kMaxStreams))
      ->capture_default_str();
  c->add_option("--first-seed", o->first_seed, "Seed of stream 0 (every seed at most 2^64 - 1)")
      ->capture_default_str();
  c->add_option("--duration", s.duration_s,
                "Arrival window of each stream [s] (the scenario's bounds: scenarios/README.md)")
      ->capture_default_str();
  c->add_option("--horizon", s.horizon_s,
                "Coordinated-phase horizon T_h [s], a multiple of the scenario's plan step")
      ->capture_default_str();
  c->add_option(
       "--max-vp", s.max_vp,
       fmt::format("Compare the instances with |V_p| up to this (at most {})", kMaxComparedVp))
      ->capture_default_str();
  c->add_option("--backend", s.backend,
                fmt::format("{} (see intman worlds)", fmt::join(worlds.BatchNames(), " or ")))
      ->capture_default_str();
  c->add_flag("!--no-bound", s.bound, "Skip the certified upper bound (CBC)");
  c->add_option("--bound-time-limit", s.bound_time_limit_s,
                fmt::format("CBC's time limit per instance; the bound stays valid when it is hit "
                            "[s] (at most {})",
                            kMaxBoundTimeLimitS))
      ->capture_default_str();
  c->add_option("-j,--jobs", o->jobs,
                fmt::format("Worker processes, each running one stream at a time (default: one "
                            "per core; at most {})",
                            kMaxWorkerProcesses));
  c->add_option("--out", o->out, "Output directory")->required();
  c->add_flag("--quiet", o->quiet, "No progress lines");
  return {c, [o] { return OptGap(*o); }};
}

}  // namespace intman
