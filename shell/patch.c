/*
 * patch.c -- the B-spline patch of libmemshell: knots, basis functions
 * and their derivatives (The NURBS Book, A2.2/A2.3), Gauss-Legendre
 * quadrature, the reference surface at the Greville abscissae, and the
 * assembly of the energy's residual and tangent from the kernels.
 *
 * Around the axis (u) the knots are uniform and periodic: ne0 elements,
 * ne0 control points, element e has the functions e..e+p (mod ne0) and
 * the same local basis for every e.  Along (v) the knot vector is open
 * (p+1 fold at both ends): ne1 + p control points, the first and last
 * rows interpolate the rings.  The kinematics at a point are linear in
 * the control points: x_m = sum_ab B_m(a, b) P_ab, m = x, x_1, x_2, x_11,
 * x_12, x_22, so the residual is sum_m B_m g_m and the tangent
 * sum_mm' B_m h_mm' B_m', times the weight (Gauss weight, 1/(ne0 ne1),
 * and the reference area element |X_1 x X_2| for the surface energy,
 * |X_1| for a ring's edge energy).
 */
#include "shell_int.h"

#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int ms__fail(ms_shell *s, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(s->msg, sizeof s->msg, fmt, ap);
  va_end(ap);
  return 1;
}

const char *ms_message(const ms_shell *s) { return s->msg; }
int ms_ndof(const ms_shell *s) { return s->ndof; }
int ms_nctrl(const ms_shell *s, int dir) { return s->nc[dir ? 1 : 0]; }
double *ms_state(ms_shell *s) { return s->x; }
const double *ms_reference(const ms_shell *s) { return s->X; }

/* basis functions and derivatives up to 2 at t in knot span i:
 * ders[k*(p+1) + j], k = 0..2 (The NURBS Book A2.3) */
static void ders_basis(int i, double t, int p, const double *U, double *ders) {
  double ndu[8][8], a[2][8], left[8], right[8];
  ndu[0][0] = 1.0;
  for (int j = 1; j <= p; j++) {
    left[j] = t - U[i + 1 - j];
    right[j] = U[i + j] - t;
    double saved = 0.0;
    for (int r = 0; r < j; r++) {
      ndu[j][r] = right[r + 1] + left[j - r];
      double tmp = ndu[r][j - 1] / ndu[j][r];
      ndu[r][j] = saved + right[r + 1] * tmp;
      saved = left[j - r] * tmp;
    }
    ndu[j][j] = saved;
  }
  for (int j = 0; j <= p; j++)
    ders[j] = ndu[j][p];
  for (int r = 0; r <= p; r++) {
    int s1 = 0, s2 = 1;
    a[0][0] = 1.0;
    for (int k = 1; k <= 2; k++) {
      double d = 0.0;
      int rk = r - k, pk = p - k;
      if (k > p) {
        ders[k * (p + 1) + r] = 0.0;
        continue;
      }
      if (r >= k) {
        a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
        d = a[s2][0] * ndu[rk][pk];
      }
      int j1 = rk >= -1 ? 1 : -rk;
      int j2 = r - 1 <= pk ? k - 1 : p - r;
      for (int j = j1; j <= j2; j++) {
        a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][rk + j];
        d += a[s2][j] * ndu[rk + j][pk];
      }
      if (r <= pk) {
        a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
        d += a[s2][k] * ndu[r][pk];
      }
      ders[k * (p + 1) + r] = d;
      int tmp = s1;
      s1 = s2;
      s2 = tmp;
    }
  }
  int r = p;
  for (int k = 1; k <= 2; k++) {
    for (int j = 0; j <= p; j++)
      ders[k * (p + 1) + j] *= r;
    r *= p - k;
  }
}

