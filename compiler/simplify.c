/*
 * simplify.c -- IEEE-safe algebraic simplification.
 *
 * A rule is admitted only if the rewritten expression gives the same
 * double as the original for EVERY input, -0, +-inf and NaN included
 * (NaN results count as equal to each other).  That rules out most of
 * school algebra:
 *   x + 0 -> x     wrong for x = -0   (-0 + 0 = +0)     -- but x + -0 -> x
 *   x - 0 -> x     right (-0 - 0 = -0)                  -- x - -0 is not
 *   0 - x -> -x    wrong for x = 0    (0 - 0 = +0)      -- but -0 - x is
 *   x * 0 -> 0     wrong for x = inf, NaN, negative (sign of zero)
 *   x - x -> 0     wrong for inf and NaN
 *   x * 1, x / 1, x ^ 1 -> x;  x * -1, x / -1 -> -x;  --x -> x;
 *   x ^ 0 -> 1 (C99 F.9.4.4: pow(x, +-0) is 1 even for NaN);
 *   a + -b -> a - b, a - -b -> a + b, -a + b -> b - a (IEEE defines
 *   subtraction as addition of the negation; addition commutes);
 *   c ? x : x -> x;   constant folding (done with the same libm the
 *   generated program calls).
 * Reassociation, distribution and x/x are never applied.  The structural
 * zeros of the Jacobian come from diff.c, not from here.
 */
#include "memc.h"

#include <math.h>
#include <string.h>

static bool is_num(const Expr *e, double v) {
  /* compares bits, so is_num(e, 0.0) does not match -0 */
  return e->kind == E_NUM && memcmp(&e->num, &v, sizeof v) == 0;
}

/* Rewrite one node whose children are already simplified. */
static Expr *rewrite(Memc *cc, Expr *e) {
  Expr *a = e->a, *b = e->b;
  switch (e->kind) {
  case E_NUM:
  case E_VAR:
    return e;
  case E_ADD:
    if (a->kind == E_NUM && b->kind == E_NUM) return dag_num(cc, a->num + b->num);
    if (is_num(b, -0.0)) return a;
    if (is_num(a, -0.0)) return b;
    if (b->kind == E_NEG) return rewrite(cc, dag_binary(cc, E_SUB, a, b->a));
    if (a->kind == E_NEG) return rewrite(cc, dag_binary(cc, E_SUB, b, a->a));
    return e;
  case E_SUB:
    if (a->kind == E_NUM && b->kind == E_NUM) return dag_num(cc, a->num - b->num);
    if (is_num(b, 0.0)) return a;
    if (is_num(a, -0.0)) return rewrite(cc, dag_neg(cc, b));
    if (b->kind == E_NEG) return rewrite(cc, dag_binary(cc, E_ADD, a, b->a));
    return e;
  case E_MUL:
    if (a->kind == E_NUM && b->kind == E_NUM) return dag_num(cc, a->num * b->num);
    if (is_num(b, 1.0)) return a;
    if (is_num(a, 1.0)) return b;
    if (is_num(b, -1.0)) return rewrite(cc, dag_neg(cc, a));
    if (is_num(a, -1.0)) return rewrite(cc, dag_neg(cc, b));
    return e;
  case E_DIV:
    if (a->kind == E_NUM && b->kind == E_NUM) return dag_num(cc, a->num / b->num);
    if (is_num(b, 1.0)) return a;
    if (is_num(b, -1.0)) return rewrite(cc, dag_neg(cc, a));
    return e;
  case E_POW:
    if (a->kind == E_NUM && b->kind == E_NUM)
      return dag_num(cc, pow(a->num, b->num));
    if (is_num(b, 1.0)) return a;
    if (b->kind == E_NUM && b->num == 0.0) return dag_num(cc, 1.0); /* +-0 */
    return e;
  case E_NEG:
    if (a->kind == E_NUM) return dag_num(cc, -a->num);
    if (a->kind == E_NEG) return a->a;
    return e;
  case E_CALL:
    if (a->kind == E_NUM && (!b || b->kind == E_NUM))
      return dag_num(cc, dag_func_fold(e->fn, a->num, b ? b->num : 0.0));
    return e;
  case E_COND:
    if (a->kind == E_NUM) return a->num > 0 ? b : e->c; /* NaN: else */
    if (b == e->c) return b;
    return e;
  }
  return e;
}

typedef struct Simp {
  Memc *cc;
  Memo *memo; /* Memc.simp */
} Simp;

static Expr *simp(Simp *S, Expr *e) {
  if (!e)
    return NULL;
  Expr *r;
  if (memo_get(S->memo, e, &r))
    return r;
  r = e;
  if (e->kind != E_NUM && e->kind != E_VAR) {
    Expr k = *e;
    k.a = simp(S, e->a);
    k.b = simp(S, e->b);
    k.c = simp(S, e->c);
    if (k.a != e->a || k.b != e->b || k.c != e->c) {
      switch (e->kind) {
      case E_NEG: r = dag_neg(S->cc, k.a); break;
      case E_CALL: r = dag_call(S->cc, e->fn, k.a, k.b); break;
      case E_COND: r = dag_cond(S->cc, k.a, k.b, k.c); break;
      default: r = dag_binary(S->cc, e->kind, k.a, k.b); break;
      }
    }
    r = rewrite(S->cc, r);
  }
  memo_put(S->memo, e, r); /* nodes newer than the epoch: not inputs */
  return r;
}

static Simp simp_new(Memc *cc) {
  memo_begin(cc, &cc->simp);
  return (Simp){cc, &cc->simp};
}

Expr *simp_expr(Memc *cc, Expr *e) {
  Simp S = simp_new(cc);
  return simp(&S, e);
}

static void simp_all(Simp *S, Expr **v, int n) {
  for (int i = 0; i < n; i++)
    v[i] = simp(S, v[i]);
}

void simp_model(Memc *cc, Model *m, Derivs *d) {
  Simp S_ = simp_new(cc), *S = &S_; /* one memo: the model and derivatives
                                      share nodes */
  int n = m->n_state, nu = m->n_unknown, n_phase = m->n_phase, nc = m->n_cond;
  int ne = 2 * n_phase * n;
  simp_all(S, m->rhs, n_phase * n);
  simp_all(S, m->guess, n_phase * n);
  simp_all(S, m->oexpr, m->n_oexpr);
  for (int k = 0; k < n_phase; k++) {
    m->phases[k].start = simp(S, m->phases[k].start);
    m->phases[k].len = simp(S, m->phases[k].len);
  }
  for (int i = 0; i < nc; i++)
    m->conds[i].g = simp(S, m->conds[i].g);
  for (int u = 0; u < nu; u++)
    m->unknowns[u].init = simp(S, m->unknowns[u].init);
  for (int i = 0; i < m->n_output; i++)
    m->outputs[i].value = simp(S, m->outputs[i].value);
  if (d) {
    simp_all(S, d->dfdy, n_phase * n * n);
    simp_all(S, d->dfdu, n_phase * n * nu);
    simp_all(S, d->dfdt, n_phase * n);
    simp_all(S, d->dgde, nc * ne);
    simp_all(S, d->dgdu, nc * nu);
    simp_all(S, d->dstart, n_phase * nu);
    simp_all(S, d->dlen, n_phase * nu);
    simp_all(S, d->dfdp, n_phase * n * m->n_param);
    simp_all(S, d->dgdp, nc * m->n_param);
    simp_all(S, d->dstart_p, n_phase * m->n_param);
    simp_all(S, d->dlen_p, n_phase * m->n_param);
  }
}
