/*
 * sema.h -- the checker's private header: the state of one check (Sema),
 * shared by lower.c, check.c and stage.c, then a section per file.
 *
 *   lower.c  the name table and the lowering of expressions to DAG nodes
 *   check.c  the checking passes, check_spec (the pass main.c calls)
 *   stage.c  a preparation stage as data: freed, fixed, its run
 *
 * dump.c (the --dump=ast and --dump=model printers) needs only memc.h and
 * ast.h.
 */
#ifndef MEMC_SEMA_H
#define MEMC_SEMA_H

#include "ast.h"

#define PI 3.14159265358979323846

typedef enum NameKind {
  K_PARAM, K_UNKNOWN, K_STATE, K_INDEP, K_LET, K_PHASE, K_OUTPUT, K_STAGE,
} NameKind;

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
  Stmt *default_of;  /* the param whose default is being evaluated */
} Sema;


#define err(S, loc, hint, ...)                                            \
  do {                                                                    \
    if (!(S)->mute)                                                       \
      diag_error((S)->cc, loc, hint, __VA_ARGS__);                        \
  } while (0)

#define ALLOC(A, p, count) \
  ((p) = arena_alloc(A, ((size_t)(count) + 1) * sizeof *(p)))

static inline Expr *num(Sema *S, double v) { return dag_num(S->cc, v); }
static inline Expr *bin(Sema *S, ExprKind k, Expr *a, Expr *b) {
  return dag_binary(S->cc, k, a, b);
}
static inline Expr *zero(Sema *S) { return dag_num(S->cc, 0.0); }

/* The largest step count of a sweep and point count of a continuation. */
enum { MAX_STEPS = 1000000 };

/* ----------------------------------------------------------- lower.c */
const char *lower_a_kind(NameKind k);          /* "a param", ... */
const char *lower_plural(Sema *S, int n, const char *word); /* "3 states" */
void lower_declare(Sema *S, const char *name, Loc loc, NameKind kind,
                   int index);                  /* reports duplicates */
Name *lower_lookup(Sema *S, const char *name);  /* NULL: not declared */
int lower_find_phase(Sema *S, const char *name, Loc loc); /* -1: reported */
/* a constant expression (numbers, pi, functions), reported if it is not */
bool lower_const_eval(Sema *S, Node *n, double *v, const char *what);
bool lower_const_int(Sema *S, Node *n, int lo, int hi, int *out,
                     const char *what);
/* n as a DAG in phase k, for context w (what it may contain is checked
 * by the caller with lower_check_kinds on the variable kinds it has) */
Expr *lower_expr(Sema *S, Node *n, int k, Where w);
unsigned lower_mask_of(Sema *S, Expr *e);       /* B_ bits of e */
bool lower_check_kinds(Sema *S, Expr *e, Node *n, unsigned allowed,
                       const char *what, const char *allowed_text);
Expr *lower_let_value(Sema *S, int li, int k);  /* let li in phase k */
Expr *lower_get_rhs(Sema *S, int k, int j, Loc use); /* state j's ODE */
Expr *lower_at_end(Sema *S, Expr *x, int k, int e);  /* x at end e of k */
Expr *lower_add_agg(Sema *S, AggKind kind, int phase, Expr *q);

/* ----------------------------------------------------------- check.c */
/* (check_spec, the pass, is in memc.h) the values of a continuation, and
 * the message for a stage or continuation naming a non-parameter */
bool check_cont_values(Sema *S, Stmt *s, Cont *c);
void check_not_a_param(Sema *S, Stmt *s, const char *stage);

/* ----------------------------------------------------------- stage.c */
/* the stage st of m (NULL after errors) */
bool stage_make(Sema *S, const Model *m, Stmt *st, Stage *out);

#endif /* MEMC_SEMA_H */
