/*
 * h5stream.c -- the streamed HDF5 writer (mrti_h5_begin/append/finish,
 * what a command-line run uses) against the known values of a hand-built
 * run and against the one-shot writer (mrt_write_h5), on a run long enough
 * that each file of the double buffer is reopened for several batches
 * (h5out.c: one file open at a time, the file made at the first batch and
 * its twin, a copy, at the second,
 * each batch appending to a file one batch behind): 448 steps of 3..7
 * nodes, appended one at a time as a run does, in 8 batches of 1, 1, 64,
 * 1, 133, 100, 147 steps and the finish's 1 (the batch interval set by
 * the test hook mrti_h5_set_interval: 0 for an append that must write,
 * 1e9 for the others, so the batches do not depend on the clock), one
 * sweep derivative output whose values change after their steps were
 * written (as mrt_run_derivatives does at the end).
 *
 * Asserts, exactly (the writer copies numbers, so any difference is a
 * bug): after every append, a byte copy of the file at the path (what
 * kill -9 would leave) holds exactly the steps of the batches written so
 * far (/sweep@converged, /steps/node_offsets, every element of /steps/t
 * and /steps/y, /summary/plain), so a batch that loses, duplicates or
 * reorders steps, or an append that writes when no batch is due, fails;
 * after the finish, every element of /steps (t, tau, y, node_offsets, phase_offsets,
 * unknowns, outputs, par, nodes, value) and of /summary equals the value
 * the run was built with; the derivative output holds its final values in
 * /summary and /steps/outputs for every step, the first batch's included;
 * /sweep@converged is the step count; and every dataset of the streamed
 * file equals the one-shot file's byte for byte.  No HDF5 object is left
 * open, no temporary file is left behind.
 *
 * The one-pass file (a run that ends before its first batch: h5out.c
 * write_onepass): before the first batch nothing is at the path and no
 * temporary is left (what kill -9 then leaves: nothing new); the same run
 * (the sweep above, and the same steps as a continuation with events,
 * branches and arclengths) written with a batch at every append and with
 * none before the finish give files that are the same for a reader, every
 * object, shape, type, attribute and value (h5walk.h), the first with
 * chunked, the second with contiguous /steps datasets (so the test fails
 * if the one-pass file differs from the streamed one, or if either path
 * was not taken), the string datasets compact and the numbers not in
 * both; an empty run (no step converged) too.  The one-pass file's
 * hidden name: names taken beforehand (a file, a dangling symlink, a
 * symlink to a file) are left alone and the next name is used
 * (taken_names).  A write error that the free-space check does not
 * foresee (a file size limit, in a child): reported with its reason, the
 * old file at the path kept, no temporary left (write_error).  Run in a
 * scratch directory.
 */
#define _POSIX_C_SOURCE 200809L
#include "memrt.h"
#include "outfile.h"

#include "h5walk.h"

