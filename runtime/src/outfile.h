/*
 * outfile.h -- libmemrt internal: safe output files (outfile.c), used by
 * the HDF5 stream (h5out.c), the CSV (textout.c) and the command line
 * (cli.c).  Not part of the ABI (memrt.h).
 *
 * Every result file is written to a temporary created exclusively
 * (mkstemp) in the target's directory, with the target's permissions, and
 * renamed over the target; only regular files (or a new name) are ever
 * replaced: symlinks, devices, FIFOs, directories, files with several hard
 * links and read-only files are refused with a message.
 */
#ifndef MRT_OUTFILE_H
#define MRT_OUTFILE_H

#include "memrt.h"

#include <stdint.h>
#include <sys/types.h> /* mode_t */

/* 0 when `path` may receive the result `what` ("HDF5", "CSV"): it names a
 * regular, writable, singly linked file or nothing, in a writable
 * directory.  Otherwise -1 and rep (MRT_EIO) says why. */
int mrti_out_check(const char *path, const char *what, mrt_report *rep);

/* 1 when a and b name the same file (same inode, or the same resolved
 * name when they do not exist yet). */
int mrti_out_same(const char *a, const char *b);

/* The same check giving *mode, the permissions a new file gets: the old
 * file's, else 0666 & ~umask. */
int mrti_out_target(const char *path, const char *what, mode_t *mode,
                    mrt_report *rep);
/* A new file for path: created exclusively (mkstemp) in its directory
 * under a short random name, with mode.  Returns the fd and *tmp
 * (malloc()ed), or -1 with rep set. */
int mrti_out_temp(const char *path, const char *what, mode_t mode, char **tmp,
                  mrt_report *rep);
/* A name for a new file beside path, in the form of mrti_out_temp's
 * (dir/.memrt-XXXXXX, six characters that depend only on key), not
 * created: the caller creates it exclusively (O_EXCL) and asks again with
 * the next key when the name is taken.  malloc()ed, or NULL (out of
 * memory).  It saves mkstemp's create, close and unlink when the file is
 * created by someone else (HDF5).  mrti_out_name_key: a random key to
 * start from (getrandom; the clock and the process id without it). */
char *mrti_out_name(const char *path, uint64_t key);
uint64_t mrti_out_name_key(void);
/* Exchange the names a and b atomically (both must exist; Linux
 * renameat2 RENAME_EXCHANGE); 0, or -1 with errno set (ENOSYS, EINVAL:
 * not supported here). */
int mrti_out_exchange(const char *a, const char *b);
/* Rename tmp over path after checking path once more; 0 or -1, rep set. */
int mrti_out_commit(const char *tmp, const char *path, const char *what,
                    mrt_report *rep);
/* 1 when s cannot be an HDF5 link name: empty, ".", or with a '/'. */
int mrti_bad_link_name(const char *s);
/* rep (if any) cleared, its status and printf-formatted message set. */
void mrti_set_rep(mrt_report *rep, int status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* The run's swept or continued parameter, or -1 (textout.c). */
int mrti_run_param(const mrt_run *run);

/* The HDF5 file written as the run goes (docs/output.md): begin checks
 * what can fail early (names, path, HDF5's set-up, that a file can be
 * made beside path) and writes nothing; append, when a batch is due,
 * writes every step of run not yet written (the first batch creates the
 * file, with the header, status "running") and puts the flushed file in
 * place at `path`; finish writes the final status, the summary, the
 * stages and events, closes the file and frees the stream (also on
 * error); with no batch written, it writes the whole file in one pass.  Each returns MRT_OK or MRT_EIO/MRT_ENOMEM with rep set;
 * after a failed append, finish still closes the file (whatever was
 * flushed stays readable). */
typedef struct mrti_h5 mrti_h5;
/* Call before any other HDF5 use (mrt_main does): disables HDF5's atexit
 * cleanup, which would crash on the id of a file whose flush failed. */
void mrti_h5_init(void);
mrti_h5 *mrti_h5_begin(const mrt_run *proto, const mrt_options *opt,
                       const char *path, mrt_report *rep);
/* done: the steps run->steps[0 .. done) the progress callback reported
 * final; later ones wait (memrt.h). */
int mrti_h5_append(mrti_h5 *s, const mrt_run *run, int done,
                   mrt_report *rep);
/* The time between batches, H5_INTERVAL (0.25 s) unless set: append
 * writes the waiting steps only when `seconds` have passed since the last
 * write.  For tests (tests/cli/h5stream.c): 0 writes at every append, a
 * huge value only at finish. */
void mrti_h5_set_interval(mrti_h5 *s, double seconds);
/* The key of the new file's hidden name (mrti_out_name; the stream's
 * first file, or the one-pass file, is tried at key, key + 1, ... while
 * the names exist).  For tests: a name taken beforehand must be left
 * alone (tests/cli/h5stream.c). */
void mrti_h5_set_name_key(mrti_h5 *s, uint64_t key);
int mrti_h5_finish(mrti_h5 *s, const mrt_run *run, mrt_report *rep);

#endif
