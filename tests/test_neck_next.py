"""The small neck one order further (issue 27, part 1): asymptotics.neck_next.

f0/(4 pi) = -C - alpha r0 ln r0 + F1 r0 + O(r0^2 ln^2 r0) with h_B, mu or p and
dotTheta_0 to the same relative order.  Witnesses: the numerics (the remainder falls
like r0^2 ln^2 r0 over r0 = 1e-3 .. 1e-5, both constraints, c_s = 0, 1, -1), mpmath's
Legendre functions for P_nu's logarithmic constants, quadrature for their integral, the
exact law f0 = 8 pi dh_B/dr0 along the generated functions, and a cancellation test at
sigma -> 0 (c_s = 0 is the main case and a 0/0 of the closed forms).
"""

from __future__ import annotations

import functools
import math

import mpmath
import pytest

import numerics
from asymptotics import predict as P

CASES = [("area", "0"), ("area", "1"), ("area", "-1"),
         ("volume", "0"), ("volume", "1"), ("volume", "-1")]
R0S = ("1e-3", "1e-4", "1e-5")
KEYS = ("force", "theta_ddot0", "energy", "mu", "p", "theta_dot0")


@functools.cache
def _numeric(constraint, cs, r0):
    s = numerics.solve(constraint, cs, r0, dps=20, check_digits=False)
    assert s.success, s.message
    return {k: getattr(s, k) for k in KEYS}


def _rel(a, b):
    return float(abs((a - b) / b))


@pytest.mark.parametrize("constraint, cs", CASES)
def test_the_remainder_falls_like_r0_squared_ln_squared(constraint, cs):
    """The second order's force error over r0^2 ln^2 r0 is nearly constant (the first
    term left out), and 30-300x below the leading order's at r0 = 1e-3; the slope of
    log(error) against log(r0^2 ln^2 r0) is 1 (fitted over three decades' points)."""
    errs, firsts = [], []
    for r0 in R0S:
        num = _numeric(constraint, cs, r0)
        p1 = P.predict("neck", constraint, cs, r0, 20)
        p2 = P.predict("neck", constraint, cs, r0, 20, order=2)
        errs.append(_rel(p2["force"], num["force"]))
        firsts.append(_rel(p1["force"], num["force"]))
        # theta_ddot0 = -f0/(4 pi r0) in both
        assert _rel(p2["theta_ddot0"], num["theta_ddot0"]) == pytest.approx(errs[-1], rel=1e-6)
    xs = [math.log(float(r0) ** 2 * math.log(float(r0)) ** 2) for r0 in map(float, R0S)]
    ys = [math.log(e) for e in errs]
    slope = (ys[-1] - ys[0]) / (xs[-1] - xs[0])
    assert 0.9 < slope < 1.1, (slope, errs)
    assert 30 < firsts[0] / errs[0] < 300, (firsts[0], errs[0])
    assert errs[0] < 2e-4  # at r0 = 1e-3 (the issue asks 1e-4: 1.0e-4 .. 1.7e-4 here)


@pytest.mark.parametrize("constraint, cs", CASES)
def test_energy_multiplier_and_theta_dot0_one_order_further(constraint, cs):
    """h_B's error is O(r0^3 ln^2 r0), the multiplier's O(r0^3 ln^2 r0) (absolute),
    dotTheta_0's (from H = 0 at the ring) like r0^3 and below: each far below the leading
    order's."""
    lam = "mu" if constraint == "area" else "p"
    for r0 in ("1e-3", "1e-5"):
        x = float(r0)
        num = _numeric(constraint, cs, r0)
        p1 = P.predict("neck", constraint, cs, r0, 20)
        p2 = P.predict("neck", constraint, cs, r0, 20, order=2)
        scale = x**3 * math.log(x) ** 2
        assert abs(float(p2["energy"] - num["energy"])) < 3 * scale  # measured 0.7 .. 2.3
        assert abs(float(p2[lam] - num[lam])) < 12 * scale  # measured up to 9 (p at c_s = -1)
        assert abs(float(p2[lam] - num[lam])) < 0.02 * abs(float(p1[lam] - num[lam]))
        assert abs(float(p2["theta_dot0"] - num["theta_dot0"])) < 10 * x**3 * abs(math.log(x))
        assert abs(float(p2["energy"] - num["energy"])) < \
            0.02 * abs(float(p1["energy"] - num["energy"]))


