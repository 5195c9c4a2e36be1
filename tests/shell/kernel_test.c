/*
 * kernel_test.c -- the memc-emitted shell kernels (bending.mem) against
 * independent truths: H, K, J, I1 and n at a cylinder and a sphere in
 * closed form; the gradient against central differences of W and the
 * Hessian against central differences of the gradient, for the surface
 * energy and the edge energy, at random kinematics; the grad and hess
 * variants agree; the parameter functions (surface, fixes) evaluate.
 */
#include "memshell_abi.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

extern const memshell_problem memshell_problem_bending;

static int fails;

static void check(const char *what, double got, double want, double tol) {
  double err = fabs(got - want);
  if (!(err <= tol * fmax(1.0, fabs(want)))) {
    printf("FAIL %s: %.15g, want %.15g (err %.3e)\n", what, got, want, err);
    fails++;
  }
}

static const double PI = 3.14159265358979323846;

/* cylinder of radius R over (u, v): angle 2 pi u, height Lv */
static void cylinder(double R, double L, double u, double *z) {
  double c = cos(2 * PI * u), s = sin(2 * PI * u), w = 2 * PI;
  double k[18] = {R * c, R * s, L * u, -w * R * s, w * R * c, 0, 0, 0, L,
                  -w * w * R * c, -w * w * R * s, 0, 0, 0, 0, 0, 0, 0};
  for (int i = 0; i < 18; i++)
    z[i] = k[i];
}

/* sphere of radius R: longitude a = u, colatitude b = v */
static void sphere(double R, double a, double b, double *z) {
  double ca = cos(a), sa = sin(a), cb = cos(b), sb = sin(b);
  double k[18] = {R * sb * ca, R * sb * sa, R * cb,
                  -R * sb * sa, R * sb * ca, 0,
                  R * cb * ca, R * cb * sa, -R * sb,
                  -R * sb * ca, -R * sb * sa, 0,
                  -R * cb * sa, R * cb * ca, 0,
                  -R * sb * ca, -R * sb * sa, -R * cb};
  for (int i = 0; i < 18; i++)
    z[i] = k[i];
}

static void fd_check(const char *name, memshell_grad_fn gf, memshell_hess_fn hf,
                     const double *z0, const double *ref, const double *xi,
                     const double *par) {
  enum { NZ = MEMSHELL_NK };
  double z[NZ], w, wh, g[NZ], gh[NZ], h[NZ * NZ], gp[NZ], gm[NZ], wp, wm;
  for (int i = 0; i < NZ; i++)
    z[i] = z0[i];
  if (gf(z, ref, xi, par, &w, g) || hf(z, ref, xi, par, &wh, gh, h)) {
    printf("FAIL %s: not finite\n", name);
    fails++;
    return;
  }
  check("grad and hess give the same W", wh, w, 1e-15);
  double gmax = 0, hmax = 0;
  for (int i = 0; i < NZ; i++) {
    check("grad and hess give the same g", gh[i], g[i], 1e-15);
    gmax = fmax(gmax, fabs(g[i]));
    for (int j = 0; j < NZ; j++)
      hmax = fmax(hmax, fabs(h[i * NZ + j]));
  }
  double gerr = 0, herr = 0, serr = 0;
  for (int j = 0; j < NZ; j++) {
    double step = 1e-5 * fmax(1.0, fabs(z0[j]));
    z[j] = z0[j] + step;
    gf(z, ref, xi, par, &wp, gp);
    z[j] = z0[j] - step;
    gf(z, ref, xi, par, &wm, gm);
    z[j] = z0[j];
    gerr = fmax(gerr, fabs((wp - wm) / (2 * step) - g[j]));
    for (int i = 0; i < NZ; i++) {
      herr = fmax(herr, fabs((gp[i] - gm[i]) / (2 * step) - h[i * NZ + j]));
      serr = fmax(serr, fabs(h[i * NZ + j] - h[j * NZ + i]));
    }
  }
  printf("%s: |g| %.3e, FD error %.3e; |h| %.3e, FD error %.3e\n", name, gmax,
         gerr, hmax, herr);
  if (!(gerr <= 1e-7 * gmax) || !(herr <= 1e-6 * hmax) || serr != 0) {
    printf("FAIL %s: derivative check (rel g %.3e, rel h %.3e, asym %.3e)\n",
           name, gerr / gmax, herr / hmax, serr);
    fails++;
  }
  /* a real derivative: the check must be able to fail */
  if (!(gmax > 0 && hmax > 0)) {
    printf("FAIL %s: zero derivatives\n", name);
    fails++;
  }
}

