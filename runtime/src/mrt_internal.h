/*
 * mrt_internal.h -- private interfaces between the files of libmemrt.
 *
 * Design: the collocation system (colloc.c) owns the mesh, the unknown
 * vector layout, the CSR sparsity pattern and every call into the
 * problem's callbacks; the Newton driver (solve.c) only sees "residual",
 * "Jacobian into CSR values" and "interval defects".  The per-interval
 * discretisation is a small table of function pointers (mrt_scheme):
 * Simpson's (lobatto3) and the 6th-order MIRK (mirk6) sit side by side
 * without touching assembly or Newton; mesh control reads the scheme's
 * defect exponent.
 *
 * Layout of the unknown vector x (size NX = N*n + nu): node p of the
 * concatenated mesh owns x[p*n .. p*n+n-1]; the problem unknowns follow at
 * x[N*n ..].  Residual rows are ordered so that the collocation block of
 * the interval (p, p+1) sits at rows (p+1)*n.., boundary condition r < m*n
 * at rows off[r/n]*n + r%n and condition m*n+u at row N*n+u.  With this
 * order the diagonal blocks are the "reference" matching of rows to
 * columns, so sign(det) is mesh independent as h -> 0 (see docs).
 */
#ifndef MRT_INTERNAL_H
#define MRT_INTERNAL_H

#include "memrt.h"

#include <stdint.h>

typedef struct mrt_colloc mrt_colloc;

/* ---- view.c: the free-parameter map (a stage's view of the problem) ----
 * A reference names a value of the problem: ref >= 0 its parameter ref,
 * ref < 0 its unknown -1-ref.  The view's parameters and unknowns have the
 * problem's counts; see view.c. */
typedef struct mrt_view {
  const mrt_problem *P;   /* the problem whose callbacks run */
  mrt_problem V;          /* P numbered as the view: names and defaults */
  const mrt_stage *stage;
  int *pcol, *ucol;       /* [n_param], [nu]: view parameter i / unknown j is
                             the problem's value pcol[i] / ucol[j] (ref) */
  int *psrc, *usrc;       /* [n_param], [nu]: the problem's parameter p / unknown
                             u is view parameter psrc >= 0, or view unknown
                             -1-psrc */
  mrt_name *names;        /* [n_param + nu] the view's tables */
  double *pdef;           /* [n_param] the view's defaults */
} mrt_view;

/* Build the view of stage st of P (err: why not). */
int mrt_view_new(mrt_view *W, const mrt_problem *P, const mrt_stage *st,
                 char *err, size_t cap);
void mrt_view_free(mrt_view *W);
/* The view parameter of a stage's parameter index q (n_param + i: the
 * fixed unknown i), or -1 (a freed parameter, out of range). */
int mrt_view_param(const mrt_view *W, int q);
/* The problem's vectors (par, unk) from the view's, and back. */
void mrt_view_base(const mrt_view *W, const double *vpar, const double *vunk,
                   double *par, double *unk);
void mrt_view_of(const mrt_view *W, const double *par, const double *unk,
                 double *vpar, double *vunk);
/* s as the problem sees it: *out = *s with out->unk the problem's
 * unknowns; returns the problem's parameters.  work [n_param + nu]; W NULL:
 * par and s as they are. */
const double *mrt_view_sol(const mrt_view *W, const double *par,
                           const mrt_solution *s, mrt_solution *out,
                           double *work);
/* mrt_outputs with mirk6's rhs values taken from the stage cache where
 * fn (the rhs at every node [N n]) and st (per interval [6n]: the three
 * stages' states, then their rhs; mrt_colloc_stage_cache) are not NULL:
 * no rhs call for the integrals; with sl (per interval [3n]: the rhs at
 * the first extension's points s = 1/4, 1/2, 3/4, the defects' slopes)
 * also none for MIN/MAX.  NULL, NULL, NULL: mrt_outputs. */
int mrt_outputs_cached(const mrt_problem *P, const double *par,
                       mrt_solution *sol, const double *fn, const double *st,
                       const double *sl);
/* mrt_outputs of a view's solution. */
int mrt_outputs_view(const mrt_problem *P, const mrt_view *W,
                     const double *par, mrt_solution *sol);

/* Everything a scheme needs about one interval [tau_a, tau_a + h] of
 * phase k: node values and, when jacobians are wanted, node Jacobians of
 * F = dy/dtau (J = dF/dy [n*n], Fu = dF/du [n*nu]). */
