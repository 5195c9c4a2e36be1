/*
 * main.c -- the memc driver.  main() is the list of passes:
 *
 *   parse -> check -> differentiate -> simplify -> CSE -> emit -> cc
 *
 * Every pass gets the one compiler context (Memc, memc.h) explicitly, and
 * with it the compilation's arena: main creates the context and releases
 * the arena at exit.  --dump=STAGE prints the result of one pass and
 * stops, so every intermediate form can be inspected (and tested) on its
 * own.  The generated C is compiled with the system C compiler ($CC, else
 * cc) with the project's warning flags and -Werror: a warning in generated
 * code is a compiler bug.  The runtime (memrt.h, libmemrt.a) comes from
 * the build tree when memc runs from there, else from the install prefix,
 * which is dirname(dirname(/proc/self/exe)).
 */
#define _XOPEN_SOURCE 700 /* realpath, mkdtemp */
#include "memc.h"
#include "ast.h" /* the scanner's interface, for --dump=tokens */
#include "shell.h" /* the shell front end (issue 12): shell_compile */
#include "memc_config.h"

#include <errno.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

typedef enum DumpStage {
  ST_NONE, ST_TOKENS, ST_AST, ST_MODEL, ST_DIFF, ST_DERIV, ST_CSE, ST_C,
  ST__COUNT
} DumpStage;

static const char *const stage_names[ST__COUNT] = {
    [ST_NONE] = "", [ST_TOKENS] = "tokens", [ST_AST] = "ast", [ST_MODEL] = "model",
    [ST_DIFF] = "diff", [ST_DERIV] = "deriv", [ST_CSE] = "cse", [ST_C] = "c",
};

typedef struct Opts {
  const char *spec;
  const char *exe;    /* -o */
  const char *emit_c; /* --emit-c */
  DumpStage dump;
} Opts;

static void usage(FILE *fp) {
  fputs("usage: memc SPEC.mem [-o NAME] [--emit-c FILE] [--dump=STAGE] "
        "[--help]\n"
        "  -o NAME        write the executable NAME (default: the spec's\n"
        "                 basename, in the current directory)\n"
        "  --emit-c FILE  write the generated C to FILE (- for stdout);\n"
        "                 without -o, stop there\n"
        "  --dump=STAGE   print one stage on stdout and stop; STAGE is\n"
        "                 tokens, ast, model, diff (derivatives before\n"
        "                 simplification), deriv (after), cse or c\n"
        "  --version      print the version\n"
        "  --help         this text\n",
        fp);
}

static int bad_usage(const char *fmt, const char *arg) {
  fputs("memc: error: ", stderr);
  fprintf(stderr, fmt, arg);
  fputs("\n", stderr);
  usage(stderr);
  return 2;
}

/* 0 ok, 1 done (help), 2 usage error */
static int parse_args(int argc, char **argv, Opts *o) {
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
      usage(stdout);
      return 1;
    } else if (!strcmp(a, "--version")) {
      printf("memc %s\n", MEMC_VERSION);
      return 1;
    } else if (!strcmp(a, "-o") || !strcmp(a, "--emit-c")) {
      if (i + 1 >= argc)
        return bad_usage("%s needs an argument", a);
      if (a[1] == 'o')
        o->exe = argv[++i];
      else
        o->emit_c = argv[++i];
    } else if (!strncmp(a, "--dump=", 7) || !strcmp(a, "--dump")) {
      const char *s = a[6] == '=' ? a + 7 : "";
      o->dump = ST_NONE;
      for (int k = 1; k < ST__COUNT; k++)
        if (!strcmp(s, stage_names[k]))
          o->dump = (DumpStage)k;
      if (o->dump == ST_NONE)
        return bad_usage("unknown stage '%s' (valid: tokens, ast, model, "
                         "diff, deriv, cse, c)", s);
    } else if (a[0] == '-' && a[1]) {
      return bad_usage("unknown option '%s' (valid: -o, --emit-c, --dump=, "
                       "--version, --help)", a);
    } else if (o->spec) {
      return bad_usage("more than one spec file ('%s')", a);
    } else {
      o->spec = a;
    }
  }
  if (!o->spec)
    return bad_usage("%s", "no spec file given");
  return 0;
}

