/*
 * test_cont.c -- runtime.cont.<mode>: pseudo-arclength continuation
 * (mrt_run_continue) against closed forms.
 *
 *   bratu   y'' + lambda e^y = 0, y(0) = y(1) = 0, lambda 1 -> 4 (rtol
 *           1e-9): exactly one fold, located at lambda* = 3.513830719125
 *           to 1e-9 relative; the branch turns there and ends exactly at
 *           lambda = 1 (the bound it crossed) on the upper branch, where
 *           max y = -2 ln(1/cosh(th/4)) with th = sqrt(2 lambda)
 *           cosh(th/4) (upper root) to 1e-6; every point satisfies the
 *           closed form of its branch (y'(0) = th tanh(th/4)) to 1e-5.
 *   cubic   c^3 - c = lambda (tp_cubic), lambda -1 -> 1: two folds, at
 *           lambda = +2/(3 sqrt 3) (c = -1/sqrt 3) first, then at
 *           -2/(3 sqrt 3) (c = +1/sqrt 3), both to 1e-9, in that order;
 *           ends at lambda = 1 on the top branch (c = 1.324717957).
 *           Branch labels 0, 1, 2 along the way.
 *   buckle  u'' + p sin u = 0, u(0) = u(1) = 0 (tp_buckle), p 5 -> 15
 *           along u = 0 (80 nodes): a branch point at p = pi^2 (1e-6),
 *           reported as a branch point, not a fold; u'(0) = 0 throughout.
 *   switch  the same with switch_branch: the points after the branch
 *           point lie on the buckled branch p = 4 K(k)^2,
 *           |u'(0)| = 2 k sqrt(p) (the elastica; K the complete
 *           elliptic integral), to 1e-5, up to p = 15.
 *   final   the progress callback's contract (memrt.h): when it is called
 *           with done steps, steps[0..done) are final.  tp_cubic with a
 *           second output equal to lambda, whose extremum along the branch
 *           is at each fold: the extremum is located first and then
 *           replaced by the fold (cont.c), which once happened after the
 *           extremum's row had been reported (an HDF5 batch there kept
 *           the extremum's row and lost the fold's).  Every row reported
 *           must keep its value, event and arclength to the end, every
 *           kept row must be reported, and both folds must be there.
 *   refine  Bratu as in `bratu`: with the mesh refined ahead (cont.c), at
 *           most 12 plain points need a second mesh pass (10 and 5
 *           measured; 32 and 18 without), the closed form to 1e-5.
 *   proportional  tp_cubic with outputs whose extrema lie on either side
 *           of each fold, and proportional copies of them: the copies'
 *           extrema are not located again (cont.c), and the rows must be
 *           exactly those of the run without the copies.
 *   coarsen Bratu as above at rtol 1e-6 from 161 uniform nodes, far more
 *           than it needs: the mesh must be coarsened along the branch
 *           (cont.c, mrt_solver_coarsen) to at most 80 nodes, the fold found
 *           to 1e-6 and every point on its closed form to 5e-6.
 */
#include <gsl/gsl_sf_ellint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mrt_internal.h"
#include "testutil.h"

static double lam_of(double th) {
  double c = cosh(th / 4);
  return th * th / (2 * c * c);
}
static const double THC = 4.798714561;

static double theta_of(double lam, int upper) {
  double a = upper ? THC : 0, b = upper ? 60 : THC;
  for (int i = 0; i < 200; i++) {
    double c = 0.5 * (a + b), d = lam_of(c) - lam;
    if ((d < 0) == !upper)
      a = c;
    else
      b = c;
  }
  return 0.5 * (a + b);
}

static int count_events(const mrt_run *r, int kind) {
  int c = 0;
  for (int i = 0; i < r->n_steps; i++)
    c += r->steps[i].event == kind;
  return c;
}

static int first_event(const mrt_run *r, int kind, int from) {
  for (int i = from; i < r->n_steps; i++)
    if (r->steps[i].event == kind)
      return i;
  return -1;
}

static void print_run(const mrt_run *r) {
  for (int i = 0; i < r->n_steps; i++)
    printf("  %3d %-8s branch %d  s %.6f  p %.12g  out0 %.9g  nodes %d\n", i,
           mrt_event_name(r->steps[i].event), r->steps[i].branch,
           r->steps[i].arclength, r->steps[i].value,
           r->steps[i].sol.n_output ? r->steps[i].sol.out[0] : NAN,
           r->steps[i].sol.n_total);
}

