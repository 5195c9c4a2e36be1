/*
 * plan.c -- the plan of a run: the problem's stages, in order, then the run.
 *
 * The runtime's floors: cli -> output -> plan (this file) -> sweep.c /
 * cont.c (path following from a start) -> solve.c (Newton, mesh) ->
 * colloc.c -> the ABI.  mrt_run_sweep and mrt_run_continue live here: they
 * run the problem's stages, then hand the path-following layer its start
 * (mrt_start: the parameters with the stages' values carried over and the
 * first guess), so sweeps and continuations know nothing of stages.
 *
 * Stages as data (AUTO's ICP; mrt_stage in memrt_abi.h).  A stage solves
 * the ONE problem with some parameters freed in place of as many
 * unknowns, held fixed.  plan.c turns it into what the path-following
 * layer understands: a free-parameter map (view.c: the run's vectors in
 * the stage's numbering, the kept parameters and fixed unknowns as its
 * parameters, the kept unknowns and freed parameters as its unknowns),
 * the start in that numbering, and its sweep or continuation in one of
 * its parameters.  Between stages and into the problem's own run the
 * values cross in the problem's numbering:
 *   - the mesh and the states are taken as they are;
 *   - an unknown keeps its value (a fixed one the value it was held at);
 *   - a freed parameter starts the next run at its solved value: that is
 *     how a sweep starts "from the rest value" it could not know.
 * Every stage's run is kept (run->prep, each holding the one before it),
 * numbered as the stage sees the problem, for the output file.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mrt_internal.h"

static const char *stage_name(const mrt_stage *st) {
  return st->name && *st->name ? st->name : "stage";
}

static void fail(mrt_report *rep, int status, const char *stage,
                 const char *what) {
  memset(rep, 0, sizeof *rep);
  rep->status = status;
  snprintf(rep->message, sizeof rep->message, "stage '%.60s': %.900s", stage,
           what);
}

/* The stage's start in its numbering: its parameters vpar (the kept
 * parameters at par, the fixed unknowns at their values) and the guess g
 * from cur (the previous stage's end, in the problem's numbering) or, for
 * the first stage, from the problem's guess with the fixed unknowns at
 * their values; a freed parameter starts at its value in par. */
static int stage_start(const mrt_problem *P, const mrt_view *W,
                       const double *par, const mrt_solution *cur,
                       double *vpar, mrt_solution *g, mrt_report *rep) {
  const int n_param = P->n_param, nu = P->n_unknown;
  const mrt_stage *st = W->stage;
  int i, s;
  for (i = 0; i < n_param; i++)
    vpar[i] = W->pcol[i] >= 0 ? par[W->pcol[i]] : W->pdef[i];
  if (cur->n_total > 0) {
    s = mrt_solution_copy(g, cur);
    if (s)
      return fail(rep, s, stage_name(st), "out of memory"), s;
  } else {
    double *fix = malloc(sizeof(double) * (size_t)(nu ? nu : 1));
    if (!fix)
      return fail(rep, MRT_ENOMEM, stage_name(st), "out of memory"),
             MRT_ENOMEM;
    for (i = 0; i < nu; i++)
      fix[i] = NAN;
    for (i = 0; i < st->n_free; i++)
      fix[st->fix_unknown[i]] = st->fix_value[i];
    s = mrt_solution_guess_fix(g, P, par, fix, NULL, rep);
    free(fix);
    if (s)
      return s;
  }
  {
    double *u = malloc(sizeof(double) * (size_t)(nu ? nu : 1));
    if (!u) {
      mrt_solution_free(g);
      return fail(rep, MRT_ENOMEM, stage_name(st), "out of memory"),
             MRT_ENOMEM;
    }
    for (i = 0; i < nu; i++)
      u[i] = W->ucol[i] >= 0 ? par[W->ucol[i]] : g->unk[-1 - W->ucol[i]];
    memcpy(g->unk, u, sizeof(double) * (size_t)nu);
    free(u);
  }
  return MRT_OK;
}

/* A stage's progress callback: the user's, told which stage it is. */
typedef struct {
  mrt_stage_progress_fn fn;
  void *data;
  int stage;
} stage_bar;

static void stage_bar_step(void *d, int done, int planned, double value) {
  const stage_bar *b = d;
  b->fn(b->data, b->stage, done, planned, value);
}

