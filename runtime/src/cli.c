/*
 * cli.c -- mrt_main, the whole command line program of every generated
 * problem:
 *
 *   ./NAME [--set P=V]... [--sweep P=FROM:TO:N | --continue P=FROM:TO[:DS]
 *          [--switch] | --no-sweep] [--tol RTOL] [--atol ATOL]
 *          [--max-nodes N] [--scheme lobatto3|mirk6]
 *          [--linear-solver auto|klu|banded] [--csv FILE|-]
 *          [--h5 FILE] [--no-h5] [--quiet] [--help]
 *
 * Design: parsing is complete and strict before anything is solved, so a
 * typo costs nothing and never a half-finished run; every rejection says
 * which argument was wrong and what the valid choices are (with a "did you
 * mean" for near misses, since parameter names from a spec are easy to
 * misspell).  Output paths are checked (outfile.h) before anything is
 * solved, and the HDF5 file is written as the sweep goes, from the
 * progress callback, so an interrupted run keeps every converged step.
 * Exit status is the contract scripts rely on: 0 every step converged, 1
 * some step failed (what converged is still written), 2 usage error, 130 /
 * 143 interrupted by SIGINT / SIGTERM (converged steps written).  All
 * state lives in the cli struct on the stack except the one flag a signal
 * handler must reach (stop_flag below), so mrt_main may be called
 * repeatedly (the tests do).
 */
#define _POSIX_C_SOURCE 200809L
#include "memrt.h"
#include "outfile.h"

#include <errno.h>
#include <float.h>
#include <limits.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef struct cli {
  const mrt_problem *P;
  const char *prog;
  double *par;
  mrt_options opt;
  mrt_sweep sw;
  mrt_continuation cont;
  int is_cont, switch_branch;
  int sweep_given, cont_given, no_sweep, quiet, help, no_h5;
  const char *csv, *h5;
  char h5_default[512];
} cli;

/* The only file-scope mutable state, because a signal handler must reach
 * it: SIGINT/SIGTERM store the signal number, and the sweep stops after
 * the step it is computing (mrt_options.interrupt points here).  The
 * progress callback stores STOP_WRITE when the HDF5 file cannot be
 * written, which stops the sweep the same way.  It is reset at the start
 * of every run. */
static volatile sig_atomic_t stop_flag;
enum { STOP_WRITE = -1 };
_Static_assert(sizeof(sig_atomic_t) == sizeof(int),
               "mrt_options.interrupt is a const volatile int *");

static void on_signal(int sig) { stop_flag = sig; }

static const char *nz(const char *s) { return s ? s : ""; }

static const char *const options[] = {
    "--set",  "--sweep", "--continue", "--switch", "--no-sweep", "--tol",
    "--atol", "--max-nodes", "--scheme", "--linear-solver", "--csv", "--h5",
    "--no-h5", "--quiet", "--help", NULL};

static void usage_err(const cli *c, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
static void usage_err(const cli *c, const char *fmt, ...) {
  fprintf(stderr, "%s: error: ", c->prog);
  va_list ap;
  va_start(ap, fmt);
  vfprintf(stderr, fmt, ap);
  va_end(ap);
  fputc('\n', stderr);
}

/* ---------------------------------------------------- name suggestions */

/* Edit distance counting a swap of neighbours as one edit ("cpa" is one
 * typo away from "cap"); names are short, so longer words are never
 * "close" and three rows of 64 suffice. */
static int edit_distance(const char *a, const char *b) {
  size_t la = strlen(a), lb = strlen(b);
  if (la > 63 || lb > 63)
    return 99;
  int r0[64], r1[64], r2[64]; /* rows i-2, i-1, i */
  int *pp = r0, *p = r1, *cur = r2;
  for (size_t j = 0; j <= lb; j++)
    p[j] = (int)j;
  for (size_t i = 1; i <= la; i++) {
    cur[0] = (int)i;
    for (size_t j = 1; j <= lb; j++) {
      int best = p[j - 1] + (a[i - 1] != b[j - 1]);
      if (p[j] + 1 < best)
        best = p[j] + 1;
      if (cur[j - 1] + 1 < best)
        best = cur[j - 1] + 1;
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] &&
          pp[j - 2] + 1 < best)
        best = pp[j - 2] + 1;
      cur[j] = best;
    }
    int *t = pp;
    pp = p;
    p = cur;
    cur = t;
  }
  return p[lb];
}

/* The closest candidate within a third of the word's length (at least 1,
 * at most 3 edits), or NULL. */
static const char *closest(const char *w, const char *const *cand, int n) {
  int lim = (int)strlen(w) / 3;
  if (lim < 1)
    lim = 1;
  if (lim > 3)
    lim = 3;
  const char *best = NULL;
  int bd = lim + 1;
  for (int i = 0; i < n; i++) {
    int d = edit_distance(w, cand[i]);
    if (d < bd) {
      bd = d;
      best = cand[i];
    }
  }
  return best;
}

static int find_param(const mrt_problem *P, const char *name, size_t len) {
  for (int i = 0; i < P->n_param; i++) {
    const char *s = nz(P->params[i].name);
    if (strlen(s) == len && strncmp(s, name, len) == 0)
      return i;
  }
  return -1;
}

