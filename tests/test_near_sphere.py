"""The near-sphere regime r0 = 1 + eps (issue 17): the derivation checks itself
(SymPy), the closed form agrees with the numerics (K to >= 10 digits by Richardson
extrapolation at 30 digits), and the errors fall like eps^2 (fitted slopes)."""

from __future__ import annotations

import math

import mpmath
import pytest

from asymptotics.predict import near_sphere, predict
from numerics import solve
from numerics.tools.limit_checks import fitted_slope


def test_derivation_verifies_itself():
    sp = pytest.importorskip("sympy")
    from asymptotics import near_sphere as ns

    for c in ("area", "volume"):
        assert ns.sphere_residuals(c) == (0, 0, 0, 0)  # the base sphere solves the equations
        v = ns.verify(c)
        assert v["legendre"] == 0 and v["gauge"] == 0
        lam = -ns.cs * ns.c0 if c == "area" else ns.cs * (4 - ns.cs) * ns.c0
        assert sp.simplify(v["dilation_lambda1"] - lam) == 0


def test_legendre_values_at_zero():
    """Gauss's second summation theorem against mpmath's P_nu (real and complex nu)."""
    from asymptotics.predict import _legendre_at_zero

    ctx = mpmath.MPContext()
    ctx.dps = 30
    for nu in (ctx.mpf("0.37"), ctx.mpf("1.56"), ctx.mpc("-0.5", "1.3")):
        P0, dP0 = _legendre_at_zero(nu, ctx)
        assert abs(P0 - ctx.legenp(nu, 0, 0)) < 1e-25
        assert abs(dP0 - ctx.diff(lambda t, nu=nu: ctx.legenp(nu, 0, t), 0)) < 1e-20


def _stiffness_numeric(constraint, cs, epsilons=("2e-3", "1e-3", "5e-4"), dps=30):
    """K by central differences of f0 (even in eps: K + c2 eps^2 + c4 eps^4 + ...) and two
    Richardson steps (eps halved each time)."""
    ctx = mpmath.MPContext()
    ctx.dps = dps
    d = []
    for e in epsilons:
        up = solve(constraint, cs, str(1 + ctx.mpf(e)), dps, check_digits=False)
        dn = solve(constraint, cs, str(1 - ctx.mpf(e)), dps, check_digits=False)
        d.append((up.force - dn.force) / (2 * ctx.mpf(e)))
    r1 = [(4 * d[i + 1] - d[i]) / 3 for i in range(len(d) - 1)]
    return (16 * r1[1] - r1[0]) / 15, d


@pytest.mark.parametrize("constraint, cs", [("area", "0.5"), ("volume", "-1")])
def test_stiffness_agrees_with_the_numerics_to_ten_digits(constraint, cs):
    K = near_sphere(constraint, cs, 30)["stiffness"]
    K_num, d = _stiffness_numeric(constraint, cs)
    assert abs(K_num - K) < 1e-10 * abs(K), (K, K_num)
    assert abs(d[-1] - K) > 1e3 * abs(K_num - K)  # the extrapolation gained 3+ digits


@pytest.mark.slow
@pytest.mark.parametrize("constraint", ["area", "volume"])
@pytest.mark.parametrize("cs", ["-1", "0", "1", "2", "2.5"])
def test_stiffness_all_paper_cs(constraint, cs):
    K = near_sphere(constraint, cs, 30)["stiffness"]
    K_num, _d = _stiffness_numeric(constraint, cs)
    assert abs(K_num - K) < 1e-10 * abs(K), (K, K_num)


def test_exact_values():
    """c_s = 2: K = 48 pi for both constraints (a removable 0/0 of the closed form);
    fixed area c_s = 6: K = 0 exactly (nu = 2, P_2'(0) = 0) and negative beyond."""
    ctx = mpmath.MPContext()
    ctx.dps = 30
    for c in ("area", "volume"):
        k = near_sphere(c, "2", 30)
        assert k["removable"] and abs(k["stiffness"] - 48 * ctx.pi) < 1e-25
        # the removable value continues its neighbours (dK/dc_s ~ -36 there)
        n = near_sphere(c, "2.0000001", 30)
        assert abs(k["stiffness"] - n["stiffness"]) < 1e-5
    assert near_sphere("area", "6", 30)["stiffness"] == 0
    assert near_sphere("area", "6.5", 20)["stiffness"] < 0 < near_sphere("area", "5.5", 20)[
        "stiffness"]


