/*
 * tp_three.c -- three phases with interface conditions and one unknown
 * phase length L (t is the independent variable throughout):
 *   phase 0, t in [0, 1]:        y' = 1 + y^2,     w' = y
 *   phase 1, t in [1, 1 + L]:    y' = -2 (t - 1),  w' = y
 *   phase 2, t in [1 + L, 3]:    y' = -y / t,      w' = y^2
 * y(0) = w(0) = 0, y and w continuous at both interfaces, and L fixed by
 * y(end of phase 1) = yL.  Closed form: y = tan t, w = -ln cos t; then
 * y = tan 1 - s^2, w = -ln cos 1 + s tan 1 - s^3/3 (s = t - 1), so
 * L = sqrt(tan 1 - yL); then y = yL T / t, w = w_T + yL^2 T^2 (1/T - 1/t)
 * with T = 1 + L.  Phase 2 starts at an unknown-dependent t and its rhs
 * depends on t, which exercises dstart and dfdt together.
 */
#include <math.h>

#include "testutil.h"

enum { N = 2, NU = 1, M = 3, NB = M * N + NU, NE = 2 * M * N };

static void bounds(const double *par, const double *unk, double *start,
                   double *len) {
  (void)par;
  double L = unk[0];
  start[0] = 0.0, len[0] = 1.0;
  start[1] = 1.0, len[1] = L;
  start[2] = 1.0 + L, len[2] = 2.0 - L;
}

static void bounds_jac(const double *par, const double *unk, double *dstart,
                       double *dlen) {
  (void)par, (void)unk;
  dstart[0] = 0, dlen[0] = 0;
  dstart[1] = 0, dlen[1] = 1;
  dstart[2] = 1, dlen[2] = -1;
}

static void rhs(int phase, double t, const double *y, const double *par,
                const double *unk, double *f) {
  (void)par, (void)unk;
  switch (phase) {
  case 0:
    f[0] = 1 + y[0] * y[0];
    f[1] = y[0];
    break;
  case 1:
    f[0] = -2 * (t - 1);
    f[1] = y[0];
    break;
  default:
    f[0] = -y[0] / t;
    f[1] = y[0] * y[0];
    break;
  }
}

static void rhs_jac(int phase, double t, const double *y, const double *par,
                    const double *unk, double *dfdy, double *dfdu,
                    double *dfdt) {
  (void)par, (void)unk;
  dfdu[0] = dfdu[1] = 0;
  switch (phase) {
  case 0:
    dfdy[0] = 2 * y[0], dfdy[1] = 0;
    dfdy[2] = 1, dfdy[3] = 0;
    dfdt[0] = dfdt[1] = 0;
    break;
  case 1:
    dfdy[0] = 0, dfdy[1] = 0;
    dfdy[2] = 1, dfdy[3] = 0;
    dfdt[0] = -2, dfdt[1] = 0;
    break;
  default:
    dfdy[0] = -1 / t, dfdy[1] = 0;
    dfdy[2] = 2 * y[0], dfdy[3] = 0;
    dfdt[0] = y[0] / (t * t), dfdt[1] = 0;
    break;
  }
}

/* ends index of state j at the start (side 0) or end (side 1) of phase k */
#define E(k, side, j) ((2 * (k) + (side)) * N + (j))

static void bc(const double *e, const double *par, const double *unk,
               double *g) {
  (void)unk;
  g[0] = e[E(0, 0, 0)];
  g[1] = e[E(0, 0, 1)];
  g[2] = e[E(0, 1, 0)] - e[E(1, 0, 0)];
  g[3] = e[E(0, 1, 1)] - e[E(1, 0, 1)];
  g[4] = e[E(1, 1, 0)] - e[E(2, 0, 0)];
  g[5] = e[E(1, 1, 1)] - e[E(2, 0, 1)];
  g[6] = e[E(1, 1, 0)] - par[0];
}