static bool read_source(Arena *A, const char *path, Source *src) {
  FILE *fp = fopen(path, "rb");
  if (!fp) {
    fprintf(stderr, "memc: error: cannot open %s: %s\n", path,
            strerror(errno));
    return false;
  }
  size_t cap = 1 << 16, len = 0;
  char *buf = malloc(cap);
  size_t got;
  while (buf && (got = fread(buf + len, 1, cap - len - 1, fp)) > 0) {
    len += got;
    if (cap - len - 1 == 0) {
      char *nb = realloc(buf, cap *= 2);
      if (!nb)
        free(buf);
      buf = nb;
    }
  }
  bool err = ferror(fp);
  fclose(fp);
  if (!buf || err) {
    fprintf(stderr, "memc: error: cannot read %s\n", path);
    free(buf);
    return false;
  }
  src->path = path;
  src->text = arena_strndup(A, buf, len);
  src->len = len;
  free(buf);
  return true;
}

static bool write_file(const char *path, const char *text) {
  FILE *fp = strcmp(path, "-") ? fopen(path, "wb") : stdout;
  if (!fp) {
    fprintf(stderr, "memc: error: cannot write %s: %s\n", path,
            strerror(errno));
    return false;
  }
  bool ok = fputs(text, fp) >= 0;
  ok = (fp == stdout ? fflush(fp) == 0 : fclose(fp) == 0) && ok;
  if (!ok)
    fprintf(stderr, "memc: error: writing %s failed\n", path);
  return ok;
}

/* "specs/tubule.mem" -> "tubule" */
static const char *default_exe(Arena *A, const char *spec) {
  const char *b = strrchr(spec, '/');
  b = b ? b + 1 : spec;
  const char *dot = strrchr(b, '.');
  size_t n = dot && dot != b ? (size_t)(dot - b) : strlen(b);
  return arena_strndup(A, b, n);
}

static char *dir_of(Arena *A, const char *path) {
  const char *s = strrchr(path, '/');
  return s ? arena_strndup(A, path, (size_t)(s - path)) : arena_strdup(A, ".");
}

static bool is_file(const char *path) {
  struct stat st;
  return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

/* a and b name the same file: the same inode when both exist, else the
 * same resolved directory and last component (so "./x", "x" and "$PWD/x"
 * are one file even before it exists). */
static bool same_file(Arena *A, const char *a, const char *b) {
  struct stat sa, sb;
  if (stat(a, &sa) == 0 && stat(b, &sb) == 0)
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  char ra[PATH_MAX], rb[PATH_MAX];
  const char *ba = strrchr(a, '/') ? strrchr(a, '/') + 1 : a;
  const char *bb = strrchr(b, '/') ? strrchr(b, '/') + 1 : b;
  if (!realpath(dir_of(A, a), ra) || !realpath(dir_of(A, b), rb))
    return !strcmp(a, b);
  return !strcmp(ra, rb) && !strcmp(ba, bb);
}

/* The outputs must not clobber the spec or each other; an existing
 * executable target must be a regular file.  Checked before anything is
 * written, so a mistake costs nothing. */
static bool check_outputs(Arena *A, const Opts *o, const char *exe) {
  if (o->emit_c && strcmp(o->emit_c, "-") != 0 &&
      same_file(A, o->emit_c, o->spec)) {
    fprintf(stderr, "memc: error: --emit-c %s would overwrite the spec %s; "
            "give another file name\n", o->emit_c, o->spec);
    return false;
  }
  if (!exe)
    return true;
  if (same_file(A, exe, o->spec)) {
    fprintf(stderr, "memc: error: the executable %s would overwrite the "
            "spec %s; give -o NAME%s\n", exe, o->spec,
            o->exe ? "" : " (the default name is the spec's name without "
                          "its .mem extension)");
    return false;
  }
  if (o->emit_c && strcmp(o->emit_c, "-") != 0 &&
      same_file(A, exe, o->emit_c)) {
    fprintf(stderr, "memc: error: -o %s and --emit-c %s are the same file; "
            "give two names\n", exe, o->emit_c);
    return false;
  }
  struct stat st;
  if (lstat(exe, &st) == 0 && !S_ISREG(st.st_mode)) {
    fprintf(stderr, "memc: error: cannot write the executable %s: it is %s; "
            "give -o NAME for a new or regular file\n", exe,
            S_ISDIR(st.st_mode)   ? "a directory"
            : S_ISLNK(st.st_mode) ? "a symbolic link"
                                  : "not a regular file");
    return false;
  }
  return true;
}

static bool same_dir(const char *a, const char *b) {
  char ra[PATH_MAX], rb[PATH_MAX];
  return realpath(a, ra) && realpath(b, rb) && !strcmp(ra, rb);
}

/* Where memrt.h and libmemrt.a are: this build tree, or the prefix. */
static bool find_runtime(Arena *A, const char **inc, const char **lib) {
  char exe[PATH_MAX];
  ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n <= 0) {
    fprintf(stderr, "memc: error: cannot locate myself via /proc/self/exe\n");
    return false;
  }
  exe[n] = 0;
  char *bindir = dir_of(A, exe);
  if (same_dir(bindir, MEMC_BUILD_EXE_DIR) && is_file(MEMC_BUILD_RT_LIB)) {
    *inc = MEMC_BUILD_RT_INCLUDE;
    *lib = MEMC_BUILD_RT_LIB;
    return true;
  }
  char *prefix = dir_of(A, bindir);
  *inc = arena_printf(A, "%s/%s", prefix, MEMC_INSTALL_INCLUDEDIR);
  *lib = arena_printf(A, "%s/%s/%s", prefix, MEMC_INSTALL_LIBDIR,
                      MEMC_RT_LIB_NAME);
  char *hdr = arena_printf(A, "%s/memrt.h", *inc);
  if (!is_file(hdr) || !is_file(arena_printf(A, "%s/memrt_abi.h", *inc)) ||
      !is_file(*lib)) {
    fprintf(stderr,
            "memc: error: runtime not found (looked for %s and %s; memc "
            "must run from its build tree or an installed prefix)\n",
            hdr, *lib);
    return false;
  }
  return true;
}

