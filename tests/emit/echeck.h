/*
 * echeck.h -- the assertion of tests/emit's C tests (test_passes.c,
 * test_step.c): CHECK(cond, fmt, ...) counts a check and, when cond is
 * false, a failure, printed as file:line with the message.  Each test
 * reports `checks` and `fails` at the end and fails when fails > 0.
 * Header-only, one test program each.
 */
#ifndef ECHECK_H
#define ECHECK_H

#include <stdio.h>

static int fails, checks;

#define CHECK(cond, ...)                                                     \
  do {                                                                       \
    checks++;                                                                \
    if (!(cond)) {                                                           \
      fails++;                                                               \
      fprintf(stderr, "%s:%d: FAIL: ", __FILE__, __LINE__);                  \
      fprintf(stderr, __VA_ARGS__);                                          \
      fputc('\n', stderr);                                                   \
    }                                                                        \
  } while (0)

#endif /* ECHECK_H */
