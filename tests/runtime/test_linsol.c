/*
 * test_linsol.c -- runtime.linsol.*: the structured direct solver
 * (runtime/src/linsol_abd.c) against an independent dense LU with partial
 * pivoting and against KLU.  Usage: test_linsol random | colloc | fallback
 * | alloc.
 *   random    random banded matrices, rows shuffled, with dense border
 *             columns and rows (and again with every row's entries in
 *             descending column order): forward error <= 100 eps cond_1, backward
 *             error <= 100 eps, sign(det) equal to the dense LU's;
 *   colloc    the collocation Jacobians of the test problems (plain and
 *             with the continuation border): the same against dense LU
 *             and KLU (solution and sign of det);
 *   fallback  patterns that do not fit (coupled far-apart rows) and a
 *             singular band block are handed to KLU, with correct answers;
 *   alloc     setups at an unchanged or smaller size allocate nothing;
 *   newton    whole solves with linear_solver = banded and = klu: the same
 *             solution (to 1e-9 of the state scale, far below rtol), the
 *             same mesh and the same sign of det J.
 */
#include "mrt_internal.h"
#include "testutil.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_sparse.h>

static unsigned long long rng = 88172645463325252ull;
static double urand(void) {
  rng ^= rng << 13, rng ^= rng >> 7, rng ^= rng << 17;
  return (double)(rng >> 11) / 9007199254740992.0;
}

/* ---- dense reference: LU with partial pivoting, column-major copy ---- */
typedef struct {
  int n;
  double *a; /* row-major n*n */
  int *piv;
  int sign;
} dense;

static int dense_factor(dense *d) {
  int n = d->n, i, j, c;
  d->sign = 1;
  for (j = 0; j < n; j++) {
    int p = j;
    for (i = j + 1; i < n; i++)
      if (fabs(d->a[(size_t)i * n + j]) > fabs(d->a[(size_t)p * n + j]))
        p = i;
    d->piv[j] = p;
    if (d->a[(size_t)p * n + j] == 0.0)
      return 1;
    if (p != j) {
      for (c = 0; c < n; c++) {
        double t = d->a[(size_t)j * n + c];
        d->a[(size_t)j * n + c] = d->a[(size_t)p * n + c];
        d->a[(size_t)p * n + c] = t;
      }
      d->sign = -d->sign;
    }
    if (d->a[(size_t)j * n + j] < 0)
      d->sign = -d->sign;
    for (i = j + 1; i < n; i++) {
      double l = d->a[(size_t)i * n + j] / d->a[(size_t)j * n + j];
      d->a[(size_t)i * n + j] = l;
      if (l != 0.0)
        for (c = j + 1; c < n; c++)
          d->a[(size_t)i * n + c] -= l * d->a[(size_t)j * n + c];
    }
  }
  return 0;
}

static void dense_solve(const dense *d, double *x) {
  int n = d->n, i, j;
  for (j = 0; j < n; j++) { /* P A = L U: all interchanges first */
    int p = d->piv[j];
    double t = x[j];
    x[j] = x[p];
    x[p] = t;
  }
  for (j = 0; j < n; j++) {
    for (i = j + 1; i < n; i++)
      x[i] -= d->a[(size_t)i * n + j] * x[j];
  }
  for (j = n - 1; j >= 0; j--) {
    double s = x[j];
    for (i = j + 1; i < n; i++)
      s -= d->a[(size_t)j * n + i] * x[i];
    x[j] = s / d->a[(size_t)j * n + j];
  }
}

/* ---- one comparison on a CSR matrix ---- */
typedef struct {
  SUNContext ctx;
  int failures;
} env;

static double norm1_csr(const SUNMatrix M) {
  /* max column sum */
  sunindextype n = SM_ROWS_S(M), i;
  double *cs = calloc((size_t)n, sizeof(double)), best = 0;
  for (i = 0; i < n; i++)
    for (sunindextype q = SM_INDEXPTRS_S(M)[i]; q < SM_INDEXPTRS_S(M)[i + 1]; q++)
      cs[SM_INDEXVALS_S(M)[q]] += fabs(SM_DATA_S(M)[q]);
  for (i = 0; i < n; i++)
    if (cs[i] > best)
      best = cs[i];
  free(cs);
  return best;
}

