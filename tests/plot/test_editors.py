#!/usr/bin/env python3
"""plot.editors: the editor files cover the language, no more, no less.

usage: test_editors.py SOURCE_DIR

The keywords are read from the scanner (compiler/lex.l: every "word" rule
that returns a token), the built-in functions from the compiler's table
(compiler/memc.h MEMC_FUNCS and lower.c `builtins[]`), the solver options from check.c, and the
function names of docs/language.md's expression table must be the same
built-ins.  Then editors/vim/syntax/mem.vim and
editors/textmate/mem.tmLanguage.json must highlight every one of them,
and list nothing else as a keyword or built-in.
"""
import json
import os
import re
import sys

src = sys.argv[1]
fails = []


def check(cond, what):
    if not cond:
        fails.append(what)
        print("FAIL:", what)


def read(p):
    with open(os.path.join(src, p)) as fp:
        return fp.read()


lex = read("compiler/lex.l")
keywords = set(re.findall(r'^"([A-Za-z_]+)"\s+\{\s*return TK_', lex, re.M))
# built-ins: the spec-callable entries of memc.h's MEMC_FUNCS X-macro (last
# field 1) and the extra rows of lower.c's table; options: check.c's list
memc_h = read("compiler/memc.h")
lower = read("compiler/lower.c")
check_c = read("compiler/check.c")
funcs = re.search(r"#define MEMC_FUNCS\(X\)(.*?)\n\n", memc_h, re.S).group(1)
builtins = set(re.findall(r'X\(\s*\w+\s*,\s*"(\w+)"[^X]*?,\s*1\)', funcs))
table = re.search(r"static const Builtin builtins\[\] = \{(.*?)\n\};", lower, re.S).group(1)
builtins |= set(re.findall(r'\{"(\w+)",\s*\d', table))
options = set(re.findall(r'"(\w+)"', re.search(r"opts\[\] = \{([^}]*)\}", check_c).group(1)))
print(f"lexer keywords ({len(keywords)}): {' '.join(sorted(keywords))}")
print(f"built-ins ({len(builtins)}): {' '.join(sorted(builtins))}")
print(f"solver options: {' '.join(sorted(options))}")
check(len(keywords) >= 30 and {"problem", "stage", "continue"} <= keywords, "lexer keyword list")
check(len(builtins) >= 20 and {"window", "integral", "deriv"} <= builtins, "the built-in table (memc.h MEMC_FUNCS, lower.c)")

# docs/language.md's expression table names exactly these built-ins
lang = read("docs/language.md")
tab = lang[lang.index("| name | meaning |"):]
tab = tab[:tab.index("\n\n")]
doc_funcs = set()
for row in tab.splitlines()[2:]:
    first = row.split("|")[1]
    for code in re.findall(r"`([^`]*)`", first):
        doc_funcs |= set(re.findall(r"\b([a-z_][a-z0-9_]*)\s*\(", code))
        if "(" not in code:
            doc_funcs |= set(w for w in code.split() if re.fullmatch(r"[a-z0-9]+", w))
doc_funcs -= {"x", "c"}  # x(P.start): a state at a phase end, not a built-in
check(doc_funcs == builtins, f"docs/language.md built-ins {sorted(doc_funcs ^ builtins)} "
      "differ from the compiler's")
check("`pi`" in lang, "docs/language.md names pi")

# vim
vim = read("editors/vim/syntax/mem.vim")
groups = {}
for g, words in re.findall(r"^syn keyword\s+(\w+)\s+(?:contained\s+)?(.*)$", vim, re.M):
    groups.setdefault(g, set()).update(words.split())
vim_kw = groups.get("memStatement", set()) | groups.get("memClause", set()) | set(
    re.findall(r'syn match\s+memClause\s+"\\<(\w+)\\>"', vim))
vim_fn = groups.get("memFunction", set()) | set(
    re.findall(r'syn match\s+memFunction\s+"\\<(\w+)\\ze', vim))
check(keywords <= vim_kw, f"vim: keywords not highlighted: {sorted(keywords - vim_kw)}")
check(vim_kw <= keywords, f"vim: not keywords of the lexer: {sorted(vim_kw - keywords)}")
check(builtins <= vim_fn, f"vim: built-ins not highlighted: {sorted(builtins - vim_fn)}")
check(vim_fn <= builtins, f"vim: not built-ins: {sorted(vim_fn - builtins)}")
check(groups.get("memConstant") == {"pi"}, "vim: pi")
check(groups.get("memOption") == options, f"vim: solver options {groups.get('memOption')}")
check(re.search(r'^autocmd BufRead,BufNewFile \*\.mem setfiletype mem',
                read("editors/vim/ftdetect/mem.vim"), re.M), "vim: ftdetect for *.mem")

