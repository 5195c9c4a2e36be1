/*
 * test_passes.c -- unit tests of the back-end passes on hand-built
 * expressions: hash-consing, the IEEE-safety of every simplifier rule
 * (rules that must NOT fire are tested as carefully as those that must),
 * derivatives against hand-derived formulas evaluated at many points, and
 * CSE temp selection.  Each failure prints the expression and the values.
 */
#define _POSIX_C_SOURCE 200809L /* open_memstream */
#include "memc.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* the compiler context of the passes under test (memc_init in main, its
 * arena released at the end) */
static Memc cc_, *const cc = &cc_;

#include "echeck.h"

static Expr *N(double v) { return dag_num(cc, v); }
static Expr *X(void) { return dag_var(cc, V_STATE, 0); }
static Expr *Y(void) { return dag_var(cc, V_STATE, 1); }
static Expr *add(Expr *a, Expr *b) { return dag_binary(cc, E_ADD, a, b); }
static Expr *sub(Expr *a, Expr *b) { return dag_binary(cc, E_SUB, a, b); }
static Expr *mul(Expr *a, Expr *b) { return dag_binary(cc, E_MUL, a, b); }
static Expr *dv(Expr *a, Expr *b) { return dag_binary(cc, E_DIV, a, b); }
static Expr *pw(Expr *a, Expr *b) { return dag_binary(cc, E_POW, a, b); }
static Expr *fn(Func f, Expr *a) { return dag_call(cc, f, a, NULL); }

/* Reference interpreter: the semantics emit.c's C must have. */
static double eval(const Expr *e, const double *y) {
  double a = e->a ? eval(e->a, y) : 0, b = e->b ? eval(e->b, y) : 0;
  switch (e->kind) {
  case E_NUM: return e->num;
  case E_VAR: return y[e->index];
  case E_ADD: return a + b;
  case E_SUB: return a - b;
  case E_MUL: return a * b;
  case E_DIV: return a / b;
  case E_POW: return pow(a, b);
  case E_NEG: return -a;
  case E_COND: return a > 0 ? b : eval(e->c, y);
  case E_CALL:
    switch (e->fn) {
    case F_SIN: return sin(a);
    case F_COS: return cos(a);
    case F_TAN: return tan(a);
    case F_EXP: return exp(a);
    case F_LOG: return log(a);
    case F_SQRT: return sqrt(a);
    case F_ABS: return fabs(a);
    case F_SINH: return sinh(a);
    case F_COSH: return cosh(a);
    case F_TANH: return tanh(a);
    case F_ASIN: return asin(a);
    case F_ACOS: return acos(a);
    case F_ATAN: return atan(a);
    case F_ATAN2: return atan2(a, b);
    case F_ASINH: return asinh(a);
    case F_ACOSH: return acosh(a);
    case F_ATANH: return atanh(a);
    case F_SIGN: return a > 0 ? 1.0 : a < 0 ? -1.0 : a;
    case F_LOGISTIC: return a > 44.0 ? 0.0 : a < -44.0 ? 1.0 : 1.0 / (1.0 + exp(a));
    case F__COUNT: break;
    }
  }
  abort();
}

/* same double, NaN == NaN, and the sign of zero matters */
static bool same(double a, double b) {
  if (isnan(a) || isnan(b))
    return isnan(a) && isnan(b);
  return a == b && signbit(a) == signbit(b);
}

static const double specials[] = {0.0,  -0.0, 1.0, -1.0, 2.5,     -3.75,
                                  1e300, -1e-300, INFINITY, -INFINITY, NAN};
#define NSPEC (int)(sizeof specials / sizeof *specials)

static void print_e(const char *label, Expr *e) {
  fprintf(stderr, "  %s: ", label);
  dag_print(stderr, e);
  fputc('\n', stderr);
}

/* simp(e) must equal e bit for bit at every pair of special values */
static void check_exact(Expr *e) {
  Expr *s = simp_expr(cc, e);
  for (int i = 0; i < NSPEC; i++)
    for (int j = 0; j < NSPEC; j++) {
      double y[2] = {specials[i], specials[j]};
      double a = eval(e, y), b = eval(s, y);
      checks++;
      if (!same(a, b)) {
        fails++;
        fprintf(stderr, "FAIL: simplification changes the value at "
                        "x=%g y=%g: %g vs %g\n", y[0], y[1], a, b);
        print_e("before", e);
        print_e("after", s);
        return;
      }
    }
}

