/*
 * outputs.c -- scalar outputs of a solution: aggregates along the mesh,
 * then the problem's output function; sweep derivatives.
 *
 * Design: the runtime owns every quadrature and search so generated code
 * stays pointwise.  Integrals use Simpson per interval with the Hermite
 * midpoint value (the same cubic the collocation scheme defines, so the
 * quadrature is 4th order like the solution).  MIN/MAX look at nodes and
 * interval midpoints and, where the parabola through the three values
 * of an interval has its vertex inside it (opening the right way), also
 * at that vertex: that is where an interior extremum sits to O(h^2), so
 * the extreme value is found to O(h^4) even when it lies near a node.
 * A solution of the 6th-order scheme (stats.scheme = MRT_SCHEME_MIRK6)
 * integrates with the scheme's own quadrature: its weights 7/90, 16/45,
 * 2/15 on the node values and the three stages (s = 1/4, 3/4, 1/2) of
 * the interval.  That is the scheme applied to z' = q(t, y) appended to
 * the system (the stages do not depend on z), so the integral is 6th
 * order like the node values although the stages are only O(h^4):
 * two rhs calls per interval (the stages at 1/4, 3/4; the one at 1/2
 * needs only q).  runtime.quad asserts the order against closed forms.
 * MIN/MAX of such a solution take the midpoint value from the scheme's
 * O(h^6) extension: from the defect estimate's slopes at the same point
 * when the solve passes them (sl, colloc.c's slope cache: no rhs call),
 * else three more rhs calls (only in a phase with a MIN or MAX).  The
 * interval loop visits only the aggregates that look inside intervals.
 * (Before 2026-12-19 the integrals were Boole's rule on that extension,
 * seven rhs calls per interval; both 6th order.)
 */
#include "mrt_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct ows {
  const mrt_problem *P;
  const double *par;
  const mrt_solution *s;
  double *start, *len, *fa, *fb, *ym, *qa, *qb, *qm, *qv, *agg;
  double *y3, *q1, *q3, *q5, *mf, *mw; /* mirk6: stages, their q, F, work */
} ows;

static void hermite(int n, double s, double ht, const double *ya,
                    const double *yb, const double *fa, const double *fb,
                    double *y) {
  double s2 = s * s, s3 = s2 * s;
  double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s;
  double h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
  int j;
  for (j = 0; j < n; j++)
    y[j] = h00 * ya[j] + h01 * yb[j] + ht * (h10 * fa[j] + h11 * fb[j]);
}

static void upd_ext(double *acc, int kind, double v) {
  if (kind == MRT_AGG_MIN ? v < *acc : v > *acc)
    *acc = v;
}

int mrt_outputs(const mrt_problem *P, const double *par, mrt_solution *sol) {
  return mrt_outputs_cached(P, par, sol, NULL, NULL, NULL);
}

