/*
 * outfile.h -- libmemrt internal: safe output files (h5out.c) for the
 * command line (cli.c).  Not part of the ABI (memrt.h).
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

/* 0 when `path` may receive the result `what` ("HDF5", "CSV"): it names a
 * regular, writable, singly linked file or nothing, in a writable
 * directory.  Otherwise -1 and rep (MRT_EIO) says why. */
int mrti_out_check(const char *path, const char *what, mrt_report *rep);

/* 1 when a and b name the same file (same inode, or the same resolved
 * name when they do not exist yet). */
int mrti_out_same(const char *a, const char *b);

/* The HDF5 file written as the run goes (docs/output.md): begin writes
 * everything known before the solve (status "running") and puts the file
 * in place at `path`; append writes every step of run not yet written and
 * flushes the file; finish writes the final status, the summary, the
 * stages and events, closes the file and frees the stream (also on
 * error).  Each returns MRT_OK or MRT_EIO/MRT_ENOMEM with rep set;
 * after a failed append, finish still closes the file (whatever was
 * flushed stays readable). */
typedef struct mrti_h5 mrti_h5;
/* Call before any other HDF5 use (mrt_main does): disables HDF5's atexit
 * cleanup, which would crash on the id of a file whose flush failed. */
void mrti_h5_init(void);
mrti_h5 *mrti_h5_begin(const mrt_run *proto, const mrt_options *opt,
                       const char *path, mrt_report *rep);
int mrti_h5_append(mrti_h5 *s, const mrt_run *run, mrt_report *rep);
int mrti_h5_finish(mrti_h5 *s, const mrt_run *run, mrt_report *rep);

#endif
