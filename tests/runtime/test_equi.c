/*
 * test_equi.c -- runtime.equi: mrt_mesh_equi_above (mesh.c), the
 * coarsening-ahead test of mrt_solver_premesh, against the count of
 * mrt_mesh_equi it stands for.
 *
 * The truth is mrt_mesh_equi(S, off, tau, defect, target, 0) > limit;
 * mrt_mesh_equi_above must give the same verdict for every limit, and
 * where it counts exactly (*total >= 0) the same count.  It settles most
 * cases from lower bounds of the weights (no pow), so the cases put the
 * limit at the exact count and one or two either side (where a bound
 * that is too high would say "above" wrongly) as well as far off.
 * Defects: log-uniform over 1e-8 .. 1e3 times the target (equidistributed
 * meshes have them near the target), some below the merge floor, exact
 * zeros, negative and NaN values (pow gives 0 or NaN there: the weight's
 * floor), subnormal and huge ones (no cached bound: counted exactly),
 * powers of two times the target (where the bound is the weight within
 * 1e-12: a bound 0.1% too high says "above" wrongly there);
 * 1-3 phases of 2-400 intervals; both schemes' exponents (3.5, 5.5).  It
 * must also settle every limit 3% or more below the count without
 * counting (the bounds are within ~1% of the weights; else it saves
 * nothing).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "solver.h"
#include "urand.h"

static unsigned long long rng = 0xD1B54A32D192ED03ULL;
static double urand(void) { return tu_urand(&rng); }

static double draw_defect(double target, int kind) {
  const double r = urand();
  if (kind == 1 && r < 0.05)
    return 0.0;
  if (kind == 1 && r < 0.08)
    return -target * urand();
  if (kind == 1 && r < 0.09)
    return NAN;
  if (kind == 2 && r < 0.02)
    return 1e-310 * urand(); /* subnormal */
  if (kind == 2 && r < 0.04)
    return target * 1e60 * (1.0 + urand()); /* beyond the cached exponents */
  if (kind == 3) /* near the target: a mesh equidistributed for it */
    return target * pow(10.0, 0.6 * (urand() - 0.5));
  if (kind == 4) /* target 2^j: there the bound is the weight within 1e-12 */
    return ldexp(target, (int)floor(-10.0 + 16.0 * r));
  return target * pow(10.0, -8.0 + 11.0 * r);
}

int main(void) {
  mrt_solver S;
  int c, fails = 0, checks = 0, settled = 0, far = 0, far_settled = 0;
  memset(&S, 0, sizeof S);
  for (c = 0; c < 3000; c++) {
    const int m = 1 + c % 3, kind = (c / 3) % 5;
    const double rtol = 1e-5, target = 0.1 * rtol;
    int off[4], k, N = 0, exact, d;
    double *defect, *tau;
    S.C.m = m;
    S.C.sch = (c / 12) % 2 ? mrt_scheme_mirk6() : mrt_scheme_lobatto3();
    S.merge_floor = (c / 24) % 2 ? 1e-6 * rtol : 0.0;
    off[0] = 0;
    for (k = 0; k < m; k++) {
      const int nint = 1 + (int)(urand() * 400);
      off[k + 1] = off[k] + nint + 1;
    }
    N = off[m];
    defect = malloc(sizeof(double) * (size_t)N);
    tau = malloc(sizeof(double) * (size_t)N);
    for (k = 0; k < m; k++) {
      int p;
      for (p = off[k]; p < off[k + 1]; p++)
        tau[p] = (double)(p - off[k]) / (off[k + 1] - 1 - off[k]);
      for (p = off[k]; p < off[k + 1] - 1; p++)
        defect[p - k] = draw_defect(target, kind);
    }
    exact = mrt_mesh_equi(&S, off, tau, defect, target, 0);
    for (d = -4; d <= 4; d++) {
      const int limit = d == -4 ? exact - 1 - (int)(urand() * exact)
                        : d == 4 ? exact + 1 + (int)(urand() * exact)
                                 : exact + d;
      int total = -7;
      const int got = mrt_mesh_equi_above(&S, off, tau, defect, target, limit,
                                          &total);
      const int want = exact > limit;
      checks++;
      if (total == -1)
        settled++;
      if (d == -4 && kind != 2 && limit < 0.97 * exact - 2) {
        far++;
        far_settled += total == -1;
      }
      if (got != want || (total != -1 && total != exact) ||
          (total == -1 && !got)) {
        if (fails < 10)
          printf("FAIL case %d (m %d kind %d e %g): limit %d, exact count %d: "
                 "above %d (want %d), total %d\n",
                 c, m, kind, S.C.sch->defect_exp, limit, exact, got, want,
                 total);
        fails++;
      }
    }
    free(defect);
    free(tau);
  }
  printf("equi: %d verdicts, %d settled by the bounds (%d of the %d limits "
         "3%% or more below the count); %d failure(s)\n",
         checks, settled, far_settled, far, fails);
  /* the bounds are within ~1% of the weights: a limit 3% below the count
   * is settled without counting */
  if (far_settled < far) {
    printf("FAIL: the bounds left %d of %d far limits to the count\n",
           far - far_settled, far);
    fails++;
  }
  return fails != 0;
}