int mrt_outputs_cached(const mrt_problem *P, const double *par,
                       mrt_solution *sol, const double *fn, const double *st,
                       const double *sl) {
  const int n = P->n_state, m = P->n_phase, na = P->n_agg;
  const int nq = P->n_oexpr > 0 ? P->n_oexpr : 1;
  const double *unk = sol->unk;
  ows W;
  double *buf;
  int *ia; /* the phase's aggregates that look inside intervals */
  int k, p, a, o, i, nia;
  const int mk = sol->stats.scheme == MRT_SCHEME_MIRK6;
  size_t sz = 2 * (size_t)m + 3 * (size_t)n + 4 * (size_t)nq + (size_t)na + 1 +
              12 * (size_t)n + 3 * (size_t)nq;
  if (P->n_output == 0)
    return MRT_OK;
  if (!par)
    par = P->param_default;
  buf = malloc(sizeof(double) * sz + sizeof(int) * ((size_t)na + 1));
  if (!buf)
    return MRT_ENOMEM;
  ia = (int *)(void *)(buf + sz);
  W.P = P;
  W.par = par;
  W.s = sol;
  W.start = buf;
  W.len = W.start + m;
  W.fa = W.len + m;
  W.fb = W.fa + n;
  W.ym = W.fb + n;
  W.qa = W.ym + n;
  W.qb = W.qa + nq;
  W.qm = W.qb + nq;
  W.qv = W.qm + nq;
  W.agg = W.qv + nq;
  W.y3 = W.agg + na;
  W.mf = W.y3 + 3 * n;
  W.mw = W.mf + 3 * n;
  W.q1 = W.mw + 6 * n;
  W.q3 = W.q1 + nq;
  W.q5 = W.q3 + nq;
  P->bounds(par, unk, W.start, W.len);
  for (a = 0; a < na; a++) {
    int kind = P->aggs[a].kind;
    W.agg[a] = kind == MRT_AGG_MIN   ? INFINITY
               : kind == MRT_AGG_MAX ? -INFINITY
                                     : 0.0;
  }
  for (k = 0; k < m && na > 0; k++) {
    const double len = W.len[k];
    int need_int = 0, need_mm = 0; /* this phase's aggregate kinds */
    nia = 0;
    int first = sol->off[k], last = sol->off[k + 1] - 1;
    double ta = W.start[k] + len * sol->tau[first];
    const double *fa = W.fa, *fb;
    P->oexpr(k, ta, sol->y + (size_t)first * n, par, unk, W.qa);
    if (fn)
      fa = fn + (size_t)first * n;
    else
      P->rhs(k, ta, sol->y + (size_t)first * n, par, unk, W.fa);
    for (a = 0; a < na; a++) {
      const mrt_agg *g = &P->aggs[a];
      if (g->phase == k && g->kind == MRT_AGG_START)
        W.agg[a] = W.qa[g->expr];
      if ((g->phase == k || g->phase < 0) &&
          (g->kind == MRT_AGG_MIN || g->kind == MRT_AGG_MAX)) {
        upd_ext(&W.agg[a], g->kind, W.qa[g->expr]);
        need_mm = 1;
      }
      if ((g->phase == k || g->phase < 0) && g->kind == MRT_AGG_INTEGRAL)
        need_int = 1;
      if ((g->phase == k || g->phase < 0) &&
          (g->kind == MRT_AGG_INTEGRAL || g->kind == MRT_AGG_MIN ||
           g->kind == MRT_AGG_MAX))
        ia[nia++] = a; /* in a's order: each sum as before */
    }
    for (p = first; p < last; p++) {
      const double *ya = sol->y + (size_t)p * n, *yb = ya + n;
      double tb = W.start[k] + len * sol->tau[p + 1];
      double ht = tb - ta;
      double *sw;
      const double *Y = W.y3, *F = W.mf; /* the stages' states and rhs */
      int stg = 0, mid = 0, j;
      if (fn) {
        fb = fn + (size_t)(p + 1) * n;
      } else {
        P->rhs(k, tb, yb, par, unk, W.fb);
        fb = W.fb;
      }
      P->oexpr(k, tb, yb, par, unk, W.qb);
      /* mirk6: the stages (Y3, Y4, Y5 at s = 1/4, 3/4, 1/2) for the
       * integrals, the extension's midpoint for MIN/MAX; otherwise (or
       * where a stage is not finite) the Hermite midpoint; from the
       * stage cache where given (the residual's stages: in tau there, so
       * they agree with the ones computed here to roundoff) */
      if (mk && (need_int || need_mm) && st) {
        Y = st + (size_t)p * 6 * n;
        F = Y + 3 * n;
        {
          /* v - v is 0 for a finite v, NaN for an infinite or NaN one:
           * one test for the 3n values instead of 3n (two sums, so the
           * adds do not wait for each other: the same verdict) */
          double z0 = 0.0, z1 = 0.0;
          for (j = 0; j + 2 <= 3 * n; j += 2) {
            z0 += Y[j] - Y[j];
            z1 += Y[j + 1] - Y[j + 1];
          }
          if (j < 3 * n)
            z0 += Y[j] - Y[j];
          stg = z0 + z1 == 0.0;
        }
      } else if (mk && (need_int || need_mm)) {
        stg = !mrt_mirk6_stages(P, k, ta, ht, par, unk, ya, yb, fa, fb, W.y3,
                                W.mf, need_mm);
      }
      if (stg && need_int) {
        P->oexpr(k, ta + 0.25 * ht, Y, par, unk, W.q1);
        P->oexpr(k, ta + 0.75 * ht, Y + n, par, unk, W.q3);
        P->oexpr(k, ta + 0.5 * ht, Y + 2 * n, par, unk, W.q5);
      }
      if (stg && need_mm &&
          (sl && st ? !mrt_mirk6_mid(n, ht, ya, yb, fa, fb,
                                     sl + (size_t)p * 3 * n, W.ym)
                    : !mrt_mirk6_inner(P, k, ta, ht, par, unk, ya, yb, fa, fb,
                                       F, W.ym, W.mw))) {
        P->oexpr(k, ta + 0.5 * ht, W.ym, par, unk, W.qm);
        mid = 1;
      }
      if (!mid && (!stg || need_mm)) {
        hermite(n, 0.5, ht, ya, yb, fa, fb, W.ym);
        P->oexpr(k, ta + 0.5 * ht, W.ym, par, unk, W.qm);
      }
      for (i = 0; i < nia; i++) {
        const mrt_agg *g = &P->aggs[a = ia[i]];
        double qa, qm, qb;
        qa = W.qa[g->expr];
        qb = W.qb[g->expr];
        if (g->kind == MRT_AGG_INTEGRAL && stg) {
          /* the scheme's weights, in phi's order (colloc.c) */
          W.agg[a] += ht * (7.0 / 90.0 * (qa + qb) +
                            16.0 / 45.0 * W.q1[g->expr] +
                            16.0 / 45.0 * W.q3[g->expr] +
                            2.0 / 15.0 * W.q5[g->expr]);
          continue;
        }
        qm = W.qm[g->expr];
        if (g->kind == MRT_AGG_INTEGRAL) {
          W.agg[a] += ht / 6.0 * (qa + 4.0 * qm + qb);
        } else if (g->kind == MRT_AGG_MIN || g->kind == MRT_AGG_MAX) {
          double sg = g->kind == MRT_AGG_MAX ? 1.0 : -1.0;
          upd_ext(&W.agg[a], g->kind, qm);
          upd_ext(&W.agg[a], g->kind, qb);
          {
            double A = 2.0 * (qb + qa - 2.0 * qm), B = 4.0 * qm - 3.0 * qa - qb;
            if (sg * A < 0.0) {
              double s = -B / (2.0 * A);
              if (s > 0.0 && s < 1.0) {
                hermite(n, s, ht, ya, yb, fa, fb, W.ym);
                P->oexpr(k, ta + s * ht, W.ym, par, unk, W.qv);
                upd_ext(&W.agg[a], g->kind, W.qv[g->expr]);
              }
            }
          }
        }
      }
      /* the next interval starts where this one ends */
      if (!fn) {
        sw = W.fa;
        W.fa = W.fb;
        W.fb = sw;
      }
      fa = fb;
      sw = W.qa;
      W.qa = W.qb;
      W.qb = sw;
      ta = tb;
    }
    for (a = 0; a < na; a++) {
      const mrt_agg *g = &P->aggs[a];
      if (g->phase == k && g->kind == MRT_AGG_END)
        W.agg[a] = W.qa[g->expr];
    }
  }
  P->output(W.agg, par, unk, sol->out);
  for (o = 0; o < P->n_output; o++)
    if (P->outputs[o].d_num >= 0)
      sol->out[o] = NAN;
  free(buf);
  return MRT_OK;
}

void mrt_run_derivatives(mrt_run *run) {
  const mrt_problem *P = run->P;
  int o, s, ns = run->n_steps;
  if (!P)
    return;
  for (o = 0; o < P->n_output; o++) {
    int dn = P->outputs[o].d_num, dd = P->outputs[o].d_den;
    if (dn < 0)
      continue;
    for (s = 0; s < ns; s++) {
      double v = NAN;
      if (ns >= 2 && dd >= 0 && dd < P->n_output && dn < P->n_output) {
        int i0 = s > 0 ? s - 1 : s, i1 = s < ns - 1 ? s + 1 : s;
        double num = run->steps[i1].sol.out[dn] - run->steps[i0].sol.out[dn];
        double den = run->steps[i1].sol.out[dd] - run->steps[i0].sol.out[dd];
        v = num / den;
      }
      run->steps[s].sol.out[o] = v;
    }
  }
}
