/*
 * test_quad.c -- runtime.quad: the observed order of the integral outputs
 * (outputs.c) on uniform meshes (opt.fixed_mesh = 1) against closed forms.
 * The problem is tp_bratu (y'' + lambda e^y = 0, y(0) = y(1) = 0) with
 * three outputs added here:
 *   I1 = integral of e^y  = -(y'(1) - y'(0))/lambda = 2 th tanh(th/4)/lambda
 *   I2 = integral of y'^2 = th^2 - 4 th tanh(th/4)
 *   M  = max of y         = 2 ln cosh(th/4)     (at x = 1/2)
 * (y = -2 ln(cosh((x - 1/2) th/2) / cosh(th/4)), th = sqrt(2 lambda)
 * cosh(th/4)).  With mirk6 the integrals are the scheme's own quadrature
 * on its stages, which must be 6th order: every log2(e_N / e_2N) for
 * N = 10, 20, 40, 80 must be 6 +- 0.3, and each error at most 3x the max
 * nodal error of y, y' on the same mesh (the quadrature adds no larger
 * error than the solution has; Boole's rule on the O(h^6) extension, used
 * before, gave 3.7x (I1) and 28x (I2) and fails this).  With `nomax` the MAX aggregate is left
 * out (the integrals then take the path without the extension).  With
 * lobatto3 (Simpson on the Hermite midpoint): 4 +- 0.3 on N = 10 .. 80.
 * Each solve's outputs (from the stage cache for mirk6) must equal
 * mrt_outputs' fresh ones to 1e-13 relative.
 * M is checked to 1e-5 relative at N = 5 (mid-interval: the vertex of
 * the Hermite search, O(h^4), gives 6.5e-6) and to 1e-9 at N = 40 (a
 * node; N = 5 and 40 are extra solves).  There too the solve's M, whose
 * midpoint values come from the defects' slopes (colloc.c sc_sl,
 * mrt_mirk6_mid, no rhs call), must equal the fresh one (three rhs calls
 * per interval, mrt_mirk6_inner) to 1e-13 relative: at N = 5 the maximum
 * is mid-interval, so a wrong or stale slope moves it (a slope of the
 * wrong point gives 2e-4).
 *
 * With mirk6 at N = 40 the outputs are also taken from a stage cache
 * (mrt_outputs_cached) made of the scheme's stages with one value NaN in
 * one interval and +inf in another: those intervals must fall back to
 * Simpson on the Hermite midpoint (outputs.c's finiteness test of the
 * cached stages), so every output stays finite and within 1e-7 relative
 * of the closed form (a non-finite stage that got through makes it NaN
 * or inf), and the cache untouched must give the fresh outputs to 1e-13.
 *
 * Usage: rt_test_quad [lobatto3|mirk6] [nomax]
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mrt_internal.h"
#include "testutil.h"

static double bratu_theta(double lam) {
  double th = 0;
  for (int i = 0; i < 200; i++) th = sqrt(2 * lam) * cosh(th / 4);
  for (int i = 0; i < 5; i++) {
    double g = th - sqrt(2 * lam) * cosh(th / 4);
    double dg = 1 - sqrt(2 * lam) * sinh(th / 4) / 4;
    th -= g / dg;
  }
  return th;
}

static void oexpr(int phase, double t, const double *y, const double *par,
                  const double *unk, double *q) {
  (void)phase, (void)t, (void)par, (void)unk;
  q[0] = exp(y[0]);
  q[1] = y[1] * y[1];
  q[2] = y[0];
}

static const mrt_agg aggs[] = {
    {MRT_AGG_INTEGRAL, 0, 0},
    {MRT_AGG_INTEGRAL, 0, 1},
    {MRT_AGG_MAX, 0, 2},
};
/* nomax: the third output is the integral of y instead (not checked) */
static const mrt_agg aggs_nomax[] = {
    {MRT_AGG_INTEGRAL, 0, 0},
    {MRT_AGG_INTEGRAL, 0, 1},
    {MRT_AGG_INTEGRAL, 0, 2},
};

static void output(const double *agg, const double *par, const double *unk,
                   double *out) {
  (void)par, (void)unk;
  out[0] = agg[0];
  out[1] = agg[1];
  out[2] = agg[2];
}

