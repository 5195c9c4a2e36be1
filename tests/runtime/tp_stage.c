/*
 * tp_stage.c -- a problem with stages (mrt_stage, AUTO's ICP as data):
 *   y'' = -k^2 y + A,  y(0) = 0, y'(0) = 1, y(1) = r,
 * parameters k, r, unknown A.  Closed form
 *   y(t) = sin(k t)/k + A (1 - cos(k t))/k^2,
 * so r = y(1) and A determine each other.  Two stages run before the
 * problem's own run, both over this one problem: `relax` frees r in place
 * of A, held at 0.5, and sweeps k from 1 to the problem's k; `push` frees
 * r in place of A again and continues A (its parameter n_param + 0) from
 * 0.5 to 1.  The problem's run then starts with r at what `push` solved
 * for and A at the value it was held at (1).  It sets only what it uses:
 * no masks (dense), no spec lines or text, the runtime's tolerances.
 */
#include <math.h>

#include "testutil.h"

enum { N = 2, NE = 2 * N, NBC = 3 };

static void bounds(const double *par, const double *unk, double *start,
                   double *len) {
  (void)par, (void)unk;
  start[0] = 0.0;
  len[0] = 1.0;
}

static void bounds_jac(const double *par, const double *unk, double *dstart,
                       double *dlen) {
  (void)par, (void)unk;
  dstart[0] = dlen[0] = 0.0;
}

static void bounds_pjac(const double *par, const double *unk, double *dstart,
                        double *dlen) {
  (void)par, (void)unk;
  dstart[0] = dstart[1] = dlen[0] = dlen[1] = 0.0;
}

static void rhs(int phase, double t, const double *y, const double *par,
                const double *unk, double *f) {
  (void)phase, (void)t;
  f[0] = y[1];
  f[1] = -par[0] * par[0] * y[0] + unk[0];
}

static void rhs_jac(int phase, double t, const double *y, const double *par,
                    const double *unk, double *dfdy, double *dfdu,
                    double *dfdt) {
  (void)phase, (void)t, (void)y, (void)unk;
  dfdy[0] = 0, dfdy[1] = 1;
  dfdy[2] = -par[0] * par[0], dfdy[3] = 0;
  dfdu[0] = 0, dfdu[1] = 1;
  dfdt[0] = dfdt[1] = 0;
}

static void rhs_pjac(int phase, double t, const double *y, const double *par,
                     const double *unk, double *dfdp) {
  (void)phase, (void)t, (void)unk;
  dfdp[0] = 0, dfdp[1] = 0;                  /* d y' / d k, d r */
  dfdp[2] = -2 * par[0] * y[0], dfdp[3] = 0; /* d v' / d k, d r */
}

static void bc(const double *e, const double *par, const double *unk,
               double *g) {
  (void)unk;
  g[0] = e[0];
  g[1] = e[1] - 1.0;
  g[2] = e[N] - par[1];
}

static void bc_jac(const double *e, const double *par, const double *unk,
                   double *dgde, double *dgdu) {
  (void)e, (void)par, (void)unk, (void)dgdu;
  dgde[0] = 1;
  dgde[NE + 1] = 1;
  dgde[2 * NE + N] = 1;
}

static void bc_pjac(const double *e, const double *par, const double *unk,
                    double *dgdp) {
  (void)e, (void)par, (void)unk;
  for (int i = 0; i < 2 * NBC; i++)
    dgdp[i] = 0;
  dgdp[2 * 2 + 1] = -1; /* d g2 / d r */
}


static void unknown_guess(const double *par, double *unk) {
  (void)par;
  unk[0] = 0.0;
}

static void guess(int phase, double t, const double *par, const double *unk,
                  double *y) {
  (void)phase, (void)par, (void)unk;
  y[0] = t;
  y[1] = 1.0;
}

static void oexpr(int phase, double t, const double *y, const double *par,
                  const double *unk, double *q) {
  (void)phase, (void)t, (void)par, (void)unk;
  q[0] = y[0];
}

static const mrt_agg aggs[] = {{MRT_AGG_END, 0, 0}};

/* y(1), and the unknown A: an output that reads an unknown a stage fixes */
static void output(const double *agg, const double *par, const double *unk,
                   double *out) {
  (void)par;
  out[0] = agg[0];
  out[1] = unk[0];
}

static const mrt_name states[N] = {{"y", "", "", 0}, {"v", "", "y'", 0}};
static const mrt_name params[2] = {{"k", "", "frequency", 0},
                                   {"r", "", "y(1)", 0}};
static const mrt_name unknowns[1] = {{"A", "", "forcing", 0}};
static const double param_default[2] = {1.5, 0.3};
static const mrt_output_info outputs[2] = {{{"y1", "", "", 0}, -1, -1},
                                           {{"A_out", "", "", 0}, -1, -1}};
static const mrt_phase_info phases[1] = {{"all", 0, 20, 0.0}};

static const int free_r[1] = {1};   /* r ... */
static const int fix_A[1] = {0};    /* ... in place of A ... */
static const double at_half[1] = {0.5}; /* ... held at 0.5 */
static const mrt_continuation push_A = {.param = 2 /* n_param + 0: A */,
                                        .from = NAN, .to = 1.0};
static const mrt_stage stages[2] = {
    {.name = "relax", .doc = "r with A = 1/2, k from 1", .n_free = 1,
     .free_param = free_r, .fix_unknown = fix_A, .fix_value = at_half,
     .sweep_param = 0, .sweep_from = 1.0, .sweep_to = 2.0, .sweep_steps = 5},
    {.name = "push", .n_free = 1, .free_param = free_r, .fix_unknown = fix_A,
     .fix_value = at_half, .cont = &push_A},
};

const mrt_problem tp_stage = {
    .abi_version = MRT_ABI_VERSION,
    .name = "stage",
    .spec_file = "tests/runtime/tp_stage.c",
    .indep = "t",
    .n_state = N, .n_param = 2, .n_unknown = 1, .n_phase = 1, .n_bc = NBC,
    .n_output = 2, .n_oexpr = 1, .n_agg = 1,
    .states = states, .params = params, .unknowns = unknowns,
    .outputs = outputs, .phases = phases, .param_default = param_default,
    .bounds = bounds, .bounds_jac = bounds_jac,
    .rhs = rhs, .rhs_jac = rhs_jac,
    .rhs_pjac = rhs_pjac, .bc_pjac = bc_pjac, .bounds_pjac = bounds_pjac,
    .bc = bc, .bc_jac = bc_jac,
    .unknown_guess = unknown_guess, .guess = guess,
    .oexpr = oexpr, .aggs = aggs, .output = output,
    .n_stage = 2, .stages = stages,
};
