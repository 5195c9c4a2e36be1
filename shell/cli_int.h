/*
 * cli_int.h -- what a shell program's command line (main.c: ms_main,
 * the rows, the sweep) shares with its pseudo-arclength continuation
 * driver (cont.c), inside libmemshell: the row writers, the ranks'
 * agreement, the stop flag (a static of main.c, for its signal handler)
 * and the continuation's entry point.  Not installed.
 */
#ifndef MEMSHELL_CLI_INT_H
#define MEMSHELL_CLI_INT_H

#include "memshell.h"

#include <stddef.h>
#include <stdio.h>

/* ---- main.c: the rows */

/* a row's columns after the parameters: the program's (radii, forces,
 * energy, newton_its) and the spec's (ms_extra_columns), into v; R: a
 * residual's scratch [ndof] */
void ms__row_values(const memshell_problem *p, ms_shell *s, double *R, int its,
                    double *v);
/* a CSV row: the parameters par, ncol columns v, then tail (or NULL) */
void ms__csv_row(FILE *fp, const memshell_problem *p, const double *par,
                 const double *v, int ncol, const char *tail);
/* the human table's row k: the parameter pname's value val (NULL: "-"),
 * ncol columns v, then (event not NULL: a continuation's row) v[ncol],
 * v[ncol + 1], v[ncol + 2] (arclength, dp_ds, branch) and event */
void ms__table_row(FILE *fp, int k, const char *pname, const double *val,
                   const char *const *names, const double *v, int ncol,
                   const char *event);

/* ---- main.c: the ranks and the stop flag */

/* rank 0's ok (nonzero) on every rank (collective) */
int ms__all_ok(int ok);
/* a signal that reached any rank reaches every rank; returns it (0: none;
 * collective) */
int ms__sync_stop(void);
/* the signal that stopped the run on this rank (0: none) */
int ms__stopped(void);

/* ---- cont.c: the continuation (--continue, the spec's `continue`) */

enum { NCONT = 4 }; /* its columns after a row's: arclength, dp_ds, branch,
                       event */

/* where a continuation's points go: the rows (CSV or table), HDF5, VTK */
typedef struct Emit {
  const memshell_problem *p;
  ms_shell *s;
  double *R, *vals;          /* [ndof] scratch; [ncol + NCONT] a row */
  int ncol, root, quiet;
  FILE *fp;
  int table;                 /* fp is the human table (no --csv) */
  const char *const *names;  /* the columns' names (the table's header) */
  ms_h5 *h5;
  const char *vtk;
  char **files;              /* [cap] the VTK files written, for the .pvd */
  double *steps;             /* [cap] their parameter values */
  int nrow, cap;             /* the rows emitted so far */
  char *msg;                 /* the failure's message (for the HDF5 file) */
  size_t msg_size;
} Emit;

/* --relax's stages after each solve: parameter irx at own, then rx[0..nrx)
 * (irx < 0: none) */
typedef struct Relax {
  int irx, nrx;
  double own;
  const double *rx;
} Relax;

/* the continuation in parameter ic from `from` until it leaves [from, to]
 * (first arclength step ds0, largest dsm; 0: the defaults), at most maxpts
 * points, also locating the extrema of column xcol (-1: none); 0: done,
 * 1: failed (e->msg), 128 + the signal: interrupted */
int ms__run_continue(Emit *e, int ic, double from, double to, double ds0,
                     double dsm, int maxpts, int xcol, const Relax *r);

#endif
