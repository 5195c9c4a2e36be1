/*
 * test_fold.c -- runtime.fold.<mode>: folds and branch points in sweeps,
 * all against the closed-form Bratu solution (th = sqrt(2 lambda)
 * cosh(th/4), y'(0) = th tanh(th/4), fold at lambda_c = 3.513830719,
 * th_c = 4.798714561) or the buckling load pi^2.
 *
 *   up      lambda 3 -> 4 on the lower branch: must stop with MRT_EFOLD or
 *           MRT_ESTEP, never keep a step beyond lambda_c or off the lower
 *           branch, and name a value within one step of lambda_c.
 *   down    lambda 3.5 -> 0.5 along the lower branch: y'(0) and max y
 *           match the closed form at every step (rtol 1e-6: 1e-4 rel).
 *   upper   lambda 2 -> 4 from the upper branch: near the fold Newton may
 *           land on the lower branch; a kept step must stay on the upper
 *           branch (a silent jump flips det J and must be flagged).
 *   s       tp_bratu_s, y'(0) = s swept 1 -> 8 with lambda an unknown:
 *           passes the lambda fold without failing (the augmented
 *           Jacobian is regular there and keeps its det sign); lambda(s)
 *           must match the closed form at every step on both branches.
 *   buckle  u'' + p sin u = 0 along u = 0, p 5 -> 15: every step
 *           converges, but det J changes sign at p = pi^2 (a branch
 *           point); the sweep must stop with MRT_EFOLD near pi^2.
 *   jump    tp_cubic, c^3 - c = lambda swept -1 -> 1 in steps of 0.1 with
 *           jump_factor 10: the lower branch
 *           ends at 2/(3 sqrt 3); the upper branch beyond has the same
 *           det sign, so only the jump detector can stop a silent jump.
 *           The sweep must stop (MRT_EFOLD or MRT_ESTEP) with every kept
 *           step on the lower branch (c < -1/sqrt 3, c^3 - c = lambda).
 *   reuse   lambda 0.5 -> 3.4 on the lower branch in 29 steps (rtol 1e-6):
 *           the sweep hands each step's factors (the tangent's, at the last
 *           solution) to the next step's Newton.  y'(0) must match the
 *           closed form at every step (1e-4 rel), det J must be known and
 *           of one sign on the whole regular branch (it now comes from the
 *           tangent's factorization), and the factors must really be
 *           reused: most steps' solves evaluate no Jacobian at all
 *           (stats.jac_evals == 0) and take at most 4 Newton steps.
 *   jump_default  the same with the default jump_factor 20: the jump
 *           is 1.95 / 0.0924 = 21.1 times the previous step's change, so
 *           by the documented rule it must be flagged too (marginally).
 */
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

static const double LAMC = 3.513830719, THC = 4.798714561;

static double lam_of(double th) {
  double c = cosh(th / 4);
  return th * th / (2 * c * c);
}

/* theta on the lower (upper = 0) or upper branch for this lambda, by
 * bisection on the monotone pieces of lam_of */
static double theta_of(double lam, int upper) {
  double a = upper ? THC : 0, b = upper ? 60 : THC;
  for (int i = 0; i < 200; i++) {
    double c = 0.5 * (a + b), d = lam_of(c) - lam;
    if ((d < 0) == !upper) a = c; else b = c;
  }
  return 0.5 * (a + b);
}

static double slope_of(double th) { return th * tanh(th / 4); }

/* theta with slope_of(theta) = s (monotone) */
static double theta_of_slope(double s) {
  double a = 0, b = 60;
  for (int i = 0; i < 200; i++) {
    double c = 0.5 * (a + b);
    if (slope_of(c) < s) a = c; else b = c;
  }
  return 0.5 * (a + b);
}

/* Does the message contain a number within tol of want? */
static int names_value(const char *msg, double want, double tol) {
  for (const char *p = msg; *p; p++) {
    if (!isdigit((unsigned char)*p) || (p > msg && (isdigit((unsigned char)p[-1]) || p[-1] == '.')))
      continue;
    char *end;
    double v = strtod(p, &end);
    if (end != p && fabs(v - want) <= tol) return 1;
  }
  return 0;
}

