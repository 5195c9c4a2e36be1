/*
 * dag.c -- hash-consed expression nodes.
 *
 * Every constructor looks its (kind, operands, number bits) up in one open
 * addressing table before allocating, so structurally equal expressions are
 * the same pointer.  That makes CSE pointer identity and lets every later
 * pass memoise by node id (ids are dense and children are always older
 * than their parents).  Numbers are keyed by their bit pattern, so -0 and
 * +0 stay distinct (they differ under IEEE arithmetic) and a NaN equals
 * itself.  Constructors do no rewriting at all: simplification is a
 * separate pass (simplify.c) whose rules are argued for one by one.
 *
 * The table (Memc.dag) and the memos (Memo, shared by dag_depends,
 * diff.c and simplify.c) live in the compiler context and its arena; a
 * resize abandons the old array to the arena, which is fine: a
 * compilation is short, and its arena is released when it ends.
 */
#include "memc.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

void memc_init(Memc *cc, const Source *src) {
  *cc = (Memc){0};
  cc->diag.src = src;
  cc->diag.fp = stderr;
}

int dag_count(const Memc *cc) { return cc->dag.next_id; }

/* ---- memos over node ids */

void memo_begin(Memc *cc, Memo *mo) {
  int n = cc->dag.next_id;
  if (mo->cap < n) {
    mo->cap = 2 * n + 1024;
    mo->val = arena_alloc(&cc->arena, (size_t)mo->cap * sizeof *mo->val);
    mo->stamp = arena_alloc(&cc->arena, (size_t)mo->cap * sizeof *mo->stamp);
    mo->epoch = 0;
  }
  if (++mo->epoch == 0) { /* wrapped: old stamps could alias */
    memset(mo->stamp, 0, (size_t)mo->cap * sizeof *mo->stamp);
    mo->epoch = 1;
  }
  mo->n = n;
}

bool memo_get(const Memo *mo, const Expr *e, Expr **out) {
  if (e->id >= mo->n || mo->stamp[e->id] != mo->epoch)
    return false;
  *out = mo->val[e->id];
  return true;
}

void memo_put(Memo *mo, const Expr *e, Expr *r) {
  if (e->id >= mo->n)
    return;
  mo->val[e->id] = r;
  mo->stamp[e->id] = mo->epoch;
}

void memo_mark(Memo *mo, const Expr *e) { memo_put(mo, e, NULL); }

static uint64_t num_bits(double v) {
  uint64_t u;
  memcpy(&u, &v, sizeof u);
  return u;
}

static unsigned mix(unsigned h, uint64_t v) {
  /* FNV-1a over the 8 bytes: cheap and good enough for a few 10^5 nodes */
  for (int i = 0; i < 8; i++) {
    h ^= (unsigned)(v & 0xff);
    h *= 16777619u;
    v >>= 8;
  }
  return h;
}

static unsigned child_id(const Expr *e) { return e ? (unsigned)e->id + 1 : 0; }

static unsigned hash_key(const Expr *k) {
  unsigned h = 2166136261u;
  h = mix(h, (uint64_t)k->kind);
  switch (k->kind) {
  case E_NUM:
    h = mix(h, num_bits(k->num));
    break;
  case E_VAR:
    h = mix(h, ((uint64_t)k->vk << 32) | (uint32_t)k->index);
    break;
  default:
    h = mix(h, (uint64_t)k->fn);
    h = mix(h, child_id(k->a));
    h = mix(h, child_id(k->b));
    h = mix(h, child_id(k->c));
    break;
  }
  return h;
}

static bool same_key(const Expr *x, const Expr *k) {
  if (x->kind != k->kind)
    return false;
  switch (k->kind) {
  case E_NUM:
    return num_bits(x->num) == num_bits(k->num);
  case E_VAR:
    return x->vk == k->vk && x->index == k->index;
  default:
    return x->fn == k->fn && x->a == k->a && x->b == k->b && x->c == k->c;
  }
}

static void table_grow(Arena *A, Dag *D) {
  unsigned cap = D->cap ? D->cap * 2 : 1024;
  Expr **t = arena_alloc(A, cap * sizeof *t);
  for (unsigned i = 0; i < D->cap; i++) {
    Expr *e = D->table[i];
    if (!e)
      continue;
    unsigned j = e->hash & (cap - 1);
    while (t[j])
      j = (j + 1) & (cap - 1);
    t[j] = e;
  }
  D->table = t;
  D->cap = cap;
}

