#pragma once
// `intman capacity`: the capacity bound of a scenario's junction and robots
// (docs/design.md §11.4): per lane the headway and occupancy times, the
// maximal conflict cliques and which bind, the bound, as text or JSON.
#include <functional>

namespace CLI {
class App;
}

namespace intman {

struct CapacityCommand {
  CLI::App* app;             // the `capacity` subcommand: true once parsed
  std::function<int()> run;  // runs it; returns the exit status
};
CapacityCommand AddCapacityCommand(CLI::App& app);

}  // namespace intman