static void bc_jac(const double *e, const double *par, const double *unk,
                   double *dgde, double *dgdu) {
  (void)e, (void)par, (void)unk;
  for (int i = 0; i < NB * NE; i++) dgde[i] = 0;
  for (int i = 0; i < NB * NU; i++) dgdu[i] = 0;
  dgde[0 * NE + E(0, 0, 0)] = 1;
  dgde[1 * NE + E(0, 0, 1)] = 1;
  dgde[2 * NE + E(0, 1, 0)] = 1, dgde[2 * NE + E(1, 0, 0)] = -1;
  dgde[3 * NE + E(0, 1, 1)] = 1, dgde[3 * NE + E(1, 0, 1)] = -1;
  dgde[4 * NE + E(1, 1, 0)] = 1, dgde[4 * NE + E(2, 0, 0)] = -1;
  dgde[5 * NE + E(1, 1, 1)] = 1, dgde[5 * NE + E(2, 0, 1)] = -1;
  dgde[6 * NE + E(1, 1, 0)] = 1;
}

/* columns: p0 start y w, p0 end y w, p1 start, p1 end, p2 start, p2 end */
static const unsigned char mask_ends[NB * NE] = {
    1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
    0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
    0, 0, 1, 0, 1, 0, 0, 0, 0, 0, 0, 0,
    0, 0, 0, 1, 0, 1, 0, 0, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0, 1, 0, 1, 0, 0, 0,
    0, 0, 0, 0, 0, 0, 0, 1, 0, 1, 0, 0,
    0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0,
};
static const unsigned char mask_unk[NB * NU] = {0};

static void unknown_guess(const double *par, double *unk) {
  (void)par;
  unk[0] = 0.7;
}

static void guess(int phase, double t, const double *par, const double *unk,
                  double *y) {
  (void)phase, (void)t, (void)par, (void)unk;
  y[0] = 0.0;
  y[1] = 0.0;
}

static void oexpr(int phase, double t, const double *y, const double *par,
                  const double *unk, double *q) {
  (void)phase, (void)t, (void)par, (void)unk;
  q[0] = y[1];
  q[1] = y[0];
}

static const mrt_agg aggs[] = {
    {MRT_AGG_END, 2, 0},       /* w(3)            */
    {MRT_AGG_INTEGRAL, -1, 1}, /* int_0^3 y dt    */
};

static void output(const double *agg, const double *par, const double *unk,
                   double *out) {
  (void)par;
  out[0] = unk[0];
  out[1] = agg[0];
  out[2] = agg[1];
}

static const mrt_name states[N] = {
    {"y", "", "first state", 8},
    {"w", "", "second state", 9},
};
static const mrt_name params[] = {{"yL", "", "y at the end of phase 1", 3}};
static const double param_default[] = {0.5};
static const mrt_name unknowns[NU] = {{"L", "", "length of phase 1", 4}};
static const mrt_output_info outputs[] = {
    {{"L", "", "length of phase 1", 30}, -1, -1},
    {{"w_end", "", "w(3)", 31}, -1, -1},
    {{"int_y", "", "integral of y over [0,3]", 32}, -1, -1},
};
static const mrt_phase_info phases[M] = {
    {"rise", 11, 8, 0.0}, {"fall", 15, 8, 0.0}, {"tail", 19, 8, 0.0}};
static const int rhs_line[M * N] = {12, 13, 16, 17, 20, 21};
static const int bc_line[NB] = {23, 23, 25, 25, 26, 26, 28};
static const char *const bc_text[NB] = {
    "y(0) = 0",         "w(0) = 0",
    "y(rise.end) = y(fall.start)", "w(rise.end) = w(fall.start)",
    "y(fall.end) = y(tail.start)", "w(fall.end) = w(tail.start)",
    "y(fall.end) = yL"};

const mrt_problem tp_three = {
    .abi_version = MRT_ABI_VERSION,
    .name = "three",
    .spec_file = "tests/runtime/tp_three.c",
    .indep = "t",
    .n_state = N, .n_param = 1, .n_unknown = NU, .n_phase = M, .n_bc = NB,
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
