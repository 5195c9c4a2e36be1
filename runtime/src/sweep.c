/*
 * sweep.c -- natural-parameter continuation over one parameter.
 *
 * Design: each planned value starts from the previous converged solution
 * and its adapted mesh, moved by the predictor of make_guess (on a
 * smooth stretch the Hermite-Birkhoff polynomial through the last three
 * solutions of one mesh and the last three tangents' slopes; the cubic
 * Hermite through the last two solutions and their tangents; after a
 * mesh change the integral of the last three tangents' slopes; or the
 * quadratic through the last tangent and the two solutions), falling
 * back to the secant and then to the plain previous solution when a
 * guess fails.  With tangents the solver keeps its factors across steps: the
 * tangent's factorization at a solution (which gives that step's
 * determinant sign) starts the next step's Newton.  On a smooth stretch
 * up to two points in a row get no tangent (`skip`: no Jacobian, no
 * factorization): their continuity tests are one-sided (the second one's
 * against the tangent two points back, else its own tangent decides),
 * and their determinant signs are computed only when the next known sign
 * differs, to place the change between them.  Where the last two
 * points' interval defects, extrapolated, would exceed 0.8 rtol, the
 * guess gets the mesh pass on those predictions before its solve; where
 * the mesh equidistributed for 0.1 rtol by them has an eighth fewer
 * nodes, it gets that mesh (pre_refine: the solver itself merges only in
 * a pass that refines).  A failed step is
 * halved up to
 * opt->max_halvings times; converged intermediate values only serve as
 * guesses, run->steps holds the planned values.  Natural-parameter
 * continuation cannot follow a fold, so instead of silently jumping to
 * another branch it stops with MRT_EFOLD when the sign of the collocation
 * determinant changes or the solution changes much faster per parameter
 * step than before; the suspicious step is not kept.  The continuity test
 * (the secant along the tangents) measures in scales that follow the
 * branch (the running maximum of each component's magnitude), the jump
 * test in the first solution's (consecutive rates in one norm).
 */
#include "mrt_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

int mrt_run_push(mrt_run *run, double value, const double *par, int n_param,
                 const mrt_solution *sol, int halvings) {
  mrt_step *st;
  if (run->n_steps == run->cap) {
    int nc = run->cap ? 2 * run->cap : 16;
    mrt_step *ns = realloc(run->steps, sizeof(mrt_step) * (size_t)nc);
    if (!ns)
      return MRT_ENOMEM;
    run->steps = ns;
    run->cap = nc;
  }
  st = &run->steps[run->n_steps];
  memset(st, 0, sizeof *st);
  st->value = value;
  st->halvings = halvings;
  st->event_output = -1;
  st->par = malloc(sizeof(double) * (n_param ? (size_t)n_param : 1));
  if (!st->par)
    return MRT_ENOMEM;
  if (n_param)
    memcpy(st->par, par, sizeof(double) * (size_t)n_param);
  if (mrt_solution_copy(&st->sol, sol)) {
    free(st->par);
    return MRT_ENOMEM;
  }
  run->n_steps++;
  return MRT_OK;
}

void mrt_run_free(mrt_run *run) {
  int i;
  if (!run)
    return;
  for (i = 0; i < run->n_steps; i++) {
    free(run->steps[i].par);
    mrt_solution_free(&run->steps[i].sol);
  }
  free(run->steps);
  run->steps = NULL;
  run->n_steps = run->cap = 0;
  if (run->prep) {
    mrt_run_free(run->prep);
    free(run->prep);
    run->prep = NULL;
  }
  if (run->view) {
    mrt_view_free(run->view);
    free(run->view);
    run->view = NULL;
  }
  run->stage = NULL;
}

/* Value of b at the nodes of a (b's own node values when meshes agree). */
static void on_mesh(const mrt_problem *P, const mrt_view *W,
                    const double *bpar, const mrt_solution *a,
                    const mrt_solution *b, double *out, double *work) {
  const int n = a->n_state;
  mrt_solution bb; /* b as the problem sees it (the view's map) */
  const double *bp;
  int k, p, hint = -1;
  if (mrt_solution_same_mesh(a, b)) {
    memcpy(out, b->y, sizeof(double) * (size_t)a->n_total * n);
    return;
  }
  bp = mrt_view_sol(W, bpar, b, &bb, work + 2 * n + 2 * a->n_phase);
  for (k = 0; k < a->n_phase; k++)
    for (p = a->off[k]; p < a->off[k + 1]; p++)
      mrt_solution_eval_tau_at(P, bp, &bb, k, a->tau[p], out + (size_t)p * n,
                               work, &hint);
}

/* Scaled max-norm distance between a and b (b taken on a's mesh).  The
 * scales sc [n + nu] are fixed for the whole sweep, so the change per
 * parameter step of consecutive steps is compared in one norm. */
static double distance(const mrt_problem *P, const mrt_view *W,
                       const double *bpar, const mrt_solution *a,
                       const mrt_solution *b, const double *sc, double *tmp,
                       double *work) {
  const int n = a->n_state, N = a->n_total, nu = a->n_unknown;
  double d = 0.0;
  int j, p, u;
  on_mesh(P, W, bpar, a, b, tmp, work);
  for (j = 0; j < n; j++)
    for (p = 0; p < N; p++) {
      double v = fabs(a->y[(size_t)p * n + j] - tmp[(size_t)p * n + j]) / sc[j];
      if (v > d)
        d = v;
    }
  for (u = 0; u < nu; u++) {
    double v = fabs(a->unk[u] - b->unk[u]) / sc[n + u];
    if (v > d)
      d = v;
  }
  return d;
}

/* max(1, max |y_j|) per state and max(1, |u|) per unknown of s; with
 * grow, a running maximum over the branch: a scale changes only when
 * the magnitude exceeds it by more than 20% (the scales set the size of
 * the norm's components, not more; the tangents are renormalized after
 * every change).  Returns whether a scale changed. */
static int set_scales(const mrt_solution *s, double *sc, int grow) {
  const int n = s->n_state;
  int j, p, u, changed = 0;
  for (j = 0; j < n; j++) {
    double m = 1.0;
    for (p = 0; p < s->n_total; p++)
      if (fabs(s->y[(size_t)p * n + j]) > m)
        m = fabs(s->y[(size_t)p * n + j]);
    if (!grow || m > 1.2 * sc[j]) {
      changed |= m != sc[j];
      sc[j] = m;
    }
  }
  for (u = 0; u < s->n_unknown; u++) {
    double m = fabs(s->unk[u]) > 1.0 ? fabs(s->unk[u]) : 1.0;
    if (!grow || m > 1.2 * sc[n + u]) {
      changed |= m != sc[n + u];
      sc[n + u] = m;
    }
  }
  return changed;
}

