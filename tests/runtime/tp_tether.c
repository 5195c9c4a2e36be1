/*
 * tp_tether.c -- the tether pull of seed Fig. S1 in the area form of the
 * seed's Eq. 20 (independent variable alpha = a / (2 pi R0^2)), with c = 0,
 * p = 0, kappa* = 1 and an axial force density f* = A phi(alpha),
 * phi = 0.5 (1 - tanh(g (alpha - aF))) / aF, concentrated at the pole:
 *   x'   = cos psi / x            y' = sin psi / x
 *   psi' = (2 x h - sin psi)/x^2  h' = l / x^2
 *   l'   = f cos psi + 2 h lam - 2 h (h - sin psi / x)^2
 *   lam' = -f sin psi / x
 * (the h^3 terms of Eq. 20 cancel for c = 0).  The amplitude A is the
 * unknown fixed by the pole height y(0) = z / R0; the pole itself is
 * regularised to x(0) = x0 = 1e-4 as in the original study.
 *
 * Q = x (lam - h w) sin psi - l cos psi, w = h - sin psi / x, obeys
 * dQ/dalpha = -f exactly (axial force balance of the cap), so the applied
 * force (2 pi kappa / R0) int f dalpha must equal the edge force
 * -(2 pi kappa / R0) Q(1/2); both are outputs, giving an independent check.
 * Sign: the force is reported positive when the pole is pulled up.
 */
#include <math.h>

#include "testutil.h"

enum { N = 6, NU = 1, NB = 7, NE = 2 * N, NP = 7 };
enum { KAPPA, SIGMA, R0, AF, G, Z, X0 };
enum { X, Y, PSI, H, L, LAM };

/* 0.5 (1 - tanh u) = 1 / (1 + e^{2u}) and sech^2 u written without the
 * cancellation of 1 - tanh^2 in the tail, where the density is tiny but
 * its relative accuracy still matters to the Jacobian */
static double phi(const double *par, double a) {
  double u = par[G] * (a - par[AF]);
  return 1.0 / (1.0 + exp(2 * u)) / par[AF];
}

static double dphi(const double *par, double a) {
  double u = par[G] * (a - par[AF]), e = exp(-2 * fabs(u));
  return -0.5 * par[G] * 4 * e / ((1 + e) * (1 + e)) / par[AF];
}

static double lam0(const double *par) {
  return par[SIGMA] * par[R0] * par[R0] / par[KAPPA];
}

static void bounds(const double *par, const double *unk, double *start,
                   double *len) {
  (void)par, (void)unk;
  start[0] = 0.0;
  len[0] = 0.5;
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
  double x = y[X], s = sin(y[PSI]), c = cos(y[PSI]), h = y[H];
  double fa = unk[0] * phi(par, t), w = h - s / x;
  f[X] = c / x;
  f[Y] = s / x;
  f[PSI] = (2 * x * h - s) / (x * x);
  f[H] = y[L] / (x * x);
  f[L] = fa * c + 2 * h * y[LAM] - 2 * h * w * w;
  f[LAM] = -fa * s / x;
}

static void rhs_jac(int phase, double t, const double *y, const double *par,
                    const double *unk, double *J, double *dfdu,
                    double *dfdt) {
  (void)phase;
  double x = y[X], s = sin(y[PSI]), c = cos(y[PSI]), h = y[H];
  double ph = phi(par, t), fa = unk[0] * ph, w = h - s / x;
  double x2 = x * x, x3 = x2 * x;
  for (int i = 0; i < N * N; i++) J[i] = 0;
  J[X * N + X] = -c / x2;
  J[X * N + PSI] = -s / x;
  J[Y * N + X] = -s / x2;
  J[Y * N + PSI] = c / x;
  J[PSI * N + X] = -2 * h / x2 + 2 * s / x3;
  J[PSI * N + PSI] = -c / x2;
  J[PSI * N + H] = 2 / x;
  J[H * N + X] = -2 * y[L] / x3;
  J[H * N + L] = 1 / x2;
  J[L * N + X] = -4 * h * w * s / x2;
  J[L * N + PSI] = -fa * s + 4 * h * w * c / x;
  J[L * N + H] = 2 * y[LAM] - 2 * w * w - 4 * h * w;
  J[L * N + LAM] = 2 * h;
  J[LAM * N + X] = fa * s / x2;
  J[LAM * N + PSI] = -fa * c / x;
  for (int i = 0; i < N; i++) dfdu[i] = dfdt[i] = 0;
  dfdu[L] = ph * c;
  dfdu[LAM] = -ph * s / x;
  dfdt[L] = unk[0] * dphi(par, t) * c;
  dfdt[LAM] = -unk[0] * dphi(par, t) * s / x;
}

static void bc(const double *e, const double *par, const double *unk,
               double *g) {
  (void)unk;
  g[0] = e[X] - par[X0];
  g[1] = e[PSI];
  g[2] = e[L];
  g[3] = e[Y] - par[Z] / par[R0];
  g[4] = e[N + Y];
  g[5] = e[N + PSI];
  g[6] = e[N + LAM] - lam0(par);
}