/* The arena (arena.c): zeroed, maximally aligned blocks, small and above
 * a chunk; its strings; a Vec grown from it; arenas independent of each
 * other (releasing one keeps the other's blocks), a released arena empty
 * and reusable; and two compilations' contexts independent. */
static void test_arena(void) {
  Arena a = {0}, b = {0};
  char *s = arena_printf(&a, "%s-%d", "x", 42);
  CHECK(!strcmp(s, "x-42"), "arena_printf gave '%s'", s);
  char *sn = arena_strndup(&a, "abcdef", 3);
  CHECK(!strcmp(sn, "abc"), "arena_strndup gave '%s'", sn);
  bool zeroed = true, aligned = true;
  /* twice: the second round gets the first's memory back from malloc,
   * dirtied, so only arena_alloc's own zeroing passes */
  for (int round = 0; round < 2; round++) {
    for (size_t n = 0; n < 300000; n = 3 * n + 1) { /* 0, 1, ..., 265720 */
      unsigned char *p = arena_alloc(&b, n);
      for (size_t i = 0; i < n; i++)
        zeroed &= p[i] == 0;
      aligned &= (uintptr_t)p % _Alignof(max_align_t) == 0;
      memset(p, 0xa5, n); /* an overlapping later block would not be 0 */
    }
    if (round == 0)
      arena_release(&b);
  }
  CHECK(zeroed, "arena_alloc returns zeroed blocks");
  CHECK(aligned, "arena_alloc returns maximally aligned blocks");
  int items[1000];
  Vec v = {0};
  for (int i = 0; i < 1000; i++)
    vec_push(&b, &v, &items[i]);
  bool kept = v.len == 1000;
  for (int i = 0; kept && i < 1000; i++)
    kept = v.data[i] == &items[i];
  CHECK(kept, "vec_push keeps 1000 pushed pointers in order (len %d)",
        v.len);
  arena_release(&b);
  CHECK(b.chunks == NULL, "a released arena is empty");
  CHECK(!strcmp(s, "x-42") && !strcmp(sn, "abc"),
        "releasing one arena keeps another's blocks");
  char *t = arena_strdup(&b, "again");
  CHECK(!strcmp(t, "again"), "a released arena is reusable");
  arena_release(&a);
  arena_release(&b);
  CHECK(a.chunks == NULL && b.chunks == NULL, "both arenas released");

  Expr *e1 = add(X(), N(2.0));
  Memc c2;
  memc_init(&c2, NULL);
  Expr *e2 = dag_binary(&c2, E_ADD, dag_var(&c2, V_STATE, 0),
                        dag_num(&c2, 2.0));
  CHECK(e1 != e2 && e2->b->num == 2.0,
        "two compilations intern into their own DAGs");
  arena_release(&c2.arena);
  CHECK(add(X(), N(2.0)) == e1 && e1->b->num == 2.0,
        "a DAG survives releasing another compilation's arena");
}

static void test_dag(void) {
  Expr *a = add(mul(X(), N(2.0)), Y());
  Expr *b = add(mul(X(), N(2.0)), Y());
  CHECK(a == b, "equal structure must be the same node");
  CHECK(N(0.0) != N(-0.0), "+0 and -0 must stay distinct nodes");
  CHECK(N(NAN) == N(NAN), "NaN numbers hash by bits and are shared");
  CHECK(dag_var(cc, V_STATE, 0) != dag_var(cc, V_PARAM, 0), "var kinds differ");
  CHECK(a->id > a->a->id && a->id > a->b->id, "children are older");
  CHECK(dag_depends(cc, a, V_STATE, 0) && dag_depends(cc, a, V_STATE, 1) &&
            !dag_depends(cc, a, V_STATE, 2) && !dag_depends(cc, a, V_PARAM, 0),
        "dag_depends");
}

