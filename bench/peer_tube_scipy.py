#!/usr/bin/env python3
"""Peer for bench/run.sh: the tube constriction sweep of specs/tube.mem
(seed Fig. 2C, Eq. 27) with scipy's solve_bvp: the same equations,
conditions, collar profile, guess and sweep (r_p = 20 -> 4 nm in 80
steps), tolerance given on the command line (the spec's rtol is 1e-5).
Prints the final collar pressure and tension and the final node count;
bench/run.sh times the whole process."""
import sys
import numpy as np
from scipy.integrate import solve_bvp

kappa, R0, Z0, ac, g = 320.0, 20.0, 40.0, 0.05, 20.0
tol = float(sys.argv[1]) if len(sys.argv) > 1 else 1e-5
steps = int(sys.argv[2]) if len(sys.argv) > 2 else 80
L = Z0 / R0


def step(a, a0, gg):
    return 0.5 * (1 + np.tanh(gg * (a - a0)))


def ode(a, Y, p):
    x, y, psi, h, l, lam = Y
    fn = p[0] * (1 - step(a, ac, g))
    s, c = np.sin(psi), np.cos(psi)
    return np.vstack([c / x, s / x, (2 * x * h - s) / x**2, l / x**2,
                      fn + 2 * h * (h**2 + lam) - 2 * h * (h**2 + (h - s / x)**2),
                      0 * a])


def main():
    # the spec's initial mesh: 60 nodes graded with ratio 1.02
    w = 1.02 ** np.arange(59)
    a = np.concatenate([[0], np.cumsum(w)]) / np.sum(w) * L
    xp = 1.0
    Y = np.vstack([1 + (xp - 1) * (1 - step(a, 0.5, 4)), a, np.pi / 2 + 0 * a,
                   0.5 + 0 * a, 0 * a, 0.25 + 0 * a])
    p = [0.0]
    for rp in np.linspace(20, 4, steps + 1):
        xp = rp / R0
        sol = solve_bvp(ode, lambda ya, yb, p: np.array(
            [ya[4], ya[1], ya[2] - np.pi / 2, ya[0] - xp,
             yb[1] - L, yb[0] - 1, yb[2] - np.pi / 2]),
            a, Y, p, tol=tol, max_nodes=200000)
        if not sol.success:
            print("scipy failed at r_p = %g: %s" % (rp, sol.message), file=sys.stderr)
            sys.exit(1)
        a, Y, p = sol.x, sol.y, sol.p
    print("p_collar %.10g" % (p[0] * kappa / R0**3))
    print("tension %.10g" % (Y[5][0] * kappa / R0**2))
    print("nodes %d" % len(a))


main()
