/*
 * lower.c -- the name table and the lowering of spec expressions into
 * DAG nodes.
 *
 * Every name (param, unknown, state, indep, let, phase, output, stage)
 * lives in one namespace (a list in declaration order, for messages, and
 * a hash index beside it), so a typo can be matched against all of them.
 * Lowering is context-free: a name becomes the same DAG wherever it is
 * used (a let is lowered once per phase, because a derivative c' depends
 * on the phase's ODEs), and what a context may use (states in an ODE, but
 * only parameters in a phase bound, ...) is checked afterwards on the
 * lowered DAG from the set of variable kinds it contains (lower_mask_of,
 * lower_check_kinds).  Values at a phase end, x(neck.end), become V_END
 * variables; in outputs those become START/END aggregates.  Functions come
 * from MEMC_FUNCS (memc.h); step, window, min, max and pow are expanded
 * here.
 */
#include "sema.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char *const kind_name[] = {
    [K_PARAM] = "param",   [K_UNKNOWN] = "unknown", [K_STATE] = "state",
    [K_INDEP] = "indep",   [K_LET] = "let",         [K_PHASE] = "phase",
    [K_OUTPUT] = "output", [K_STAGE] = "stage",
};

static const char *lower_kind_name(NameKind k) { return kind_name[k]; }

const char *lower_a_kind(NameKind k) {
  static const char *const a[] = {
      [K_PARAM] = "a param",   [K_UNKNOWN] = "an unknown",
      [K_STATE] = "a state",   [K_INDEP] = "the independent variable",
      [K_LET] = "a let",       [K_PHASE] = "a phase",
      [K_OUTPUT] = "an output", [K_STAGE] = "a stage",
  };
  return a[k];
}

const char *lower_plural(Sema *S, int n, const char *word) {
  return arena_printf(&S->cc->arena, "%d %s%s", n, word, n == 1 ? "" : "s");
}

/* Names are found through a hash index kept beside S->names (which keeps
 * declaration order for messages and the unused-name pass): a linear scan
 * made 60,000 lets take 18 s. */
static size_t name_hash(const char *s) {
  size_t h = 14695981039346656037ull;
  for (; *s; s++)
    h = (h ^ (unsigned char)*s) * 1099511628211ull;
  return h;
}

static void lower_index_name(Sema *S, Name *nm) {
  if (2 * (S->hlen + 1) > S->hcap) { /* grow: at most half full */
    size_t cap = S->hcap ? 2 * S->hcap : 64;
    Name **t = arena_alloc(&S->cc->arena, cap * sizeof *t);
    memset(t, 0, cap * sizeof *t);
    for (size_t i = 0; i < S->hcap; i++)
      if (S->htab[i]) {
        size_t j = name_hash(S->htab[i]->name) & (cap - 1);
        while (t[j])
          j = (j + 1) & (cap - 1);
        t[j] = S->htab[i];
      }
    S->htab = t;
    S->hcap = cap;
  }
  size_t j = name_hash(nm->name) & (S->hcap - 1);
  while (S->htab[j])
    j = (j + 1) & (S->hcap - 1);
  S->htab[j] = nm;
  S->hlen++;
}

Name *lower_lookup(Sema *S, const char *name) {
  if (!S->hcap)
    return NULL;
  for (size_t j = name_hash(name) & (S->hcap - 1); S->htab[j];
       j = (j + 1) & (S->hcap - 1))
    if (!strcmp(S->htab[j]->name, name))
      return S->htab[j];
  return NULL;
}

typedef struct Builtin {
  const char *name;
  int min_args, max_args;
  const char *usage;
} Builtin;

/* The functions of MEMC_FUNCS callable from a spec, then the helpers that
 * lowering expands (in that order, which is also the order "did you mean"
 * tries them). */
