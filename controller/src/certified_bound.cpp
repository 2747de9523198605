// The mixed-integer linear relaxation of problem (11) and its solve by CBC
// (certified_bound.hpp states the relaxation; the README argues each step).
//
// Columns, per robot r of V_p in lane order: x_{r,0..N}, v_{r,0..N},
// u_{r,0..N-1}, y_r (its share of the value), s_r (scheduled); per robot in
// a conflicting pair, e_{r,c} and f_{r,c} per check instant c; one o per
// conflicting pair. CBC minimizes -Σ y_r.
#include "intman/certified_bound.hpp"

#include <CbcHeuristic.hpp>
#include <CbcHeuristicFPump.hpp>
#include <CbcModel.hpp>
#include <CglClique.hpp>
#include <CglFlowCover.hpp>
#include <CglGomory.hpp>
#include <CglKnapsackCover.hpp>
#include <CglMixedIntegerRounding2.hpp>
#include <CglProbing.hpp>
#include <CoinPackedMatrix.hpp>
#include <OsiClpSolverInterface.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>

#include "intman/constraints.hpp"

namespace intman {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The relaxation as rows over columns, before it goes to CBC.
class Milp {
 public:
  int AddColumn(double lower, double upper, bool integer, double cost = 0.0) {
    lower_.push_back(lower);
    upper_.push_back(upper);
    integer_.push_back(integer);
    cost_.push_back(cost);
    return static_cast<int>(lower_.size()) - 1;
  }
  void SetBounds(int col, double lower, double upper) {
    lower_[static_cast<size_t>(col)] = lower;
    upper_[static_cast<size_t>(col)] = upper;
  }
  // Σ terms <= upper; with a switch s, only when s = 1: Σ terms + M s <= upper + M,
  // where M makes the row hold at s = 0 for every value within the column bounds.
  void AddRow(const std::vector<std::pair<int, double>>& terms, double upper, int on_switch = -1) {
    AddRange(terms, -kInf, upper, on_switch);
  }
  void AddEquality(const std::vector<std::pair<int, double>>& terms, double value) {
    AddRange(terms, value, value, -1);
  }

  int columns() const { return static_cast<int>(lower_.size()); }
  int rows() const { return static_cast<int>(row_lower_.size()); }
  int binaries() const {
    return static_cast<int>(std::count(integer_.begin(), integer_.end(), true));
  }

  void Load(OsiClpSolverInterface& solver) const {
    CoinPackedMatrix matrix(false, 0, 0);  // row-ordered
    matrix.setDimensions(0, columns());
    for (size_t i = 0; i < row_cols_.size(); ++i) {
      CoinPackedVector row(static_cast<int>(row_cols_[i].size()), row_cols_[i].data(),
                           row_coefs_[i].data());
      matrix.appendRow(row);
    }
    solver.loadProblem(matrix, lower_.data(), upper_.data(), cost_.data(), row_lower_.data(),
                       row_upper_.data());
    for (int c = 0; c < columns(); ++c)
      if (integer_[static_cast<size_t>(c)]) solver.setInteger(c);
  }

 private:
  void AddRange(const std::vector<std::pair<int, double>>& terms, double lower, double upper,
                int on_switch) {
    std::map<int, double> merged;
    for (const auto& [col, coef] : terms) merged[col] += coef;
    if (on_switch >= 0) {
      double most = 0.0;  // the largest the terms reach within the bounds
      for (const auto& [col, coef] : merged)
        most +=
            coef * (coef > 0 ? upper_[static_cast<size_t>(col)] : lower_[static_cast<size_t>(col)]);
      const double big_m = std::max(0.0, most - upper) + 1.0;
      merged[on_switch] += big_m;
      upper += big_m;
    }
    std::vector<int> cols;
    std::vector<double> coefs;
    for (const auto& [col, coef] : merged)
      if (coef != 0.0) {
        cols.push_back(col);
        coefs.push_back(coef);
      }
    row_cols_.push_back(std::move(cols));
    row_coefs_.push_back(std::move(coefs));
    row_lower_.push_back(lower);
    row_upper_.push_back(upper);
  }