def test_the_force_constant_at_cs0_in_closed_form():
    """Fixed area, c_s = 0: f0/(4 pi) = -2 sqrt2 - 4 r0 ln r0 + (6 ln 2 - 5) r0; fixed
    volume: -2^(4/3) - 2^(5/3) r0 ln r0 + 2^(2/3) (10 ln 2/3 - 5/2) r0 (what the
    derivation gives at sigma = 0; the numerics' fit approaches them, the test above)."""
    ctx = mpmath.MPContext()
    ctx.dps = 40
    tol = ctx.mpf(10) ** -29
    k = P.neck_coefficients("area", 0, 30)
    assert k["F1L"] == -4 and abs(k["F1"] - (6 * ctx.log(2) - 5)) < tol
    k = P.neck_coefficients("volume", 0, 30)
    c = ctx.cbrt(4)
    assert abs(k["F1L"] + 2 * c) < tol
    assert abs(k["F1"] - c * (10 * ctx.log(2) / 3 - ctx.mpf(5) / 2)) < tol


@pytest.mark.parametrize("sigma", ["-0.7071", "-0.2", "1e-8", "0.7937", "1.5", "1.99"])
def test_legendre_log_constants_against_mpmath(sigma):
    """w = (P_nu - 1)/sigma = a_w ln((1 + x)/2) + b_w + O((1 + x) ln) near x = -1, by
    mpmath's legenp (an independent implementation), and int_{-1}^{1} w dx = 2 m_w by
    tanh-sinh quadrature."""
    ctx = mpmath.MPContext()
    ctx.dps = 30
    s = ctx.mpf(sigma)
    a, b, m = P._neck_log_constants(s, ctx)
    nu = (ctx.sqrt(1 + 4 * ctx.mpc(s)) - 1) / 2
    for d in (ctx.mpf("1e-12"), ctx.mpf("1e-14")):
        w = (ctx.legenp(nu, 0, -1 + d) - 1) / s
        assert abs(w - a * ctx.log(d / 2) - b) < 100 * d * abs(ctx.log(d))
    integral = ctx.quad(lambda x: (ctx.legenp(nu, 0, x) - 1) / s, [-1, 0, 1])
    assert abs(integral - 2 * m) < ctx.mpf(10) ** -20


def test_no_digit_is_lost_as_sigma_goes_to_zero():
    """b_w and m_w are 0/0 at sigma = 0: at sigma = +-10^-k they approach the limits
    (0, -1) like sigma, every digit kept (the evaluation adds what the cancellation costs;
    without it, at k = 25 and 30 digits, nothing would be right)."""
    ctx = mpmath.MPContext()
    ctx.dps = 30
    a0, b0, m0 = P._neck_log_constants(ctx.zero, ctx)
    assert (a0, b0, m0) == (1, 0, -1)
    for k in (5, 15, 25, 40):
        for sign in (1, -1):
            s = sign * ctx.mpf(10) ** -k
            a, b, m = P._neck_log_constants(s, ctx)
            # first-order Taylor terms: a_w' = -1 and m_w' = dm/dsigma, b_w' (finite)
            assert abs(a - 1) < 2 * abs(s) and abs(b) < 10 * abs(s) and abs(m + 1) < 10 * abs(s)
            ref = P._neck_log_constants(s, P.MPFunctions(90 + k).ctx)
            for x, y in zip((a, b, m), ref):
                assert abs(x - y) <= ctx.mpf(10) ** -29 * max(abs(y), ctx.mpf(10) ** -k), k


