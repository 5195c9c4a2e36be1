#!/usr/bin/env python3
"""bench/bench.py -- the benchmark driver of bench/run.sh (issue 10).

Per case it times memc's program and a peer, whole processes, in
interleaved pairs (the order alternates, A B then B A, so a drift in the
machine's load hits both), and prints the median wall and CPU (user + sys
of the child, from wait4) of each, the median of the per-pair ratios, the
nodes or intervals used and the error of the key outputs against a
converged reference computed in this run (memc at a tight tolerance).

Usage: bench.py WORK MEMC [--runs N] [--peer-runs N] [--cases a,b,...]
  WORK  a scratch directory (programs, peers and outputs go there)
  MEMC  the memc compiler to use
Only public tools: Python 3 with numpy (Debian python3-numpy), scipy,
gfortran and AUTO-07p (Debian auto-07p), the shell.
"""
import argparse, csv, os, platform, statistics, subprocess, sys, time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
PY = "/usr/bin/python3"
AUTO_LIB = "/usr/lib/auto-07p/lib"


def sh(cmd, cwd=None, env=None, out=None):
    r = subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE,
                       stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.exit("bench: %s failed (%d):\n%s%s" % (" ".join(cmd), r.returncode,
                                                   r.stdout[-2000:], r.stderr[-2000:]))
    return r.stdout


def timed(cmd, cwd, env, ok=(0,)):
    """Run once; (wall s, cpu s) of the whole process (exit status in ok)."""
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE)
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    err = p.stderr.read().decode(errors="replace")
    p.stderr.close()
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode not in ok:
        sys.exit("bench: %s failed (%d): %s" % (" ".join(cmd), p.returncode, err[-2000:]))
    return wall, ru.ru_utime + ru.ru_stime


def pair(a, b, runs):
    """Interleaved runs of a = (cmd, cwd, env) and b; lists of (wall, cpu)."""
    ra, rb = [], []
    for i in range(runs):
        if i % 2 == 0:
            ra.append(timed(*a)); rb.append(timed(*b))
        else:
            rb.append(timed(*b)); ra.append(timed(*a))
    return ra, rb


def med(xs):
    return statistics.median(xs)


def fmax_interp(zs, Fs):
    """The maximum of F(z) by the parabola through the largest sample and
    its two neighbours (the same rule for every solver, on the same grid)."""
    i = max(range(len(Fs)), key=lambda k: Fs[k])
    i = min(max(i, 1), len(Fs) - 2)
    f0, f1, f2 = Fs[i - 1], Fs[i], Fs[i + 1]
    d = f0 - 2 * f1 + f2
    return f1 - (f2 - f0) ** 2 / (8 * d) if d < 0 else f1


def read_csv(path, cols):
    with open(path) as f:
        rows = list(csv.reader(f))
    head = [h.split(" [")[0] for h in rows[0]]
    idx = [head.index(c) for c in cols]
    return [[float(r[i]) for i in idx] for r in rows[1:]]


def table_nodes(text):
    """Last and largest node count from a memc summary table."""
    lines = [l.split() for l in text.splitlines() if l.strip()]
    head = lines[0]
    k = head.index("nodes")
    vals = [int(l[k]) for l in lines[1:] if len(l) == len(head) and l[0].isdigit()]
    return vals[-1], max(vals)


def report(name, peer, ra, rb, extra):
    wa, ca = med([x[0] for x in ra]), med([x[1] for x in ra])
    wb, cb = med([x[0] for x in rb]), med([x[1] for x in rb])
    rw = med([b[0] / a[0] for a, b in zip(ra, rb)])
    rc = med([b[1] / a[1] for a, b in zip(ra, rb)])
    print("\n== %s: memc vs %s (%d interleaved pairs)" % (name, peer, len(ra)))
    print("  %-26s wall %8.4f s   cpu %8.4f s" % ("memc", wa, ca))
    print("  %-26s wall %8.4f s   cpu %8.4f s" % (peer, wb, cb))
    print("  ratio %s / memc (median of pairs): wall %.2fx  cpu %.2fx" % (peer, rw, rc))
    for line in extra:
        print("  " + line)
    return dict(case=name, peer=peer, memc_wall=wa, memc_cpu=ca, peer_wall=wb,
                peer_cpu=cb, ratio_wall=rw, ratio_cpu=rc)


def err_line(label, ref, vals):
    s = "  ".join("%s %.10g (err %+.2e)" % (k, v, v - ref) for k, v in vals)
    return "%s: reference %.10g; %s" % (label, ref, s)


