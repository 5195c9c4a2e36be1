/*
 * colloc.c -- the collocation system: mesh, residual, sparse Jacobian and
 * interval defects, plus the schemes: the 3-stage Lobatto IIIA (Simpson,
 * bvp4c's, order 4) and Cash & Singhal's 5-stage MIRK (order 6).
 *
 * Design: every phase is mapped to tau in [0,1] (t = start + len*tau), so
 * phase lengths that depend on unknowns only enter through F = len*f and
 * its chain rule.  The CSR pattern is fixed per mesh (dense n x n blocks
 * per interval plus the masked boundary columns) and the Jacobian is
 * written straight into the CSR value array at precomputed offsets, so
 * KLU's symbolic analysis stays valid for every Newton iteration on a mesh
 * and nothing is allocated while Newton runs.  Node values (F, J, Fu) are
 * computed once per evaluation and shared by the two neighbouring
 * intervals; the scheme functions only add interior points.  Both
 * schemes' interior stages are explicit in the two node values, so an
 * interval couples two nodes only and the pattern is the same for both.
 * On an interval of length h (in tau) between nodes a and b, F = dy/dtau:
 *   lobatto3  ym = (ya + yb)/2 + h/8 (Fa - Fb),
 *             phi = yb - ya - h/6 (Fa + 4 F(ym) + Fb);
 *             the interpolant is the cubic Hermite through (y, F) at a, b;
 *             the defect is the scaled residual of that interpolant at
 *             the 5-point Lobatto points (bvp4c's).
 *   mirk6     three explicit stages at s = 1/4, 3/4, 1/2 and
 *             phi = yb - ya - h (7/90 (Fa + Fb) + 16/45 (F3 + F4)
 *             + 2/15 F5) (the stages' formulas above mirk6_stages); a C1
 *             O(h^6) extension; the defect is its scaled residual at
 *             4-point Gauss points (docs/runtime.md, "The 6th-order scheme").
 *
 * The free-parameter map (a stage, AUTO's ICP; view.c): every column of
 * the unknown block, the continuation's border included, is the
 * derivative by one of the problem's values (csrc: an unknown's from
 * rhs_jac, bc_jac, bounds_jac, a parameter's from the parameter
 * Jacobians), and the callbacks get the problem's own vectors (cbp, cbu),
 * rebuilt from the map at every evaluation.  Without a map the columns
 * are the unknowns', and the border the continuation parameter's.
 */
#include "mrt_internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void *xcalloc(size_t count, size_t size) {
  return calloc(count ? count : 1, size ? size : 1);
}

/* ------------------------------------------------------------------ */
/* Point evaluations                                                    */
/* ------------------------------------------------------------------ */

static void set_bad_ode(mrt_colloc *C, int k, int j, double t, double v,
                        int in_jac) {
  if (C->bad.kind)
    return;
  C->bad.kind = 1;
  C->bad.phase = k;
  C->bad.index = j;
  C->bad.t = t;
  C->bad.value = v;
  C->bad.in_jac = in_jac;
}

int mrt_colloc_point(mrt_colloc *C, int k, double tau, const double *y,
                     double *F, double *J, double *Fu) {
  const mrt_problem *P = C->P;
  const int n = C->n, nu = C->nu, nux = C->nux, n_param = C->n_param;
  const double len = C->len[k];
  const double t = C->start[k] + len * tau;
  double *f = C->f;
  int j, c;
  P->rhs(k, t, y, C->cbp, C->cbu, f);
  C->rhs_evals++;
  {
    double chk = 0.0; /* NaN iff some F[j] is not finite */
    for (j = 0; j < n; j++) {
      F[j] = len * f[j];
      chk += 0.0 * F[j];
    }
    if (chk != 0.0 || isnan(chk)) {
      for (j = 0; j < n && isfinite(F[j]); j++)
        ;
      set_bad_ode(C, k, j < n ? j : 0, t, j < n ? F[j] : NAN, 0);
      return 1;
    }
  }
  if (!J)
    return 0;
  P->rhs_jac(k, t, y, C->cbp, C->cbu, C->fy, C->fu, C->ft);
  if (C->need_p)
    P->rhs_pjac(k, t, y, C->cbp, C->cbu, C->fp);
  C->jac_evals++;
  for (j = 0; j < n; j++) {
    const double *fyr = C->fy + (size_t)j * n;
    double *Jr = J + (size_t)j * n;
    double chk = 0.0; /* becomes NaN iff some entry is not finite */
    for (c = 0; c < n; c++) {
      Jr[c] = len * fyr[c];
      chk += 0.0 * Jr[c];
    }
    /* the unknowns' columns, the border's last: each the derivative by
     * the problem's unknown or parameter csrc[c] (the free-parameter map) */
    for (c = 0; c < nux; c++) {
      const int r = C->csrc[c];
      double v;
      if (r < 0) {
        const int u = -1 - r;
        v = C->dlen[k * nu + u] * f[j] +
            len * (C->fu[j * nu + u] +
                   C->ft[j] * (C->dstart[k * nu + u] +
                               tau * C->dlen[k * nu + u]));
      } else {
        const int q = k * n_param + r;
        v = C->dlen_p[q] * f[j] +
            len * (C->fp[j * n_param + r] +
                   C->ft[j] * (C->dstart_p[q] + tau * C->dlen_p[q]));
      }
      Fu[j * nux + c] = v;
      chk += 0.0 * v;
    }
    if (chk != 0.0 || isnan(chk)) {
      for (c = 0; c < n && isfinite(Jr[c]); c++)
        ;
      set_bad_ode(C, k, j, t, c < n ? Jr[c] : NAN, 1);
      return 1;
    }
  }
  return 0;
}

/* The point x: the unknowns, the border's parameter, and the vectors the
 * callbacks get (the problem's own, through the view). */
static void colloc_at(mrt_colloc *C, const double *x) {
  C->unk = x + (size_t)C->N * C->n;
  if (C->next) {
    C->parw[C->cpar] = x[(size_t)C->N * C->n + C->nu];
    C->par = C->parw;
  }
  if (C->W) {
    mrt_view_base(C->W, C->par, C->unk, C->bpar, C->bunk);
    C->cbp = C->bpar;
    C->cbu = C->bunk;
  } else {
    C->cbp = C->par;
    C->cbu = C->unk;
  }
}

void mrt_colloc_bounds(mrt_colloc *C, const double *x) {
  colloc_at(C, x);
  C->P->bounds(C->cbp, C->cbu, C->start, C->len);
}

