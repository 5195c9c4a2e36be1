#!/usr/bin/env python3
"""Peer for bench/run.sh: the whole-tubule run of specs/tubule.mem (seed
Fig. 2E, Eq. 25) with scipy's solve_bvp.  The same equations, conditions,
profiles, guess, stage and sweep:

  stage pull: p_c fixed at 0, r_p solved for, yp swept 0 -> 300 nm in
              60 steps from the flat-patch guess;
  main sweep: r_p from the rest radius the pull left down to R_END nm
              (the spec: 3) in STEPS steps (the spec: 60), p_c solved for.

solve_bvp has one interval and one mesh, so the three phases (tip
[0, a_tip], tube [a_tip, a_bp], base [a_bp, a_tot] in alpha) are mapped
onto s in [0, 1], alpha = start + s * length, as one 18-state system (6
states per phase, each derivative scaled by its phase's length) with the
continuity of all six states at both interfaces as boundary conditions.
The unknown parameters are (F_a, p_c) in the main sweep and (F_a, r_p) in
the pull.  The initial mesh is the union of the three phases' initial
meshes of the spec (nodes and cluster grading) mapped onto s.

Usage: peer_tubule_scipy.py [TOL [R_END [STEPS]]]   (defaults 1e-5 3 60)
Prints the key outputs at the last step (radius_nm, p_collar, F_axial_pN,
E_bend) and the final node count; if a step of the main sweep fails it
prints the outputs of the last converged step, `failed_at R` and exits
with status 3; if the pull fails, `pull_reached YP`, `pull_failed_at YP`
and exits with status 4.
bench/run.sh times the whole process."""
import sys
import numpy as np
from scipy.integrate import solve_bvp

kappa, R0, sigma = 320.0, 20.0, 0.2
a_tot, a_bp, a_rad, a_ax, g, x_tip, a_tip = 50.0, 5.0, 0.1, 0.1, 20.0, 1e-4, 2.0
lam0 = sigma * R0**2 / kappa
PH = [(0.0, a_tip), (a_tip, a_bp), (a_bp, a_tot)]    # tip, tube, base
tol = float(sys.argv[1]) if len(sys.argv) > 1 else 1e-5
r_end = float(sys.argv[2]) if len(sys.argv) > 2 else 3.0
steps = int(sys.argv[3]) if len(sys.argv) > 3 else 60
verbose = "-v" in sys.argv


def step(x, x0, gg):          # memc's step(): docs/language.md
    return 0.5 * (1 + np.tanh(gg * (x - x0)))


def window(x, a, b, gg):      # memc's window()
    return 0.5 * (np.tanh(gg * (x - a)) - np.tanh(gg * (x - b)))


def f_ax(al, F_a):
    return F_a * (1 - step(al, a_ax, g)) / a_ax


def rhs(al, Y, F_a, p_c):
    x, y, psi, h, l, lam = Y
    fa = f_ax(al, F_a)
    fp = -p_c * window(al, a_bp - a_rad, a_bp, g)
    s, c = np.sin(psi), np.cos(psi)
    return [c / x, s / x, (2 * x * h - s) / x**2, l / x**2,
            fa * c + fp + 2 * h * (h**2 + lam) - 2 * h * (h**2 + (h - s / x)**2),
            -fa * s / x]


def ode_factory(pull):
    def ode(s, Y, p):
        F_a, p_c = (p[0], 0.0) if pull else (p[0], p[1])
        out = []
        for k, (a0, a1) in enumerate(PH):
            L = a1 - a0
            out += [L * d for d in rhs(a0 + s * L, Y[6 * k:6 * k + 6], F_a, p_c)]
        return np.vstack(out)
    return ode


def bc_factory(pull, yp, rp):
    def bc(ya, yb, p):
        xp = (p[1] if pull else rp) / R0
        return np.concatenate([
            [ya[0] - x_tip, ya[2], ya[4], ya[1] - yp / R0],  # tip.start
            yb[0:6] - ya[6:12],                               # tip.end = tube.start
            yb[6:12] - ya[12:18],                             # tube.end = base.start
            [yb[6] - xp],                                     # tube.end: x = r_p / R0
            [yb[14], yb[13], yb[17] - lam0]])                 # base.end: psi, y, lam
    return bc


def graded(n, c):
    """memc's initial mesh of a phase on [0, 1]: n nodes, neighbouring
    intervals in the ratio 1 + c (towards the start for c > 0)."""
    if c == 0:
        return np.linspace(0, 1, n)
    w = (1 + c) ** np.arange(n - 1)
    return np.concatenate([[0], np.cumsum(w)]) / np.sum(w)


GL_X, GL_W = np.polynomial.legendre.leggauss(5)