# TextMate
tm = json.loads(read("editors/textmate/mem.tmLanguage.json"))
check(tm["scopeName"] == "source.mem" and "mem" in tm["fileTypes"], "textmate: scope, file type")
rep = tm["repository"]
for inc in tm["patterns"]:
    check(inc["include"][1:] in rep, f"textmate: {inc['include']} not in the repository")
rx = {k: re.compile(v["match"]) for k, v in rep.items()}


def alts(key):
    m = re.search(r"\\b\(([\w|]+)\)\\b", rep[key]["match"])
    return set(m.group(1).split("|")) if m else set()


tm_kw = alts("statement") | alts("clause")
tm_fn = alts("function")
check(keywords <= tm_kw, f"textmate: keywords missing: {sorted(keywords - tm_kw)}")
check(tm_kw <= keywords, f"textmate: not keywords: {sorted(tm_kw - keywords)}")
check(builtins == tm_fn, f"textmate: built-ins differ: {sorted(builtins ^ tm_fn)}")
for w in keywords:
    check(any(rx[k].fullmatch(w) for k in ("statement", "clause")), f"textmate: {w} not matched")
for w in builtins:
    check(rx["function"].match(w + "(") is not None, f"textmate: {w}( not matched")
    check(rx["function"].match(w + "_x(") is None, f"textmate: {w}_x( matched as a built-in")
check(rx["constant"].fullmatch("pi") is not None, "textmate: pi")
check(alts("option") == options, "textmate: solver options")
check(rx["unit"].fullmatch("[pN/nm^2]") and not rx["unit"].fullmatch("[0, a_bp]"),
      "textmate: a unit is a bracket without a comma")
for n in ("1", "1.5", "1e-4", ".5", "2.5E+3"):
    check(rx["number"].fullmatch(n), f"textmate: number {n}")
check(rx["number"].search("x1") is None, "textmate: x1 is a name, not a number")
check(rx["derivative"].fullmatch("psi'"), "textmate: derivative")
check(rx["phase-end"].fullmatch("tube.end"), "textmate: phase end")
# every word of the shipped specs that the lexer calls a keyword is coloured
specs = os.path.join(src, "specs")
for name in sorted(os.listdir(specs)):
    if not os.path.isfile(os.path.join(specs, name)):
        continue  # specs/shell: shell specs, another grammar (docs/shell.md)
    text = re.sub(r"#.*", "", read(os.path.join("specs", name)))
    text = re.sub(r'"[^"\n]*"', "", text)
    for w in set(re.findall(r"[A-Za-z_]\w*", text)) & keywords:
        check(any(rx[k].search(w) for k in ("statement", "clause", "function")),
              f"{name}: keyword {w} not coloured")

# vim itself: the file type is detected and the syntax groups are right
import shutil
import subprocess
import tempfile
vim = shutil.which("vim")
if vim is None:
    check(False, "vim not found: install the Debian package vim (bash scripts/setup.sh does)")
else:
    probes = [("problem tubule", "memStatement"), ("[pN*nm]", "memUnit"),
              ("# the flat patch", "memComment"), ("window(alpha", "memFunction"),
              ("step(alpha", "memFunction"), ("psi' =", "memDeriv"),
              ("tube.end", "memPhaseEnd"), ("sweep r_p", "memStatement"),
              ("\"bending rigidity", "memString"), ("rtol", "memOption")]
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "groups.txt")
        script = os.path.join(tmp, "probe.vim")
        lines = ["let r = []"]
        for text, _ in probes:
            pat = text.replace("\\", "\\\\").replace("'", "''")
            # from the `problem` line on: the header comment quotes code
            lines += ["call cursor(1, 1)", "call search('^problem', 'cW')",
                      f"let p = searchpos('\\V{pat}', 'cW')",
                      "call add(r, synIDattr(synID(p[0], p[1], 1), 'name'))"]
        lines += ["call add(r, &filetype)", f"call writefile(r, '{out}')", "qa!"]
        with open(script, "w") as fp:
            fp.write("\n".join(lines) + "\n")
        cmd = [vim, "-Nu", "NONE", "-i", "NONE", "-es",
               "--cmd", f"set rtp^={os.path.join(src, 'editors', 'vim')}",
               "--cmd", "filetype on", "--cmd", "syntax on",
               "-c", "source " + script, os.path.join(src, "specs", "tubule.mem")]
        subprocess.run(cmd, stdin=subprocess.DEVNULL, capture_output=True, timeout=60)
        got = open(out).read().split("\n") if os.path.exists(out) else []
        check(len(got) > len(probes) and got[len(probes)] == "mem",
              f"vim: *.mem not detected as filetype mem ({got[len(probes):]})")
        for (text, want), g in zip(probes, got):
            check(g == want, f"vim: {text!r} is highlighted as {g!r}, not {want!r}")
        print("vim groups:", dict(zip([t for t, _ in probes], got)))

if fails:
    print(f"plot.editors: {len(fails)} failure(s)")
    sys.exit(1)
print("plot.editors: the vim and TextMate files cover every keyword and built-in")
