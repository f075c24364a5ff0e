"""Turning points of the fold curves (branch points, cusps) at the working precision
(numerics/branches/turning.py; docs/branches.md, "Fold curves")."""

import mpmath
import numpy as np
import pytest

from numerics import backends as bk
from numerics import shooting as sh
from numerics.branches import fold_curves as fc
from numerics.branches import turning as tu
from numerics.branches.store import shared_runs
from numerics.branches.studies import fold_curves_from
from numerics.branches.trace import trace_branches
from numerics.taylor import TaylorIntegrator


def _seeds(constraint, cs, lo, hi, cache):
    bs = trace_branches(constraint, cs, refine=False,
                        runs_cache=shared_runs(constraint, cs, cache))
    _starts, curves = fold_curves_from(constraint, cs, bs.folds, bs.all_points, lo, hi)
    seeds = []
    turns = fc.turning_points(curves, seeds=seeds)
    return turns, seeds


def _pick(turns, seeds, kind, cs):
    for t, s in zip(turns, seeds):
        if t["kind"] == kind and abs(t["cs"] - cs) < 1e-5:
            return t, s
    raise AssertionError(f"no {kind} near c_s = {cs}: {[(t['kind'], t['cs']) for t in turns]}")


def _system(constraint, out, z, ctx):
    n = len(z) - 2
    b = bk.MPBackend(ctx, TaylorIntegrator(ctx))
    return sh.ShootingSystem(b, constraint, ctx.mpf(z[n + 1]), ctx.mpf(z[n]), out["layout"])


def _singular_values(M, ctx):
    return sorted(ctx.svd_r(ctx.matrix(M.tolist()), compute_uv=False))


@pytest.mark.slow  # 80 s: two refinements at 41 and 51 digits
def test_branch_point_at_the_working_precision(shared_cache):
    """Fixed area, the branch point where the isola merges with the sphere's curve
    (double precision: c_s = 2.7301345134, r0 to 4.8 digits).  Refined at dps 30 and 40:
    the two agree to 30 digits in c_s and r0 (the claim).  Independent witness, by an SVD
    that knows nothing of the bordered test functions: at the refined point [F_x | F_r0]
    (n x (n + 1)) has rank n - 1 -- F_x singular and F_r0 in its range -- to the working
    precision, while moving r0 by 1e-20 raises its smallest singular value well above
    that (the check can fail)."""
    turns, seeds = _seeds("area", 3, 2.0, 3.5, shared_cache)
    t, seed = _pick(turns, seeds, "branch point", 2.7301345)
    checked = tu.refine_checked("area", "branch point", seed, 30)
    assert checked["refined"] and checked["cs_digits"] >= 25 and checked["r0_digits"] >= 25
    # the double-precision turn was right to its claimed digits
    assert abs(float(checked["cs"]) - t["cs"]) < 10 ** -t["digits"]
    assert abs(float(checked["r0"]) - t["r0"]) < 10 ** -t["r0_digits"]
    out = tu.refine("area", "branch point", seed, 30)
    ctx = mpmath.MPContext()
    ctx.dps = out["wp"]
    z = out["z"]
    n = len(z) - 2

    def smallest(zz):  # the smallest of the n singular values, relative to the largest
        system = _system("area", out, zz, ctx)
        _ev, J, extra = system.linearise(list(zz[:n]), extra=("r0",))
        s = _singular_values(np.column_stack([J, extra["r0"]]), ctx)
        return s[0] / s[-1]

    moved = z.copy()
    moved[n] += ctx.mpf(10) ** -20
    s_at, s_moved = smallest(z), smallest(moved)
    assert s_at < 1e-33, s_at
    assert s_moved > 1e-24, s_moved


