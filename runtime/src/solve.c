/*
 * solve.c -- the solver object: Newton (KINSOL + KLU) on a mesh, bvp4c
 * residual control and mesh adaptation, determinant sign, options and
 * status names.
 *
 * Design: one mrt_solver owns a SUNContext and one set of KINSOL / CSR
 * matrix / KLU objects per mesh *pattern* (node counts per phase).  A
 * sweep mostly keeps its mesh, so the objects (and KLU's symbolic
 * analysis) survive across solves; only a changed pattern rebuilds them.
 * Full Newton steps first, with a fresh analytic Jacobian every second
 * iteration (from a continuation guess the chord step in between is
 * nearly as good and saves a Jacobian and a refactorization); if that
 * fails, exact Newton with KINSOL's line search.  A non-finite residual at
 * a line-search trial point is returned as a huge finite residual so the
 * line search backtracks instead of failing; a non-finite value at an
 * accepted point or in a Jacobian ends the solve with MRT_ENAN naming the
 * spec line.
 */
#include "mrt_internal.h"

#include <kinsol/kinsol.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_config.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define BIG_RESIDUAL 1e50
#define MRT_KIN_CLONES 16

struct mrt_solver {
  const mrt_problem *P;
  double rfloor; /* roundoff floor of a collocation row, in state scales */
  mrt_options opt;
  SUNContext ctx;
  mrt_colloc C;
  /* KINSOL objects of the current pattern */
  void *kmem;
  N_Vector x, us, fs;
  SUNMatrix A;
  SUNLinearSolver LS;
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
  double *fact_par; /* [np] */
  char kin_msg[256];
  /* work, grown as needed */
  int cap_N;
  double *xw;      /* [NX] current iterate/solution */
  double *xn;      /* [NX] next mesh values */
  double *tn;      /* [N'] next mesh tau */
  int *offn;       /* [m+1] */
  double *defect;  /* [N] interval defects */
  double *res;     /* [NX] residual */
  double *xlast;   /* [NX] point of the last successful residual */
  int xlast_ok;
  unsigned char *seen; /* [NX] permutation parity */
  /* continuation: the arclength condition of the bordered solve under
   * way (NULL: the plain system) and a vector for bordered solves */
  const mrt_arc *arc;
  N_Vector tv;
};

