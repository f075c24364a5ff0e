"""A point of a traced curve of shapes: its quantities and profile features.

``BranchPoint`` (r0, the double-precision unknowns, their layout and every
quantity of a solve), ``Branch`` (one continuation run), ``BranchSet`` (the
curves of one trace with their folds, events and crossings),
``point_quantities`` and ``profile_features`` (neck radius, interior minima
of z), and ``solve_between`` (a shape at a given r0 on a traced piece).
Double precision throughout; the tracer (``trace``), the refinement
(``refine``) and the limit shapes (``limit_shapes``) build on these.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from .. import backends as bk
from .. import newton as nt
from .. import problem as pb
from .. import shooting as sh

DEFAULT_R_MIN = 0.01
DEFAULT_DISC_GAP = 0.03
DEFAULT_NECK_THRESHOLD = 0.01
# Largest arclength step of the tracer.  With 0.3 (the solver's value) the curve from
# r0 -> 0 at fixed volume, c_s = 2.55, jumped onto another branch at r0 = 0.362
# (dotTheta_0 from 0.07 to -0.22 in one step); 0.1 follows it to its closing neck.
TRACE_DS_MAX = 0.1


@dataclass(frozen=True)
class TraceOptions:
    """How a curve is traced (one object for every function that traces or caches):
    where a run stops (``r_min``: r0 -> 0 reached; ``disc_gap``: sqrt(2) - r0 below it,
    fixed area; ``neck_threshold``: a neck below it is closing), the largest arclength
    step and the step limit of a run."""

    r_min: float = DEFAULT_R_MIN
    disc_gap: float = DEFAULT_DISC_GAP
    neck_threshold: float = DEFAULT_NECK_THRESHOLD
    ds_max: float = TRACE_DS_MAX
    max_steps: int = 2000

    def replace(self, **changes) -> TraceOptions:
        return dataclasses.replace(self, **changes)

    def key(self) -> dict:
        """The cache key's part for these options (exact reprs of the floats)."""
        return {"neck": repr(float(self.neck_threshold)), "r_min": repr(float(self.r_min)),
                "disc_gap": repr(float(self.disc_gap)), "ds_max": self.ds_max,
                "max_steps": self.max_steps}


DEFAULT_TRACE = TraceOptions()
# A run round a curve that is not the sphere's (an isola, a curve found by deflation): it
# comes back round (``trace.came_back``) long before this.
ISOLA_RUN = TraceOptions(max_steps=400)
QUANTITY_KEYS = ("theta_dot0", "theta_ddot0", "mu", "p", "ell_p", "area", "volume",
                 "total_mean_curvature", "energy", "force", "force_scaling", "z_pole",
                 "neck_radius", "z_contact")


class Kind(str, enum.Enum):
    """What a fold, an event or the end of a run is: the ``kind`` of its record.  A
    member is its text (equal to it, hashed, printed and written to JSON as it), so
    readers of a trace's JSON compare the text they read with ``Kind.NECK_CLOSES``."""

    __str__ = str.__str__
    __format__ = str.__format__
    __hash__ = str.__hash__

    # folds
    FOLD_MAX = "maximum of r0"
    FOLD_MIN = "minimum of r0"
    # events along a traced curve (``trace.find_events``, the refinements)
    THETA_DOT0_ZERO = "theta_dot0_zero"
    SELF_CONTACT = "self_contact"
    SMALL_NECK = "small_neck"
    NECK_REOPENS = "neck_reopens"
    NECK_CLOSES = "neck_closes"
    NECK_OPENS = "neck_opens"
    BRANCH_POINT = "branch_point"
    BRANCH_END = "branch_end"
    # events on a limit-shape family
    KISSING = "kissing"
    CROSSING = "crossing"
    # ends of a run (``stops``)
    MAX_CONSTRICTION = "max_constriction"
    DISC_LIMIT = "disc_limit"
    STALLED = "stalled"
    RANGE = "range"
    CLOSED_CURVE = "closed_curve"
    STEP_LIMIT = "step_limit"
    NOT_STARTED = "not_started"


