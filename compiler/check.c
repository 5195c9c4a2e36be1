/*
 * check.c -- from the syntax tree to the checked Model of memc.h: the
 * checking passes and check_spec, which runs them.
 *
 * Passes, in order: collect declarations; find let cycles on the tree
 * (before any lowering, so lowering may recurse freely); lower the phase
 * bounds; pick the ODE of every (phase, state); lower right-hand sides,
 * conditions, guesses and outputs (lower.c); add the implied continuity
 * rows and count; sweeps, continuations and solver options; then the
 * stages (stage.c).  So outputs only ever see V_AGG, V_PARAM and
 * V_UNKNOWN, as the ABI requires.
 */
#include "sema.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------ tree walks */

static void walk_expr(Sema *S, Node *n) {
  if (!n)
    return;
  if (n->kind == N_BIN && n->op == '/' && n->rhs->kind == N_NUM &&
      n->rhs->num == 0.0)
    diag_warn(S->cc, n->loc, "the result is infinite or NaN wherever it is used",
              "division by zero");
  if (n->kind == N_NAME || n->kind == N_PRIME || n->kind == N_CALL) {
    Name *nm = lower_lookup(S, n->name);
    if (nm && nm->kind == K_PARAM)
      nm->used = true;
  }
  walk_expr(S, n->lhs);
  walk_expr(S, n->rhs);
  for (int i = 0; i < n->args.len; i++)
    walk_expr(S, n->args.data[i]);
}

static void walk_stmt(Sema *S, Stmt *s) {
  walk_expr(S, s->value);
  walk_expr(S, s->lo);
  walk_expr(S, s->hi);
  walk_expr(S, s->lhs);
  walk_expr(S, s->rhs);
  walk_expr(S, s->nodes);
  if (s->kind == S_ODE && s->lhs && s->lhs->kind == N_NUM &&
      s->lhs->num == 0.0)
    diag_warn(S->cc, s->lhs->loc, "the coefficient of the derivative is zero",
              "division by zero");
  walk_expr(S, s->cluster);
  for (int i = 0; i < s->fixes.len; i++)
    walk_stmt(S, s->fixes.data[i]);
  if (s->sweep)
    walk_stmt(S, s->sweep);
  walk_expr(S, s->max_step);
  walk_expr(S, s->max_points);
  if (s->cont)
    walk_stmt(S, s->cont);
}

/* Let names that the tree n refers to, for the cycle search. */
static void let_refs(Sema *S, Node *n, Vec *out) {
  if (!n)
    return;
  if (n->kind == N_NAME || n->kind == N_PRIME || n->kind == N_CALL) {
    Name *nm = lower_lookup(S, n->name);
    if (nm && nm->kind == K_LET)
      vec_push(&S->cc->arena, out, nm);
  }
  let_refs(S, n->lhs, out);
  let_refs(S, n->rhs, out);
  for (int i = 0; i < n->args.len; i++)
    let_refs(S, n->args.data[i], out);
}

static void let_dfs(Sema *S, int li, int *path, int depth) {
  Let *L = &S->let[li];
  L->color = 1;
  path[depth] = li;
  Vec refs = {0};
  let_refs(S, L->st->value, &refs);
  for (int i = 0; i < refs.len; i++) {
    int t = ((Name *)refs.data[i])->index;
    if (S->let[t].color == 1) {
      int from = depth;
      while (from > 0 && path[from] != t)
        from--;
      char *cyc = "";
      for (int d = from; d <= depth; d++) {
        S->let[path[d]].bad = true;
        cyc = arena_printf(&S->cc->arena, "%s%s -> ", cyc,
                           S->let[path[d]].st->name);
      }
      cyc = arena_printf(&S->cc->arena, "%s%s", cyc, S->let[t].st->name);
      diag_error(S->cc, S->let[t].st->name_loc,
                 "a let may only use lets that do not lead back to it",
                 "cyclic let: %s", cyc);
    } else if (S->let[t].color == 0) {
      let_dfs(S, t, path, depth + 1);
    }
  }
  L->color = 2;
}

static void check_meta(Sema *S, Stmt *s) {
  if (s->n_unit > 1)
    diag_error(S->cc, s->name_loc, "give one unit [..]", "'%s' has %d units",
               s->name, s->n_unit);
  if (s->n_doc > 1)
    diag_error(S->cc, s->name_loc, "give one doc string \"...\"",
               "'%s' has %d doc strings", s->name, s->n_doc);
}

static Sym make_sym(Stmt *s) {
  Sym y = {0};
  y.name = s->name;
  y.unit = s->unit ? s->unit : "";
  y.doc = s->doc ? s->doc : "";
  y.loc = s->name_loc;
  return y;
}

