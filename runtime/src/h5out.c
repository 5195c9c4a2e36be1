/*
 * h5out.c -- writing a finished run: HDF5 archive, CSV summary, human table.
 *
 * Design: a run may take minutes, and a reader (a plot script, a make rule)
 * must never see a half-written result, so both file writers write to
 * "<path>.tmp.<pid>" and rename() over the target only after the last byte
 * was written and the file closed cleanly; on any error the temporary is
 * removed.  The HDF5 writer uses a sticky error flag (h5w.failed): every
 * helper is a no-op once something failed, so the layout code below reads
 * as a plain list of what goes where (docs/output.md mirrors it) instead
 * of a ladder of checks, and each helper closes every handle it opens.
 * HDF5's automatic error printing is switched off while we write and
 * restored afterwards, because our own message names the object and the
 * library's stack dump would only bury it.
 */
#define _POSIX_C_SOURCE 200809L
#include "memrt.h"

#include <errno.h>
#include <hdf5.h>
#include <stdarg.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#ifndef MEMRT_VERSION
#define MEMRT_VERSION "0.1.0"
#endif

/* ------------------------------------------------------------ utilities */

static const char *nz(const char *s) { return s ? s : ""; }

static void set_rep(mrt_report *rep, int status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void set_rep(mrt_report *rep, int status, const char *fmt, ...) {
  if (!rep)
    return;
  memset(rep, 0, sizeof *rep);
  rep->status = status;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(rep->message, sizeof rep->message, fmt, ap);
  va_end(ap);
}

/* "<path>.tmp.<pid>", malloc()ed; NULL when out of memory. */
static char *temp_name(const char *path) {
  size_t n = strlen(path) + 32;
  char *s = malloc(n);
  if (s)
    snprintf(s, n, "%s.tmp.%ld", path, (long)getpid());
  return s;
}

/* HDF5 link names must not contain '/' and must not be "." or empty. */
static int bad_link_name(const char *s) {
  return !s || !*s || strchr(s, '/') || strcmp(s, ".") == 0;
}

/* ------------------------------------------------------- HDF5 helpers */

typedef struct h5w {
  hid_t str;        /* variable-length UTF-8 string type */
  int failed;
  char where[512];  /* first object that failed */
} h5w;

static void h5_fail(h5w *w, hid_t loc, const char *name) {
  if (w->failed)
    return;
  w->failed = 1;
  char base[256] = "";
  if (loc >= 0 && H5Iget_name(loc, base, sizeof base) < 0)
    base[0] = 0;
  if (strcmp(base, "/") == 0)
    base[0] = 0;
  snprintf(w->where, sizeof w->where, "%s/%s", base, nz(name));
}

static void h5_close(hid_t id) {
  if (id < 0)
    return;
  switch (H5Iget_type(id)) {
  case H5I_GROUP: H5Gclose(id); break;
  case H5I_DATASET: H5Dclose(id); break;
  case H5I_ATTR: H5Aclose(id); break;
  case H5I_DATASPACE: H5Sclose(id); break;
  case H5I_DATATYPE: H5Tclose(id); break;
  default: break;
  }
}

/* Rank-0 (n < 0) or rank-1 dataspace; rank 2 when n2 > 0. */
static hid_t space_of(long n, long n2) {
  if (n < 0)
    return H5Screate(H5S_SCALAR);
  hsize_t d[2] = {(hsize_t)n, (hsize_t)n2};
  return H5Screate_simple(n2 > 0 ? 2 : 1, d, NULL);
}

static void h5_attr(h5w *w, hid_t loc, const char *name, hid_t type, long n,
                    const void *data) {
  if (w->failed)
    return;
  hid_t sp = space_of(n, 0);
  hid_t a = sp < 0 ? -1 : H5Acreate2(loc, name, type, sp, H5P_DEFAULT,
                                      H5P_DEFAULT);
  if (a < 0 || (n != 0 && H5Awrite(a, type, data) < 0))
    h5_fail(w, loc, name);
  h5_close(a);
  h5_close(sp);
}

static void attr_str(h5w *w, hid_t loc, const char *name, const char *v) {
  const char *s = nz(v);
  h5_attr(w, loc, name, w->str, -1, &s);
}
static void attr_int(h5w *w, hid_t loc, const char *name, long v) {
  long long x = v;
  h5_attr(w, loc, name, H5T_NATIVE_LLONG, -1, &x);
}
static void attr_dbl(h5w *w, hid_t loc, const char *name, double v) {
  h5_attr(w, loc, name, H5T_NATIVE_DOUBLE, -1, &v);
}
static void attr_strs(h5w *w, hid_t loc, const char *name,
                      const char *const *v, int n) {
  h5_attr(w, loc, name, w->str, n, v);
}

/* Create a dataset and write it; returns the open dataset (caller closes)
 * so attributes can be added, or -1. */
static hid_t h5_dset(h5w *w, hid_t loc, const char *name, hid_t type, long n,
                     long n2, const void *data) {
  if (w->failed)
    return -1;
  if (bad_link_name(name)) {
    h5_fail(w, loc, name);
    return -1;
  }
  hid_t sp = space_of(n, n2);
  hid_t d = sp < 0 ? -1 : H5Dcreate2(loc, name, type, sp, H5P_DEFAULT,
                                      H5P_DEFAULT, H5P_DEFAULT);
  if (d < 0 || (n != 0 && n2 >= 0 &&
                H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)) {
    h5_fail(w, loc, name);
    h5_close(d);
    d = -1;
  }
  h5_close(sp);
  return d;
}

static void dset_dbl(h5w *w, hid_t loc, const char *name, const double *v,
                     long n) {
  h5_close(h5_dset(w, loc, name, H5T_NATIVE_DOUBLE, n, 0, v));
}
static void dset_int(h5w *w, hid_t loc, const char *name, const int *v,
                     long n) {
  h5_close(h5_dset(w, loc, name, H5T_NATIVE_INT, n, 0, v));
}
static void dset_strs(h5w *w, hid_t loc, const char *name,
                      const char *const *v, long n) {
  h5_close(h5_dset(w, loc, name, w->str, n, 0, v));
}
static void dset_str(h5w *w, hid_t loc, const char *name, const char *v) {
  const char *s = nz(v);
  h5_close(h5_dset(w, loc, name, w->str, -1, 0, &s));
}

static hid_t h5_group(h5w *w, hid_t loc, const char *name) {
  if (w->failed)
    return -1;
  hid_t g = H5Gcreate2(loc, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (g < 0)
    h5_fail(w, loc, name);
  return g;
}

/* ----------------------------------------------------- the HDF5 layout */

/* Per-field string arrays of a name table; field 0 name, 1 unit, 2 doc. */
typedef struct names {
  const char **name, **unit, **doc;
  int *line;
} names;

static int names_get(names *nm, const mrt_name *v, size_t stride, int n) {
  size_t k = n > 0 ? (size_t)n : 1;
  nm->name = calloc(k, sizeof *nm->name);
  nm->unit = calloc(k, sizeof *nm->unit);
  nm->doc = calloc(k, sizeof *nm->doc);
  nm->line = calloc(k, sizeof *nm->line);
  if (!nm->name || !nm->unit || !nm->doc || !nm->line)
    return -1;
  for (int i = 0; i < n && v; i++) {
    const mrt_name *e = (const mrt_name *)((const char *)v + stride * i);
    nm->name[i] = nz(e->name);
    nm->unit[i] = nz(e->unit);
    nm->doc[i] = nz(e->doc);
    nm->line[i] = e->line;
  }
  for (int i = 0; i < n && !v; i++)
    nm->name[i] = nm->unit[i] = nm->doc[i] = "";
  return 0;
}

static void names_free(names *nm) {
  free(nm->name);
  free(nm->unit);
  free(nm->doc);
  free(nm->line);
}

/* A group with name/unit/doc/line datasets describing one name table. */
static void write_names(h5w *w, hid_t root, const char *group,
                        const names *nm, int n) {
  hid_t g = h5_group(w, root, group);
  dset_strs(w, g, "name", nm->name, n);
  dset_strs(w, g, "unit", nm->unit, n);
  dset_strs(w, g, "doc", nm->doc, n);
  dset_int(w, g, "line", nm->line, n);
  h5_close(g);
}

/* Attach "names" and "units" string-array attributes to a dataset. */
static void label(h5w *w, hid_t d, const names *nm, int n) {
  if (d < 0)
    return;
  attr_strs(w, d, "names", nm->name, n);
  attr_strs(w, d, "units", nm->unit, n);
}

typedef struct tables {
  names st, pa, un, ou;
} tables;

static int tables_get(tables *tb, const mrt_problem *P) {
  memset(tb, 0, sizeof *tb);
  return names_get(&tb->st, P->states, sizeof *P->states, P->n_state) < 0 ||
                 names_get(&tb->pa, P->params, sizeof *P->params,
                           P->n_param) < 0 ||
                 names_get(&tb->un, P->unknowns, sizeof *P->unknowns,
                           P->n_unknown) < 0 ||
                 names_get(&tb->ou, P->outputs ? &P->outputs[0].n : NULL,
                           sizeof *P->outputs, P->n_output) < 0
             ? -1
             : 0;
}

static void tables_free(tables *tb) {
  names_free(&tb->st);
  names_free(&tb->pa);
  names_free(&tb->un);
  names_free(&tb->ou);
}

/* Column scratch for a run's summary: one entry per step or output. */
static size_t col_size(const mrt_run *run) {
  size_t n = (size_t)(run->n_steps > run->P->n_output ? run->n_steps
                                                      : run->P->n_output);
  return n > 0 ? n : 1;
}

static void write_step(h5w *w, hid_t steps, const mrt_problem *P,
                       const tables *tb, int i, const mrt_step *s) {
  char nm[32];
  snprintf(nm, sizeof nm, "%06d", i);
  hid_t g = h5_group(w, steps, nm);
  const mrt_solution *sol = &s->sol;
  int n = P->n_state, N = sol->n_total;

  attr_dbl(w, g, "value", s->value);
  attr_int(w, g, "halvings", s->halvings);
  attr_int(w, g, "newton_iters", sol->stats.newton_iters);
  attr_int(w, g, "mesh_passes", sol->stats.mesh_passes);
  attr_int(w, g, "jac_evals", sol->stats.jac_evals);
  attr_int(w, g, "rhs_evals", sol->stats.rhs_evals);
  attr_int(w, g, "nodes", sol->stats.nodes);
  attr_dbl(w, g, "max_residual", sol->stats.max_residual);
  attr_int(w, g, "det_sign", sol->stats.det_sign);
  attr_dbl(w, g, "seconds", sol->stats.seconds);

  hid_t d = h5_dset(w, g, "t", H5T_NATIVE_DOUBLE, N, 0, sol->t);
  if (d >= 0)
    attr_str(w, d, "name", P->indep);
  h5_close(d);
  dset_dbl(w, g, "tau", sol->tau, N);
  dset_int(w, g, "phase_offsets", sol->off, P->n_phase + 1);
  d = h5_dset(w, g, "y", H5T_NATIVE_DOUBLE, N, n > 0 ? n : 0, sol->y);
  label(w, d, &tb->st, n);
  h5_close(d);
  d = h5_dset(w, g, "unknowns", H5T_NATIVE_DOUBLE, P->n_unknown, 0, sol->unk);
  label(w, d, &tb->un, P->n_unknown);
  h5_close(d);
  d = h5_dset(w, g, "outputs", H5T_NATIVE_DOUBLE, P->n_output, 0, sol->out);
  label(w, d, &tb->ou, P->n_output);
  h5_close(d);
  d = h5_dset(w, g, "par", H5T_NATIVE_DOUBLE, P->n_param, 0, s->par);
  label(w, d, &tb->pa, P->n_param);
  h5_close(d);
  h5_close(g);
}

static void write_stages(h5w *w, hid_t loc, const mrt_run *run,
                         const mrt_options *opt);

static void write_layout(h5w *w, hid_t f, const mrt_run *run,
                         const mrt_options *opt, const tables *tb,
                         double *col) {
  const mrt_problem *P = run->P;
  int np = P->n_param, no = P->n_output, ns = run->n_steps;

  /* root attributes */
  char when[64] = "";
  time_t now = time(NULL);
  struct tm tmv;
  if (gmtime_r(&now, &tmv))
    strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &tmv);
  attr_str(w, f, "problem", P->name);
  attr_str(w, f, "spec_hash", P->spec_hash);
  attr_int(w, f, "abi_version", P->abi_version);
  attr_str(w, f, "runtime_version", MEMRT_VERSION);
  attr_str(w, f, "status", mrt_status_name(run->rep.status));
  attr_int(w, f, "status_code", run->rep.status);
  attr_str(w, f, "message", run->rep.message);
  attr_str(w, f, "created", when);
  attr_str(w, f, "independent_variable", P->indep);

  hid_t g = h5_group(w, f, "spec");
  dset_str(w, g, "source", P->spec_source);
  dset_str(w, g, "file", P->spec_file);
  h5_close(g);

  /* parameters: the first converged step's vector is the base vector with
   * the swept parameter at its first value.  With no converged step the
   * run does not keep the vector used, and NaN is honest where the
   * defaults would silently misreport any --set. */
  g = h5_group(w, f, "parameters");
  dset_strs(w, g, "name", tb->pa.name, np);
  dset_strs(w, g, "unit", tb->pa.unit, np);
  dset_strs(w, g, "doc", tb->pa.doc, np);
  dset_int(w, g, "line", tb->pa.line, np);
  dset_dbl(w, g, "default", P->param_default, np);
  if (ns > 0) {
    dset_dbl(w, g, "value", run->steps[0].par, np);
  } else {
    double *nan = malloc(sizeof *nan * (size_t)(np > 0 ? np : 1));
    if (!nan)
      h5_fail(w, g, "value");
    for (int i = 0; nan && i < np; i++)
      nan[i] = NAN;
    if (nan)
      dset_dbl(w, g, "value", nan, np);
    free(nan);
  }
  h5_close(g);

  write_names(w, f, "states", &tb->st, P->n_state);
  write_names(w, f, "unknowns", &tb->un, P->n_unknown);
  write_names(w, f, "outputs", &tb->ou, no);
  if (!w->failed) {
    hid_t og = H5Gopen2(f, "outputs", H5P_DEFAULT);
    if (og < 0)
      h5_fail(w, f, "outputs");
    int *dn = (int *)calloc((size_t)(no > 0 ? no : 1) * 2, sizeof *dn);
    if (!dn)
      h5_fail(w, og, "d_num");
    for (int i = 0; dn && i < no; i++) {
      dn[i] = P->outputs[i].d_num;
      dn[no + i] = P->outputs[i].d_den;
    }
    if (dn) {
      dset_int(w, og, "d_num", dn, no);
      dset_int(w, og, "d_den", dn + no, no);
    }
    free(dn);
    h5_close(og);
  }

  {
    int m = P->n_phase;
    const char **pn = calloc((size_t)(m > 0 ? m : 1), sizeof *pn);
    int *pl = calloc((size_t)(m > 0 ? m : 1) * 2, sizeof *pl);
    double *pc = calloc((size_t)(m > 0 ? m : 1), sizeof *pc);
    g = h5_group(w, f, "phases");
    if (!pn || !pl || !pc)
      h5_fail(w, g, "name");
    for (int k = 0; pn && pl && pc && k < m; k++) {
      pn[k] = nz(P->phases[k].name);
      pl[k] = P->phases[k].line;
      pl[m + k] = P->phases[k].nodes;
      pc[k] = P->phases[k].cluster;
    }
    if (pn && pl && pc) {
      dset_strs(w, g, "name", pn, m);
      dset_int(w, g, "line", pl, m);
      dset_int(w, g, "nodes", pl + m, m);
      dset_dbl(w, g, "cluster", pc, m);
    }
    h5_close(g);
    free(pn);
    free(pl);
    free(pc);
  }

  /* sweep */
  g = h5_group(w, f, "sweep");
  int sp = run->sweep.param;
  const char *spn = (sp >= 0 && sp < np) ? tb->pa.name[sp] : "";
  attr_str(w, g, "parameter", spn);
  attr_str(w, g, "unit", (sp >= 0 && sp < np) ? tb->pa.unit[sp] : "");
  attr_int(w, g, "parameter_index", sp);
  attr_dbl(w, g, "from", run->sweep.from);
  attr_dbl(w, g, "to", run->sweep.to);
  attr_int(w, g, "steps", run->sweep.steps);
  attr_int(w, g, "planned", run->planned);
  attr_int(w, g, "converged", ns);
  attr_int(w, g, "failed_step", run->failed_step);
  attr_dbl(w, g, "failed_value",
           run->failed_step >= 0 ? run->failed_value : NAN);
  attr_int(w, g, "failed_line", run->rep.line);
  h5_close(g);

  /* summary: one column per output, plus the swept value */
  g = h5_group(w, f, "summary");
  for (int i = 0; i < ns; i++)
    col[i] = run->steps[i].value;
  hid_t d = h5_dset(w, g, "value", H5T_NATIVE_DOUBLE, ns, 0, col);
  if (d >= 0) {
    attr_str(w, d, "parameter", spn);
    attr_str(w, d, "unit", (sp >= 0 && sp < np) ? tb->pa.unit[sp] : "");
  }
  h5_close(d);
  for (int o = 0; o < no; o++) {
    for (int i = 0; i < ns; i++)
      col[i] = run->steps[i].sol.out ? run->steps[i].sol.out[o] : NAN;
    d = h5_dset(w, g, tb->ou.name[o], H5T_NATIVE_DOUBLE, ns, 0, col);
    if (d >= 0) {
      attr_str(w, d, "unit", tb->ou.unit[o]);
      attr_str(w, d, "doc", tb->ou.doc[o]);
    }
    h5_close(d);
  }
  h5_close(g);

  g = h5_group(w, f, "steps");
  for (int i = 0; i < ns && !w->failed; i++)
    write_step(w, g, P, tb, i, &run->steps[i]);
  h5_close(g);

  g = h5_group(w, f, "solver");
  attr_dbl(w, g, "rtol", opt->rtol);
  attr_dbl(w, g, "atol", opt->atol);
  attr_int(w, g, "max_nodes", opt->max_nodes);
  attr_int(w, g, "max_newton", opt->max_newton);
  attr_int(w, g, "max_mesh_passes", opt->max_mesh_passes);
  attr_int(w, g, "fixed_mesh", opt->fixed_mesh);
  attr_int(w, g, "max_halvings", opt->max_halvings);
  attr_dbl(w, g, "jump_factor", opt->jump_factor);
  attr_dbl(w, g, "seconds", run->seconds);
  h5_close(g);

  write_stages(w, f, run, opt);
}

/* The preparation stage's run, in the same layout, under
 * stages/<stage name> (a stage's own stage nests the same way). */
static void write_stages(h5w *w, hid_t loc, const mrt_run *run,
                         const mrt_options *opt) {
  const mrt_run *r = run->prep;
  if (!r || !r->P || w->failed)
    return;
  const char *name = nz(r->P->stage_name);
  if (bad_link_name(name))
    name = "stage";
  tables tb;
  double *col = malloc(col_size(r) * sizeof *col);
  hid_t g = h5_group(w, loc, "stages");
  hid_t sg = h5_group(w, g, name);
  if (!col || tables_get(&tb, r->P) < 0)
    h5_fail(w, g, name);
  else if (!w->failed)
    write_layout(w, sg, r, opt, &tb, col);
  if (col)
    tables_free(&tb);
  free(col);
  h5_close(sg);
  h5_close(g);
}

/* Refuse names that would collide or are not valid HDF5 link names, before
 * creating anything, so the message can say exactly what is wrong. */
static int check_names(const mrt_problem *P, mrt_report *rep) {
  for (int o = 0; o < P->n_output; o++) {
    const char *s = P->outputs[o].n.name;
    if (bad_link_name(s)) {
      set_rep(rep, MRT_EIO,
              "cannot write HDF5: output %d has name '%s', which is not a "
              "valid HDF5 dataset name (empty, '.' or contains '/')",
              o, nz(s));
      return -1;
    }
    if (strcmp(s, "value") == 0) {
      set_rep(rep, MRT_EIO,
              "cannot write HDF5: output name 'value' clashes with the "
              "swept-value column /summary/value; rename the output");
      return -1;
    }
    for (int q = 0; q < o; q++)
      if (strcmp(s, nz(P->outputs[q].n.name)) == 0) {
        set_rep(rep, MRT_EIO, "cannot write HDF5: two outputs are named '%s'",
                s);
        return -1;
      }
  }
  return 0;
}

int mrt_write_h5(const mrt_run *run, const mrt_options *opt,
                 const char *path, mrt_report *rep) {
  if (!run || !run->P || !path || !*path) {
    set_rep(rep, MRT_EIO, "mrt_write_h5: no run or no path given");
    return MRT_EIO;
  }
  const mrt_problem *P = run->P;
  mrt_options dflt;
  if (!opt) {
    mrt_options_default(&dflt, P);
    opt = &dflt;
  }
  if (check_names(P, rep) < 0)
    return MRT_EIO;

  tables tb;
  memset(&tb, 0, sizeof tb);
  char *tmp = temp_name(path);
  double *col = malloc(col_size(run) * sizeof *col);
  int st = MRT_OK;
  if (!tmp || !col || tables_get(&tb, P) < 0) {
    set_rep(rep, MRT_ENOMEM, "out of memory writing '%s'", path);
    st = MRT_ENOMEM;
    goto done;
  }

  H5E_auto2_t old_fn = NULL;
  void *old_data = NULL;
  H5Eget_auto2(H5E_DEFAULT, &old_fn, &old_data);
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);

  h5w w;
  memset(&w, 0, sizeof w);
  w.str = H5Tcopy(H5T_C_S1);
  if (w.str < 0 || H5Tset_size(w.str, H5T_VARIABLE) < 0 ||
      H5Tset_cset(w.str, H5T_CSET_UTF8) < 0) {
    h5_close(w.str);
    H5Eset_auto2(H5E_DEFAULT, old_fn, old_data);
    set_rep(rep, MRT_EIO, "cannot write '%s': HDF5 string type failed", path);
    st = MRT_EIO;
    goto done;
  }

  errno = 0;
  hid_t f = H5Fcreate(tmp, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) {
    int e = errno;
    set_rep(rep, MRT_EIO, "cannot create HDF5 file '%s'%s%s", tmp,
            e ? ": " : "", e ? strerror(e) : "");
    st = MRT_EIO;
  } else {
    write_layout(&w, f, run, opt, &tb, col);
    /* Anything still open means a helper leaked a handle: treat it as a
     * bug worth failing on rather than a silently held file. */
    ssize_t open_objs = H5Fget_obj_count(f, H5F_OBJ_ALL | H5F_OBJ_LOCAL);
    if (!w.failed && open_objs != 1) {
      w.failed = 1;
      snprintf(w.where, sizeof w.where, "(%ld HDF5 objects left open)",
               (long)open_objs - 1);
    }
    errno = 0;
    if (H5Fclose(f) < 0 && !w.failed) {
      w.failed = 1;
      snprintf(w.where, sizeof w.where, "(closing the file%s%s)",
               errno ? ": " : "", errno ? strerror(errno) : "");
    }
    if (w.failed) {
      set_rep(rep, MRT_EIO, "writing HDF5 file '%s' failed at %s", path,
              w.where);
      st = MRT_EIO;
    } else if (rename(tmp, path) != 0) {
      set_rep(rep, MRT_EIO, "cannot rename '%s' to '%s': %s", tmp, path,
              strerror(errno));
      st = MRT_EIO;
    }
    if (st != MRT_OK)
      remove(tmp);
  }
  h5_close(w.str);
  H5Eset_auto2(H5E_DEFAULT, old_fn, old_data);

done:
  if (st == MRT_OK)
    set_rep(rep, MRT_OK, "wrote %s", path);
  tables_free(&tb);
  free(col);
  free(tmp);
  return st;
}

