"""Each column of the paper's Tables I-IV computed: ``column_table1`` ... ``column_table4``
(``COLUMNS``), every cell with its digits and how it was found (``derivations.tables``
caches, checks, renders and compares them)."""

from __future__ import annotations

import time

import mpmath

from asymptotics import _generated_asymptotic as gen
from asymptotics.predict import MPFunctions
from derivations.figure_data import families_of
from numerics import branches, solve
from numerics import problem as pb
from numerics.branches import Kind, refine
from numerics.branches import limit_shapes as ls

MC_R0 = "1e-5"  # where the maximum-constriction numerics are taken


def _cs_value(text: str, dps: int):
    """c_s of a column at dps + 10 digits: a decimal, 2*sqrt(2) or 2**(4/3) (exact
    inputs, ``asymptotics.inputs``)."""
    ctx = mpmath.MPContext()
    ctx.dps = dps + 10
    return pb.exact_real("cs", text).at(ctx)


def _cell(value, digits, note=""):
    return {"value": None if value is None else str(value), "digits": digits, "note": note}


def _num(x, dps):
    ctx = getattr(x, "context", None)
    return ctx.nstr(x, dps) if ctx is not None else repr(float(x))


# -- the columns -----------------------------------------------------------------------

def column_table1(cs_text, dps):
    """Fold, merge and crossing r0 of the fixed-area branches at one c_s.

    On the curve through the sphere: r^a_02 is the largest maximum of r0, r^a_01 the
    largest minimum below it (where the first branch begins).  r^a_03: the maximum of
    r0 of the S-bend below r^a_01 when the curve has one (c_s = 2.75: the second
    branch turns at its minimum, then at this maximum, and goes on to r0 -> 0);
    otherwise dotTheta_0 = 0 on the curve that reaches r0 -> 0 (where its neck
    merges into the equatorial waist).  r^a_04: an energy crossing between r^a_01
    and r^a_02 (the second branch against the original sequence).
    """
    cs = pb.exact_real("cs", cs_text)  # every digit (a double view in the traces)
    bs = branches.trace_branches("area", cs, dps=dps,
                                 runs_cache=branches.shared_runs("area", cs))
    out = {}
    folds = [f for f in bs.folds if f.get("refined")]
    maxs = sorted((f for f in folds if f["kind"] == Kind.FOLD_MAX), key=lambda f: -f["r0"])
    r02 = maxs[0] if maxs else None
    mins = sorted((f for f in folds if f["kind"] == Kind.FOLD_MIN and (
        r02 is None or f["r0"] < r02["r0"])), key=lambda f: -f["r0"])
    r01 = mins[0] if mins else None
    for key, f in (("r01", r01), ("r02", r02)):
        out[key] = _cell(_num(f["r0"], dps), f["digits"]) if f else _cell(
            None, 0, "no fold on the computed curves")
    r01v = float(r01["r0"]) if r01 else 1.0
    s_bend = [f for f in maxs if float(f["r0"]) < r01v]
    zeros = sorted((e for e in bs.events if e["kind"] == Kind.THETA_DOT0_ZERO and
                    e.get("refined") and float(e["r0"]) < r01v), key=lambda e: e["r0"])
    if s_bend:
        out["r03"] = _cell(_num(s_bend[0]["r0"], dps), s_bend[0]["digits"],
                           "the maximum of r0 of the S-bend below r^a_01")
    elif zeros:
        out["r03"] = _cell(_num(zeros[0]["r0"], dps), zeros[0]["digits"],
                           "no S-bend: dotTheta_0 = 0, where the neck merges into the waist")
    else:
        out["r03"] = _cell(None, 0, "no S-bend and no dotTheta_0 = 0 below r^a_01")
    closes = {e["run"]: e for e in bs.events if e["kind"] == Kind.NECK_CLOSES}
    lim_ev = _limit_events("area", cs, dps) if closes else []
    for key, run in (("neck_closes_sphere", "sphere -"), ("neck_closes_mc",
                                                         "max_constriction +")):
        e = closes.get(run)
        out[key] = _closure_cell(e, lim_ev, dps) if e else \
            _cell(None, 0, "the neck does not close on this branch")
    lo_hi = (r01v, float(r02["r0"]) if r02 else 0.0)
    real = [c for c in bs.crossings if c.get("refined") and lo_hi[0] < float(c["r0"]) <
            lo_hi[1]]
    if real:
        out["r04"] = _cell(_num(real[0]["r0"], dps), real[0]["digits"])
    elif closes:
        lo = min(float(e["r0"]) for e in closes.values())
        hi = max(float(e["r0"]) for e in closes.values())
        cross = [e for e in lim_ev if e["kind"] == Kind.CROSSING and
                 e.get("refined") and lo_hi[0] < e["r0"] < lo_hi[1]]
        out["r04"] = _cell(_num(cross[0]["r0"], dps), cross[0]["digits"],
                           f"on the limit-shape family between the closing necks "
                           f"[{lo:.4f}, {hi:.4f}] ({_precision(cross[0])})") if cross else _cell(
            None, 0, f"in the closed-neck interval [{lo:.4f}, {hi:.4f}]: no energy crossing "
            "on the limit-shape family")
    else:
        out["r04"] = _cell(None, 0, "no energy crossing between the computed branches")
    out["seconds"] = round(bs.seconds, 1)
    return out


