"""Branch tracing: folds against the paper's Table I (printed, rounded), continuity through
folds, refinement at the working precision, events, and the `branches` command."""

import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from numerics import backends as bk
from numerics import branches
from numerics import newton as nt
from numerics import shooting as sh
from numerics.branches import refine


@pytest.fixture(scope="module")
def area_cs3(shared_trace):
    return shared_trace("area", 3.0, refine=True)


def test_table_i_folds_at_cs_3(area_cs3):
    """Table I, c_s = 3 (printed to two decimals): r^a_01 = 0.55, r^a_02 = 1.17."""
    folds = sorted(area_cs3.folds, key=lambda f: float(f["r0"]))
    assert [f["kind"] for f in folds] == ["minimum of r0", "maximum of r0"]
    assert all(f["refined"] for f in folds), folds
    assert round(float(folds[0]["r0"]), 2) == 0.55
    assert round(float(folds[1]["r0"]), 2) == 1.17


def test_refined_fold_is_the_extremum_of_the_path(area_cs3):
    """A refined maximum of r0 is at least every path point near it (a minimum: at most),
    and it moved from the nearest path point by less than the path's spacing there."""
    pts = area_cs3.all_points
    assert len(area_cs3.folds) == 2
    for f in area_cs3.folds:
        i = f["index"]
        near = [pts[j].r0 for j in (i - 1, i, i + 1)]
        r = float(f["r0"])
        if f["kind"] == "maximum of r0":
            assert r >= max(near) - 1e-15
        else:
            assert r <= min(near) + 1e-15
        assert abs(r - pts[i].r0) < max(abs(a - b) for a, b in zip(near, near[1:]))


def test_passing_a_fold_does_not_jump_branches(area_cs3):
    """Along each curve, h_B and f0 obey f0 = 8 pi dh_B/dr0 step by step (trapezoid rule):
    a jump to another branch would break it.  The two steps that straddle a turn are left
    out (there h_B(r0) has a square-root cusp).  Elsewhere the rule's own error is
    O(dr0^3) on coarse steps (measured at most 0.11 relative); a jump to another branch
    is an O(1) error."""
    assert _worst_trapezoid(area_cs3.curves) < 0.2


def _worst_trapezoid(curves):
    worst = 0.0
    for pts in curves:
        turns = {i for i in range(1, len(pts) - 1)
                 if (pts[i].r0 - pts[i - 1].r0) * (pts[i + 1].r0 - pts[i].r0) < 0}
        for k, (a, b) in enumerate(zip(pts, pts[1:])):
            if k in turns or k + 1 in turns or a.r0 == b.r0:
                continue
            dh = b.energy - a.energy
            trap = (a.force + b.force) / 2 / (8 * math.pi) * (b.r0 - a.r0)
            worst = max(worst, abs(dh - trap) / max(abs(dh), 1e-3))
    return worst


@pytest.mark.parametrize("cs", [-1.0, 1.0])
def test_fixed_volume_curve_starts_at_the_exact_sphere(cs):
    """The first point of every run is the sphere itself: its h_B is (2 - c_s)^2 / 4 and
    the steps away from it obey f0 = 8 pi dh_B/dr0.  (Until 0.4.0 the fixed-volume start
    had the momenta of p = 0 at its nodes: at c_s = -1 the recorded sphere had h_B = 2.342
    and the first steps broke this law by O(1).)"""
    bs = branches.trace_branches("volume", cs, refine=False)
    for b in bs.branches[:2]:
        assert b.points[0].r0 == 1.0
        assert b.points[0].energy == pytest.approx((2 - cs) ** 2 / 4, abs=1e-10)
        assert b.points[0].force == pytest.approx(0.0, abs=1e-9)
    near = [[p for p in c if abs(p.r0 - 1) < 0.3] for c in bs.curves[:1]]
    assert _worst_trapezoid(near) < 0.2


