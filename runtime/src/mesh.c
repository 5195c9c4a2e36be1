/*
 * mesh.c -- bvp4c's mesh adaptation for the solver (solver.h).
 *
 * Design: after every converged Newton run the interval defects (the
 * scheme's residual estimate, colloc.c) decide each interval's fate:
 * one new node where the defect exceeds rtol, two where it exceeds
 * 100 rtol, and in the first passes two neighbours merge where both are
 * well below rtol and the merged interval is predicted to stay below
 * 0.1 rtol (defect ~ h^e, e = 3.5 for Simpson and 5.5 for mirk6: the
 * scheme's defect_exp), so a merge is never refined back.  An end
 * interval that stays the worst after a split, its defect falling far
 * slower than h^e (a singular end such as a membrane pole), is graded
 * geometrically towards the end by the observed rate instead.  The
 * solution is carried onto the new mesh by the scheme's C1 interpolant.
 * Work arrays grow geometrically, so a refining sweep reallocates a few
 * times only.
 */
#include "solver.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ */

int mrt_mesh_grow(mrt_solver *S, int N) {
  const int n = S->C.n, nu = S->C.nu;
  size_t NX;
  double *a;
  unsigned char *u;
  if (N <= S->cap_N)
    return MRT_OK;
  if (N < S->cap_N + S->cap_N / 2) /* geometric: few reallocations */
    N = S->cap_N + S->cap_N / 2;
  NX = (size_t)N * n + nu + 1;
  if (!(a = realloc(S->xw, sizeof(double) * NX))) return MRT_ENOMEM;
  S->xw = a;
  if (!(a = realloc(S->xn, sizeof(double) * NX))) return MRT_ENOMEM;
  S->xn = a;
  if (!(a = realloc(S->res, sizeof(double) * NX))) return MRT_ENOMEM;
  S->res = a;
  if (!(a = realloc(S->xlast, sizeof(double) * NX))) return MRT_ENOMEM;
  S->xlast = a;
  if (!(a = realloc(S->xold, sizeof(double) * NX))) return MRT_ENOMEM;
  S->xold = a;
  if (!(a = realloc(S->tn, sizeof(double) * (size_t)N))) return MRT_ENOMEM;
  S->tn = a;
  if (!(a = realloc(S->defect, sizeof(double) * (size_t)N))) return MRT_ENOMEM;
  S->defect = a;
  if (!(u = realloc(S->seen, NX))) return MRT_ENOMEM;
  S->seen = u;
  if (!(u = realloc(S->gr, (size_t)N))) return MRT_ENOMEM;
  S->gr = u;
  {
    int *ia = realloc(S->act, sizeof(int) * (size_t)N);
    if (!ia) return MRT_ENOMEM;
    S->act = ia;
  }
  S->cap_N = N;
  return MRT_OK;
}

/* Slot of interval p of phase k in S->end_d/end_h: 2k (first), 2k+1
 * (last), -1 (inner, or the phase's only interval). */
static int end_slot(const mrt_colloc *C, int k, int p) {
  if (C->off[k + 1] - C->off[k] < 3)
    return -1;
  if (p == C->off[k])
    return 2 * k;
  if (p == C->off[k + 1] - 2)
    return 2 * k + 1;
  return -1;
}

/* Is interval p (phase k) the worst of the mesh? */
static int is_worst(const mrt_solver *S, int k, int p) {
  const int nint = S->C.N - S->C.m;
  const double r = S->defect[p - k];
  int i;
  for (i = 0; i < nint; i++)
    if (S->defect[i] > r)
      return 0;
  return 1;
}

/* At most 2^JMAX narrower per pass: a guess interpolated from one
 * coarse interval onto many more graded nodes can send Newton astray
 * (tp_pole with mirk6 did with 12). */
#define JMAX 6

/* Nodes for an end interval that is the worst of the mesh again right
 * after the last pass split it as the worst (0: the ordinary rule).  Its
 * defect fell from d0 on width h0 to r on width h: the observed exponent
 * e = log(d0/r) / log(h0/h).  Near the asymptotic rate (e >= 0.8
 * defect_exp) the ordinary rule stands; below it (a layer or a singular
 * end narrower than the interval) the width that brings r under 0.5
 * rtol at that rate (e taken as at least 1) is reached by geometric
 * grading towards the end: nodes at h/2, h/4, ..., h/2^J from it
 * (2 <= J <= JMAX). */
static int graded_nodes(const mrt_solver *S, int k, int p, int pass,
                        double r) {
  const mrt_colloc *C = &S->C;
  const double emax = C->sch->defect_exp;
  int s = end_slot(C, k, p), J;
  double h, d0, h0, e, f;
  if (s < 0 || S->ends_pass != pass - 1 || pass < 2 || !(S->end_h[s] > 0))
    return 0;
  h = C->tau[p + 1] - C->tau[p];
  d0 = S->end_d[s];
  h0 = S->end_h[s];
  if (!(h < h0) || !is_worst(S, k, p))
    return 0;
  e = d0 > r ? log(d0 / r) / log(h0 / h) : 0.0;
  if (e >= 0.8 * emax)
    return 0;
  if (e < 1.0)
    e = 1.0;
  f = pow(r / (0.5 * S->opt.rtol), 1.0 / e);
  J = (int)ceil(log2(f));
  if (J < 2)
    J = 2;
  if (J > JMAX)
    J = JMAX;
  return J;
}

