"""Small neck (r0 -> 0): the first-order perturbation of the catenoid, derived.

Sec. "Limit of maximum constriction: Quasicatenoidal neck".  We start from
the shape equations of ``shape_equations`` (Hamilton's equations; P_R
eliminated with H = 0, i.e. the kappa form that ``disc_limit.kappa_form``
derives), rescale about the neck

    ell = r0 t,  r = r0 R(t),  z = r0 Z(t),  kappa = K(t)/r0,

and keep c_s, mu, p as O(1) numbers -- that is how they scale in the limit
(the numerics give finite mu, p and c_s is a fixed input).  Then the scaled
spontaneous curvature c_s r0 is of FIRST order and mu r0^2, p r0^3 of second
and third: ``scaled_system`` shows it.  Expanding R = R0 + r0 R1, Theta =
Theta0 + r0 Theta1, Z = Z0 + r0 Z1, K = r0 K1:

* order 0: the catenoid R0 = sqrt(1+t^2), Theta0 = acot t, Z0 = asinh t
  (from the first integral R0 sin Theta0 = 1, derived below);
* order 1: t K1' = K1/R0^2, regular solution K1 = C t/R0, and the linear
  system for (R1, Theta1, Z1) with the source K1 + c_s, solved by variation
  of parameters with the two homogeneous solutions of the catenoid family
  (translation along the axis and dilation), boundary conditions (Cat:BCs).

C is fixed by matching the far field K1 -> C to the quasisphere outside the
neck: C = k_q - c_s, k_q = 2/R_q the mean curvature of the quasisphere of
radius R_q (1/sqrt(2) for fixed area, 2^(-1/3) for fixed volume, see
``limits``).

Erratum found here: the paper drops the c_s term from the first-order Theta
equation (Cat:EqdTheta), saying c_s enters beyond first order; but c_s r0 is
of first order.  Its r1, z1, Theta1 are the c_s = 0 part only, and it gets
dotTheta_0 = -1/r0 + O(r0) instead of -1/r0 + c_s + O(r0).  The numerics
side with the derivation (``tests/test_catenoid.py``).
"""

from __future__ import annotations

import functools

import sympy as sp

from . import disc_limit as dl
from . import shape_equations as se

t = sp.Symbol("t", nonnegative=True)  # rescaled arclength ell / r0
eps = sp.Symbol("r_0", positive=True)  # the small parameter
C = sp.Symbol("C", real=True)  # far-field value of K1 (matched to the quasisphere)
cs = se.cs
R0 = sp.sqrt(1 + t**2)


@functools.cache
def scaled_system():
    """The shape equations in the neck variables, as functions of (R, Z, Theta, K).

    Returns (dR/dt, dZ/dt, dTheta/dt, cos(Theta) dK/dt) with the parameters
    mu, p, c_s kept as O(1) symbols; the powers of r0 show the orders.
    """
    Rs, Ks = sp.symbols("R K", real=True)
    kap = sp.Symbol("kappa", real=True)
    eqs = se.hamilton_equations()
    # dTheta/dell as a function of kappa: substitute P_Theta = r kappa
    dtheta = eqs[se.Theta].subs(se.P, se.r * kap)
    cosk = dl.kappa_form()  # cos(Theta) dkappa/dell
    sub = {se.r: eps * Rs, kap: Ks / eps}
    dR = eqs[se.r]  # dr/dell = dR/dt
    dZ = eqs[se.z]
    dTh = sp.expand(eps * dtheta.subs(sub))  # d/dt = r0 d/dell
    dK = sp.expand(eps**2 * cosk.subs(sub))  # K = r0 kappa: dK/dt = r0^2 dkappa/dell
    return Rs, Ks, (dR, dZ, dTh, dK)


