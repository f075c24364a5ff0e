"""Event curves in the (c_s, r0) plane: energy crossings and central self-contacts
continued in c_s (issue 29, part 4; docs/event_curves.md).

At fixed c_s the trace (``trace``) finds, besides its folds, the r0 where two pieces of
the curves have the same h_B (an **energy crossing**: where the shape of least energy
changes) and where the two poles meet at the centre (a **central self-contact**: z at
the pole = 0; past it the shape passes through itself).  Both are zeros of an event
function E(r0) of shapes at fixed (c_s, r0):

* crossing: E = h_B(shape a) - h_B(shape b), two shapes on different pieces;
* self-contact: E = z_pole(shape a).

Followed in c_s, each is a curve r0(c_s) -- with the fold curves (``fold_curves``), the
boundaries of the phase map's regions.  ``EventTracker`` steps it on
``continuation.Walk`` (the loop every curve runs on): a step moves c_s, predicts r0 by
the secant of the last two points, and solves E(r0) = 0 by the secant method, each
value Newton solves (double precision, exact Jacobian) of the shapes at (c_s, r0) from
their states at the last point.  A step is refused if a shape's Jacobian changed sign
(it passed a fold: it would be on another piece) or its head unknowns jumped.

**Where a curve ends on a fold curve.**  A crossing of pieces a and b ends where the
piece a ends, at its fold: there the crossing meets the fold curve (beyond, the curve of
least energy is bounded by the fold curve itself).  The walk then stalls with a shape's
Jacobian nearly singular; the end is reported with the smallest singular value of each
shape's Jacobian (relative), so that "meets a fold" is a measured statement, and the
meeting point is the last point (c_s to about the last step, ``ds_min``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import backends as bk
from .. import continuation as co
from .. import linear
from .. import newton as nt
from .. import problem as pb
from .. import shooting as sh
from .points import point_quantities
from .refine import illinois

KINDS = ("crossing", "self_contact", "closing_neck")

# a step whose head unknowns change by more than this (relative) is a jump, refused
MAX_HEAD_CHANGE = 0.2
# a shape's Jacobian whose smallest singular value is below this fraction of its largest
# at the end of a curve: the curve ends at a fold of that shape
FOLD_SINGULAR = 1e-3
# |dr0/dc_s| above this at the end of a curve: it turns back in c_s (measured: ~200 at
# the walk's last step, 1e-6, before the fixed-area merge; of order 1 elsewhere on the
# curves of docs/event_curves.md, by their figures)
TURN_SLOPE = 50.0
# how far in c_s from a curve's end its meeting with a fold curve is looked for
MEETING_REACH = 0.05
# a neck radius below this at the end of a curve: it ends where a neck closes
NECK_END = 0.02


class EventCurveError(ArithmeticError):
    """The event could not be solved at the start."""


@dataclass
class EventCurve:
    """One event curve, in the order traced from its start (one direction of c_s)."""

    kind: str
    constraint: str
    cs: list = field(default_factory=list)
    r0: list = field(default_factory=list)
    energy: list = field(default_factory=list)  # h_B of shape a at each point
    residual: list = field(default_factory=list)  # |E| at each point
    end: str = ""
    end_kind: str = ""  # "fold", "turn", "neck", "stalled", "range", "steps", "start"
    meets_fold: dict | None = None  # {cs, r0, shape, smallest_singular, at_start}
    final: object = None  # the EventTracker at the last point
    shapes: list = field(default_factory=list)  # the _Shapes at each point (not in JSON)
    # where a neck end was refined: {"limit": _Shape, "other": _Shape, "cs", "r0"}
    neck_meeting: dict | None = None

    def to_json(self) -> dict:
        return {"kind": self.kind, "constraint": self.constraint, "cs": self.cs,
                "r0": self.r0, "energy": self.energy, "residual": self.residual,
                "end": self.end, "end_kind": self.end_kind, "meets_fold": self.meets_fold}


@dataclass
class _Shape:
    x: list
    layout: sh.Layout
    det_sign: int = 0
    # a limit shape (closed necks; ``limit_shapes.LimitSystem`` with this root of the free
    # spheres' radius) instead of a smooth one when set
    root: int | None = None


def _system(constraint, cs, r0, shape: _Shape, layout=None):
    """The shooting system of the shape at (cs, r0): smooth, or the limit shape's."""
    lay = layout or shape.layout
    if shape.root is None:
        return sh.ShootingSystem(bk.FloatBackend(), constraint, cs, r0, lay)
    from . import limit_shapes as ls

    return ls.LimitSystem(bk.FloatBackend(), constraint, cs, r0, lay, shape.root)


def _solve(constraint, cs, r0, shape: _Shape) -> tuple:
    """Newton at (cs, r0) from the shape's state: (new _Shape, evaluation, J) or raises."""
    system = _system(constraint, cs, r0, shape)
    out = nt.newton(system, list(shape.x), 11.0, max_iter=15)
    if not out.converged:
        raise ArithmeticError(f"Newton at c_s = {cs:.10g}, r0 = {r0:.10g}: {out.status}")
    x = [float(v) for v in out.x]
    J = linear.dense(system.linearise(x)[1])
    return (_Shape(x, shape.layout, linear.Factor(J).det_sign(), shape.root),
            out.evaluation, J)


def _left_piece(old: _Shape, new: _Shape) -> str:
    """Why ``new`` (solved from ``old`` at a nearby point) is not on old's piece, or "":
    its Jacobian's determinant changed sign (it passed a fold), or a head unknown moved
    by more than MAX_HEAD_CHANGE relative (it jumped)."""
    if old.det_sign and new.det_sign != old.det_sign:
        return "a shape passed a fold"
    head_old, head_new = np.array(old.x[:sh.N_HEAD]), np.array(new.x[:sh.N_HEAD])
    if np.max(np.abs(head_new - head_old) / np.maximum(1.0, np.abs(head_old))) > \
            MAX_HEAD_CHANGE:
        return "a shape jumped"
    return ""


