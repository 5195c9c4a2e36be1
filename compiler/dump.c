/*
 * dump.c -- the printers of --dump=ast (the syntax tree, one statement a
 * line) and --dump=model (the checked Model: every expression as a DAG in
 * infix).  The derivative and CSE dumps live with their passes (diff.c,
 * cse.c), which own those structures.
 */
#include "ast.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static void dump_node(FILE *fp, Node *n) {
  if (!n) {
    fputs("?", fp);
    return;
  }
  switch (n->kind) {
  case N_NUM: {
    /* the shortest form that reads back exactly */
    char buf[32];
    snprintf(buf, sizeof buf, "%.15g", n->num);
    if (strtod(buf, NULL) != n->num)
      snprintf(buf, sizeof buf, "%.17g", n->num);
    fputs(buf, fp);
    break;
  }
  case N_NAME:
    fputs(n->name, fp);
    break;
  case N_PRIME:
    fprintf(fp, "%s'", n->name);
    break;
  case N_NEG:
    fputs("(-", fp);
    dump_node(fp, n->lhs);
    fputs(")", fp);
    break;
  case N_BIN:
    fputs("(", fp);
    dump_node(fp, n->lhs);
    fprintf(fp, " %c ", n->op);
    dump_node(fp, n->rhs);
    fputs(")", fp);
    break;
  case N_CALL:
    fprintf(fp, "%s%s(", n->name, n->prime ? "'" : "");
    for (int i = 0; i < n->args.len; i++) {
      if (i)
        fputs(", ", fp);
      dump_node(fp, n->args.data[i]);
    }
    fputs(")", fp);
    break;
  case N_END:
    fprintf(fp, "%s.%s", n->name, n->end ? "end" : "start");
    break;
  }
}

static void dump_meta(FILE *fp, Stmt *s) {
  if (s->unit)
    fprintf(fp, " [%s]", s->unit);
  if (s->doc)
    fprintf(fp, " \"%s\"", s->doc);
}

/* " NAME [from A] to B [step DS] [max_step M] [max_points N]" */
static void dump_cont(FILE *fp, Stmt *s) {
  fprintf(fp, " %s", s->name);
  if (s->lo) {
    fputs(" from ", fp);
    dump_node(fp, s->lo);
  }
  fputs(" to ", fp);
  dump_node(fp, s->hi);
  const char *kw[] = {"step", "max_step", "max_points"};
  Node *v[] = {s->value, s->max_step, s->max_points};
  for (int i = 0; i < 3; i++)
    if (v[i]) {
      fprintf(fp, " %s ", kw[i]);
      dump_node(fp, v[i]);
    }
}

