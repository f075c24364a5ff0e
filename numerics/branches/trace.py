"""Tracing: the curves of shapes through the sphere, their folds, events and crossings.

``trace_branches(constraint, cs)`` follows the curve of solutions through the
sphere r0 = 1 in both directions (double-precision pseudo-arclength
continuation, ``numerics.continuation.Tracker``, parameter ln r0), records
every quantity of a solve at each point, and stops at a limit:

* ``max_constriction``: r0 fell below ``r_min`` (the limit r0 -> 0 reached);
* ``disc_limit``: fixed area, sqrt(2) - r0 below ``disc_gap``;
* ``self_contact``: fixed volume, the pole height z(l_p) changed sign (the
  poles touch; past it the profile self-intersects, as in the paper);
* ``stalled``: the continuation step fell below its minimum (reported, with
  the neck radius where it happened).

Along the way it finds

* folds: sign changes of d r0/ds;
* events: ``theta_dot0_zero`` (a cylindrical equator, dotTheta_0 = 0),
  ``self_contact`` (z(l_p) = 0), ``small_neck`` / ``neck_reopens`` (the
  smallest neck radius away from the ring crosses ``neck_threshold``);
* energy crossings: r0 where two pieces of the curve on which r0 is
  monotone have equal h_B (the paper's r^a_04, r^v_06).

With ``refine=True`` folds, theta_dot0 = 0, self-contact and crossings are
refined at the working precision (dps + guard digits of ``solver``):

* a fold is an extremum of r0 along the branch; near it, one head unknown
  x_k (the one that changes most) parametrises the branch instead of r0
  (``shooting.FixedUnknownSystem``: x_k fixed, r0 solved for), and the
  extremum of r0(x_k) is found by successive parabolic interpolation.  The
  extremal value is insensitive to an error d in the location (it moves by
  O(d^2)), so r0 at the fold comes out to the working precision;
* an event is a zero of its function along the same parametrisation (secant);
* a crossing is a zero of h_B(piece i) - h_B(piece j) at fixed r0 (secant;
  each evaluation two solves at the working precision).

Each refined value carries ``digits``: the agreement of the last two
iterates (not a precision-doubling check).
"""

from __future__ import annotations

import math
import time

import numpy as np

from .. import continuation as co
from .. import problem as pb
from .. import shooting as sh
from . import refine as rf
from . import stops as st
from .points import (
    DEFAULT_TRACE,
    Branch,
    BranchPoint,
    BranchSet,
    Kind,
    TraceOptions,
    pieces,
    point_quantities,
)


def closure_digits(points) -> float:
    """Digits of the r0 where a neck closes: from the change of r0 over the last decade
    of the neck radius, less CLOSURE_SAFETY_DIGITS.  The trace stops where double
    precision can follow the pinch no further, not at the limit; the last step in r0
    (8 digits) would claim too much: two tracers that stopped at different radii
    disagreed by 2.2e-6 (c_s = 3 fixed area: 0.92802542 and 0.92802763), where the last
    decade's change alone would claim 7 digits."""
    last = points[-1]
    radius = last.q["neck_radius"]
    for p in reversed(points[:-1]):
        if math.isfinite(p.q["neck_radius"]) and p.q["neck_radius"] >= 10 * radius:
            change = abs(last.r0 - p.r0)
            return round(max(1.0, min(15.0, -math.log10(max(1e-16, change)))
                             - CLOSURE_SAFETY_DIGITS), 1)
    return 2.0


CLOSURE_SAFETY_DIGITS = 1.5


# -- tracing ----------------------------------------------------------------------------