static Expr *swap_xy(void *ctx, VarKind vk, int index) {
  (void)ctx;
  if (vk == V_STATE && index <= 1)
    return dag_var(cc, V_STATE, 1 - index);
  return NULL;
}

static void test_subst(void) {
  Expr *e = sub(fn(F_SIN, X()), mul(Y(), X()));
  Expr *r = dag_subst(cc, e, swap_xy, NULL);
  CHECK(r == sub(fn(F_SIN, Y()), mul(X(), Y())), "dag_subst swaps x and y");
  CHECK(dag_subst(cc, N(3.0), swap_xy, NULL) == N(3.0), "subst of a constant");
}

static void test_simp(void) {
  Expr *x = X(), *y = Y();
  /* rules that must fire */
  CHECK(simp_expr(cc, mul(x, N(1.0))) == x, "x*1 -> x");
  CHECK(simp_expr(cc, mul(N(1.0), x)) == x, "1*x -> x");
  CHECK(simp_expr(cc, dv(x, N(1.0))) == x, "x/1 -> x");
  CHECK(simp_expr(cc, sub(x, N(0.0))) == x, "x-0 -> x");
  CHECK(simp_expr(cc, add(x, N(-0.0))) == x, "x+(-0) -> x");
  CHECK(simp_expr(cc, dag_neg(cc, dag_neg(cc, x))) == x, "--x -> x");
  CHECK(simp_expr(cc, pw(x, N(1.0))) == x, "x^1 -> x");
  CHECK(simp_expr(cc, pw(x, N(0.0))) == N(1.0), "x^0 -> 1");
  CHECK(simp_expr(cc, mul(x, N(-1.0))) == dag_neg(cc, x), "x*-1 -> -x");
  CHECK(simp_expr(cc, add(x, dag_neg(cc, y))) == sub(x, y), "x+-y -> x-y");
  CHECK(simp_expr(cc, sub(x, dag_neg(cc, y))) == add(x, y), "x--y -> x+y");
  CHECK(simp_expr(cc, add(mul(N(2.0), N(3.0)), N(0.5))) == N(6.5), "folding");
  CHECK(simp_expr(cc, fn(F_SQRT, N(4.0))) == N(2.0), "folding calls");
  CHECK(simp_expr(cc, dv(N(1.0), N(0.0))) == N(INFINITY), "1/0 folds to inf");
  CHECK(simp_expr(cc, dag_neg(cc, N(0.0))) == N(-0.0), "-(0) folds to -0");
  CHECK(simp_expr(cc, dag_cond(cc, N(NAN), x, y)) == y, "NaN > 0 is false");
  CHECK(simp_expr(cc, dag_cond(cc, y, x, x)) == x, "c ? x : x -> x");
  CHECK(simp_expr(cc, mul(mul(x, N(1.0)), N(1.0))) == x, "nested rules");
  /* rules that must NOT fire: each would change some double */
  CHECK(simp_expr(cc, mul(x, N(0.0))) == mul(x, N(0.0)), "x*0 stays");
  CHECK(simp_expr(cc, mul(N(0.0), x)) == mul(N(0.0), x), "0*x stays");
  CHECK(simp_expr(cc, add(x, N(0.0))) == add(x, N(0.0)), "x+0 stays (x=-0)");
  CHECK(simp_expr(cc, add(N(0.0), x)) == add(N(0.0), x), "0+x stays (x=-0)");
  CHECK(simp_expr(cc, sub(x, x)) == sub(x, x), "x-x stays (inf, NaN)");
  CHECK(simp_expr(cc, dv(x, x)) == dv(x, x), "x/x stays");
  CHECK(simp_expr(cc, sub(N(0.0), x)) == sub(N(0.0), x), "0-x stays (x=0)");
  CHECK(simp_expr(cc, sub(x, N(-0.0))) == sub(x, N(-0.0)), "x-(-0) stays");
  CHECK(simp_expr(cc, add(add(x, N(1.0)), N(2.0))) == add(add(x, N(1.0)), N(2.0)),
        "no reassociation");
  /* and every one of them, fired or not, is exact at the special values */
  Expr *cases[] = {
      mul(x, N(1.0)),  mul(N(1.0), x),   dv(x, N(1.0)),   sub(x, N(0.0)),
      add(x, N(-0.0)), add(N(-0.0), x),  dag_neg(cc, dag_neg(cc, x)),
      pw(x, N(1.0)),   pw(x, N(0.0)),    pw(x, N(-0.0)),  mul(x, N(-1.0)),
      dv(x, N(-1.0)),  add(x, dag_neg(cc, y)), add(dag_neg(cc, x), y),
      sub(x, dag_neg(cc, y)), sub(N(-0.0), x), mul(x, N(0.0)), add(x, N(0.0)),
      sub(x, x),       dag_cond(cc, x, y, y), dag_cond(cc, N(-0.0), x, y),
      fn(F_ABS, N(-0.0)), mul(add(x, N(-0.0)), sub(y, N(0.0))),
  };
  for (size_t i = 0; i < sizeof cases / sizeof *cases; i++)
    check_exact(cases[i]);
}

