#pragma once
// The composition root: the worlds built into intman, registered in one
// place (each world describes itself in its own folder). The programs (intman,
// intman-train, the benchmarks) and the tests get their registry here; the
// libraries receive a `const WorldRegistry&`.
#include "run/world_registry.hpp"

namespace intman {

// sumo, kinematic, lab (over UDP, the fleet emulator or a recorded session)
// and the world-driven sumo-native, in that order.
WorldRegistry BuiltinWorlds();

}  // namespace intman
