#pragma once
// `intman mocap dump --pcap FILE | --server ADDRESS`: the NatNet messages of
// a packet capture, or of a live Motive, as JSON lines (mocap/natnet_json.hpp).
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