@dataclass
class BranchPoint:
    """One point of a traced branch (double precision)."""

    r0: float
    x: list
    layout: sh.Layout
    q: dict  # QUANTITY_KEYS -> float

    def __getattr__(self, name):
        q = self.__dict__.get("q")
        if q is not None and name in q:
            return q[name]
        raise AttributeError(name)


@dataclass
class Branch:
    """One continuation run from a start, in one direction, to its end."""

    constraint: str
    cs: float
    start: str  # "sphere"
    direction: int  # +1: r0 increasing at the start; -1: decreasing
    points: list
    end: dict  # kind, r0, message

    @property
    def label(self) -> str:
        """The run's name: "sphere -", "sphere +", "max_constriction +", ..."""
        return run_label(self.start, self.direction)


@dataclass
class BranchSet:
    constraint: str
    cs: float
    dps: int
    branches: list
    curves: list = field(default_factory=list)  # connected curves of points
    pieces: list = field(default_factory=list)  # (i0, i1) in all_points, r0 monotone
    folds: list = field(default_factory=list)
    crossings: list = field(default_factory=list)
    events: list = field(default_factory=list)
    seconds: float = 0.0

    @property
    def points(self):
        """The whole curve in order, from the end of the descending run to the end of
        the ascending one (through the sphere)."""
        return joined([b.points for b in self.branches if b.direction < 0],
                      [b.points for b in self.branches if b.direction > 0])

    @property
    def all_points(self):
        """The curves concatenated (indices of folds, events and pieces refer to this)."""
        return [p for c in self.curves for p in c]

    def to_json(self, points: bool = False) -> dict:
        """JSON-ready: refined numbers (mpf) as strings of dps digits, double-precision
        ones as floats (their ``digits`` field says how many are good)."""
        def clean(d):
            return {k: json_value(v, self.dps) for k, v in d.items() if k != "index"}

        out = {
            "constraint": self.constraint, "cs": json_value(self.cs, self.dps), "dps": self.dps,
            "seconds": round(self.seconds, 3),
            "folds": [clean(f) for f in self.folds],
            "crossings": [clean(c) for c in self.crossings],
            "events": [clean(e) for e in self.events],
            "branches": [{"start": b.start, "direction": b.direction, "end": b.end,
                          "n_points": len(b.points)} for b in self.branches],
        }
        if points:
            for b, d in zip(self.branches, out["branches"]):
                # x and the layout let a point be re-solved (a shape on a chosen branch)
                d["points"] = [{"r0": p.r0, **{k: json_value(v, 17) for k, v in p.q.items()},
                                "x": [float(t) for t in p.x],
                                "nodes": [float(t) for t in p.layout.nodes],
                                "s0": float(p.layout.s0)} for p in b.points]
        return out


def run_label(start: str, direction) -> str:
    """A run's name in the JSON, the tables and the figures: "sphere -" (from the sphere
    towards smaller r0), "sphere +", "max_constriction +"."""
    return f"{start} {'+' if direction > 0 else '-'}"


def joined(down_runs, up_runs) -> list:
    """One curve from runs that leave a common start: the descending runs reversed, then
    the ascending ones without their repeated start."""
    pts = []
    for run in down_runs:
        pts.extend(reversed(run))
    for run in up_runs:
        pts.extend(run[1:] if pts else run)
    return pts


def monotone_ranges(r0s) -> list:
    """Index ranges [i0, i1] of a sequence of r0 values on which r0 is monotone
    (adjacent ranges share the fold point between them)."""
    out, i0 = [], 0
    for i in range(1, len(r0s) - 1):
        if (r0s[i] - r0s[i - 1]) * (r0s[i + 1] - r0s[i]) < 0:
            out.append((i0, i))
            i0 = i
    out.append((i0, len(r0s) - 1))
    return out


def pieces(pts) -> list:
    """``monotone_ranges`` of a list of ``BranchPoint``."""
    return monotone_ranges([p.r0 for p in pts])


def monotone_pieces(points: list) -> list:
    """A run of JSON points (dicts with "r0") split where r0 turns: a list of point
    lists, adjacent ones sharing the fold point."""
    return [points[i0:i1 + 1] for i0, i1 in monotone_ranges([p["r0"] for p in points])]


