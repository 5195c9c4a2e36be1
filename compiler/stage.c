/*
 * stage.c -- a preparation stage (`stage` in a spec) as data, AUTO's ICP:
 * which parameters it frees (solves for), which unknowns it fixes in
 * their place and at what values, and its own sweep or continuation.  The
 * conditions stay the same, so the counts balance.  Nothing is copied or
 * renumbered: the stage runs over the model's one set of kernels, the
 * freed parameters' columns coming from the parameter Jacobians
 * (mrt_stage in memrt_abi.h; the runtime's view.c).  A stage parameter
 * (what its sweep or continue names) is a kept parameter, index p, or a
 * fixed unknown, index n_param + its position among the fixed unknowns.
 */
#include "sema.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The stage parameter named `name`: a kept parameter or a fixed unknown
 * (-1: neither). */
static int stage_param(const Model *m, const Stage *g, const bool *freed,
                       const char *name) {
  for (int i = 0; i < m->n_param; i++)
    if (!freed[i] && !strcmp(m->params[i].name, name))
      return i;
  for (int i = 0; i < g->n_free; i++)
    if (!strcmp(m->unknowns[g->fix_unknown[i]].name, name))
      return m->n_param + i;
  return -1;
}

/* A stage's sweep or continuation over one of the main problem's
 * parameters (p < n_param) ends at the main problem's value of it, so that
 * `--set` moves it (plan.c): a written end other than that parameter's
 * default would be silently replaced, so it is an error. */
static void check_stage_end(Sema *S, const Model *m, const Stmt *st, int p,
                            double to, Loc loc, const char *what) {
  if (p >= m->n_param || to == m->params[p].value)
    return;
  char num[32];
  dag_format_num(num, sizeof num, m->params[p].value);
  diag_error(S->cc, loc,
             arena_printf(&S->cc->arena,
                          "write 'to %s': a stage's %s over a parameter of "
                          "the main problem ends at the value the main run "
                          "starts from (its default, or --set)",
                          num, what),
             "stage '%s' runs '%s' to %g, but it would end at %s, the "
             "parameter's default",
             st->name, m->params[p].name, to, num);
}

bool stage_make(Sema *S, const Model *m, Stmt *st, Stage *g) {
  int n_param = m->n_param, nu = m->n_unknown;
  int *free_of = /* 1+pos */
      arena_alloc(&S->cc->arena, ((size_t)n_param + 1) * sizeof *free_of);
  int *fix_of = arena_alloc(&S->cc->arena, ((size_t)nu + 1) * sizeof *fix_of);
  double *fix_val =
      arena_alloc(&S->cc->arena, ((size_t)nu + 1) * sizeof *fix_val);
  int e0 = diag_errors(S->cc);
  int n_free = 0, n_fix = 0;
  memset(g, 0, sizeof *g);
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
    if (!lower_const_eval(
            S, f->value, &v,
            arena_printf(&S->cc->arena, "the value of fixed '%s'", f->name)))
      continue;
    fix_of[nm->index] = ++n_fix;
    fix_val[nm->index] = v;
  }
  if (diag_errors(S->cc) > e0)
    return false;
  if (n_free != n_fix) {
    diag_error(S->cc, st->name_loc,
               "the conditions stay the same, so each freed "
               "parameter needs a fixed unknown and vice versa",
               "stage '%s' frees %s but fixes %s", st->name,
               lower_plural(S, n_free, "parameter"),
               lower_plural(S, n_fix, "unknown"));
    return false;
  }
  /* the lists in declaration order (the runtime's view numbers the
   * stage's values in this order too) */
  g->name = st->name;
  g->doc = st->doc ? st->doc : "";
  g->line = st->loc.line;
  g->n_free = n_free;
  ALLOC(&S->cc->arena, g->free_param, n_free);
  ALLOC(&S->cc->arena, g->fix_unknown, n_free);
  ALLOC(&S->cc->arena, g->fix_value, n_free);
  bool *freed =
      arena_alloc(&S->cc->arena, ((size_t)n_param + 1) * sizeof *freed);
  for (int i = 0, k = 0; i < n_param; i++)
    if (free_of[i]) {
      freed[i] = true;
      g->free_param[k++] = i;
    }
  for (int u = 0, k = 0; u < nu; u++)
    if (fix_of[u]) {
      g->fix_unknown[k] = u;
      g->fix_value[k++] = fix_val[u];
    }
  /* a freed parameter that nothing depends on cannot be solved for */
  int mn = m->n_phase * m->n_state;
  for (int k = 0; k < n_free; k++) {
    int p = g->free_param[k];
    bool used = false;
    for (int j = 0; j < mn && !used; j++)
      used = dag_depends(S->cc, m->rhs[j], V_PARAM, p);
    for (int q = 0; q < m->n_phase && !used; q++)
      used = dag_depends(S->cc, m->phases[q].start, V_PARAM, p) ||
             dag_depends(S->cc, m->phases[q].len, V_PARAM, p);
    for (int j = 0; j < m->n_cond && !used; j++)
      used = dag_depends(S->cc, m->conds[j].g, V_PARAM, p);
    if (!used)
      diag_error(S->cc, st->name_loc, "free a parameter that an ODE, condition or "
                 "bound uses", "stage '%s' frees '%s', which no ODE, "
                 "condition or phase bound uses", st->name, m->params[p].name);
  }
  g->sweep_param = -1;
  g->sweep_from = NAN;
  if (st->n_unit > 1)
    diag_error(S->cc, st->name_loc, NULL, "stage '%s' has %d sweeps; one is allowed",
               st->name, st->n_unit);
  if (st->n_cont > 1)
    diag_error(S->cc, st->name_loc, "give the stage one continue",
               "stage '%s' has %d continues; one is allowed", st->name,
               st->n_cont);
  if (st->cont && st->sweep)
    diag_error(S->cc, st->cont->loc,
               arena_printf(&S->cc->arena,
                            "keep either the sweep (line %d) "
                            "or the continue",
                            st->sweep->loc.line),
               "stage '%s' has a sweep and a continue; a stage has one or "
               "the other",
               st->name);
  else if (st->cont) {
    int p = stage_param(m, g, freed, st->cont->name);
    Cont c;
    if (p < 0)
      check_not_a_param(S, st->cont, st->name);
    else if (check_cont_values(S, st->cont, &c)) {
      check_stage_end(S, m, st, p, c.to, st->cont->hi->loc, "continuation");
      c.on = true;
      c.param = p;
      c.line = st->cont->loc.line;
      g->cont = c;
    }
  }
  Stmt *sw = st->sweep;
  if (sw) {
    int p = stage_param(m, g, freed, sw->name);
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
      if (ok)
        check_stage_end(S, m, st, p, hi, sw->hi->loc, "sweep");
      if (ok) {
        g->sweep_param = p;
        g->sweep_from = lo;
        g->sweep_to = hi;
        g->sweep_steps = steps;
      }
    }
  }
  return diag_errors(S->cc) == e0;
}
