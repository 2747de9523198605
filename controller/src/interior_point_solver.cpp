// The real-time solver of problems (10) and (12): a primal-dual interior-point
// method (Mehrotra predictor-corrector) whose Newton systems are solved by a
// Riccati recursion over the plan steps, in O(N) (docs/design.md §6.2).
//
// Variables: the states s_k = (x_k, v_k), k = 0..N (s_0 fixed), and the
// controls u_k, k = 0..N-1, tied by the exact dynamics (2)
//   s_{k+1} = A_k s_k + B_k u_k,  A_k = [1 h_k; 0 1],  B_k = [h_k^2/2; h_k].
// The bounds (3) on u_k and v_k are kept as pairs, in their own arrays; every
// other constraint of the problem is a row of one step k (constraints.hpp):
//   g(x_k, v_k, u_k) = ax x_k + av v_k + au u_k + beta (v_k + s u_k)^2 / 2 - ub <= 0
// with beta = 1/|umin| for the continuous stopping distance of (6) and (9), 0
// otherwise. Each row gets a slack t = -g >= 0 and a multiplier lambda >= 0. The
// objective -J (trajectory_problem.hpp) is linear, so the Newton matrix of each
// step is Σ (lambda/t) ∇g ∇g^T + lambda ∇²g: positive definite in u_k thanks to
// the two bounds (3) on u_k, which is what the recursion pivots on (a 1x1 pivot
// per step). The iterates keep the dynamics exactly (states are re-simulated from
// the controls), so only the rows carry residuals.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "intman/constraints.hpp"
#include "intman/stopping_distance.hpp"
#include "intman/trajectory_solver.hpp"

namespace intman {
namespace {

// Convergence: rows met to kPrimalTol [m or m/s], the complementarity gap Σ λ t
// and the reduced gradient of the Lagrangian below SolverOptions'
// optimality_tolerance (1e-9 by default), relative to the objective and to
// the largest multiplier.
constexpr double kPrimalTol = 1e-10;
// The barrier target never falls below kBarrierFloor of the gap tolerance,
// shared by every slack-multiplier pair: the iteration converges to that
// point of the central path, whose gap meets the test ten times over. Without
// the floor the centring let the gap run to 1e-20 and below while the reduced
// gradient was still at 1e-8; the Newton systems (slack/multiplier ratios of
// 1e20) were then too ill-conditioned to shrink it, and the iteration wandered
// off the optimum until the iteration limit (issue 17: 4 in 1.2 million
// problems of unseen streams, where Ipopt is optimal).
constexpr double kBarrierFloor = 0.1;
// A gap this far above the objective's scale means the multipliers diverge,
// as they do on an infeasible problem: from then on the iteration looks for a
// certificate of that (infeasibility_bound in DoSolve), and accepts one whose
// bound on every plan's violation is kCertificateMargin times the bound on its
// own rounding.
constexpr double kCertificateGap = 1e6;
constexpr double kCertificateMargin = 100;
constexpr double kStepToBoundary = 0.995;
// A pivot regularization far below any barrier curvature that matters; it only
// keeps the recursion defined when neither bound of u_k is near.
constexpr double kPivotRegularization = 1e-13;
// Narrowest box kept for a bound pair (a terminal speed bound of zero).
constexpr double kMinBoxWidth = 1e-10;
// A rear-end instant between nodes joins when the plan breaks its tightened row
// by more than this (as in TrajectorySolver's generation for other solvers),
// with this slack beyond its violation and this multiplier; the rows already
// there are moved off their boundaries to at least the same values.
constexpr double kGenerationThreshold = 1e-9;
constexpr double kFreshSlack = 1e-3;
constexpr double kFreshMultiplier = 1e-6;
// Slacks start at max(-g, this) and multipliers at this / slack.
constexpr double kInitialSlack = 1.0;
// A row of (6) or (9) is left out when the reach envelope of the problem's
// other constraints meets it by this much [m] (see BuildRows).
constexpr double kImpliedSlack = 1e-6;
// A free tail shorter than this many steps is solved for, not cut (FindFreeTail).
constexpr int kMinFreeTailSteps = 4;

// Rows in structure-of-arrays form, with their slacks and multipliers.
struct Rows {
  std::vector<int> step;
  std::vector<double> ax, av, au, s, beta, ub;
  std::vector<double> t, lam;
  void Add(int k, double ax_, double av_, double au_, double s_, double beta_, double ub_,
           double t_ = 0.0, double lam_ = 0.0) {
    step.push_back(k);
    ax.push_back(ax_);
    av.push_back(av_);
    au.push_back(au_);
    s.push_back(s_);
    beta.push_back(beta_);
    ub.push_back(ub_);
    t.push_back(t_);
    lam.push_back(lam_);
  }
  void Append(const Rows& o, size_t r) {
    Add(o.step[r], o.ax[r], o.av[r], o.au[r], o.s[r], o.beta[r], o.ub[r], o.t[r], o.lam[r]);
  }
  size_t size() const { return step.size(); }
  void reserve(size_t m) {
    step.reserve(m);
    for (auto* a : {&ax, &av, &au, &s, &beta, &ub, &t, &lam}) a->reserve(m);
  }
  // Value of row r at a step's variables.
  double Value(size_t r, double x, double v, double u) const {
    const double w = v + s[r] * u;
    return ax[r] * x + av[r] * v + au[r] * u + 0.5 * beta[r] * w * w - ub[r];
  }
};

struct Stage {
  double h = 0.0;
  // Newton matrix of the step's variables (x, v, u), symmetric.
  double wxx = 0, wxv = 0, wxu = 0, wvv = 0, wvu = 0, wuu = 0;
  // Gradient of the step's variables in the linear recursion.
  double gx = 0, gv = 0, gu = 0;
  // Riccati data kept for the second (corrector) solve: the pivot, and the
  // feedback du = kx dx + kv dv + kf of the optimal step.
  double re = 1, inv_re = 1, kx = 0, kv = 0, kf = 0;
};

// The reduced gradient of a function Σ_k (sx_k x_k + sv_k v_k + su_k u_k) of
// the plan through the exact dynamics (2), by the adjoint recursion: with
// (ax, av) the function's gradient in the states of step k + 1,
//   d_k = su_k + h_k^2/2 ax + h_k av,  (ax, av) <- (sx_k + ax, sv_k + h_k ax + av).
// terms(k, sx, sv, su) gives step k's coefficients (k = N first, whose su is
// unused); visit(k, d_k) sees d_k from k = N-1 down to 0. The convergence test
// and the certificate of infeasibility both sweep with it.
template <class T, class Terms, class Visit>
void AdjointSweep(const std::vector<Stage>& st, size_t N, Terms&& terms, Visit&& visit) {
  T ax = 0, av = 0, su = 0;
  terms(N, ax, av, su);
  for (size_t kk = N; kk-- > 0;) {
    T sx = 0, sv = 0;
    su = 0;
    terms(kk, sx, sv, su);
    const T h = st[kk].h;
    visit(kk, su + h * h / 2 * ax + h * av);
    const T nx = sx + ax, nv = sv + h * ax + av;
    ax = nx;
    av = nv;
  }
}

// Rows sorted by step, with begin[k]..begin[k+1] the rows of step k.
void SortByStep(Rows& rows, std::vector<int>& begin, int n) {
  begin.assign(static_cast<size_t>(n) + 2, 0);
  for (int k : rows.step) ++begin[static_cast<size_t>(k) + 1];
  for (size_t k = 1; k < begin.size(); ++k) begin[k] += begin[k - 1];
  // Counting sort, stable: each row goes to the next free place of its step.
  std::vector<int> next(begin.begin(), begin.end() - 1);
  std::vector<size_t> where(rows.size());
  for (size_t r = 0; r < rows.size(); ++r)
    where[r] = static_cast<size_t>(next[static_cast<size_t>(rows.step[r])]++);
  std::vector<int> steps(rows.size());
  for (size_t r = 0; r < rows.size(); ++r) steps[where[r]] = rows.step[r];
  rows.step.swap(steps);
  std::vector<double> scratch(rows.size());
  for (auto* a :
       {&rows.ax, &rows.av, &rows.au, &rows.s, &rows.beta, &rows.ub, &rows.t, &rows.lam}) {
    for (size_t r = 0; r < a->size(); ++r) scratch[where[r]] = (*a)[r];
    a->swap(scratch);
  }
}

class InteriorPointSolver final : public TrajectorySolver {
 public:
  explicit InteriorPointSolver(SolverOptions options) : TrajectorySolver(options) {}
  std::string name() const override { return "ipm"; }

