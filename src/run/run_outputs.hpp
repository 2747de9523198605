#pragma once
// The run outputs of docs/design.md §10 as observers of a run: trajectories.csv,
// phases.csv, collisions.csv, robots.csv, legs.csv, geometry.json, summary.json,
// problems.jsonl (RunSpec::save_problems), and progress lines on stderr
// (RunSpec::show_progress).
#include <memory>
#include <vector>

#include "run/run_observer.hpp"
#include "run/run_spec.hpp"
#include "util/output_directory.hpp"

namespace intman {

struct FileOutputChoice {
  // trajectories.csv, the largest file: left out only by a caller that checks
  // the rows in memory (intman compare) and removes the directory after.
  bool trajectories_csv = true;
};

// One observer per output, writing into `out`'s staging directory; each file
// is opened here, so a file that cannot be created fails before the run.
std::vector<std::unique_ptr<RunObserver>> RunFileOutputs(const OutputDirectory& out,
                                                         const RunSpec& spec,
                                                         FileOutputChoice choice = {});

// A number as trajectories.csv writes it (at most kTrajectoryNumberChars
// characters into buf; returns the end), and the value a reader gets back
// from that text, computed without the text where it can be.
inline constexpr int kTrajectoryNumberChars = 40;
char* FormatTrajectoryNumber(double v, char* buf);
double TrajectoryNumberAsRead(double v);

}  // namespace intman
