/*
 * testutil.c -- helpers shared by the runtime tests.
 *
 * The Jacobian checker is the safety net under every numerical test: a
 * wrong hand-written (or generated) derivative does not make Newton fail,
 * it makes it converge slowly or to a subtly different mesh, so it is
 * checked separately and directly.  Central differences with a step
 * relative to the variable have truncation error ~(h/x)^2 and roundoff
 * ~eps|f|/h; the acceptance bound below is the sum of both plus a small
 * relative slack, so the check is tight but never flaky.
 */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

const mrt_problem *tu_problem(const char *name) {
  static const struct {
    const char *name;
    const mrt_problem *P;
  } tab[] = {
      {"mathieu", &tp_mathieu}, {"bratu", &tp_bratu},
      {"bratu_s", &tp_bratu_s}, {"bratu_up", &tp_bratu_up}, {"layer", &tp_layer}, {"pole", &tp_pole},
      {"three", &tp_three},     {"tether", &tp_tether},
      {"nanrhs", &tp_nanrhs},   {"buckle", &tp_buckle},   {"cubic", &tp_cubic},
      {"stage", &tp_stage},
  };
  for (size_t i = 0; i < sizeof tab / sizeof tab[0]; i++)
    if (strcmp(tab[i].name, name) == 0) return tab[i].P;
  return NULL;
}

double tu_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int tu_rel(const char *what, double got, double want, double tol) {
  double err = fabs(got - want) / fabs(want);
  int bad = !(err <= tol);
  printf("%-44s got %.12g want %.12g  relerr %.3e (tol %.1e) %s\n", what, got,
         want, err, tol, bad ? "FAIL" : "ok");
  return bad;
}

int tu_abs(const char *what, double got, double want, double tol) {
  double err = fabs(got - want);
  int bad = !(err <= tol);
  printf("%-44s got %.12g want %.12g  abserr %.3e (tol %.1e) %s\n", what, got,
         want, err, tol, bad ? "FAIL" : "ok");
  return bad;
}

int tu_req(int cond, const char *fmt, ...) {
  if (cond) return 0;
  va_list ap;
  va_start(ap, fmt);
  printf("FAIL: ");
  vprintf(fmt, ap);
  printf("\n");
  va_end(ap);
  return 1;
}

void tu_defaults(const mrt_problem *P, double *par) {
  for (int i = 0; i < P->n_param; i++) par[i] = P->param_default[i];
}

int tu_param(const mrt_problem *P, const char *name) {
  for (int i = 0; i < P->n_param; i++)
    if (strcmp(P->params[i].name, name) == 0) return i;
  return -1;
}

/* ------------------------------------------------------------------ */

typedef struct rng {
  unsigned long long s;
} rng;

