/*
 * tp_layer.c -- the boundary layer eps y'' + y' = 0, y(0) = 0, y(1) = 1,
 * exact y = (1 - e^{-x/eps}) / (1 - e^{-1/eps}): a layer of width eps at
 * x = 0 that a coarse uniform mesh cannot resolve, so only mesh adaptation
 * meets the tolerance.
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
  f[1] = -y[1] / par[0];
}

static void rhs_jac(int phase, double t, const double *y, const double *par,
                    const double *unk, double *dfdy, double *dfdu,
                    double *dfdt) {
  (void)phase, (void)t, (void)y, (void)unk, (void)dfdu;
  dfdy[0] = 0, dfdy[1] = 1;
  dfdy[2] = 0, dfdy[3] = -1 / par[0];
  dfdt[0] = dfdt[1] = 0;
}

static void bc(const double *e, const double *par, const double *unk,
               double *g) {
  (void)par, (void)unk;
  g[0] = e[0];
  g[1] = e[N] - 1.0;
}

static void bc_jac(const double *e, const double *par, const double *unk,
                   double *dgde, double *dgdu) {
  (void)e, (void)par, (void)unk, (void)dgdu;
  for (int i = 0; i < 2 * NE; i++) dgde[i] = 0;
  dgde[0] = 1;
  dgde[NE + N] = 1;
}

static const unsigned char mask_ends[2 * NE] = {1, 0, 0, 0, 0, 0, 1, 0};

static void guess(int phase, double t, const double *par, const double *unk,
                  double *y) {
  (void)phase, (void)par, (void)unk;
  y[0] = t;
  y[1] = 1.0;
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
    {"y", "", "solution", 4},
    {"yp", "", "dy/dx", 5},
};
static const mrt_name params[] = {{"eps", "", "layer width", 2}};
static const double param_default[] = {1e-3};
static const mrt_output_info outputs[] = {
    {{"slope0", "", "y'(0)", 10}, -1, -1}};
static const mrt_phase_info phases[] = {{"unit", 6, 10, 0.0}};
static const int rhs_line[N] = {7, 8};
static const int bc_line[2] = {9, 9};
static const char *const bc_text[2] = {"y(0) = 0", "y(1) = 1"};

const mrt_problem tp_layer = {
    .abi_version = MRT_ABI_VERSION,
    .name = "layer",
    .spec_file = "tests/runtime/tp_layer.c",
    .indep = "x",
    .n_state = N, .n_param = 1, .n_phase = 1, .n_bc = 2,
    .n_output = 1, .n_oexpr = 1, .n_agg = 1,
    .states = states, .params = params,
    .outputs = outputs, .phases = phases, .param_default = param_default,
    .bounds = bounds,
    .rhs = rhs, .rhs_jac = rhs_jac,
    .bc = bc, .bc_jac = bc_jac,
    .bc_mask_ends = mask_ends,
    .guess = guess,
    .oexpr = oexpr, .aggs = aggs, .output = output,
    .rhs_line = rhs_line, .bc_line = bc_line, .bc_text = bc_text,
};