static void bc_jac(const double *e, const double *par, const double *unk,
                   double *dgde, double *dgdu) {
  (void)e, (void)par, (void)unk;
  for (int i = 0; i < NB * NE; i++) dgde[i] = 0;
  for (int i = 0; i < NB * NU; i++) dgdu[i] = 0;
  dgde[0 * NE + X] = 1;
  dgde[1 * NE + PSI] = 1;
  dgde[2 * NE + L] = 1;
  dgde[3 * NE + Y] = 1;
  dgde[4 * NE + N + Y] = 1;
  dgde[5 * NE + N + PSI] = 1;
  dgde[6 * NE + N + LAM] = 1;
}

/* start: x y psi h l lam | end: x y psi h l lam */
static const unsigned char mask_ends[NB * NE] = {
    1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
    0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0,
    0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0,
    0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0,
    0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1,
};
static const unsigned char mask_unk[NB * NU] = {0};

static void unknown_guess(const double *par, double *unk) {
  (void)par;
  unk[0] = 0.0;
}

/* the flat patch, exact at z = 0 */
static void guess(int phase, double t, const double *par, const double *unk,
                  double *y) {
  (void)phase, (void)unk;
  y[X] = sqrt(2 * t + par[X0] * par[X0]);
  y[Y] = y[PSI] = y[H] = y[L] = 0.0;
  y[LAM] = lam0(par);
}

static void oexpr(int phase, double t, const double *y, const double *par,
                  const double *unk, double *q) {
  (void)phase;
  double s = sin(y[PSI]), c = cos(y[PSI]), h = y[H];
  double w = h - s / y[X];
  q[0] = unk[0] * phi(par, t);
  q[1] = y[X] * (y[LAM] - h * w) * s - y[L] * c;
  q[2] = y[X];
}

static const mrt_agg aggs[] = {
    {MRT_AGG_INTEGRAL, 0, 0}, /* int f* dalpha          */
    {MRT_AGG_END, 0, 1},      /* Q at the patch edge    */
    {MRT_AGG_END, 0, 2},      /* x at the patch edge    */
};

/* F = (2 pi kappa / R0) int f*; the sign makes a pull up positive */
#define FSIGN 1.0

static void output(const double *agg, const double *par, const double *unk,
                   double *out) {
  double scale = 2 * TU_PI * par[KAPPA] / par[R0];
  out[0] = FSIGN * scale * agg[0];
  out[1] = -FSIGN * scale * agg[1];
  out[2] = par[Z];
  out[3] = unk[0];
  out[4] = par[R0] * agg[2];
}

static const mrt_name states[N] = {
    {"x", "", "radius r/R0", 20},
    {"y", "", "height / R0", 21},
    {"psi", "rad", "tangent angle", 22},
    {"h", "", "mean curvature H R0", 23},
    {"l", "", "L R0 = x dh/ds", 24},
    {"lam", "", "tension lambda R0^2 / kappa", 25},
};
static const mrt_name params[NP] = {
    {"kappa", "pN*nm", "bending rigidity", 3},
    {"sigma", "pN/nm", "membrane tension", 4},
    {"R0", "nm", "patch radius", 5},
    {"aF", "", "nondimensional area of the force", 6},
    {"g", "", "tanh sharpness", 7},
    {"z", "nm", "pole height", 8},
    {"x0", "", "pole radius regularisation", 9},
};
static const double param_default[NP] = {20.0, 0.1, 200.0, 5e-5,
                                         4000.0, 0.0, 1e-4};
static const mrt_name unknowns[NU] = {{"A", "", "force density amplitude", 11}};
static const mrt_output_info outputs[] = {
    {{"F", "pN", "total applied axial force", 40}, -1, -1},
    {{"F_edge", "pN", "axial force through the patch edge", 41}, -1, -1},
    {{"z", "nm", "pole height", 42}, -1, -1},
    {{"A", "", "force density amplitude", 43}, -1, -1},
    {{"r_edge", "nm", "edge radius", 44}, -1, -1},
};
static const mrt_phase_info phases[] = {{"patch", 18, 240, 0.08}};
static const int rhs_line[N] = {27, 28, 29, 30, 31, 32};
static const int bc_line[NB] = {34, 34, 34, 35, 36, 36, 37};
static const char *const bc_text[NB] = {
    "x(0) = x0", "psi(0) = 0", "l(0) = 0", "y(0) = z / R0",
    "y(end) = 0", "psi(end) = 0", "lam(end) = sigma R0^2 / kappa"};

const mrt_problem tp_tether = {
    .abi_version = MRT_ABI_VERSION,
    .name = "tether",
    .spec_file = "tests/runtime/tp_tether.c",
    .indep = "alpha",
    .n_state = N, .n_param = NP, .n_unknown = NU, .n_phase = 1, .n_bc = NB,
    .n_output = 5, .n_oexpr = 3, .n_agg = 3,
    .states = states, .params = params, .unknowns = unknowns,
    .outputs = outputs, .phases = phases, .param_default = param_default,
    .bounds = bounds, .bounds_jac = bounds_jac,
    .rhs = rhs, .rhs_jac = rhs_jac,
    .bc = bc, .bc_jac = bc_jac,
    .bc_mask_ends = mask_ends, .bc_mask_unk = mask_unk,
    .unknown_guess = unknown_guess, .guess = guess,
    .oexpr = oexpr, .aggs = aggs, .output = output,
    .rhs_line = rhs_line, .bc_line = bc_line, .bc_text = bc_text,
    .rtol = 1e-6, .atol = 1e-9, .max_nodes = 20000,
    .sweep_param = Z, .sweep_from = 0.0, .sweep_to = 150.0, .sweep_steps = 150,
};
