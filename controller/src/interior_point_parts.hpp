#pragma once
// The parts of the interior-point solver (interior_point_solver.cpp), laid out
// as HPIPM lays out its OCP QP solver: the dimensions of a problem, a workspace
// sized from them once and reused by every later solve of that size, the
// iterate, and the three operations of an iteration as the workspace's methods:
//   generation: the rows of the problem and their residuals at the iterate, and
//               the rear-end rows between nodes that join when the plan breaks
//               them (Setup, Simulate, EvaluateRows, Residuals, Generate);
//   Newton:     the Newton system of each step and its Riccati factorization
//               and solve over the steps (Newton);
//   step:       the slacks' and multipliers' directions and the largest step
//               that keeps them positive (StepLength), the predictor's and
//               corrector's right-hand sides, and the update (TakeStep).
// Private to the controller library; its tests include it to check each part
// on its own.
#include <cstddef>
#include <string>
#include <vector>

#include "intman/constraints.hpp"
#include "intman/trajectory_problem.hpp"
#include "intman/trajectory_solver.hpp"

namespace intman::ipm {

// The fraction of the step to the boundary that an iteration takes.
inline constexpr double kStepToBoundary = 0.995;
// A rear-end instant between nodes joins when the plan breaks its tightened row
// by more than this (as in TrajectorySolver's generation for other solvers),
// with this slack beyond its violation and this multiplier; the rows already
// there are moved off their boundaries to at least the same values.
inline constexpr double kGenerationThreshold = 1e-9;
inline constexpr double kFreshSlack = 1e-3;
inline constexpr double kFreshMultiplier = 1e-6;
// A pivot regularization far below any barrier curvature that matters; it only
// keeps the recursion defined when neither bound of u_k is near.
inline constexpr double kPivotRegularization = 1e-13;

// The rows other than the bounds (3), in structure-of-arrays form: row r is
//   g_r = ax x_k + av v_k + au u_k + beta (v_k + s u_k)^2 / 2 - ub <= 0, k = step[r].
struct Rows {
  std::vector<int> step;
  std::vector<double> ax, av, au, s, beta, ub;
  void Add(int k, double ax_, double av_, double au_, double s_, double beta_, double ub_);
  void Append(const Rows& o, size_t r);  // row r of o
  size_t size() const { return step.size(); }
  void clear();
  void reserve(size_t m);
  // Value of row r at a step's variables.
  double Value(size_t r, double x, double v, double u) const {
    const double w = v + s[r] * u;
    return ax[r] * x + av[r] * v + au[r] * u + 0.5 * beta[r] * w * w - ub[r];
  }
};

// A rear-end instant between nodes, not yet among the rows: its two rows of (6)
// are x(t) <= x_ub and x(t) + v(t)^2 / (2|umin|) <= stop_ub, t in step `step`
// at offset s (tightened bounds).
struct PendingInstant {
  int step = 0;
  double s = 0.0, x_ub = 0.0, stop_ub = 0.0;
  bool x_joined = false, stop_joined = false;  // among the rows, or implied (BuildRows)
};

// The free tail (see FindFreeTail in interior_point_generation.cpp).
struct FreeTail {
  int head_steps = 0;     // K'
  double speed_cap = 0;   // V_K' [m/s]
  double tail_speed = 0;  // vT: the (tightened) terminal speed bound, or vmax
};

// Newton and Riccati data of one step.
struct Stage {
  double h = 0.0;  // step length [s]
  // Newton matrix of the step's variables (x, v, u), symmetric.
  double wxx = 0, wxv = 0, wxu = 0, wvv = 0, wvu = 0, wuu = 0;
  // Gradient of the step's variables in the linear recursion.
  double gx = 0, gv = 0, gu = 0;
  // Riccati data kept for the second (corrector) solve: the pivot, and the
  // feedback du = kx dx + kv dv + kf of the optimal step.
  double re = 1, inv_re = 1, kx = 0, kv = 0, kf = 0;
};

// Both bounds (3) of one variable z over the steps [first, last): the rows
// z_k - hi_k <= 0 (slack th, multiplier lh) and lo_k - z_k <= 0 (tl, ll),
// z = u (k = 0..N-1) or v (k = 1..N). They are the simplest rows there are, so
// each pass over them is one tight loop that reads z and its step dz once for
// both sides; their data, slacks, multipliers and directions are therefore kept
// together, in one block (as HPIPM keeps a box's). The Newton system sees them
// only through w = lh/th + ll/tl (its curvature in z) and gnet (their term of
// the gradient).
struct BoundPair {
  size_t first = 0, last = 0;
  // Arrays over the steps, all in one block (storage), zero outside [first, last).
  double *lo = nullptr, *hi = nullptr, *th = nullptr, *tl = nullptr, *lh = nullptr, *ll = nullptr,
         *dth = nullptr, *dtl = nullptr, *dlh = nullptr, *dll = nullptr, *rch = nullptr,
         *rcl = nullptr, *ith = nullptr, *itl = nullptr, *ilh = nullptr, *ill = nullptr,
         *w = nullptr, *gnet = nullptr;
  std::vector<double> storage;
  BoundPair() = default;
  BoundPair(const BoundPair&) = delete;  // the arrays point into its own storage
  BoundPair& operator=(const BoundPair&) = delete;
  // Zeroes the arrays for n entries; allocates only when n exceeds every earlier n.
  void Init(size_t first_, size_t last_, size_t n);
  size_t rows() const { return 2 * (last - first); }
  // Slacks max(distance, initial) and multipliers initial / slack.
  void Start(const double* z, double initial);
  // Reciprocals of the slacks and multipliers, w, and gnet of the predictor;
  // rc and gnet of the corrector (complementarity target σμ); the step.
  void Predictor(const double* z);
  void Corrector(const double* z, double target);
  // The directions from dz and the largest inverse step, at least inv_step.
  template <bool kCorrector>
  double Directions(const double* z, const double* dz, double inv_step);
  void Update(double alpha);
};

// The sizes of one problem as the iteration sees it.
struct Dimensions {
  size_t steps = 0;       // N: the steps solved for (K' when a free tail is cut)
  size_t posed_rows = 0;  // the rows ProblemRows poses: no iteration ever holds more
  bool cut = false;       // a free tail follows step N
};

// The iterate: controls u_k (u_N = 0, so that rows of node N read u[k] like
// every other row), the states they produce by the exact dynamics (2), and the
// rows' slacks t = -g and multipliers lambda. The bounds' slacks and
// multipliers are their BoundPair's th, tl, lh, ll.
struct Iterate {
  std::vector<double> x, v, u;
  std::vector<double> t, lam;
};

// What the convergence test reads at an iterate.
struct Residuals {
  double rp = 0.0;   // largest primal residual |g + t| of a row or a bound
  double gap = 0.0;  // complementarity gap Σ λ t over rows and bounds
  double f = 0.0;    // the objective -J of the steps solved for
  double rel = 0.0;  // 1 + |f - tail objective|: the scale of the relative tests
};

// A dual certificate's bound on every plan's violation and its own rounding [m].
struct Certificate {
  double bound = 0.0, error = 0.0;
};

enum class SetupOutcome { kReady, kStartInfeasible, kBoundsOnly };

// Everything a solve works on, sized by Setup from the problem's dimensions.
// Every array keeps its capacity from solve to solve, so a solve allocates
// only when its problem is larger than every earlier one (more nodes or more
// posed rows); after Setup no operation allocates (see
// interior_point_allocation_test.cpp).
class Workspace {
 public:
  // Generation of the problem's data: its rows (left out where the reach
  // envelope implies them), the free tail, the objective, the bounds, and the
  // starting iterate (coasting, slacks and multipliers inside the barrier).
  SetupOutcome Setup(const TrajectoryProblem& p, const std::vector<ConstraintRow>& posed);
  // The states from the controls, by the exact dynamics (2).
  void Simulate();
  // g, gv, gu: every row's value and gradient in (v, u) at the iterate.
  void EvaluateRows();
  Residuals ComputeResiduals() const;
  // The largest |d_k| of the reduced gradient of f + Σ λ g through the dynamics.
  double ReducedGradient() const;
  double LargestMultiplier() const;
  // Rear-end instants between nodes that the iterate breaks join the rows, the
  // others are moved off their boundaries; false when none breaks.
  bool Generate();
  // Newton: solves the system whose gradient is ∇f + Σ ∇g ltil (the matrix is
  // formed and factored when factor is true, and reused by the corrector).
  void Newton(bool factor);
  // Right-hand sides: the predictor's (affine scaling), the corrector's with
  // complementarity target σμ.
  void PredictorRhs();
  void CorrectorRhs(double target);
  // The slacks' and multipliers' directions from the Newton step, and the
  // largest step a <= 1 that keeps every slack and multiplier positive.
  template <bool kCorrector>
  double StepLength();
  // The complementarity gap after a step a along the predictor's directions.
  double AffineGap(double a) const;
  // Moves the iterate by alpha along the Newton step.
  void TakeStep(double alpha);
  Certificate InfeasibilityBound() const;
  // The controls of the whole plan (head and free tail) into controls.
  void ExtractControls(const TrajectoryProblem& p);
  size_t rows_in_iteration() const { return rows.size(); }
  // m + the bounds' rows: the count the mean complementarity divides by.
  double all_rows() const { return static_cast<double>(rows.size() + ub.rows() + vb.rows()); }

