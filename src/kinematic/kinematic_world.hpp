#pragma once
// The kinematic world's entry in the world registry (run/world_registry.hpp).
#include "run/world_registry.hpp"

namespace intman {

// "kinematic": the exact double integrator (kinematic_backend.hpp).
WorldEntry KinematicWorld();

}  // namespace intman
