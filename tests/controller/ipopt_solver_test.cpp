// The trajectory solvers of problems (10) and (12) (docs/design.md §6). One suite,
// parameterized over solvers (Ipopt is the reference; every faster solver joins
// the instantiation at the bottom). Optima are checked against closed forms and
// against an independent condensed formulation solved inside this file.
#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "intman/trajectory_problem.hpp"
#include "intman/trajectory_solver.hpp"

namespace intman {
namespace {

constexpr double kFeasTol = 1e-9;

// ---------------------------------------------------------------------------
// An independent formulation of the same problem: decision variables u only;
// x(t), v(t) are explicit sums over the controls,
//   v(t) = v_0 + Σ_j u_j b_j(t),   b_j(t) = clamp(t - t_j, 0, h_j),
//   x(t) = x_0 + v_0 (t - t_0) + Σ_j u_j c_j(t),   c_j(t) = ∫_{t_0}^t b_j,
// dense rows, its own derivative code. Same constraints, same margin.
class CondensedTnlp : public Ipopt::TNLP {
 public:
  using Index = Ipopt::Index;
  using Number = Ipopt::Number;

  explicit CondensedTnlp(const TrajectoryProblem& p) : p_(p), n_(p.num_steps()) {
    const double margin = p.safety_margin_m;
    // Speed bounds (3) at the nodes k >= 1 (v is linear between them).
    for (int k = 1; k <= n_; ++k) rows_.push_back({Kind::kSpeed, T(k), 0.0, p.robot.vmax_mps});
    // (6) against each leader at the check instants of its window.
    for (const LeaderConstraint& leader : p.leaders) {
      const double a = Brake();
      for (double t : RearEndCheckTimes(p)) {
        if (t < leader.active_from_s - 1e-9 || t > leader.active_until_s + 1e-9) continue;
        const RobotState lead = leader.trajectory.At(t);
        const double len = leader.length_m;
        rows_.push_back({Kind::kPosition, t, -kInf, lead.x - len - margin});
        rows_.push_back(
            {Kind::kStopping, t, -kInf, lead.x + lead.v * lead.v / (2 * a) - len - margin});
      }
    }
    if (p.stop_before_intersection)
      for (int k = 1; k <= n_; ++k)
        rows_.push_back({Kind::kStopLine, T(k), -kInf, -2 * Brake() * margin});
    if (p.min_wait_time && *p.min_wait_time > T(0) && *p.min_wait_time <= T(n_))
      rows_.push_back({Kind::kPosition, *p.min_wait_time, -kInf, -margin});
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& style) override {
    n = n_;
    m = static_cast<Index>(rows_.size());
    nnz_jac_g = n * m;
    nnz_h_lag = n * (n + 1) / 2;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number* g_l, Number* g_u) override {
    for (int j = 0; j < n_; ++j) x_l[j] = p_.robot.umin_mps2, x_u[j] = p_.robot.umax_mps2;
    for (size_t r = 0; r < rows_.size(); ++r) g_l[r] = rows_[r].lower, g_u[r] = rows_[r].upper;
    return true;
  }
  bool get_starting_point(Index, bool, Number* u, bool, Number*, Number*, Index, bool,
                          Number*) override {
    std::fill(u, u + n_, 0.0);
    return true;
  }
  bool eval_f(Index, const Number* u, bool, Number& f) override {
    f = 0.0;
    const std::vector<double> g = ObjectiveGradient();
    for (int j = 0; j < n_; ++j) f += g[static_cast<size_t>(j)] * u[j];
    const double horizon = T(n_) - T(0);
    const double v0 = p_.start.v;
    f -= v0 * horizon + p_.tie_break_weight / horizon * v0 * horizon * horizon / 2;
    return true;
  }
  bool eval_grad_f(Index, const Number*, bool, Number* grad) override {
    const std::vector<double> g = ObjectiveGradient();
    std::copy(g.begin(), g.end(), grad);
    return true;
  }
  bool eval_g(Index, const Number* u, bool, Index, Number* g) override {
    for (size_t r = 0; r < rows_.size(); ++r) {
      const double x = X(u, rows_[r].t), v = V(u, rows_[r].t);
      switch (rows_[r].kind) {
        case Kind::kSpeed:
          g[r] = v;
          break;
        case Kind::kPosition:
          g[r] = x;
          break;
        case Kind::kStopping:
          g[r] = x + v * v / (2 * Brake());
          break;
        case Kind::kStopLine:
          g[r] = v * v + 2 * Brake() * x;
          break;
      }
    }
    return true;
  }
  bool eval_jac_g(Index, const Number* u, bool, Index, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    Index e = 0;
    for (size_t r = 0; r < rows_.size(); ++r) {
      const double t = rows_[r].t;
      const double v = values ? V(u, t) : 0.0;
      for (int j = 0; j < n_; ++j, ++e) {
        if (!values) {
          iRow[e] = static_cast<Index>(r);
          jCol[e] = j;
          continue;
        }
        const double b = B(j, t), c = C(j, t);
        switch (rows_[r].kind) {
          case Kind::kSpeed:
            values[e] = b;
            break;
          case Kind::kPosition:
            values[e] = c;
            break;
          case Kind::kStopping:
            values[e] = c + v * b / Brake();
            break;
          case Kind::kStopLine:
            values[e] = 2 * v * b + 2 * Brake() * c;
            break;
        }
      }
    }
    return true;
  }
  bool eval_h(Index, const Number*, bool, Number, Index, const Number* lambda, bool, Index,
              Index* iRow, Index* jCol, Number* values) override {
    Index e = 0;
    if (!values) {
      for (int i = 0; i < n_; ++i)
        for (int j = 0; j <= i; ++j, ++e) iRow[e] = i, jCol[e] = j;
      return true;
    }
    std::fill(values, values + n_ * (n_ + 1) / 2, 0.0);
    for (size_t r = 0; r < rows_.size(); ++r) {
      double w = 0.0;  // curvature of the row: w b b^T
      if (rows_[r].kind == Kind::kStopping) w = lambda[r] / Brake();
      if (rows_[r].kind == Kind::kStopLine) w = 2 * lambda[r];
      if (w == 0.0) continue;
      e = 0;
      for (int i = 0; i < n_; ++i)
        for (int j = 0; j <= i; ++j, ++e) values[e] += w * B(i, rows_[r].t) * B(j, rows_[r].t);
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Index, const Number* u, const Number*, const Number*,
                         Index, const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    controls_.assign(u, u + n_);
  }
  const std::vector<double>& controls() const { return controls_; }

 private:
  enum class Kind { kSpeed, kPosition, kStopping, kStopLine };
  struct Row {
    Kind kind;
    double t, lower, upper;
  };
  static constexpr double kInf = 2e19;
  double T(int k) const { return p_.node_times[static_cast<size_t>(k)]; }
  double H(int j) const { return T(j + 1) - T(j); }
  double Brake() const { return -p_.robot.umin_mps2; }
  double B(int j, double t) const { return std::clamp(t - T(j), 0.0, H(j)); }
  double C(int j, double t) const {
    if (t <= T(j)) return 0.0;
    if (t <= T(j + 1)) return (t - T(j)) * (t - T(j)) / 2;
    return H(j) * H(j) / 2 + H(j) * (t - T(j + 1));
  }
  double V(const Number* u, double t) const {
    double v = p_.start.v;
    for (int j = 0; j < n_; ++j) v += u[j] * B(j, t);
    return v;
  }
  double X(const Number* u, double t) const {
    double x = p_.start.x + p_.start.v * (t - T(0));
    for (int j = 0; j < n_; ++j) x += u[j] * C(j, t);
    return x;
  }
  // -J = -(x_N - x_0) - w/T ∫(x - x_0) is affine in u; its gradient:
  // ∫_{t_0}^{t_N} c_j = h^3/6 + h^2 R/2 + h R^2/2 with R = t_N - t_{j+1}.
  std::vector<double> ObjectiveGradient() const {
    const double horizon = T(n_) - T(0);
    std::vector<double> g(static_cast<size_t>(n_));
    for (int j = 0; j < n_; ++j) {
      const double h = H(j), rest = T(n_) - T(j + 1);
      const double area = h * h * h / 6 + h * h * rest / 2 + h * rest * rest / 2;
      g[static_cast<size_t>(j)] = -(C(j, T(n_)) + p_.tie_break_weight / horizon * area);
    }
    return g;
  }

  const TrajectoryProblem& p_;
  int n_;
  std::vector<Row> rows_;
  std::vector<double> controls_;
};

struct ReferenceSolution {
  bool ok = false;
  double objective = 0.0;
  Trajectory trajectory;
};

ReferenceSolution SolveCondensed(const TrajectoryProblem& problem) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", 1e-11);
  app->Options()->SetNumericValue("constr_viol_tol", 1e-11);
  app->Options()->SetNumericValue("bound_relax_factor", 0.0);
  app->Options()->SetStringValue("honor_original_bounds", "yes");
  app->Options()->SetIntegerValue("max_iter", 3000);
  ReferenceSolution out;
  if (app->Initialize() != Ipopt::Solve_Succeeded) return out;
  Ipopt::SmartPtr<CondensedTnlp> nlp = new CondensedTnlp(problem);
  const auto status = app->OptimizeTNLP(GetRawPtr(nlp));
  if (status != Ipopt::Solve_Succeeded && status != Ipopt::Solved_To_Acceptable_Level) return out;
  std::vector<double> u = nlp->controls();
  for (double& uk : u) uk = std::clamp(uk, problem.robot.umin_mps2, problem.robot.umax_mps2);
  out.trajectory = Trajectory::FromControls(problem.node_times, problem.start, u);
  out.objective = PlanObjective(problem, out.trajectory);
  out.ok = EvaluateConstraints(problem, out.trajectory).max() <= kFeasTol;
  return out;
}

// The closed-form optimum on a free lane: accelerate at umax until vmax, then
// cruise; on the grid the step that reaches vmax has a fractional control.
Trajectory FreeLaneOptimum(const TrajectoryProblem& p) {
  std::vector<double> u;
  double v = p.start.v;
  for (int k = 0; k < p.num_steps(); ++k) {
    const double h =
        p.node_times[static_cast<size_t>(k) + 1] - p.node_times[static_cast<size_t>(k)];
    const double uk = std::min(p.robot.umax_mps2, (p.robot.vmax_mps - v) / h);
    u.push_back(uk);
    v += h * uk;
  }
  return Trajectory::FromControls(p.node_times, p.start, u);
}

// Maximum braking on the grid, u = max(umin, -v/h): the natural safe fallback.
Trajectory BrakingPlan(const TrajectoryProblem& p) {
  std::vector<double> u;
  double v = p.start.v;
  for (int k = 0; k < p.num_steps(); ++k) {
    const double h =
        p.node_times[static_cast<size_t>(k) + 1] - p.node_times[static_cast<size_t>(k)];
    const double uk = std::min(0.0, std::max(p.robot.umin_mps2, -v / h));
    u.push_back(uk);
    v = std::max(0.0, v + h * uk);
  }
  return Trajectory::FromControls(p.node_times, p.start, u);
}

// A leader: starts at t_start with `state`, applies `controls` on steps of h.
Trajectory LeaderPlan(double t_start, double h, RobotState state, std::vector<double> controls) {
  std::vector<double> t{t_start};
  for (size_t k = 0; k < controls.size(); ++k)
    t.push_back(t_start + h * static_cast<double>(k + 1));
  return Trajectory::FromControls(t, state, std::move(controls));
}

bool SameObjective(double a, double b) {
  return std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(b));
}

// ---------------------------------------------------------------------------
struct SolverCase {
  std::string name;
  std::function<std::unique_ptr<TrajectorySolver>()> make;
  friend void PrintTo(const SolverCase& c, std::ostream* os) { *os << c.name; }
};

class TrajectorySolverTest : public ::testing::TestWithParam<SolverCase> {
 protected:
  void SetUp() override { solver_ = GetParam().make(); }
  // Solves, checks feasibility independently, and compares with the condensed form.
  SolveResult SolveAndCheck(const TrajectoryProblem& p, bool compare = true) {
    const SolveResult r = solver_->Solve(p);
    EXPECT_TRUE(r.ok()) << r.Report();
    if (!r.ok()) return r;
    const ConstraintViolation viol = EvaluateConstraints(p, r.trajectory);
    EXPECT_LE(viol.max(), kFeasTol) << viol.Describe();
    EXPECT_NEAR(r.objective, PlanObjective(p, r.trajectory), 1e-12);
    if (compare) {
      const ReferenceSolution ref = SolveCondensed(p);
      EXPECT_TRUE(ref.ok);
      if (ref.ok) {
        EXPECT_PRED2(SameObjective, r.objective, ref.objective);
      }
    }
    return r;
  }
  std::unique_ptr<TrajectorySolver> solver_;
};

TrajectoryProblem FreeLane(double t0, double t_end, double h, RobotState start) {
  TrajectoryProblem p;
  p.kind = ProblemKind::kCoordinated;
  p.start = start;
  p.node_times = PlanNodeTimes(t0, t_end, h);
  return p;
}

TEST(SolveStatusTest, ToStringAndReport) {
  EXPECT_EQ(to_string(SolveStatus::kOptimal), "optimal");
  EXPECT_EQ(to_string(SolveStatus::kInfeasible), "infeasible");
  EXPECT_EQ(to_string(SolveStatus::kFailed), "failed");
  SolveResult r;
  r.status = SolveStatus::kInfeasible;
  r.message = "Ipopt: Infeasible_Problem_Detected";
  r.iterations = 12;
  const std::string line = r.Report();
  EXPECT_EQ(line.find('\n'), std::string::npos);
  EXPECT_NE(line.find("infeasible"), std::string::npos);
  EXPECT_NE(line.find("Infeasible_Problem_Detected"), std::string::npos);
}

// (a) A robot alone on a free lane reaches the closed-form optimum.
TEST_P(TrajectorySolverTest, FreeLaneReachesTheClosedFormOptimum) {
  const struct {
    double t0, t_end, h, v0;
  } cases[] = {{0.0, 10.0, 1.0, 0.3},   // vmax reached inside step 0 (fractional u)
               {0.0, 3.0, 0.1, 0.0},    // 0.1 s grid, vmax reached at 0.75 s
               {0.37, 8.0, 1.0, 0.2},   // off-grid start: first step 0.63 s
               {2.234, 5.0, 0.1, 1.1},  // off-grid start on the 0.1 s grid
               {0.0, 6.0, 1.0, 1.5}};   // already at vmax
  for (const auto& c : cases) {
    SCOPED_TRACE(testing::Message() << "t0 " << c.t0 << " h " << c.h << " v0 " << c.v0);
    const TrajectoryProblem p = FreeLane(c.t0, c.t_end, c.h, {-7.0, c.v0});
    const SolveResult r = SolveAndCheck(p, p.num_steps() <= 12);
    if (!r.ok()) continue;
    const Trajectory best = FreeLaneOptimum(p);
    ASSERT_EQ(r.trajectory.num_steps(), best.num_steps());
    for (size_t k = 0; k < best.x().size(); ++k) {
      EXPECT_NEAR(r.trajectory.x()[k], best.x()[k], 1e-6) << k;
      EXPECT_NEAR(r.trajectory.v()[k], best.v()[k], 1e-6) << k;
    }
    EXPECT_NEAR(r.objective, PlanObjective(p, best), 1e-6);
  }
}

// (b) Behind a leader braking to a stop ahead: (6) binds; the optimum matches the
// condensed formulation.
TEST_P(TrajectorySolverTest, LeaderBrakingToAStop) {
  for (double h : {1.0, 0.5}) {
    for (double interval : {0.0, 0.25}) {
      SCOPED_TRACE(testing::Message() << "h " << h << " check interval " << interval);
      TrajectoryProblem p = FreeLane(0.0, 5.0, h, {-6.5, 1.2});
      // Leader 2.5 m ahead at 1.5 m/s brakes at 1 m/s^2 to rest at t = 1.5 s.
      p.leaders = {
          LeaderConstraint{LeaderPlan(-0.5, 0.5, {-4.75, 1.5}, {0.0, -1.0, -1.0, -1.0}), 0.75}};
      p.rear_end_check_interval_s = interval;
      const SolveResult r = SolveAndCheck(p);
      if (!r.ok()) continue;
      // The leader rests at x = -2.875 from t = 1.5 s on: the follower ends at rest
      // right behind it, where (6) is active.
      const RobotState lead_end = p.leaders[0].trajectory.At(5.0);
      EXPECT_NEAR(lead_end.v, 0.0, 1e-12);
      EXPECT_NEAR(r.trajectory.x().back(), lead_end.x - 0.75, 1e-5);
    }
  }
}

// (b) A minimum wait τ strictly inside a step: x(τ) <= 0 is exact at τ, not at
// the next node, and binds.
TEST_P(TrajectorySolverTest, MinimumWaitInsideAStep) {
  for (double h : {1.0, 0.5}) {
    SCOPED_TRACE(testing::Message() << "h " << h);
    TrajectoryProblem p = FreeLane(0.3, 6.0, h, {-3.0, 1.0});
    p.min_wait_time = 3.7;  // inside a step for both grids
    const SolveResult r = SolveAndCheck(p);
    if (!r.ok()) continue;
    EXPECT_NEAR(r.trajectory.At(3.7).x, -p.safety_margin_m, 1e-8);
    // It does cross right after τ (the objective pushes it on).
    EXPECT_GT(r.trajectory.x().back(), 0.5);
  }
}

TEST_P(TrajectorySolverTest, LeaderAndMinimumWaitTogether) {
  TrajectoryProblem p = FreeLane(0.6, 8.0, 1.0, {-6.0, 0.8});
  p.leaders = {
      LeaderConstraint{LeaderPlan(0.0, 1.0, {-3.5, 1.0}, {-0.5, -0.5, 0.0, 0.5, 0.5}), 0.75}};
  p.min_wait_time = 4.45;
  p.rear_end_check_interval_s = 0.1;
  SolveAndCheck(p);
}

// (c) Provisional problem (10): the plan stops before x = 0 with (9) at every node
// and gets as close as (9) allows.
TEST_P(TrajectorySolverTest, ProvisionalStopsBeforeTheIntersection) {
  for (double h : {1.0, 0.5}) {
    SCOPED_TRACE(testing::Message() << "h " << h);
    TrajectoryProblem p = FreeLane(0.0, 8.0, h, {-5.0, 1.0});
    p.kind = ProblemKind::kProvisional;
    p.stop_before_intersection = true;
    const SolveResult r = SolveAndCheck(p);
    if (!r.ok()) continue;
    EXPECT_EQ(EvaluateConstraints(p, r.trajectory).stop_line, 0.0);
    for (size_t k = 1; k < r.trajectory.x().size(); ++k) {
      const double x = r.trajectory.x()[k], v = r.trajectory.v()[k];
      EXPECT_LE(v * v, -2 * p.robot.umin_mps2 * -x + 1e-9) << k;  // (9)
      EXPECT_LE(x, 0.0) << k;
    }
    // Long enough a horizon: it ends at rest right at the tightened stop line.
    EXPECT_NEAR(r.trajectory.x().back(), -p.safety_margin_m, 1e-6);
    EXPECT_NEAR(r.trajectory.v().back(), 0.0, 1e-6);
  }
  // Behind a leader, with a short horizon (progress, not the stop line, binds).
  TrajectoryProblem p = FreeLane(0.5, 4.0, 0.5, {-6.0, 0.4});
  p.kind = ProblemKind::kProvisional;
  p.stop_before_intersection = true;
  p.leaders = {LeaderConstraint{LeaderPlan(0.0, 0.5, {-3.0, 1.0}, {-1.0, -1.0}), 0.75}};
  SolveAndCheck(p);
}

// (d) τ beyond the horizon: the robot cannot cross; reported without solving.
TEST_P(TrajectorySolverTest, MinimumWaitBeyondTheHorizonIsInfeasible) {
  TrajectoryProblem p = FreeLane(0.0, 5.0, 1.0, {-6.0, 1.0});
  p.min_wait_time = 5.5;
  const SolveResult r = solver_->Solve(p);
  EXPECT_EQ(r.status, SolveStatus::kInfeasible);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.message.find("beyond the plan horizon"), std::string::npos);
  EXPECT_TRUE(r.trajectory.empty());
}

