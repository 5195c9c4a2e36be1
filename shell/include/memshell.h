/*
 * memshell.h -- libmemshell, the Kirchhoff-Love shell runtime (issue 12):
 * one tensor-product B-spline patch (periodic around the axis, open
 * along it), Gauss quadrature, residual and tangent assembled from the
 * memc-emitted kernels of memshell_abi.h, Newton on PETSc SNES (line
 * search, MUMPS LU).  Status codes: 0 ok, nonzero with ms_message().
 * The caller initializes PETSc (PetscInitialize) before ms_create.
 */
#ifndef MEMSHELL_H
#define MEMSHELL_H

#include "memshell_abi.h"

#include <stdio.h>

typedef struct ms_shell ms_shell;

typedef struct ms_options {
  int degree;        /* 0: the spec's */
  int n_elem[2];     /* 0: the spec's */
  int n_quad;        /* Gauss points per direction; 0: degree + 1 */
  int ref_updates;   /* reference updates after the first solve (the
                        stabilization's consistency, docs/shell.md) */
  double update_tol; /* stop updating when max |x - X| < tol * size; 0: 1e-9 */
  double rtol;       /* Newton tolerance, relative to the first residual; 0: 1e-10 */
  int max_it;        /* Newton iterations per solve; 0: 50 */
  int verbose;       /* 1: a line per solve */
  double area_tol;   /* `incompressible`: stop the multiplier updates when
                        max |J0 - 1| < area_tol; 0: 1e-9 */
  int updates_fixed; /* 0: ref_updates is a budget, and an outer loop
                        (reference and multiplier updates) that has not
                        converged within it is a failure (ms_solve returns
                        1 with the gap reached); 1: a fixed count, the
                        loop stops there without failing (the result
                        keeps what is left of the stabilization's bias) */
  int mix_depth;     /* Anderson mixing of the reference updates: the
                        previous updates used; 0: 3, < 0: plain updates */
  int lag_off;       /* 1: a new tangent and factorization every Newton
                        iteration (0: reused across iterations, reference
                        updates and sweep steps while Newton converges
                        with it, docs/shell.md) */
  int update_diag;   /* 1 (with verbose): a line per reference update, the
                        step x - X split into its normal and tangential
                        parts, the energy and its change (the program's
                        --update-diag) */
} ms_options;

/* par: [n_param] or NULL (the defaults).  On failure *out is NULL (out
 * of memory) or holds the message (ms_message); ms_destroy it either way. */
int ms_create(const memshell_problem *p, const double *par,
              const ms_options *o, ms_shell **out);
void ms_destroy(ms_shell *s);
const char *ms_message(const ms_shell *s);

int ms_ndof(const ms_shell *s);           /* 3 * control points */
int ms_nctrl(const ms_shell *s, int dir); /* control points around, along */
double *ms_state(ms_shell *s);            /* [ndof] current control points,
                                             x of point (i, j) at 3 (i + n0 j) */
const double *ms_reference(const ms_shell *s);

/* set parameter i (the fixed displacements follow; the reference
 * surface does not: it is built once, by ms_create).  The next ms_solve
 * starts from the current state: a sweep is a loop of ms_set_param and
 * ms_solve.  Returns 1 for a bad index. */
int ms_set_param(ms_shell *s, int i, double value);
/* the parameter values in effect [n_param] */
const double *ms_params(const ms_shell *s);
/* the index of the parameter named name, or -1 */
int ms_param_index(const ms_shell *s, const char *name);

/* Newton (with the reference updates of the options); *newton_its: the
 * total count (may be NULL) */
int ms_solve(ms_shell *s, int *newton_its);

/* residual dE/dx of the full state (fixed components included) at x
 * (NULL: the current state); energy may be NULL */
int ms_residual(ms_shell *s, const double *x, double *R, double *energy);
/* the full tangent, dense [(ndof + nu)^2] (tests, small meshes only):
 * rows and columns the dofs, then the nu unknowns / conditions */
int ms_tangent_dense(ms_shell *s, const double *x, double *K);

/* global unknowns (`unknown`, one per `condition`): their count and
 * current values [nu] (writable: tests) */
