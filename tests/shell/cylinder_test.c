/*
 * cylinder_test.c -- the shell runtime on a tube under a prescribed
 * tension (cylinder.mem, area form W = J (kappa H^2 + sigma)), against
 * the closed forms radius sqrt(kappa/(4 sigma)) and axial force
 * 2 pi sqrt(sigma kappa) (docs/conventions.md):
 *   1. the assembled tangent against central differences of the
 *      assembled residual (degree 2 and 3, a perturbed state);
 *   2. the residual at the exact cylinder: the ring sum of the axial
 *      component is the axial force (to rounding: the integrand is
 *      constant around), the free components vanish to the quadrature
 *      error (and drop when the quadrature is raised);
 *   3. Newton from a reference cylinder of radius 9 nm (rest: 7.0711 nm)
 *      with an axially varying start: radius and force to 1e-4 at the
 *      finest mesh, and the observed orders of convergence;
 *   4. VTK output of the reference and the rest state (check_vtk.py reads
 *      it back);
 *   5. a sweep in sigma, each solve from the last state.
 * Usage: cylinder_test [PETSc options]
 */
#include "memshell.h"

#include <math.h>
#include <petscsys.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

extern const memshell_problem memshell_problem_cylinder;
static const double PI = 3.14159265358979323846;
static int fails;

static void expect(bool ok, const char *fmt, double a, double b) {
  if (!ok) {
    printf("FAIL ");
    printf(fmt, a, b);
    printf("\n");
    fails++;
  }
}

enum { P_KAPPA, P_SIGMA, P_R, P_L, P_MU, P_BETA };

static ms_shell *make(int degree, int n0, int n1, int nq, int updates) {
  ms_options o = {.degree = degree, .n_elem = {n0, n1}, .n_quad = nq,
                  .ref_updates = updates};
  ms_shell *s;
  if (ms_create(&memshell_problem_cylinder, NULL, &o, &s)) {
    printf("FAIL ms_create: %s\n", s ? ms_message(s) : "out of memory");
    exit(1);
  }
  return s;
}

/* 1. tangent against differences of the residual */
static void tangent_check(int degree) {
  ms_shell *s = make(degree, degree + 2, 2, 0, 0);
  int n = ms_ndof(s);
  double *x = ms_state(s), *K = calloc((size_t)n * n, sizeof *K),
         *Rp = calloc(n, sizeof *Rp), *Rm = calloc(n, sizeof *Rm);
  srand(7);
  for (int d = 0; d < n; d++)
    x[d] *= 1 + 0.05 * (rand() / (double)RAND_MAX - 0.5);
  ms_tangent_dense(s, x, K);
  double kmax = 0, err = 0;
  for (int j = 0; j < n; j++) {
    double x0 = x[j], h = 1e-5 * fmax(1, fabs(x0));
    x[j] = x0 + h;
    ms_residual(s, x, Rp, NULL);
    x[j] = x0 - h;
    ms_residual(s, x, Rm, NULL);
    x[j] = x0;
    for (int i = 0; i < n; i++) {
      kmax = fmax(kmax, fabs(K[(size_t)i * n + j]));
      err = fmax(err, fabs((Rp[i] - Rm[i]) / (2 * h) - K[(size_t)i * n + j]));
    }
  }
  printf("tangent, degree %d: max |K| %.3e, FD error %.3e (rel %.2e)\n", degree,
         kmax, err, err / kmax);
  expect(err <= 1e-6 * kmax && kmax > 0,
         "tangent FD error %.3e against max |K| %.3e", err, kmax);
  free(K);
  free(Rp);
  free(Rm);
  ms_destroy(s);
}

/* the exact rest cylinder, reference = state */
static void exact_kin(const double *xi, double *z, double *ref, void *ctx) {
  const double *rl = ctx; /* radius, length */
  double R = rl[0], L = rl[1], w = 2 * PI, c = cos(w * xi[0]), sn = sin(w * xi[0]);
  double k[18] = {R * c, R * sn, L * xi[1], -w * R * sn, w * R * c, 0, 0, 0, L,
                  -w * w * R * c, -w * w * R * sn, 0, 0, 0, 0, 0, 0, 0};
  memcpy(z, k, sizeof k);
  memcpy(ref, k, sizeof k);
}

/* the largest residual component of the control points off the two
 * outermost rows at each ring: those rows carry the rings' reactions
 * (the fixed heights and, by the normal's penalty, the bending moment
 * the exact cylinder needs at a cut), the others none */
