/*
 * specsolve.c -- solves a memc-generated problem (linked in, built with
 * -DMEMC_NO_MAIN) with the spec's own defaults through the public runtime
 * API, and compares its outputs with known values given as arguments:
 *
 *   specsolve NAME=VALUE:TOL[r|a] ...    r: relative, a: absolute error
 *
 * The values and tolerances live in tests/emit/expected.txt (one line per
 * output); each is an independent truth (closed form, table, or GSL), not
 * a recorded run.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "memrt.h"

extern const mrt_problem memc_problem;

int main(int argc, char **argv) {
  const mrt_problem *P = &memc_problem;
  mrt_options opt;
  mrt_options_default(&opt, P);
  opt.quiet = 1;
  double *par = calloc((size_t)(P->n_param + 1), sizeof *par);
  if (!par)
    return 2;
  for (int i = 0; i < P->n_param; i++)
    par[i] = P->param_default[i];
  mrt_sweep sw = {-1, 0, 0, 0};
  mrt_run run;
  int st = mrt_run_sweep(P, &opt, par, &sw, &run, NULL, NULL);
  int bad = 0;
  if (st != MRT_OK || run.n_steps != 1) {
    printf("%s: solve failed: %s: %s\n", P->name, mrt_status_name(st),
           run.rep.message);
    bad = 1;
  } else {
    const mrt_solution *s = &run.steps[0].sol;
    printf("%s: solved on %d nodes, rtol %g, atol %g\n", P->name,
           s->stats.nodes, opt.rtol, opt.atol);
    for (int a = 1; a < argc; a++) {
      char name[128];
      double want, tol;
      char kind;
      if (sscanf(argv[a], "%127[^=]=%lf:%lf%c", name, &want, &tol, &kind) !=
              4 ||
          (kind != 'r' && kind != 'a')) {
        printf("bad argument '%s' (NAME=VALUE:TOL[r|a])\n", argv[a]);
        bad++;
        continue;
      }
      int k = -1;
      for (int i = 0; i < P->n_output; i++)
        if (!strcmp(P->outputs[i].n.name, name))
          k = i;
      if (k < 0) {
        printf("no output '%s'\n", name);
        bad++;
        continue;
      }
      double got = s->out[k];
      double err = kind == 'r' ? fabs(got - want) / fabs(want)
                               : fabs(got - want);
      int ok = err <= tol;
      printf("  %-8s %.12g, want %.12g: %s error %.2e (tol %.1e) %s\n", name,
             got, want, kind == 'r' ? "rel" : "abs", err, tol,
             ok ? "ok" : "FAIL");
      bad += !ok;
    }
  }
  mrt_run_free(&run);
  free(par);
  printf("%s\n", bad ? "FAIL" : "PASS");
  return bad ? 1 : 0;
}