int ms_nunknown(const ms_shell *s);
double *ms_unknowns(ms_shell *s);
/* the whole system at (x, U) (NULL: the current): R [ndof] the residual
 * dE/dx minus the loads, C [nu] the conditions (either may be NULL) */
int ms_system(ms_shell *s, const double *x, const double *U, double *R,
              double *C);
/* `incompressible`: the multipliers, one an element (*n of them; NULL
 * without), writable (tests), and the max over the elements of |mean of
 * J0 - 1| of the current state (J0 against the original reference: the
 * constraints' error) */
double *ms_multipliers(ms_shell *s, int *n);
double ms_area_error(ms_shell *s);
/* max |J0 - 1| over the quadrature points (the constraints are the
 * element means; this is the discretization's pointwise deviation) */
double ms_area_error_pointwise(ms_shell *s);
/* the spec's outputs of the current state [n_output] */
int ms_outputs(ms_shell *s, double *out);
/* the columns the spec adds after the program's own (CSV and the HDF5
 * summary): its unknowns, its outputs and, with an area constraint,
 * area_err.  names (NULL: not wanted) gets their names, vals (NULL: not
 * wanted) the current values (NaN for outputs that fail); returns their
 * count. */
int ms_extra_columns(ms_shell *s, const char **names, double *vals);

/* The residual of a surface given by its kinematics at every point
 * (the exact solution, for the consistency test): kin(xi, z, ref, ctx)
 * fills z[MEMSHELL_NK] and ref[MEMSHELL_NK] at xi = (u, v). */
typedef void (*ms_kin_fn)(const double *xi, double *z, double *ref, void *ctx);
int ms_residual_kin(ms_shell *s, ms_kin_fn kin, void *ctx, double *R);

/* the sum over a ring's control points of R's component comp: the force
 * the membrane exerts on the holder (dE/d(ring displacement)) */
double ms_ring_sum(const ms_shell *s, const double *R, int ring, int comp);
/* min, max and mean (area-weighted) of sqrt(x^2 + y^2) and of the
 * quantities at the quadrature points of the current state */
int ms_radius(ms_shell *s, double *rmin, double *rmax, double *rmean);

/* VTK XML output (output.c): the evaluated surface on a structured grid
 * of sub x sub points an element (the seam u = 1 repeated, so the tube
 * closes), with point data H, K, J, I1 (the built-in quantities) and the
 * normal; and a ParaView collection of n such files at the given steps
 * (file names relative to the .pvd's directory). */
int ms_write_vts(ms_shell *s, const char *path, int sub);
int ms_write_pvd(const char *path, int n, const char *const *files,
                 const double *steps, char *msg, int msg_size);

/* main.c: the command line of a shell program (`memc -o`, docs/shell.md):
 * returns the exit status (0, 1 failure, 2 usage) */
int ms_main(const memshell_problem *p, int argc, char **argv);

/* h5out.c: the HDF5 file of a shell program, written as the run goes
 * (docs/shell.md, "Output"): open writes the header (@status "running")
 * and renames it onto path; step appends one converged step (the
 * control points, the reference, the evaluated surface with H, K, J and
 * the normal, the parameters, the Newton iterations and the wall time of
 * the step's solves, and a /summary row: value and cols[ncol], named in
 * the header) and flushes; close writes the final status.
 * Return 0, or 1 with the message in msg. */
typedef struct ms_h5 ms_h5;
typedef struct ms_h5_header {
  const char *sweep_name; /* "" for a single solve */
  int sweep_index;        /* -1 for a single solve */
  double from, to;
  int planned;            /* steps planned (1 for a single solve) */
  int ncol;
  const char *const *cols; /* the summary columns' names, alive until close */
} ms_h5_header;
int ms_h5_open(ms_h5 **h, const char *path, ms_shell *s,
               const ms_h5_header *hd, char *msg, int msg_size);
int ms_h5_step(ms_h5 *h, ms_shell *s, double value, const double *cols,
               int newton_its, double seconds, char *msg, int msg_size);
int ms_h5_close(ms_h5 *h, const char *status, int status_code,
                const char *message, int failed_step, char *msg, int msg_size);

#endif /* MEMSHELL_H */
