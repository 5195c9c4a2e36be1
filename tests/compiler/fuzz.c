/*
 * fuzz.c -- the front end (parse + check) on many mutated specs in one
 * process, with a fixed seed so a failure is reproducible by its number.
 *
 *   memc_fuzz [-n COUNT] [-s SEED] [-v] [-c N] SPEC...
 *
 * (-c N crashes on purpose at input N, to show that a crash fails the run.)
 *
 * Mutations of the given specs: byte flips, deletions, insertions of
 * tokens of the language, swaps of two tokens, duplicated and dropped
 * lines, and splices of two specs.  A run passes if nothing crashes (the
 * ASan build turns any memory error into a crash) and the front end's
 * answers are consistent: a Model exactly when there were no errors, and
 * every Model satisfies the counting rule n*m + nu = n_cond.
 *
 * Every input gets a fresh compiler context (Memc: its arena, the DAG, the
 * memos and the diagnostics; the compiler has no other state), and its
 * arena is released after it.  Inputs run in forked batches, so a crash
 * fails its batch and the run, and the summary is still printed.
 */
#define _POSIX_C_SOURCE 200809L
#include "ast.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

typedef struct Rng {
  uint64_t s;
} Rng;

static uint64_t rnd(Rng *r) { /* xorshift64* */
  r->s ^= r->s >> 12;
  r->s ^= r->s << 25;
  r->s ^= r->s >> 27;
  return r->s * 2685821657736338717ull;
}

static size_t below(Rng *r, size_t n) { return n ? rnd(r) % n : 0; }

typedef struct Buf {
  char *p;
  size_t len, cap;
} Buf;

static void buf_put(Buf *b, const char *s, size_t n) {
  if (b->len + n + 1 > b->cap) {
    size_t cap = 2 * (b->len + n + 1);
    char *p = malloc(cap);
    if (!p) {
      fprintf(stderr, "memc_fuzz: out of memory\n");
      exit(2);
    }
    if (b->len)
      memcpy(p, b->p, b->len);
    free(b->p);
    b->p = p;
    b->cap = cap;
  }
  memcpy(b->p + b->len, s, n);
  b->len += n;
  b->p[b->len] = '\0';
}

static const char *const tokens[] = {
    "problem", "param", "unknown", "indep", "state", "let", "phase", "in",
    "length", "nodes", "cluster", "at", "start", "end", "interface",
    "continuous", "except", "guess", "output", "sweep", "from", "to",
    "steps", "solver", "x", "y", "psi", "h", "l", "lam", "alpha", "kappa",
    "neck", "tube", "patch", "neck.end", "tube.start", "x'", "h'", "c'",
    "(", ")", "[", "]", "[nm]", "\"doc\"", "\"", ",", ":", "=", "|", "'",
    "+", "-", "*", "/", "^", "0", "1e-4", "0/0", "/ 0", "1e308", "2.5e",
    ".", "sin(", "step(", "window(", "integral(", "min(", "max(", "deriv(",
    "pow(", "atan2(", "pi", "\n", " ", "#", "\t", "\xff", "", "x(neck.end)",
    "rtol", "max_nodes", "let c = c'", "let a = b\nlet b = a",
    "in tube: x' = 0", "guess in neck: x = 1", "at neck.start: x = 0",
    "interface neck|tube: continuous except psi", "output q = max(x, neck)",
};
enum { N_TOKENS = sizeof tokens / sizeof tokens[0] };

/* Token boundaries: runs of non-space characters. */
static size_t next_token(const char *s, size_t len, size_t *from) {
  size_t i = *from;
  while (i < len && (s[i] == ' ' || s[i] == '\n' || s[i] == '\t'))
    i++;
  size_t start = i;
  while (i < len && !(s[i] == ' ' || s[i] == '\n' || s[i] == '\t'))
    i++;
  *from = i;
  return start;
}

static void line_span(const char *s, size_t len, size_t at, size_t *a,
                      size_t *b) {
  size_t i = at < len ? at : len;
  while (i > 0 && s[i - 1] != '\n')
    i--;
  size_t j = at < len ? at : len;
  while (j < len && s[j] != '\n')
    j++;
  if (j < len)
    j++;
  *a = i;
  *b = j;
}

