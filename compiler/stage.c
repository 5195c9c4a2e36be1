/*
 * stage.c -- a preparation stage (`stage` in a spec): the checked model
 * with some parameters freed (solved for, as extra unknowns) and as many
 * unknowns fixed (held at a constant, as extra parameters).  The
 * conditions stay the same, so the counts balance; every expression is the
 * main model's with the variables renumbered (dag_subst), and the stage's
 * own sweep or continuation is checked like the spec's.
 */
#include "sema.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------ stages
 * A stage is the main model with some parameters freed (solved for, as
 * extra unknowns) and as many unknowns fixed (held at a constant, as extra
 * parameters); the conditions are the same, so the counts balance.  Its
 * expressions are the main model's with the variables renumbered. */

typedef struct StageMap {
  VarKind *pk, *uk; /* new kind of param i / unknown u */
  int *pi, *ui;     /* new index */
  bool for_init;    /* unknown initial values: a freed param is a number */
  const Model *m;
  Memc *cc;
} StageMap;

static Expr *stage_map(void *ctx, VarKind vk, int index) {
  StageMap *sm = ctx;
  if (vk == V_PARAM) {
    if (sm->for_init && sm->pk[index] == V_UNKNOWN)
      return dag_num(sm->cc, sm->m->params[index].value);
    return dag_var(sm->cc, sm->pk[index], sm->pi[index]);
  }
  if (vk == V_UNKNOWN)
    return dag_var(sm->cc, sm->uk[index], sm->ui[index]);
  return NULL;
}

static Expr *restage(StageMap *sm, Expr *e) {
  return e ? dag_subst(sm->cc, e, stage_map, sm) : NULL;
}