static const Builtin builtins[] = {
#define X(E, NAME, ARITY, ARGS, C, FOLD, D, USER)                            \
  {NAME, USER ? ARITY : -1, ARITY, NAME "(" ARGS ")"},
    MEMC_FUNCS(X)
#undef X
    {"pow", 2, 2, "pow(x, y)"},
    {"step", 3, 3, "step(x, x0, g) = 0.5*(1 + tanh(g*(x - x0)))"},
    {"window", 4, 4,
     "window(x, a, b, g) = 0.5*(tanh(g*(x - a)) - tanh(g*(x - b)))"},
    {"min", 1, 2, "min(a, b), or in outputs min(expr) / min(expr, phase)"},
    {"max", 1, 2, "max(a, b), or in outputs max(expr) / max(expr, phase)"},
    {"integral", 1, 2, "integral(expr) or integral(expr, phase), in outputs"},
    {"deriv", 2, 2, "output k = deriv(out_num, out_den)"},
};
enum { N_BUILTIN = sizeof builtins / sizeof builtins[0] };

/* min_args -1: internal (sign), not a spec's name */
static bool user_builtin(int i) { return builtins[i].min_args >= 0; }

static const Builtin *lower_find_builtin(const char *name) {
  for (int i = 0; i < N_BUILTIN; i++)
    if (user_builtin(i) && !strcmp(builtins[i].name, name))
      return &builtins[i];
  return NULL;
}

/* A spec's function of MEMC_FUNCS (by name) */
static bool spec_func(const char *name, Func *fn) {
  for (int i = 0; i < F__COUNT; i++)
    if (user_builtin(i) && !strcmp(dag_func_name((Func)i), name)) {
      *fn = (Func)i;
      return true;
    }
  return false;
}

/* "did you mean" over the declared names (and built-ins for calls). */
static const char *lower_suggest_hint(Sema *S, const char *name, bool funcs) {
  int n = S->names.len + N_BUILTIN + 1;
  const char **c = arena_alloc(&S->cc->arena, (size_t)n * sizeof *c);
  int k = 0;
  for (int i = 0; i < S->names.len; i++)
    c[k++] = ((Name *)S->names.data[i])->name;
  if (funcs)
    for (int i = 0; i < N_BUILTIN; i++)
      if (user_builtin(i))
        c[k++] = builtins[i].name;
  c[k++] = "pi";
  /* every one-letter name is one edit from every other: no guessing */
  const char *s = strlen(name) > 1 ? diag_suggest(name, c, k) : NULL;
  if (s)
    return arena_printf(&S->cc->arena, "did you mean '%s'?", s);
  return "declare it with param, unknown, state or let";
}

/* Which variable kinds e contains, memoised by node id (nodes are
 * immutable, so a mask never changes). */
unsigned lower_mask_of(Sema *S, Expr *e) {
  if (!e)
    return 0;
  if (e->id >= S->mask_cap) {
    int cap = 2 * e->id + 1024;
    unsigned char *m = arena_alloc(&S->cc->arena, (size_t)cap);
    if (S->mask_cap)
      memcpy(m, S->mask, (size_t)S->mask_cap);
    S->mask = m;
    S->mask_cap = cap;
  }
  if (S->mask[e->id] & B_DONE)
    return S->mask[e->id] & ~B_DONE;
  unsigned r = 0;
  if (e->kind == E_VAR)
    r = 1u << e->vk;
  else if (e->kind != E_NUM)
    r = lower_mask_of(S, e->a) | lower_mask_of(S, e->b) | lower_mask_of(S, e->c);
  S->mask[e->id] = (unsigned char)(r | B_DONE);
  return r;
}

/* The first state e depends on, for messages. */
static const char *lower_first_state(Sema *S, Expr *e) {
  for (int j = 0; j < S->n; j++)
    if (dag_depends(S->cc, e, V_STATE, j))
      return ((Stmt *)S->states.data[j])->name;
  return "?";
}

/* ------------------------------------------------------ constant values */

/* The value of a constant expression (numbers, pi, arithmetic, functions);
 * false (after an error) if it is not constant. */
/* A constant that evaluates to NaN or infinity (log(0), sqrt(-1),
 * 1e308*10, 1/0) is an error, not a silently wrong default. */
