// The interior-point solver's step (interior_point_parts.hpp): the
// predictor's and corrector's right-hand sides, the slacks' and multipliers'
// directions with the largest step that keeps them positive, and the update,
// as tight elementwise kernels over the rows and the bound pairs.
#include <algorithm>
#include <cmath>
#include <vector>

#include "interior_point_parts.hpp"

namespace intman::ipm {
namespace {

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
// t + a dt - a^2 dq (see TakeStep).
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

}  // namespace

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

// --- Step: right-hand sides, step to the boundary, update ------------------

// Predictor (affine scaling): ltil = λ (g + t) / t.
void Workspace::PredictorRhs() {
  const size_t m = rows.size();
  const double *t = it.t.data(), *lam = it.lam.data();
  for (size_t r = 0; r < m; ++r) {
    inv_t[r] = 1.0 / t[r];
    inv_lam[r] = 1.0 / lam[r];
    ltil[r] = lam[r] * (g[r] + t[r]) * inv_t[r];
  }
  ub.Predictor(it.u.data());
  vb.Predictor(it.v.data());
}

// Corrector: complementarity target σμ with the second-order term.
void Workspace::CorrectorRhs(double target) {
  const size_t m = rows.size();
  const double *t = it.t.data(), *lam = it.lam.data();
  for (size_t r = 0; r < m; ++r) {
    rc[r] = lam[r] * t[r] + dt[r] * dlam[r] - target;
    ltil[r] = lam[r] + (lam[r] * (g[r] + t[r]) - rc[r]) * inv_t[r];
  }
  ub.Corrector(it.u.data(), target);
  vb.Corrector(it.v.data(), target);
}

// The directions of slacks and multipliers (the corrector's or the
// predictor's), and the largest step a <= 1 that keeps every slack and
// multiplier positive. It is found as 1 / max(1, largest inverse step): with
// the reciprocals of t and λ computed once per iteration this needs no
// division per row.
template <bool kCorrector>
double Workspace::StepLength() {
  double inv_step = RowsDirectionsKernel<kCorrector>(
      rows.size(), 1.0, g.data(), it.t.data(), it.lam.data(), dg.data(), dq.data(), rc.data(),
      inv_t.data(), inv_lam.data(), dt.data(), dlam.data());
  inv_step = ub.Directions<kCorrector>(it.u.data(), du.data(), inv_step);
  inv_step = vb.Directions<kCorrector>(it.v.data(), dv.data(), inv_step);
  return 1.0 / inv_step;
}
template double Workspace::StepLength<false>();
template double Workspace::StepLength<true>();

double Workspace::AffineGap(double a_aff) const {
  const size_t m = rows.size();
  const double *t = it.t.data(), *lam = it.lam.data();
  // Four partial sums: the serial chain of one sum would bound this loop.
  double s4[4] = {0, 0, 0, 0};
  const double a2 = a_aff * a_aff;
  for (size_t r = 0; r < m; ++r)
    s4[r & 3] += (lam[r] + a_aff * dlam[r]) * (t[r] + a_aff * dt[r] - a2 * dq[r]);
  double mu_aff = (s4[0] + s4[1]) + (s4[2] + s4[3]);
  for (const BoundPair* b : {&ub, &vb})
    for (size_t k = b->first; k < b->last; ++k)
      mu_aff += (b->lh[k] + a_aff * b->dlh[k]) * (b->th[k] + a_aff * b->dth[k]) +
                (b->ll[k] + a_aff * b->dll[k]) * (b->tl[k] + a_aff * b->dtl[k]);
  return mu_aff;
}

// A curved row's slack absorbs the exact second-order change of g, so that
// every row's residual g + t shrinks by the factor (1 - alpha), as a linear
// row's does; otherwise the curvature of (6) stalls the iteration. The step
// to the boundary keeps both above (1 - kStepToBoundary) of their old values
// in exact arithmetic; the floor keeps rounding from reaching 0.
void Workspace::TakeStep(double alpha) {
  const size_t m = rows.size();
  for (size_t k = 0; k < dims.steps; ++k) it.u[k] += alpha * du[k];
  Simulate();
  EvaluateRows();
  double *t = it.t.data(), *lam = it.lam.data();
  for (size_t r = 0; r < m; ++r) {
    t[r] = std::max(t[r] + alpha * dt[r] - alpha * alpha * dq[r], 1e-3 * t[r]);
    lam[r] = std::max(lam[r] + alpha * dlam[r], 1e-3 * lam[r]);
  }
  ub.Update(alpha);
  vb.Update(alpha);
}

void Workspace::ExtractControls(const TrajectoryProblem& p) {
  const size_t N = dims.steps;
  controls.assign(it.u.begin(), it.u.begin() + static_cast<std::ptrdiff_t>(N));
  if (!dims.cut) return;
  FreeTailControls(p, tail, it.v[N], tail_u_);
  controls.insert(controls.end(), tail_u_.begin(), tail_u_.end());
}

}  // namespace intman::ipm