Model *stage_make(Sema *S, const Model *m, Stmt *st) {
  int n_param = m->n_param, nu = m->n_unknown;
  int *free_of = arena_alloc(((size_t)n_param + 1) * sizeof *free_of); /* 1+pos */
  int *fix_of = arena_alloc(((size_t)nu + 1) * sizeof *fix_of);
  double *fix_val = arena_alloc(((size_t)nu + 1) * sizeof *fix_val);
  int e0 = diag_errors(S->cc);
  int n_free = 0, n_fix = 0;
  for (int i = 0; i < st->except.len; i++) {
    Node *x = st->except.data[i];
    Name *nm = lower_lookup(S, x->name);
    if (!nm || nm->kind != K_PARAM) {
      err(S, x->loc, nm && nm->kind == K_UNKNOWN
                         ? "it is solved for already"
                         : "a stage frees parameters (solves for them)",
          nm ? "cannot free '%s': it is %s, not a parameter"
             : "cannot free '%s': no such parameter", x->name,
          nm ? lower_a_kind(nm->kind) : "");
      continue;
    }
    if (free_of[nm->index]) {
      err(S, x->loc, NULL, "'%s' is freed twice", x->name);
      continue;
    }
    free_of[nm->index] = ++n_free;
  }
  for (int i = 0; i < st->fixes.len; i++) {
    Stmt *f = st->fixes.data[i];
    Name *nm = lower_lookup(S, f->name);
    if (!nm || nm->kind != K_UNKNOWN) {
      err(S, f->name_loc, nm && nm->kind == K_PARAM
                              ? "it is fixed already; set its value with "
                                "the sweep or the command line"
                              : "a stage fixes unknowns (holds them constant)",
          nm ? "cannot fix '%s': it is %s, not an unknown"
             : "cannot fix '%s': no such unknown", f->name,
          nm ? lower_a_kind(nm->kind) : "");
      continue;
    }
    if (fix_of[nm->index]) {
      err(S, f->name_loc, NULL, "'%s' is fixed twice", f->name);
      continue;
    }
    double v = 0;
    if (!lower_const_eval(S, f->value, &v,
                    arena_printf("the value of fixed '%s'", f->name)))
      continue;
    fix_of[nm->index] = ++n_fix;
    fix_val[nm->index] = v;
  }
  if (diag_errors(S->cc) > e0)
    return NULL;
  if (n_free != n_fix) {
    diag_error(S->cc, st->name_loc, "the conditions stay the same, so each freed "
               "parameter needs a fixed unknown and vice versa",
               "stage '%s' frees %s but fixes %s", st->name,
               lower_plural(n_free, "parameter"), lower_plural(n_fix, "unknown"));
    return NULL;
  }
  /* new numbering: kept params, then fixed unknowns; kept unknowns, then
   * freed params (each in declaration order) */
  StageMap sm = {0};
  sm.cc = S->cc;
  sm.m = m;
  ALLOC(sm.pk, n_param);
  ALLOC(sm.pi, n_param);
  ALLOC(sm.uk, nu);
  ALLOC(sm.ui, nu);
  Model *pm = arena_alloc(sizeof *pm);
  *pm = *m;
  pm->prep = NULL;
  pm->stage_name = st->name;
  ALLOC(pm->params, n_param);
  ALLOC(pm->unknowns, nu);
  int kp = 0, ku = 0;
  for (int i = 0; i < n_param; i++)
    if (!free_of[i]) {
      sm.pk[i] = V_PARAM;
      sm.pi[i] = kp;
      pm->params[kp++] = m->params[i];
    }
  for (int u = 0; u < nu; u++)
    if (fix_of[u]) {
      sm.uk[u] = V_PARAM;
      sm.ui[u] = kp;
      Sym y = m->unknowns[u];
      y.value = fix_val[u];
      y.init = NULL;
      pm->params[kp++] = y;
    }
  for (int u = 0; u < nu; u++)
    if (!fix_of[u]) {
      sm.uk[u] = V_UNKNOWN;
      sm.ui[u] = ku;
      pm->unknowns[ku++] = m->unknowns[u];
    }
  for (int i = 0; i < n_param; i++)
    if (free_of[i]) {
      sm.pk[i] = V_UNKNOWN;
      sm.pi[i] = ku;
      Sym y = m->params[i];
      y.init = dag_num(S->cc, y.value);
      pm->unknowns[ku++] = y;
    }
  sm.for_init = true;
  for (int u = 0; u < ku; u++)
    pm->unknowns[u].init = restage(&sm, pm->unknowns[u].init);
  sm.for_init = false;
  int mn = m->n_phase * m->n_state;
  ALLOC(pm->phases, m->n_phase);
  for (int k = 0; k < m->n_phase; k++) {
    pm->phases[k] = m->phases[k];
    pm->phases[k].start = restage(&sm, m->phases[k].start);
    pm->phases[k].len = restage(&sm, m->phases[k].len);
  }
  ALLOC(pm->rhs, mn);
  ALLOC(pm->guess, mn);
  for (int i = 0; i < mn; i++) {
    pm->rhs[i] = restage(&sm, m->rhs[i]);
    pm->guess[i] = restage(&sm, m->guess[i]);
  }
  ALLOC(pm->conds, m->n_cond);
  for (int i = 0; i < m->n_cond; i++) {
    pm->conds[i] = m->conds[i];
    pm->conds[i].g = restage(&sm, m->conds[i].g);
  }
  ALLOC(pm->oexpr, m->n_oexpr);
  for (int i = 0; i < m->n_oexpr; i++)
    pm->oexpr[i] = restage(&sm, m->oexpr[i]);
  ALLOC(pm->outputs, m->n_output);
  for (int i = 0; i < m->n_output; i++) {
    pm->outputs[i] = m->outputs[i];
    pm->outputs[i].value = restage(&sm, m->outputs[i].value);
  }
  /* a freed parameter that nothing depends on cannot be solved for */
  for (int i = 0; i < n_param; i++) {
    if (!free_of[i])
      continue;
    int u = sm.pi[i];
    bool used = false;
    for (int j = 0; j < mn && !used; j++)
      used = dag_depends(S->cc, pm->rhs[j], V_UNKNOWN, u);
    for (int k = 0; k < pm->n_phase && !used; k++)
      used = dag_depends(S->cc, pm->phases[k].start, V_UNKNOWN, u) ||
             dag_depends(S->cc, pm->phases[k].len, V_UNKNOWN, u);
    for (int j = 0; j < pm->n_cond && !used; j++)
      used = dag_depends(S->cc, pm->conds[j].g, V_UNKNOWN, u);
    if (!used)
      diag_error(S->cc, st->name_loc, "free a parameter that an ODE, condition or "
                 "bound uses", "stage '%s' frees '%s', which no ODE, "
                 "condition or phase bound uses", st->name, m->params[i].name);
  }
  pm->sweep_param = -1;
  pm->cont = (Cont){0}; /* *pm = *m copied the main problem's */
  if (st->n_unit > 1)
    diag_error(S->cc, st->name_loc, NULL, "stage '%s' has %d sweeps; one is allowed",
               st->name, st->n_unit);
  if (st->n_cont > 1)
    diag_error(S->cc, st->name_loc, "give the stage one continue",
               "stage '%s' has %d continues; one is allowed", st->name,
               st->n_cont);
  if (st->cont && st->sweep)
    diag_error(S->cc, st->cont->loc, arena_printf("keep either the sweep (line %d) "
                                           "or the continue",
                                           st->sweep->loc.line),
               "stage '%s' has a sweep and a continue; a stage has one or "
               "the other", st->name);
  else if (st->cont) {
    int p = -1;
    for (int i = 0; i < kp; i++)
      if (!strcmp(pm->params[i].name, st->cont->name))
        p = i;
    Cont c;
    if (p < 0)
      check_not_a_param(S, st->cont, st->name);
    else if (check_cont_values(S, st->cont, &c)) {
      c.on = true;
      c.param = p;
      c.line = st->cont->loc.line;
      pm->cont = c;
    }
  }
  Stmt *sw = st->sweep;
  if (sw) {
    int p = -1;
    for (int i = 0; i < kp; i++)
      if (!strcmp(pm->params[i].name, sw->name))
        p = i;
    if (p < 0) {
      Name *nm = lower_lookup(S, sw->name);
      diag_error(S->cc, sw->name_loc,
                 nm && nm->kind == K_PARAM ? "it is freed in this stage"
                                           : "only parameters (and unknowns "
                                             "fixed by the stage) sweep",
                 "stage '%s' cannot sweep '%s'", st->name, sw->name);
    } else {
      double lo = NAN, hi = 0; /* no `from`: see check_sweep */
      int steps = 0;
      bool ok = !sw->lo || lower_const_eval(S, sw->lo, &lo, "the start of a sweep");
      ok &= lower_const_eval(S, sw->hi, &hi, "the end of a sweep");
      ok &= lower_const_int(S, sw->value, 1, MAX_STEPS, &steps,
                      "the step count of a sweep");
      if (ok && lo == hi) {
        err(S, sw->loc, "a sweep needs from != to",
            "the sweep of '%s' goes from %g to %g", sw->name, lo, hi);
        ok = false;
      }
      if (ok) {
        pm->sweep_param = p;
        pm->sweep_from = lo;
        pm->sweep_to = hi;
        pm->sweep_steps = steps;
      }
    }
  }
  pm->n_param = kp;
  pm->n_unknown = ku;
  return pm;
}