class EventTracker:
    """One step at a time along an event curve, for ``continuation.Walk``."""

    def __init__(self, constraint, kind, cs, r0, shapes, direction, *, ds0=0.01, ds_max=0.05,
                 ds_min=1e-6):
        if kind not in KINDS:
            raise ValueError(f"kind: expected one of {KINDS}, got {kind!r}")
        self.constraint, self.kind = constraint, kind
        self.direction = 1.0 if direction > 0 else -1.0
        self.ds, self.ds_max, self.ds_min = ds0, ds_max, ds_min
        self.message = ""
        self.slope_E = math.nan  # dE/dr0 at the last event solved
        self.curve = EventCurve(kind, constraint)
        r0, shapes, energy, res = self.solve_event(cs, r0, shapes, r0 * 1e-4)
        self.cs, self.r0, self.shapes = cs, r0, shapes
        self._record(energy, res)
        self.slope_E = self._pending_slope
        self.start_singular = self.fold_at_end()[1]
        self.start_slope_E = self.slope_E
        self._slope = 0.0  # d r0 / d c_s from the last two points
        self._proposal = None

    # -- the event at fixed c_s -------------------------------------------------------
    def _value(self, cs, r0, shapes):
        out, vals = [], {}
        for s in shapes:
            new, ev, _J = _solve(self.constraint, cs, r0, s)
            out.append(new)
            vals.setdefault("energy", []).append(float(ev.totals[pb.I_E]))
            vals.setdefault("z_pole", []).append(float(ev.totals[pb.I_Z]))
        if self.kind == "crossing":
            e = vals["energy"][0] - vals["energy"][1]
        elif self.kind == "closing_neck":
            # the kissing function of the limit shape (limit_shapes.quantities): a smooth
            # branch closes its neck on the family where it vanishes; h_B with the pair's
            from . import limit_shapes as ls

            q = ls.quantities(self.constraint, cs, r0, out[0].x, out[0].layout, out[0].root)
            return float(q["kissing"]), out, float(q["energy"])
        else:
            e = vals["z_pole"][0]
        return e, out, vals["energy"][0]

    def solve_event(self, cs, r0, shapes, dr, max_iter=30):
        """(r0, shapes, h_B of shape a, |E|): the secant method in r0 on E at c_s."""
        a, b = r0, r0 + dr
        fa, sa, _ = self._value(cs, a, shapes)
        fb, sb, hb = self._value(cs, b, sa)
        slope = (fb - fa) / (b - a)  # dE/dr0 over dr (not the converged secant's roundoff)
        for _ in range(max_iter):
            if fb == fa:
                break
            c = b - fb * (b - a) / (fb - fa)
            if not math.isfinite(c) or abs(c - b) > 0.05 * max(1.0, abs(b)):
                raise ArithmeticError(f"the secant left the neighbourhood at c_s = {cs:.10g}")
            fc, sc, hc = self._value(cs, c, sb)
            a, fa, b, fb, sb, hb = b, fb, c, fc, sc, hc
            # the values carry the Newton solves' noise (~3e-13 at fixed area, c_s = 2.4):
            # r0 to 1e-11 is what they can give
            if abs(b - a) < 1e-11 * max(1.0, abs(b)) or abs(fb) < 1e-13:
                self._pending_slope = slope  # taken by accept (or __init__), not before
                return b, sb, hb, abs(fb)
        raise ArithmeticError(f"the secant did not converge at c_s = {cs:.10g}")

    def _record(self, energy, res):
        c = self.curve
        c.cs.append(self.cs)
        c.r0.append(self.r0)
        c.energy.append(energy)
        c.residual.append(res)
        c.shapes.append(list(self.shapes))

    # -- the Walk protocol ----------------------------------------------------------
    def propose(self):
        cs_new = self.cs + self.direction * self.ds
        r_pred = self.r0 + self._slope * (cs_new - self.cs)
        try:
            got = self.solve_event(cs_new, r_pred, self.shapes, 1e-6 * max(1.0, r_pred))
        except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
            self._why = str(exc)
            return None
        self._proposal = (cs_new, *got, self._pending_slope)
        return self._proposal

    def accept(self, proposal) -> bool:
        cs_new, r0_new, shapes, energy, res, slope_E = proposal
        for old, new in zip(self.shapes, shapes):
            why = _left_piece(old, new)
            if why:
                self._why = why
                return False
        self._slope = (r0_new - self.r0) / (cs_new - self.cs)
        self.slope_E = slope_E
        self.cs, self.r0, self.shapes = cs_new, r0_new, shapes
        self._record(energy, res)
        self.ds = min(self.ds_max, self.ds * 1.5)
        return True

    def shrink(self) -> bool:
        self.ds /= 2
        if self.ds < self.ds_min:
            self.message = f"step below {self.ds_min:g} at c_s = {self.cs:.8g} " \
                f"({getattr(self, '_why', '')})"
            return False
        return True

    def maybe_relayout(self):
        out = []
        for s in self.shapes:
            want = co.relayout_wanted(s.layout, s.x, self.constraint)
            if want is None:
                out.append(s)
                continue
            system = _system(self.constraint, self.cs, self.r0, s)
            x, layout = co.relayout(system, list(s.x), want)
            new, _ev, _J = _solve(self.constraint, self.cs, self.r0,
                                  _Shape(x, layout, root=s.root))
            out.append(new)
        self.shapes = out

    def fold_at_end(self):
        """At the last point: the shape whose Jacobian is nearly singular, or None."""
        worst = None
        for k, s in enumerate(self.shapes):
            system = _system(self.constraint, self.cs, self.r0, s)
            sv = np.linalg.svd(linear.dense(system.linearise(s.x)[1]), compute_uv=False)
            ratio = float(sv[-1] / sv[0])
            if worst is None or ratio < worst[1]:
                worst = (k, ratio)
        return worst