int mrt_colloc_nodes(mrt_colloc *C, const double *x, int jac) {
  const mrt_problem *P = C->P;
  const int n = C->n, nu = C->nu, m = C->m;
  int k, p;
  colloc_at(C, x);
  P->bounds(C->cbp, C->cbu, C->start, C->len);
  if (nu > 0) {
    if (P->bounds_jac)
      P->bounds_jac(C->cbp, C->cbu, C->dstart, C->dlen);
    else {
      memset(C->dstart, 0, sizeof(double) * (size_t)m * nu);
      memset(C->dlen, 0, sizeof(double) * (size_t)m * nu);
    }
  }
  if (C->need_p && jac)
    P->bounds_pjac(C->cbp, C->cbu, C->dstart_p, C->dlen_p);
  for (k = 0; k < m; k++) {
    if (!isfinite(C->start[k]) || !isfinite(C->len[k])) {
      set_bad_ode(C, k, -1, C->start[k], C->len[k], 0);
      return 1;
    }
  }
  for (k = 0; k < m; k++) {
    for (p = C->off[k]; p < C->off[k + 1]; p++) {
      const double *y = x + (size_t)p * n;
      double *F = C->F + (size_t)p * n;
      if (mrt_colloc_point(C, k, C->tau[p], y, F,
                           jac ? C->J + (size_t)p * n * n : NULL,
                           jac ? C->Fu + (size_t)p * n * C->nux : NULL))
        return 1;
    }
  }
  return 0;
}

void mrt_colloc_ival(mrt_colloc *C, const double *x, int k, int p, int jac,
                     mrt_ival *iv) {
  const int n = C->n, nu = C->nux;
  iv->C = C;
  iv->phase = k;
  iv->tau_a = C->tau[p];
  iv->h = C->tau[p + 1] - C->tau[p];
  iv->ya = x + (size_t)p * n;
  iv->yb = x + (size_t)(p + 1) * n;
  iv->Fa = C->F + (size_t)p * n;
  iv->Fb = C->F + (size_t)(p + 1) * n;
  if (jac) {
    iv->Ja = C->J + (size_t)p * n * n;
    iv->Jb = C->J + (size_t)(p + 1) * n * n;
    iv->Fua = C->Fu + (size_t)p * n * nu;
    iv->Fub = C->Fu + (size_t)(p + 1) * n * nu;
  } else {
    iv->Ja = iv->Jb = iv->Fua = iv->Fub = NULL;
  }
}

/* ------------------------------------------------------------------ */
/* The Simpson / 3-stage Lobatto IIIA scheme (bvp4c)                    */
/* ------------------------------------------------------------------ */

static int simpson_interval(const mrt_ival *iv, double *phi, double *Ja,
                            double *Jb, double *Ju) {
  mrt_colloc *C = iv->C;
  const int n = C->n, nu = C->nux; /* unknown columns, border included */
  const double h = iv->h;
  double *ym = C->swork, *Fm = ym + n, *Jm = Fm + n, *Fum = Jm + n * n;
  double *dym = Fum + n * nu;
  int r, c, l, u;
  for (r = 0; r < n; r++)
    ym[r] = 0.5 * (iv->ya[r] + iv->yb[r]) + h / 8.0 * (iv->Fa[r] - iv->Fb[r]);
  if (mrt_colloc_point(C, iv->phase, iv->tau_a + 0.5 * h, ym, Fm,
                       Ja ? Jm : NULL, Ja ? Fum : NULL))
    return 1;
  for (r = 0; r < n; r++)
    phi[r] = iv->yb[r] - iv->ya[r] -
             h / 6.0 * (iv->Fa[r] + 4.0 * Fm[r] + iv->Fb[r]);
  if (!Ja)
    return 0;
  /* Ja = -I - h/6 (J_a + 2 Jm + h/2 Jm J_a), Jb = I - h/6 (J_b + 2 Jm -
   * h/2 Jm J_b): row by row as axpys over the nonzeros of Jm (rhs
   * Jacobians are usually sparse). */
  for (r = 0; r < n; r++) {
    const double *Jmr = Jm + r * n;
    double *Jar = Ja + r * n, *Jbr = Jb + r * n;
    for (c = 0; c < n; c++) {
      Jar[c] = -h / 6.0 * (iv->Ja[r * n + c] + 2.0 * Jmr[c]);
      Jbr[c] = -h / 6.0 * (iv->Jb[r * n + c] + 2.0 * Jmr[c]);
    }
    Jar[r] -= 1.0;
    Jbr[r] += 1.0;
    for (l = 0; l < n; l++) {
      const double a = Jmr[l] * (h * h / 12.0);
      const double *Jal, *Jbl;
      if (a == 0.0)
        continue;
      Jal = iv->Ja + l * n;
      Jbl = iv->Jb + l * n;
      for (c = 0; c < n; c++) {
        Jar[c] -= a * Jal[c];
        Jbr[c] += a * Jbl[c];
      }
    }
  }
  if (nu > 0) {
    for (l = 0; l < n * nu; l++)
      dym[l] = h / 8.0 * (iv->Fua[l] - iv->Fub[l]);
    for (r = 0; r < n; r++) {
      const double *Jmr = Jm + r * n;
      for (u = 0; u < nu; u++) {
        double sum = Fum[r * nu + u];
        for (l = 0; l < n; l++)
          if (Jmr[l] != 0.0)
            sum += Jmr[l] * dym[l * nu + u];
        Ju[r * nu + u] =
            -h / 6.0 * (iv->Fua[r * nu + u] + 4.0 * sum + iv->Fub[r * nu + u]);
      }
    }
  }
  return 0;
}

/* C1 cubic Hermite in tau through (y, F) at both ends. */
static void simpson_interp(const mrt_ival *iv, double s, double *y,
                           double *dy) {
  const int n = iv->C->n;
  const double h = iv->h, s2 = s * s, s3 = s2 * s;
  const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s;
  const double h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
  const double d00 = (6 * s2 - 6 * s) / h, d10 = 3 * s2 - 4 * s + 1;
  const double d11 = 3 * s2 - 2 * s;
  int j;
  for (j = 0; j < n; j++) {
    if (y)
      y[j] = h00 * iv->ya[j] + h10 * h * iv->Fa[j] + h01 * iv->yb[j] +
             h11 * h * iv->Fb[j];
    if (dy)
      dy[j] = d00 * (iv->ya[j] - iv->yb[j]) + d10 * iv->Fa[j] + d11 * iv->Fb[j];
  }
}

