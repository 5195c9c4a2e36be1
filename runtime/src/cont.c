/*
 * cont.c -- pseudo-arclength continuation (work in progress).
 */
#include "mrt_internal.h"

#include <string.h>

const char *mrt_event_name(int kind) {
  switch (kind) {
  case MRT_EV_FOLD: return "fold";
  case MRT_EV_BRANCH: return "branch";
  case MRT_EV_EXTREMUM: return "extremum";
  case MRT_EV_END: return "end";
  default: return "";
  }
}

int mrt_run_continue(const mrt_problem *P, const mrt_options *opt,
                     const double *par, const mrt_continuation *c,
                     int switch_branch, mrt_run *run,
                     mrt_progress_fn progress, void *progress_data) {
  (void)opt, (void)par, (void)c, (void)switch_branch, (void)progress,
      (void)progress_data;
  memset(run, 0, sizeof *run);
  run->P = P;
  run->rep.status = MRT_EINVAL;
  strcpy(run->rep.message, "continuation is not built yet");
  return MRT_EINVAL;
}
