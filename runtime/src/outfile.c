/*
 * outfile.c -- libmemrt internal: the safe output files (outfile.h) the
 * HDF5 stream (h5out.c) and the CSV (textout.c) are written through.
 *
 * Design: results are precious and paths are user input, so only a
 * regular, writable, singly linked file (or a new name) is ever replaced;
 * symlinks, devices, FIFOs, directories and hard-linked or read-only files
 * are refused before anything is solved (cli.c calls mrti_out_check
 * first), and again just before the rename that puts a finished file in
 * place (mrti_out_commit: the path may have changed during a long run).
 * Every file is created exclusively (mkstemp; a file HDF5 creates, with
 * O_EXCL under a random name from mrti_out_name) in the target's
 * directory under a short random name, given the target's permissions,
 * and renamed over the target.  Where the system can, a file replaces an existing one
 * by an atomic exchange of the two names (renameat2 RENAME_EXCHANGE, then
 * the old file's new name is unlinked) rather than a rename over it: ext4
 * (auto_da_alloc) starts the writeback of a file renamed over another,
 * ~150 us of the caller's time for a 400 KB HDF5 file, and unlinking the
 * replaced file then frees allocated blocks (docs/performance.md, "The
 * outputs from the slopes, HDF5 by exchange").
 */
#define _GNU_SOURCE /* renameat2 */
#define _XOPEN_SOURCE 700 /* realpath, mkstemp, fchmod */
#include "outfile.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

void mrti_set_rep(mrt_report *rep, int status, const char *fmt, ...) {
  if (!rep)
    return;
  memset(rep, 0, sizeof *rep);
  rep->status = status;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(rep->message, sizeof rep->message, fmt, ap);
  va_end(ap);
}

/* ------------------------------------------------------ safe targets */

/* The directory part of path ("." for a bare name), malloc()ed. */
static char *dir_of(const char *path) {
  const char *sl = strrchr(path, '/');
  if (!sl)
    return strdup(".");
  if (sl == path)
    return strdup("/");
  size_t n = (size_t)(sl - path);
  char *d = malloc(n + 1);
  if (d) {
    memcpy(d, path, n);
    d[n] = 0;
  }
  return d;
}

/* Checks of the target and its directory (see outfile.h); *mode receives
 * the permissions the new file gets: the old file's, else 0666 & ~umask. */
int mrti_out_target(const char *path, const char *what, mode_t *mode,
                     mrt_report *rep) {
  struct stat st;
  if (lstat(path, &st) == 0) {
    const char *why =
        S_ISLNK(st.st_mode)   ? "it is a symbolic link"
        : S_ISDIR(st.st_mode) ? "it is a directory"
        : !S_ISREG(st.st_mode)
            ? "it is not a regular file (a device, FIFO or socket)"
            : NULL;
    if (why) {
      mrti_set_rep(rep, MRT_EIO,
              "refusing to write the %s file '%s': %s; results replace "
              "only regular files (give another path%s)",
              what, path, why,
              S_ISLNK(st.st_mode) ? ", or the file the link points to" : "");
      return -1;
    }
    if (st.st_nlink > 1) {
      mrti_set_rep(rep, MRT_EIO,
              "refusing to write the %s file '%s': it has %ld hard links, "
              "and replacing it would silently break them (give another "
              "path)",
              what, path, (long)st.st_nlink);
      return -1;
    }
    if (access(path, W_OK) != 0) {
      mrti_set_rep(rep, MRT_EIO, "cannot write the %s file '%s': %s", what, path,
              strerror(errno));
      return -1;
    }
    *mode = st.st_mode & 07777;
  } else if (errno != ENOENT) {
    mrti_set_rep(rep, MRT_EIO, "cannot write the %s file '%s': %s", what, path,
            strerror(errno));
    return -1;
  } else {
    mode_t um = umask(022); /* read the umask (no other way in POSIX) */
    umask(um);
    *mode = 0666 & ~um;
  }
  char *dir = dir_of(path);
  if (!dir) {
    mrti_set_rep(rep, MRT_ENOMEM, "out of memory checking '%s'", path);
    return -1;
  }
  int rc = 0;
  struct stat ds;
  if (stat(dir, &ds) != 0 || !S_ISDIR(ds.st_mode)) {
    mrti_set_rep(rep, MRT_EIO, "cannot write the %s file '%s': directory '%s' %s",
            what, path, dir,
            errno == ENOENT ? "does not exist" : "is not a directory");
    rc = -1;
  } else if (access(dir, W_OK | X_OK) != 0) {
    mrti_set_rep(rep, MRT_EIO, "cannot write the %s file '%s': directory '%s': %s",
            what, path, dir, strerror(errno));
    rc = -1;
  }
  free(dir);
  return rc;
}

int mrti_out_check(const char *path, const char *what, mrt_report *rep) {
  mode_t mode;
  if (!path || !*path) {
    mrti_set_rep(rep, MRT_EIO, "no %s file name given", what);
    return -1;
  }
  return mrti_out_target(path, what, &mode, rep);
}

