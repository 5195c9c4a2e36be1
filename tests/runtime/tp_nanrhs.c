/*
 * tp_nanrhs.c -- a problem whose right-hand side is NaN for p > 1:
 * u'' = -sqrt(1 - p), u(0) = u(1) = 0, exact u = sqrt(1-p) x(1-x)/2.
 * A sweep in p across 1 must fail at the first planned value above 1 and
 * name that value and the spec line of the NaN row (line 23).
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
  f[1] = -sqrt(1.0 - par[0]); /* NaN beyond p = 1, as a spec would give */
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

static const unsigned char mask_ends[2 * NE] = {1, 0, 0, 0, 0, 0, 1, 0};

static void guess(int phase, double t, const double *par, const double *unk,
                  double *y) {
  (void)phase, (void)t, (void)par, (void)unk;
  y[0] = y[1] = 0.0;
}

static void oexpr(int phase, double t, const double *y, const double *par,
                  const double *unk, double *q) {
  (void)phase, (void)t, (void)par, (void)unk;
  q[0] = y[0];
}

static const mrt_agg aggs[] = {{MRT_AGG_INTEGRAL, -1, 0}};

static void output(const double *agg, const double *par, const double *unk,
                   double *out) {
  (void)par, (void)unk;
  out[0] = agg[0];
}

static const mrt_name states[N] = {
    {"u", "", "deflection", 20},
    {"up", "", "du/dx", 21},
};
static const mrt_name params[] = {{"p", "", "load parameter", 18}};
static const double param_default[] = {0.0};
static const mrt_output_info outputs[] = {
    {{"area", "", "integral of u", 27}, -1, -1}};
static const mrt_phase_info phases[] = {{"beam", 19, 10, 0.0}};
static const int rhs_line[N] = {22, 23};
static const int bc_line[2] = {25, 25};
static const char *const bc_text[2] = {"u(0) = 0", "u(1) = 0"};

const mrt_problem tp_nanrhs = {
    .abi_version = MRT_ABI_VERSION,
    .name = "nanrhs",
    .spec_file = "tests/runtime/tp_nanrhs.c",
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
    .sweep_param = 0, .sweep_from = 0.0, .sweep_to = 2.0, .sweep_steps = 4,
};