@functools.cache
def zeroth_order() -> dict[str, sp.Expr]:
    """The catenoid, with the first integral that gives it."""
    Rs, Ks, (dR, dZ, dTh, dK) = scaled_system()
    Th = se.Theta
    d0 = {k: v.subs({Ks: 0, eps: 0}) for k, v in zip("RZT", (dR, dZ, dTh))}
    # K = 0 solves the K equation at order 0; the first integral R sin(Theta):
    first_integral = sp.simplify(sp.diff(Rs * sp.sin(Th), Rs) * d0["R"]
                                 + sp.diff(Rs * sp.sin(Th), Th) * d0["T"])
    assert first_integral == 0, first_integral
    # R sin(Theta) = 1 (equator: R = 1, Theta = pi/2); dR/dt = cos(Theta) =
    # sqrt(1 - 1/R^2) >= 0 on the outward half: t = sqrt(R^2 - 1)
    Rv = sp.Symbol("R", positive=True)
    # for R > 1: 1/sqrt(1 - 1/R^2) = R/sqrt(R^2 - 1)
    integrand = Rv / sp.sqrt(Rv**2 - 1)
    assert sp.simplify(integrand**2 - 1 / (1 - 1 / Rv**2)) == 0
    t_of_R = sp.integrate(integrand, Rv)
    t_of_R = sp.simplify(t_of_R - t_of_R.subs(Rv, 1))
    R_sol = [s for s in sp.solve(sp.Eq(t_of_R, t), Rv) if s.subs(t, 1).is_positive][0]
    assert sp.simplify(R_sol - R0) == 0
    Theta0 = sp.acot(t)  # sin(Theta0) = 1/R0, Theta0(0) = pi/2
    # Z0 = int_0^t sin(Theta0) = int_0^t dt/R0 = asinh(t): checked with the rest below
    # check the system
    for expr, rhs in ((R0, d0["R"]), (Theta0, d0["T"]), (sp.asinh(t), d0["Z"])):
        res = sp.simplify(sp.diff(expr, t) - rhs.subs({Rs: R0, Th: Theta0}))
        assert res == 0, res
    return {"R0": R0, "Theta0": Theta0, "Z0": sp.asinh(t), "K0": sp.S(0)}


@functools.cache
def first_order_equations():
    """Linearised neck system at first order in r0: (R1', Z1', Theta1', t K1' - ...)."""
    Rs, Ks, (dR, dZ, dTh, dK) = scaled_system()
    Th = se.Theta
    z0 = zeroth_order()
    R1, Z1, T1, K1 = (sp.Function(n)(t) for n in ("R1", "Z1", "Theta1", "K1"))
    sub = {Rs: z0["R0"] + eps * R1, Th: z0["Theta0"] + eps * T1, Ks: eps * K1}

    def first(expr):
        return sp.simplify(sp.diff(expr.subs(sub), eps).subs(eps, 0))

    eq_R = sp.Eq(R1.diff(t), first(dR))
    eq_Z = sp.Eq(Z1.diff(t), first(dZ))
    eq_T = sp.Eq(T1.diff(t), first(dTh))
    # cos(Theta) dK/dt at first order: cos(Theta0) K1' = [dK]_1
    eq_K = sp.Eq(sp.cos(z0["Theta0"]) * K1.diff(t), first(dK))
    # orders of the parameters, read off the scaled system
    orders = {name: _order_in_eps(sp.expand(expr)) for name, expr in
              (("c_s", dTh.coeff(cs)), ("mu", dK.coeff(se.mu)), ("p", dK.coeff(se.p)))}
    return (R1, Z1, T1, K1), (eq_R, eq_Z, eq_T, eq_K), orders


u = sp.Symbol("u", nonnegative=True)


def in_u(expr: sp.Expr) -> sp.Expr:
    """expr(t) in the catenoid's own variable u = asinh(t): t = sinh u, asinh t = u,
    sqrt(1 + t^2) = cosh u."""
    e = expr.subs(t, sp.sinh(u))
    return e.subs(sp.asinh(sp.sinh(u)), u).subs(sp.sqrt(sp.sinh(u) ** 2 + 1), sp.cosh(u))