/* Solve M x = b with the ABD solver (no fallback unless fb), a dense LU
 * and (klu != 0) KLU; check errors and signs.  want_active: 1 the band
 * factors must be used, 2 the fallback.  Returns the failures. */
static int compare(env *E, const char *what, SUNMatrix M, SUNLinearSolver fb,
                   int want_active, int klu) {
  const int n = (int)SM_ROWS_S(M);
  dense d;
  double *b = malloc(sizeof(double) * n), *xd = malloc(sizeof(double) * n);
  double *col = malloc(sizeof(double) * n);
  double anorm = norm1_csr(M), inv1 = 0, ferr = 0, xmax = 0, berr = 0;
  N_Vector vb = N_VNew_Serial(n, E->ctx), vx = N_VNew_Serial(n, E->ctx);
  SUNLinearSolver LS = mrt_abd_new(E->ctx, fb, MRT_ABD_AUTO);
  int i, j, fails = 0, sg, nb = 0, k = 0, kl = 0, ku = 0;
  d.n = n;
  d.a = calloc((size_t)n * n, sizeof(double));
  d.piv = malloc(sizeof(int) * n);
  for (i = 0; i < n; i++)
    for (sunindextype q = SM_INDEXPTRS_S(M)[i]; q < SM_INDEXPTRS_S(M)[i + 1]; q++)
      d.a[(size_t)i * n + SM_INDEXVALS_S(M)[q]] += SM_DATA_S(M)[q];
  if (dense_factor(&d)) {
    printf("%s: the dense LU finds the matrix singular (test bug)\n", what);
    return 1;
  }
  /* cond_1 = |M|_1 |M^-1|_1, the inverse column by column */
  for (j = 0; j < n; j++) {
    double s = 0;
    for (i = 0; i < n; i++)
      col[i] = i == j;
    dense_solve(&d, col);
    for (i = 0; i < n; i++)
      s += fabs(col[i]);
    if (s > inv1)
      inv1 = s;
  }
  for (i = 0; i < n; i++)
    b[i] = xd[i] = 1.0 + sin(3.0 * i + 1.0);
  dense_solve(&d, xd);
  memcpy(N_VGetArrayPointer(vb), b, sizeof(double) * n);
  if (SUNLinSolInitialize(LS) || SUNLinSolSetup(LS, M) ||
      SUNLinSolSolve(LS, M, vx, vb, 0.0)) {
    printf("%s: ABD setup/solve failed (active %d)\n", what,
           mrt_abd_active(LS));
    fails++;
    goto out;
  }
  {
    const double *x = N_VGetArrayPointer(vx);
    const double cond = anorm * inv1;
    double rn = 0, bn = 0;
    for (i = 0; i < n; i++) {
      if (fabs(x[i] - xd[i]) > ferr)
        ferr = fabs(x[i] - xd[i]);
      if (fabs(xd[i]) > xmax)
        xmax = fabs(xd[i]);
    }
    ferr /= xmax;
    /* normwise backward error |b - M x|_inf / (|M|_inf |x|_inf + |b|) */
    {
      double mi = 0, xi = 0;
      for (i = 0; i < n; i++) {
        double r = b[i], rs = 0;
        for (sunindextype q = SM_INDEXPTRS_S(M)[i]; q < SM_INDEXPTRS_S(M)[i + 1]; q++) {
          r -= SM_DATA_S(M)[q] * x[SM_INDEXVALS_S(M)[q]];
          rs += fabs(SM_DATA_S(M)[q]);
        }
        if (fabs(r) > rn) rn = fabs(r);
        if (rs > mi) mi = rs;
        if (fabs(x[i]) > xi) xi = fabs(x[i]);
        if (fabs(b[i]) > bn) bn = fabs(b[i]);
      }
      berr = rn / (mi * xi + bn);
    }
    sg = mrt_abd_active(LS) == 1 ? mrt_abd_det_sign(LS) : d.sign;
    mrt_abd_fits(LS, &nb, &k, &kl, &ku);
    printf("%s: n %d (band %d, border %d, kl %d, ku %d), active %d; cond_1 "
           "%.2e, forward error %.2e (tol 100 eps cond = %.2e), backward "
           "error %.2e (tol %.2e), det sign %+d (dense LU %+d), growth %.2e\n",
           what, n, nb, k, kl, ku, mrt_abd_active(LS), cond, ferr,
           100 * DBL_EPSILON * cond, berr, 100 * DBL_EPSILON, sg, d.sign,
           mrt_abd_growth(LS));
    fails += tu_req(mrt_abd_active(LS) == want_active,
                    "%s: active %d, want %d", what, mrt_abd_active(LS),
                    want_active);
    fails += tu_req(ferr <= 100 * DBL_EPSILON * cond, "%s: forward error",
                    what);
    /* KLU as the fallback: threshold pivoting (0.001) without scaling */
    fails += tu_req(berr <= (want_active == 1 ? 100 : 1e4) * DBL_EPSILON,
                    "%s: backward error", what);
    if (want_active == 1)
      fails += tu_req(sg == d.sign, "%s: det sign %d, dense LU %d", what, sg,
                      d.sign);
  }
  if (klu) {
    /* KLU in the runtime's setting (natural ordering): solution and the
     * sign of det from its factors of M^T */
    SUNLinearSolver K = SUNLinSol_KLU(vx, M, E->ctx);
    N_Vector vk = N_VNew_Serial(n, E->ctx);
    double diff = 0;
    int ks;
    SUNLinSol_KLUSetOrdering(K, 2);
    SUNLinSolInitialize(K);
    if (SUNLinSolSetup(K, M) || SUNLinSolSolve(K, M, vk, vb, 0.0)) {
      printf("%s: KLU failed\n", what);
      fails++;
    } else {
      sun_klu_numeric *num = SUNLinSol_KLUGetNumeric(K);
      sun_klu_symbolic *sym = SUNLinSol_KLUGetSymbolic(K);
      unsigned char *seen = calloc((size_t)n, 1);
      const double *xa = N_VGetArrayPointer(vx), *xk = N_VGetArrayPointer(vk);
      int64_t z;
      ks = 1;
      for (int pass = 0; pass < 2; pass++) {
        const int64_t *p = pass ? sym->Q : num->Pnum;
        memset(seen, 0, (size_t)n);
        for (z = 0; z < n; z++) {
          int64_t jj = z, len = 0;
          if (seen[z]) continue;
          while (!seen[jj]) seen[jj] = 1, jj = p[jj], len++;
          if (len % 2 == 0) ks = -ks;
        }
      }
      for (z = 0; z < n; z++)
        if (((double *)num->Udiag)[z] < 0) ks = -ks;
      free(seen);
      for (i = 0; i < n; i++)
        if (fabs(xa[i] - xk[i]) > diff)
          diff = fabs(xa[i] - xk[i]);
      diff /= xmax;
      printf("%s: against KLU: solution difference %.2e (tol 200 eps cond), "
             "KLU det sign %+d\n", what, diff, ks);
      fails += tu_req(diff <= 200 * DBL_EPSILON * anorm * inv1,
                      "%s: ABD vs KLU", what);
      if (want_active == 1)
        fails += tu_req(ks == mrt_abd_det_sign(LS), "%s: sign vs KLU", what);
    }
    SUNLinSolFree(K);
    N_VDestroy(vk);
  }
out:
  SUNLinSolFree(LS);
  N_VDestroy(vb);
  N_VDestroy(vx);
  free(d.a);
  free(d.piv);
  free(b);
  free(xd);
  free(col);
  return fails;
}

