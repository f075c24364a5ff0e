"""Deflation (numerics.branches.deflation): the deflated Newton step on a system with
two known roots, the rediscovery of a traced branch that is left out of the deflated
set, and the fixed-area isola (found by fold-curve continuation, tests/test_phase.py)
found again at fixed r0 by a method that knows nothing of fold curves."""

import json

import mpmath
import numpy as np
import pytest

from numerics import branches
from numerics.branches import deflation as df


class _Backend:
    @staticmethod
    def solve(J, F):
        return list(np.linalg.solve(np.array(J), np.array(F)))

    @staticmethod
    def residual_scale(x):
        return 1.0


class _Ev:
    def __init__(self, residual):
        self.residual = residual


class _Parabola:
    """F(x, y) = (x^2 - 1, y - x): roots (1, 1) and (-1, -1)."""

    b = _Backend()

    def evaluate(self, x):
        return _Ev([x[0] ** 2 - 1, x[1] - x[0]])

    def jacobian(self, x, ev):
        return [[2 * x[0], 0.0], [-1.0, 1.0]]


def test_deflated_newton_leaves_the_known_root_for_the_other():
    """From next to (1, 1), plain Newton returns to it; with (1, 1) deflated the same
    start converges to (-1, -1), and with both deflated it finds nothing."""
    system = _Parabola()
    start = [1.2, 0.9]
    x, status = df.deflated_newton(system, start, [])
    assert status == "converged" and np.allclose(x, [1, 1], atol=1e-12)
    x, status = df.deflated_newton(system, start, [np.array([1.0, 1.0])])
    assert status == "converged" and np.allclose(x, [-1, -1], atol=1e-12)
    _x, status = df.deflated_newton(system, start, [np.array([1.0, 1.0]),
                                                    np.array([-1.0, -1.0])], max_iter=30)
    assert status != "converged"


@pytest.fixture(scope="module")
def area3(shared_trace):
    return shared_trace("area", 3.0)


def test_deflation_rediscovers_the_branches_left_out(area3):
    """Fixed area, c_s = 3, r0 = 0.7: three traced shapes (the first branch between the
    folds, the piece beyond r^a_02, and the curve from r0 -> 0).  With only the first
    branch known (deflated) and the search started next to it, deflation finds the other
    two -- the same shapes as the trace, to 1e-9 in the head unknowns -- and no more."""
    known = df.traced_roots(area3, 0.7)
    assert len(known) == 3
    first = [k for k in known if k.origin == "traced: curve 0 piece 1"]
    assert len(first) == 1
    # (started from the first shape on the standard nodes: deflated Newton depends on the
    # layout, and a traced shape's nodes are wherever the continuation left them -- from
    # the 0.7.0 trace's layout both shapes were found, from the 0.8.0 one's only one)
    std = df.on_standard_nodes("area", 3.0, first[0])
    new = df.search_at("area", 3.0, 0.7, first,
                       starts=[df.nudged(std, size) for size in df.NUDGES])
    assert len(new) == 2
    others = [k for k in known if k is not first[0]]
    for k in others:
        assert min(np.max(np.abs(n.head - k.head)) for n in new) < 1e-9, k.origin
    for n in new:
        assert abs(n.q["area"] - 1) < 1e-10


@pytest.mark.slow  # 50 s; test_deflation_rediscovers_the_branches_left_out stays in the default set
def test_branches_search_finds_the_isola(tmp_path, capsys):
    """Fixed area, c_s = 2.6, r0 = 0.5 (`ringvesicle branches --search-r0 0.5`): the traced
    curves have one shape there; deflation finds the two shapes of the isola, the lower
    with h_B = 0.121516411194 -- the value the phase map's isola run gives (the same 12
    digits at dps 20 and 30, tests/test_phase.py) -- below the traced shape's
    0.128653371232, and both free of self-contact."""
    from numerics.cli import main

    argv = ["branches", "--constraint", "area", "--cs", "2.6", "--no-refine", "--json",
            "--search-r0", "0.5", "--cache", str(tmp_path)]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    (row,) = data["search"]["rows"]
    assert row["traced"] == 1 and row["traced_energies"][0] == pytest.approx(
        0.128653371232, abs=1e-9)
    energies = sorted(n["energy"] for n in row["new"])
    assert len(energies) == 2 and all(n["physical"] for n in row["new"])
    assert energies[0] == pytest.approx(0.121516411194, abs=1e-9)
    assert energies[0] < row["traced_energies"][0] < energies[1]
    assert data["search"]["summary"].startswith("2 shape(s) on none of the traced curves")


@pytest.mark.slow  # 38 s
def test_the_four_bead_curve_joins_at_the_fold_curves_branch_point(tmp_path):
    """Fixed volume, c_s = 2^(4/3), r0 = 0.325: deflation finds two shapes on none of the
    traced curves (one curve, from r0 -> 0 to a fold and back).  Its fold, continued in
    c_s (``fold_curves``), turns at a branch point c_s = 2.5567751 -- the branch point the
    fold curves from the *traced* folds reach (docs/guide.md, "Fold curves"): there the new
    curve joins the curve from r0 -> 0.  Two methods, one number."""
    from numerics.branches import fold_curves as fc

    cs = 2 ** (4 / 3)
    bs = branches.trace_branches("volume", cs, refine=False,
                                 runs_cache=branches.shared_runs("volume", cs, tmp_path))
    known = df.traced_roots(bs, 0.325)
    new = df.search_at("volume", cs, 0.325, known)
    assert len(known) == 1 and len(new) == 2
    assert all(n.q["z_contact"] > 0 for n in new)
    pts, info = df._trace_through("volume", cs, new[0])
    assert [e["kind"] for e in info["ends"]] == ["max_constriction", "max_constriction"]
    (fold,) = info["folds"]
    i = max(range(len(pts)), key=lambda k: pts[k].r0)
    start = fc.locate_fold("volume", cs, pts[i])
    assert abs(start.r0 - fold["r0"]) < 1e-3 and start.residual < 1e-12
    up = fc.follow_fold("volume", start, 1.0, cs_min=2.4, cs_max=2.6, r_max=2.0)
    turns = fc.turning_points([up])
    assert turns and turns[0]["kind"] == "branch point"
    assert abs(turns[0]["cs"] - 2.5567751) < 1e-6


@pytest.mark.slow  # ~3 min
def test_the_four_bead_fold_refined_at_two_precisions(tmp_path):
    """Issue 29.3: the fold of the four-bead curve (fixed volume, c_s = 2.4; found by
    deflation at r0 = 0.275) refined at the working precision, as the traced curves' folds
    are: dps 20 and 30 agree to 20 digits, and the fold lies above r0 = 0.32235, where two
    shapes still exist (0.7.0 quoted the sampled extreme 0.32222; the parabola through the
    path points said 0.32242 with 3.9 digits)."""
    bs = branches.trace_branches("volume", 2.4, refine=False,
                                 runs_cache=branches.shared_runs("volume", 2.4, tmp_path))
    folds = {}
    for dps in (20, 30):
        out = df.search("volume", 2.4, bs, [0.275], refine_dps=dps)
        (curve,) = out["curves"]
        (fold,) = curve["folds"]
        assert fold["refined"] and fold["kind"] == "maximum of r0"
        folds[dps] = fold
    a, b = (mpmath.mpf(folds[d]["r0"]) for d in (20, 30))
    assert abs(a - b) < mpmath.mpf(10) ** -19 * b
    assert 0.32235 < float(b) < 0.32242
