/*
 * test_sweep_nan.c -- runtime.sweep_nan: a sweep whose step must fail.
 * u'' = -sqrt(1 - p) is NaN for every p > 1, so sweeping p over
 * 0, 0.5, 1, 1.5, 2 must stop at 1.5 whatever the step halving tries:
 * status MRT_ESTEP, three converged steps kept (checked against the exact
 * integral of u, sqrt(1 - p)/12), failed_value 1.5, and a message naming
 * 1.5 and spec line 23 of the NaN row (ODE row of state up).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "testutil.h"

int main(void) {
  const mrt_problem *P = &tp_nanrhs;
  double par[1] = {0.0};
  mrt_options opt;
  mrt_run run;
  mrt_sweep sw = {0, 0.0, 2.0, 4};
  int bad = 0;
  mrt_options_default(&opt, P);
  opt.quiet = 1;
  memset(&run, 0, sizeof run);
  int st = mrt_run_sweep(P, &opt, par, &sw, &run, NULL, NULL);
  printf("sweep status %s, %d steps kept of %d planned, failed step %d at "
         "%g\nmessage: %s\nrow kind %d, phase %d, index %d, line %d\n",
         mrt_status_name(st), run.n_steps, run.planned, run.failed_step,
         run.failed_value, run.rep.message, run.rep.row_kind, run.rep.phase,
         run.rep.index, run.rep.line);
  bad += tu_req(st == MRT_ESTEP, "status %s, want MRT_ESTEP",
                mrt_status_name(st));
  bad += tu_req(run.rep.status == st, "run.rep.status %d != returned %d",
                run.rep.status, st);
  bad += tu_req(run.n_steps == 3, "n_steps %d, want 3", run.n_steps);
  bad += tu_req(run.planned == 5, "planned %d, want 5", run.planned);
  bad += tu_req(run.failed_step == 3, "failed_step %d, want 3",
                run.failed_step);
  bad += tu_abs("failed_value", run.failed_value, 1.5, 0.0);
  bad += tu_req(strstr(run.rep.message, "1.5") != NULL,
                "message does not name the step value 1.5");
  bad += tu_req(strstr(run.rep.message, "23") != NULL,
                "message does not name spec line 23");
  bad += tu_req(run.rep.line == 23, "rep.line %d, want 23", run.rep.line);
  bad += tu_req(run.rep.row_kind == 1 && run.rep.index == 1,
                "rep row kind %d index %d, want ODE row 1", run.rep.row_kind,
                run.rep.index);
  for (int i = 0; i < run.n_steps && i < 3; i++) {
    char what[64];
    double p = 0.5 * i;
    snprintf(what, sizeof what, "step %d (p = %g): value", i, p);
    bad += tu_abs(what, run.steps[i].value, p, 1e-15);
    snprintf(what, sizeof what, "step %d: int u = sqrt(1-p)/12", i);
    bad += tu_abs(what, run.steps[i].sol.out[0], sqrt(1 - p) / 12, 1e-10);
  }
  mrt_run_free(&run);
  printf("%s\n", bad ? "FAIL" : "PASS");
  return bad ? 1 : 0;
}