typedef struct mrt_ival {
  mrt_colloc *C;
  int phase;
  double tau_a, h;
  const double *ya, *yb, *Fa, *Fb;
  const double *Ja, *Jb, *Fua, *Fub;
  /* the interval's stage cache [6n] (colloc.c: the stage points, then
   * the rhs there) or NULL; stg_ok: it holds this point's stages (read
   * them), else the scheme stores them there */
  double *stg;
  int stg_ok;
  /* the interval's slope cache [3n] (colloc.c: the rhs at the first
   * extension's points, which the defect leaves there) or NULL */
  double *sl;
} mrt_ival;

typedef struct mrt_scheme {
  const char *name;
  int order;
  /* The defect of an interval scales as h^defect_exp (the merge rule's
   * prediction, mesh.c): 3.5 for Simpson, 5.5 for mirk6. */
  double defect_exp;
  /* Collocation residual phi [n] of one interval; when jac != NULL also
   * its Jacobian as one row-major n x (2n + nux) block, row r =
   * [dphi_r/dya | dphi_r/dyb | dphi_r/du] (the interval's CSR rows).
   * Returns 0, or nonzero when an interior evaluation was not finite. */
  int (*interval)(const mrt_ival *iv, double *phi, double *jac);
  /* bvp4c-style scaled L2 defect of the scheme's continuous extension
   * over the interval (carrying a solution onto a new mesh uses the
   * cubic Hermite for every scheme: mrt_colloc_interp). */
  int (*defect)(const mrt_ival *iv, double rtol, double atol, double *res);
} mrt_scheme;

const mrt_scheme *mrt_scheme_lobatto3(void);
/* 6th-order mono-implicit Runge-Kutta (Cash & Singhal's MIRK6): explicit
 * stages, so the same two-block interval pattern as Simpson. */
const mrt_scheme *mrt_scheme_mirk6(void);
/* The stage cache of C when it holds mirk6's stages at node values x
 * with the callbacks' vectors par, unk (compared bit for bit): 1 and
 * *fn, *st as mrt_outputs_cached wants them, *sl the defects' slopes
 * when the last defects were of this point (else NULL); else 0. */
int mrt_colloc_stage_cache(const mrt_colloc *C, const double *x,
                           const double *par, const double *unk,
                           const double **fn, const double **st,
                           const double **sl);
/* mirk6's stages on [ta, ta + ht] of phase k (in t; fa/fb the rhs at
 * the nodes): Y [3n] at t = ta + ht/4, ta + 3ht/4, ta + ht/2 and F [3n]
 * the rhs at the first two, with f5 also at the third.  The outputs'
 * integrals are the scheme's own quadrature on them (outputs.c).
 * Returns 1 when a stage value is not finite. */
int mrt_mirk6_stages(const mrt_problem *P, int k, double ta, double ht,
                     const double *par, const double *unk, const double *ya,
                     const double *yb, const double *fa, const double *fb,
                     double *Y, double *F, int f5);
/* mirk6's O(h^6) continuous extension at t = ta + ht/2 into y [n], from
 * mrt_mirk6_stages' F (with f5); work [6n].  For MIN/MAX (outputs.c).
 * Returns 1 when a value is not finite. */
int mrt_mirk6_inner(const mrt_problem *P, int k, double ta, double ht,
                    const double *par, const double *unk, const double *ya,
                    const double *yb, const double *fa, const double *fb,
                    const double *F, double *y, double *work);
/* The same point from the first extension's slopes sl [3n] (the rhs at
 * s = 1/4, 1/2, 3/4: mrt_colloc_stage_cache's *sl), no rhs call.
 * Returns 1 when a value is not finite. */
int mrt_mirk6_mid(int n, double ht, const double *ya, const double *yb,
                  const double *fa, const double *fb, const double *sl,
                  double *y);
/* The scheme of an mrt_scheme_kind (MRT_SCHEME_DEFAULT: lobatto3). */
const mrt_scheme *mrt_scheme_get(int kind);
/* Doubles of scheme scratch (mrt_colloc.swork) for n states and nu
 * unknowns (one more column with the continuation border). */
size_t mrt_scheme_work(int n, int nu);