static bool const_finite(Sema *S, Node *n, double v, const char *what) {
  if (isfinite(v))
    return true;
  err(S, n->loc, "e.g. log(0), sqrt of a negative number, 1/0 or an "
      "overflow beyond about 1.8e308",
      "%s is not a finite number (it evaluates to %s)", what,
      isnan(v) ? "NaN" : v > 0 ? "infinity" : "-infinity");
  return false;
}

bool lower_const_eval(Sema *S, Node *n, double *v, const char *what) {
  double a = 0, b = 0;
  switch (n->kind) {
  case N_NUM:
    *v = n->num;
    return true;
  case N_NAME:
    if (!strcmp(n->name, "pi") && !lower_lookup(S, "pi")) {
      *v = PI;
      return true;
    }
    {
      /* a default that follows another parameter: show the let pattern */
      Name *nm = lower_lookup(S, n->name);
      Stmt *d = S->default_of;
      const char *hint =
          nm && nm->kind == K_PARAM && d
              ? arena_printf(&S->cc->arena,
                             "a default is a number; for a value that follows "
                             "'%s', write a let instead: let %s = %s (and "
                             "drop the param)",
                             n->name, d->name,
                             d->text && *d->text ? d->text : "...")
              : "use a number here; derived quantities belong in a let";
      err(S, n->loc, hint, "%s must be a constant, but '%s' is not", what,
          n->name);
    }
    return false;
  case N_NEG:
    if (!lower_const_eval(S, n->lhs, &a, what))
      return false;
    *v = -a;
    return true;
  case N_BIN:
    if (!lower_const_eval(S, n->lhs, &a, what) || !lower_const_eval(S, n->rhs, &b, what))
      return false;
    switch (n->op) {
    case '+': *v = a + b; break;
    case '-': *v = a - b; break;
    case '*': *v = a * b; break;
    case '/': *v = a / b; break;
    default: *v = pow(a, b); break;
    }
    return const_finite(S, n, *v, what);
  case N_CALL: {
    Func fn;
    if (spec_func(n->name, &fn) && n->args.len == dag_func_arity(fn)) {
      b = 0.0;
      if (!lower_const_eval(S, n->args.data[0], &a, what) ||
          (n->args.len == 2 && !lower_const_eval(S, n->args.data[1], &b, what)))
        return false;
      *v = dag_func_fold(fn, a, b);
      return const_finite(S, n, *v, what);
    }
    break;
  }
  default:
    break;
  }
  err(S, n->loc, "use a number here; derived quantities belong in a let",
      "%s must be a constant number", what);
  return false;
}


bool lower_const_int(Sema *S, Node *n, int lo, int hi, int *out,
                      const char *what) {
  double v;
  if (!lower_const_eval(S, n, &v, what))
    return false;
  if (!(v >= lo && v <= hi) || v != floor(v)) {
    err(S, n->loc, "a count is a whole number, such as 50",
        "%s must be a whole number from %d to %d", what, lo, hi);
    return false;
  }
  *out = (int)v;
  return true;
}

/* -------------------------------------------------------------- lowering */


static Expr *end_point(Sema *S, int k, int e) {
  return e ? S->pend[k] : S->pstart[k];
}

Expr *lower_let_value(Sema *S, int li, int k) {
  Let *L = &S->let[li];
  if (L->bad)
    return zero(S);
  if (L->memo[k + 1])
    return L->memo[k + 1];
  /* errors in the body are the same for every phase: report them once,
   * the first time it is lowered, whoever asks */
  int mute = S->mute;
  S->mute = L->st->checked;
  L->st->checked = 1;
  Expr *e = lower_expr(S, L->st->value, k, W_LET);
  S->mute = mute;
  L->memo[k + 1] = e;
  return e;
}


/* d e / d t along the solution in phase k: partial_t plus the chain rule
 * through every state e depends on. */
static Expr *time_derivative(Sema *S, Expr *e, int k, Loc use) {
  Expr *d = diff_expr(S->cc, e, V_INDEP, 0);
  for (int j = 0; j < S->n; j++) {
    if (!dag_depends(S->cc, e, V_STATE, j))
      continue;
    Expr *f = lower_get_rhs(S, k, j, use);
    d = bin(S, E_ADD, d, bin(S, E_MUL, diff_expr(S->cc, e, V_STATE, j), f));
  }
  return d;
}

