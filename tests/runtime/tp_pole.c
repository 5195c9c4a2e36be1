/*
 * tp_pole.c -- a singular end like a membrane pole: y1' = 1/y1,
 * y2' = y1 on t in [0, 1], y1(0) = eps, y2(1) = ((2 + eps^2)^{3/2} -
 * eps^3)/3, exact y1 = sqrt(2t + eps^2), y2 = ((2t + eps^2)^{3/2} -
 * eps^3)/3 (so y2(0) = 0).  The pull's pole x = sqrt(2 alpha + x_pole^2)
 * without the rest of the membrane: y1' ~ 1/eps at t = 0, a layer of
 * width eps^2 that the interval defects see only once the end interval
 * is about that narrow.  The guess is off by up to 5% (y1) and 2.5% (y2).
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
  f[0] = 1.0 / y[0];
  f[1] = y[0];
}

static void rhs_jac(int phase, double t, const double *y, const double *par,
                    const double *unk, double *dfdy, double *dfdu,
                    double *dfdt) {
  (void)phase, (void)t, (void)par, (void)unk, (void)dfdu;
  dfdy[0] = -1.0 / (y[0] * y[0]), dfdy[1] = 0;
  dfdy[2] = 1, dfdy[3] = 0;
  dfdt[0] = dfdt[1] = 0;
}

static double y2_end(double eps) {
  return (pow(2.0 + eps * eps, 1.5) - eps * eps * eps) / 3.0;
}

static void bc(const double *e, const double *par, const double *unk,
               double *g) {
  (void)unk;
  g[0] = e[0] - par[0];
  g[1] = e[N + 1] - y2_end(par[0]);
}

static void bc_jac(const double *e, const double *par, const double *unk,
                   double *dgde, double *dgdu) {
  (void)e, (void)par, (void)unk, (void)dgdu;
  for (int i = 0; i < 2 * NE; i++) dgde[i] = 0;
  dgde[0] = 1;
  dgde[NE + N + 1] = 1;
}

static const unsigned char mask_ends[2 * NE] = {1, 0, 0, 0, 0, 0, 0, 1};

static void guess(int phase, double t, const double *par, const double *unk,
                  double *y) {
  const double e2 = par[0] * par[0];
  (void)phase, (void)unk;
  y[0] = sqrt(2 * t + e2) * (1 + 0.2 * t * (1 - t));
  y[1] = (pow(2 * t + e2, 1.5) - e2 * par[0]) / 3 * (1 - 0.1 * t * (1 - t));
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
    {"r", "", "sqrt(2t + eps^2)", 4},
    {"a", "", "integral of r", 5},
};
static const mrt_name params[] = {{"eps", "", "pole radius", 2}};
static const double param_default[] = {1e-4};
static const mrt_output_info outputs[] = {
    {{"a0", "", "a(0)", 10}, -1, -1}};
static const mrt_phase_info phases[] = {{"unit", 6, 40, 0.0}};
static const int rhs_line[N] = {7, 8};
static const int bc_line[2] = {9, 9};
static const char *const bc_text[2] = {"r(0) = eps", "a(1) = a1"};

const mrt_problem tp_pole = {
    .abi_version = MRT_ABI_VERSION,
    .name = "pole",
    .spec_file = "tests/runtime/tp_pole.c",
    .indep = "t",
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
