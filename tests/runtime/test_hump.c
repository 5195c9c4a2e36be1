/*
 * test_hump.c -- runtime.hump: a sweep's continuity test must not reject
 * the steps of a smooth branch over an extremum of a component that grew
 * from zero (sweep.c, the running scales; docs/runtime.md, Sweeps).
 *
 * The problem: y' = 0, y(0) = u, u = A lambda (2 - lambda) with A = 25 and
 * the unknown u, swept lambda 0 -> 2 in 20 steps.  The branch is the
 * parabola u = y = A lambda (2 - lambda), exact on every mesh: no fold, no
 * branch point (dg/d(y, u) is regular), so every step must be kept at
 * its planned value without a halving, u = A lambda (2 - lambda) to 1e-10.
 * At the start y and u are 0, so their scales were max(1, 0) = 1 for the
 * whole sweep; in those units the secant of the step 1 -> 1.1 (u changes
 * by 0.25, the parameter, scaled by the range 2, by 0.05) makes
 * atan(5) = 1.37 rad with the tangent at lambda = 1 (dx/dp = 0), far
 * beyond the continuity test's 0.35 rad: steps 10 and 11 were halved
 * once and five times (the tube's collar pressure, about 22 at its
 * maximum near r_p = 14.5 nm, made `./tube --sweep r_p=20:4:80` halve
 * there and near its minimum at 4.25 nm).  Scaled by the branch's running
 * maximum (21 from lambda = 0.6 on: a scale follows a magnitude that
 * exceeds it by 20%) the secants near the top make about 0.24 rad with
 * the tangents at their ends.
 * The problem's Jacobians are checked against differences first.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "testutil.h"

#define AMP 25.0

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
  (void)phase, (void)t, (void)y, (void)par, (void)unk;
  f[0] = 0.0;
}

static void rhs_jac(int phase, double t, const double *y, const double *par,
                    const double *unk, double *dfdy, double *dfdu,
                    double *dfdt) {
  (void)phase, (void)t, (void)y, (void)par, (void)unk;
  dfdy[0] = 0.0;
  dfdu[0] = 0.0;
  dfdt[0] = 0.0;
}

static void bc(const double *e, const double *par, const double *unk,
               double *g) {
  g[0] = e[0] - unk[0];
  g[1] = unk[0] - AMP * par[0] * (2.0 - par[0]);
}

static void bc_jac(const double *e, const double *par, const double *unk,
                   double *dgde, double *dgdu) {
  (void)e, (void)par, (void)unk;
  dgde[0] = 1.0, dgde[1] = 0.0; /* d g0 / d(y(0), y(1)) */
  dgde[2] = 0.0, dgde[3] = 0.0;
  dgdu[0] = -1.0;
  dgdu[1] = 1.0;
}

static void rhs_pjac(int phase, double t, const double *y, const double *par,
                     const double *unk, double *dfdp) {
  (void)phase, (void)t, (void)y, (void)par, (void)unk;
  dfdp[0] = 0.0;
}

static void bc_pjac(const double *e, const double *par, const double *unk,
                    double *dgdp) {
  (void)e, (void)unk;
  dgdp[0] = 0.0;
  dgdp[1] = -AMP * (2.0 - 2.0 * par[0]);
}

static void bounds_pjac(const double *par, const double *unk, double *dstart,
                        double *dlen) {
  (void)par, (void)unk;
  dstart[0] = 0.0;
  dlen[0] = 0.0;
}

static const mrt_name states[1] = {{"y", "", "y", 4}};
static const mrt_name params[1] = {{"lambda", "", "the load", 2}};
static const mrt_name unknowns[1] = {{"u", "", "the hump", 3}};
static const double param_default[1] = {0.0};
static const mrt_output_info outputs[] = {{{"u", "", "u", 8}, -1, -1}};
static const mrt_phase_info phases[] = {{"unit", 3, 5, 0.0}};
static const int rhs_line[1] = {5};
static const int bc_line[2] = {6, 7};
static const char *const bc_text[2] = {"y(0) = u",
                                       "u = 25 lambda (2 - lambda)"};

static const mrt_problem tp_hump = {
    .abi_version = MRT_ABI_VERSION,
    .name = "hump",
    .spec_file = "tests/runtime/test_hump.c",
    .indep = "x",
    .n_state = 1, .n_param = 1, .n_unknown = 1, .n_phase = 1, .n_bc = 2,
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
  double par[1] = {0.0};
  mrt_options opt;
  mrt_run run;
  mrt_sweep sw = {0, 0.0, 2.0, steps};
  int bad = 0, i, st;
  mrt_options_default(&opt, &tp_hump);
  opt.quiet = 1;
  opt.rtol = 1e-6;
  opt.atol = 1e-9;
  memset(&run, 0, sizeof run);
  st = mrt_run_sweep(&tp_hump, &opt, par, &sw, &run, NULL, NULL);
  printf("sweep lambda 0 -> 2 in %d steps: %s, %d of %d kept; %s\n", steps,
         mrt_status_name(st), run.n_steps, run.planned, run.rep.message);
  bad += tu_req(st == MRT_OK, "status %s", mrt_status_name(st));
  bad += tu_req(run.n_steps == steps + 1, "%d steps kept, want %d",
                run.n_steps, steps + 1);
  for (i = 0; i < run.n_steps; i++) {
    const mrt_step *s = &run.steps[i];
    const double lam = 2.0 * i / steps, want = AMP * lam * (2.0 - lam);
    printf("  lambda %-5.3g u %-12.9g (exact %-12.9g) halvings %d\n",
           s->value, s->sol.out[0], want, s->halvings);
    bad += tu_abs("step value", s->value, lam, 1e-12);
    bad += tu_abs("u", s->sol.out[0], want, 1e-10);
    bad += tu_req(s->halvings == 0, "step %d (lambda %g) was halved %d times",
                  i, s->value, s->halvings);
  }
  mrt_run_free(&run);
  return bad;
}

int main(void) {
  double par[1] = {0.7};
  int bad = tu_check_jac(&tp_hump, par, 4, 7u, NULL);
  bad += tu_check_struct(&tp_hump);
  bad += sweep(20);
  printf("%s\n", bad ? "FAIL" : "ok");
  return bad ? 1 : 0;
}
