#include "backends/sumo_backend.hpp"

#include <fmt/format.h>

#include <string_view>

#include "backends/sumo_backend_factories.hpp"
#include "util/input_error.hpp"

namespace intman {

std::vector<std::string> SumoCommandLine(const SumoBackendOptions& o) {
  std::vector<std::string> args = {
      o.connection == SumoConnection::kTraciLaunch ? o.sumo_binary : std::string("sumo"),
      "--net-file",
      o.net_file,
      "--step-length",
      fmt::format("{}", o.step_s),
      // setSpeed(v + u dt) is exact only with the ballistic position update.
      "--step-method.ballistic",
      "true",
      // A robot waiting at the stop line must never be teleported away.
      "--time-to-teleport",
      "-1",
      // Register collisions, inside the junction too, and keep running: the
      // run counts them and the checker explains them.
      "--collision.check-junctions",
      "true",
      "--collision.action",
      "warn",
      "--seed",
      fmt::format("{}", o.seed),
      "--no-step-log",
      "true",
      // The network is netconvert's output; no schema lookups over the network.
      "--xml-validation.net",
      "never",
  };
  if (o.connection == SumoConnection::kTraciLaunch &&
      o.sumo_binary.find("gui") != std::string::npos) {
    args.insert(args.end(), {"--start", "true", "--quit-on-end", "true"});
  }
  args.insert(args.end(), o.extra_args.begin(), o.extra_args.end());
  return args;
}

namespace {

// The options SumoCommandLine sets, under every name SUMO knows them by, and
// what to do instead of passing them after --.
struct OwnedOption {
  std::vector<std::string_view> names;
  std::string_view instead;
};
const std::vector<OwnedOption>& OwnedOptions() {
  static const std::vector<OwnedOption> owned = {
      {{"step-length"}, "use intman's --sim-step"},
      {{"net-file", "net", "n"}, "the network is the scenario's (its `network` key)"},
      {{"seed", "srand"}, "use intman's --seed"},
      {{"step-method.ballistic"},
       "setSpeed follows the plans exactly only with the ballistic update"},
      {{"time-to-teleport"}, "a robot waiting at the stop line must never be teleported"},
      {{"collision.check-junctions", "collision.action"},
       "the run registers every collision, junctions included, and goes on"},
      {{"no-step-log", "xml-validation.net"}, "it is part of the run's contract with SUMO"},
  };
  return owned;
}

}  // namespace

void CheckUserSumoOptions(const SumoBackendOptions& o) {
  const bool gui = o.connection == SumoConnection::kTraciLaunch &&
                   o.sumo_binary.find("gui") != std::string::npos;
  for (const std::string& arg : o.extra_args) {
    if (arg.size() < 2 || arg[0] != '-') continue;
    // SUMO's forms: --name, --name=value, -n (one letter).
    std::string_view name(arg);
    name.remove_prefix(name.starts_with("--") ? 2 : 1);
    name = name.substr(0, name.find('='));
    for (const OwnedOption& owned : OwnedOptions())
      for (const std::string_view n : owned.names)
        if (name == n)
          throw InputError(fmt::format("SUMO option {}: intman sets it itself; {}",
                                       arg.substr(0, arg.find('=')), owned.instead));
    if (gui && (name == "start" || name == "quit-on-end"))
      throw InputError(fmt::format("SUMO option {}: intman sets it itself for --gui",
                                   arg.substr(0, arg.find('='))));
  }
}

std::unique_ptr<Backend> MakeSumoBackend(const SumoIntersection& net,
                                         const SumoBackendOptions& options) {
  CheckUserSumoOptions(options);
  if (options.connection == SumoConnection::kLibsumo) return MakeLibsumoBackend(net, options);
  return MakeTraciBackend(net, options);
}

}  // namespace intman
