"""Traces on disk: finished continuation runs and whole traces, keyed and reused.

``traced_json`` is ``trace_branches(...).to_json()`` read from or written to
the cache (``numerics.support.cache``: atomic writes, keys with the inputs,
the version and the code digest); ``RunCache`` keeps every finished
continuation run of a (constraint, c_s), so that a trace at another dps or
an interrupted one starts from them.  ``fold_map`` continues the folds of a trace
in c_s (``fold_curves``).
"""

from __future__ import annotations

import json
import math
import time

from .. import problem as pb
from .. import shooting as sh
from ..support import cache
from . import deflation as df
from . import fold_curves as fc
from . import limit_shapes as ls
from .points import (
    DEFAULT_TRACE,
    Branch,
    BranchPoint,
    Kind,
    TraceOptions,
    json_value,
)
from .trace import trace_branches


def shared_runs(constraint, cs, cache_dir=None,
                options: TraceOptions = DEFAULT_TRACE) -> RunCache:
    """The run cache shared by every trace of (constraint, c_s) whatever its dps and
    refinement (the runs are double precision): under ``cache_dir`` or
    $RINGVESICLE_CACHE or ./.ringvesicle-cache."""
    return RunCache(cache.root(cache_dir), cache_key(constraint, float(cs), 15, False, options))


class RunCache:
    """Finished continuation runs of one trace on disk: ``DIR/branch-runs/KEY-LABEL.json``
    (atomic writes; the key is the trace's cache key: inputs, version, code digest)."""

    def __init__(self, root, key):
        self.dir = cache.root(root) / "branch-runs"
        self.key = key

    def path(self, label):
        return self.dir / f"{self.key}-{label}.json"

    def get(self, label):
        d = cache.read_json(self.path(label))
        if d is None:
            return None
        pts = [BranchPoint(q["r0"], q["x"], sh.Layout(tuple(q["nodes"]), q["s0"]),
                           {k: float(v) for k, v in q["q"].items()}) for q in d["points"]]
        end = {k: (float(v) if k in ("r0", "neck_radius") else v) for k, v in d["end"].items()}
        return Branch(d["constraint"], d["cs"], d["start"], d["direction"], pts, end)

    def put(self, label, b: Branch):
        def num(v):
            return float(v) if math.isfinite(v) else repr(float(v))  # inf, nan as text

        self.dir.mkdir(parents=True, exist_ok=True)
        d = {"constraint": b.constraint, "cs": b.cs, "start": b.start,
             "direction": b.direction,
             "end": {k: (num(v) if isinstance(v, float) else v) for k, v in b.end.items()},
             "points": [{"r0": float(p.r0), "x": [float(t) for t in p.x],
                         "nodes": [float(t) for t in p.layout.nodes],
                         "s0": float(p.layout.s0),
                         "q": {k: num(float(v)) for k, v in p.q.items()}} for p in b.points]}
        cache.atomic_write(self.path(label), json.dumps(d))

    def clear(self):
        for p in self.dir.glob(f"{self.key}-*.json"):
            p.unlink()


def cache_key(constraint, cs, dps, refine, options: TraceOptions = DEFAULT_TRACE) -> str:
    return cache.key("branches", {
        "constraint": constraint, "cs": pb.exact_real("cs", cs).key, "dps": dps,
        "refine": bool(refine), **options.key()})


def traced_json(constraint, cs, *, dps=15, refine=True, options: TraceOptions = DEFAULT_TRACE,
                points=True, cache_dir=None, use_cache=True, progress=None) -> dict:
    """``trace_branches(...).to_json(points)``, read from or written to the on-disk cache
    (atomic write; keyed by every input, the package version and the code digest).
    The cache directory is checked before tracing (``PermissionError`` if it cannot be
    written)."""
    constraint, csf, _r0, dps = pb.check_inputs(constraint, cs, 1.0, dps)
    key = cache_key(constraint, csf, dps, refine, options)
    root = cache.root(cache_dir)
    path = root / f"branches-{key}.json"
    if use_cache:  # fail now, not after the trace, when the cache cannot be written
        cache.prepare(root)
    data = cache.read_json(path) if use_cache else None
    if data is not None:
        data["cached"] = True
    else:
        runs = shared_runs(constraint, csf, root, options) if use_cache else None
        bs = trace_branches(constraint, csf, dps=dps, refine=refine, options=options,
                            progress=progress, runs_cache=runs)
        data = bs.to_json(points=True)
        if use_cache:
            cache.atomic_write(path, json.dumps(data, indent=1))
        data["cached"] = False
    if not points:
        for b in data["branches"]:
            b.pop("points", None)
    return data


