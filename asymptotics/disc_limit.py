"""Disc limit (fixed area, r0 -> sqrt(2)) at leading order in rho_D = 1/dotTheta_0.

Derived, not transcribed: from the generated Hamiltonian H(r, Theta,
P_Theta, P_R) we eliminate P_R with H = 0 (P_Z = 0), which gives the first
integral in the kappa form; in the equatorial boundary layer (ell = rho xi,
kappa = K/rho, mu = M/rho^2, r = r0 + O(rho)) we keep the leading power of
rho.  The leading equation is integrated in closed form with Theta as the
variable (w = dotTheta^2 as a function of Theta is linear), with the
far-field condition dotTheta -> 0 at Theta -> pi (flat disc).

Errata of the paper found by this derivation (see ``ERRATA``):
* the ring force: f0/(4 pi) = r0/(2 rho_D^2), not r0/(sqrt(2) rho_D^2)
  (the paper's own ddotTheta = -sin(Theta)/(2 rho_D^2) gives ours at the
  equator);
* the bending energy: h_B = (2 - sqrt(2))/(2 rho_D), not
  2 (2 - sqrt(2))/rho_D (the factor 1/4 of h_B = (1/4) int kappa^2 r d ell
  was dropped).
Both are checked against the high-precision numerics in
``tests/test_disc_limit.py``.
"""

from __future__ import annotations

import functools

import sympy as sp

from . import shape_equations as se

rho = sp.Symbol("rho_D", positive=True)
xi = sp.Symbol("xi", real=True)
TH = sp.Symbol("Theta", real=True)


@functools.cache
def kappa_form() -> sp.Expr:
    """cos(Theta) dkappa/dell as a function of (r, Theta, kappa; mu, p, c_s), from H = 0.

    P_R is eliminated from H = 0 and dP_Theta/dell with P_Theta = r kappa:
    d(r kappa)/dell = cos(Theta) kappa + r dkappa/dell.
    """
    r, Th, P, Q = se.r, se.Theta, se.P, se.Q
    kap = sp.Symbol("kappa", real=True)
    ham = se.hamiltonian_pz0()
    eqs = se.hamilton_equations()
    q_of = sp.solve(sp.Eq(ham, 0), Q)[0]  # H is linear in P_R
    dP = eqs[P].subs(Q, q_of)
    # r dkappa/dell = dP/dell - cos(Theta) kappa, with P = r kappa
    dkappa = sp.simplify(((dP - sp.cos(Th) * kap * 1).subs(P, r * kap)) / r)
    return sp.simplify(dkappa * sp.cos(Th))


@functools.cache
def leading_order() -> dict[str, sp.Expr]:
    """Leading-order disc-limit results as SymPy expressions in rho_D (and r0)."""
    r, Th = se.r, se.Theta
    kap = sp.Symbol("kappa", real=True)
    Mu, K = sp.symbols("M K", real=True)
    r0 = sp.Symbol("r0", positive=True)
    cosk = kappa_form()  # = cos(Theta) dkappa/dell
    # boundary-layer scaling: kappa = K/rho, mu = M/rho^2, d/dell = (1/rho) d/dxi,
    # r = r0 + O(rho); fixed area: p = 0
    scaled = cosk.subs({kap: K / rho, se.mu: Mu / rho**2, se.p: 0, r: r0})
    lead = sp.limit(sp.expand(scaled * rho**2), rho, 0)
    # lead = cos(Theta) dK/dxi at leading order; kappa ~ dotTheta there
    # (sin(Theta)/r and c_s are O(1), K/rho is O(1/rho)).
    # With Theta as variable: dK/dxi = K dK/dTheta; w = K^2: cos(Theta) w'/2 = lead
    w = sp.Function("w")
    ode = sp.Eq(sp.cos(TH) * w(TH).diff(TH) / 2, lead.subs({K: sp.sqrt(w(TH)), Th: TH}))
    sol = sp.dsolve(ode, w(TH)).rhs
    C1 = [s for s in sol.free_symbols if s.name.startswith("C")][0]
    # flat disc far away: dotTheta -> 0 as Theta -> pi
    c1 = sp.solve(sp.Eq(sol.subs(TH, sp.pi), 0), C1)[0]
    w_sol = sp.simplify(sol.subs(C1, c1))
    # rho_D = 1/dotTheta_0 at Theta = pi/2: K(pi/2) = 1  ->  M
    M_val = sp.solve(sp.Eq(w_sol.subs(TH, sp.pi / 2), 1), Mu)[0]
    w_sol = sp.simplify(w_sol.subs(Mu, M_val))
    mu_lead = M_val / rho**2
    # ddotTheta = dotTheta d dotTheta/dTheta = (1/2) d(dotTheta^2)/dTheta
    theta_ddot = sp.simplify(sp.diff(w_sol, TH) / 2 / rho**2)
    theta_ddot0 = sp.simplify(theta_ddot.subs(TH, sp.pi / 2))
    force_over_4pi = sp.simplify(-r0 * theta_ddot0)  # f0/(4 pi) = -r0 ddotTheta_0 (def:Fext)
    # h_B = (1/4) int kappa^2 r dell ~ (r0/4) int dotTheta dTheta over [pi/2, pi]
    # Theta = 2 phi, phi in [pi/4, pi/2] where cos(phi) >= 0 (justifies force=True)
    phi = sp.Symbol("phi", real=True)
    dotth = sp.expand_trig((sp.sqrt(w_sol) / rho).subs(TH, 2 * phi))
    dotth = sp.powdenest(sp.factor(dotth), force=True)
    energy = sp.simplify(r0 / 4 * sp.integrate(2 * dotth, (phi, sp.pi / 4, sp.pi / 2)))
    return {
        "dotTheta_sq_of_Theta": sp.simplify(w_sol / rho**2),
        "mu": sp.simplify(mu_lead),
        "theta_ddot": theta_ddot,
        "theta_ddot0": theta_ddot0,
        "force_over_4pi": force_over_4pi,
        "energy": sp.simplify(energy.subs(r0, sp.sqrt(2))),
        "r0_symbol": r0,
    }