 protected:
  // The rear-end instants between nodes are generated inside the iteration
  // (see DoSolve), which then continues from where it was instead of restarting.
  bool GeneratesRearEndInstants() const override { return true; }
  SolveResult DoSolve(const TrajectoryProblem& problem) const override;
};

// Both bounds (3) of one variable z over the steps [first, last): the rows
// z_k - hi_k <= 0 (slack th, multiplier lh) and lo_k - z_k <= 0 (tl, ll),
// z = u (k = 0..N-1) or v (k = 1..N). They are the simplest rows there are, so
// each pass over them is one tight loop that reads z and its step dz once for
// both sides. The Newton system sees them only through w = lh/th + ll/tl (its
// curvature in z) and gnet (their term of the gradient).
struct BoundPair {
  size_t first = 0, last = 0;
  // Arrays over the steps, all in one allocation (storage).
  double *lo = nullptr, *hi = nullptr, *th = nullptr, *tl = nullptr, *lh = nullptr, *ll = nullptr,
         *dth = nullptr, *dtl = nullptr, *dlh = nullptr, *dll = nullptr, *rch = nullptr,
         *rcl = nullptr, *ith = nullptr, *itl = nullptr, *ilh = nullptr, *ill = nullptr,
         *w = nullptr, *gnet = nullptr;
  std::vector<double> storage;
  BoundPair() = default;
  BoundPair(const BoundPair&) = delete;  // the arrays point into its own storage
  BoundPair& operator=(const BoundPair&) = delete;
  void Init(size_t first_, size_t last_, size_t n) {
    first = first_;
    last = last_;
    storage.assign(18 * n, 0.0);
    double* p = storage.data();
    for (double** a : {&lo, &hi, &th, &tl, &lh, &ll, &dth, &dtl, &dlh, &dll, &rch, &rcl, &ith, &itl,
                       &ilh, &ill, &w, &gnet}) {
      *a = p;
      p += n;
    }
  }
  size_t rows() const { return 2 * (last - first); }
  // Reciprocals of the slacks and multipliers, w, and gnet of the predictor;
  // rc and gnet of the corrector (complementarity target σμ); the step.
  void Predictor(const double* z);
  void Corrector(const double* z, double target);
  // The directions from dz and the largest inverse step, at least inv_step.
  template <bool kCorrector>
  double Directions(const double* z, const double* dz, double inv_step);
  void Update(double alpha);
};

// The three elementwise passes over a pair of bounds, as kernels whose array
// arguments never overlap: restrict parameters let the compiler vectorize them.
void BoundsPredictorKernel(size_t first, size_t last, const double* __restrict z,
                           const double* __restrict lo, const double* __restrict hi,
                           const double* __restrict th, const double* __restrict tl,
                           const double* __restrict lh, const double* __restrict ll,
                           double* __restrict ith, double* __restrict itl, double* __restrict ilh,
                           double* __restrict ill, double* __restrict w, double* __restrict gnet) {
  for (size_t k = first; k < last; ++k) {
    ith[k] = 1.0 / th[k];
    itl[k] = 1.0 / tl[k];
    ilh[k] = 1.0 / lh[k];
    ill[k] = 1.0 / ll[k];
    w[k] = lh[k] * ith[k] + ll[k] * itl[k];
    gnet[k] = lh[k] * (z[k] - hi[k] + th[k]) * ith[k] - ll[k] * (lo[k] - z[k] + tl[k]) * itl[k];
  }
}

void BoundsCorrectorKernel(size_t first, size_t last, double target, const double* __restrict z,
                           const double* __restrict lo, const double* __restrict hi,
                           const double* __restrict th, const double* __restrict tl,
                           const double* __restrict lh, const double* __restrict ll,
                           const double* __restrict dth, const double* __restrict dtl,
                           const double* __restrict dlh, const double* __restrict dll,
                           const double* __restrict ith, const double* __restrict itl,
                           double* __restrict rch, double* __restrict rcl,
                           double* __restrict gnet) {
  for (size_t k = first; k < last; ++k) {
    rch[k] = lh[k] * th[k] + dth[k] * dlh[k] - target;
    rcl[k] = ll[k] * tl[k] + dtl[k] * dll[k] - target;
    gnet[k] = (lh[k] + (lh[k] * (z[k] - hi[k] + th[k]) - rch[k]) * ith[k]) -
              (ll[k] + (ll[k] * (lo[k] - z[k] + tl[k]) - rcl[k]) * itl[k]);
  }
}

void BoundsUpdateKernel(size_t first, size_t last, double alpha, double* __restrict th,
                        double* __restrict tl, double* __restrict lh, double* __restrict ll,
                        const double* __restrict dth, const double* __restrict dtl,
                        const double* __restrict dlh, const double* __restrict dll) {
  for (size_t k = first; k < last; ++k) {
    th[k] = std::max(th[k] + alpha * dth[k], 1e-3 * th[k]);
    tl[k] = std::max(tl[k] + alpha * dtl[k], 1e-3 * tl[k]);
    lh[k] = std::max(lh[k] + alpha * dlh[k], 1e-3 * lh[k]);
    ll[k] = std::max(ll[k] + alpha * dll[k], 1e-3 * ll[k]);
  }
}

// The directions of the rows' slacks and multipliers from dg (corrector: with
// the complementarity residual rc; predictor: rc = λ t) and the largest inverse
// step to their boundaries, at least `inv_step`. A curved row's slack moves as
// t + a dt - a^2 dq (see the update in DoSolve).
template <bool kCorrector>
double RowsDirectionsKernel(size_t m, double inv_step, const double* __restrict g,
                            const double* __restrict t, const double* __restrict lam,
                            const double* __restrict dg, const double* __restrict dq,
                            const double* __restrict rc, const double* __restrict inv_t,
                            const double* __restrict inv_lam, double* __restrict dt,
                            double* __restrict dlam) {
  for (size_t r = 0; r < m; ++r) {
    const double res = g[r] + t[r];
    const double dtr = -res - dg[r];
    const double dl = kCorrector ? (lam[r] * (dg[r] + res) - rc[r]) * inv_t[r]
                                 : lam[r] * (dg[r] + g[r]) * inv_t[r];
    dt[r] = dtr;
    dlam[r] = dl;
    double to_slack;
    if (dq[r] > 0) {
      // 1 / (positive root of t + a dt - a^2 dq), in the form without cancellation.
      const double sq = std::sqrt(dtr * dtr + 4 * dq[r] * t[r]);
      to_slack = dtr < 0 ? (sq - dtr) * 0.5 * inv_t[r] : 2 * dq[r] / (dtr + sq);
    } else {
      to_slack = -dtr * inv_t[r];
    }
    inv_step = std::max(inv_step, std::max(to_slack, -dl * inv_lam[r]));
  }
  return inv_step;
}

// The directions of a pair of bounds from dz (rows g = z - hi with dg = dz and
// g = lo - z with dg = -dz; predictor or corrector as in the rows' directions)
// and the largest inverse step to their boundaries, at least `inv_step`.
template <bool kCorrector>
double BoundsDirectionsKernel(size_t first, size_t last, double inv_step,
                              const double* __restrict z, const double* __restrict dz,
                              const double* __restrict lo, const double* __restrict hi,
                              const double* __restrict th, const double* __restrict tl,
                              const double* __restrict lh, const double* __restrict ll,
                              const double* __restrict rch, const double* __restrict rcl,
                              const double* __restrict ith, const double* __restrict itl,
                              const double* __restrict ilh, const double* __restrict ill,
                              double* __restrict dth, double* __restrict dtl,
                              double* __restrict dlh, double* __restrict dll) {
  for (size_t k = first; k < last; ++k) {
    const double gh = z[k] - hi[k], gl = lo[k] - z[k], d = dz[k];
    const double resh = gh + th[k], resl = gl + tl[k];
    const double dh = -resh - d, dl = -resl + d;
    const double mh =
        kCorrector ? (lh[k] * (d + resh) - rch[k]) * ith[k] : lh[k] * (d + gh) * ith[k];
    const double ml =
        kCorrector ? (ll[k] * (resl - d) - rcl[k]) * itl[k] : ll[k] * (gl - d) * itl[k];
    dth[k] = dh;
    dtl[k] = dl;
    dlh[k] = mh;
    dll[k] = ml;
    inv_step = std::max(inv_step, std::max(std::max(-dh * ith[k], -dl * itl[k]),
                                           std::max(-mh * ilh[k], -ml * ill[k])));
  }
  return inv_step;
}

void BoundPair::Predictor(const double* z) {
  BoundsPredictorKernel(first, last, z, lo, hi, th, tl, lh, ll, ith, itl, ilh, ill, w, gnet);
}
void BoundPair::Corrector(const double* z, double target) {
  BoundsCorrectorKernel(first, last, target, z, lo, hi, th, tl, lh, ll, dth, dtl, dlh, dll, ith,
                        itl, rch, rcl, gnet);
}
void BoundPair::Update(double alpha) {
  BoundsUpdateKernel(first, last, alpha, th, tl, lh, ll, dth, dtl, dlh, dll);
}
template <bool kCorrector>
double BoundPair::Directions(const double* z, const double* dz, double inv_step) {
  return BoundsDirectionsKernel<kCorrector>(first, last, inv_step, z, dz, lo, hi, th, tl, lh, ll,
                                            rch, rcl, ith, itl, ilh, ill, dth, dtl, dlh, dll);
}

// Builds the rows of the problem other than the bounds (3), tightened by its safety margin (as the
// Ipopt formulation of ipopt_tnlp.hpp does: the two solvers pose the same problem). The rear-end
// rows between nodes go to `pending`: they join the iteration only where its plan breaks them.
// Returns false when a row that no variable can change is violated.
// A rear-end instant between nodes, not yet among the rows: its two rows of (6)
// are x(t) <= x_ub and x(t) + v(t)^2 / (2|umin|) <= stop_ub, t in step `step`
// at offset s (tightened bounds).
struct PendingInstant {
  int step = 0;
  double s = 0.0, x_ub = 0.0, stop_ub = 0.0;
  bool x_joined = false, stop_joined = false;  // among the rows, or implied (BuildRows)
};

bool BuildRows(const TrajectoryProblem& p, Rows& rows, std::vector<PendingInstant>& pending) {
  const double beta = 1.0 / -p.robot.umin_mps2;
  const std::vector<ConstraintRow> posed = ProblemRows(p);
  Rows all;
  all.reserve(posed.size());
  // Rows that the reach envelope of the bounds (3) and the minimum wait
  // (trajectory_problem.hpp) already meets by kImpliedSlack are implied by those
  // constraints, which stay, and are left out: the feasible set, hence the
  // optimum, is the same. On the saved instances of (12) this leaves out a
  // third (h = 1 s) to a half (h = 0.1 s) of the rows of (6). The minimum wait
  // is one of the envelope's own constraints and always stays.
  const UpperEnvelope envelope(p);
  auto implied = [](double upper_bound_of_lhs, double rhs) {
    return upper_bound_of_lhs <= rhs - kImpliedSlack;
  };
  for (size_t r = 0; r < posed.size(); ++r) {
    const ConstraintRow& row = posed[r];
    const int k = row.point.step;
    const double s = row.point.offset_s;
    if (row.source == RowSource::kMinWait) {
      all.Add(k, 1, s, s * s / 2, s, 0, row.upper_m);
      continue;
    }
    const ReachEnvelope e = envelope.At(p.node_times[static_cast<size_t>(k)] + s);
    if (!row.point.at_node()) {
      // A rear-end instant between nodes: its position row and its stopping
      // row (ProblemRows gives them in that order) wait in `pending`.
      const ConstraintRow& stop = posed[++r];
      const bool x_implied = implied(e.x_max, row.upper_m);
      const bool stop_implied = implied(e.stop_max, stop.upper_m);
      if (!x_implied || !stop_implied)
        pending.push_back({k, s, row.upper_m, stop.upper_m, x_implied, stop_implied});
      continue;
    }
    switch (row.form) {
      case RowForm::kPosition:
        if (!implied(e.x_max, row.upper_m)) all.Add(k, 1, s, s * s / 2, s, 0, row.upper_m);
        break;
      case RowForm::kStopping:
        if (!implied(e.stop_max, row.upper_m)) all.Add(k, 1, s, s * s / 2, s, beta, row.upper_m);
        break;
      case RowForm::kAffine:
        if (!implied(e.x_max + std::max(row.slope_s, 0.0) * e.v_max, row.upper_m))
          all.Add(k, 1, row.slope_s, 0, 0, 0, row.upper_m);
        break;
    }
  }
  // Rows of step 0 that do not involve u_0 are data: check them and drop them.
  rows = Rows{};
  rows.reserve(all.size());
  for (size_t r = 0; r < all.size(); ++r) {
    if (all.step[r] == 0 && all.au[r] == 0 && (all.beta[r] == 0 || all.s[r] == 0)) {
      if (all.Value(r, p.start.x, p.start.v, 0.0) > 0) return false;
      continue;
    }
    rows.Append(all, r);
  }
  return true;
}

// The free tail (docs/design.md §4.4 objective in its Abel form, J = Σ w_k v_k + const
// with every w_k > 0): past the last node that still has a row, only the
// bounds (3) and the terminal speed bound are left, and there the speeds
//   V_k = min(v_K + umax (t_k - t_K), vmax, vT + |umin| (t_N - t_k))
// are the greatest of every feasible continuation from v_K, so they are its
// optimum. From t_K' >= t_K + vmax / umax on they do not depend on v_K at all:
// V_K' = min(vmax, vT + |umin| (t_N - t_K')) whatever the head does. The
// problem is then solved up to K' only, with v_K' <= V_K' and the weight of
// x_K' raised by what the tail adds to the objective per metre of x_K'
// (1 + c (t_N - t_K')); the head's optimum is the full optimum's (the head can
// always reach V_K', and its own objective is again a positive sum of speeds),
// and the tail follows V. Returns K', or N when there is no such tail.
struct FreeTail {
  int head_steps = 0;     // K'
  double speed_cap = 0;   // V_K' [m/s]
  double tail_speed = 0;  // vT: the (tightened) terminal speed bound, or vmax
};

FreeTail FindFreeTail(const TrajectoryProblem& p, const Rows& rows,
                      const std::vector<PendingInstant>& pending) {
  const int n = p.num_steps();
  const double vmax = p.robot.vmax_mps, umax = p.robot.umax_mps2, umin = p.robot.umin_mps2;
  FreeTail tail;
  tail.head_steps = n;
  tail.tail_speed = vmax;
  if (p.terminal_speed_max_mps)
    tail.tail_speed = std::clamp(*p.terminal_speed_max_mps - p.safety_margin_m, 0.0, vmax);
  if (!(umax > 0) || !(umin < 0) || p.start.v > vmax) return tail;
  // K: the last node with a row (a row inside step k, which reads u_k, needs node k + 1).
  int last = 0;
  for (size_t r = 0; r < rows.size(); ++r) {
    const bool reads_u = rows.au[r] != 0 || (rows.beta[r] != 0 && rows.s[r] != 0);
    last = std::max(last, rows.step[r] + (reads_u ? 1 : 0));
  }
  for (const PendingInstant& q : pending)
    if (!q.x_joined || !q.stop_joined) last = std::max(last, q.step + 1);
  int k_head = last;
  const double t_free = p.node_times[static_cast<size_t>(last)] + vmax / umax;
  while (k_head < n && p.node_times[static_cast<size_t>(k_head)] < t_free - 1e-9) ++k_head;
  if (n - k_head < kMinFreeTailSteps) return tail;
  tail.head_steps = k_head;
  tail.speed_cap =
      std::min(vmax, tail.tail_speed +
                         -umin * (p.node_times.back() - p.node_times[static_cast<size_t>(k_head)]));
  return tail;
}

// The controls of the tail's greatest speeds V (see FindFreeTail) from v_K' = v_start.
std::vector<double> FreeTailControls(const TrajectoryProblem& p, const FreeTail& tail,
                                     double v_start) {
  const double vmax = p.robot.vmax_mps, umax = p.robot.umax_mps2, umin = p.robot.umin_mps2;
  const double t_end = p.node_times.back();
  std::vector<double> u;
  double v = v_start;
  for (auto k = static_cast<size_t>(tail.head_steps); k + 1 < p.node_times.size(); ++k) {
    const double h = p.node_times[k + 1] - p.node_times[k];
    const double cap = tail.tail_speed + -umin * (t_end - p.node_times[k + 1]);
    u.push_back(std::clamp((std::min({v + umax * h, vmax, cap}) - v) / h, umin, umax));
    v += h * u.back();
  }
  return u;
}

// Evidence of infeasibility for an iteration that failed: grid braking from the
// start, u_k = max(umin, -v_k / h_k), gives the least x(t) and v(t) at every
// instant of every plan that keeps the bounds (3) (x_k + s v_k + s^2/2 u_k and
// v_k + s u_k grow with x_k, v_k, and u_k >= max(umin, -v_k / h_k)). Every row is
// x(t) + c v(t) (c >= 0) or x(t) + v(t)^2 / (2|umin|) at some instant, so it
// grows with x(t) and v(t), and so does the terminal speed bound: braking meets
// them all if any plan does, and when it breaks one, every plan breaks it. The
// problems Ipopt calls infeasible are so by 1e-10 m and less, so braking is
// simulated in extended precision and its violation must exceed a bound on
// its own rounding kCertificateMargin times over. Returns what breaks worst
// (or the terminal speed bound), or "".
std::string BrakingProof(const TrajectoryProblem& p, const Rows& rows,
                         const std::vector<PendingInstant>& pending) {
  using E = long double;
  const size_t n = p.node_times.size() - 1;
  const E umin = p.robot.umin_mps2, beta = 1 / -umin;
  std::vector<E> x(n + 1), v(n + 1), u(n + 1, 0);
  x[0] = p.start.x;
  v[0] = std::max(p.start.v, 0.0);
  // The largest |x|, |v|, |u| and partial sums along the way, for the rounding.
  E xs = std::abs(x[0]), vs = v[0], us = 0;
  for (size_t k = 0; k < n; ++k) {
    const E h = E(p.node_times[k + 1]) - p.node_times[k];
    u[k] = std::max(umin, -v[k] / h);
    x[k + 1] = x[k] + h * v[k] + h * h * u[k] / 2;
    v[k + 1] = std::max(v[k] + h * u[k], E(0));
    xs = std::max({xs, std::abs(x[k + 1]), std::abs(x[k]) + h * v[k] + h * h * std::abs(u[k])});
    vs = std::max(vs, v[k] + h * std::abs(u[k]));
    us = std::max(us, std::abs(u[k]));
  }
  // Every quantity carries a relative error of a few ε per operation, over
  // chains n steps long: generous on purpose.
  const E tolerance =
      kCertificateMargin * 16 * (static_cast<E>(n) + 1) * std::numeric_limits<E>::epsilon();
  // The worst row that braking breaks, as its violation and what it is.
  E worst = 0;
  std::string what;
  char buf[200];
  auto breaks = [&](E value, E magnitude) {
    return value > tolerance * magnitude && value > worst;
  };
  for (size_t r = 0; r < rows.size(); ++r) {
    const double s = rows.s[r];
    // Only rows of the two forms above (all that BuildRows and generation pose).
    const bool at_instant = rows.av[r] == s && rows.au[r] == s * s / 2;
    const bool at_node = s == 0 && rows.au[r] == 0 && rows.av[r] >= 0;
    if (rows.ax[r] != 1 || rows.beta[r] < 0 || !(at_instant || at_node)) continue;
    const auto k = static_cast<size_t>(rows.step[r]);
    const E w = v[k] + s * u[k];
    const E value =
        x[k] + rows.av[r] * v[k] + rows.au[r] * u[k] + E(0.5) * rows.beta[r] * w * w - rows.ub[r];
    const E ws = vs + std::abs(s) * us;
    if (breaks(value, xs + rows.av[r] * vs + rows.au[r] * us + E(0.5) * rows.beta[r] * ws * ws +
                          std::abs(rows.ub[r]))) {
      worst = value;
      std::snprintf(buf, sizeof buf,
                    "braking at umin from the start breaks a row at t = %.9g s by %.3g m",
                    p.node_times[k] + s, static_cast<double>(value));
      what = buf;
    }
  }
  for (const PendingInstant& q : pending) {
    const auto k = static_cast<size_t>(q.step);
    const E qs = q.s;
    const E xt = x[k] + qs * v[k] + qs * qs / 2 * u[k], vt = v[k] + qs * u[k];
    const E ws = vs + qs * us;
    const E magnitude = xs + qs * vs + qs * qs / 2 * us + beta / 2 * ws * ws +
                        std::max(std::abs(q.x_ub), std::abs(q.stop_ub));
    const E value = std::max(xt - q.x_ub, xt + beta / 2 * vt * vt - q.stop_ub);
    if (breaks(value, magnitude)) {
      worst = value;
      std::snprintf(buf, sizeof buf,
                    "braking at umin from the start breaks rear-end safety (6) at t = %.9g s by "
                    "%.3g m",
                    p.node_times[k] + q.s, static_cast<double>(value));
      what = buf;
    }
  }
  if (p.terminal_speed_max_mps) {
    const E bound =
        std::clamp(*p.terminal_speed_max_mps - p.safety_margin_m, 0.0, p.robot.vmax_mps);
    // m/s, not m: reported first, whatever the rows say.
    if (v[n] - bound > tolerance * (vs + bound)) {
      std::snprintf(buf, sizeof buf,
                    "braking at umin from the start ends at %.9g m/s, above the terminal speed "
                    "bound %.9g m/s",
                    static_cast<double>(v[n]), static_cast<double>(bound));
      return buf;
    }
  }
  return what;
}

// The result of an iteration that failed (what: why), kept out of the
// iteration's code: infeasible when BrakingProof proves it.
[[gnu::cold, gnu::noinline]] SolveResult FailedIteration(const TrajectoryProblem& p,
                                                         const Rows& rows,
                                                         const std::vector<PendingInstant>& pending,
                                                         SolveStatus status, int it,
                                                         const char* what) {
  SolveResult result;
  result.iterations = it;
  const std::string proof = BrakingProof(p, rows, pending);
  if (!proof.empty()) {
    result.status = SolveStatus::kInfeasible;
    result.message = "interior point: infeasible: " + proof + " (" + what + ")";
  } else {
    result.status = status;
    result.message = std::string("interior point: ") + what;
  }
  return result;
}

// A non-finite value, where it first appeared.
[[gnu::cold, gnu::noinline]] SolveResult NonFinite(const TrajectoryProblem& p, const Rows& rows,
                                                   const std::vector<PendingInstant>& pending,
                                                   int it, const char* quantity, double value) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s is %g at iteration %d", quantity, value, it);
  return FailedIteration(p, rows, pending, SolveStatus::kNumericalError, it, buf);
}

// Proven infeasible by the multipliers (see infeasibility_bound in DoSolve).
[[gnu::cold, gnu::noinline]] SolveResult CertifiedInfeasible(int it, double bound, double error) {
  SolveResult result;
  result.status = SolveStatus::kInfeasible;
  result.iterations = it;
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "interior point: infeasible: dual certificate at iteration %d (every plan breaks "
                "the rows weighted by the multipliers by %.3g m on average, rounding at most "
                "%.2g m)",
                it, bound, error);
  result.message = buf;
  return result;
}