@pytest.mark.parametrize("constraint, cs", [("area", "1"), ("volume", "2.5")])
def test_errors_fall_like_eps_squared_on_both_sides(constraint, cs):
    lam = "mu" if constraint == "area" else "p"
    for sign in (1, -1):
        eps = [mpmath.mpf(e) for e in ("1e-2", "1e-3", "1e-4")]
        errs = {k: [] for k in ("theta_dot0", lam, "force", "theta_ddot0", "ell_p", "z_pole")}
        for e in eps:
            r0 = str(1 + sign * e)
            s = solve(constraint, cs, r0, 20, check_digits=False)
            a = predict("sphere", constraint, cs, r0, 20)
            for k in errs:
                errs[k].append(float(abs(getattr(s, k) - a[k])))
        for k, v in errs.items():
            slope = fitted_slope([float(e) for e in eps], v)
            assert 1.9 < slope < 2.1, (sign, k, slope)


def test_energy_changes_at_second_order_and_stretching_differs_from_squeezing():
    """h_B - h_B(sphere) = K eps^2/(16 pi) + O(eps^3) (f0 = 8 pi dh_B/dr0 with h1 = 0), and
    f0(eps) + f0(-eps) = 2 K2 eps^2 with K2 != 0: the asymmetry is second order."""
    c, cs = "area", "0.5"
    K = near_sphere(c, cs, 30)["stiffness"]
    h0 = (1 - mpmath.mpf(cs) / 2) ** 2
    sums = []
    for e in ("1e-3", "5e-4"):
        up = solve(c, cs, str(1 + mpmath.mpf(e)), 30, check_digits=False)
        dn = solve(c, cs, str(1 - mpmath.mpf(e)), 30, check_digits=False)
        e = mpmath.mpf(e)
        h2 = ((up.energy - h0) + (dn.energy - h0)) / (2 * e**2)
        assert abs(h2 - K / (16 * mpmath.pi)) < 1e-6 * abs(K)  # odd terms cancel
        sums.append((up.force + dn.force) / (2 * e**2))
    # (f0(eps) + f0(-eps))/(2 eps^2) = K2 + O(eps^2): one Richardson step against the
    # derived K2 (asymptotics.near_sphere.trial_lagrangian; the guide printed 2157.08
    # here until the derivation found 788.37, which is what this has always measured)
    K2 = near_sphere(c, cs, 30, second=True)["stiffness2"]
    richardson = (4 * sums[1] - sums[0]) / 3
    assert abs(richardson - K2) < 1e-6 * abs(K2), (richardson, K2)
    assert abs(sums[1] - K2) > 1e-6 * abs(K2)  # the extrapolation was needed


@pytest.mark.parametrize("constraint, cs", [("area", "0.5"), ("volume", "1"), ("area", "3"),
                                            ("volume", "-1.5"), ("area", "6")])
def test_second_order_trial_checks_itself(constraint, cs):
    """The trial Lagrangian's eps and eps^2 coefficients are 0 and K/(16 pi) (stationarity;
    K from the closed form): checks of the first-order fields, the multipliers and the
    quadrature, to the working precision; K2 the same at 30 and 45 digits."""
    v = near_sphere(constraint, cs, 30, second=True)
    assert abs(v["trial_eps1"]) < 1e-28 and abs(v["trial_eps2"]) < 1e-28, v
    w = near_sphere(constraint, cs, 45, second=True)
    assert abs(w["stiffness2"] - v["stiffness2"]) < 1e-28 * abs(v["stiffness2"])