def trace_run(constraint, cs, direction, *, options: TraceOptions = DEFAULT_TRACE,
              progress=None, start=None, label="sphere", closed=None) -> Branch:
    """One continuation run in ln r0 from ``start`` = (r0, x, layout) (default: the sphere).
    ``closed(points)``: a test after each step; True ends the run (kind ``closed_curve``:
    a run round an isola has come back to its start)."""
    r_min, disc_gap, neck_threshold = options.r_min, options.disc_gap, options.neck_threshold
    if start is None:
        x, layout = co.sphere_start(constraint, cs, co.BASE_FRACTIONS)
        start = (1.0, x, layout)
    r_start, x, layout = start
    chart = co.Chart("r0", cs=cs, side=-1)
    tr = co.Tracker(constraint, chart, x, layout, chart.eta(r_start), float(direction),
                    steps=co.StepOptions(ds_max=options.ds_max))
    first = BranchPoint(r_start, list(x), layout,
                        point_quantities(constraint, cs, r_start, x, layout))
    stops = [st.MaxConstriction(r_min)]
    if constraint == "area":
        stops.append(st.DiscLimit(disc_gap))
    else:
        stops += [st.SelfContactPassed(),
                  st.LeavesRange(-math.inf, pb.MAX_R0_VOLUME, f"r0 > {pb.MAX_R0_VOLUME:g}")]
    if closed is not None:
        stops.append(st.ComesBackRound(closed))

    def stalled(pts, ending):
        r_here, neck_here = pts[-1].r0, pts[-1].q["neck_radius"]
        if neck_here < neck_threshold:
            return {"kind": Kind.NECK_CLOSES, "r0": r_here, "neck_radius": neck_here,
                    "message": f"the neck radius falls to {neck_here:.3g} as r0 -> "
                    f"{r_here:.7g}: the smooth branch ends where the neck pinches off"}
        return {"kind": Kind.STALLED, "r0": r_here,
                "message": ending.message + f"; neck radius {neck_here:.3g}"}

    pts, end = st.follow_points(
        tr, first, lambda r0, xs, lay: point_quantities(constraint, cs, r0, xs, lay), stops,
        max_steps=options.max_steps, stalled=stalled, progress=progress)
    if tr.branch_points:  # crossed at the smallest step: a branch point on this curve
        end["branch_points"] = [float(v) for v in tr.branch_points]
    return Branch(constraint, cs, label, direction, pts, end)


