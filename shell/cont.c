/*
 * cont.c -- a shell program's pseudo-arclength continuation (--continue,
 * or the spec's `continue`; ms_main in main.c parses it and calls
 * ms__run_continue): the driver of solve.c's bordered system
 * (ms__cont_*), after the axisymmetric runtime's (runtime/src/cont.c,
 * docs/continuation.md): tangent predictor, corrector on the arclength
 * hyperplane, steps accepted when the secant points along both tangents
 * (0.35 rad) and is at most twice the step, halved otherwise, grown or
 * shrunk by the corrector's Newton iterations and the tangent's turning.
 * Folds (the parameter) and extrema (--extremum's column) are detected on
 * three consecutive converged points and located by successive parabolic
 * interpolation on converged points: the stabilization's reference
 * updates make the tangent of a solve (at a fixed reference) not quite
 * the branch's, so its parameter part is reported (dp_ds) but does not
 * locate folds.  Each point is a row (main.c's writers, with arclength,
 * dp_ds, branch and event), an HDF5 step and a VTK file; SIGINT/SIGTERM
 * (main.c's flag, agreed by the ranks) stop it between points.
 */
#define _POSIX_C_SOURCE 200809L /* strdup, clock_gettime */
#include "cli_int.h"
#include "memshell.h"
#include "shell_int.h" /* the bordered system (solve.c), the state */

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

enum { EV_NONE = 0, EV_FOLD = 1, EV_EXTREMUM = 3, EV_END = 4 };
static const char *const ev_names[5] = {"", "fold", "branch", "extremum", "end"};

/* a converged point's row: CSV, HDF5, VTK; nonzero: an output failed
 * (every rank) */
static int emit_point(Emit *e, int ic, int its, double secs, double arc,
                      double dpds, int branch, int ev) {
  const memshell_problem *p = e->p;
  ms_shell *s = e->s;
  double *v = e->vals;
  ms__row_values(p, s, e->R, its, v);
  v[e->ncol] = arc;
  v[e->ncol + 1] = dpds;
  v[e->ncol + 2] = branch;
  v[e->ncol + 3] = ev;
  char tail[96];
  snprintf(tail, sizeof tail, "%.10g,%.10g,%d,%s", arc, dpds, branch,
           ev_names[ev]);
  if (e->fp) {
    if (e->table)
      ms__table_row(e->fp, e->nrow, p->params[ic].name, &ms_params(s)[ic],
                e->names, v, e->ncol, ev_names[ev]);
    else
      ms__csv_row(e->fp, p, ms_params(s), v, e->ncol, tail);
    fflush(e->fp);
  }
  int ok = 1;
  char h5msg[600];
  double val = ms_params(s)[ic];
  if (e->h5 && ms_h5_step(e->h5, s, val, v, its, secs, h5msg, sizeof h5msg)) {
    if (e->root)
      fprintf(stderr, "%s: error: %s\n", p->name, h5msg);
    snprintf(e->msg, e->msg_size, "%s", h5msg);
    ok = 0;
  }
  if (ok && e->vtk && e->nrow < e->cap) {
    char path[4096];
    snprintf(path, sizeof path, "%s_%d.vts", e->vtk, e->nrow);
    const char *base = strrchr(path, '/');
    e->files[e->nrow] = strdup(base ? base + 1 : path);
    e->steps[e->nrow] = val;
    if (!e->files[e->nrow] || (e->root && ms_write_vts(s, path, 4))) {
      snprintf(e->msg, e->msg_size, "%s",
               e->files[e->nrow] ? ms_message(s) : "out of memory");
      if (e->root)
        fprintf(stderr, "%s: error: %s\n", p->name, e->msg);
      ok = 0;
    }
  }
  e->nrow++;
  if (!e->quiet && ev)
    fprintf(stderr, "%s: %s at %s = %.10g (point %d)%s\n", p->name,
            ev_names[ev], p->params[ic].name, val, e->nrow - 1,
            ev == EV_FOLD ? ": the branch turns" : "");
  return !ms__all_ok(ok);
}

/* a saved point: the reduced state, the reference, the multipliers, the
 * tangent */
typedef struct Pt {
  double *z, *t, *X, *q;
  double arc;
} Pt;

static int pt_alloc(Pt *a, int n, int ndof, int nq) {
  a->z = calloc((size_t)n, sizeof(double));
  a->t = calloc((size_t)n, sizeof(double));
  a->X = calloc((size_t)ndof, sizeof(double));
  a->q = calloc((size_t)nq + 1, sizeof(double));
  return a->z && a->t && a->X && a->q;
}

