"""Disc limit (a = 1, r0 -> sqrt(2)): our leading order against the paper and the numerics."""

import math

import pytest
import sympy as sp

from asymptotics import disc_limit as dl
from asymptotics import shape_equations as se


def test_kappa_form_is_the_papers_first_integral():
    """Eliminating P_R from H = 0 reproduces the paper's Eq. EL:kappa (printed form)."""
    r, Th, kap = se.r, se.Theta, sp.Symbol("kappa", real=True)
    paper = -sp.sin(Th) * (kap * (kap / 2 - sp.sin(Th) / r + se.cs) - se.mu) - se.p * r / 2
    assert sp.simplify(dl.kappa_form() - paper) == 0


def test_leading_order_agrees_with_paper_where_it_should():
    ours, paper = dl.leading_order(), dl.paper_forms()
    for k in ("mu", "dotTheta_sq_of_Theta", "theta_ddot"):
        assert sp.simplify(ours[k] - paper[k]) == 0, k


def test_errata_force_and_energy():
    """The paper's printed f0 and h_B differ from the derivation by sqrt(2) and 4."""
    ours, paper = dl.leading_order(), dl.paper_forms()
    r0 = ours["r0_symbol"]
    pf = paper["force_over_4pi"].subs(paper["r0_symbol"], r0)
    assert sp.simplify(ours["force_over_4pi"] / pf - 1 / sp.sqrt(2)) == 0
    assert sp.simplify(ours["energy"] / paper["energy"] - sp.Rational(1, 4)) == 0
    assert len(dl.ERRATA) == 2


@pytest.fixture(scope="module")
def disc_numerics():
    from numerics import solve

    return [solve("area", 0, r0, dps=20, check_digits=False) for r0 in ("1.38", "1.40")]


def _gaps(shapes, key):
    ours = dl.leading_order()
    rho = sp.Symbol("rho_D", positive=True)
    out = []
    for s in shapes:
        rho_num = 1 / float(s.theta_dot0)  # rho_D = 1/dotTheta_0 (paper's definition)
        if key == "energy":
            pred = float(ours["energy"].subs(rho, rho_num))
            num = float(s.energy)
        else:
            pred = float(ours["force_over_4pi"].subs({rho: rho_num,
                                                      ours["r0_symbol"]: float(s.r0)}))
            num = -float(s.r0) * float(s.theta_ddot0)
        out.append((rho_num, abs(pred - num) / num, pred / num))
    return out


@pytest.mark.parametrize("key,paper_factor", [("energy", 4.0), ("force", math.sqrt(2))])
def test_disc_limit_against_numerics(disc_numerics, key, paper_factor):
    """Our leading order is off by O(rho_D) (fitted slope ~1); the paper's by a fixed factor."""
    (r1, e1, q1), (r2, e2, q2) = _gaps(disc_numerics, key)
    assert e2 < e1 < 0.1
    slope = math.log(e1 / e2) / math.log(r1 / r2)
    assert 0.75 < slope < 1.3, slope
    # the paper's printed form = ours * paper_factor: off by that factor, not by O(rho)
    assert abs(q2 * paper_factor - paper_factor) < 0.05 * paper_factor
    assert abs(q2 * paper_factor - 1) > 0.3


def test_the_disc_side_of_the_quadrature_forms_no_one_minus_s():
    """disc_limit._in_t writes the functions singular at the disc in t = 1 - s before s is
    replaced: at t = 1e-200 and 30 digits they are right to 25 digits (against 1 - t
    carried exactly at 250 digits); substituted after, atanh(1 - t) would be SymPy's
    -atanh(t - 1), and t - 1 rounds to -1 there."""
    import mpmath
    import sympy as sp

    from asymptotics import disc_limit as dl

    s = dl.s_var
    for expr in (sp.atanh(s), sp.asin(s) - sp.pi / 2, sp.log(1 - s), sp.sqrt(1 - s**2),
                 s * sp.atanh(s) / sp.sqrt(1 - s**2)):
        t, e_t = dl._in_t(expr)
        assert s not in sp.expand(e_t).free_symbols
        f_t, f_s = sp.lambdify(t, sp.expand(e_t), "mpmath"), sp.lambdify(s, expr, "mpmath")
        with mpmath.workdps(250):
            exact = f_s(1 - mpmath.mpf("1e-200"))
        with mpmath.workdps(30):
            got = f_t(mpmath.mpf("1e-200"))
            assert abs(got - exact) < mpmath.mpf("1e-25") * abs(exact), (expr, got, exact)
    t = sp.Symbol("t", positive=True)  # why: SymPy turns atanh(1 - t) into -atanh(t - 1)
    assert sp.atanh(1 - t) == -sp.atanh(t - 1)