/* Residual r = S' - f(t, S) at the interior 5-point Lobatto points (it
 * vanishes at the nodes), scaled like bvp4c by max(|f|, atol/rtol), and
 * integrated in t: res = sqrt(h_t/2 * sum_k w_k |r_k|^2). */
static int simpson_defect(const mrt_ival *iv, double rtol, double atol,
                          double *res) {
  mrt_colloc *C = iv->C;
  const int n = C->n;
  const double len = C->len[iv->phase];
  const double thr = atol / rtol;
  static const double w[3] = {49.0 / 90.0, 32.0 / 45.0, 49.0 / 90.0};
  double sq = sqrt(3.0 / 7.0);
  double sp[3];
  double *S = C->swork, *dS = S + n, *Fs = dS + n;
  double sum = 0.0;
  int q, j;
  sp[0] = 0.5 * (1.0 - sq);
  sp[1] = 0.5;
  sp[2] = 0.5 * (1.0 + sq);
  for (q = 0; q < 3; q++) {
    simpson_interp(iv, sp[q], S, dS);
    if (mrt_colloc_point(C, iv->phase, iv->tau_a + sp[q] * iv->h, S, Fs, NULL,
                         NULL))
      return 1;
    for (j = 0; j < n; j++) {
      double fj = Fs[j] / len, rj = (dS[j] - Fs[j]) / len;
      double sc = fabs(fj) > thr ? fabs(fj) : thr;
      rj /= sc;
      sum += w[q] * rj * rj;
    }
  }
  *res = sqrt(0.5 * iv->h * fabs(len) * sum);
  return 0;
}

static const mrt_scheme lobatto3 = {"lobatto3a-3 (Simpson, bvp4c)", 4, 3.5,
                                    simpson_interval, simpson_defect};

const mrt_scheme *mrt_scheme_lobatto3(void) { return &lobatto3; }

/* ------------------------------------------------------------------ */
/* The 6th-order MIRK scheme (Cash & Singhal's 5 stages)                */
/* ------------------------------------------------------------------ */

/* Stages on [0,1] (s = (tau - tau_a)/h), F_r = F(Y_r), F = dy/dtau:
 *   Y3 = 27/32 ya + 5/32 yb + h (9/64 Fa - 3/64 Fb)        (s = 1/4)
 *   Y4 = 5/32 ya + 27/32 yb + h (3/64 Fa - 9/64 Fb)        (s = 3/4)
 *   Y5 = (ya + yb)/2 + h (5/24 (Fb - Fa) + 2/3 (F3 - F4))  (s = 1/2)
 *   phi = yb - ya - h (7/90 (Fa + Fb) + 16/45 (F3 + F4) + 2/15 F5)
 * Every stage is explicit in the node values, so the interval residual
 * has the same two-block pattern as Simpson's; the order is 6 although
 * the stages are only O(h^4) accurate (their errors cancel in phi). */
static const double mk_v[3] = {5.0 / 32.0, 27.0 / 32.0, 0.5};
static const double mk_c[3] = {0.25, 0.75, 0.5};
static const double mk_xa[3] = {9.0 / 64.0, 3.0 / 64.0, -5.0 / 24.0};
static const double mk_xb[3] = {-3.0 / 64.0, -9.0 / 64.0, 5.0 / 24.0};
static const double mk_b[3] = {16.0 / 45.0, 16.0 / 45.0, 2.0 / 15.0};

/* out += alpha * M B for n x n M (row-major, zero entries skipped) and
 * n x w B. */
static void mk_gemm(int n, int w, double alpha, const double *M,
                    const double *B, double *out) {
  int r, l, c;
  for (r = 0; r < n; r++) {
    const double *Mr = M + (size_t)r * n;
    double *o = out + (size_t)r * w;
    for (l = 0; l < n; l++) {
      const double a = alpha * Mr[l];
      const double *Bl;
      if (a == 0.0)
        continue;
      Bl = B + (size_t)l * w;
      for (c = 0; c < w; c++)
        o[c] += a * Bl[c];
    }
  }
}

/* Stage q (0: s = 1/4, 1: 3/4, 2: 1/2) into y from the node values and
 * slopes (F: the earlier stages' slopes, F3 then F4); h F is the same in
 * tau (F = dy/dtau, h in tau) and in t (F = f, h in t). */
static void mk_stage(int q, int n, double h, const double *ya,
                     const double *yb, const double *Fa, const double *Fb,
                     const double *F, double *y) {
  int j;
  for (j = 0; j < n; j++)
    y[j] = (1.0 - mk_v[q]) * ya[j] + mk_v[q] * yb[j] +
           h * (mk_xa[q] * Fa[j] + mk_xb[q] * Fb[j]);
  if (q == 2)
    for (j = 0; j < n; j++)
      y[j] += h * (2.0 / 3.0) * (F[j] - F[n + j]);
}

/* The three stages: Y [3n], F [3n]; with J != NULL also their point
 * Jacobians J [3 n*n] and Fu [3 n*nu]. */
static int mirk6_stages(const mrt_ival *iv, double *Y, double *F, double *J,
                        double *Fu) {
  mrt_colloc *C = iv->C;
  const int n = C->n, nu = C->nux;
  const double h = iv->h;
  int q;
  for (q = 0; q < 3; q++) {
    double *y = Y + (size_t)q * n;
    mk_stage(q, n, h, iv->ya, iv->yb, iv->Fa, iv->Fb, F, y);
    if (mrt_colloc_point(C, iv->phase, iv->tau_a + mk_c[q] * h, y,
                         F + (size_t)q * n, J ? J + (size_t)q * n * n : NULL,
                         J ? Fu + (size_t)q * n * nu : NULL))
      return 1;
  }
  return 0;
}

