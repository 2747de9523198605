#include "cli/compare_command.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "compare/compare_mpi.hpp"
#include "compare/compare_runner.hpp"
#include "compare/compare_tables.hpp"
#include "run/world_registry.hpp"
#include "scenario/scenario.hpp"
#include "util/input_error.hpp"
#include "util/interrupt.hpp"

namespace intman {
namespace {

struct CompareOptions {
  std::string scenarios = "default", policies, rates, out, base = "ttr", backend = "sumo";
  int streams = 100;
  std::string first_seed = "1";  // parsed by ParseSeedOption: CLI11 wraps "-1" around
  int jobs = 0;                  // 0: the number of cores
  bool quiet = false;
  const WorldRegistry* worlds = nullptr;  // the streams' worlds
  std::string shard;                      // K/N (empty: all jobs)
  std::vector<std::string> merge;         // shard directories to merge into --out
};

// Set by SIGINT/SIGTERM: the comparison stops its workers, keeps the rows
// written so far and removes its run directories (RunComparison's `stop`).
std::atomic<bool> g_stop{false};
volatile std::sig_atomic_t g_signal = 0;
extern "C" void OnCompareSignal(int signal) {
  g_signal = signal;
  g_stop = true;
  g_process_interrupted = signal;  // a Python policy's call in an in-process stream ends too
}

void StopOnSignals() {
  std::signal(SIGINT, OnCompareSignal);
  std::signal(SIGTERM, OnCompareSignal);
}

int InterruptedStatus() { return 128 + (g_signal != 0 ? static_cast<int>(g_signal) : SIGINT); }

std::vector<std::string> SplitList(const std::string& text, const char* option) {
  std::vector<std::string> items;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ','))
    if (item.empty())
      throw InputError(fmt::format("--{} '{}': an empty entry", option, text));
    else
      items.push_back(item);
  if (!text.empty() && text.back() == ',')
    throw InputError(fmt::format("--{} '{}': an empty entry", option, text));
  return items;
}

// The scenarios' capacity bounds as tables.csv holds them: computed when it
// was written, from the scenarios as the comparison resolved them (this
// directory may not resolve their names again).
ScenarioCapacityMap TablesCapacities(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  if (!std::getline(in, line) || line != TablesCsvHeader())
    throw InputError(fmt::format("{}: not intman compare's tables", file.string()));
  const auto split = [](const std::string& text) {
    std::vector<std::string> fields;
    std::stringstream ss(text);
    for (std::string f; std::getline(ss, f, ',');) fields.push_back(f);
    if (!text.empty() && text.back() == ',') fields.emplace_back();
    return fields;
  };
  const std::vector<std::string> header = split(line);
  const auto column = [&](const char* name) {
    return static_cast<size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const size_t scenario = column("scenario"), capacity = column("capacity"),
               equal_flow = column("equal_flow_capacity");
  ScenarioCapacityMap out;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = split(line);
    if (f.size() != header.size() || f[capacity].empty() || f[equal_flow].empty()) continue;
    out[f[scenario]].capacity = std::stod(f[capacity]);
    out[f[scenario]].equal_flow_capacity = std::stod(f[equal_flow]);
  }
  return out;
}

// Prints the tables of the comparison in `out` to stdout.
void PrintTables(const std::string& out, const std::string& base) {
  std::cout << fmt::format(
      "{:<14} {:<12} {:>6} {:>7} {:>22} {:>18} {:>19} {:>19} {:>10} {:>16} {:>11} {:>11}\n",
      "scenario", "policy", "rate", "streams", "J [m]", "weighted TTC [s]",
      fmt::format("E(p) vs {} %", base), "B(p) %", "collisions", "thr. [robots/s]", "of capacity",
      "of eq. flow");
  std::vector<StreamRow> rows;
  {
    std::ifstream in(std::filesystem::path(out) / "streams.csv");
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) rows.push_back(StreamRow::FromCsv(line));
  }
  const ScenarioCapacityMap capacities =
      TablesCapacities(std::filesystem::path(out) / "tables.csv");
  for (const TableRow& t : Tabulate(rows, base, capacities))
    std::cout << fmt::format(
        "{:<14} {:<12} {:>6} {:>7} {:>11.2f} ± {:<8.2f} {:>8.2f} ± {:<7.2f} {:>8.2f} ± {:<8.2f} "
        "{:>8.2f} ± {:<8.2f} {:>10} {:>16.4f} {:>11} {:>11}\n",
        t.scenario, t.policy, t.rate >= 0 ? fmt::format("{}", t.rate) : "own", t.streams,
        t.objective_mean, t.objective_ci95, t.ttc_mean, t.ttc_ci95, t.e_mean, t.e_ci95, t.b_mean,
        t.b_ci95, t.world_collisions, t.throughput_mean,
        t.capacity > 0 ? fmt::format("{:.3f}", t.throughput_fraction_of_capacity) : "",
        t.equal_flow_capacity > 0
            ? fmt::format("{:.3f}", t.throughput_fraction_of_equal_flow_capacity)
            : "");
  std::cout << fmt::format("-> {}/tables.csv, {}/streams.csv\n", out, out);
}