/* ---- CSR assembly from a dense pattern ---- */
static SUNMatrix csr_from(SUNContext ctx, int n, const double *a,
                          const unsigned char *nz) {
  int64_t cnt = 0, q = 0;
  int i, j;
  SUNMatrix M;
  for (i = 0; i < n * n; i++)
    cnt += nz[i] != 0;
  M = SUNSparseMatrix(n, n, cnt > 0 ? cnt : 1, CSR_MAT, ctx);
  for (i = 0; i < n; i++) {
    SM_INDEXPTRS_S(M)[i] = q;
    for (j = 0; j < n; j++)
      if (nz[(size_t)i * n + j]) {
        SM_INDEXVALS_S(M)[q] = j;
        SM_DATA_S(M)[q++] = a[(size_t)i * n + j];
      }
  }
  SM_INDEXPTRS_S(M)[n] = q;
  return M;
}

/* A random matrix of nb band rows (lower kl, upper ku, the diagonal
 * weighted by dom) and k dense border columns and rows, rows shuffled;
 * extra (>= 0) couples row 0 and the last band row with `extra` rows that
 * touch both ends (does not fit when extra > k). */
static SUNMatrix random_matrix(SUNContext ctx, int nb, int kl, int ku, int k,
                               double dom, int extra, int singular_band) {
  int n = nb + k, i, j;
  double *a = calloc((size_t)n * n, sizeof(double));
  unsigned char *nz = calloc((size_t)n * n, 1);
  int *perm = malloc(sizeof(int) * n);
  double *t = calloc((size_t)n * n, sizeof(double));
  unsigned char *tz = calloc((size_t)n * n, 1);
  SUNMatrix M;
  for (i = 0; i < nb; i++)
    for (j = i - kl; j <= i + ku; j++)
      if (j >= 0 && j < nb) {
        nz[(size_t)i * n + j] = 1;
        a[(size_t)i * n + j] = urand() - 0.5 + (i == j ? dom : 0.0);
      }
  for (i = 0; i < n; i++)
    for (j = nb; j < n; j++) {
      nz[(size_t)i * n + j] = 1;
      a[(size_t)i * n + j] = urand() - 0.5 + (i == j ? 2.0 : 0.0);
    }
  for (i = nb; i < n; i++) /* dense border rows */
    for (j = 0; j < nb && extra <= 0; j++) {
      nz[(size_t)i * n + j] = 1;
      a[(size_t)i * n + j] = urand() - 0.5;
    }
  for (i = nb; i < n && extra > 0; i++) {
    /* with far rows (extra > 0): narrow border rows; with one, at and
     * dominant in the column the far row leaves, with more, at the end */
    int r = extra == 1 ? nb / 2 : nb - 2;
    for (j = r - 1; j <= r + 1; j++) {
      nz[(size_t)i * n + j] = 1;
      a[(size_t)i * n + j] = urand() - 0.5 + (j == r && extra == 1 ? dom : 0);
    }
  }
  for (i = 0; i < extra && i < nb; i++) { /* rows coupling both ends */
    int r = nb / 2 + i;
    for (j = 0; j < nb; j++)
      nz[(size_t)r * n + j] = 0, a[(size_t)r * n + j] = 0;
    nz[(size_t)r * n + 0] = nz[(size_t)r * n + nb - 1 - i] = 1;
    a[(size_t)r * n + 0] = 1.0;
    a[(size_t)r * n + nb - 1 - i] = -1.0 - urand();
    nz[(size_t)r * n + r] = 1;
    a[(size_t)r * n + r] = 0.5;
  }
  if (singular_band == 1) { /* band column 1 empty in the band rows */
    for (i = 0; i < nb; i++)
      nz[(size_t)i * n + 1] = 0, a[(size_t)i * n + 1] = 0;
  } else if (singular_band < 0) {
    /* the last -singular_band band columns zero in value in the band rows
     * (the pattern kept, as at the tether's flat start): the band block is
     * singular, M is not (the border rows are dense) */
    for (i = 0; i < nb; i++)
      for (j = nb + singular_band; j < nb; j++)
        a[(size_t)i * n + j] = 0;
  }
  /* shuffle the rows */
  for (i = 0; i < n; i++)
    perm[i] = i;
  for (i = n - 1; i > 0; i--) {
    int r = (int)(urand() * (i + 1)), s = perm[i];
    perm[i] = perm[r];
    perm[r] = s;
  }
  for (i = 0; i < n; i++) {
    memcpy(t + (size_t)i * n, a + (size_t)perm[i] * n, sizeof(double) * n);
    memcpy(tz + (size_t)i * n, nz + (size_t)perm[i] * n, (size_t)n);
  }
  M = csr_from(ctx, n, t, tz);
  free(a);
  free(nz);
  free(perm);
  free(t);
  free(tz);
  return M;
}

