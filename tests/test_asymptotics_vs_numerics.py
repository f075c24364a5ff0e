"""First-order neck theory and disc limit against the high-precision numerics: fitted slopes.

Each error is fitted as C r0^s over r0 in {1e-2, 1e-3, 1e-4}; the slope s is
what the next order predicts (1, or 2 for the neck profile, lowered a little
by the logarithms of the matched neck, r0 ln r0).  Fixed volume is checked
at c_s in {0, 1}: at c_s = 2.5 the branch from the sphere turns at r0 ~ 0.50
and never reaches a small neck (see the closing notes of issue 3).
"""

import math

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
    """Leading order in rho_D = 1/dotTheta_0: relative errors O(rho_D); l_p, z_pole first order."""
    rhos, rel = [], {k: [] for k in ("mu", "force", "energy", "ell_p", "z_pole", "r0")}
    for r0, s in disc_data.items():
        rho = 1 / float(s.theta_dot0)  # rho_D of the numerical solution
        pred = P.predict("disc", "area", 0, r0, dps=15)
        rhos.append(rho)
        for k in ("mu", "force", "energy"):
            rel[k].append(float(s.__getattribute__(k) / pred[k] - 1))
        # l_p and z_pole carry their O(rho) term: the error is O(rho^2) absolute
        rel["ell_p"].append(float(s.ell_p - pred["ell_p"]))
        rel["z_pole"].append(float(s.z_pole - pred["z_pole"]) / rho)
        # r0(rho_D) at first order: sqrt2 - 2 (sqrt2 - 1) rho, error O(rho^2)
        rel["r0"].append(float(r0) - (math.sqrt(2) - 2 * (math.sqrt(2) - 1) * rho))
    for k in ("mu", "force", "energy", "z_pole"):
        assert 0.8 < slope(rhos, rel[k]) < 1.3, (k, slope(rhos, rel[k]))
    assert slope(rhos, rel["r0"]) > 1.7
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
        for k, (lead, nxt) in pred.items():
            e_lead.setdefault(k, []).append(float(num[k] / lead - 1))
            e_next.setdefault(k, []).append(float(num[k] / nxt - 1))
    for k in ("theta_ddot0", "energy", "force_over_4pi"):
        assert 0.8 < slope(rhos, e_lead[k]) < 1.3, k
        assert slope(rhos, e_next[k]) > 1.7, (k, slope(rhos, e_next[k]))
        assert all(abs(a) < abs(b) for a, b in zip(e_next[k], e_lead[k])), k
    # mu has no 1/rho term (M1 = 0): its leading-order error is already O(rho^2)
    assert slope(rhos, e_lead["mu"]) > 1.7


def test_disc_constant_terms_by_richardson():
    """The O(1) term of h_B derived by SymPy (asymptotics.disc_limit.next_order) is what
    the numerics extrapolate to (Richardson in rho_D over 2e-2 .. 2.5e-3, 20 digits).
    The O(1) term of f0/(4 pi) is not derived: the numerics give -0.2322330470..., which
    is 5 sqrt2/4 - 2 to the digits the extrapolation has (identified, not derived)."""
    from numerics.tools.limit_checks import disc_constants

    c = disc_constants()
    lead = P.disc_at_rho(c["rho_D"][0], 0, dps=30)["energy"]
    derived = lead[1] - lead[0]  # the O(1) term of the next-order h_B
    e = c["energy"]
    assert e["error"] < 1e-6
    assert abs(e["constant"] - derived) < 10 * e["error"] + 1e-12
    # and without the derived 1/rho_D terms the remainder would not converge at all
    assert abs(e["remainders"][0] - derived) > 1e3 * e["error"]
    f = c["force_over_4pi"]
    assert f["error"] < 1e-5
    assert abs(f["constant"] - (5 * mpmath.sqrt(2) / 4 - 2)) < 10 * f["error"] + 1e-12


@pytest.mark.slow
def test_disc_next_order_slope_over_two_decades():
    """rho_D = 1e-2, 1e-3, 1e-4 (the last: 1600 nodes, ~5 min): through the next order the
    relative errors of ddotTheta_0, f0 and h_B fall like rho_D^2 (h_B with its derived O(1)
    term: like rho_D^2 too), fitted over two decades."""
    from numerics import solve
    from numerics.tools.limit_checks import r0_of_rho_D

    rhos, errs = [], {}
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
    for k in ("theta_ddot0", "force_over_4pi"):
        assert 1.8 < slope(rhos, errs[k]) < 2.2, (k, slope(rhos, errs[k]))
    # h_B ~ 1/rho: with its O(1) term the remainder is O(rho), relative O(rho^2)
    assert 1.8 < slope(rhos, errs["energy"]) < 2.2, slope(rhos, errs["energy"])