def integral(sol, fn):
    """Integral over alpha of fn(alpha, Y_phase) over all three phases:
    5-point Gauss on every mesh interval of the solution's interpolant."""
    s = sol.x
    mid, half = 0.5 * (s[1:] + s[:-1]), 0.5 * (s[1:] - s[:-1])
    q = (mid[:, None] + half[:, None] * GL_X[None, :]).ravel()
    w = (half[:, None] * GL_W[None, :]).ravel()
    Yq = sol.sol(q)
    tot = 0.0
    for k, (a0, a1) in enumerate(PH):
        tot += (a1 - a0) * np.sum(w * fn(a0 + q * (a1 - a0), Yq[6 * k:6 * k + 6]))
    return tot


def outputs(sol, p, pull):
    F_a, p_c = (p[0], 0.0) if pull else (p[0], p[1])
    return dict(
        radius_nm=R0 * sol.y[6][-1],
        p_collar=p_c * kappa / R0**3,
        F_axial_pN=2 * np.pi * kappa / R0 * integral(sol, lambda al, Y: f_ax(al, F_a)),
        E_bend=2 * np.pi * kappa * integral(sol, lambda al, Y: Y[3]**2))


def show(o, nodes):
    for k in ("radius_nm", "p_collar", "F_axial_pN", "E_bend"):
        print("%s %.10g" % (k, o[k]))
    print("nodes %d" % nodes)


def solve(pull, yp, rp, s, Y, p):
    try:
        return solve_bvp(ode_factory(pull), bc_factory(pull, yp, rp), s, Y, p,
                         tol=tol, max_nodes=30000)   # the spec's max_nodes
    except (MemoryError, RuntimeError, np.linalg.LinAlgError):
        return None     # splu gives up on a diverged Newton iterate


def sweep(pull, values, state, fix):
    """Natural-parameter continuation over the planned values, each from
    the previous converged solution; a failed step is halved up to 6 times
    and the step size recovered after a success, as memc's sweep does
    (runtime/src/sweep.c; intermediate values only serve as guesses).
    Yields each planned value and its solution; None when a value failed."""
    s, Y, p = state
    cur = values[0]
    first = True
    for T in values:
        d, halv = T - cur, 0
        while True:
            v = T if first or abs(T - (cur + d)) <= 1e-12 * (abs(T) + abs(d)) else cur + d
            sol = solve(pull, *fix(v), s, Y, p)
            if sol is not None and sol.success:
                s, Y, p, cur, first = sol.x, sol.y, sol.p, v, False
                if v == T:
                    break
                d = min(2 * d, T - cur) if d > 0 else max(2 * d, T - cur)
                halv = max(halv - 1, 0)
                continue
            halv += 1
            if first or halv > 6:
                yield T, None
                return
            d *= 0.5
        yield T, sol


def main():
    s = np.unique(np.concatenate([graded(100, 0.08), graded(60, 0.0), graded(60, 0.05)]))
    s = s[np.concatenate([[True], np.diff(s) > 1e-9])]   # drop (near-)duplicates
    s[-1] = 1.0
    Y = []
    for a0, a1 in PH:       # the flat patch (the spec's guess)
        al = a0 + s * (a1 - a0)
        Y += [np.sqrt(2 * al + x_tip**2), 0 * s, 0 * s, 0 * s, 0 * s, lam0 + 0 * s]
    Y = np.vstack(Y)
    # stage pull: unknowns (F_a, r_p); r_p starts at the parameter's default
    state = (s, Y, np.array([0.0, 20.0]))
    yp_ok = None
    for yp, sol in sweep(True, np.linspace(0, 300, 61), state, lambda v: (v, None)):
        if sol is None:
            print("scipy failed in the pull at yp = %g" % yp, file=sys.stderr)
            print("pull_reached %.10g" % yp_ok)
            print("pull_failed_at %.10g" % yp)
            print("nodes %d" % len(state[0]))
            sys.exit(4)
        state, yp_ok = (sol.x, sol.y, sol.p), yp
        if verbose:
            print("pull yp %g r_p %.8g F_a %.8g nodes %d" % (yp, sol.p[1], sol.p[0], len(sol.x)),
                  file=sys.stderr)
    r_rest = state[2][1]
    print("r_rest %.10g" % r_rest)
    last = None
    state = (state[0], state[1], np.array([state[2][0], 0.0]))
    for rp, sol in sweep(False, np.linspace(r_rest, r_end, steps + 1), state,
                         lambda v: (300.0, v)):
        if sol is None:
            print("scipy failed at r_p = %.10g" % rp, file=sys.stderr)
            if last is None:
                sys.exit(1)
            print("reached %.10g" % last[2])
            show(*last[:2])
            print("failed_at %.10g" % rp)
            sys.exit(3)
        last = (outputs(sol, sol.p, False), len(sol.x), rp)
        if verbose:
            o = last[0]
            print("r_p %.8g p_collar %.8g F_axial %.8g E_bend %.8g nodes %d" %
                  (rp, o["p_collar"], o["F_axial_pN"], o["E_bend"], len(sol.x)), file=sys.stderr)
    print("reached %.10g" % last[2])
    show(*last[:2])


main()
