/*
 * h5check.c -- reads back what the lin test program (linprob.c) wrote and
 * compares it with the closed form, with the HDF5 C API and plain stdio,
 * so the test does not trust the writer's own code to read its output.
 *
 *   h5check h5 FILE ok   FROM TO STEPS        every step converged
 *   h5check h5 FILE fail FROM TO STEPS CAP K  planned step K failed, so
 *                                             exactly steps 0..K-1 are kept
 *   h5check csv FILE FROM TO STEPS [K]        CSV of (the first K) steps
 *   h5check steps FILE MIN                   /sweep@converged >= MIN (a
 *                                             quick look at a running
 *                                             file, which is swapped out
 *                                             and written every batch)
 *   h5check hold FILE SECONDS                open FILE (HDF5's default file
 *                                             locking) and keep it open
 *                                             SECONDS, as a reader of a
 *                                             running file would
 *   h5check same A B [loose]                 A and B hold the same objects,
 *                                             shapes, types, attributes
 *                                             and values (h5walk.h; loose:
 *                                             times not compared), and
 *                                             B's /steps/t is contiguous
 *                                             (the one-pass file) and A's
 *                                             chunked (streamed) when
 *                                             `layouts` is added
 *   h5check part FILE STATUS MIN             an interrupted or killed run:
 *                                             @status is STATUS, at least
 *                                             MIN steps, each step right,
 *                                             summary == /steps == converged
 *
 * Truths, k = sqrt(p): y = sin(k t)/sin k, slope = s = k/sin k,
 * zend = k cos k/sin k, area = (1 - cos k)/(k sin k).  The program solves
 * with rtol 1e-6, atol 1e-9 (linprob.c); the error allowed below equals
 * that rtol (measured: about 3e-8, so a wrong value, a mixed-up column or
 * a shifted step fails by orders of magnitude, while solver noise passes).
 * Exit 0 when every check passes, 1 with a message on the first failure.
 */
#include <hdf5.h>

#include "h5walk.h"
#include "memrt.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define TOL 1e-6 /* error allowed against the truth, relative to 1+|truth| */

static int fails;

static void fail(const char *what, double got, double want) {
  fprintf(stderr, "h5check: FAIL %s: got %.12g, want %.12g\n", what, got,
          want);
  fails++;
}

static double max_err; /* largest |got - want| / (1 + |want|) seen */

static void check_close(const char *what, double got, double want) {
  double e = fabs(got - want) / (1 + fabs(want));
  if (e > max_err)
    max_err = e;
  if (!(e <= TOL))
    fail(what, got, want);
}

static void truth(double p, double *slope, double *area, double *zend) {
  double k = sqrt(p);
  *slope = k / sin(k);
  *area = (1 - cos(k)) / (k * sin(k));
  *zend = k * cos(k) / sin(k);
}

static hid_t strtype(void) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8); /* as documented in docs/output.md */
  return t;
}

/* Scalar string attribute of loc (object path obj); caller frees. */
static char *attr_str(hid_t f, const char *obj, const char *name) {
  hid_t a = H5Aopen_by_name(f, obj, name, H5P_DEFAULT, H5P_DEFAULT);
  if (a < 0) {
    fprintf(stderr, "h5check: FAIL missing attribute %s@%s\n", obj, name);
    fails++;
    return strdup("");
  }
  hid_t t = strtype();
  char *s = NULL;
  H5Aread(a, t, &s);
  char *r = strdup(s ? s : "");
  H5free_memory(s);
  H5Tclose(t);
  H5Aclose(a);
  return r;
}

static double attr_num(hid_t f, const char *obj, const char *name) {
  double v = NAN;
  hid_t a = H5Aopen_by_name(f, obj, name, H5P_DEFAULT, H5P_DEFAULT);
  if (a < 0 || H5Aread(a, H5T_NATIVE_DOUBLE, &v) < 0) {
    fprintf(stderr, "h5check: FAIL missing attribute %s@%s\n", obj, name);
    fails++;
  }
  if (a >= 0)
    H5Aclose(a);
  return v;
}

