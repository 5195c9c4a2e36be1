/*
 * test_interval.c -- runtime.interval: mrt_solution_interval_at (the
 * merge walk of arc.c and sweep.c, solution.c) against the truth of a
 * linear scan and against mrt_solution_interval's binary search.
 *
 * Meshes of 1 to 3 phases, 2 to 400 nodes per phase, strictly ascending
 * tau from 0 to 1 (uniform, random, geometrically graded towards either
 * end).  For each mesh the queries are the nodes of another such mesh
 * (ascending, as the callers visit them), the mesh's own nodes, values
 * just above and below nodes (nextafter), 0, 1 and values outside [0, 1]
 * (clamped).  The walk, hinted by the previous query's interval, must
 * return
 *   - the interval of the scan: the largest lo in [off[k], last - 1] with
 *     tau[lo] <= clamp(q) (last = off[k+1] - 1),
 *   - that lo and u bitwise equal to the binary search's,
 *   - the same for a random hint (valid, stale, out of range, another
 *     phase's), and it must leave the hint at lo.
 * A walk that stopped one node short or ran one too far, or mishandled a
 * stale hint, fails the first check.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mrt_internal.h"
#include "urand.h"

static unsigned long long rng = 88172645463325252ULL;
static double urand(void) { return tu_urand(&rng); }

/* nodes of one phase, strictly ascending from 0 to 1 */
static void phase_mesh(double *tau, int np, int kind) {
  int i;
  tau[0] = 0.0;
  for (i = 1; i < np; i++) {
    double s = (double)i / (np - 1);
    if (kind == 1)
      s = (i + 0.8 * (urand() - 0.5)) / (np - 1);
    else if (kind == 2)
      s = pow(s, 3.0);
    else if (kind == 3)
      s = 1.0 - pow(1.0 - s, 3.0);
    tau[i] = s;
  }
  tau[np - 1] = 1.0;
  for (i = 1; i < np; i++)
    if (!(tau[i] > tau[i - 1]))
      tau[i] = nextafter(tau[i - 1], 2.0);
  tau[np - 1] = 1.0;
}

static int fails, checks;

static int scan(const mrt_solution *s, int k, double q) {
  const int last = s->off[k + 1] - 1;
  int lo = s->off[k], i;
  if (q <= 0.0)
    q = 0.0;
  if (q >= 1.0)
    q = 1.0;
  for (i = s->off[k]; i < last; i++)
    if (s->tau[i] <= q)
      lo = i;
  return lo;
}

static void check(const mrt_solution *s, int k, double q, int *hint,
                  const char *what) {
  double ub, uw;
  const int hin = *hint;
  int lt = scan(s, k, q);
  int lb = mrt_solution_interval(s, k, q, &ub);
  int lw = mrt_solution_interval_at(s, k, q, hint, &uw);
  checks++;
  if (lw != lt || lw != lb || memcmp(&ub, &uw, sizeof ub) != 0 ||
      *hint != lw) {
    if (fails++ < 10)
      fprintf(stderr,
              "FAIL %s: phase %d q %.17g hint %d: walk %d (u %.17g, hint "
              "now %d), search %d (u %.17g), scan %d\n",
              what, k, q, hin, lw, uw, *hint, lb, ub, lt);
  }
}

int main(void) {
  int trial;
  for (trial = 0; trial < 300; trial++) {
    const int m = 1 + trial % 3;
    int off[4], k, np[3], N = 0;
    double *tau, *qt;
    mrt_solution s;
    memset(&s, 0, sizeof s);
    for (k = 0; k < m; k++) {
      np[k] = 2 + (int)(urand() * (trial % 5 == 0 ? 3 : 399));
      N += np[k];
    }
    tau = malloc(sizeof(double) * (size_t)N);
    qt = malloc(sizeof(double) * 1000);
    if (!tau || !qt)
      return 2;
    off[0] = 0;
    for (k = 0; k < m; k++) {
      phase_mesh(tau + off[k], np[k], (trial + k) % 4);
      off[k + 1] = off[k] + np[k];
    }
    s.n_phase = m;
    s.n_total = N;
    s.n_state = 1;
    s.off = off;
    s.tau = tau;
    for (k = 0; k < m; k++) {
      int nq = 2 + (int)(urand() * 500), i, hint = -1;
      /* another mesh's nodes, ascending */
      phase_mesh(qt, nq, (trial + k + 1) % 4);
      for (i = 0; i < nq; i++)
        check(&s, k, qt[i], &hint, "other mesh");
      /* the own nodes, and just either side of them */
      hint = -1;
      for (i = off[k]; i < off[k + 1]; i++) {
        check(&s, k, nextafter(tau[i], -1.0), &hint, "below node");
        check(&s, k, tau[i], &hint, "node");
        check(&s, k, nextafter(tau[i], 2.0), &hint, "above node");
      }
      /* clamped values, from a fresh and from an end hint */
      hint = -1;
      check(&s, k, -0.5, &hint, "below 0");
      check(&s, k, 1.5, &hint, "above 1");
      check(&s, k, 1.0, &hint, "1");
      hint = off[k + 1] - 2;
      check(&s, k, 0.0, &hint, "0 from the end");
      /* random queries with random hints (stale, out of range, others') */
      for (i = 0; i < 200; i++) {
        double q = urand() * 1.2 - 0.1;
        hint = (int)(urand() * (N + 4)) - 2;
        check(&s, k, q, &hint, "random hint");
      }
    }
    free(tau);
    free(qt);
  }
  printf("interval: %d checks, %d failures\n", checks, fails);
  return fails ? 1 : 0;
}
