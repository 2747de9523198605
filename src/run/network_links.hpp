#pragma once
// The links of a network of junctions (docs/design.md §18.2): each lane that
// is one managed junction's exit and the next one's approach, with the
// coordinates the chained regions are planned in, and condition (C) of
// recursive feasibility checked for a scenario's robots.
#include <string>
#include <vector>

#include "network/network.hpp"
#include "scenario/scenario.hpp"

namespace intman {

struct ChainedLink {
  std::string lane;                   // SUMO lane id: J's exit lane, K's approach lane
  std::string from_junction;          // J
  int from_path = 0;                  // p, J's lane path onto it
  std::string to_junction;            // K
  int to_path = 0;                    // q, K's lane path from it
  double length_m = 0.0;              // the lane's length [m]
  double offset_m = 0.0;              // Δ: x_K = x_J - Δ, so K's stop line is x_J = Δ [m]
  double split_m = 0.0;               // J's region of p ends at x_J = w_J + L [m]
  double approach_m = 0.0;            // d'_K = Δ - split: K's approach region [m]
  double rear_end_clearance_m = 0.0;  // the larger of p's and q's [m]
};

// What a world needs of the links to move robots leg by leg.
std::vector<LegLink> LegLinksOf(const std::vector<ChainedLink>& links);

// Every link of a padded network (PrepareNetwork), by junction and path of
// J; `robot_length_m` is L, the longest robot's (the padded zone holds the
// tracking-error bound b at both ends already, so its rear leaves it at w + L).
std::vector<ChainedLink> ChainedLinks(const Network& padded, double robot_length_m);

// What a link's approach must hold for (C): D_h(v̄) of the fastest robot on
// J's lane path or K's, on the scenario's plan grid [m].
double NeededApproach(const ScenarioConfig& scenario, const Network& padded,
                      const ChainedLink& link);

// Throws InputError (one line naming the scenario file, the link and both
// lengths) for the first link whose approach d'_K is shorter than
// NeededApproach: a robot that leaves J at its speed bound could not stop
// before K.
void CheckChainedApproaches(const ScenarioConfig& scenario, const Network& padded,
                            const std::vector<ChainedLink>& links);

// The same for every approach from the network's boundary (a lane path that
// no link leads onto): D_h(v̄) of its fastest robot; throws InputError naming
// the junction, the lane and both lengths.
void CheckBoundaryApproaches(const ScenarioConfig& scenario, const Network& padded,
                             const std::vector<ChainedLink>& links);

}  // namespace intman
