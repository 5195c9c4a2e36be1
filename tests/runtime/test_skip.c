/*
 * test_skip.c -- runtime.skip: a sweep gives every other point of a smooth
 * stretch no tangent of its own (sweep.c, "points without a tangent";
 * docs/runtime.md, Sweeps), and still stops at a branch point exactly as
 * when every point had one.
 *
 *   (every sweep here also checks the progress callback's contract,
 *   testutil.h tu_seen: a row reported is final; points kept without a
 *   sign yet are reported once they have one, at most 2 at the end not)
 *   buckle  u'' + p sin u = 0 along u = 0 (tp_buckle): det J changes sign
 *           at p = pi^2, the branch stays smooth, so points without a
 *           tangent (and without a determinant sign) occur right up to
 *           it.  For sweeps 5 -> 15 in 10 .. 31 steps (every alignment of
 *           the crossing with the points that have a sign and those that
 *           do not): the sweep must stop with MRT_EFOLD, keep exactly the
 *           planned values below pi^2 (none beyond it, the last within one
 *           step of it), each kept step with det sign +1 (known: a point
 *           without a tangent gets its sign confirmed or computed), and
 *           the message must name the two planned values around pi^2.
 *   bratu   y'' + lambda e^y = 0 on the lower branch, lambda 0.5 -> 3.4 in
 *           29 steps (rtol 1e-6): y'(0) against the closed form at every
 *           step (1e-4 rel; th = sqrt(2 lambda) cosh(th/4), y'(0) =
 *           th tanh(th/4)), det sign +1 at every step.
 *   premesh the mesh adapted ahead (mrt_solver_premesh, the sweep's
 *           pre_refine): Bratu at lambda = 1 solved on 10 intervals at
 *           rtol 1e-8 (a fixed mesh), then the mesh pass on predicted
 *           defects 2 rtol in interval 3 and 0.5 rtol elsewhere (no
 *           merge: a merged pair is predicted at 0.5 x 2^5.5 rtol): the
 *           mesh must gain exactly the midpoint of interval 3, keep the
 *           node values, and carry y there to the closed form within
 *           2e-6 (the mesh's own error at its nodes is about 1e-7;
 *           linear interpolation would miss by h^2/8 |y''| = 1.5e-3).
 *           Predicted defects all 0.5 rtol, or a solver with a fixed
 *           mesh: the mesh stays (returns 0).  Coarsening (min_drop > 0,
 *           the equidistributing mesh for 0.1 rtol): at 0.5 rtol, or
 *           below the floor 1e-6 rtol, nothing; at 1e-4 rtol the mesh
 *           worked out by hand (the old nodes 0, 0.1, 0.5, 0.9, 1, their
 *           values kept), made for min_drop 6 and refused for 7.
 *   coarsen a sweep from 161 nodes, far more than rtol 1e-6 needs, must
 *           coarsen to at most half, y'(0) on the closed form to 2e-6.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mrt_internal.h"
#include "testutil.h"

/* Does msg contain the number want (to tol)? */
static int names_value(const char *msg, double want, double tol) {
  const char *p;
  for (p = msg; *p; p++) {
    char *end;
    double v;
    if (!(*p == '-' || (*p >= '0' && *p <= '9')))
      continue;
    v = strtod(p, &end);
    if (end != p && fabs(v - want) <= tol)
      return 1;
    if (end != p)
      p = end - 1;
  }
  return 0;
}

/* The sweep, with the progress contract recorded in z (testutil.h): a
 * point kept without a sign may get one or be dropped later, so it is
 * reported only then. */
static int run_sweep(const mrt_problem *P, double from, double to, int steps,
                     double rtol, mrt_run *run, tu_seen *z) {
  double par[8];
  mrt_options opt;
  mrt_sweep sw = {0, from, to, steps};
  int st;
  tu_defaults(P, par);
  mrt_options_default(&opt, P);
  opt.quiet = 1;
  opt.rtol = rtol;
  opt.atol = rtol * 1e-3;
  memset(run, 0, sizeof *run);
  memset(z, 0, sizeof *z);
  z->run = run;
  st = mrt_run_sweep(P, &opt, par, &sw, run, tu_progress, z);
  printf("%s: sweep %g -> %g in %d steps: %s, %d of %d kept, %d reported in "
         "%d calls\n  %s\n", P->name, from, to, steps, mrt_status_name(st),
         run->n_steps, run->planned, z->n, z->calls, run->rep.message);
  return st;
}

