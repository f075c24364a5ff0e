"""``ringvesicle sweep``: solve along the primary branch at evenly spaced r0, resumable.

Every finished point is written to an on-disk cache at once, atomically (a
temporary file in the cache directory, then ``os.replace``), keyed by the
inputs, the precision and the package version.  A sweep killed at any moment
and started again recomputes nothing it had finished; its output equals an
uninterrupted run's (``tests/test_sweep.py`` kills one with SIGKILL).

Each point is the shape on the branch connected to the sphere (first
passage), as ``solve`` gives it.  Points that do not converge are recorded
in the output with ``converged`` false and their message, and the sweep goes
on; they are not cached, so a rerun tries them again.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import os
import pathlib
import sys
import tempfile

from . import __version__
from . import problem as pb

CACHE_ENV = "RINGVESICLE_CACHE"
DEFAULT_CACHE = ".ringvesicle-cache"
FIELDS = ("constraint", "cs", "r0", "dps", "converged", "theta_dot0", "theta_ddot0", "mu", "p",
          "ell_p", "area", "volume", "total_mean_curvature", "energy", "force", "force_scaling",
          "z_pole", "correct_digits", "status", "message", "seconds")


def writable_dir(path) -> bool:
    """True if a file can be created in the directory ``path`` (a probe file, removed
    at once: permission bits do not tell, e.g. /proc is "writable" for root)."""
    try:
        fd, tmp = tempfile.mkstemp(dir=path, prefix=".ringvesicle-probe.")
    except OSError:
        return False
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(tmp)
    return True


def atomic_write(path: pathlib.Path, text: str) -> None:
    """Write ``text`` to ``path`` so that a reader sees the old file or the whole new one."""
    path = pathlib.Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def point_key(constraint, cs, r0, dps, check) -> str:
    blob = json.dumps({"v": __version__, "constraint": constraint, "cs": str(cs), "r0": str(r0),
                       "dps": dps, "check": bool(check)}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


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
    from .cli import shape_json
    from .solver import solve

    check_sweep_inputs(constraint, cs, r_from, r_to, points, dps)
    r_from, r_to = float(r_from), float(r_to)
    cache = pathlib.Path(cache_dir or os.environ.get(CACHE_ENV, DEFAULT_CACHE))
    try:
        cache.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise pb.InputError("cache", "a writable directory", str(cache)) from exc
    if not writable_dir(cache):
        raise pb.InputError("cache", "a writable directory", str(cache))
    rows = []
    r0s = grid(r_from, r_to, points)
    for i, r0 in enumerate(r0s):
        key = point_key(constraint, cs, r0, dps, check_digits)
        f = cache / f"{key}.json"
        if f.exists():
            try:
                row = json.loads(f.read_text())["row"]
                rows.append(row)
                if progress:
                    progress(i + 1, len(r0s), r0, "cached")
                continue
            except (ValueError, KeyError):
                pass  # a damaged entry (cannot happen with atomic writes): recompute
        s = solve(constraint, cs, r0, dps, throw=False, check_digits=check_digits)
        data = shape_json(s)
        row = {k: data.get(k) for k in FIELDS}
        row["r0"] = r0
        if s.success:  # a failure is not cached: a later run (or a fixed solver) retries it
            atomic_write(f, json.dumps({"key": key, "pid": os.getpid(), "row": row}))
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


def main(ns) -> int:
    out = pathlib.Path(ns.out) if ns.out else None
    fmt = "json" if (out is None or out.suffix.lower() == ".json") else "csv"
    if out is not None and out.suffix.lower() not in (".csv", ".json"):
        sys.stderr.write("ringvesicle sweep: error: argument --out: expected a file name "
                         f"ending in .csv or .json, got {ns.out!r}\n")
        return 2
    if out is not None and not (out.parent.is_dir() and writable_dir(out.parent)):
        sys.stderr.write("ringvesicle sweep: error: argument --out: directory "
                         f"{str(out.parent)!r} does not exist or is not writable\n")
        return 2

    def progress(i, n, r0, what):
        sys.stderr.write(f"[{i}/{n}] r0 = {r0}: {what}\n")
        sys.stderr.flush()

    try:
        rows = sweep(ns.constraint, ns.cs, ns.from_, ns.to, ns.points, ns.dps,
                     check_digits=not ns.no_check, cache_dir=ns.cache, progress=progress)
    except pb.InputError as exc:
        sys.stderr.write(exc.cli_line("sweep"))
        return 2
    text = render(rows, fmt)
    if out is None:
        sys.stdout.write(text)
    else:
        atomic_write(out, text)
        sys.stderr.write(f"wrote {out} ({len(rows)} points)\n")
    return 0 if all(r["converged"] for r in rows) else 1