static void collect(Sema *S, Ast *ast) {
  for (int i = 0; i < ast->stmts.len; i++) {
    Stmt *s = ast->stmts.data[i];
    switch (s->kind) {
    case S_PROBLEM:
      if (S->problem)
        diag_error(S->cc, s->loc,
                   arena_printf(&S->cc->arena, "the first is at line %d",
                                S->problem->loc.line),
                   "more than one 'problem' statement");
      else
        S->problem = s;
      break;
    case S_INDEP:
      if (S->indep) {
        diag_error(S->cc, s->loc,
                   arena_printf(&S->cc->arena, "the first is '%s' at line %d",
                                S->indep->name, S->indep->loc.line),
                   "more than one independent variable");
      } else {
        S->indep = s;
        lower_declare(S, s->name, s->name_loc, K_INDEP, 0);
      }
      check_meta(S, s);
      break;
    case S_PARAM:
      lower_declare(S, s->name, s->name_loc, K_PARAM, S->params.len);
      vec_push(&S->cc->arena, &S->params, s);
      check_meta(S, s);
      break;
    case S_UNKNOWN:
      lower_declare(S, s->name, s->name_loc, K_UNKNOWN, S->unknowns.len);
      vec_push(&S->cc->arena, &S->unknowns, s);
      check_meta(S, s);
      break;
    case S_STATE:
      lower_declare(S, s->name, s->name_loc, K_STATE, S->states.len);
      vec_push(&S->cc->arena, &S->states, s);
      check_meta(S, s);
      break;
    case S_LET:
      lower_declare(S, s->name, s->name_loc, K_LET, S->lets.len);
      vec_push(&S->cc->arena, &S->lets, s);
      check_meta(S, s);
      break;
    case S_PHASE:
      lower_declare(S, s->name, s->name_loc, K_PHASE, S->phases.len);
      vec_push(&S->cc->arena, &S->phases, s);
      break;
    case S_OUTPUT:
      /* the HDF5 summary keeps the swept value in a column of this name */
      if (strcmp(s->name, "value") == 0)
        diag_error(S->cc, s->name_loc, "rename the output, e.g. 'value_out'",
                   "an output cannot be named 'value': the output file's "
                   "summary uses that name for the swept parameter");
      lower_declare(S, s->name, s->name_loc, K_OUTPUT, S->outputs.len);
      vec_push(&S->cc->arena, &S->outputs, s);
      check_meta(S, s);
      break;
    case S_ODE: vec_push(&S->cc->arena, &S->odes, s); break;
    case S_COND: vec_push(&S->cc->arena, &S->conds, s); break;
    case S_INTERFACE: vec_push(&S->cc->arena, &S->interfaces, s); break;
    case S_GUESS: vec_push(&S->cc->arena, &S->guesses, s); break;
    case S_SWEEP: vec_push(&S->cc->arena, &S->sweeps, s); break;
    case S_CONT: vec_push(&S->cc->arena, &S->conts, s); break;
    case S_SOLVER: vec_push(&S->cc->arena, &S->solvers, s); break;
    case S_STAGE:
      lower_declare(S, s->name, s->name_loc, K_STAGE, S->stages.len);
      vec_push(&S->cc->arena, &S->stages, s);
      check_meta(S, s);
      break;
    }
  }
}

/* ------------------------------------------------------ the passes */

static void check_params(Sema *S) {
  Model *m = S->m;
  for (int i = 0; i < S->n_param; i++) {
    Stmt *s = S->params.data[i];
    m->params[i] = make_sym(s);
    double v = 0;
    S->default_of = s;
    if (lower_const_eval(
            S, s->value, &v,
            arena_printf(&S->cc->arena, "the default of param '%s'", s->name)))
      m->params[i].value = v;
    S->default_of = NULL;
  }
  for (int i = 0; i < S->nu; i++) {
    Stmt *s = S->unknowns.data[i];
    m->unknowns[i] = make_sym(s);
    Expr *e = lower_expr(S, s->value, -1, W_UNKINIT);
    if (lower_check_kinds(S, e, s->value, B_PARAM,
                          arena_printf(&S->cc->arena,
                                       "the initial value of unknown '%s'",
                                       s->name),
                          "numbers and parameters"))
      m->unknowns[i].init = e;
    else
      m->unknowns[i].init = zero(S);
  }
}

/* e at the default parameters and initial unknowns; false if e is not
 * a function of those alone (then nothing is claimed about it). */
static bool eval_default(Sema *S, Expr *e, double *v, int depth) {
  double a = 0, b = 0, c = 0;
  if (!e || depth > 200)
    return false;
  if (e->kind == E_NUM) {
    *v = e->num;
    return true;
  }
  if (e->kind == E_VAR) {
    if (e->vk == V_PARAM && e->index < S->n_param) {
      *v = S->m->params[e->index].value;
      return true;
    }
    if (e->vk == V_UNKNOWN && e->index < S->nu && S->m->unknowns[e->index].init)
      return eval_default(S, S->m->unknowns[e->index].init, v, depth + 1);
    return false;
  }
  if (e->a && !eval_default(S, e->a, &a, depth + 1))
    return false;
  if (e->b && !eval_default(S, e->b, &b, depth + 1))
    return false;
  if (e->c && !eval_default(S, e->c, &c, depth + 1))
    return false;
  switch (e->kind) {
  case E_ADD: *v = a + b; return true;
  case E_SUB: *v = a - b; return true;
  case E_MUL: *v = a * b; return true;
  case E_DIV: *v = a / b; return true;
  case E_POW: *v = pow(a, b); return true;
  case E_NEG: *v = -a; return true;
  case E_COND: *v = a > 0 ? b : c; return true;
  case E_CALL: /* every function, as constant folding computes it */
    *v = dag_func_fold(e->fn, a, b);
    return true;
  default:
    return false;
  }
}

