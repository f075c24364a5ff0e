"""The phase map over (c_s, r0): how many smooth equilibria, and which has the least energy.

For a constraint and a range of c_s:

1. each column c_s of a grid is traced (``branches.trace_branches``, double precision:
   the sphere's curve and the curve from r0 -> 0), as independent units
   (``numerics.support.parallel``: serial or on Dask);
2. the folds found are continued in c_s (``branches.fold_curves``), each fold curve
   once, with their turning points (cusps, branch points);
3. each column is read off on an r0 grid: the curves traced there, plus a curve traced
   from every fold of a fold curve at that c_s that no traced curve has (an isola, a
   curve connected to neither the sphere nor r0 -> 0).  At each r0: the number of
   smooth shapes found and the piece of the lowest bending energy h_B.

What the count and the label cover: the smooth shapes on the curves found (the
sphere's curve, the curve from r0 -> 0, the curves through the folds of the fold
curves), not the limit shapes with closed necks (their family is not traced per
column: where a neck closes the map says so, ``closed_neck``).  The grid check: at
every column, the folds traced (on all the curves) against the fold curves' crossings
of that c_s (``grid_check``).

A piece is named by its curve and its place along it: ``sphere:k`` (the k-th piece on
which r0 is monotone, counted from the piece through the sphere: 0 is the original
sequence), ``neck:k`` (counted from r0 -> 0 on the curve from there), ``isola:k``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .. import branches
from .. import problem as pb
from .. import shooting as sh
from ..support import parallel as par
from . import event_curves as ec
from . import fold_curves as fc

NO_SHAPE = "none"
# The paper's Table I (fixed area) and IV (fixed volume) columns: where the map's fold
# curves are read off to set beside the tables' refined folds
PAPER_COLUMNS = {"area": (2.75, 2 * math.sqrt(2), 3.0),
                 "volume": (2.4, 2 ** (4 / 3), 2.55)}


def cs_grid(cs_from: float, cs_to: float, step: float) -> list:
    n = max(1, int(round((cs_to - cs_from) / step)))
    return [round(cs_from + (cs_to - cs_from) * i / n, 12) for i in range(n + 1)]


def r0_grid(constraint, points: int) -> list:
    # inside what a trace reaches: it stops 0.03 short of the disc limit (fixed area)
    top = pb.SQRT2 - 0.035 if constraint == "area" else 1.99
    return [0.02 + (top - 0.02) * i / (points - 1) for i in range(points)]


def trace_unit(constraint, cs, cache_dir):
    """Unit: the trace of one column into the run cache; its folds (r0, kind)."""
    bs = _trace(constraint, cs, cache_dir)
    return [(f["r0"], f["kind"]) for f in bs.folds]


def _trace(constraint, cs, cache_dir):
    return branches.trace_branches(constraint, cs, refine=False,
                                   runs_cache=branches.shared_runs(constraint, cs, cache_dir))


def _pieces_of(points, name, start_index, held=None):
    """[(label, r0, h_B, theta_dot0 arrays)] of the monotone pieces of one curve, numbered from
    the piece holding ``start_index``.  h_B is NaN at a shape that touches or crosses
    itself (z < 0 somewhere: not a vesicle), so no r0 next to one counts.  ``held``: a
    list that gets each piece's points, in the order of the pieces returned."""
    ranges = branches.pieces(points) if len(points) > 2 else [(0, len(points) - 1)]
    home = next((k for k, (a, b) in enumerate(ranges) if a <= start_index <= b), 0)
    out = []
    for k, (a, b) in enumerate(ranges):
        if held is not None:  # the points themselves, for a re-solve (stability marks), in
            held.append(points[a:b + 1])  # the order of the pieces (labels can repeat)
        r = np.array([p.r0 for p in points[a:b + 1]])
        h = np.array([p.q["energy"] if (p.q.get("z_contact") or 0.0) >= 0 else math.nan
                      for p in points[a:b + 1]])
        t = np.array([p.q["theta_dot0"] for p in points[a:b + 1]])
        if r[0] > r[-1]:
            r, h, t = r[::-1], h[::-1], t[::-1]
        out.append((f"{name}:{abs(k - home)}", r, h, t))
    return out