/* at most two points in a row without a tangent (each on a smooth
 * stretch, its Newton on the factors of the last tangent); no more: a
 * sign change is placed by factoring at cur and prev, the only solutions
 * kept besides prev2 (three in a row measured: -0.5% on ./pull) */
#define SKIP_MAX 2

typedef struct sweep_ctx {
  const mrt_problem *P; /* the problem (its callbacks) */
  const mrt_view *W;    /* the free-parameter map of the run, or NULL */
  const mrt_options *opt;
  mrt_solver *S;
  int n_param, param;
  double *pv, *pcur, *pprev; /* parameter vectors */
  mrt_solution cur, prev, g;
  int have_prev;
  /* the solution before prev, at vprev3 (have_prev2), for the predictor */
  mrt_solution prev2;
  double vprev3;
  int have_prev2;
  double vcur, vprev;
  double *tmp, *work;
  unsigned char *shared; /* [cap_tmp] nodes of cur another mesh shares */
  /* [n + nu + 1] scales, the parameter's last: sc of the tangents and
   * the continuity test (arc.c), a running maximum of the branch's
   * magnitudes; scd of the jump test's distances, fixed at the first
   * solution so that consecutive steps' rates compare in one norm */
  double *sc, *scd;
  size_t cap_tmp;
  /* with parameter Jacobians: every solve is bordered with the row e_p
   * (so the pattern never changes), and each step's tangent dx/dp is
   * compared with the previous one (the branch must stay continuous) */
  int bordered;
  mrt_solution tcur, tnew; /* unit tangents of cur and of the trial */
  double tpcur, tpnew;
  int have_tan;
  mrt_solution tprev; /* prev's unit tangent (have_tprev) */
  double tpprev;
  int have_tprev;
  mrt_solution tprev2; /* the unit tangent of the solution before prev, */
  double tpprev2, vprev2; /* at vprev2 (have_tprev2) */
  int have_tprev2;
  /* tangent skipping: tcur and tprev are of the values vt0 and vt1 (vcur
   * and vprev, or older ones when lag > 0: the last lag points, at most
   * SKIP_MAX, have no tangent of their own); det_last is the last known
   * determinant sign, skip_idx[j] the run's step of the j-th point
   * without one since (-1: not kept, a halved step's) */
  double vt0, vt1;
  int lag, det_last, skip_idx[SKIP_MAX], skip_on;
  /* the interval defects of cur's and prev's last mesh passes (nd_*:
   * their counts, -1 none), for the mesh adapted ahead (pre_refine) */
  double *dcur, *dprev;
  int nd_cur, nd_prev, preref;
  /* their capacities, and pre_refine's predicted defects [cap_pred] */
  size_t cap_dcur, cap_dprev, cap_pred;
  double *pred;
} sweep_ctx;

/* *p at a capacity of at least need doubles (geometric growth, so a
 * refining sweep reallocates a few times only); 1 on no memory. */
static int grow_doubles(double **p, size_t *cap, size_t need) {
  size_t c = *cap + *cap / 2;
  double *t;
  if (need <= *cap && *p)
    return 0;
  if (c < need)
    c = need;
  if (c < 1)
    c = 1;
  if (!(t = realloc(*p, sizeof(double) * c)))
    return 1;
  *p = t;
  *cap = c;
  return 0;
}

/* g = wv0 c + (p1 ? wv1 p1 : 0) + (p2 ? wv2 p2 : 0) + ws0 t / tp
 *     + ws1 s1 + ws2 s2, summed left to right (the predictor's
 * combination, make_guess); in SSE2 pairs, each entry with the same
 * operations in the same order as the scalar loop. */
static void guess_comb(double *restrict g, const double *restrict c,
                       const double *restrict p1, const double *restrict p2,
                       const double *restrict t, double tp,
                       const double *restrict s1, const double *restrict s2,
                       const double *wv, const double *ws, size_t N) {
  size_t i = 0;
#if defined(__SSE2__)
  const __m128d w0 = _mm_set1_pd(wv[0]), w1 = _mm_set1_pd(wv[1]),
                w2 = _mm_set1_pd(wv[2]), v0 = _mm_set1_pd(ws[0]),
                v1 = _mm_set1_pd(ws[1]), v2 = _mm_set1_pd(ws[2]),
                tq = _mm_set1_pd(tp), z = _mm_setzero_pd();
  for (; i + 2 <= N; i += 2) {
    __m128d a = _mm_mul_pd(w0, _mm_loadu_pd(c + i));
    a = _mm_add_pd(a, p1 ? _mm_mul_pd(w1, _mm_loadu_pd(p1 + i)) : z);
    a = _mm_add_pd(a, p2 ? _mm_mul_pd(w2, _mm_loadu_pd(p2 + i)) : z);
    a = _mm_add_pd(a, _mm_div_pd(_mm_mul_pd(v0, _mm_loadu_pd(t + i)), tq));
    a = _mm_add_pd(a, _mm_mul_pd(v1, _mm_loadu_pd(s1 + i)));
    a = _mm_add_pd(a, _mm_mul_pd(v2, _mm_loadu_pd(s2 + i)));
    _mm_storeu_pd(g + i, a);
  }
#endif
  for (; i < N; i++)
    g[i] = wv[0] * c[i] + (p1 ? wv[1] * p1[i] : 0.0) +
           (p2 ? wv[2] * p2[i] : 0.0) + ws[0] * t[i] / tp + ws[1] * s1[i] +
           ws[2] * s2[i];
}

/* Adapt the guess X->g's mesh before its solve from the interval
 * defects of prev and cur (one mesh), extrapolated linearly to v: the
 * solver's mesh pass on those predictions (mrt_solver_premesh), as the
 * pass after Newton on the old mesh would most likely have done.
 *  - Refining ahead: where a prediction exceeds PREREF rtol, one node
 *    (those intervals counted above rtol), and merges by the pass's rule.
 *  - Coarsening: where none does, the equidistributing mesh for defects
 *    of 0.1 rtol (mrt_mesh_equi, docs/runtime.md), but only when it has
 *    at least MRT_COARSEN_DROP(N) fewer of the N nodes (an eighth, and
 *    2): a mesh change costs the next point a fresh Jacobian and its
 *    tangent, so it is made in a few large moves.  The solver merges
 *    only in a pass that refines, so without this a branch would keep a
 *    mesh finer than it needs for good: the spec's initial mesh, or one
 *    refined for a part of the branch left behind.
 * Either way the solve still judges the solution on the new mesh (and
 * refines it where needed), so a wrong prediction costs work, not
 * accuracy.  Returns -1 on no memory, 1 when the mesh changed. */
