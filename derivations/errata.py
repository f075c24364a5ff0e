"""Errata of the paper found by our derivations: ``python -m derivations.errata --out DIR``.

Writes errata.tex: every closed form of the paper that the package derives, with
its kind -- ``verified`` (our derivation equals the printed form, compared here
symbolically), ``erratum`` (a wrong formula), ``typo`` (a misprinted value) or ``not in
the paper`` (ours, with what it is compared with: ``NEW``);
each erratum and typo is also checked against the numerics in the tests.  The
printed forms below are typed from the paper to be compared with, never used as
results.
"""

from __future__ import annotations

import sympy as sp

from asymptotics import catenoid as ct
from asymptotics import disc_limit as dl
from asymptotics import limits as lim
from asymptotics import near_sphere as ns
from asymptotics import shape_equations as se
from derivations._out import main_writing

cs = se.cs


def _sphere_energy():
    """h_B of the unit sphere from our quadrature density (kappa^2 r / 4 along it)."""
    state, _lam0 = ns.base_sphere("area")
    dens = se.quadrature_densities()[se.E].subs(state)
    return sp.simplify(sp.integrate(dens, (se.ell, 0, sp.pi / 2)))


def _sphere_relation_times_R2():
    R = lim.Rq
    return sp.expand(lim.sphere_relation() * R**2)


# (quantity, where in the paper, the printed form (typed from the paper, for comparison
# only), our derived form)
PRINTED = [
    ("h_B", "sphere, Eq. (hBsphere)", "(1 - c_s/2)**2", _sphere_energy),
    # the scaling relation: derived by a dilation of the equilibrium (limits.scaling_relation)
    (r"f_0 r_0/(4\pi)", "any equilibrium, Eq. (eq:phif0)",
     "(c_s**2 + 2*mu)*a - p*v - 2*c_s*m", lambda: lim.scaling_relation()),
    (r"r\mu - \frac{p}{2}r^2 + c_s(r c_s/2 - 1)", "sphere, Eq. (eq:spheresclrl), times R^2",
     "R*mu - p/2*R**2 + c_s*(R*c_s/2 - 1)", _sphere_relation_times_R2),
    ("h^a_{B,mc}", "maximum constriction, fixed area (Sec. on Fig. 14)", "(sqrt(2) - c_s/2)**2",
     lambda: lim.max_constriction("area")["energy"]),
    ("v^a_{mc}", "maximum constriction, fixed area (Fig. 13 text)", "1/sqrt(2)",
     lambda: lim.max_constriction("area")["volume"]),
    (r"2\ell_p", "the sphere (Fig. 13 text)", "pi",  # the pole: the first zero of r = cos l
     lambda: 2 * min(v for v in sp.solve(ns.base_sphere("area")[0][se.r], se.ell) if v > 0)),
    (r"2\ell_p", "maximum stretching, fixed area (Fig. 13 text)", "2*sqrt(2)",
     lambda: sp.limit(2 * dl.rim_profile()["ell_p"].subs(dl.r0_sym, sp.sqrt(2)), dl.rho, 0)),
    # maximum constriction (limits.max_constriction: two spheres, the scaling relation)
    (r"f^a_{0mc}/(4\pi)", "maximum constriction, fixed area, Eq. (Eq:f0maxconst)",
     lambda: lim.paper_forms()["area"]["force_over_4pi"],
     lambda: lim.max_constriction("area")["force_over_4pi"]),
    (r"\mu^a_{mc}", "maximum constriction, fixed area (after Eq. (Eq:escrelafix))",
     lambda: lim.paper_forms()["area"]["mu"], lambda: lim.max_constriction("area")["mu"]),
    (r"\mathrm{p}^v_{mc}", "maximum constriction, fixed volume (Sec. on Fig. 25)",
     "2**(1/3)*c_s*(c_s - 2**(4/3))", lambda: lim.max_constriction("volume")["p"]),
    (r"h^v_{B mc}", "maximum constriction, fixed volume (Sec. on Figs. 27, 28)",
     "(2**(4/3) - c_s)**2/2**(5/3)", lambda: lim.max_constriction("volume")["energy"]),
    (r"f^v_{0mc}/(4\pi)", "maximum constriction, fixed volume (Sec. on Figs. 27, 28)",
     "-(2**(4/3) - c_s)", lambda: lim.max_constriction("volume")["force_over_4pi"]),
    # the disc limit's leading order (disc_limit.leading_order; its force and energy are
    # errata, below)
    *[(name, "disc limit, fixed area (Sec. Equatorial stretching)",
       lambda key=key: dl.paper_forms()[key], lambda key=key: dl.leading_order()[key])
      for key, name in (("mu", r"\mu"), ("dotTheta_sq_of_Theta", r"\dot\Theta^2"),
                        ("theta_ddot", r"\ddot\Theta"))],
    # the small neck at first order, at c_s = 0 (the c_s terms are the erratum below);
    # the printed forms typed in catenoid.paper_forms
    *[(name, f"small neck, first order at $c_s = 0$, {label}",
       lambda key=key: ct.paper_forms()[key],
       lambda key=key: ct.first_order()[key].subs(cs, 0))
      for key, name, label in (("K1", r"\tilde k_{(1)}", "Eq. (Cat:k1sol)"),
                               ("R1", r"\tilde r_{(1)}", "Sec. Small neck"),
                               ("Z1", r"\tilde z_{(1)}", "Sec. Small neck"),
                               ("Theta1", r"\Theta_{(1)}", "Sec. Small neck"))],
]