Expr *lower_get_rhs(Sema *S, int k, int j, Loc use) {
  int i = k * S->n + j;
  if (S->rhs_state[i] == 2)
    return S->rhs[i];
  if (S->rhs_state[i] == 1) {
    if (!S->rhs_cycle[i]) {
      Stmt *st = S->states.data[j];
      diag_error(S->cc, use, "a derivative c' is expanded through the ODEs; an "
                 "ODE cannot depend on its own state's derivative",
                 "cyclic derivative: the ODE of '%s' in phase '%s' depends "
                 "on %s' itself", st->name,
                 ((Stmt *)S->phases.data[k])->name, st->name);
      S->rhs_cycle[i] = true;
    }
    return zero(S);
  }
  S->rhs_state[i] = 1;
  Stmt *ode = S->ode_ph[i] ? S->ode_ph[i] : S->ode_all[j];
  Expr *e = zero(S);
  if (ode) {
    int mute = S->mute;
    S->mute = ode->checked;
    if (!ode->checked)
      ode->checked = 1;
    e = lower_expr(S, ode->value, k, W_RHS);
    if (ode->lhs) /* coef * x' = value */
      e = bin(S, E_DIV, e, lower_expr(S, ode->lhs, k, W_RHS));
    S->mute = mute;
  }
  S->rhs[i] = e;
  S->rhs_state[i] = 2;
  return e;
}

typedef struct EndMap {
  Sema *S;
  int k, e;
} EndMap;

static Expr *end_map(void *ctx, VarKind vk, int index) {
  EndMap *em = ctx;
  if (vk == V_INDEP)
    return end_point(em->S, em->k, em->e);
  if (vk == V_STATE)
    return dag_var(em->S->cc, V_END, (2 * em->k + em->e) * em->S->n + index);
  return NULL;
}

/* e (in t and y of phase k) evaluated at end e of phase k */
Expr *lower_at_end(Sema *S, Expr *x, int k, int e) {
  EndMap em = {S, k, e};
  return dag_subst(S->cc, x, end_map, &em);
}

static int add_oexpr(Sema *S, Expr *e) {
  for (int i = 0; i < S->oexprs.len; i++)
    if (S->oexprs.data[i] == e)
      return i;
  vec_push(&S->cc->arena, &S->oexprs, e);
  return S->oexprs.len - 1;
}

Expr *lower_add_agg(Sema *S, AggKind kind, int phase, Expr *q) {
  int ex = add_oexpr(S, q);
  for (int i = 0; i < S->aggs.len; i++) {
    Agg *a = S->aggs.data[i];
    if (a->kind == kind && a->phase == phase && a->expr == ex)
      return dag_var(S->cc, V_AGG, i);
  }
  Agg *a = arena_alloc(&S->cc->arena, sizeof *a);
  a->kind = kind;
  a->phase = phase;
  a->expr = ex;
  vec_push(&S->cc->arena, &S->aggs, a);
  return dag_var(S->cc, V_AGG, S->aggs.len - 1);
}

/* true if loc was seen before: one statement prefix (`at nek.end:`)
 * serves several items but deserves one message */
static bool lower_seen_loc(Sema *S, Loc loc) {
  for (int i = 0; i < S->seen.len; i++) {
    Loc *l = S->seen.data[i];
    if (l->line == loc.line && l->col == loc.col)
      return true;
  }
  Loc *l = arena_alloc(&S->cc->arena, sizeof *l);
  *l = loc;
  vec_push(&S->cc->arena, &S->seen, l);
  return false;
}

