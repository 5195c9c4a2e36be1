/*
 * shell_parse.c -- lexer and recursive-descent parser of a shell spec
 * (docs/shell.md).  Line-oriented like .mem: one statement a line (a
 * newline inside parentheses continues it), `#` comments.  Expressions
 * are built straight into the hash-consed DAG: parameters become V_PARAM
 * variables, lets are inlined, the built-in surface quantities are the
 * expressions shell_sema.c made, step/window are expanded as in .mem.
 * Statements:
 *   shell NAME ["title"]
 *   param NAME = NUMBER [UNIT] ["doc"]
 *   let NAME = EXPR
 *   surface cylinder radius EXPR length EXPR
 *   surface annulus inner EXPR outer EXPR
 *   surface hemisphere radius EXPR hole EXPR
 *   surface revolve "FILE.h5" step INT scale EXPR
 *   mesh degree INT elements INT x INT [grade NUMBER]
 *   energy W = EXPR
 *   edge inner|outer W = EXPR
 *   fix inner|outer x|y|z [= EXPR]      (a displacement component)
 *   fix inner|outer slope x|y|z          (that component of x_v is 0)
 *   unknown NAME = NUMBER [UNIT] ["doc"]  (a global unknown)
 *   load pressure = EXPR                 (a follower load along n)
 *   load traction inner|outer [xyz] = (EXPR, EXPR, EXPR)
 *                                        (an edge traction per original
 *                                        reference length: e_r e_theta e_z,
 *                                        or x y z with `xyz`)
 *   condition inner|outer EXPR = EXPR    (ring mean of lhs = rhs)
 *   incompressible penalty EXPR [start EXPR]  (J0 = 1, augmented
 *                                       Lagrangian; start: the tension guess)
 *   output NAME [UNIT] ["doc"] = EXPR | integral(EXPR) | mean_inner(EXPR)
 *                                       | mean_outer(EXPR)
 *   sweep NAME from A to B steps N       (the default run)
 *   continue NAME from A to B [step DS] [max_step M] [max_points N]
 *   solver OPT (, OPT)*                  (the default run's solver settings,
 *                                       ABI 6): updates = N [fixed],
 *                                       newton_tol = RTOL, relax NAME = V1 V2 ...
 * All state is in the Parser passed around (no file-scope state).
 */
#include "shell.h"

#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef enum Tok { T_EOF, T_NL, T_ID, T_NUM, T_STR, T_UNIT, T_PUNCT, T_BAD } Tok;

typedef struct Let {
  const char *name;
  Expr *e;
} Let;

typedef struct Parser {
  Memc *cc;
  const Source *src;
  const ShellBuiltins *b;
  size_t pos;
  int line, col;
  int depth;      /* parentheses: newlines are blanks inside */
  /* the current token */
  Tok tok;
  Loc loc;
  size_t off, len;
  double num;
  char punct;     /* T_PUNCT: the character; '^' also for "**" */
  Vec params, lets, fields, edges, fixes; /* Sym*, Let*, char*, ... */
  const char *sweep_name; /* `sweep NAME ...`, resolved at the end */
  Loc sweep_loc;
  const char *cont_name;  /* `continue NAME ...`, likewise */
  Loc cont_loc;
  const char *relax_name; /* `solver relax NAME = ...`, likewise */
  Loc relax_loc;
  Loc updates_loc, tol_loc; /* line 0: not given yet */
  Vec unks, conds, outs;                  /* Sym*, ShellCond*, ShellOut* */
  Vec tracs;                              /* ShellTraction* */
  ShellSpec *s;
} Parser;

/* ---- lexer */

static int peekc(Parser *P, size_t k) {
  return P->pos + k < P->src->len ? (unsigned char)P->src->text[P->pos + k] : -1;
}
static void advc(Parser *P) {
  if (P->src->text[P->pos] == '\n') {
    P->line++;
    P->col = 1;
  } else {
    P->col++;
  }
  P->pos++;
}

static void next(Parser *P) {
  for (;;) {
    int c = peekc(P, 0);
    if (c == '#') {
      while (peekc(P, 0) != -1 && peekc(P, 0) != '\n')
        advc(P);
    } else if (c == ' ' || c == '\t' || c == '\r' ||
               (c == '\n' && P->depth > 0) ||
               (c == '\\' && peekc(P, 1) == '\n')) {
      advc(P);
    } else {
      break;
    }
  }
  P->loc = (Loc){P->line, P->col};
  P->off = P->pos;
  int c = peekc(P, 0);
  if (c == -1) {
    P->tok = T_EOF;
  } else if (c == '\n') {
    advc(P);
    P->tok = T_NL;
  } else if (isalpha(c) || c == '_') {
    while (isalnum(peekc(P, 0)) || peekc(P, 0) == '_')
      advc(P);
    P->tok = T_ID;
  } else if (isdigit(c) || (c == '.' && isdigit(peekc(P, 1)))) {
    const char *start = P->src->text + P->pos;
    char *end;
    P->num = strtod(start, &end);
    size_t n = (size_t)(end - start);
    for (size_t i = 0; i < n; i++)
      advc(P);
    P->tok = T_NUM;
  } else if (c == '"') {
    advc(P);
    while (peekc(P, 0) != -1 && peekc(P, 0) != '"' && peekc(P, 0) != '\n')
      advc(P);
    if (peekc(P, 0) != '"') {
      P->tok = T_BAD;
      diag_error(P->cc, P->loc, "close the string on the same line",
                 "unterminated string");
      return;
    }
    advc(P);
    P->tok = T_STR;
  } else if (c == '[') {
    while (peekc(P, 0) != -1 && peekc(P, 0) != ']' && peekc(P, 0) != '\n')
      advc(P);
    if (peekc(P, 0) != ']') {
      P->tok = T_BAD;
      diag_error(P->cc, P->loc, "a unit is written [pN/nm]",
                 "unterminated unit");
      return;
    }
    advc(P);
    P->tok = T_UNIT;
  } else if (c == '*' && peekc(P, 1) == '*') {
    advc(P);
    advc(P);
    P->tok = T_PUNCT;
    P->punct = '^';
  } else if (strchr("+-*/^(),=", c)) {
    advc(P);
    P->tok = T_PUNCT;
    P->punct = (char)c;
  } else {
    advc(P);
    P->tok = T_BAD;
    diag_error(P->cc, P->loc, NULL, "unexpected character '%c'", c);
  }
  P->len = P->pos - P->off;
}

