/*
 * parse.y -- the .mem grammar (bison, pure, with locations).
 *
 * The grammar is newline-insensitive: every statement starts with a
 * keyword or is an ODE `x' = ...`, and no expression can continue with a
 * name, so statement boundaries are always decidable with one token of
 * lookahead.  Lists (`state x, y`, `at p.end: a = 0, b = 1`) are flattened
 * into one Stmt per item; the helper functions that build the tree are
 * named after the grammar rule they serve, the rule quoted above them.
 * Parsing stops at the first syntax error: a precise first message beats
 * a cascade of guesses.
 */
%define api.pure full
%define api.prefix {parse_}
%define parse.error custom
%locations
%param {Parser *p}

%code requires {
#include "ast.h"

typedef struct Parser {
  Memc *cc;
  void *scanner;
  LexState st;
  const Source *src;
  Ast *ast;
  bool lex_failed;
  bool too_deep;
  const char *prev_ident; /* the name before the current token, if any */
  Loc prev_loc;
  const char *cur_ident;
  Loc cur_loc;
  /* A stage's clauses are indented: the stage ends before the first token
   * in column 1, where parse_lex inserts STAGE_END and keeps that token. */
  bool in_stage, have_pending;
  int pending;
} Parser;

typedef struct PARSE_LTYPE {
  int first_line, first_column, last_line, last_column;
  size_t first_off, last_off; /* byte range, for condition texts */
} PARSE_LTYPE;
#define PARSE_LTYPE_IS_DECLARED 1

#define YYLLOC_DEFAULT(Cur, Rhs, N)                                       \
  do {                                                                    \
    if (N) {                                                              \
      (Cur).first_line = YYRHSLOC(Rhs, 1).first_line;                     \
      (Cur).first_column = YYRHSLOC(Rhs, 1).first_column;                 \
      (Cur).first_off = YYRHSLOC(Rhs, 1).first_off;                       \
      (Cur).last_line = YYRHSLOC(Rhs, N).last_line;                       \
      (Cur).last_column = YYRHSLOC(Rhs, N).last_column;                   \
      (Cur).last_off = YYRHSLOC(Rhs, N).last_off;                         \
    } else {                                                              \
      (Cur).first_line = (Cur).last_line = YYRHSLOC(Rhs, 0).last_line;    \
      (Cur).first_column = (Cur).last_column =                            \
          YYRHSLOC(Rhs, 0).last_column;                                   \
      (Cur).first_off = (Cur).last_off = YYRHSLOC(Rhs, 0).last_off;       \
    }                                                                     \
  } while (0)

typedef struct Meta {
  const char *unit, *doc;
  int n_unit, n_doc;
} Meta;
}