static void mutate_once(Rng *r, Buf *b, const Buf *other) {
  Buf out = {0};
  size_t len = b->len, at = below(r, len + 1);
  switch (below(r, 9)) {
  case 0: /* flip a byte */
    if (len) {
      b->p[below(r, len)] ^= (char)(1u << below(r, 8));
      return;
    }
    break;
  case 1: { /* delete a run */
    size_t n = 1 + below(r, 8);
    if (at + n > len)
      n = len - at;
    buf_put(&out, b->p, at);
    buf_put(&out, b->p + at + n, len - at - n);
    break;
  }
  case 2: { /* insert a token */
    const char *t = tokens[below(r, N_TOKENS)];
    buf_put(&out, b->p, at);
    buf_put(&out, " ", 1);
    buf_put(&out, t, strlen(t));
    buf_put(&out, " ", 1);
    buf_put(&out, b->p + at, len - at);
    break;
  }
  case 3: { /* replace a token */
    size_t from = at;
    size_t s0 = next_token(b->p, len, &from);
    const char *t = tokens[below(r, N_TOKENS)];
    buf_put(&out, b->p, s0);
    buf_put(&out, t, strlen(t));
    buf_put(&out, b->p + from, len - from);
    break;
  }
  case 4: { /* swap two tokens */
    size_t f1 = below(r, len + 1), f2 = below(r, len + 1);
    if (f1 > f2) {
      size_t t = f1;
      f1 = f2;
      f2 = t;
    }
    size_t a0 = next_token(b->p, len, &f1), a1 = f1;
    if (f2 < a1)
      f2 = a1;
    size_t b0 = next_token(b->p, len, &f2), b1 = f2;
    buf_put(&out, b->p, a0);
    buf_put(&out, b->p + b0, b1 - b0);
    buf_put(&out, b->p + a1, b0 - a1);
    buf_put(&out, b->p + a0, a1 - a0);
    buf_put(&out, b->p + b1, len - b1);
    break;
  }
  case 5: { /* duplicate a line, somewhere */
    size_t a, e;
    line_span(b->p, len, at, &a, &e);
    size_t to = below(r, len + 1);
    line_span(b->p, len, to, &to, &to);
    buf_put(&out, b->p, to);
    buf_put(&out, b->p + a, e - a);
    if (e == a || b->p[e - 1] != '\n')
      buf_put(&out, "\n", 1);
    buf_put(&out, b->p + to, len - to);
    break;
  }
  case 6: { /* drop a line */
    size_t a, e;
    line_span(b->p, len, at, &a, &e);
    buf_put(&out, b->p, a);
    buf_put(&out, b->p + e, len - e);
    break;
  }
  case 7: { /* splice in a line of another spec */
    size_t a, e;
    line_span(other->p, other->len, below(r, other->len + 1), &a, &e);
    size_t to = below(r, len + 1);
    line_span(b->p, len, to, &to, &to);
    buf_put(&out, b->p, to);
    buf_put(&out, other->p + a, e - a);
    buf_put(&out, "\n", 1);
    buf_put(&out, b->p + to, len - to);
    break;
  }
  default: /* truncate */
    buf_put(&out, b->p, at);
    break;
  }
  free(b->p);
  if (!out.p)
    buf_put(&out, "", 0);
  *b = out;
}

static Buf read_file(const char *path) {
  Buf b = {0};
  FILE *fp = fopen(path, "rb");
  if (!fp) {
    fprintf(stderr, "memc_fuzz: cannot open %s\n", path);
    exit(2);
  }
  char tmp[4096];
  size_t n;
  while ((n = fread(tmp, 1, sizeof tmp, fp)) > 0)
    buf_put(&b, tmp, n);
  fclose(fp);
  if (!b.p)
    buf_put(&b, "", 0);
  return b;
}

static int stats_models, stats_parsed;
static FILE *devnull; /* the dumps run too, for their memory safety */
static long crash_at = -1; /* -c N: crash on input N (tests the harness) */

/* One input in cc; returns 0 if the front end's answers are consistent. */
static int check_one(Memc *cc, const Source *src, int index, bool verbose) {
  diag_set_output(cc, verbose ? stderr : NULL);
  Ast *ast = parse_file(cc, src);
  Model *m = NULL;
  if (ast) {
    stats_parsed++;
    dump_ast(devnull, ast);
    m = check_spec(cc, ast, src);
    if (m)
      dump_model(devnull, m);
  }
  if (!ast && diag_errors(cc) == 0) {
    fprintf(stderr, "input %d: parse failed without an error\n", index);
    return 1;
  }
  if (ast && !m && diag_errors(cc) == 0) {
    fprintf(stderr, "input %d: check failed without an error\n", index);
    return 1;
  }
  if (m) {
    stats_models++;
    if (diag_errors(cc) != 0 ||
        m->n_cond != m->n_state * m->n_phase + m->n_unknown) {
      fprintf(stderr, "input %d: inconsistent model\n", index);
      return 1;
    }
  }
  return 0;
}

/* One input with a fresh compiler context, its arena released after. */
static int run_one(const Buf *in, int index, bool verbose) {
  if (index == crash_at)
    abort();
  Source src = {"fuzz.mem", in->p, in->len};
  Memc cc;
  memc_init(&cc, &src);
  int rc = check_one(&cc, &src, index, verbose);
  arena_release(&cc.arena);
  return rc;
}