static int run_random(env *E) {
  static const int cases[][5] = {
      /* nb, kl, ku, k, dominance x 10 */
      {50, 3, 2, 0, 0},   {60, 5, 5, 2, 0},  {200, 11, 8, 3, 0},
      {300, 12, 7, 1, 0}, {120, 2, 9, 4, 30}, {40, 1, 1, 5, 0},
      {500, 8, 8, 2, 0},  {10, 2, 2, 7, 0},
  };
  int c, f = 0;
  for (c = 0; c < (int)(sizeof cases / sizeof cases[0]); c++) {
    char what[64];
    SUNMatrix M = random_matrix(E->ctx, cases[c][0], cases[c][1], cases[c][2],
                                cases[c][3], cases[c][4] / 10.0, 0, 0);
    snprintf(what, sizeof what, "random %d", c);
    f += compare(E, what, M, NULL, 1, 1);
    /* each row's entries in descending column order: the analysis's
     * path for rows whose columns do not ascend */
    for (int i = 0; i < (int)SM_ROWS_S(M); i++)
      for (sunindextype a = SM_INDEXPTRS_S(M)[i],
                        b = SM_INDEXPTRS_S(M)[i + 1] - 1;
           a < b; a++, b--) {
        sunindextype ti = SM_INDEXVALS_S(M)[a];
        double tv = SM_DATA_S(M)[a];
        SM_INDEXVALS_S(M)[a] = SM_INDEXVALS_S(M)[b];
        SM_DATA_S(M)[a] = SM_DATA_S(M)[b];
        SM_INDEXVALS_S(M)[b] = ti;
        SM_DATA_S(M)[b] = tv;
      }
    snprintf(what, sizeof what, "random %d, columns descending", c);
    f += compare(E, what, M, NULL, 1, 1);
    SUNMatDestroy(M);
  }
  return f;
}