static int run(const mrt_problem *P, double rtol, double from, double to,
               double step, int sw, mrt_run *r) {
  mrt_options opt;
  mrt_continuation c = {0, from, to, step, 0.0, 0};
  mrt_options_default(&opt, P);
  opt.rtol = rtol;
  opt.atol = rtol * 1e-3;
  opt.quiet = 0;
  /* MEMRT_TEST_SCHEME=mirk6: the same expectations with the 6th-order
   * scheme (tests/runtime/CMakeLists.txt runs both) */
  const char *sch = getenv("MEMRT_TEST_SCHEME");
  if (sch && !strcmp(sch, "mirk6"))
    opt.scheme = MRT_SCHEME_MIRK6;
  int st = mrt_run_continue(P, &opt, NULL, &c, sw, r, NULL, NULL);
  printf("%s: status %d (%s) %s, %d points, %.3f s\n", P->name, st,
         mrt_status_name(st), r->rep.message, r->n_steps, r->seconds);
  print_run(r);
  return st;
}

/* A Bratu run through its fold: ok, exactly one fold (its row *f), at
 * lambda* = 3.513830719125 within rel (relative).  The failed checks. */
static int bratu_fold(const mrt_run *r, int st, double rel, int *f) {
  int bad = tu_req(st == MRT_OK, "status %d", st);
  bad += tu_req(count_events(r, MRT_EV_FOLD) == 1, "one fold");
  *f = first_event(r, MRT_EV_FOLD, 0);
  if (*f >= 0)
    bad += tu_rel("fold lambda*", r->steps[*f].value, 3.513830719125, rel);
  return bad;
}

static int test_bratu(void) {
  mrt_run r;
  int bad = 0, i, f;
  int st = run(&tp_bratu, 1e-9, 1.0, 4.0, 0.25, 0, &r);
  bad += bratu_fold(&r, st, 1e-9, &f);
  bad += tu_req(r.n_steps > 0 && r.steps[r.n_steps - 1].event == MRT_EV_END,
                "ends with an end point");
  if (r.n_steps > 0) {
    const mrt_step *e = &r.steps[r.n_steps - 1];
    double th = theta_of(1.0, 1);
    bad += tu_req(e->value == 1.0, "ends exactly at lambda = 1 (%.17g)",
                  e->value);
    bad += tu_rel("upper max y at lambda=1", e->sol.out[1],
                  -2 * log(1 / cosh(th / 4)), 1e-6);
    bad += tu_req(e->branch == 1, "end point on branch 1");
    /* the mesh adapts mid-branch (the upper branch's layer sharpens) */
    bad += tu_req(e->sol.n_total > 2 * r.steps[0].sol.n_total,
                  "the mesh grew along the branch (%d -> %d nodes)",
                  r.steps[0].sol.n_total, e->sol.n_total);
  }
  for (i = 0; i < r.n_steps; i++) {
    const mrt_step *s = &r.steps[i];
    int upper = f >= 0 && i > f;
    double th = theta_of(s->value, upper);
    if (i == f)
      continue;
    if (tu_rel("y'(0) on its branch", s->sol.out[0], th * tanh(th / 4),
               1e-5)) {
      printf("    at point %d\n", i);
      bad++;
    }
  }
  mrt_run_free(&r);
  return bad;
}

/* tp_cubic with a second output: lambda itself, or lambda -+ 1e-7 c,
 * whose extremum is 1e-7 |dc/ds| / |d2 lambda/ds2| before or after the
 * fold along the branch: the same point for cont.c (its rows merge), so
 * one of the two variants locates the extremum first at each fold */
static void output_lam(const double *agg, const double *par,
                       const double *unk, double *out) {
  tp_cubic.output(agg, par, unk, out);
  out[1] = par[0];
}
static void output_lam_p(const double *agg, const double *par,
                         const double *unk, double *out) {
  tp_cubic.output(agg, par, unk, out);
  out[1] = par[0] + 1e-7 * out[0];
}
static void output_lam_m(const double *agg, const double *par,
                         const double *unk, double *out) {
  tp_cubic.output(agg, par, unk, out);
  out[1] = par[0] - 1e-7 * out[0];
}

