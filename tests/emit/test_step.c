/*
 * test_step.c -- step(x, x0, g), 1 - step(...) and window(...) as the
 * front end lowers them (lower.c: logistic(w) = 1/(1 + exp(w))) and diff.c
 * differentiates them, through the whole front end (parse, check, diff,
 * simplify) on a spec held here, evaluated by a reference interpreter of
 * the DAG (the semantics of the emitted C).  Asserted:
 *   - values and derivatives (in the state, in g and in x0) against closed
 *     forms evaluated in long double, 0.5 e^x / cosh x and g / (2 cosh^2 x),
 *     over x = g (u - x0) in [-40, 40]: values relatively (both tails of
 *     s and of 1 - s are computed, not rounding residues: 0.5 (1 + tanh x)
 *     is 0 below x ~ -19 and fails this) up to the cut |x| = 22, exactly 0
 *     or 1 beyond; derivatives within 8e-16 of their peak everywhere and
 *     relatively where the value is small;
 *   - s within 2.5e-16 absolute of the old lowering 0.5 (1 + tanh x);
 *   - no overflow: at |x| = 400 and 1e6, both signs, and with g = 1e4 and
 *     g = 1e6, every value is 0 or 1 as the sign says and every derivative
 *     exactly 0, never NaN or inf;
 *   - one exp per step: f and all its derivatives in a row reach one
 *     logistic node (CSE emits one call per distinct node) and no tanh.
 */
#include "memc.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "echeck.h"

static const char spec[] =
    "problem steptest \"step, its complement and window\"\n"
    "param g = 1\n"
    "param x0 = 0\n"
    "indep t\n"
    "state u, v, w\n"
    "phase all: t in [0, 1]\n"
    "u' = step(u, x0, g)\n"
    "v' = 1 - step(u, x0, g)\n"
    "w' = window(u, x0, x0 + 2, g)\n"
    "at all.start: u = 0, v = 0, w = 0\n";

enum { NS = 3, NP = 2, P_G = 0, P_X0 = 1 };

/* The reference interpreter (test_passes.c's, with parameters and t). */
static double eval(const Expr *e, const double *y, const double *par) {
  double a = e->a ? eval(e->a, y, par) : 0, b = e->b ? eval(e->b, y, par) : 0;
  switch (e->kind) {
  case E_NUM: return e->num;
  case E_VAR:
    return e->vk == V_STATE ? y[e->index] : e->vk == V_PARAM ? par[e->index]
                                                              : 0.5; /* t */
  case E_ADD: return a + b;
  case E_SUB: return a - b;
  case E_MUL: return a * b;
  case E_DIV: return a / b;
  case E_POW: return pow(a, b);
  case E_NEG: return -a;
  case E_COND: return a > 0 ? b : eval(e->c, y, par);
  case E_CALL:
    if (e->fn == F__COUNT)
      break;
    return dag_func_fold(e->fn, a, b); /* the libm the program calls */
  }
  abort();
}

/* distinct calls of fn reachable from e (marks in seen[id]) */
static int count_calls(const Expr *e, Func fn, unsigned char *seen) {
  if (!e || seen[e->id])
    return 0;
  seen[e->id] = 1;
  return (e->kind == E_CALL && e->fn == fn) + count_calls(e->a, fn, seen) +
         count_calls(e->b, fn, seen) + count_calls(e->c, fn, seen);
}

/* a row's value and its derivatives: state u, params g and x0 */
typedef struct Row {
  double f, du, dg, dx0;
} Row;

static Row row(const Model *m, const Derivs *d, int i, const double *y,
               const double *par) {
  return (Row){eval(m->rhs[i], y, par), eval(d->dfdy[i * NS + 0], y, par),
               eval(d->dfdp[i * NP + P_G], y, par),
               eval(d->dfdp[i * NP + P_X0], y, par)};
}

static double rel(double got, long double want) {
  return want == 0 ? fabs(got) : (double)fabsl((got - want) / want);
}

static void worse(double *w, double e) {
  if (e > *w)
    *w = e;
}

/* x = g (u - x0) in [-40, 40] with g = 1, x0 = 0 (x = u) and with g = 20,
 * x0 = 0.3 (u = x0 + x/g, the collar's sharpness), against long double
 * closed forms:
 *   values: relative error where |x| <= 22 (both tails of s and of 1 - s
 *     computed), beyond it exactly 0 or 1 and at most 7.8e-20 off (the
 *     cut |w| = 2|x| > 44);
 *   derivatives: absolute error against their peak (g/2 for d/du), and
 *     relative error on the side where the value is small (where 1 - s is
 *     about 1; on the other side 1 - s is a difference, accurate to half
 *     an ulp of 1 like the tanh form's 1 - tanh^2). */