static void check_phases(Sema *S) {
  Model *m = S->m;
  for (int k = 0; k < S->n_phase; k++) {
    Stmt *s = S->phases.data[k];
    Phase *p = &m->phases[k];
    p->name = s->name;
    p->loc = s->name_loc;
    p->nodes = 50;
    S->cur_phase = k;
    const char *what =
        arena_printf(&S->cc->arena, "the bounds of phase '%s'", s->name);
    const char *allowed = "numbers, parameters, unknowns and ends of "
                          "earlier phases";
    Expr *start, *end, *len;
    Expr *prev = k > 0 ? S->pend[k - 1] : num(S, 0.0);
    int e0 = diag_errors(S->cc);
    if (s->lo) {
      if (S->indep && strcmp(s->indep, S->indep->name))
        diag_error(
            S->cc, s->indep_loc,
            arena_printf(&S->cc->arena, "write %s in [a, b]", S->indep->name),
            "'%s' is not the independent variable", s->indep);
      start = lower_expr(S, s->lo, -1, W_BOUND);
      end = lower_expr(S, s->hi, -1, W_BOUND);
      if (!lower_check_kinds(S, start, s->lo, B_PARAM | B_UNKNOWN, what, allowed))
        start = prev;
      if (!lower_check_kinds(S, end, s->hi, B_PARAM | B_UNKNOWN, what, allowed))
        end = bin(S, E_ADD, start, num(S, 1.0));
      if (k > 0 && start != prev && diag_errors(S->cc) == e0) {
        Stmt *ps = S->phases.data[k - 1];
        diag_error(S->cc, s->lo->loc,
                   arena_printf(&S->cc->arena,
                                "write %s in [%s.end, ...] or use "
                                "`length ...`",
                                S->m->indep, ps->name),
                   "phase '%s' must start where phase '%s' ends (phases are "
                   "laid end to end)",
                   s->name, ps->name);
        start = prev;
      }
      len = bin(S, E_SUB, end, start);
    } else {
      start = prev;
      len = lower_expr(S, s->value, -1, W_BOUND);
      if (!lower_check_kinds(
              S, len, s->value, B_PARAM | B_UNKNOWN,
              arena_printf(&S->cc->arena, "the length of phase '%s'", s->name),
              allowed))
        len = num(S, 1.0);
      end = bin(S, E_ADD, start, len);
    }
    double lv;
    if (diag_errors(S->cc) == e0 && eval_default(S, len, &lv, 0) &&
        !(lv > 0 && isfinite(lv)))
      diag_error(S->cc, s->name_loc, "with the default parameters (and the initial "
                 "values of the unknowns) a phase must have a positive length",
                 "phase '%s' has length %g", s->name, lv);
    p->start = start;
    p->len = len;
    S->pstart[k] = start;
    S->pend[k] = end;
    if (s->nodes)
      lower_const_int(
          S, s->nodes, 2, 10000000, &p->nodes,
          arena_printf(&S->cc->arena, "the node count of phase '%s'", s->name));
    if (s->cluster) {
      double c = 0;
      if (lower_const_eval(S, s->cluster, &c,
                           arena_printf(&S->cc->arena,
                                        "the clustering of phase '%s'",
                                        s->name))) {
        if (!(c > -1.0 && c < 10.0))
          diag_error(S->cc, s->cluster->loc,
                     "neighbouring intervals differ by the ratio 1 + c; "
                     "small values such as 0.02 are typical",
                     "cluster must lie in (-1, 10)");
        else
          p->cluster = c;
      }
    }
  }
  S->cur_phase = S->n_phase;
}

static int state_index(Sema *S, const char *name, Loc loc, const char *what) {
  Name *nm = lower_lookup(S, name);
  if (nm && nm->kind == K_STATE)
    return nm->index;
  if (nm)
    diag_error(S->cc, loc, "only states have ODEs, guesses and continuity",
               "%s: '%s' is %s, not a state", what, name,
               lower_a_kind(nm->kind));
  else {
    const char **c = arena_alloc(&S->cc->arena, (size_t)(S->n + 1) * sizeof *c);
    for (int j = 0; j < S->n; j++)
      c[j] = ((Stmt *)S->states.data[j])->name;
    const char *sg = diag_suggest(name, c, S->n);
    diag_error(S->cc, loc,
               sg ? arena_printf(&S->cc->arena, "did you mean '%s'?", sg)
                  : NULL,
               "%s: unknown state '%s'", what, name);
  }
  return -1;
}

static void check_odes(Sema *S) {
  int n = S->n;
  for (int i = 0; i < S->odes.len; i++) {
    Stmt *s = S->odes.data[i];
    int j = state_index(S, s->name, s->name_loc, "ODE");
    int k = -1;
    if (s->phase) {
      k = lower_find_phase(S, s->phase, s->phase_loc);
      if (k < 0)
        continue;
    }
    if (j < 0)
      continue;
    Stmt **slot = k < 0 ? &S->ode_all[j] : &S->ode_ph[k * n + j];
    if (*slot) {
      diag_error(
          S->cc, s->name_loc,
          arena_printf(&S->cc->arena, "the first is at line %d, column %d",
                       (*slot)->name_loc.line, (*slot)->name_loc.col),
          "duplicate ODE for '%s'%s", s->name,
          k < 0 ? "" : arena_printf(&S->cc->arena, " in phase '%s'", s->phase));
      continue;
    }
    *slot = s;
  }
  for (int j = 0; j < n; j++) {
    Stmt *st = S->states.data[j];
    for (int k = 0; k < S->n_phase; k++) {
      if (S->ode_all[j] || S->ode_ph[k * n + j])
        continue;
      const char *ph = ((Stmt *)S->phases.data[k])->name;
      diag_error(S->cc, st->name_loc,
                 arena_printf(&S->cc->arena,
                              "add `%s' = ...` for every phase, or "
                              "`in %s: %s' = ...`",
                              st->name, ph, st->name),
                 "state '%s' has no ODE in phase '%s'", st->name, ph);
    }
  }
  /* a shared ODE that every phase overrides is never lowered: check it
   * anyway, and say that it is dead */
  for (int j = 0; j < n; j++) {
    Stmt *all = S->ode_all[j];
    bool dead = all != NULL;
    for (int k = 0; k < S->n_phase && dead; k++)
      dead = S->ode_ph[k * n + j] != NULL;
    if (dead) {
      lower_expr(S, all->value, 0, W_RHS);
      diag_warn(S->cc, all->name_loc, "remove it, or one of the `in` overrides",
                "the shared ODE of '%s' is overridden in every phase",
                all->name);
    }
  }
  for (int k = 0; k < S->n_phase; k++)
    for (int j = 0; j < n; j++) {
      Stmt *ode = S->ode_ph[k * n + j] ? S->ode_ph[k * n + j] : S->ode_all[j];
      Loc loc = ode ? ode->name_loc : ((Stmt *)S->states.data[j])->name_loc;
      Expr *e = lower_get_rhs(S, k, j, loc);
      S->m->rhs[k * n + j] = e;
      S->m->rhs_loc[k * n + j] = loc;
      S->m->rhs_text[k * n + j] = ode ? ode->text : NULL;
      if (ode && ode->checked != 2) {
        ode->checked = 2; /* kinds checked once per statement */
        lower_check_kinds(
            S, e, ode->value, B_INDEP | B_STATE | B_PARAM | B_UNKNOWN,
            arena_printf(&S->cc->arena, "the ODE of '%s'", ode->name),
            arena_printf(&S->cc->arena, "%s, states, parameters and unknowns",
                         S->m->indep));
      }
    }
}