static int test_final_one(void (*output)(const double *, const double *,
                                         const double *, double *)) {
  mrt_problem P = tp_cubic;
  static const mrt_output_info outs[2] = {{{"c", "", "y(1)", 10}, -1, -1},
                                          {{"lam", "", "lambda", 11}, -1, -1}};
  mrt_options opt;
  mrt_continuation c = {0, -1.0, 1.0, 0.1, 0.0, 0};
  mrt_run r;
  tu_seen z;
  int bad = 0, st;
  P.n_output = 2;
  P.outputs = outs;
  P.output = output;
  memset(&z, 0, sizeof z);
  z.run = &r;
  mrt_options_default(&opt, &P);
  opt.rtol = 1e-6;
  opt.atol = 1e-9;
  st = mrt_run_continue(&P, &opt, NULL, &c, 0, &r, tu_progress, &z);
  printf("final: status %d (%s), %d points, %d progress calls, %d "
         "extrema\n", st, mrt_status_name(st), r.n_steps, z.calls,
         count_events(&r, MRT_EV_EXTREMUM));
  print_run(&r);
  bad += tu_req(st == MRT_OK, "status %d", st);
  bad += tu_req(count_events(&r, MRT_EV_FOLD) == 2, "two folds");
  bad += tu_seen_check(&z, 0);
  mrt_run_free(&r);
  return bad;
}

static int test_final(void) {
  return test_final_one(output_lam) + test_final_one(output_lam_p) +
         test_final_one(output_lam_m);
}

/* The largest relative error of y'(0) over a Bratu run's points against
 * the closed form of each one's branch (upper after the fold row f; the
 * fold's own row is skipped). */
static double branch_error(const mrt_run *r, int f) {
  double worst = 0.0;
  int i;
  for (i = 0; i < r->n_steps; i++) {
    const mrt_step *s = &r->steps[i];
    double th, e;
    if (i == f)
      continue;
    th = theta_of(s->value, f >= 0 && i > f);
    e = fabs(s->sol.out[0] / (th * tanh(th / 4)) - 1.0);
    if (e > worst)
      worst = e;
  }
  return worst;
}

/* The mesh refined ahead (cont.c, mrt_solver_refine): Bratu continued
 * through the fold at rtol 1e-9 from the problem's 10 nodes, whose
 * upper branch sharpens, so the mesh grows along it.  The intervals of
 * an accepted point above 0.8 rtol get their midpoint for the next step,
 * so few corrector solves need a second mesh pass; counted over the
 * points that are not events (located points start from a point of the
 * step): at most 12 of them (measured 10 of 32 with lobatto3 and 5 of
 * 33 with mirk6; without refining ahead 32 and 18), and the branch's
 * closed form holds as in `bratu`. */
static int test_refine(void) {
  mrt_run r;
  int bad = 0, i, f, two = 0, plain = 0;
  double worst = 0.0;
  int st = run(&tp_bratu, 1e-9, 1.0, 4.0, 0.25, 0, &r);
  bad += tu_req(st == MRT_OK, "status %d", st);
  f = first_event(&r, MRT_EV_FOLD, 0);
  bad += tu_req(f >= 0, "no fold");
  for (i = 1; i < r.n_steps; i++)
    if (r.steps[i].event == MRT_EV_NONE) {
      plain++;
      two += r.steps[i].sol.stats.mesh_passes > 1;
    }
  worst = branch_error(&r, f);
  printf("refine: %d of %d plain points needed a second mesh pass; %d -> %d "
         "nodes; worst rel error of y'(0) %.3g\n", two, plain,
         r.steps[0].sol.n_total, r.steps[r.n_steps - 1].sol.n_total, worst);
  bad += tu_req(two <= 12, "%d points needed a second mesh pass", two);
  bad += tu_abs("worst rel error of y'(0) on its branch", worst, 0.0, 1e-5);
  mrt_run_free(&r);
  return bad;
}

/* tp_cubic with the outputs c, q1 = lambda - 1e-3 c and q2 = lambda +
 * 1e-3 c (extrema on either side of each fold, apart: two rows), and
 * with 3 q1 and q2 / 4.28 added (proportional: their extrema are q1's
 * and q2's points, which cont.c does not locate again) */
