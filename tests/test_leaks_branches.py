"""The leak check (``tests/leaks.py``) over the branch studies and the tables: every
refined fold, event, crossing, contact and limit-shape event, and a table's cells, moves
with c_s perturbed at 10^-18 relative -- below the resolution of c_s's double view, so the
double-precision traces are the same and only a path that keeps every digit of c_s to
the working precision can move.  (0.7.0 passed c_s through float() here: every one of
these outputs stood still.)"""

import pytest
from leaks import check_moves

from derivations import tables
from numerics import branches
from numerics.branches import limit_shapes as ls
from numerics.branches import refine as rf

DPS = 24  # perturbations at 10^-18: below the double view, above the last digit
E = DPS - 6


def _r0_and(q, keys=("energy", "theta_dot0")):
    return {"r0": q["r0"], **{k: q[k] for k in keys if k in q}}


def test_traced_json_refinements_see_every_digit_of_cs(tmp_path):
    """Fixed volume, c_s = 0.1: the refined theta_dot0 = 0 and the poles' self-contact of
    ``branches.traced_json`` (the command's path: input check, cache key, trace,
    refinement); the three solves share the double-precision runs (one double view)."""
    def refined(cs):
        d = branches.traced_json("volume", cs, dps=DPS, refine=True, cache_dir=tmp_path)
        out = {}
        for e in d["events"]:
            if e.get("refined"):
                key = e["kind"] + (":" + e["where"] if "where" in e else "")
                keys = ("energy",) if e["kind"] == "theta_dot0_zero" else ("energy", "theta_dot0")
                out.update({f"{key}:{k}": v for k, v in _r0_and(e, keys).items()})
        return out

    got = refined("0.1")
    assert {"theta_dot0_zero:r0", "self_contact:poles:r0"} <= set(got), sorted(got)
    check_moves(refined, {"cs": "0.1"}, "cs", sorted(got), DPS, e=E)


@pytest.fixture(scope="module")
def area3(shared_trace):
    return shared_trace("area", "3")


def test_refined_fold_sees_every_digit_of_cs(area3):
    fold = next(f for f in area3.folds if f["kind"] == "minimum of r0")  # 9 s at dps 24

    def refined(cs):
        return _r0_and(rf.refine_fold("area", cs, DPS, area3.all_points, fold["index"]))

    check_moves(refined, {"cs": "3"}, "cs", ("r0", "energy", "theta_dot0"), DPS, e=E)


def test_refined_theta_dot0_zero_sees_every_digit_of_cs(area3):
    ev = next(e for e in area3.events if e["kind"] == "theta_dot0_zero")

    def refined(cs):
        return _r0_and(rf.refine_event("area", cs, DPS, area3.all_points, ev["index"],
                                       "theta_dot0_zero"))

    check_moves(refined, {"cs": "3"}, "cs", ("r0", "energy"), DPS, e=E)


def test_limit_shape_events_see_every_digit_of_cs(tmp_path):
    """The kissing ends of the fixed-area c_s = 3 family: ``limit_shapes.families`` reads
    c_s from the trace's JSON (its text, every digit), the refinement solves at it."""
    tr = branches.traced_json("area", "3", refine=False, cache_dir=tmp_path)

    def refined(cs):
        t = dict(tr, cs=cs)
        fam = ls.families(t)[0]
        ev = next(e for e in ls.family_events(fam, t) if e["kind"] == "kissing")
        return _r0_and(ls.refine_family_event(fam, ev, t, DPS), ("energy", "sphere_radius"))

    check_moves(refined, {"cs": "3"}, "cs", ("r0", "energy", "sphere_radius"), DPS, e=E)


@pytest.fixture(scope="module")
def volume243():
    return branches.trace_branches("volume", "2^(4/3)", refine=False)


@pytest.mark.slow  # 33 s
def test_central_contact_and_crossing_see_every_digit_of_an_expression_cs(volume243):
    """Fixed volume, c_s = 2^(4/3) given as the expression: the central self-contact
    r^v_02 and the energy crossing, refined at the working precision, move with c_s
    perturbed as (2^(4/3))*(1 + k 1e-18)."""
    bs = volume243
    ev = next(e for e in bs.events
              if e["kind"] == "self_contact" and e.get("where") == "central region")

    def contact(cs):
        return _r0_and(rf.refine_contact("volume", cs, DPS, bs.all_points, ev["index"]))

    check_moves(contact, {"cs": "2^(4/3)"}, "cs", ("r0", "energy"), DPS, e=E)

    def crossing(cs):
        return _r0_and(rf.refine_crossing("volume", cs, DPS, bs.all_points, bs.crossings[0]))

    check_moves(crossing, {"cs": "2^(4/3)"}, "cs", ("r0", "energy"), DPS, e=E)


def test_table_cells_see_every_digit_of_cs():
    """Table II's column (the maximum-constriction closed forms and the numerics at
    r0 = MC_R0): every cell and the numeric check move with c_s."""
    def cells(cs):
        col = tables.column_table2(cs, DPS)
        return {**{k: col[k]["value"] for k in ("mu", "energy", "force_over_4pi")},
                **{f"numeric {k}": col[k]["numeric"] for k in ("mu", "energy")}}

    check_moves(cells, {"cs": "0.5"}, "cs", ("mu", "energy", "force_over_4pi",
                                             "numeric mu", "numeric energy"), DPS, e=E)