  std::vector<double> lower_, upper_, cost_;
  std::vector<bool> integer_;
  std::vector<std::vector<int>> row_cols_;
  std::vector<std::vector<double>> row_coefs_;
  std::vector<double> row_lower_, row_upper_;
};

// Where a robot can be at time dt after its start, whatever its controls
// within (3): braking at |umin| to a stop, or accelerating at umax to vmax.
double ReachLow(const RobotState& s0, double brake, double dt) {
  const double stop_t = s0.v / brake;
  return dt >= stop_t ? s0.x + s0.v * s0.v / (2 * brake) : s0.x + s0.v * dt - brake * dt * dt / 2;
}
double ReachHigh(const RobotState& s0, double umax, double vmax, double dt) {
  const double v0 = std::min(s0.v, vmax);
  const double full_t = (vmax - v0) / umax;
  return dt <= full_t ? s0.x + v0 * dt + umax * dt * dt / 2
                      : s0.x + v0 * full_t + umax * full_t * full_t / 2 + vmax * (dt - full_t);
}

struct BoundRobot {
  TrajectoryProblem problem;  // (12) against V_s alone
  int lane = 0;
  double exit_x = 0.0;  // w + L [m]
  std::optional<int> leader_in_set;
  double leader_length_m = 0.0;
  int x = 0, v = 0, u = 0;  // first columns
  int y = 0, s = 0;
  std::vector<int> e, f;  // per check instant (empty: no conflicting robot in V_p)
};

// Each robot's (12) against V_s, as JointProblemOf poses it, in the order of
// `pending`, with its leader when that leader is in V_p too.
std::vector<BoundRobot> BoundRobotsOf(const SequentialOptimizer& optimizer,
                                      const PlanningWorld& world, double t, double horizon_s,
                                      const std::vector<PendingRobot>& pending) {
  const Geometry& geometry = optimizer.geometry();
  std::vector<BoundRobot> robots;
  std::map<int, int> position;
  for (const PendingRobot& p : pending) {
    const RobotRecord& r = world.robots->at(p.params.id);
    BoundRobot b;
    b.problem = optimizer.CoordinatedProblem(world, r, t, p.state, horizon_s, nullptr, &b.exit_x);
    b.lane = r.params.lane;
    if (r.leader && position.count(*r.leader)) {
      const RobotRecord& leader = world.robots->at(*r.leader);
      b.leader_in_set = position.at(*r.leader);
      // The leader of the set replaces the problem's one leader; several, or
      // windows, are not planned jointly yet (docs/design.md §18.6).
      if (b.problem.leaders.size() > 1 ||
          (b.problem.leaders.size() == 1 && !b.problem.leaders[0].BindsThroughout()))
        throw std::logic_error("a robot with several leaders, or a windowed one, planned jointly");
      b.leader_length_m =
          leader.params.length_m + geometry.lane(leader.params.lane).rear_end_clearance_m;
    }
    position[p.params.id] = static_cast<int>(robots.size());
    robots.push_back(std::move(b));
  }
  return robots;
}

// The check instants of (4): the nodes after t_0 and every check_step_s.
std::vector<double> CheckInstants(const std::vector<double>& grid, double check_step_s) {
  const double t0 = grid.front();
  const double t_end = grid.back();
  std::vector<double> checks(grid.begin() + 1, grid.end());
  for (double c = t0 + check_step_s; c < t_end; c += check_step_s) checks.push_back(c);
  std::sort(checks.begin(), checks.end());
  checks.erase(std::unique(checks.begin(), checks.end(),
                           [](double a, double b) { return std::abs(a - b) < 1e-9; }),
               checks.end());
  return checks;
}

// Conflicting pairs of V_p, by position.
std::vector<std::pair<int, int>> ConflictingPairs(const Geometry& geometry,
                                                  const std::vector<BoundRobot>& robots) {
  std::vector<std::pair<int, int>> pairs;
  for (size_t i = 0; i < robots.size(); ++i)
    for (size_t j = i + 1; j < robots.size(); ++j)
      if (geometry.Conflict(robots[i].lane, robots[j].lane))
        pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
  return pairs;
}

using Terms = std::vector<std::pair<int, double>>;

// Poses the relaxation's columns and rows robot by robot. The order in which
// they are added is the model CBC gets, so it is kept fixed: every robot's
// state columns first, then per robot its rows and indicator columns, then the
// crossing-order columns of the pairs.
class RelaxationBuilder {
 public:
  RelaxationBuilder(const std::vector<double>& grid, const BoundSettings& settings)
      : grid_(grid),
        n_(static_cast<int>(grid.size()) - 1),
        t0_(grid.front()),
        t_end_(grid.back()),
        settings_(settings),
        slack_(settings.slack_m) {}