[[gnu::cold, gnu::noinline]] SolveResult IterationLimit(const TrajectoryProblem& p,
                                                        const Rows& rows,
                                                        const std::vector<PendingInstant>& pending,
                                                        int it, double rp, double gap,
                                                        double dual) {
  // Not a proof of anything by itself: infeasibility needs evidence.
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "stopped at the iteration limit, %d iterations (primal %.2e, gap %.2e, dual %.2e)",
                it, rp, gap, dual);
  return FailedIteration(p, rows, pending, SolveStatus::kFailed, it, buf);
}

// A problem with no row left but the bounds (3) and the terminal speed bound
// (every row of (6) and (9) implied, no minimum wait): the greatest speeds of
// FindFreeTail from the start are its optimum (they bound every feasible plan's
// speeds node by node, and J grows with each of them). There is no interior-point
// iteration to run: without a row it would only chase the bounds' own barrier.
// When even they end above the terminal speed bound, braking at umin from the
// start does too, which proves the problem infeasible.
SolveResult SolveBoundsOnly(const TrajectoryProblem& p) {
  FreeTail all;
  all.head_steps = 0;
  all.tail_speed = p.robot.vmax_mps;
  if (p.terminal_speed_max_mps)
    all.tail_speed =
        std::clamp(*p.terminal_speed_max_mps - p.safety_margin_m, 0.0, p.robot.vmax_mps);
  SolveResult result;
  std::vector<double> u = FreeTailControls(p, all, p.start.v);
  double v = p.start.v;
  for (size_t k = 0; k < u.size(); ++k) v += (p.node_times[k + 1] - p.node_times[k]) * u[k];
  if (p.terminal_speed_max_mps && v > all.tail_speed + 1e-9) {
    result.status = SolveStatus::kInfeasible;
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "interior point: braking at umin from the start ends at %.9g m/s, above the "
                  "terminal speed bound %.9g m/s",
                  v, all.tail_speed);
    result.message = buf;
    return result;
  }
  result.status = SolveStatus::kOptimal;
  result.message = "no row but the bounds: the greatest speeds";
  result.trajectory = Trajectory::FromControls(p.node_times, p.start, std::move(u));
  return result;
}

