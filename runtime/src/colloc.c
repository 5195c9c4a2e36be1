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
 * and nothing is allocated while Newton runs; an interval's n rows are
 * consecutive there and its scheme writes them in place.  Node values
 * (F, J, Fu) are computed once per evaluation and shared by the two
 * neighbouring intervals; the scheme functions only add interior points.
 * The residual's node and stage rhs values stay in a cache that a
 * Jacobian or the defects at the same point reuse (cache_hit).  Where a
 * point needs f and its Jacobians at once, one rhs_fused call (ABI 4)
 * gives all three; rhs_pjac is skipped where rhs_pmask says no column
 * the unknown block takes from it can be nonzero.  Both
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
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

static void *xcalloc(size_t count, size_t size) {
  return calloc(count ? count : 1, size ? size : 1);
}

#if defined(__GNUC__)
#define MK_INLINE static inline __attribute__((always_inline))
#else
#define MK_INLINE static inline
#endif

/* Before the loops of the small kernels: with the length a constant (n =
 * 6 inlined) gcc unrolls them completely, up to the 18 iterations of a
 * point Jacobian's check (-O2 alone kept loops of three pairs, a third of
 * their instructions the loop's own); the operations are the same, so
 * are the numbers. */
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 8
#define MK_UNROLL _Pragma("GCC unroll 18")
#else
#define MK_UNROLL
#endif

/* Small vector kernels, in pairs (restrict: gcc's -O2 pairs them into
 * 2-wide vector operations; every entry is computed as written, so the
 * numbers are those of the plain loops).  The callers inline them with
 * n = 6 (every shipped spec) where the length is the state count, so the
 * loops are unrolled; other n take the general copy. */

/* y = a x; returns the sum of the y[j]: not finite if some y[j] is not
 * finite (and, rarely, when finite values of ~1e307 overflow it: the
 * callers then look at each entry before they call the point bad).
 * Scalar on purpose (y and x may alias, so it is not paired): x is what
 * a generated kernel has just stored as doubles, and a 16-byte load of
 * two fresh 8-byte stores cannot be forwarded from the store buffer (a
 * paired form took 3% of ./pull's time on those loads alone). */
static inline double vscale_chk(double *y, const double *x, double a, int n) {
  /* the two halves side by side, each entry loaded before it or its
   * partner is stored (so y == x works as before), with a sum each: the
   * one sum's chain of additions (4 cycles each, 36 for a point
   * Jacobian) was the loop's critical path.  Not neighbours: gcc pairs
   * neighbours into the 16-byte loads said above (that form ran 4%
   * slower on ./pull with fewer instructions; docs/performance.md,
   * "Kernels, round 3") */
  const int hn = n / 2;
  double c0 = 0.0, c1 = 0.0;
  int j;
  MK_UNROLL
  for (j = 0; j < hn; j++) {
    const double v0 = a * x[j], v1 = a * x[hn + j];
    y[j] = v0;
    y[hn + j] = v1;
    c0 += v0;
    c1 += v1;
  }
  if (2 * hn < n) {
    const double v = a * x[n - 1];
    y[n - 1] = v;
    c0 += v;
  }
  return c0 + c1;
}

