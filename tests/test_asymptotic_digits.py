"""Every digit the expansions print is right (issue 24, items 2 and 3).

(a) ``predict`` in every regime agrees to ``dps`` digits with the same formula evaluated
naively (``mpmath`` reading the decimal inputs, no guard digits, no interpolation) at
40 or more digits beyond, the reference checking itself by agreeing with one 40 digits
further; what is zero in exact arithmetic is exactly zero.  (b) The near-sphere
coefficients across their removable points: c_s = p + s 10^-k, k = 1..40, both signs,
against the naive closed form at the precision its 0/0 needs, and at p itself against
the mean of its neighbours.  Inputs are strings: no double rounding enters.
"""

from __future__ import annotations

import mpmath
import pytest

from asymptotics import _generated_asymptotic as gen
from asymptotics import predict as P

REMOVABLE = {"area": ("0", "2"), "volume": ("0", "2", "4")}
RATIONAL_KEYS = ("sigma", "theta_dot0_slope", "theta_ddot0_slope", "stiffness", "lambda1",
                 "energy_eps2", "z_pole_slope", "ell_p_slope", "P_nu_0", "dP_nu_0")
POLE_KEYS = ("A", "c0", "G")  # they diverge at the removable points


def _agrees(a, b, dps, ulps=1):
    """a (rounded to dps digits) is b to dps digits: relative, or both exactly zero."""
    if b == 0:
        return a == 0
    return abs(a - b) <= ulps * mpmath.mpf(10) ** -dps * abs(b)


def _settled_reference(f, dps):
    """f(w) at w = dps + 40, dps + 80, ... until two agree to dps + 5 digits."""
    w, prev = dps + 40, None
    while w <= dps + 700:
        cur = f(w)
        if prev is not None and all(_agrees(prev[k], cur[k], dps + 5) for k in cur):
            return cur
        prev, w = cur, w + 40 if w < dps + 120 else 2 * w
    raise AssertionError("the reference did not settle")


def _naive_coefficients(constraint, cs, w):
    """The near-sphere closed forms at c_s = cs (a string) as written: nu from the
    quadratic's root, P_nu(0), P_nu'(0) from Gauss's theorem, no care for 0/0."""
    fn = P.MPFunctions(w)
    ctx = fn.ctx
    c = ctx.mpf(cs)
    s = c if constraint == "area" else c * (4 - c) / 2
    nu = (-1 + ctx.sqrt(1 + 4 * s)) / 2
    P0, dP0 = P._legendre_at_zero(nu, ctx)
    f = gen.near_sphere_area if constraint == "area" else gen.near_sphere_volume
    v = dict(zip(gen.SPHERE_NAMES, f(c, P0, dP0, fn)))
    # the integral of P_nu by its series (checked against quadrature below)
    v["ell_p_slope"] = v["A"] * P._legendre_integral(s, ctx) + v["c0"] * ctx.pi / 2 + v["G"]
    v.update(P_nu_0=P0, dP_nu_0=dP0)
    return {k: ctx.re(x) for k, x in v.items()}


