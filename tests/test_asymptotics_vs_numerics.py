"""First-order neck theory and disc limit against the high-precision numerics: fitted slopes.

Each error is fitted as C r0^s over r0 in {1e-2, 1e-3, 1e-4}; the slope s is
what the next order predicts (1, or 2 for the neck profile, lowered a little
by the logarithms of the matched neck, r0 ln r0).  Fixed volume is checked
at c_s in {0, 1}: at c_s = 2.5 the branch from the sphere turns at r0 ~ 0.50
and never reaches a small neck (see the closing notes of issue 3).
"""

import mpmath
import numpy as np
import pytest

from asymptotics import predict as P

R0S = ("1e-2", "1e-3", "1e-4")
CASES = [("area", 0), ("area", 1), ("area", 2.5), ("volume", 0), ("volume", 1)]
T_PROFILE = (0.5, 1.0, 2.0, 4.0)


def slope(r0s, errs):
    return float(np.polyfit(np.log([float(r) for r in r0s]), np.log(np.abs(errs)), 1)[0])


@pytest.fixture(scope="module")
def neck_data():
    from numerics import solve

    out = {}
    for constraint, cs in CASES:
        for r0 in R0S:
            s = solve(constraint, cs, r0, dps=15, check_digits=False)
            r = mpmath.mpf(r0)
            prof = [s.profile.quantities(r * tv) for tv in T_PROFILE]
            out[constraint, cs, r0] = (s, prof)
    return out


@pytest.mark.parametrize("constraint,cs", CASES)
def test_neck_equator_quantities_converge_at_first_order(neck_data, constraint, cs):
    lam = "mu" if constraint == "area" else "p"
    errs = {k: [] for k in ("theta_dot0", "theta_ddot0", "force", lam)}
    for r0 in R0S:
        s, _ = neck_data[constraint, cs, r0]
        pred = P.predict("neck", constraint, cs, r0, dps=15)
        for k in errs:
            errs[k].append(float(getattr(s, k) - pred[k]))
    # theta_dot0 = -1/r0 + c_s + O(r0) (the c_s term is the erratum: without it the
    # error would tend to c_s, slope 0)
    if max(abs(e) for e in errs["theta_dot0"]) > 1e-12:
        assert slope(R0S, errs["theta_dot0"]) > 0.9
    # r0 ddotTheta_0 and f0 converge like r0 ln r0; mu or p like r0
    rel = [e * float(r) for e, r in zip(errs["theta_ddot0"], R0S)]
    assert 0.75 < slope(R0S, rel) < 1.1
    assert 0.75 < slope(R0S, errs["force"]) < 1.1
    assert 0.9 < slope(R0S, errs[lam]) < 1.1


def test_paper_theta_dot0_misses_c_s(neck_data):
    """The paper's Theta_(1) (no c_s term) has dotTheta_0 r0 + 1 -> 0; it tends to c_s r0."""
    for r0 in R0S:
        s, _ = neck_data["area", 1, r0]
        r = float(r0)
        assert abs(float(s.theta_dot0) + 1 / r - 1) < 2 * r  # ours: c_s = 1 within O(r0)
        assert abs(float(s.theta_dot0) + 1 / r) > 0.9  # the paper's: off by c_s


@pytest.mark.parametrize("constraint,cs", CASES)
def test_neck_profile_first_order_raises_the_order(neck_data, constraint, cs):
    """r, z at ell = r0 t: the catenoid alone errs like r0 (relative), first order like r0^2."""
    e0, e1, ez1, ek = [], [], [], []
    for r0 in R0S:
        s, prof = neck_data[constraint, cs, r0]
        r = float(r0)
        th = P.neck_profile(constraint, cs, r0, np.array(T_PROFILE), fn=P.numpy_functions())
        rn = np.array([float(q["r"]) for q in prof]) / r
        zn = np.array([float(q["z"]) for q in prof]) / r
        kn = np.array([float(q["k"]) for q in prof])
        e0.append(np.max(np.abs(rn - th["r_catenoid"] / r)))
        e1.append(np.max(np.abs(rn - th["r"] / r)))
        ez1.append(np.max(np.abs(zn - th["z"] / r)))
        ek.append(np.max(np.abs(kn - th["k"])))
    assert 0.9 < slope(R0S, e0) < 1.1
    assert slope(R0S, e1) > 1.5 and slope(R0S, ez1) > 1.5
    assert all(a < b for a, b in zip(e1, e0))
    # the neck mean curvature, c_s at the ring rising to k_q: error like r0 ln r0
    assert 0.75 < slope(R0S, ek) < 1.1


RHOS_R0 = ("1.38", "1.40", "1.41")


