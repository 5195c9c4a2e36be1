/*
 * test_stage.c -- runtime.stage: stages as data (tp_stage.c).  Two stages
 * over the one problem y'' = -k^2 y + A, y(0) = 0, y'(0) = 1, y(1) = r,
 * whose closed form gives r(A) = sin(k)/k + A (1 - cos k)/k^2:
 *   relax  frees r in place of A = 1/2 and sweeps k from 1 to the
 *          problem's k = 1.5: it ends at r(1/2);
 *   push   frees r in place of A = 1/2 again and continues A to 1: it
 *          ends at A = 1 exactly (the bound) and r(1);
 * then the problem's own run starts at the carried values: a single solve
 * at r = r(1) must give A = 1 (the fixed unknown keeps the value it was
 * held at, the freed parameter its solved value), and a continuation of
 * r from there to 0.1 must end at A = (0.1 - sin(k)/k) k^2/(1 - cos k).
 * Each stage's run is kept, numbered as the stage sees the problem.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "testutil.h"

static double r_of(double k, double A) {
  return sin(k) / k + A * (1 - cos(k)) / (k * k);
}

static int names(const mrt_run *r, const char *p0, const char *p1,
                 const char *u0) {
  const mrt_problem *V = r->P;
  return tu_req(V && !strcmp(V->params[0].name, p0) &&
                    !strcmp(V->params[1].name, p1) &&
                    !strcmp(V->unknowns[0].name, u0),
                "stage '%s' numbers its values (%s, %s; %s)",
                r->stage ? r->stage->name : "?", p0, p1, u0);
}

int main(void) {
  const mrt_problem *P = &tp_stage;
  const double k = 1.5, r1 = r_of(k, 0.5), r2 = r_of(k, 1.0);
  mrt_options opt;
  mrt_run run;
  int bad = 0, st;
  mrt_options_default(&opt, P);
  opt.quiet = 1;
  opt.rtol = 1e-8;
  opt.atol = 1e-10;

  /* the default run: both stages, then a single solve */
  st = mrt_run_sweep(P, &opt, NULL, NULL, &run, NULL, NULL);
  bad += tu_req(st == MRT_OK && run.n_steps == 1, "run: %s (%s)",
                mrt_status_name(st), run.rep.message);
  if (st == MRT_OK && run.n_steps == 1) {
    const mrt_step *s = &run.steps[0];
    bad += tu_rel("problem: r carried from push = r(1)", s->par[1], r2, 1e-7);
    bad += tu_rel("problem: A = 1 (held at 1 by push)", s->sol.unk[0], 1.0,
                  1e-7);
    bad += tu_rel("problem: output y(1)", s->sol.out[0], r2, 1e-7);
    bad += tu_req(run.stage == NULL, "the problem's run is no stage");
  }
  const mrt_run *push = run.prep, *relax = push ? push->prep : NULL;
  bad += tu_req(push && push->stage && !strcmp(push->stage->name, "push") &&
                    push->is_cont && push->n_steps > 1,
                "the last stage's run is push's continuation");
  bad += tu_req(relax && relax->stage &&
                    !strcmp(relax->stage->name, "relax") && !relax->is_cont &&
                    relax->n_steps == 6 && relax->prep == NULL,
                "before it, relax's sweep of 6 steps, and nothing else");
  if (push && push->n_steps > 0) {
    const mrt_step *e = &push->steps[push->n_steps - 1];
    bad += names(push, "k", "A", "r");
    bad += tu_abs("push ends with A on its bound", e->par[1], 1.0, 1e-12);
    bad += tu_rel("push: r(1)", e->sol.unk[0], r2, 1e-7);
    bad += tu_rel("push: output A_out (a fixed unknown)", e->sol.out[1], 1.0,
                  1e-12);
    bad += tu_rel("push starts at relax's end r(1/2)", push->steps[0].sol.unk[0],
                  r1, 1e-7);
  }
  if (relax && relax->n_steps == 6) {
    const mrt_step *e = &relax->steps[5];
    bad += names(relax, "k", "A", "r");
    bad += tu_abs("relax ends at the problem's k", e->par[0], k, 1e-15);
    bad += tu_abs("relax: A held at 1/2", e->par[1], 0.5, 0.0);
    bad += tu_rel("relax: r(1/2)", e->sol.unk[0], r1, 1e-7);
    bad += tu_rel("relax: output y(1)", e->sol.out[0], r1, 1e-7);
    bad += tu_rel("relax: output A_out", e->sol.out[1], 0.5, 1e-15);
    bad += tu_rel("relax at k = 1: r(1/2)", relax->steps[0].sol.unk[0],
                  r_of(1.0, 0.5), 1e-7);
  }
  mrt_run_free(&run);

  /* a continuation of the problem in r, from where the stages leave it */
  mrt_continuation c = {.param = 1, .from = NAN, .to = 0.1};
  st = mrt_run_continue(P, &opt, NULL, &c, 0, &run, NULL, NULL);
  bad += tu_req(st == MRT_OK && run.n_steps > 1, "continuation: %s (%s)",
                mrt_status_name(st), run.rep.message);
  if (st == MRT_OK && run.n_steps > 1) {
    const mrt_step *e = &run.steps[run.n_steps - 1];
    double A = (0.1 - sin(k) / k) * k * k / (1 - cos(k));
    bad += tu_rel("continuation starts at r(1)", run.steps[0].par[1], r2,
                  1e-7);
    bad += tu_abs("continuation ends on r = 0.1", e->par[1], 0.1, 1e-12);
    bad += tu_rel("A at r = 0.1", e->sol.unk[0], A, 1e-7);
  }
  mrt_run_free(&run);
  printf("%s\n", bad ? "FAIL" : "PASS");
  return bad ? 1 : 0;
}
