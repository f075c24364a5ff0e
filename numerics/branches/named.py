"""Branches by name: every traced curve and its pieces, named, and a shape solved on one.

A name is ``CURVE`` or ``CURVE:PIECE`` (docs/branch_names.md).  A piece is a stretch of
a curve on which r0 is monotone, so a piece and r0 name one shape:

- ``sphere:k`` -- the k-th piece of the curve through the sphere counted from the piece
  that holds it towards smaller r0 (``sphere:0`` holds the sphere), ``sphere:+k``
  towards larger r0;
- ``neck:k`` -- the curve from r0 -> 0 when it is another curve than the sphere's,
  counted from r0 -> 0;
- ``isola:j`` and ``isola:j:k`` -- the j-th curve on neither traced curve found by the
  deflation search on the standard grid (``SEARCH_POINTS`` values of r0,
  ``studies.search_grid``), and its pieces counted from its smallest r0, the side of
  lower bending energy first.

``sphere`` and ``max_constriction`` (the first passages, continued to r0) are the
solver's own (``solver.solve``); every other name comes here.  ``catalogue`` lists the
pieces of a (constraint, c_s); ``solve_named`` solves at r0 on one: a double-precision
Newton from the two traced points that bracket r0, then the solver's working-precision
Newton, residual and digit checks (``solver.solve_from_start``).
"""

from __future__ import annotations

import json
import math
import re
import time
from dataclasses import dataclass

from .. import backends as bk
from .. import problem as pb
from .. import shooting as sh
from .. import solver as sv
from ..support import cache
from . import deflation as df
from .event_curves import piece_crossings
from .points import QUANTITY_KEYS, BranchPoint, curves_of, monotone_ranges, solve_between
from .store import shared_runs
from .studies import event_map as studies_event_map
from .studies import search_grid
from .trace import trace_branches, until_closed

# the deflation search that defines the isolas' numbering: this many r0 on the standard
# grid (the same as ``ringvesicle branches --search 8``)
SEARCH_POINTS = 8
CURVES = ("sphere", "neck", "isola")
_NAME = re.compile(r"^(sphere|neck|isola)(?::(\+?\d+))?(?::(\d+))?$")