/* y = a x */
MK_INLINE void vscale(double *restrict y, const double *restrict x, double a,
                      int n) {
  int j = 0;
  MK_UNROLL
  for (; j + 2 <= n; j += 2) {
    y[j] = a * x[j];
    y[j + 1] = a * x[j + 1];
  }
  if (j < n)
    y[j] = a * x[j];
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

/* F = len f from C->f (the rhs at (k, t)); 1 if some F[j] is not finite. */
MK_INLINE int point_f_take(mrt_colloc *C, int k, double t, double *F) {
  const int n = C->n;
  const double len = C->len[k];
  const double *f = C->f;
  /* not finite if some F[j] is not (or their sum overflows) */
  const double chk = n == 6 ? vscale_chk(F, f, len, 6)
                            : vscale_chk(F, f, len, n);
  int j;
  if (!isfinite(chk)) {
    for (j = 0; j < n && isfinite(F[j]); j++)
      ;
    if (j == n) /* all finite: the sum overflowed */
      return 0;
    set_bad_ode(C, k, j, t, F[j], 0);
    return 1;
  }
  return 0;
}

/* F = len f at (k, tau, y), f into C->f. */
MK_INLINE int point_f(mrt_colloc *C, int k, double tau, const double *y,
                     double *F) {
  const double t = C->start[k] + C->len[k] * tau;
  C->P->rhs(k, t, y, C->cbp, C->cbu, C->f);
  C->rhs_evals++;
  return point_f_take(C, k, t, F);
}

/* Whether phase k needs rhs_pjac: some column of the unknown block is a
 * parameter's whose dfdp column may be nonzero there (rhs_pmask). */
static int point_need_p(const mrt_colloc *C, int k) {
  const unsigned char *mask = C->P->rhs_pmask;
  int c;
  if (!C->need_p)
    return 0;
  if (!mask)
    return 1;
  for (c = 0; c < C->nux; c++)
    if (C->csrc[c] >= 0 && mask[k * C->n_param + C->csrc[c]])
      return 1;
  return 0;
}

/* The point Jacobians into C->fy, fu, ft (and C->fp where needed); with
 * f != NULL also the rhs into f, in one rhs_fused call when the problem
 * has it (the same values as rhs, rhs_jac and rhs_pjac). */
static void point_eval_jac(mrt_colloc *C, int k, double t, const double *y,
                           double *f) {
  const mrt_problem *P = C->P;
  const int np = point_need_p(C, k);
  if (P->rhs_fused) {
    P->rhs_fused(k, t, y, C->cbp, C->cbu, f, C->fy, C->fu, C->ft,
                 np ? C->fp : NULL);
  } else {
    if (f)
      P->rhs(k, t, y, C->cbp, C->cbu, f);
    P->rhs_jac(k, t, y, C->cbp, C->cbu, C->fy, C->fu, C->ft);
    if (np)
      P->rhs_pjac(k, t, y, C->cbp, C->cbu, C->fp);
  }
  if (f)
    C->rhs_evals++;
  C->jac_evals++;
}

/* J = dF/dy and Fu = dF/du (the unknown block's columns) at (k, tau),
 * from the point Jacobians in C->fy, fu, ft, fp and C->f the rhs there. */
MK_INLINE int point_jac_take_n(mrt_colloc *C, int k, double tau, double *J,
                               double *Fu, const int n) {
  static const double zero = 0.0; /* a dfdp column rhs_pmask says is +0 */
  const unsigned char *pmask = C->P->rhs_pmask;
  const int nu = C->nu, nux = C->nux, n_param = C->n_param;
  const double len = C->len[k];
  const double t = C->start[k] + len * tau;
  const double *f = C->f;
  int j, c;
  {
    /* not finite if some entry is not (or the sum overflows) */
    double chk = n == 6 ? vscale_chk(J, C->fy, len, 36)
                        : vscale_chk(J, C->fy, len, n * n);
    /* the unknowns' columns, the border's last: each the derivative by
     * the problem's unknown or parameter csrc[c] (the free-parameter map):
     * dF/dv = dlen/dv f + len (df/dv + f_t (dstart/dv + tau dlen/dv)) */
    for (c = 0; c < nux; c++) {
      const int r = C->csrc[c];
      const double *src;
      double dl, ds;
      int stride;
      if (r < 0) {
        const int u = -1 - r;
        dl = C->dlen[k * nu + u];
        ds = C->dstart[k * nu + u] + tau * dl;
        src = C->fu + u;
        stride = nu;
      } else {
        const int q = k * n_param + r;
        dl = C->dlen_p[q];
        ds = C->dstart_p[q] + tau * dl;
        src = C->fp + r;
        stride = n_param;
        if (pmask && !pmask[q]) { /* +0 as rhs_pjac would write it */
          src = &zero;
          stride = 0;
        }
      }
      MK_UNROLL
      for (j = 0; j < n; j++) {
        const double v = dl * f[j] + len * (src[(size_t)j * stride] +
                                             C->ft[j] * ds);
        Fu[j * nux + c] = v;
        chk += v;
      }
    }
    if (!isfinite(chk)) {
      /* the first row with a non-finite entry, named as before */
      for (j = 0; j < n; j++) {
        const double *Jr = J + (size_t)j * n;
        int bad = 0;
        for (c = 0; c < n; c++)
          bad |= !isfinite(Jr[c]);
        for (c = 0; c < nux; c++)
          bad |= !isfinite(Fu[j * nux + c]);
        if (bad)
          break;
      }
      if (j == n) /* all finite: the sum overflowed */
        return 0;
      for (c = 0; c < n && isfinite(J[(size_t)j * n + c]); c++)
        ;
      set_bad_ode(C, k, j, t, c < n ? J[(size_t)j * n + c] : NAN, 1);
      return 1;
    }
  }
  return 0;
}

/* the same with n = 6 a constant (every shipped spec: the loops unroll) */
MK_INLINE int point_jac_take(mrt_colloc *C, int k, double tau, double *J,
                             double *Fu) {
  return C->n == 6 ? point_jac_take_n(C, k, tau, J, Fu, 6)
                   : point_jac_take_n(C, k, tau, J, Fu, C->n);
}

/* J = dF/dy and Fu = dF/du (the unknown block's columns) at (k, tau, y),
 * with C->f the rhs there. */
static int point_jac(mrt_colloc *C, int k, double tau, const double *y,
                     double *J, double *Fu) {
  point_eval_jac(C, k, C->start[k] + C->len[k] * tau, y, NULL);
  return point_jac_take(C, k, tau, J, Fu);
}

/* point_f then point_jac at one point: one rhs_fused call (when the
 * problem has it) instead of rhs, rhs_jac and rhs_pjac. */
static int point_fjac(mrt_colloc *C, int k, double tau, const double *y,
                      double *F, double *J, double *Fu) {
  const double t = C->start[k] + C->len[k] * tau;
  if (!C->P->rhs_fused)
    return point_f(C, k, tau, y, F) || point_jac(C, k, tau, y, J, Fu);
  point_eval_jac(C, k, t, y, C->f);
  return point_f_take(C, k, t, F) || point_jac_take(C, k, tau, J, Fu);
}

int mrt_colloc_point(mrt_colloc *C, int k, double tau, const double *y,
                     double *F, double *J, double *Fu) {
  return J ? point_fjac(C, k, tau, y, F, J, Fu) : point_f(C, k, tau, y, F);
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

static int cache_vectors(const mrt_colloc *C);
static const mrt_scheme mirk6;

void mrt_colloc_bounds(mrt_colloc *C, const double *x) {
  colloc_at(C, x);
  /* other bounds than the cached stages' (a function of these vectors) */
  if (C->sc_ok && !cache_vectors(C))
    C->sc_ok = C->sc_dok = 0;
  C->P->bounds(C->cbp, C->cbu, C->start, C->len);
}

/* The stage cache (sc_*): the residual leaves, for its point x, the rhs
 * at every node (sc_fn [N n]) and every interval's stage points and rhs
 * values (sc_st [(N-1) 6n]: Y [3n], f [3n]); a Jacobian or the defects
 * with the same node states and the same vectors for the callbacks (KINSOL
 * asks for the Jacobian at the point whose residual it has just
 * evaluated; the defects and the sweep's tangent follow the last Newton
 * residual) take them instead of calling rhs again.  The key is what the
 * stages are a function of: the node states (sc_x), the problem's
 * parameters and unknowns as the callbacks get them (sc_cbp, sc_cbu,
 * whatever the border and the view), the scheme (sc_sch) and the mesh (a
 * new mesh, or bounds taken for other vectors, clear sc_ok).
 * colloc_at(C, x) first. */
static int cache_vectors(const mrt_colloc *C) {
  return (C->n_param == 0 || memcmp(C->cbp, C->sc_cbp, sizeof(double) *
                                                         (size_t)C->n_param) == 0) &&
         (C->nu == 0 ||
          memcmp(C->cbu, C->sc_cbu, sizeof(double) * (size_t)C->nu) == 0);
}

static int cache_hit(const mrt_colloc *C, const double *x) {
  return C->sc_ok && C->sc_sch == C->sch &&
         memcmp(x, C->sc_x, sizeof(double) * (size_t)C->N * C->n) == 0 &&
         cache_vectors(C);
}

int mrt_colloc_stage_cache(const mrt_colloc *C, const double *x,
                           const double *par, const double *unk,
                           const double **fn, const double **st,
                           const double **sl) {
  if (!cache_hit(C, x) || C->sc_sch != &mirk6 ||
      (C->n_param &&
       memcmp(par, C->cbp, sizeof(double) * (size_t)C->n_param) != 0) ||
      (C->nu && memcmp(unk, C->cbu, sizeof(double) * (size_t)C->nu) != 0))
    return 0;
  *fn = C->sc_fn;
  *st = C->sc_st;
  *sl = C->sc_dok ? C->sc_sl : NULL;
  return 1;
}

static void cache_keep(mrt_colloc *C, const double *x) {
  memcpy(C->sc_x, x, sizeof(double) * (size_t)C->N * C->n);
  if (C->n_param)
    memcpy(C->sc_cbp, C->cbp, sizeof(double) * (size_t)C->n_param);
  if (C->nu)
    memcpy(C->sc_cbu, C->cbu, sizeof(double) * (size_t)C->nu);
  C->sc_sch = C->sch;
  C->sc_ok = 1;
}

/* Node data at x; hit: the nodes' F (C->F) and rhs (sc_fn) are those of
 * x already, only the Jacobians are evaluated. */
static int colloc_nodes(mrt_colloc *C, const double *x, int jac, int hit) {
  const mrt_problem *P = C->P;
  const int n = C->n, nu = C->nu, m = C->m;
  int k, p;
  if (!hit)
    C->sc_ok = C->sc_dok = 0;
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
      double *fn = C->sc_fn + (size_t)p * n;
      double *Jp = C->J + (size_t)p * n * n;
      double *Fup = C->Fu + (size_t)p * n * C->nux;
      /* the rhs goes straight into (or is read from) its cache slot:
       * C->f points there for the call, no copy */
      double *const f0 = C->f;
      int bad;
      C->f = fn;
      if (hit)
        bad = jac && point_jac(C, k, C->tau[p], y, Jp, Fup);
      else
        bad = jac ? point_fjac(C, k, C->tau[p], y, C->F + (size_t)p * n, Jp,
                               Fup)
                  : point_f(C, k, C->tau[p], y, C->F + (size_t)p * n);
      C->f = f0;
      if (bad)
        return 1;
    }
  }
  return 0;
}

int mrt_colloc_nodes(mrt_colloc *C, const double *x, int jac) {
  return colloc_nodes(C, x, jac, 0);
}

/* mrt_colloc_ival's body, inlined into the interval loops below (a call
 * and its argument set-up per interval were ~2% of ./pull's residual) */
