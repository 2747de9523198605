#pragma once
// A SUMO network of two managed junctions for the tests of the network types
// (network/network.hpp): a west-east road w -> A -> B -> e of one lane of
// 0.7 m, and at each junction a north-south road crossing it (na -> A -> sa,
// nb -> B -> sb), straight movements only; junctions 30 m apart, dead ends
// 15 m from them.
// Lane paths: at A, 1 = na_0 -> as_0 and 2 = wa_0 -> ab_0; at B, 1 = nb_0 ->
// bs_0 and 2 = ab_0 -> be_0.
#include <filesystem>

namespace intman::testing {

// Builds it with netconvert into a fresh scratch directory and returns the
// .net.xml (the test fails where netconvert does). `two_lane_link`: the link
// A -> B has two lanes, A's path 2 ending on ab_0, and at B lane ab_0 goes
// on to be (path 2) and ab_1 turns to bs (path 3).
std::filesystem::path TwoJunctionChain(bool two_lane_link = false);

// A network drawn by hand that is not a grid (tests/data/hand_network): a
// four-way junction A, a T-junction B 20 m east of it and a T-junction C
// 25 m south of it, one lane of 0.7 m per road, one movement per incoming
// lane (B and C turn); built with netconvert into a fresh scratch directory.
std::filesystem::path HandDrawnNetwork();

}  // namespace intman::testing
