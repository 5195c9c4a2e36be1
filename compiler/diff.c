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
#include <string.h>

typedef struct Diff {
  VarKind vk;
  int index;
  Expr **memo;          /* [n] derivative, valid when stamp[id] == epoch */
  unsigned *stamp;      /* [n] */
  unsigned epoch;
  int n;                /* ids below n are inputs */
} Diff;

/* One scratch memo reused by every call (there is one per Jacobian entry,
 * so fresh arena arrays would cost entries * nodes). */
static Expr **scratch_memo;
static unsigned *scratch_stamp;
static int scratch_cap;
static unsigned scratch_epoch;

static Expr *num(double v) { return dag_num(v); }
static Expr *add(Expr *a, Expr *b) { return dag_binary(E_ADD, a, b); }
static Expr *sub(Expr *a, Expr *b) { return dag_binary(E_SUB, a, b); }
static Expr *mul(Expr *a, Expr *b) { return dag_binary(E_MUL, a, b); }
static Expr *dvd(Expr *a, Expr *b) { return dag_binary(E_DIV, a, b); }
static Expr *call(Func f, Expr *a) { return dag_call(f, a, NULL); }

/* f'(a) * da, with da == NULL meaning zero */
static Expr *chain(Expr *fprime, Expr *da) { return da ? mul(fprime, da) : NULL; }

static Expr *d(Diff *D, Expr *e);

/* Derivative of fn(a[, b]); da, db as returned by d(). */
static Expr *d_call(Expr *e, Expr *da, Expr *db) {
  Expr *a = e->a;
  switch (e->fn) {
  case F_SIN: return chain(call(F_COS, a), da);
  case F_COS: return da ? dag_neg(mul(call(F_SIN, a), da)) : NULL;
  case F_TAN: { /* 1/cos^2 stays finite-friendly where 1+tan^2 overflows */
    Expr *c = call(F_COS, a);
    return da ? dvd(da, mul(c, c)) : NULL;
  }
  case F_EXP: return chain(e, da);
  case F_LOG: return da ? dvd(da, a) : NULL;
  case F_SQRT: return da ? dvd(da, mul(num(2.0), e)) : NULL;
  case F_ABS: return chain(call(F_SIGN, a), da);
  case F_SINH: return chain(call(F_COSH, a), da);
  case F_COSH: return chain(call(F_SINH, a), da);
  case F_TANH: return chain(sub(num(1.0), mul(e, e)), da);
  case F_ASIN:
    return da ? dvd(da, call(F_SQRT, sub(num(1.0), mul(a, a)))) : NULL;
  case F_ACOS:
    return da ? dag_neg(dvd(da, call(F_SQRT, sub(num(1.0), mul(a, a)))))
              : NULL;
  case F_ATAN: return da ? dvd(da, add(num(1.0), mul(a, a))) : NULL;
  case F_ATAN2: { /* atan2(a, b): (b da - a db) / (a^2 + b^2) */
    Expr *b = e->b;
    Expr *den = add(mul(a, a), mul(b, b));
    if (da && db)
      return dvd(sub(mul(b, da), mul(a, db)), den);
    if (da)
      return dvd(mul(b, da), den);
    if (db)
      return dag_neg(dvd(mul(a, db), den));
    return NULL;
  }
  case F_SIGN:
    return NULL; /* piecewise constant; the jump at 0 has no derivative */
  case F__COUNT:
    break;
  }
  abort(); /* unreachable: sema only builds the functions above */
}