void dump_ast(FILE *fp, Ast *ast) {
  static const char *const names[] = {
      [S_PROBLEM] = "problem", [S_PARAM] = "param", [S_UNKNOWN] = "unknown",
      [S_INDEP] = "indep",     [S_STATE] = "state", [S_LET] = "let",
      [S_PHASE] = "phase",     [S_ODE] = "ode",     [S_COND] = "cond",
      [S_INTERFACE] = "interface", [S_GUESS] = "guess",
      [S_OUTPUT] = "output",   [S_SWEEP] = "sweep", [S_SOLVER] = "solver",
      [S_STAGE] = "stage",     [S_CONT] = "continue",
  };
  if (!ast)
    return;
  for (int i = 0; i < ast->stmts.len; i++) {
    Stmt *s = ast->stmts.data[i];
    fprintf(fp, "%d:%d %s", s->loc.line, s->loc.col, names[s->kind]);
    switch (s->kind) {
    case S_PROBLEM: case S_INDEP: case S_STATE:
      fprintf(fp, " %s", s->name);
      dump_meta(fp, s);
      break;
    case S_PARAM: case S_UNKNOWN: case S_LET: case S_OUTPUT:
      fprintf(fp, " %s", s->name);
      dump_meta(fp, s);
      fputs(" = ", fp);
      dump_node(fp, s->value);
      break;
    case S_PHASE:
      fprintf(fp, " %s: ", s->name);
      if (s->lo) {
        fprintf(fp, "%s in [", s->indep);
        dump_node(fp, s->lo);
        fputs(", ", fp);
        dump_node(fp, s->hi);
        fputs("]", fp);
      } else {
        fputs("length ", fp);
        dump_node(fp, s->value);
      }
      if (s->nodes) {
        fputs(" nodes ", fp);
        dump_node(fp, s->nodes);
      }
      if (s->cluster) {
        fputs(" cluster ", fp);
        dump_node(fp, s->cluster);
      }
      break;
    case S_ODE:
      fprintf(fp, "%s%s%s ", s->phase ? " in " : "",
              s->phase ? s->phase : "", s->phase ? ":" : "");
      if (s->lhs) {
        dump_node(fp, s->lhs);
        fputs(" * ", fp);
      }
      fprintf(fp, "%s' = ", s->name);
      dump_node(fp, s->value);
      break;
    case S_GUESS:
      fprintf(fp, "%s%s%s %s = ", s->phase ? " in " : "",
              s->phase ? s->phase : "", s->phase ? ":" : "", s->name);
      dump_node(fp, s->value);
      break;
    case S_COND:
      fprintf(fp, " at %s.%s: ", s->phase, s->end ? "end" : "start");
      dump_node(fp, s->lhs);
      fputs(" = ", fp);
      dump_node(fp, s->rhs);
      break;
    case S_INTERFACE:
      fprintf(fp, " %s|%s: continuous", s->phase, s->phase2);
      for (int e = 0; e < s->except.len; e++)
        fprintf(fp, "%s%s", e ? ", " : " except ",
                ((Node *)s->except.data[e])->name);
      break;
    case S_SWEEP:
      fprintf(fp, " %s", s->name);
      if (s->lo) {
        fputs(" from ", fp);
        dump_node(fp, s->lo);
      }
      fputs(" to ", fp);
      dump_node(fp, s->hi);
      fputs(" steps ", fp);
      dump_node(fp, s->value);
      break;
    case S_CONT:
      dump_cont(fp, s);
      break;
    case S_SOLVER:
      fprintf(fp, " %s = ", s->name);
      dump_node(fp, s->value);
      break;
    case S_STAGE:
      fprintf(fp, " %s", s->name);
      dump_meta(fp, s);
      fputc(':', fp);
      for (int e = 0; e < s->except.len; e++)
        fprintf(fp, "%s%s", e ? ", " : " free ",
                ((Node *)s->except.data[e])->name);
      for (int e = 0; e < s->fixes.len; e++) {
        Stmt *f = s->fixes.data[e];
        fprintf(fp, "%s%s = ", e ? ", " : " fix ", f->name);
        dump_node(fp, f->value);
      }
      if (s->sweep) {
        fprintf(fp, " sweep %s", s->sweep->name);
        if (s->sweep->lo) {
          fputs(" from ", fp);
          dump_node(fp, s->sweep->lo);
        }
        fputs(" to ", fp);
        dump_node(fp, s->sweep->hi);
        fputs(" steps ", fp);
        dump_node(fp, s->sweep->value);
      }
      if (s->cont) {
        fputs(" continue", fp);
        dump_cont(fp, s->cont);
      }
      break;
    }
    fputc('\n', fp);
  }
}

static void dump_sym(FILE *fp, const char *kind, const Sym *y) {
  fprintf(fp, "%s %s", kind, y->name);
  if (y->unit && *y->unit)
    fprintf(fp, " [%s]", y->unit);
  if (y->doc && *y->doc)
    fprintf(fp, " \"%s\"", y->doc);
}

/* A sweep (name NULL: none) or a continuation (cname NULL: none). */
static void put_run(FILE *fp, const char *name, double from, double to,
                    int steps, const Cont *c, const char *cname,
                    const char *indent) {
  if (name && isnan(from))
    fprintf(fp, "%ssweep %s from its value to %g steps %d\n", indent, name,
            to, steps);
  else if (name)
    fprintf(fp, "%ssweep %s from %g to %g steps %d\n", indent, name, from,
            to, steps);
  if (cname) {
    fprintf(fp, "%scontinue %s from ", indent, cname);
    if (isnan(c->from))
      fputs("its value", fp);
    else
      fprintf(fp, "%g", c->from);
    fprintf(fp, " to %g, step %g, max_step %g, max_points %d (0: the "
            "runtime's default)\n", c->to, c->step, c->max_step,
            c->max_points);
  }
}

/* The name of a stage parameter q (a kept parameter or a fixed unknown). */
static const char *stage_pname(const Model *m, const Stage *g, int q) {
  if (q < 0)
    return NULL;
  if (q < m->n_param)
    return m->params[q].name;
  return m->unknowns[g->fix_unknown[q - m->n_param]].name;
}

/* A stage: the exchange of freed parameters and fixed unknowns (as the
 * runtime numbers the stage's values: kept parameters, then the fixed
 * unknowns; kept unknowns, then the freed parameters) and its run. */
