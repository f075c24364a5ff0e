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
from ..result import QUANTITY_KEYS, RESIDUAL_NAMES
from ..solver import solve
from ..support import cache

# A row is ``Shape.to_dict()`` (the keys of ``ringvesicle solve --json``).  In CSV the
# residuals are one column each and the notes one column, joined by " | ".
CSV_COLUMNS = (("constraint", "cs", "r0", "dps", "branch", "converged") + QUANTITY_KEYS +
               ("correct_digits", "working_dps") +
               tuple(f"residual_{k}" for k in RESIDUAL_NAMES) +
               ("status", "message", "notes", "folds_before", "first_passage", "seconds"))
NOTE_SEPARATOR = " | "


def point_key(constraint, cs, r0, dps, check, branch="sphere") -> str:
    return cache.key("sweep point", {"constraint": constraint, "cs": str(cs), "r0": str(r0),
                                     "dps": dps, "check": bool(check), "branch": branch})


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
          cache_dir=None, progress=None, branch="sphere") -> list[dict]:
    """Solve at ``points`` evenly spaced r0 from ``r_from`` to ``r_to``; cached and resumable.

    Each row is the point's ``Shape.to_dict()``: the keys of ``ringvesicle solve --json``,
    its residuals and its notes (a shape past self-contact says so).  ``progress(i, n,
    r0, row, cached)`` is called after each point.
    """
    check_sweep_inputs(constraint, cs, r_from, r_to, points, dps)
    if branch not in ("sphere", "max_constriction"):
        raise pb.InputError("branch", "'sphere' or 'max_constriction'", branch)
    r_from, r_to = float(r_from), float(r_to)
    where = cache.root(cache_dir)
    try:
        cache.prepare(where)
    except OSError as exc:
        raise pb.InputError("cache", "a writable directory", str(where)) from exc
    rows = []
    r0s = grid(r_from, r_to, points)
    for i, r0 in enumerate(r0s):
        key = point_key(constraint, cs, r0, dps, check_digits, branch)
        f = where / f"{key}.json"
        stored = cache.read_json(f)
        if isinstance(stored, dict) and "row" in stored:
            rows.append(stored["row"])
            if progress:
                progress(i + 1, len(r0s), r0, stored["row"], True)
            continue
        s = solve(constraint, cs, r0, dps, throw=False, check_digits=check_digits,
                  branch=branch)
        row = s.to_dict()
        row["r0"] = r0
        if s.success:  # a failure is not cached: a later run (or a fixed solver) retries it
            cache.atomic_write(f, json.dumps({"key": key, "pid": os.getpid(), "row": row}))
        rows.append(row)
        if progress:
            progress(i + 1, len(r0s), r0, row, False)
    return rows


def csv_row(row: dict) -> dict:
    """A row with its residuals as columns and its notes as one text column."""
    out = {k: v for k, v in row.items() if k not in ("residuals", "notes")}
    res = row.get("residuals") or {}
    for k in RESIDUAL_NAMES:
        out[f"residual_{k}"] = res.get(k, "")
    out["notes"] = NOTE_SEPARATOR.join(row.get("notes") or ())
    return {k: out.get(k, "") for k in CSV_COLUMNS}


def render(rows, fmt: str) -> str:
    if fmt == "json":
        return json.dumps({"rows": rows}, indent=1) + "\n"
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(CSV_COLUMNS), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(csv_row(r))
    return buf.getvalue()