/* Report of the first non-finite value met while evaluating. */
typedef struct mrt_badval {
  int kind;  /* 0 none, 1 ODE (phase, index=state, t), 2 BC (index) */
  int phase, index;
  double t, value;
  int in_jac; /* 1: found in a Jacobian */
} mrt_badval;

struct mrt_colloc {
  const mrt_problem *P;
  const mrt_scheme *sch;
  const double *par; /* the run's parameters (the view's numbering) */
  const double *unk; /* unknowns of the current evaluation point (view's) */
  /* The free-parameter map (mrt_colloc_set_view): NULL, or the view whose
   * unknowns and parameters the system's vectors hold.  The callbacks get
   * the problem's own vectors cbp, cbu (par, unk themselves without a
   * view, else bpar, bunk rebuilt at every evaluation), and column c of
   * the unknown block (border included) is the derivative by the
   * problem's value csrc[c] (ref, view.c): an unknown's from rhs_jac,
   * bc_jac and bounds_jac, a parameter's from the parameter Jacobians
   * (evaluated when need_p). */
  const mrt_view *W;
  const double *cbp, *cbu;
  double *bpar, *bunk; /* [n_param], [nu] */
  int *csrc;           /* [nu + 1] */
  int need_p;
  int n, nu, m, nbc;
  int N, NX;       /* nodes, unknowns */
  int cap_N;       /* allocation capacity in nodes */
  int *off;        /* [m+1] */
  double *tau;     /* [cap_N] */
  /* per evaluation */
  double *start, *len, *dstart, *dlen; /* [m], [m], [m*nu], [m*nu] */
  double *F, *J, *Fu;                  /* node F [N*n], J [N*n*n], Fu [N*n*nu] */
  double *f, *fy, *fu, *ft;            /* point scratch for rhs_jac */
  double *ends, *g, *dgde, *dgdu;
  double *blk;     /* interval scratch: phi, Ja, Jb, Ju and scheme work */
  /* rhs_jmask as lists (colloc.c): row r of phase k's dfdy may be
   * nonzero in the jnz[k*n + r] columns jcol[(k*n + r)*n + t]; NULL when
   * the problem has no rhs_jmask (the products scan the numbers) */
  int *jnz, *jcol;
  double *swork;   /* scheme scratch, size colloc_scheme_work() */
  /* CSR pattern of the current mesh */
  int64_t *rowptr, *colind;
  int64_t nnz;
  int64_t cap_nnz;
  /* row -> (phase, state, t) lookup helpers for messages */
  mrt_badval bad;
  long rhs_evals, jac_evals;
  /* fscale helpers: per-phase per-state derivative scale */
  double *fscl; /* [m*n] */
  /* The continuation border (mrt_colloc_set_border): with cpar >= 0 the
   * parameter par[cpar] is the last unknown x[NX-1] (its column holds
   * dF/dp from the problem's parameter Jacobians) and the last row is
   * the arclength condition sum_i arc_w[i] (x[i] - arc_x0[i]) = arc_ds. */
  int cpar;  /* continuation parameter, -1: plain system */
  int nux;   /* columns after the states: nu (+1 with a border) */
  int next;  /* 1 with a border */
  int n_param;
  double *parw;              /* [n_param] par with par[cpar] = x[NX-1] */
  double *fp;                /* [n*n_param] point scratch for rhs_pjac */
  double *dstart_p, *dlen_p; /* [m*n_param] */
  double *dgdp;              /* [nbc*n_param] */
  double *arc_w, *arc_x0;    /* [cap NX] */
  double arc_ds;
  double arc_pscale;         /* scale of the parameter (Newton scaling) */
  int pattern_next;          /* border of the stored CSR pattern */
  /* the stage cache of the last residual (colloc.c, cache_hit) */
  double *sc_fn;             /* [cap N * n] rhs at the nodes */
  double *sc_st;             /* [cap N * 6n] per interval: Y [3n], f [3n] */
  double *sc_sl;             /* [cap N * 3n] per interval: the defect's f at
                                the first extension's s = 1/4, 1/2, 3/4 */
  double *sc_x;              /* [cap N * n] its node states */
  double *sc_cbp, *sc_cbu;   /* [n_param], [nu] its callbacks' vectors */
  const mrt_scheme *sc_sch;
  int sc_ok;
  int sc_dok; /* sc_sl holds the slopes of the cache's point (and sc_ok) */
  int sl_need; /* the problem has a MIN or MAX output (sc_sl is kept) */
};