static int run_sweep_jf(const mrt_problem *P, double from, double to,
                        int steps, double rtol, double jump_factor,
                        mrt_run *run) {
  double par[8];
  mrt_options opt;
  tu_defaults(P, par);
  mrt_options_default(&opt, P);
  opt.quiet = 1;
  opt.rtol = rtol;
  opt.atol = rtol * 1e-3;
  if (jump_factor > 0) opt.jump_factor = jump_factor;
  mrt_sweep sw = {0, from, to, steps};
  memset(run, 0, sizeof *run);
  double t0 = tu_now();
  int st = mrt_run_sweep(P, &opt, par, &sw, run, NULL, NULL);
  printf("%s: sweep %s %g -> %g (%d steps, rtol %g): %s, %d of %d kept, "
         "%.2f s\n  message: %s\n",
         P->name, P->params[0].name, from, to, steps, rtol,
         mrt_status_name(st), run->n_steps, run->planned, tu_now() - t0,
         run->rep.message);
  return st;
}

static int run_sweep(const mrt_problem *P, double from, double to, int steps,
                     double rtol, mrt_run *run) {
  return run_sweep_jf(P, from, to, steps, rtol, 0.0, run);
}

static void print_step(const mrt_step *s, const char *extra) {
  printf("  %-8.5g nodes %4d newton %3d det %+d halvings %d  out0 %.10g %s\n",
         s->value, s->sol.stats.nodes, s->sol.stats.newton_iters,
         s->sol.stats.det_sign, s->halvings, s->sol.out[0], extra);
}

static int fold_up(void) {
  mrt_run run;
  int bad = 0;
  int st = run_sweep(&tp_bratu, 3.0, 4.0, 10, 1e-6, &run);
  bad += tu_req(st == MRT_EFOLD || st == MRT_ESTEP,
                "status %s, want MRT_EFOLD or MRT_ESTEP", mrt_status_name(st));
  bad += tu_req(run.n_steps >= 6, "only %d steps kept (3.0 .. 3.5 exist)",
                run.n_steps);
  for (int i = 0; i < run.n_steps; i++) {
    mrt_step *s = &run.steps[i];
    double want = slope_of(theta_of(s->value, 0));
    int b = tu_req(s->value < LAMC, "kept step at lambda %.9g beyond the fold",
                   s->value);
    if (!b && fabs(s->sol.out[0] - want) > 1e-4 * want) {
      printf("FAIL: step at lambda %.9g has y'(0) %.9g, lower branch %.9g\n",
             s->value, s->sol.out[0], want);
      b = 1;
    }
    print_step(s, b ? "FAIL" : "");
    bad += b;
  }
  bad += tu_req(fabs(run.failed_value - LAMC) <= 0.1,
                "failed_value %g not within one step (0.1) of lambda_c",
                run.failed_value);
  bad += tu_req(names_value(run.rep.message, LAMC, 0.1),
                "message names no value within 0.1 of lambda_c");
  mrt_run_free(&run);
  return bad;
}

static int fold_down(void) {
  mrt_run run;
  int bad = 0;
  int st = run_sweep(&tp_bratu, 3.5, 0.5, 30, 1e-6, &run);
  bad += tu_req(st == MRT_OK, "status %s", mrt_status_name(st));
  bad += tu_req(run.n_steps == 31, "%d steps kept, want 31", run.n_steps);
  double worst = 0, worstmax = 0;
  for (int i = 0; i < run.n_steps; i++) {
    mrt_step *s = &run.steps[i];
    double th = theta_of(s->value, 0);
    double e = fabs(s->sol.out[0] / slope_of(th) - 1);
    double em = fabs(s->sol.out[1] / (2 * log(cosh(th / 4))) - 1);
    worst = fmax(worst, e), worstmax = fmax(worstmax, em);
    if (i % 5 == 0 || i == run.n_steps - 1) print_step(s, "");
    bad += tu_abs("step value", s->value, 3.5 - 0.1 * i, 1e-12) ? 1 : 0;
  }
  bad += tu_abs("worst rel error of y'(0) over the sweep", worst, 0, 1e-4);
  bad += tu_abs("worst rel error of max y over the sweep", worstmax, 0, 1e-4);
  mrt_run_free(&run);
  return bad;
}

