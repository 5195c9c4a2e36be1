/*
 * linprob.c -- a hand-written mrt_problem with a closed form, linked with
 * the real libmemrt into a program that is nothing but mrt_main, so the
 * command line tests exercise exactly what a generated program does.
 *
 *   y' = z,  z' = -p y        on t in [0, 1]
 *   y(0) = 0,  y(1) = 1,  z(0) = s   (s is the one unknown)
 *
 * With k = sqrt(p) (0 < p < pi^2): y = sin(k t) / sin(k), so
 *   slope = z(0) = k / sin k,  zend = z(1) = k cos k / sin k,
 *   area = int_0^1 y dt = (1 - cos k) / (k sin k),  s = slope.
 * The parameter "cap" makes the right-hand side NaN for p >= cap, which
 * gives the tests a sweep step that must fail at a known place.
 */
#include "memrt.h"

#include <math.h>

/* Built again with -DLIN_ABI=999 to test the ABI check, and with
 * -DLIN_S_OUT='"value"' to test the writer's refusal of an output name
 * that clashes with /summary/value. */
#ifndef LIN_ABI
#define LIN_ABI MRT_ABI_VERSION
#endif
#ifndef LIN_S_OUT
#define LIN_S_OUT "s_out"
#endif

static void bounds(const double *par, const double *unk, double *start,
                   double *len) {
  (void)par;
  (void)unk;
  start[0] = 0;
  len[0] = 1;
}

static void bounds_jac(const double *par, const double *unk, double *dstart,
                       double *dlen) {
  (void)par;
  (void)unk;
  dstart[0] = 0;
  dlen[0] = 0;
}

static void rhs(int phase, double t, const double *y, const double *par,
                const double *unk, double *f) {
  (void)phase;
  (void)t;
  (void)unk;
  f[0] = y[1];
  f[1] = par[0] >= par[1] ? NAN : -par[0] * y[0];
}

static void rhs_jac(int phase, double t, const double *y, const double *par,
                    const double *unk, double *dfdy, double *dfdu,
                    double *dfdt) {
  (void)phase;
  (void)t;
  (void)y;
  (void)unk;
  dfdy[0] = 0;
  dfdy[1] = 1;
  dfdy[2] = par[0] >= par[1] ? NAN : -par[0];
  dfdy[3] = 0;
  dfdu[0] = dfdu[1] = 0;
  dfdt[0] = dfdt[1] = 0;
}

/* ends = y(0), z(0), y(1), z(1) */
static void bc(const double *ends, const double *par, const double *unk,
               double *g) {
  (void)par;
  g[0] = ends[0];
  g[1] = ends[2] - 1;
  g[2] = ends[1] - unk[0];
}

static void bc_jac(const double *ends, const double *par, const double *unk,
                   double *dgde, double *dgdu) {
  (void)ends;
  (void)par;
  (void)unk;
  for (int i = 0; i < 12; i++)
    dgde[i] = 0;
  dgde[0 * 4 + 0] = 1;
  dgde[1 * 4 + 2] = 1;
  dgde[2 * 4 + 1] = 1;
  dgdu[0] = 0;
  dgdu[1] = 0;
  dgdu[2] = -1;
}

static const unsigned char mask_ends[12] = {1, 0, 0, 0, 0, 0, 1, 0,
                                            0, 1, 0, 0};
static const unsigned char mask_unk[3] = {0, 0, 1};

static void unknown_guess(const double *par, double *unk) {
  (void)par;
  unk[0] = 1;
}

static void guess(int phase, double t, const double *par, const double *unk,
                  double *y) {
  (void)phase;
  (void)par;
  (void)unk;
  y[0] = t;
  y[1] = 1;
}

static void oexpr(int phase, double t, const double *y, const double *par,
                  const double *unk, double *q) {
  (void)phase;
  (void)t;
  (void)par;
  (void)unk;
  q[0] = y[1];
  q[1] = y[0];
}

static void output(const double *agg, const double *par, const double *unk,
                   double *out) {
  (void)par;
  out[0] = agg[0];
  out[1] = agg[1];
  out[2] = agg[2];
  out[3] = unk[0];
}

static const mrt_name states[] = {
    {"y", "um", "height", 0},
    {"z", "", "slope dy/dt", 0},
};
static const mrt_name params[] = {
    {"p", "1/um^2", "stiffness of the restoring term", 0},
    {"cap", "1/um^2", "the rhs is NaN for p >= cap (to make steps fail)", 0},
};
static const mrt_name unknowns[] = {{"s", "1/um", "initial slope", 0}};
static const mrt_output_info outputs[] = {
    {{"slope", "1/um", "z at t = 0", 0}, -1, -1},
    {{"area", "um^2", "integral of y", 0}, -1, -1},
    {{"zend", "", "z at t = 1", 0}, -1, -1},
    {{LIN_S_OUT, "1/um", "the unknown s", 0}, -1, -1},
};
static const mrt_phase_info phases[] = {{"main", 0, 11, 0.0}};
static const double param_default[] = {1.0, 100.0};
static const mrt_agg aggs[] = {
    {MRT_AGG_START, 0, 0},
    {MRT_AGG_INTEGRAL, 0, 1},
    {MRT_AGG_END, 0, 0},
};
/* Lines of spec_source below, so failures can name them. */
static const int rhs_line[] = {1, 2};
static const int bc_line[] = {3, 4, 5};
static const char *const bc_text[] = {"y(0) = 0", "y(1) = 1", "z(0) = s"};

static const mrt_problem lin = {
    .abi_version = LIN_ABI,
    .name = "lin",
    .spec_file = "linprob.c",
    .spec_source = "y' = z\nz' = -p y\ny(0) = 0\ny(1) = 1\nz(0) = s\n",
    .spec_hash = "0123456789abcdef",
    .indep = "t",
    .n_state = 2,
    .n_param = 2,
    .n_unknown = 1,
    .n_phase = 1,
    .n_bc = 3,
    .n_output = 4,
    .n_oexpr = 2,
    .n_agg = 3,
    .states = states,
    .params = params,
    .unknowns = unknowns,
    .outputs = outputs,
    .phases = phases,
    .param_default = param_default,
    .bounds = bounds,
    .bounds_jac = bounds_jac,
    .rhs = rhs,
    .rhs_jac = rhs_jac,
    .bc = bc,
    .bc_jac = bc_jac,
    .bc_mask_ends = mask_ends,
    .bc_mask_unk = mask_unk,
    .unknown_guess = unknown_guess,
    .guess = guess,
    .oexpr = oexpr,
    .aggs = aggs,
    .output = output,
    .rhs_line = rhs_line,
    .bc_line = bc_line,
    .bc_text = bc_text,
    .rtol = 1e-6,
    .atol = 1e-9,
    .max_nodes = 2000,
    .sweep_param = 0,
    .sweep_from = 1.0,
    .sweep_to = 4.0,
    .sweep_steps = 6,
};

int main(int argc, char **argv) { return mrt_main(&lin, argc, argv); }