def follow_event(constraint, kind, cs, r0, shapes, direction, *, cs_min, cs_max,
                 r_min=0.01, r_max=2.0, max_steps=400, progress=None, **steps) -> EventCurve:
    """An event curve from (cs, r0) (``shapes``: (x, layout) of shape a, and b for a
    crossing, near the event; (x, layout, root) for a limit shape, ``closing_neck``) in
    one direction of c_s, until c_s or r0 leaves its range
    or the step falls below its minimum (at a fold of a shape: ``meets_fold``)."""
    tracker = EventTracker(constraint, kind, cs, r0,
                           [_Shape(list(x), lay, root=rest[0] if rest else None)
                            for x, lay, *rest in shapes], direction, **steps)
    curve = tracker.curve
    curve.final = tracker  # the last point's shapes (not in the JSON)
    walk = co.Walk(tracker, max_steps, errors=(ArithmeticError, ValueError))
    for tr in walk:
        if progress:
            progress(f"{kind} curve at c_s = {tr.cs:.6g}, r0 = {tr.r0:.6g}")
        if not (cs_min <= tr.cs <= cs_max and r_min <= tr.r0 <= r_max):
            curve.end = f"left the range at c_s = {tr.cs:.6g}, r0 = {tr.r0:.6g}"
            curve.end_kind = "range"
            return curve
    curve.end = walk.ending.message
    if walk.ending.kind in ("error", "steps"):
        curve.end_kind = walk.ending.kind
    if walk.ending.kind == "stalled":
        try:
            curve.end_kind, curve.end = _classify_end(tracker, curve.end)
        except (ArithmeticError, ValueError) as exc:
            curve.end_kind = "stalled"
            curve.end += f" (the end could not be classified: {exc})"
        if curve.end_kind == "fold":
            k, ratio = tracker.fold_at_end()
            curve.meets_fold = {"cs": tracker.cs, "r0": tracker.r0, "shape": "ab"[k],
                                "smallest_singular": ratio,
                                "at_start": tracker.start_singular}
    return curve


def _classify_end(tracker, message) -> tuple:
    """Why a curve stalled, from measurements at its last point: ("fold", ...) when a
    shape's Jacobian became nearly singular (its smallest singular value relative to
    the largest below FOLD_SINGULAR and below a tenth of its value at the start);
    ("turn", ...) when dE/dr0 fell below 5 % of its value at the start or |dr0/dc_s|
    rose above TURN_SLOPE (E has a double root there: two events merge, the curve turns
    back in c_s, r0 - r0* ~ sqrt(c_s - c_s*)); ("neck", ...)
    when a shape's neck radius is below NECK_END; else ("stalled", message)."""
    at = f"c_s = {tracker.cs:.8g}, r0 = {tracker.r0:.8g}"
    k, ratio = tracker.fold_at_end()
    if ratio < FOLD_SINGULAR and ratio < 0.1 * tracker.start_singular:
        return "fold", (f"meets a fold of shape {'ab'[k]} at {at} (its Jacobian's smallest "
                        f"singular value {ratio:.1e} of the largest, {tracker.start_singular:.1e}"
                        f" at the start)")
    s0, s1 = abs(tracker.start_slope_E), abs(tracker.slope_E)
    if (math.isfinite(s0) and math.isfinite(s1) and s1 < 0.05 * s0) or \
            abs(tracker._slope) > TURN_SLOPE:
        return "turn", (f"turns at {at}: dE/dr0 = {s1:.1e} ({s0:.1e} at the start), "
                        f"dr0/dc_s = {tracker._slope:.3g}: two events merge")
    for k, s in enumerate(tracker.shapes):
        if s.root is not None:  # a limit shape: its necks are closed by construction
            continue
        q = point_quantities(tracker.constraint, tracker.cs, tracker.r0, s.x, s.layout)
        if q["neck_radius"] < NECK_END:
            tracker.neck_shape = k
            return "neck", (f"the neck of shape {'ab'[k]} closes at {at} (neck radius "
                            f"{q['neck_radius']:.2g})")
    return "stalled", message


def starts_of(bs) -> list:
    """The events of a trace (``BranchSet``, double precision) that become curves:
    (kind, r0, shapes) per energy crossing (outside vanishing-neck gaps) and per central
    self-contact."""
    pts = bs.all_points
    out = []

    def near(piece, r0):
        i0, i1 = piece
        p = pts[min(range(i0, i1 + 1), key=lambda t: abs(pts[t].r0 - r0))]
        return (list(p.x), p.layout)

    for c in bs.crossings:
        if c.get("in_gap"):
            continue
        p1, p2 = c["piece_ranges"]
        out.append(("crossing", c["r0"], [near(p1, c["r0"]), near(p2, c["r0"])]))
    for e in bs.events:
        if e["kind"] == "self_contact" and e.get("where") == "poles" and "index" in e:
            p = pts[e["index"]]
            out.append(("self_contact", e["r0"], [(list(p.x), p.layout)]))
    return out


def closing_neck_starts(trace: dict) -> list:
    """The closing necks of a trace (``branches.traced_json``) as starts of event curves:
    (kind, r0, shapes) per kissing point of its limit-shape families (``limit_shapes``:
    where the family's kissing function vanishes, a smooth branch closes its neck on
    it), the shape the family's limit shape there (x, layout, root)."""
    from . import limit_shapes as ls

    out = []
    for fam in ls.families(trace):
        for e in ls.family_events(fam, trace):
            if e["kind"] != "kissing" or not e.get("refined"):
                continue
            if any(abs(e["r0"] - r) < 1e-6 for _k, r, _s in out):
                continue  # reached from both of its families' ends: one curve
            x, layout = ls.family_solution(fam, e["r0"])
            out.append(("closing_neck", e["r0"], [(list(x), layout, fam.root)]))
    return out


