/*
 * cont.c -- pseudo-arclength continuation: follow a branch through its
 * folds, locate folds, branch points and output extrema, switch branches.
 *
 * Design (Keller's method, as AUTO-07p does it for its BVPs): the
 * parameter p becomes the last unknown of the collocation system and the
 * last row is the arclength condition <t_a, x - x_a> = ds (mrt_solve_arc,
 * bordered by colloc.c).  A point a carries its tangent t_a, the solution
 * of [F_x F_p; t_prev] t = e_last, normalized in the scaled inner product
 * of arc.c; since that system says <t_prev, t> > 0, successive tangents
 * keep their orientation through folds by construction.  A step predicts
 * x_a + ds t_a, corrects on the mesh of a with mesh adaptation, and is
 * accepted only when the new point is continuous with the branch: the
 * tangents turn by less than max_angle and the point lies within twice
 * the step of a (a corrector that converges onto another branch fails
 * one of the two).  The step grows or shrinks with the Newton iterations
 * and the turning angle.
 *
 * Events along an accepted step a -> b (functions of the arclength s,
 * located by Illinois regula falsi on s, each trial a corrected point on
 * the arclength s from a):
 *   fold      the tangent's parameter part t_p changes sign;
 *   extremum  d out/ds changes sign (central differences along t);
 *   branch    sign det [F_x F_p; t_prev] changes without a fold (located
 *             by bisection: only its sign is known);
 *   end       p leaves [min(from,to), max(from,to)]: the last point is
 *             solved with p fixed exactly on the bound it crossed.
 * An output whose slope already meets the locating test at the event
 * just located in the step (proportional outputs, one that follows the
 * parameter at a fold) is not located again: it would give that row.
 * At a branch point with switch_branch, the null vector orthogonal to the
 * tangent (inverse iteration on the bordered matrix) starts the other
 * branch, as AUTO's ISW = -1.  Every point, located events included, is
 * kept in run->steps in branch order with its segment index (0 before the
 * first fold, +1 at every fold and branch switch).
 */
#include "mrt_internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GOOD_ANGLE 0.12   /* steps grow only below this turn */
#define MIN_STEP_FRAC 1e-7 /* smallest step, as a fraction of the initial */
#define LOCATE_ITERS 40
/* An event function's zero: |f| at most this; an output's slope d out/ds
 * at most this times max(1, |out|), the roundoff of its central
 * difference (eps 1e-6) being about 1e-10 |out|: E_bend ~ 8600 pN nm in
 * specs/tube.mem cannot get its slope under 1e-9, and the locating then
 * went on until the bracket had shrunk to 1e-12 of the step (a third of
 * a continuation's trial points, docs/performance.md) */
#define LOCATE_FTOL 1e-9
#define REFINE_AHEAD 0.8 /* an accepted point's defect refined for the next */

const char *mrt_event_name(int kind) {
  switch (kind) {
  case MRT_EV_FOLD: return "fold";
  case MRT_EV_BRANCH: return "branch";
  case MRT_EV_EXTREMUM: return "extremum";
  case MRT_EV_END: return "end";
  default: return "";
  }
}

int mrt_cont_same_event(double slope, double fa, double fb, double rel_loc) {
  return fabs(slope) <= LOCATE_FTOL ||
         fabs(slope) <= 10.0 * rel_loc * fmax(fabs(fa), fabs(fb));
}

/* A point of the branch. */
typedef struct pt {
  mrt_solution sol; /* states, unknowns, outputs */
  double p;         /* the parameter */
  mrt_solution tan; /* tangent, node values on sol's mesh */
  double tp;        /* its parameter part */
  int det;          /* sign of the bordered determinant, 0 unknown */
  double s;         /* arclength from the first point */
  int iters;        /* Newton iterations of its corrector */
} pt;

typedef struct cont_ctx {
  const mrt_problem *P; /* the problem (its callbacks) */
  const mrt_view *W;    /* the free-parameter map of the run, or NULL */
  const mrt_options *opt;
  mrt_solver *S;
  mrt_run *run;
  int n_param, param, nout;
  double *par; /* [n_param] working parameter vector */
  double *sc;  /* [n + nu + 1] scales of the inner product */
  double lo, hi, dir;
  const char *pname;
  double *ga, *gb, *gt; /* [nout] d out/ds at a, b and a trial */
  double *ge;           /* [nout] d out/ds at the last event located */
  double *par2;         /* [n_param] scratch */
  mrt_solution w;       /* scratch for perturbed outputs */
  int branch;
} cont_ctx;

static void pt_free(pt *q) {
  mrt_solution_free(&q->sol);
  mrt_solution_free(&q->tan);
  memset(q, 0, sizeof *q);
}

