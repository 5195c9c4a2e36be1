/*
 * h5stages.c FILE STAGE STEPS VALUE COLUMN EXPECT RTOL -- check that an
 * HDF5 run file keeps its preparation stage's run under /stages/STAGE in
 * the main run's layout: STEPS converged steps (layout 2: stacked under
 * steps/, node_offsets one longer), the
 * last swept value VALUE, and the summary column COLUMN at its last step
 * within RTOL of EXPECT.  Prints what it measured; exit 0 when all hold.
 */
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static int last_of(hid_t f, const char *path, double *v) {
  hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
  if (d < 0)
    return -1;
  hid_t sp = H5Dget_space(d);
  hssize_t n = H5Sget_simple_extent_npoints(sp);
  double *buf = n > 0 ? malloc(sizeof *buf * (size_t)n) : NULL;
  int rc = -1;
  if (buf && H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                     buf) >= 0) {
    *v = buf[n - 1];
    rc = 0;
  }
  free(buf);
  H5Sclose(sp);
  H5Dclose(d);
  return rc;
}

/* Number of elements of a dataset, -1 when it is missing. */
static long npoints(hid_t f, const char *path) {
  hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
  if (d < 0)
    return -1;
  hid_t sp = H5Dget_space(d);
  long n = (long)H5Sget_simple_extent_npoints(sp);
  H5Sclose(sp);
  H5Dclose(d);
  return n;
}

int main(int argc, char **argv) {
  if (argc != 8) {
    fprintf(stderr, "usage: h5stages FILE STAGE STEPS VALUE COLUMN EXPECT RTOL\n");
    return 2;
  }
  char path[512];
  double value, got, want = atof(argv[6]), rtol = atof(argv[7]);
  int fails = 0;
  hid_t f = H5Fopen(argv[1], H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) {
    fprintf(stderr, "cannot open %s\n", argv[1]);
    return 1;
  }
  /* layout 2: steps/node_offsets has one entry per step and one more,
   * and every per-step column of steps/ one per step */
  static const char *const cols[] = {"value", "nodes", "newton_iters"};
  snprintf(path, sizeof path, "/stages/%s/steps/node_offsets", argv[2]);
  long n = npoints(f, path);
  int ok = n - 1 == atol(argv[3]);
  printf("%s %s holds %ld steps, expected %s\n", ok ? "ok  " : "FAIL", path,
         n - 1, argv[3]);
  fails += !ok;
  for (int c = 0; c < 3; c++) {
    snprintf(path, sizeof path, "/stages/%s/steps/%s", argv[2], cols[c]);
    if (npoints(f, path) != n - 1) {
      printf("FAIL %s has %ld values, expected %ld\n", path, npoints(f, path),
             n - 1);
      fails++;
    }
  }
  snprintf(path, sizeof path, "/stages/%s/steps/value", argv[2]);
  double sv;
  if (last_of(f, path, &sv) < 0 || sv != atof(argv[4])) {
    printf("FAIL %s last = %g, expected %s\n", path, sv, argv[4]);
    fails++;
  }
  snprintf(path, sizeof path, "/stages/%s/summary/value", argv[2]);
  if (last_of(f, path, &value) < 0 || value != atof(argv[4])) {
    printf("FAIL %s last = %g, expected %s\n", path, value, argv[4]);
    fails++;
  } else
    printf("ok   %s last = %g\n", path, value);
  snprintf(path, sizeof path, "/stages/%s/summary/%s", argv[2], argv[5]);
  if (last_of(f, path, &got) < 0 || !(fabs(got - want) <= rtol * fabs(want))) {
    printf("FAIL %s last = %.10g, expected %g (rtol %g)\n", path, got, want,
           rtol);
    fails++;
  } else
    printf("ok   %s last = %.10g, expected %g (rtol %g)\n", path, got, want,
           rtol);
  H5Fclose(f);
  return fails != 0;
}