def test_curves_and_events_at_cs_3(area_cs3):
    """c_s = 3, fixed area: the curve through the sphere reaches the disc limit on one
    side; on the other it turns twice and ends where its neck pinches off.  The curve
    from r0 -> 0 is traced separately (it is not connected through smooth shapes) and
    ends where its neck pinches off too.  The paper's infinitesimal-neck interval
    0.77 < r0 < 0.95 and its r^a_04 = 0.85 (printed) lie between the two closures."""
    assert len(area_cs3.curves) == 2
    rs0 = [p.r0 for p in area_cs3.curves[0]]
    rs1 = [p.r0 for p in area_cs3.curves[1]]
    assert max(rs0) > 1.38 and min(rs1) <= 0.02
    ends = {e["run"]: e for e in area_cs3.events if "run" in e}
    assert ends["sphere +"]["kind"] == "disc_limit"
    assert ends["sphere -"]["kind"] == "neck_closes"
    assert ends["max_constriction +"]["kind"] == "neck_closes"
    for curve in area_cs3.curves:  # the neck really closes: its radius falls below 1e-8
        assert min(p.neck_radius for p in curve) < 1e-8
    lo = ends["max_constriction +"]["r0"]
    hi = ends["sphere -"]["r0"]
    assert 0.77 < lo < 0.85 < hi < 0.95
    zeros = [e for e in area_cs3.events if e["kind"] == "theta_dot0_zero" and e["refined"]]
    assert zeros and all(abs(float(e["theta_dot0"])) < 1e-13 for e in zeros)
    assert any(e["curve"] == 1 for e in zeros)  # where the neck leaves the equator


@pytest.mark.slow  # 22 s
def test_folds_agree_across_precisions(area_cs3):
    """The maximum of r0 refined at dps 30 agrees with dps 15 to 15 digits."""
    f = max(area_cs3.folds, key=lambda f: float(f["r0"]))
    f30 = refine.refine_fold("area", 3.0, 30, area_cs3.all_points, f["index"])
    assert f30["refined"] and f30["digits"] >= 25
    assert abs(f30["r0"] - f["r0"]) < 1e-14
    assert abs(f30["energy"] - f["energy"]) < 1e-13 * abs(f30["energy"])


def test_fixed_unknown_system_at_the_sphere():
    """Holding P0 at the sphere's value and solving for r0 gives r0 = 1 (to the working
    precision), and the Jacobian columns other than the swapped one are the base system's."""
    import mpmath

    from numerics import continuation as co
    from numerics import solver as sv

    x, layout = co.sphere_start("area", 1.0, co.BASE_FRACTIONS)
    ctx, base = sv.mp_system("area", 1.0, 0.9, x, layout.nodes, 30)
    system = sh.FixedUnknownSystem(base, 0, ctx.mpf(1))  # P0 = kappa r0 = 1 at the sphere
    r0_base = base.r0
    y = list(x)
    y[0] = 0.97  # r0 guess
    out = nt.newton(system, y, 28)
    assert out.converged
    assert abs(out.x[0] - 1) < mpmath.mpf(10) ** -27
    ev = system.evaluate(out.x)
    J = system.jacobian(out.x, ev)
    assert base.r0 == r0_base  # the base system is not changed by solving the other
    xb, r0 = system.split(out.x)
    moved = base.at_r0(r0)
    Jb = moved.jacobian(xb, moved.evaluate(xb))
    for i in range(len(J)):
        for j in range(1, len(J)):
            assert abs(J[i][j] - Jb[i][j]) < 1e-10 * max(1, abs(Jb[i][j]))


def test_branches_command_json_and_cache(tmp_path, capsys):
    """`ringvesicle branches --json`: folds/crossings/events with the documented keys; the
    second run reads the cache and prints the same object."""
    from numerics.cli import main

    argv = ["branches", "--constraint", "area", "--cs", "0", "--no-refine", "--json",
            "--cache", str(tmp_path)]
    assert main(argv) == 0
    first = json.loads(capsys.readouterr().out)
    assert first["cached"] is False
    for key in ("folds", "crossings", "events", "branches"):
        assert isinstance(first[key], list)
    assert first["folds"] == [] and first["crossings"] == []  # c_s = 0: one simple sequence
    kinds = {e["kind"] for e in first["events"]}
    assert {"max_constriction", "disc_limit", "theta_dot0_zero"} <= kinds
    assert all("r0" in e for e in first["events"])
    assert main(argv) == 0
    second = json.loads(capsys.readouterr().out)
    assert second.pop("cached") is True and first.pop("cached") is False
    assert second == first


