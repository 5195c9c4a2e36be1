/*
 * main.c -- ms_main, the command line of a shell program (what `memc -o`
 * links for a shell spec), aligned with the axisymmetric programs'
 * (docs/runtime.md): --set, --sweep, --csv, --h5/--no-h5 (HDF5 on by
 * default, NAME.h5, written as the run goes: h5out.c), -q, --help, plus
 * the shell's --mesh, --degree, --updates, --vtk.  Options of our own
 * are long (also as --opt=value) plus -q and -h; every other argument
 * that starts with a single '-' is PETSc's (-snes_monitor, ...), handed
 * to PetscInitialize.  Errors name the option and list the valid
 * choices; numerical failures name the step and the solver's message.
 * A sweep step starts from the last solution with the change of the
 * rings' fixed displacements spread linearly over the rows between the
 * rings (a lifted ring otherwise starts as a kink one row wide, from
 * which Newton fails: specs/shell/pull.mem).  SIGINT/SIGTERM stop the
 * sweep between steps (the step being solved finishes); every converged
 * step is in the files, exit 130/143.
 *
 * MPI (`mpirun -n N`): every rank runs this whole function and every
 * solve (ms_solve is collective, and its results are the same on every
 * rank); only rank 0 opens and writes the CSV, the HDF5 file and the VTK
 * files and prints (progress, errors after PetscInitialize).  Rank 0's
 * output failures and a signal on any rank are made every rank's
 * (all_ok, sync_stop) at the points where the ranks' paths could part.
 */
#define _POSIX_C_SOURCE 200809L /* strdup, sigaction */
#include "memshell.h"

#include <errno.h>
#include <math.h>
#include <petscsys.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

typedef struct Cli {
  int n_set;
  const char *set[64];
  int degree, ne[2], updates, updates_fixed, quiet, no_h5, no_sweep;
  const char *vtk, *csv, *sweep, *h5, *relax;
} Cli;

/* the signal that stopped the run (0: none); signals need a static */
static volatile sig_atomic_t stop_signal;
static void on_signal(int sig) { stop_signal = sig; }

/* an error message: rank 0's */
#define ERR(...)                                                               \
  do {                                                                         \
    if (root)                                                                  \
      fprintf(stderr, __VA_ARGS__);                                            \
  } while (0)

#define OPTIONS "--set, --sweep, --no-sweep, --relax, --mesh, --degree, " \
                "--updates, " \
                "--updates-fixed, " \
                "--csv, --h5, --no-h5, --vtk, -q, --help"

/* the spec's `sweep` (ABI 3; a table without one has sweep_steps 0) */
static int has_default_sweep(const memshell_problem *p) {
  return p->sweep_steps > 0 && p->sweep_param >= 0 &&
         p->sweep_param < p->n_param && p->sweep_from != p->sweep_to;
}

static void usage(const memshell_problem *p, FILE *fp) {
  fprintf(fp,
          "usage: %s [options] [PETSc options]\n"
          "%s%s"
          "  --set NAME=VALUE      set a parameter (repeatable)\n"
          "  --sweep NAME=A:B:N    solve at N+1 values from A to B, each from\n"
          "                        the last (instead of the default run)\n"
          "  --no-sweep            one solve at the parameters' values\n"
          "  --relax NAME=V1,V2..  after each solve, solve again with NAME = V1,\n"
          "                        then V2, ... (the row reports the last; the\n"
          "                        next step starts at NAME's own value)\n"
          "  --mesh NUxNV          elements around x along (spec: %dx%d)\n"
          "  --degree P            B-spline degree >= 2 (spec: %d)\n"
          "  --updates N           reference updates a solve at most (default 40;\n"
          "                        not converged by then: the solve fails)\n"
          "  --updates-fixed       --updates is a fixed count: stop there without\n"
          "                        failing (the stabilization's bias remains)\n"
          "  --csv FILE            the CSV rows to FILE (- : stdout); without it\n"
          "                        they go to stdout unless -q\n"
          "  --h5 FILE             the HDF5 file (default %s.h5), written as the\n"
          "                        run goes\n"
          "  --no-h5               no HDF5 file\n"
          "  --vtk PREFIX          PREFIX.vts (a sweep: PREFIX_K.vts and PREFIX.pvd)\n"
          "  -q, --quiet           no progress on stderr, no rows on stdout\n"
          "  -h, --help            this text\n"
          "Options taking a value also accept --option=value.\n"
          "PETSc options (one dash) go to PETSc, e.g. -snes_monitor.\n"
          "parameters:\n",
          p->name, p->title[0] ? p->title : "", p->title[0] ? "\n" : "",
          p->n_elem[0], p->n_elem[1], p->degree, p->name);
  for (int i = 0; i < p->n_param; i++)
    fprintf(fp, "  %-12s = %-10g %s%s%s%s\n", p->params[i].name,
            p->params[i].value, p->params[i].unit[0] ? "[" : "",
            p->params[i].unit, p->params[i].unit[0] ? "] " : "",
            p->params[i].doc);
  if (has_default_sweep(p))
    fprintf(fp, "default run: sweep %s from %g to %g in %d steps\n",
            p->params[p->sweep_param].name, p->sweep_from, p->sweep_to,
            p->sweep_steps);
  else
    fputs("default run: one solve at the parameters' values\n", fp);
}