/* Gauss-Legendre on [0, 1] by Newton on P_n */
static void gauss(int n, double *x, double *w) {
  for (int i = 0; i < n; i++) {
    double z = cos(3.14159265358979323846 * (i + 0.75) / (n + 0.5)), dp = 1;
    for (int it = 0; it < 100; it++) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; k++) {
        double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      if (n == 1)
        p1 = z, p0 = 1;
      dp = n * (z * p1 - p0) / (z * z - 1);
      double dz = p1 / dp;
      z -= dz;
      if (fabs(dz) < 1e-16)
        break;
    }
    x[i] = 0.5 * (1 - z);
    w[i] = 1.0 / ((1 - z * z) * dp * dp);
  }
}

/* knots: periodic around (Up, ne0 + 2p + 1 entries U_i = i - p); open
 * along (Uv: p+1 zeros, 1..ne1-1, p+1 times ne1) */
static void tables(ms_shell *s) {
  int p = s->p, n1 = s->ne[1];
  double Up[64], Uv[4096 + 16];
  for (int i = 0; i <= 2 * p + 1 && i < 64; i++)
    Up[i] = i - p;
  for (int i = 0; i <= n1 + 2 * p; i++)
    Uv[i] = i <= p ? 0 : i >= n1 + p ? n1 : i - p;
  double d[3 * 8];
  for (int q = 0; q < s->nq; q++) {
    ders_basis(p, s->gx[q], p, Up, d); /* element 0 of the periodic knots */
    for (int a = 0; a <= p; a++)
      for (int k = 0; k < 3; k++)
        s->Nu[(q * (p + 1) + a) * 3 + k] = d[k * (p + 1) + a] * pow(s->ne[0], k);
  }
  for (int e = 0; e < n1; e++)
    for (int q = 0; q < s->nq; q++) {
      ders_basis(e + p, e + s->gx[q], p, Uv, d);
      for (int a = 0; a <= p; a++)
        for (int k = 0; k < 3; k++)
          s->Nv[((e * s->nq + q) * (p + 1) + a) * 3 + k] =
              d[k * (p + 1) + a] * pow(n1, k);
    }
  for (int r = 0; r < 2; r++) {
    int e = r ? n1 - 1 : 0;
    ders_basis(e + p, r ? (double)n1 : 0.0, p, Uv, d);
    for (int a = 0; a <= p; a++)
      for (int k = 0; k < 3; k++)
        s->Nr[(r * (p + 1) + a) * 3 + k] = d[k * (p + 1) + a] * pow(n1, k);
  }
  /* reference control points at the Greville abscissae, radially scaled
   * by 1/f so that the surface interpolates the exact circles there: a
   * uniform periodic B-spline with control points on a circle of radius
   * r has radius f r at their Greville abscissae, f = sum_k N_k(t)
   * cos(2 pi (g_k - t) / ne0) (t the Greville abscissa g_a of one of
   * them; the sines cancel by symmetry).  Without it a ring held at its
   * reference position would be a circle too small by O(h^2).  Only for
   * the annulus, whose rings are held in the plane (specs/shell/pull.mem);
   * a cylinder's reference is a starting guess with free radii. */
  int a = p / 2;
  double ga = a - 0.5 * (p - 1), f = 0;
  ders_basis(p, ga, p, Up, d);
  for (int k = 0; k <= p; k++)
    f += d[k] * cos(2 * 3.14159265358979323846 * (k - ga - 0.5 * (p - 1)) /
                    s->ne[0]);
  double dims[2];
  s->prob->surface_dims(s->par, dims);
  for (int j = 0; j < s->nc[1]; j++) {
    double gv = 0;
    for (int k = 1; k <= p; k++)
      gv += Uv[j + k];
    gv /= p * n1;
    for (int i = 0; i < s->nc[0]; i++) {
      double th = 2 * 3.14159265358979323846 * (i - 0.5 * (p - 1)) / s->ne[0];
      double *X = s->X0 + 3 * (i + s->nc[0] * j);
      if (s->prob->surface == MEMSHELL_SURF_CYLINDER) {
        X[0] = dims[0] * cos(th), X[1] = dims[0] * sin(th), X[2] = dims[1] * gv;
      } else {
        double r = (dims[0] + (dims[1] - dims[0]) * gv) / f;
        X[0] = r * cos(th), X[1] = r * sin(th), X[2] = 0;
      }
    }
  }
}

