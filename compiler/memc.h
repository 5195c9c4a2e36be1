/*
 * memc.h -- the one header of the memc compiler, a section per file
 * (chibicc style).  The pipeline, visible in main.c, is
 *
 *   parse (lex.l, parse.y -> AST)  ->  check (check.c, lower.c, stage.c
 *   -> Model of DAG exprs)
 *   ->  differentiate (diff.c)  ->  simplify/CSE (simplify.c, cse.c)
 *   ->  emit (emit.c -> C against runtime/include/memrt.h)  ->  cc
 *
 * Everything a compilation allocates comes from its arena (arena.c, owned
 * by the compiler context Memc and passed explicitly), released at once
 * when the compilation ends; nothing is freed piecemeal.  Every exported
 * function carries its module prefix (arena_, diag_, memo_/memc_/dag_,
 * lex_/parse_, lower_, check_, stage_, dump_, diff_, simp_, cse_, emit_,
 * drv_); everything else is static.
 * The checker's internal interface (lower.c, check.c, stage.c) is in
 * sema.h.
 */
#ifndef MEMC_H
#define MEMC_H

#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

/* ---------------------------------------------------------------- arena.c
 * An arena: blocks carved from chunks, all released at once.  A value its
 * owner passes explicitly (Memc owns the arena of a compilation); {0} is
 * an empty arena, and arena_release leaves it empty again.              */
