"""Stability on stiff and extreme cases: the smallest dps that converges, the nodes,
the conditioning of the shooting Jacobian, the time, and fitted growth exponents.

Cases: small necks r0 = 1e-2..1e-6 (both constraints), the disc limit rho_D =
0.1..1e-4 (fixed area), self-contact (fixed volume), the folded curve at c_s = 3.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ... import backends as bk
from ... import continuation as co
from ... import linear
from ... import shooting as sh
from ...solver import solve
from ..limit_checks import fitted_slope


def stability_cases(quick=False):
    """(label, constraint, cs, r0, x for the growth fit, kind) of the stiff and extreme cases."""
    cases = []
    neck = ("1e-2", "1e-4") if quick else ("1e-2", "1e-3", "1e-4", "1e-5", "1e-6")
    for constraint in ("area", "volume"):
        for r0 in neck:
            cases.append((f"neck {constraint} r0={r0}", constraint, 0.0, r0, "neck"))
    # disc: rho_D ~ (sqrt2 - r0) / (2 (sqrt2 - 1)); sqrt2 - r0 = 2 (sqrt2 - 1) rho_D
    rhos = (0.1, 0.03) if quick else (0.1, 0.03, 0.01, 0.003)
    for rho in rhos:
        r0 = repr(math.sqrt(2) - 2 * (math.sqrt(2) - 1) * rho)
        cases.append((f"disc rho_D~{rho:g}", "area", 0.0, r0, "disc"))
    if not quick:
        # the extremes of issue 13: rho_D = 1e-3 and 1e-4 (r0 = sqrt2 - 8.28e-5)
        for rho in (0.001, 0.0001):
            r0 = repr(math.sqrt(2) - 2 * (math.sqrt(2) - 1) * rho)
            cases.append((f"disc rho_D~{rho:g}", "area", 0.0, r0, "disc"))
        cases.append(("self-contact volume r0=1.66", "volume", 0.0, "1.66", "other"))
        # the sphere's curve turns twice at c_s = 3 and its neck closes at 0.928 before
        # reaching 0.4: the folded case is on the curve from r0 -> 0
        cases.append(("folds area c_s=3 r0=0.4 (curve from r0->0)", "area", 3.0, "0.4",
                      "folds"))
    return cases


def stability(quick=False, dps_ladder=(15, 30, 60), progress=None) -> list:
    """Smallest dps of the ladder at which each case converges, with its diagnostics."""
    say = progress or (lambda m: None)
    out = []
    for label, constraint, cs, r0, kind in stability_cases(quick):
        say(f"stability: {label}")
        rec = {"case": label, "constraint": constraint, "cs": cs, "r0": r0, "kind": kind,
               "dps": None, "seconds": None, "nodes": None, "residuals": None,
               "cond": None, "correct_digits": None, "statement": ""}
        tried = []
        for dps in dps_ladder:
            t = time.perf_counter()
            branch = "max_constriction" if kind == "folds" else "sphere"
            s = solve(constraint, cs, r0, dps=dps, throw=False, branch=branch)
            secs = time.perf_counter() - t
            tried.append(f"dps {dps}: {s.status}")
            if s.success:
                rec.update(dps=dps, seconds=secs, nodes=s.n_nodes, residuals=s.residuals,
                           correct_digits=s.correct_digits, theta_dot0=float(s.theta_dot0))
                # conditioning: 2-norm condition number of the double-precision
                # shooting Jacobian at the solution (the growth multiple shooting tames)

                cont = (co.follow_max_constriction(constraint, cs, float(r0))
                        if branch == "max_constriction" else
                        co.follow_to(constraint, cs, float(r0)))
                fs = sh.ShootingSystem(bk.FloatBackend(), constraint, cs, float(r0),
                                       cont.point.layout)
                J = fs.jacobian(cont.point.x, fs.evaluate(cont.point.x))
                # the 2-norm condition needs an SVD: skipped above 2000 unknowns
                if J.shape[0] <= 2000:
                    rec["cond"] = float(np.linalg.cond(linear.dense(J)))
                rec["statement"] = (f"converges at dps {dps} with {s.n_nodes} nodes, "
                                    f"{s.correct_digits:.0f} digits checked")
                break
        else:
            rec["statement"] = "fails on the whole ladder: " + "; ".join(tried)
        out.append(rec)
    return out


def growth_exponents(rows, stab) -> dict:
    """Fitted exponents: time ~ dps^a (per scene), ~ log(1/r0)^b, ~ (1/rho_D)^c."""
    fits = {}

    def fit(xs, ys):
        slope = fitted_slope(xs, ys)
        return None if math.isnan(slope) else round(slope, 2)

    for scene in {r["scene"] for r in rows}:
        pts = [(r["dps"], r["seconds"]) for r in rows
               if r["scene"] == scene and r["method"] == "taylor-mp" and r["ok"]]
        if len(pts) >= 2:
            fits[f"time ~ dps^a, {scene}"] = fit(*zip(*pts))
    for constraint in ("area", "volume"):
        pts = [(math.log(1 / float(s["r0"])), s["seconds"]) for s in stab
               if s["kind"] == "neck" and s["constraint"] == constraint and s["seconds"]
               and s["dps"] == 15]
        if len(pts) >= 2:
            fits[f"time ~ log(1/r0)^b, {constraint}, dps 15"] = fit(*zip(*pts))
    pts = [(s["theta_dot0"], s["seconds"]) for s in stab
           if s["kind"] == "disc" and s["seconds"] and s["dps"] == 15]
    if len(pts) >= 2:
        fits["time ~ (1/rho_D)^c, dps 15"] = fit(*zip(*pts))
    return fits


def render_stability(stab, fits) -> str:
    lines = [f"{'case':<30} {'dps':>4} {'nodes':>5} {'cond':>9} {'seconds':>8}  statement"]
    for s in stab:
        cond = f"{s['cond']:.1e}" if s["cond"] else "-"
        secs = f"{s['seconds']:.1f}" if s["seconds"] else "-"
        lines.append(f"{s['case']:<30} {s['dps'] or '-':>4} {s['nodes'] or '-':>5} {cond:>9} "
                     f"{secs:>8}  {s['statement']}")
    lines += [f"{k}: exponent {v}" for k, v in fits.items()]
    return "\n".join(lines)
