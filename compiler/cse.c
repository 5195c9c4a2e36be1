/*
 * cse.c -- common subexpression elimination into straight-line programs.
 *
 * Hash-consing already made equal subexpressions the same node, so CSE is
 * only deciding which nodes get a named temporary: every non-leaf node
 * used more than once among the roots of one function (two parents, or a
 * parent and a root, or two roots).  Single-use nodes stay inline in
 * their one user, which keeps the emitted C readable.  Temps are ordered
 * by node id (a topological order: children are always older), except
 * that temps calling libm come first, with what they need.
 * Temps are evaluated eagerly even when only one branch of a conditional
 * needs them; the code has no side effects, so that only costs time.
 * The fused rhs program (rhs_fused, ABI 4) is one program over the roots
 * of rhs, rhs_jac and rhs_pjac: the same nodes, so the same operations
 * (bit for bit the same values), with each shared temp computed once.
 * The separate programs are still built: --dump=cse prints them and
 * rhs_pmask reads rhs_pjac's roots, but only rhs_fused is emitted.
 */
#include "memc.h"

#include <stdlib.h>

static bool is_leaf(const Expr *e) {
  return e->kind == E_NUM || e->kind == E_VAR;
}

typedef struct Walk {
  Arena *arena; /* the compilation's: nodes grows from it */
  int *uses; /* [n] */
  Vec nodes; /* every reachable non-leaf node, once */
} Walk;

static void visit(Walk *W, Expr *e) {
  if (!e || is_leaf(e))
    return;
  if (W->uses[e->id]++ > 0)
    return; /* children already counted from the first visit */
  vec_push(W->arena, &W->nodes, e);
  visit(W, e->a);
  visit(W, e->b);
  visit(W, e->c);
}

static int by_id(const void *x, const void *y) {
  const Expr *a = *(Expr *const *)x, *b = *(Expr *const *)y;
  return (a->id > b->id) - (a->id < b->id);
}

/* Does e's own expression (down to leaves and other temps) call libm? */
static bool own_call(const Expr *e, const int *is_temp, bool top) {
  if (!e || is_leaf(e) || (!top && is_temp[e->id]))
    return false;
  if (e->kind == E_CALL || (e->kind == E_POW && !(e->b->kind == E_NUM &&
                                                   e->b->num == 2.0)))
    return true; /* pow(x, 2.0) is x*x to the C compiler */
  return own_call(e->a, is_temp, false) || own_call(e->b, is_temp, false) ||
         own_call(e->c, is_temp, false);
}

/* The temps e's own expression uses, each placed (place) before e. */
static void place(Expr *e, bool top, const int *is_temp, bool *placed,
                  Expr **out, int *n_out) {
  if (!e || is_leaf(e))
    return;
  if (!top && is_temp[e->id]) {
    if (placed[e->id])
      return;
    placed[e->id] = true; /* children are older: no cycle */
    top = true;
  }
  place(e->a, false, is_temp, placed, out, n_out);
  place(e->b, false, is_temp, placed, out, n_out);
  place(e->c, false, is_temp, placed, out, n_out);
  if (top && is_temp[e->id])
    out[(*n_out)++] = e;
}

