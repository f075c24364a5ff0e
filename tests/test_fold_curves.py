"""Fold curves in (c_s, r0): the folds of the traced curves continued in c_s by the
minimally extended system (numerics/branches/fold_curves.py; docs/branches.md)."""

import json
import math
import subprocess
import sys
import types

import numpy as np
import pytest

from numerics import branches
from numerics.branches import fold_curves as fc
from numerics.branches import refine
from numerics.branches.trace import came_back

ROOT = str(__import__("pathlib").Path(__file__).resolve().parents[1])


@pytest.fixture(scope="module")
def area_map(shared_cache):
    return branches.fold_map("area", 3, cs_min=2.0, cs_max=3.5, cache_dir=shared_cache)


def _near(curves, cs, r0_guess):
    """The fold-curve point nearest to (cs, r0_guess)."""
    best = None
    for c in curves:
        for p in c.points:
            d = abs(p.cs - cs) + abs(p.r0 - r0_guess)
            if best is None or d < best[0]:
                best = (d, p)
    return best[1]


def test_a_located_fold_is_the_refined_fold(shared_trace):
    """The double-precision fold of the extended system (F = 0, g = 0) against the fold
    refined at 15 digits by parabolic interpolation of r0 (an independent method)."""
    bs = shared_trace("area", 3.0)
    pts = bs.all_points
    for f in bs.folds:
        located = fc.locate_fold("area", 3.0, pts[f["index"]])
        refined = refine.refine_fold("area", 3.0, 15, pts, f["index"])
        assert refined["refined"], refined
        assert abs(located.r0 - float(refined["r0"])) < 1e-12, (located.r0, refined["r0"])
        assert located.residual < 1e-12


def test_fold_curves_through_the_folds_at_another_cs(area_map, shared_trace):
    """Started at c_s = 3, the fold curves pass through every fold traced at c_s = 2.75
    (four: r^a_01, r^a_02, the S-bend's minimum and r^a_03): a fold located at 2.75 from
    the nearest curve point is the fold located from the 2.75 trace."""
    bs = shared_trace("area", 2.75)
    pts = bs.all_points
    assert len(bs.folds) == 4
    curves = []
    for c in area_map["curves"]:
        curve = fc.FoldCurve("area")
        curve.points = [types.SimpleNamespace(cs=a, r0=b) for a, b in zip(c["cs"], c["r0"])]
        curves.append(curve)
    for f in bs.folds:
        at = fc.locate_fold("area", 2.75, pts[f["index"]])
        near = _near(curves, 2.75, at.r0)
        assert abs(near.cs - 2.75) < 0.05 and abs(near.r0 - at.r0) < 0.02, (near, at.r0)


def test_turning_points_of_the_area_fold_curves(area_map):
    """Fixed area: an isola is born at c_s = 2.17639 (branch point), merges with the
    sphere's curve at 2.73013 (branch point: the smallest c_s at which the sphere's curve
    folds) and the S-bend's two folds meet at the cusp c_s = 2.82741.  Each is found by
    two runs from different folds, which agree."""
    tps = area_map["turning_points"]
    assert [t["kind"] for t in tps] == ["branch point", "branch point", "cusp"]
    for t, cs in zip(tps, (2.17639, 2.73013, 2.82741)):
        assert abs(t["cs"] - cs) < 1e-5, t
        assert len(t["found"]) == 2 and t["agreement"] < 1e-9, t
        assert t["digits"] >= 6
    cusp = tps[2]
    assert abs(cusp["dr0_ds"]) < 1e-4  # r0 is stationary at a cusp, not at a branch point
    assert all(abs(t["dr0_ds"]) > 1e-2 for t in tps[:2])
    assert max(max(c["residual"]) for c in area_map["curves"]) < 1e-11


def test_the_sphere_curve_folds_only_above_the_branch_point(area_map):
    """The bisection's answer to "does the sphere's curve fold": no fold 5e-3 below the
    branch point; 5e-3 above it, four (the two born at the branch point, one on either
    side of its r0, and the two of the isola it has merged with)."""
    cs_star, r0_star = area_map["turning_points"][1]["cs"], area_map["turning_points"][1]["r0"]
    below = branches.trace_branches("area", cs_star - 5e-3, refine=False)
    above = branches.trace_branches("area", cs_star + 5e-3, refine=False)
    assert not below.folds
    assert len(above.folds) == 4, above.folds
    nearest = sorted(above.folds, key=lambda f: abs(f["r0"] - r0_star))[:2]
    assert min(f["r0"] for f in nearest) < r0_star < max(f["r0"] for f in nearest)
    assert all(abs(f["r0"] - r0_star) < 0.03 for f in nearest), nearest