def test_second_order_derivation_reproduces_the_first_order():
    """The scaling relation (lambda from dh_B/dc_s and f0) and H = 0 at the ring, applied
    at first order, give the closed form's lambda1 and theta_dot0 slope: two
    derivations of the same coefficients agree (SymPy)."""
    sp = pytest.importorskip("sympy")
    from asymptotics import near_sphere as ns

    for c in ("area", "volume"):
        r = ns.second_order_results(c)
        K = r["symbols"][0]
        first = ns.results(c)
        for k in ("lambda1", "theta_dot0_slope"):
            assert sp.simplify(r[k].subs(K, first["stiffness"]) - first[k]) == 0, (c, k)


@pytest.mark.parametrize("constraint, cs", [("area", "0.5"), ("volume", "1")])
def test_second_order_errors_fall_like_eps_cubed(constraint, cs):
    """predict(order=2) against the numerics at eps = +-1e-2, 1e-3, 1e-4: theta_dot0,
    theta_ddot0, mu or p and f0 within O(eps^3) (fitted slopes ~3), h_B within O(eps^4);
    the first order's errors are O(eps^2) (the order gained is real)."""
    lam = "mu" if constraint == "area" else "p"
    for sign in (1, -1):
        eps = [1e-2, 1e-3, 1e-4]
        errs = {k: [] for k in ("theta_dot0", "theta_ddot0", lam, "force", "energy")}
        first = []
        for e in eps:
            r0 = repr(1 + sign * e)
            s = solve(constraint, cs, r0, 25, check_digits=False)
            a = predict("sphere", constraint, cs, r0, 22, order=2)
            for k in errs:
                errs[k].append(float(abs(getattr(s, k) - a[k])))
            first.append(float(abs(s.force - predict("sphere", constraint, cs, r0, 22)["force"])))
        for k, v in errs.items():
            slope = fitted_slope(eps, v)
            want = 4 if k == "energy" else 3
            assert want - 0.15 < slope < want + 0.15, (sign, k, slope, v)
        assert 1.9 < fitted_slope(eps, first) < 2.1
        assert errs["force"][-1] < 1e-2 * first[-1]


def test_at_cs_6_the_response_starts_at_second_order():
    """Fixed area, c_s = 6: K = 0 (the sphere's l = 2 mode softens; Solis-Cuevas and
    Vazquez-Montejo 2026 report that the critical force vanishes there), so f0 = K2 eps^2
    + O(eps^3) with the same sign on both sides and h_B - h0 = K2 eps^3/(24 pi) changes
    sign: against the numerics at eps = +-1e-4."""
    v = near_sphere("area", "6", 20, second=True)
    assert v["stiffness"] == 0 and v["stiffness2"] > 0
    for r0 in ("0.9999", "1.0001"):
        s = solve("area", 6, r0, 20, check_digits=False)
        e = mpmath.mpf(r0) - 1
        assert abs(s.force - v["stiffness2"] * e**2) < 1e-3 * abs(s.force)
        assert abs(s.energy - 4 - v["energy_eps3"] * e**3) < 1e-3 * abs(s.energy - 4)


@pytest.mark.parametrize("constraint, cs", [("area", "0.5"), ("volume", "-1.5"),
                                            ("area", "6"), ("area", "0.01"), ("volume", "3")])
def test_second_order_double_path_agrees_with_mpmath(constraint, cs):
    """The numpy path (scipy's Gamma, double Chebyshev) against the mpmath one."""
    from asymptotics.predict import near_sphere_second_double

    d = near_sphere_second_double(constraint, cs)
    m = near_sphere(constraint, cs, 20, second=True)
    for k in ("stiffness2", "lambda2", "theta_dot0_eps2", "theta_ddot0_eps2", "energy_eps3"):
        assert abs(d[k] - float(m[k])) < 1e-9 * max(1, abs(float(m[k]))), (k, d[k], m[k])
    assert abs(d["trial_eps1"]) < 1e-12 and abs(d["trial_eps2"]) < 1e-12
    assert math.isnan(near_sphere_second_double(constraint, "0")["stiffness2"])