/* rank 0, or before PetscInitialize (every rank, which cannot know) */
static int is_root(void) {
  PetscBool init = PETSC_FALSE;
  PetscMPIInt rank = 0;
  PetscInitialized(&init);
  if (init)
    MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  return rank == 0;
}

/* rank 0's ok (nonzero) on every rank */
static int all_ok(int ok) {
  MPI_Bcast(&ok, 1, MPI_INT, 0, PETSC_COMM_WORLD);
  return ok;
}

/* a signal that reached any rank reaches every rank's stop_signal */
static void sync_stop(void) {
  int sig = stop_signal;
  MPI_Allreduce(MPI_IN_PLACE, &sig, 1, MPI_INT, MPI_MAX, PETSC_COMM_WORLD);
  stop_signal = sig;
}

static int bad(const memshell_problem *p, const char *fmt, const char *arg) {
  if (!is_root())
    return 2;
  fprintf(stderr, "%s: error: ", p->name);
  fprintf(stderr, fmt, arg);
  fputs("\n", stderr);
  usage(p, stderr);
  return 2;
}

/* our options out of argv; PETSc's stay (argv compacted) */
static int parse(const memshell_problem *p, int *argc, char **argv, Cli *c) {
  int out = 1;
  char opt[64];
  for (int i = 1; i < *argc; i++) {
    const char *a = argv[i];
    const char *val = i + 1 < *argc ? argv[i + 1] : NULL;
    const char *eq = a[0] == '-' && a[1] == '-' ? strchr(a, '=') : NULL;
    int inl = 0; /* the value given as --opt=value */
    if (eq) {
      if ((size_t)(eq - a) >= sizeof opt)
        return bad(p, "unknown option '%s' (valid: " OPTIONS ")", a);
      memcpy(opt, a, (size_t)(eq - a));
      opt[eq - a] = 0;
      val = eq + 1;
      a = opt;
      inl = 1;
    }
#define NEEDS()                                                                \
  do {                                                                         \
    if (!val || (!inl && val[0] == '-' && val[1] == '-'))                      \
      return bad(p, "%s needs a value", a);                                    \
    if (!inl)                                                                  \
      i++;                                                                     \
  } while (0)
    if ((!strcmp(a, "-h") || !strcmp(a, "--help")) && !inl) {
      usage(p, stdout);
      return 1;
    } else if ((!strcmp(a, "-q") || !strcmp(a, "--quiet")) && !inl) {
      c->quiet = 1;
    } else if (!strcmp(a, "--set")) {
      NEEDS();
      if (c->n_set == 64)
        return bad(p, "too many --set (at most %s)", "64");
      c->set[c->n_set++] = val;
    } else if (!strcmp(a, "--sweep")) {
      NEEDS();
      c->sweep = val;
    } else if (!strcmp(a, "--relax")) {
      NEEDS();
      c->relax = val;
    } else if (!strcmp(a, "--mesh")) {
      NEEDS();
      if (sscanf(val, "%dx%d", &c->ne[0], &c->ne[1]) != 2 || c->ne[0] < 3 ||
          c->ne[1] < 1)
        return bad(p, "--mesh %s: give NUxNV, e.g. 32x8", val);
    } else if (!strcmp(a, "--degree")) {
      NEEDS();
      c->degree = atoi(val);
      if (c->degree < 2 || c->degree > 6)
        return bad(p, "--degree %s: 2..6", val);
    } else if (!strcmp(a, "--updates")) {
      NEEDS();
      c->updates = atoi(val);
      if (c->updates < 0)
        return bad(p, "--updates %s: a count >= 0", val);
    } else if (!strcmp(a, "--updates-fixed")) {
      c->updates_fixed = 1;
    } else if (!strcmp(a, "--csv")) {
      NEEDS();
      c->csv = val;
    } else if (!strcmp(a, "--vtk")) {
      NEEDS();
      c->vtk = val;
    } else if (!strcmp(a, "--h5")) {
      NEEDS();
      c->h5 = val;
    } else if (!strcmp(a, "--no-h5") && !inl) {
      c->no_h5 = 1;
    } else if (!strcmp(a, "--no-sweep") && !inl) {
      c->no_sweep = 1;
    } else if (a[0] == '-' && a[1] == '-') {
      return bad(p, "unknown option '%s' (valid: " OPTIONS "; PETSc "
                 "options take one dash)", argv[i]);
    } else if (a[0] == '-') {
      argv[out++] = argv[i]; /* PETSc's, with its value if any */
      if (val && val[0] != '-')
        argv[out++] = argv[++i];
    } else {
      return bad(p, "unexpected argument '%s'", a);
    }
#undef NEEDS
  }
  argv[out] = NULL;
  *argc = out;
  if (c->h5 && c->no_h5)
    return bad(p, "--h5 %s and --no-h5: give one", c->h5);
  return 0;
}

