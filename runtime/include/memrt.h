/*
 * memrt.h -- the one versioned interface between memc-generated code and
 * libmemrt, the collocation BVP runtime.
 *
 * Design: a problem is a single `const mrt_problem` value.  Generated code
 * (or a hand-written test) fills it with dimensions, pure C callbacks, name
 * maps, Jacobian sparsity and spec line numbers; it holds no globals and no
 * mutable state, so one problem may be solved by many solvers at once.  All
 * mutable memory lives in runtime objects the caller creates and frees
 * (mrt_solver, mrt_solution, mrt_run).  The runtime never calls exit().
 *
 * Sections:
 *   1. ABI: the problem description generated code implements
 *   2. Runtime: options, status codes, solutions, the solver, sweeps
 *   3. Runtime: output (HDF5, CSV) and the command line driver
 *
 * Conventions used throughout:
 *   n  = n_state, nu = n_unknown, np = n_param, m = n_phase.
 *   Phase k covers t in [start_k, start_k + len_k]; start and len may
 *   depend on par and unk.  Internally each phase is mapped to tau in [0,1].
 *   "ends" is the array of state values at every phase end, laid out as
 *   ends[(2k)*n + j] = y_j(start_k), ends[(2k+1)*n + j] = y_j(end_k).
 *   Dense matrices are row-major.
 *
 * ABI versioning: MRT_ABI_VERSION changes whenever the layout or meaning of
 * mrt_problem changes; the runtime refuses a problem built for another
 * version (status MRT_EABI) instead of misreading it.
 *   1  first version
 *   2  parameter Jacobians (rhs_pjac, bc_pjac, bounds_pjac) and the
 *      default continuation (cont)
 *   3  the collocation scheme (scheme)
 */
#ifndef MEMRT_H
#define MEMRT_H

#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

#define MRT_ABI_VERSION 3

/* ======================================================================
 * 1. ABI
 * ====================================================================== */

/* Name, unit and one-line doc of a parameter, unknown, state or output,
 * with the spec line that declared it (0 when hand-written). */
typedef struct mrt_name {
  const char *name;
  const char *unit; /* "" when dimensionless / unspecified */
  const char *doc;  /* "" when none */
  int line;
} mrt_name;

typedef struct mrt_phase_info {
  const char *name;
  int line;
  int nodes;      /* initial mesh nodes (>= 2) */
  double cluster; /* 0: uniform; c > 0: geometric grading towards the start,
                     neighbouring-interval ratio (1+c); c < 0: towards end */
} mrt_phase_info;

/* Scalar outputs are built in two stages, so the runtime owns all
 * quadrature and search along the mesh:
 *   aggregates  agg_i = op_i( q_{expr_i}(t, y(t)) ) over phase_i
 *   outputs     out   = output(agg, par, unk)                          */
typedef enum mrt_agg_kind {
  MRT_AGG_START = 0, /* q at the start of the phase                      */
  MRT_AGG_END = 1,   /* q at the end of the phase                        */
  MRT_AGG_INTEGRAL = 2, /* integral of q dt over the phase (-1: all)     */
  MRT_AGG_MIN = 3,   /* min of q over the phase (-1: all)                */
  MRT_AGG_MAX = 4    /* max of q over the phase (-1: all)                */
} mrt_agg_kind;

typedef struct mrt_agg {
  int kind;  /* mrt_agg_kind */
  int phase; /* 0..m-1, or -1 for all phases (INTEGRAL/MIN/MAX only)     */
  int expr;  /* index into the q vector written by oexpr                 */
} mrt_agg;

/* An output may instead be a derivative along a sweep: when d_num >= 0 its
 * value is d out[d_num] / d out[d_den], taken by the runtime with finite
 * differences over the converged sweep steps (NaN for a lone solve). */
typedef struct mrt_output_info {
  mrt_name n;
  int d_num, d_den; /* -1, -1 for an ordinary output */
} mrt_output_info;

/* A pseudo-arclength continuation in one parameter (`continue` in a spec,
 * --continue on the command line): follows the branch through folds from
 * `from` until the parameter leaves [min(from,to), max(from,to)] (the last
 * point lies exactly on the bound it crossed) or after max_points points.
 * Steps are arclengths in the parameter's units (the solution's change is
 * scaled into the same measure, docs/continuation.md). */
