"""The studies a trace on disk feeds: the limit-shape families that continue its closing
necks (``limit_families``), the deflation search for shapes on none of its curves
(``deflation_search``, ``search_grid``), and its folds continued in c_s (``fold_map``,
``fold_curves_from``).  Each reads the trace's runs from the run cache (``store``) and
returns JSON-ready data.
"""

from __future__ import annotations

import time

import numpy as np

from .. import problem as pb
from . import deflation as df
from . import event_curves as ec
from . import fold_curves as fc
from . import limit_shapes as ls
from . import turning as tu
from .points import Kind, json_value
from .store import shared_runs, traced_json
from .trace import trace_branches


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


def deflation_search(constraint, cs, r0s, *, cache_dir=None, progress=None,
                     refine_dps=None) -> dict:
    """Shapes at (c_s, r0) on none of the traced curves, for each r0 of ``r0s``: the
    deflation search (``deflation.search``) with every traced shape deflated (the trace's
    runs from the run cache under ``cache_dir``); with ``refine_dps`` the found curves'
    folds refined at that many digits.  JSON-ready."""
    constraint, csf, _r0, _dps = pb.check_inputs(constraint, cs, 1.0, 15)
    t0 = time.perf_counter()
    bs = trace_branches(constraint, csf, refine=False,
                        runs_cache=shared_runs(constraint, csf, cache_dir))
    out = df.search(constraint, csf, bs, [float(r) for r in r0s], progress=progress,
                    refine_dps=refine_dps)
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
        try:
            start = fc.locate_fold(constraint, cs, points[f["index"]])
        except (fc.FoldCurveError, ArithmeticError, np.linalg.LinAlgError) as exc:
            starts.append({"kind": f["kind"], "r0": f["r0"], "residual": None,
                           "error": str(exc)})
            continue
        starts.append({"kind": f["kind"], "r0": start.r0, "residual": start.residual})
        for direction in (-1.0, 1.0):
            try:
                curves.append(fc.follow_fold(constraint, start, direction, cs_min=lo,
                                             cs_max=hi,
                                             r_max=1.41 if constraint == "area" else 2.0,
                                             progress=progress))
            except (fc.FoldCurveError, ArithmeticError, np.linalg.LinAlgError) as exc:
                starts[-1].setdefault("error", str(exc))
    return starts, curves


def _traced_at(constraint, cs, cs_min, cs_max, dps, cache_dir) -> tuple:
    """The checked inputs of ``fold_map`` and ``event_map`` and the double-precision trace
    at cs (from the run cache): (constraint, c_s, dps, lo, hi, BranchSet); the c_s range
    defaults to cs -/+ 1.5 and must hold cs."""
    constraint, csf, _r0, dps_ = pb.check_inputs(constraint, cs, 1.0,
                                                 15 if dps is None else dps)
    lo = csf - 1.5 if cs_min is None else float(cs_min)
    hi = csf + 1.5 if cs_max is None else float(cs_max)
    if not lo <= csf <= hi:
        raise pb.InputError("cs-from/cs-to", f"a range that holds c_s = {csf:g}", [lo, hi])
    bs = trace_branches(constraint, csf, refine=False,
                        runs_cache=shared_runs(constraint, csf, cache_dir))
    return constraint, csf, dps_, lo, hi, bs


def _not_the_turn(t, wp) -> str:
    """Why the refined point is not the double-precision turn t ("" if it is): c_s and r0
    must lie within ten times the double's claimed error of it (else the extended system
    converged to another of its solutions, and dps and dps + 10 would agree on it)."""
    for key, dkey in (("cs", "digits"), ("r0", "r0_digits")):
        off = abs(float(wp[key]) - t[key])
        if off > max(1e-12, 10 * 10 ** -t[dkey]):
            return (f"the refined {key} = {float(wp[key]):.12g} is {off:.1e} from the "
                    f"double-precision turn ({t[key]:.12g}, {t[dkey]} digits)")
    return ""


def fold_map(constraint, cs, *, cs_min=None, cs_max=None, progress=None,
             cache_dir=None, dps=None, say=None) -> dict:
    """Every fold of the curves traced at ``cs`` (double precision, from the run cache
    under ``cache_dir``),
    each continued in c_s both ways over [cs_min, cs_max] (default cs -/+ 1.5), and the
    turning points of c_s found on them, each once (``fold_curves``): JSON-ready.

    ``dps``: each turning point refined too, at dps and dps + 10 digits
    (``turning.refine_checked``; minutes per point), under its key "working_precision":
    c_s and r0 as strings of dps + 10 digits and the digits the two refinements agree to
    (not refined, with why, if the refined point is not the double-precision turn).
    ``say``: a callable that receives progress lines of the refinements."""
    t0 = time.perf_counter()
    constraint, csf, _dps, lo, hi, bs = _traced_at(constraint, cs, cs_min, cs_max, dps,
                                                   cache_dir)
    starts, curves = fold_curves_from(constraint, csf, bs.folds, bs.all_points, lo, hi,
                                      progress)
    seeds = []
    turns = fc.turning_points(curves, seeds=seeds)
    if dps is not None:
        for t, seed in zip(turns, seeds):
            if say:
                say(f"refining the {t['kind']} at c_s = {t['cs']:.8g} at dps {dps} and "
                    f"{dps + 10}")
            try:
                wp = tu.refine_checked(constraint, t["kind"], seed, _dps, progress=say)
                far = _not_the_turn(t, wp)
                t["working_precision"] = {"refined": False, "why": far} if far else wp
            except (tu.TurningPointError, ArithmeticError, ValueError,
                    np.linalg.LinAlgError) as exc:
                t["working_precision"] = {"refined": False, "why": str(exc)}
    return {"constraint": constraint, "cs": str(csf), "cs_range": [lo, hi], "folds": starts,
            "curves": [c.to_json() for c in curves], "turning_points": turns,
            "dps": dps, "seconds": round(time.perf_counter() - t0, 2)}