#define PREREF 0.8
static int pre_refine(sweep_ctx *X, double v) {
  const int m = X->cur.n_phase, N = X->cur.n_total;
  const double rtol = PREREF * X->opt->rtol;
  double f, *pred;
  int p, add = 0, min_drop = 0;
  if (!X->preref || !X->have_prev || X->nd_cur != N - m ||
      X->nd_prev != N - m || X->vcur == X->vprev ||
      !mrt_solution_same_mesh(&X->prev, &X->cur) ||
      !mrt_solution_same_mesh(&X->g, &X->cur))
    return 0;
  if (grow_doubles(&X->pred, &X->cap_pred, (size_t)(N - m)))
    return -1;
  pred = X->pred;
  f = (v - X->vcur) / (X->vcur - X->vprev);
  for (p = 0; p < N - m; p++) {
    double d = X->dcur[p] + f * (X->dcur[p] - X->dprev[p]);
    if (d > rtol)
      add++;
    pred[p] = d > rtol ? fmax(d, 1.0001 * X->opt->rtol) : fmax(d, 0.0);
  }
  if (!add) /* coarsening only */
    min_drop = MRT_COARSEN_DROP(N);
  return mrt_solver_premesh(X->S, X->pv, &X->g, pred, min_drop);
}

/* Keep the solver's defects of the new cur (after the shift). */
static int keep_defects(sweep_ctx *X) {
  int nint;
  const double *d = mrt_solver_defects(X->S, &nint);
  double *t = X->dprev;
  size_t c = X->cap_dprev;
  X->dprev = X->dcur;
  X->cap_dprev = X->cap_dcur;
  X->nd_prev = X->nd_cur;
  X->dcur = t;
  X->cap_dcur = c;
  if (grow_doubles(&X->dcur, &X->cap_dcur, (size_t)(nint > 0 ? nint : 1)))
    return 1;
  memcpy(X->dcur, d, sizeof(double) * (size_t)nint);
  X->nd_cur = nint;
  return 0;
}

/* The bordered row e_p that holds the parameter at v (base sol). */
static mrt_arc natural_arc(sweep_ctx *X, const mrt_solution *sol, double v) {
  mrt_arc A;
  A.param = X->param;
  A.sc = X->sc;
  A.base = sol;
  A.base_p = v;
  A.tan = NULL;
  A.tan_p = 0.0;
  A.ds = 0.0;
  A.view = X->W;
  X->pv[X->param] = v;
  return A;
}

/* Solve at parameter value v (X->pv[param] = v) from the guess sol. */
static int solve_at(sweep_ctx *X, double v, mrt_solution *sol,
                    mrt_report *rep) {
  mrt_arc A;
  if (!X->bordered)
    return mrt_solve(X->S, X->pv, sol, rep);
  A = natural_arc(X, sol, v);
  return mrt_solve_arc(X->S, X->pv, sol, &A, rep);
}

/* Unit tangent (dx/dp, 1) of the converged sol at v into t, *tp.  The
 * bordered system is factored afresh at sol (the solver keeps those
 * factors for the next step's Newton), so its determinant sign is sol's:
 * it goes into sol's stats. */
static int tangent_at(sweep_ctx *X, double v, mrt_solution *sol,
                      mrt_solution *t, double *tp) {
  mrt_arc A = natural_arc(X, sol, v);
  mrt_report rep;
  int det;
  if (mrt_solver_bordered(X->S, X->pv, sol, &A, 0, t, tp, &det, &rep))
    return 1;
  sol->stats.det_sign = det;
  return mrt_arc_normalize(&A, t, tp, 1.0);
}

/* The kept tangents as unit vectors in the present scales (the scales
 * grew with the branch's magnitudes): their parameter parts |dp/ds| are
 * compared with one another and the continuity test takes them as unit
 * directions.  Returns 1 on a zero or non-finite norm. */
static int rescale_tangents(sweep_ctx *X) {
  mrt_arc A;
  memset(&A, 0, sizeof A);
  A.param = X->param;
  A.sc = X->sc;
  A.view = X->W;
  if (X->have_tan && mrt_arc_normalize(&A, &X->tcur, &X->tpcur, 1.0))
    return 1;
  if (X->have_tprev && mrt_arc_normalize(&A, &X->tprev, &X->tpprev, 1.0))
    return 1;
  if (X->have_tprev2 && mrt_arc_normalize(&A, &X->tprev2, &X->tpprev2, 1.0))
    return 1;
  return 0;
}

/* Is the trial g at v continuous with the branch through cur?  The secant
 * between them must point along the tangents at both ends (within 0.35
 * rad, each judged on its own mesh, beyond the discretisation noise of
 * 50 rtol in the scaled norm of arc.c): a step that lands on another
 * branch (over two folds of an S, where det J keeps its sign) fails. */
static int continuous(sweep_ctx *X, double v, int use_a, int use_b) {
  mrt_arc A;
  double dist;
  A.param = X->param;
  A.sc = X->sc;
  A.base = NULL;
  A.tan = NULL;
  A.view = X->W;
  return mrt_arc_turn(&A, X->P, 50.0 * X->opt->rtol, X->pcur, &X->cur,
                      X->vcur, use_a ? &X->tcur : NULL, X->tpcur, X->pv, &X->g,
                      v, use_b ? &X->tnew : NULL,
                      X->tpnew, v > X->vcur ? 1.0 : -1.0, &dist) >= 0.0;
}

/* dx/dp of the tangent b (b's x part over its parameter part bp, on b's
 * own mesh) at the nodes of a, into out, given dx/dp on a's mesh as the
 * tangent va over vp: b's values at the nodes the meshes share, and at a
 * node of a that b lacks (a refinement adds a few) va/vp plus the
 * difference b/bp - va/vp interpolated in tau (cubic Lagrange through
 * the two nearest shared nodes on each side; fewer where fewer exist).
 * The difference of the slopes of two nearby points of the branch is
 * smooth and O(step) small; each slope's own discretisation error changes
 * only slowly along the branch, so a change of mesh costs the predictor
 * little.  Uses `shared` [a->n_total]. */
/* y = x / d entry by entry (in SSE2 pairs: a divpd is two divsd's
 * results) */
static void vdiv(double *restrict y, const double *restrict x, double d,
                 size_t N) {
  size_t i = 0;
#if defined(__SSE2__)
  const __m128d dv = _mm_set1_pd(d);
  for (; i + 2 <= N; i += 2)
    _mm_storeu_pd(y + i, _mm_div_pd(_mm_loadu_pd(x + i), dv));
#endif
  for (; i < N; i++)
    y[i] = x[i] / d;
}

