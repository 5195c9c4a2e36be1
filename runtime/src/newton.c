/*
 * newton.c -- Newton on one mesh for the solver (solver.h): KINSOL with
 * the CSR Jacobian and the linear solver (linsol_abd.c's band solver,
 * KLU as its fallback and the choice of linear_solver = klu), the sign of
 * det J from the factors, and the bordered linear solve of the
 * continuation.
 *
 * Design: KINSOL, the matrix, KLU and the vectors are created once at a
 * capacity and kept across mesh changes (mrt_newton_setup); a new pattern
 * within the capacity only sets lengths and asks KLU for a new analysis,
 * and nothing is allocated while Newton runs.  Full Newton steps first,
 * by our own iteration (chord_newton): the factored Jacobian is kept while
 * it contracts (a Jacobian costs about ten residuals, a chord step one
 * residual and a solve), and a sweep hands the factors of one step to the
 * next (solver.h: lfact, keep_fact); if that fails, exact Newton with
 * KINSOL's line search.  A non-finite residual at a line-search trial
 * point is returned as a huge finite residual so the line search backtracks
 * instead of failing; a non-finite value at an accepted point or in a
 * Jacobian ends the solve with MRT_ENAN naming the spec line.
 *
 * SUNDIALS internals, behind version guards (everything else is the
 * public API):
 *   KIN_RESIZE       KINSOL's private work vectors are all cloned from
 *                    our template in KINInit, so recording the clones
 *                    lets a new size be set in place.  Checked against
 *                    SUNDIALS 6 (6.4: KINSol itself clones nothing); with
 *                    another major version the objects are rebuilt for
 *                    every new size instead.
 *   MRT_KLU_CONTENT  the KLU solver's content struct (its symbolic and
 *                    numeric factors and first_factorize flag), to keep
 *                    the analysis across KINSol calls and refactor with
 *                    the kept pivots.  Checked against SUNDIALS 5 and 6;
 *                    otherwise the stock KLU operations run (a fresh
 *                    analysis per KINSol: slower, same results).
 */
#include "solver.h"

#include <kinsol/kinsol.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <sundials/sundials_config.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#if defined(SUNDIALS_VERSION_MAJOR) && SUNDIALS_VERSION_MAJOR == 6
#define KIN_RESIZE 1
#else
#define KIN_RESIZE 0
#endif
#if defined(SUNDIALS_VERSION_MAJOR) && SUNDIALS_VERSION_MAJOR >= 5 &&     \
    SUNDIALS_VERSION_MAJOR <= 6
#define MRT_KLU_CONTENT 1
#else
#define MRT_KLU_CONTENT 0
#endif

#define BIG_RESIDUAL 1e50

static void kin_err(int code, const char *module, const char *function,
                    char *msg, void *data) {
  mrt_solver *S = data;
  (void)code;
  (void)module;
  (void)function;
  snprintf(S->kin_msg, sizeof S->kin_msg, "%s", msg);
}

void mrt_newton_free(mrt_solver *S) {
  if (S->kmem)
    KINFree(&S->kmem);
  if (S->LS)
    SUNLinSolFree(S->LS);
  if (S->klu)
    SUNLinSolFree(S->klu);
  if (S->A)
    SUNMatDestroy(S->A);
  if (S->x)
    N_VDestroy(S->x);
  if (S->us)
    N_VDestroy(S->us);
  if (S->fs)
    N_VDestroy(S->fs);
  if (S->tv)
    N_VDestroy(S->tv);
  if (S->dx)
    N_VDestroy(S->dx);
  free(S->usinv);
  free(S->frow);
  S->usinv = S->frow = NULL;
  S->frow_ok = 0;
  S->kmem = NULL;
  S->LS = NULL;
  S->klu = NULL;
  S->A = NULL;
  S->x = S->us = S->fs = S->tv = S->dx = NULL;
  S->lfact = 0;
  S->kin_NX = 0;
  S->kin_cap = S->kin_capnnz = 0;
  S->nclone = 0;
}

/* ------------------------------------------------------------------ */
/* KINSOL glue                                                          */
/* ------------------------------------------------------------------ */

/* The residual at ud into fd: 0, or -1 for a non-finite iterate.  A
 * residual that is not finite becomes BIG_RESIDUAL everywhere (and
 * S->xlast_ok = 0), so a line search backs off. */
/* Are x[0..nx) all finite?  v - v is 0 for a finite v and NaN for an
 * infinite or NaN one: two sums of those (no branch per entry, the adds
 * of the two independent) tell the same as isfinite on each. */
static int all_finite(const double *x, int nx) {
  double z0 = 0.0, z1 = 0.0;
  int i;
  for (i = 0; i + 2 <= nx; i += 2) {
    z0 += x[i] - x[i];
    z1 += x[i + 1] - x[i + 1];
  }
  if (i < nx)
    z0 += x[i] - x[i];
  return z0 + z1 == 0.0;
}

static int res_at(mrt_solver *S, const double *ud, double *fd) {
  mrt_colloc *C = &S->C;
  mrt_badval save = C->bad;
  int i;
  if (!all_finite(ud, C->NX)) {
    S->nonfinite_iterate = 1;
    return -1;
  }
  S->cnt_res++;
  if (mrt_colloc_residual(C, ud, fd)) {
    /* keep the first report; let the line search back off */
    if (save.kind)
      C->bad = save;
    for (i = 0; i < C->NX; i++)
      fd[i] = BIG_RESIDUAL;
    S->xlast_ok = 0;
  } else {
    memcpy(S->xlast, ud, sizeof(double) * (size_t)C->NX);
    S->xlast_ok = 1;
  }
  return 0;
}

static int kin_func(N_Vector u, N_Vector f, void *data) {
  mrt_solver *S = data;
  /* KINSOL's line search can loop forever once the Newton direction has
   * overflowed (its minimum step length becomes 0); stop it here. */
  if (++S->nfunc > S->max_func)
    return -1;
  return res_at(S, NV_DATA_S(u), NV_DATA_S(f));
}