static void pt_free(Pt *a) {
  free(a->z);
  free(a->t);
  free(a->X);
  free(a->q);
}

static void pt_save(ms_shell *s, Pt *a) {
  ms__cont_pack(s, a->z);
  memcpy(a->X, s->X, (size_t)s->ndof * sizeof(double));
  int nq;
  double *q = ms_multipliers(s, &nq);
  if (q)
    memcpy(a->q, q, (size_t)nq * sizeof(double));
}

static void pt_restore(ms_shell *s, const Pt *a) {
  ms__cont_unpack(s, a->z);
  memcpy(s->X, a->X, (size_t)s->ndof * sizeof(double));
  int nq;
  double *q = ms_multipliers(s, &nq);
  if (q)
    memcpy(q, a->q, (size_t)nq * sizeof(double));
}

static void pt_copy(const ms_shell *s, Pt *d, const Pt *a, int nq) {
  memcpy(d->z, a->z, (size_t)s->nsys * sizeof(double));
  memcpy(d->t, a->t, (size_t)s->nsys * sizeof(double));
  memcpy(d->X, a->X, (size_t)s->ndof * sizeof(double));
  memcpy(d->q, a->q, (size_t)nq * sizeof(double));
  d->arc = a->arc;
}


/* the corrector from a along a->t at arclength ds, with --relax's
 * stages (each on the same hyperplane) */
static int correct(ms_shell *s, const Pt *a, double ds, const Relax *r,
                   int *its) {
  if (r->irx >= 0)
    ms_set_param(s, r->irx, r->own);
  int n = 0, fail = ms__cont_correct(s, a->z, a->t, ds, &n);
  *its += n;
  for (int k = 0; !fail && k < r->nrx; k++) {
    ms_set_param(s, r->irx, r->rx[k]);
    n = 0;
    fail = ms_solve(s, &n);
    *its += n;
  }
  return fail;
}

/* the scalar watched for an event: the parameter, or column col */
static double watch(Emit *e, int col) {
  if (col < 0)
    return e->s->par[e->s->cpar];
  ms__row_values(e->p, e->s, e->R, 0, e->vals);
  return e->vals[col];
}

/* locate the extremum of watch(col) between the saved points lo (s < 0
 * side), mid (the base a: s = 0) and hi, by successive parabolic
 * interpolation in s, the offset of the hyperplane through a along a's
 * tangent; each trial is a converged point.  On return (0) the state is
 * the located point and *sv its offset. */
static int locate(Emit *e, const Pt *a, double s0, double f0, double s2,
                  double f2, double f1, int col, const Relax *r, int *its,
                  double *sv) {
  ms_shell *s = e->s;
  double S[3] = {s0, 0, s2}, F[3] = {f0, f1, f2};
  double sgn = (f1 - f0) > 0 ? 1 : -1; /* +1: a maximum */
  double last = 0;
  for (int it = 0; it < 10; it++) {
    double d1 = S[1] - S[0], d2 = S[1] - S[2];
    double num = d1 * d1 * (F[1] - F[2]) - d2 * d2 * (F[1] - F[0]);
    double den = d1 * (F[1] - F[2]) - d2 * (F[1] - F[0]);
    double v = den != 0 ? S[1] - 0.5 * num / den : 0.5 * (S[0] + S[2]);
    if (!(v > S[0] && v < S[2]))
      v = 0.5 * (S[0] + S[2]);
    pt_restore(s, a);
    if (correct(s, a, v, r, its))
      return 1;
    double fv = watch(e, col);
    *sv = v;
    /* converged when the vertex moves by less than 1e-4 of the bracket:
     * the value's error is then of order 1e-8 of its curvature times the
     * bracket squared */
    double w = S[2] - S[0];
    if (it > 0 && fabs(v - last) <= 1e-4 * w)
      return 0;
    if (fabs(v - S[1]) <= 1e-5 * w)
      return 0;
    last = v;
    /* keep the bracket around the most extreme value */
    if (v < S[1]) {
      if (sgn * (fv - F[1]) > 0) {
        S[2] = S[1]; F[2] = F[1]; S[1] = v; F[1] = fv;
      } else {
        S[0] = v; F[0] = fv;
      }
    } else {
      if (sgn * (fv - F[1]) > 0) {
        S[0] = S[1]; F[0] = F[1]; S[1] = v; F[1] = fv;
      } else {
        S[2] = v; F[2] = fv;
      }
    }
  }
  return 0;
}