static double interior_max(ms_shell *s, const double *R) {
  int n = ms_ndof(s), nc0 = ms_nctrl(s, 0), nc1 = ms_nctrl(s, 1);
  double m = 0;
  for (int d = 0; d < n; d++) {
    int j = (d / 3) / nc0;
    if (j >= 2 && j <= nc1 - 3)
      m = fmax(m, fabs(R[d]));
  }
  return m;
}

static void exact_residual(void) {
  const memshell_param *pp = memshell_problem_cylinder.params;
  double kappa = pp[P_KAPPA].value, sigma = pp[P_SIGMA].value;
  double Rs = sqrt(kappa / (4 * sigma)), F = 2 * PI * sqrt(sigma * kappa);
  double rl[2] = {Rs, pp[P_L].value};
  for (int degree = 2; degree <= 3; degree++) {
    double res[2];
    for (int hi = 0; hi < 2; hi++) {
      ms_shell *s = make(degree, 16, 4, hi ? degree + 4 : 0, 0);
      double *R = calloc(ms_ndof(s), sizeof *R);
      ms_residual_kin(s, exact_kin, rl, R);
      double Fo = ms_ring_sum(s, R, MEMSHELL_RING_OUTER, 2);
      double Fi = ms_ring_sum(s, R, MEMSHELL_RING_INNER, 2);
      res[hi] = interior_max(s, R) / (F / 16);
      printf("exact cylinder, degree %d, %d Gauss points: ring forces %.12f "
             "%.12f (2 pi sqrt(sigma kappa) = %.12f), interior residual / (F/16) "
             "%.3e\n", degree, hi ? degree + 4 : degree + 1, Fo, -Fi, F, res[hi]);
      expect(fabs(Fo - F) <= 1e-12 * F, "outer ring force %.15g, want %.15g", Fo, F);
      expect(fabs(-Fi - F) <= 1e-12 * F, "inner ring force %.15g, want %.15g", -Fi, F);
      free(R);
      ms_destroy(s);
    }
    expect(res[0] < 1e-6, "interior residual %.3e at degree+1 points (want < %.0e)",
           res[0], 1e-6);
    expect(res[1] < 1e-3 * res[0] || res[1] < 1e-13,
           "more quadrature points: %.3e, not far below %.3e", res[1], res[0]);
  }
}

typedef struct Run {
  double r, F, spread;
  int its;
} Run;

static Run solve(int degree, int n0, int n1, bool bump) {
  ms_shell *s = make(degree, n0, n1, 0, 30);
  double *x = ms_state(s);
  int nc0 = ms_nctrl(s, 0), nc1 = ms_nctrl(s, 1);
  if (bump) /* start with an axial bulge of the rows off the rings (they
              * keep the rings' normals horizontal): the v direction must
              * work */
    for (int j = 2; j <= nc1 - 3; j++)
      for (int i = 0; i < nc0; i++) {
        double f = 1.05;
        x[3 * (i + nc0 * j)] *= f;
        x[3 * (i + nc0 * j) + 1] *= f;
      }
  Run r = {0};
  if (ms_solve(s, &r.its)) {
    printf("FAIL solve %d x %d degree %d: %s\n", n0, n1, degree, ms_message(s));
    fails++;
    ms_destroy(s);
    return r;
  }
  double *R = calloc(ms_ndof(s), sizeof *R), lo, hi;
  ms_residual(s, NULL, R, NULL);
  r.F = ms_ring_sum(s, R, MEMSHELL_RING_OUTER, 2);
  ms_radius(s, &lo, &hi, &r.r);
  r.spread = hi - lo;
  free(R);
  ms_destroy(s);
  return r;
}

