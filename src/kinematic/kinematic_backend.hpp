#pragma once
// The exact kinematic world (the paper's "ideal simulation"): each robot
// integrates the double integrator exactly with the acceleration its plan
// prescribes over the step (plans switch acceleration only on step boundaries).
#include <memory>

#include "intman/geometry.hpp"
#include "world/backend.hpp"

namespace intman {

std::unique_ptr<Backend> MakeKinematicBackend(const Geometry& geometry, double step_s);

}  // namespace intman