/* Find or create the node equal to *key. */
static Expr *intern(Memc *cc, const Expr *key) {
  Dag *D = &cc->dag;
  if (2 * (D->len + 1) > D->cap)
    table_grow(&cc->arena, D);
  unsigned h = hash_key(key);
  unsigned j = h & (D->cap - 1);
  for (; D->table[j]; j = (j + 1) & (D->cap - 1))
    if (D->table[j]->hash == h && same_key(D->table[j], key))
      return D->table[j];
  Expr *e = arena_alloc(&cc->arena, sizeof *e);
  *e = *key;
  e->hash = h;
  e->id = D->next_id++;
  D->table[j] = e;
  D->len++;
  return e;
}

Expr *dag_num(Memc *cc, double v) {
  Expr k = {.kind = E_NUM, .num = v};
  return intern(cc, &k);
}

Expr *dag_var(Memc *cc, VarKind vk, int index) {
  Expr k = {.kind = E_VAR, .vk = vk, .index = index};
  return intern(cc, &k);
}

Expr *dag_binary(Memc *cc, ExprKind kind, Expr *a, Expr *b) {
  Expr k = {.kind = kind, .a = a, .b = b};
  return intern(cc, &k);
}

Expr *dag_neg(Memc *cc, Expr *a) {
  Expr k = {.kind = E_NEG, .a = a};
  return intern(cc, &k);
}

Expr *dag_call(Memc *cc, Func fn, Expr *a, Expr *b) {
  Expr k = {.kind = E_CALL, .fn = fn, .a = a, .b = b};
  return intern(cc, &k);
}

Expr *dag_cond(Memc *cc, Expr *test, Expr *then, Expr *els) {
  Expr k = {.kind = E_COND, .a = test, .b = then, .c = els};
  return intern(cc, &k);
}

/* ---- the function table (MEMC_FUNCS in memc.h) */

static const struct {
  const char *name, *c;
  int arity;
} funcs[F__COUNT] = {
#define X(E, NAME, ARITY, ARGS, C, FOLD, D, USER) [F_##E] = {NAME, C, ARITY},
    MEMC_FUNCS(X)
#undef X
};

const char *dag_func_name(Func fn) {
  return (fn >= 0 && fn < F__COUNT) ? funcs[fn].name : "?";
}

const char *dag_func_c(Func fn) {
  return (fn >= 0 && fn < F__COUNT) ? funcs[fn].c : "?";
}

/* constant folding: the FOLD column, with the libm the generated program
 * calls (simplify.c, and sema.c's constant defaults) */
double dag_func_fold(Func fn, double a, double b) {
  (void)b;
  switch (fn) {
#define X(E, NAME, ARITY, ARGS, C, FOLD, D, USER)                            \
  case F_##E:                                                                \
    return FOLD;
    MEMC_FUNCS(X)
#undef X
  case F__COUNT:
    break;
  }
  return NAN;
}

int dag_func_arity(Func fn) {
  return (fn >= 0 && fn < F__COUNT) ? funcs[fn].arity : 0;
}

/* ---- substitution, memoised by id so shared subtrees are visited once */

typedef struct Subst {
  Memc *cc;
  Expr **memo; /* [dag_count() at entry]; new nodes are never inputs */
  Expr *(*map)(void *ctx, VarKind vk, int index);
  void *ctx;
} Subst;

static Expr *subst(Subst *s, Expr *e) {
  if (!e)
    return NULL;
  if (s->memo[e->id])
    return s->memo[e->id];
  Expr *r = e;
  switch (e->kind) {
  case E_NUM:
    break;
  case E_VAR: {
    Expr *m = s->map(s->ctx, e->vk, e->index);
    if (m)
      r = m;
    break;
  }
  default: {
    Expr k = *e;
    k.a = subst(s, e->a);
    k.b = subst(s, e->b);
    k.c = subst(s, e->c);
    if (k.a != e->a || k.b != e->b || k.c != e->c)
      r = intern(s->cc, &k);
    break;
  }
  }
  s->memo[e->id] = r;
  return r;
}

Expr *dag_subst(Memc *cc, Expr *e,
                Expr *(*map)(void *ctx, VarKind vk, int index), void *ctx) {
  if (!e)
    return NULL;
  Subst s = {cc,
             arena_alloc(&cc->arena, (size_t)cc->dag.next_id * sizeof(Expr *)),
             map, ctx};
  return subst(&s, e);
}

/* ---- dependency test.  Called once per Jacobian entry, so the visited
 * marks are a Memo (Memc.dep) reused by every call. */

