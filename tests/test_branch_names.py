"""Branches by name (docs/branch_names.md): the names, the pieces they pick, and a named
shape against the same shape reached by another path."""

import json
import math
import subprocess
import sys

import pytest

from numerics import solve
from numerics.branches import named
from numerics.branches.points import BranchPoint
from numerics.problem import InputError


def test_parse_names():
    assert named.parse("sphere:2") == ("sphere", None, "2")
    assert named.parse("sphere:+1") == ("sphere", None, "+1")
    assert named.parse("neck") == ("neck", None, None)
    assert named.parse("isola:0") == ("isola", 0, None)
    assert named.parse("isola:3:1") == ("isola", 3, "1")
    for bad in ("spheres", "sphere:x", "neck:+1", "isola", "isola:+1", "sphere:1:2", "", 3,
                "max-constriction"):
        with pytest.raises(InputError) as exc:
            named.parse(bad)
        assert exc.value.argument == "branch"


def _loop(n=41):
    """A closed curve in (r0, h_B): an ellipse, the lower half of lower energy, listed
    from a point on its upper half (as a run from a found root would); each point's force
    is 8 pi dh_B/dr0 along it, as on a curve of equilibria."""
    pts = []
    for i in range(n + 1):
        t = 2 * math.pi * (i / n + 0.2)
        slope = (0.2 * math.cos(t)) / (-0.3 * math.sin(t))  # dh_B/dr0 on the ellipse
        pts.append(BranchPoint(0.75 + 0.3 * math.cos(t), [math.cos(t), math.sin(t), 0, 0, 0],
                               None, {"energy": 0.5 + 0.2 * math.sin(t),
                                      "force": 8 * math.pi * slope}))
    return pts


def test_isola_pieces_of_a_closed_curve():
    pieces = named.isola_pieces(0, _loop())
    assert [p.name for p in pieces] == ["isola:0:0", "isola:0:1"]
    for p in pieces:
        rs = [q.r0 for q in p.points]
        assert rs == sorted(rs)  # ascending in r0
        assert p.r0_range[0] == pytest.approx(0.45, abs=2e-3)
        assert p.r0_range[1] == pytest.approx(1.05, abs=2e-3)
    assert pieces[0].energy_at(0.75) < 0.35 < 0.65 < pieces[1].energy_at(0.75)
    # a curve name alone is one piece only where one piece holds r0: never on a loop
    with pytest.raises(InputError, match="isola:0:0"):
        named.choose(pieces, "isola:0", 0.75)
    assert named.choose(pieces, "isola:0:1", 0.75) is pieces[1]


@pytest.fixture
def area3(shared_trace, shared_cache, monkeypatch):
    """The pieces at fixed area, c_s = 3 (the sphere's curve folds twice, the curve from
    r0 -> 0 is another); named solves read the same cached trace."""
    bs = shared_trace("area", 3)
    monkeypatch.setenv("RINGVESICLE_CACHE", str(shared_cache))
    return named.pieces_of(bs.curves)


def test_pieces_at_area_cs3(area3):
    names = [p.name for p in area3]
    assert names == ["sphere:0", "sphere:1", "sphere:2", "neck:0"]
    by = {p.name: p for p in area3}
    # adjacent pieces share their fold: sphere:0 and :1 the minimum of r0, :1 and :2 the max
    assert by["sphere:0"].r0_range[0] == by["sphere:1"].r0_range[0]
    assert by["sphere:1"].r0_range[1] == by["sphere:2"].r0_range[1]
    assert by["sphere:0"].holds(1.0) and not by["sphere:1"].holds(0.5)
    assert by["neck:0"].r0_range[0] == pytest.approx(0.02)
    for p in area3:
        rs = [q.r0 for q in p.points]
        assert all(b >= a for a, b in zip(rs, rs[1:]))
    assert [n for n, _e in named.names_at(area3, 0.7)] == ["neck:0", "sphere:0", "sphere:1"]


def test_neck0_is_max_constriction(area3):
    """Two paths to one shape: the piece of the trace from r0 = 0.02, against the
    continuation in c_s at fixed r0 (``max_constriction``)."""
    a = solve("area", 3, "0.5", 20, branch="neck:0")
    b = solve("area", 3, "0.5", 20, branch="max_constriction")
    assert a.success and b.success and a.branch == "neck:0"
    for k in ("energy", "force", "mu", "theta_dot0"):
        assert abs(getattr(a, k) - getattr(b, k)) <= 1e-18 * max(1, abs(getattr(b, k)))