typedef struct ArenaChunk ArenaChunk;
typedef struct Arena {
  ArenaChunk *chunks; /* newest first; the head is the one carved from */
} Arena;
/* zeroed, never NULL (aborts cleanly on OOM) */
void *arena_alloc(Arena *A, size_t size);
char *arena_strdup(Arena *A, const char *s);
char *arena_strndup(Arena *A, const char *s, size_t n);
char *arena_printf(Arena *A, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
void arena_release(Arena *A); /* frees every block; A is empty after */

/* Growable array of pointers, arena-backed. */
typedef struct Vec {
  void **data;
  int len, cap;
} Vec;
void vec_push(Arena *A, Vec *v, void *p); /* grows from A */

/* ----------------------------------------------------------------- diag.c */
typedef struct Loc {
  int line, col; /* 1-based; line 0 = no location */
} Loc;

/* The source being compiled (for carets and spec_source). */
typedef struct Source {
  const char *path;
  const char *text;
  size_t len;
} Source;

/* Diagnostics of one compilation (counts, where they go). */
typedef struct Diag {
  const Source *src;
  int n_errors, n_warnings;
  FILE *fp;     /* NULL: count only */
} Diag;

typedef struct Memc Memc; /* the compiler context, below dag.c */

/* file:line:col: error: MSG, then the source line, a caret, and the hint
 * (may be NULL).  Errors are counted; compilation stops after check. */
void diag_error(Memc *cc, Loc loc, const char *hint, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
void diag_warn(Memc *cc, Loc loc, const char *hint, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
int diag_errors(const Memc *cc);
int diag_warnings(const Memc *cc);
/* where diagnostics go (memc_init: stderr; NULL: count only) */
void diag_set_output(Memc *cc, FILE *fp);
/* "did you mean X?" helper: the closest candidate by edit distance, or NULL */
const char *diag_suggest(const char *name, const char *const *cands, int n);

/* ------------------------------------------------------------------ dag.c
 * Expressions are hash-consed DAG nodes: structurally equal expressions
 * are the same pointer, so CSE over emitted code is pointer identity.   */
typedef enum ExprKind {
  E_NUM,  /* num */
  E_VAR,  /* vk, index */
  E_ADD, E_SUB, E_MUL, E_DIV, E_POW, /* a op b */
  E_NEG,  /* -a */
  E_CALL, /* fn(a [, b]) */
  E_COND, /* a > 0 ? b : c -- only from abs/min/max/step lowering */
} ExprKind;

typedef enum VarKind {
  V_INDEP,   /* the independent variable t                                */
  V_STATE,   /* y[index]                                                   */
  V_PARAM,   /* par[index]                                                 */
  V_UNKNOWN, /* unk[index]                                                 */
  V_END,     /* ends[index]: state value at a phase end, (2k+e)*n + j      */
  V_AGG,     /* agg[index]: an output aggregate                            */
} VarKind;

/* The function table, in one place.  Columns:
 *   E      the enum tail (F_E)
 *   NAME   the spelling in a spec and in dumps
 *   ARGS   the argument list shown in messages (its arity: ARITY)
 *   C      the C spelling emitted (math.h, or the emitted memc_sign and
 *          memc_logistic)
 *   FOLD   constant folding (simplify.c), an expression in doubles a, b;
 *          the same libm the generated program calls
 *   D      the derivative rule (diff.c): static Expr *D(Diff *, Expr *e,
 *          Expr *da, Expr *db), da/db the operands' derivatives (NULL: 0)
 *   USER   callable from a spec (sign only arises from d abs, logistic
 *          from step and window)
 * logistic(w) = 1/(1 + exp(w)) = 0.5*(1 - tanh(w/2)) is step's lowering
 * (lower.c), cut to its limits 0 and 1 beyond |w| > 44, where exp(-44)
 * = 7.8e-20 is below half an ulp of 1: no libm call there (most of a
 * mesh lies beyond a sharp edge) and the value at worst 7.8e-20 from the
 * exact one; exp never overflows.  MEMC_LOGISTIC is the C the generated
 * memc_logistic and constant folding share (emit.c, dag.c).           */
#define MEMC_LOGISTIC_CUT 44.0
#define MEMC_LOGISTIC(w)                                                      \
  ((w) > MEMC_LOGISTIC_CUT ? 0.0                                              \
   : (w) < -MEMC_LOGISTIC_CUT ? 1.0 : 1.0 / (1.0 + exp(w)))
#define MEMC_FUNCS(X)                                                          \
  X(SIN,   "sin",   1, "x",    "sin",       sin(a),       d_sin,   1)          \
  X(COS,   "cos",   1, "x",    "cos",       cos(a),       d_cos,   1)          \
  X(TAN,   "tan",   1, "x",    "tan",       tan(a),       d_tan,   1)          \
  X(EXP,   "exp",   1, "x",    "exp",       exp(a),       d_exp,   1)          \
  X(LOG,   "log",   1, "x",    "log",       log(a),       d_log,   1)          \
  X(SQRT,  "sqrt",  1, "x",    "sqrt",      sqrt(a),      d_sqrt,  1)          \
  X(ABS,   "abs",   1, "x",    "fabs",      fabs(a),      d_abs,   1)          \
  X(SINH,  "sinh",  1, "x",    "sinh",      sinh(a),      d_sinh,  1)          \
  X(COSH,  "cosh",  1, "x",    "cosh",      cosh(a),      d_cosh,  1)          \
  X(TANH,  "tanh",  1, "x",    "tanh",      tanh(a),      d_tanh,  1)          \
  X(ASIN,  "asin",  1, "x",    "asin",      asin(a),      d_asin,  1)          \
  X(ACOS,  "acos",  1, "x",    "acos",      acos(a),      d_acos,  1)          \
  X(ATAN,  "atan",  1, "x",    "atan",      atan(a),      d_atan,  1)          \
  X(ATAN2, "atan2", 2, "y, x", "atan2",     atan2(a, b),  d_atan2, 1)          \
  X(ASINH, "asinh", 1, "x",    "asinh",     asinh(a),     d_asinh, 1)          \
  X(ACOSH, "acosh", 1, "x",    "acosh",     acosh(a),     d_acosh, 1)          \
  X(ATANH, "atanh", 1, "x",    "atanh",     atanh(a),     d_atanh, 1)          \
  /* sign keeps 0, -0 and NaN */                                              \
  X(SIGN,  "sign",  1, "x",    "memc_sign",                                    \
    (a > 0 ? 1.0 : a < 0 ? -1.0 : a),                   d_sign,  0)          \
  X(LOGISTIC, "logistic", 1, "w", "memc_logistic",                             \
    MEMC_LOGISTIC(a),                                   d_logistic, 0)

typedef enum Func {
#define MEMC_FUNC_ENUM(E, NAME, ARITY, ARGS, C, FOLD, D, USER) F_##E,
  MEMC_FUNCS(MEMC_FUNC_ENUM)
#undef MEMC_FUNC_ENUM
  F__COUNT
} Func;

typedef struct Expr Expr;
struct Expr {
  ExprKind kind;
  VarKind vk;   /* E_VAR */
  int index;    /* E_VAR */
  Func fn;      /* E_CALL */
  double num;   /* E_NUM */
  Expr *a, *b, *c;
  unsigned hash;
  int id;       /* creation order: children always have smaller ids */
};

/* A memo over node ids, valid for one epoch: the pattern every pass
 * needs (one scratch array reused by many calls, so a fresh array per
 * call does not cost calls x nodes).  memo_begin opens an epoch covering
 * the nodes that exist now; nodes created later are never memoised. */
typedef struct Memo {
  Expr **val;      /* [cap] the result, valid when stamp[id] == epoch */
  unsigned *stamp; /* [cap] */
  int cap;
  unsigned epoch;
  int n;           /* ids below n are memoised in this epoch */
} Memo;
void memo_begin(Memc *cc, Memo *mo);
/* true and *out set if e has a result in this epoch */
bool memo_get(const Memo *mo, const Expr *e, Expr **out);
/* record e's result (a no-op for nodes newer than the epoch) */
void memo_put(Memo *mo, const Expr *e, Expr *r);
/* mark e visited (memo_get then gives true, *out NULL) */
void memo_mark(Memo *mo, const Expr *e);

/* The hash-consing table. */
typedef struct Dag {
  Expr **table;
  unsigned cap, len; /* cap a power of two */
  int next_id;
} Dag;

/* The compiler context: everything one compilation changes, passed
 * explicitly to every pass (the compiler has no file-scope mutable
 * state).  memc_init starts a compilation of src (NULL for a hand-built
 * model) with an empty arena; whoever called it releases the arena
 * (arena_release(&cc->arena)) when the compilation's results are no
 * longer needed, before calling memc_init on cc again. */
struct Memc {
  Arena arena; /* every allocation of this compilation */
  Diag diag;
  Dag dag;
  Memo dep;  /* dag_depends' visited marks */
  Memo diff; /* diff_expr's derivatives */
  Memo simp; /* simplify.c's results */
};
void memc_init(Memc *cc, const Source *src);

Expr *dag_num(Memc *cc, double v);
Expr *dag_var(Memc *cc, VarKind vk, int index);
Expr *dag_binary(Memc *cc, ExprKind k, Expr *a, Expr *b); /* E_ADD..E_POW */
Expr *dag_neg(Memc *cc, Expr *a);
Expr *dag_call(Memc *cc, Func fn, Expr *a, Expr *b); /* b NULL unless 2-ary */
Expr *dag_cond(Memc *cc, Expr *test, Expr *then, Expr *els);
const char *dag_func_name(Func fn);  /* the spec spelling */
const char *dag_func_c(Func fn);     /* the C spelling */
int dag_func_arity(Func fn);
double dag_func_fold(Func fn, double a, double b); /* fn(a[, b]) in libm */
/* Replace variables: returns e with every E_VAR for which map returns
 * non-NULL replaced (used to instantiate lets and phase-end values). */
Expr *dag_subst(Memc *cc, Expr *e,
                Expr *(*map)(void *ctx, VarKind vk, int index), void *ctx);
bool dag_depends(Memc *cc, Expr *e, VarKind vk, int index);
void dag_print(FILE *fp, Expr *e); /* infix, for --dump */
int dag_count(const Memc *cc); /* nodes so far: ids are 0..dag_count()-1 */
void dag_print_num(FILE *fp, double v); /* shortest exact, nan, inf, -inf */
/* finite v, shortest "%.{15,16,17}g" that reads back exactly */
void dag_format_num(char *buf, size_t size, double v);

/* ------------------------------------------------- check.c (and dump.c)
 * The checked model: everything the back end needs, with every expression
 * fully expanded (lets inlined, helpers lowered) into DAG nodes.         */
typedef struct Sym {
  const char *name, *unit, *doc;
  Loc loc;
  double value;   /* params: default */
  Expr *init;     /* unknowns: initial value expression (params only) */
} Sym;

typedef struct Phase {
  const char *name;
  Loc loc;
  Expr *start, *len; /* of params and unknowns */
  int nodes;
  double cluster;
} Phase;

typedef struct Cond {
  Expr *g;        /* residual, of V_END, V_PARAM, V_UNKNOWN */
  Loc loc;
  const char *text; /* as written, for messages */
} Cond;

/* The aggregate kinds, by the values and names of memrt.h's mrt_agg_kind
 * (the compiler includes nothing of the runtime; emit.c writes the
 * MRT_AGG_ names into the generated tables). */
typedef enum AggKind {
  AGG_START = 0, AGG_END = 1, AGG_INTEGRAL = 2, AGG_MIN = 3, AGG_MAX = 4,
  AGG__COUNT
} AggKind;

typedef struct Agg {
  AggKind kind;
  int phase;      /* -1: all */
  int expr;       /* index into Model.oexpr */
} Agg;

typedef struct Output {
  Sym sym;
  Expr *value;    /* of V_AGG, V_PARAM, V_UNKNOWN */
  int d_num, d_den; /* sweep derivative outputs, else -1 */
} Output;

/* A default continuation (`continue` in a spec; mrt_continuation in
 * memrt.h).  on = false: none.  from NaN: start at the parameter's value
 * when it begins; step, max_step, max_points 0: the runtime's default. */
typedef struct Cont {
  bool on;
  int param;
  double from, to, step, max_step;
  int max_points;
  int line; /* of the `continue`, for the emitted comment (0: none) */
} Cont;

/* A stage (`stage` in a spec; mrt_stage in memrt_abi.h): the model
 * solved with the parameters free_param[i] in place of the unknowns
 * fix_unknown[i], held at fix_value[i] (both lists in declaration order).
 * Its sweep or continuation is in a stage parameter q: q < n_param the
 * model's parameter q, q = n_param + i the fixed unknown fix_unknown[i]. */
typedef struct Stage {
  const char *name, *doc;
  int line;
  int n_free;
  int *free_param, *fix_unknown;
  double *fix_value;
  int sweep_param; /* -1: no sweep */
  double sweep_from, sweep_to;
  int sweep_steps;
  Cont cont;
} Stage;

typedef struct Model {
  const char *name;
  const char *indep;
  Source src;
  int n_state, n_param, n_unknown, n_phase;
  Sym *states, *params, *unknowns;
  Phase *phases;
  Expr **rhs;     /* [n_phase * n_state] in t, y, par, unk */
  Loc *rhs_loc;   /* [n_phase * n_state] */
  const char **rhs_text;   /* [n_phase * n_state] the ODE as written, or
                              NULL (none: an implied x' = 0, or no text) */
  int n_cond;
  Cond *conds;    /* includes implied continuity rows */
  Expr **guess;   /* [n_phase * n_state] in t, par, unk */
  const char **guess_text; /* [n_phase * n_state] as written, or NULL */
  Loc *guess_loc;          /* [n_phase * n_state] (line 0: none) */
  int n_oexpr;
  Expr **oexpr;   /* in t, y, par, unk (phase-independent) */
  int n_agg;
  Agg *aggs;
  int n_output;
  Output *outputs;
  double rtol, atol;  /* 0: runtime default */
  int max_nodes;      /* 0: runtime default */
  int scheme;         /* mrt_scheme_kind of `solver scheme`; 0: default */
  int sweep_param;    /* -1: none */
  double sweep_from, sweep_to;
  int sweep_steps;
  Cont cont;          /* cont.on: a continuation, and sweep_param is -1 */
  /* Stages, run in this order before the model's own run (data only:
   * they use the model's kernels and its parameter Jacobians). */
  int n_stage;
  Stage *stages;
} Model;

typedef struct Ast Ast; /* parse.y's tree; opaque to the back end */
Ast *parse_file(Memc *cc, const Source *src);   /* NULL after syntax errors */
Model *check_spec(Memc *cc, Ast *ast, const Source *src); /* NULL: errors */
/* dump.c: --dump=ast and --dump=model */
void dump_ast(FILE *fp, Ast *ast);
void dump_model(FILE *fp, const Model *m);

/* ------------------------------------------------------------------ diff.c */
Expr *diff_expr(Memc *cc, Expr *e, VarKind vk, int index); /* d e / d var */

/* Every derivative the runtime needs, dense and row-major as in memrt.h
 * (n states, nu unknowns, m phases, nc = n_cond, ne = 2*m*n ends).
 * An entry the expression does not depend on is the number 0.          */
typedef struct Derivs {
  Expr **dfdy;   /* [m][n][n]  */
  Expr **dfdu;   /* [m][n][nu] */
  Expr **dfdt;   /* [m][n]     */
  Expr **dgde;   /* [nc][ne]   */
  Expr **dgdu;   /* [nc][nu]   */
  Expr **dstart, **dlen; /* [m][nu] */
  /* with respect to the parameters (memrt.h ABI 2: rhs_pjac, bc_pjac,
   * bounds_pjac) */
  Expr **dfdp;   /* [m][n][n_param] */
  Expr **dgdp;   /* [nc][n_param]   */
  Expr **dstart_p, **dlen_p; /* [m][n_param] */
} Derivs;
Derivs *diff_model(Memc *cc, const Model *m);
void diff_dump(FILE *fp, const Model *m, const Derivs *d); /* --dump=deriv */

/* --------------------------------------------------------- simplify.c, cse.c
 * IEEE-safe rewriting: only rules exact for every double, NaN and inf
 * included (x+0 -> x is fine, x*0 -> 0 is not; constant folding is).    */
Expr *simp_expr(Memc *cc, Expr *e);
/* Simplify every expression of the model and its derivatives in place. */
void simp_model(Memc *cc, Model *m, Derivs *d);

/* A straight-line program computing a list of roots with shared temps. */
typedef struct CseProg {
  int n_temp;
  Expr **temps;   /* in evaluation order */
  int n_root;
  Expr **roots;
  int n_slot;     /* node ids covered by slot */
  int *slot;      /* [n_slot] temp index of node id, or -1 */
} CseProg;
CseProg *cse_build(Memc *cc, Expr **roots, int n_root);

/* The straight-line program of every emitted function.  Per-phase
 * functions have m programs, the others one.  Roots, in order:
 *   RHS f[n]; RHS_JAC dfdy[n*n], dfdu[n*nu], dfdt[n]; RHS_PJAC
 *   dfdp[n*n_param]; GUESS y[n]; BC g[nc]; BC_JAC dgde[nc*ne], dgdu[nc*nu];
 *   BC_PJAC dgdp[nc*n_param]; BOUNDS start[m], len[m]; BOUNDS_JAC
 *   dstart[m*nu], dlen[m*nu]; BOUNDS_PJAC dstart[m*n_param],
 *   dlen[m*n_param];
 *   UNK_GUESS unk[nu]; OEXPR q[n_oexpr]; OUTPUT out[n_output];
 *   RHS_FUSED (ABI 4) the roots of RHS, RHS_JAC and RHS_PJAC in that
 *   order, as one program, so the three share their temps (the
 *   transcendental calls above all).                                  */
typedef enum CseFn {
  CSE_RHS, CSE_RHS_JAC, CSE_RHS_PJAC, CSE_GUESS, CSE_BC, CSE_BC_JAC,
  CSE_BC_PJAC, CSE_BOUNDS, CSE_BOUNDS_JAC, CSE_BOUNDS_PJAC, CSE_UNK_GUESS,
  CSE_OEXPR, CSE_OUTPUT, CSE_RHS_FUSED, CSE__COUNT
} CseFn;
typedef struct CseModel {
  CseProg **prog[CSE__COUNT];
  int n_prog[CSE__COUNT];
} CseModel;
CseModel *cse_model(Memc *cc, const Model *m, const Derivs *d);
const char *cse_fn_name(CseFn f); /* the emitted C function's name */
void cse_dump(FILE *fp, const CseModel *cm); /* --dump=cse */

/* ------------------------------------------------------------------ emit.c */
typedef struct Emitted {
  const char *c_source;
} Emitted;
/* The C file for m: the programs of cm, masks from m's dependencies,
 * names and lines.  NULL (after a message) if m is inconsistent.      */
Emitted *emit_c(Memc *cc, const Model *m, const CseModel *cm);
/* One expression in C syntax, naming p's temps t0, t1, ... (also used
 * by --dump=cse).  define: print e's own operation even if e is a temp. */
void emit_expr(FILE *fp, const CseProg *p, const Expr *e, bool define);

/* ------------------------------------------------------------------ main.c */
/* Compile emitted C to an executable against the runtime (build tree or
 * install prefix, found relative to the memc executable). */
int drv_compile(Arena *A, const char *c_path, const char *exe_path);

#endif /* MEMC_H */
