#pragma once
// `intman optgap`: the optimality gap of bestseq to combined optimization on
// coordinated-phase instances of bestseq runs (paper Table 2, Fig. 5).
#include <functional>

namespace CLI {
class App;
}

namespace intman {

class WorldRegistry;

struct OptGapCommand {
  CLI::App* app;             // the `optgap` subcommand: true once parsed
  std::function<int()> run;  // runs it; returns the exit status
};
OptGapCommand AddOptGapCommand(CLI::App& app, const WorldRegistry& worlds);

}  // namespace intman