static void expect_str(hid_t f, const char *obj, const char *name,
                       const char *want) {
  char *s = attr_str(f, obj, name);
  if (want ? strcmp(s, want) != 0 : !*s) {
    fprintf(stderr, "h5check: FAIL %s@%s = '%s', want '%s'\n", obj, name, s,
            want ? want : "(non-empty)");
    fails++;
  }
  free(s);
}

/* 1-D or 2-D double dataset; returns element count, *out malloc()ed. */
static long read_dbl(hid_t f, const char *path, double **out) {
  *out = NULL;
  hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
  if (d < 0) {
    fprintf(stderr, "h5check: FAIL missing dataset %s\n", path);
    fails++;
    return -1;
  }
  hid_t sp = H5Dget_space(d);
  hssize_t n = H5Sget_simple_extent_npoints(sp);
  *out = malloc(sizeof(double) * (size_t)(n > 0 ? n : 1));
  if (n > 0)
    H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, *out);
  H5Sclose(sp);
  H5Dclose(d);
  return (long)n;
}

/* String-array dataset or attribute (attr != NULL) must equal want[]. */
static void expect_strs(hid_t f, const char *path, const char *attr,
                        const char *const *want, int n) {
  hid_t o = attr ? H5Aopen_by_name(f, path, attr, H5P_DEFAULT, H5P_DEFAULT)
                 : H5Dopen2(f, path, H5P_DEFAULT);
  if (o < 0) {
    fprintf(stderr, "h5check: FAIL missing %s%s%s\n", path, attr ? "@" : "",
            attr ? attr : "");
    fails++;
    return;
  }
  hid_t sp = attr ? H5Aget_space(o) : H5Dget_space(o);
  hid_t t = strtype();
  char *v[16] = {0};
  if (H5Sget_simple_extent_npoints(sp) != n || n > 16) {
    fprintf(stderr, "h5check: FAIL %s%s%s has %ld entries, want %d\n", path,
            attr ? "@" : "", attr ? attr : "",
            (long)H5Sget_simple_extent_npoints(sp), n);
    fails++;
  } else {
    if (attr)
      H5Aread(o, t, v);
    else
      H5Dread(o, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    for (int i = 0; i < n; i++) {
      if (!v[i] || strcmp(v[i], want[i]) != 0) {
        fprintf(stderr, "h5check: FAIL %s%s%s[%d] = '%s', want '%s'\n", path,
                attr ? "@" : "", attr ? attr : "", i, v[i] ? v[i] : "(null)",
                want[i]);
        fails++;
      }
      H5free_memory(v[i]);
    }
  }
  H5Tclose(t);
  H5Sclose(sp);
  if (attr)
    H5Aclose(o);
  else
    H5Dclose(o);
}

static const char *const state_names[] = {"y", "z"};
static const char *const param_names[] = {"p", "cap"};
static const char *const output_names[] = {"slope", "area", "zend", "s_out"};

/* /steps (layout 2, docs/output.md): node data stacked over the steps,
 * per-step rows and columns; read whole, checked for consistency. */
static const char *const step_cols[] = {
    "value",     "halvings", "newton_iters", "mesh_passes",  "jac_evals",
    "rhs_evals", "nodes",    "max_residual", "det_sign",     "seconds"};
#define NCOL 10
typedef struct stepdata {
  long S, T;
  double *off, *t, *tau, *y, *u, *o, *par, *po, *col[NCOL];
} stepdata;

static void steps_free(stepdata *st) {
  free(st->off);
  free(st->t);
  free(st->tau);
  free(st->y);
  free(st->u);
  free(st->o);
  free(st->par);
  free(st->po);
  for (int c = 0; c < NCOL; c++)
    free(st->col[c]);
}

/* Reads /steps; S = number of steps, or -1 when the datasets disagree. */
static long steps_read(hid_t f, stepdata *st) {
  memset(st, 0, sizeof *st);
  if (attr_num(f, "/", "layout_version") != 2)
    fail("layout_version", attr_num(f, "/", "layout_version"), 2);
  long no = read_dbl(f, "/steps/node_offsets", &st->off);
  long S = no - 1, T = read_dbl(f, "/steps/t", &st->t);
  st->S = S;
  st->T = T;
  int ok = no >= 1 && st->off[0] == 0 && st->off[S] == (double)T;
  for (long i = 0; ok && i < S; i++)
    ok = st->off[i + 1] >= st->off[i] + 2;
  if (!ok)
    fail("node_offsets: 0, increasing, ending at len(t)", no >= 1 ? st->off[S] : -1, (double)T);
  ok = ok && read_dbl(f, "/steps/tau", &st->tau) == T &&
       read_dbl(f, "/steps/y", &st->y) == 2 * T &&
       read_dbl(f, "/steps/unknowns", &st->u) == S &&
       read_dbl(f, "/steps/outputs", &st->o) == 4 * S &&
       read_dbl(f, "/steps/par", &st->par) == 2 * S &&
       read_dbl(f, "/steps/phase_offsets", &st->po) == 2 * S;
  for (int c = 0; ok && c < NCOL; c++) {
    char path[64];
    snprintf(path, sizeof path, "/steps/%s", step_cols[c]);
    ok = read_dbl(f, path, &st->col[c]) == S;
  }
  if (!ok) {
    fail("/steps dataset sizes agree with node_offsets", 0, (double)S);
    return -1;
  }
  expect_strs(f, "/steps/y", "names", state_names, 2);
  expect_strs(f, "/steps/outputs", "names", output_names, 4);
  expect_strs(f, "/steps/par", "names", param_names, 2);
  return S;
}

/* Step i of /steps against the closed form at its parameter p. */
static void check_step(const stepdata *st, long i, double p) {
  check_close("step value", st->col[0][i], p);
  if (!(st->col[6][i] >= 2))
    fail("step nodes", st->col[6][i], 2);
  if (!(st->col[7][i] >= 0))
    fail("step max_residual", st->col[7][i], 0);
  if (!(st->col[2][i] >= 0 && st->col[9][i] >= 0))
    fail("step newton_iters, seconds", st->col[2][i], 0);
  long a = (long)st->off[i], nt = (long)st->off[i + 1] - a;
  const double *t = st->t + a, *y = st->y + 2 * a;
  const double *u = st->u + i, *o = st->o + 4 * i, *par = st->par + 2 * i;
  const double *off = st->po + 2 * i;
  double k = sqrt(p), sl, ar, ze;
  truth(p, &sl, &ar, &ze);
  check_close("first t", t[0], 0);
  check_close("last t", t[nt - 1], 1);
  check_close("phase_offsets[0]", off[0], 0);
  check_close("phase_offsets[1]", off[1], (double)nt);
  check_close("first tau", st->tau[a], 0);
  check_close("last tau", st->tau[a + nt - 1], 1);
  for (long j = 0; j < nt; j++) {
    check_close("y(t)", y[2 * j], sin(k * t[j]) / sin(k));
    check_close("z(t)", y[2 * j + 1], k * cos(k * t[j]) / sin(k));
  }
  check_close("unknown s", u[0], sl);
  check_close("step output slope", o[0], sl);
  check_close("step output area", o[1], ar);
  check_close("step output zend", o[2], ze);
  check_close("step par p", par[0], p);
}

static int check_h5(const char *file, int ok, double from, double to,
                    int steps, double cap, int kfail) {
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  hid_t f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) {
    fprintf(stderr, "h5check: FAIL cannot open %s\n", file);
    return 1;
  }
  expect_str(f, "/", "problem", "lin");
  expect_str(f, "/", "spec_hash", "0123456789abcdef");
  expect_str(f, "/", "runtime_version", NULL);
  expect_str(f, "/", "created", NULL);
  expect_str(f, "/", "independent_variable", "t");
  if (attr_num(f, "/", "abi_version") != MRT_ABI_VERSION)
    fail("abi_version", attr_num(f, "/", "abi_version"), MRT_ABI_VERSION);
  expect_str(f, "/", "status", NULL);
  double code = attr_num(f, "/", "status_code");
  if ((code == 0) != ok)
    fail(ok ? "status_code (want 0)" : "status_code (want nonzero)", code,
         ok ? 0 : 1);
  if (!ok)
    expect_str(f, "/", "message", NULL);

  hid_t d = H5Dopen2(f, "/spec/source", H5P_DEFAULT);
  if (d < 0)
    fail("/spec/source exists", 0, 1);
  else
    H5Dclose(d);
  expect_strs(f, "/parameters/name", NULL, param_names, 2);
  expect_strs(f, "/states/name", NULL, state_names, 2);
  expect_strs(f, "/outputs/name", NULL, output_names, 4);
  double *def;
  if (read_dbl(f, "/parameters/default", &def) == 2) {
    check_close("default p", def[0], 1);
    check_close("default cap", def[1], 100);
  }
  free(def);
  /* values used: p at the sweep's first value, cap as set (default 100);
   * all NaN when nothing converged */
  double *used;
  if (read_dbl(f, "/parameters/value", &used) == 2) {
    if (!ok && kfail == 0) {
      if (!isnan(used[0]) || !isnan(used[1]))
        fail("parameters/value NaN without a converged step", used[0], NAN);
    } else {
      check_close("value used for p", used[0], from);
      check_close("value used for cap", used[1], ok ? 100 : cap);
    }
  }
  free(used);

  expect_str(f, "/sweep", "parameter", "p");
  check_close("sweep from", attr_num(f, "/sweep", "from"), from);
  check_close("sweep to", attr_num(f, "/sweep", "to"), to);
  check_close("sweep steps", attr_num(f, "/sweep", "steps"), steps);
  check_close("sweep planned", attr_num(f, "/sweep", "planned"), steps + 1);
  double nconv = attr_num(f, "/sweep", "converged");
  double fstep = attr_num(f, "/sweep", "failed_step");
  check_close("failed_step", fstep, ok ? -1 : kfail);
  if (!(attr_num(f, "/solver", "rtol") > 0))
    fail("/solver@rtol", attr_num(f, "/solver", "rtol"), 1e-6);

  double *val, *col[4];
  long nv = read_dbl(f, "/summary/value", &val);
  for (int o = 0; o < 4; o++) {
    char path[64];
    snprintf(path, sizeof path, "/summary/%s", output_names[o]);
    if (read_dbl(f, path, &col[o]) != nv)
      fail("summary column length", 0, (double)nv);
  }
  expect_str(f, "/summary/slope", "unit", "1/um");
  if (nv != (long)nconv)
    fail("summary rows == converged", (double)nv, nconv);
  stepdata st;
  long S = steps_read(f, &st);
  if ((double)S != nconv)
    fail("number of steps in /steps", (double)S, nconv);

  double h = (to - from) / steps;
  /* Only planned values are kept (halved intermediate values are not),
   * so exactly the planned values before the failing one are present. */
  int want = ok ? steps + 1 : kfail, found = 0;
  if (nv != want)
    fail("converged steps", (double)nv, want);
  if (!ok)
    check_close("failed_value", attr_num(f, "/sweep", "failed_value"),
                from + kfail * h);
  for (long i = 0; i < nv && !fails; i++) {
    double sl, ar, ze;
    truth(val[i], &sl, &ar, &ze);
    check_close("summary slope", col[0][i], sl);
    check_close("summary area", col[1][i], ar);
    check_close("summary zend", col[2][i], ze);
    check_close("summary s_out", col[3][i], sl);
    if (!ok && !(val[i] < cap))
      fail("converged value below cap", val[i], cap);
    if (found < want && fabs(val[i] - (from + found * h)) < 1e-12 * (1 + fabs(to)))
      found++;
    if (S == nv)
      check_step(&st, i, val[i]);
  }
  steps_free(&st);
  if (found != want)
    fail("planned values present", found, want);
  free(val);
  for (int o = 0; o < 4; o++)
    free(col[o]);
  H5Fclose(f);
  if (fails)
    return 1;
  printf("h5check: %s OK (%ld steps, max error vs closed form %.2e, "
         "tolerance %.0e)\n", file, nv, max_err, TOL);
  return 0;
}