  Milp& milp() { return milp_; }

  // x, v, u within what (3) lets the robot reach; y its value, s scheduled.
  void AddColumns(BoundRobot& b) {
    const TrajectoryProblem& p = b.problem;
    const double brake = -p.robot.umin_mps2;
    const double vmax = p.robot.vmax_mps;
    b.x = milp_.columns();
    for (int k = 0; k <= n_; ++k) {
      const double dt = Node(k) - t0_;
      milp_.AddColumn(ReachLow(p.start, brake, dt) - slack_,
                      ReachHigh(p.start, p.robot.umax_mps2, vmax, dt) + slack_, false);
    }
    milp_.SetBounds(b.x, p.start.x, p.start.x);
    b.v = milp_.columns();
    for (int k = 0; k <= n_; ++k) milp_.AddColumn(0.0, vmax + 1e-9, false);  // (3)
    milp_.SetBounds(b.v, p.start.v, p.start.v);
    b.u = milp_.columns();
    for (int k = 0; k < n_; ++k)
      milp_.AddColumn(p.robot.umin_mps2, p.robot.umax_mps2, false);  // (3)
    // Its value y (rows below): y <= J, y <= J_max s.
    b.y = milp_.AddColumn(0.0, kInf, false, -1.0);
    b.s = milp_.AddColumn(0.0, 1.0, true);
    if (MinWaitBeyondHorizon(p)) milp_.SetBounds(b.s, 0.0, 0.0);
  }

  // Every row of one robot, and its indicators when it is in a conflicting pair.
  void AddRows(BoundRobot& b, const std::vector<BoundRobot>& robots,
               const std::vector<double>& checks, bool in_pair) {
    AddDynamics(b);
    AddValue(b);
    AddSchedule(b, robots);
    AddRearEnd(b, robots);
    if (in_pair) AddZoneIndicators(b, checks);
  }

  // (4): o = 1 puts i first; then e_j <= f_i while both are scheduled (and the converse).
  void AddCrossingOrder(const BoundRobot& a, const BoundRobot& b, size_t checks) {
    const int o = milp_.AddColumn(0.0, 1.0, true);
    for (size_t c = 0; c < checks; ++c) {
      milp_.AddRow({{b.e[c], 1.0}, {a.f[c], -1.0}, {o, 1.0}, {a.s, 1.0}, {b.s, 1.0}}, 3.0);
      milp_.AddRow({{a.e[c], 1.0}, {b.f[c], -1.0}, {o, -1.0}, {a.s, 1.0}, {b.s, 1.0}}, 2.0);
    }
  }

 private:
  double Node(int k) const { return grid_[static_cast<size_t>(k)]; }
  double Step(int k) const { return Node(k + 1) - Node(k); }
  static int X(const BoundRobot& b, int k) { return b.x + k; }
  static int V(const BoundRobot& b, int k) { return b.v + k; }
  static int U(const BoundRobot& b, int k) { return b.u + k; }

  // x_r(t) as terms: x_k + v_k s + u_k s^2/2 inside step k.
  void XAt(const BoundRobot& b, double time, double coef, Terms& terms) const {
    const PlanPoint pt = LocatePlanPoint(grid_, time);
    terms.emplace_back(X(b, pt.step), coef);
    if (!pt.at_node()) {
      terms.emplace_back(V(b, pt.step), coef * pt.offset_s);
      terms.emplace_back(U(b, pt.step), coef * pt.offset_s * pt.offset_s / 2);
    }
  }

