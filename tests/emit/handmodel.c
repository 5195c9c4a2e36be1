/*
 * handmodel.c -- a Model built by hand, without the front end, that uses
 * every expression kind the back end knows: all Funcs, pow with constant
 * and variable exponent, conditionals, two phases whose bounds depend on
 * an unknown, interface and coupled boundary conditions, aggregates and a
 * sweep-derivative output, a parameter in ODEs, a condition and a phase
 * length (parameter Jacobians), and a preparation stage (parameter and
 * unknown swapped) with a default continuation.  `handmodel OUT.c` runs
 * diff -> simplify -> CSE -> emit on it and writes the C, which the Jacobian harness (jaccheck.c)
 * then checks against finite differences.  It keeps the back end testable
 * on its own, and covers node kinds no shipped spec happens to use.
 */
#include "memc.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* the compiler context of the passes under test (memc_init in main, its
 * arena released at the end) */
static Memc cc_, *const cc = &cc_;

static Expr *N(double v) { return dag_num(cc, v); }
static Expr *Y(int j) { return dag_var(cc, V_STATE, j); }
static Expr *T(void) { return dag_var(cc, V_INDEP, 0); }
static Expr *P(int i) { return dag_var(cc, V_PARAM, i); }
static Expr *U(int i) { return dag_var(cc, V_UNKNOWN, i); }
static Expr *EN(int i) { return dag_var(cc, V_END, i); }
static Expr *add(Expr *a, Expr *b) { return dag_binary(cc, E_ADD, a, b); }
static Expr *sub(Expr *a, Expr *b) { return dag_binary(cc, E_SUB, a, b); }
static Expr *mul(Expr *a, Expr *b) { return dag_binary(cc, E_MUL, a, b); }
static Expr *dv(Expr *a, Expr *b) { return dag_binary(cc, E_DIV, a, b); }
static Expr *pw(Expr *a, Expr *b) { return dag_binary(cc, E_POW, a, b); }
static Expr *fn(Func f, Expr *a) { return dag_call(cc, f, a, NULL); }

static Sym sym(const char *name, const char *unit, int line) {
  Sym s = {0};
  s.name = name;
  s.unit = unit;
  s.doc = "";
  s.loc.line = line;
  return s;
}

static const char spec_text[] =
    "# not a real spec: the hand-built model of tests/emit/handmodel.c\n"
    "# quoting test: \"quotes\", back\\slash, tab\t, trigraph ?\?= end\n";