static Expr *d_uncached(Diff *D, Expr *e) {
  switch (e->kind) {
  case E_NUM:
    return NULL;
  case E_VAR:
    return (e->vk == D->vk && e->index == D->index) ? num(1.0) : NULL;
  case E_ADD: {
    Expr *da = d(D, e->a), *db = d(D, e->b);
    if (da && db) return add(da, db);
    return da ? da : db;
  }
  case E_SUB: {
    Expr *da = d(D, e->a), *db = d(D, e->b);
    if (da && db) return sub(da, db);
    if (da) return da;
    return db ? dag_neg(db) : NULL;
  }
  case E_MUL: {
    Expr *da = d(D, e->a), *db = d(D, e->b);
    Expr *l = da ? mul(da, e->b) : NULL, *r = db ? mul(e->a, db) : NULL;
    if (l && r) return add(l, r);
    return l ? l : r;
  }
  case E_DIV: { /* (a/b)' = a'/b - (a/b) b'/b, reusing the quotient node */
    Expr *da = d(D, e->a), *db = d(D, e->b);
    Expr *l = da ? dvd(da, e->b) : NULL;
    Expr *r = db ? dvd(mul(e, db), e->b) : NULL;
    if (l && r) return sub(l, r);
    if (l) return l;
    return r ? dag_neg(r) : NULL;
  }
  case E_POW: {
    Expr *da = d(D, e->a), *db = d(D, e->b);
    if (!db) { /* a^c: c a^(c-1) a' */
      if (!da) return NULL;
      Expr *cm1 = e->b->kind == E_NUM ? num(e->b->num - 1.0)
                                      : sub(e->b, num(1.0));
      return mul(mul(e->b, dag_binary(E_POW, e->a, cm1)), da);
    }
    /* a^b = exp(b log a): a^b (b' log a + b a'/a) */
    Expr *t = mul(db, call(F_LOG, e->a));
    if (da)
      t = add(t, dvd(mul(e->b, da), e->a));
    return mul(e, t);
  }
  case E_NEG: {
    Expr *da = d(D, e->a);
    return da ? dag_neg(da) : NULL;
  }
  case E_CALL: {
    Expr *da = d(D, e->a), *db = e->b ? d(D, e->b) : NULL;
    return d_call(e, da, db);
  }
  case E_COND: { /* the test is piecewise constant in the variable */
    Expr *db = d(D, e->b), *dc = d(D, e->c);
    if (!db && !dc) return NULL;
    return dag_cond(e->a, db ? db : num(0.0), dc ? dc : num(0.0));
  }
  }
  abort();
}

static Expr *d(Diff *D, Expr *e) {
  if (e->id >= D->n) /* a node created during this call: not an input */
    return d_uncached(D, e);
  if (D->stamp[e->id] != D->epoch) {
    Expr *r = d_uncached(D, e);
    D->memo[e->id] = r;
    D->stamp[e->id] = D->epoch;
  }
  return D->memo[e->id];
}

Expr *diff_expr(Expr *e, VarKind vk, int index) {
  if (!e || !dag_depends(e, vk, index))
    return num(0.0);
  int n = dag_count();
  if (scratch_cap < n) {
    scratch_cap = 2 * n + 1024;
    scratch_memo = arena_alloc((size_t)scratch_cap * sizeof *scratch_memo);
    scratch_stamp = arena_alloc((size_t)scratch_cap * sizeof *scratch_stamp);
    scratch_epoch = 0;
  }
  if (++scratch_epoch == 0) {
    memset(scratch_stamp, 0, (size_t)scratch_cap * sizeof *scratch_stamp);
    scratch_epoch = 1;
  }
  Diff D = {vk, index, scratch_memo, scratch_stamp, scratch_epoch, n};
  Expr *r = d(&D, e);
  return r ? r : num(0.0);
}

/* ---- the whole model */

static Expr **alloc_exprs(int n) {
  return arena_alloc((size_t)(n > 0 ? n : 1) * sizeof(Expr *));
}

Derivs *diff_model(const Model *m) {
  int n = m->n_state, nu = m->n_unknown, np = m->n_phase, npar = m->n_param;
  int ne = 2 * np * n;
  Derivs *D = arena_alloc(sizeof *D);
  D->dfdy = alloc_exprs(np * n * n);
  D->dfdu = alloc_exprs(np * n * nu);
  D->dfdt = alloc_exprs(np * n);
  D->dgde = alloc_exprs(m->n_cond * ne);
  D->dgdu = alloc_exprs(m->n_cond * nu);
  D->dstart = alloc_exprs(np * nu);
  D->dlen = alloc_exprs(np * nu);
  D->dfdp = alloc_exprs(np * n * npar);
  D->dgdp = alloc_exprs(m->n_cond * npar);
  D->dstart_p = alloc_exprs(np * npar);
  D->dlen_p = alloc_exprs(np * npar);
  for (int k = 0; k < np; k++) {
    for (int i = 0; i < n; i++) {
      Expr *f = m->rhs[k * n + i];
      for (int j = 0; j < n; j++)
        D->dfdy[(k * n + i) * n + j] = diff_expr(f, V_STATE, j);
      for (int u = 0; u < nu; u++)
        D->dfdu[(k * n + i) * nu + u] = diff_expr(f, V_UNKNOWN, u);
      D->dfdt[k * n + i] = diff_expr(f, V_INDEP, 0);
      for (int q = 0; q < npar; q++)
        D->dfdp[(k * n + i) * npar + q] = diff_expr(f, V_PARAM, q);
    }
    for (int u = 0; u < nu; u++) {
      D->dstart[k * nu + u] = diff_expr(m->phases[k].start, V_UNKNOWN, u);
      D->dlen[k * nu + u] = diff_expr(m->phases[k].len, V_UNKNOWN, u);
    }
    for (int q = 0; q < npar; q++) {
      D->dstart_p[k * npar + q] = diff_expr(m->phases[k].start, V_PARAM, q);
      D->dlen_p[k * npar + q] = diff_expr(m->phases[k].len, V_PARAM, q);
    }
  }
  for (int i = 0; i < m->n_cond; i++) {
    for (int e = 0; e < ne; e++)
      D->dgde[i * ne + e] = diff_expr(m->conds[i].g, V_END, e);
    for (int u = 0; u < nu; u++)
      D->dgdu[i * nu + u] = diff_expr(m->conds[i].g, V_UNKNOWN, u);
    for (int q = 0; q < npar; q++)
      D->dgdp[i * npar + q] = diff_expr(m->conds[i].g, V_PARAM, q);
  }
  if (m->prep)
    D->prep = diff_model(m->prep);
  return D;
}