static void output_q(const double *agg, const double *par, const double *unk,
                     double *out) {
  tp_cubic.output(agg, par, unk, out);
  out[1] = par[0] - 1e-3 * out[0];
  out[2] = par[0] + 1e-3 * out[0];
}
static void output_q5(const double *agg, const double *par, const double *unk,
                      double *out) {
  output_q(agg, par, unk, out);
  out[3] = 3.0 * out[1];
  out[4] = out[2] / 4.28;
}

static int run_q(int nout, mrt_run *r) {
  static const mrt_output_info outs[5] = {{{"c", "", "y(1)", 10}, -1, -1},
                                          {{"q1", "", "", 11}, -1, -1},
                                          {{"q2", "", "", 12}, -1, -1},
                                          {{"q1x3", "", "", 13}, -1, -1},
                                          {{"q2_4", "", "", 14}, -1, -1}};
  mrt_problem P = tp_cubic;
  mrt_options opt;
  mrt_continuation c = {0, -1.0, 1.0, 0.1, 0.0, 0};
  int st;
  P.n_output = nout;
  P.outputs = outs;
  P.output = nout == 3 ? output_q : output_q5;
  mrt_options_default(&opt, &P);
  opt.rtol = 1e-6;
  opt.atol = 1e-9;
  opt.quiet = 1;
  st = mrt_run_continue(&P, &opt, NULL, &c, 0, r, NULL, NULL);
  printf("proportional: %d outputs: status %s, %d points, %d extrema, %d "
         "folds\n", nout, mrt_status_name(st), r->n_steps,
         count_events(r, MRT_EV_EXTREMUM), count_events(r, MRT_EV_FOLD));
  return st;
}

/* An output whose extremum lies at an event already located in the
 * step is not located again (cont.c): the run with proportional copies
 * of q1 and q2 must keep the rows of the run without them (every value
 * and output to 1e-8, the same events, the extremum naming q1 or its
 * copy), and both runs both extrema at each fold (a skip that took q2's
 * extremum for q1's would lose two rows). */
static int test_proportional(void) {
  mrt_run a, b;
  int bad = 0, i, j;
  /* the rule itself (mrt_cont_same_event): the located output had
   * slopes 0.3 and -0.2 at the step's ends and 4e-11 at the event
   * (rel_loc 1.33e-10); its copy times 134 has 5.36e-9 there, above the
   * absolute 1e-9 but the same relative slope: the same event; an output
   * whose own zero is a thousandth of the step away (2e-3 of its end
   * slopes there) is not; nor is anything with no relative slope
   * (rel_loc 0: a fold) above 1e-9; at or below 1e-9 always */
  {
    const double rl = 4e-11 / 0.3;
    bad += tu_req(mrt_cont_same_event(134.0 * 4e-11, 134.0 * 0.3,
                                      134.0 * -0.2, rl),
                  "a copy times 134 is not the same event");
    bad += tu_req(mrt_cont_same_event(-4e-11 / 4.28, 0.3 / 4.28,
                                      -0.2 / 4.28, rl),
                  "a copy over 4.28 is not the same event");
    bad += tu_req(!mrt_cont_same_event(6e-4, 0.3, -0.2, rl),
                  "an output with its zero elsewhere is the same event");
    bad += tu_req(!mrt_cont_same_event(5e-9, 134.0, -80.0, 0.0),
                  "rel_loc 0: a slope of 5e-9 is the same event");
    bad += tu_req(mrt_cont_same_event(-1e-9, 134.0, -80.0, 0.0),
                  "a slope of 1e-9 is not the same event");
  }
  bad += tu_req(run_q(3, &a) == MRT_OK, "three outputs: not ok");
  bad += tu_req(run_q(5, &b) == MRT_OK, "five outputs: not ok");
  bad += tu_req(count_events(&a, MRT_EV_FOLD) == 2 &&
                    count_events(&a, MRT_EV_EXTREMUM) == 4,
                "three outputs: %d folds, %d extrema (want 2, 4)",
                count_events(&a, MRT_EV_FOLD),
                count_events(&a, MRT_EV_EXTREMUM));
  bad += tu_req(a.n_steps == b.n_steps, "%d rows against %d", b.n_steps,
                a.n_steps);
  for (i = 0; i < a.n_steps && i < b.n_steps; i++) {
    const mrt_step *x = &a.steps[i], *y = &b.steps[i];
    /* an extremum's row names the output located first, q1 or its copy
     * (the candidates' order by estimated position is roundoff there),
     * and its point is that output's zero to locate's accuracy
     * (|d out/ds| <= 1e-9, about 1e-11 in c here): 1e-8 */
    const int same_out = y->event_output == x->event_output ||
                         (x->event_output == 1 && y->event_output == 3) ||
                         (x->event_output == 2 && y->event_output == 4);
    bad += tu_req(fabs(x->value - y->value) <= 1e-8 && x->event == y->event &&
                      same_out,
                  "row %d: %.17g %s(%d) against %.17g %s(%d)", i, y->value,
                  mrt_event_name(y->event), y->event_output, x->value,
                  mrt_event_name(x->event), x->event_output);
    for (j = 0; j < 3; j++)
      bad += tu_req(fabs(x->sol.out[j] - y->sol.out[j]) <= 1e-8,
                    "row %d output %d: %.17g against %.17g", i, j,
                    y->sol.out[j], x->sol.out[j]);
  }
  mrt_run_free(&a);
  mrt_run_free(&b);
  return bad;
}

