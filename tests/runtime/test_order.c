/*
 * test_order.c -- runtime.order: observed order of the collocation on
 * uniform meshes (opt.fixed_mesh = 1, N = 10, 20, 40, 80 intervals) for
 * the nonlinear Bratu problem y'' + lambda e^y = 0, y(0) = y(1) = 0, whose
 * exact solution y = -2 ln(cosh((x - 1/2) th/2) / cosh(th/4)) needs only
 * the scalar root th = sqrt(2 lambda) cosh(th/4) (lower branch, solved
 * here to machine precision).  The 3-stage Lobatto IIIA (bvp4c) scheme is
 * 4th order at the nodes: every log2(e_N / e_2N) must be 4 +- 0.3, with
 * e_N the max nodal error over both y and y'.  With the argument `mirk6`
 * the 6th-order MIRK scheme: 6 +- 0.3 on N = 5, 10, 20, 40 (at 80
 * intervals its error, ~1e-13, meets roundoff).
 *
 * Usage: rt_test_order [lobatto3|mirk6] [lambda] [rtol]
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

/* lower-branch theta: fixed point iteration (a contraction there), then
 * Newton to full precision */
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

static void bratu_exact(double th, double x, double *y) {
  double u = (x - 0.5) * th / 2;
  y[0] = -2 * log(cosh(u) / cosh(th / 4));
  y[1] = -th * tanh(u);
}

int main(int argc, char **argv) {
  const mrt_problem *P = &tp_bratu;
  const int mirk6 = argc > 1 && strcmp(argv[1], "mirk6") == 0;
  const int a0 = argc > 1 && (mirk6 || strcmp(argv[1], "lobatto3") == 0);
  const double lam = argc > 1 + a0 ? atof(argv[1 + a0]) : 3.0;
  const double order = mirk6 ? 6.0 : 4.0;
  double par[1] = {lam};
  double th = bratu_theta(lam);
  int bad = 0, Ns[4] = {10, 20, 40, 80};
  double err[4];
  if (mirk6)
    for (int i = 0; i < 4; i++)
      Ns[i] /= 2;
  printf("scheme %s, lambda = %g, theta = %.15g (residual %.1e)\n",
         mirk6 ? "mirk6" : "lobatto3", lam, th,
         th - sqrt(2 * lam) * cosh(th / 4));

  for (int i = 0; i < 4; i++) {
    mrt_options opt;
    mrt_solution sol;
    mrt_report rep;
    mrt_options_default(&opt, P);
    opt.quiet = 1;
    opt.fixed_mesh = 1;
    opt.scheme = mirk6 ? MRT_SCHEME_MIRK6 : MRT_SCHEME_LOBATTO3;
    opt.rtol = argc > 2 + a0 ? atof(argv[2 + a0]) : 1e-8;
    opt.atol = opt.rtol * 1e-2;
    int nodes = Ns[i] + 1;
    int st = tu_solve(P, &opt, par, &nodes, &sol, &rep);
    err[i] = NAN;
    if (!tu_req(st == MRT_OK, "N = %d: %s", Ns[i], mrt_status_name(st)) &&
        !tu_req(sol.n_total == nodes, "N = %d: %d nodes, fixed mesh changed",
                Ns[i], sol.n_total)) {
      double e = 0;
      for (int j = 0; j < sol.n_total; j++) {
        double ye[2];
        bratu_exact(th, sol.t[j], ye);
        e = fmax(e, fmax(fabs(sol.y[2 * j] - ye[0]),
                         fabs(sol.y[2 * j + 1] - ye[1])));
      }
      err[i] = e;
    } else {
      bad++;
    }
    printf("N = %3d intervals: max nodal error %.4e\n", Ns[i], err[i]);
    mrt_solution_free(&sol);
  }
  for (int i = 0; i + 1 < 4; i++) {
    char what[64];
    snprintf(what, sizeof what, "order log2(e_%d/e_%d)", Ns[i], Ns[i + 1]);
    bad += tu_abs(what, log2(err[i] / err[i + 1]), order, 0.3);
  }
  printf("%s\n", bad ? "FAIL" : "PASS");
  return bad ? 1 : 0;
}
