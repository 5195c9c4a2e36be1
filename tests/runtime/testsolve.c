/*
 * testsolve.c -- the one test helper that calls into libmemrt (kept apart
 * from testutil.c so the Jacobian checks build without the solver).
 */
#include <stdio.h>
#include <string.h>

#include "testutil.h"

int tu_solve(const mrt_problem *P, const mrt_options *opt, const double *par,
             const int *nodes, mrt_solution *sol, mrt_report *rep) {
  memset(sol, 0, sizeof *sol);
  memset(rep, 0, sizeof *rep);
  int st = mrt_solution_guess(sol, P, par, nodes, rep);
  if (st != MRT_OK) {
    printf("%s: mrt_solution_guess: %s: %s\n", P->name, mrt_status_name(st),
           rep->message);
    return st;
  }
  mrt_solver *S = mrt_solver_new(P, opt, rep);
  if (!S) {
    printf("%s: mrt_solver_new failed: %s\n", P->name, rep->message);
    return rep->status ? rep->status : MRT_EINVAL;
  }
  st = mrt_solve(S, par, sol, rep);
  mrt_solver_free(S);
  printf("%s: solve %s (rtol %.1e atol %.1e fixed %d): nodes %d, newton %d, "
         "mesh passes %d, max residual %.3e, %.3f s%s%s\n",
         P->name, mrt_status_name(st), opt->rtol, opt->atol, opt->fixed_mesh,
         sol->stats.nodes, sol->stats.newton_iters, sol->stats.mesh_passes,
         sol->stats.max_residual, sol->stats.seconds, st ? ": " : "",
         st ? rep->message : "");
  return st;
}

