#pragma once
// `intman mocap dump --pcap FILE`: the NatNet messages of a packet capture as
// JSON lines (mocap/natnet_json.hpp).
#include <functional>

namespace CLI {
class App;
}

namespace intman {

struct MocapCommand {
  CLI::App* app;             // the `mocap` subcommand: true once parsed
  std::function<int()> run;  // runs it; returns the exit status
};
MocapCommand AddMocapCommand(CLI::App& app);

}  // namespace intman