static int set_param(const memshell_problem *p, ms_shell *s, const char *nv) {
  const char *eq = strchr(nv, '=');
  char name[128];
  if (!eq || eq == nv || (size_t)(eq - nv) >= sizeof name)
    return bad(p, "--set %s: give NAME=VALUE", nv);
  memcpy(name, nv, (size_t)(eq - nv));
  name[eq - nv] = 0;
  int i = ms_param_index(s, name);
  if (i < 0) {
    if (!is_root())
      return 2;
    fprintf(stderr, "%s: error: --set %s: no parameter '%s'; the parameters:",
            p->name, nv, name);
    for (int k = 0; k < p->n_param; k++)
      fprintf(stderr, " %s", p->params[k].name);
    fputs("\n", stderr);
    return 2;
  }
  char *end;
  errno = 0;
  double v = strtod(eq + 1, &end);
  if (end == eq + 1 || *end || errno || !isfinite(v))
    return bad(p, "--set %s: the value is not a finite number", nv);
  ms_set_param(s, i, v);
  return 0;
}

/* the reaction of a ring's fixed displacement component comp, dE/d(its
 * value): the sum over the ring's control points, and over the second
 * row's when a slope condition ties that component to the ring's (the
 * tied row moves with the ring) */
static double reaction(const memshell_problem *p, ms_shell *s, const double *R,
                       int ring, int comp) {
  int n0 = ms_nctrl(s, 0), n1 = ms_nctrl(s, 1), tied = 0;
  for (int f = 0; f < p->n_fix; f++)
    tied |= p->fixes[f].kind == MEMSHELL_FIX_SLOPE && p->fixes[f].ring == ring &&
            p->fixes[f].comp == comp;
  double sum = 0;
  for (int k = 0; k <= tied; k++) {
    int j = ring ? n1 - 1 - k : k;
    for (int i = 0; i < n0; i++)
      sum += R[3 * (i + n0 * j) + comp];
  }
  return sum;
}