static const char *tok_text(Parser *P) {
  return arena_strndup(&P->cc->arena, P->src->text + P->off, P->len);
}
static bool is_id(Parser *P, const char *w) {
  return P->tok == T_ID && strlen(w) == P->len &&
         !memcmp(P->src->text + P->off, w, P->len);
}
static bool is_punct(Parser *P, char c) {
  return P->tok == T_PUNCT && P->punct == c;
}
static const char *describe(Parser *P) {
  switch (P->tok) {
  case T_EOF: return "the end of the file";
  case T_NL: return "the end of the line";
  default: return arena_printf(&P->cc->arena, "'%s'", tok_text(P));
  }
}

/* skip to the next line after an error */
static void recover(Parser *P) {
  while (P->tok != T_NL && P->tok != T_EOF)
    next(P);
}

static bool expect_punct(Parser *P, char c, const char *hint) {
  if (is_punct(P, c)) {
    next(P);
    return true;
  }
  diag_error(P->cc, P->loc, hint, "expected '%c', found %s", c, describe(P));
  return false;
}

static bool expect_word(Parser *P, const char *w, const char *hint) {
  if (is_id(P, w)) {
    next(P);
    return true;
  }
  diag_error(P->cc, P->loc, hint, "expected '%s', found %s", w, describe(P));
  return false;
}

/* ---- expressions: precedence climbing; NULL after an error */

static Expr *expr(Parser *P);

static Expr *bin(Parser *P, ExprKind k, Expr *a, Expr *b) {
  return a && b ? dag_binary(P->cc, k, a, b) : NULL;
}

static const char *const builtin_names[] = {
    "H", "K", "J", "I1", "nx", "ny", "nz", "x", "y", "z", "X", "Y", "Z",
    "u", "v", "pi", "J0", "q"};

static Expr *builtin(Parser *P, const char *n) {
  const ShellBuiltins *b = P->b;
  Expr *tab[] = {b->H, b->K, b->J, b->I1, b->n[0], b->n[1], b->n[2],
                 b->x[0], b->x[1], b->x[2], b->X[0], b->X[1], b->X[2],
                 b->u, b->v, dag_num(P->cc, 3.14159265358979323846),
                 b->J0, b->q};
  for (size_t i = 0; i < sizeof tab / sizeof *tab; i++)
    if (!strcmp(n, builtin_names[i]))
      return tab[i];
  return NULL;
}

static Expr *lookup(Parser *P, const char *n) {
  for (int i = 0; i < P->lets.len; i++) {
    Let *l = P->lets.data[i];
    if (!strcmp(l->name, n))
      return l->e;
  }
  for (int i = 0; i < P->params.len; i++)
    if (!strcmp(((Sym *)P->params.data[i])->name, n))
      return dag_var(P->cc, V_PARAM, i);
  for (int i = 0; i < P->fields.len; i++)
    if (!strcmp(P->fields.data[i], n))
      return dag_var(P->cc, V_STATE, SHELL_NK + i);
  for (int i = 0; i < P->unks.len; i++)
    if (!strcmp(((Sym *)P->unks.data[i])->name, n))
      return dag_var(P->cc, V_STATE, SHELL_NK + P->fields.len + i);
  return builtin(P, n);
}

static void undefined(Parser *P, Loc loc, const char *n) {
  const char *c[256];
  int k = 0;
  for (size_t i = 0; i < sizeof builtin_names / sizeof *builtin_names; i++)
    c[k++] = builtin_names[i];
  for (int i = 0; i < P->params.len && k < 200; i++)
    c[k++] = ((Sym *)P->params.data[i])->name;
  for (int i = 0; i < P->lets.len && k < 250; i++)
    c[k++] = ((Let *)P->lets.data[i])->name;
  for (int i = 0; i < P->unks.len && k < 255; i++)
    c[k++] = ((Sym *)P->unks.data[i])->name;
  const char *s = diag_suggest(n, c, k);
  diag_error(P->cc, loc,
             s ? arena_printf(&P->cc->arena, "did you mean '%s'?", s)
               : "names are parameters, unknowns, lets and the built-ins H, "
                 "K, J, J0, I1, nx, ny, nz, x, y, z, X, Y, Z, u, v, q, pi",
             "undefined name '%s'", n);
}

static Expr *call(Parser *P, const char *f, Loc loc) {
  Expr *args[4];
  int n = 0;
  next(P); /* ( */
  P->depth++;
  if (!is_punct(P, ')')) {
    for (;;) {
      Expr *a = expr(P);
      if (!a) {
        P->depth--;
        return NULL;
      }
      if (n < 4)
        args[n] = a;
      n++;
      if (!is_punct(P, ','))
        break;
      next(P);
    }
  }
  P->depth--;
  if (!expect_punct(P, ')', "close the argument list"))
    return NULL;
  Memc *cc = P->cc;
  if (!strcmp(f, "step") || !strcmp(f, "window")) {
    int want = f[0] == 's' ? 3 : 4;
    if (n != want) {
      diag_error(cc, loc, f[0] == 's' ? "step(x, x0, g)" : "window(x, a, b, g)",
                 "%s takes %d arguments, not %d", f, want, n);
      return NULL;
    }
    Expr *half = dag_num(cc, 0.5), *g = args[want - 1];
    Expr *ta = dag_call(cc, F_TANH,
                        dag_binary(cc, E_MUL, g,
                                   dag_binary(cc, E_SUB, args[0], args[1])),
                        NULL);
    if (want == 3)
      return dag_binary(cc, E_MUL, half,
                        dag_binary(cc, E_ADD, dag_num(cc, 1.0), ta));
    Expr *tb = dag_call(cc, F_TANH,
                        dag_binary(cc, E_MUL, g,
                                   dag_binary(cc, E_SUB, args[0], args[2])),
                        NULL);
    return dag_binary(cc, E_MUL, half, dag_binary(cc, E_SUB, ta, tb));
  }
  for (int fn = 0; fn < F__COUNT; fn++) {
    if (strcmp(dag_func_name((Func)fn), f) || fn == F_SIGN ||
        fn == F_LOGISTIC) /* internal: from d abs, from memc's step */
      continue;
    int ar = dag_func_arity((Func)fn);
    if (n != ar) {
      diag_error(cc, loc, NULL, "%s takes %d argument%s, not %d", f, ar,
                 ar == 1 ? "" : "s", n);
      return NULL;
    }
    return dag_call(cc, (Func)fn, args[0], ar == 2 ? args[1] : NULL);
  }
  diag_error(cc, loc, "functions: sin cos tan exp log sqrt abs sinh cosh "
             "tanh asin acos atan atan2 asinh acosh atanh step window",
             "unknown function '%s'", f);
  return NULL;
}