%code {
#include <string.h>

static int parse_lex(PARSE_STYPE *lval, PARSE_LTYPE *lloc, Parser *p);
static void parse_error(PARSE_LTYPE *lloc, Parser *p, const char *msg);

static Loc loc_of(PARSE_LTYPE l) { return (Loc){l.first_line, l.first_column}; }

static Node *new_node(Parser *p, NodeKind kind, PARSE_LTYPE l) {
  Node *n = arena_alloc(&p->cc->arena, sizeof *n);
  n->kind = kind;
  n->loc = loc_of(l);
  return n;
}

static Stmt *new_stmt(Parser *p, StmtKind kind, PARSE_LTYPE l) {
  Stmt *s = arena_alloc(&p->cc->arena, sizeof *s);
  s->kind = kind;
  s->loc = loc_of(l);
  return s;
}

static void add(Parser *p, Stmt *s) {
  vec_push(&p->cc->arena, &p->ast->stmts, s);
}

static void set_meta(Stmt *s, Meta a) {
  if (a.unit)
    s->unit = a.unit;
  if (a.doc)
    s->doc = a.doc;
  s->n_unit += a.n_unit;
  s->n_doc += a.n_doc;
}

/* stmt: (PARAM | UNKNOWN | LET | OUTPUT) IDENT meta '=' expr meta */
static const char *text_of(Parser *p, PARSE_LTYPE l);

static void decl(Parser *p, StmtKind kind, PARSE_LTYPE kw, const char *name,
                 PARSE_LTYPE nl, Meta m1, Node *value, PARSE_LTYPE vl,
                 Meta m2) {
  Stmt *s = new_stmt(p, kind, kw);
  s->name = name;
  s->name_loc = loc_of(nl);
  s->value = value;
  s->text = text_of(p, vl);
  set_meta(s, m1);
  set_meta(s, m2);
  add(p, s);
}

/* stmt: PHASE name ':' phase_bounds phase_opts
 * The bounds and options arrive in a scratch Stmt (phase_bounds). */
static void phase_stmt(Parser *p, PARSE_LTYPE kw, const char *name,
                       PARSE_LTYPE nl, Stmt *b, Stmt *opts) {
  b->kind = S_PHASE;
  b->loc = loc_of(kw);
  b->name = name;
  b->name_loc = loc_of(nl);
  b->nodes = opts->nodes;
  b->cluster = opts->cluster;
  add(p, b);
}

/* stmt: IN name ':' ode_list | GUESS IN name ':' guess_list
 * stmt: AT name '.' phase_end ':' cond_list
 * Each item of the list gets the phase (and end) of its prefix. */
static void add_list(Parser *p, Vec *items, const char *phase,
                     PARSE_LTYPE pl, int end) {
  for (int i = 0; i < items->len; i++) {
    Stmt *s = items->data[i];
    s->phase = phase;
    s->phase_loc = loc_of(pl);
    s->end = end;
    add(p, s);
  }
}

/* ode: IDENT '\'' '=' expr;  guess: IDENT '=' expr;  option: IDENT '=' expr;
 * state_item: IDENT meta;  fix_list items: IDENT '=' expr */
static Stmt *item(Parser *p, StmtKind kind, const char *name,
                  PARSE_LTYPE nl, Node *value) {
  Stmt *s = new_stmt(p, kind, nl);
  s->name = name;
  s->name_loc = loc_of(nl);
  s->value = value;
  return s;
}

/* the source text of the range l, as written */
static const char *text_of(Parser *p, PARSE_LTYPE l) {
  size_t a = l.first_off, b = l.last_off;
  if (p->src->text && a <= b && b <= p->src->len)
    return arena_strndup(&p->cc->arena, p->src->text + a, b - a);
  return "";
}

/* cond: expr '=' expr -- keeps its text for messages and the runtime */
static Stmt *cond(Parser *p, Node *lhs, Node *rhs, PARSE_LTYPE l) {
  Stmt *s = new_stmt(p, S_COND, l);
  s->loc = lhs->loc;
  s->lhs = lhs;
  s->rhs = rhs;
  s->text = text_of(p, l);
  return s;
}

/* every `x_list: x | x_list ',' x` rule starts its list here */
static Vec *list1(Parser *p, void *x) {
  Vec *v = arena_alloc(&p->cc->arena, sizeof *v);
  vec_push(&p->cc->arena, v, x);
  return v;
}

/* primary: name '(' args ')' */
static Node *call(Parser *p, const char *name, PARSE_LTYPE nl, Vec *args) {
  Node *n = new_node(p, N_CALL, nl);
  n->name = name;
  if (args)
    n->args = *args;
  return n;
}

/* Expressions nest at most this deep: `a+a+...+a` never grows bison's
 * stack, but every later pass recurses over the tree. */
enum { MAX_DEPTH = 1000 };

static Node *nest(Parser *p, Node *n, Node *a, Node *b) {
  int d = a ? a->depth : 0;
  if (b && b->depth > d)
    d = b->depth;
  n->depth = d + 1;
  if (n->depth == MAX_DEPTH + 1 && !p->too_deep) {
    p->too_deep = true;
    diag_error(p->cc, n->loc, "split the expression with let",
               "expression nested more than %d deep", MAX_DEPTH);
  }
  return n;
}

/* primary: name '(' args ')', nested as deep as its deepest argument */
static Node *call_args(Parser *p, const char *name, PARSE_LTYPE nl,
                       Vec *args) {
  Node *n = call(p, name, nl, args), *deep = NULL;
  for (int i = 0; i < args->len; i++) {
    Node *a = args->data[i];
    if (!deep || a->depth > deep->depth)
      deep = a;
  }
  return nest(p, n, deep, NULL);
}

/* cont_clause: cont_clause STEP|MAX_STEP|MAX_POINTS expr -- the first
 * of each is kept, the first repeat is remembered for sema to report */
static Stmt *cont_opt(Stmt *s, const char *kw, Node **slot, Node *v,
                      PARSE_LTYPE kl) {
  if (!*slot)
    *slot = v;
  else if (!s->again) {
    s->again = kw;
    s->again_loc = loc_of(kl);
  }
  return s;
}

/* expr: expr op expr */
static Node *binary(Parser *p, int op, Node *a, Node *b, PARSE_LTYPE opl) {
  Node *n = new_node(p, N_BIN, opl);
  n->op = op;
  n->lhs = a;
  n->rhs = b;
  return nest(p, n, a, b);
}
}

