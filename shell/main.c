/*
 * main.c -- ms_main, the command line of a shell program (what `memc -o`
 * links for a shell spec): parameters, mesh, one solve or a sweep, a CSV
 * row a solve, VTK files.  Options of our own are long (--set ...) plus
 * -q and -h; every other argument that starts with a single '-' is
 * PETSc's (-snes_monitor, -snes_linesearch_type bt, ...), handed to
 * PetscInitialize.  Errors name the option and list the valid choices;
 * numerical failures name the step and the solver's message.
 */
#define _POSIX_C_SOURCE 200809L /* strdup */
#include "memshell.h"

#include <errno.h>
#include <math.h>
#include <petscsys.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct Cli {
  int n_set;
  const char *set[64];
  int degree, ne[2], updates, quiet;
  const char *vtk, *csv, *sweep;
} Cli;

static void usage(const memshell_problem *p, FILE *fp) {
  fprintf(fp,
          "usage: %s [options] [PETSc options]\n"
          "%s%s"
          "  --set NAME=VALUE      set a parameter (repeatable)\n"
          "  --sweep NAME=A:B:N    solve at N+1 values from A to B, each from\n"
          "                        the last\n"
          "  --mesh NUxNV          elements around x along (spec: %dx%d)\n"
          "  --degree P            B-spline degree >= 2 (spec: %d)\n"
          "  --updates N           reference updates a solve (default 40)\n"
          "  --csv FILE            the CSV rows to FILE (- : stdout, the default)\n"
          "  --vtk PREFIX          PREFIX.vts (a sweep: PREFIX_K.vts and PREFIX.pvd)\n"
          "  -q, --quiet           no progress on stderr\n"
          "  -h, --help            this text\n"
          "PETSc options (one dash) go to PETSc, e.g. -snes_monitor.\n"
          "parameters:\n",
          p->name, p->title[0] ? p->title : "", p->title[0] ? "\n" : "",
          p->n_elem[0], p->n_elem[1], p->degree);
  for (int i = 0; i < p->n_param; i++)
    fprintf(fp, "  %-12s = %-10g %s%s%s%s\n", p->params[i].name,
            p->params[i].value, p->params[i].unit[0] ? "[" : "",
            p->params[i].unit, p->params[i].unit[0] ? "] " : "",
            p->params[i].doc);
}

static int bad(const memshell_problem *p, const char *fmt, const char *arg) {
  fprintf(stderr, "%s: error: ", p->name);
  fprintf(stderr, fmt, arg);
  fputs("\n", stderr);
  usage(p, stderr);
  return 2;
}