// An infeasible problem found by the solver itself is never returned as a plan.
TEST_P(TrajectorySolverTest, UnstoppableBeforeMinimumWaitIsNotOptimal) {
  // 0.1 m before the line at 1.5 m/s: it cannot stay behind it until τ = 2 s.
  TrajectoryProblem p = FreeLane(0.0, 4.0, 1.0, {-0.1, 1.5});
  p.min_wait_time = 2.0;
  const SolveResult r = solver_->Solve(p);
  EXPECT_FALSE(r.ok()) << r.Report();
  EXPECT_NE(r.status, SolveStatus::kOptimal);
  EXPECT_FALSE(r.message.empty());
  EXPECT_TRUE(r.trajectory.empty());
}

// (e) An invalid problem: kFailed with the reason, never an exception.
TEST_P(TrajectorySolverTest, InvalidProblemFailsWithAMessage) {
  TrajectoryProblem p = FreeLane(0.0, 5.0, 1.0, {-6.0, 1.0});
  p.robot.umin_mps2 = 1.0;
  SolveResult r;
  EXPECT_NO_THROW(r = solver_->Solve(p));
  EXPECT_EQ(r.status, SolveStatus::kFailed);
  EXPECT_NE(r.message.find("invalid problem"), std::string::npos);
  EXPECT_NE(r.message.find("umin"), std::string::npos);
  p = FreeLane(0.0, 5.0, 1.0, {-6.0, 1.0});
  p.node_times = {0.0};
  EXPECT_NO_THROW(r = solver_->Solve(p));
  EXPECT_EQ(r.status, SolveStatus::kFailed);
  EXPECT_NE(r.message.find("two plan nodes"), std::string::npos);
}

