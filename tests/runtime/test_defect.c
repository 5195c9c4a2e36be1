/*
 * test_defect.c -- runtime.defect: the work of a converged Newton solve
 * (colloc.c's mirk6 defect estimate, newton.c's residual at the guess)
 * against independent computations.
 *
 *   ext PROBLEM  mirk6's interval defects (mrt_colloc_defects) at random
 *                points near the problem's guess on a random nonuniform
 *                mesh, with and without the residual's stage cache,
 *                against a long double reimplementation from the
 *                documented formulas alone: the stages, the quartic
 *                extension through the slopes at s = 0, 1/4, 1/2, 3/4, 1
 *                (its Lagrange basis and their integrals computed here,
 *                not read from colloc.c's tables), the second extension
 *                from the slopes at the first one's points, the residual
 *                at the 4-point Gauss points (nodes and weights from
 *                their closed forms) and the scaled L2 norm.  Every
 *                interval's defect must agree to 1e-10 relative: a wrong
 *                table entry (colloc.c folds the blend into the weights)
 *                moves it by far more.
 *   guess        Newton on tp_bratu (mirk6): a solve from a converged
 *                solution at the same lambda must accept it without a
 *                step, the solution unchanged bit for bit, with one
 *                residual (N + 3 (N-1) rhs calls: the guess's node rhs
 *                once, not once more for the scales) and one defect
 *                estimate (7 (N-1)); from the same solution at another
 *                lambda it must NOT be accepted as it is: Newton steps,
 *                and max y within 1e-7 of the closed form
 *                -2 ln(1/cosh(th/4)), th = sqrt(2 lambda) cosh(th/4).
 *                The defects at the converged solution (~1e-9: there the
 *                extensions' own accuracy shows) must match the
 *                reference to 1e-5 of the largest one.  A NaN node
 *                value in the guess is MRT_ENAN "in the initial guess".
 *
 *   chord        Newton's chord rule (mrt_newton_chord_keep) against its
 *                statement, q^3 <= ftol/fnew with q = fnew/fn (fixed and
 *                random cases; a flipped comparison fails most of them).
 *
 * Usage: rt_test_defect ext PROBLEM | guess | chord
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mrt_internal.h"
#include "solver.h"
#include "testutil.h"

typedef long double ld;

static double urand(unsigned *s) {
  *s = *s * 1103515245u + 12345u;
  return ((*s >> 8) & 0xffffff) / (double)0x1000000;
}

static const ld cnode[5] = {0.0L, 0.25L, 0.5L, 0.75L, 1.0L};

/* Lagrange basis polynomial i through cnode at s */
static ld lag(int i, ld s) {
  ld v = 1.0L;
  int k;
  for (k = 0; k < 5; k++)
    if (k != i)
      v *= (s - cnode[k]) / (cnode[i] - cnode[k]);
  return v;
}

/* its integral from 0 to s: 3-point Gauss-Legendre, exact for degree 4 */
static ld lag_int(int i, ld s) {
  static const ld gx[3] = {-0.774596669241483377035853079956L, 0.0L,
                           0.774596669241483377035853079956L};
  static const ld gw[3] = {5.0L / 9.0L, 8.0L / 9.0L, 5.0L / 9.0L};
  ld v = 0.0L;
  int q;
  for (q = 0; q < 3; q++)
    v += gw[q] * lag(i, 0.5L * s * (1.0L + gx[q]));
  return 0.5L * s * v;
}

/* F = len f(t, y) in long double (the rhs itself is double) */
static void rhs_ld(const mrt_problem *P, int k, double t, const ld *y,
                   const double *par, const double *unk, double len, int n,
                   ld *F) {
  double yd[64] = {0}, fd[64] = {0};
  int j;
  for (j = 0; j < n; j++)
    yd[j] = (double)y[j];
  P->rhs(k, t, yd, par, unk, fd);
  for (j = 0; j < n; j++)
    F[j] = (ld)len * fd[j];
}

