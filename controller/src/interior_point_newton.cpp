// The interior-point solver's Newton step (interior_point_parts.hpp): each
// plan step's Newton matrix and gradient, and the Riccati factorization and
// solve over the steps, in O(N).
#include <vector>

#include "interior_point_parts.hpp"

namespace intman::ipm {

// --- Newton: the Riccati recursion -----------------------------------------

void Workspace::Newton(bool factor) {
  Backward(factor);
  Forward();
}

// Newton matrix (when factoring) and gradient of step k's variables.
void Workspace::Assemble(size_t k, bool factor) {
  Stage& S = st[k];
  const double* lam = it.lam.data();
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
}

// Backward recursion: P (value Hessian), p (value gradient) of the states.
// With the feedback du = kx dx + kv dv + kf, the closed loop of a step is
//   [dx; dv]' = Acl [dx; dv] + B kf,  Acl = [1 + h2 kx, h + h2 kv; h kx, 1 + h kv],
// and p follows p <- Acl^T p + (g_s + K^T g_u): both recursions then carry
// one 2x2 product from step to step, the shortest chain there is. One loop
// does the assembly and both recursions, so that the processor overlaps the
// two serial chains with each other and with the assembly.
void Workspace::Backward(bool factor) {
  const size_t N = dims.steps;
  Assemble(N, factor);
  double pxx = st[N].wxx, pxv = st[N].wxv, pvv = st[N].wvv;
  double px = st[N].gx, pv = st[N].gv;
  for (size_t kk = N; kk-- > 0;) {
    Assemble(kk, factor);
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
}

// Forward: the states' step, the controls' (du = kx dx + kv dv + kf) and each
// row's change, step by step in one loop.
void Workspace::Forward() {
  const size_t N = dims.steps;
  dx[0] = dv[0] = 0.0;
  for (size_t k = 0; k < N; ++k) {
    const Stage& S = st[k];
    du[k] = S.kx * dx[k] + S.kv * dv[k] + S.kf;
    RowChanges(k);
    const double h = S.h, h2 = h * h / 2;
    const double a11 = 1 + h2 * S.kx, a12 = h + h2 * S.kv, a21 = h * S.kx, a22 = 1 + h * S.kv;
    dx[k + 1] = a11 * dx[k] + a12 * dv[k] + h2 * S.kf;
    dv[k + 1] = a21 * dx[k] + a22 * dv[k] + h * S.kf;
  }
  RowChanges(N);  // du_N = 0
}

void Workspace::RowChanges(size_t k) {
  for (int ri = begin[k]; ri < begin[k + 1]; ++ri) {
    const auto r = static_cast<size_t>(ri);
    dg[r] = rows.ax[r] * dx[k] + gv[r] * dv[k] + gu[r] * du[k];
    const double dw = dv[k] + rows.s[r] * du[k];
    dq[r] = 0.5 * rows.beta[r] * dw * dw;  // g(z + a dz) = g + a dg + a^2 dq, exactly
  }
}

}  // namespace intman::ipm