/* the dof of component c of control point i of ring r's row k (k = 0
 * the ring, 1 the next row inwards) */
static int ring_dof(const ms_shell *s, int r, int k, int i, int c) {
  int j = r ? s->nc[1] - 1 - k : k;
  return 3 * (i + s->nc[0] * j) + c;
}

void ms__apply_fixes(ms_shell *s, double *x) {
  const memshell_problem *pr = s->prob;
  for (int f = 0; f < pr->n_fix; f++)
    if (pr->fixes[f].kind == MEMSHELL_FIX_DISP)
      for (int i = 0; i < s->nc[0]; i++) {
        int d = ring_dof(s, pr->fixes[f].ring, 0, i, pr->fixes[f].comp);
        x[d] = s->X0[d] + s->fixval[f];
      }
  for (int f = 0; f < pr->n_fix; f++)
    if (pr->fixes[f].kind == MEMSHELL_FIX_SLOPE)
      for (int i = 0; i < s->nc[0]; i++)
        x[ring_dof(s, pr->fixes[f].ring, 1, i, pr->fixes[f].comp)] =
            x[ring_dof(s, pr->fixes[f].ring, 0, i, pr->fixes[f].comp)];
}

int ms_create(const memshell_problem *p, const double *par,
              const ms_options *o, ms_shell **out) {
  *out = NULL;
  ms_shell *s = calloc(1, sizeof *s);
  if (!s)
    return 1;
  *out = s;
  s->prob = p;
  if (o)
    s->opt = *o;
  if (p->abi_version != MEMSHELL_ABI_VERSION)
    return ms__fail(s, "problem %s was emitted for shell ABI %d, this runtime "
                    "is ABI %d: recompile the spec", p->name, p->abi_version,
                    MEMSHELL_ABI_VERSION);
  if (p->n_field != 0)
    return ms__fail(s, "problem %s has Lagrange-multiplier fields, which this "
                    "runtime does not solve yet", p->name);
  s->p = s->opt.degree ? s->opt.degree : p->degree;
  s->ne[0] = s->opt.n_elem[0] ? s->opt.n_elem[0] : p->n_elem[0];
  s->ne[1] = s->opt.n_elem[1] ? s->opt.n_elem[1] : p->n_elem[1];
  if (s->p < 2 || s->p > 6)
    return ms__fail(s, "degree %d: the shell needs 2 <= degree <= 6", s->p);
  if (s->ne[0] < s->p + 1 || s->ne[1] < 1 || s->ne[1] > 4000)
    return ms__fail(s, "mesh %d x %d: needs >= degree + 1 = %d elements around "
                    "and 1..4000 along", s->ne[0], s->ne[1], s->p + 1);
  s->nq = s->opt.n_quad ? s->opt.n_quad : s->p + 1;
  if (s->nq < 1 || s->nq > 20)
    return ms__fail(s, "%d quadrature points: 1..20", s->nq);
  s->nc[0] = s->ne[0];
  s->nc[1] = s->ne[1] + s->p;
  s->nctrl = s->nc[0] * s->nc[1];
  s->ndof = 3 * s->nctrl;
  s->nz = MEMSHELL_NK + p->n_field;
  int np1 = s->p + 1, nl = np1 * np1;
  s->nloc = 3 * nl;
  s->par = calloc((size_t)p->n_param + 1, sizeof *s->par);
  s->gx = calloc((size_t)s->nq, sizeof *s->gx);
  s->gw = calloc((size_t)s->nq, sizeof *s->gw);
  s->Nu = calloc((size_t)s->nq * np1 * 3, sizeof *s->Nu);
  s->Nv = calloc((size_t)s->ne[1] * s->nq * np1 * 3, sizeof *s->Nv);
  s->Nr = calloc((size_t)2 * np1 * 3, sizeof *s->Nr);
  s->X0 = calloc((size_t)s->ndof, sizeof(double));
  s->X = calloc((size_t)s->ndof, sizeof(double));
  s->x = calloc((size_t)s->ndof, sizeof(double));
  s->R = calloc((size_t)s->ndof, sizeof(double));
  s->xs = calloc((size_t)s->ndof, sizeof(double));
  s->free_of = calloc((size_t)s->ndof, sizeof(int));
  s->fixval = calloc((size_t)p->n_fix + 1, sizeof(double));
  s->ldof = calloc((size_t)s->nloc, sizeof(int));
  s->lfree = calloc((size_t)s->nloc, sizeof(int));
  s->B = calloc((size_t)6 * nl, sizeof(double));
  s->fe = calloc((size_t)s->nloc, sizeof(double));
  s->ke = calloc((size_t)s->nloc * s->nloc, sizeof(double));
  s->hb = calloc((size_t)s->nz * s->nloc, sizeof(double));
  s->g = calloc((size_t)s->nz, sizeof(double));
  s->h = calloc((size_t)s->nz * s->nz, sizeof(double));
  if (!s->par || !s->gx || !s->gw || !s->Nu || !s->Nv || !s->Nr || !s->X0 ||
      !s->X || !s->x || !s->R || !s->xs || !s->free_of || !s->fixval ||
      !s->ldof || !s->lfree || !s->B || !s->fe || !s->ke || !s->hb || !s->g ||
      !s->h)
    return ms__fail(s, "out of memory for a %d x %d mesh", s->ne[0], s->ne[1]);
  for (int i = 0; i < p->n_param; i++)
    s->par[i] = par ? par[i] : p->params[i].value;
  gauss(s->nq, s->gx, s->gw);
  tables(s);
  memcpy(s->X, s->X0, (size_t)s->ndof * sizeof(double));
  p->fix_values(s->par, s->fixval);
  /* numbering: -1 fixed, -2 tied (a slope: the row-0 dof's index) */
  for (int d = 0; d < s->ndof; d++)
    s->free_of[d] = 0;
  if (s->nc[1] < 4)
    for (int f = 0; f < p->n_fix; f++)
      if (p->fixes[f].kind == MEMSHELL_FIX_SLOPE)
        return ms__fail(s, "a slope condition (spec line %d) needs >= 4 "
                        "rows of control points along", p->fixes[f].line);
  for (int f = 0; f < p->n_fix; f++)
    for (int i = 0; i < s->nc[0]; i++) {
      const memshell_fix *fx = p->fixes + f;
      s->free_of[ring_dof(s, fx->ring, fx->kind, i, fx->comp)] =
          fx->kind == MEMSHELL_FIX_DISP ? -1 : -2;
    }
  s->nfree = 0;
  for (int d = 0; d < s->ndof; d++)
    if (s->free_of[d] == 0)
      s->free_of[d] = s->nfree++;
  for (int f = 0; f < p->n_fix; f++)
    if (p->fixes[f].kind == MEMSHELL_FIX_SLOPE)
      for (int i = 0; i < s->nc[0]; i++) {
        int c = p->fixes[f].comp, r = p->fixes[f].ring;
        s->free_of[ring_dof(s, r, 1, i, c)] = s->free_of[ring_dof(s, r, 0, i, c)];
      }
  memcpy(s->x, s->X0, (size_t)s->ndof * sizeof(double));
  ms__apply_fixes(s, s->x);
  return 0;
}

