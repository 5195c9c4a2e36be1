/*
 * h5out.c -- libmemrt: the HDF5 archive of a run, written as the run goes
 * (the CSV and the table are textout.c's; both write through the safe
 * output files of outfile.c).
 *
 * Design:
 *   - the HDF5 file is written as the run goes, in batches from the
 *     progress callback (a batch when H5_INTERVAL = 0.25 s have passed
 *     since the start or the last one; a flush per step cost a third of
 *     a short run).  begin writes nothing: it checks the names, the path
 *     and that a file can be made beside it.  The first batch creates
 *     the file (header, status "running", and its steps), flushes and
 *     closes it and renames it into place; later batches append the
 *     converged steps; the final status, summary and stages are written
 *     at the end.  A run that ends before its first batch (most default
 *     runs; the one-shot mrt_write_h5; every stage's group) gets its file
 *     in one pass (write_onepass): every object created once, the /steps
 *     and /summary datasets contiguous with their final sizes and each
 *     written once, instead of empty extendible datasets created in a
 *     header and reopened and extended at the end; for a reader the two
 *     files are the same (tests/cli/h5stream.c compares them value by
 *     value).  HDF5 costs per
 *     object and per call, not per byte, so the steps are stacked in a
 *     fixed set of extendible datasets (layout 2, steps_write): a batch
 *     is one write per dataset, however many steps it holds, and the
 *     object count does not grow with the run; a file is open only for
 *     its batch (one file at a time, so the second file reuses the first
 *     one's metadata cache memory; struct mrti_h5), with a small fixed
 *     metadata cache (fixed_cache); node data go in slabs of 32 KiB
 *     (node_put).  A finished file replaces the one at the path by
 *     an exchange of the two names where the system can (outfile.c,
 *     mrti_out_exchange), and each new file is created by HDF5 with
 *     O_EXCL under a fresh random name (mrti_out_name), not by
 *     truncating mkstemp's file: on ext4 both a rename over a file and a
 *     truncated file's close start a writeback in the caller
 *     (docs/performance.md).  The one-pass file has no sieve buffer
 *     (each dataset is written once) and the small string datasets are
 *     compact (h5_dset), so its raw data go out in one write per
 *     numeric dataset (per slab for node data).  So after kill
 *     -9 the file at the path holds every step flushed so far, with
 *     @status "running" (before the first batch: the path keeps what it
 *     had); SIGINT/SIGTERM end with @status "interrupted" and every
 *     converged step.
 * The HDF5 writer uses a sticky error flag (h5w.failed): every helper is a
 * no-op once something failed, so the layout code below reads as a plain
 * list of what goes where (docs/output.md mirrors it) instead of a ladder
 * of checks, and each helper closes every handle it opens.  HDF5's
 * automatic error printing is switched off while we write and restored
 * afterwards, because our own message names the object and the library's
 * stack dump would only bury it.
 */
#define _XOPEN_SOURCE 700 /* pread, pwrite, fstatvfs */
#include "memrt.h"

#include "outfile.h"

#include <errno.h>
#include <fcntl.h>
#include <hdf5.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <time.h>
#include <unistd.h>

#ifndef MEMRT_VERSION
#define MEMRT_VERSION "0.1.0"
#endif

/* ------------------------------------------------------------ utilities */

static const char *nz(const char *s) { return s ? s : ""; }

/* ------------------------------------------------------- HDF5 helpers */

typedef struct h5w {
  hid_t str;        /* variable-length UTF-8 string type */
  hid_t xfer;       /* dataset transfer list: a small conversion buffer */
  hid_t dapl;       /* dataset access list: a small chunk cache (h5set) */
  hid_t compact;    /* dataset creation list: compact layout (h5_dset) */
  hid_t scalar;     /* a scalar dataspace (h5_attr) */
  int fresh;        /* 1: every attribute is new (the one-pass file) */
  /* dataset creation lists of the extendible datasets by chunk shape
   * (ext_open_new): a list costs as much to make and close as a
   * third of the dataset's creation, and the header has ~8 shapes for
   * ~40 datasets */
  struct {
    hid_t pl;
    int rank, vstr;
    hsize_t chunk[2];
  } dcpl[12];
  int n_dcpl;
  void *buf;        /* scratch for gathering a batch, kept (no page */
  size_t cap;       /* faults for a fresh buffer every batch) */
  int failed;
  char where[512];  /* first object that failed */
} h5w;

/* The first failure: the object (loc/name; loc < 0: name says what),
 * and the system's reason when errno holds one a write gives (HDF5
 * leaves errno as its last system call set it; other values can be left
 * from calls that were meant to fail, such as HDF5's open of a file it
 * then creates, so they are not shown). */
static void h5_fail(h5w *w, hid_t loc, const char *name) {
  if (w->failed)
    return;
  int e = errno;
  w->failed = 1;
  char base[256] = "";
  if (loc >= 0 && H5Iget_name(loc, base, sizeof base) < 0)
    base[0] = 0;
  if (strcmp(base, "/") == 0)
    base[0] = 0;
  int wr = e == EFBIG || e == ENOSPC || e == EDQUOT || e == EIO;
  snprintf(w->where, sizeof w->where, "%s%s%s%s%s", base,
           loc >= 0 ? "/" : "", nz(name), wr ? ": " : "",
           wr ? strerror(e) : "");
}

/* Close an object of the given kind (H5Iget_type would cost an API call
 * per close).  The files evict an object's metadata when it is
 * closed (create_file), so a close writes, and a failed close is a write
 * error like any other. */
static void h5_closek(h5w *w, hid_t id, H5I_type_t kind) {
  if (id < 0)
    return;
  herr_t rc = 0;
  switch (kind) {
  case H5I_GROUP: rc = H5Gclose(id); break;
  case H5I_DATASET: rc = H5Dclose(id); break;
  case H5I_ATTR: rc = H5Aclose(id); break;
  case H5I_DATASPACE: rc = H5Sclose(id); break;
  case H5I_DATATYPE: rc = H5Tclose(id); break;
  default: break;
  }
  if (rc < 0)
    h5_fail(w, -1, "(closing an object)");
}

/* The scratch buffer, at least `bytes` long, or NULL (out of memory). */
static void *h5_scratch(h5w *w, size_t bytes) {
  if (bytes > w->cap) {
    void *p = realloc(w->buf, bytes);
    if (!p)
      return NULL;
    w->buf = p;
    w->cap = bytes;
  }
  return w->buf;
}

/* The transfer list of a write of type: the small conversion buffer for
 * the strings, the default list for the numbers, which convert nothing
 * (HDF5 looks each property up in a list that is not the default: 0.08e6
 * instructions of the tube sweep). */
