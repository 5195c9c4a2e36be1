/*
 * arena.c -- the compiler's only allocator.
 *
 * A compiler run is short and builds one immutable model, so nothing is
 * freed piecemeal: blocks are carved from big chunks and released together
 * by arena_free_all (at exit, and between inputs in the fuzz test).  Out of
 * memory is fatal for the compiler (unlike the runtime), so callers never
 * check for NULL.
 */
#include "memc.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct Chunk {
  struct Chunk *next;
  size_t used, size;
  max_align_t data[]; /* keeps every block maximally aligned */
} Chunk;

static Chunk *chunks;

enum { CHUNK_MIN = 64 * 1024 };

static void arena_oom(size_t size) {
  fprintf(stderr, "memc: out of memory (allocating %zu bytes)\n", size);
  exit(2);
}

void *arena_alloc(size_t size) {
  size_t a = sizeof(max_align_t);
  size = (size + a - 1) / a * a;
  if (size == 0)
    size = a;
  if (!chunks || chunks->size - chunks->used < size) {
    size_t cap = size > CHUNK_MIN ? size : CHUNK_MIN;
    if (cap > SIZE_MAX - sizeof(Chunk))
      arena_oom(size);
    Chunk *c = malloc(sizeof(Chunk) + cap);
    if (!c)
      arena_oom(size);
    c->next = chunks;
    c->used = 0;
    c->size = cap;
    chunks = c;
  }
  void *p = (char *)chunks->data + chunks->used;
  chunks->used += size;
  memset(p, 0, size);
  return p;
}

char *arena_strndup(const char *s, size_t n) {
  char *p = arena_alloc(n + 1);
  memcpy(p, s, n);
  p[n] = '\0';
  return p;
}

char *arena_strdup(const char *s) { return arena_strndup(s, strlen(s)); }

char *arena_printf(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(NULL, 0, fmt, ap);
  va_end(ap);
  if (n < 0)
    n = 0;
  char *p = arena_alloc((size_t)n + 1);
  va_start(ap, fmt);
  vsnprintf(p, (size_t)n + 1, fmt, ap);
  va_end(ap);
  return p;
}

void arena_free_all(void) {
  while (chunks) {
    Chunk *next = chunks->next;
    free(chunks);
    chunks = next;
  }
}

void vec_push(Vec *v, void *p) {
  if (v->len == v->cap) {
    int cap = v->cap ? 2 * v->cap : 8;
    void **data = arena_alloc((size_t)cap * sizeof *data);
    if (v->len)
      memcpy(data, v->data, (size_t)v->len * sizeof *data);
    v->data = data;
    v->cap = cap;
  }
  v->data[v->len++] = p;
}
