// The joint NLP of combined optimization (combined_optimization.hpp) as an
// Ipopt TNLP with exact sparse first and second derivatives.
//
// Variables: per robot r (its position in the set), x_{r,0..N}, v_{r,0..N},
// u_{r,0..N-1}; then one exit time T_j per robot that another waits for.
// Every row is a sum of three kinds of term:
//   linear      c z_col;
//   speed²      c v_r(P)^2 with v_r(P) = v_k + u_k s at the plan point P = (k, s);
//   x at a time c x_r(T) = c (x_k + v_k s + u_k s^2/2), s = T - t_k, k the step
//               holding the variable T. Its Jacobian is declared over all steps
//               of r (Ipopt needs one sparsity pattern); only step k is nonzero.
#include "intman/combined_optimization.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <stdexcept>

#include "intman/constraints.hpp"

namespace intman {
namespace {

using Ipopt::Index;
using Ipopt::Number;

constexpr double kFree = 2e19;  // beyond Ipopt's nlp_upper_bound_inf (1e19)

class JointTnlp final : public Ipopt::TNLP {
 public:
  explicit JointTnlp(const std::vector<JointRobot>& robots) : robots_(robots) {
    const auto& grid = robots.front().problem.node_times;
    n_ = static_cast<int>(grid.size()) - 1;
    t_ = grid;
    const int m = static_cast<int>(robots.size());
    for (int r = 0; r < m; ++r) {
      const JointRobot& jr = robots[static_cast<size_t>(r)];
      if (jr.problem.node_times != grid)
        throw std::invalid_argument("joint problem: the robots' plan grids differ");
      if (jr.leader_in_set && (*jr.leader_in_set < 0 || *jr.leader_in_set >= r))
        throw std::invalid_argument("joint problem: a leader must come before its follower");
      for (int j : jr.waits_for)
        if (j < 0 || j >= r)
          throw std::invalid_argument("joint problem: a robot waits only for earlier ones");
    }
    // Exit-time variables, in the order of first need.
    for (int r = 0; r < m; ++r)
      for (int j : robots[static_cast<size_t>(r)].waits_for)
        if (!t_var_.count(j)) t_var_[j] = m * (3 * n_ + 2) + static_cast<int>(t_var_.size());
    n_vars_ = m * (3 * n_ + 2) + static_cast<int>(t_var_.size());
    BuildRows();
    BuildObjective();
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = n_vars_;
    m = static_cast<Index>(rows_.size());
    nnz_jac_g = nnz_jac_;
    nnz_h_lag = static_cast<Index>(hess_.size());
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number* g_l, Number* g_u) override {
    for (size_t r = 0; r < robots_.size(); ++r) {
      const int ri = static_cast<int>(r);
      const TrajectoryProblem& p = robots_[r].problem;
      for (int k = 0; k <= n_; ++k) {
        x_l[X(ri, k)] = -kFree;
        x_u[X(ri, k)] = kFree;
        x_l[V(ri, k)] = 0.0;  // (3)
        x_u[V(ri, k)] = p.robot.vmax_mps;
      }
      if (!robots_[r].leader_in_set && p.terminal_speed_max_mps)
        x_u[V(ri, n_)] =
            std::clamp(*p.terminal_speed_max_mps - p.safety_margin_m, 0.0, p.robot.vmax_mps);
      for (int k = 0; k < n_; ++k) {
        x_l[U(ri, k)] = p.robot.umin_mps2;  // (3)
        x_u[U(ri, k)] = p.robot.umax_mps2;
      }
      x_l[X(ri, 0)] = x_u[X(ri, 0)] = p.start.x;
      x_l[V(ri, 0)] = x_u[V(ri, 0)] = p.start.v;
    }
    for (const auto& [j, col] : t_var_) {
      x_l[col] = t_.front();
      x_u[col] = t_.back();
    }
    for (size_t i = 0; i < rows_.size(); ++i) {
      g_l[i] = rows_[i].lower;
      g_u[i] = rows_[i].upper;
    }
    return true;
  }