/* ---- the collocation Jacobians of the test problems ---- */
static int colloc_case(env *E, const char *name, int nodes, int border) {
  const mrt_problem *P = tu_problem(name);
  mrt_colloc C;
  mrt_solution s;
  mrt_report rep;
  double *par = malloc(sizeof(double) * (P->n_param + 1)), *x;
  int *node = malloc(sizeof(int) * P->n_phase), i, f = 0;
  char what[96];
  SUNMatrix M;
  tu_defaults(P, par);
  for (i = 0; i < P->n_phase; i++)
    node[i] = nodes;
  memset(&s, 0, sizeof s);
  if (mrt_solution_guess(&s, P, par, node, &rep) || mrt_colloc_init(&C, P)) {
    printf("%s: no guess\n", name);
    return 1;
  }
  if (border && mrt_colloc_set_border(&C, 0)) {
    printf("%s: no parameter Jacobians\n", name);
    return 1;
  }
  memcpy(C.parw, par, sizeof(double) * P->n_param);
  C.par = C.parw;
  if (mrt_colloc_set_mesh(&C, s.off, s.tau))
    return 1;
  x = malloc(sizeof(double) * C.NX);
  for (i = 0; i < s.n_total * P->n_state; i++) /* near the guess */
    x[i] = s.y[i] * (1.0 + 0.01 * (urand() - 0.5)) + 0.01 * (urand() - 0.5);
  for (i = 0; i < P->n_unknown; i++)
    x[s.n_total * P->n_state + i] = s.unk[i];
  if (border) {
    x[C.NX - 1] = par[0];
    for (i = 0; i < C.NX; i++) {
      C.arc_w[i] = 0.1 + urand();
      C.arc_x0[i] = x[i];
    }
    C.arc_ds = 0.1;
  }
  M = SUNSparseMatrix(C.NX, C.NX, C.nnz, CSR_MAT, E->ctx);
  memcpy(SM_INDEXPTRS_S(M), C.rowptr, sizeof(int64_t) * (C.NX + 1));
  memcpy(SM_INDEXVALS_S(M), C.colind, sizeof(int64_t) * C.nnz);
  if (mrt_colloc_jacobian(&C, x, SM_DATA_S(M))) {
    printf("%s: Jacobian failed\n", name);
    f = 1;
  } else {
    snprintf(what, sizeof what, "colloc %s N=%d%s", name, s.n_total,
             border ? " bordered" : "");
    f = compare(E, what, M, NULL, 1, 1);
  }
  SUNMatDestroy(M);
  mrt_colloc_free(&C);
  mrt_solution_free(&s);
  free(x);
  free(par);
  free(node);
  return f;
}

static int run_colloc(env *E) {
  int f = 0;
  f += colloc_case(E, "tether", 80, 0);
  f += colloc_case(E, "tether", 150, 0);
  f += colloc_case(E, "three", 40, 0);
  f += colloc_case(E, "mathieu", 100, 0);
  f += colloc_case(E, "layer", 120, 0);
  f += colloc_case(E, "bratu", 60, 0);
  f += colloc_case(E, "bratu", 60, 1);
  f += colloc_case(E, "bratu_s", 70, 0);
  f += colloc_case(E, "buckle", 50, 1);
  f += colloc_case(E, "cubic", 30, 1);
  return f;
}