/* realpath of the directory plus the last component, malloc()ed. */
static char *resolved(const char *path) {
  char *dir = dir_of(path);
  const char *base = strrchr(path, '/') ? strrchr(path, '/') + 1 : path;
  char *rd = dir ? realpath(dir, NULL) : NULL;
  char *r = NULL;
  if (rd) {
    size_t n = strlen(rd) + strlen(base) + 2;
    r = malloc(n);
    if (r)
      snprintf(r, n, "%s/%s", rd, base);
  }
  free(rd);
  free(dir);
  return r;
}

int mrti_out_same(const char *a, const char *b) {
  struct stat sa, sb;
  if (!a || !b)
    return 0;
  if (stat(a, &sa) == 0 && stat(b, &sb) == 0)
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  char *ra = resolved(a), *rb = resolved(b);
  int same = ra && rb ? strcmp(ra, rb) == 0 : strcmp(a, b) == 0;
  free(ra);
  free(rb);
  return same;
}

/* A new file for path: created exclusively (mkstemp) in its directory
 * under a short random name (so a target name near NAME_MAX still has
 * room), with the given mode.  Returns the fd and *tmp (malloc()ed), or
 * -1 with rep set. */
int mrti_out_temp(const char *path, const char *what, mode_t mode,
                  char **tmp, mrt_report *rep) {
  char *dir = dir_of(path);
  size_t n = dir ? strlen(dir) + 32 : 0;
  *tmp = dir ? malloc(n) : NULL;
  if (!*tmp) {
    free(dir);
    mrti_set_rep(rep, MRT_ENOMEM, "out of memory writing '%s'", path);
    return -1;
  }
  snprintf(*tmp, n, "%s/.memrt-XXXXXX", dir);
  free(dir);
  int fd = mkstemp(*tmp);
  if (fd < 0) {
    mrti_set_rep(rep, MRT_EIO, "cannot create the %s file '%s' (temporary %s): %s",
            what, path, *tmp, strerror(errno));
    free(*tmp);
    *tmp = NULL;
    return -1;
  }
  if (fchmod(fd, mode) != 0) {
    mrti_set_rep(rep, MRT_EIO, "cannot set the permissions of '%s': %s", *tmp,
            strerror(errno));
    close(fd);
    unlink(*tmp);
    free(*tmp);
    *tmp = NULL;
    return -1;
  }
  return fd;
}

char *mrti_out_name(const char *path, uint64_t key) {
  static const char abc[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
  char *dir = dir_of(path);
  size_t n = dir ? strlen(dir) + 32 : 0;
  char *name = dir ? malloc(n) : NULL;
  if (name) {
    /* six characters from the key, mixed (splitmix64's finaliser) */
    uint64_t x = key + 0x9e3779b97f4a7c15u;
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9u;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebu;
    x ^= x >> 31;
    char r[7];
    for (int i = 0; i < 6; i++, x /= 62)
      r[i] = abc[x % 62];
    r[6] = 0;
    snprintf(name, n, "%s/.memrt-%s", dir, r);
  }
  free(dir);
  return name;
}

uint64_t mrti_out_name_key(void) {
  /* random bits, as mkstemp's names (no predictable temporary name,
   * docs/runtime.md); the clock and the process id if there are none */
  uint64_t key = 0;
  if (getrandom(&key, sizeof key, GRND_NONBLOCK) == (ssize_t)sizeof key)
    return key;
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return (uint64_t)ts.tv_sec * 1000000007u + (uint64_t)ts.tv_nsec +
         ((uint64_t)getpid() << 40);
}

/* Rename tmp over path, after checking once more that path is still
 * something we may replace (it may have changed during a long run). */
int mrti_out_exchange(const char *a, const char *b) {
#if defined(__linux__) && defined(RENAME_EXCHANGE)
  return renameat2(AT_FDCWD, a, AT_FDCWD, b, RENAME_EXCHANGE);
#else
  (void)a;
  (void)b;
  errno = ENOSYS;
  return -1;
#endif
}

int mrti_out_commit(const char *tmp, const char *path, const char *what,
                    mrt_report *rep) {
  mode_t mode;
  if (mrti_out_target(path, what, &mode, rep) < 0)
    return -1;
  /* path exists: exchange the names and drop the old file (where the
   * system cannot exchange, or path does not exist, a rename) */
  if (mrti_out_exchange(tmp, path) == 0) {
    unlink(tmp);
    return 0;
  }
  if (rename(tmp, path) != 0) {
    mrti_set_rep(rep, MRT_EIO, "cannot rename '%s' to '%s': %s", tmp, path,
            strerror(errno));
    return -1;
  }
  return 0;
}

/* HDF5 link names must not contain '/' and must not be "." or empty. */
int mrti_bad_link_name(const char *s) {
  return !s || !*s || strchr(s, '/') || strcmp(s, ".") == 0;
}