def paper_forms() -> dict[str, sp.Expr]:
    """The paper's printed disc-limit forms (Sec. "Equatorial stretching: disc limit")."""
    r0 = sp.Symbol("r0", positive=True)
    return {
        "mu": 1 / (2 * rho**2),
        "dotTheta_sq_of_Theta": (sp.sqrt(2) / rho * sp.cos(TH / 2)) ** 2,
        "theta_ddot": -sp.sin(TH) / (2 * rho**2),
        "force_over_4pi": r0 / (sp.sqrt(2) * rho**2),
        "energy": 2 * (2 - sp.sqrt(2)) / rho,
        "r0_symbol": r0,
    }


ERRATA = (
    {"quantity": "f_0/(4\\pi)", "paper": "r_0/(\\sqrt{2}\\rho_D^2)",
     "corrected": "r_0/(2\\rho_D^2)",
     "why": "$-r_0\\ddot\\Theta_0$ with $\\ddot\\Theta=-\\sin\\Theta/(2\\rho_D^2)$ "
            "at $\\Theta_0=\\pi/2$"},
    {"quantity": "h_B", "paper": "2(2-\\sqrt{2})/\\rho_D",
     "corrected": "(2-\\sqrt{2})/(2\\rho_D)",
     "why": "$h_B=\\frac14\\int\\kappa^2 r\\,d\\ell$: the factor 1/4 was dropped"},
)


ell = sp.Symbol("ell", nonnegative=True)
r0_sym = sp.Symbol("r0", positive=True)


@functools.cache
def rim_profile() -> dict[str, sp.Expr]:
    """Theta, r, z along the arclength in the rim boundary layer, l_p and r0(rho_D).

    From dotTheta = sqrt(w(Theta))/rho (``leading_order``) with Theta(0) =
    pi/2: the ansatz sin(Theta/2) = tanh((ell - ell0)/(sqrt2 rho)) is checked
    against the equation and ell0 solved from the boundary condition; r and
    z by quadrature of cos(Theta), sin(Theta).  Far from the rim r = r_far =
    r0 + delta - ell up to exponentially small terms, so l_p = r0 + delta;
    the area a = int_0^l_p r d ell = (r0 + delta)^2/2 + O(rho^2) gives r0 at
    first order in rho_D.
    """
    lead = leading_order()
    l0 = sp.Symbol("ell_0", real=True)
    X = (ell - l0) / (sp.sqrt(2) * rho)
    half = sp.asin(sp.tanh(X))  # Theta/2 in [pi/4, pi/2)
    theta = 2 * half
    dotth_req = sp.sqrt(lead["dotTheta_sq_of_Theta"].subs(TH, theta))
    # check dTheta/dell = sqrt(w)/rho on the rim (cos(Theta/2) > 0 there)
    lhs = sp.diff(theta, ell)
    for xv in (sp.Rational(1, 3), sp.Rational(2), sp.Rational(7, 2)):
        pt = {ell: l0 + xv * sp.sqrt(2) * rho}
        assert abs(sp.N((lhs - dotth_req).subs(pt).subs(rho, sp.Rational(1, 10)), 30)) < 1e-25
    l0_val = sp.solve(sp.Eq(sp.tanh(X).subs(ell, 0), sp.sin(sp.pi / 4)), l0)[0]
    Xv = X.subs(l0, l0_val)
    # quadratures in the stretched variable X = (ell - ell0)/(sqrt2 rho):
    # cos(Theta) = 1 - 2 tanh^2 X, sin(Theta) = 2 tanh X sech X
    Xs = sp.Symbol("X", positive=True)
    X0 = sp.simplify(Xv.subs(ell, 0))
    jac = sp.sqrt(2) * rho  # d ell = sqrt2 rho dX
    dr_plus_1 = sp.simplify((2 - 2 * sp.tanh(Xs) ** 2) * jac)  # d(r + ell)/dX
    dz = sp.simplify(2 * sp.tanh(Xs) * sp.sech(Xs) * jac)
    r_plus_ell = sp.integrate(dr_plus_1, (Xs, X0, Xs))
    z_of_X = sp.integrate(dz, (Xs, X0, Xs))
    r_prof = sp.simplify((r0_sym - ell + r_plus_ell).subs(Xs, Xv))
    z_prof = sp.simplify(z_of_X.subs(Xs, Xv))
    delta = sp.simplify(sp.limit(r_plus_ell, Xs, sp.oo))
    z_far = sp.limit(z_of_X, Xs, sp.oo)
    z_far = sp.factor(sp.radsimp(sp.simplify(sp.expand(z_far.rewrite(sp.exp)))))
    ell_p = r0_sym + delta
    area_first = sp.expand(ell_p**2 / 2)
    # unit area at first order in rho: r0 = sqrt2 + c1 rho
    c1 = sp.Symbol("c1")
    eq = sp.expand(area_first.subs(r0_sym, sp.sqrt(2) + c1 * rho) - 1)
    c1_val = sp.solve(sp.Eq(eq.coeff(rho, 1), 0), c1)[0]
    return {
        "ell_0": sp.simplify(l0_val), "Theta": theta.subs(l0, l0_val), "r": r_prof,
        "z": z_prof, "delta": delta, "z_far": z_far,
        "ell_p": sp.simplify(ell_p), "r0_of_rho": sp.sqrt(2) + sp.simplify(c1_val) * rho,
        "rho_of_r0": sp.simplify((r0_sym - sp.sqrt(2)) / c1_val),
    }