MK_INLINE void colloc_ival(mrt_colloc *C, const double *x, int k, int p,
                           int jac, mrt_ival *iv) {
  const int n = C->n, nu = C->nux;
  iv->C = C;
  iv->phase = k;
  iv->tau_a = C->tau[p];
  iv->h = C->tau[p + 1] - C->tau[p];
  iv->ya = x + (size_t)p * n;
  iv->yb = x + (size_t)(p + 1) * n;
  iv->Fa = C->F + (size_t)p * n;
  iv->Fb = C->F + (size_t)(p + 1) * n;
  iv->stg = C->sc_st + (size_t)p * 6 * n;
  iv->stg_ok = 0;
  iv->sl = NULL;
  if (jac) {
    iv->Ja = C->J + (size_t)p * n * n;
    iv->Jb = C->J + (size_t)(p + 1) * n * n;
    iv->Fua = C->Fu + (size_t)p * n * nu;
    iv->Fub = C->Fu + (size_t)(p + 1) * n * nu;
  } else {
    iv->Ja = iv->Jb = iv->Fua = iv->Fub = NULL;
  }
}

void mrt_colloc_ival(mrt_colloc *C, const double *x, int k, int p, int jac,
                     mrt_ival *iv) {
  colloc_ival(C, x, k, p, jac, iv);
}

/* ------------------------------------------------------------------ */
/* The Simpson / 3-stage Lobatto IIIA scheme (bvp4c)                    */
/* ------------------------------------------------------------------ */