/* "unknown parameter 'x'; did you mean 'y'? parameters are: a, b, c" */
static void unknown_param(const cli *c, const char *arg, const char *name,
                          size_t len) {
  const mrt_problem *P = c->P;
  char w[128];
  snprintf(w, sizeof w, "%.*s", (int)(len < 127 ? len : 127), name);
  /* an unknown or a state of the problem is not a typo: say what it is */
  const char *kind = NULL;
  for (int i = 0; !kind && i < P->n_unknown; i++)
    if (strcmp(nz(P->unknowns[i].name), w) == 0)
      kind = "an unknown (solved for with the shape)";
  for (int i = 0; !kind && i < P->n_state; i++)
    if (strcmp(nz(P->states[i].name), w) == 0)
      kind = "a state (a function of the independent variable)";
  if (kind) {
    fprintf(stderr, "%s: error: %s: '%s' is %s, not a parameter; only "
                    "parameters can be set or swept", c->prog, arg, w, kind);
  } else {
  fprintf(stderr, "%s: error: %s: unknown parameter '%s'", c->prog, arg, w);
  const char **cand = malloc(sizeof *cand * (size_t)(P->n_param + 1));
  if (cand) {
    for (int i = 0; i < P->n_param; i++)
      cand[i] = nz(P->params[i].name);
    const char *m = closest(w, cand, P->n_param);
    if (m)
      fprintf(stderr, "; did you mean '%s'?", m);
    free(cand);
  }
  }
  if (P->n_param == 0) {
    fprintf(stderr, "; this problem has no parameters\n");
    return;
  }
  fprintf(stderr, "\n  parameters are:");
  for (int i = 0; i < P->n_param; i++)
    fprintf(stderr, "%s %s", i ? "," : "", nz(P->params[i].name));
  fputc('\n', stderr);
}

/* ------------------------------------------------------------- numbers */

/* A whole-string finite double; what names the piece for the message. */
static int parse_num(const cli *c, const char *opt, const char *what,
                     const char *s, size_t len, double *out) {
  char buf[128];
  if (len == 0 || len >= sizeof buf) {
    usage_err(c, "%s: %s '%.*s' is not a number (expected e.g. 0.5, -2, "
                 "1e-3)", opt, what, (int)(len < 64 ? len : 64), s);
    return -1;
  }
  memcpy(buf, s, len);
  buf[len] = 0;
  char *end;
  errno = 0;
  double v = strtod(buf, &end);
  if (end != buf && !*end && errno == ERANGE && fabs(v) < 1) {
    usage_err(c, "%s: %s '%s' is too small: it underflows (the smallest "
                 "normal magnitude is %g; use 0 for zero)",
              opt, what, buf, DBL_MIN);
    return -1;
  }
  if (end == buf || *end || !isfinite(v) || errno == ERANGE) {
    usage_err(c, "%s: %s '%s' is not a finite number (expected e.g. 0.5, "
                 "-2, 1e-3)", opt, what, buf);
    return -1;
  }
  *out = v;
  return 0;
}

static int parse_int(const cli *c, const char *opt, const char *what,
                     const char *s, size_t len, int lo, int *out) {
  char buf[64];
  if (len == 0 || len >= sizeof buf) {
    usage_err(c, "%s: %s '%.*s' is not an integer >= %d", opt, what,
              (int)(len < 64 ? len : 64), s, lo);
    return -1;
  }
  memcpy(buf, s, len);
  buf[len] = 0;
  char *end;
  errno = 0;
  long v = strtol(buf, &end, 10);
  if (end == buf || *end || errno == ERANGE || v < lo || v > INT_MAX) {
    usage_err(c, "%s: %s '%s' is not an integer >= %d", opt, what, buf, lo);
    return -1;
  }
  *out = (int)v;
  return 0;
}

/* ------------------------------------------------------------- options */

/* --set P=V */
static int opt_set(cli *c, const char *a) {
  const char *eq = strchr(a, '=');
  if (!eq || eq == a) {
    usage_err(c, "--set '%s': expected NAME=VALUE, e.g. --set %s=1.5", a,
              c->P->n_param ? nz(c->P->params[0].name) : "p");
    return -1;
  }
  int i = find_param(c->P, a, (size_t)(eq - a));
  if (i < 0) {
    unknown_param(c, "--set", a, (size_t)(eq - a));
    return -1;
  }
  char what[160];
  snprintf(what, sizeof what, "value for %s", nz(c->P->params[i].name));
  return parse_num(c, "--set", what, eq + 1, strlen(eq + 1), &c->par[i]);
}

/* --sweep P=FROM:TO:N; the first ':' after the '=' splits FROM from TO,
 * which is safe because numbers never contain ':'. */