static int buckle(int steps) {
  const double pc = TU_PI * TU_PI, h = 10.0 / steps;
  const int below = (int)floor((pc - 5.0) / h) + 1; /* planned values < pi^2 */
  mrt_run run;
  tu_seen z;
  int bad = 0, i;
  int st = run_sweep(&tp_buckle, 5.0, 15.0, steps, 1e-3, &run, &z);
  bad += tu_seen_check(&z, 2);
  bad += tu_req(st == MRT_EFOLD, "status %s, want MRT_EFOLD",
                mrt_status_name(st));
  bad += tu_req(run.n_steps == below, "%d steps kept, want the %d below pi^2",
                run.n_steps, below);
  for (i = 0; i < run.n_steps; i++) {
    const mrt_step *s = &run.steps[i];
    bad += tu_req(fabs(s->value - (5.0 + i * h)) <= 1e-12,
                  "step %d at p = %.17g, planned %.17g", i, s->value,
                  5.0 + i * h);
    bad += tu_req(s->value < pc, "kept step at p = %.9g beyond pi^2",
                  s->value);
    bad += tu_req(s->sol.stats.det_sign == 1, "step %d (p = %g): det sign %d",
                  i, s->value, s->sol.stats.det_sign);
    bad += tu_req(fabs(s->sol.out[0]) < 1e-12, "left the trivial branch");
  }
  bad += tu_req(names_value(run.rep.message, 5.0 + (below - 1) * h, 1e-3 * h) &&
                    names_value(run.rep.message, 5.0 + below * h, 1e-3 * h),
                "the message names not both %g and %g", 5.0 + (below - 1) * h,
                5.0 + below * h);
  mrt_run_free(&run);
  return bad;
}

/* Bratu's lower branch: th by bisection on th = sqrt(2 lam) cosh(th/4)
 * (below the fold's th = 4.798714561) */
static double bratu_theta(double lam) {
  double a = 0.0, b = 4.798714561;
  int k;
  for (k = 0; k < 200; k++) {
    double c = 0.5 * (a + b);
    if (c - sqrt(2.0 * lam) * cosh(c / 4.0) < 0.0)
      a = c;
    else
      b = c;
  }
  return 0.5 * (a + b);
}

/* y'(0) = th tanh(th/4) there */
static double bratu_dy0(double lam) {
  const double th = bratu_theta(lam);
  return th * tanh(th / 4.0);
}

static int bratu(void) {
  mrt_run run;
  int bad = 0, i;
  double worst = 0.0;
  tu_seen z;
  int st = run_sweep(&tp_bratu, 0.5, 3.4, 29, 1e-6, &run, &z);
  bad += tu_seen_check(&z, 2);
  bad += tu_req(st == MRT_OK, "status %s", mrt_status_name(st));
  bad += tu_req(run.n_steps == 30, "%d steps kept, want 30", run.n_steps);
  for (i = 0; i < run.n_steps; i++) {
    const mrt_step *s = &run.steps[i];
    double e = fabs(s->sol.out[0] / bratu_dy0(s->value) - 1.0);
    if (e > worst)
      worst = e;
    bad += tu_req(s->sol.stats.det_sign == 1, "step %d (lambda %g): det %d", i,
                  s->value, s->sol.stats.det_sign);
  }
  bad += tu_abs("worst rel error of y'(0)", worst, 0.0, 1e-4);
  mrt_run_free(&run);
  return bad;
}

/* y(x) there: -2 ln(cosh((x - 1/2) th/2) / cosh(th/4)) */
static double bratu_y(double lam, double x) {
  const double th = bratu_theta(lam);
  return -2.0 * log(cosh((x - 0.5) * th / 2.0) / cosh(th / 4.0));
}

/* premesh with every predicted defect d must leave the 11-node mesh of
 * sol as it is (return 0); pred [10] is left filled with d. */
static int stays(mrt_solver *S, const double *par, mrt_solution *sol,
                 double *pred, double d, int min_drop, const char *what) {
  int p, st;
  for (p = 0; p < 10; p++)
    pred[p] = d;
  st = mrt_solver_premesh(S, par, sol, pred, min_drop);
  return tu_req(st == 0 && sol->n_total == 11,
                "%s: premesh returned %d, %d nodes", what, st, sol->n_total);
}

