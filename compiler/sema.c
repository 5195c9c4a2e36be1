/*
 * sema.c -- from the syntax tree to the checked Model of memc.h.
 *
 * Passes, in order: collect declarations (one namespace for every name,
 * so a typo can be matched against all of them); find let cycles on the
 * tree (before any lowering, so lowering may recurse freely); lower the
 * phase bounds; pick the ODE of every (phase, state); lower right-hand
 * sides, conditions, guesses and outputs into DAG nodes; add the implied
 * continuity rows and count.
 *
 * Lowering is context-free: a name becomes the same DAG wherever it is
 * used (a let is lowered once per phase, because a derivative c' depends on
 * the phase's ODEs), and what a context may use (states in an ODE, but
 * only parameters in a phase bound, ...) is checked afterwards on the
 * lowered DAG from the set of variable kinds it contains.  Values at a
 * phase end, x(neck.end), become V_END variables; in outputs those become
 * START/END aggregates, so outputs only ever see V_AGG, V_PARAM and
 * V_UNKNOWN, as the ABI requires.
 */
#include "ast.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846

typedef enum NameKind {
  K_PARAM, K_UNKNOWN, K_STATE, K_INDEP, K_LET, K_PHASE, K_OUTPUT, K_STAGE,
} NameKind;

static const char *const kind_name[] = {
    [K_PARAM] = "param",   [K_UNKNOWN] = "unknown", [K_STATE] = "state",
    [K_INDEP] = "indep",   [K_LET] = "let",         [K_PHASE] = "phase",
    [K_OUTPUT] = "output", [K_STAGE] = "stage",
};

static const char *a_kind(NameKind k) {
  static const char *const a[] = {
      [K_PARAM] = "a param",   [K_UNKNOWN] = "an unknown",
      [K_STATE] = "a state",   [K_INDEP] = "the independent variable",
      [K_LET] = "a let",       [K_PHASE] = "a phase",
      [K_OUTPUT] = "an output", [K_STAGE] = "a stage",
  };
  return a[k];
}

typedef struct Name {
  const char *name;
  NameKind kind;
  int index;
  Loc loc;
  bool used;
} Name;

typedef struct Let {
  Stmt *st;
  int color; /* cycle search: 0 new, 1 on the path, 2 done */
  bool bad;  /* part of a cycle: lowers to 0 */
  Expr **memo; /* [m + 1]: lowered for phase k at k + 1 (0: no phase) */
} Let;

/* What a context may contain, as bits of VarKind. */
enum {
  B_INDEP = 1 << V_INDEP, B_STATE = 1 << V_STATE, B_PARAM = 1 << V_PARAM,
  B_UNKNOWN = 1 << V_UNKNOWN, B_END = 1 << V_END, B_AGG = 1 << V_AGG,
  B_DONE = 1 << 7, /* mask memo: computed */
};

typedef enum Where {
  W_LET,    /* a let body: anything; checked where the let is used */
  W_BOUND,  /* phase bounds */
  W_UNKINIT, W_RHS, W_COND, W_GUESS, W_OEXPR, W_OUTPUT,
} Where;

typedef struct Sema {
  Memc *cc;
  const Source *src;
  Model *m;
  Vec names; /* Name* */
  Stmt *problem, *indep;
  Vec params, unknowns, states, lets, phases, outputs; /* Stmt* */
  Vec odes, conds, interfaces, guesses, sweeps, conts, solvers, stages;
  Let *let;          /* [lets.len] */
  int n, n_param, nu, n_phase; /* states, params, unknowns, phases */
  Stmt **ode_all, **ode_ph; /* [n], [m*n] */
  Expr **rhs;        /* [m*n] */
  int *rhs_state;    /* [m*n]: 0 not lowered, 1 in progress, 2 done */
  bool *rhs_cycle;   /* [m*n]: cycle reported */
  Expr **pstart, **pend; /* [m] lowered bounds */
  int cur_phase;     /* phases below this may be named in W_BOUND */
  int mute;          /* >0: errors are repeats of reported ones */
  Vec oexprs;        /* Expr* */
  Vec aggs;          /* Agg* */
  unsigned char *mask;
  int mask_cap;
  Vec seen;          /* Loc*: prefixes already reported */
  Name **htab;       /* open-addressing index of names (beside the list) */
  size_t hcap, hlen; /* capacity (a power of 2, or 0), entries */
} Sema;

/* --------------------------------------------------------------- helpers */

#define err(S, loc, hint, ...)                                            \
  do {                                                                    \
    if (!(S)->mute)                                                       \
      diag_error((S)->cc, loc, hint, __VA_ARGS__);                        \
  } while (0)