static int opt_sweep(cli *c, const char *a) {
  if (c->sweep_given) {
    usage_err(c, "--sweep given twice ('%s'); a run sweeps one parameter "
                 "once", a);
    return -1;
  }
  const char *eq = strchr(a, '=');
  const char *c1 = eq ? strchr(eq + 1, ':') : NULL;
  const char *c2 = c1 ? strchr(c1 + 1, ':') : NULL;
  if (!eq || eq == a || !c1 || !c2 || strchr(c2 + 1, ':')) {
    usage_err(c, "--sweep '%s': expected NAME=FROM:TO:N, e.g. --sweep "
                 "%s=0:1:10 (N >= 1 intervals, FROM != TO)",
              a, c->P->n_param ? nz(c->P->params[0].name) : "p");
    return -1;
  }
  int i = find_param(c->P, a, (size_t)(eq - a));
  if (i < 0) {
    unknown_param(c, "--sweep", a, (size_t)(eq - a));
    return -1;
  }
  mrt_sweep s = {i, 0, 0, 0};
  if (parse_num(c, "--sweep", "FROM", eq + 1, (size_t)(c1 - eq - 1),
                &s.from) < 0 ||
      parse_num(c, "--sweep", "TO", c1 + 1, (size_t)(c2 - c1 - 1), &s.to) <
          0)
    return -1;
  char buf[64];
  snprintf(buf, sizeof buf, "%.63s", c2 + 1);
  char *end;
  errno = 0;
  long n = strtol(buf, &end, 10);
  if (end == buf || *end || errno == ERANGE || n < 1 || n > 1000000) {
    usage_err(c, "--sweep: N '%s' must be a whole number of intervals, "
                 ">= 1 and <= 1000000", c2 + 1);
    return -1;
  }
  s.steps = (int)n;
  if (s.from == s.to) {
    usage_err(c, "--sweep: FROM and TO are both %g; a sweep needs FROM != "
                 "TO (use --set %s=%g for a single solve)",
              s.from, nz(c->P->params[i].name), s.from);
    return -1;
  }
  c->sw = s;
  c->sweep_given = 1;
  return 0;
}

/* --continue P=FROM:TO[:DS] */
static int opt_continue(cli *c, const char *a) {
  if (c->cont_given) {
    usage_err(c, "--continue given twice ('%s'); a run continues one "
                 "parameter once", a);
    return -1;
  }
  const char *eq = strchr(a, '=');
  const char *c1 = eq ? strchr(eq + 1, ':') : NULL;
  const char *c2 = c1 ? strchr(c1 + 1, ':') : NULL;
  if (!eq || eq == a || !c1 || (c2 && strchr(c2 + 1, ':'))) {
    usage_err(c, "--continue '%s': expected NAME=FROM:TO or NAME=FROM:TO:DS,"
                 " e.g. --continue %s=0:1 (FROM != TO; DS > 0, the initial "
                 "arclength step)",
              a, c->P->n_param ? nz(c->P->params[0].name) : "p");
    return -1;
  }
  int i = find_param(c->P, a, (size_t)(eq - a));
  if (i < 0) {
    unknown_param(c, "--continue", a, (size_t)(eq - a));
    return -1;
  }
  mrt_continuation k;
  memset(&k, 0, sizeof k);
  k.param = i;
  const char *to_end = c2 ? c2 : c1 + 1 + strlen(c1 + 1);
  if (parse_num(c, "--continue", "FROM", eq + 1, (size_t)(c1 - eq - 1),
                &k.from) < 0 ||
      parse_num(c, "--continue", "TO", c1 + 1, (size_t)(to_end - c1 - 1),
                &k.to) < 0 ||
      (c2 && parse_num(c, "--continue", "DS", c2 + 1, strlen(c2 + 1),
                       &k.step) < 0))
    return -1;
  if (c2 && !(k.step > 0)) {
    usage_err(c, "--continue: DS %g must be > 0 (the initial arclength "
                 "step, in %s's units)", k.step, nz(c->P->params[i].name));
    return -1;
  }
  if (k.from == k.to) {
    usage_err(c, "--continue: FROM and TO are both %g; a continuation "
                 "needs FROM != TO (use --set %s=%g for a single solve)",
              k.from, nz(c->P->params[i].name), k.from);
    return -1;
  }
  c->cont = k;
  c->cont_given = 1;
  return 0;
}

/* "--opt VALUE" or "--opt=VALUE"; returns the value or NULL (message). */
static const char *take(cli *c, int argc, char **argv, int *k,
                        const char *opt, const char *inl, const char *form) {
  if (inl)
    return inl;
  /* "--csv --quiet" is a forgotten argument, not a file named --quiet. */
  if (*k + 1 >= argc || !argv[*k + 1] ||
      (strncmp(argv[*k + 1], "--", 2) == 0 && argv[*k + 1][2])) {
    usage_err(c, "%s needs an argument: %s %s", opt, opt, form);
    return NULL;
  }
  return argv[++*k];
}

