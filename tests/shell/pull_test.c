/*
 * pull_test.c -- the annulus of specs/shell/pull.mem (the inner ring lifted
 * by `fix inner z = h`, both rings clamped flat by `slope z`) at a lifted,
 * randomly perturbed state, degree 2 and 3:
 *   1. the assembled tangent against central differences of the assembled
 *      residual (relative 1e-7 of max |K|);
 *   2. the residual against central differences of the energy (1e-7);
 *   3. the inner ring's reaction as the command line sums it (the ring's
 *      row and the tied second row, shell/main.c) against the central
 *      difference of the energy in h with everything else held: dE/dh
 *      (1e-7 relative).
 */
#include "memshell.h"

#include <math.h>
#include <petscsys.h>
#include <stdio.h>
#include <stdlib.h>

extern const memshell_problem memshell_problem_shell_pull;
enum { P_H = 4 };

static int check(int degree) {
  ms_options o = {.degree = degree, .n_elem = {degree + 3, 4}};
  ms_shell *s;
  if (ms_create(&memshell_problem_shell_pull, NULL, &o, &s)) {
    printf("FAIL ms_create: %s\n", s ? ms_message(s) : "out of memory");
    return 1;
  }
  ms_set_param(s, P_H, 1.5);
  int n = ms_ndof(s), n0 = ms_nctrl(s, 0), n1 = ms_nctrl(s, 1), fails = 0;
  double *x = ms_state(s), *K = calloc((size_t)n * n, sizeof *K),
         *R = calloc((size_t)n, sizeof *R), *Rp = calloc((size_t)n, sizeof *Rp),
         *Rm = calloc((size_t)n, sizeof *Rm);
  srand(11);
  /* perturb the free interior rows only (rows 0, 1 and the last two hold
   * the rings' conditions) */
  for (int j = 2; j < n1 - 2; j++)
    for (int d = 3 * n0 * j; d < 3 * n0 * (j + 1); d++)
      x[d] += 0.3 * (rand() / (double)RAND_MAX - 0.5);
  ms_tangent_dense(s, x, K);
  ms_residual(s, x, R, NULL);
  double kmax = 0, kerr = 0, rmax = 0, rerr = 0;
  for (int j = 0; j < n; j++) {
    double x0 = x[j], h = 1e-5, Ep, Em;
    x[j] = x0 + h;
    ms_residual(s, x, Rp, &Ep);
    x[j] = x0 - h;
    ms_residual(s, x, Rm, &Em);
    x[j] = x0;
    rmax = fmax(rmax, fabs(R[j]));
    rerr = fmax(rerr, fabs((Ep - Em) / (2 * h) - R[j]));
    for (int i = 0; i < n; i++) {
      kmax = fmax(kmax, fabs(K[(size_t)i * n + j]));
      kerr = fmax(kerr, fabs((Rp[i] - Rm[i]) / (2 * h) - K[(size_t)i * n + j]));
    }
  }
  /* dE/dh: rows 0 and 1 (tied) move with h */
  double F = 0, Ep, Em, dh = 1e-5;
  for (int j = 0; j < 2; j++)
    for (int i = 0; i < n0; i++)
      F += R[3 * (i + n0 * j) + 2];
  ms_set_param(s, P_H, 1.5 + dh);
  ms_residual(s, NULL, Rp, &Ep);
  ms_set_param(s, P_H, 1.5 - dh);
  ms_residual(s, NULL, Rm, &Em);
  double Ffd = (Ep - Em) / (2 * dh);
  printf("degree %d: tangent FD error %.2e of max |K| %.3e; residual FD error "
         "%.2e of %.3e; dE/dh %.10f, ring sum %.10f\n", degree, kerr / kmax,
         kmax, rerr / rmax, rmax, Ffd, F);
  if (!(kerr <= 1e-7 * kmax && kmax > 0)) {
    printf("FAIL tangent\n");
    fails++;
  }
  if (!(rerr <= 1e-7 * rmax && rmax > 0)) {
    printf("FAIL residual\n");
    fails++;
  }
  if (!(fabs(F - Ffd) <= 1e-7 * fabs(Ffd) && fabs(Ffd) > 0.1)) {
    printf("FAIL reaction\n");
    fails++;
  }
  free(K);
  free(R);
  free(Rp);
  free(Rm);
  ms_destroy(s);
  return fails;
}

int main(int argc, char **argv) {
  if (PetscInitialize(&argc, &argv, NULL, NULL))
    return 1;
  int fails = check(2) + check(3);
  PetscFinalize();
  printf(fails ? "pull_test: %d failures\n" : "pull_test: all checks passed\n",
         fails);
  return fails != 0;
}
