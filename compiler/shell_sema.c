/*
 * shell_sema.c -- the built-in surface quantities and the derivatives of
 * a shell spec's energies.
 *
 * With the kinematics z = (x, x_1, x_2, x_11, x_12, x_22) as V_STATE
 * variables and the reference's as V_END (shell.h):
 *   a_ij = x_i . x_j,  det a = a11 a22 - a12^2,
 *   n = x_1 x x_2 / sqrt(det a)   (|x_1 x x_2|^2 = det a),
 *   b_ij = x_ij . n,
 *   H = a^ij b_ij / 2 = (a22 b11 - 2 a12 b12 + a11 b22) / (2 det a),
 *   K = det b / det a,
 *   J = sqrt(det a / det A),
 *   I1 = A^ij a_ij = (A22 a11 - 2 A12 a12 + A11 a22) / det A
 * (I1 / (2 J) >= 1, with equality exactly for a conformal map of the
 * reference: the in-plane shear measure docs/shell.md uses to stabilize
 * the fluid membrane's tangential modes).  With this normal a cylinder
 * parametrized by (angle, height) has H = -1/(2R); the energies use H^2.
 *
 * shell_diff differentiates W (and every edge energy) once per variable
 * of z and the gradient once more, upper triangle only (the Hessian is
 * symmetric: h[j][i] is the same node as h[i][j]), then simplifies.  It
 * adds the incompressibility's augmented Lagrangian to W, differentiates
 * the pressure load's force (not an energy: its derivative, with respect
 * to the kinematics and the unknowns, makes the tangent non-symmetric)
 * and each scalar condition once.
 * An edge traction (ABI 4) is a force per unit length of the original
 * reference ring, f = T_r e_r + T_theta e_theta + T_z e_z with e_r =
 * (X0, Y0, 0)/rho0, e_theta = (-Y0, X0, 0)/rho0 at the original reference
 * point (or (T_x, T_y, T_z) with `xyz`); like the pressure it is
 * differentiated once (a component of the state makes it a follower).
 * J0 = sqrt(det a / det A0) is the stretch against the ORIGINAL reference
 * (ends[18..35]), which the runtime never updates: local area
 * incompressibility is relative to it, while J and I1 (the shear
 * stabilization) see the updated reference.
 */
#include "shell.h"

static Expr *add(Memc *cc, Expr *a, Expr *b) { return dag_binary(cc, E_ADD, a, b); }
static Expr *sub(Memc *cc, Expr *a, Expr *b) { return dag_binary(cc, E_SUB, a, b); }
static Expr *mul(Memc *cc, Expr *a, Expr *b) { return dag_binary(cc, E_MUL, a, b); }
static Expr *dvd(Memc *cc, Expr *a, Expr *b) { return dag_binary(cc, E_DIV, a, b); }

static Expr *dot(Memc *cc, Expr *const *a, Expr *const *b) {
  return add(cc, add(cc, mul(cc, a[0], b[0]), mul(cc, a[1], b[1])),
             mul(cc, a[2], b[2]));
}

static void vars(Memc *cc, VarKind vk, int off, Expr **v) {
  for (int i = 0; i < 3; i++)
    v[i] = dag_var(cc, vk, off + i);
}

