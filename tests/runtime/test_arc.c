/*
 * test_arc.c -- runtime.arc: the continuity test's one-pass secants
 * (arc.c mrt_arc_turn on two points of one mesh) against the two
 * mrt_arc_secant calls they replace, and mrt_arc_fill's bulk copy of the
 * base against the base's node values.
 *
 * mrt_arc_turn of points a, b on one mesh computes b - a against tb,
 * a - b against ta and |b - a|^2 in one pass over the nodes; the general
 * path (two meshes) is two mrt_arc_secant calls.  The truth here is
 * those two calls on the same inputs, combined by the rule documented
 * for mrt_arc_turn (mrt_internal.h, docs/runtime.md): par = dir *
 * <secant, tangent>, perp = sqrt(|s|^2 - par^2), a side within `noise`
 * says nothing, par <= 0 or perp > tan(MRT_ARC_MAX_TURN) par + noise
 * leaves the branch (-1), the turn is the sum of atan2(perp - noise,
 * par).  The turn and the distance must agree bitwise: the one pass
 * promises the same doubles, so any reordered sum or dropped sign shows.
 * Cases: 1-3 phases, n = 1, 2, 5, 6 and 33 states (scalar tails, the
 * heap buffer beyond 32), 0-2 unknowns, tangents on the points' mesh, on
 * another mesh (carried linearly) or absent, steps along the tangents
 * (a turn >= 0) and random ones (mostly -1), both directions.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mrt_internal.h"
#include "urand.h"

static unsigned long long rng = 0x9E3779B97F4A7C15ULL;
static double urand(void) { return tu_urand(&rng); }

/* a solution of n states and nu unknowns on m phases of np nodes each
 * (random interior nodes when jitter), values zero */
static void make(mrt_solution *s, int n, int nu, int m, int np, int jitter) {
  int k, i;
  memset(s, 0, sizeof *s);
  s->n_state = n;
  s->n_phase = m;
  s->n_unknown = nu;
  s->n_total = m * np;
  s->off = malloc(sizeof(int) * (size_t)(m + 1));
  s->tau = malloc(sizeof(double) * (size_t)s->n_total);
  s->t = malloc(sizeof(double) * (size_t)s->n_total);
  s->y = calloc((size_t)s->n_total * n, sizeof(double));
  s->unk = calloc((size_t)(nu > 0 ? nu : 1), sizeof(double));
  for (k = 0; k <= m; k++)
    s->off[k] = k * np;
  for (k = 0; k < m; k++)
    for (i = 0; i < np; i++) {
      double v = (double)i / (np - 1);
      if (jitter && i > 0 && i < np - 1)
        v = (i + 0.6 * (urand() - 0.5)) / (np - 1);
      s->tau[k * np + i] = v;
      s->t[k * np + i] = k + v;
    }
}

static void drop(mrt_solution *s) {
  free(s->off);
  free(s->tau);
  free(s->t);
  free(s->y);
  free(s->unk);
}

/* f(tau) per phase and state: smooth, different per component */
static double prof(int k, int j, double tau, double c) {
  return c * sin(1.3 * (j + 1) * tau + 0.7 * k) + 0.2 * (j - 1) * tau;
}

static void fill(mrt_solution *s, double c, double noise) {
  int k, p, j, u;
  for (k = 0; k < s->n_phase; k++)
    for (p = s->off[k]; p < s->off[k + 1]; p++)
      for (j = 0; j < s->n_state; j++)
        s->y[(size_t)p * s->n_state + j] =
            prof(k, j, s->tau[p], c) + noise * (urand() - 0.5);
  for (u = 0; u < s->n_unknown; u++)
    s->unk[u] = c * (u + 1) + noise * (urand() - 0.5);
}

/* the turn from two mrt_arc_secant calls, by mrt_arc_turn's rule */
static double turn_ref(const mrt_arc *A, const mrt_problem *P, double noise,
                       const double *par, const mrt_solution *a, double ap,
                       const mrt_solution *ta, double tap,
                       const mrt_solution *b, double bp,
                       const mrt_solution *tb, double tbp, double dir,
                       double *dist) {
  double da, na, db, nb, ang = 0.0;
  int side;
  mrt_arc_secant(A, P, par, a, ap, b, bp, tb, tbp, &db, &nb);
  mrt_arc_secant(A, P, par, b, bp, a, ap, ta, tap, &da, &na);
  if (!(nb >= 0.0) || !(na >= 0.0))
    return -1.0;
  *dist = sqrt(nb);
  da = -da;
  for (side = 0; side < 2; side++) {
    double pr = dir * (side ? db : da), n2 = side ? nb : na;
    double perp = sqrt(fmax(n2 - pr * pr, 0.0));
    if (!(side ? tb : ta))
      continue;
    if (sqrt(n2) <= noise)
      continue;
    if (pr <= 0.0 || perp > tan(MRT_ARC_MAX_TURN) * pr + noise)
      return -1.0;
    ang += atan2(fmax(perp - noise, 0.0), pr);
  }
  return ang;
}