/* the extension through slopes Fs[0..4] at s: y, and dy/dtau when dy */
static void ext_ld(int n, ld h, const double *ya, const double *yb,
                   ld *const Fs[5], ld s, ld *y, ld *dy) {
  int j, i;
  for (j = 0; j < n; j++) {
    ld q1 = 0.0L, qs = 0.0L, qd = 0.0L, delta;
    for (i = 0; i < 5; i++) {
      q1 += lag_int(i, 1.0L) * Fs[i][j];
      qs += lag_int(i, s) * Fs[i][j];
      qd += lag(i, s) * Fs[i][j];
    }
    delta = (ld)yb[j] - (ld)ya[j] - h * q1;
    y[j] = (ld)ya[j] + h * qs + (3 * s * s - 2 * s * s * s) * delta;
    if (dy)
      dy[j] = qd + 6 * s * (1 - s) * delta / h;
  }
}

/* The reference defect of the interval [tau_a, tau_a + h] of phase k. */
static double ref_defect(const mrt_problem *P, int k, double start,
                         double len, double tau_a, double h,
                         const double *ya, const double *yb,
                         const double *par, const double *unk, double rtol,
                         double atol) {
  enum { NMAX = 64 };
  const int n = P->n_state;
  const ld a = sqrtl(3.0L / 7.0L - 2.0L / 7.0L * sqrtl(6.0L / 5.0L));
  const ld b = sqrtl(3.0L / 7.0L + 2.0L / 7.0L * sqrtl(6.0L / 5.0L));
  const ld wa = (18.0L + sqrtl(30.0L)) / 72.0L; /* on [0, 1] */
  const ld wb = (18.0L - sqrtl(30.0L)) / 72.0L;
  const ld gx[4] = {0.5L - b / 2, 0.5L - a / 2, 0.5L + a / 2, 0.5L + b / 2};
  const ld gw[4] = {wb, wa, wa, wb};
  const ld H = h;
  ld Fa[NMAX] = {0}, Fb[NMAX] = {0}, Y[3][NMAX] = {{0}}, F3[NMAX] = {0};
  ld F4[NMAX] = {0}, F5[NMAX] = {0}, Z[3][NMAX] = {{0}}, G[3][NMAX] = {{0}};
  ld S[NMAX] = {0}, dS[NMAX] = {0}, Fq[4][NMAX] = {{0}}, dSq[4][NMAX] = {{0}};
  ld sc[NMAX] = {0}, sum = 0.0L;
  ld *Fs[5];
  int j, q;
#define T_AT(s) (start + len * (tau_a + (double)(s) * h))
  {
    ld ya_[NMAX] = {0}, yb_[NMAX] = {0};
    for (j = 0; j < n; j++)
      ya_[j] = ya[j], yb_[j] = yb[j];
    rhs_ld(P, k, start + len * tau_a, ya_, par, unk, len, n, Fa);
    rhs_ld(P, k, start + len * (tau_a + h), yb_, par, unk, len, n, Fb);
  }
  /* the stages (the scheme's own formulas, docs/runtime.md) */
  for (j = 0; j < n; j++) {
    Y[0][j] = 27.0L / 32 * ya[j] + 5.0L / 32 * yb[j] +
              H * (9.0L / 64 * Fa[j] - 3.0L / 64 * Fb[j]);
    Y[1][j] = 5.0L / 32 * ya[j] + 27.0L / 32 * yb[j] +
              H * (3.0L / 64 * Fa[j] - 9.0L / 64 * Fb[j]);
  }
  rhs_ld(P, k, T_AT(0.25), Y[0], par, unk, len, n, F3);
  rhs_ld(P, k, T_AT(0.75), Y[1], par, unk, len, n, F4);
  for (j = 0; j < n; j++)
    Y[2][j] = ((ld)ya[j] + yb[j]) / 2 +
              H * (5.0L / 24 * (Fb[j] - Fa[j]) + 2.0L / 3 * (F3[j] - F4[j]));
  rhs_ld(P, k, T_AT(0.5), Y[2], par, unk, len, n, F5);
  /* the first extension at 1/4, 1/2, 3/4 and the slopes there */
  Fs[0] = Fa, Fs[1] = F3, Fs[2] = F5, Fs[3] = F4, Fs[4] = Fb;
  for (q = 0; q < 3; q++) {
    ext_ld(n, H, ya, yb, Fs, cnode[q + 1], Z[q], NULL);
    rhs_ld(P, k, T_AT(cnode[q + 1]), Z[q], par, unk, len, n, G[q]);
  }
  /* the second one at the Gauss points */
  Fs[1] = G[0], Fs[2] = G[1], Fs[3] = G[2];
  for (q = 0; q < 4; q++) {
    ext_ld(n, H, ya, yb, Fs, gx[q], S, dS);
    rhs_ld(P, k, T_AT(gx[q]), S, par, unk, len, n, Fq[q]);
    for (j = 0; j < n; j++)
      dSq[q][j] = dS[j];
  }
#undef T_AT
  for (j = 0; j < n; j++) {
    ld mx = fabsl(Fa[j]) > fabsl(Fb[j]) ? fabsl(Fa[j]) : fabsl(Fb[j]);
    for (q = 0; q < 4; q++)
      if (fabsl(Fq[q][j]) > mx)
        mx = fabsl(Fq[q][j]);
    mx /= fabsl((ld)len);
    sc[j] = mx > (ld)atol / rtol ? mx : (ld)atol / rtol;
  }
  for (q = 0; q < 4; q++)
    for (j = 0; j < n; j++) {
      ld r = (dSq[q][j] - Fq[q][j]) / len / sc[j];
      sum += gw[q] * r * r;
    }
  return (double)sqrtl(H * fabsl((ld)len) * sum);
}

