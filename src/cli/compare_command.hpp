#pragma once
// `intman compare`: policies x scenarios x rates x streams on worker
// processes, one row per stream, resumable, with tables (compare/).
#include <functional>

namespace CLI {
class App;
}

namespace intman {

class WorldRegistry;

struct CompareCommand {
  CLI::App* app;             // the `compare` subcommand: true once parsed
  std::function<int()> run;  // runs it; returns the exit status
};
CompareCommand AddCompareCommand(CLI::App& app, const WorldRegistry& worlds);

}  // namespace intman