def event_map(constraint, cs, *, cs_min=None, cs_max=None, progress=None,
              cache_dir=None, dps=None, closing_necks=False, more_starts=None) -> dict:
    """The energy crossings and central self-contacts of the curves traced at ``cs``
    (double precision, from the run cache under ``cache_dir``), each continued in c_s both
    ways over [cs_min, cs_max] (default cs -/+ 1.5), with where they end: on a fold
    curve, at a turn where two of them merge, at a closing neck, or the range's end
    (``event_curves``): JSON-ready.  ``dps``: each merge of two crossings refined too,
    at dps and dps + 10 digits (``event_curves.refine_merge_at``), under its key
    "working_precision" with the digits the two agree to.  ``closing_necks``: the
    closing necks too (the kissing points of the trace's limit-shape families,
    ``event_curves.closing_neck_starts``), continued the same way (double precision;
    their merges refined in double precision only).  ``more_starts``: a callable (c_s,
    trace) -> (fields, starts) of more events to continue the same way (each start
    (kind, r0, shapes, names): its two pieces named in "events") and fields for the
    result -- ``named.event_map``'s isolas (``named`` is the layer above)."""
    t0 = time.perf_counter()
    constraint, csf, _dps, lo, hi, bs = _traced_at(constraint, cs, cs_min, cs_max, dps,
                                                   cache_dir)
    starts = [{"kind": k, "r0": r0} for k, r0, _shapes in ec.starts_of(bs)]
    curves = ec.event_curves_from(constraint, csf, bs, lo, hi, progress=progress)
    if closing_necks:
        traced = traced_json(constraint, csf, refine=False, cache_dir=cache_dir)
        necks = ec.closing_neck_starts(traced)
        starts += [{"kind": k, "r0": r0} for k, r0, _shapes in necks]
        curves += ec.follow_starts(constraint, float(csf), necks, lo, hi, progress)
    fields = {}
    if more_starts is not None:
        fields, found = more_starts(csf, bs)
        starts += [{"kind": k, "r0": r0, "pieces": list(names)}
                   for k, r0, _shapes, names in found]
        curves += ec.follow_starts(constraint, float(csf), found, lo, hi, progress)
    meets = ec.meetings(curves)
    if dps is not None:
        for m in meets:
            first = curves[m["curves"][0]]
            if m["kind"].endswith("merge") and m.get("refined") and \
                    not m["kind"].startswith("closing_neck"):
                if progress:
                    progress(f"refining the merge at c_s = {m['cs']:.10g} at dps {_dps} and "
                             f"{_dps + 10}")
                m["working_precision"] = _checked(
                    lambda d, tr=first.final, m=m: ec.refine_merge_at(tr, m, d), _dps)
            elif m["kind"] == "crossing ends where a neck closes" and m.get("refined"):
                if progress:
                    progress(f"refining the neck end at c_s = {m['cs']:.10g} at dps {_dps} "
                             f"and {_dps + 10}")
                m["working_precision"] = _checked(
                    lambda d, c=first: ec.refine_neck_meeting_at(c, d), _dps)
    out = {"constraint": constraint, "cs": str(csf), "cs_range": [lo, hi], "events": starts,
           "curves": [c.to_json() for c in curves], "meetings": meets, "dps": dps,
           "seconds": round(time.perf_counter() - t0, 2)}
    out.update(fields)
    return out


def _checked(refine, dps) -> dict:
    """A meeting point refined at dps and dps + 10 (``refine(dps)`` -> (c_s, r0)): values
    of the second as strings of dps + 10 digits (every digit computed), the digits the
    two agree to (capped at dps: the claim)."""
    t0 = time.perf_counter()
    try:
        lo = refine(dps)
        hi = refine(dps + 10)
    except (ArithmeticError, ValueError, ZeroDivisionError) as exc:
        return {"refined": False, "why": str(exc)}
    out = {"refined": True, "dps": dps, "seconds": round(time.perf_counter() - t0, 1)}
    for key, a, b in (("cs", lo[0], hi[0]), ("r0", lo[1], hi[1])):
        out[key] = tu._digits_str(b, dps + 10)
        out[f"{key}_digits"] = tu.agreement_digits(a, b, dps)
    return out