int ms_set_param(ms_shell *s, int i, double value) {
  if (i < 0 || i >= s->prob->n_param)
    return ms__fail(s, "parameter index %d: problem %s has %d parameters", i,
                    s->prob->name, s->prob->n_param);
  s->par[i] = value;
  s->prob->fix_values(s->par, s->fixval);
  ms__apply_fixes(s, s->x);
  return 0;
}

const double *ms_params(const ms_shell *s) { return s->par; }

int ms_param_index(const ms_shell *s, const char *name) {
  for (int i = 0; i < s->prob->n_param; i++)
    if (!strcmp(s->prob->params[i].name, name))
      return i;
  return -1;
}

void ms_destroy(ms_shell *s) {
  if (!s)
    return;
  ms__petsc_free(s);
  void *ptrs[] = {s->par, s->gx, s->gw, s->Nu, s->Nv, s->Nr, s->X0, s->X,
                  s->x, s->R, s->xs, s->free_of, s->fixval, s->ldof, s->lfree,
                  s->B, s->fe, s->ke, s->hb, s->g, s->h};
  for (size_t i = 0; i < sizeof ptrs / sizeof *ptrs; i++)
    free(ptrs[i]);
  free(s);
}

/* kinematics z[18] from control points P at local basis B */
static void kin(const ms_shell *s, const double *P, double *z) {
  int np1 = s->p + 1, nl = np1 * np1;
  for (int m = 0; m < 6; m++)
    for (int c = 0; c < 3; c++) {
      double v = 0;
      for (int l = 0; l < nl; l++)
        v += s->B[m * nl + l] * P[s->ldof[3 * l + c]];
      z[3 * m + c] = v;
    }
}

