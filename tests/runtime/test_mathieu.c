/*
 * test_mathieu.c -- runtime.mathieu: bvp4c's Mathieu example.  From the
 * guess y = cos 4x, lambda = 15 on 10 nodes the solver must find the
 * characteristic value a_4(5) = 17.0965817 (Abramowitz & Stegun; also
 * computed here with GSL's independent gsl_sf_mathieu_a):
 *   tight tolerance (rtol 1e-9, atol 1e-12; argv[1] overrides rtol):
 *   1e-7 relative,
 *   default tolerance (rtol 1e-3, atol 1e-6): 1e-3 relative.
 * The outputs check the aggregates too: y(pi) = ce_4(pi)/ce_4(0) = 1 and
 * int_0^pi y^2 = (pi/2) / ce_4(0)^2 (GSL's normalisation int_0^2pi ce^2 =
 * pi).
 */
#include <gsl/gsl_sf_mathieu.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "testutil.h"

int main(int argc, char **argv) {
  const mrt_problem *P = &tp_mathieu;
  double par[1] = {5.0};
  const double a4 = 17.0965817;
  int bad = 0;

  gsl_sf_result a4g, ce0;
  gsl_sf_mathieu_a_e(4, par[0], &a4g);
  gsl_sf_mathieu_ce_e(4, par[0], 0.0, &ce0);
  bad += tu_rel("GSL a_4(5) vs table 17.0965817", a4g.val, a4, 1e-8);
  double norm2 = 0.5 * TU_PI / (ce0.val * ce0.val);

  mrt_options opt;
  mrt_solution sol;
  mrt_report rep;

  mrt_options_default(&opt, P);
  opt.quiet = 1;
  opt.rtol = argc > 1 ? atof(argv[1]) : 1e-9;
  opt.atol = opt.rtol * 1e-3;
  int st = tu_solve(P, &opt, par, NULL, &sol, &rep);
  bad += tu_req(st == MRT_OK, "tight solve status %s", mrt_status_name(st));
  if (st == MRT_OK) {
    bad += tu_rel("tight: lambda vs a_4(5)", sol.unk[0], a4, 1e-7);
    bad += tu_rel("tight: lambda vs GSL a_4(5)", sol.unk[0], a4g.val, 1e-7);
    bad += tu_rel("tight: output lambda", sol.out[0], sol.unk[0], 1e-15);
    bad += tu_abs("tight: y(pi)", sol.out[1], 1.0, 1e-7);
    bad += tu_rel("tight: int y^2", sol.out[2], norm2, 1e-7);
    printf("tight: %d nodes\n", sol.stats.nodes);
  }
  mrt_solution_free(&sol);

  mrt_options_default(&opt, P);
  opt.quiet = 1;
  st = tu_solve(P, &opt, par, NULL, &sol, &rep);
  bad += tu_req(st == MRT_OK, "default solve status %s", mrt_status_name(st));
  if (st == MRT_OK) {
    bad += tu_rel("default: lambda vs a_4(5)", sol.unk[0], a4, 1e-3);
    printf("default: %d nodes\n", sol.stats.nodes);
  }
  mrt_solution_free(&sol);
  printf("%s\n", bad ? "FAIL" : "PASS");
  return bad ? 1 : 0;
}
