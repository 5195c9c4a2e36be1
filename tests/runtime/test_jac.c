/*
 * test_jac.c -- runtime.jac.<problem>: structural checks and the finite
 * difference Jacobian check of one hand-written test problem.  Usage:
 * test_jac NAME [PARAM=VALUE]...
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#include <math.h>

/* The checker must be able to fail: a Bratu copy with one wrong dfdy
 * entry and one bc_jac entry outside its mask must be rejected. */
static void bad_rhs_jac(int phase, double t, const double *y,
                        const double *par, const double *unk, double *dfdy,
                        double *dfdu, double *dfdt) {
  tp_bratu.rhs_jac(phase, t, y, par, unk, dfdy, dfdu, dfdt);
  dfdy[2] *= 1.0001;
}

static void bad_bc_jac(const double *e, const double *par, const double *unk,
                       double *dgde, double *dgdu) {
  tp_bratu.bc_jac(e, par, unk, dgde, dgdu);
  dgde[1] = 1e-3;
}

static int selftest(void) {
  mrt_problem P = tp_bratu;
  P.rhs_jac = bad_rhs_jac;
  int b1 = tu_check_jac(&P, NULL, 5, 1u, NULL);
  P = tp_bratu;
  P.bc_jac = bad_bc_jac;
  int b2 = tu_check_jac(&P, NULL, 5, 1u, NULL);
  printf("selftest: wrong dfdy -> %d bad entries, mask violation -> %d\n", b1,
         b2);
  return b1 > 0 && b2 > 0 ? 0 : 1;
}

/* The tether's force balance dQ/dalpha = -f (see tp_tether.c), checked
 * on the equations at random points: Q has no explicit alpha dependence,
 * so dQ/dalpha is the derivative of Q along the rhs direction. */
static int tether_identity(const double *par) {
  const mrt_problem *P = &tp_tether;
  double y[6], f[6], yp[6], ym[6], q[3], qp[3], qm[3], unk[1] = {7.3};
  double worst = 0;
  unsigned long long s = 88172645463325252ull;
  for (int pt = 0; pt < 200; pt++) {
    double r[7];
    for (int i = 0; i < 7; i++) {
      s ^= s << 13, s ^= s >> 7, s ^= s << 17;
      r[i] = (double)(s >> 11) / 9007199254740992.0;
    }
    double a = 0.5 * r[0] * r[0] * r[0];
    y[0] = 0.01 + r[1], y[1] = r[2] - 0.5, y[2] = 3 * (r[3] - 0.5);
    y[3] = 4 * (r[4] - 0.5), y[4] = 2 * (r[5] - 0.5), y[5] = 200 * r[6];
    P->rhs(0, a, y, par, unk, f);
    P->oexpr(0, a, y, par, unk, q);
    double h = 1e-7 / (1 + fabs(f[3]) + fabs(f[2]));
    for (int i = 0; i < 6; i++) yp[i] = y[i] + h * f[i], ym[i] = y[i] - h * f[i];
    P->oexpr(0, a, yp, par, unk, qp);
    P->oexpr(0, a, ym, par, unk, qm);
    double dq = (qp[1] - qm[1]) / (2 * h);
    double e = fabs(dq + q[0]) / (1 + fabs(q[0]) + fabs(f[4]) + fabs(f[5]));
    if (e > worst) worst = e;
  }
  printf("tether: force balance dQ/dalpha + f at 200 random points: worst "
         "normalised error %.3e (tol 1e-5) %s\n",
         worst, worst <= 1e-5 ? "ok" : "FAIL");
  return worst <= 1e-5 ? 0 : 1;
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: %s PROBLEM [PARAM=VALUE]...\n", argv[0]);
    return 2;
  }
  if (strcmp(argv[1], "selftest") == 0) return selftest();
  const mrt_problem *P = tu_problem(argv[1]);
  if (!P) {
    fprintf(stderr, "%s: unknown problem '%s'\n", argv[0], argv[1]);
    return 2;
  }
  double par[32];
  unsigned char positive[32] = {0};
  tu_defaults(P, par);
  for (int i = 2; i < argc; i++) {
    char name[64];
    double v;
    const char *eq = strchr(argv[i], '=');
    if (!eq || eq - argv[i] >= (long)sizeof name) return 2;
    memcpy(name, argv[i], (size_t)(eq - argv[i]));
    name[eq - argv[i]] = 0;
    v = atof(eq + 1);
    int k = tu_param(P, name);
    if (k < 0) {
      fprintf(stderr, "%s: no parameter '%s'\n", argv[0], name);
      return 2;
    }
    par[k] = v;
  }
  /* radii stay positive: the tether's x enters as 1/x^3 */
  if (strcmp(argv[1], "tether") == 0 || strcmp(argv[1], "pole") == 0)
    positive[0] = 1;
  int bad0 = strcmp(argv[1], "tether") == 0 ? tether_identity(par) : 0;
  int bad = bad0 + tu_check_struct(P);
  bad += tu_check_jac(P, par, 40, 12345u, positive);
  printf("%s\n", bad ? "FAIL" : "PASS");
  return bad ? 1 : 0;
}