/* B for values Nu[a][3] (around) and Nv[b][3] (along) */
static void basis(ms_shell *s, const double *Nu, const double *Nv) {
  int np1 = s->p + 1, nl = np1 * np1;
  static const int du[6] = {0, 1, 0, 2, 1, 0}, dv[6] = {0, 0, 1, 0, 1, 2};
  for (int m = 0; m < 6; m++)
    for (int b = 0; b < np1; b++)
      for (int a = 0; a < np1; a++)
        s->B[m * nl + b * np1 + a] = Nu[a * 3 + du[m]] * Nv[b * 3 + dv[m]];
}

/* the local dofs of element (e0, e1) */
static void local_dofs(ms_shell *s, int e0, int e1) {
  int np1 = s->p + 1;
  for (int b = 0; b < np1; b++)
    for (int a = 0; a < np1; a++) {
      int ci = (e0 + a) % s->nc[0], cj = e1 + b;
      for (int c = 0; c < 3; c++) {
        int d = 3 * (ci + s->nc[0] * cj) + c;
        s->ldof[3 * (b * np1 + a) + c] = d;
        s->lfree[3 * (b * np1 + a) + c] = s->free_of[d];
      }
    }
}

/* add wt * (sum_m B_m g_m) to fe and wt * B h B to ke */
static void local_add(ms_shell *s, double wt, bool tangent) {
  int np1 = s->p + 1, nl = np1 * np1, nz = s->nz, n = s->nloc;
  for (int l = 0; l < nl; l++)
    for (int c = 0; c < 3; c++) {
      double v = 0;
      for (int m = 0; m < 6; m++)
        v += s->B[m * nl + l] * s->g[3 * m + c];
      s->fe[3 * l + c] += wt * v;
    }
  if (!tangent)
    return;
  /* hb[i][l c'] = sum_m' h[i][3m' + c'] B_m'(l) */
  for (int i = 0; i < nz; i++)
    for (int l = 0; l < nl; l++)
      for (int c = 0; c < 3; c++) {
        double v = 0;
        for (int m = 0; m < 6; m++)
          v += s->h[i * nz + 3 * m + c] * s->B[m * nl + l];
        s->hb[i * n + 3 * l + c] = v;
      }
  for (int l = 0; l < nl; l++)
    for (int c = 0; c < 3; c++) {
      double *row = s->ke + (3 * l + c) * n;
      for (int m = 0; m < 6; m++) {
        double bm = wt * s->B[m * nl + l];
        if (bm == 0.0)
          continue;
        const double *hr = s->hb + (3 * m + c) * n;
        for (int k = 0; k < n; k++)
          row[k] += bm * hr[k];
      }
    }
}