/* 1 when `prog` is an executable in some directory of $PATH. */
static bool in_path(Arena *A, const char *prog) {
  const char *path = getenv("PATH");
  if (!path || !*path)
    return false;
  char *dirs = arena_strdup(A, path);
  for (char *d = strtok(dirs, ":"); d; d = strtok(NULL, ":"))
    if (*d && access(arena_printf(A, "%s/%s", d, prog), X_OK) == 0)
      return true;
  return false;
}

/* gold links a generated program in about half the time of the default
 * BFD ld (libmemrt and the static HDF5 are most of the link; issue 10,
 * docs/performance.md).  Asked for only of gcc and clang, which know
 * -fuse-ld=gold, and only when ld.gold is installed. */
static bool use_gold(Arena *A, const char *cc_prog) {
  const char *b = strrchr(cc_prog, '/');
  b = b ? b + 1 : cc_prog;
  bool gnu_like = !strcmp(b, "cc") || !strncmp(b, "gcc", 3) ||
                  !strncmp(b, "clang", 5) || strstr(b, "-gcc") != NULL;
  return gnu_like && in_path(A, "ld.gold");
}

int drv_compile(Arena *A, const char *c_path, const char *exe_path) {
  const char *inc, *lib;
  if (!find_runtime(A, &inc, &lib))
    return 1;
  static const char *const extra[] = {MEMC_EXTRA_FLAGS NULL};
  static const char *const libs[] = {MEMC_LINK_LIBS, NULL};
  /* -O1, not -O2: the generated kernels (right-hand sides, Jacobians)
   * are a few percent of a run, and -O2 buys nothing there (measured
   * again with step's logistic form: +0.3 to +0.8% instructions, the
   * same CPU) for a third more compile time (docs/performance.md). */
  static const char *const warn[] = {
      "-std=c11", "-O1", "-pipe", "-Wall", "-Wextra", "-Wshadow",
      "-Wmissing-prototypes",
#ifdef MEMC_CC_WERROR
      "-Werror", /* CI and tests only: a warning in generated code is a bug */
#endif
      NULL};
  Vec av = {0};
  /* $CC may carry arguments ("ccache gcc"): split it on blanks */
  const char *cc = getenv("CC");
  char *ccs = arena_strdup(A, cc && *cc ? cc : "cc");
  for (char *tok = strtok(ccs, " \t"); tok; tok = strtok(NULL, " \t"))
    vec_push(A, &av, tok);
  for (int i = 0; warn[i]; i++)
    vec_push(A, &av, (void *)warn[i]);
  for (int i = 0; extra[i]; i++)
    vec_push(A, &av, (void *)extra[i]);
  vec_push(A, &av, arena_printf(A, "-I%s", inc));
  vec_push(A, &av, (void *)c_path);
  vec_push(A, &av, "-o");
  vec_push(A, &av, (void *)exe_path);
  vec_push(A, &av, (void *)lib);
  for (int i = 0; libs[i]; i++)
    vec_push(A, &av, (void *)libs[i]);
  if (use_gold(A, av.data[0]))
    vec_push(A, &av, "-fuse-ld=gold");
  vec_push(A, &av, NULL);
  char **args = (char **)av.data;
  fflush(NULL);
  pid_t pid = fork();
  if (pid < 0) {
    fprintf(stderr, "memc: error: fork: %s\n", strerror(errno));
    return 1;
  }
  if (pid == 0) {
    execvp(args[0], args);
    fprintf(stderr, "memc: error: cannot run %s: %s\n", args[0],
            strerror(errno));
    _exit(127);
  }
  int status;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) {
      fprintf(stderr, "memc: error: waitpid: %s\n", strerror(errno));
      return 1;
    }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) {
    fprintf(stderr, "memc: error: no C compiler '%s' (set $CC)\n", args[0]);
    return 1;
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    fprintf(stderr, "memc: error: the C compiler failed on %s (a bug in "
            "memc unless the runtime is broken: generated code must compile "
            "cleanly)\n", c_path);
    return 1;
  }
  return 0;
}

