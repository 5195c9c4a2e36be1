/*
 * writers.c -- mrt_write_h5 / mrt_write_csv / mrt_print_table on runs
 * built by hand (no solver), for what the command line tests cannot reach:
 * empty name tables (no parameters, unknowns or outputs), an existing file
 * that must survive a failed write and be replaced by a good one, quoting
 * of odd CSV headers, the table's failure line, and no HDF5 handle left
 * open anywhere after a write.  Run in a scratch directory (ctest sets it).
 */
#define _POSIX_C_SOURCE 200809L
#include "memrt.h"

#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int fails;
#define CHECK(c)                                                              \
  do {                                                                        \
    if (!(c)) {                                                               \
      fprintf(stderr, "writers.c:%d: FAIL %s\n", __LINE__, #c);               \
      fails++;                                                                \
    }                                                                         \
  } while (0)

static long npoints(hid_t f, const char *path) {
  hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
  if (d < 0)
    return -1;
  hid_t s = H5Dget_space(d);
  long n = (long)H5Sget_simple_extent_npoints(s);
  H5Sclose(s);
  H5Dclose(d);
  return n;
}

/* A dataset of at most n values as doubles; its element count or -1. */
static long read_dbl(hid_t f, const char *path, double *v, long n) {
  long k = npoints(f, path);
  if (k < 0 || k > n)
    return -1;
  hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
  herr_t rc = k > 0 ? H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL,
                              H5P_DEFAULT, v)
                    : 0;
  H5Dclose(d);
  return rc < 0 ? -1 : k;
}

/* Rank and dimensions of a dataset (-1 when missing). */
static int dims(hid_t f, const char *path, hsize_t d[2]) {
  hid_t ds = H5Dopen2(f, path, H5P_DEFAULT);
  if (ds < 0)
    return -1;
  hid_t s = H5Dget_space(ds);
  d[0] = d[1] = 0;
  int r = H5Sget_simple_extent_ndims(s) <= 2 ? H5Sget_simple_extent_dims(s, d, NULL) : -1;
  H5Sclose(s);
  H5Dclose(ds);
  return r;
}

static int file_is(const char *path, const char *text) {
  char buf[256] = "";
  FILE *fp = fopen(path, "r");
  if (!fp)
    return 0;
  size_t n = fread(buf, 1, sizeof buf - 1, fp);
  buf[n] = 0;
  fclose(fp);
  return strcmp(buf, text) == 0;
}

/* No "*.tmp.*" file in the working directory. */
static int no_temps(void) {
  FILE *p = popen("ls -a | grep -c -e '[.]tmp[.]' -e '^[.]memrt-'", "r");
  int count = -1;
  if (p) {
    if (fscanf(p, "%d", &count) != 1)
      count = -1;
    pclose(p);
  }
  return count == 0;
}

static const mrt_name st1[] = {{"u", "m", "a state", 0}};
static const mrt_phase_info ph1[] = {{"only", 0, 3, 0.0}};

