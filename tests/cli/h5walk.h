/*
 * h5walk.h -- a value-by-value comparison of two HDF5 files for the tests
 * of tests/cli (h5stream.c; h5check's `same`): every group and dataset of
 * either file must be in the other with the same kind, every dataset the
 * same current shape, datatype (H5Tequal of the file types) and elements
 * (numbers bit for bit through their native type, variable-length strings
 * as strings), and every object the same attributes (names, shapes,
 * types, values).  Layout, chunking and maximum dimensions are not
 * compared: the one-pass file (runtime/src/h5out.c) has fixed contiguous
 * datasets where the streamed file has extendible chunked ones.  With
 * `loose`, the values (not the presence, shape or type) of attributes and
 * datasets named "created" or "seconds" (times, which differ between two
 * runs) are not compared.  h5walk_layout tells a dataset's storage
 * layout, for the tests that check it.  Header-only: static functions.
 */
#ifndef H5WALK_H
#define H5WALK_H

#include <hdf5.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct h5walk {
  hid_t b;       /* the other file */
  int loose;
  long diffs;    /* differences found */
  long objects;  /* objects visited */
  long values;   /* datasets and attributes whose values were compared */
  const char *name_a, *name_b;
} h5walk;

static void h5walk_diff(h5walk *w, const char *path, const char *what) {
  if (w->diffs < 20)
    fprintf(stderr, "h5walk: %s vs %s: %s: %s\n", w->name_a, w->name_b, path,
            what);
  w->diffs++;
}

/* 1 when the last component of name is a time (loose comparisons). */
static int h5walk_is_time(const char *name) {
  const char *b = strrchr(name, '@');
  if (!b)
    b = strrchr(name, '/');
  b = b ? b + 1 : name;
  return strcmp(b, "created") == 0 || strcmp(b, "seconds") == 0;
}

/* Compare the elements of dataset (attr = 0) or attribute (attr = 1) a
 * and b: shape, file type and values. */
static void h5walk_values(h5walk *w, hid_t a, hid_t b, int attr,
                          const char *path) {
  hid_t ta = attr ? H5Aget_type(a) : H5Dget_type(a);
  hid_t tb = attr ? H5Aget_type(b) : H5Dget_type(b);
  hid_t sa = attr ? H5Aget_space(a) : H5Dget_space(a);
  hid_t sb = attr ? H5Aget_space(b) : H5Dget_space(b);
  hsize_t da[8] = {0}, db[8] = {0};
  int ra = H5Sget_simple_extent_ndims(sa), rb = H5Sget_simple_extent_ndims(sb);
  if (ta < 0 || tb < 0 || H5Tequal(ta, tb) <= 0) {
    h5walk_diff(w, path, "datatypes differ");
  } else if (ra < 0 || ra != rb || ra > 8 ||
             H5Sget_simple_extent_dims(sa, da, NULL) < 0 ||
             H5Sget_simple_extent_dims(sb, db, NULL) < 0 ||
             memcmp(da, db, sizeof da) != 0 ||
             H5Sget_simple_extent_type(sa) != H5Sget_simple_extent_type(sb)) {
    h5walk_diff(w, path, "shapes differ");
  } else if (!(w->loose && h5walk_is_time(path))) {
    hssize_t n = H5Sget_simple_extent_npoints(sa);
    int vstr = H5Tis_variable_str(ta) > 0;
    hid_t mt = vstr ? H5Tcopy(ta) : H5Tget_native_type(ta, H5T_DIR_ASCEND);
    size_t sz = H5Tget_size(mt);
    size_t bytes = (size_t)(n > 0 ? n : 1) * sz;
    char *va = calloc(1, bytes), *vb = calloc(1, bytes);
    int ok = va && vb && n >= 0;
    if (ok && n > 0)
      ok = attr ? H5Aread(a, mt, va) >= 0 && H5Aread(b, mt, vb) >= 0
                : H5Dread(a, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, va) >= 0 &&
                      H5Dread(b, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, vb) >= 0;
    if (!ok) {
      h5walk_diff(w, path, "cannot read");
    } else if (vstr) {
      for (hssize_t i = 0; i < n; i++) {
        const char *x = ((char **)(void *)va)[i], *y = ((char **)(void *)vb)[i];
        if (strcmp(x ? x : "", y ? y : "") != 0) {
          h5walk_diff(w, path, "string values differ");
          break;
        }
      }
      if (n > 0) {
        H5Dvlen_reclaim(mt, sa, H5P_DEFAULT, va);
        H5Dvlen_reclaim(mt, sb, H5P_DEFAULT, vb);
      }
    } else if (memcmp(va, vb, bytes) != 0) {
      h5walk_diff(w, path, "values differ");
    }
    w->values++;
    free(va);
    free(vb);
    H5Tclose(mt);
  }
  H5Tclose(ta);
  H5Tclose(tb);
  H5Sclose(sa);
  H5Sclose(sb);
}

