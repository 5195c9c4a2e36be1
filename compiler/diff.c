/*
 * diff.c -- symbolic differentiation on the hash-consed DAG.
 *
 * The internal derivative returns NULL for "identically zero because the
 * expression does not contain the variable" (a structural zero).  Sums and
 * products drop NULL terms instead of building 0*stuff, which simplify.c
 * could not remove without breaking IEEE semantics (0*inf is NaN).  That
 * way the Jacobian sparsity the runtime sees is exactly the dependency
 * structure of the spec.  Results are memoised by node id per call, so a
 * shared subexpression is differentiated once and its derivative is shared
 * too.
 */
#include "memc.h"

#include <stdlib.h>

typedef struct Diff {
  Memc *cc;
  VarKind vk;
  int index;
  Memo *memo; /* Memc.diff: one per call, reused (one call per entry) */
} Diff;

static Expr *num(Diff *D, double v) { return dag_num(D->cc, v); }
static Expr *add(Diff *D, Expr *a, Expr *b) { return dag_binary(D->cc, E_ADD, a, b); }
static Expr *sub(Diff *D, Expr *a, Expr *b) { return dag_binary(D->cc, E_SUB, a, b); }
static Expr *mul(Diff *D, Expr *a, Expr *b) { return dag_binary(D->cc, E_MUL, a, b); }
static Expr *dvd(Diff *D, Expr *a, Expr *b) { return dag_binary(D->cc, E_DIV, a, b); }
static Expr *neg(Diff *D, Expr *a) { return dag_neg(D->cc, a); }
static Expr *call(Diff *D, Func f, Expr *a) { return dag_call(D->cc, f, a, NULL); }

/* f'(a) * da, with da == NULL meaning zero */
static Expr *chain(Diff *D, Expr *fprime, Expr *da) {
  return da ? mul(D, fprime, da) : NULL;
}

static Expr *d(Diff *D, Expr *e);

/* ---- the derivative rules of MEMC_FUNCS (memc.h): the derivative of
 * e = fn(a[, b]), given da, db as returned by d() (NULL: zero) */

static Expr *d_sin(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)db;
  return chain(D, call(D, F_COS, e->a), da);
}
static Expr *d_cos(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)db;
  return da ? neg(D, mul(D, call(D, F_SIN, e->a), da)) : NULL;
}
/* 1/cos^2 stays finite-friendly where 1+tan^2 overflows */
static Expr *d_tan(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)db;
  Expr *c = call(D, F_COS, e->a);
  return da ? dvd(D, da, mul(D, c, c)) : NULL;
}
static Expr *d_exp(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)db;
  return chain(D, e, da);
}
static Expr *d_log(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)db;
  return da ? dvd(D, da, e->a) : NULL;
}
static Expr *d_sqrt(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)db;
  return da ? dvd(D, da, mul(D, num(D, 2.0), e)) : NULL;
}
static Expr *d_abs(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)db;
  return chain(D, call(D, F_SIGN, e->a), da);
}
static Expr *d_sinh(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)db;
  return chain(D, call(D, F_COSH, e->a), da);
}
static Expr *d_cosh(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)db;
  return chain(D, call(D, F_SINH, e->a), da);
}
static Expr *d_tanh(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)db;
  return chain(D, sub(D, num(D, 1.0), mul(D, e, e)), da);
}
static Expr *d_asin(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)db;
  Expr *a = e->a;
  return da ? dvd(D, da, call(D, F_SQRT, sub(D, num(D, 1.0), mul(D, a, a))))
            : NULL;
}
static Expr *d_acos(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)db;
  Expr *a = e->a;
  return da ? neg(D, dvd(D, da, call(D, F_SQRT,
                                     sub(D, num(D, 1.0), mul(D, a, a)))))
            : NULL;
}
static Expr *d_atan(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)db;
  Expr *a = e->a;
  return da ? dvd(D, da, add(D, num(D, 1.0), mul(D, a, a))) : NULL;
}
/* atan2(a, b): (b da - a db) / (a^2 + b^2) */
static Expr *d_atan2(Diff *D, Expr *e, Expr *da, Expr *db) {
  Expr *a = e->a, *b = e->b;
  Expr *den = add(D, mul(D, a, a), mul(D, b, b));
  if (da && db)
    return dvd(D, sub(D, mul(D, b, da), mul(D, a, db)), den);
  if (da)
    return dvd(D, mul(D, b, da), den);
  if (db)
    return neg(D, dvd(D, mul(D, a, db), den));
  return NULL;
}
/* asinh: 1/sqrt(a^2 + 1) */
static Expr *d_asinh(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)db;
  Expr *a = e->a;
  return da ? dvd(D, da, call(D, F_SQRT, add(D, mul(D, a, a), num(D, 1.0))))
            : NULL;
}
/* acosh: 1/sqrt(a^2 - 1), for a > 1 */
static Expr *d_acosh(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)db;
  Expr *a = e->a;
  return da ? dvd(D, da, call(D, F_SQRT, sub(D, mul(D, a, a), num(D, 1.0))))
            : NULL;
}
/* atanh: 1/(1 - a^2) */
static Expr *d_atanh(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)db;
  Expr *a = e->a;
  return da ? dvd(D, da, sub(D, num(D, 1.0), mul(D, a, a))) : NULL;
}
/* logistic(w) = 1/(1 + exp(w)) (step's lowering): -s (1 - s) w', the
 * node s itself and no second libm call, so f and its Jacobian share one
 * exp (through CSE).  Exactly +-0 where s is cut to 0 or 1, never the NaN
 * the quotient rule's exp(w)/(1 + exp(w))^2 gives once exp overflows. */
