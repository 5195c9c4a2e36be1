/*
 * test_tether.c -- runtime.tether (full) and
 * runtime.tether_quick: the tether pull of seed Fig. S1 (tp_tether.c).
 *
 * full   pull z = 0 .. 150 nm in 150 steps.  The force at 150 nm must be
 *        the tube force 2 pi sqrt(sigma kappa) = 8.8858 pN to 2e-4
 *        relative (energy kappa (H - C)^2: tube radius sqrt(kappa/(4
 *        sigma)) = 7.07 nm), and the force-height curve must overshoot:
 *        max F > 1.05 F(150 nm) at some z in 40 .. 90 nm.
 * quick  z = 0 .. 15 nm in 15 steps (cheap enough for the sanitizers).
 * Both:  the applied force (2 pi kappa/R0) int f dalpha and the force
 *        through the patch edge -(2 pi kappa/R0) Q(1/2) are different
 *        functionals of the solution that force balance makes equal
 *        (dQ/dalpha = -f is checked on the equations in runtime.jac.tether):
 *        they must agree to 1e-5 of the tube force at every step (the
 *        collocation conserves the balance only to its discretisation
 *        error, ~1e-7 at rtol 1e-6), and the
 *        force must be positive and increasing while the pole is pulled up
 *        through the first 15 nm.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

/* Usage: rt_test_tether full|quick [rtol=R] [nodes=N] [cluster=C]
 * [steps=S] [zmax=Z] [g=G] [verbose=1]; the overrides are for
 * investigating the solver, the ctests use none. */
int main(int argc, char **argv) {
  int full = !(argc > 1 && strcmp(argv[1], "quick") == 0);
  mrt_problem Pl = tp_tether;
  mrt_phase_info ph = tp_tether.phases[0];
  const mrt_problem *P = &Pl;
  double par[7];
  tu_defaults(P, par);
  const double kappa = par[0], sigma = par[1];
  const double Ftube = 2 * TU_PI * sqrt(sigma * kappa);
  mrt_options opt;
  mrt_options_default(&opt, P);
  opt.quiet = 1;
  mrt_sweep sw = {5, 0.0, full ? 150.0 : 15.0, full ? 150 : 15};
  int verbose = 0;
  for (int i = 2; i < argc; i++) {
    const char *eq = strchr(argv[i], '=');
    double v = eq ? atof(eq + 1) : 0;
    if (!eq) return 2;
    if (!strncmp(argv[i], "rtol=", 5)) opt.rtol = v, opt.atol = 1e-3 * v;
    else if (!strncmp(argv[i], "nodes=", 6)) ph.nodes = (int)v;
    else if (!strncmp(argv[i], "cluster=", 8)) ph.cluster = v;
    else if (!strncmp(argv[i], "steps=", 6)) sw.steps = (int)v;
    else if (!strncmp(argv[i], "zmax=", 5)) sw.to = v;
    else if (!strncmp(argv[i], "g=", 2)) par[4] = v;
    else if (!strncmp(argv[i], "verbose=", 8)) verbose = (int)v;
    else return 2;
  }
  Pl.phases = &ph;
  printf("tether: rtol %g, %d initial nodes, cluster %g, z 0..%g nm in %d "
         "steps\n", opt.rtol, ph.nodes, ph.cluster, sw.to, sw.steps);
  mrt_run run;
  memset(&run, 0, sizeof run);
  int bad = 0;

  double t0 = tu_now();
  int st = mrt_run_sweep(P, &opt, par, &sw, &run, NULL, NULL);
  double secs = tu_now() - t0;
  long newton = 0;
  int maxnodes = 0, imax = -1;
  double fmaxv = -INFINITY, worst_bal = 0, zbal = 0;
  for (int i = 0; i < run.n_steps; i++) {
    mrt_step *s = &run.steps[i];
    const double *o = s->sol.out;
    newton += s->sol.stats.newton_iters;
    if (s->sol.stats.nodes > maxnodes) maxnodes = s->sol.stats.nodes;
    if (o[0] > fmaxv) fmaxv = o[0], imax = i;
    double bal = fabs(o[0] - o[1]) / Ftube;
    if (bal > worst_bal) worst_bal = bal, zbal = o[2];
    if (verbose || i % (full ? 10 : 3) == 0 || i == run.n_steps - 1)
      printf("  z %6.1f nm  F %9.5f pN  F_edge %9.5f pN  A %10.5f  r_edge "
             "%7.3f nm  nodes %5d  newton %3d  residual %.2e\n",
             o[2], o[0], o[1], o[3], o[4], s->sol.stats.nodes,
             s->sol.stats.newton_iters, s->sol.stats.max_residual);
  }
  printf("tether %s: %s, %d of %d steps, %.2f s, %ld Newton iterations, "
         "max %d nodes (rtol %g, atol %g)\n  message: %s\n",
         full ? "full" : "quick", mrt_status_name(st), run.n_steps,
         run.planned, secs, newton, maxnodes, opt.rtol, opt.atol,
         run.rep.message);
  bad += tu_req(st == MRT_OK, "sweep status %s", mrt_status_name(st));
  bad += tu_req(run.n_steps == sw.steps + 1, "%d steps kept, want %d",
                run.n_steps, sw.steps + 1);
  bad += tu_abs("worst |F - F_edge| / F_tube", worst_bal, 0, 1e-5);
  printf("  (worst force balance at z = %g nm)\n", zbal);

  int mono = 1;
  for (int i = 1; i < run.n_steps && run.steps[i].sol.out[2] <= 15.0; i++)
    mono &= run.steps[i].sol.out[0] > run.steps[i - 1].sol.out[0];
  bad += tu_req(run.n_steps > 1 && mono && run.steps[1].sol.out[0] > 0,
                "F not positive and increasing over the first 15 nm");

  if (full && run.n_steps == sw.steps + 1) {
    const double *last = run.steps[run.n_steps - 1].sol.out;
    bad += tu_rel("F at 150 nm vs 2 pi sqrt(sigma kappa)", last[0], Ftube,
                  2e-4);
    double zmax = run.steps[imax].sol.out[2];
    printf("max F %.5f pN at z = %.1f nm (%.4f x F(150 nm))\n", fmaxv, zmax,
           fmaxv / last[0]);
    bad += tu_req(fmaxv > 1.05 * last[0] && zmax >= 40 && zmax <= 90,
                  "no force overshoot > 5%% at z in 40..90 nm");
  }
  mrt_run_free(&run);
  printf("%s\n", bad ? "FAIL" : "PASS");
  return bad ? 1 : 0;
}