  // Tangent points a of v^2 >= 2 a v - a^2.
  std::vector<double> Tangents(double vmax) const {
    std::vector<double> a;
    const int m = std::max(2, settings_.tangent_points);
    for (int i = 0; i < m; ++i) a.push_back(vmax * i / (m - 1));
    return a;
  }

  // Dynamics (2), exact.
  void AddDynamics(const BoundRobot& b) {
    for (int k = 0; k < n_; ++k) {
      const double h = Step(k);
      milp_.AddEquality({{X(b, k + 1), 1.0}, {X(b, k), -1.0}, {V(b, k), -h}, {U(b, k), -h * h / 2}},
                        0.0);
      milp_.AddEquality({{V(b, k + 1), 1.0}, {V(b, k), -1.0}, {U(b, k), -h}}, 0.0);
    }
  }

  // y <= J (the objective of trajectory_problem.hpp, linear in x, v, u) and
  // y <= J_max s, with J_max = (x_max(t_N) - x_0)(1 + w) >= J.
  void AddValue(const BoundRobot& b) {
    const TrajectoryProblem& p = b.problem;
    const double horizon = t_end_ - t0_;
    const double c = p.tie_break_weight / horizon;
    Terms terms{{b.y, 1.0}, {X(b, n_), -1.0}, {X(b, 0), 1.0 + c * horizon}};
    for (int k = 0; k < n_; ++k) {
      const double h = Step(k);
      terms.emplace_back(X(b, k), -c * h);
      terms.emplace_back(V(b, k), -c * h * h / 2);
      terms.emplace_back(U(b, k), -c * h * h * h / 6);
    }
    milp_.AddRow(terms, slack_);
    const double reach =
        ReachHigh(p.start, p.robot.umax_mps2, p.robot.vmax_mps, horizon) - p.start.x;
    milp_.AddRow({{b.y, 1.0}, {b.s, -(reach * (1 + p.tie_break_weight) + 1.0)}}, 0.0);
  }

  // Scheduled only behind a scheduled leader of V_p; then it leaves the
  // intersection within the horizon, and x(τ) <= 0 for τ from V_s's exits.
  void AddSchedule(const BoundRobot& b, const std::vector<BoundRobot>& robots) {
    if (b.leader_in_set)
      milp_.AddRow({{b.s, 1.0}, {robots[static_cast<size_t>(*b.leader_in_set)].s, -1.0}}, 0.0);
    milp_.AddRow({{X(b, n_), -1.0}}, -b.exit_x + slack_, b.s);
    if (const auto tau = MinWaitPoint(b.problem)) {
      Terms terms;
      XAt(b, Node(tau->step) + tau->offset_s, 1.0, terms);
      milp_.AddRow(terms, slack_, b.s);
    }
  }

  // (6) at the nodes, relaxed: tangents for v_i^2, the secant for -v_j^2;
  // against a leader in V_p, or against the limits of one in V_s.
  void AddRearEnd(const BoundRobot& b, const std::vector<BoundRobot>& robots) {
    const TrajectoryProblem& p = b.problem;
    const double brake = -p.robot.umin_mps2;
    const std::vector<double> tangents = Tangents(p.robot.vmax_mps);
    if (b.leader_in_set) {
      const BoundRobot& j = robots[static_cast<size_t>(*b.leader_in_set)];
      const double length = b.leader_length_m;
      const double vmax_j = j.problem.robot.vmax_mps;
      for (int k = 1; k <= n_; ++k) {
        milp_.AddRow({{X(b, k), 1.0}, {X(j, k), -1.0}}, -length + slack_, b.s);
        for (double a : tangents)
          milp_.AddRow({{X(b, k), 1.0},
                        {V(b, k), a / brake},
                        {X(j, k), -1.0},
                        {V(j, k), -vmax_j / (2 * brake)}},
                       -length + a * a / (2 * brake) + slack_, b.s);
      }
      milp_.AddRow({{V(b, n_), 1.0}, {V(j, n_), -1.0}}, slack_, b.s);
    } else if (!p.leaders.empty()) {
      for (const RearEndPoint& rp : RearEndPoints(p)) {
        if (!rp.point.at_node() || rp.point.step == 0) continue;
        const int k = rp.point.step;
        milp_.AddRow({{X(b, k), 1.0}}, rp.x_limit_m + slack_, b.s);
        for (double a : tangents)
          milp_.AddRow({{X(b, k), 1.0}, {V(b, k), a / brake}},
                       rp.stop_limit_m + a * a / (2 * brake) + slack_, b.s);
      }
      if (p.terminal_speed_max_mps)
        milp_.AddRow({{V(b, n_), 1.0}}, *p.terminal_speed_max_mps + slack_, b.s);
    }
  }