int lower_find_phase(Sema *S, const char *name, Loc loc) {
  Name *nm = lower_lookup(S, name);
  if (nm && nm->kind == K_PHASE)
    return nm->index;
  if (nm)
    err(S, loc, NULL, "'%s' is %s, not a phase", name, lower_a_kind(nm->kind));
  else if (!lower_seen_loc(S, loc)) {
    const char **c =
        arena_alloc(&S->cc->arena, (size_t)(S->n_phase + 1) * sizeof *c);
    for (int i = 0; i < S->n_phase; i++)
      c[i] = ((Stmt *)S->phases.data[i])->name;
    const char *s = diag_suggest(name, c, S->n_phase);
    err(S, loc, s ? arena_printf(&S->cc->arena, "did you mean '%s'?", s) : NULL,
        "unknown phase '%s'", name);
  }
  return -1;
}

static bool is_phase_name(Sema *S, Node *n) {
  if (n->kind != N_NAME)
    return false;
  Name *nm = lower_lookup(S, n->name);
  return nm && nm->kind == K_PHASE;
}

/* primary: name '(' args ')' where name is integral, min or max of one
 * expression (over every phase, or the named one). */
static Expr *lower_aggregate(Sema *S, Node *n, AggKind kind, Where w) {
  if (w != W_OUTPUT && w != W_LET) {
    err(S, n->loc, "aggregates over the solution are outputs: output m = "
        "max(x) or let M = integral(f) used in an output",
        "%s(...) of the solution can only be used in an output", n->name);
    return zero(S);
  }
  Node *arg = n->args.data[0];
  int phase = -1;
  if (n->args.len == 2) {
    Node *pn = n->args.data[1];
    phase = lower_find_phase(S, pn->name, pn->loc);
    if (phase < 0)
      return zero(S);
  }
  Expr *q = NULL;
  if (phase >= 0) {
    q = lower_expr(S, arg, phase, W_OEXPR);
  } else {
    /* one expression for all phases: it must not differ between them
     * (it can through a derivative c' and per-phase ODEs) */
    for (int k = 0; k < S->n_phase; k++) {
      S->mute += k > 0; /* errors in arg are the same for every phase */
      Expr *qk = lower_expr(S, arg, k, W_OEXPR);
      S->mute -= k > 0;
      if (q && qk != q) {
        err(S, n->loc,
            arena_printf(&S->cc->arena, "name the phase: %s(expr, %s)", n->name,
                         ((Stmt *)S->phases.data[k])->name),
            "%s(...) differs between phases here (through a derivative "
            "and per-phase ODEs)",
            n->name);
        return zero(S);
      }
      q = qk;
    }
    if (!q)
      q = zero(S);
  }
  unsigned bad = lower_mask_of(S, q) & (B_END | B_AGG);
  if (bad) {
    err(S, arg->loc, "aggregate the expression along the solution only; "
        "combine aggregates outside: integral(f) / max(x)",
        "%s(...) cannot contain %s", n->name,
        bad & B_AGG ? "another aggregate" : "values at a phase end");
    return zero(S);
  }
  return lower_add_agg(S, kind, phase, q);
}

/* step(x, x0, g) = 0.5*(1 + tanh(g*(x - x0))) = logistic(2g*(x0 - x)),
 * logistic(w) = 1/(1 + exp(w)) (memc.h): one exp where libm's tanh calls
 * expm1, and none beyond |w| > 44 where it is cut to 0 or 1 (issue 10).
 * Its derivative, -s (1 - s) w' (diff.c), is the node itself: one call
 * for f and its Jacobian, exactly 0 (never NaN) far from the edge.  The
 * argument is exactly -2 times the tanh form's ((x0 - x) = -(x - x0),
 * scaling by 2 is exact), so s differs from 0.5*(1 + tanh(...)) by
 * rounding: 2.2e-16 at most, and is relatively accurate where it is
 * small.  docs/language.md, docs/compiler.md. */
static Expr *lower_step(Sema *S, Expr *x, Expr *x0, Expr *g) {
  Expr *w = bin(S, E_MUL, bin(S, E_MUL, num(S, 2.0), g), bin(S, E_SUB, x0, x));
  return dag_call(S->cc, F_LOGISTIC, w, NULL);
}