@pytest.fixture(scope="module")
def disc_data():
    from numerics import solve

    return {r0: solve("area", 0, r0, dps=15, check_digits=False) for r0 in RHOS_R0}


def test_disc_limit_quantities_converge(disc_data):
    """predict('disc') at r0: rho_D from r0 through O((r0 - sqrt2)^3), then mu, f0, h_B
    through the second order (disc_limit.second_order_results): relative errors
    O(rho_D^3); l_p, z_pole first order; r0(rho_D) through O(rho_D^3): error O(rho_D^4);
    the validity estimate (the derived third order against the second) is the size of
    the errors: the largest of them is 0.7 .. 1.4 times it, none above 1.4 times."""
    rhos, rel = [], {k: [] for k in ("mu", "force", "energy", "ell_p", "z_pole", "r0")}
    for r0, s in disc_data.items():
        rho = 1 / s.theta_dot0  # rho_D of the numerical solution
        pred = P.predict("disc", "area", 0, r0, dps=15)
        rhos.append(float(rho))
        bound = P.validity("disc", "area", 0, r0, pred["rho_D"])["next_order"]
        for k in ("mu", "force", "energy", "theta_ddot0", "theta_dot0"):
            rel.setdefault(k, []).append(float(s.__getattribute__(k) / pred[k] - 1))
            assert abs(rel[k][-1]) < 1.4 * bound, (k, r0, rel[k][-1], bound)
        largest = max(abs(rel[k][-1]) for k in ("mu", "force", "energy", "theta_ddot0",
                                                 "theta_dot0"))
        assert 0.7 < largest / bound < 1.4, (r0, largest, bound)
        # l_p and z_pole carry their O(rho) term: the error is O(rho^2) absolute
        rel["ell_p"].append(float(s.ell_p - pred["ell_p"]))
        rel["z_pole"].append(float(s.z_pole - pred["z_pole"]) / float(rho))
        rel["r0"].append(float(s.r0 - P.disc_at_rho(rho, 0, 20)["r0"][2]))
    for k in ("mu", "force", "energy"):
        assert 2.7 < slope(rhos, rel[k]) < 3.3, (k, slope(rhos, rel[k]))
    assert 0.8 < slope(rhos, rel["z_pole"]) < 1.3
    assert 3.7 < slope(rhos, rel["r0"]) < 4.3, slope(rhos, rel["r0"])
    assert slope(rhos, rel["ell_p"]) > 1.7


def test_disc_limit_next_order_raises_the_order(disc_data):
    """At the numerics' own rho_D: leading order errs like rho (relative), next order like rho^2."""
    rhos, e_lead, e_next = [], {}, {}
    for s in disc_data.values():
        rho = 1 / s.theta_dot0
        rhos.append(float(rho))
        pred = P.disc_at_rho(rho, 0, dps=15)
        num = {"mu": s.mu, "theta_ddot0": s.theta_ddot0, "energy": s.energy,
               "force_over_4pi": s.force / (4 * mpmath.pi)}
        for k, (lead, nxt, _second) in pred.items():
            if k == "r0":
                continue
            e_lead.setdefault(k, []).append(float(num[k] / lead - 1))
            e_next.setdefault(k, []).append(float(num[k] / nxt - 1))
    for k in ("theta_ddot0", "energy", "force_over_4pi"):
        assert 0.8 < slope(rhos, e_lead[k]) < 1.3, k
        assert slope(rhos, e_next[k]) > 1.7, (k, slope(rhos, e_next[k]))
        assert all(abs(a) < abs(b) for a, b in zip(e_next[k], e_lead[k])), k
    # mu has no 1/rho term (M1 = 0): its leading-order error is already O(rho^2)
    assert slope(rhos, e_lead["mu"]) > 1.7


def test_disc_constant_terms_by_richardson():
    """The O(1) terms of h_B (asymptotics.disc_limit.next_order) and of f0/(4 pi)
    (second_order_results) derived by SymPy are what the numerics extrapolate to
    (Richardson in rho_D over 2e-2 .. 2.5e-3, 20 digits).  The force's constant was
    once identified from these numbers as 5 sqrt2/4 - 2; the derivation now gives it
    (and the test below that it is that number exactly at c_s = 0)."""
    from numerics.tools.limit_checks import disc_constants

    c = disc_constants()
    pred = P.disc_at_rho(c["rho_D"][0], 0, dps=30)
    derived = pred["energy"][1] - pred["energy"][0]  # the O(1) term of the next-order h_B
    e = c["energy"]
    assert e["error"] < 1e-6
    assert abs(e["constant"] - derived) < 10 * e["error"] + 1e-12
    # and without the derived 1/rho_D terms the remainder would not converge at all
    assert abs(e["remainders"][0] - derived) > 1e3 * e["error"]
    f = c["force_over_4pi"]
    constant = pred["force_over_4pi"][2] - pred["force_over_4pi"][1]  # the O(1) term
    assert f["error"] < 1e-5
    assert abs(f["constant"] - constant) < 10 * f["error"] + 1e-12