static void check_conds(Sema *S, Vec *conds) {
  int n = S->n;
  bool *broken = arena_alloc(
      &S->cc->arena, (size_t)(S->n_phase > 1 ? S->n_phase : 1) * (size_t)n);
  Stmt **iface = arena_alloc(
      &S->cc->arena, (size_t)(S->n_phase > 1 ? S->n_phase : 1) * sizeof *iface);
  /* explicit conditions */
  for (int i = 0; i < S->conds.len; i++) {
    Stmt *s = S->conds.data[i];
    int k = lower_find_phase(S, s->phase, s->phase_loc);
    if (k < 0)
      continue;
    int e0 = diag_errors(S->cc);
    Expr *g = bin(S, E_SUB, lower_expr(S, s->lhs, k, W_COND),
                  lower_expr(S, s->rhs, k, W_COND));
    if (diag_errors(S->cc) > e0)
      continue; /* no cascade from a typo */
    g = lower_at_end(S, g, k, s->end);
    const char *what = "a condition";
    if (!lower_check_kinds(S, g, s->lhs, B_END | B_PARAM | B_UNKNOWN, what,
                     "states at phase ends, parameters and unknowns"))
      continue;
    if (!(lower_mask_of(S, g) & (B_END | B_UNKNOWN))) {
      diag_error(S->cc, s->lhs->loc, "a condition constrains states at phase ends "
                 "or unknowns; this one is fixed by the parameters",
                 "condition '%s' involves no state and no unknown", s->text);
      continue;
    }
    Cond *c = arena_alloc(&S->cc->arena, sizeof *c);
    c->g = g;
    c->loc = s->lhs->loc;
    c->text = arena_printf(&S->cc->arena, "at %s.%s: %s", s->phase,
                           s->end ? "end" : "start", s->text);
    vec_push(&S->cc->arena, conds, c);
  }
  /* interfaces that break continuity */
  for (int i = 0; i < S->interfaces.len; i++) {
    Stmt *s = S->interfaces.data[i];
    int a = lower_find_phase(S, s->phase, s->phase_loc);
    int b = lower_find_phase(S, s->phase2, s->phase2_loc);
    if (a < 0 || b < 0)
      continue;
    if (b != a + 1) {
      diag_error(S->cc, s->phase_loc,
                 "interfaces join consecutive phases in declaration order",
                 "phases '%s' and '%s' do not meet", s->phase, s->phase2);
      continue;
    }
    if (iface[a]) {
      diag_error(S->cc, s->loc,
                 arena_printf(&S->cc->arena, "the first is at line %d",
                              iface[a]->loc.line),
                 "duplicate interface %s|%s", s->phase, s->phase2);
      continue;
    }
    iface[a] = s;
    for (int e = 0; e < s->except.len; e++) {
      Node *x = s->except.data[e];
      int j = state_index(S, x->name, x->loc, "interface");
      if (j >= 0)
        broken[a * n + j] = true;
    }
  }
  /* implied continuity */
  for (int k = 0; k + 1 < S->n_phase; k++) {
    Stmt *ph = S->phases.data[k + 1];
    for (int j = 0; j < n; j++) {
      if (broken[k * n + j])
        continue;
      Cond *c = arena_alloc(&S->cc->arena, sizeof *c);
      c->g = bin(S, E_SUB, dag_var(S->cc, V_END, (2 * k + 1) * n + j),
                 dag_var(S->cc, V_END, (2 * k + 2) * n + j));
      c->loc = iface[k] ? iface[k]->loc : ph->loc;
      c->text = arena_printf(&S->cc->arena, "continuity of %s at %s|%s",
                             ((Stmt *)S->states.data[j])->name,
                             ((Stmt *)S->phases.data[k])->name, ph->name);
      vec_push(&S->cc->arena, conds, c);
    }
  }
}

static bool is_continuity(const Cond *c) {
  return !strncmp(c->text, "continuity", 10);
}

/* Two conditions with the same residual (up to sign, a - b vs b - a) make
 * the Jacobian singular.  Typically a continuity row written out by hand,
 * as papers do (seed Eq. 25), while it is already implied. */
static void check_repeats(Sema *S, Vec *conds) {
  for (int j = 0; j < conds->len; j++) {
    Cond *cj = conds->data[j];
    Expr *alt = cj->g->kind == E_SUB ? bin(S, E_SUB, cj->g->b, cj->g->a) : NULL;
    for (int i = 0; i < j; i++) {
      Cond *ci = conds->data[i];
      if (ci->g != cj->g && ci->g != alt)
        continue;
      Cond *mine = is_continuity(cj) ? ci : cj, *other = mine == cj ? ci : cj;
      if (is_continuity(other))
        diag_error(S->cc, mine->loc, "continuity of every state between "
                   "consecutive phases is implied; drop this condition",
                   "condition '%s' repeats the implied %s", mine->text,
                   other->text);
      else
        diag_error(S->cc, mine->loc, "the two would make the system singular",
                   "condition '%s' repeats '%s' (line %d)", mine->text,
                   other->text, other->loc.line);
      break;
    }
  }
}