def _stiffness_at_6():
    """The near-sphere stiffness K of fixed area at c_s = 6 (nu = 2), exactly."""
    K = ns.results("area")["stiffness"]
    P0, dP0 = ns.legendre_at_zero(sp.Integer(2))
    return sp.simplify(K.subs({ns.p0: P0, ns.p1: dP0, cs: 6}))


# Derived here and not in the paper: (quantity, where, our form, what it is compared with)
class _SymPyFunctions:
    """The generated functions' namespace on SymPy: their forms, exactly."""

    pi = sp.pi
    sqrt, log, power = staticmethod(sp.sqrt), staticmethod(sp.log), staticmethod(sp.Pow)

    @staticmethod
    def q(n, d):
        return sp.Rational(n, d)


def _neck_force_at_cs0(constraint):
    """f0/(4 pi) of the small neck one order further at c_s = 0, from the generated module
    (asymptotics.neck_next.results; sigma = 0: a_w, b_w, m_w = 1, 0, -1), exactly."""
    from asymptotics import _generated_asymptotic as gen

    fn = _SymPyFunctions()
    f = gen.neck_second_area if constraint == "area" else gen.neck_second_volume
    k = dict(zip(gen.NECK_SECOND_NAMES, f(0, 1, 0, -1, fn)))
    mc = lim.max_constriction(constraint)
    r0, L = sp.Symbol("r_0"), sp.Symbol(r"\ln r_0")
    return sp.nsimplify(mc["force_over_4pi"].subs(cs, 0) + k["F1L"] * r0 * L + k["F1"] * r0)


def _disc_second(key):
    """The disc limit through O(1) (asymptotics.disc_limit.second_order_results), exactly,
    from the generated module (its derivation costs ~25 s of 120-digit quadratures)."""
    from asymptotics import _generated_asymptotic as gen

    rho = dl.rho
    out = dict(zip(gen.DISC_SECOND_NAMES, gen.disc_second(rho, cs, _SymPyFunctions())))
    return sp.nsimplify(sp.expand(out[key]))