static int run_fallback(env *E) {
  int f = 0;
  N_Vector v = N_VNew_Serial(200, E->ctx);
  /* two rows coupling the ends, no border column: does not fit */
  SUNMatrix M = random_matrix(E->ctx, 200, 4, 4, 0, 3.0, 2, 0);
  SUNLinearSolver K = SUNLinSol_KLU(v, M, E->ctx);
  SUNLinearSolver LS = mrt_abd_new(E->ctx, NULL, MRT_ABD_AUTO);
  SUNLinSol_KLUSetOrdering(K, 2);
  SUNLinSolInitialize(K);
  /* without a fallback the setup reports that it cannot */
  f += tu_req(SUNLinSolSetup(LS, M) != 0 && !mrt_abd_fits(LS, 0, 0, 0, 0) &&
                  mrt_abd_active(LS) == 0,
              "a pattern with two far-coupling rows and no border must not "
              "fit");
  printf("fallback: two far-coupling rows, no border: fits %d, active %d\n",
         mrt_abd_fits(LS, 0, 0, 0, 0), mrt_abd_active(LS));
  f += compare(E, "fallback (pattern)", M, K, 2, 0);
  SUNLinSolFree(K);
  SUNMatDestroy(M);
  /* one such row with one border column: fits (the narrow border row
   * takes the far row's place in the band) */
  M = random_matrix(E->ctx, 200, 4, 4, 1, 3.0, 1, 0);
  f += compare(E, "one far row, one border column", M, NULL, 1, 0);
  SUNMatDestroy(M);
  /* two far rows and two border columns whose rows cannot take their
   * place: the band block is near singular (its Schur complement grows
   * beyond 1e9 |M|), so KLU solves */
  M = random_matrix(E->ctx, 200, 4, 4, 2, 3.0, 2, 0);
  N_VDestroy(v);
  v = N_VNew_Serial(202, E->ctx);
  K = SUNLinSol_KLU(v, M, E->ctx);
  SUNLinSol_KLUSetOrdering(K, 2);
  SUNLinSolInitialize(K);
  f += compare(E, "fallback (Schur growth)", M, K, 2, 0);
  SUNLinSolFree(K);
  SUNMatDestroy(M);
  /* the band block is singular (an empty band column), M is not */
  M = random_matrix(E->ctx, 100, 3, 3, 2, 3.0, 0, 1);
  N_VDestroy(v);
  v = N_VNew_Serial(102, E->ctx);
  K = SUNLinSol_KLU(v, M, E->ctx);
  SUNLinSol_KLUSetOrdering(K, 2);
  SUNLinSolInitialize(K);
  f += compare(E, "fallback (singular band block)", M, K, 2, 0);
  SUNLinSolFree(K);
  SUNMatDestroy(M);
  /* the band block singular only in its last columns (zero values there,
   * a zero last pivot): the band solver takes them into the dense part
   * (linsol_abd.c's tail) and must solve as the dense LU, with its det
   * sign; with more zero columns than the tail takes (8), KLU solves (M
   * stays regular with at least as many border rows as zero columns) */
  {
    static const int tc[][3] = {/* border, zero columns, want active */
                                {2, 1, 1}, {2, 2, 1}, {1, 1, 1}, {3, 3, 1},
                                {8, 8, 1}, {9, 9, 2}};
    for (int c = 0; c < 6; c++) {
      char what[96];
      const int k = tc[c][0], z = tc[c][1];
      M = random_matrix(E->ctx, 100, 3, 3, k, 3.0, 0, -z);
      N_VDestroy(v);
      v = N_VNew_Serial(100 + k, E->ctx);
      K = SUNLinSol_KLU(v, M, E->ctx);
      SUNLinSol_KLUSetOrdering(K, 2);
      SUNLinSolInitialize(K);
      snprintf(what, sizeof what, "zero last %d band column(s), border %d", z,
               k);
      f += compare(E, what, M, K, tc[c][2], tc[c][2] == 1);
      SUNLinSolFree(K);
      SUNMatDestroy(M);
    }
  }
  /* column indices out of range (the analysis checks an ascending row's
   * ends only, a row that does not ascend entry by entry): the pattern
   * must not fit, and once repaired it must fit again */
  {
    M = random_matrix(E->ctx, 100, 3, 3, 2, 3.0, 0, 0);
    const int64_t nx = SM_ROWS_S(M), *rp = SM_INDEXPTRS_S(M);
    int64_t *ci = SM_INDEXVALS_S(M);
    const int64_t r = 37, b = rp[r], e = rp[r + 1];
    struct { int64_t q, v; const char *what; } bad[] = {
        {e - 1, nx, "the last column of an ascending row = nx"},
        {e - 1, INT64_MAX, "the last column of an ascending row = INT64_MAX"},
        {b, -1, "the first column of an ascending row = -1"},
        {b, INT64_MIN, "the first column of an ascending row = INT64_MIN"},
        {b + 1, nx + 5, "a column = nx + 5 in a row that does not ascend"},
        {b + 1, -3, "a column = -3 in a row that does not ascend"}};
    for (int c = 0; c < 6; c++) {
      const int64_t keep = ci[bad[c].q];
      ci[bad[c].q] = bad[c].v;
      f += tu_req(SUNLinSolSetup(LS, M) != 0 && !mrt_abd_fits(LS, 0, 0, 0, 0) &&
                      mrt_abd_active(LS) == 0,
                  bad[c].what);
      ci[bad[c].q] = keep;
      f += tu_req(SUNLinSolSetup(LS, M) == 0 && mrt_abd_fits(LS, 0, 0, 0, 0) &&
                      mrt_abd_active(LS) == 1,
                  "the repaired pattern must fit");
    }
    printf("fallback: columns out of range rejected, the repaired pattern "
           "fits\n");
    SUNMatDestroy(M);
  }
  SUNLinSolFree(LS);
  N_VDestroy(v);
  return f;
}

