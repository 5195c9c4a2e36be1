/*
 * tp_buckle.c -- Euler buckling of an elastica, u'' + p sin u = 0,
 * u(0) = u(1) = 0 (u the tangent angle up to a shift).  u = 0 solves it
 * for every load p, but at p = (k pi)^2 the Jacobian is singular and a
 * buckled branch bifurcates (pitchfork).  Natural continuation along
 * u = 0 converges at every step and would pass the branch point silently;
 * only the sign change of det J exposes it.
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
  (void)phase, (void)t, (void)unk;
  f[0] = y[1];
  f[1] = -par[0] * sin(y[0]);
}

static void rhs_jac(int phase, double t, const double *y, const double *par,
                    const double *unk, double *dfdy, double *dfdu,
                    double *dfdt) {
  (void)phase, (void)t, (void)unk, (void)dfdu;
  dfdy[0] = 0, dfdy[1] = 1;
  dfdy[2] = -par[0] * cos(y[0]), dfdy[3] = 0;
  dfdt[0] = dfdt[1] = 0;
}

static void bc(const double *e, const double *par, const double *unk,
               double *g) {
  (void)par, (void)unk;
  g[0] = e[0];
  g[1] = e[N];
}

static void bc_jac(const double *e, const double *par, const double *unk,
                   double *dgde, double *dgdu) {
  (void)e, (void)par, (void)unk, (void)dgdu;
  for (int i = 0; i < 2 * NE; i++) dgde[i] = 0;
  dgde[0] = 1;
  dgde[NE + N] = 1;
}

/* parameter Jacobians (ABI 2) */
static void rhs_pjac(int phase, double t, const double *y, const double *par,
                     const double *unk, double *dfdp) {
  (void)phase, (void)t, (void)y, (void)par, (void)unk;
  dfdp[0] = 0.0;
  dfdp[1] = -sin(y[0]);
}

static void bc_pjac(const double *e, const double *par, const double *unk,
                    double *dgdp) {
  (void)e, (void)par, (void)unk;
  dgdp[0] = dgdp[1] = 0.0;
}

static void bounds_pjac(const double *par, const double *unk, double *dstart,
                        double *dlen) {
  (void)par, (void)unk;
  dstart[0] = 0.0;
  dlen[0] = 0.0;
}

static const unsigned char mask_ends[2 * NE] = {1, 0, 0, 0, 0, 0, 1, 0};

static void guess(int phase, double t, const double *par, const double *unk,
                  double *y) {
  (void)phase, (void)t, (void)par, (void)unk;
  y[0] = y[1] = 0.0;
}

static void oexpr(int phase, double t, const double *y, const double *par,
                  const double *unk, double *q) {
  (void)phase, (void)t, (void)par, (void)unk;
  q[0] = y[1];
}

static const mrt_agg aggs[] = {{MRT_AGG_START, 0, 0}};

static void output(const double *agg, const double *par, const double *unk,
                   double *out) {
  (void)par, (void)unk;
  out[0] = agg[0];
}

static const mrt_name states[N] = {
    {"u", "rad", "tangent angle", 4},
    {"up", "rad", "du/ds (bending moment)", 5},
};
static const mrt_name params[] = {{"p", "", "load P L^2 / B", 2}};
static const double param_default[] = {5.0};
static const mrt_output_info outputs[] = {
    {{"moment0", "", "u'(0)", 10}, -1, -1}};
static const mrt_phase_info phases[] = {{"rod", 6, 10, 0.0}};
static const int rhs_line[N] = {7, 8};
static const int bc_line[2] = {9, 9};
static const char *const bc_text[2] = {"u(0) = 0", "u(1) = 0"};

const mrt_problem tp_buckle = {
    .abi_version = MRT_ABI_VERSION,
    .name = "buckle",
    .spec_file = "tests/runtime/tp_buckle.c",
    .indep = "s",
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
    .sweep_param = 0, .sweep_from = 5.0, .sweep_to = 15.0, .sweep_steps = 10,
};