/* Install (cpar >= 0, a parameter of the view) or remove (cpar = -1) the
 * continuation border; the next mrt_colloc_set_mesh rebuilds the pattern.
 * MRT_EINVAL when the problem has no parameter Jacobians. */
int mrt_colloc_set_border(mrt_colloc *C, int cpar);
/* Install the free-parameter map W (NULL: none) before the first mesh.
 * MRT_EINVAL when a freed parameter needs parameter Jacobians the problem
 * lacks. */
int mrt_colloc_set_view(mrt_colloc *C, const mrt_view *W);
/* The bounds at x (start, len; the border and the view applied). */
void mrt_colloc_bounds(mrt_colloc *C, const double *x);

int mrt_colloc_init(mrt_colloc *C, const mrt_problem *P);
void mrt_colloc_free(mrt_colloc *C);
/* Install a mesh (node counts per phase, concatenated tau); rebuilds the
 * CSR pattern.  Returns MRT_OK or MRT_ENOMEM. */
int mrt_colloc_set_mesh(mrt_colloc *C, const int *off, const double *tau);
/* Evaluate node data (F, and J/Fu when jac) and the bounds at x. */
int mrt_colloc_nodes(mrt_colloc *C, const double *x, int jac);
/* Residual res[NX] at x.  Returns 0, or 1 with C->bad set. */
int mrt_colloc_residual(mrt_colloc *C, const double *x, double *res);
/* Jacobian values in CSR order into data[nnz] at x (C->rowptr/colind give
 * the pattern).  Returns 0, or 1 with C->bad set. */
int mrt_colloc_jacobian(mrt_colloc *C, const double *x, double *data);
/* Interval defects res[N-m] at x (node data must be current). */
int mrt_colloc_defects(mrt_colloc *C, const double *x, double rtol,
                       double atol, double *res);
/* Fill an interval descriptor for the interval starting at node p. */
void mrt_colloc_ival(mrt_colloc *C, const double *x, int k, int p,
                     int jac, mrt_ival *iv);
/* Point evaluation of F (and J, Fu when non-NULL) in phase k at tau;
 * uses the bounds of the last mrt_colloc_nodes call. Returns 0 or 1. */
int mrt_colloc_point(mrt_colloc *C, int k, double tau, const double *y,
                     double *F, double *J, double *Fu);
/* Interpolate the solution x on the current mesh at (phase k, tau): the
 * C1 cubic Hermite through node values and slopes, for every scheme (a
 * Newton guess on a new mesh; see colloc.c). */
void mrt_colloc_interp(mrt_colloc *C, const double *x, int k, double tau,
                       double *y);
/* Which residual row is that? kind 1 ODE / 2 BC, filling rep fields. */
void mrt_colloc_name_row(const mrt_colloc *C, int row, mrt_report *rep);
/* Describe a bad value / a report row as text: "ODE for state 'h' (spec
 * line 42) at alpha=1e-4 in phase 'tube'" or "condition 3 'y(end) = 0'
 * (spec line 30)". */
void mrt_describe_row(const mrt_problem *P, const mrt_report *rep,
                      char *buf, size_t cap);

/* Wall clock seconds (monotonic enough for statistics). */
double mrt_now(void);

/* Evaluate the solution s in phase k at tau with the Hermite cubic, using
 * work [2*n + 2*m] for node slopes and bounds. */
void mrt_solution_eval_tau(const mrt_problem *P, const double *par,
                           const mrt_solution *s, int k, double tau,
                           double *y, double *work);

/* The interval [tau[lo], tau[lo+1]] of phase k of s that holds tau
 * (clamped to [0,1]); *u gets the local coordinate in it. */
int mrt_solution_interval(const mrt_solution *s, int k, double tau,
                          double *u);

/* mrt_solution_interval from a hint (*hint: the last call's interval,
 * or -1), walking up from it when tau[*hint] <= tau: the same interval,
 * one pass over s for ascending tau.  Sets *hint to the interval. */
int mrt_solution_interval_at(const mrt_solution *s, int k, double tau,
                             int *hint, double *u);

/* mrt_solution_eval_tau with mrt_solution_interval_at's hint. */
void mrt_solution_eval_tau_at(const mrt_problem *P, const double *par,
                              const mrt_solution *s, int k, double tau,
                              double *y, double *work, int *hint);

