"""Small neck: the first-order catenoid perturbation against the paper and the numerics."""

import sympy as sp

from asymptotics import catenoid as ct
from asymptotics import limits as lim
from asymptotics import shape_equations as se

t, C, cs = ct.t, ct.C, ct.cs


def test_zeroth_order_is_the_catenoid():
    z0 = ct.zeroth_order()
    assert sp.simplify(z0["R0"] - sp.sqrt(1 + t**2)) == 0
    assert z0["K0"] == 0


def test_parameter_orders_read_off_the_scaled_system():
    """c_s r0 is first order, mu r0^2 second, p r0^3 third: only c_s enters at first order."""
    assert ct.first_order()["orders"] == {"c_s": 1, "mu": 2, "p": 3}


def test_first_order_solution_satisfies_its_equations_and_bcs():
    fo = ct.first_order()
    (R1, Z1, T1, K1), eqs, _ = ct.first_order_equations()
    sub = {R1: fo["R1"], Z1: fo["Z1"], T1: fo["Theta1"], K1: fo["K1"]}
    for eq in eqs:
        assert ct.is_zero((eq.lhs - eq.rhs).subs(sub).doit())
    for k in ("R1", "Z1", "Theta1", "K1"):
        assert sp.simplify(fo[k].subs(t, 0)) == 0, k  # Cat:BCs


def test_paper_first_order_neck_agrees_at_zero_spontaneous_curvature():
    """The paper's printed r1, z1, Theta1, dTheta1, ddTheta1(0) equal ours at c_s = 0."""
    fo, paper = ct.first_order(), ct.paper_forms()
    for k in ("K1", "R1", "Z1", "Theta1", "dTheta1"):
        assert ct.is_zero((fo[k] - paper[k]).subs(cs, 0)), k
    assert fo["ddTheta1_0"] == paper["ddTheta1_0"]


def test_erratum_spontaneous_curvature_enters_at_first_order():
    """For c_s != 0 the paper's forms miss a c_s term: symbolically nonzero."""
    fo, paper = ct.first_order(), ct.paper_forms()
    for k in ("R1", "Z1", "Theta1"):
        diff = fo[k] - paper[k]
        assert not ct.is_zero(diff) and ct.is_zero(diff.subs(cs, 0)), k
    assert fo["dTheta1_0"] == cs and paper["dTheta1_0"] == 0
    assert ct.is_zero(fo["R1"] - paper["R1"] + cs * t**2 / (2 * sp.sqrt(1 + t**2)))
    assert len(ct.ERRATA) == 1


def test_force_in_the_limit_is_the_papers():
    """f0/(4 pi) = -(k_q - c_s) (Eq. f0maxconst), with k_q = 2 sqrt 2 for fixed area."""
    for constraint in ("area", "volume"):
        k_q = lim.max_constriction(constraint)["k_q"]
        pred = ct.predictions(k_q)
        assert sp.simplify(pred["force_over_4pi"] + (k_q - cs)) == 0
    pred = ct.predictions(2 * sp.sqrt(2))
    assert sp.simplify(pred["theta_dot0"] - (-1 / ct.eps + cs)) == 0
    # the paper's neck mean curvature k_mc = 2 sqrt2 t/R0 + c_s (1 - t/R0): agrees
    paper_k = 2 * sp.sqrt(2) * t / ct.R0 + cs * (1 - t / ct.R0)
    assert sp.simplify(pred["k_neck"] - paper_k) == 0


def test_limits_sphere_relation_is_the_papers():
    """Eq. eq:spheresclrl: r_s mu - p r_s^2/2 + c_s (r_s c_s/2 - 1) = 0."""
    R = lim.Rq
    paper = R * se.mu - se.p * R**2 / 2 + se.cs * (R * se.cs / 2 - 1)
    assert sp.simplify(lim.sphere_relation() * R**2 - paper) == 0
    assert lim._unit_sphere_check() == {"a": 1, "v": 1, "m": 1, "h": 1}


def test_max_constriction_against_the_papers_forms():
    ours, paper = lim.max_constriction("area"), lim.paper_forms()
    for k, v in paper["area"].items():
        assert sp.simplify(ours[k] - v) == 0, k
    # h^a_Bmc = (sqrt 2 - c_s/2)^2 (printed after Table II)
    assert sp.simplify(ours["energy"] - (sp.sqrt(2) - se.cs / 2) ** 2) == 0
    vol = lim.max_constriction("volume")
    for k, v in paper["volume"].items():
        assert sp.simplify(vol[k] - v) == 0, k
    assert vol["volume"] == 1 and ours["area"] == 1


def test_max_constriction_against_table_ii_printed_values():
    """Table II of the paper (printed, rounded): each closed form rounds to the printed cell."""
    ours = lim.max_constriction("area")
    printed = {"-1": ("-1.91", "3.66", "-3.83"), "0": ("0", "2", "-2.83"),
               "1": ("0.91", "0.84", "-1.83"), "2": ("0.83", "0.17", "-0.83"),
               "2.7": ("0.17", "0.004", "-0.13"), "2.75": ("0.11", "0.0015", "-0.08"),
               "3": ("-0.26", "0.0074", "0.17")}
    for c, cells in printed.items():
        sub = {se.cs: sp.Rational(c)}
        for expr, cell in zip((ours["mu"], ours["energy"], ours["force_over_4pi"]), cells):
            decimals = len(cell.split(".")[1]) if "." in cell else 0
            x = float(expr.subs(sub))
            assert abs(x - float(cell)) <= 0.5 * 10.0**-decimals + 1e-12, (c, x, cell)