%union {
  const char *str;
  double num;
  Node *node;
  Stmt *stmt;
  Vec *vec;
  Meta meta;
  int i;
}

%token <str> IDENT "name"
%token <num> NUM "number"
%token <str> STRING "string"
%token <str> UNIT "unit such as [nm]"
%token PROBLEM "'problem'" PARAM "'param'" UNKNOWN "'unknown'"
%token INDEP "'indep'" STATE "'state'" LET "'let'" PHASE "'phase'"
%token IN "'in'" LENGTH "'length'" NODES "'nodes'" CLUSTER "'cluster'"
%token AT "'at'" START "'start'" END "'end'" INTERFACE "'interface'"
%token CONTINUOUS "'continuous'" EXCEPT "'except'" GUESS "'guess'"
%token OUTPUT "'output'" SWEEP "'sweep'" FROM "'from'" TO "'to'"
%token STEPS "'steps'" SOLVER "'solver'"
%token STAGE "'stage'" FREE "'free'" FIX "'fix'"
%token CONTINUE "'continue'" STEP "'step'" MAX_STEP "'max_step'"
%token MAX_POINTS "'max_points'"
%token STAGE_END "the end of the stage (a line starting in column 1)"
%token LEXERR "invalid token"

%type <node> expr primary coef coef_factor
%type <vec> args state_list ode_list cond_list guess_list option_list
%type <vec> name_list opt_except fix_list
%type <stmt> stage_clauses sweep_clause cont_clause cont_head
%type <stmt> state_item ode cond guess option phase_bounds phase_opts
%type <meta> meta
%type <i> phase_end

%left '+' '-'
%left '*' '/'
%precedence NEG
%right '^'

%%

file:
  %empty
| file stmt
;

stmt:
  PROBLEM IDENT meta {
    Stmt *s = new_stmt(p, S_PROBLEM, @1);
    s->name = $2; s->name_loc = loc_of(@2); set_meta(s, $3); add(p, s);
  }
| PARAM IDENT meta '=' expr meta   { decl(p, S_PARAM, @1, $2, @2, $3, $5, @5, $6); }
| UNKNOWN IDENT meta '=' expr meta { decl(p, S_UNKNOWN, @1, $2, @2, $3, $5, @5, $6); }
| LET IDENT meta '=' expr meta     { decl(p, S_LET, @1, $2, @2, $3, $5, @5, $6); }
| OUTPUT IDENT meta '=' expr meta  { decl(p, S_OUTPUT, @1, $2, @2, $3, $5, @5, $6); }
| INDEP IDENT meta {
    Stmt *s = new_stmt(p, S_INDEP, @1);
    s->name = $2; s->name_loc = loc_of(@2); set_meta(s, $3); add(p, s);
  }
