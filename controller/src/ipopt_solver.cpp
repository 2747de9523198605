// The reference solver of problems (10) and (12): Ipopt with exact sparse first
// and second derivatives (docs/design.md §6.3). See ipopt_tnlp.hpp for the formulation.
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "intman/constraints.hpp"
#include "intman/trajectory_solver.hpp"
#include "ipopt_tnlp.hpp"

namespace intman {
namespace detail {

TrajectoryTnlp::TrajectoryTnlp(const TrajectoryProblem& problem)
    : problem_(problem), n_steps_(problem.num_steps()), brake_(-problem.robot.umin_mps2) {
  // Dynamics (2): two linear equalities per step, each with its own h_k.
  for (int k = 0; k < n_steps_; ++k) {
    rows_.push_back({RowKind::kDynamicsX, {k, 0.0}, 0.0});
    rows_.push_back({RowKind::kDynamicsV, {k, 0.0}, 0.0});
  }
  // (6), (9) and the minimum wait: the rows every solver poses.
  for (const ConstraintRow& row : ProblemRows(problem)) {
    switch (row.form) {
      case RowForm::kPosition:
        rows_.push_back({RowKind::kPosition, row.point, row.upper_m});
        break;
      case RowForm::kStopping:
        // (9) is scaled by 2|umin|: v_k^2 + 2|umin| x_k <= 2|umin| upper.
        if (row.source == RowSource::kStopLine)
          rows_.push_back({RowKind::kStopLine, row.point, 2 * brake_ * row.upper_m});
        else
          rows_.push_back({RowKind::kStopping, row.point, row.upper_m});
        break;
      case RowForm::kAffine:
        rows_.push_back({RowKind::kAffine, row.point, row.upper_m, row.slope_s});
        break;
    }
  }
  for (const Row& row : rows_) nnz_jac_ += RowNonzeros(row);
}

double TrajectoryTnlp::StepLength(int k) const {
  const auto& t = problem_.node_times;
  return t[static_cast<size_t>(k) + 1] - t[static_cast<size_t>(k)];
}

int TrajectoryTnlp::RowNonzeros(const Row& row) const {
  switch (row.kind) {
    case RowKind::kDynamicsX:
      return 4;
    case RowKind::kDynamicsV:
      return 3;
    case RowKind::kPosition:
    case RowKind::kStopping:
      return row.point.at_node() ? 2 : 3;
    case RowKind::kStopLine:
    case RowKind::kAffine:
      return 2;
  }
  return 0;
}

double TrajectoryTnlp::PointX(const Number* z, const PlanPoint& p) const {
  const int k = p.step;
  if (p.at_node()) return z[X(k)];
  const double s = p.offset_s;
  return z[X(k)] + z[V(k)] * s + z[U(k)] * s * s / 2;
}

double TrajectoryTnlp::PointV(const Number* z, const PlanPoint& p) const {
  const int k = p.step;
  if (p.at_node()) return z[V(k)];
  return z[V(k)] + z[U(k)] * p.offset_s;
}

bool TrajectoryTnlp::get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                                  IndexStyleEnum& index_style) {
  n = 3 * n_steps_ + 2;  // x_0..x_N, v_0..v_N, u_0..u_{N-1}
  m = static_cast<Index>(rows_.size());
  nnz_jac_g = nnz_jac_;
  // Lower triangle: (v_k,v_k), (u_k,v_k), (u_k,u_k) per step, and (v_N,v_N).
  nnz_h_lag = 3 * n_steps_ + 1;
  index_style = C_STYLE;
  return true;
}

bool TrajectoryTnlp::get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                                     Number* g_u) {
  assert(n == 3 * n_steps_ + 2 && m == static_cast<Index>(rows_.size()));
  (void)n;
  (void)m;
  const auto& robot = problem_.robot;
  constexpr double kFree = 2e19;  // Ipopt's default nlp_upper_bound_inf is 1e19
  for (int k = 0; k <= n_steps_; ++k) {
    x_l[X(k)] = -kFree;
    x_u[X(k)] = kFree;
    x_l[V(k)] = 0.0;  // (3)
    x_u[V(k)] = robot.vmax_mps;
  }
  if (problem_.terminal_speed_max_mps)
    x_u[V(n_steps_)] = std::clamp(*problem_.terminal_speed_max_mps - problem_.safety_margin_m, 0.0,
                                  robot.vmax_mps);
  for (int k = 0; k < n_steps_; ++k) {
    x_l[U(k)] = robot.umin_mps2;  // (3)
    x_u[U(k)] = robot.umax_mps2;
  }
  // The initial state is fixed by equal bounds.
  x_l[X(0)] = x_u[X(0)] = problem_.start.x;
  x_l[V(0)] = x_u[V(0)] = problem_.start.v;
  for (size_t r = 0; r < rows_.size(); ++r) {
    const Row& row = rows_[r];
    const bool equality = row.kind == RowKind::kDynamicsX || row.kind == RowKind::kDynamicsV;
    g_l[r] = equality ? 0.0 : -kFree;
    g_u[r] = equality ? 0.0 : row.upper;
  }
  return true;
}