typedef struct mrt_continuation {
  int param;       /* index into params */
  double from, to; /* from = NaN: the parameter's value when it begins */
  double step;     /* initial step; 0: |to - from| / 50 */
  double max_step; /* largest step; 0: |to - from| / 10 */
  int max_points;  /* 0: 1000 */
} mrt_continuation;

/* ABI 3: the collocation scheme (`solver scheme = ...` in a spec,
 * --scheme on the command line).  0 is the runtime's default. */
typedef enum mrt_scheme_kind {
  MRT_SCHEME_DEFAULT = 0,
  MRT_SCHEME_LOBATTO3 = 1 /* 3-stage Lobatto IIIA (Simpson), order 4: bvp4c */
} mrt_scheme_kind;

typedef struct mrt_problem {
  int abi_version; /* MRT_ABI_VERSION */
  const char *name;
  const char *spec_file;   /* path as given to memc, or "" */
  const char *spec_source; /* whole spec text, or "" */
  const char *spec_hash;   /* hex content hash of spec_source */
  const char *indep;       /* name of the independent variable */

  int n_state, n_param, n_unknown, n_phase, n_bc, n_output;
  int n_oexpr, n_agg;

  const mrt_name *states;         /* [n] */
  const mrt_name *params;         /* [np] fixed, settable, sweepable */
  const mrt_name *unknowns;       /* [nu] solved with the shape       */
  const mrt_output_info *outputs; /* [n_output] */
  const mrt_phase_info *phases;   /* [m] */
  const double *param_default;    /* [np] */

  /* Phase intervals: start[k], len[k]; and their derivatives with respect
   * to the unknowns, dstart[k*nu + u], dlen[k*nu + u]. */
  void (*bounds)(const double *par, const double *unk, double *start,
                 double *len);
  void (*bounds_jac)(const double *par, const double *unk, double *dstart,
                     double *dlen);

  /* ODE right-hand side of phase k: dy/dt = f(t, y, par, unk). */
  void (*rhs)(int phase, double t, const double *y, const double *par,
              const double *unk, double *f);
  /* Its Jacobians: dfdy [n*n], dfdu [n*nu], dfdt [n]. */
  void (*rhs_jac)(int phase, double t, const double *y, const double *par,
                  const double *unk, double *dfdy, double *dfdu,
                  double *dfdt);

  /* ABI 2: parameter Jacobians, dense and row-major with one column per
   * parameter: dfdp [n*np] of rhs at (phase, t, y); dgdp [n_bc*np] of bc;
   * dstart [m*np], dlen [m*np] of bounds.  Continuation in a parameter
   * and stages use them.  NULL: not provided (continuation refuses the
   * problem with MRT_EINVAL). */
  void (*rhs_pjac)(int phase, double t, const double *y, const double *par,
                   const double *unk, double *dfdp);
  void (*bc_pjac)(const double *ends, const double *par, const double *unk,
                  double *dgdp);
  void (*bounds_pjac)(const double *par, const double *unk, double *dstart,
                      double *dlen);

  /* Boundary and interface residuals g [n_bc] from the values at every
   * phase end; n_bc must equal m*n + nu. */
  void (*bc)(const double *ends, const double *par, const double *unk,
             double *g);
  /* dgde [n_bc * 2*m*n], dgdu [n_bc * nu]; dense, zero outside the masks */
  void (*bc_jac)(const double *ends, const double *par, const double *unk,
                 double *dgde, double *dgdu);
  const unsigned char *bc_mask_ends; /* [n_bc * 2*m*n], 1 = may be nonzero */
  const unsigned char *bc_mask_unk;  /* [n_bc * nu] */

  /* Initial guess: unknowns first, then states at t in phase k. */
  void (*unknown_guess)(const double *par, double *unk);
  void (*guess)(int phase, double t, const double *par, const double *unk,
                double *y);

  /* Output expressions q [n_oexpr] and the final outputs. */
  void (*oexpr)(int phase, double t, const double *y, const double *par,
                const double *unk, double *q);
  const mrt_agg *aggs; /* [n_agg] */
  void (*output)(const double *agg, const double *par, const double *unk,
                 double *out);

  /* Spec line of every equation row, for diagnostics. */
  const int *rhs_line; /* [m*n]: phase k, state j at k*n + j */
  const int *bc_line;  /* [n_bc] */
  const char *const *bc_text; /* [n_bc] the condition as written, or NULL */

  /* Solver defaults from the spec (the command line may override). */
  double rtol, atol;
  int max_nodes;
  /* Default sweep: parameter index (-1: single solve), range, step count. */
  int sweep_param;
  double sweep_from, sweep_to;
  int sweep_steps;
  /* ABI 2: default continuation (NULL: none; then sweep_param applies).
   * A problem has a default sweep or a default continuation, not both. */
  const mrt_continuation *cont;

  /* Preparation stage (NULL: none), AUTO-style exchange of free
   * parameters: `prep` is the same model with some parameters freed as
   * unknowns and some unknowns fixed.  Its sweep runs first; its final
   * solution is this problem's initial guess, with unknowns and parameters
   * carried over by name (a parameter solved for in the stage starts this
   * problem's sweep at the solved value).  The tubule uses it to pull the
   * tether out of the flat patch before it constricts the neck. */
  const struct mrt_problem *prep;
  const char *stage_name; /* "" for the main problem */

  /* ABI 3: the spec's collocation scheme (mrt_scheme_kind; 0: default) */
  int scheme;
} mrt_problem;