static int kin_jac(N_Vector u, N_Vector fu, SUNMatrix J, void *data,
                   N_Vector t1, N_Vector t2) {
  mrt_solver *S = data;
  mrt_colloc *C = &S->C;
  (void)fu;
  (void)t1;
  (void)t2;
  /* the pattern was stored once per mesh in ensure_kin (KINSOL's zeroing,
   * which would clear it, is disabled) */
  C->bad.kind = 0;
  S->xlast_ok = 0;
  S->cnt_jac++;
  S->cnt_fact++; /* KINSOL's setup factors after every Jacobian */
  if (mrt_colloc_jacobian(C, NV_DATA_S(u), SM_DATA_S(J))) {
    S->jac_failed = 1;
    return -1;
  }
  return 0;
}

/* SUNLinSolInitialize_KLU (called by every KINSol) forces a fresh
 * symbolic analysis and full factorization; on an unchanged pattern the
 * previous analysis and pivot order are still valid, so keep them and let
 * SUNLinSolSetup refactor (it falls back to a full factorization itself
 * when the refactored pivots look ill-conditioned). */
#if MRT_KLU_CONTENT
static int klu_keep_initialize(SUNLinearSolver LS) {
  SUNLinearSolverContent_KLU c = (SUNLinearSolverContent_KLU)LS->content;
  c->first_factorize = (c->symbolic && c->numeric) ? 0 : 1;
  c->last_flag = 0;
  return 0;
}

/* SUNLinSolSetup_KLU follows every refactorization with KLU's cheap
 * rcond (min/max |U_ii|) and, below eps^(2/3), a condition estimate and a
 * full refactorization.  Collocation matrices of problems with a
 * near-singular end (1/x^3 terms at a membrane pole) always look that
 * bad, so that path ran on every Newton step.  Refactor with the kept
 * pivots instead; a zero pivot still triggers a full factorization, and a
 * failed Newton run discards the pivots (see newton()). */
static int klu_fast_setup(SUNLinearSolver LS, SUNMatrix A) {
  SUNLinearSolverContent_KLU c = (SUNLinearSolverContent_KLU)LS->content;
  if (c->first_factorize || !c->symbolic || !c->numeric)
    return SUNLinSolSetup_KLU(LS, A);
  if (klu_l_refactor(SM_INDEXPTRS_S(A), SM_INDEXVALS_S(A), SM_DATA_S(A),
                     c->symbolic, c->numeric, &c->common))
    return c->last_flag = 0;
  klu_l_free_numeric(&c->numeric, &c->common);
  c->numeric = klu_l_factor(SM_INDEXPTRS_S(A), SM_INDEXVALS_S(A),
                            SM_DATA_S(A), c->symbolic, &c->common);
  return c->last_flag = c->numeric ? 0 : SUNLS_PACKAGE_FAIL_UNREC;
}

#endif /* MRT_KLU_CONTENT */

/* kin_jac rewrites the whole CSR matrix, so KINSOL's zeroing before every
 * Jacobian evaluation is wasted work. */
static int sparse_zero_noop(SUNMatrix A) {
  (void)A;
  return 0;
}

/* KINSOL has no resize call, and its work vectors are private.  They are
 * all cloned from S->x in KINInit (and KINSetLinearSolver), so while
 * those run the clone operation of S->x records every clone in the solver
 * (a thread-local pointer names the solver being set up); afterwards the
 * plain clone operation is put back. */
static _Thread_local mrt_solver *kin_registering;


static N_Vector clone_recorded(N_Vector w) {
  N_Vector v = N_VClone_Serial(w);
  mrt_solver *S = kin_registering;
  if (v && S) {
    if (S->nclone < MRT_KIN_CLONES)
      S->clone[S->nclone++] = v;
    else
      S->clone_overflow = 1;
  }
  return v;
}

/* The lengths of every vector KINSOL works with: ours and its clones
 * (all allocated at the capacity kin_cap).  Every KINSOL vector operation
 * takes its length from its operands. */
static void kin_set_length(mrt_solver *S, sunindextype len) {
  N_Vector v[] = {S->x, S->us, S->fs, S->tv, S->dx};
  int i;
  for (i = 0; i < 5; i++)
    NV_LENGTH_S(v[i]) = len;
  for (i = 0; i < S->nclone; i++)
    NV_LENGTH_S(S->clone[i]) = len;
}

/* KINSOL, the CSR matrix, the KLU solver and the vectors are created once
 * at a capacity (kin_cap unknowns, kin_capnnz nonzeros) and grown
 * geometrically; a new mesh pattern within the capacity (a refined mesh,
 * or the continuation border's extra row and column) only sets the
 * lengths, copies the pattern and asks KLU for a new analysis.  KINSOL has
 * no resize call, so the lengths of the vectors it cloned in KINInit are
 * set through its private header (kinsol_impl.h, installed by SUNDIALS);
 * every KINSOL vector operation takes its length from its operands. */
