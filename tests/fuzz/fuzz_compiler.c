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
 * Every input gets a fresh compiler context (Memc), so a fresh arena with
 * its DAG and memos, and the arena is released after the input: nothing
 * is shared between inputs and memory does not grow with their number.
 */
#include "ast.h"
#include "memc.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static FILE *devnull;

/* the whole pipeline on src in cc (src->text in cc's arena) */
static int run_one(Memc *cc, const Source *src);

/* one input with a fresh compiler context; its arena is released after */
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size > 1 << 16) /* specs are small; huge inputs only slow it down */
    return 0;
  if (!devnull)
    devnull = fopen("/dev/null", "w");
  Source src = {"fuzz.mem", NULL, size};
  Memc cc;
  memc_init(&cc, &src);
  src.text = arena_strndup(&cc.arena, (const char *)data, size);
  int rc = run_one(&cc, &src);
  arena_release(&cc.arena);
  return rc;
}

static int run_one(Memc *cc, const Source *src) {
  diag_set_output(cc, NULL);
  Ast *ast = parse_file(cc, src);
  if (!ast) {
    if (diag_errors(cc) == 0)
      abort(); /* parse failed without an error */
    return 0;
  }
  if (diag_errors(cc))
    return 0;
  dump_ast(devnull, ast);
  Model *m = check_spec(cc, ast, src);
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