| STATE state_list { add_list(p, $2, NULL, @1, 0); }
| PHASE IDENT ':' phase_bounds phase_opts { phase_stmt(p, @1, $2, @2, $4, $5); }
| ode                          { add(p, $1); }
| IN IDENT ':' ode_list        { add_list(p, $4, $2, @2, 0); }
| AT IDENT '.' phase_end ':' cond_list { add_list(p, $6, $2, @2, $4); }
| INTERFACE IDENT '|' IDENT ':' CONTINUOUS opt_except {
    Stmt *s = new_stmt(p, S_INTERFACE, @1);
    s->phase = $2; s->phase_loc = loc_of(@2);
    s->phase2 = $4; s->phase2_loc = loc_of(@4);
    if ($7) s->except = *$7;
    add(p, s);
  }
| GUESS guess_list             { add_list(p, $2, NULL, @1, 0); }
| GUESS IN IDENT ':' guess_list { add_list(p, $5, $3, @3, 0); }
| sweep_clause                 { add(p, $1); }
| cont_clause                  { add(p, $1); }
| STAGE IDENT meta ':' stage_clauses STAGE_END {
    Stmt *s = $5;
    s->loc = loc_of(@1);
    s->name = $2; s->name_loc = loc_of(@2); set_meta(s, $3);
    add(p, s);
  }
| SOLVER option_list           { add_list(p, $2, NULL, @1, 0); }
;

sweep_clause:
  SWEEP IDENT FROM expr TO expr STEPS expr {
    $$ = new_stmt(p, S_SWEEP, @1);
    $$->name = $2; $$->name_loc = loc_of(@2);
    $$->lo = $4; $$->hi = $6; $$->value = $8;
  }
| SWEEP IDENT TO expr STEPS expr {
    $$ = new_stmt(p, S_SWEEP, @1);
    $$->name = $2; $$->name_loc = loc_of(@2);
    $$->hi = $4; $$->value = $6;
  }
;

/* continue NAME [from A] to B [step DS] [max_step M] [max_points N]: the
 * optional clauses in any order, each at most once (cont_opt reports a
 * repeat in sema, with its location). */
cont_clause:
  cont_head
| cont_clause STEP expr        { $$ = cont_opt($1, "step", &$1->value, $3, @2); }
| cont_clause MAX_STEP expr    { $$ = cont_opt($1, "max_step", &$1->max_step, $3, @2); }
| cont_clause MAX_POINTS expr  { $$ = cont_opt($1, "max_points", &$1->max_points, $3, @2); }
;

cont_head:
  CONTINUE IDENT FROM expr TO expr {
    $$ = new_stmt(p, S_CONT, @1);
    $$->name = $2; $$->name_loc = loc_of(@2);
    $$->lo = $4; $$->hi = $6;
  }
| CONTINUE IDENT TO expr {
    $$ = new_stmt(p, S_CONT, @1);
    $$->name = $2; $$->name_loc = loc_of(@2);
    $$->hi = $4;
  }
;

stage_clauses:
  %empty                        { $$ = new_stmt(p, S_STAGE, @$); }
| stage_clauses FREE name_list  { $$ = $1; for (int i = 0; i < $3->len; i++)
                                    vec_push(&p->cc->arena, &$$->except,
                                             $3->data[i]); }
| stage_clauses FIX fix_list    { $$ = $1; for (int i = 0; i < $3->len; i++)
                                    vec_push(&p->cc->arena, &$$->fixes,
                                             $3->data[i]); }
| stage_clauses sweep_clause    { $$ = $1; $$->n_unit++; /* count sweeps */
                                  if (!$$->sweep) $$->sweep = $2; }
