/*
 * test_layer.c -- runtime.layer: eps y'' + y' = 0, y(0) = 0, y(1) = 1 with
 * eps = 1e-3 and 1e-4, from a uniform 10-node mesh.
 *
 * Error bound: bvp4c-style control keeps the scaled residual of the C1
 * interpolant below rtol; for this stable linear problem the error is the
 * residual times a condition constant of order one, so we require
 *   max |y - y_exact|               <= 10 rtol          (|y| <= 1), and
 *   max |y' - y'_exact| / max|y'|  <= 10 rtol,
 * both over the nodes and 2000 points of the interpolant in between.
 * The same 10-node mesh with fixed_mesh = 1 must NOT meet that bound (or
 * must fail), so it is the adaptation that makes the answer accurate.
 */
#include <math.h>
#include <stdio.h>

#include "testutil.h"

static void exact(double eps, double x, double *y) {
  double d = -expm1(-1 / eps);
  y[0] = -expm1(-x / eps) / d;
  y[1] = exp(-x / eps) / (eps * d);
}

/* max errors of the interpolant at nodes and on a fine uniform grid,
 * the fine grid refined near x = 0 to see inside the layer */
static void errors(const mrt_problem *P, const double *par,
                   const mrt_solution *s, double *ey, double *ep) {
  double eps = par[0], scale = 1 / (eps * -expm1(-1 / eps));
  *ey = *ep = 0;
  for (int i = 0; i <= 4000 + s->n_total; i++) {
    double x, y[2], ye[2];
    if (i < s->n_total) {
      x = s->t[i];
      y[0] = s->y[2 * i], y[1] = s->y[2 * i + 1];
    } else {
      int j = i - s->n_total;
      x = j < 2000 ? j / 2000.0 : 20 * eps * (j - 2000) / 2000.0;
      mrt_solution_eval(P, par, s, 0, x, y);
    }
    exact(eps, x, ye);
    *ey = fmax(*ey, fabs(y[0] - ye[0]));
    *ep = fmax(*ep, fabs(y[1] - ye[1]) / scale);
  }
}

int main(void) {
  const mrt_problem *P = &tp_layer;
  const double epss[2] = {1e-3, 1e-4};
  int bad = 0;
  for (int k = 0; k < 2; k++) {
    double par[1] = {epss[k]}, ey, ep;
    mrt_options opt;
    mrt_solution sol;
    mrt_report rep;
    printf("--- eps = %g\n", epss[k]);
    mrt_options_default(&opt, P);
    opt.quiet = 1;
    opt.rtol = 1e-5;
    opt.atol = 1e-8;
    double bound = 10 * opt.rtol;

    int st = tu_solve(P, &opt, par, NULL, &sol, &rep);
    if (!tu_req(st == MRT_OK, "adaptive solve: %s", mrt_status_name(st))) {
      errors(P, par, &sol, &ey, &ep);
      printf("adaptive: %d nodes (from %d)\n", sol.n_total, P->phases[0].nodes);
      bad += tu_abs("adaptive: max |y - exact|", ey, 0, bound);
      bad += tu_abs("adaptive: max |y' - exact| / max|y'|", ep, 0, bound);
    } else {
      bad++;
    }
    mrt_solution_free(&sol);

    opt.fixed_mesh = 1;
    st = tu_solve(P, &opt, par, NULL, &sol, &rep);
    if (st == MRT_OK) {
      errors(P, par, &sol, &ey, &ep);
      printf("fixed 10-node mesh: max |y - exact| %.3e, max rel |y' - exact| "
             "%.3e, max residual %.3e (bound %.1e)\n",
             ey, ep, sol.stats.max_residual, bound);
      bad += tu_req(ey > bound || ep > bound,
                    "the fixed 10-node mesh already meets the bound");
    } else {
      printf("fixed 10-node mesh: %s (as required, it cannot meet the "
             "tolerance)\n", mrt_status_name(st));
    }
    mrt_solution_free(&sol);
  }
  printf("%s\n", bad ? "FAIL" : "PASS");
  return bad ? 1 : 0;
}
