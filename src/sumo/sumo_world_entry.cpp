#include "sumo/sumo_world_entry.hpp"

#include <fmt/format.h>

#include <charconv>

#include "run/network_links.hpp"
#include "run/prepared_run.hpp"
#include "scenario/baseline_policies.hpp"
#include "sumo/sumo_backend.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

// How the run reaches SUMO, from the world's options.
struct SumoLink {
  SumoConnection connection = SumoConnection::kLibsumo;
  std::string binary = "sumo";
  std::string host;
  int port = 0;
  double wait_s = 60.0;
};

SumoLink ParseLink(const WorldOptionValues& o) {
  SumoLink link;
  const std::string traci = o.Text("traci");
  link.wait_s = o.Number("traci-wait", 60.0);
  if (!traci.empty()) {
    const auto colon = traci.rfind(':');
    int port = 0;
    if (colon == std::string::npos ||
        std::from_chars(traci.data() + colon + 1, traci.data() + traci.size(), port).ec !=
            std::errc() ||
        port <= 0 || port > 65535)
      throw InputError("--traci: expected HOST:PORT, got '" + traci + "'");
    link.connection = SumoConnection::kTraciAttach;
    link.host = traci.substr(0, colon);
    link.port = port;
  } else if (o.Flag("gui")) {
    link.connection = SumoConnection::kTraciLaunch;
    link.binary = "sumo-gui";
  }
  return link;
}

class Sumo final : public World {
 public:
  Sumo(SumoLink link, std::vector<std::string> args, bool native)
      : link_(std::move(link)), args_(std::move(args)), native_(native) {}
  std::unique_ptr<Backend> Start(const PreparedRun& run, const WorldContext&) const override {
    SumoBackendOptions so;
    so.net_file = run.network->net_file;
    so.step_s = run.spec.sim_step_s;
    so.seed = run.scenario.seed;
    so.robot_width_m = run.scenario.robots.width_m;
    so.extra_args = args_;
    so.interrupted = run.spec.interrupted;
    if (native_) so.native = SumoNativeVehicles{};
    so.links = LegLinksOf(run.network->links);
    so.connection = link_.connection;
    if (link_.connection == SumoConnection::kTraciAttach) {
      so.traci_host = link_.host;
      so.traci_port = link_.port;
      so.traci_wait_s = link_.wait_s;
    } else if (link_.connection == SumoConnection::kTraciLaunch) {
      so.sumo_binary = link_.binary;
    }
    return MakeSumoBackend(run.network->network, so);
  }

 private:
  SumoLink link_;
  std::vector<std::string> args_;
  bool native_;
};

WorldEntry SumoEntry(bool native) {
  WorldEntry e;
  e.name = "sumo";
  e.options = {
      {"traci",
       "With --backend sumo: drive a SUMO started separately with --remote-port, at HOST:PORT "
       "(over TraCI instead of libsumo)",
       WorldOptionKind::kText},
      {"traci-wait",
       "With --traci: how long to wait for SUMO to answer at HOST:PORT [s], at most 3600; an "
       "interrupt stops the wait at once",
       WorldOptionKind::kNumber, 60.0},
      {"gui", "With --backend sumo: start sumo-gui and watch the run live", WorldOptionKind::kFlag},
  };
  e.args_label = "(SUMO options after --)";
  e.args_help =
      "After --: options passed to SUMO verbatim, e.g. -- --fcd-output fcd.xml "
      "--tripinfo-output tripinfo.xml";
  e.prepare = [native](const RunConfig& c, ScenarioConfig&) -> std::unique_ptr<World> {
    return std::make_unique<Sumo>(ParseLink(c.world_options), c.world_options.args, native);
  };
  return e;
}

}  // namespace

WorldEntry SumoWorld() {
  WorldEntry e = SumoEntry(/*native=*/false);
  e.description =
      "SUMO through libsumo, headless, or over TraCI with --traci or --gui: SUMO moves the "
      "robots, the controller commands their speed";
  e.batch = true;
  e.check_options = [](const WorldOptionValues& o) {
    const double wait_s = o.Number("traci-wait", 60.0);
    if (!(wait_s > 0 && wait_s <= 3600))
      throw InputError(
          fmt::format("--traci-wait: must be a number of seconds in (0, 3600], got {}", wait_s));
  };
  return e;
}

WorldEntry SumoNativeWorld() {
  WorldEntry e = SumoEntry(/*native=*/true);
  e.policy = std::string(kSumoNativePolicy);
  e.description =
      "no IntMan control: SUMO's own junction logic and car following drive the robots "
      "(--backend sumo only; a baseline)";
  e.policy_note = "SUMO's own logic drives the robots";
  e.batch = true;
  return e;
}

}  // namespace intman