static int pt_copy(pt *dst, const pt *src) {
  pt_free(dst);
  *dst = *src;
  memset(&dst->sol, 0, sizeof dst->sol);
  memset(&dst->tan, 0, sizeof dst->tan);
  if (mrt_solution_copy(&dst->sol, &src->sol) ||
      mrt_solution_copy(&dst->tan, &src->tan))
    return MRT_ENOMEM;
  return MRT_OK;
}

static mrt_arc arc_of(const cont_ctx *X, const pt *base, const pt *tan,
                      double ds) {
  mrt_arc A;
  A.param = X->param;
  A.sc = X->sc;
  A.base = &base->sol;
  A.base_p = base->p;
  A.tan = tan ? &tan->tan : NULL;
  A.tan_p = tan ? tan->tp : 0.0;
  A.ds = ds;
  A.view = X->W;
  return A;
}

/* Tangent of q (bordered with the row of prev's tangent, or e_p when prev
 * is NULL), normalized; q->det the bordered determinant's sign. */
static int tangent(cont_ctx *X, pt *q, const pt *prev, mrt_report *rep) {
  mrt_arc A = arc_of(X, q, prev, 0.0);
  int st;
  X->par[X->param] = q->p;
  st = mrt_solver_bordered(X->S, X->par, &q->sol, &A, 0, &q->tan, &q->tp,
                           &q->det, rep);
  if (st)
    return st;
  if (mrt_arc_normalize(&A, &q->tan, &q->tp, 1.0)) {
    mrt_report_set(rep, MRT_ESINGULAR, "the tangent of the branch vanished");
    return MRT_ESINGULAR;
  }
  return MRT_OK;
}

/* Scales of the inner product from the point q: max(1, max|y_j|) per
 * state, max(1, |u|) per unknown (the parameter's, its range, stays).
 * They follow the branch, so a variable that grows by orders of
 * magnitude along it (a collar pressure) is measured relative to its
 * size there; q's tangent is renormalized in the new norm. */
static void rescale(cont_ctx *X, pt *q) {
  const int n = q->sol.n_state, nu = q->sol.n_unknown;
  mrt_arc A;
  int i, p;
  for (i = 0; i < n; i++) {
    X->sc[i] = 1.0;
    for (p = 0; p < q->sol.n_total; p++)
      X->sc[i] = fmax(X->sc[i], fabs(q->sol.y[(size_t)p * n + i]));
  }
  for (i = 0; i < nu; i++)
    X->sc[n + i] = fmax(1.0, fabs(q->sol.unk[i]));
  if (q->tan.n_total != q->sol.n_total)
    return;
  A = arc_of(X, q, q, 0.0);
  mrt_arc_normalize(&A, &q->tan, &q->tp, 1.0); /* kept as is if it fails */
}

/* d out/ds at q by central differences along its tangent. */
static int out_slopes(cont_ctx *X, const pt *q, double *g) {
  const double eps = 1e-6;
  const int N = q->sol.n_total * q->sol.n_state, nu = q->sol.n_unknown;
  int side, i, o;
  if (X->nout == 0)
    return MRT_OK;
  for (o = 0; o < X->nout; o++)
    g[o] = 0.0;
  mrt_solution_free(&X->w);
  if (mrt_solution_copy(&X->w, &q->sol))
    return MRT_ENOMEM;
  memcpy(X->par2, X->par, sizeof(double) * (size_t)X->n_param);
  for (side = -1; side <= 1; side += 2) {
    for (i = 0; i < N; i++)
      X->w.y[i] = q->sol.y[i] + side * eps * q->tan.y[i];
    for (i = 0; i < nu; i++)
      X->w.unk[i] = q->sol.unk[i] + side * eps * q->tan.unk[i];
    X->par2[X->param] = q->p + side * eps * q->tp;
    if (mrt_outputs_view(X->P, X->W, X->par2, &X->w)) {
      for (o = 0; o < X->nout; o++)
        g[o] = NAN;
      return MRT_OK;
    }
    for (o = 0; o < X->nout; o++)
      g[o] += side * X->w.out[o] / (2.0 * eps);
  }
  return MRT_OK;
}

/* b = a + ds t_a (states and unknowns; the caller sets the parameter). */
static int predict(const pt *a, double ds, pt *b) {
  const int N = a->sol.n_total * a->sol.n_state, nu = a->sol.n_unknown;
  int i;
  pt_free(b);
  if (mrt_solution_copy(&b->sol, &a->sol))
    return MRT_ENOMEM;
  for (i = 0; i < N; i++)
    b->sol.y[i] += ds * a->tan.y[i];
  for (i = 0; i < nu; i++)
    b->sol.unk[i] += ds * a->tan.unk[i];
  return MRT_OK;
}

