#include "kinematic/kinematic_world.hpp"

#include "kinematic/kinematic_backend.hpp"
#include "run/network_links.hpp"
#include "run/prepared_run.hpp"

namespace intman {
namespace {

class Kinematic final : public World {
 public:
  std::unique_ptr<Backend> Start(const PreparedRun& run, const WorldContext&) const override {
    const PreparedNetwork& network = *run.network;
    if (!network.several_junctions())
      return MakeKinematicBackend(run.geometry(), run.spec.sim_step_s);
    return MakeKinematicNetworkBackend(network.network, LegLinksOf(network.links),
                                       run.spec.sim_step_s);
  }
};

}  // namespace

WorldEntry KinematicWorld() {
  WorldEntry e;
  e.name = "kinematic";
  e.description = "the exact double integrator, the paper's ideal simulation; no SUMO";
  e.batch = true;
  e.prepare = [](const RunConfig&, ScenarioConfig&) { return std::make_unique<Kinematic>(); };
  return e;
}

}  // namespace intman
