#pragma once
// The exact kinematic world (the paper's "ideal simulation"): each robot
// integrates the double integrator exactly with the acceleration its plan
// prescribes over the step (plans switch acceleration only on step boundaries),
// at one junction or across a network of them.
#include <memory>
#include <vector>

#include "intman/geometry.hpp"
#include "network/network.hpp"
#include "world/backend.hpp"

namespace intman {

std::unique_ptr<Backend> MakeKinematicBackend(const Geometry& geometry, double step_s);

// The same world on a network of junctions: a robot follows its route leg
// by leg, reported on its current leg (junction, lane path, that junction's
// coordinate), and leaves the world at the end of its last leg's exit.
// Throws std::invalid_argument for a link naming a junction or lane path the
// network lacks; Admit throws it for a route whose legs are not linked.
std::unique_ptr<Backend> MakeKinematicNetworkBackend(const Network& network,
                                                     std::vector<LegLink> links, double step_s);

}  // namespace intman
