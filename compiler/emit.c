/*
 * emit.c -- one C file implementing the memrt.h section-1 ABI.
 *
 * The output is a pure function of the Model and its programs: no dates,
 * no absolute paths beyond what the user passed, ids only through the
 * program order, numbers in the shortest form that reads back exactly
 * (%.15g..%.17g, see dag_format_num).  So regenerating
 * gives identical bytes, which the golden and generated/ tests rely on.
 * It must compile warning-free under -Wall -Wextra -Wshadow
 * -Wmissing-prototypes -Werror, hence: every function is static, every
 * parameter is (void)-cast, helpers are emitted only when used, zero-length
 * tables become NULL, and '?' in strings is escaped (trigraphs).
 * Jacobian outputs are cleared first and then only entries that are not a
 * literal +0 are written; the runtime reads them as dense arrays.  That
 * includes the parameter Jacobians of ABI 2 (rhs_pjac, bc_pjac,
 * bounds_pjac), emitted for every problem and stage, and a `continue`
 * becomes a static const mrt_continuation that .cont points to.
 * ABI 4 adds rhs_fused, rhs, rhs_jac and rhs_pjac as one program (their
 * shared temps, sin/cos/tanh above all, computed once) and rhs_pmask, the
 * parameters each phase's dfdp depends on.  rhs_fused is the only body:
 * each output group (f; dfdy, dfdu, dfdt; dfdp) is optional and computed
 * in its own block, and rhs, rhs_jac, rhs_pjac are one-line calls of it
 * with the other groups NULL, into which the C compiler inlines it.
 * ABI 5 adds rhs_jmask, the entries of each phase's dfdy that are not the
 * literal +0 (the runtime's products with dfdy go over those only).
 */
#define _POSIX_C_SOURCE 200809L /* open_memstream */
#include "memc.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* a macro's expansion as a string (the emitted memc_logistic) */
#define EMIT_STR_(x) #x
#define EMIT_STR(x) EMIT_STR_(x)

/* The emitter's context: one per file (one problem; its stages are data). */
typedef struct Em {
  Memc *cc;
  FILE *fp;
  const Model *m;
  int phase;       /* the phase the per-phase notes refer to */
  unsigned *used; /* the helpers called, bits 1 << F_SIGN, F_LOGISTIC */
  const CseModel *cm; /* the programs (rhs_pmask reads rhs_pjac's roots) */
} Em;


static void put_num(FILE *fp, double v) {
  if (isnan(v)) {
    fputs("NAN", fp);
    return;
  }
  if (isinf(v)) {
    fputs(v > 0 ? "INFINITY" : "(-INFINITY)", fp);
    return;
  }
  char buf[40];
  dag_format_num(buf, sizeof buf, v);
  bool frac = strpbrk(buf, ".e") != NULL;
  if (buf[0] == '-')
    fprintf(fp, "(%s%s)", buf, frac ? "" : ".0");
  else
    fprintf(fp, "%s%s", buf, frac ? "" : ".0");
}

/* C precedence levels: 2 + -, 3 * /, 4 unary -, 6 atoms (literals, calls,
 * temps, parenthesised conditionals). */
static int c_prec(const Expr *e) {
  switch (e->kind) {
  case E_ADD: case E_SUB: return 2;
  case E_MUL: case E_DIV: return 3;
  case E_NEG: return 4;
  default: return 6;
  }
}

static bool is_temp(const CseProg *p, const Expr *e) {
  return p && e->id < p->n_slot && p->slot[e->id] >= 0;
}

/* used (may be NULL): the bit 1 << fn set for each helper function the
 * expression calls (memc_sign, memc_logistic: emitted when used) */
static void expr(FILE *fp, const CseProg *p, const Expr *e, bool define,
                 unsigned *used);

static void sub(FILE *fp, const CseProg *p, const Expr *e, int min_prec,
                unsigned *used) {
  int pr = is_temp(p, e) ? 6 : c_prec(e);
  if (pr < min_prec) {
    fputc('(', fp);
    expr(fp, p, e, false, used);
    fputc(')', fp);
  } else {
    expr(fp, p, e, false, used);
  }
}

static void expr(FILE *fp, const CseProg *p, const Expr *e, bool define,
                 unsigned *used) {
  static const char *const var_c[] = {
      [V_INDEP] = "t",     [V_STATE] = "y",  [V_PARAM] = "par",
      [V_UNKNOWN] = "unk", [V_END] = "ends", [V_AGG] = "agg",
  };
  static const char ops[] = {[E_ADD] = '+', [E_SUB] = '-', [E_MUL] = '*',
                             [E_DIV] = '/'};
  if (!define && is_temp(p, e)) {
    fprintf(fp, "t%d", p->slot[e->id]);
    return;
  }
  switch (e->kind) {
  case E_NUM:
    put_num(fp, e->num);
    break;
  case E_VAR:
    if (e->vk == V_INDEP)
      fputs("t", fp);
    else
      fprintf(fp, "%s[%d]", var_c[e->vk], e->index);
    break;
  case E_ADD: case E_SUB: case E_MUL: case E_DIV: {
    int pr = c_prec(e);
    /* right operand of equal precedence keeps its parentheses: floating
     * point addition is not associative */
    sub(fp, p, e->a, pr, used);
    fprintf(fp, " %c ", ops[e->kind]);
    sub(fp, p, e->b, pr + 1, used);
    break;
  }
  case E_POW:
    fputs("pow(", fp);
    expr(fp, p, e->a, false, used);
    fputs(", ", fp);
    expr(fp, p, e->b, false, used);
    fputs(")", fp);
    break;
  case E_NEG:
    fputs("-", fp);
    sub(fp, p, e->a, 5, used);
    break;
  case E_CALL:
    if ((e->fn == F_SIGN || e->fn == F_LOGISTIC) && used)
      *used |= 1u << e->fn;
    fprintf(fp, "%s(", dag_func_c(e->fn));
    expr(fp, p, e->a, false, used);
    if (e->b) {
      fputs(", ", fp);
      expr(fp, p, e->b, false, used);
    }
    fputs(")", fp);
    break;
  case E_COND:
    fputs("(", fp);
    sub(fp, p, e->a, 3, used);
    fputs(" > 0.0 ? ", fp);
    sub(fp, p, e->b, 3, used);
    fputs(" : ", fp);
    sub(fp, p, e->c, 3, used);
    fputs(")", fp);
    break;
  }
}

void emit_expr(FILE *fp, const CseProg *p, const Expr *e, bool define) {
  expr(fp, p, e, define, NULL);
}

/* ---- strings */

static void put_str(FILE *fp, const char *s) {
  if (!s) {
    fputs("NULL", fp);
    return;
  }
  fputc('"', fp);
  for (const unsigned char *c = (const unsigned char *)s; *c; c++) {
    switch (*c) {
    case '\\': fputs("\\\\", fp); break;
    case '"': fputs("\\\"", fp); break;
    case '\n': fputs("\\n", fp); break;
    case '\t': fputs("\\t", fp); break;
    case '?': fputs("\\?", fp); break; /* no trigraphs */
    default:
      if (*c < 0x20 || *c == 0x7f)
        fprintf(fp, "\\%03o", *c);
      else
        fputc(*c, fp);
    }
  }
  fputc('"', fp);
}

/* A string that may be NULL in the model but not in the ABI. */
static void put_str0(FILE *fp, const char *s) { put_str(fp, s ? s : ""); }

