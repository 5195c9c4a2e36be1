#!/usr/bin/env python3
"""specgen.py -- random valid specs through the whole spec-to-program path.

    specgen.py --memc MEMC [-n COUNT] [-s SEED] [-a ARGLISTS] [-k]

Writes COUNT random specs (1-3 states, 0-3 parameters, 0-1 unknowns, 1-2
phases, lets and outputs with random expressions, hostile doc strings and
units), compiles each with MEMC and runs the program with ARGLISTS random
argument lists.  Fails (exit 1) when memc crashes, calls something a bug in
memc, or when a program crashes, prints a sanitizer report, or exits with
anything but 0, 1, 2.  A spec memc rejects with an ordinary error is fine
(a random one may be singular or ill-posed); so is a solve that fails.
"""
import argparse, os, random, subprocess, sys, tempfile

FUNCS1 = ["sin", "cos", "tanh", "exp", "atan", "sqrt", "abs", "log"]
HOSTILE = ['*/ ??/ %n', '/* \\ ??=', "%s%n%x", "\\", "a\tb", "??/", "*/"]

def expr(r, names, depth=0):
    if depth > 3 or r.random() < 0.3:
        return r.choice(names + ["%g" % r.uniform(-3, 3), "pi", "1"])
    k = r.random()
    a, b = expr(r, names, depth + 1), expr(r, names, depth + 1)
    if k < 0.5:
        return "(%s %s %s)" % (a, r.choice("+-*"), b)
    if k < 0.6:
        return "(%s)/(2 + %s^2)" % (a, b)
    if k < 0.9:
        f = r.choice(FUNCS1)
        if f in ("sqrt", "log"):
            return "%s(1 + %s^2)" % (f, a)
        return "%s(%s)" % (f, a)
    return "pow(%s, 2)" % a

def spec(r, i):
    n = r.randint(1, 3)
    st = ["y%d" % j for j in range(n)]
    pars = ["k%d" % j for j in range(r.randint(0, 3))]
    m = r.randint(1, 2)
    unk = r.random() < 0.3 and m == 2
    doc = lambda: '"%s"' % r.choice(HOSTILE)
    unit = lambda: "[%s]" % r.choice(["nm", "pN/nm^2", "*/ ??/", "%n", "1/um"])
    L = ['problem g%d %s' % (i, doc()), "indep t %s" % unit()]
    for p in pars:
        L.append("param %s = %g %s %s" % (p, r.uniform(0.1, 2), unit(), doc()))
    if unk:
        L.append("unknown L = 1 %s" % doc())
    L.append("state " + ", ".join("%s %s" % (s, doc()) for s in st))
    base = st + pars + ["t"]
    if r.random() < 0.5:
        L.append("let w = %s" % expr(r, base))
        base = base + ["w"]
    L.append("phase a: t in [0, 1] nodes %d" % r.randint(3, 12))
    if m == 2:
        L.append("phase b: %s nodes 6" %
                 ("length L" if unk else "t in [a.end, 2]"))
        L.append("interface a|b: continuous")
    small = pars + ["1"]
    for s in st:  # linear-ish, well posed: y' = -c y + small forcing
        L.append("%s' = -(1 + %s^2)*%s + 0.1*%s" %
                 (s, r.choice(small), s, expr(r, base)))
    for j, s in enumerate(st):
        L.append("at a.start: %s = %g" % (s, r.uniform(-1, 1)))
    if unk:
        L.append("at b.end: %s = %s(a.end)" % (st[0], st[0]))
    L.append("guess " + ", ".join("%s = 0" % s for s in st))
    L.append("output o1 %s = %s(a.end)" % (unit(), st[0]))
    L.append("output o2 = integral(%s)" % st[-1])
    if pars and r.random() < 0.5:
        L.append("sweep %s from 0.5 to 1.5 steps %d" % (pars[0], r.randint(1, 5)))
    return "\n".join(L) + "\n", pars

def args(r, pars):
    names = pars + ["y0", "t", "nope", "L"]
    opts = []
    for _ in range(r.randint(0, 4)):
        k = r.random()
        nm = r.choice(names)
        v = r.choice(["1", "0.5", "-2", "1e-400", "1e999", "nan", "x", ""])
        if k < 0.3:
            opts += ["--set", "%s=%s" % (nm, v)]
        elif k < 0.5:
            opts += ["--sweep", "%s=%s:%s:%d" % (nm, v, r.choice(["1", "2"]),
                                                r.randint(-1, 4))]
        elif k < 0.6:
            opts += ["--continue", "%s=0:1" % nm]
        elif k < 0.7:
            opts += [r.choice(["--tol", "--atol", "--max-nodes"]), v]
        elif k < 0.8:
            opts += ["--csv", r.choice(["o.csv", "-", "g.h5", "./o.csv"])]
        else:
            opts.append(r.choice(["--no-sweep", "-q", "--no-h5", "--switch",
                                  "--help", "--bogus", "--h5=x.h5"]))
    return opts

def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--memc", required=True)
    ap.add_argument("-n", type=int, default=10)
    ap.add_argument("-s", type=int, default=1)
    ap.add_argument("-a", type=int, default=4)
    ap.add_argument("-k", action="store_true", help="keep the work dir")
    o = ap.parse_args()
    o.memc = os.path.abspath(o.memc)  # the specs run in their own folders
    r = random.Random(o.s)
    work = tempfile.mkdtemp(prefix="memc-specgen-")
    env = dict(os.environ, TMPDIR=work,
               ASAN_OPTIONS="detect_leaks=1:abort_on_error=1",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")
    bad = built = runs = 0
    for i in range(o.n):
        text, pars = spec(r, i)
        d = os.path.join(work, "s%d" % i)
        os.mkdir(d)
        with open(os.path.join(d, "g.mem"), "w") as f:
            f.write(text)
        p = subprocess.run([o.memc, "g.mem", "-o", "g"], cwd=d, env=env,
                           capture_output=True, text=True, timeout=300)
        msg = p.stdout + p.stderr
        if p.returncode not in (0, 1) or "a bug in memc" in msg or \
                "Sanitizer" in msg:
            print("FAIL: memc on %s/g.mem: exit %d\n%s" % (d, p.returncode, msg))
            bad += 1
            continue
        if p.returncode != 0:
            continue
        built += 1
        for _ in range(o.a):
            a = args(r, pars)
            q = subprocess.run(["./g"] + a, cwd=d, env=env, capture_output=True,
                               text=True, timeout=300)
            runs += 1
            out = q.stdout + q.stderr
            if q.returncode not in (0, 1, 2) or "Sanitizer" in out or \
                    "runtime error" in out:
                print("FAIL: %s/g %s: exit %d\n%s" %
                      (d, " ".join(a), q.returncode, out[-3000:]))
                bad += 1
    print("specgen: %d specs, %d built, %d runs, %d failures (work %s)" %
          (o.n, built, runs, bad, work))
    if not bad and not o.k:
        subprocess.run(["rm", "-rf", work])
    return 1 if bad else 0

if __name__ == "__main__":
    sys.exit(main())