static int check_csv(const char *file, double from, double to, int steps,
                     int nrows) {
  FILE *fp = fopen(file, "r");
  if (!fp) {
    fprintf(stderr, "h5check: FAIL cannot open %s\n", file);
    return 1;
  }
  char line[1024];
  const char *head = "p [1/um^2],slope [1/um],area [um^2],zend,s_out [1/um]\n";
  if (!fgets(line, sizeof line, fp) || strcmp(line, head) != 0) {
    fprintf(stderr, "h5check: FAIL CSV header '%s'\n", line);
    fails++;
  }
  int rows = 0;
  double h = (to - from) / steps;
  while (fgets(line, sizeof line, fp)) {
    double p, v[4], sl, ar, ze;
    if (sscanf(line, "%lf,%lf,%lf,%lf,%lf", &p, &v[0], &v[1], &v[2],
               &v[3]) != 5) {
      fprintf(stderr, "h5check: FAIL CSV row '%s'\n", line);
      fails++;
      break;
    }
    check_close("CSV p", p, from + rows * h);
    truth(p, &sl, &ar, &ze);
    check_close("CSV slope", v[0], sl);
    check_close("CSV area", v[1], ar);
    check_close("CSV zend", v[2], ze);
    rows++;
  }
  fclose(fp);
  if (rows != nrows)
    fail("CSV rows", rows, nrows);
  if (fails)
    return 1;
  printf("h5check: %s OK (%d rows, max error vs closed form %.2e)\n", file,
         rows, max_err);
  return 0;
}

