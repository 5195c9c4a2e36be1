/*
 * hemisphere_test.c -- the reference surface `surface hemisphere radius R
 * hole RH` (docs/shell.md) against the sphere's closed forms, at the
 * reference (no solve), degree 3 on 8 x 8, 16 x 16, 32 x 32 elements:
 * the L2 errors (per the area 2 pi R^2 cos th) of H - 1/R (the normal is
 * inward: H = +1/R), K - 1/R^2, n + x/R, |x| - R, with their observed
 * orders; J = J0 = 1; the area against 2 pi R^2 cos th (sin th = rh/R);
 * the rings' mean radius and height: rh and R cos th at the hole, R and
 * 0 at the equator.  Prints FAIL lines and exits 1 on any failure.
 */
#include "memshell.h"

#include <math.h>
#include <petscsys.h>
#include <stdio.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

extern const memshell_problem memshell_problem_hemisphere;

static int fails; /* the failure count of this test program */
static void check(const char *what, double err, double tol) {
  printf("%-58s %.3e (tol %.0e)%s\n", what, err, tol, err <= tol ? "" : "  FAIL");
  if (!(err <= tol))
    fails++;
}

int main(int argc, char **argv) {
  if (PetscInitialize(&argc, &argv, NULL, NULL))
    return 1;
  const double R = 20, rh = 2, ct = sqrt(1 - rh * rh / (R * R));
  const double area = 2 * M_PI * R * R * ct;
  double prev[4] = {0};
  const char *nm[4] = {"H - 1/R", "K - 1/R^2 (x R^2)", "n + x/R", "|x| - R (/R)"};
  /* L2 tolerances at 32 x 32 and the least order: H and K are second
   * derivatives, O(h^(p-1)) = h^2 for degree 3; the position h^(p+1)
   * (measured 7.3e-4, 1.5e-3, 9.8e-7, 9.7e-7; orders 2.03, 2.03, 4.04) */
  const double tol[4] = {1e-3, 2e-3, 2e-6, 2e-6}, ord[4] = {1.8, 1.8, 2.8, 3.8};
  for (int m = 8; m <= 32; m *= 2) {
    ms_options o = {0};
    o.n_elem[0] = m, o.n_elem[1] = m;
    ms_shell *s;
    if (ms_create(&memshell_problem_hemisphere, NULL, &o, &s)) {
      printf("FAIL ms_create: %s\n", s ? ms_message(s) : "");
      fails++;
      ms_destroy(s);
      break;
    }
    double out[10];
    ms_outputs(s, out);
    double e[4] = {sqrt(out[1] / area) * R, sqrt(out[2] / area) * R * R,
                   sqrt(out[4] / area), sqrt(out[5] / area) / R};
    printf("%d x %d:\n", m, m);
    for (int k = 0; k < 4; k++) {
      char what[96];
      snprintf(what, sizeof what, "  L2 error of %s (rel.)", nm[k]);
      printf("%-58s %.3e", what, e[k]);
      if (prev[k] > 0)
        printf("  order %.2f", log2(prev[k] / e[k]));
      printf("\n");
      if (m == 32) {
        check("    at 32 x 32", e[k], tol[k]);
        check("    its order from 16 x 16 falls short by", fmax(0, ord[k] - log2(prev[k] / e[k])), 0);
      }
      prev[k] = e[k];
    }
    check("  J = J0 = 1 (L2)", sqrt(out[3] / area), 1e-14);
    check("  area vs 2 pi R^2 cos th (rel.)", fabs(out[0] / area - 1), m == 32 ? 1e-7 : 1e-4);
    check("  hole ring: mean radius vs rh (rel.)", fabs(out[6] / rh - 1), 1e-12);
    check("  hole ring: mean height vs R cos th (rel.)", fabs(out[7] / (R * ct) - 1), 1e-14);
    check("  equator: mean radius vs R (rel.)", fabs(out[8] / R - 1), 1e-12);
    check("  equator: mean z^2", out[9], 1e-24);
    ms_destroy(s);
  }
  PetscFinalize();
  printf("%s\n", fails ? "hemisphere_test: FAILED" : "hemisphere_test: all checks passed");
  return fails ? 1 : 0;
}