def piece_crossings(pieces, samples=400) -> list:
    """The energy crossings at one c_s between named pieces (``named.Piece``: the trace's
    and the found curves', e.g. ``named.catalogue(..., isolas=True)``) of which at least
    one is on a found curve (an isola; the traced curves' own crossings are the trace's,
    ``starts_of``): (kind, r0, shapes) as ``starts_of`` gives them.  Each sign change of
    h_B(a) - h_B(b) (``Piece.energy_at``, the cubic Hermite interpolant) on ``samples``
    r0 strictly inside the common range, the shapes the points of each piece nearest to
    it (the walk's first secant solves it); none where one of them has passed through
    itself (z_contact < 0)."""
    out = []
    for i, a in enumerate(pieces):
        for b in pieces[i + 1:]:
            if not (a.curve.startswith("isola") or b.curve.startswith("isola")):
                continue
            lo = max(a.r0_range[0], b.r0_range[0])
            hi = min(a.r0_range[1], b.r0_range[1])
            if not (len(a.points) > 1 and len(b.points) > 1 and hi > lo):
                continue
            rs = np.linspace(lo, hi, samples + 2)[1:-1]  # the ends are folds: d = 0 there
            d = [a.energy_at(r) - b.energy_at(r) for r in rs]
            for k in range(len(rs) - 1):
                if d[k] == 0 or d[k] * d[k + 1] >= 0:
                    continue
                r0 = float(rs[k] - d[k] * (rs[k + 1] - rs[k]) / (d[k + 1] - d[k]))
                near = [min(p.points, key=lambda q: abs(q.r0 - r0)) for p in (a, b)]
                if any((q.q.get("z_contact") or 0.0) < 0 for q in near):
                    continue  # a shape through itself: no vesicle, no boundary
                shapes = [(list(q.x), q.layout) for q in near]
                if any(_same_crossing(r0, shapes, o) for o in out):
                    continue  # two pieces that run on the same shapes (a retraced piece)
                out.append(("crossing", r0, shapes, (a.name, b.name)))
    return out


def _same_crossing(r0, shapes, other) -> bool:
    """Whether a crossing at r0 of these two shapes is ``other`` again: the same r0 (to
    1e-6) and the same pair of shapes (head unknowns to 1e-6 relative, in either
    order) -- a piece that retraces another's shapes crosses where it does."""
    _k, r1, shapes1, _names = other
    if abs(r0 - r1) > 1e-6:
        return False

    def head(shape):
        return np.array(shape[0][:sh.N_HEAD], dtype=float)

    def same(s, t):
        a, b = head(s), head(t)
        return bool(np.all(np.abs(a - b) <= 1e-6 * np.maximum(1.0, np.abs(a))))

    return (same(shapes[0], shapes1[0]) and same(shapes[1], shapes1[1])) or \
        (same(shapes[0], shapes1[1]) and same(shapes[1], shapes1[0]))


def follow_starts(constraint, cs, starts, lo, hi, progress=None) -> list:
    """Each start (kind, r0, shapes, ...) continued both ways in c_s over [lo, hi]: a list
    of ``EventCurve``; one that could not start is a curve whose ``end`` says why."""
    curves = []
    for kind, r0, shapes, *_rest in starts:
        for direction in (-1.0, 1.0):
            try:
                curves.append(follow_event(constraint, kind, cs, r0, shapes, direction,
                                           cs_min=lo, cs_max=hi, progress=progress))
            except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
                c = EventCurve(kind, constraint)
                c.end = f"could not start at c_s = {cs:g}, r0 = {r0:.6g}: {exc}"
                c.end_kind = "start"
                curves.append(c)
    return curves


def event_curves_from(constraint, cs, bs, lo, hi, progress=None) -> list:
    """Every event of the trace ``bs`` at ``cs`` continued both ways in c_s over [lo, hi]:
    a list of ``EventCurve`` (those that could not start are left out, with a curve whose
    ``end`` says why)."""
    return follow_starts(constraint, cs, starts_of(bs), lo, hi, progress)


def meetings(curves, tol_cs=1e-4, tol_r0=5e-3) -> list:
    """Where event curves end on other curves, each once: a crossing curve on a fold
    curve ("meets a fold"), two crossing curves at a common turn ("merge": the energy
    curves of the pieces touch there, and below it one piece is above the other at every
    r0).  c_s to about the walk's last step (``cs_step``)."""
    out = []
    for i, c in enumerate(curves):
        if not c.cs or c.end_kind not in ("fold", "turn", "neck"):
            continue
        cs, r0 = c.cs[-1], c.r0[-1]
        if c.end_kind in ("fold", "neck"):
            what = "meets a fold" if c.end_kind == "fold" else "ends where a neck closes"
            m = {"kind": f"{c.kind} {what}", "cs": cs, "r0": r0, "curves": [i],
                 "digits": 4.0}  # two walks to a step of 1e-6 from different c_s: 3e-5
            if c.end_kind == "fold" and c.final is not None:
                try:
                    m.update(refine_fold_meeting(c.final, "ab".index(c.meets_fold["shape"])))
                except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
                    m["refine"] = f"not refined: {exc}"
                if m.pop("at_cusp", False):
                    m["kind"] = f"{c.kind} ends at a cusp of the fold curve"
            if c.end_kind == "neck" and c.kind == "crossing" and c.final is not None:
                necks = [(j, d) for j, d in ((j, _nearest(o, cs, r0)) for j, o in
                                             enumerate(curves) if o.kind == "closing_neck")
                         if d[0] < NECK_MEETING_NEAR]
                near = sorted(necks, key=lambda t: t[1][0])[:1] or [(None, (0, None))]
                for j, (_dist, p) in near:
                    try:
                        m.update(refine_neck_meeting(c, curves[j] if j is not None else None,
                                                     p))
                        if j is not None:
                            m["curves"].append(j)
                    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
                        m["refine"] = f"not refined: {exc}"
            out.append(m)
            continue
        same = [m for m in out if m["kind"] == f"{c.kind}s merge" and
                abs(m["cs"] - cs) < tol_cs and abs(m["r0"] - r0) < tol_r0]
        if same:
            m = same[0]
            m["curves"].append(i)
            if not m.get("refined"):  # between the two ends (r0 ~ sqrt at a turn)
                m["r0"] = (m["r0"] + r0) / 2
        else:
            m = {"kind": f"{c.kind}s merge", "cs": cs, "r0": r0, "curves": [i], "digits": 5.0}
            if c.kind in ("crossing", "closing_neck") and c.final is not None:
                try:  # (the extremal event function's zero: either kind)
                    m.update(refine_merge(c.final))
                except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
                    m["refine"] = f"not refined: {exc}"
                    m["kind"] = f"{c.kind} curve turns (not confirmed)"
            out.append(m)
    out.extend(curve_crossings(curves))
    return sorted(out, key=lambda m: m["cs"])


