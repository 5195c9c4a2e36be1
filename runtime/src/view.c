/*
 * view.c -- the free-parameter map: a problem as a stage sees it.
 *
 * Design (AUTO's ICP): a stage (mrt_stage in memrt_abi.h) solves the ONE
 * problem with some parameters freed (solved for) in place of as many
 * unknowns, which it holds fixed.  Its view renumbers nothing in the
 * problem's kernels; it only says where every value of a run lives:
 *   view parameters  = the kept parameters (declaration order), then the
 *                      fixed unknowns (declaration order), at their values;
 *   view unknowns    = the kept unknowns, then the freed parameters.
 * Both counts equal the problem's (n_param, n_unknown), so every vector a
 * run holds has the problem's sizes.  A reference `ref` names a value of
 * the problem: ref >= 0 the parameter ref, ref < 0 the unknown -1-ref.
 *
 * The collocation system (colloc.c) takes the columns of the view's
 * unknowns from the problem's Jacobians (a freed parameter's from the
 * parameter Jacobians rhs_pjac, bc_pjac, bounds_pjac, the continuation
 * border's likewise), and every callback of the problem is called with
 * the problem's own vectors, rebuilt by mrt_view_base.  The view's
 * mrt_problem `V` is a copy of the problem with the view's name tables and
 * defaults: the run's numbering, for messages and the output files; its
 * callbacks are never called with view vectors (the solver, outputs and
 * interpolation go through the view).
 */
#include "mrt_internal.h"

#include <stdlib.h>
#include <string.h>

static int ref_name(const mrt_problem *P, int ref, mrt_name *out) {
  if (ref >= 0)
    *out = P->params[ref];
  else
    *out = P->unknowns[-1 - ref];
  return 0;
}

int mrt_view_new(mrt_view *W, const mrt_problem *P, const mrt_stage *st,
                 char *err, size_t cap) {
  const int n_param = P->n_param, nu = P->n_unknown;
  int i, k, kp = 0, ku = 0;
  unsigned char *freed, *fixed;
  double *fixv;
  memset(W, 0, sizeof *W);
  W->P = P;
  W->stage = st;
  if (st->n_free < 0 || st->n_free > n_param || st->n_free > nu ||
      (st->n_free > 0 && (!st->free_param || !st->fix_unknown ||
                          !st->fix_value))) {
    snprintf(err, cap, "its tables are inconsistent (%d freed parameters "
             "of %d, unknowns %d)", st->n_free, n_param, nu);
    return MRT_EINVAL;
  }
  W->pcol = malloc(sizeof(int) * (size_t)(n_param + 1));
  W->ucol = malloc(sizeof(int) * (size_t)(nu + 1));
  W->psrc = malloc(sizeof(int) * (size_t)(n_param + 1));
  W->usrc = malloc(sizeof(int) * (size_t)(nu + 1));
  W->names = malloc(sizeof(mrt_name) * (size_t)(n_param + nu + 1));
  W->pdef = malloc(sizeof(double) * (size_t)(n_param + 1));
  freed = calloc((size_t)(n_param + nu + 2), 1);
  fixv = calloc((size_t)(nu + 1), sizeof(double));
  if (!W->pcol || !W->ucol || !W->psrc || !W->usrc || !W->names ||
      !W->pdef || !freed || !fixv) {
    free(freed);
    free(fixv);
    mrt_view_free(W);
    snprintf(err, cap, "out of memory");
    return MRT_ENOMEM;
  }
  fixed = freed + n_param + 1;
  for (k = 0; k < st->n_free; k++) {
    int p = st->free_param[k], u = st->fix_unknown[k];
    if (p < 0 || p >= n_param || u < 0 || u >= nu || freed[p] || fixed[u]) {
      free(freed);
      free(fixv);
      mrt_view_free(W);
      snprintf(err, cap, "freed parameter %d / fixed unknown %d out of "
               "range or twice", p, u);
      return MRT_EINVAL;
    }
    freed[p] = fixed[u] = 1;
    fixv[u] = st->fix_value[k];
  }
  for (i = 0; i < n_param; i++)
    if (!freed[i]) {
      W->pcol[kp] = i;
      W->psrc[i] = kp;
      W->pdef[kp++] = P->param_default[i];
    }
  for (i = 0; i < nu; i++)
    if (fixed[i]) {
      W->pcol[kp] = -1 - i;
      W->usrc[i] = kp;
      W->pdef[kp++] = fixv[i];
    }
  for (i = 0; i < nu; i++)
    if (!fixed[i]) {
      W->ucol[ku] = -1 - i;
      W->usrc[i] = -1 - ku++;
    }
  for (i = 0; i < n_param; i++)
    if (freed[i]) {
      W->ucol[ku] = i;
      W->psrc[i] = -1 - ku++;
    }
  for (i = 0; i < n_param; i++)
    ref_name(P, W->pcol[i], &W->names[i]);
  for (i = 0; i < nu; i++)
    ref_name(P, W->ucol[i], &W->names[n_param + i]);
  free(freed);
  free(fixv);
  mrt_problem_defaults(P, &W->V);
  W->V.params = W->names;
  W->V.unknowns = W->names + n_param;
  W->V.param_default = W->pdef;
  W->V.n_stage = 0;
  W->V.stages = NULL;
  W->V.cont = NULL;
  W->V.sweep_steps = 0;
  return MRT_OK;
}

