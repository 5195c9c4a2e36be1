/*
 * memrt.h -- the one versioned interface between memc-generated code and
 * libmemrt, the collocation BVP runtime: its API.
 *
 * Design: a problem is a single `const mrt_problem` value.  Generated code
 * (or a hand-written test) fills it with dimensions, pure C callbacks, name
 * maps, Jacobian sparsity and spec line numbers; it holds no globals and no
 * mutable state, so one problem may be solved by many solvers at once.  All
 * mutable memory lives in runtime objects the caller creates and frees
 * (mrt_solver, mrt_solution, mrt_run).  The runtime never calls exit().
 *
 * The kernel ABI (mrt_problem: what generated code implements) is in
 * memrt_abi.h, included here.  Sections:
 *   2. Runtime: options, status codes, solutions, the solver, sweeps
 *   3. Runtime: output (HDF5, CSV) and the command line driver
 *
 * Conventions: those of memrt_abi.h (n = n_state, nu = n_unknown,
 * n_param, m = n_phase; ends; row-major).  A NULL parameter vector means
 * the problem's param_default.
 */
#ifndef MEMRT_H
#define MEMRT_H

#include <stddef.h>
#include <stdio.h>

#include "memrt_abi.h"

#ifdef __cplusplus
extern "C" {
#endif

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

/* Progress of a run: called as steps are kept (done = steps kept so far,
 * planned = the sweep's planned count or a continuation's max_points,
 * value = the swept or continued parameter).  When it is called,
 * run->steps[0 .. done) are final: a step whose record may still change
 * (a continuation's extremum that a fold at the same place can replace,
 * a sweep point whose determinant sign is filled in later) is reported
 * with a later call, so done may grow by more than one between calls. */
typedef void (*mrt_progress_fn)(void *data, int done, int planned,
                                double value);

/* Progress of a preparation stage: as mrt_progress_fn, with the stage's
 * index in mrt_problem.stages. */
typedef void (*mrt_stage_progress_fn)(void *data, int stage, int done,
                                      int planned, double value);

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
  mrt_stage_progress_fn stage_progress;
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

/* The problem with the defaults of its optional fields applied (the one
 * place they are: memrt_abi.h lists them): NULL strings "" (indep "t"),
 * no default sweep spelled sweep_param = -1 and sweep_steps = 0 (either
 * sweep_steps = 0 or sweep_param < 0 means none), rtol, atol, max_nodes
 * the runtime's (1e-3, 1e-6, 10000) when 0; the NULL callbacks and tables
 * that have defaults stay NULL and the runtime reads them as documented
 * (dense masks, zero unknowns, bounds free of the unknowns).  The solver
 * and mrt_main work on this copy; out may be P itself. */
void mrt_problem_defaults(const mrt_problem *P, mrt_problem *out);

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
  int scheme;         /* ABI 3: the mrt_scheme_kind that solved it (the
                         outputs' quadrature follows it; 0: lobatto3) */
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
  double *par;    /* [n_param] full parameter vector used */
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
  /* Stages (mrt_problem.stages): prep is the run of the stage before this
   * run (NULL: none), which holds the one before it in its own prep; a
   * stage's run has stage set (NULL for the problem's own run), and its P
   * is the problem as the stage numbers it (the stage's parameters: the
   * kept parameters, then the fixed unknowns; its unknowns: the kept
   * unknowns, then the freed parameters), owned by the run (view).  All
   * freed by mrt_run_free; the stages are written to /stages/NAME. */
  struct mrt_run *prep;
  const mrt_stage *stage;
  struct mrt_view *view;
} mrt_run;


/* Run a sweep (or single solve) of P at par: P's stages first (in order,
 * each to its end), then the sweep from the last stage's solution (or
 * from P's guess).  Every converged step is kept in run even when a later
 * one fails.  Returns run->rep.status. */
int mrt_run_sweep(const mrt_problem *P, const mrt_options *opt,
                  const double *par, const mrt_sweep *sw, mrt_run *run,
                  mrt_progress_fn progress, void *progress_data);
void mrt_run_free(mrt_run *run);

/* Pseudo-arclength continuation (cont.c) from P's guess (or its stages)
 * at par with the continuation c; every point, event points included, is
 * kept in run->steps in branch order.  switch_branch = 1: at the first
 * simple branch point follow the other branch (AUTO's ISW = -1).
 * Returns run->rep.status. */
int mrt_run_continue(const mrt_problem *P, const mrt_options *opt,
                     const double *par, const mrt_continuation *c,
                     int switch_branch, mrt_run *run,
                     mrt_progress_fn progress, void *progress_data);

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