static Expr *d_logistic(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)db;
  return da ? neg(D, mul(D, mul(D, e, sub(D, num(D, 1.0), e)), da)) : NULL;
}
/* piecewise constant; the jump at 0 has no derivative */
static Expr *d_sign(Diff *D, Expr *e, Expr *da, Expr *db) {
  (void)D, (void)e, (void)da, (void)db;
  return NULL;
}

typedef Expr *(*DRule)(Diff *, Expr *, Expr *, Expr *);
static const DRule d_rule[F__COUNT] = {
#define X(E, NAME, ARITY, ARGS, C, FOLD, DR, USER) [F_##E] = DR,
    MEMC_FUNCS(X)
#undef X
};

static Expr *d_uncached(Diff *D, Expr *e) {
  switch (e->kind) {
  case E_NUM:
    return NULL;
  case E_VAR:
    return (e->vk == D->vk && e->index == D->index) ? num(D, 1.0) : NULL;
  case E_ADD: {
    Expr *da = d(D, e->a), *db = d(D, e->b);
    if (da && db) return add(D, da, db);
    return da ? da : db;
  }
  case E_SUB: {
    Expr *da = d(D, e->a), *db = d(D, e->b);
    if (da && db) return sub(D, da, db);
    if (da) return da;
    return db ? neg(D, db) : NULL;
  }
  case E_MUL: {
    Expr *da = d(D, e->a), *db = d(D, e->b);
    Expr *l = da ? mul(D, da, e->b) : NULL, *r = db ? mul(D, e->a, db) : NULL;
    if (l && r) return add(D, l, r);
    return l ? l : r;
  }
  case E_DIV: { /* (a/b)' = a'/b - (a/b) b'/b, reusing the quotient node */
    Expr *da = d(D, e->a), *db = d(D, e->b);
    Expr *l = da ? dvd(D, da, e->b) : NULL;
    Expr *r = db ? dvd(D, mul(D, e, db), e->b) : NULL;
    if (l && r) return sub(D, l, r);
    if (l) return l;
    return r ? neg(D, r) : NULL;
  }
  case E_POW: {
    Expr *da = d(D, e->a), *db = d(D, e->b);
    if (!db) { /* a^c: c a^(c-1) a' */
      if (!da) return NULL;
      Expr *cm1 = e->b->kind == E_NUM ? num(D, e->b->num - 1.0)
                                      : sub(D, e->b, num(D, 1.0));
      return mul(D, mul(D, e->b, dag_binary(D->cc, E_POW, e->a, cm1)), da);
    }
    /* a^b = exp(b log a): a^b (b' log a + b a'/a) */
    Expr *t = mul(D, db, call(D, F_LOG, e->a));
    if (da)
      t = add(D, t, dvd(D, mul(D, e->b, da), e->a));
    return mul(D, e, t);
  }
  case E_NEG: {
    Expr *da = d(D, e->a);
    return da ? neg(D, da) : NULL;
  }
  case E_CALL: {
    Expr *da = d(D, e->a), *db = e->b ? d(D, e->b) : NULL;
    if (e->fn < 0 || e->fn >= F__COUNT)
      abort(); /* unreachable: sema only builds the functions above */
    return d_rule[e->fn](D, e, da, db);
  }
  case E_COND: { /* the test is piecewise constant in the variable */
    Expr *db = d(D, e->b), *dc = d(D, e->c);
    if (!db && !dc) return NULL;
    return dag_cond(D->cc, e->a, db ? db : num(D, 0.0), dc ? dc : num(D, 0.0));
  }
  }
  abort();
}