/* d e / d x against a hand-derived formula, at several points */
static void check_diff(Expr *e, Expr *want, const char *what) {
  Expr *d = simp_expr(cc, diff_expr(cc, e, V_STATE, 0));
  static const double pts[][2] = {{0.3, 0.7},  {-0.45, 1.3}, {0.9, -0.2},
                                  {0.05, 2.0}, {-0.8, -0.6}};
  for (size_t i = 0; i < sizeof pts / sizeof *pts; i++) {
    double a = eval(d, pts[i]), b = eval(want, pts[i]);
    checks++;
    bool ok = fabs(a - b) <= 1e-14 * fmax(1.0, fabs(b)) ||
              (isnan(a) && isnan(b)); /* outside the domain: both NaN */
    if (!ok) {
      fails++;
      fprintf(stderr, "FAIL: d/dx %s at (%g, %g): %.17g, want %.17g\n", what,
              pts[i][0], pts[i][1], a, b);
      print_e("derivative", d);
      return;
    }
  }
}

static void test_diff(void) {
  Expr *x = X(), *y = Y();
  Expr *one = N(1.0);
  Expr *s1mx2 = fn(F_SQRT, sub(one, mul(x, x)));
  check_diff(fn(F_SIN, x), fn(F_COS, x), "sin");
  check_diff(fn(F_COS, x), dag_neg(cc, fn(F_SIN, x)), "cos");
  check_diff(fn(F_TAN, x), add(one, mul(fn(F_TAN, x), fn(F_TAN, x))), "tan");
  check_diff(fn(F_EXP, mul(N(2.0), x)), mul(N(2.0), fn(F_EXP, mul(N(2.0), x))),
             "exp(2x)");
  check_diff(fn(F_LOG, add(x, N(2.0))), dv(one, add(x, N(2.0))), "log");
  check_diff(fn(F_SQRT, add(x, N(2.0))),
             dv(N(0.5), fn(F_SQRT, add(x, N(2.0)))), "sqrt");
  check_diff(fn(F_ABS, x), fn(F_SIGN, x), "abs");
  check_diff(fn(F_SINH, x), fn(F_COSH, x), "sinh");
  check_diff(fn(F_COSH, x), fn(F_SINH, x), "cosh");
  check_diff(fn(F_TANH, x),
             dv(one, mul(fn(F_COSH, x), fn(F_COSH, x))), "tanh");
  check_diff(fn(F_ASIN, x), dv(one, s1mx2), "asin");
  check_diff(fn(F_ACOS, x), dag_neg(cc, dv(one, s1mx2)), "acos");
  check_diff(fn(F_ATAN, x), dv(one, add(one, mul(x, x))), "atan");
  check_diff(fn(F_ASINH, x), dv(one, pw(add(one, mul(x, x)), N(0.5))),
             "asinh");
  check_diff(fn(F_ACOSH, add(x, N(2.0))), /* acosh needs x > 1 */
             dv(one, mul(fn(F_SQRT, add(x, one)), fn(F_SQRT, add(x, N(3.0))))),
             "acosh(x + 2)");
  check_diff(fn(F_ATANH, x), dv(one, mul(sub(one, x), add(one, x))), "atanh");
  /* logistic(3x) = 1/(1 + exp(3x)): -3 exp(3x)/(1 + exp(3x))^2, written
   * as -(3/4)/cosh^2(3x/2) */
  check_diff(fn(F_LOGISTIC, mul(N(3.0), x)),
             dag_neg(cc, dv(N(0.75), mul(fn(F_COSH, mul(N(1.5), x)),
                                         fn(F_COSH, mul(N(1.5), x))))),
             "logistic(3x)");
  check_diff(dag_call(cc, F_ATAN2, x, y), dv(y, add(mul(x, x), mul(y, y))),
             "atan2(x, y) in x");
  check_diff(dag_call(cc, F_ATAN2, y, x),
             dv(dag_neg(cc, y), add(mul(x, x), mul(y, y))), "atan2(y, x) in x");
  check_diff(pw(x, N(3.0)), mul(N(3.0), mul(x, x)), "x^3");
  check_diff(pw(y, x), mul(pw(y, x), fn(F_LOG, y)), "y^x");
  check_diff(pw(x, x), mul(pw(x, x), add(fn(F_LOG, x), one)), "x^x");
  check_diff(dv(y, x), dag_neg(cc, dv(y, mul(x, x))), "y/x");
  check_diff(mul(fn(F_SIN, x), fn(F_SIN, x)),
             mul(N(2.0), mul(fn(F_SIN, x), fn(F_COS, x))), "sin^2 product");
  check_diff(dag_cond(cc, x, mul(x, x), dag_neg(cc, x)),
             dag_cond(cc, x, mul(N(2.0), x), N(-1.0)), "cond");
  /* structural zeros: no 0*stuff for the simplifier to choke on */
  CHECK(diff_expr(cc, mul(fn(F_EXP, y), y), V_STATE, 0) == N(0.0),
        "independent expression -> literal 0");
  CHECK(simp_expr(cc, diff_expr(cc, mul(x, fn(F_EXP, y)), V_STATE, 0)) ==
            fn(F_EXP, y),
        "d(x*g(y))/dx is g(y), no 0*x term");
  CHECK(diff_expr(cc, fn(F_SIGN, x), V_STATE, 0) == N(0.0), "sign' = 0");
  CHECK(simp_expr(cc, diff_expr(cc, x, V_STATE, 0)) == N(1.0), "dx/dx = 1");
}