static const mrt_output_info outputs[] = {
    {{"I1", "", "integral of e^y", 1}, -1, -1},
    {{"I2", "", "integral of y'^2", 2}, -1, -1},
    {{"M", "", "max of y", 3}, -1, -1},
};

int main(int argc, char **argv) {
  mrt_problem P = tp_bratu;
  int mirk6 = 0, nomax = 0;
  for (int a = 1; a < argc; a++) {
    if (strcmp(argv[a], "mirk6") == 0)
      mirk6 = 1;
    else if (strcmp(argv[a], "nomax") == 0)
      nomax = 1;
    else if (strcmp(argv[a], "lobatto3") != 0) {
      fprintf(stderr, "usage: rt_test_quad [lobatto3|mirk6] [nomax]\n");
      return 2;
    }
  }
  const double lam = 3.0, order = mirk6 ? 6.0 : 4.0;
  double par[1] = {lam};
  const double th = bratu_theta(lam);
  const double want[3] = {2 * th * tanh(th / 4) / lam,
                          th * th - 4 * th * tanh(th / 4),
                          2 * log(cosh(th / 4))};
  int bad = 0, Ns[4] = {10, 20, 40, 80};
  double err[4][2], enode[4];
  P.oexpr = oexpr;
  P.aggs = nomax ? aggs_nomax : aggs;
  P.output = output;
  P.outputs = outputs;
  P.n_oexpr = 3;
  P.n_agg = 3;
  P.n_output = 3;
  if (mirk6) /* at N = 5, 8 I2 is not yet asymptotic (4.4, 5.6) */
    for (int i = 0; i < 4; i++)
      Ns[i] = 10 << i;
  printf("scheme %s%s, lambda = %g: I1 = %.15g, I2 = %.15g, M = %.15g\n",
         mirk6 ? "mirk6" : "lobatto3", nomax ? " (no MAX)" : "", lam,
         want[0], want[1], want[2]);
  for (int i = 0; i < 4; i++) {
    mrt_options opt;
    mrt_solution sol;
    mrt_report rep;
    mrt_options_default(&opt, &P);
    opt.quiet = 1;
    opt.fixed_mesh = 1;
    opt.scheme = mirk6 ? MRT_SCHEME_MIRK6 : MRT_SCHEME_LOBATTO3;
    opt.rtol = 1e-8;
    opt.atol = 1e-10;
    int nodes = Ns[i] + 1;
    int st = tu_solve(&P, &opt, par, &nodes, &sol, &rep);
    err[i][0] = err[i][1] = enode[i] = NAN;
    if (!tu_req(st == MRT_OK, "N = %d: %s", Ns[i], mrt_status_name(st)) &&
        !tu_req(sol.n_total == nodes, "N = %d: %d nodes, fixed mesh changed",
                Ns[i], sol.n_total)) {
      double e = 0;
      for (int j = 0; j < sol.n_total; j++) {
        double u = (sol.t[j] - 0.5) * th / 2;
        double y0 = -2 * log(cosh(u) / cosh(th / 4)), y1 = -th * tanh(u);
        e = fmax(e, fmax(fabs(sol.y[2 * j] - y0), fabs(sol.y[2 * j + 1] - y1)));
      }
      enode[i] = e;
      {
        /* mrt_solve's outputs come from the stage cache (mirk6); computed
         * afresh they must agree to roundoff */
        double keep[3];
        memcpy(keep, sol.out, sizeof keep);
        bad += tu_req(mrt_outputs(&P, par, &sol) == MRT_OK,
                      "mrt_outputs failed");
        for (int o = 0; o < 3; o++)
          bad += tu_rel("outputs afresh against the solve's", sol.out[o],
                        keep[o], 1e-13);
      }
      err[i][0] = fabs(sol.out[0] - want[0]);
      err[i][1] = fabs(sol.out[1] - want[1]);
      printf("N = %3d: nodal error %.3e, I1 error %.3e, I2 error %.3e\n",
             Ns[i], e, err[i][0], err[i][1]);
      if (mirk6) {
        bad += tu_req(err[i][0] <= 3 * e && err[i][1] <= 3 * e,
                      "N = %d: an integral's error above 3x the nodal error",
                      Ns[i]);
      }
    } else {
      bad++;
    }
    mrt_solution_free(&sol);
  }
  for (int i = 0; mirk6 && !nomax && i < 2; i++) {
    mrt_options opt;
    mrt_solution sol;
    mrt_report rep;
    int nodes = i ? 41 : 6;
    mrt_options_default(&opt, &P);
    opt.quiet = 1;
    opt.fixed_mesh = 1;
    opt.scheme = MRT_SCHEME_MIRK6;
    opt.rtol = 1e-8;
    opt.atol = 1e-10;
    int st = tu_solve(&P, &opt, par, &nodes, &sol, &rep);
    if (tu_req(st == MRT_OK, "N = %d: %s", nodes - 1, mrt_status_name(st))) {
      bad++;
    } else {
      double m_solve = sol.out[2];
      bad += tu_rel(i ? "M at N = 40 (a node)" : "M at N = 5 (mid-interval)",
                    m_solve, want[2], i ? 1e-9 : 1e-5);
      bad += tu_req(mrt_outputs(&P, par, &sol) == MRT_OK,
                    "mrt_outputs failed");
      bad += tu_rel("M afresh against the solve's (from the slopes)",
                    sol.out[2], m_solve, 1e-13);
      if (i == 1) { /* a stage cache with non-finite stages */
        const int n = P.n_state, N = sol.n_total;
        double *fn = malloc(sizeof(double) * (size_t)N * n);
        double *stc = malloc(sizeof(double) * (size_t)(N - 1) * 6 * n);
        double start, len, fresh[3];
        memcpy(fresh, sol.out, sizeof fresh);
        P.bounds(par, sol.unk, &start, &len);
        for (int p = 0; p < N; p++)
          P.rhs(0, start + len * sol.tau[p], sol.y + (size_t)p * n, par,
                sol.unk, fn + (size_t)p * n);
        for (int p = 0; p + 1 < N; p++) {
          const double ta = start + len * sol.tau[p];
          const double ht = start + len * sol.tau[p + 1] - ta;
          double *Y = stc + (size_t)p * 6 * n;
          bad += tu_req(mrt_mirk6_stages(&P, 0, ta, ht, par, sol.unk,
                                         sol.y + (size_t)p * n,
                                         sol.y + (size_t)(p + 1) * n,
                                         fn + (size_t)p * n,
                                         fn + (size_t)(p + 1) * n, Y,
                                         Y + 3 * n, 1) == 0,
                        "mirk6 stages of interval %d", p);
        }
        bad += tu_req(mrt_outputs_cached(&P, par, &sol, fn, stc, NULL) ==
                          MRT_OK,
                      "mrt_outputs_cached failed");
        for (int o = 0; o < 3; o++)
          bad += tu_rel("outputs from the stages as a cache", sol.out[o],
                        fresh[o], 1e-13);
        stc[(size_t)17 * 6 * n + 2 * n + 1] = NAN;  /* Y5 of interval 17 */
        stc[(size_t)19 * 6 * n + 0] = INFINITY;     /* Y3 of interval 19 */
        bad += tu_req(mrt_outputs_cached(&P, par, &sol, fn, stc, NULL) ==
                          MRT_OK,
                      "mrt_outputs_cached failed");
        printf("N = 40, non-finite stages in intervals 17 and 19: I1 %.15g, "
               "I2 %.15g, M %.15g\n", sol.out[0], sol.out[1], sol.out[2]);
        for (int o = 0; o < 3; o++)
          bad += tu_rel("outputs past non-finite stages (closed form)",
                        sol.out[o], want[o], 1e-7);
        free(fn);
        free(stc);
      }
    }
    mrt_solution_free(&sol);
  }
  for (int i = 0; i + 1 < 4; i++)
    for (int o = 0; o < 2; o++) {
      char what[80];
      snprintf(what, sizeof what, "I%d order log2(e_%d/e_%d)", o + 1, Ns[i],
               Ns[i + 1]);
      bad += tu_abs(what, log2(err[i][o] / err[i + 1][o]), order, 0.3);
    }
  printf("%s\n", bad ? "FAIL" : "PASS");
  return bad ? 1 : 0;
}
