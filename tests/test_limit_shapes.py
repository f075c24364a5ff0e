"""Limit shapes with a closed neck (numerics.branches.limit_shapes): the family that joins the
closing necks, checked by laws it is not built to satisfy (the kissing condition at its
ends, energy continuity with the smooth branches, the two force expressions) and against
the paper's printed (rounded) r^a_04, r^v_04, r^v_06."""

import math

import pytest

from numerics import branches
from numerics.branches import limit_shapes as ls


@pytest.fixture(scope="module")
def area3_cache(shared_cache):
    return shared_cache


@pytest.fixture(scope="module")
def area3(area3_cache):
    tr = branches.traced_json("area", 3.0, refine=False, cache_dir=area3_cache)
    fams = ls.families(tr)
    return tr, fams


@pytest.fixture(scope="module")
def volume243(tmp_path_factory):
    cs = 2 ** (4 / 3)
    tr = branches.traced_json("volume", cs, refine=False,
                              cache_dir=tmp_path_factory.mktemp("c"))
    return tr, ls.families(tr)


def _closures(tr):
    return {e["run"]: e["r0"] for e in tr["events"] if e["kind"] == "neck_closes"}


def test_area_cs3_family_joins_the_two_closing_necks(area3):
    tr, fams = area3
    closes = _closures(tr)
    assert len(fams) == 1  # the second closure is reached by the first family
    fam = fams[0]
    assert fam.start == "sphere -" and fam.end["kind"] == "kissing"
    # the kissing condition k_central + k_sphere = 2 c_s is not imposed: it holds at the
    # start (the closure of the sphere's curve) and again where the curve from r0 -> 0
    # closes its neck
    assert abs(fam.points[0].q["kissing"]) < 1e-3
    events = ls.family_events(fam, tr)
    end = [e for e in events if e["kind"] == "kissing" and e["at"] == "end"]
    assert len(end) == 1 and end[0]["r0"] == pytest.approx(closes["max_constriction +"],
                                                           abs=1e-5)
    # energy and area continue those of the smooth branches at both ends
    runs = {f"{b['start']} {'+' if b['direction'] > 0 else '-'}": b["points"]
            for b in tr["branches"]}
    for run, r0 in (("sphere -", fam.points[0].r0), ("max_constriction +", end[0]["r0"])):
        smooth_end = runs[run][-1]
        q = ls.family_at(fam, r0)
        assert q["energy"] == pytest.approx(smooth_end["energy"], abs=1e-4), run
        assert q["volume"] == pytest.approx(smooth_end["volume"], abs=1e-4), run
    for p in fam.points:
        q = p.q
        assert q["area"] == pytest.approx(1.0, abs=1e-10)
        assert q["force"] == pytest.approx(q["force_scaling"], rel=1e-8)
        assert q["central_area"] < 1 and q["sphere_radius"] > 0
    # the paper's r^a_04 (printed 0.85): the energy crossing with the original sequence
    cross = [e for e in events if e["kind"] == "crossing"]
    assert len(cross) == 1 and round(cross[0]["r0"], 2) == 0.85


def test_branches_command_lists_the_family_and_r04(area3, area3_cache, capsys):
    """`ringvesicle branches --cs 3 --json`: the limit-shape family, its two kissing ends
    and the crossing r^a_04 with the original sequence (the paper prints 0.85), and no
    crossing with any other monotone piece.  At the crossing the family's h_B equals that
    of the smooth shape solved there independently (``solve``, dps 20, the sphere's
    branch), to the 8 digits claimed."""
    import json

    from numerics import solve
    from numerics.cli import main

    argv = ["branches", "--constraint", "area", "--cs", "3", "--no-refine", "--json",
            "--cache", str(area3_cache)]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert "points" not in data["branches"][0]  # stripped after the families used them
    (fam,) = data["limit_families"]
    assert fam["start"] == "sphere -" and fam["end"]["kind"] == "kissing"
    kinds = sorted(e["kind"] for e in fam["events"])
    assert kinds == ["crossing", "kissing", "kissing"]
    (cross,) = [e for e in fam["events"] if e["kind"] == "crossing"]
    assert cross["against"].startswith("sphere -, piece 0") and cross["digits"] >= 7
    assert round(cross["r0"], 2) == 0.85
    smooth = solve("area", 3, repr(cross["r0"]), 20)
    assert smooth.success
    limit = ls.family_at(area3[1][0], cross["r0"])
    assert abs(limit["energy"] - float(smooth.energy)) < 1e-7


def test_volume_family_self_contact_and_crossing(volume243):
    tr, fams = volume243
    assert len(fams) == 1
    fam = fams[0]
    assert fam.start == "max_constriction +" and fam.end["kind"] == "self_contact"
    events = {e["kind"]: e for e in ls.family_events(fam, tr)}
    # the refined kissing zero next to the start is the closure of the traced run
    assert events["kissing"]["at"] == "start"
    assert events["kissing"]["r0"] == pytest.approx(_closures(tr)["max_constriction +"],
                                                    abs=1e-6)
    # the paper's printed r^v_04 = 1.63 (necks touch) and r^v_06 = 0.86 (crossing)
    assert round(events["self_contact"]["r0"], 2) == 1.63
    assert round(events["crossing"]["r0"], 2) == 0.86
    for p in fam.points:
        assert p.q["volume"] == pytest.approx(1.0, abs=1e-8)  # the corrector tolerance
        assert p.q["force"] == pytest.approx(p.q["force_scaling"], rel=1e-8)
        assert math.isfinite(p.q["energy"])