static int fold_reuse(void) {
  mrt_run run;
  int bad = 0, nojac = 0, few = 0;
  int st = run_sweep(&tp_bratu, 0.5, 3.4, 29, 1e-6, &run);
  bad += tu_req(st == MRT_OK, "status %s", mrt_status_name(st));
  bad += tu_req(run.n_steps == 30, "%d steps kept, want 30", run.n_steps);
  double worst = 0;
  for (int i = 0; i < run.n_steps; i++) {
    mrt_step *s = &run.steps[i];
    double th = theta_of(s->value, 0);
    worst = fmax(worst, fabs(s->sol.out[0] / slope_of(th) - 1));
    if (i % 5 == 0 || i == run.n_steps - 1) print_step(s, "");
    bad += tu_req(s->sol.stats.det_sign != 0 &&
                      s->sol.stats.det_sign == run.steps[0].sol.stats.det_sign,
                  "step %d (lambda %g): det sign %+d, step 0 %+d", i, s->value,
                  s->sol.stats.det_sign, run.steps[0].sol.stats.det_sign);
    if (i > 0 && s->sol.stats.jac_evals == 0)
      nojac++;
    if (i > 0 && s->sol.stats.newton_iters <= 4)
      few++;
  }
  printf("  %d of %d steps without a Jacobian, %d with at most 4 Newton "
         "steps\n", nojac, run.n_steps - 1, few);
  bad += tu_abs("worst rel error of y'(0) over the sweep", worst, 0, 1e-4);
  bad += tu_req(2 * nojac > run.n_steps - 1,
                "only %d of %d steps reused the factors", nojac,
                run.n_steps - 1);
  bad += tu_req(2 * few > run.n_steps - 1,
                "only %d of %d steps took at most 4 Newton steps", few,
                run.n_steps - 1);
  mrt_run_free(&run);
  return bad;
}

static int fold_upper(void) {
  mrt_run run;
  int bad = 0;
  int st = run_sweep(&tp_bratu_up, 2.0, 4.0, 20, 1e-6, &run);
  bad += tu_req(st == MRT_EFOLD || st == MRT_ESTEP,
                "status %s, want MRT_EFOLD or MRT_ESTEP", mrt_status_name(st));
  bad += tu_req(run.n_steps >= 1, "the upper branch start did not converge");
  for (int i = 0; i < run.n_steps; i++) {
    mrt_step *s = &run.steps[i];
    double want = slope_of(theta_of(s->value, 1));
    int b = tu_req(s->value < LAMC, "kept step at lambda %.9g beyond the fold",
                   s->value);
    /* within the tolerance of the upper branch, and clearly not on the
     * lower one (the branches differ by > 1e-3 relative except within
     * ~1e-6 of lambda_c) */
    if (!b && fabs(s->sol.out[0] - want) > 1e-3 * want) {
      printf("FAIL: kept step at lambda %.9g has y'(0) %.9g, upper branch "
             "%.9g, lower %.9g: a silent branch jump\n",
             s->value, s->sol.out[0], want, slope_of(theta_of(s->value, 0)));
      b = 1;
    }
    if (!b && i > 0 && s->sol.stats.det_sign != run.steps[0].sol.stats.det_sign)
      b = tu_req(0, "det sign changed along a kept upper-branch run");
    print_step(s, b ? "FAIL" : "");
    bad += b;
  }
  bad += tu_req(fabs(run.failed_value - LAMC) <= 0.1,
                "failed_value %g not within one step (0.1) of lambda_c",
                run.failed_value);
  mrt_run_free(&run);
  return bad;
}

static int fold_s(void) {
  mrt_run run;
  int bad = 0, beyond = 0;
  int st = run_sweep(&tp_bratu_s, 1.0, 8.0, 28, 1e-6, &run);
  bad += tu_req(st == MRT_OK, "status %s, want MRT_OK", mrt_status_name(st));
  bad += tu_req(run.n_steps == 29, "%d steps kept, want 29", run.n_steps);
  double worst = 0, lmax = 0;
  for (int i = 0; i < run.n_steps; i++) {
    mrt_step *s = &run.steps[i];
    double th = theta_of_slope(s->value), lam = lam_of(th);
    double e = fabs(s->sol.out[2] / lam - 1);
    worst = fmax(worst, e);
    lmax = fmax(lmax, s->sol.out[2]);
    beyond += th > THC;
    char extra[96];
    snprintf(extra, sizeof extra, "lambda %.8f (exact %.8f, %s branch)",
             s->sol.out[2], lam, th > THC ? "upper" : "lower");
    if (i % 4 == 0 || i == run.n_steps - 1) print_step(s, extra);
    if (i > 0 && s->sol.stats.det_sign != run.steps[0].sol.stats.det_sign)
      bad += tu_req(0, "det sign of the augmented Jacobian changed at s = %g",
                    s->value);
  }
  bad += tu_abs("worst rel error of lambda(s) over the sweep", worst, 0, 1e-5);
  bad += tu_req(beyond >= 10, "only %d steps beyond the lambda fold", beyond);
  /* s = 4.0 lands within 1e-4 of the fold's s_c, so the largest lambda
   * seen is lambda_c up to the 1e-5 discretisation tolerance */
  bad += tu_req(lmax < LAMC * (1 + 1e-5) && lmax > LAMC - 0.02,
                "max lambda along the sweep %.8f not at lambda_c %.8f", lmax,
                LAMC);
  mrt_run_free(&run);
  return bad;
}