CseProg *cse_build(Memc *cc, Expr **roots, int n_root) {
  CseProg *p = arena_alloc(&cc->arena, sizeof *p);
  if (n_root > 0)
    dag_num(cc, 0.0); /* before n is taken: missing roots become this node */
  int n = dag_count(cc);
  Walk W = {&cc->arena, arena_alloc(&cc->arena, (size_t)(n + 1) * sizeof(int)),
            {0}};
  for (int i = 0; i < n_root; i++)
    visit(&W, roots[i]);
  Expr **temps =
      arena_alloc(&cc->arena, (size_t)(W.nodes.len + 1) * sizeof *temps);
  int nt = 0;
  for (int i = 0; i < W.nodes.len; i++) {
    Expr *e = W.nodes.data[i];
    if (W.uses[e->id] > 1)
      temps[nt++] = e;
  }
  qsort(temps, (size_t)nt, sizeof *temps, by_id);
  /* Temps that call libm (and what they need) first, then the rest, both
   * by id: a topological order in which fewer values are live across a
   * call, so the C compiler spills fewer (xmm registers are all
   * caller-saved).  The order changes no value. */
  int *tmark = W.uses; /* reused: 1 = a temp */
  for (int i = 0; i < n; i++)
    tmark[i] = 0;
  for (int i = 0; i < nt; i++)
    tmark[temps[i]->id] = 1;
  bool *placed = arena_alloc(&cc->arena, (size_t)(n + 1) * sizeof *placed);
  Expr **order = arena_alloc(&cc->arena, (size_t)(nt + 1) * sizeof *order);
  int no = 0;
  for (int pass = 0; pass < 2; pass++)
    for (int i = 0; i < nt; i++)
      if (!placed[temps[i]->id] &&
          (pass == 1 || own_call(temps[i], tmark, true))) {
        placed[temps[i]->id] = true;
        place(temps[i], true, tmark, placed, order, &no);
      }
  temps = order;
  p->n_temp = nt;
  p->temps = temps;
  p->n_root = n_root;
  p->roots = arena_alloc(&cc->arena, (size_t)(n_root + 1) * sizeof *p->roots);
  for (int i = 0; i < n_root; i++) /* a missing expression emits as 0 */
    p->roots[i] = roots[i] ? roots[i] : dag_num(cc, 0.0);
  p->n_slot = n;
  p->slot = arena_alloc(&cc->arena, (size_t)(n + 1) * sizeof *p->slot);
  for (int i = 0; i < n; i++)
    p->slot[i] = -1;
  for (int i = 0; i < nt; i++)
    p->slot[temps[i]->id] = i;
  return p;
}

/* ---- the model: one program per emitted function (per phase) */

static Expr **cat(Expr **dst, Expr **src, int n) {
  for (int i = 0; i < n; i++)
    *dst++ = src[i];
  return dst;
}

static Expr *or_zero(Memc *cc, Expr *e) { return e ? e : dag_num(cc, 0.0); }

CseModel *cse_model(Memc *cc, const Model *m, const Derivs *d) {
  int n = m->n_state, nu = m->n_unknown, n_phase = m->n_phase, nc = m->n_cond;
  int n_param = m->n_param;
  int ne = 2 * n_phase * n;
  CseModel *cm = arena_alloc(&cc->arena, sizeof *cm);
  int big = 2 * n + n * n + n * nu + n * n_param + nc * ne + nc * nu + nc * n_param +
            2 * n_phase * nu + 2 * n_phase * n_param + 2 * n_phase + nu + m->n_oexpr +
            m->n_output + 1;
  Expr **buf = arena_alloc(&cc->arena, (size_t)big * sizeof *buf);
  for (int f = 0; f < CSE__COUNT; f++) {
    bool per_phase = f == CSE_RHS || f == CSE_RHS_JAC || f == CSE_RHS_PJAC ||
                     f == CSE_GUESS || f == CSE_RHS_FUSED;
    cm->n_prog[f] = per_phase ? n_phase : 1;
    cm->prog[f] = arena_alloc(&cc->arena,
                              (size_t)(cm->n_prog[f] + 1) * sizeof(CseProg *));
  }
  for (int k = 0; k < n_phase; k++) {
    cm->prog[CSE_RHS][k] = cse_build(cc, m->rhs + k * n, n);
    Expr **e = cat(buf, d->dfdy + k * n * n, n * n);
    e = cat(e, d->dfdu + k * n * nu, n * nu);
    e = cat(e, d->dfdt + k * n, n);
    cm->prog[CSE_RHS_JAC][k] = cse_build(cc, buf, (int)(e - buf));
    cm->prog[CSE_RHS_PJAC][k] = cse_build(cc, d->dfdp + k * n * n_param, n * n_param);
    /* f, dfdy, dfdu, dfdt, dfdp: the three programs' roots as one */
    e = cat(buf, m->rhs + k * n, n);
    e = cat(e, d->dfdy + k * n * n, n * n);
    e = cat(e, d->dfdu + k * n * nu, n * nu);
    e = cat(e, d->dfdt + k * n, n);
    e = cat(e, d->dfdp + k * n * n_param, n * n_param);
    cm->prog[CSE_RHS_FUSED][k] = cse_build(cc, buf, (int)(e - buf));
    cm->prog[CSE_GUESS][k] = cse_build(cc, m->guess + k * n, n);
  }
  Expr **e;
  for (int i = 0; i < nc; i++)
    buf[i] = m->conds[i].g;
  cm->prog[CSE_BC][0] = cse_build(cc, buf, nc);
  e = cat(buf, d->dgde, nc * ne);
  e = cat(e, d->dgdu, nc * nu);
  cm->prog[CSE_BC_JAC][0] = cse_build(cc, buf, (int)(e - buf));
  cm->prog[CSE_BC_PJAC][0] = cse_build(cc, d->dgdp, nc * n_param);
  for (int k = 0; k < n_phase; k++) {
    buf[k] = m->phases[k].start;
    buf[n_phase + k] = m->phases[k].len;
  }
  cm->prog[CSE_BOUNDS][0] = cse_build(cc, buf, 2 * n_phase);
  e = cat(buf, d->dstart, n_phase * nu);
  e = cat(e, d->dlen, n_phase * nu);
  cm->prog[CSE_BOUNDS_JAC][0] = cse_build(cc, buf, (int)(e - buf));
  e = cat(buf, d->dstart_p, n_phase * n_param);
  e = cat(e, d->dlen_p, n_phase * n_param);
  cm->prog[CSE_BOUNDS_PJAC][0] = cse_build(cc, buf, (int)(e - buf));
  for (int u = 0; u < nu; u++)
    buf[u] = or_zero(cc, m->unknowns[u].init);
  cm->prog[CSE_UNK_GUESS][0] = cse_build(cc, buf, nu);
  cm->prog[CSE_OEXPR][0] = cse_build(cc, m->oexpr, m->n_oexpr);
  for (int i = 0; i < m->n_output; i++)
    buf[i] = or_zero(cc, m->outputs[i].value);
  cm->prog[CSE_OUTPUT][0] = cse_build(cc, buf, m->n_output);
  return cm;
}