def _marked_duplicates(pieces, rel=2e-2):
    """Each piece with the r0 interval where it runs on the same shapes as an earlier one
    (or None): the curve from r0 -> 0 can continue onto the sphere's curve (c_s = 2.85,
    fixed area: the sphere's run stalls at a fold, the other passes it and retraces the
    sphere's pieces).  Judged from h_B and theta_dot0 at five r0 inside the overlap,
    away from its ends (near a fold, linear interpolation between path points is poor;
    measured between two tracings of the same shapes: up to 2e-3 in h_B and 1e-2 in
    theta_dot0 near the sphere, where the path points are far apart; distinct shapes
    differ by tens of per cent)."""
    out = []
    for name, r, h, t in pieces:
        dup = None
        for _n, r2, h2, t2, _d in out:
            lo, hi = max(r[0], r2[0]), min(r[-1], r2[-1])
            if len(r) < 3 or len(r2) < 3 or hi - lo < 0.02:
                continue  # too short to judge (near a fold all pieces look alike)
            xs = lo + (hi - lo) * np.array([0.3, 0.4, 0.5, 0.6, 0.7])
            same = all(
                abs(np.interp(x, r, h) - np.interp(x, r2, h2)) <= rel * max(1.0, abs(
                    np.interp(x, r2, h2))) and abs(np.interp(x, r, t) - np.interp(x, r2, t2))
                <= rel * max(1.0, abs(np.interp(x, r2, t2))) for x in xs)
            if same and (dup is None or hi - lo > dup[1] - dup[0]):
                dup = (lo, hi)  # the longest overlap on the same shapes
        out.append((name, r, h, t, dup))
    return out


def _distinct(cand, rel_h=1e-4, rel_t=1e-3):
    """The candidates (h_B, label, theta_dot0) at one r0 with shapes traced twice merged:
    two curves that run on the same shapes (the curve from r0 -> 0 continued onto the
    sphere's curve) have the same h_B and theta_dot0, up to the linear interpolation
    between their different path points (measured: 5e-6 relative in h_B); distinct
    shapes share both only by accident.  The sphere's curve's label is kept, then the
    lowest piece number."""
    out = []
    for e, name, t in sorted(cand, key=lambda c: (not c[1].startswith("sphere"), c[1])):
        if not any(abs(e - f) <= rel_h * max(1.0, abs(f)) and
                   abs(t - u) <= rel_t * max(1.0, abs(u)) for f, _n, u in out):
            out.append((e, name, t))
    return out


def column_unit(constraint, cs, r0s, seeds, cache_dir, stability_every=0, isola_events=False):
    """Unit: one column of the map (see the module docstring).  ``seeds``: (r0, x, nodes,
    s0) of the folds of the fold curves at this c_s.  ``stability_every`` = K > 0: the
    lowest shape at every K-th grid r0 marked stable or not (``_stability_marks``).
    ``isola_events``: the energy crossings of the curves traced through the folds
    (isolas) with every piece, as starts of event curves ("isola_starts":
    ``_isola_starts``)."""
    t0 = time.perf_counter()
    bs = _trace(constraint, cs, cache_dir)
    pieces = []
    held = []  # each piece's points, in the order of ``pieces``
    for curve in bs.curves:
        if any(abs(p.r0 - 1.0) < 1e-12 for p in curve):  # the sphere's curve
            i = next(j for j, p in enumerate(curve) if abs(p.r0 - 1.0) < 1e-12)
            pieces += _pieces_of(curve, "sphere", i, held)
        else:  # the curve from r0 -> 0
            i = min(range(len(curve)), key=lambda j: curve[j].r0)
            pieces += _pieces_of(curve, "neck", i, held)
    traced = [f["r0"] for f in bs.folds]
    located = []
    extra = 0
    for r0, x, nodes, s0 in seeds:
        located.append(r0)
        if any(abs(r0 - t) < 2e-3 for t in traced):
            continue
        # a fold no traced curve has: trace the curve through it (both ways)
        layout = sh.Layout(tuple(nodes), s0)
        # both sides of the fold (a run from the fold itself follows one side only); a
        # run that comes back round is the whole closed curve
        runs = []
        for r_side, x_side, direction in fc.fold_sides(constraint, cs, r0, x, layout):
            run = branches.trace_run(constraint, cs, direction,
                                     start=(r_side, x_side, layout), label="isola",
                                     options=branches.ISOLA_RUN, closed=branches.came_back)
            got, closed = branches.until_closed(run.points)
            if closed:
                runs = [got]
                break
            runs.append(got)
        if not runs:
            continue
        # each side its own pieces (joined, the two sides start at the same r0 and the
        # junction would not split them), numbered on from one side to the other
        offset = 0
        for got in runs:
            got_pieces = _pieces_of(got, "isola", 0, held)
            pieces += [(f"isola:{int(name.split(':')[1]) + offset}", *rest)
                       for name, *rest in got_pieces]
            offset += len(got_pieces)
            traced += [got[i].r0 for i in range(1, len(got) - 1)
                       if (got[i].r0 - got[i - 1].r0) * (got[i + 1].r0 - got[i].r0) < 0
                       and abs(got[i].r0 - r0) > 2e-3]
        traced.append(r0)  # the seed is a fold of this curve by construction
        extra += 1
    pieces = _marked_duplicates(pieces)
    counts, lowest, lowest_piece = [], [], []
    for r0 in r0s:
        cand, where = [], {}
        for j, (name, r, h, t, dup) in enumerate(pieces):
            if dup is not None and dup[0] <= r0 <= dup[1]:
                continue  # the same shapes as an earlier piece there
            if len(r) > 1 and r[0] <= r0 <= r[-1]:
                e = float(np.interp(r0, r, h))
                if math.isfinite(e):
                    cand.append((e, name, float(np.interp(r0, r, t))))
                    where.setdefault((e, name), j)
        cand = _distinct(cand)
        counts.append(len(cand))
        best = min(cand) if cand else None
        lowest.append(best[1] if best else NO_SHAPE)
        lowest_piece.append(where[best[:2]] if best else None)
    closes = [e["r0"] for e in bs.events if e["kind"] == "neck_closes"]
    unmatched = [t for t in traced if not any(abs(t - s) < 5e-3 for s in located)]
    missing = [s for s in located if not any(abs(t - s) < 5e-3 for t in traced)]
    marks = {"stability": _stability_marks(constraint, cs, r0s, lowest, lowest_piece,
                                           held, stability_every)} if stability_every else {}
    if isola_events:
        marks["isola_starts"] = _isola_starts(pieces, held)
    return {"cs": cs, "counts": counts, "lowest": lowest, "closed_neck": closes, **marks,
            "folds_traced": sorted(traced), "folds_of_fold_curves": sorted(located),
            "grid_check": {"agree": not unmatched and not missing,
                           "traced_not_on_fold_curves": unmatched,
                           "fold_curves_not_traced": missing},
            "curves_from_folds": extra, "seconds": round(time.perf_counter() - t0, 2)}