int main(void) {
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  /* a problem with one state and nothing else */
  mrt_problem P;
  memset(&P, 0, sizeof P);
  P.abi_version = MRT_ABI_VERSION;
  P.name = "bare";
  P.indep = "x";
  P.n_state = 1;
  P.n_phase = 1;
  P.states = st1;
  P.phases = ph1;
  P.sweep_param = -1;

  int off[2] = {0, 3};
  double tau[3] = {0, 0.5, 1}, t[3] = {0, 1, 2}, y[3] = {1, 2, 3};
  mrt_step steps[2];
  memset(steps, 0, sizeof steps);
  for (int i = 0; i < 2; i++) {
    mrt_solution *s = &steps[i].sol;
    s->n_state = 1;
    s->n_phase = 1;
    s->n_total = 3;
    s->off = off;
    s->tau = tau;
    s->t = t;
    s->y = y;
    s->stats.nodes = 3;
    steps[i].value = i;
  }
  mrt_run run;
  memset(&run, 0, sizeof run);
  run.P = &P;
  run.sweep.param = -1;
  run.n_steps = 2;
  run.steps = steps;
  run.planned = 1;
  run.failed_step = -1;

  mrt_report rep;
  /* 1. empty tables write and read back with zero-length datasets */
  CHECK(mrt_write_h5(&run, NULL, "bare.h5", &rep) == MRT_OK);
  CHECK(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) == 0);
  hid_t f = H5Fopen("bare.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
  CHECK(f >= 0);
  if (f >= 0) {
    CHECK(npoints(f, "/parameters/name") == 0);
    CHECK(npoints(f, "/parameters/value") == 0);
    CHECK(npoints(f, "/outputs/name") == 0);
    CHECK(npoints(f, "/summary/value") == 2);
    /* layout 2: both steps' nodes stacked, empty [S x 0] tables */
    double v[8] = {0};
    hsize_t d[2];
    CHECK(read_dbl(f, "/steps/node_offsets", v, 8) == 3 && v[0] == 0 &&
          v[1] == 3 && v[2] == 6);
    CHECK(read_dbl(f, "/steps/y", v, 8) == 6 && v[0] == 1 && v[2] == 3 &&
          v[3] == 1 && v[5] == 3);
    CHECK(read_dbl(f, "/steps/t", v, 8) == 6 && v[4] == 1 && v[5] == 2);
    CHECK(dims(f, "/steps/y", d) == 2 && d[0] == 6 && d[1] == 1);
    CHECK(dims(f, "/steps/unknowns", d) == 2 && d[0] == 2 && d[1] == 0);
    CHECK(dims(f, "/steps/outputs", d) == 2 && d[0] == 2 && d[1] == 0);
    CHECK(dims(f, "/steps/par", d) == 2 && d[0] == 2 && d[1] == 0);
    CHECK(read_dbl(f, "/steps/value", v, 8) == 2 && v[0] == 0 && v[1] == 1);
    CHECK(read_dbl(f, "/steps/nodes", v, 8) == 2 && v[1] == 3);
    CHECK(npoints(f, "/steps/000001") == -1);
    H5Fclose(f);
  }

  /* 2. a failing write leaves an existing file untouched, no temporary */
  FILE *fp = fopen("keep.h5", "w");
  fputs("old", fp);
  fclose(fp);
  static const mrt_output_info clash[] = {{{"value", "", "", 0}, -1, -1}};
  double outv[1] = {1};
  P.n_output = 1;
  P.outputs = clash;
  steps[0].sol.out = steps[1].sol.out = outv;
  steps[0].sol.n_output = steps[1].sol.n_output = 1;
  CHECK(mrt_write_h5(&run, NULL, "keep.h5", &rep) == MRT_EIO);
  CHECK(strstr(rep.message, "'value'") != NULL);
  CHECK(file_is("keep.h5", "old"));
  CHECK(no_temps());

  /* 3. ... and a good write replaces it */
  static const mrt_output_info good[] = {
      {{"w", "N, per m", "odd unit", 0}, -1, -1}};
  P.outputs = good;
  CHECK(mrt_write_h5(&run, NULL, "keep.h5", &rep) == MRT_OK);
  CHECK(!file_is("keep.h5", "old"));
  f = H5Fopen("keep.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
  CHECK(f >= 0);
  if (f >= 0) {
    CHECK(npoints(f, "/summary/w") == 2);
    H5Fclose(f);
  }
  CHECK(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) == 0);

  /* 4. CSV: a single solve has a "step" column; a unit with a comma is
   * quoted; a missing directory is an error naming the file */
  CHECK(mrt_write_csv(&run, "bare.csv", &rep) == MRT_OK);
  CHECK(file_is("bare.csv", "step,\"w [N, per m]\"\n0,1\n1,1\n"));
  CHECK(mrt_write_csv(&run, "no/such/dir/x.csv", &rep) == MRT_EIO);
  CHECK(strstr(rep.message, "no/such/dir/x.csv") != NULL);
  CHECK(no_temps());

  /* 5. the table: header names, '-' for a single solve's value, and the
   * stop line only when the run failed */
  char buf[2048];
  FILE *mem = fmemopen(buf, sizeof buf, "w");
  mrt_print_table(&run, mem);
  fclose(mem);
  CHECK(strstr(buf, "step") && strstr(buf, " w ") && strstr(buf, "nodes"));
  CHECK(strstr(buf, "stopped") == NULL);
  run.rep.status = MRT_ENOCONV;
  snprintf(run.rep.message, sizeof run.rep.message, "Newton gave up");
  mem = fmemopen(buf, sizeof buf, "w");
  mrt_print_table(&run, mem);
  fclose(mem);
  CHECK(strstr(buf, "stopped") && strstr(buf, "Newton gave up"));

  /* 6. a continuation (issue 8 contract with cont.c): CSV columns branch
   * and event, per-step branch/event/arclength, an /events table */
  static const mrt_name pa1[] = {{"lam", "pN", "load", 0}};
  static const double pd1[] = {0.5};
  double parv[1] = {0.5};
  P.n_param = 1;
  P.params = pa1;
  P.param_default = pd1;
  mrt_step cs[3];
  memset(cs, 0, sizeof cs);
  double outc[3] = {10, 20, 30};
  for (int i = 0; i < 3; i++) {
    cs[i] = steps[0];
    cs[i].sol.out = &outc[i];
    cs[i].par = parv;
    cs[i].value = 0.5 + i;
    cs[i].branch = i > 0;
    cs[i].arclength = 2.0 * i;
    cs[i].event_output = -1;
  }
  cs[1].event = MRT_EV_FOLD;
  cs[2].event = MRT_EV_END;
  mrt_run cr = run;
  cr.rep.status = MRT_OK;
  cr.rep.message[0] = 0;
  cr.is_cont = 1;
  cr.cont.param = 0;
  cr.cont.from = 0.5;
  cr.cont.to = 2.5;
  cr.n_steps = 3;
  cr.steps = cs;
  CHECK(mrt_write_csv(&cr, "cont.csv", &rep) == MRT_OK);
  CHECK(file_is("cont.csv", "lam [pN],\"w [N, per m]\",branch,event\n"
                            "0.5,10,0,\n1.5,20,1,fold\n2.5,30,1,end\n"));
  CHECK(mrt_write_h5(&cr, NULL, "cont.h5", &rep) == MRT_OK);
  f = H5Fopen("cont.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
  CHECK(f >= 0);
  if (f >= 0) {
    CHECK(npoints(f, "/summary/branch") == 3);
    CHECK(npoints(f, "/summary/event") == 3);
    CHECK(npoints(f, "/summary/arclength") == 3);
    CHECK(npoints(f, "/events/kind") == 2);
    CHECK(npoints(f, "/events/outputs") == 2);
    int pt[2] = {-1, -1}, kind[2] = {-1, -1};
    hid_t d = H5Dopen2(f, "/events/point", H5P_DEFAULT);
    CHECK(d >= 0 && H5Dread(d, H5T_NATIVE_INT, H5S_ALL, H5S_ALL,
                            H5P_DEFAULT, pt) >= 0);
    if (d >= 0)
      H5Dclose(d);
    d = H5Dopen2(f, "/events/kind", H5P_DEFAULT);
    CHECK(d >= 0 && H5Dread(d, H5T_NATIVE_INT, H5S_ALL, H5S_ALL,
                            H5P_DEFAULT, kind) >= 0);
    if (d >= 0)
      H5Dclose(d);
    CHECK(pt[0] == 1 && pt[1] == 2);
    CHECK(kind[0] == MRT_EV_FOLD && kind[1] == MRT_EV_END);
    double arc[4] = {-1, -1, -1, -1}, br[4] = {-1, -1, -1, -1};
    CHECK(read_dbl(f, "/steps/arclength", arc, 4) == 3 && arc[2] == 4.0);
    CHECK(read_dbl(f, "/steps/branch", br, 4) == 3 && br[0] == 0 &&
          br[2] == 1);
    CHECK(read_dbl(f, "/steps/event_kind", br, 4) == 3 &&
          br[1] == MRT_EV_FOLD && br[2] == MRT_EV_END);
    char *ev[3] = {NULL, NULL, NULL};
    hid_t st = H5Tcopy(H5T_C_S1);
    H5Tset_size(st, H5T_VARIABLE);
    H5Tset_cset(st, H5T_CSET_UTF8);
    d = H5Dopen2(f, "/steps/event", H5P_DEFAULT);
    CHECK(npoints(f, "/steps/event") == 3 && d >= 0 &&
          H5Dread(d, st, H5S_ALL, H5S_ALL, H5P_DEFAULT, ev) >= 0);
    CHECK(ev[0] && ev[1] && ev[2] && !strcmp(ev[0], "") &&
          !strcmp(ev[1], "fold") && !strcmp(ev[2], "end"));
    for (int i = 0; i < 3; i++)
      H5free_memory(ev[i]);
    if (d >= 0)
      H5Dclose(d);
    H5Tclose(st);
    H5Fclose(f);
  }
  CHECK(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) == 0);
  CHECK(no_temps());

  if (fails)
    return 1;
  printf("writers: all checks passed\n");
  return 0;
}
