/*
 * solution.c -- mrt_solution: a mesh with node states and unknowns.
 *
 * Design: a solution stores only node values (tau, t, y) and the
 * unknowns; slopes are recomputed from the problem's rhs when the C1
 * Hermite interpolant is needed, so a solution stays a plain value that
 * can be copied, written to HDF5 or used as the next guess without
 * carrying solver state.
 */
#include "mrt_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static void zero(mrt_solution *s) { memset(s, 0, sizeof *s); }

static int alloc_sizes(mrt_solution *s, int n, int m, int nu, int nout,
                       int N) {
  zero(s);
  s->n_state = n;
  s->n_phase = m;
  s->n_unknown = nu;
  s->n_output = nout;
  s->n_total = N;
  s->off = calloc((size_t)m + 1, sizeof(int));
  s->tau = calloc((size_t)N ? (size_t)N : 1, sizeof(double));
  s->t = calloc((size_t)N ? (size_t)N : 1, sizeof(double));
  s->y = calloc((size_t)N * (size_t)n + 1, sizeof(double));
  s->unk = calloc(nu ? (size_t)nu : 1, sizeof(double));
  s->out = calloc(nout ? (size_t)nout : 1, sizeof(double));
  if (!s->off || !s->tau || !s->t || !s->y || !s->unk || !s->out) {
    mrt_solution_free(s);
    return MRT_ENOMEM;
  }
  return MRT_OK;
}

/* Graded or uniform tau in [0,1] with `nodes` points. */
static void make_tau(double *tau, int nodes, double cluster) {
  int i, ni = nodes - 1;
  if (cluster == 0.0 || ni < 2) {
    for (i = 0; i < nodes; i++)
      tau[i] = (double)i / ni;
  } else {
    double q = 1.0 + fabs(cluster), sum = 0.0, h = 1.0, acc = 0.0;
    for (i = 0; i < ni; i++) {
      sum += h;
      h *= q;
    }
    h = 1.0 / sum;
    tau[0] = 0.0;
    for (i = 0; i < ni; i++) {
      acc += h;
      tau[i + 1] = acc;
      h *= q;
    }
    if (cluster < 0.0) {
      /* mirror: fine intervals at the end */
      double *tmp = tau;
      for (i = 0; i < nodes / 2; i++) {
        double a = tmp[i], b = tmp[nodes - 1 - i];
        tmp[i] = 1.0 - b;
        tmp[nodes - 1 - i] = 1.0 - a;
      }
      if (nodes % 2)
        tmp[nodes / 2] = 1.0 - tmp[nodes / 2];
    }
  }
  tau[0] = 0.0;
  tau[nodes - 1] = 1.0;
}

int mrt_solution_alloc(mrt_solution *s, const mrt_problem *P,
                       const int *nodes) {
  int k, N = 0, m = P->n_phase, st;
  for (k = 0; k < m; k++) {
    int c = nodes ? nodes[k] : P->phases[k].nodes;
    if (c < 2) {
      zero(s);
      return MRT_EINVAL;
    }
    N += c;
  }
  st = alloc_sizes(s, P->n_state, m, P->n_unknown, P->n_output, N);
  if (st)
    return st;
  s->off[0] = 0;
  for (k = 0; k < m; k++) {
    int c = nodes ? nodes[k] : P->phases[k].nodes;
    s->off[k + 1] = s->off[k] + c;
    make_tau(s->tau + s->off[k], c, P->phases[k].cluster);
  }
  for (k = 0; k < P->n_output; k++)
    s->out[k] = NAN;
  return MRT_OK;
}

int mrt_solution_guess(mrt_solution *s, const mrt_problem *P,
                       const double *par, const int *nodes, mrt_report *rep) {
  return mrt_solution_guess_fix(s, P, par, NULL, nodes, rep);
}