/* May two neighbouring intervals of widths h1, h2 and defects r, r2
 * merge?  Both must be below rtol (and at least least) and the residual
 * predicted for the merged one (res ~ h^e, each interval's constant, the
 * larger taken) below 0.1 rtol, so that it is not refined back. */
static int merges(double e, double rtol, double least, double r, double r2,
                  double h1, double h2) {
  const double lim = 0.1 * rtol, mx = r > r2 ? r : r2, mn = r > r2 ? r2 : r;
  double c1, c2;
  if (r > rtol || r2 > rtol || mn < least)
    return 0;
  /* the merged prediction is at least max(r, r2) (the merged interval
   * is wider than either) and at least min(r, r2) 2^e (it is at least
   * twice the narrower one); the computed one lies within 1e-14 of the
   * exact one (five roundings, three pows of < 1 ulp), so where either
   * bound is 1e-9 above the limit no merge can pass and the three
   * pows are skipped -- the same decision */
  if (mx * (1.0 - 1e-9) >= lim || mn * ldexp(1.0, (int)e) * (1.0 - 1e-9) >= lim)
    return 0;
  c1 = r / pow(h1, e);
  c2 = r2 / pow(h2, e);
  return (c1 > c2 ? c1 : c2) * pow(h1 + h2, e) < lim;
}

/* What to do with interval p (phase k): -1 merge with p+1, 0 keep, 1 or
 * 2 add that many nodes.  bvp4c's rule: one node where res > rtol, two
 * where res > 100 rtol (`refine` is the threshold for one node, rtol;
 * lowering it to refine ahead in sweeps did not pay off).  Merging needs both intervals below rtol and
 * the residual predicted for the merged one (res ~ h^defect_exp) below
 * 0.1 rtol, so it is not refined back; only in the first passes.  An end
 * interval that is the worst of the mesh in two passes running may get
 * more nodes, graded (graded_nodes; *graded = 1). */
static int interval_action(const mrt_solver *S, int k, int p, int pass,
                           double refine, int *graded) {
  const mrt_colloc *C = &S->C;
  const double rtol = S->opt.rtol;
  double r = S->defect[p - k];
  *graded = 0;
  if (r > refine) {
    int J = graded_nodes(S, k, p, pass, r);
    if (J > 0) {
      *graded = 1;
      return J;
    }
    return r > 100.0 * rtol ? 2 : 1;
  }
  if (pass <= 4 && p + 1 < C->off[k + 1] - 1 &&
      merges(C->sch->defect_exp, rtol, S->merge_floor, r, S->defect[p + 1 - k],
             C->tau[p + 1] - C->tau[p], C->tau[p + 2] - C->tau[p + 1]))
    return -1;
  return 0;
}

int mrt_mesh_merges(const mrt_solver *S, const int *off, const double *tau,
                    const double *defect, unsigned char *drop) {
  const mrt_colloc *C = &S->C;
  int k, p, cnt = 0;
  if (drop)
    memset(drop, 0, (size_t)off[C->m]);
  for (k = 0; k < C->m; k++)
    for (p = off[k]; p + 1 < off[k + 1] - 1; p++)
      if (merges(C->sch->defect_exp, S->opt.rtol, S->merge_floor, defect[p - k],
                 defect[p + 1 - k], tau[p + 1] - tau[p], tau[p + 2] - tau[p + 1])) {
        if (drop)
          drop[p + 1] = 1;
        cnt++, p++;
      }
  return cnt;
}

/* Node count of the next mesh. */
int mrt_mesh_plan(const mrt_solver *S, int pass, double refine) {
  const mrt_colloc *C = &S->C;
  int k, p, N = 0, g;
  for (k = 0; k < C->m; k++) {
    int cnt = 1;
    for (p = C->off[k]; p < C->off[k + 1] - 1; p++) {
      int a = interval_action(S, k, p, pass, refine, &g);
      cnt += 1 + (a > 0 ? a : 0);
      if (a < 0)
        p++;
    }
    N += cnt;
  }
  return N;
}