static int flush(ms_shell *s, double *R, const ms_sink *K, bool tangent) {
  int n = s->nloc;
  if (R)
    for (int k = 0; k < n; k++) {
      R[s->ldof[k]] += s->fe[k];
      s->rabs += s->fe[k] * s->fe[k];
    }
  if (!tangent)
    return 0;
  if (K->dense) {
    for (int i = 0; i < n; i++)
      for (int j = 0; j < n; j++)
        K->dense[(size_t)s->ldof[i] * s->ndof + s->ldof[j]] += s->ke[i * n + j];
  }
  if (K->A) {
    /* PETSc ignores negative (fixed) rows and columns */
    if (MatSetValues(K->A, n, s->lfree, n, s->lfree, s->ke, ADD_VALUES))
      return ms__fail(s, "MatSetValues failed");
  }
  return 0;
}

static double norm3(const double *a) {
  return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}

int ms__assemble(ms_shell *s, const double *x, double *R, const ms_sink *K,
                 double *energy, ms_kin_fn kfn, void *ctx) {
  const memshell_problem *pr = s->prob;
  bool tangent = K != NULL;
  int np1 = s->p + 1, n = s->nloc;
  double z[MEMSHELL_NK + 8], ref[MEMSHELL_NK], xi[2], E = 0, w;
  if (R)
    memset(R, 0, (size_t)s->ndof * sizeof *R);
  s->rabs = 0;
  for (int e1 = 0; e1 < s->ne[1]; e1++)
    for (int e0 = 0; e0 < s->ne[0]; e0++) {
      local_dofs(s, e0, e1);
      memset(s->fe, 0, (size_t)n * sizeof *s->fe);
      if (tangent)
        memset(s->ke, 0, (size_t)n * n * sizeof *s->ke);
      for (int q1 = 0; q1 < s->nq; q1++)
        for (int q0 = 0; q0 < s->nq; q0++) {
          basis(s, s->Nu + q0 * np1 * 3,
                s->Nv + (e1 * s->nq + q1) * np1 * 3);
          xi[0] = (e0 + s->gx[q0]) / s->ne[0];
          xi[1] = (e1 + s->gx[q1]) / s->ne[1];
          if (kfn) {
            kfn(xi, z, ref, ctx);
          } else {
            kin(s, x, z);
            kin(s, s->X, ref);
          }
          double c[3] = {ref[4] * ref[8] - ref[5] * ref[7],
                         ref[5] * ref[6] - ref[3] * ref[8],
                         ref[3] * ref[7] - ref[4] * ref[6]};
          double wt = s->gw[q0] * s->gw[q1] / (s->ne[0] * s->ne[1]) * norm3(c);
          int bad = tangent ? pr->energy_hess(z, ref, xi, s->par, &w, s->g, s->h)
                            : pr->energy_grad(z, ref, xi, s->par, &w, s->g);
          if (bad)
            return ms__fail(s, "the energy (spec line %d) is not finite at "
                            "(u, v) = (%g, %g)", pr->energy_line, xi[0], xi[1]);
          E += wt * w;
          local_add(s, wt, tangent);
        }
      if (flush(s, R, K, tangent))
        return 1;
    }
  /* edge energies on the rings */
  for (int ed = 0; ed < pr->n_edge; ed++) {
    const memshell_edge *eg = pr->edges + ed;
    int e1 = eg->ring ? s->ne[1] - 1 : 0;
    for (int e0 = 0; e0 < s->ne[0]; e0++) {
      local_dofs(s, e0, e1);
      memset(s->fe, 0, (size_t)n * sizeof *s->fe);
      if (tangent)
        memset(s->ke, 0, (size_t)n * n * sizeof *s->ke);
      for (int q0 = 0; q0 < s->nq; q0++) {
        basis(s, s->Nu + q0 * np1 * 3, s->Nr + eg->ring * np1 * 3);
        xi[0] = (e0 + s->gx[q0]) / s->ne[0];
        xi[1] = eg->ring;
        if (kfn) {
          kfn(xi, z, ref, ctx);
        } else {
          kin(s, x, z);
          kin(s, s->X, ref);
        }
        double wt = s->gw[q0] / s->ne[0] * norm3(ref + 3);
        int bad = tangent ? eg->hess(z, ref, xi, s->par, &w, s->g, s->h)
                          : eg->grad(z, ref, xi, s->par, &w, s->g);
        if (bad)
          return ms__fail(s, "the edge energy (spec line %d) is not finite at "
                          "u = %g", eg->line, xi[0]);
        E += wt * w;
        local_add(s, wt, tangent);
      }
      if (flush(s, R, K, tangent))
        return 1;
    }
  }
  if (energy)
    *energy = E;
  s->rabs = sqrt(s->rabs);
  return 0;
}

