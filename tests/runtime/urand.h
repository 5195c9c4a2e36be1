/*
 * urand.h -- tests/runtime: the seeded xorshift64 generator of the
 * randomized unit tests (test_arc.c, test_interval.c), a double in
 * [0, 1) from the state *s (each test seeds its own).
 */
#ifndef MEMRT_TEST_URAND_H
#define MEMRT_TEST_URAND_H

static inline double tu_urand(unsigned long long *s) {
  *s ^= *s << 13;
  *s ^= *s >> 7;
  *s ^= *s << 17;
  return (double)(*s >> 11) / 9007199254740992.0;
}

#endif