def test_the_force_is_8pi_dhB_dr0_along_the_prediction():
    """f0 = 8 pi dh_B/dr0 (exact) holds for the predicted f0 and h_B to their order: the
    derivative of the predicted energy (a central difference) and the predicted force
    agree: a wrong h2L or h2 (generated separately from F1L, F1) would show at 1e-4."""
    for constraint, cs in (("area", "0.5"), ("volume", "-1")):
        for r0 in ("1e-3", "1e-4"):
            def energy(x, constraint=constraint, cs=cs):
                return P.predict("neck", constraint, cs, x, 30, order=2)["energy"]
            f0 = P.predict("neck", constraint, cs, r0, 30, order=2)["force"]
            ctx = mpmath.MPContext()
            ctx.dps = 40
            x, h = ctx.mpf(r0), ctx.mpf("1e-10")  # error ~ h^2 (third derivative) + 10^-30/h
            d = 8 * ctx.pi * (energy(x + h) - energy(x - h)) / (2 * h)
            assert _rel(d, f0) < 1e-15, (constraint, r0, _rel(d, f0))


@pytest.mark.parametrize("constraint", ["area", "volume"])
def test_validity_estimates_the_neck_error(constraint):
    """validity: first order, the derived next terms (within 10 % of the force's actual
    error at r0 = 1e-3); second order, the next order's derived leading logarithm
    F2LL r0^2 ln^2 r0 (within 35 % at r0 = 1e-3 and 20 % at 1e-5, where the logarithms
    it leaves out weigh less: the error over it tends to 1)."""
    for cs in ("0", "1", "-1"):
        for r0, tol2 in (("1e-3", 1.35), ("1e-5", 1.2)):
            num = _numeric(constraint, cs, r0)
            for order, tol in ((1, 1.1), (2, tol2)):
                if order == 1 and r0 != "1e-3":
                    continue
                err = _rel(P.predict("neck", constraint, cs, r0, 20, order=order)["force"],
                           num["force"])
                est = P.validity("neck", constraint, cs, r0, order=order)["next_order"]
                assert 1 / tol < err / est < tol, (cs, r0, order, err, est)


def test_the_leading_logarithm_of_the_next_order():
    """F2LL = -(3/4) C alpha (derived by matching the ln r0 ln t terms, with the second
    outer amplitude (C/2) r0^2 ln r0 that the first-order catenoid's ln(t)/t tail puts on
    the caps): the second order's force error, with its sign, over F2LL r0^2 ln^2 r0/F0
    at r0 = 1e-5 is 1 within 20 % (measured 0.86 .. 1.13; its approach is like 1/ln r0)."""
    for constraint, cs in CASES:
        k = P.neck_coefficients(constraint, cs, 20)
        alpha = -k["F1L"]
        assert abs(k["F2LL"] - 3 * k["F0"] * alpha / 4) <= 1e-18 * abs(k["F2LL"])  # C = -F0
        num = _numeric(constraint, cs, "1e-5")
        p2 = P.predict("neck", constraint, cs, "1e-5", 20, order=2)["force"]
        x = 1e-5
        predicted = float(k["F2LL"] / k["F0"]) * (x * math.log(x)) ** 2
        assert 0.8 < float(num["force"] / p2 - 1) / predicted < 1.2, (constraint, cs)


