"""Where a traced run ends: stop conditions as objects, and the run itself.

``follow_points`` walks a ``continuation.Tracker`` (``continuation.Walk``, the one
continuation loop), records a ``BranchPoint`` with its quantities at each accepted
point and asks each stop condition in turn whether the run ends there.  A stop
condition has a ``kind`` (the run's ``end["kind"]``) and is called with the points so
far; it returns the end's message, or None to go on.  The conditions of the smooth
branches (``trace.trace_run``) and of the limit-shape families
(``limit_shapes.trace_family``) are the classes below.
"""

from __future__ import annotations

import math

from .. import continuation as co
from .. import problem as pb
from .points import BranchPoint, Kind


class MaxConstriction:
    """r0 fell below ``r_min``: the limit r0 -> 0 is reached."""

    kind = Kind.MAX_CONSTRICTION

    def __init__(self, r_min):
        self.r_min = r_min

    def __call__(self, pts):
        if pts[-1].r0 < self.r_min:
            return f"r0 < {self.r_min:g}: the limit r0 -> 0 is reached"
        return None


class DiscLimit:
    """Fixed area: sqrt(2) - r0 below ``gap``."""

    kind = Kind.DISC_LIMIT

    def __init__(self, gap):
        self.gap = gap

    def __call__(self, pts):
        if pb.SQRT2 - pts[-1].r0 < self.gap:
            return f"sqrt(2) - r0 < {self.gap:g}: the disc limit is reached"
        return None


class SelfContactPassed:
    """Fixed volume: the lowest point off the axis (``z_contact``) went below the
    equatorial plane in the last step (past it the profile self-intersects)."""

    kind = Kind.SELF_CONTACT

    def __call__(self, pts):
        q, before = pts[-1].q, pts[-2].q
        if q["z_contact"] < 0 < before["z_contact"]:
            where = "the poles have" if q["z_contact"] == q["z_pole"] else \
                "the central region has"
            return (f"z < 0: {where} crossed the equatorial plane (self-contact "
                    "passed)")
        return None


class LeavesRange:
    """r0 is not inside (lo, hi)."""

    kind = Kind.RANGE

    def __init__(self, lo, hi, message):
        self.lo, self.hi, self.message = lo, hi, message

    def __call__(self, pts):
        return None if self.lo < pts[-1].r0 < self.hi else self.message


class ComesBackRound:
    """``closed(points)`` holds: a run round an isola has come back to its start."""

    kind = Kind.CLOSED_CURVE

    def __init__(self, closed):
        self.closed = closed

    def __call__(self, pts):
        return "the run came back round to its start" if self.closed(pts) else None


class Kissing:
    """Limit shapes: the kissing function (``q["kissing"]``) changes sign after having
    left zero by ``leave``: another smooth branch ends here.  (At the family's start it
    is ~1e-5, the closure point; the sign counted is the first beyond ``leave``.)"""

    kind = Kind.KISSING

    def __init__(self, leave=1e-3):
        self.leave, self.sign = leave, None

    def __call__(self, pts):
        kiss = pts[-1].q["kissing"]
        if self.sign is None and abs(kiss) > self.leave:
            self.sign = math.copysign(1.0, kiss)
        elif self.sign is not None and kiss * self.sign < 0:
            return "the kissing condition holds again: another smooth branch ends here"
        return None


class NecksTouch:
    """Limit shapes at fixed volume: the central pole crossed the equatorial plane."""

    kind = Kind.SELF_CONTACT

    def __call__(self, pts):
        if pts[-1].q["z_neck"] < 0:
            return ("the central pole crossed the equatorial plane: the necks touch "
                    "(self-contact passed)")
        return None


def follow_points(tracker: co.Tracker, first: BranchPoint, quantities, stops, *,
                  max_steps, stalled, progress=None, errors=(), error_message=""):
    """Walk ``tracker`` from ``first``: (points, end).

    ``quantities(r0, x, layout)``: the point's quantities (an ArithmeticError ends the
    run, kind "stalled"); ``stops``: stop conditions, asked in order after each point;
    ``stalled(points, ending)``: the end when the step falls below its minimum;
    ``errors``: exceptions of the stepping that end the run as "stalled", the message
    ``error_message`` followed by the exception's.  After ``max_steps`` the end is
    "step_limit" at the start's r0."""
    pts = [first]
    walk = co.Walk(tracker, max_steps, errors=errors)
    for tr in walk:
        r0 = tr.value
        xs = [float(v) for v in tr.y[:-1]]
        try:
            q = quantities(r0, xs, tr.layout)
        except ArithmeticError as exc:
            return pts, {"kind": Kind.STALLED, "r0": r0, "message": f"evaluation failed: {exc}"}
        pts.append(BranchPoint(r0, xs, tr.layout, q))
        if progress:
            progress(r0)
        for stop in stops:
            why = stop(pts)
            if why is not None:
                return pts, {"kind": stop.kind, "r0": r0, "message": why}
    end = walk.ending
    if end.kind == "steps":
        return pts, {"kind": Kind.STEP_LIMIT, "r0": first.r0, "message": end.message}
    if end.kind == "error":
        return pts, {"kind": Kind.STALLED, "r0": pts[-1].r0,
                     "message": error_message + end.message}
    return pts, stalled(pts, end)
