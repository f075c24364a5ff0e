"""The generated pole series: the sphere, and the truncation error's order."""

import math

import mpmath

from numerics import _generated_shape as gen
from numerics import problem as pb
from numerics.taylor import TaylorIntegrator


def test_sphere_pole_series_is_sin():
    """c_p = 1, mu = p = c_s = 0 is the unit sphere: r(s) = sin s exactly."""
    coefs = pb.pole_coefficients(mpmath.mpf(1), (0, 0, 0), lambda n, d: mpmath.mpf(n) / d)
    r = coefs[pb.I_R]
    for k, c in enumerate(r):
        exact = 0 if k % 2 == 0 else (-1) ** ((k - 1) // 2) / mpmath.factorial(k)
        assert abs(c - exact) < 1e-14


def test_series_error_order_against_taylor():
    """Series at s vs Taylor integration started much closer to the pole: the gap
    grows like s^(POLE_ORDER+1) (next odd power), fitted slope."""
    ctx = mpmath.MPContext()
    ctx.dps = 40
    q = lambda n, d: ctx.mpf(n) / d  # noqa: E731
    par = (ctx.mpf("-0.3"), ctx.mpf("0.2"), ctx.mpf("0.7"))
    coefs = pb.pole_coefficients(ctx.mpf("1.3"), par, q)
    ti = TaylorIntegrator(ctx)
    s_start = ctx.mpf("1e-4")
    y0 = pb.pole_state(coefs, s_start, ctx.pi)
    errs, ss = [], []
    ell_p = ctx.mpf(2)
    for s in ("0.3", "0.2", "0.14", "0.1"):
        s = ctx.mpf(s)
        y, _, _ = ti.integrate(y0, ell_p - s_start, ell_p - s, par)
        # integrate() moves the absolute integrals; compare the dynamic variables
        ys = pb.pole_state(coefs, s, ctx.pi)
        errs.append(float(max(abs(y[i] - ys[i]) for i in pb.DYNAMIC)))
        ss.append(float(s))
    slope = (math.log(errs[0]) - math.log(errs[-1])) / (math.log(ss[0]) - math.log(ss[-1]))
    expected = gen.POLE_ORDER + 1 if gen.POLE_ORDER % 2 == 0 else gen.POLE_ORDER + 2
    assert abs(slope - expected) < 1.0, (slope, errs)