static const char *plural(int n, const char *word) {
  return arena_printf("%d %s%s", n, word, n == 1 ? "" : "s");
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

static void index_name(Sema *S, Name *nm) {
  if (2 * (S->hlen + 1) > S->hcap) { /* grow: at most half full */
    size_t cap = S->hcap ? 2 * S->hcap : 64;
    Name **t = arena_alloc(cap * sizeof *t);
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

static Name *lookup(Sema *S, const char *name) {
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

static const Builtin *find_builtin(const char *name) {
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
static const char *suggest_hint(Sema *S, const char *name, bool funcs) {
  int n = S->names.len + N_BUILTIN + 1;
  const char **c = arena_alloc((size_t)n * sizeof *c);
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
    return arena_printf("did you mean '%s'?", s);
  return "declare it with param, unknown, state or let";
}

static Expr *num(Sema *S, double v) { return dag_num(S->cc, v); }
static Expr *bin(Sema *S, ExprKind k, Expr *a, Expr *b) {
  return dag_binary(S->cc, k, a, b);
}
static Expr *zero(Sema *S) { return dag_num(S->cc, 0.0); }

/* Which variable kinds e contains, memoised by node id (nodes are
 * immutable, so a mask never changes). */
static unsigned mask_of(Sema *S, Expr *e) {
  if (!e)
    return 0;
  if (e->id >= S->mask_cap) {
    int cap = 2 * e->id + 1024;
    unsigned char *m = arena_alloc((size_t)cap);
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
    r = mask_of(S, e->a) | mask_of(S, e->b) | mask_of(S, e->c);
  S->mask[e->id] = (unsigned char)(r | B_DONE);
  return r;
}

/* The first state e depends on, for messages. */
static const char *first_state(Sema *S, Expr *e) {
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

static bool const_eval(Sema *S, Node *n, double *v, const char *what) {
  double a = 0, b = 0;
  switch (n->kind) {
  case N_NUM:
    *v = n->num;
    return true;
  case N_NAME:
    if (!strcmp(n->name, "pi") && !lookup(S, "pi")) {
      *v = PI;
      return true;
    }
    err(S, n->loc, "use a number here; derived quantities belong in a let",
        "%s must be a constant, but '%s' is not", what, n->name);
    return false;
  case N_NEG:
    if (!const_eval(S, n->lhs, &a, what))
      return false;
    *v = -a;
    return true;
  case N_BIN:
    if (!const_eval(S, n->lhs, &a, what) || !const_eval(S, n->rhs, &b, what))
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
      if (!const_eval(S, n->args.data[0], &a, what) ||
          (n->args.len == 2 && !const_eval(S, n->args.data[1], &b, what)))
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

/* The largest step count of a sweep and point count of a continuation. */
enum { MAX_STEPS = 1000000 };

static bool const_int(Sema *S, Node *n, int lo, int hi, int *out,
                      const char *what) {
  double v;
  if (!const_eval(S, n, &v, what))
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

static Expr *lower(Sema *S, Node *n, int k, Where w);

static Expr *end_point(Sema *S, int k, int e) {
  return e ? S->pend[k] : S->pstart[k];
}

static Expr *let_value(Sema *S, int li, int k) {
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
  Expr *e = lower(S, L->st->value, k, W_LET);
  S->mute = mute;
  L->memo[k + 1] = e;
  return e;
}

static Expr *get_rhs(Sema *S, int k, int j, Loc use);

/* d e / d t along the solution in phase k: partial_t plus the chain rule
 * through every state e depends on. */
static Expr *time_derivative(Sema *S, Expr *e, int k, Loc use) {
  Expr *d = diff_expr(S->cc, e, V_INDEP, 0);
  for (int j = 0; j < S->n; j++) {
    if (!dag_depends(S->cc, e, V_STATE, j))
      continue;
    Expr *f = get_rhs(S, k, j, use);
    d = bin(S, E_ADD, d, bin(S, E_MUL, diff_expr(S->cc, e, V_STATE, j), f));
  }
  return d;
}

static Expr *get_rhs(Sema *S, int k, int j, Loc use) {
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
    e = lower(S, ode->value, k, W_RHS);
    if (ode->lhs) /* coef * x' = value */
      e = bin(S, E_DIV, e, lower(S, ode->lhs, k, W_RHS));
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
static Expr *at_end(Sema *S, Expr *x, int k, int e) {
  EndMap em = {S, k, e};
  return dag_subst(S->cc, x, end_map, &em);
}

static int add_oexpr(Sema *S, Expr *e) {
  for (int i = 0; i < S->oexprs.len; i++)
    if (S->oexprs.data[i] == e)
      return i;
  vec_push(&S->oexprs, e);
  return S->oexprs.len - 1;
}

static Expr *add_agg(Sema *S, AggKind kind, int phase, Expr *q) {
  int ex = add_oexpr(S, q);
  for (int i = 0; i < S->aggs.len; i++) {
    Agg *a = S->aggs.data[i];
    if (a->kind == kind && a->phase == phase && a->expr == ex)
      return dag_var(S->cc, V_AGG, i);
  }
  Agg *a = arena_alloc(sizeof *a);
  a->kind = kind;
  a->phase = phase;
  a->expr = ex;
  vec_push(&S->aggs, a);
  return dag_var(S->cc, V_AGG, S->aggs.len - 1);
}

/* true if loc was seen before: one statement prefix (`at nek.end:`)
 * serves several items but deserves one message */
static bool seen_loc(Sema *S, Loc loc) {
  for (int i = 0; i < S->seen.len; i++) {
    Loc *l = S->seen.data[i];
    if (l->line == loc.line && l->col == loc.col)
      return true;
  }
  Loc *l = arena_alloc(sizeof *l);
  *l = loc;
  vec_push(&S->seen, l);
  return false;
}

static int find_phase(Sema *S, const char *name, Loc loc) {
  Name *nm = lookup(S, name);
  if (nm && nm->kind == K_PHASE)
    return nm->index;
  if (nm)
    err(S, loc, NULL, "'%s' is %s, not a phase", name, a_kind(nm->kind));
  else if (!seen_loc(S, loc)) {
    const char **c = arena_alloc((size_t)(S->n_phase + 1) * sizeof *c);
    for (int i = 0; i < S->n_phase; i++)
      c[i] = ((Stmt *)S->phases.data[i])->name;
    const char *s = diag_suggest(name, c, S->n_phase);
    err(S, loc, s ? arena_printf("did you mean '%s'?", s) : NULL,
        "unknown phase '%s'", name);
  }
  return -1;
}

static bool is_phase_name(Sema *S, Node *n) {
  if (n->kind != N_NAME)
    return false;
  Name *nm = lookup(S, n->name);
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
    phase = find_phase(S, pn->name, pn->loc);
    if (phase < 0)
      return zero(S);
  }
  Expr *q = NULL;
  if (phase >= 0) {
    q = lower(S, arg, phase, W_OEXPR);
  } else {
    /* one expression for all phases: it must not differ between them
     * (it can through a derivative c' and per-phase ODEs) */
    for (int k = 0; k < S->n_phase; k++) {
      S->mute += k > 0; /* errors in arg are the same for every phase */
      Expr *qk = lower(S, arg, k, W_OEXPR);
      S->mute -= k > 0;
      if (q && qk != q) {
        err(S, n->loc, arena_printf("name the phase: %s(expr, %s)", n->name,
                                    ((Stmt *)S->phases.data[k])->name),
            "%s(...) differs between phases here (through a derivative "
            "and per-phase ODEs)", n->name);
        return zero(S);
      }
      q = qk;
    }
    if (!q)
      q = zero(S);
  }
  unsigned bad = mask_of(S, q) & (B_END | B_AGG);
  if (bad) {
    err(S, arg->loc, "aggregate the expression along the solution only; "
        "combine aggregates outside: integral(f) / max(x)",
        "%s(...) cannot contain %s", n->name,
        bad & B_AGG ? "another aggregate" : "values at a phase end");
    return zero(S);
  }
  return add_agg(S, kind, phase, q);
}

/* primary: name '(' args ')' */
static Expr *lower_call(Sema *S, Node *n, int k, Where w) {
  const char *f = n->name;
  int na = n->args.len;
  Name *nm = lookup(S, f);
  if (nm) {
    /* x(neck.end): a state, let or indep at a phase end */
    if (nm->kind != K_STATE && nm->kind != K_LET && nm->kind != K_INDEP) {
      err(S, n->loc, NULL, "'%s' is %s, not a function", f,
          a_kind(nm->kind));
      return zero(S);
    }
    Node *a = na == 1 ? n->args.data[0] : NULL;
    if (!a || a->kind != N_END) {
      err(S, n->loc, arena_printf("write %s(phase.start) or %s(phase.end)",
                                  f, f),
          "%s '%s' can only be evaluated at a phase end", kind_name[nm->kind],
          f);
      return zero(S);
    }
    if (w != W_COND && w != W_OUTPUT && w != W_LET) {
      err(S, n->loc, "an ODE, guess or bound sees the current point only",
          "values at a phase end such as %s(%s.%s) can only be used in "
          "conditions and outputs", f, a->name, a->end ? "end" : "start");
      return zero(S);
    }
    int ph = find_phase(S, a->name, a->loc);
    if (ph < 0)
      return zero(S);
    Node name = *n;
    name.kind = N_NAME;
    Expr *x = lower(S, &name, ph, W_LET);
    return at_end(S, x, ph, a->end);
  }
  const Builtin *b = find_builtin(f);
  if (!b) {
    err(S, n->loc, suggest_hint(S, f, true), "unknown function '%s'", f);
    return zero(S);
  }
  if (na < b->min_args || na > b->max_args) {
    const char *want =
        b->min_args == b->max_args
            ? plural(b->min_args, "argument")
            : arena_printf("%d or %d arguments", b->min_args, b->max_args);
    err(S, n->loc, arena_printf("usage: %s", b->usage),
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
        find_phase(S, pn->name, pn->loc);
      else
        err(S, pn->loc, arena_printf("usage: %s", b->usage),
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
    a[i] = lower(S, n->args.data[i], k, w);
  Func fn;
  if (spec_func(f, &fn)) /* the arity is checked above */
    return dag_call(S->cc, fn, a[0], dag_func_arity(fn) == 2 ? a[1] : NULL);
  if (!strcmp(f, "pow"))
    return bin(S, E_POW, a[0], a[1]);
  if (!strcmp(f, "min"))
    return dag_cond(S->cc, bin(S, E_SUB, a[0], a[1]), a[1], a[0]);
  if (!strcmp(f, "max"))
    return dag_cond(S->cc, bin(S, E_SUB, a[0], a[1]), a[0], a[1]);
  if (!strcmp(f, "step")) /* 0.5*(1 + tanh(g*(x - x0))) */
    return bin(S, E_MUL, num(S, 0.5),
               bin(S, E_ADD, num(S, 1.0),
                   dag_call(S->cc, F_TANH,
                            bin(S, E_MUL, a[2], bin(S, E_SUB, a[0], a[1])), NULL)));
  /* window: 0.5*(tanh(g*(x - a)) - tanh(g*(x - b))) */
  return bin(S, E_MUL, num(S, 0.5),
             bin(S, E_SUB,
                 dag_call(S->cc, F_TANH, bin(S, E_MUL, a[3], bin(S, E_SUB, a[0], a[1])),
                          NULL),
                 dag_call(S->cc, F_TANH, bin(S, E_MUL, a[3], bin(S, E_SUB, a[0], a[2])),
                          NULL)));
}

static Expr *lower_name(Sema *S, Node *n, int k, bool prime) {
  Name *nm = lookup(S, n->name);
  if (!nm) {
    if (!strcmp(n->name, "pi"))
      return prime ? zero(S) : num(S, PI);
    if (find_builtin(n->name))
      err(S, n->loc, arena_printf("usage: %s", find_builtin(n->name)->usage),
          "'%s' is a function; call it with arguments", n->name);
    else
      err(S, n->loc, suggest_hint(S, n->name, false), "unknown name '%s'",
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
    e = let_value(S, nm->index, k);
    break;
  case K_PHASE:
    err(S, n->loc, arena_printf("write %s.start or %s.end", n->name, n->name),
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
  if (nm->kind != K_STATE && !(mask_of(S, e) & (B_INDEP | B_STATE)))
    return zero(S); /* constant along the solution */
  if (k < 0) {
    err(S, n->loc, "derivatives are taken along a phase; use them in ODEs, "
        "conditions or aggregates over a phase", "%s' needs a phase here",
        n->name);
    return zero(S);
  }
  if (nm->kind == K_STATE)
    return get_rhs(S, k, nm->index, n->loc);
  return time_derivative(S, e, k, n->loc);
}

static Expr *lower(Sema *S, Node *n, int k, Where w) {
  switch (n->kind) {
  case N_NUM:
    return num(S, n->num);
  case N_NAME:
    return lower_name(S, n, k, false);
  case N_PRIME:
    return lower_name(S, n, k, true);
  case N_NEG:
    return dag_neg(S->cc, lower(S, n->lhs, k, w));
  case N_BIN: {
    Expr *a = lower(S, n->lhs, k, w), *b = lower(S, n->rhs, k, w);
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
    int ph = find_phase(S, n->name, n->loc);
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
static bool check_kinds(Sema *S, Expr *e, Node *n, unsigned allowed,
                        const char *what, const char *allowed_text) {
  unsigned bad = mask_of(S, e) & ~allowed;
  if (!bad)
    return true;
  const char *uses;
  if (bad & B_STATE)
    uses = arena_printf("state '%s'", first_state(S, e));
  else if (bad & B_INDEP)
    uses = arena_printf("the independent variable '%s'", S->m->indep);
  else if (bad & B_UNKNOWN)
    uses = "an unknown";
  else if (bad & B_AGG)
    uses = "an aggregate (integral, min, max)";
  else if (bad & B_END)
    uses = "a value at a phase end";
  else
    uses = "a parameter";
  const char *hint = arena_printf("%s may use %s", what, allowed_text);
  if (allowed == (B_PARAM | B_UNKNOWN | B_AGG) && (bad & (B_STATE | B_INDEP)))
    hint = "in an output, use a state at a phase end, x(neck.end), or "
           "an aggregate such as integral(f), min(x), max(x)";
  err(S, n->loc, hint, "%s depends on %s", what, uses);
  return false;
}

/* ------------------------------------------------------ tree walks */

static void walk_expr(Sema *S, Node *n) {
  if (!n)
    return;
  if (n->kind == N_BIN && n->op == '/' && n->rhs->kind == N_NUM &&
      n->rhs->num == 0.0)
    diag_warn(S->cc, n->loc, "the result is infinite or NaN wherever it is used",
              "division by zero");
  if (n->kind == N_NAME || n->kind == N_PRIME || n->kind == N_CALL) {
    Name *nm = lookup(S, n->name);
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
    Name *nm = lookup(S, n->name);
    if (nm && nm->kind == K_LET)
      vec_push(out, nm);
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
        cyc = arena_printf("%s%s -> ", cyc, S->let[path[d]].st->name);
      }
      cyc = arena_printf("%s%s", cyc, S->let[t].st->name);
      diag_error(S->cc, S->let[t].st->name_loc,
                 "a let may only use lets that do not lead back to it",
                 "cyclic let: %s", cyc);
    } else if (S->let[t].color == 0) {
      let_dfs(S, t, path, depth + 1);
    }
  }
  L->color = 2;
}

/* ------------------------------------------------------ declarations */

static void declare(Sema *S, const char *name, Loc loc, NameKind kind,
                    int index) {
  Name *old = lookup(S, name);
  if (old) {
    diag_error(S->cc, loc, arena_printf("first defined at line %d, column %d as a %s",
                                 old->loc.line, old->loc.col,
                                 kind_name[old->kind]),
               "duplicate definition of '%s'", name);
    return;
  }
  if (find_builtin(name) || !strcmp(name, "pi")) {
    diag_error(S->cc, loc, "pick another name", "'%s' is a built-in name", name);
    return;
  }
  Name *nm = arena_alloc(sizeof *nm);
  nm->name = name;
  nm->loc = loc;
  nm->kind = kind;
  nm->index = index;
  vec_push(&S->names, nm);
  index_name(S, nm);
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
        diag_error(S->cc, s->loc, arena_printf("the first is at line %d",
                                        S->problem->loc.line),
                   "more than one 'problem' statement");
      else
        S->problem = s;
      break;
    case S_INDEP:
      if (S->indep) {
        diag_error(S->cc, s->loc, arena_printf("the first is '%s' at line %d",
                                        S->indep->name, S->indep->loc.line),
                   "more than one independent variable");
      } else {
        S->indep = s;
        declare(S, s->name, s->name_loc, K_INDEP, 0);
      }
      check_meta(S, s);
      break;
    case S_PARAM:
      declare(S, s->name, s->name_loc, K_PARAM, S->params.len);
      vec_push(&S->params, s);
      check_meta(S, s);
      break;
    case S_UNKNOWN:
      declare(S, s->name, s->name_loc, K_UNKNOWN, S->unknowns.len);
      vec_push(&S->unknowns, s);
      check_meta(S, s);
      break;
    case S_STATE:
      declare(S, s->name, s->name_loc, K_STATE, S->states.len);
      vec_push(&S->states, s);
      check_meta(S, s);
      break;
    case S_LET:
      declare(S, s->name, s->name_loc, K_LET, S->lets.len);
      vec_push(&S->lets, s);
      check_meta(S, s);
      break;
    case S_PHASE:
      declare(S, s->name, s->name_loc, K_PHASE, S->phases.len);
      vec_push(&S->phases, s);
      break;
    case S_OUTPUT:
      /* the HDF5 summary keeps the swept value in a column of this name */
      if (strcmp(s->name, "value") == 0)
        diag_error(S->cc, s->name_loc, "rename the output, e.g. 'value_out'",
                   "an output cannot be named 'value': the output file's "
                   "summary uses that name for the swept parameter");
      declare(S, s->name, s->name_loc, K_OUTPUT, S->outputs.len);
      vec_push(&S->outputs, s);
      check_meta(S, s);
      break;
    case S_ODE: vec_push(&S->odes, s); break;
    case S_COND: vec_push(&S->conds, s); break;
    case S_INTERFACE: vec_push(&S->interfaces, s); break;
    case S_GUESS: vec_push(&S->guesses, s); break;
    case S_SWEEP: vec_push(&S->sweeps, s); break;
    case S_CONT: vec_push(&S->conts, s); break;
    case S_SOLVER: vec_push(&S->solvers, s); break;
    case S_STAGE:
      declare(S, s->name, s->name_loc, K_STAGE, S->stages.len);
      vec_push(&S->stages, s);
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
    if (const_eval(S, s->value, &v,
                   arena_printf("the default of param '%s'", s->name)))
      m->params[i].value = v;
  }
  for (int i = 0; i < S->nu; i++) {
    Stmt *s = S->unknowns.data[i];
    m->unknowns[i] = make_sym(s);
    Expr *e = lower(S, s->value, -1, W_UNKINIT);
    if (check_kinds(S, e, s->value, B_PARAM,
                    arena_printf("the initial value of unknown '%s'", s->name),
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
  case E_CALL:
    switch (e->fn) {
    case F_SIN: *v = sin(a); return true;
    case F_COS: *v = cos(a); return true;
    case F_TAN: *v = tan(a); return true;
    case F_EXP: *v = exp(a); return true;
    case F_LOG: *v = log(a); return true;
    case F_SQRT: *v = sqrt(a); return true;
    case F_ABS: *v = fabs(a); return true;
    case F_SINH: *v = sinh(a); return true;
    case F_COSH: *v = cosh(a); return true;
    case F_TANH: *v = tanh(a); return true;
    case F_ASIN: *v = asin(a); return true;
    case F_ACOS: *v = acos(a); return true;
    case F_ATAN: *v = atan(a); return true;
    case F_ATAN2: *v = atan2(a, b); return true;
    default: return false;
    }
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
    const char *what = arena_printf("the bounds of phase '%s'", s->name);
    const char *allowed = "numbers, parameters, unknowns and ends of "
                          "earlier phases";
    Expr *start, *end, *len;
    Expr *prev = k > 0 ? S->pend[k - 1] : num(S, 0.0);
    int e0 = diag_errors(S->cc);
    if (s->lo) {
      if (S->indep && strcmp(s->indep, S->indep->name))
        diag_error(S->cc, s->indep_loc,
                   arena_printf("write %s in [a, b]", S->indep->name),
                   "'%s' is not the independent variable", s->indep);
      start = lower(S, s->lo, -1, W_BOUND);
      end = lower(S, s->hi, -1, W_BOUND);
      if (!check_kinds(S, start, s->lo, B_PARAM | B_UNKNOWN, what, allowed))
        start = prev;
      if (!check_kinds(S, end, s->hi, B_PARAM | B_UNKNOWN, what, allowed))
        end = bin(S, E_ADD, start, num(S, 1.0));
      if (k > 0 && start != prev && diag_errors(S->cc) == e0) {
        Stmt *ps = S->phases.data[k - 1];
        diag_error(S->cc, s->lo->loc,
                   arena_printf("write %s in [%s.end, ...] or use "
                                "`length ...`", S->m->indep, ps->name),
                   "phase '%s' must start where phase '%s' ends (phases are "
                   "laid end to end)", s->name, ps->name);
        start = prev;
      }
      len = bin(S, E_SUB, end, start);
    } else {
      start = prev;
      len = lower(S, s->value, -1, W_BOUND);
      if (!check_kinds(S, len, s->value, B_PARAM | B_UNKNOWN,
                       arena_printf("the length of phase '%s'", s->name),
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
      const_int(S, s->nodes, 2, 10000000, &p->nodes,
                arena_printf("the node count of phase '%s'", s->name));
    if (s->cluster) {
      double c = 0;
      if (const_eval(S, s->cluster, &c,
                     arena_printf("the clustering of phase '%s'", s->name))) {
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
  Name *nm = lookup(S, name);
  if (nm && nm->kind == K_STATE)
    return nm->index;
  if (nm)
    diag_error(S->cc, loc, "only states have ODEs, guesses and continuity",
               "%s: '%s' is %s, not a state", what, name,
               a_kind(nm->kind));
  else {
    const char **c = arena_alloc((size_t)(S->n + 1) * sizeof *c);
    for (int j = 0; j < S->n; j++)
      c[j] = ((Stmt *)S->states.data[j])->name;
    const char *sg = diag_suggest(name, c, S->n);
    diag_error(S->cc, loc, sg ? arena_printf("did you mean '%s'?", sg) : NULL,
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
      k = find_phase(S, s->phase, s->phase_loc);
      if (k < 0)
        continue;
    }
    if (j < 0)
      continue;
    Stmt **slot = k < 0 ? &S->ode_all[j] : &S->ode_ph[k * n + j];
    if (*slot) {
      diag_error(S->cc, s->name_loc,
                 arena_printf("the first is at line %d, column %d",
                              (*slot)->name_loc.line, (*slot)->name_loc.col),
                 "duplicate ODE for '%s'%s", s->name,
                 k < 0 ? "" : arena_printf(" in phase '%s'", s->phase));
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
                 arena_printf("add `%s' = ...` for every phase, or "
                              "`in %s: %s' = ...`", st->name, ph, st->name),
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
      lower(S, all->value, 0, W_RHS);
      diag_warn(S->cc, all->name_loc, "remove it, or one of the `in` overrides",
                "the shared ODE of '%s' is overridden in every phase",
                all->name);
    }
  }
  for (int k = 0; k < S->n_phase; k++)
    for (int j = 0; j < n; j++) {
      Stmt *ode = S->ode_ph[k * n + j] ? S->ode_ph[k * n + j] : S->ode_all[j];
      Loc loc = ode ? ode->name_loc : ((Stmt *)S->states.data[j])->name_loc;
      Expr *e = get_rhs(S, k, j, loc);
      S->m->rhs[k * n + j] = e;
      S->m->rhs_loc[k * n + j] = loc;
      S->m->rhs_text[k * n + j] = ode ? ode->text : NULL;
      if (ode && ode->checked != 2) {
        ode->checked = 2; /* kinds checked once per statement */
        check_kinds(S, e, ode->value,
                    B_INDEP | B_STATE | B_PARAM | B_UNKNOWN,
                    arena_printf("the ODE of '%s'", ode->name),
                    arena_printf("%s, states, parameters and unknowns",
                                 S->m->indep));
      }
    }
}

static void check_conds(Sema *S, Vec *conds) {
  int n = S->n;
  bool *broken = arena_alloc((size_t)(S->n_phase > 1 ? S->n_phase : 1) * (size_t)n);
  Stmt **iface = arena_alloc((size_t)(S->n_phase > 1 ? S->n_phase : 1) * sizeof *iface);
  /* explicit conditions */
  for (int i = 0; i < S->conds.len; i++) {
    Stmt *s = S->conds.data[i];
    int k = find_phase(S, s->phase, s->phase_loc);
    if (k < 0)
      continue;
    int e0 = diag_errors(S->cc);
    Expr *g = bin(S, E_SUB, lower(S, s->lhs, k, W_COND),
                  lower(S, s->rhs, k, W_COND));
    if (diag_errors(S->cc) > e0)
      continue; /* no cascade from a typo */
    g = at_end(S, g, k, s->end);
    const char *what = "a condition";
    if (!check_kinds(S, g, s->lhs, B_END | B_PARAM | B_UNKNOWN, what,
                     "states at phase ends, parameters and unknowns"))
      continue;
    if (!(mask_of(S, g) & (B_END | B_UNKNOWN))) {
      diag_error(S->cc, s->lhs->loc, "a condition constrains states at phase ends "
                 "or unknowns; this one is fixed by the parameters",
                 "condition '%s' involves no state and no unknown", s->text);
      continue;
    }
    Cond *c = arena_alloc(sizeof *c);
    c->g = g;
    c->loc = s->lhs->loc;
    c->text = arena_printf("at %s.%s: %s", s->phase, s->end ? "end" : "start",
                           s->text);
    vec_push(conds, c);
  }
  /* interfaces that break continuity */
  for (int i = 0; i < S->interfaces.len; i++) {
    Stmt *s = S->interfaces.data[i];
    int a = find_phase(S, s->phase, s->phase_loc);
    int b = find_phase(S, s->phase2, s->phase2_loc);
    if (a < 0 || b < 0)
      continue;
    if (b != a + 1) {
      diag_error(S->cc, s->phase_loc,
                 "interfaces join consecutive phases in declaration order",
                 "phases '%s' and '%s' do not meet", s->phase, s->phase2);
      continue;
    }
    if (iface[a]) {
      diag_error(S->cc, s->loc, arena_printf("the first is at line %d",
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
      Cond *c = arena_alloc(sizeof *c);
      c->g = bin(S, E_SUB, dag_var(S->cc, V_END, (2 * k + 1) * n + j),
                 dag_var(S->cc, V_END, (2 * k + 2) * n + j));
      c->loc = iface[k] ? iface[k]->loc : ph->loc;
      c->text = arena_printf("continuity of %s at %s|%s",
                             ((Stmt *)S->states.data[j])->name,
                             ((Stmt *)S->phases.data[k])->name, ph->name);
      vec_push(conds, c);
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
  char *msg = arena_printf("%s x %s + %s need %d conditions",
                           plural(S->n, "state"), plural(S->n_phase, "phase"),
                           plural(S->nu, "unknown"), need);
  if (S->n_phase > 1)
    msg = arena_printf("%s; continuity gives %d", msg, n_cont);
  msg = arena_printf("%s; %d given", msg, given);
  int d = need - n_cond;
  const char *hint =
      d > 0 ? arena_printf("add %s, or declare %d unknown%s fewer",
                           plural(d, "condition"), d, d == 1 ? "" : "s")
            : arena_printf("remove %s, or solve for %d more unknown%s",
                           plural(-d, "condition"), -d, -d == 1 ? "" : "s");
  Loc loc = S->problem ? S->problem->loc : (Loc){1, 1};
  if (S->conds.len)
    loc = ((Stmt *)S->conds.data[S->conds.len - 1])->lhs->loc;
  diag_error(S->cc, loc, hint, "wrong number of conditions: %s", msg);
}

static void check_guesses(Sema *S) {
  int n = S->n;
  Stmt **g_all = arena_alloc((size_t)n * sizeof *g_all);
  Stmt **g_ph = arena_alloc((size_t)(S->n_phase * n + 1) * sizeof *g_ph);
  for (int i = 0; i < S->guesses.len; i++) {
    Stmt *s = S->guesses.data[i];
    int j = state_index(S, s->name, s->name_loc, "guess");
    int k = -1;
    if (s->phase && (k = find_phase(S, s->phase, s->phase_loc)) < 0)
      continue;
    if (j < 0)
      continue;
    Stmt **slot = k < 0 ? &g_all[j] : &g_ph[k * n + j];
    if (*slot) {
      diag_error(S->cc, s->name_loc, arena_printf("the first is at line %d",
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
        e = lower(S, s->value, k, W_GUESS);
        if (diag_errors(S->cc) == e0 && !check_kinds(S, e, s->value, B_INDEP | B_PARAM | B_UNKNOWN,
                         arena_printf("the guess for '%s'", s->name),
                         arena_printf("%s, parameters and unknowns",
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
  return add_agg(S, side ? AGG_END : AGG_START, k, dag_var(S->cc, V_STATE, j));
}

static int output_index(Sema *S, Node *a, int self) {
  Name *nm = a->kind == N_NAME ? lookup(S, a->name) : NULL;
  if (!nm || nm->kind != K_OUTPUT) {
    const char *hint = "deriv(a, b) takes the names of two outputs";
    if (nm && nm->kind == K_PARAM)
      hint = arena_printf("declare `output %s_out = %s` and use its name",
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
    Expr *e = lower(S, v, S->n_phase > 0 ? 0 : -1, W_OUTPUT);
    if (diag_errors(S->cc) > e0) {
      o->value = zero(S);
      continue;
    }
    if (mask_of(S, e) & B_END) {
      AggMap am = {S};
      e = dag_subst(S->cc, e, agg_map, &am);
    }
    if (!check_kinds(S, e, v, B_PARAM | B_UNKNOWN | B_AGG,
                     arena_printf("output '%s'", s->name),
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
    Name *nm = lookup(S, s->name);
    if (!nm || nm->kind != K_PARAM) {
      const char **c = arena_alloc((size_t)(S->n_param + 1) * sizeof *c);
      for (int p = 0; p < S->n_param; p++)
        c[p] = ((Stmt *)S->params.data[p])->name;
      const char *sg = diag_suggest(s->name, c, S->n_param);
      diag_error(S->cc, s->name_loc,
                 sg ? arena_printf("did you mean '%s'?", sg)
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
    bool ok = !s->lo || const_eval(S, s->lo, &lo, "the start of a sweep");
    ok &= const_eval(S, s->hi, &hi, "the end of a sweep");
    ok &= const_int(S, s->value, 1, MAX_STEPS, &steps,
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
  if (!const_eval(S, n, v, what))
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
static bool cont_values(Sema *S, Stmt *s, Cont *c) {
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
    ok &= const_int(S, s->max_points, 1, MAX_STEPS, &c->max_points,
                    "the max_points of a continuation");
  return ok;
}

/* 'name' of a continue that is not a parameter: say what it is instead */
static void not_a_param(Sema *S, Stmt *s, const char *stage) {
  Name *nm = lookup(S, s->name);
  const char *who = stage ? arena_printf("stage '%s' cannot continue in",
                                         stage)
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
        a_kind(nm->kind));
    return;
  }
  const char **c = arena_alloc((size_t)(S->n_param + 1) * sizeof *c);
  for (int p = 0; p < S->n_param; p++)
    c[p] = ((Stmt *)S->params.data[p])->name;
  const char *sg = diag_suggest(s->name, c, S->n_param);
  err(S, s->name_loc,
      sg ? arena_printf("did you mean '%s'?", sg)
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
      diag_error(S->cc, s->loc, arena_printf("keep either the sweep (line %d) or "
                                      "the continue", sw->loc.line),
                 "a spec has a sweep or a continue, not both");
      continue;
    }
    Name *nm = lookup(S, s->name);
    if (!nm || nm->kind != K_PARAM) {
      not_a_param(S, s, NULL);
      continue;
    }
    Cont c;
    if (cont_values(S, s, &c)) {
      c.on = true;
      c.param = nm->index;
      c.line = s->loc.line;
      m->cont = c;
      m->sweep_param = -1;
    }
  }
}

static void check_solver(Sema *S) {
  static const char *const opts[] = {"rtol", "atol", "max_nodes"};
  Model *m = S->m;
  bool seen[3] = {0};
  for (int i = 0; i < S->solvers.len; i++) {
    Stmt *s = S->solvers.data[i];
    int o = -1;
    for (int k = 0; k < 3; k++)
      if (!strcmp(s->name, opts[k]))
        o = k;
    if (o < 0) {
      const char *sg = diag_suggest(s->name, opts, 3);
      diag_error(S->cc, s->name_loc,
                 sg ? arena_printf("did you mean '%s'?", sg)
                    : "solver options are rtol, atol and max_nodes",
                 "unknown solver option '%s'", s->name);
      continue;
    }
    if (seen[o])
      diag_error(S->cc, s->name_loc, NULL, "solver option '%s' given twice",
                 s->name);
    seen[o] = true;
    if (o == 2) {
      const_int(S, s->value, 2, 100000000, &m->max_nodes, "max_nodes");
      continue;
    }
    double v = 0;
    if (!const_eval(S, s->value, &v, s->name))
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

#define ALLOC(p, count) ((p) = arena_alloc(((size_t)(count) + 1) * sizeof *(p)))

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

static Model *make_stage(Sema *S, const Model *m, Stmt *st) {
  int n_param = m->n_param, nu = m->n_unknown;
  int *free_of = arena_alloc(((size_t)n_param + 1) * sizeof *free_of); /* 1+pos */
  int *fix_of = arena_alloc(((size_t)nu + 1) * sizeof *fix_of);
  double *fix_val = arena_alloc(((size_t)nu + 1) * sizeof *fix_val);
  int e0 = diag_errors(S->cc);
  int n_free = 0, n_fix = 0;
  for (int i = 0; i < st->except.len; i++) {
    Node *x = st->except.data[i];
    Name *nm = lookup(S, x->name);
    if (!nm || nm->kind != K_PARAM) {
      err(S, x->loc, nm && nm->kind == K_UNKNOWN
                         ? "it is solved for already"
                         : "a stage frees parameters (solves for them)",
          nm ? "cannot free '%s': it is %s, not a parameter"
             : "cannot free '%s': no such parameter", x->name,
          nm ? a_kind(nm->kind) : "");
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
    Name *nm = lookup(S, f->name);
    if (!nm || nm->kind != K_UNKNOWN) {
      err(S, f->name_loc, nm && nm->kind == K_PARAM
                              ? "it is fixed already; set its value with "
                                "the sweep or the command line"
                              : "a stage fixes unknowns (holds them constant)",
          nm ? "cannot fix '%s': it is %s, not an unknown"
             : "cannot fix '%s': no such unknown", f->name,
          nm ? a_kind(nm->kind) : "");
      continue;
    }
    if (fix_of[nm->index]) {
      err(S, f->name_loc, NULL, "'%s' is fixed twice", f->name);
      continue;
    }
    double v = 0;
    if (!const_eval(S, f->value, &v,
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
               plural(n_free, "parameter"), plural(n_fix, "unknown"));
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
      not_a_param(S, st->cont, st->name);
    else if (cont_values(S, st->cont, &c)) {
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
      Name *nm = lookup(S, sw->name);
      diag_error(S->cc, sw->name_loc,
                 nm && nm->kind == K_PARAM ? "it is freed in this stage"
                                           : "only parameters (and unknowns "
                                             "fixed by the stage) sweep",
                 "stage '%s' cannot sweep '%s'", st->name, sw->name);
    } else {
      double lo = NAN, hi = 0; /* no `from`: see check_sweep */
      int steps = 0;
      bool ok = !sw->lo || const_eval(S, sw->lo, &lo, "the start of a sweep");
      ok &= const_eval(S, sw->hi, &hi, "the end of a sweep");
      ok &= const_int(S, sw->value, 1, MAX_STEPS, &steps,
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

Model *sema_check(Memc *cc, Ast *ast, const Source *src) {
  if (!ast)
    return NULL;
  int errors0 = diag_errors(cc);
  Sema *S = arena_alloc(sizeof *S);
  S->cc = cc;
  S->src = src;
  Model *m = S->m = arena_alloc(sizeof *m);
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
  ALLOC(m->states, n);
  ALLOC(m->params, S->n_param);
  ALLOC(m->unknowns, S->nu);
  ALLOC(m->phases, n_phase);
  ALLOC(m->rhs, n_phase * n);
  ALLOC(m->rhs_loc, n_phase * n);
  ALLOC(m->rhs_text, n_phase * n);
  ALLOC(m->guess, n_phase * n);
  ALLOC(m->guess_text, n_phase * n);
  ALLOC(m->guess_loc, n_phase * n);
  ALLOC(m->outputs, m->n_output);
  ALLOC(S->ode_all, n);
  ALLOC(S->ode_ph, n_phase * n);
  ALLOC(S->rhs, n_phase * n);
  ALLOC(S->rhs_state, n_phase * n);
  ALLOC(S->rhs_cycle, n_phase * n);
  ALLOC(S->pstart, n_phase);
  ALLOC(S->pend, n_phase);
  ALLOC(S->let, S->lets.len);
  for (int j = 0; j < n; j++)
    m->states[j] = make_sym(S->states.data[j]);
  for (int i = 0; i < S->lets.len; i++) {
    S->let[i].st = S->lets.data[i];
    ALLOC(S->let[i].memo, n_phase + 1);
  }
  for (int i = 0; i < ast->stmts.len; i++)
    walk_stmt(S, ast->stmts.data[i]);
  int *path = arena_alloc(((size_t)S->lets.len + 1) * sizeof *path);
  for (int i = 0; i < S->lets.len; i++)
    if (!S->let[i].color)
      let_dfs(S, i, path, 0);

  check_params(S);
  check_phases(S);
  check_odes(S);
  /* every let is checked once even if unused, so its typos are found */
  for (int i = 0; i < S->lets.len; i++)
    let_value(S, i, 0);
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
  ALLOC(m->conds, conds.len);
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
  ALLOC(m->oexpr, S->oexprs.len);
  for (int i = 0; i < S->oexprs.len; i++)
    m->oexpr[i] = S->oexprs.data[i];
  m->n_agg = S->aggs.len;
  ALLOC(m->aggs, S->aggs.len);
  for (int i = 0; i < S->aggs.len; i++)
    m->aggs[i] = *(Agg *)S->aggs.data[i];
  m->stage_name = "";
  /* stages run in declaration order: the last one is the main model's
   * prep, the one before it that stage's prep, ... */
  for (int i = 0; i < S->stages.len && diag_errors(S->cc) == errors0; i++) {
    Stmt *st = S->stages.data[i];
    Model *pm = make_stage(S, m, st);
    if (pm) {
      pm->prep = m->prep;
      m->prep = pm;
    }
  }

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

/* ------------------------------------------------------------- dumps */

static void dump_node(FILE *fp, Node *n) {
  if (!n) {
    fputs("?", fp);
    return;
  }
  switch (n->kind) {
  case N_NUM: {
    /* the shortest form that reads back exactly */
    char buf[32];
    snprintf(buf, sizeof buf, "%.15g", n->num);
    if (strtod(buf, NULL) != n->num)
      snprintf(buf, sizeof buf, "%.17g", n->num);
    fputs(buf, fp);
    break;
  }
  case N_NAME:
    fputs(n->name, fp);
    break;
  case N_PRIME:
    fprintf(fp, "%s'", n->name);
    break;
  case N_NEG:
    fputs("(-", fp);
    dump_node(fp, n->lhs);
    fputs(")", fp);
    break;
  case N_BIN:
    fputs("(", fp);
    dump_node(fp, n->lhs);
    fprintf(fp, " %c ", n->op);
    dump_node(fp, n->rhs);
    fputs(")", fp);
    break;
  case N_CALL:
    fprintf(fp, "%s(", n->name);
    for (int i = 0; i < n->args.len; i++) {
      if (i)
        fputs(", ", fp);
      dump_node(fp, n->args.data[i]);
    }
    fputs(")", fp);
    break;
  case N_END:
    fprintf(fp, "%s.%s", n->name, n->end ? "end" : "start");
    break;
  }
}

static void dump_meta(FILE *fp, Stmt *s) {
  if (s->unit)
    fprintf(fp, " [%s]", s->unit);
  if (s->doc)
    fprintf(fp, " \"%s\"", s->doc);
}

/* " NAME [from A] to B [step DS] [max_step M] [max_points N]" */
static void dump_cont(FILE *fp, Stmt *s) {
  fprintf(fp, " %s", s->name);
  if (s->lo) {
    fputs(" from ", fp);
    dump_node(fp, s->lo);
  }
  fputs(" to ", fp);
  dump_node(fp, s->hi);
  const char *kw[] = {"step", "max_step", "max_points"};
  Node *v[] = {s->value, s->max_step, s->max_points};
  for (int i = 0; i < 3; i++)
    if (v[i]) {
      fprintf(fp, " %s ", kw[i]);
      dump_node(fp, v[i]);
    }
}

void sema_dump_ast(FILE *fp, Ast *ast) {
  static const char *const names[] = {
      [S_PROBLEM] = "problem", [S_PARAM] = "param", [S_UNKNOWN] = "unknown",
      [S_INDEP] = "indep",     [S_STATE] = "state", [S_LET] = "let",
      [S_PHASE] = "phase",     [S_ODE] = "ode",     [S_COND] = "cond",
      [S_INTERFACE] = "interface", [S_GUESS] = "guess",
      [S_OUTPUT] = "output",   [S_SWEEP] = "sweep", [S_SOLVER] = "solver",
      [S_STAGE] = "stage",     [S_CONT] = "continue",
  };
  if (!ast)
    return;
  for (int i = 0; i < ast->stmts.len; i++) {
    Stmt *s = ast->stmts.data[i];
    fprintf(fp, "%d:%d %s", s->loc.line, s->loc.col, names[s->kind]);
    switch (s->kind) {
    case S_PROBLEM: case S_INDEP: case S_STATE:
      fprintf(fp, " %s", s->name);
      dump_meta(fp, s);
      break;
    case S_PARAM: case S_UNKNOWN: case S_LET: case S_OUTPUT:
      fprintf(fp, " %s", s->name);
      dump_meta(fp, s);
      fputs(" = ", fp);
      dump_node(fp, s->value);
      break;
    case S_PHASE:
      fprintf(fp, " %s: ", s->name);
      if (s->lo) {
        fprintf(fp, "%s in [", s->indep);
        dump_node(fp, s->lo);
        fputs(", ", fp);
        dump_node(fp, s->hi);
        fputs("]", fp);
      } else {
        fputs("length ", fp);
        dump_node(fp, s->value);
      }
      if (s->nodes) {
        fputs(" nodes ", fp);
        dump_node(fp, s->nodes);
      }
      if (s->cluster) {
        fputs(" cluster ", fp);
        dump_node(fp, s->cluster);
      }
      break;
    case S_ODE:
      fprintf(fp, "%s%s%s ", s->phase ? " in " : "",
              s->phase ? s->phase : "", s->phase ? ":" : "");
      if (s->lhs) {
        dump_node(fp, s->lhs);
        fputs(" * ", fp);
      }
      fprintf(fp, "%s' = ", s->name);
      dump_node(fp, s->value);
      break;
    case S_GUESS:
      fprintf(fp, "%s%s%s %s = ", s->phase ? " in " : "",
              s->phase ? s->phase : "", s->phase ? ":" : "", s->name);
      dump_node(fp, s->value);
      break;
    case S_COND:
      fprintf(fp, " at %s.%s: ", s->phase, s->end ? "end" : "start");
      dump_node(fp, s->lhs);
      fputs(" = ", fp);
      dump_node(fp, s->rhs);
      break;
    case S_INTERFACE:
      fprintf(fp, " %s|%s: continuous", s->phase, s->phase2);
      for (int e = 0; e < s->except.len; e++)
        fprintf(fp, "%s%s", e ? ", " : " except ",
                ((Node *)s->except.data[e])->name);
      break;
    case S_SWEEP:
      fprintf(fp, " %s", s->name);
      if (s->lo) {
        fputs(" from ", fp);
        dump_node(fp, s->lo);
      }
      fputs(" to ", fp);
      dump_node(fp, s->hi);
      fputs(" steps ", fp);
      dump_node(fp, s->value);
      break;
    case S_CONT:
      dump_cont(fp, s);
      break;
    case S_SOLVER:
      fprintf(fp, " %s = ", s->name);
      dump_node(fp, s->value);
      break;
    case S_STAGE:
      fprintf(fp, " %s", s->name);
      dump_meta(fp, s);
      fputc(':', fp);
      for (int e = 0; e < s->except.len; e++)
        fprintf(fp, "%s%s", e ? ", " : " free ",
                ((Node *)s->except.data[e])->name);
      for (int e = 0; e < s->fixes.len; e++) {
        Stmt *f = s->fixes.data[e];
        fprintf(fp, "%s%s = ", e ? ", " : " fix ", f->name);
        dump_node(fp, f->value);
      }
      if (s->sweep) {
        fprintf(fp, " sweep %s", s->sweep->name);
        if (s->sweep->lo) {
          fputs(" from ", fp);
          dump_node(fp, s->sweep->lo);
        }
        fputs(" to ", fp);
        dump_node(fp, s->sweep->hi);
        fputs(" steps ", fp);
        dump_node(fp, s->sweep->value);
      }
      if (s->cont) {
        fputs(" continue", fp);
        dump_cont(fp, s->cont);
      }
      break;
    }
    fputc('\n', fp);
  }
}

static void dump_sym(FILE *fp, const char *kind, const Sym *y) {
  fprintf(fp, "%s %s", kind, y->name);
  if (y->unit && *y->unit)
    fprintf(fp, " [%s]", y->unit);
  if (y->doc && *y->doc)
    fprintf(fp, " \"%s\"", y->doc);
}

void sema_dump_model(FILE *fp, const Model *m) {
  static const char *const agg_kind[AGG__COUNT] = {
      [AGG_START] = "start", [AGG_END] = "end", [AGG_INTEGRAL] = "integral",
      [AGG_MIN] = "min", [AGG_MAX] = "max"};
  if (!m)
    return;
  fprintf(fp, "problem %s\nindep %s\n", m->name, m->indep);
  fprintf(fp, "states %d, params %d, unknowns %d, phases %d, conditions %d\n",
          m->n_state, m->n_param, m->n_unknown, m->n_phase, m->n_cond);
  for (int i = 0; i < m->n_param; i++) {
    dump_sym(fp, "param", &m->params[i]);
    fprintf(fp, " = %.17g\n", m->params[i].value);
  }
  for (int i = 0; i < m->n_unknown; i++) {
    dump_sym(fp, "unknown", &m->unknowns[i]);
    fputs(" = ", fp);
    dag_print(fp, m->unknowns[i].init);
    fputc('\n', fp);
  }
  for (int j = 0; j < m->n_state; j++) {
    dump_sym(fp, "state", &m->states[j]);
    fprintf(fp, " (y[%d])\n", j);
  }
  for (int k = 0; k < m->n_phase; k++) {
    const Phase *p = &m->phases[k];
    fprintf(fp, "phase %d %s: start ", k, p->name);
    dag_print(fp, p->start);
    fputs(", length ", fp);
    dag_print(fp, p->len);
    fprintf(fp, ", nodes %d, cluster %g\n", p->nodes, p->cluster);
    for (int j = 0; j < m->n_state; j++) {
      fprintf(fp, "  %s' = ", m->states[j].name);
      dag_print(fp, m->rhs[k * m->n_state + j]);
      fputs("\n", fp);
    }
    for (int j = 0; j < m->n_state; j++) {
      fprintf(fp, "  guess %s = ", m->states[j].name);
      dag_print(fp, m->guess[k * m->n_state + j]);
      fputs("\n", fp);
    }
  }
  for (int i = 0; i < m->n_cond; i++) {
    fprintf(fp, "cond %d (line %d) %s: ", i, m->conds[i].loc.line,
            m->conds[i].text);
    dag_print(fp, m->conds[i].g);
    fputs("\n", fp);
  }
  for (int i = 0; i < m->n_oexpr; i++) {
    fprintf(fp, "oexpr %d = ", i);
    dag_print(fp, m->oexpr[i]);
    fputs("\n", fp);
  }
  for (int i = 0; i < m->n_agg; i++) {
    const Agg *a = &m->aggs[i];
    fprintf(fp, "agg %d = %s of oexpr %d over %s\n", i,
            a->kind >= 0 && a->kind < AGG__COUNT ? agg_kind[a->kind] : "?", a->expr,
            a->phase < 0 ? "all phases" : m->phases[a->phase].name);
  }
  for (int i = 0; i < m->n_output; i++) {
    const Output *o = &m->outputs[i];
    dump_sym(fp, "output", &o->sym);
    if (o->d_num >= 0) {
      fprintf(fp, " = deriv(%s, %s)\n", m->outputs[o->d_num].sym.name,
              m->outputs[o->d_den].sym.name);
    } else {
      fputs(" = ", fp);
      dag_print(fp, o->value);
      fputs("\n", fp);
    }
  }
  if (m->sweep_param >= 0 && isnan(m->sweep_from))
    fprintf(fp, "sweep %s from its value to %g steps %d\n",
            m->params[m->sweep_param].name, m->sweep_to, m->sweep_steps);
  else if (m->sweep_param >= 0)
    fprintf(fp, "sweep %s from %g to %g steps %d\n",
            m->params[m->sweep_param].name, m->sweep_from, m->sweep_to,
            m->sweep_steps);
  if (m->cont.on) {
    const Cont *c = &m->cont;
    fprintf(fp, "continue %s from ", m->params[c->param].name);
    if (isnan(c->from))
      fputs("its value", fp);
    else
      fprintf(fp, "%g", c->from);
    fprintf(fp, " to %g, step %g, max_step %g, max_points %d (0: the "
            "runtime's default)\n", c->to, c->step, c->max_step,
            c->max_points);
  }
  fprintf(fp, "solver rtol %g, atol %g, max_nodes %d\n", m->rtol, m->atol,
          m->max_nodes);
  if (m->prep) {
    fprintf(fp, "prep stage %s (solved first; its answer is the guess "
            "above):\n", m->prep->stage_name);
    sema_dump_model(fp, m->prep);
  }
}