static int mirk6_interval(const mrt_ival *iv, double *phi, double *Ja,
                          double *Jb, double *Ju) {
  mrt_colloc *C = iv->C;
  const int n = C->n, nu = C->nux, nn = n * n;
  const double h = iv->h;
  double *Y = C->swork, *F = Y + 3 * n, *J = F + 3 * n, *Fu = J + 3 * nn;
  const int wmax = n > nu ? n : nu;
  double *D = Fu + 3 * n * nu; /* dY_q / d(side) [3 n*w], w = n or nu */
  double *G = D + 3 * n * wmax; /* dF_q = J_q dY_q [3 n*w] */
  int r, q, side;
  if (mirk6_stages(iv, Y, F, Ja ? J : NULL, Fu))
    return 1;
  for (r = 0; r < n; r++)
    phi[r] = iv->yb[r] - iv->ya[r] -
             h * (7.0 / 90.0 * (iv->Fa[r] + iv->Fb[r]) +
                  mk_b[0] * F[r] + mk_b[1] * F[n + r] + mk_b[2] * F[2 * n + r]);
  if (!Ja)
    return 0;
  /* side 0: d/dya, 1: d/dyb, 2: d/du.  dY_q = v-part + h (xa dFa + xb dFb)
   * (+ 2h/3 (dF_3 - dF_4) for Y5), dF_q = J_q dY_q (+ Fu_q for u). */
  for (side = 0; side < 3; side++) {
    const int w = side < 2 ? n : nu;
    const double *dFa = side == 0 ? iv->Ja : side == 1 ? NULL : iv->Fua;
    const double *dFb = side == 1 ? iv->Jb : side == 0 ? NULL : iv->Fub;
    double *out = side == 0 ? Ja : side == 1 ? Jb : Ju;
    const size_t blk = (size_t)n * w;
    if (w == 0)
      continue;
    for (q = 0; q < 3; q++) {
      double *d = D + q * blk, *g = G + q * blk;
      const double ca = h * mk_xa[q], cb = h * mk_xb[q];
      size_t e;
      memset(d, 0, sizeof(double) * blk);
      if (side < 2) {
        const double cv = side == 0 ? 1.0 - mk_v[q] : mk_v[q];
        for (r = 0; r < n; r++)
          d[r * w + r] = cv;
      }
      if (dFa)
        for (e = 0; e < blk; e++)
          d[e] += ca * dFa[e];
      if (dFb)
        for (e = 0; e < blk; e++)
          d[e] += cb * dFb[e];
      if (q == 2)
        for (e = 0; e < blk; e++)
          d[e] += h * (2.0 / 3.0) * (G[e] - G[blk + e]);
      if (side == 2)
        memcpy(g, Fu + (size_t)q * n * nu, sizeof(double) * blk);
      else
        memset(g, 0, sizeof(double) * blk);
      mk_gemm(n, w, 1.0, J + (size_t)q * nn, d, g);
    }
    {
      const double c7 = -h * 7.0 / 90.0, b0 = -h * mk_b[0], b1 = -h * mk_b[1],
                   b2 = -h * mk_b[2];
      size_t e;
      for (e = 0; e < blk; e++)
        out[e] = b0 * G[e] + b1 * G[blk + e] + b2 * G[2 * blk + e];
      if (dFa)
        for (e = 0; e < blk; e++)
          out[e] += c7 * dFa[e];
      if (dFb)
        for (e = 0; e < blk; e++)
          out[e] += c7 * dFb[e];
      if (side < 2)
        for (r = 0; r < n; r++)
          out[r * w + r] += side == 0 ? -1.0 : 1.0;
    }
  }
  return 0;
}

/* The continuous extension: y' ~ the quartic through the slopes at
 * s = 0, 1/4, 1/2, 3/4, 1 (Lagrange basis L_i, integrals I_i below), and
 *   S(s) = ya + h sum_i I_i(s) F_i + (3 s^2 - 2 s^3) delta,
 *   delta = yb - ya - h sum_i I_i(1) F_i,
 * so S(0) = ya, S(1) = yb and S' = F at both nodes: C1 on the mesh.  With
 * the stages' slopes (O(h^4)) S is O(h^5); one sweep that takes the
 * slopes at S(1/4), S(1/2), S(3/4) instead makes S O(h^6) and its
 * residual S' - F(S) O(h^5). */
static const double mk_I[5][5] = { /* coefficients of s^1 .. s^5 */
    {1.0, -25.0 / 6.0, 70.0 / 9.0, -20.0 / 3.0, 32.0 / 15.0},
    {0.0, 8.0, -208.0 / 9.0, 24.0, -128.0 / 15.0},
    {0.0, -6.0, 76.0 / 3.0, -32.0, 64.0 / 5.0},
    {0.0, 8.0 / 3.0, -112.0 / 9.0, 56.0 / 3.0, -128.0 / 15.0},
    {0.0, -0.5, 22.0 / 9.0, -4.0, 32.0 / 15.0}};
static const double mk_w[5] = {7.0 / 90.0, 16.0 / 45.0, 2.0 / 15.0,
                               16.0 / 45.0, 7.0 / 90.0};

/* S and dS/dtau at s from the five slopes Fs[i] (pointers); as mk_stage,
 * in tau or in t alike. */
static void mk_ext(int n, double h, const double *ya, const double *yb,
                   const double *const *Fs, double s, double *y, double *dy) {
  double I[5], L[5];
  const double bw = 3.0 * s * s - 2.0 * s * s * s, dbw = 6.0 * s * (1.0 - s);
  int i, j;
  for (i = 0; i < 5; i++) {
    const double *a = mk_I[i];
    I[i] = s * (a[0] + s * (a[1] + s * (a[2] + s * (a[3] + s * a[4]))));
    L[i] = a[0] + s * (2 * a[1] + s * (3 * a[2] + s * (4 * a[3] + s * 5 * a[4])));
  }
  for (j = 0; j < n; j++) {
    double qi = 0.0, qs = 0.0, qd = 0.0, delta;
    for (i = 0; i < 5; i++) {
      qi += mk_w[i] * Fs[i][j];
      qs += I[i] * Fs[i][j];
      qd += L[i] * Fs[i][j];
    }
    delta = yb[j] - ya[j] - h * qi;
    if (y)
      y[j] = ya[j] + h * qs + bw * delta;
    if (dy)
      dy[j] = qd + dbw * delta / h;
  }
}

static void mirk6_eval(const mrt_ival *iv, const double *const *Fs, double s,
                       double *y, double *dy) {
  mk_ext(iv->C->n, iv->h, iv->ya, iv->yb, Fs, s, y, dy);
}

/* The accurate slopes: Fs[0..4] at s = 0, 1/4, 1/2, 3/4, 1, using work
 * Y [3n], F [3n]. */