static int run_alloc(env *E) {
  SUNMatrix M = random_matrix(E->ctx, 300, 8, 6, 2, 0.0, 0, 0);
  SUNMatrix Ms = random_matrix(E->ctx, 200, 6, 5, 2, 0.0, 0, 0);
  N_Vector b = N_VNew_Serial(302, E->ctx), x = N_VNew_Serial(302, E->ctx);
  SUNLinearSolver LS = mrt_abd_new(E->ctx, NULL, MRT_ABD_AUTO);
  long a0, a1, a2;
  int i, f = 0;
  N_VConst(1.0, b);
  f += tu_req(SUNLinSolSetup(LS, M) == 0, "alloc: first setup");
  a0 = mrt_abd_allocs(LS);
  for (i = 0; i < 5; i++) {
    sunindextype q;
    for (q = 0; q < SM_NNZ_S(M); q++)
      SM_DATA_S(M)[q] *= 1.0 + 0.01 * (urand() - 0.5);
    f += tu_req(SUNLinSolSetup(LS, M) == 0 &&
                    SUNLinSolSolve(LS, M, x, b, 0.0) == 0,
                "alloc: setup/solve %d", i);
  }
  a1 = mrt_abd_allocs(LS);
  { /* the reused storage still solves: backward error of the last solve */
    const double *xv = N_VGetArrayPointer(x);
    double rn = 0, mi = 0, xi = 0;
    for (i = 0; i < 302; i++) {
      double r = 1.0, rs = 0;
      for (sunindextype q = SM_INDEXPTRS_S(M)[i]; q < SM_INDEXPTRS_S(M)[i + 1]; q++) {
        r -= SM_DATA_S(M)[q] * xv[SM_INDEXVALS_S(M)[q]];
        rs += fabs(SM_DATA_S(M)[q]);
      }
      if (fabs(r) > rn) rn = fabs(r);
      if (rs > mi) mi = rs;
      if (fabs(xv[i]) > xi) xi = fabs(xv[i]);
    }
    printf("alloc: backward error after 5 reuses %.2e (tol %.2e)\n",
           rn / (mi * xi + 1.0), 100 * DBL_EPSILON);
    f += tu_req(rn / (mi * xi + 1.0) <= 100 * DBL_EPSILON,
                "alloc: backward error after reuse");
  }
  /* a smaller pattern: new analysis, no allocation */
  NV_LENGTH_S(b) = NV_LENGTH_S(x) = 202;
  f += tu_req(SUNLinSolSetup(LS, Ms) == 0 &&
                  SUNLinSolSolve(LS, Ms, x, b, 0.0) == 0,
              "alloc: smaller pattern");
  a2 = mrt_abd_allocs(LS);
  NV_LENGTH_S(b) = NV_LENGTH_S(x) = 302;
  printf("alloc: allocations after the first setup %ld, after 5 more setups "
         "%ld, after a smaller pattern %ld\n", a0, a1, a2);
  f += tu_req(a0 > 0 && a1 == a0 && a2 == a0,
              "alloc: reuse at the same or a smaller size must not allocate");
  SUNLinSolFree(LS);
  SUNMatDestroy(M);
  SUNMatDestroy(Ms);
  N_VDestroy(b);
  N_VDestroy(x);
  return f;
}