static void test_accuracy(const Model *m, const Derivs *d) {
  static const double gs[][2] = {{1.0, 0.0}, {20.0, 0.3}};
  for (int k = 0; k < 2; k++) {
    double g = gs[k][0], x0 = gs[k][1], par[NP] = {g, x0};
    double w_rel = 0, w_cut = 0, w_dpeak = 0, w_drel = 0, w_tanh = 0;
    double w_win = 0, w_wind = 0;
    for (int i = -4000; i <= 4000; i++) {
      double u = x0 + (i / 100.0) / g;
      double y[NS] = {u, 0, 0};
      /* the closed forms at the argument as rounded in double, which the
       * lowering negates and doubles exactly (the rounding of g (u - x0)
       * is the condition of the problem, |x| ulps, not the lowering's) */
      long double x = g * (u - x0), ug = u - x0;
      long double ch = coshl(x), s = 0.5L * expl(x) / ch,
                  c = 0.5L * expl(-x) / ch, ds = 0.5L / (ch * ch); /* d/dx */
      Row r = row(m, d, 0, y, par), rc = row(m, d, 1, y, par);
      if (fabsl(x) <= 22) {
        worse(&w_rel, rel(r.f, s));
        worse(&w_rel, rel(rc.f, c));
      } else {
        bool zero_one = (r.f == 0 || r.f == 1) && rc.f == 1 - r.f;
        worse(&w_cut, zero_one ? (double)fabsl(r.f - s) : 1.0);
      }
      /* d/du = g s'(x), d/dg = (u - x0) s'(x), d/dx0 = -g s'(x); the
       * complement's are the negatives; the peak of s' is 1/2 */
      long double want[4] = {g * ds, ug * ds, -g * ds, 0};
      long double peak[3] = {0.5L * g, 0.5L * fabsl(ug), 0.5L * g};
      double got[2][3] = {{r.du, r.dg, r.dx0}, {rc.du, rc.dg, rc.dx0}};
      for (int q = 0; q < 3; q++)
        for (int sg = 0; sg < 2; sg++) {
          long double wq = sg ? -want[q] : want[q];
          if (peak[q] > 0)
            worse(&w_dpeak, (double)(fabsl(got[sg][q] - wq) / peak[q]));
          bool small = sg ? x >= 0 : x <= 0; /* s resp. 1 - s <= 1/2 */
          if (small && fabsl(x) <= 22 && wq != 0)
            worse(&w_drel, rel(got[sg][q], wq));
        }
      double old = 0.5 * (1.0 + tanh(g * (u - x0)));
      worse(&w_tanh, fabs(r.f - old));
      /* window(u, x0, x0 + 2, g) = s(x) - s(x - 2g): absolute, it is
       * a difference of two steps near 1 above x0 + 2 */
      long double x1 = g * (u - (x0 + 2.0));
      long double ch1 = coshl(x1);
      long double wv = 0.5L * (tanhl(x) - tanhl(x1));
      long double wd = g * (0.5L / (ch * ch) - 0.5L / (ch1 * ch1));
      Row rw = row(m, d, 2, y, par);
      worse(&w_win, (double)fabsl(rw.f - wv));
      worse(&w_wind, (double)fabsl((rw.du - wd) / (0.5L * g)));
    }
    printf("g=%g: values rel err %.3g (|x| <= 22), cut %.3g (|x| > 22); "
           "derivatives err/peak %.3g, rel err (small side) %.3g; "
           "|s - 0.5(1+tanh)| %.3g; window abs %.3g, derivative/peak %.3g\n",
           g, w_rel, w_cut, w_dpeak, w_drel, w_tanh, w_win, w_wind);
    CHECK(w_rel <= 4e-16, "step, 1 - step: relative error %g > 4e-16",
          w_rel);
    CHECK(w_cut <= 8e-20, "step, 1 - step beyond |x| = 22: %g from the "
          "closed form, want 0 or 1 within 8e-20", w_cut);
    /* where s -> 1, 1/(1 + exp(w)) is off by up to 1.5 ulps of 1 (the
     * rounding of 1 + exp(w), of the quotient): 1 - s by 1.7e-16, the
     * derivative 2g s (1 - s) by 4 x 1.7e-16 of its peak g/2 */
    CHECK(w_dpeak <= 8e-16, "derivatives: error %g of their peak > 8e-16",
          w_dpeak);
    CHECK(w_drel <= 8e-16, "derivatives: relative error %g > 8e-16 where "
          "the value is small", w_drel);
    CHECK(w_tanh <= 2.5e-16, "|step - 0.5(1 + tanh)| = %g > 2.5e-16",
          w_tanh);
    CHECK(w_win <= 4.5e-16, "window: absolute error %g > 4.5e-16", w_win);
    CHECK(w_wind <= 1.5e-15, "d window/du: error %g of the peak > 1.5e-15 "
          "(two steps' 8e-16)", w_wind);
  }
}