def _reference_coefficients(constraint, cs, dps):
    """The coefficients to dps digits; at a removable point, the mean of the neighbours
    at +-10^-(dps/2 + 4) (its error ~ f'' 10^-(dps + 8))."""
    if cs in REMOVABLE[constraint]:
        d = mpmath.mpf(10) ** -(dps // 2 + 4)

        def f(w):
            ctx = P.MPFunctions(w).ctx
            up = _naive_coefficients(constraint, ctx.mpf(cs) + d, w)
            dn = _naive_coefficients(constraint, ctx.mpf(cs) - d, w)
            return {k: (up[k] + dn[k]) / 2 for k in RATIONAL_KEYS}
        return _settled_reference(f, dps)
    return _settled_reference(lambda w: _naive_coefficients(constraint, cs, w), dps)


def _naive_predict(regime, constraint, cs, r0, dps):
    """predict's formulas as the paper writes them, at dps + 40 digits and more."""
    # the coefficients 20 digits beyond dps: assemblies cancelling up to 20 digits are seen
    coef = _reference_coefficients(constraint, cs, dps + 20) if regime == "sphere" else None

    def f(w):
        fn = P.MPFunctions(w)
        ctx = fn.ctx
        csm, r0m = ctx.mpf(cs), ctx.mpf(r0)
        if regime == "sphere":
            c = coef
            e = r0m - 1
            lam0 = csm * (2 - csm) / 2 if constraint == "area" else -csm * (2 - csm)
            lam = lam0 + c["lambda1"] * e
            return {"theta_dot0": 1 + c["theta_dot0_slope"] * e,
                    "theta_ddot0": c["theta_ddot0_slope"] * e,
                    "mu": lam if constraint == "area" else 0,
                    "p": lam if constraint == "volume" else 0,
                    "energy": (1 - csm / 2) ** 2 + c["energy_eps2"] * e**2,
                    "force": c["stiffness"] * e, constraint: 1,
                    "z_pole": 1 + c["z_pole_slope"] * e,
                    "ell_p": ctx.pi / 2 + c["ell_p_slope"] * e, "stiffness": c["stiffness"]}
        if regime == "neck":
            mcf = gen.max_constriction_area if constraint == "area" else \
                gen.max_constriction_volume
            mc = dict(zip(gen.MC_NAMES, mcf(csm, fn)))
            return {"theta_dot0": -1 / r0m + csm, "theta_ddot0": (mc["k_q"] - csm) / r0m,
                    "mu": mc["mu"], "p": mc["p"], "energy": mc["energy"],
                    "force": 4 * ctx.pi * mc["force_over_4pi"], "ell_p": mc["ell_p"],
                    "area": mc["area"], "volume": mc["volume"],
                    "total_mean_curvature": mc["total_mean_curvature"]}
        d = dict(zip(gen.DISC_NAMES, gen.disc(r0m, fn)))
        (rho,) = gen.disc_rho(r0m, csm, fn)
        s = dict(zip(gen.DISC_SECOND_NAMES, gen.disc_second(rho, csm, fn)))
        return {"theta_dot0": 1 / rho, "theta_ddot0": s["theta_ddot0"],
                "mu": s["mu"], "p": 0, "energy": s["energy"],
                "force": 4 * ctx.pi * s["force_over_4pi"], "ell_p": d["ell_p"], "area": 1,
                "z_pole": d["z_far"], "rho_D": rho}
    return _settled_reference(f, dps)


CASES = [  # (regime, constraint, cs, r0): the issue's failures, cancellations, exact zeros
    ("neck", "area", "0", "0.1"), ("neck", "area", "1", "0.001"),
    ("neck", "area", "2.8284271247461900976", "0.5"),  # c_s ~ k_q = 2 sqrt 2: mu, force ~ 0
    ("neck", "area", "4", "0.25"),  # theta_dot0 = c_s - 1/r0 = 0 exactly
    ("neck", "volume", "-1", "0.01"), ("neck", "volume", "2.5198420997897463295", "0.3"),
    ("disc", "area", "0", "1.2"), ("disc", "area", "0", "1.4"), ("disc", "area", "0", "1.41"),
    ("disc", "area", "0", "1.414213562"),  # rho_D ~ 1e-10: ten digits cancel in r0 -> sqrt 2
    ("sphere", "area", "0.5", "1.001"), ("sphere", "area", "0", "1.001"),
    ("sphere", "area", "1e-25", "1.001"), ("sphere", "area", "1", "0.9999999999"),
    ("sphere", "area", "0.5", "1"),  # force, theta_ddot0 exactly zero
    ("sphere", "area", "6", "1.01"),  # K = 0 exactly (P_2'(0) = 0)
    ("sphere", "area", "-0.2", "0.872"),  # theta_dot0 = 1 + a eps ~ 0
    ("sphere", "volume", "-1", "1.01"), ("sphere", "volume", "2.5", "0.999"),
    ("sphere", "volume", "4.0000000000000000000001", "1.001"), ("sphere", "volume", "2", "1.1"),
]


@pytest.mark.parametrize("dps", [15, 30])
@pytest.mark.parametrize("regime, constraint, cs, r0", CASES)
def test_every_digit_of_predict_is_the_formulas(regime, constraint, cs, r0, dps):
    got = P.predict(regime, constraint, cs, r0, dps)
    ref = _naive_predict(regime, constraint, cs, r0, dps)
    assert set(got) == set(ref)
    bad = {k: (str(got[k]), mpmath.nstr(ref[k], dps + 3)) for k in ref
           if not _agrees(got[k], ref[k], dps)}
    assert not bad, bad
    assert mpmath.mp.dps == 15  # the global precision untouched


def test_exact_zeros_are_zero():
    """Zero in exact arithmetic, zero in print: no 10^-w noise."""
    s = P.predict("sphere", "area", "0.5", "1", 30)
    assert s["force"] == 0 and s["theta_ddot0"] == 0 and s["p"] == 0
    v = P.predict("sphere", "volume", "2", "1", 30)
    assert v["mu"] == 0 and v["energy"] == 0 and v["p"] == 0  # p0 = -c_s (2 - c_s) = 0
    assert P.predict("sphere", "area", "6", "1.1", 30)["force"] == 0
    # 1/0.1 is not 10 in binary: the zero survives only as an exact zero of the settling
    assert P.predict("neck", "area", "10", "0.1", 15)["theta_dot0"] == 0
    assert P.predict("neck", "volume", "4", "0.25", 15)["theta_dot0"] == 0
    assert P.predict("disc", "area", "0", "1.3", 15)["p"] == 0


def _near(p, sign, k):
    """p + sign 10^-k as a decimal string."""
    if p == "0":
        return f"{'-' if sign < 0 else ''}1e-{k}"
    if sign > 0:
        return f"{p}.{'0' * (k - 1)}1"
    return f"{int(p) - 1}.{'9' * k}"


@pytest.mark.parametrize("dps, ks", [(30, range(1, 41)), (15, (1, 2, 4, 8, 16, 17, 25, 40))])
@pytest.mark.parametrize("constraint, p", [(c, p) for c in REMOVABLE for p in REMOVABLE[c]])
def test_near_sphere_across_its_removable_points(constraint, p, dps, ks):
    """Fixed area K(1e-20) was 144.2 and K(1e-25) 3.3e-8 (true 221.03...); fixed volume
    4 + 1e-22 raised ZeroDivisionError."""
    at = P.near_sphere(constraint, p, dps)
    ref = _reference_coefficients(constraint, p, dps)
    assert at["removable"]
    assert all(mpmath.isnan(at[k]) for k in POLE_KEYS)
    regular = [k for k in RATIONAL_KEYS if k not in ("sigma", "P_nu_0", "dP_nu_0")]
    bad = {k: (at[k], ref[k]) for k in regular if not _agrees(at[k], ref[k], dps, 2)}
    assert not bad, ("at", p, bad)
    # sigma = nu (nu + 1) = 0: P_0(0) = 1, P_0'(0) = 0; sigma = 2: P_1(0) = 0, P_1'(0) = 1
    n = 0 if at["sigma"] == 0 else 1
    assert at["sigma"] == n * (n + 1) and at["nu"] == n
    values = (at["P_nu_0"], at["dP_nu_0"])
    assert values[1 - n] == 0 and _agrees(values[n], 1, dps)
    for k in ks:
        for sign in (1, -1):
            cs = _near(p, sign, k)
            got = P.near_sphere(constraint, cs, dps)
            # the closed form at the precision its 0/0 needs (up to ~4k digits cancel)
            want = _settled_reference(lambda w, cs=cs, k=k: _naive_coefficients(
                constraint, cs, w + 5 * k), dps)
            assert not got["removable"]
            bad = {q: (str(got[q]), mpmath.nstr(want[q], dps + 3))
                   for q in (*RATIONAL_KEYS, *POLE_KEYS) if not _agrees(got[q], want[q], dps)}
            assert not bad, (cs, bad)
    assert mpmath.mp.dps == 15


def test_stiffness_of_the_issue():
    """Fixed area, c_s = 1e-16, 1e-20, 1e-25: K = 221.0333759719... (the value at 0)."""
    ctx = mpmath.MPContext()
    ctx.dps = 40
    K0 = P.near_sphere("area", "0", 30)["stiffness"]
    assert abs(K0 - ctx.mpf("221.033375971953107233752975956")) < 1e-27
    for k in (16, 20, 25):
        K = P.near_sphere("area", f"1e-{k}", 30)["stiffness"]
        assert abs(K - K0) < 40 * mpmath.mpf(10) ** -k  # dK/dc_s ~ -34.5 at 0


@pytest.mark.parametrize("dps", [30, 60])
def test_legendre_integral_series_against_quadrature(dps):
    """int_0^{pi/2} P_nu(sin l) dl by its series (used by ell_p_slope) and by mpmath's
    quadrature, for real sigma on both sides of -1/4 (nu complex below) and complex."""
    ctx = mpmath.MPContext()
    ctx.dps = dps
    for s in (ctx.mpf("0.37"), ctx.mpf(2), ctx.mpf(-3), ctx.mpf(42), ctx.mpc("0.01", "0.05"),
              ctx.mpc(-1, 2), ctx.mpc("2.04", "-0.03")):
        nu = (-1 + ctx.sqrt(1 + 4 * s)) / 2
        q = ctx.quad(lambda t, nu=nu: ctx.legenp(nu, 0, ctx.sin(t)), [0, ctx.pi / 2])
        assert abs(P._legendre_integral(s, ctx) - q) < ctx.mpf(10) ** (2 - dps) * abs(q), s


def test_the_removable_circle_is_far_from_every_pole():
    """POLE_DISTANCE: the denominator of the closed forms has no zero within it of a
    removable point other than the point itself (the argument principle: its winding
    number on that circle is the point's own order, 2 at sigma = 0, 1 or 2 at sigma = 2)."""
    ctx = mpmath.MPContext()
    ctx.dps = 15

    def denominator(constraint, c):
        _s, _nu, P0, dP0 = P._legendre_values(constraint, c, ctx)
        if constraint == "area":
            return (c - 2) * dP0 + 2 * c * P0
        return 2 * c * (c - 4) * P0 + (c - 2) ** 2 * dP0
    order = {("area", 0): 2, ("area", 2): 1, ("volume", 0): 2, ("volume", 2): 2,
             ("volume", 4): 2}
    n = 256
    for (constraint, p), m in order.items():
        for radius in (P.REMOVABLE_RADIUS, P.POLE_DISTANCE * 0.99):
            args = [ctx.arg(denominator(constraint, p + radius * ctx.expjpi(2 * ctx.mpf(j) / n)))
                    for j in range(n + 1)]
            turns = sum((b - a + ctx.pi) % (2 * ctx.pi) - ctx.pi
                        for a, b in zip(args, args[1:])) / (2 * ctx.pi)
            # within POLE_DISTANCE also the other removable points (at 2 from p) count
            others = sum(order.get((constraint, q), 0) for q in (0, 2, 4)
                         if 0 < abs(q - p) < radius)
            assert abs(turns - (m + others)) < 1e-6, (constraint, p, radius, turns)


def test_command_line_prints_the_force_near_a_removable_point(capsys):
    """``asymptotic --regime sphere --cs 1e-25 --r0 1.001`` printed a force of 3.3e-11."""
    import json

    from numerics import cli

    assert cli.main(["asymptotic", "--regime", "sphere", "--constraint", "area", "--cs",
                     "1e-25", "--r0", "1.001", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["force"].startswith("0.2210333759719531072337529")
    assert out["stiffness"].startswith("221.033375971953107233752")


def test_disc_and_neck_profile_helpers_are_settled():
    """disc_at_rho and the real-t neck_profile: right to dps digits (against dps + 40)."""
    for dps in (15, 30):
        a, b = P.disc_at_rho("0.0123", "0.7", dps), P.disc_at_rho("0.0123", "0.7", dps + 40)
        assert all(_agrees(x, y, dps) for k in a for x, y in zip(a[k], b[k]))
        a = P.neck_profile("area", "1", "0.01", "30", dps)
        b = P.neck_profile("area", "1", "0.01", "30", dps + 40)
        assert all(_agrees(a[k], b[k], dps) for k in a)


def _naive_neck_second(constraint, cs, r0, w):
    """The neck's second order as written (asymptotics.neck_next): the closed forms of
    a_w, b_w, m_w with no care for 0/0, the generated coefficients, dh_B/dc_s by
    mpmath.diff (not predict's central difference), dotTheta_0 by mpmath.findroot of
    H = 0 at the ring from -1/r0 + c_s.  At sigma = 0 or 2 exactly: the mean of the
    neighbours at c_s +- 10^-(w/2 - 10)."""
    fn = P.MPFunctions(w)
    ctx = fn.ctx
    second = gen.neck_second_area if constraint == "area" else gen.neck_second_volume
    mcf = gen.max_constriction_area if constraint == "area" else gen.max_constriction_volume

    def coefficients(c):
        s = second(c, 1, 0, -1, fn)[0]
        if s == 0 or s == 2:
            d = ctx.mpf(10) ** -(w // 2 - 10)
            up, dn = coefficients(c + d), coefficients(c - d)
            return {k: (up[k] + dn[k]) / 2 for k in up}
        nu = (ctx.sqrt(1 + 4 * ctx.mpc(s)) - 1) / 2
        a = 1 / (ctx.gamma(2 + nu) * ctx.gamma(1 - nu))
        b = (ctx.sin(ctx.pi * nu) / ctx.pi * (2 * ctx.euler + 2 * ctx.digamma(1 + nu))
             + ctx.cos(ctx.pi * nu) - 1) / s
        m = (a - 1) / s
        k = dict(zip(gen.NECK_SECOND_NAMES, second(c, ctx.re(a), ctx.re(b), ctx.re(m), fn)))
        mc = dict(zip(gen.MC_NAMES, mcf(c, fn)))
        k.update(F0=mc["force_over_4pi"], h0=mc["energy"])
        return k

    csm, r0m = ctx.mpf(cs), ctx.mpf(r0)
    L = ctx.log(r0m)

    def energy(c):
        k = coefficients(c)
        return k["h0"] + k["F0"] / 2 * r0m + (k["h2L"] * L + k["h2"]) * r0m**2

    k = coefficients(csm)
    f4 = k["F0"] + (k["F1L"] * L + k["F1"]) * r0m
    lam_l = r0m * f4 / 2 - csm * ctx.diff(energy, csm)
    mu = lam_l if constraint == "area" else 0
    p = -2 * lam_l if constraint == "volume" else 0
    mc = dict(zip(gen.MC_NAMES, mcf(csm, fn)))

    def hamiltonian(td):
        kap = td + 1 / r0m - csm
        return r0m * kap**2 / 2 + (r0m * csm - 1) * kap - mu * r0m + p * r0m**2 / 2
    td = ctx.findroot(hamiltonian, -1 / r0m + csm, tol=ctx.mpf(10) ** -(w - 5))
    return {"theta_dot0": td, "theta_ddot0": -f4 / r0m, "mu": mu, "p": p,
            "energy": energy(csm), "force": 4 * ctx.pi * f4, "ell_p": mc["ell_p"],
            "area": mc["area"], "volume": mc["volume"],
            "total_mean_curvature": mc["total_mean_curvature"]}


NECK_SECOND_CASES = [  # (constraint, cs, r0): sigma = 0, ~0, ~2 (0/0 of the forms), plain
    ("area", "0", "1e-3"), ("area", "1e-25", "1e-3"), ("area", "-1", "0.01"),
    ("area", "2.8284271247461900976", "1e-4"),  # sigma = c_s/sqrt2 ~ 2 - 3e-21
    ("volume", "1", "1e-4"), ("volume", "0", "0.05"),
    ("volume", "5.039684199579492", "1e-3"),  # sigma ~ 0 again, c_s ~ 4 2^(1/3)
    ("volume", "2.5198420997897463295", "1e-3"),  # sigma ~ 2 (c_s ~ 2^(4/3))
]


@pytest.mark.parametrize("dps", [15, 30])
@pytest.mark.parametrize("constraint, cs, r0", NECK_SECOND_CASES)
def test_every_digit_of_the_neck_second_order(constraint, cs, r0, dps):
    """predict('neck', order=2) agrees to dps digits with the naive formulas at 40+ more
    digits (the reference settles itself): the 0/0 of b_w, m_w at sigma = 0 and of the
    generated forms at sigma = 2 cost no digit."""
    got = P.predict("neck", constraint, cs, r0, dps, order=2)
    ref = _settled_reference(lambda w: _naive_neck_second(constraint, cs, r0, w + 30), dps)
    assert set(got) == set(ref)
    bad = {k: (str(got[k]), mpmath.nstr(ref[k], dps + 3)) for k in ref
           if not _agrees(got[k], ref[k], dps, 2)}
    assert not bad, bad
    assert mpmath.mp.dps == 15