static void test_cse(void) {
  Expr *x = X(), *y = Y();
  Expr *s = fn(F_SIN, mul(x, y)); /* shared by both roots */
  Expr *roots[2] = {add(s, x), mul(s, fn(F_COS, x))};
  CseProg *p = cse_build(cc, roots, 2);
  CHECK(p->n_temp == 1 && p->temps[0] == s, "one temp: the shared sin");
  CHECK(p->slot[s->id] == 0 && p->slot[s->a->id] == -1,
        "x*y is used once (inside the temp) and stays inline");
  Expr *roots2[2] = {s, s};
  CseProg *q = cse_build(cc, roots2, 2);
  CHECK(q->n_temp == 1, "a node that is two roots is a temp");
  Expr *e1 = mul(x, y), *e2 = add(e1, fn(F_EXP, e1)), *e3 = mul(e2, e2);
  CseProg *r = cse_build(cc, &e3, 1);
  CHECK(r->n_temp == 2 && r->temps[0] == e1 && r->temps[1] == e2,
        "temps in id order, so every temp is defined before use");
}

/* numbers in the emitted C must read back as the same double */
static void test_numbers(void) {
  const double v[] = {0.1, 0.3, 1.0 / 3.0, 2.0 / 3.0, 1e-300, 4.9e-324,
                      1.7976931348623157e308, -0.0, 123456789012345678.0,
                      0.1 + 0.2, 3.141592653589793, -2.5e-8};
  char buf[40];
  for (size_t i = 0; i < sizeof v / sizeof *v; i++) {
    dag_format_num(buf, sizeof buf, v[i]);
    double r = strtod(buf, NULL);
    CHECK(same(r, v[i]), "%.17g printed as %s reads back as %.17g", v[i], buf,
          r);
  }
  dag_format_num(buf, sizeof buf, 0.3);
  CHECK(!strcmp(buf, "0.3"), "0.3 printed as %s, want the short form", buf);
  dag_format_num(buf, sizeof buf, 0.1 + 0.2);
  CHECK(!strcmp(buf, "0.30000000000000004"), "0.1+0.2 printed as %s", buf);
}