// (f) Random small instances: every returned plan meets every constraint to 1e-9
// and matches the condensed formulation; a problem that the braking plan shows
// feasible is always solved.
// Random problems (10) and (12) on random grids, each with a leader or none
// (or, with `several_leaders`, up to three, each bound in a random window of
// the horizon: a leader that shares only the approach binds until it has left
// its zone, one that shares only the exit from then on); the solver's plans
// meet every constraint and have the condensed formulation's objective.
void ExpectRandomInstancesSolved(const TrajectorySolver& solver, unsigned seed,
                                 bool several_leaders);

TEST_P(TrajectorySolverTest, RandomInstances) {
  ExpectRandomInstancesSolved(*solver_, 20240611, false);
}

TEST_P(TrajectorySolverTest, RandomInstancesWithSeveralLeadersEachInItsWindow) {
  ExpectRandomInstancesSolved(*solver_, 20261225, true);
}

void ExpectRandomInstancesSolved(const TrajectorySolver& solver, unsigned seed,
                                 bool several_leaders) {
  std::mt19937 rng(seed);
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<>(lo, hi)(rng);
  };
  const double steps[] = {1.0, 0.5, 0.2};
  int solved = 0, compared = 0, windows_matter = 0;
  const int trials = 50;
  for (int trial = 0; trial < trials; ++trial) {
    SCOPED_TRACE(testing::Message() << "trial " << trial);
    const double h = steps[rng() % 3];
    const int n = 3 + static_cast<int>(rng() % 8);
    const double t0 =
        h * (static_cast<double>(rng() % 20) + (rng() % 2 ? uniform(0.05, 0.95) : 0.0));
    const double t_end = h * (std::floor(t0 / h + 1e-9) + n);
    TrajectoryProblem p;
    p.robot.vmax_mps = rng() % 2 ? 1.5 : 1.0;
    p.node_times = PlanNodeTimes(t0, t_end, h);
    const double a = -p.robot.umin_mps2;
    const double v0 = uniform(0.0, p.robot.vmax_mps);
    // Every start satisfies (9) (docs/design.md §3.2 admission, Theorem 1).
    const double x0 = -v0 * v0 / (2 * a) - uniform(0.0, 6.0);
    p.start = {x0, v0};
    if (rng() % 2) {
      p.kind = ProblemKind::kProvisional;
      p.stop_before_intersection = true;
    } else {
      p.kind = ProblemKind::kCoordinated;
      if (rng() % 4 != 0) p.min_wait_time = uniform(t0, t_end);
    }
    const double intervals[] = {0.0, h / 2, 0.1};
    p.rear_end_check_interval_s = intervals[rng() % 3];
    const int leaders = several_leaders ? 1 + static_cast<int>(rng() % 3) : rng() % 4 != 0;
    for (int l = 0; l < leaders; ++l) {
      // A leader on its own grid, starting before t0, random admissible controls.
      const double hl = steps[rng() % 3];
      const double tl = t0 - uniform(0.0, 1.0);
      const int nl = static_cast<int>((t_end - tl) / hl) + 2;
      std::vector<double> ul;
      double vl = uniform(0.0, 1.5);
      const double vl0 = vl;
      for (int k = 0; k < nl; ++k) {
        const double lo = std::max(-2.0, -vl / hl), hi = std::min(2.0, (1.5 - vl) / hl);
        ul.push_back(uniform(lo, hi));
        vl = std::clamp(vl + hl * ul.back(), 0.0, 1.5);
      }
      const Trajectory shape = LeaderPlan(tl, hl, {0.0, vl0}, ul);
      // Place it so that (6) holds at t0 with some slack.
      const RobotState at0 = shape.At(t0);
      const double need = std::max(0.0, (v0 * v0 - at0.v * at0.v) / (2 * a));
      const double xl_t0 = x0 + 0.75 + need + uniform(0.0, 3.0);
      LeaderConstraint leader{LeaderPlan(tl, hl, {xl_t0 - at0.x, vl0}, ul), 0.75};
      if (several_leaders && rng() % 3 != 0) {
        if (rng() % 2)
          leader.active_until_s = uniform(t0, t_end);
        else
          leader.active_from_s = uniform(t0, t_end);
      }
      p.leaders.push_back(std::move(leader));
    }
    ASSERT_NO_THROW(p.Validate());
    const SolveResult r = solver.Solve(p);
    const ReferenceSolution ref = SolveCondensed(p);
    const bool braking_feasible = EvaluateConstraints(p, BrakingPlan(p)).max() == 0.0;
    if (braking_feasible) {
      EXPECT_TRUE(r.ok()) << r.Report();
    }
    if (!r.ok()) {
      ::testing::Test::RecordProperty("unsolved_" + std::to_string(trial), r.Report());
      EXPECT_FALSE(ref.ok) << "the condensed formulation found a plan: " << r.Report();
      EXPECT_TRUE(r.trajectory.empty());
      continue;
    }
    ++solved;
    const ConstraintViolation viol = EvaluateConstraints(p, r.trajectory);
    EXPECT_LE(viol.max(), kFeasTol) << viol.Describe();
    if (ref.ok) {
      ++compared;
      EXPECT_PRED2(SameObjective, r.objective, ref.objective);
    }
    // The windows matter: with every leader bound throughout, the optimum is
    // lower (or the problem infeasible) on some instances.
    TrajectoryProblem unbounded = p;
    for (LeaderConstraint& l : unbounded.leaders)
      l.active_from_s = -std::numeric_limits<double>::infinity(),
      l.active_until_s = std::numeric_limits<double>::infinity();
    const SolveResult u = solver.Solve(unbounded);
    if (!u.ok() || u.objective < r.objective - 1e-6) ++windows_matter;
  }
  if (several_leaders) EXPECT_GE(windows_matter, 10);
  ::testing::Test::RecordProperty("windows_matter", windows_matter);
  ::testing::Test::RecordProperty("solved", solved);
  ::testing::Test::RecordProperty("compared", compared);
  EXPECT_GE(solved, trials * 3 / 5);
  EXPECT_GE(compared, solved * 9 / 10);
}

INSTANTIATE_TEST_SUITE_P(
    Solvers, TrajectorySolverTest,
    ::testing::Values(SolverCase{"ipopt", [] { return MakeIpoptSolver(); }},
                      SolverCase{"ipm", [] { return MakeInteriorPointSolver(); }}),
    [](const ::testing::TestParamInfo<SolverCase>& param_info) { return param_info.param.name; });

}  // namespace
}  // namespace intman