int main(void) {
  const memshell_problem *p = &memshell_problem_bending;
  double par[8], q[MEMSHELL_NQUANT], z[18], ref[18];
  for (int i = 0; i < p->n_param; i++)
    par[i] = p->params[i].value;
  check("ABI version", p->abi_version, MEMSHELL_ABI_VERSION, 0);
  check("n_param", p->n_param, 5, 0);

  /* cylinder: H = -1/(2R) (n = x_1 x x_2 outward), K = 0, J = R/R0,
   * I1 = (R/R0)^2 + 1 against a reference cylinder of radius R0 */
  double R = 3.7, R0 = 2.9, L = 5.0;
  cylinder(R, L, 0.3, z);
  cylinder(R0, L, 0.3, ref);
  p->quantities(z, ref, q);
  check("cylinder H", q[0], -1 / (2 * R), 1e-14);
  check("cylinder K", q[1], 0, 1e-14);
  check("cylinder J", q[2], R / R0, 1e-14);
  check("cylinder I1", q[3], R * R / (R0 * R0) + 1, 1e-14);
  check("cylinder nx", q[4], cos(2 * PI * 0.3), 1e-14);
  check("cylinder nz", q[6], 0, 1e-14);
  /* sphere (longitude, colatitude): n = x_1 x x_2 points inward,
   * H = 1/R, K = 1/R^2; J against a sphere of radius R0: (R/R0)^2 */
  sphere(R, 0.4, 1.1, z);
  sphere(R0, 0.4, 1.1, ref);
  p->quantities(z, ref, q);
  check("sphere H", q[0], 1 / R, 1e-14);
  check("sphere K", q[1], 1 / (R * R), 1e-14);
  check("sphere J", q[2], R * R / (R0 * R0), 1e-14);
  check("sphere I1", q[3], 2 * R * R / (R0 * R0), 1e-14);
  check("sphere nz", q[6], -cos(1.1), 1e-14);

  /* parameter functions */
  double dims[2], fv[2];
  p->surface_dims(par, dims);
  check("annulus inner", dims[0], 1, 0);
  check("annulus outer", dims[1], 6, 1e-15);
  p->fix_values(par, fv);
  check("fix outer z", fv[0], 0.15, 1e-15);
  check("fix inner x", fv[1], 0, 0);
  check("n_fix", p->n_fix, 2, 0);
  check("fix comp", p->fixes[0].comp, 2, 0);
  check("fix ring", p->fixes[0].ring, MEMSHELL_RING_OUTER, 0);

  /* derivatives at random kinematics near a sphere (a curved, stretched,
   * sheared state) */
  srand(12345);
  for (int trial = 0; trial < 5; trial++) {
    sphere(R, 0.4 + trial, 0.7 + 0.3 * trial, z);
    sphere(R0, 0.4 + trial, 0.7 + 0.3 * trial, ref);
    for (int i = 0; i < 18; i++) {
      z[i] *= 1 + 0.2 * (rand() / (double)RAND_MAX - 0.5);
      z[i] += 0.1 * (rand() / (double)RAND_MAX - 0.5);
    }
    double xi[2] = {0.1 + 0.15 * trial, 0.2 + 0.1 * trial};
    fd_check("energy", p->energy_grad, p->energy_hess, z, ref, xi, par);
    fd_check("edge", p->edges[0].grad, p->edges[0].hess, z, ref, xi, par);
  }
  if (fails)
    printf("%d failures\n", fails);
  else
    printf("kernel_test: all checks passed\n");
  return fails != 0;
}