/* ------------------------------------------------------------------ CSV */

/* RFC 4180 quoting, only when needed (units like "N, per m" are rare). */
static void csv_field(FILE *fp, const char *s) {
  if (!strpbrk(s, ",\"\n\r")) {
    fputs(s, fp);
    return;
  }
  fputc('"', fp);
  for (; *s; s++) {
    if (*s == '"')
      fputc('"', fp);
    fputc(*s, fp);
  }
  fputc('"', fp);
}

static void csv_head(FILE *fp, const char *name, const char *unit) {
  char buf[512];
  if (unit && *unit)
    snprintf(buf, sizeof buf, "%s [%s]", nz(name), unit);
  else
    snprintf(buf, sizeof buf, "%s", nz(name));
  csv_field(fp, buf);
}

static void csv_body(const mrt_run *run, FILE *fp) {
  const mrt_problem *P = run->P;
  int sp = run->sweep.param;
  if (sp >= 0 && sp < P->n_param)
    csv_head(fp, P->params[sp].name, P->params[sp].unit);
  else
    fputs("step", fp);
  for (int o = 0; o < P->n_output; o++) {
    fputc(',', fp);
    csv_head(fp, P->outputs[o].n.name, P->outputs[o].n.unit);
  }
  fputc('\n', fp);
  for (int i = 0; i < run->n_steps; i++) {
    const mrt_step *s = &run->steps[i];
    if (sp >= 0)
      fprintf(fp, "%.10g", s->value);
    else
      fprintf(fp, "%d", i);
    for (int o = 0; o < P->n_output; o++)
      fprintf(fp, ",%.10g", s->sol.out ? s->sol.out[o] : NAN);
    fputc('\n', fp);
  }
}