  // (4)'s indicators: e = 0 keeps x(c) <= 0, f = 1 makes x(c) >= w + L.
  void AddZoneIndicators(BoundRobot& b, const std::vector<double>& checks) {
    for (double c : checks) AddIndicatorsAt(b, c);
    milp_.AddRow({{b.s, 1.0}, {b.f.back(), -1.0}}, 0.0);  // scheduled: left by t_N
  }

  void AddIndicatorsAt(BoundRobot& b, double c) {
    const TrajectoryProblem& p = b.problem;
    const double brake = -p.robot.umin_mps2;
    const double lo = ReachLow(p.start, brake, c - t0_) - slack_;
    const double hi = ReachHigh(p.start, p.robot.umax_mps2, p.robot.vmax_mps, c - t0_) + slack_;
    Terms x_c;
    XAt(b, c, 1.0, x_c);
    const int e = milp_.AddColumn(lo > slack_ ? 1.0 : 0.0, hi > 0 ? 1.0 : 0.0, true);
    if (hi > 0 && lo <= slack_) {
      Terms terms = x_c;
      terms.emplace_back(e, -hi);
      milp_.AddRow(terms, slack_);
    }
    const int f = milp_.AddColumn(lo >= b.exit_x ? 1.0 : 0.0, hi >= b.exit_x ? 1.0 : 0.0, true);
    if (hi >= b.exit_x && lo < b.exit_x) {
      Terms terms;
      for (const auto& [col, coef] : x_c) terms.emplace_back(col, -coef);
      terms.emplace_back(f, b.exit_x - lo);
      milp_.AddRow(terms, -lo + slack_);
    }
    milp_.AddRow({{f, 1.0}, {e, -1.0}}, 0.0);  // left implies entered
    if (!b.e.empty()) {                        // both never go back
      milp_.AddRow({{b.e.back(), 1.0}, {e, -1.0}}, 0.0);
      milp_.AddRow({{b.f.back(), 1.0}, {f, -1.0}}, 0.0);
    }
    b.e.push_back(e);
    b.f.push_back(f);
  }

  Milp milp_;
  const std::vector<double>& grid_;
  int n_;
  double t0_, t_end_;
  const BoundSettings& settings_;
  double slack_;
};

// CBC's branch and cut as the bound uses it: the cut generators and
// heuristics live here for as long as the model that refers to them.
struct CbcSearch {
  CglProbing probing;
  CglGomory gomory;
  CglKnapsackCover knapsack;
  CglClique clique;
  CglMixedIntegerRounding2 mir;
  CglFlowCover flow;
  std::optional<CbcRounding> rounding;
  std::optional<CbcHeuristicFPump> pump;