/* An unknown that nothing depends on cannot be determined. */
static void check_unknowns_used(Sema *S, Vec *conds) {
  for (int u = 0; u < S->nu; u++) {
    bool used = false;
    for (int i = 0; i < S->n_phase * S->n && !used; i++)
      used = dag_depends(S->cc, S->m->rhs[i], V_UNKNOWN, u);
    for (int k = 0; k < S->n_phase && !used; k++)
      used = dag_depends(S->cc, S->pstart[k], V_UNKNOWN, u) ||
             dag_depends(S->cc, S->m->phases[k].len, V_UNKNOWN, u);
    for (int i = 0; i < conds->len && !used; i++)
      used = dag_depends(S->cc, ((Cond *)conds->data[i])->g, V_UNKNOWN, u);
    if (!used) {
      Stmt *st = S->unknowns.data[u];
      diag_error(S->cc, st->name_loc, "use it in an ODE, a condition or a phase "
                 "bound, or make it a param",
                 "unknown '%s' appears in no ODE, condition or phase bound, "
                 "so nothing determines it", st->name);
    }
  }
}

static void check_count(Sema *S, int n_cond, int n_cont) {
  int need = S->n * S->n_phase + S->nu;
  if (n_cond == need)
    return;
  int given = n_cond - n_cont;
  char *msg = arena_printf(&S->cc->arena, "%s x %s + %s need %d conditions",
                           lower_plural(S, S->n, "state"),
                           lower_plural(S, S->n_phase, "phase"),
                           lower_plural(S, S->nu, "unknown"), need);
  if (S->n_phase > 1)
    msg = arena_printf(&S->cc->arena, "%s; continuity gives %d", msg, n_cont);
  msg = arena_printf(&S->cc->arena, "%s; %d given", msg, given);
  int d = need - n_cond;
  const char *hint =
      d > 0
          ? arena_printf(&S->cc->arena, "add %s, or declare %d unknown%s fewer",
                         lower_plural(S, d, "condition"), d, d == 1 ? "" : "s")
          : arena_printf(
                &S->cc->arena, "remove %s, or solve for %d more unknown%s",
                lower_plural(S, -d, "condition"), -d, -d == 1 ? "" : "s");
  Loc loc = S->problem ? S->problem->loc : (Loc){1, 1};
  if (S->conds.len)
    loc = ((Stmt *)S->conds.data[S->conds.len - 1])->lhs->loc;
  diag_error(S->cc, loc, hint, "wrong number of conditions: %s", msg);
}

static void check_guesses(Sema *S) {
  int n = S->n;
  Stmt **g_all = arena_alloc(&S->cc->arena, (size_t)n * sizeof *g_all);
  Stmt **g_ph =
      arena_alloc(&S->cc->arena, (size_t)(S->n_phase * n + 1) * sizeof *g_ph);
  for (int i = 0; i < S->guesses.len; i++) {
    Stmt *s = S->guesses.data[i];
    int j = state_index(S, s->name, s->name_loc, "guess");
    int k = -1;
    if (s->phase && (k = lower_find_phase(S, s->phase, s->phase_loc)) < 0)
      continue;
    if (j < 0)
      continue;
    Stmt **slot = k < 0 ? &g_all[j] : &g_ph[k * n + j];
    if (*slot) {
      diag_error(S->cc, s->name_loc,
                 arena_printf(&S->cc->arena, "the first is at line %d",
                              (*slot)->name_loc.line),
                 "duplicate guess for '%s'", s->name);
      continue;
    }
    *slot = s;
  }
  for (int k = 0; k < S->n_phase; k++)
    for (int j = 0; j < n; j++) {
      Stmt *s = g_ph[k * n + j] ? g_ph[k * n + j] : g_all[j];
      Expr *e = zero(S);
      if (s) {
        int muted = s->checked;
        S->mute += muted;
        int e0 = diag_errors(S->cc);
        e = lower_expr(S, s->value, k, W_GUESS);
        if (diag_errors(S->cc) == e0 &&
            !lower_check_kinds(
                S, e, s->value, B_INDEP | B_PARAM | B_UNKNOWN,
                arena_printf(&S->cc->arena, "the guess for '%s'", s->name),
                arena_printf(&S->cc->arena, "%s, parameters and unknowns",
                             S->m->indep)))
          e = zero(S);
        S->mute -= muted;
        s->checked = 1;
      }
      S->m->guess[k * n + j] = e;
      if (s) {
        S->m->guess_text[k * n + j] = s->text;
        S->m->guess_loc[k * n + j] = s->name_loc;
      }
    }
}

typedef struct AggMap {
  Sema *S;
} AggMap;

/* V_END (a state at a phase end) -> a START/END aggregate of that state */
static Expr *agg_map(void *ctx, VarKind vk, int index) {
  Sema *S = ((AggMap *)ctx)->S;
  if (vk != V_END)
    return NULL;
  int j = index % S->n, ke = index / S->n;
  int k = ke / 2, side = ke % 2; /* ends[(2k+side)*n + j] */
  return lower_add_agg(S, side ? AGG_END : AGG_START, k, dag_var(S->cc, V_STATE, j));
}

static int output_index(Sema *S, Node *a, int self) {
  Name *nm = a->kind == N_NAME ? lower_lookup(S, a->name) : NULL;
  if (!nm || nm->kind != K_OUTPUT) {
    const char *hint = "deriv(a, b) takes the names of two outputs";
    if (nm && nm->kind == K_PARAM)
      hint = arena_printf(&S->cc->arena,
                          "declare `output %s_out = %s` and use its name",
                          a->name, a->name);
    err(S, a->loc, hint, "the arguments of deriv must be outputs");
    return -1;
  }
  Stmt *o = S->outputs.data[nm->index];
  if (nm->index == self || (o->value->kind == N_CALL &&
                            !strcmp(o->value->name, "deriv"))) {
    err(S, a->loc, NULL, "deriv needs ordinary outputs; '%s' is %s",
        a->name, nm->index == self ? "this output" : "itself a derivative");
    return -1;
  }
  return nm->index;
}