def _segment_hit(p, q, a, b):
    """(t, u) with p + t (q - p) = a + u (b - a), both in [0, 1], or None."""
    d1, d2 = (q[0] - p[0], q[1] - p[1]), (b[0] - a[0], b[1] - a[1])
    den = d1[0] * d2[1] - d1[1] * d2[0]
    if den == 0:
        return None
    w = (a[0] - p[0], a[1] - p[1])
    t = (w[0] * d2[1] - w[1] * d2[0]) / den
    u = (w[0] * d1[1] - w[1] * d1[0]) / den
    return (t, u) if 0 <= t <= 1 and 0 <= u <= 1 else None


# Where two crossing curves cross within this of an end of either (in c_s and r0), it
# is their common end (a merge), not a crossing of the two.
CROSS_END_GAP = 1e-3


def curve_crossings(curves) -> list:
    """Where two energy-crossing curves cross each other in (c_s, r0) away from their
    ends: four shapes in two pairs of equal h_B at one point -- a **triple point** of the
    map where the pairs share a shape (their h_B there agree: three pieces of one
    energy), else two independent degeneracies.  Located on the polylines (the points
    are <= 0.05 apart in c_s: ~3 digits); each pair once."""
    out = []
    cr = [(i, c) for i, c in enumerate(curves) if c.kind == "crossing" and len(c.cs) >= 2]
    for k, (i, c1) in enumerate(cr):
        P = list(zip(c1.cs, c1.r0))
        for j, c2 in cr[k + 1:]:
            Q = list(zip(c2.cs, c2.r0))
            for m in range(len(P) - 1):
                for n in range(len(Q) - 1):
                    hit = _segment_hit(P[m], P[m + 1], Q[n], Q[n + 1])
                    if hit is None:
                        continue
                    t, u = hit
                    cs = P[m][0] + t * (P[m + 1][0] - P[m][0])
                    r0 = P[m][1] + t * (P[m + 1][1] - P[m][1])
                    ends = [P[0], P[-1], Q[0], Q[-1]]
                    if any(abs(cs - e[0]) < CROSS_END_GAP and abs(r0 - e[1]) < CROSS_END_GAP
                           for e in ends):
                        continue
                    if any(o["curves"] == [i, j] and abs(o["cs"] - cs) < 1e-9 and
                           abs(o["r0"] - r0) < 1e-9 for o in out):
                        continue  # at a vertex of both polylines: found once already
                    e1 = c1.energy[m] + t * (c1.energy[m + 1] - c1.energy[m])
                    e2 = c2.energy[n] + u * (c2.energy[n + 1] - c2.energy[n])
                    gap = abs(e1 - e2)
                    out.append({"kind": "crossing curves cross" +
                                (" (triple point)" if gap < 1e-3 * max(1.0, abs(e1))
                                 else " (independent pairs)"),
                                "cs": cs, "r0": r0, "curves": [i, j], "digits": 3.0,
                                "energy_gap": gap})
    return out