def build_auto(work):
    d = os.path.join(work, "auto")
    os.makedirs(d, exist_ok=True)
    for f in ("tether.f90", "c.tether"):
        with open(os.path.join(HERE, "auto", f)) as src, open(os.path.join(d, f), "w") as dst:
            dst.write(src.read())
    objs = sorted(os.path.join(AUTO_LIB, f) for f in os.listdir(AUTO_LIB) if f.endswith(".o"))
    sh(["gfortran", "-O2", "-fopenmp", "-std=legacy", "-c", "tether.f90", "-o", "tether.o"], cwd=d)
    sh(["gfortran", "-O2", "-fopenmp", "tether.o"] + objs + ["-o", "tether.exe"], cwd=d)
    with open(os.path.join(d, "c.tether")) as src, open(os.path.join(d, "fort.2"), "w") as dst:
        dst.write(src.read())
    return d


def read_auto(d):
    """(z, A) of every point of AUTO's fort.7, and NTST."""
    zs, As, ntst = [], [], None
    with open(os.path.join(d, "fort.7")) as f:
        for line in f:
            w = line.split()
            if not w:
                continue
            if w[0] == "0":
                if "NTST=" in w:
                    ntst = int(w[w.index("NTST=") + 1])
                continue
            zs.append(float(w[4]))
            As.append(float(w[-1]))
    return zs, As, ntst