/* ======================================================================
 * 2. Runtime: solving
 * ====================================================================== */

typedef enum mrt_status {
  MRT_OK = 0,
  MRT_ENOCONV = 1,    /* Newton did not converge                         */
  MRT_EMAXNODES = 2,  /* the mesh would need more than max_nodes         */
  MRT_ENAN = 3,       /* a residual or Jacobian entry was not finite     */
  MRT_ESINGULAR = 4,  /* the collocation Jacobian is singular            */
  MRT_EFOLD = 5,      /* a sweep passed a fold / branch point            */
  MRT_ESTEP = 6,      /* a sweep step failed even after step halving     */
  MRT_EUSAGE = 7,     /* bad options or arguments                        */
  MRT_EIO = 8,        /* writing output failed                           */
  MRT_ENOMEM = 9,
  MRT_EABI = 10,      /* problem built for another MRT_ABI_VERSION       */
  MRT_EINVAL = 11,    /* inconsistent problem description                */
  MRT_EINTR = 12      /* interrupted (mrt_options.interrupt was raised)  */
} mrt_status;

const char *mrt_status_name(int status);

/* Progress of a run: called after every kept step (done = steps kept so
 * far, planned = the sweep's planned count or a continuation's
 * max_points, value = the swept or continued parameter). */
typedef void (*mrt_progress_fn)(void *data, int done, int planned,
                                double value);

typedef struct mrt_options {
  double rtol;      /* bvp4c RelTol (default 1e-3)  */
  double atol;      /* bvp4c AbsTol (default 1e-6)  */
  int max_nodes;    /* over all phases (default 10000) */
  int max_newton;   /* Newton iterations per mesh (default 40) */
  int max_mesh_passes; /* refinement passes per solve (default 40) */
  int fixed_mesh;   /* 1: solve on the given mesh only, no adaptation */
  int quiet;        /* 1: no progress bar or notes on stderr */
  int max_halvings; /* sweep step halvings before a step fails (default 6) */
  double jump_factor; /* fold detector: a step whose solution change per
                         parameter change exceeds this multiple of the
                         previous step's is flagged (default 20) */
  /* NULL, or a flag (set by a signal handler) that stops a sweep or a
   * continuation after the step being computed; the run then returns
   * MRT_EINTR with every converged step kept. */
  const volatile int *interrupt;
  /* NULL, or called after every kept step of a preparation stage's run
   * (the run's own progress callback sees only the main run's steps). */
  mrt_progress_fn stage_progress;
  void *stage_progress_data;
  /* collocation scheme (mrt_scheme_kind): default the problem's, else
   * MRT_SCHEME_LOBATTO3 */
  int scheme;
  /* Newton's linear solver: MRT_LINSOL_AUTO (0, the default: the
   * structured band solver where the Jacobian's pattern and numbers suit
   * it, else KLU), MRT_LINSOL_KLU, or MRT_LINSOL_BANDED (the band solver
   * only; what it cannot take fails as a singular Jacobian). */
  int linear_solver;
} mrt_options;
#define MRT_LINSOL_AUTO 0
#define MRT_LINSOL_KLU 1
#define MRT_LINSOL_BANDED 2