int mrt_newton_setup(mrt_solver *S) {
  mrt_colloc *C = &S->C;
  const int m = C->m;
  sunindextype cap, capnnz;
  int ok, i;
  /* Newton's error stays three orders below the discretisation target;
   * quadratic convergence makes the last digits nearly free anyway. */
  double ftol = 1e-3 * S->opt.rtol;
  if (ftol > 1e-6)
    ftol = 1e-6;
  /* roundoff of a collocation row, in state scales: 16 ulps map to ftol */
  S->rfloor = 16.0 * DBL_EPSILON / ftol;
  if (S->kin_NX == C->NX && S->kin_nnz == C->nnz &&
      S->kin_next == C->pattern_next &&
      memcmp(S->kin_off, C->off, sizeof(int) * (size_t)(m + 1)) == 0)
    return MRT_OK;
  S->fact_ok = 0;
  S->lfact = 0;
  S->frow_ok = 0;
  if (S->LS) /* no factors of the old pattern survive it */
    mrt_abd_forget(S->LS);
  if (!S->kmem || C->NX > S->kin_cap || C->nnz > S->kin_capnnz ||
      (!KIN_RESIZE && C->NX != S->kin_cap)) {
    /* headroom: a quarter more nodes, the border row and column */
    cap = S->kin_cap + S->kin_cap / 2;
    if (cap < C->NX + C->NX / 4 + 2)
      cap = C->NX + C->NX / 4 + 2;
    if (!KIN_RESIZE)
      cap = C->NX;
    capnnz = S->kin_capnnz + S->kin_capnnz / 2;
    if (capnnz < C->nnz + C->nnz / 4 + 2 * cap)
      capnnz = C->nnz + C->nnz / 4 + 2 * cap;
    mrt_newton_free(S);
    S->x = N_VNew_Serial(cap, S->ctx);
    S->us = N_VNew_Serial(cap, S->ctx);
    S->fs = N_VNew_Serial(cap, S->ctx);
    S->tv = N_VNew_Serial(cap, S->ctx);
    S->dx = N_VNew_Serial(cap, S->ctx);
    S->usinv = malloc(sizeof(double) * (size_t)cap);
    S->frow = malloc(sizeof(double) * (size_t)cap);
    if (!S->x || !S->us || !S->fs || !S->tv || !S->dx || !S->usinv ||
        !S->frow)
      goto nomem;
    S->A = SUNSparseMatrix(cap, cap, capnnz, CSR_MAT, S->ctx);
    if (!S->A)
      goto nomem;
    S->klu = SUNLinSol_KLU(S->x, S->A, S->ctx);
    if (!S->klu)
      goto nomem;
    /* Natural order: rows are already arranged as a block bidiagonal
     * matrix (conditions first, the unknown columns last), which factors
     * with O(N) fill; COLAMD/AMD produce a nearly dense U on it. */
    if (SUNLinSol_KLUSetOrdering(S->klu, 2) != 0)
      goto nomem;
#if MRT_KLU_CONTENT
    S->klu->ops->initialize = klu_keep_initialize;
    S->klu->ops->setup = klu_fast_setup;
#endif
    S->A->ops->zero = sparse_zero_noop;
    {
      sun_klu_common *cm = SUNLinSol_KLUGetCommon(S->klu);
      /* the natural order fills about 2x nnz; KLU's default reserve of
       * 10x nnz (it grows on demand) mostly buys page faults */
      cm->initmem = 4.0;
      /* no block triangular form: the unknown columns couple every
       * block, so BTF finds one block and only costs its search */
      cm->btf = 0;
      /* no row scaling: it cost 7% of a sweep (it runs in every
       * refactorization), and the rows are already of one size (the
       * collocation rows are I + O(h J), the conditions O(1)); the
       * pattern is built here, so KLU's input check is not needed */
      cm->scale = -1;
    }
    /* Newton's solver: the structured band solver (linsol_abd.c) with
     * KLU as its fallback for patterns and numbers it cannot take; with
     * linear_solver = klu it hands every matrix to KLU */
    S->LS = mrt_abd_new(S->ctx, S->klu,
                        S->opt.linear_solver == MRT_LINSOL_KLU ? MRT_ABD_OFF
                        : S->opt.linear_solver == MRT_LINSOL_BANDED
                            ? MRT_ABD_ONLY
                            : MRT_ABD_AUTO);
    if (!S->LS)
      goto nomem;
    S->kmem = KINCreate(S->ctx);
    if (!S->kmem)
      goto nomem;
    S->nclone = 0;
    S->clone_overflow = 0;
    S->x->ops->nvclone = clone_recorded;
    kin_registering = S;
    ok = KINInit(S->kmem, kin_func, S->x) == KIN_SUCCESS &&
         KINSetLinearSolver(S->kmem, S->LS, S->A) == KIN_SUCCESS;
    kin_registering = NULL;
    S->x->ops->nvclone = N_VClone_Serial;
    for (i = 0; i < S->nclone; i++)
      S->clone[i]->ops->nvclone = N_VClone_Serial;
    if (!ok || S->clone_overflow)
      goto nomem;
    if (KINSetUserData(S->kmem, S) != KIN_SUCCESS ||
        KINSetErrHandlerFn(S->kmem, kin_err, S) != KIN_SUCCESS ||
        KINSetJacFn(S->kmem, kin_jac) != KIN_SUCCESS ||
        KINSetNumMaxIters(S->kmem, S->opt.max_newton) != KIN_SUCCESS ||
        KINSetScaledStepTol(S->kmem, 1e-13) != KIN_SUCCESS ||
        KINSetPrintLevel(S->kmem, 0) != KIN_SUCCESS)
      goto nomem;
    S->kin_cap = cap;
    S->kin_capnnz = capnnz;
  } else {
#if MRT_KLU_CONTENT
    /* a new pattern within the capacity: KLU needs a new analysis (the
     * stock initialize, kept otherwise, does one in every KINSol) */
    SUNLinearSolverContent_KLU c = (SUNLinearSolverContent_KLU)S->klu->content;
    if (c->numeric)
      klu_l_free_numeric(&c->numeric, &c->common);
    if (c->symbolic)
      klu_l_free_symbolic(&c->symbolic, &c->common);
    c->first_factorize = 1;
#endif
  }
  if (KINSetFuncNormTol(S->kmem, ftol) != KIN_SUCCESS)
    goto nomem;
  kin_set_length(S, C->NX);
  SM_ROWS_S(S->A) = SM_COLUMNS_S(S->A) = SM_NP_S(S->A) = C->NX;
  memcpy(SM_INDEXPTRS_S(S->A), C->rowptr,
         sizeof(int64_t) * ((size_t)C->NX + 1));
  memcpy(SM_INDEXVALS_S(S->A), C->colind, sizeof(int64_t) * (size_t)C->nnz);
  memcpy(S->kin_off, C->off, sizeof(int) * (size_t)(m + 1));
  S->kin_NX = C->NX;
  S->kin_nnz = C->nnz;
  S->kin_next = C->pattern_next;
  return MRT_OK;
nomem:
  mrt_newton_free(S);
  return MRT_ENOMEM;
}

/* Scales: states by their size, collocation rows by h times the size of
 * dy/dtau (so a scaled row is a relative defect of the derivative),
 * conditions unscaled. */