int ms__run_continue(Emit *e, int ic, double from, double to, double ds0,
                     double dsm, int maxpts, int xcol, const Relax *r) {
  const memshell_problem *p = e->p;
  ms_shell *s = e->s;
  const char *pname = p->params[ic].name;
  double L = fabs(to - from), lo = fmin(from, to), hi = fmax(from, to);
  double ds = ds0 > 0 ? ds0 : L / 50, dsmax = dsm > 0 ? dsm : L / 10,
         dsmin = 1e-7 * ds;
  if (ds > dsmax)
    dsmax = ds;
  int rc = 1, nq = 0, branch = 0, nref = 0;
  ms_multipliers(s, &nq);
  ms_set_param(s, ic, from);
  if (ms__cont_begin(s, ic, L)) {
    snprintf(e->msg, e->msg_size, "%s", ms_message(s));
    if (e->root)
      fprintf(stderr, "%s: error: %s\n", p->name, e->msg);
    return 1;
  }
  int n = ms__cont_dim(s);
  Pt a, b, pv, tmp;
  int okm = pt_alloc(&a, n, s->ndof, nq) & pt_alloc(&b, n, s->ndof, nq) &
            pt_alloc(&pv, n, s->ndof, nq) & pt_alloc(&tmp, n, s->ndof, nq);
  double *sec = calloc((size_t)n, sizeof(double));
  if (!okm || !sec) {
    snprintf(e->msg, e->msg_size, "out of memory");
    goto out;
  }
  struct timespec t0, t1;
#define SECS()                                                                 \
  (clock_gettime(CLOCK_MONOTONIC, &t1),                                        \
   (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec))
  clock_gettime(CLOCK_MONOTONIC, &t0);
  /* point 0: solved with the parameter fixed at FROM (the row e_p) */
  ms__cont_pack(s, a.z);
  for (int i = 0; i < n; i++)
    a.t[i] = i == n - 1;
  int its = 0;
  if (correct(s, &a, 0, r, &its) || ms__cont_tangent(s, NULL, a.t)) {
    snprintf(e->msg, e->msg_size, "continuation point 0 (%s = %g): %s", pname,
             from, ms_message(s));
    if (e->root)
      fprintf(stderr, "%s: error: %s\n", p->name, e->msg);
    goto out;
  }
  if ((to - from) * a.t[n - 1] < 0)
    for (int i = 0; i < n; i++)
      a.t[i] = -a.t[i];
  pt_save(s, &a);
  a.arc = 0;
  if (emit_point(e, ic, its, SECS(), 0, a.t[n - 1], branch, EV_NONE))
    goto out;
  int have_prev = 0, pts;
  double fp_prev = 0, fx_prev = 0, fp_a = a.z[n - 1], fx_a = xcol >= 0 ? watch(e, xcol) : 0;
  for (pts = 1; pts <= maxpts; pts++) {
    if (ms__sync_stop())
      break;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    int halvings = 0;
    double secn = 0, ang = 0;
    for (;;) {
      its = 0;
      int fail = correct(s, &a, ds, r, &its);
      const char *why = NULL;
      if (!fail) {
        /* the next direction: the unit secant (the tangent of a solve
         * at its fixed reference is not the branch's, above) */
        ms__cont_pack(s, b.z);
        for (int i = 0; i < n; i++)
          sec[i] = b.z[i] - a.z[i];
        secn = sqrt(ms__cont_dot(s, sec, sec));
        for (int i = 0; i < n; i++)
          b.t[i] = secn > 0 ? sec[i] / secn : a.t[i];
        double c1 = ms__cont_dot(s, b.t, a.t);
        ang = acos(fmax(-1, fmin(1, c1)));
        if (pts > 1 && secn > 1e-9 * L && ang > 0.35)
          why = "the step left the branch (the secant turned by more than "
                "0.35 rad from the last)";
        else if (secn > 2 * ds)
          why = "the step went more than twice its length";
      } else
        why = ms_message(s);
      if (!fail && !why)
        break;
      ms__sync_stop();
      pt_restore(s, &a);
      if (ms__stopped())
        goto stopped;
      if (ds / 2 < dsmin || halvings == 30) {
        snprintf(e->msg, e->msg_size, "continuation point %d (from %s = %.10g): "
                 "no step converged onto the branch, even with the step cut "
                 "%d times to %g: %s", pts, pname, a.z[n - 1], halvings, ds, why);
        if (e->root)
          fprintf(stderr, "%s: error: %s\n", p->name, e->msg);
        goto out;
      }
      ds /= 2;
      halvings++;
      if (!e->quiet)
        fprintf(stderr, "%s: continuation point %d: %s (secant %g, turned "
                "%.3f rad); halving the step to %g\n", p->name, pts, why, secn,
                ang, ds);
    }
    pt_save(s, &b);
    b.arc = a.arc + secn;
    double pb = b.z[n - 1];
    int at_end = 0;
    if (pb < lo || pb > hi) {
      /* the bound crossed: solved there with the parameter fixed */
      double bound = pb > hi ? hi : lo, w = (bound - a.z[n - 1]) / (pb - a.z[n - 1]);
      for (int i = 0; i < n; i++) {
        tmp.z[i] = a.z[i] + w * (b.z[i] - a.z[i]);
        tmp.t[i] = i == n - 1;
      }
      tmp.z[n - 1] = bound;
      its = 0;
      if (correct(s, &tmp, 0, r, &its)) {
        snprintf(e->msg, e->msg_size, "continuation: the end point at %s = %g: %s",
                 pname, bound, ms_message(s));
        if (e->root)
          fprintf(stderr, "%s: error: %s\n", p->name, e->msg);
        goto out;
      }
      /* b is now the end point (for the events between, below) */
      pt_save(s, &b);
      b.arc = a.arc + w * secn;
      pb = bound;
      at_end = 1;
    }
    /* events between the previous point, a and b: an extremum of the
     * parameter (a fold) or of the watched column at a */
    double fx_b = xcol >= 0 ? watch(e, xcol) : 0;
    int evs[2] = {0, 0};
    if (have_prev) {
      evs[0] = (fp_a - fp_prev) * (pb - fp_a) < 0;
      evs[1] = xcol >= 0 && (fx_a - fx_prev) * (fx_b - fx_a) < 0;
    }
    for (int k = 0; k < 2; k++) {
      if (!evs[k])
        continue;
      double s0 = ms__cont_dot(s, a.t, pv.z) - ms__cont_dot(s, a.t, a.z);
      double s2 = ms__cont_dot(s, a.t, b.z) - ms__cont_dot(s, a.t, a.z);
      double f0 = k ? fx_prev : fp_prev, f1 = k ? fx_a : fp_a, f2 = k ? fx_b : pb;
      double sv = 0;
      int eits = 0;
      if (locate(e, &a, s0, f0, s2, f2, f1, k ? xcol : -1, r, &eits, &sv)) {
        snprintf(e->msg, e->msg_size, "continuation: locating the %s near %s = "
                 "%.10g: %s", k ? "extremum" : "fold", pname, a.z[n - 1],
                 ms_message(s));
        if (e->root)
          fprintf(stderr, "%s: error: %s\n", p->name, e->msg);
        goto out;
      }
      if (emit_point(e, ic, eits, SECS(), a.arc + sv, k ? b.t[n - 1] : 0, branch,
                     k ? EV_EXTREMUM : EV_FOLD))
        goto out;
    }
    if (evs[0])
      branch++;
    pt_restore(s, &b);
    if (emit_point(e, ic, its, SECS(), b.arc, b.t[n - 1], branch,
                   at_end ? EV_END : EV_NONE))
      goto out;
    if (at_end) {
      rc = 0;
      goto out;
    }
    /* step control: by the corrector's iterations against the first
     * step's, and by the tangent's turning */
    if (pts == 1)
      nref = its > 0 ? its : 1;
    double f = its <= nref / 2 ? 1.6 : its <= nref ? 1.25 : its > 2 * nref ? 0.6 : 1;
    if (ang > 0.12)
      f = fmin(f, 0.12 / ang);
    if (halvings == 0 || f < 1)
      ds = fmin(ds * f, dsmax);
    pt_copy(s, &pv, &a, nq);
    fp_prev = fp_a;
    fx_prev = fx_a;
    pt_copy(s, &a, &b, nq);
    fp_a = pb;
    fx_a = fx_b;
    have_prev = 1;
  }
stopped:
  if (ms__stopped()) {
    rc = 128 + ms__stopped();
    if (e->root)
      fprintf(stderr, "%s: interrupted after %d converged points\n", p->name,
              e->nrow);
  } else {
    if (!e->quiet)
      fprintf(stderr, "%s: note: the continuation stopped at --max-points %d "
              "(%s = %g)\n", p->name, maxpts, pname, a.z[n - 1]);
    rc = 0;
  }
out:
#undef SECS
  pt_free(&a);
  pt_free(&b);
  pt_free(&pv);
  pt_free(&tmp);
  free(sec);
  return rc;
}