int Merge(const CompareOptions& o) {
  std::vector<std::filesystem::path> dirs(o.merge.begin(), o.merge.end());
  StopOnSignals();
  CompareReport r;
  try {
    r = MergeShards(dirs, o.out, *o.worlds, &g_stop);
  } catch (const Interrupted&) {
    std::cerr << fmt::format("intman: interrupted: {} is not written\n", o.out);
    return InterruptedStatus();
  }
  std::cout << fmt::format("{} shards merged: {} streams, {} failed, intman-check violations {}\n",
                           dirs.size(), r.jobs, r.failed, r.check_violations);
  const auto settings =
      nlohmann::json::parse(std::ifstream(std::filesystem::path(o.out) / "compare.json"));
  PrintTables(o.out, settings.value("base_policy", "ttr"));
  if (r.plots_problem) std::cerr << "intman: warning: " << *r.plots_problem << "\n";
  return r.failed == 0 && r.check_violations == 0 && r.world_collisions == 0 ? 0 : 3;
}

// --rates: each a number (the bounds are CompareSettings::Validate's).
std::vector<double> ParseRates(const std::string& text) {
  std::vector<double> rates;
  for (const std::string& r : SplitList(text, "rates")) {
    size_t used = 0;
    double v = -1;
    try {
      v = std::stod(r, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != r.size()) throw InputError(fmt::format("--rates: '{}' is not a number", r));
    rates.push_back(v);
  }
  return rates;
}

// --shard K/N into s.shard_index and s.shard_count.
void ParseShard(const std::string& shard, CompareSettings& s) {
  const size_t slash = shard.find('/');
  try {
    size_t a = 0, b = 0;
    if (slash == std::string::npos) throw std::invalid_argument("");
    s.shard_index = std::stoi(shard.substr(0, slash), &a);
    s.shard_count = std::stoi(shard.substr(slash + 1), &b);
    if (a != slash || b != shard.size() - slash - 1) throw std::invalid_argument("");
  } catch (const std::exception&) {
    throw InputError(fmt::format("--shard {}: K/N, e.g. 3/8", shard));
  }
}

// The comparison the options ask for, parsed (validated by RunComparison).
CompareSettings SettingsOf(const CompareOptions& o) {
  CompareSettings s;
  s.worlds = o.worlds;
  s.scenarios = ExpandScenarioManifests(SplitList(o.scenarios, "scenario"));
  s.policies = SplitList(o.policies, "policies");
  s.rates = ParseRates(o.rates);
  s.streams = o.streams;
  s.first_seed = ParseSeedOption(o.first_seed, "--first-seed");
  s.backend = o.backend;
  s.base_policy = o.base;
  if (!o.shard.empty()) ParseShard(o.shard, s);
  return s;
}

// -j, or by default the cores of this host, shared among its ranks.
int WorkerCount(int jobs, const MpiWorld& world) {
  if (jobs < 0) throw InputError(fmt::format("-j {}: at least 1 (0: every core)", jobs));
  if (jobs > kMaxWorkerProcesses)
    throw InputError(fmt::format("-j {}: at most {} worker processes", jobs, kMaxWorkerProcesses));
  return jobs > 0 ? jobs
                  : std::max(1, static_cast<int>(std::thread::hardware_concurrency()) /
                                    world.ranks_on_this_host());
}

// The exit status of a comparison that `r` reports on.
int ReportStatus(const CompareReport& r) {
  return r.failed == 0 && r.check_violations == 0 && r.world_collisions == 0 ? 0 : 3;
}

// The comparison over the MPI ranks, its report in `r`; the exit status
// where this rank is done (rank 0 speaks for the job).
std::optional<int> RunOverRanks(const MpiWorld& world, const CompareSettings& s,
                                const CompareOptions& o, int workers, CompareReport& r) {
  std::optional<CompareReport> total;
  try {
    total = RunComparisonOverRanks(world, s, o.out, workers, !o.quiet && world.rank() == 0, g_stop);
  } catch (const Interrupted&) {  // while rank 1 merged the ranks' rows: no merge written
    r.interrupted = true;
    total = r;
  }
  if (!total) return 2;  // rank 0 said why
  r = *total;
  if (world.rank() != 0) {  // rank 0 speaks for the job
    if (r.interrupted) return InterruptedStatus();
    return ReportStatus(r);
  }
  return std::nullopt;
}

int Compare(const CompareOptions& o) {
  const MpiWorld world;  // one rank unless mpirun started us
  if (world.active() && !o.merge.empty()) throw InputError("--merge: not under mpirun");
  if (!o.merge.empty()) return Merge(o);
  if (o.policies.empty()) throw InputError("--policies: required (or --merge SHARD_DIR...)");
  const CompareSettings s = SettingsOf(o);
  const int workers = WorkerCount(o.jobs, world);
  StopOnSignals();
  CompareReport r;
  if (world.active()) {
    if (const std::optional<int> status = RunOverRanks(world, s, o, workers, r)) return *status;
  } else {
    r = RunComparison(s, o.out, workers, !o.quiet, g_stop);
  }
  if (r.interrupted) {
    std::cerr << fmt::format(
        "intman: interrupted: {} of {} streams are in {}/streams.csv; the same command "
        "resumes it\n",
        r.done_before + r.ran, r.jobs, o.out);
    return InterruptedStatus();
  }
  std::cout << fmt::format(
      "{} streams ({} found done, {} run now in {:.1f} s), {} failed, intman-check violations "
      "{}, world collisions {}\n",
      r.jobs, r.done_before, r.ran, r.wall_s, r.failed, r.check_violations, r.world_collisions);
  PrintTables(o.out, o.base);
  if (r.plots_problem) std::cerr << "intman: warning: " << *r.plots_problem << "\n";
  return ReportStatus(r);
}

}  // namespace