def test_self_contact_of_the_poles_at_dps_30():
    """Fixed volume, c_s = 0: the stretched branch ends where the poles touch; refined at
    dps 30 the pole height there is below 1e-10 (the paper's printed r^v_sc = 1.66)."""
    run = branches.trace_run("volume", 0.0, +1)
    assert run.end["kind"] == "self_contact"
    ev = [e for e in branches.find_events(run.points, "volume", 0.01)
          if e["kind"] == "self_contact"]
    assert len(ev) == 1 and ev[0]["where"] == "poles"
    sc = refine.refine_event("volume", 0.0, 30, run.points, ev[0]["index"], "self_contact")
    assert sc["refined"], sc
    assert abs(sc["z_pole"]) < 1e-10
    assert round(float(sc["r0"]), 2) == 1.66


@pytest.mark.slow  # 42-95 s; the dps-15 Table IV cell r^v_02 (test_leaks_branches) stays
def test_central_self_contact_at_dps_30():
    """Fixed volume, c_s = 2^(4/3) (Table IV, r^v_02; printed 1.90): the lowered central
    region touches the equatorial plane.  Refined at dps 30 as the two equations z(l_c) = 0
    and dz/dl(l_c) = 0 in (r0, l_c): both hold to 1e-28, z > 0 on both sides of l_c (a
    touching minimum, not a crossing), and the dps 20 refinement agrees to 1e-18.  The
    double-precision estimate (the lowest sampled minimum) is off by about 5e-7."""
    from numerics.profile import Profile

    cs = 2 ** (4 / 3)
    run = branches.trace_run("volume", cs, -1)  # down, round its fold, up to r0 ~ 1.97
    ev = [e for e in branches.find_events(run.points, "volume", 0.01)
          if e["kind"] == "self_contact" and e["where"] == "central region"]
    assert len(ev) == 1
    hi = refine.refine_contact("volume", cs, 30, run.points, ev[0]["index"])
    lo = refine.refine_contact("volume", cs, 20, run.points, ev[0]["index"])
    assert hi["refined"] and lo["refined"], (hi, lo)
    assert hi["precision"] == "working" and hi["digits"] >= 28
    assert abs(hi["z_contact"]) < 1e-28 and abs(hi["slope"]) < 1e-28
    assert abs(hi["r0"] - lo["r0"]) < 1e-18
    assert 1e-8 < abs(float(hi["r0"]) - ev[0]["r0"]) < 1e-2
    assert round(float(hi["r0"]), 2) == 1.90
    # a fresh Newton solve at the refined r0 from the nearest traced point (``solve``
    # follows the other branch there): z has a double zero at l_c
    from numerics import solver as sv

    near = min(run.points, key=lambda p: abs(p.r0 - float(hi["r0"])))
    ctx, system = sv.mp_system("volume", cs, near.r0, near.x, near.layout.nodes, 45)
    system.r0 = hi["r0"]
    out = nt.newton(system, near.x, 32, max_iter=40)
    assert out.converged
    prof = Profile(ctx, system, out.x, 40, out.evaluation.totals)
    ell = hi["ell_contact"]
    assert abs(prof(ell).z) < 1e-27
    for side in (-1, 1):
        assert prof(ell + side * 1e-3 * ell).z > 1e-9


def _branches_cmd(cache):
    return [sys.executable, "-m", "numerics.cli", "branches", "--constraint", "volume",
            "--cs", "0", "--no-refine", "--json", "--points", "--cache", str(cache)]


def _trace_json(text):
    d = json.loads(text)
    d.pop("seconds"), d.pop("cached")
    return d


