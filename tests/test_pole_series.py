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


def test_pole_offset_past_the_range_of_doubles():
    """s0 = min over the last coefficients of (10^-digits / |c_k|)^(1/k): beyond 10^-308
    the double 10^-digits underflowed (s0 = 0.0 at 330 digits, so the pole segment
    started on the pole and the digit check of every dps >= 306 solve failed; between
    10^-308 and 10^-323 it was a denormal with a few digits).  Now each term is the
    exact law in logarithms there, and the double formula where it is a normal double
    (so every s0 below 300 digits is what it was, bit for bit)."""
    import math

    import mpmath

    from numerics import problem as pb

    ctx = mpmath.MPContext()
    ctx.dps = 1100
    par = pb.Params("area", ctx.zero)(ctx.mpf("-0.56"), ctx.zero)
    coefs = pb.pole_coefficients(ctx.mpf("0.9"), par, lambda n, d: ctx.mpf(n) / d)

    def law(digits):  # the same minimum, every term in mpmath
        N = pb.gen.POLE_ORDER
        out = ctx.mpf(0.25 * 2.0)
        for comp in (pb.I_R, pb.I_TH, pb.I_P, pb.I_Q):
            for k in (N, N - 1, N - 2):
                c = abs(coefs[comp][k])
                if c > 0:
                    out = min(out, (ctx.mpf(10) ** -digits / c) ** (ctx.one / k))
        return out

    for digits in (16, 100, 290, 305, 310, 320, 330, 600, 1000):
        s0 = pb.pole_offset(coefs, digits, 2.0)
        assert s0 > 0 and math.isfinite(s0)
        assert abs(s0 - law(digits)) <= 1e-12 * law(digits), (digits, s0)
    # below the switch the old double formula, unchanged
    k = next(k for k in (12, 11, 10) if coefs[pb.I_R][k] != 0)
    ck = abs(float(coefs[pb.I_R][k]))
    assert pb._series_radius(100, coefs[pb.I_R][k], ck, k) == (10.0 ** -100 / ck) ** (1.0 / k)