SolveResult InteriorPointSolver::DoSolve(const TrajectoryProblem& p) const {
  SolveResult result;
  Rows rows;
  std::vector<PendingInstant> pending;
  if (!BuildRows(p, rows, pending)) {
    result.status = SolveStatus::kInfeasible;
    result.message = "the start state violates a constraint of the first step";
    return result;
  }
  if (rows.size() == 0 && pending.empty()) return SolveBoundsOnly(p);
  const FreeTail tail = FindFreeTail(p, rows, pending);
  const int n = tail.head_steps;  // the steps solved for
  const auto N = static_cast<size_t>(n);
  const bool cut = n < p.num_steps();
  std::vector<int> begin;
  SortByStep(rows, begin, n);

  std::vector<Stage> st(N + 1);
  for (size_t k = 0; k < N; ++k) st[k].h = p.node_times[k + 1] - p.node_times[k];

  // Objective f = -J, linear: f = -(x_N - x_0) - c Σ (h x_k + h^2 v_k / 2 + h^3 u_k / 6).
  const double c = p.tie_break_weight / p.horizon_s();
  std::vector<double> fx(N + 1, 0.0), fv(N + 1, 0.0), fu(N + 1, 0.0);
  for (size_t k = 0; k < N; ++k) {
    const double h = st[k].h;
    fx[k] = -c * h;
    fv[k] = -c * h * h / 2;
    fu[k] = -c * h * h * h / 6;
  }
  // x_N, or with a free tail x_K' and all the tail adds per metre of it.
  fx[N] = cut ? -(1.0 + c * (p.node_times.back() - p.node_times[N])) : -1.0;

  // Bounds (3).
  const double umin = p.robot.umin_mps2, umax = p.robot.umax_mps2, vmax = p.robot.vmax_mps;
  BoundPair ub, vb;  // on u_k, k = 0..N-1, and on v_k, k = 1..N
  ub.Init(0, N, N + 1);
  vb.Init(1, N + 1, N + 1);
  for (size_t k = 0; k <= N; ++k) {
    ub.lo[k] = umin;
    ub.hi[k] = umax;
    vb.lo[k] = 0.0;
    vb.hi[k] = vmax;
  }
  if (cut)
    vb.hi[N] = std::max(tail.speed_cap, kMinBoxWidth);
  else if (p.terminal_speed_max_mps)
    vb.hi[N] = std::max(tail.tail_speed, kMinBoxWidth);
  const size_t m_boxes = ub.rows() + vb.rows();
  // With a free tail: what the tail adds to J beyond its term in x_K', for the
  // tail that leaves K' at V_K' (from x = 0): x_N - x_K' + c ∫ (x - x_K') dt.
  double tail_objective = 0.0;
  if (cut) {
    const std::vector<double> tail_u = FreeTailControls(p, tail, tail.speed_cap);
    double xt = 0.0, vt = tail.speed_cap;
    for (size_t j = 0; j < tail_u.size(); ++j) {
      const double h = p.node_times[N + j + 1] - p.node_times[N + j], uk = tail_u[j];
      tail_objective += c * (h * xt + h * h * vt / 2 + h * h * h * uk / 6);
      xt += h * vt + h * h * uk / 2;
      vt += h * uk;
    }
    tail_objective += xt;
  }

  // Primal iterate: controls and the states they produce. u has one more entry,
  // u_N = 0, so that rows of node N (whose u coefficients are zero) read u[k]
  // like every other row.
  std::vector<double> x(N + 1), v(N + 1), u(N + 1, 0.0);
  std::vector<double> dx(N + 1), dv(N + 1), du(N + 1, 0.0);  // the Newton step
  auto simulate = [&]() {
    x[0] = p.start.x;
    v[0] = p.start.v;
    for (size_t k = 0; k < N; ++k) {
      const double h = st[k].h;
      x[k + 1] = x[k] + h * v[k] + h * h * u[k] / 2;
      v[k + 1] = v[k] + h * u[k];
    }
  };
  // Start: coast, clipped so that the speed stays inside (3).
  {
    double vk = p.start.v;
    for (size_t k = 0; k < N; ++k) {
      const double h = st[k].h;
      const double lo = std::max(umin, -vk / h), hi = std::min(umax, (vmax - vk) / h);
      u[k] = std::clamp(0.0, std::min(lo, hi), std::max(lo, hi));
      vk += h * u[k];
    }
  }
  simulate();
  // Calls fn(bounds, z, dz) for the bounds on u and on v.
  auto both_bounds = [&](auto&& fn) {
    fn(ub, u.data(), du.data());
    fn(vb, v.data(), dv.data());
  };

  // Per-row work arrays: value g, gradient (ax, gv, gu) at the iterate, the
  // Newton direction's dg and exact second-order term dq, and the steps.
  // inv_t and inv_lam hold the reciprocals of the slacks and multipliers,
  // computed once per iteration.
  std::vector<double> g, gv, gu, dg, dq, dt, dlam, rc, ltil, inv_t, inv_lam;
  auto resize = [&]() {
    const size_t m = rows.size();
    for (auto* a : {&g, &gv, &gu, &dg, &dq, &dt, &dlam, &rc, &ltil, &inv_t, &inv_lam}) a->resize(m);
  };
  auto eval_rows = [&]() {
    const size_t m = rows.size();
    for (size_t r = 0; r < m; ++r) {
      const auto k = static_cast<size_t>(rows.step[r]);
      const double w = v[k] + rows.s[r] * u[k];
      const double bw = rows.beta[r] * w;
      g[r] = rows.ax[r] * x[k] + rows.av[r] * v[k] + rows.au[r] * u[k] + 0.5 * bw * w - rows.ub[r];
      gv[r] = rows.av[r] + bw;
      gu[r] = rows.au[r] + bw * rows.s[r];
    }
  };
  resize();
  eval_rows();
  for (size_t r = 0; r < rows.size(); ++r) {
    rows.t[r] = std::max(-g[r], kInitialSlack);
    rows.lam[r] = kInitialSlack / rows.t[r];
  }
  both_bounds([](BoundPair& b, const double* z, const double*) {
    for (size_t k = b.first; k < b.last; ++k) {
      b.th[k] = std::max(b.hi[k] - z[k], kInitialSlack);
      b.lh[k] = kInitialSlack / b.th[k];
      b.tl[k] = std::max(z[k] - b.lo[k], kInitialSlack);
      b.ll[k] = kInitialSlack / b.tl[k];
    }
  });

  // Solves the Newton system whose gradient is ∇f + Σ ∇g ltil (the matrix is
  // formed and factored when factor is true, and reused by the corrector).
  auto newton = [&](bool factor) {
    const double* lam = rows.lam.data();
    // Newton matrix (when factoring) and gradient of step k's variables.
    auto assemble = [&](size_t k) {
      Stage& S = st[k];
      // The bounds' arrays are zero outside their steps (u_N, v_0).
      double sgx = fx[k], sgv = fv[k] + vb.gnet[k];
      double sgu = fu[k] + ub.gnet[k];
      double wxx = 0, wxv = 0, wxu = 0, wvv = 0, wvu = 0, wuu = 0;
      if (factor) {
        wuu = ub.w[k];
        wvv = vb.w[k];
      }
      for (int ri = begin[k]; ri < begin[k + 1]; ++ri) {
        const auto r = static_cast<size_t>(ri);
        const double ax = rows.ax[r], av = gv[r], au = gu[r], l = ltil[r];
        sgx += ax * l;
        sgv += av * l;
        sgu += au * l;
        if (factor) {
          const double d = lam[r] * inv_t[r];
          const double dax = d * ax, dav = d * av;
          wxx += dax * ax;
          wxv += dax * av;
          wxu += dax * au;
          wvv += dav * av;
          wvu += dav * au;
          wuu += d * au * au;
          const double b = lam[r] * rows.beta[r], s = rows.s[r];  // λ ∇²g
          wvv += b;
          wvu += b * s;
          wuu += b * s * s;
        }
      }
      S.gx = sgx;
      S.gv = sgv;
      S.gu = sgu;
      if (factor) S.wxx = wxx, S.wxv = wxv, S.wxu = wxu, S.wvv = wvv, S.wvu = wvu, S.wuu = wuu;
    };
    // Backward recursion: P (value Hessian), p (value gradient) of the states.
    // With the feedback du = kx dx + kv dv + kf, the closed loop of a step is
    //   [dx; dv]' = Acl [dx; dv] + B kf,  Acl = [1 + h2 kx, h + h2 kv; h kx, 1 + h kv],
    // and p follows p <- Acl^T p + (g_s + K^T g_u): both recursions then carry
    // one 2x2 product from step to step, the shortest chain there is. One loop
    // does the assembly and both recursions, so that the processor overlaps the
    // two serial chains with each other and with the assembly.
    assemble(N);
    double pxx = st[N].wxx, pxv = st[N].wxv, pvv = st[N].wvv;
    double px = st[N].gx, pv = st[N].gv;
    for (size_t kk = N; kk-- > 0;) {
      assemble(kk);
      Stage& S = st[kk];
      const double h = S.h, h2 = h * h / 2;
      if (factor) {
        const double pb1 = pxx * h2 + pxv * h, pb2 = pxv * h2 + pvv * h;  // P B
        S.re = S.wuu + h2 * pb1 + h * pb2 + kPivotRegularization;
        const double sex = S.wxu + pb1;
        const double sev = S.wvu + pb1 * h + pb2;
        // Qe = Q + A^T P A, then P <- Qe - Se^T Se / Re.
        const double qxx = S.wxx + pxx;
        const double qxv = S.wxv + pxx * h + pxv;
        const double qvv = S.wvv + pxx * h * h + 2 * pxv * h + pvv;
        S.inv_re = 1.0 / S.re;
        S.kx = -sex * S.inv_re;
        S.kv = -sev * S.inv_re;
        pxx = qxx + sex * S.kx;
        pxv = qxv + sex * S.kv;
        pvv = qvv + sev * S.kv;
      }
      const double a11 = 1 + h2 * S.kx, a12 = h + h2 * S.kv, a21 = h * S.kx, a22 = 1 + h * S.kv;
      const double bx = S.gx + S.kx * S.gu, bv = S.gv + S.kv * S.gu;
      S.kf = -(S.gu + h2 * px + h * pv) * S.inv_re;
      const double npx = a11 * px + a21 * pv + bx;
      pv = a12 * px + a22 * pv + bv;
      px = npx;
    }
    // Forward: the states' step, the controls' (du = kx dx + kv dv + kf) and
    // each row's change, step by step in one loop.
    auto row_changes = [&](size_t k) {
      for (int ri = begin[k]; ri < begin[k + 1]; ++ri) {
        const auto r = static_cast<size_t>(ri);
        dg[r] = rows.ax[r] * dx[k] + gv[r] * dv[k] + gu[r] * du[k];
        const double dw = dv[k] + rows.s[r] * du[k];
        dq[r] = 0.5 * rows.beta[r] * dw * dw;  // g(z + a dz) = g + a dg + a^2 dq, exactly
      }
    };
    dx[0] = dv[0] = 0.0;
    for (size_t k = 0; k < N; ++k) {
      const Stage& S = st[k];
      du[k] = S.kx * dx[k] + S.kv * dv[k] + S.kf;
      row_changes(k);
      const double h = S.h, h2 = h * h / 2;
      const double a11 = 1 + h2 * S.kx, a12 = h + h2 * S.kv, a21 = h * S.kx, a22 = 1 + h * S.kv;
      dx[k + 1] = a11 * dx[k] + a12 * dv[k] + h2 * S.kf;
      dv[k + 1] = a21 * dx[k] + a22 * dv[k] + h * S.kf;
    }
    row_changes(N);  // du_N = 0
  };
  // The directions of slacks and multipliers (the corrector's for
  // std::true_type, the predictor's for std::false_type), and the largest step
  // a <= 1 that keeps every slack and multiplier positive. It is found as
  // 1 / max(1, largest inverse step): with the reciprocals of t and λ computed
  // once per iteration this needs no division per row.
  auto directions = [&](auto corrector_tag) {
    constexpr bool kCorrector = decltype(corrector_tag)::value;
    double inv_step = RowsDirectionsKernel<kCorrector>(
        rows.size(), 1.0, g.data(), rows.t.data(), rows.lam.data(), dg.data(), dq.data(), rc.data(),
        inv_t.data(), inv_lam.data(), dt.data(), dlam.data());
    both_bounds([&](BoundPair& b, const double* z, const double* dz) {
      inv_step = b.Directions<kCorrector>(z, dz, inv_step);
    });
    return 1.0 / inv_step;
  };
  // Rear-end instants between nodes that the converged iterate breaks join the
  // rows, and the iteration goes on. The other rows sit at their boundaries by
  // then and would block any step that moves them, so they are re-centred.
  const double beta = 1.0 / -umin;
  auto generate = [&]() {
    bool added = false;
    for (PendingInstant& q : pending) {
      const auto k = static_cast<size_t>(q.step);
      const double s = q.s;
      const double xt = x[k] + s * v[k] + s * s / 2 * u[k], vt = v[k] + s * u[k];
      // A fresh row starts inside its own barrier, past its violation.
      if (!q.x_joined && xt - q.x_ub > kGenerationThreshold) {
        rows.Add(q.step, 1, s, s * s / 2, s, 0, q.x_ub, kFreshSlack, kFreshMultiplier);
        q.x_joined = added = true;
      }
      const double stop_value = xt + 0.5 * beta * vt * vt - q.stop_ub;
      if (!q.stop_joined && stop_value > kGenerationThreshold) {
        rows.Add(q.step, 1, s, s * s / 2, s, beta, q.stop_ub, kFreshSlack, kFreshMultiplier);
        q.stop_joined = added = true;
      }
    }
    if (!added) return false;
    {
      for (size_t r = 0; r < rows.size(); ++r) {
        rows.t[r] = std::max(rows.t[r], kFreshSlack);
        rows.lam[r] = std::max(rows.lam[r], kFreshMultiplier);
      }
      both_bounds([](BoundPair& b, const double*, const double*) {
        for (size_t k = b.first; k < b.last; ++k) {
          b.th[k] = std::max(b.th[k], kFreshSlack);
          b.tl[k] = std::max(b.tl[k], kFreshSlack);
          b.lh[k] = std::max(b.lh[k], kFreshMultiplier);
          b.ll[k] = std::max(b.ll[k], kFreshMultiplier);
        }
      });
    }
    SortByStep(rows, begin, n);
    resize();
    eval_rows();
    return true;
  };

  // A dual (Farkas) certificate of infeasibility from the multipliers, which
  // grow without bound on an infeasible problem. With the rows' λ >= 0 and the
  // speed bounds' multipliers, normalized to sum 1, let
  //   φ(u) = Σ λ_r g_r(z(u)) + Σ_k (λ_hi,k (v_k - hi_k) + λ_lo,k (lo_k - v_k)).
  // Every feasible plan has φ <= 0. φ is convex in u
  // (the rows are convex, the states affine in u), so over the box of u
  //   min φ >= φ(u) + Σ_k min(d_k (umin - u_k), d_k (umax - u_k)),  d = ∇_u φ,
  // and a positive bound proves that no plan exists. The problems Ipopt calls
  // infeasible are so by 1e-10 m and less, far below the rounding of the plan's
  // positions in double (tens of metres), so the bound is evaluated in extended
  // precision, from the controls (exact data) on, with a bound on its own
  // rounding: it proves infeasibility when it exceeds that error bound
  // kCertificateMargin times over.
  struct Certificate {
    double bound = 0.0, error = 0.0;
  };
  auto infeasibility_bound = [&]() {
    using E = long double;
    Certificate cert;
    const size_t m = rows.size();
    E scale = 0;
    for (size_t r = 0; r < m; ++r) scale += rows.lam[r];
    for (size_t k = vb.first; k < vb.last; ++k) scale += E(vb.lh[k]) + vb.ll[k];
    if (!(scale > 0) || !std::isfinite(scale)) return cert;
    const E w = 1 / scale;
    std::vector<E> xe(N + 1), ve(N + 1), gve(m), gue(m);
    xe[0] = p.start.x;
    ve[0] = p.start.v;
    for (size_t k = 0; k < N; ++k) {
      const E h = st[k].h;
      xe[k + 1] = xe[k] + h * ve[k] + h * h * u[k] / 2;
      ve[k + 1] = ve[k] + h * u[k];
    }
    // phi and the sum of the magnitudes of its terms (for its rounding).
    E phi = 0, magnitude = 0;
    for (size_t r = 0; r < m; ++r) {
      const auto k = static_cast<size_t>(rows.step[r]);
      const E wt = ve[k] + E(rows.s[r]) * u[k];
      const E ax = rows.ax[r] * xe[k], av = rows.av[r] * ve[k], au = E(rows.au[r]) * u[k];
      const E q = E(0.5) * rows.beta[r] * wt * wt;
      gve[r] = rows.av[r] + rows.beta[r] * wt;
      gue[r] = rows.au[r] + rows.beta[r] * wt * rows.s[r];
      const E wl = w * rows.lam[r];
      phi += wl * (ax + av + au + q - rows.ub[r]);
      magnitude += wl * (std::abs(ax) + std::abs(av) + std::abs(au) + q + std::abs(rows.ub[r]));
    }
    for (size_t k = vb.first; k < vb.last; ++k) {
      phi += w * (vb.lh[k] * (ve[k] - vb.hi[k]) + vb.ll[k] * (vb.lo[k] - ve[k]));
      magnitude += w * (vb.lh[k] + vb.ll[k]) * (std::abs(ve[k]) + vb.hi[k] + std::abs(vb.lo[k]));
    }
    E bound = phi, d_magnitude = 0;
    AdjointSweep<E>(
        st, N,
        [&](size_t k, E& sx, E& sv, E& su) {
          sv = w * (E(vb.lh[k]) - vb.ll[k]);
          for (int ri = begin[k]; ri < begin[k + 1]; ++ri) {
            const auto r = static_cast<size_t>(ri);
            const E wl = w * rows.lam[r];
            sx += rows.ax[r] * wl;
            sv += gve[r] * wl;
            su += gue[r] * wl;
          }
        },
        [&](size_t k, E d) {
          bound += std::min(d * (E(ub.lo[k]) - u[k]), d * (E(ub.hi[k]) - u[k]));
          d_magnitude += std::abs(d) * (ub.hi[k] - ub.lo[k]);
        });
    // Each term carries a relative error of a few ε per operation; the chains
    // of the states and the sweep are N long. Generous on purpose.
    const E eps = std::numeric_limits<E>::epsilon();
    const E error = 16 * (static_cast<E>(N) + 1) * eps * (magnitude + d_magnitude);
    if (!std::isfinite(bound) || !std::isfinite(error)) return cert;
    cert.bound = static_cast<double>(bound);
    cert.error = static_cast<double>(error);
    return cert;
  };

  const double optimality_tol = options().optimality_tolerance;
  int it = 0;
  double last_dual = 0.0;
  for (;; ++it) {
    const size_t m = rows.size();
    const double m_all = static_cast<double>(m + m_boxes);
    // Convergence test.
    double rp = 0.0, gap = 0.0;
    {
      double r4[4] = {0, 0, 0, 0}, s4[4] = {0, 0, 0, 0};
      for (size_t r = 0; r < m; ++r) {
        r4[r & 3] = std::max(r4[r & 3], std::abs(g[r] + rows.t[r]));
        s4[r & 3] += rows.lam[r] * rows.t[r];
      }
      rp = std::max(std::max(r4[0], r4[1]), std::max(r4[2], r4[3]));
      gap = (s4[0] + s4[1]) + (s4[2] + s4[3]);
    }
    both_bounds([&](const BoundPair& b, const double* z, const double*) {
      for (size_t k = b.first; k < b.last; ++k) {
        rp = std::max(
            rp, std::max(std::abs(z[k] - b.hi[k] + b.th[k]), std::abs(b.lo[k] - z[k] + b.tl[k])));
        gap += b.lh[k] * b.th[k] + b.ll[k] * b.tl[k];
      }
    });
    // f at the iterate, for the relative tests; with a free tail, the f of the
    // whole problem (the tail's own part is a constant), so that the tests
    // are those of the problem as posed.
    double f = 0.0;
    for (size_t k = 0; k <= N; ++k) f += fx[k] * x[k] + fv[k] * v[k] + fu[k] * u[k];
    const double rel = 1.0 + std::abs(f - tail_objective);
    if (rp <= kPrimalTol && gap <= optimality_tol * rel) {
      // Reduced gradient of f + Σ λ g through the dynamics.
      double dual = 0.0;
      AdjointSweep<double>(
          st, N,
          [&](size_t k, double& sx, double& sv, double& su) {
            // The bounds' arrays are zero outside their steps (u_N, v_0).
            sx = fx[k];
            sv = fv[k] + vb.lh[k] - vb.ll[k];
            su = fu[k] + ub.lh[k] - ub.ll[k];
            for (int ri = begin[k]; ri < begin[k + 1]; ++ri) {
              const auto r = static_cast<size_t>(ri);
              sx += rows.ax[r] * rows.lam[r];
              sv += gv[r] * rows.lam[r];
              su += gu[r] * rows.lam[r];
            }
          },
          [&](size_t, double d) { dual = std::max(dual, std::abs(d)); });
      // The reduced gradient sums multipliers of every row behind a step, so its
      // rounding grows with them.
      double lam_max = 0.0;
      for (size_t r = 0; r < m; ++r) lam_max = std::max(lam_max, rows.lam[r]);
      both_bounds([&](const BoundPair& b, const double*, const double*) {
        for (size_t k = b.first; k < b.last; ++k)
          lam_max = std::max(lam_max, std::max(b.lh[k], b.ll[k]));
      });
      last_dual = dual;
      if (dual <= optimality_tol * (1.0 + lam_max)) {
        if (!generate()) break;
        continue;
      }
    }
    // Multipliers this large mean no optimum is near: look for a proof of
    // infeasibility before they overflow.
    if (gap > kCertificateGap * rel) [[unlikely]] {
      const Certificate cert = infeasibility_bound();
      if (cert.bound > kCertificateMargin * cert.error && cert.error > 0) [[unlikely]]
        return CertifiedInfeasible(it, cert.bound, cert.error);
    }
    // f sums every state and control (0 * NaN is NaN), the gap every slack and
    // multiplier: a non-finite value in the iterate shows in one of them.
    if (!std::isfinite(f)) [[unlikely]]
      return NonFinite(p, rows, pending, it, "objective (the plan's states or controls)", f);
    if (!std::isfinite(gap)) [[unlikely]]
      return NonFinite(p, rows, pending, it, "complementarity gap", gap);
    if (!std::isfinite(rp)) [[unlikely]]
      return NonFinite(p, rows, pending, it, "primal residual", rp);
    if (it >= options().max_iterations) [[unlikely]]
      return IterationLimit(p, rows, pending, it, rp, gap, last_dual);
    const double mu = gap / m_all;
    const double* t = rows.t.data();
    const double* lam = rows.lam.data();

    // Predictor (affine scaling): ltil = λ (g + t) / t.
    for (size_t r = 0; r < m; ++r) {
      inv_t[r] = 1.0 / t[r];
      inv_lam[r] = 1.0 / lam[r];
      ltil[r] = lam[r] * (g[r] + t[r]) * inv_t[r];
    }
    both_bounds([](BoundPair& b, const double* z, const double*) { b.Predictor(z); });
    newton(true);
    const double a_aff = directions(std::false_type{});
    double mu_aff = 0.0;
    {
      // Four partial sums: the serial chain of one sum would bound this loop.
      double s4[4] = {0, 0, 0, 0};
      const double a2 = a_aff * a_aff;
      for (size_t r = 0; r < m; ++r)
        s4[r & 3] += (lam[r] + a_aff * dlam[r]) * (t[r] + a_aff * dt[r] - a2 * dq[r]);
      mu_aff = (s4[0] + s4[1]) + (s4[2] + s4[3]);
    }
    both_bounds([&](const BoundPair& b, const double*, const double*) {
      for (size_t k = b.first; k < b.last; ++k)
        mu_aff += (b.lh[k] + a_aff * b.dlh[k]) * (b.th[k] + a_aff * b.dth[k]) +
                  (b.ll[k] + a_aff * b.dll[k]) * (b.tl[k] + a_aff * b.dtl[k]);
    });
    if (!std::isfinite(mu_aff)) [[unlikely]]
      return NonFinite(p, rows, pending, it, "predictor step", mu_aff);
    mu_aff /= m_all;
    const double sigma = std::pow(std::clamp(mu_aff / mu, 0.0, 1.0), 3);
    const double target = std::max(sigma * mu, kBarrierFloor * optimality_tol * rel / m_all);

    // Corrector: complementarity target σμ with the second-order term.
    for (size_t r = 0; r < m; ++r) {
      rc[r] = lam[r] * t[r] + dt[r] * dlam[r] - target;
      ltil[r] = lam[r] + (lam[r] * (g[r] + t[r]) - rc[r]) * inv_t[r];
    }
    both_bounds([&](BoundPair& b, const double* z, const double*) { b.Corrector(z, target); });
    newton(false);
    const double alpha = std::min(1.0, kStepToBoundary * directions(std::true_type{}));
    for (size_t k = 0; k < N; ++k) u[k] += alpha * du[k];
    simulate();
    eval_rows();
    // A curved row's slack absorbs the exact second-order change of g, so that
    // every row's residual g + t shrinks by the factor (1 - alpha), as a linear
    // row's does; otherwise the curvature of (6) stalls the iteration. The step
    // to the boundary keeps both above (1 - kStepToBoundary) of their old values
    // in exact arithmetic; the floor keeps rounding from reaching 0.
    for (size_t r = 0; r < m; ++r) {
      rows.t[r] = std::max(t[r] + alpha * dt[r] - alpha * alpha * dq[r], 1e-3 * t[r]);
      rows.lam[r] = std::max(lam[r] + alpha * dlam[r], 1e-3 * lam[r]);
    }
    both_bounds([&](BoundPair& b, const double*, const double*) { b.Update(alpha); });
  }
  result.status = SolveStatus::kOptimal;
  result.iterations = it;
  u.pop_back();
  if (cut) {
    const std::vector<double> tail_u = FreeTailControls(p, tail, v[N]);
    u.insert(u.end(), tail_u.begin(), tail_u.end());
  }
  result.trajectory = Trajectory::FromControls(p.node_times, p.start, std::move(u));
  return result;
}

}  // namespace

std::unique_ptr<TrajectorySolver> MakeInteriorPointSolver(SolverOptions options) {
  return std::make_unique<InteriorPointSolver>(options);
}

}  // namespace intman
