#pragma once
// The run outputs of DESIGN §8 as observers of a run: trajectories.csv,
// phases.csv, collisions.csv, robots.csv, geometry.json, summary.json,
// problems.jsonl (RunSpec::save_problems), and progress lines on stderr
// (RunSpec::show_progress).
#include <memory>
#include <vector>

#include "run/run_observer.hpp"
#include "run/run_spec.hpp"
#include "util/output_directory.hpp"

namespace intman {

// One observer per output, writing into `out`'s staging directory; each file
// is opened here, so a file that cannot be created fails before the run.
std::vector<std::unique_ptr<RunObserver>> RunFileOutputs(const OutputDirectory& out,
                                                         const RunSpec& spec);

}  // namespace intman