def primitive_in_u(expr: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """(int_0^t expr dt, its integrand d/du) in u = asinh(t), both as exponential
    polynomials in u (dt = cosh u du)."""
    e = sp.expand(sp.simplify(in_u(expr) * sp.cosh(u)).rewrite(sp.exp))
    return sp.integrate(e, (u, 0, u)), e


def integrate_from_equator(expr: sp.Expr) -> sp.Expr:
    """int_0^t expr dt, done in the catenoid's own variable u = asinh(t).

    With t = sinh u the integrands of the neck are exponential polynomials in
    u (R0 = cosh u, asinh t = u), which SymPy integrates in under a second;
    in t the same integrals take minutes.  The result is checked by
    differentiation.
    """
    prim, _e = primitive_in_u(expr)
    # back to t: exp(k u) = (t + sqrt(1 + t^2))^k, u = asinh(t)
    prim = sp.expand(prim).replace(sp.exp, lambda a: (t + R0) ** sp.expand(a / u))
    back = sp.simplify(sp.radsimp(sp.expand(prim.subs(u, sp.asinh(t)))))
    assert is_zero(sp.diff(back, t) - expr)
    return back


def is_zero(expr: sp.Expr) -> bool:
    """Exact zero test: simplify, else 30-digit evaluation at generic points.

    The fallback is for identities between sqrt/asinh forms that simplify
    does not close; six generic points (C, c_s, t) at 30 digits would not all
    vanish by accident.
    """
    if sp.simplify(expr) == 0:
        return True
    pts = [(0.37, 1.3, 0.7), (1.9, -0.4, 2.2), (5.3, 2.1, -1.1), (0.05, 0.9, 3.0),
           (11.0, 1.7, 0.3), (2.6, -2.3, 1.9)]
    free = expr.free_symbols - {t, C, cs}
    if free:
        return False
    for tv, Cv, cv in pts:
        val = sp.N(expr.subs({t: sp.Rational(str(tv)), C: sp.Rational(str(Cv)),
                              cs: sp.Rational(str(cv))}), 30)
        if abs(complex(val)) > 1e-25:
            return False
    return True


def _order_in_eps(expr):
    return sp.Poly(expr, eps).monoms()[-1][0] if expr != 0 else None


@functools.cache
def first_order() -> dict[str, sp.Expr]:
    """R1, Z1, Theta1, K1 (c_s kept), their derivatives, and the equator data."""
    (R1, Z1, T1, K1), (eq_R, eq_Z, eq_T, eq_K), orders = first_order_equations()
    # K1: t K1' = K1/R0^2 (the c_s and mu, p terms are of higher order)
    solK = sp.dsolve(eq_K, K1).rhs
    c1 = [s for s in solK.free_symbols if s.name.startswith("C")][0]
    # regular at t = 0 and K1 -> C as t -> oo
    k_inf = sp.limit(solK, t, sp.oo)
    K1_sol = sp.simplify(solK.subs(c1, sp.solve(sp.Eq(k_inf, C), c1)[0]))
    assert sp.simplify(K1_sol.subs(t, 0)) == 0
    # (R1, Theta1): Theta1 = -R0 R1' from eq_R (sin Theta0 = 1/R0)
    rhs_R = eq_R.rhs
    a_coef = sp.simplify(rhs_R.coeff(T1))  # R1' = a Theta1
    assert sp.simplify(rhs_R - a_coef * T1) == 0
    # homogeneous solutions of the catenoid family: d/dt (translation) and
    # d/dlambda of lambda R0(t/lambda) (dilation)
    z0 = zeroth_order()
    hom = [(sp.diff(z0["R0"], t), sp.diff(z0["Theta0"], t)),
           (sp.simplify(z0["R0"] - t * sp.diff(z0["R0"], t)),
            sp.simplify(-t * sp.diff(z0["Theta0"], t)))]
    src = sp.simplify(eq_T.rhs.subs({R1: 0, T1: 0}).subs(K1, K1_sol))  # inhomogeneous part

    def lin_T(Rv, Tv):  # homogeneous part of Theta1' as a function of (R1, Theta1)
        return sp.simplify((eq_T.rhs - eq_T.rhs.subs({R1: 0, T1: 0})).subs({R1: Rv, T1: Tv}))

    for Rh, Th_h in hom:
        assert sp.simplify(sp.diff(Rh, t) - a_coef * Th_h) == 0
        assert sp.simplify(sp.diff(Th_h, t) - lin_T(Rh, Th_h)) == 0
    # variation of parameters: (R1, Theta1) = sum_i c_i(t) hom_i with
    # sum c_i' hom_i = (0, src)
    (r_a, t_a), (r_b, t_b) = hom
    W = sp.simplify(r_a * t_b - r_b * t_a)
    ca_p = sp.simplify(-r_b * src / W)
    cb_p = sp.simplify(r_a * src / W)
    ca = integrate_from_equator(ca_p)
    cb = integrate_from_equator(cb_p)
    R1_sol = sp.simplify(ca * r_a + cb * r_b)
    T1_sol = sp.simplify(ca * t_a + cb * t_b)
    # (Cat:BCs): R1(0) = Theta1(0) = 0 hold by the lower limits; check
    assert sp.simplify(R1_sol.subs(t, 0)) == 0 and sp.simplify(T1_sol.subs(t, 0)) == 0
    # the solution satisfies the first-order system
    assert is_zero(sp.diff(R1_sol, t) - a_coef * T1_sol)
    resid_T = sp.diff(T1_sol, t) - eq_T.rhs.subs({R1: R1_sol, T1: T1_sol, K1: K1_sol})
    assert is_zero(resid_T)
    Z1_sol = sp.simplify(integrate_from_equator(eq_Z.rhs.subs(T1, T1_sol)))
    dT1 = sp.simplify(sp.diff(T1_sol, t))
    ddT1 = sp.simplify(sp.diff(dT1, t))
    return {
        "K1": K1_sol, "R1": R1_sol, "Theta1": T1_sol, "Z1": Z1_sol,
        "dTheta1": dT1, "ddTheta1": ddT1,
        # equator: dotTheta_0 = (Theta0'(0) + r0 Theta1'(0))/r0,
        # ddotTheta_0 = (Theta0''(0) + r0 Theta1''(0))/r0^2
        "dTheta1_0": sp.simplify(sp.limit(dT1, t, 0)),
        "ddTheta1_0": sp.simplify(sp.limit(ddT1, t, 0)),
        # mean curvature k = kappa + c_s = K1 + c_s at first order
        "k_neck": sp.simplify(K1_sol + cs),
        "orders": orders,
    }


def predictions(k_q) -> dict[str, sp.Expr]:
    """Equator quantities at first order, with C = k_q - c_s (k_q: quasisphere)."""
    fo = first_order()
    z0 = zeroth_order()
    sub = {C: k_q - cs}
    theta_dot0 = sp.diff(z0["Theta0"], t).subs(t, 0) / eps + fo["dTheta1_0"].subs(sub)
    theta_ddot0 = sp.diff(z0["Theta0"], t, 2).subs(t, 0) / eps**2 + \
        fo["ddTheta1_0"].subs(sub) / eps
    return {
        "theta_dot0": sp.simplify(theta_dot0),
        "theta_ddot0": sp.simplify(theta_ddot0),
        "force_over_4pi": sp.simplify(-eps * theta_ddot0),  # Eq. def:Fext
        "k_neck": sp.simplify(fo["k_neck"].subs(sub)),
        "r": sp.simplify(eps * (z0["R0"] + eps * fo["R1"].subs(sub))),
        "z": sp.simplify(eps * (z0["Z0"] + eps * fo["Z1"].subs(sub))),
        "Theta": sp.simplify(z0["Theta0"] + eps * fo["Theta1"].subs(sub)),
    }


def paper_forms() -> dict[str, sp.Expr]:
    """The paper's printed first-order neck (kappa_(1)A = r0 C), as printed."""
    Y = sp.atanh(t / R0)
    kA = eps * C
    return {
        "K1": C * t / R0,  # Cat:k1sol, per r0
        "R1": (kA * ((1 / R0 - sp.Rational(1, 2)) * t - Y / (2 * R0))) / eps,
        "Z1": (kA * (1 / R0 * (1 + t * Y / 2) + (t**2 - Y**2) / 4 - 1)) / eps,
        "Theta1": (kA * (R0 + 1 / R0 - (t * Y + 2) / R0**2) / 2) / eps,
        "dTheta1": (kA * ((sp.Rational(1, 2) - 1 / R0**2) * (t / R0 + Y / R0**2)
                          + 2 * t / R0**4)) / eps,
        "ddTheta1_0": C,
        "dTheta1_0": sp.S(0),
    }


ERRATA = (
    {"quantity": r"\Theta_{(1)},\ \tilde r_{(1)},\ \tilde z_{(1)},\ \dot\Theta_0",
     "paper": r"\text{no } c_s \text{ term};\ \dot\Theta_0=-1/r_0+O(r_0)",
     "corrected": r"\tilde r_{(1)} \mathrel{+}= -\frac{\tilde c_s\tilde\ell^2}{2\tilde r_{(0)}},"
                  r"\ \dot\Theta_0=-\frac{1}{r_0}+c_s+O(r_0)",
     "why": r"$\tilde c_s=r_0 c_s$ is first order: Eq.~(Cat:EqdTheta) needs $+\tilde c_s$"},
)