static void set_scales(mrt_solver *S, const double *x) {
  mrt_colloc *C = &S->C;
  const int n = C->n, nu = C->nu, m = C->m, N = C->N;
  double *us = NV_DATA_S(S->us), *fs = NV_DATA_S(S->fs), *ui = S->usinv;
  const double thr = S->opt.atol / S->opt.rtol;
  int k, p, j, u;
  /* ui = 1 / us, the very double chord_newton's step test divides by
   * (once per state component here, not once per entry and iteration) */
  for (j = 0; j < n; j++) {
    double a = 1.0, s, si;
    for (p = 0; p < N; p++)
      if (fabs(x[p * n + j]) > a)
        a = fabs(x[p * n + j]);
    s = 1.0 / a;
    si = 1.0 / s;
    for (p = 0; p < N; p++) {
      us[p * n + j] = s;
      ui[p * n + j] = si;
    }
  }
  for (u = 0; u < nu; u++) {
    us[N * n + u] = 1.0 / (fabs(x[N * n + u]) > 1.0 ? fabs(x[N * n + u]) : 1.0);
    ui[N * n + u] = 1.0 / us[N * n + u];
  }
  if (C->next) { /* the continuation parameter */
    us[N * n + nu] = 1.0 / C->arc_pscale;
    ui[N * n + nu] = 1.0 / us[N * n + nu];
  }
  for (k = 0; k < m; k++)
    for (j = 0; j < n; j++) {
      double a = fabs(C->len[k]) * thr;
      for (p = C->off[k]; p < C->off[k + 1]; p++)
        if (fabs(C->F[p * n + j]) > a)
          a = fabs(C->F[p * n + j]);
      if (!(a > 0.0))
        a = 1.0;
      C->fscl[k * n + j] = a;
    }
  for (k = 0; k < m; k++) {
    for (j = 0; j < n; j++)
      fs[C->off[k] * n + j] = 1.0;
    for (p = C->off[k] + 1; p < C->off[k + 1]; p++) {
      double h = C->tau[p] - C->tau[p - 1];
      for (j = 0; j < n; j++) {
        /* y_{i+1} - y_i cannot be computed closer than a few ulps of the
         * state; on the tiny intervals at a singular end (a pole at
         * x ~ 1e-4) h |F| falls below that, and the scale must not ask
         * Newton for a residual under roundoff (it stalls there). */
        double d = h * C->fscl[k * n + j], fl = S->rfloor / us[j];
        fs[p * n + j] = 1.0 / (d > fl ? d : fl);
      }
    }
  }
  for (u = 0; u < nu + C->next; u++)
    fs[N * n + u] = 1.0; /* conditions (and the arclength row) */
}

void mrt_newton_report_bad(mrt_solver *S, mrt_report *rep, const char *when) {
  const mrt_colloc *C = &S->C;
  const mrt_badval *b = &C->bad;
  char where[600];
  memset(rep, 0, sizeof *rep);
  rep->status = MRT_ENAN;
  rep->row_kind = b->kind;
  rep->phase = b->phase;
  rep->index = b->index;
  rep->t = b->t;
  rep->value = b->value;
  if (b->kind == 1)
    rep->line = (b->index >= 0 && S->P->rhs_line)
                    ? S->P->rhs_line[b->phase * C->n + b->index]
                    : (S->P->phases ? S->P->phases[b->phase].line : 0);
  else if (b->kind == 2)
    rep->line = S->P->bc_line ? S->P->bc_line[b->index] : 0;
  mrt_describe_row(S->P, rep, where, sizeof where);
  snprintf(rep->message, sizeof rep->message, "%s in %s%s%s",
           isnan(b->value) ? "NaN" : "Inf",
           b->in_jac ? "the Jacobian of the " : "", where, when);
}

static double scaled_max_row(mrt_solver *S, const double *x, int *row) {
  mrt_colloc *C = &S->C;
  const double *fs = NV_DATA_S(S->fs);
  double best = -1.0;
  int i;
  *row = 0;
  C->bad.kind = 0;
  if (mrt_colloc_residual(C, x, S->res))
    return NAN;
  for (i = 0; i < C->NX; i++) {
    double v = fabs(S->res[i] * fs[i]);
    if (v > best) {
      best = v;
      *row = i;
    }
  }
  return best;
}

static const char *kin_reason(int flag) {
  switch (flag) {
  case KIN_MAXITER_REACHED: return "iteration limit reached";
  case KIN_LINESEARCH_NONCONV: return "line search failed";
  case KIN_LINESEARCH_BCFAIL: return "line search could not make progress";
  case KIN_MXNEWT_5X_EXCEEDED: return "Newton steps kept growing";
  case KIN_STEP_LT_STPTOL: return "Newton stalled";
  case KIN_LINSOLV_NO_RECOVERY: return "linear solve failed";
  default: return "KINSOL failure";
  }
}

/* ------------------------------------------------------------------ */
/* Held factors and the border row                                      */
/* ------------------------------------------------------------------ */

/* The factors in S->LS were just made from S->A: remember its border
 * row (the arclength condition, C->next), or that there is none. */
static void factors_made(mrt_solver *S) {
  const mrt_colloc *C = &S->C;
  S->frow_ok = C->next != 0;
  if (S->frow_ok)
    memcpy(S->frow, SM_DATA_S(S->A) + C->rowptr[C->NX - 1],
           sizeof(double) * (size_t)C->NX);
}

/* Are the held factors of the present border row (none: C->next = 0)?
 * A continuation's corrector sets a new arclength row <t, x - x0> = ds
 * at every step; the factors of the last point's matrix hold the
 * previous one.  Measured (2026-12-20, docs/performance.md "Factors for
 * the tangent"): chord steps on them with the new row put in by
 * Sherman-Morrison converge too slowly on the tube (its steps turn
 * the tangents), so such factors are not used for a new row; they serve
 * the solves along one row (the trial points locating an event). */
static int held_row_same(const mrt_solver *S) {
  const mrt_colloc *C = &S->C;
  if (!C->next)
    return 1;
  return S->frow_ok && memcmp(S->frow, C->arc_w,
                              sizeof(double) * (size_t)C->NX) == 0;
}

/* ------------------------------------------------------------------ */
/* Full steps with a kept Jacobian                                      */
/* ------------------------------------------------------------------ */

/* A fresh Jacobian at u, factored; S->lfact says whether it worked. */
static int jac_setup(mrt_solver *S, const double *u) {
  mrt_colloc *C = &S->C;
  S->lfact = 0;
  S->cnt_jac++;
  S->cnt_fact++;
  C->bad.kind = 0;
  S->xlast_ok = 0; /* the Jacobian overwrites the node data */
  if (mrt_colloc_jacobian(C, u, SM_DATA_S(S->A))) {
    S->jac_failed = 1;
    return -1;
  }
  if (SUNLinSolSetup(S->LS, S->A) != 0)
    return -1;
  factors_made(S);
  S->lfact = 1;
  S->factored = 1;
  S->fact_age = 0;
  S->fact_dist = 0.0;
  return 0;
}

