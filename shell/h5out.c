/*
 * h5out.c -- the HDF5 file of a shell program (docs/shell.md, "Output"),
 * written as the run goes, as a double buffer like libmemrt's writer
 * (docs/output.md): two files, each created by mkstemp beside the target.
 * The file named `path` is never written while it has that name.
 * ms_h5_open writes the header (the spec's name, the parameters, the
 * mesh, @status "running") into both, flushes them and renames the first
 * over the path.  ms_h5_step appends one converged step (/steps/NNNNNN:
 * the parameters, the control points, the reference, the evaluated
 * surface with H, K, J and the normal, and a /summary row of the CSV's
 * columns) to the hidden file, flushes it, puts it at the path (the
 * other keeps a hidden name: link, then rename) and appends the same step
 * to the other, now hidden, file: each step is written twice, and both
 * files hold every step afterwards.  ms_h5_close writes the final
 * @status, @status_code and @message into the hidden file, closes it and
 * renames it over the path; the other file is closed and its hidden name
 * removed.  So after kill -9 or a crash at any moment the file at the
 * path is a complete, flushed file with every step but the one being
 * written (@status "running"), and a hidden `.memshell-XXXXXX` may be
 * left beside it.
 */
#define _POSIX_C_SOURCE 200809L /* mkstemp, fchmod, link */
#include "shell_int.h"

#include <errno.h>
#include <hdf5.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

struct ms_h5 {
  hid_t f[2];      /* both files, open; f[at] has the name path */
  int at;          /* -1 before the first rename */
  int nstep, ncol, sub;
  const char *const *cols; /* the caller's, alive until ms_h5_close */
  char path[4096];
  char tmp[2][4200]; /* hidden names */
  int named[2];      /* file k has the name tmp[k] */
  int broken;        /* a write failed: the hidden file is not to be used */
};

static int h5fail(char *msg, int n, const char *path, const char *what) {
  snprintf(msg, (size_t)n, "HDF5 file %s: %s failed", path, what);
  return 1;
}

static int attr_str(hid_t obj, const char *name, const char *val) {
  hid_t t = H5Tcopy(H5T_C_S1), sp = H5Screate(H5S_SCALAR), a = -1;
  int ok = t >= 0 && sp >= 0 && H5Tset_size(t, H5T_VARIABLE) >= 0 &&
           H5Tset_cset(t, H5T_CSET_UTF8) >= 0;
  if (ok && H5Aexists(obj, name) > 0)
    ok = H5Adelete(obj, name) >= 0;
  if (ok)
    a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
  ok = ok && a >= 0 && H5Awrite(a, t, &val) >= 0;
  if (a >= 0)
    H5Aclose(a);
  if (sp >= 0)
    H5Sclose(sp);
  if (t >= 0)
    H5Tclose(t);
  return !ok;
}

static int attr_num(hid_t obj, const char *name, hid_t type, const void *v) {
  hid_t sp = H5Screate(H5S_SCALAR), a = -1;
  int ok = sp >= 0;
  if (ok && H5Aexists(obj, name) > 0)
    ok = H5Adelete(obj, name) >= 0;
  if (ok)
    a = H5Acreate2(obj, name, type, sp, H5P_DEFAULT, H5P_DEFAULT);
  ok = ok && a >= 0 && H5Awrite(a, type, v) >= 0;
  if (a >= 0)
    H5Aclose(a);
  if (sp >= 0)
    H5Sclose(sp);
  return !ok;
}

static int attr_int(hid_t obj, const char *name, long long v) {
  return attr_num(obj, name, H5T_NATIVE_LLONG, &v);
}
static int attr_dbl(hid_t obj, const char *name, double v) {
  return attr_num(obj, name, H5T_NATIVE_DOUBLE, &v);
}