@pytest.mark.parametrize("constraint, cs", [("area", "0.5"), ("volume", "1"), ("area", "0")])
def test_validity_estimates_the_error_from_the_derived_next_term(constraint, cs):
    """validity('sphere') estimates the first term left out from the derived second order:
    at eps = +-1e-2 the first order's largest relative error (theta_dot0, theta_ddot0, the
    multiplier, f0) is within 10 % of the estimate, the second order's within a factor 3
    (a geometric estimate); c_s = 0 is a removable point (the estimate from either side)."""
    from asymptotics.predict import validity

    lam = "mu" if constraint == "area" else "p"
    for r0 in ("1.01", "0.99"):
        s = solve(constraint, cs, r0, 20, check_digits=False)
        for order, (lo, hi) in ((1, (0.9, 1.1)), (2, (1 / 3, 3))):
            a = predict("sphere", constraint, cs, r0, 15, order=order)
            err = max(float(abs((getattr(s, k) - a[k]) / getattr(s, k)))
                      for k in ("theta_dot0", "theta_ddot0", lam, "force") if getattr(s, k))
            est = validity("sphere", constraint, cs, r0, order=order)["next_order"]
            assert lo < err / est < hi, (r0, order, err, est)


def test_order_is_checked():
    from asymptotics.inputs import InputError

    with pytest.raises(InputError, match="order"):
        predict("disc", "area", 0, "1.4", 15, order=2)  # the disc has no order 2
    with pytest.raises(InputError, match="order"):
        predict("sphere", "area", 0, "1.01", 15, order=3)


@pytest.mark.slow
def test_second_order_at_a_removable_point():
    """c_s = 0 (fixed area; P_nu's closed-form coefficients are 0/0 there): the circle
    interpolation of the second order, against direct evaluations either side."""
    at = near_sphere("area", "0", 30, second=True)["stiffness2"]
    near = [near_sphere("area", x, 30, second=True)["stiffness2"] for x in ("0.03", "-0.03")]
    assert abs(at - (near[0] + near[1]) / 2) < 1e-2 * abs(at)
    assert abs(near_sphere("area", "0", 30, second=True)["trial_eps2"]) < 1e-25


@pytest.mark.parametrize("constraint, cs", [("area", "0.5"), ("volume", "0")])
def test_profile_errors_fall_like_eps_squared(constraint, cs):
    """r, z, Theta at l = 0.3, 0.9, 1.4 against the numerical profile (c_s = 0 at fixed
    volume is a removable point of the closed form)."""
    from asymptotics.predict import sphere_profile

    ells = ("0.3", "0.9", "1.4")
    for sign in (1, -1):
        eps, errs = [1e-2, 1e-3, 1e-4], []
        for e in eps:
            r0 = repr(1 + sign * e)
            a = sphere_profile(constraint, cs, r0, ells, 20)
            s = solve(constraint, cs, r0, 20, check_digits=False)
            errs.append(max(float(abs(getattr(s.profile(ell), q) - a[q][i]))
                            for i, ell in enumerate(ells) for q in ("r", "z", "Theta")))
        assert 1.9 < fitted_slope(eps, errs) < 2.1, (sign, errs)


def test_fig13_typo_two_ell_p_at_maximum_constriction():
    """The paper's Fig. 13 text prints 2 l_p -> sqrt(2) at maximum constriction (fixed
    area); derived: sqrt(2) pi, and the numerics approach it as r0 -> 0."""
    sp = pytest.importorskip("sympy")
    from asymptotics import limits as lim

    (t,) = lim.typos()
    assert sp.simplify(t["value"] - sp.sqrt(2) * sp.pi) == 0
    gaps = [abs(2 * float(solve("area", 0, r0, 15, check_digits=False).ell_p)
                - 2 ** 0.5 * 3.141592653589793) for r0 in ("1e-2", "1e-3")]
    assert gaps[1] < gaps[0] < 0.1  # approaching sqrt(2) pi, nowhere near sqrt(2)