static int mirk6_slopes(const mrt_ival *iv, double *Y, double *F,
                        const double **Fs) {
  mrt_colloc *C = iv->C;
  const int n = C->n;
  static const double sq[3] = {0.25, 0.5, 0.75};
  int q;
  if (mirk6_stages(iv, Y, F, NULL, NULL))
    return 1;
  /* first extension from the stages (F3 at 1/4, F5 at 1/2, F4 at 3/4);
   * its values at the three points go to Y, their slopes over F */
  Fs[0] = iv->Fa;
  Fs[1] = F;
  Fs[2] = F + 2 * n;
  Fs[3] = F + n;
  Fs[4] = iv->Fb;
  for (q = 0; q < 3; q++)
    mirk6_eval(iv, Fs, sq[q], Y + (size_t)q * n, NULL);
  for (q = 0; q < 3; q++)
    if (mrt_colloc_point(C, iv->phase, iv->tau_a + sq[q] * iv->h,
                         Y + (size_t)q * n, F + (size_t)q * n, NULL, NULL))
      return 1;
  Fs[1] = F;
  Fs[2] = F + n;
  Fs[3] = F + 2 * n;
  return 0;
}

/* Residual r = S' - f(t, S) of the O(h^6) extension at the 4-point Gauss
 * points (r vanishes at the nodes; its leading term vanishes at s = 1/4,
 * 1/2, 3/4, so the Lobatto points of Simpson's estimate would miss it;
 * for that leading term the Gauss rule overestimates the integral by
 * 1.45), scaled and integrated as simpson_defect. */
static int mirk6_defect(const mrt_ival *iv, double rtol, double atol,
                        double *res) {
  mrt_colloc *C = iv->C;
  const int n = C->n;
  const double len = C->len[iv->phase];
  const double thr = atol / rtol;
  static const double gx[4] = {0.069431844202973712, 0.33000947820757187,
                               0.66999052179242813, 0.93056815579702629};
  static const double gw[4] = {0.17392742256872693, 0.32607257743127307,
                               0.32607257743127307, 0.17392742256872693};
  double *Y = C->swork, *F = Y + 3 * n, *S = F + 3 * n;
  double *dS = S + n, *Fq = dS + n;
  const double *Fs[5];
  double sum = 0.0;
  int q, j;
  if (mirk6_slopes(iv, Y, F, Fs))
    return 1;
  for (q = 0; q < 4; q++) {
    mirk6_eval(iv, Fs, gx[q], S, dS);
    if (mrt_colloc_point(C, iv->phase, iv->tau_a + gx[q] * iv->h, S, Fq,
                         NULL, NULL))
      return 1;
    for (j = 0; j < n; j++) {
      double fj = Fq[j] / len, rj = (dS[j] - Fq[j]) / len;
      double sc = fabs(fj) > thr ? fabs(fj) : thr;
      rj /= sc;
      sum += 2.0 * gw[q] * rj * rj; /* weights on [-1,1] as Simpson's */
    }
  }
  *res = sqrt(0.5 * iv->h * fabs(len) * sum);
  return 0;
}

int mrt_mirk6_inner(const mrt_problem *P, int k, double ta, double ht,
                    const double *par, const double *unk, const double *ya,
                    const double *yb, const double *fa, const double *fb,
                    double *y, double *work) {
  const int n = P->n_state;
  static const double sc[3] = {0.25, 0.75, 0.5}, sq[3] = {0.25, 0.5, 0.75};
  double *F = work, *Y = work + 3 * n;
  const double *Fs[5];
  int q, j;
  for (q = 0; q < 3; q++) {
    mk_stage(q, n, ht, ya, yb, fa, fb, F, Y + (size_t)q * n);
    P->rhs(k, ta + sc[q] * ht, Y + (size_t)q * n, par, unk, F + (size_t)q * n);
  }
  Fs[0] = fa;
  Fs[1] = F;
  Fs[2] = F + 2 * n;
  Fs[3] = F + n;
  Fs[4] = fb;
  for (q = 0; q < 3; q++)
    mk_ext(n, ht, ya, yb, Fs, sq[q], Y + (size_t)q * n, NULL);
  for (q = 0; q < 3; q++)
    P->rhs(k, ta + sq[q] * ht, Y + (size_t)q * n, par, unk, F + (size_t)q * n);
  Fs[1] = F;
  Fs[2] = F + n;
  Fs[3] = F + 2 * n;
  for (q = 0; q < 3; q++)
    mk_ext(n, ht, ya, yb, Fs, sq[q], y + (size_t)q * n, NULL);
  for (j = 0; j < 3 * n; j++)
    if (!isfinite(y[j]))
      return 1;
  return 0;
}

static const mrt_scheme mirk6 = {"mirk6 (Cash-Singhal, order 6)", 6, 5.5,
                                 mirk6_interval, mirk6_defect};

const mrt_scheme *mrt_scheme_mirk6(void) { return &mirk6; }

size_t mrt_scheme_work(int n, int nu) {
  const size_t nx = (size_t)nu + 1, w = (size_t)n > nx ? (size_t)n : nx;
  /* mirk6: Y, F [3n each], J [3n^2], Fu [3n*nx], D, G [3n*w each]; its
   * defect: 10n; Simpson's: n (6 + n + 2 nx) */
  return (size_t)n * (10 + 3 * (size_t)n + 3 * nx + 6 * w) +
         (size_t)n * (6 + (size_t)n + 2 * nx);
}

const mrt_scheme *mrt_scheme_get(int kind) {
  return kind == MRT_SCHEME_MIRK6 ? &mirk6 : &lobatto3;
}

/* ------------------------------------------------------------------ */
/* System setup                                                         */
/* ------------------------------------------------------------------ */