  bool get_starting_point(Index, bool init_x, Number* z, bool init_z, Number*, Number*, Index,
                          bool init_lambda, Number*) override {
    if (!init_x || init_z || init_lambda) return false;
    for (size_t r = 0; r < robots_.size(); ++r) {
      const int ri = static_cast<int>(r);
      const std::vector<RobotState> s = robots_[r].start.SampleAt(t_);
      for (int k = 0; k <= n_; ++k) {
        z[X(ri, k)] = s[static_cast<size_t>(k)].x;
        z[V(ri, k)] = s[static_cast<size_t>(k)].v;
      }
      for (int k = 0; k < n_; ++k) z[U(ri, k)] = robots_[r].start.AccelAt(t_[k]);
    }
    for (const auto& [j, col] : t_var_) {
      const JointRobot& jr = robots_[static_cast<size_t>(j)];
      z[col] = jr.start.FirstTimeAtOrBeyond(jr.exit_x_m).value_or(t_.back());
      z[col] = std::clamp(z[col], t_.front(), t_.back());
    }
    return true;
  }

  bool eval_f(Index n, const Number* z, bool, Number& f) override {
    f = 0.0;
    for (Index i = 0; i < n; ++i) f += grad_[static_cast<size_t>(i)] * z[i];
    return true;
  }
  bool eval_grad_f(Index n, const Number*, bool, Number* g) override {
    std::copy(grad_.begin(), grad_.begin() + n, g);
    return true;
  }

  bool eval_g(Index, const Number* z, bool, Index, Number* g) override {
    for (size_t i = 0; i < rows_.size(); ++i) g[i] = RowValue(rows_[i], z, nullptr);
    return true;
  }

  bool eval_jac_g(Index, const Number* z, bool, Index, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    size_t at = 0;
    for (size_t i = 0; i < rows_.size(); ++i) {
      const Row& row = rows_[i];
      if (values == nullptr) {
        for (int col : row.cols) {
          iRow[at] = static_cast<Index>(i);
          jCol[at] = col;
          ++at;
        }
      } else {
        RowValue(row, z, values + at);
        at += row.cols.size();
      }
    }
    return true;
  }

