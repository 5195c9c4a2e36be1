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
 * step is in the files, exit 130/143.  --continue (or the spec's
 * `continue`) runs the pseudo-arclength continuation instead (cont.c,
 * on solve.c's bordered system), with the same rows, files, signals and
 * --relax; cli_int.h is what the two files share.  The spec's `solver` statement (ABI 6:
 * solver_updates, solver_updates_fixed, solver_tol, relax_param,
 * relax_values) gives the defaults of --updates, --updates-fixed,
 * --newton-tol and --relax; the command line overrides each (--no-relax drops the
 * spec's relaxation).
 *
 * MPI (`mpirun -n N`): every rank runs this whole function and every
 * solve (ms_solve is collective, and its results are the same on every
 * rank); only rank 0 opens and writes the CSV, the HDF5 file and the VTK
 * files and prints (progress, errors after PetscInitialize).  Rank 0's
 * output failures and a signal on any rank are made every rank's
 * (ms__all_ok, sync_stop) at the points where the ranks' paths could part.
 */
#define _POSIX_C_SOURCE 200809L /* strdup, sigaction */
#include "memshell.h"
#include "cli_int.h" /* the rows and the stop flag, shared with cont.c */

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
  int no_relax;                /* --no-relax: not the spec's `solver relax` */
  int updates_strict;          /* --updates-strict: not the spec's `fixed` */
  int update_diag;             /* --update-diag: the outer loop's lines */
  const char *vtk, *csv, *sweep, *h5, *relax;
  const char *cont, *extremum; /* --continue NAME=FROM:TO[:DS], --extremum COL */
  int max_points;              /* --max-points (0: 1000) */
  double tol;                  /* --newton-tol (0: the library's 1e-10) */
} Cli;

/* the signal that stopped the run (0: none); signals need a static, which
 * cont.c reads through ms__stopped and ms__sync_stop */
static volatile sig_atomic_t stop_signal;
static void on_signal(int sig) { stop_signal = sig; }

/* an error message: rank 0's */
#define ERR(...)                                                               \
  do {                                                                         \
    if (root)                                                                  \
      fprintf(stderr, __VA_ARGS__);                                            \
  } while (0)

#define OPTIONS "--set, --sweep, --continue, --max-points, --extremum, " \
                "--no-sweep, --relax, --no-relax, --mesh, --degree, --updates, " \
                "--newton-tol, " \
                "--updates-fixed, --updates-strict, --update-diag, " \
                "--csv, --h5, --no-h5, --vtk, -q, --help"

/* the spec's `sweep` (ABI 3; a table without one has sweep_steps 0) */
static int has_default_sweep(const memshell_problem *p) {
  return p->sweep_steps > 0 && p->sweep_param >= 0 &&
         p->sweep_param < p->n_param && p->sweep_from != p->sweep_to;
}

/* the spec's `continue` (ABI 4; cont_param -1 without) */
static int has_default_cont(const memshell_problem *p) {
  return p->cont_param >= 0 && p->cont_param < p->n_param &&
         p->cont_from != p->cont_to;
}

/* the spec's `solver relax NAME = ...` (ABI 6; relax_param -1 without) */
static int has_spec_relax(const memshell_problem *p) {
  return p->relax_param >= 0 && p->relax_param < p->n_param &&
         p->n_relax >= 1 && p->n_relax <= 8 && p->relax_values;
}