const char *cse_fn_name(CseFn f) {
  static const char *const names[CSE__COUNT] = {
      [CSE_RHS] = "rhs",         [CSE_RHS_JAC] = "rhs_jac",
      [CSE_RHS_PJAC] = "rhs_pjac", [CSE_GUESS] = "guess",
      [CSE_BC] = "bc",           [CSE_BC_JAC] = "bc_jac",
      [CSE_BC_PJAC] = "bc_pjac", [CSE_BOUNDS] = "bounds",
      [CSE_BOUNDS_JAC] = "bounds_jac", [CSE_BOUNDS_PJAC] = "bounds_pjac",
      [CSE_UNK_GUESS] = "unknown_guess",
      [CSE_OEXPR] = "oexpr",     [CSE_OUTPUT] = "output",
      [CSE_RHS_FUSED] = "rhs_fused",
  };
  return (f >= 0 && f < CSE__COUNT) ? names[f] : "?";
}

void cse_dump(FILE *fp, const CseModel *cm) {
  for (int f = 0; f < CSE__COUNT; f++) {
    for (int k = 0; k < cm->n_prog[f]; k++) {
      const CseProg *p = cm->prog[f][k];
      if (cm->n_prog[f] > 1 || f == CSE_RHS || f == CSE_RHS_JAC ||
          f == CSE_RHS_PJAC || f == CSE_GUESS || f == CSE_RHS_FUSED)
        fprintf(fp, "%s phase %d: %d temps, %d roots\n", cse_fn_name(f), k,
                p->n_temp, p->n_root);
      else
        fprintf(fp, "%s: %d temps, %d roots\n", cse_fn_name(f), p->n_temp,
                p->n_root);
      for (int i = 0; i < p->n_temp; i++) {
        fprintf(fp, "  t%d = ", i);
        emit_expr(fp, p, p->temps[i], true);
        fputc('\n', fp);
      }
      for (int i = 0; i < p->n_root; i++) {
        fprintf(fp, "  [%d] = ", i);
        emit_expr(fp, p, p->roots[i], false);
        fputc('\n', fp);
      }
    }
  }
}
