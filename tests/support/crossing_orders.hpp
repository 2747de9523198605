#pragma once
// Random coordinated-phase instances for the tests of the policies that
// search crossing orders (bestseq, ocp, combined, the certified bound).
#include <map>
#include <random>
#include <vector>

#include "intman/intersection_controller.hpp"

namespace intman::testing {

// Every order of `pending` that keeps each lane's order (positions in it;
// `pending` is in lane order, front first).
std::vector<std::vector<size_t>> AllLaneOrders(const std::vector<PendingRobot>& pending);

// A random V_p of `n` robots on random lanes of PaperGeometry, at most three
// on a lane, spaced so that (6) and (9) hold; admitted earlier, observed at
// t = 6 s.
struct Instance {
  std::vector<RobotParams> robots;
  std::map<int, RobotState> at_six;
};
Instance RandomInstance(std::mt19937_64& rng, int n);

// Admits the instance's robots (lane by lane, front first, 2.5 s apart) and
// coordinates at t = 6 s from the instance's states.
CoordinationStats Coordinate(IntersectionController& ctl, const Instance& in);

}  // namespace intman::testing
