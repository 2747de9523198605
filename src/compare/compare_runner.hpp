#pragma once
// intman compare, its execution: worker processes that each run many streams
// one after another (libsumo holds one simulation per process; a process
// prepares each network once), a directory that grows one row per finished
// stream and resumes where it stopped, and the tables at the end.
//
// The directory DIR:
//   compare.json   the settings (a resumed comparison must match them)
//   streams.csv    one row per stream (StreamRow), sorted by job at the end
//   timings.csv    one row per stream: wall, precedence and solve times
//   failures.csv   streams that failed: the command that reproduces each
//   tables.csv     per scenario, policy and rate (compare_tables.hpp)
//   .runs/         run directories while their stream is checked (only what
//                  the workers wrote there is removed: work_dirs.hpp)
//   compare.json also records what the streams depend on (compare_inputs.hpp):
//   a comparison is resumed only when none of that has changed.
#include <atomic>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "compare/compare_jobs.hpp"

namespace intman {

struct CompareReport {
  long jobs = 0;         // in the comparison
  long done_before = 0;  // found in streams.csv when it started (not recomputed)
  long ran = 0;          // run now
  long failed = 0;       // rows with status failed, in all
  long check_violations = 0, world_collisions = 0;
  bool interrupted = false;
  double wall_s = 0;
  std::optional<std::string> plots_problem;  // why the plots are missing, if they are
};

// Checks that DIR is new, empty or a comparison of the same settings, that
// every scenario loads with every rate, and writes DIR/compare.json; throws
// InputError, having changed nothing, otherwise. RunComparison starts with it.
void PrepareComparisonDirectory(const CompareSettings& settings, const std::filesystem::path& dir);

// Runs every job of `settings` not yet in DIR/streams.csv on `workers`
// processes, then (when all are done) sorts the rows and writes the tables.
// `stop` (set by a signal handler) stops it after the rows written so far.
// Throws InputError, before running anything, when DIR holds something that
// is not a comparison, or a comparison with other settings.
CompareReport RunComparison(const CompareSettings& settings, const std::filesystem::path& dir,
                            int workers, bool progress, const std::atomic<bool>& stop,
                            const std::string& progress_label = "compare");

// Merges the directories of the shards 1/N ... N/N of one comparison (each
// finished) into `out` (new or empty), as one unsharded run of the same
// settings writes it: the same streams.csv and tables.csv. Throws InputError
// for shards of different comparisons, a shard missing or given twice, an
// unfinished shard, or an `out` that holds anything. The merge is written
// beside `out` and renamed into place; `stop` (when given and set) stops it
// before that with Interrupted, leaving nothing. The shards' settings are
// checked against `worlds`.
CompareReport MergeShards(const std::vector<std::filesystem::path>& shards,
                          const std::filesystem::path& out, const WorldRegistry& worlds,
                          const std::atomic<bool>* stop = nullptr);

}  // namespace intman