/* Build the next mesh into S->offn/tn and interpolated values into S->xn. */
void mrt_mesh_build(mrt_solver *S, const double *x, int pass,
                       double refine) {
  mrt_colloc *C = &S->C;
  int k, p, q = 0, j, g, s;
  /* the actions read the last pass's end records: decide all first */
  int *act = S->act;
  for (k = 0; k < C->m; k++)
    for (p = C->off[k]; p < C->off[k + 1] - 1; p++) {
      act[p] = interval_action(S, k, p, pass, refine, &g);
      S->gr[p] = (unsigned char)g;
#ifdef MRT_SOLVE_TRACE
      if (g && S->trace)
        fprintf(stderr, "trace grade pass %d phase %d interval %d: %d nodes "
                "(defect %.3g on h %.3g, before %.3g on %.3g)\n", pass, k,
                p - k, act[p], S->defect[p - k], C->tau[p + 1] - C->tau[p],
                S->end_d[end_slot(C, k, p)], S->end_h[end_slot(C, k, p)]);
#endif
      if (act[p] < 0)
        act[++p] = 0;
    }
  for (k = 0; k < 2 * C->m; k++)
    S->end_h[k] = 0.0;
  S->ends_pass = pass;
  S->offn[0] = 0;
  for (k = 0; k < C->m; k++) {
    S->tn[q++] = 0.0;
    for (p = C->off[k]; p < C->off[k + 1] - 1; p++) {
      double a = C->tau[p], b = C->tau[p + 1];
      const int J = act[p];
      if (J > 0 && (s = end_slot(C, k, p)) >= 0 && is_worst(S, k, p)) {
        S->end_d[s] = S->defect[p - k];
        S->end_h[s] = b - a;
      }
      if (S->gr[p] && p == C->off[k]) /* graded towards a */
        for (j = J; j >= 1; j--)
          S->tn[q++] = a + (b - a) * ldexp(1.0, -j);
      else if (S->gr[p]) /* graded towards b */
        for (j = 1; j <= J; j++)
          S->tn[q++] = b - (b - a) * ldexp(1.0, -j);
      else
        for (j = 1; j <= J; j++)
          S->tn[q++] = a + (b - a) * j / (J + 1);
      if (J < 0) {
        S->tn[q++] = C->tau[p + 2];
        p++;
      } else
        S->tn[q++] = b;
    }
    S->tn[q - 1] = 1.0;
    S->offn[k + 1] = q;
  }
  mrt_mesh_carry(S, x);
}

void mrt_mesh_carry(mrt_solver *S, const double *x) {
  mrt_colloc *C = &S->C;
  const int n = C->n, nu = C->nux, q = S->offn[C->m];
  int k, p, j;
  for (k = 0; k < C->m; k++)
    for (p = S->offn[k]; p < S->offn[k + 1]; p++)
      mrt_colloc_interp(C, x, k, S->tn[p], S->xn + (size_t)p * n);
  for (j = 0; j < nu; j++)
    S->xn[(size_t)q * n + j] = x[(size_t)C->N * n + j];
}

/* How many intervals of the new mesh old interval i is worth (its share
 * of the equidistributed mesh): (d / target)^(1/e), from res ~ h^e; at
 * least EQUI_WMIN (no new interval wider than about four old ones: the
 * model is asymptotic); 1 where the defect is below merge_floor (it says
 * nothing about the resolution) and for a phase's end intervals (a
 * singular end's defect does not fall as h^e). */
#define EQUI_WMIN 0.25
static double equi_weight(const mrt_solver *S, double d, double target,
                          int end) {
  double w;
  if (end || d < S->merge_floor)
    return 1.0;
  w = pow(d / target, 1.0 / S->C.sch->defect_exp);
  return w > EQUI_WMIN ? w : EQUI_WMIN;
}

int mrt_mesh_equi(mrt_solver *S, const int *off, const double *tau,
                  const double *defect, double target, int fill) {
  const int m = S->C.m;
  int k, p, q = 0, total = 0;
  for (k = 0; k < m; k++) {
    const int a = off[k], b = off[k + 1] - 1; /* the phase's first, last node */
    double W = 0.0, cum = 0.0, next;
    int nk, i;
    for (p = a; p < b; p++)
      W += equi_weight(S, defect[p - k], target, p == a || p == b - 1);
    nk = (int)ceil(W - 1e-9);
    if (nk < 1)
      nk = 1;
    total += nk + 1;
    if (!fill)
      continue;
    /* nodes where the cumulative weight, linear within each old
     * interval, reaches i W / nk */
    S->tn[q++] = 0.0;
    i = 1;
    next = W / nk;
    for (p = a; p < b && i < nk; p++) {
      const double w = equi_weight(S, defect[p - k], target, p == a || p == b - 1);
      while (i < nk && next <= cum + w) {
        double f = (next - cum) / w;
        S->tn[q++] = tau[p] + f * (tau[p + 1] - tau[p]);
        i++;
        next = W * i / nk;
      }
      cum += w;
    }
    while (i < nk) { /* roundoff at the end: the rest before 1 */
      S->tn[q] = 0.5 * (S->tn[q - 1] + 1.0);
      q++, i++;
    }
    S->tn[q++] = 1.0;
    S->offn[k + 1] = q;
  }
  if (fill)
    S->offn[0] = 0;
  return total;
}