bool TrajectoryTnlp::get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number*,
                                        Number*, Index, bool init_lambda, Number*) {
  if (!init_x || init_z || init_lambda) return false;
  (void)n;
  // Maximum braking u_k = max(umin, -v_k / h_k): it meets (6) and (9) whenever the
  // start state does, up to the stopping step's grid effect (see the report).
  const double umin = problem_.robot.umin_mps2;
  x[X(0)] = problem_.start.x;
  x[V(0)] = problem_.start.v;
  for (int k = 0; k < n_steps_; ++k) {
    const double h = StepLength(k);
    const double v = x[V(k)];
    const double u = std::min(0.0, std::max(umin, -v / h));
    x[U(k)] = u;
    x[X(k + 1)] = x[X(k)] + h * v + h * h * u / 2;
    x[V(k + 1)] = std::max(0.0, v + h * u);
  }
  return true;
}

// Objective: minimize -J, J = (x_N - x_0) + c ∫(x - x_0) dt with c = w / T and
// ∫_step x = h x_k + h^2 v_k / 2 + h^3 u_k / 6 (exact for piecewise-constant u).
bool TrajectoryTnlp::eval_f(Index, const Number* z, bool, Number& obj_value) {
  const double c = problem_.tie_break_weight / problem_.horizon_s();
  double area = 0.0;
  for (int k = 0; k < n_steps_; ++k) {
    const double h = StepLength(k);
    area += h * (z[X(k)] - z[X(0)]) + h * h * z[V(k)] / 2 + h * h * h * z[U(k)] / 6;
  }
  obj_value = -((z[X(n_steps_)] - z[X(0)]) + c * area);
  return true;
}

bool TrajectoryTnlp::eval_grad_f(Index n, const Number*, bool, Number* grad_f) {
  const double c = problem_.tie_break_weight / problem_.horizon_s();
  std::fill(grad_f, grad_f + n, 0.0);
  grad_f[X(n_steps_)] -= 1.0;
  grad_f[X(0)] += 1.0 + c * problem_.horizon_s();
  for (int k = 0; k < n_steps_; ++k) {
    const double h = StepLength(k);
    grad_f[X(k)] -= c * h;
    grad_f[V(k)] -= c * h * h / 2;
    grad_f[U(k)] -= c * h * h * h / 6;
  }
  return true;
}

bool TrajectoryTnlp::eval_g(Index, const Number* z, bool, Index, Number* g) {
  for (size_t r = 0; r < rows_.size(); ++r) {
    const Row& row = rows_[r];
    const int k = row.point.step;
    switch (row.kind) {
      case RowKind::kDynamicsX: {
        const double h = StepLength(k);
        g[r] = z[X(k + 1)] - z[X(k)] - h * z[V(k)] - h * h * z[U(k)] / 2;
        break;
      }
      case RowKind::kDynamicsV:
        g[r] = z[V(k + 1)] - z[V(k)] - StepLength(k) * z[U(k)];
        break;
      case RowKind::kPosition:
        g[r] = PointX(z, row.point);
        break;
      case RowKind::kStopping: {
        const double v = PointV(z, row.point);
        g[r] = PointX(z, row.point) + v * v / (2 * brake_);
        break;
      }
      case RowKind::kStopLine:
        g[r] = z[V(k)] * z[V(k)] + 2 * brake_ * z[X(k)];
        break;
      case RowKind::kAffine:
        g[r] = z[X(k)] + row.slope * z[V(k)];
        break;
    }
  }
  return true;
}

