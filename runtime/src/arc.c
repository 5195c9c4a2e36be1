/*
 * arc.c -- the continuation's scaled inner product and arclength row.
 *
 * Design: points and tangents of a branch live on their own meshes (the
 * mesh adapts between points), so everything that compares two of them
 * goes through one inner product, a trapezoidal quadrature in tau of the
 * scaled states plus the scaled unknowns and parameter (mrt_internal.h).
 * Linear interpolation carries a tangent onto another mesh: a tangent's
 * slope is not the rhs, so the solution's Hermite interpolant does not
 * apply, and the arclength condition only has to define the point, not
 * be accurate to the discretisation order.  The continuity test's two
 * secants (b - a against b's tangent, a - b against a's) of points on one
 * mesh are one pass over the nodes (secant_pair), with the same doubles
 * as two mrt_arc_secant calls.
 */
#include "mrt_internal.h"

#include <math.h>
#ifdef MRT_SOLVE_TRACE
#include <stdio.h>
#endif
#include <stdlib.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

/* mrt_arc_lin from an interval hint (mrt_solution_interval_at): the
 * loops below visit the nodes of one mesh in ascending tau. */
static void arc_lin_at(const mrt_solution *s, int k, double tau, double *y,
                       int *hint) {
  const int n = s->n_state;
  double u;
  int lo = mrt_solution_interval_at(s, k, tau, hint, &u), j;
  for (j = 0; j < n; j++)
    y[j] = (1.0 - u) * s->y[(size_t)lo * n + j] +
           u * s->y[(size_t)(lo + 1) * n + j];
}

void mrt_arc_lin(const mrt_solution *s, int k, double tau, double *y) {
  int hint = -1;
  arc_lin_at(s, k, tau, y, &hint);
}

/* Trapezoidal weight of node p of phase k (tau in [0,1]), over m phases. */
static inline double node_weight(const int *off, const double *tau,
                                 int k, int p, int m) {
  double w = 0.0;
  if (p > off[k])
    w += 0.5 * (tau[p] - tau[p - 1]);
  if (p + 1 < off[k + 1])
    w += 0.5 * (tau[p + 1] - tau[p]);
  return w / m;
}

/* sum + w ya bv / (sc sc) over one node's entries, summed entry by entry
 * in order; the products and quotients in SSE2 pairs (the same doubles
 * as the plain loop). */
static double dot_terms(const double *ya, const double *bv, const double *sc,
                        double w, int n, double sum) {
  int j = 0;
#if defined(__SSE2__)
  const __m128d wv = _mm_set1_pd(w);
  for (; j + 2 <= n; j += 2) {
    const __m128d sv = _mm_loadu_pd(sc + j);
    const __m128d q = _mm_div_pd(
        _mm_mul_pd(_mm_mul_pd(wv, _mm_loadu_pd(ya + j)), _mm_loadu_pd(bv + j)),
        _mm_mul_pd(sv, sv));
    sum += _mm_cvtsd_f64(q);
    sum += _mm_cvtsd_f64(_mm_unpackhi_pd(q, q));
  }
#endif
  for (; j < n; j++)
    sum += w * ya[j] * bv[j] / (sc[j] * sc[j]);
  return sum;
}

/* y = y wt / (sc sc) over one node's entries (in SSE2 pairs: the same
 * doubles as the plain loop) */
static void fill_terms(double *y, const double *sc, double wt, int n) {
  int j = 0;
#if defined(__SSE2__)
  const __m128d wv = _mm_set1_pd(wt);
  for (; j + 2 <= n; j += 2) {
    const __m128d sv = _mm_loadu_pd(sc + j);
    _mm_storeu_pd(y + j, _mm_div_pd(_mm_mul_pd(_mm_loadu_pd(y + j), wv),
                                    _mm_mul_pd(sv, sv)));
  }
#endif
  for (; j < n; j++)
    y[j] = y[j] * wt / (sc[j] * sc[j]);
}