def test_killed_branch_trace_resumes_at_its_first_unfinished_run(tmp_path):
    """SIGKILL a trace after its first continuation run is stored: the rerun reads that
    run back (file untouched), traces only the rest, and gives the uninterrupted result."""
    ref = subprocess.run(_branches_cmd(tmp_path / "ref"), capture_output=True, text=True,
                         timeout=600)
    assert ref.returncode == 0, ref.stderr[-2000:]
    cache = tmp_path / "cache"
    p = subprocess.Popen(_branches_cmd(cache), stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    runs = cache / "branch-runs"
    deadline = time.time() + 300
    while time.time() < deadline and p.poll() is None:
        if runs.is_dir() and list(runs.glob("*-sphere-1.json")):
            break
        time.sleep(0.02)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    done = list(runs.glob("*-sphere-1.json"))
    assert len(done) == 1 and not list(runs.glob("*-sphere+1.json")), "killed too late"
    assert not list(cache.glob("branches-*.json"))
    before, mtime = done[0].read_text(), done[0].stat().st_mtime_ns
    again = subprocess.run(_branches_cmd(cache), capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr[-2000:]
    assert done[0].read_text() == before and done[0].stat().st_mtime_ns == mtime
    assert list(runs.glob("*-sphere+1.json"))
    assert _trace_json(again.stdout) == _trace_json(ref.stdout)


def test_closure_digits_come_from_the_last_decade_of_the_neck_radius():
    """A closing neck's r0 is claimed to the change of r0 while the neck radius fell
    by the last factor of ten, not to the last (tiny) continuation step."""
    from numerics.branches import BranchPoint, closure_digits

    # r0 -> 0.9 like 1e-3 * (neck radius)^(1/4): the last step is ~1e-8, the limit is
    # still ~1e-6 away at radius 1e-12
    radii = [10.0 ** -k for k in range(2, 13)] + [0.9e-12, 0.85e-12]
    pts = [BranchPoint(0.9 - 1e-3 * r ** 0.25, [], None, {"neck_radius": r}) for r in radii]
    assert abs(pts[-1].r0 - pts[-2].r0) < 2e-8  # the old claim: 7.9 digits
    d = closure_digits(pts)
    assert 4.1 < d < 5.1  # r0 moved 8.2e-7 while the radius fell from 1e-11 (less 1.5)
    assert closure_digits(pts[-2:]) == 2.0  # no decade traced: no claim beyond 2 digits


@pytest.mark.parametrize("cs", ["2.729", pytest.param("2.7301", marks=pytest.mark.slow)])
def test_the_sphere_curve_does_not_jump_onto_the_isola(cs):
    """Fixed area, just below the branch point c_s = 2.7301345 where the isola touches the
    sphere's curve: the sphere's curve passes within less than a step of the isola near
    r0 = 0.39.  It has no fold there (natural continuation in r0 from 0.416 passes 0.30
    without one); 0.7.0's tracer jumped onto the isola at 2.729, went round it twice and
    reported four folds and 206 crossings.  The orientation of the continuation (the sign
    of det [F_x F_eta; t]) changes where the path jumps: such steps are refused."""
    bs = branches.trace_branches("area", cs, refine=False)
    assert bs.folds == [] and bs.crossings == []
    assert [b.end["kind"] for b in bs.branches] == ["max_constriction", "disc_limit"]
    rs = [p.r0 for p in bs.branches[0].points]
    assert all(a > b for a, b in zip(rs, rs[1:]))  # r0 falls monotonically to r0 -> 0
    # the shape at r0 = 0.35 on the traced curve is the one natural continuation reaches
    from numerics.branches.points import solve_between

    def system_of(r, layout):
        return sh.ShootingSystem(bk.FloatBackend(), "area", float(cs), r, layout)

    seg = sorted(bs.branches[0].points, key=lambda p: p.r0)
    x, lay = solve_between(system_of, seg, 0.35)
    p = min(seg, key=lambda q: abs(q.r0 - 0.416))
    y = list(p.x)
    for r in np.linspace(p.r0, 0.35, 60)[1:]:
        out = nt.newton(system_of(float(r), p.layout), y, 10.5, max_iter=30)
        assert out.converged
        y = [float(v) for v in out.x]
    assert max(abs(a - b) for a, b in zip(x[:sh.N_HEAD], y[:sh.N_HEAD])) < 1e-6


def test_double_precision_folds_claim_the_digits_they_have():
    """Every unrefined fold's ``digits`` (from the spread of the parabola and the two
    cubics through the points around it) is borne out by its refinement at dps 15: the
    double estimate lies within 10^-digits of the refined fold (fixed volume, c_s = 2.4:
    three folds, claims 2.7 to 4.8 digits, errors 5e-4 to 3e-6)."""
    bs = branches.trace_branches("volume", "2.4", refine=False)
    assert len(bs.folds) == 3
    for f in bs.folds:
        r = refine.refine_fold("volume", "2.4", 15, bs.all_points, f["index"])
        assert r["refined"], r
        assert 1.0 <= f["digits"] <= 8.0
        assert abs(float(r["r0"]) - f["r0"]) <= 10 ** -f["digits"], (f, r["r0"])