/* what dag_print (define: false) or emit_expr (true) makes of e */
static char *printed(Expr *e, bool c) {
  char *buf = NULL;
  size_t len = 0;
  FILE *fp = open_memstream(&buf, &len);
  if (c)
    emit_expr(fp, NULL, e, false);
  else
    dag_print(fp, e);
  fclose(fp);
  char *r = arena_strdup(&cc->arena, buf);
  free(buf);
  return r;
}

/* parentheses must keep the evaluation order (floating point is not
 * associative) and unary minus must not merge with a binary one */
static void test_print(void) {
  Expr *x = X(), *y = Y(), *z = dag_var(cc, V_PARAM, 0);
  static const struct {
    int k;
    const char *dag, *c;
  } want[] = {
      {0, "y[0] - (y[1] - par[0])", "y[0] - (y[1] - par[0])"},
      {1, "y[0] - y[1] - par[0]", "y[0] - y[1] - par[0]"},
      {2, "y[0] / (y[1] * par[0])", "y[0] / (y[1] * par[0])"},
      {3, "-(y[0] + y[1])", "-(y[0] + y[1])"},
      {4, "y[0] - -y[1]", "y[0] - -y[1]"},
      {5, "-y[0]^2", "-pow(y[0], 2.0)"},
      {6, "(-1)^y[0]", "pow((-1.0), y[0])"},
      {7, "y[0] > 0 ? y[1] : -par[0]", "(y[0] > 0.0 ? y[1] : -par[0])"},
      {8, "y[0] + (y[1] + par[0])", "y[0] + (y[1] + par[0])"},
      {9, "2.5e-08 * inf", "2.5e-08 * INFINITY"},
      {10, "sign(y[0]) * abs(y[1])", "memc_sign(y[0]) * fabs(y[1])"},
  };
  Expr *e[] = {
      sub(x, sub(y, z)),
      sub(sub(x, y), z),
      dv(x, mul(y, z)),
      dag_neg(cc, add(x, y)),
      sub(x, dag_neg(cc, y)),
      dag_neg(cc, pw(x, N(2.0))),
      pw(N(-1.0), x),
      dag_cond(cc, x, y, dag_neg(cc, z)),
      add(x, add(y, z)),
      mul(N(2.5e-8), N(INFINITY)),
      mul(fn(F_SIGN, x), fn(F_ABS, y)),
  };
  for (size_t i = 0; i < sizeof e / sizeof *e; i++) {
    char *d = printed(e[i], false), *c = printed(e[i], true);
    CHECK(!strcmp(d, want[i].dag), "dump %s, want %s", d, want[i].dag);
    CHECK(!strcmp(c, want[i].c), "C %s, want %s", c, want[i].c);
  }
}

/* ---- random expressions: simp must be exact on every one of them, at
 * every pair of special values; diff must agree with finite differences */

static unsigned long long seed = 0x9E3779B97F4A7C15ull;
static unsigned rnd(unsigned n) {
  seed ^= seed << 13;
  seed ^= seed >> 7;
  seed ^= seed << 17;
  return (unsigned)((seed >> 33) % n);
}

/* leaves favour the constants the simplifier has rules for */
static Expr *random_expr(int depth) {
  static const double consts[] = {0.0, -0.0, 1.0, -1.0, 2.0, 0.5, INFINITY};
  if (depth == 0 || rnd(4) == 0) {
    unsigned r = rnd(10);
    if (r < 4)
      return r < 2 ? X() : Y();
    return N(consts[rnd(sizeof consts / sizeof *consts)]);
  }
  Expr *a = random_expr(depth - 1);
  switch (rnd(9)) {
  case 0: return add(a, random_expr(depth - 1));
  case 1: return sub(a, random_expr(depth - 1));
  case 2: return mul(a, random_expr(depth - 1));
  case 3: return dv(a, random_expr(depth - 1));
  case 4: return pw(a, random_expr(depth - 1));
  case 5: return dag_neg(cc, a);
  case 6: return dag_cond(cc, a, random_expr(depth - 1), random_expr(depth - 1));
  case 7: return dag_call(cc, F_ATAN2, a, random_expr(depth - 1));
  default: return fn((Func)rnd(F__COUNT), a); /* every function */
  }
}