/* Fill opt with defaults, taking rtol/atol/max_nodes from P when set. */
void mrt_options_default(mrt_options *opt, const mrt_problem *P);

typedef struct mrt_stats {
  int newton_iters;   /* total over mesh passes */
  int mesh_passes;
  int jac_evals;
  int rhs_evals;
  int nodes;          /* final node count over all phases */
  double max_residual;/* final max scaled interval residual (bvp4c sense) */
  int det_sign;       /* sign of det of the collocation Jacobian, relative
                         to the mesh-independent reference ordering; 0 if
                         unknown */
  double seconds;
} mrt_stats;

/* A mesh with states: guess on input to mrt_solve, answer on output. */
typedef struct mrt_solution {
  int n_state, n_phase, n_unknown, n_output;
  int n_total;   /* nodes over all phases */
  int *off;      /* [m+1] phase k owns nodes off[k] .. off[k+1]-1 */
  double *tau;   /* [n_total] phase-local coordinate in [0,1] */
  double *t;     /* [n_total] independent variable */
  double *y;     /* [n_total * n] node-major */
  double *unk;   /* [nu] */
  double *out;   /* [n_output] (filled by mrt_outputs) */
  mrt_stats stats;
} mrt_solution;

/* Where a failure came from, for messages that name the spec line. */
typedef struct mrt_report {
  int status;
  char message[1024];
  int row_kind;    /* 0 none, 1 ODE row, 2 boundary/interface condition */
  int phase, index;/* phase and state (ODE) or condition index (BC) */
  int line;        /* spec line of that row, 0 if unknown */
  double t;        /* where (ODE rows) */
  double value;    /* the offending residual value */
} mrt_report;

/* Allocate a solution with the given node counts per phase (NULL: the
 * problem's initial mesh), filled with the problem's initial guess. */
int mrt_solution_guess(mrt_solution *s, const mrt_problem *P,
                       const double *par, const int *nodes,
                       mrt_report *rep);
int mrt_solution_alloc(mrt_solution *s, const mrt_problem *P,
                       const int *nodes);
int mrt_solution_copy(mrt_solution *dst, const mrt_solution *src);
void mrt_solution_free(mrt_solution *s);
/* Evaluate y at t in phase k with the C1 cubic interpolant. */
void mrt_solution_eval(const mrt_problem *P, const double *par,
                       const mrt_solution *s, int phase, double t,
                       double *y);

typedef struct mrt_solver mrt_solver;

mrt_solver *mrt_solver_new(const mrt_problem *P, const mrt_options *opt,
                           mrt_report *rep);
void mrt_solver_free(mrt_solver *S);

/* Solve with par fixed, starting from sol (mesh, states, unknowns); on
 * MRT_OK sol holds the converged solution on the adapted mesh and its
 * outputs.  On failure sol is left as the input guess. */
int mrt_solve(mrt_solver *S, const double *par, mrt_solution *sol,
              mrt_report *rep);

/* Compute sol->out from sol (aggregates, then P->output). */
int mrt_outputs(const mrt_problem *P, const double *par, mrt_solution *sol);

/* ---- sweeps: natural-parameter continuation over one parameter ---- */

typedef struct mrt_sweep {
  int param;   /* index into params, -1: a single solve */
  double from, to;
  int steps;   /* intervals: steps+1 values from..to inclusive */
} mrt_sweep;

/* What a point of a run is (mrt_step.event). */
typedef enum mrt_event_kind {
  MRT_EV_NONE = 0,     /* an ordinary point                               */
  MRT_EV_FOLD = 1,     /* a located fold (limit point) of the parameter   */
  MRT_EV_BRANCH = 2,   /* a branch point (det of the bordered Jacobian
                          changes sign without a fold)                    */
  MRT_EV_EXTREMUM = 3, /* a located extremum of an output (event_output)  */
  MRT_EV_END = 4       /* the last point, located on the bound it crossed */
} mrt_event_kind;