static int test_cubic(void) {
  mrt_run r;
  const double lf = 2.0 / (3.0 * sqrt(3.0));
  int bad = 0, f1, f2;
  int st = run(&tp_cubic, 1e-6, -1.0, 1.0, 0.1, 0, &r);
  bad += tu_req(st == MRT_OK, "status %d", st);
  bad += tu_req(count_events(&r, MRT_EV_FOLD) == 2, "two folds");
  f1 = first_event(&r, MRT_EV_FOLD, 0);
  f2 = f1 >= 0 ? first_event(&r, MRT_EV_FOLD, f1 + 1) : -1;
  if (f1 >= 0 && f2 >= 0) {
    bad += tu_rel("first fold", r.steps[f1].value, lf, 1e-9);
    bad += tu_rel("first fold c", r.steps[f1].sol.out[0], -1 / sqrt(3.0), 1e-6);
    bad += tu_rel("second fold", r.steps[f2].value, -lf, 1e-9);
    bad += tu_rel("second fold c", r.steps[f2].sol.out[0], 1 / sqrt(3.0), 1e-6);
  }
  if (r.n_steps > 0) {
    const mrt_step *e = &r.steps[r.n_steps - 1];
    bad += tu_req(e->value == 1.0 && e->event == MRT_EV_END, "ends at 1");
    bad += tu_rel("c at the end", e->sol.out[0], 1.324717957244746, 1e-9);
    bad += tu_req(e->branch == 2, "end on branch 2 (got %d)", e->branch);
  }
  for (int i = 0; i < r.n_steps; i++) {
    double c = r.steps[i].sol.out[0];
    bad += tu_abs("c^3 - c - lambda", c * c * c - c - r.steps[i].value, 0,
                  1e-9);
  }
  mrt_run_free(&r);
  return bad;
}