static double urand(rng *r) { /* uniform in [-1, 1) */
  r->s ^= r->s << 13;
  r->s ^= r->s >> 7;
  r->s ^= r->s << 17;
  return (double)(r->s >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

/* Accumulates the worst normalised error of one Jacobian block. */
typedef struct jstat {
  const char *name;
  double worst;
  int bad, checked;
} jstat;

static double step_for(double v) { return 1e-6 * fmax(fabs(v), 1e-2); }

/* Compare analytic a with central difference (fp - fm)/(2h); fabs_f is a
 * magnitude of the function values for the roundoff estimate. */
static void cmp(jstat *js, double a, double fp, double fm, double h,
                const char *where, int i, int j) {
  double fd = (fp - fm) / (2 * h);
  double roundoff = 1e-15 * (fabs(fp) + fabs(fm)) / h;
  double bound = 2e-5 * fmax(fabs(a), fabs(fd)) + 100 * roundoff + 1e-300;
  double e = fabs(a - fd) / bound;
  js->checked++;
  if (!(e <= 1.0)) {
    if (js->bad < 8)
      printf("  %s %s[%d][%d]: analytic %.10g, central diff %.10g\n", where,
             js->name, i, j, a, fd);
    js->bad++;
  }
  if (e > js->worst || e != e) js->worst = e;
}

int tu_check_struct(const mrt_problem *P) {
  int bad = 0;
  const int n = P->n_state, m = P->n_phase, nu = P->n_unknown;
  bad += tu_req(P->abi_version == MRT_ABI_VERSION, "abi_version");
  bad += tu_req(P->n_bc == m * n + nu, "n_bc %d != m*n+nu %d", P->n_bc,
                m * n + nu);
  /* optional (memrt_abi.h): spec strings, lines, masks, unknown_guess,
   * bounds_jac, tolerances */
  bad += tu_req(P->name != NULL, "name");
  bad += tu_req(P->rhs && P->rhs_jac && P->bc && P->bc_jac && P->bounds &&
                    P->guess && P->oexpr && P->output,
                "callbacks");
  for (int i = 0; i < n; i++)
    bad += tu_req(P->states[i].name && P->states[i].unit && P->states[i].doc,
                  "state %d name", i);
  for (int i = 0; i < P->n_param; i++)
    bad += tu_req(P->params[i].name && P->params[i].unit &&
                      isfinite(P->param_default[i]),
                  "param %d", i);
  for (int i = 0; i < nu; i++)
    bad += tu_req(P->unknowns[i].name != NULL, "unknown %d", i);
  for (int i = 0; i < P->n_output; i++)
    bad += tu_req(P->outputs[i].n.name != NULL &&
                      P->outputs[i].d_num < P->n_output &&
                      P->outputs[i].d_den < P->n_output,
                  "output %d", i);
  for (int k = 0; k < m; k++)
    bad += tu_req(P->phases[k].name && P->phases[k].nodes >= 2, "phase %d", k);
  for (int i = 0; P->rhs_line && i < m * n; i++)
    bad += tu_req(P->rhs_line[i] > 0, "rhs_line %d", i);
  for (int i = 0; P->bc_line && i < P->n_bc; i++)
    bad += tu_req(P->bc_line[i] > 0, "bc_line %d", i);
  for (int i = 0; i < P->n_agg; i++)
    bad += tu_req(P->aggs[i].expr >= 0 && P->aggs[i].expr < P->n_oexpr &&
                      P->aggs[i].phase >= -1 && P->aggs[i].phase < m &&
                      !(P->aggs[i].phase == -1 &&
                        P->aggs[i].kind <= MRT_AGG_END),
                  "agg %d", i);
  bad += tu_req(P->rtol >= 0 && P->atol >= 0 && P->max_nodes >= 0,
                "tolerances (0: the runtime's)");
  return bad;
}

static int has_pjac(const mrt_problem *P) {
  return P->rhs_pjac && P->bc_pjac && P->bounds_pjac;
}

int tu_check_jac(const mrt_problem *P, const double *par_in, int npoints,
                 unsigned seed, const unsigned char *positive) {
  const int n = P->n_state, m = P->n_phase, nu = P->n_unknown;
  const int nb = P->n_bc, ne = 2 * m * n;
  const int nt = n > nu ? n : nu;
  rng r = {0x9E3779B97F4A7C15ull ^ ((unsigned long long)seed * 2654435761u)};
  double *par = calloc((size_t)P->n_param + 1, sizeof *par);
  double *unk0 = calloc((size_t)nu + 1, sizeof *unk0);
  double *unk = calloc((size_t)nu + 1, sizeof *unk);
  double *y = calloc((size_t)n, sizeof *y);
  double *fp = calloc((size_t)nt + 1, sizeof *fp);
  double *fm = calloc((size_t)nt + 1, sizeof *fm);
  double *dfdy = calloc((size_t)(n * n), sizeof *dfdy);
  double *dfdu = calloc((size_t)(n * nu) + 1, sizeof *dfdu);
  double *dfdt = calloc((size_t)n, sizeof *dfdt);
  double *ends = calloc((size_t)ne, sizeof *ends);
  double *gp = calloc((size_t)nb, sizeof *gp);
  double *gm = calloc((size_t)nb, sizeof *gm);
  double *dgde = calloc((size_t)(nb * ne), sizeof *dgde);
  double *dgdu = calloc((size_t)(nb * nu) + 1, sizeof *dgdu);
  double *st = calloc((size_t)m, sizeof *st), *ln = calloc((size_t)m, sizeof *ln);
  double *st2 = calloc((size_t)m, sizeof *st2), *ln2 = calloc((size_t)m, sizeof *ln2);
  double *dst = calloc((size_t)(m * nu) + 1, sizeof *dst);
  double *dln = calloc((size_t)(m * nu) + 1, sizeof *dln);
  jstat jy = {"dfdy", 0, 0, 0}, ju = {"dfdu", 0, 0, 0}, jt = {"dfdt", 0, 0, 0};
  jstat je = {"dgde", 0, 0, 0}, jgu = {"dgdu", 0, 0, 0};
  jstat jbs = {"dstart", 0, 0, 0}, jbl = {"dlen", 0, 0, 0};
  /* parameter Jacobians (ABI 2), when the problem has them */
  const int np = P->n_param, haveP = has_pjac(P);
  double *dfdp = calloc((size_t)(n * np) + 1, sizeof *dfdp);
  double *dgdp = calloc((size_t)(nb * np) + 1, sizeof *dgdp);
  double *dstp = calloc((size_t)(m * np) + 1, sizeof *dstp);
  double *dlnp = calloc((size_t)(m * np) + 1, sizeof *dlnp);
  jstat jp = {"dfdp", 0, 0, 0}, jgp = {"dgdp", 0, 0, 0};
  jstat jbsp = {"dstart_p", 0, 0, 0}, jblp = {"dlen_p", 0, 0, 0};
  int mask_bad = 0, nonfinite = 0;

  if (par_in)
    memcpy(par, par_in, (size_t)P->n_param * sizeof *par);
  else
    tu_defaults(P, par);
  if (nu && P->unknown_guess) P->unknown_guess(par, unk0); /* else 0 */

  /* Perturb a guess value: multiplicatively for positive states, else by
   * a fraction of its magnitude plus an absolute amount. */
  for (int pt = 0; pt < npoints; pt++) {
    char where[64];
    snprintf(where, sizeof where, "point %d", pt);
    for (int u = 0; u < nu; u++)
      unk[u] = unk0[u] + 0.3 * (fabs(unk0[u]) + 1) * urand(&r);
    P->bounds(par, unk, st, ln);

    for (int k = 0; k < m; k++) {
      /* half the points land near the phase start, where the tether's
       * pole singularity lives */
      double f01 = 0.5 * (urand(&r) + 1);
      if (pt % 2) f01 = f01 * f01 * f01 * f01 * 1e-3;
      double t = st[k] + f01 * ln[k];
      P->guess(k, t, par, unk, y);
      for (int j = 0; j < n; j++) {
        if (positive && positive[j])
          y[j] *= exp(0.3 * urand(&r));
        else
          y[j] += 0.3 * (fabs(y[j]) + 1) * urand(&r);
      }
      P->rhs_jac(k, t, y, par, unk, dfdy, dfdu, dfdt);
      for (int i = 0; i < n * n; i++) nonfinite += !isfinite(dfdy[i]);
      for (int j = 0; j < n; j++) {
        double h = step_for(y[j]), save = y[j];
        y[j] = save + h;
        P->rhs(k, t, y, par, unk, fp);
        y[j] = save - h;
        P->rhs(k, t, y, par, unk, fm);
        y[j] = save;
        for (int i = 0; i < n; i++)
          cmp(&jy, dfdy[i * n + j], fp[i], fm[i], h, where, i, j);
      }
      for (int u = 0; u < nu; u++) {
        double h = step_for(unk[u]), save = unk[u];
        unk[u] = save + h;
        P->rhs(k, t, y, par, unk, fp);
        unk[u] = save - h;
        P->rhs(k, t, y, par, unk, fm);
        unk[u] = save;
        for (int i = 0; i < n; i++)
          cmp(&ju, dfdu[i * nu + u], fp[i], fm[i], h, where, i, u);
      }
      {
        double h = 1e-6 * fmax(ln[k] * 1e-3, fabs(t - st[k]));
        P->rhs(k, t + h, y, par, unk, fp);
        P->rhs(k, t - h, y, par, unk, fm);
        for (int i = 0; i < n; i++) cmp(&jt, dfdt[i], fp[i], fm[i], h, where, i, 0);
      }
      if (haveP) {
        P->rhs_pjac(k, t, y, par, unk, dfdp);
        for (int q = 0; q < np; q++) {
          double h = step_for(par[q]), save = par[q];
          par[q] = save + h;
          P->rhs(k, t, y, par, unk, fp);
          par[q] = save - h;
          P->rhs(k, t, y, par, unk, fm);
          par[q] = save;
          for (int i = 0; i < n; i++)
            cmp(&jp, dfdp[i * np + q], fp[i], fm[i], h, where, i, q);
        }
      }
    }

    /* boundary conditions at random end values */
    for (int k = 0; k < m; k++) {
      P->guess(k, st[k], par, unk, ends + (2 * k) * n);
      P->guess(k, st[k] + ln[k], par, unk, ends + (2 * k + 1) * n);
    }
    for (int i = 0; i < ne; i++) ends[i] += 0.3 * (fabs(ends[i]) + 1) * urand(&r);
    P->bc_jac(ends, par, unk, dgde, dgdu);
    for (int i = 0; i < nb; i++) {
      for (int e = 0; e < ne; e++)
        if (P->bc_mask_ends && !P->bc_mask_ends[i * ne + e] &&
            dgde[i * ne + e] != 0.0) {
          printf("  dgde[%d][%d] = %g outside bc_mask_ends\n", i, e,
                 dgde[i * ne + e]);
          mask_bad++;
        }
      for (int u = 0; u < nu; u++)
        if (P->bc_mask_unk && !P->bc_mask_unk[i * nu + u] &&
            dgdu[i * nu + u] != 0.0) {
          printf("  dgdu[%d][%d] = %g outside bc_mask_unk\n", i, u,
                 dgdu[i * nu + u]);
          mask_bad++;
        }
    }
    for (int e = 0; e < ne; e++) {
      double h = step_for(ends[e]), save = ends[e];
      ends[e] = save + h;
      P->bc(ends, par, unk, gp);
      ends[e] = save - h;
      P->bc(ends, par, unk, gm);
      ends[e] = save;
      for (int i = 0; i < nb; i++) {
        cmp(&je, dgde[i * ne + e], gp[i], gm[i], h, where, i, e);
        if (P->bc_mask_ends && !P->bc_mask_ends[i * ne + e] && gp[i] != gm[i]) {
          printf("  bc %d depends on end value %d but the mask says no\n", i,
                 e);
          mask_bad++;
        }
      }
    }
    for (int u = 0; u < nu; u++) {
      double h = step_for(unk[u]), save = unk[u];
      unk[u] = save + h;
      P->bc(ends, par, unk, gp);
      unk[u] = save - h;
      P->bc(ends, par, unk, gm);
      unk[u] = save;
      for (int i = 0; i < nb; i++) {
        cmp(&jgu, dgdu[i * nu + u], gp[i], gm[i], h, where, i, u);
        if (P->bc_mask_unk && !P->bc_mask_unk[i * nu + u] && gp[i] != gm[i]) {
          printf("  bc %d depends on unknown %d but the mask says no\n", i, u);
          mask_bad++;
        }
      }
    }

    if (haveP) {
      P->bc_pjac(ends, par, unk, dgdp);
      for (int q = 0; q < np; q++) {
        double h = step_for(par[q]), save = par[q];
        par[q] = save + h;
        P->bc(ends, par, unk, gp);
        par[q] = save - h;
        P->bc(ends, par, unk, gm);
        par[q] = save;
        for (int i = 0; i < nb; i++)
          cmp(&jgp, dgdp[i * np + q], gp[i], gm[i], h, where, i, q);
      }
      P->bounds_pjac(par, unk, dstp, dlnp);
      for (int q = 0; q < np; q++) {
        double h = step_for(par[q]), save = par[q];
        par[q] = save + h;
        P->bounds(par, unk, st, ln);
        par[q] = save - h;
        P->bounds(par, unk, st2, ln2);
        par[q] = save;
        for (int k = 0; k < m; k++) {
          cmp(&jbsp, dstp[k * np + q], st[k], st2[k], h, where, k, q);
          cmp(&jblp, dlnp[k * np + q], ln[k], ln2[k], h, where, k, q);
        }
      }
      P->bounds(par, unk, st, ln);
    }

    /* phase bounds (no bounds_jac: they do not depend on the unknowns) */
    if (P->bounds_jac)
      P->bounds_jac(par, unk, dst, dln);
    else
      memset(dst, 0, sizeof(double) * (size_t)(m * nu + 1)),
          memset(dln, 0, sizeof(double) * (size_t)(m * nu + 1));
    for (int u = 0; u < nu; u++) {
      double h = step_for(unk[u]), save = unk[u];
      unk[u] = save + h;
      P->bounds(par, unk, st, ln);
      unk[u] = save - h;
      P->bounds(par, unk, st2, ln2);
      unk[u] = save;
      for (int k = 0; k < m; k++) {
        cmp(&jbs, dst[k * nu + u], st[k], st2[k], h, where, k, u);
        cmp(&jbl, dln[k * nu + u], ln[k], ln2[k], h, where, k, u);
      }
    }
  }

  jstat *all[] = {&jy, &ju, &jt, &je, &jgu, &jbs, &jbl,
                  &jp, &jgp, &jbsp, &jblp};
  int bad = mask_bad + nonfinite;
  printf("%s: Jacobian check at %d random points (seed %u):\n", P->name,
         npoints, seed);
  for (size_t i = 0; i < sizeof all / sizeof all[0]; i++) {
    printf("  %-7s %6d entries, worst error/bound %.3g, %d bad\n",
           all[i]->name, all[i]->checked, all[i]->worst, all[i]->bad);
    bad += all[i]->bad;
  }
  printf("  mask violations %d, non-finite dfdy %d -> %s\n", mask_bad,
         nonfinite, bad ? "FAIL" : "ok");
  free(par), free(unk0), free(unk), free(y), free(fp), free(fm);
  free(dfdy), free(dfdu), free(dfdt), free(ends), free(gp), free(gm);
  free(dgde), free(dgdu), free(st), free(ln), free(st2), free(ln2);
  free(dst), free(dln), free(dfdp), free(dgdp), free(dstp), free(dlnp);
  if (!haveP)
    printf("  (no parameter Jacobians: continuation refuses this problem)\n");
  return bad;
}

/* ------------------------------------------------ the progress contract */

static int row_differs(const tu_seen *z, int i) {
  const mrt_step *t = &z->run->steps[i];
  return t->value != z->value[i] || t->event != z->event[i] ||
         t->arclength != z->s[i] || t->sol.stats.det_sign != z->sign[i];
}

void tu_progress(void *data, int done, int planned, double value) {
  tu_seen *z = data;
  (void)planned, (void)value;
  z->calls++;
  if (done < z->n || done > z->run->n_steps) {
    printf("  progress: done %d after %d, with %d steps kept\n", done, z->n,
           z->run->n_steps);
    z->changed++;
  }
  for (int i = 0; i < z->n && i < z->run->n_steps; i++)
    if (row_differs(z, i)) {
      printf("  progress: row %d changed after it was reported: event %d "
             "%.12g sign %d -> event %d %.12g sign %d\n", i, z->event[i],
             z->value[i], z->sign[i], z->run->steps[i].event,
             z->run->steps[i].value, z->run->steps[i].sol.stats.det_sign);
      z->changed++;
    }
  for (int i = z->n; i < done && i < z->run->n_steps && i < TU_SEEN_MAX; i++) {
    const mrt_step *t = &z->run->steps[i];
    z->value[i] = t->value;
    z->event[i] = t->event;
    z->s[i] = t->arclength;
    z->sign[i] = t->sol.stats.det_sign;
  }
  if (done > z->n)
    z->n = done < TU_SEEN_MAX ? done : TU_SEEN_MAX;
}

int tu_seen_check(const tu_seen *z, int unreported) {
  int bad = 0;
  bad += tu_req(z->changed == 0, "%d reported rows changed or calls went back",
                z->changed);
  bad += tu_req(z->run->n_steps < TU_SEEN_MAX &&
                    z->n <= z->run->n_steps &&
                    z->n >= z->run->n_steps - unreported,
                "%d rows reported of %d kept (at most %d unreported)", z->n,
                z->run->n_steps, unreported);
  for (int i = 0; i < z->n && i < z->run->n_steps; i++)
    if (row_differs(z, i)) {
      bad += tu_req(0, "row %d differs from its report in the finished run",
                    i);
      break;
    }
  return bad;
}

void tu_guess_y0(int phase, double t, const double *par, const double *unk,
                 double *y) {
  (void)phase, (void)t, (void)par, (void)unk;
  y[0] = 0.0;
}

void tu_unknown_u0(const double *par, double *unk) {
  (void)par;
  unk[0] = 0.0;
}

void tu_oexpr_y(int phase, double t, const double *y, const double *par,
                const double *unk, double *q) {
  (void)phase, (void)t, (void)par, (void)unk;
  q[0] = y[0];
}

void tu_output_u(const double *agg, const double *par, const double *unk,
                 double *out) {
  (void)agg, (void)par;
  out[0] = unk[0];
}

const mrt_agg tu_agg_end_y[1] = {{MRT_AGG_END, 0, 0}};
const unsigned char tu_mask_ya[4] = {1, 0, 0, 0};
const unsigned char tu_mask_u[2] = {1, 1};
