"""The stability of the shapes along a branch: one sector's lowest eigenvalue against r0,
and where it crosses zero (issue 26).

An even m = 0 eigenvalue crosses zero at a fold of the branch; an odd one (m = 0: the
halves exchange membrane and volume through the ring) where the mirror symmetry
breaks: a pitchfork, from which shapes whose halves differ branch off.  ``sector_scan``
solves the shapes at the r0 given (first passage on the branch, as ``solve``), computes
the sector's lowest eigenvalue, and refines every sign change by Brent's method in r0;
the crossing's digits are those its eigenvalue's error allows (error / |d lambda/d r0|);
an odd m = 0 crossing is a ``pitchfork`` or a ``zero_force`` one (below).
"""

from __future__ import annotations

import math

from scipy.optimize import brentq

from .. import problem as pb
from .. import stability as st
from ..entry import solve

# The two kinds of zero of the odd m = 0 eigenvalue (docs/stability.md): where the ring
# exerts a force, a pitchfork onto shapes whose halves differ with the tangent axial at
# the ring (``branches.asymmetric``; the zero mode does not tilt the tangent); where the
# force vanishes, the shape is a free one through the ring and the zero mode tilts the
# tangent -- the free shape slides through the ring (at r0 = 1: the sphere, the ring at
# a latitude).
PITCHFORK = "pitchfork"
ZERO_FORCE = "zero_force"


def _lowest(constraint, cs, r0, m, parity, dps, branch, max_degree):
    shape = solve(constraint, cs, r0, dps, check_digits=False, throw=False, branch=branch)
    if not shape.success:
        return None, shape
    s = st.stability(shape, m, max_degree=max_degree, count=1)
    return s.sector(m, parity), shape


def sector_scan(constraint: str, cs, r0_values, *, m: int = 0, parity: str = "odd",
                dps: int = 20, branch: str = "sphere", max_degree: int = 96,
                refine: bool = True, progress=None) -> dict:
    """The lowest eigenvalue of sector (m, parity) at each r0 of ``r0_values`` and its
    zeros between them.

    Returns {"rows": [{r0, eigenvalue, error, energy} or {r0, converged False,
    message}], "crossings": [{r0, digits, eigenvalue, error, between}]} (floats: the
    spectrum is double precision; r0 of a crossing to ``digits``)."""
    if parity not in st.PARITIES:
        raise pb.InputError("parity", "'even' or 'odd'", parity)
    say = progress or (lambda text: None)
    rows = []
    for r0 in r0_values:
        sec, shape = _lowest(constraint, cs, r0, m, parity, dps, branch, max_degree)
        if sec is None:
            rows.append({"r0": float(r0), "converged": False, "message": shape.message})
            continue
        rows.append({"r0": float(r0), "eigenvalue": float(sec.eigenvalues[0]),
                     "error": float(sec.errors[0]), "energy": float(shape.energy)})
        say(f"r0 = {float(r0):.6g}: lowest m = {m} {parity} eigenvalue "
            f"{st.with_error(sec.eigenvalues[0], sec.errors[0])}")
    crossings = []
    good = [r for r in rows if "eigenvalue" in r]
    for a, b in zip(good, good[1:]):
        la, lb = a["eigenvalue"], b["eigenvalue"]
        if la * lb >= 0 or abs(la) <= a["error"] or abs(lb) <= b["error"]:
            continue
        entry = {"between": [a["r0"], b["r0"]]}
        if refine:
            def f(r0):
                sec, _ = _lowest(constraint, cs, repr(r0), m, parity, dps, branch, max_degree)
                if sec is None:
                    raise ArithmeticError(f"no converged shape at r0 = {r0!r}")
                return float(sec.eigenvalues[0])
            try:
                root = brentq(f, a["r0"], b["r0"], xtol=1e-13, rtol=1e-15)
            except (ArithmeticError, ValueError) as exc:
                entry.update(refined=False, why=str(exc))
                crossings.append(entry)
                continue
            sec, shape = _lowest(constraint, cs, repr(root), m, parity, dps, branch,
                                 max_degree)
            slope = (lb - la) / (b["r0"] - a["r0"])
            err_r0 = float(sec.errors[0]) / abs(slope)
            digits = round(min(15.0, -math.log10(max(err_r0, 1e-16) / root)), 1)
            # r0 to its digits and one guard digit
            entry.update(refined=True, r0=float(f"{root:.{math.ceil(digits) + 1}g}"),
                         eigenvalue=float(sec.eigenvalues[0]), error=float(sec.errors[0]),
                         digits=digits, force=float(shape.force))
            if (m, parity) == (0, "odd"):
                entry["kind"] = ZERO_FORCE if abs(float(shape.force)) < 1e-3 else PITCHFORK
            say(f"crossing at r0 = {root:.10g}")
        crossings.append(entry)
    return {"constraint": constraint, "cs": str(cs), "m": m, "parity": parity,
            "branch": branch, "rows": rows, "crossings": crossings}