int main(void) {
  static const int ns[] = {1, 2, 5, 6, 33};
  int fails = 0, cases = 0, positive = 0, fills = 0, c;
  for (c = 0; c < 2400; c++) {
    const int n = ns[c % 5], nu = (c / 5) % 3, m = 1 + (c / 15) % 3;
    const int np = 2 + (int)(urand() * 40), npt = 2 + (int)(urand() * 40);
    const int tmode_a = (c / 45) % 3, tmode_b = (c / 135) % 3;
    const int along = c % 2, dir = (c / 2) % 2 ? 1 : -1;
    mrt_solution a, b, ta, tb;
    mrt_problem P;
    mrt_arc A;
    double sc[40], par[1] = {0.0}, ap = 0.3, bp, tap = 0.8, tbp = 0.8;
    double dist = -7.0, dref = -7.0, got, want;
    int j, p;
    memset(&P, 0, sizeof P);
    P.n_state = n;
    P.n_unknown = nu;
    P.n_phase = m;
    P.n_param = 1;
    memset(&A, 0, sizeof A);
    A.param = 0;
    A.sc = sc;
    for (j = 0; j < n + nu + 1; j++)
      sc[j] = 0.5 + 2.0 * urand();
    make(&a, n, nu, m, np, c % 4 == 3);
    make(&b, n, nu, m, np, 0);
    memcpy(b.tau, a.tau, sizeof(double) * (size_t)a.n_total);
    /* tangents: 0 none, 1 on the points' mesh, 2 on another */
    make(&ta, n, nu, m, tmode_a == 2 ? npt : np, 1);
    make(&tb, n, nu, m, tmode_b == 2 ? npt : np, 1);
    if (tmode_a == 1)
      memcpy(ta.tau, a.tau, sizeof(double) * (size_t)a.n_total);
    if (tmode_b == 1)
      memcpy(tb.tau, a.tau, sizeof(double) * (size_t)a.n_total);
    fill(&a, 1.0, 0.0);
    fill(&ta, 0.05, along ? 1e-4 : 1.0);
    fill(&tb, 0.05, along ? 1e-4 : 1.0);
    /* b = a + step along the tangent's profile (or random) */
    bp = ap + dir * 0.8 * 0.1;
    for (p = 0; p < b.n_total; p++)
      for (j = 0; j < n; j++) {
        int k = 0;
        while (p >= b.off[k + 1])
          k++;
        b.y[(size_t)p * n + j] =
            a.y[(size_t)p * n + j] +
            (along ? dir * 0.1 * prof(k, j, b.tau[p], 0.05) : 0.05 * (urand() - 0.5)) +
            1e-9 * (urand() - 0.5);
      }
    for (j = 0; j < nu; j++)
      b.unk[j] = a.unk[j] + (along ? dir * 0.1 * 0.05 * (j + 1) : 0.05 * urand());
    if (c % 7 == 0) /* some entries exactly equal (differences of +0) */
      for (p = 0; p < b.n_total * n; p += 3)
        b.y[p] = a.y[p];
    got = mrt_arc_turn(&A, &P, c % 3 == 0 ? 1e-3 : 1e-12, par, &a, ap,
                       tmode_a ? &ta : NULL, tap, par, &b, bp,
                       tmode_b ? &tb : NULL, tbp, dir, &dist);
    want = turn_ref(&A, &P, c % 3 == 0 ? 1e-3 : 1e-12, par, &a, ap,
                    tmode_a ? &ta : NULL, tap, &b, bp, tmode_b ? &tb : NULL,
                    tbp, dir, &dref);
    cases++;
    positive += want >= 0.0;
    if (memcmp(&got, &want, sizeof got) || memcmp(&dist, &dref, sizeof dist)) {
      if (fails < 10)
        printf("FAIL case %d (n %d nu %d m %d np %d tangents %d/%d): turn "
               "%.17g want %.17g, dist %.17g want %.17g\n",
               c, n, nu, m, np, tmode_a, tmode_b, got, want, dist, dref);
      fails++;
    }
    /* mrt_arc_fill with a base on the collocation mesh: x0 is the base's
     * node values, the weights of the natural row zero */
    if (c % 10 == 0) {
      mrt_colloc C;
      double parw[1] = {0.0}, *x0 = malloc(sizeof(double) * ((size_t)a.n_total * n + nu + 1));
      double *w = malloc(sizeof(double) * ((size_t)a.n_total * n + nu + 1));
      int bad = 0;
      memset(&C, 0, sizeof C);
      C.n = n;
      C.nu = nu;
      C.m = m;
      C.N = a.n_total;
      C.off = a.off;
      C.tau = a.tau;
      C.parw = parw;
      C.P = &P;
      C.arc_w = w;
      C.arc_x0 = x0;
      A.base = &a;
      A.base_p = ap;
      A.tan = NULL;
      for (p = 0; p < a.n_total * n + nu + 1; p++)
        w[p] = x0[p] = NAN;
      mrt_arc_fill(&C, &A);
      for (p = 0; p < a.n_total * n; p++)
        bad += memcmp(&x0[p], &a.y[p], sizeof(double)) != 0 || w[p] != 0.0;
      for (j = 0; j < nu; j++)
        bad += x0[a.n_total * n + j] != a.unk[j] || w[a.n_total * n + j] != 0.0;
      bad += x0[a.n_total * n + nu] != ap ||
             w[a.n_total * n + nu] != 1.0 / sc[n + nu];
      if (bad) {
        printf("FAIL fill case %d: %d entries wrong\n", c, bad);
        fails++;
      }
      fills++;
      A.base = NULL;
      free(x0);
      free(w);
    }
    drop(&a);
    drop(&b);
    drop(&ta);
    drop(&tb);
  }
  printf("arc: %d turns (%d on the branch), %d fills; %d failure(s)\n", cases,
         positive, fills, fails);
  if (positive < cases / 8) {
    printf("FAIL: too few steps along the branch (%d)\n", positive);
    fails++;
  }
  return fails != 0;
}
