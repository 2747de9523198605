#include "sumo/sumo_backend.hpp"

#include <fmt/format.h>

#include <string_view>

#include "network/sumo_contract.hpp"
#include "sumo/sumo_backend_factories.hpp"
#include "util/input_error.hpp"

namespace intman {

std::vector<std::string> SumoCommandLine(const SumoBackendOptions& o) {
  std::vector<std::string> args = {
      o.connection == SumoConnection::kTraciLaunch ? o.sumo_binary : std::string("sumo"),
      "--net-file", o.net_file};
  for (const SumoOption& option : SumoRunOptions(o.step_s, o.seed))
    args.insert(args.end(), {"--" + option.name, option.value});
  // SUMO's safe speed at insertion keeps NUMERICAL_EPS (1 mm) of the gap, so
  // it refused a robot that (6) admits 0.5 mm behind a stopped leader (Sim-2,
  // fcfs, 0.14 robots/lane/s, seed 5, t = 138.9 s; 4 of 700 campaign streams).
  // With this option SUMO inserts it, warning of an "emergency situation"
  // that its own braking model sees and the robot's plan does not (the
  // warning is left out, sumo_messages.hpp). It only lifts SUMO's veto: the
  // controller alone decides when a robot enters. Not in the scenarios'
  // sumocfg files (SumoRunOptions), whose plain SUMO runs insert by SUMO's rules.
  if (!o.native) args.insert(args.end(), {"--emergency-insert", "true"});
  if (o.connection == SumoConnection::kTraciLaunch &&
      o.sumo_binary.find("gui") != std::string::npos) {
    args.insert(args.end(), {"--start", "true", "--quit-on-end", "true"});
  }
  args.insert(args.end(), o.extra_args.begin(), o.extra_args.end());
  return args;
}

void CheckUserSumoOptions(const SumoBackendOptions& o) {
  const bool gui = o.connection == SumoConnection::kTraciLaunch &&
                   o.sumo_binary.find("gui") != std::string::npos;
  for (const std::string& arg : o.extra_args) {
    if (arg.size() < 2 || arg[0] != '-') continue;
    // SUMO's forms: --name, --name=value, -n (one letter).
    std::string_view name(arg);
    name.remove_prefix(name.starts_with("--") ? 2 : 1);
    name = name.substr(0, name.find('='));
    auto refuse = [&](const std::string& instead) {
      throw InputError(fmt::format("SUMO option {}: intman sets it itself; {}",
                                   arg.substr(0, arg.find('=')), instead));
    };
    if (name == "net-file" || name == "net" || name == "n")
      refuse("the network is the scenario's (its `network` key)");
    for (const SumoOption& owned : SumoRunOptions(o.step_s, o.seed)) {
      if (name == owned.name) refuse(owned.instead);
      for (const std::string& alias : owned.aliases)
        if (name == alias) refuse(owned.instead);
    }
    if (gui && (name == "start" || name == "quit-on-end"))
      throw InputError(fmt::format("SUMO option {}: intman sets it itself for --gui",
                                   arg.substr(0, arg.find('='))));
  }
}

std::unique_ptr<Backend> MakeSumoBackend(const SumoIntersection& net,
                                         const SumoBackendOptions& options) {
  return MakeSumoBackend(NetworkOf(net, options.net_file), options);
}

std::unique_ptr<Backend> MakeSumoBackend(const Network& net, const SumoBackendOptions& options) {
  CheckUserSumoOptions(options);
  if (options.connection == SumoConnection::kLibsumo) return MakeLibsumoBackend(net, options);
  return MakeTraciBackend(net, options);
}

}  // namespace intman