void shell_builtins(Memc *cc, ShellBuiltins *b) {
  Expr *x[3], *x1[3], *x2[3], *x11[3], *x12[3], *x22[3], *X1[3], *X2[3];
  vars(cc, V_STATE, 0, x);
  vars(cc, V_STATE, 3, x1);
  vars(cc, V_STATE, 6, x2);
  vars(cc, V_STATE, 9, x11);
  vars(cc, V_STATE, 12, x12);
  vars(cc, V_STATE, 15, x22);
  vars(cc, V_END, 0, b->X);
  vars(cc, V_END, 3, X1);
  vars(cc, V_END, 6, X2);
  for (int i = 0; i < 3; i++)
    b->x[i] = x[i];
  Expr *a11 = dot(cc, x1, x1), *a12 = dot(cc, x1, x2), *a22 = dot(cc, x2, x2);
  Expr *deta = sub(cc, mul(cc, a11, a22), mul(cc, a12, a12));
  Expr *A11 = dot(cc, X1, X1), *A12 = dot(cc, X1, X2), *A22 = dot(cc, X2, X2);
  Expr *detA = sub(cc, mul(cc, A11, A22), mul(cc, A12, A12));
  Expr *c[3] = {
      sub(cc, mul(cc, x1[1], x2[2]), mul(cc, x1[2], x2[1])),
      sub(cc, mul(cc, x1[2], x2[0]), mul(cc, x1[0], x2[2])),
      sub(cc, mul(cc, x1[0], x2[1]), mul(cc, x1[1], x2[0])),
  };
  Expr *jac = dag_call(cc, F_SQRT, deta, NULL);
  for (int i = 0; i < 3; i++)
    b->n[i] = dvd(cc, c[i], jac);
  Expr *b11 = dot(cc, x11, b->n), *b12 = dot(cc, x12, b->n),
       *b22 = dot(cc, x22, b->n);
  Expr *two = dag_num(cc, 2.0);
  b->H = dvd(cc,
             add(cc, sub(cc, mul(cc, a22, b11), mul(cc, two, mul(cc, a12, b12))),
                 mul(cc, a11, b22)),
             mul(cc, two, deta));
  b->K = dvd(cc, sub(cc, mul(cc, b11, b22), mul(cc, b12, b12)), deta);
  b->J = dag_call(cc, F_SQRT, dvd(cc, deta, detA), NULL);
  b->I1 = dvd(cc,
              add(cc, sub(cc, mul(cc, A22, a11), mul(cc, two, mul(cc, A12, a12))),
                  mul(cc, A11, a22)),
              detA);
  b->u = dag_var(cc, V_AGG, 0);
  b->v = dag_var(cc, V_AGG, 1);
  b->q = dag_var(cc, V_AGG, 2);
  Expr *Y1[3], *Y2[3];
  vars(cc, V_END, SHELL_NK + 3, Y1);
  vars(cc, V_END, SHELL_NK + 6, Y2);
  Expr *B11 = dot(cc, Y1, Y1), *B12 = dot(cc, Y1, Y2), *B22 = dot(cc, Y2, Y2);
  Expr *detA0 = sub(cc, mul(cc, B11, B22), mul(cc, B12, B12));
  b->J0 = dag_call(cc, F_SQRT, dvd(cc, deta, detA0), NULL);
  for (int i = 0; i < 3; i++)
    b->xc[i] = c[i];
  b->dA = dag_call(cc, F_SQRT, detA, NULL);
  b->dA0 = dag_call(cc, F_SQRT, detA0, NULL);
}

static void derivs(Memc *cc, Expr *w, int nz, Expr ***g_out, Expr ***h_out) {
  Expr **g = arena_alloc(&cc->arena, (size_t)nz * sizeof *g);
  Expr **h =
      h_out ? arena_alloc(&cc->arena, (size_t)nz * nz * sizeof *h) : NULL;
  for (int i = 0; i < nz; i++)
    g[i] = simp_expr(cc, diff_expr(cc, w, V_STATE, i));
  *g_out = g;
  if (!h_out)
    return;
  for (int i = 0; i < nz; i++)
    for (int j = i; j < nz; j++)
      h[i * nz + j] = h[j * nz + i] =
          simp_expr(cc, diff_expr(cc, g[i], V_STATE, j));
  *h_out = h;
}