  Dimensions dims;
  RobotState start;
  double beta = 0.0;  // 1 / |umin|
  // Problem data.
  Rows rows;
  std::vector<int> begin;  // rows of step k: begin[k] .. begin[k + 1]
  std::vector<PendingInstant> pending;
  FreeTail tail;
  std::vector<Stage> st;           // k = 0..N
  std::vector<double> fx, fv, fu;  // objective f = -J, linear in (x, v, u)
  double tail_objective = 0.0;     // the free tail's part of J beyond x_K'
  BoundPair ub, vb;                // on u_k, k = 0..N-1, and on v_k, k = 1..N
  Iterate it;
  // The Newton step, and per row: value g, gradient (ax, gv, gu) at the
  // iterate, the direction's dg and exact second-order term dq, the steps,
  // the corrector's complementarity residual rc, the gradient's multiplier
  // ltil, and the reciprocals of the slacks and multipliers.
  std::vector<double> dx, dv, du;
  std::vector<double> g, gv, gu, dg, dq, dt, dlam, rc, ltil, inv_t, inv_lam;
  std::vector<double> controls;  // the result, u_0..u_{N-1} of the whole plan

 private:
  void Reserve(const TrajectoryProblem& p, size_t posed_rows);
  bool BuildRows(const TrajectoryProblem& p, const std::vector<ConstraintRow>& posed);
  void AddPosedRows(const TrajectoryProblem& p, const std::vector<ConstraintRow>& posed);
  bool JoinBrokenInstants();
  void WeightedViolation(long double w, long double& phi, long double& magnitude) const;
  void SortByStep();
  void SetObjective(const TrajectoryProblem& p);
  void SetBounds(const TrajectoryProblem& p);
  void StartIterate(const TrajectoryProblem& p);
  void ResizeRowArrays();
  void Assemble(size_t k, bool factor);
  void Backward(bool factor);
  void Forward();
  void RowChanges(size_t k);