int mrt_write_csv(const mrt_run *run, const char *path, mrt_report *rep) {
  if (!run || !run->P || !path || !*path) {
    set_rep(rep, MRT_EIO, "mrt_write_csv: no run or no path given");
    return MRT_EIO;
  }
  if (strcmp(path, "-") == 0) {
    csv_body(run, stdout);
    if (fflush(stdout) != 0 || ferror(stdout)) {
      set_rep(rep, MRT_EIO, "writing CSV to standard output failed: %s",
              strerror(errno));
      return MRT_EIO;
    }
    set_rep(rep, MRT_OK, "wrote CSV to standard output");
    return MRT_OK;
  }
  char *tmp = temp_name(path);
  if (!tmp) {
    set_rep(rep, MRT_ENOMEM, "out of memory writing '%s'", path);
    return MRT_ENOMEM;
  }
  int st = MRT_OK;
  FILE *fp = fopen(tmp, "w");
  if (!fp) {
    set_rep(rep, MRT_EIO, "cannot create CSV file '%s': %s", tmp,
            strerror(errno));
    free(tmp);
    return MRT_EIO;
  }
  csv_body(run, fp);
  int bad = ferror(fp);
  if (fclose(fp) != 0 || bad) {
    set_rep(rep, MRT_EIO, "writing CSV file '%s' failed: %s", tmp,
            strerror(errno));
    st = MRT_EIO;
  } else if (rename(tmp, path) != 0) {
    set_rep(rep, MRT_EIO, "cannot rename '%s' to '%s': %s", tmp, path,
            strerror(errno));
    st = MRT_EIO;
  }
  if (st != MRT_OK)
    remove(tmp);
  else
    set_rep(rep, MRT_OK, "wrote %s", path);
  free(tmp);
  return st;
}

