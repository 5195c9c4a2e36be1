/*
 * solve.c -- the solver object (solver.h): options and problem checks,
 * status names, the solve loop and the bordered system.
 *
 * Design: one mrt_solver owns a SUNContext, the collocation system
 * (colloc.c) and the Newton objects (newton.c), all kept across solves,
 * so a sweep that keeps its mesh keeps KLU's analysis too.  A solve is
 * Newton on the guess's mesh (newton.c), then bvp4c's residual control:
 * while an interval's defect exceeds rtol the mesh adapts (mesh.c) and
 * Newton runs again from the solution carried onto the new mesh.  The
 * continuation's corrector is the same loop on the bordered system
 * (mrt_solve_arc); its tangent is one bordered linear solve
 * (mrt_solver_bordered).  A sweep may adapt a guess's mesh before the
 * solve from predicted defects (mrt_solver_premesh: the same mesh pass).
 */
#include "solver.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

double mrt_now(void) {
  struct timespec ts;
  if (timespec_get(&ts, TIME_UTC) != TIME_UTC)
    return 0.0;
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

const char *mrt_status_name(int status) {
  switch (status) {
  case MRT_OK: return "ok";
  case MRT_ENOCONV: return "no convergence";
  case MRT_EMAXNODES: return "too many mesh nodes";
  case MRT_ENAN: return "non-finite value";
  case MRT_ESINGULAR: return "singular Jacobian";
  case MRT_EFOLD: return "fold or branch point";
  case MRT_ESTEP: return "sweep step failed";
  case MRT_EUSAGE: return "usage error";
  case MRT_EIO: return "I/O error";
  case MRT_ENOMEM: return "out of memory";
  case MRT_EABI: return "ABI version mismatch";
  case MRT_EINVAL: return "invalid problem";
  case MRT_EINTR: return "interrupted";
  default: return "unknown status";
  }
}

void mrt_options_default(mrt_options *opt, const mrt_problem *P) {
  mrt_problem d;
  memset(&d, 0, sizeof d);
  mrt_problem_defaults(P ? P : &d, &d);
  opt->rtol = d.rtol;
  opt->atol = d.atol;
  opt->max_nodes = d.max_nodes;
  opt->max_newton = 40;
  opt->max_mesh_passes = 40;
  opt->fixed_mesh = 0;
  opt->quiet = 0;
  opt->max_halvings = 6;
  opt->jump_factor = 20.0;
  opt->interrupt = NULL;
  opt->stage_progress = NULL;
  opt->stage_progress_data = NULL;
  opt->scheme = (P && P->scheme > 0) ? P->scheme : MRT_SCHEME_LOBATTO3;
  opt->linear_solver = MRT_LINSOL_AUTO;
}

void mrt_problem_defaults(const mrt_problem *P, mrt_problem *out) {
  if (out != P)
    *out = *P;
  if (!out->name)
    out->name = "";
  if (!out->spec_file)
    out->spec_file = "";
  if (!out->spec_source)
    out->spec_source = "";
  if (!out->spec_hash)
    out->spec_hash = "";
  if (!out->indep)
    out->indep = "t";
  if (out->sweep_steps <= 0 || out->sweep_param < 0 ||
      out->sweep_param >= out->n_param) {
    out->sweep_param = -1;
    out->sweep_steps = 0;
  }
  if (!(out->rtol > 0))
    out->rtol = 1e-3;
  if (!(out->atol > 0))
    out->atol = 1e-6;
  if (out->max_nodes <= 0)
    out->max_nodes = 10000;
  if (out->n_stage <= 0 || !out->stages) {
    out->n_stage = 0;
    out->stages = NULL;
  }
}

static int fail(mrt_report *rep, int status, const char *fmt, const char *a) {
  if (rep) {
    memset(rep, 0, sizeof *rep);
    rep->status = status;
    snprintf(rep->message, sizeof rep->message, fmt, a);
  }
  return status;
}

static int check_problem(const mrt_problem *P, mrt_report *rep) {
  const char *what = NULL;
  int k;
  if (!P)
    return fail(rep, MRT_EUSAGE, "%s", "no problem given");
  if (P->abi_version != MRT_ABI_VERSION) {
    if (rep) {
      memset(rep, 0, sizeof *rep);
      rep->status = MRT_EABI;
      snprintf(rep->message, sizeof rep->message,
               "problem '%s' was built for runtime ABI version %d, this "
               "runtime has version %d; regenerate it with this memc",
               P->name ? P->name : "?", P->abi_version, MRT_ABI_VERSION);
    }
    return MRT_EABI;
  }
  if (P->n_state < 1 || P->n_phase < 1 || P->n_unknown < 0 ||
      P->n_param < 0 || P->n_output < 0 || P->n_agg < 0 || P->n_oexpr < 0)
    what = "bad dimensions";
  else if (P->n_bc != P->n_phase * P->n_state + P->n_unknown)
    what = "n_bc must equal n_phase*n_state + n_unknown";
  else if (!P->bounds || !P->rhs || !P->rhs_jac || !P->bc || !P->bc_jac ||
           !P->guess)
    what = "a required callback is missing";
  else if (!P->phases || !P->states)
    what = "phase or state names missing";
  else if (P->scheme < MRT_SCHEME_DEFAULT || P->scheme > MRT_SCHEME_MIRK6)
    what = "unknown collocation scheme (mrt_scheme_kind)";
  else if (P->n_output > 0 && (!P->output || !P->outputs))
    what = "output callback missing";
  else if (P->n_agg > 0 && (!P->aggs || !P->oexpr))
    what = "aggregate description missing";
  if (!what)
    for (k = 0; k < P->n_phase; k++)
      if (P->phases[k].nodes < 2)
        what = "every phase needs at least 2 initial mesh nodes";
  if (!what)
    for (k = 0; k < P->n_agg; k++) {
      const mrt_agg *a = &P->aggs[k];
      if (a->expr < 0 || a->expr >= P->n_oexpr || a->phase < -1 ||
          a->phase >= P->n_phase || a->kind < 0 || a->kind > 4 ||
          (a->phase < 0 && a->kind <= MRT_AGG_END))
        what = "bad aggregate description";
    }
  if (what) {
    if (rep) {
      memset(rep, 0, sizeof *rep);
      rep->status = MRT_EINVAL;
      snprintf(rep->message, sizeof rep->message,
               "inconsistent problem description '%s': %s",
               P->name ? P->name : "?", what);
    }
    return MRT_EINVAL;
  }
  return MRT_OK;
}

static int check_options(const mrt_options *o, mrt_report *rep) {
  const char *what = NULL;
  if (!(o->rtol >= 100.0 * DBL_EPSILON && o->rtol < 1.0))
    what = "rtol must be in [2.2e-14, 1): below 100 machine epsilons the "
           "residual estimate is roundoff (bvp4c's limit too)";
  else if (!(o->atol <= 1e100))
    what = "atol must be finite and at most 1e100";
  else if (!(o->atol > 0.0))
    what = "atol must be positive";
  else if (o->max_nodes < 2)
    what = "max_nodes must be at least 2";
  else if (o->max_newton < 1)
    what = "max_newton must be at least 1";
  else if (o->max_mesh_passes < 1)
    what = "max_mesh_passes must be at least 1";
  else if (o->max_halvings < 0)
    what = "max_halvings must not be negative";
  else if (!(o->jump_factor > 1.0))
    what = "jump_factor must be greater than 1";
  else if (o->linear_solver < MRT_LINSOL_AUTO ||
           o->linear_solver > MRT_LINSOL_BANDED)
    what = "linear_solver must be MRT_LINSOL_AUTO, MRT_LINSOL_KLU or "
           "MRT_LINSOL_BANDED";
  else if (o->scheme != MRT_SCHEME_DEFAULT &&
           o->scheme != MRT_SCHEME_LOBATTO3 && o->scheme != MRT_SCHEME_MIRK6)
    what = "scheme must be MRT_SCHEME_DEFAULT, MRT_SCHEME_LOBATTO3 "
           "(lobatto3) or MRT_SCHEME_MIRK6 (mirk6)";
  if (what)
    return fail(rep, MRT_EUSAGE, "bad solver options: %s", what);
  return MRT_OK;
}

void mrt_solver_free(mrt_solver *S) {
  if (!S)
    return;
  mrt_newton_free(S);
  mrt_colloc_free(&S->C);
  if (S->ctx)
    SUNContext_Free(&S->ctx);
  free(S->kin_off);
  free(S->fact_par);
  free(S->xw);
  free(S->xn);
  free(S->tn);
  free(S->offn);
  free(S->defect);
  free(S->end_d);
  free(S->end_h);
  free(S->act);
  free(S->gr);
  free(S->res);
  free(S->xlast);
  free(S->xold);
  free(S->seen);
  free(S);
}

mrt_solver *mrt_solver_new(const mrt_problem *P, const mrt_options *opt,
                           mrt_report *rep) {
  mrt_solver *S;
  mrt_options def;
  if (check_problem(P, rep))
    return NULL;
  if (!opt) {
    mrt_options_default(&def, P);
    opt = &def;
  }
  if (check_options(opt, rep))
    return NULL;
  S = calloc(1, sizeof *S);
  if (!S) {
    fail(rep, MRT_ENOMEM, "%s", "out of memory creating the solver");
    return NULL;
  }
  mrt_problem_defaults(P, &S->Pd);
  S->P = &S->Pd;
  S->opt = *opt;
#ifdef MRT_SOLVE_TRACE /* a build for measurements: MRT_TRACE=1 ./prog */
  S->trace = getenv("MRT_TRACE") != NULL;
#endif
  if (SUNContext_Create(NULL, &S->ctx) != 0) {
    free(S);
    fail(rep, MRT_ENOMEM, "%s", "could not create a SUNDIALS context");
    return NULL;
  }
  S->kin_off = calloc((size_t)P->n_phase + 1, sizeof(int));
  S->offn = calloc((size_t)P->n_phase + 1, sizeof(int));
  S->fact_par = calloc((size_t)P->n_param + 1, sizeof(double));
  S->end_d = calloc(2 * (size_t)P->n_phase, sizeof(double));
  S->end_h = calloc(2 * (size_t)P->n_phase, sizeof(double));
  if (!S->kin_off || !S->offn || !S->fact_par || !S->end_d || !S->end_h ||
      mrt_colloc_init(&S->C, S->P) != MRT_OK) {
    mrt_solver_free(S);
    fail(rep, MRT_ENOMEM, "%s", "out of memory creating the solver");
    return NULL;
  }
  /* the options' scheme, else the problem's, else lobatto3 */
  S->C.sch = mrt_scheme_get(opt->scheme ? opt->scheme : P->scheme);
  if (rep)
    memset(rep, 0, sizeof *rep);
  return S;
}

/* Phase lengths must be positive at the guess and at the solution: a
 * parameter set (--set) can make them zero or negative, and then every
 * integral output changes sign silently. */
static int check_lengths(mrt_solver *S, const double *x, mrt_report *rep) {
  mrt_colloc *C = &S->C;
  const mrt_problem *P = S->P;
  int k;
  mrt_colloc_bounds(C, x);
  for (k = 0; k < C->m; k++)
    if (!(C->len[k] > 0.0) || !isfinite(C->start[k])) {
      memset(rep, 0, sizeof *rep);
      rep->status = MRT_EINVAL;
      rep->row_kind = 1;
      rep->phase = k;
      rep->index = -1;
      rep->line = 0; /* named in the message: no equation has a residual */
      snprintf(rep->message, sizeof rep->message,
               "phase '%s' (spec line %d) runs from %s = %g over a length "
               "of %g: a phase must have a positive, finite length (check "
               "the parameters its bounds use)",
               P->phases[k].name ? P->phases[k].name : "?",
               P->phases[k].line, P->indep ? P->indep : "t", C->start[k],
               C->len[k]);
      return MRT_EINVAL;
    }
  return MRT_OK;
}

static int check_solution(const mrt_problem *P, const mrt_solution *s,
                          mrt_report *rep) {
  int k, p;
  if (!s || !s->off || !s->tau || !s->y ||
      s->n_state != P->n_state || s->n_phase != P->n_phase ||
      s->n_unknown != P->n_unknown || (P->n_unknown > 0 && !s->unk))
    return fail(rep, MRT_EUSAGE, "%s",
                "the guess does not match the problem's dimensions");
  if (s->off[0] != 0 || s->off[P->n_phase] != s->n_total)
    return fail(rep, MRT_EUSAGE, "%s", "the guess has a bad phase layout");
  for (k = 0; k < P->n_phase; k++) {
    if (s->off[k + 1] - s->off[k] < 2)
      return fail(rep, MRT_EUSAGE, "%s",
                  "every phase of the guess needs at least 2 nodes");
    if (s->tau[s->off[k]] != 0.0 || s->tau[s->off[k + 1] - 1] != 1.0)
      return fail(rep, MRT_EUSAGE, "%s",
                  "the guess mesh must run from tau=0 to tau=1 in every phase");
    for (p = s->off[k] + 1; p < s->off[k + 1]; p++)
      if (!(s->tau[p] > s->tau[p - 1]))
        return fail(rep, MRT_EUSAGE, "%s",
                    "the guess mesh is not strictly increasing");
  }
  return MRT_OK;
}

/* Store the converged x on the solver's mesh into sol. */
static int store(mrt_solver *S, const double *par, mrt_solution *sol,
                 const mrt_stats *st) {
  mrt_colloc *C = &S->C;
  const int n = C->n, nu = C->nu, m = C->m, N = C->N;
  int k, p;
  if (sol->n_total != N) {
    double *tau = malloc(sizeof(double) * (size_t)N);
    double *t = malloc(sizeof(double) * (size_t)N);
    double *y = malloc(sizeof(double) * (size_t)N * n);
    if (!tau || !t || !y) {
      free(tau);
      free(t);
      free(y);
      return MRT_ENOMEM;
    }
    free(sol->tau);
    free(sol->t);
    free(sol->y);
    sol->tau = tau;
    sol->t = t;
    sol->y = y;
    sol->n_total = N;
  }
  if (!sol->out && sol->n_output >= 0) {
    sol->out = calloc(sol->n_output ? (size_t)sol->n_output : 1, sizeof(double));
    if (!sol->out)
      return MRT_ENOMEM;
  }
  memcpy(sol->off, C->off, sizeof(int) * (size_t)(m + 1));
  memcpy(sol->tau, C->tau, sizeof(double) * (size_t)N);
  memcpy(sol->y, S->xw, sizeof(double) * (size_t)N * n);
  if (nu)
    memcpy(sol->unk, S->xw + (size_t)N * n, sizeof(double) * (size_t)nu);
  mrt_colloc_bounds(C, S->xw); /* par is C->par */
  for (k = 0; k < m; k++)
    for (p = C->off[k]; p < C->off[k + 1]; p++)
      sol->t[p] = C->start[k] + C->len[k] * C->tau[p];
  sol->stats = *st;
  {
    /* mirk6's rhs at the nodes and stages from the last residual's cache
     * where it is of this point (outputs.c) */
    const double *fn = NULL, *sg = NULL, *sl = NULL;
    const double *op = C->W ? C->bpar : par, *ou = C->W ? C->bunk : sol->unk;
    if (!op || !mrt_colloc_stage_cache(C, S->xw, op, ou, &fn, &sg, &sl))
      fn = sg = sl = NULL;
    if (C->W) { /* the outputs of the problem's own vectors */
      mrt_solution b = *sol;
      b.unk = C->bunk;
      return mrt_outputs_cached(S->P, C->bpar, &b, fn, sg, sl);
    }
    return mrt_outputs_cached(S->P, par, sol, fn, sg, sl);
  }
}

int mrt_solver_set_view(mrt_solver *S, const mrt_view *W, mrt_report *rep) {
  if (mrt_colloc_set_view(&S->C, W))
    return fail(rep, MRT_EINVAL, "%s",
                "a stage frees parameters, which needs the problem's "
                "parameter Jacobians (rhs_pjac, bc_pjac, bounds_pjac; memc "
                "emits them): regenerate the program with this memc");
  return MRT_OK;
}

int mrt_solve(mrt_solver *S, const double *par, mrt_solution *sol,
              mrt_report *rep) {
  mrt_report dummy;
  mrt_colloc *C;
  mrt_stats st;
  int n, nu, pass, status, N, iters = 0;
  double t0 = mrt_now();
  if (!rep)
    rep = &dummy;
  memset(rep, 0, sizeof *rep);
  if (!S)
    return fail(rep, MRT_EUSAGE, "%s", "no solver");
  if ((status = check_solution(S->P, sol, rep)))
    return status;
  if (!par)
    par = S->P->param_default;
  if (sol->n_total > S->opt.max_nodes) {
    memset(rep, 0, sizeof *rep);
    rep->status = MRT_EMAXNODES;
    snprintf(rep->message, sizeof rep->message,
             "the guess has %d mesh nodes, more than max_nodes = %d",
             sol->n_total, S->opt.max_nodes);
    return MRT_EMAXNODES;
  }
  C = &S->C;
  S->fact_ok = 0;
  if (S->arc) { /* bordered: par[cpar] is the last unknown */
    memcpy(C->parw, par, sizeof(double) * (size_t)C->n_param);
    C->par = C->parw;
  } else {
    C->par = par;
  }
  n = C->n;
  nu = C->nu;
  memset(&st, 0, sizeof st);
  st.scheme = C->sch == mrt_scheme_mirk6() ? MRT_SCHEME_MIRK6
                                           : MRT_SCHEME_LOBATTO3;
  C->rhs_evals = C->jac_evals = 0;
  N = sol->n_total;
  if (mrt_mesh_grow(S, N) || mrt_colloc_set_mesh(C, sol->off, sol->tau))
    return fail(rep, MRT_ENOMEM, "%s", "out of memory");
  memcpy(S->xw, sol->y, sizeof(double) * (size_t)N * n);
  if (nu)
    memcpy(S->xw + (size_t)N * n, sol->unk, sizeof(double) * (size_t)nu);
  if (S->arc) {
    S->xw[(size_t)N * n + nu] = par[C->cpar];
    mrt_arc_fill(C, S->arc);
  }
  if ((status = check_lengths(S, S->xw, rep)))
    return status;
  S->ends_pass = 0;
  for (pass = 1;; pass++) {
    double maxres = 0.0, refine;
    int i, Nn, nint;
    status = mrt_newton_run(S, S->xw, &iters, rep);
    st.newton_iters += iters;
    S->cnt_newton += iters;
    S->cnt_pass++;
    st.mesh_passes = pass;
    if (status)
      break;
    nint = C->N - C->m;
    C->bad.kind = 0;
    S->cnt_defect++;
    if (mrt_colloc_defects(C, S->xw, S->opt.rtol, S->opt.atol, S->defect)) {
      mrt_newton_report_bad(S, rep, " (estimating the residual)");
      status = MRT_ENAN;
      break;
    }
    for (i = 0; i < nint; i++)
      if (S->defect[i] > maxres)
        maxres = S->defect[i];
    st.max_residual = maxres;
    st.nodes = C->N;
#ifdef MRT_SOLVE_TRACE
    if (S->trace) {
      int nbad = 0, worst = 0;
      for (i = 0; i < nint; i++) {
        if (S->defect[i] > S->opt.rtol)
          nbad++;
        if (S->defect[i] > S->defect[worst])
          worst = i;
      }
      fprintf(stderr, "trace pass %d N=%d maxres=%.3g over=%d worst=%d\n", pass,
              C->N, maxres, nbad, worst);
      for (i = 0; i < nint; i++)
        if (S->defect[i] > S->opt.rtol)
          fprintf(stderr, "   over i=%d tau=%.5f h=%.2e d=%.3g nb %.3g %.3g\n", i,
                  C->tau[i], C->tau[i + 1] - C->tau[i], S->defect[i],
                  i > 0 ? S->defect[i - 1] : 0.0,
                  i + 1 < nint ? S->defect[i + 1] : 0.0);
    }
#endif
    if (S->opt.fixed_mesh || maxres <= S->opt.rtol)
      break;
    if (pass >= S->opt.max_mesh_passes) {
      memset(rep, 0, sizeof *rep);
      rep->status = status = MRT_ENOCONV;
      snprintf(rep->message, sizeof rep->message,
               "mesh refinement did not reach rtol = %g in %d passes "
               "(max residual %.3g on %d nodes)",
               S->opt.rtol, pass, maxres, C->N);
      break;
    }
    refine = S->opt.rtol;
    Nn = mrt_mesh_plan(S, pass, refine);
    if (Nn > S->opt.max_nodes) {
      int worst = 0, k;
      for (i = 0; i < nint; i++)
        if (S->defect[i] > S->defect[worst])
          worst = i;
      for (k = 0; k < C->m - 1 && worst >= C->off[k + 1] - (k + 1); k++)
        ;
      memset(rep, 0, sizeof *rep);
      rep->status = status = MRT_EMAXNODES;
      rep->phase = k;
      rep->t = C->start[k] + C->len[k] * C->tau[worst + k];
      rep->value = maxres;
      snprintf(rep->message, sizeof rep->message,
               "the mesh would need %d nodes, more than max_nodes = %d "
               "(max residual %.3g > rtol %g, worst near %s=%.6g in phase "
               "'%s'); raise --max-nodes or loosen --tol",
               Nn, S->opt.max_nodes, maxres, S->opt.rtol,
               S->P->indep ? S->P->indep : "t", rep->t,
               S->P->phases[k].name ? S->P->phases[k].name : "?");
      break;
    }
    if (mrt_mesh_grow(S, Nn)) {
      status = fail(rep, MRT_ENOMEM, "%s", "out of memory");
      break;
    }
    mrt_mesh_build(S, S->xw, pass, refine);
    if (mrt_colloc_set_mesh(C, S->offn, S->tn)) {
      status = fail(rep, MRT_ENOMEM, "%s", "out of memory");
      break;
    }
    memcpy(S->xw, S->xn, sizeof(double) * ((size_t)C->NX));
    if (S->arc)
      mrt_arc_fill(C, S->arc);
  }
  if (status == MRT_OK)
    status = check_lengths(S, S->xw, rep);
  if (status == MRT_OK) {
    if (S->arc)
      C->parw[C->cpar] = S->xw[(size_t)C->N * n + nu];
    /* KINSOL's last factorization is of the Jacobian at the previous
     * iterate, which a converged Newton run leaves within roundoff of the
     * solution; only refactor when Newton took no step at all. */
    /* the factors stand for the solution's if Newton made them in its last
     * run at one of its last iterates (as KINSOL's every-second-iteration
     * Jacobian did) or at a point within 1e-3 (relative) of it */
    const int near = S->factored && (S->fact_age <= 2 || S->fact_dist <= 1e-3);
    st.det_sign = S->keep_fact ? 0 : mrt_newton_det_sign(S, S->xw, !near);
    /* keep_fact: the tangent then solves with this solve's factors */
    if ((S->keep_fact ? near : st.det_sign != 0) && C->n_param > 0) {
      memcpy(S->fact_par, C->par, sizeof(double) * (size_t)C->n_param);
      S->fact_ok = 1;
    }
    st.rhs_evals = (int)C->rhs_evals;
    st.jac_evals = (int)C->jac_evals;
    st.seconds = mrt_now() - t0;
    status = store(S, C->par, sol, &st);
    if (status)
      fail(rep, status, "%s",
           status == MRT_ENOMEM ? "out of memory storing the solution"
                                : "computing the outputs failed");
  } else {
    sol->stats = st;
    sol->stats.seconds = mrt_now() - t0;
    sol->stats.nodes = C->N;
  }
  rep->status = status;
  S->cnt_solve++;
#ifdef MRT_SOLVE_TRACE
  if (S->trace)
    fprintf(stderr, "trace solve p=%.6g st=%d passes=%d its=%d nodes=%d "
            "maxres=%.3g | tot jac=%ld fact=%ld res=%ld def=%ld pass=%ld "
            "newton=%ld solves=%ld\n",
            S->arc ? C->parw[C->cpar] : 0.0, status, st.mesh_passes,
            st.newton_iters, C->N, st.max_residual, S->cnt_jac, S->cnt_fact,
            S->cnt_res, S->cnt_defect, S->cnt_pass, S->cnt_newton,
            S->cnt_solve);
#endif
  return status;
}

/* Is C on sol's mesh (the same phases, node counts and tau values)? */
static int colloc_on(const mrt_colloc *C, const mrt_solution *sol) {
  const int N = sol->n_total;
  return C->N == N && C->m == sol->n_phase && C->tau &&
         memcmp(C->off, sol->off, sizeof(int) * (size_t)(C->m + 1)) == 0 &&
         memcmp(C->tau, sol->tau, sizeof(double) * (size_t)N) == 0;
}

/* ------------------------------------------------------------------ */
/* The bordered system (continuation)                                   */
/* ------------------------------------------------------------------ */

const double *mrt_solver_defects(const mrt_solver *S, int *nint) {
  *nint = S->C.N - S->C.m;
  return S->defect;
}

static int premesh(mrt_solver *S, const double *par, mrt_solution *sol,
                   const double *pred, int min_drop) {
  mrt_colloc *C = &S->C;
  const int n = C->n, nu = C->nu, m = C->m, N = sol->n_total;
  int Nn, k, p, Ne = -1;
  double *tau, *t, *y;
  const double target = MRT_COARSEN_TARGET * S->opt.rtol;
  /* coarsening: only to at most N - min_drop nodes; the count is kept
   * for below */
  if (S->opt.fixed_mesh ||
      (min_drop > 0 &&
       N - (Ne = mrt_mesh_equi(S, sol->off, sol->tau, pred, target, 0)) <
           min_drop))
    return 0;
  /* the pass needs C on sol's nodes only (the rhs there, the
   * interpolant): when C has them already its pattern stays as it is --
   * built for the last solve's border, which the next bordered solve
   * keeps (a pattern for no border made here was rebuilt there) */
  if (mrt_mesh_grow(S, N) ||
      (!colloc_on(C, sol) && mrt_colloc_set_mesh(C, sol->off, sol->tau)))
    return -1;
  C->par = par;
  memcpy(S->xw, sol->y, sizeof(double) * (size_t)N * n);
  if (nu)
    memcpy(S->xw + (size_t)N * n, sol->unk, sizeof(double) * (size_t)nu);
  memcpy(S->defect, pred, sizeof(double) * (size_t)(N - m));
  S->ends_pass = 0;
  /* (S->defect is pred: the count above) */
  Nn = min_drop > 0 ? Ne : mrt_mesh_plan(S, 1, S->opt.rtol);
  if (Nn > S->opt.max_nodes || mrt_mesh_grow(S, Nn))
    return 0;
  C->bad.kind = 0;
  S->xlast_ok = 0;
  if (mrt_colloc_nodes(C, S->xw, 0))
    return 0;
  if (min_drop > 0) {
    mrt_mesh_equi(S, sol->off, sol->tau, S->defect, target, 1);
    mrt_mesh_carry(S, S->xw);
  } else
    mrt_mesh_build(S, S->xw, 1, S->opt.rtol);
  if (Nn == N && memcmp(S->tn, sol->tau, sizeof(double) * (size_t)N) == 0)
    return 0;
  tau = malloc(sizeof(double) * (size_t)Nn);
  t = malloc(sizeof(double) * (size_t)Nn);
  y = malloc(sizeof(double) * (size_t)Nn * n);
  if (!tau || !t || !y) {
    free(tau), free(t), free(y);
    return -1;
  }
  memcpy(tau, S->tn, sizeof(double) * (size_t)Nn);
  memcpy(y, S->xn, sizeof(double) * (size_t)Nn * n);
  memcpy(sol->off, S->offn, sizeof(int) * (size_t)(m + 1));
  mrt_colloc_bounds(C, S->xw);
  for (k = 0; k < m; k++)
    for (p = S->offn[k]; p < S->offn[k + 1]; p++)
      t[p] = C->start[k] + C->len[k] * tau[p];
  free(sol->tau), free(sol->t), free(sol->y);
  sol->tau = tau, sol->t = t, sol->y = y;
  sol->n_total = Nn;
  return 1;
}

int mrt_solver_premesh(mrt_solver *S, const double *par, mrt_solution *sol,
                       const double *pred, int min_drop) {
  int st;
  S->merge_floor = min_drop > 0 ? MRT_COARSEN_FLOOR * S->opt.rtol : 0.0;
  st = premesh(S, par, sol, pred, min_drop);
  S->merge_floor = 0.0;
  return st;
}

/* s without the nodes flagged in drop [s->n_total], in place (the kept
 * nodes' values exactly as they were; the arrays keep their size). */
static void drop_nodes(mrt_solution *s, const unsigned char *drop) {
  const int n = s->n_state, m = s->n_phase;
  int k, p, q = 0, lo = 0;
  for (k = 0; k < m; k++) {
    for (p = lo; p < s->off[k + 1]; p++) {
      if (drop[p])
        continue;
      s->tau[q] = s->tau[p];
      s->t[q] = s->t[p];
      memmove(s->y + (size_t)q * n, s->y + (size_t)p * n,
              sizeof(double) * (size_t)n);
      q++;
    }
    lo = s->off[k + 1];
    s->off[k + 1] = q;
  }
  s->n_total = q;
}

int mrt_solver_coarsen(mrt_solver *S, mrt_solution *sol, mrt_solution *tan,
                       int min_drop) {
  const mrt_colloc *C = &S->C;
  const int N = sol->n_total;
  int cnt;
  if (S->opt.fixed_mesh || !colloc_on(C, sol) || (tan && tan->n_total != N))
    return 0;
  S->merge_floor = MRT_COARSEN_FLOOR * S->opt.rtol;
  cnt = mrt_mesh_merges(S, sol->off, sol->tau, S->defect, S->gr);
  S->merge_floor = 0.0;
  if (cnt < (min_drop > 1 ? min_drop : 1))
    return 0;
  if (tan)
    drop_nodes(tan, S->gr);
  drop_nodes(sol, S->gr);
  return 1;
}

/* v [n per node] given on the nodes otau of one phase (no), at tau: the
 * cubic through the four nearest nodes (fewer where the phase has
 * fewer), into out [n]. */
static void lagrange_at(const double *otau, const double *v, int no, int n,
                        double tau, double *out) {
  int lo = 0, hi = no - 1, a, b, i, j, q;
  while (hi - lo > 1) {
    int mid = (lo + hi) / 2;
    if (otau[mid] <= tau)
      lo = mid;
    else
      hi = mid;
  }
  a = lo - 1 < 0 ? 0 : lo - 1;
  b = a + 3 > no - 1 ? no - 1 : a + 3;
  if (b - a < 3 && a > 0)
    a = b - 3 < 0 ? 0 : b - 3;
  for (j = 0; j < n; j++)
    out[j] = 0.0;
  for (i = a; i <= b; i++) {
    double w = 1.0;
    if (otau[i] == tau) { /* a node: its value exactly */
      for (j = 0; j < n; j++)
        out[j] = v[(size_t)i * n + j];
      return;
    }
    for (q = a; q <= b; q++)
      if (q != i)
        w *= (tau - otau[q]) / (otau[i] - otau[q]);
    for (j = 0; j < n; j++)
      out[j] += w * v[(size_t)i * n + j];
  }
}

int mrt_solver_refine(mrt_solver *S, const double *par, mrt_solution *sol,
                      mrt_solution *tan, double thr) {
  const mrt_colloc *C = &S->C;
  const int N = sol->n_total, m = C->m, n = C->n;
  int i, k, p, add = 0, st;
  double *pred, *otau, *oy;
  int *ooff;
  if (S->opt.fixed_mesh || !tan || tan->n_total != N || !colloc_on(C, sol))
    return 0;
  for (i = 0; i < N - m; i++)
    if (S->defect[i] > thr * S->opt.rtol)
      add++;
  if (!add || N + add > S->opt.max_nodes)
    return 0;
  pred = malloc(sizeof(double) * (size_t)(N - m));
  otau = malloc(sizeof(double) * (size_t)N);
  oy = malloc(sizeof(double) * (size_t)N * n);
  ooff = malloc(sizeof(int) * (size_t)(m + 1));
  if (!pred || !otau || !oy || !ooff) {
    free(pred), free(otau), free(oy), free(ooff);
    return -1;
  }
  for (i = 0; i < N - m; i++) /* one node each, nothing merged */
    pred[i] = S->defect[i] > thr * S->opt.rtol ? 1.0001 * S->opt.rtol : 0.0;
  memcpy(otau, sol->tau, sizeof(double) * (size_t)N);
  memcpy(oy, tan->y, sizeof(double) * (size_t)N * n);
  memcpy(ooff, sol->off, sizeof(int) * (size_t)(m + 1));
  S->merge_floor = HUGE_VAL;
  st = premesh(S, par, sol, pred, 0);
  S->merge_floor = 0.0;
  if (st == 1) { /* the tangent onto the new mesh */
    mrt_solution nt;
    memset(&nt, 0, sizeof nt);
    if (mrt_solution_copy(&nt, sol)) {
      st = -1;
    } else {
      for (k = 0; k < m; k++)
        for (p = sol->off[k]; p < sol->off[k + 1]; p++)
          lagrange_at(otau + ooff[k], oy + (size_t)ooff[k] * n,
                      ooff[k + 1] - ooff[k], n, sol->tau[p],
                      nt.y + (size_t)p * n);
      if (tan->n_unknown)
        memcpy(nt.unk, tan->unk, sizeof(double) * (size_t)tan->n_unknown);
      mrt_solution_free(tan);
      *tan = nt;
    }
  }
  free(pred), free(otau), free(oy), free(ooff);
  return st;
}

void mrt_solver_keep_factors(mrt_solver *S, int on) {
  S->keep_fact = on ? 1 : 0;
  if (!on)
    S->lfact = 0;
}

int mrt_has_pjac(const mrt_problem *P) {
  return P->rhs_pjac && P->bc_pjac && P->bounds_pjac;
}

static int border_fail(mrt_report *rep) {
  return fail(rep, MRT_EINVAL, "%s",
              "continuation needs the problem's parameter Jacobians "
              "(rhs_pjac, bc_pjac, bounds_pjac; memc emits them from ABI "
              "version 2 on): regenerate the program with this memc");
}

int mrt_solve_arc(mrt_solver *S, double *par, mrt_solution *sol,
                  const mrt_arc *A, mrt_report *rep) {
  int st;
  if (mrt_colloc_set_border(&S->C, A->param))
    return border_fail(rep);
  S->arc = A;
  st = mrt_solve(S, par, sol, rep);
  if (st == MRT_OK)
    par[A->param] = S->C.parw[A->param];
  S->arc = NULL;
  mrt_colloc_set_border(&S->C, -1);
  return st;
}

int mrt_solver_bordered(mrt_solver *S, const double *par,
                        const mrt_solution *sol, const mrt_arc *A, int null,
                        mrt_solution *tan, double *tan_p, int *det,
                        mrt_report *rep) {
  mrt_colloc *C = &S->C;
  const int n = C->n, nu = C->nu;
  double *x;
  const double *v;
  int N = sol->n_total, st = MRT_OK, i, reuse;
  mrt_report dummy;
  if (!rep)
    rep = &dummy;
  memset(rep, 0, sizeof *rep);
  *det = 0;
  if (mrt_colloc_set_border(C, A->param))
    return border_fail(rep);
  memcpy(C->parw, par, sizeof(double) * (size_t)C->n_param);
  C->par = C->parw;
  S->arc = A;
  /* the factorization of the last solve serves if it was of this very
   * system: same mesh, parameters and border row (checked below) */
  reuse = !null && S->fact_ok && C->pattern_next == 1 && colloc_on(C, sol);
  if (reuse)
    for (i = 0; i < C->n_param; i++)
      if (i != A->param && memcmp(&par[i], &S->fact_par[i], sizeof(double)))
        reuse = 0;
  if (mrt_mesh_grow(S, N) || mrt_colloc_set_mesh(C, sol->off, sol->tau) ||
      mrt_newton_setup(S)) {
    st = fail(rep, MRT_ENOMEM, "%s", "out of memory");
    goto out;
  }
  if (reuse) /* the border row of the factorization */
    memcpy(S->xn, C->arc_w, sizeof(double) * (size_t)C->NX);
  mrt_arc_fill(C, A);
  if (reuse && (!S->fact_ok ||
                memcmp(S->xn, C->arc_w, sizeof(double) * (size_t)C->NX)))
    reuse = 0;
  x = S->xw;
  memcpy(x, sol->y, sizeof(double) * (size_t)N * n);
  if (nu)
    memcpy(x + (size_t)N * n, sol->unk, sizeof(double) * (size_t)nu);
  x[(size_t)N * n + nu] = par[A->param];
  /* reuse: keep_fact's factors are of an iterate of the last solve
   * (solve with them as they are), otherwise of its last iterate (refine
   * against the Jacobian at x) */
  if ((st = mrt_newton_bordered(S, x, null,
                                reuse ? (S->keep_fact ? 2 : 1) : 0, &v,
                                rep)))
    goto out;
  *det = mrt_newton_det_sign(S, x, 0);
  if (!mrt_solution_same_mesh(tan, sol) || tan->n_unknown != nu) {
    mrt_solution_free(tan);
    if (mrt_solution_copy(tan, sol)) {
      st = fail(rep, MRT_ENOMEM, "%s", "out of memory");
      goto out;
    }
  }
  memcpy(tan->y, v, sizeof(double) * (size_t)N * n);
  if (nu)
    memcpy(tan->unk, v + (size_t)N * n, sizeof(double) * (size_t)nu);
  *tan_p = v[(size_t)N * n + nu];
out:
  S->arc = NULL;
  mrt_colloc_set_border(C, -1);
  return st;
}