/* a dataset of rank r (dims), doubles or (strs) strings */
static int write_ds(hid_t g, const char *name, int r, const hsize_t *dims,
                    const double *d, const char *const *strs) {
  hid_t sp = H5Screate_simple(r, dims, NULL), t = H5T_NATIVE_DOUBLE, ds = -1;
  int ok = sp >= 0;
  if (strs) {
    t = H5Tcopy(H5T_C_S1);
    ok = ok && t >= 0 && H5Tset_size(t, H5T_VARIABLE) >= 0 &&
         H5Tset_cset(t, H5T_CSET_UTF8) >= 0;
  }
  if (ok)
    ds = H5Dcreate2(g, name, t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  ok = ok && ds >= 0 &&
       H5Dwrite(ds, t, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                strs ? (const void *)strs : (const void *)d) >= 0;
  if (ds >= 0)
    H5Dclose(ds);
  if (strs && t >= 0)
    H5Tclose(t);
  if (sp >= 0)
    H5Sclose(sp);
  return !ok;
}

/* an extendible 1-D double column of /summary, empty */
static int make_column(hid_t g, const char *name) {
  hsize_t zero = 0, unl = H5S_UNLIMITED, chunk = 64;
  hid_t sp = H5Screate_simple(1, &zero, &unl), pl = H5Pcreate(H5P_DATASET_CREATE),
        ds = -1;
  int ok = sp >= 0 && pl >= 0 && H5Pset_chunk(pl, 1, &chunk) >= 0;
  if (ok)
    ds = H5Dcreate2(g, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, pl, H5P_DEFAULT);
  ok = ok && ds >= 0;
  if (ds >= 0)
    H5Dclose(ds);
  if (pl >= 0)
    H5Pclose(pl);
  if (sp >= 0)
    H5Sclose(sp);
  return !ok;
}

static int append_column(hid_t g, const char *name, hsize_t row, double v) {
  hid_t ds = H5Dopen2(g, name, H5P_DEFAULT), fs = -1, ms = -1;
  hsize_t n = row + 1, one = 1;
  int ok = ds >= 0 && H5Dset_extent(ds, &n) >= 0;
  if (ok)
    fs = H5Dget_space(ds);
  ok = ok && fs >= 0 &&
       H5Sselect_hyperslab(fs, H5S_SELECT_SET, &row, NULL, &one, NULL) >= 0;
  if (ok)
    ms = H5Screate_simple(1, &one, NULL);
  ok = ok && ms >= 0 && H5Dwrite(ds, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, &v) >= 0;
  if (ms >= 0)
    H5Sclose(ms);
  if (fs >= 0)
    H5Sclose(fs);
  if (ds >= 0)
    H5Dclose(ds);
  return !ok;
}

/* a hidden exclusive file beside path (mkstemp, the umask's mode) */
static int make_temp(char *tmp, size_t n, const char *path) {
  const char *sl = strrchr(path, '/');
  if (sl)
    snprintf(tmp, n, "%.*s/.memshell-XXXXXX", (int)(sl - path), path);
  else
    snprintf(tmp, n, ".memshell-XXXXXX");
  int fd = mkstemp(tmp);
  if (fd < 0)
    return -1;
  mode_t um = umask(0);
  umask(um);
  fchmod(fd, 0666 & ~um);
  close(fd);
  return 0;
}

/* the header of a new file f: attributes, /parameters, /sweep, the empty
 * /summary columns and /steps; nonzero on failure */
static int write_header(ms_h5 *h, hid_t f, ms_shell *s, const ms_h5_header *hd) {
  const memshell_problem *p = s->prob;
  int bad = attr_str(f, "problem", p->name) || attr_str(f, "title", p->title) ||
            attr_str(f, "spec_file", p->spec_path ? p->spec_path : "") ||
            attr_int(f, "abi_version", p->abi_version) ||
            attr_str(f, "status", "running") || attr_int(f, "status_code", -1) ||
            attr_str(f, "message", "") || attr_str(f, "created", "") ||
            attr_int(f, "degree", s->p) || attr_int(f, "elements_u", s->ne[0]) ||
            attr_int(f, "elements_v", s->ne[1]) ||
            attr_int(f, "ctrl_u", s->nc[0]) || attr_int(f, "ctrl_v", s->nc[1]) ||
            attr_int(f, "points_per_element", h->sub) ||
            attr_int(f, "ref_updates", s->opt.ref_updates);
  hid_t g = H5Gcreate2(f, "parameters", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  int np = p->n_param;
  const char **nm = calloc((size_t)np + 1, sizeof *nm),
             **un = calloc((size_t)np + 1, sizeof *un),
             **dc = calloc((size_t)np + 1, sizeof *dc);
  double *def = calloc((size_t)np + 1, sizeof *def);
  bad = bad || g < 0 || !nm || !un || !dc || !def;
  if (!bad) {
    for (int i = 0; i < np; i++)
      nm[i] = p->params[i].name, un[i] = p->params[i].unit,
      dc[i] = p->params[i].doc, def[i] = p->params[i].value;
    hsize_t n = (hsize_t)np;
    bad = (np > 0 && (write_ds(g, "name", 1, &n, NULL, nm) ||
                      write_ds(g, "unit", 1, &n, NULL, un) ||
                      write_ds(g, "doc", 1, &n, NULL, dc) ||
                      write_ds(g, "default", 1, &n, def, NULL) ||
                      write_ds(g, "value", 1, &n, s->par, NULL)));
  }
  free(nm);
  free(un);
  free(dc);
  free(def);
  if (g >= 0)
    H5Gclose(g);
  g = H5Gcreate2(f, "sweep", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  bad = bad || g < 0 || attr_str(g, "parameter", hd->sweep_name) ||
        attr_int(g, "parameter_index", hd->sweep_index) ||
        attr_dbl(g, "from", hd->from) || attr_dbl(g, "to", hd->to) ||
        attr_int(g, "steps", hd->planned - 1) ||
        attr_int(g, "planned", hd->planned) || attr_int(g, "converged", 0) ||
        attr_int(g, "failed_step", -1);
  if (g >= 0)
    H5Gclose(g);
  g = H5Gcreate2(f, "summary", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  bad = bad || g < 0 || make_column(g, "value");
  for (int c = 0; !bad && c < hd->ncol; c++)
    bad = make_column(g, hd->cols[c]);
  if (g >= 0)
    H5Gclose(g);
  g = H5Gcreate2(f, "steps", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  bad = bad || g < 0;
  if (g >= 0)
    H5Gclose(g);
  return bad || H5Fflush(f, H5F_SCOPE_GLOBAL) < 0;
}

/* closes what is open and removes the hidden names of h (not path) */
static void discard(ms_h5 *h) {
  for (int k = 0; k < 2; k++) {
    if (h->f[k] >= 0)
      H5Fclose(h->f[k]);
    if (h->named[k])
      unlink(h->tmp[k]);
  }
  free(h);
}

int ms_h5_open(ms_h5 **out, const char *path, ms_shell *s,
               const ms_h5_header *hd, char *msg, int msg_size) {
  *out = NULL;
  ms_h5 *h = calloc(1, sizeof *h);
  if (!h) {
    snprintf(msg, (size_t)msg_size, "out of memory");
    return 1;
  }
  h->sub = 4;
  h->ncol = hd->ncol;
  h->cols = hd->cols;
  h->at = -1;
  h->f[0] = h->f[1] = -1;
  snprintf(h->path, sizeof h->path, "%s", path);
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  for (int k = 0; k < 2; k++) {
    if (make_temp(h->tmp[k], sizeof h->tmp[k], path) != 0) {
      snprintf(msg, (size_t)msg_size, "cannot create a temporary for %s: %s",
               path, strerror(errno));
      discard(h);
      return 1;
    }
    h->named[k] = 1;
    h->f[k] = H5Fcreate(h->tmp[k], H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (h->f[k] < 0) {
      discard(h);
      return h5fail(msg, msg_size, path, "H5Fcreate");
    }
    if (write_header(h, h->f[k], s, hd)) {
      discard(h);
      return h5fail(msg, msg_size, path, "writing the header");
    }
  }
  if (rename(h->tmp[0], path) != 0) {
    int e = errno;
    discard(h);
    snprintf(msg, (size_t)msg_size, "cannot rename the HDF5 file onto %s: %s",
             path, strerror(e));
    return 1;
  }
  h->at = 0;
  h->named[0] = 0;
  *out = h;
  return 0;
}

/* Put the hidden file k at path; the file there keeps a hidden name (its
 * old one, free since it was renamed onto path). */
static int swap_in(ms_h5 *h, int k, char *msg, int msg_size) {
  int old = h->at;
  if (link(h->path, h->tmp[old]) != 0) {
    snprintf(msg, (size_t)msg_size, "cannot link %s to %s: %s", h->path,
             h->tmp[old], strerror(errno));
    return 1;
  }
  if (rename(h->tmp[k], h->path) != 0) {
    snprintf(msg, (size_t)msg_size, "cannot rename %s onto %s: %s", h->tmp[k],
             h->path, strerror(errno));
    unlink(h->tmp[old]);
    return 1;
  }
  h->named[old] = 1;
  h->named[k] = 0;
  h->at = k;
  return 0;
}

/* step h->nstep into file f (pts, q: the evaluated surface and its
 * quantities, n0 x n1 intervals) and flush; nonzero on failure */
static int write_step(ms_h5 *h, hid_t f, ms_shell *s, const double *pts,
                      const double *q, int n0, int n1, double value,
                      const double *cols, int newton_its, double seconds) {
  char name[32];
  snprintf(name, sizeof name, "steps/%06d", h->nstep);
  hid_t g = H5Gcreate2(f, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (g < 0)
    return 1;
  size_t np = (size_t)(n0 + 1) * (n1 + 1);
  hsize_t dc[3] = {(hsize_t)s->nc[1], (hsize_t)s->nc[0], 3},
          ds[3] = {(hsize_t)n1 + 1, (hsize_t)n0 + 1, 3},
          de[2] = {(hsize_t)s->ne[1], (hsize_t)s->ne[0]},
          npar = (hsize_t)s->prob->n_param;
  int bad = write_ds(g, "control_points", 3, dc, s->x, NULL) ||
            write_ds(g, "reference", 3, dc, s->X, NULL) ||
            write_ds(g, "surface", 3, ds, pts, NULL) ||
            write_ds(g, "H", 2, ds, q, NULL) ||
            write_ds(g, "K", 2, ds, q + np, NULL) ||
            write_ds(g, "J", 2, ds, q + 2 * np, NULL) ||
            write_ds(g, "normal", 3, ds, q + 3 * np, NULL) ||
            (s->qal && write_ds(g, "q", 2, de, s->qal, NULL)) ||
            (npar > 0 && write_ds(g, "par", 1, &npar, s->par, NULL)) ||
            attr_dbl(g, "value", value) || attr_int(g, "newton_its", newton_its) ||
            attr_dbl(g, "seconds", seconds);
  H5Gclose(g);
  hid_t sm = H5Gopen2(f, "summary", H5P_DEFAULT);
  bad = bad || sm < 0 || append_column(sm, "value", (hsize_t)h->nstep, value);
  for (int c = 0; !bad && c < h->ncol; c++)
    bad = append_column(sm, h->cols[c], (hsize_t)h->nstep, cols[c]);
  if (sm >= 0)
    H5Gclose(sm);
  hid_t sw = H5Gopen2(f, "sweep", H5P_DEFAULT);
  bad = bad || sw < 0 || attr_int(sw, "converged", h->nstep + 1);
  if (sw >= 0)
    H5Gclose(sw);
  return bad || H5Fflush(f, H5F_SCOPE_GLOBAL) < 0;
}

int ms_h5_step(ms_h5 *h, ms_shell *s, double value, const double *cols,
               int newton_its, double seconds, char *msg, int msg_size) {
  int sub = h->sub, n0 = s->ne[0] * sub, n1 = s->ne[1] * sub;
  size_t np = (size_t)(n0 + 1) * (n1 + 1);
  double *pts = malloc(np * 3 * sizeof *pts), *q = malloc(np * 6 * sizeof *q);
  if (!pts || !q) {
    free(pts);
    free(q);
    snprintf(msg, (size_t)msg_size, "out of memory writing a step of %s", h->path);
    return 1;
  }
  double z[MEMSHELL_NK], ref[MEMSHELL_NK], qq[MEMSHELL_NQUANT];
  for (int j = 0; j <= n1; j++)
    for (int i = 0; i <= n0; i++) {
      size_t k = (size_t)i + (size_t)(n0 + 1) * j;
      ms__eval(s, (double)(i % n0) / n0, (double)j / n1, z, ref);
      memcpy(pts + 3 * k, z, 3 * sizeof *z);
      s->prob->quantities(z, ref, qq);
      q[k] = qq[0], q[np + k] = qq[1], q[2 * np + k] = qq[2];
      memcpy(q + 3 * np + 3 * k, qq + 4, 3 * sizeof *qq);
    }
  /* the hidden file first, then it takes the name, then the other (now
   * hidden) gets the same step */
  int k = 1 - h->at, r = 0;
  if (h->broken) {
    free(pts);
    free(q);
    snprintf(msg, (size_t)msg_size, "HDF5 file %s: not written after an "
             "earlier failure", h->path);
    return 1;
  }
  if (write_step(h, h->f[k], s, pts, q, n0, n1, value, cols, newton_its, seconds))
    r = h5fail(msg, msg_size, h->path, "writing a step");
  else if (swap_in(h, k, msg, msg_size))
    r = 1;
  else if (write_step(h, h->f[1 - k], s, pts, q, n0, n1, value, cols,
                      newton_its, seconds))
    r = h5fail(msg, msg_size, h->path, "writing a step (the second copy)");
  free(pts);
  free(q);
  if (r)
    h->broken = 1;
  else
    h->nstep++;
  return r;
}

int ms_h5_close(ms_h5 *h, const char *status, int status_code,
                const char *message, int failed_step, char *msg, int msg_size) {
  if (!h)
    return 0;
  char when[32] = "";
  time_t t = time(NULL);
  struct tm tm;
  if (gmtime_r(&t, &tm))
    strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &tm);
  /* the final attributes into the hidden file, closed, then renamed over
   * the path; the other file loses its last names and is closed.  After
   * a failed write the file at the path stays as it is (every step
   * written so far, @status "running"). */
  if (h->broken) {
    snprintf(msg, (size_t)msg_size, "HDF5 file %s: the final status was not "
             "written after an earlier failure; it holds the steps written "
             "before it", h->path);
    discard(h);
    return 1;
  }
  int k = 1 - h->at;
  hid_t f = h->f[k];
  int bad = attr_str(f, "status", status) ||
            attr_int(f, "status_code", status_code) ||
            attr_str(f, "message", message ? message : "") ||
            attr_str(f, "created", when);
  hid_t sw = H5Gopen2(f, "sweep", H5P_DEFAULT);
  bad = bad || sw < 0 || attr_int(sw, "failed_step", failed_step);
  if (sw >= 0)
    H5Gclose(sw);
  bad = bad || H5Fget_obj_count(f, H5F_OBJ_ALL) != 1;
  bad = H5Fclose(f) < 0 || bad;
  h->f[k] = -1;
  int r = 0;
  if (bad) {
    r = h5fail(msg, msg_size, h->path, "closing");
  } else if (rename(h->tmp[k], h->path) != 0) {
    snprintf(msg, (size_t)msg_size, "cannot rename %s onto %s: %s", h->tmp[k],
             h->path, strerror(errno));
    r = 1;
  } else {
    h->named[k] = 0;
  }
  discard(h); /* the other file, and any hidden name left */
  return r;
}