double mrt_arc_dot(const mrt_arc *A, const mrt_solution *a, double ap,
                   const mrt_solution *b, double bp) {
  const int n = a->n_state, nu = a->n_unknown, m = a->n_phase;
  const int same = mrt_solution_same_mesh(a, b);
  double sum = 0.0, small[32], *yb = small;
  int k, p, u, hb = -1;
  if (!same && n > 32 && !(yb = malloc(sizeof(double) * (size_t)n)))
    return NAN;
  for (k = 0; k < m; k++)
    for (p = a->off[k]; p < a->off[k + 1]; p++) {
      double w = node_weight(a->off, a->tau, k, p, m);
      const double *ya = a->y + (size_t)p * n, *bv = yb;
      if (same)
        bv = b->y + (size_t)p * n;
      else
        arc_lin_at(b, k, a->tau[p], yb, &hb);
      sum = dot_terms(ya, bv, A->sc, w, n, sum);
    }
  if (yb != small)
    free(yb);
  for (u = 0; u < nu; u++)
    sum += a->unk[u] * b->unk[u] / (A->sc[n + u] * A->sc[n + u]);
  sum += ap * bp / (A->sc[n + nu] * A->sc[n + nu]);
  return sum;
}

/* One node's terms of mrt_arc_secant with a tangent: d = (yb - ya) / sc,
 * *sum += w d d, *dt += w d tv / sc, entry by entry.  The products and
 * quotients two entries at a time (SSE2: a divpd is two divsd's
 * results), the two sums still taken entry by entry in order: the same
 * doubles as the plain loop. */
static void secant_terms(const double *yb, const double *ya,
                         const double *tv, const double *sc, double w,
                         int n, double *sum, double *dt) {
  double s = *sum, e = *dt;
  int j = 0;
#if defined(__SSE2__)
  const __m128d wv = _mm_set1_pd(w);
  for (; j + 2 <= n; j += 2) {
    const __m128d sv = _mm_loadu_pd(sc + j);
    const __m128d d =
        _mm_div_pd(_mm_sub_pd(_mm_loadu_pd(yb + j), _mm_loadu_pd(ya + j)), sv);
    const __m128d wd = _mm_mul_pd(wv, d);
    const __m128d q = _mm_mul_pd(wd, d);
    const __m128d r = _mm_div_pd(_mm_mul_pd(wd, _mm_loadu_pd(tv + j)), sv);
    s += _mm_cvtsd_f64(q);
    e += _mm_cvtsd_f64(r);
    s += _mm_cvtsd_f64(_mm_unpackhi_pd(q, q));
    e += _mm_cvtsd_f64(_mm_unpackhi_pd(r, r));
  }
#endif
  for (; j < n; j++) {
    double d = (yb[j] - ya[j]) / sc[j];
    s += w * d * d;
    e += w * d * tv[j] / sc[j];
  }
  *sum = s;
  *dt = e;
}

void mrt_arc_secant(const mrt_arc *A, const mrt_problem *P,
                    const double *par_a, const mrt_solution *a, double ap,
                    const mrt_solution *b, double bp, const mrt_solution *t,
                    double tp, double *dot, double *n2) {
  const int n = b->n_state, nu = b->n_unknown, m = b->n_phase;
  const int same = mrt_solution_same_mesh(a, b);
  const int tsame = t && mrt_solution_same_mesh(t, b);
  double sum = 0.0, dt = 0.0;
  double *ya = malloc(sizeof(double) * (4 * (size_t)n + 2 * m +
                                        (size_t)P->n_param + nu + 1)), *tv;
  mrt_solution ab; /* a as the problem sees it (the view's map) */
  const double *pa;
  int k, p, j, u, ha = -1, ht = -1;
  if (!ya) {
    *dot = *n2 = NAN;
    return;
  }
  tv = ya + 3 * (size_t)n + 2 * m;
  pa = mrt_view_sol(A->view, par_a, a, &ab, tv + n);
  for (k = 0; k < m; k++)
    for (p = b->off[k]; p < b->off[k + 1]; p++) {
      double w = node_weight(b->off, b->tau, k, p, m);
      const double *yb = b->y + (size_t)p * n, *yap = ya, *tvp = tv;
      if (same) /* a's nodes in place */
        yap = a->y + (size_t)p * n;
      else
        mrt_solution_eval_tau_at(P, pa, &ab, k, b->tau[p], ya, ya + n, &ha);
      if (t && tsame)
        tvp = t->y + (size_t)p * n;
      else if (t)
        arc_lin_at(t, k, b->tau[p], tv, &ht);
      if (t)
        secant_terms(yb, yap, tvp, A->sc, w, n, &sum, &dt);
      else
        for (j = 0; j < n; j++) {
          double d = (yb[j] - yap[j]) / A->sc[j];
          sum += w * d * d;
        }
    }
  free(ya);
  for (u = 0; u < nu; u++) {
    double d = (b->unk[u] - a->unk[u]) / A->sc[n + u];
    sum += d * d;
    if (t)
      dt += d * t->unk[u] / A->sc[n + u];
  }
  {
    double d = (bp - ap) / A->sc[n + nu];
    sum += d * d;
    if (t)
      dt += d * tp / A->sc[n + nu];
  }
  *dot = dt;
  *n2 = sum;
}

