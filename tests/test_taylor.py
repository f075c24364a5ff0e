"""The Taylor integrator: exact solution, convergence order, precision."""

import math

import mpmath
import pytest

from numerics import taylor
from numerics.taylor import TaylorIntegrator


def sphere_state(ctx, ell, cs=0):
    """Sphere of radius 1 from the equator: r = cos ell, Theta = ell + pi/2 (exact)."""
    kappa = 2 - cs
    return [ctx.cos(ell), ctx.sin(ell), ell + ctx.pi / 2, kappa * ctx.cos(ell), ctx.zero,
            ctx.sin(ell), ctx.sin(ell) * 3 / 2 - ctx.sin(ell) ** 3 / 2,
            (kappa + cs) / 2 * ctx.sin(ell),
            kappa**2 / 4 * ctx.sin(ell)]


def sphere_params(cs):
    return (cs * (1 - cs / 2), 0, cs)  # area constraint multiplier that keeps the sphere


@pytest.mark.parametrize("dps", [15, 30, 60, 120])
def test_sphere_to_working_precision(dps):
    ctx = mpmath.MPContext()
    ctx.dps = dps
    ti = TaylorIntegrator(ctx)
    cs = ctx.mpf(1) / 3
    T = ctx.mpf("1.2")
    y, _, _ = ti.integrate(sphere_state(ctx, ctx.zero, cs), 0, T, sphere_params(cs))
    exact = sphere_state(ctx, T, cs)
    err = max(abs(a - b) for a, b in zip(y, exact))
    assert err < ctx.mpf(10) ** (-(dps - 2))


@pytest.mark.parametrize("order", [4, 6])
def test_convergence_order(order):
    """Fixed-step Taylor of order N has global error O(h^N): fitted slope of log error."""
    ctx = mpmath.MPContext()
    ctx.dps = 40
    ti = TaylorIntegrator(ctx, order=order)
    T = ctx.mpf(1)
    errs, hs = [], []
    for n in (8, 16, 32, 64):
        h = float(T) / n
        y, _, _ = ti.integrate(sphere_state(ctx, ctx.zero), 0, T, sphere_params(0),
                               fixed_step=h)
        exact = sphere_state(ctx, T)
        errs.append(float(max(abs(a - b) for a, b in zip(y[:5], exact[:5]))))
        hs.append(h)
    slope = (math.log(errs[-1]) - math.log(errs[0])) / (math.log(hs[-1]) - math.log(hs[0]))
    assert abs(slope - order) < 0.35, (slope, errs)


def test_dense_output_matches_endpoint():
    ctx = mpmath.MPContext()
    ctx.dps = 30
    ti = TaylorIntegrator(ctx)
    y, seg, n = ti.integrate(sphere_state(ctx, ctx.zero), 0, ctx.mpf("1.3"), sphere_params(0),
                             dense=True)
    for t in ("0.1", "0.77", "1.3"):
        tt = ctx.mpf(t)
        assert abs(seg(tt)[0] - ctx.cos(tt)) < ctx.mpf(10) ** -28


@pytest.mark.parametrize("dps", [30, 100])
def test_series_cut_where_converged(dps):
    """A step much shorter than the convergence radius (the sphere's is pi/2 from the
    equator; a step of 1e-3) stops at the order where the series has converged -- far
    below the full order -- and still lands on the exact sphere to the working
    precision; the full order gives the same end state to 2^-(prec + 8)."""
    ctx = mpmath.MPContext()
    ctx.dps = dps
    ti = TaylorIntegrator(ctx)
    cs = ctx.mpf(1) / 3
    y0 = [ti._to_fix(v) for v in sphere_state(ctx, ctx.mpf("0.4"), cs)]
    par = [ti._to_fix(ctx.mpf(v)) for v in sphere_params(cs)]
    tail = 1 << (ti.fbits - ctx.prec - taylor.TAIL_GUARD_BITS)
    cut = ti.coefficients_fixed(y0, par, 1e-3, ti.order, tail)
    full = ti.coefficients_fixed(y0, par, 1e-3, ti.order)
    n_cut = len(cut[0]) - 1
    assert n_cut < ti.order / 2 and len(full[0]) - 1 == ti.order
    assert all(a == b for ca, cf in zip(cut, full) for a, b in zip(ca, cf))  # same orders
    one = 1 << ti.fbits
    for ca, cf in zip(cut, full):
        assert abs(sum(ca) - sum(cf)) < one >> (ctx.prec + 8)  # the end states at tau = 1
    y, _, _ = ti.integrate(sphere_state(ctx, ctx.mpf("0.4"), cs), ctx.mpf("0.4"),
                           ctx.mpf("0.401"), sphere_params(cs))
    exact = sphere_state(ctx, ctx.mpf("0.401"), cs)
    assert max(abs(a - b) for a, b in zip(y, exact)) < ctx.mpf(10) ** (-(dps - 1))