def refine_merge_at(tracker, merge, dps, max_iter=12) -> object:
    """The merge of two crossings at dps digits (wp = dps + guard digits): the
    construction of ``refine_merge`` on working-precision solves of the two shapes
    (``solver.mp_system``; Newton from their double-precision states), started from the
    double-precision merge ``merge`` ({cs, r0}).  Returns (c_s, r0) as mpf."""
    from .. import solver as sv  # noqa: PLC0415 (the working precision only here)

    wp = dps + sv.guard_digits(tracker.constraint, float(merge["r0"]))
    ctx = sv.working_context(wp)
    state = [(list(s_.x), s_.layout) for s_ in tracker.shapes]

    def E(cs, r):
        out = []
        for k, (x, lay) in enumerate(state):
            _ctx, system = sv.mp_system(tracker.constraint, cs, 0.5, x, lay.nodes, wp)
            # to wp - 2 digits: the parabolas below divide E's differences by h^2
            res = nt.newton(system.at_r0(_ctx.mpf(r)), x, wp - 2, max_iter=30)
            if not res.converged:
                raise ArithmeticError(f"Newton at c_s = {float(cs):.12g}, r0 = "
                                      f"{float(r):.12g}, dps {dps}: {res.status}")
            state[k] = (list(res.x), lay)
            out.append(res.evaluation.totals[pb.I_E])
        return ctx.mpf(out[0] - out[1])

    def m_of(cs, r0):
        h, r = ctx.mpf("1e-4"), ctx.mpf(r0)
        for _ in range(max_iter):
            fm, f0, fp = E(cs, r - h), E(cs, r), E(cs, r + h)
            step = -h * (fp - fm) / (2 * (fp - 2 * f0 + fm))
            r += step
            # r0 at the extremum to about sqrt(E's error): 10^-(wp/2 - 2) is reachable;
            # m (the value there) is insensitive to it, off by its square
            h = max(abs(step), ctx.mpf(10) ** -(wp // 2 - 1))
            if abs(step) < ctx.mpf(10) ** -(wp // 2 - 2):
                return r, E(cs, r)
        raise ArithmeticError(f"the parabolas in r0 did not converge at c_s = {float(cs):.12g}")

    c1 = ctx.mpf(merge["cs"])
    c0 = c1 + ctx.mpf("1e-7")
    r1, m1 = m_of(c1, merge["r0"])
    _r, m0 = m_of(c0, merge["r0"])
    for _ in range(max_iter):
        if m1 == m0:
            return c1, r1
        c2 = c1 - m1 * (c1 - c0) / (m1 - m0)
        c0, m0 = c1, m1
        r1, m1 = m_of(c2, r1)
        c1 = c2
        if abs(c1 - c0) < ctx.mpf(10) ** -(dps + 2):
            return c1, r1
    raise ArithmeticError(f"the secant in c_s did not converge at dps {dps}")


def _vertex(f, r0, h):
    """The extremum of f near r0 by successive parabolas, h shrinking: (r0*, f(r0*))."""
    fr = f(r0)
    for _ in range(6):
        fm, fp = f(r0 - h), f(r0 + h)
        den = fp - 2 * fr + fm
        if den == 0:
            break
        step = -h * (fp - fm) / (2 * den)
        if abs(step) > 2 * h:
            step = math.copysign(2 * h, step)
        r0 += step
        fr = f(r0)
        h = max(abs(step), 1e-7 * max(1.0, abs(r0)))
        if abs(step) < 1e-9 * max(1.0, abs(r0)):
            break
    return r0, fr


def _digits(error) -> float:
    """Digits of a double-precision location from an error estimate, capped at 12."""
    if not math.isfinite(error):
        raise ArithmeticError("no error estimate (the iteration did not run)")
    return 12.0 if error == 0 else round(max(0.0, min(12.0, -math.log10(error))), 1)


def refine_fold_meeting(tracker, k, max_iter=40) -> dict:
    """Where an event curve meets a fold curve, in double precision.  D(c_s): the event
    function with shape k at its fold (``fold_curves.locate_fold``: F = 0, g = 0 in
    (x, r0) at fixed c_s) and the other shape solved at the fold's r0.  From the walk's
    last c_s onwards, steps doubling from 1e-5: where D changes sign the meeting is its
    zero (regula falsi, Illinois); where the fold itself vanishes first (D -> 0 without
    a change of sign: the two folds of an S-bend merge), the curve ends at the **cusp**
    of the fold curve: bisection on "the fold exists" brackets it (to ~1e-5: the fold's
    Newton fails before the folds merge), and the cusp's own extended system
    (``turning.locate_double``: F = 0, g = 0, w^T F_xx[v, v] = 0) from the last fold gives
    it to double precision (11 digits claimed; ``folds --dps`` for more).
    Returns {cs, r0, digits, refined, at_cusp}."""
    from . import fold_curves as fc  # noqa: PLC0415 (a sibling, only here)

    constraint, direction = tracker.constraint, tracker.direction
    state = {"shapes": list(tracker.shapes), "r0": tracker.r0}

    def D(cs):
        a = state["shapes"][k]
        point = type("Seed", (), {"x": a.x, "r0": state["r0"], "layout": a.layout})()
        f = fc.locate_fold(constraint, cs, point)
        shapes = list(state["shapes"])
        shapes[k] = _Shape(list(f.x), f.layout)
        vals = []
        for j, s_ in enumerate(shapes):
            if j != k:
                old = s_
                s_, _ev, _J = _solve(constraint, cs, f.r0, s_)
                if _left_piece(old, s_):
                    raise ArithmeticError(f"the other shape left its piece at c_s = {cs:.10g}")
                shapes[j] = s_
            system = sh.ShootingSystem(bk.FloatBackend(), constraint, cs, f.r0, s_.layout)
            vals.append(system.evaluate(s_.x).totals)
        state.update(shapes=shapes, r0=f.r0)
        if tracker.kind == "crossing":
            return float(vals[0][pb.I_E] - vals[1][pb.I_E])
        return float(vals[0][pb.I_Z])

    c_good = tracker.cs
    d_good = D(c_good)
    d_start = abs(d_good)
    good_state = dict(state)
    h = 1e-5
    for _ in range(max_iter):
        c_try = c_good + direction * h
        if abs(c_try - tracker.cs) > MEETING_REACH:
            raise ArithmeticError(f"no zero of the event function along the fold within "
                                  f"{MEETING_REACH:g} in c_s")
        try:
            d_try = D(c_try)
        except (fc.FoldCurveError, ArithmeticError, np.linalg.LinAlgError):
            state.update(good_state)
            break  # no fold there (or the other shape left its piece): bisect below
        if d_try * d_good <= 0:  # a zero of D between: regula falsi on the bracket
            slope = abs(d_try - d_good) / abs(c_try - c_good)
            root, f_root, other, _it = illinois(D, c_good, c_try, d_good, d_try,
                                                lambda a, b, fc_: abs(a - b) < 1e-13, 60)
            if not abs(f_root) <= max(1e-12, 1e-6 * d_start):
                raise ArithmeticError(f"D changes sign at c_s = {root:.10g} without a zero "
                                      f"there (|D| = {abs(f_root):.1e}): a jump")
            # the bracket's width, or what D's noise (~1e-13) allows at this slope
            return {"cs": root, "r0": state["r0"],
                    "digits": _digits(max(abs(root - other), 1e-13 / slope)),
                    "refined": True, "at_cusp": False}
        c_good, d_good, good_state = c_try, d_try, dict(state)
        h *= 2
    else:
        raise ArithmeticError("no zero of the event function along the fold in reach")
    lo, hi = c_good, c_try  # the fold exists at lo, not at hi: bisect
    while abs(hi - lo) > 1e-9:
        mid = (lo + hi) / 2
        try:
            D(mid)
            lo, good_state = mid, dict(state)
        except (fc.FoldCurveError, ArithmeticError, np.linalg.LinAlgError):
            state.update(good_state)
            hi = mid
    # the cusp itself: its minimally extended system (``turning``) from the last fold
    from . import turning as tu  # noqa: PLC0415

    a = good_state["shapes"][k]
    seed = fc.FoldPoint(lo, good_state["r0"], list(a.x), a.layout, 0.0)
    z, *_rest = tu.locate_double(constraint, "cusp", seed)
    n = len(a.x)
    cs_cusp, r0_cusp = float(z[n + 1]), float(z[n])
    if abs(cs_cusp - lo) > 1e-3:
        raise ArithmeticError(f"the fold vanishes near c_s = {lo:.8g} but the cusp found "
                              f"from there is at {cs_cusp:.8g}")
    # locate_double stops at relative corrections below 1e-11: a convergence estimate;
    # claimed one digit less (``folds --dps`` gives the cusp with checked digits)
    return {"cs": cs_cusp, "r0": r0_cusp, "digits": 10.0, "refined": True, "at_cusp": True,
            "fold_vanishes": lo}


# A closing-neck curve is taken as the one a crossing's neck end lies on when one of its
# points is this close to the end (in max(|d c_s|, |d r0|)).
NECK_MEETING_NEAR = 0.03


def _nearest(curve, cs, r0) -> tuple:
    """(distance, index) of the curve's point nearest (cs, r0), max-norm."""
    if not curve.cs:
        return (math.inf, -1)
    d = [max(abs(c - cs), abs(r - r0)) for c, r in zip(curve.cs, curve.r0)]
    i = int(np.argmin(d))
    return (d[i], i)


def refine_neck_meeting(crossing, closing, index, max_iter=40) -> dict:
    """Where a crossing curve ends because one of its shapes closes its neck: the point on
    the closing-neck curve ``closing`` (its point ``index`` the nearest; None: the limit
    shape started from the closing shape itself, ``limit_shapes.start_at_closure``, and
    the closing neck solved from there) where the other
    shape's h_B equals the limit shape's (the closing shape's limit: the neck's energy
    vanishes with it).  D(c_s) = h_B(limit shape) - h_B(other shape), both at the
    closing neck's r0(c_s) (the kissing function's zero at fixed c_s, the secant in r0
    as the walk solves it); from the crossing's last c_s, steps doubling from 1e-5 both
    ways until D changes sign, then its zero by regula falsi (Illinois).  Double
    precision; digits from the bracket or D's noise (~1e-13) at its slope.
    Returns {cs, r0, digits, refined}."""
    constraint = crossing.constraint
    tracker = crossing.final
    k = getattr(tracker, "neck_shape", None)
    if k is None:
        raise ArithmeticError("the crossing's closing shape is not known")
    other0 = tracker.shapes[1 - k]
    if closing is not None:
        cs_n, r0_n, limit0 = closing.cs[index], closing.r0[index], closing.shapes[index][0]
    else:
        from . import limit_shapes as ls  # noqa: PLC0415 (a sibling, only here)

        a = tracker.shapes[k]
        x, layout, root = ls.start_at_closure(constraint, tracker.cs, {
            "r0": tracker.r0, "x": a.x, "nodes": a.layout.nodes, "s0": a.layout.s0})
        cs_n, r0_n, limit0 = tracker.cs, tracker.r0, _Shape(x, layout, root=root)
    neck = EventTracker(constraint, "closing_neck", cs_n, r0_n, [limit0], 1.0)
    state = {"limit": neck.shapes, "other": other0, "r0": neck.r0, "cs": neck.cs}

    def D(cs):
        guess = state["r0"]
        r0c, limit, h_limit, _res = neck.solve_event(cs, guess, state["limit"],
                                                     1e-6 * max(1.0, guess))
        other, ev, _J = _solve(constraint, cs, r0c, state["other"])
        if _left_piece(state["other"], other):
            raise ArithmeticError(f"the other shape left its piece at c_s = {cs:.10g}")
        state.update(limit=limit, other=other, r0=r0c, cs=cs)
        return float(h_limit - ev.totals[pb.I_E])

    c0 = tracker.cs
    d0 = D(c0)
    start = dict(state)
    h = 1e-5
    for _ in range(max_iter):
        for sign in (tracker.direction, -tracker.direction):
            c_try = c0 + sign * h
            if abs(c_try - c0) > MEETING_REACH:
                raise ArithmeticError(f"no zero of h_B(limit) - h_B(other) along the "
                                      f"closing neck within {MEETING_REACH:g} in c_s")
            state.update(start)
            try:
                d_try = D(c_try)
            except (ArithmeticError, np.linalg.LinAlgError):
                continue
            if d_try * d0 <= 0:
                state.update(start)
                D(c0)  # the states at the bracket's near end
                slope = abs(d_try - d0) / h
                root, f_root, other, _it = illinois(D, c0, c_try, d0, d_try,
                                                    lambda a, b, fc_: abs(a - b) < 1e-13, 60)
                if not abs(f_root) <= max(1e-12, 1e-6 * abs(d0)):
                    raise ArithmeticError(f"D changes sign at c_s = {root:.10g} without a "
                                          f"zero there (|D| = {abs(f_root):.1e}): a jump")
                D(root)
                crossing.neck_meeting = {"limit": state["limit"][0], "other": state["other"],
                                         "cs": root, "r0": state["r0"]}
                return {"cs": root, "r0": state["r0"],
                        "digits": _digits(max(abs(root - other), 1e-13 / slope)),
                        "refined": True}
        h *= 2
    raise ArithmeticError("no zero of h_B(limit) - h_B(other) along the closing neck in "
                          "reach")


def refine_neck_meeting_at(crossing, dps, max_iter=12) -> tuple:
    """A crossing's neck end (``refine_neck_meeting`` done first) at dps digits (wp = dps +
    guard digits): Newton in (c_s, r0) on the two conditions together -- the limit
    shape's kissing function k_central + k_sphere - 2 c_s = 0 and h_B(limit shape) =
    h_B(other shape) -- each value two working-precision Newton solves (the limit shape's
    ``limit_shapes.LimitSystem`` and the smooth shape's, from their double states,
    chord Jacobians from double), the 2 x 2 Jacobian by differences of step
    10^-(wp/2).  Returns (c_s, r0) as mpf."""
    from .. import solver as sv  # noqa: PLC0415 (the working precision only here)
    from . import limit_shapes as ls  # noqa: PLC0415

    meet = crossing.neck_meeting
    if meet is None:
        raise ArithmeticError("the neck end was not refined in double precision")
    constraint = crossing.constraint
    wp = dps + sv.guard_digits(constraint, float(meet["r0"]))
    ctx = sv.working_context(wp)
    lim, other = meet["limit"], meet["other"]
    jac = {}
    for key, shp, system in (
            ("limit", lim, ls.LimitSystem(bk.FloatBackend(), constraint, meet["cs"],
                                          meet["r0"], lim.layout, lim.root)),
            ("other", other, sh.ShootingSystem(bk.FloatBackend(), constraint, meet["cs"],
                                               meet["r0"], other.layout))):
        jac[key] = system.jacobian(shp.x, system.evaluate(shp.x))
    state = {"limit": list(lim.x), "other": list(other.x)}

    def G(cs, r):
        _c, base = sv.mp_system(constraint, cs, r, state["limit"], lim.layout.nodes, wp)
        system = ls.LimitSystem(base.b, constraint, base.params.cs, base.r0, base.layout,
                                lim.root)
        out = nt.newton(system, state["limit"], wp - 2, jac["limit"], max_iter=30)
        _c2, smooth = sv.mp_system(constraint, cs, r, state["other"], other.layout.nodes, wp)
        out2 = nt.newton(smooth, state["other"], wp - 2, jac["other"], max_iter=30)
        if not (out.converged and out2.converged):
            raise ArithmeticError(f"Newton at c_s = {float(cs):.12g}, r0 = {float(r):.12g}, "
                                  f"dps {dps}: {out.status}, {out2.status}")
        state.update(limit=list(out.x), other=list(out2.x))
        q = ls.working_quantities(base.b.ctx, system, out)
        return [ctx.mpf(q["kissing"]), ctx.mpf(q["energy"] - out2.evaluation.totals[pb.I_E])]

    # the start point is the double refinement's result, not an input: exact binary value
    c, r = ctx.mpf(meet["cs"]), ctx.mpf(meet["r0"])
    h = ctx.mpf(10) ** -(wp // 2)
    tol = ctx.mpf(10) ** -(dps + 2)
    for _ in range(max_iter):
        g0 = G(c, r)
        gc, gr = G(c + h, r), G(c, r + h)
        J = ctx.matrix([[(gc[i] - g0[i]) / h, (gr[i] - g0[i]) / h] for i in range(2)])
        dc, dr = ctx.lu_solve(J, ctx.matrix([-g0[0], -g0[1]]))
        c, r = c + dc, r + dr
        if max(abs(dc), abs(dr)) < tol:
            return c, r
    raise ArithmeticError(f"the neck end did not converge at dps {dps} in {max_iter} steps")


def refine_merge(tracker, max_iter=12) -> dict:
    """The turn where two energy crossings merge, in double precision: at the turn
    E(r0) = h_B(a) - h_B(b) has a double root, so c_s* is the zero of the extremal value
    m(c_s) = extr_r0 E (a simple zero), by the secant method in c_s, each m by successive
    parabolas in r0.  Both shapes stay regular there (no fold), unlike the walk in c_s at
    fixed r0.  Returns {cs, r0, digits, refined}; digits from the last secant change."""
    shapes = list(tracker.shapes)

    def m_of(cs, r0):
        def f(r):
            nonlocal shapes
            e, shapes, _h = tracker._value(cs, r, shapes)
            return e
        return _vertex(f, r0, 2e-3)

    c1, r1 = tracker.cs, tracker.r0
    r1, m1 = m_of(c1, r1)
    c0 = c1 + (c1 - tracker.curve.cs[-2]) if len(tracker.curve.cs) > 1 else c1 + 1e-5
    r0_, m0 = m_of(c0, r1)
    change, slope = math.inf, math.nan
    for _ in range(max_iter):
        if m1 == m0:
            break
        slope = abs(m1 - m0) / abs(c1 - c0)
        c2 = c1 - m1 * (c1 - c0) / (m1 - m0)
        change = abs(c2 - c1)
        c0, m0 = c1, m1
        r1, m1 = m_of(c2, r1)
        c1 = c2
        if change < 1e-13 * max(1.0, abs(c1)):
            break
    if not math.isfinite(change) or not slope > 0:
        raise ArithmeticError(f"the secant in c_s did not move from c_s = {c1:.10g}")
    if not (abs(m1) < 1e-10 and abs(c1 - tracker.cs) < 1e-4):
        # no simple zero of m near the end: the curve did not turn there
        raise ArithmeticError(f"no merge near c_s = {tracker.cs:.8g} (the extremal energy "
                              f"difference is {m1:.1e} at c_s = {c1:.8g})")
    # the last change, or what the energies' noise (~1e-13) allows at m's slope
    digits = _digits(max(change, 1e-13 / slope))
    return {"cs": c1, "r0": r1, "digits": digits, "refined": True,
            "residual": abs(m1)}