def test_disc_derived_force_constant_is_the_identified_one():
    """SymPy: the O(1) term of f0/(4 pi) is 5 sqrt2/4 - 2 - (pi/2 - 1) c_s (derived, its
    rim integrals identified by PSLQ and held to 55 digits), and mu's is M2 =
    -c_s^2/2 + c_s/sqrt2 - 1/4; the generated function says the same at 50 digits."""
    import sympy as sp

    from asymptotics import _generated_asymptotic as gen
    from asymptotics import disc_limit as dl

    o = dl.second_order()
    cs = dl.se.cs
    assert sp.simplify(o["M2"] - (-cs**2 / 2 + cs / sp.sqrt(2) - sp.Rational(1, 4))) == 0
    fn = P.MPFunctions(60)
    for cs in (0, 1, "-2.5"):
        csm = fn.num(cs)
        rho = fn.num("1e-3")  # the force is a polynomial in 1/rho: any rho tests it
        f = dict(zip(gen.DISC_SECOND_NAMES, gen.disc_second(rho, csm, fn)))["force_over_4pi"]
        lead = fn.sqrt(2) / (2 * rho**2) + (fn.sqrt(2) - 1) / rho
        expect = 5 * fn.sqrt(2) / 4 - 2 - (fn.pi / 2 - 1) * csm
        assert abs(f - lead - expect) < fn.num("1e-45"), cs


@pytest.mark.parametrize("cs", [0, 1, -1])
def test_disc_second_order_against_numerics(cs):
    """At the numerics' own rho_D = 1/dotTheta_0 (r0 for rho_D = 1e-2, 3e-3, 1.2e-3 at
    c_s = 0; 2e-2, 1e-2, 5e-3 otherwise):
    through the second order the relative errors of f0, ddotTheta_0, mu and h_B fall like
    rho_D^3 (fitted 2.7 .. 3.3) and r0(rho_D)'s like rho_D^4; at rho_D = 1.2e-3 the force
    agrees to 1e-8 relative (the issue asked for 1e-6; measured 1.6e-9 at c_s = 0)."""
    from numerics import solve
    from numerics.tools.limit_checks import r0_of_rho_D

    rhos, errs = [], {}
    # c_s != 0 over 2e-2 .. 5e-3 (cheaper; at c_s = 1, rho_D = 3e-3 the solver once hung:
    # a NaN step size in DOP853, tests/test_reliability.py)
    targets = (1e-2, 3e-3, 1.2e-3) if cs == 0 else (2e-2, 1e-2, 5e-3)
    for target in targets:
        s = solve("area", cs, r0_of_rho_D(target), dps=20, check_digits=False)
        assert s.success
        rho = 1 / s.theta_dot0
        rhos.append(float(rho))
        pred = P.disc_at_rho(rho, cs, dps=25)
        num = {"force_over_4pi": s.force / (4 * mpmath.pi), "theta_ddot0": s.theta_ddot0,
               "mu": s.mu, "energy": s.energy}
        for k, v in num.items():
            errs.setdefault(k, []).append(float(v / pred[k][2] - 1))
        errs.setdefault("r0", []).append(float(s.r0 - pred["r0"][2]))
    for k, e in errs.items():
        want = (3.7, 4.3) if k == "r0" else (2.7, 3.3)
        assert want[0] < slope(rhos, e) < want[1], (k, slope(rhos, e), e)
    if cs == 0:
        assert abs(errs["force_over_4pi"][-1]) < 1e-8


def test_disc_second_order_obeys_the_force_energy_law():
    """f0 = 8 pi dh_B/dr0 along the generated second order: dh_B/drho_D against
    (f0/(8 pi)) dr0/drho_D, by mpmath differentiation at 40 digits.  Both sides are ~
    1/rho^2; h_B's O(rho_D) term was made to match the O(1) part, so what is left is
    O(rho_D) (products reaching past the orders kept): relative to the sides, rho_D^3,
    fitted over rho_D = 1e-2 .. 1e-4 (the 1/rho_D part vanishing was asserted in the
    derivation: it ties the area's q2 to the force's 1/rho term)."""
    from asymptotics import _generated_asymptotic as gen

    fn = P.MPFunctions(40)
    ctx = fn.ctx

    def part(rho, name, cs):
        return dict(zip(gen.DISC_SECOND_NAMES, gen.disc_second(rho, cs, fn)))[name]

    for cs in (fn.num(0), fn.num("0.7")):
        rhos, mism = [], []
        for rho in (fn.num("1e-2"), fn.num("1e-3"), fn.num("1e-4")):
            dh = ctx.diff(lambda x, cs=cs: part(x, "energy", cs), rho)
            dr0 = ctx.diff(lambda x, cs=cs: part(x, "r0", cs), rho)
            side = part(rho, "force_over_4pi", cs) / 2 * dr0
            rhos.append(float(rho))
            mism.append(float((dh - side) / side))
        assert 2.8 < slope(rhos, mism) < 3.2, (slope(rhos, mism), mism)


