/*
 * solver.h -- the solver object's state, shared by the three files that
 * make it (private to them; the rest of the runtime sees mrt_solver as an
 * opaque type through memrt.h):
 *
 *   solve.c   the object, options and problem checks, the solve loop
 *             (Newton on a mesh, then the residual control), the
 *             bordered system of the continuation
 *   newton.c  Newton on one mesh: KINSOL and the linear solver (KLU),
 *             the determinant sign, the bordered linear solve
 *   mesh.c    bvp4c's mesh adaptation: which interval gets nodes, the
 *             next mesh and the solution carried onto it
 */
#ifndef MRT_SOLVER_H
#define MRT_SOLVER_H

#include "mrt_internal.h"

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>

#define MRT_KIN_CLONES 16

struct mrt_solver {
  const mrt_problem *P; /* = &Pd */
  mrt_problem Pd;       /* the problem with its defaults (mrt_problem_defaults) */
  double rfloor; /* roundoff floor of a collocation row, in state scales */
  mrt_options opt;
  SUNContext ctx;
  mrt_colloc C;
  /* KINSOL objects of the current pattern */
  void *kmem;
  N_Vector x, us, fs;
  double *usinv; /* [kin_cap] 1 / us, set with us (set_scales) */
  SUNMatrix A;
  SUNLinearSolver LS;  /* Newton's: the band solver (linsol_abd.c) ... */
  SUNLinearSolver klu; /* ... and KLU, its fallback */
  int *kin_off; /* [m+1] pattern key, kin_NX == 0: none */
  int kin_NX, kin_next;
  int64_t kin_nnz;
  sunindextype kin_cap, kin_capnnz; /* allocated sizes (unknowns, nnz) */
  N_Vector clone[MRT_KIN_CLONES];   /* KINSOL's work vectors (its clones) */
  int nclone, clone_overflow;
  int jac_failed;
  int nfunc, max_func, nonfinite_iterate;
  int factored; /* last Newton run factored a Jacobian */
  /* fact_ok: KLU holds the factorization of the last successful solve's
   * (bordered) Jacobian on C's current mesh, at its last Newton iterate
   * or at the solution, with the parameters fact_par and the border row
   * in C->arc_w; mrt_solver_bordered then refines against it instead of
   * refactoring. */
  int fact_ok;
  double *fact_par; /* [n_param] */
  char kin_msg[256];
  /* work, grown as needed */
  int cap_N;
  double *xw;      /* [NX] current iterate/solution */
  double *xn;      /* [NX] next mesh values */
  double *tn;      /* [N'] next mesh tau */
  int *offn;       /* [m+1] */
  double *defect;  /* [N] interval defects */
  /* mesh.c: each phase's two end intervals as the last mesh pass of this
   * solve split them (defect and width before the split; end_h 0: not
   * split), for grading at an end where splitting did not reduce the
   * defect as the scheme's order predicts; ends_pass: that pass (0: none) */
  int ends_pass;
  /* merges need both defects at least this (0 in the solver's own
   * passes; MRT_COARSEN_FLOOR rtol while coarsening ahead, solve.c) */
  double merge_floor;
  double *end_d, *end_h; /* [2 m] */
  int *act;              /* [N] mesh.c: each interval's action */
  unsigned char *gr;     /* [N] mesh.c: graded towards its end */
  double *res;     /* [NX] residual */
  double *xlast;   /* [NX] point of the last successful residual */
  int xlast_ok;
  unsigned char *seen; /* [NX] permutation parity */
  /* continuation: the arclength condition of the bordered solve under
   * way (NULL: the plain system) and a vector for bordered solves */
  const mrt_arc *arc;
  N_Vector tv;
  /* Newton's own full-step iteration (newton.c, chord_newton) */
  N_Vector dx;   /* the step */
  double *xold;  /* [NX] the iterate before the step */
  /* lfact: the linear solver holds factors of a Jacobian of the current
   * pattern (at some earlier iterate, possibly of an earlier solve),
   * good enough for chord steps; keep_fact: a solve may start from them
   * (a sweep sets it: its steps share the mesh and the border row) and
   * leaves det_sign to the caller's fresh factorization */
  int lfact, keep_fact;
  /* The border row the held factors were made with (frow, [kin_cap];
   * frow_ok: known, i.e. the factors are of a bordered matrix factored
   * by newton.c itself, not inside KINSOL): a solve starts from held
   * factors only when they are of its own border row (newton.c,
   * held_row_same). */
  double *frow;
  int frow_ok;
  /* Newton steps taken since the last factorization and the sum of their
   * scaled sizes (KINSOL's relative max norm): the factors stand for the
   * solution's (its determinant sign, the tangent) only while they are of
   * one of the last iterates or of a point very close (solve.c) */
  int fact_age;
  double fact_dist;
  /* work counters over the solver's life (measurement only) */
  long cnt_jac, cnt_fact, cnt_res, cnt_defect, cnt_pass, cnt_newton, cnt_solve;
  int trace;
};