static void check_outputs(Sema *S) {
  Model *m = S->m;
  for (int i = 0; i < m->n_output; i++) {
    Stmt *s = S->outputs.data[i];
    Output *o = &m->outputs[i];
    o->sym = make_sym(s);
    o->d_num = o->d_den = -1;
    Node *v = s->value;
    if (v->kind == N_CALL && !strcmp(v->name, "deriv") && v->args.len == 2) {
      int a = output_index(S, v->args.data[0], i);
      int b = output_index(S, v->args.data[1], i);
      o->value = zero(S);
      if (a >= 0 && b >= 0) {
        o->d_num = a;
        o->d_den = b;
      }
      continue;
    }
    int e0 = diag_errors(S->cc);
    Expr *e = lower_expr(S, v, S->n_phase > 0 ? 0 : -1, W_OUTPUT);
    if (diag_errors(S->cc) > e0) {
      o->value = zero(S);
      continue;
    }
    if (lower_mask_of(S, e) & B_END) {
      AggMap am = {S};
      e = dag_subst(S->cc, e, agg_map, &am);
    }
    if (!lower_check_kinds(S, e, v, B_PARAM | B_UNKNOWN | B_AGG,
                           arena_printf(&S->cc->arena, "output '%s'", s->name),
                           "parameters, unknowns, states at phase ends and "
                           "aggregates"))
      e = zero(S);
    o->value = e;
  }
}

static void check_sweep(Sema *S) {
  Model *m = S->m;
  m->sweep_param = -1;
  for (int i = 0; i < S->sweeps.len; i++) {
    Stmt *s = S->sweeps.data[i];
    if (i > 0) {
      diag_error(S->cc, s->loc, "one sweep per spec; others go on the command line",
                 "more than one sweep");
      break;
    }
    Name *nm = lower_lookup(S, s->name);
    if (!nm || nm->kind != K_PARAM) {
      const char **c =
          arena_alloc(&S->cc->arena, (size_t)(S->n_param + 1) * sizeof *c);
      for (int p = 0; p < S->n_param; p++)
        c[p] = ((Stmt *)S->params.data[p])->name;
      const char *sg = diag_suggest(s->name, c, S->n_param);
      diag_error(S->cc, s->name_loc,
                 sg ? arena_printf(&S->cc->arena, "did you mean '%s'?", sg)
                    : "only parameters can be swept",
                 nm ? "cannot sweep '%s': it is not a parameter"
                    : "cannot sweep '%s': no such parameter",
                 s->name);
      continue;
    }
    /* No `from`: NaN tells the runtime to start at the parameter's value
     * when the sweep begins -- its default, or the value a preparation
     * stage solved for (the rest radius of a constriction). */
    double lo = NAN, hi = 0;
    int steps = 0;
    bool ok = !s->lo || lower_const_eval(S, s->lo, &lo, "the start of a sweep");
    ok &= lower_const_eval(S, s->hi, &hi, "the end of a sweep");
    ok &= lower_const_int(S, s->value, 1, MAX_STEPS, &steps,
                    "the step count of a sweep");
    if (ok && lo == hi) {
      err(S, s->loc, "a sweep needs from != to; set the parameter's "
          "default for a single solve",
          "the sweep of '%s' goes from %g to %g", s->name, lo, hi);
      ok = false;
    }
    if (ok) {
      m->sweep_param = nm->index;
      m->sweep_from = lo;
      m->sweep_to = hi;
      m->sweep_steps = steps;
    }
  }
}

/* A finite constant for clause `what` of a continuation. */
static bool cont_num(Sema *S, Node *n, double *v, const char *what) {
  if (!lower_const_eval(S, n, v, what))
    return false;
  if (!isfinite(*v)) {
    err(S, n->loc, "the continuation runs between finite values",
        "%s must be finite, but it is %s", what,
        isnan(*v) ? "NaN" : *v > 0 ? "inf" : "-inf");
    return false;
  }
  return true;
}

/* The values of `continue NAME [from A] to B [step DS] [max_step M]
 * [max_points N]` into c (the parameter index is the caller's); false
 * after an error.  No `from`: NaN, as for a sweep. */
bool check_cont_values(Sema *S, Stmt *s, Cont *c) {
  *c = (Cont){0};
  c->from = NAN;
  bool ok = true;
  if (s->again) {
    err(S, s->again_loc, "give each clause of a continue once",
        "'%s' is given twice", s->again);
    ok = false;
  }
  bool have_lo = s->lo && cont_num(S, s->lo, &c->from,
                                   "the start of a continuation");
  ok &= !s->lo || have_lo;
  bool have_hi = cont_num(S, s->hi, &c->to, "the end of a continuation");
  ok &= have_hi;
  if (have_lo && have_hi && c->from == c->to) {
    err(S, s->hi->loc, "give different values after 'from' and 'to'",
        "the continuation goes from %g to %g: an empty range", c->from,
        c->to);
    ok = false;
  }
  bool have_ds = s->value && cont_num(S, s->value, &c->step,
                                      "the step of a continuation");
  ok &= !s->value || have_ds;
  if (have_ds && !(c->step > 0)) {
    err(S, s->value->loc, "the step is an arclength in the parameter's "
        "units; leave it out for the runtime's default",
        "the step of a continuation must be positive, not %g", c->step);
    ok = have_ds = false;
  }
  bool have_dm = s->max_step && cont_num(S, s->max_step, &c->max_step,
                                         "the max_step of a continuation");
  ok &= !s->max_step || have_dm;
  if (have_dm && !(c->max_step > 0)) {
    err(S, s->max_step->loc, "leave max_step out for the runtime's default",
        "the max_step of a continuation must be positive, not %g",
        c->max_step);
    ok = have_dm = false;
  }
  if (have_ds && have_dm && c->step > c->max_step) {
    err(S, s->value->loc, "the first step may be at most max_step",
        "the step of the continuation (%g) exceeds its max_step (%g)",
        c->step, c->max_step);
    ok = false;
  }
  if (s->max_points)
    ok &= lower_const_int(S, s->max_points, 1, MAX_STEPS, &c->max_points,
                    "the max_points of a continuation");
  return ok;
}

