"""Folds of the branch from the sphere against the paper's Table I (printed, rounded)."""

import pytest

from numerics import branches


@pytest.fixture(scope="module")
def branch_cs3():
    return branches.trace("area", 3.0, 0.2)


def test_table_i_folds_at_cs_3(branch_cs3):
    """Table I, c_s = 3 (printed to two decimals): r^a_01 = 0.55, r^a_02 = 1.17."""
    folds = branch_cs3.folds
    assert [f["kind"] for f in folds] == ["minimum of r0", "maximum of r0"]
    assert round(folds[0]["r0"], 2) == 0.55
    assert round(folds[1]["r0"], 2) == 1.17


def test_passing_a_fold_does_not_jump_branches(branch_cs3):
    """Along the path, on both sides of both folds, h_B and f0 obey f0 = 8 pi dh_B/dr0
    step by step (trapezoid rule): a jump to another branch would break it.  The two
    steps that straddle a turn are left out: there h_B(r0) has a square-root cusp and
    the trapezoid rule in r0 does not apply.  Elsewhere the rule's own error is
    O(dr0^3) on the continuation's coarse steps (measured at most 0.11 relative, at
    the first step off the sphere); a jump to another branch is an O(1) error."""
    import math

    pts = branch_cs3.points
    worst = 0.0
    turns = {i for i in range(1, len(pts) - 1)
             if (pts[i].r0 - pts[i - 1].r0) * (pts[i + 1].r0 - pts[i].r0) < 0}
    for k, (a, b) in enumerate(zip(pts, pts[1:])):
        if k in turns or k + 1 in turns:
            continue
        dh = b.energy - a.energy
        trap = (a.force + b.force) / 2 / (8 * math.pi) * (b.r0 - a.r0)
        worst = max(worst, abs(dh - trap) / max(abs(dh), 1e-3))
    assert worst < 0.2, worst
    rs = [p.r0 for p in pts]
    assert min(rs[: len(rs) // 2]) < 0.56 and max(rs) > 1.17 and rs[-1] <= 0.2 + 1e-12