/* b = the cubic Hermite through a and c (c at arclength D = c->s - a->s
 * from a, on a's mesh) with their tangents, at arclength ds from a: the
 * guess of a point inside a step whose end is known (an event's trial
 * points), O(D^4) against the tangent's O(D^2).  Sets the parameter. */
static int predict_between(cont_ctx *X, const pt *a, const pt *c, double ds,
                           pt *b) {
  const int N = a->sol.n_total * a->sol.n_state, nu = a->sol.n_unknown;
  const double D = c->s - a->s, t = ds / D, t2 = t * t, t3 = t2 * t;
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = (t3 - 2 * t2 + t) * D;
  const double h01 = -2 * t3 + 3 * t2, h11 = (t3 - t2) * D;
  int i;
  pt_free(b);
  if (mrt_solution_copy(&b->sol, &a->sol))
    return MRT_ENOMEM;
  for (i = 0; i < N; i++)
    b->sol.y[i] = h00 * a->sol.y[i] + h10 * a->tan.y[i] +
                  h01 * c->sol.y[i] + h11 * c->tan.y[i];
  for (i = 0; i < nu; i++)
    b->sol.unk[i] = h00 * a->sol.unk[i] + h10 * a->tan.unk[i] +
                    h01 * c->sol.unk[i] + h11 * c->tan.unk[i];
  X->par[X->param] = h00 * a->p + h10 * a->tp + h01 * c->p + h11 * c->tp;
  return MRT_OK;
}

/* Corrected point at arclength ds from a, with its tangent: predicted
 * along a's tangent, or (c not NULL, on a's mesh with its tangent, the
 * step's end) between a and c. */
static int point_at(cont_ctx *X, const pt *a, const pt *c, double ds, pt *b,
                    mrt_report *rep) {
  mrt_arc A = arc_of(X, a, a, ds);
  int st;
  if (c && mrt_solution_same_mesh(&c->sol, &a->sol) &&
      mrt_solution_same_mesh(&c->tan, &a->sol) &&
      mrt_solution_same_mesh(&a->tan, &a->sol) && c->s != a->s) {
    if (predict_between(X, a, c, ds, b))
      return MRT_ENOMEM;
  } else {
    if (predict(a, ds, b))
      return MRT_ENOMEM;
    X->par[X->param] = a->p + ds * a->tp;
  }
  st = mrt_solve_arc(X->S, X->par, &b->sol, &A, rep);
  if (st)
    return st;
  b->p = X->par[X->param];
  b->iters = b->sol.stats.newton_iters;
  b->s = a->s + ds;
  return tangent(X, b, a, rep);
}

/* Is b continuous with the branch at a?  Returns the tangent's turn (the
 * secant judged against both tangents, mrt_arc_turn), or -1 when the step
 * must be refused: it turned too far, or the corrector landed further
 * than twice the step from a (onto another branch). */
static double continuity(cont_ctx *X, const pt *a, const pt *b, double ds) {
  mrt_arc A = arc_of(X, a, a, 0.0);
  const double noise = 50.0 * X->opt->rtol;
  double ang, dist = 0.0;
  double *pa = X->par2, *pb = X->par;
  memcpy(pa, X->par, sizeof(double) * (size_t)X->n_param);
  pa[X->param] = a->p;
  pb[X->param] = b->p;
  ang = mrt_arc_turn(&A, X->P, noise, pa, &a->sol, a->p, &a->tan, a->tp, pb,
                     &b->sol, b->p, &b->tan, b->tp, 1.0, &dist);
  if (ang < 0.0 || !(dist <= 2.0 * fabs(ds) + noise))
    return -1.0;
  return ang;
}

/* Event functions along a -> b. */
enum { F_FOLD = -1, F_END = -2, F_BRANCH = -3 };

static double event_fn(const cont_ctx *X, int which, const pt *q,
                       const double *g, double bound) {
  if (which == F_FOLD)
    return q->tp;
  if (which == F_END)
    return (q->p - bound) / X->sc[q->sol.n_state + q->sol.n_unknown];
  if (which == F_BRANCH)
    return q->det;
  return g[which];
}

/* Locate the zero of event function `which` between a (s = 0) and b
 * (s = ds) into e.  fa, fb: its values there (opposite signs). */