def trace_branches(constraint: str, cs: float, *, dps: int = 15, refine: bool = True,
                   options: TraceOptions = DEFAULT_TRACE, progress=None,
                   runs_cache=None) -> BranchSet:
    """All of the solution curve through the sphere, with its folds, crossings and events.

    ``runs_cache``: a ``RunCache`` (or None); each finished continuation run is stored
    there and read back instead of being traced again (an interrupted trace resumes
    at the first unfinished run)."""
    constraint, cs, _r0, dps = pb.check_inputs(constraint, cs, 1.0, dps)
    t0 = time.perf_counter()
    kw = dict(options=options, progress=progress)
    neck_threshold = options.neck_threshold

    def run(label, make):
        if runs_cache is None:
            return make()
        got = runs_cache.get(label)
        if got is None:
            got = make()
            runs_cache.put(label, got)
        return got

    runs = [run(f"sphere{d:+d}", lambda d=d: trace_run(constraint, cs, d, **kw))
            for d in (-1, +1)]
    bs = BranchSet(constraint, cs, dps, runs)
    bs.curves = [bs.points]
    if not any(b.end["kind"] == Kind.MAX_CONSTRICTION for b in runs):
        mc = run("max_constriction", lambda: _max_constriction_run(constraint, cs, kw))
        runs.append(mc)
        if len(mc.points) > 1:
            bs.curves.append(mc.points)
    pts = bs.all_points
    offset = 0
    for ci, curve in enumerate(bs.curves):
        for f in fold_estimates(curve):
            bs.folds.append(dict(f, index=f["index"] + offset, curve=ci))
        for e in find_events(curve, constraint, neck_threshold):
            bs.events.append(dict(e, index=e["index"] + offset, curve=ci))
        for p0, p1 in pieces(curve):
            bs.pieces.append((p0 + offset, p1 + offset))
        offset += len(curve)
    for b in runs:
        e = {"kind": b.end["kind"], "r0": b.end["r0"], "message": b.end["message"],
             "run": b.label}
        if e["kind"] == Kind.SELF_CONTACT:  # the run stopped past it; the event is refined
            e["kind"], e["reason"] = Kind.BRANCH_END, "self_contact passed"
        if e["kind"] == Kind.NECK_CLOSES and len(b.points) > 2:
            e["digits"] = closure_digits(b.points)
            e["neck_radius"] = b.end["neck_radius"]
        bs.events.append(e)
        for r in b.end.get("branch_points", ()):
            bs.events.append({
                "kind": Kind.BRANCH_POINT, "r0": r, "run": e["run"], "refined": False,
                "digits": 4.0, "message": "the orientation of the continuation changed at "
                "its smallest step: a branch point on the curve, crossed (the other curve "
                "through it is not followed)"})
    bs.crossings = _crossings(pts, bs.pieces)
    for c in bs.crossings:
        for i, r_close, r_open in gaps(pts, neck_threshold):
            lo, hi = min(r_close, r_open), max(r_close, r_open)
            if any(p[0] <= i < p[1] for p in c["piece_ranges"]) and lo <= c["r0"] <= hi:
                c["in_gap"] = True
    if refine:
        for f in bs.folds:
            f.update(rf.refine_fold(constraint, cs, dps, pts, f["index"]))
        for e in bs.events:
            if "index" in e and (e["kind"] == Kind.THETA_DOT0_ZERO or (
                    e["kind"] == Kind.SELF_CONTACT and e.get("where") == "poles")):
                e.update(rf.refine_event(constraint, cs, dps, pts, e["index"], e["kind"]))
            elif e["kind"] == Kind.SELF_CONTACT and "index" in e:
                e.update(rf.refine_contact(constraint, cs, dps, pts, e["index"]))
        for c in bs.crossings:
            c.update(rf.refine_crossing(constraint, cs, dps, pts, c))
    bs.events.sort(key=lambda e: e.get("index", -1))
    bs.seconds = time.perf_counter() - t0
    return bs


MC_START = 0.02  # r0 of the start on the maximum-constriction side


def _max_constriction_run(constraint, cs, kw) -> Branch:
    """The curve that reaches r0 -> 0, when it is not the one through the sphere: from
    r0 = MC_START (``continuation.follow_max_constriction``) upwards in r0."""
    out = co.follow_max_constriction(constraint, cs, MC_START)
    if out.success:
        p = out.point
        return trace_run(constraint, cs, +1, start=(MC_START, p.x, p.layout),
                    label="max_constriction", **kw)
    why = out.message
    return Branch(constraint, cs, "max_constriction", +1, [], {
        "kind": Kind.NOT_STARTED, "r0": MC_START,
        "message": f"no start at r0 = {MC_START} on the maximum-constriction side: {why}"})


# -- folds, events, crossings on the double-precision path ------------------------------

def _arclength(pts):
    s = [0.0]
    for a, b in zip(pts, pts[1:]):
        d = [(vb - va) / max(1.0, abs(vb)) for va, vb in zip(a.x[:5], b.x[:5])]
        s.append(s[-1] + math.sqrt(sum(v * v for v in d) + (b.r0 - a.r0) ** 2))
    return s


def _extremum(s, r, near):
    """(s*, r(s*)) of the polynomial through the points (s, r) (degree len - 1) at its
    stationary point nearest ``near``; None if it has none."""
    coef = np.polyfit(s, r, len(s) - 1)
    roots = [z.real for z in np.roots(np.polyder(coef)) if abs(z.imag) < 1e-12]
    if not roots:
        return None
    s_star = min(roots, key=lambda z: abs(z - near))
    return s_star, float(np.polyval(coef, s_star))


FOLD_MAX_DIGITS = 8.0  # the double-precision trace converges to ~1e-10


