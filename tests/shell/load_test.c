/*
 * load_test.c -- ABI 2 of the shell (docs/shell.md, "Loads, unknowns and
 * conditions", "The area constraint") on collar.mem:
 *  - the load kernel's df/dz and each condition's gradient against
 *    central differences of the kernels, at random states;
 *  - the assembled bordered tangent [dR/dx dR/dU; dC/dx dC/dU] against
 *    central differences of ms_system at a perturbed state with random
 *    multipliers (non-symmetric: the follower pressure);
 *  - the pressure's virtual work on a uniform dilation of the reference
 *    cylinder against the closed form p 2 pi R^2 L (sign and size);
 *  - the outputs at the reference against closed forms.
 * Prints FAIL lines and exits 1 on any failure.
 */
#include "memshell.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#include <math.h>
#include <petscsys.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

extern const memshell_problem memshell_problem_collar;

static int fails; /* the failure count of this test program */
static void check(const char *what, double err, double tol) {
  printf("%-60s %.3e (tol %.0e)%s\n", what, err, tol, err <= tol ? "" : "  FAIL");
  if (!(err <= tol))
    fails++;
}

static double urand(unsigned long long *rng) { /* xorshift, [-1, 1) */
  *rng ^= *rng << 13;
  *rng ^= *rng >> 7;
  *rng ^= *rng << 17;
  return (double)(*rng >> 11) / 4503599627370496.0 - 1.0;
}

static void kernels(const memshell_problem *p, unsigned long long *rng) {
  int nz = MEMSHELL_NK + p->n_unknown;
  double z[32], ref[2 * MEMSHELL_NK], xi[3], par[16], f[3], fp[3], fm[3],
      df[3 * 32], w, g[32], wp, wm;
  for (int i = 0; i < p->n_param; i++)
    par[i] = p->params[i].value;
  double eload = 0, sload = 0, econd = 0, scond = 0;
  for (int t = 0; t < 5; t++) {
    for (int i = 0; i < MEMSHELL_NK; i++)
      ref[i] = ref[MEMSHELL_NK + i] = urand(rng) * 3;
    ref[3] += 8, ref[7] += 8; /* non-degenerate tangents */
    for (int i = 0; i < MEMSHELL_NK; i++)
      z[i] = ref[i] + 0.3 * urand(rng);
    z[MEMSHELL_NK] = 0.05 * urand(rng);
    xi[0] = 0.5 + 0.5 * urand(rng), xi[1] = 0.5 + 0.5 * urand(rng), xi[2] = 0.1 * urand(rng);
    p->load(z, ref, xi, par, f, df);
    for (int j = 0; j < nz; j++) {
      double h = 1e-6 * fmax(1, fabs(z[j])), z0 = z[j];
      z[j] = z0 + h;
      p->load(z, ref, xi, par, fp, NULL);
      z[j] = z0 - h;
      p->load(z, ref, xi, par, fm, NULL);
      z[j] = z0;
      for (int c = 0; c < 3; c++) {
        eload = fmax(eload, fabs((fp[c] - fm[c]) / (2 * h) - df[c * nz + j]));
        sload = fmax(sload, fabs(df[c * nz + j]));
      }
    }
    p->conds[0].grad(z, ref, xi, par, &w, g);
    for (int j = 0; j < nz; j++) {
      double h = 1e-6 * fmax(1, fabs(z[j])), z0 = z[j];
      z[j] = z0 + h;
      p->conds[0].grad(z, ref, xi, par, &wp, NULL);
      z[j] = z0 - h;
      p->conds[0].grad(z, ref, xi, par, &wm, NULL);
      z[j] = z0;
      econd = fmax(econd, fabs((wp - wm) / (2 * h) - g[j]));
      scond = fmax(scond, fabs(g[j]));
    }
  }
  /* the energy against its terms evaluated here, with the original
   * reference different from the updated one: J, I1, H from the
   * quantities (the updated reference), J0 = |x_1 x x_2| / |X0_1 x X0_2|,
   * q = xi[2], p_c = z[18] */
  double ew = 0;
  for (int t = 0; t < 5; t++) {
    for (int i = 0; i < MEMSHELL_NK; i++) {
      ref[i] = urand(rng) * 3;
      ref[MEMSHELL_NK + i] = ref[i] + 0.2 * urand(rng);
    }
    ref[3] += 8, ref[7] += 8, ref[MEMSHELL_NK + 3] += 8, ref[MEMSHELL_NK + 7] += 8;
    for (int i = 0; i < MEMSHELL_NK; i++)
      z[i] = ref[i] + 0.3 * urand(rng);
    z[MEMSHELL_NK] = 0.05 * urand(rng);
    xi[0] = 0.5, xi[1] = 0.5, xi[2] = 0.1 * urand(rng);
    double qv[MEMSHELL_NQUANT];
    p->quantities(z, ref, qv);
    const double *a1 = z + 3, *a2 = z + 6, *A1 = ref + 3, *A2 = ref + 6,
                 *B1 = ref + MEMSHELL_NK + 3, *B2 = ref + MEMSHELL_NK + 6;
#define CROSSN(u, v)                                                           \
  sqrt(pow(u[1] * v[2] - u[2] * v[1], 2) + pow(u[2] * v[0] - u[0] * v[2], 2) + \
       pow(u[0] * v[1] - u[1] * v[0], 2))
    double da = CROSSN(a1, a2), dA = CROSSN(A1, A2), dA0 = CROSSN(B1, B2);
#undef CROSSN
    double J = qv[2], H = qv[0], I1 = qv[3], J0 = da / dA0, pc = z[MEMSHELL_NK];
    if (fabs(J - da / dA) > 1e-13 * J) {
      printf("FAIL J of the quantities %.17g vs %.17g\n", J, da / dA);
      fails++;
    }
    double want = J * par[0] * H * H + par[3] * (I1 / (2 * J) - 1) +
                  0.1 * pc * pc * J * z[2] / par[2] +
                  dA0 / dA * (xi[2] * (J0 - 1) + 0.5 * par[4] * (J0 - 1) * (J0 - 1));
    p->energy_grad(z, ref, xi, par, &w, NULL);
    ew = fmax(ew, fabs(w - want) / fabs(want));
  }
  check("energy with J0 of the original reference vs its terms (rel.)", ew, 1e-12);
  check("load kernel df/dz vs central differences (rel. to max|df|)",
        eload / sload, 1e-7);
  check("condition gradient vs central differences (rel.)", econd / scond, 1e-7);
}