int mrt_colloc_init(mrt_colloc *C, const mrt_problem *P) {
  const int n = P->n_state, nu = P->n_unknown, m = P->n_phase;
  const int nbc = P->n_bc;
  const size_t ne = (size_t)2 * m * n;
  memset(C, 0, sizeof *C);
  C->P = P;
  C->sch = mrt_scheme_lobatto3();
  C->n = n;
  C->nu = nu;
  C->m = m;
  C->nbc = nbc;
  C->off = xcalloc((size_t)m + 1, sizeof(int));
  C->start = xcalloc((size_t)m, sizeof(double));
  C->len = xcalloc((size_t)m, sizeof(double));
  C->dstart = xcalloc((size_t)m * nu, sizeof(double));
  C->dlen = xcalloc((size_t)m * nu, sizeof(double));
  C->f = xcalloc((size_t)n, sizeof(double));
  C->fy = xcalloc((size_t)n * n, sizeof(double));
  C->fu = xcalloc((size_t)n * nu, sizeof(double));
  C->ft = xcalloc((size_t)n, sizeof(double));
  C->ends = xcalloc(ne, sizeof(double));
  C->g = xcalloc((size_t)nbc, sizeof(double));
  C->dgde = xcalloc((size_t)nbc * ne, sizeof(double));
  C->dgdu = xcalloc((size_t)nbc * nu, sizeof(double));
  C->blk = xcalloc((size_t)n * (2 + 2 * n + nu), sizeof(double));
  C->swork = xcalloc(mrt_scheme_work(n, nu), sizeof(double));
  C->fscl = xcalloc((size_t)m * n, sizeof(double));
  C->cpar = -1;
  C->nux = nu;
  C->n_param = P->n_param;
  C->parw = xcalloc((size_t)P->n_param, sizeof(double));
  C->fp = xcalloc((size_t)n * P->n_param, sizeof(double));
  C->dstart_p = xcalloc((size_t)m * P->n_param, sizeof(double));
  C->dlen_p = xcalloc((size_t)m * P->n_param, sizeof(double));
  C->dgdp = xcalloc((size_t)nbc * P->n_param, sizeof(double));
  C->bpar = xcalloc((size_t)P->n_param, sizeof(double));
  C->bunk = xcalloc((size_t)nu, sizeof(double));
  C->csrc = xcalloc((size_t)nu + 1, sizeof(int));
  if (!C->bpar || !C->bunk || !C->csrc ||
      !C->off || !C->start || !C->len || !C->dstart || !C->dlen || !C->f ||
      !C->fy || !C->fu || !C->ft || !C->ends || !C->g || !C->dgde ||
      !C->dgdu || !C->blk || !C->swork || !C->fscl || !C->parw || !C->fp ||
      !C->dstart_p || !C->dlen_p || !C->dgdp) {
    mrt_colloc_free(C);
    return MRT_ENOMEM;
  }
  for (int u = 0; u < nu; u++)
    C->csrc[u] = -1 - u;
  return MRT_OK;
}

void mrt_colloc_free(mrt_colloc *C) {
  free(C->off);
  free(C->tau);
  free(C->start);
  free(C->len);
  free(C->dstart);
  free(C->dlen);
  free(C->F);
  free(C->J);
  free(C->Fu);
  free(C->f);
  free(C->fy);
  free(C->fu);
  free(C->ft);
  free(C->ends);
  free(C->g);
  free(C->dgde);
  free(C->dgdu);
  free(C->blk);
  free(C->swork);
  free(C->rowptr);
  free(C->colind);
  free(C->fscl);
  free(C->parw);
  free(C->fp);
  free(C->dstart_p);
  free(C->dlen_p);
  free(C->dgdp);
  free(C->arc_w);
  free(C->arc_x0);
  free(C->bpar);
  free(C->bunk);
  free(C->csrc);
  memset(C, 0, sizeof *C);
  C->cpar = -1;
}

/* May entry (r, e) of dgde / (r, u) of dgdu be nonzero?  NULL masks are
 * dense. */
static int mask_end(const mrt_problem *P, int ne, int r, int e) {
  return !P->bc_mask_ends || P->bc_mask_ends[(size_t)r * ne + e];
}

/* Does condition r have an entry in column c of the unknown block?  A
 * parameter's column (freed, or the border) is dense. */
static int bc_col(const mrt_colloc *C, int r, int c) {
  const int src = C->csrc[c];
  if (c >= C->nu || src >= 0 || !C->P->bc_mask_unk)
    return 1;
  return C->P->bc_mask_unk[(size_t)r * C->nu + (-1 - src)] != 0;
}

static int bc_row_of(const mrt_colloc *C, int r) {
  const int n = C->n, mn = C->m * n;
  if (r < mn)
    return C->off[r / n] * n + r % n;
  return C->N * n + (r - mn);
}

/* Column of ends entry e. */
static int64_t end_col(const mrt_colloc *C, int e) {
  const int n = C->n;
  const int k = e / (2 * n), side = (e / n) % 2, j = e % n;
  const int node = side ? C->off[k + 1] - 1 : C->off[k];
  return (int64_t)node * n + j;
}

int mrt_colloc_set_mesh(mrt_colloc *C, const int *off, const double *tau) {
  const mrt_problem *P = C->P;
  const int n = C->n, nu = C->nu, m = C->m;
  const int ne = 2 * m * n;
  const int nux = C->nux, next = C->next;
  int N = off[m], NX = N * n + nux;
  int k, p, r, e, u, j;
  int64_t nnz = 0, pos;
  int64_t *cnt;
  if (N == C->N && C->rowptr && C->pattern_next == next &&
      memcmp(off, C->off, sizeof(int) * (size_t)(m + 1)) == 0) {
    /* same pattern: only the node positions may differ */
    memcpy(C->tau, tau, sizeof(double) * (size_t)N);
    return MRT_OK;
  }
  if (N > C->cap_N) {
    /* geometric growth: a refining sweep reallocates a few times only */
    const int cN = N > C->cap_N + C->cap_N / 2 ? N : C->cap_N + C->cap_N / 2;
    double *nt = realloc(C->tau, sizeof(double) * (size_t)cN);
    double *nF = nt ? realloc(C->F, sizeof(double) * (size_t)cN * n) : NULL;
    double *nJ;
    double *nFu;
    if (nt)
      C->tau = nt;
    if (nF)
      C->F = nF;
    nJ = nF ? realloc(C->J, sizeof(double) * (size_t)cN * n * n) : NULL;
    if (nJ)
      C->J = nJ;
    nFu = nJ ? realloc(C->Fu, sizeof(double) * ((size_t)cN * n * (nu + 1) + 1))
             : NULL;
    if (nFu)
      C->Fu = nFu;
    if (!nFu)
      return MRT_ENOMEM;
    free(C->rowptr);
    free(C->arc_w);
    free(C->arc_x0);
    /* room for the border in every mode */
    C->rowptr = malloc(sizeof(int64_t) * ((size_t)cN * n + nu + 2));
    C->arc_w = malloc(sizeof(double) * ((size_t)cN * n + nu + 1));
    C->arc_x0 = malloc(sizeof(double) * ((size_t)cN * n + nu + 1));
    if (!C->rowptr || !C->arc_w || !C->arc_x0)
      return MRT_ENOMEM;
    C->cap_N = cN;
  }
  memcpy(C->off, off, sizeof(int) * (size_t)(m + 1));
  memcpy(C->tau, tau, sizeof(double) * (size_t)N);
  C->N = N;
  C->NX = NX;
  /* row counts */
  cnt = C->rowptr + 1;
  for (k = 0; k < m; k++)
    for (p = off[k] + 1; p < off[k + 1]; p++)
      for (j = 0; j < n; j++)
        cnt[p * n + j] = 2 * n + nux;
  for (r = 0; r < C->nbc; r++) {
    int64_t c = 0;
    for (e = 0; e < ne; e++)
      c += mask_end(P, ne, r, e);
    for (u = 0; u < nux; u++)
      c += bc_col(C, r, u);
    cnt[bc_row_of(C, r)] = c;
  }
  if (next)
    cnt[NX - 1] = NX; /* the arclength row is dense */
  C->rowptr[0] = 0;
  for (r = 0; r < NX; r++)
    C->rowptr[r + 1] += C->rowptr[r];
  nnz = C->rowptr[NX];
  if (nnz > C->cap_nnz) {
    int64_t cnz = nnz > C->cap_nnz + C->cap_nnz / 2 ? nnz
                                                    : C->cap_nnz + C->cap_nnz / 2;
    int64_t *nc = realloc(C->colind, sizeof(int64_t) * (size_t)cnz);
    if (!nc)
      return MRT_ENOMEM;
    C->colind = nc;
    C->cap_nnz = cnz;
  }
  C->nnz = nnz;
  for (k = 0; k < m; k++)
    for (p = off[k] + 1; p < off[k + 1]; p++)
      for (j = 0; j < n; j++) {
        int64_t *ci = C->colind + C->rowptr[p * n + j];
        int c;
        for (c = 0; c < 2 * n; c++)
          ci[c] = (int64_t)(p - 1) * n + c;
        for (u = 0; u < nux; u++)
          ci[2 * n + u] = (int64_t)N * n + u;
      }
  for (r = 0; r < C->nbc; r++) {
    pos = C->rowptr[bc_row_of(C, r)];
    for (e = 0; e < ne; e++)
      if (mask_end(P, ne, r, e))
        C->colind[pos++] = end_col(C, e);
    for (u = 0; u < nux; u++)
      if (bc_col(C, r, u))
        C->colind[pos++] = (int64_t)N * n + u;
  }
  if (next) {
    pos = C->rowptr[NX - 1];
    for (r = 0; r < NX; r++)
      C->colind[pos + r] = r;
  }
  C->pattern_next = next;
  return MRT_OK;
}