static void dump_stage(FILE *fp, const Model *m, const Stage *g) {
  fprintf(fp, "stage %s (line %d), run before the problem's own run over "
          "the same kernels:\n", g->name, g->line);
  for (int k = 0; k < g->n_free; k++)
    fprintf(fp, "  solve for par[%d] %s (as unknown %d) in place of "
            "unk[%d] %s, held at %g (as parameter %d)\n",
            g->free_param[k], m->params[g->free_param[k]].name,
            m->n_unknown - g->n_free + k, g->fix_unknown[k],
            m->unknowns[g->fix_unknown[k]].name, g->fix_value[k],
            m->n_param - g->n_free + k);
  put_run(fp, stage_pname(m, g, g->sweep_param), g->sweep_from, g->sweep_to,
          g->sweep_steps, &g->cont,
          g->cont.on ? stage_pname(m, g, g->cont.param) : NULL, "  ");
}

void dump_model(FILE *fp, const Model *m) {
  static const char *const agg_kind[AGG__COUNT] = {
      [AGG_START] = "start", [AGG_END] = "end", [AGG_INTEGRAL] = "integral",
      [AGG_MIN] = "min", [AGG_MAX] = "max"};
  if (!m)
    return;
  fprintf(fp, "problem %s\nindep %s\n", m->name, m->indep);
  fprintf(fp, "states %d, params %d, unknowns %d, phases %d, conditions %d\n",
          m->n_state, m->n_param, m->n_unknown, m->n_phase, m->n_cond);
  for (int i = 0; i < m->n_param; i++) {
    dump_sym(fp, "param", &m->params[i]);
    fprintf(fp, " = %.17g\n", m->params[i].value);
  }
  for (int i = 0; i < m->n_unknown; i++) {
    dump_sym(fp, "unknown", &m->unknowns[i]);
    fputs(" = ", fp);
    dag_print(fp, m->unknowns[i].init);
    fputc('\n', fp);
  }
  for (int j = 0; j < m->n_state; j++) {
    dump_sym(fp, "state", &m->states[j]);
    fprintf(fp, " (y[%d])\n", j);
  }
  for (int k = 0; k < m->n_phase; k++) {
    const Phase *p = &m->phases[k];
    fprintf(fp, "phase %d %s: start ", k, p->name);
    dag_print(fp, p->start);
    fputs(", length ", fp);
    dag_print(fp, p->len);
    fprintf(fp, ", nodes %d, cluster %g\n", p->nodes, p->cluster);
    for (int j = 0; j < m->n_state; j++) {
      fprintf(fp, "  %s' = ", m->states[j].name);
      dag_print(fp, m->rhs[k * m->n_state + j]);
      fputs("\n", fp);
    }
    for (int j = 0; j < m->n_state; j++) {
      fprintf(fp, "  guess %s = ", m->states[j].name);
      dag_print(fp, m->guess[k * m->n_state + j]);
      fputs("\n", fp);
    }
  }
  for (int i = 0; i < m->n_cond; i++) {
    fprintf(fp, "cond %d (line %d) %s: ", i, m->conds[i].loc.line,
            m->conds[i].text);
    dag_print(fp, m->conds[i].g);
    fputs("\n", fp);
  }
  for (int i = 0; i < m->n_oexpr; i++) {
    fprintf(fp, "oexpr %d = ", i);
    dag_print(fp, m->oexpr[i]);
    fputs("\n", fp);
  }
  for (int i = 0; i < m->n_agg; i++) {
    const Agg *a = &m->aggs[i];
    fprintf(fp, "agg %d = %s of oexpr %d over %s\n", i,
            a->kind >= 0 && a->kind < AGG__COUNT ? agg_kind[a->kind] : "?", a->expr,
            a->phase < 0 ? "all phases" : m->phases[a->phase].name);
  }
  for (int i = 0; i < m->n_output; i++) {
    const Output *o = &m->outputs[i];
    dump_sym(fp, "output", &o->sym);
    if (o->d_num >= 0) {
      fprintf(fp, " = deriv(%s, %s)\n", m->outputs[o->d_num].sym.name,
              m->outputs[o->d_den].sym.name);
    } else {
      fputs(" = ", fp);
      dag_print(fp, o->value);
      fputs("\n", fp);
    }
  }
  put_run(fp, m->sweep_param >= 0 ? m->params[m->sweep_param].name : NULL,
          m->sweep_from, m->sweep_to, m->sweep_steps, &m->cont,
          m->cont.on ? m->params[m->cont.param].name : NULL, "");
  fprintf(fp, "solver rtol %g, atol %g, max_nodes %d\n", m->rtol, m->atol,
          m->max_nodes);
  for (int i = 0; i < m->n_stage; i++)
    dump_stage(fp, m, &m->stages[i]);
}