const char *mrt_event_name(int kind); /* "", "fold", "branch", "extremum",
                                         "end" */

typedef struct mrt_step {
  double value;   /* the swept parameter's value */
  double *par;    /* [np] full parameter vector used */
  mrt_solution sol;
  int halvings;   /* how many times the step was halved to get here */
  /* continuation only (0 in a sweep): */
  int event;        /* mrt_event_kind */
  int event_output; /* output index of an MRT_EV_EXTREMUM, else -1 */
  int branch;       /* branch segment: 0 before the first fold, 1 after */
  double arclength; /* scaled arclength from the first point */
  double dpds;      /* d value / d arclength: the tangent's parameter part */
} mrt_step;

typedef struct mrt_run {
  const mrt_problem *P;
  mrt_sweep sweep;
  int is_cont;          /* 1: a continuation (cont below), 0: a sweep */
  mrt_continuation cont;
  int n_steps, cap;  /* converged steps kept, in order */
  mrt_step *steps;
  int planned;       /* steps+1 */
  mrt_report rep;    /* MRT_OK, or why the sweep stopped */
  int failed_step;   /* index (0-based, of planned values) that failed, -1 */
  double failed_value;
  double seconds;
  struct mrt_run *prep; /* the preparation stage's run (P->prep), or NULL;
                           freed by mrt_run_free, written to /stages */
} mrt_run;


/* Run a sweep (or single solve) from P's guess.  Every converged step is
 * kept in run even when a later one fails.  Returns run->rep.status. */
int mrt_run_sweep(const mrt_problem *P, const mrt_options *opt,
                  const double *par, const mrt_sweep *sw, mrt_run *run,
                  mrt_progress_fn progress, void *progress_data);
void mrt_run_free(mrt_run *run);

/* Pseudo-arclength continuation (cont.c) from P's guess (or its stage)
 * at par with the continuation c; every point, event points included, is
 * kept in run->steps in branch order.  switch_branch = 1: at the first
 * simple branch point follow the other branch (AUTO's ISW = -1).
 * Returns run->rep.status. */
int mrt_run_continue(const mrt_problem *P, const mrt_options *opt,
                     const double *par, const mrt_continuation *c,
                     int switch_branch, mrt_run *run,
                     mrt_progress_fn progress, void *progress_data);

/* Run P->prep (its own sweep, and its prep first if it has one) and build
 * P's initial guess from its final solution: mesh and states as they are,
 * P's unknowns from the same-named unknowns or parameters of the stage,
 * and P's parameters that the stage solved for set to the solved values in
 * par (carried[i] = 1 for those; carried may be NULL).  mrt_run_sweep calls
 * it for a problem with a prep; a sweep whose `from` is NaN starts at the
 * parameter's value after this (the rest value the stage found). */
int mrt_stage_guess(const mrt_problem *P, const mrt_options *opt,
                    double *par, unsigned char *carried, mrt_solution *guess,
                    mrt_report *rep, mrt_run **stage_run);
/* stage_run (may be NULL): receives the stage's run, converged or not, to
 * be freed with mrt_run_free and free(). */

/* Fill the sweep-derivative outputs (d_num >= 0) of every step. */
void mrt_run_derivatives(mrt_run *run);

/* ======================================================================
 * 3. Runtime: output and the command line
 * ====================================================================== */

/* Write run to an HDF5 file (layout in docs/output.md), atomically:
 * written under a temporary name and renamed. */
int mrt_write_h5(const mrt_run *run, const mrt_options *opt,
                 const char *path, mrt_report *rep);
/* CSV summary: one row per converged step; path "-" is stdout. */
int mrt_write_csv(const mrt_run *run, const char *path, mrt_report *rep);
/* Human summary table. */
void mrt_print_table(const mrt_run *run, FILE *fp);

/* The whole program every generated problem has:
 *   ./NAME [--set P=V]... [--sweep P=FROM:TO:N] [--tol RTOL]
 *          [--max-nodes N] [--csv FILE|-] [--h5 FILE] [--quiet] [--help]
 * Returns the process exit status: 0 all steps converged, 1 some failed
 * (converged ones written), 2 usage error. */
int mrt_main(const mrt_problem *P, int argc, char **argv);

#ifdef __cplusplus
}
#endif
#endif /* MEMRT_H */
