/*
 * textout.c -- libmemrt: a run as text, the CSV summary (mrt_write_csv:
 * RFC 4180, one row a converged step, written atomically at the end
 * through a safe output file, outfile.h) and the human table the programs
 * print (mrt_print_table).
 */
#define _XOPEN_SOURCE 700 /* fdopen */
#include "outfile.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char *nz(const char *s) { return s ? s : ""; }

int mrti_run_param(const mrt_run *run) {
  int sp = run->is_cont ? run->cont.param : run->sweep.param;
  return sp >= 0 && sp < run->P->n_param ? sp : -1;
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
  int sp = mrti_run_param(run);
  if (sp >= 0)
    csv_head(fp, P->params[sp].name, P->params[sp].unit);
  else
    fputs("step", fp);
  for (int o = 0; o < P->n_output; o++) {
    fputc(',', fp);
    csv_head(fp, P->outputs[o].n.name, P->outputs[o].n.unit);
  }
  if (run->is_cont)
    fputs(",branch,event", fp);
  fputc('\n', fp);
  for (int i = 0; i < run->n_steps; i++) {
    const mrt_step *s = &run->steps[i];
    if (sp >= 0)
      fprintf(fp, "%.10g", s->value);
    else
      fprintf(fp, "%d", i);
    for (int o = 0; o < P->n_output; o++)
      fprintf(fp, ",%.10g", s->sol.out ? s->sol.out[o] : NAN);
    if (run->is_cont)
      fprintf(fp, ",%d,%s", s->branch, mrt_event_name(s->event));
    fputc('\n', fp);
  }
}

int mrt_write_csv(const mrt_run *run, const char *path, mrt_report *rep) {
  if (!run || !run->P || !path || !*path) {
    mrti_set_rep(rep, MRT_EIO, "mrt_write_csv: no run or no path given");
    return MRT_EIO;
  }
  if (strcmp(path, "-") == 0) {
    csv_body(run, stdout);
    if (fflush(stdout) != 0 || ferror(stdout)) {
      mrti_set_rep(rep, MRT_EIO, "writing CSV to standard output failed: %s",
              strerror(errno));
      return MRT_EIO;
    }
    mrti_set_rep(rep, MRT_OK, "wrote CSV to standard output");
    return MRT_OK;
  }
  mode_t mode;
  char *tmp = NULL;
  if (mrti_out_target(path, "CSV", &mode, rep) < 0)
    return rep ? rep->status : MRT_EIO;
  int fd = mrti_out_temp(path, "CSV", mode, &tmp, rep);
  if (fd < 0)
    return rep ? rep->status : MRT_EIO;
  int st = MRT_OK;
  FILE *fp = fdopen(fd, "w");
  if (!fp) {
    mrti_set_rep(rep, MRT_EIO, "cannot create CSV file '%s': %s", tmp,
            strerror(errno));
    close(fd);
    unlink(tmp);
    free(tmp);
    return MRT_EIO;
  }
  csv_body(run, fp);
  int bad = ferror(fp) || fflush(fp) != 0;
  int e = errno;
  if (fclose(fp) != 0 || bad) {
    mrti_set_rep(rep, MRT_EIO, "writing CSV file '%s' failed: %s", path,
            strerror(bad ? e : errno));
    st = MRT_EIO;
  } else if (mrti_out_commit(tmp, path, "CSV", rep) < 0) {
    st = MRT_EIO;
  }
  if (st != MRT_OK)
    unlink(tmp);
  else
    mrti_set_rep(rep, MRT_OK, "wrote %s", path);
  free(tmp);
  return st;
}

/* ---------------------------------------------------------- the table */

static int maxi(int a, int b) { return a > b ? a : b; }

void mrt_print_table(const mrt_run *run, FILE *fp) {
  if (!run || !run->P || !fp)
    return;
  const mrt_problem *P = run->P;
  int sp = mrti_run_param(run);
  const char *vname = sp >= 0 ? nz(P->params[sp].name) : "value";
  /* %.6g needs at most 13 characters ("-1.23457e+100"). */
  int wv = maxi(13, (int)strlen(vname));
  fprintf(fp, "%6s  %*s", "step", wv, vname);
  for (int o = 0; o < P->n_output; o++)
    fprintf(fp, "  %*s", maxi(13, (int)strlen(nz(P->outputs[o].n.name))),
            nz(P->outputs[o].n.name));
  fprintf(fp, "  %7s  %6s%s\n", "nodes", "newton",
          run->is_cont ? "  branch  event" : "");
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
    fprintf(fp, "  %7d  %6d", s->sol.stats.nodes, s->sol.stats.newton_iters);
    if (run->is_cont)
      fprintf(fp, "  %6d  %s", s->branch, mrt_event_name(s->event));
    fputc('\n', fp);
  }
  if (run->rep.status != MRT_OK)
    fprintf(fp, "stopped (%s): %s\n", mrt_status_name(run->rep.status),
            run->rep.message);
}
