"""Spheres, quasispheres and the limit of maximum constriction (r0 -> 0), derived.

* ``sphere_relation``: a sphere of radius R solves the shape equations iff
  the kappa form (``disc_limit.kappa_form``) vanishes on it; this gives the
  relation between mu, p, c_s and R (the paper's Eq. eq:spheresclrl).
* ``quasisphere_radius``: at maximum constriction the vesicle is two
  spheres joined by a vanishing neck, each carrying half the area (fixed
  area: 2 R^2 = 1) or half the volume (fixed volume: 2 R^3 = 1), with the
  reduced a and v computed from our own quadrature densities.
* ``max_constriction``: mu or p, h_B, f0, a, v, m, l_p of that limit.  The
  multiplier comes twice -- from the sphere relation and from the scaling
  relation (Eq. scalrelsimp / eq:phif0: f0 r0/(4 pi) = (c_s^2 + 2 mu) a - p v
  - 2 c_s m, checked along every numerical solution as ``force_agreement``)
  with f0 finite, so f0 r0 -> 0 -- and the two must agree (asserted).  The
  force is the neck's: f0/(4 pi) = -(k_q - c_s) (``catenoid``).
"""

from __future__ import annotations

import functools

import sympy as sp

from . import disc_limit as dl
from . import shape_equations as se

Rq = sp.Symbol("R", positive=True)
ell = se.ell


def _sphere_state(R):
    """Half meridian of a sphere of radius R, neck-or-equator at ell = 0 pointing up.

    For the quasisphere the half vesicle (from the vanishing neck to the
    pole) is a whole sphere: r = R sin(ell/R), Theta = ell/R (up to the
    orientation at the neck), ell in [0, pi R].
    """
    return {se.r: R * sp.sin(ell / R), se.Theta: ell / R}


@functools.cache
def sphere_relation() -> sp.Expr:
    """Expression that vanishes iff a sphere of radius R solves the shape equations."""
    kap = sp.Symbol("kappa", real=True)
    st = _sphere_state(Rq)
    # on a sphere kappa = 2/R - c_s is constant: cos(Theta) dkappa/dell = 0
    f = dl.kappa_form().subs(kap, 2 / Rq - se.cs).subs(st)
    f = sp.simplify(f / st[se.r])  # proportional to r along the whole meridian
    assert not f.has(ell), f
    return sp.expand(f)


@functools.cache
def sphere_integrals(R=Rq, cs=se.cs) -> dict[str, sp.Expr]:
    """a, v, m, h_B and l_p of the pair of spheres of radius R (quadrature densities)."""
    st = _sphere_state(R)
    dens = se.quadrature_densities()
    kappa = 2 / R - cs
    sub = {**st, se.P: st[se.r] * kappa, se.cs: cs}
    out = {}
    for name, sym in (("area", se.A), ("volume", se.V), ("total_mean_curvature", se.M),
                      ("energy", se.E)):
        out[name] = sp.simplify(sp.integrate(dens[sym].subs(sub), (ell, 0, sp.pi * R)))
    out["ell_p"] = sp.pi * R
    return out


def _unit_sphere_check():
    """The unit sphere (equator to pole, quarter circle) has a = v = m = h_B = 1 at c_s = 0."""
    dens = se.quadrature_densities()
    st = {se.r: sp.cos(ell), se.Theta: ell + sp.pi / 2, se.P: 2 * sp.cos(ell), se.cs: 0}
    return {k: sp.integrate(dens[s].subs(st), (ell, 0, sp.pi / 2))
            for k, s in (("a", se.A), ("v", se.V), ("m", se.M), ("h", se.E))}


@functools.cache
def quasisphere_radius(constraint: str) -> sp.Expr:
    integ = sphere_integrals()
    key = {"area": "area", "volume": "volume"}[constraint]
    sols = [s for s in sp.solve(sp.Eq(integ[key], 1), Rq) if s.is_positive]
    assert len(sols) == 1, sols
    return sp.nsimplify(sp.simplify(sols[0]))


@functools.cache
def free_quasisphere_radii(constraint: str) -> tuple[sp.Expr, ...]:
    """Radii R of a free sphere (no ring) sharing the multiplier of the vesicle: the roots
    of ``sphere_relation`` with p = 0 (fixed area: one root, in mu) or mu = 0 (fixed
    volume: two roots, in p; the first is the one that stays finite as p -> 0).

    These are the quasispheres of a limit shape with a closed neck (``numerics.
    limit_shapes``): a central part held by the ring, joined through vanishing necks to
    two free spheres above and below (the paper's r_s, Secs. on c_s > 2.7 and
    c_s > 2.25)."""
    if constraint == "area":
        sols = sp.solve(sphere_relation().subs(se.p, 0), Rq)
    else:
        sols = sp.solve(sphere_relation().subs(se.mu, 0), Rq)
        # order: the root regular at p -> 0 first, written without the cancellation
        # (c_s^2 - sqrt(...))/(2p) that loses every digit as p -> 0
        sols = sorted(sols, key=lambda s: 0 if sp.limit(s, se.p, 0).is_finite else 1)
        num, den = sp.fraction(sp.together(sols[0]))
        root = next(a for a in sp.preorder_traversal(num) if isinstance(a, sp.Pow)
                    and a.exp == sp.Rational(1, 2))
        conj = num.subs(root, -root)
        stable = sp.simplify(sp.expand(num * conj)) / sp.simplify(den * conj)
        assert sp.simplify(stable - sols[0]) == 0, stable
        sols[0] = stable
    assert len(sols) == (1 if constraint == "area" else 2), sols
    return tuple(sp.simplify(s) for s in sols)