/* mrt_solution_guess with the unknowns u whose fix[u] is not NaN held at
 * fix[u] (fix NULL: none), as a stage that fixes them sees the guess. */
int mrt_solution_guess_fix(mrt_solution *s, const mrt_problem *P,
                           const double *par, const double *fix,
                           const int *nodes, mrt_report *rep);

/* Same node counts and tau values? */
int mrt_solution_same_mesh(const mrt_solution *a, const mrt_solution *b);

/* ---- arc.c: the continuation's scaled inner product ----
 * A point of a branch is (y on a mesh, unknowns u, parameter p); so is a
 * tangent (dy/ds, du/ds, dp/ds, node values on a mesh).  The inner product
 *   <a, b> = sum_j (1/m) sum_k int_0^1 a_j b_j dtau / Y_j^2
 *          + sum_u a_u b_u / U_u^2 + a_p b_p / L^2
 * (trapezoidal in tau on a's mesh, b interpolated linearly onto it) sees
 * the solution and the parameter alike, like AUTO's weighted norm; the
 * scales sc = (Y_1..Y_n, U_1..U_nu, L) are fixed for a whole run. */
typedef struct mrt_arc {
  int param;                /* the continuation parameter */
  const double *sc;         /* [n + nu + 1] */
  const mrt_solution *base; /* the point the step starts from */
  double base_p;
  const mrt_solution *tan;  /* its tangent; NULL: the row is e_p */
  double tan_p;
  double ds;                /* the step, in units of L */
  const mrt_view *view;     /* the points' numbering (NULL: the problem's) */
} mrt_arc;

/* Linear interpolation of s's node values at (phase k, tau). */
void mrt_arc_lin(const mrt_solution *s, int k, double tau, double *y);
/* <a, b> as above. */
double mrt_arc_dot(const mrt_arc *A, const mrt_solution *a, double ap,
                   const mrt_solution *b, double bp);
/* D = b - a on b's mesh (the solution a, parameters par_a, by its C1
 * interpolant): *n2 = <D, D> and *dot = <D, t> for a tangent t of b (on
 * b's mesh, or carried there linearly; NULL: *dot = 0). */
void mrt_arc_secant(const mrt_arc *A, const mrt_problem *P,
                    const double *par_a, const mrt_solution *a, double ap,
                    const mrt_solution *b, double bp, const mrt_solution *t,
                    double tp, double *dot, double *n2);
/* Is the step a -> b continuous with the branch?  The secant must point
 * along both unit tangents (ta at a, tb at b, oriented so that dir = +1 is
 * the direction of travel) within MRT_ARC_MAX_TURN, each judged on its own
 * tangent's mesh, beyond `noise` (the scaled discretisation error of a
 * point: a secant that short says nothing).  Returns the turn, the sum of
 * the two secant-tangent angles (about the angle between the tangents), or
 * -1 for a step that left the branch; *dist = |b - a|. */
#define MRT_ARC_MAX_TURN 0.35
double mrt_arc_turn(const mrt_arc *A, const mrt_problem *P, double noise,
                    const double *par_a, const mrt_solution *a, double ap,
                    const mrt_solution *ta, double tap, const double *par_b,
                    const mrt_solution *b, double bp, const mrt_solution *tb,
                    double tbp, double dir, double *dist);
/* t *= f (node values, unknowns and the parameter part *tp). */
void mrt_arc_scale(mrt_solution *t, double *tp, double f);
/* t = sign * t / |t| in A's norm; 1 (t untouched) when |t| is 0 or not
 * finite. */
int mrt_arc_normalize(const mrt_arc *A, mrt_solution *t, double *tp,
                      double sign);
/* The arclength row on C's current mesh: C->arc_w = weights * tangent,
 * C->arc_x0 = base, C->arc_ds = ds. */
void mrt_arc_fill(mrt_colloc *C, const mrt_arc *A);

/* ---- solve.c: the bordered system ----
 * Solve F(x, p) = 0 with the arclength condition of A, from the guess in
 * sol and par[A->param]; the mesh adapts as in mrt_solve.  On MRT_OK sol
 * and par[A->param] hold the point. */
int mrt_solve_arc(mrt_solver *S, double *par, mrt_solution *sol,
                  const mrt_arc *A, mrt_report *rep);