def _isola_starts(pieces, held) -> list:
    """The energy crossings of a column's isola pieces with every piece
    (``event_curves.piece_crossings``) as [kind, r0, shapes, names], each shape [x,
    nodes, s0] (plain numbers: a unit's value crosses processes)."""
    from . import named  # noqa: PLC0415 (the named pieces: only for a map with events)

    named_pieces = [named.Piece(name, "isola" if name.startswith("isola") else
                                name.split(":")[0], sorted(pts, key=lambda p: p.r0))
                    for (name, *_rest), pts in zip(pieces, held)]
    return [[kind, r0, [[list(map(float, x)), list(lay.nodes), float(lay.s0)]
                        for x, lay in shapes], list(names)]
            for kind, r0, shapes, names in ec.piece_crossings(named_pieces)]


# The spectrum behind a stability mark: m = 0, 1, both parities (the lowest sectors: m = 2
# was never the first to go negative on the branches scanned), the lowest MARK_COUNT
# eigenvalues of each (the index counts at most that many a sector), Legendre degree <= 64
MARK_M_MAX, MARK_MAX_DEGREE, MARK_COUNT = 1, 64, 3


def _stability_marks(constraint, cs, r0s, lowest, lowest_piece, held, every):
    """At every ``every``-th grid r0: the traced point of the lowest piece nearest to it,
    re-solved at 20 digits, and its index (``spectra``).  "index" None: undecided (an
    eigenvalue within its error of zero and none clearly negative) or the re-solve or
    spectrum failed ("why" says which); a clearly negative eigenvalue makes the shape
    unstable whatever the others.  The mark sits at the point's own r0 (within a path
    step of the grid's)."""
    from .. import stability as st  # the spectrum: only for a map that asks
    from . import spectra

    out = []
    for i in range(0, len(r0s), every):
        if lowest_piece[i] is None:
            continue
        pts = held[lowest_piece[i]]
        p = min(pts, key=lambda q: abs(q.r0 - r0s[i]))
        point = {"r0": p.r0, "x": [float(v) for v in p.x], "nodes": list(p.layout.nodes),
                 "s0": float(p.layout.s0)}
        mark = {"r0": p.r0, "piece": lowest[i], "index": None, "negative": [], "why": ""}
        try:
            shape = spectra.point_shape(constraint, cs, point)
            s = None if shape is None else st.stability(
                shape, MARK_M_MAX, max_degree=MARK_MAX_DEGREE, count=MARK_COUNT)
        except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
            shape, s, mark["why"] = None, None, f"failed: {exc}"
        if shape is None:
            mark["why"] = mark["why"] or "re-solve failed"
        elif s.stable is not None or s.index > 0:
            mark["index"] = s.index
            mark["negative"] = spectra.negative_sectors(s)
        else:
            mark["why"] = "; ".join(s.notes)
        out.append(mark)
    return out