/* A file of a run that did not finish (interrupted, or killed -9 while
 * "running"): whatever it holds must be consistent and correct. */
static int check_part(const char *file, const char *status, int min) {
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  hid_t f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) {
    fprintf(stderr, "h5check: FAIL cannot open %s\n", file);
    return 1;
  }
  expect_str(f, "/", "problem", "lin");
  expect_str(f, "/", "status", status);
  double nconv = attr_num(f, "/sweep", "converged");
  double *val = NULL;
  long nv = read_dbl(f, "/summary/value", &val);
  stepdata st;
  long S = steps_read(f, &st);
  if (nv != (long)nconv)
    fail("summary rows == converged", (double)nv, nconv);
  if ((double)S != nconv)
    fail("number of steps in /steps", (double)S, nconv);
  if (nv < min)
    fail("at least MIN steps", (double)nv, min);
  double *col = NULL;
  if (read_dbl(f, "/summary/slope", &col) != nv)
    fail("summary slope length", 0, (double)nv);
  for (long i = 0; i < nv && col && !fails; i++) {
    double sl, ar, ze;
    truth(val[i], &sl, &ar, &ze);
    check_close("summary slope", col[i], sl);
    if (S == nv)
      check_step(&st, i, val[i]);
  }
  steps_free(&st);
  free(val);
  free(col);
  H5Fclose(f);
  if (fails)
    return 1;
  printf("h5check: %s OK (%s, %ld steps)\n", file, status, nv);
  return 0;
}