static int locate(cont_ctx *X, int which, const pt *a, const pt *b,
                  double fa, double fb, double bound, pt *e,
                  mrt_report *rep) {
  double slo = 0.0, shi = b->s - a->s, flo = fa, fhi = fb;
  int side = 0, it, st, have = 0;
  pt t;
  memset(&t, 0, sizeof t);
  for (it = 0; it < LOCATE_ITERS; it++) {
    double s, f;
    if (which == F_BRANCH)
      s = 0.5 * (slo + shi);
    else
      s = slo - flo * (shi - slo) / (fhi - flo);
    if (!(s > slo && s < shi))
      s = 0.5 * (slo + shi);
    st = point_at(X, a, b, s, &t, rep);
    if (st) {
      pt_free(&t);
      return st;
    }
    if (which >= 0 && (st = out_slopes(X, &t, X->gt))) {
      pt_free(&t);
      return st;
    }
    f = event_fn(X, which, &t, X->gt, bound);
    if ((st = pt_copy(e, &t))) {
      pt_free(&t);
      return st;
    }
    have = 1;
#ifdef MRT_SOLVE_TRACE /* measurements: each trial point of a location */
    if (getenv("MRT_TRACE"))
      fprintf(stderr,
              "trace locate %d it %d s %.12g f %.3g bracket %.3g out %.6g\n",
              which, it, s, f, (shi - slo) / (b->s - a->s),
              which >= 0 ? t.sol.out[which] : 0.0);
#endif
    if (which == F_BRANCH) {
      if (f == 0.0 || fabs(shi - slo) <= 1e-6 * fabs(b->s - a->s))
        break;
    } else if (fabs(f) <= LOCATE_FTOL * (which >= 0
                                              ? fmax(1.0, fabs(t.sol.out[which]))
                                              : 1.0) ||
               fabs(shi - slo) <= 1e-12 * fabs(b->s - a->s))
      break;
    if ((f > 0.0) == (flo > 0.0)) {
      slo = s;
      flo = f;
      if (side == -1)
        fhi *= 0.5; /* Illinois */
      side = -1;
    } else {
      shi = s;
      fhi = f;
      if (side == 1)
        flo *= 0.5;
      side = 1;
    }
  }
  pt_free(&t);
  return have ? MRT_OK : MRT_ENOCONV;
}

/* The last point: p exactly on the bound between a and b. */
static int locate_end(cont_ctx *X, const pt *a, const pt *b, double bound,
                      pt *e, mrt_report *rep) {
  const int nu = a->sol.n_unknown;
  double f = (bound - a->p) / (b->p - a->p), ds = f * (b->s - a->s);
  mrt_arc A = arc_of(X, a, NULL, (bound - a->p) /
                                     X->sc[a->sol.n_state + nu]);
  int st;
  if (predict(a, ds, e))
    return MRT_ENOMEM;
  X->par[X->param] = bound;
  st = mrt_solve_arc(X->S, X->par, &e->sol, &A, rep);
  if (st == MRT_OK) {
    e->p = bound; /* exactly: the row fixes p */
    e->s = a->s + ds;
    e->iters = e->sol.stats.newton_iters;
    st = tangent(X, e, a, rep);
  }
  if (st) /* near a fold at the bound: locate on the arclength */
    st = locate(X, F_END, a, b, (a->p - bound) / X->sc[a->sol.n_state + nu],
                (b->p - bound) / X->sc[a->sol.n_state + nu], bound, e, rep);
  return st;
}

static int push(cont_ctx *X, const pt *q, int event, int output) {
  mrt_run *run = X->run;
  mrt_step *st;
  X->par[X->param] = q->p;
  if (mrt_run_push(run, q->p, X->par, X->n_param, &q->sol, 0))
    return MRT_ENOMEM;
  st = &run->steps[run->n_steps - 1];
  st->event = event;
  st->event_output = output;
  st->branch = X->branch;
  st->arclength = q->s * X->sc[q->sol.n_state + q->sol.n_unknown];
  st->dpds = q->tp / X->sc[q->sol.n_state + q->sol.n_unknown];
  return MRT_OK;
}

/* One candidate event of a step. */
typedef struct cand {
  int which; /* F_FOLD, F_BRANCH or an output index */
  double fa, fb, frac;
} cand;

static void note(const cont_ctx *X, const char *fmt, double v, int k) {
  if (!X->opt->quiet)
    fprintf(stderr, fmt, X->pname, v, k);
}

/* Null vector at the branch point e orthogonal to its tangent: the other
 * branch's direction (replaces e's tangent). */
static int other_branch(cont_ctx *X, pt *e, mrt_report *rep) {
  mrt_arc A = arc_of(X, e, e, 0.0);
  mrt_solution v;
  double vp, c;
  int det, st, i;
  const int N = e->sol.n_total * e->sol.n_state, nu = e->sol.n_unknown;
  memset(&v, 0, sizeof v);
  X->par[X->param] = e->p;
  st = mrt_solver_bordered(X->S, X->par, &e->sol, &A, 1, &v, &vp, &det, rep);
  if (st) {
    mrt_solution_free(&v);
    return st;
  }
  c = mrt_arc_dot(&A, &v, vp, &e->tan, e->tp);
  for (i = 0; i < N; i++)
    v.y[i] -= c * e->tan.y[i];
  for (i = 0; i < nu; i++)
    v.unk[i] -= c * e->tan.unk[i];
  vp -= c * e->tp;
  /* head towards `to` when the new branch moves the parameter at all */
  if (mrt_arc_normalize(&A, &v, &vp, vp * X->dir < 0.0 ? -1.0 : 1.0)) {
    mrt_solution_free(&v);
    mrt_report_set(rep, MRT_ESINGULAR, "no second branch direction at the "
                                       "branch point");
    return MRT_ESINGULAR;
  }
  mrt_solution_free(&e->tan);
  e->tan = v; /* v is on e's mesh (mrt_solver_bordered) */
  e->tp = vp;
  e->det = 0;
  return MRT_OK;
}