def test_the_isola_at_cs_2_5_is_a_closed_curve(area_map, shared_trace):
    """At c_s = 2.5 (between the two branch points) the sphere's curve has no fold, but the
    fold curves cross c_s = 2.5 twice: those folds lie on a closed curve of shapes (an
    isola) that reaches neither the sphere nor r0 -> 0, at a higher bending energy."""
    sphere_curve = branches.trace_branches("area", 2.5, refine=False)
    assert not sphere_curve.folds
    # the upper fold of the isola: on the fold curve through r^a_02 at c_s = 3
    assert any(abs(a - 2.5) < 0.05 and b > 1.0 for c in area_map["curves"]
               for a, b in zip(c["cs"], c["r0"]))
    start = shared_trace("area", 3.0)
    f02 = max(start.folds, key=lambda f: f["r0"])
    fold = fc.locate_fold("area", 3.0, start.all_points[f02["index"]])
    curve = fc.follow_fold("area", fold, -1.0, cs_min=2.5, cs_max=3.5)
    last = curve.points[-1]
    at = fc.locate_fold("area", 2.5, last)
    assert 1.0 < at.r0 < 1.1
    # (stopped when it comes back round: without the test it goes round again and again;
    # 0.7.0 stalled near its start after 1515 points)
    run = branches.trace_run("area", 2.5, -1, start=(at.r0, at.x, at.layout), label="isola",
                             closed=came_back)
    assert run.end["kind"] == "closed_curve"
    r0s = [p.r0 for p in run.points]
    assert 0.4 < min(r0s) < 0.5 and max(r0s) <= at.r0 + 1e-9
    # the run came back around to its start: a closed curve
    assert abs(run.points[-1].r0 - at.r0) < 5e-3
    # at every r0 its shapes (with a neck, no self-contact) have a higher bending energy
    # than the shape of the sphere's curve at that r0 (measured: by 0.032 to 0.91)
    main = sorted(sphere_curve.all_points, key=lambda p: p.r0)
    r_main = np.array([p.r0 for p in main])
    h_main = np.array([p.q["energy"] for p in main])
    excess = [p.q["energy"] - np.interp(p.r0, r_main, h_main) for p in run.points]
    assert min(excess) > 0.01, min(excess)
    assert all(math.isfinite(e) for e in excess)
    assert min(p.q["neck_radius"] for p in run.points) > 0.01


def _folds_command(tmp_path, cs, lo, hi):
    png = tmp_path / "folds.png"
    run = subprocess.run([sys.executable, "-m", "numerics.cli", "folds", "--constraint",
                          "volume", "--cs", cs, "--cs-from", lo, "--cs-to", hi,
                          "--json", "--plot", str(png)], capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    assert png.stat().st_size > 10_000
    data = json.loads(run.stdout)
    return [(t["kind"], round(t["cs"], 5)) for t in data["turning_points"]]


def test_folds_command(tmp_path):
    """Fixed volume from c_s = 2.4 over [2.3, 2.5] (15 s): the branch point where the
    isola joins the sphere's curve; a range that misses c_s is one line naming it."""
    kinds = _folds_command(tmp_path, "2.4", "2.3", "2.5")
    assert kinds == [("branch point", 2.37914)], kinds
    bad = subprocess.run([sys.executable, "-m", "numerics.cli", "folds", "--constraint",
                          "area", "--cs", "3", "--cs-from", "3.2"], capture_output=True,
                         text=True)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1, bad.stderr
    assert "cs-from" in bad.stderr


@pytest.mark.slow  # 30 s
def test_folds_command_over_the_wide_range(tmp_path):
    """From c_s = 2.55 over [2, 3]: the branch point and the cusp at 2.82025."""
    kinds = _folds_command(tmp_path, "2.55", "2", "3")
    assert kinds == [("branch point", 2.37914), ("cusp", 2.82025)], kinds