static Expr *d(Diff *D, Expr *e) {
  Expr *r;
  if (memo_get(D->memo, e, &r))
    return r;
  r = d_uncached(D, e);
  memo_put(D->memo, e, r); /* nodes created during this call: not inputs */
  return r;
}

Expr *diff_expr(Memc *cc, Expr *e, VarKind vk, int index) {
  if (!e || !dag_depends(cc, e, vk, index))
    return dag_num(cc, 0.0);
  memo_begin(cc, &cc->diff);
  Diff D = {cc, vk, index, &cc->diff};
  Expr *r = d(&D, e);
  return r ? r : dag_num(cc, 0.0);
}

/* ---- the whole model */

static Expr **alloc_exprs(Arena *A, int n) {
  return arena_alloc(A, (size_t)(n > 0 ? n : 1) * sizeof(Expr *));
}

Derivs *diff_model(Memc *cc, const Model *m) {
  int n = m->n_state, nu = m->n_unknown, n_phase = m->n_phase, n_param = m->n_param;
  int ne = 2 * n_phase * n;
  Derivs *D = arena_alloc(&cc->arena, sizeof *D);
  D->dfdy = alloc_exprs(&cc->arena, n_phase * n * n);
  D->dfdu = alloc_exprs(&cc->arena, n_phase * n * nu);
  D->dfdt = alloc_exprs(&cc->arena, n_phase * n);
  D->dgde = alloc_exprs(&cc->arena, m->n_cond * ne);
  D->dgdu = alloc_exprs(&cc->arena, m->n_cond * nu);
  D->dstart = alloc_exprs(&cc->arena, n_phase * nu);
  D->dlen = alloc_exprs(&cc->arena, n_phase * nu);
  D->dfdp = alloc_exprs(&cc->arena, n_phase * n * n_param);
  D->dgdp = alloc_exprs(&cc->arena, m->n_cond * n_param);
  D->dstart_p = alloc_exprs(&cc->arena, n_phase * n_param);
  D->dlen_p = alloc_exprs(&cc->arena, n_phase * n_param);
  for (int k = 0; k < n_phase; k++) {
    for (int i = 0; i < n; i++) {
      Expr *f = m->rhs[k * n + i];
      for (int j = 0; j < n; j++)
        D->dfdy[(k * n + i) * n + j] = diff_expr(cc, f, V_STATE, j);
      for (int u = 0; u < nu; u++)
        D->dfdu[(k * n + i) * nu + u] = diff_expr(cc, f, V_UNKNOWN, u);
      D->dfdt[k * n + i] = diff_expr(cc, f, V_INDEP, 0);
      for (int q = 0; q < n_param; q++)
        D->dfdp[(k * n + i) * n_param + q] = diff_expr(cc, f, V_PARAM, q);
    }
    for (int u = 0; u < nu; u++) {
      D->dstart[k * nu + u] = diff_expr(cc, m->phases[k].start, V_UNKNOWN, u);
      D->dlen[k * nu + u] = diff_expr(cc, m->phases[k].len, V_UNKNOWN, u);
    }
    for (int q = 0; q < n_param; q++) {
      D->dstart_p[k * n_param + q] = diff_expr(cc, m->phases[k].start, V_PARAM, q);
      D->dlen_p[k * n_param + q] = diff_expr(cc, m->phases[k].len, V_PARAM, q);
    }
  }
  for (int i = 0; i < m->n_cond; i++) {
    for (int e = 0; e < ne; e++)
      D->dgde[i * ne + e] = diff_expr(cc, m->conds[i].g, V_END, e);
    for (int u = 0; u < nu; u++)
      D->dgdu[i * nu + u] = diff_expr(cc, m->conds[i].g, V_UNKNOWN, u);
    for (int q = 0; q < n_param; q++)
      D->dgdp[i * n_param + q] = diff_expr(cc, m->conds[i].g, V_PARAM, q);
  }
  return D;
}