static Expr *primary(Parser *P) {
  Loc loc = P->loc;
  if (P->tok == T_NUM) {
    double v = P->num;
    next(P);
    return dag_num(P->cc, v);
  }
  if (P->tok == T_ID) {
    const char *n = tok_text(P);
    next(P);
    if (is_punct(P, '('))
      return call(P, n, loc);
    Expr *e = lookup(P, n);
    if (!e)
      undefined(P, loc, n);
    return e;
  }
  if (is_punct(P, '(')) {
    P->depth++;
    next(P);
    Expr *e = expr(P);
    P->depth--;
    if (!e || !expect_punct(P, ')', "close the parenthesis"))
      return NULL;
    return e;
  }
  diag_error(P->cc, loc, "an expression: numbers, names, calls, + - * / ^",
             "expected an expression, found %s", describe(P));
  return NULL;
}

static Expr *unary(Parser *P);

static Expr *power(Parser *P) {
  Expr *a = primary(P);
  if (a && is_punct(P, '^')) {
    next(P);
    Expr *b = unary(P); /* right associative, -x^2 = -(x^2) */
    if (!b)
      return NULL;
    /* small integer powers as products keep the derivative simple */
    if (b->kind == E_NUM && b->num == 2.0)
      return dag_binary(P->cc, E_MUL, a, a);
    return dag_binary(P->cc, E_POW, a, b);
  }
  return a;
}

static Expr *unary(Parser *P) {
  if (is_punct(P, '-')) {
    next(P);
    Expr *a = unary(P);
    return a ? dag_neg(P->cc, a) : NULL;
  }
  if (is_punct(P, '+')) {
    next(P);
    return unary(P);
  }
  return power(P);
}

static Expr *term(Parser *P) {
  Expr *a = unary(P);
  while (a && (is_punct(P, '*') || is_punct(P, '/'))) {
    ExprKind k = P->punct == '*' ? E_MUL : E_DIV;
    next(P);
    a = bin(P, k, a, unary(P));
  }
  return a;
}

static Expr *expr(Parser *P) {
  Expr *a = term(P);
  while (a && (is_punct(P, '+') || is_punct(P, '-'))) {
    ExprKind k = P->punct == '+' ? E_ADD : E_SUB;
    next(P);
    a = bin(P, k, a, term(P));
  }
  return a;
}

/* an expression to the end of the statement, with its text */
static Expr *stmt_expr(Parser *P, const char **text) {
  size_t start = P->off;
  Expr *e = expr(P);
  if (text)
    *text = arena_strndup(&P->cc->arena, P->src->text + start, P->off - start);
  if (e && P->tok != T_NL && P->tok != T_EOF) {
    diag_error(P->cc, P->loc, "one statement a line",
               "unexpected %s after the expression", describe(P));
    return NULL;
  }
  return e;
}

/* an expression of parameters only (no kinematics, coordinates, fields;
 * unknowns too when `unknowns`) */
static bool params_only2(Parser *P, Expr *e, Loc loc, const char *what,
                         bool unknowns) {
  int nv = SHELL_NK + P->fields.len + (unknowns ? 0 : P->unks.len);
  for (int i = 0; i < nv; i++)
    if (dag_depends(P->cc, e, V_STATE, i))
      goto bad;
  for (int i = 0; i < 2 * SHELL_NK; i++)
    if (dag_depends(P->cc, e, V_END, i))
      goto bad;
  for (int i = 0; i < 3; i++)
    if (dag_depends(P->cc, e, V_AGG, i))
      goto bad;
  return true;
bad:
  diag_error(P->cc, loc,
             unknowns ? "use numbers, parameters and unknowns only (or "
                        "integral(...), mean_inner(...), mean_outer(...))"
                      : "use numbers and parameters only",
             "%s depends on the %s", what,
             unknowns ? "surface" : "surface or an unknown");
  return false;
}
static bool params_only(Parser *P, Expr *e, Loc loc, const char *what) {
  return params_only2(P, e, loc, what, false);
}

static bool name_free(Parser *P, const char *n, Loc loc) {
  if (lookup(P, n) || !strcmp(n, "W")) {
    diag_error(P->cc, loc, "give another name",
               "'%s' is already defined (or a built-in)", n);
    return false;
  }
  return true;
}

static int ring(Parser *P) {
  if (is_id(P, "inner") || is_id(P, "outer")) {
    int r = is_id(P, "outer");
    next(P);
    return r;
  }
  diag_error(P->cc, P->loc, "the rings are 'inner' (v = 0) and 'outer' (v = 1)",
             "expected a ring, found %s", describe(P));
  return -1;
}

static int int_arg(Parser *P, int lo, const char *what) {
  if (P->tok != T_NUM || P->num != floor(P->num) || P->num < lo ||
      P->num > 100000) {
    diag_error(P->cc, P->loc,
               arena_printf(&P->cc->arena, "an integer >= %d", lo),
               "bad %s: %s", what, describe(P));
    return -1;
  }
  int v = (int)P->num;
  next(P);
  return v;
}

/* ---- statements */

static void st_param(Parser *P, Vec *into) {
  if (P->tok != T_ID) {
    diag_error(P->cc, P->loc, "param NAME = VALUE [UNIT] \"doc\"",
               "expected a parameter name, found %s", describe(P));
    return;
  }
  Loc loc = P->loc;
  const char *n = tok_text(P);
  next(P);
  if (!name_free(P, n, loc) || !expect_punct(P, '=', "param NAME = VALUE"))
    return;
  Loc vloc = P->loc;
  double sign = 1;
  if (is_punct(P, '-')) {
    sign = -1;
    next(P);
  }
  if (P->tok != T_NUM) {
    diag_error(P->cc, vloc, "a parameter's default is a number",
               "expected a number, found %s", describe(P));
    return;
  }
  Sym *s = arena_alloc(&P->cc->arena, sizeof *s);
  s->name = n;
  s->loc = loc;
  s->value = sign * P->num;
  s->unit = "";
  s->doc = "";
  next(P);
  if (P->tok == T_UNIT) {
    s->unit =
        arena_strndup(&P->cc->arena, P->src->text + P->off + 1, P->len - 2);
    next(P);
  }
  if (P->tok == T_STR) {
    s->doc =
        arena_strndup(&P->cc->arena, P->src->text + P->off + 1, P->len - 2);
    next(P);
  }
  vec_push(&P->cc->arena, into, s);
}

static void st_let(Parser *P) {
  if (P->tok != T_ID) {
    diag_error(P->cc, P->loc, "let NAME = EXPR", "expected a name, found %s",
               describe(P));
    return;
  }
  Loc loc = P->loc;
  const char *n = tok_text(P);
  next(P);
  if (!name_free(P, n, loc) || !expect_punct(P, '=', "let NAME = EXPR"))
    return;
  Expr *e = stmt_expr(P, NULL);
  if (!e)
    return;
  Let *l = arena_alloc(&P->cc->arena, sizeof *l);
  l->name = n;
  l->e = e;
  vec_push(&P->cc->arena, &P->lets, l);
}

