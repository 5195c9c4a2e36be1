/*
 * fuzz_compiler.c -- libFuzzer harness over the whole memc pipeline:
 * parse -> check -> differentiate -> simplify -> CSE -> emit (and the
 * dumps of each stage), on one spec per input.  Built by tests/fuzz
 * (MEMC_FUZZ=ON, clang); run by tests/fuzz/run.sh (README.md there).
 *
 * A finding is a crash, a sanitizer report, a timeout or an inconsistent
 * answer (a Model although errors were reported, a NULL result without an
 * error, a Model breaking the counting rule n*m + nu = n_cond).
 *
 * The arena is not freed between inputs: the DAG's hash-consing table and
 * the differentiator's scratch arrays live in it and have no reset, so
 * freeing would leave them dangling.  Memory therefore grows slowly with
 * the number of inputs; run.sh uses -fork so each job starts afresh.
 */
#include "ast.h"
#include "memc.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static FILE *devnull;

/* one input with a fresh compiler context; the arena is freed after it */
static int run_one(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  int rc = run_one(data, size);
  arena_free_all();
  return rc;
}

static int run_one(const uint8_t *data, size_t size) {
  if (size > 1 << 16) /* specs are small; huge inputs only slow it down */
    return 0;
  if (!devnull)
    devnull = fopen("/dev/null", "w");
  char *text = arena_strndup((const char *)data, size);
  Source src = {"fuzz.mem", text, size};
  Memc cc_, *cc = &cc_;
  memc_init(cc, &src);
  diag_set_output(cc, NULL);
  Ast *ast = parse_file(cc, &src);
  if (!ast) {
    if (diag_errors(cc) == 0)
      abort(); /* parse failed without an error */
    return 0;
  }
  if (diag_errors(cc))
    return 0;
  dump_ast(devnull, ast);
  Model *m = check_spec(cc, ast, &src);
  if (!m) {
    if (diag_errors(cc) == 0)
      abort(); /* check failed without an error */
    return 0;
  }
  if (diag_errors(cc))
    return 0;
  if (m->n_cond != m->n_state * m->n_phase + m->n_unknown)
    abort(); /* inconsistent model */
  dump_model(devnull, m);
  Derivs *d = diff_model(cc, m);
  simp_model(cc, m, d);
  diff_dump(devnull, m, d);
  CseModel *cm = cse_model(cc, m, d);
  cse_dump(devnull, cm);
  Emitted *c = emit_c(cc, m, cm);
  if (!c || !c->c_source)
    abort(); /* a checked model must emit */
  return 0;
}