/* the program's own columns; the spec's (ms_extra_columns) follow */
enum { NCOL = 7, COL_ITS = 6 };
static const char *const col_names[NCOL] = {
    "radius_mean_nm", "radius_min_nm", "radius_max_nm", "F_axial_pN",
    "F_axial_inner_pN", "energy", "newton_its"};

static void row_values(const memshell_problem *p, ms_shell *s, double *R,
                       int its, double *v) {
  double E;
  ms_radius(s, &v[1], &v[2], &v[0]);
  ms_residual(s, NULL, R, &E);
  v[3] = reaction(p, s, R, MEMSHELL_RING_OUTER, 2);
  v[4] = -reaction(p, s, R, MEMSHELL_RING_INNER, 2);
  v[5] = E;
  v[COL_ITS] = its;
  ms_extra_columns(s, NULL, v + NCOL);
}

static void csv_row(FILE *fp, const memshell_problem *p, const double *par,
                    const double *v, int ncol) {
  for (int i = 0; i < p->n_param; i++)
    fprintf(fp, "%.10g,", par[i]);
  for (int i = 0; i < ncol; i++) {
    if (i == COL_ITS)
      fprintf(fp, "%d", (int)v[i]);
    else
      fprintf(fp, "%.10g", v[i]);
    fputs(i + 1 < ncol ? "," : "\n", fp);
  }
}

/* the start of a sweep step: the change of the rings' rows (the fixed
 * values just set) spread over the rows between, linearly in the row */
static void spread(ms_shell *s, const double *before) {
  int n0 = ms_nctrl(s, 0), n1 = ms_nctrl(s, 1);
  double *x = ms_state(s);
  for (int i = 0; i < n0; i++)
    for (int c = 0; c < 3; c++) {
      int d0 = 3 * i + c, d1 = 3 * (i + n0 * (n1 - 1)) + c;
      double a = x[d0] - before[d0], b = x[d1] - before[d1];
      for (int j = 1; j < n1 - 1; j++) {
        double w = (double)j / (n1 - 1);
        x[3 * (i + n0 * j) + c] += (1 - w) * a + w * b;
      }
    }
}

/* an output path: a regular file or a new name in a directory (symbolic
 * links, directories, devices are refused) */
static int check_path(const memshell_problem *p, const char *what,
                      const char *path) {
  struct stat st;
  if (lstat(path, &st) == 0 && !S_ISREG(st.st_mode)) {
    fprintf(stderr, "%s: error: refusing to write the %s '%s': it is not a "
            "regular file\n", p->name, what, path);
    return 2;
  }
  return 0;
}

enum { MAX_HALVINGS = 4 };

/* one value's solve: at the relaxed parameter's own value, then at each
 * of --relax's values in turn (irx < 0: none); *its: all iterations */
static int solve_step(ms_shell *s, int irx, double own, const double *rx,
                      int nrx, int *its) {
  int n = 0;
  if (irx >= 0)
    ms_set_param(s, irx, own);
  int fail = ms_solve(s, &n);
  *its += n;
  for (int r = 0; !fail && r < nrx; r++) {
    ms_set_param(s, irx, rx[r]);
    n = 0;
    fail = ms_solve(s, &n);
    *its += n;
  }
  return fail;
}