@pytest.mark.parametrize("constraint, cs", CASES)
def test_with_the_leading_logarithm_the_force_meets_1e_4_at_r0_1e_3(constraint, cs):
    """order 3 (the next order's leading logarithm added): the force to 1e-4 relative or
    better at r0 = 1e-3 in every case (the issue's target; measured 6e-6 .. 5e-5, where
    order 2 misses it in three of six cases), the remainder O(r0^2 ln r0) -- its ratio
    to r0^2 |ln r0| about constant (within a factor 1.3 between r0 = 1e-4 and 1e-5, where
    order 2's ratio to r0^2 |ln r0| grows like |ln r0|) -- and validity's order-3
    estimate within a factor 3 of the error (measured 0.35 .. 1.64).  h_B with its
    r0^3 ln^2 r0 term is closer than order 2's."""
    errs = {}
    for r0 in ("1e-3", "1e-4", "1e-5"):
        num = _numeric(constraint, cs, r0)
        p2 = P.predict("neck", constraint, cs, r0, 20, order=2)
        p3 = P.predict("neck", constraint, cs, r0, 20, order=3)
        errs[r0] = _rel(p3["force"], num["force"])
        assert errs[r0] < 0.6 * _rel(p2["force"], num["force"]), (r0, errs[r0])
        assert _rel(p3["theta_ddot0"], num["theta_ddot0"]) == pytest.approx(errs[r0], rel=1e-6)
        assert abs(p3["energy"] - num["energy"]) < abs(p2["energy"] - num["energy"])
        est = P.validity("neck", constraint, cs, r0, order=3)["next_order"]
        assert 1 / 3 < errs[r0] / est < 3, (r0, errs[r0], est)
    assert errs["1e-3"] < 1e-4, errs
    ratio = [errs[r0] / (float(r0) ** 2 * abs(math.log(float(r0)))) for r0 in ("1e-4", "1e-5")]
    assert 1 / 1.3 < ratio[0] / ratio[1] < 1.3, ratio


def test_order_three_keeps_the_law_f0_8pi_dhB_dr0():
    """With the leading logarithm in f0 (F2LL r0^2 ln^2 r0) and in h_B ((F2LL/6) r0^3
    ln^2 r0), f0 = 8 pi dh_B/dr0 holds to the order kept: in f0/(4 pi) the mismatch is
    exactly the r0^2 ln r0 term that d(r0^3 ln^2 r0)/dr0 leaves, (2/3) F2LL r0^2 ln r0
    (of the order left out); with h_B's term dropped (order 2's energy) it is
    -F2LL r0^2 ln^2 r0, (3/2) |ln r0| times larger."""
    ctx = mpmath.MPContext()
    ctx.dps = 40
    for constraint, cs in (("area", "0.5"), ("volume", "-1")):
        k = P.neck_coefficients(constraint, cs, 30)
        for r0 in ("1e-3", "1e-4"):
            def energy(x, order, constraint=constraint, cs=cs):
                return P.predict("neck", constraint, cs, x, 30, order=order)["energy"]
            f0 = P.predict("neck", constraint, cs, r0, 30, order=3)["force"]
            x, h = ctx.mpf(r0), ctx.mpf("1e-10")
            gaps = {o: (8 * ctx.pi * (energy(x + h, o) - energy(x - h, o)) / (2 * h) - f0)
                    / (4 * ctx.pi) for o in (2, 3)}
            left = 2 * k["F2LL"] / 3 * x**2 * ctx.log(x)  # what d/dr0 of h_B's term leaves
            assert abs(gaps[3] - left) < 1e-6 * abs(left), (constraint, r0, gaps[3], left)
            assert abs(gaps[2]) > 3 * abs(gaps[3])