/* Where every column of the unknown block comes from (the map). */
static void colloc_columns(mrt_colloc *C) {
  int c;
  C->need_p = 0;
  for (c = 0; c < C->nux; c++) {
    if (c < C->nu)
      C->csrc[c] = C->W ? C->W->ucol[c] : -1 - c;
    else
      C->csrc[c] = C->W ? C->W->pcol[C->cpar] : C->cpar;
    if (C->csrc[c] >= 0)
      C->need_p = 1;
  }
}

static int colloc_map(mrt_colloc *C, const mrt_view *W, int cpar) {
  const mrt_problem *P = C->P;
  if (cpar >= P->n_param)
    return MRT_EINVAL;
  C->W = W;
  C->cpar = cpar;
  C->next = cpar >= 0;
  C->nux = C->nu + C->next;
  colloc_columns(C);
  if (C->need_p && !(P->rhs_pjac && P->bc_pjac && P->bounds_pjac))
    return MRT_EINVAL;
  return MRT_OK;
}

int mrt_colloc_set_border(mrt_colloc *C, int cpar) {
  if (colloc_map(C, C->W, cpar)) {
    colloc_map(C, C->W, -1);
    return MRT_EINVAL;
  }
  return MRT_OK;
}

int mrt_colloc_set_view(mrt_colloc *C, const mrt_view *W) {
  if (colloc_map(C, W, C->cpar)) {
    colloc_map(C, NULL, C->cpar);
    return MRT_EINVAL;
  }
  return MRT_OK;
}

/* ------------------------------------------------------------------ */
/* Residual and Jacobian                                                */
/* ------------------------------------------------------------------ */

static void fill_ends(mrt_colloc *C, const double *x) {
  const int n = C->n;
  int k;
  for (k = 0; k < C->m; k++) {
    memcpy(C->ends + (size_t)(2 * k) * n, x + (size_t)C->off[k] * n,
           sizeof(double) * (size_t)n);
    memcpy(C->ends + (size_t)(2 * k + 1) * n,
           x + (size_t)(C->off[k + 1] - 1) * n, sizeof(double) * (size_t)n);
  }
}

static void set_bad_bc(mrt_colloc *C, int r, double v, int in_jac) {
  if (C->bad.kind)
    return;
  C->bad.kind = 2;
  C->bad.phase = -1;
  C->bad.index = r;
  C->bad.t = 0.0;
  C->bad.value = v;
  C->bad.in_jac = in_jac;
}

int mrt_colloc_residual(mrt_colloc *C, const double *x, double *res) {
  const int n = C->n;
  int k, p, r;
  mrt_ival iv;
  if (mrt_colloc_nodes(C, x, 0))
    return 1;
  for (k = 0; k < C->m; k++)
    for (p = C->off[k]; p < C->off[k + 1] - 1; p++) {
      mrt_colloc_ival(C, x, k, p, 0, &iv);
      if (C->sch->interval(&iv, res + (size_t)(p + 1) * n, NULL, NULL, NULL))
        return 1;
    }
  fill_ends(C, x);
  C->P->bc(C->ends, C->cbp, C->cbu, C->g);
  for (r = 0; r < C->nbc; r++) {
    if (!isfinite(C->g[r])) {
      set_bad_bc(C, r, C->g[r], 0);
      return 1;
    }
    res[bc_row_of(C, r)] = C->g[r];
  }
  if (C->next) {
    double a = -C->arc_ds;
    int i;
    for (i = 0; i < C->NX; i++)
      a += C->arc_w[i] * (x[i] - C->arc_x0[i]);
    res[C->NX - 1] = a;
  }
  return 0;
}