/* Run stage st of P at par from cur (empty: the problem's guess); on
 * MRT_OK cur holds its end in the problem's numbering and par the freed
 * parameters' solved values.  *out gets the stage's run (allocated, its
 * view owned by it) whether it converged or not. */
static int stage_run(const mrt_problem *P, const mrt_options *opt,
                     const mrt_stage *st, double *par, mrt_solution *cur,
                     mrt_run **out, mrt_report *rep) {
  const int n_param = P->n_param, nu = P->n_unknown;
  const char *sname = stage_name(st);
  mrt_view *W = calloc(1, sizeof *W);
  mrt_run *run = calloc(1, sizeof *run);
  double *vpar = malloc(sizeof(double) * (size_t)(2 * n_param + nu + 1));
  mrt_start s;
  char err[256];
  int status, i, q;
  stage_bar bar = {opt ? opt->stage_progress : NULL,
                   opt ? opt->stage_progress_data : NULL,
                   (int)(st - P->stages)};
  mrt_progress_fn bar_fn = bar.fn ? stage_bar_step : NULL;
  *out = NULL;
  if (!W || !run || !vpar) {
    free(W);
    free(run);
    free(vpar);
    fail(rep, MRT_ENOMEM, sname, "out of memory");
    return MRT_ENOMEM;
  }
  if ((status = mrt_view_new(W, P, st, err, sizeof err))) {
    free(W);
    free(run);
    free(vpar);
    fail(rep, status, sname, err);
    return status;
  }
  memset(&s, 0, sizeof s);
  s.view = W;
  s.par = vpar;
  s.status = stage_start(P, W, par, cur, vpar, &s.guess, &s.rep);
  /* A stage prepares the problem: when it sweeps or continues one of the
   * problem's parameters, it ends at the problem's value of it (so
   * `--set yp=200` pulls the tubule to 200 nm, not to the spec's 300). */
  if (st->cont) {
    mrt_continuation c = *st->cont;
    q = c.param;
    c.param = mrt_view_param(W, q);
    if (q >= 0 && q < n_param)
      c.to = par[q];
    status = mrt_cont_from(P, opt, &s, &c, 0, run, bar_fn, &bar);
  } else {
    mrt_sweep sw = {-1, 0.0, 0.0, 0};
    if (st->sweep_steps > 0) {
      q = st->sweep_param;
      sw.param = mrt_view_param(W, q);
      sw.from = st->sweep_from;
      sw.to = q >= 0 && q < n_param ? par[q] : st->sweep_to;
      sw.steps = st->sweep_steps;
    }
    status = mrt_sweep_from(P, opt, &s, sw.param >= 0 ? &sw : NULL, run,
                            bar_fn, &bar);
  }
  mrt_solution_free(&s.guess);
  run->stage = st;
  run->view = W;
  *out = run;
  if (status != MRT_OK || run->n_steps < 1) {
    char msg[sizeof rep->message];
    snprintf(msg, sizeof msg, "did not reach its end, so there is no guess "
             "for the main problem: %.800s", run->rep.message);
    fail(rep, status ? status : MRT_ESTEP, sname, msg);
    /* keep where the stage failed, for the caller's spec-line message */
    rep->row_kind = run->rep.row_kind;
    rep->phase = run->rep.phase;
    rep->index = run->rep.index;
    rep->line = run->rep.line;
    rep->t = run->rep.t;
    rep->value = run->rep.value;
    free(vpar);
    return rep->status;
  }
  {
    const mrt_step *last = &run->steps[run->n_steps - 1];
    double *bpar = vpar + n_param, *bunk = bpar + n_param;
    mrt_view_base(W, last->par, last->sol.unk, bpar, bunk);
    for (i = 0; i < st->n_free; i++)
      par[st->free_param[i]] = bpar[st->free_param[i]];
    mrt_solution_free(cur);
    status = mrt_solution_copy(cur, &last->sol);
    if (status == MRT_OK) {
      memcpy(cur->unk, bunk, sizeof(double) * (size_t)nu);
      for (i = 0; i < cur->n_output; i++)
        cur->out[i] = NAN;
      /* the phase bounds may depend on the carried values: recompute t */
      double *b = malloc(sizeof(double) * 2 * (size_t)P->n_phase);
      if (!b)
        status = MRT_ENOMEM;
      else {
        P->bounds(par, cur->unk, b, b + P->n_phase);
        for (int k = 0; k < P->n_phase; k++)
          for (int p = cur->off[k]; p < cur->off[k + 1]; p++)
            cur->t[p] = b[k] + b[P->n_phase + k] * cur->tau[p];
        free(b);
      }
    }
    if (status != MRT_OK) {
      mrt_solution_free(cur);
      fail(rep, status, sname, "out of memory building the guess");
    } else
      memset(rep, 0, sizeof *rep);
  }
  free(vpar);
  return status;
}