int ms_main(const memshell_problem *p, int argc, char **argv) {
  Cli c = {.updates = 40};
  int rc = parse(p, &argc, argv, &c);
  if (rc)
    return rc == 1 ? 0 : rc;
  char h5path[4096];
  snprintf(h5path, sizeof h5path, "%s", c.h5 ? c.h5 : p->name);
  if (!c.h5)
    strncat(h5path, ".h5", sizeof h5path - strlen(h5path) - 1);
  int use_csv_file = c.csv && strcmp(c.csv, "-");
  if ((!c.no_h5 && check_path(p, "HDF5 file", h5path)) ||
      (use_csv_file && check_path(p, "CSV file", c.csv)))
    return 2;
  if (!c.no_h5 && use_csv_file) {
    struct stat a, b;
    if (!strcmp(h5path, c.csv) ||
        (stat(h5path, &a) == 0 && stat(c.csv, &b) == 0 && a.st_dev == b.st_dev &&
         a.st_ino == b.st_ino)) {
      fprintf(stderr, "%s: error: --csv %s is the HDF5 file\n", p->name, c.csv);
      return 2;
    }
  }
  /* the handlers before PETSc's (restored after PetscFinalize, which
   * removes PETSc's own) */
  struct sigaction sa, old_int, old_term;
  sigaction(SIGINT, NULL, &old_int);
  sigaction(SIGTERM, NULL, &old_term);
  if (PetscInitialize(&argc, &argv, NULL, NULL)) {
    fprintf(stderr, "%s: error: PETSc did not initialize\n", p->name);
    return 1;
  }
  int root = is_root();
  if (!root)
    c.quiet = 1;
  ms_options o = {.degree = c.degree, .n_elem = {c.ne[0], c.ne[1]},
                  .ref_updates = c.updates, .updates_fixed = c.updates_fixed,
                  .verbose = !c.quiet};
  ms_shell *s = NULL;
  double *R = NULL, *before = NULL, *save = NULL, *vals = NULL;
  const char **names = NULL;
  int ncol = NCOL;
  FILE *fp = NULL;
  ms_h5 *h5 = NULL;
  char **files = NULL;
  double *steps = NULL;
  int nstep = 1, k = 0, failed = -1;
  char msg[600] = "", h5msg[600];
  /* the first SIGINT/SIGTERM stops the sweep after the current step; the
   * handler then resets (SA_RESETHAND), so a second one kills at once */
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sa.sa_flags = SA_RESETHAND;
  sigemptyset(&sa.sa_mask);
  stop_signal = 0;
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
  rc = 1;
  if (ms_create(p, NULL, &o, &s)) {
    ERR("%s: error: %s\n", p->name, s ? ms_message(s) : "out of memory");
    goto done;
  }
  for (int i = 0; i < c.n_set; i++)
    if ((rc = set_param(p, s, c.set[i])) != 0)
      goto done;
  rc = 1;
  int isw = -1, nsw = 0;
  double a = 0, b = 0;
  if (c.sweep && c.no_sweep) {
    rc = bad(p, "%s: give --sweep or --no-sweep, not both", c.sweep);
    goto done;
  }
  if (c.sweep) {
    char name[128], *end;
    const char *eq = strchr(c.sweep, '=');
    int ok = eq && (size_t)(eq - c.sweep) < sizeof name;
    if (ok) {
      errno = 0;
      a = strtod(eq + 1, &end);
      ok = end != eq + 1 && *end == ':';
      if (ok) {
        const char *q = end + 1;
        b = strtod(q, &end);
        ok = end != q && *end == ':';
        if (ok) {
          q = end + 1;
          long n = strtol(q, &end, 10);
          ok = end != q && !*end && n >= 1 && n <= 1000000 && !errno &&
               isfinite(a) && isfinite(b) && a != b;
          nsw = (int)n;
        }
      }
    }
    if (!ok) {
      rc = bad(p, "--sweep %s: give NAME=FROM:TO:STEPS (FROM != TO, finite; "
               "STEPS 1..1000000)", c.sweep);
      goto done;
    }
    memcpy(name, c.sweep, (size_t)(eq - c.sweep));
    name[eq - c.sweep] = 0;
    if ((isw = ms_param_index(s, name)) < 0) {
      rc = bad(p, "--sweep: no parameter '%s' (see the list below)", name);
      goto done;
    }
  } else if (!c.no_sweep && has_default_sweep(p)) {
    /* the spec's default run; --set of the swept parameter is overridden
     * by it, as in the axisymmetric programs */
    isw = p->sweep_param;
    a = p->sweep_from;
    b = p->sweep_to;
    nsw = p->sweep_steps;
  }
  int irx = -1, nrx = 0;
  double rx[8];
  if (c.relax) {
    char name[128], *end;
    const char *eq = strchr(c.relax, '=');
    int ok = eq && (size_t)(eq - c.relax) < sizeof name;
    if (ok) {
      memcpy(name, c.relax, (size_t)(eq - c.relax));
      name[eq - c.relax] = 0;
      const char *q = eq + 1;
      for (;;) {
        errno = 0;
        double v = strtod(q, &end);
        if (end == q || errno || !isfinite(v) || nrx == 8 ||
            (*end && *end != ',')) {
          ok = 0;
          break;
        }
        rx[nrx++] = v;
        if (!*end)
          break;
        q = end + 1;
      }
    }
    if (!ok) {
      rc = bad(p, "--relax %s: give NAME=V1,V2,... (1 to 8 finite numbers)",
               c.relax);
      goto done;
    }
    if ((irx = ms_param_index(s, name)) < 0 || irx == isw) {
      rc = bad(p, irx < 0 ? "--relax: no parameter '%s' (see the list below)"
                          : "--relax: '%s' is the swept parameter", name);
      goto done;
    }
  }
  double rx_own = irx >= 0 ? ms_params(s)[irx] : 0;
  nstep = isw >= 0 ? nsw + 1 : 1;
  if (use_csv_file && root) {
    fp = fopen(c.csv, "w");
    if (!fp)
      ERR("%s: error: cannot write %s: %s\n", p->name, c.csv,
              strerror(errno));
  } else if (root && (c.csv || !c.quiet)) {
    fp = stdout;
  }
  if (!all_ok(!use_csv_file || fp != NULL))
    goto done;
  R = calloc((size_t)ms_ndof(s), sizeof *R);
  before = calloc((size_t)ms_ndof(s), sizeof *before);
  save = calloc((size_t)ms_ndof(s), sizeof *save);
  files = calloc((size_t)nstep, sizeof *files);
  steps = calloc((size_t)nstep, sizeof *steps);
  if (!R || !before || !save || !files || !steps) {
    ERR("%s: error: out of memory\n", p->name);
    goto done;
  }
  ncol = NCOL + ms_extra_columns(s, NULL, NULL);
  names = calloc((size_t)ncol, sizeof *names);
  vals = calloc((size_t)ncol, sizeof *vals);
  if (!names || !vals) {
    ERR("%s: error: out of memory\n", p->name);
    goto done;
  }
  memcpy(names, col_names, sizeof col_names);
  ms_extra_columns(s, names + NCOL, NULL);
  if (fp) {
    for (int i = 0; i < p->n_param; i++)
      fprintf(fp, "%s,", p->params[i].name);
    for (int i = 0; i < ncol; i++)
      fprintf(fp, "%s%s", names[i], i + 1 < ncol ? "," : "\n");
  }
  if (isw >= 0)
    ms_set_param(s, isw, a);
  if (!c.no_h5) {
    int ok = 1;
    ms_h5_header hd = {isw >= 0 ? p->params[isw].name : "", isw,
                       isw >= 0 ? a : 0, isw >= 0 ? b : 0, nstep, ncol,
                       names};
    if (root && ms_h5_open(&h5, h5path, s, &hd, h5msg, sizeof h5msg)) {
      ERR("%s: error: %s\n", p->name, h5msg);
      ok = 0;
    }
    if (!all_ok(ok))
      goto done;
  }
  for (k = 0; k < nstep; k++) {
    sync_stop();
    if (stop_signal)
      break;
    int its = 0, fail = 0, halvings = 0;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    if (isw >= 0) {
      /* from the last converged value cur to steps[k]; a failed attempt
       * restores the last converged state and halves the increment (up
       * to MAX_HALVINGS times), as the axisymmetric sweep does */
      steps[k] = a + (b - a) * k / nsw;
      double cur = ms_params(s)[isw], dv = steps[k] - cur;
      memcpy(save, ms_state(s), (size_t)ms_ndof(s) * sizeof *save);
      for (;;) {
        double v = halvings == 0 || fabs(dv) >= fabs(steps[k] - cur)
                       ? steps[k] : cur + dv;
        memcpy(before, ms_state(s), (size_t)ms_ndof(s) * sizeof *before);
        ms_set_param(s, isw, v);
        spread(s, before);
        fail = solve_step(s, irx, rx_own, rx, nrx, &its);
        if (!fail && v == steps[k])
          break;
        if (!fail) { /* an intermediate value: go on from it */
          cur = v;
          memcpy(save, ms_state(s), (size_t)ms_ndof(s) * sizeof *save);
          continue;
        }
        sync_stop();
        if (k == 0 || halvings == MAX_HALVINGS || stop_signal)
          break;
        halvings++;
        dv = (v - cur) / 2;
        memcpy(ms_state(s), save, (size_t)ms_ndof(s) * sizeof *save);
        ms_set_param(s, isw, cur);
        if (!c.quiet)
          fprintf(stderr, "%s: step %d (%s = %g) failed: %s; halving the "
                  "increment to %g\n", p->name, k, p->params[isw].name, v,
                  ms_message(s), dv);
      }
    } else {
      fail = solve_step(s, irx, rx_own, rx, nrx, &its);
    }
    if (fail) {
      snprintf(msg, sizeof msg, "step %d%s%s: %s%s", k,
               isw >= 0 ? " of the sweep in " : "",
               isw >= 0 ? p->params[isw].name : "", ms_message(s),
               halvings ? " (also after halving the step)" : "");
      ERR("%s: error: %s\n", p->name, msg);
      failed = k;
      break;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double secs = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    double *v = vals;
    row_values(p, s, R, its, v);
    if (fp) {
      csv_row(fp, p, ms_params(s), v, ncol);
      fflush(fp);
    }
    int ok = 1;
    if (h5 && ms_h5_step(h5, s, isw >= 0 ? steps[k] : 0, v, its, secs, h5msg,
                         sizeof h5msg)) {
      ERR("%s: error: %s\n", p->name, h5msg);
      snprintf(msg, sizeof msg, "%s", h5msg);
      ok = 0;
    }
    if (ok && c.vtk) {
      char path[4096];
      snprintf(path, sizeof path, isw >= 0 ? "%s_%d.vts" : "%s.vts", c.vtk, k);
      const char *base = strrchr(path, '/');
      files[k] = strdup(base ? base + 1 : path);
      if (!files[k] || (root && ms_write_vts(s, path, 4))) {
        snprintf(msg, sizeof msg, "%s", files[k] ? ms_message(s) : "out of memory");
        ERR("%s: error: %s\n", p->name, msg);
        ok = 0;
      }
    }
    if (!all_ok(ok)) {
      failed = k;
      break;
    }
  }
  if (k == nstep) {
    rc = 0;
    if (c.vtk && isw >= 0) {
      char path[4096];
      snprintf(path, sizeof path, "%s.pvd", c.vtk);
      if (root && ms_write_pvd(path, nstep, (const char *const *)files, steps, msg,
                       sizeof msg)) {
        ERR("%s: error: %s\n", p->name, msg);
        rc = 1;
      }
    }
  } else if (stop_signal) {
    ERR("%s: interrupted after %d converged steps\n", p->name, k);
    rc = 128 + stop_signal;
  }
done:
  if (h5) {
    const char *st = rc == 0 ? "ok" : stop_signal && failed < 0 ? "interrupted"
                                                               : "failed";
    int code = rc == 0 ? 0 : stop_signal && failed < 0 ? 12 : 1;
    if (ms_h5_close(h5, st, code, msg, failed, h5msg, sizeof h5msg)) {
      ERR("%s: error: %s\n", p->name, h5msg);
      if (rc == 0)
        rc = 1;
    }
  }
  if (fp && fp != stdout && fclose(fp) != 0 && rc == 0) {
    ERR("%s: error: writing %s failed\n", p->name, c.csv);
    rc = 1;
  }
  if (fp == stdout && fflush(stdout) != 0 && rc == 0)
    rc = 1;
  if (files)
    for (int i = 0; i < nstep; i++)
      free(files[i]);
  free(files);
  free(steps);
  free(R);
  free(before);
  free(save);
  free(names);
  free(vals);
  ms_destroy(s);
  PetscFinalize();
  sigaction(SIGINT, &old_int, NULL);
  sigaction(SIGTERM, &old_term, NULL);
  return rc;
}