/* Text for a C comment, from a whitelist: letters, digits, blank and
 * "_.,:;=+-@()<>'%/^|!*" pass, except that a '*' next to a '/' (or at
 * either end) does not, so no comment end or nested comment start can
 * form.  Everything else -- '\\' (a line splice before a newline the C
 * compiler would join first), '?' (trigraphs: ??/ is a backslash),
 * newlines, quotes, control and non-ASCII bytes -- becomes '_'.  Names,
 * phase names, the spec path and the spec's equations reach comments;
 * their exact text is in string literals (put_str) anyway. */
static void put_comment_text(FILE *fp, const char *s) {
  if (!s)
    return;
  for (const char *p = s; *p; p++) {
    unsigned char c = (unsigned char)*p;
    bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
              (c >= '0' && c <= '9') ||
              (c && strchr(" _.,:;=+-@()<>'%/^|!*", c));
    if (c == '*' && (p == s || !p[1] || p[-1] == '/' || p[1] == '/'))
      ok = false;
    fputc(ok ? c : '_', fp);
  }
}

/* A spec fragment (an equation as written) for a comment: `#` comments
 * dropped and every run of blanks and newlines made one blank, then
 * put_comment_text. */
static void put_spec_comment(Arena *A, FILE *fp, const char *text) {
  if (!text)
    return;
  char *t = arena_strdup(A, text), *o = t;
  bool blank = false;
  for (const char *p = text; *p; p++) {
    if (*p == '#')
      while (p[1] && p[1] != '\n')
        p++;
    else if (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')
      blank = o > t;
    else {
      if (blank)
        *o++ = ' ';
      blank = false;
      *o++ = *p;
    }
  }
  *o = 0;
  put_comment_text(fp, t);
}

/* The whole spec, one source line per literal line. */
static void put_source(Arena *A, FILE *fp, const char *text, size_t len) {
  if (!text || len == 0) {
    fputs("\"\"", fp);
    return;
  }
  size_t i = 0;
  while (i < len) {
    size_t j = i;
    while (j < len && text[j] != '\n')
      j++;
    if (j < len)
      j++; /* include the newline */
    char *line = arena_strndup(A, text + i, j - i);
    fputs("\n    ", fp);
    put_str(fp, line);
    i = j;
  }
}

static uint64_t fnv1a64(const char *s, size_t n) {
  uint64_t h = 14695981039346656037ull;
  for (size_t i = 0; i < n; i++) {
    h ^= (unsigned char)s[i];
    h *= 1099511628211ull;
  }
  return h;
}

/* ---- functions */

static const char *state_name(const Model *m, int j) {
  return (m->states && m->states[j].name) ? m->states[j].name : "?";
}
static const char *unk_name(const Model *m, int u) {
  return (m->unknowns && m->unknowns[u].name) ? m->unknowns[u].name : "?";
}
static const char *par_name(const Model *m, int q) {
  return (m->params && m->params[q].name) ? m->params[q].name : "?";
}

static void put_temps(Em *E, const CseProg *p, const char *indent) {
  FILE *fp = E->fp;
  for (int i = 0; i < p->n_temp; i++) {
    fprintf(fp, "%sconst double t%d = ", indent, i);
    expr(fp, p, p->temps[i], true, E->used);
    fputs(";\n", fp);
  }
}

static bool is_pos_zero(const Expr *e) {
  return e->kind == E_NUM && e->num == 0.0 && !signbit(e->num);
}

/* Roots [from, from+count) of p into out[0..count-1].  sparse: clear
 * first and skip literal +0 entries.  above (may be NULL) prints a comment
 * line above a root (the equation as written) and returns true if it
 * did; note a comment after it otherwise. */
static void put_roots(Em *E, const CseProg *p, int from, int count,
                      const char *out, bool sparse, const char *indent,
                      void (*note)(Em *, int i),
                      bool (*above)(Em *, int i, const char *indent)) {
  FILE *fp = E->fp;
  if (count <= 0)
    return;
  if (sparse && count > 40) {
    /* a long block (dfdp, the conditions' Jacobians, big systems): one
     * loop, then the nonzeros */
    fprintf(fp, "%sfor (int i = 0; i < %d; i++) %s[i] = 0.0;\n", indent,
            count, out);
  } else if (sparse) {
    /* the structural zeros as stores of their own (a chain a[i] = a[j]
     * = ... = 0.0), not a loop over all entries before the nonzeros: at
     * -O1 the loop stayed a loop, three instructions an entry, and wrote
     * the nonzeros twice (docs/performance.md, "Kernels, round 3") */
    int col = 0;
    for (int i = 0; i < count; i++) {
      if (!is_pos_zero(p->roots[from + i]))
        continue;
      if (col == 0)
        col = fprintf(fp, "%s", indent);
      col += fprintf(fp, "%s[%d] = ", out, i);
      if (col > 64) {
        fputs("0.0;\n", fp);
        col = 0;
      }
    }
    if (col > 0)
      fputs("0.0;\n", fp);
  }
  for (int i = 0; i < count; i++) {
    const Expr *e = p->roots[from + i];
    if (sparse && is_pos_zero(e))
      continue;
    bool said = above && above(E, i, indent);
    fprintf(fp, "%s%s[%d] = ", indent, out, i);
    expr(fp, p, e, false, E->used);
    fputs(";", fp);
    if (note && !said) {
      fputs(" /* ", fp);
      note(E, i);
      fputs(" */", fp);
    }
    fputs("\n", fp);
  }
}

/* A comment line of its own: PREFIX TEXT   (line N) */
static void put_equation(Em *E, const char *indent, const char *prefix,
                         const char *text, int line) {
  fprintf(E->fp, "%s/* %s", indent, prefix);
  put_spec_comment(&E->cc->arena, E->fp, text);
  if (line > 0)
    fprintf(E->fp, "   (line %d)", line);
  fputs(" */\n", E->fp);
}

/* ODE row i of the current phase, as written */
static bool above_f(Em *E, int i, const char *indent) {
  int r = E->phase * E->m->n_state + i;
  const char *text = E->m->rhs_text ? E->m->rhs_text[r] : NULL;
  if (!text)
    return false;
  put_equation(E, indent, "", text, E->m->rhs_loc ? E->m->rhs_loc[r].line : 0);
  return true;
}
static void note_f(Em *E, int i) {
  fprintf(E->fp, "%s', line %d", state_name(E->m, i),
          E->m->rhs_loc ? E->m->rhs_loc[E->phase * E->m->n_state + i].line
                        : 0);
}
/* the guess of row i of the current phase, as written */
static bool above_guess(Em *E, int i, const char *indent) {
  int r = E->phase * E->m->n_state + i;
  const char *text = E->m->guess_text ? E->m->guess_text[r] : NULL;
  if (!text)
    return false;
  put_equation(E, indent, "guess ", text,
               E->m->guess_loc ? E->m->guess_loc[r].line : 0);
  return true;
}
static void note_dfdy(Em *E, int i) {
  int n = E->m->n_state;
  fprintf(E->fp, "d %s' / d %s", state_name(E->m, i / n),
          state_name(E->m, i % n));
}
static void note_dfdu(Em *E, int i) {
  int nu = E->m->n_unknown;
  fprintf(E->fp, "d %s' / d %s", state_name(E->m, i / nu),
          unk_name(E->m, i % nu));
}
static void note_dfdt(Em *E, int i) {
  fprintf(E->fp, "d %s' / d ", state_name(E->m, i));
  put_comment_text(E->fp, E->m->indep ? E->m->indep : "t");
}
/* ODE row i of the current phase's spec line, as note_f */
static void note_line(Em *E, int i) {
  fprintf(E->fp, ", line %d",
          E->m->rhs_loc ? E->m->rhs_loc[E->phase * E->m->n_state + i].line
                        : 0);
}
static void note_dfdp(Em *E, int i) {
  int n_param = E->m->n_param;
  fprintf(E->fp, "d %s' / d %s", state_name(E->m, i / n_param),
          par_name(E->m, i % n_param));
  note_line(E, i / n_param);
}
static void note_end(Em *E, int e) {
  int n = E->m->n_state;
  int k = e / (2 * n), side = (e / n) % 2, j = e % n;
  fprintf(E->fp, "%s at %s of ", state_name(E->m, j), side ? "end" : "start");
  put_comment_text(E->fp, E->m->phases[k].name);
}
static void note_g(Em *E, int i) {
  int line = E->m->conds[i].loc.line;
  if (line > 0)
    fprintf(E->fp, "line %d", line);
  else
    fputs("implied", E->fp);
}

/* implied continuity rows read "continuity of X at A|B" (sema.c) */
static bool continuity_row(Arena *A, const Cond *c, const char **state,
                           const char **where) {
  const char *t = c->text;
  if (!t || strncmp(t, "continuity of ", 14) != 0)
    return false;
  const char *at = strstr(t + 14, " at ");
  if (!at)
    return false;
  *state = arena_strndup(A, t + 14, (size_t)(at - (t + 14)));
  *where = at + 4;
  return true;
}

/* Condition i as written; a run of continuity rows of one interface gets
 * one comment, and each row names its state. */
static bool above_g(Em *E, int i, const char *indent) {
  const Cond *c = &E->m->conds[i];
  const char *st, *where, *st0, *where0;
  if (continuity_row(&E->cc->arena, c, &st, &where)) {
    if (i > 0 &&
        continuity_row(&E->cc->arena, &E->m->conds[i - 1], &st0, &where0) &&
        !strcmp(where, where0) && E->m->conds[i - 1].loc.line == c->loc.line)
      return false;
    put_equation(E, indent, "continuity at ", where, c->loc.line);
    return false;
  }
  if (!c->text)
    return false;
  put_equation(E, indent, "", c->text, c->loc.line);
  return true;
}
static void note_bc(Em *E, int i) {
  const char *st, *where;
  if (continuity_row(&E->cc->arena, &E->m->conds[i], &st, &where))
    put_comment_text(E->fp, st);
  else
    note_g(E, i);
}
static void note_dgde(Em *E, int i) {
  int ne = 2 * E->m->n_phase * E->m->n_state;
  fprintf(E->fp, "d g%d / d ", i / ne);
  note_end(E, i % ne);
}
static void note_dgdu(Em *E, int i) {
  int nu = E->m->n_unknown;
  fprintf(E->fp, "d g%d / d %s", i / nu, unk_name(E->m, i % nu));
}
static void note_dgdp(Em *E, int i) {
  int n_param = E->m->n_param;
  fprintf(E->fp, "d g%d / d %s, ", i / n_param, par_name(E->m, i % n_param));
  note_g(E, i / n_param);
}
/* bounds_pjac: phase k's start or length by parameter q, the phase's line */
static void note_bound_p(Em *E, const char *what, int i) {
  int n_param = E->m->n_param;
  const Phase *ph = &E->m->phases[i / n_param];
  fprintf(E->fp, "d %s of ", what);
  put_comment_text(E->fp, ph->name);
  fprintf(E->fp, " / d %s, line %d", par_name(E->m, i % n_param), ph->loc.line);
}
static void note_dstart_p(Em *E, int i) { note_bound_p(E, "start", i); }
static void note_dlen_p(Em *E, int i) { note_bound_p(E, "length", i); }

static void put_voids(FILE *fp, const char *const *args) {
  fputs(" ", fp);
  for (int i = 0; args[i]; i++)
    fprintf(fp, " (void)%s;", args[i]);
  fputs("\n", fp);
}

/* Function header, (void) casts, and the opening of the phase switch. */
static void fn_begin(FILE *fp, const char *name, const char *params,
                     const char *const *args) {
  fprintf(fp, "\nstatic %svoid %s(%s) {\n",
          strcmp(name, "rhs_fused") ? "" : "inline ", name, params);
  put_voids(fp, args);
}

/* The output groups of rhs_fused, each optional (NULL: not written). */
enum { G_F = 1, G_J = 2, G_P = 4 }; /* f; dfdy, dfdu, dfdt; dfdp */

typedef struct Seg {
  const char *out;
  int count;
  bool sparse;
  void (*note)(Em *, int);
  bool (*above)(Em *, int, const char *indent);
  int grp; /* put_fused_prog: the output group (G_F, G_J, G_P) */
} Seg;

/* Emit the body of one program: its temps then each output segment. */
static void put_prog(Em *E, const CseProg *p, const Seg *segs, int n_seg,
                     const char *indent) {
  put_temps(E, p, indent);
  int from = 0;
  for (int s = 0; s < n_seg; s++) {
    put_roots(E, p, from, segs[s].count, segs[s].out, segs[s].sparse, indent,
              segs[s].note, segs[s].above);
    from += segs[s].count;
  }
}

/* Marks in grp[] (by node id) the groups whose roots reach each node. */
static void mark_group(const Expr *e, int *grp, int n_slot, int bit) {
  if (!e || e->kind == E_NUM || e->kind == E_VAR || e->id >= n_slot ||
      (grp[e->id] & bit))
    return;
  grp[e->id] |= bit;
  mark_group(e->a, grp, n_slot, bit);
  mark_group(e->b, grp, n_slot, bit);
  mark_group(e->c, grp, n_slot, bit);
}

/* The block a temp that the groups g use is computed in: one group's own
 * (`if (f)`, `if (dfdy)`, `if (dfdp)`), the Jacobians' (`if (dfdy ||
 * dfdp)`, around theirs), or none (0: before every block).  The blocks
 * nest, so a temp's operands (used by at least its groups) are always in
 * scope; a temp f and one Jacobian share is computed for every call,
 * which is never work a call for f alone does not need. */
static int fused_block(int g) {
  return (g == G_F || g == G_J || g == G_P || g == (G_J | G_P)) ? g : 0;
}

typedef struct Fused {
  Em *E;
  const CseProg *p;
  const Seg *segs;
  int n_seg;
  const int *grp;  /* [n_slot] the groups reaching each node */
  const int *from; /* [n_seg] each segment's first root */
} Fused;

static void put_block_temps(const Fused *F, int block, const char *indent) {
  FILE *fp = F->E->fp;
  for (int i = 0; i < F->p->n_temp; i++)
    if (fused_block(F->grp[F->p->temps[i]->id]) == block) {
      fprintf(fp, "%sconst double t%d = ", indent, i);
      expr(fp, F->p, F->p->temps[i], true, F->E->used);
      fputs(";\n", fp);
    }
}

/* the number of roots of group g, and its guard (its first output) */
static int group_roots(const Fused *F, int g, const char **guard) {
  int count = 0;
  *guard = NULL;
  for (int s = 0; s < F->n_seg; s++)
    if (F->segs[s].grp == g && F->segs[s].count > 0) {
      if (!*guard)
        *guard = F->segs[s].out;
      count += F->segs[s].count;
    }
  return count;
}

/* `if (guard) { temps; rows }` of group g */
static void put_group(const Fused *F, int g, const char *indent) {
  FILE *fp = F->E->fp;
  const char *guard;
  if (group_roots(F, g, &guard) == 0)
    return;
  char *inner = arena_printf(&F->E->cc->arena, "%s  ", indent);
  fprintf(fp, "%sif (%s) {\n", indent, guard);
  put_block_temps(F, g, inner);
  for (int s = 0; s < F->n_seg; s++) {
    const Seg *sg = &F->segs[s];
    if (sg->grp == g)
      put_roots(F->E, F->p, F->from[s], sg->count, sg->out, sg->sparse,
                inner, sg->note, sg->above);
  }
  fprintf(fp, "%s}\n", indent);
}

/* The body of rhs_fused: the roots of every segment in one program, each
 * group written only when its output is not NULL, each temp computed in
 * the block of the groups that use it (fused_block).  Every temp and root
 * is the same expression (the same DAG node) as in the separate
 * programs, so the same bits. */
static void put_fused_prog(Em *E, const CseProg *p, const Seg *segs,
                           int n_seg, const char *indent) {
  FILE *fp = E->fp;
  int *grp = arena_alloc(&E->cc->arena, (size_t)(p->n_slot + 1) * sizeof *grp);
  int *from = arena_alloc(&E->cc->arena, (size_t)(n_seg + 1) * sizeof *from);
  int at = 0;
  for (int s = 0; s < n_seg; s++) {
    from[s] = at;
    for (int i = 0; i < segs[s].count; i++)
      mark_group(p->roots[at + i], grp, p->n_slot, segs[s].grp);
    at += segs[s].count;
  }
  Fused F = {E, p, segs, n_seg, grp, from};
  put_block_temps(&F, 0, indent);
  put_group(&F, G_F, indent);
  bool jp = false;
  for (int i = 0; i < p->n_temp && !jp; i++)
    jp = fused_block(grp[p->temps[i]->id]) == (G_J | G_P);
  if (!jp) {
    put_group(&F, G_J, indent);
    put_group(&F, G_P, indent);
    return;
  }
  const char *gj, *gp; /* both have roots: a temp both use exists */
  group_roots(&F, G_J, &gj);
  group_roots(&F, G_P, &gp);
  char *inner = arena_printf(&E->cc->arena, "%s  ", indent);
  fprintf(fp, "%sif (%s || %s) {\n", indent, gj, gp);
  put_block_temps(&F, G_J | G_P, inner);
  put_group(&F, G_J, inner);
  put_group(&F, G_P, inner);
  fprintf(fp, "%s}\n", indent);
}

/* A string stream: E->fp writes into it until text_end. */
typedef struct Text {
  FILE *saved;
  char *buf;
  size_t len;
} Text;

static void text_begin(Em *E, Text *t) {
  t->saved = E->fp;
  t->buf = NULL;
  t->len = 0;
  E->fp = open_memstream(&t->buf, &t->len);
  if (!E->fp) {
    fprintf(stderr, "memc: error: out of memory\n");
    exit(1);
  }
}

static char *text_end(Em *E, Text *t) {
  fclose(E->fp);
  E->fp = t->saved;
  char *s = arena_strndup(&E->cc->arena, t->buf ? t->buf : "", t->len);
  free(t->buf);
  return s;
}

/* ---- items: every top-level function and table, written as a whole
 * (an empty text: the problem has no such table). */
static void item_begin(Em *E, Text *t) { text_begin(E, t); }

static void item_end(Em *E, Text *t, const char *base) {
  (void)base;
  char *text = text_end(E, t);
  if (*text)
    fputs(text, E->fp);
}

/* A per-phase function: phases whose code is the same text share one
 * case (their notes included, so sharing never hides a difference). */
typedef void (*ProgFn)(Em *E, const CseProg *p, const Seg *segs, int n_seg,
                       const char *indent);

static void put_phased_by(Em *E, const CseModel *cm, CseFn f,
                          const char *params, const char *const *args,
                          const Seg *segs, int n_seg, ProgFn prog) {
  Text item;
  item_begin(E, &item);
  int m = cm->n_prog[f];
  char **body = arena_alloc(&E->cc->arena, (size_t)(m + 1) * sizeof *body);
  for (int k = 0; k < m; k++) {
    Text t;
    text_begin(E, &t);
    E->phase = k;
    prog(E, cm->prog[f][k], segs, n_seg, "    ");
    body[k] = text_end(E, &t);
  }
  FILE *fp = E->fp;
  if (f == CSE_RHS_FUSED) /* the wrappers' body: see put_wrapper */
    fputs("\n/* f and its Jacobians at one point, each group optional: the "
          "one body of\n * rhs, rhs_jac and rhs_pjac (below), inlined "
          "into each where the C compiler\n * can, so each keeps only its "
          "own outputs' work */\n#ifdef __GNUC__\n"
          "__attribute__((always_inline))\n#endif", fp);
  fn_begin(fp, cse_fn_name(f), params, args);
  fputs("  switch (phase) {\n", fp);
  bool *done = arena_alloc(&E->cc->arena, (size_t)(m + 1) * sizeof *done);
  for (int k = 0; k < m; k++) {
    if (done[k])
      continue;
    fputs("  ", fp);
    for (int q = k; q < m; q++)
      if (!done[q] && !strcmp(body[q], body[k]))
        fprintf(fp, "case %d: ", q);
    fputs("{ /* ", fp);
    for (int q = k; q < m; q++)
      if (!done[q] && !strcmp(body[q], body[k])) {
        fputs(q > k ? ", " : "", fp);
        put_comment_text(fp, E->m->phases[q].name);
        done[q] = true;
      }
    fputs(" */\n", fp);
    fputs(body[k], fp);
    fputs("    break;\n  }\n", fp);
  }
  fputs("  default: break;\n  }\n}\n", fp);
  item_end(E, &item, cse_fn_name(f));
}

static void put_phased(Em *E, const CseModel *cm, CseFn f, const char *params,
                       const char *const *args, const Seg *segs, int n_seg) {
  put_phased_by(E, cm, f, params, args, segs, n_seg, put_prog);
}

static void put_plain(Em *E, const CseModel *cm, CseFn f, const char *params,
                      const char *const *args, const Seg *segs, int n_seg) {
  Text item;
  item_begin(E, &item);
  fn_begin(E->fp, cse_fn_name(f), params, args);
  put_prog(E, cm->prog[f][0], segs, n_seg, "  ");
  fputs("}\n", E->fp);
  item_end(E, &item, cse_fn_name(f));
}

/* rhs, rhs_jac, rhs_pjac: rhs_fused with the other groups NULL */
static void put_wrapper(Em *E, CseFn f, const char *params,
                        const char *args) {
  fprintf(E->fp, "\nstatic void %s(%s) {\n"
          "  rhs_fused(phase, t, y, par, unk, %s);\n}\n",
          cse_fn_name(f), params, args);
}

static void put_functions(Em *E, const CseModel *cm) {
  const Model *m = E->m;
  int n = m->n_state, nu = m->n_unknown, n_phase = m->n_phase, nc = m->n_cond;
  int n_param = m->n_param;
  int ne = 2 * n_phase * n;
  {
    /* ABI 4: f and its Jacobians from one program, each group (f; dfdy,
     * dfdu, dfdt; dfdp) optional; rhs, rhs_jac and rhs_pjac call it */
    static const char *const a[] = {"phase", "t",    "y",    "par",
                                    "unk",   "f",    "dfdy", "dfdu",
                                    "dfdt",  "dfdp", NULL};
    Seg s[] = {{"f", n, false, note_f, above_f, G_F},
               {"dfdy", n * n, true, note_dfdy, NULL, G_J},
               {"dfdu", n * nu, true, note_dfdu, NULL, G_J},
               {"dfdt", n, true, note_dfdt, NULL, G_J},
               {"dfdp", n * n_param, true, note_dfdp, NULL, G_P}};
    put_phased_by(E, cm, CSE_RHS_FUSED,
                  "int phase, double t, const double *y,\n"
                  "                             const double *par, const double *unk,\n"
                  "                             double *f, double *dfdy, double *dfdu,\n"
                  "                             double *dfdt, double *dfdp",
                  a, s, 5, put_fused_prog);
  }
  put_wrapper(E, CSE_RHS,
              "int phase, double t, const double *y, const double *par,\n"
              "                const double *unk, double *f",
              "f, NULL, NULL, NULL, NULL");
  put_wrapper(E, CSE_RHS_JAC,
              "int phase, double t, const double *y,\n"
              "                    const double *par, const double *unk,\n"
              "                    double *dfdy, double *dfdu, double *dfdt",
              "NULL, dfdy, dfdu, dfdt, NULL");
  put_wrapper(E, CSE_RHS_PJAC,
              "int phase, double t, const double *y,\n"
              "                     const double *par, const double *unk,\n"
              "                     double *dfdp",
              "NULL, NULL, NULL, NULL, dfdp");
  {
    static const char *const a[] = {"ends", "par", "unk", "g", NULL};
    Seg s[] = {{"g", nc, false, note_bc, above_g, 0}};
    put_plain(E, cm, CSE_BC,
              "const double *ends, const double *par, const double *unk,\n"
              "               double *g",
              a, s, 1);
  }
  {
    static const char *const a[] = {"ends", "par", "unk", "dgde", "dgdu",
                                    NULL};
    Seg s[] = {{"dgde", nc * ne, true, note_dgde, NULL, 0},
               {"dgdu", nc * nu, true, note_dgdu, NULL, 0}};
    put_plain(E, cm, CSE_BC_JAC,
              "const double *ends, const double *par, const double *unk,\n"
              "                   double *dgde, double *dgdu",
              a, s, 2);
  }
  {
    static const char *const a[] = {"ends", "par", "unk", "dgdp", NULL};
    Seg s[] = {{"dgdp", nc * n_param, true, note_dgdp, NULL, 0}};
    put_plain(E, cm, CSE_BC_PJAC,
              "const double *ends, const double *par, const double *unk,\n"
              "                    double *dgdp",
              a, s, 1);
  }
  {
    static const char *const a[] = {"par", "unk", "start", "len", NULL};
    Seg s[] = {{"start", n_phase, false, NULL, NULL, 0}, {"len", n_phase, false, NULL, NULL, 0}};
    put_plain(E, cm, CSE_BOUNDS,
              "const double *par, const double *unk, double *start,\n"
              "                   double *len",
              a, s, 2);
  }
  {
    static const char *const a[] = {"par", "unk", "dstart", "dlen", NULL};
    Seg s[] = {{"dstart", n_phase * nu, true, NULL, NULL, 0},
               {"dlen", n_phase * nu, true, NULL, NULL, 0}};
    put_plain(E, cm, CSE_BOUNDS_JAC,
              "const double *par, const double *unk, double *dstart,\n"
              "                       double *dlen",
              a, s, 2);
  }
  {
    static const char *const a[] = {"par", "unk", "dstart", "dlen", NULL};
    Seg s[] = {{"dstart", n_phase * n_param, true, note_dstart_p, NULL, 0},
               {"dlen", n_phase * n_param, true, note_dlen_p, NULL, 0}};
    put_plain(E, cm, CSE_BOUNDS_PJAC,
              "const double *par, const double *unk, double *dstart,\n"
              "                        double *dlen",
              a, s, 2);
  }
  {
    static const char *const a[] = {"par", "unk", NULL};
    Seg s[] = {{"unk", nu, false, NULL, NULL, 0}};
    put_plain(E, cm, CSE_UNK_GUESS, "const double *par, double *unk", a, s,
              1);
  }
  {
    static const char *const a[] = {"phase", "t", "par", "unk", "y", NULL};
    Seg s[] = {{"y", n, false, NULL, above_guess, 0}};
    put_phased(E, cm, CSE_GUESS,
               "int phase, double t, const double *par,\n"
               "                  const double *unk, double *y",
               a, s, 1);
  }
  {
    static const char *const a[] = {"phase", "t", "y", "par", "unk", "q",
                                    NULL};
    Seg s[] = {{"q", m->n_oexpr, false, NULL, NULL, 0}};
    put_plain(E, cm, CSE_OEXPR,
              "int phase, double t, const double *y, const double *par,\n"
              "                  const double *unk, double *q",
              a, s, 1);
  }
  {
    static const char *const a[] = {"agg", "par", "unk", "out", NULL};
    Seg s[] = {{"out", m->n_output, false, NULL, NULL, 0}};
    put_plain(E, cm, CSE_OUTPUT,
              "const double *agg, const double *par, const double *unk,\n"
              "                   double *out",
              a, s, 1);
  }
}

/* ---- tables */

static void put_name(FILE *fp, const Sym *s) {
  fputs("{", fp);
  put_str0(fp, s->name);
  fputs(", ", fp);
  put_str0(fp, s->unit);
  fputs(", ", fp);
  put_str0(fp, s->doc);
  fprintf(fp, ", %d}", s->loc.line);
}

static void put_names(FILE *fp, const char *tab, const Sym *syms, int n) {
  if (n <= 0)
    return;
  fprintf(fp, "\nstatic const mrt_name %s[%d] = {\n", tab, n);
  for (int i = 0; i < n; i++) {
    fputs("    ", fp);
    put_name(fp, &syms[i]);
    fputs(",\n", fp);
  }
  fputs("};\n", fp);
}

/* One row per condition; narrow rows (the unknowns) several to a line. */
static void put_mask(Em *E, const char *tab, VarKind vk, int cols) {
  FILE *fp = E->fp;
  const Model *m = E->m;
  if (m->n_cond * cols <= 0)
    return;
  int per_line = cols <= 8 ? 32 / (2 * cols) : 1; /* rows to a line */
  fprintf(fp, "\nstatic const unsigned char %s[%d] = {", tab,
          m->n_cond * cols);
  for (int i = 0; i < m->n_cond; i++) {
    fputs(i % per_line ? "  " : "\n    ", fp);
    for (int e = 0; e < cols; e++)
      fprintf(fp, "%d,", dag_depends(E->cc, m->conds[i].g, vk, e) ? 1 : 0);
  }
  fputs("\n};\n", fp);
}

static void put_ints(FILE *fp, const char *tab, const int *v, int n) {
  if (n <= 0)
    return;
  fprintf(fp, "\nstatic const int %s[%d] = {", tab, n);
  for (int i = 0; i < n; i++)
    fprintf(fp, "%s%d,", i % 12 ? " " : "\n    ", v[i]);
  fputs("\n};\n", fp);
}

/* The tables, one writer each: tab_X(E, name) writes table X under name,
 * or nothing when the problem has none. */
static void tab_states(Em *E, const char *name) {
  put_names(E->fp, name, E->m->states, E->m->n_state);
}
static void tab_params(Em *E, const char *name) {
  put_names(E->fp, name, E->m->params, E->m->n_param);
}
static void tab_unknowns(Em *E, const char *name) {
  put_names(E->fp, name, E->m->unknowns, E->m->n_unknown);
}
static void tab_param_default(Em *E, const char *name) {
  FILE *fp = E->fp;
  const Model *m = E->m;
  if (m->n_param <= 0)
    return;
  fprintf(fp, "\nstatic const double %s[%d] = {", name, m->n_param);
  for (int i = 0; i < m->n_param; i++) {
    fputs(i % 4 ? " " : "\n    ", fp);
    put_num(fp, m->params[i].value);
    fputs(",", fp);
  }
  fputs("\n};\n", fp);
}
static void tab_outputs(Em *E, const char *name) {
  FILE *fp = E->fp;
  const Model *m = E->m;
  if (m->n_output <= 0)
    return;
  fprintf(fp, "\nstatic const mrt_output_info %s[%d] = {\n", name,
          m->n_output);
  for (int i = 0; i < m->n_output; i++) {
    fputs("    {", fp);
    put_name(fp, &m->outputs[i].sym);
    fprintf(fp, ", %d, %d},\n", m->outputs[i].d_num, m->outputs[i].d_den);
  }
  fputs("};\n", fp);
}
static void tab_phases(Em *E, const char *name) {
  FILE *fp = E->fp;
  const Model *m = E->m;
  fprintf(fp, "\nstatic const mrt_phase_info %s[%d] = {\n", name, m->n_phase);
  for (int k = 0; k < m->n_phase; k++) {
    fputs("    {", fp);
    put_str0(fp, m->phases[k].name);
    fprintf(fp, ", %d, %d, ", m->phases[k].loc.line, m->phases[k].nodes);
    put_num(fp, m->phases[k].cluster);
    fputs("},\n", fp);
  }
  fputs("};\n", fp);
}
static void tab_aggs(Em *E, const char *name) {
  static const char *const agg_name[AGG__COUNT] = {
      [AGG_START] = "MRT_AGG_START", [AGG_END] = "MRT_AGG_END",
      [AGG_INTEGRAL] = "MRT_AGG_INTEGRAL", [AGG_MIN] = "MRT_AGG_MIN",
      [AGG_MAX] = "MRT_AGG_MAX"};
  FILE *fp = E->fp;
  const Model *m = E->m;
  if (m->n_agg <= 0)
    return;
  fprintf(fp, "\nstatic const mrt_agg %s[%d] = {\n", name, m->n_agg);
  for (int i = 0; i < m->n_agg; i++) {
    AggKind k = m->aggs[i].kind;
    fprintf(fp, "    {%s, %d, %d},\n",
            k >= 0 && k < AGG__COUNT ? agg_name[k] : "-1", m->aggs[i].phase,
            m->aggs[i].expr);
  }
  fputs("};\n", fp);
}
static void tab_bc_mask_ends(Em *E, const char *name) {
  put_mask(E, name, V_END, 2 * E->m->n_phase * E->m->n_state);
}
static void tab_bc_mask_unk(Em *E, const char *name) {
  put_mask(E, name, V_UNKNOWN, E->m->n_unknown);
}
/* ABI 4: per phase, the parameters whose dfdp column is not identically
 * +0 (some root of rhs_pjac in that column is not the literal +0), so the
 * runtime can skip rhs_pjac where no needed column may be nonzero. */
static void tab_rhs_pmask(Em *E, const char *name) {
  FILE *fp = E->fp;
  const Model *m = E->m;
  int n = m->n_state, np = m->n_param;
  if (m->n_phase * np <= 0)
    return;
  fprintf(fp, "\nstatic const unsigned char %s[%d] = {", name,
          m->n_phase * np);
  for (int k = 0; k < m->n_phase; k++) {
    const CseProg *p = E->cm->prog[CSE_RHS_PJAC][k];
    fputs("\n    ", fp);
    for (int q = 0; q < np; q++) {
      bool nz = false;
      for (int i = 0; i < n && !nz; i++)
        nz = !is_pos_zero(p->roots[i * np + q]);
      fprintf(fp, "%d,", nz ? 1 : 0);
    }
    fputs(" /* ", fp);
    put_comment_text(fp, m->phases[k].name);
    fputs(" */", fp);
  }
  fputs("\n};\n", fp);
}
/* ABI 5: per phase, the entries of dfdy that are not the literal +0
 * (the structural zeros rhs_jac writes as stores), so the runtime's
 * products with dfdy go over the others only. */
static void tab_rhs_jmask(Em *E, const char *name) {
  FILE *fp = E->fp;
  const Model *m = E->m;
  int n = m->n_state;
  if (m->n_phase * n <= 0)
    return;
  fprintf(fp, "\nstatic const unsigned char %s[%d] = {", name,
          m->n_phase * n * n);
  for (int k = 0; k < m->n_phase; k++) {
    const CseProg *p = E->cm->prog[CSE_RHS_JAC][k];
    for (int i = 0; i < n; i++) {
      fputs("\n    ", fp);
      for (int j = 0; j < n; j++)
        fprintf(fp, "%d,", is_pos_zero(p->roots[i * n + j]) ? 0 : 1);
      fputs(" /* ", fp);
      if (i == 0) {
        put_comment_text(fp, m->phases[k].name);
        fputs(": ", fp);
      }
      fprintf(fp, "d %s' */", state_name(m, i));
    }
  }
  fputs("\n};\n", fp);
}
static void tab_rhs_line(Em *E, const char *name) {
  const Model *m = E->m;
  int count = m->n_phase * m->n_state;
  int *lines = arena_alloc(&E->cc->arena, (size_t)(count + 1) * sizeof *lines);
  for (int i = 0; i < count; i++)
    lines[i] = m->rhs_loc ? m->rhs_loc[i].line : 0;
  put_ints(E->fp, name, lines, count);
}
static void tab_bc_line(Em *E, const char *name) {
  const Model *m = E->m;
  int *lines =
      arena_alloc(&E->cc->arena, (size_t)(m->n_cond + 1) * sizeof *lines);
  for (int i = 0; i < m->n_cond; i++)
    lines[i] = m->conds[i].loc.line;
  put_ints(E->fp, name, lines, m->n_cond);
}
static void tab_bc_text(Em *E, const char *name) {
  FILE *fp = E->fp;
  const Model *m = E->m;
  if (m->n_cond <= 0)
    return;
  fprintf(fp, "\nstatic const char *const %s[%d] = {\n", name, m->n_cond);
  for (int i = 0; i < m->n_cond; i++) {
    fputs("    ", fp);
    put_str(fp, m->conds[i].text);
    fputs(",\n", fp);
  }
  fputs("};\n", fp);
}
/* the spec as given, once per file */
static void tab_spec_source(Em *E, const char *name) {
  fprintf(E->fp, "\n/* the spec, as given to memc */\n"
          "static const char %s[] =", name);
  put_source(&E->cc->arena, E->fp, E->m->src.text,
             E->m->src.text ? E->m->src.len : 0);
  fputs(";\n", E->fp);
}

/* One table as an item (see item_end). */
static void put_table(Em *E, const char *base,
                      void (*tab)(Em *, const char *name)) {
  Text t;
  item_begin(E, &t);
  tab(E, base);
  item_end(E, &t, base);
}

static void put_tables(Em *E) {
  put_table(E, "states", tab_states);
  put_table(E, "params", tab_params);
  put_table(E, "unknowns", tab_unknowns);
  put_table(E, "param_default", tab_param_default);
  put_table(E, "outputs", tab_outputs);
  put_table(E, "phases", tab_phases);
  put_table(E, "aggs", tab_aggs);
  put_table(E, "bc_mask_ends", tab_bc_mask_ends);
  put_table(E, "bc_mask_unk", tab_bc_mask_unk);
  put_table(E, "rhs_pmask", tab_rhs_pmask);
  put_table(E, "rhs_jmask", tab_rhs_jmask);
  put_table(E, "rhs_line", tab_rhs_line);
  put_table(E, "bc_line", tab_bc_line);
  put_table(E, "bc_text", tab_bc_text);
}

static const char *or_null(bool have, const char *tab) {
  return have ? tab : "NULL";
}

/* A continuation's initializer (after `= {`). */
static void put_cont_fields(FILE *fp, const Cont *c) {
  fprintf(fp, "\n    .param = %d,\n    .from = ", c->param);
  put_num(fp, c->from);
  fputs(",\n    .to = ", fp);
  put_num(fp, c->to);
  fputs(",\n    .step = ", fp);
  put_num(fp, c->step);
  fputs(",\n    .max_step = ", fp);
  put_num(fp, c->max_step);
  fprintf(fp, ",\n    .max_points = %d,\n};\n", c->max_points);
}

/* The default continuation, when the spec has one (before the problem). */
static void tab_cont(Em *E, const char *name) {
  FILE *fp = E->fp;
  const Model *m = E->m;
  const Cont *c = &m->cont;
  if (!c->on)
    return;
  fprintf(fp, "\n/* the default continuation: continue %s, line %d */\n",
          par_name(m, c->param), c->line);
  fprintf(fp, "static const mrt_continuation %s = {", name);
  put_cont_fields(fp, c);
}

/* The name of a stage parameter q (mrt_stage: a kept parameter, or
 * n_param + i: the fixed unknown i). */
static const char *stage_pname(const Model *m, const Stage *g, int q) {
  return q < m->n_param ? par_name(m, q)
                        : m->unknowns[g->fix_unknown[q - m->n_param]].name;
}

/* The stages as data (mrt_stage, AUTO's ICP): over the problem's own
 * kernels, with the parameter Jacobians' columns for the freed ones. */
static void tab_stages(Em *E, const char *name) {
  FILE *fp = E->fp;
  const Model *m = E->m;
  if (m->n_stage <= 0)
    return;
  for (int i = 0; i < m->n_stage; i++) {
    const Stage *g = &m->stages[i];
    fputs("\n/* stage ", fp);
    put_comment_text(fp, g->name);
    fprintf(fp, ", line %d: solve for", g->line);
    for (int k = 0; k < g->n_free; k++) {
      fprintf(fp, "%s ", k ? "," : "");
      put_comment_text(fp, par_name(m, g->free_param[k]));
    }
    fputs(" in place of", fp);
    for (int k = 0; k < g->n_free; k++) {
      fprintf(fp, "%s ", k ? "," : "");
      put_comment_text(fp, m->unknowns[g->fix_unknown[k]].name);
      fputs(" = ", fp);
      put_num(fp, g->fix_value[k]);
    }
    fputs(" */\n", fp);
    fprintf(fp, "static const int stage%d_free[%d] = {", i, g->n_free);
    for (int k = 0; k < g->n_free; k++)
      fprintf(fp, "%s%d", k ? ", " : "", g->free_param[k]);
    fprintf(fp, "};\nstatic const int stage%d_fix[%d] = {", i, g->n_free);
    for (int k = 0; k < g->n_free; k++)
      fprintf(fp, "%s%d", k ? ", " : "", g->fix_unknown[k]);
    fprintf(fp, "};\nstatic const double stage%d_value[%d] = {", i, g->n_free);
    for (int k = 0; k < g->n_free; k++) {
      fputs(k ? ", " : "", fp);
      put_num(fp, g->fix_value[k]);
    }
    fputs("};\n", fp);
    if (g->cont.on) {
      fputs("/* its continuation: continue ", fp);
      put_comment_text(fp, stage_pname(m, g, g->cont.param));
      fprintf(fp, ", line %d */\n", g->cont.line);
      fprintf(fp, "static const mrt_continuation stage%d_cont = {", i);
      put_cont_fields(fp, &g->cont);
    }
  }
  fprintf(fp, "\nstatic const mrt_stage %s[%d] = {\n", name, m->n_stage);
  for (int i = 0; i < m->n_stage; i++) {
    const Stage *g = &m->stages[i];
    fputs("    {.name = ", fp);
    put_str0(fp, g->name);
    fputs(",\n     .doc = ", fp);
    put_str0(fp, g->doc);
    fprintf(fp, ",\n     .line = %d,\n     .n_free = %d,\n"
            "     .free_param = stage%d_free,\n"
            "     .fix_unknown = stage%d_fix,\n"
            "     .fix_value = stage%d_value,\n", g->line, g->n_free, i, i, i);
    if (g->sweep_param >= 0 && g->sweep_steps > 0) {
      fprintf(fp, "     .sweep_param = %d, /* ", g->sweep_param);
      put_comment_text(fp, stage_pname(m, g, g->sweep_param));
      fputs(" */\n     .sweep_from = ", fp);
      put_num(fp, g->sweep_from);
      fputs(",\n     .sweep_to = ", fp);
      put_num(fp, g->sweep_to);
      fprintf(fp, ",\n     .sweep_steps = %d,\n", g->sweep_steps);
    }
    if (g->cont.on)
      fprintf(fp, "     .cont = &stage%d_cont,\n", i);
    fputs("    },\n", fp);
  }
  fputs("};\n", fp);
}

static void put_problem(Em *E) {
  FILE *fp = E->fp;
  const Model *m = E->m;
  int n = m->n_state, nu = m->n_unknown, n_phase = m->n_phase, nc = m->n_cond;
  uint64_t h = fnv1a64(m->src.text ? m->src.text : "", m->src.text ? m->src.len : 0);
  fputs("\nextern const mrt_problem memc_problem; /* the fixed symbol */\n"
        "const mrt_problem memc_problem = {\n", fp);
  fputs("    .abi_version = MRT_ABI_VERSION,\n    .name = ", fp);
  put_str0(fp, m->name);
  fputs(",\n    .spec_file = ", fp);
  put_str0(fp, m->src.path);
  fprintf(fp, ",\n    .spec_source = %s", "spec_source");
  fprintf(fp, ",\n    .spec_hash = \"%016llx\",\n    .indep = ",
          (unsigned long long)h);
  put_str0(fp, m->indep ? m->indep : "t");
  fprintf(fp,
          ",\n    .n_state = %d,\n    .n_param = %d,\n    .n_unknown = %d,\n"
          "    .n_phase = %d,\n    .n_bc = %d,\n    .n_output = %d,\n"
          "    .n_oexpr = %d,\n    .n_agg = %d,\n",
          n, m->n_param, nu, n_phase, nc, m->n_output, m->n_oexpr, m->n_agg);
  fprintf(fp, "    .states = %s,\n", or_null(n > 0, "states"));
  fprintf(fp, "    .params = %s,\n", or_null(m->n_param > 0, "params"));
  fprintf(fp, "    .unknowns = %s,\n", or_null(nu > 0, "unknowns"));
  fprintf(fp, "    .outputs = %s,\n", or_null(m->n_output > 0, "outputs"));
  fprintf(fp, "    .phases = %s,\n", "phases");
  fprintf(fp, "    .param_default = %s,\n",
          or_null(m->n_param > 0, "param_default"));
  static const char *const fns1[] = {
      "bounds",   "bounds_jac", "rhs",         "rhs_jac", "rhs_pjac",
      "bc_pjac",  "bounds_pjac", "bc",         "bc_jac",  NULL};
  for (int i = 0; fns1[i]; i++)
    fprintf(fp, "    .%s = %s,\n", fns1[i], fns1[i]);
  fprintf(fp, "    .bc_mask_ends = %s,\n",
          or_null(nc * n > 0, "bc_mask_ends"));
  fprintf(fp, "    .bc_mask_unk = %s,\n", or_null(nc * nu > 0, "bc_mask_unk"));
  static const char *const fns2[] = {"unknown_guess", "guess", "oexpr",
                                      NULL};
  for (int i = 0; fns2[i]; i++)
    fprintf(fp, "    .%s = %s,\n", fns2[i], fns2[i]);
  fprintf(fp, "    .aggs = %s,\n", or_null(m->n_agg > 0, "aggs"));
  fprintf(fp, "    .output = %s,\n", "output");
  fprintf(fp, "    .rhs_line = %s,\n", or_null(n_phase * n > 0, "rhs_line"));
  fprintf(fp, "    .bc_line = %s,\n", or_null(nc > 0, "bc_line"));
  fprintf(fp, "    .bc_text = %s,\n", or_null(nc > 0, "bc_text"));
  fputs("    .rtol = ", fp);
  put_num(fp, m->rtol);
  fputs(",\n    .atol = ", fp);
  put_num(fp, m->atol);
  fprintf(fp, ",\n    .max_nodes = %d,\n", m->max_nodes);
  if (m->scheme) /* `solver scheme`: mrt_scheme_kind */
    fprintf(fp, "    .scheme = %d,\n", m->scheme);
  if (m->sweep_param >= 0) { /* none: sweep_steps = 0 (memrt_abi.h) */
    fprintf(fp, "    .sweep_param = %d,\n    .sweep_from = ", m->sweep_param);
    put_num(fp, m->sweep_from);
    fputs(",\n    .sweep_to = ", fp);
    put_num(fp, m->sweep_to);
    fprintf(fp, ",\n    .sweep_steps = %d,\n", m->sweep_steps);
  }
  fprintf(fp, "    .cont = %s,\n",
          m->cont.on ? arena_printf(&E->cc->arena, "&%s", "cont") : "NULL");
  if (m->n_stage > 0)
    fprintf(fp, "    .n_stage = %d,\n    .stages = stages,\n", m->n_stage);
  fprintf(fp, "    .rhs_fused = rhs_fused,\n    .rhs_pmask = %s,\n",
          or_null(n_phase * m->n_param > 0, "rhs_pmask"));
  fprintf(fp, "    .rhs_jmask = %s,\n",
          or_null(n_phase * m->n_state > 0, "rhs_jmask"));
  fputs("};\n", fp);
}

static char *capture(Arena *A, void (*fn)(void *ctx, FILE *fp), void *ctx) {
  char *buf = NULL;
  size_t len = 0;
  FILE *fp = open_memstream(&buf, &len);
  if (!fp) {
    fprintf(stderr, "memc: error: out of memory\n");
    exit(1);
  }
  fn(ctx, fp);
  fclose(fp);
  char *s = arena_strndup(A, buf, len);
  free(buf);
  return s;
}

typedef struct Ctx {
  Memc *cc;
  const Model *m;
  const CseModel *cm;
  unsigned used; /* the helpers called (Em.used) */
} Ctx;

/* The problem's functions and tables, its stages (data), the problem. */
static void put_all(Ctx *c, FILE *fp) {
  Em E = {c->cc, fp, c->m, 0, &c->used, c->cm};
  put_table(&E, "spec_source", tab_spec_source);
  put_functions(&E, c->cm);
  put_tables(&E);
  put_table(&E, "cont", tab_cont);
  put_table(&E, "stages", tab_stages);
  put_problem(&E);
}

static void body(void *ctx, FILE *fp) {
  Ctx *c = ctx;
  put_all(c, fp);
  fputs("\n#ifndef MEMC_NO_MAIN\n"
        "#include \"memrt.h\" /* the runtime's API: mrt_main */\n\n"
        "int main(int argc, char **argv) {\n"
        "  return mrt_main(&memc_problem, argc, argv);\n"
        "}\n"
        "#endif\n",
        fp);
}

/* s as comment text (put_comment_text), in the arena */
static char *comment_safe(Arena *A, const char *s) {
  char *buf = NULL;
  size_t len = 0;
  FILE *fp = open_memstream(&buf, &len);
  if (!fp)
    return arena_strdup(A, "(the spec)");
  put_comment_text(fp, s);
  fclose(fp);
  char *r = arena_strdup(A, buf ? buf : "");
  free(buf);
  return r;
}

/* The model is what the ABI can describe (sema checks this already; the
 * emitter does not trust hand-built models). */
static bool check(const Model *m) {
  int need = m->n_phase * m->n_state + m->n_unknown;
  if (m->n_cond != need) {
    fprintf(stderr,
            "memc: error: %d boundary/interface conditions, but %d phases x "
            "%d states + %d unknowns need exactly %d\n",
            m->n_cond, m->n_phase, m->n_state, m->n_unknown, need);
    return false;
  }
  if (m->n_phase < 1) {
    fprintf(stderr, "memc: error: the model has no phase\n");
    return false;
  }
  if (m->cont.on && (m->cont.param < 0 || m->cont.param >= m->n_param ||
                     m->sweep_param >= 0)) {
    fprintf(stderr, "memc: error: the continuation's parameter %d is not "
            "one of the %d parameters, or the model also has a sweep\n",
            m->cont.param, m->n_param);
    return false;
  }
  for (int i = 0; i < m->n_stage; i++) {
    const Stage *g = &m->stages[i];
    int nq = m->n_param + g->n_free;
    if (g->n_free < 0 || g->n_free > m->n_param || g->n_free > m->n_unknown ||
        g->sweep_param >= nq || (g->cont.on && (g->cont.param < 0 ||
                                                 g->cont.param >= nq))) {
      fprintf(stderr, "memc: error: stage %d frees %d parameters, or its "
              "sweep or continuation names no parameter of the stage\n", i,
              g->n_free);
      return false;
    }
  }
  return true;
}

Emitted *emit_c(Memc *cc, const Model *m, const CseModel *cm) {
  if (!check(m))
    return NULL;
  Ctx c = {cc, m, cm, false};
  char *text = capture(&cc->arena, body, &c);
  char *head = arena_printf(
      &cc->arena,
      "/*\n * Generated by memc from %s -- do not edit.\n"
      " * Implements the mrt_problem ABI of memrt_abi.h; build with\n"
      " * -DMEMC_NO_MAIN to link it without main() (and the runtime's API).\n"
      " */\n"
      "#include <math.h>\n#include <stddef.h>\n\n#include \"memrt_abi.h\"\n",
      comment_safe(&cc->arena,
                   m->src.path ? m->src.path : "a hand-built model"));
  const char *sign =
      c.used & 1u << F_SIGN
          ? "\n/* derivative of fabs; +-0 and NaN pass through, as when folded */"
            "\nstatic double memc_sign(double x) {\n"
            "  return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : x);\n}\n"
          : "";
  /* MEMC_LOGISTIC (memc.h), as constant folding computes it */
  const char *logistic =
      c.used & 1u << F_LOGISTIC
          ? "\n/* step's logistic 1/(1 + exp(w)), cut to 0 and 1 beyond |w| > "
            EMIT_STR(MEMC_LOGISTIC_CUT) " (compiler/memc.h) */"
            "\nstatic inline double memc_logistic(double w) {\n"
            "  return " EMIT_STR(MEMC_LOGISTIC(w)) ";\n}\n"
          : "";
  Emitted *out = arena_alloc(&cc->arena, sizeof *out);
  out->c_source =
      arena_printf(&cc->arena, "%s%s%s%s", head, sign, logistic, text);
  return out;
}