static int parse_args(cli *c, int argc, char **argv) {
  for (int k = 1; k < argc; k++) {
    const char *a = argv[k];
    if (!a)
      continue;
    char name[64];
    const char *inl = NULL;
    if (strncmp(a, "--", 2) == 0 && strchr(a, '=')) {
      size_t l = (size_t)(strchr(a, '=') - a);
      snprintf(name, sizeof name, "%.*s", (int)(l < 63 ? l : 63), a);
      inl = strchr(a, '=') + 1;
    } else {
      snprintf(name, sizeof name, "%.63s", a);
    }
    const char *v;
    if (inl && (!strcmp(name, "--help") || !strcmp(name, "--quiet") ||
                !strcmp(name, "--no-sweep") || !strcmp(name, "--no-h5") ||
                !strcmp(name, "--switch"))) {
      usage_err(c, "%s takes no value (got '%s')", name, a);
      return -1;
    }
    if (!strcmp(name, "--help") || !strcmp(name, "-h")) {
      c->help = 1;
      continue;
    }
    if (!strcmp(name, "--quiet") || !strcmp(name, "-q")) {
      c->quiet = 1;
      continue;
    }
    if (!strcmp(name, "--no-sweep")) {
      c->no_sweep = 1;
      continue;
    }
    if (!strcmp(name, "--no-h5")) {
      c->no_h5 = 1;
      continue;
    }
    if (!strcmp(name, "--switch")) {
      c->switch_branch = 1;
      continue;
    }
    if (!strcmp(name, "--set")) {
      if (!(v = take(c, argc, argv, &k, name, inl, "NAME=VALUE")) ||
          opt_set(c, v) < 0)
        return -1;
    } else if (!strcmp(name, "--sweep")) {
      if (!(v = take(c, argc, argv, &k, name, inl, "NAME=FROM:TO:N")) ||
          opt_sweep(c, v) < 0)
        return -1;
    } else if (!strcmp(name, "--continue")) {
      if (!(v = take(c, argc, argv, &k, name, inl, "NAME=FROM:TO[:DS]")) ||
          opt_continue(c, v) < 0)
        return -1;
    } else if (!strcmp(name, "--tol")) {
      if (!(v = take(c, argc, argv, &k, name, inl, "RTOL")) ||
          parse_num(c, "--tol", "RTOL", v, strlen(v), &c->opt.rtol) < 0)
        return -1;
      if (!(c->opt.rtol > 0 && c->opt.rtol < 1)) {
        usage_err(c, "--tol: RTOL %g must be > 0 and < 1 (e.g. 1e-6)",
                  c->opt.rtol);
        return -1;
      }
    } else if (!strcmp(name, "--atol")) {
      if (!(v = take(c, argc, argv, &k, name, inl, "ATOL")) ||
          parse_num(c, "--atol", "ATOL", v, strlen(v), &c->opt.atol) < 0)
        return -1;
      if (!(c->opt.atol > 0)) {
        usage_err(c, "--atol: ATOL %g must be > 0 (e.g. 1e-9)", c->opt.atol);
        return -1;
      }
    } else if (!strcmp(name, "--max-nodes")) {
      if (!(v = take(c, argc, argv, &k, name, inl, "N")) ||
          parse_int(c, "--max-nodes", "N", v, strlen(v), 2,
                    &c->opt.max_nodes) < 0)
        return -1;
    } else if (!strcmp(name, "--scheme")) {
      if (!(v = take(c, argc, argv, &k, name, inl, "lobatto3|mirk6")))
        return -1;
      if (!strcmp(v, "lobatto3"))
        c->opt.scheme = MRT_SCHEME_LOBATTO3;
      else if (!strcmp(v, "mirk6"))
        c->opt.scheme = MRT_SCHEME_MIRK6;
      else {
        usage_err(c, "--scheme '%s': the schemes are lobatto3 (order 4, "
                  "bvp4c's) and mirk6 (order 6)", v);
        return -1;
      }
    } else if (!strcmp(name, "--linear-solver")) {
      if (!(v = take(c, argc, argv, &k, name, inl, "auto|klu|banded")))
        return -1;
      if (!strcmp(v, "auto"))
        c->opt.linear_solver = MRT_LINSOL_AUTO;
      else if (!strcmp(v, "klu"))
        c->opt.linear_solver = MRT_LINSOL_KLU;
      else if (!strcmp(v, "banded"))
        c->opt.linear_solver = MRT_LINSOL_BANDED;
      else {
        usage_err(c, "--linear-solver: '%s' is not a linear solver; the "
                     "valid choices are auto, klu and banded", v);
        return -1;
      }
    } else if (!strcmp(name, "--csv")) {
      if (!(v = take(c, argc, argv, &k, name, inl, "FILE|-")))
        return -1;
      if (!*v) {
        usage_err(c, "--csv: empty file name (use - for standard output)");
        return -1;
      }
      c->csv = v;
    } else if (!strcmp(name, "--h5")) {
      if (!(v = take(c, argc, argv, &k, name, inl, "FILE")))
        return -1;
      if (!*v) {
        usage_err(c, "--h5: empty file name (use --no-h5 to write none)");
        return -1;
      }
      c->h5 = v;
    } else {
      if (a[0] == '-' && a[1])
        usage_err(c, "unknown option '%s'", a);
      else
        usage_err(c, "unexpected argument '%s' (parameters are set with "
                     "--set NAME=VALUE)", a);
      int nopt = 0;
      while (options[nopt])
        nopt++;
      const char *m = a[0] == '-' ? closest(name, options, nopt) : NULL;
      if (m)
        fprintf(stderr, "  did you mean '%s'?\n", m);
      fprintf(stderr, "  options are:");
      for (int i = 0; options[i]; i++)
        fprintf(stderr, " %s", options[i]);
      fprintf(stderr, "\n  try '%s --help'\n", c->prog);
      return -1;
    }
  }
  if (c->sweep_given && c->no_sweep) {
    usage_err(c, "--sweep and --no-sweep contradict each other; give one");
    return -1;
  }
  if (c->cont_given && (c->sweep_given || c->no_sweep)) {
    usage_err(c, "--continue and %s contradict each other; give one",
              c->sweep_given ? "--sweep" : "--no-sweep");
    return -1;
  }
  if (c->switch_branch && !c->cont_given && (!c->P->cont || c->no_sweep ||
                                             c->sweep_given)) {
    usage_err(c, "--switch switches branches in a continuation; give "
                 "--continue NAME=FROM:TO%s",
              c->P->cont ? " (or drop --sweep/--no-sweep to run the spec's "
                           "default continuation)"
                         : "");
    return -1;
  }
  if (c->no_h5 && c->h5) {
    usage_err(c, "--h5 and --no-h5 contradict each other; give one");
    return -1;
  }
  /* Both are renamed into place, so the second would silently replace the
   * first: compare the files, not the strings (./x and x, $PWD/x). */
  if (c->csv && strcmp(c->csv, "-") != 0 && !c->no_h5 &&
      mrti_out_same(c->csv, c->h5 ? c->h5 : c->h5_default)) {
    usage_err(c, "--csv '%s' and the HDF5 output '%s' are the same file; "
                 "give --h5 FILE or another --csv FILE",
              c->csv, c->h5 ? c->h5 : c->h5_default);
    return -1;
  }
  return 0;
}