int mrt_cont_from(const mrt_problem *P, const mrt_options *opt,
                  mrt_start *start, const mrt_continuation *c,
                  int switch_branch, mrt_run *run, mrt_progress_fn progress,
                  void *progress_data) {
  mrt_options defopt;
  cont_ctx X;
  mrt_report rep;
  pt a, b, e;
  double t0 = mrt_now(), ds, ds0, dsmax, dsmin, L;
  int st = MRT_OK, i, n, nu, n_param, max_points, switched = 0, npts = 0;
  char msg[1400];
  memset(run, 0, sizeof *run);
  memset(&X, 0, sizeof X);
  memset(&a, 0, sizeof a);
  memset(&b, 0, sizeof b);
  memset(&e, 0, sizeof e);
  memset(&rep, 0, sizeof rep);
  /* the run's numbering: the view's (a stage's) or the problem's own */
  run->P = start->view ? &start->view->V : P;
  run->is_cont = 1;
  run->failed_step = -1;
  run->failed_value = NAN;
  if (!opt) {
    mrt_options_default(&defopt, P);
    opt = &defopt;
  }
  X.S = mrt_solver_new(P, opt, &run->rep);
  if (!X.S)
    return run->rep.status;
  /* the factors of a corrector's last iterates give its point's
   * determinant sign and tangent (solve.c, near; else the tangent is
   * factored afresh), and a solve along the same arclength row (a trial
   * point locating an event) starts from the factors held; a corrector
   * with a new row starts from a fresh Jacobian (newton.c,
   * held_row_same) */
  mrt_solver_keep_factors(X.S, 1);
  if (mrt_solver_set_view(X.S, start->view, &run->rep)) {
    mrt_solver_free(X.S);
    return run->rep.status;
  }
  n_param = P->n_param;
  n = P->n_state;
  nu = P->n_unknown;
  if (!c || c->param < 0 || c->param >= n_param || isinf(c->from) ||
      !isfinite(c->to) || !(c->step >= 0.0) || !(c->max_step >= 0.0) ||
      c->max_points < 0) {
    mrt_solver_free(X.S);
    mrt_report_set(&run->rep, MRT_EUSAGE,
            "bad continuation: need a parameter index, finite from/to, "
            "steps >= 0 and max_points >= 0");
    return MRT_EUSAGE;
  }
  if (!mrt_has_pjac(P)) {
    mrt_solver_free(X.S);
    mrt_report_set(&run->rep, MRT_EINVAL,
            "continuation needs the problem's parameter Jacobians (memc "
            "emits them from ABI version 2 on): regenerate the program");
    return MRT_EINVAL;
  }
  run->cont = *c;
  X.P = P;
  X.W = start->view;
  X.opt = opt;
  X.run = run;
  X.n_param = n_param;
  X.param = c->param;
  X.nout = P->n_output;
  X.pname = run->P->params[c->param].name ? run->P->params[c->param].name
                                          : "?";
  X.par = malloc(sizeof(double) * (n_param ? (size_t)n_param : 1));
  X.par2 = malloc(sizeof(double) * (n_param ? (size_t)n_param : 1));
  X.sc = malloc(sizeof(double) * ((size_t)n + nu + 1));
  X.ga = malloc(sizeof(double) * (4 * (size_t)X.nout + 1));
  if (!X.par || !X.par2 || !X.sc || !X.ga)
    goto nomem;
  X.gb = X.ga + X.nout;
  X.gt = X.gb + X.nout;
  X.ge = X.gt + X.nout;
  if (n_param)
    memcpy(X.par, start->par, sizeof(double) * (size_t)n_param);
  /* the first point: from the start the plan made (the problem's guess,
   * or the end of its preparation stage) */
  a.sol = start->guess;
  memset(&start->guess, 0, sizeof start->guess);
  st = start->status;
  rep = start->rep;
  run->cont.from = X.par[X.param];
  run->sweep.param = c->param;
  run->sweep.from = run->cont.from;
  run->sweep.to = c->to;
  if (run->cont.from == c->to) {
    mrt_report_set(&run->rep, MRT_EUSAGE, "bad continuation: from equals to");
    st = MRT_EUSAGE;
    goto done;
  }
  if (!st)
    st = mrt_solve(X.S, X.par, &a.sol, &rep);
  if (st) {
    run->failed_step = 0;
    run->failed_value = run->cont.from;
    run->rep = rep;
    snprintf(msg, sizeof msg, "continuation point 0 (%.64s = %g): %.700s", X.pname,
             run->cont.from, rep.message);
    mrt_report_set(&run->rep, st == MRT_ENOMEM ? st : MRT_ESTEP, msg);
    st = run->rep.status;
    goto done;
  }
  a.p = X.par[X.param];
  L = fabs(c->to - run->cont.from);
  X.lo = fmin(run->cont.from, c->to);
  X.hi = fmax(run->cont.from, c->to);
  X.dir = c->to > run->cont.from ? 1.0 : -1.0;
  /* scales: max(1, max|y_j|), max(1, |u|), and the parameter's range */
  for (i = 0; i < n; i++) {
    int p;
    X.sc[i] = 1.0;
    for (p = 0; p < a.sol.n_total; p++)
      X.sc[i] = fmax(X.sc[i], fabs(a.sol.y[(size_t)p * n + i]));
  }
  for (i = 0; i < nu; i++)
    X.sc[n + i] = fmax(1.0, fabs(a.sol.unk[i]));
  X.sc[n + nu] = L;
  ds0 = (c->step > 0.0 ? c->step : L / 50.0) / L;
  dsmax = (c->max_step > 0.0 ? c->max_step : L / 10.0) / L;
  if (ds0 > dsmax)
    ds0 = dsmax;
  dsmin = MIN_STEP_FRAC * ds0;
  max_points = c->max_points > 0 ? c->max_points : 1000;
  run->cont.step = ds0 * L;
  run->cont.max_step = dsmax * L;
  run->cont.max_points = max_points;
  /* its tangent: bordered with e_p first, then with itself (for the
   * determinant that the branch-point test compares) */
  if ((st = tangent(&X, &a, NULL, &rep)))
    goto fail0;
  if (a.tp * X.dir < 0.0)
    mrt_arc_scale(&a.tan, &a.tp, -1.0);
  if ((st = pt_copy(&e, &a)) || (st = tangent(&X, &a, &e, &rep)))
    goto fail0;
  a.s = 0.0;
  if ((st = out_slopes(&X, &a, X.ga)))
    goto nomem;
  if (push(&X, &a, MRT_EV_NONE, -1))
    goto nomem;
  npts = 1;
  if (progress)
    progress(progress_data, run->n_steps, max_points, a.p);

  ds = ds0;
  while (npts < max_points) {
    cand cd[64];
    int ncd = 0, k, end = 0, located;
    double rel_loc;
    double ang, bound = 0.0;
    if (opt->interrupt && *opt->interrupt) {
      snprintf(msg, sizeof msg,
               "interrupted after continuation point %d (%s = %g); the "
               "converged points are kept",
               npts - 1, X.pname, a.p);
      mrt_report_set(&run->rep, MRT_EINTR, msg);
      st = MRT_EINTR;
      goto done;
    }
    st = point_at(&X, &a, NULL, ds, &b, &rep);
    if (st == MRT_ENOMEM)
      goto nomem;
    ang = st ? -1.0 : continuity(&X, &a, &b, ds);
    if (ang < 0.0) {
      ds *= 0.5;
      if (ds < dsmin) {
        run->failed_step = npts;
        run->failed_value = a.p;
        if (st)
          run->rep = rep;
        snprintf(msg, sizeof msg,
                 "continuation step %d from %.64s = %.10g failed even with the "
                 "step cut to %.3g: %.700s",
                 npts, X.pname, a.p, ds * 2.0 * L,
                 st ? rep.message
                    : "the branch turns too sharply there (or another "
                      "branch is too close) to follow it");
        mrt_report_set(&run->rep, MRT_ESTEP, msg);
        st = MRT_ESTEP;
        if (!opt->quiet)
          fprintf(stderr, "memrt: %s\n", msg);
        goto done;
      }
      continue;
    }
    if ((st = out_slopes(&X, &b, X.gb)))
      goto nomem;
    /* candidate events of this step, ordered along it */
    /* a fold needs a definite turn: along a neutral family (the branch
     * runs at constant p, |dp/ds| at roundoff) the sign of dp/ds is noise */
    if (a.tp != 0.0 && b.tp != 0.0 && (a.tp > 0.0) != (b.tp > 0.0) &&
        fmax(fabs(a.tp), fabs(b.tp)) > 1e-6) {
      cd[ncd].which = F_FOLD;
      cd[ncd].fa = a.tp;
      cd[ncd].fb = b.tp;
      cd[ncd].frac = a.tp / (a.tp - b.tp);
      ncd++;
    } else if (a.det && b.det && a.det != b.det) {
      cd[ncd].which = F_BRANCH;
      cd[ncd].fa = a.det;
      cd[ncd].fb = b.det;
      cd[ncd].frac = 0.5;
      ncd++;
    }
    for (k = 0; k < X.nout && ncd < 64; k++) {
      double fa = X.ga[k], fb = X.gb[k];
      double noise = 1e-6 * (fabs(a.sol.out[k]) + fabs(b.sol.out[k])) + 1e-300;
      if (P->outputs[k].d_num >= 0 || !isfinite(fa) || !isfinite(fb) ||
          fabs(fa) <= noise || fabs(fb) <= noise || (fa > 0.0) == (fb > 0.0))
        continue;
      cd[ncd].which = k;
      cd[ncd].fa = fa;
      cd[ncd].fb = fb;
      cd[ncd].frac = fa / (fa - fb);
      ncd++;
    }
    if (b.p < X.lo || b.p > X.hi) {
      end = 1;
      bound = b.p < X.lo ? X.lo : X.hi;
    }
    /* insertion sort by estimated position */
    for (k = 1; k < ncd; k++) {
      cand t = cd[k];
      int j = k - 1;
      while (j >= 0 && cd[j].frac > t.frac) {
        cd[j + 1] = cd[j];
        j--;
      }
      cd[j + 1] = t;
    }
    located = 0;
    rel_loc = 0.0;
    for (k = 0; k < ncd; k++) {
      double fe;
      int kind = cd[k].which == F_FOLD     ? MRT_EV_FOLD
                 : cd[k].which == F_BRANCH ? MRT_EV_BRANCH
                                           : MRT_EV_EXTREMUM;
      /* an output's extremum at the event just located in this step: the
       * same point, which keeps one row anyway (below); outputs
       * proportional to each other (E_bend and E_bend_kT, F_collar_pN =
       * 134 p_collar, which locate's absolute test alone missed) or one
       * following the parameter (at a fold) are not located again
       * (mrt_cont_same_event) */
      if (kind == MRT_EV_EXTREMUM && located &&
          mrt_cont_same_event(X.ge[cd[k].which], cd[k].fa, cd[k].fb,
                              rel_loc))
        continue;
      st = locate(&X, cd[k].which, &a, &b, cd[k].fa, cd[k].fb, 0.0, &e, &rep);
      if (st == MRT_ENOMEM)
        goto nomem;
      if (st) {
        if (!opt->quiet)
          fprintf(stderr, "memrt: could not locate the %s near %s = %g: %s\n",
                  mrt_event_name(kind), X.pname, a.p, rep.message);
        continue;
      }
      fe = e.p;
      if ((st = out_slopes(&X, &e, X.ge)))
        goto nomem;
      located = 1;
      /* the located output's slope there against its slopes at a and b
       * (a fold or branch point: 0, the absolute test alone) */
      rel_loc = kind == MRT_EV_EXTREMUM
                    ? fabs(X.ge[cd[k].which]) /
                          fmax(fabs(cd[k].fa), fabs(cd[k].fb))
                    : 0.0;
      if (end && (fe < X.lo || fe > X.hi))
        continue; /* beyond the end of the range */
      /* one row per point: outputs proportional to each other have their
       * extremum at the same point (the row names the first), and an
       * output that follows the parameter (radius = r_p) has its extremum
       * at the fold (the fold's row stays) */
      if (run->n_steps > 0 && run->steps[run->n_steps - 1].event &&
          fabs(run->steps[run->n_steps - 1].arclength - e.s * X.sc[n + nu]) <=
              1e-4 * fabs(b.s - a.s) * X.sc[n + nu]) {
        mrt_step *last = &run->steps[run->n_steps - 1];
        if (kind == MRT_EV_EXTREMUM)
          continue;
        if (last->event == MRT_EV_EXTREMUM) { /* the fold replaces it */
          free(last->par);
          mrt_solution_free(&last->sol);
          run->n_steps--;
          npts--;
        }
      }
      if (push(&X, &e, kind, kind == MRT_EV_EXTREMUM ? cd[k].which : -1))
        goto nomem;
      npts++;
      /* an extremum is reported with the next point: a fold located
       * after it at the same place replaces its row (above), and a row
       * the callback has seen is final (memrt.h; the HDF5 stream never
       * rewrites one).  Every path after this loop pushes and reports a
       * point, or ends the run (whose files get every kept step). */
      if (progress && kind != MRT_EV_EXTREMUM)
        progress(progress_data, run->n_steps, max_points, e.p);
      if (kind == MRT_EV_FOLD) {
        note(&X, "memrt: fold at %s = %.10g (point %d): the branch turns\n",
             fe, run->n_steps - 1);
        X.branch++;
      } else if (kind == MRT_EV_BRANCH) {
        note(&X, "memrt: branch point at %s = %.10g (point %d)\n", fe,
             run->n_steps - 1);
        if (switch_branch && !switched) {
          /* restart from the branch point along the other branch */
          if ((st = other_branch(&X, &e, &rep)))
            goto fail0;
          switched = 1;
          X.branch++;
          if (pt_copy(&a, &e))
            goto nomem;
          if ((st = out_slopes(&X, &a, X.ga)))
            goto nomem;
          if (!opt->quiet)
            fprintf(stderr, "memrt: switching to the other branch\n");
          goto next_step;
        }
      }
    }
    if (end) {
      st = locate_end(&X, &a, &b, bound, &e, &rep);
      if (st == MRT_ENOMEM)
        goto nomem;
      if (st) {
        run->rep = rep;
        snprintf(msg, sizeof msg,
                 "the last point (%.64s = %g) could not be solved: %.700s", X.pname,
                 bound, rep.message);
        mrt_report_set(&run->rep, MRT_ESTEP, msg);
        run->failed_step = npts;
        run->failed_value = bound;
        goto done;
      }
      if (push(&X, &e, MRT_EV_END, -1))
        goto nomem;
      npts++;
      if (progress)
        progress(progress_data, run->n_steps, max_points, e.p);
      st = MRT_OK;
      break;
    }
    if (push(&X, &b, MRT_EV_NONE, -1))
      goto nomem;
    npts++;
    if (progress)
      progress(progress_data, run->n_steps, max_points, b.p);
    /* the next step: by Newton's effort and the tangent's turn */
    {
      double f = b.iters <= 2 ? 1.6 : b.iters <= 4 ? 1.25 : b.iters <= 7 ? 1.0
                                                                          : 0.6;
      if (ang > GOOD_ANGLE)
        f = fmin(f, fmax(0.5, GOOD_ANGLE / ang));
      ds = fmin(ds * f, dsmax);
    }
    if (pt_copy(&a, &b))
      goto nomem;
    /* the mesh for the next step, from b's own defects (the last pass's
     * when no event was located in this step; b is kept as solved):
     * intervals above REFINE_AHEAD rtol get their midpoint now, so the
     * next corrector starts where its mesh pass would most likely have
     * put it (the pass after Newton still judges); else a mesh finer than
     * the tolerance needs is coarsened (the solver merges only in a pass
     * that refines) */
    if (ncd == 0) {
      int r;
      X.par[X.param] = a.p;
#ifdef MRT_SOLVE_TRACE /* measurements: MRT_NO_PREREF=1 refines nothing ahead */
      if (getenv("MRT_NO_PREREF"))
        r = 0;
      else
#endif
      if ((r = mrt_solver_refine(X.S, X.par, &a.sol, &a.tan, REFINE_AHEAD)) < 0)
        goto nomem;
      if (!r)
        mrt_solver_coarsen(X.S, &a.sol, &a.tan, MRT_COARSEN_DROP(a.sol.n_total));
    }
    rescale(&X, &a);
    if ((st = out_slopes(&X, &a, X.ga)))
      goto nomem;
  next_step:;
  }
  st = MRT_OK;
  if (npts >= max_points && !opt->quiet && run->n_steps > 0 &&
      run->steps[run->n_steps - 1].event != MRT_EV_END)
    fprintf(stderr,
            "memrt: continuation ended after max_points = %d points at %s = "
            "%g\n",
            max_points, X.pname, run->steps[run->n_steps - 1].value);
  memset(&run->rep, 0, sizeof run->rep);
  if (switch_branch && !switched && !opt->quiet)
    fprintf(stderr, "memrt: --switch: no branch point was met\n");
  goto done;
fail0:
  run->rep = rep;
  snprintf(msg, sizeof msg, "continuation at %.64s = %g: %.700s", X.pname, a.p,
           rep.message);
  mrt_report_set(&run->rep, st, msg);
  goto done;
nomem:
  st = MRT_ENOMEM;
  memset(&run->rep, 0, sizeof run->rep);
  mrt_report_set(&run->rep, st, "out of memory during the continuation");
done:
  run->rep.status = st;
  run->planned = run->n_steps;
  run->sweep.steps = run->n_steps > 1 ? run->n_steps - 1 : 1;
  run->seconds = mrt_now() - t0;
  mrt_run_derivatives(run);
  pt_free(&a);
  pt_free(&b);
  pt_free(&e);
  mrt_solution_free(&X.w);
  free(X.par);
  free(X.par2);
  free(X.sc);
  free(X.ga);
  mrt_solver_free(X.S);
  return st;
}
