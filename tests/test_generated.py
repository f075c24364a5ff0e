"""The generated module is what the derivation produces (regenerate and diff: slow)."""

import pytest

from numerics import _generated_shape as gen


def test_generated_header_names_its_origin():
    doc = gen.__doc__
    assert "do not edit" in doc and "python -m derivations.generate_shape" in doc
    assert "SymPy" in doc


def test_tape_and_straight_line_code_agree():
    """Both generated forms of the right-hand side give the same numbers."""
    import math

    import mpmath

    from numerics.taylor import TaylorIntegrator

    ctx = mpmath.MPContext()
    ctx.dps = 30
    y = [ctx.mpf(v) for v in ("0.7", "0.1", "1.9", "0.4", "-0.3", "0", "0", "0", "0")]
    par = (ctx.mpf("0.25"), ctx.mpf("-0.5"), ctx.mpf("1.5"))
    q = lambda n, d: ctx.mpf(n) / d  # noqa: E731
    f = gen.rhs(*y, *par, ctx.sin, ctx.cos, q)
    c = TaylorIntegrator(ctx).coefficients(y, par, order=2)
    for i in range(len(y)):
        assert abs(c[i][1] - f[i]) < ctx.mpf(10) ** -28
    ff = gen.rhs(*map(float, y), *map(float, par), math.sin, math.cos, lambda n, d: n / d)
    assert max(abs(a - float(b)) for a, b in zip(ff, f)) < 1e-13


@pytest.mark.slow
def test_regenerate_and_compare():
    from derivations import generate_shape

    text = generate_shape.render(gen.POLE_ORDER)
    with open(gen.__file__) as fh:
        assert fh.read() == text
