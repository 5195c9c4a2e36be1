/*
 * h5slab.c -- the streamed HDF5 writer's node data in slabs (h5out.c,
 * node_put: a batch's t, tau and y are gathered and written NODE_SLAB =
 * 4096 doubles at a time, so one step's rows may be split between two
 * writes and one write may hold the end of one step and the start of
 * the next).  A hand-built run of 70 steps (a batch of 64, forced by the
 * test hook mrti_h5_set_interval, then the finish) of 3 states with 40 .. 5,900 nodes per step (up to 17,700
 * doubles of y and 5,900 rows of t, more than a slab each; the counts
 * vary so slab edges fall at every offset within a step), streamed with
 * mrti_h5_begin/append/finish.
 *
 * Asserts, exactly (the writer copies numbers): every element of
 * /steps/t, /steps/tau, /steps/y and /steps/node_offsets equals the
 * value the run was built with, and /steps/y of the one-shot file
 * (mrt_write_h5, one batch of all 70 steps) is the same.  Run in a
 * scratch directory.
 */
#define _POSIX_C_SOURCE 200809L
#include "memrt.h"
#include "outfile.h"

#include <hdf5.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int fails;
#define CHECK(c)                                                              \
  do {                                                                        \
    if (!(c)) {                                                               \
      fprintf(stderr, "h5slab.c:%d: FAIL %s\n", __LINE__, #c);                \
      fails++;                                                                \
    }                                                                         \
  } while (0)

#define S 70
#define NS 3

static int nodes_of(int i) { return 40 + (977 * i) % 5861; }
static double tv(int i, int r) { return 1e4 * i + r; }
static double tauv(int i, int r) { return (double)r / (nodes_of(i) - 1); }
static double yv(int i, int r, int j) { return 1e6 * i + 10.0 * r + j; }

/* A dataset as doubles (malloc()ed) and its element count, or -1. */
static long read_all(hid_t f, const char *path, double **v) {
  *v = NULL;
  hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
  if (d < 0)
    return -1;
  hid_t s = H5Dget_space(d);
  long n = (long)H5Sget_simple_extent_npoints(s);
  *v = malloc(sizeof **v * (size_t)(n > 0 ? n : 1));
  herr_t rc = n > 0 ? H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL,
                              H5P_DEFAULT, *v)
                    : 0;
  H5Sclose(s);
  H5Dclose(d);
  return rc < 0 ? -1 : n;
}

static const mrt_name st[NS] = {
    {"u", "", "", 0}, {"v", "", "", 0}, {"w", "", "", 0}};
static const mrt_name pa[1] = {{"p", "", "", 0}};
static const mrt_output_info ou[1] = {{{"o", "", "", 0}, -1, -1}};
static const mrt_phase_info ph[1] = {{"only", 0, 40, 0.0}};
static const double pdef[1] = {1.0};

int main(void) {
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  mrti_h5_init();
  mrt_problem P;
  memset(&P, 0, sizeof P);
  P.abi_version = MRT_ABI_VERSION;
  P.name = "slab";
  P.indep = "x";
  P.n_state = NS;
  P.n_param = 1;
  P.n_output = 1;
  P.n_phase = 1;
  P.states = st;
  P.params = pa;
  P.outputs = ou;
  P.phases = ph;
  P.param_default = pdef;
  P.sweep_param = 0;

  static mrt_step steps[S];
  static double par[S][1], out[S][1];
  static int off[S][2];
  long rows = 0;
  int split = 0; /* steps with more rows than a slab of y holds */
  for (int i = 0; i < S; i++) {
    int m = nodes_of(i);
    mrt_solution *s = &steps[i].sol;
    double *t = malloc(sizeof *t * (size_t)m);
    double *tau = malloc(sizeof *tau * (size_t)m);
    double *y = malloc(sizeof *y * (size_t)m * NS);
    if (!t || !tau || !y)
      return 1;
    for (int r = 0; r < m; r++) {
      t[r] = tv(i, r);
      tau[r] = tauv(i, r);
      for (int j = 0; j < NS; j++)
        y[(size_t)r * NS + j] = yv(i, r, j);
    }
    s->n_state = NS;
    s->n_phase = 1;
    s->n_output = 1;
    s->n_total = m;
    off[i][0] = 0;
    off[i][1] = m;
    s->off = off[i];
    s->t = t;
    s->tau = tau;
    s->y = y;
    out[i][0] = i;
    s->out = out[i];
    s->stats.nodes = m;
    par[i][0] = 1.0 + i;
    steps[i].par = par[i];
    steps[i].value = 1.0 + i;
    rows += m;
    split += m * NS > 4096;
  }
  CHECK(split > 10);
  mrt_run run;
  memset(&run, 0, sizeof run);
  run.P = &P;
  run.sweep.param = 0;
  run.sweep.from = 1;
  run.sweep.to = S;
  run.sweep.steps = S - 1;
  run.planned = S;
  run.failed_step = -1;
  run.steps = steps;
  run.cap = S;

  mrt_report rep;
  run.n_steps = 0;
  mrti_h5 *h = mrti_h5_begin(&run, NULL, "slab.h5", &rep);
  CHECK(h != NULL);
  if (!h)
    return 1;
  for (int ns = 1; ns <= S; ns++) {
    run.n_steps = ns;
    /* a batch of the first 64 steps, the rest in the finish (so the
     * finish's slabs start inside the datasets, not at row 0) */
    mrti_h5_set_interval(h, ns == 64 ? 0.0 : 1e9);
    CHECK(mrti_h5_append(h, &run, run.n_steps, &rep) == MRT_OK);
  }
  CHECK(mrti_h5_finish(h, &run, &rep) == MRT_OK);
  CHECK(mrt_write_h5(&run, NULL, "oneshot.h5", &rep) == MRT_OK);

  hid_t f = H5Fopen("slab.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t g = H5Fopen("oneshot.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
  CHECK(f >= 0 && g >= 0);
  if (f < 0 || g < 0)
    return 1;
  double *y, *t, *tau, *no, *y1;
  CHECK(read_all(f, "/steps/y", &y) == rows * NS);
  CHECK(read_all(f, "/steps/t", &t) == rows);
  CHECK(read_all(f, "/steps/tau", &tau) == rows);
  CHECK(read_all(f, "/steps/node_offsets", &no) == S + 1);
  CHECK(read_all(g, "/steps/y", &y1) == rows * NS);
  long bad = 0, k = 0;
  for (int i = 0; y && t && tau && i < S; i++)
    for (int r = 0; r < nodes_of(i); r++, k++) {
      bad += t[k] != tv(i, r);
      bad += tau[k] != tauv(i, r);
      for (int j = 0; j < NS; j++)
        bad += y[k * NS + j] != yv(i, r, j);
    }
  CHECK(bad == 0);
  if (bad)
    fprintf(stderr, "h5slab: %ld node values differ\n", bad);
  long o = 0;
  for (int i = 0; no && i <= S; i++) {
    CHECK(no[i] == (double)o);
    if (i < S)
      o += nodes_of(i);
  }
  CHECK(y && y1 && memcmp(y, y1, sizeof *y * (size_t)(rows * NS)) == 0);
  free(y);
  free(t);
  free(tau);
  free(no);
  free(y1);
  H5Fclose(f);
  H5Fclose(g);
  for (int i = 0; i < S; i++) {
    free(steps[i].sol.t);
    free(steps[i].sol.tau);
    free(steps[i].sol.y);
  }
  printf("%s\n", fails ? "FAIL" : "PASS");
  return fails ? 1 : 0;
}