| stage_clauses cont_clause     { $$ = $1; $$->n_cont++;
                                  if (!$$->cont) $$->cont = $2; }
;

fix_list:
  IDENT '=' expr               { $$ = list1(p, item(p, S_STAGE, $1, @1, $3)); }
| fix_list ',' IDENT '=' expr  { vec_push(&p->cc->arena, $1,
                                          item(p, S_STAGE, $3, @3, $5));
                                 $$ = $1; }
;

meta:
  %empty        { $$ = (Meta){0}; }
| meta UNIT     { $$ = $1; $$.unit = $2; $$.n_unit++; }
| meta STRING   { $$ = $1; $$.doc = $2; $$.n_doc++; }
;

state_list:
  state_item                 { $$ = list1(p, $1); }
| state_list ',' state_item  { vec_push(&p->cc->arena, $1, $3); $$ = $1; }
;

state_item:
  IDENT meta { $$ = item(p, S_STATE, $1, @1, NULL); set_meta($$, $2); }
;

phase_bounds:
  IDENT IN '[' expr ',' expr ']' {
    $$ = new_stmt(p, S_PHASE, @1);
    $$->indep = $1; $$->indep_loc = loc_of(@1); $$->lo = $4; $$->hi = $6;
  }
| LENGTH expr {
    $$ = new_stmt(p, S_PHASE, @1);
    $$->value = $2;
  }
;

phase_opts:
  %empty                  { $$ = new_stmt(p, S_PHASE, @$); }
| phase_opts NODES expr   { $$ = $1; $$->nodes = $3; }
| phase_opts CLUSTER expr { $$ = $1; $$->cluster = $3; }
;

ode:
  IDENT '\'' '=' expr {
    $$ = item(p, S_ODE, $1, @1, $4);
    $$->text = text_of(p, @$);
  }
| coef '*' IDENT '\'' '=' expr {
    $$ = item(p, S_ODE, $3, @3, $6);
    $$->lhs = $1;
    $$->text = text_of(p, @$);
  }
;

/* The coefficient of an ODE written as in the seed, x^2*psi' = ...: a
 * product of names, numbers and powers name^number.  It cannot start with
 * '(' or '-', which would continue the previous statement's expression. */
coef:
  coef_factor
| coef '*' coef_factor  { $$ = binary(p, '*', $1, $3, @2); }
;

coef_factor:
  IDENT          { $$ = new_node(p, N_NAME, @1); $$->name = $1; }
| NUM            { $$ = new_node(p, N_NUM, @1); $$->num = $1; }
| IDENT '^' NUM  {
    Node *a = new_node(p, N_NAME, @1); a->name = $1;
    Node *b = new_node(p, N_NUM, @3); b->num = $3;
    $$ = binary(p, '^', a, b, @2);
  }
;

ode_list:
  ode               { $$ = list1(p, $1); }
| ode_list ',' ode  { vec_push(&p->cc->arena, $1, $3); $$ = $1; }
;

phase_end:
  START { $$ = 0; }
| END   { $$ = 1; }
;

cond:
  expr '=' expr { $$ = cond(p, $1, $3, @$); }
;

cond_list:
  cond                { $$ = list1(p, $1); }
| cond_list ',' cond  { vec_push(&p->cc->arena, $1, $3); $$ = $1; }
;

opt_except:
  %empty            { $$ = NULL; }
| EXCEPT name_list  { $$ = $2; }
;

name_list:
  IDENT {
    Node *n = new_node(p, N_NAME, @1); n->name = $1; $$ = list1(p, n);
  }
| name_list ',' IDENT {
    Node *n = new_node(p, N_NAME, @3); n->name = $3;
    vec_push(&p->cc->arena, $1, n); $$ = $1;
  }
;

guess:
  IDENT '=' expr {
    $$ = item(p, S_GUESS, $1, @1, $3);
    $$->text = text_of(p, @$);
  }
;

