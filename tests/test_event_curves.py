"""Event curves in (c_s, r0): energy crossings and central self-contacts continued in c_s
(numerics/branches/event_curves.py; docs/event_curves.md)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from numerics import backends as bk
from numerics import problem as pb
from numerics import shooting as sh
from numerics.branches import event_curves as ec
from numerics.branches import fold_curves as fc
from numerics.branches import refine as rf
from numerics.branches.store import shared_runs
from numerics.branches.trace import trace_branches


def _trace(cs, cache):
    return trace_branches("area", cs, refine=False, runs_cache=shared_runs("area", cs, cache))


def _at(curve, cs):
    """r0 of a curve at cs (linear between its points; they are ~0.01 apart)."""
    order = np.argsort(curve.cs)
    return float(np.interp(cs, np.array(curve.cs)[order], np.array(curve.r0)[order]))


def test_crossing_curves_meet_the_crossings_traced_at_another_cs(shared_cache):
    """Fixed area: the two energy crossings at c_s = 2.75, continued to 2.8, arrive where
    the trace at c_s = 2.8 -- another run of the whole curve, its crossings refined
    independently (secant in r0 on working-precision solves at fixed c_s) -- puts them:
    within the interpolation between the curve's points, and the event solved at exactly
    c_s = 2.8 from the curve's last state to 1e-9.  Along the curve the two energies agree
    to 1e-11."""
    bs = _trace(2.75, shared_cache)
    starts = ec.starts_of(bs)
    assert [k for k, _r, _s in starts] == ["crossing", "crossing"]
    other = _trace(2.8, shared_cache)
    assert len(other.crossings) == 2
    for (kind, r0, shapes), c_other in zip(starts, sorted(other.crossings,
                                                          key=lambda c: c["r0"])):
        curve = ec.follow_event("area", kind, 2.75, r0, shapes, 1.0, cs_min=2.7,
                                cs_max=2.8 + 1e-9)
        assert curve.end_kind == "range" and max(curve.residual) < 1e-11
        want = rf.refine_crossing("area", 2.8, 15, other.all_points, c_other)
        assert want["refined"], want
        r_want = float(want["r0"])
        # the event at exactly c_s = 2.8 from the curve's last point
        tr = curve.final
        r_at, _shapes, _h, res = tr.solve_event(2.8, _at(curve, 2.8), tr.shapes, 1e-6)
        assert abs(r_at - r_want) < 1e-9, (r_at, r_want)
        assert abs(_at(curve, 2.8) - r_want) < 1e-3


def test_event_tracker_checks_its_kind():
    with pytest.raises(ValueError, match="kind"):
        ec.EventTracker("area", "kiss", 2.75, 0.5, [], 1.0)


def test_events_command_bad_range_is_one_line():
    bad = subprocess.run([sys.executable, "-m", "numerics.cli", "events", "--constraint",
                          "area", "--cs", "2.75", "--cs-from", "2.8"], capture_output=True,
                         text=True)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1, bad.stderr
    assert "cs-from" in bad.stderr


@pytest.fixture(scope="module")
def area_events(shared_cache):
    bs = _trace(2.75, shared_cache)
    return ec.event_curves_from("area", 2.75, bs, 2.2, 3.3)


@pytest.mark.slow  # 60 s
def test_where_the_crossing_curves_end(area_events, shared_cache):
    """Fixed area from c_s = 2.75 over [2.2, 3.3]: the two crossings merge at a turn
    (c_s = 2.578245029643: below it the isola's energy is above the sphere's curve at
    every r0), the lower one runs along a fold into the cusp where the S-bend's folds
    merge, the upper one ends where a neck closes.  Each end checked by something else:

    * the merge against the same construction at 25 digits (working-precision solves,
      successive parabolas in r0, the secant in c_s): 1e-11;
    * the cusp: the event function with the shape at its fold, D(c_s), has no zero before
      the fold vanishes, and falls like the square of the distance to the cusp (a fitted
      slope); the cusp's c_s agrees with the working-precision refinement of
      ``turning`` (printed in docs/branches.md: 2.82741198132499254490889073127) to
      1e-11;
    * the neck: the walk stops at a neck radius below 1e-6."""
    kinds = sorted(c.end_kind for c in area_events)
    assert kinds == ["fold", "neck", "turn", "turn"], [c.end for c in area_events]
    meets = ec.meetings(area_events)
    merge = next(m for m in meets if m["kind"] == "crossings merge")
    assert merge["refined"] and len(merge["curves"]) == 2 and merge["digits"] >= 10
    assert abs(merge["cs"] - 2.578245029643) < 1e-10
    # the merge at 25 digits
    turn = next(c for c in area_events if c.end_kind == "turn")
    cs_wp, _r_wp = ec.refine_merge_at(turn.final, merge, 25)
    assert abs(merge["cs"] - float(cs_wp)) < 1e-11, (merge["cs"], cs_wp)
    # the cusp
    cusp = next(m for m in meets if m["kind"] == "crossing ends at a cusp of the fold curve")
    assert abs(cusp["cs"] - 2.82741198132499254490889073127) < 1e-11, cusp
    fold_end = next(c for c in area_events if c.end_kind == "fold")
    tr = fold_end.final
    k = "ab".index(fold_end.meets_fold["shape"])
    a, b = tr.shapes[k], tr.shapes[1 - k]
    gaps, values = [], []
    for gap in (8e-4, 4e-4, 2e-4, 1e-4):
        cs = cusp["cs"] - gap
        point = type("P", (), {"x": a.x, "r0": tr.r0, "layout": a.layout})()
        f = fc.locate_fold("area", cs, point)
        h_a = sh.ShootingSystem(bk.FloatBackend(), "area", cs, f.r0, f.layout).evaluate(
            f.x).totals[pb.I_E]
        _b, ev, _J = ec._solve("area", cs, f.r0, b)
        gaps.append(gap)
        values.append(h_a - ev.totals[pb.I_E])
    assert all(v > 0 for v in values) or all(v < 0 for v in values), values
    slope = np.polyfit(np.log(gaps), np.log(np.abs(values)), 1)[0]
    assert 1.8 < slope < 2.2, slope
    neck_end = next(c for c in area_events if c.end_kind == "neck")
    assert float(neck_end.end.split("neck radius ")[1].rstrip(")")) < 1e-6


@pytest.mark.slow  # 60 s
def test_events_command_json_and_plot(tmp_path):
    png = tmp_path / "events.png"
    run = subprocess.run([sys.executable, "-m", "numerics.cli", "events", "--constraint",
                          "area", "--cs", "2.75", "--cs-from", "2.2", "--cs-to", "3.3",
                          "--json", "--plot", str(png)], capture_output=True, text=True,
                         timeout=900)
    assert run.returncode == 0, run.stderr[-2000:]
    data = json.loads(run.stdout)
    assert png.stat().st_size > 10_000
    assert [m["kind"] for m in data["meetings"]] == [
        "crossings merge", "crossing ends at a cusp of the fold curve",
        "crossing ends where a neck closes"]


def test_closing_necks_are_one_curve_that_turns(shared_cache):
    """Fixed area: the two closing necks of c_s = 3 (the kissing points of its limit-shape
    family, r0 = 0.928 and 0.781) continued to c_s = 3.05 land where the trace at 3.05 --
    another run of the whole construction (smooth branches, their closing necks, the
    family traced from them, its kissing points refined) -- puts them, to 1e-10; towards
    smaller c_s they are one curve, which turns where the two merge: c_s* refined from
    either side (the extremal kissing function's zero) to the same 1e-10, and below c_s*
    no smooth branch of the family closes its neck."""
    from numerics import branches

    here = ec.closing_neck_starts(branches.traced_json("area", 3.0, refine=False,
                                                       cache_dir=shared_cache))
    there = ec.closing_neck_starts(branches.traced_json("area", 3.05, refine=False,
                                                        cache_dir=shared_cache))
    assert [k for k, _r, _s in here] == ["closing_neck"] * 2 and len(there) == 2
    want = sorted(r for _k, r, _s in there)
    merges = []
    for (kind, r0, shapes), r_want in zip(sorted(here, key=lambda s: s[1]), want):
        up = ec.follow_event("area", kind, 3.0, r0, shapes, 1.0, cs_min=2.9, cs_max=3.05)
        tr = up.final
        r_at, _s, _h, res = tr.solve_event(3.05, tr.r0, tr.shapes, 1e-6)
        assert abs(r_at - r_want) < 1e-10 and res < 1e-10, (r_at, r_want)
        down = ec.follow_event("area", kind, 3.0, r0, shapes, -1.0, cs_min=2.5, cs_max=3.1)
        assert down.end_kind == "turn", down.end
        merges.append(ec.refine_merge(down.final))
    assert abs(merges[0]["cs"] - merges[1]["cs"]) < 1e-10
    assert abs(merges[0]["r0"] - merges[1]["r0"]) < 1e-5  # r0 at a double root: sqrt
    assert 2.9654 < merges[0]["cs"] < 2.9655


def test_events_command_closing_necks_json(shared_cache, tmp_path, monkeypatch):
    """``events --closing-necks --json``: the two closing necks of c_s = 3 as curves, and
    their merge refined (double precision) inside the range."""
    from numerics import cli

    monkeypatch.setenv("RINGVESICLE_CACHE", str(shared_cache))
    out = tmp_path / "out.json"
    with open(out, "w") as fh:
        monkeypatch.setattr(sys, "stdout", fh)
        rc = cli.main(["events", "--constraint", "area", "--cs", "3", "--cs-from", "2.95",
                       "--cs-to", "3.02", "--closing-necks", "--json"])
    assert rc == 0
    data = json.loads(out.read_text())
    kinds = [c["kind"] for c in data["curves"]]
    assert kinds.count("closing_neck") == 4
    merge = [m for m in data["meetings"] if m["kind"] == "closing_necks merge"]
    assert len(merge) == 1 and merge[0]["refined"] and 2.9654 < merge[0]["cs"] < 2.9655


@pytest.fixture(scope="module")
def phase_curves(shared_cache):
    """The event curves of ``phase --events`` over the columns c_s = 2.95, 3.0, 3.05."""
    from numerics.branches import phase

    return phase._event_curves("area", [2.95, 3.0, 3.05], 2.95, 3.05, shared_cache, None)


def test_the_phase_map_continues_the_closing_necks(phase_curves):
    """``phase --events``: the closing necks are among the map's event curves.  Over the
    columns c_s = 2.95, 3.0, 3.05 the two closing necks start at 3.0 (none at 2.95, below
    the turn), each is followed both ways, and at 3.05 both lie on the curves already
    found (not started again): four pieces, whose two downward ones end at the turn, the
    merge at c_s* = 2.96546 (as ``events --closing-necks`` has it)."""
    curves = phase_curves
    necks = [c for c in curves if c.kind == "closing_neck"]
    assert len(necks) == 4, [(c.kind, c.cs[:1]) for c in curves]
    assert sorted(c.end_kind for c in necks).count("turn") == 2
    merge = [m for m in ec.meetings(curves) if m["kind"] == "closing_necks merge"]
    assert len(merge) == 1 and 2.9654 < merge[0]["cs"] < 2.9655, merge


def test_a_crossing_ends_on_the_closing_neck_where_the_energies_meet(phase_curves):
    """The crossing from c_s = 2.95 ends where its shape a closes its neck; the meeting
    with the closing-neck curve is located (``refine_neck_meeting``: the zero of
    h_B(limit shape) - h_B(shape b) along the closing neck) at c_s = 2.96739508204.
    Witness, knowing nothing of the limit shapes or of D: the crossing walk's own last
    points, whose neck radius rho falls from 1e-5 to 7e-9 as they approach, fitted as
    c_s = c* - rho (a + b ln(1/rho) + c rho ln^2(1/rho)) (and r0 likewise) put the end at
    the refined point to 1e-8 (measured 2e-10 in c_s, 1e-10 in r0); the walk's last
    point, 3e-7 short of it, is what the meeting was before (4 digits claimed).  At the
    working precision the same point: 2.96739508204060186708536 (dps 20 and 30 agree)."""
    from numerics.branches.points import point_quantities

    meets = ec.meetings(phase_curves)
    assert not [m for m in meets if m["kind"].startswith("crossing curves cross")]
    m = next(m for m in meets if m["kind"] == "crossing ends where a neck closes")
    assert m.get("refined") and m["digits"] >= 10, m
    assert 2.96739 < m["cs"] < 2.96740 and 0.83855 < m["r0"] < 0.83856
    crossing = phase_curves[m["curves"][0]]
    closing = phase_curves[m["curves"][1]]
    assert crossing.kind == "crossing" and closing.kind == "closing_neck"
    k = crossing.final.neck_shape
    rows = []
    for cs, r0, shapes in list(zip(crossing.cs, crossing.r0, crossing.shapes))[-7:]:
        q = point_quantities("area", cs, r0, shapes[k].x, shapes[k].layout)
        rows.append((cs, r0, q["neck_radius"]))
    rows = np.array(rows)
    rho = rows[:, 2]
    assert rho[-1] < 1e-7 and rho[0] > 1e-6
    L = np.log(1 / rho)
    A = np.column_stack([np.ones_like(rho), -rho, -rho * L, -(rho * L) ** 2])
    cs_fit = np.linalg.lstsq(A, rows[:, 0], rcond=None)[0][0]
    r0_fit = np.linalg.lstsq(A, rows[:, 1], rcond=None)[0][0]
    assert abs(cs_fit - m["cs"]) < 1e-8 and abs(r0_fit - m["r0"]) < 1e-8, (cs_fit, r0_fit, m)
    assert abs(crossing.cs[-1] - m["cs"]) > 1e-7  # the walk's end alone: not as close
    # without the closing-neck curves, the limit shape started from the closing shape
    # itself (``limit_shapes.start_at_closure``): the same point from another start
    alone = next(a for a in ec.meetings([crossing]) if a["kind"] == m["kind"])
    assert alone.get("refined") and alone["curves"] == [0]
    assert abs(alone["cs"] - m["cs"]) < 1e-11 and abs(alone["r0"] - m["r0"]) < 1e-10
    # at the working precision (Newton in (c_s, r0) on the kissing function and the
    # energy difference, working-precision solves): dps 20 and 30 agree past 20 digits
    # (measured 24), and the double point is within its 12 claimed digits (3e-13)
    c20, r20 = ec.refine_neck_meeting_at(crossing, 20)
    c30, r30 = ec.refine_neck_meeting_at(crossing, 30)
    assert abs(c20 - c30) < 1e-20 and abs(r20 - r30) < 1e-20, (c20, c30)
    assert abs(float(c30) - m["cs"]) < 2e-12 and abs(float(r30) - m["r0"]) < 2e-12


def test_crossing_curves_that_cross_are_reported():
    """Two crossing curves that cross away from their ends: a triple point where their
    h_B agree there (three pieces of one energy), else two independent pairs; curves
    that only share an end (one crossing followed both ways from its start) do not
    count."""
    def curve(cs, r0, energy):
        c = ec.EventCurve("crossing", "area")
        c.cs, c.r0, c.energy = list(cs), list(r0), list(energy)
        return c

    a = curve([2.0, 2.1, 2.2], [0.5, 0.6, 0.7], [1.0, 1.1, 1.2])
    b = curve([2.0, 2.1, 2.2], [0.7, 0.6, 0.5], [1.0, 1.1, 1.2])
    (m,) = ec.curve_crossings([a, b])
    assert m["kind"] == "crossing curves cross (triple point)" and m["curves"] == [0, 1]
    assert abs(m["cs"] - 2.1) < 1e-12 and abs(m["r0"] - 0.6) < 1e-12
    c = curve([2.0, 2.1, 2.2], [0.7, 0.6, 0.5], [3.0, 3.1, 3.2])
    (m,) = ec.curve_crossings([a, c])
    assert m["kind"] == "crossing curves cross (independent pairs)"
    down = curve([2.0, 1.9], [0.5, 0.45], [1.0, 0.9])  # a's start, the other way
    assert ec.curve_crossings([a, down]) == []
    neck = ec.EventCurve("closing_neck", "area")  # not a crossing curve
    neck.cs, neck.r0, neck.energy = [2.0, 2.2], [0.7, 0.5], [1.0, 1.2]
    assert ec.curve_crossings([a, neck]) == []


def test_piece_crossings_of_found_curves():
    """``piece_crossings`` on synthetic pieces: h_B = r0 on an isola piece against h_B =
    0.5 on a traced piece crosses once, at r0 = 0.5 (the Hermite interpolant is exact on
    straight lines: slopes f0 / (8 pi)); two traced pieces are the trace's business (not
    reported); the shapes are the nearest points' states."""
    import math

    from numerics.branches import named
    from numerics.branches.points import BranchPoint

    layout = sh.Layout((0.8, 1.6), 0.01)

    def piece(name, curve, energy, slope):
        pts = [BranchPoint(r, [r] * 13, layout, {"energy": energy(r),
                                                  "force": 8 * math.pi * slope})
               for r in np.linspace(0.2, 0.9, 15)]
        return named.Piece(name, curve, pts)

    flat = piece("sphere:0", "sphere", lambda r: 0.5, 0.0)
    rising = piece("isola:0:0", "isola:0", lambda r: r, 1.0)
    also_flat = piece("neck:0", "neck", lambda r: 0.4 + 0.0 * r, 0.0)
    found = ec.piece_crossings([flat, also_flat, rising])
    assert [(k, names) for k, _r, _s, names in found] == [
        ("crossing", ("sphere:0", "isola:0:0")), ("crossing", ("neck:0", "isola:0:0"))]
    (_k, r_a, shapes, _n), (_k2, r_b, _s2, _n2) = found
    assert abs(r_a - 0.5) < 1e-12 and abs(r_b - 0.4) < 1e-12
    assert shapes[0][0][0] == pytest.approx(0.5, abs=0.03)  # the nearest point's x
    assert ec.piece_crossings([flat, also_flat]) == []
    # a piece that retraces sphere:0's shapes (the same points under another name)
    retraced = named.Piece("neck:1", "neck", list(flat.points))
    again = ec.piece_crossings([flat, retraced, rising])
    assert [names for _k, _r, _s, names in again] == [("sphere:0", "isola:0:0")]


