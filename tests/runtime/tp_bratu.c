/*
 * tp_bratu.c -- the Bratu problem y'' + lambda e^y = 0, y(0) = y(1) = 0,
 * in two forms:
 *   tp_bratu    lambda a parameter (natural continuation meets the fold
 *               at lambda_c = 3.513830719 and must stop there);
 *   tp_bratu_s  y'(0) = s a parameter and lambda an unknown, so a sweep in
 *               s passes smoothly through the lambda fold onto the upper
 *               branch (the augmented Jacobian stays regular there);
 *   tp_bratu_up tp_bratu started from a guess near the upper branch at
 *               lambda = 2 (peak 3), to sweep towards the fold from above.
 * Closed form: y = -2 ln(cosh((x - 1/2) th/2) / cosh(th/4)) with
 * th = sqrt(2 lambda) cosh(th/4), so y'(0) = th tanh(th/4).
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

static void bounds_jac(const double *par, const double *unk, double *dstart,
                       double *dlen) {
  (void)par, (void)unk, (void)dstart, (void)dlen; /* nu = 0: empty */
}

static void bounds_jac_s(const double *par, const double *unk, double *dstart,
                         double *dlen) {
  (void)par, (void)unk;
  dstart[0] = 0.0;
  dlen[0] = 0.0;
}

static void rhs(int phase, double t, const double *y, const double *par,
                const double *unk, double *f) {
  (void)phase, (void)t, (void)unk;
  f[0] = y[1];
  f[1] = -par[0] * exp(y[0]);
}

static void rhs_jac(int phase, double t, const double *y, const double *par,
                    const double *unk, double *dfdy, double *dfdu,
                    double *dfdt) {
  (void)phase, (void)t, (void)unk, (void)dfdu;
  dfdy[0] = 0, dfdy[1] = 1;
  dfdy[2] = -par[0] * exp(y[0]), dfdy[3] = 0;
  dfdt[0] = dfdt[1] = 0;
}

