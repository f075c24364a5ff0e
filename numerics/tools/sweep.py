"""Sweeps: solves along the primary branch at evenly (or log-) spaced r0, or at the r0 a
user lists; cached and resumable.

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

import mpmath

from .. import problem as pb
from ..entry import solve
from ..result import QUANTITY_KEYS, RESIDUAL_NAMES
from ..solver import failed_shape
from ..support import cache
from ..support import parallel as par

# A row is ``Shape.to_dict()`` (the keys of ``ringvesicle solve --json``).  In CSV the
# residuals are one column each and the notes one column, joined by " | ".
CSV_COLUMNS = (("constraint", "cs", "r0", "dps", "branch", "converged") + QUANTITY_KEYS +
               ("correct_digits", "working_dps") +
               tuple(f"residual_{k}" for k in RESIDUAL_NAMES) +
               ("status", "message", "notes", "folds_before", "first_passage", "seconds"))
NOTE_SEPARATOR = " | "
# A pinned ring's row (``PinnedShape.to_dict()``, ``--area-fraction``): its own quantities
PINNED_QUANTITY_KEYS = ("force", "force_scaling", "energy", "theta_ring", "mu_up", "mu_down",
                        "area_up", "area_down", "volume", "total_mean_curvature", "z_pole_up",
                        "z_pole_down", "kappa_ring", "Q0_up", "Q0_down")
PINNED_RESIDUAL_NAMES = ("matching", "hamiltonian", "force_agreement", "tangential_balance")
PINNED_CSV_COLUMNS = (("constraint", "cs", "r0", "area_fraction", "dps", "converged") +
                      PINNED_QUANTITY_KEYS + ("correct_digits", "working_dps") +
                      tuple(f"residual_{k}" for k in PINNED_RESIDUAL_NAMES) +
                      ("status", "notes", "seconds"))


def point_key(constraint, cs, r0, dps, check, branch="sphere", area_fraction=None) -> str:
    fields = {"constraint": constraint, "cs": pb.exact_real("cs", cs).key,
              "r0": pb.exact_real("r0", r0).key, "dps": dps, "check": bool(check),
              "branch": branch}
    if area_fraction is not None:  # a pinned ring (the other keys as they were)
        fields["area_fraction"] = pb.exact_real("area_fraction", area_fraction).key
    return cache.key("sweep point", fields)


GRID_GUARD = 20  # digits the grid values are computed with beyond the sweep's dps


def grid(r_from, r_to, points: int, dps: int = 30, log: bool = False) -> list[str]:
    """Evenly spaced r0 (``log``: evenly in ln r0, a geometric sequence) as decimal
    strings, the exact inputs of each solve: the ends as given (every digit, or the
    expression), the points between them as the shortest decimal (12 digits or more)
    that equals the exact grid value to dps + GRID_GUARD digits, else that value to
    dps + 10 digits (a repeating decimal)."""
    a, b = pb.exact_real("from", r_from), pb.exact_real("to", r_to)
    if points == 1:
        return [str(a)]
    ctx = mpmath.MPContext()
    ctx.dps = dps + GRID_GUARD
    lo, hi = a.at(ctx), b.at(ctx)
    out = [str(a)]
    for i in range(1, points - 1):
        f = ctx.mpf(i) / (points - 1)
        v = lo * (hi / lo) ** f if log else lo + (hi - lo) * f
        tol = ctx.mpf(10) ** -(dps + GRID_GUARD - 2) * abs(v)
        for digits in range(12, dps + 11):
            text = ctx.nstr(v, digits, min_fixed=-5, max_fixed=12)
            if abs(ctx.mpf(text) - v) <= tol:
                break
        out.append(text)
    out.append(str(b))
    return out


def check_sweep_inputs(constraint, cs, r_from, r_to, points, dps):
    for name, v in (("from", r_from), ("to", r_to)):
        _check_r0(constraint, cs, v, dps, name)
    if isinstance(points, bool) or not isinstance(points, int) or not 1 <= points <= 10000:
        raise pb.InputError("points", "an integer in [1, 10000]", points)


def _check_r0(constraint, cs, value, dps, name):
    try:
        pb.check_inputs(constraint, cs, value, dps)
    except pb.InputError as exc:
        if exc.argument == "r0":  # name the sweep's own argument
            raise pb.InputError(name, exc.expected, value) from None
        raise


def r0_list(constraint, cs, values, dps) -> list[str]:
    """The r0 of a sweep over chosen values (any iterable: numbers, decimal text,
    expressions, numpy arrays and their scalars), each checked and kept exact, as the
    text of its exact value (``ExactReal``: a double is its shortest decimal)."""
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise pb.InputError("r0", "a list of values of r0", values)
    out = []
    for v in values:
        _check_r0(constraint, cs, v, dps, "r0")
        out.append(str(pb.exact_real("r0", v)))
    if not 1 <= len(out) <= 10000:
        raise pb.InputError("r0", "1 to 10000 values of r0", f"{len(out)} values")
    return out


def solve_point(constraint, cs, r0, dps, check_digits, branch, path,
                area_fraction=None) -> dict:
    """One sweep point: the solve's row, cached at ``path`` when it converged (a unit of
    a parallel sweep, or called in this process); ``area_fraction``: a pinned ring's
    (``branches.pinned.solve_pinned``)."""
    if area_fraction is not None:
        from ..branches import pinned  # lazy: only a pinned sweep loads it

        s = pinned.solve_pinned(cs, r0, area_fraction, dps, throw=False,
                                check_digits=check_digits)
        return _row(s, r0, path)
    try:
        s = solve(constraint, cs, r0, dps, throw=False, check_digits=check_digits,
                  branch=branch)
    except pb.InputError as exc:  # a named piece that does not reach this r0
        if exc.argument != "branch":
            raise
        s = failed_shape(constraint, cs, r0, dps, "not_on_branch", str(exc), branch)
    return _row(s, r0, path)


def _row(s, r0, path) -> dict:
    """The point's row (its r0 as the sweep spelled it), cached at ``path`` if it
    converged."""
    row = s.to_dict()
    row["r0"] = r0
    if s.success:  # a failure is not cached: a later run (or a fixed solver) retries it
        key = os.path.basename(path)[:-len(".json")]
        cache.atomic_write(path, json.dumps({"key": key, "pid": os.getpid(), "row": row}))
    return row


def sweep(constraint, cs, r_from=None, r_to=None, points=11, dps=30, *, r0=None,
          log=False, check_digits=True, cache_dir=None, progress=None, branch="sphere",
          workers=1, scheduler=None, area_fraction=None) -> list[dict]:
    """Solve at ``points`` evenly spaced r0 from ``r_from`` to ``r_to`` (``log``: evenly
    in ln r0), or at each value of ``r0`` (any iterable, a numpy array too; then no
    ends); cached and resumable.

    Each row is the point's ``Shape.to_dict()``: the keys of ``ringvesicle solve --json``,
    its residuals and its notes (a shape past self-contact says so); ``table(rows)``
    makes columns of them.  ``progress(i, n, r0, row, cached)`` is called after each
    point.  ``area_fraction``: a ring that lipids cannot pass (fixed area; the rows are
    ``PinnedShape.to_dict()``: docs/pinned_ring.md).
    """
    if r0 is not None:
        if r_from is not None or r_to is not None:
            raise pb.InputError("r0", "either a list of r0 or the ends from/to, not both",
                                "both")
        r0s = r0_list(constraint, cs, r0, dps)
    else:
        if r_from is None or r_to is None:
            raise pb.InputError("from" if r_from is None else "to",
                                "the ends of the sweep (or a list of r0)", None)
        check_sweep_inputs(constraint, cs, r_from, r_to, points, dps)  # r0 > 0: log works
        r0s = grid(r_from, r_to, points, dps, log=log)
    if area_fraction is not None:
        _check_pinned(constraint, branch, area_fraction, r0s, r0 is None)
    if branch not in ("sphere", "max_constriction"):  # a named piece: it must exist here
        from ..branches import named  # lazy: the branch studies load only when asked

        named.parse(branch)
        named.check_exists(named.catalogue(constraint, cs, isolas=branch.startswith(
            "isola"), cache_dir=cache_dir), branch)
    where = cache.root(cache_dir)
    try:
        cache.prepare(where)
    except OSError as exc:
        raise pb.InputError("cache", "a writable directory", str(where)) from exc
    rows = []
    if workers > 1 or scheduler is not None:
        return _sweep_parallel(constraint, cs, r0s, dps, check_digits, branch, where,
                               progress, workers, scheduler, area_fraction)
    for i, r0 in enumerate(r0s):
        key = point_key(constraint, cs, r0, dps, check_digits, branch, area_fraction)
        f = where / f"{key}.json"
        stored = cache.read_json(f)
        if isinstance(stored, dict) and "row" in stored:
            rows.append(stored["row"])
            if progress:
                progress(i + 1, len(r0s), r0, stored["row"], True)
            continue
        row = solve_point(constraint, cs, r0, dps, check_digits, branch, str(f),
                          *(() if area_fraction is None else (area_fraction,)))
        rows.append(row)
        if progress:
            progress(i + 1, len(r0s), r0, row, False)
    return rows


def _check_pinned(constraint, branch, area_fraction, r0s, ends) -> None:
    """A pinned sweep's inputs: fixed area, no named piece, a fraction in range, every r0
    within the pinned ring's reach (``InputError`` naming the argument: "from" or "to"
    for a grid between ``ends``, else "r0")."""
    from ..branches import pinned

    if constraint != "area":
        raise pb.InputError("constraint", "'area' with an area fraction (at fixed volume "
                            "a pinned ring holds no more than a sliding one)", constraint)
    if branch != "sphere":
        raise pb.InputError("branch", "the default with an area fraction", branch)
    a = pinned.check_fraction(area_fraction)
    # a grid lies between its ends (the reach is an upper bound on r0): the ends decide
    named = [("from", r0s[0]), ("to", r0s[-1])] if ends else [("r0", v) for v in r0s]
    for name, r0 in named:
        try:
            pinned.check_reach(pb.exact_real("r0", r0), a)
        except pb.InputError as exc:
            raise pb.InputError(name, exc.expected, r0) from None


def _sweep_parallel(constraint, cs, r0s, dps, check_digits, branch, where, progress,
                    workers, scheduler, area_fraction=None):
    """The points not cached as units on Dask (``numerics.support.parallel``); rows in
    the order of r0 whatever order they finish in; progress as each finishes."""
    rows, units, done = {}, [], [0]
    for r0 in r0s:
        f = where / (point_key(constraint, cs, r0, dps, check_digits, branch, area_fraction)
                     + ".json")
        stored = cache.read_json(f)
        if isinstance(stored, dict) and "row" in stored:
            rows[r0] = stored["row"]
            done[0] += 1
            if progress:
                progress(done[0], len(r0s), r0, stored["row"], True)
        else:
            units.append(par.Unit(r0, solve_point, (constraint, cs, r0, dps, check_digits,
                                                    branch, str(f)) + (
                (area_fraction,) if area_fraction is not None else ())))

    def on_done(outcome, _k, _n):
        r0 = outcome.name
        if outcome.ok:
            rows[r0] = outcome.value
        else:  # an exception in the solve itself (not a non-convergence): say so in the row
            rows[r0] = {"constraint": constraint, "cs": str(pb.exact_real("cs", cs)),
                        "r0": r0, "dps": dps,
                        "converged": False, "status": "error", "message": outcome.error,
                        "notes": [f"the point's task failed: {outcome.error}"],
                        **({"area_fraction": str(pb.exact_real("area_fraction",
                                                               area_fraction))}
                           if area_fraction is not None else {})}
        done[0] += 1
        if progress:
            progress(done[0], len(r0s), r0, rows[r0], False)

    if units:
        par.run(units, workers=workers, scheduler=scheduler, on_done=on_done)
    return [rows[r0] for r0 in r0s]


def _pinned(rows) -> bool:
    """Rows of a pinned-ring sweep (they carry their area fraction)."""
    return bool(rows) and "area_fraction" in rows[0]


def columns_of(rows) -> tuple:
    """The CSV columns of these rows: ``CSV_COLUMNS``, or ``PINNED_CSV_COLUMNS``."""
    return PINNED_CSV_COLUMNS if _pinned(rows) else CSV_COLUMNS


def csv_row(row: dict) -> dict:
    """A row with its residuals as columns and its notes as one text column."""
    pinned = "area_fraction" in row
    out = {k: v for k, v in row.items() if k not in ("residuals", "notes")}
    res = row.get("residuals") or {}
    for k in PINNED_RESIDUAL_NAMES if pinned else RESIDUAL_NAMES:
        out[f"residual_{k}"] = res.get(k, "")
    out["notes"] = NOTE_SEPARATOR.join(row.get("notes") or ())
    return {k: out.get(k, "") for k in (PINNED_CSV_COLUMNS if pinned else CSV_COLUMNS)}


def render(rows, fmt: str) -> str:
    """JSON ({"rows": [...]}) or CSV (CSV_COLUMNS; with physical values -- rows with a
    "physical" mapping, ``ringvesicle sweep --kappa --radius`` -- also a column
    ``physical_<key>`` each)."""
    if fmt == "json":
        return json.dumps({"rows": rows}, indent=1) + "\n"
    phys = []
    for r in rows:
        for k in r.get("physical") or {}:
            if k not in phys:
                phys.append(k)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(columns_of(rows)) +
                       [f"physical_{k}" for k in phys], lineterminator="\n")
    w.writeheader()
    for r in rows:
        out = csv_row(r)
        out.update({f"physical_{k}": (r.get("physical") or {}).get(k, "") for k in phys})
        w.writerow(out)
    return buf.getvalue()


def table(rows):
    """The rows as columns: a pandas DataFrame when pandas is installed (``df.plot("r0",
    "force")``), else a numpy structured array (``t["force"]``).  Numbers are doubles
    here -- for plotting; the rows keep every digit -- and a quantity a row lacks (a
    point that did not converge) is NaN.  The columns are ``CSV_COLUMNS`` (a pinned
    sweep's: ``PINNED_CSV_COLUMNS``)."""
    import numpy as np

    flat = [csv_row(r) for r in rows]
    names = columns_of(rows)
    numeric = {"dps", "correct_digits", "working_dps", "folds_before", "seconds", "r0",
               "cs", "area_fraction"} | set(QUANTITY_KEYS) | set(PINNED_QUANTITY_KEYS) | {
                   f"residual_{k}" for k in RESIDUAL_NAMES + PINNED_RESIDUAL_NAMES}

    def value(v, name):
        if name in flags:
            return bool(v)
        if name in numeric:
            try:
                return float(v)
            except (TypeError, ValueError):
                pass
            if name in ("r0", "cs") and v not in (None, ""):  # an expression: its double
                return float(pb.exact_real(name, v))
            return float("nan")
        return "" if v is None else str(v)

    flags = {"converged", "first_passage"}
    columns = {c: [value(r.get(c), c) for r in flat] for c in names}
    try:
        import pandas
    except ImportError:
        dtype = [(c, bool if c in flags else float if c in numeric else object)
                 for c in names]
        out = np.empty(len(flat), dtype=dtype)
        for c in names:
            out[c] = columns[c]
        return out
    return pandas.DataFrame(columns)