/* ---------------------------------------------------------- the table */

static int maxi(int a, int b) { return a > b ? a : b; }

void mrt_print_table(const mrt_run *run, FILE *fp) {
  if (!run || !run->P || !fp)
    return;
  const mrt_problem *P = run->P;
  int sp = run->sweep.param;
  const char *vname = (sp >= 0 && sp < P->n_param) ? nz(P->params[sp].name)
                                                   : "value";
  /* %.6g needs at most 13 characters ("-1.23457e+100"). */
  int wv = maxi(13, (int)strlen(vname));
  fprintf(fp, "%6s  %*s", "step", wv, vname);
  for (int o = 0; o < P->n_output; o++)
    fprintf(fp, "  %*s", maxi(13, (int)strlen(nz(P->outputs[o].n.name))),
            nz(P->outputs[o].n.name));
  fprintf(fp, "  %7s  %6s\n", "nodes", "newton");
  for (int i = 0; i < run->n_steps; i++) {
    const mrt_step *s = &run->steps[i];
    if (sp >= 0)
      fprintf(fp, "%6d  %*.6g", i, wv, s->value);
    else
      fprintf(fp, "%6d  %*s", i, wv, "-");
    for (int o = 0; o < P->n_output; o++)
      fprintf(fp, "  %*.6g",
              maxi(13, (int)strlen(nz(P->outputs[o].n.name))),
              s->sol.out ? s->sol.out[o] : NAN);
    fprintf(fp, "  %7d  %6d\n", s->sol.stats.nodes,
            s->sol.stats.newton_iters);
  }
  if (run->rep.status != MRT_OK)
    fprintf(fp, "stopped (%s): %s\n", mrt_status_name(run->rep.status),
            run->rep.message);
}
