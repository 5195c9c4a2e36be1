/*
 * solve.c -- Newton on PETSc SNES for libmemshell: the unknowns are the
 * free components of the control points (the fixed ones are eliminated),
 * the residual and tangent come from patch.c's assembly, the line search
 * is SNES's (newtonls, backtracking) and the linear solve MUMPS's LU
 * (KSPPREONLY + PCLU, -pc_factor_mat_solver_type mumps); PETSc options
 * (-snes_monitor, ...) apply through SNESSetFromOptions.  Everything is
 * allocated in ms__petsc_setup, before the first iteration.
 *
 * Reference updates: the fluid membrane's energy does not see tangential
 * reparametrizations, so the spec adds a small in-plane shear term
 * mu (I1/(2J) - 1) that is zero with a zero gradient when the state is
 * a conformal image of the reference.  After a solve the reference is
 * moved to the solution and the problem solved again (ref_updates times,
 * or until the step is below update_tol): at the fixed point x = X the
 * stabilization exerts no force, and the solution is the unstabilized
 * one.  Only valid for energies that do not depend on the reference
 * otherwise (docs/shell.md).  With the area constraint (J0 against the
 * original reference) the loop also ends when the step's part along the
 * control net's normal is below the tolerance: the rest is a slide of
 * the reference along the surface that neither the energy nor the
 * constraint sees (step_split; docs/shell.md, "The outer loop's drift").
 *
 * MPI (PETSC_COMM_WORLD): the free components are split in contiguous
 * ranges over the ranks, the bordered rows (the unknowns' conditions) are
 * the last rank's; the Vecs and the MATAIJ (MPIAIJ on > 1 rank) are laid
 * out so.  Every rank keeps the whole state: each residual and Jacobian
 * evaluation gathers the iterate to all (VecScatterCreateToAll), every
 * rank assembles its share of the elements (patch.c, ms__assemble) and
 * the Jacobian's off-process entries travel through PETSc's stash; MUMPS
 * factors in parallel.  So every rank takes the same decisions (the
 * reference-update loop, the step halving), and scalar outputs need no
 * communication.  On one rank the layout is the sequential one.
 *
 * The unknowns of the system are the free components, then the global
 * unknowns (rows nfree + k: their conditions); the matrix is marked
 * symmetric only without loads and unknowns.  `incompressible`: the
 * multiplier update runs in the same outer loop as the reference
 * updates, which ends when both have converged; an outer loop that has
 * not converged within its budget is a failure (unless updates_fixed).
 * The outer loop's cost (ms_solve and the helpers right above it): the
 * factorization is kept across iterations, updates and sweep steps
 * (chord iterations, outer_newton), the updates are Anderson-mixed
 * (anderson; with the area constraint the reference and the multipliers
 * together, one fixed point: their separate updates had an unstable
 * joint mode on finer meshes), and early updates are solved loosely
 * (inexact outer iterations).
 *
 * Continuation (ms__cont_*, at the end): the continued parameter becomes
 * the system's last unknown and the arclength condition its last row,
 * in the same Mat, Vecs and SNES (created again by ms__cont_begin).
 */
#include "shell_int.h"