static void convergence(void) {
  const memshell_param *pp = memshell_problem_cylinder.params;
  double kappa = pp[P_KAPPA].value, sigma = pp[P_SIGMA].value;
  double Rs = sqrt(kappa / (4 * sigma)), F = 2 * PI * sqrt(sigma * kappa);
  for (int degree = 2; degree <= 3; degree++) {
    int ns[] = {8, 16, 32, 64};
    double er[4], ef[4];
    for (int k = 0; k < 4; k++) {
      Run r = solve(degree, ns[k], 3, true);
      er[k] = fabs(r.r - Rs) / Rs;
      ef[k] = fabs(r.F - F) / F;
      printf("degree %d, %3d x 3: radius %.10f (err %.3e), force %.10f (err "
             "%.3e), radius spread %.2e, %d Newton its\n", degree, ns[k], r.r,
             er[k], r.F, ef[k], r.spread, r.its);
    }
    double order_r = 0, order_f = 0;
    for (int k = 1; k < 4; k++) {
      order_r = log2(er[k - 1] / er[k]);
      order_f = log2(ef[k - 1] / ef[k]);
      printf("  observed order %d->%d: radius %.2f, force %.2f\n", ns[k - 1],
             ns[k], order_r, order_f);
    }
    /* The a priori order of the shape error of degree-p splines is p + 1
     * (the rest state reduces, by symmetry, to a smooth closed curve);
     * degree 3 must show it, degree 2 at least it (it shows 4 on these
     * uniform periodic meshes, docs/shell.md). */
    if (degree == 3) {
      expect(fabs(order_r - 4) < 0.2, "degree 3: radius order %.2f, want %.0f",
             order_r, 4);
      expect(fabs(order_f - 4) < 0.2, "degree 3: force order %.2f, want %.0f",
             order_f, 4);
    } else {
      expect(order_r > 2.8, "degree 2: radius order %.2f, want >= %.0f",
             order_r, 3);
      expect(order_f > 2.8, "degree 2: force order %.2f, want >= %.0f",
             order_f, 3);
    }
    expect(er[3] < 1e-4, "radius error %.3e at the finest mesh (want < %.0e)",
           er[3], 1e-4);
    expect(ef[3] < 1e-4, "force error %.3e at the finest mesh (want < %.0e)",
           ef[3], 1e-4);
  }
}

/* 5. a sweep in sigma from 0.1 down to 0.025 pN/nm and back up to 0.4,
 * each step from the last: the radius follows sqrt(kappa/(4 sigma)) and
 * the force 2 pi sqrt(sigma kappa) (degree 3, 32 x 3) */
static void sweep(void) {
  ms_shell *s = make(3, 32, 3, 0, 40);
  int is = ms_param_index(s, "sigma");
  double kappa = memshell_problem_cylinder.params[P_KAPPA].value, worst = 0;
  double sig[] = {0.1, 0.07, 0.05, 0.035, 0.025, 0.05, 0.1, 0.2, 0.4};
  double *R = calloc(ms_ndof(s), sizeof *R);
  expect(is == P_SIGMA, "sigma is parameter %g, want %g", is, P_SIGMA);
  for (size_t k = 0; k < sizeof sig / sizeof *sig; k++) {
    int its = 0;
    double lo, hi, r;
    if (ms_set_param(s, is, sig[k]) || ms_solve(s, &its)) {
      printf("FAIL sweep at sigma = %g: %s\n", sig[k], ms_message(s));
      fails++;
      break;
    }
    ms_radius(s, &lo, &hi, &r);
    ms_residual(s, NULL, R, NULL);
    double F = ms_ring_sum(s, R, MEMSHELL_RING_OUTER, 2);
    double er = fabs(r / sqrt(kappa / (4 * sig[k])) - 1),
           ef = fabs(F / (2 * PI * sqrt(sig[k] * kappa)) - 1);
    printf("sweep sigma %.3f: radius %.8f (err %.2e), force %.8f (err %.2e), "
           "%d Newton its\n", sig[k], r, er, F, ef, its);
    worst = fmax(worst, fmax(er, ef));
  }
  /* the shape is self-similar in sigma: the relative error is that of
   * the 32-element rest state, 1.05e-6, at every step */
  expect(worst < 2e-6, "sweep: worst relative error %.3e (want < %.0e)", worst,
         2e-6);
  free(R);
  ms_destroy(s);
}

/* 4. VTK output: the reference (step 0) and the rest state (step 1) of
 * a degree-3 32 x 3 tube, read back by check_vtk.py */
static void vtk_out(void) {
  ms_shell *s = make(3, 32, 3, 0, 30);
  char msg[256];
  const char *files[2] = {"shell_cylinder_0.vts", "shell_cylinder_1.vts"};
  double steps[2] = {0, 1};
  if (ms_write_vts(s, files[0], 4) || ms_solve(s, NULL) ||
      ms_write_vts(s, files[1], 4) ||
      ms_write_pvd("shell_cylinder.pvd", 2, files, steps, msg, sizeof msg)) {
    printf("FAIL VTK output: %s\n", ms_message(s));
    fails++;
  }
  ms_destroy(s);
}

int main(int argc, char **argv) {
  if (PetscInitialize(&argc, &argv, NULL, NULL))
    return 2;
  tangent_check(2);
  tangent_check(3);
  exact_residual();
  convergence();
  vtk_out();
  sweep();
  if (fails)
    printf("%d failures\n", fails);
  else
    printf("cylinder_test: all checks passed\n");
  PetscFinalize();
  return fails != 0;
}