double mrt_now(void) {
  struct timespec ts;
  if (timespec_get(&ts, TIME_UTC) != TIME_UTC)
    return 0.0;
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

const char *mrt_status_name(int status) {
  switch (status) {
  case MRT_OK: return "ok";
  case MRT_ENOCONV: return "no convergence";
  case MRT_EMAXNODES: return "too many mesh nodes";
  case MRT_ENAN: return "non-finite value";
  case MRT_ESINGULAR: return "singular Jacobian";
  case MRT_EFOLD: return "fold or branch point";
  case MRT_ESTEP: return "sweep step failed";
  case MRT_EUSAGE: return "usage error";
  case MRT_EIO: return "I/O error";
  case MRT_ENOMEM: return "out of memory";
  case MRT_EABI: return "ABI version mismatch";
  case MRT_EINVAL: return "invalid problem";
  case MRT_EINTR: return "interrupted";
  default: return "unknown status";
  }
}

void mrt_options_default(mrt_options *opt, const mrt_problem *P) {
  opt->rtol = (P && P->rtol > 0.0) ? P->rtol : 1e-3;
  opt->atol = (P && P->atol > 0.0) ? P->atol : 1e-6;
  opt->max_nodes = (P && P->max_nodes > 0) ? P->max_nodes : 10000;
  opt->max_newton = 40;
  opt->max_mesh_passes = 40;
  opt->fixed_mesh = 0;
  opt->quiet = 0;
  opt->max_halvings = 6;
  opt->jump_factor = 20.0;
  opt->interrupt = NULL;
  opt->stage_progress = NULL;
  opt->stage_progress_data = NULL;
}

static int fail(mrt_report *rep, int status, const char *fmt, const char *a) {
  if (rep) {
    memset(rep, 0, sizeof *rep);
    rep->status = status;
    snprintf(rep->message, sizeof rep->message, fmt, a);
  }
  return status;
}

static int check_problem(const mrt_problem *P, mrt_report *rep) {
  const char *what = NULL;
  int k;
  if (!P)
    return fail(rep, MRT_EUSAGE, "%s", "no problem given");
  if (P->abi_version != MRT_ABI_VERSION) {
    if (rep) {
      memset(rep, 0, sizeof *rep);
      rep->status = MRT_EABI;
      snprintf(rep->message, sizeof rep->message,
               "problem '%s' was built for runtime ABI version %d, this "
               "runtime has version %d; regenerate it with this memc",
               P->name ? P->name : "?", P->abi_version, MRT_ABI_VERSION);
    }
    return MRT_EABI;
  }
  if (P->n_state < 1 || P->n_phase < 1 || P->n_unknown < 0 ||
      P->n_param < 0 || P->n_output < 0 || P->n_agg < 0 || P->n_oexpr < 0)
    what = "bad dimensions";
  else if (P->n_bc != P->n_phase * P->n_state + P->n_unknown)
    what = "n_bc must equal n_phase*n_state + n_unknown";
  else if (!P->bounds || !P->rhs || !P->rhs_jac || !P->bc || !P->bc_jac ||
           !P->guess)
    what = "a required callback is missing";
  else if (!P->bc_mask_ends || (P->n_unknown > 0 && !P->bc_mask_unk))
    what = "boundary Jacobian masks are missing";
  else if (P->n_unknown > 0 && (!P->bounds_jac || !P->unknown_guess))
    what = "bounds_jac / unknown_guess missing for a problem with unknowns";
  else if (!P->phases || !P->states)
    what = "phase or state names missing";
  else if (P->n_output > 0 && (!P->output || !P->outputs))
    what = "output callback missing";
  else if (P->n_agg > 0 && (!P->aggs || !P->oexpr))
    what = "aggregate description missing";
  if (!what)
    for (k = 0; k < P->n_phase; k++)
      if (P->phases[k].nodes < 2)
        what = "every phase needs at least 2 initial mesh nodes";
  if (!what)
    for (k = 0; k < P->n_agg; k++) {
      const mrt_agg *a = &P->aggs[k];
      if (a->expr < 0 || a->expr >= P->n_oexpr || a->phase < -1 ||
          a->phase >= P->n_phase || a->kind < 0 || a->kind > 4 ||
          (a->phase < 0 && a->kind <= MRT_AGG_END))
        what = "bad aggregate description";
    }
  if (what) {
    if (rep) {
      memset(rep, 0, sizeof *rep);
      rep->status = MRT_EINVAL;
      snprintf(rep->message, sizeof rep->message,
               "inconsistent problem description '%s': %s",
               P->name ? P->name : "?", what);
    }
    return MRT_EINVAL;
  }
  return MRT_OK;
}

static int check_options(const mrt_options *o, mrt_report *rep) {
  const char *what = NULL;
  if (!(o->rtol >= 100.0 * DBL_EPSILON && o->rtol < 1.0))
    what = "rtol must be in [2.2e-14, 1): below 100 machine epsilons the "
           "residual estimate is roundoff (bvp4c's limit too)";
  else if (!(o->atol <= 1e100))
    what = "atol must be finite and at most 1e100";
  else if (!(o->atol > 0.0))
    what = "atol must be positive";
  else if (o->max_nodes < 2)
    what = "max_nodes must be at least 2";
  else if (o->max_newton < 1)
    what = "max_newton must be at least 1";
  else if (o->max_mesh_passes < 1)
    what = "max_mesh_passes must be at least 1";
  else if (o->max_halvings < 0)
    what = "max_halvings must not be negative";
  else if (!(o->jump_factor > 1.0))
    what = "jump_factor must be greater than 1";
  if (what)
    return fail(rep, MRT_EUSAGE, "bad solver options: %s", what);
  return MRT_OK;
}

static void kin_err(int code, const char *module, const char *function,
                    char *msg, void *data) {
  mrt_solver *S = data;
  (void)code;
  (void)module;
  (void)function;
  snprintf(S->kin_msg, sizeof S->kin_msg, "%s", msg);
}

static void free_kin(mrt_solver *S) {
  if (S->kmem)
    KINFree(&S->kmem);
  if (S->LS)
    SUNLinSolFree(S->LS);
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
  S->kmem = NULL;
  S->LS = NULL;
  S->A = NULL;
  S->x = S->us = S->fs = S->tv = NULL;
  S->kin_NX = 0;
  S->kin_cap = S->kin_capnnz = 0;
  S->nclone = 0;
}

void mrt_solver_free(mrt_solver *S) {
  if (!S)
    return;
  free_kin(S);
  mrt_colloc_free(&S->C);
  if (S->ctx)
    SUNContext_Free(&S->ctx);
  free(S->kin_off);
  free(S->fact_par);
  free(S->xw);
  free(S->xn);
  free(S->tn);
  free(S->offn);
  free(S->defect);
  free(S->res);
  free(S->xlast);
  free(S->seen);
  free(S);
}

mrt_solver *mrt_solver_new(const mrt_problem *P, const mrt_options *opt,
                           mrt_report *rep) {
  mrt_solver *S;
  mrt_options def;
  if (check_problem(P, rep))
    return NULL;
  if (!opt) {
    mrt_options_default(&def, P);
    opt = &def;
  }
  if (check_options(opt, rep))
    return NULL;
  S = calloc(1, sizeof *S);
  if (!S) {
    fail(rep, MRT_ENOMEM, "%s", "out of memory creating the solver");
    return NULL;
  }
  S->P = P;
  S->opt = *opt;
  if (SUNContext_Create(NULL, &S->ctx) != 0) {
    free(S);
    fail(rep, MRT_ENOMEM, "%s", "could not create a SUNDIALS context");
    return NULL;
  }
  S->kin_off = calloc((size_t)P->n_phase + 1, sizeof(int));
  S->offn = calloc((size_t)P->n_phase + 1, sizeof(int));
  S->fact_par = calloc((size_t)P->n_param + 1, sizeof(double));
  if (!S->kin_off || !S->offn || !S->fact_par || mrt_colloc_init(&S->C, P) != MRT_OK) {
    mrt_solver_free(S);
    fail(rep, MRT_ENOMEM, "%s", "out of memory creating the solver");
    return NULL;
  }
  if (rep)
    memset(rep, 0, sizeof *rep);
  return S;
}

/* ------------------------------------------------------------------ */
/* KINSOL glue                                                          */
/* ------------------------------------------------------------------ */

static int kin_func(N_Vector u, N_Vector f, void *data) {
  mrt_solver *S = data;
  mrt_colloc *C = &S->C;
  mrt_badval save = C->bad;
  const double *ud = NV_DATA_S(u);
  int i;
  /* KINSOL's line search can loop forever once the Newton direction has
   * overflowed (its minimum step length becomes 0); stop it here. */
  if (++S->nfunc > S->max_func)
    return -1;
  for (i = 0; i < C->NX; i++)
    if (!isfinite(ud[i])) {
      S->nonfinite_iterate = 1;
      return -1;
    }
  if (mrt_colloc_residual(C, NV_DATA_S(u), NV_DATA_S(f))) {
    /* keep the first report; let the line search back off */
    double *fd = NV_DATA_S(f);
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

/* That holds for SUNDIALS 6 (checked against 6.4: KINSol itself clones
 * nothing); with another major version the objects are rebuilt for every
 * new size instead of resized in place. */
#if defined(SUNDIALS_VERSION_MAJOR) && SUNDIALS_VERSION_MAJOR == 6
#define KIN_RESIZE 1
#else
#define KIN_RESIZE 0
#endif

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
  N_Vector v[] = {S->x, S->us, S->fs, S->tv};
  int i;
  for (i = 0; i < 4; i++)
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
static int ensure_kin(mrt_solver *S) {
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
    free_kin(S);
    S->x = N_VNew_Serial(cap, S->ctx);
    S->us = N_VNew_Serial(cap, S->ctx);
    S->fs = N_VNew_Serial(cap, S->ctx);
    S->tv = N_VNew_Serial(cap, S->ctx);
    if (!S->x || !S->us || !S->fs || !S->tv)
      goto nomem;
    S->A = SUNSparseMatrix(cap, cap, capnnz, CSR_MAT, S->ctx);
    if (!S->A)
      goto nomem;
    S->LS = SUNLinSol_KLU(S->x, S->A, S->ctx);
    if (!S->LS)
      goto nomem;
    /* Natural order: rows are already arranged as a block bidiagonal
     * matrix (conditions first, the unknown columns last), which factors
     * with O(N) fill; COLAMD/AMD produce a nearly dense U on it. */
    if (SUNLinSol_KLUSetOrdering(S->LS, 2) != 0)
      goto nomem;
    S->LS->ops->initialize = klu_keep_initialize;
    S->LS->ops->setup = klu_fast_setup;
    S->A->ops->zero = sparse_zero_noop;
    {
      sun_klu_common *cm = SUNLinSol_KLUGetCommon(S->LS);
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
    /* a new pattern within the capacity: KLU needs a new analysis */
    SUNLinearSolverContent_KLU c = (SUNLinearSolverContent_KLU)S->LS->content;
    if (c->numeric)
      klu_l_free_numeric(&c->numeric, &c->common);
    if (c->symbolic)
      klu_l_free_symbolic(&c->symbolic, &c->common);
    c->first_factorize = 1;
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
  free_kin(S);
  return MRT_ENOMEM;
}

/* Scales: states by their size, collocation rows by h times the size of
 * dy/dtau (so a scaled row is a relative defect of the derivative),
 * conditions unscaled. */
static void set_scales(mrt_solver *S, const double *x) {
  mrt_colloc *C = &S->C;
  const int n = C->n, nu = C->nu, m = C->m, N = C->N;
  double *us = NV_DATA_S(S->us), *fs = NV_DATA_S(S->fs);
  const double thr = S->opt.atol / S->opt.rtol;
  int k, p, j, u;
  for (j = 0; j < n; j++) {
    double a = 1.0;
    for (p = 0; p < N; p++)
      if (fabs(x[p * n + j]) > a)
        a = fabs(x[p * n + j]);
    for (p = 0; p < N; p++)
      us[p * n + j] = 1.0 / a;
  }
  for (u = 0; u < nu; u++)
    us[N * n + u] = 1.0 / (fabs(x[N * n + u]) > 1.0 ? fabs(x[N * n + u]) : 1.0);
  if (C->next) /* the continuation parameter */
    us[N * n + nu] = 1.0 / C->arc_pscale;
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

static void report_bad(mrt_solver *S, mrt_report *rep, const char *when) {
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

/* One Newton solve on the current mesh; x in/out. */
static int newton(mrt_solver *S, double *x, int *iters, mrt_report *rep) {
  mrt_colloc *C = &S->C;
  long nni = 0;
  double fnorm = 0.0;
  int flag = KIN_SUCCESS, st, row, attempt;
  st = ensure_kin(S);
  if (st)
    return fail(rep, st, "%s", "out of memory setting up Newton");
  C->bad.kind = 0;
  if (mrt_colloc_nodes(C, x, 0)) {
    report_bad(S, rep, " (in the initial guess)");
    return MRT_ENAN;
  }
  set_scales(S, x);
  memcpy(NV_DATA_S(S->x), x, sizeof(double) * (size_t)C->NX);
  /* KINSOL caps a step at 1000 |u0|_D (L2 over all NX components; 1 for
   * a zero guess) and gives up after five capped steps, while a linear
   * problem with a layer on a coarse mesh needs one huge step.  The cap
   * also bounds the line search's step *growth* (it doubles lambda up to
   * cap/|p|), so it must not be unlimited either: allow an RMS step of
   * 1e6 times the state scales. */
  {
    double u0 = N_VWL2Norm(S->x, S->us) / sqrt((double)C->NX);
    KINSetMaxNewtonStep(S->kmem,
                        1e6 * sqrt((double)C->NX) * (u0 > 1.0 ? u0 : 1.0));
  }
  /* Full Newton steps first: from a continuation or interpolated guess
   * they converge quadratically, while the residual line search can stall
   * on problems with a near-singular end (a membrane pole at x ~ 1e-4),
   * where quadratic terms of a few rows dwarf the scaled merit function
   * even for tiny step fractions.  When full steps fail, start over from
   * the guess with KINSOL's line search. */
  for (attempt = 0; attempt < 2; attempt++) {
    long it = 0;
    int strategy = attempt == 0 ? KIN_NONE : KIN_LINESEARCH;
    int maxit = S->opt.max_newton;
    if (attempt == 0 && maxit > 15)
      maxit = 15;
    memcpy(NV_DATA_S(S->x), x, sizeof(double) * (size_t)C->NX);
    KINSetNumMaxIters(S->kmem, maxit);
    /* full steps: a fresh Jacobian every second iteration (the chord step
     * in between costs one residual, and from a continuation guess it
     * gains about as much as a Newton step); the line search fallback
     * uses exact Newton */
    KINSetMaxSetupCalls(S->kmem, attempt == 0 ? 2 : 1);
    S->jac_failed = 0;
    S->nfunc = 0;
    S->max_func = 100 * (maxit + 1);
    S->nonfinite_iterate = 0;
    S->xlast_ok = 0;
    S->kin_msg[0] = 0;
    C->bad.kind = 0;
    flag = KINSol(S->kmem, S->x, strategy, S->us, S->fs);
    KINGetNumNonlinSolvIters(S->kmem, &it);
    KINGetFuncNorm(S->kmem, &fnorm);
    nni += it;
    /* A full Newton step below the step tolerance means converged to
     * roundoff, even where the scaled residual cannot get below its
     * roundoff floor (tiny intervals near a pole).  After a line search a
     * tiny step may just be a stall, so there the residual must be small. */
    if (flag == KIN_STEP_LT_STPTOL &&
        (strategy == KIN_NONE || fnorm <= 1e-2 * S->opt.rtol))
      flag = KIN_SUCCESS;
    S->factored = (flag == KIN_SUCCESS && it >= 1 && !S->jac_failed);
    if (flag == KIN_SUCCESS || flag == KIN_INITIAL_GUESS_OK ||
        flag == KIN_MEM_FAIL)
      break;
    /* the failed iterates' pivot order may not suit the retry */
    {
      SUNLinearSolverContent_KLU c = (SUNLinearSolverContent_KLU)S->LS->content;
      if (c->numeric)
        klu_l_free_numeric(&c->numeric, &c->common);
    }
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
    if (mrt_colloc_residual(C, x, S->res)) {
      report_bad(S, rep, "");
      return MRT_ENAN;
    }
    return MRT_OK;
  }
  if (S->jac_failed) {
    report_bad(S, rep, "");
    return MRT_ENAN;
  }
  if (flag == KIN_LSETUP_FAIL || flag == KIN_LSOLVE_FAIL) {
    sun_klu_common *cm = SUNLinSol_KLUGetCommon(S->LS);
    if (cm && cm->status == KLU_SINGULAR) {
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
    return fail(rep, MRT_ENOMEM, "%s", "out of memory in KINSOL");
  {
    double v = scaled_max_row(S, NV_DATA_S(S->x), &row);
    char where[600];
    if (isnan(v)) {
      report_bad(S, rep, " (at the last Newton iterate)");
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

static int perm_sign(const int64_t *p, int64_t n, unsigned char *seen) {
  int64_t i;
  int s = 1;
  memset(seen, 0, (size_t)n);
  for (i = 0; i < n; i++) {
    int64_t j = i, len = 0;
    if (seen[i])
      continue;
    while (!seen[j]) {
      seen[j] = 1;
      j = p[j];
      len++;
      if (j < 0 || j >= n)
        return 0;
    }
    if (len % 2 == 0)
      s = -s;
  }
  return s;
}

/* sign det(A) from KLU's factors of A^T (SUNDIALS hands the CSR arrays to
 * KLU as CSC): P (R\A^T) Q = L U with positive R, so
 * sign = sign(P) sign(Q) prod sign(U_ii).  The residual row order already
 * is the reference matching (see mrt_internal.h). */
static int det_sign(mrt_solver *S, const double *x, int refresh) {
  mrt_colloc *C = &S->C;
  sun_klu_numeric *num;
  sun_klu_symbolic *sym;
  const double *ud;
  int64_t i, n;
  int s;
  if (refresh || !SUNLinSol_KLUGetNumeric(S->LS)) {
    memcpy(NV_DATA_S(S->x), x, sizeof(double) * (size_t)C->NX);
    if (kin_jac(S->x, S->x, S->A, S, NULL, NULL))
      return 0;
    if (SUNLinSolSetup(S->LS, S->A) != 0)
      return 0;
  }
  num = SUNLinSol_KLUGetNumeric(S->LS);
  sym = SUNLinSol_KLUGetSymbolic(S->LS);
  if (!num || !sym || !num->Udiag)
    return 0;
  n = num->n;
  ud = num->Udiag;
  s = perm_sign(num->Pnum, n, S->seen) * perm_sign(sym->Q, n, S->seen);
  for (i = 0; i < n && s; i++) {
    if (ud[i] < 0.0)
      s = -s;
    else if (!(ud[i] > 0.0))
      s = 0;
  }
  return s;
}

/* ------------------------------------------------------------------ */
/* Mesh adaptation                                                      */
/* ------------------------------------------------------------------ */

static int grow(mrt_solver *S, int N) {
  const int n = S->C.n, nu = S->C.nu;
  size_t NX;
  double *a;
  unsigned char *u;
  if (N <= S->cap_N)
    return MRT_OK;
  if (N < S->cap_N + S->cap_N / 2) /* geometric: few reallocations */
    N = S->cap_N + S->cap_N / 2;
  NX = (size_t)N * n + nu + 1;
  if (!(a = realloc(S->xw, sizeof(double) * NX))) return MRT_ENOMEM;
  S->xw = a;
  if (!(a = realloc(S->xn, sizeof(double) * NX))) return MRT_ENOMEM;
  S->xn = a;
  if (!(a = realloc(S->res, sizeof(double) * NX))) return MRT_ENOMEM;
  S->res = a;
  if (!(a = realloc(S->xlast, sizeof(double) * NX))) return MRT_ENOMEM;
  S->xlast = a;
  if (!(a = realloc(S->tn, sizeof(double) * (size_t)N))) return MRT_ENOMEM;
  S->tn = a;
  if (!(a = realloc(S->defect, sizeof(double) * (size_t)N))) return MRT_ENOMEM;
  S->defect = a;
  if (!(u = realloc(S->seen, NX))) return MRT_ENOMEM;
  S->seen = u;
  S->cap_N = N;
  return MRT_OK;
}

/* What to do with interval p (phase k): -1 merge with p+1, 0 keep, 1 or
 * 2 add that many nodes.  bvp4c's rule: one node where res > rtol, two
 * where res > 100 rtol (`refine` is the threshold for one node, rtol;
 * lowering it to refine ahead in sweeps did not pay off).  Merging needs both intervals below rtol and
 * the residual predicted for the merged one (res ~ h^3.5) below
 * 0.1 rtol, so it is not refined back; only in the first passes. */
static int interval_action(const mrt_solver *S, int k, int p, int pass,
                           double refine) {
  const mrt_colloc *C = &S->C;
  const double rtol = S->opt.rtol;
  double r = S->defect[p - k];
  if (r > refine)
    return r > 100.0 * rtol ? 2 : 1;
  if (pass <= 4 && p + 1 < C->off[k + 1] - 1 && S->defect[p + 1 - k] <= rtol &&
      r <= rtol) {
    double h1 = C->tau[p + 1] - C->tau[p], h2 = C->tau[p + 2] - C->tau[p + 1];
    double c1 = r / pow(h1, 3.5), c2 = S->defect[p + 1 - k] / pow(h2, 3.5);
    double pred = (c1 > c2 ? c1 : c2) * pow(h1 + h2, 3.5);
    if (pred < 0.1 * rtol)
      return -1;
  }
  return 0;
}

/* Node count of the next mesh. */
static int plan_mesh(const mrt_solver *S, int pass, double refine) {
  const mrt_colloc *C = &S->C;
  int k, p, N = 0;
  for (k = 0; k < C->m; k++) {
    int cnt = 1;
    for (p = C->off[k]; p < C->off[k + 1] - 1; p++) {
      int a = interval_action(S, k, p, pass, refine);
      cnt += 1 + (a > 0 ? a : 0);
      if (a < 0)
        p++;
    }
    N += cnt;
  }
  return N;
}

/* Build the next mesh into S->offn/tn and interpolated values into S->xn. */
static void build_mesh(mrt_solver *S, const double *x, int pass,
                       double refine) {
  mrt_colloc *C = &S->C;
  const int n = C->n, nu = C->nux;
  int k, p, q = 0, j;
  S->offn[0] = 0;
  for (k = 0; k < C->m; k++) {
    S->tn[q++] = 0.0;
    for (p = C->off[k]; p < C->off[k + 1] - 1; p++) {
      double a = C->tau[p], b = C->tau[p + 1];
      int act = interval_action(S, k, p, pass, refine);
      for (j = 1; j <= act; j++)
        S->tn[q++] = a + (b - a) * j / (act + 1);
      if (act < 0) {
        S->tn[q++] = C->tau[p + 2];
        p++;
      } else
        S->tn[q++] = b;
    }
    S->tn[q - 1] = 1.0;
    S->offn[k + 1] = q;
  }
  for (k = 0; k < C->m; k++)
    for (p = S->offn[k]; p < S->offn[k + 1]; p++)
      mrt_colloc_interp(C, x, k, S->tn[p], S->xn + (size_t)p * n);
  for (j = 0; j < nu; j++)
    S->xn[(size_t)q * n + j] = x[(size_t)C->N * n + j];
}

/* Phase lengths must be positive at the guess and at the solution: a
 * parameter set (--set) can make them zero or negative, and then every
 * integral output changes sign silently. */
static int check_lengths(mrt_solver *S, const double *x, mrt_report *rep) {
  mrt_colloc *C = &S->C;
  const mrt_problem *P = S->P;
  int k;
  if (C->next)
    C->parw[C->cpar] = x[(size_t)C->N * C->n + C->nu];
  P->bounds(C->par, x + (size_t)C->N * C->n, C->start, C->len);
  for (k = 0; k < C->m; k++)
    if (!(C->len[k] > 0.0) || !isfinite(C->start[k])) {
      memset(rep, 0, sizeof *rep);
      rep->status = MRT_EINVAL;
      rep->row_kind = 1;
      rep->phase = k;
      rep->index = -1;
      rep->line = 0; /* named in the message: no equation has a residual */
      snprintf(rep->message, sizeof rep->message,
               "phase '%s' (spec line %d) runs from %s = %g over a length "
               "of %g: a phase must have a positive, finite length (check "
               "the parameters its bounds use)",
               P->phases[k].name ? P->phases[k].name : "?",
               P->phases[k].line, P->indep ? P->indep : "t", C->start[k],
               C->len[k]);
      return MRT_EINVAL;
    }
  return MRT_OK;
}

static int check_solution(const mrt_problem *P, const mrt_solution *s,
                          mrt_report *rep) {
  int k, p;
  if (!s || !s->off || !s->tau || !s->y ||
      s->n_state != P->n_state || s->n_phase != P->n_phase ||
      s->n_unknown != P->n_unknown || (P->n_unknown > 0 && !s->unk))
    return fail(rep, MRT_EUSAGE, "%s",
                "the guess does not match the problem's dimensions");
  if (s->off[0] != 0 || s->off[P->n_phase] != s->n_total)
    return fail(rep, MRT_EUSAGE, "%s", "the guess has a bad phase layout");
  for (k = 0; k < P->n_phase; k++) {
    if (s->off[k + 1] - s->off[k] < 2)
      return fail(rep, MRT_EUSAGE, "%s",
                  "every phase of the guess needs at least 2 nodes");
    if (s->tau[s->off[k]] != 0.0 || s->tau[s->off[k + 1] - 1] != 1.0)
      return fail(rep, MRT_EUSAGE, "%s",
                  "the guess mesh must run from tau=0 to tau=1 in every phase");
    for (p = s->off[k] + 1; p < s->off[k + 1]; p++)
      if (!(s->tau[p] > s->tau[p - 1]))
        return fail(rep, MRT_EUSAGE, "%s",
                    "the guess mesh is not strictly increasing");
  }
  return MRT_OK;
}

/* Store the converged x on the solver's mesh into sol. */
static int store(mrt_solver *S, const double *par, mrt_solution *sol,
                 const mrt_stats *st) {
  mrt_colloc *C = &S->C;
  const int n = C->n, nu = C->nu, m = C->m, N = C->N;
  int k, p;
  if (sol->n_total != N) {
    double *tau = malloc(sizeof(double) * (size_t)N);
    double *t = malloc(sizeof(double) * (size_t)N);
    double *y = malloc(sizeof(double) * (size_t)N * n);
    if (!tau || !t || !y) {
      free(tau);
      free(t);
      free(y);
      return MRT_ENOMEM;
    }
    free(sol->tau);
    free(sol->t);
    free(sol->y);
    sol->tau = tau;
    sol->t = t;
    sol->y = y;
    sol->n_total = N;
  }
  if (!sol->out && sol->n_output >= 0) {
    sol->out = calloc(sol->n_output ? (size_t)sol->n_output : 1, sizeof(double));
    if (!sol->out)
      return MRT_ENOMEM;
  }
  memcpy(sol->off, C->off, sizeof(int) * (size_t)(m + 1));
  memcpy(sol->tau, C->tau, sizeof(double) * (size_t)N);
  memcpy(sol->y, S->xw, sizeof(double) * (size_t)N * n);
  if (nu)
    memcpy(sol->unk, S->xw + (size_t)N * n, sizeof(double) * (size_t)nu);
  S->P->bounds(par, sol->unk, C->start, C->len);
  for (k = 0; k < m; k++)
    for (p = C->off[k]; p < C->off[k + 1]; p++)
      sol->t[p] = C->start[k] + C->len[k] * C->tau[p];
  sol->stats = *st;
  return mrt_outputs(S->P, par, sol);
}

int mrt_solve(mrt_solver *S, const double *par, mrt_solution *sol,
              mrt_report *rep) {
  mrt_report dummy;
  mrt_colloc *C;
  mrt_stats st;
  int n, nu, pass, status, N, iters = 0;
  double t0 = mrt_now();
  if (!rep)
    rep = &dummy;
  memset(rep, 0, sizeof *rep);
  if (!S)
    return fail(rep, MRT_EUSAGE, "%s", "no solver");
  if ((status = check_solution(S->P, sol, rep)))
    return status;
  if (!par)
    par = S->P->param_default;
  if (sol->n_total > S->opt.max_nodes) {
    memset(rep, 0, sizeof *rep);
    rep->status = MRT_EMAXNODES;
    snprintf(rep->message, sizeof rep->message,
             "the guess has %d mesh nodes, more than max_nodes = %d",
             sol->n_total, S->opt.max_nodes);
    return MRT_EMAXNODES;
  }
  C = &S->C;
  S->fact_ok = 0;
  if (S->arc) { /* bordered: par[cpar] is the last unknown */
    memcpy(C->parw, par, sizeof(double) * (size_t)C->np);
    C->par = C->parw;
  } else {
    C->par = par;
  }
  n = C->n;
  nu = C->nu;
  memset(&st, 0, sizeof st);
  C->rhs_evals = C->jac_evals = 0;
  N = sol->n_total;
  if (grow(S, N) || mrt_colloc_set_mesh(C, sol->off, sol->tau))
    return fail(rep, MRT_ENOMEM, "%s", "out of memory");
  memcpy(S->xw, sol->y, sizeof(double) * (size_t)N * n);
  if (nu)
    memcpy(S->xw + (size_t)N * n, sol->unk, sizeof(double) * (size_t)nu);
  if (S->arc) {
    S->xw[(size_t)N * n + nu] = par[C->cpar];
    mrt_arc_fill(C, S->arc);
  }
  if ((status = check_lengths(S, S->xw, rep)))
    return status;
  for (pass = 1;; pass++) {
    double maxres = 0.0, refine;
    int i, Nn, nint;
    status = newton(S, S->xw, &iters, rep);
    st.newton_iters += iters;
    st.mesh_passes = pass;
    if (status)
      break;
    nint = C->N - C->m;
    C->bad.kind = 0;
    if (mrt_colloc_defects(C, S->xw, S->opt.rtol, S->opt.atol, S->defect)) {
      report_bad(S, rep, " (estimating the residual)");
      status = MRT_ENAN;
      break;
    }
    for (i = 0; i < nint; i++)
      if (S->defect[i] > maxres)
        maxres = S->defect[i];
    st.max_residual = maxres;
    st.nodes = C->N;
    if (S->opt.fixed_mesh || maxres <= S->opt.rtol)
      break;
    if (pass >= S->opt.max_mesh_passes) {
      memset(rep, 0, sizeof *rep);
      rep->status = status = MRT_ENOCONV;
      snprintf(rep->message, sizeof rep->message,
               "mesh refinement did not reach rtol = %g in %d passes "
               "(max residual %.3g on %d nodes)",
               S->opt.rtol, pass, maxres, C->N);
      break;
    }
    refine = S->opt.rtol;
    Nn = plan_mesh(S, pass, refine);
    if (Nn > S->opt.max_nodes) {
      int worst = 0, k;
      for (i = 0; i < nint; i++)
        if (S->defect[i] > S->defect[worst])
          worst = i;
      for (k = 0; k < C->m - 1 && worst >= C->off[k + 1] - (k + 1); k++)
        ;
      memset(rep, 0, sizeof *rep);
      rep->status = status = MRT_EMAXNODES;
      rep->phase = k;
      rep->t = C->start[k] + C->len[k] * C->tau[worst + k];
      rep->value = maxres;
      snprintf(rep->message, sizeof rep->message,
               "the mesh would need %d nodes, more than max_nodes = %d "
               "(max residual %.3g > rtol %g, worst near %s=%.6g in phase "
               "'%s'); raise --max-nodes or loosen --tol",
               Nn, S->opt.max_nodes, maxres, S->opt.rtol,
               S->P->indep ? S->P->indep : "t", rep->t,
               S->P->phases[k].name ? S->P->phases[k].name : "?");
      break;
    }
    if (grow(S, Nn)) {
      status = fail(rep, MRT_ENOMEM, "%s", "out of memory");
      break;
    }
    build_mesh(S, S->xw, pass, refine);
    if (mrt_colloc_set_mesh(C, S->offn, S->tn)) {
      status = fail(rep, MRT_ENOMEM, "%s", "out of memory");
      break;
    }
    memcpy(S->xw, S->xn, sizeof(double) * ((size_t)C->NX));
    if (S->arc)
      mrt_arc_fill(C, S->arc);
  }
  if (status == MRT_OK)
    status = check_lengths(S, S->xw, rep);
  if (status == MRT_OK) {
    if (S->arc)
      C->parw[C->cpar] = S->xw[(size_t)C->N * n + nu];
    /* KINSOL's last factorization is of the Jacobian at the previous
     * iterate, which a converged Newton run leaves within roundoff of the
     * solution; only refactor when Newton took no step at all. */
    st.det_sign = det_sign(S, S->xw, !S->factored);
    if (st.det_sign != 0 && C->np > 0) {
      memcpy(S->fact_par, C->par, sizeof(double) * (size_t)C->np);
      S->fact_ok = 1;
    }
    st.rhs_evals = (int)C->rhs_evals;
    st.jac_evals = (int)C->jac_evals;
    st.seconds = mrt_now() - t0;
    status = store(S, C->par, sol, &st);
    if (status)
      fail(rep, status, "%s",
           status == MRT_ENOMEM ? "out of memory storing the solution"
                                : "computing the outputs failed");
  } else {
    sol->stats = st;
    sol->stats.seconds = mrt_now() - t0;
    sol->stats.nodes = C->N;
  }
  rep->status = status;
  return status;
}

/* ------------------------------------------------------------------ */
/* The bordered system (continuation)                                   */
/* ------------------------------------------------------------------ */

int mrt_has_pjac(const mrt_problem *P) {
  return P->rhs_pjac && P->bc_pjac && P->bounds_pjac;
}

static int border_fail(mrt_report *rep) {
  return fail(rep, MRT_EINVAL, "%s",
              "continuation needs the problem's parameter Jacobians "
              "(rhs_pjac, bc_pjac, bounds_pjac; memc emits them from ABI "
              "version 2 on): regenerate the program with this memc");
}

int mrt_solve_arc(mrt_solver *S, double *par, mrt_solution *sol,
                  const mrt_arc *A, mrt_report *rep) {
  int st;
  if (mrt_colloc_set_border(&S->C, A->param))
    return border_fail(rep);
  S->arc = A;
  st = mrt_solve(S, par, sol, rep);
  if (st == MRT_OK)
    par[A->param] = S->C.parw[A->param];
  S->arc = NULL;
  mrt_colloc_set_border(&S->C, -1);
  return st;
}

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
  if (!SUNLinSol_KLUGetNumeric(S->LS) ||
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

int mrt_solver_bordered(mrt_solver *S, const double *par,
                        const mrt_solution *sol, const mrt_arc *A, int null,
                        mrt_solution *tan, double *tan_p, int *det,
                        mrt_report *rep) {
  mrt_colloc *C = &S->C;
  const int n = C->n, nu = C->nu;
  double *x, *v;
  int N = sol->n_total, st = MRT_OK, i, reuse;
  mrt_report dummy;
  if (!rep)
    rep = &dummy;
  memset(rep, 0, sizeof *rep);
  *det = 0;
  if (mrt_colloc_set_border(C, A->param))
    return border_fail(rep);
  memcpy(C->parw, par, sizeof(double) * (size_t)C->np);
  C->par = C->parw;
  S->arc = A;
  /* the factorization of the last solve serves if it was of this very
   * system: same mesh, parameters and border row (checked below) */
  reuse = !null && S->fact_ok && C->pattern_next == 1 && C->N == N &&
          memcmp(C->off, sol->off, sizeof(int) * (size_t)(C->m + 1)) == 0 &&
          memcmp(C->tau, sol->tau, sizeof(double) * (size_t)N) == 0;
  if (reuse)
    for (i = 0; i < C->np; i++)
      if (i != A->param && memcmp(&par[i], &S->fact_par[i], sizeof(double)))
        reuse = 0;
  if (grow(S, N) || mrt_colloc_set_mesh(C, sol->off, sol->tau) ||
      ensure_kin(S)) {
    st = fail(rep, MRT_ENOMEM, "%s", "out of memory");
    goto out;
  }
  if (reuse) /* the border row of the factorization */
    memcpy(S->xn, C->arc_w, sizeof(double) * (size_t)C->NX);
  mrt_arc_fill(C, A);
  if (reuse && (!S->fact_ok ||
                memcmp(S->xn, C->arc_w, sizeof(double) * (size_t)C->NX)))
    reuse = 0;
  x = S->xw;
  memcpy(x, sol->y, sizeof(double) * (size_t)N * n);
  if (nu)
    memcpy(x + (size_t)N * n, sol->unk, sizeof(double) * (size_t)nu);
  x[(size_t)N * n + nu] = par[A->param];
  C->bad.kind = 0;
  if (mrt_colloc_jacobian(C, x, SM_DATA_S(S->A))) {
    report_bad(S, rep, " (at a point of the branch)");
    st = MRT_ENAN;
    goto out;
  }
  S->xlast_ok = 0;
  v = NV_DATA_S(S->tv);
  for (i = 0; i < C->NX; i++) /* a fixed, generic right-hand side */
    v[i] = null && i < N * n ? 1.0 + 0.5 * sin(1.0 + 7.0 * i) : 0.0;
  if (!null)
    v[C->NX - 1] = 1.0;
  if (reuse && refine_solve(S))
    goto solved;
  S->fact_ok = 0;
  if (SUNLinSolSetup(S->LS, S->A) != 0) {
    st = fail(rep, MRT_ESINGULAR, "%s",
              "the bordered Jacobian of the continuation is singular");
    goto out;
  }
  if (SUNLinSolSolve(S->LS, S->A, S->x, S->tv, 0.0) != 0) {
    st = fail(rep, MRT_ESINGULAR, "%s",
              "the bordered Jacobian of the continuation is singular");
    goto out;
  }
solved:
  v = NV_DATA_S(S->x);
  for (i = 0; i < C->NX; i++)
    if (!isfinite(v[i])) {
      st = fail(rep, MRT_ESINGULAR, "%s",
                "the bordered Jacobian of the continuation is singular "
                "(non-finite tangent)");
      goto out;
    }
  *det = det_sign(S, x, 0);
  if (!mrt_solution_same_mesh(tan, sol) || tan->n_unknown != nu) {
    mrt_solution_free(tan);
    if (mrt_solution_copy(tan, sol)) {
      st = fail(rep, MRT_ENOMEM, "%s", "out of memory");
      goto out;
    }
  }
  memcpy(tan->y, v, sizeof(double) * (size_t)N * n);
  if (nu)
    memcpy(tan->unk, v + (size_t)N * n, sizeof(double) * (size_t)nu);
  *tan_p = v[(size_t)N * n + nu];
out:
  S->arc = NULL;
  mrt_colloc_set_border(C, -1);
  return st;
}