/* y = -x (the sign bit flipped, unary minus's bits); in SSE2 pairs where
 * available (gcc's -O2 left these loops scalar) */
static void vneg(double *restrict y, const double *restrict x, int nx) {
  int i = 0;
#if defined(__SSE2__)
  const __m128d sg = _mm_set1_pd(-0.0); /* the sign bit alone */
  for (; i + 2 <= nx; i += 2)
    _mm_storeu_pd(y + i, _mm_xor_pd(_mm_loadu_pd(x + i), sg));
#endif
  for (; i < nx; i++)
    y[i] = -x[i];
}

/* y += x */
static void vadd(double *restrict y, const double *restrict x, int nx) {
  int i = 0;
#if defined(__SSE2__)
  for (; i + 2 <= nx; i += 2)
    _mm_storeu_pd(y + i, _mm_add_pd(_mm_loadu_pd(y + i), _mm_loadu_pd(x + i)));
#endif
  for (; i < nx; i++)
    y[i] += x[i];
}

static double scaled_max(const double *f, const double *fs, int nx) {
  double m = 0.0;
  int i = 0;
#if defined(__SSE2__)
  /* in pairs: |x| by the sign bit cleared (fabs's bits), the max of
   * numbers does not depend on the order, a NaN is looked for apart */
  const __m128d ab = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
  __m128d m2 = _mm_setzero_pd(), bad = _mm_setzero_pd();
  double t[2];
  for (; i + 2 <= nx; i += 2) {
    const __m128d v =
        _mm_and_pd(_mm_mul_pd(_mm_loadu_pd(f + i), _mm_loadu_pd(fs + i)), ab);
    bad = _mm_or_pd(bad, _mm_cmpunord_pd(v, v));
    m2 = _mm_max_pd(m2, v);
  }
  if (_mm_movemask_pd(bad))
    return NAN;
  _mm_storeu_pd(t, m2);
  m = t[0] > t[1] ? t[0] : t[1];
#endif
  for (; i < nx; i++) {
    double v = fabs(f[i] * fs[i]);
    if (v != v)
      return v; /* NaN propagates */
    if (v > m)
      m = v;
  }
  return m;
}

/* Full Newton steps (no line search) from S->x, keeping the factored
 * Jacobian while it contracts: a step taken with factors of an earlier
 * iterate (a chord step) must cut the scaled max residual at least by
 * the factor rate (CHORD_RATE; 0: exact Newton) or, at the rate it did
 * achieve, promise ftol within CHORD_AHEAD more steps, else the next
 * iterate gets a fresh Jacobian, and a chord
 * step that does not lower the residual at all is undone.  A step with
 * a fresh Jacobian is taken as it is (full Newton).  With S->lfact set on
 * entry the first steps use the factors already held (the previous
 * sweep step's, at a nearby solution).  The tests are KINSOL's: scaled
 * max residual <= ftol (the guess itself: <= ftol/100), or a scaled step
 * below 1e-13 (KIN_STEP_LT_STPTOL, convergence to roundoff for full
 * steps); steps are capped at mxstep (scaled L2) and five capped steps in
 * a row fail.  Returns a KINSOL flag; *nni counts the steps. */
#define CHORD_RATE 0.2
#define CHORD_AHEAD 3.0

/* May the factors stay after a chord step from fn to fnew (> ftol)?  Yes
 * when it cut the residual by the factor rate, or when the contraction it
 * achieved, q = fnew/fn < 1, reaches ftol within CHORD_AHEAD more chord
 * steps (each about a residual and a solve, where a Jacobian and its
 * factorization cost about five residuals): q^k <= ftol/fnew for k =
 * CHORD_AHEAD (both logarithms are negative).  rate = 0 (exact Newton):
 * never. */