static int premesh(void) {
  const int nodes[1] = {11};
  double par[1] = {1.0}, pred[16];
  mrt_options opt;
  mrt_report rep;
  mrt_solution sol, old;
  mrt_solver *S;
  int bad = 0, st, p, q;
  mrt_options_default(&opt, &tp_bratu);
  opt.quiet = 1;
  opt.rtol = 1e-8;
  opt.atol = 1e-11;
  opt.fixed_mesh = 1; /* keep the 10 intervals */
  memset(&sol, 0, sizeof sol);
  memset(&old, 0, sizeof old);
  if (mrt_solution_guess(&sol, &tp_bratu, par, nodes, &rep) != MRT_OK)
    return 1;
  S = mrt_solver_new(&tp_bratu, &opt, &rep);
  if (!S)
    return 1;
  st = mrt_solve(S, par, &sol, &rep);
  bad += tu_req(st == MRT_OK && sol.n_total == 11, "solve: %s, %d nodes",
                mrt_status_name(st), sol.n_total);
  for (p = 0; p < 10; p++)
    pred[p] = p == 3 ? 2e-8 : 0.5e-8;
  st = mrt_solver_premesh(S, par, &sol, pred, 0); /* a fixed mesh stays */
  bad += tu_req(st == 0 && sol.n_total == 11,
                "fixed mesh: premesh returned %d, %d nodes", st, sol.n_total);
  mrt_solver_free(S);
  opt.fixed_mesh = 0;
  S = mrt_solver_new(&tp_bratu, &opt, &rep);
  if (!S || mrt_solution_copy(&old, &sol))
    return 1;
  bad += stays(S, par, &sol, pred, 0.5e-8, 0, "all below rtol");
  /* coarsening (min_drop > 0): the equidistributing mesh for defects of
   * 0.1 rtol, each interval worth (d / 0.1 rtol)^(1/3.5) new ones
   * (lobatto3), at least 1/4, the phase's two end intervals and defects
   * below 1e-6 rtol worth 1.  At 0.5 rtol it would refine (16 nodes):
   * nothing happens, whatever min_drop */
  bad += stays(S, par, &sol, pred, 0.5e-8, 1, "0.5 rtol, min_drop 1");
  /* below the floor (1e-7 rtol < 1e-6 rtol): every interval worth 1, the
   * mesh stays (a trivial branch keeps its resolution) */
  bad += stays(S, par, &sol, pred, 1e-15, 1, "below the floor");
  /* 1e-4 rtol everywhere: the inner eight intervals worth 1/4 each, the
   * ends 1: weight 4, so 4 intervals: nodes where the cumulative weight
   * is 1, 2, 3, i.e. the old nodes 0.1, 0.5, 0.9 (six fewer nodes).
   * Asked to drop seven, the mesh stays */
  bad += stays(S, par, &sol, pred, 1e-12, 7, "six fewer, min_drop 7");
  {
    static const int kept[5] = {0, 1, 5, 9, 10}; /* old node indices */
    mrt_solution co;
    memset(&co, 0, sizeof co);
    if (mrt_solution_copy(&co, &sol))
      return 1;
    st = mrt_solver_premesh(S, par, &co, pred, 6);
    bad += tu_req(st == 1 && co.n_total == 5,
                  "six fewer, min_drop 6: returned %d, %d nodes, want 1, 5",
                  st, co.n_total);
    for (p = 0; p < co.n_total && co.n_total == 5; p++) {
      const int o = kept[p];
      bad += tu_abs("coarse mesh: tau", co.tau[p], sol.tau[o], 1e-15);
      bad += tu_abs("coarse mesh: y at a kept node", co.y[2 * p],
                    sol.y[2 * o], 1e-15);
      bad += tu_abs("coarse mesh: y' at a kept node", co.y[2 * p + 1],
                    sol.y[2 * o + 1], 1e-15);
    }
    mrt_solution_free(&co);
  }
  for (p = 0; p < 10; p++)
    pred[p] = 0.5e-8;
  pred[3] = 2e-8;
  st = mrt_solver_premesh(S, par, &sol, pred, 0);
  printf("premesh: returned %d, %d -> %d nodes\n", st, old.n_total,
         sol.n_total);
  bad += tu_req(st == 1 && sol.n_total == 12, "returned %d, %d nodes, want 1, 12",
                st, sol.n_total);
  if (sol.n_total == 12) {
    for (p = 0, q = 0; p < 12; p++) {
      if (p == 4) {
        const double tm = 0.5 * (old.tau[3] + old.tau[4]);
        const double lin = 0.5 * (old.y[2 * 3] + old.y[2 * 4]);
        bad += tu_abs("inserted tau", sol.tau[p], tm, 1e-15);
        bad += tu_abs("y at the midpoint vs closed form", sol.y[2 * p],
                      bratu_y(1.0, tm), 2e-6);
        printf("  linear interpolation there misses by %.3g\n",
               fabs(lin - bratu_y(1.0, tm)));
        continue;
      }
      bad += tu_abs("kept tau", sol.tau[p], old.tau[q], 0.0);
      bad += tu_abs("kept y", sol.y[2 * p], old.y[2 * q], 0.0);
      bad += tu_abs("kept y'", sol.y[2 * p + 1], old.y[2 * q + 1], 0.0);
      q++;
    }
    bad += tu_abs("t at the end", sol.t[11], 1.0, 1e-15);
  }
  mrt_solution_free(&sol);
  mrt_solution_free(&old);
  mrt_solver_free(S);
  return bad;
}