static void st_surface(Parser *P, Loc loc) {
  ShellSpec *s = P->s;
  if (s->surface) {
    diag_error(P->cc, loc, "one surface a spec", "a second surface");
    return;
  }
  const char *w1, *w2;
  if (is_id(P, "cylinder")) {
    s->surface = 1, w1 = "radius", w2 = "length";
  } else if (is_id(P, "annulus")) {
    s->surface = 2, w1 = "inner", w2 = "outer";
  } else if (is_id(P, "hemisphere")) {
    s->surface = 3, w1 = "radius", w2 = "hole";
  } else if (is_id(P, "revolve")) {
    /* surface revolve "FILE.h5" step K scale S: the meridian (x, y) of
     * step K of an axisymmetric run's HDF5 file, times S, revolved */
    const char *form = "surface revolve \"FILE.h5\" step K scale S";
    next(P);
    if (P->tok != T_STR) {
      diag_error(P->cc, P->loc, form, "expected the HDF5 file's name in quotes, found %s",
                 describe(P));
      return;
    }
    s->surface = 4;
    s->surface_file =
        arena_strndup(&P->cc->arena, P->src->text + P->off + 1, P->len - 2);
    next(P);
    if (!expect_word(P, "step", form) || (s->surface_step = int_arg(P, 0, "step")) < 0 ||
        !expect_word(P, "scale", form))
      return;
    Loc l1 = P->loc;
    s->dims[0] = s->dims[1] = stmt_expr(P, NULL);
    if (s->dims[0])
      params_only(P, s->dims[0], l1, "scale");
    return;
  } else {
    diag_error(P->cc, P->loc, "surfaces: cylinder, annulus, hemisphere, revolve",
               "unknown surface %s", describe(P));
    return;
  }
  next(P);
  static const char *const forms[] = {
      "", "surface cylinder radius R length L", "surface annulus inner RI outer RO",
      "surface hemisphere radius R hole RH"};
  if (!expect_word(P, w1, forms[s->surface]))
    return;
  Loc l1 = P->loc;
  s->dims[0] = expr(P);
  if (!s->dims[0] || !params_only(P, s->dims[0], l1, w1))
    return;
  if (!expect_word(P, w2, forms[s->surface]))
    return;
  Loc l2 = P->loc;
  s->dims[1] = stmt_expr(P, NULL);
  if (s->dims[1])
    params_only(P, s->dims[1], l2, w2);
}

static void st_mesh(Parser *P) {
  ShellSpec *s = P->s;
  const char *hint = "mesh degree P elements NU x NV";
  if (!expect_word(P, "degree", hint) || (s->degree = int_arg(P, 2, "degree")) < 0 ||
      !expect_word(P, "elements", hint) ||
      (s->n_elem[0] = int_arg(P, 3, "element count around")) < 0 ||
      !expect_word(P, "x", hint) ||
      (s->n_elem[1] = int_arg(P, 1, "element count along")) < 0)
    return;
  if (s->n_elem[0] < s->degree + 1)
    diag_error(P->cc, P->loc, "at least degree + 1 elements around",
               "%d elements around are too few for degree %d", s->n_elem[0],
               s->degree);
  if (is_id(P, "grade")) {
    next(P);
    if (P->tok != T_NUM || !(P->num >= 1) || P->num > 1e6) {
      diag_error(P->cc, P->loc, "grade G: the last element along is G times "
                 "the first, 1 <= G <= 1e6 (1: uniform)",
                 "bad grade %s", describe(P));
      return;
    }
    s->grade = P->num;
    next(P);
  }
}

/* a signed number literal (a sweep's ends) */
static bool num_arg(Parser *P, double *v, const char *what) {
  double sign = 1;
  Loc loc = P->loc;
  if (is_punct(P, '-')) {
    sign = -1;
    next(P);
  }
  if (P->tok != T_NUM) {
    diag_error(P->cc, loc, "a number", "bad %s: %s", what, describe(P));
    return false;
  }
  *v = sign * P->num;
  next(P);
  return true;
}

/* sweep NAME from A to B steps N: the program's default run, N + 1
 * solves each from the last (the name is resolved at the end) */
static void st_sweep(Parser *P, Loc loc) {
  ShellSpec *s = P->s;
  const char *hint = "sweep NAME from A to B steps N";
  if (P->sweep_name || P->cont_name) {
    diag_error(P->cc, loc,
               arena_printf(&P->cc->arena, "the first is at line %d",
                            (P->sweep_name ? P->sweep_loc : P->cont_loc).line),
               "a second default run (a spec has one sweep or one continue)");
    return;
  }
  if (P->tok != T_ID) {
    diag_error(P->cc, P->loc, hint, "expected the swept parameter, found %s",
               describe(P));
    return;
  }
  Loc nl = P->loc;
  const char *n = tok_text(P);
  next(P);
  double a, b;
  int steps;
  if (!expect_word(P, "from", hint) || !num_arg(P, &a, "start of the sweep") ||
      !expect_word(P, "to", hint) || !num_arg(P, &b, "end of the sweep") ||
      !expect_word(P, "steps", hint) ||
      (steps = int_arg(P, 1, "step count of the sweep")) < 0)
    return;
  if (a == b) {
    diag_error(P->cc, nl, "give different values after 'from' and 'to'",
               "the sweep of '%s' goes from %g to %g", n, a, b);
    return;
  }
  P->sweep_name = n;
  P->sweep_loc = nl;
  s->sweep_from = a;
  s->sweep_to = b;
  s->sweep_steps = steps;
}

/* continue NAME from A to B [step DS] [max_step M] [max_points N]: the
 * program's default run as a pseudo-arclength continuation (the
 * axisymmetric specs' statement; the name is resolved at the end) */
