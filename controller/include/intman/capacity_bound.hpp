#pragma once
// The capacity bound of a junction (docs/design.md §11.4): an upper bound on
// the long-run throughput [robots/s] that any crossing order and any safe
// trajectories can reach under the model of docs/design.md §2 and §4.2, from
// the conflict zones (4), the smallest platoon headway (6) allows and each
// lane path's crossing time. It knows nothing of how the geometry was made.
//
// Per lane q, with L_q the smallest robot length and v̄_q the largest speed
// bound a robot has there:
//   h_q = (L_q + c_q) / v̄_q    the least time between two fronts entering
//                              (c_q the lane's rear-end clearance);
//   τ_q = min(h_q, (w_q + L_q) / v̄_q)   the least time each robot adds to
//                              the time the lane's zone is occupied.
// The long-run exits per second λ_q satisfy λ_q h_q <= 1, and the shares of
// time f_q = λ_q τ_q in which lane q is occupied are an average of the sets
// of lanes occupied together, which (4) makes independent sets of the
// conflict graph. The bound is the LP max Σ_q λ_q over
//   λ_q τ_q <= Σ_{S∋q} y_S,  Σ_S y_S <= 1,  y >= 0,  0 <= λ_q <= 1/h_q
// (S: the maximal independent sets). Its weaker form with one row
// Σ_{q∈C} λ_q τ_q <= 1 per maximal clique C is reported beside it (the
// cliques that bind say where the junction is short); both agree on perfect
// conflict graphs. Each LP is solved by Clp and its value certified by weak
// duality from Clp's dual, so the reported bound does not rest on Clp's
// tolerances.
#include <vector>

#include "intman/geometry.hpp"

namespace intman {

// The most favourable robots a lane can see: the bound holds for any mix of
// robots at least this long and at most this fast.
struct LaneRobots {
  int lane = 0;
  double length_m = 0.0;  // smallest L on the lane [m]
  double vmax_mps = 0.0;  // largest speed bound on the lane [m/s]
};

struct LaneCapacity {
  int lane = 0;
  double headway_s = 0.0;    // h_q [s]
  double occupancy_s = 0.0;  // τ_q [s]
  double flow = 0.0;         // λ_q at the optimum of the bound's LP [robots/s]
};

// A set of lanes and its weight at an LP's optimum.
struct LaneSet {
  std::vector<int> lanes;  // lane ids, ascending
  double weight = 0.0;     // a schedule's share of time (independent sets), or a
                           // clique row's dual price (> 0: it binds the clique bound)
  double load = 0.0;       // cliques: Σ λ_q τ_q at the clique LP's optimum (<= 1)
};

struct CapacityBound {
  std::vector<LaneCapacity> lanes;  // in the geometry's order
  double capacity = 0.0;            // the certified bound on Σ_q λ_q [robots/s]
  double lp_value = 0.0;            // Σ_q λ_q at Clp's primal optimum [robots/s]
  // The independent sets with a share of time at that optimum (a schedule
  // that reaches it, as far as (4) and (6) tell).
  std::vector<LaneSet> schedule;
  // The clique form: its certified bound (>= capacity) and every maximal
  // clique, its weight the clique row's dual price.
  double clique_capacity = 0.0;
  std::vector<LaneSet> cliques;
  // Equal flows on every lane (homogeneous demand, every lane served):
  // n · the largest common λ, in each form [robots/s].
  double equal_flow_capacity = 0.0;
  double equal_flow_clique_capacity = 0.0;
};

// Every maximal clique of the geometry's conflict graph (lane ids, each
// ascending, in lexicographic order; a lane without conflicts is one).
std::vector<std::vector<int>> MaximalConflictCliques(const Geometry& geometry);
// Every maximal set of lanes of which no two conflict, in the same form.
std::vector<std::vector<int>> MaximalIndependentLaneSets(const Geometry& geometry);

// The bound for `robots`, one entry per lane of `geometry` (any order).
// Throws std::invalid_argument when a lane is missing or a length or speed is
// not positive and finite, std::runtime_error when Clp does not solve an LP.
CapacityBound ComputeCapacityBound(const Geometry& geometry, const std::vector<LaneRobots>& robots);

}  // namespace intman
