#pragma once
// intman compare, its data (docs/design.md §11.2): the settings of a comparison, the
// jobs they make (policies x scenarios x rates x streams), and the row that
// each finished stream appends to streams.csv.
//
// Every policy and rate of a scenario runs on the same streams: stream i has
// seed first_seed + i whatever the policy and rate, so that E(p) and B(p)
// compare policies stream by stream (common random numbers).
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace intman {

// The most a comparison (and optgap) may ask for: beyond them it is not a
// comparison one machine runs (refused in one line before any work starts).
inline constexpr int kMaxStreams = 100000;        // --streams, per scenario, policy and rate
inline constexpr long kMaxJobs = 1000000;         // streams in a whole comparison
inline constexpr int kMaxWorkerProcesses = 1024;  // -j

// "7" -> 7; anything but a decimal integer from 0 to 2^64 - 1 is refused
// naming `option` (CLI11 reads "-1" as 2^64 - 1).
uint64_t ParseSeedOption(const std::string& text, const char* option);
// Why the seeds first_seed, ..., first_seed + streams - 1 of `streams`
// streams do not all exist (they would wrap past 2^64 - 1), or "".
std::string SeedRangeProblem(uint64_t first_seed, long streams);

class WorldRegistry;

struct CompareSettings {
  std::vector<std::string> scenarios;  // presets, TOML files or scenario directories
  std::vector<std::string> policies;   // policy specs (policy_registry.hpp)
  std::vector<double> rates;           // robots/lane/s; empty: each scenario's own traffic
  int streams = 100;                   // per scenario, policy and rate
  uint64_t first_seed = 1;             // stream i has seed first_seed + i
  std::string backend = "sumo";        // a world that runs unattended (WorldEntry::batch)
  // The worlds the streams run in (the composition root's: app/builtin_worlds.hpp);
  // not recorded. Validate and the runs need them.
  const WorldRegistry* worlds = nullptr;
  const WorldRegistry& Worlds() const;
  std::string base_policy = "ttr";  // E(p), B(p) against it
  // This process runs the jobs whose index % shard_count == shard_index - 1
  // (--shard K/N, for the job arrays of a batch scheduler); 1/1: all.
  int shard_index = 1, shard_count = 1;
  bool RunsJob(long index) const { return index % shard_count == shard_index - 1; }
  // Throws InputError (one line naming the option) on bad settings: an empty
  // or repeated list entry, an unknown policy, a rate that is not a finite
  // number >= 0, a base policy that is not compared, a comma in a scenario
  // name, more streams than kMaxStreams or jobs than kMaxJobs, seeds that
  // wrap past 2^64 - 1.
  void Validate() const;
  // What a resumed comparison must match (compare.json); "shard" only when
  // sharded.
  nlohmann::json ToJson() const;
  // Back from compare.json (validated against `worlds`); throws InputError
  // naming `file` when it is not one.
  static CompareSettings FromJson(const nlohmann::json& j, const std::string& file,
                                  const WorldRegistry& worlds);
};

// The --scenario list with each `intman scenario generate` manifest in it (a
// manifest.json, or the grid directory that holds one) replaced by the
// scenario directories it lists, in its order. Throws InputError naming the
// manifest when it cannot be read or lists no directory.
std::vector<std::string> ExpandScenarioManifests(const std::vector<std::string>& scenarios);

// A policy of a comparison as the registry's spec: compare separates policy
// parameters with ';' ("bestseq:max_orders=500;max_seconds=2") because ','
// separates the policies.
std::string RegistrySpecText(std::string policy);

struct CompareJob {
  long index = 0;  // position in PlanJobs' list: the row order of streams.csv
  std::string scenario, policy;
  double rate = -1.0;  // < 0: the scenario's own traffic
  int stream = 0;
  uint64_t seed = 0;
  // The `intman run` command line that reproduces this stream.
  std::string Command(const std::string& backend) const;
};

// Scenario-major, then rate, stream, policy: the policies of one stream run
// close together, so a partial comparison already pairs them.
std::vector<CompareJob> PlanJobs(const CompareSettings& settings);

// One finished stream: its job, the run's figures (summary.json) and the
// independent checker's verdict. Holds nothing that varies between runs of
// the same job (timings go to timings.csv), so rows are byte-identical.
struct StreamRow {
  long index = 0;
  std::string scenario, policy;
  double rate = -1.0;
  int stream = 0;
  uint64_t seed = 0;
  std::string status = "ok";  // ok, or failed (the error is in failures.csv)
  double objective = 0, ttc_weighted = 0, throughput = 0;
  int counted_robots = 0, counted_exited = 0, robots_admitted = 0;
  bool completed = false;
  long monitor_violations = 0;  // the controller's own safety monitor
  long check_violations = 0;    // intman-check on the run directory
  long world_collisions = 0;
  long solver_failures = 0;

  // The row of `job` before it has run: its fields, no figures.
  static StreamRow Of(const CompareJob& job);
  static std::string CsvHeader();
  std::string ToCsv() const;
  // Throws std::invalid_argument when `line` is not a row of CsvHeader().
  static StreamRow FromCsv(const std::string& line);
};

// One junction's figures in a finished stream on a network of several
// junctions (junction_streams.csv; summary.json's `junctions`): J, weighted
// TTC and throughput over the robots that crossed it.
struct JunctionStreamRow {
  long index = 0;  // the stream's job
  std::string scenario, policy;
  double rate = -1.0;
  int stream = 0;
  uint64_t seed = 0;
  std::string junction;  // SUMO junction id
  double objective = 0, ttc_weighted = 0, throughput = 0;
  int counted_robots = 0, counted_exited = 0;

  static std::string CsvHeader();
  std::string ToCsv() const;
  // Throws std::invalid_argument when `line` is not a row of CsvHeader().
  static JunctionStreamRow FromCsv(const std::string& line);
};

// `text` between `quote`s, each `quote` inside doubled: a CSV field ('"') or
// a gnuplot string (\').
std::string DoubledQuoted(const std::string& text, char quote);

// A stream's timings (timings.csv): wall time, and per coordinated phase the
// precedence decision and the trajectory solves.
struct StreamTimings {
  long index = 0;
  double wall_s = 0, precedence_mean_s = 0, precedence_max_s = 0, solve_s = 0;
  int phases = 0;
  static std::string CsvHeader();
  std::string ToCsv() const;
};

}  // namespace intman