/* 'name' of a continue that is not a parameter: say what it is instead */
void check_not_a_param(Sema *S, Stmt *s, const char *stage) {
  Name *nm = lower_lookup(S, s->name);
  const char *who = stage ? arena_printf(&S->cc->arena,
                                         "stage '%s' cannot continue in", stage)
                          : "cannot continue in";
  if (nm && nm->kind == K_PARAM) { /* only in a stage */
    err(S, s->name_loc, "a freed parameter is solved for in the stage; "
        "continue in a kept parameter or an unknown the stage fixes",
        "%s '%s': the stage frees it (it is an unknown there)", who,
        s->name);
    return;
  }
  if (nm) {
    err(S, s->name_loc, stage ? "a stage continues in a parameter or in an "
                                "unknown it fixes"
                              : "continuation runs in a parameter "
                                "(param NAME = value)",
        "%s '%s': it is %s, not a parameter", who, s->name,
        lower_a_kind(nm->kind));
    return;
  }
  const char **c =
      arena_alloc(&S->cc->arena, (size_t)(S->n_param + 1) * sizeof *c);
  for (int p = 0; p < S->n_param; p++)
    c[p] = ((Stmt *)S->params.data[p])->name;
  const char *sg = diag_suggest(s->name, c, S->n_param);
  err(S, s->name_loc,
      sg ? arena_printf(&S->cc->arena, "did you mean '%s'?", sg)
         : "continuation runs in a parameter (param NAME = value)",
      "%s '%s': no such parameter", who, s->name);
}

static void check_cont(Sema *S) {
  Model *m = S->m;
  m->cont = (Cont){0};
  for (int i = 0; i < S->conts.len; i++) {
    Stmt *s = S->conts.data[i];
    if (i > 0) {
      diag_error(S->cc, s->loc, "one continue per spec; others go on the command "
                 "line", "more than one continue");
      break;
    }
    if (S->sweeps.len > 0) {
      Stmt *sw = S->sweeps.data[0];
      diag_error(S->cc, s->loc,
                 arena_printf(&S->cc->arena,
                              "keep either the sweep (line %d) or "
                              "the continue",
                              sw->loc.line),
                 "a spec has a sweep or a continue, not both");
      continue;
    }
    Name *nm = lower_lookup(S, s->name);
    if (!nm || nm->kind != K_PARAM) {
      check_not_a_param(S, s, NULL);
      continue;
    }
    Cont c;
    if (check_cont_values(S, s, &c)) {
      c.on = true;
      c.param = nm->index;
      c.line = s->loc.line;
      m->cont = c;
      m->sweep_param = -1;
    }
  }
}

static void check_solver(Sema *S) {
  static const char *const opts[] = {"rtol", "atol", "max_nodes", "scheme"};
  /* solver scheme = NAME: the index is the runtime's mrt_scheme_kind */
  static const char *const schemes[] = {"default", "lobatto3", "mirk6"};
  Model *m = S->m;
  bool seen[4] = {0};
  for (int i = 0; i < S->solvers.len; i++) {
    Stmt *s = S->solvers.data[i];
    int o = -1;
    for (int k = 0; k < 4; k++)
      if (!strcmp(s->name, opts[k]))
        o = k;
    if (o < 0) {
      const char *sg = diag_suggest(s->name, opts, 4);
      diag_error(S->cc, s->name_loc,
                 sg ? arena_printf(&S->cc->arena, "did you mean '%s'?", sg)
                    : "solver options are rtol, atol, max_nodes and scheme",
                 "unknown solver option '%s'", s->name);
      continue;
    }
    if (seen[o])
      diag_error(S->cc, s->name_loc, NULL, "solver option '%s' given twice",
                 s->name);
    seen[o] = true;
    if (o == 3) {
      int k = -1;
      if (s->value->kind == N_NAME)
        for (int j = 1; j < 3; j++)
          if (!strcmp(s->value->name, schemes[j]))
            k = j;
      if (k < 0) {
        const char *sg = s->value->kind == N_NAME
                             ? diag_suggest(s->value->name, schemes + 1, 2)
                             : NULL;
        diag_error(S->cc, s->value->loc,
                   sg ? arena_printf(&S->cc->arena,
                                     "did you mean '%s'? the schemes are "
                                     "lobatto3 and mirk6",
                                     sg)
                      : "the schemes are lobatto3 (order 4, bvp4c's) and "
                        "mirk6 (order 6)",
                   "unknown collocation scheme");
        continue;
      }
      m->scheme = k;
      continue;
    }
    if (o == 2) {
      lower_const_int(S, s->value, 2, 100000000, &m->max_nodes, "max_nodes");
      continue;
    }
    double v = 0;
    if (!lower_const_eval(S, s->value, &v, s->name))
      continue;
    if (!(v > 0 && v < 1))
      diag_error(S->cc, s->value->loc, "tolerances are small positive numbers "
                 "such as 1e-6", "%s must lie in (0, 1)", s->name);
    else if (o == 0)
      m->rtol = v;
    else
      m->atol = v;
  }
}