def limit_families(data: dict, dps=None) -> list:
    """The limit-shape families (closed necks, ``limit_shapes``) that continue the closing
    necks of a trace (``traced_json(..., points=True)``), each with its kissing points,
    the necks' self-contact (fixed volume) and its energy crossings with every monotone
    piece of every traced run: JSON-ready.  Found in double precision; with ``dps`` each
    event is refined at dps + guard digits (``limit_shapes.refine_family_event``)."""
    out = []
    for fam in ls.families(data):
        events = [e for e in ls.family_events(fam, data) if e["kind"] != Kind.CROSSING]
        events += ls.all_crossings(fam, data)
        if dps is not None:
            events = [ls.refine_family_event(fam, e, data, dps) if e.get("refined") else e
                      for e in events]
        d = ls.family_json(fam, [{k: json_value(v, dps) for k, v in e.items()}
                                 for e in events])
        if dps is not None:
            d["precision"] = f"events at {dps} digits (the family traced in double)"
        out.append(d)
    return out


def deflation_search(constraint, cs, r0s, *, cache_dir=None, progress=None) -> dict:
    """Shapes at (c_s, r0) on none of the traced curves, for each r0 of ``r0s``: the
    deflation search (``deflation.search``) with every traced shape deflated (the trace's
    runs from the run cache under ``cache_dir``).  JSON-ready."""
    constraint, csf, _r0, _dps = pb.check_inputs(constraint, cs, 1.0, 15)
    t0 = time.perf_counter()
    bs = trace_branches(constraint, csf, refine=False,
                        runs_cache=shared_runs(constraint, csf, cache_dir))
    out = df.search(constraint, csf, bs, [float(r) for r in r0s], progress=progress)
    out["seconds"] = round(time.perf_counter() - t0, 2)
    return out


# r0 of the deflation search: fixed area below the disc limit; fixed volume below 2 (the
# traced curves end in self-contact by r0 ~ 1.97 at the paper's c_s)
SEARCH_TOP = {"area": pb.SQRT2, "volume": 2.0}


def search_grid(constraint, n) -> list:
    """n values of r0 evenly inside (0, SEARCH_TOP[constraint]), the ends left out."""
    top = SEARCH_TOP[constraint]
    return [round(top * (k + 0.5) / n, 6) for k in range(n)]


def fold_curves_from(constraint, cs, folds, points, lo, hi, progress=None) -> tuple:
    """(starts, curves): each fold of ``folds`` (indices into ``points``, a trace at
    ``cs``) located and continued both ways in c_s over [lo, hi]."""
    starts, curves = [], []
    for f in folds:
        start = fc.locate_fold(constraint, cs, points[f["index"]])
        starts.append({"kind": f["kind"], "r0": start.r0, "residual": start.residual})
        for direction in (-1.0, 1.0):
            curves.append(fc.follow_fold(constraint, start, direction, cs_min=lo, cs_max=hi,
                                         r_max=1.41 if constraint == "area" else 2.0,
                                         progress=progress))
    return starts, curves


def fold_map(constraint, cs, *, cs_min=None, cs_max=None, progress=None,
             cache_dir=None) -> dict:
    """Every fold of the curves traced at ``cs`` (double precision, from the run cache
    under ``cache_dir``),
    each continued in c_s both ways over [cs_min, cs_max] (default cs -/+ 1.5), and the
    turning points of c_s found on them, each once (``fold_curves``): JSON-ready."""
    constraint, csf, _r0, _dps = pb.check_inputs(constraint, cs, 1.0, 15)
    lo = csf - 1.5 if cs_min is None else float(cs_min)
    hi = csf + 1.5 if cs_max is None else float(cs_max)
    if not lo <= csf <= hi:
        raise pb.InputError("cs-from/cs-to", f"a range that holds c_s = {csf:g}", [lo, hi])
    t0 = time.perf_counter()
    bs = trace_branches(constraint, csf, refine=False,
                        runs_cache=shared_runs(constraint, csf, cache_dir))
    starts, curves = fold_curves_from(constraint, csf, bs.folds, bs.all_points, lo, hi,
                                      progress)
    return {"constraint": constraint, "cs": str(csf), "cs_range": [lo, hi], "folds": starts,
            "curves": [c.to_json() for c in curves],
            "turning_points": fc.turning_points(curves),
            "seconds": round(time.perf_counter() - t0, 2)}