static int test_buckle(int sw) {
  mrt_run r;
  int bad = 0, b, i, on_new = 0;
  /* u = 0 has no defect, so the mesh never adapts on the trivial branch
   * and the discrete branch point sits O(h^4) from pi^2 (4e-5 on the
   * problem's 10 nodes): start on 80 (about 1e-8) */
  mrt_problem P = tp_buckle;
  mrt_phase_info ph = tp_buckle.phases[0];
  ph.nodes = 80;
  P.phases = &ph;
  int st = run(&P, 1e-7, 5.0, 15.0, 0.5, sw, &r);
  bad += tu_req(st == MRT_OK, "status %d", st);
  bad += tu_req(count_events(&r, MRT_EV_FOLD) == 0, "no fold");
  bad += tu_req(count_events(&r, MRT_EV_BRANCH) == 1, "one branch point");
  b = first_event(&r, MRT_EV_BRANCH, 0);
  if (b >= 0)
    bad += tu_rel("branch point p", r.steps[b].value, TU_PI * TU_PI, 1e-6);
  if (!sw || b < 0) {
    for (i = 0; i < r.n_steps; i++)
      bad += tu_abs("trivial branch u'(0)", r.steps[i].sol.out[0], 0, 1e-8);
    mrt_run_free(&r);
    return bad;
  }
  for (i = b + 1; i < r.n_steps; i++) {
    double p = r.steps[i].value, m = fabs(r.steps[i].sol.out[0]);
    /* k from K(k) = sqrt(p)/2 by bisection */
    double lo = 0, hi = 1 - 1e-15, k;
    for (int it = 0; it < 200; it++) {
      k = 0.5 * (lo + hi);
      if (2 * gsl_sf_ellint_Kcomp(k, GSL_PREC_DOUBLE) < sqrt(p))
        lo = k;
      else
        hi = k;
    }
    k = 0.5 * (lo + hi);
    /* near the branch point k(p) is ill-conditioned (p - pi^2 ~ k^2):
     * a relative error e in p moves k by e pi^2 / (2 (p - pi^2)), so the
     * closed form is compared only where |u'(0)| > 0.3 (p - pi^2 > 0.02) */
    if (m > 0.3) {
      on_new++;
      if (tu_rel("buckled |u'(0)|", m, 2 * k * sqrt(p), 1e-5))
        printf("    at point %d (p = %g)\n", i, p);
      else
        continue;
      bad++;
    }
  }
  bad += tu_req(on_new >= 3, "at least 3 points on the buckled branch (%d)",
                on_new);
  bad += tu_req(r.steps[r.n_steps - 1].value == 15.0, "reaches p = 15");
  mrt_run_free(&r);
  return bad;
}

/* Bratu continued from a mesh far finer than rtol 1e-6 needs (161
 * uniform nodes; the solver merges only in a pass that refines): cont.c
 * must coarsen it (the least node count along the branch at most 80, half
 * the start; measured 63 with lobatto3, whose merged intervals grow by
 * 2^3.5, and 13 with mirk6, 2^5.5),
 * still find the one fold at lambda* within 1e-6 relative, and every
 * point must lie on its branch's closed form within 5e-6 relative
 * (measured: see the printout). */
static int test_coarsen(void) {
  mrt_problem P = tp_bratu;
  mrt_phase_info ph = tp_bratu.phases[0];
  mrt_run r;
  int bad = 0, i, f, least;
  double worst = 0.0;
  ph.nodes = 161;
  P.phases = &ph;
  int st = run(&P, 1e-6, 1.0, 4.0, 0.25, 0, &r);
  bad += bratu_fold(&r, st, 1e-6, &f);
  least = r.n_steps ? r.steps[0].sol.n_total : 0;
  for (i = 0; i < r.n_steps; i++)
    if (r.steps[i].sol.n_total < least)
      least = r.steps[i].sol.n_total;
  worst = branch_error(&r, f);
  printf("coarsen: %d nodes at the start, least %d; worst rel error of "
         "y'(0) %.3g\n", r.n_steps ? r.steps[0].sol.n_total : 0, least, worst);
  bad += tu_req(r.n_steps > 0 && r.steps[0].sol.n_total == 161 && least <= 80,
                "the mesh was not coarsened (least %d nodes)", least);
  bad += tu_abs("worst rel error of y'(0) on its branch", worst, 0.0, 5e-6);
  mrt_run_free(&r);
  return bad;
}

int main(int argc, char **argv) {
  const char *mode = argc > 1 ? argv[1] : "bratu";
  int bad;
  if (!strcmp(mode, "bratu"))
    bad = test_bratu();
  else if (!strcmp(mode, "cubic"))
    bad = test_cubic();
  else if (!strcmp(mode, "buckle"))
    bad = test_buckle(0);
  else if (!strcmp(mode, "switch"))
    bad = test_buckle(1);
  else if (!strcmp(mode, "final"))
    bad = test_final();
  else if (!strcmp(mode, "coarsen"))
    bad = test_coarsen();
  else if (!strcmp(mode, "proportional"))
    bad = test_proportional();
  else if (!strcmp(mode, "refine"))
    bad = test_refine();
  else {
    fprintf(stderr,
            "unknown mode '%s' (bratu cubic buckle switch final coarsen "
            "proportional refine)\n",
            mode);
    return 2;
  }
  printf("%s: %s\n", mode, bad ? "FAIL" : "ok");
  return bad ? 1 : 0;
}
