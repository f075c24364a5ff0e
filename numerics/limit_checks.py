"""Asymptotics against numerics: the errors of each prediction and their fitted slopes.

Used by ``python -m derivations.limits`` (LaTeX table) and mirrored by
``tests/test_asymptotics_vs_numerics.py``.  A slope is the exponent s of a
least-squares fit |error| = A r0^s (neck) or A rho_D^s (disc).
"""

from __future__ import annotations

import math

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
    from asymptotics.predict import predict

    from .solver import solve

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
    from asymptotics.predict import predict

    from .solver import solve

    keys = ("theta_ddot0", "mu", "force", "energy", "ell_p", "z_pole")
    rows, rhos = [], []
    for r0 in r0s:
        s = solve("area", 0, r0, dps=dps, check_digits=False)
        pred = predict("disc", "area", 0, r0, dps)
        rhos.append(1 / s.theta_dot0)
        rows.append({k: (getattr(s, k), pred[k], getattr(s, k) - pred[k]) for k in keys})
    return keys, rows, rhos