/* ----------------------------------------------------------------- help */

static void print_names(const char *title, const mrt_name *v, size_t stride,
                        int n, const double *dflt) {
  if (n <= 0)
    return;
  printf("\n%s:\n", title);
  for (int i = 0; i < n; i++) {
    const mrt_name *e = (const mrt_name *)((const char *)v + stride * i);
    printf("  %-16s", nz(e->name));
    if (dflt)
      printf(" default %-12.6g", dflt[i]);
    printf(" [%s]", *nz(e->unit) ? e->unit : "-");
    if (*nz(e->doc))
      printf("  %s", e->doc);
    putchar('\n');
  }
}

static void print_help(const cli *c) {
  const mrt_problem *P = c->P;
  printf("usage: %s [--set NAME=VALUE]... [--sweep NAME=FROM:TO:N |\n"
         "       --continue NAME=FROM:TO[:DS] [--switch] | --no-sweep]\n"
         "       [--tol RTOL] [--atol ATOL] [--max-nodes N]\n"
         "       [--scheme lobatto3|mirk6] [--linear-solver auto|klu|banded]\n"
         "       [--csv FILE|-]\n"
         "       [--h5 FILE | --no-h5] [--quiet] [--help]\n\n",
         c->prog);
  printf("Solves the boundary value problem '%s'", nz(P->name));
  if (*nz(P->spec_file))
    printf(" (from %s)", P->spec_file);
  printf(" in %s.\n", *nz(P->indep) ? P->indep : "t");
  print_names("Parameters (set with --set NAME=VALUE, swept with --sweep)",
              P->params, sizeof *P->params, P->n_param, P->param_default);
  print_names("Unknowns (solved for)", P->unknowns, sizeof *P->unknowns,
              P->n_unknown, NULL);
  print_names("States", P->states, sizeof *P->states, P->n_state, NULL);
  if (P->n_output > 0)
    print_names("Outputs", &P->outputs[0].n, sizeof *P->outputs, P->n_output,
                NULL);
  printf("\nDefault run: ");
  for (int i = 0; i < P->n_stage; i++)
    printf("after preparation stage '%s' (%s), ", nz(P->stages[i].name),
           nz(P->name));
  if (P->cont && P->cont->param >= 0 && P->cont->param < P->n_param)
    printf("continue %s from %s%.6g to %g (pseudo-arclength, through "
           "folds)\n",
           nz(P->params[P->cont->param].name),
           isnan(P->cont->from) ? "its value " : "",
           isnan(P->cont->from) ? c->par[P->cont->param] : P->cont->from,
           P->cont->to);
  else if (P->sweep_param >= 0 && P->sweep_param < P->n_param && isnan(P->sweep_from))
    printf("sweep %s from the value the stage found to %g in %d steps\n",
           nz(P->params[P->sweep_param].name), P->sweep_to, P->sweep_steps);
  else if (P->sweep_param >= 0 && P->sweep_param < P->n_param)
    printf("sweep %s from %g to %g in %d steps\n",
           nz(P->params[P->sweep_param].name), P->sweep_from, P->sweep_to,
           P->sweep_steps);
  else
    printf("a single solve at the parameter values above\n");
  printf(
      "\nOptions:\n"
      "  --set NAME=VALUE        set a parameter (repeatable)\n"
      "  --sweep NAME=FROM:TO:N  sweep NAME over N intervals from FROM to "
      "TO\n"
      "                          (N+1 solves, each continued from the "
      "last)\n"
      "  --continue NAME=FROM:TO[:DS]\n"
      "                          follow the branch in NAME from FROM until "
      "it\n"
      "                          leaves [FROM, TO], through folds "
      "(initial step DS)\n"
      "  --switch                in a continuation, follow the other "
      "branch at\n"
      "                          the first branch point\n"
      "  --no-sweep              one solve at the parameter values, "
      "ignoring\n"
      "                          the spec's default sweep\n"
      "  --tol RTOL              relative tolerance (default %g)\n"
      "  --atol ATOL             absolute tolerance (default %g)\n"
      "  --max-nodes N           mesh node limit over all phases (default "
      "%d)\n"
      "  --scheme lobatto3|mirk6 collocation scheme (default %s): "
      "lobatto3\n"
      "                          (order 4, bvp4c's) or mirk6 (order 6)\n"
      "  --linear-solver auto|klu|banded\n"
      "                          Newton's linear solver: the band solver "
      "where\n"
      "                          the Jacobian fits it, else KLU (auto, the\n"
      "                          default), KLU only, or the band solver "
      "only\n"
      "  --csv FILE|-            write the summary as CSV (- = stdout, "
      "which\n"
      "                          also suppresses the printed table)\n"
      "  --h5 FILE               HDF5 output file (default %s)\n"
      "  --no-h5                 write no HDF5 file\n"
      "  --quiet, -q             no table and no progress bar\n"
      "  --help, -h              this text\n"
      "\nExit status: 0 every step converged; 1 a step failed or a file "
      "could not\nbe written (converged steps are still written); 2 usage "
      "error (nothing\nsolved); 130/143 interrupted by SIGINT/SIGTERM "
      "(converged steps written).\n",
      c->opt.rtol, c->opt.atol, c->opt.max_nodes,
      c->opt.scheme == MRT_SCHEME_MIRK6 ? "mirk6" : "lobatto3", c->h5_default);
}

