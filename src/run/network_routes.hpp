#pragma once
// Routes and demand on a network of junctions (docs/design.md §18.4): where
// robots enter (the lane paths no link leads onto), the route a robot takes
// from there (straight on along the links until it leaves the network), the
// regions a network run plans in (each link split between its two junctions),
// and the stream of a scenario's [traffic] on the network's entries.
#include <cstdint>
#include <string>
#include <vector>

#include "demand/stream_generator.hpp"
#include "network/network.hpp"
#include "run/network_links.hpp"
#include "scenario/scenario.hpp"

namespace intman {

// The lane paths of the network that robots enter by: those no link leads
// onto, by junction (in the network's order) and lane path id.
std::vector<RouteLeg> EntryPaths(const Network& network, const std::vector<ChainedLink>& links);

// The route from `entry`: on along the link out of each leg's lane path
// until one leaves the network. An incoming lane has one path (see
// docs/design.md §2.2), so the path it has is the only way on.
std::vector<RouteLeg> OnwardRoute(const RouteLeg& entry, const std::vector<ChainedLink>& links);

// The padded network as a network run plans it: on every link, J's exit
// region ends at the split (its exit length becomes split - w) and K's
// approach region starts there (d'_K), and every lane path of a chain of
// links keeps the largest rear-end clearance along it, so that (6) on a link
// is one rule whichever junction plans the follower.
Network ChainedRegions(Network padded, const std::vector<ChainedLink>& links);

// The stream of the scenario's [traffic] on the network's entries: each
// entry lane path's Poisson arrivals as GenerateStream draws them on its
// junction's geometry, with a seed of its own per junction (StreamPurpose::
// kJunctionSeed of `seed` and the junction's index), every robot on its
// OnwardRoute with the lowest speed bound along it; ids 1..n in order of
// tentative arrival (ties: junction, lane). Throws InputError as
// GenerateStream does, for more than limits::kMaxExpectedRobots expected, and
// for a traffic.entry_rates edge where no robot enters. `expected_robots`,
// when given, gets the expected number of robots.
std::vector<TentativeRobot> NetworkStream(const ScenarioConfig& config, const Network& chained,
                                          const std::vector<ChainedLink>& links, uint64_t seed,
                                          double* expected_robots = nullptr);

}  // namespace intman