def _limit_events(constraint, cs, dps):
    """Events of the limit-shape families of a column (``numerics.branches.limit_shapes``):
    found on the double-precision family, refined at dps + guard digits
    (``refine_family_event``; a failed refinement keeps the double-precision event and
    its 8 digits, with the reason).  The trace's runs come from the shared run cache, so
    this re-traces nothing."""
    tr = branches.traced_json(constraint, cs, refine=False, points=True)
    # families_of keeps them for the process: the reproduction's figures reuse them
    return [ls.refine_family_event(fam, e, tr, dps) if e.get("refined") else e
            for fam, events in families_of(tr) for e in events]


CLOSURE_MATCH = 1e-4  # a kissing point this close to a traced closure is its limit


def _closure_cell(closure, lim_ev, dps):
    """r0 where a neck closes.  The traced branch only creeps up to it (its last point
    gives 5-7 digits, ``branches.closure_digits``); the limit is a limit shape on which
    the kissing condition k_central + k_sphere = 2 c_s holds (a smooth branch ends on
    the family only there), so the cell is the family's kissing point refined at the
    working precision, checked against the trace."""
    r_trace, d_trace = float(closure["r0"]), closure.get("digits", 2.0)
    kiss = [e for e in lim_ev if e["kind"] == Kind.KISSING and e.get("precision") == "working"
            and abs(float(e["r0"]) - r_trace) < CLOSURE_MATCH]
    if not kiss:
        return _cell(repr(round(r_trace, 8)), d_trace, "the trace's last point")
    k = kiss[0]
    return _cell(_num(k["r0"], dps), k["digits"],
                 f"the kissing point of the limit-shape family (refined); the trace's "
                 f"closure {r_trace:.9f} ({d_trace} digits) differs by "
                 f"{abs(float(k['r0']) - r_trace):.1e}")


def _precision(event) -> str:
    if event.get("precision") == "working":
        return "refined at the working precision"
    return f"double precision: {event.get('why', 'not refined')}"


def _mc_cells(constraint, cs_text, dps):
    """Closed form and numerics at r0 = MC_R0 of the maximum-constriction quantities."""
    fn = MPFunctions(dps + 10)
    csm = _cs_value(cs_text, dps)
    f = gen.max_constriction_area if constraint == "area" else gen.max_constriction_volume
    mc = dict(zip(gen.MC_NAMES, f(csm, fn)))
    shape = solve(constraint, cs_text, MC_R0, dps, branch="max_constriction", throw=False)
    lam = "mu" if constraint == "area" else "p"
    pi4 = 4 * fn.pi
    numeric = {lam: shape.mu if constraint == "area" else shape.p, "energy": shape.energy,
               "force_over_4pi": shape.force / pi4}
    closed = {lam: fn.ctx.mpf(mc[lam]), "energy": mc["energy"],
              "force_over_4pi": mc["force_over_4pi"]}
    cells = {}
    for k in (lam, "energy", "force_over_4pi"):
        note = (f"numerics at r0 = {MC_R0}: {_num(numeric[k], 8)}" if shape.success else
                f"numerics at r0 = {MC_R0} failed: {shape.message}")
        cells[k] = _cell(fn.ctx.nstr(closed[k], dps), float(dps), note)
        cells[k]["numeric"] = _num(numeric[k], dps) if shape.success else None
    return cells, shape


def column_table2(cs_text, dps):
    t0 = time.perf_counter()
    cells, _shape = _mc_cells("area", cs_text, dps)
    cells["seconds"] = round(time.perf_counter() - t0, 1)
    return cells


