"""Newton on a shooting system, at any precision: the chord with the double-precision
Jacobian (mixed-precision iterative refinement), a working-precision Jacobian when the
chord gains too slowly, and the precision ladder (``newton_ladder``).

A system here is anything with ``b`` (its backend), ``n``, ``evaluate(x)`` ->
``shooting.Evaluation`` and ``jacobian(x, evaluation)``: ``shooting.ShootingSystem``,
``shooting.FixedUnknownSystem``, ``branches.limit_shapes.LimitSystem``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import linear
from .shooting import Evaluation, ShootingSystem


@dataclass
class NewtonOutcome:
    x: list
    evaluation: Evaluation | None
    converged: bool
    iterations: int
    status: str
    step_norm: object
    jacobian: list | None = None
    exact_jacobians: int = 0  # exact working-precision Jacobians taken (tangent tape)


# Above this many unknowns a working-precision Jacobian is factored in double
# precision (an O(n^3) LU in mpmath would dominate); the residual stays at wp,
# so this is iterative refinement gaining ~(16 - log10 cond) digits a step.
DENSE_WP_LIMIT = 40


def _size(J) -> int:
    return J.shape[0] if hasattr(J, "shape") else len(J)


def _double_lu(J):
    """LU in double of a Jacobian at any precision (dense list of rows, ndarray or
    sparse)."""
    if isinstance(J, linear.ObjectSparse):
        return linear.Factor(J.to_double())
    if linear.issparse(J) or isinstance(J, np.ndarray):
        return linear.Factor(J)
    return linear.Factor(np.array([[float(v) for v in row] for row in J]))


# Below this a residual is scaled by a power of two before it becomes a double (an
# exact scaling): 10^-308 is where doubles end, and a dps-300 solve's last residuals
# (1e-310 .. 1e-330) lost their bits as denormals, or became 0.
TINY_RESIDUAL = 2.0 ** -900


def _double_rhs(b, residual):
    """(-residual as doubles, the power of two they were divided by): the right-hand
    side of a correction solved in double, with every bit a double holds however small
    the residual (a linear solve scales exactly by a power of two)."""
    big = b.norm(residual)
    scale = 1
    if 0 < big < TINY_RESIDUAL and hasattr(b, "ctx"):
        scale = b.ctx.ldexp(b.ctx.one, int(b.ctx.frexp(big)[1]))
        residual = [f / scale for f in residual]
    return np.array([float(-f) for f in residual]), scale


# A Jacobian from the tangent-linear Taylor tape costs about this many residual
# evaluations at the same precision (measured 20-35 at dps 30, 9 unknowns;
# docs/working_precision_jacobian.md): above DENSE_WP_LIMIT unknowns it is taken where
# the chord, at its measured contraction, would need more passes than that.
EXACT_JACOBIAN_COST = 30
# The inner refinement of a solve with an exact Jacobian above DENSE_WP_LIMIT unknowns
# (factored in double, residuals at wp) stops after this many corrections, or when a
# correction shrinks by less than REFINE_MIN_GAIN.
REFINE_MAX_STEPS = 60
REFINE_MIN_GAIN = 0.5


class _ExactSolve:
    """Corrections with an exact working-precision Jacobian J: mpmath's LU (factored
    once) up to DENSE_WP_LIMIT unknowns; above, J factored in double and each solve
    refined at the working precision (r = b - J dx with J's own wp entries: iterative
    refinement, Higham, *Accuracy and Stability of Numerical Algorithms*, ch. 12).  The
    refinement gains ~(16 - log10 cond) digits a correction, against the chord's
    ~(13 - log10 cond) with the integrated double Jacobian, and costs a product with J,
    not a residual."""

    def __init__(self, b, J):
        self.b, self.J = b, J
        self.n = _size(J)
        if self.n <= DENSE_WP_LIMIT:
            self.A = b.ctx.matrix([list(row) for row in J])
            self.lu = None
        else:
            self.lu = _double_lu(J)
        self.inner_steps = 0

    def _dot(self, v):
        return list(self.J.dot(np.array(v, dtype=object)))

    def solve(self, rhs, tol):
        """x with J x = rhs (lists of mpf), refined until its corrections are below tol
        relative to x (or stop shrinking)."""
        b = self.b
        if self.lu is None:
            return list(b.ctx.lu_solve(self.A, b.ctx.matrix(rhs)))
        x = [b.zero] * self.n
        r = list(rhs)
        last = None
        for _ in range(REFINE_MAX_STEPS):
            d, scale = _double_rhs(b, [-t for t in r])
            d = [b.num(float(v)) * scale for v in self.lu.solve(d)]
            x = [a + c for a, c in zip(x, d)]
            self.inner_steps += 1
            size = b.norm(d)
            if size <= tol * max(b.norm(x), b.num(1)) or (last is not None
                                                           and size > REFINE_MIN_GAIN * last):
                break
            last = size
            Jx = self._dot(x)
            r = [u - v for u, v in zip(rhs, Jx)]
        return x


def _exact_available(system) -> bool:
    """Whether the system has an exact Jacobian at its backend's precision beyond the one
    ``jacobian`` gives (the tangent tape of an mp backend)."""
    return not system.b.variational and hasattr(system, "exact_jacobian") and \
        hasattr(system.b, "ctx")


def newton(system: ShootingSystem, x0, tol_digits: float, J0=None,
                 max_iter: int = 40) -> NewtonOutcome:
    """Newton with Jacobian reuse.

    Starts from ``J0`` (the double-precision Jacobian, factored once in
    double precision: each step then costs one residual at working precision)
    and refreshes the Jacobian when the measured contraction says the chord gains
    too slowly (fewer than two digits a step, or more than five steps to go): by
    forward differences at the working precision the first time (up to
    DENSE_WP_LIMIT unknowns), then -- where that still stalls, or above
    DENSE_WP_LIMIT unknowns where the chord would need more passes than the
    Jacobian costs -- the exact one from the tangent-linear Taylor tape
    (``exact_jacobian``; quadratic Newton).  Falls back to a damped step if the
    residual grows.  ``NewtonOutcome.exact_jacobians`` counts the exact ones.
    """
    b = system.b
    tol = b.num(10) ** (-tol_digits)
    x = [b.num(v) for v in x0]
    try:
        ev = system.evaluate(x)
    except (ArithmeticError, ValueError, OverflowError):
        return NewtonOutcome(x, None, False, 0, "integration_failed", None)
    fnorm = b.norm(ev.residual)
    exact_ok = _exact_available(system)
    n_exact = 0
    exact = None  # an _ExactSolve while the Jacobian in use is the exact wp one
    # A double-precision Jacobian is used in double precision (mixed-precision
    # iterative refinement: residual at wp, correction from an LU in double);
    # a working-precision Jacobian is used at wp.
    lu = None
    if J0 is not None:
        lu = _double_lu(J0)
        J = J0
        fresh = False
        kind = "given"
    else:
        J = system.jacobian(x, ev)
        lu = _double_lu(J) if _size(J) > DENSE_WP_LIMIT else None
        fresh = True
        kind = "fd" if exact_ok else "exact"
    step = None

    def take_exact() -> bool:
        """The exact Jacobian at x in use from now on; False (nothing changed) if its
        integration or factorisation failed."""
        nonlocal J, lu, exact, fresh, kind, n_exact
        try:
            J_new = system.exact_jacobian(x)
            exact_new = _ExactSolve(b, J_new)
        except (ArithmeticError, ValueError, ZeroDivisionError, np.linalg.LinAlgError):
            return False
        J, exact, lu, fresh, kind = J_new, exact_new, None, True, "exact"
        n_exact += 1
        return True

    def out(*args):
        o = NewtonOutcome(*args)
        o.exact_jacobians = n_exact
        return o

    for it in range(1, max_iter + 1):
        try:
            if exact is not None:
                dx = exact.solve([-f for f in ev.residual], tol / 100)
            elif lu is not None:
                rhs, scale = _double_rhs(b, ev.residual)
                dx = [b.num(float(v)) * scale for v in lu.solve(rhs)]
            else:
                dx = b.solve(J, [-f for f in ev.residual])
        except (ArithmeticError, ValueError, ZeroDivisionError):
            return out(x, ev, False, it, "singular_jacobian", step, J)
        # the Newton step estimates the error of x: below tol, x is the answer and
        # its evaluation is in hand (no further residual needed)
        size = b.norm([d / max(1, abs(xi)) for d, xi in zip(dx, x)])
        if size <= tol and fnorm <= tol * b.residual_scale(x):
            return out(x, ev, True, it, "converged", size, J)
        t = b.num(1)
        accepted = False
        for _ in range(12):
            xt = [xi + t * di for xi, di in zip(x, dx)]
            try:
                evt = system.evaluate(xt)
                ft = b.norm(evt.residual)
            except (ArithmeticError, ValueError, OverflowError):
                ft = None
            if ft is not None and (ft < fnorm or ft <= tol):
                accepted = True
                break
            if not fresh:
                break  # a stale Jacobian: refresh it before damping
            t = t / 2
        if not accepted:
            if fresh:
                return out(x, ev, False, it, "line_search_failed", step, J)
            if exact_ok and (kind in ("fd", "exact") or system.n > DENSE_WP_LIMIT):
                if not take_exact():  # (differences over every column would cost more)
                    return out(x, ev, False, it, "line_search_failed", step, J)
            else:
                J = system.jacobian(x, ev)
                lu = _double_lu(J) if _size(J) > DENSE_WP_LIMIT else None
                exact, fresh, kind = None, True, "fd"
            continue
        step = b.norm([t * d / max(1, abs(xi)) for d, xi in zip(dx, x)])
        gain = ft / fnorm if fnorm > 0 else 0
        x, ev, fnorm = xt, evt, ft
        if step <= tol and fnorm <= tol * 1000 * b.residual_scale(x):
            return out(x, ev, True, it, "converged", step, J)
        # refresh the Jacobian when the chord gains too slowly: fewer than two
        # digits a step, or more than five steps still to go at this rate
        to_go = (math.log10(float(fnorm / tol)) / -math.log10(float(gain))
                 if 0 < gain < 1 and fnorm > tol else 0.0)
        stalls = gain > 1e-2 or to_go > 5
        if stalls and not fresh and system.n > DENSE_WP_LIMIT and not b.variational:
            # differences would be factored in double, no better than the exact double
            # J0: the exact wp Jacobian, where it costs less than the chord's passes
            if not (exact_ok and to_go > EXACT_JACOBIAN_COST and take_exact()):
                fresh = False
        elif stalls and not fresh:
            if exact_ok and kind in ("fd", "exact") and take_exact():
                pass  # differences did not do: the exact Jacobian
            else:
                J = system.jacobian(x, ev)
                lu = _double_lu(J) if _size(J) > DENSE_WP_LIMIT else None
                exact, fresh, kind = None, True, "fd"
        else:
            fresh = False
    return out(x, ev, False, max_iter, "max_iterations", step, J)


# Digits a chord step with the double-precision Jacobian is assumed to gain before
# one has been measured (the exact Jacobian is good to ~1e-13; cond ~1e2 is common).
CHORD_GAIN_DIGITS = 10.0
# Digits the residual of a rung is computed beyond the digits the step should reach.
RUNG_GUARD_DIGITS = 6


def newton_ladder(make_system, x0, tol_digits: float, wp: int, J0, *,
                  start_digits: float = 12.0, max_iter: int = 40,
                  progress=None) -> NewtonOutcome:
    """Newton climbing in precision: chord steps with the double-precision ``J0``
    whose residuals are computed at only the digits the step can reach, then
    ``newton`` at the working precision ``wp`` for the last digits.

    ``make_system(dps)`` builds the shooting system at ``dps`` digits.  A chord step
    from x with d correct digits reaches about d + g (g measured from successive
    steps), so its residual is computed at d + g + RUNG_GUARD_DIGITS: the early
    rungs cost a fraction of a working-precision pass (the Taylor order and the
    integer sizes both shrink with the digits).  ``progress(text)``, if given, hears of
    each rung.
    """
    say = progress or (lambda text: None)
    x = list(x0)
    digits = start_digits
    gain = CHORD_GAIN_DIGITS
    lu = _double_lu(J0) if J0 is not None else None
    last_size = None
    rungs = 0
    while lu is not None and rungs < max_iter:
        p = int(math.ceil(digits + gain + RUNG_GUARD_DIGITS))
        if digits + gain + 2 >= tol_digits or p >= wp:
            break
        say(f"Newton: chord step with the residual at {p} digits")
        system = make_system(p)
        b = system.b
        xs = [b.num(v) for v in x]
        try:
            ev = system.evaluate(xs)
        except (ArithmeticError, ValueError, OverflowError):
            break
        if b.norm(ev.residual) < TINY_RESIDUAL:
            break  # past the doubles' range: the rest is Newton's (scaled residuals)
        rhs = np.array([float(-f) for f in ev.residual])
        try:
            dx = lu.solve(rhs)
        except np.linalg.LinAlgError:
            break
        size = float(np.max(np.abs(dx) / np.maximum(1.0, np.abs(np.array(
            [float(v) for v in xs])))))
        if not np.isfinite(size) or size > 1e-4:
            break  # not in the chord's basin: leave it to the full Newton
        if last_size is not None:
            if size >= last_size * 1e-2:
                break  # the chord gains too little here (ill-conditioned)
            gain = -math.log10(size / last_size)
        rungs += 1
        x = [xi + b.num(float(d)) for xi, d in zip(xs, dx)]
        last_size = size
        digits = (-math.log10(size) if size > 0 else digits) + gain
    say(f"Newton: at the working precision, {wp} digits")
    out = newton(make_system(wp), x, tol_digits, J0, max_iter=max_iter)
    out.iterations += rungs
    return out
