/*
 * plan.c -- the plan of a run: preparation stages, then the run.
 *
 * The runtime's floors: cli -> output -> plan (this file) -> sweep.c /
 * cont.c (path following from a start) -> solve.c (Newton, mesh) ->
 * colloc.c -> the ABI.  mrt_run_sweep and mrt_run_continue live here: they
 * run the problem's preparation stage (recursively: a stage may have its
 * own), then hand the path-following layer its start (mrt_start: the
 * parameters with the stage's values carried over and the first guess),
 * so sweeps and continuations know nothing of stages.
 *
 * Stages: AUTO-style exchange of free parameters.  A problem may name a
 * preparation stage (mrt_problem.prep): the same model with some
 * parameters freed as unknowns and some unknowns fixed as parameters.
 * Before the problem's own run, the stage's run (its sweep or its
 * continuation) goes to its end, and its final solution becomes the
 * problem's initial guess.  Values cross between the two by name, because
 * the two problems number their parameters and unknowns differently:
 *   - the mesh and the states are taken as they are (same states, phases);
 *   - an unknown of P starts at the stage's value of the same name
 *     (unknown or parameter there), else at P's own guess;
 *   - a parameter of P that the stage solved for takes the solved value:
 *     that is how a sweep starts "from the rest value" it could not know.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mrt_internal.h"

static int find_name(const mrt_name *names, int n, const char *name) {
  for (int i = 0; i < n; i++)
    if (names[i].name && name && strcmp(names[i].name, name) == 0)
      return i;
  return -1;
}

/* Resize a double array to n entries (at least 1); 1 on failure, with *a
 * left as it was. */
static int resize(double **a, int n) {
  double *b = realloc(*a, sizeof(double) * (size_t)(n > 0 ? n : 1));
  if (!b)
    return 1;
  *a = b;
  return 0;
}

/* Give the stage's run to the caller (for the output file), or free it. */
static void hand_over(mrt_run *run, mrt_run **out) {
  mrt_run *r = out ? malloc(sizeof *r) : NULL;
  if (!r) {
    mrt_run_free(run);
    return;
  }
  *r = *run;
  *out = r;
}

static void fail(mrt_report *rep, int status, const char *stage,
                 const char *what) {
  memset(rep, 0, sizeof *rep);
  rep->status = status;
  snprintf(rep->message, sizeof rep->message, "stage '%.60s': %.900s", stage, what);
}