typedef struct h5walk_at {
  h5walk *w;
  hid_t ob;
  const char *path;
} h5walk_at;

static herr_t h5walk_attr(hid_t loc, const char *name, const H5A_info_t *info,
                          void *data) {
  (void)info;
  h5walk_at *at = data;
  char path[1024];
  snprintf(path, sizeof path, "%s@%s", at->path, name);
  if (H5Aexists(at->ob, name) <= 0) {
    h5walk_diff(at->w, path, "attribute missing in the second file");
    return 0;
  }
  hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  hid_t b = H5Aopen(at->ob, name, H5P_DEFAULT);
  if (a < 0 || b < 0)
    h5walk_diff(at->w, path, "cannot open the attribute");
  else
    h5walk_values(at->w, a, b, 1, path);
  if (a >= 0)
    H5Aclose(a);
  if (b >= 0)
    H5Aclose(b);
  return 0;
}

static herr_t h5walk_obj(hid_t root, const char *name, const H5O_info_t *info,
                         void *data) {
  h5walk *w = data;
  char path[1024];
  snprintf(path, sizeof path, "/%s", strcmp(name, ".") == 0 ? "" : name);
  w->objects++;
  if (strcmp(name, ".") != 0 && H5Lexists(w->b, path, H5P_DEFAULT) <= 0) {
    h5walk_diff(w, path, "missing in the second file");
    return 0;
  }
  hid_t oa = H5Oopen(root, name, H5P_DEFAULT);
  hid_t ob = H5Oopen(w->b, path, H5P_DEFAULT);
  H5O_info_t ib;
  if (oa < 0 || ob < 0 || H5Oget_info2(ob, &ib, H5O_INFO_BASIC | H5O_INFO_NUM_ATTRS) < 0) {
    h5walk_diff(w, path, "cannot open");
  } else if (ib.type != info->type) {
    h5walk_diff(w, path, "kinds differ");
  } else {
    if (info->num_attrs != ib.num_attrs)
      h5walk_diff(w, path, "attribute counts differ");
    h5walk_at at = {w, ob, path};
    H5Aiterate2(oa, H5_INDEX_NAME, H5_ITER_INC, NULL, h5walk_attr, &at);
    if (info->type == H5O_TYPE_DATASET)
      h5walk_values(w, oa, ob, 0, path);
  }
  if (oa >= 0)
    H5Oclose(oa);
  if (ob >= 0)
    H5Oclose(ob);
  return 0;
}

static herr_t h5walk_count(hid_t o, const char *name, const H5O_info_t *info,
                           void *data) {
  (void)o;
  (void)name;
  (void)info;
  ++*(long *)data;
  return 0;
}

/* The differences between files a and b (0: the same for a reader), or
 * -1 when one cannot be opened; *compared (if given) counts the datasets
 * and attributes whose values were compared. */
static long h5walk_same(const char *a, const char *b, int loose,
                        long *compared) {
  hid_t fa = H5Fopen(a, H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t fb = H5Fopen(b, H5F_ACC_RDONLY, H5P_DEFAULT);
  long r = -1;
  if (fa >= 0 && fb >= 0) {
    h5walk w = {fb, loose, 0, 0, 0, a, b};
    long nb = 0;
    H5Ovisit2(fa, H5_INDEX_NAME, H5_ITER_INC, h5walk_obj, &w,
              H5O_INFO_BASIC | H5O_INFO_NUM_ATTRS);
    H5Ovisit2(fb, H5_INDEX_NAME, H5_ITER_INC, h5walk_count, &nb,
              H5O_INFO_BASIC);
    if (nb != w.objects)
      h5walk_diff(&w, "/", "object counts differ");
    r = w.diffs;
    if (compared)
      *compared = w.values;
  }
  if (fa >= 0)
    H5Fclose(fa);
  if (fb >= 0)
    H5Fclose(fb);
  return r;
}

/* The storage layout (H5D_COMPACT, H5D_CONTIGUOUS, H5D_CHUNKED) of
 * dataset path in file, or -1. */
static int h5walk_layout(const char *file, const char *path) {
  hid_t f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t d = f >= 0 ? H5Dopen2(f, path, H5P_DEFAULT) : -1;
  hid_t pl = d >= 0 ? H5Dget_create_plist(d) : -1;
  int l = pl >= 0 ? (int)H5Pget_layout(pl) : -1;
  if (pl >= 0)
    H5Pclose(pl);
  if (d >= 0)
    H5Dclose(d);
  if (f >= 0)
    H5Fclose(f);
  return l;
}

#endif
