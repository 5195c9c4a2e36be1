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
 * otherwise (docs/shell.md).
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
 * updates, which ends when both have converged.
 */
#include "shell_int.h"

#include <math.h>
#include <stdbool.h>
#include <string.h>

#define CHK(call)                                                              \
  do {                                                                         \
    PetscErrorCode ierr_ = (call);                                             \
    if (ierr_)                                                                 \
      return ms__fail(s, "PETSc error %d in %s", (int)ierr_, #call);           \
  } while (0)

static void expand(ms_shell *s, const PetscScalar *xf, double *x, double *U) {
  /* xf: the whole vector (s->xall, gathered) */
  for (int d = 0; d < s->ndof; d++)
    if (s->free_of[d] >= 0)
      x[d] = xf[s->free_of[d]];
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
  PetscCall(VecRestoreArray(fv, &fa));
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
  int p = s->p, n = s->nfree + s->nu;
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
    int cnt = 3 * nu * (hi - lo + 1) + s->nu;
    if (cnt > nnz[s->free_of[d]])
      nnz[s->free_of[d]] = cnt;
  }
  /* a condition's row: its ring's two rows of elements, and the unknowns */
  for (int k = 0; k < s->nu; k++)
    nnz[s->nfree + k] = 3 * s->nc[0] * (2 * p + 2) + s->nu;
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
  /* a pressure load or a condition makes the tangent non-symmetric */
  CHK(MatSetOption(s->A, MAT_SYMMETRIC,
                   s->prob->load || s->nu ? PETSC_FALSE : PETSC_TRUE));
  CHK(MatSetOption(s->A, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_FALSE));
  CHK(VecCreate(PETSC_COMM_WORLD, &s->xv));
  CHK(VecSetSizes(s->xv, nl, n));
  CHK(VecSetType(s->xv, VECSTANDARD)); /* VECSEQ on one rank */
  CHK(VecDuplicate(s->xv, &s->rv));
  CHK(VecScatterCreateToAll(s->xv, &s->sc, &s->xall));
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

void ms__petsc_free(ms_shell *s) {
  if (!s->petsc_ready)
    return;
  SNESDestroy(&s->snes);
  MatDestroy(&s->A);
  VecDestroy(&s->xv);
  VecDestroy(&s->rv);
  VecScatterDestroy(&s->sc);
  VecDestroy(&s->xall);
  s->petsc_ready = 0;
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

int ms_solve(ms_shell *s, int *newton_its) {
  int its = 0;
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
  s->fstart = sqrt(r0);
  CHK(SNESSetTolerances(s->snes, fmax(rtol * sqrt(r0), 1e-13 * s->rabs), rtol, 1e-14,
                        s->opt.max_it > 0 ? s->opt.max_it : 50, 100000));
  CHK(SNESSetFromOptions(s->snes));
  double jtol = s->opt.area_tol > 0 ? s->opt.area_tol : 1e-9;
  for (int u = 0;; u++) {
    if (newton(s, &its))
      return 1;
    double step = 0;
    for (int d = 0; d < s->ndof; d++)
      step = fmax(step, fabs(s->x[d] - s->X[d]));
    /* the incompressibility's multipliers, q += k (J0 - 1), in the same
     * outer loop as the reference updates */
    ms__al_update(s);
    bool area_ok = !s->qal || s->jerr <= jtol;
    if (s->opt.verbose)
      fprintf(stderr, "memshell: solve %d: %d Newton iterations so far, "
              "max |x - X| = %.3e%s%.3e\n", u, its, step,
              s->qal ? ", max |J0 - 1| = " : "", s->qal ? s->jerr : 0.0);
    if (step <= tol && area_ok)
      break;
    if (u >= s->opt.ref_updates) {
      if (s->opt.verbose)
        fprintf(stderr, "memshell: note: stopped at the limit of %d reference "
                "updates before max |x - X| <= %.1e%s (raise --updates)\n",
                s->opt.ref_updates, tol,
                s->qal ? " and the area error <= the area tolerance" : "");
      break;
    }
    memcpy(s->X, s->x, (size_t)s->ndof * sizeof(double));
  }
  if (newton_its)
    *newton_its = its;
  return 0;
}