/* Write the C into a private temporary directory, compile, clean up. */
static int build(Arena *A, const Emitted *c, const char *exe) {
  char *exe_dir = dir_of(A, exe);
  if (access(exe_dir, W_OK) != 0) { /* before cc can blame the C */
    fprintf(stderr, "memc: error: cannot write %s: %s: %s\n", exe, exe_dir,
            strerror(errno));
    return 1;
  }
  const char *tmp = getenv("TMPDIR");
  char *dir = arena_printf(A, "%s/memc-XXXXXX", tmp && *tmp ? tmp : "/tmp");
  if (!mkdtemp(dir)) {
    fprintf(stderr, "memc: error: cannot create a temporary directory: %s\n",
            strerror(errno));
    return 1;
  }
  char *path = arena_printf(A, "%s/%s.c", dir, default_exe(A, exe));
  /* Link to a fresh name beside the target and rename it into place, so a
   * failing compiler never leaves half an executable at the target. */
  char *out = arena_printf(A, "%s/.memc-XXXXXX", exe_dir);
  int fd = mkstemp(out);
  if (fd < 0) {
    fprintf(stderr, "memc: error: cannot write %s: %s: %s\n", exe, exe_dir,
            strerror(errno));
    rmdir(dir);
    return 1;
  }
  close(fd);
  int rc = write_file(path, c->c_source) ? drv_compile(A, path, out) : 1;
  mode_t um = umask(022); /* read the umask: the mode cc would have used */
  umask(um);
  if (rc == 0 && (chmod(out, 0777 & ~um) != 0 || rename(out, exe) != 0)) {
    fprintf(stderr, "memc: error: cannot write %s: %s\n", exe,
            strerror(errno));
    rc = 1;
    remove(out);
    remove(path);
    rmdir(dir);
    return rc;
  }
  if (rc == 0) {
    remove(path);
    rmdir(dir);
  } else {
    remove(out);
    fprintf(stderr, "memc: note: the generated C is kept in %s\n", path);
  }
  return rc;
}

