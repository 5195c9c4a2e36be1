/*
 * tp_mathieu.c -- bvp4c's Mathieu example (mat4bvp), hand-written the way
 * memc emits a problem:  y'' + (lambda - 2 q cos 2x) y = 0 on [0, pi],
 * y'(0) = y'(pi) = 0, y(0) = 1, with the eigenvalue lambda an unknown.
 * Started from y = cos 4x and lambda = 15 it converges to the fourth
 * characteristic value a_4(q).
 */
#include <math.h>

#include "testutil.h"

enum { N = 2, NU = 1, NB = 3, NE = 2 * N };

static void bounds(const double *par, const double *unk, double *start,
                   double *len) {
  (void)par, (void)unk;
  start[0] = 0.0;
  len[0] = TU_PI;
}

static void bounds_jac(const double *par, const double *unk, double *dstart,
                       double *dlen) {
  (void)par, (void)unk;
  dstart[0] = 0.0;
  dlen[0] = 0.0;
}

static void rhs(int phase, double t, const double *y, const double *par,
                const double *unk, double *f) {
  (void)phase;
  double q = par[0], lam = unk[0];
  f[0] = y[1];
  f[1] = -(lam - 2 * q * cos(2 * t)) * y[0];
}

static void rhs_jac(int phase, double t, const double *y, const double *par,
                    const double *unk, double *dfdy, double *dfdu,
                    double *dfdt) {
  (void)phase;
  double q = par[0], lam = unk[0];
  dfdy[0] = 0, dfdy[1] = 1;
  dfdy[2] = -(lam - 2 * q * cos(2 * t)), dfdy[3] = 0;
  dfdu[0] = 0;
  dfdu[1] = -y[0];
  dfdt[0] = 0;
  dfdt[1] = -4 * q * sin(2 * t) * y[0];
}

static void bc(const double *e, const double *par, const double *unk,
               double *g) {
  (void)par, (void)unk;
  g[0] = e[1];       /* y'(0) = 0  */
  g[1] = e[N + 1];   /* y'(pi) = 0 */
  g[2] = e[0] - 1.0; /* y(0) = 1   */
}

static void bc_jac(const double *e, const double *par, const double *unk,
                   double *dgde, double *dgdu) {
  (void)e, (void)par, (void)unk;
  for (int i = 0; i < NB * NE; i++) dgde[i] = 0;
  dgde[0 * NE + 1] = 1;
  dgde[1 * NE + N + 1] = 1;
  dgde[2 * NE + 0] = 1;
  for (int i = 0; i < NB * NU; i++) dgdu[i] = 0;
}

static const unsigned char mask_ends[NB * NE] = {
    0, 1, 0, 0, /* g0: y'(start) */
    0, 0, 0, 1, /* g1: y'(end)   */
    1, 0, 0, 0, /* g2: y(start)  */
};
static const unsigned char mask_unk[NB * NU] = {0, 0, 0};

static void unknown_guess(const double *par, double *unk) {
  (void)par;
  unk[0] = 15.0;
}

static void guess(int phase, double t, const double *par, const double *unk,
                  double *y) {
  (void)phase, (void)par, (void)unk;
  y[0] = cos(4 * t);
  y[1] = -4 * sin(4 * t);
}

static void oexpr(int phase, double t, const double *y, const double *par,
                  const double *unk, double *q) {
  (void)phase, (void)t, (void)par, (void)unk;
  q[0] = y[0];
  q[1] = y[0] * y[0];
}

static const mrt_agg aggs[] = {
    {MRT_AGG_END, 0, 0},      /* y(pi)          */
    {MRT_AGG_INTEGRAL, 0, 1}, /* int y^2 dx     */
};

static void output(const double *agg, const double *par, const double *unk,
                   double *out) {
  (void)par;
  out[0] = unk[0];
  out[1] = agg[0];
  out[2] = agg[1];
}

static const mrt_name states[N] = {
    {"y", "", "Mathieu function ce_4", 6},
    {"yp", "", "its derivative dy/dx", 7},
};
static const mrt_name params[] = {{"q", "", "Mathieu parameter", 3}};
static const double param_default[] = {5.0};
static const mrt_name unknowns[NU] = {
    {"lambda", "", "characteristic value", 4}};
static const mrt_output_info outputs[] = {
    {{"lambda", "", "characteristic value", 14}, -1, -1},
    {{"y_end", "", "y(pi)", 15}, -1, -1},
    {{"norm2", "", "integral of y^2", 16}, -1, -1},
};
static const mrt_phase_info phases[] = {{"domain", 9, 10, 0.0}};
static const int rhs_line[N] = {10, 11};
static const int bc_line[NB] = {12, 12, 13};
static const char *const bc_text[NB] = {"yp(0) = 0", "yp(pi) = 0",
                                        "y(0) = 1"};

const mrt_problem tp_mathieu = {
    .abi_version = MRT_ABI_VERSION,
    .name = "mathieu",
    .spec_file = "tests/runtime/tp_mathieu.c",
    .indep = "x",
    .n_state = N, .n_param = 1, .n_unknown = NU, .n_phase = 1, .n_bc = NB,
    .n_output = 3, .n_oexpr = 2, .n_agg = 2,
    .states = states, .params = params, .unknowns = unknowns,
    .outputs = outputs, .phases = phases, .param_default = param_default,
    .bounds = bounds, .bounds_jac = bounds_jac,
    .rhs = rhs, .rhs_jac = rhs_jac,
    .bc = bc, .bc_jac = bc_jac,
    .bc_mask_ends = mask_ends, .bc_mask_unk = mask_unk,
    .unknown_guess = unknown_guess, .guess = guess,
    .oexpr = oexpr, .aggs = aggs, .output = output,
    .rhs_line = rhs_line, .bc_line = bc_line, .bc_text = bc_text,
};