static Expr *lower_call(Sema *S, Node *n, int k, Where w) {
  const char *f = n->name;
  int na = n->args.len;
  Name *nm = lower_lookup(S, f);
  const char *fp =
      n->prime ? arena_printf(&S->cc->arena, "%s'", f) : f; /* as written */
  if (n->prime && (!nm || (nm->kind != K_STATE && nm->kind != K_LET))) {
    /* y'(phase.end) is of a state or let: its derivative there */
    if (!nm && !lower_find_builtin(f))
      err(S, n->loc, lower_suggest_hint(S, f, false), "unknown name '%s'", f);
    else
      err(S, n->loc,
          "a derivative at a phase end, y'(phase.end), is that of a state or "
          "let: its right-hand side there",
          "%s'(...) is not defined: '%s' is %s", f, f,
          nm ? lower_a_kind(nm->kind) : "a built-in function");
    return zero(S);
  }
  if (nm) {
    /* x(neck.end): a state, let or indep at a phase end; x'(neck.end) the
     * derivative of a state or let there */
    if (nm->kind != K_STATE && nm->kind != K_LET && nm->kind != K_INDEP) {
      err(S, n->loc, NULL, "'%s' is %s, not a function", f,
          lower_a_kind(nm->kind));
      return zero(S);
    }
    Node *a = na == 1 ? n->args.data[0] : NULL;
    if (!a || a->kind != N_END) {
      err(S, n->loc,
          arena_printf(&S->cc->arena, "write %s(phase.start) or %s(phase.end)",
                       fp, fp),
          "%s can only be evaluated at a phase end",
          n->prime ? arena_printf(&S->cc->arena, "the derivative %s", fp)
                   : arena_printf(&S->cc->arena, "%s '%s'",
                                  lower_kind_name(nm->kind), f));
      return zero(S);
    }
    if (w != W_COND && w != W_OUTPUT && w != W_LET) {
      err(S, n->loc, "an ODE, guess or bound sees the current point only",
          "values at a phase end such as %s(%s.%s) can only be used in "
          "conditions and outputs", fp, a->name, a->end ? "end" : "start");
      return zero(S);
    }
    int ph = lower_find_phase(S, a->name, a->loc);
    if (ph < 0)
      return zero(S);
    Node name = *n;
    name.kind = n->prime ? N_PRIME : N_NAME;
    Expr *x = lower_expr(S, &name, ph, W_LET);
    return lower_at_end(S, x, ph, a->end);
  }
  const Builtin *b = lower_find_builtin(f);
  if (!b) {
    err(S, n->loc, lower_suggest_hint(S, f, true), "unknown function '%s'", f);
    return zero(S);
  }
  if (na < b->min_args || na > b->max_args) {
    const char *want = b->min_args == b->max_args
                           ? lower_plural(S, b->min_args, "argument")
                           : arena_printf(&S->cc->arena, "%d or %d arguments",
                                          b->min_args, b->max_args);
    err(S, n->loc, arena_printf(&S->cc->arena, "usage: %s", b->usage),
        "%s takes %s, %d given", f, want, na);
    return zero(S);
  }
  if (!strcmp(f, "deriv")) {
    err(S, n->loc, "write it as a whole output: output k = deriv(F, z)",
        "deriv(...) must be the whole value of an output");
    return zero(S);
  }
  bool aggregate = !strcmp(f, "integral") ||
                   ((!strcmp(f, "min") || !strcmp(f, "max")) &&
                    (na == 1 || is_phase_name(S, n->args.data[1])));
  if (aggregate) {
    if (na == 2 && !is_phase_name(S, n->args.data[1])) {
      Node *pn = n->args.data[1];
      if (pn->kind == N_NAME)
        lower_find_phase(S, pn->name, pn->loc);
      else
        err(S, pn->loc, arena_printf(&S->cc->arena, "usage: %s", b->usage),
            "the second argument of %s must be a phase", f);
      return zero(S);
    }
    AggKind kind = !strcmp(f, "integral") ? AGG_INTEGRAL
                   : !strcmp(f, "min")    ? AGG_MIN
                                          : AGG_MAX;
    return lower_aggregate(S, n, kind, w);
  }
  Expr *a[4] = {0};
  for (int i = 0; i < na; i++)
    a[i] = lower_expr(S, n->args.data[i], k, w);
  Func fn;
  if (spec_func(f, &fn)) /* the arity is checked above */
    return dag_call(S->cc, fn, a[0], dag_func_arity(fn) == 2 ? a[1] : NULL);
  if (!strcmp(f, "pow"))
    return bin(S, E_POW, a[0], a[1]);
  if (!strcmp(f, "min"))
    return dag_cond(S->cc, bin(S, E_SUB, a[0], a[1]), a[1], a[0]);
  if (!strcmp(f, "max"))
    return dag_cond(S->cc, bin(S, E_SUB, a[0], a[1]), a[0], a[1]);
  if (!strcmp(f, "step"))
    return lower_step(S, a[0], a[1], a[2]);
  /* window: 0.5*(tanh(g*(x - a)) - tanh(g*(x - b))) = step(x, a, g) -
   * step(x, b, g) */
  return bin(S, E_SUB, lower_step(S, a[0], a[1], a[3]),
             lower_step(S, a[0], a[2], a[3]));
}