def fold_estimates(pts) -> list:
    """The folds of a traced curve: each extremum of r0 over the points, located on the
    parabola through the extremal point and its neighbours, in arclength.  ``digits``:
    the digits that estimate has, from its difference with the cubics through one more
    point on either side (the interpolation's next term), less half a digit; at most
    FOLD_MAX_DIGITS.  (A fixed claim of 4 digits was wrong: at c_s = 2.825, fixed area, a
    fold so labelled was 1e-4 from its refinement.)"""
    rs = [p.r0 for p in pts]
    s = _arclength(pts)
    folds = []
    for i in range(1, len(rs) - 1):
        if (rs[i] - rs[i - 1]) * (rs[i + 1] - rs[i]) < 0:
            a, b, c = np.polyfit(s[i - 1:i + 2], rs[i - 1:i + 2], 2)
            s_star = -b / (2 * a)
            r_star = float(np.polyval([a, b, c], s_star))
            others = [_extremum(s[j:j + 4], rs[j:j + 4], s_star) for j in (i - 2, i - 1)
                      if j >= 0 and j + 4 <= len(rs)]
            spread = max([abs(o[1] - r_star) for o in others if o is not None] or
                         [abs(rs[i] - r_star)])
            scale = max(1.0, abs(r_star))
            digits = FOLD_MAX_DIGITS if spread == 0 else min(
                FOLD_MAX_DIGITS, -math.log10(spread / scale) - 0.5)

            def at(key, s_star=s_star, i=i):
                coef = np.polyfit(s[i - 1:i + 2], [p.q[key] for p in pts[i - 1:i + 2]], 2)
                return float(np.polyval(coef, s_star))

            folds.append({"index": i, "r0": r_star,
                          "energy": at("energy"), "force": at("force"),
                          "kind": Kind.FOLD_MIN if a > 0 else "maximum of r0",
                          "refined": False, "digits": round(max(0.0, digits), 1)})
    return folds


def find_events(pts, constraint, neck_threshold):
    out = []
    for i, (a, b) in enumerate(zip(pts, pts[1:])):
        t = a.theta_dot0 / (a.theta_dot0 - b.theta_dot0) if a.theta_dot0 != b.theta_dot0 else 0
        if a.theta_dot0 * b.theta_dot0 < 0:
            out.append({"kind": Kind.THETA_DOT0_ZERO, "index": i, "refined": False,
                        "r0": a.r0 + t * (b.r0 - a.r0)})
        if constraint == "volume" and a.z_contact * b.z_contact < 0:
            t = a.z_contact / (a.z_contact - b.z_contact)
            at_pole = a.z_contact == a.z_pole and b.z_contact == b.z_pole
            out.append({"kind": Kind.SELF_CONTACT, "index": i, "refined": False,
                        "r0": a.r0 + t * (b.r0 - a.r0),
                        "where": "poles" if at_pole else "central region"})
        na, nb = a.neck_radius, b.neck_radius
        if (na >= neck_threshold) != (nb >= neck_threshold):
            kind = Kind.SMALL_NECK if nb < neck_threshold else Kind.NECK_REOPENS
            out.append({"kind": kind, "index": i, "refined": False, "r0": b.r0 if
                        kind == Kind.SMALL_NECK else a.r0, "neck_radius": min(na, nb),
                        "threshold": neck_threshold})
    for i, r_close, r_open in gaps(pts, neck_threshold):
        for kind, r in ((Kind.NECK_CLOSES, r_close), (Kind.NECK_OPENS, r_open)):
            out.append({"kind": kind, "index": i, "refined": False, "r0": r, "digits": 2.0,
                        "gap": [pts[i].r0, pts[i + 1].r0],
                        "message": "neck radius extrapolated linearly to zero; no smooth "
                        "shapes are computed between the two (the continuation steps over)"})
    return out


def _closing(p, q):
    """r0 where the neck radius, linear in r0 through points p and q, reaches 0."""
    if not (math.isfinite(p.neck_radius) and math.isfinite(q.neck_radius)) or \
            p.neck_radius == q.neck_radius or p.r0 == q.r0:
        return None
    slope = (q.neck_radius - p.neck_radius) / (q.r0 - p.r0)
    return q.r0 - q.neck_radius / slope