int mrt_newton_chord_keep(double fn, double fnew, double ftol, double rate) {
  if (!(rate > 0.0))
    return 0;
  if (fnew <= rate * fn)
    return 1;
  return fnew < fn && fnew > ftol &&
         log(ftol / fnew) >= CHORD_AHEAD * log(fnew / fn);
}
static int chord_newton(mrt_solver *S, int maxit, double ftol, double mxstep,
                        double rate, int have_f0, long *nni) {
  mrt_colloc *C = &S->C;
  const int nx = C->NX;
  double *u = NV_DATA_S(S->x), *f = S->res, *b = NV_DATA_S(S->tv);
  double *p = NV_DATA_S(S->dx);
  const double *us = NV_DATA_S(S->us), *fs = NV_DATA_S(S->fs);
  const double *ui = S->usinv;
  double fn, fnew;
  int it, i, fresh = 0, ncap = 0;
  *nni = 0;
  /* have_f0: f already holds the residual at u (mrt_newton_run's) */
  if (!have_f0 && (res_at(S, u, f) || !S->xlast_ok))
    return KIN_SYSFUNC_FAIL;
  fn = scaled_max(f, fs, nx);
  if (fn <= 0.01 * ftol)
    return KIN_INITIAL_GUESS_OK;
  for (it = 0; it < maxit; it++) {
    double pn = 0.0, rl = 0.0;
    if (!S->lfact) {
      if (jac_setup(S, u))
        return KIN_LSETUP_FAIL;
      fresh = 1;
    }
    vneg(b, f, nx);
    if (SUNLinSolSolve(S->LS, S->A, S->dx, S->tv, 0.0) != 0) {
      if (fresh)
        return KIN_LSOLVE_FAIL;
      S->lfact = 0; /* the old factors failed: factor afresh */
      continue;
    }
    i = 0;
#if defined(__SSE2__)
    {
      /* the entries' products and quotients in pairs, pn's sum in the
       * entries' order (the same double); rl is only used when pn is
       * finite, and then every r is, so their max in pairs is rl */
      const __m128d ab =
          _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
      __m128d r2 = _mm_setzero_pd();
      double t[2];
      for (; i + 2 <= nx; i += 2) {
        const __m128d pv = _mm_loadu_pd(p + i);
        const __m128d w = _mm_mul_pd(pv, _mm_loadu_pd(us + i));
        const __m128d w2 = _mm_mul_pd(w, w);
        const __m128d r = _mm_div_pd(
            _mm_and_pd(pv, ab),
            _mm_add_pd(_mm_and_pd(_mm_loadu_pd(u + i), ab),
                       _mm_loadu_pd(ui + i)));
        pn += _mm_cvtsd_f64(w2);
        pn += _mm_cvtsd_f64(_mm_unpackhi_pd(w2, w2));
        r2 = _mm_max_pd(r2, r);
      }
      _mm_storeu_pd(t, r2);
      rl = t[0] > t[1] ? t[0] : t[1];
    }
#endif
    for (; i < nx; i++) {
      double w = p[i] * us[i], r = fabs(p[i]) / (fabs(u[i]) + ui[i]);
      pn += w * w;
      if (!(r <= rl))
        rl = r;
    }
    pn = sqrt(pn);
    if (!isfinite(pn)) {
      if (fresh)
        return KIN_LSOLVE_FAIL;
      S->lfact = 0;
      continue;
    }
    if (pn > mxstep) {
      const double r = mxstep / pn;
      for (i = 0; i < nx; i++)
        p[i] *= r;
      rl *= r;
      if (++ncap >= 5)
        return KIN_MXNEWT_5X_EXCEEDED;
    } else {
      ncap = 0;
    }
    memcpy(S->xold, u, sizeof(double) * (size_t)nx);
    vadd(u, p, nx);
    ++*nni;
    S->fact_age++;
    S->fact_dist += rl;
    if (res_at(S, u, f))
      return KIN_SYSFUNC_FAIL;
    fnew = S->xlast_ok ? scaled_max(f, fs, nx) : HUGE_VAL;
#ifdef MRT_SOLVE_TRACE
    if (S->trace)
      fprintf(stderr, "  chord it %d fresh %d fn %.3g -> %.3g step %.3g\n",
              it, fresh, fn, fnew, rl);
#endif
    if (fnew <= ftol)
      return KIN_SUCCESS;
    if (rl <= 1e-13 && S->xlast_ok)
      return KIN_STEP_LT_STPTOL;
    if (!fresh && !(fnew < fn)) {
      /* the kept factors are too far off: undo the step, factor afresh */
      memcpy(u, S->xold, sizeof(double) * (size_t)nx);
      if (res_at(S, u, f) || !S->xlast_ok)
        return KIN_SYSFUNC_FAIL;
      S->lfact = 0;
      continue;
    }
    if (!S->xlast_ok)
      return KIN_SYSFUNC_FAIL; /* a full Newton step left the domain */
    if (!mrt_newton_chord_keep(fn, fnew, ftol, rate))
      S->lfact = 0; /* slow: a fresh Jacobian at the next iterate */
    fn = fnew;
    fresh = 0;
  }
  return KIN_MAXITER_REACHED;
}

