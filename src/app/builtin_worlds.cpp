#include "app/builtin_worlds.hpp"

#include "fleet/fleet_transport.hpp"
#include "kinematic/kinematic_world.hpp"
#include "lab/lab_world.hpp"
#include "sumo/sumo_world_entry.hpp"

namespace intman {

WorldRegistry BuiltinWorlds() {
  WorldRegistry worlds;
  worlds.Add(SumoWorld());
  worlds.Add(KinematicWorld());
  // The lab's emulated robots: src/fleet builds on src/lab, so it is handed in.
  worlds.Add(LabWorld([](const lab::LabConfig& config, std::shared_ptr<const LabCircuit> circuit,
                         double length_m, uint64_t run_seed) -> std::unique_ptr<lab::LabTransport> {
    return std::make_unique<fleet::FleetTransport>(config, std::move(circuit), length_m, run_seed);
  }));
  worlds.Add(SumoNativeWorld());
  return worlds;
}

}  // namespace intman
