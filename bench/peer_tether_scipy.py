#!/usr/bin/env python3
"""Peer for bench/tether.sh: the tether of seed Fig. S1 (specs/pull.mem)
solved with scipy's solve_bvp, the same equations, conditions, guess and
sweep (z = 0..150 nm in 150 steps), tolerance given on the command line.
Prints the time of the sweep and the final force, so the benchmark can
report a ratio measured in the same run."""
import sys, time
import numpy as np
from scipy.integrate import solve_bvp

kappa, sigma, R0, aF, g, x0 = 20.0, 0.1, 200.0, 5e-5, 4000.0, 1e-4
lam0 = sigma * R0**2 / kappa
tol = float(sys.argv[1]) if len(sys.argv) > 1 else 1e-3
steps = int(sys.argv[2]) if len(sys.argv) > 2 else 150


def fden(a):
    return 0.5 * (1 - np.tanh(g * (a - aF))) / aF


def ode(a, Y, p):
    x, y, psi, h, l, lam = Y
    f = p[0] * fden(a)
    s, c = np.sin(psi), np.cos(psi)
    return np.vstack([c / x, s / x, (2 * x * h - s) / x**2, l / x**2,
                      f * c + 2 * h * (h**2 + lam) - 2 * h * (h**2 + (h - s / x)**2),
                      -f * s / x])


def main():
    a = 0.5 * np.linspace(0, 1, 400)**4
    Y = np.vstack([np.sqrt(2 * a + x0**2), 0 * a, 0 * a, 0 * a, 0 * a, lam0 + 0 * a])
    p = [0.0]
    # integral of the density over [0, 0.5] (closed form of the tanh integral)
    def logcosh(u):
        u = abs(u)
        return u + np.log1p(np.exp(-2 * u)) - np.log(2.0)
    intf = (logcosh(g * aF) - logcosh(g * (0.5 - aF)) + 0.5 * g) / (2 * g * aF)
    t0 = time.perf_counter()
    F = float("nan")
    Fs = []
    for z in np.linspace(0, 150, steps + 1):
        sol = solve_bvp(ode, lambda ya, yb, p: np.array(
            [ya[0] - x0, ya[2], ya[4], ya[1] - z / R0, yb[1], yb[2], yb[5] - lam0]),
            a, Y, p, tol=tol, max_nodes=200000)
        if not sol.success:
            print("scipy failed at z = %g: %s" % (z, sol.message), file=sys.stderr)
            sys.exit(1)
        a, Y, p = sol.x, sol.y, sol.p
        F = 2 * np.pi * kappa / R0 * p[0] * intf
        Fs.append(F)
    t = time.perf_counter() - t0
    print("scipy_seconds %.4f" % t)
    print("scipy_F150 %.10g" % F)
    print("scipy_nodes %d" % len(a))
    # the force maximum over the sweep, by the parabola through the
    # largest sample and its neighbours (as bench/bench.py does for all)
    i = int(np.argmax(Fs))
    i = min(max(i, 1), len(Fs) - 2)
    f0, f1, f2 = Fs[i - 1], Fs[i], Fs[i + 1]
    d = f0 - 2 * f1 + f2
    print("scipy_Fmax %.10g" % (f1 - (f2 - f0)**2 / (8 * d) if d < 0 else f1))


main()
