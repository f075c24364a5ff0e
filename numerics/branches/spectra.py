"""Stable and unstable pieces of the traced curves (issue 26): the spectrum of the second
variation (``numerics.stability``) at the traced points, re-solved at a modest working
precision from their double-precision unknowns, and the pieces of constant index.

The index changes between sampled points; where it does so at a fold the fold's refined
r0 says where exactly (the even m = 0 eigenvalue vanishes there), and an odd m = 0
change is a symmetry-breaking bifurcation (refine it with
``numerics.tools.stability_scan.sector_scan``).  Points whose spectrum is not resolved
(an eigenvalue within its error of zero, or a failed re-solve) are marked so and end no
piece.
"""

from __future__ import annotations

from .. import backends as bk
from .. import newton as nt
from .. import shooting as sh
from .. import solver as sv
from .. import stability as st
from ..profile import Profile
from .points import run_label

SOLVE_DPS = 20


class _PointShape:
    """What ``stability.stability`` reads of a shape, for a re-solved traced point."""

    success = True

    def __init__(self, profile, mu, p, constraint):
        self.profile, self.mu, self.p, self.constraint = profile, mu, p, constraint


def point_shape(constraint, cs, point: dict, dps: int = SOLVE_DPS):
    """A traced point (``traced_json(points=True)``: r0, x, nodes) re-solved at ``dps``
    digits, as a shape ``stability`` takes; None if Newton does not converge."""
    wp = dps + sv.guard_digits(constraint, point["r0"])
    ctx, system = sv.mp_system(constraint, cs, repr(point["r0"]), point["x"],
                               point["nodes"], wp)
    # the double-precision Jacobian for the chord steps (a working-precision one by
    # differences would cost a residual per unknown)
    fsys = sh.ShootingSystem(bk.FloatBackend(), constraint, float(system.params.cs),
                             point["r0"], sh.Layout(tuple(point["nodes"]), point["s0"]))
    try:
        J0 = fsys.jacobian(point["x"], fsys.evaluate(point["x"]))
    except (ArithmeticError, ValueError):
        J0 = None
    out = nt.newton(system, point["x"], dps, J0, max_iter=30)
    if not out.converged:
        return None
    q = sv.shape_quantities(ctx, system, out.x, out.evaluation)
    return _PointShape(Profile(ctx, system, out.x, wp, out.evaluation.totals), q["mu"],
                       q["p"], constraint)


def negative_sectors(s) -> list:
    """The sectors of a ``stability.Stability`` with a negative eigenvalue, as text."""
    return [f"m = {sec.m} {sec.parity}" for sec in s.sectors if sec.index]


def branch_spectra(data: dict, *, m_max: int = 1, every: int = 4, max_degree: int = 64,
                   progress=None) -> dict:
    """The index at every ``every``-th point of each traced run of ``data`` (and its last),
    and the pieces of constant index: JSON-ready.  A mark's ``i`` is the point's place in
    its run's ``points``."""
    say = progress or (lambda text: None)
    constraint, cs = data["constraint"], data["cs"]
    runs = []
    for b in data["branches"]:
        label = run_label(b["start"], b["direction"])
        pts = b.get("points") or []
        chosen = sorted(set(range(0, len(pts), every)) | ({len(pts) - 1} if pts else set()))
        marks = []
        for i in chosen:
            p = pts[i]
            shape = point_shape(constraint, cs, p)
            if shape is None:
                marks.append({"i": i, "r0": p["r0"], "index": None, "why": "re-solve failed"})
                continue
            s = st.stability(shape, m_max, max_degree=max_degree, count=1)
            marks.append({"i": i, "r0": p["r0"],
                          "index": s.index if s.stable is not None else None,
                          "negative": negative_sectors(s),
                          "why": "; ".join(s.notes) if s.stable is None else ""})
            say(f"{label}: r0 = {p['r0']:.6g}, index {s.index}")
        pieces, cur = [], None
        for mk in marks:
            if mk["index"] is None:
                cur = None
                continue
            if cur is None or cur["index"] != mk["index"] or cur["negative"] != mk["negative"]:
                cur = {"index": mk["index"], "negative": mk["negative"],
                       "r0_from": mk["r0"], "r0_to": mk["r0"], "points": 0}
                pieces.append(cur)
            cur["r0_to"] = mk["r0"]
            cur["points"] += 1
        runs.append({"label": label, "marks": marks, "pieces": pieces})
    return {"m_max": m_max, "every": every, "max_degree": max_degree, "solve_dps": SOLVE_DPS,
            "runs": runs}
