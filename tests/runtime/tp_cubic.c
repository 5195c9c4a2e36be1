/*
 * tp_cubic.c -- the smallest S-shaped solution curve: y' = w, w' = 0,
 * w(0) = 0, y(1)^3 - y(1) = lambda, so y is the constant c with
 * c^3 - c = lambda.  The lower branch (c < -1/sqrt 3) ends at the fold
 * lambda = 2/(3 sqrt 3) = 0.3849; beyond it only the upper branch exists,
 * and the collocation Jacobian (~ 3c^2 - 1) has the SAME sign on both
 * outer branches.  A natural-parameter sweep that steps over the fold and
 * converges on the upper branch is a silent branch jump the det sign
 * cannot see; only the jump detector (jump_factor) can.
 */
#include <math.h>

#include "testutil.h"

enum { N = 2, NE = 2 * N };

static void bounds(const double *par, const double *unk, double *start,
                   double *len) {
  (void)par, (void)unk;
  start[0] = 0.0;
  len[0] = 1.0;
}

static void rhs(int phase, double t, const double *y, const double *par,
                const double *unk, double *f) {
  (void)phase, (void)t, (void)par, (void)unk;
  f[0] = y[1];
  f[1] = 0.0;
}

static void rhs_jac(int phase, double t, const double *y, const double *par,
                    const double *unk, double *dfdy, double *dfdu,
                    double *dfdt) {
  (void)phase, (void)t, (void)y, (void)par, (void)unk, (void)dfdu;
  dfdy[0] = 0, dfdy[1] = 1;
  dfdy[2] = 0, dfdy[3] = 0;
  dfdt[0] = dfdt[1] = 0;
}

static void bc(const double *e, const double *par, const double *unk,
               double *g) {
  (void)unk;
  double c = e[N];
  g[0] = e[1];
  g[1] = c * c * c - c - par[0];
}

static void bc_jac(const double *e, const double *par, const double *unk,
                   double *dgde, double *dgdu) {
  (void)par, (void)unk, (void)dgdu;
  double c = e[N];
  for (int i = 0; i < 2 * NE; i++) dgde[i] = 0;
  dgde[1] = 1;
  dgde[NE + N] = 3 * c * c - 1;
}

/* parameter Jacobians (ABI 2) */
static void rhs_pjac(int phase, double t, const double *y, const double *par,
                     const double *unk, double *dfdp) {
  (void)phase, (void)t, (void)y, (void)par, (void)unk;
  dfdp[0] = 0.0;
  dfdp[1] = 0.0;
}

static void bc_pjac(const double *e, const double *par, const double *unk,
                    double *dgdp) {
  (void)e, (void)par, (void)unk;
  dgdp[0] = 0.0;
  dgdp[1] = -1.0;
}

static void bounds_pjac(const double *par, const double *unk, double *dstart,
                        double *dlen) {
  (void)par, (void)unk;
  dstart[0] = 0.0;
  dlen[0] = 0.0;
}

static const unsigned char mask_ends[2 * NE] = {0, 1, 0, 0, 0, 0, 1, 0};

/* on the lower branch at the default lambda = -1 (c = -1.3247) */
static void guess(int phase, double t, const double *par, const double *unk,
                  double *y) {
  (void)phase, (void)t, (void)par, (void)unk;
  y[0] = -1.3;
  y[1] = 0.0;
}

static void oexpr(int phase, double t, const double *y, const double *par,
                  const double *unk, double *q) {
  (void)phase, (void)t, (void)par, (void)unk;
  q[0] = y[0];
}

static const mrt_agg aggs[] = {{MRT_AGG_END, 0, 0}};

static void output(const double *agg, const double *par, const double *unk,
                   double *out) {
  (void)par, (void)unk;
  out[0] = agg[0];
}

static const mrt_name states[N] = {
    {"y", "", "the constant c", 4},
    {"w", "", "dy/dx", 5},
};
static const mrt_name params[] = {{"lambda", "", "load", 2}};
static const double param_default[] = {-1.0};
static const mrt_output_info outputs[] = {{{"c", "", "y(1)", 10}, -1, -1}};
static const mrt_phase_info phases[] = {{"unit", 3, 5, 0.0}};
static const int rhs_line[N] = {6, 7};
static const int bc_line[2] = {8, 9};
static const char *const bc_text[2] = {"w(0) = 0", "y(1)^3 - y(1) = lambda"};

const mrt_problem tp_cubic = {
    .abi_version = MRT_ABI_VERSION,
    .name = "cubic",
    .spec_file = "tests/runtime/tp_cubic.c",
    .indep = "x",
    .n_state = N, .n_param = 1, .n_phase = 1, .n_bc = 2,
    .n_output = 1, .n_oexpr = 1, .n_agg = 1,
    .states = states, .params = params,
    .outputs = outputs, .phases = phases, .param_default = param_default,
    .bounds = bounds,
    .rhs = rhs, .rhs_jac = rhs_jac,
    .rhs_pjac = rhs_pjac, .bc_pjac = bc_pjac, .bounds_pjac = bounds_pjac,
    .bc = bc, .bc_jac = bc_jac,
    .bc_mask_ends = mask_ends,
    .guess = guess,
    .oexpr = oexpr, .aggs = aggs, .output = output,
    .rhs_line = rhs_line, .bc_line = bc_line, .bc_text = bc_text,
    .sweep_param = 0, .sweep_from = -1.0, .sweep_to = 1.0, .sweep_steps = 20,
};