@pytest.mark.slow  # 4 min: two refinements, the cusp's F_xx at 1.5 wp
def test_cusp_at_the_working_precision(shared_cache):
    """Fixed volume, the cusp where r^v_03 and the S-bend's minimum meet (double
    precision: c_s = 2.820247).  Refined at dps 20 and 30 (agreement >= 18 digits in c_s
    and r0).  Independent witness from residuals alone (no Jacobian, no bordering): at
    the cusp the fold's quadratic coefficient vanishes, so w^T F(x* + t v) + w^T F(x* -
    t v) (= a t^2 + O(t^4)) is O(t^4); at the same point with c_s moved off the cusp a
    is of order one."""
    turns, seeds = _seeds("volume", 2.55, 2.0, 3.0, shared_cache)
    t, seed = _pick(turns, seeds, "cusp", 2.820247)
    lo = tu.refine("volume", "cusp", seed, 20)
    hi = tu.refine("volume", "cusp", seed, 30)
    for key in ("cs", "r0"):
        assert tu.agreement_digits(lo[key], hi[key], 20) >= 18, (key, lo[key], hi[key])
    assert abs(float(hi["cs"]) - t["cs"]) < 10 ** -t["digits"]
    ctx = mpmath.MPContext()
    ctx.dps = hi["wp"]
    z = hi["z"]
    n = len(z) - 2
    system = _system("volume", hi, z, ctx)
    _ev, J, _extra = system.linearise(list(z[:n]))
    U, S, V = ctx.svd_r(ctx.matrix(J.tolist()))
    k = min(range(n), key=lambda i: S[i])
    assert S[k] / max(S) < 1e-28
    v = [V[k, j] for j in range(n)]
    w = [U[i, k] for i in range(n)]

    def quadratic(sys_):
        t_ = ctx.mpf(10) ** -6
        total = 0
        for sign in (1, -1):
            x = [z[i] + sign * t_ * v[i] for i in range(n)]
            total += sum(wi * fi for wi, fi in zip(w, sys_.evaluate(x).residual))
        return total / t_ ** 2

    a_cusp = quadratic(system)
    off = sh.ShootingSystem(system.b, "volume", system.params.cs + ctx.mpf("0.01"),
                            system.r0, hi["layout"])
    # off the cusp the residual itself is O(0.01): subtract it to see the quadratic term
    base = sum(wi * fi for wi, fi in zip(w, off.evaluate(list(z[:n])).residual))
    a_off = quadratic(off) - 2 * base / ctx.mpf(10) ** -12
    assert abs(a_cusp) < 1e-9, a_cusp
    assert abs(a_off) > 1e-4, a_off


def test_turning_point_kind_is_checked():
    with pytest.raises(ValueError, match="kind"):
        tu.locate_double("area", "saddle", None)


def test_agreement_digits():
    assert tu.agreement_digits(mpmath.mpf("2.5"), mpmath.mpf("2.5000001"), 30) == \
        pytest.approx(7.4, abs=0.05)
    assert tu.agreement_digits(mpmath.mpf(1), mpmath.mpf(1), 30) == 30.0


def test_claimed_digits_are_printed_with_one_guard_digit():
    from numerics.cli.commands import _claimed

    assert _claimed("2.37914388495086986607498585172", 30.0) == \
        "2.379143884950869866074985851720"  # 30 claimed + 1 guard
    assert _claimed("0.430377576750527729805293321434", 12.3) == "0.43037757675053"


@pytest.mark.slow  # ~1 min
def test_folds_command_at_the_working_precision(tmp_path):
    """`folds --dps 20` from c_s = 2.4 over [2.3, 2.5] (fixed volume): the branch point
    with its 20 digits checked at dps 30, in the JSON and in the printed line."""
    import json
    import subprocess
    import sys

    args = [sys.executable, "-m", "numerics.cli", "folds", "--constraint", "volume",
            "--cs", "2.4", "--cs-from", "2.3", "--cs-to", "2.5", "--dps", "20"]
    run = subprocess.run(args + ["--json"], capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-2000:]
    (t,) = json.loads(run.stdout)["turning_points"]
    wp = t["working_precision"]
    assert wp["refined"] and wp["cs_digits"] >= 19 and wp["r0_digits"] >= 19, wp
    # the 30-digit value of docs/branches.md (a printed number, compared as such)
    assert wp["cs"][:20] == "2.379143884950869866"
    bad = subprocess.run(args[:-1] + ["5"], capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "dps" in bad.stderr


def test_a_refined_point_far_from_the_double_turn_is_refused():
    """dps and dps + 10 started from the same double point agree on whatever solution of
    the extended system they converge to: the refined turn must also lie within the
    double-precision turn's claimed digits, else it is not reported as refined."""
    from numerics.branches.studies import _not_the_turn

    t = {"cs": 2.730134513432719, "digits": 8.5, "r0": 0.40098265925, "r0_digits": 4.8}
    near = {"cs": "2.73013451343270726110167631010", "r0": "0.400982659432530362059"}
    assert _not_the_turn(t, near) == ""
    far = dict(near, cs="2.7302")
    assert "cs" in _not_the_turn(t, far)
    assert "r0" in _not_the_turn(t, dict(near, r0="0.4012"))