Model *check_spec(Memc *cc, Ast *ast, const Source *src) {
  if (!ast)
    return NULL;
  int errors0 = diag_errors(cc);
  Sema *S = arena_alloc(&cc->arena, sizeof *S);
  S->cc = cc;
  S->src = src;
  Model *m = S->m = arena_alloc(&cc->arena, sizeof *m);
  m->src = *src;
  collect(S, ast);
  Loc top = {1, 1};
  if (!S->problem)
    diag_error(S->cc, top, "start the spec with: problem NAME \"title\"",
               "no 'problem' statement");
  if (!S->indep)
    diag_error(S->cc, S->problem ? S->problem->loc : top,
               "declare it, e.g.: indep alpha \"nondimensional area\"",
               "no independent variable ('indep')");
  if (!S->states.len)
    diag_error(S->cc, S->problem ? S->problem->loc : top,
               "declare the unknown functions, e.g.: state x, y, psi",
               "no states");
  if (!S->phases.len)
    diag_error(S->cc, S->problem ? S->problem->loc : top,
               "declare at least one interval, e.g.: phase all: alpha in "
               "[0, 1]", "no phases");
  if (diag_errors(S->cc) > errors0)
    return NULL;
  m->name = S->problem->name;
  m->indep = S->indep->name;
  S->n = m->n_state = S->states.len;
  S->n_param = m->n_param = S->params.len;
  S->nu = m->n_unknown = S->unknowns.len;
  S->n_phase = m->n_phase = S->phases.len;
  m->n_output = S->outputs.len;
  int n = S->n, n_phase = S->n_phase;
  ALLOC(&cc->arena, m->states, n);
  ALLOC(&cc->arena, m->params, S->n_param);
  ALLOC(&cc->arena, m->unknowns, S->nu);
  ALLOC(&cc->arena, m->phases, n_phase);
  ALLOC(&cc->arena, m->rhs, n_phase * n);
  ALLOC(&cc->arena, m->rhs_loc, n_phase * n);
  ALLOC(&cc->arena, m->rhs_text, n_phase * n);
  ALLOC(&cc->arena, m->guess, n_phase * n);
  ALLOC(&cc->arena, m->guess_text, n_phase * n);
  ALLOC(&cc->arena, m->guess_loc, n_phase * n);
  ALLOC(&cc->arena, m->outputs, m->n_output);
  ALLOC(&cc->arena, S->ode_all, n);
  ALLOC(&cc->arena, S->ode_ph, n_phase * n);
  ALLOC(&cc->arena, S->rhs, n_phase * n);
  ALLOC(&cc->arena, S->rhs_state, n_phase * n);
  ALLOC(&cc->arena, S->rhs_cycle, n_phase * n);
  ALLOC(&cc->arena, S->pstart, n_phase);
  ALLOC(&cc->arena, S->pend, n_phase);
  ALLOC(&cc->arena, S->let, S->lets.len);
  for (int j = 0; j < n; j++)
    m->states[j] = make_sym(S->states.data[j]);
  for (int i = 0; i < S->lets.len; i++) {
    S->let[i].st = S->lets.data[i];
    ALLOC(&cc->arena, S->let[i].memo, n_phase + 1);
  }
  for (int i = 0; i < ast->stmts.len; i++)
    walk_stmt(S, ast->stmts.data[i]);
  int *path = arena_alloc(&cc->arena, ((size_t)S->lets.len + 1) * sizeof *path);
  for (int i = 0; i < S->lets.len; i++)
    if (!S->let[i].color)
      let_dfs(S, i, path, 0);

  check_params(S);
  check_phases(S);
  check_odes(S);
  /* every let is checked once even if unused, so its typos are found */
  for (int i = 0; i < S->lets.len; i++)
    lower_let_value(S, i, 0);
  Vec conds = {0};
  check_conds(S, &conds);
  int n_cont = 0;
  for (int i = 0; i < conds.len; i++)
    n_cont += is_continuity(conds.data[i]);
  if (diag_errors(S->cc) == errors0)
    check_repeats(S, &conds);
  if (diag_errors(S->cc) == errors0)
    check_unknowns_used(S, &conds);
  m->n_cond = conds.len;
  ALLOC(&cc->arena, m->conds, conds.len);
  for (int i = 0; i < conds.len; i++)
    m->conds[i] = *(Cond *)conds.data[i];
  if (diag_errors(S->cc) == errors0)
    check_count(S, conds.len, n_cont);
  check_guesses(S);
  check_outputs(S);
  check_sweep(S);
  check_cont(S);
  check_solver(S);

  m->n_oexpr = S->oexprs.len;
  ALLOC(&cc->arena, m->oexpr, S->oexprs.len);
  for (int i = 0; i < S->oexprs.len; i++)
    m->oexpr[i] = S->oexprs.data[i];
  m->n_agg = S->aggs.len;
  ALLOC(&cc->arena, m->aggs, S->aggs.len);
  for (int i = 0; i < S->aggs.len; i++)
    m->aggs[i] = *(Agg *)S->aggs.data[i];
  /* stages run in declaration order, before the model's own run */
  m->n_stage = 0;
  ALLOC(&cc->arena, m->stages, S->stages.len);
  for (int i = 0; i < S->stages.len && diag_errors(S->cc) == errors0; i++)
    if (stage_make(S, m, S->stages.data[i], &m->stages[m->n_stage]))
      m->n_stage++;

  /* after errors, a parameter may look unused only because of a typo */
  for (int i = 0; i < S->names.len && diag_errors(S->cc) == errors0; i++) {
    Name *nmv = S->names.data[i];
    if (nmv->kind == K_PARAM && !nmv->used)
      diag_warn(S->cc, nmv->loc, "remove it, or use it in an equation",
                "parameter '%s' is never used", nmv->name);
  }
  if (diag_errors(S->cc) > errors0)
    return NULL;
  return m;
}