int main(int argc, char **argv) {
  long count = 10000;
  uint64_t seed = 20261213;
  bool verbose = false;
  int first = 1;
  while (first < argc && argv[first][0] == '-') {
    if (!strcmp(argv[first], "-n") && first + 1 < argc)
      count = strtol(argv[++first], NULL, 10);
    else if (!strcmp(argv[first], "-s") && first + 1 < argc)
      seed = strtoull(argv[++first], NULL, 10);
    else if (!strcmp(argv[first], "-c") && first + 1 < argc)
      crash_at = strtol(argv[++first], NULL, 10);
    else if (!strcmp(argv[first], "-v"))
      verbose = true;
    else {
      fprintf(stderr, "usage: memc_fuzz [-n COUNT] [-s SEED] [-v] [-c N] SPEC...\n");
      return 2;
    }
    first++;
  }
  devnull = fopen("/dev/null", "w");
  if (!devnull) {
    perror("/dev/null");
    return 2;
  }
  int n_corpus = argc - first;
  if (n_corpus < 1) {
    fprintf(stderr, "memc_fuzz: no specs given\n");
    return 2;
  }
  Buf *corpus = calloc((size_t)n_corpus, sizeof *corpus);
  if (!corpus)
    return 2;
  for (int i = 0; i < n_corpus; i++)
    corpus[i] = read_file(argv[first + i]);

  /* the unmutated corpus must check without crashing too; specs that
   * check cleanly are picked four times as often, so more mutants get
   * past the parser into the checker */
  int *pick = calloc((size_t)n_corpus * 4, sizeof *pick), n_pick = 0;
  if (!pick)
    return 2;
  for (int i = 0; i < n_corpus; i++) {
    Source src = {argv[first + i], corpus[i].p, corpus[i].len};
    Memc cc_, *cc = &cc_;
    memc_init(cc, &src);
    diag_set_output(cc, NULL);
    Ast *ast = parse_file(cc, &src);
    bool ok = ast && check_spec(cc, ast, &src) && diag_errors(cc) == 0;
    arena_release(&cc->arena);
    for (int w = 0; w < (ok ? 4 : 1); w++)
      pick[n_pick++] = i;
  }
  enum { BATCH = 500 };
  int failures = 0;
  Rng r = {seed ? seed : 1};
  for (long base = 0; base < count; base += BATCH) {
    long end = base + BATCH < count ? base + BATCH : count;
    /* inputs are generated in the parent so the sequence does not depend
     * on batching */
    Buf *inputs = calloc((size_t)(end - base), sizeof *inputs);
    if (!inputs)
      return 2;
    for (long i = base; i < end; i++) {
      Buf b = {0};
      const Buf *src = &corpus[pick[below(&r, (size_t)n_pick)]];
      buf_put(&b, src->p, src->len);
      int rounds = below(&r, 2) ? 1 : 2 + (int)below(&r, 3);
      for (int k = 0; k < rounds; k++)
        mutate_once(&r, &b, &corpus[below(&r, (size_t)n_corpus)]);
      inputs[i - base] = b;
    }
    {
      fflush(stdout);
      fflush(stderr);
      int fds[2];
      if (pipe(fds) < 0) {
        perror("pipe");
        return 2;
      }
      pid_t pid = fork();
      if (pid < 0) {
        perror("fork");
        return 2;
      }
      if (pid == 0) {
        int f = 0;
        stats_parsed = stats_models = 0; /* the parent's sums are copied */
        close(fds[0]);
        for (long i = base; i < end; i++)
          f += run_one(&inputs[i - base], (int)i, verbose);
        int counts[2] = {stats_parsed, stats_models};
        if (write(fds[1], counts, sizeof counts) != (ssize_t)sizeof counts)
          f++;
        close(fds[1]);
        for (long i = base; i < end; i++)
          free(inputs[i - base].p);
        free(inputs);
        for (int i = 0; i < n_corpus; i++)
          free(corpus[i].p);
        free(corpus);
        free(pick);
        fclose(devnull);
        _exit(f ? 1 : 0);
      }
      close(fds[1]);
      int counts[2] = {0, 0};
      if (read(fds[0], counts, sizeof counts) == (ssize_t)sizeof counts) {
        stats_parsed += counts[0];
        stats_models += counts[1];
      }
      close(fds[0]);
      int status = 0;
      if (waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) ||
          WEXITSTATUS(status) != 0) {
        fprintf(stderr, "memc_fuzz: batch of inputs %ld..%ld failed "
                "(status %d); rerun with -v to see them\n", base, end - 1,
                status);
        failures++;
      }
    }
    for (long i = base; i < end; i++)
      free(inputs[i - base].p);
    free(inputs);
  }
  for (int i = 0; i < n_corpus; i++)
    free(corpus[i].p);
  free(corpus);
  free(pick);
  fclose(devnull);
  printf("memc_fuzz: %ld inputs from %d specs, seed %llu: %s\n", count,
         n_corpus, (unsigned long long)seed, failures ? "FAILED" : "ok");
  printf("memc_fuzz: %d parsed, %d checked into a model (forked batches of "
         "500, arena freed after every input)\n", stats_parsed, stats_models);
  return failures ? 1 : 0;
}
