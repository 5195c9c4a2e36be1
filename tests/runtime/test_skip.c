/*
 * test_skip.c -- runtime.skip: a sweep gives every other point of a smooth
 * stretch no tangent of its own (sweep.c, "points without a tangent";
 * docs/runtime.md, Sweeps), and still stops at a branch point exactly as
 * when every point had one.
 *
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
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

static int run_sweep(const mrt_problem *P, double from, double to, int steps,
                     double rtol, mrt_run *run) {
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
  st = mrt_run_sweep(P, &opt, par, &sw, run, NULL, NULL);
  printf("%s: sweep %g -> %g in %d steps: %s, %d of %d kept\n  %s\n", P->name,
         from, to, steps, mrt_status_name(st), run->n_steps, run->planned,
         run->rep.message);
  return st;
}

static int buckle(int steps) {
  const double pc = TU_PI * TU_PI, h = 10.0 / steps;
  const int below = (int)floor((pc - 5.0) / h) + 1; /* planned values < pi^2 */
  mrt_run run;
  int bad = 0, i;
  int st = run_sweep(&tp_buckle, 5.0, 15.0, steps, 1e-3, &run);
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

static int bratu(void) {
  mrt_run run;
  int bad = 0, i;
  double worst = 0.0;
  int st = run_sweep(&tp_bratu, 0.5, 3.4, 29, 1e-6, &run);
  bad += tu_req(st == MRT_OK, "status %s", mrt_status_name(st));
  bad += tu_req(run.n_steps == 30, "%d steps kept, want 30", run.n_steps);
  for (i = 0; i < run.n_steps; i++) {
    const mrt_step *s = &run.steps[i];
    /* the lower branch's theta by bisection on th = sqrt(2 lam) cosh(th/4) */
    double a = 0.0, b = 4.798714561, lam = s->value, th, want, e;
    int k;
    for (k = 0; k < 200; k++) {
      double c = 0.5 * (a + b);
      if (c - sqrt(2.0 * lam) * cosh(c / 4.0) < 0.0)
        a = c;
      else
        b = c;
    }
    th = 0.5 * (a + b);
    want = th * tanh(th / 4.0);
    e = fabs(s->sol.out[0] / want - 1.0);
    if (e > worst)
      worst = e;
    bad += tu_req(s->sol.stats.det_sign == 1, "step %d (lambda %g): det %d", i,
                  s->value, s->sol.stats.det_sign);
  }
  bad += tu_abs("worst rel error of y'(0)", worst, 0.0, 1e-4);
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
  } else {
    fprintf(stderr, "usage: %s buckle|bratu\n", argv[0]);
    return 2;
  }
  printf("%s\n", bad ? "FAIL" : "PASS");
  return bad ? 1 : 0;
}