/* --dump=tokens: one token a line, "line:col KIND text" */
static int dump_tokens(Arena *A, const Source *src) {
  static const char *const kinds[] = {
      [TK_EOF] = "EOF", [TK_ERROR] = "ERROR", [TK_IDENT] = "IDENT",
      [TK_NUM] = "NUM", [TK_STRING] = "STRING", [TK_UNIT] = "UNIT",
      [TK_PUNCT] = "PUNCT"};
  LexState st = {0};
  void *sc = lex_open(A, src, &st);
  int tok;
  do {
    tok = lex_next(sc, &st);
    const char *k = tok >= 0 && tok < (int)(sizeof kinds / sizeof *kinds) &&
                            kinds[tok] ? kinds[tok] : "KEYWORD";
    printf("%d:%d %s", st.loc.line, st.loc.col, k);
    if (tok == TK_NUM) {
      putchar(' ');
      dag_print_num(stdout, st.num);
    } else if (tok == TK_PUNCT) {
      printf(" %c", st.punct);
    } else if (tok != TK_EOF) {
      printf(" %.*s", (int)st.len, src->text + st.off);
    }
    putchar('\n');
  } while (tok != TK_EOF && tok != TK_ERROR);
  lex_close(sc);
  return tok == TK_ERROR;
}

/* The passes of one compilation in cc (memc_init'ed on src, which this
 * fills from the spec file); main releases cc's arena after. */
static int run(Memc *cc, Source *src, const Opts *o) {
  Arena *A = &cc->arena;
  if (!read_source(A, o->spec, src))
    return 1;
  if (shell_is_shell(src)) { /* a `shell` spec: its own front end */
    if (o->dump && o->dump != ST_C) {
      fprintf(stderr, "memc: error: %s is a shell spec: --dump=c is its only "
              "dump\n", o->spec);
      return 2;
    }
    const char *sx = o->dump ? NULL : o->exe ? o->exe
                     : o->emit_c ? NULL : default_exe(A, o->spec);
    if (!check_outputs(A, o, sx))
      return 1;
    return shell_compile(cc, src, o->emit_c, sx, o->dump == ST_C);
  }
  if (o->dump == ST_TOKENS)
    return dump_tokens(A, src);

  Ast *ast = parse_file(cc, src);
  if (!ast || diag_errors(cc))
    return 1;
  if (o->dump == ST_AST)
    return dump_ast(stdout, ast), 0;

  Model *m = check_spec(cc, ast, src);
  if (!m || diag_errors(cc))
    return 1;
  if (o->dump == ST_MODEL)
    return dump_model(stdout, m), 0;

  Derivs *d = diff_model(cc, m);
  if (o->dump == ST_DIFF)
    return diff_dump(stdout, m, d), 0;

  simp_model(cc, m, d);
  if (o->dump == ST_DERIV)
    return diff_dump(stdout, m, d), 0;

  CseModel *cm = cse_model(cc, m, d);
  if (o->dump == ST_CSE)
    return cse_dump(stdout, cm), 0;

  const char *exe = o->dump ? NULL
                    : o->exe  ? o->exe
                    : o->emit_c ? NULL
                                : default_exe(A, o->spec);
  if (!check_outputs(A, o, exe))
    return 1;
  Emitted *c = emit_c(cc, m, cm);
  if (!c)
    return 1;
  if (o->dump == ST_C)
    return fputs(c->c_source, stdout) < 0;
  if (o->emit_c && !write_file(o->emit_c, c->c_source))
    return 1;
  if (o->emit_c && !o->exe)
    return 0;

  return build(A, c, exe);
}

int main(int argc, char **argv) {
  Opts o = {0};
  int rc = parse_args(argc, argv, &o);
  if (rc == 1 && (fflush(stdout) != 0 || ferror(stdout))) {
    fprintf(stderr, "memc: error: writing to standard output failed: %s\n",
            strerror(errno ? errno : EIO));
    return 1;
  }
  if (rc)
    return rc == 1 ? 0 : rc;
  Source src = {0};
  Memc cc; /* the compiler context, passed to every pass */
  memc_init(&cc, &src);
  rc = run(&cc, &src, &o);
  arena_release(&cc.arena);
  if (fflush(stdout) != 0 || ferror(stdout)) {
    fprintf(stderr, "memc: error: writing to standard output failed: %s\n",
            strerror(errno ? errno : EIO));
    rc = rc ? rc : 1;
  }
  return rc;
}