static Expr *lower_name(Sema *S, Node *n, int k, bool prime) {
  Name *nm = lower_lookup(S, n->name);
  if (!nm) {
    if (!strcmp(n->name, "pi"))
      return prime ? zero(S) : num(S, PI);
    if (lower_find_builtin(n->name))
      err(S, n->loc,
          arena_printf(&S->cc->arena, "usage: %s",
                       lower_find_builtin(n->name)->usage),
          "'%s' is a function; call it with arguments", n->name);
    else
      err(S, n->loc, lower_suggest_hint(S, n->name, false), "unknown name '%s'",
          n->name);
    return zero(S);
  }
  nm->used = true;
  Expr *e = NULL;
  switch (nm->kind) {
  case K_PARAM:
    e = dag_var(S->cc, V_PARAM, nm->index);
    break;
  case K_UNKNOWN:
    e = dag_var(S->cc, V_UNKNOWN, nm->index);
    break;
  case K_STATE:
    e = dag_var(S->cc, V_STATE, nm->index);
    break;
  case K_INDEP:
    e = dag_var(S->cc, V_INDEP, 0);
    break;
  case K_LET:
    e = lower_let_value(S, nm->index, k);
    break;
  case K_PHASE:
    err(S, n->loc,
        arena_printf(&S->cc->arena, "write %s.start or %s.end", n->name,
                     n->name),
        "'%s' is a phase, not a value", n->name);
    return zero(S);
  case K_OUTPUT:
    err(S, n->loc, "compute the shared part in a let and use it in both",
        "output '%s' cannot be used in an expression", n->name);
    return zero(S);
  case K_STAGE:
    err(S, n->loc, NULL, "'%s' is a stage, not a value", n->name);
    return zero(S);
  }
  if (!prime)
    return e;
  if (nm->kind != K_STATE && !(lower_mask_of(S, e) & (B_INDEP | B_STATE)))
    return zero(S); /* constant along the solution */
  if (k < 0) {
    err(S, n->loc, "derivatives are taken along a phase; use them in ODEs, "
        "conditions or aggregates over a phase", "%s' needs a phase here",
        n->name);
    return zero(S);
  }
  if (nm->kind == K_STATE)
    return lower_get_rhs(S, k, nm->index, n->loc);
  return time_derivative(S, e, k, n->loc);
}

/* `1 - step(x, x0, g)` as written (a collar, a force profile's cut-off):
 * lowered as step(x0, x, g) = logistic(2g*(x - x0)), its exact value, so
 * the small side of the edge is computed, not left as the rounding residue
 * of 1 - s (and a subtraction is saved).  A rewrite of the lowering, not
 * of simplify.c, whose rules keep every double. */
static bool is_one_minus_step(Sema *S, const Node *n) {
  const Node *r = n->rhs;
  return n->op == '-' && n->lhs->kind == N_NUM && n->lhs->num == 1.0 &&
         r->kind == N_CALL && !r->prime && !strcmp(r->name, "step") &&
         r->args.len == 3 && !lower_lookup(S, "step");
}