def _split_sqrt(expr, s, U):
    """expr(s, U) with U = sqrt(1 - s^2) as rational(s) + U * rational(s)."""
    num, den = sp.fraction(sp.together(sp.expand(expr)))

    def reduce(poly_expr):
        pol = sp.Poly(sp.expand(poly_expr), U)
        even = sum((c * (1 - s**2) ** (m[0] // 2) for m, c in zip(pol.monoms(), pol.coeffs())
                    if m[0] % 2 == 0), sp.S(0))
        odd = sum((c * (1 - s**2) ** (m[0] // 2) for m, c in zip(pol.monoms(), pol.coeffs())
                   if m[0] % 2 == 1), sp.S(0))
        return even, odd

    ne, no = reduce(num)
    de, do = reduce(den)
    # (ne + U no)/(de + U do): multiply by the conjugate (de - U do)
    den2 = sp.expand(de**2 - (1 - s**2) * do**2)
    even = sp.expand(ne * de - (1 - s**2) * no * do)
    odd = sp.expand(no * de - ne * do)
    return sp.cancel(even / den2), sp.cancel(odd / den2)


def _integrate_s(expr, s, U):
    """Antiderivative in s of rational(s) + sqrt(1 - s^2) rational(s) (odd part: u = U)."""
    rat, odd = _split_sqrt(expr, s, U)
    prim = sp.integrate(sp.apart(rat, s), s) if rat != 0 else sp.S(0)
    if odd != 0:
        h = sp.cancel(odd / s)  # odd = s h(s^2): s ds = -u du
        assert sp.cancel(h.subs(s, -s) - h) == 0
        u = sp.Symbol("u", positive=True)
        prim_u = sp.integrate(sp.apart(sp.cancel(-h.subs(s, sp.sqrt(1 - u**2)) * u**2), u), u)
        prim += prim_u.subs(u, sp.sqrt(1 - s**2))
    return prim


@functools.cache
def next_order() -> dict[str, sp.Expr]:
    """The disc limit at the next order in rho_D: mu, ddotTheta_0, f0, h_B (any c_s).

    Boundary layer ell = rho xi, kappa = K/rho, mu = M/rho^2, Theta as the
    variable.  The kappa form (``kappa_form``, p = 0) and dTheta/dell = kappa
    - sin(Theta)/r + c_s give, with A = sin(Theta)/r0 - c_s (r = r0 + O(rho)
    in the layer), cos(Theta) K'(K - rho A) = -sin(Theta)(K(K/2 - rho A) - M).
    K = K0 + rho K1, M = M0 + rho M1: the first-order equation is linear in
    K1, singular at both ends (cos Theta = 0 at the ring, K0 = 0 at Theta =
    pi), solved in s = sin(Theta/2) with an integrating factor.  Conditions:
    dotTheta_0 = 1/rho exactly (K - rho A = 1 at Theta = pi/2), which fixes M1,
    and K1 regular as Theta -> pi, which fixes the constant; the flat disc
    (dotTheta -> 0 there, K1 -> -c_s) then holds by itself (asserted).
    h_B = c_s^2/4 + (1/4) int (kappa^2 - c_s^2) r d ell: the flat disc carries
    kappa = -c_s and int r d ell = a = 1.
    """
    Th = TH
    K0 = sp.sqrt(2) * sp.cos(Th / 2)  # positive root of the leading order on [pi/2, pi]
    assert sp.simplify(K0**2 - leading_order()["dotTheta_sq_of_Theta"] * rho**2) == 0
    M0 = leading_order()["mu"] * rho**2
    r0 = sp.sqrt(2)
    cs = se.cs
    A = sp.sin(Th) / r0 - cs
    r, kap = se.r, sp.Symbol("kappa", real=True)
    Kf, Mf = sp.Function("K")(Th), sp.Symbol("M")
    cosk = kappa_form().subs({se.p: 0, se.mu: Mf / rho**2, kap: Kf / rho, r: r0})
    # cos(Theta) dkappa/dell = (1/rho^2) cos(Theta) K'(Theta) (K - rho A)
    eq = sp.expand(sp.cos(Th) * Kf.diff(Th) * (Kf - rho * A) - rho**2 * cosk)
    K1 = sp.Function("K1")(Th)
    M1 = sp.Symbol("M1")
    eq_s = sp.expand(eq.subs(Kf, K0 + rho * K1).doit().subs(Mf, M0 + rho * M1))
    assert sp.simplify(eq_s.coeff(rho, 0)) == 0  # the leading order solves order 0
    o1 = sp.expand(sp.simplify(eq_s.coeff(rho, 1)))
    d = sp.Derivative(K1, Th)
    a = o1.coeff(d)
    rest = sp.expand(o1 - a * d)
    b = rest.coeff(K1)
    g = -sp.expand(rest - b * K1)
    assert sp.simplify(a * d + b * K1 - g - o1) == 0
    # s = sin(Theta/2): dK1/dTheta = k'(s) sqrt(1 - s^2)/2
    s = sp.Symbol("s", positive=True)
    U = sp.Symbol("U", positive=True)

    def in_s(e):
        e = sp.simplify(sp.expand_trig(e.subs(Th, 2 * sp.asin(s))))
        return e.subs(sp.sqrt(2 - 2 * s**2), sp.sqrt(2) * U).subs(sp.sqrt(1 - s**2), U)

    a_s, b_s, g_s = in_s(a), in_s(b), in_s(g)
    P = sp.simplify(b_s / (a_s * U / 2))  # k' + P k = Q
    Q = sp.simplify(g_s / (a_s * U / 2))
    P_rat, P_odd = _split_sqrt(P, s, U)
    assert P_odd == 0
    # integrating factor: exp(int P) up to a constant, taken real on 1/sqrt2 < s < 1
    # int P = log(sqrt(s^2 - 1)) - log(s^2 - 1/2): the real factor below (checked)
    mu_f = sp.sqrt(1 - s**2) / (2 * s**2 - 1)
    assert sp.simplify(sp.diff(mu_f, s) / mu_f - P_rat) == 0
    inner = _integrate_s((mu_f * Q).subs(sp.sqrt(1 - s**2), U), s, U)
    inner = inner.subs(U, sp.sqrt(1 - s**2))
    assert sp.simplify(sp.diff(inner, s) - (mu_f * Q).subs(U, sp.sqrt(1 - s**2))) == 0
    Cc = sp.Symbol("C")
    k = (inner + Cc) / mu_f
    # ring: dotTheta_0 = 1/rho -> K1(pi/2) = A(pi/2); mu_f is infinite there
    k_ring = sp.limit(k, s, 1 / sp.sqrt(2), dir="+")
    M1_val = sp.solve(sp.Eq(k_ring, A.subs(Th, sp.pi / 2)), M1)
    assert len(M1_val) == 1
    M1_val = sp.simplify(M1_val[0])
    # regular at Theta = pi (s = 1, where mu_f = 0): inner + C must vanish there
    C_val = sp.simplify(-sp.limit(inner.subs(M1, M1_val), s, 1, dir="-"))
    k_sol = sp.simplify(k.subs({M1: M1_val, Cc: C_val}))
    assert sp.simplify(sp.limit(k_sol, s, 1, dir="-") - A.subs(Th, sp.pi)) == 0  # flat disc
    K1_sol = sp.simplify(k_sol.subs(s, sp.sin(Th / 2)))
    # ddotTheta = (1/rho^2)(K - rho A)(K' - rho A'); at the ring K - rho A = 1
    dk_ring = sp.limit(sp.diff(k_sol, s) * sp.sqrt(1 - s**2) / 2, s, 1 / sp.sqrt(2), dir="+")
    dA_ring = sp.diff(A, Th).subs(Th, sp.pi / 2)
    ddot0 = sp.expand((sp.diff(K0, Th).subs(Th, sp.pi / 2) + rho * (dk_ring - dA_ring))
                      / rho**2)
    r0_rho = rim_profile()["r0_of_rho"]
    force = sp.expand(-r0_rho * ddot0)  # f0/(4 pi), Eq. def:Fext
    force = force.coeff(rho, -2) / rho**2 + force.coeff(rho, -1) / rho  # drop O(1)
    # energy: (1/(4 rho)) int [K0 + rho (K1 + A)] [r0(rho) + rho R1] dTheta, with
    # R1 = int cos(Theta)/K0 dTheta (r - r0 = rho int cos(Theta) dxi)
    phi = sp.Symbol("phi", positive=True)  # Theta = 2 phi
    K0p = sp.sqrt(2) * sp.cos(phi)
    R1 = sp.integrate(sp.cos(2 * phi) / K0p * 2, (phi, sp.pi / 4, phi))
    lead_int = sp.integrate(K0p * 2, (phi, sp.pi / 4, sp.pi / 2))
    c_r0 = sp.simplify(r0_rho.coeff(rho, 1))
    K1p = K1_sol.subs(Th, 2 * phi)
    Ap = A.subs(Th, 2 * phi)
    first = sp.integrate(sp.expand(sp.simplify(r0 * (K1p + Ap) * 2)), (phi, sp.pi / 4, sp.pi / 2))
    second = sp.integrate(sp.simplify(R1 * K0p * 2), (phi, sp.pi / 4, sp.pi / 2))
    energy = cs**2 / 4 + r0 * lead_int / (4 * rho) + (c_r0 * lead_int + first + second) / 4
    return {
        "K1": K1_sol, "M1": M1_val,
        "mu": sp.expand(M0 / rho**2 + M1_val / rho),
        "theta_ddot0": ddot0,
        "force_over_4pi": sp.expand(sp.simplify(force)),
        "energy": sp.expand(sp.simplify(energy)),
    }


# ---------------------------------------------------------------------------
# Second order: the O(1) terms of f0/(4 pi) and ddotTheta_0, mu to O(1), r0(rho_D)
# to O(rho_D^3) and h_B to O(rho_D) (docs/asymptotics_next_order.md).

s_var = sp.Symbol("s", positive=True)  # sin(Theta/2): 1/sqrt2 at the ring, 1 on the disc
_S0 = 1 / sp.sqrt(2)


@functools.cache
def rim_equation() -> sp.Expr:
    """The shape equation on the rim, exact, with Theta as the variable.

    With D = rho dTheta/dell (D = 1 at the ring: rho_D = 1/dotTheta_0), w = D^2,
    kappa = (D + rho A)/rho, A = sin(Theta)/r - c_s, mu = M/rho^2, p = 0 and
    dr/dTheta = rho cos(Theta)/D, the kappa form (``kappa_form``) becomes
    ``cos(Theta) w' + sin(Theta) w = rhs`` with the rhs returned here in (Theta, D,
    r, M, rho, c_s): derived from ``kappa_form`` and checked against the form below.
    """
    Th, r = TH, sp.Symbol("r", positive=True)
    D, M, Dp = sp.symbols("D M Dp")
    cs, kap = se.cs, sp.Symbol("kappa", real=True)
    A = sp.sin(Th) / r - cs
    dA = sp.cos(Th) / r - sp.sin(Th) * (rho * sp.cos(Th) / D) / r**2
    lhs = sp.cos(Th) * ((Dp + rho * dA) / rho) * D / rho  # cos(Theta) dkappa/dell
    rhs_k = kappa_form().subs({se.p: 0, se.mu: M / rho**2}).subs(kap, (D + rho * A) / rho)
    Dp_sol = sp.solve(sp.expand((lhs - rhs_k.subs(se.r, r)) * rho**2), Dp)[0]
    rhs = sp.simplify(sp.cos(Th) * 2 * D * Dp_sol + sp.sin(Th) * D**2)
    claimed = (2 * sp.sin(Th) * M + rho**2 * sp.sin(Th) * A**2
               - 2 * rho * sp.cos(Th)**2 * D / r + 2 * rho**2 * sp.sin(Th) * sp.cos(Th)**2 / r**2)
    assert sp.simplify(rhs - claimed) == 0
    return claimed, (D, r, M)


def _in_s(expr):
    """Theta = 2 asin(s): cos(Theta) = 1 - 2 s^2, sin(Theta) = 2 s sqrt(1 - s^2)."""
    U = sp.sqrt(1 - s_var**2)
    return sp.expand(expr.subs({sp.sin(TH): 2 * s_var * U, sp.cos(TH): 1 - 2 * s_var**2}))


@functools.cache
def second_order() -> dict:
    """The rim expanded to second order in rho (SymPy part; the integrals it leaves are
    evaluated by ``second_order_constants``).

    w = w0 + rho w1 + rho^2 w2, M = M0 + rho M1 + rho^2 M2, r = r0 + rho R1 + ...,
    r0 = sqrt2 + q1 rho + q2 rho^2 + q3 rho^3.  Order n of ``rim_equation`` is
    (w_n/cos Theta)' = rhs_n/cos^2 Theta; w_n = 0 at the ring (D = 1 exactly) and on
    the disc (D -> 0), so w_n = -cos(Theta) int_s^1 f_n ds with f_n = rhs_n/cos^2
    dTheta/ds, and at the ring f_n may have no double pole: that fixes M_n (and no
    simple pole is left: asserted).  Then ddotTheta_0 = w'(pi/2)/(2 rho^2) with
    w_n'(pi/2) = int_{1/sqrt2}^1 f_n ds.  The half area a = l_p^2/2 + E = 1, with
    l_p = r0 + delta, delta = int (1 + cos Theta) d ell, E = -int ell (1 + cos Theta)
    d ell (exact), fixes q1..q3; w2 enters delta at rho^3 only through
    int w2/(2 D0) dTheta = -int f2 R1/2 ds (the order of integration exchanged).
    """
    s, U = s_var, sp.sqrt(1 - s_var**2)
    rhs, (D, r, M) = rim_equation()
    cos_t, dtheta = 1 - 2 * s**2, 2 / U  # dTheta = (2/U) ds
    M1, M2 = sp.symbols("M1 M2")
    D1s, r1s = sp.symbols("D1 r1")  # (D2 and r2 enter at rho^3 only)
    series = sp.series(rhs.subs({D: sp.sqrt(2) * U + rho * D1s,
                                 r: sp.sqrt(2) + rho * r1s,
                                 M: sp.Rational(1, 2) + rho * M1 + rho**2 * M2}), rho, 0, 3)
    series = series.removeO()
    w0 = 1 + cos_t  # order 0: w0 = 2 M0 + C cos Theta, w0(pi/2) = 1, w0(pi) = 0
    D0 = sp.sqrt(2) * U
    lhs0 = cos_t * sp.diff(w0, s) * U / 2 + 2 * s * U * w0  # cos w0' + sin w0
    assert sp.simplify(_in_s(series.coeff(rho, 0)) - lhs0) == 0

    def order(src, Mn):
        """(w_n, M_n, f_n) from the order-n source (a function of s)."""
        f = sp.expand(sp.simplify(_in_s(src) / cos_t**2 * dtheta))
        d = sp.Symbol("d")
        laurent = sp.series(f.subs(s, _S0 + d), d, 0, 0).removeO()
        (Mv,) = sp.solve(laurent.coeff(d, -2), Mn)
        assert sp.simplify(laurent.coeff(d, -1).subs(Mn, Mv)) == 0  # no log at the ring
        return sp.expand(f.subs(Mn, Mv)), sp.simplify(Mv)

    f1, M1v = order(series.coeff(rho, 1), M1)
    # w1 = -cos(Theta) int_s^1 f1: elementary (rational f1)
    F1 = sp.integrate(sp.apart(sp.cancel(f1), s), s)
    w1 = sp.factor(sp.simplify(-cos_t * (F1.subs(s, 1) - F1)))
    assert sp.simplify(w1.subs(s, _S0)) == 0
    D1 = sp.simplify(w1 / (2 * D0))
    # R1 = int cos(Theta)/D0 dTheta from the ring (real form checked by differentiation)
    R1 = sp.sqrt(2) * (2 * s - sp.atanh(s)) - 2 + sp.sqrt(2) * sp.atanh(_S0)
    assert sp.simplify(sp.diff(R1, s) - cos_t / D0 * dtheta) == 0
    assert sp.simplify(R1.subs(s, _S0)) == 0
    # ell at leading and next order: L0 = int dTheta/D0, L1 = -int D1/D0^2 dTheta
    L0 = sp.sqrt(2) * (sp.atanh(s) - sp.atanh(_S0))
    assert sp.simplify(sp.diff(L0, s) - dtheta / D0) == 0
    g1 = sp.apart(sp.cancel(sp.simplify(-D1 / D0**2 * dtheta)), s)
    G1 = sp.integrate(g1, s).subs(sp.log(s - 1), sp.log(1 - s))
    L1 = sp.simplify(G1 - G1.subs(s, _S0))
    assert sp.simplify(sp.diff(L1, s) - g1) == 0
    q1 = sp.Symbol("q1")  # r0 = sqrt2 + q1 rho + ...: the rho^2 source holds q1 only
    src2 = series.coeff(rho, 2).subs({D1s: D1, r1s: q1 + R1})
    f2, M2v = order(src2, M2)
    return {"w1": w1, "D1": D1, "M1": M1v, "M2": M2v, "f1": f1, "f2": f2, "R1": R1,
            "L0": L0, "L1": L1, "D0": D0, "w1_prime_ring": sp.simplify(
                (sp.diff(w1, s) * U / 2).subs(s, _S0)), "q1": q1}


# Digits the derivation evaluates its left-over quadratures to; predictions that use
# them are good to DERIVED_DIGITS - 10 digits at most (asymptotics.predict says so).
DERIVED_DIGITS = 120


def _combined(expr, t):
    """expr (in t) with its terms grouped by the transcendental factors (logarithms, atanh
    and asin values) and each group's rational coefficient cancelled: expanded products
    hold terms ~ log(t)/t^2 that cancel exactly but are written with different
    denominators (SymPy's expand does not merge them), which would cost 2 log10(1/t)
    digits next to the disc."""
    e = sp.expand(expr)
    atoms = sorted(e.atoms(sp.log, sp.asin, sp.atanh), key=str)
    groups = sp.collect(e, atoms, evaluate=False)
    return sum(k * sp.cancel(sp.together(v)) for k, v in groups.items())


def _quadrature(expr, dps: int, combine: bool = False):
    """int_{1/sqrt2}^1 expr(s) ds at ``dps`` digits (mpmath): Gauss-Legendre where expr is
    analytic (its poles at the ring cancel: evaluated at twice the digits), tanh-sinh in
    t = 1 - s on the half next to the disc, the functions singular there written exactly
    in t (``_in_t``; s = 1 - t would round to 1)."""
    import mpmath

    s = s_var
    t, e_t = _in_t(expr)
    e_t = _combined(e_t, t) if combine else sp.expand(e_t)
    f_s, f_t = sp.lambdify(s, expr, "mpmath"), sp.lambdify(t, e_t, "mpmath")
    with mpmath.workdps(2 * dps + 20):
        half = (1 - mpmath.sqrt(2) / 2) / 2
        val = (mpmath.quad(f_s, [mpmath.sqrt(2) / 2, 1 - half], method="gauss-legendre")
               + mpmath.quad(f_t, [0, half]))
    with mpmath.workdps(dps):
        return +val


def _in_t(expr):
    """expr(s) in t = 1 - s, with the functions singular at the disc (s = 1) written
    exactly in t -- atanh(s) = log((2 - t)/t)/2, asin(s) = pi/2 - 2 asin(sqrt(t/2)),
    log(1 - s) = log(t), sqrt(1 - s^2) = sqrt(t (2 - t)) -- before s = 1 - t is put in:
    SymPy writes atanh(1 - t) as -atanh(t - 1), which a substitution after it misses, and
    t - 1 rounded rounds to -1 next to the disc."""
    s, t = s_var, sp.Symbol("t", positive=True)
    exact = {sp.atanh(s): sp.log((2 - t) / t) / 2, sp.asin(s): sp.pi / 2 - 2 * sp.asin(
        sp.sqrt(t / 2)), sp.log(1 - s): sp.log(t), sp.sqrt(1 - s**2): sp.sqrt(t * (2 - t))}
    return t, expr.subs(exact).subs(s, 1 - t)


def identify(value, basis: dict, dps: int):
    """The exact form of ``value`` as an integer combination of ``basis`` (name: SymPy
    number) found by PSLQ at ``dps`` digits and kept only if it holds to dps - 5 digits;
    else None."""
    import mpmath

    with mpmath.workdps(dps):
        nums = [mpmath.mpf(sp.N(b, dps + 10)) for b in basis.values()]
        rel = mpmath.pslq([value] + nums, maxcoeff=10**4, maxsteps=10**5,
                          tol=mpmath.mpf(10) ** (5 - dps))
    if rel is None or rel[0] == 0:
        return None
    form = -sum(sp.Integer(c) * b for c, b in zip(rel[1:], basis.values())) / rel[0]
    with mpmath.workdps(dps):
        if abs(mpmath.mpf(sp.N(form, dps + 10)) - value) > mpmath.mpf(10) ** (5 - dps) * (
                1 + abs(value)):
            return None
    return sp.nsimplify(form)


@functools.cache
def second_order_constants(dps: int = DERIVED_DIGITS) -> dict:
    """The integrals ``second_order`` leaves, by quadrature at ``dps`` digits, split by the
    power of c_s (the sources are quadratic in c_s):

    I_k = int f2 ds (the c_s^k part; w2'(pi/2) = I_0 + I_1 c_s + I_2 c_s^2), the
    area's third order int 3 D1^2/(2 D0) dTheta + (1/2) int f2 R1 ds (delta3) and
    -int (L1 D0 - L0 D1) dTheta (E3).  I_k is identified with an exact form over
    {1, sqrt2, pi, pi sqrt2} (PSLQ, held to dps - 5 digits) or the derivation stops.
    """
    import mpmath

    o = second_order()
    s, cs = s_var, se.cs
    q1 = rim_profile()["r0_of_rho"].coeff(rho, 1)
    f2 = sp.expand(o["f2"].subs(o["q1"], q1))
    U = sp.sqrt(1 - s**2)
    out = {"I": [], "delta3": [], "q1": q1}
    basis = {"1": sp.S(1), "sqrt2": sp.sqrt(2), "pi": sp.pi, "pi sqrt2": sp.pi * sp.sqrt(2)}
    d3_el = _quadrature(sp.simplify(sp.Rational(3, 2) * o["D1"]**2 / o["D0"] * 2 / U), dps)
    for k in range(3):
        fk = f2.coeff(cs, k)
        if fk == 0:
            out["I"].append(sp.S(0))
            out["delta3"].append(sp.S(0))
            continue
        val = _quadrature(fk, dps)
        exact = identify(val, basis, min(dps, 60))
        if exact is None:
            raise ArithmeticError(f"I_{k} = {val} has no exact form over {list(basis)}")
        out["I"].append(exact)
        j = _quadrature(sp.expand(fk * o["R1"]), dps)
        with mpmath.workdps(dps):  # (the global precision is not the derivation's)
            out["delta3"].append(j / 2 + (d3_el if k == 0 else 0))
    e3 = _quadrature(sp.expand(sp.simplify((o["L1"] * o["D0"] - o["L0"] * o["D1"]) * 2 / U)),
                     dps)
    with mpmath.workdps(dps):
        out["E3"] = -e3
    return out


def _rational(x, dps):
    """An mpf as the exact rational of its ``dps``-digit decimal (printable by codegen)."""
    import mpmath

    return sp.Rational(mpmath.nstr(x, dps, min_fixed=-10**9, max_fixed=10**9))


@functools.cache
def second_order_results(dps: int = DERIVED_DIGITS) -> dict:
    """The disc limit one order further than ``next_order``, as SymPy expressions in rho_D
    and c_s: mu, ddotTheta_0 and f0/(4 pi) through O(1), r0(rho_D) through O(rho_D^3), h_B
    through O(rho_D) and the inverse rho_D(r0) through O((r0 - sqrt2)^3).

    f0/(4 pi) = -r0 ddotTheta_0 (def:Fext) with r0(rho_D) from the area.  The half area
    a = l_p^2/2 + E = 1 order by order: q1 = -delta1, q2 = -delta2 - E2/sqrt2,
    q3 = -delta3 - E3/sqrt2 (q1 + delta1 = 0 removes the cross terms).  h_B's O(rho_D)
    term from f0 = 8 pi dh_B/dr0 (the package's consistency law, exact): dh_B/drho =
    (f0/(8 pi)) dr0/drho, whose 1/rho_D term must vanish (asserted: it ties q2 to the
    force's 1/rho term, a check of the area at second order) and whose O(1) term is
    h_B's O(rho_D) coefficient.  The quadratures (``second_order_constants``) enter
    q3 and that coefficient as rationals of ``dps`` digits.
    """
    o, c = second_order(), second_order_constants(dps)
    s, cs = s_var, se.cs
    U = sp.sqrt(1 - s**2)
    D0, D1 = o["D0"], o["D1"]
    delta1 = sp.integrate(sp.simplify(D0 * 2 / U), (s, _S0, 1))
    delta2 = -sp.integrate(sp.simplify(D1 * 2 / U), (s, _S0, 1))
    E2 = -sp.integrate(sp.expand(sp.simplify(o["L0"] * D0 * 2 / U)), (s, _S0, 1))
    q1 = sp.nsimplify(sp.simplify(-delta1))
    assert sp.simplify(q1 - c["q1"]) == 0  # the first-order area of rim_profile
    q2 = sp.nsimplify(sp.simplify(-delta2 - E2 / sp.sqrt(2)))
    import mpmath

    with mpmath.workdps(dps):  # q3 = -delta3 - E3/sqrt2, each power of c_s one rational
        q3_k = [-d - (c["E3"] / mpmath.sqrt(2) if k == 0 else 0)
                for k, d in enumerate(c["delta3"])]
    q3 = sum(_rational(v, dps) * cs**k for k, v in enumerate(q3_k) if v != 0)
    r0 = sp.sqrt(2) + q1 * rho + q2 * rho**2 + q3 * rho**3
    w2_ring = sum(ik * cs**k for k, ik in enumerate(c["I"]))
    w_ring = [-1, o["w1_prime_ring"], w2_ring]  # w_n'(pi/2)
    ddot0 = sum(wn * rho**n for n, wn in enumerate(w_ring)) / (2 * rho**2)
    force = sp.expand(sp.series(-r0 * ddot0, rho, 0, 1).removeO())
    mu = 1 / (2 * rho**2) + o["M1"] / rho + o["M2"]
    # h_B: dh/drho = (f0/(8 pi)) r0'(rho)
    dh = sp.expand(sp.series(force / 2 * sp.diff(r0, rho), rho, 0, 1).removeO())
    assert sp.simplify(dh.coeff(rho, -1)) == 0
    e_lead = -dh.coeff(rho, -2)  # h_B = e_lead/rho + ...
    energy_next = next_order()["energy"]
    assert sp.simplify(energy_next.coeff(rho, -1) - e_lead) == 0
    e0 = sp.expand(energy_next - energy_next.coeff(rho, -1) / rho)
    energy = e_lead / rho + e0 + dh.coeff(rho, 0) * rho
    # rho(r0) by series reversion of r0(rho): x = r0 - sqrt2
    x = sp.Symbol("x")
    a1, a2, a3 = q1, q2, q3
    rho_of_x = x / a1 - a2 * x**2 / a1**3 + (2 * a2**2 - a1 * a3) * x**3 / a1**5
    return {"mu": sp.expand(mu), "theta_ddot0": sp.expand(ddot0), "force_over_4pi": force,
            "energy": sp.expand(energy), "r0_of_rho": sp.expand(r0),
            "rho_of_r0_minus_sqrt2": (x, sp.expand(rho_of_x)),
            "q": (q1, q2, q3), "I": c["I"], "M2": o["M2"],
            "l_p2": sp.nsimplify(sp.simplify(q2 + delta2))}  # l_p's rho^2 term


# The third order (the first term the second order leaves out) is wanted for the size of
# that term (asymptotics.predict.validity), so its quadratures are carried to fewer digits.
THIRD_ORDER_DIGITS = 40


def _w_inverse_sqrt(n_max: int):
    """h_n of 1/sqrt(w0 + rho w1 + ...) = sum rho^n h_n, in symbols W0, W1, ...: the
    expansion both the arclength (dell = rho dTheta/D) and the area's integrals use."""
    W = sp.symbols(f"W0:{n_max + 1}", positive=True)
    ser = sp.series(1 / sp.sqrt(sum(W[k] * rho**k for k in range(n_max + 1))), rho, 0,
                    n_max + 1).removeO()
    return W, [sp.expand(ser.coeff(rho, n)) for n in range(n_max + 1)]


@functools.cache
def third_order() -> dict:
    """The rim one order past ``second_order`` (SymPy part): w2 in closed form, R2, the
    order-3 source f3 with M3, and the integrands of the area at fourth order.

    w2 = -cos(Theta) int_s^1 f2 is elementary (f2 holds atanh(s) and, in its c_s part,
    sqrt(1 - s^2); that part's antiderivative sqrt2 ((1 - sin Theta)/cos Theta + Theta),
    found with s = sin(Theta/2) since SymPy's integrate does not finish, is asserted by
    differentiation).  R2 = -int cos(Theta) D1/D0^2 dTheta (the rho^2 part of
    r - r0 = int rho cos(Theta)/D dTheta), D2 = (w2 - D1^2)/(2 D0).  Order 3 of
    ``rim_equation`` is solved as order 2 was: M3 removes f3's double pole at the ring,
    and no simple pole is left (asserted).
    """
    o = second_order()
    s, cs = s_var, se.cs
    U = sp.sqrt(1 - s**2)
    cos_t, dtheta = 1 - 2 * s**2, 2 / U
    q1 = rim_profile()["r0_of_rho"].coeff(rho, 1)
    q2 = sp.nsimplify(second_order_results()["q"][1])
    f2 = sp.expand(o["f2"].subs(o["q1"], q1))
    assert f2.coeff(cs, 2) == 0
    f2_parts = [sp.simplify(f2.coeff(cs, 0)), f2.coeff(cs, 1)]
    anti = [sp.integrate(f2_parts[0], s),
            sp.sqrt(2) * ((1 - 2 * s * U) / cos_t + 2 * sp.asin(s))]
    assert sp.simplify(sp.diff(anti[1], s) - f2_parts[1]) == 0
    at_disc = [sp.limit(anti[0], s, 1, "-"), sp.simplify(anti[1].subs(s, 1))]
    w2 = sp.expand(-cos_t * sum((at_disc[k] - anti[k]) * cs**k for k in range(2)))
    assert sp.simplify(sp.diff(w2 / cos_t, s) - f2) == 0
    D0, D1 = o["D0"], o["D1"]
    D2 = (w2 - D1**2) / (2 * D0)
    g = sp.cancel(sp.simplify(-cos_t * D1 / D0**2 * dtheta))
    R2 = sp.integrate(sp.apart(g, s), s).subs(sp.log(s - 1), sp.log(1 - s))
    R2 = sp.simplify(R2 - R2.subs(s, _S0))
    assert sp.simplify(sp.diff(R2, s) - g) == 0
    rhs, (D, r, M) = rim_equation()
    D0s, D1s, D2s, r1s, r2s = sp.symbols("D0s D1s D2s r1s r2s")
    M1, M2, M3 = sp.symbols("M1 M2 M3")
    series = sp.series(rhs.subs({D: D0s + rho * D1s + rho**2 * D2s,
                                 r: sp.sqrt(2) + rho * r1s + rho**2 * r2s,
                                 M: sp.Rational(1, 2) + rho * M1 + rho**2 * M2 + rho**3 * M3}),
                       rho, 0, 4).removeO()
    src3 = series.coeff(rho, 3).subs({D0s: D0, D1s: D1, D2s: D2, r1s: q1 + o["R1"],
                                      r2s: q2 + R2, M1: o["M1"], M2: o["M2"]})
    f3 = sp.expand(_in_s(src3) / cos_t**2 * dtheta)
    d = sp.Symbol("d")
    laurent = sp.series(f3.subs(s, _S0 + d), d, 0, 0).removeO()
    (M3v,) = sp.solve(laurent.coeff(d, -2), M3)
    assert sp.simplify(laurent.coeff(d, -1).subs(M3, M3v)) == 0  # no log at the ring
    f3 = sp.expand(f3.subs(M3, M3v))
    return {"w2": w2, "D2": D2, "R2": R2, "f3": f3, "M3": sp.simplify(M3v), "q1": q1,
            "q2": q2, "f2": f2}



@functools.cache
def third_order_constants(dps: int = THIRD_ORDER_DIGITS) -> dict:
    """The integrals of the third order by quadrature at ``dps`` digits, each split by the
    power of c_s (the sources are linear in c_s): J_k = int f3 ds (w3'(pi/2)), the area's
    fourth order delta4 = int w0 h3 dTheta (w3 entering as (1/2) int f3 R1 ds, the order
    of integration exchanged as for delta3) and E4 = -int (L0 w0 h2 + L1 w0 h1 + L2 w0 h0)
    dTheta (L2 = int h2 exchanged: int h2 Q, Q = int_Theta^pi D0 = 2 sqrt2 (1 - s)), with
    h_n the rho^n term of 1/D = w^(-1/2).

    A check that can fail: delta3 again, from the closed-form w2 directly (no exchange of
    the order of integration), against ``second_order_constants``' (asserted to dps - 5
    digits).
    """
    import mpmath

    o, t3 = second_order(), third_order()
    s, cs = s_var, se.cs
    U = sp.sqrt(1 - s**2)
    dtheta = 2 / U
    w1, w2, f3, R1 = o["w1"], t3["w2"], t3["f3"], o["R1"]
    W, h = _w_inverse_sqrt(3)
    w0 = 2 * U**2
    at = {W[0]: w0, W[1]: w1, W[2]: w2}

    def on_s(expr):  # (expr dTheta) as an integrand in s
        return sp.expand(expr.subs(at) * dtheta)

    delta3_direct = on_s(w0 * h[2])
    w0h3 = w0 * h[3].subs(W[3], 0)
    delta4 = on_s(w0h3) + sp.expand(f3 * R1 / 2)
    q = 2 * sp.sqrt(2) * (1 - s)
    e4 = -(on_s(o["L0"] * w0 * h[2]) + on_s(o["L1"] * w0 * h[1]) + on_s(q * h[2]))
    out = {"J": [], "delta4": [], "E4": []}
    for k in range(2):
        for key, expr in (("J", f3), ("delta4", delta4), ("E4", e4)):
            part = expr.coeff(cs, k)
            out[key].append(_quadrature(part, dps, combine=True) if part != 0
                            else mpmath.mpf(0))
    for key, expr in (("J", f3), ("delta4", delta4), ("E4", e4)):
        assert sp.expand(expr - expr.coeff(cs, 0) - cs * expr.coeff(cs, 1)) == 0, key
    d3 = [_quadrature(delta3_direct.coeff(cs, k), dps, combine=True) for k in range(2)]
    ref = second_order_constants()["delta3"]
    with mpmath.workdps(dps):
        for k in range(2):
            assert abs(d3[k] - ref[k]) < mpmath.mpf(10) ** (5 - dps) * (1 + abs(ref[k])), k
    return out


@functools.cache
def third_order_results(dps: int = THIRD_ORDER_DIGITS) -> dict:
    """The disc limit one order past ``second_order_results``: mu, ddotTheta_0 and
    f0/(4 pi) through O(rho_D), r0(rho_D) through O(rho_D^4), h_B through O(rho_D^2) and
    rho_D(r0) through O((r0 - sqrt2)^4) -- the first terms the second order leaves out,
    which ``asymptotics.predict.validity`` reports as its size.

    q4 from the area at rho^4: sqrt2 (q4 + delta4) + (l_p's rho^2 term)^2/2 + E4 = 0
    (at rho^3 the same expansion gives q3 = -delta3 - E3/sqrt2, as ``second_order_results``
    has it).  h_B's O(rho^2) term from f0 = 8 pi dh_B/dr0, as before.  The quadratures
    (``third_order_constants``) enter as rationals of ``dps`` digits.
    """
    import mpmath

    sec, t3, c = second_order_results(), third_order(), third_order_constants(dps)
    cs = se.cs
    with mpmath.workdps(dps + 10):
        lp2 = mpmath.mpf(sp.N(sec["l_p2"], dps + 10))
        q4_k = [-c["delta4"][k] - (c["E4"][k] + (lp2**2 / 2 if k == 0 else 0)) / mpmath.sqrt(2)
                for k in range(2)]
    q4 = sum(_rational(v, dps) * cs**k for k, v in enumerate(q4_k))
    w3_ring = sum(_rational(c["J"][k], dps) * cs**k for k in range(2))
    r0 = sec["r0_of_rho"] + q4 * rho**4
    ddot0 = sec["theta_ddot0"] + w3_ring * rho / 2  # w3'(pi/2) rho^3/(2 rho^2)
    force = sp.expand(sp.series(-r0 * ddot0, rho, 0, 2).removeO())
    mu = sec["mu"] + t3["M3"] * rho
    dh = sp.expand(sp.series(force / 2 * sp.diff(r0, rho), rho, 0, 2).removeO())
    energy = sec["energy"] + dh.coeff(rho, 1) / 2 * rho**2
    x = sp.Symbol("x")  # rho(x) by series reversion of x = r0(rho) - sqrt2 = sum a_n rho^n
    a = [sp.expand(r0).coeff(rho, n) for n in range(5)]
    b = sp.symbols("b1:5")
    composed = sp.expand(sum(a[n] * sum(b[k] * x**(k + 1) for k in range(4))**n
                             for n in range(1, 5)))
    coeffs = {}
    for n in range(1, 5):  # x^n: a1 b_n + (terms in b_1 .. b_{n-1}) = [n == 1]
        eq = composed.coeff(x, n).subs(coeffs)
        coeffs[b[n - 1]] = sp.expand(sp.solve(eq - (1 if n == 1 else 0), b[n - 1])[0])
    rev = sum(coeffs[b[k]] * x**(k + 1) for k in range(4))
    for n in (1, 2, 3):  # through x^3 the reversion of the second order's r0(rho_D)
        gap = sp.expand(rev.coeff(x, n) - sec["rho_of_r0_minus_sqrt2"][1].coeff(x, n))
        for k in range(2):
            assert abs(sp.N(gap.coeff(cs, k), dps + 10)) < sp.Float(10) ** (5 - dps), (n, gap)
    return {"mu": sp.expand(mu), "theta_ddot0": sp.expand(ddot0), "force_over_4pi": force,
            "energy": sp.expand(energy), "r0_of_rho": sp.expand(r0),
            "rho_of_r0_minus_sqrt2": (x, rev), "q4": q4, "M3": t3["M3"],
            "w3_prime_ring": w3_ring}