def runs_of(trace: dict) -> dict:
    """The runs of a trace's JSON (``BranchSet.to_json(points=True)``) by label:
    {"sphere -": points, "sphere +": points, "max_constriction +": points}."""
    return {run_label(b["start"], b["direction"]): b.get("points", [])
            for b in trace["branches"]}


def curves_of(trace: dict) -> list:
    """The connected curves of a trace's JSON in order along each (``BranchSet.curves``):
    the one through the sphere, and the maximum-constriction run if it was traced."""
    runs = runs_of(trace)
    curves = [joined([runs.get("sphere -", [])], [runs.get("sphere +", [])])]
    if runs.get("max_constriction +"):
        curves.append(runs["max_constriction +"])
    return curves


def json_value(v, dps):
    """JSON-ready: an mpf as a string of dps digits, a non-finite float as text, an exact
    input (``ExactReal``) as the text it was given."""
    if isinstance(v, (bool, int, str)) or v is None:
        return v
    if isinstance(v, pb.ExactReal):
        return str(v)
    if isinstance(v, float):
        return v if math.isfinite(v) else str(v)
    if isinstance(v, (list, tuple)):
        return [json_value(t, dps) for t in v]
    ctx = getattr(v, "context", None)  # an mpf of a private mpmath context
    if ctx is not None:
        return ctx.nstr(v, dps, strip_zeros=False) if ctx.isfinite(v) else str(v)
    return v


# -- quantities along the path (double precision) --------------------------------------

def profile_features(system: sh.ShootingSystem, x, samples: int = 400, runs=None):
    """(neck radius, its ell, lowest interior minimum of z) of a shape.

    A neck is a local minimum of r(ell) for 0 < ell < ell_p, where dr/dell = cos Theta
    changes sign from - to +; (inf, nan) if there is none.  The ring itself (ell = 0)
    does not count: this is a neck that forms away from the equator (the small necks
    of the second branch).  The interior minima of z (dz/dell = sin Theta from - to +)
    are where a lowered central region can touch its mirror image (self-contact away
    from the poles); inf if there is none.
    """
    ts, rs, cs, zs, ss, segs = [], [], [], [], [], []
    # z is integrated per segment: from 0 at each segment's start (equator, interior
    # nodes) and relative to the pole on the pole segment; shift to the height above
    # the equatorial plane
    keys = system.segment_keys()
    if runs is None:  # {key: (end state, dense output)} of every segment
        runs = {key: system.run_segment(key, x, dense=True) for key in keys}
    z_start, shift = {}, 0.0
    for key in keys[:-1]:
        z_start[key] = shift
        shift += runs[key][0][pb.I_Z]
    z_start["pole"] = shift - runs["pole"][0][pb.I_Z]  # = z(l_p), the pole height
    for key in keys:
        _y, seg = runs[key]
        if seg is None:
            continue
        segs.append(seg)
        t = np.linspace(seg.t_min, seg.t_max, samples)
        y = np.asarray(seg(t))
        ts.append(t)
        rs.append(y[pb.I_R])
        cs.append(np.cos(y[pb.I_TH]))
        zs.append(y[pb.I_Z] + z_start[key])
        ss.append(np.sin(y[pb.I_TH]))
    t, r, c, z, sn = (np.concatenate(v) for v in (ts, rs, cs, zs, ss))
    order = np.argsort(t, kind="stable")
    t, r, c, z, sn = t[order], r[order], c[order], z[order], sn[order]
    z_low = math.inf
    for i in range(len(t) - 1):
        if sn[i] < 0 <= sn[i + 1] and t[i] > 0:
            z_low = min(z_low, float(min(z[i], z[i + 1])))
    best, where = math.inf, math.nan
    for i in range(len(t) - 1):
        if c[i] < 0 <= c[i + 1] and t[i] > 0:
            w = c[i] / (c[i] - c[i + 1]) if c[i] != c[i + 1] else 0.0
            rn = float(r[i] + w * (r[i + 1] - r[i]))
            if rn < 2 * best:
                tn, rn = _neck_refined(segs, t[i], t[i + 1], rn)
                if rn < best:
                    best, where = rn, tn
    return best, where, z_low