static int run_ext(const mrt_problem *P) {
  const double rtol = 1e-3, atol = 1e-6;
  mrt_colloc C;
  mrt_solution g;
  mrt_report rep;
  double *par, *x, *r, *d0, *d1;
  int *off, *nodes, k, i, j, trial, bad = 0, nint, NX, n = P->n_state;
  unsigned seed = 12345u;
  double worst = 0.0, dmin = HUGE_VAL, dmax = 0.0;
  memset(&g, 0, sizeof g);
  par = malloc(sizeof(double) * (size_t)(P->n_param + 1));
  off = malloc(sizeof(int) * (size_t)(P->n_phase + 1));
  nodes = malloc(sizeof(int) * (size_t)P->n_phase);
  if (!par || !off || !nodes || n > 64)
    return 1;
  tu_defaults(P, par);
  for (k = 0; k < P->n_phase; k++)
    nodes[k] = 9;
  if (mrt_colloc_init(&C, P) != MRT_OK ||
      mrt_solution_guess(&g, P, par, nodes, &rep) != MRT_OK)
    return 1;
  C.sch = mrt_scheme_mirk6();
  for (k = 0; k < P->n_phase; k++) {
    for (i = g.off[k] + 1; i < g.off[k + 1] - 1; i++)
      g.tau[i] += 0.3 * (urand(&seed) - 0.5) *
                  fmin(g.tau[i + 1] - g.tau[i], g.tau[i] - g.tau[i - 1]);
    off[k] = g.off[k];
  }
  off[P->n_phase] = g.off[P->n_phase];
  if (mrt_colloc_set_mesh(&C, off, g.tau) != MRT_OK)
    return 1;
  C.par = par;
  NX = C.NX;
  nint = C.N - C.m;
  x = malloc(sizeof(double) * (size_t)NX);
  r = malloc(sizeof(double) * (size_t)NX);
  d0 = malloc(sizeof(double) * (size_t)nint);
  d1 = malloc(sizeof(double) * (size_t)nint);
  if (!x || !r || !d0 || !d1)
    return 1;
  printf("problem %s, mirk6, %d intervals\n", P->name, nint);
  for (trial = 0; trial < 4; trial++) {
    double start[16], len[16];
    for (i = 0; i < C.N * n; i++) {
      const double y = g.y[i];
      x[i] = y != 0.0 ? y * (1.0 + 0.05 * (urand(&seed) - 0.5))
                      : 0.05 * (urand(&seed) - 0.5);
    }
    for (j = 0; j < C.nu; j++)
      x[C.N * n + j] = g.unk[j] * (1.0 + 0.02 * (urand(&seed) - 0.5));
    C.bad.kind = 0;
    /* afresh (node data only), then from the residual's stage cache */
    if (mrt_colloc_nodes(&C, x, 0) ||
        mrt_colloc_defects(&C, x, rtol, atol, d0) ||
        mrt_colloc_residual(&C, x, r) ||
        mrt_colloc_defects(&C, x, rtol, atol, d1)) {
      bad += tu_req(0, "trial %d: an evaluation failed", trial);
      continue;
    }
    if (P->n_phase > 16)
      return 1;
    P->bounds(par, x + (size_t)C.N * n, start, len);
    for (k = 0; k < C.m; k++)
      for (i = C.off[k]; i < C.off[k + 1] - 1; i++) {
        const double want = ref_defect(
            P, k, start[k], len[k], C.tau[i], C.tau[i + 1] - C.tau[i],
            x + (size_t)i * n, x + (size_t)(i + 1) * n, par,
            x + (size_t)C.N * n, rtol, atol);
        const double e0 = fabs(d0[i - k] - want) / want;
        const double e1 = fabs(d1[i - k] - want) / want;
        if (e0 > worst)
          worst = e0;
        if (e1 > worst)
          worst = e1;
        if (want < dmin)
          dmin = want;
        if (want > dmax)
          dmax = want;
        if (!(e0 <= 1e-10 && e1 <= 1e-10)) {
          printf("  trial %d interval %d: %.17g / %.17g against %.17g\n",
                 trial, i - k, d0[i - k], d1[i - k], want);
          bad++;
        }
      }
  }
  printf("defects %.3g .. %.3g, largest relative difference from the "
         "reference %.3g (tolerance 1e-10)\n", dmin, dmax, worst);
  bad += tu_req(dmax > 0.0 && worst <= 1e-10, "the defects differ from the "
                "reference");
  free(x), free(r), free(d0), free(d1), free(par), free(off), free(nodes);
  mrt_solution_free(&g);
  mrt_colloc_free(&C);
  return bad;
}

