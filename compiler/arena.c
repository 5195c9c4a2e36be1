/*
 * arena.c -- the compiler's only allocator.
 *
 * A compilation is short and builds one immutable model, so nothing is
 * freed piecemeal: blocks are carved from big chunks and released together
 * by arena_release.  An Arena is a value its owner passes explicitly (the
 * compiler context Memc owns one per compilation, memc.h): main.c releases
 * it at exit, and the harnesses give every input a fresh arena and release
 * it after, so inputs share nothing.  There is no allocator state outside
 * the Arena.  Out of memory is fatal for the compiler (unlike the
 * runtime), so callers never check for NULL.
 */
#include "memc.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

struct ArenaChunk {
  ArenaChunk *next;
  size_t used, size;
  max_align_t data[]; /* keeps every block maximally aligned */
};

enum { CHUNK_MIN = 64 * 1024 };

static void arena_oom(size_t size) {
  fprintf(stderr, "memc: out of memory (allocating %zu bytes)\n", size);
  exit(2);
}

void *arena_alloc(Arena *A, size_t size) {
  size_t a = sizeof(max_align_t);
  size = (size + a - 1) / a * a;
  if (size == 0)
    size = a;
  ArenaChunk *c = A->chunks;
  if (!c || c->size - c->used < size) {
    size_t cap = size > CHUNK_MIN ? size : CHUNK_MIN;
    if (cap > SIZE_MAX - sizeof(ArenaChunk))
      arena_oom(size);
    c = malloc(sizeof(ArenaChunk) + cap);
    if (!c)
      arena_oom(size);
    c->next = A->chunks;
    c->used = 0;
    c->size = cap;
    A->chunks = c;
  }
  void *p = (char *)c->data + c->used;
  c->used += size;
  memset(p, 0, size);
  return p;
}

char *arena_strndup(Arena *A, const char *s, size_t n) {
  char *p = arena_alloc(A, n + 1);
  memcpy(p, s, n);
  p[n] = '\0';
  return p;
}

char *arena_strdup(Arena *A, const char *s) {
  return arena_strndup(A, s, strlen(s));
}

char *arena_printf(Arena *A, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(NULL, 0, fmt, ap);
  va_end(ap);
  if (n < 0)
    n = 0;
  char *p = arena_alloc(A, (size_t)n + 1);
  va_start(ap, fmt);
  vsnprintf(p, (size_t)n + 1, fmt, ap);
  va_end(ap);
  return p;
}

void arena_release(Arena *A) {
  while (A->chunks) {
    ArenaChunk *next = A->chunks->next;
    free(A->chunks);
    A->chunks = next;
  }
}

void vec_push(Arena *A, Vec *v, void *p) {
  if (v->len == v->cap) {
    int cap = v->cap ? 2 * v->cap : 8;
    void **data = arena_alloc(A, (size_t)cap * sizeof *data);
    if (v->len)
      memcpy(data, v->data, (size_t)v->len * sizeof *data);
    v->data = data;
    v->cap = cap;
  }
  v->data[v->len++] = p;
}