def _neck_refined(segs, a, b, r_guess):
    """Locate cos Theta = 0 between a and b on the dense output (a neck narrower than
    the sampling step would otherwise be missed by a factor of the step over its width)."""
    seg = next((g for g in segs if min(g.t_min, g.t_max) <= a and b <= max(g.t_min, g.t_max)),
               None)
    if seg is None:
        return 0.5 * (a + b), r_guess

    def cos_theta(ell):
        return math.cos(float(seg(ell)[pb.I_TH]))

    try:
        t = brentq(cos_theta, a, b, xtol=1e-14, rtol=1e-12)
    except ValueError:
        return 0.5 * (a + b), r_guess
    return t, float(seg(t)[pb.I_R])


def _features(system, x, z_pole, runs):
    if runs is None:
        return {"neck_radius": math.nan, "z_contact": z_pole}
    radius, _ell, z_low = profile_features(system, x, runs=runs)
    return {"neck_radius": radius, "z_contact": min(z_pole, z_low)}


def point_quantities(constraint, cs, r0, x, layout, with_neck=True) -> dict:
    system = sh.ShootingSystem(bk.FloatBackend(), constraint, cs, r0, layout)
    # one integration per segment, dense when the profile features are wanted
    runs = {k: system.run_segment(k, x, dense=with_neck) for k in system.segment_keys()}
    _res, tot = system.assemble(x, {k: r[0] for k, r in runs.items()})
    P0, Q0, lam = x[pb.X_P0], x[pb.X_Q0], x[pb.X_LAM]
    mu, p = (lam, 0.0) if constraint == "area" else (0.0, lam)
    a, v, m = tot[pb.I_A], tot[pb.I_V], tot[pb.I_M]
    return {
        "theta_dot0": (P0 - 1) / r0 + cs, "theta_ddot0": Q0 / r0, "mu": mu, "p": p,
        "ell_p": x[pb.X_ELL], "area": a, "volume": v, "total_mean_curvature": m,
        "energy": tot[pb.I_E], "force": -4 * math.pi * Q0,
        "force_scaling": 4 * math.pi / r0 * ((cs**2 + 2 * mu) * a - p * v - 2 * cs * m),
        "z_pole": tot[pb.I_Z],
        **_features(system, x, tot[pb.I_Z], runs if with_neck else None),
    }


def solve_between(system_of, pts, r0, tol_digits=12):
    """Converged (x, layout) at r0 on a piece of a curve: a double-precision Newton solve
    of ``system_of(r0, layout)`` started from the two points of ``pts`` (BranchPoint or
    traced JSON dicts, r0 monotone) that bracket r0, interpolated when they share their
    nodes.  Raises ArithmeticError when Newton fails."""
    def get(p, k):
        return p[k] if isinstance(p, dict) else getattr(p, k)

    def lay(p):
        return (sh.Layout(tuple(p["nodes"]), p["s0"]) if isinstance(p, dict) else p.layout)

    rs = [get(p, "r0") for p in pts]
    i = min(range(len(pts) - 1), key=lambda j: abs(rs[j] + rs[j + 1] - 2 * r0))
    a, b = pts[i], pts[i + 1]
    la, lb = lay(a), lay(b)
    near, ln = (a, la) if abs(rs[i] - r0) <= abs(rs[i + 1] - r0) else (b, lb)
    xa, xb = list(get(a, "x")), list(get(b, "x"))
    if la.nodes == lb.nodes and rs[i] != rs[i + 1]:
        w = (r0 - rs[i]) / (rs[i + 1] - rs[i])
        x0 = [u + w * (v - u) for u, v in zip(xa, xb)]
    else:
        x0 = list(get(near, "x"))
    out = nt.newton(system_of(r0, ln), x0, tol_digits=tol_digits)
    if not out.converged:
        raise ArithmeticError(f"Newton failed at r0 = {r0:.10g} ({out.status})")
    return [float(v) for v in out.x], ln
