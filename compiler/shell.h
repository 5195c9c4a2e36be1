/*
 * shell.h -- the shell front end of memc (issue 12): a spec whose first
 * keyword is `shell` describes a Kirchhoff-Love shell (docs/shell.md)
 * and is compiled by these files instead of parse.y/check.c:
 *
 *   shell_parse.c  (lexer + recursive descent -> ShellSpec, expressions
 *                   built straight into the DAG with lets inlined)
 *   shell_sema.c   (the built-in surface quantities H, K, J, I1, n as DAG
 *                   expressions of the kinematics; W's gradient and
 *                   Hessian by diff.c, simplified)
 *   shell_emit.c   (C against shell/include/memshell_abi.h, CSE'd)
 *
 * Variables in the DAG: V_STATE 0..17 the kinematics z (memshell_abi.h
 * layout), 18.. the fields q; V_END 0..17 the reference kinematics;
 * V_AGG 0..1 the parametric coordinates u, v; V_PARAM the parameters.
 * emit_expr spells them y[], ends[], agg[], par[], and the emitted
 * kernels name their arguments so.
 */
#ifndef MEMC_SHELL_H
#define MEMC_SHELL_H

#include "memc.h"

enum { SHELL_NK = 18 };

typedef struct ShellEdge {
  int ring;        /* 0 inner, 1 outer */
  Expr *w;
  Loc loc;
  const char *text;
} ShellEdge;

typedef struct ShellFix {
  int kind;        /* 0 displacement, 1 slope (memshell_abi.h) */
  int ring, comp;  /* comp 0 x, 1 y, 2 z */
  Expr *value;     /* of parameters */
  Loc loc;
  const char *text;
} ShellFix;

/* The built-in quantities, as DAG expressions (shell_sema.c). */
typedef struct ShellBuiltins {
  Expr *H, *K, *J, *I1, *n[3];
  Expr *x[3], *X[3], *u, *v;
} ShellBuiltins;

typedef struct ShellSpec {
  const char *name, *title;
  int n_param;
  Sym *params;
  int n_field;
  const char **fields;
  int surface;     /* memshell_surface_kind: 1 cylinder, 2 annulus */
  Expr *dims[2];
  int degree, n_elem[2];
  Expr *energy;
  Loc energy_loc;
  const char *energy_text;
  int n_edge;
  ShellEdge *edges;
  int n_fix;
  ShellFix *fixes;
} ShellSpec;

/* the first word of src (after comments and blanks) is `shell` */
bool shell_is_shell(const Source *src);
/* shell_parse.c: NULL after errors (reported with file:line:col) */
ShellSpec *shell_parse(Memc *cc, const Source *src, const ShellBuiltins *b);
/* shell_sema.c */
void shell_builtins(Memc *cc, ShellBuiltins *b);

typedef struct ShellDerivs {
  int nz;          /* SHELL_NK + n_field */
  Expr **g;        /* [nz] dW/dz of the surface energy */
  Expr **h;        /* [nz*nz] */
  Expr ***eg, ***eh; /* [n_edge][nz], [n_edge][nz*nz] */
} ShellDerivs;
ShellDerivs *shell_diff(Memc *cc, ShellSpec *s);

/* shell_emit.c: the C source of the problem table memshell_problem_NAME */
const char *shell_emit(Memc *cc, const ShellSpec *s, const ShellDerivs *d,
                       const ShellBuiltins *b, const Source *src);

/* the whole shell path for the driver: the C to emit_c (NULL: none, "-":
 * stdout) or to stdout (dump_c), and the program exe (NULL: none) built
 * against libmemshell of this build tree; returns the exit status */
int shell_compile(Memc *cc, const Source *src, const char *emit_c,
                  const char *exe, bool dump_c);

#endif /* MEMC_SHELL_H */