/* One Newton solve on the current mesh; x in/out. */
int mrt_newton_run(mrt_solver *S, double *x, int *iters, mrt_report *rep) {
  mrt_colloc *C = &S->C;
  long nni = 0;
  double fnorm = 0.0, mxstep, chord_rate, ftol = 1e-3 * S->opt.rtol;
  int flag = KIN_SUCCESS, st, row, attempt, have_f0;
  if (ftol > 1e-6)
    ftol = 1e-6;
  st = mrt_newton_setup(S);
  if (st)
    {
    mrt_report_set(rep, st, "out of memory setting up Newton");
    return st;
  }
  /* The residual at the guess: it leaves the node data at x that
   * set_scales reads, and the full steps start from it (have_f0), so the
   * guess's node rhs is evaluated once, not twice (a node pass and then
   * the first residual, ~2% of a sweep).  Only when it fails are the
   * nodes evaluated alone: a non-finite node value is the guess's fault
   * (reported as such); one inside an interval is left to Newton's
   * attempts below, as before. */
  C->bad.kind = 0;
  have_f0 = 0;
  if (all_finite(x, C->NX)) {
    S->cnt_res++;
    if (mrt_colloc_residual(C, x, S->res) == 0) {
      memcpy(S->xlast, x, sizeof(double) * (size_t)C->NX);
      S->xlast_ok = 1;
      have_f0 = 1;
    }
  }
  if (!have_f0) {
    C->bad.kind = 0;
    if (mrt_colloc_nodes(C, x, 0)) {
      mrt_newton_report_bad(S, rep, " (in the initial guess)");
      return MRT_ENAN;
    }
  }
  set_scales(S, x);
  memcpy(NV_DATA_S(S->x), x, sizeof(double) * (size_t)C->NX);
  /* KINSOL caps a step at 1000 |u0|_D (L2 over all NX components; 1 for
   * a zero guess) and gives up after five capped steps, while a linear
   * problem with a layer on a coarse mesh needs one huge step.  The cap
   * also bounds the line search's step *growth* (it doubles lambda up to
   * cap/|p|), so it must not be unlimited either: allow an RMS step of
   * 1e6 times the state scales. */
  /* Full Newton steps first: from a continuation or interpolated guess
   * they converge quadratically, while the residual line search can stall
   * on problems with a near-singular end (a membrane pole at x ~ 1e-4),
   * where quadratic terms of a few rows dwarf the scaled merit function
   * even for tiny step fractions.  When full steps fail, start over from
   * the guess with KINSOL's line search. */
  {
    /* N_VWL2Norm(S->x, S->us), its loop (the same double) without the
     * call's cost (~20 instructions an entry) */
    const double *xv = NV_DATA_S(S->x), *wv = NV_DATA_S(S->us);
    double sum = 0.0, u0;
    int i;
    for (i = 0; i < C->NX; i++) {
      const double pr = xv[i] * wv[i];
      sum += pr * pr;
    }
    u0 = (sum <= 0.0 ? 0.0 : sqrt(sum)) / sqrt((double)C->NX);
    mxstep = 1e6 * sqrt((double)C->NX) * (u0 > 1.0 ? u0 : 1.0);
    KINSetMaxNewtonStep(S->kmem, mxstep);
  }
  if (!S->keep_fact || !held_row_same(S))
    S->lfact = 0; /* a fresh Jacobian at the guess */
  /* on a fixed mesh (no residual control) Newton converges all the way:
   * exact Newton, whose last step lands far below ftol, where chord steps
   * stop just under it */
  chord_rate = S->opt.fixed_mesh ? 0.0 : CHORD_RATE;
  S->factored = 0;
  for (attempt = 0; attempt < 2; attempt++) {
    long it = 0;
    int maxit = S->opt.max_newton;
    memcpy(NV_DATA_S(S->x), x, sizeof(double) * (size_t)C->NX);
    S->jac_failed = 0;
    S->nonfinite_iterate = 0;
    S->xlast_ok = attempt == 0 && have_f0; /* the guess's residual */
    S->kin_msg[0] = 0;
    C->bad.kind = 0;
    if (attempt == 0) {
      /* full steps, the Jacobian kept while it contracts */
      if (maxit > 15)
        maxit = 15;
      flag = chord_newton(S, maxit, ftol, mxstep, chord_rate, have_f0, &it);
      fnorm = 0.0;
    } else {
      /* exact Newton with KINSOL's line search */
      KINSetNumMaxIters(S->kmem, maxit);
      KINSetMaxSetupCalls(S->kmem, 1);
      S->nfunc = 0;
      S->max_func = 100 * (maxit + 1);
      flag = KINSol(S->kmem, S->x, KIN_LINESEARCH, S->us, S->fs);
      KINGetNumNonlinSolvIters(S->kmem, &it);
      KINGetFuncNorm(S->kmem, &fnorm);
    }
    nni += it;
    /* A full Newton step below the step tolerance means converged to
     * roundoff, even where the scaled residual cannot get below its
     * roundoff floor (tiny intervals near a pole).  After a line search a
     * tiny step may just be a stall, so there the residual must be small. */
    if (flag == KIN_STEP_LT_STPTOL &&
        (attempt == 0 || fnorm <= 1e-2 * S->opt.rtol))
      flag = KIN_SUCCESS;
    if (attempt == 1) {
      S->factored = (flag == KIN_SUCCESS && it >= 1 && !S->jac_failed);
      S->lfact = S->factored; /* KINSOL's last factors, if any */
      if (S->factored) /* of S->A, its last Jacobian (one per setup) */
        factors_made(S);
      S->fact_age = 1; /* exact Newton: of the iterate before the last */
      S->fact_dist = 0.0;
    }
    if (flag == KIN_SUCCESS || flag == KIN_INITIAL_GUESS_OK ||
        flag == KIN_MEM_FAIL)
      break;
    S->lfact = 0;
    S->factored = 0;
#if MRT_KLU_CONTENT
    /* the failed iterates' pivot order may not suit the retry */
    {
      SUNLinearSolverContent_KLU c = (SUNLinearSolverContent_KLU)S->klu->content;
      if (c->numeric)
        klu_l_free_numeric(&c->numeric, &c->common);
    }
#endif
  }
  *iters = (int)nni;
  if (flag == KIN_SUCCESS || flag == KIN_INITIAL_GUESS_OK) {
    memcpy(x, NV_DATA_S(S->x), sizeof(double) * (size_t)C->NX);
    C->bad.kind = 0;
    /* the defect estimate needs node data at x: usually KINSOL's last
     * evaluation already was at x */
    if (S->xlast_ok &&
        memcmp(S->xlast, x, sizeof(double) * (size_t)C->NX) == 0)
      return MRT_OK;
    S->cnt_res++;
    if (mrt_colloc_residual(C, x, S->res)) {
      mrt_newton_report_bad(S, rep, "");
      return MRT_ENAN;
    }
    return MRT_OK;
  }
  if (S->jac_failed) {
    mrt_newton_report_bad(S, rep, "");
    return MRT_ENAN;
  }
  if (flag == KIN_LSETUP_FAIL || flag == KIN_LSOLVE_FAIL) {
    /* the band solver alone (linear_solver = banded) or KLU, its
     * fallback, found no pivot */
    sun_klu_common *cm = SUNLinSol_KLUGetCommon(S->klu);
    if (mrt_abd_active(S->LS) != 1 &&
        (S->opt.linear_solver == MRT_LINSOL_BANDED ||
         (cm && cm->status == KLU_SINGULAR))) {
      memset(rep, 0, sizeof *rep);
      rep->status = MRT_ESINGULAR;
      snprintf(rep->message, sizeof rep->message,
               "the collocation Jacobian is singular (Newton iteration %ld): "
               "the conditions may not determine the solution, or the guess "
               "sits at a fold",
               nni + 1);
      return MRT_ESINGULAR;
    }
  }
  if (S->nonfinite_iterate || S->nfunc > S->max_func) {
    memset(rep, 0, sizeof *rep);
    rep->status = MRT_ENOCONV;
    snprintf(rep->message, sizeof rep->message,
             "Newton did not converge (%s after %ld iterations): the "
             "Jacobian is nearly singular there (no nearby solution, e.g. "
             "beyond a fold?)",
             S->nonfinite_iterate ? "the Newton step overflowed"
                                  : "the line search stalled",
             nni);
    return MRT_ENOCONV;
  }
  if (flag == KIN_MEM_FAIL)
    {
    mrt_report_set(rep, MRT_ENOMEM, "out of memory in KINSOL");
    return MRT_ENOMEM;
  }
  {
    double v = scaled_max_row(S, NV_DATA_S(S->x), &row);
    char where[600];
    if (isnan(v)) {
      mrt_newton_report_bad(S, rep, " (at the last Newton iterate)");
      return MRT_ENAN;
    }
    memset(rep, 0, sizeof *rep);
    rep->status = MRT_ENOCONV;
    mrt_colloc_name_row(C, row, rep);
    rep->value = S->res[row];
    mrt_describe_row(S->P, rep, where, sizeof where);
    snprintf(rep->message, sizeof rep->message,
             "Newton did not converge (%s after %ld iterations, scaled "
             "residual %.3g); largest residual in %s",
             kin_reason(flag), nni, v, where);
  }
  return MRT_ENOCONV;
}

/* ------------------------------------------------------------------ */
/* Determinant sign                                                     */
/* ------------------------------------------------------------------ */

/* Does the linear solver hold factors of its last setup? */
static int has_factors(const mrt_solver *S) {
  switch (mrt_abd_active(S->LS)) {
  case 1: return 1;
  case 2: return SUNLinSol_KLUGetNumeric(S->klu) != NULL;
  default: return 0;
  }
}