static void usage(const memshell_problem *p, FILE *fp) {
  fprintf(fp,
          "usage: %s [options] [PETSc options]\n"
          "%s%s"
          "  --set NAME=VALUE      set a parameter (repeatable)\n"
          "  --sweep NAME=A:B:N    solve at N+1 values from A to B, each from\n"
          "                        the last (instead of the default run)\n"
          "  --continue NAME=FROM:TO[:DS]\n"
          "                        pseudo-arclength continuation in NAME from\n"
          "                        FROM until it leaves [FROM, TO], through folds\n"
          "                        (DS: the first arclength step, default\n"
          "                        |TO-FROM|/50; the largest |TO-FROM|/10)\n"
          "  --max-points N        a continuation's points at most (default 1000)\n"
          "  --extremum COL        in a continuation, also locate the extrema of\n"
          "                        the CSV column COL (e.g. F_axial_inner_pN)\n"
          "  --no-sweep            one solve at the parameters' values\n"
          "  --relax NAME=V1,V2..  after each solve, solve again with NAME = V1,\n"
          "                        then V2, ... (the row reports the last; the\n"
          "                        next step starts at NAME's own value; instead\n"
          "                        of the spec's `solver relax`)\n"
          "  --no-relax            not the spec's `solver relax`\n"
          "  --mesh NUxNV          elements around x along (spec: %dx%d)\n"
          "  --degree P            B-spline degree >= 2 (spec: %d)\n"
          "  --updates N           reference updates a solve at most (default:\n"
          "                        the spec's `solver updates`, else 40; not\n"
          "                        converged by then: the solve fails)\n"
          "  --newton-tol RTOL     Newton's tolerance relative to a solve's first\n"
          "                        residual, 0 < RTOL < 1 (default: the spec's\n"
          "                        `solver newton_tol`, else 1e-10)\n"
          "  --updates-fixed       the update count is a fixed one: stop there\n"
          "                        without failing (the stabilization's bias\n"
          "                        remains; also the spec's `updates = N fixed`)\n"
          "  --updates-strict      not the spec's `fixed`: a loop not converged\n"
          "                        within the count fails the solve\n"
          "  --update-diag         on stderr a line per reference update: the\n"
          "                        step x - X split into its normal and\n"
          "                        tangential parts, the energy and its change\n"
          "  --csv FILE            the CSV rows to FILE (- : stdout); without it\n"
          "                        a table of the rows goes to stdout unless -q\n"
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
  if (has_default_cont(p))
    fprintf(fp, "default run: continue %s from %g to %g (pseudo-arclength, "
            "through folds)\n", p->params[p->cont_param].name, p->cont_from,
            p->cont_to);
  else if (has_default_sweep(p))
    fprintf(fp, "default run: sweep %s from %g to %g in %d steps\n",
            p->params[p->sweep_param].name, p->sweep_from, p->sweep_to,
            p->sweep_steps);
  else
    fputs("default run: one solve at the parameters' values\n", fp);
  if (p->solver_updates >= 0 || p->solver_tol > 0 || has_spec_relax(p)) {
    fputs("solver (the spec's):", fp);
    if (p->solver_updates >= 0)
      fprintf(fp, " updates = %d%s", p->solver_updates,
              p->solver_updates_fixed ? " fixed" : "");
    if (p->solver_tol > 0)
      fprintf(fp, "%s newton_tol = %g", p->solver_updates >= 0 ? "," : "",
              p->solver_tol);
    if (has_spec_relax(p)) {
      fprintf(fp, "%s relax %s =",
              p->solver_updates >= 0 || p->solver_tol > 0 ? "," : "",
              p->params[p->relax_param].name);
      for (int i = 0; i < p->n_relax; i++)
        fprintf(fp, " %g", p->relax_values[i]);
    }
    fputs("\n", fp);
  }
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
int ms__all_ok(int ok) {
  MPI_Bcast(&ok, 1, MPI_INT, 0, PETSC_COMM_WORLD);
  return ok;
}

/* a signal that reached any rank reaches every rank's stop_signal */
static void sync_stop(void) {
  int sig = stop_signal;
  MPI_Allreduce(MPI_IN_PLACE, &sig, 1, MPI_INT, MPI_MAX, PETSC_COMM_WORLD);
  stop_signal = sig;
}

int ms__sync_stop(void) {
  sync_stop();
  return stop_signal;
}

int ms__stopped(void) { return stop_signal; }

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
    } else if (!strcmp(a, "--continue")) {
      NEEDS();
      c->cont = val;
    } else if (!strcmp(a, "--extremum")) {
      NEEDS();
      c->extremum = val;
    } else if (!strcmp(a, "--max-points")) {
      NEEDS();
      char *end;
      long n = strtol(val, &end, 10);
      if (end == val || *end || n < 1 || n > 1000000)
        return bad(p, "--max-points %s: a count 1..1000000", val);
      c->max_points = (int)n;
    } else if (!strcmp(a, "--newton-tol")) {
      NEEDS();
      char *end;
      double t = strtod(val, &end);
      if (end == val || *end || !(t > 0 && t < 1))
        return bad(p, "--newton-tol %s: a number with 0 < RTOL < 1", val);
      c->tol = t;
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
    } else if (!strcmp(a, "--updates-fixed") && !inl) {
      c->updates_fixed = 1;
    } else if (!strcmp(a, "--updates-strict") && !inl) {
      c->updates_strict = 1;
    } else if (!strcmp(a, "--update-diag") && !inl) {
      c->update_diag = 1;
    } else if (!strcmp(a, "--no-relax") && !inl) {
      c->no_relax = 1;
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
  if (c->updates_fixed && c->updates_strict)
    return bad(p, "%s: give --updates-fixed or --updates-strict, not both",
               "--updates-strict");
  if (c->relax && c->no_relax)
    return bad(p, "--relax %s and --no-relax: give one", c->relax);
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

void ms__row_values(const memshell_problem *p, ms_shell *s, double *R, int its,
                    double *v) {
  double E;
  ms_radius(s, &v[1], &v[2], &v[0]);
  ms_residual(s, NULL, R, &E);
  v[3] = reaction(p, s, R, MEMSHELL_RING_OUTER, 2);
  v[4] = -reaction(p, s, R, MEMSHELL_RING_INNER, 2);
  v[5] = E;
  v[COL_ITS] = its;
  ms_extra_columns(s, NULL, v + NCOL);
}

void ms__csv_row(FILE *fp, const memshell_problem *p, const double *par,
                 const double *v, int ncol, const char *tail) {
  for (int i = 0; i < p->n_param; i++)
    fprintf(fp, "%.10g,", par[i]);
  for (int i = 0; i < ncol; i++) {
    if (i == COL_ITS)
      fprintf(fp, "%d", (int)v[i]);
    else
      fprintf(fp, "%.10g", v[i]);
    fputs(i + 1 < ncol ? "," : tail ? "," : "\n", fp);
  }
  if (tail)
    fprintf(fp, "%s\n", tail);
}

/* The human table on stdout when no --csv is given (as the axisymmetric
 * programs' mrt_print_table): the step, the swept or continued parameter
 * ("-" for one solve), then the program's and the spec's columns (and a
 * continuation's arclength, dp_ds, branch and event), aligned, %.6g;
 * `--csv -` gives the CSV on stdout instead. */
static int colw(const char *name) {
  int n = (int)strlen(name);
  return n > 13 ? n : 13; /* %.6g needs at most 13 ("-1.23457e+100") */
}

static void table_head(FILE *fp, const char *pname, const char *const *names,
                       int nhc) {
  fprintf(fp, "%6s  %*s", "step", colw(pname), pname);
  for (int i = 0; i < nhc; i++)
    fprintf(fp, "  %*s", colw(names[i]), names[i]);
  fputc('\n', fp);
}

/* row k: ncol columns v, then (cont) arclength, dp_ds, branch, event */
void ms__table_row(FILE *fp, int k, const char *pname, const double *val,
                   const char *const *names, const double *v, int ncol,
                   const char *event) {
  fprintf(fp, "%6d  ", k);
  if (val)
    fprintf(fp, "%*.6g", colw(pname), *val);
  else
    fprintf(fp, "%*s", colw(pname), "-");
  for (int i = 0; i < ncol; i++)
    if (i == COL_ITS)
      fprintf(fp, "  %*d", colw(names[i]), (int)v[i]);
    else
      fprintf(fp, "  %*.6g", colw(names[i]), v[i]);
  if (event)
    fprintf(fp, "  %*.6g  %*.6g  %*d  %*s", colw(names[ncol]), v[ncol],
            colw(names[ncol + 1]), v[ncol + 1], colw(names[ncol + 2]),
            (int)v[ncol + 2], colw(names[ncol + 3]), event);
  fputc('\n', fp);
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
  Cli c = {.updates = -1};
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
  /* the spec's `solver` settings (ABI 6) unless the command line gives
   * its own */
  if (c.updates < 0)
    c.updates = p->solver_updates >= 0 ? p->solver_updates : 40;
  if (p->solver_updates_fixed && !c.updates_strict)
    c.updates_fixed = 1;
  if (!(c.tol > 0) && p->solver_tol > 0 && p->solver_tol < 1)
    c.tol = p->solver_tol;
  ms_options o = {.degree = c.degree, .n_elem = {c.ne[0], c.ne[1]},
                  .ref_updates = c.updates, .updates_fixed = c.updates_fixed,
                  .rtol = c.tol, .update_diag = c.update_diag,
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
  } else if (!c.no_sweep && !c.cont && has_default_sweep(p) &&
             !has_default_cont(p)) {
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
  } else if (!c.no_relax && has_spec_relax(p)) {
    /* the spec's `solver relax` (memc refuses it on the spec's own swept
     * or continued parameter; a --sweep or --continue of it is refused
     * here and below) */
    irx = p->relax_param;
    nrx = p->n_relax;
    memcpy(rx, p->relax_values, (size_t)nrx * sizeof *rx);
    if (irx == isw) {
      rc = bad(p, "--sweep of '%s': the spec's `solver relax` relaxes it; "
               "give --no-relax or another --relax", p->params[irx].name);
      goto done;
    }
  }
  double rx_own = irx >= 0 ? ms_params(s)[irx] : 0;
  /* --continue NAME=FROM:TO[:DS] */
  int ic = -1, maxpts = c.max_points > 0 ? c.max_points : 1000, xcol = -1;
  double ca = 0, cb = 0, cds = 0, cdm = 0;
  if (c.cont && (c.sweep || c.no_sweep)) {
    rc = bad(p, "--continue %s: give one of --continue, --sweep, --no-sweep",
             c.cont);
    goto done;
  }
  int spec_cont = !c.cont && !c.sweep && !c.no_sweep && has_default_cont(p);
  if (spec_cont) {
    /* the spec's default run; --set of the parameter is overridden */
    ic = p->cont_param;
    ca = p->cont_from;
    cb = p->cont_to;
    cds = p->cont_step;
    cdm = p->cont_max_step;
    if (!c.max_points && p->cont_max_points > 0)
      maxpts = p->cont_max_points;
    if (ic == irx) {
      rc = bad(p, "--relax: '%s' is the continued parameter",
               p->params[ic].name);
      goto done;
    }
  }
  if ((c.extremum || c.max_points) && !c.cont && !spec_cont) {
    rc = bad(p, "%s: --extremum and --max-points belong to --continue",
             c.extremum ? c.extremum : "--max-points");
    goto done;
  }
  if (c.cont) {
    char name[128], *end;
    const char *eq = strchr(c.cont, '=');
    int ok = eq && eq != c.cont && (size_t)(eq - c.cont) < sizeof name;
    if (ok) {
      errno = 0;
      ca = strtod(eq + 1, &end);
      ok = end != eq + 1 && *end == ':';
      if (ok) {
        const char *q = end + 1;
        cb = strtod(q, &end);
        ok = end != q && (*end == ':' || !*end);
        if (ok && *end == ':') {
          q = end + 1;
          cds = strtod(q, &end);
          ok = end != q && !*end && cds > 0;
        }
        ok = ok && !errno && isfinite(ca) && isfinite(cb) && isfinite(cds) &&
             ca != cb;
      }
    }
    if (!ok) {
      rc = bad(p, "--continue %s: give NAME=FROM:TO or NAME=FROM:TO:DS (FROM "
               "!= TO, finite; DS > 0, the first arclength step)", c.cont);
      goto done;
    }
    memcpy(name, c.cont, (size_t)(eq - c.cont));
    name[eq - c.cont] = 0;
    if ((ic = ms_param_index(s, name)) < 0) {
      rc = bad(p, "--continue: no parameter '%s' (see the list below)", name);
      goto done;
    }
    if (ic == irx) {
      rc = bad(p, c.relax ? "--relax: '%s' is the continued parameter"
                          : "--continue of '%s': the spec's `solver relax` "
                            "relaxes it; give --no-relax or another --relax",
               name);
      goto done;
    }
    isw = -1;
  }
  nstep = isw >= 0 ? nsw + 1 : 1;
  if (use_csv_file && root) {
    fp = fopen(c.csv, "w");
    if (!fp)
      ERR("%s: error: cannot write %s: %s\n", p->name, c.csv,
              strerror(errno));
  } else if (root && (c.csv || !c.quiet)) {
    fp = stdout;
  }
  if (!ms__all_ok(!use_csv_file || fp != NULL))
    goto done;
  R = calloc((size_t)ms_ndof(s), sizeof *R);
  before = calloc((size_t)ms_ndof(s), sizeof *before);
  save = calloc((size_t)ms_ndof(s), sizeof *save);
  int cap = ic >= 0 ? 3 * maxpts + 4 : nstep; /* events add rows */
  files = calloc((size_t)cap, sizeof *files);
  steps = calloc((size_t)cap, sizeof *steps);
  if (!R || !before || !save || !files || !steps) {
    ERR("%s: error: out of memory\n", p->name);
    goto done;
  }
  ncol = NCOL + ms_extra_columns(s, NULL, NULL);
  names = calloc((size_t)ncol + NCONT, sizeof *names);
  vals = calloc((size_t)ncol + NCONT, sizeof *vals);
  if (!names || !vals) {
    ERR("%s: error: out of memory\n", p->name);
    goto done;
  }
  memcpy(names, col_names, sizeof col_names);
  ms_extra_columns(s, names + NCOL, NULL);
  names[ncol] = "arclength";
  names[ncol + 1] = "dp_ds";
  names[ncol + 2] = "branch";
  names[ncol + 3] = "event";
  if (c.extremum) {
    for (int i = 0; i < ncol; i++)
      if (i != COL_ITS && !strcmp(names[i], c.extremum))
        xcol = i;
    if (xcol < 0) {
      if (root) {
        fprintf(stderr, "%s: error: --extremum %s: no such column; the "
                "columns:", p->name, c.extremum);
        for (int i = 0; i < ncol; i++)
          if (i != COL_ITS)
            fprintf(stderr, " %s", names[i]);
        fputs("\n", stderr);
      }
      rc = 2;
      goto done;
    }
  }
  int nhc = ncol + (ic >= 0 ? NCONT : 0);
  int table = fp == stdout && !c.csv;
  const char *pname = isw >= 0 ? p->params[isw].name
                      : ic >= 0 ? p->params[ic].name : "value";
  if (fp && table) {
    table_head(fp, pname, (const char *const *)names, nhc);
  } else if (fp) {
    for (int i = 0; i < p->n_param; i++)
      fprintf(fp, "%s,", p->params[i].name);
    for (int i = 0; i < nhc; i++)
      fprintf(fp, "%s%s", names[i], i + 1 < nhc ? "," : "\n");
  }
  if (isw >= 0)
    ms_set_param(s, isw, a);
  if (ic >= 0)
    ms_set_param(s, ic, ca);
  if (!c.no_h5) {
    int ok = 1;
    int hi = isw >= 0 ? isw : ic;
    ms_h5_header hd = {hi >= 0 ? p->params[hi].name : "", hi,
                       isw >= 0 ? a : ic >= 0 ? ca : 0,
                       isw >= 0 ? b : ic >= 0 ? cb : 0,
                       ic >= 0 ? maxpts + 1 : nstep, nhc, names};
    if (root && ms_h5_open(&h5, h5path, s, &hd, h5msg, sizeof h5msg)) {
      ERR("%s: error: %s\n", p->name, h5msg);
      ok = 0;
    }
    if (!ms__all_ok(ok))
      goto done;
  }
  if (ic >= 0) {
    Emit em = {p, s, R, vals, ncol, root, c.quiet, fp, table,
               (const char *const *)names, h5, c.vtk, files, steps, 0, cap,
               msg, sizeof msg};
    Relax rl = {irx, nrx, rx_own, rx};
    rc = ms__run_continue(&em, ic, ca, cb, cds, cdm, maxpts, xcol, &rl);
    k = nstep = em.nrow;
    if (rc == 0 && c.vtk) {
      char path[4096];
      snprintf(path, sizeof path, "%s.pvd", c.vtk);
      if (root && ms_write_pvd(path, em.nrow, (const char *const *)files,
                               steps, msg, sizeof msg)) {
        ERR("%s: error: %s\n", p->name, msg);
        rc = 1;
      }
    }
    if (rc == 1)
      failed = em.nrow;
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
    ms__row_values(p, s, R, its, v);
    if (fp) {
      if (table)
        ms__table_row(fp, k, pname, isw >= 0 ? &ms_params(s)[isw] : NULL,
                  (const char *const *)names, v, ncol, NULL);
      else
        ms__csv_row(fp, p, ms_params(s), v, ncol, NULL);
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
    if (!ms__all_ok(ok)) {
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