/* A quick look at the file of a running writer: a full read of a file
 * with many steps takes longer than a batch (lin writes a batch of
 * thousands of steps every 0.25 s), and the file read may be swapped out
 * and written meanwhile. */
static int check_steps(const char *file, int min) {
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  hid_t f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0)
    return 1;
  double v = NAN;
  hid_t a = H5Aopen_by_name(f, "/sweep", "converged", H5P_DEFAULT,
                            H5P_DEFAULT);
  if (a >= 0) {
    H5Aread(a, H5T_NATIVE_DOUBLE, &v);
    H5Aclose(a);
  }
  H5Fclose(f);
  return v >= min ? 0 : 1;
}

/* A reader holding a running file open (with HDF5's lock, as h5py
 * does), while the writer goes on: 0 when it could open the file. */
static int hold(const char *file, double seconds) {
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  hid_t f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) {
    fprintf(stderr, "h5check: cannot open %s\n", file);
    return 1;
  }
  struct timespec ts = {(time_t)seconds,
                        (long)((seconds - (double)(time_t)seconds) * 1e9)};
  nanosleep(&ts, NULL);
  H5Fclose(f);
  return 0;
}

static int check_same(int argc, char **argv) {
  int loose = 0, layouts = 0;
  for (int i = 4; i < argc; i++) {
    loose |= !strcmp(argv[i], "loose");
    layouts |= !strcmp(argv[i], "layouts");
  }
  long n = 0, d = h5walk_same(argv[2], argv[3], loose, &n);
  if (d != 0 || n < 10) {
    fprintf(stderr, "h5check: FAIL %s and %s: %ld differences (%ld values "
                    "compared)\n", argv[2], argv[3], d, n);
    return 1;
  }
  if (layouts && (h5walk_layout(argv[2], "/steps/t") != H5D_CHUNKED ||
                  h5walk_layout(argv[3], "/steps/t") != H5D_CONTIGUOUS)) {
    fprintf(stderr, "h5check: FAIL /steps/t is not chunked in %s and "
                    "contiguous in %s\n", argv[2], argv[3]);
    return 1;
  }
  printf("h5check: %s and %s the same (%ld datasets and attributes)\n",
         argv[2], argv[3], n);
  return 0;
}