static void test_random_simp(void) {
  int fired = 0;
  for (int i = 0; i < 2000; i++) {
    Expr *e = random_expr(4);
    fired += simp_expr(cc, e) != e;
    check_exact(e);
  }
  printf("random simplification: %d of 2000 expressions rewritten, all "
         "exact\n", fired);
  CHECK(fired > 500, "the random expressions exercise the rules");
}

/* smooth random expressions (no conditionals, abs or sign) for diff */
static Expr *smooth_expr(int depth) {
  if (depth == 0 || rnd(4) == 0) {
    unsigned r = rnd(6);
    return r < 2 ? X() : r < 4 ? Y() : N(0.25 + rnd(8) * 0.5);
  }
  static const Func fs[] = {F_SIN, F_COS, F_EXP, F_TANH, F_ATAN,
                            F_SINH, F_COSH};
  Expr *a = smooth_expr(depth - 1);
  switch (rnd(7)) {
  case 0: return add(a, smooth_expr(depth - 1));
  case 1: return sub(a, smooth_expr(depth - 1));
  case 2: return mul(a, smooth_expr(depth - 1));
  case 3: return dv(a, add(N(2.0), mul(smooth_expr(depth - 1),
                                        smooth_expr(depth - 1))));
  case 4: return pw(add(N(1.5), mul(a, a)), smooth_expr(depth - 1));
  case 5: return dag_neg(cc, a);
  default: return fn(fs[rnd(sizeof fs / sizeof *fs)], a);
  }
}

static void test_random_diff(void) {
  int bad = 0, compared = 0;
  for (int i = 0; i < 500 && bad < 3; i++) {
    Expr *e = smooth_expr(4);
    Expr *d = simp_expr(cc, diff_expr(cc, e, V_STATE, 0));
    double p[2] = {0.3 + 0.1 * rnd(5), -0.2 + 0.1 * rnd(5)};
    /* Richardson-extrapolated central differences, error O(h^4), at
     * h = 1e-2, 1e-2/4, ...: the estimate that changed least */
    double x0 = p[0], fd = 0, prev = 0, best = INFINITY;
    for (int k = 0; k < 8; k++) {
      double h = 1e-2 / (1 << (2 * k)), r = 0;
      for (int pass = 0; pass < 2; pass++) {
        double s = pass ? h / 2 : h, w = pass ? 4.0 / 3.0 : -1.0 / 3.0;
        p[0] = x0 + s;
        double fp = eval(e, p);
        p[0] = x0 - s;
        r += w * (fp - eval(e, p)) / (2 * s);
      }
      if (k > 0 && fabs(r - prev) < best) {
        best = fabs(r - prev);
        fd = r;
      }
      prev = r;
    }
    p[0] = x0;
    double an = eval(d, p), f = eval(e, p);
    if (!isfinite(an) || !isfinite(fd) || fabs(f) > 1e6)
      continue; /* overflowed: nothing to compare */
    checks++, compared++;
    if (!(fabs(an - fd) <= 1e-6 * fmax(1.0, fmax(fabs(an), fabs(f))))) {
      fails++, bad++;
      fprintf(stderr, "FAIL: d/dx at (%g, %g): %.12g, FD %.12g\n", p[0],
              p[1], an, fd);
      print_e("e", e);
      print_e("d", d);
    }
  }
  printf("random derivatives: %d of 500 compared with finite differences\n",
         compared);
  CHECK(compared > 400, "most random expressions are comparable");
}

int main(void) {
  memc_init(cc, NULL);
  test_arena();
  test_numbers();
  test_random_simp();
  test_random_diff();
  test_print();
  test_dag();
  test_subst();
  test_simp();
  test_diff();
  test_cse();
  printf("%d checks, %d failed\n", checks, fails);
  arena_release(&cc->arena);
  return fails ? 1 : 0;
}