/* |g (u - x0)| = 400 and 1e6, both signs, by u and by g, where exp(w)
 * would be inf or 0: values exactly 0 or 1, derivatives exactly 0 (the
 * true ones are below 1e-340), nothing NaN */
static void test_overflow(const Model *m, const Derivs *d) {
  static const double cases[][3] = { /* g, x0, u */
      {1, 0, 400},   {1, 0, -400},    {1, 0, 1e6},     {1, 0, -1e6},
      {1e4, 0.5, 0.54}, {1e4, 0.5, 0.46}, {1e6, 0, 1},  {1e6, 0, -1},
      {4000, 5e-5, 0.1 + 5e-5},  {4000, 5e-5, -0.1 + 5e-5}};
  for (size_t k = 0; k < sizeof cases / sizeof *cases; k++) {
    double par[NP] = {cases[k][0], cases[k][1]}, y[NS] = {cases[k][2], 0, 0};
    bool up = cases[k][2] > cases[k][1], in = up && cases[k][2] < par[1] + 2;
    Row r = row(m, d, 0, y, par), rc = row(m, d, 1, y, par),
        rw = row(m, d, 2, y, par);
    printf("g=%g x0=%g u=%g: step %g (%g %g %g), 1-step %g (%g %g %g), "
           "window %g (%g %g %g)\n",
           par[0], par[1], y[0], r.f, r.du, r.dg, r.dx0, rc.f, rc.du, rc.dg,
           rc.dx0, rw.f, rw.du, rw.dg, rw.dx0);
    CHECK(r.f == (up ? 1.0 : 0.0) && rc.f == (up ? 0.0 : 1.0) &&
              rw.f == (in ? 1.0 : 0.0),
          "g=%g u=%g: step %g, 1 - step %g, window %g", par[0], y[0], r.f,
          rc.f, rw.f);
    const Row *rs[] = {&r, &rc, &rw};
    for (int i = 0; i < 3; i++)
      CHECK(rs[i]->du == 0 && rs[i]->dg == 0 && rs[i]->dx0 == 0,
            "g=%g u=%g row %d: derivatives %g %g %g, want exactly 0", par[0],
            y[0], i, rs[i]->du, rs[i]->dg, rs[i]->dx0);
  }
}

/* one logistic (one exp) per step, shared by f and every derivative of
 * the row (CSE emits one call per distinct node); no tanh, no bare exp */
static void test_one_exp(Memc *cc, const Model *m, const Derivs *d) {
  static const int want[NS] = {1, 1, 2}; /* window: two steps */
  int n = dag_count(cc);
  unsigned char *seen = calloc((size_t)n, 1), *other = calloc((size_t)n, 1);
  unsigned char *aseen = calloc((size_t)n, 1);
  int all = 0;
  for (int i = 0; i < NS; i++) {
    memset(seen, 0, (size_t)n);
    Expr *roots[1 + NS + 1 + NP];
    int nr = 0;
    roots[nr++] = m->rhs[i];
    for (int j = 0; j < NS; j++)
      roots[nr++] = d->dfdy[i * NS + j];
    roots[nr++] = d->dfdt[i];
    for (int q = 0; q < NP; q++)
      roots[nr++] = d->dfdp[i * NP + q];
    int nl = 0, nt = 0, ne = 0;
    for (int r = 0; r < nr; r++) {
      nl += count_calls(roots[r], F_LOGISTIC, seen);
      all += count_calls(roots[r], F_LOGISTIC, aseen);
      memset(other, 0, (size_t)n);
      nt += count_calls(roots[r], F_TANH, other);
      memset(other, 0, (size_t)n);
      ne += count_calls(roots[r], F_EXP, other);
    }
    CHECK(nl == want[i] && nt == 0 && ne == 0,
          "row %d: f and its derivatives reach %d logistic (want %d), %d "
          "tanh, %d exp", i, nl, want[i], nt, ne);
  }
  /* u' and window share step(u, x0, g); 1 - step has its own argument */
  CHECK(all == 3, "the three rows reach %d distinct logistic, want 3", all);
  free(seen);
  free(other);
  free(aseen);
}

int main(void) {
  Memc cc;
  Source src = {"steptest.mem", spec, sizeof spec - 1};
  memc_init(&cc, &src);
  Ast *ast = parse_file(&cc, &src);
  Model *m = ast ? check_spec(&cc, ast, &src) : NULL;
  if (!m || diag_errors(&cc)) {
    fprintf(stderr, "FAIL: the test spec does not compile\n");
    return 1;
  }
  CHECK(m->n_state == NS && m->n_param == NP && m->n_phase == 1,
        "the model's shape");
  Derivs *d = diff_model(&cc, m);
  simp_model(&cc, m, d);
  test_accuracy(m, d);
  test_overflow(m, d);
  test_one_exp(&cc, m, d);
  arena_release(&cc.arena);
  printf("%d checks, %d failed\n", checks, fails);
  return fails != 0;
}