def tether_force(A):
    import math
    g, aF, kappa, R0 = 4000.0, 5e-5, 20.0, 200.0
    lc = lambda u: abs(u) + math.log1p(math.exp(-2 * abs(u))) - math.log(2.0)
    intf = (lc(g * aF) - lc(g * (0.5 - aF)) + 0.5 * g) / (2 * g * aF)
    return 2 * math.pi * kappa / R0 * A * intf


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("work")
    ap.add_argument("memc")
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--peer-runs", type=int, default=3)
    ap.add_argument("--cases", default="tether_auto,tether_scipy,tube_scipy,tubule_scipy")
    ap.add_argument("--scipy-tether-tol", default="1e-3")
    ap.add_argument("--scipy-tubule-tols", default="1e-5,1e-3",
                    help="scipy tolerances tried in turn for tubule_scipy (the spec's first)")
    a = ap.parse_args()
    work = os.path.abspath(a.work)
    os.makedirs(work, exist_ok=True)
    cases = a.cases.split(",")
    env1 = dict(os.environ, OMP_NUM_THREADS="1")
    print("machine: %s, %s, %d cpus; %s" % (platform.node(), platform.processor() or platform.machine(),
                                           os.cpu_count(), time.strftime("%Y-%m-%d %H:%M %Z")))
    try:
        print("load average: %.2f %.2f %.2f" % os.getloadavg())
    except OSError:
        pass
    progs = {}
    for spec in ("pull", "tube", "tubule"):
        exe = os.path.join(work, spec)
        sh([a.memc, os.path.join(ROOT, "specs", spec + ".mem"), "-o", exe])
        progs[spec] = exe
    results = []

    if "tether_auto" in cases or "tether_scipy" in cases:
        pull = progs["pull"]
        # converged reference and memc's own outputs (untimed runs)
        sh([pull, "--quiet", "--no-h5", "--tol", "1e-9", "--csv", os.path.join(work, "pull_ref.csv")])
        ref = read_csv(os.path.join(work, "pull_ref.csv"), ["z", "F_pN"])
        F150_ref, Fmax_ref = ref[-1][1], fmax_interp([r[0] for r in ref], [r[1] for r in ref])
        tab = sh([pull, "--no-h5", "--csv", os.path.join(work, "pull.csv")])
        mine = read_csv(os.path.join(work, "pull.csv"), ["z", "F_pN"])
        nlast, nmax = table_nodes(tab)
        memc_F150, memc_Fmax = mine[-1][1], fmax_interp([r[0] for r in mine], [r[1] for r in mine])
        memc_cmd = ([pull, "--quiet", "--h5", os.path.join(work, "pull.h5")], work, env1)

    if "tether_auto" in cases:
      try:
        d = build_auto(work)
        auto_cmd = ([os.path.join(d, "tether.exe")], d, env1)
        timed(*auto_cmd)
        zs, As, ntst = read_auto(d)
        Fs = [tether_force(x) for x in As]
        ra, rb = pair(memc_cmd, auto_cmd, a.runs)
        results.append(report("tether sweep (specs/pull.mem, 151 steps to 150 nm, default run, HDF5 on)",
                              "AUTO-07p NTST=%d NCOL=4" % ntst, ra, rb, [
            "memc: %d nodes at 150 nm (at most %d); AUTO: %d intervals x 4 collocation points" % (nlast, nmax, ntst),
            err_line("F(150 nm) [pN]", F150_ref, [("memc", memc_F150), ("AUTO", Fs[-1])]),
            err_line("F max [pN]", Fmax_ref, [("memc", memc_Fmax), ("AUTO", fmax_interp(zs, Fs))]),
            "(reference: memc --tol 1e-9 on the same z grid; AUTO's last point is z = %.6f)" % zs[-1]]))
      except SystemExit as e:
        print("\n== tether vs AUTO-07p: FAILED: %s" % e)

    if "tether_scipy" in cases:
      try:
        tol = a.scipy_tether_tol
        peer = ([PY, os.path.join(HERE, "peer_tether_scipy.py"), tol], work, env1)
        out = sh(peer[0], env=env1)
        vals = dict(l.split()[:2] for l in out.splitlines() if l.strip())
        # no tolerance works for both: scipy exceeds 200000 nodes at z = 1 nm
        # for rtol <= 2e-4, memc stops at z = 75 nm (a continuity check)
        # for 3e-4 .. 1e-3; so memc's default run (the spec's rtol) against
        # scipy at TOL, with both errors printed
        mt, nl = mine, nlast
        mcmd = memc_cmd
        ra, rb = pair(mcmd, peer, a.peer_runs)
        results.append(report("tether sweep: memc default run vs scipy at rtol %s "
                              "(no common rtol works, see bench/README.md)" % tol, "scipy solve_bvp", ra, rb, [
            "nodes at 150 nm: memc %d, scipy %s" % (nl, vals.get("scipy_nodes")),
            err_line("F(150 nm) [pN]", F150_ref, [("memc", mt[-1][1]), ("scipy", float(vals["scipy_F150"]))]),
            err_line("F max [pN]", Fmax_ref, [("memc", fmax_interp([r[0] for r in mt], [r[1] for r in mt])),
                                              ("scipy", float(vals["scipy_Fmax"]))])]))
      except SystemExit as e:
        print("\n== tether vs scipy at rtol %s: FAILED: %s" % (a.scipy_tether_tol, e))

    if "tube_scipy" in cases:
      try:
        tube = progs["tube"]
        # the spec's default run is a continuation to r_p = 1 nm through
        # the S-folds; the peer's sweep is 20 -> 4 nm in 80 steps, so
        # memc runs that same sweep (at the spec's tolerance)
        swp = ["--sweep", "r_p=20:4:80"]
        sh([tube, "--quiet", "--no-h5", "--tol", "1e-9", "--csv", os.path.join(work, "tube_ref.csv")] + swp)
        ref = read_csv(os.path.join(work, "tube_ref.csv"), ["p_collar", "tension"])[-1]
        tab = sh([tube, "--no-h5", "--csv", os.path.join(work, "tube.csv")] + swp)
        mine = read_csv(os.path.join(work, "tube.csv"), ["p_collar", "tension"])[-1]
        nl, _ = table_nodes(tab)
        peer = ([PY, os.path.join(HERE, "peer_tube_scipy.py"), "1e-5"], work, env1)
        out = sh(peer[0], env=env1)
        vals = dict(l.split()[:2] for l in out.splitlines() if l.strip())
        mcmd = ([tube, "--quiet", "--h5", os.path.join(work, "tube.h5")] + swp, work, env1)
        ra, rb = pair(mcmd, peer, a.peer_runs)
        # the same, without the HDF5 file: how much of the run the file
        # is, in the same interleaving (not a target: the default run
        # writes it)
        nra, nrb = pair(([tube, "--quiet", "--no-h5"] + swp, work, env1), peer,
                        a.peer_runs)
        nca = med([x[1] for x in nra])
        nratio = med([b[1] / x[1] for x, b in zip(nra, nrb)])
        results.append(report("tube constriction sweep (specs/tube.mem --sweep r_p=20:4:80, the spec's rtol 1e-5, HDF5 on)",
                              "scipy solve_bvp", ra, rb, [
            "without the HDF5 file (--no-h5, interleaved likewise, for scale): memc cpu %.4f s, ratio cpu %.2fx" % (nca, nratio),
            "nodes at 4 nm: memc %d, scipy %s" % (nl, vals.get("nodes")),
            err_line("p_collar(4 nm) [pN/nm^2]", ref[0], [("memc", mine[0]), ("scipy", float(vals["p_collar"]))]),
            err_line("tension(4 nm) [pN/nm]", ref[1], [("memc", mine[1]), ("scipy", float(vals["tension"]))])]))
      except SystemExit as e:
        print("\n== tube vs scipy: FAILED: %s" % e)

    if "tubule_scipy" in cases:
      try:
        tub = progs["tubule"]
        # the peer first (untimed, it may stop early): exit 0 the whole
        # run, 3 the main sweep stopped (memc then runs the same range),
        # 4 the pull stage failed (then the next, looser tolerance)
        for ptol in a.scipy_tubule_tols.split(","):
            pcmd = [PY, os.path.join(HERE, "peer_tubule_scipy.py"), ptol]
            t0 = time.perf_counter()
            r = subprocess.run(pcmd, env=env1, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            pw = time.perf_counter() - t0
            vals = dict(l.split()[:2] for l in r.stdout.splitlines() if len(l.split()) >= 2)
            if r.returncode != 4:
                break
            print("\n== tubule vs scipy at rtol %s: scipy FAILED in the pull stage: converged up to yp = %s nm, "
                  "no solution at yp = %s nm (nor after 6 halvings of that step) within 30000 nodes; "
                  "%.1f s to the failure, %s nodes at the last converged yp"
                  % (ptol, vals.get("pull_reached"), vals.get("pull_failed_at"), pw, vals.get("nodes")))
        keys = ["radius_nm", "p_collar", "F_axial_pN", "E_bend"]
        tab = sh([tub, "--no-h5", "--csv", os.path.join(work, "tubule.csv")])
        full = read_csv(os.path.join(work, "tubule.csv"), ["r_p"] + keys)
        if r.returncode == 4:
            pass
        elif r.returncode in (0, 3):
            swp, where = [], "3 nm (the default run)"
            if r.returncode == 3:
                # the same range as the peer: from memc's rest radius to where
                # the peer stopped, in the same step size
                rr, reached = full[0][0], float(vals["reached"])
                n = max(1, int(round(60 * (rr - reached) / (rr - 3.0))))
                swp = ["--sweep", "r_p=%.10g:%.10g:%d" % (rr, reached, n)]
                where = "%.4g nm (scipy stops there; memc --sweep %s)" % (reached, swp[1])
                tab = sh([tub, "--no-h5", "--csv", os.path.join(work, "tubule.csv")] + swp)
            mine = read_csv(os.path.join(work, "tubule.csv"), keys)[-1]
            sh([tub, "--quiet", "--no-h5", "--tol", "1e-8", "--csv", os.path.join(work, "tubule_ref.csv")] + swp)
            ref = read_csv(os.path.join(work, "tubule_ref.csv"), keys)[-1]
            nl, _ = table_nodes(tab)
            mcmd = ([tub, "--quiet", "--h5", os.path.join(work, "tubule.h5")] + swp, work, env1)
            peer = (pcmd, work, env1, (0, 3))
            ra, rb = pair(mcmd, peer, a.peer_runs)
            results.append(report("whole tubule (specs/tubule.mem: pull to 300 nm, sweep to %s; memc at the spec's "
                                  "rtol 1e-5, HDF5 on; scipy at rtol %s)" % (where, ptol), "scipy solve_bvp", ra, rb, [
                "nodes at the last step: memc %d, scipy %s" % (nl, vals.get("nodes")),
                err_line("p_collar [pN/nm^2]", ref[1], [("memc", mine[1]), ("scipy", float(vals["p_collar"]))]),
                err_line("E_bend [pN nm]", ref[3], [("memc", mine[3]), ("scipy", float(vals["E_bend"]))]),
                "radius_nm: memc %.10g scipy %s; F_axial_pN: reference %.10g memc %.10g scipy %s"
                % (mine[0], vals["radius_nm"], ref[2], mine[2], vals["F_axial_pN"]),
                "(reference: memc --tol 1e-8 on the same r_p grid)"]))
        else:
            sys.exit("peer failed (%d): %s" % (r.returncode, r.stderr[-1000:]))
      except SystemExit as e:
        print("\n== tubule vs scipy: FAILED: %s" % e)

    print("\nsummary (peer time / memc time, median of interleaved pairs):")
    for r in results:
        print("  %-60.60s %-24s wall %6.2fx cpu %6.2fx" % (r["case"], r["peer"], r["ratio_wall"], r["ratio_cpu"]))


main()