static void st_continue(Parser *P, Loc loc) {
  ShellSpec *s = P->s;
  const char *hint = "continue NAME from A to B [step DS] [max_step M] "
                     "[max_points N]";
  if (P->sweep_name || P->cont_name) {
    diag_error(P->cc, loc,
               arena_printf(&P->cc->arena, "the first is at line %d",
                            (P->sweep_name ? P->sweep_loc : P->cont_loc).line),
               "a second default run (a spec has one sweep or one continue)");
    return;
  }
  if (P->tok != T_ID) {
    diag_error(P->cc, P->loc, hint,
               "expected the continued parameter, found %s", describe(P));
    return;
  }
  Loc nl = P->loc;
  const char *n = tok_text(P);
  next(P);
  double a, b, ds = 0, dm = 0;
  int np = 0;
  if (!expect_word(P, "from", hint) ||
      !num_arg(P, &a, "start of the continuation") ||
      !expect_word(P, "to", hint) || !num_arg(P, &b, "end of the continuation"))
    return;
  while (P->tok == T_ID) {
    const char *w = tok_text(P);
    Loc wl = P->loc;
    next(P);
    if (!strcmp(w, "step") || !strcmp(w, "max_step")) {
      double v;
      if (!num_arg(P, &v, w))
        return;
      if (!(v > 0)) {
        diag_error(P->cc, wl, "an arclength in the parameter's units, > 0",
                   "%s %g is not positive", w, v);
        return;
      }
      *(!strcmp(w, "step") ? &ds : &dm) = v;
    } else if (!strcmp(w, "max_points")) {
      if ((np = int_arg(P, 1, "max_points")) < 0)
        return;
    } else {
      diag_error(P->cc, wl, hint, "unknown option '%s' of continue", w);
      return;
    }
  }
  if (a == b) {
    diag_error(P->cc, nl, "give different values after 'from' and 'to'",
               "the continuation of '%s' goes from %g to %g", n, a, b);
    return;
  }
  P->cont_name = n;
  P->cont_loc = nl;
  s->cont_from = a;
  s->cont_to = b;
  s->cont_step = ds;
  s->cont_max_step = dm;
  s->cont_max_points = np;
}

/* solver OPT (, OPT)*: the default run's solver settings (ABI 6), each
 * overridden by the command line's option of the same meaning:
 *   updates = N [fixed]       reference updates a solve at most (--updates;
 *                             fixed: a fixed count, --updates-fixed)
 *   newton_tol = RTOL         Newton's relative tolerance (--newton-tol)
 *   relax NAME = V1 V2 ...    after each solve, again at NAME = V1, V2, ...
 *                             (--relax NAME=V1,V2,...; 1 to 8 numbers)
 * Several `solver` lines add up; an option given twice is an error. */
static void solver_twice(Parser *P, Loc at, Loc first, const char *what) {
  diag_error(P->cc, at,
             arena_printf(&P->cc->arena, "the first is at line %d", first.line),
             "solver option '%s' given twice", what);
}

static void st_solver(Parser *P) {
  ShellSpec *s = P->s;
  static const char *const opts[] = {"updates", "newton_tol", "relax"};
  const char *hint = "solver updates = N [fixed], newton_tol = RTOL, relax NAME = V1 V2 ...";
  for (;;) {
    if (P->tok != T_ID) {
      diag_error(P->cc, P->loc, hint, "expected a solver option, found %s",
                 describe(P));
      return;
    }
    Loc ol = P->loc;
    const char *w = tok_text(P);
    next(P);
    if (!strcmp(w, "updates")) {
      if (P->updates_loc.line) {
        solver_twice(P, ol, P->updates_loc, w);
        return;
      }
      if (!expect_punct(P, '=', "solver updates = N [fixed]"))
        return;
      int n = int_arg(P, 0, "reference update count");
      if (n < 0)
        return;
      P->updates_loc = ol;
      s->solver_updates = n;
      if (is_id(P, "fixed")) {
        s->solver_updates_fixed = 1;
        next(P);
      } else if (P->tok == T_ID) {
        diag_error(P->cc, P->loc, "solver updates = N [fixed] (fixed: stop "
                   "after N updates without failing)",
                   "unknown word %s after the update count", describe(P));
        return;
      }
    } else if (!strcmp(w, "newton_tol")) {
      if (P->tol_loc.line) {
        solver_twice(P, ol, P->tol_loc, w);
        return;
      }
      double v;
      if (!expect_punct(P, '=', "solver newton_tol = RTOL") ||
          !num_arg(P, &v, "tolerance"))
        return;
      if (!(v > 0 && v < 1)) {
        diag_error(P->cc, ol, "Newton's tolerance relative to a solve's first "
                   "residual, 0 < RTOL < 1, such as 1e-10",
                   "newton_tol %g must lie in (0, 1)", v);
        return;
      }
      P->tol_loc = ol;
      s->solver_tol = v;
    } else if (!strcmp(w, "relax")) {
      if (P->relax_name) {
        solver_twice(P, ol, P->relax_loc, w);
        return;
      }
      const char *rhint = "solver relax NAME = V1 V2 ... (1 to 8 numbers: "
                          "after each solve, solve again at NAME = V1, then V2...)";
      if (P->tok != T_ID) {
        diag_error(P->cc, P->loc, rhint, "expected the relaxed parameter, "
                   "found %s", describe(P));
        return;
      }
      Loc nl = P->loc;
      const char *n = tok_text(P);
      next(P);
      if (!expect_punct(P, '=', rhint))
        return;
      int k = 0;
      while (P->tok == T_NUM || is_punct(P, '-')) {
        if (k == 8) {
          diag_error(P->cc, P->loc, rhint, "more than 8 values to relax '%s' "
                     "through", n);
          return;
        }
        if (!num_arg(P, &s->relax_values[k], "relaxation value"))
          return;
        k++;
      }
      if (!k) {
        diag_error(P->cc, P->loc, rhint, "expected a number, found %s",
                   describe(P));
        return;
      }
      P->relax_name = n;
      P->relax_loc = nl;
      s->n_relax = k;
    } else {
      const char *sg = diag_suggest(w, opts, 3);
      diag_error(P->cc, ol,
                 sg ? arena_printf(&P->cc->arena, "did you mean '%s'?", sg)
                    : "solver options are updates, newton_tol and relax",
                 "unknown solver option '%s'", w);
      return;
    }
    if (!is_punct(P, ','))
      return;
    next(P);
  }
}

static Expr *energy_rhs(Parser *P, const char **text) {
  if (!expect_word(P, "W", "energy W = EXPR") ||
      !expect_punct(P, '=', "energy W = EXPR"))
    return NULL;
  return stmt_expr(P, text);
}

static void st_edge(Parser *P, Loc loc) {
  int r = ring(P);
  if (r < 0)
    return;
  ShellEdge *e = arena_alloc(&P->cc->arena, sizeof *e);
  e->ring = r;
  e->loc = loc;
  e->w = energy_rhs(P, &e->text);
  if (e->w)
    vec_push(&P->cc->arena, &P->edges, e);
}