/* A sweep from a mesh far finer than its tolerance needs: Bratu on 161
 * uniform nodes, lambda 0.5 -> 3.4 in 29 steps at rtol 1e-6.  The
 * solver never merges on its own there (it only merges in a pass that
 * refines, and none is needed), so the mesh would stay at 161 nodes; the
 * sweep's coarsening must bring it to at most half, from the third point
 * on (measured: 47 there, then 42, refined to 60 near the fold), with every step's
 * residual within rtol and y'(0) on the closed form within 2e-6 relative
 * (measured 1.6e-7). */
static int coarsen(void) {
  mrt_problem P = tp_bratu;
  mrt_phase_info ph = tp_bratu.phases[0];
  mrt_run run;
  tu_seen z;
  int bad = 0, i, st, least;
  double worst = 0.0;
  ph.nodes = 161;
  P.phases = &ph;
  st = run_sweep(&P, 0.5, 3.4, 29, 1e-6, &run, &z);
  bad += tu_seen_check(&z, 2);
  bad += tu_req(st == MRT_OK && run.n_steps == 30, "status %s, %d steps",
                mrt_status_name(st), run.n_steps);
  least = run.n_steps ? run.steps[0].sol.n_total : 0;
  for (i = 0; i < run.n_steps; i++) {
    const mrt_step *s = &run.steps[i];
    double e = fabs(s->sol.out[0] / bratu_dy0(s->value) - 1.0);
    if (s->sol.n_total < least)
      least = s->sol.n_total;
    if (e > worst)
      worst = e;
    bad += tu_req(s->sol.stats.max_residual <= 1e-6,
                  "step %d: residual %.3g above rtol", i,
                  s->sol.stats.max_residual);
  }

  printf("coarsen: %d nodes at the first step, least %d, %d at the last; "
         "worst rel error of y'(0) %.3g\n",
         run.n_steps ? run.steps[0].sol.n_total : 0, least,
         run.n_steps ? run.steps[run.n_steps - 1].sol.n_total : 0, worst);
  bad += tu_req(run.n_steps > 0 && least <= 80,
                "the mesh was not coarsened: at least %d nodes", least);
  /* already at the third point: the first point's defects are kept, so
   * the second and first give the prediction for the third */
  bad += tu_req(run.n_steps > 2 && run.steps[2].sol.n_total <= 80,
                "not coarsened by the third point (%d nodes)",
                run.n_steps > 2 ? run.steps[2].sol.n_total : 0);
  bad += tu_abs("worst rel error of y'(0), coarsened", worst, 0.0, 2e-6);
  mrt_run_free(&run);
  return bad;
}

int main(int argc, char **argv) {
  int bad = 0, steps;
  if (argc == 2 && strcmp(argv[1], "buckle") == 0) {
    for (steps = 10; steps <= 31; steps++)
      bad += buckle(steps);
  } else if (argc == 2 && strcmp(argv[1], "bratu") == 0) {
    bad += bratu();
  } else if (argc == 2 && strcmp(argv[1], "premesh") == 0) {
    bad += premesh();
  } else if (argc == 2 && strcmp(argv[1], "coarsen") == 0) {
    bad += coarsen();
  } else {
    fprintf(stderr, "usage: %s buckle|bratu|premesh|coarsen\n", argv[0]);
    return 2;
  }
  printf("%s\n", bad ? "FAIL" : "PASS");
  return bad ? 1 : 0;
}