bool TrajectoryTnlp::eval_jac_g(Index, const Number* z, bool, Index, Index nele_jac, Index* iRow,
                                Index* jCol, Number* values) {
  assert(nele_jac == nnz_jac_);
  (void)nele_jac;
  Index e = 0;
  // Writes one entry: its position on the structure call, its value otherwise.
  auto put = [&](Index row, Index col, double value) {
    if (values == nullptr) {
      iRow[e] = row;
      jCol[e] = col;
    } else {
      values[e] = value;
    }
    ++e;
  };
  for (size_t r = 0; r < rows_.size(); ++r) {
    const Row& row = rows_[r];
    const auto ri = static_cast<Index>(r);
    const int k = row.point.step;
    const double s = row.point.offset_s;
    switch (row.kind) {
      case RowKind::kDynamicsX: {
        const double h = StepLength(k);
        put(ri, X(k + 1), 1.0);
        put(ri, X(k), -1.0);
        put(ri, V(k), -h);
        put(ri, U(k), -h * h / 2);
        break;
      }
      case RowKind::kDynamicsV:
        put(ri, V(k + 1), 1.0);
        put(ri, V(k), -1.0);
        put(ri, U(k), -StepLength(k));
        break;
      case RowKind::kPosition:
        put(ri, X(k), 1.0);
        put(ri, V(k), s);
        if (!row.point.at_node()) put(ri, U(k), s * s / 2);
        break;
      case RowKind::kStopping: {
        // d/dz [x(t) + v(t)^2 / (2a)] with v(t) = v_k + u_k s.
        const double vt = values ? PointV(z, row.point) : 0.0;
        put(ri, X(k), 1.0);
        put(ri, V(k), s + vt / brake_);
        if (!row.point.at_node()) put(ri, U(k), s * s / 2 + s * vt / brake_);
        break;
      }
      case RowKind::kStopLine:
        put(ri, X(k), 2 * brake_);
        put(ri, V(k), values ? 2 * z[V(k)] : 0.0);
        break;
      case RowKind::kAffine:
        put(ri, X(k), 1.0);
        put(ri, V(k), row.slope);
        break;
    }
  }
  assert(e == nnz_jac_);
  return true;
}

bool TrajectoryTnlp::eval_h(Index, const Number*, bool, Number, Index, const Number* lambda, bool,
                            Index nele_hess, Index* iRow, Index* jCol, Number* values) {
  const int n = n_steps_;
  assert(nele_hess == 3 * n + 1);
  (void)nele_hess;
  // Slots: 3k -> (v_k, v_k), 3k+1 -> (u_k, v_k), 3k+2 -> (u_k, u_k); 3N -> (v_N, v_N).
  auto slot = [](int k, int which) {
    return 3 * static_cast<size_t>(k) + static_cast<size_t>(which);
  };
  if (values == nullptr) {
    for (int k = 0; k < n; ++k) {
      iRow[slot(k, 0)] = V(k), jCol[slot(k, 0)] = V(k);
      iRow[slot(k, 1)] = U(k), jCol[slot(k, 1)] = V(k);
      iRow[slot(k, 2)] = U(k), jCol[slot(k, 2)] = U(k);
    }
    iRow[slot(n, 0)] = V(n), jCol[slot(n, 0)] = V(n);
    return true;
  }
  // The objective is linear; the only curvature is that of the squares in (6), (9).
  std::fill(values, values + slot(n, 1), 0.0);
  for (size_t r = 0; r < rows_.size(); ++r) {
    const Row& row = rows_[r];
    const double lam = lambda[r];
    const int k = row.point.step;
    if (row.kind == RowKind::kStopping) {
      // ∇² v(t)^2/(2a) = (1/a) [1 s; s s^2] over (v_k, u_k).
      const double w = lam / brake_, s = row.point.offset_s;
      values[slot(k, 0)] += w;
      if (!row.point.at_node()) {
        values[slot(k, 1)] += w * s;
        values[slot(k, 2)] += w * s * s;
      }
    } else if (row.kind == RowKind::kStopLine) {
      values[slot(k, 0)] += 2 * lam;  // ∇² v_k^2 = 2
    }
  }
  return true;
}

void TrajectoryTnlp::finalize_solution(Ipopt::SolverReturn, Index, const Number* z, const Number*,
                                       const Number*, Index, const Number*, const Number*, Number,
                                       const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) {
  controls_.assign(z + U(0), z + U(0) + n_steps_);
  finalized_ = true;
}

}  // namespace detail

