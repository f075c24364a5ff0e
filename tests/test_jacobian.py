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


# -- the Jacobian at the working precision (tangent-linear Taylor recurrences) -----------

def _mp_system(constraint, cs, r0, x, layout, dps):
    ctx = mpmath.MPContext()
    ctx.dps = dps
    b = bk.MPBackend(ctx, TaylorIntegrator(ctx))
    return ctx, sh.ShootingSystem(b, constraint, ctx.mpf(cs), ctx.mpf(r0), layout)


@pytest.mark.parametrize("constraint, cs, r0", [
    ("area", 0.0, 0.5), ("volume", 1.0, 0.7),
    pytest.param("area", 0.5, 1.3, marks=pytest.mark.slow),  # 8 s each
    pytest.param("area", 0.0, 1e-3, marks=pytest.mark.slow)])  # the neck's variable
def test_working_precision_jacobian_matches_differences_at_twice_the_digits(constraint, cs,
                                                                           r0):
    """J, dF/dr0 and dF/dc_s at dps 30 from the tangent-linear Taylor recurrences agree
    with central differences at dps 60 (step 1e-22: truncation ~1e-44, rounding ~1e-38)
    of the same map (same nodes and pole offset) to 1e-27 relative to the column; the
    double-precision variational Jacobian agrees with it to its own accuracy only."""
    out = co.follow_to(constraint, cs, r0)
    x, layout = out.point.x, out.point.layout
    ctx, system = _mp_system(constraint, cs, r0, x, layout, 30)
    xs = [ctx.mpf(v) for v in x]
    ev, J, extra = system.linearise(xs, extra=("r0", "cs"))
    assert max(abs(a - b) for a, b in zip(ev.residual, system.evaluate(xs).residual)) < 1e-28
    ctx60, ref = _mp_system(constraint, cs, r0, x, layout, 60)
    x60 = [ctx60.mpf(v) for v in xs]
    h = ctx60.mpf(10) ** -22
    n = system.n

    def central(system_at, i=None):
        """(F(+h) - F(-h)) / 2h: unknown i moved, or the system ``system_at(+-h)``."""
        ends = []
        for d in (h, -h):
            xx = list(x60)
            if i is not None:
                xx[i] += d
            ends.append(system_at(d).evaluate(xx).residual)
        return [(a - b) / (2 * h) for a, b in zip(*ends)]

    columns = [(J[:, i], central(lambda d: ref, i)) for i in range(n)]
    columns.append((extra["r0"], central(lambda d: ref.at_r0(ref.r0 + d))))
    columns.append((extra["cs"], central(lambda d: sh.ShootingSystem(
        ref.b, constraint, ref.params.cs + d, ref.r0, layout))))
    worst = 0
    for got, want in columns:
        scale = max(1, max(abs(v) for v in want))
        worst = max(worst, max(abs(a - b) for a, b in zip(got, want)) / scale)
    assert worst < 1e-27, mpmath.nstr(worst, 3)
    # the double-precision Jacobian is ~1e-10 off (a check that the comparison can fail)
    Jd = sh.ShootingSystem(bk.FloatBackend(), constraint, cs, r0, layout).linearise(x)[1]
    off = max(abs(float(J[r, c]) - Jd[r, c]) / max(1, abs(float(J[r, c])))
              for r in range(n) for c in range(n))
    assert 1e-16 < off < 1e-8


def test_tangent_tape_sensitivities_of_one_segment():
    """The tangent tape on its own: the sensitivities of an integration over [0.1, 0.9]
    at dps 30 agree with central differences at dps 60 to 1e-29, and its end state with
    the plain integration's to the working precision."""
    from numerics import taylor

    y0, par = ["0.9", "0", "1.8", "0.3", "-0.2", "0", "0", "0", "0"], ["0.4", "0", "0.7"]
    ctx = mpmath.MPContext()
    ctx.dps = 30
    b = bk.MPBackend(ctx, TaylorIntegrator(ctx))
    y1, S = b.integrate_variational([ctx.mpf(v) for v in y0], ctx.mpf("0.1"), ctx.mpf("0.9"),
                                    [ctx.mpf(v) for v in par])
    plain, _seg = b.integrate([ctx.mpf(v) for v in y0], ctx.mpf("0.1"), ctx.mpf("0.9"),
                              [ctx.mpf(v) for v in par])
    assert max(abs(a - b) for a, b in zip(y1, plain)) < 1e-29
    c60 = mpmath.MPContext()
    c60.dps = 60
    integ, h = TaylorIntegrator(c60), c60.mpf("1e-20")
    for j, (kind, i) in enumerate(bk.VARIATIONAL_DIRECTIONS):
        ends = []
        for sign in (1, -1):
            yy, pp = [c60.mpf(v) for v in y0], [c60.mpf(v) for v in par]
            (yy if kind == "state" else pp)[i] += sign * h
            ends.append(integ.integrate(yy, c60.mpf("0.1"), c60.mpf("0.9"), pp)[0])
        for c in range(9):
            fd = (ends[0][c] - ends[1][c]) / (2 * h)
            assert abs(fd - S[c, j]) < 1e-29 * max(1, abs(fd)), (kind, i, c)
    assert len(taylor.tangent_tape(taylor.SHAPE_TAPE, bk.VARIATIONAL_DIRECTIONS).outputs) \
        == 9 * (1 + len(bk.VARIATIONAL_DIRECTIONS))
    with pytest.raises(ValueError, match="directions"):
        taylor.tangent_tape(taylor.SHAPE_TAPE, [("velocity", 0)])


