"""Asymptotics against numerics: the errors of each prediction and their fitted slopes.

Used by ``python -m derivations.limits`` (LaTeX table) and mirrored by
``tests/test_asymptotics_vs_numerics.py``.  A slope is the exponent s of a
least-squares fit |error| = A r0^s (neck) or A rho_D^s (disc).
"""

from __future__ import annotations

import math

import mpmath

from asymptotics.predict import predict

from ..solver import solve

NECK_R0S = ("1e-2", "1e-3", "1e-4")
DISC_R0S = ("1.38", "1.40", "1.41")


def fitted_slope(xs, errs) -> float:
    """Least-squares slope of log|err| against log x (NaN if an error is 0)."""
    pts = [(math.log(float(x)), math.log(abs(float(e)))) for x, e in zip(xs, errs)
           if e != 0 and float(x) > 0]
    if len(pts) < 2:
        return math.nan
    n = len(pts)
    mx = sum(p[0] for p in pts) / n
    my = sum(p[1] for p in pts) / n
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    if sxx == 0:
        return math.nan
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx


def neck_errors(constraint, cs, r0s=NECK_R0S, dps=15):
    """Errors of the neck predictions at each r0 (numeric minus asymptotic)."""
    lam = "mu" if constraint == "area" else "p"
    keys = ("theta_dot0", "theta_ddot0", "force", lam, "energy")
    rows = []
    for r0 in r0s:
        s = solve(constraint, cs, r0, dps=dps, check_digits=False)
        pred = predict("neck", constraint, cs, r0, dps)
        rows.append({k: (getattr(s, k), pred[k], getattr(s, k) - pred[k]) for k in keys})
    return keys, rows


def disc_errors(r0s=DISC_R0S, dps=15):
    """Errors of the disc-limit predictions; x is rho_D = 1/dotTheta_0 of the numerics."""
    keys = ("theta_ddot0", "mu", "force", "energy", "ell_p", "z_pole")
    rows, rhos = [], []
    for r0 in r0s:
        s = solve("area", 0, r0, dps=dps, check_digits=False)
        pred = predict("disc", "area", 0, r0, dps)
        rhos.append(1 / s.theta_dot0)
        rows.append({k: (getattr(s, k), pred[k], getattr(s, k) - pred[k]) for k in keys})
    return keys, rows, rhos


# rho_D of the Richardson sequence: halving, so the extrapolation is Neville's in rho
DISC_RICHARDSON_RHOS = (2e-2, 1e-2, 5e-3, 2.5e-3)


def r0_of_rho_D(rho) -> str:
    """The ring radius with rho_D ~ rho at first order: sqrt2 - 2 (sqrt2 - 1) rho."""
    return repr(math.sqrt(2) - 2 * (math.sqrt(2) - 1) * rho)


def _neville_at_zero(xs, ys):
    """The polynomial through (xs, ys), evaluated at x = 0."""
    P = list(ys)
    n = len(xs)
    for k in range(1, n):
        for i in range(n - k):
            P[i] = (xs[i + k] * P[i] - xs[i] * P[i + 1]) / (xs[i + k] - xs[i])
    return P[0]


def disc_constants(rhos=DISC_RICHARDSON_RHOS, dps=20) -> dict:
    """The O(1) terms of h_B and f0/(4 pi) in the disc limit, from the numerics.

    At each rho_D (= 1/dotTheta_0 of the solution) the derived singular terms are
    subtracted: h_B - (2 - sqrt2)/(2 rho) and f0/(4 pi) - sqrt2/(2 rho^2) - (sqrt2 - 1)/rho
    (``asymptotics.disc_limit.next_order``); what is left is C + D rho + ..., and
    Richardson (Neville) extrapolation to rho = 0 gives C.  The estimate of its error
    is the change when the largest rho is dropped.
    """
    ctx = mpmath.MPContext()
    ctx.dps = dps + 10
    two = ctx.sqrt(2)
    xs, e_rest, f_rest = [], [], []
    for rho in rhos:
        s = solve("area", 0, r0_of_rho_D(rho), dps=dps)
        r = 1 / ctx.mpf(s.theta_dot0)
        xs.append(r)
        e_rest.append(ctx.mpf(s.energy) - (2 - two) / (2 * r))
        f_rest.append(ctx.mpf(s.force) / (4 * ctx.pi) - two / (2 * r**2) - (two - 1) / r)
    out = {"rho_D": [float(v) for v in xs]}
    for name, ys in (("energy", e_rest), ("force_over_4pi", f_rest)):
        c_all = _neville_at_zero(xs, ys)
        c_less = _neville_at_zero(xs[1:], ys[1:])
        out[name] = {"constant": c_all, "error": abs(c_all - c_less), "remainders": ys}
    return out