static bool depends(Memo *mo, Expr *e, VarKind vk, int index) {
  if (!e)
    return false;
  switch (e->kind) {
  case E_NUM:
    return false;
  case E_VAR:
    return e->vk == vk && e->index == index;
  default:
    break;
  }
  Expr *seen;
  if (memo_get(mo, e, &seen))
    return false; /* already searched, and a hit would have stopped us */
  memo_mark(mo, e);
  return depends(mo, e->a, vk, index) || depends(mo, e->b, vk, index) ||
         depends(mo, e->c, vk, index);
}

bool dag_depends(Memc *cc, Expr *e, VarKind vk, int index) {
  if (!e)
    return false;
  memo_begin(cc, &cc->dep);
  return depends(&cc->dep, e, vk, index);
}

/* ---- printing */

static const char *const var_prefix[] = {
    [V_INDEP] = "t",     [V_STATE] = "y",  [V_PARAM] = "par",
    [V_UNKNOWN] = "unk", [V_END] = "ends", [V_AGG] = "agg",
};

/* The shortest of %.15g, %.16g, %.17g that reads back as the same double:
 * exact like %.17g, but 0.3 stays 0.3 instead of 0.29999999999999999. */
void dag_format_num(char *buf, size_t size, double v) {
  for (int prec = 15; prec <= 17; prec++) {
    snprintf(buf, size, "%.*g", prec, v);
    if (strtod(buf, NULL) == v)
      return;
  }
}

void dag_print_num(FILE *fp, double v) {
  char buf[40];
  if (isnan(v))
    fputs("nan", fp);
  else if (isinf(v))
    fputs(v > 0 ? "inf" : "-inf", fp);
  else {
    dag_format_num(buf, sizeof buf, v);
    fputs(buf, fp);
  }
}

/* Precedence: 1 cond, 2 + -, 3 * /, 4 unary -, 5 ^, 6 atoms/calls. */
static int prec(const Expr *e) {
  switch (e->kind) {
  case E_COND: return 1;
  case E_ADD: case E_SUB: return 2;
  case E_MUL: case E_DIV: return 3;
  case E_NEG: return 4;
  case E_POW: return 5;
  case E_NUM: return (signbit(e->num) && !isnan(e->num)) ? 4 : 6;
  default: return 6;
  }
}

static void print_rec(FILE *fp, const Expr *e);

/* e as an operand that binds at least as tightly as min_prec */
static void print_sub(FILE *fp, const Expr *e, int min_prec) {
  if (prec(e) < min_prec) {
    fputc('(', fp);
    print_rec(fp, e);
    fputc(')', fp);
  } else {
    print_rec(fp, e);
  }
}

static void print_rec(FILE *fp, const Expr *e) {
  static const char ops[] = {[E_ADD] = '+', [E_SUB] = '-', [E_MUL] = '*',
                             [E_DIV] = '/', [E_POW] = '^'};
  switch (e->kind) {
  case E_NUM:
    dag_print_num(fp, e->num);
    break;
  case E_VAR:
    if (e->vk == V_INDEP)
      fputs("t", fp);
    else
      fprintf(fp, "%s[%d]", var_prefix[e->vk], e->index);
    break;
  case E_ADD: case E_SUB: case E_MUL: case E_DIV: {
    int p = prec(e);
    print_sub(fp, e->a, p);
    fprintf(fp, " %c ", ops[e->kind]);
    print_sub(fp, e->b, p + 1); /* left associative */
    break;
  }
  case E_POW:
    print_sub(fp, e->a, 6); /* right associative, and -x^2 is -(x^2) */
    fputs("^", fp);
    print_sub(fp, e->b, 5);
    break;
  case E_NEG:
    fputs("-", fp);
    print_sub(fp, e->a, 5);
    break;
  case E_CALL:
    fprintf(fp, "%s(", dag_func_name(e->fn));
    print_rec(fp, e->a);
    if (e->b) {
      fputs(", ", fp);
      print_rec(fp, e->b);
    }
    fputs(")", fp);
    break;
  case E_COND:
    print_sub(fp, e->a, 2);
    fputs(" > 0 ? ", fp);
    print_sub(fp, e->b, 2);
    fputs(" : ", fp);
    print_sub(fp, e->c, 1);
    break;
  }
}

void dag_print(FILE *fp, Expr *e) {
  if (!e)
    fputs("(null)", fp);
  else
    print_rec(fp, e);
}