  bool eval_h(Index, const Number* z, bool, Number, Index, const Number* lambda, bool, Index,
              Index* iRow, Index* jCol, Number* values) override {
    if (values == nullptr) {
      for (const auto& [rc, slot] : hess_) {
        iRow[slot] = rc.first;
        jCol[slot] = rc.second;
      }
      return true;
    }
    std::fill(values, values + hess_.size(), 0.0);
    for (size_t i = 0; i < rows_.size(); ++i) {
      const double l = lambda[i];
      if (l == 0.0) continue;
      for (const SpeedSquare& q : rows_[i].squares) {
        values[q.h_vv] += l * 2 * q.coef;
        if (q.u >= 0) {
          values[q.h_uv] += l * 2 * q.coef * q.s;
          values[q.h_uu] += l * 2 * q.coef * q.s * q.s;
        }
      }
      for (const XAtTime& a : rows_[i].at_times) {
        const auto [k, s] = StepAt(z[a.t_col]);
        values[a.h_tt] += l * a.coef * z[U(a.robot, k)];
        values[a.h_tv[static_cast<size_t>(k)]] += l * a.coef;
        values[a.h_tu[static_cast<size_t>(k)]] += l * a.coef * s;
      }
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index, const Number* z, const Number*, const Number*,
                         Index, const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    controls_.assign(robots_.size(), {});
    for (size_t r = 0; r < robots_.size(); ++r) {
      const TrajectoryProblem& p = robots_[r].problem;
      for (int k = 0; k < n_; ++k)
        controls_[r].push_back(
            std::clamp(z[U(static_cast<int>(r), k)], p.robot.umin_mps2, p.robot.umax_mps2));
    }
    finalized_ = true;
  }

  bool finalized() const { return finalized_; }
  const std::vector<std::vector<double>>& controls() const { return controls_; }

 private:
  struct Linear {
    int col;
    int slot;
    double coef;
  };
  struct SpeedSquare {  // coef (v_k + u_k s)^2
    int v, u;           // columns (u < 0 at a node)
    int slot_v, slot_u;
    double s, coef;
    int h_vv = 0, h_uv = 0, h_uu = 0;
  };
  struct XAtTime {  // coef x_robot(T)
    int robot, t_col;
    std::vector<int> slot_x, slot_v, slot_u;  // slots of x_{r,k}, v_{r,k}, u_{r,k} per step
    int slot_t;                               // and of T
    double coef;
    int h_tt = 0;
    std::vector<int> h_tv, h_tu;  // per step
  };
  struct Row {
    double lower = -kFree, upper = kFree;
    std::vector<int> cols;  // the row's Jacobian columns, each once
    std::vector<Linear> linear;
    std::vector<SpeedSquare> squares;
    std::vector<XAtTime> at_times;
  };

  int X(int r, int k) const { return r * (3 * n_ + 2) + k; }
  int V(int r, int k) const { return r * (3 * n_ + 2) + n_ + 1 + k; }
  int U(int r, int k) const { return r * (3 * n_ + 2) + 2 * n_ + 2 + k; }
  double H(int k) const { return t_[static_cast<size_t>(k) + 1] - t_[static_cast<size_t>(k)]; }

  // The step holding time T (its last step at t_N) and the offset in it.
  std::pair<int, double> StepAt(double T) const {
    const auto it = std::upper_bound(t_.begin(), t_.end(), T);
    int k = static_cast<int>(it - t_.begin()) - 1;
    k = std::clamp(k, 0, n_ - 1);
    return {k, T - t_[static_cast<size_t>(k)]};
  }

  // Row builders. Slot() gives a column's place in the row, adding it once.
  static int Slot(Row& row, int col) {
    for (size_t i = 0; i < row.cols.size(); ++i)
      if (row.cols[i] == col) return static_cast<int>(i);
    row.cols.push_back(col);
    return static_cast<int>(row.cols.size()) - 1;
  }
  void AddLinear(Row& row, int col, double coef) {
    row.linear.push_back({col, Slot(row, col), coef});
  }
  // c x_r(P) and c v_r(P)^2 at a plan point.
  void AddX(Row& row, int r, const PlanPoint& p, double c) {
    AddLinear(row, X(r, p.step), c);
    if (!p.at_node()) {
      AddLinear(row, V(r, p.step), c * p.offset_s);
      AddLinear(row, U(r, p.step), c * p.offset_s * p.offset_s / 2);
    }
  }
  void AddSpeedSquare(Row& row, int r, const PlanPoint& p, double c) {
    SpeedSquare q{V(r, p.step), -1, 0, -1, p.offset_s, c};
    q.slot_v = Slot(row, q.v);
    if (!p.at_node()) {
      q.u = U(r, p.step);
      q.slot_u = Slot(row, q.u);
    }
    row.squares.push_back(q);
  }
  void AddXAtTime(Row& row, int r, int t_col, double c) {
    XAtTime a{r, t_col, {}, {}, {}, 0, c, 0, {}, {}};
    for (int k = 0; k < n_; ++k) {
      a.slot_x.push_back(Slot(row, X(r, k)));
      a.slot_v.push_back(Slot(row, V(r, k)));
      a.slot_u.push_back(Slot(row, U(r, k)));
    }
    a.slot_t = Slot(row, t_col);
    row.at_times.push_back(a);
  }

  // The row's value, and its Jacobian entries into `jac` (in row.cols' order) when given.
  double RowValue(const Row& row, const Number* z, Number* jac) const {
    if (jac) std::fill(jac, jac + row.cols.size(), 0.0);
    double g = 0.0;
    for (const Linear& l : row.linear) {
      g += l.coef * z[l.col];
      if (jac) jac[l.slot] += l.coef;
    }
    for (const SpeedSquare& q : row.squares) {
      const double v = z[q.v] + (q.u >= 0 ? z[q.u] * q.s : 0.0);
      g += q.coef * v * v;
      if (jac) {
        jac[q.slot_v] += 2 * q.coef * v;
        if (q.u >= 0) jac[q.slot_u] += 2 * q.coef * v * q.s;
      }
    }
    for (const XAtTime& a : row.at_times) {
      const auto [k, s] = StepAt(z[a.t_col]);
      const double xk = z[X(a.robot, k)], vk = z[V(a.robot, k)], uk = z[U(a.robot, k)];
      g += a.coef * (xk + vk * s + uk * s * s / 2);
      if (jac) {
        const auto kk = static_cast<size_t>(k);
        jac[a.slot_x[kk]] += a.coef;
        jac[a.slot_v[kk]] += a.coef * s;
        jac[a.slot_u[kk]] += a.coef * s * s / 2;
        jac[a.slot_t] += a.coef * (vk + uk * s);
      }
    }
    return g;
  }

  int HessianSlot(int a, int b) {
    const std::pair<int, int> key{std::max(a, b), std::min(a, b)};
    const auto it = hess_.find(key);
    if (it != hess_.end()) return it->second;
    const int slot = static_cast<int>(hess_.size());
    hess_.emplace(key, slot);
    return slot;
  }

  void BuildRows() {
    const int m = static_cast<int>(robots_.size());
    for (int r = 0; r < m; ++r) {
      const JointRobot& jr = robots_[static_cast<size_t>(r)];
      const TrajectoryProblem& p = jr.problem;
      const double margin = p.safety_margin_m;
      const double brake = -p.robot.umin_mps2;
      // Dynamics (2).
      for (int k = 0; k < n_; ++k) {
        const double h = H(k);
        Row dx;
        dx.lower = dx.upper = 0.0;
        AddLinear(dx, X(r, k + 1), 1.0);
        AddLinear(dx, X(r, k), -1.0);
        AddLinear(dx, V(r, k), -h);
        AddLinear(dx, U(r, k), -h * h / 2);
        rows_.push_back(dx);
        Row dv;
        dv.lower = dv.upper = 0.0;
        AddLinear(dv, V(r, k + 1), 1.0);
        AddLinear(dv, V(r, k), -1.0);
        AddLinear(dv, U(r, k), -h);
        rows_.push_back(dv);
      }
      // Its rows of (12) against V_s: (6) behind a leader of V_s, x(τ) <= 0,
      // and on a network (9) at the next junction's stop line in its grid
      // form, affine rows at the nodes (N1 of docs/design.md §18.2).
      for (const ConstraintRow& c : ProblemRows(p)) {
        if (c.source == RowSource::kRearEnd && jr.leader_in_set) continue;
        Row row;
        row.upper = c.upper_m;
        AddX(row, r, c.point, 1.0);
        if (c.form == RowForm::kStopping) AddSpeedSquare(row, r, c.point, 1.0 / (2 * brake));
        if (c.form == RowForm::kAffine) AddLinear(row, V(r, c.point.step), c.slope_s);
        rows_.push_back(row);
      }
      // (6) behind a leader of the set, at the instants (12) checks it.
      if (jr.leader_in_set) {
        const int j = *jr.leader_in_set;
        for (double t : RearEndCheckTimes(p)) {
          const PlanPoint point = LocatePlanPoint(t_, t);
          Row first;  // x_i - x_j <= -L
          first.upper = -jr.leader_length_m - margin;
          AddX(first, r, point, 1.0);
          AddX(first, j, point, -1.0);
          rows_.push_back(first);
          Row second;  // x_i + v_i^2/2b - x_j - v_j^2/2b <= -L
          second.upper = -jr.leader_length_m - margin;
          AddX(second, r, point, 1.0);
          AddSpeedSquare(second, r, point, 1.0 / (2 * brake));
          AddX(second, j, point, -1.0);
          AddSpeedSquare(second, j, point, -1.0 / (2 * brake));
          rows_.push_back(second);
        }
        Row terminal;  // v_i(t_N) <= v_j(t_N)
        terminal.upper = -margin;
        AddLinear(terminal, V(r, n_), 1.0);
        AddLinear(terminal, V(j, n_), -1.0);
        rows_.push_back(terminal);
      }
      // It leaves the intersection within the horizon.
      Row leaves;
      leaves.upper = -jr.exit_x_m - margin;
      AddLinear(leaves, X(r, n_), -1.0);
      rows_.push_back(leaves);
      // (4) in σ: it enters after each robot it waits for has left.
      for (int j : jr.waits_for) {
        Row wait;
        wait.upper = -margin;
        AddXAtTime(wait, r, t_var_.at(j), 1.0);
        rows_.push_back(wait);
      }
    }
    for (const auto& [j, col] : t_var_) {
      Row left;  // x_j(T_j) >= w + L
      left.upper = -robots_[static_cast<size_t>(j)].exit_x_m -
                   robots_[static_cast<size_t>(j)].problem.safety_margin_m;
      AddXAtTime(left, j, col, -1.0);
      rows_.push_back(left);
    }
    // Hessian slots.
    for (Row& row : rows_) {
      for (SpeedSquare& q : row.squares) {
        q.h_vv = HessianSlot(q.v, q.v);
        if (q.u >= 0) {
          q.h_uv = HessianSlot(q.u, q.v);
          q.h_uu = HessianSlot(q.u, q.u);
        }
      }
      for (XAtTime& a : row.at_times) {
        a.h_tt = HessianSlot(a.t_col, a.t_col);
        for (int k = 0; k < n_; ++k) {
          a.h_tv.push_back(HessianSlot(a.t_col, V(a.robot, k)));
          a.h_tu.push_back(HessianSlot(a.t_col, U(a.robot, k)));
        }
      }
    }
    nnz_jac_ = 0;
    for (const Row& row : rows_) nnz_jac_ += static_cast<Index>(row.cols.size());
  }

  // Minimize -Σ J_i: J = (x_N - x_0) + c Σ_k (h x_k - h x_0 + h^2 v_k/2 + h^3 u_k/6), c = w/T.
  void BuildObjective() {
    grad_.assign(static_cast<size_t>(n_vars_), 0.0);
    for (size_t r = 0; r < robots_.size(); ++r) {
      const int ri = static_cast<int>(r);
      const TrajectoryProblem& p = robots_[r].problem;
      const double horizon = t_.back() - t_.front();
      const double c = p.tie_break_weight / horizon;
      grad_[static_cast<size_t>(X(ri, n_))] -= 1.0;
      grad_[static_cast<size_t>(X(ri, 0))] += 1.0 + c * horizon;
      for (int k = 0; k < n_; ++k) {
        const double h = H(k);
        grad_[static_cast<size_t>(X(ri, k))] -= c * h;
        grad_[static_cast<size_t>(V(ri, k))] -= c * h * h / 2;
        grad_[static_cast<size_t>(U(ri, k))] -= c * h * h * h / 6;
      }
    }
  }

  const std::vector<JointRobot>& robots_;
  int n_ = 0;  // plan steps
  std::vector<double> t_;
  std::map<int, int> t_var_;  // waited-for robot -> its T column
  int n_vars_ = 0;
  std::vector<Row> rows_;
  Index nnz_jac_ = 0;
  std::map<std::pair<int, int>, int> hess_;  // (row >= col) -> slot
  std::vector<double> grad_;
  std::vector<std::vector<double>> controls_;
  bool finalized_ = false;
};

// One Ipopt solve of the joint problem as posed.
JointSolution SolveOnce(const std::vector<JointRobot>& robots, int max_iterations) {
  JointSolution out;
  const auto start = std::chrono::steady_clock::now();
  Ipopt::SmartPtr<JointTnlp> tnlp = new JointTnlp(robots);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  const Ipopt::SmartPtr<Ipopt::OptionsList> opts = app->Options();
  opts->SetIntegerValue("print_level", 0);
  opts->SetStringValue("sb", "yes");
  // The rows are tightened by the margin (1e-7 m), far above these.
  opts->SetNumericValue("tol", 1e-9);
  opts->SetNumericValue("constr_viol_tol", 1e-9);
  opts->SetNumericValue("acceptable_tol", 1e-8);
  opts->SetNumericValue("acceptable_constr_viol_tol", 1e-9);
  opts->SetNumericValue("bound_relax_factor", 0.0);  // bounds (3) hold strictly
  opts->SetStringValue("honor_original_bounds", "yes");
  opts->SetStringValue("mu_strategy", "adaptive");
  opts->SetIntegerValue("max_iter", max_iterations);
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    out.message = "Ipopt failed to initialize";
    return out;
  }
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(GetRawPtr(tnlp));
  if (Ipopt::IsValid(app->Statistics())) out.iterations = app->Statistics()->IterationCount();
  out.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if ((status != Ipopt::Solve_Succeeded && status != Ipopt::Solved_To_Acceptable_Level) ||
      !tnlp->finalized()) {
    out.message = "Ipopt status " + std::to_string(static_cast<int>(status));
    return out;
  }
  out.solved = true;
  for (size_t r = 0; r < robots.size(); ++r) {
    const TrajectoryProblem& p = robots[r].problem;
    out.plans.push_back(Trajectory::FromControls(p.node_times, p.start, tnlp->controls()[r]));
    out.objective += PlanObjective(p, out.plans.back());
  }
  return out;
}

// The instants of (6) that robot r's plan breaks (untightened), among those
// its problem checks, behind its leader's plan (of the set: the new one).
std::vector<double> BrokenRearEndInstants(const JointRobot& jr, const Trajectory& plan,
                                          const Trajectory* leader_plan) {
  std::vector<double> broken;
  const TrajectoryProblem& p = jr.problem;
  std::vector<LeaderConstraint> in_set;
  if (jr.leader_in_set && leader_plan) in_set.push_back({*leader_plan, jr.leader_length_m});
  const std::vector<LeaderConstraint>& leaders = jr.leader_in_set ? in_set : p.leaders;
  if (leaders.empty()) return broken;
  const double brake = -p.robot.umin_mps2;
  const std::vector<double> times = RearEndCheckTimes(p);
  const std::vector<RobotState> mine = plan.SampleAt(times);
  std::vector<bool> is_broken(times.size(), false);
  for (const LeaderConstraint& leader : leaders) {
    const std::vector<RobotState> theirs = leader.trajectory.SampleAt(times);
    for (size_t i = 0; i < times.size(); ++i) {
      if (!leader.ActiveAt(times[i])) continue;
      const RobotState& a = mine[i];
      const RobotState& b = theirs[i];
      const double length = leader.length_m;
      const bool first = a.x > b.x - length;
      const bool second = a.x + a.v * a.v / (2 * brake) > b.x + b.v * b.v / (2 * brake) - length;
      if (first || second) is_broken[i] = true;
    }
  }
  for (size_t i = 0; i < times.size(); ++i)
    if (is_broken[i]) broken.push_back(times[i]);
  return broken;
}

}  // namespace

std::vector<JointRobot> JointProblemOf(const SequentialOptimizer& optimizer,
                                       const PlanningWorld& world, double t, double horizon_s,
                                       const std::vector<OrderEntry>& pending,
                                       const SequenceOutcome& seq) {
  const Geometry& geometry = optimizer.geometry();
  std::map<int, RobotState> state_of;
  for (const OrderEntry& e : pending) state_of[e.id] = e.state;
  std::map<int, int> position;  // robot -> its place in the set
  std::vector<JointRobot> robots;
  for (const CoordinatedPlan& c : seq.scheduled) {
    const RobotRecord& r = world.robots->at(c.id);
    JointRobot jr;
    double exit_x = 0.0;
    // Against V_s alone: `world` holds no plan of V_p yet.
    jr.problem =
        optimizer.CoordinatedProblem(world, r, t, state_of.at(c.id), horizon_s, nullptr, &exit_x);
    jr.exit_x_m = exit_x;
    if (r.leader && position.count(*r.leader)) {
      const RobotRecord& leader = world.robots->at(*r.leader);
      jr.leader_in_set = position.at(*r.leader);
      // The leader of the set replaces the problem's one leader; several, or
      // windows, are not planned jointly yet (docs/design.md §18.6).
      if (jr.problem.leaders.size() > 1 ||
          (jr.problem.leaders.size() == 1 && !jr.problem.leaders[0].BindsThroughout()))
        throw std::logic_error("a robot with several leaders, or a windowed one, planned jointly");
      jr.leader_length_m =
          leader.params.length_m + geometry.lane(leader.params.lane).rear_end_clearance_m;
    }
    for (const CoordinatedPlan& before : seq.scheduled) {
      if (before.id == c.id) break;
      if (geometry.Conflict(r.params.lane, world.robots->at(before.id).params.lane))
        jr.waits_for.push_back(position.at(before.id));
    }
    jr.start = c.plan;
    position[c.id] = static_cast<int>(robots.size());
    robots.push_back(std::move(jr));
  }
  return robots;
}

JointSolution SolveJointProblem(const std::vector<JointRobot>& robots, int max_iterations) {
  JointSolution out;
  if (robots.empty()) {
    out.solved = true;
    return out;
  }
  // (6) at the plan nodes first; then, as ipm does for (12), at the check
  // instants between nodes that the plans break, until they break none.
  std::vector<JointRobot> posed = robots;
  for (JointRobot& jr : posed) {
    jr.problem.rear_end_check_interval_s = 0.0;
    jr.problem.extra_rear_end_check_times.clear();
  }
  constexpr int kRounds = 8;
  for (int round = 0; round < kRounds; ++round) {
    JointSolution once = SolveOnce(posed, max_iterations);
    once.iterations += out.iterations;
    once.solve_time_s += out.solve_time_s;
    out = std::move(once);
    if (!out.solved) return out;
    bool added = false;
    for (size_t r = 0; r < robots.size(); ++r) {
      const JointRobot& jr = robots[r];
      const Trajectory* leader =
          jr.leader_in_set ? &out.plans[static_cast<size_t>(*jr.leader_in_set)] : nullptr;
      for (double t : BrokenRearEndInstants(jr, out.plans[r], leader)) {
        posed[r].problem.extra_rear_end_check_times.push_back(t);
        added = true;
      }
    }
    if (!added) return out;
    for (size_t r = 0; r < robots.size(); ++r) posed[r].start = out.plans[r];
  }
  out.solved = false;
  out.message = "(6) still broken between nodes after " + std::to_string(kRounds) + " rounds";
  return out;
}

}  // namespace intman
