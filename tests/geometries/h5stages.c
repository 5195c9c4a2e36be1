/*
 * h5stages.c FILE STAGE STEPS VALUE COLUMN EXPECT RTOL -- check that an
 * HDF5 run file keeps its preparation stage's run under /stages/STAGE in
 * the main run's layout: STEPS converged steps (groups under steps/), the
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
  snprintf(path, sizeof path, "/stages/%s/steps", argv[2]);
  hid_t g = H5Gopen2(f, path, H5P_DEFAULT);
  H5G_info_t info = {0};
  if (g < 0 || H5Gget_info(g, &info) < 0) {
    printf("FAIL %s missing\n", path);
    fails++;
  } else {
    int ok = (long)info.nlinks == atol(argv[3]);
    printf("%s %s holds %ld steps, expected %s\n", ok ? "ok  " : "FAIL", path,
           (long)info.nlinks, argv[3]);
    fails += !ok;
  }
  if (g >= 0)
    H5Gclose(g);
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