/* One node's e += w d tv / sc with d = (yb - ya) / sc: secant_terms's
 * dot product alone (its sum is dropped; the same doubles). */
static void secant_dot_terms(const double *yb, const double *ya,
                             const double *tv, const double *sc, double w,
                             int n, double *dt) {
  double unused = 0.0;
  secant_terms(yb, ya, tv, sc, w, n, &unused, dt);
}

/* mrt_arc_turn's two secants when a and b share their mesh, in one pass
 * over the nodes: D = b - a against tb (*db) and a - b against ta (*da),
 * *n2 = <D, D> (the same for -D: the differences, quotients and products
 * only change sign, exactly).  Each sum takes the terms mrt_arc_secant
 * takes, in its order: the same doubles as the two calls.  1 on no
 * memory. */
static int secant_pair(const mrt_arc *A, const mrt_solution *a, double ap,
                       const mrt_solution *ta, double tap,
                       const mrt_solution *b, double bp,
                       const mrt_solution *tb, double tbp, double *da,
                       double *db, double *n2) {
  const int n = b->n_state, nu = b->n_unknown, m = b->n_phase;
  const int asame = ta && mrt_solution_same_mesh(ta, a);
  const int bsame = tb && mrt_solution_same_mesh(tb, b);
  double sum = 0.0, eb = 0.0, ea = 0.0, small[64], *tv = small;
  int k, p, j, u, hta = -1, htb = -1;
  if (n > 32 && !(tv = malloc(sizeof(double) * 2 * (size_t)n)))
    return 1;
  for (k = 0; k < m; k++)
    for (p = b->off[k]; p < b->off[k + 1]; p++) {
      const double w = node_weight(b->off, b->tau, k, p, m);
      const double *yb = b->y + (size_t)p * n, *ya = a->y + (size_t)p * n;
      const double *tbv = tv, *tav = tv + n;
      if (bsame)
        tbv = tb->y + (size_t)p * n;
      else if (tb)
        arc_lin_at(tb, k, b->tau[p], tv, &htb);
      if (asame)
        tav = ta->y + (size_t)p * n;
      else if (ta)
        arc_lin_at(ta, k, a->tau[p], tv + n, &hta);
      if (tb)
        secant_terms(yb, ya, tbv, A->sc, w, n, &sum, &eb);
      else
        for (j = 0; j < n; j++) {
          double d = (yb[j] - ya[j]) / A->sc[j];
          sum += w * d * d;
        }
      if (ta)
        secant_dot_terms(ya, yb, tav, A->sc, w, n, &ea);
    }
  if (tv != small)
    free(tv);
  for (u = 0; u < nu; u++) {
    double d = (b->unk[u] - a->unk[u]) / A->sc[n + u];
    double e = (a->unk[u] - b->unk[u]) / A->sc[n + u];
    sum += d * d;
    if (tb)
      eb += d * tb->unk[u] / A->sc[n + u];
    if (ta)
      ea += e * ta->unk[u] / A->sc[n + u];
  }
  {
    double d = (bp - ap) / A->sc[n + nu], e = (ap - bp) / A->sc[n + nu];
    sum += d * d;
    if (tb)
      eb += d * tbp / A->sc[n + nu];
    if (ta)
      ea += e * tap / A->sc[n + nu];
  }
  *da = ea;
  *db = eb;
  *n2 = sum;
  return 0;
}