static double max_y(const mrt_solution *s) {
  double m = -HUGE_VAL;
  int i;
  for (i = 0; i < s->n_total; i++)
    if (s->y[(size_t)i * s->n_state] > m)
      m = s->y[(size_t)i * s->n_state];
  return m;
}

/* max y of Bratu's lower branch at lambda: th = sqrt(2 lambda) cosh(th/4)
 * by fixed-point iteration from 0 (it contracts on the lower branch) */
static double bratu_max(double lam) {
  double th = 0.0;
  int it;
  for (it = 0; it < 200; it++)
    th = sqrt(2.0 * lam) * cosh(th / 4.0);
  return -2.0 * log(1.0 / cosh(th / 4.0));
}

static int run_guess(void) {
  const mrt_problem *P = &tp_bratu;
  mrt_options opt;
  mrt_solver *S;
  mrt_solution s0, s1, s2;
  mrt_report rep;
  double par[4];
  int st, bad = 0, N, il = tu_param(P, "lambda");
  if (il < 0 || P->n_param > 4)
    return 1;
  memset(&s0, 0, sizeof s0);
  memset(&s1, 0, sizeof s1);
  memset(&s2, 0, sizeof s2);
  mrt_options_default(&opt, P);
  opt.quiet = 1;
  opt.rtol = 1e-8;
  opt.atol = 1e-10;
  opt.scheme = MRT_SCHEME_MIRK6;
  tu_defaults(P, par);
  par[il] = 1.0;
  S = mrt_solver_new(P, &opt, &rep);
  if (!S || mrt_solution_guess(&s0, P, par, NULL, &rep) != MRT_OK)
    return 1;
  st = mrt_solve(S, par, &s0, &rep);
  bad += tu_req(st == MRT_OK, "solve from the guess: %s (%s)",
                mrt_status_name(st), rep.message);
  if (st)
    return bad;
  N = s0.n_total;
  printf("lambda 1: %d nodes, %d Newton steps, max y %.12g (closed form "
         "%.12g)\n", N, s0.stats.newton_iters, max_y(&s0), bratu_max(1.0));
  bad += tu_abs("max y at lambda 1", max_y(&s0), bratu_max(1.0), 1e-7);
  /* the defects at the solution (small: the extension's own accuracy
   * shows) against the reference on its mesh */
  {
    mrt_colloc C;
    double *d = malloc(sizeof(double) * (size_t)N), worst = 0.0, dm = 0.0;
    int i;
    if (!d || mrt_colloc_init(&C, P) != MRT_OK ||
        mrt_colloc_set_mesh(&C, s0.off, s0.tau) != MRT_OK)
      return 1;
    C.sch = mrt_scheme_mirk6();
    C.par = par;
    C.bad.kind = 0;
    if (mrt_colloc_nodes(&C, s0.y, 0) ||
        mrt_colloc_defects(&C, s0.y, opt.rtol, opt.atol, d))
      return 1;
    for (i = 0; i < N - 1; i++) {
      const double want =
          ref_defect(P, 0, 0.0, 1.0, s0.tau[i], s0.tau[i + 1] - s0.tau[i],
                     s0.y + 2 * i, s0.y + 2 * (i + 1), par, NULL, opt.rtol,
                     opt.atol);
      const double e = fabs(d[i] - want);
      if (e > worst)
        worst = e;
      if (want > dm)
        dm = want;
    }
    /* relative to the largest defect (the mesh control compares that
     * with rtol): 1e-9 defects of O(1) slopes keep ~7 digits */
    worst /= dm;
    printf("defects at the solution: max %.3g (rtol %g), largest "
           "difference from the reference %.3g of it (tolerance 1e-5)\n",
           dm, opt.rtol, worst);
    bad += tu_req(dm > 0.0 && worst <= 1e-5,
                  "the defects at the solution differ from the reference");
    free(d);
    mrt_colloc_free(&C);
  }
  /* the converged solution as the guess at the same lambda */
  if (mrt_solution_copy(&s1, &s0))
    return 1;
  st = mrt_solve(S, par, &s1, &rep);
  printf("again from it: %s, %d Newton steps, %d passes, %d rhs calls "
         "(one residual and one defect estimate: %d)\n", mrt_status_name(st),
         s1.stats.newton_iters, s1.stats.mesh_passes, s1.stats.rhs_evals,
         N + 3 * (N - 1) + 7 * (N - 1));
  bad += tu_req(st == MRT_OK && s1.stats.newton_iters == 0 &&
                    s1.stats.mesh_passes == 1 && s1.n_total == N &&
                    memcmp(s1.y, s0.y, sizeof(double) * (size_t)N * 2) == 0,
                "a converged guess is accepted unchanged");
  bad += tu_req(s1.stats.rhs_evals == N + 3 * (N - 1) + 7 * (N - 1),
                "rhs calls %d, want %d", s1.stats.rhs_evals,
                N + 3 * (N - 1) + 7 * (N - 1));
  /* the same solution at lambda 1.2: must not be accepted as it is */
  if (mrt_solution_copy(&s2, &s0))
    return 1;
  par[il] = 1.2;
  st = mrt_solve(S, par, &s2, &rep);
  printf("at lambda 1.2 from it: %s, %d Newton steps, max y %.12g "
         "(closed form %.12g)\n", mrt_status_name(st), s2.stats.newton_iters,
         max_y(&s2), bratu_max(1.2));
  bad += tu_req(st == MRT_OK && s2.stats.newton_iters >= 1,
                "the old solution is not accepted at a new lambda");
  bad += tu_abs("max y at lambda 1.2", max_y(&s2), bratu_max(1.2), 1e-7);
  /* a non-finite node value in the guess: named as the guess's */
  mrt_solution_free(&s1);
  if (mrt_solution_copy(&s1, &s0))
    return 1;
  s1.y[2 * (N / 2)] = NAN;
  st = mrt_solve(S, par, &s1, &rep);
  printf("a NaN in the guess: %s (%s)\n", mrt_status_name(st), rep.message);
  bad += tu_req(st == MRT_ENAN && strstr(rep.message, "initial guess"),
                "a NaN node value is reported as the guess's");
  mrt_solution_free(&s0);
  mrt_solution_free(&s1);
  mrt_solution_free(&s2);
  mrt_solver_free(S);
  return bad;
}