int mrt_solution_guess_fix(mrt_solution *s, const mrt_problem *P,
                           const double *par, const double *fix,
                           const int *nodes, mrt_report *rep) {
  int k, p, st, m = P->n_phase, n = P->n_state;
  double *start, *len;
  if (rep)
    memset(rep, 0, sizeof *rep);
  if (!par)
    par = P->param_default;
  st = mrt_solution_alloc(s, P, nodes);
  if (st) {
    if (rep) {
      rep->status = st;
      snprintf(rep->message, sizeof rep->message, "%s",
               st == MRT_EINVAL ? "every phase needs at least 2 mesh nodes"
                                : "out of memory allocating the initial guess");
    }
    return st;
  }
  start = malloc(sizeof(double) * 2 * (size_t)m);
  if (!start) {
    mrt_solution_free(s);
    if (rep) {
      rep->status = MRT_ENOMEM;
      snprintf(rep->message, sizeof rep->message, "out of memory");
    }
    return MRT_ENOMEM;
  }
  len = start + m;
  if (P->n_unknown > 0 && P->unknown_guess)
    P->unknown_guess(par, s->unk);
  if (fix)
    for (k = 0; k < P->n_unknown; k++)
      if (!isnan(fix[k]))
        s->unk[k] = fix[k];
  P->bounds(par, s->unk, start, len);
  for (k = 0; k < m; k++)
    for (p = s->off[k]; p < s->off[k + 1]; p++) {
      s->t[p] = start[k] + len[k] * s->tau[p];
      P->guess(k, s->t[p], par, s->unk, s->y + (size_t)p * n);
    }
  free(start);
  for (p = 0; p < s->n_total * n; p++)
    if (!isfinite(s->y[p])) {
      if (rep) {
        rep->status = MRT_ENAN;
        snprintf(rep->message, sizeof rep->message,
                 "the initial guess of state '%s' is not finite at %s=%g",
                 P->states[p % n].name, P->indep ? P->indep : "t",
                 s->t[p / n]);
      }
      mrt_solution_free(s);
      return MRT_ENAN;
    }
  return MRT_OK;
}

int mrt_solution_copy(mrt_solution *dst, const mrt_solution *src) {
  int st = alloc_sizes(dst, src->n_state, src->n_phase, src->n_unknown,
                       src->n_output, src->n_total);
  size_t N = (size_t)src->n_total;
  if (st)
    return st;
  memcpy(dst->off, src->off, sizeof(int) * ((size_t)src->n_phase + 1));
  memcpy(dst->tau, src->tau, sizeof(double) * N);
  memcpy(dst->t, src->t, sizeof(double) * N);
  memcpy(dst->y, src->y, sizeof(double) * N * (size_t)src->n_state);
  if (src->n_unknown)
    memcpy(dst->unk, src->unk, sizeof(double) * (size_t)src->n_unknown);
  if (src->n_output)
    memcpy(dst->out, src->out, sizeof(double) * (size_t)src->n_output);
  dst->stats = src->stats;
  return MRT_OK;
}

void mrt_solution_free(mrt_solution *s) {
  if (!s)
    return;
  free(s->off);
  free(s->tau);
  free(s->t);
  free(s->y);
  free(s->unk);
  free(s->out);
  zero(s);
}

int mrt_solution_same_mesh(const mrt_solution *a, const mrt_solution *b) {
  if (a->n_total != b->n_total || a->n_phase != b->n_phase)
    return 0;
  if (memcmp(a->off, b->off, sizeof(int) * ((size_t)a->n_phase + 1)))
    return 0;
  return memcmp(a->tau, b->tau, sizeof(double) * (size_t)a->n_total) == 0;
}

int mrt_solution_interval(const mrt_solution *s, int k, double tau,
                          double *u) {
  int lo = s->off[k], hi = s->off[k + 1] - 1;
  if (tau <= 0.0)
    tau = 0.0;
  if (tau >= 1.0)
    tau = 1.0;
  while (hi - lo > 1) {
    int mid = (lo + hi) / 2;
    if (s->tau[mid] <= tau)
      lo = mid;
    else
      hi = mid;
  }
  *u = (tau - s->tau[lo]) / (s->tau[lo + 1] - s->tau[lo]);
  return lo;
}