def gaps(pts, neck_threshold):
    """Steps across which the neck closes: both ends have a neck below the threshold and
    its radius, extrapolated linearly in r0 from either side, vanishes inside the step.
    There the smooth branch ends at a shape with a closed neck (two vesicles touching
    at a point) and another begins; the continuation stepped over the singular family
    between them.  Returns (i, r0 where the neck closes, r0 where it opens)."""
    out = []
    for i in range(1, len(pts) - 2):
        a, b = pts[i], pts[i + 1]
        if not (a.neck_radius < neck_threshold and b.neck_radius < neck_threshold):
            continue
        ra, rb = _closing(pts[i - 1], a), _closing(pts[i + 2], b)
        lo, hi = min(a.r0, b.r0), max(a.r0, b.r0)
        if ra is not None and rb is not None and lo < ra < hi and lo < rb < hi:
            out.append((i, ra, rb))
    return out


def came_back(points, away=0.3, back=0.1) -> bool:
    """Whether a run has come back to its start and passed its nearest point to it (the
    test ``until_closed`` cuts at), checked after each step."""
    if len(points) < 4:
        return False
    cut, closed = until_closed(points, away, back)
    return closed and len(cut) < len(points)


def until_closed(points, away=0.3, back=0.1):
    """(the points up to the first return to the start, whether it returned): a run from
    a fold of an isola comes back round to it and would go round again.  Distance: the
    largest relative change of r0 and the head unknowns; the run has returned when it
    comes within ``back`` after having been ``away`` (the path points are about 0.1
    apart in this measure), and is cut at its nearest point to the start."""
    start = points[0]

    def dist(p):
        return max([abs(p.r0 - start.r0)] + [abs(a - b) / max(1.0, abs(b)) for a, b in
                                             zip(p.x[:sh.N_HEAD], start.x[:sh.N_HEAD])])
    left = False
    for i, p in enumerate(points[1:], 1):
        d = dist(p)
        if d > away:
            left = True
        elif left and d < back:
            j = i
            while j + 1 < len(points) and dist(points[j + 1]) < dist(points[j]):
                j += 1
            return points[:j + 1], True
    return points, False


def _interp(pts, piece, r0, key="energy"):
    i0, i1 = piece
    rs = [pts[i].r0 for i in range(i0, i1 + 1)]
    vs = [pts[i].q[key] for i in range(i0, i1 + 1)]
    if rs[0] > rs[-1]:
        rs, vs = rs[::-1], vs[::-1]
    if not rs[0] <= r0 <= rs[-1]:
        return None
    return float(np.interp(r0, rs, vs))


def _crossings(pts, ps):
    out = []
    for i in range(len(ps)):
        for j in range(i + 1, len(ps)):
            if ps[j][0] == ps[i][1]:
                continue  # adjacent pieces meet at a fold, not a crossing
            ri = [pts[k].r0 for k in range(ps[i][0], ps[i][1] + 1)]
            rj = [pts[k].r0 for k in range(ps[j][0], ps[j][1] + 1)]
            lo, hi = max(min(ri), min(rj)), min(max(ri), max(rj))
            if not lo < hi:
                continue
            grid = np.linspace(lo, hi, 400)
            d = [_interp(pts, ps[i], g) - _interp(pts, ps[j], g) for g in grid]
            for k in range(len(grid) - 1):
                if d[k] == 0 or d[k] * d[k + 1] < 0:
                    t = d[k] / (d[k] - d[k + 1]) if d[k] != d[k + 1] else 0.0
                    r = float(grid[k] + t * (grid[k + 1] - grid[k]))
                    out.append({"r0": r, "energy": _interp(pts, ps[i], r), "pieces": [i, j],
                                "piece_ranges": [list(ps[i]), list(ps[j])], "refined": False,
                                "digits": 2.0})
    return out
