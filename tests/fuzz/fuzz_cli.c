/*
 * fuzz_cli.c -- libFuzzer harness over the runtime's command line
 * (mrt_main: parsing, validation, the output path checks, the writers)
 * with the closed-form test problem of tests/cli/linprob.c.  An input is
 * an argument list, one argument per line.
 *
 * Runs in a private scratch directory (emptied after every input), with
 * stdout and stderr sent to /dev/null by run.sh (-close_fd_mask=3).
 * Inputs that would only be slow or leave the scratch directory are
 * skipped: an argument with '/', or a sweep/continuation of more than 40
 * steps.  A finding is a crash, a sanitizer report, a timeout, or an exit
 * status other than 0, 1 and 2.
 */
#define _XOPEN_SOURCE 700 /* mkdtemp */
#define main lin_program_main
#include "../cli/linprob.c"
#undef main

#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

int lin_program_main(int argc, char **argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void empty_dir(void) {
  DIR *d = opendir(".");
  if (!d)
    return;
  struct dirent *e;
  while ((e = readdir(d)))
    if (strcmp(e->d_name, ".") && strcmp(e->d_name, ".."))
      unlink(e->d_name);
  closedir(d);
}

/* The number of intervals N of a "--sweep P=A:B:N" value, or 0. */
static long sweep_n(const char *a) {
  const char *c = strrchr(a, ':');
  return c ? strtol(c + 1, NULL, 10) : 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  static int ready;
  if (!ready) {
    char tmpl[] = "/tmp/memrt-fuzz-cli-XXXXXX";
    if (!mkdtemp(tmpl) || chdir(tmpl) != 0)
      abort();
    ready = 1;
  }
  if (size > 4096)
    return 0;
  char *buf = malloc(size + 1);
  if (!buf)
    return 0;
  memcpy(buf, data, size);
  buf[size] = 0;
  char *argv[34] = {"lin"};
  int argc = 1;
  for (char *s = buf, *nl; s && argc < 33; s = nl ? nl + 1 : NULL) {
    nl = strchr(s, '\n');
    if (nl)
      *nl = 0;
    argv[argc++] = s;
  }
  argv[argc] = NULL;
  int skip = 0;
  for (int i = 1; i < argc; i++) {
    if (strchr(argv[i], '/'))
      skip = 1;
    if (strchr(argv[i], '=') && sweep_n(argv[i]) > 40)
      skip = 1;
  }
  if (!skip) {
    int rc = lin_program_main(argc, argv);
    if (rc != 0 && rc != 1 && rc != 2)
      abort();
    empty_dir();
  }
  free(buf);
  return 0;
}