def _crossings_of(curves, cs, constraint):
    """(r0, x, nodes, s0) of every fold of ``curves`` at ``cs`` (located there exactly)."""
    out = []
    for c in curves:
        for a, b in zip(c.points, c.points[1:]):
            if (a.cs - cs) * (b.cs - cs) <= 0 and a.cs != b.cs:
                near = a if abs(a.cs - cs) < abs(b.cs - cs) else b
                try:
                    f = fc.locate_fold(constraint, cs, near)
                except fc.FoldCurveError:
                    continue
                if not any(abs(f.r0 - o[0]) < 1e-7 for o in out):
                    out.append((f.r0, [float(v) for v in f.x], tuple(f.layout.nodes),
                                float(f.layout.s0)))
    return out


def phase_map(constraint, cs_from, cs_to, *, step=0.05, points=200, workers=1,
              scheduler=None, cache_dir=None, progress=None, events=False,
              stability_every=0) -> dict:
    """The map (module docstring) over c_s in [cs_from, cs_to] with the given step, r0
    on ``points`` grid values; units on ``workers`` processes (Dask when > 1).
    ``events``: the energy crossings, central self-contacts and closing necks of the
    traced curves continued in c_s too (``event_curves``; "event_curves",
    "event_meetings").
    ``stability_every`` = K > 0: each column's lowest shape at every K-th grid r0 marked
    with the index of its second variation (column key "stability"; ~1 s a mark)."""
    constraint, lo, _r0, _dps = pb.check_inputs(constraint, cs_from, 1.0, 15)
    _c, hi, _r0, _dps = pb.check_inputs(constraint, cs_to, 1.0, 15)
    if not hi > lo:
        raise pb.InputError("cs-to", f"a number above --cs-from = {lo:g}", cs_to)
    if not (isinstance(points, int) and 10 <= points <= 2000):
        raise pb.InputError("points", "an integer in [10, 2000]", points)
    if isinstance(stability_every, bool) or not isinstance(stability_every, int) or \
            not 0 <= stability_every <= points:
        raise pb.InputError("every", f"an integer in [1, {points}] with --stability",
                            stability_every)
    if not (isinstance(step, (int, float)) and 0 < step <= hi - lo and
            (hi - lo) / step <= 400):
        raise pb.InputError("cs-step", f"a step in (0, {hi - lo:g}] with at most 400 "
                            "columns", step)
    t0 = time.perf_counter()
    grid = cs_grid(lo, hi, step)
    r0s = r0_grid(constraint, points)

    def say(o, k, n):
        if progress:
            progress(f"[{k}/{n}] {o.name}: {o.status} ({o.seconds:.1f} s)")

    with par.Session(workers, scheduler) as session:
        return _phase_map(session, constraint, lo, hi, grid, r0s, cache_dir, say, progress, t0,
                          events, stability_every)


def _event_curves(constraint, grid, lo, hi, cache_dir, progress, more_starts=None):
    """Every event of every column's trace continued in c_s, once per event curve: a start
    within 5e-3 in r0 of a curve already found at that c_s is on it.  The events: energy
    crossings and central self-contacts of the traced curves, and the closing necks (the
    kissing points of the trace's limit-shape families, ``event_curves.closing_neck_starts``;
    under a second from the cached trace); ``more_starts``: {c_s: starts} besides (the
    columns' isola crossings)."""
    from .studies import traced_json  # (studies does not import this module)

    curves = []
    for cs in grid:
        bs = _trace(constraint, cs, cache_dir)
        starts = list(ec.starts_of(bs)) + ec.closing_neck_starts(
            traced_json(constraint, cs, refine=False, cache_dir=cache_dir)) + \
            list((more_starts or {}).get(cs, []))
        for kind, r0, shapes, *_names in starts:
            on = False
            for c in curves:
                if c.kind != kind or len(c.cs) < 2:
                    continue
                for (ca, ra), (cb, rb) in zip(zip(c.cs, c.r0), zip(c.cs[1:], c.r0[1:])):
                    if (ca - cs) * (cb - cs) <= 0 and ca != cb:
                        if abs(ra + (rb - ra) * (cs - ca) / (cb - ca) - r0) < 5e-3:
                            on = True
            if on:
                continue
            for direction in (-1.0, 1.0):
                try:
                    curves.append(ec.follow_event(constraint, kind, cs, r0, shapes, direction,
                                                  cs_min=lo, cs_max=hi))
                except (ArithmeticError, ValueError, np.linalg.LinAlgError):
                    continue
            if progress:
                progress(f"event curves from c_s = {cs:g}: {kind} at r0 = {r0:.4g} "
                         f"(total {len(curves)})")
    return curves


