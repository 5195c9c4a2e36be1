/*
 * test_scheme_agree.c -- runtime.scheme_agree: the tether pull of seed
 * Fig. S1 (tp_tether.c, z = 0 .. 150 nm in 150 steps) with the 6th-order
 * scheme (mirk6) and with bvp4c's (lobatto3), both at the problem's rtol
 * 1e-6, against a converged reference (lobatto3 at rtol 1e-7, whose
 * error is ~2e-7 pN; the truth does not come from the code under test).
 * At every step both schemes' forces (the integral F and the force
 * through the edge F_edge) must lie within 1e-5 pN of the reference (the tube force is 8.9 pN:
 * about 1e-6 relative, the tolerance), mirk6's within 1e-6 pN, and at
 * 150 nm the force must be the tube force 2 pi sqrt(sigma kappa) to 2e-4
 * (as runtime.tether).  mirk6 must also meet the tolerance on fewer
 * nodes: at most 60% of lobatto3's largest mesh (the point of a higher
 * order; measured 205 against 616 nodes on the 150-step sweep).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

static int sweep(const mrt_problem *P, const double *par, int scheme,
                 double rtol, mrt_run *run) {
  mrt_options opt;
  mrt_sweep sw = {5, 0.0, 150.0, 150};
  double t0 = tu_now();
  mrt_options_default(&opt, P);
  opt.quiet = 1;
  opt.scheme = scheme;
  if (rtol > 0) /* atol stays the problem's 1e-9, as with ./pull --tol */
    opt.rtol = rtol;
  memset(run, 0, sizeof *run);
  int st = mrt_run_sweep(P, &opt, par, &sw, run, NULL, NULL);
  int maxn = 0;
  for (int i = 0; i < run->n_steps; i++)
    if (run->steps[i].sol.stats.nodes > maxn)
      maxn = run->steps[i].sol.stats.nodes;
  if (st != MRT_OK)
    printf("  %s\n", run->rep.message);
  printf("%-8s rtol %g: %s, %d steps, max nodes %d, %.2f s\n",
         scheme == MRT_SCHEME_MIRK6 ? "mirk6" : "lobatto3", opt.rtol,
         mrt_status_name(st), run->n_steps, maxn, tu_now() - t0);
  return st == MRT_OK && run->n_steps == sw.steps + 1 ? maxn : -1;
}

int main(void) {
  const mrt_problem *P = &tp_tether;
  double par[7];
  mrt_run ref, l3, m6;
  int bad = 0;
  tu_defaults(P, par);
  const double Ftube = 2 * TU_PI * sqrt(par[1] * par[0]);
  int nref = sweep(P, par, MRT_SCHEME_LOBATTO3, 1e-7, &ref);
  int nl3 = sweep(P, par, MRT_SCHEME_LOBATTO3, 0, &l3);
  int nm6 = sweep(P, par, MRT_SCHEME_MIRK6, 0, &m6);
  bad += tu_req(nref > 0 && nl3 > 0 && nm6 > 0, "a sweep failed");
  if (!bad) {
    double el3 = 0, em6 = 0;
    int wl3 = 0, wm6 = 0;
    for (int i = 0; i < ref.n_steps; i++)
      for (int o = 0; o < 2; o++) { /* F, F_edge */
        double r = ref.steps[i].sol.out[o];
        double a = fabs(l3.steps[i].sol.out[o] - r);
        double b = fabs(m6.steps[i].sol.out[o] - r);
        if (a > el3) el3 = a, wl3 = i;
        if (b > em6) em6 = b, wm6 = i;
      }
    printf("worst force error: lobatto3 %.3g pN (z = %g), mirk6 %.3g pN "
           "(z = %g)\n", el3, l3.steps[wl3].value, em6, m6.steps[wm6].value);
    bad += tu_abs("lobatto3 worst force error [pN]", el3, 0, 1e-5);
    bad += tu_abs("mirk6 worst force error [pN]", em6, 0, 1e-6);
    bad += tu_rel("mirk6 F at 150 nm vs 2 pi sqrt(sigma kappa)",
                  m6.steps[m6.n_steps - 1].sol.out[0], Ftube, 2e-4);
    bad += tu_req(nm6 <= 0.6 * nl3, "mirk6 needs %d nodes, lobatto3 %d: "
                  "more than 60%%", nm6, nl3);
  }
  mrt_run_free(&ref);
  mrt_run_free(&l3);
  mrt_run_free(&m6);
  printf("%s\n", bad ? "FAIL" : "PASS");
  return bad ? 1 : 0;
}