static int fold_buckle(void) {
  mrt_run run;
  int bad = 0;
  const double pc = TU_PI * TU_PI;
  int st = run_sweep(&tp_buckle, 5.0, 15.0, 10, 1e-3, &run);
  bad += tu_req(st == MRT_EFOLD, "status %s, want MRT_EFOLD",
                mrt_status_name(st));
  bad += tu_req(run.n_steps >= 5, "%d steps kept, want >= 5 (p = 5..9)",
                run.n_steps);
  for (int i = 0; i < run.n_steps; i++) {
    mrt_step *s = &run.steps[i];
    int b = tu_req(s->value < pc * (1 + 1e-3),
                   "kept step at p = %.9g beyond the branch point", s->value);
    b += tu_req(fabs(s->sol.out[0]) < 1e-12, "left the trivial branch");
    print_step(s, b ? "FAIL" : "");
    bad += b;
  }
  bad += tu_req(fabs(run.failed_value - pc) <= 1.0,
                "failed_value %g not within one step of pi^2", run.failed_value);
  bad += tu_req(names_value(run.rep.message, pc, 1.0),
                "message names no value within 1 of pi^2");
  mrt_run_free(&run);
  return bad;
}

static int fold_jump_jf(double jf) {
  mrt_run run;
  int bad = 0;
  const double lf = 2 / (3 * sqrt(3.0)), cf = -1 / sqrt(3.0);
  /* steps of 0.1: the last lower-branch step 0.2 -> 0.3 changes c by
   * 0.092, a jump 0.3 -> 0.4 onto the upper branch by 1.95, 21 times as
   * much; jump_factor 10 (default 20) leaves no doubt, while along the
   * lower branch consecutive ratios stay below 2.  (Newton from the
   * lower branch at 0.3 does converge on the upper branch at 0.4.) */
  int st = run_sweep_jf(&tp_cubic, -1.0, 1.0, 20, 1e-6, jf, &run);
  bad += tu_req(st == MRT_EFOLD || st == MRT_ESTEP,
                "status %s, want MRT_EFOLD or MRT_ESTEP", mrt_status_name(st));
  bad += tu_req(run.n_steps >= 14, "%d steps kept, want >= 14 (-1 .. 0.3)",
                run.n_steps);
  for (int i = 0; i < run.n_steps; i++) {
    mrt_step *s = &run.steps[i];
    double c = s->sol.out[0];
    int b = tu_req(s->value < lf && c < cf,
                   "kept step lambda %.6g, c %.6g: not on the lower branch "
                   "(a silent jump past the fold at %.6f)", s->value, c, lf);
    if (!b) b = tu_abs("  c^3 - c - lambda", c * c * c - c - s->value, 0, 1e-8);
    print_step(s, b ? "FAIL" : "");
    bad += b;
  }
  bad += tu_req(fabs(run.failed_value - lf) <= 0.1,
                "failed_value %g not within one step of the fold %g",
                run.failed_value, lf);
  mrt_run_free(&run);
  return bad;
}

static int fold_jump(void) { return fold_jump_jf(10.0); }
/* the same with the runtime's default jump_factor */
static int fold_jump_default(void) { return fold_jump_jf(0.0); }

int main(int argc, char **argv) {
  static const struct {
    const char *name;
    int (*fn)(void);
  } modes[] = {{"up", fold_up},       {"down", fold_down},
               {"upper", fold_upper}, {"s", fold_s},
               {"buckle", fold_buckle}, {"jump", fold_jump},
               {"jump_default", fold_jump_default}, {"reuse", fold_reuse}};
  for (size_t i = 0; argc == 2 && i < sizeof modes / sizeof modes[0]; i++)
    if (strcmp(argv[1], modes[i].name) == 0) {
      int bad = modes[i].fn();
      printf("%s\n", bad ? "FAIL" : "PASS");
      return bad ? 1 : 0;
    }
  fprintf(stderr,
          "usage: %s up|down|upper|s|buckle|jump|jump_default|reuse\n",
          argv[0]);
  return 2;
}