/* ---- --dump=deriv: every entry that is not a structural zero */

static const char *sname(const Sym *s, int i) {
  return (s && s[i].name) ? s[i].name : "?";
}

static bool is_zero(const Expr *e) {
  return e->kind == E_NUM && e->num == 0.0;
}

static void dump1(FILE *fp, const char *what, Expr *e) {
  if (is_zero(e))
    return;
  fprintf(fp, "  %s = ", what);
  dag_print(fp, e);
  fputc('\n', fp);
}

void diff_dump(FILE *fp, const Model *m, const Derivs *D) {
  int n = m->n_state, nu = m->n_unknown, np = m->n_phase, npar = m->n_param;
  int ne = 2 * np * n;
  const char *t = m->indep ? m->indep : "t";
  for (int k = 0; k < np; k++) {
    fprintf(fp, "phase %d (%s):\n", k, m->phases[k].name ? m->phases[k].name : "?");
    for (int i = 0; i < n; i++) {
      const char *f = sname(m->states, i);
      for (int j = 0; j < n; j++)
        dump1(fp, arena_printf("d %s'/d %s", f, sname(m->states, j)),
              D->dfdy[(k * n + i) * n + j]);
      for (int u = 0; u < nu; u++)
        dump1(fp, arena_printf("d %s'/d %s", f, sname(m->unknowns, u)),
              D->dfdu[(k * n + i) * nu + u]);
      dump1(fp, arena_printf("d %s'/d %s", f, t), D->dfdt[k * n + i]);
      for (int q = 0; q < npar; q++)
        dump1(fp, arena_printf("d %s'/d %s", f, sname(m->params, q)),
              D->dfdp[(k * n + i) * npar + q]);
    }
    for (int u = 0; u < nu; u++) {
      dump1(fp, arena_printf("d start/d %s", sname(m->unknowns, u)),
            D->dstart[k * nu + u]);
      dump1(fp, arena_printf("d len/d %s", sname(m->unknowns, u)),
            D->dlen[k * nu + u]);
    }
    for (int q = 0; q < npar; q++) {
      dump1(fp, arena_printf("d start/d %s", sname(m->params, q)),
            D->dstart_p[k * npar + q]);
      dump1(fp, arena_printf("d len/d %s", sname(m->params, q)),
            D->dlen_p[k * npar + q]);
    }
  }
  fputs("conditions:\n", fp);
  for (int i = 0; i < m->n_cond; i++) {
    for (int e = 0; e < ne; e++)
      dump1(fp, arena_printf("d g%d/d ends[%d]", i, e), D->dgde[i * ne + e]);
    for (int u = 0; u < nu; u++)
      dump1(fp, arena_printf("d g%d/d %s", i, sname(m->unknowns, u)),
            D->dgdu[i * nu + u]);
    for (int q = 0; q < npar; q++)
      dump1(fp, arena_printf("d g%d/d %s", i, sname(m->params, q)),
            D->dgdp[i * npar + q]);
  }
  if (m->prep && D->prep) {
    fprintf(fp, "preparation stage %s:\n",
            m->prep->stage_name ? m->prep->stage_name : "");
    diff_dump(fp, m->prep, D->prep);
  }
}
