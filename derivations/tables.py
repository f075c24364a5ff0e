"""The paper's Tables I-IV, every cell computed by the package.

    python -m derivations.tables --out DIR [--dps N] [--check] [--workers N]
                                 [--quick] [--only table1 ...]

writes ``table1.tex`` ... ``table4.tex`` (the paper's rounding), ``table1_full.tex`` ...
(every computed digit, with the digit estimate of each cell), and ``comparison.md`` /
``comparison.tex``: each cell beside the paper's printed value, flagged where they
differ beyond the printed rounding, with the reason.

How each cell is computed (fixed area: Tables I, II; fixed volume: III, IV):

* folds (r^a_01, r^a_02, r^v_01, r^v_03): turning points of r0 along the traced
  curves (``numerics.branches``), refined at the working precision;
* r^a_03: dotTheta_0 = 0 on the curve from maximum constriction, where the neck of the
  second branch merges into the equatorial waist -- our reading of the paper's "the
  second branch merges with the original sequence" (the paper gives no criterion);
* r^v_02: the central region of the first branch touches its mirror image (z = 0 and
  dz/dl = 0 at an interior point, refined at the working precision); r^v_sc: the poles
  touch (z(l_p) = 0);
* closing necks (r^v_05 and Table I's last two rows): the limit of a closing neck is
  the kissing point of the limit-shape family (k_central + k_sphere = 2 c_s), refined
  at the working precision and checked against the traced closure (5-7 digits);
* energy crossings (r^a_04, r^v_06) where two computed pieces have equal h_B; when the
  crossing lies in the interval where the smooth branch has pinched off (closed necks,
  the paper's "vanishingly small necks"), on the family of limit shapes
  (``numerics.branches.limit_shapes``), refined at the working precision; r^v_04 (the
  necks touch) also lies on that family;
* maximum-constriction values: the closed forms (``asymptotics.limits``) beside the
  numerics at r0 = 1e-5 on the curve that reaches r0 -> 0 (``solve(branch=
  "max_constriction")``), which differ from the limit by O(r0 ln r0).

Finished columns are cached on disk (atomic writes, keyed by table, c_s, dps and the
package version), so an interrupted run resumes where it stopped.

``--check`` (the default above dps 15) computes every column a second time at
dps + CHECK_EXTRA digits (every refinement redone at the higher precision) and claims
for each cell no more digits than the two agree to (``digits_claimed``: the
refinement's own estimate; ``digits_checked``: the agreement).  ``--workers N``
computes the columns on N Dask worker processes (``numerics.support.parallel``; the
traces first, then the columns, then their checks).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import sys
import time

import mpmath

from asymptotics import _generated_asymptotic as gen
from asymptotics.predict import MPFunctions
from derivations import figure_data as fd
from derivations._out import make_dir, write
from derivations.figure_data import families_of
from numerics import branches, solve
from numerics import problem as pb
from numerics.branches import Kind, refine
from numerics.branches import limit_shapes as ls
from numerics.support import cache as cachelib
from numerics.support import parallel as par
from numerics.support.arguments import OneLineParser, output_dir, workers
from numerics.support.cache import CACHE_ENV, DEFAULT_CACHE


def _dir(text: str) -> pathlib.Path:
    """A directory to write into, created and probed at parsing (before computing)."""
    return pathlib.Path(output_dir(text))

PAPER_NOTE = ("The paper's printed values are typed in below for comparison only; no "
              "computed cell uses them.")
# The paper's printed (rounded) values, for the comparison file only.
PAPER = {
    "table1": {"cs": ["2.75", "2 sqrt2", "3"],
               "r01": ["0.44", "0.49", "0.55"], "r02": ["1.14", "1.15", "1.17"],
               "r03": ["0.36", "0.31", "0.26"], "r04": ["0.74", "0.78", "0.85"]},
    "table2": {"cs": ["-1", "0", "1", "2", "2.7", "2.75", "2 sqrt2", "3"],
               "mu": ["-1.91", "0", "0.91", "0.83", "0.17", "0.11", "0", "-0.26"],
               "energy": ["3.66", "2", "0.84", "0.17", "0.004", "0.0015", "0", "0.0074"],
               "force_over_4pi": ["-3.83", "-2.83", "-1.83", "-0.83", "-0.13", "-0.08", "0",
                                  "0.17"]},
    "table3": {"cs": ["-1", "0", "1", "2", "2.25", "2.4", "2^(4/3)", "2.55"],
               "r0_sc": ["1.68", "1.66", "1.68", "1.74", "1.75", "1.76", "1.77", "1.78"],
               "theta_dot0_sc": ["3.83", "3.62", "3.63", "3.93", "4.04", "4.11", "4.17",
                                 "4.19"],
               "theta_ddot0_sc": ["-4.17", "-2.74", "-2.38", "-3.08", "-3.45", "-3.69",
                                  "-3.91", "-3.96"],
               "p_mc": ["4.44", "0", "-1.91", "-1.3", "-0.76", "-0.36", "0", "0.1"],
               "p_sc": ["-7.25", "-7.56", "-7.75", "-7.7", "-7.69", "-7.67", "-7.66", "-7.64"],
               "ell_p_sc_2_over_pi": ["1.21", "1.20", "1.22", "1.23", "1.24", "1.25", "1.25",
                                      "1.26"],
               "area_sc": ["1.73", "1.71", "1.74", "1.83", "1.84", "1.86", "1.87", "1.88"],
               "energy_mc": ["3.9", "2", "0.73", "0.08", "0.02", "0.004", "0", "0.0003"],
               "energy_sc": ["4.25", "2.4", "1.51", "1.58", "1.74", "1.89", "2.03", "2.06"],
               "force_over_4pi_mc": ["-3.52", "-2.52", "-1.52", "-0.52", "-0.27", "-0.12",
                                     "0", "0.03"],
               "force_over_4pi_sc": ["6.98", "4.56", "4", "5.36", "6.05", "6.52", "6.93",
                                     "7.04"]},
    "table4": {"cs": ["2.4", "2^(4/3)", "2.55"],
               "r01": ["0.46", "0.5", "0.512"], "r02": ["1.89", "1.9", "1.91"],
               "r03": ["0.4", "0.35", "0.34"], "r04": ["1.62", "1.63", "1.64"],
               "r05": ["0.93", "0.86", "0.84"], "r06": ["0.8", "0.86", "0.87"]},
}
CS_VALUES = {
    "table1": ["2.75", "2*sqrt(2)", "3"],
    "table2": ["-1", "0", "1", "2", "2.7", "2.75", "2*sqrt(2)", "3"],
    "table3": ["-1", "0", "1", "2", "2.25", "2.4", "2**(4/3)", "2.55"],
    "table4": ["2.4", "2**(4/3)", "2.55"],
}
QUICK = {"table1": ["3"], "table2": ["0", "3"], "table3": ["0"], "table4": ["2**(4/3)"]}
CS_LATEX = {"2*sqrt(2)": r"$2\sqrt{2}$", "2**(4/3)": r"$2^{4/3}$"}
MC_R0 = "1e-5"  # where the maximum-constriction numerics are taken

ROWS = {
    "table1": [("r01", r"$\medbullet$ $r^a_{01}$ (fold, min)"),
               ("r02", r"$\blacksquare$ $r^a_{02}$ (fold, max)"),
               ("r03", r"$\blacktriangle$ $r^a_{03}$ (S-bend fold or $\dot\Theta_0=0$)"),
               ("r04", r"$\bigstar$ $r^a_{04}$ (energy crossing)"),
               ("neck_closes_sphere", r"neck closes, branch from the sphere"),
               ("neck_closes_mc", r"neck closes, branch from $r_0\to0$")],
    "table2": [("mu", r"$\mu^a_{mc}$"), ("energy", r"$h^a_{B\,mc}$"),
               ("force_over_4pi", r"$\frac{1}{4\pi}f^a_{0\,mc}$")],
    "table3": [("r0_sc", r"$r^v_{0\,sc}$"), ("theta_dot0_sc", r"$\dot\Theta^v_{0\,sc}$"),
               ("theta_ddot0_sc", r"$\ddot\Theta^v_{0\,sc}$"), ("p_mc", r"$\mathrm{p}^v_{mc}$"),
               ("p_sc", r"$\mathrm{p}^v_{sc}$"),
               ("ell_p_sc_2_over_pi", r"$\frac{2}{\pi}\ell^v_{p\,sc}$"),
               ("area_sc", r"$a^v_{sc}$"), ("energy_mc", r"$h^v_{B\,mc}$"),
               ("energy_sc", r"$h^v_{B\,sc}$"),
               ("force_over_4pi_mc", r"$\frac{1}{4\pi}f^v_{0\,mc}$"),
               ("force_over_4pi_sc", r"$\frac{1}{4\pi}f^v_{0\,sc}$")],
    "table4": [("r01", r"$\medbullet$ $r^v_{01}$ (fold, min)"),
               ("r02", r"$\blacksquare$ $r^v_{02}$ (central self-contact)"),
               ("r03", r"$\blacktriangle$ $r^v_{03}$ (fold, max)"),
               ("r04", r"$\Diamondblack$ $r^v_{04}$ (small necks in self-contact)"),
               ("r05", r"$-$ $r^v_{05}$ (neck closes)"),
               ("r06", r"$\bigstar$ $r^v_{06}$ (energy crossing)")],
}
CAPTIONS = {
    "table1": "Fixed area: $r_0$ of folds, crossings and closing necks (computed).",
    "table2": "Fixed area, maximum constriction: closed form / numerics at $r_0=10^{-5}$.",
    "table3": "Fixed volume, maximum constriction (closed form / numerics at "
              "$r_0=10^{-5}$) and self-contact (computed).",
    "table4": "Fixed volume: $r_0$ of folds, self-contacts, closing necks and crossings "
              "(computed).",
}
# Why a cell can differ from the paper's print, or cannot be computed.
REASONS = {
    ("table1", "r03"): "the paper gives no criterion; ours: the maximum of r0 of the "
    "S-bend through which the second branch joins the curve to r0 -> 0 (c_s = 2.75), or, "
    "where the S-bend has unfolded (c_s = 3), dotTheta_0 = 0 on that curve (where its neck "
    "merges into the equatorial waist); the paper's 0.26 at c_s = 3 may mark the steep "
    "remnant of the S-bend (f0 drops by 4 between r0 = 0.262 and 0.272)",
    ("table1", "r04"): "where the smooth branches have pinched off (between the two "
    "closing-neck values of the column) the second branch is the family of limit shapes "
    "with a closed neck (numerics.branches.limit_shapes; its events refined at the working "
    "precision): r^a_04 is its energy crossing with the original sequence",
    ("table3", "theta_dot0_sc", "0"): "the paper's self-contact values at c_s = 0 fit no "
    "single r0 on the branch: dotTheta_0 = 3.62 would need r0 ~ 1.63, p = -7.56 r0 ~ 1.665, "
    "(2/pi) l_p = 1.20 r0 ~ 1.654 (measured with `solve` at r0 = 1.64..1.662), while r0_sc, "
    "a, h_B and f0 agree with ours; ours pass the residual checks (H, volume, the two "
    "force expressions) and z(l_p) = 0 to the working precision",
    ("table3", "theta_ddot0_sc", "2"): "the paper's c_s = 2 self-contact column (ddotTheta_0 "
    "= -3.08, a = 1.83, h_B = 1.58, f0/4pi = 5.36) matches our shapes at r0 ~ 1.741 "
    "(measured with `solve` at r0 = 1.70..1.7355), just past the contact we find at "
    "1.73559 (z(l_p) = 0 to the working precision): there the poles have crossed; the "
    "printed r0 = 1.74 is consistent with both",
    ("table4", "r04"): "on the family of limit shapes with a closed neck (past r^v_05; "
    "numerics.branches.limit_shapes, refined at the working precision): where the central "
    "pole reaches the equatorial plane and the two necks touch",
    ("table4", "r06"): "the energy crossing of the limit-shape family (past r^v_05; "
    "numerics.branches.limit_shapes, refined at the working precision) with the original "
    "sequence",
}


for _k in ("p_sc", "ell_p_sc_2_over_pi"):
    REASONS[("table3", _k, "0")] = REASONS[("table3", "theta_dot0_sc", "0")]
for _k in ("area_sc", "energy_sc", "force_over_4pi_sc"):
    REASONS[("table3", _k, "2")] = REASONS[("table3", "theta_ddot0_sc", "2")]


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


def cached_column(cache: pathlib.Path, table, cs_text, dps):
    """One column of a table: read from the cache, or computed and cached."""
    return _cached(cache, table, cs_text, dps, COLUMNS[table])


def _cached(cache: pathlib.Path, table, cs_text, dps, compute):
    name = f"{table}-{cs_text}-{dps}".replace("/", "_").replace("*", "x")
    key = cachelib.key("table column", {"table": table, "cs": cs_text, "dps": dps},
                       sources=(__file__, fd.__file__), length=16)
    path = cache / f"{name}-{key}.json"
    col = cachelib.read_json(path)
    if col is not None:
        return col
    col = compute(cs_text, dps)
    cache.mkdir(parents=True, exist_ok=True)
    cachelib.atomic_write(path, json.dumps(col, indent=1))
    return col


def _rounded(value: str | None, like: str) -> str:
    """Our value at the paper's printed number of decimals."""
    if value is None:
        return "--"
    decimals = len(like.split(".")[1]) if "." in like else 0
    text = f"{float(value):.{max(decimals, 2)}f}"
    # a value that rounds to zero is printed 0.00, not -0.00 (a closed form that vanishes,
    # e.g. p^v_mc at c_s = 2^(4/3), comes out as -7e-25 at the working precision)
    return text[1:] if text.startswith("-") and float(text) == 0 else text