@pytest.mark.slow  # 2.5 min: the deflation search at 8 r0, then four walks
def test_the_isola_crossings_merge_where_the_curve_from_above_turns(shared_cache):
    """Fixed area, c_s = 2.6: the isola (found by the deflation search) crosses the
    sphere's curve twice (isola:0:0 with sphere:0); continued down in c_s the two
    crossings merge at c_s = 2.578245029643 -- the turn the crossing curves continued
    from c_s = 2.75 reach (test_where_the_crossing_curves_end; there the isola has
    joined the sphere's curve: another start, other pieces) -- to 1e-9; along the
    curves the two energies agree to 1e-12."""
    from numerics.branches import named

    data = named.event_map("area", 2.6, cs_min=2.5, cs_max=2.62, cache_dir=shared_cache,
                           isolas=True)
    found = [e for e in data["events"] if "pieces" in e]
    assert [e["pieces"] for e in found] == [["sphere:0", "isola:0:0"]] * 2, found
    iso = [c for c in data["curves"] if c["cs"] and c["cs"][0] == 2.6 and
           any(abs(c["r0"][0] - e["r0"]) < 5e-3 for e in found)]
    assert len(iso) >= 4
    assert all(max(c["residual"]) < 1e-12 for c in iso)
    merges = [m for m in data["meetings"] if m["kind"] == "crossings merge"]
    assert merges and all(abs(m["cs"] - 2.578245029643) < 1e-9 for m in merges), merges