/* ---- whole solves: banded against KLU ---- */
static int newton_case(const char *name, double rtol, int mode) {
  const mrt_problem *P = tu_problem(name);
  mrt_options opt;
  mrt_solution sb, sk;
  mrt_report rep;
  double *par = malloc(sizeof(double) * (P->n_param + 1)), diff = 0, scale = 1;
  int f = 0, i, stb, stk;
  tu_defaults(P, par);
  mrt_options_default(&opt, P);
  opt.quiet = 1;
  opt.rtol = rtol;
  opt.linear_solver = mode;
  stb = tu_solve(P, &opt, par, NULL, &sb, &rep);
  opt.linear_solver = MRT_LINSOL_KLU;
  stk = tu_solve(P, &opt, par, NULL, &sk, &rep);
  f += tu_req(stb == MRT_OK && stk == MRT_OK, "%s: both solves must converge",
              name);
  if (!f) {
    f += tu_req(sb.n_total == sk.n_total, "%s: meshes %d vs %d nodes", name,
                sb.n_total, sk.n_total);
    for (i = 0; !f && i < sb.n_total * P->n_state; i++) {
      if (fabs(sb.y[i] - sk.y[i]) > diff)
        diff = fabs(sb.y[i] - sk.y[i]);
      if (fabs(sk.y[i]) > scale)
        scale = fabs(sk.y[i]);
    }
    for (i = 0; !f && i < P->n_unknown; i++)
      if (fabs(sb.unk[i] - sk.unk[i]) > diff)
        diff = fabs(sb.unk[i] - sk.unk[i]);
    printf("%s: %s vs KLU: max difference %.2e (scale %.2e, tol 1e-9 "
           "scale), det sign %+d vs %+d\n",
           name, mode == MRT_LINSOL_BANDED ? "banded" : "auto", diff, scale,
           sb.stats.det_sign, sk.stats.det_sign);
    f += tu_req(diff <= 1e-9 * scale, "%s: solutions differ", name);
    f += tu_req(sb.stats.det_sign == sk.stats.det_sign && sk.stats.det_sign,
                "%s: det sign", name);
  }
  mrt_solution_free(&sb);
  mrt_solution_free(&sk);
  free(par);
  return f;
}

static int run_newton(void) {
  const int B = MRT_LINSOL_BANDED;
  /* the tether's flat guess makes the band block exactly singular (a
   * zero pivot: the unknowns' columns carry the system there), so only
   * auto, which hands those matrices to KLU, can solve it */
  return newton_case("tether", 1e-6, MRT_LINSOL_AUTO) +
         newton_case("three", 1e-8, B) + newton_case("mathieu", 1e-6, B) +
         newton_case("bratu", 1e-6, B) + newton_case("bratu_s", 1e-6, B) +
         newton_case("layer", 1e-5, B);
}

int main(int argc, char **argv) {
  env E;
  int f;
  if (argc < 2) {
    fprintf(stderr, "usage: %s random|colloc|fallback|alloc|newton\n",
            argv[0]);
    return 2;
  }
  if (SUNContext_Create(NULL, &E.ctx))
    return 2;
  if (!strcmp(argv[1], "random"))
    f = run_random(&E);
  else if (!strcmp(argv[1], "colloc"))
    f = run_colloc(&E);
  else if (!strcmp(argv[1], "fallback"))
    f = run_fallback(&E);
  else if (!strcmp(argv[1], "alloc"))
    f = run_alloc(&E);
  else if (!strcmp(argv[1], "newton"))
    f = run_newton();
  else {
    fprintf(stderr,
            "unknown mode '%s': random, colloc, fallback, alloc, newton\n",
            argv[1]);
    return 2;
  }
  SUNContext_Free(&E.ctx);
  printf("%s: %d failure(s)\n", argv[1], f);
  return f ? 1 : 0;
}
