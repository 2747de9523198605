#pragma once
// The sumo-native baseline (policy "sumo-native"): what a SUMO user has
// without IntMan. IntMan does not control the robots; SUMO's own junction
// logic, car following and insertion drive them (SumoBackendOptions::native).
// The run asks SUMO to insert each robot of the stream at its tentative time,
// records what SUMO then does, and writes the same outputs as a controlled
// run, from SUMO's states, so that intman-check and intman compare judge both
// alike:
//   - a robot arrives (t_arrival) at the first sample in which SUMO has it;
//   - every row is "coordinated" from arrival (t_coord = t_arrival): there is
//     no provisional phase, so (9) is not the robot's to keep;
//   - u of a row is the acceleration of the step that follows it, (v' - v)/dt
//     from SUMO's speeds (0 on a robot's last row, after which SUMO has it no
//     more); x_plan is empty (there is no plan);
//   - t_enter and t_exit are the instants, inside their step, at which the
//     sampled motion passes x = 0 and x = w + L;
//   - J takes x(t_A + T_h) from SUMO's samples (constant speed past the last);
//   - on a network, a robot's leg after the first arrives at the instant,
//     inside its step, at which the sampled motion passes the link's split.
#include <vector>

#include "demand/stream_generator.hpp"
#include "network/network.hpp"
#include "run/network_links.hpp"
#include "run/run_observer.hpp"
#include "run/run_spec.hpp"
#include "scenario/baseline_policies.hpp"
#include "world/backend.hpp"

namespace intman {

// Runs the stream on a world whose own logic drives the robots, on one
// junction or on a network of several (`network` its chained regions,
// `links` its ChainedLinks, docs/design.md §18.4): a robot's record per leg
// starts where the world reports it past a link's split, legs.csv and
// junctions.json are written, and every junction's monitor judges its
// region and the links into it.
RunResult RunWorldDrivenStream(const Network& network, const std::vector<ChainedLink>& links,
                               Backend& backend, const std::vector<TentativeRobot>& stream,
                               const RunSpec& spec, const std::vector<RunObserver*>& observers);

}  // namespace intman