def _latex(table, cols, full: bool) -> str:
    cs_list = list(cols)
    head = " & ".join(CS_LATEX.get(c, f"${c}$") for c in cs_list)
    lines = [r"\begin{tabular}{||l|" + "c|" * len(cs_list) + "|}", r"\hline\hline",
             rf"$c_s$ & {head} \\", r"\hline\hline"]
    for key, label in ROWS[table]:
        cells = []
        for c in cs_list:
            cell = cols[c].get(key, {"value": None})
            like = _paper_value(table, key, c) or "0.00"
            if cell["value"] is None:
                cells.append("--")
            elif full:
                cells.append(f"{cell['value']} [{cell['digits']:.0f}]")
            else:
                cells.append(_rounded(cell["value"], like))
        lines.append(f"{label} & " + " & ".join(cells) + r" \\ \hline")
    lines.append(r"\hline\end{tabular}")
    what = "every computed digit [correct-digit estimate]" if full else "the paper's rounding"
    return ("% generated by python -m derivations.tables -- do not edit\n"
            f"% {CAPTIONS[table]} ({what})\n" + "\n".join(lines) + "\n")


def _paper_value(table, key, cs_text):
    paper = PAPER[table]
    names = {"2*sqrt(2)": "2 sqrt2", "2**(4/3)": "2^(4/3)"}
    name = names.get(cs_text, cs_text)
    if key not in paper or name not in paper["cs"]:
        return None
    return paper[key][paper["cs"].index(name)]