guess_list:
  guess                 { $$ = list1(p, $1); }
| guess_list ',' guess  { vec_push(&p->cc->arena, $1, $3); $$ = $1; }
;

option:
  IDENT '=' expr { $$ = item(p, S_SOLVER, $1, @1, $3); }
;

option_list:
  option                  { $$ = list1(p, $1); }
| option_list ',' option  { vec_push(&p->cc->arena, $1, $3); $$ = $1; }
;

expr:
  expr '+' expr           { $$ = binary(p, '+', $1, $3, @2); }
| expr '-' expr           { $$ = binary(p, '-', $1, $3, @2); }
| expr '*' expr           { $$ = binary(p, '*', $1, $3, @2); }
| expr '/' expr           { $$ = binary(p, '/', $1, $3, @2); }
| expr '^' expr           { $$ = binary(p, '^', $1, $3, @2); }
| '-' expr %prec NEG      { $$ = new_node(p, N_NEG, @1); $$->lhs = $2;
                            nest(p, $$, $2, NULL); }
| '+' expr %prec NEG      { $$ = $2; }
| primary
;

primary:
  NUM                     { $$ = new_node(p, N_NUM, @1); $$->num = $1; }
| IDENT                   { $$ = new_node(p, N_NAME, @1); $$->name = $1; }
| IDENT '\''              { $$ = new_node(p, N_PRIME, @1); $$->name = $1; }
| IDENT '(' args ')'      { $$ = call_args(p, $1, @1, $3); }
/* y'(phase.end): the derivative at a phase end, its ODE's right-hand side */
| IDENT '\'' '(' args ')' {
    $$ = call_args(p, $1, @1, $4);
    $$->prime = true;
  }
| IDENT '(' ')'           { $$ = call(p, $1, @1, NULL); }
/* `step` is a keyword of `continue` and the builtin step(x, x0, g) */
| STEP '(' args ')'       { $$ = call_args(p, "step", @1, $3); }
| STEP '(' ')'            { $$ = call(p, "step", @1, NULL); }
| IDENT '.' phase_end     { $$ = new_node(p, N_END, @1); $$->name = $1; $$->end = $3; }
| '(' expr ')'            { $$ = $2; }
;

args:
  expr           { $$ = list1(p, $1); }
| args ',' expr  { vec_push(&p->cc->arena, $1, $3); $$ = $1; }
;

%%

/* Map a scanner token to a grammar token.  Single characters are their own
 * token kinds; keyword kinds follow the scanner's enum. */