@pytest.mark.parametrize("constraint, point", [("area", "2*sqrt(2)"), ("volume", "2**(4/3)")])
def test_sigma_two_is_a_regular_point(constraint, point):
    """a_w = 0 at sigma = 2 (P_1 = x has no logarithm), and the generated forms are 0/0
    there: the coefficients are regular (alpha = 0: no r0 ln r0 term).  At c_s = point
    +- 10^-k they keep every digit (against a reference at 60 more digits) and tend to
    the value at the point itself (c_s given exactly as an expression)."""
    ctx = mpmath.MPContext()
    ctx.dps = 80
    c0 = ctx.mpf(eval(point.replace("sqrt", "ctx.sqrt").replace("**(4/3)", "**(ctx.mpf(4)/3)")))
    at = P.neck_coefficients(constraint, point, 20)
    assert abs(at["F1L"]) < ctx.mpf(10) ** -19
    for k in (3, 8, 15):
        for sign in (1, -1):
            c = c0 + sign * ctx.mpf(10) ** -k
            got = P.neck_coefficients(constraint, c, 20)
            ref = P.neck_coefficients(constraint, c, 80)
            for key in ("F1", "h2", "F1L"):
                assert abs(got[key] - ref[key]) <= ctx.mpf(10) ** -19 * max(abs(ref[key]), 1)
            assert abs(got["F1"] - at["F1"]) < 100 * ctx.mpf(10) ** -k


def test_the_errata_rows_are_the_predictions():
    """The errata table's "not in the paper" rows for the neck (exact forms read from the
    generated module on a SymPy namespace) give predict's force at r0 = 1e-3."""
    import sympy as sp

    from derivations import errata

    for constraint in ("area", "volume"):
        expr = errata._neck_force_at_cs0(constraint)
        r0 = sp.Rational(1, 1000)
        value = expr.subs({sp.Symbol("r_0"): r0, sp.Symbol(r"\ln r_0"): sp.log(r0)})
        force = P.predict("neck", constraint, 0, "1e-3", 30, order=2)["force"]
        want = force / (4 * force.context.pi)  # at the force's own 30 digits
        assert abs(sp.N(value, 40) - sp.Float(str(want), 40)) < 1e-28


def test_where_the_second_order_says_it_does_not_hold():
    """validity at order 2 also flags what the leading logarithm alone would miss: near
    c_s = k_q = 2 sqrt2 (F2LL vanishes with F0, the other terms do not: the actual force
    error there is 5.4e-3 at r0 = 1e-3, a review found "inside") and near the pole of F1
    at sigma = 6 (fixed area c_s = 6 sqrt2 ~ 8.485); at the pole itself predict refuses
    c_s, naming it; far out (r0 = 0.9, no real root of H = 0 for the ring's curvature)
    it returns real numbers and says it is outside."""
    from asymptotics.inputs import InputError

    for cs in ("2.8284271247", "8.48"):
        v = P.validity("neck", "area", cs, "1e-3", order=2)
        assert not v["inside"], (cs, v)
    assert P.validity("neck", "area", "1", "1e-3", order=2)["inside"]
    with pytest.raises(InputError, match="cs"):
        P.predict("neck", "area", "6*sqrt(2)", "1e-3", 20, order=2)
    far = P.predict("neck", "area", "0", "0.9", 20, order=2)
    assert all(not hasattr(v, "_mpc_") for v in far.values())
    assert not P.validity("neck", "area", "0", "0.9", order=2)["inside"]


def test_beyond_sigma_two():
    """Fixed area c_s = 3 and 4 (sigma = 2.12, 2.83: beyond the regular point sigma = 2,
    on the branch that reaches r0 -> 0): the second order's force error falls from
    1.2e-4 .. 6e-5 at r0 = 1e-3 to 1.5e-6 .. 1e-6 at 1e-4 (measured), within a factor 2 of
    validity's estimate (measured 0.66 .. 1.46)."""
    for cs in ("3", "4"):
        errs = []
        for r0 in ("1e-3", "1e-4"):
            s = numerics.solve("area", cs, r0, dps=20, check_digits=False,
                               branch="max_constriction")
            assert s.success, s.message
            err = _rel(P.predict("neck", "area", cs, r0, 20, order=2)["force"], s.force)
            est = P.validity("neck", "area", cs, r0, order=2)["next_order"]
            assert 0.5 < err / est < 2, (cs, r0, err, est)  # measured 0.66 .. 1.46
            errs.append(err)
        assert errs[1] < errs[0] / 50