/* parameter Jacobians (ABI 2): lambda enters the second equation only */
static void rhs_pjac(int phase, double t, const double *y, const double *par,
                     const double *unk, double *dfdp) {
  (void)phase, (void)t, (void)par, (void)unk;
  dfdp[0] = 0.0;
  dfdp[1] = -exp(y[0]);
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

static void rhs_s(int phase, double t, const double *y, const double *par,
                  const double *unk, double *f) {
  (void)phase, (void)t, (void)par;
  f[0] = y[1];
  f[1] = -unk[0] * exp(y[0]);
}

static void rhs_jac_s(int phase, double t, const double *y, const double *par,
                      const double *unk, double *dfdy, double *dfdu,
                      double *dfdt) {
  (void)phase, (void)t, (void)par;
  dfdy[0] = 0, dfdy[1] = 1;
  dfdy[2] = -unk[0] * exp(y[0]), dfdy[3] = 0;
  dfdu[0] = 0;
  dfdu[1] = -exp(y[0]);
  dfdt[0] = dfdt[1] = 0;
}

static void bc(const double *e, const double *par, const double *unk,
               double *g) {
  (void)par, (void)unk;
  g[0] = e[0];
  g[1] = e[N + 0];
}

static void bc_jac(const double *e, const double *par, const double *unk,
                   double *dgde, double *dgdu) {
  (void)e, (void)par, (void)unk, (void)dgdu;
  for (int i = 0; i < 2 * NE; i++) dgde[i] = 0;
  dgde[0 * NE + 0] = 1;
  dgde[1 * NE + N] = 1;
}

static void bc_s(const double *e, const double *par, const double *unk,
                 double *g) {
  (void)unk;
  g[0] = e[0];
  g[1] = e[N + 0];
  g[2] = e[1] - par[0];
}

static void bc_jac_s(const double *e, const double *par, const double *unk,
                     double *dgde, double *dgdu) {
  (void)e, (void)par, (void)unk;
  for (int i = 0; i < 3 * NE; i++) dgde[i] = 0;
  dgde[0 * NE + 0] = 1;
  dgde[1 * NE + N] = 1;
  dgde[2 * NE + 1] = 1;
  dgdu[0] = dgdu[1] = dgdu[2] = 0;
}

static const unsigned char mask_ends[2 * NE] = {1, 0, 0, 0, 0, 0, 1, 0};
static const unsigned char mask_ends_s[3 * NE] = {1, 0, 0, 0, 0, 0,
                                                  1, 0, 0, 1, 0, 0};
static const unsigned char mask_unk_s[3] = {0, 0, 0};

static void guess(int phase, double t, const double *par, const double *unk,
                  double *y) {
  (void)phase, (void)t, (void)par, (void)unk;
  y[0] = 0.0;
  y[1] = 0.0;
}

static void guess_up(int phase, double t, const double *par,
                     const double *unk, double *y) {
  (void)phase, (void)par, (void)unk;
  y[0] = 12 * t * (1 - t);
  y[1] = 12 * (1 - 2 * t);
}

/* the parabola with the prescribed slope s at 0 */
static void guess_s(int phase, double t, const double *par, const double *unk,
                    double *y) {
  (void)phase, (void)unk;
  y[0] = par[0] * t * (1 - t);
  y[1] = par[0] * (1 - 2 * t);
}

static void unknown_guess_s(const double *par, double *unk) {
  unk[0] = 2 * par[0] * exp(-par[0] / 6);
}

static void oexpr(int phase, double t, const double *y, const double *par,
                  const double *unk, double *q) {
  (void)phase, (void)t, (void)par, (void)unk;
  q[0] = y[1];
  q[1] = y[0];
}

static const mrt_agg aggs[] = {
    {MRT_AGG_START, 0, 0}, /* y'(0) */
    {MRT_AGG_MAX, -1, 1},  /* max y */
};

static void output(const double *agg, const double *par, const double *unk,
                   double *out) {
  (void)par, (void)unk;
  out[0] = agg[0];
  out[1] = agg[1];
}

static void output_s(const double *agg, const double *par, const double *unk,
                     double *out) {
  (void)par;
  out[0] = agg[0];
  out[1] = agg[1];
  out[2] = unk[0];
}

static const mrt_name states[N] = {
    {"y", "", "temperature", 5},
    {"yp", "", "dy/dx", 6},
};
static const mrt_name params[] = {{"lambda", "", "Frank-Kamenetskii number", 2}};
static const double param_default[] = {1.0};
static const double param_default_up[] = {2.0};
static const mrt_name params_s[] = {{"s", "", "slope y'(0)", 2}};
static const double param_default_s[] = {1.0};
static const mrt_name unknowns_s[] = {{"lambda", "", "Frank-Kamenetskii number", 3}};
static const mrt_output_info outputs[] = {
    {{"slope0", "", "y'(0)", 12}, -1, -1},
    {{"ymax", "", "max y", 13}, -1, -1},
    {{"lambda", "", "lambda", 14}, -1, -1},
};
static const mrt_phase_info phases[] = {{"slab", 7, 10, 0.0}};
static const int rhs_line[N] = {8, 9};
static const int bc_line[3] = {10, 10, 11};
static const char *const bc_text[3] = {"y(0) = 0", "y(1) = 0", "yp(0) = s"};

const mrt_problem tp_bratu = {
    .abi_version = MRT_ABI_VERSION,
    .name = "bratu",
    .spec_file = "tests/runtime/tp_bratu.c",
    .indep = "x",
    .n_state = N, .n_param = 1, .n_phase = 1, .n_bc = 2,
    .n_output = 2, .n_oexpr = 2, .n_agg = 2,
    .states = states, .params = params,
    .outputs = outputs, .phases = phases, .param_default = param_default,
    .bounds = bounds, .bounds_jac = bounds_jac,
    .rhs = rhs, .rhs_jac = rhs_jac,
    .rhs_pjac = rhs_pjac, .bc_pjac = bc_pjac, .bounds_pjac = bounds_pjac,
    .bc = bc, .bc_jac = bc_jac,
    .bc_mask_ends = mask_ends,
    .guess = guess,
    .oexpr = oexpr, .aggs = aggs, .output = output,
    .rhs_line = rhs_line, .bc_line = bc_line, .bc_text = bc_text,
    .sweep_param = 0, .sweep_from = 0.5, .sweep_to = 3.5, .sweep_steps = 30,
};

const mrt_problem tp_bratu_up = {
    .abi_version = MRT_ABI_VERSION,
    .name = "bratu_up",
    .spec_file = "tests/runtime/tp_bratu.c",
    .indep = "x",
    .n_state = N, .n_param = 1, .n_phase = 1, .n_bc = 2,
    .n_output = 2, .n_oexpr = 2, .n_agg = 2,
    .states = states, .params = params,
    .outputs = outputs, .phases = phases, .param_default = param_default_up,
    .bounds = bounds, .bounds_jac = bounds_jac,
    .rhs = rhs, .rhs_jac = rhs_jac,
    .bc = bc, .bc_jac = bc_jac,
    .bc_mask_ends = mask_ends,
    .guess = guess_up,
    .oexpr = oexpr, .aggs = aggs, .output = output,
    .rhs_line = rhs_line, .bc_line = bc_line, .bc_text = bc_text,
    .sweep_param = 0, .sweep_from = 2.0, .sweep_to = 4.0, .sweep_steps = 20,
};

const mrt_problem tp_bratu_s = {
    .abi_version = MRT_ABI_VERSION,
    .name = "bratu_s",
    .spec_file = "tests/runtime/tp_bratu.c",
    .indep = "x",
    .n_state = N, .n_param = 1, .n_unknown = 1, .n_phase = 1, .n_bc = 3,
    .n_output = 3, .n_oexpr = 2, .n_agg = 2,
    .states = states, .params = params_s, .unknowns = unknowns_s,
    .outputs = outputs, .phases = phases, .param_default = param_default_s,
    .bounds = bounds, .bounds_jac = bounds_jac_s,
    .rhs = rhs_s, .rhs_jac = rhs_jac_s,
    .bc = bc_s, .bc_jac = bc_jac_s,
    .bc_mask_ends = mask_ends_s, .bc_mask_unk = mask_unk_s,
    .unknown_guess = unknown_guess_s, .guess = guess_s,
    .oexpr = oexpr, .aggs = aggs, .output = output_s,
    .rhs_line = rhs_line, .bc_line = bc_line, .bc_text = bc_text,
    .sweep_param = 0, .sweep_from = 1.0, .sweep_to = 8.0, .sweep_steps = 28,
};