def _phase_map(session, constraint, lo, hi, grid, r0s, cache_dir, say, progress, t0,
               events=False, stability_every=0):
    traced = session.run([par.Unit(f"trace c_s = {cs:g}", trace_unit,
                                   (constraint, cs, cache_dir)) for cs in grid], on_done=say)
    # every fold of every column, continued in c_s: once per fold curve
    curves = []
    for cs in grid:
        out = traced[f"trace c_s = {cs:g}"]
        if not out.ok or not out.value:
            continue
        have = [o[0] for o in _crossings_of(curves, cs, constraint)] if curves else []
        new = [r0 for r0, _kind in out.value if not any(abs(r0 - h) < 5e-3 for h in have)]
        if not new:
            continue
        bs = _trace(constraint, cs, cache_dir)
        folds = [f for f in bs.folds if any(abs(f["r0"] - r) < 1e-12 for r in new)]
        _starts, more = branches.fold_curves_from(constraint, cs, folds, bs.all_points,
                                                  lo - 0.2, hi + 0.2)
        curves += more
        if progress:
            progress(f"fold curves from c_s = {cs:g}: {len(more)} (total {len(curves)})")
    seeds = {cs: _crossings_of(curves, cs, constraint) for cs in grid}
    extra = (stability_every, True) if events else (
        (stability_every,) if stability_every else ())
    cols = session.run([par.Unit(f"column c_s = {cs:g}", column_unit,
                                 (constraint, cs, r0s, seeds[cs], cache_dir) + extra)
                        for cs in grid],
                       on_done=say)
    ev_curves = []
    if events:  # after the columns: they trace the isolas, whose crossings start curves too
        isolas = {cs: [(kind, r0, [(x, sh.Layout(tuple(nodes), s0)) for x, nodes, s0 in shp],
                        names)
                       for kind, r0, shp, names in cols[f"column c_s = {cs:g}"].value.get(
                           "isola_starts", [])]
                  for cs in grid if cols[f"column c_s = {cs:g}"].ok}
        ev_curves = _event_curves(constraint, grid, lo, hi, cache_dir, progress, isolas)
    columns, failed = [], []
    for cs in grid:
        o = cols[f"column c_s = {cs:g}"]
        if o.ok:  # the isolas' starting states: in the curves, not in the JSON
            columns.append({k: v for k, v in o.value.items() if k != "isola_starts"})
        else:
            failed.append({"cs": cs, "why": o.error})
    labels = sorted({name for c in columns for name in c["lowest"]})
    # the folds of the fold curves at the paper's table columns inside the range
    paper = [{"cs": cs, "folds": sorted(s[0] for s in _crossings_of(curves, cs, constraint))}
             for cs in PAPER_COLUMNS[constraint] if lo <= cs <= hi]
    return {"constraint": constraint, "cs_from": str(lo), "cs_to": str(hi), "cs": grid,
            "r0": r0s, "columns": columns,
            "paper_columns": paper,
            "failed_columns": failed, "labels": labels,
            "fold_curves": [c.to_json() for c in curves],
            "turning_points": fc.turning_points(curves),
            **({"event_curves": [c.to_json() for c in ev_curves],
                "event_meetings": ec.meetings(ev_curves)} if events else {}),
            "grid_check": {"columns": len(columns),
                           "agree": sum(c["grid_check"]["agree"] for c in columns)},
            "covers": "smooth shapes on the sphere's curve, the curve from r0 -> 0 and the "
                      "curves through the folds of the fold curves; limit shapes with "
                      "closed necks are not counted",
            "seconds": round(time.perf_counter() - t0, 1)}


def lowest_index(data) -> tuple:
    """(label names, array [r0, c_s] of indices into them) for drawing."""
    names = data["labels"]
    arr = np.full((len(data["r0"]), len(data["columns"])), math.nan)
    for j, c in enumerate(data["columns"]):
        for i, name in enumerate(c["lowest"]):
            arr[i, j] = names.index(name)
    return names, arr
