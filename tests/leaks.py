"""The leak check the tests share: does a working-precision output see every digit of a
real input?

A re-solve at more digits with the same inputs through the same code cannot see an input
rounded to a double on the way, or a formula evaluated with cancellation.  This check
perturbs one real input x by x * k * 10^-e (k = 0, 1, 2; e = dps - 6 by default, and
above 17 so that the input's double view does not change) and asks that each output move
by the same amount twice -- a finite difference that agrees with a second one -- and by
much more than the output's last digit.  An input rounded to a double anywhere on the path
leaves the output unmoved; a cancellation makes the two differences disagree.
"""

from __future__ import annotations

from fractions import Fraction

import mpmath

from asymptotics.inputs import exact_real


def decimal_text(q: Fraction, digits: int) -> str:
    """A Fraction with a terminating decimal expansion (or rounded to ``digits``
    significant digits) as a plain decimal string."""
    ctx = mpmath.MPContext()
    ctx.dps = digits + 5
    return ctx.nstr(ctx.mpf(q.numerator) / q.denominator, digits, min_fixed=-30,
                    max_fixed=30, strip_zeros=True)


def perturbed(text: str, k: int, e: int) -> str:
    """``text`` times (1 + k 10^-e), exactly (a decimal if ``text`` is one, else an
    expression of the grammar of ``asymptotics.inputs``)."""
    x = exact_real("x", text)
    if k == 0:
        return str(x)
    if x.fraction is not None:
        q = x.fraction * (1 + Fraction(k, 10**e))
        return decimal_text(q, len(str(q.numerator)) + e + 5)
    return f"({text})*(1+{k}e-{e})"


def value(v, ctx):
    """An output (mpf, string of digits, float) as an mpf of ``ctx``."""
    if isinstance(v, str):
        return ctx.mpf(v)
    if type(v).__name__ == "mpf":
        return ctx.mpf(v)
    return ctx.mpf(repr(float(v)))


def check_moves(f, inputs: dict, name: str, keys, dps: int, *, e: int | None = None,
                digits: float | None = None):
    """Assert that every output ``keys`` of ``f(**inputs)`` moves linearly with the real
    input ``name``.

    ``f`` returns a dict; ``inputs[name]`` is a decimal string or an expression.
    ``digits``: the correct digits the outputs claim (default dps).  Each output y must
    satisfy, with d1 = y(x + h) - y(x) and d2 = y(x + 2h) - y(x + h):
    |d1| > 10 noise and |d2 - d1| <= 0.05 |d1| + 4 noise, where noise = |y| 10^-digits
    (a unit of the last claimed digit): an output whose relative sensitivity is above
    about 10^-5 is seen to move.  Returns {key: (d1 relative to h x)} for reports.
    """
    e = dps - 6 if e is None else e
    assert e > 17, "the perturbation must stay below the double view's resolution"
    digits = dps if digits is None else digits
    outs = [f(**{**inputs, name: perturbed(inputs[name], k, e)}) for k in (0, 1, 2)]
    ctx = mpmath.MPContext()
    ctx.dps = dps + 20
    x = exact_real(name, inputs[name]).at(ctx)
    h = x * ctx.mpf(10) ** -e
    report = {}
    for key in keys:
        y0, y1, y2 = (value(o[key], ctx) for o in outs)
        d1, d2 = y1 - y0, y2 - y1
        noise = max(abs(y0), ctx.mpf(10) ** -(dps + 5)) * ctx.mpf(10) ** -digits
        sensitivity = d1 / h
        report[key] = sensitivity
        assert abs(d1) > 10 * noise, (
            f"{key} did not move with {name} (d1 = {ctx.nstr(d1, 3)}, noise "
            f"{ctx.nstr(noise, 3)}): an input rounded on the way?")
        assert abs(d2 - d1) <= 0.05 * abs(d1) + 4 * noise, (
            f"{key}: the two finite differences in {name} disagree ({ctx.nstr(d1, 6)} vs "
            f"{ctx.nstr(d2, 6)}): cancellation or noise")
    return report