int main(int argc, char **argv) {
  if (argc >= 4 && !strcmp(argv[1], "same"))
    return check_same(argc, argv);
  if (argc >= 4 && !strcmp(argv[1], "hold"))
    return hold(argv[2], atof(argv[3]));
  if (argc >= 4 && !strcmp(argv[1], "steps"))
    return check_steps(argv[2], atoi(argv[3]));
  if (argc >= 5 && !strcmp(argv[1], "part"))
    return check_part(argv[2], argv[3], atoi(argv[4]));
  if (argc >= 7 && !strcmp(argv[1], "h5") && !strcmp(argv[3], "ok"))
    return check_h5(argv[2], 1, atof(argv[4]), atof(argv[5]), atoi(argv[6]),
                    0, -1);
  if (argc >= 9 && !strcmp(argv[1], "h5") && !strcmp(argv[3], "fail"))
    return check_h5(argv[2], 0, atof(argv[4]), atof(argv[5]), atoi(argv[6]),
                    atof(argv[7]), atoi(argv[8]));
  if (argc >= 6 && !strcmp(argv[1], "csv"))
    return check_csv(argv[2], atof(argv[3]), atof(argv[4]), atoi(argv[5]),
                     argc >= 7 ? atoi(argv[6]) : atoi(argv[5]) + 1);
  fprintf(stderr, "usage: h5check h5 FILE ok FROM TO STEPS\n"
                  "       h5check h5 FILE fail FROM TO STEPS CAP K\n"
                  "       h5check csv FILE FROM TO STEPS [ROWS]\n"
                  "       h5check steps FILE MIN\n"
                  "       h5check part FILE STATUS MIN\n"
                  "       h5check hold FILE SECONDS\n"
                  "       h5check same A B [loose] [layouts]\n");
  return 2;
}
