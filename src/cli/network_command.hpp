#pragma once
// `intman network grid`: writes a warehouse grid of the paper's junction
// (docs/design.md §18.1) as a SUMO network with its plain sources.
#include <functional>

namespace CLI {
class App;
}

namespace intman {

struct NetworkCommand {
  CLI::App* app;             // the `network` subcommand: true once parsed
  std::function<int()> run;  // runs the parsed subcommand; returns the exit status
};
NetworkCommand AddNetworkCommand(CLI::App& app);

}  // namespace intman