@pytest.mark.slow
def test_disc_next_order_slope_over_two_decades():
    """rho_D = 1e-2, 1e-3, 1e-4 (the last: 1600 nodes, ~5 min): through the next order the
    relative errors of ddotTheta_0, f0 and h_B fall like rho_D^2 (h_B with its derived O(1)
    term: like rho_D^2 too), fitted over two decades; through the second order like
    rho_D^3 (the issue's "slope of the remaining error over 1e-2 .. 1e-4"), r0(rho_D)'s
    like rho_D^4."""
    from numerics import solve
    from numerics.tools.limit_checks import r0_of_rho_D

    rhos, errs, second = [], {}, {}
    for rho in (1e-2, 1e-3, 1e-4):
        s = solve("area", 0, r0_of_rho_D(rho), dps=20)
        assert s.success and s.correct_digits >= 17
        r = 1 / s.theta_dot0
        rhos.append(float(r))
        pred = P.disc_at_rho(r, 0, dps=30)
        num = {"theta_ddot0": s.theta_ddot0, "energy": s.energy,
               "force_over_4pi": s.force / (4 * mpmath.pi)}
        for k, v in num.items():
            errs.setdefault(k, []).append(float(v / pred[k][1] - 1))
            second.setdefault(k, []).append(float(v / pred[k][2] - 1))
        second.setdefault("r0", []).append(float(s.r0 - pred["r0"][2]))
    for k, e in second.items():
        want = (3.7, 4.3) if k == "r0" else (2.8, 3.2)
        assert want[0] < slope(rhos, e) < want[1], (k, slope(rhos, e), e)
    for k in ("theta_ddot0", "force_over_4pi"):
        assert 1.8 < slope(rhos, errs[k]) < 2.2, (k, slope(rhos, errs[k]))
    # h_B ~ 1/rho: with its O(1) term the remainder is O(rho), relative O(rho^2)
    assert 1.8 < slope(rhos, errs["energy"]) < 2.2, slope(rhos, errs["energy"])


def test_the_disc_third_order_against_the_numerics(disc_data):
    """The third order (disc_limit.third_order_results: w2 in closed form, M3 from the
    ring's double pole, w3'(pi/2) and the area's fourth order by quadrature, with the
    cancelling terms of the expanded integrands merged first) at the numerics' own rho_D:
    f0, mu, ddotTheta_0 and h_B err like rho_D^4 relative (fitted slope 3.6 .. 4.4; the
    second order's 3), r0(rho_D) like rho_D^5 (its q4 = 0.30857 at c_s = 0 against the
    numerics' (r0 - r0_2(rho))/rho^4 = 0.3109, 0.3130 at rho = 2.7e-3, 5.1e-3)."""
    from asymptotics import _generated_asymptotic as gen

    fn = P.MPFunctions(20)
    rhos, rel = [], {}
    for s in disc_data.values():
        rho = fn.ctx.mpf(1) / P._into(fn.ctx, s.theta_dot0)
        rhos.append(float(rho))
        third = dict(zip(gen.DISC_SECOND_NAMES, gen.disc_third(rho, fn.ctx.zero, fn)))
        second = dict(zip(gen.DISC_SECOND_NAMES, gen.disc_second(rho, fn.ctx.zero, fn)))
        num = {"mu": s.mu, "theta_ddot0": s.theta_ddot0, "energy": s.energy,
               "force_over_4pi": s.force / (4 * mpmath.pi), "r0": s.r0}
        for k, v in num.items():
            e3 = float(v - third[k]) if k == "r0" else float(v / third[k] - 1)
            e2 = float(v - second[k]) if k == "r0" else float(v / second[k] - 1)
            rel.setdefault(k, []).append(e3)
            assert abs(e3) < 0.2 * abs(e2), (k, rho, e3, e2)
    for k in ("mu", "theta_ddot0", "energy", "force_over_4pi"):
        assert 3.6 < slope(rhos, rel[k]) < 4.4, (k, slope(rhos, rel[k]))
    assert 4.5 < slope(rhos, rel["r0"]) < 5.5, slope(rhos, rel["r0"])
