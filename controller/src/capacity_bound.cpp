// The capacity bound (docs/design.md §11.4): the LPs over independent sets and
// over cliques of the conflict graph, solved by Clp and certified by weak duality.
#include "intman/capacity_bound.hpp"

#include <CoinPackedMatrix.hpp>
#include <CoinPackedVector.hpp>
#include <OsiClpSolverInterface.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

namespace intman {
namespace {

using Set = std::vector<int>;  // positions in the geometry's lane list, ascending

Set Intersect(const Set& a, const Set& b) {
  Set out;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

// Bron–Kerbosch with a pivot: every maximal clique of `adjacent` that holds
// `r`, more of `p` and none of `x`.
void BronKerbosch(const std::vector<Set>& adjacent, Set r, Set p, Set x, std::vector<Set>& out) {
  if (p.empty() && x.empty()) {
    std::sort(r.begin(), r.end());
    out.push_back(r);
    return;
  }
  // The pivot of P ∪ X with the most neighbours in P: only its non-neighbours branch.
  int pivot = p.empty() ? x.front() : p.front();
  size_t most = 0;
  for (const Set* s : {&p, &x})
    for (const int u : *s)
      if (const size_t n = Intersect(adjacent[u], p).size(); n >= most) most = n, pivot = u;
  for (const int v : Set(p)) {
    if (std::binary_search(adjacent[pivot].begin(), adjacent[pivot].end(), v)) continue;
    Set r2 = r;
    r2.push_back(v);
    BronKerbosch(adjacent, r2, Intersect(p, adjacent[v]), Intersect(x, adjacent[v]), out);
    p.erase(std::find(p.begin(), p.end(), v));
    x.insert(std::upper_bound(x.begin(), x.end(), v), v);
  }
}

// The maximal cliques of the conflict graph (conflicting = true) or of its
// complement (the maximal independent sets), as positions.
std::vector<Set> MaximalSets(const Geometry& g, bool conflicting) {
  const int n = g.num_lanes();
  std::vector<Set> adjacent(n);
  Set all;
  for (int a = 0; a < n; ++a) {
    all.push_back(a);
    for (int b = 0; b < n; ++b)
      if (a != b && g.Conflict(g.lanes()[a].id, g.lanes()[b].id) == conflicting)
        adjacent[a].push_back(b);
  }
  std::vector<Set> out;
  if (n > 0) BronKerbosch(adjacent, {}, all, {}, out);
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<int> Ids(const Geometry& g, const Set& positions) {
  std::vector<int> ids;
  for (const int q : positions) ids.push_back(g.lanes()[q].id);
  std::sort(ids.begin(), ids.end());
  return ids;
}

// h_q and τ_q (docs/design.md §11.4) for every lane, in the geometry's order.
std::vector<LaneCapacity> LaneTimes(const Geometry& g, const std::vector<LaneRobots>& robots) {
  std::map<int, LaneRobots> by_lane;
  for (const LaneRobots& r : robots) by_lane[r.lane] = r;
  std::vector<LaneCapacity> out;
  for (const LaneGeometry& lane : g.lanes()) {
    const auto it = by_lane.find(lane.id);
    if (it == by_lane.end())
      throw std::invalid_argument("capacity: no robot parameters for lane " +
                                  std::to_string(lane.id));
    const double l = it->second.length_m, v = it->second.vmax_mps;
    if (!(l > 0 && std::isfinite(l) && v > 0 && std::isfinite(v)))
      throw std::invalid_argument("capacity: lane " + std::to_string(lane.id) +
                                  ": robot length and speed bound must be positive and finite");
    LaneCapacity c;
    c.lane = lane.id;
    c.headway_s = (l + lane.rear_end_clearance_m) / v;
    c.occupancy_s = std::min(c.headway_s, (lane.intersection_length_m + l) / v);
    out.push_back(c);
  }
  return out;
}

// max cost·x subject to rows·x <= rhs and 0 <= x <= upper (every upper finite).
struct Lp {
  std::vector<double> cost, upper;
  std::vector<std::vector<std::pair<int, double>>> rows;
  std::vector<double> rhs;
};
struct LpSolution {
  std::vector<double> x, dual;
  double primal = 0.0;  // cost·x at Clp's optimum
  double bound = 0.0;   // the certified bound on the LP's optimum
};

// Weak duality: for any y >= 0, rhs·y + Σ_j upper_j max(0, cost_j - (Aᵀy)_j)
// is at least cost·x for every feasible x; at Clp's dual it is the optimum.
double CertifiedBound(const Lp& lp, const std::vector<double>& y) {
  std::vector<double> reduced = lp.cost;
  double bound = 0.0;
  for (size_t i = 0; i < lp.rows.size(); ++i) {
    bound += lp.rhs[i] * y[i];
    for (const auto& [j, a] : lp.rows[i]) reduced[j] -= a * y[i];
  }
  for (size_t j = 0; j < reduced.size(); ++j) bound += lp.upper[j] * std::max(0.0, reduced[j]);
  return bound;
}

LpSolution SolveCertified(const Lp& lp) {
  const int n = static_cast<int>(lp.cost.size());
  CoinPackedMatrix matrix(false, 0, 0);  // row-ordered
  matrix.setDimensions(0, n);
  for (const auto& row : lp.rows) {
    CoinPackedVector v;
    for (const auto& [j, a] : row) v.insert(j, a);
    matrix.appendRow(v);
  }
  std::vector<double> lower(n, 0.0), cost;
  for (const double c : lp.cost) cost.push_back(-c);  // Clp minimizes
  const std::vector<double> row_lower(lp.rows.size(), -std::numeric_limits<double>::infinity());
  OsiClpSolverInterface solver;
  solver.messageHandler()->setLogLevel(0);
  solver.setHintParam(OsiDoReducePrint, true, OsiHintTry);
  solver.loadProblem(matrix, lower.data(), lp.upper.data(), cost.data(), row_lower.data(),
                     lp.rhs.data());
  solver.initialSolve();
  if (!solver.isProvenOptimal()) throw std::runtime_error("capacity: Clp did not solve the LP");
  LpSolution s;
  s.x.assign(solver.getColSolution(), solver.getColSolution() + n);
  for (size_t i = 0; i < lp.rows.size(); ++i)  // <= 0 on a binding <= row of a minimization
    s.dual.push_back(std::max(0.0, -solver.getRowPrice()[i]));
  for (int j = 0; j < n; ++j) s.primal += lp.cost[j] * s.x[j];
  s.bound = CertifiedBound(lp, s.dual);
  return s;
}

// The lane columns: one per lane (cost 1, λ_q <= 1/h_q), or with equal flows
// one for all (cost n, λ <= min_q 1/h_q). Column of lane q: LaneColumn.
Lp LaneColumns(const std::vector<LaneCapacity>& lanes, bool equal) {
  Lp lp;
  for (const LaneCapacity& l : lanes) {
    if (equal && !lp.cost.empty()) {
      lp.cost[0] += 1.0;
      lp.upper[0] = std::min(lp.upper[0], 1.0 / l.headway_s);
      continue;
    }
    lp.cost.push_back(1.0);
    lp.upper.push_back(1.0 / l.headway_s);
  }
  return lp;
}
int LaneColumn(int q, bool equal) { return equal ? 0 : q; }

// Σ_{q∈C} τ_q λ_q <= 1 for every clique C.
Lp CliqueLp(const std::vector<LaneCapacity>& lanes, const std::vector<Set>& cliques, bool equal) {
  Lp lp = LaneColumns(lanes, equal);
  for (const Set& c : cliques) {
    std::map<int, double> row;
    for (const int q : c) row[LaneColumn(q, equal)] += lanes[q].occupancy_s;
    lp.rows.emplace_back(row.begin(), row.end());
    lp.rhs.push_back(1.0);
  }
  return lp;
}

// τ_q λ_q <= Σ_{S∋q} y_S for every lane, Σ_S y_S <= 1 (y_S <= 1: implied).
Lp IndependentSetLp(const std::vector<LaneCapacity>& lanes, const std::vector<Set>& sets,
                    bool equal) {
  Lp lp = LaneColumns(lanes, equal);
  const int first = static_cast<int>(lp.cost.size());
  std::vector<std::pair<int, double>> total;
  for (size_t k = 0; k < sets.size(); ++k) {
    lp.cost.push_back(0.0);
    lp.upper.push_back(1.0);
    total.emplace_back(first + static_cast<int>(k), 1.0);
  }
  for (size_t q = 0; q < lanes.size(); ++q) {
    std::vector<std::pair<int, double>> row{
        {LaneColumn(static_cast<int>(q), equal), lanes[q].occupancy_s}};
    for (size_t k = 0; k < sets.size(); ++k)
      if (std::binary_search(sets[k].begin(), sets[k].end(), static_cast<int>(q)))
        row.emplace_back(first + static_cast<int>(k), -1.0);
    lp.rows.push_back(row);
    lp.rhs.push_back(0.0);
  }
  lp.rows.push_back(total);
  lp.rhs.push_back(1.0);
  return lp;
}

}  // namespace

std::vector<std::vector<int>> MaximalConflictCliques(const Geometry& geometry) {
  std::vector<std::vector<int>> out;
  for (const Set& c : MaximalSets(geometry, true)) out.push_back(Ids(geometry, c));
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::vector<int>> MaximalIndependentLaneSets(const Geometry& geometry) {
  std::vector<std::vector<int>> out;
  for (const Set& s : MaximalSets(geometry, false)) out.push_back(Ids(geometry, s));
  std::sort(out.begin(), out.end());
  return out;
}

CapacityBound ComputeCapacityBound(const Geometry& geometry,
                                   const std::vector<LaneRobots>& robots) {
  CapacityBound b;
  b.lanes = LaneTimes(geometry, robots);
  if (b.lanes.empty()) return b;
  const std::vector<Set> sets = MaximalSets(geometry, false);
  const LpSolution s = SolveCertified(IndependentSetLp(b.lanes, sets, false));
  b.capacity = s.bound;
  b.lp_value = s.primal;
  for (size_t q = 0; q < b.lanes.size(); ++q) b.lanes[q].flow = std::max(0.0, s.x[q]);
  for (size_t k = 0; k < sets.size(); ++k)
    if (const double share = s.x[b.lanes.size() + k]; share > 1e-9)
      b.schedule.push_back({Ids(geometry, sets[k]), share, 0.0});
  const std::vector<Set> cliques = MaximalSets(geometry, true);
  const LpSolution c = SolveCertified(CliqueLp(b.lanes, cliques, false));
  b.clique_capacity = c.bound;
  for (size_t k = 0; k < cliques.size(); ++k) {
    LaneSet set{Ids(geometry, cliques[k]), c.dual[k], 0.0};
    for (const int q : cliques[k]) set.load += b.lanes[q].occupancy_s * c.x[q];
    b.cliques.push_back(set);
  }
  b.equal_flow_capacity = SolveCertified(IndependentSetLp(b.lanes, sets, true)).bound;
  b.equal_flow_clique_capacity = SolveCertified(CliqueLp(b.lanes, cliques, true)).bound;
  return b;
}

}  // namespace intman