def test_sphere_pieces_solved(area3):
    """sphere:0 is the first passage at r0 = 0.7 (``sphere``); sphere:1 is another shape
    there, converged with its own checks, its h_B where the trace has it."""
    first = solve("area", 3, "0.7", 20)
    s0 = solve("area", 3, "0.7", 20, branch="sphere:0")
    s1 = solve("area", 3, "0.7", 20, branch="sphere:1")
    assert abs(first.energy - s0.energy) <= 1e-18
    assert s1.success and s1.correct_digits >= 18
    assert abs(s1.energy - s0.energy) > 0.05
    traced = dict(named.names_at(area3, 0.7))["sphere:1"]
    # between path points, cubic Hermite with the slopes f0 / (8 pi) (measured 2.8e-11;
    # linear interpolation was 1e-3-ish, 5e-5 at c_s = 2.97 where h_B has a minimum)
    assert abs(float(s1.energy) - traced) < 1e-8
    assert "sphere:1" in s1.notes[0]
    # one fold between the two pieces: the even m = 0 index differs by one (an eigenvalue
    # crosses zero at the fold; docs/stability.md)
    i0 = s0.stability(m_max=0).sector(0, "even")
    i1 = s1.stability(m_max=0).sector(0, "even")
    assert (i0.index, i0.uncertain, i1.index, i1.uncertain) == (0, 0, 1, 0)


def test_bad_names_list_what_exists(area3):
    with pytest.raises(InputError) as exc:
        solve("area", 3, "0.5", 20, branch="sphere:0")  # sphere:0 ends at its fold 0.5504
    msg = str(exc.value)
    assert exc.value.argument == "branch" and "0.550371" in msg and "neck:0" in msg
    with pytest.raises(InputError, match="sphere:2, neck:0"):
        solve("area", 3, "0.7", 20, branch="sphere:7")
    with pytest.raises(InputError, match="neck:0"):
        named.check_exists(area3, "neck:3")
    named.check_exists(area3, "neck")  # a curve without a piece exists too


def test_cli_branch_names(area3, shared_cache):
    env_run = dict(capture_output=True, text=True, timeout=300)
    base = [sys.executable, "-m", "numerics.cli"]
    r = subprocess.run(base + ["solve", "--constraint", "area", "--cs", "3", "--r0", "0.7",
                               "--branch", "sphere:7"], **env_run)
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert "argument --branch" in r.stderr and "sphere:1" in r.stderr
    r = subprocess.run(base + ["branches", "--constraint", "area", "--cs", "3", "--no-refine",
                               "--json", "--cache", str(shared_cache)], **env_run)
    assert r.returncode == 0
    got = [(d["name"], d["r0_range"]) for d in json.loads(r.stdout)["names"]]
    assert [n for n, _ in got] == [p.name for p in area3]
    assert got[1][1] == [pytest.approx(v) for v in area3[1].r0_range]


def test_sweep_off_the_piece_is_a_failed_row(area3):
    from numerics.tools.sweep import sweep

    rows = sweep("area", 3, r0=["0.6", "0.5"], dps=15, check_digits=False,
                 branch="sphere:1")
    assert rows[0]["status"] == "converged" and rows[0]["branch"] == "sphere:1"
    assert rows[1]["status"] == "not_on_branch" and not rows[1]["converged"]
    with pytest.raises(InputError, match="neck:0"):
        sweep("area", 3, r0=["0.6"], dps=15, branch="neck:4")


@pytest.mark.slow
def test_isola_by_name():
    """The isola at fixed area, c_s = 2.6 (found by the deflation search): its lower piece
    at r0 = 0.5 has h_B = 0.121516411194, the value the phase map's curve through a fold
    of the fold curves gives (docs/guide.md, 'The phase map'; a different discovery path)."""
    s = solve("area", "2.6", "0.5", 20, branch="isola:0:0")
    assert s.success and s.correct_digits >= 18
    assert abs(float(s.energy) - 0.121516411194) < 1e-11
    upper = solve("area", "2.6", "0.5", 20, branch="isola:0:1", check_digits=False)
    assert float(upper.energy) > float(s.energy) + 0.02  # 0.1520 (measured)


def test_branch_diagram_names_its_pieces(area3, shared_trace, tmp_path):
    """The branch diagram labels each piece with the name solve --branch takes, and its
    frame leaves out the disc limit's divergence (saying so)."""
    pytest.importorskip("matplotlib")
    from numerics import drawing

    data = shared_trace("area", 3).to_json(points=True)
    data["names"] = [p.to_json() for p in named.pieces_of_trace(data)]  # as `branches` does
    drawn = drawing.draw_branch_diagram(data, tmp_path / "b.png")
    assert drawn == [p.name for p in area3]
    assert (tmp_path / "b.png").stat().st_size > 20_000