namespace {

std::string IpoptStatusName(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded:
      return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates:
      return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop:
      return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found:
      return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed:
      return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation:
      return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option:
      return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected:
      return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception:
      return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown:
      return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory:
      return "Insufficient_Memory";
    case Ipopt::Internal_Error:
      return "Internal_Error";
  }
  return "status " + std::to_string(static_cast<int>(status));
}

class IpoptTrajectorySolver final : public TrajectorySolver {
 public:
  explicit IpoptTrajectorySolver(SolverOptions options) : TrajectorySolver(options) {}
  std::string name() const override { return "ipopt"; }

 protected:
  void DoSolve(const TrajectoryProblem& problem, SolveResult& result,
               std::vector<double>& controls) const override {
    // The adaptive barrier update first: on degenerate, nearly pinned problems
    // (a robot at rest on its stop line behind a stopped leader) the monotone
    // one took up to 3000 iterations (commit 23b891f: a saturated cfifo stream
    // went from 942 s to 60 s). When the adaptive update fails, the monotone
    // one gets a second try.
    SolveResult first = Attempt(problem, "adaptive", controls);
    if (first.status != SolveStatus::kFailed) return Adopt(std::move(first), result);
    SolveResult second = Attempt(problem, "monotone", controls);
    second.iterations += first.iterations;
    if (second.status != SolveStatus::kFailed) return Adopt(std::move(second), result);
    second.message = first.message + "; retry with monotone mu: " + second.message;
    Adopt(std::move(second), result);
  }

 private:
  static void Adopt(SolveResult&& from, SolveResult& result) {
    result.status = from.status;
    result.message = std::move(from.message);
    result.iterations = from.iterations;
  }
  // One try; on kOptimal the controls go to `controls`.
  SolveResult Attempt(const TrajectoryProblem& problem, const char* mu_strategy,
                      std::vector<double>& controls) const {
    SolveResult result;
    // One application per solve: nothing is shared between calls or threads.
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
    const Ipopt::SmartPtr<Ipopt::OptionsList> opts = app->Options();
    opts->SetIntegerValue("print_level", 0);
    opts->SetStringValue("sb", "yes");
    // Ipopt's tolerances sit a decade below ours so that the rebuilt plan passes
    // the post-check of Solve() (feasibility_tolerance) with room to spare.
    opts->SetNumericValue("tol", 0.1 * options().optimality_tolerance);
    opts->SetNumericValue("constr_viol_tol", 0.1 * options().feasibility_tolerance);
    opts->SetNumericValue("acceptable_tol", options().optimality_tolerance);
    opts->SetNumericValue("acceptable_constr_viol_tol", 0.1 * options().feasibility_tolerance);
    opts->SetNumericValue("bound_relax_factor", 0.0);  // bounds (3) hold strictly
    opts->SetStringValue("honor_original_bounds", "yes");
    opts->SetStringValue("mu_strategy", mu_strategy);
    opts->SetStringValue("jac_c_constant", "yes");  // the dynamics (2) are linear
    opts->SetIntegerValue("max_iter", options().max_iterations);
    if (app->Initialize() != Ipopt::Solve_Succeeded) {
      result.status = SolveStatus::kFailed;
      result.message = "Ipopt failed to initialize";
      return result;
    }
    Ipopt::SmartPtr<detail::TrajectoryTnlp> tnlp = new detail::TrajectoryTnlp(problem);
    const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(GetRawPtr(tnlp));
    if (Ipopt::IsValid(app->Statistics())) result.iterations = app->Statistics()->IterationCount();
    const std::string said = "Ipopt: " + IpoptStatusName(status);
    if (status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level) {
      if (!tnlp->finalized()) {
        result.status = SolveStatus::kFailed;
        result.message = said + " without a final iterate";
        return result;
      }
      result.status = SolveStatus::kOptimal;
      if (status == Ipopt::Solved_To_Acceptable_Level) result.message = said;
      controls = tnlp->controls();
      return result;
    }
    result.status = status == Ipopt::Infeasible_Problem_Detected ? SolveStatus::kInfeasible
                                                                 : SolveStatus::kFailed;
    result.message = said;
    return result;
  }
};

}  // namespace

std::unique_ptr<TrajectorySolver> MakeIpoptSolver(SolverOptions options) {
  return std::make_unique<IpoptTrajectorySolver>(options);
}

}  // namespace intman