int mrt_stage_guess(const mrt_problem *P, const mrt_options *opt,
                    double *par, unsigned char *carried, mrt_solution *guess,
                    mrt_report *rep, mrt_run **stage_run) {
  const mrt_problem *S = P->prep;
  const char *sname = S && S->stage_name && *S->stage_name ? S->stage_name
                                                          : "prep";
  double *spar = NULL, *guess_unk = NULL;
  mrt_run run;
  mrt_sweep sw;
  int i, st;

  memset(guess, 0, sizeof *guess);
  if (stage_run)
    *stage_run = NULL;
  if (carried)
    memset(carried, 0, (size_t)(P->n_param ? P->n_param : 1));
  if (!S) {
    fail(rep, MRT_EINVAL, "?", "no preparation stage");
    return MRT_EINVAL;
  }
  if (S->abi_version != MRT_ABI_VERSION || S->n_state != P->n_state ||
      S->n_phase != P->n_phase) {
    fail(rep, MRT_EINVAL, sname,
         "its states or phases differ from the main problem's");
    return MRT_EINVAL;
  }

  /* The stage's parameters: same-named parameters of P (so --set reaches
   * the stage), else the stage's own defaults (its fixed values). */
  spar = malloc(sizeof(double) * (size_t)(S->n_param ? S->n_param : 1));
  guess_unk = malloc(sizeof(double) * (size_t)(P->n_unknown ? P->n_unknown : 1));
  if (!spar || !guess_unk) {
    free(spar);
    free(guess_unk);
    fail(rep, MRT_ENOMEM, sname, "out of memory");
    return MRT_ENOMEM;
  }
  for (i = 0; i < S->n_param; i++) {
    int j = find_name(P->params, P->n_param, S->params[i].name);
    spar[i] = j >= 0 ? par[j] : S->param_default[i];
  }

  sw.param = S->sweep_param;
  sw.from = S->sweep_from;
  sw.to = S->sweep_to;
  sw.steps = S->sweep_steps;
  /* A stage prepares the main problem: when it sweeps a parameter that the
   * main problem has too, it ends at the main problem's value of it (so
   * `--set yp=200` pulls the tubule to 200 nm, not to the spec's 300). */
  if (sw.param >= 0) {
    int j = find_name(P->params, P->n_param, S->params[sw.param].name);
    if (j >= 0)
      sw.to = par[j];
  }
  if (S->cont) { /* a stage's continuation ends like its sweep would */
    mrt_continuation c = *S->cont;
    int j = find_name(P->params, P->n_param, S->params[c.param].name);
    if (j >= 0)
      c.to = par[j];
    st = mrt_run_continue(S, opt, spar, &c, 0, &run,
                          opt ? opt->stage_progress : NULL,
                          opt ? opt->stage_progress_data : NULL);
  } else
    st = mrt_run_sweep(S, opt, spar, sw.param >= 0 ? &sw : NULL, &run,
                       opt ? opt->stage_progress : NULL,
                       opt ? opt->stage_progress_data : NULL);
  if (st != MRT_OK || run.n_steps < 1) {
    char msg[sizeof rep->message];
    snprintf(msg, sizeof msg, "did not reach its end, so there is no guess "
             "for the main problem: %.800s", run.rep.message);
    fail(rep, st ? st : MRT_ESTEP, sname, msg);
    /* keep where the stage failed, for the caller's spec-line message */
    rep->row_kind = run.rep.row_kind;
    rep->phase = run.rep.phase;
    rep->index = run.rep.index;
    rep->line = run.rep.line;
    rep->t = run.rep.t;
    rep->value = run.rep.value;
    hand_over(&run, stage_run);
    free(spar);
    free(guess_unk);
    return rep->status;
  }

  {
    const mrt_step *last = &run.steps[run.n_steps - 1];
    const mrt_solution *src = &last->sol;
    /* unknowns of P: by name from the stage's unknowns or parameters */
    if (P->n_unknown && P->unknown_guess)
      P->unknown_guess(par, guess_unk);
    for (i = 0; i < P->n_unknown; i++) {
      int j = find_name(S->unknowns, S->n_unknown, P->unknowns[i].name);
      if (j >= 0)
        guess_unk[i] = src->unk[j];
      else if ((j = find_name(S->params, S->n_param, P->unknowns[i].name)) >= 0)
        guess_unk[i] = last->par[j];
    }
    /* parameters of P that the stage solved for */
    for (i = 0; i < P->n_param; i++) {
      int j = find_name(S->unknowns, S->n_unknown, P->params[i].name);
      if (j >= 0) {
        par[i] = src->unk[j];
        if (carried)
          carried[i] = 1;
      }
    }
    st = mrt_solution_copy(guess, src);
    /* the stage numbers unknowns and outputs its own way: resize to P's */
    if (st == MRT_OK && (resize(&guess->unk, P->n_unknown) ||
                         resize(&guess->out, P->n_output)))
      st = MRT_ENOMEM;
    if (st == MRT_OK) {
      guess->n_unknown = P->n_unknown;
      guess->n_output = P->n_output;
      for (i = 0; i < P->n_output; i++)
        guess->out[i] = NAN;
    }
    if (st == MRT_OK) {
      memcpy(guess->unk, guess_unk, sizeof(double) * (size_t)P->n_unknown);
      /* the phase bounds may depend on exchanged values: recompute t */
      if (P->bounds && P->n_phase > 0) {
        double *b = malloc(sizeof(double) * 2 * (size_t)P->n_phase);
        if (!b)
          st = MRT_ENOMEM;
        else {
          P->bounds(par, guess->unk, b, b + P->n_phase);
          for (int k = 0; k < P->n_phase; k++)
            for (int q = guess->off[k]; q < guess->off[k + 1]; q++)
              guess->t[q] = b[k] + b[P->n_phase + k] * guess->tau[q];
          free(b);
        }
      }
    }
    if (st != MRT_OK) {
      mrt_solution_free(guess);
      fail(rep, st, sname, "out of memory building the guess");
    } else {
      memset(rep, 0, sizeof *rep);
    }
  }
  hand_over(&run, stage_run);
  free(spar);
  free(guess_unk);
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
  const int np = P->n_param;
  int i;
  memset(s, 0, sizeof *s);
  *prep = NULL;
  s->par = malloc(sizeof(double) * (size_t)(np ? np : 1));
  if (!s->par)
    return MRT_ENOMEM;
  for (i = 0; i < np; i++)
    s->par[i] = par ? par[i] : P->param_default[i];
  if (param >= 0 && param < np && !isnan(from))
    s->par[param] = from;
  if (P->prep)
    s->status = mrt_stage_guess(P, opt, s->par, NULL, &s->guess, &s->rep,
                                prep);
  else
    s->status = mrt_solution_guess(&s->guess, P, s->par, NULL, &s->rep);
  /* an explicit start wins over a value the stage carried */
  if (param >= 0 && param < np && !isnan(from))
    s->par[param] = from;
  return MRT_OK;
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
  if (!P) {
    memset(run, 0, sizeof *run);
    mrt_report_set(&run->rep, MRT_EUSAGE, "no problem given");
    return MRT_EUSAGE;
  }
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
  if (!P) {
    memset(run, 0, sizeof *run);
    mrt_report_set(&run->rep, MRT_EUSAGE, "no problem given");
    return MRT_EUSAGE;
  }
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
