/*
 * test_skipend.c -- runtime.skipend: a sweep that ends (a later step
 * fails) right after points kept without a tangent of their own gives
 * each of them its own determinant sign (sweep.c, the end of
 * mrt_sweep_from; docs/runtime.md, "Points without a tangent").
 *
 * The problem: y' = 0, y(0) = u, u = lambda (the unknown u), a straight
 * branch (constant tangent, so the sweep skips the tangent at up to two
 * points in a row), whose right-hand side is NaN for lambda > c
 * (parameter c, not swept).  Swept lambda 0 -> 2 in n steps, n = 12 ..
 * 23, with c the planned value of step n/2 + 1: every step beyond c fails
 * whatever the halving tries, so the sweep must stop with MRT_ESTEP
 * keeping exactly the planned values up to c (u = lambda to 1e-8, the
 * Newton stop being 1e-9), each
 * with a known determinant sign, the same at every kept step.  Across
 * the step counts the last kept points are, in turn, a point with a
 * tangent, one without after one with, and the second in a row without
 * (checked on the MRT_SOLVE_TRACE build's "trace skip end" lines: lag 1
 * and lag 2 both occur).  The problem's Jacobians are checked against
 * differences first.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "testutil.h"

static void bounds(const double *par, const double *unk, double *start,
                   double *len) {
  (void)par, (void)unk;
  start[0] = 0.0;
  len[0] = 1.0;
}

static void bounds_jac(const double *par, const double *unk, double *dstart,
                       double *dlen) {
  (void)par, (void)unk;
  dstart[0] = 0.0;
  dlen[0] = 0.0;
}

static void rhs(int phase, double t, const double *y, const double *par,
                const double *unk, double *f) {
  (void)phase, (void)t, (void)y, (void)unk;
  f[0] = par[0] > par[1] ? NAN : 0.0;
}

static void rhs_jac(int phase, double t, const double *y, const double *par,
                    const double *unk, double *dfdy, double *dfdu,
                    double *dfdt) {
  (void)phase, (void)t, (void)y, (void)unk;
  dfdy[0] = par[0] > par[1] ? NAN : 0.0;
  dfdu[0] = 0.0;
  dfdt[0] = 0.0;
}

static void bc(const double *e, const double *par, const double *unk,
               double *g) {
  g[0] = e[0] - unk[0];
  g[1] = unk[0] - par[0];
}

static void bc_jac(const double *e, const double *par, const double *unk,
                   double *dgde, double *dgdu) {
  (void)e, (void)par, (void)unk;
  dgde[0] = 1.0, dgde[1] = 0.0;
  dgde[2] = 0.0, dgde[3] = 0.0;
  dgdu[0] = -1.0;
  dgdu[1] = 1.0;
}

static void rhs_pjac(int phase, double t, const double *y, const double *par,
                     const double *unk, double *dfdp) {
  (void)phase, (void)t, (void)y, (void)par, (void)unk;
  dfdp[0] = dfdp[1] = 0.0;
}

static void bc_pjac(const double *e, const double *par, const double *unk,
                    double *dgdp) {
  (void)e, (void)par, (void)unk;
  dgdp[0] = 0.0, dgdp[1] = 0.0; /* d g0 / d(lambda, c) */
  dgdp[2] = -1.0, dgdp[3] = 0.0;
}

static void bounds_pjac(const double *par, const double *unk, double *dstart,
                        double *dlen) {
  (void)par, (void)unk;
  dstart[0] = dstart[1] = 0.0;
  dlen[0] = dlen[1] = 0.0;
}

static const mrt_name states[1] = {{"y", "", "y", 4}};
static const mrt_name params[2] = {{"lambda", "", "the load", 2},
                                   {"c", "", "the cliff", 3}};
static const mrt_name unknowns[1] = {{"u", "", "u", 5}};
static const double param_default[2] = {0.0, 1.0};
static const mrt_output_info outputs[] = {{{"u", "", "u", 8}, -1, -1}};
static const mrt_phase_info phases[] = {{"unit", 3, 5, 0.0}};
static const int rhs_line[1] = {6};
static const int bc_line[2] = {7, 8};
static const char *const bc_text[2] = {"y(0) = u", "u = lambda"};

static const mrt_problem tp_cliff = {
    .abi_version = MRT_ABI_VERSION,
    .name = "cliff",
    .spec_file = "tests/runtime/test_skipend.c",
    .indep = "x",
    .n_state = 1, .n_param = 2, .n_unknown = 1, .n_phase = 1, .n_bc = 2,
    .n_output = 1, .n_oexpr = 1, .n_agg = 1,
    .states = states, .params = params, .unknowns = unknowns,
    .outputs = outputs, .phases = phases, .param_default = param_default,
    .bounds = bounds, .bounds_jac = bounds_jac,
    .rhs = rhs, .rhs_jac = rhs_jac,
    .rhs_pjac = rhs_pjac, .bc_pjac = bc_pjac, .bounds_pjac = bounds_pjac,
    .bc = bc, .bc_jac = bc_jac,
    .bc_mask_ends = tu_mask_ya, .bc_mask_unk = tu_mask_u,
    .unknown_guess = tu_unknown_u0, .guess = tu_guess_y0,
    .oexpr = tu_oexpr_y, .aggs = tu_agg_end_y, .output = tu_output_u,
    .rhs_line = rhs_line, .bc_line = bc_line, .bc_text = bc_text,
};

static int sweep(int steps) {
  const int kc = steps / 2 + 1; /* the last step that can converge */
  double par[2] = {0.0, 2.0 * kc / steps};
  mrt_options opt;
  mrt_run run;
  mrt_sweep sw = {0, 0.0, 2.0, steps};
  int bad = 0, i, st, sign0;
  mrt_options_default(&opt, &tp_cliff);
  opt.quiet = 1;
  opt.rtol = 1e-6;
  opt.atol = 1e-9;
  memset(&run, 0, sizeof run);
  st = mrt_run_sweep(&tp_cliff, &opt, par, &sw, &run, NULL, NULL);
  printf("sweep lambda 0 -> 2 in %d steps, NaN beyond %g: %s, %d kept\n",
         steps, par[1], mrt_status_name(st), run.n_steps);
  bad += tu_req(st == MRT_ESTEP, "status %s, want %s", mrt_status_name(st),
                mrt_status_name(MRT_ESTEP));
  bad += tu_req(run.n_steps == kc + 1, "%d steps kept, want %d", run.n_steps,
                kc + 1);
  sign0 = run.n_steps > 0 ? run.steps[0].sol.stats.det_sign : 0;
  bad += tu_req(sign0 != 0, "no determinant sign at the start");
  for (i = 0; i < run.n_steps; i++) {
    const mrt_step *s = &run.steps[i];
    const double lam = 2.0 * i / steps;
    bad += tu_abs("step value", s->value, lam, 1e-12);
    bad += tu_abs("u", s->sol.out[0], lam, 1e-8);
    bad += tu_req(s->sol.stats.det_sign == sign0,
                  "step %d (lambda %g): det sign %d, want %d", i, s->value,
                  s->sol.stats.det_sign, sign0);
  }
  mrt_run_free(&run);
  return bad;
}

int main(void) {
  double par[2] = {0.7, 1.0};
  int bad = tu_check_jac(&tp_cliff, par, 4, 7u, NULL), n;
  bad += tu_check_struct(&tp_cliff);
  for (n = 12; n <= 23; n++)
    bad += sweep(n);
  printf("%s\n", bad ? "FAIL" : "ok");
  return bad ? 1 : 0;
}
