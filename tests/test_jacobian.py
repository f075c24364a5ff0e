"""The exact shooting Jacobian (variational equations) against finite differences."""

import mpmath
import numpy as np
import pytest

from numerics import backends as bk
from numerics import continuation as co
from numerics import shooting as sh
from numerics.taylor import TaylorIntegrator


def _mp_central_jacobian(constraint, cs, r0, x, layout, dps=40, extra=()):
    """Central differences at 40 digits (step 1e-12): error ~1e-24, far below double."""
    ctx = mpmath.MPContext()
    ctx.dps = dps
    b = bk.MPBackend(ctx, TaylorIntegrator(ctx))

    def residual(xx, r0_=r0, cs_=cs):
        system = sh.ShootingSystem(b, constraint, ctx.mpf(cs_), ctx.mpf(r0_), layout)
        return system.evaluate(xx).residual

    def diff(a, b):  # differenced at 40 digits, then rounded
        return np.array([float((u - v) / (2 * h)) for u, v in zip(a, b)])

    h = ctx.mpf("1e-12")
    x = [ctx.mpf(v) for v in x]
    cols = []
    for i in range(len(x)):
        xp, xm = list(x), list(x)
        xp[i] += h
        xm[i] -= h
        cols.append(diff(residual(xp), residual(xm)))
    out = {"J": np.array(cols).T}
    for name in extra:
        kw = {"r0": lambda d: {"r0_": r0 + d}, "cs": lambda d: {"cs_": cs + d}}[name]
        out[name] = diff(residual(x, **kw(h)), residual(x, **kw(-h)))
    return out


@pytest.mark.parametrize("constraint, cs, r0", [("area", 0.0, 0.5), ("volume", 1.0, 1.3)])
def test_variational_jacobian_matches_high_precision_differences(constraint, cs, r0):
    out = co.follow_to(constraint, cs, r0)
    x, layout = out.point.x, out.point.layout
    system = sh.ShootingSystem(bk.FloatBackend(), constraint, cs, r0, layout)
    _ev, J, extra = system.linearise(x, extra=("r0", "cs"))
    ref = _mp_central_jacobian(constraint, cs, r0, x, layout, extra=("r0", "cs"))
    scale = np.abs(ref["J"]).max()
    assert np.abs(J - ref["J"]).max() / scale < 1e-10
    for name in ("r0", "cs"):
        assert np.abs(extra[name] - ref[name]).max() / np.abs(ref[name]).max() < 1e-9
    # the old forward differences are ~1e-6 off: the exact Jacobian is what Newton's
    # chord at working precision contracts with
    fd = np.array(sh._fd_jacobian(system, x, system.evaluate(x)))
    assert np.abs(fd - ref["J"]).max() / scale > 1e3 * np.abs(J - ref["J"]).max() / scale


def test_fixed_unknown_and_many_node_jacobians():
    """r0 as an unknown (folds) and a 13-node layout (the disc side) against differences."""
    out = co.follow_to("area", 0.5, 1.40)
    x, layout = out.point.x, out.point.layout
    assert len(layout.nodes) > 5
    base = sh.ShootingSystem(bk.FloatBackend(), "area", 0.5, 1.40, layout)
    ev = base.evaluate(x)
    J = base.jacobian(x, ev)
    fd = np.array(sh._fd_jacobian(base, x, ev))
    assert np.abs(J - fd).max() / np.abs(J).max() < 1e-4
    fixed = sh.FixedUnknownSystem(base, 1, x[1])
    y = list(x)
    y[1] = 1.40
    Jf = fixed.jacobian(y, fixed.evaluate(y))
    fdf = np.array(sh._fd_jacobian(fixed, y, fixed.evaluate(y)))
    assert np.abs(Jf[:, 1] - fdf[:, 1]).max() / np.abs(fdf[:, 1]).max() < 1e-4
    assert np.abs(Jf - fdf).max() / np.abs(Jf).max() < 1e-4


def test_sparse_factor_matches_dense(monkeypatch):
    """The sparse LU (used above linear.SPARSE_MIN unknowns) solves the same systems
    as the dense one: the Jacobian, its bordered continuation form, a replaced column."""
    from numerics import linear

    out = co.follow_to("area", 0.5, 1.40)
    x, layout = out.point.x, out.point.layout
    system = sh.ShootingSystem(bk.FloatBackend(), "area", 0.5, 1.40, layout)
    _ev, Jd, extra = system.linearise(x, extra=("r0",))
    monkeypatch.setattr(linear, "SPARSE_MIN", 0)
    _ev, Js, extra_s = system.linearise(x, extra=("r0",))
    assert linear.issparse(Js) and not linear.issparse(Jd)
    scale = np.abs(Jd).max()
    assert np.abs(linear.dense(Js) - Jd).max() < 1e-14 * scale  # duplicates summed
    rng = np.random.default_rng(1)
    b = rng.standard_normal(Jd.shape[0])
    xd = np.linalg.solve(Jd, b)
    assert np.abs(linear.solve(Js, b) - xd).max() < 1e-9 * np.abs(xd).max()
    row = rng.standard_normal(Jd.shape[0] + 1)
    Bd, Bs = linear.bordered(Jd, extra["r0"], row), linear.bordered(Js, extra_s["r0"], row)
    b1 = rng.standard_normal(Jd.shape[0] + 1)
    y = np.linalg.solve(linear.dense(Bd), b1)
    assert np.abs(linear.Factor(Bs).solve(b1) - y).max() < 1e-9 * np.abs(y).max()
    Cd, Cs = linear.with_column(Jd, 2, extra["r0"]), linear.with_column(Js, 2, extra["r0"])
    assert np.abs(linear.dense(Cs) - Cd).max() < 1e-14 * scale
    with pytest.raises(np.linalg.LinAlgError):
        linear.Factor(linear.with_column(Js, 2, np.zeros(Jd.shape[0]))).solve(b)
