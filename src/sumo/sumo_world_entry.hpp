#pragma once
// The SUMO worlds' entries in the world registry (run/world_registry.hpp).
#include "run/world_registry.hpp"

namespace intman {

// "sumo": SUMO moves the robots, the controller commands them (sumo_backend.hpp);
// in-process through libsumo, or over TraCI (--traci, --gui).
WorldEntry SumoWorld();
// The world-driven entry of --backend sumo: --policy sumo-native, SUMO's own
// junction logic and car following drive the robots (the baseline).
WorldEntry SumoNativeWorld();

}  // namespace intman