/* ------------------------------------------------------------- progress */

/* What the progress callback needs: the run being filled (mrt_run_sweep
 * calls it right after each kept step, with done == run->n_steps), the
 * open HDF5 stream, and whether to draw the bar. */
typedef struct progress_ctx {
  const cli *c;
  mrt_run *run;
  mrti_h5 *h5;
  int bar, h5_failed;
  mrt_report wr;
} progress_ctx;

/* A sweep's bar counts its planned steps; a continuation's shows where
 * the parameter is between FROM and TO (it may go back at a fold) and the
 * point count (run: the run being filled, for the resolved FROM). */
static void progress_bar(const cli *c, const mrt_run *run, int done,
                         int planned, double value) {
  int width = 30;
  int fill = planned > 0 ? (int)((long)done * width / planned) : width;
  if (c->is_cont && run) {
    double span = run->cont.to - run->cont.from;
    double f = span != 0.0 ? (value - run->cont.from) / span : 1.0;
    fill = isfinite(f) ? (int)(f * width + 0.5) : 0;
  }
  if (fill > width)
    fill = width;
  if (fill < 0)
    fill = 0;
  char bar[64];
  memset(bar, '#', (size_t)fill);
  memset(bar + fill, ' ', (size_t)(width - fill));
  bar[width] = 0;
  int sp = c->is_cont ? c->cont.param : c->sw.param;
  const char *pn = sp >= 0 ? nz(c->P->params[sp].name) : "";
  if (c->is_cont)
    fprintf(stderr, "\r[%s] point %d %s%s%.6g ", bar, done, pn,
            *pn ? " = " : "", value);
  else
    fprintf(stderr, "\r[%s] %d/%d %s%s%.6g ", bar, done, planned, pn,
            *pn ? " = " : "", value);
  fflush(stderr);
}

/* A preparation stage's bar: its name and its own parameter. */
static void on_stage_progress(void *data, int stage, int done, int planned,
                              double value) {
  const cli *c = data;
  const mrt_problem *P = c->P;
  const mrt_stage *S =
      stage >= 0 && stage < P->n_stage ? &P->stages[stage] : NULL;
  const char *name = S && S->name && *S->name ? S->name : "prep";
  int sp = S ? (S->cont ? S->cont->param
                        : S->sweep_steps > 0 ? S->sweep_param : -1)
             : -1;
  /* a stage's parameter: the problem's, or n_param + i: a fixed unknown */
  const char *pn = !S || sp < 0 ? ""
                   : sp < P->n_param ? nz(P->params[sp].name)
                   : sp < P->n_param + S->n_free
                       ? nz(P->unknowns[S->fix_unknown[sp - P->n_param]].name)
                       : "";
  fprintf(stderr, "\rstage '%s': %d/%d %s%s%.6g ", name, done, planned, pn,
          *pn ? " = " : "", value);
  fflush(stderr);
}

static void on_progress(void *data, int done, int planned, double value) {
  progress_ctx *pc = data;
  if (pc->h5 && !pc->h5_failed &&
      mrti_h5_append(pc->h5, pc->run, done, &pc->wr) != MRT_OK) {
    /* A full disk will not get better: stop after this step (the CSV and
     * the table still get what converged). */
    pc->h5_failed = 1;
    if (!stop_flag)
      stop_flag = STOP_WRITE;
  }
  if (pc->bar)
    progress_bar(pc->c, pc->run, done, planned, value);
}

/* ----------------------------------------------------------------- main */

/* The sweep's message may itself start "step K (p = V): "; we say that
 * already (with the planned count), so drop it rather than repeat it. */
static const char *strip_step(const char *msg) {
  int k, used = 0;
  if (sscanf(msg, "step %d (%n", &k, &used) == 1 && used > 0) {
    const char *e = strstr(msg + used, "): ");
    if (e)
      return e + 3;
  }
  return msg;
}

/* SIGINT/SIGTERM stop the run after the current step; SIGXFSZ is ignored
 * so a file size limit is a write error (EFBIG), not a silent death that
 * leaves a temporary behind.  The old dispositions come back afterwards. */
typedef struct sigsave {
  struct sigaction intr, term, xfsz;
} sigsave;