int ms_residual(ms_shell *s, const double *x, double *R, double *energy) {
  return ms__assemble(s, x ? x : s->x, R, NULL, energy, NULL, NULL);
}

int ms_tangent_dense(ms_shell *s, const double *x, double *K) {
  memset(K, 0, (size_t)s->ndof * s->ndof * sizeof *K);
  ms_sink sk = {NULL, K};
  return ms__assemble(s, x ? x : s->x, s->R, &sk, NULL, NULL, NULL);
}

int ms_residual_kin(ms_shell *s, ms_kin_fn k, void *ctx, double *R) {
  return ms__assemble(s, s->x, R, NULL, NULL, k, ctx);
}

double ms_ring_sum(const ms_shell *s, const double *R, int ring, int comp) {
  int j = ring ? s->nc[1] - 1 : 0;
  double sum = 0;
  for (int i = 0; i < s->nc[0]; i++)
    sum += R[3 * (i + s->nc[0] * j) + comp];
  return sum;
}

int ms__eval(ms_shell *s, double u, double v, double *z, double *ref) {
  int p = s->p, np1 = p + 1, n1 = s->ne[1];
  double su = u * s->ne[0], sv = v * n1;
  int e0 = (int)floor(su), e1 = (int)floor(sv);
  if (e0 < 0) e0 = 0;
  if (e0 > s->ne[0] - 1) e0 = s->ne[0] - 1;
  if (e1 < 0) e1 = 0;
  if (e1 > n1 - 1) e1 = n1 - 1;
  double Up[64], Uv[4096 + 16], du[24], dv[24], Nu[24], Nv[24];
  for (int i = 0; i <= 2 * p + 1; i++)
    Up[i] = i - p;
  for (int i = 0; i <= n1 + 2 * p; i++)
    Uv[i] = i <= p ? 0 : i >= n1 + p ? n1 : i - p;
  ders_basis(p, su - e0, p, Up, du);
  ders_basis(e1 + p, sv, p, Uv, dv);
  for (int a = 0; a <= p; a++)
    for (int k = 0; k < 3; k++) {
      Nu[a * 3 + k] = du[k * np1 + a] * pow(s->ne[0], k);
      Nv[a * 3 + k] = dv[k * np1 + a] * pow(n1, k);
    }
  local_dofs(s, e0, e1);
  basis(s, Nu, Nv);
  kin(s, s->x, z);
  kin(s, s->X, ref);
  return 0;
}

int ms_radius(ms_shell *s, double *rmin, double *rmax, double *rmean) {
  int np1 = s->p + 1;
  double z[MEMSHELL_NK], lo = INFINITY, hi = -INFINITY, sum = 0, area = 0;
  for (int e1 = 0; e1 < s->ne[1]; e1++)
    for (int e0 = 0; e0 < s->ne[0]; e0++) {
      local_dofs(s, e0, e1);
      for (int q1 = 0; q1 < s->nq; q1++)
        for (int q0 = 0; q0 < s->nq; q0++) {
          basis(s, s->Nu + q0 * np1 * 3, s->Nv + (e1 * s->nq + q1) * np1 * 3);
          kin(s, s->x, z);
          double c[3] = {z[4] * z[8] - z[5] * z[7], z[5] * z[6] - z[3] * z[8],
                         z[3] * z[7] - z[4] * z[6]};
          double da = s->gw[q0] * s->gw[q1] * norm3(c), r = hypot(z[0], z[1]);
          lo = fmin(lo, r);
          hi = fmax(hi, r);
          sum += da * r;
          area += da;
        }
    }
  *rmin = lo;
  *rmax = hi;
  *rmean = sum / area;
  return 0;
}