Expr *lower_expr(Sema *S, Node *n, int k, Where w) {
  switch (n->kind) {
  case N_NUM:
    return num(S, n->num);
  case N_NAME:
    return lower_name(S, n, k, false);
  case N_PRIME:
    return lower_name(S, n, k, true);
  case N_NEG:
    return dag_neg(S->cc, lower_expr(S, n->lhs, k, w));
  case N_BIN: {
    if (is_one_minus_step(S, n)) { /* 1 - step(x, x0, g) = step(x0, x, g) */
      Node **v = (Node **)n->rhs->args.data;
      return lower_step(S, lower_expr(S, v[1], k, w), lower_expr(S, v[0], k, w),
                        lower_expr(S, v[2], k, w));
    }
    Expr *a = lower_expr(S, n->lhs, k, w), *b = lower_expr(S, n->rhs, k, w);
    switch (n->op) {
    case '+': return bin(S, E_ADD, a, b);
    case '-': return bin(S, E_SUB, a, b);
    case '*': return bin(S, E_MUL, a, b);
    case '/': return bin(S, E_DIV, a, b);
    default: return bin(S, E_POW, a, b);
    }
  }
  case N_CALL:
    return lower_call(S, n, k, w);
  case N_END: {
    int ph = lower_find_phase(S, n->name, n->loc);
    if (ph < 0)
      return zero(S);
    if (w == W_BOUND && ph >= S->cur_phase) {
      err(S, n->loc, "phases are laid end to end in declaration order",
          "a phase bound can only use the ends of earlier phases");
      return zero(S);
    }
    return end_point(S, ph, n->end);
  }
  }
  return zero(S);
}

/* Check that e (lowered from n) only contains what context w allows. */
bool lower_check_kinds(Sema *S, Expr *e, Node *n, unsigned allowed,
                        const char *what, const char *allowed_text) {
  unsigned bad = lower_mask_of(S, e) & ~allowed;
  if (!bad)
    return true;
  const char *uses;
  if (bad & B_STATE)
    uses = arena_printf(&S->cc->arena, "state '%s'", lower_first_state(S, e));
  else if (bad & B_INDEP)
    uses = arena_printf(&S->cc->arena, "the independent variable '%s'",
                        S->m->indep);
  else if (bad & B_UNKNOWN)
    uses = "an unknown";
  else if (bad & B_AGG)
    uses = "an aggregate (integral, min, max)";
  else if (bad & B_END)
    uses = "a value at a phase end";
  else
    uses = "a parameter";
  const char *hint =
      arena_printf(&S->cc->arena, "%s may use %s", what, allowed_text);
  if (allowed == (B_PARAM | B_UNKNOWN | B_AGG) && (bad & (B_STATE | B_INDEP)))
    hint = "in an output, use a state at a phase end, x(neck.end), or "
           "an aggregate such as integral(f), min(x), max(x)";
  err(S, n->loc, hint, "%s depends on %s", what, uses);
  return false;
}

/* ------------------------------------------------------ declarations */

void lower_declare(Sema *S, const char *name, Loc loc, NameKind kind,
                    int index) {
  Name *old = lower_lookup(S, name);
  if (old) {
    diag_error(S->cc, loc,
               arena_printf(
                   &S->cc->arena, "first defined at line %d, column %d as a %s",
                   old->loc.line, old->loc.col, lower_kind_name(old->kind)),
               "duplicate definition of '%s'", name);
    return;
  }
  if (lower_find_builtin(name) || !strcmp(name, "pi")) {
    diag_error(S->cc, loc, "pick another name", "'%s' is a built-in name", name);
    return;
  }
  Name *nm = arena_alloc(&S->cc->arena, sizeof *nm);
  nm->name = name;
  nm->loc = loc;
  nm->kind = kind;
  nm->index = index;
  vec_push(&S->cc->arena, &S->names, nm);
  lower_index_name(S, nm);
}