static int simpson_interval(const mrt_ival *iv, double *phi, double *out) {
  mrt_colloc *C = iv->C;
  const int n = C->n, nu = C->nux; /* unknown columns, border included */
  const int W = 2 * n + nu;        /* row width of out: [ya | yb | u] */
  const double h = iv->h;
  double *ym = C->swork, *Fm = ym + n, *Jm = Fm + n, *Fum = Jm + n * n;
  double *dym = Fum + n * nu;
  int r, c, l, u;
  if (iv->stg && iv->stg_ok) {
    const double len = C->len[iv->phase];
    memcpy(ym, iv->stg, sizeof(double) * (size_t)n);
    for (r = 0; r < n; r++)
      Fm[r] = len * iv->stg[3 * n + r];
    memcpy(C->f, iv->stg + 3 * n, sizeof(double) * (size_t)n);
    if (out && point_jac(C, iv->phase, iv->tau_a + 0.5 * h, ym, Jm, Fum))
      return 1;
  } else {
    for (r = 0; r < n; r++)
      ym[r] = 0.5 * (iv->ya[r] + iv->yb[r]) + h / 8.0 * (iv->Fa[r] - iv->Fb[r]);
    if (out ? point_fjac(C, iv->phase, iv->tau_a + 0.5 * h, ym, Fm, Jm, Fum)
            : point_f(C, iv->phase, iv->tau_a + 0.5 * h, ym, Fm))
      return 1;
    if (iv->stg) {
      memcpy(iv->stg, ym, sizeof(double) * (size_t)n);
      memcpy(iv->stg + 3 * n, C->f, sizeof(double) * (size_t)n);
    }
  }
  for (r = 0; r < n; r++)
    phi[r] = iv->yb[r] - iv->ya[r] -
             h / 6.0 * (iv->Fa[r] + 4.0 * Fm[r] + iv->Fb[r]);
  if (!out)
    return 0;
  /* Ja = -I - h/6 (J_a + 2 Jm + h/2 Jm J_a), Jb = I - h/6 (J_b + 2 Jm -
   * h/2 Jm J_b): row by row as axpys over the nonzeros of Jm (rhs
   * Jacobians are usually sparse). */
  for (r = 0; r < n; r++) {
    const double *Jmr = Jm + r * n;
    double *Jar = out + (size_t)r * W, *Jbr = Jar + n;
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
        out[(size_t)r * W + 2 * n + u] =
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

/* o[0..w) += a B[0..w), in pairs (which compilers turn into 2-wide
 * vector operations at -O2; the same operations as one at a time) */
static inline void mk_axpy(double *restrict o, const double *restrict B,
                           double a, int w) {
  int c;
  for (c = 0; c + 2 <= w; c += 2) {
    o[c] += a * B[c];
    o[c + 1] += a * B[c + 1];
  }
  if (c < w)
    o[c] += a * B[c];
}

/* Stage q (0: s = 1/4, 1: 3/4, 2: 1/2) into y from the node values and
 * slopes (F: the earlier stages' slopes, F3 then F4); h F is the same in
 * tau (F = dy/dtau, h in tau) and in t (F = f, h in t). */
MK_INLINE void mk_stage_n(int q, int n, double h, const double *restrict ya,
                          const double *restrict yb,
                          const double *restrict Fa,
                          const double *restrict Fb,
                          const double *restrict F, double *restrict y) {
  const double cv = 1.0 - mk_v[q], v = mk_v[q], xa = mk_xa[q], xb = mk_xb[q];
  int j;
  MK_UNROLL
  for (j = 0; j < n; j++)
    y[j] = cv * ya[j] + v * yb[j] + h * (xa * Fa[j] + xb * Fb[j]);
  if (q == 2) {
    const double h23 = h * (2.0 / 3.0);
    MK_UNROLL
    for (j = 0; j < n; j++)
      y[j] += h23 * (F[j] - F[n + j]);
  }
}

MK_INLINE void mk_stage(int q, int n, double h, const double *ya,
                        const double *yb, const double *Fa, const double *Fb,
                        const double *F, double *y) {
  if (n == 6)
    mk_stage_n(q, 6, h, ya, yb, Fa, Fb, F, y);
  else
    mk_stage_n(q, n, h, ya, yb, Fa, Fb, F, y);
}

/* The three stages: F [3n] and, unless they come from the stage cache,
 * Y [3n] (work: the callers do not read it); with J != NULL also their
 * point Jacobians J [3 n*n] and Fu [3 n*nu]. */
static int mirk6_stages(const mrt_ival *iv, double *Y, double *F, double *J,
                        double *Fu) {
  mrt_colloc *C = iv->C;
  const int n = C->n, nu = C->nux;
  const double h = iv->h;
  int q;
  for (q = 0; q < 3; q++) {
    double *y = Y + (size_t)q * n, *Fq = F + (size_t)q * n;
    const double tq = iv->tau_a + mk_c[q] * h;
    double *const f0 = C->f; /* restored before every return */
    if (iv->stg && iv->stg_ok) {
      /* the residual's stage at this x: the same numbers as below */
      const double len = C->len[iv->phase];
      double *sy = iv->stg + (size_t)q * n, *sf = sy + 3 * n;
      /* Y itself is not needed (the callers read F, J and Fu): the
       * point Jacobian reads the cached stage in place */
      if (n == 6)
        vscale(Fq, sf, len, 6);
      else
        vscale(Fq, sf, len, n);
      if (J) {
        int bad;
        C->f = sf; /* the cached rhs, read in place */
        bad = point_jac(C, iv->phase, tq, sy, J + (size_t)q * n * n,
                        Fu + (size_t)q * n * nu);
        C->f = f0;
        if (bad)
          return 1;
      }
    } else {
      int bad;
      /* with a cache, the stage and its rhs go straight into their slots
       * (no copies) */
      double *yq = iv->stg ? iv->stg + (size_t)q * n : y;
      mk_stage(q, n, h, iv->ya, iv->yb, iv->Fa, iv->Fb, F, yq);
      if (iv->stg)
        C->f = iv->stg + (size_t)(3 + q) * n;
      bad = J ? point_fjac(C, iv->phase, tq, yq, Fq, J + (size_t)q * n * n,
                           Fu + (size_t)q * n * nu)
              : point_f(C, iv->phase, tq, yq, Fq);
      C->f = f0;
      if (bad)
        return 1;
    }
  }
  return 0;
}

/* The interval residual and, with out != NULL, its Jacobian blocks as
 * one n x W block, W = 2n + nu, row r = [dphi_r/dya | dphi_r/dyb |
 * dphi_r/du] (the CSR rows of the interval, written in place).  All
 * columns go through the chain rule together: with dFa = [Ja | 0 | Fua],
 * dFb = [0 | Jb | Fub] (n x W),
 *   D_q = [(1-v_q) I | v_q I | 0] + h (xa_q dFa + xb_q dFb)
 *         (+ 2h/3 (G_3 - G_4) for Y5),     G_q = J_q D_q + [0 | 0 | Fu_q],
 *   out = [-I | I | 0] - h (7/90 (dFa + dFb) + sum_q b_q G_q),
 * one pass over the nonzeros of each stage Jacobian J_q with rows of
 * width W (the operations and their order are those of the three
 * separate products per side this replaces). */
#define MK_MAXN 32 /* states up to which a row's nonzeros go on the stack */

/* Row kernels of the Jacobian (restrict: the compiler may pair them into
 * 2-wide vector operations; each entry is computed as written) */
MK_INLINE void mk_scale(double *restrict d, const double *restrict x,
                        double a, int len) {
  int c;
  MK_UNROLL
  for (c = 0; c < len; c++)
    d[c] = a * x[c];
}

MK_INLINE void mk_addmul(double *restrict o, const double *restrict x,
                         double a, int len) {
  int c;
  MK_UNROLL
  for (c = 0; c < len; c++)
    o[c] += a * x[c];
}

/* d += a (g - e) */
MK_INLINE void mk_adddiff(double *restrict d, const double *restrict g,
                          const double *restrict e, double a, int len) {
  int c = 0;
  MK_UNROLL
  for (; c + 2 <= len; c += 2) {
    d[c] += a * (g[c] - e[c]);
    d[c + 1] += a * (g[c + 1] - e[c + 1]);
  }
  if (c < len)
    d[c] += a * (g[c] - e[c]);
}

/* o = b0 g3 + b1 g4 + b2 g5 */
MK_INLINE void mk_comb3(double *restrict o, const double *restrict g3,
                        const double *restrict g4, const double *restrict g5,
                        double b0, double b1, double b2, int len) {
  int c = 0;
  MK_UNROLL
  for (; c + 2 <= len; c += 2) {
    o[c] = b0 * g3[c] + b1 * g4[c] + b2 * g5[c];
    o[c + 1] = b0 * g3[c + 1] + b1 * g4[c + 1] + b2 * g5[c + 1];
  }
  if (c < len)
    o[c] = b0 * g3[c] + b1 * g4[c] + b2 * g5[c];
}

/* One row of J_q D_q (+ [0 | Fu_q row]): o[c] = init(c) + sum_t jv[t]
 * dp[t][c] over the m columns cl[t] of J_q's row Jr that may be nonzero
 * (jv[t] = Jr[cl[t]], dp[t] the matching row of D_q), init(c) = 0 for
 * c < n2, fu[c - n2] after.  Eight columns at a
 * time summed in registers, each in the order of t (the numbers of a row
 * of axpys). */
MK_INLINE void mk_row(double *restrict o, int W, int n2,
                      const double *restrict fu, int m, const int *cl,
                      const double *restrict Jr, const double *restrict D) {
  const double *dp[MK_MAXN];
  double jv[MK_MAXN];
  int c = 0, t;
  if (n2 == 12 && W <= 15) {
    /* n = 6 and up to 3 unknowns (every shipped spec; W is a constant
     * of the inlined copies, so the tests on it fold): one pass */
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0, s5 = 0.0,
           s6 = 0.0, s7 = 0.0, s8 = 0.0, s9 = 0.0, s10 = 0.0, s11 = 0.0;
    double s12 = W > 12 ? fu[0] : 0.0, s13 = W > 13 ? fu[1] : 0.0;
    double s14 = W > 14 ? fu[2] : 0.0;
    for (t = 0; t < m; t++) {
      const double a = Jr[cl[t]], *d = D + cl[t] * W;
      s0 += a * d[0];
      s1 += a * d[1];
      s2 += a * d[2];
      s3 += a * d[3];
      s4 += a * d[4];
      s5 += a * d[5];
      s6 += a * d[6];
      s7 += a * d[7];
      s8 += a * d[8];
      s9 += a * d[9];
      s10 += a * d[10];
      s11 += a * d[11];
      if (W > 12)
        s12 += a * d[12];
      if (W > 13)
        s13 += a * d[13];
      if (W > 14)
        s14 += a * d[14];
    }
    o[0] = s0;
    o[1] = s1;
    o[2] = s2;
    o[3] = s3;
    o[4] = s4;
    o[5] = s5;
    o[6] = s6;
    o[7] = s7;
    o[8] = s8;
    o[9] = s9;
    o[10] = s10;
    o[11] = s11;
    if (W > 12)
      o[12] = s12;
    if (W > 13)
      o[13] = s13;
    if (W > 14)
      o[14] = s14;
    return;
  }
  for (t = 0; t < m; t++) {
    jv[t] = Jr[cl[t]];
    dp[t] = D + (size_t)cl[t] * W;
  }
  for (; c + 8 <= n2; c += 8) {
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0, s5 = 0.0,
           s6 = 0.0, s7 = 0.0;
    for (t = 0; t < m; t++) {
      const double a = jv[t], *d = dp[t] + c;
      s0 += a * d[0];
      s1 += a * d[1];
      s2 += a * d[2];
      s3 += a * d[3];
      s4 += a * d[4];
      s5 += a * d[5];
      s6 += a * d[6];
      s7 += a * d[7];
    }
    o[c] = s0;
    o[c + 1] = s1;
    o[c + 2] = s2;
    o[c + 3] = s3;
    o[c + 4] = s4;
    o[c + 5] = s5;
    o[c + 6] = s6;
    o[c + 7] = s7;
  }
  for (; c + 4 <= n2; c += 4) {
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    for (t = 0; t < m; t++) {
      const double a = jv[t], *d = dp[t] + c;
      s0 += a * d[0];
      s1 += a * d[1];
      s2 += a * d[2];
      s3 += a * d[3];
    }
    o[c] = s0;
    o[c + 1] = s1;
    o[c + 2] = s2;
    o[c + 3] = s3;
  }
  for (; c + 2 <= W; c += 2) {
    double s0 = c < n2 ? 0.0 : fu[c - n2];
    double s1 = c + 1 < n2 ? 0.0 : fu[c + 1 - n2];
    for (t = 0; t < m; t++) {
      s0 += jv[t] * dp[t][c];
      s1 += jv[t] * dp[t][c + 1];
    }
    o[c] = s0;
    o[c + 1] = s1;
  }
  for (; c < W; c++) {
    double s0 = c < n2 ? 0.0 : fu[c - n2];
    for (t = 0; t < m; t++)
      s0 += jv[t] * dp[t][c];
    o[c] = s0;
  }
}

/* The Jacobian part of mirk6_interval (J, Fu: the stages' point
 * Jacobians; D [n*W], G [3 n*W] work).  Inlined twice, once with n = 6
 * (every shipped spec) so that the compiler sees the loop lengths. */
MK_INLINE void mirk6_jac(const mrt_ival *iv, const int n, const int nu,
                         const double *J, const double *Fu, double *D,
                         double *G, double *out) {
  const int nn = n * n, W = 2 * n + nu, k = iv->phase;
  const size_t blk = (size_t)n * W;
  const double h = iv->h;
  const mrt_colloc *C = iv->C;
  int r, q, l, c;
  for (q = 0; q < 3; q++) {
    double *g = G + q * blk;
    const double ca = h * mk_xa[q], cb = h * mk_xb[q];
    const double cva = 1.0 - mk_v[q], cvb = mk_v[q], h23 = h * (2.0 / 3.0);
    const double *Jq = J + (size_t)q * nn, *Fuq = Fu + (size_t)q * n * nu;
    for (l = 0; l < n; l++) {
      double *d = D + (size_t)l * W;
      const double *ja = iv->Ja + (size_t)l * n, *jb = iv->Jb + (size_t)l * n;
      const double *fa = iv->Fua + (size_t)l * nu, *fb = iv->Fub + (size_t)l * nu;
      mk_scale(d, ja, ca, n);
      mk_scale(d + n, jb, cb, n);
      d[l] = cva + d[l];
      d[n + l] = cvb + d[n + l];
      for (c = 0; c < nu; c++)
        d[2 * n + c] = ca * fa[c] + cb * fb[c];
      if (q == 2) {
        const double *g3 = G + (size_t)l * W, *g4 = g3 + blk;
        mk_adddiff(d, g3, g4, h23, W);
      }
    }
    for (r = 0; r < n; r++) {
      double *o = g + (size_t)r * W;
      const double *Jr = Jq + (size_t)r * n;
      if (n <= MK_MAXN) {
        /* row r of J_q D_q: the nonzeros of J_q's row, then each output
         * pair summed in registers over them (in the order of l, as the
         * row-axpy form below) */
        int cl[MK_MAXN], m = 0;
        const int *cr = cl;
        if (C->jnz) { /* the compile-time pattern (rhs_jmask) */
          m = C->jnz[k * n + r];
          cr = C->jcol + (size_t)(k * n + r) * n;
        } else
          for (l = 0; l < n; l++)
            if (Jr[l] != 0.0)
              cl[m++] = l;
        mk_row(o, W, 2 * n, Fuq + (size_t)r * nu, m, cr, Jr, D);
      } else {
        for (c = 0; c < 2 * n; c++)
          o[c] = 0.0;
        for (c = 0; c < nu; c++)
          o[2 * n + c] = Fuq[r * nu + c];
        for (l = 0; l < n; l++)
          if (Jr[l] != 0.0)
            mk_axpy(o, D + (size_t)l * W, Jr[l], W);
      }
    }
  }
  {
    const double c7 = -h * 7.0 / 90.0, b0 = -h * mk_b[0], b1 = -h * mk_b[1],
                 b2 = -h * mk_b[2];
    for (r = 0; r < n; r++) {
      double *o = out + (size_t)r * W;
      const double *g3 = G + (size_t)r * W, *g4 = g3 + blk, *g5 = g4 + blk;
      const double *ja = iv->Ja + (size_t)r * n, *jb = iv->Jb + (size_t)r * n;
      const double *fa = iv->Fua + (size_t)r * nu, *fb = iv->Fub + (size_t)r * nu;
      mk_comb3(o, g3, g4, g5, b0, b1, b2, W);
      mk_addmul(o, ja, c7, n);
      mk_addmul(o + n, jb, c7, n);
      for (c = 0; c < nu; c++) {
        o[2 * n + c] += c7 * fa[c];
        o[2 * n + c] += c7 * fb[c];
      }
      o[r] += -1.0;
      o[n + r] += 1.0;
    }
  }
}

/* The interval residual from the node and stage slopes F [3n].  Scalar
 * on purpose: F's last stage is what point_f has just stored as doubles
 * (a paired load of two fresh 8-byte stores is not forwarded; see
 * vscale_chk). */
MK_INLINE void mk_phi(int n, double h, const double *restrict ya,
                      const double *restrict yb, const double *restrict Fa,
                      const double *restrict Fb, const double *restrict F,
                      double *restrict phi) {
  int r;
  MK_UNROLL
  for (r = 0; r < n; r++)
    phi[r] = yb[r] - ya[r] -
             h * (7.0 / 90.0 * (Fa[r] + Fb[r]) + mk_b[0] * F[r] +
                  mk_b[1] * F[n + r] + mk_b[2] * F[2 * n + r]);
}

static int mirk6_interval(const mrt_ival *iv, double *phi, double *out) {
  mrt_colloc *C = iv->C;
  const int n = C->n, nu = C->nux, nn = n * n, W = 2 * n + nu;
  const size_t blk = (size_t)n * W;
  const double h = iv->h;
  double *Y = C->swork, *F = Y + 3 * n, *J = F + 3 * n, *Fu = J + 3 * nn;
  double *D = Fu + 3 * n * nu; /* dY_q / d(ya, yb, u) [n*W] */
  double *G = D + blk;         /* dF_q = J_q dY_q [3 n*W] */
  if (mirk6_stages(iv, Y, F, out ? J : NULL, Fu))
    return 1;
  if (n == 6)
    mk_phi(6, h, iv->ya, iv->yb, iv->Fa, iv->Fb, F, phi);
  else
    mk_phi(n, h, iv->ya, iv->yb, iv->Fa, iv->Fb, F, phi);
  if (!out)
    return 0;
  /* n = 6 with 1 to 3 unknown columns: the shipped specs (pull: 2) */
  if (n == 6 && nu == 1)
    mirk6_jac(iv, 6, 1, J, Fu, D, G, out);
  else if (n == 6 && nu == 2)
    mirk6_jac(iv, 6, 2, J, Fu, D, G, out);
  else if (n == 6 && nu == 3)
    mirk6_jac(iv, 6, 3, J, Fu, D, G, out);
  else if (n == 6)
    mirk6_jac(iv, 6, nu, J, Fu, D, G, out);
  else
    mirk6_jac(iv, n, nu, J, Fu, D, G, out);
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
/* I_i(1) = w_i = 7/90, 16/45, 2/15, 16/45, 7/90 (MK_W0..2 below) */

/* The extension's weights at one point s: I_i(s), L_i(s) = I_i'(s) and
 * the blend bw = 3s^2 - 2s^3 and its derivative dbw, each twice (one per
 * lane of mk_ext_w's pairs: a 16-byte load instead of a load and a
 * broadcast). */
/* Stored combined with the blend (2026-12-20): delta = yb - ya - h sum_i
 * w_i F_i, so with d = yb - ya
 *   S  = ya + bw d + h sum_i (I_i - bw w_i) F_i,
 *   S' = dbw d / h + sum_i (L_i - dbw w_i) F_i:
 * A_i = I_i - bw w_i and B_i = L_i - dbw w_i are constants (folded by the
 * compiler from the tables below), and delta's own sum goes (a fifth
 * fewer operations per point, the same polynomial up to roundoff). */
typedef struct mk_pt {
  double s, A[5][2], B[5][2], bw[2], dbw[2];
} mk_pt;
#define MK_D2(x) {x, x}
#define MK_W0 (7.0 / 90.0)
#define MK_W1 (16.0 / 45.0)
#define MK_W2 (2.0 / 15.0)
#define MK_PT(s, i0, i1, i2, i3, i4, l0, l1, l2, l3, l4, bw, dbw)            \
  {s,                                                                        \
   {MK_D2((i0) - (bw) * MK_W0), MK_D2((i1) - (bw) * MK_W1),                  \
    MK_D2((i2) - (bw) * MK_W2), MK_D2((i3) - (bw) * MK_W1),                  \
    MK_D2((i4) - (bw) * MK_W0)},                                             \
   {MK_D2((l0) - (dbw) * MK_W0), MK_D2((l1) - (dbw) * MK_W1),                \
    MK_D2((l2) - (dbw) * MK_W2), MK_D2((l3) - (dbw) * MK_W1),                \
    MK_D2((l4) - (dbw) * MK_W0)},                                            \
   MK_D2(bw),                                                                \
   MK_D2(dbw)}

/* They are needed at fixed points only: s = 1/4, 1/2, 3/4 (the first
 * extension's values, the outputs' Boole rule: mk_pq) and the 4-point
 * Gauss points of the defect (mk_pg).  The coefficients a[0..4] of
 * s^1 .. s^5 in I_0 .. I_4 are
 *   I_0: 1, -25/6, 70/9, -20/3, 32/15       I_1: 0, 8, -208/9, 24, -128/15
 *   I_2: 0, -6, 76/3, -32, 64/5             I_3: 0, 8/3, -112/9, 56/3, -128/15
 *   I_4: 0, -1/2, 22/9, -4, 32/15
 * and each table entry is the double that the Horner forms
 *   I_i = s (a0 + s (a1 + s (a2 + s (a3 + s a4)))),
 *   L_i = a0 + s (2 a1 + s (3 a2 + s (4 a3 + s 5 a4))),
 *   bw = 3 s s - 2 s s s,  dbw = 6 s (1 - s)
 * give in IEEE double arithmetic (the a's rounded from the fractions),
 * printed to 17 digits (round-trip exact): the numbers the runtime got
 * by evaluating the polynomials at every call before (2026-12-19), which
 * cost as much as the extension itself. */
static const double mk_gx[4] = {0.069431844202973712, 0.33000947820757187,
                                0.66999052179242813, 0.93056815579702629};
static const double mk_gw[4] = {0.17392742256872693, 0.32607257743127307,
                                0.32607257743127307, 0.17392742256872693};
static const mk_pt mk_pq[3] = {
    MK_PT(0.25,
          0.08715277777777775, 0.22430555555555554, -0.09166666666666667, 0.036805555555555564, -0.00659722222222222,
          -2.220446049250313e-16, 1.0, 0.0, -2.220446049250313e-16, 0.0,
          0.15625, 1.125),
    MK_PT(0.5,
          0.08055555555555549, 0.34444444444444455, 0.06666666666666643, 0.011111111111111183, -0.002777777777777768,
          -8.881784197001252e-16, 1.7763568394002505e-15, 1.0, 4.440892098500626e-16, 0.0,
          0.5, 1.5),
    MK_PT(0.75,
          0.08437499999999987, 0.31875000000000087, 0.2250000000000007, 0.13125000000000028, -0.009374999999999842,
          -1.1102230246251565e-15, 2.6645352591003757e-15, 0.0, 0.9999999999999984, 3.3306690738754696e-16,
          0.84375, 1.125)};
static const mk_pt mk_pg[4] = {
    MK_PT(0.06943184420297371,
          0.05179711065935262, 0.031374584837953384, -0.021168244939197133, 0.009110107560166414, -0.0016817139153015835,
          0.5252083282523519, 0.8078098302629312, -0.5081590312291288, 0.2143278818481616, -0.03918700913431591,
          0.013792911539089075, 0.38766637928128617),
    MK_PT(0.33000947820757187,
          0.08504709691785456, 0.2918878885689108, -0.07239291026465858, 0.031159168567786156, -0.005691765582321133,
          -0.040822821410835264, 0.6735161030696791, 0.4755059700046386, -0.12830687640526126, 0.020107624741778518,
          0.2548385738817963, 1.3266193350044282),
    MK_PT(0.6699905217924281,
          0.08346954336009882, 0.3243963869877695, 0.20572624359799171, 0.06366766698664489, -0.007269319140076755,
          0.020107624741776853, -0.12830687640525656, 0.47550597000463996, 0.6735161030696795, -0.04082282141083501,
          0.7451614261182036, 1.326619335004428),
    MK_PT(0.9305681557970263,
          0.07945949169307936, 0.3464454479953888, 0.154501578272529, 0.3241809707176016, 0.02598066711842559,
          -0.039187009134316275, 0.2143278818481674, -0.5081590312291253, 0.807809830262931, 0.5252083282523533,
          0.9862070884609111, 0.3876663792812859)};

/* S and dS/dtau at np points from the five slopes Fs[i] (pointers), y and
 * dy [np*n] (dy may be NULL); as mk_stage, in tau or in t alike.  The
 * blend's delta does not depend on s: computed once per component. */
/* Components j .. j+w-1 (w = 1 or 2: the pair is computed lane by lane
 * in the same operations, so gcc can pair them into vector operations) */
MK_INLINE void mk_ext_w(int w, int j, int n, double h,
                        const double *restrict ya, const double *restrict yb,
                        const double *restrict F0, const double *restrict F1,
                        const double *restrict F2, const double *restrict F3,
                        const double *restrict F4, int np,
                        const mk_pt *restrict pt, double *restrict y,
                        double *restrict dy) {
  double f0[2], f1[2], f2[2], f3[2], f4[2], d[2], dh[2];
  int q, l;
  for (l = 0; l < w; l++) {
    f0[l] = F0[j + l];
    f1[l] = F1[j + l];
    f2[l] = F2[j + l];
    f3[l] = F3[j + l];
    f4[l] = F4[j + l];
    d[l] = yb[j + l] - ya[j + l];
    dh[l] = d[l] / h;
  }
  for (q = 0; q < np; q++) {
    const mk_pt *p = pt + q;
    for (l = 0; l < w; l++) {
      double qs = p->A[0][l] * f0[l];
      qs += p->A[1][l] * f1[l];
      qs += p->A[2][l] * f2[l];
      qs += p->A[3][l] * f3[l];
      qs += p->A[4][l] * f4[l];
      y[(size_t)q * n + j + l] = ya[j + l] + p->bw[l] * d[l] + h * qs;
    }
    if (dy)
      for (l = 0; l < w; l++) {
        double qd = p->B[0][l] * f0[l];
        qd += p->B[1][l] * f1[l];
        qd += p->B[2][l] * f2[l];
        qd += p->B[3][l] * f3[l];
        qd += p->B[4][l] * f4[l];
        dy[(size_t)q * n + j + l] = qd + p->dbw[l] * dh[l];
      }
  }
}

MK_INLINE void mk_ext_n(int n, double h, const double *ya, const double *yb,
                        const double *const *Fs, int np, const mk_pt *pt,
                        double *y, double *dy) {
  int j = 0;
  for (; j + 2 <= n; j += 2)
    mk_ext_w(2, j, n, h, ya, yb, Fs[0], Fs[1], Fs[2], Fs[3], Fs[4], np, pt,
             y, dy);
  if (j < n)
    mk_ext_w(1, j, n, h, ya, yb, Fs[0], Fs[1], Fs[2], Fs[3], Fs[4], np, pt,
             y, dy);
}

/* S and dS/dtau at np points from the five slopes Fs[i] (pointers), y and
 * dy [np*n] (dy may be NULL); as mk_stage, in tau or in t alike.  The
 * blend's delta does not depend on s: computed once per component.  y and
 * dy must not overlap the inputs. */
static void mk_ext(int n, double h, const double *ya, const double *yb,
                   const double *const *Fs, int np, const mk_pt *pt,
                   double *y, double *dy) {
  if (n == 6 && np == 3 && !dy)
    mk_ext_n(6, h, ya, yb, Fs, 3, pt, y, NULL);
  else if (n == 6 && np == 4 && dy)
    mk_ext_n(6, h, ya, yb, Fs, 4, pt, y, dy);
  else if (n == 6 && np == 1 && !dy)
    mk_ext_n(6, h, ya, yb, Fs, 1, pt, y, NULL);
  else
    mk_ext_n(n, h, ya, yb, Fs, np, pt, y, dy);
}

/* The accurate slopes: Fs[0..4] at s = 0, 1/4, 1/2, 3/4, 1, using work
 * Y [3n], F [3n]. */
static int mirk6_slopes(const mrt_ival *iv, double *Y,
                        double *F, const double **Fs) {
  mrt_colloc *C = iv->C;
  const int n = C->n;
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
  mk_ext(n, iv->h, iv->ya, iv->yb, Fs, 3, mk_pq, Y, NULL);
  for (q = 0; q < 3; q++) {
    double *const f0 = C->f;
    int bad;
    /* with a slope cache, the rhs goes straight into its slot */
    if (iv->sl)
      C->f = iv->sl + (size_t)q * n;
    bad = point_f(C, iv->phase, iv->tau_a + mk_pq[q].s * iv->h,
                  Y + (size_t)q * n, F + (size_t)q * n);
    C->f = f0;
    if (bad)
      return 1;
  }
  Fs[1] = F;
  Fs[2] = F + n;
  Fs[3] = F + 2 * n;
  return 0;
}

/* Residual r = S' - f(t, S) of the O(h^6) extension at the 4-point Gauss
 * points (r vanishes at the nodes; its leading term vanishes at s = 1/4,
 * 1/2, 3/4, so the Lobatto points of Simpson's estimate would miss it;
 * for that leading term the Gauss rule overestimates the integral by
 * 1.45), integrated as simpson_defect but scaled component-wise by the
 * interval's largest |f_j| (nodes and Gauss points, at least
 * atol/rtol), not the point's: a component of f changing sign inside an
 * interval otherwise inflates its relative defect (docs/runtime.md). */
static int mirk6_defect(const mrt_ival *iv, double rtol, double atol,
                        double *res) {
  mrt_colloc *C = iv->C;
  const int n = C->n;
  const double len = C->len[iv->phase];
  const double thr = atol / rtol;
  double *Y = C->swork, *F = Y + 3 * n, *S = F + 3 * n;
  double *dS = S + 4 * n, *Fq = dS + 4 * n, *sc = Fq + 4 * n;
  const double *Fs[5];
  double sum = 0.0;
  int q, j;
  if (mirk6_slopes(iv, Y, F, Fs))
    return 1;
  mk_ext(n, iv->h, iv->ya, iv->yb, Fs, 4, mk_pg, S, dS);
  for (q = 0; q < 4; q++)
    if (point_f(C, iv->phase, iv->tau_a + mk_gx[q] * iv->h,
                S + (size_t)q * n, Fq + (size_t)q * n))
      return 1;
  /* the scales and the sum in pairs of components where SSE2 is there:
   * each lane's operations are the scalar ones (max of numbers: |x| by
   * the sign bit cleared, _mm_max_pd(b, m) = b > m ? b : m as the ifs),
   * the sum's additions in the scalar order (q outer, j inner), so the
   * same doubles with half the divisions and loop steps; the scalar
   * loops take the rest (all of it without SSE2) */
  {
    int n2 = 0;
#if defined(__SSE2__)
    const __m128d ab = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
    const __m128d vl = _mm_set1_pd(len), vt = _mm_set1_pd(thr);
    const __m128d val = _mm_set1_pd(fabs(len));
    n2 = n & ~1;
    for (j = 0; j < n2; j += 2) {
      __m128d mx = _mm_and_pd(_mm_loadu_pd(iv->Fa + j), ab);
      mx = _mm_max_pd(_mm_and_pd(_mm_loadu_pd(iv->Fb + j), ab), mx);
      for (q = 0; q < 4; q++)
        mx = _mm_max_pd(_mm_and_pd(_mm_loadu_pd(Fq + (size_t)q * n + j), ab),
                        mx);
      _mm_storeu_pd(sc + j, _mm_max_pd(_mm_div_pd(mx, val), vt));
    }
#endif
    for (j = n2; j < n; j++) {
      /* max |F / len| as (max |F|) / |len|: a correctly rounded division
       * is monotone in the numerator, so this is the same double with
       * one division instead of six */
      double m = thr, mx = fabs(iv->Fa[j]), b = fabs(iv->Fb[j]), a;
      if (b > mx)
        mx = b;
      for (q = 0; q < 4; q++) {
        double f = fabs(Fq[(size_t)q * n + j]);
        if (f > mx)
          mx = f;
      }
      a = mx / fabs(len);
      if (a > m)
        m = a;
      sc[j] = m;
    }
    for (q = 0; q < 4; q++) {
      const double *dSq = dS + (size_t)q * n, *Fqq = Fq + (size_t)q * n;
#if defined(__SSE2__)
      const __m128d w2 = _mm_set1_pd(2.0 * mk_gw[q]);
      for (j = 0; j < n2; j += 2) {
        const __m128d r = _mm_div_pd(
            _mm_div_pd(_mm_sub_pd(_mm_loadu_pd(dSq + j), _mm_loadu_pd(Fqq + j)),
                       vl),
            _mm_loadu_pd(sc + j));
        const __m128d t = _mm_mul_pd(_mm_mul_pd(w2, r), r);
        sum += _mm_cvtsd_f64(t);
        sum += _mm_cvtsd_f64(_mm_unpackhi_pd(t, t));
      }
#endif
      for (j = n2; j < n; j++) {
        double rj = (dSq[j] - Fqq[j]) / len / sc[j];
        sum += 2.0 * mk_gw[q] * rj * rj; /* weights on [-1,1] as Simpson's */
      }
    }
  }
  *res = sqrt(0.5 * iv->h * fabs(len) * sum);
  return 0;
}

int mrt_mirk6_stages(const mrt_problem *P, int k, double ta, double ht,
                     const double *par, const double *unk, const double *ya,
                     const double *yb, const double *fa, const double *fb,
                     double *Y, double *F, int f5) {
  const int n = P->n_state;
  int q, j;
  for (q = 0; q < 3; q++) {
    mk_stage(q, n, ht, ya, yb, fa, fb, F, Y + (size_t)q * n);
    if (q < 2 || f5)
      P->rhs(k, ta + mk_c[q] * ht, Y + (size_t)q * n, par, unk,
             F + (size_t)q * n);
  }
  for (j = 0; j < 3 * n; j++)
    if (!isfinite(Y[j]))
      return 1;
  return 0;
}

int mrt_mirk6_inner(const mrt_problem *P, int k, double ta, double ht,
                    const double *par, const double *unk, const double *ya,
                    const double *yb, const double *fa, const double *fb,
                    const double *F, double *y, double *work) {
  const int n = P->n_state;
  double *F2 = work, *Y = work + 3 * n;
  const double *Fs[5];
  int q, j;
  Fs[0] = fa;
  Fs[1] = F;
  Fs[2] = F + 2 * n;
  Fs[3] = F + n;
  Fs[4] = fb;
  mk_ext(n, ht, ya, yb, Fs, 3, mk_pq, Y, NULL);
  for (q = 0; q < 3; q++)
    P->rhs(k, ta + mk_pq[q].s * ht, Y + (size_t)q * n, par, unk,
           F2 + (size_t)q * n);
  Fs[1] = F2;
  Fs[2] = F2 + n;
  Fs[3] = F2 + 2 * n;
  mk_ext(n, ht, ya, yb, Fs, 1, mk_pq + 1, y, NULL);
  for (j = 0; j < n; j++)
    if (!isfinite(y[j]))
      return 1;
  return 0;
}

int mrt_mirk6_mid(int n, double ht, const double *ya, const double *yb,
                  const double *fa, const double *fb, const double *sl,
                  double *y) {
  const double *Fs[5];
  int j;
  Fs[0] = fa;
  Fs[1] = sl;
  Fs[2] = sl + n;
  Fs[3] = sl + 2 * n;
  Fs[4] = fb;
  mk_ext(n, ht, ya, yb, Fs, 1, mk_pq + 1, y, NULL);
  for (j = 0; j < n; j++)
    if (!isfinite(y[j]))
      return 1;
  return 0;
}

static const mrt_scheme mirk6 = {"mirk6 (Cash-Singhal, order 6)", 6, 5.5,
                                 mirk6_interval, mirk6_defect};

const mrt_scheme *mrt_scheme_mirk6(void) { return &mirk6; }

size_t mrt_scheme_work(int n, int nu) {
  const size_t nx = (size_t)nu + 1, W = 2 * (size_t)n + nx;
  /* mirk6: Y, F [3n each], J [3n^2], Fu [3n*nx], D [n*W], G [3n*W]; its
   * defect: 15n; Simpson's: n (2 + n + 2 nx) */
  return (size_t)n * (15 + 3 * (size_t)n + 3 * nx + 4 * W) +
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
  int a;
  memset(C, 0, sizeof *C);
  C->P = P;
  C->sch = mrt_scheme_lobatto3();
  for (a = 0; a < P->n_agg; a++)
    if (P->aggs[a].kind == MRT_AGG_MIN || P->aggs[a].kind == MRT_AGG_MAX)
      C->sl_need = 1;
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
  if (P->rhs_jmask && n <= MK_MAXN) {
    C->jnz = xcalloc((size_t)m * n, sizeof(int));
    C->jcol = xcalloc((size_t)m * n * n, sizeof(int));
    if (!C->jnz || !C->jcol) {
      mrt_colloc_free(C);
      return MRT_ENOMEM;
    }
    for (int r = 0; r < m * n; r++)
      for (int j = 0; j < n; j++)
        if (P->rhs_jmask[(size_t)r * n + j])
          C->jcol[(size_t)r * n + C->jnz[r]++] = j;
  }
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
  C->sc_cbp = xcalloc((size_t)P->n_param, sizeof(double));
  C->sc_cbu = xcalloc((size_t)nu, sizeof(double));
  if (!C->sc_cbp || !C->sc_cbu || !C->bpar || !C->bunk || !C->csrc ||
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
  free(C->jnz);
  free(C->jcol);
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
  free(C->sc_fn);
  free(C->sc_st);
  free(C->sc_sl);
  free(C->sc_x);
  free(C->sc_cbp);
  free(C->sc_cbu);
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
  /* the cached node data stays valid while the nodes do (a new border
   * changes the pattern only) */
  if (!(N == C->N && memcmp(off, C->off, sizeof(int) * (size_t)(m + 1)) == 0 &&
        memcmp(tau, C->tau, sizeof(double) * (size_t)N) == 0))
    C->sc_ok = C->sc_dok = 0;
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
    free(C->sc_fn);
    free(C->sc_st);
    free(C->sc_sl);
    free(C->sc_x);
    /* room for the border in every mode */
    C->rowptr = malloc(sizeof(int64_t) * ((size_t)cN * n + nu + 2));
    C->arc_w = malloc(sizeof(double) * ((size_t)cN * n + nu + 1));
    C->arc_x0 = malloc(sizeof(double) * ((size_t)cN * n + nu + 1));
    C->sc_fn = malloc(sizeof(double) * ((size_t)cN * n));
    C->sc_st = malloc(sizeof(double) * ((size_t)cN * 6 * n));
    C->sc_sl = malloc(sizeof(double) * (C->sl_need ? (size_t)cN * 3 * n : 1));
    C->sc_x = malloc(sizeof(double) * ((size_t)cN * n + nu + 1));
    if (!C->rowptr || !C->arc_w || !C->arc_x0 || !C->sc_fn || !C->sc_st ||
        !C->sc_sl || !C->sc_x)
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
        int64_t *restrict ci = C->colind + C->rowptr[p * n + j];
        const int64_t b = (int64_t)(p - 1) * n;
        int c;
#if defined(__SSE2__)
        /* in pairs (2n is even), as 16-byte stores */
        __m128i cv = _mm_set_epi64x(b + 1, b);
        const __m128i two = _mm_set1_epi64x(2);
        for (c = 0; c < 2 * n; c += 2) {
          _mm_storeu_si128((__m128i *)(void *)(ci + c), cv);
          cv = _mm_add_epi64(cv, two);
        }
#else
        for (c = 0; c < 2 * n; c += 2) { /* in pairs (2n is even) */
          ci[c] = b + c;
          ci[c + 1] = b + c + 1;
        }
#endif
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
  if (colloc_nodes(C, x, 0, 0))
    return 1;
  for (k = 0; k < C->m; k++)
    for (p = C->off[k]; p < C->off[k + 1] - 1; p++) {
      colloc_ival(C, x, k, p, 0, &iv);
      if (C->sch->interval(&iv, res + (size_t)(p + 1) * n, NULL))
        return 1;
    }
  cache_keep(C, x);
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
  double *phi = C->blk;
  int k, p, r, e, u;
  mrt_ival iv;
  int hit;
  colloc_at(C, x);
  hit = cache_hit(C, x);
  if (colloc_nodes(C, x, 1, hit))
    return 1;
  /* the n rows of an interval are consecutive in the CSR, 2n + nux
   * entries each in the block's column order: the scheme writes them in
   * place */
  for (k = 0; k < C->m; k++)
    for (p = C->off[k]; p < C->off[k + 1] - 1; p++) {
      colloc_ival(C, x, k, p, 1, &iv);
      iv.stg_ok = hit;
      if (C->sch->interval(&iv, phi, data + C->rowptr[(p + 1) * n]))
        return 1;
    }
  if (!hit)
    cache_keep(C, x);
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
  /* at the last residual's point (as after Newton) its stages are reused;
   * elsewhere the cache is left alone */
  int hit;
  colloc_at(C, x);
  hit = cache_hit(C, x);
  /* at the cache's point the first extension's slopes go to sc_sl (the
   * outputs' MIN/MAX take their midpoint from them: mrt_mirk6_mid) */
  C->sc_dok = 0;
  for (k = 0; k < C->m; k++)
    for (p = C->off[k]; p < C->off[k + 1] - 1; p++) {
      colloc_ival(C, x, k, p, 0, &iv);
      if (hit) {
        iv.stg_ok = 1;
        if (C->sl_need)
          iv.sl = C->sc_sl + (size_t)p * 3 * C->n;
      } else {
        iv.stg = NULL;
      }
      if (C->sch->defect(&iv, rtol, atol, &res[p - k]))
        return 1;
    }
  C->sc_dok = hit && C->sl_need && C->sch == &mirk6;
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
  iv.stg = NULL;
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
