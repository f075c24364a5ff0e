"""Sweeps: solves along the primary branch at evenly spaced r0, cached and resumable.

Every finished point is written to an on-disk cache at once, atomically (a
temporary file in the cache directory, then ``os.replace``), keyed by the
inputs, the precision, the package version and the code digest.  A sweep killed
at any moment and started again recomputes nothing it had finished; its output equals
an uninterrupted run's (``tests/test_sweep.py`` kills one with SIGKILL).

Each point is the shape on the branch connected to the sphere (first
passage), as ``solve`` gives it.  Points that do not converge are recorded
in the output with ``converged`` false and their message, and the sweep goes
on; they are not cached, so a rerun tries them again.
"""

from __future__ import annotations

import csv
import io
import json
import os

from .. import problem as pb
from ..solver import solve
from ..support import cache

FIELDS = ("constraint", "cs", "r0", "dps", "converged", "theta_dot0", "theta_ddot0", "mu", "p",
          "ell_p", "area", "volume", "total_mean_curvature", "energy", "force", "force_scaling",
          "z_pole", "correct_digits", "status", "message", "seconds")


def point_key(constraint, cs, r0, dps, check) -> str:
    return cache.key("sweep point", {"constraint": constraint, "cs": str(cs), "r0": str(r0),
                                     "dps": dps, "check": bool(check)})


def grid(r_from: float, r_to: float, points: int) -> list[str]:
    """Evenly spaced r0 as short decimal strings (the exact inputs of each solve)."""
    if points == 1:
        return [repr(float(r_from))]
    out = []
    for i in range(points):
        v = r_from + (r_to - r_from) * i / (points - 1)
        out.append(f"{v:.12g}")
    return out


def check_sweep_inputs(constraint, cs, r_from, r_to, points, dps):
    for name, v in (("from", r_from), ("to", r_to)):
        try:
            pb.check_inputs(constraint, cs, v, dps)
        except pb.InputError as exc:
            if exc.argument == "r0":  # name the sweep's own argument
                raise pb.InputError(name, exc.expected, v) from None
            raise
    if isinstance(points, bool) or not isinstance(points, int) or not 1 <= points <= 10000:
        raise pb.InputError("points", "an integer in [1, 10000]", points)


def sweep(constraint, cs, r_from, r_to, points=11, dps=30, *, check_digits=True,
          cache_dir=None, progress=None) -> list[dict]:
    """Solve at ``points`` evenly spaced r0 from ``r_from`` to ``r_to``; cached and resumable."""
    check_sweep_inputs(constraint, cs, r_from, r_to, points, dps)
    r_from, r_to = float(r_from), float(r_to)
    where = cache.root(cache_dir)
    try:
        cache.prepare(where)
    except OSError as exc:
        raise pb.InputError("cache", "a writable directory", str(where)) from exc
    rows = []
    r0s = grid(r_from, r_to, points)
    for i, r0 in enumerate(r0s):
        key = point_key(constraint, cs, r0, dps, check_digits)
        f = where / f"{key}.json"
        stored = cache.read_json(f)
        if isinstance(stored, dict) and "row" in stored:
            rows.append(stored["row"])
            if progress:
                progress(i + 1, len(r0s), r0, "cached")
            continue
        s = solve(constraint, cs, r0, dps, throw=False, check_digits=check_digits)
        data = s.to_dict()
        row = {k: data.get(k) for k in FIELDS}
        row["r0"] = r0
        if s.success:  # a failure is not cached: a later run (or a fixed solver) retries it
            cache.atomic_write(f, json.dumps({"key": key, "pid": os.getpid(), "row": row}))
        rows.append(row)
        if progress:
            progress(i + 1, len(r0s), r0, "converged" if s.success else s.status)
    return rows


def render(rows, fmt: str) -> str:
    if fmt == "json":
        return json.dumps({"rows": rows}, indent=1) + "\n"
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(FIELDS), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    return buf.getvalue()