#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#define CHK(call)                                                              \
  do {                                                                         \
    PetscErrorCode ierr_ = (call);                                             \
    if (ierr_)                                                                 \
      return ms__fail(s, "PETSc error %d in %s", (int)ierr_, #call);           \
  } while (0)

/* the continued parameter's value (the fixed displacements and the
 * penalty follow), without touching the state */
static void cont_setp(ms_shell *s, double v) {
  s->par[s->cpar] = v;
  s->prob->fix_values(s->par, s->fixval);
  if (s->prob->al_penalty) {
    double kq[2];
    s->prob->al_penalty(s->par, kq);
    s->alk = kq[0];
  }
}

/* the arclength row's residual <ct, z - za> - cds at the reduced z */
static double cont_rowres(const ms_shell *s, const PetscScalar *z) {
  double r = -s->cds;
  for (int i = 0; i < s->nsys; i++)
    r += s->ct[i] * (z[i] - s->za[i]);
  return r;
}

static void expand(ms_shell *s, const PetscScalar *xf, double *x, double *U) {
  /* xf: the whole vector (s->xall, gathered) */
  for (int d = 0; d < s->ndof; d++)
    if (s->free_of[d] >= 0)
      x[d] = xf[s->free_of[d]];
  if (s->cont_on) {
    cont_setp(s, xf[s->nsys - 1]);
    s->cres = cont_rowres(s, xf);
  }
  ms__apply_fixes(s, x);
  for (int k = 0; k < s->nu; k++)
    U[k] = xf[s->nfree + k];
}

/* the iterate xv gathered to every rank (s->xall) and expanded into the
 * full state s->xs and the unknowns s->Us */
static PetscErrorCode gather(ms_shell *s, Vec xv) {
  const PetscScalar *xa;
  PetscCall(VecScatterBegin(s->sc, xv, s->xall, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecScatterEnd(s->sc, xv, s->xall, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecGetArrayRead(s->xall, &xa));
  expand(s, xa, s->xs, s->Us);
  PetscCall(VecRestoreArrayRead(s->xall, &xa));
  return 0;
}

static PetscErrorCode form_f(SNES snes, Vec xv, Vec fv, void *ctx) {
  (void)snes;
  ms_shell *s = ctx;
  PetscScalar *fa;
  PetscCall(gather(s, xv));
  if (ms__assemble(s, s->xs, s->Us, s->R, s->C, NULL, NULL, NULL, NULL))
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_USER, "%s", s->msg);
  /* every rank has the whole residual (ms__assemble's reduction): this
   * rank's rows [lo, hi) of it */
  PetscInt lo = s->rlo, hi = s->rhi;
  PetscCall(VecGetArray(fv, &fa));
  /* a tied (slope) pair shares one unknown: its residual is their sum */
  for (PetscInt k = 0; k < hi - lo; k++)
    fa[k] = 0;
  for (int d = 0; d < s->ndof; d++) {
    int i = s->free_of[d];
    if (i >= lo && i < hi)
      fa[i - lo] += s->R[d];
  }
  for (int k = 0; k < s->nu; k++)
    if (s->nfree + k >= lo && s->nfree + k < hi)
      fa[s->nfree + k - lo] = s->C[k];
  if (s->cont_on && s->nsys - 1 >= lo && s->nsys - 1 < hi)
    fa[s->nsys - 1 - lo] = s->cres;
  PetscCall(VecRestoreArray(fv, &fa));
  return 0;
}

/* the continuation's column dF/dp (central differences of the assembled
 * residual and conditions in the parameter, the fixed displacements
 * following it) and its row ct, added to P (this rank's rows); s->xs,
 * s->Us: the gathered iterate */
static PetscErrorCode cont_border(ms_shell *s, Mat P) {
  int n = s->nsys, ip = s->cpar;
  double p = s->par[ip], del = 1e-6 * fmax(fabs(p), s->clen);
  double *Rpm[2] = {s->Rp, s->Rp + s->ndof}, *xp = s->Rp + 2 * s->ndof;
  double *Cpm[2] = {s->Cp, s->Cp + s->nu};
  for (int sg = 0; sg < 2; sg++) {
    cont_setp(s, sg ? p - del : p + del);
    memcpy(xp, s->xs, (size_t)s->ndof * sizeof(double));
    ms__apply_fixes(s, xp);
    int bad = ms__assemble(s, xp, s->Us, Rpm[sg], Cpm[sg], NULL, NULL, NULL,
                           NULL);
    if (bad) {
      cont_setp(s, p);
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_USER, "%s", s->msg);
    }
  }
  cont_setp(s, p);
  /* the column into cz (scratch), reduced */
  double *col = s->cz;
  for (int k = 0; k < s->nfree; k++)
    col[k] = 0;
  for (int d = 0; d < s->ndof; d++)
    if (s->free_of[d] >= 0)
      col[s->free_of[d]] += (Rpm[0][d] - Rpm[1][d]) / (2 * del);
  for (int k = 0; k < s->nu; k++)
    col[s->nfree + k] = (Cpm[0][k] - Cpm[1][k]) / (2 * del);
  PetscInt cj = n - 1;
  for (PetscInt i = s->rlo; i < s->rhi && i < n - 1; i++)
    PetscCall(MatSetValues(P, 1, &i, 1, &cj, &col[i], ADD_VALUES));
  if (s->rhi == n) /* the last rank: the arclength row, every column */
    PetscCall(MatSetValues(P, 1, &cj, n, s->cidx, s->ct, ADD_VALUES));
  return 0;
}

static PetscErrorCode form_j(SNES snes, Vec xv, Mat A, Mat P, void *ctx) {
  (void)snes;
  (void)A;
  ms_shell *s = ctx;
  PetscCall(gather(s, xv));
  PetscCall(MatZeroEntries(P));
  ms_sink sk = {P, NULL};
  if (ms__assemble(s, s->xs, s->Us, NULL, NULL, &sk, NULL, NULL, NULL))
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_USER, "%s", s->msg);
  if (s->cont_on)
    PetscCall(cont_border(s, P));
  PetscCall(MatAssemblyBegin(P, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(P, MAT_FINAL_ASSEMBLY));
  return 0;
}

/* SNES's default test, plus: a Newton step that lowers the residual by
 * less than half once it is below 1e-5 of ms_solve's first residual is
 * at the rounding floor (which the kernels' large intermediate terms put
 * above the estimate of ms_solve: the tube's sits at 1e-9 of forces of
 * order 1), so the solve has converged; without this every reference
 * update spent ~10 iterations creeping along the floor. */
static PetscErrorCode conv_test(SNES snes, PetscInt it, PetscReal xn,
                                PetscReal sn, PetscReal fn,
                                SNESConvergedReason *why, void *ctx) {
  ms_shell *s = ctx;
  PetscCall(SNESConvergedDefault(snes, it, xn, sn, fn, why, NULL));
  if (*why == SNES_CONVERGED_ITERATING && it > 0 && fn > 0.5 * s->fprev &&
      fn < 1e-5 * s->fstart)
    *why = SNES_CONVERGED_FNORM_ABS;
  s->fprev = fn;
  return 0;
}

int ms__petsc_setup(ms_shell *s) {
  if (s->petsc_ready)
    return 0;
  PetscBool init = PETSC_FALSE;
  PetscInitialized(&init);
  if (!init)
    return ms__fail(s, "PETSc is not initialized: call PetscInitialize "
                    "before ms_solve");
  int p = s->p, n = s->nfree + s->nu + (s->cont_on ? 1 : 0);
  PetscMPIInt rank, size;
  CHK(MPI_Comm_rank(PETSC_COMM_WORLD, &rank));
  CHK(MPI_Comm_size(PETSC_COMM_WORLD, &size));
  s->rank = rank;
  s->size = size;
  if (rank != 0) /* messages: rank 0's */
    s->opt.verbose = 0;
  /* this rank's rows: a contiguous range of the free components; the
   * border rows (nfree ..) are the last rank's */
  s->rlo = (PetscInt)((long long)s->nfree * rank / size);
  s->rhi = rank == size - 1 ? n : (PetscInt)((long long)s->nfree * (rank + 1) / size);
  PetscInt nl = s->rhi - s->rlo;
  PetscInt *nnz = NULL, *dnz = NULL, *onz = NULL;
  CHK(PetscCalloc1(n > 0 ? n : 1, &nnz));
  CHK(PetscCalloc1(nl > 0 ? nl : 1, &dnz));
  CHK(PetscCalloc1(nl > 0 ? nl : 1, &onz));
  int nu = 2 * p + 1 < s->nc[0] ? 2 * p + 1 : s->nc[0];
  for (int d = 0; d < s->ndof; d++) {
    if (s->free_of[d] < 0)
      continue;
    int j = (d / 3) / s->nc[0];
    /* a tie (slope) merges rows 0 and 1: one more row each way */
    int lo = j - p - 1 < 0 ? 0 : j - p - 1,
        hi = j + p + 1 >= s->nc[1] ? s->nc[1] - 1 : j + p + 1;
    int cnt = 3 * nu * (hi - lo + 1) + s->nu + (s->cont_on ? 1 : 0);
    if (cnt > nnz[s->free_of[d]])
      nnz[s->free_of[d]] = cnt;
  }
  /* a condition's row: its ring's two rows of elements, and the unknowns */
  for (int k = 0; k < s->nu; k++)
    nnz[s->nfree + k] = 3 * s->nc[0] * (2 * p + 2) + s->nu + (s->cont_on ? 1 : 0);
  if (s->cont_on) /* the arclength row: every column */
    nnz[n - 1] = n;
  /* the diagonal block's and the off-diagonal's share, bounded */
  for (PetscInt i = 0; i < nl; i++) {
    PetscInt c = nnz[s->rlo + i];
    dnz[i] = c < nl ? c : nl;
    onz[i] = c < n - nl ? c : n - nl;
  }
  CHK(MatCreate(PETSC_COMM_WORLD, &s->A));
  CHK(MatSetSizes(s->A, nl, nl, n, n));
  CHK(MatSetType(s->A, MATAIJ));
  CHK(MatSeqAIJSetPreallocation(s->A, 0, nnz));
  CHK(MatMPIAIJSetPreallocation(s->A, 0, dnz, 0, onz));
  CHK(PetscFree(nnz));
  CHK(PetscFree(dnz));
  CHK(PetscFree(onz));
  /* a pressure load, an edge traction, a condition or the continuation's
   * border makes the tangent non-symmetric */
  CHK(MatSetOption(s->A, MAT_SYMMETRIC,
                   s->prob->load || s->prob->n_traction || s->nu || s->cont_on
                       ? PETSC_FALSE
                       : PETSC_TRUE));
  CHK(MatSetOption(s->A, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_FALSE));
  CHK(VecCreate(PETSC_COMM_WORLD, &s->xv));
  CHK(VecSetSizes(s->xv, nl, n));
  CHK(VecSetType(s->xv, VECSTANDARD)); /* VECSEQ on one rank */
  CHK(VecDuplicate(s->xv, &s->rv));
  CHK(VecScatterCreateToAll(s->xv, &s->sc, &s->xall));
  if (s->cont_on) {
    CHK(VecDuplicate(s->xv, &s->cb));
    CHK(VecDuplicate(s->xv, &s->ctv));
  }
  CHK(SNESCreate(PETSC_COMM_WORLD, &s->snes));
  CHK(SNESSetType(s->snes, SNESNEWTONLS));
  CHK(SNESSetFunction(s->snes, s->rv, form_f, s));
  CHK(SNESSetJacobian(s->snes, s->A, s->A, form_j, s));
  CHK(SNESSetConvergenceTest(s->snes, conv_test, s, NULL));
  KSP ksp;
  PC pc;
  CHK(SNESGetKSP(s->snes, &ksp));
  CHK(KSPSetType(ksp, KSPPREONLY));
  CHK(KSPGetPC(ksp, &pc));
  CHK(PCSetType(pc, PCLU));
  CHK(PCFactorSetMatSolverType(pc, MATSOLVERMUMPS));
  double rtol = s->opt.rtol > 0 ? s->opt.rtol : 1e-12;
  int maxit = s->opt.max_it > 0 ? s->opt.max_it : 50;
  CHK(SNESSetTolerances(s->snes, 0.0, rtol, 1e-14, maxit, 100000));
  CHK(SNESSetFromOptions(s->snes));
  s->petsc_ready = 1;
  return 0;
}

static void cont_free(ms_shell *s);

void ms__petsc_free(ms_shell *s) {
  cont_free(s);
  if (!s->petsc_ready)
    return;
  SNESDestroy(&s->snes);
  MatDestroy(&s->A);
  VecDestroy(&s->xv);
  VecDestroy(&s->rv);
  VecScatterDestroy(&s->sc);
  VecDestroy(&s->xall);
  VecDestroy(&s->cb);
  VecDestroy(&s->ctv);
  s->petsc_ready = 0;
}

/* the continuation's arrays (ms_destroy calls ms__petsc_free, which
 * calls this when the shell is destroyed: cont_free below) */
static void cont_free(ms_shell *s) {
  free(s->ct);
  free(s->za);
  free(s->cw);
  free(s->cz);
  free(s->Rp);
  free(s->Cp);
  free(s->cidx);
  s->ct = s->za = s->cw = s->cz = s->Rp = s->Cp = NULL;
  s->cidx = NULL;
}

static int newton(ms_shell *s, int *its) {
  PetscScalar *xa;
  PetscInt lo = s->rlo, hi = s->rhi;
  CHK(VecGetArray(s->xv, &xa));
  for (int d = 0; d < s->ndof; d++) {
    int i = s->free_of[d];
    if (i >= lo && i < hi)
      xa[i - lo] = s->x[d];
  }
  for (int k = 0; k < s->nu; k++)
    if (s->nfree + k >= lo && s->nfree + k < hi)
      xa[s->nfree + k - lo] = s->U[k];
  if (s->cont_on && s->nsys - 1 >= lo && s->nsys - 1 < hi)
    xa[s->nsys - 1 - lo] = s->par[s->cpar];
  CHK(VecRestoreArray(s->xv, &xa));
  PetscErrorCode ierr = SNESSolve(s->snes, NULL, s->xv);
  if (ierr)
    return s->msg[0] ? 1 : ms__fail(s, "SNESSolve failed (PETSc error %d)",
                                    (int)ierr);
  SNESConvergedReason why;
  PetscInt it;
  PetscReal fn;
  CHK(SNESGetConvergedReason(s->snes, &why));
  CHK(SNESGetIterationNumber(s->snes, &it));
  CHK(SNESGetFunctionNorm(s->snes, &fn));
  *its += (int)it;
  /* a line search that cannot lower a residual within 1000 times the
   * tolerance is at the rounding floor (stiff penalties put it above the
   * floor estimate of ms_solve): converged */
  PetscReal atol, rtol_, stol;
  PetscInt maxit, maxf;
  CHK(SNESGetTolerances(s->snes, &atol, &rtol_, &stol, &maxit, &maxf));
  if (why == SNES_DIVERGED_LINE_SEARCH && fn <= 1e3 * atol)
    why = SNES_CONVERGED_FNORM_ABS;
  if (why < 0)
    return ms__fail(s, "Newton did not converge: %s after %d iterations, "
                    "residual norm %.3e (energy at spec line %d)",
                    SNESConvergedReasons[why], (int)it, (double)fn,
                    s->prob->energy_line);
  const PetscScalar *xr;
  CHK(VecScatterBegin(s->sc, s->xv, s->xall, INSERT_VALUES, SCATTER_FORWARD));
  CHK(VecScatterEnd(s->sc, s->xv, s->xall, INSERT_VALUES, SCATTER_FORWARD));
  CHK(VecGetArrayRead(s->xall, &xr));
  expand(s, xr, s->x, s->U);
  CHK(VecRestoreArrayRead(s->xall, &xr));
  return 0;
}

/* The outer loop's Newton solves reuse the tangent's factorization
 * (SNES's Jacobian lag -1, persisting across solves and across ms_solve
 * calls): between reference updates, and between sweep steps, the
 * tangent changes little, and a chord iteration costs a residual and a
 * back substitution instead of an assembly and a MUMPS factorization.
 * A solve with the kept factorization is allowed LAG_MAXIT iterations;
 * if it fails it is repeated from the same start by full Newton (lag 1,
 * whose last tangent is then kept: lag -1), and one that needed more
 * than LAG_SLOW iterations makes the next solve start with a new
 * factorization (lag -2: one at the first iteration, then kept).  A
 * factorization exists when the lag is -1 (only set after a full-Newton
 * solve that computed one). */
enum { LAG_MAXIT = 12, LAG_SLOW = 6 };

static int outer_newton(ms_shell *s, int *fresh, int *its, int *nfac) {
  if (s->opt.lag_off) {
    int before = *its, fail = newton(s, its);
    *nfac += *its - before; /* one an iteration */
    return fail;
  }
  PetscInt lag;
  CHK(SNESGetLagJacobian(s->snes, &lag));
  if (*fresh < 2 && lag == -1) {
    /* the kept factorization, or (fresh 1) one new at the first
     * iteration, then kept */
    PetscReal atol, rtol, stol;
    PetscInt maxit, maxf;
    CHK(SNESGetTolerances(s->snes, &atol, &rtol, &stol, &maxit, &maxf));
    CHK(SNESSetTolerances(s->snes, atol, rtol, stol,
                          maxit < LAG_MAXIT ? maxit : LAG_MAXIT, maxf));
    if (*fresh)
      CHK(SNESSetLagJacobian(s->snes, -2));
    int before = *its, fail = newton(s, its);
    CHK(SNESSetTolerances(s->snes, atol, rtol, stol, maxit, maxf));
    CHK(SNESGetLagJacobian(s->snes, &lag));
    if (*fresh && lag == -1 && *its > before)
      (*nfac)++;
    if (!fail) {
      *fresh = *its - before > LAG_SLOW;
      return 0;
    }
    s->msg[0] = 0; /* again by full Newton */
  }
  /* full Newton (a new tangent every iteration), then keep the last */
  CHK(SNESSetLagJacobian(s->snes, 1));
  int before = *its, fail = newton(s, its);
  *nfac += *its - before;
  if (*its > before)
    CHK(SNESSetLagJacobian(s->snes, -1));
  *fresh = 0;
  return fail;
}

/* Anderson mixing of the reference updates (type II, Walker & Ni 2011):
 * the update X <- x is the fixed-point map G(X) = x(X), which converges
 * linearly (by about 1/3 an update on the tubes); the next reference is
 * G(X_k) - dG gamma, gamma the least-squares fit of the last m changes
 * dF of f = G(X) - X to f_k (normal equations, m <= 4, Cholesky with a
 * relative shift).  With the area constraint the iterate is the pair
 * (X, q), the reference and the element multipliers (q scaled by
 * QMIX_WEIGHT size / k, so that its step k mean(J0 - 1) weighs as a
 * displacement of QMIX_WEIGHT times the area error times the size): the
 * joint update of the two, each plain, has an unstable mode on finer
 * meshes (a growth of 2.7 to 7 an update: the cap on 12 x 28 at rest, on
 * 16 x 32 at 12 nm, in 2 nm steps on 12 x 24 at 18 nm), which the mixing
 * of both together removes, and the history is then kept when |f| grows
 * (resetting it there, the plain update, is what let the mode grow;
 * docs/shell.md, "The outer loop's drift").  The weight keeps the
 * reference's tangential slide, neutral and much the larger part of f
 * near convergence, from ruling the fit: with 10 the default cap run's
 * 8 nm step stalls at an area error of 1e-8, with 100 or 1000 it
 * converges in 10 solves.  Without the constraint the
 * iterate is X, and a mixed step whose |f| grew resets the history.
 * n: the iterate's length; cur: the iterate, overwritten by the next;
 * G: the map's value at it; hist: [2 m n] dF then dG, fk, gk: [n] the
 * last f and G; returns the number of stored differences. */
enum { MIX_MAX = 4 };

#define INNER_LOOSE 1e-3 /* an early update's relative Newton tolerance */
#define LOOSE_GAP 1e3    /* early: max |x - X| above LOOSE_GAP * tol */
#define QMIX_WEIGHT 100.0 /* the multipliers' weight in the joint mixing */

static int anderson(int n, int m, int nh, double *hist, double *fk,
                    double *gk, bool reset, double *cur, const double *G) {
  double *dF = hist, *dG = hist + (size_t)m * n;
  /* the newest difference goes to slot (nh mod m), oldest dropped */
  if (reset)
    nh = 0;
  else if (nh >= 0) {
    int slot = nh % m;
    for (int d = 0; d < n; d++) {
      double f = G[d] - cur[d];
      dF[(size_t)slot * n + d] = f - fk[d];
      dG[(size_t)slot * n + d] = G[d] - gk[d];
    }
    nh++;
  } else
    nh = 0;
  for (int d = 0; d < n; d++) {
    fk[d] = G[d] - cur[d];
    gk[d] = G[d];
  }
  int k = nh < m ? nh : m;
  double M[MIX_MAX * MIX_MAX], b[MIX_MAX], gam[MIX_MAX];
  for (int a = 0; a < k; a++) {
    b[a] = 0;
    for (int d = 0; d < n; d++)
      b[a] += dF[(size_t)a * n + d] * fk[d];
    for (int c = 0; c <= a; c++) {
      double v = 0;
      for (int d = 0; d < n; d++)
        v += dF[(size_t)a * n + d] * dF[(size_t)c * n + d];
      M[a * k + c] = M[c * k + a] = v;
    }
  }
  double tr = 0;
  for (int a = 0; a < k; a++)
    tr += M[a * k + a];
  for (int a = 0; a < k; a++)
    M[a * k + a] += 1e-12 * tr;
  /* Cholesky, in place (lower) */
  bool ok = k > 0;
  for (int a = 0; ok && a < k; a++) {
    for (int c = 0; c <= a; c++) {
      double v = M[a * k + c];
      for (int e = 0; e < c; e++)
        v -= M[a * k + e] * M[c * k + e];
      if (c == a) {
        if (!(v > 0)) {
          ok = false;
          break;
        }
        M[a * k + a] = sqrt(v);
      } else
        M[a * k + c] = v / M[c * k + c];
    }
  }
  memcpy(cur, G, (size_t)n * sizeof(double));
  if (!ok)
    return nh;
  for (int a = 0; a < k; a++) {
    double v = b[a];
    for (int e = 0; e < a; e++)
      v -= M[a * k + e] * gam[e];
    gam[a] = v / M[a * k + a];
  }
  for (int a = k - 1; a >= 0; a--) {
    double v = gam[a];
    for (int e = a + 1; e < k; e++)
      v -= M[e * k + a] * gam[e];
    gam[a] = v / M[a * k + a];
  }
  for (int a = 0; a < k; a++)
    for (int d = 0; d < n; d++)
      cur[d] -= gam[a] * dG[(size_t)a * n + d];
  return nh;
}

/* the outer loop's convergence test and diagnostic
 * (ms_options.update_diag, printed with verbose): the step f = x - X of each control point
 * split into its part along the control net's normal at x (the cross
 * product of the net's central differences around, periodic, and along,
 * one-sided at the ends) and the rest, the tangential slide; nmax, tmax:
 * their maxima, nrms, trms: their root mean squares */
static void step_split(const ms_shell *s, double *nmax, double *tmax,
                       double *nrms, double *trms) {
  int n0 = s->nc[0], n1 = s->nc[1];
  double a = 0, b = 0, sa = 0, sb = 0;
  for (int j = 0; j < n1; j++)
    for (int i = 0; i < n0; i++) {
      const double *x = s->x;
      int ip = (i + 1) % n0, im = (i + n0 - 1) % n0;
      int jp = j + 1 < n1 ? j + 1 : j, jm = j > 0 ? j - 1 : j;
      double tu[3], tv[3], nv[3], f[3];
      for (int c = 0; c < 3; c++) {
        tu[c] = x[3 * (j * n0 + ip) + c] - x[3 * (j * n0 + im) + c];
        tv[c] = x[3 * (jp * n0 + i) + c] - x[3 * (jm * n0 + i) + c];
        f[c] = x[3 * (j * n0 + i) + c] - s->X[3 * (j * n0 + i) + c];
      }
      nv[0] = tu[1] * tv[2] - tu[2] * tv[1];
      nv[1] = tu[2] * tv[0] - tu[0] * tv[2];
      nv[2] = tu[0] * tv[1] - tu[1] * tv[0];
      double nn = sqrt(nv[0] * nv[0] + nv[1] * nv[1] + nv[2] * nv[2]);
      double fn = nn > 0 ? (f[0] * nv[0] + f[1] * nv[1] + f[2] * nv[2]) / nn : 0;
      double ff = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
      double ft2 = fmax(ff - fn * fn, 0);
      a = fmax(a, fabs(fn));
      b = fmax(b, sqrt(ft2));
      sa += fn * fn;
      sb += ft2;
    }
  *nmax = a;
  *tmax = b;
  *nrms = sqrt(sa / (n0 * n1));
  *trms = sqrt(sb / (n0 * n1));
}

int ms_solve(ms_shell *s, int *newton_its) {
  int its = 0, nfac = 0, rc = 1;
  double *work = NULL;
  s->msg[0] = 0;
  if (ms__petsc_setup(s))
    return 1;
  double size = 0;
  for (int d = 0; d < s->ndof; d++)
    size = fmax(size, fabs(s->X0[d]));
  double tol = (s->opt.update_tol > 0 ? s->opt.update_tol : 1e-9) * size;
  ms__apply_fixes(s, s->x);
  /* the absolute tolerance: rtol times the residual at the start, for
   * every reference update (their starts are ever closer to the root),
   * but not below the rounding floor: 1e-13 times the size of the terms
   * that the residual sums (their root sum of squares, s->rabs) */
  double rtol = s->opt.rtol > 0 ? s->opt.rtol : 1e-12, r0 = 0;
  if (ms__assemble(s, s->x, s->U, s->R, s->C, NULL, NULL, NULL, NULL))
    return 1;
  double *rf = s->xs; /* the reduced residual, in scratch */
  for (int k = 0; k < s->nfree; k++)
    rf[k] = 0;
  for (int d = 0; d < s->ndof; d++)
    if (s->free_of[d] >= 0)
      rf[s->free_of[d]] += s->R[d];
  for (int k = 0; k < s->nfree; k++)
    r0 += rf[k] * rf[k];
  for (int k = 0; k < s->nu; k++)
    r0 += s->C[k] * s->C[k];
  if (s->cont_on) {
    ms__cont_pack(s, s->cz);
    double cr = cont_rowres(s, s->cz);
    r0 += cr * cr;
  }
  s->fstart = sqrt(r0);
  CHK(SNESSetTolerances(s->snes, fmax(rtol * sqrt(r0), 1e-13 * s->rabs), rtol, 1e-14,
                        s->opt.max_it > 0 ? s->opt.max_it : 50, 100000));
  CHK(SNESSetFromOptions(s->snes));
  if (!s->opt.lag_off)
    CHK(SNESSetLagJacobianPersists(s->snes, PETSC_TRUE));
  int m = s->opt.mix_depth < 0 ? 0 : s->opt.mix_depth ? s->opt.mix_depth : 3;
  if (m > MIX_MAX)
    m = MIX_MAX;
  /* with the area constraint the multipliers are mixed with the
   * reference (joint mixing, above): nm the mixed vector's length, qsc
   * the multipliers' scale in it */
  int nqal = s->qal ? s->ne[0] * s->ne[1] : 0;
  int nm = s->ndof + nqal;
  double qsc = nqal && s->alk > 0 ? QMIX_WEIGHT * size / s->alk : 1;
  double *cur = NULL, *Gv = NULL, *qold = NULL;
  if (m > 0 && s->opt.ref_updates > 0) {
    work = malloc(((size_t)(2 * m + 4) * (size_t)nm + (size_t)nqal) * sizeof(double));
    if (!work)
      return ms__fail(s, "out of memory (the reference updates' history)");
    cur = work + (size_t)(2 * m + 2) * nm;
    Gv = cur + nm;
    qold = Gv + nm;
  }
  double jtol = s->opt.area_tol > 0 ? s->opt.area_tol : 1e-9;
  int fresh = 0, nh = -1, u;
  /* every rank assembles (collective), rank 0 prints (its verbose) */
  bool diag = s->opt.update_diag != 0;
  double Eprev = 0;
  double step = 0, gap = 0, fprev = INFINITY;
  PetscReal atol, rtol_s, stol;
  PetscInt maxit, maxf;
  CHK(SNESGetTolerances(s->snes, &atol, &rtol_s, &stol, &maxit, &maxf));
  for (u = 0;; u++) {
    /* inexact outer iterations: while the gap (max |x - X|, or with
     * the area constraint the smaller of it and its normal part, as in
     * the convergence test below) is far above its tolerance a solve
     * needs only INNER_LOOSE of its first residual (its error, about
     * that fraction of its change of x, is far below the next gap); the
     * solves that end the loop are tight */
    bool loose = s->opt.ref_updates > 0 && (u == 0 || gap > LOOSE_GAP * tol);
    CHK(SNESSetTolerances(s->snes, atol, loose ? fmax(rtol_s, INNER_LOOSE) : rtol_s,
                          stol, maxit, maxf));
    int fail = outer_newton(s, &fresh, &its, &nfac);
    CHK(SNESSetTolerances(s->snes, atol, rtol_s, stol, maxit, maxf));
    if (fail)
      goto done;
    step = 0;
    double fnorm = 0;
    for (int d = 0; d < s->ndof; d++) {
      double f = s->x[d] - s->X[d];
      step = fmax(step, fabs(f));
      fnorm += f * f;
    }
    /* the incompressibility's multipliers, q += k (J0 - 1), in the same
     * outer loop as the reference updates */
    if (qold && nqal)
      memcpy(qold, s->qal, (size_t)nqal * sizeof(double));
    ms__al_update(s);
    if (qold)
      for (int e = 0; e < nqal; e++) {
        double f = (s->qal[e] - qold[e]) * qsc;
        fnorm += f * f;
      }
    bool area_ok = !s->qal || s->jerr <= jtol;
    /* converged: the step below its tolerance, or, with the area
     * constraint (J0 against the original reference), its part along the
     * surface's normal: what is left then is a slide of the reference
     * along the surface that keeps the area distribution, a
     * reparametrization that neither the energy nor the constraint sees
     * (docs/shell.md, "The outer loop's drift"; without the constraint
     * the slide is a slow flow of the discrete energy, and the test is
     * max |x - X|) */
    double nstep, tstep, nrms_, trms_;
    step_split(s, &nstep, &tstep, &nrms_, &trms_);
    bool step_ok = step <= tol || (s->qal && nstep <= tol);
    gap = s->qal ? fmin(step, nstep) : step; /* the next solve's gap */
    if (s->opt.verbose && s->qal)
      fprintf(stderr, "memshell: solve %d: %d Newton iterations so far, "
              "%d factorizations, max |x - X| = %.3e, max |J0 - 1| = %.3e\n",
              u, its, nfac, step, s->jerr);
    else if (s->opt.verbose)
      fprintf(stderr, "memshell: solve %d: %d Newton iterations so far, "
              "%d factorizations, max |x - X| = %.3e\n", u, its, nfac, step);
    if (diag) {
      double E = 0;
      if (ms__assemble(s, s->x, s->U, NULL, NULL, NULL, &E, NULL, NULL))
        goto done;
      if (s->opt.verbose)
        fprintf(stderr, "memshell: diag %d: normal max %.3e rms %.3e, "
                "tangential max %.3e rms %.3e, E %.12e dE %.3e\n", u,
                nstep, nrms_, tstep, trms_, E, E - Eprev);
      Eprev = E;
    }
    if (step_ok && area_ok && !loose)
      break;
    if (u >= s->opt.ref_updates && !(step_ok && area_ok)) {
      if (s->opt.updates_fixed)
        break;
      if (s->qal && !area_ok)
        ms__fail(s, "the outer loop did not converge in %d reference "
                 "updates: max |x - X| = %.3e (tolerance %.3e), area error "
                 "max |mean(J0 - 1)| = %.3e (tolerance %.1e); raise "
                 "--updates", s->opt.ref_updates, step, tol, s->jerr, jtol);
      else
        ms__fail(s, "the outer loop did not converge in %d reference "
                 "updates: max |x - X| = %.3e (tolerance %.3e); raise "
                 "--updates", s->opt.ref_updates, step, tol);
      goto done;
    }
    if (work) {
      memcpy(cur, s->X, (size_t)s->ndof * sizeof(double));
      memcpy(Gv, s->x, (size_t)s->ndof * sizeof(double));
      for (int e = 0; e < nqal; e++) {
        cur[s->ndof + e] = qold[e] * qsc;
        Gv[s->ndof + e] = s->qal[e] * qsc;
      }
      nh = anderson(nm, m, nh, work + 2 * (size_t)nm, work, work + nm,
                    !nqal && fnorm > fprev, cur, Gv);
      memcpy(s->X, cur, (size_t)s->ndof * sizeof(double));
      for (int e = 0; e < nqal; e++)
        s->qal[e] = cur[s->ndof + e] / qsc;
      fprev = fnorm;
    } else
      memcpy(s->X, s->x, (size_t)s->ndof * sizeof(double));
  }
  rc = 0;
  if (s->opt.verbose)
    fprintf(stderr, "memshell: converged: %d solves, %d Newton iterations, "
            "%d factorizations\n", u + 1, its, nfac);
done:
  free(work);
  if (newton_its)
    *newton_its = its;
  return rc;
}

/* ---- pseudo-arclength continuation (main.c's driver, docs/shell.md
 * "Continuation"): Keller's bordered system as in the axisymmetric
 * runtime (runtime/src/cont.c), on the same PETSc objects: the parameter
 * is the last unknown, its column dF/dp comes from central differences
 * (cont_border), the last row is the arclength condition; SNES, the
 * kept factorization, the reference updates and MPI work on it as on
 * the plain system.  The scaled norm, in the parameter's units:
 * ||dz||^2 = L^2 (mean_i (dx_i / S)^2 + sum_k (dU_k / max(1, |U_k|))^2)
 * + dp^2, S = max(1, max |X0|) (the surface's size), L = |TO - FROM|. */

int ms__cont_dim(const ms_shell *s) { return s->nsys; }

static void cont_weights(ms_shell *s) {
  double S = 1;
  for (int d = 0; d < s->ndof; d++)
    S = fmax(S, fabs(s->X0[d]));
  double L2 = s->clen * s->clen;
  for (int i = 0; i < s->nfree; i++)
    s->cw[i] = L2 / ((double)s->nfree * S * S);
  for (int k = 0; k < s->nu; k++)
    s->cw[s->nfree + k] = L2 / fmax(1, s->U[k] * s->U[k]);
  s->cw[s->nsys - 1] = 1;
}

int ms__cont_begin(ms_shell *s, int ip, double len) {
  if (ip < 0 || ip >= s->prob->n_param || !(len > 0))
    return ms__fail(s, "continuation: parameter index %d, interval %g", ip, len);
  ms__petsc_free(s);
  s->cont_on = 1;
  s->cpar = ip;
  s->clen = len;
  s->nsys = s->nfree + s->nu + 1;
  size_t n = (size_t)s->nsys;
  s->ct = calloc(n, sizeof(double));
  s->za = calloc(n, sizeof(double));
  s->cw = calloc(n, sizeof(double));
  s->cz = calloc(n, sizeof(double));
  s->Rp = calloc(3 * (size_t)s->ndof, sizeof(double));
  s->Cp = calloc(2 * (size_t)s->nu + 1, sizeof(double));
  s->cidx = calloc(n, sizeof(PetscInt));
  if (!s->ct || !s->za || !s->cw || !s->cz || !s->Rp || !s->Cp || !s->cidx) {
    cont_free(s);
    s->cont_on = 0;
    return ms__fail(s, "out of memory (the continuation's border)");
  }
  for (size_t i = 0; i < n; i++)
    s->cidx[i] = (PetscInt)i;
  /* the row until the first predictor: p fixed at its value */
  ms__cont_pack(s, s->za);
  s->ct[n - 1] = 1;
  s->cds = 0;
  cont_weights(s);
  if (ms__petsc_setup(s))
    return 1;
  return 0;
}

void ms__cont_pack(ms_shell *s, double *z) {
  for (int d = 0; d < s->ndof; d++)
    if (s->free_of[d] >= 0)
      z[s->free_of[d]] = s->x[d];
  for (int k = 0; k < s->nu; k++)
    z[s->nfree + k] = s->U[k];
  z[s->nsys - 1] = s->par[s->cpar];
}

void ms__cont_unpack(ms_shell *s, const double *z) {
  for (int d = 0; d < s->ndof; d++)
    if (s->free_of[d] >= 0)
      s->x[d] = z[s->free_of[d]];
  cont_setp(s, z[s->nsys - 1]);
  ms__apply_fixes(s, s->x);
  for (int k = 0; k < s->nu; k++)
    s->U[k] = z[s->nfree + k];
}

double ms__cont_dot(const ms_shell *s, const double *a, const double *b) {
  double v = 0;
  for (int i = 0; i < s->nsys; i++)
    v += s->cw[i] * a[i] * b[i];
  return v;
}

/* the arclength row's entries in the assembled matrix, set to ct (the
 * rest of the matrix unchanged; collective) */
static int cont_set_row(ms_shell *s) {
  PetscInt r = s->nsys - 1;
  if (s->rhi == s->nsys)
    CHK(MatSetValues(s->A, 1, &r, s->nsys, s->cidx, s->ct, INSERT_VALUES));
  CHK(MatAssemblyBegin(s->A, MAT_FINAL_ASSEMBLY));
  CHK(MatAssemblyEnd(s->A, MAT_FINAL_ASSEMBLY));
  return 0;
}

/* the state z (reduced, whole) into the distributed xv */
static int cont_to_xv(ms_shell *s, const double *z, Vec v) {
  PetscScalar *a;
  CHK(VecGetArray(v, &a));
  for (PetscInt i = s->rlo; i < s->rhi; i++)
    a[i - s->rlo] = z[i];
  CHK(VecRestoreArray(v, &a));
  return 0;
}

int ms__cont_tangent(ms_shell *s, const double *tprev, double *t) {
  int n = s->nsys;
  cont_weights(s);
  /* the row W tprev (e_p without one), at the current state */
  for (int i = 0; i < n; i++)
    s->ct[i] = tprev ? s->cw[i] * tprev[i] : (i == n - 1);
  ms__cont_pack(s, s->za);
  s->cds = 0;
  double *z = t; /* scratch until the solve */
  ms__cont_pack(s, z);
  if (cont_to_xv(s, z, s->xv))
    return 1;
  CHK(form_j(s->snes, s->xv, s->A, s->A, s));
  KSP ksp;
  CHK(SNESGetKSP(s->snes, &ksp));
  CHK(KSPSetOperators(ksp, s->A, s->A));
  CHK(VecSet(s->cb, 0));
  if (s->rhi == n)
    CHK(VecSetValue(s->cb, n - 1, 1.0, INSERT_VALUES));
  CHK(VecAssemblyBegin(s->cb));
  CHK(VecAssemblyEnd(s->cb));
  CHK(KSPSolve(ksp, s->cb, s->ctv));
  KSPConvergedReason why;
  CHK(KSPGetConvergedReason(ksp, &why));
  if (why < 0)
    return ms__fail(s, "the tangent's linear solve failed (%s): the "
                    "bordered matrix is singular", KSPConvergedReasons[why]);
  const PetscScalar *ta;
  CHK(VecScatterBegin(s->sc, s->ctv, s->xall, INSERT_VALUES, SCATTER_FORWARD));
  CHK(VecScatterEnd(s->sc, s->ctv, s->xall, INSERT_VALUES, SCATTER_FORWARD));
  CHK(VecGetArrayRead(s->xall, &ta));
  for (int i = 0; i < n; i++)
    t[i] = ta[i];
  CHK(VecRestoreArrayRead(s->xall, &ta));
  double nrm = sqrt(ms__cont_dot(s, t, t));
  if (!(nrm > 0) || !isfinite(nrm))
    return ms__fail(s, "the tangent is not finite (norm %g)", nrm);
  for (int i = 0; i < n; i++)
    t[i] /= nrm;
  return 0;
}

void ms__cont_predict(ms_shell *s, const double *za, const double *ta,
                      double ds) {
  int n = s->nsys;
  for (int i = 0; i < n; i++) {
    s->ct[i] = s->cw[i] * ta[i];
    s->za[i] = za[i];
    s->cz[i] = za[i] + ds * ta[i];
  }
  s->cds = ds * ms__cont_dot(s, ta, ta);
  ms__cont_unpack(s, s->cz);
}

int ms__cont_correct(ms_shell *s, const double *za, const double *ta,
                     double ds, int *its) {
  ms__cont_predict(s, za, ta, ds);
  /* a kept factorization must see the new row */
  if (s->petsc_ready && cont_set_row(s))
    return 1;
  return ms_solve(s, its);
}
