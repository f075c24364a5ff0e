"""Traces on disk: finished continuation runs and whole traces, keyed and reused.

``traced_json`` is ``trace_branches(...).to_json()`` read from or written to
the cache (``numerics.support.cache``: atomic writes, keys with the inputs,
the version and the code digest); ``RunCache`` keeps every finished
continuation run of a (constraint, c_s), so that a trace at another dps or
an interrupted one starts from them.  The studies built on them (the fold map, the
limit-shape families, the deflation search) are in ``studies``.
"""

from __future__ import annotations

import json
import math

from .. import problem as pb
from .. import shooting as sh
from ..support import cache
from .points import (
    DEFAULT_TRACE,
    Branch,
    BranchPoint,
    TraceOptions,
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