/* At the point (sol, par), solve [F_x F_p; row] v = b on sol's mesh, the
 * row being A's arclength row (the tangent A->tan, or e_p when NULL), and
 * b = e_last (tangent) or, with null = 1, a fixed vector in the state rows
 * (inverse iteration for a null vector at a branch point).  v goes to
 * tan (same mesh as sol, allocated by the caller or here) and *tan_p;
 * *det gets the sign of the bordered determinant (0: unknown). */
int mrt_solver_bordered(mrt_solver *S, const double *par,
                        const mrt_solution *sol, const mrt_arc *A, int null,
                        mrt_solution *tan, double *tan_p, int *det,
                        mrt_report *rep);
/* on = 1: a solve may start from the factors the solver holds (a sweep's
 * steps share mesh and border row; Newton refreshes them when they stop
 * contracting) and leaves stats.det_sign 0; mrt_solver_bordered then
 * solves with the solve's own factors when they are of one of its last
 * iterates (or within 1e-3 of the solution), else factors afresh, so its
 * *det is of the new point. */
void mrt_solver_keep_factors(mrt_solver *S, int on);
/* The interval defects of the last mesh pass (*nint of them, phase by
 * phase), valid until the next solve. */
const double *mrt_solver_defects(const mrt_solver *S, int *nint);
/* A sweep's mesh adapted ahead: the mesh pass (refinement and merges, as
 * after Newton's first run) on sol's mesh with the interval defects pred
 * instead of measured ones, sol carried onto the new mesh by the
 * scheme's interpolant at parameters par.  With min_drop > 0, instead
 * a coarsening: the mesh equidistributed for 0.1 rtol by pred
 * (mrt_mesh_equi), made only when it has at least min_drop fewer nodes.
 * Returns 1 when sol's mesh changed, 0 when not, -1 on no memory. */
int mrt_solver_premesh(mrt_solver *S, const double *par, mrt_solution *sol,
                       const double *pred, int min_drop);
/* A continuation's point coarsened for its next step: sol and its
 * tangent tan (on sol's mesh, or NULL) lose the nodes that the mesh
 * pass's merges remove, judged on the interval defects of the solver's
 * last mesh pass, which must be of sol's mesh (else nothing happens);
 * only when at least min_drop (and 1) nodes go.  The kept nodes' values
 * stay exactly.  Returns 1 when the mesh changed, 0 when not. */
int mrt_solver_coarsen(mrt_solver *S, mrt_solution *sol, mrt_solution *tan,
                       int min_drop);
/* A continuation's point refined for its next step: every interval of
 * sol whose defect (the solver's last pass, of sol's mesh; else nothing
 * happens) exceeds thr rtol gets its midpoint, sol carried there by the
 * interpolant at parameters par, its tangent tan by the cubic through
 * the four nearest nodes.  Returns 1 when the mesh changed, 0 when not,
 * -1 on no memory. */
int mrt_solver_refine(mrt_solver *S, const double *par, mrt_solution *sol,
                      mrt_solution *tan, double thr);
/* The nodes a coarsening must remove from N to be made (sweep.c and
 * cont.c): an eighth, and two.  A mesh change costs the next point a
 * fresh Jacobian (and a sweep's point its own tangent), so a branch's
 * mesh is coarsened in a few large moves, not pair by pair. */
#define MRT_COARSEN_DROP(N) ((N) / 8 > 2 ? (N) / 8 : 2)
/* ---- cont.c ----
 * Is an output's extremum candidate the event just located in the step?
 * Its slope there (d out/ds) meets locate's test, |slope| <= 1e-9, or is
 * as small against its slopes fa, fb at the step's ends as the located
 * output's own slope was against its (rel_loc, within a factor 10 for
 * the central differences' roundoff): a multiple c out of the located
 * output has c times its slopes.  (Exported for its test.) */
int mrt_cont_same_event(double slope, double fa, double fb, double rel_loc);
/* ---- plan.c -> sweep.c, cont.c: where a run starts ----
 * The plan (plan.c: mrt_run_sweep, mrt_run_continue, the stages) runs a
 * problem's preparation stages and hands the path-following layer its
 * start; the path-following layer (sweep.c, cont.c) knows nothing of
 * stages, so the layers form no loop. */