static void st_fix(Parser *P, Loc loc) {
  int r = ring(P);
  if (r < 0)
    return;
  int kind = 0;
  if (is_id(P, "slope")) {
    kind = 1;
    next(P);
  }
  int comp = is_id(P, "x") ? 0 : is_id(P, "y") ? 1 : is_id(P, "z") ? 2 : -1;
  if (comp < 0) {
    diag_error(P->cc, P->loc, "components: x, y, z",
               "expected a displacement component, found %s", describe(P));
    return;
  }
  next(P);
  ShellFix *f = arena_alloc(&P->cc->arena, sizeof *f);
  f->ring = r;
  f->comp = comp;
  f->loc = loc;
  f->kind = kind;
  f->value = dag_num(P->cc, 0.0);
  f->text = "0";
  if (kind == 0 && is_punct(P, '=')) {
    next(P);
    Loc vl = P->loc;
    f->value = stmt_expr(P, &f->text);
    if (!f->value || !params_only(P, f->value, vl, "a fixed displacement"))
      return;
  }
  for (int i = 0; i < P->fixes.len; i++) {
    ShellFix *o = P->fixes.data[i];
    if (o->kind == kind && o->ring == r && o->comp == comp) {
      diag_error(
          P->cc, loc,
          arena_printf(&P->cc->arena, "the first is on line %d", o->loc.line),
          "this %s of this ring is fixed twice",
          kind ? "slope component" : "component");
      return;
    }
  }
  vec_push(&P->cc->arena, &P->fixes, f);
}

/* ---- edge tractions (ABI 4):
 *   load traction inner|outer [xyz] = (EXPR, EXPR, EXPR)
 * the components of a force per unit length of the original reference
 * ring, along e_r, e_theta, e_z of the original reference point (or x, y,
 * z with `xyz`); one a ring */
static const char *const trac_form =
    "load traction inner|outer [xyz] = (T_r, T_theta, T_z)";

static void st_traction(Parser *P, Loc loc) {
  int r = ring(P);
  if (r < 0)
    return;
  int frame = 0;
  if (is_id(P, "xyz")) {
    frame = 1;
    next(P);
  } else if (P->tok == T_ID) {
    diag_error(P->cc, P->loc,
               "the frame is e_r, e_theta, e_z (nothing written) or 'xyz'",
               "unknown traction frame %s", describe(P));
    return;
  }
  if (!expect_punct(P, '=', trac_form))
    return;
  Loc tl = P->loc;
  if (!is_punct(P, '(')) {
    diag_error(P->cc, P->loc, trac_form,
               "expected '(' and three components, found %s", describe(P));
    return;
  }
  size_t start = P->off;
  P->depth++;
  next(P);
  ShellTraction *t = arena_alloc(&P->cc->arena, sizeof *t);
  int n = 0;
  for (;;) {
    Loc cl = P->loc;
    Expr *e = expr(P);
    if (!e) {
      P->depth--;
      return;
    }
    if (n == 3) {
      P->depth--;
      diag_error(P->cc, cl, trac_form,
                 "a traction has three components, this is a fourth");
      return;
    }
    t->t[n++] = e;
    if (!is_punct(P, ','))
      break;
    next(P);
  }
  P->depth--;
  if (n < 3) {
    diag_error(P->cc, is_punct(P, ')') ? P->loc : tl, trac_form,
               "a traction has three components (%s), found %d",
               frame ? "x, y, z" : "r, theta, z", n);
    return;
  }
  if (!expect_punct(P, ')', "close the components' parenthesis"))
    return;
  t->text = arena_strndup(&P->cc->arena, P->src->text + start, P->off - start);
  if (P->tok != T_NL && P->tok != T_EOF) {
    diag_error(P->cc, P->loc, "one statement a line",
               "unexpected %s after the traction", describe(P));
    return;
  }
  for (int i = 0; i < P->tracs.len; i++) {
    ShellTraction *o = P->tracs.data[i];
    if (o->ring == r) {
      diag_error(P->cc, loc,
                 arena_printf(&P->cc->arena,
                              "the first is on line %d (add the components "
                              "there)",
                              o->loc.line),
                 "a second traction on the %s ring", r ? "outer" : "inner");
      return;
    }
  }
  t->ring = r;
  t->frame = frame;
  t->loc = loc;
  vec_push(&P->cc->arena, &P->tracs, t);
}

/* after the whole spec: a traction on a ring whose x, y and z are all
 * fixed does no work (the fixed components' reactions take it) */
static void check_tractions(Parser *P) {
  for (int i = 0; i < P->tracs.len; i++) {
    ShellTraction *t = P->tracs.data[i];
    int fixed = 0;
    for (int k = 0; k < P->fixes.len; k++) {
      ShellFix *f = P->fixes.data[k];
      if (f->kind == 0 && f->ring == t->ring)
        fixed |= 1 << f->comp;
    }
    if (fixed == 7)
      diag_error(P->cc, t->loc,
                 arena_printf(&P->cc->arena,
                              "free a component of the %s ring (remove a "
                              "'fix %s x|y|z')",
                              t->ring ? "outer" : "inner",
                              t->ring ? "outer" : "inner"),
                 "the %s ring is fixed in x, y and z: its traction does no "
                 "work",
                 t->ring ? "outer" : "inner");
  }
}

static void st_load(Parser *P, Loc loc) {
  ShellSpec *s = P->s;
  if (is_id(P, "traction")) {
    next(P);
    st_traction(P, loc);
    return;
  }
  if (!is_id(P, "pressure")) {
    static const char *const kinds[] = {"pressure", "traction"};
    const char *sug = P->tok == T_ID ? diag_suggest(tok_text(P), kinds, 2) : NULL;
    diag_error(P->cc, P->loc,
               sug ? arena_printf(&P->cc->arena, "did you mean '%s'?", sug)
                   : "load pressure = EXPR, or load traction inner|outer = "
                     "(T_r, T_theta, T_z)",
               "expected 'pressure' or 'traction', found %s", describe(P));
    return;
  }
  if (s->load) {
    diag_error(P->cc, loc, "one load a spec (add the pressures)",
               "a second pressure load");
    return;
  }
  if (!expect_word(P, "pressure", "load pressure = EXPR") ||
      !expect_punct(P, '=', "load pressure = EXPR"))
    return;
  s->load_loc = loc;
  s->load = stmt_expr(P, &s->load_text);
}

static void st_condition(Parser *P, Loc loc) {
  int r = ring(P);
  if (r < 0)
    return;
  size_t start = P->off;
  Expr *lhs = expr(P);
  if (!lhs || !expect_punct(P, '=', "condition inner|outer EXPR = EXPR"))
    return;
  Expr *rhs = stmt_expr(P, NULL);
  if (!rhs)
    return;
  ShellCond *c = arena_alloc(&P->cc->arena, sizeof *c);
  c->ring = r;
  c->loc = loc;
  c->text = arena_strndup(&P->cc->arena, P->src->text + start, P->off - start);
  c->f = dag_binary(P->cc, E_SUB, lhs, rhs);
  vec_push(&P->cc->arena, &P->conds, c);
}

