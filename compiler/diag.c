/*
 * diag.c -- diagnostics: `file:line:col: error: message`, the source line,
 * a caret under the column and an optional hint, gcc style.
 *
 * The state (source, counts, stream) is the compiler context's Diag,
 * set up by memc_init, so one process can check many inputs (the fuzz
 * test does); a NULL stream counts diagnostics without printing them.
 */
#include "ast.h"

#include <string.h>

void diag_set_output(Memc *cc, FILE *fp) { cc->diag.fp = fp; }

int diag_errors(const Memc *cc) { return cc->diag.n_errors; }
int diag_warnings(const Memc *cc) { return cc->diag.n_warnings; }

/* Print line `line` of the source and a caret under byte column `col`;
 * tabs are copied into the caret line so the caret lines up. */
static void show_line(const Source *cur_src, FILE *fp, int line, int col) {
  if (!cur_src || !cur_src->text || line <= 0)
    return;
  const char *p = cur_src->text, *end = p + cur_src->len;
  for (int l = 1; l < line && p < end; p++)
    if (*p == '\n')
      l++;
  if (p >= end && line > 1)
    return;
  const char *q = p;
  while (q < end && *q != '\n' && *q != '\r')
    q++;
  /* a very long line: show a window around the column */
  enum { HALF = 60 };
  bool cut_left = false, cut_right = false;
  if (col > HALF + 1 && q - p > 2 * HALF) {
    int skip = col - 1 - HALF;
    if (skip > q - p)
      skip = (int)(q - p);
    p += skip;
    col -= skip;
    cut_left = true;
  }
  if (q - p > 2 * HALF) {
    q = p + 2 * HALF;
    cut_right = true;
  }
  fprintf(fp, "%5d | %s", line, cut_left ? "..." : "");
  for (const char *r = p; r < q; r++)
    fputc(*r ? *r : ' ', fp);
  fprintf(fp, "%s\n      | %s", cut_right ? "..." : "", cut_left ? "   " : "");
  for (int c = 1; c < col && p + c - 1 < q; c++) {
    unsigned char ch = (unsigned char)p[c - 1];
    if ((ch & 0xC0) == 0x80)
      continue; /* UTF-8 continuation byte: same character */
    fputc(ch == '\t' ? '\t' : ' ', fp);
  }
  fputs("^\n", fp);
}

static void report(const Diag *dg, const char *kind, Loc loc,
                   const char *hint, const char *fmt, va_list ap) {
  FILE *fp = dg->fp;
  const Source *cur_src = dg->src;
  if (!fp)
    return;
  const char *path = cur_src && cur_src->path ? cur_src->path : "<input>";
  if (loc.line > 0)
    fprintf(fp, "%s:%d:%d: %s: ", path, loc.line, loc.col, kind);
  else
    fprintf(fp, "%s: %s: ", path, kind);
  vfprintf(fp, fmt, ap);
  fputc('\n', fp);
  show_line(cur_src, fp, loc.line, loc.col);
  if (hint)
    fprintf(fp, "  hint: %s\n", hint);
}

void diag_error(Memc *cc, Loc loc, const char *hint, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  report(&cc->diag, "error", loc, hint, fmt, ap);
  va_end(ap);
  cc->diag.n_errors++;
}

void diag_warn(Memc *cc, Loc loc, const char *hint, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  report(&cc->diag, "warning", loc, hint, fmt, ap);
  va_end(ap);
  cc->diag.n_warnings++;
}

/* Levenshtein distance, bounded to short names (longer ones are cut). */
static int edit_distance(const char *a, const char *b) {
  enum { MAXL = 64 };
  int la = (int)strlen(a), lb = (int)strlen(b);
  if (la > MAXL)
    la = MAXL;
  if (lb > MAXL)
    lb = MAXL;
  int row[MAXL + 1];
  for (int j = 0; j <= lb; j++)
    row[j] = j;
  for (int i = 1; i <= la; i++) {
    int diag = row[0];
    row[0] = i;
    for (int j = 1; j <= lb; j++) {
      int up = row[j];
      int cost = a[i - 1] == b[j - 1] ? 0 : 1;
      int best = diag + cost;
      if (up + 1 < best)
        best = up + 1;
      if (row[j - 1] + 1 < best)
        best = row[j - 1] + 1;
      row[j] = best;
      diag = up;
    }
  }
  return row[lb];
}

const char *diag_suggest(const char *name, const char *const *cands, int n) {
  const char *best = NULL;
  int best_d = 0;
  int len = (int)strlen(name);
  /* one typo per three letters, at least one, at most three */
  int limit = len / 3 < 1 ? 1 : (len / 3 > 3 ? 3 : len / 3);
  for (int i = 0; i < n; i++) {
    if (!cands[i] || !strcmp(cands[i], name))
      continue;
    int d = edit_distance(name, cands[i]);
    if (d <= limit && (!best || d < best_d)) {
      best = cands[i];
      best_d = d;
    }
  }
  return best;
}