static void signals_on(sigsave *old) {
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sigemptyset(&sa.sa_mask);
  sa.sa_handler = on_signal;
  sa.sa_flags = SA_RESETHAND; /* a second ^C kills at once */
  stop_flag = 0;
  sigaction(SIGINT, &sa, &old->intr);
  sigaction(SIGTERM, &sa, &old->term);
  sa.sa_handler = SIG_IGN;
  sa.sa_flags = 0;
  sigaction(SIGXFSZ, &sa, &old->xfsz);
}

static void signals_off(const sigsave *old) {
  sigaction(SIGINT, &old->intr, NULL);
  sigaction(SIGTERM, &old->term, NULL);
  sigaction(SIGXFSZ, &old->xfsz, NULL);
}

static int run(cli *c) {
  const mrt_problem *P = c->P;
  const char *h5path = c->no_h5 ? NULL : c->h5 ? c->h5 : c->h5_default;
  mrt_report wr;
  /* Every output path is checked before the solve: a typo in a directory
   * name must not cost the run. */
  if (h5path && mrti_out_check(h5path, "HDF5", &wr) < 0) {
    usage_err(c, "%s", wr.message);
    return 2;
  }
  if (c->csv && strcmp(c->csv, "-") != 0 &&
      mrti_out_check(c->csv, "CSV", &wr) < 0) {
    usage_err(c, "%s", wr.message);
    return 2;
  }

  mrt_run r;
  memset(&r, 0, sizeof r);
  r.P = P;
  r.sweep = c->sw;
  r.is_cont = c->is_cont;
  if (c->is_cont)
    r.cont = c->cont;
  r.planned = c->is_cont ? 0 : c->sw.param >= 0 ? c->sw.steps + 1 : 1;
  r.failed_step = -1;
  progress_ctx pc;
  memset(&pc, 0, sizeof pc);
  pc.c = c;
  pc.run = &r;
  pc.bar = !c->quiet && isatty(2);
  /* Handlers first: once the file is at the path, a signal must finish
   * it, never leave it "running". */
  sigsave old;
  signals_on(&old);
  /* The HDF5 stream: its checks now, its file at the first batch or at
   * the end (h5out.c, docs/output.md). */
  if (h5path && !(pc.h5 = mrti_h5_begin(&r, &c->opt, h5path, &wr))) {
    fprintf(stderr, "%s: %s\n", c->prog, wr.message);
    signals_off(&old);
    return 1;
  }

  c->opt.quiet = c->quiet;
  c->opt.interrupt = &stop_flag;
  if (pc.bar && P->n_stage > 0) {
    c->opt.stage_progress = on_stage_progress;
    c->opt.stage_progress_data = c;
  }
  int st = c->is_cont
               ? mrt_run_continue(P, &c->opt, c->par, &c->cont,
                                  c->switch_branch, &r, on_progress, &pc)
               : mrt_run_sweep(P, &c->opt, c->par, &c->sw, &r, on_progress,
                               &pc);
  if (pc.bar)
    fputc('\n', stderr);
  /* (mrt_run_sweep already filled the sweep-derivative outputs.) */
  int sig = stop_flag > 0 ? (int)stop_flag : 0;

  int code = st == MRT_OK ? 0 : (st == MRT_EUSAGE || st == MRT_EABI) ? 2 : 1;
  if (pc.h5_failed)
    fprintf(stderr, "%s: %s; the run was stopped after %d step%s\n",
            c->prog, pc.wr.message, r.n_steps, r.n_steps == 1 ? "" : "s");
  int sp = c->is_cont ? c->cont.param : c->sw.param;
  if (st == MRT_EINTR && sig) {
    fprintf(stderr, "%s: interrupted by %s after %d converged step%s\n",
            c->prog, sig == SIGINT ? "SIGINT" : "SIGTERM", r.n_steps,
            r.n_steps == 1 ? "" : "s");
  } else if (st != MRT_OK && !(st == MRT_EINTR && pc.h5_failed)) {
    if (c->is_cont)
      fprintf(stderr, "%s: the continuation in %s stopped after %d point%s: "
                      "%s\n", c->prog, nz(P->params[c->cont.param].name),
              r.n_steps, r.n_steps == 1 ? "" : "s", r.rep.message);
    else if (r.failed_step >= 0 && sp >= 0)
      fprintf(stderr, "%s: step %d of %d (%s = %.10g) failed: %s\n", c->prog,
              r.failed_step, r.planned, nz(P->params[sp].name),
              r.failed_value, strip_step(r.rep.message));
    else if (r.failed_step >= 0)
      fprintf(stderr, "%s: the solve failed: %s\n", c->prog, r.rep.message);
    else
      fprintf(stderr, "%s: %s: %s\n", c->prog, mrt_status_name(st),
              r.rep.message);
    if (r.rep.line > 0)
      fprintf(stderr, "%s:%d: the failing equation (residual %.3g)\n",
              *nz(P->spec_file) ? P->spec_file : nz(P->name), r.rep.line,
              r.rep.value);
    if (r.n_steps > 0)
      fprintf(stderr, "%s: %d converged step%s kept\n", c->prog, r.n_steps,
              r.n_steps == 1 ? "" : "s");
  }

  /* Finish what converged even on failure; the file would still tell a
   * script why (status, message). */
  if (pc.h5) {
    int fst = mrti_h5_finish(pc.h5, &r, &wr);
    if (fst != MRT_OK && !pc.h5_failed)
      fprintf(stderr, "%s: %s\n", c->prog, wr.message);
    if (fst != MRT_OK || pc.h5_failed)
      code = code == 0 || (st == MRT_EINTR && !sig) ? 1 : code;
  }
  if (c->csv && mrt_write_csv(&r, c->csv, &wr) != MRT_OK) {
    fprintf(stderr, "%s: %s\n", c->prog, wr.message);
    if (code == 0)
      code = 1;
  }
  if (!c->quiet && !(c->csv && strcmp(c->csv, "-") == 0))
    mrt_print_table(&r, stdout);
  signals_off(&old);
  if (sig)
    code = 128 + sig; /* the shell's convention: 130 SIGINT, 143 SIGTERM */
  mrt_run_free(&r);
  return code;
}

