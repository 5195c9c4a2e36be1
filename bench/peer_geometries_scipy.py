#!/usr/bin/env python3
"""Independent cross-check of specs/tube.mem and specs/cap.mem: the same
equations (seed Eq. 20 with a follower collar pressure), conditions (Eq. 27,
Eq. 28) and collar profile 1 - step(alpha, a_c, g), solved with scipy's
solve_bvp from the resting shapes down to x_p = 0.76 (r_p = 15.2 nm).
Prints p* (= 25 p_collar for kappa = 320 pN nm, R0 = 20 nm), the
nondimensional tension and the bending energy; tests/geometries/cases.txt
records these numbers (case tube_scipy, cap_scipy)."""
import numpy as np
from scipy.integrate import solve_bvp

g, kappa = 20.0, 320.0


def rhs(a, Y, fn):
    x, y, psi, h, l, lam = Y
    s, c = np.sin(psi), np.cos(psi)
    return np.vstack([c / x, s / x, (2 * x * h - s) / x**2, l / x**2,
                      fn + 2 * h * (h**2 + lam) - 2 * h * (h**2 + (h - s / x)**2), 0 * a])


def energy(a, h):  # Simpson-free: trapezoid on the final (fine) mesh
    return 2 * np.pi * kappa * np.trapz(h**2, a)


def run(kind, ac=0.1, xp_end=0.76, steps=24, tol=1e-6):
    W = lambda a: 0.5 * (1 - np.tanh(g * (a - ac)))
    ode = lambda a, Y, p: rhs(a, Y, p[0] * W(a))
    if kind == "tube":
        a = np.linspace(0, 2.0, 50)
        Y = np.vstack([1 + 0 * a, a, np.pi / 2 + 0 * a, 0.5 + 0 * a, 0 * a, 0.25 + 0 * a])
        bcf = lambda xp: (lambda ya, yb, p: np.array(
            [ya[4], ya[1], yb[1] - 2.0, ya[2] - np.pi / 2, yb[0] - 1, ya[0] - xp, yb[2] - np.pi / 2]))
    else:
        xe = 1e-4
        s = np.linspace(0, 1, 200)
        a = 1 - (1 - s)**2
        x = np.sqrt(np.maximum(1 - a**2, xe**2))
        Y = np.vstack([x, a, np.pi / 2 + np.arcsin(a), 1 + 0 * a, 0 * a, 0 * a])
        bcf = lambda xp: (lambda ya, yb, p: np.array(
            [ya[4], ya[1], yb[4], ya[2] - np.pi / 2, yb[0] - xe, ya[0] - xp, yb[2] - np.pi]))
    p = [0.0]
    for xp in np.linspace(1, xp_end, steps + 1):
        sol = solve_bvp(ode, bcf(xp), a, Y, p, tol=tol, max_nodes=200000)
        if not sol.success:
            raise SystemExit("%s failed at %g: %s" % (kind, xp, sol.message))
        a, Y, p = sol.x, sol.y, sol.p
    print("%s x_p %.2f p* %.6f lambda* %.6f E_bend %.3f nodes %d" %
          (kind, xp_end, p[0], Y[5][0], energy(a, Y[3]), len(a)))


run("tube")
run("cap", tol=1e-5)  # the pole needs too many nodes at 1e-6