  void Configure(CbcModel& model, double time_limit_s) {
    model.setLogLevel(0);
    model.messageHandler()->setLogLevel(0);
    probing.setUsingObjective(1);
    probing.setMaxPass(3);
    probing.setMaxProbe(100);
    probing.setMaxLook(50);
    probing.setRowCuts(3);
    gomory.setLimit(300);
    clique.setStarCliqueReport(false);
    clique.setRowCliqueReport(false);
    model.addCutGenerator(&probing, -1, "Probing");
    model.addCutGenerator(&gomory, -1, "Gomory");
    model.addCutGenerator(&knapsack, -1, "Knapsack");
    model.addCutGenerator(&clique, -1, "Clique");
    model.addCutGenerator(&mir, -1, "MixedIntegerRounding2");
    model.addCutGenerator(&flow, -1, "FlowCover");
    model.addHeuristic(&rounding.emplace(model));
    model.addHeuristic(&pump.emplace(model));
    model.setAllowableGap(1e-7);
    model.setAllowableFractionGap(0.0);
    model.setAllowablePercentageGap(0.0);
    model.setMaximumSeconds(time_limit_s);
  }
};

// Solves the relaxation with CBC and reads the bound off its search.
void SolveRelaxation(const Milp& milp, const BoundSettings& settings,
                     std::chrono::steady_clock::time_point start, CertifiedBound& out) {
  OsiClpSolverInterface solver;
  milp.Load(solver);
  solver.messageHandler()->setLogLevel(0);
  solver.setHintParam(OsiDoReducePrint, true, OsiHintTry);
  CbcModel model(solver);
  CbcSearch search;
  search.Configure(model, settings.time_limit_s);
  model.initialSolve();
  if (!model.solver()->isProvenOptimal()) {
    out.message = "the LP relaxation did not solve";
    return;
  }
  // The LP relaxation of the MILP relaxes (11) too: its optimum is a (weaker)
  // bound, kept for the case below.
  const double lp_bound = -model.solver()->getObjValue();
  model.branchAndBound();
  out.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out.nodes = model.getNodeCount();
  if (model.isProvenInfeasible()) {
    // It is not: scheduling nobody (s = 0, every robot braking) is feasible.
    // CBC 2.10 has declared it so on a Sim-1 instance (seed 3, t = 396 s, from
    // its own branching, without cuts too): its tolerances, not the model.
    // The LP relaxation's optimum still bounds (11).
    out.solved = true;
    out.proven_optimal = false;
    out.upper_bound = lp_bound + 1e-7 + 1e-9 * std::abs(lp_bound);
    out.message = "CBC declared the relaxation infeasible; the bound is its LP relaxation's";
    return;
  }
  out.solved = true;
  out.proven_optimal = model.isProvenOptimal();
  // The proven bound on the minimum of -Σ y, and the allowable gap on top.
  out.upper_bound = -model.getBestPossibleObjValue() + 1e-7;
  if (model.bestSolution()) out.incumbent = -model.getObjValue();
  if (out.proven_optimal) out.upper_bound = std::max(out.upper_bound, out.incumbent + 1e-7);
}

}  // namespace

CertifiedBound CertifiedUpperBound(const SequentialOptimizer& optimizer, const PlanningWorld& world,
                                   double t, double horizon_s,
                                   const std::vector<PendingRobot>& pending,
                                   const BoundSettings& settings) {
  CertifiedBound out;
  if (pending.empty()) {
    out.solved = out.proven_optimal = true;
    return out;
  }
  const auto start = std::chrono::steady_clock::now();
  std::vector<BoundRobot> robots = BoundRobotsOf(optimizer, world, t, horizon_s, pending);
  const std::vector<double> grid = robots.front().problem.node_times;
  for (const BoundRobot& b : robots)
    if (b.problem.node_times != grid) {
      out.message = "the robots' plan grids differ";
      return out;
    }
  const std::vector<double> checks = CheckInstants(grid, settings.check_step_s);
  const std::vector<std::pair<int, int>> pairs = ConflictingPairs(optimizer.geometry(), robots);
  std::vector<bool> in_pair(robots.size(), false);
  for (const auto& [i, j] : pairs)
    in_pair[static_cast<size_t>(i)] = in_pair[static_cast<size_t>(j)] = true;

  RelaxationBuilder builder(grid, settings);
  for (BoundRobot& b : robots) builder.AddColumns(b);
  for (size_t ri = 0; ri < robots.size(); ++ri)
    builder.AddRows(robots[ri], robots, checks, in_pair[ri]);
  for (const auto& [i, j] : pairs)
    builder.AddCrossingOrder(robots[static_cast<size_t>(i)], robots[static_cast<size_t>(j)],
                             checks.size());

  const Milp& milp = builder.milp();
  out.columns = milp.columns();
  out.rows = milp.rows();
  out.binaries = milp.binaries();
  SolveRelaxation(milp, settings, start, out);
  return out;
}

}  // namespace intman