void mrt_slope_on_mesh(const mrt_solution *a, const mrt_solution *b,
                       double bp, const mrt_solution *va, double vp,
                       double *out, unsigned char *shared) {
  const int n = a->n_state;
  const size_t NN = (size_t)a->n_total * n;
  int k, p, j, hint = -1;
  if (mrt_solution_same_mesh(a, b)) {
    vdiv(out, b->y, bp, NN);
    return;
  }
  for (k = 0; k < a->n_phase; k++)
    for (p = a->off[k]; p < a->off[k + 1]; p++) {
      double u;
      int lo = mrt_solution_interval_at(b, k, a->tau[p], &hint, &u);
      shared[p] = u == 0.0 || u == 1.0;
      if (shared[p]) {
        vdiv(out + (size_t)p * n, b->y + (size_t)(u == 0.0 ? lo : lo + 1) * n,
             bp, (size_t)n);
      }
    }
  for (k = 0; k < a->n_phase; k++)
    for (p = a->off[k]; p < a->off[k + 1]; p++) {
      int nb[4], c = 0, q, r, got;
      double w[4];
      if (shared[p])
        continue;
      /* up to two shared nodes on each side (the phase ends are shared) */
      for (q = p - 1, got = 0; q >= a->off[k] && got < 2; q--)
        if (shared[q])
          nb[c++] = q, got++;
      for (q = p + 1, got = 0; q < a->off[k + 1] && got < 2; q++)
        if (shared[q])
          nb[c++] = q, got++;
      for (q = 0; q < c; q++) {
        w[q] = 1.0;
        for (r = 0; r < c; r++)
          if (r != q)
            w[q] *= (a->tau[p] - a->tau[nb[r]]) /
                    (a->tau[nb[q]] - a->tau[nb[r]]);
      }
      for (j = 0; j < n; j++) {
        double d = 0.0;
        for (q = 0; q < c; q++)
          d += w[q] * (out[(size_t)nb[q] * n + j] -
                       va->y[(size_t)nb[q] * n + j] / vp);
        out[(size_t)p * n + j] = va->y[(size_t)p * n + j] / vp + d;
      }
    }
}

static int ensure_tmp(sweep_ctx *X, size_t need) {
  double *t;
  unsigned char *u;
  if (need <= X->cap_tmp)
    return MRT_OK;
  t = realloc(X->tmp, sizeof(double) * need);
  if (!t)
    return MRT_ENOMEM;
  X->tmp = t;
  u = realloc(X->shared, need);
  if (!u)
    return MRT_ENOMEM;
  X->shared = u;
  X->cap_tmp = need;
  return MRT_OK;
}

/* May the last three tangents be extrapolated?  Their parameter parts
 * (the branch's slope dp/ds) must stay away from a turn and vary by at
 * most 1.5x, and the three parameter values differ: near a fold the
 * slopes dx/dp grow like (v_f - v)^(-1/2), and a polynomial through them
 * overshoots onto the branch beyond (geometry.tube_sweep_stops). */
static int smooth_slopes(const sweep_ctx *X) {
  const double a = fabs(X->tpcur), b = fabs(X->tpprev), c = fabs(X->tpprev2);
  const double lo = fmin(a, fmin(b, c)), hi = fmax(a, fmax(b, c));
  return lo > 0.05 && hi <= 1.5 * lo && X->vt1 != X->vt0 &&
         X->vprev2 != X->vt1 && X->vprev2 != X->vt0;
}

/* Weights of the Hermite-Birkhoff predictor: the polynomial of degree
 * nv + ns - 1 through values at the points vv[nv] and slopes at vs[ns],
 * evaluated at v, is sum wv[i] value_i + sum ws[j] slope_j.  Solved as
 * A^T w = phi (A: the conditions on the monomials in (x - vv[0]) / H,
 * phi: the monomials at v) by elimination with partial pivoting; at most
 * 6 conditions.  Returns 1 when the points make A singular. */
int mrt_predict_weights(int nv, const double *vv, int ns, const double *vs,
                        double v, double *wv, double *ws) {
  const int D = nv + ns;
  double M[6][7], H = fabs(v - vv[0]);
  int r, c, k;
  if (D > 6 || !(H > 0.0))
    return 1;
  /* M = A^T | phi: column r of A^T is condition r */
  for (r = 0; r < D; r++) {
    for (c = 0; c < D; c++) {
      double x;
      if (c < nv) {
        x = (vv[c] - vv[0]) / H;
        M[r][c] = pow(x, r);
      } else {
        x = (vs[c - nv] - vv[0]) / H;
        M[r][c] = r == 0 ? 0.0 : r * pow(x, r - 1) / H;
      }
    }
    M[r][D] = pow((v - vv[0]) / H, r);
  }
  for (k = 0; k < D; k++) {
    int pk = k;
    for (r = k + 1; r < D; r++)
      if (fabs(M[r][k]) > fabs(M[pk][k]))
        pk = r;
    if (!(fabs(M[pk][k]) > 1e-300))
      return 1;
    if (pk != k)
      for (c = 0; c <= D; c++) {
        double t = M[k][c];
        M[k][c] = M[pk][c];
        M[pk][c] = t;
      }
    for (r = k + 1; r < D; r++) {
      double f = M[r][k] / M[k][k];
      for (c = k; c <= D; c++)
        M[r][c] -= f * M[k][c];
    }
  }
  for (k = D - 1; k >= 0; k--) {
    double t = M[k][D];
    for (c = k + 1; c < D; c++)
      t -= M[k][c] * (c < nv ? wv[c] : ws[c - nv]);
    t /= M[k][k];
    if (k < nv)
      wv[k] = t;
    else
      ws[k - nv] = t;
  }
  return 0;
}

/* Guess for value v, by `mode`:
 *   0  the current solution;
 *   1  moved along the secant through prev and cur;
 *   2  from the tangents' slopes dx/dp: with the last three tangents
 *      and smooth_slopes, the Hermite-Birkhoff quartic through prev and
 *      cur with the three slopes when prev shares cur's mesh, else the
 *      cubic through cur with the three slopes (older slopes carried
 *      onto cur's mesh by mrt_slope_on_mesh; prev's values would bring
 *      its discretisation error on the old mesh, 5x at one step on);
 *      otherwise the cubic Hermite through prev and cur with their
 *      slopes when both share cur's mesh, else the quadratic through
 *      cur with cur's slope, through prev too when there is one.  Errors
 *      O(dv^5), O(dv^4), O(dv^4), O(dv^3) against the secant's O(dv^2):
 *      on ./pull Newton starts at a scaled residual of 4e-6, 3e-5,
 *      1.4e-5 and 1e-4.
 * Returns 1 (no guess made) when the mode does not apply. */
