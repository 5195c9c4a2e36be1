/*
 * test_grade.c -- runtime.grade.*: mesh grading at a singular end or a
 * boundary layer at an end (mesh.c, graded_nodes).
 *
 * pole   tp_pole (y1' = 1/y1, exact y1 = sqrt(2t + eps^2), eps = 1e-4,
 *        the membrane pole's singularity) from a uniform 40-node mesh.
 * layer  tp_layer (eps y'' + y' = 0, eps = 1e-4, layer at x = 0) from a
 *        uniform 10-node mesh.
 * pole with mirk6 and lobatto3, layer with lobatto3, at rtol 1e-5.
 * (layer with mirk6 misses the 10 rtol error bound on 10 or 20 nodes
 * before and after this change; not a grading case.)  Asserted:
 *  - the solve converges with max interval defect <= rtol;
 *  - the error against the closed form, at the nodes and at 4000 points
 *    of the interpolant (half of them inside the layer), is below the
 *    bound printed (pole: |y1 - exact| <= 10 rtol, |y2 - exact|
 *    <= 10 rtol; layer: |y - exact| <= 10 rtol, |y' - exact| / max|y'| <=
 *    10 rtol);
 *  - the number of mesh passes is at most the bound in the table below.
 *    Before the grading (each pass halving the end interval while its
 *    defect fell by a factor 1.5-3 instead of the scheme's 2^5.5 or
 *    2^3.5) these solves took the passes in `before`; the bound sits
 *    below that for the pole, so a lost grading fails the test.  The
 *    exponential layer's worst interval is never the end interval twice
 *    (the whole layer is over the tolerance), so it is not graded: its
 *    bound is its old count, a check that the rule does not fire there.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "testutil.h"

typedef struct {
  const char *name;
  const mrt_problem *P;
  int scheme, nodes, before, max_passes;
} gcase;

static void pole_exact(double eps, double t, double *y) {
  y[0] = sqrt(2 * t + eps * eps);
  y[1] = (pow(2 * t + eps * eps, 1.5) - eps * eps * eps) / 3;
}

static void layer_exact(double eps, double x, double *y) {
  double d = -expm1(-1 / eps);
  y[0] = -expm1(-x / eps) / d;
  y[1] = exp(-x / eps) / (eps * d);
}

/* e[0], e[1]: the two error measures of the header */
static void errors(const mrt_problem *P, const double *par,
                   const mrt_solution *s, int pole, double *e) {
  const double eps = par[0];
  const double w = pole ? eps * eps : eps; /* the layer's width */
  const double scale = pole ? 1.0 : 1 / (eps * -expm1(-1 / eps));
  e[0] = e[1] = 0;
  for (int i = 0; i <= 4000 + s->n_total; i++) {
    double t, y[2], ye[2];
    if (i < s->n_total) {
      t = s->t[i];
      y[0] = s->y[2 * i], y[1] = s->y[2 * i + 1];
    } else {
      int j = i - s->n_total;
      t = j < 2000 ? j / 2000.0 : 50 * w * (j - 2000) / 2000.0;
      mrt_solution_eval(P, par, s, 0, t, y);
    }
    if (pole) {
      pole_exact(eps, t, ye);
      e[0] = fmax(e[0], fabs(y[0] - ye[0]));
      e[1] = fmax(e[1], fabs(y[1] - ye[1]));
    } else {
      layer_exact(eps, t, ye);
      e[0] = fmax(e[0], fabs(y[0] - ye[0]));
      e[1] = fmax(e[1], fabs(y[1] - ye[1]) / scale);
    }
  }
}

int main(int argc, char **argv) {
  static const gcase cases[] = {
      {"pole.mirk6", &tp_pole, MRT_SCHEME_MIRK6, 40, 16, 8},
      {"pole.lobatto3", &tp_pole, MRT_SCHEME_LOBATTO3, 40, 15, 9},
      {"layer.lobatto3", &tp_layer, MRT_SCHEME_LOBATTO3, 10, 9, 9},
  };
  const char *only = argc > 1 ? argv[1] : NULL;
  int bad = 0, ran = 0;
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
    const gcase *g = &cases[c];
    const int pole = g->P == &tp_pole;
    double par[1] = {1e-4}, e[2];
    int nodes[1] = {g->nodes};
    mrt_options opt;
    mrt_solution sol;
    mrt_report rep;
    if (only && strncmp(g->name, only, strlen(only)) != 0)
      continue;
    ran++;
    printf("--- %s\n", g->name);
    mrt_options_default(&opt, g->P);
    opt.quiet = 1;
    opt.rtol = 1e-5;
    opt.atol = 1e-8;
    opt.scheme = g->scheme;
    int st = tu_solve(g->P, &opt, par, nodes, &sol, &rep);
    if (!tu_req(st == MRT_OK, "%s: %s", g->name, mrt_status_name(st))) {
      errors(g->P, par, &sol, pole, e);
      printf("%s: %d passes (before the grading %d, bound %d), %d Newton "
             "iterations, %d nodes, first interval %.3g, max defect %.3g\n",
             g->name, sol.stats.mesh_passes, g->before, g->max_passes,
             sol.stats.newton_iters, sol.n_total, sol.t[1] - sol.t[0],
             sol.stats.max_residual);
      bad += tu_req(sol.stats.max_residual <= opt.rtol,
                    "max defect %.3g > rtol", sol.stats.max_residual);
      bad += tu_abs(pole ? "max |y1 - exact|" : "max |y - exact|",
                    e[0], 0, 10 * opt.rtol);
      bad += tu_abs(pole ? "max |y2 - exact|" : "max |y' - exact| / max|y'|",
                    e[1], 0, 10 * opt.rtol);
      bad += tu_req(sol.stats.mesh_passes <= g->max_passes,
                    "%d mesh passes > %d", sol.stats.mesh_passes,
                    g->max_passes);
    } else {
      bad++;
    }
    mrt_solution_free(&sol);
  }
  bad += tu_req(ran > 0, "no case matches '%s'", only ? only : "");
  printf("%s\n", bad ? "FAILED" : "ok");
  return bad ? 1 : 0;
}