static int parse_lex(PARSE_STYPE *lval, PARSE_LTYPE *lloc, Parser *p) {
  static const int kw[] = {
      [TK_PROBLEM] = PROBLEM,     [TK_PARAM] = PARAM,   [TK_UNKNOWN] = UNKNOWN,
      [TK_INDEP] = INDEP,         [TK_STATE] = STATE,   [TK_LET] = LET,
      [TK_PHASE] = PHASE,         [TK_IN] = IN,         [TK_LENGTH] = LENGTH,
      [TK_NODES] = NODES,         [TK_CLUSTER] = CLUSTER, [TK_AT] = AT,
      [TK_START] = START,         [TK_END] = END,       [TK_INTERFACE] = INTERFACE,
      [TK_CONTINUOUS] = CONTINUOUS, [TK_EXCEPT] = EXCEPT, [TK_GUESS] = GUESS,
      [TK_OUTPUT] = OUTPUT,       [TK_SWEEP] = SWEEP,   [TK_FROM] = FROM,
      [TK_TO] = TO,               [TK_STEPS] = STEPS,   [TK_SOLVER] = SOLVER,
      [TK_STAGE] = STAGE,         [TK_FREE] = FREE,     [TK_FIX] = FIX,
      [TK_CONTINUE] = CONTINUE,   [TK_STEP] = STEP,     [TK_MAX_STEP] = MAX_STEP,
      [TK_MAX_POINTS] = MAX_POINTS,
  };
  LexState *st = &p->st;
  int t;
  if (p->have_pending) {
    t = p->pending; /* st still describes it */
    p->have_pending = false;
  } else {
    p->prev_ident = p->cur_ident;
    p->prev_loc = p->cur_loc;
    t = lex_next(p->scanner, st);
    p->cur_ident = t == TK_IDENT ? st->text : NULL;
    p->cur_loc = st->loc;
  }
  lloc->first_line = st->loc.line;
  lloc->first_column = st->loc.col;
  lloc->last_line = st->line;
  lloc->last_column = st->col;
  lloc->first_off = st->off;
  lloc->last_off = st->off + st->len;
  if (p->in_stage && (st->loc.col == 1 || t == TK_EOF)) {
    p->in_stage = false;
    p->have_pending = true;
    p->pending = t;
    return STAGE_END;
  }
  if (t == TK_STAGE)
    p->in_stage = true;
  switch (t) {
  case TK_EOF:
    return PARSE_EOF;
  case TK_ERROR:
    if (!p->lex_failed)
      diag_error(p->cc, st->loc, st->err_hint, "%s",
                 st->err_msg ? st->err_msg : "invalid token");
    p->lex_failed = true;
    return LEXERR;
  case TK_IDENT:
    lval->str = st->text;
    return IDENT;
  case TK_NUM:
    lval->num = st->num;
    return NUM;
  case TK_STRING:
    lval->str = st->text;
    return STRING;
  case TK_UNIT:
    lval->str = st->text;
    return UNIT;
  case TK_PUNCT:
    return st->punct;
  default:
    if (t > 0 && t < (int)(sizeof kw / sizeof kw[0]) && kw[t])
      return kw[t];
    return LEXERR;
  }
}

/* Only bison's own failures end up here ("memory exhausted" when the
 * parser stack would exceed YYMAXDEPTH); syntax errors are reported by
 * yyreport_syntax_error. */
static void parse_error(PARSE_LTYPE *lloc, Parser *p, const char *msg) {
  (void)p;
  diag_error(p->cc, loc_of(*lloc), "the expression or statement is nested too "
             "deeply; split it with let", "%s", msg);
}

/* A token's name for messages: bison's alias without its double quotes. */
static const char *tok_name(Parser *p, yysymbol_kind_t k) {
  const char *s = yysymbol_name(k);
  size_t n = strlen(s);
  if (!strcmp(s, "'\\''"))
    return "a prime (')";
  if (n >= 2 && s[0] == '"')
    return arena_strndup(&p->cc->arena, s + 1, n - 2);
  return s;
}

static int is_keyword(Parser *p, yysymbol_kind_t k) {
  const char *s = tok_name(p, k);
  return s[0] == '\'' && strlen(s) > 3;
}