int mrt_colloc_jacobian(mrt_colloc *C, const double *x, double *data) {
  const mrt_problem *P = C->P;
  const int n = C->n, nu = C->nu, nux = C->nux, ne = 2 * C->m * n;
  double *phi = C->blk, *Ja = phi + n, *Jb = Ja + n * n, *Ju = Jb + n * n;
  int k, p, r, j, e, u;
  mrt_ival iv;
  if (mrt_colloc_nodes(C, x, 1))
    return 1;
  for (k = 0; k < C->m; k++)
    for (p = C->off[k]; p < C->off[k + 1] - 1; p++) {
      mrt_colloc_ival(C, x, k, p, 1, &iv);
      if (C->sch->interval(&iv, phi, Ja, Jb, Ju))
        return 1;
      for (j = 0; j < n; j++) {
        double *d = data + C->rowptr[(p + 1) * n + j];
        memcpy(d, Ja + j * n, sizeof(double) * (size_t)n);
        memcpy(d + n, Jb + j * n, sizeof(double) * (size_t)n);
        if (nux)
          memcpy(d + 2 * n, Ju + j * nux, sizeof(double) * (size_t)nux);
      }
    }
  fill_ends(C, x);
  memset(C->dgde, 0, sizeof(double) * (size_t)C->nbc * ne);
  if (nu)
    memset(C->dgdu, 0, sizeof(double) * (size_t)C->nbc * nu);
  P->bc_jac(C->ends, C->cbp, C->cbu, C->dgde, C->dgdu);
  if (C->need_p)
    P->bc_pjac(C->ends, C->cbp, C->cbu, C->dgdp);
  for (r = 0; r < C->nbc; r++) {
    int64_t pos = C->rowptr[bc_row_of(C, r)];
    for (e = 0; e < ne; e++)
      if (mask_end(P, ne, r, e)) {
        double v = C->dgde[(size_t)r * ne + e];
        if (!isfinite(v)) {
          set_bad_bc(C, r, v, 1);
          return 1;
        }
        data[pos++] = v;
      }
    for (u = 0; u < nux; u++)
      if (bc_col(C, r, u)) {
        const int src = C->csrc[u];
        double v = src < 0 ? C->dgdu[(size_t)r * nu + (-1 - src)]
                           : C->dgdp[(size_t)r * C->n_param + src];
        if (!isfinite(v)) {
          set_bad_bc(C, r, v, 1);
          return 1;
        }
        data[pos++] = v;
      }
  }
  if (C->next)
    memcpy(data + C->rowptr[C->NX - 1], C->arc_w,
           sizeof(double) * (size_t)C->NX);
  return 0;
}

int mrt_colloc_defects(mrt_colloc *C, const double *x, double rtol,
                       double atol, double *res) {
  int k, p;
  mrt_ival iv;
  for (k = 0; k < C->m; k++)
    for (p = C->off[k]; p < C->off[k + 1] - 1; p++) {
      mrt_colloc_ival(C, x, k, p, 0, &iv);
      if (C->sch->defect(&iv, rtol, atol, &res[p - k]))
        return 1;
    }
  return 0;
}

void mrt_colloc_interp(mrt_colloc *C, const double *x, int k, double tau,
                       double *y) {
  int lo = C->off[k], hi = C->off[k + 1] - 1;
  mrt_ival iv;
  double s;
  while (hi - lo > 1) {
    int mid = (lo + hi) / 2;
    if (C->tau[mid] <= tau)
      lo = mid;
    else
      hi = mid;
  }
  mrt_colloc_ival(C, x, k, lo, 0, &iv);
  s = (tau - iv.tau_a) / iv.h;
  /* The cubic Hermite through the node values and slopes, for every
   * scheme: the carried values are only Newton's guess on the new mesh,
   * and the Hermite never evaluates f off the nodes.  mirk6's own O(h^6)
   * extension does (at its stage points), and next to a membrane pole
   * (1/x^3 terms at x ~ 1e-4) those evaluations made guesses from which
   * full Newton steps failed on every refinement pass: the tether's first
   * solve took 21 passes, 364 iterations and 386 nodes with it, 7 passes,
   * 32 iterations and 42 nodes with the Hermite, and the whole sweep
   * half the time, the force within 2e-6 pN of the converged one either
   * way. */
  simpson_interp(&iv, s, y, NULL);
}

/* ------------------------------------------------------------------ */
/* Naming rows for messages                                             */
/* ------------------------------------------------------------------ */

void mrt_colloc_name_row(const mrt_colloc *C, int row, mrt_report *rep) {
  const mrt_problem *P = C->P;
  const int n = C->n;
  int p, j, k;
  if (C->next && row == C->NX - 1) {
    rep->row_kind = 3;
    rep->phase = -1;
    rep->index = 0;
    rep->line = 0;
    rep->t = 0.0;
    return;
  }
  if (row >= C->N * n) {
    int r = C->m * n + (row - C->N * n);
    rep->row_kind = 2;
    rep->phase = -1;
    rep->index = r;
    rep->line = P->bc_line ? P->bc_line[r] : 0;
    rep->t = 0.0;
    return;
  }
  p = row / n;
  j = row % n;
  for (k = 0; k < C->m - 1 && p >= C->off[k + 1]; k++)
    ;
  if (p == C->off[k]) {
    int r = k * n + j;
    rep->row_kind = 2;
    rep->phase = -1;
    rep->index = r;
    rep->line = P->bc_line ? P->bc_line[r] : 0;
    rep->t = 0.0;
    return;
  }
  rep->row_kind = 1;
  rep->phase = k;
  rep->index = j;
  rep->line = P->rhs_line ? P->rhs_line[k * n + j] : 0;
  rep->t = C->start[k] + C->len[k] * 0.5 * (C->tau[p - 1] + C->tau[p]);
}

void mrt_describe_row(const mrt_problem *P, const mrt_report *rep, char *buf,
                      size_t cap) {
  if (rep->row_kind == 1) {
    const char *sn = (rep->index >= 0 && P->states) ? P->states[rep->index].name
                                                     : "?";
    const char *pn = (P->phases && rep->phase >= 0) ? P->phases[rep->phase].name
                                                     : "?";
    if (rep->index < 0)
      snprintf(buf, cap, "bounds of phase '%s'", pn ? pn : "?");
    else
      snprintf(buf, cap, "ODE for state '%s' (spec line %d) at %s=%.6g in phase '%s'",
               sn ? sn : "?", rep->line, P->indep ? P->indep : "t", rep->t,
               pn ? pn : "?");
  } else if (rep->row_kind == 2) {
    const char *txt =
        (P->bc_text && P->bc_text[rep->index]) ? P->bc_text[rep->index] : "";
    if (txt[0])
      snprintf(buf, cap, "condition %d '%s' (spec line %d)", rep->index + 1,
               txt, rep->line);
    else
      snprintf(buf, cap, "condition %d (spec line %d)", rep->index + 1,
               rep->line);
  } else if (rep->row_kind == 3) {
    snprintf(buf, cap, "the arclength condition of the continuation");
  } else {
    snprintf(buf, cap, "unknown row");
  }
}