static Model *build(void) {
  Model *m = arena_alloc(&cc->arena, sizeof *m);
  int n = 2, nu = 1, np = 2;
  m->name = "handmodel";
  m->indep = "s";
  m->src.path = "handmodel";
  m->src.text = spec_text;
  m->src.len = strlen(spec_text);
  m->n_state = n;
  m->n_param = 1;
  m->n_unknown = nu;
  m->n_phase = np;
  m->states = arena_alloc(&cc->arena, 2 * sizeof(Sym));
  m->states[0] = sym("a", "um", 3);
  m->states[1] = sym("b", "", 4);
  m->params = arena_alloc(&cc->arena, sizeof(Sym));
  m->params[0] = sym("p", "pN", 5);
  m->params[0].value = 0.75;
  m->params[0].doc = "a \"param\"";
  m->unknowns = arena_alloc(&cc->arena, sizeof(Sym));
  m->unknowns[0] = sym("u", "", 6);
  m->unknowns[0].init = add(N(0.8), mul(N(0.1), P(0)));
  m->phases = arena_alloc(&cc->arena, 2 * sizeof(Phase));
  m->phases[0] = (Phase){"left", {7, 1}, N(0.0), U(0), 5, 0.0};
  /* the right phase's length depends on the parameter: bounds_pjac */
  m->phases[1] = (Phase){"right", {8, 1}, U(0),
                         sub(add(N(1.5), mul(N(0.5), P(0))), U(0)), 7, 0.5};

  m->rhs = arena_alloc(&cc->arena, (size_t)(np * n) * sizeof(Expr *));
  m->rhs_loc = arena_alloc(&cc->arena, (size_t)(np * n) * sizeof(Loc));
  Expr *y0 = Y(0), *y1 = Y(1), *t = T(), *u = U(0), *p = P(0);
  m->rhs[0] = sub(add(mul(y1, fn(F_SIN, y0)), pw(y0, N(3.0))),
                  mul(mul(u, t), p));
  m->rhs[1] = add(add(add(mul(fn(F_EXP, dag_neg(cc, y1)), fn(F_COS, t)),
                          fn(F_SQRT, add(N(1.0), mul(y0, y0)))),
                      fn(F_LOG, add(N(2.0), fn(F_TANH, y1)))),
                  dag_call(cc, F_ATAN2, y0, add(N(1.0), mul(y1, y1))));
  m->rhs[2] = add(mul(fn(F_ABS, sub(y0, N(0.3))), fn(F_SINH, y1)),
                  pw(add(N(1.5), mul(y1, y1)), y0));
  m->rhs[3] = add(
      add(add(dag_cond(cc, y0, mul(y1, y1), dag_neg(cc, y1)),
              fn(F_ASIN, mul(N(0.5), fn(F_TANH, y0)))),
          add(fn(F_ACOS, mul(N(0.3), fn(F_TANH, y1))),
              fn(F_ATAN, mul(mul(y0, u), pw(p, y1))))),
      dv(fn(F_COSH, y1), add(N(2.0), fn(F_TAN, mul(N(0.5), fn(F_TANH, y0))))));
  for (int i = 0; i < np * n; i++)
    m->rhs_loc[i].line = 10 + i;

  /* ends: phase k side e state j at (2k+e)*n + j */
  m->n_cond = np * n + nu;
  m->conds = arena_alloc(&cc->arena, (size_t)m->n_cond * sizeof(Cond));
  m->conds[0] = (Cond){sub(EN(0), p), {20, 1}, "a = p"};
  m->conds[1] = (Cond){sub(add(EN(1), fn(F_SIN, EN(3))), N(0.5)), {21, 1},
                       "b + sin(b@end) = 0.5"};
  m->conds[2] = (Cond){sub(EN(4), EN(2)), {0, 0}, NULL};
  m->conds[3] = (Cond){sub(EN(5), EN(3)), {0, 0}, NULL};
  m->conds[4] = (Cond){sub(mul(EN(7), EN(6)), mul(u, u)), {22, 1},
                       "a*b = u^2 /* not a comment */"};

  m->guess = arena_alloc(&cc->arena, (size_t)(np * n) * sizeof(Expr *));
  for (int k = 0; k < np; k++) {
    m->guess[k * n + 0] = add(N(1.0), mul(N(0.1), t));
    m->guess[k * n + 1] = sub(N(0.5), mul(mul(N(0.2), t), p));
  }
  m->n_oexpr = 2;
  m->oexpr = arena_alloc(&cc->arena, 2 * sizeof(Expr *));
  m->oexpr[0] = mul(y0, y0);
  m->oexpr[1] = add(y1, t);
  m->n_agg = 2;
  m->aggs = arena_alloc(&cc->arena, 2 * sizeof(Agg));
  m->aggs[0] = (Agg){AGG_INTEGRAL, -1, 0};
  m->aggs[1] = (Agg){AGG_MAX, 1, 1};
  m->n_output = 3;
  m->outputs = arena_alloc(&cc->arena, 3 * sizeof(Output));
  m->outputs[0] = (Output){sym("area", "um^2", 30), add(dag_var(cc, V_AGG, 0), u),
                           -1, -1};
  m->outputs[1] = (Output){sym("peak", "", 31), mul(dag_var(cc, V_AGG, 1), p),
                           -1, -1};
  m->outputs[2] = (Output){sym("slope", "", 32), NULL, 0, 1};
  m->rtol = 1e-4;
  m->atol = 0;
  m->max_nodes = 500;
  m->sweep_param = 0;
  m->sweep_from = 0.5;
  m->sweep_to = 1.0;
  m->sweep_steps = 5;
  return m;
}

/* The preparation stage, as data: p freed (solved for, starting at its
 * value) in place of u, fixed at 0.875; it continues in u (stage
 * parameter n_param + 0) from the value it is held at (NaN). */
static Stage *stage_of(const Model *m) {
  Stage *g = arena_alloc(&cc->arena, sizeof *g);
  g->name = "swap";
  g->doc = "";
  g->line = 40;
  g->n_free = 1;
  g->free_param = arena_alloc(&cc->arena, sizeof(int));
  g->fix_unknown = arena_alloc(&cc->arena, sizeof(int));
  g->fix_value = arena_alloc(&cc->arena, sizeof(double));
  g->free_param[0] = 0;
  g->fix_unknown[0] = 0;
  g->fix_value[0] = 0.875;
  g->sweep_param = -1;
  g->sweep_from = NAN;
  g->cont = (Cont){true, m->n_param, NAN, 1.0, 0.01, 0.1, 200, 33};
  return g;
}

int main(int argc, char **argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: handmodel OUT.c\n");
    return 2;
  }
  memc_init(cc, NULL);
  Model *m = build();
  m->n_stage = 1;
  m->stages = stage_of(m);
  Derivs *d = diff_model(cc, m);
  simp_model(cc, m, d);
  CseModel *cm = cse_model(cc, m, d);
  Emitted *c = emit_c(cc, m, cm);
  if (!c)
    return 1;
  FILE *fp = fopen(argv[1], "w");
  if (!fp || fputs(c->c_source, fp) < 0 || fclose(fp) != 0) {
    fprintf(stderr, "handmodel: cannot write %s\n", argv[1]);
    return 1;
  }
  arena_release(&cc->arena);
  return 0;
}