/* P's stages in order from P's guess: *guess their end (the problem's
 * numbering), par with the freed parameters carried; *last the last
 * stage's run (each holding the one before it in prep). */
static int plan_stages(const mrt_problem *P, const mrt_options *opt,
                       double *par, mrt_solution *guess, mrt_report *rep,
                       mrt_run **last) {
  int i, st = MRT_OK;
  memset(guess, 0, sizeof *guess);
  *last = NULL;
  for (i = 0; i < P->n_stage && st == MRT_OK; i++) {
    mrt_run *r = NULL;
    st = stage_run(P, opt, &P->stages[i], par, guess, &r, rep);
    if (r) {
      r->prep = *last;
      *last = r;
    }
  }
  if (st != MRT_OK)
    mrt_solution_free(guess);
  return st;
}

/* ------------------------------------------------------------------ */
/* The entry points                                                     */
/* ------------------------------------------------------------------ */

/* The start of a run of P at par, the run's parameter `param` (or -1)
 * starting at `from` (NaN: where the stage leaves it). */
static int plan_start(const mrt_problem *P, const mrt_options *opt,
                      const double *par, int param, double from,
                      mrt_start *s, mrt_run **prep) {
  const int n_param = P->n_param;
  int i;
  memset(s, 0, sizeof *s);
  *prep = NULL;
  s->par = malloc(sizeof(double) * (size_t)(n_param ? n_param : 1));
  if (!s->par)
    return MRT_ENOMEM;
  for (i = 0; i < n_param; i++)
    s->par[i] = par ? par[i] : P->param_default[i];
  if (param >= 0 && param < n_param && !isnan(from))
    s->par[param] = from;
  if (P->n_stage > 0 && P->stages)
    s->status = plan_stages(P, opt, s->par, &s->guess, &s->rep, prep);
  else
    s->status = mrt_solution_guess(&s->guess, P, s->par, NULL, &s->rep);
  /* an explicit start wins over a value a stage carried */
  if (param >= 0 && param < n_param && !isnan(from))
    s->par[param] = from;
  return MRT_OK;
}

static int plan_no_problem(mrt_run *run) {
  memset(run, 0, sizeof *run);
  mrt_report_set(&run->rep, MRT_EUSAGE, "no problem given");
  return MRT_EUSAGE;
}

static int plan_nomem(const mrt_problem *P, mrt_run *run) {
  memset(run, 0, sizeof *run);
  run->P = P;
  run->failed_step = -1;
  run->failed_value = NAN;
  mrt_report_set(&run->rep, MRT_ENOMEM, "out of memory starting the run");
  return MRT_ENOMEM;
}

int mrt_run_sweep(const mrt_problem *P, const mrt_options *opt,
                  const double *par, const mrt_sweep *sw, mrt_run *run,
                  mrt_progress_fn progress, void *progress_data) {
  mrt_start s;
  mrt_run *prep;
  int st;
  if (!P)
    return plan_no_problem(run);
  if (plan_start(P, opt, par, sw ? sw->param : -1, sw ? sw->from : NAN, &s,
                 &prep))
    return plan_nomem(P, run);
  st = mrt_sweep_from(P, opt, &s, sw, run, progress, progress_data);
  run->prep = prep;
  mrt_solution_free(&s.guess);
  free(s.par);
  return st;
}

int mrt_run_continue(const mrt_problem *P, const mrt_options *opt,
                     const double *par, const mrt_continuation *c,
                     int switch_branch, mrt_run *run,
                     mrt_progress_fn progress, void *progress_data) {
  mrt_start s;
  mrt_run *prep;
  int st;
  if (!P)
    return plan_no_problem(run);
  if (plan_start(P, opt, par,
                 c && c->param >= 0 && c->param < P->n_param ? c->param : -1,
                 c ? c->from : NAN, &s, &prep))
    return plan_nomem(P, run);
  st = mrt_cont_from(P, opt, &s, c, switch_branch, run, progress,
                     progress_data);
  run->prep = prep;
  mrt_solution_free(&s.guess);
  free(s.par);
  return st;
}