static void st_incompressible(Parser *P, Loc loc) {
  ShellSpec *s = P->s;
  if (s->al_k) {
    diag_error(P->cc, loc, NULL, "a second 'incompressible'");
    return;
  }
  if (!expect_word(P, "penalty", "incompressible penalty EXPR [start EXPR]"))
    return;
  Loc vl = P->loc;
  Expr *k = expr(P);
  if (!k || !params_only(P, k, vl, "the penalty"))
    return;
  s->al_q0 = dag_num(P->cc, 0.0);
  if (is_id(P, "start")) {
    next(P);
    Loc ql = P->loc;
    s->al_q0 = stmt_expr(P, NULL);
    if (!s->al_q0 || !params_only(P, s->al_q0, ql, "the start multiplier"))
      return;
  } else if (P->tok != T_NL && P->tok != T_EOF) {
    diag_error(P->cc, P->loc, "incompressible penalty EXPR [start EXPR]",
               "unexpected %s after the penalty", describe(P));
    return;
  }
  s->al_k = k;
  s->al_loc = loc;
}

static void st_output(Parser *P) {
  if (P->tok != T_ID) {
    diag_error(P->cc, P->loc, "output NAME [UNIT] [\"doc\"] = EXPR",
               "expected an output name, found %s", describe(P));
    return;
  }
  ShellOut *o = arena_alloc(&P->cc->arena, sizeof *o);
  o->loc = P->loc;
  o->name = tok_text(P);
  o->unit = o->doc = "";
  next(P);
  for (int i = 0; i < P->outs.len; i++)
    if (!strcmp(((ShellOut *)P->outs.data[i])->name, o->name)) {
      diag_error(P->cc, o->loc, "give another name", "a second output '%s'",
                 o->name);
      return;
    }
  if (P->tok == T_UNIT) {
    o->unit =
        arena_strndup(&P->cc->arena, P->src->text + P->off + 1, P->len - 2);
    next(P);
  }
  if (P->tok == T_STR) {
    o->doc =
        arena_strndup(&P->cc->arena, P->src->text + P->off + 1, P->len - 2);
    next(P);
  }
  if (!expect_punct(P, '=', "output NAME = EXPR"))
    return;
  static const char *const kinds[] = {"integral", "mean_inner", "mean_outer"};
  for (int k = 0; k < 3; k++)
    if (is_id(P, kinds[k])) {
      size_t save_pos = P->pos, save_off = P->off;
      int save_line = P->line, save_col = P->col;
      Loc save_loc = P->loc;
      next(P);
      if (!is_punct(P, '(')) { /* a name that merely starts so: rewind */
        P->pos = save_pos, P->line = save_line, P->col = save_col;
        P->loc = save_loc;
        P->off = save_off;
        P->tok = T_ID;
        P->len = strlen(kinds[k]);
        break;
      }
      P->depth++;
      next(P);
      size_t start = P->off;
      o->e = expr(P);
      o->text = o->e ? arena_strndup(&P->cc->arena, P->src->text + start,
                                     P->off - start)
                     : "";
      P->depth--;
      if (!o->e || !expect_punct(P, ')', "close the parenthesis"))
        return;
      if (P->tok != T_NL && P->tok != T_EOF) {
        diag_error(P->cc, P->loc, "an integral or a mean is the whole output",
                   "unexpected %s after %s(...)", describe(P), kinds[k]);
        return;
      }
      o->kind = 1 + k;
      vec_push(&P->cc->arena, &P->outs, o);
      return;
    }
  Loc vl = P->loc;
  o->e = stmt_expr(P, &o->text);
  if (!o->e || !params_only2(P, o->e, vl, "an output", true))
    return;
  o->kind = 0;
  vec_push(&P->cc->arena, &P->outs, o);
}

static void statement(Parser *P) {
  ShellSpec *s = P->s;
  Loc loc = P->loc;
  if (P->tok != T_ID) {
    diag_error(P->cc, loc, "statements: param let surface mesh energy edge fix "
               "unknown load condition incompressible output sweep continue solver",
               "expected a statement, found %s", describe(P));
    return;
  }
  const char *kw = tok_text(P);
  next(P);
  if (!strcmp(kw, "param")) {
    st_param(P, &P->params);
  } else if (!strcmp(kw, "unknown")) {
    st_param(P, &P->unks);
  } else if (!strcmp(kw, "load")) {
    st_load(P, loc);
  } else if (!strcmp(kw, "condition")) {
    st_condition(P, loc);
  } else if (!strcmp(kw, "incompressible")) {
    st_incompressible(P, loc);
  } else if (!strcmp(kw, "output")) {
    st_output(P);
  } else if (!strcmp(kw, "sweep")) {
    st_sweep(P, loc);
  } else if (!strcmp(kw, "continue")) {
    st_continue(P, loc);
  } else if (!strcmp(kw, "solver")) {
    st_solver(P);
  } else if (!strcmp(kw, "let")) {
    st_let(P);
  } else if (!strcmp(kw, "surface")) {
    st_surface(P, loc);
  } else if (!strcmp(kw, "mesh")) {
    st_mesh(P);
  } else if (!strcmp(kw, "energy")) {
    if (s->energy) {
      diag_error(P->cc, loc, "one energy a spec (add the terms)", "a second energy");
      return;
    }
    s->energy_loc = loc;
    s->energy = energy_rhs(P, &s->energy_text);
  } else if (!strcmp(kw, "edge")) {
    st_edge(P, loc);
  } else if (!strcmp(kw, "fix")) {
    st_fix(P, loc);
  } else if (!strcmp(kw, "field")) {
    /* a Lagrange-multiplier field q: parsed, and refused by this slice */
    diag_error(P->cc, loc, "this version solves with a prescribed tension "
               "(docs/shell.md, 'not done yet')",
               "Lagrange-multiplier fields are not supported yet");
  } else if (!strcmp(kw, "shell")) {
    diag_error(P->cc, loc, NULL, "a second 'shell' header");
  } else {
    static const char *const kws[] = {
        "param", "let", "surface", "mesh", "energy", "edge", "fix", "field",
        "unknown", "load", "condition", "incompressible", "output", "sweep",
        "continue", "solver"};
    const char *sug = diag_suggest(kw, kws, 16);
    diag_error(
        P->cc, loc,
        sug ? arena_printf(&P->cc->arena, "did you mean '%s'?", sug)
            : "statements: param let surface mesh energy edge fix unknown "
              "load condition incompressible output sweep continue "
              "solver",
        "unknown statement '%s'", kw);
  }
}