def column_table3(cs_text, dps):
    t0 = time.perf_counter()
    cs = pb.exact_real("cs", cs_text)  # every digit (a double view in the traces)
    run = branches.trace_run("volume", cs, +1)
    evs = [e for e in branches.find_events(run.points, "volume", branches.DEFAULT_NECK_THRESHOLD)
           if e["kind"] == Kind.SELF_CONTACT]
    out = {}
    sc = None
    if evs and evs[0].get("where") == "poles":
        sc = refine.refine_event("volume", cs, dps, run.points, evs[0]["index"],
                                 "self_contact")
    if sc and sc.get("refined"):
        ctx = sc["r0"].context  # the working precision of the refinement
        d = sc["digits"]
        half_pi = ctx.pi / 2
        out["r0_sc"] = _cell(_num(sc["r0"], dps), d)
        out["theta_dot0_sc"] = _cell(_num(sc["theta_dot0"], dps), d)
        out["theta_ddot0_sc"] = _cell(_num(sc["theta_ddot0"], dps), d)
        out["p_sc"] = _cell(_num(sc["p"], dps), d)
        out["ell_p_sc_2_over_pi"] = _cell(ctx.nstr(sc["ell_p"] / half_pi, dps), d)
        out["area_sc"] = _cell(_num(sc["area"], dps), d)
        out["energy_sc"] = _cell(_num(sc["energy"], dps), d)
        out["force_over_4pi_sc"] = _cell(ctx.nstr(sc["force"] / (4 * ctx.pi), dps), d)
    else:
        why = sc.get("why") if sc else f"no pole self-contact found ({run.end['message']})"
        for k in ("r0_sc", "theta_dot0_sc", "theta_ddot0_sc", "p_sc", "ell_p_sc_2_over_pi",
                  "area_sc", "energy_sc", "force_over_4pi_sc"):
            out[k] = _cell(None, 0, why)
    cells, _shape = _mc_cells("volume", cs_text, dps)
    out["p_mc"], out["energy_mc"], out["force_over_4pi_mc"] = (
        cells["p"], cells["energy"], cells["force_over_4pi"])
    out["seconds"] = round(time.perf_counter() - t0, 1)
    return out


def column_table4(cs_text, dps):
    cs = pb.exact_real("cs", cs_text)  # every digit (a double view in the traces)
    bs = branches.trace_branches("volume", cs, dps=dps,
                                 runs_cache=branches.shared_runs("volume", cs))
    out = {}

    def first(items, why):
        if not items:
            return _cell(None, 0, why)
        it = items[0]
        return _cell(_num(it["r0"], dps) if it.get("refined") else repr(float(it["r0"])),
                     it.get("digits", 2.0))

    mins0 = sorted((f for f in bs.folds if f["curve"] == 0 and f["kind"] == Kind.FOLD_MIN),
                   key=lambda f: -float(f["r0"]))
    out["r01"] = first(mins0, "no fold on the curve through the sphere")
    out["r02"] = first([e for e in bs.events if e["kind"] == Kind.SELF_CONTACT and
                        e.get("where") == "central region" and e.get("curve") == 0],
                       "no central self-contact on the first branch")
    r01v = float(mins0[0]["r0"]) if mins0 else 1.0
    # the fold where the second branch begins: on the curve from r0 -> 0 when that is a
    # curve of its own, else the S-bend maximum below r^v_01 on the sphere's curve
    maxs = [f for f in bs.folds if f["kind"] == Kind.FOLD_MAX and (
        f["curve"] == 1 or float(f["r0"]) < r01v)]
    out["r03"] = first(sorted(maxs, key=lambda f: -float(f["r0"])),
                       "no fold below r^v_01 on the curves to r0 -> 0")
    lim_ev = _limit_events("volume", cs, dps)
    touch = [e for e in lim_ev if e["kind"] == Kind.SELF_CONTACT]
    out["r04"] = first(touch, "the necks of the limit-shape family do not touch")
    if out["r04"]["value"] is not None:
        out["r04"]["note"] = f"limit-shape family: the necks touch ({_precision(touch[0])})"
    closing = [e for e in bs.events if e["kind"] == Kind.NECK_CLOSES and
               e.get("run") == "max_constriction +"]
    out["r05"] = _closure_cell(closing[0], lim_ev, dps) if closing else _cell(
        None, 0, "the neck does not close")
    r03v = max((float(f["r0"]) for f in maxs), default=0.0)
    # a crossing within the S-bend (below r^v_03) is between pieces of the bend itself
    crossings = [c for c in bs.crossings if c.get("refined") and float(c["r0"]) > r03v]
    if not crossings:
        crossings = [e for e in lim_ev if e["kind"] == Kind.CROSSING and e.get("refined")]
        out["r06"] = first(crossings, "no energy crossing on the smooth curves or the "
                           "limit-shape family")
        if out["r06"]["value"] is not None:
            out["r06"]["note"] = ("limit-shape family against the original sequence "
                                  f"({_precision(crossings[0])})")
    else:
        out["r06"] = first(crossings, "")
    within = [c for c in bs.crossings if c.get("refined") and c not in crossings]
    if within:
        out["r06"]["note"] += (f"; a crossing inside the S-bend of the curve from r0 -> 0 at "
                               f"{_num(within[0]['r0'], 6)} is not the paper's r^v_06")
    out["seconds"] = round(bs.seconds, 1)
    return out


COLUMNS = {"table1": column_table1, "table2": column_table2, "table3": column_table3,
           "table4": column_table4}


# -- cache, rendering, comparison -----------------------------------------------------

DEFAULT_DPS = 15  # digits of the refined cells
# the tables whose columns read the branch trace of their constraint (at their c_s)
TRACED = {"table1": "area", "table4": "volume"}


def cs_float(cs_text: str) -> float:
    """c_s of a column as the double the traces are keyed by."""
    return float(_cs_value(cs_text, DEFAULT_DPS))