#include <errno.h>
#include <hdf5.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static int fails;
#define CHECK(c)                                                              \
  do {                                                                        \
    if (!(c)) {                                                               \
      fprintf(stderr, "h5stream.c:%d: FAIL %s\n", __LINE__, #c);              \
      fails++;                                                                \
    }                                                                         \
  } while (0)

#define S 448
/* the step counts after which an append writes a batch (the finish
 * writes the rest) */
static const int batch_end[] = {1, 2, 66, 67, 200, 300, 447};
#define N_BATCH (int)(sizeof batch_end / sizeof batch_end[0])
#define NS 2  /* states */

static int nodes_of(int i) { return 3 + i % 5; }
static double yv(int i, int r, int j) { return 1000.0 * i + 10.0 * r + j; }
static double out0(int i) { return 0.5 * i; }
static double out1_early(int i) { return -1.0 - i; }
static double out1_final(int i) { return 2.0 + 0.25 * i; }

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

/* 1 when dataset `path` has the same elements in files a and b. */
static int same(hid_t a, hid_t b, const char *path) {
  double *va, *vb;
  long na = read_all(a, path, &va), nb = read_all(b, path, &vb);
  int ok = na >= 0 && na == nb &&
           (na == 0 || memcmp(va, vb, sizeof *va * (size_t)na) == 0);
  if (!ok)
    fprintf(stderr, "h5stream: %s differs (%ld, %ld elements)\n", path, na,
            nb);
  free(va);
  free(vb);
  return ok;
}

/* The file at the path as kill -9 would leave it: its bytes copied to
 * snap.h5 (a distinct file, so HDF5 reads it from the disk and not from
 * the writer's open file) and checked to hold exactly steps 0..want-1.
 * 0 when it does. */
static int snapshot_has(int want) {
  FILE *in = fopen("stream.h5", "rb"), *out = fopen("snap.h5", "wb");
  char buf[65536];
  size_t n;
  while (in && out && (n = fread(buf, 1, sizeof buf, in)) > 0)
    fwrite(buf, 1, n, out);
  if (in)
    fclose(in);
  if (!out || fclose(out) != 0 || !in)
    return -1;
  hid_t f = H5Fopen("snap.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0)
    return -1;
  int bad = 0;
  long long conv = -1;
  hid_t a = H5Aopen_by_name(f, "/sweep", "converged", H5P_DEFAULT,
                            H5P_DEFAULT);
  if (a < 0 || H5Aread(a, H5T_NATIVE_LLONG, &conv) < 0 || conv != want)
    bad++;
  if (a >= 0)
    H5Aclose(a);
  long rows = 0;
  for (int i = 0; i < want; i++)
    rows += nodes_of(i);
  double *v;
  if (read_all(f, "/steps/node_offsets", &v) != want + 1)
    bad++;
  for (long i = 0, o = 0; !bad && v && i <= want;
       o += i < want ? nodes_of((int)i) : 0, i++)
    bad += v[i] != (double)o;
  free(v);
  if (read_all(f, "/steps/t", &v) != rows)
    bad++;
  for (int i = 0, k = 0; !bad && v && i < want; i++)
    for (int r = 0; r < nodes_of(i); r++, k++)
      bad += v[k] != i + (double)r / (nodes_of(i) - 1);
  free(v);
  if (read_all(f, "/steps/y", &v) != rows * NS)
    bad++;
  for (int i = 0, k = 0; !bad && v && i < want; i++)
    for (int r = 0; r < nodes_of(i); r++)
      for (int j = 0; j < NS; j++, k++)
        bad += v[k] != yv(i, r, j);
  free(v);
  if (read_all(f, "/summary/plain", &v) != want)
    bad++;
  for (int i = 0; !bad && v && i < want; i++)
    bad += v[i] != out0(i);
  free(v);
  H5Fclose(f);
  remove("snap.h5");
  if (bad)
    fprintf(stderr, "h5stream: the file at the path does not hold exactly "
                    "%d steps\n", want);
  return bad ? -1 : 0;
}

/* The hidden .memrt-* names in the directory, or -1. */
static int n_temps(void) {
  FILE *p = popen("ls -a | grep -c -e '^[.]memrt-'", "r");
  int count = -1;
  if (p) {
    if (fscanf(p, "%d", &count) != 1)
      count = -1;
    pclose(p);
  }
  return count;
}
static int no_temps(void) { return n_temps() == 0; }

static const mrt_name st[NS] = {{"u", "m", "first", 0}, {"v", "", "", 0}};
static const mrt_name pa[1] = {{"p", "N", "the swept one", 0}};
static const mrt_name un[1] = {{"A", "", "", 0}};
static const mrt_output_info ou[2] = {{{"plain", "", "", 0}, -1, -1},
                                      {{"slope", "", "", 0}, 0, 0}};
static const mrt_phase_info ph[1] = {{"only", 0, 5, 0.0}};
static const double pdef[1] = {1.0};

/* Stream run (n steps) to path, a batch at every append (every = 1) or
 * none before the finish; out1 (n doubles): the derivative output, early
 * values until the finish; key: the new file's name key
 * (mrti_h5_set_name_key), 0 to leave it; keep: hidden names there
 * before (and after).  0 on success. */
static int stream_to(mrt_run *run, int n, const char *path, int every,
                     double (*out)[2], uint64_t key, int keep) {
  mrt_report rep;
  remove(path);
  for (int i = 0; i < n; i++)
    out[i][1] = out1_early(i);
  run->n_steps = 0;
  mrti_h5 *h = mrti_h5_begin(run, NULL, path, &rep);
  if (!h)
    return -1;
  if (key)
    mrti_h5_set_name_key(h, key);
  int bad = 0;
  for (int ns = 1; ns <= n; ns++) {
    run->n_steps = ns;
    mrti_h5_set_interval(h, every ? 0.0 : 1e9);
    bad += mrti_h5_append(h, run, run->n_steps, &rep) != MRT_OK;
    /* before the first batch: nothing at the path, no temporary */
    if (!every && (access(path, F_OK) == 0 || n_temps() != keep)) {
      fprintf(stderr, "h5stream: a file before the first batch (%d)\n", ns);
      bad++;
    }
  }
  for (int i = 0; i < n; i++)
    out[i][1] = out1_final(i);
  if (mrti_h5_finish(h, run, &rep) != MRT_OK) {
    fprintf(stderr, "h5stream: %s\n", rep.message);
    bad++;
  }
  bad += n_temps() != keep;
  return bad ? -1 : 0;
}

/* The text of file name (the first line), or "" */
static void first_line(const char *name, char *line, int cap) {
  FILE *fp = fopen(name, "r");
  line[0] = 0;
  if (fp && !fgets(line, cap, fp))
    line[0] = 0;
  if (fp)
    fclose(fp);
}

/* The one-pass file of run (n steps) when the first three names its
 * hidden file would get (mrti_out_name at keys K, K + 1, K + 2) are
 * taken, by a file, by a symlink to a name that does not exist and by a
 * symlink to an existing file: it is written under the fourth (h5out.c
 * create_file: exclusive creates), the three are left as they were,
 * nothing is created or changed through the links, no other temporary
 * is left, and the file is the same for a reader as ref.  0 when so. */
static int taken_names(mrt_run *run, int n, double (*out)[2],
                       const char *path, const char *ref) {
  const uint64_t K = 0x5eed;
  char *nm[4];
  int bad = 0;
  for (int i = 0; i < 4; i++) {
    nm[i] = mrti_out_name(path, K + (uint64_t)i);
    bad += !nm[i];
    for (int j = 0; j < i && nm[i]; j++)
      bad += nm[j] && strcmp(nm[i], nm[j]) == 0;
  }
  FILE *fp = bad ? NULL : fopen(nm[0], "w");
  if (!fp || fputs("not HDF5\n", fp) < 0)
    bad++;
  if (fp)
    fclose(fp);
  remove("victim.h5");
  fp = fopen("victim2.h5", "w");
  if (!fp || fputs("victim\n", fp) < 0)
    bad++;
  if (fp)
    fclose(fp);
  if (bad || symlink("victim.h5", nm[1]) != 0 ||
      symlink("victim2.h5", nm[2]) != 0)
    bad++;
  if (!bad) {
    CHECK(n_temps() == 3);
    bad += stream_to(run, n, path, 0, out, K, 3) != 0;
    char line[64];
    first_line(nm[0], line, sizeof line);
    bad += strcmp(line, "not HDF5\n") != 0;
    first_line("victim2.h5", line, sizeof line);
    bad += strcmp(line, "victim\n") != 0;
    struct stat lst;
    bad += lstat(nm[1], &lst) != 0 || !S_ISLNK(lst.st_mode);
    bad += lstat(nm[2], &lst) != 0 || !S_ISLNK(lst.st_mode);
    bad += access("victim.h5", F_OK) == 0 || access(nm[3], F_OK) == 0;
    bad += h5walk_same(ref, path, 1, NULL) != 0;
  }
  for (int i = 0; i < 3; i++)
    if (nm[i])
      unlink(nm[i]);
  remove("victim2.h5");
  bad += !no_temps();
  for (int i = 0; i < 4; i++)
    free(nm[i]);
  return bad ? -1 : 0;
}

/* A write error in the one-pass file that no_room's estimate does not
 * foresee (h5out.c: a file size limit of 200 kB, a run of one step, whose
 * estimate is ~100 kB, and a spec source of 300 kB, which the estimate
 * leaves out): in a child (SIGXFSZ ignored, as a write then fails with
 * EFBIG), finish returns MRT_EIO with "writing HDF5 file 'full.h5'
 * failed at", the reason ("File too large") and not no_room's, the old
 * file at the path is left as it was, no temporary is left, and nothing
 * crashes.  0 when so. */
static int write_error(mrt_problem *P, mrt_run *run, double (*out)[2]) {
  FILE *fp = fopen("full.h5", "w");
  if (!fp || fputs("old\n", fp) < 0)
    return -1;
  fclose(fp);
  fflush(NULL);
  pid_t pid = fork();
  if (pid == 0) {
    static char big[300001];
    memset(big, 'x', sizeof big - 1);
    P->spec_source = big;
    signal(SIGXFSZ, SIG_IGN);
    struct rlimit rl = {200000, 200000};
    if (setrlimit(RLIMIT_FSIZE, &rl) != 0)
      _exit(4);
    run->n_steps = 1;
    out[0][1] = out1_final(0);
    mrt_report rep;
    mrti_h5 *h = mrti_h5_begin(run, NULL, "full.h5", &rep);
    if (!h)
      _exit(3);
    mrti_h5_set_interval(h, 1e9);
    int rc = mrti_h5_append(h, run, 1, &rep);
    rc = rc == MRT_OK ? mrti_h5_finish(h, run, &rep) : rc;
    int want = rc == MRT_EIO &&
               strstr(rep.message, "writing HDF5 file 'full.h5' failed at") &&
               strstr(rep.message, strerror(EFBIG)) &&
               !strstr(rep.message, "would be exceeded") &&
               !strstr(rep.message, "disk is full");
    fprintf(stderr, "h5stream: with a file size limit: %s\n", rep.message);
    _exit(want ? 0 : rc == MRT_OK ? 1 : 2);
  }
  int status = 0, bad = pid < 0 || waitpid(pid, &status, 0) != pid ||
                        !WIFEXITED(status) || WEXITSTATUS(status) != 0;
  char line[16] = "";
  fp = fopen("full.h5", "r");
  if (!fp || !fgets(line, sizeof line, fp) || strcmp(line, "old\n") != 0)
    bad++;
  if (fp)
    fclose(fp);
  bad += !no_temps();
  remove("full.h5");
  return bad ? -1 : 0;
}

/* The batched and the one-pass file of run (n steps) are the same for a
 * reader; 0 when they are. */
static int onepass_same(mrt_run *run, int n, double (*out)[2],
                        const char *a, const char *b) {
  long vals = 0, d;
  CHECK(stream_to(run, n, a, 1, out, 0, 0) == 0);
  CHECK(stream_to(run, n, b, 0, out, 0, 0) == 0);
  d = h5walk_same(a, b, 1, &vals); /* (@created: times) */
  CHECK(d == 0);
  CHECK(vals > 80);
  if (n > 0)
    CHECK(h5walk_layout(a, "/steps/t") == H5D_CHUNKED);
  CHECK(h5walk_layout(b, "/steps/t") == H5D_CONTIGUOUS);
  CHECK(h5walk_layout(b, "/summary/value") == H5D_CONTIGUOUS);
  /* the string datasets compact (h5out.c h5_dset), the numbers not */
  CHECK(h5walk_layout(a, "/parameters/name") == H5D_COMPACT);
  CHECK(h5walk_layout(b, "/parameters/name") == H5D_COMPACT);
  CHECK(h5walk_layout(b, "/spec/source") == H5D_COMPACT);
  CHECK(h5walk_layout(b, "/parameters/default") == H5D_CONTIGUOUS);
  if (d == 0)
    printf("h5stream: %s and %s the same (%ld datasets and attributes)\n",
           a, b, vals);
  return d == 0 ? 0 : -1;
}

int main(void) {
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  mrti_h5_init();
  mrt_problem P;
  memset(&P, 0, sizeof P);
  P.abi_version = MRT_ABI_VERSION;
  P.name = "stream";
  P.indep = "x";
  P.n_state = NS;
  P.n_param = 1;
  P.n_unknown = 1;
  P.n_output = 2;
  P.n_phase = 1;
  P.states = st;
  P.params = pa;
  P.unknowns = un;
  P.outputs = ou;
  P.phases = ph;
  P.param_default = pdef;
  P.sweep_param = 0;

  static mrt_step steps[S];
  static double t[S][8], tau[S][8], y[S][8 * NS], par[S][1], unk[S][1],
      out[S][2];
  static int off[S][2];
  memset(steps, 0, sizeof steps);
  for (int i = 0; i < S; i++) {
    int m = nodes_of(i);
    mrt_solution *s = &steps[i].sol;
    s->n_state = NS;
    s->n_phase = 1;
    s->n_unknown = 1;
    s->n_output = 2;
    s->n_total = m;
    off[i][0] = 0;
    off[i][1] = m;
    s->off = off[i];
    for (int r = 0; r < m; r++) {
      tau[i][r] = (double)r / (m - 1);
      t[i][r] = i + tau[i][r];
      for (int j = 0; j < NS; j++)
        y[i][r * NS + j] = yv(i, r, j);
    }
    s->t = t[i];
    s->tau = tau[i];
    s->y = y[i];
    unk[i][0] = -0.5 * i;
    s->unk = unk[i];
    out[i][0] = out0(i);
    out[i][1] = out1_early(i);
    s->out = out[i];
    s->stats.nodes = m;
    s->stats.newton_iters = i % 3;
    par[i][0] = 1.0 + i;
    steps[i].par = par[i];
    steps[i].value = 1.0 + i;
  }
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
  remove("stream.h5");
  mrti_h5 *h = mrti_h5_begin(&run, NULL, "stream.h5", &rep);
  CHECK(h != NULL);
  if (!h)
    return 1;
  /* nothing at the path before the first batch (the file is made then) */
  CHECK(access("stream.h5", F_OK) != 0 && no_temps());
  int in_file = 0, b = 0;
  for (int ns = 1; ns <= S; ns++) {
    run.n_steps = ns;
    int due = b < N_BATCH && ns == batch_end[b];
    mrti_h5_set_interval(h, due ? 0.0 : 1e9);
    CHECK(mrti_h5_append(h, &run, run.n_steps, &rep) == MRT_OK);
    if (due) {
      in_file = ns;
      b++;
    }
    CHECK(snapshot_has(in_file) == 0);
  }
  CHECK(b == N_BATCH && in_file == batch_end[N_BATCH - 1]);
  /* the derivative output is known only now, for every step */
  for (int i = 0; i < S; i++)
    out[i][1] = out1_final(i);
  CHECK(mrti_h5_finish(h, &run, &rep) == MRT_OK);
  CHECK(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) == 0);
  CHECK(mrt_write_h5(&run, NULL, "oneshot.h5", &rep) == MRT_OK);
  CHECK(no_temps());

  hid_t f = H5Fopen("stream.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t g = H5Fopen("oneshot.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
  CHECK(f >= 0 && g >= 0);
  if (f < 0 || g < 0)
    return 1;

  /* the known values */
  double *v;
  long rows = 0;
  for (int i = 0; i < S; i++)
    rows += nodes_of(i);
  CHECK(read_all(f, "/steps/y", &v) == rows * NS);
  long bad = 0;
  for (int i = 0, k = 0; v && i < S; i++)
    for (int r = 0; r < nodes_of(i); r++)
      for (int j = 0; j < NS; j++, k++)
        bad += v[k] != yv(i, r, j);
  CHECK(bad == 0);
  free(v);
  CHECK(read_all(f, "/steps/t", &v) == rows);
  bad = 0;
  for (int i = 0, k = 0; v && i < S; i++)
    for (int r = 0; r < nodes_of(i); r++, k++)
      bad += v[k] != t[i][r];
  CHECK(bad == 0);
  free(v);
  CHECK(read_all(f, "/steps/node_offsets", &v) == S + 1);
  bad = 0;
  for (long i = 0, o = 0; v && i <= S; o += i < S ? nodes_of((int)i) : 0, i++)
    bad += v[i] != (double)o;
  CHECK(bad == 0);
  free(v);
  CHECK(read_all(f, "/steps/outputs", &v) == 2 * S);
  bad = 0;
  for (int i = 0; v && i < S; i++)
    bad += v[2 * i] != out0(i) || v[2 * i + 1] != out1_final(i);
  CHECK(bad == 0);
  free(v);
  CHECK(read_all(f, "/summary/slope", &v) == S);
  bad = 0;
  for (int i = 0; v && i < S; i++)
    bad += v[i] != out1_final(i);
  CHECK(bad == 0);
  free(v);
  CHECK(read_all(f, "/summary/plain", &v) == S);
  bad = 0;
  for (int i = 0; v && i < S; i++)
    bad += v[i] != out0(i);
  CHECK(bad == 0);
  free(v);
  CHECK(read_all(f, "/steps/nodes", &v) == S);
  bad = 0;
  for (int i = 0; v && i < S; i++)
    bad += v[i] != nodes_of(i);
  CHECK(bad == 0);
  free(v);
  hid_t sw = H5Gopen2(f, "sweep", H5P_DEFAULT);
  long long conv = -1;
  hid_t a = sw >= 0 ? H5Aopen(sw, "converged", H5P_DEFAULT) : -1;
  CHECK(a >= 0 && H5Aread(a, H5T_NATIVE_LLONG, &conv) >= 0 && conv == S);
  if (a >= 0)
    H5Aclose(a);
  if (sw >= 0)
    H5Gclose(sw);

  /* the streamed file equals the one-shot one */
  static const char *const ds[] = {
      "/steps/t", "/steps/tau", "/steps/y", "/steps/node_offsets",
      "/steps/phase_offsets", "/steps/unknowns", "/steps/outputs",
      "/steps/par", "/steps/value", "/steps/halvings", "/steps/newton_iters",
      "/steps/mesh_passes", "/steps/jac_evals", "/steps/rhs_evals",
      "/steps/nodes", "/steps/max_residual", "/steps/det_sign",
      "/steps/seconds", "/summary/value", "/summary/plain",
      "/summary/slope", "/parameters/value"};
  for (size_t i = 0; i < sizeof ds / sizeof ds[0]; i++)
    CHECK(same(f, g, ds[i]));
  H5Fclose(f);
  H5Fclose(g);
  /* the one-shot file is a one-pass file: the same for a reader as the
   * streamed one */
  CHECK(h5walk_same("stream.h5", "oneshot.h5", 1, NULL) == 0);
  CHECK(h5walk_layout("oneshot.h5", "/steps/y") == H5D_CONTIGUOUS);

  /* one pass against a batch at every append: the sweep, a continuation
   * (events, branches, arclengths, /events), an empty run */
  CHECK(onepass_same(&run, S, out, "sw_batched.h5", "sw_onepass.h5") == 0);
  CHECK(taken_names(&run, S, out, "sw_taken.h5", "sw_onepass.h5") == 0);
  CHECK(write_error(&P, &run, out) == 0);
  run.is_cont = 1;
  run.cont.param = 0;
  run.cont.from = 1;
  run.cont.to = S;
  run.cont.step = 0.5;
  run.cont.max_step = 2;
  run.cont.max_points = S + 10;
  run.planned = 0;
  for (int i = 0; i < S; i++) {
    steps[i].branch = i / 100;
    steps[i].arclength = 0.75 * i;
    steps[i].dpds = 1.0 / (1 + i);
    steps[i].event = i % 37 == 5 ? MRT_EV_FOLD
                     : i % 53 == 7 ? MRT_EV_EXTREMUM : MRT_EV_NONE;
    steps[i].event_output = steps[i].event == MRT_EV_EXTREMUM ? 0 : -1;
  }
  CHECK(onepass_same(&run, S, out, "co_batched.h5", "co_onepass.h5") == 0);
  CHECK(onepass_same(&run, 0, out, "em_batched.h5", "em_onepass.h5") == 0);
  CHECK(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) == 0);
  if (fails)
    fprintf(stderr, "h5stream: %d checks failed\n", fails);
  else
    printf("h5stream: all checks passed (%d steps, %ld node rows)\n", S,
           rows);
  return fails ? 1 : 0;
}
