/*
 * ast.h -- the front end's private header: the syntax tree that parse.y
 * builds and sema.c checks, and the token interface between lex.l and
 * parse.y.  The back end sees only the opaque `Ast` of memc.h.
 *
 * The tree is deliberately flat: every list in the surface syntax (`state
 * x, y`, `at a.end: x = 0, y = 1`, `guess ...`) becomes one statement per
 * item, each carrying its own location, so sema walks a single list.
 */
#ifndef MEMC_AST_H
#define MEMC_AST_H

#include "memc.h"

/* ------------------------------------------------------------ expressions */
typedef enum NodeKind {
  N_NUM,   /* num                                                       */
  N_NAME,  /* name                                                      */
  N_PRIME, /* name'  : derivative along the independent variable        */
  N_NEG,   /* -lhs                                                      */
  N_BIN,   /* lhs op rhs, op one of + - * / ^                           */
  N_CALL,  /* name(args...)                                             */
  N_END,   /* name.start / name.end (phase end point), end = 0 / 1      */
} NodeKind;

typedef struct Node Node;
struct Node {
  NodeKind kind;
  Loc loc;
  double num;
  const char *name;
  int op;  /* N_BIN */
  int end; /* N_END */
  Node *lhs, *rhs;
  Vec args; /* N_CALL: Node* */
  bool prime; /* N_CALL: name'(args), a derivative at a phase end */
  int depth; /* nesting depth, bounded so later recursion is safe */
};

/* ------------------------------------------------------------- statements */
typedef enum StmtKind {
  S_PROBLEM,   /* name, doc                                              */
  S_PARAM,     /* name = value [unit] "doc"                              */
  S_UNKNOWN,   /* name = value [unit] "doc"                              */
  S_INDEP,     /* name [unit] "doc"                                      */
  S_STATE,     /* name [unit] "doc"                                      */
  S_LET,       /* name = value                                           */
  S_PHASE,     /* name: indep in [lo, hi] | length value; nodes, cluster */
  S_ODE,       /* [in phase:] [lhs *] name' = value (lhs: coefficient)   */
  S_COND,      /* at phase.end: lhs = rhs                                */
  S_INTERFACE, /* interface phase | phase2: continuous [except names]    */
  S_GUESS,     /* guess [in phase:] name = value                         */
  S_OUTPUT,    /* output name [unit] "doc" = value                       */
  S_SWEEP,     /* sweep name [from lo] to hi steps value (lo NULL: from
                  the parameter's default)                               */
  S_SOLVER,    /* solver name = value                                    */
  S_STAGE,     /* stage name "doc": free names, fix name = value, sweep
                  or continue                                            */
  S_CONT,      /* continue name [from lo] to hi [step value] [max_step
                  max_step] [max_points max_points] (lo NULL as sweep)   */
} StmtKind;

typedef struct Stmt Stmt;
struct Stmt {
  StmtKind kind;
  Loc loc;        /* the keyword (or the name for ODEs)                  */
  const char *name;
  Loc name_loc;
  const char *unit, *doc;
  int n_unit, n_doc; /* how often given (twice is an error)             */
  Node *value;
  /* S_PHASE: bounds given as [lo, hi] (lo, hi) or as `length value`    */
  const char *indep; Loc indep_loc;
  Node *lo, *hi;
  Node *nodes, *cluster;
  /* S_ODE, S_GUESS: phase or NULL; S_COND: phase and end; S_INTERFACE:
   * phase | phase2 */
  const char *phase, *phase2;
  Loc phase_loc, phase2_loc;
  int end;
  Node *lhs, *rhs;  /* S_COND; S_ODE: lhs is the coefficient or NULL */
  Vec except;       /* S_INTERFACE: Node* (N_NAME); S_STAGE: freed names */
  Vec fixes;        /* S_STAGE: Stmt* (name = value) */
  Stmt *sweep;      /* S_STAGE: its S_SWEEP, or NULL */
  Stmt *cont;       /* S_STAGE: its S_CONT, or NULL */
  int n_cont;       /* S_STAGE: how many continues (twice is an error) */
  /* S_CONT: the optional clauses (value is `step`), NULL when not given,
   * and where a clause was given a second time (line 0: never) */
  Node *max_step, *max_points;
  Loc again_loc;
  const char *again; /* the repeated clause's keyword */
  const char *text; /* S_COND, S_ODE, S_GUESS: the item as written;
                       S_PARAM, S_UNKNOWN, S_LET, S_OUTPUT: the value */
  int checked;      /* sema: errors in value already reported */
};

struct Ast {
  Vec stmts; /* Stmt* in source order */
};

/* ---------------------------------------------------------------- tokens
 * lex.l returns these; parse.y maps them to its own token kinds, so the
 * scanner never depends on bison's generated header.                    */
typedef enum TokKind {
  TK_EOF = 0,
  TK_ERROR, /* a byte that starts no token                               */
  TK_IDENT, TK_NUM, TK_STRING, TK_UNIT,
  TK_PROBLEM, TK_PARAM, TK_UNKNOWN, TK_INDEP, TK_STATE, TK_LET, TK_PHASE,
  TK_IN, TK_LENGTH, TK_NODES, TK_CLUSTER, TK_AT, TK_START, TK_END,
  TK_INTERFACE, TK_CONTINUOUS, TK_EXCEPT, TK_GUESS, TK_OUTPUT, TK_SWEEP,
  TK_FROM, TK_TO, TK_STEPS, TK_SOLVER, TK_STAGE, TK_FREE, TK_FIX,
  TK_CONTINUE, TK_STEP, TK_MAX_STEP, TK_MAX_POINTS,
  TK_PUNCT, /* single character in LexState.punct                        */
} TokKind;

typedef struct LexState {
  Arena *arena;          /* where token texts are copied (lex_open's)    */
  const char *src_start; /* for columns and condition text               */
  int line, col;         /* position of the next character              */
  /* the current token */
  Loc loc;
  size_t off, len;       /* byte offset and length in the source         */
  size_t next;           /* offset of the next character                 */
  const char *text;      /* arena copy: IDENT name, STRING/UNIT contents */
  double num;
  int punct;
  const char *err_msg, *err_hint;
} LexState;

/* lex.l: scan src; lex_open returns an opaque scanner, lex_next the next
 * token (filling st, its texts copied into A), lex_close frees it. */
void *lex_open(Arena *A, const Source *src, LexState *st);
int lex_next(void *scanner, LexState *st);
void lex_close(void *scanner);

#endif /* MEMC_AST_H */
