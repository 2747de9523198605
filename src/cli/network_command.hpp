#pragma once
// `intman network grid`: writes a warehouse grid of the paper's junction
// (docs/design.md §18.1) as a SUMO network with its plain sources.
#include <csignal>
#include <functional>

namespace CLI {
class App;
}

namespace intman {

struct NetworkCommand {
  CLI::App* app;             // the `network` subcommand: true once parsed
  std::function<int()> run;  // runs the parsed subcommand; returns the exit status
};
// `interrupted` (set by the signal handler) is polled between SUMO's tools.
NetworkCommand AddNetworkCommand(CLI::App& app, const volatile std::sig_atomic_t* interrupted);

}  // namespace intman