/* (mrt_main, once per process: the program's choice, not the library's.)
 * KLU allocates and frees its factors at every new mesh pattern (a few
 * hundred kB to MB).  glibc serves such blocks by mmap or returns them to
 * the kernel by trimming the heap, so every full factorization paid for
 * its pages again (page faults were 19-24% of a sweep, and a sweep ran
 * 1.8x faster with the two settings below in the environment).  Keep
 * freed memory in the process instead: blocks up to 32 MB come from the
 * heap and up to 128 MB of free heap stay mapped.  This is a process-wide
 * setting; it is left alone when the user chose one (the MALLOC_*_
 * variables or GLIBC_TUNABLES). */
static void malloc_keep_memory(void) {
#ifdef __GLIBC__
  if (getenv("MALLOC_MMAP_THRESHOLD_") || getenv("MALLOC_TRIM_THRESHOLD_") ||
      getenv("MALLOC_TOP_PAD_") || getenv("GLIBC_TUNABLES"))
    return;
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 128 * 1024 * 1024);
#endif
}

int mrt_main(const mrt_problem *P, int argc, char **argv) {
  cli c;
  memset(&c, 0, sizeof c);
  malloc_keep_memory();
  mrti_h5_init();
  c.prog = (argc > 0 && argv && argv[0] && *argv[0]) ? argv[0]
           : (P && P->name)                         ? P->name
                                                    : "memrt";
  if (!P) {
    usage_err(&c, "no problem description");
    return 2;
  }
  mrt_problem Pd; /* the optional fields' defaults applied */
  mrt_problem_defaults(P, &Pd);
  P = &Pd;
  c.P = P;
  if (P->abi_version != MRT_ABI_VERSION) {
    usage_err(&c, "this program was generated for runtime ABI version %d, "
                  "but it is linked with libmemrt ABI version %d; "
                  "regenerate it with the matching memc",
              P->abi_version, MRT_ABI_VERSION);
    return 2;
  }
  /* The help text and the parser walk these tables before the solver
   * validates anything else, so they must at least exist. */
  if (P->n_param < 0 || P->n_state < 0 || P->n_unknown < 0 ||
      P->n_output < 0 ||
      (P->n_param > 0 && (!P->params || !P->param_default)) ||
      (P->n_state > 0 && !P->states) ||
      (P->n_unknown > 0 && !P->unknowns) ||
      (P->n_output > 0 && !P->outputs)) {
    usage_err(&c, "problem '%s' is inconsistent: a name table is missing "
                  "or a count is negative (a bug in the generated code)",
              nz(P->name));
    return 2;
  }
  if (argc < 1 || !argv)
    argc = 1;
  snprintf(c.h5_default, sizeof c.h5_default, "%s.h5",
           *nz(P->name) ? P->name : "out");
  mrt_options_default(&c.opt, P);
  c.par = malloc(sizeof *c.par * (size_t)(P->n_param > 0 ? P->n_param : 1));
  if (!c.par) {
    usage_err(&c, "out of memory");
    return 1;
  }
  for (int i = 0; i < P->n_param; i++)
    c.par[i] = P->param_default[i];
  c.sw.param = -1;
  if (P->sweep_param >= 0 && P->sweep_param < P->n_param) {
    c.sw.param = P->sweep_param;
    c.sw.from = P->sweep_from;
    c.sw.to = P->sweep_to;
    c.sw.steps = P->sweep_steps;
  }

  int code;
  if (parse_args(&c, argc, argv) < 0)
    code = 2;
  else if (c.help) {
    print_help(&c);
    code = 0;
  } else {
    if (c.no_sweep)
      c.sw = (mrt_sweep){-1, 0, 0, 0};
    if (c.cont_given) {
      c.is_cont = 1;
    } else if (P->cont && !c.no_sweep && !c.sweep_given) {
      c.is_cont = 1; /* the spec's default continuation */
      c.cont = *P->cont;
    }
    code = run(&c);
  }
  /* The table, --help and --csv - go to stdout: a full disk there is an
   * error too, not exit 0. */
  if (fflush(stdout) != 0 || ferror(stdout)) {
    fprintf(stderr, "%s: error: writing to standard output failed: %s\n",
            c.prog, strerror(errno ? errno : EIO));
    clearerr(stdout);
    if (code == 0)
      code = 1;
  }
  free(c.par);
  return code;
}