static int make_guess(sweep_ctx *X, double v, int mode) {
  const int n = X->cur.n_state, nu = X->cur.n_unknown;
  size_t i, NN = (size_t)X->cur.n_total * n;
  const double d = v - X->vcur, dp = X->vprev - X->vcur;
  double w;
  if (mode == 1 && (!X->have_prev || X->vcur == X->vprev))
    return 1;
  /* the tangent must be of cur, on its mesh, and not near a turn (there
   * dx/dp is huge and the quadratic useless) */
  if (mode == 2 && (!X->have_tan || !(fabs(X->tpcur) > 0.05) ||
                    !mrt_solution_same_mesh(&X->tcur, &X->cur) ||
                    X->tcur.n_unknown != nu))
    return 1;
  mrt_solution_free(&X->g);
  if (mrt_solution_copy(&X->g, &X->cur))
    return -1;
  if (mode == 0)
    return 0;
  if (ensure_tmp(X, 3 * NN + 1))
    return -1;
  if (X->have_prev)
    on_mesh(X->P, X->W, X->pprev, &X->cur, &X->prev, X->tmp, X->work);
  if (mode == 1) {
    w = d / (X->vcur - X->vprev);
    for (i = 0; i < NN; i++)
      X->g.y[i] += w * (X->cur.y[i] - X->tmp[i]);
    for (i = 0; i < (size_t)nu; i++)
      X->g.unk[i] += w * (X->cur.unk[i] - X->prev.unk[i]);
    return 0;
  }
  if (X->have_tprev && X->have_tprev2 && X->tprev.n_unknown == nu &&
      X->tprev2.n_unknown == nu && smooth_slopes(X)) {
    /* Hermite-Birkhoff: the quintic through cur, prev and prev2 with the
     * three last slopes when all three share cur's mesh (on `./pull`'s
     * smooth stretch Newton then starts 3-10x closer than from the
     * quartic: docs/performance.md, "Grading at a singular end"), the
     * quartic through cur and prev when prev does, else the cubic through cur
     * with the three slopes (no solution value of another mesh enters:
     * the Hermite would extrapolate prev's discretisation error on the
     * old mesh, times 5 at t = 2); slopes of other meshes are carried
     * onto cur's by mrt_slope_on_mesh */
    const int same = X->have_prev &&
                     mrt_solution_same_mesh(&X->prev, &X->cur);
    const int same2 = same && X->have_prev2 &&
                      mrt_solution_same_mesh(&X->prev2, &X->cur);
    const int nv = same2 ? 3 : same ? 2 : 1;
    double vv[3], vs[3], wv[3], ws[3];
    double *s1 = X->tmp + NN, *s2 = X->tmp + 2 * NN;
    vv[0] = X->vcur;
    vv[1] = X->vprev;
    vv[2] = X->vprev3;
    vs[0] = X->vt0;
    vs[1] = X->vt1;
    vs[2] = X->vprev2;
    if (!mrt_predict_weights(nv, vv, 3, vs, v, wv, ws)) {
      mrt_slope_on_mesh(&X->cur, &X->tprev, X->tpprev, &X->tcur, X->tpcur, s1,
                    X->shared);
      mrt_slope_on_mesh(&X->cur, &X->tprev2, X->tpprev2, &X->tcur, X->tpcur, s2,
                    X->shared);
      guess_comb(X->g.y, X->cur.y, same ? X->prev.y : NULL,
                 same2 ? X->prev2.y : NULL, X->tcur.y, X->tpcur, s1, s2, wv,
                 ws, NN);
      for (i = 0; i < (size_t)nu; i++)
        X->g.unk[i] = wv[0] * X->cur.unk[i] +
                      (same ? wv[1] * X->prev.unk[i] : 0.0) +
                      (same2 ? wv[2] * X->prev2.unk[i] : 0.0) +
                      ws[0] * X->tcur.unk[i] / X->tpcur +
                      ws[1] * X->tprev.unk[i] / X->tpprev +
                      ws[2] * X->tprev2.unk[i] / X->tpprev2;
      return 0;
    }
  }
  if (X->lag) /* the polynomials below take tcur as cur's own */
    return 1;
  if (X->have_prev && dp != 0.0 && X->have_tprev &&
      fabs(X->tpprev) > 0.05 && mrt_solution_same_mesh(&X->prev, &X->cur) &&
      mrt_solution_same_mesh(&X->tprev, &X->cur)) {
    /* the cubic Hermite through prev and cur with both tangents' slopes */
    const double h = X->vcur - X->vprev, t = (v - X->vprev) / h;
    const double t2 = t * t, t3 = t2 * t;
    const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t;
    const double h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
    for (i = 0; i < NN; i++)
      X->g.y[i] = h00 * X->prev.y[i] + h01 * X->cur.y[i] +
                  h * (h10 * X->tprev.y[i] / X->tpprev +
                       h11 * X->tcur.y[i] / X->tpcur);
    for (i = 0; i < (size_t)nu; i++)
      X->g.unk[i] = h00 * X->prev.unk[i] + h01 * X->cur.unk[i] +
                    h * (h10 * X->tprev.unk[i] / X->tpprev +
                         h11 * X->tcur.unk[i] / X->tpcur);
    return 0;
  }
  {
    const int quad = X->have_prev && dp != 0.0;
    for (i = 0; i < NN; i++) {
      const double sl = X->tcur.y[i] / X->tpcur;
      const double c =
          quad ? (X->tmp[i] - X->cur.y[i] - sl * dp) / (dp * dp) : 0.0;
      X->g.y[i] += d * sl + c * d * d;
    }
    for (i = 0; i < (size_t)nu; i++) {
      const double sl = X->tcur.unk[i] / X->tpcur;
      const double c =
          quad ? (X->prev.unk[i] - X->cur.unk[i] - sl * dp) / (dp * dp) : 0.0;
      X->g.unk[i] += d * sl + c * d * d;
    }
  }
  return 0;
}

void mrt_report_set(mrt_report *rep, int status, const char *msg) {
  size_t l = strlen(msg);
  if (l >= sizeof rep->message)
    l = sizeof rep->message - 1;
  rep->status = status;
  memcpy(rep->message, msg, l);
  rep->message[l] = 0;
}

/* The determinant sign at sol (cur or prev, at v), a point kept without
 * a tangent of its own: its factorization (the tangent's), 0 when that
 * fails. */
static int sign_at(sweep_ctx *X, double v, mrt_solution *sol) {
  X->pv[X->param] = v;
  if (tangent_at(X, v, sol, &X->tnew, &X->tpnew))
    return 0;
  return sol->stats.det_sign;
}

/* Give run step idx (if kept: >= 0) the determinant sign sg. */
static void set_sign(mrt_run *run, int idx, int sg) {
  if (idx >= 0 && idx < run->n_steps)
    run->steps[idx].sol.stats.det_sign = sg;
}

/* Drop the run's last kept step; returns it (its storage freed). */
static mrt_step *drop_last_step(mrt_run *run) {
  mrt_step *sp = &run->steps[--run->n_steps];
  free(sp->par);
  mrt_solution_free(&sp->sol);
  return sp;
}