bool shell_is_shell(const Source *src) {
  const char *p = src->text, *end = p + src->len;
  while (p < end) {
    if (*p == '#') {
      while (p < end && *p != '\n')
        p++;
    } else if (isspace((unsigned char)*p)) {
      p++;
    } else {
      break;
    }
  }
  return end - p >= 5 && !memcmp(p, "shell", 5) &&
         (end - p == 5 || !(isalnum((unsigned char)p[5]) || p[5] == '_'));
}

/* the elements a Vec points to, copied into one arena array (one spare
 * element, so that an empty list is a valid pointer) */
static void *flatten(Arena *A, const Vec *v, size_t size) {
  char *a = arena_alloc(A, (size_t)(v->len + 1) * size);
  for (int i = 0; i < v->len; i++)
    memcpy(a + (size_t)i * size, v->data[i], size);
  return a;
}

/* The index of parameter NAME in s, or -1 after an error at loc whose
 * hint is the nearest parameter's name, else LEAD followed by the list of
 * the parameters (LEAD NULL: a hint for `relax`). */
static int param_ref(Parser *P, const ShellSpec *s, const char *name, Loc loc,
                     const char *lead) {
  for (int i = 0; i < s->n_param; i++)
    if (!strcmp(s->params[i].name, name))
      return i;
  const char **names =
      arena_alloc(&P->cc->arena, (size_t)(s->n_param + 1) * sizeof *names);
  for (int i = 0; i < s->n_param; i++)
    names[i] = s->params[i].name;
  const char *sug = diag_suggest(name, names, s->n_param);
  char list[256] = "";
  for (int i = 0; i < s->n_param && strlen(list) < 200; i++)
    snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s",
             i ? " " : "", names[i]);
  diag_error(P->cc, loc,
             sug    ? arena_printf(&P->cc->arena, "did you mean '%s'?", sug)
             : lead ? arena_printf(&P->cc->arena, "%s%s", lead, list)
                    : "relax a parameter (the stabilization's mu, say)",
             "'%s' is not a parameter", name);
  return -1;
}

ShellSpec *shell_parse(Memc *cc, const Source *src, const ShellBuiltins *b) {
  Parser P_ = {.cc = cc, .src = src, .b = b, .line = 1, .col = 1}, *P = &P_;
  ShellSpec *s = P->s = arena_alloc(&cc->arena, sizeof *s);
  s->solver_updates = -1; /* `solver updates`: not given */
  next(P);
  while (P->tok == T_NL)
    next(P);
  /* the header */
  if (!expect_word(P, "shell", "a shell spec starts with: shell NAME"))
    return NULL;
  if (P->tok != T_ID) {
    diag_error(cc, P->loc, "shell NAME [\"title\"]",
               "expected the problem name, found %s", describe(P));
    return NULL;
  }
  s->name = tok_text(P);
  s->title = "";
  next(P);
  if (P->tok == T_STR) {
    s->title = arena_strndup(&cc->arena, src->text + P->off + 1, P->len - 2);
    next(P);
  }
  while (P->tok != T_EOF) {
    if (P->tok == T_NL) {
      next(P);
      continue;
    }
    int before = diag_errors(cc);
    statement(P);
    if (diag_errors(cc) != before || (P->tok != T_NL && P->tok != T_EOF)) {
      if (diag_errors(cc) == before)
        diag_error(cc, P->loc, "one statement a line", "unexpected %s",
                   describe(P));
      recover(P);
    }
  }
  Loc end = {P->line, 1};
  if (diag_errors(cc)) /* a missing statement may be one that failed */
    return NULL;
  if (!s->surface)
    diag_error(cc, end, "surface cylinder radius R length L", "no surface");
  if (!s->degree)
    diag_error(cc, end, "mesh degree 2 elements 32 x 8", "no mesh");
  if (!s->energy)
    diag_error(cc, end, "energy W = J*(kappa*H^2 + sigma)", "no energy");
  if (P->unks.len != P->conds.len) {
    /* at the first unknown without a condition, or the first extra one */
    Loc at = P->unks.len > P->conds.len
                 ? ((Sym *)P->unks.data[P->conds.len])->loc
                 : ((ShellCond *)P->conds.data[P->unks.len])->loc;
    diag_error(cc, at, "each unknown needs one condition (condition inner "
               "EXPR = EXPR)", "%d unknowns but %d conditions", P->unks.len,
               P->conds.len);
  }
  if (P->unks.len > 8)
    diag_error(cc, end, NULL, "%d unknowns: at most 8", P->unks.len);
  check_tractions(P);
  if (diag_errors(cc))
    return NULL;
  s->n_unk = P->unks.len;
  s->unks = flatten(&P->cc->arena, &P->unks, sizeof *s->unks);
  s->n_cond = P->conds.len;
  s->conds = flatten(&P->cc->arena, &P->conds, sizeof *s->conds);
  s->n_trac = P->tracs.len;
  s->tracs = flatten(&P->cc->arena, &P->tracs, sizeof *s->tracs);
  s->n_out = P->outs.len;
  s->outs = flatten(&P->cc->arena, &P->outs, sizeof *s->outs);
  s->n_param = P->params.len;
  s->params = flatten(&P->cc->arena, &P->params, sizeof *s->params);
  s->sweep_param = -1;
  if (P->sweep_name &&
      (s->sweep_param = param_ref(P, s, P->sweep_name, P->sweep_loc,
                                  "a sweep runs over a parameter: ")) < 0)
    return NULL;
  s->cont_param = -1;
  if (P->cont_name &&
      (s->cont_param = param_ref(P, s, P->cont_name, P->cont_loc,
                                 "a continuation runs over a parameter: ")) < 0)
    return NULL;
  s->relax_param = -1;
  if (P->relax_name) {
    s->relax_param = param_ref(P, s, P->relax_name, P->relax_loc, NULL);
    if (s->relax_param < 0)
      return NULL;
    if (s->relax_param == s->sweep_param || s->relax_param == s->cont_param) {
      diag_error(
          P->cc, P->relax_loc,
          arena_printf(&cc->arena,
                       "the default run at line %d runs over it; relax "
                       "another parameter",
                       (P->sweep_name ? P->sweep_loc : P->cont_loc).line),
          "'%s' is both relaxed and %s", P->relax_name,
          P->sweep_name ? "swept" : "continued");
      return NULL;
    }
  }
  s->n_field = 0;
  s->n_edge = P->edges.len;
  s->edges = flatten(&P->cc->arena, &P->edges, sizeof *s->edges);
  s->n_fix = P->fixes.len;
  s->fixes = flatten(&P->cc->arena, &P->fixes, sizeof *s->fixes);
  return s;
}
