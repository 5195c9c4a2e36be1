/*
 * testutil.h -- shared helpers of the runtime test suite: the hand-written
 * test problems (written exactly as memc would emit them), a finite
 * difference Jacobian checker, and small assertion helpers that print every
 * number they compare so a failing ctest log shows measured vs expected.
 */
#ifndef MEMRT_TESTUTIL_H
#define MEMRT_TESTUTIL_H

#include "memrt.h"

#define TU_PI 3.14159265358979323846

/* Callbacks shared by the one-state, one-unknown problems written inside
 * a test (test_hump.c, test_skipend.c): the guess y = 0 and u = 0, the
 * output u from the single aggregate y at the end of phase 0, and the
 * boundary masks of y(a) and the two unknown columns. */
void tu_guess_y0(int phase, double t, const double *par, const double *unk,
                 double *y);
void tu_unknown_u0(const double *par, double *unk);
void tu_oexpr_y(int phase, double t, const double *y, const double *par,
                const double *unk, double *q);
void tu_output_u(const double *agg, const double *par, const double *unk,
                 double *out);
extern const mrt_agg tu_agg_end_y[1];
extern const unsigned char tu_mask_ya[4], tu_mask_u[2];

/* The test problems (one file each, tp_<name>.c). */
extern const mrt_problem tp_mathieu;   /* bvp4c Mathieu, lambda unknown   */
extern const mrt_problem tp_bratu;     /* y'' + lambda e^y = 0            */
extern const mrt_problem tp_bratu_up;  /* tp_bratu from the upper branch */
extern const mrt_problem tp_bratu_s;   /* Bratu, y'(0) = s, lambda unknown */
extern const mrt_problem tp_layer;     /* eps y'' + y' = 0                */
extern const mrt_problem tp_pole;      /* y1' = 1/y1: a pole sqrt(2t+eps^2) */
extern const mrt_problem tp_three;     /* three phases, one unknown length */
extern const mrt_problem tp_tether;    /* seed Fig. S1 tether, area form  */
extern const mrt_problem tp_nanrhs;    /* rhs NaN for p > 1               */
extern const mrt_problem tp_buckle;    /* u'' + p sin u = 0 (pitchfork)   */
extern const mrt_problem tp_cubic;     /* S-curve c^3 - c = lambda        */
extern const mrt_problem tp_stage;     /* two stages (mrt_stage) over one */

/* Look a test problem up by name (the part after tp_); NULL if unknown. */
const mrt_problem *tu_problem(const char *name);

/* Check rhs_jac, bc_jac and bounds_jac of P against central differences
 * at `npoints` random points near the problem's guess (at parameters par,
 * NULL: defaults), and that bc_jac is zero outside the masks and the masks
 * cover every entry the differences see.  `positive` (may be NULL) marks
 * states that must stay positive when perturbed.  Prints a summary;
 * returns the number of failed entries. */
int tu_check_jac(const mrt_problem *P, const double *par, int npoints,
                 unsigned seed, const unsigned char *positive);

/* Structural checks of a problem description (dimensions, names, lines). */
int tu_check_struct(const mrt_problem *P);

/* Compare and print: returns 1 (a failure) when |got - want| > tol*|want|
 * (relative) or > tol (absolute). */
int tu_rel(const char *what, double got, double want, double tol);
int tu_abs(const char *what, double got, double want, double tol);
/* Print a failed boolean requirement; returns !cond. */
int tu_req(int cond, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

/* Fill par with P's defaults. */
void tu_defaults(const mrt_problem *P, double *par);
/* Index of parameter `name`; -1 if absent. */
int tu_param(const mrt_problem *P, const char *name);

/* Solve once from P's guess with node counts `nodes` (NULL: P's mesh),
 * printing status and statistics; sol is allocated in every case and must
 * be freed by the caller.  Returns the mrt_solve status. */
int tu_solve(const mrt_problem *P, const mrt_options *opt, const double *par,
             const int *nodes, mrt_solution *sol, mrt_report *rep);

/* Wall clock seconds (monotonic). */
double tu_now(void);

/* The progress callback's contract (memrt.h): when it is called with done
 * steps, run->steps[0 .. done) are final.  tu_progress (the callback,
 * data a tu_seen with run set) records each newly reported row's value,
 * event, arclength and determinant sign, and counts in `changed` every
 * earlier reported row that differs at a later call, and every call whose
 * done went back.  tu_seen_check then compares the records with the
 * finished run (every reported row there, unchanged) and returns the
 * number of failures; `unreported` is how many kept steps at the end may
 * be unreported (a sweep's last points without a sign). */
#define TU_SEEN_MAX 512
typedef struct tu_seen {
  const mrt_run *run;
  int n, calls, changed;
  double value[TU_SEEN_MAX], s[TU_SEEN_MAX];
  int event[TU_SEEN_MAX], sign[TU_SEEN_MAX];
} tu_seen;
void tu_progress(void *data, int done, int planned, double value);
int tu_seen_check(const tu_seen *z, int unreported);

#endif