NEW = [
    ("K", "near sphere, fixed area: f0 = K eps to first order in eps = r0 - 1",
     lambda: ns.results("area")["stiffness"],
     "closed form in p_0 = P_nu(0), p_1 = P_nu'(0), nu (nu + 1) = c_s; checked against the "
     "numerics (guide)"),
    ("K(c_s = 6)", "near sphere, fixed area", _stiffness_at_6,
     "Solis-Cuevas and Vazquez-Montejo, Eur. Phys. J. E 49, 7 (2026): the critical force "
     "to begin the deformation vanishes at spontaneous curvature 6 -- agrees"),
    (r"f_0 r_0/(4\pi)", "any equilibrium (a derivation of eq:phif0)",
     lambda: lim.scaling_relation(), "the Lagrangian stationary under a dilation"),
    *[(name, "disc limit, fixed area, through $O(1)$", lambda key=key: _disc_second(key),
       "derived one order past the paper's leading order (the exact rim equation; "
       "relative errors $O(\\rho_D^3)$ against the numerics)")
      for key, name in (("force_over_4pi", r"f_0/(4\pi)"), ("mu", r"\mu"),
                        ("theta_ddot0", r"\ddot\Theta_0"))],
    (r"f_0/(4\pi)", "small neck, fixed area, $c_s = 0$, next order",
     lambda: _neck_force_at_cs0("area"),
     "matched asymptotics (asymptotics.neck\\_next); 1.3e-4 off the numerics at r0 = 1e-3"),
    (r"f_0/(4\pi)", "small neck, fixed volume, $c_s = 0$, next order",
     lambda: _neck_force_at_cs0("volume"),
     "matched asymptotics (asymptotics.neck\\_next); 1.0e-4 off the numerics at r0 = 1e-3"),
]


def same_form(a, b) -> bool:
    """Whether two closed forms are equal (SymPy's simplify; ``catenoid.is_zero`` for the
    atanh forms of the neck)."""
    return sp.simplify(a - b) == 0 or ct.is_zero(a - b)


def verified_rows():
    """[(quantity, where, printed, ours, kind)]: kind "verified" iff ours equals the
    printed form (SymPy), else "differs" (to be looked at: an erratum or a typo)."""
    names = {"c_s": cs, "mu": se.mu, "p": se.p, "R": lim.Rq, "rho_D": dl.rho,
             "Theta": dl.TH, "a": lim.A_sym, "v": lim.V_sym, "m": lim.M_sym}
    out = []
    for quantity, where, printed, ours in PRINTED:
        # a printed form typed here as text, or in the derivation module (a callable)
        printed_expr = printed() if callable(printed) else sp.sympify(printed, locals=names)
        derived = ours()
        same = same_form(derived, printed_expr)
        out.append((quantity, where, printed_expr, derived, "verified" if same else "differs"))
    return out

def render() -> str:
    rows = [r"\begin{tabular}{lllll}", r"\hline",
            r"quantity & kind & paper & corrected & why \\", r"\hline"]
    for where, errata in (("disc limit", dl.ERRATA), ("small neck", ct.ERRATA)):
        for e in errata:
            rows.append(f"${e['quantity']}$ ({where}) & erratum & ${e['paper']}$ & "
                        f"${e['corrected']}$ & {e['why']} \\\\")
    for e in lim.typos():
        rows.append(f"${e['quantity']}$ ({e['where']}) & typo & ${e['paper']}$ & "
                    f"${e['corrected']}$ & {e['why']} \\\\")
    for quantity, where, printed, derived, kind in verified_rows():
        why = "ours equals the printed form" if kind == "verified" else "CHECK: they differ"
        rows.append(f"${quantity}$ ({where}) & {kind} & ${sp.latex(printed)}$ & "
                    f"${sp.latex(derived)}$ & {why} \\\\")
    for quantity, where, ours, note in NEW:
        rows.append(f"${quantity}$ ({where}) & not in the paper & -- & "
                    f"${sp.latex(ours())}$ & {note} \\\\")
    rows += [r"\hline", r"\end{tabular}"]
    return "% generated by `python -m derivations.errata`; do not edit\n" + "\n".join(rows) + "\n"


def main(argv=None) -> int:
    return main_writing(__doc__.splitlines()[0], "errata.tex", render, argv)


if __name__ == "__main__":
    raise SystemExit(main())