static int yyreport_syntax_error(const yypcontext_t *ctx, Parser *p) {
  if (p->lex_failed)
    return 0; /* the scanner already explained */
  enum { MAXEXP = 64, MAXLIST = 6 };
  yysymbol_kind_t exp[MAXEXP];
  int n = yypcontext_expected_tokens(ctx, exp, MAXEXP);
  yysymbol_kind_t tok = yypcontext_token(ctx);
  const PARSE_LTYPE *l = yypcontext_location(ctx);
  const char *what = tok_name(p, tok);
  if (tok == YYSYMBOL_IDENT)
    what = arena_printf(&p->cc->arena, "name '%s'",
                        p->st.text ? p->st.text : "");
  else if (tok == YYSYMBOL_NUM)
    what = arena_printf(&p->cc->arena, "number %.*s", (int)p->st.len,
                        p->src->text + p->st.off);
  bool want_stmt = false, want_name = false, want_prime = false;
  for (int i = 0; i < n; i++) {
    want_stmt |= exp[i] == YYSYMBOL_PROBLEM;
    want_name |= exp[i] == YYSYMBOL_IDENT;
  }
  /* after a name at the start of a statement only an ODE can follow:
   * x' = ... or a coefficient x^2*psi' = ... */
  want_prime = n > 0;
  for (int i = 0; i < n; i++)
    want_prime &= !strcmp(tok_name(p, exp[i]), "a prime (')") ||
                  !strcmp(tok_name(p, exp[i]), "'*'") ||
                  !strcmp(tok_name(p, exp[i]), "'^'");
  char *msg = arena_printf(&p->cc->arena, "unexpected %s", what);
  if (want_stmt)
    msg = arena_printf(&p->cc->arena, "%s, expected a statement", msg);
  else if (n > 0 && n <= MAXLIST) {
    msg = arena_printf(&p->cc->arena, "%s, expected ", msg);
    for (int i = 0; i < n; i++)
      msg = arena_printf(&p->cc->arena, "%s%s%s", msg,
                         i == 0 ? "" : (i == n - 1 ? " or " : ", "),
                         tok_name(p, exp[i]));
  }
  const char *hint = "see docs/language.md for the statement syntax";
  if (tok == YYSYMBOL_STAGE_END) {
    diag_error(p->cc, loc_of(*l), "indent the clauses (free, fix, sweep, continue) of a "
               "stage: it ends at the first line that starts in column 1",
               "syntax error: the stage ended here%s", msg + 11 +
               strlen(what));
    return 0;
  }
  if (want_prime && p->prev_ident) {
    /* a name at the start of a statement that is not an ODE: most likely
     * a misspelt keyword */
    static const char *const kws[] = {
        "problem", "param", "unknown", "indep", "state", "let", "phase",
        "in", "at", "interface", "guess", "output", "sweep", "continue",
        "solver", "stage"};
    const char *sg = diag_suggest(p->prev_ident, kws, 16);
    diag_error(p->cc, p->prev_loc,
               sg ? arena_printf(&p->cc->arena, "did you mean '%s'?", sg)
                  : "a statement starts with a keyword (problem, param, "
                    "unknown, indep, state, let, phase, in, at, interface, "
                    "guess, output, sweep, continue, solver, stage) or is an ODE "
                    "such as "
                    "x' = cos(psi)",
               "syntax error: '%s' does not start a statement (expected a "
               "keyword, or an ODE %s' = ...)", p->prev_ident, p->prev_ident);
    return 0;
  }
  if ((tok == YYSYMBOL_FREE || tok == YYSYMBOL_FIX) && l->first_column == 1)
    hint = "indent the clauses (free, fix, sweep, continue) of a stage: it "
           "ends at "
           "the first line that starts in column 1";
  else if (tok != YYSYMBOL_YYEOF && is_keyword(p, tok) && l->first_column == 1)
    hint = "the statement before it is incomplete";
  else if (tok != YYSYMBOL_YYEOF && is_keyword(p, tok) && want_name)
    hint = arena_printf(&p->cc->arena,
                        "%s is a reserved word and cannot be used as a name",
                        what);
  else if (want_stmt || want_prime)
    hint = "a statement starts with a keyword (problem, param, unknown, "
           "indep, state, let, phase, in, at, interface, guess, output, "
           "sweep, continue, solver, stage) or is an ODE such as "
           "x' = cos(psi)";
  diag_error(p->cc, loc_of(*l), hint, "syntax error: %s", msg);
  return 0;
}

Ast *parse_file(Memc *cc, const Source *src) {
  Parser p;
  memset(&p, 0, sizeof p);
  p.cc = cc;
  p.src = src;
  p.ast = arena_alloc(&cc->arena, sizeof *p.ast);
  p.scanner = lex_open(&cc->arena, src, &p.st);
  int rc = parse_parse(&p);
  lex_close(p.scanner);
  if (rc != 0 || p.lex_failed || p.too_deep)
    return NULL;
  return p.ast;
}