A_sym, V_sym, M_sym, K2_sym = sp.symbols("a v m I_2", real=True)  # I_2: int kappa^2 dA/(4 pi)


@functools.cache
def scaling_relation() -> sp.Expr:
    """f0 r0/(4 pi) of an equilibrium in its global quantities, derived by a dilation.

    The Lagrangian of ``shape_equations.hamiltonian`` over the whole vesicle, reduced
    (over 8 pi k_B): h_B + (mu/2) a - (p/6) v + f (r0 - R), where f = f0/(8 pi) is the
    ring's multiplier and R the radius the membrane has at the ring; h_B = (1/(16 pi))
    int (kappa - c_s)^2 dA with kappa the sum of the principal curvatures.  A dilation
    by s maps an admissible shape to one (kappa -> kappa/s, dA -> s^2 dA, R -> s R), and
    at an equilibrium L is stationary under it: d/ds at s = 1 gives, with int kappa dA =
    8 pi m and A = 4 pi a,

        f0 r0/(4 pi) = (c_s^2 + 2 mu) a - p v - 2 c_s m

    (the paper's eq:phif0, verified in the errata table)."""
    s, f, r0 = sp.symbols("s f r_0", positive=True)
    cs, mu, p = se.cs, se.mu, se.p
    # (1/(16 pi)) [int kappa^2 dA - 2 c_s int kappa dA + c_s^2 A], each scaled by s^k
    h = (4 * sp.pi * K2_sym - 2 * cs * s * 8 * sp.pi * M_sym + cs**2 * s**2 * 4 * sp.pi * A_sym) \
        / (16 * sp.pi)
    lag = h + mu / 2 * s**2 * A_sym - p / 6 * s**3 * V_sym - f * s * r0
    (f_eq,) = sp.solve(sp.diff(lag, s).subs(s, 1), f)
    return sp.expand(8 * sp.pi * f_eq * r0 / (4 * sp.pi))


def scaling_relation_lhs(a, v, m, mu, p, cs):
    """f0 r0 / (4 pi) from the global quantities (``scaling_relation``, derived; Eq.
    eq:phif0 of the paper)."""
    return scaling_relation().subs({A_sym: a, V_sym: v, M_sym: m, se.mu: mu, se.p: p,
                                    se.cs: cs})


@functools.cache
def max_constriction(constraint: str) -> dict[str, sp.Expr]:
    """The limit r0 -> 0 on the constricted branch: every reported quantity."""
    R = quasisphere_radius(constraint)
    integ = {k: sp.simplify(v.subs(Rq, R)) for k, v in sphere_integrals().items()}
    cs = se.cs
    lam = se.mu if constraint == "area" else se.p
    fixed = {se.p: 0} if constraint == "area" else {se.mu: 0}
    # multiplier from the scaling relation with f0 r0 -> 0
    scal = scaling_relation_lhs(integ["area"], integ["volume"], integ["total_mean_curvature"],
                                se.mu, se.p, cs).subs(fixed)
    lam_scal = sp.solve(sp.Eq(scal, 0), lam)[0]
    # ... and from the sphere relation: they must agree
    lam_sph = sp.solve(sp.Eq(sphere_relation().subs(Rq, R).subs(fixed), 0), lam)[0]
    assert sp.simplify(lam_scal - lam_sph) == 0, (lam_scal, lam_sph)
    k_q = 2 / R
    out = {
        "radius": R, "k_q": k_q,
        "mu": sp.factor(lam_scal) if constraint == "area" else sp.S(0),
        "p": sp.factor(lam_scal) if constraint == "volume" else sp.S(0),
        "force_over_4pi": sp.simplify(-(k_q - cs)),
    }
    out.update(integ)
    return out


def paper_forms() -> dict[str, dict[str, sp.Expr]]:
    """The paper's printed maximum-constriction forms (Secs. on the neck, fixed volume)."""
    cs = se.cs
    return {
        "area": {"radius": 1 / sp.sqrt(2), "k_q": 2 * sp.sqrt(2), "ell_p": sp.pi / sp.sqrt(2),
                 "mu": cs * (sp.sqrt(2) - cs / 2), "force_over_4pi": -(2 * sp.sqrt(2) - cs),
                 "total_mean_curvature": sp.sqrt(2)},
        "volume": {"radius": 2 ** sp.Rational(-1, 3), "k_q": 2 ** sp.Rational(4, 3)},
    }


@functools.cache
def typos() -> tuple:
    """Misprints of the paper's text that our limits settle (the discussion of Fig. 13,
    label fig:13): at maximum constriction (fixed area) the scaled total length 2 l_p is
    printed as sqrt(2); the vesicle is two spheres of radius 1/sqrt(2) and 2 l_p is twice
    the half circumference of one: sqrt(2) pi (the text's own "begins at pi ... reaches
    a maximum and then decreases" needs a value above pi)."""
    two_lp = sp.simplify(2 * max_constriction("area")["ell_p"])
    return ({"quantity": r"2\ell_p", "where": "maximum constriction, fixed area (Fig. 13 text)",
             "paper": r"\sqrt{2}", "corrected": sp.latex(two_lp), "value": two_lp,
             "why": "two spheres of radius $1/\\sqrt{2}$: $2\\ell_p = 2\\pi/\\sqrt{2}$; "
                    "a misprint ($\\pi$ dropped)"},)