/* ---- --dump=deriv: every entry that is not a structural zero */

static const char *sname(const Sym *s, int i) {
  return (s && s[i].name) ? s[i].name : "?";
}

static bool is_zero(const Expr *e) {
  return e->kind == E_NUM && e->num == 0.0;
}

/* "  WHAT = e" unless e is 0, WHAT printed from fmt */
static void dump1(FILE *fp, Expr *e, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void dump1(FILE *fp, Expr *e, const char *fmt, ...) {
  if (is_zero(e))
    return;
  va_list ap;
  va_start(ap, fmt);
  fputs("  ", fp);
  vfprintf(fp, fmt, ap);
  va_end(ap);
  fputs(" = ", fp);
  dag_print(fp, e);
  fputc('\n', fp);
}

void diff_dump(FILE *fp, const Model *m, const Derivs *D) {
  int n = m->n_state, nu = m->n_unknown, n_phase = m->n_phase, n_param = m->n_param;
  int ne = 2 * n_phase * n;
  const char *t = m->indep ? m->indep : "t";
  for (int k = 0; k < n_phase; k++) {
    fprintf(fp, "phase %d (%s):\n", k, m->phases[k].name ? m->phases[k].name : "?");
    for (int i = 0; i < n; i++) {
      const char *f = sname(m->states, i);
      for (int j = 0; j < n; j++)
        dump1(fp, D->dfdy[(k * n + i) * n + j], "d %s'/d %s", f,
              sname(m->states, j));
      for (int u = 0; u < nu; u++)
        dump1(fp, D->dfdu[(k * n + i) * nu + u], "d %s'/d %s", f,
              sname(m->unknowns, u));
      dump1(fp, D->dfdt[k * n + i], "d %s'/d %s", f, t);
      for (int q = 0; q < n_param; q++)
        dump1(fp, D->dfdp[(k * n + i) * n_param + q], "d %s'/d %s", f,
              sname(m->params, q));
    }
    for (int u = 0; u < nu; u++) {
      dump1(fp, D->dstart[k * nu + u], "d start/d %s", sname(m->unknowns, u));
      dump1(fp, D->dlen[k * nu + u], "d len/d %s", sname(m->unknowns, u));
    }
    for (int q = 0; q < n_param; q++) {
      dump1(fp, D->dstart_p[k * n_param + q], "d start/d %s",
            sname(m->params, q));
      dump1(fp, D->dlen_p[k * n_param + q], "d len/d %s", sname(m->params, q));
    }
  }
  fputs("conditions:\n", fp);
  for (int i = 0; i < m->n_cond; i++) {
    for (int e = 0; e < ne; e++)
      dump1(fp, D->dgde[i * ne + e], "d g%d/d ends[%d]", i, e);
    for (int u = 0; u < nu; u++)
      dump1(fp, D->dgdu[i * nu + u], "d g%d/d %s", i, sname(m->unknowns, u));
    for (int q = 0; q < n_param; q++)
      dump1(fp, D->dgdp[i * n_param + q], "d g%d/d %s", i, sname(m->params, q));
  }
}