static void tangent(const memshell_problem *p, unsigned long long *rng) {
  ms_options o = {0};
  ms_shell *s;
  if (ms_create(p, NULL, &o, &s)) {
    printf("FAIL ms_create: %s\n", s ? ms_message(s) : "out of memory");
    fails++;
    ms_destroy(s);
    return;
  }
  int n = ms_ndof(s), nu = ms_nunknown(s), N = n + nu, nq;
  double *x = ms_state(s), *U = ms_unknowns(s), *q = ms_multipliers(s, &nq);
  for (int d = 0; d < n; d++)
    x[d] += 0.2 * urand(rng);
  for (int k = 0; k < nq; k++)
    q[k] = 0.05 * urand(rng);
  double *K = calloc((size_t)N * N, sizeof *K), *Rp = calloc((size_t)N, sizeof *Rp),
         *Rm = calloc((size_t)N, sizeof *Rm);
  ms_tangent_dense(s, x, K);
  double err = 0, scale = 0, asym = 0;
  for (int j = 0; j < N; j++) {
    double *v = j < n ? x + j : U + (j - n), v0 = *v, h = 1e-6 * fmax(1, fabs(v0));
    *v = v0 + h;
    ms_system(s, x, U, Rp, Rp + n);
    *v = v0 - h;
    ms_system(s, x, U, Rm, Rm + n);
    *v = v0;
    for (int i = 0; i < N; i++) {
      err = fmax(err, fabs((Rp[i] - Rm[i]) / (2 * h) - K[(size_t)i * N + j]));
      scale = fmax(scale, fabs(K[(size_t)i * N + j]));
    }
  }
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++)
      asym = fmax(asym, fabs(K[(size_t)i * N + j] - K[(size_t)j * N + i]));
  check("bordered tangent vs central differences of ms_system (rel.)",
        err / scale, 1e-6);
  /* the load makes it non-symmetric: a check that can fail if the load's
   * derivative were dropped (or symmetrized) */
  printf("  (dR/dx asymmetry %.3e relative)\n", asym / scale);
  if (!(asym / scale > 1e-6)) {
    printf("FAIL the tangent is symmetric: the follower load is missing\n");
    fails++;
  }
  free(K);
  free(Rp);
  free(Rm);
  ms_destroy(s);
}

static void closed_forms(const memshell_problem *p) {
  ms_options o = {.n_elem = {16, 4}};
  ms_shell *s;
  if (ms_create(p, NULL, &o, &s)) {
    printf("FAIL ms_create: %s\n", s ? ms_message(s) : "out of memory");
    fails++;
    ms_destroy(s);
    return;
  }
  int n = ms_ndof(s);
  double *R0 = calloc((size_t)n, sizeof *R0), *R1 = calloc((size_t)n, sizeof *R1);
  const double *X = ms_reference(s);
  double R = 9, L = 10, pr = 0.01;
  ms_unknowns(s)[0] = 0; /* the pressure is p0 alone */
  ms_set_param(s, ms_param_index(s, "p0"), 0.0);
  ms_residual(s, NULL, R0, NULL);
  ms_set_param(s, ms_param_index(s, "p0"), pr);
  ms_residual(s, NULL, R1, NULL);
  /* the load's force F = R0 - R1; its work on dx = (X, Y, 0) */
  double work = 0;
  for (int a = 0; a < n / 3; a++)
    work += (R0[3 * a] - R1[3 * a]) * X[3 * a] + (R0[3 * a + 1] - R1[3 * a + 1]) * X[3 * a + 1];
  double exact = pr * 2 * M_PI * R * R * L;
  check("pressure work on a dilation vs p 2 pi R^2 L (rel.)",
        fabs(work - exact) / exact, 1e-5);
  double out[3];
  ms_unknowns(s)[0] = 0.02;
  ms_outputs(s, out);
  check("output p_out = 2 p_c", fabs(out[0] - 0.04), 1e-15);
  check("output area = integral(J) vs 2 pi R L (rel.)",
        fabs(out[1] - 2 * M_PI * R * L) / (2 * M_PI * R * L), 1e-5);
  check("output r_in = mean_inner(r) vs R (rel.)", fabs(out[2] - R) / R, 1e-5);
  check("area error of the reference (max |mean J0 - 1|)", ms_area_error(s), 1e-14);
  free(R0);
  free(R1);
  ms_destroy(s);
}

int main(int argc, char **argv) {
  if (PetscInitialize(&argc, &argv, NULL, NULL))
    return 1;
  const memshell_problem *p = &memshell_problem_collar;
  unsigned long long rng = 88172645463325252ull;
  kernels(p, &rng);
  tangent(p, &rng);
  closed_forms(p);
  PetscFinalize();
  printf("%s\n", fails ? "load_test: FAILED" : "load_test: all checks passed");
  return fails ? 1 : 0;
}