/* Newton's chord rule (mrt_newton_chord_keep) against its statement:
 * keep iff q = fnew/fn <= rate, or q < 1 and q^3 <= ftol/fnew (rate 0:
 * never), on fixed cases and 20000 random pairs away from the boundary */
static int run_chord(void) {
  static const struct {
    double fn, fnew, ftol, rate;
    int keep;
  } c[] = {
      {1e-6, 1e-7, 1e-8, 0.2, 1},    /* cut by 10x */
      {1e-6, 2.5e-7, 1e-8, 0.2, 1},  /* q 0.25: 0.0156 <= 0.04 */
      {1e-6, 4.5e-7, 1e-8, 0.2, 0},  /* q 0.45: 0.091 > 0.022 */
      {3e-8, 1.5e-8, 1e-8, 0.2, 1},  /* q 0.5 just above ftol */
      {1e-3, 5e-4, 1e-8, 0.2, 0},    /* q 0.5 far above */
      {1e-6, 1.2e-6, 1e-8, 0.2, 0},  /* no decrease */
      {1e-6, 1e-7, 1e-8, 0.0, 0},    /* exact Newton */
      {1e-6, NAN, 1e-8, 0.2, 0},     /* not finite */
  };
  unsigned seed = 777u;
  int bad = 0, i, nk = 0, nc = 0;
  for (i = 0; i < (int)(sizeof c / sizeof c[0]); i++) {
    const int k = mrt_newton_chord_keep(c[i].fn, c[i].fnew, c[i].ftol,
                                        c[i].rate);
    if (k != c[i].keep) {
      printf("  fn %g fnew %g ftol %g rate %g: keep %d, want %d\n", c[i].fn,
             c[i].fnew, c[i].ftol, c[i].rate, k, c[i].keep);
      bad++;
    }
  }
  for (i = 0; i < 20000; i++) {
    const double ftol = 1e-8, rate = 0.2;
    const double fnew = ftol * pow(10.0, 4.0 * urand(&seed) + 1e-3);
    const double q = pow(10.0, -2.0 * urand(&seed)) * 1.2;
    const double fn = fnew / q, r3 = q * q * q, lim = ftol / fnew;
    int want, k;
    if (fabs(r3 - lim) <= 1e-9 * lim || fabs(q - rate) <= 1e-12)
      continue;
    want = q <= rate || (q < 1.0 && r3 <= lim);
    k = mrt_newton_chord_keep(fn, fnew, ftol, rate);
    nc++;
    nk += k;
    if (k != want) {
      if (bad < 10)
        printf("  fn %.17g fnew %.17g: keep %d, want %d\n", fn, fnew, k,
               want);
      bad++;
    }
  }
  printf("chord rule: %d random cases, %d keep, %d wrong\n", nc, nk, bad);
  return bad;
}

int main(int argc, char **argv) {
  int bad;
  if (argc >= 3 && strcmp(argv[1], "ext") == 0 && tu_problem(argv[2]))
    bad = run_ext(tu_problem(argv[2]));
  else if (argc >= 2 && strcmp(argv[1], "guess") == 0)
    bad = run_guess();
  else if (argc >= 2 && strcmp(argv[1], "chord") == 0)
    bad = run_chord();
  else {
    fprintf(stderr, "usage: %s ext PROBLEM | guess | chord\n", argv[0]);
    return 2;
  }
  printf("%s\n", bad ? "FAIL" : "ok");
  return bad ? 1 : 0;
}
