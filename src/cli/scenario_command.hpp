#pragma once
// `intman scenario generate`: writes self-contained SUMO scenario directories
// (the network, robots.rou.xml, scenario.sumocfg, scenario.toml) for a preset
// or scenario file, one per point of a grid of rates x seeds x `--set`
// overrides, with a manifest (manifest.csv, manifest.json) listing them.
#include <csignal>
#include <functional>

namespace CLI {
class App;
}

namespace intman {

struct ScenarioCommand {
  CLI::App* app;             // the `scenario` subcommand: true once parsed
  std::function<int()> run;  // runs the parsed subcommand; returns the exit status
};
// Registers `scenario` (with its subcommand `generate`) on `app`. Bad input
// is thrown as InputError by `run`, for main's one-line report; `interrupted`
// (set by the signal handler) is polled between scenario directories.
ScenarioCommand AddScenarioCommand(CLI::App& app, const volatile std::sig_atomic_t* interrupted);

}  // namespace intman