double mrt_arc_turn(const mrt_arc *A, const mrt_problem *P, double noise,
                    const double *par_a, const mrt_solution *a, double ap,
                    const mrt_solution *ta, double tap, const double *par_b,
                    const mrt_solution *b, double bp, const mrt_solution *tb,
                    double tbp, double dir, double *dist) {
  double da, na, db, nb, ang = 0.0;
  /* b - a on b's mesh against b's tangent, a - b on a's mesh against a's
   * (one pass when the meshes are one) */
  if (mrt_solution_same_mesh(a, b)) {
    if (secant_pair(A, a, ap, ta, tap, b, bp, tb, tbp, &da, &db, &nb))
      return -1.0;
    na = nb;
  } else {
    mrt_arc_secant(A, P, par_a, a, ap, b, bp, tb, tbp, &db, &nb);
    mrt_arc_secant(A, P, par_b, b, bp, a, ap, ta, tap, &da, &na);
  }
  if (!(nb >= 0.0) || !(na >= 0.0))
    return -1.0;
  *dist = sqrt(nb);
  da = -da; /* a -> b */
  for (int side = 0; side < 2; side++) {
    double par = dir * (side ? db : da), n2 = side ? nb : na;
    double perp = sqrt(fmax(n2 - par * par, 0.0));
    if (!(side ? tb : ta)) /* that end's tangent is not known */
      continue;
    /* within the noise both points are one point: nothing to judge */
#ifdef MRT_SOLVE_TRACE /* the secant against each end's tangent */
    if (getenv("MRT_TRACE"))
      fprintf(stderr,
              "trace turn side %d p %g->%g par %.4g perp %.4g |s| %.4g "
              "noise %.3g tp %.4g\n",
              side, ap, bp, par, perp, sqrt(n2), noise, side ? tbp : tap);
#endif
    if (sqrt(n2) <= noise)
      continue;
    if (par <= 0.0 || perp > tan(MRT_ARC_MAX_TURN) * par + noise)
      return -1.0;
    ang += atan2(fmax(perp - noise, 0.0), par);
  }
  return ang;
}

void mrt_arc_scale(mrt_solution *t, double *tp, double f) {
  size_t i, N = (size_t)t->n_total * t->n_state;
  for (i = 0; i < N; i++)
    t->y[i] *= f;
  for (i = 0; i < (size_t)t->n_unknown; i++)
    t->unk[i] *= f;
  *tp *= f;
}

int mrt_arc_normalize(const mrt_arc *A, mrt_solution *t, double *tp,
                      double sign) {
  double nrm = sqrt(mrt_arc_dot(A, t, *tp, t, *tp));
  if (!(nrm > 0.0) || !isfinite(nrm))
    return 1;
  mrt_arc_scale(t, tp, sign / nrm);
  return 0;
}

void mrt_arc_fill(mrt_colloc *C, const mrt_arc *A) {
  const int n = C->n, nu = C->nu, m = C->m, N = C->N;
  double *w = C->arc_w, *x0 = C->arc_x0;
  const int same = mrt_solution_same_mesh(A->base, &(mrt_solution){
                       .n_total = C->N, .n_phase = m, .off = C->off,
                       .tau = C->tau});
  double *work = same ? NULL : malloc(sizeof(double) * (2 * (size_t)n + 2 * m +
                                                      (size_t)C->n_param + nu + 1));
  double keep = C->parw[A->param];
  mrt_solution bb; /* the base as the problem sees it (the view's map) */
  const double *bp = NULL;
  int k, p, u, hb = -1, ht = -1;
  /* the base by its own C1 interpolant (its parameter: base_p) */
  C->parw[A->param] = A->base_p;
  if (work)
    bp = mrt_view_sol(C->W, C->parw, A->base, &bb, work + 2 * n + 2 * m);
  /* the base's own nodes and the natural row's zero weights in one copy
   * and one fill (node by node they were a call each) */
  if (same)
    memcpy(x0, A->base->y, sizeof(double) * (size_t)N * n);
  if (!A->tan)
    memset(w, 0, sizeof(double) * (size_t)N * n);
  for (k = 0; k < m && (!same || A->tan); k++)
    for (p = C->off[k]; p < C->off[k + 1]; p++) {
      if (same)
        ;
      else if (work)
        mrt_solution_eval_tau_at(C->P, bp, &bb, k, C->tau[p],
                                 x0 + (size_t)p * n, work, &hb);
      else
        arc_lin_at(A->base, k, C->tau[p], x0 + (size_t)p * n, &hb);
      if (A->tan) {
        arc_lin_at(A->tan, k, C->tau[p], w + (size_t)p * n, &ht);
        fill_terms(w + (size_t)p * n, A->sc, node_weight(C->off, C->tau, k, p, m),
                   n);
      }
    }
  for (u = 0; u < nu; u++) {
    x0[(size_t)N * n + u] = A->base->unk[u];
    w[(size_t)N * n + u] =
        A->tan ? A->tan->unk[u] / (A->sc[n + u] * A->sc[n + u]) : 0.0;
  }
  x0[(size_t)N * n + nu] = A->base_p;
  w[(size_t)N * n + nu] = A->tan ? A->tan_p / (A->sc[n + nu] * A->sc[n + nu])
                                 : 1.0 / A->sc[n + nu];
  C->arc_ds = A->ds;
  C->arc_pscale = A->sc[n + nu];
  C->parw[A->param] = keep;
  free(work);
}