CompareCommand AddCompareCommand(CLI::App& app, const WorldRegistry& worlds) {
  auto o = std::make_shared<CompareOptions>();
  o->worlds = &worlds;
  CLI::App* c = app.add_subcommand(
      "compare",
      "Compare policies over scenarios, rates and streams (worker processes, resumable)");
  c->add_option("--scenario", o->scenarios,
                "Scenarios, comma-separated: presets, TOML files, scenario directories, or the "
                "manifest.json (or directory) of 'intman scenario generate'")
      ->capture_default_str();
  c->add_option("--policies", o->policies,
                "Policies, comma-separated (parameters with ';': bestseq:max_orders=500)");
  c->add_option("--rates", o->rates,
                fmt::format("Arrival rates [robots/lane/s], comma-separated, each at most {} "
                            "(default: each scenario's own)",
                            limits::kMaxRatePerLane));
  c->add_option("--streams", o->streams,
                fmt::format("Streams per scenario, policy and rate (at most {}; at most {} in "
                            "the whole comparison)",
                            kMaxStreams, kMaxJobs))
      ->capture_default_str();
  c->add_option("--first-seed", o->first_seed,
                "Seed of stream 0 (stream i: first seed + i; every seed at most 2^64 - 1)")
      ->capture_default_str();
  c->add_option("--backend", o->backend,
                fmt::format("{} (see intman worlds)", fmt::join(worlds.BatchNames(), " or ")))
      ->capture_default_str();
  c->add_option("--base", o->base, "Base policy of E(p) and B(p)")->capture_default_str();
  c->add_option(
      "-j,--jobs", o->jobs,
      fmt::format("Worker processes (default: one per core; at most {})", kMaxWorkerProcesses));
  c->add_option("--out", o->out, "Directory of the comparison (resumed when it holds one)")
      ->required();
  c->add_flag("--quiet", o->quiet, "No progress line");
  c->add_option("--shard", o->shard,
                "Run only shard K of N (jobs whose index % N == K - 1), e.g. a Slurm array task");
  c->add_option("--merge", o->merge,
                "Merge these finished shard directories (1/N ... N/N) into --out");
  return {c, [o] { return Compare(*o); }};
}

}  // namespace intman