def test_free_sphere_radii_solve_the_sphere_relation():
    """The generated radii against the sphere relation -p/2 + (c_s^2/2 + mu)/R - c_s/R^2
    (evaluated here from asymptotics.limits, SymPy)."""
    import sympy as sp

    from asymptotics import limits as lim
    from asymptotics import shape_equations as se

    rel = sp.lambdify((lim.Rq, se.mu, se.p, se.cs), lim.sphere_relation())
    for cs, mu in ((3.0, 2.7), (2.0, -0.5), (1.0, 0.3)):
        R = ls.sphere_radius("area", cs, mu)
        assert abs(rel(R, mu, 0.0, cs)) < 1e-12
    for cs, p in ((2.52, 0.05), (2.4, -1.0), (2.55, 1e-12)):
        R = ls.sphere_radius("volume", cs, p, 0)
        assert abs(rel(R, 0.0, p, cs)) < 1e-12
        assert R == pytest.approx(4 * cs / (cs**2 + math.sqrt(cs * (cs**3 - 8 * p))))
    with pytest.raises(ArithmeticError):
        ls.sphere_radius("volume", 2.0, 5.0)  # c_s^3 < 8 p: no free sphere


def test_limit_events_do_not_move_with_the_integration_tolerance(volume243, monkeypatch):
    """The 8 digits claimed for a refined limit-shape event: rtol 1e-12 (the default)
    against 1e-10 moves r^v_04 and r^v_06 by less than 1e-9 (measured: 4e-13, 2e-12)."""
    from numerics import backends as bk

    tr, fams = volume243
    base = {e["kind"]: e["r0"] for e in ls.family_events(fams[0], tr)}
    original = bk.FloatBackend.__init__

    def looser(self, rtol=1e-10, atol=1e-11, method="DOP853"):
        original(self, rtol=1e-10, atol=1e-11, method=method)

    monkeypatch.setattr(bk.FloatBackend, "__init__", looser)
    moved = {e["kind"]: e["r0"] for e in ls.family_events(fams[0], tr)}
    for kind in ("self_contact", "crossing"):
        assert abs(moved[kind] - base[kind]) < 1e-9, kind


def test_limit_events_at_dps_30(volume243):
    """Fixed volume, c_s = 2^(4/3): the family's kissing point, the necks' self-contact
    (r^v_04) and its energy crossing (r^v_06), refined at dps 30: the kissing function,
    z_neck and the energy difference vanish to 1e-28; the dps 20 refinement agrees to
    1e-18; the double-precision events (8 digits claimed) lie within 1e-8."""
    tr, fams = volume243
    events = ls.family_events(fams[0], tr)
    assert sorted(e["kind"] for e in events) == ["crossing", "kissing", "self_contact"]
    for e in events:
        hi = ls.refine_family_event(fams[0], e, tr, 30)
        lo = ls.refine_family_event(fams[0], e, tr, 20)
        assert hi["refined"] and lo["refined"], (hi, lo)
        assert hi["precision"] == "working" and hi["digits"] >= 28
        assert abs(hi["residual"]) < 1e-28, e["kind"]
        assert abs(hi["r0"] - lo["r0"]) < 1e-18, e["kind"]
        assert abs(float(hi["r0"]) - e["r0"]) < 1e-8, e["kind"]
        if e["kind"] == "self_contact":
            assert abs(hi["z_neck"]) < 1e-28
        if e["kind"] == "kissing":
            assert abs(hi["kissing"]) < 1e-28
        assert abs(hi["volume"] - 1) < 1e-28


def test_limit_system_exact_jacobian_at_the_working_precision(area3):
    """The limit shape's Jacobian from the tangent tape at dps 30 (with the pair's closed
    form differenced at dps 30, step 1e-15), against central differences of its residual
    at dps 60 (step 1e-25), every entry of three columns to 1e-24 of its column; the
    multiplier's column, where the pair enters, was a double difference before (1e-10)
    and a working-precision one with step 10^-(dps/2) (1e-17)."""
    from numerics import solver as sv

    tr, fams = area3
    fam = fams[0]
    r0 = fam.points[len(fam.points) // 2].r0
    x, lay = ls.family_solution(fam, r0)

    def system(dps):
        _ctx, base = sv.mp_system("area", 3.0, r0, x, lay.nodes, dps)
        return ls.LimitSystem(base.b, "area", base.params.cs, base.r0, base.layout,
                              fam.root)

    s30, s60 = system(30), system(60)
    J = s30.exact_jacobian([s30.b.num(v) for v in x])
    ctx = s60.b.ctx
    h = ctx.mpf(10) ** -25
    x60 = [ctx.mpf(v) for v in x]
    for j in (0, 2, s60.n - 1):  # c_p's neighbour P0, the multiplier (the pair), a node
        up, down = list(x60), list(x60)
        up[j] += h
        down[j] -= h
        col = [(a - b) / (2 * h) for a, b in zip(s60.evaluate(up).residual,
                                                 s60.evaluate(down).residual)]
        scale = max(abs(c) for c in col)
        # (ctx.mpf: mpmath.mpf would round J's entries to mpmath's global 15 digits)
        worst = max(abs(ctx.mpf(J[i][j]) - col[i]) for i in range(s60.n))
        assert worst < 1e-24 * scale, (j, worst, scale)