/* sign det(A) from the band solver's factors (linsol_abd.c: the sign of
 * its row order, its interchanges and its pivots), or from KLU's factors
 * of A^T (SUNDIALS hands the CSR arrays to KLU as CSC): P (R\A^T) Q = L U
 * with positive R, so
 * sign = sign(P) sign(Q) prod sign(U_ii).  The residual row order already
 * is the reference matching (see mrt_internal.h). */
int mrt_newton_det_sign(mrt_solver *S, const double *x, int refresh) {
  mrt_colloc *C = &S->C;
  sun_klu_numeric *num;
  sun_klu_symbolic *sym;
  const double *ud;
  int64_t i, n;
  int s;
  if (refresh || !has_factors(S)) {
    memcpy(NV_DATA_S(S->x), x, sizeof(double) * (size_t)C->NX);
    S->lfact = 0;
    if (kin_jac(S->x, S->x, S->A, S, NULL, NULL))
      return 0;
    if (SUNLinSolSetup(S->LS, S->A) != 0)
      return 0;
    factors_made(S);
    S->lfact = 1;
  }
  if (mrt_abd_active(S->LS) == 1) /* the band solver's factors */
    return mrt_abd_det_sign(S->LS);
  num = SUNLinSol_KLUGetNumeric(S->klu);
  sym = SUNLinSol_KLUGetSymbolic(S->klu);
  if (!num || !sym || !num->Udiag)
    return 0;
  n = num->n;
  ud = num->Udiag;
  s = mrt_perm_sign(num->Pnum, n, S->seen) * mrt_perm_sign(sym->Q, n, S->seen);
  for (i = 0; i < n && s; i++) {
    if (ud[i] < 0.0)
      s = -s;
    else if (!(ud[i] > 0.0))
      s = 0;
  }
  return s;
}

/* ------------------------------------------------------------------ */
/* Reusing the factors                                                  */
/* ------------------------------------------------------------------ */

/* Solve A x = tv (S->A holds the fresh Jacobian) with KLU's factors of
 * the last solve's Jacobian, a nearby matrix, by iterative refinement:
 * x += LU^-1 (tv - A x).  From a converged Newton run the factors are
 * within a Newton step of A, so a few sweeps reach roundoff; returns 0
 * (and the caller refactors) when they do not.  Uses S->us and S->fs as
 * work (set_scales rewrites them before every Newton run). */
static int refine_solve(mrt_solver *S) {
  const sunindextype nx = S->C.NX;
  double *xv = NV_DATA_S(S->x), *d = NV_DATA_S(S->fs);
  double last = HUGE_VAL;
  int it;
  if (!has_factors(S) ||
      SUNLinSolSolve(S->LS, S->A, S->x, S->tv, 0.0) != 0)
    return 0;
  for (it = 0; it < 8; it++) {
    double dn = 0.0, xn = 0.0;
    sunindextype i;
    { /* r = tv - A x, CSR */
      const int64_t *rp = SM_INDEXPTRS_S(S->A), *ci = SM_INDEXVALS_S(S->A);
      const double *a = SM_DATA_S(S->A), *b = NV_DATA_S(S->tv);
      double *r = NV_DATA_S(S->us);
      for (i = 0; i < nx; i++) {
        double sum = b[i];
        int64_t q;
        for (q = rp[i]; q < rp[i + 1]; q++)
          sum -= a[q] * xv[ci[q]];
        r[i] = sum;
      }
    }
    if (SUNLinSolSolve(S->LS, S->A, S->fs, S->us, 0.0) != 0)
      return 0;
    for (i = 0; i < nx; i++) {
      xv[i] += d[i];
      if (fabs(d[i]) > dn)
        dn = fabs(d[i]);
      if (fabs(xv[i]) > xn)
        xn = fabs(xv[i]);
    }
    if (!(dn <= 0.5 * last) || !isfinite(xn))
      return 0; /* not contracting: the factors are too far off */
    if (dn <= 1e-13 * xn)
      return 1;
    last = dn;
  }
  return 0;
}

/* ------------------------------------------------------------------ */
/* The bordered linear solve (continuation)                             */
/* ------------------------------------------------------------------ */

int mrt_newton_bordered(mrt_solver *S, const double *x, int null, int reuse,
                        const double **v, mrt_report *rep) {
  mrt_colloc *C = &S->C;
  const int N = C->N, n = C->n;
  double *b, *sol;
  int i;
  b = NV_DATA_S(S->tv);
  for (i = 0; i < C->NX; i++) /* a fixed, generic right-hand side */
    b[i] = null && i < N * n ? 1.0 + 0.5 * sin(1.0 + 7.0 * i) : 0.0;
  if (!null)
    b[C->NX - 1] = 1.0;
  if (reuse == 2 && S->lfact && has_factors(S) &&
      SUNLinSolSolve(S->LS, S->A, S->x, S->tv, 0.0) == 0) {
    reuse = 3; /* solved with the factors as they are */
  } else {
    C->bad.kind = 0;
    S->cnt_jac++;
    if (mrt_colloc_jacobian(C, x, SM_DATA_S(S->A))) {
      mrt_newton_report_bad(S, rep, " (at a point of the branch)");
      return MRT_ENAN;
    }
    S->xlast_ok = 0;
  }
  if (reuse != 3 && !(reuse == 1 && refine_solve(S))) {
    S->fact_ok = 0;
    S->cnt_fact++;
    S->lfact = 0;
    const int bad = SUNLinSolSetup(S->LS, S->A) != 0;
    if (!bad)
      factors_made(S);
    if (bad || SUNLinSolSolve(S->LS, S->A, S->x, S->tv, 0.0) != 0) {
      mrt_report_set(rep, MRT_ESINGULAR,
                     "the bordered Jacobian of the continuation is singular");
      return MRT_ESINGULAR;
    }
  }
  S->lfact = has_factors(S);
  sol = NV_DATA_S(S->x);
  for (i = 0; i < C->NX; i++)
    if (!isfinite(sol[i])) {
      mrt_report_set(rep, MRT_ESINGULAR,
                     "the bordered Jacobian of the continuation is singular "
                     "(non-finite tangent)");
      return MRT_ESINGULAR;
    }
  *v = sol;
  return MRT_OK;
}