static hid_t xfer_of(const h5w *w, hid_t type) {
  return type == w->str ? w->xfer : H5P_DEFAULT;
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
  /* attributes are rewritten as the run goes and at its end (status,
   * counts): a scalar number in place (a third of the cost of deleting
   * and creating it), a string anew (a variable-length string written in
   * place would leave its old value in the file's heap) */
  htri_t ex = w->fresh ? 0 : H5Aexists(loc, name);
  if (ex > 0 && n < 0 && H5Tis_variable_str(type) == 0) {
    hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
    if (a < 0 || H5Awrite(a, type, data) < 0)
      h5_fail(w, loc, name);
    h5_closek(w, a, H5I_ATTR);
    return;
  }
  if (ex > 0 && H5Adelete(loc, name) < 0) {
    h5_fail(w, loc, name);
    return;
  }
  hid_t sp = n < 0 && w->scalar >= 0 ? w->scalar : space_of(n, 0);
  hid_t a = sp < 0 ? -1 : H5Acreate2(loc, name, type, sp, H5P_DEFAULT,
                                      H5P_DEFAULT);
  if (a < 0 || (n != 0 && H5Awrite(a, type, data) < 0))
    h5_fail(w, loc, name);
  h5_closek(w, a, H5I_ATTR);
  if (sp != w->scalar)
    h5_closek(w, sp, H5I_DATASPACE);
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

/* The string datasets of at most COMPACT_MAX bytes (16 per string: the
 * references into the global heap that holds the characters) are compact:
 * stored in their object headers, which go out with the metadata.  As
 * contiguous datasets each cost a raw-data write of zeros (a
 * variable-length type's fill), a read of it back and a write (three
 * system calls) once the one-pass file has no sieve buffer
 * (finish_onepass); compact, none.  The numbers stay contiguous: compact
 * cost 0.27e6 instructions more there (docs/performance.md). */
#define COMPACT_MAX 8192
/* Create a dataset and write it; returns the open dataset (caller closes)
 * so attributes can be added, or -1. */
static hid_t h5_dset(h5w *w, hid_t loc, const char *name, hid_t type, long n,
                     long n2, const void *data) {
  if (w->failed)
    return -1;
  if (mrti_bad_link_name(name)) {
    h5_fail(w, loc, name);
    return -1;
  }
  hid_t sp = space_of(n, n2);
  size_t bytes = 16 * (size_t)(n > 0 ? n : 1) * (size_t)(n2 > 0 ? n2 : 1);
  hid_t pl = type == w->str && w->compact >= 0 && bytes <= COMPACT_MAX
                 ? w->compact
                 : H5P_DEFAULT;
  hid_t d = sp < 0 ? -1 : H5Dcreate2(loc, name, type, sp, H5P_DEFAULT,
                                      pl, H5P_DEFAULT);
  if (d < 0 || (n != 0 && n2 >= 0 &&
                H5Dwrite(d, type, H5S_ALL, H5S_ALL, xfer_of(w, type),
                         data) < 0)) {
    h5_fail(w, loc, name);
    h5_closek(w, d, H5I_DATASET);
    d = -1;
  }
  h5_closek(w, sp, H5I_DATASPACE);
  return d;
}

static void dset_dbl(h5w *w, hid_t loc, const char *name, const double *v,
                     long n) {
  h5_closek(w, h5_dset(w, loc, name, H5T_NATIVE_DOUBLE, n, 0, v),
            H5I_DATASET);
}
static void dset_int(h5w *w, hid_t loc, const char *name, const int *v,
                     long n) {
  h5_closek(w, h5_dset(w, loc, name, H5T_NATIVE_INT, n, 0, v),
            H5I_DATASET);
}
static void dset_strs(h5w *w, hid_t loc, const char *name,
                      const char *const *v, long n) {
  h5_closek(w, h5_dset(w, loc, name, w->str, n, 0, v), H5I_DATASET);
}
static void dset_str(h5w *w, hid_t loc, const char *name, const char *v) {
  const char *s = nz(v);
  h5_closek(w, h5_dset(w, loc, name, w->str, -1, 0, &s), H5I_DATASET);
}

/* An extendible dataset, empty: 1-D when ncol < 0, else 2-D with ncol
 * columns (rows grow), chunked by `rows` rows.  Returns the open dataset
 * (caller closes) so attributes can be added, or -1. */
static hid_t ext_open_new(h5w *w, hid_t loc, const char *name, hid_t type,
                          long ncol, long rows) {
  if (w->failed)
    return -1;
  if (mrti_bad_link_name(name)) {
    h5_fail(w, loc, name);
    return -1;
  }
  /* a 0-column table is [S x 0]; its chunk still needs one column, so
   * its columns are unlimited too (never written) */
  int rank = ncol < 0 ? 1 : 2;
  hsize_t dim[2] = {0, ncol > 0 ? (hsize_t)ncol : 0};
  hsize_t max[2] = {H5S_UNLIMITED, ncol > 0 ? (hsize_t)ncol : H5S_UNLIMITED};
  hsize_t chunk[2] = {(hsize_t)(rows > 0 ? rows : 1),
                      ncol > 0 ? (hsize_t)ncol : 1};
  hid_t sp = H5Screate_simple(rank, dim, max);
  int vstr = H5Tis_variable_str(type) > 0, own = 0, i;
  hid_t pl = -1;
  hid_t d = -1;
  for (i = 0; i < w->n_dcpl; i++)
    if (w->dcpl[i].rank == rank && w->dcpl[i].vstr == vstr &&
        w->dcpl[i].chunk[0] == chunk[0] &&
        (rank == 1 || w->dcpl[i].chunk[1] == chunk[1]))
      pl = w->dcpl[i].pl;
  if (pl < 0) {
    pl = H5Pcreate(H5P_DATASET_CREATE);
    /* no fill: every element is written before it is in the extent (HDF5
     * refuses that for variable-length strings) */
    if (pl >= 0 && (H5Pset_chunk(pl, rank, chunk) < 0 ||
                    (!vstr && H5Pset_fill_time(pl, H5D_FILL_TIME_NEVER) < 0))) {
      H5Pclose(pl);
      pl = -1;
    }
    if (pl >= 0 && w->n_dcpl < (int)(sizeof w->dcpl / sizeof w->dcpl[0])) {
      w->dcpl[w->n_dcpl].pl = pl;
      w->dcpl[w->n_dcpl].rank = rank;
      w->dcpl[w->n_dcpl].vstr = vstr;
      w->dcpl[w->n_dcpl].chunk[0] = chunk[0];
      w->dcpl[w->n_dcpl].chunk[1] = chunk[1];
      w->n_dcpl++;
    } else {
      own = 1;
    }
  }
  /* the default access list (fix_open_new): the dataset is closed once
   * created, and reopened with the small chunk cache for its writes */
  if (sp >= 0 && pl >= 0)
    d = H5Dcreate2(loc, name, type, sp, H5P_DEFAULT, pl, H5P_DEFAULT);
  if (d < 0)
    h5_fail(w, loc, name);
  if (own && pl >= 0)
    H5Pclose(pl);
  h5_closek(w, sp, H5I_DATASPACE);
  return d;
}

/* A dataset of its final size, contiguous and not extendible (the
 * one-pass file, write_onepass): [n] when ncol < 0, else [n x ncol].
 * Returns the open dataset (caller closes), to be written by ext_rows
 * (which extends nothing then), or -1.  No fill value is written: every
 * element is written (HDF5's default fill time writes none unless a fill
 * value is set).  The default access list: a chunk cache means nothing
 * to a contiguous dataset, and HDF5 copies a non-default list per
 * dataset (1.1e6 instructions of the tube sweep's 30 datasets). */
static hid_t fix_open_new(h5w *w, hid_t loc, const char *name, hid_t type,
                          long n, long ncol) {
  if (w->failed)
    return -1;
  if (mrti_bad_link_name(name)) {
    h5_fail(w, loc, name);
    return -1;
  }
  hsize_t dim[2] = {(hsize_t)(n > 0 ? n : 0), (hsize_t)(ncol > 0 ? ncol : 0)};
  hid_t sp = H5Screate_simple(ncol < 0 ? 1 : 2, dim, NULL);
  hid_t d = sp < 0 ? -1 : H5Dcreate2(loc, name, type, sp, H5P_DEFAULT,
                                      H5P_DEFAULT, H5P_DEFAULT);
  if (d < 0)
    h5_fail(w, loc, name);
  h5_closek(w, sp, H5I_DATASPACE);
  return d;
}

/* A /steps or /summary dataset: empty and extendible, chunked by `rows`
 * rows (the streamed file; n < 0), or of its final size n, fixed
 * (fix_open_new, the one-pass file). */
static hid_t col_open_new(h5w *w, hid_t loc, const char *name, hid_t type,
                          long ncol, long rows, long n) {
  return n < 0 ? ext_open_new(w, loc, name, type, ncol, rows)
               : fix_open_new(w, loc, name, type, n, ncol);
}

/* Rows from..to-1 of the open extendible dataset d (1-D, or 2-D with
 * ncol columns; loc/name name it in a message): see ext_put. */
static void ext_rows(h5w *w, hid_t loc, const char *name, hid_t d, hid_t type,
                     long from, long to, long ncol, const void *data) {
  if (w->failed || to <= from)
    return;
  hid_t fs = d >= 0 ? H5Dget_space(d) : -1, ms = -1;
  int rank = ncol < 0 ? 1 : 2;
  hsize_t cur[2] = {0, 0};
  int ok = fs >= 0 && H5Sget_simple_extent_dims(fs, cur, NULL) == rank;
  if (ok && cur[0] < (hsize_t)to) {
    cur[0] = (hsize_t)to;
    ok = H5Dset_extent(d, cur) >= 0;
    h5_closek(w, fs, H5I_DATASPACE);
    fs = ok ? H5Dget_space(d) : -1;
    ok = fs >= 0;
  }
  hsize_t off[2] = {(hsize_t)from, 0};
  hsize_t cnt[2] = {(hsize_t)(to - from), ncol > 0 ? (hsize_t)ncol : 0};
  if (ok && (rank == 1 || ncol > 0) && from == 0 && cur[0] == (hsize_t)to) {
    /* the whole dataset (the one-pass file's usual write): no selection */
    ok = H5Dwrite(d, type, H5S_ALL, H5S_ALL, xfer_of(w, type), data) >= 0;
  } else if (ok && (rank == 1 || ncol > 0)) {
    ms = H5Screate_simple(rank, cnt, NULL);
    ok = ms >= 0 &&
         H5Sselect_hyperslab(fs, H5S_SELECT_SET, off, NULL, cnt, NULL) >= 0 &&
         H5Dwrite(d, type, ms, fs, xfer_of(w, type), data) >= 0;
  }
  if (!ok)
    h5_fail(w, loc, name);
  h5_closek(w, ms, H5I_DATASPACE);
  h5_closek(w, fs, H5I_DATASPACE);
}

/* Overwrite an existing fixed-size dataset in place. */
static void dset_rewrite(h5w *w, hid_t loc, const char *name, hid_t type,
                         const void *data) {
  if (w->failed)
    return;
  hid_t d = H5Dopen2(loc, name, H5P_DEFAULT);
  if (d < 0 || H5Dwrite(d, type, H5S_ALL, H5S_ALL, xfer_of(w, type), data) < 0)
    h5_fail(w, loc, name);
  h5_closek(w, d, H5I_DATASET);
}

static hid_t h5_group(h5w *w, hid_t loc, const char *name) {
  if (w->failed)
    return -1;
  hid_t g = H5Gcreate2(loc, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (g < 0)
    h5_fail(w, loc, name);
  return g;
}

static hid_t h5_open(h5w *w, hid_t loc, const char *name) {
  if (w->failed)
    return -1;
  hid_t g = H5Gopen2(loc, name, H5P_DEFAULT);
  if (g < 0)
    h5_fail(w, loc, name);
  return g;
}

/* ----------------------------------------------------- the HDF5 layout */

/* @layout_version (docs/output.md): 2 since /steps holds stacked
 * datasets; files without the attribute have a group per step. */
#define H5_LAYOUT 2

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
  h5_closek(w, g, H5I_GROUP);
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

/* The swept (or continued) parameter of a run, -1 for a single solve. */
/* /steps (layout 2, docs/output.md): every step's data in a few
 * extendible datasets rather than a group per step, since HDF5's cost is
 * per object (a group of 7 datasets and ~20 attributes per step made
 * HDF5 a fifth of a short run; docs/performance.md).  Node data (t, tau,
 * y) are stacked over the steps, node_offsets says where each step's
 * rows start; per-step vectors are rows of [S x k] tables; the solver
 * statistics are [S] columns.  A batch of steps is one write per
 * dataset. */
enum { SC_DBL, SC_INT, SC_STR };
typedef struct stepcol {
  const char *name;
  int kind, cont; /* cont: continuation runs only */
} stepcol;
static const stepcol step_cols[] = {
    {"value", SC_DBL, 0},        {"halvings", SC_INT, 0},
    {"newton_iters", SC_INT, 0}, {"mesh_passes", SC_INT, 0},
    {"jac_evals", SC_INT, 0},    {"rhs_evals", SC_INT, 0},
    {"nodes", SC_INT, 0},        {"max_residual", SC_DBL, 0},
    {"det_sign", SC_INT, 0},     {"seconds", SC_DBL, 0},
    {"branch", SC_INT, 1},       {"event", SC_STR, 1},
    {"event_kind", SC_INT, 1},   {"event_output", SC_INT, 1},
    {"arclength", SC_DBL, 1},    {"dpds", SC_DBL, 1},
};
#define N_STEP_COLS ((int)(sizeof step_cols / sizeof step_cols[0]))

/* Column c of step s, into *d, *i or *str by the column's kind. */
static void step_col(const mrt_step *s, int c, double *d, int *i,
                     const char **str) {
  const mrt_stats *st = &s->sol.stats;
  switch (c) {
  case 0: *d = s->value; break;
  case 1: *i = s->halvings; break;
  case 2: *i = st->newton_iters; break;
  case 3: *i = st->mesh_passes; break;
  case 4: *i = st->jac_evals; break;
  case 5: *i = st->rhs_evals; break;
  case 6: *i = st->nodes; break;
  case 7: *d = st->max_residual; break;
  case 8: *i = st->det_sign; break;
  case 9: *d = st->seconds; break;
  case 10: *i = s->branch; break;
  case 11: *str = mrt_event_name(s->event); break;
  case 12: *i = s->event; break;
  case 13: *i = s->event_output; break;
  case 14: *d = s->arclength; break;
  default: *d = s->dpds; break;
  }
}

/* Rows of node data per chunk: 64 initial meshes, 64..1024 rows.  A
 * batch writes many meshes' rows into t, tau and y, and HDF5's cost per
 * write grows with the chunks it touches (an index insertion and a chunk
 * write each): chunks of four meshes made a batch of tests/cli's lin
 * touch ten chunks per dataset (docs/performance.md). */
static long node_chunk(const mrt_problem *P) {
  long n0 = 0;
  for (int k = 0; k < P->n_phase; k++)
    n0 += P->phases[k].nodes;
  n0 *= 64;
  return n0 < 64 ? 64 : n0 > 1024 ? 1024 : n0;
}

/* The datasets a batch writes: the groups /steps, /summary and /sweep
 * and, in d[] (names nm[]), /steps' datasets (SD_*, then the step columns
 * SD_COL0 + c; NULL names for continuation-only columns of a sweep) and
 * the summary columns (SD_SUM0: value, then one per output, then branch,
 * event, arclength).  A dataset is opened for its write and closed after
 * it, one at a time, as HDF5's free lists like it: an open dataset holds
 * ~20 KiB (its chunk index node and structures), first-touch page faults
 * (docs/performance.md).  Files are closed between batches (struct
 * mrti_h5), so nothing stays open longer than a batch; a batch every
 * 0.25 s makes the opens and closes (with evict-on-close, two thirds of
 * a batch's instructions) negligible.  The datasets are opened with a
 * chunk cache of a few chunks (h5w.dapl), so an open dataset holds the
 * chunk being filled, not 1 MiB of old chunks. */
enum { SD_NODE_OFF, SD_T, SD_TAU, SD_Y, SD_PHASE_OFF, SD_UNK, SD_OUT,
       SD_PAR, SD_COL0 };
#define SD_SUM0 (SD_COL0 + N_STEP_COLS)
typedef struct h5set {
  hid_t steps, summary, sweep;
  hid_t *d;
  const char **nm;
  int n;
  /* 1: the one-pass file (write_onepass): the datasets were created with
   * their final sizes, fixed, and are left open until written once */
  int fixed;
} h5set;

/* An empty set for run's problem (every id -1); -1 when out of memory. */
static int set_init(h5set *set, const mrt_run *run, const tables *tb) {
  static const char *const sd[SD_COL0] = {
      "node_offsets", "t", "tau", "y", "phase_offsets", "unknowns",
      "outputs", "par"};
  static const char *const extra[] = {"branch", "event", "arclength"};
  int no = run->P->n_output;
  set->steps = set->summary = set->sweep = -1;
  set->fixed = 0;
  set->n = SD_SUM0 + 1 + no + 3;
  set->d = malloc(sizeof *set->d * (size_t)set->n);
  set->nm = calloc((size_t)set->n, sizeof *set->nm);
  if (!set->d || !set->nm)
    return -1;
  for (int i = 0; i < set->n; i++)
    set->d[i] = -1;
  for (int i = 0; i < SD_COL0; i++)
    set->nm[i] = sd[i];
  for (int c = 0; c < N_STEP_COLS; c++)
    if (!step_cols[c].cont || run->is_cont)
      set->nm[SD_COL0 + c] = step_cols[c].name;
  set->nm[SD_SUM0] = "value";
  for (int o = 0; o < no; o++)
    set->nm[SD_SUM0 + 1 + o] = tb->ou.name[o];
  for (int k = 0; run->is_cont && k < 3; k++)
    set->nm[SD_SUM0 + 1 + no + k] = extra[k];
  return 0;
}

/* Close everything in the set (a failed close sets w->failed). */
static void set_close(h5w *w, h5set *set) {
  for (int i = 0; set->d && i < set->n; i++) {
    h5_closek(w, set->d[i], H5I_DATASET);
    set->d[i] = -1;
  }
  h5_closek(w, set->steps, H5I_GROUP);
  h5_closek(w, set->summary, H5I_GROUP);
  h5_closek(w, set->sweep, H5I_GROUP);
  set->steps = set->summary = set->sweep = -1;
}

/* Forget the set's ids without closing them (see close_file). */
static void set_forget(h5set *set) {
  for (int i = 0; set->d && i < set->n; i++)
    set->d[i] = -1;
  set->steps = set->summary = set->sweep = -1;
}

static void set_free(h5set *set) {
  free(set->d);
  free(set->nm);
  set->d = NULL;
  set->nm = NULL;
  set->n = 0;
}

static hid_t h5_open(h5w *w, hid_t loc, const char *name);

/* The groups of a file written before (its datasets open as needed). */
static void set_open(h5w *w, hid_t f, h5set *set) {
  if (set->steps < 0)
    set->steps = h5_open(w, f, "steps");
  if (set->summary < 0)
    set->summary = h5_open(w, f, "summary");
  if (set->sweep < 0)
    set->sweep = h5_open(w, f, "sweep");
}

/* Dataset i written (or created): closed. */
static void set_drop(h5w *w, h5set *set, int i) {
  h5_closek(w, set->d[i], H5I_DATASET);
  set->d[i] = -1;
}

/* Dataset i just created (with its attributes): closed in the streamed
 * file (reopened for each write), left open for its one write in the
 * one-pass file. */
static void made(h5w *w, h5set *set, int i) {
  if (!set->fixed)
    set_drop(w, set, i);
}

/* Dataset i of the set, opened when it is not open. */
static hid_t set_get(h5w *w, h5set *set, int i) {
  if (w->failed || set->d[i] >= 0)
    return set->d[i];
  hid_t loc = i < SD_SUM0 ? set->steps : set->summary;
  set->d[i] = set->nm[i] ? H5Dopen2(loc, set->nm[i], w->dapl) : -1;
  if (set->d[i] < 0)
    h5_fail(w, loc, set->nm[i]);
  return set->d[i];
}

/* Rows from..to-1 of the set's extendible dataset i (1-D, or 2-D with
 * ncol columns) from data, which holds just those rows, row-major; the
 * extent grows to `to` rows when it is shorter (it never shrinks). */
static void ext_put(h5w *w, h5set *set, int i, hid_t type, long from,
                    long to, long ncol, const void *data) {
  if (w->failed || to <= from)
    return;
  hid_t d = set_get(w, set, i);
  ext_rows(w, i < SD_SUM0 ? set->steps : set->summary, set->nm[i], d, type,
           from, to, ncol, data);
  set_drop(w, set, i);
}

/* Set an extendible column to n values: elements from..n-1 are written
 * from data[from..n-1] (from = n-1 appends one value, 0 rewrites all). */
static void ext_write(h5w *w, h5set *set, int i, hid_t type, long from,
                      long n, const void *data) {
  size_t sz = H5Tget_size(type);
  if (sz == 0) {
    h5_fail(w, set->summary, set->nm[i]);
    return;
  }
  ext_put(w, set, i, type, from, n, -1, (const char *)data + sz * (size_t)from);
}

/* The /steps datasets (header): empty and extendible, each closed once
 * created; or, in the one-pass file (set->fixed), of their final sizes
 * for run's steps, left open in set for their one write. */
static void steps_create(h5w *w, hid_t f, const mrt_run *run,
                         const tables *tb, h5set *set) {
  const mrt_problem *P = run->P;
  long rows = node_chunk(P);
  int fx = set->fixed;
  long ns = fx ? run->n_steps : -1, nr = -1;
  if (fx) {
    nr = 0;
    for (int i = 0; i < run->n_steps; i++)
      nr += run->steps[i].sol.n_total;
  }
  hid_t g = set->steps = h5_group(w, f, "steps");
  hid_t *d = set->d;
  d[SD_NODE_OFF] = col_open_new(w, g, "node_offsets", H5T_NATIVE_INT, -1, 64,
                                fx ? ns + 1 : -1);
  if (!fx || ns == 0) { /* (else written with the steps) */
    int zero = 0;
    ext_put(w, set, SD_NODE_OFF, H5T_NATIVE_INT, 0, 1, -1, &zero);
  }
  d[SD_T] = col_open_new(w, g, "t", H5T_NATIVE_DOUBLE, -1, rows, nr);
  if (d[SD_T] >= 0)
    attr_str(w, d[SD_T], "name", P->indep);
  made(w, set, SD_T);
  d[SD_TAU] = col_open_new(w, g, "tau", H5T_NATIVE_DOUBLE, -1, rows, nr);
  made(w, set, SD_TAU);
  d[SD_Y] = col_open_new(w, g, "y", H5T_NATIVE_DOUBLE, P->n_state, rows, nr);
  label(w, d[SD_Y], &tb->st, P->n_state);
  made(w, set, SD_Y);
  d[SD_PHASE_OFF] = col_open_new(w, g, "phase_offsets", H5T_NATIVE_INT,
                                 P->n_phase + 1, 64, ns);
  made(w, set, SD_PHASE_OFF);
  d[SD_UNK] = col_open_new(w, g, "unknowns", H5T_NATIVE_DOUBLE,
                           P->n_unknown, 64, ns);
  label(w, d[SD_UNK], &tb->un, P->n_unknown);
  made(w, set, SD_UNK);
  d[SD_OUT] = col_open_new(w, g, "outputs", H5T_NATIVE_DOUBLE, P->n_output,
                           64, ns);
  label(w, d[SD_OUT], &tb->ou, P->n_output);
  made(w, set, SD_OUT);
  d[SD_PAR] = col_open_new(w, g, "par", H5T_NATIVE_DOUBLE, P->n_param, 64,
                           ns);
  label(w, d[SD_PAR], &tb->pa, P->n_param);
  made(w, set, SD_PAR);
  for (int c = 0; c < N_STEP_COLS; c++)
    if (!step_cols[c].cont || run->is_cont) {
      d[SD_COL0 + c] = col_open_new(
          w, g, step_cols[c].name,
          step_cols[c].kind == SC_DBL   ? H5T_NATIVE_DOUBLE
          : step_cols[c].kind == SC_INT ? H5T_NATIVE_INT
                                        : w->str,
          -1, 64, ns);
      made(w, set, SD_COL0 + c);
    }
}

/* Rows from..ns-1 of the [S x k] table set->d[sd]: get(step) is k
 * doubles. */
static void steps_table(h5w *w, h5set *set, const mrt_run *run,
                        int from, int ns, int sd, int k, int which,
                        double *buf) {
  for (int i = from; i < ns; i++) {
    const mrt_step *s = &run->steps[i];
    const double *v = which == 0   ? s->sol.unk
                      : which == 1 ? s->sol.out
                                   : s->par;
    for (int j = 0; j < k; j++)
      buf[(size_t)(i - from) * (size_t)k + (size_t)j] = v ? v[j] : NAN;
  }
  ext_put(w, set, sd, H5T_NATIVE_DOUBLE, from, ns, k, buf);
}

/* Node data are gathered and written in slabs of at most NODE_SLAB
 * doubles (32 KiB): a batch's rows in one piece took a scratch buffer of
 * all its node values (370 KB for a batch of ./pull), whose first-touch
 * page faults cost more than the few more writes (docs/performance.md). */
#define NODE_SLAB 4096

/* Rows row0.. of node dataset sd (t: q = 0, tau: 1, y: 2; nc doubles a
 * row) from steps from..ns-1, through buf [cap doubles, cap >= nc]. */
static void node_put(h5w *w, h5set *set, const mrt_run *run, int from,
                     int ns, long row0, int sd, int q, int nc, double *buf,
                     size_t cap) {
  size_t per = cap / (size_t)nc, have = 0; /* rows a slab holds, holds */
  long at = row0;
  if (w->failed || from >= ns)
    return;
  hid_t d = set_get(w, set, sd); /* open across the slabs */
  const int ncol = q == 2 ? nc : -1;
  for (int i = from; i < ns && !w->failed; i++) {
    const mrt_solution *sol = &run->steps[i].sol;
    const double *v = q == 0 ? sol->t : q == 1 ? sol->tau : sol->y;
    size_t r = 0, nt = sol->n_total > 0 ? (size_t)sol->n_total : 0;
    while (r < nt) {
      size_t c = nt - r < per - have ? nt - r : per - have;
      if (v)
        memcpy(buf + have * (size_t)nc, v + r * (size_t)nc,
               c * (size_t)nc * sizeof *buf);
      have += c;
      r += c;
      if (have == per) {
        ext_rows(w, set->steps, set->nm[sd], d, H5T_NATIVE_DOUBLE, at,
                 at + (long)have, ncol, buf);
        at += (long)have;
        have = 0;
      }
    }
  }
  if (have > 0)
    ext_rows(w, set->steps, set->nm[sd], d, H5T_NATIVE_DOUBLE, at,
             at + (long)have, ncol, buf);
  set_drop(w, set, sd);
}

/* Steps from..ns-1 into /steps: one write per dataset (node data: per
 * slab). */
static void steps_write(h5w *w, h5set *set, const mrt_run *run,
                        int from, int ns) {
  const mrt_problem *P = run->P;
  int n = P->n_state, m1 = P->n_phase + 1;
  long row0 = 0, rows = 0;
  for (int i = 0; i < from; i++)
    row0 += run->steps[i].sol.n_total;
  for (int i = from; i < ns; i++)
    rows += run->steps[i].sol.n_total;
  int k = ns - from;
  size_t nd = (size_t)rows * (size_t)(n > 1 ? n : 1), nk = (size_t)k;
  if (nd > NODE_SLAB)
    nd = (size_t)n > NODE_SLAB ? (size_t)n : NODE_SLAB;
  int wk = P->n_unknown;
  if (P->n_output > wk)
    wk = P->n_output;
  if (P->n_param > wk)
    wk = P->n_param;
  if (m1 > wk)
    wk = m1;
  if (nk * (size_t)(wk > 1 ? wk : 1) > nd)
    nd = nk * (size_t)(wk > 1 ? wk : 1);
  /* one scratch block: doubles, then ints, then string pointers */
  size_t ni = nk * (size_t)(m1 > 1 ? m1 : 1) + 1;
  char *mem = h5_scratch(w, (nd + 1) * sizeof(double) + ni * sizeof(int) +
                                (nk + 1) * sizeof(char *) + 16);
  double *buf = (double *)(void *)mem;
  int *ib = mem ? (int *)(void *)(buf + nd + 1) : NULL;
  const char **sb =
      mem ? (const char **)(void *)(mem + (((nd + 1) * sizeof(double) +
                                             ni * sizeof(int) + 7) & ~(size_t)7))
          : NULL;
  if (!mem)
    h5_fail(w, set->steps, "(out of memory)");
  if (!w->failed) {
    /* node_offsets[from+1..ns], cumulative (the one-pass file: [0..ns],
     * its leading 0 too) */
    long o = row0;
    int z = set->fixed && from == 0;
    if (z)
      ib[0] = 0;
    for (int i = from; i < ns; i++) {
      o += run->steps[i].sol.n_total;
      ib[i - from + z] = (int)o;
    }
    ext_put(w, set, SD_NODE_OFF, H5T_NATIVE_INT, from + 1 - z, ns + 1, -1,
            ib);
    node_put(w, set, run, from, ns, row0, SD_T, 0, 1, buf, nd);
    node_put(w, set, run, from, ns, row0, SD_TAU, 1, 1, buf, nd);
    if (n > 0)
      node_put(w, set, run, from, ns, row0, SD_Y, 2, n, buf, nd);
    else
      ext_put(w, set, SD_Y, H5T_NATIVE_DOUBLE, row0, row0 + rows, n, buf);
    for (int i = from; i < ns; i++)
      for (int j = 0; j < m1; j++)
        ib[(size_t)(i - from) * (size_t)m1 + (size_t)j] =
            run->steps[i].sol.off ? run->steps[i].sol.off[j] : 0;
    ext_put(w, set, SD_PHASE_OFF, H5T_NATIVE_INT, from, ns, m1, ib);
    steps_table(w, set, run, from, ns, SD_UNK, P->n_unknown, 0, buf);
    steps_table(w, set, run, from, ns, SD_OUT, P->n_output, 1, buf);
    steps_table(w, set, run, from, ns, SD_PAR, P->n_param, 2, buf);
    for (int c = 0; c < N_STEP_COLS && !w->failed; c++) {
      if (step_cols[c].cont && !run->is_cont)
        continue;
      for (int i = from; i < ns; i++)
        step_col(&run->steps[i], c, &buf[i - from], &ib[i - from],
                 &sb[i - from]);
      int kd = step_cols[c].kind;
      ext_put(w, set, SD_COL0 + c,
              kd == SC_DBL ? H5T_NATIVE_DOUBLE
              : kd == SC_INT ? H5T_NATIVE_INT : w->str,
              from, ns, -1,
              kd == SC_DBL ? (const void *)buf
              : kd == SC_INT ? (const void *)ib : (const void *)sb);
    }
  }
}

/* The columns of /summary, each an extendible 1-D dataset of length S. */
enum { COL_VALUE = -1, COL_BRANCH = -2, COL_EVENT = -3, COL_ARC = -4 };

/* Fill col[i] (doubles or ints) with column c of steps 0..ns-1. */
static void column(const mrt_run *run, int c, int ns, double *dv, int *iv) {
  for (int i = 0; i < ns; i++) {
    const mrt_step *s = &run->steps[i];
    switch (c) {
    case COL_VALUE: dv[i] = s->value; break;
    case COL_BRANCH: iv[i] = s->branch; break;
    case COL_EVENT: iv[i] = s->event; break;
    case COL_ARC: dv[i] = s->arclength; break;
    default: dv[i] = s->sol.out ? s->sol.out[c] : NAN; break;
    }
  }
}

/* Write column entries from..ns-1 of every summary column (deriv: of
 * the sweep derivative outputs' columns only). */
static void summary_write(h5w *w, h5set *set, const mrt_run *run,
                          int from, int ns, double *dv, int *iv,
                          int deriv) {
  int no = run->P->n_output;
  for (int c = COL_VALUE; c < no && !w->failed; c++) {
    if (deriv && (c == COL_VALUE || run->P->outputs[c].d_num < 0))
      continue;
    column(run, c, ns, dv, iv);
    ext_write(w, set, SD_SUM0 + 1 + c, H5T_NATIVE_DOUBLE, from, ns, dv);
  }
  for (int k = 0; run->is_cont && !deriv && k < 3; k++) {
    int c = COL_BRANCH - k, i = SD_SUM0 + 1 + no + k;
    column(run, c, ns, dv, iv);
    if (c == COL_ARC)
      ext_write(w, set, i, H5T_NATIVE_DOUBLE, from, ns, dv);
    else
      ext_write(w, set, i, H5T_NATIVE_INT, from, ns, iv);
  }
}

/* Everything known before the first step: root attributes (status
 * "running", @status_code -1, when `running`), spec, name tables, phases,
 * sweep, empty summary columns and /steps, solver.  In the one-pass file
 * (set->fixed) the summary columns and /steps are created with their
 * final sizes for run's steps and left open in set (write_final writes
 * them), /parameters/value is the first step's, and the root status is
 * left to write_status. */
static void write_header(h5w *w, hid_t f, const mrt_run *run,
                         const mrt_options *opt, const tables *tb,
                         int running, h5set *set) {
  const mrt_problem *P = run->P;
  int np = P->n_param, no = P->n_output, fx = set->fixed;
  long ns = fx ? run->n_steps : -1;

  attr_str(w, f, "problem", P->name);
  attr_str(w, f, "spec_hash", P->spec_hash);
  attr_int(w, f, "abi_version", P->abi_version);
  attr_str(w, f, "runtime_version", MEMRT_VERSION);
  attr_int(w, f, "layout_version", H5_LAYOUT);
  if (!fx) {
    attr_str(w, f, "status", running ? "running"
                                     : mrt_status_name(run->rep.status));
    attr_int(w, f, "status_code", running ? -1 : run->rep.status);
    attr_str(w, f, "message", running ? "" : run->rep.message);
    attr_str(w, f, "created", "");
  }
  attr_str(w, f, "independent_variable", P->indep);

  hid_t g = h5_group(w, f, "spec");
  dset_str(w, g, "source", P->spec_source);
  dset_str(w, g, "file", P->spec_file);
  h5_closek(w, g, H5I_GROUP);

  /* parameters/value: NaN until the first step converges (then that
   * step's vector, written by write_steps; the one-pass file's at once) */
  g = h5_group(w, f, "parameters");
  dset_strs(w, g, "name", tb->pa.name, np);
  dset_strs(w, g, "unit", tb->pa.unit, np);
  dset_strs(w, g, "doc", tb->pa.doc, np);
  dset_int(w, g, "line", tb->pa.line, np);
  dset_dbl(w, g, "default", P->param_default, np);
  if (fx && ns > 0) {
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
  h5_closek(w, g, H5I_GROUP);

  write_names(w, f, "states", &tb->st, P->n_state);
  write_names(w, f, "unknowns", &tb->un, P->n_unknown);
  write_names(w, f, "outputs", &tb->ou, no);
  if (!w->failed) {
    hid_t og = h5_open(w, f, "outputs");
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
    h5_closek(w, og, H5I_GROUP);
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
    h5_closek(w, g, H5I_GROUP);
    free(pn);
    free(pl);
    free(pc);
  }

  set->sweep = h5_group(w, f, "sweep");

  g = set->summary = h5_group(w, f, "summary");
  int sp = mrti_run_param(run);
  hid_t d = set->d[SD_SUM0] =
      col_open_new(w, g, "value", H5T_NATIVE_DOUBLE, -1, 64, ns);
  if (d >= 0) {
    attr_str(w, d, "parameter", sp >= 0 ? tb->pa.name[sp] : "");
    attr_str(w, d, "unit", sp >= 0 ? tb->pa.unit[sp] : "");
  }
  made(w, set, SD_SUM0);
  for (int o = 0; o < no; o++) {
    d = set->d[SD_SUM0 + 1 + o] =
        col_open_new(w, g, tb->ou.name[o], H5T_NATIVE_DOUBLE, -1, 64, ns);
    if (d >= 0) {
      attr_str(w, d, "unit", tb->ou.unit[o]);
      attr_str(w, d, "doc", tb->ou.doc[o]);
    }
    made(w, set, SD_SUM0 + 1 + o);
  }
  if (run->is_cont) {
    set->d[SD_SUM0 + 1 + no] =
        col_open_new(w, g, "branch", H5T_NATIVE_INT, -1, 64, ns);
    set->d[SD_SUM0 + 2 + no] =
        col_open_new(w, g, "event", H5T_NATIVE_INT, -1, 64, ns);
    set->d[SD_SUM0 + 3 + no] =
        col_open_new(w, g, "arclength", H5T_NATIVE_DOUBLE, -1, 64, ns);
    for (int k = 1; k <= 3; k++)
      made(w, set, SD_SUM0 + no + k);
  }

  steps_create(w, f, run, tb, set);
  g = h5_group(w, f, "solver");
  h5_closek(w, g, H5I_GROUP);
  (void)opt;
}

/* /sweep and /solver attributes, root status: rewritten as the run goes. */
static void write_status(h5w *w, hid_t f, const h5set *set,
                         const mrt_run *run, const mrt_options *opt,
                         const tables *tb, int ns, int running) {
  const mrt_problem *P = run->P;
  if (!running) {
    char when[64] = "";
    time_t now = time(NULL);
    struct tm tmv;
    /* (not strftime, which calls tzset: an open and a read of
     * /etc/localtime for a UTC time) */
    if (gmtime_r(&now, &tmv))
      snprintf(when, sizeof when, "%04d-%02d-%02dT%02d:%02d:%02dZ",
               tmv.tm_year + 1900, tmv.tm_mon + 1, tmv.tm_mday, tmv.tm_hour,
               tmv.tm_min, tmv.tm_sec);
    attr_str(w, f, "status", mrt_status_name(run->rep.status));
    attr_int(w, f, "status_code", run->rep.status);
    attr_str(w, f, "message", run->rep.message);
    attr_str(w, f, "created", when);
  }
  hid_t g = set->sweep;
  int sp = mrti_run_param(run);
  attr_str(w, g, "kind", run->is_cont ? "continuation" : "sweep");
  attr_str(w, g, "parameter", sp >= 0 ? tb->pa.name[sp] : "");
  attr_str(w, g, "unit", sp >= 0 ? tb->pa.unit[sp] : "");
  attr_int(w, g, "parameter_index", sp);
  attr_dbl(w, g, "from", run->is_cont ? run->cont.from : run->sweep.from);
  attr_dbl(w, g, "to", run->is_cont ? run->cont.to : run->sweep.to);
  attr_int(w, g, "steps", run->is_cont ? run->cont.max_points
                                       : run->sweep.steps);
  if (run->is_cont) {
    attr_dbl(w, g, "ds", run->cont.step);
    attr_dbl(w, g, "max_ds", run->cont.max_step);
  }
  attr_int(w, g, "planned", run->planned);
  attr_int(w, g, "converged", ns);
  attr_int(w, g, "failed_step", running ? -1 : run->failed_step);
  attr_dbl(w, g, "failed_value",
           !running && run->failed_step >= 0 ? run->failed_value : NAN);
  attr_int(w, g, "failed_line", running ? 0 : run->rep.line);

  g = h5_open(w, f, "solver");
  attr_dbl(w, g, "rtol", opt->rtol);
  attr_dbl(w, g, "atol", opt->atol);
  attr_int(w, g, "max_nodes", opt->max_nodes);
  attr_int(w, g, "max_newton", opt->max_newton);
  attr_int(w, g, "max_mesh_passes", opt->max_mesh_passes);
  attr_int(w, g, "fixed_mesh", opt->fixed_mesh);
  attr_int(w, g, "max_halvings", opt->max_halvings);
  attr_dbl(w, g, "jump_factor", opt->jump_factor);
  attr_dbl(w, g, "seconds", running ? 0.0 : run->seconds);
  h5_closek(w, g, H5I_GROUP);
  (void)P;
}

/* Steps from..ns-1: their /steps rows and summary rows. */
static void write_steps(h5w *w, hid_t f, h5set *set,
                        const mrt_run *run, int from, int ns, double *dv,
                        int *iv) {
  if (from >= ns)
    return;
  steps_write(w, set, run, from, ns);
  summary_write(w, set, run, from, ns, dv, iv, 0);
  if (from == 0 && !set->fixed) {
    hid_t g = h5_open(w, f, "parameters");
    dset_rewrite(w, g, "value", H5T_NATIVE_DOUBLE, run->steps[0].par);
    h5_closek(w, g, H5I_GROUP);
  }
}

/* Every point with an event, as a table (continuation runs only). */
static void write_events(h5w *w, hid_t f, const mrt_run *run,
                         const tables *tb, int ns) {
  const mrt_problem *P = run->P;
  int no = P->n_output, ne = 0;
  for (int i = 0; i < ns; i++)
    ne += run->steps[i].event != MRT_EV_NONE;
  size_t k = ne > 0 ? (size_t)ne : 1;
  int *kind = calloc(k, sizeof *kind), *pt = calloc(k, sizeof *pt),
      *oi = calloc(k, sizeof *oi);
  const char **nm = calloc(k, sizeof *nm);
  double *val = calloc(k, sizeof *val);
  double *out = calloc(k * (size_t)(no > 0 ? no : 1), sizeof *out);
  hid_t g = h5_group(w, f, "events");
  if (!kind || !pt || !oi || !nm || !val || !out)
    h5_fail(w, g, "kind");
  for (int i = 0, e = 0; out && i < ns; i++) {
    const mrt_step *s = &run->steps[i];
    if (s->event == MRT_EV_NONE)
      continue;
    kind[e] = s->event;
    nm[e] = mrt_event_name(s->event);
    pt[e] = i;
    oi[e] = s->event_output;
    val[e] = s->value;
    for (int o = 0; o < no; o++)
      out[(size_t)e * (size_t)no + (size_t)o] =
          s->sol.out ? s->sol.out[o] : NAN;
    e++;
  }
  if (out) {
    dset_int(w, g, "kind", kind, ne);
    dset_strs(w, g, "name", nm, ne);
    dset_int(w, g, "point", pt, ne);
    dset_int(w, g, "output", oi, ne);
    dset_dbl(w, g, "value", val, ne);
    hid_t d = h5_dset(w, g, "outputs", H5T_NATIVE_DOUBLE, ne, no > 0 ? no : 0,
                      out);
    label(w, d, &tb->ou, no);
    h5_closek(w, d, H5I_DATASET);
  }
  h5_closek(w, g, H5I_GROUP);
  free(kind);
  free(pt);
  free(oi);
  free(nm);
  free(val);
  free(out);
}

static void write_stages(h5w *w, hid_t loc, const mrt_run *run,
                         const mrt_options *opt);

/* The end of a run: steps not yet written, final values of the summary
 * and of every step's outputs (sweep derivatives are only known at the
 * end), events, stages, status. */
static void write_final(h5w *w, hid_t f, h5set *set,
                        const mrt_run *run, const mrt_options *opt,
                        const tables *tb, int written, double *dv,
                        int *iv) {
  int ns = run->n_steps, no = run->P->n_output;
  write_steps(w, f, set, run, written, ns, dv, iv);
  /* Only sweep derivative outputs change after their step was written
   * (mrt_run_derivatives; a continuation may relabel its points): a sweep
   * rewrites just their summary columns, in the steps written before
   * (write_steps has just written the rest), and none without them. */
  int redo = run->is_cont;
  for (int o = 0; o < no; o++)
    redo |= run->P->outputs[o].d_num >= 0;
  if (written > 0 && no > 0 && redo) {
    summary_write(w, set, run, 0, run->is_cont ? ns : written, dv, iv,
                  !run->is_cont);
    /* every step's outputs again: sweep derivatives are final now */
    double *buf = h5_scratch(w, ((size_t)written * (size_t)no + 1) *
                                    sizeof *buf);
    if (!buf)
      h5_fail(w, set->steps, "outputs");
    else
      steps_table(w, set, run, 0, written, SD_OUT, no, 1, buf);
  }
  if (run->is_cont)
    write_events(w, f, run, tb, ns);
  write_stages(w, f, run, opt);
  write_status(w, f, set, run, opt, tb, ns, 0);
}

/* Scratch for summary columns: one double and one int per step. */
static int scratch(double **dv, int **iv, int ns) {
  size_t n = ns > 0 ? (size_t)ns : 1;
  free(*dv);
  free(*iv);
  *dv = malloc(n * sizeof **dv);
  *iv = malloc(n * sizeof **iv);
  return *dv && *iv ? 0 : -1;
}

/* A whole finished run in one pass under loc (set: set_init'ed for run,
 * closed): every object created once, the /steps and /summary datasets
 * with their final sizes, fixed, and written once (no empty extendible
 * dataset reopened and extended); the same names, shapes, types,
 * attributes and values as the streamed file (docs/output.md).  The file
 * of a run that ends before its first batch, mrt_write_h5's, and every
 * stage's. */
static void write_onepass(h5w *w, hid_t loc, h5set *set, const mrt_run *run,
                          const mrt_options *opt, const tables *tb,
                          double *dv, int *iv) {
  int fresh = w->fresh;
  set->fixed = 1;
  w->fresh = 1;
  write_header(w, loc, run, opt, tb, 0, set);
  write_final(w, loc, set, run, opt, tb, 0, dv, iv);
  set_close(w, set);
  set->fixed = 0;
  w->fresh = fresh;
}

/* A whole run in one go (stages). */
static void write_layout(h5w *w, hid_t loc, const mrt_run *run,
                         const mrt_options *opt) {
  tables tb;
  h5set set = {-1, -1, -1, NULL, NULL, 0, 0};
  double *dv = NULL;
  int *iv = NULL;
  if (tables_get(&tb, run->P) < 0 || scratch(&dv, &iv, run->n_steps) < 0 ||
      set_init(&set, run, &tb) < 0) {
    h5_fail(w, loc, "(out of memory)");
  } else {
    write_onepass(w, loc, &set, run, opt, &tb, dv, iv);
  }
  set_close(w, &set);
  set_free(&set);
  tables_free(&tb);
  free(dv);
  free(iv);
}

/* The preparation stage's run, in the same layout, under
 * stages/<stage name> (a stage's own stage nests the same way). */
static void write_stages(h5w *w, hid_t loc, const mrt_run *run,
                         const mrt_options *opt) {
  const mrt_run *r = run->prep;
  if (!r || !r->P || w->failed)
    return;
  const char *name = nz(r->stage ? r->stage->name : NULL);
  if (mrti_bad_link_name(name))
    name = "stage";
  hid_t g = h5_group(w, loc, "stages");
  hid_t sg = h5_group(w, g, name);
  if (!w->failed)
    write_layout(w, sg, r, opt);
  h5_closek(w, sg, H5I_GROUP);
  h5_closek(w, g, H5I_GROUP);
}

/* Refuse names that would collide or are not valid HDF5 link names, before
 * creating anything, so the message can say exactly what is wrong. */
static int check_names(const mrt_run *run, mrt_report *rep) {
  const mrt_problem *P = run->P;
  for (int o = 0; o < P->n_output; o++) {
    const char *s = P->outputs[o].n.name;
    if (mrti_bad_link_name(s)) {
      mrti_set_rep(rep, MRT_EIO,
              "cannot write HDF5: output %d has name '%s', which is not a "
              "valid HDF5 dataset name (empty, '.' or contains '/')",
              o, nz(s));
      return -1;
    }
    if (strcmp(s, "value") == 0 ||
        (run->is_cont && (strcmp(s, "branch") == 0 ||
                          strcmp(s, "event") == 0 ||
                          strcmp(s, "arclength") == 0))) {
      mrti_set_rep(rep, MRT_EIO,
              "cannot write HDF5: output name '%s' clashes with the "
              "column /summary/%s; rename the output", s, s);
      return -1;
    }
    for (int q = 0; q < o; q++)
      if (strcmp(s, nz(P->outputs[q].n.name)) == 0) {
        mrti_set_rep(rep, MRT_EIO, "cannot write HDF5: two outputs are named '%s'",
                s);
        return -1;
      }
  }
  return 0;
}

/* ---------------------------------------------------- the HDF5 stream */

/* The stream keeps two files (a double buffer), so that the file named
 * `path` is never written while it has that name: steps go into the
 * hidden twin (a mkstemp name in the same directory), which is flushed and
 * then renamed over `path`; the previous file keeps a hidden name and is
 * brought up to date next time.  Every file that ever carries the name
 * `path` was completely flushed before it got it and is not touched while
 * it has it, so kill -9 at any moment leaves a consistent file at `path`
 * (HDF5 itself is not crash-safe while it writes).  The one-shot writer
 * (mrt_write_h5, `defer`) uses one file, renamed after a clean close.
 * At most one file is open in HDF5 at a time.  The first batch writes
 * the header and its steps into file 0, flushes and closes it and puts
 * it at path; the second makes file 1 as a byte copy of it.  A batch
 * writes into the hidden file, flushes and closes it, and only then
 * gives it the name path; the next batch opens the other file.  With no
 * batch before the finish, file 0 is the one-pass file (finish_onepass).
 * Each open file has its own metadata cache, a 527 KiB structure HDF5
 * zeroes when it creates or opens the file (1e6 instructions and ~130
 * first-touch page faults): with both files open (before) a run paid
 * two, and a run shorter than a batch now creates one and opens none.
 * Our own descriptor of each file (fd) identifies it (swap_in,
 * open_file) and is the source of the byte copy. */
struct mrti_h5 {
  const mrt_problem *P;
  mrt_options opt;
  char *path;
  char *tmp[2];     /* hidden names (a free one for the file at path) */
  hid_t f[2];       /* HDF5 ids, -1 while closed (see below) */
  int fd[2];        /* our own descriptor of each file, -1: none yet */
  h5set set[2];     /* each file's open datasets (h5set) */
  int written[2];   /* steps in each file */
  int flush_failed[2];
  int at_path;      /* index of the file named path, -1: none yet */
  int defer;        /* the one-shot writer: file 0 only */
  mode_t mode;      /* permissions of the files */
  hid_t fapl;       /* file access list: evict on close, a fixed cache */
  double last;      /* CLOCK_MONOTONIC seconds of the last write */
  double interval;  /* seconds between batches (H5_INTERVAL) */
  uint64_t name_key; /* of the next new file's name (create_file) */
  h5w w;
  tables tb;
  double *dv;
  int *iv;
  H5E_auto2_t old_fn;
  void *old_data;
};

static void quiet_on(mrti_h5 *s) {
  H5Eget_auto2(H5E_DEFAULT, &s->old_fn, &s->old_data);
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
}
static void quiet_off(mrti_h5 *s) {
  H5Eset_auto2(H5E_DEFAULT, s->old_fn, s->old_data);
}

static void stream_free(mrti_h5 *s) {
  if (!s)
    return;
  for (int k = 0; k < 2; k++) {
    if (s->tmp[k] && k != s->at_path)
      unlink(s->tmp[k]); /* a hidden file not renamed into place */
    free(s->tmp[k]);
    if (s->fd[k] >= 0)
      close(s->fd[k]);
  }
  if (s->fapl >= 0)
    H5Pclose(s->fapl);
  h5_closek(&s->w, s->w.str, H5I_DATATYPE);
  h5_closek(&s->w, s->w.scalar, H5I_DATASPACE);
  if (s->w.xfer >= 0)
    H5Pclose(s->w.xfer);
  if (s->w.dapl >= 0)
    H5Pclose(s->w.dapl);
  if (s->w.compact >= 0)
    H5Pclose(s->w.compact);
  for (int i = 0; i < s->w.n_dcpl; i++)
    H5Pclose(s->w.dcpl[i].pl);
  s->w.n_dcpl = 0;
  set_free(&s->set[0]);
  set_free(&s->set[1]);
  free(s->w.buf);
  tables_free(&s->tb);
  free(s->dv);
  free(s->iv);
  free(s->path);
  free(s);
}

static int h5_err(mrti_h5 *s, mrt_report *rep) {
  mrti_set_rep(rep, MRT_EIO, "writing HDF5 file '%s' failed at %s", s->path,
          s->w.where);
  return MRT_EIO;
}

/* Close file k.  A failed write (a full disk, a file size limit) needs
 * care, because of HDF5 1.10: after a failed H5Fflush the metadata cache
 * refuses every later flush ("slist already enabled?"), H5Fclose fails
 * half-way and leaves a damaged id, and HDF5's atexit handler closes that
 * id again and crashes (issue 8: SEGV in H5F__close_cb).  So:
 *   - after a failed flush the id is left alone (never closed; the
 *     library's atexit cleanup is disabled by mrti_h5_init, and the OS
 *     closes the descriptor at exit);
 *   - after any other failed write the descriptor is pointed at /dev/null
 *     first, so the close's own flush cannot fail.
 * The file named path is never the one that failed (see struct mrti_h5). */
static int close_file(mrti_h5 *s, int k) {
  if (s->f[k] < 0)
    return 0;
  if (s->flush_failed[k]) {
    set_forget(&s->set[k]);
    s->f[k] = -1;
    return -1;
  }
  if (s->w.failed && k != s->at_path) {
    void *h = NULL;
    int nul = open("/dev/null", O_RDWR);
    if (nul >= 0 && H5Fget_vfd_handle(s->f[k], H5P_DEFAULT, &h) >= 0 && h)
      dup2(nul, *(int *)h);
    if (nul >= 0)
      close(nul);
  }
  int bad = 0;
  set_close(&s->w, &s->set[k]);
  errno = 0;
  if (H5Fclose(s->f[k]) < 0) {
    int e = errno;
    bad = 1;
    if (!s->w.failed) {
      s->w.failed = 1;
      snprintf(s->w.where, sizeof s->w.where, "(closing the file%s%s)",
               e ? ": " : "", e ? strerror(e) : "");
    }
  }
  s->f[k] = -1;
  return bad ? -1 : 0;
}

void mrti_h5_init(void) {
  H5dont_atexit(); /* fails harmlessly when HDF5 is already initialised */
}

/* 1 when the disk (or the file size limit) may not hold steps from..ns-1
 * with a wide margin: then the run stops before HDF5 fails half-way
 * through a flush.  The reason goes to s->w.where. */
static int no_room(mrti_h5 *s, int k, const mrt_run *run, int from, int ns) {
  const mrt_problem *P = run->P;
  double need = 65536;
  for (int i = from; i < ns; i++)
    need += 4.0 * (8.0 * run->steps[i].sol.n_total * (P->n_state + 3) +
                   8.0 * (P->n_param + P->n_unknown + 2 * P->n_output) +
                   8192);
  void *h = NULL;
  hsize_t size = 0;
  struct statvfs vs;
  if (H5Fget_vfd_handle(s->f[k], H5P_DEFAULT, &h) < 0 || !h ||
      H5Fget_filesize(s->f[k], &size) < 0)
    return 0;
  if (fstatvfs(*(int *)h, &vs) == 0 &&
      (double)vs.f_bavail * (double)vs.f_frsize < need) {
    snprintf(s->w.where, sizeof s->w.where,
             "(the disk is full: %.0f bytes free, about %.0f needed)",
             (double)vs.f_bavail * (double)vs.f_frsize, need);
    return 1;
  }
  struct rlimit rl;
  if (getrlimit(RLIMIT_FSIZE, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY &&
      (double)rl.rlim_cur < (double)size + need) {
    snprintf(s->w.where, sizeof s->w.where,
             "(the file size limit of %.0f bytes would be exceeded)",
             (double)rl.rlim_cur);
    return 1;
  }
  return 0;
}

/* The stream writes (and flushes, and renames into place) when
 * H5_INTERVAL seconds have passed since the last write: a step converged
 * sooner waits for a later step or for finish.  Each write costs a flush
 * and a rename, and writing every step made HDF5 a third of a short
 * run's wall time (docs/performance.md).  There is no bound on the steps
 * of a batch: a batch is one write per dataset whatever its size, and a
 * bound of 64 steps made the tube sweep and ./pull write a batch they
 * would otherwise not (CPU 0.91x and 0.94x without it); a run of very
 * fast steps writes a few thousand steps a batch (tests/cli's lin,
 * ~30,000 steps a second). */
#define H5_INTERVAL 0.25

static double mono_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* H5Fflush of file k, remembering a failure (see close_file). */
static void flush(mrti_h5 *s, int k) {
  if (!s->w.failed && H5Fflush(s->f[k], H5F_SCOPE_GLOBAL) < 0) {
    s->flush_failed[k] = 1;
    h5_fail(&s->w, -1, "(flushing the file)");
  }
}

/* 1 when HDF5's descriptor of open file k and our fd[k] are the same
 * file (dev, ino). */
static int same_file(mrti_h5 *s, int k) {
  void *h = NULL;
  struct stat a, b;
  return s->fd[k] >= 0 && H5Fget_vfd_handle(s->f[k], H5P_DEFAULT, &h) >= 0 &&
         h && fstat(*(int *)h, &a) == 0 && fstat(s->fd[k], &b) == 0 &&
         a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

/* fchmod of file k's descriptor; 0 or -1. */
static int vfd_chmod(mrti_h5 *s, int k, mode_t mode) {
  void *h = NULL;
  if (H5Fget_vfd_handle(s->f[k], H5P_DEFAULT, &h) < 0 || !h) {
    errno = EBADF;
    return -1;
  }
  return fchmod(*(int *)h, mode);
}

/* The bytes of file `from` (flushed) into fd; 0 or -1. */
static int copy_bytes(mrti_h5 *s, int from, int fd) {
  struct stat st;
  hsize_t hs = 0;
  if (s->fd[from] < 0 || fstat(s->fd[from], &st) != 0 ||
      (s->f[from] >= 0 && H5Fget_filesize(s->f[from], &hs) < 0))
    return -1;
  off_t size = s->f[from] >= 0 ? (off_t)hs : st.st_size;
  char buf[16384];
  for (off_t at = 0; at < (off_t)size;) {
    size_t want = (off_t)size - at < (off_t)sizeof buf
                      ? (size_t)((off_t)size - at)
                      : sizeof buf;
    ssize_t n = pread(s->fd[from], buf, want, at);
    if (n <= 0 || pwrite(fd, buf, (size_t)n, at) != n)
      return -1;
    at += n;
  }
  return 0;
}

/* A metadata cache of a fixed size, `bytes`.  HDF5's adaptive cache
 * (2 MiB, growing to 32 MiB) keeps every B-tree node of an open dataset's
 * chunk index: a node counts ~2 KiB in the cache but takes ~18 KiB of
 * memory, and when the datasets stayed open between batches a
 * 20,000-step run of tests/cli's lin peaked at 57 MiB instead of 32
 * (docs/performance.md).  A small fixed cache holds what a batch touches
 * (the object headers, each index's last nodes) and evicts the older
 * nodes, which appends never touch again. */
static herr_t fixed_cache(hid_t fapl, size_t bytes) {
  H5AC_cache_config_t c;
  memset(&c, 0, sizeof c);
  c.version = H5AC__CURR_CACHE_CONFIG_VERSION;
  if (H5Pget_mdc_config(fapl, &c) < 0)
    return -1;
  c.set_initial_size = 1;
  c.initial_size = c.min_size = c.max_size = bytes;
  c.incr_mode = H5C_incr__off;
  c.flash_incr_mode = H5C_flash_incr__off;
  c.decr_mode = H5C_decr__off;
  return H5Pset_mdc_config(fapl, &c);
}

/* Open file k (hidden, closed, ours) by its name for writing, and check
 * that HDF5 opened the file our fd[k] holds, not something put at the
 * name meanwhile.  0 or -1 (rep set). */
static int open_file(mrti_h5 *s, int k, mrt_report *rep) {
  if (s->f[k] >= 0)
    return 0;
  errno = 0;
  s->f[k] = H5Fopen(s->tmp[k], H5F_ACC_RDWR, s->fapl);
  if (s->f[k] < 0) {
    int e = errno;
    mrti_set_rep(rep, MRT_EIO, "cannot open HDF5 file '%s'%s%s", s->tmp[k],
                 e ? ": " : "", e ? strerror(e) : "");
    return -1;
  }
  if (!same_file(s, k)) {
    mrti_set_rep(rep, MRT_EIO, "the temporary HDF5 file '%s' was replaced while "
                          "being opened; nothing written", s->tmp[k]);
    H5Fclose(s->f[k]);
    s->f[k] = -1;
    return -1;
  }
  return 0;
}

/* Create file k under a fresh hidden name beside path: with the header
 * (from < 0, proto given; left open), empty (from < 0, no proto; left
 * open: the one-pass file), or as a byte copy of file `from` (closed or
 * flushed: writing the header costs ten times more than copying it), not
 * opened.  0 or -1 (rep set). */
static int create_file(mrti_h5 *s, int k, const mrt_run *proto, int from,
                       mrt_report *rep) {
  if (from >= 0) {
    int fd = mrti_out_temp(s->path, "HDF5", s->mode, &s->tmp[k], rep);
    if (fd < 0)
      return -1;
    s->fd[k] = fd; /* mkstemp's descriptor identifies the file */
    s->written[k] = s->written[from];
    if (copy_bytes(s, from, fd) < 0) {
      mrti_set_rep(rep, MRT_EIO, "cannot create HDF5 file '%s': %s", s->tmp[k],
                   strerror(errno ? errno : EIO));
      return -1;
    }
    return 0;
  }
  /* A new file is created by HDF5 itself, exclusively (O_EXCL), under
   * a fresh hidden name (mrti_out_name): H5F_ACC_TRUNC on mkstemp's
   * empty file would truncate it, and on ext4 a truncated file is
   * written back when a descriptor of it is closed (auto_da_alloc: 250
   * us of a 15 ms run, docs/performance.md); reserving the name with
   * mkstemp first cost a create, a chmod, a close and an unlink.  A name
   * that exists is never opened (O_EXCL): the next name is tried. */
  int e = 0;
  for (int attempt = 0; attempt < 100 && s->f[k] < 0; attempt++) {
    free(s->tmp[k]);
    s->tmp[k] = mrti_out_name(s->path, s->name_key++);
    if (!s->tmp[k]) {
      mrti_set_rep(rep, MRT_ENOMEM, "out of memory writing '%s'", s->path);
      return -1;
    }
    errno = 0;
    s->f[k] = H5Fcreate(s->tmp[k], H5F_ACC_EXCL, H5P_DEFAULT, s->fapl);
    e = errno;
    struct stat st;
    if (s->f[k] < 0 && (e != EEXIST || lstat(s->tmp[k], &st) != 0))
      break; /* not a name taken: report it */
  }
  if (s->f[k] < 0) {
    mrti_set_rep(rep, MRT_EIO, "cannot create HDF5 file '%s'%s%s", s->tmp[k],
                 e ? ": " : "", e ? strerror(e) : "");
    return -1;
  }
  if (vfd_chmod(s, k, s->mode) < 0) {
    mrti_set_rep(rep, MRT_EIO, "cannot set the permissions of '%s': %s",
                 s->tmp[k], strerror(errno));
    return -1;
  }
  /* our own descriptor, a separate open (a dup of HDF5's would share its
   * lock and make HDF5's next open of the file fail) */
  s->fd[k] = open(s->tmp[k], O_RDONLY | O_CLOEXEC);
  if (!same_file(s, k)) {
    mrti_set_rep(rep, MRT_EIO, "the temporary HDF5 file '%s' was replaced while "
                          "being created; nothing written", s->tmp[k]);
    return -1;
  }
  if (!proto)
    return 0;
  /* (the first batch follows at once: no flush, no copy) */
  write_header(&s->w, s->f[k], proto, &s->opt, &s->tb, 1, &s->set[k]);
  write_status(&s->w, s->f[k], &s->set[k], proto, &s->opt, &s->tb, 0, 1);
  set_close(&s->w, &s->set[k]);
  if (s->w.failed) {
    h5_err(s, rep);
    return -1;
  }
  return 0;
}

/* Put file k at path, keeping the file that was there under a hidden name
 * (so it can be written next).  0 or -1 (rep set). */
static int swap_in(mrti_h5 *s, int k, mrt_report *rep) {
  int old = s->at_path;
  if (old >= 0) {
    /* path must still be our file: never replace anything else */
    struct stat a, b;
    if (lstat(s->path, &a) != 0 || fstat(s->fd[old], &b) != 0 ||
        a.st_dev != b.st_dev || a.st_ino != b.st_ino) {
      mrti_set_rep(rep, MRT_EIO, "'%s' was replaced or removed during the run; "
                            "stopped writing it", s->path);
      return -1;
    }
    if (mrti_out_exchange(s->tmp[k], s->path) == 0) {
      /* file old now has file k's hidden name, and file k's name is
       * tmp[old], free since old got the path */
      char *t = s->tmp[k];
      s->tmp[k] = s->tmp[old];
      s->tmp[old] = t;
      s->at_path = k;
      return 0;
    }
    unlink(s->tmp[old]); /* its old hidden name, free again */
    if (link(s->path, s->tmp[old]) != 0) {
      mrti_set_rep(rep, MRT_EIO, "cannot link '%s' to '%s': %s", s->path,
              s->tmp[old], strerror(errno));
      return -1;
    }
    if (rename(s->tmp[k], s->path) != 0) {
      mrti_set_rep(rep, MRT_EIO, "cannot rename '%s' to '%s': %s", s->tmp[k],
              s->path, strerror(errno));
      unlink(s->tmp[old]);
      return -1;
    }
  } else if (mrti_out_commit(s->tmp[k], s->path, "HDF5", rep) < 0) {
    return -1;
  }
  s->at_path = k;
  return 0;
}

/* The chunk cache of each open dataset: room for two of the largest
 * chunks (node data: node_chunk rows of n states), and 5 slots, so a
 * dataset holds at most 5 chunks (the one being filled, and the rows a
 * batch wrote last) instead of HDF5's default 1 MiB in 521 slots: when
 * the datasets stayed open between batches, the default let the ~80
 * chunk caches of the two files grow by tens of MiB on a long run. */
static size_t chunk_cache_bytes(const mrt_problem *P) {
  size_t b = (size_t)node_chunk(P) * 8 *
             (size_t)(P->n_state > 1 ? P->n_state : 1);
  int wk = P->n_unknown;
  if (P->n_output > wk)
    wk = P->n_output;
  if (P->n_param > wk)
    wk = P->n_param;
  if (P->n_phase + 1 > wk)
    wk = P->n_phase + 1;
  if ((size_t)64 * 8 * (size_t)wk > b)
    b = (size_t)64 * 8 * (size_t)wk;
  if (b < 64 * 16)
    b = 64 * 16;
  return 2 * b;
}

/* Nothing is written here: the first batch (append) creates the file,
 * and a run that ends before it (or the one-shot writer, defer = 1) gets
 * its file in one pass in finish.  What can be checked before the solve
 * is: the names, the target (outfile.c), HDF5's set-up, and that a file
 * can be created beside path (a temporary made and removed at once, so a
 * run killed before its first batch leaves nothing behind). */
static mrti_h5 *begin(const mrt_run *proto, const mrt_options *opt,
                      const char *path, int defer, mrt_report *rep) {
  if (!proto || !proto->P || !path || !*path) {
    mrti_set_rep(rep, MRT_EIO, "mrt_write_h5: no run or no path given");
    return NULL;
  }
  if (check_names(proto, rep) < 0)
    return NULL;
  mode_t mode;
  if (mrti_out_target(path, "HDF5", &mode, rep) < 0)
    return NULL;
  mrti_h5 *s = calloc(1, sizeof *s);
  if (s) {
    s->f[0] = s->f[1] = -1;
    s->fd[0] = s->fd[1] = -1;
    s->at_path = -1;
    s->defer = defer;
    s->mode = mode;
    s->interval = H5_INTERVAL;
    s->name_key = mrti_out_name_key();
    s->fapl = -1;
    s->w.str = s->w.xfer = s->w.dapl = s->w.compact = s->w.scalar = -1;
  }
  if (!s || !(s->path = strdup(path)) || tables_get(&s->tb, proto->P) < 0 ||
      scratch(&s->dv, &s->iv, 1) < 0 || set_init(&s->set[0], proto, &s->tb) < 0 ||
      set_init(&s->set[1], proto, &s->tb) < 0) {
    stream_free(s);
    mrti_set_rep(rep, MRT_ENOMEM, "out of memory writing '%s'", path);
    return NULL;
  }
  s->P = proto->P;
  if (opt)
    s->opt = *opt;
  else
    mrt_options_default(&s->opt, proto->P);
  quiet_on(s);
  int ok = 1;
  s->w.str = H5Tcopy(H5T_C_S1);
  /* HDF5 callocs (zeroes) its 1 MB type conversion buffer, and a
   * background buffer as large, for every write that converts (the
   * string datasets): 1 M instructions each, a third of the writer's
   * cost.  Strings need 16 bytes per element: 4 KiB holds 256 (a longer
   * dataset is converted in pieces of 256); 16 KiB cost the tube sweep
   * 0.37e6 instructions more in those memsets. */
  s->w.xfer = H5Pcreate(H5P_DATASET_XFER);
  s->w.dapl = H5Pcreate(H5P_DATASET_ACCESS);
  s->w.scalar = H5Screate(H5S_SCALAR);
  /* (without it the string datasets are contiguous: the same file for
   * a reader) */
  s->w.compact = H5Pcreate(H5P_DATASET_CREATE);
  if (s->w.compact >= 0 && H5Pset_layout(s->w.compact, H5D_COMPACT) < 0) {
    H5Pclose(s->w.compact);
    s->w.compact = -1;
  }
  /* Evict an object's metadata from the cache when it is closed: the
   * cache stays small, so a flush has less to walk, and the heap grows
   * less with the file (docs/performance.md). */
  s->fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (s->w.xfer < 0 || H5Pset_buffer(s->w.xfer, 4096, NULL, NULL) < 0 ||
      s->w.dapl < 0 ||
      H5Pset_chunk_cache(s->w.dapl, 5, chunk_cache_bytes(proto->P), 1.0) < 0 ||
      s->fapl < 0 || H5Pset_evict_on_close(s->fapl, 1) < 0 ||
      fixed_cache(s->fapl, 65536 + 4096 * (size_t)s->set[0].n) < 0 ||
      s->w.str < 0 || H5Tset_size(s->w.str, H5T_VARIABLE) < 0 ||
      H5Tset_cset(s->w.str, H5T_CSET_UTF8) < 0) {
    mrti_set_rep(rep, MRT_EIO, "cannot write '%s': HDF5 set-up failed", path);
    ok = 0;
  }
  if (ok) {
    char *probe = NULL;
    int fd = mrti_out_temp(path, "HDF5", mode, &probe, rep);
    if (fd < 0) {
      ok = 0;
    } else {
      close(fd);
      unlink(probe);
    }
    free(probe);
  }
  if (!ok) {
    quiet_off(s);
    stream_free(s);
    return NULL;
  }
  quiet_off(s);
  s->last = mono_now();
  mrti_set_rep(rep, MRT_OK, "writing %s", path);
  return s;
}

mrti_h5 *mrti_h5_begin(const mrt_run *proto, const mrt_options *opt,
                       const char *path, mrt_report *rep) {
  return begin(proto, opt, path, 0, rep);
}

void mrti_h5_set_interval(mrti_h5 *s, double seconds) {
  if (s)
    s->interval = seconds;
}

void mrti_h5_set_name_key(mrti_h5 *s, uint64_t key) {
  if (s)
    s->name_key = key;
}

/* Open the hidden file k of the stream for writing (a no-op while it is
 * open).  When it cannot be opened, typically because a reader opened it
 * while it had the path's name and still holds HDF5's file lock on it
 * (h5py does, and the writer must not change a file under a reader), it
 * is dropped (the reader keeps its inode) and replaced by a fresh byte
 * copy of the file at path, which is complete and one batch ahead of it.
 * 0, or -1 with the sticky error set. */
static int open_hidden(mrti_h5 *s, int k) {
  mrt_report r;
  /* (the second file is made at the second batch, as a copy of the
   * first, which the first batch put at path) */
  int rc = s->tmp[k] ? open_file(s, k, &r) : -1;
  if (rc < 0 && s->at_path >= 0 && k != s->at_path && s->f[s->at_path] < 0) {
    if (s->tmp[k])
      unlink(s->tmp[k]);
    free(s->tmp[k]);
    s->tmp[k] = NULL;
    if (s->fd[k] >= 0)
      close(s->fd[k]);
    s->fd[k] = -1;
    rc = create_file(s, k, NULL, s->at_path, &r);
    if (rc == 0)
      rc = open_file(s, k, &r);
  }
  if (rc < 0 && !s->w.failed) {
    s->w.failed = 1;
    snprintf(s->w.where, sizeof s->w.where, "(%.500s)", r.message);
  }
  return rc;
}

int mrti_h5_append(mrti_h5 *s, const mrt_run *run, int done,
                   mrt_report *rep) {
  if (!s || !run)
    return MRT_EIO;
  if (s->w.failed)
    return h5_err(s, rep);
  if (s->defer)
    return MRT_OK; /* the one-shot writer writes in finish */
  /* only the steps the progress callback reported final (memrt.h): a row
   * once in the file is never rewritten */
  int ns = done < run->n_steps ? done : run->n_steps;
  int first = s->at_path < 0; /* no file yet: the first batch makes it */
  int k = first ? 0 : 1 - s->at_path; /* the hidden file */
  if (ns <= s->written[k]) {
    mrti_set_rep(rep, MRT_OK, "%s: nothing new", s->path);
    return MRT_OK;
  }
  /* waiting: the steps not yet in the file at path (the hidden file k
   * also lacks the batch that went into the other one) */
  int waiting = ns - (first ? 0 : s->written[s->at_path]);
  if (mono_now() - s->last < s->interval) {
    /* written with a later step, or by finish */
    mrti_set_rep(rep, MRT_OK, "%s: %d steps waiting", s->path, waiting);
    return MRT_OK;
  }
  quiet_on(s);
  mrt_report r;
  if (first && create_file(s, k, run, -1, &r) < 0 && !s->w.failed) {
    s->w.failed = 1;
    snprintf(s->w.where, sizeof s->w.where, "(%.500s)", r.message);
  }
  if (s->w.failed || (!first && open_hidden(s, k) < 0)) {
    quiet_off(s);
    return h5_err(s, rep);
  }
  if (no_room(s, k, run, s->written[k], ns)) {
    s->w.failed = 1; /* no_room set w.where */
    quiet_off(s);
    return h5_err(s, rep);
  }
  if (scratch(&s->dv, &s->iv, ns) < 0)
    h5_fail(&s->w, -1, "(out of memory)");
  set_open(&s->w, s->f[k], &s->set[k]);
  write_steps(&s->w, s->f[k], &s->set[k], run, s->written[k], ns, s->dv,
              s->iv);
  attr_int(&s->w, s->set[k].sweep, "converged", ns);
  set_close(&s->w, &s->set[k]);
  flush(s, k);
  /* closed before it gets the name: the file at path is not open */
  if (!s->w.failed)
    close_file(s, k);
  quiet_off(s);
  if (s->w.failed)
    return h5_err(s, rep);
  s->written[k] = ns;
  s->last = mono_now();
  if (swap_in(s, k, rep) < 0) {
    s->w.failed = 1;
    snprintf(s->w.where, sizeof s->w.where, "(%.500s)",
             rep ? rep->message : "");
    return MRT_EIO;
  }
  mrti_set_rep(rep, MRT_OK, "%s: %d steps", s->path, ns);
  return MRT_OK;
}

/* The file of a run that wrote no batch (it ended, failed or was
 * interrupted within H5_INTERVAL of its start; the one-shot writer): made
 * here, written in one pass (write_onepass), flushed, closed and only
 * then renamed over path (the file there, if any, stays until then, and
 * stays on any failure).  Frees s. */
static int finish_onepass(mrti_h5 *s, const mrt_run *run, mrt_report *rep) {
  mrt_report r;
  int st = MRT_OK;
  quiet_on(s);
  /* Objects not evicted when closed: the file is written once, so the
   * reasons of begin (a cache and a heap that stay small over a long
   * run) do not hold, and the evictions cost 1.1e6 instructions of the
   * tube sweep's 13.6e6 (33 page faults fewer; docs/performance.md).
   * No sieve buffer: every dataset is written once, whole or in slabs
   * of NODE_SLAB, so HDF5's 64 KiB buffer per contiguous dataset only
   * cost its allocation, a read of the region (zeros past the end of
   * the file, memset) and a copy before the same bytes were written:
   * 0.72e6 instructions and 28 page faults of the tube sweep. */
  if (H5Pset_evict_on_close(s->fapl, 0) < 0 ||
      H5Pset_sieve_buf_size(s->fapl, 0) < 0) {
    mrti_set_rep(&r, MRT_EIO, "cannot write '%s': HDF5 set-up failed",
                 s->path);
    st = MRT_EIO;
    if (rep)
      *rep = r;
  } else if (create_file(s, 0, NULL, -1, &r) < 0) {
    st = r.status != MRT_OK ? r.status : MRT_EIO;
    if (rep)
      *rep = r;
    close_file(s, 0);
  } else {
    if (no_room(s, 0, run, 0, run->n_steps))
      s->w.failed = 1; /* no_room set w.where */
    if (!s->w.failed && scratch(&s->dv, &s->iv, run->n_steps) < 0)
      h5_fail(&s->w, -1, "(out of memory)");
    write_onepass(&s->w, s->f[0], &s->set[0], run, &s->opt, &s->tb, s->dv,
                  s->iv);
    if (!s->w.failed) {
      ssize_t open_objs = H5Fget_obj_count(s->f[0],
                                           H5F_OBJ_ALL | H5F_OBJ_LOCAL);
      if (open_objs != 1) {
        s->w.failed = 1;
        snprintf(s->w.where, sizeof s->w.where,
                 "(%ld HDF5 objects left open)", (long)open_objs - 1);
      }
    }
    flush(s, 0);
    if (s->w.failed) {
      st = h5_err(s, rep);
      close_file(s, 0);
    } else if (close_file(s, 0) < 0) {
      st = h5_err(s, rep);
    } else if (mrti_out_commit(s->tmp[0], s->path, "HDF5", rep) < 0) {
      st = MRT_EIO;
    } else {
      s->at_path = 0;
    }
  }
  quiet_off(s);
  if (st == MRT_OK)
    mrti_set_rep(rep, MRT_OK, "wrote %s", s->path);
  stream_free(s); /* removes the file when it was not renamed into place */
  return st;
}

int mrti_h5_finish(mrti_h5 *s, const mrt_run *run, mrt_report *rep) {
  if (!s)
    return MRT_EIO;
  if (run && s->at_path < 0 && s->f[0] < 0 && !s->w.failed)
    return finish_onepass(s, run, rep);
  if (!run && s->at_path < 0 && !s->w.failed) {
    /* nothing was written and nothing can be: no file */
    mrti_set_rep(rep, MRT_EIO, "%s: no run given; nothing written", s->path);
    close_file(s, 0);
    stream_free(s);
    return MRT_EIO;
  }
  /* streaming: a batch put a file at path (else only a failed first
   * batch's file 0 can be left, to be closed and removed) */
  int stream = s->at_path >= 0;
  int k = stream ? 1 - s->at_path : 0; /* the file to complete */
  quiet_on(s);
  if (run && !s->w.failed && stream)
    open_hidden(s, k);
  if (run && !s->w.failed && s->f[k] >= 0 &&
      no_room(s, k, run, s->written[k], run->n_steps))
    s->w.failed = 1; /* no_room set w.where; the file at path stays */
  if (run && !s->w.failed && scratch(&s->dv, &s->iv, run->n_steps) < 0)
    h5_fail(&s->w, -1, "(out of memory)");
  if (run && !s->w.failed && s->f[k] >= 0)
    set_open(&s->w, s->f[k], &s->set[k]);
  if (run && !s->w.failed)
    write_final(&s->w, s->f[k], &s->set[k], run, &s->opt, &s->tb,
                s->written[k], s->dv, s->iv);
  /* The set closed (after a failure close_file closes it, once the file
   * cannot be written any more); anything still open then means a helper
   * leaked a handle: treat it as a bug worth failing on rather than a
   * silently held file. */
  if (s->f[k] >= 0 && !s->w.failed)
    set_close(&s->w, &s->set[k]);
  if (s->f[k] >= 0 && !s->w.failed) {
    ssize_t open_objs = H5Fget_obj_count(s->f[k], H5F_OBJ_ALL | H5F_OBJ_LOCAL);
    if (open_objs != 1) {
      s->w.failed = 1;
      snprintf(s->w.where, sizeof s->w.where, "(%ld HDF5 objects left open)",
               (long)open_objs - 1);
    }
  }
  if (!s->w.failed)
    flush(s, k);
  int st = MRT_OK;
  mrt_report r2;
  if (s->w.failed) {
    st = h5_err(s, rep);
    close_file(s, k);
  } else if (stream) {
    /* complete, flushed and closed: put it in place, then drop the old
     * one */
    if (close_file(s, k) < 0) {
      st = h5_err(s, rep);
    } else if (swap_in(s, k, &r2) < 0) {
      st = MRT_EIO;
      if (rep)
        *rep = r2;
    }
  } else if (close_file(s, k) < 0) {
    st = h5_err(s, rep);
  } else if (mrti_out_commit(s->tmp[k], s->path, "HDF5", rep) < 0) {
    st = MRT_EIO;
  } else {
    s->at_path = k;
  }
  if (stream && s->at_path >= 0) {
    /* the other file: closed; its hidden name goes */
    int o = 1 - s->at_path;
    close_file(s, o);
    close_file(s, s->at_path);
    if (s->tmp[o])
      unlink(s->tmp[o]);
  }
  quiet_off(s);
  if (st == MRT_OK)
    mrti_set_rep(rep, MRT_OK, "wrote %s", s->path);
  stream_free(s); /* removes hidden files not renamed into place */
  return st;
}

int mrt_write_h5(const mrt_run *run, const mrt_options *opt,
                 const char *path, mrt_report *rep) {
  if (!run || !run->P || !path || !*path) {
    mrti_set_rep(rep, MRT_EIO, "mrt_write_h5: no run or no path given");
    return MRT_EIO;
  }
  mrti_h5 *s = begin(run, opt, path, 1, rep);
  if (!s)
    return rep ? rep->status : MRT_EIO;
  return mrti_h5_finish(s, run, rep);
}