void mrt_view_free(mrt_view *W) {
  if (!W)
    return;
  free(W->pcol);
  free(W->ucol);
  free(W->psrc);
  free(W->usrc);
  free(W->names);
  free(W->pdef);
  memset(W, 0, sizeof *W);
}

int mrt_view_param(const mrt_view *W, int q) {
  const int n_param = W->P->n_param;
  if (q >= 0 && q < n_param)
    return W->psrc[q] >= 0 ? W->psrc[q] : -1;
  if (q >= n_param && q < n_param + W->stage->n_free)
    return W->usrc[W->stage->fix_unknown[q - n_param]];
  return -1;
}

void mrt_view_base(const mrt_view *W, const double *vpar, const double *vunk,
                   double *par, double *unk) {
  const int n_param = W->P->n_param, nu = W->P->n_unknown;
  int i;
  for (i = 0; i < n_param; i++)
    par[i] = W->psrc[i] >= 0 ? vpar[W->psrc[i]] : vunk[-1 - W->psrc[i]];
  for (i = 0; i < nu; i++)
    unk[i] = W->usrc[i] >= 0 ? vpar[W->usrc[i]] : vunk[-1 - W->usrc[i]];
}

void mrt_view_of(const mrt_view *W, const double *par, const double *unk,
                 double *vpar, double *vunk) {
  const int n_param = W->P->n_param, nu = W->P->n_unknown;
  int i;
  for (i = 0; i < n_param; i++)
    vpar[i] = W->pcol[i] >= 0 ? par[W->pcol[i]] : unk[-1 - W->pcol[i]];
  for (i = 0; i < nu; i++)
    vunk[i] = W->ucol[i] >= 0 ? par[W->ucol[i]] : unk[-1 - W->ucol[i]];
}

const double *mrt_view_sol(const mrt_view *W, const double *par,
                           const mrt_solution *s, mrt_solution *out,
                           double *work) {
  *out = *s;
  if (!W)
    return par;
  out->unk = work + W->P->n_param;
  mrt_view_base(W, par, s->unk, work, out->unk);
  return work;
}

int mrt_outputs_view(const mrt_problem *P, const mrt_view *W,
                     const double *par, mrt_solution *sol) {
  double *work;
  mrt_solution b;
  const double *bp;
  int st;
  if (!W)
    return mrt_outputs(P, par, sol);
  work = malloc(sizeof(double) * ((size_t)P->n_param + P->n_unknown + 1));
  if (!work)
    return MRT_ENOMEM;
  bp = mrt_view_sol(W, par, sol, &b, work);
  st = mrt_outputs(P, bp, &b); /* b.out is sol->out */
  free(work);
  return st;
}
