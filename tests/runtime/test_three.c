/*
 * test_three.c -- runtime.three: three phases, interface conditions and
 * an unknown phase length L (see tp_three.c for the closed form).  At
 * rtol 1e-8 the unknown L = sqrt(tan 1 - 1/2) and y, w at points in every
 * phase must agree with the closed form to 1e-7, and the outputs w(3) and
 * int_0^3 y dt (an integral over all phases) too.
 */
#include <math.h>
#include <stdio.h>

#include "testutil.h"

static void exact(double yL, double t, double *y) {
  double t1 = tan(1.0), L = sqrt(t1 - yL), T = 1 + L;
  double w1 = -log(cos(1.0)), wT = w1 + t1 * L - L * L * L / 3;
  if (t <= 1) {
    y[0] = tan(t), y[1] = -log(cos(t));
  } else if (t <= T) {
    double s = t - 1;
    y[0] = t1 - s * s, y[1] = w1 + t1 * s - s * s * s / 3;
  } else {
    y[0] = yL * T / t, y[1] = wT + yL * yL * T * T * (1 / T - 1 / t);
  }
}

int main(void) {
  const mrt_problem *P = &tp_three;
  double par[1] = {0.5};
  const double yL = par[0], L = sqrt(tan(1.0) - yL), T = 1 + L;
  int bad = 0;
  mrt_options opt;
  mrt_solution sol;
  mrt_report rep;
  mrt_options_default(&opt, P);
  opt.quiet = 1;
  opt.rtol = 1e-8;
  opt.atol = 1e-10;
  int st = tu_solve(P, &opt, par, NULL, &sol, &rep);
  if (tu_req(st == MRT_OK, "solve: %s", mrt_status_name(st))) {
    mrt_solution_free(&sol);
    printf("FAIL\n");
    return 1;
  }
  printf("nodes per phase: %d %d %d\n", sol.off[1] - sol.off[0],
         sol.off[2] - sol.off[1], sol.off[3] - sol.off[2]);
  bad += tu_rel("L = sqrt(tan 1 - yL)", sol.unk[0], L, 1e-7);
  /* phase k, t: one interior point per phase, plus the interfaces */
  const struct {
    int k;
    double t;
  } pts[] = {{0, 0.5}, {0, 1.0}, {1, 1.0}, {1, 1.6}, {1, T},
             {2, T},   {2, 2.5}, {2, 3.0}};
  for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++) {
    double y[2], ye[2];
    char what[64];
    mrt_solution_eval(P, par, &sol, pts[i].k, pts[i].t, y);
    exact(yL, pts[i].t, ye);
    snprintf(what, sizeof what, "phase %d, t = %.4f: y", pts[i].k, pts[i].t);
    bad += tu_rel(what, y[0], ye[0], 1e-7);
    snprintf(what, sizeof what, "phase %d, t = %.4f: w", pts[i].k, pts[i].t);
    bad += tu_rel(what, y[1], ye[1], 1e-7);
  }
  /* the mesh must follow the unknown phase boundaries */
  bad += tu_abs("t at end of phase 1 vs 1 + L", sol.t[sol.off[2] - 1],
                1 + sol.unk[0], 1e-14);
  bad += tu_abs("t at start of phase 2 vs 1 + L", sol.t[sol.off[2]],
                1 + sol.unk[0], 1e-14);
  double w3[2];
  exact(yL, 3.0, w3);
  double inty = -log(cos(1.0)) + tan(1.0) * L - L * L * L / 3 +
                yL * T * log(3 / T);
  bad += tu_rel("output L", sol.out[0], L, 1e-7);
  bad += tu_rel("output w(3)", sol.out[1], w3[1], 1e-7);
  bad += tu_rel("output int_0^3 y dt", sol.out[2], inty, 1e-7);
  mrt_solution_free(&sol);
  printf("%s\n", bad ? "FAIL" : "PASS");
  return bad ? 1 : 0;
}