def agreement(ours: float, printed: str) -> str:
    """How our value meets a printed one: "agrees" (rounds to it), "agrees truncated"
    (the print cut the digits off instead of rounding), "one unit" (within one unit of
    its last printed digit) or "DIFFERS".  A 0 printed without decimals means
    "vanishes" (checked to 5e-3)."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    unit = 10.0 ** (-decimals)
    value = float(printed)
    if printed.lstrip("-") == "0":
        return "agrees" if abs(ours) < 5e-3 else "DIFFERS"
    diff = abs(ours - value)
    if diff <= 0.5 * unit * (1 + 1e-9):
        return "agrees"
    if math.trunc(ours / unit * (1 + 1e-12)) == round(value / unit):
        return "agrees truncated"
    if diff <= 1.5 * unit:
        return "one unit"
    return "DIFFERS"


def compare(tables: dict) -> list[dict]:
    rows = []
    for table, cols in tables.items():
        for key, _label in ROWS[table]:
            for c, col in cols.items():
                cell = col.get(key)
                if cell is None:
                    continue
                printed = _paper_value(table, key, c)
                ours = cell["value"]
                row = {"table": table, "row": key, "cs": c, "ours": ours, "paper": printed,
                       "note": cell.get("note", "")}
                if printed is None:
                    row["status"] = "ours only"
                elif ours is None:
                    row["status"] = "not computed"
                else:
                    row["status"] = agreement(float(ours), printed)
                    row["difference"] = f"{float(ours) - float(printed):+.3g}"
                reason = REASONS.get((table, key, c)) or REASONS.get((table, key))
                if reason and row["status"] not in ("agrees", "agrees truncated"):
                    row["why"] = reason
                elif row["status"] in ("DIFFERS", "one unit"):
                    row["why"] = ("within one unit of the printed last digit" if
                                  row["status"] == "one unit" else "not explained yet")
                rows.append(row)
    return rows


def _comparison_md(rows) -> str:
    lines = ["# Tables I-IV: computed cells against the paper's printed values", "",
             PAPER_NOTE, "",
             "| table | row | c_s | ours | paper | status | why |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        ours = r["ours"] if r["ours"] is not None else "--"
        # a cell's own note repeats the reason for cells that are not computed
        note = "" if r["status"] == "not computed" and r.get("why") else r["note"]
        why = "; ".join(t for t in (r.get("why", ""), note) if t)
        lines.append(f"| {r['table']} | {r['row']} | {r['cs']} | {ours} | {r['paper'] or '--'} "
                     f"| {r['status']} | {why} |")
    return "\n".join(lines) + "\n"


def _comparison_tex(rows) -> str:
    def esc(t):
        return (t or "--").replace("_", r"\_").replace("^", r"\^{}").replace("->", "$\\to$")

    lines = ["% generated by python -m derivations.tables -- do not edit",
             r"\begin{longtable}{llllll}", r"table & row & $c_s$ & ours & paper & status \\",
             r"\hline"]
    for r in rows:
        ours = r["ours"][:12] if r["ours"] else "--"
        lines.append(f"{esc(r['table'])} & {esc(r['row'])} & {esc(r['cs'])} & {esc(ours)} & "
                     f"{esc(r['paper'])} & {esc(r['status'])} \\\\")
    lines.append(r"\end{longtable}")
    return "\n".join(lines) + "\n"


CHECK_EXTRA = 10  # digits the checking refinement runs above --dps


def agreement_digits(a: str, b: str, cap: float) -> float:
    """Digits to which a printed value ``a`` agrees with a more precise ``b``: ``cap`` when
    ``a`` is ``b`` correctly rounded to as many significant digits as ``a`` shows, else
    -log10 |a - b| / max(1, |b|), at most cap."""
    ctx = mpmath.MPContext()
    ctx.dps = int(cap) + 30
    x, y = ctx.mpf(a), ctx.mpf(b)
    shown = len(a.lstrip("+-").split("e")[0].replace(".", "").lstrip("0")) or 1
    if x == y or x == ctx.mpf(ctx.nstr(y, shown)):
        return float(cap)
    return round(min(float(cap), max(0.0, float(-ctx.log10(abs(x - y) / max(1, abs(y)))))),
                 1)


def checked_column(col: dict, ref: dict, dps: int) -> dict:
    """``col`` with each cell's digits capped by its agreement with ``ref`` (the same
    column at a higher precision)."""
    out = {}
    for key, cell in col.items():
        other = ref.get(key) if isinstance(cell, dict) else None
        if not isinstance(cell, dict) or other is None or cell.get("value") is None \
                or other.get("value") is None:
            out[key] = cell
            continue
        agree = agreement_digits(cell["value"], other["value"], dps)
        out[key] = dict(cell, digits_claimed=cell["digits"], digits_checked=agree,
                        digits=min(float(cell["digits"]), agree))
    return out


def _column_unit(table, cs_text, dps, tables_cache, root):
    """Unit: one column into the tables' cache (every cache under ``root``, set in the
    unit: it may run in a worker process started before this run)."""
    os.environ[CACHE_ENV] = str(root)
    return _cached(pathlib.Path(tables_cache), table, cs_text, dps, COLUMNS[table])


def _trace_unit(constraint, cs_text, root):
    """Unit: the double-precision trace a column reads (its runs into the run cache)."""
    os.environ[CACHE_ENV] = str(root)
    fd.trace(constraint, cs_float(cs_text), cache_dir=root)


def compute_columns(chosen, quick, dps, check, cache, workers=1, scheduler=None) -> dict:
    """{table: {cs_text: column}} (checked when ``check``), on ``workers`` processes."""
    root = pathlib.Path(os.environ.get(CACHE_ENV) or DEFAULT_CACHE).resolve()
    cache = pathlib.Path(cache).resolve()
    units, traced = [], set()
    for table in chosen:
        for cs_text in (QUICK if quick else CS_VALUES)[table]:
            pre = ()
            if table in TRACED:
                name = f"trace {TRACED[table]} {cs_text}"
                if name not in traced:
                    traced.add(name)
                    units.append(par.Unit(name, _trace_unit, (TRACED[table], cs_text, root),
                                          cost=60))
                pre = (name,)
            cost = SECONDS_PER_COLUMN.get(table, 10) * (dps / DEFAULT_DPS)
            units.append(par.Unit(f"{table} {cs_text} {dps}", _column_unit,
                                  (table, cs_text, dps, str(cache), root), needs=pre,
                                  cost=cost))
            if check:
                units.append(par.Unit(f"{table} {cs_text} {dps + CHECK_EXTRA}", _column_unit,
                                      (table, cs_text, dps + CHECK_EXTRA, str(cache), root),
                                      needs=(f"{table} {cs_text} {dps}",), cost=cost * 1.5))

    def done(outcome, finished, total):
        sys.stderr.write(f"[{finished}/{total}] {outcome.name}: {outcome.status}"
                         f"{' ' + outcome.error if outcome.error else ''} "
                         f"({outcome.seconds:.0f} s)\n")
        sys.stderr.flush()

    results = par.run(units, workers=workers, scheduler=scheduler, on_done=done)
    failed = [o for o in results.values() if not o.ok]
    if failed:
        raise RuntimeError(f"{len(failed)} unit(s) failed, first: {failed[0].name}: "
                           f"{failed[0].error}")
    tables = {}
    for table in chosen:
        cols = {}
        for cs_text in (QUICK if quick else CS_VALUES)[table]:
            col = results[f"{table} {cs_text} {dps}"].value
            if check:
                col = checked_column(col, results[f"{table} {cs_text} "
                                                  f"{dps + CHECK_EXTRA}"].value, dps)
            cols[cs_text] = col
        tables[table] = cols
    return tables


# seconds a column takes at dps 15 on this machine (ordering work, not a promise)
SECONDS_PER_COLUMN = {"table1": 35, "table2": 3, "table3": 8, "table4": 45}


def main(argv=None) -> int:
    ap = OneLineParser(description="Compute the paper's Tables I-IV and compare "
                                 "them with its printed values.")
    ap.add_argument("--out", required=True, type=_dir, help="directory to write into")
    ap.add_argument("--dps", type=int, default=DEFAULT_DPS, help="digits of the refined cells (15)")
    ap.add_argument("--quick", action="store_true",
                    help="one or two c_s columns per table (a few minutes)")
    ap.add_argument("--only", nargs="+", choices=sorted(COLUMNS), help="only these tables")
    ap.add_argument("--cache", type=_dir, help="cache directory (default "
                    "$RINGVESICLE_CACHE or ./.ringvesicle-cache)/tables")
    ap.add_argument("--check", action=argparse.BooleanOptionalAction, default=None,
                    help=f"compute every column again at dps + {CHECK_EXTRA} and claim for "
                    "each cell only the digits the two agree to (default: on above dps "
                    f"{DEFAULT_DPS})")
    ap.add_argument("--workers", type=workers, default=1,
                    help="compute the columns on N Dask worker processes (default 1: here)")
    ap.add_argument("--scheduler", metavar="ADDRESS",
                    help="compute the columns on an existing Dask cluster")
    ns = ap.parse_args(argv)
    if not 15 <= ns.dps <= 60:
        sys.stderr.write(f"error: argument --dps: expected 15..60, got {ns.dps}\n")
        return 2

    if not make_dir(ns.out):
        return 2

    cache = ns.cache or pathlib.Path(os.environ.get(CACHE_ENV) or DEFAULT_CACHE) / "tables"
    chosen = ns.only or sorted(COLUMNS)
    check = ns.dps > DEFAULT_DPS if ns.check is None else ns.check
    t_start = time.perf_counter()
    try:
        tables = compute_columns(chosen, ns.quick, ns.dps, check, cache, ns.workers,
                                 ns.scheduler)
    except KeyboardInterrupt:
        sys.stderr.write("interrupted: finished columns are cached; run again to resume\n")
        return 130
    except par.ParallelError as exc:  # an unreachable --scheduler: a bad argument
        sys.stderr.write(f"error: argument --scheduler: {exc}\n")
        return 2
    except (RuntimeError, OSError) as exc:
        sys.stderr.write(f"error: {exc}\n")
        return 1
    for table in chosen:
        cols = tables[table]
        write(ns.out / f"{table}.tex", _latex(table, cols, full=False))
        write(ns.out / f"{table}_full.tex", _latex(table, cols, full=True))
    rows = compare(tables)
    write(ns.out / "comparison.md", _comparison_md(rows))
    write(ns.out / "comparison.tex", _comparison_tex(rows))
    write(ns.out / "tables.json", json.dumps(tables, indent=1))
    counts = {k: sum(r["status"] == k for r in rows) for k in (
        "agrees", "agrees truncated", "one unit", "DIFFERS", "not computed", "ours only")}
    print(f"{len(rows)} cells: " + ", ".join(f"{v} {k}" for k, v in counts.items()) +
          f"; {time.perf_counter() - t_start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
