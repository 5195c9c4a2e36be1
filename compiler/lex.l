/*
 * lex.l -- the .mem scanner.
 *
 * Reentrant (no state survives between two inputs: the fuzz test scans
 * thousands in one process) and independent of bison's generated header:
 * it returns the TokKind values of ast.h and leaves the token's text,
 * number and location in the caller's LexState.  Units are scanned as one
 * token, `[pN/nm^2]`: a bracket with no comma inside, so an interval
 * `[0, a_bp]` still scans as punctuation.
 */
%option reentrant noyywrap nounput noinput nodefault never-interactive
%option prefix="lex_" extra-type="LexState *"
%option warn 8bit

%top{
#include "ast.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>
}

%{
#define YY_USER_ACTION advance(yyextra, yytext, (size_t)yyleng);

static void advance(LexState *st, const char *text, size_t len) {
  st->loc.line = st->line;
  st->loc.col = st->col;
  st->off = st->next;
  st->next += len;
  st->len = len;
  for (size_t i = 0; i < len; i++) {
    if (text[i] == '\n') {
      st->line++;
      st->col = 1;
    } else {
      st->col++;
    }
  }
}
%}

ID      [A-Za-z_][A-Za-z0-9_]*
EXP     [eE][+-]?[0-9]+
NUM     ([0-9]+("."[0-9]*)?{EXP}?)|("."[0-9]+{EXP}?)

%%

[ \t\r\f\v]+            { }
\n                      { }
"#"[^\n\0]*             { }
\0                      { yyextra->err_msg = "NUL byte in the spec";
                          yyextra->err_hint = "a spec is a text file; remove the NUL byte (it would cut the text stored in /spec/source)";
                          return TK_ERROR; }

"problem"               { return TK_PROBLEM; }
"param"                 { return TK_PARAM; }
"unknown"               { return TK_UNKNOWN; }
"indep"                 { return TK_INDEP; }
"state"                 { return TK_STATE; }
"let"                   { return TK_LET; }
"phase"                 { return TK_PHASE; }
"in"                    { return TK_IN; }
"length"                { return TK_LENGTH; }
"nodes"                 { return TK_NODES; }
"cluster"               { return TK_CLUSTER; }
"at"                    { return TK_AT; }
"start"                 { return TK_START; }
"end"                   { return TK_END; }
"interface"             { return TK_INTERFACE; }
"continuous"            { return TK_CONTINUOUS; }
"except"                { return TK_EXCEPT; }
"guess"                 { return TK_GUESS; }
"output"                { return TK_OUTPUT; }
"sweep"                 { return TK_SWEEP; }
"from"                  { return TK_FROM; }
"to"                    { return TK_TO; }
"steps"                 { return TK_STEPS; }
"continue"              { return TK_CONTINUE; }
"step"                  { return TK_STEP; }
"max_step"              { return TK_MAX_STEP; }
"max_points"            { return TK_MAX_POINTS; }
"solver"                { return TK_SOLVER; }
"stage"                 { return TK_STAGE; }
"free"                  { return TK_FREE; }
"fix"                   { return TK_FIX; }

{ID}                    { yyextra->text = arena_strndup(yyextra->arena, yytext,
                                                        (size_t)yyleng);
                          return TK_IDENT; }
{NUM}                   { yyextra->num = strtod(yytext, NULL);
                          if (!isfinite(yyextra->num)) {
                            yyextra->err_msg = "number out of range";
                            yyextra->err_hint = "numbers must be finite doubles (below about 1.8e308)";
                            return TK_ERROR;
                          }
                          return TK_NUM; }
{NUM}{ID}               { yyextra->err_msg = "malformed number";
                          yyextra->err_hint = "write 2*x, not 2x; exponents are written 1e-4";
                          return TK_ERROR; }
\"[^"\n\0]*\"           { yyextra->text = arena_strndup(yyextra->arena, yytext + 1,
                                                        (size_t)yyleng - 2);
                          return TK_STRING; }
\"[^"\n\0]*             { yyextra->err_msg = "unterminated string";
                          yyextra->err_hint = "a string \"...\" ends on the line where it starts";
                          return TK_ERROR; }
"["[^\],\[\n]*"]"       { yyextra->text = arena_strndup(yyextra->arena, yytext + 1,
                                                        (size_t)yyleng - 2);
                          return TK_UNIT; }
[-+*/^()=,:.|'\[\]]     { yyextra->punct = yytext[0];
                          return TK_PUNCT; }
.                       { yyextra->err_msg = "stray character";
                          yyextra->err_hint = "names are letters, digits and _; the operators are + - * / ^ and the punctuation ( ) [ ] , : . | ' =";
                          return TK_ERROR; }

%%

void *lex_open(Arena *A, const Source *src, LexState *st) {
  yyscan_t sc;
  memset(st, 0, sizeof *st);
  st->arena = A;
  st->src_start = src->text;
  st->line = st->col = 1;
  if (lex_lex_init_extra(st, &sc)) {
    fprintf(stderr, "memc: out of memory (scanner)\n");
    exit(2);
  }
  /* scan_bytes copies the text: the source need not be NUL-terminated */
  lex__scan_bytes(src->text ? src->text : "", src->text ? (int)src->len : 0, sc);
  return sc;
}

int lex_next(void *scanner, LexState *st) {
  st->text = NULL;
  st->err_msg = NULL;
  st->err_hint = NULL;
  int t = lex_lex((yyscan_t)scanner);
  if (t == TK_EOF) {
    st->loc.line = st->line;
    st->loc.col = st->col;
    st->off = st->next;
    st->len = 0;
  }
  return t;
}

void lex_close(void *scanner) { lex_lex_destroy((yyscan_t)scanner); }