int mrt_sweep_from(const mrt_problem *P, const mrt_options *opt,
                   mrt_start *start, const mrt_sweep *sw, mrt_run *run,
                   mrt_progress_fn progress, void *progress_data) {
  mrt_options defopt;
  sweep_ctx X;
  mrt_report rep;
  mrt_sweep one = {-1, 0.0, 0.0, 0}, swl;
  const char *pname = "?";
  double t0 = mrt_now(), ratio_prev = 0.0;
  double r1 = 0.0, v1 = 0.0, r2 = 0.0, v2 = 0.0; /* last two rates, where */
  int i, st = MRT_OK, steps, n_param, reported = 0; /* steps reported final */
  char msg[1400];
  memset(run, 0, sizeof *run);
  memset(&X, 0, sizeof X);
  /* the run's numbering: the view's (a stage's) or the problem's own */
  run->P = start->view ? &start->view->V : P;
  run->failed_step = -1;
  run->failed_value = NAN;
  if (!sw)
    sw = &one;
  run->sweep = *sw;
  if (!opt) {
    mrt_options_default(&defopt, P);
    opt = &defopt;
  }
  X.S = mrt_solver_new(P, opt, &run->rep);
  if (!X.S)
    return run->rep.status;
  if (mrt_solver_set_view(X.S, start->view, &run->rep)) {
    mrt_solver_free(X.S);
    return run->rep.status;
  }
  n_param = P->n_param;
  /* from = NaN: start at the parameter's value (after any stage) */
  if (sw->param >= n_param || sw->param < -1 ||
      (sw->param >= 0 && (sw->steps < 1 || isinf(sw->from) ||
                          !isfinite(sw->to)))) {
    mrt_solver_free(X.S);
    mrt_report_set(&run->rep, MRT_EUSAGE,
            "bad sweep: need a parameter index, finite from/to and at "
            "least 1 step");
    return MRT_EUSAGE;
  }
  steps = sw->param >= 0 ? sw->steps : 0;
  run->planned = steps + 1;
  X.P = P;
  X.W = start->view;
  X.opt = opt;
  X.n_param = n_param;
  X.param = sw->param;
  X.pv = malloc(sizeof(double) * 3 * (n_param ? (size_t)n_param : 1));
  X.work = malloc(sizeof(double) * (2 * (size_t)P->n_state + 2 * (size_t)P->n_phase +
                                    (size_t)n_param + P->n_unknown + 1));
  X.sc = malloc(sizeof(double) * 2 *
                ((size_t)P->n_state + (size_t)P->n_unknown + 1));
  if (!X.pv || !X.work || !X.sc) {
    st = MRT_ENOMEM;
    mrt_report_set(&run->rep, st, "out of memory");
    goto done;
  }
  X.scd = X.sc + P->n_state + P->n_unknown + 1;
  X.pcur = X.pv + (n_param ? n_param : 1);
  X.pprev = X.pcur + (n_param ? n_param : 1);
  if (n_param)
    memcpy(X.pv, start->par, sizeof(double) * (size_t)n_param);
  if (X.param >= 0)
    pname = run->P->params[X.param].name ? run->P->params[X.param].name
                                         : "?";
  /* step 0 from the start the plan made (the problem's guess, or the end
   * of its preparation stage) */
  X.cur = start->guess;
  memset(&start->guess, 0, sizeof start->guess);
  st = start->status;
  rep = start->rep;
  if (X.param >= 0) {
    if (!isnan(sw->from))
      X.pv[X.param] = sw->from; /* an explicit start wins over a carried value */
    swl = *sw;
    swl.from = X.pv[X.param];
    sw = &swl;
    run->sweep = swl;
  }
  X.bordered = X.param >= 0 && mrt_has_pjac(P);
  if (X.param >= 0) {
    X.sc[P->n_state + P->n_unknown] = fabs(sw->to - sw->from);
    if (!(X.sc[P->n_state + P->n_unknown] > 0.0))
      X.bordered = 0;
    else
      for (i = 0; i < P->n_state + P->n_unknown; i++)
        X.sc[i] = 1.0; /* until the first solution sets them */
  }
  /* bordered: the first solution's determinant sign comes from its
   * tangent's factorization, as every later point's does (the solve
   * would factor a fresh Jacobian for it first: 2.3% of the tube sweep) */
  mrt_solver_keep_factors(X.S, X.bordered);
  if (!st)
    st = solve_at(&X, X.param >= 0 ? X.pv[X.param] : 0.0, &X.cur, &rep);
  if (st) {
    run->failed_step = 0;
    run->failed_value = X.param >= 0 ? sw->from : NAN;
    if (X.param < 0) {
      run->rep = rep;
    } else {
      run->rep = rep;
      snprintf(msg, sizeof msg, "step 0 (%s = %g): %s", pname, sw->from,
               rep.message);
      mrt_report_set(&run->rep, MRT_ESTEP, msg);
    }
    st = run->rep.status;
    goto done;
  }
  if (n_param)
    memcpy(X.pcur, X.pv, sizeof(double) * (size_t)n_param);
  X.vcur = X.param >= 0 ? sw->from : 0.0;
  set_scales(&X.cur, X.sc, 0);
  memcpy(X.scd, X.sc, sizeof(double) * ((size_t)P->n_state + P->n_unknown + 1));
  if (X.bordered &&
      !tangent_at(&X, X.vcur, &X.cur, &X.tcur, &X.tpcur))
    X.have_tan = 1;
  X.vt0 = X.vcur;
  X.det_last = X.cur.stats.det_sign;
  X.skip_idx[0] = X.skip_idx[1] = -1;
  X.nd_cur = X.nd_prev = -1;
  /* the first solution's defects too (the tangent leaves them), so the
   * mesh can be adapted ahead from the third point on */
  if (keep_defects(&X))
    goto nomem;
#ifdef MRT_SOLVE_TRACE /* measurements: MRT_NO_SKIP=1 gives every point a
                        * tangent, MRT_NO_PREREF=1 adapts no mesh ahead */
  X.skip_on = getenv("MRT_NO_SKIP") == NULL;
  X.preref = getenv("MRT_NO_PREREF") == NULL;
#else
  X.skip_on = 1;
  X.preref = 1;
#endif
  /* with tangents: every step's tangent factors the Jacobian at the new
   * solution (and gives its determinant sign); the next step's Newton
   * starts from those factors */
  mrt_solver_keep_factors(X.S, X.have_tan);
  if ((st = mrt_run_push(run, X.vcur, X.pv, n_param, &X.cur, 0)))
    goto nomem;
  reported = 1;
  if (progress)
    progress(progress_data, 1, run->planned, X.vcur);

  for (i = 1; i <= steps; i++) {
    double T;
    if (opt->interrupt && *opt->interrupt) {
      snprintf(msg, sizeof msg,
               "interrupted after step %d of %d (%s = %g); the converged "
               "steps are kept",
               i - 1, steps, pname, X.vcur);
      mrt_report_set(&run->rep, MRT_EINTR, msg);
      run->failed_step = i;
      run->failed_value = NAN;
      st = MRT_EINTR;
      goto done;
    }
    T = i == steps ? sw->to
                          : sw->from + (sw->to - sw->from) * i / (double)steps;
    double d = T - X.vcur;
    int halv = 0, maxhalv = 0, skip;
    for (;;) {
      double v = X.vcur + d;
      int mode, gs;
      if (fabs(T - v) <= 1e-12 * (fabs(T) + fabs(d)))
        v = T;
      X.pv[X.param] = v;
      st = MRT_ENOCONV;
      for (mode = 2; mode >= 0; mode--) {
        if ((gs = make_guess(&X, v, mode)) < 0)
          goto nomem;
        if (gs > 0)
          continue;
        if (mode == 2 && pre_refine(&X, v) < 0)
          goto nomem;
        st = solve_at(&X, v, &X.g, &rep);
        if (st == MRT_OK || st == MRT_ENOMEM)
          break;
      }
      if (st == MRT_ENOMEM)
        goto nomem;
      skip = 0;
      if (st == MRT_OK && X.have_tan) {
        /* a point without a tangent of its own: on the held mesh, after
         * a point with one, its Newton on the previous tangent's factors
         * (no fresh Jacobian), the branch smooth, and not the last */
        skip = X.skip_on && X.lag < SKIP_MAX && v != sw->to &&
               X.have_tprev2 &&
               X.g.stats.jac_evals == 0 &&
               mrt_solution_same_mesh(&X.g, &X.cur) && smooth_slopes(&X);
        /* a second point in a row without a tangent is tested against
         * an older tangent at cur; where that does not vouch for it, its
         * own tangent decides, as for any point with one */
        int cont = skip ? continuous(&X, v, 1, 0) : 0;
        if (skip && !cont && X.lag > 0)
          skip = 0;
        if (skip ? !cont
                 : (tangent_at(&X, v, &X.g, &X.tnew, &X.tpnew) ||
                    !continuous(&X, v, !X.lag, 1))) {
          st = MRT_EFOLD;
          memset(&rep, 0, sizeof rep);
          rep.status = MRT_EFOLD;
          snprintf(rep.message, sizeof rep.message,
                   "the solution found at %s = %g is not continuous with the "
                   "branch (the secant to it and the tangents at its ends "
                   "differ by more than 0.35 rad)",
                   pname, v);
        }
      }
      if (st == MRT_OK) {
        int sa = X.det_last, sb = X.g.stats.det_sign;
        double dist, ratio;
        int jump;
        if (ensure_tmp(&X, (size_t)X.g.n_total * X.g.n_state + 1))
          goto nomem;
        dist = distance(P, X.W, X.pcur, &X.g, &X.cur, X.scd, X.tmp, X.work);
        ratio = dist / fabs(v - X.vcur);
        jump = ratio_prev > 0.0 && ratio > opt->jump_factor * ratio_prev &&
               dist > 10.0 * opt->rtol;
        if ((sa && sb && sa != sb) || jump) {
          double va = X.vcur, vb = v;
          run->failed_step = i;
          run->failed_value = T;
          if (!jump && X.lag) {
            /* the sign changed since the last point that had one: factor
             * at the points between (cur, and prev when lag = 2, kept
             * without a sign) to tell where the change lies; points after
             * it are not kept either */
            int sc = sign_at(&X, X.vcur, &X.cur), j;
#ifdef MRT_SOLVE_TRACE
            if (getenv("MRT_TRACE"))
              fprintf(stderr, "trace skip: sign %d -> %d at %g, %d at %g\n",
                      sa, sc, X.vcur, sb, v);
#endif
            if (sc && sc == sa) {
              for (j = 0; j < X.lag; j++)
                set_sign(run, X.skip_idx[j], sc);
            } else {
              va = X.vt0;
              vb = X.vcur;
              if (X.skip_idx[X.lag - 1] >= 0 &&
                  X.skip_idx[X.lag - 1] == run->n_steps - 1) {
                run->failed_step = i - 1;
                run->failed_value = drop_last_step(run)->value;
              }
              if (X.lag == 2) { /* before cur: prev tells which side */
                const int s1 = sign_at(&X, X.vprev, &X.prev);
#ifdef MRT_SOLVE_TRACE
                if (getenv("MRT_TRACE"))
                  fprintf(stderr, "trace skip: sign %d at %g (prev)\n", s1,
                          X.vprev);
#endif
                if (s1 && s1 == sa) {
                  set_sign(run, X.skip_idx[0], s1);
                  va = X.vprev;
                } else {
                  vb = X.vprev;
                  if (X.skip_idx[0] >= 0 &&
                      X.skip_idx[0] == run->n_steps - 1) {
                    run->failed_step = run->n_steps - 1;
                    run->failed_value = drop_last_step(run)->value;
                  }
                }
              }
            }
            X.skip_idx[0] = X.skip_idx[1] = -1;
          }
          if (!jump)
            snprintf(msg, sizeof msg,
                     "the branch turns or branches between %s = %g and %s = "
                     "%g: the sign of the collocation Jacobian determinant "
                     "changed there (a fold or a branch point); the solution "
                     "at %s = %g is not kept (it may lie on another branch); "
                     "`continue` follows the branch through it "
                     "(--continue %s=FROM:TO)",
                     pname, va, pname, vb, pname, vb, pname);
          else
            snprintf(msg, sizeof msg,
                     "the branch turns or jumps between %s = %g and %s = %g "
                     "(change per unit %s %.3g times that of the previous "
                     "step); the solution at %s = %g is not kept (it may lie "
                     "on another branch); `continue` follows the branch "
                     "through a fold (--continue %s=FROM:TO)",
                     pname, X.vcur, pname, v, pname, ratio / ratio_prev,
                     pname, v, pname);
          mrt_report_set(&run->rep, MRT_EFOLD, msg);
          st = MRT_EFOLD;
          if (!opt->quiet)
            fprintf(stderr, "memrt: %s\n", msg);
          goto done;
        }
        ratio_prev = ratio;
        r1 = r2;
        v1 = v2;
        r2 = ratio;
        v2 = 0.5 * (X.vcur + v);
        if (skip) { /* g keeps no tangent: tcur stays of vt0 */
          X.skip_idx[X.lag++] = v == T ? run->n_steps : -1;
        } else if (X.have_tan) { /* tprev2 <- tprev <- tcur <- tnew */
          mrt_solution tt = X.tprev2;
          X.tprev2 = X.tprev;
          X.tpprev2 = X.tpprev;
          X.have_tprev2 = X.have_tprev;
          X.vprev2 = X.vt1;
          X.tprev = X.tcur;
          X.tpprev = X.tpcur;
          X.vt1 = X.vt0;
          X.have_tprev = 1;
          X.tcur = X.tnew;
          X.tnew = tt;
          X.tpcur = X.tpnew;
          X.vt0 = v;
          X.det_last = sb;
          for (int j = 0; j < X.lag; j++)
            set_sign(run, X.skip_idx[j], sb); /* confirmed */
          X.lag = 0;
          X.skip_idx[0] = X.skip_idx[1] = -1;
        }
        /* shift: prev <- cur <- g */
        mrt_solution_free(&X.prev2);
        X.prev2 = X.prev;
        X.have_prev2 = X.have_prev;
        X.vprev3 = X.vprev;
        X.prev = X.cur;
        X.cur = X.g;
        memset(&X.g, 0, sizeof X.g);
        X.have_prev = 1;
        if (n_param) {
          memcpy(X.pprev, X.pcur, sizeof(double) * (size_t)n_param);
          memcpy(X.pcur, X.pv, sizeof(double) * (size_t)n_param);
        }
        X.vprev = X.vcur;
        X.vcur = v;
        if (set_scales(&X.cur, X.sc, 1) && rescale_tangents(&X))
          goto nomem;
        if (keep_defects(&X))
          goto nomem;
        if (v == T)
          break;
        /* recover the step size after a successful halved step */
        d = 2.0 * d;
        if (fabs(d) > fabs(T - X.vcur))
          d = T - X.vcur;
        if (halv > 0)
          halv--;
        continue;
      }
      halv++;
      if (halv > maxhalv)
        maxhalv = halv;
      if (halv > opt->max_halvings) {
        run->failed_step = i;
        run->failed_value = T;
        char hint[200] = "";
        int turns = rep.status == MRT_ENOCONV || rep.status == MRT_ESINGULAR ||
                    rep.status == MRT_EFOLD;
        /* near a fold the rate of change grows like (v_f - v)^(-1/2), so
         * 1/rate^2 is linear in v: extrapolate it to zero; an estimate
         * behind the last converged value would contradict it */
        if (r1 > 0.0 && r2 > 1.5 * r1 && v2 != v1) {
          double vf = (v2 * r2 * r2 - v1 * r1 * r1) / (r2 * r2 - r1 * r1);
          if ((vf - X.vcur) * (T - X.vcur) > 0.0 &&
              fabs(vf - X.vcur) <= fabs(T - X.vcur))
            snprintf(hint, sizeof hint,
                     " (the solution changed ever faster before; the fold is "
                     "estimated at %s = %.6g)", pname, vf);
        }
        if (turns)
          snprintf(msg, sizeof msg,
                   "step %d (%.64s = %g): no solution continuous with the "
                   "branch was found beyond %.64s = %.10g (the last converged "
                   "value), even with the step cut %d times: the branch most "
                   "likely turns there (a fold)%s; `continue` follows it "
                   "through (--continue %.64s=FROM:TO).  Last attempt: %.600s",
                   i, pname, T, pname, X.vcur, opt->max_halvings, hint, pname,
                   rep.message);
        else
          snprintf(msg, sizeof msg, "step %d (%s = %g): %s%s", i, pname, T,
                   rep.message,
                   opt->max_halvings > 0 ? " (also after halving the step)"
                                         : "");
        run->rep = rep;
        if (turns) /* no equation failed: the branch turns */
          run->rep.row_kind = run->rep.line = 0;
        mrt_report_set(&run->rep, MRT_ESTEP, msg);
        st = MRT_ESTEP;
        if (!opt->quiet)
          fprintf(stderr, "memrt: %s\n", msg);
        goto done;
      }
      if (!opt->quiet)
        fprintf(stderr, "memrt: step %d (%s = %g) failed, halving\n", i, pname,
                v);
#ifdef MRT_SOLVE_TRACE
      fprintf(stderr, "trace halving: st %d: %s\n", st, rep.message);
#endif
      d *= 0.5;
    }
    if ((st = mrt_run_push(run, T, X.pv, n_param, &X.cur, maxhalv)))
      goto nomem;
    if (progress) {
      /* kept points without a sign yet (the last ones) may still get a
       * sign or be dropped: reported once final (memrt.h) */
      int pending = 0;
      for (int j = 0; j < X.lag; j++)
        pending += X.skip_idx[j] >= 0;
      if (run->n_steps - pending > reported) {
        reported = run->n_steps - pending;
        progress(progress_data, reported, run->planned,
                 run->steps[reported - 1].value);
      }
    }
  }
  st = MRT_OK;
  memset(&run->rep, 0, sizeof run->rep);
  goto done;
nomem:
  st = MRT_ENOMEM;
  memset(&run->rep, 0, sizeof run->rep);
  mrt_report_set(&run->rep, st, "out of memory during the sweep");
done:
  if (X.lag && st != MRT_ENOMEM) {
    /* the sweep ends after kept points without a sign (a later step
     * failed): their own factorizations give them one, the last first; a
     * sign other than the last known one means a fold or branch point
     * before that point, so it is not kept; a point before one with the
     * last known sign has it too */
    int j;
    for (j = X.lag - 1; j >= 0; j--) {
      mrt_solution *sol = j == X.lag - 1 ? &X.cur : &X.prev;
      const double vj = j == X.lag - 1 ? X.vcur : X.vprev;
      int sc;
      if (X.skip_idx[j] < 0 || X.skip_idx[j] != run->n_steps - 1)
        continue;
      sc = sign_at(&X, vj, sol);
#ifdef MRT_SOLVE_TRACE
      if (getenv("MRT_TRACE"))
        fprintf(stderr, "trace skip end: lag %d point %d at %g sign %d, last "
                "known %d\n", X.lag, j, vj, sc, X.det_last);
#endif
      if (sc == X.det_last || !sc || !X.det_last) {
        run->steps[X.skip_idx[j]].sol.stats.det_sign = sc;
        if (sc && sc == X.det_last)
          for (j--; j >= 0; j--)
            set_sign(run, X.skip_idx[j], sc);
        break;
      } else {
        size_t l = strlen(run->rep.message);
        double dropped = drop_last_step(run)->value;
        snprintf(run->rep.message + l, sizeof run->rep.message - l,
                 "; the solution at %s = %g is not kept either (the sign of "
                 "the collocation Jacobian determinant changed between %s = "
                 "%g and it: a fold or a branch point)",
                 pname, dropped, pname, X.vt0);
      }
    }
  }
  run->rep.status = st;
  run->seconds = mrt_now() - t0;
  mrt_run_derivatives(run);
  mrt_solution_free(&X.cur);
  mrt_solution_free(&X.prev);
  mrt_solution_free(&X.prev2);
  mrt_solution_free(&X.g);
  mrt_solution_free(&X.tcur);
  mrt_solution_free(&X.tnew);
  mrt_solution_free(&X.tprev);
  mrt_solution_free(&X.tprev2);
  free(X.pv);
  free(X.work);
  free(X.sc);
  free(X.tmp);
  free(X.shared);
  free(X.dcur);
  free(X.dprev);
  free(X.pred);
  mrt_solver_free(X.S);
  return st;
}