/* our options out of argv; PETSc's stay (argv compacted) */
static int parse(const memshell_problem *p, int *argc, char **argv, Cli *c) {
  int out = 1;
  for (int i = 1; i < *argc; i++) {
    const char *a = argv[i];
    const char *val = i + 1 < *argc ? argv[i + 1] : NULL;
#define NEEDS()                                                                \
  do {                                                                         \
    if (!val)                                                                  \
      return bad(p, "%s needs an argument", a);                                \
    i++;                                                                       \
  } while (0)
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      usage(p, stdout);
      return 1;
    } else if (!strcmp(a, "-q") || !strcmp(a, "--quiet")) {
      c->quiet = 1;
    } else if (!strcmp(a, "--set")) {
      NEEDS();
      if (c->n_set == 64)
        return bad(p, "too many --set (at most %s)", "64");
      c->set[c->n_set++] = val;
    } else if (!strcmp(a, "--sweep")) {
      NEEDS();
      c->sweep = val;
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
    } else if (!strcmp(a, "--csv")) {
      NEEDS();
      c->csv = val;
    } else if (!strcmp(a, "--vtk")) {
      NEEDS();
      c->vtk = val;
    } else if (a[0] == '-' && a[1] == '-') {
      return bad(p, "unknown option '%s' (valid: --set, --sweep, --mesh, "
                 "--degree, --updates, --csv, --vtk, -q, --help; PETSc "
                 "options take one dash)", a);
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

static void csv_row(FILE *fp, const memshell_problem *p, ms_shell *s,
                    const double *par, double *R, int its) {
  double lo, hi, mean, E;
  ms_radius(s, &lo, &hi, &mean);
  ms_residual(s, NULL, R, &E);
  for (int i = 0; i < p->n_param; i++)
    fprintf(fp, "%.10g,", par[i]);
  fprintf(fp, "%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%d", mean, lo, hi,
          ms_ring_sum(s, R, MEMSHELL_RING_OUTER, 2),
          -ms_ring_sum(s, R, MEMSHELL_RING_INNER, 2), E, its);
  ms_csv_extra(s, fp, 0); /* the spec's unknowns and outputs (sh1) */
  fputs("\n", fp);
}

int ms_main(const memshell_problem *p, int argc, char **argv) {
  Cli c = {.updates = 40};
  int rc = parse(p, &argc, argv, &c);
  if (rc)
    return rc == 1 ? 0 : rc;
  if (PetscInitialize(&argc, &argv, NULL, NULL)) {
    fprintf(stderr, "%s: error: PETSc did not initialize\n", p->name);
    return 1;
  }
  ms_options o = {.degree = c.degree, .n_elem = {c.ne[0], c.ne[1]},
                  .ref_updates = c.updates, .verbose = !c.quiet};
  ms_shell *s = NULL;
  double *R = NULL;
  FILE *fp = NULL;
  rc = 1;
  if (ms_create(p, NULL, &o, &s)) {
    fprintf(stderr, "%s: error: %s\n", p->name, s ? ms_message(s) : "out of memory");
    goto done;
  }
  for (int i = 0; i < c.n_set; i++)
    if ((rc = set_param(p, s, c.set[i])) != 0)
      goto done;
  rc = 1;
  int isw = -1, nsw = 0;
  double a = 0, b = 0;
  if (c.sweep) {
    char name[128];
    const char *eq = strchr(c.sweep, '=');
    if (!eq || (size_t)(eq - c.sweep) >= sizeof name ||
        sscanf(eq + 1, "%lf:%lf:%d", &a, &b, &nsw) != 3 || nsw < 1) {
      rc = bad(p, "--sweep %s: give NAME=FROM:TO:STEPS", c.sweep);
      goto done;
    }
    memcpy(name, c.sweep, (size_t)(eq - c.sweep));
    name[eq - c.sweep] = 0;
    if ((isw = ms_param_index(s, name)) < 0) {
      rc = bad(p, "--sweep: no parameter '%s' (see the list below)", name);
      goto done;
    }
  }
  fp = !c.csv || !strcmp(c.csv, "-") ? stdout : fopen(c.csv, "w");
  if (!fp) {
    fprintf(stderr, "%s: error: cannot write %s: %s\n", p->name, c.csv,
            strerror(errno));
    goto done;
  }
  R = calloc((size_t)ms_ndof(s), sizeof *R);
  if (!R)
    goto done;
  for (int i = 0; i < p->n_param; i++)
    fprintf(fp, "%s,", p->params[i].name);
  fputs("radius_nm,radius_min_nm,radius_max_nm,F_axial_pN,F_axial_inner_pN,"
        "energy,newton_its", fp);
  ms_csv_extra(s, fp, 1); /* the spec's unknowns and outputs (sh1) */
  fputs("\n", fp);
  int nstep = isw >= 0 ? nsw + 1 : 1;
  char **files = calloc((size_t)nstep, sizeof *files);
  double *steps = calloc((size_t)nstep, sizeof *steps);
  if (!files || !steps) {
    free(files);
    free(steps);
    goto done;
  }
  int k;
  for (k = 0; k < nstep; k++) {
    if (isw >= 0) {
      steps[k] = a + (b - a) * k / nsw;
      ms_set_param(s, isw, steps[k]);
    }
    int its = 0;
    if (ms_solve(s, &its)) {
      fprintf(stderr, "%s: error: step %d%s%s: %s\n", p->name, k,
              isw >= 0 ? " of the sweep in " : "",
              isw >= 0 ? p->params[isw].name : "", ms_message(s));
      break;
    }
    csv_row(fp, p, s, ms_params(s), R, its);
    if (c.vtk) {
      char path[4096];
      snprintf(path, sizeof path, isw >= 0 ? "%s_%d.vts" : "%s.vts", c.vtk, k);
      const char *base = strrchr(path, '/');
      files[k] = strdup(base ? base + 1 : path);
      if (!files[k] || ms_write_vts(s, path, 4)) {
        fprintf(stderr, "%s: error: %s\n", p->name, ms_message(s));
        break;
      }
    }
  }
  if (k == nstep && c.vtk && isw >= 0) {
    char path[4096], msg[512];
    snprintf(path, sizeof path, "%s.pvd", c.vtk);
    if (ms_write_pvd(path, nstep, (const char *const *)files, steps, msg,
                     sizeof msg))
      fprintf(stderr, "%s: error: %s\n", p->name, msg);
    else
      rc = 0;
  } else if (k == nstep) {
    rc = 0;
  }
  for (int i = 0; i < nstep; i++)
    free(files[i]);
  free(files);
  free(steps);
done:
  if (fp && fp != stdout && fclose(fp) != 0 && rc == 0) {
    fprintf(stderr, "%s: error: writing %s failed\n", p->name, c.csv);
    rc = 1;
  }
  free(R);
  ms_destroy(s);
  PetscFinalize();
  return rc;
}
