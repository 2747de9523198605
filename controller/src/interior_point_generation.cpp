// The interior-point solver's generation (interior_point_parts.hpp): the
// problem's rows, free tail, objective, bounds and starting iterate (Setup),
// the rows' residuals at the iterate and the convergence test's quantities,
// the rear-end rows between nodes that join where the plan breaks them
// (Generate), and the dual certificate of infeasibility. Newton and step are
// in interior_point_newton.cpp and interior_point_step.cpp; the loop that
// calls them in interior_point_solver.cpp.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "interior_point_parts.hpp"

namespace intman::ipm {
namespace {

// Narrowest box kept for a bound pair (a terminal speed bound of zero).
constexpr double kMinBoxWidth = 1e-10;
// Slacks start at max(-g, this) and multipliers at this / slack.
constexpr double kInitialSlack = 1.0;
// A row of (6) or (9) is left out when the reach envelope of the problem's
// other constraints meets it by this much [m] (see AddPosedRows).
constexpr double kImpliedSlack = 1e-6;
// A free tail shorter than this many steps is solved for, not cut (FindFreeTail).
constexpr int kMinFreeTailSteps = 4;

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

bool Implied(double upper_bound_of_lhs, double rhs) {
  return upper_bound_of_lhs <= rhs - kImpliedSlack;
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

}  // namespace

// --- Rows and bound pairs --------------------------------------------------

void Rows::Add(int k, double ax_, double av_, double au_, double s_, double beta_, double ub_) {
  step.push_back(k);
  ax.push_back(ax_);
  av.push_back(av_);
  au.push_back(au_);
  s.push_back(s_);
  beta.push_back(beta_);
  ub.push_back(ub_);
}

void Rows::Append(const Rows& o, size_t r) {
  Add(o.step[r], o.ax[r], o.av[r], o.au[r], o.s[r], o.beta[r], o.ub[r]);
}

void Rows::clear() {
  step.clear();
  for (auto* a : {&ax, &av, &au, &s, &beta, &ub}) a->clear();
}

void Rows::reserve(size_t m) {
  step.reserve(m);
  for (auto* a : {&ax, &av, &au, &s, &beta, &ub}) a->reserve(m);
}

void BoundPair::Init(size_t first_, size_t last_, size_t n) {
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

void BoundPair::Start(const double* z, double initial) {
  for (size_t k = first; k < last; ++k) {
    th[k] = std::max(hi[k] - z[k], initial);
    lh[k] = initial / th[k];
    tl[k] = std::max(z[k] - lo[k], initial);
    ll[k] = initial / tl[k];
  }
}

void FreeTailControls(const TrajectoryProblem& p, const FreeTail& tail, double v_start,
                      std::vector<double>& u) {
  const double vmax = p.robot.vmax_mps, umax = p.robot.umax_mps2, umin = p.robot.umin_mps2;
  const double t_end = p.node_times.back();
  u.clear();
  double v = v_start;
  for (auto k = static_cast<size_t>(tail.head_steps); k + 1 < p.node_times.size(); ++k) {
    const double h = p.node_times[k + 1] - p.node_times[k];
    const double cap = tail.tail_speed + -umin * (t_end - p.node_times[k + 1]);
    u.push_back(std::clamp((std::min({v + umax * h, vmax, cap}) - v) / h, umin, umax));
    v += h * u.back();
  }
}

// --- Generation: the problem's data and the starting iterate ----------------

SetupOutcome Workspace::Setup(const TrajectoryProblem& p, const std::vector<ConstraintRow>& posed) {
  Reserve(p, posed.size());
  start = p.start;
  beta = 1.0 / -p.robot.umin_mps2;
  if (!BuildRows(p, posed)) return SetupOutcome::kStartInfeasible;
  if (rows.size() == 0 && pending.empty()) return SetupOutcome::kBoundsOnly;
  tail = FindFreeTail(p, rows, pending);
  dims.steps = static_cast<size_t>(tail.head_steps);
  dims.posed_rows = posed.size();
  dims.cut = tail.head_steps < p.num_steps();
  it.t.assign(rows.size(), 0.0);
  it.lam.assign(rows.size(), 0.0);
  SortByStep();
  const size_t N = dims.steps;
  st.assign(N + 1, Stage{});
  for (size_t k = 0; k < N; ++k) st[k].h = p.node_times[k + 1] - p.node_times[k];
  SetObjective(p);
  SetBounds(p);
  StartIterate(p);
  return SetupOutcome::kReady;
}

// Capacity for a problem of this many nodes and posed rows: the iteration
// never holds more rows than ProblemRows poses (a rear-end instant between
// nodes is two posed rows), nor more steps than the problem has.
void Workspace::Reserve(const TrajectoryProblem& p, size_t m) {
  const size_t n = p.node_times.size();
  rows.reserve(m);
  all_.reserve(m);
  pending.reserve(m);
  sorted_steps_.reserve(m);
  where_.reserve(m);
  for (auto* a :
       {&it.t, &it.lam, &g, &gv, &gu, &dg, &dq, &dt, &dlam, &rc, &ltil, &inv_t, &inv_lam, &sorted_})
    a->reserve(m);
  for (auto* a : {&it.x, &it.v, &it.u, &dx, &dv, &du, &fx, &fv, &fu, &controls, &tail_u_})
    a->reserve(n);
  st.reserve(n);
  begin.reserve(n + 1);
  next_.reserve(n + 1);
  ub.storage.reserve(18 * n);
  vb.storage.reserve(18 * n);
  xe_.reserve(n);
  ve_.reserve(n);
  gve_.reserve(m);
  gue_.reserve(m);
}

// The rows of the problem other than the bounds (3), tightened by its safety
// margin (as the Ipopt formulation of ipopt_tnlp.hpp does: the two solvers pose
// the same problem). The rear-end rows between nodes go to `pending`: they join
// the iteration only where its plan breaks them. Returns false when a row that
// no variable can change is violated.
bool Workspace::BuildRows(const TrajectoryProblem& p, const std::vector<ConstraintRow>& posed) {
  AddPosedRows(p, posed);
  // Rows of step 0 that do not involve u_0 are data: check them and drop them.
  rows.clear();
  for (size_t r = 0; r < all_.size(); ++r) {
    if (all_.step[r] == 0 && all_.au[r] == 0 && (all_.beta[r] == 0 || all_.s[r] == 0)) {
      if (all_.Value(r, p.start.x, p.start.v, 0.0) > 0) return false;
      continue;
    }
    rows.Append(all_, r);
  }
  return true;
}

// Rows that the reach envelope of the bounds (3) and the minimum wait
// (trajectory_problem.hpp) already meets by kImpliedSlack are implied by those
// constraints, which stay, and are left out: the feasible set, hence the
// optimum, is the same. On the saved instances of (12) this leaves out a third
// (h = 1 s) to a half (h = 0.1 s) of the rows of (6). The minimum wait is one
// of the envelope's own constraints and always stays.
void Workspace::AddPosedRows(const TrajectoryProblem& p, const std::vector<ConstraintRow>& posed) {
  all_.clear();
  pending.clear();
  const UpperEnvelope envelope(p);
  for (size_t r = 0; r < posed.size(); ++r) {
    const ConstraintRow& row = posed[r];
    const int k = row.point.step;
    const double s = row.point.offset_s;
    if (row.source == RowSource::kMinWait) {
      all_.Add(k, 1, s, s * s / 2, s, 0, row.upper_m);
      continue;
    }
    const ReachEnvelope e = envelope.At(p.node_times[static_cast<size_t>(k)] + s);
    if (!row.point.at_node()) {
      // A rear-end instant between nodes: its position row and its stopping
      // row (ProblemRows gives them in that order) wait in `pending`.
      const ConstraintRow& stop = posed[++r];
      const bool x_implied = Implied(e.x_max, row.upper_m);
      const bool stop_implied = Implied(e.stop_max, stop.upper_m);
      if (!x_implied || !stop_implied)
        pending.push_back({k, s, row.upper_m, stop.upper_m, x_implied, stop_implied});
      continue;
    }
    switch (row.form) {
      case RowForm::kPosition:
        if (!Implied(e.x_max, row.upper_m)) all_.Add(k, 1, s, s * s / 2, s, 0, row.upper_m);
        break;
      case RowForm::kStopping:
        if (!Implied(e.stop_max, row.upper_m)) all_.Add(k, 1, s, s * s / 2, s, beta, row.upper_m);
        break;
      case RowForm::kAffine:
        if (!Implied(e.x_max + std::max(row.slope_s, 0.0) * e.v_max, row.upper_m))
          all_.Add(k, 1, row.slope_s, 0, 0, 0, row.upper_m);
        break;
    }
  }
}

// Rows (and their slacks and multipliers) sorted by step, with begin[k] ..
// begin[k + 1] the rows of step k: a counting sort, stable, each row to the
// next free place of its step.
void Workspace::SortByStep() {
  const size_t n = dims.steps;
  begin.assign(n + 2, 0);
  for (int k : rows.step) ++begin[static_cast<size_t>(k) + 1];
  for (size_t k = 1; k < begin.size(); ++k) begin[k] += begin[k - 1];
  next_.assign(begin.begin(), begin.end() - 1);
  where_.resize(rows.size());
  for (size_t r = 0; r < rows.size(); ++r)
    where_[r] = static_cast<size_t>(next_[static_cast<size_t>(rows.step[r])]++);
  sorted_steps_.resize(rows.size());
  for (size_t r = 0; r < rows.size(); ++r) sorted_steps_[where_[r]] = rows.step[r];
  rows.step.swap(sorted_steps_);
  sorted_.resize(rows.size());
  for (auto* a : {&rows.ax, &rows.av, &rows.au, &rows.s, &rows.beta, &rows.ub, &it.t, &it.lam}) {
    for (size_t r = 0; r < a->size(); ++r) sorted_[where_[r]] = (*a)[r];
    a->swap(sorted_);
  }
}

// Objective f = -J, linear: f = -(x_N - x_0) - c Σ (h x_k + h^2 v_k / 2 + h^3 u_k / 6);
// x_N, or with a free tail x_K' and all the tail adds per metre of it. With a
// free tail, tail_objective is what the tail adds to J beyond its term in x_K',
// for the tail that leaves K' at V_K' (from x = 0): x_N - x_K' + c ∫ (x - x_K') dt.
void Workspace::SetObjective(const TrajectoryProblem& p) {
  const size_t N = dims.steps;
  const double c = p.tie_break_weight / p.horizon_s();
  fx.assign(N + 1, 0.0);
  fv.assign(N + 1, 0.0);
  fu.assign(N + 1, 0.0);
  for (size_t k = 0; k < N; ++k) {
    const double h = st[k].h;
    fx[k] = -c * h;
    fv[k] = -c * h * h / 2;
    fu[k] = -c * h * h * h / 6;
  }
  fx[N] = dims.cut ? -(1.0 + c * (p.node_times.back() - p.node_times[N])) : -1.0;
  tail_objective = 0.0;
  if (!dims.cut) return;
  FreeTailControls(p, tail, tail.speed_cap, tail_u_);
  double xt = 0.0, vt = tail.speed_cap;
  for (size_t j = 0; j < tail_u_.size(); ++j) {
    const double h = p.node_times[N + j + 1] - p.node_times[N + j], uk = tail_u_[j];
    tail_objective += c * (h * xt + h * h * vt / 2 + h * h * h * uk / 6);
    xt += h * vt + h * h * uk / 2;
    vt += h * uk;
  }
  tail_objective += xt;
}

// Bounds (3); v_N's upper bound is the free tail's cap V_K' or the terminal speed bound.
void Workspace::SetBounds(const TrajectoryProblem& p) {
  const size_t N = dims.steps;
  const double umin = p.robot.umin_mps2, umax = p.robot.umax_mps2, vmax = p.robot.vmax_mps;
  ub.Init(0, N, N + 1);
  vb.Init(1, N + 1, N + 1);
  for (size_t k = 0; k <= N; ++k) {
    ub.lo[k] = umin;
    ub.hi[k] = umax;
    vb.lo[k] = 0.0;
    vb.hi[k] = vmax;
  }
  if (dims.cut)
    vb.hi[N] = std::max(tail.speed_cap, kMinBoxWidth);
  else if (p.terminal_speed_max_mps)
    vb.hi[N] = std::max(tail.tail_speed, kMinBoxWidth);
}

// Start: coast, clipped so that the speed stays inside (3); slacks and
// multipliers inside the barrier.
void Workspace::StartIterate(const TrajectoryProblem& p) {
  const size_t N = dims.steps;
  const double umin = p.robot.umin_mps2, umax = p.robot.umax_mps2, vmax = p.robot.vmax_mps;
  for (auto* a : {&it.x, &it.v, &it.u, &dx, &dv, &du}) a->assign(N + 1, 0.0);
  double vk = p.start.v;
  for (size_t k = 0; k < N; ++k) {
    const double h = st[k].h;
    const double lo = std::max(umin, -vk / h), hi = std::min(umax, (vmax - vk) / h);
    it.u[k] = std::clamp(0.0, std::min(lo, hi), std::max(lo, hi));
    vk += h * it.u[k];
  }
  Simulate();
  const size_t m = rows.size();
  for (auto* a : {&g, &gv, &gu, &dg, &dq, &dt, &dlam, &rc, &ltil, &inv_t, &inv_lam})
    a->assign(m, 0.0);
  EvaluateRows();
  for (size_t r = 0; r < m; ++r) {
    it.t[r] = std::max(-g[r], kInitialSlack);
    it.lam[r] = kInitialSlack / it.t[r];
  }
  ub.Start(it.u.data(), kInitialSlack);
  vb.Start(it.v.data(), kInitialSlack);
}

void Workspace::ResizeRowArrays() {
  const size_t m = rows.size();
  for (auto* a : {&g, &gv, &gu, &dg, &dq, &dt, &dlam, &rc, &ltil, &inv_t, &inv_lam}) a->resize(m);
}

// --- Generation: residuals at the iterate ----------------------------------

void Workspace::Simulate() {
  double *x = it.x.data(), *v = it.v.data();
  const double* u = it.u.data();
  x[0] = start.x;
  v[0] = start.v;
  for (size_t k = 0; k < dims.steps; ++k) {
    const double h = st[k].h;
    x[k + 1] = x[k] + h * v[k] + h * h * u[k] / 2;
    v[k + 1] = v[k] + h * u[k];
  }
}

void Workspace::EvaluateRows() {
  const size_t m = rows.size();
  const double *x = it.x.data(), *v = it.v.data(), *u = it.u.data();
  for (size_t r = 0; r < m; ++r) {
    const auto k = static_cast<size_t>(rows.step[r]);
    const double w = v[k] + rows.s[r] * u[k];
    const double bw = rows.beta[r] * w;
    g[r] = rows.ax[r] * x[k] + rows.av[r] * v[k] + rows.au[r] * u[k] + 0.5 * bw * w - rows.ub[r];
    gv[r] = rows.av[r] + bw;
    gu[r] = rows.au[r] + bw * rows.s[r];
  }
}

// The primal residual and the gap; f at the iterate, for the relative tests,
// with a free tail the f of the whole problem (the tail's own part is a
// constant), so that the tests are those of the problem as posed.
Residuals Workspace::ComputeResiduals() const {
  const size_t m = rows.size(), N = dims.steps;
  Residuals res;
  {
    double r4[4] = {0, 0, 0, 0}, s4[4] = {0, 0, 0, 0};
    for (size_t r = 0; r < m; ++r) {
      r4[r & 3] = std::max(r4[r & 3], std::abs(g[r] + it.t[r]));
      s4[r & 3] += it.lam[r] * it.t[r];
    }
    res.rp = std::max(std::max(r4[0], r4[1]), std::max(r4[2], r4[3]));
    res.gap = (s4[0] + s4[1]) + (s4[2] + s4[3]);
  }
  auto bounds = [&res](const BoundPair& b, const double* z) {
    for (size_t k = b.first; k < b.last; ++k) {
      res.rp = std::max(
          res.rp, std::max(std::abs(z[k] - b.hi[k] + b.th[k]), std::abs(b.lo[k] - z[k] + b.tl[k])));
      res.gap += b.lh[k] * b.th[k] + b.ll[k] * b.tl[k];
    }
  };
  bounds(ub, it.u.data());
  bounds(vb, it.v.data());
  double f = 0.0;
  for (size_t k = 0; k <= N; ++k) f += fx[k] * it.x[k] + fv[k] * it.v[k] + fu[k] * it.u[k];
  res.f = f;
  res.rel = 1.0 + std::abs(f - tail_objective);
  return res;
}

double Workspace::ReducedGradient() const {
  double dual = 0.0;
  AdjointSweep<double>(
      st, dims.steps,
      [&](size_t k, double& sx, double& sv, double& su) {
        // The bounds' arrays are zero outside their steps (u_N, v_0).
        sx = fx[k];
        sv = fv[k] + vb.lh[k] - vb.ll[k];
        su = fu[k] + ub.lh[k] - ub.ll[k];
        for (int ri = begin[k]; ri < begin[k + 1]; ++ri) {
          const auto r = static_cast<size_t>(ri);
          sx += rows.ax[r] * it.lam[r];
          sv += gv[r] * it.lam[r];
          su += gu[r] * it.lam[r];
        }
      },
      [&](size_t, double d) { dual = std::max(dual, std::abs(d)); });
  return dual;
}

// The reduced gradient sums multipliers of every row behind a step, so its
// rounding grows with them: the convergence test scales with the largest.
double Workspace::LargestMultiplier() const {
  double lam_max = 0.0;
  for (size_t r = 0; r < rows.size(); ++r) lam_max = std::max(lam_max, it.lam[r]);
  for (const BoundPair* b : {&ub, &vb})
    for (size_t k = b->first; k < b->last; ++k)
      lam_max = std::max(lam_max, std::max(b->lh[k], b->ll[k]));
  return lam_max;
}

// --- Generation: rear-end rows between nodes -------------------------------

// Rear-end instants between nodes that the converged iterate breaks join the
// rows, and the iteration goes on. The other rows sit at their boundaries by
// then and would block any step that moves them, so they are re-centred.
bool Workspace::Generate() {
  if (!JoinBrokenInstants()) return false;
  for (size_t r = 0; r < rows.size(); ++r) {
    it.t[r] = std::max(it.t[r], kFreshSlack);
    it.lam[r] = std::max(it.lam[r], kFreshMultiplier);
  }
  for (BoundPair* b : {&ub, &vb}) {
    for (size_t k = b->first; k < b->last; ++k) {
      b->th[k] = std::max(b->th[k], kFreshSlack);
      b->tl[k] = std::max(b->tl[k], kFreshSlack);
      b->lh[k] = std::max(b->lh[k], kFreshMultiplier);
      b->ll[k] = std::max(b->ll[k], kFreshMultiplier);
    }
  }
  SortByStep();
  ResizeRowArrays();
  EvaluateRows();
  return true;
}

// A fresh row starts inside its own barrier, past its violation.
bool Workspace::JoinBrokenInstants() {
  bool added = false;
  auto join = [&](int step, double s, double row_beta, double upper) {
    rows.Add(step, 1, s, s * s / 2, s, row_beta, upper);
    it.t.push_back(kFreshSlack);
    it.lam.push_back(kFreshMultiplier);
    added = true;
  };
  for (PendingInstant& q : pending) {
    const auto k = static_cast<size_t>(q.step);
    const double s = q.s;
    const double xt = it.x[k] + s * it.v[k] + s * s / 2 * it.u[k], vt = it.v[k] + s * it.u[k];
    if (!q.x_joined && xt - q.x_ub > kGenerationThreshold) {
      join(q.step, s, 0, q.x_ub);
      q.x_joined = true;
    }
    const double stop_value = xt + 0.5 * beta * vt * vt - q.stop_ub;
    if (!q.stop_joined && stop_value > kGenerationThreshold) {
      join(q.step, s, beta, q.stop_ub);
      q.stop_joined = true;
    }
  }
  return added;
}

// --- The certificate of infeasibility --------------------------------------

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
// kCertificateMargin times over (interior_point_solver.cpp).
Certificate Workspace::InfeasibilityBound() const {
  using E = long double;
  Certificate cert;
  const size_t m = rows.size(), N = dims.steps;
  E scale = 0;
  for (size_t r = 0; r < m; ++r) scale += it.lam[r];
  for (size_t k = vb.first; k < vb.last; ++k) scale += E(vb.lh[k]) + vb.ll[k];
  if (!(scale > 0) || !std::isfinite(scale)) return cert;
  const E w = 1 / scale;
  E phi = 0, magnitude = 0;
  WeightedViolation(w, phi, magnitude);
  E bound = phi, d_magnitude = 0;
  const double* u = it.u.data();
  AdjointSweep<E>(
      st, N,
      [&](size_t k, E& sx, E& sv, E& su) {
        sv = w * (E(vb.lh[k]) - vb.ll[k]);
        for (int ri = begin[k]; ri < begin[k + 1]; ++ri) {
          const auto r = static_cast<size_t>(ri);
          const E wl = w * it.lam[r];
          sx += rows.ax[r] * wl;
          sv += gve_[r] * wl;
          su += gue_[r] * wl;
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
}

// φ at the iterate (weights w λ) and the sum of the magnitudes of its terms
// (for its rounding), with the states re-simulated in extended precision; the
// rows' gradients in (v, u) into gve_, gue_.
void Workspace::WeightedViolation(long double w, long double& phi, long double& magnitude) const {
  using E = long double;
  const size_t m = rows.size(), N = dims.steps;
  const double* u = it.u.data();
  xe_.assign(N + 1, 0);
  ve_.assign(N + 1, 0);
  gve_.assign(m, 0);
  gue_.assign(m, 0);
  xe_[0] = start.x;
  ve_[0] = start.v;
  for (size_t k = 0; k < N; ++k) {
    const E h = st[k].h;
    xe_[k + 1] = xe_[k] + h * ve_[k] + h * h * u[k] / 2;
    ve_[k + 1] = ve_[k] + h * u[k];
  }
  for (size_t r = 0; r < m; ++r) {
    const auto k = static_cast<size_t>(rows.step[r]);
    const E wt = ve_[k] + E(rows.s[r]) * u[k];
    const E ax = rows.ax[r] * xe_[k], av = rows.av[r] * ve_[k], au = E(rows.au[r]) * u[k];
    const E q = E(0.5) * rows.beta[r] * wt * wt;
    gve_[r] = rows.av[r] + rows.beta[r] * wt;
    gue_[r] = rows.au[r] + rows.beta[r] * wt * rows.s[r];
    const E wl = w * it.lam[r];
    phi += wl * (ax + av + au + q - rows.ub[r]);
    magnitude += wl * (std::abs(ax) + std::abs(av) + std::abs(au) + q + std::abs(rows.ub[r]));
  }
  for (size_t k = vb.first; k < vb.last; ++k) {
    const E ve = ve_[k];
    phi += w * (vb.lh[k] * (ve - vb.hi[k]) + vb.ll[k] * (vb.lo[k] - ve));
    magnitude += w * (vb.lh[k] + vb.ll[k]) * (std::abs(ve) + vb.hi[k] + std::abs(vb.lo[k]));
  }
}

}  // namespace intman::ipm