/* ---- newton.c ---- */
/* KINSOL, the matrix, the linear solver and the vectors for C's current
 * pattern: kept at a capacity, rebuilt only when it is exceeded. */
int mrt_newton_setup(mrt_solver *S);
void mrt_newton_free(mrt_solver *S);
/* One Newton solve on the current mesh; x in/out. */
int mrt_newton_run(mrt_solver *S, double *x, int *iters, mrt_report *rep);
/* Sign of det J at x (0: unknown), from the factors of the last Newton
 * run (refresh = 0) or of a fresh Jacobian at x. */
int mrt_newton_det_sign(mrt_solver *S, const double *x, int refresh);
/* Newton's chord rule: may the factors stay after a chord step that took
 * the scaled residual from fn to fnew (ftol: the tolerance, rate: the
 * contraction asked for, 0: exact Newton)?  (Exported for its test.) */
int mrt_newton_chord_keep(double fn, double fnew, double ftol, double rate);
/* rep: a non-finite value, from C->bad, `when` appended to the message */
void mrt_newton_report_bad(mrt_solver *S, mrt_report *rep, const char *when);
/* The bordered linear solve at x (C holds the border and arclength row):
 * b = e_last, or with null = 1 a fixed generic vector in the state rows;
 * reuse = 1: refine against the last solve's factors first (with the
 * Jacobian at x); 2: solve with those factors as they are (they are of an
 * iterate of the solve that ended at x).  On MRT_OK
 * *v points at the solution (valid until the next Newton call). */
int mrt_newton_bordered(mrt_solver *S, const double *x, int null, int reuse,
                        const double **v, mrt_report *rep);

/* ---- mesh.c ---- */
/* Work arrays for meshes of up to N nodes (geometric growth). */
int mrt_mesh_grow(mrt_solver *S, int N);
/* Node count of the next mesh, from the interval defects S->defect. */
int mrt_mesh_plan(const mrt_solver *S, int pass, double refine);
/* Coarsening ahead (mrt_solver_premesh with min_drop, mrt_solver_coarsen)
 * leaves every interval whose defect is below this fraction of rtol as
 * wide as it is (merges none, weighs it 1 in mrt_mesh_equi): so far
 * under the tolerance a defect says nothing about the mesh's resolution
 * (on a trivial branch, u = 0, it is exactly 0), while the linearization
 * the continuation's tangents and determinant signs come from still
 * needs the mesh (its branch point moves with a coarser one). */
#define MRT_COARSEN_FLOOR 1e-6
/* A sweep's coarsened mesh is equidistributed for this defect (times
 * rtol), the bound the pass's merges keep to (mesh.c, merges): 0.1 rtol
 * leaves a branch room for its defects to grow eightfold before the mesh
 * is refined again.  Measured (docs/performance.md): 0.1 and 0.12 keep
 * the key errors as they were; 0.15-0.25 save more on ./pull (up to 13%)
 * for a force error up to 9.5e-6 instead of 5.1e-6. */
#define MRT_COARSEN_TARGET 0.1
/* How many merges the pass would make on the mesh off/tau (S's phases)
 * with the interval defects defect, where none is above rtol; with drop
 * [off[m]], the nodes they remove are flagged 1 there (the others 0). */
int mrt_mesh_merges(const mrt_solver *S, const int *off, const double *tau,
                    const double *defect, unsigned char *drop);
/* The equidistributing mesh of coarsening ahead: each phase's intervals
 * chosen so that every one's defect, by res ~ h^e from the old mesh
 * off/tau and its interval defects, is about target (see equi_weight in
 * mesh.c for the limits).  Returns its node count; with fill, writes it
 * into S->offn/tn (capacity for that count). */
int mrt_mesh_equi(mrt_solver *S, const int *off, const double *tau,
                  const double *defect, double target, int fill);
/* x (on S->C's mesh) carried onto S->offn/tn by the interpolant into
 * S->xn. */
void mrt_mesh_carry(mrt_solver *S, const double *x);
/* The next mesh into S->offn/tn, x carried onto it into S->xn. */
void mrt_mesh_build(mrt_solver *S, const double *x, int pass, double refine);

#endif /* MRT_SOLVER_H */