@dataclass
class Piece:
    """One named piece: its points in order of increasing r0 (double precision)."""

    name: str
    curve: str  # "sphere", "neck", "isola:j"
    points: list

    @property
    def r0_range(self) -> tuple:
        return self.points[0].r0, self.points[-1].r0

    def holds(self, r0) -> bool:
        lo, hi = self.r0_range
        return len(self.points) >= 2 and lo <= r0 <= hi

    def energy_at(self, r0) -> float:
        """h_B at r0 between the two traced points around it: the cubic Hermite
        interpolant with the slopes dh_B/dr0 = f0 / (8 pi) that the force gives at each
        point (the paper's f0 = 8 pi dh_B/dr0, sec. on the total force; it holds along
        any curve of equilibria).  Linear interpolation was 5e-5 off (fixed area, c_s =
        2.97, neck:0 at r0 = 0.5, where h_B has its minimum between two points); this is
        3e-9 off there (tests/test_branch_names.py)."""
        pts = self.points
        i = max(0, min(len(pts) - 2, next((k for k in range(len(pts) - 1)
                                           if pts[k + 1].r0 >= r0), len(pts) - 2)))
        a, b = pts[i], pts[i + 1]
        h = b.r0 - a.r0
        if h == 0:
            return a.q["energy"]
        t = (r0 - a.r0) / h
        slope_a, slope_b = (p.q["force"] / (8 * math.pi) for p in (a, b))
        return ((2 * t ** 3 - 3 * t ** 2 + 1) * a.q["energy"]
                + (t ** 3 - 2 * t ** 2 + t) * h * slope_a
                + (-2 * t ** 3 + 3 * t ** 2) * b.q["energy"]
                + (t ** 3 - t ** 2) * h * slope_b)

    def to_json(self) -> dict:
        lo, hi = self.r0_range
        es = [p.q["energy"] for p in self.points]
        mid = self.points[len(self.points) // 2]  # where a branch diagram puts the name
        return {"name": self.name, "curve": self.curve, "r0_range": [float(lo), float(hi)],
                "energy_range": [float(min(es)), float(max(es))],
                "n_points": len(self.points), "precision": "double",
                "label_at": {"r0": float(mid.r0), "energy": float(mid.q["energy"]),
                             "force": float(mid.q["force"])}}


def parse(name) -> tuple:
    """(curve, j, piece) of a name other than ``sphere`` and ``max_constriction``:
    ``sphere:2`` -> ("sphere", None, "2"); ``sphere:+1`` -> ("sphere", None, "+1");
    ``isola:0:1`` -> ("isola", 0, "1"); a curve alone has piece None.  InputError for a
    name of no curve."""
    m = _NAME.match(name) if isinstance(name, str) else None
    if m is None:
        raise pb.InputError("branch", "sphere, max_constriction, sphere:K, sphere:+K, "
                            "neck, neck:K, isola:J or isola:J:K (docs/branch_names.md)", name)
    curve, a, b = m.groups()
    if curve == "isola":
        if a is None or a.startswith("+"):
            raise pb.InputError("branch", "isola:J or isola:J:K (J, K >= 0)", name)
        return curve, int(a), b
    if b is not None or (curve == "neck" and a is not None and a.startswith("+")):
        raise pb.InputError("branch", f"{curve} or {curve}:K", name)
    return curve, None, a


def _ascending(points):
    return points if points[0].r0 <= points[-1].r0 else points[::-1]


def _split(points):
    """The monotone pieces of a point list, each a list (adjacent ones share a fold)."""
    if len(points) < 2:
        return [list(points)]
    return [points[i0:i1 + 1] for i0, i1 in monotone_ranges([p.r0 for p in points])]


def sphere_pieces(curve) -> list:
    """The pieces of the sphere's curve (``BranchSet.curves[0]``: from the end of the
    descending run, through the sphere, to the end of the ascending one)."""
    home = next(i for i, p in enumerate(curve) if p.r0 == 1.0)
    ranges = monotone_ranges([p.r0 for p in curve]) if len(curve) > 2 else [
        (0, len(curve) - 1)]
    h = next(k for k, (a, b) in enumerate(ranges) if a <= home <= b)
    out = []
    for k, (a, b) in enumerate(ranges):
        label = f"sphere:{h - k}" if k <= h else f"sphere:+{k - h}"
        out.append(Piece(label, "sphere", _ascending(curve[a:b + 1])))
    return out


def neck_pieces(curve) -> list:
    """The pieces of the curve from r0 -> 0 (the maximum-constriction run), from r0 -> 0."""
    return [Piece(f"neck:{k}", "neck", _ascending(seg)) for k, seg in enumerate(_split(curve))]


def isola_pieces(j, points) -> list:
    """The pieces of a found curve: one loop of it if it is closed, numbered from its
    smallest r0 with the side of lower h_B first (``docs/branch_names.md``)."""
    loop, closed = until_closed(points)
    if closed and len(loop) > 3:
        i = min(range(len(loop)), key=lambda t: loop[t].r0)
        seq = loop[i:] + loop[1:i + 1]  # round the loop from its smallest r0 back to it
        first, last = _split(seq)[0], _split(seq)[-1]
        if _mean_energy(last) < _mean_energy(first):
            seq = seq[::-1]
        segs = _split(seq)
    else:
        i = min(range(len(points)), key=lambda t: points[t].r0)
        sides = [s for s in (points[i::-1], points[i:]) if len(s) >= 2]
        sides.sort(key=lambda s: _mean_energy(_split(s)[0]))
        segs = [seg for s in sides for seg in _split(s)]
    return [Piece(f"isola:{j}:{k}", f"isola:{j}", _ascending(seg))
            for k, seg in enumerate(segs)]


def _mean_energy(points) -> float:
    return sum(p.q["energy"] for p in points) / len(points)


def catalogue(constraint, cs, *, isolas=False, cache_dir=None, progress=None) -> list:
    """Every named piece at (constraint, c_s) (``Piece``): the sphere's curve and the
    curve from r0 -> 0 from the trace (the run cache under ``cache_dir``), and with
    ``isolas`` the curves of the standard deflation search (cached too)."""
    constraint, csf, _r0, _dps = pb.check_inputs(constraint, cs, 1.0, 15)
    say = progress or (lambda text: None)
    say(f"the curves at c_s = {csf} (a double-precision trace, cached)")
    try:
        cache.prepare(cache.root(cache_dir))
        runs = shared_runs(constraint, csf, cache_dir)
    except OSError:  # no cache to write: traced again next time
        runs = None
    bs = trace_branches(constraint, csf, refine=False, runs_cache=runs)
    return pieces_of(bs.curves, found_curves(constraint, csf, bs, cache_dir, say)
                     if isolas else ())


def pieces_of(curves, isola_curves=()) -> list:
    """The named pieces of traced curves (``BranchSet.curves``: the sphere's, then the
    curve from r0 -> 0 if it is another) and of found ones, in the order of the names:
    sphere:0, sphere:1, ..., sphere:+1, ..., neck:0, ..., isola:0:0, ..."""
    out = sorted(sphere_pieces(curves[0]), key=lambda p: _order(p.name))
    for curve in curves[1:]:
        out += neck_pieces(curve)
    for j, pts in enumerate(isola_curves):
        out += isola_pieces(j, pts)
    return out


def _order(name):
    k = name.split(":")[1]
    return (k.startswith("+"), int(k))


def pieces_of_trace(data: dict) -> list:
    """``pieces_of`` a trace's JSON (``BranchSet.to_json(points=True)``)."""
    return pieces_of([[_point_of_traced(d) for d in c] for c in curves_of(data)])


def _point_of_traced(d) -> BranchPoint:
    return BranchPoint(d["r0"], d["x"], sh.Layout(tuple(d["nodes"]), d["s0"]),
                       {k: float(d[k]) for k in QUANTITY_KEYS if k in d})


def found_curves(constraint, cs, bs, cache_dir=None, say=None) -> list:
    """The point lists of the curves on neither traced curve that the standard deflation
    search finds (``SEARCH_POINTS`` r0), in the order found; curves that continue a
    traced curve past its trace's end are left out.  Cached under ``cache_dir``."""
    r0s = search_grid(constraint, SEARCH_POINTS)
    root = cache.root(cache_dir)
    key = cache.key("isolas", {"constraint": constraint, "cs": pb.exact_real("cs", cs).key,
                               "r0s": r0s})
    path = root / f"named-isolas-{key}.json"
    data = cache.read_json(path)
    if data is None:
        if say:
            say(f"deflation search at {len(r0s)} r0 for curves on neither traced curve "
                "(double precision, 6-10 s per r0; cached)")
        keep: list = []
        info = df.search(constraint, cs, bs, r0s, progress=say, keep=keep)["curves"]
        data = [[_point_json(p) for p in pts] for pts, c in zip(keep, info)
                if c.get("joins_traced_at") is None]
        try:
            cache.prepare(root)
            cache.atomic_write(path, json.dumps(data))
        except OSError:
            pass  # no cache: found again next time
    return [[_point_of(d) for d in pts] for pts in data]


def event_map(constraint, cs, *, isolas=False, cache_dir=None, progress=None,
              **options) -> dict:
    """``studies.event_map`` (``options`` its own), and with ``isolas`` the energy
    crossings of the curves on neither traced curve (the standard deflation search,
    ``found_curves``, cached) with every piece (``event_curves.piece_crossings``),
    continued the same way, each start naming its two pieces; "isola_pieces" lists the
    pieces found, crossings or not."""
    def isola_starts(csf, bs):
        pieces = pieces_of(bs.curves, found_curves(constraint, csf, bs, cache_dir, progress))
        return ({"isola_pieces": [p.to_json() for p in pieces if p.curve.startswith("isola")]},
                piece_crossings(pieces))

    return studies_event_map(constraint, cs, cache_dir=cache_dir, progress=progress,
                             more_starts=isola_starts if isolas else None, **options)


def _point_json(p) -> dict:
    def num(v):
        return float(v) if math.isfinite(v) else repr(float(v))
    return {"r0": float(p.r0), "x": [float(t) for t in p.x],
            "nodes": [float(t) for t in p.layout.nodes], "s0": float(p.layout.s0),
            "q": {k: num(float(v)) for k, v in p.q.items()}}


def _point_of(d) -> BranchPoint:
    return BranchPoint(d["r0"], d["x"], sh.Layout(tuple(d["nodes"]), d["s0"]),
                       {k: float(v) for k, v in d["q"].items()})


def choose(pieces, name, r0) -> Piece:
    """The piece ``name`` names at r0 (a curve alone: its one piece that holds r0).
    InputError listing the names that hold r0 when there is none or more than one."""
    curve, j, piece = parse(name)
    key = curve if j is None else f"{curve}:{j}"
    mine = [p for p in pieces if p.curve == key]
    if piece is not None:
        full = f"{key}:{piece}"
        mine = [p for p in mine if p.name == full]
    here = [p for p in mine if p.holds(r0)]
    if len(here) == 1:
        return here[0]
    listed = ", ".join(f"{n} (h_B {e:.6g})" for n, e in names_at(pieces, r0)) or "none"
    if len(here) > 1:
        raise pb.InputError("branch", f"one piece ({name} has {len(here)} at r0 = {r0:g}; "
                            f"the pieces at this r0: {listed})", name)
    if not mine:
        what = f"a curve at this c_s ({_summary(pieces)})"
    else:
        spans = ", ".join(f"{p.name} over {p.r0_range[0]:.6g}..{p.r0_range[1]:.6g}"
                          for p in mine)
        what = (f"a piece that reaches r0 = {r0:g} (traced: {spans}; a piece ends at its "
                "last traced point, short of the fold that `ringvesicle branches` refines)")
    raise pb.InputError("branch", f"{what[:-1]}; the pieces at this r0: {listed})"
                        if what.endswith(")") else what, name)


def check_exists(pieces, name) -> None:
    """InputError unless ``name`` is a curve or piece of ``pieces`` (at any r0)."""
    curve, j, piece = parse(name)
    key = curve if j is None else f"{curve}:{j}"
    if not any(p.curve == key and (piece is None or p.name == f"{key}:{piece}")
               for p in pieces):
        raise pb.InputError("branch", f"a curve at this c_s ({_summary(pieces)})", name)


def names_at(pieces, r0) -> list:
    """[(name, h_B interpolated)] of the pieces that hold r0, lowest h_B first."""
    return sorted(((p.name, p.energy_at(r0)) for p in pieces if p.holds(r0)),
                  key=lambda t: t[1])


def _summary(pieces) -> str:
    return ", ".join(p.name for p in pieces)


def solve_named(constraint, cs, r0, dps=30, branch="sphere:0", *, throw=True,
                check_digits=True, guard=None, max_iter=40, progress=None,
                cache_dir=None):
    """The shape at r0 on the piece ``branch`` (a name of ``docs/branch_names.md``), to
    ``dps`` digits with the solver's checks: ``numerics.solve(..., branch=NAME)``
    (``numerics.entry``) comes here for every name but ``sphere`` and
    ``max_constriction``."""
    constraint, csf, r0f, dps = pb.check_inputs(constraint, cs, r0, dps)
    sv.check_options(max_iter, guard)
    t_start = time.perf_counter()
    curve, _j, _piece = parse(branch)
    g = sv.guard_digits(constraint, r0f) if guard is None else guard
    wp = dps + g
    pieces = catalogue(constraint, csf, isolas=curve == "isola", cache_dir=cache_dir,
                       progress=progress)
    r = float(r0f)  # the double-precision start only; Newton below works at wp digits
    piece = choose(pieces, branch, r)

    def system_of(rr, layout):
        return sh.ShootingSystem(bk.FloatBackend(), constraint, csf, rr, layout)

    try:
        x, layout = solve_between(system_of, piece.points, r)
    except ArithmeticError as exc:
        return sv._failed(constraint, cs, r0, dps, wp, "continuation_failed",
                          f"no double-precision start on {piece.name}: {exc}", t_start,
                          throw, branch)
    lo, hi = piece.r0_range
    notes = [f"on the piece {piece.name} (traced over r0 {lo:.6g} .. {hi:.6g}; started "
             "from its two traced points that bracket r0)"]
    # folds between the sphere and this piece along the curve (sphere:K, sphere:+K: K)
    folds = int(piece.name.split(":")[1].lstrip("+")) if piece.curve == "sphere" else 0
    return sv.solve_from_start(constraint, cs, r0, dps, x, layout, wp=wp, t_start=t_start,
                               throw=throw, check_digits=check_digits, max_iter=max_iter,
                               progress=progress, branch=piece.name, notes=notes,
                               first_passage=False, folds_before=folds)


__all__ = ["SEARCH_POINTS", "Piece", "parse", "catalogue", "choose", "names_at",
           "check_exists", "pieces_of", "pieces_of_trace",
           "solve_named", "sphere_pieces", "neck_pieces", "isola_pieces", "found_curves"]