  // Scratch of generation and of the sort by step.
  Rows all_;
  std::vector<int> next_, sorted_steps_;
  std::vector<size_t> where_;
  std::vector<double> sorted_;
  std::vector<double> tail_u_;
  // Extended-precision scratch of the certificate.
  mutable std::vector<long double> xe_, ve_, gve_, gue_;
};

// The controls of the free tail's greatest speeds from v_K' = v_start, into u.
void FreeTailControls(const TrajectoryProblem& p, const FreeTail& tail, double v_start,
                      std::vector<double>& u);

// The solver's core: the interior-point iteration on the rows `posed`
// (ProblemRows(p)), in `ws`. On kOptimal the plan's controls are in
// ws.controls and the result carries no trajectory (nor a message, except for
// a problem with no row but the bounds, which needs no iteration); on any
// other status the result says why. Only the messages of the other statuses
// allocate.
SolveResult SolveCore(const TrajectoryProblem& p, const std::vector<ConstraintRow>& posed,
                      const SolverOptions& options, Workspace& ws);
// The same outcome (status, message, iterations) into `result`, whose
// trajectory is left alone and whose message keeps its storage.
void SolveCore(const TrajectoryProblem& p, const std::vector<ConstraintRow>& posed,
               const SolverOptions& options, Workspace& ws, SolveResult& result);

}  // namespace intman::ipm