/* The binary search above returns the largest lo of [off[k], last - 1]
 * with tau[lo] <= tau (the nodes ascend strictly); from a hint that
 * already has tau[hint] <= tau the same lo is reached by walking up, so a
 * caller that visits ascending tau (the nodes of another mesh) merges the
 * two meshes in one pass instead of a search per node. */
int mrt_solution_interval_at(const mrt_solution *s, int k, double tau,
                             int *hint, double *u) {
  const int last = s->off[k + 1] - 1;
  int lo = *hint;
  if (tau <= 0.0)
    tau = 0.0;
  if (tau >= 1.0)
    tau = 1.0;
  if (lo < s->off[k] || lo >= last || !(s->tau[lo] <= tau))
    return *hint = mrt_solution_interval(s, k, tau, u);
  while (lo + 1 < last && s->tau[lo + 1] <= tau)
    lo++;
  *u = (tau - s->tau[lo]) / (s->tau[lo + 1] - s->tau[lo]);
  return *hint = lo;
}

void mrt_solution_eval_tau(const mrt_problem *P, const double *par,
                           const mrt_solution *s, int k, double tau,
                           double *y, double *work) {
  int hint = -1;
  mrt_solution_eval_tau_at(P, par, s, k, tau, y, work, &hint);
}

void mrt_solution_eval_tau_at(const mrt_problem *P, const double *par,
                              const mrt_solution *s, int k, double tau,
                              double *y, double *work, int *hint) {
  const int n = s->n_state, m = s->n_phase;
  double *Fa = work, *Fb = work + n, *start = work + 2 * n, *len = start + m;
  int lo, j;
  double h, u, u2, u3, h00, h10, h01, h11;
  const double *ya, *yb;
  lo = mrt_solution_interval_at(s, k, tau, hint, &u);
  ya = s->y + (size_t)lo * n;
  yb = s->y + (size_t)(lo + 1) * n;
  h = s->tau[lo + 1] - s->tau[lo];
  if (u == 0.0 || u == 1.0) {
    memcpy(y, u == 0.0 ? ya : yb, sizeof(double) * (size_t)n);
    return;
  }
  P->bounds(par, s->unk, start, len);
  P->rhs(k, start[k] + len[k] * s->tau[lo], ya, par, s->unk, Fa);
  P->rhs(k, start[k] + len[k] * s->tau[lo + 1], yb, par, s->unk, Fb);
  u2 = u * u;
  u3 = u2 * u;
  h00 = 2 * u3 - 3 * u2 + 1;
  h10 = u3 - 2 * u2 + u;
  h01 = -2 * u3 + 3 * u2;
  h11 = u3 - u2;
  for (j = 0; j < n; j++)
    y[j] = h00 * ya[j] + h01 * yb[j] +
           h * len[k] * (h10 * Fa[j] + h11 * Fb[j]);
}

void mrt_solution_eval(const mrt_problem *P, const double *par,
                       const mrt_solution *s, int phase, double t, double *y) {
  const int n = s->n_state, m = s->n_phase;
  double *work;
  double tau;
  int j;
  if (!par)
    par = P->param_default;
  if (phase < 0 || phase >= m) {
    for (j = 0; j < n; j++)
      y[j] = NAN;
    return;
  }
  work = malloc(sizeof(double) * (2 * (size_t)n + 2 * (size_t)m));
  if (!work) {
    for (j = 0; j < n; j++)
      y[j] = NAN;
    return;
  }
  P->bounds(par, s->unk, work + 2 * n, work + 2 * n + m);
  tau = (t - work[2 * n + phase]) / work[2 * n + m + phase];
  mrt_solution_eval_tau(P, par, s, phase, tau, y, work);
  free(work);
}