def test_neck_variable_matches_the_arc_length_integration():
    """The equator segment of a small neck in the logarithmic variable u = ln(1 + ell/r0)
    (``taylor.neck_tape``; r0 = 1e-4, dps 30): its end state, its dense solution at three
    arc lengths and its sensitivities agree with the plain integration in ell at dps 60
    (another tape, other steps) to 1e-29 (the sensitivities, up to 1.3e4, to 1e-28
    relative), in less than half the steps; at r0 = 0.5 the segment stays in ell."""
    out = co.follow_to("area", 0.0, 1e-4)
    x, layout = out.point.x, out.point.layout
    systems = {}
    for dps in (30, 60):
        ctx, system = _mp_system("area", 0.0, "1e-4", x, layout, dps)
        xs = [ctx.mpf(v) for v in x]
        y0, t0, t1 = system.segment_start("eq", xs)
        systems[dps] = (ctx, system, (y0, t0, t1, system._par(xs)))
    ctx, s30, args = systems[30]
    c60, s60, args60 = systems[60]
    assert s30.neck("eq") == s30.r0 and s30.neck("pole") is None
    y, seg = s30.b.integrate(*args, True, neck=s30.r0)
    y_ref, seg_ref = s60.b.integrate(*args60, True)  # in ell: no ``neck``
    assert seg.n_steps < 0.5 * seg_ref.n_steps
    assert max(abs(a - b) for a, b in zip(y, y_ref)) < 1e-29
    for t in ("1e-5", "0.01", "0.5"):
        assert max(abs(a - b) for a, b in zip(seg(t), seg_ref(t))) < 1e-29, t
    y_var, S = s30.b.integrate_variational(*args, neck=s30.r0)
    _y, S_ref = s60.b.integrate_variational(*args60)
    assert max(abs(a - b) for a, b in zip(y_var, y_ref)) < 1e-29
    assert max(abs(S[i, j] - S_ref[i, j]) / max(1, abs(S_ref[i, j]))
               for i in range(9) for j in range(len(bk.VARIATIONAL_DIRECTIONS))) < 1e-28
    assert s30.run_segment("eq", [ctx.mpf(v) for v in x])[0] == y  # the system takes it
    wide = co.follow_to("area", 0.0, 0.5).point
    assert _mp_system("area", 0.0, 0.5, wide.x, wide.layout, 30)[1].neck("eq") is None


def test_second_derivative_matches_second_differences_at_twice_the_digits():
    """F_xx[v, w] at dps 30 (``ShootingSystem.second_derivative``: exact Jacobians at 50
    digits differenced along w) against the four-point second difference of the residual
    alone at dps 60 (step 1e-15: truncation and rounding ~1e-30), for two unrelated
    directions: to 1e-26 relative to the largest entry; symmetric in v and w to the
    same; the double-precision one agrees to 1e-5 only (a check that can fail)."""
    out = co.follow_to("area", 0.0, 0.5)
    x, layout = out.point.x, out.point.layout
    ctx, system = _mp_system("area", 0.0, 0.5, x, layout, 30)
    n = system.n
    rng = np.random.default_rng(29)
    v, w = (rng.uniform(-1, 1, n) for _ in range(2))
    xs = [ctx.mpf(t) for t in x]
    got = system.second_derivative(xs, [ctx.mpf(t) for t in v], [ctx.mpf(t) for t in w])
    swapped = system.second_derivative(xs, [ctx.mpf(t) for t in w], [ctx.mpf(t) for t in v])
    c60, ref = _mp_system("area", 0.0, 0.5, x, layout, 60)
    h = c60.mpf(10) ** -15
    F = {}
    for a in (1, -1):
        for b in (1, -1):
            F[a, b] = ref.evaluate([c60.mpf(t) + h * (a * c60.mpf(p) + b * c60.mpf(q))
                                    for t, p, q in zip(x, v, w)]).residual
    want = [(F[1, 1][i] - F[1, -1][i] - F[-1, 1][i] + F[-1, -1][i]) / (4 * h * h)
            for i in range(n)]
    scale = max(abs(t) for t in want)
    assert scale > 1e-3  # a second derivative that is there
    assert max(abs(a - b) for a, b in zip(got, want)) < 1e-26 * scale
    assert max(abs(a - b) for a, b in zip(got, swapped)) < 1e-26 * scale
    fsys = sh.ShootingSystem(bk.FloatBackend(), "area", 0.0, 0.5, layout)
    dbl = fsys.second_derivative(list(x), v, w)
    off = max(abs(a - float(b)) for a, b in zip(dbl, want)) / float(scale)
    assert off < 1e-5, off