typedef struct mrt_start {
  /* the free-parameter map of the run (NULL: none): its vectors (par,
   * the guess, every step) are in the view's numbering, and the run's P
   * is the view's problem */
  const mrt_view *view;
  double *par;        /* [n_param] the parameters the run starts at (carried) */
  mrt_solution guess; /* the first guess; the run takes it over */
  int status;         /* MRT_OK, or why there is no guess */
  mrt_report rep;     /* ... and the report of that */
} mrt_start;
int mrt_sweep_from(const mrt_problem *P, const mrt_options *opt,
                   mrt_start *start, const mrt_sweep *sw, mrt_run *run,
                   mrt_progress_fn progress, void *progress_data);
int mrt_cont_from(const mrt_problem *P, const mrt_options *opt,
                  mrt_start *start, const mrt_continuation *c,
                  int switch_branch, mrt_run *run, mrt_progress_fn progress,
                  void *progress_data);

/* The sweep's predictor (sweep.c; runtime.predict tests them): the
 * weights of the polynomial through values at vv[nv] and slopes at
 * vs[ns] (nv >= 1, nv + ns <= 6) evaluated at v, 1 when singular; and the
 * slope dx/dp of tangent b (parameter part bp) carried onto a's mesh
 * given a's own tangent va (vp), `shared` [a->n_total] work. */
int mrt_predict_weights(int nv, const double *vv, int ns, const double *vs,
                        double v, double *wv, double *ws);
void mrt_slope_on_mesh(const mrt_solution *a, const mrt_solution *b,
                       double bp, const mrt_solution *va, double vp,
                       double *out, unsigned char *shared);
/* rep->status = status, rep->message = msg (truncated) (sweep.c). */
void mrt_report_set(mrt_report *rep, int status, const char *msg);
/* Append a copy of (value, par, sol) to run->steps (sweep.c). */
int mrt_run_push(mrt_run *run, double value, const double *par, int n_param,
                 const mrt_solution *sol, int halvings);
/* Does the problem carry parameter Jacobians? */
int mrt_has_pjac(const mrt_problem *P);
/* Solve with a free-parameter map (solve.c; before the first solve). */
int mrt_solver_set_view(mrt_solver *S, const mrt_view *W, mrt_report *rep);

/* ---- linsol_abd.c: the structured direct solver ----
 * A SUNLinearSolver for square CSR matrices that are banded after a row
 * reordering, bordered by up to 64 dense trailing columns and as many
 * dense rows (the collocation Jacobian).  Band LU with partial pivoting
 * inside the band, the border by its Schur complement (see the file's
 * design comment).  `fallback` (not owned, may be NULL) takes over setup
 * and solves when the pattern does not fit or a band pivot is tiny;
 * mode MRT_ABD_AUTO does that, MRT_ABD_ONLY fails instead, MRT_ABD_OFF
 * always uses the fallback. */
#include <sundials/sundials_linearsolver.h>
#define MRT_ABD_AUTO 0
#define MRT_ABD_ONLY 1
#define MRT_ABD_OFF 2
SUNLinearSolver mrt_abd_new(SUNContext ctx, SUNLinearSolver fallback,
                            int mode);
/* Which factors the last setup made: 1 the band solver's, 2 the
 * fallback's, 0 none (failed, or forgotten). */
int mrt_abd_active(SUNLinearSolver LS);
/* Drop the factors (a new pattern: the next solve fails until a setup). */
void mrt_abd_forget(SUNLinearSolver LS);
/* sign(det M) of the last band factorization (natural row order); 0 when
 * the band factors are not active. */
int mrt_abd_det_sign(SUNLinearSolver LS);
/* Does the last analysed pattern fit?  Its band size, border size and
 * band widths (any pointer may be NULL). */
int mrt_abd_fits(SUNLinearSolver LS, int *nb, int *k, int *kl, int *ku);
/* Allocations made so far (reuse at the same size makes none). */
long mrt_abd_allocs(SUNLinearSolver LS);
/* max |S| / max |M| of the last band factorization (S: the Schur
 * complement on the border). */
double mrt_abd_growth(SUNLinearSolver LS);
/* Sign of the permutation p of 0..n-1 (0 if p is not one); seen [n] is
 * work.  KLU's and the band solver's determinant signs both use it. */
int mrt_perm_sign(const sunindextype *p, sunindextype n, unsigned char *seen);

#endif /* MRT_INTERNAL_H */