/* each edge traction's force per original reference length and df/dz */
static void traction_diff(Memc *cc, const ShellSpec *s, ShellDerivs *d) {
  d->tf = arena_alloc(&cc->arena, (size_t)(s->n_trac + 1) * sizeof *d->tf);
  d->tdf = arena_alloc(&cc->arena, (size_t)(s->n_trac + 1) * sizeof *d->tdf);
  Expr *X0[3];
  vars(cc, V_END, SHELL_NK, X0);
  Expr *rho = dag_call(cc, F_SQRT,
                       add(cc, mul(cc, X0[0], X0[0]), mul(cc, X0[1], X0[1])),
                       NULL);
  Expr *er[3] = {dvd(cc, X0[0], rho), dvd(cc, X0[1], rho), dag_num(cc, 0.0)};
  Expr *et[3] = {dag_neg(cc, er[1]), er[0], dag_num(cc, 0.0)};
  for (int k = 0; k < s->n_trac; k++) {
    const ShellTraction *t = s->tracs + k;
    Expr **f = d->tf[k] = arena_alloc(&cc->arena, 3 * sizeof *f);
    Expr **df = d->tdf[k] =
        arena_alloc(&cc->arena, (size_t)3 * d->nz * sizeof *df);
    for (int c = 0; c < 3; c++) {
      Expr *e = t->t[c];
      if (!t->frame && c < 2) {
        /* a literal 0 component is left out (0 * x is not folded) */
        bool z0 = t->t[0]->kind == E_NUM && t->t[0]->num == 0.0,
             z1 = t->t[1]->kind == E_NUM && t->t[1]->num == 0.0;
        Expr *a = mul(cc, t->t[0], er[c]), *b2 = mul(cc, t->t[1], et[c]);
        e = z0 && z1 ? dag_num(cc, 0.0) : z0 ? b2 : z1 ? a : add(cc, a, b2);
      }
      f[c] = simp_expr(cc, e);
      Expr **gc;
      derivs(cc, f[c], d->nz, &gc, NULL);
      for (int j = 0; j < d->nz; j++)
        df[c * d->nz + j] = gc[j];
    }
  }
}

ShellDerivs *shell_diff(Memc *cc, ShellSpec *s, const ShellBuiltins *b) {
  ShellDerivs *d = arena_alloc(&cc->arena, sizeof *d);
  d->nz = SHELL_NK + s->n_field + s->n_unk;
  if (s->al_k) {
    /* the augmented Lagrangian of J0 = 1, per original reference area:
     * (dA0/dA) (q (J0 - 1) + k/2 (J0 - 1)^2), q = agg[2] */
    Expr *e = sub(cc, b->J0, dag_num(cc, 1.0));
    Expr *al = add(cc, mul(cc, b->q, e),
                   mul(cc, mul(cc, dag_num(cc, 0.5), s->al_k), mul(cc, e, e)));
    s->energy = add(cc, s->energy, mul(cc, dvd(cc, b->dA0, b->dA), al));
  }
  s->energy = simp_expr(cc, s->energy);
  derivs(cc, s->energy, d->nz, &d->g, &d->h);
  d->eg = arena_alloc(&cc->arena, (size_t)(s->n_edge + 1) * sizeof *d->eg);
  d->eh = arena_alloc(&cc->arena, (size_t)(s->n_edge + 1) * sizeof *d->eh);
  for (int e = 0; e < s->n_edge; e++) {
    s->edges[e].w = simp_expr(cc, s->edges[e].w);
    derivs(cc, s->edges[e].w, d->nz, &d->eg[e], &d->eh[e]);
  }
  if (s->load) {
    /* the follower pressure's force per reference area: p (x_1 x x_2)/dA
     * (virtual work p n . dx da = p (x_1 x x_2) . dx du dv) */
    d->lf = arena_alloc(&cc->arena, 3 * sizeof *d->lf);
    d->ldf = arena_alloc(&cc->arena, (size_t)3 * d->nz * sizeof *d->ldf);
    for (int c = 0; c < 3; c++) {
      d->lf[c] = simp_expr(cc, dvd(cc, mul(cc, s->load, b->xc[c]), b->dA));
      Expr **gc;
      derivs(cc, d->lf[c], d->nz, &gc, NULL);
      for (int j = 0; j < d->nz; j++)
        d->ldf[c * d->nz + j] = gc[j];
    }
  }
  traction_diff(cc, s, d);
  d->cg = arena_alloc(&cc->arena, (size_t)(s->n_cond + 1) * sizeof *d->cg);
  for (int k = 0; k < s->n_cond; k++) {
    s->conds[k].f = simp_expr(cc, s->conds[k].f);
    derivs(cc, s->conds[k].f, d->nz, &d->cg[k], NULL);
  }
  return d;
}
