"""The small neck one order further: f0, h_B, mu or p, dotTheta_0 to O(r0 ln r0) and O(r0).

Matched asymptotics of the catenoid neck (inner, ``catenoid``) and the two caps (outer),
each a sphere of radius R at leading order (``limits.max_constriction``):

**Inner, second order** (``inner_second_order``).  With K = r0 K1 + r0^2 K2 (+ the
r0^2 ln r0 term below) the kappa form's r0^2 coefficient is, exactly,
t K2' - K2/R0^2 = S(t), S built from the first order (R1, Theta1, K1 of
``catenoid.first_order``), c_s and the leading multiplier mu0.  Its solutions are
K2 = (t/R0) (c_K - mu0/t + J(t)), J = int_0^t (S R0 - mu0)/t'^2 (S = mu0 + O(t^3) at the
ring: asserted), so K2(0) = -mu0 and K2'(0) = c_K; far out J = alpha_in ln t + J_fin +
o(1) (closed forms in t and asinh t, done in u = asinh t).  The second order of the
Theta equation at the ring gives Theta2'(0) = K2(0) and Theta2''(0) = K2'(0) (derived
from R2(0) = Theta2(0) = 0).

**Outer, first order** (``outer_first_order``).  Each cap is the unit sphere scaled by R
(c_s -> c' = c_s R) plus eps times the near-sphere fields of ``near_sphere`` (r1 =
cos(l) u + sin(l) U + G sin(l), Theta1 = -(u' + U + G), U' = u; l = -pi/2 at the point
where the caps touch, x = sin l), now singular there: u = a w + d with w = (P_nu - 1)/sigma
(regular at the far pole x = 1, smooth in sigma at sigma = 0, logarithmic at x = -1),
sigma = nu (nu + 1) of ``near_sphere.sigma`` at c'.  Derived here: the mean curvature
kappa1 = -u'' + tan(l) u' - 2u (= a (sigma - 2) w + a - 2d by Legendre's equation), the
tangent angle at fixed r, Theta1 + r1/sin(l) = -u' + cot(l) u, and that the area's and
the volume's first variations are both 2 int_{-1}^{1} u dx (an exact derivative left
over, checked).  Near x = -1, w = a_w ln((1 + x)/2) + b_w + o(1) with

    a_w = 1/(Gamma(2 + nu) Gamma(1 - nu)),
    b_w = [(sin(pi nu)/pi)(2 gamma + 2 psi(1 + nu)) + cos(pi nu) - 1]/sigma

(the logarithmic case of Gauss's function at argument 1, DLMF 15.4.21 / 15.8.10, with
psi's reflection formula; tested against mpmath's legenp), and int_{-1}^{1} w dx =
2 m_w, m_w = (a_w - 1)/sigma (Legendre's equation integrated).

**Matching.**  The catenoid's tail is tan(Theta) = r0/sqrt(r^2 - r0^2): the outer angle
at fixed r must carry r0/r, which fixes a = -1/(2 a_w) (with eps = r0/R); the
constraint at O(r0) (the neck's own area and volume are O(r0^2 ln r0)) gives
d = -a m_w.  The outer mean curvature near the touching point is then
kappa = C + (r0/R^2)(alpha' ln(r/R) + beta') + ..., C = k_q - c_s, which in the inner
variable r = r0 t holds ln r0: so K carries r0^2 ln r0 alpha t/R0 (a homogeneous
solution) and K2 -> alpha ln t + beta far out, with alpha = alpha'/R^2 = (2 - sigma)/R^2
and beta = (beta' - alpha' ln R)/R^2.  Two checks that can fail, asserted: the inner's
own logarithm alpha_in = C^2/2 + mu0 equals alpha, and the outer's multiplier shift
equals the O(r0) term the scaling relation gives (-k_q/2 for mu, k_q for p).  Then
c_K = beta - J_fin and (def:Fext, f0/(4 pi) = -r0 ddotTheta_0):

    f0/(4 pi) = -C - alpha r0 ln r0 - (beta - J_fin) r0 + O(r0^2 ln^2 r0),

and the next order's leading logarithm F2LL r0^2 ln^2 r0, F2LL = -(3/4) C alpha
(``third_order_leading_log``; not in ``predict``: validity's estimate of what it leaves
out); h_B = h_B(0) + int_0^r0 f0/(8 pi) (the exact f0 = 8 pi dh_B/dr0), mu or p from the
scaling relation (``limits.scaling_relation``: lambda = (r0/2) f0/(8 pi) - (c_s/2)
dh_B/dc_s, 1/3 at fixed volume) and dotTheta_0 from H = 0 at the ring.  No ln^2 r0
appears at this order.  a_w vanishes where nu is a positive integer (P_n has no
logarithm).  At sigma = 2 (nu = 1: fixed area c_s = 2 sqrt2, fixed volume 2^(4/3)) the
generated forms' numerators vanish with it: the coefficients are regular there (and
alpha = 0).  At sigma = n (n + 1), n >= 2 they have a pole -- the cap has a free mode P_n
that the neck drives at resonance: fixed area c_s = 6 sqrt2, 12 sqrt2, ...; at fixed volume
sigma <= 2, so never -- and the expansion is not uniform in c_s there.
"""

from __future__ import annotations

import functools

import sympy as sp

from . import catenoid as ct
from . import limits as lim
from . import near_sphere as ns
from . import shape_equations as se

t, cs, C = ct.t, ct.cs, ct.C
mu0 = sp.Symbol("mu_0", real=True)
aw, bw, mw = sp.symbols("a_w b_w m_w")  # P_nu's logarithm, constant, and int w / 2
ell = se.ell
rho = sp.Symbol("rho", positive=True)  # outer: geodesic distance from the touching point


@functools.cache
def inner_second_order() -> dict:
    """The r0^2 order of the neck's kappa form: S, J's log coefficient and finite part,
    K2 and Theta2's first two derivatives at the ring."""
    Rs, Ks, (dR, dZ, dTh, dK) = ct.scaled_system()
    Th, eps = se.Theta, ct.eps
    fo, z0 = ct.first_order(), ct.zeroth_order()
    R0 = z0["R0"]
    K2, R2, T2 = (sp.Function(n)(t) for n in ("K2", "R2", "Theta2"))
    first = {Rs: R0 + eps * fo["R1"], Th: z0["Theta0"] + eps * fo["Theta1"]}
    sub = {**first, Ks: eps * fo["K1"] + eps**2 * K2, se.mu: mu0, se.p: 0}
    # cos(Theta) dK/dt = dK, at r0^2 (p enters at r0^3)
    full = sp.cos(Th) * sp.diff(eps * fo["K1"] + eps**2 * K2, t) - dK
    second = sp.expand(sp.diff(full.subs(sub), eps, 2).subs(eps, 0) / 2)
    a2, a1 = second.coeff(sp.diff(K2, t)), second.coeff(K2)
    assert sp.simplify(a2 - t / R0) == 0 and sp.simplify(a1 + 1 / R0**3) == 0
    S = sp.simplify(-(second - a2 * sp.diff(K2, t) - a1 * K2) * t / a2)  # t K2' - K2/R0^2 = S
    ser = sp.series(S, t, 0, 3).removeO()
    assert sp.simplify(ser - mu0) == 0, ser  # S = mu0 + O(t^3): K2 regular, K2(0) = -mu0
    integrand = sp.expand(sp.simplify((S * R0 - mu0) / t**2))
    # J = int_0^t (S R0 - mu0)/t'^2 dt' in u = asinh(t) (catenoid.primitive_in_u), kept
    # in u: its behaviour for large t is all that is needed, and the
    # conversion back to t (radsimp) can take minutes for some hash seeds
    u = ct.u
    J_u = 0
    alpha_in = 0
    J_fin = 0
    for mono in (C**2, C * cs, mu0):
        part = sp.simplify(integrand.coeff(mono) if mono != C * cs
                           else integrand.coeff(C).coeff(cs))
        prim, e = ct.primitive_in_u(part)
        assert sp.simplify(sp.diff(prim, u) - e) == 0 and prim.subs(u, 0) == 0
        Je = sp.expand(prim.rewrite(sp.exp))
        log_coef = sp.limit(Je / u, u, sp.oo)  # ln t = u - ln 2 + O(e^(-2u))
        fin = sp.limit(Je - log_coef * (u - sp.log(2)), u, sp.oo)
        J_u += mono * prim
        alpha_in += mono * log_coef
        J_fin += mono * sp.nsimplify(fin)
    J = J_u.subs(u, sp.asinh(t))
    cK = sp.Symbol("c_K")
    K2_sol = (t / R0) * (cK - mu0 / t + J)
    # t K2' - K2/R0^2 = S with J' = (S R0 - mu0)/t^2 (checked in u above)
    Jd = sp.Symbol("Jd")
    K2_d = sp.diff((t / R0) * (cK - mu0 / t), t) + (t / R0) * Jd + sp.diff(t / R0, t) * \
        sp.Symbol("Jv")
    lhs = t * K2_d - (t / R0) * (cK - mu0 / t + sp.Symbol("Jv")) / R0**2
    assert sp.simplify(lhs.subs(Jd, (S * R0 - mu0) / t**2) - S) == 0
    k2_0 = sp.limit(K2_sol, t, 0)
    dk2_0 = sp.limit(sp.diff(K2_sol, t), t, 0)
    assert sp.simplify(k2_0 + mu0) == 0 and sp.simplify(dk2_0 - cK) == 0
    # Theta at r0^2 near the ring: R2 = r21 t + r22 t^2, Theta2 = th21 t + th22 t^2 (R2(0) =
    # Theta2(0) = 0: r = r0 and Theta = pi/2 there), K2 = -mu0 + c_K t; the r0^2 parts
    # of dR/dt and dTheta/dt order by order in t
    r21, r22, th21, th22 = sp.symbols("r21 r22 th21 th22")
    local = {R2: r21 * t + r22 * t**2, T2: th21 * t + th22 * t**2, K2: k2_0 + dk2_0 * t}
    sub2 = {Rs: R0 + eps * fo["R1"] + eps**2 * R2, Th: z0["Theta0"] + eps * fo["Theta1"]
            + eps**2 * T2, Ks: eps * fo["K1"] + eps**2 * K2}
    eqs = []
    for rhs, var in ((dR, R2), (dTh, T2)):
        order2 = sp.diff(rhs.subs(sub2), eps, 2).subs(eps, 0) / 2 - sp.diff(var, t)
        ser = sp.series(order2.subs(local).doit(), t, 0, 2).removeO()
        eqs += [ser.coeff(t, 0), ser.coeff(t, 1)]
    sol = sp.solve(eqs, [r21, r22, th21, th22], dict=True)
    assert len(sol) == 1, sol
    theta2_d1 = sp.simplify(sol[0][th21])
    theta2_d2 = sp.simplify(2 * sol[0][th22])
    return {"S": S, "J": J, "alpha_in": sp.expand(alpha_in), "J_fin": sp.expand(J_fin),
            "K2": K2_sol, "c_K": cK, "theta2_d1": theta2_d1, "theta2_d2": theta2_d2}


@functools.cache
def third_order_leading_log() -> dict:
    """The r0^2 ln^2 r0 term of f0/(4 pi), G2 (the leading logarithm of the next order).

    K's r0^3 order holds ln^2 r0 K3LL + ln r0 K3L + K3.  K3LL is homogeneous (no source
    holds ln^2 r0 at this order): alpha3 t/R0, its far field alpha3 set by matching.  K3L
    solves t K3L' - K3L/R0^2 = S3L, S3L linear in the ln r0 fields of the second order
    (R2L, Theta2L, K2L = the first-order response to K2L = alpha t/R0: C -> alpha,
    c_s -> 0); far out K3L = beta3 ln t + ...  The outer curvature near the touching point
    at O(r0^2) holds gamma2 ln^2(rho) (read at rho = r0 t: gamma2 (ln r0 + ln t)^2) and,
    from a second singular amplitude, delta ln r0 ln(rho): the inner Theta1's far field
    -(C/2) ln(t)/t is, in the outer variable, +(C/2) r0^2 ln r0/rho -- the first-order
    singular field again, with amplitude (C/2) r0 ln r0 relative to r0, so
    delta = (C/2) alpha.  Matching the ln r0 ln t terms: beta3 = 2 gamma2 + delta; the
    ln^2 r0 constants: alpha3 = gamma2 + delta = (beta3 + delta)/2, and (as at second
    order) Theta3LL''(0) = K3LL'(0) = alpha3: G2 = -alpha3.  Checked against the numerics
    (tests/test_neck_next.py): the second order's remainder over r0^2 ln^2 r0 tends to
    G2/F0."""
    Rs, Ks, (dR, dZ, dTh, dK) = ct.scaled_system()
    Th, eps = se.Theta, ct.eps
    fo, z0 = ct.first_order(), ct.zeroth_order()
    R0 = z0["R0"]
    alpha, lam, mu1 = sp.symbols("alpha lambda_L mu_1")
    L_fields = {k: fo[k].subs({C: alpha, cs: 0}) for k in ("R1", "Theta1", "K1")}
    K3L = sp.Function("K3L")(t)
    R2, T2, K2 = (sp.Function(n)(t) for n in ("R2", "T2", "K2"))
    K = eps * fo["K1"] + eps**2 * (lam * L_fields["K1"] + K2) + eps**3 * lam * K3L
    sub = {Rs: R0 + eps * fo["R1"] + eps**2 * (lam * L_fields["R1"] + R2),
           Th: z0["Theta0"] + eps * fo["Theta1"] + eps**2 * (lam * L_fields["Theta1"] + T2),
           Ks: K, se.mu: mu0 + eps * mu1, se.p: 0}
    third = sp.diff((sp.cos(Th) * sp.diff(K, t) - dK).subs(sub), eps, 3).subs(eps, 0) / 6
    third_L = sp.expand(sp.diff(third, lam).subs(lam, 0))  # the ln r0 part, linear in lam
    a2, a1 = third_L.coeff(sp.diff(K3L, t)), third_L.coeff(K3L)
    assert sp.simplify(a2 - t / R0) == 0 and sp.simplify(a1 + 1 / R0**3) == 0
    rest = third_L - a2 * sp.diff(K3L, t) - a1 * K3L
    assert not rest.has(K2) and not rest.has(R2) and not rest.has(T2)
    S3L = sp.simplify(-rest * t / a2)
    assert sp.series(S3L, t, 0, 3).removeO() == 0  # K3L regular, K3L(0) = 0
    u = ct.u
    per_u = sp.expand(sp.simplify(ct.in_u(S3L * R0 / t**2) * sp.cosh(u)).rewrite(sp.exp))
    beta3 = sp.simplify(sp.limit(per_u, u, sp.oo))  # d/du of int S3L R0/t^2 -> beta3
    # the ln(t)/t coefficient of Theta1 far out (u = asinh t ~ ln 2t)
    th1_u = sp.simplify(ct.in_u(fo["Theta1"]))
    grow = (C + cs) / 2 * sp.sinh(u)  # the linear growth (the sphere's)
    log_coef = sp.simplify(sp.limit(sp.expand(((th1_u - grow) * sp.sinh(u) / u)
                                              .rewrite(sp.exp)), u, sp.oo))
    delta = -log_coef * alpha  # amplitude ratio -log_coef = C/2, times alpha
    alpha3 = sp.simplify((beta3 + delta) / 2)
    return {"S3L": S3L, "beta3": beta3, "theta1_log_coefficient": log_coef,
            "alpha3": alpha3, "G2": -alpha3, "alpha_symbol": alpha}


@functools.cache
def outer_first_order(constraint: str) -> dict:
    """The cap's first-order response, singular where the caps touch: kappa1, the angle at
    fixed r, the constraint, and (in a_w, b_w, m_w) a, d, alpha', beta', the multiplier."""
    u_, U_ = sp.Function("u")(ell), sp.Function("U")(ell)
    G = sp.Symbol("G")
    r_b, th_b = sp.cos(ell), sp.pi / 2 + ell
    r1 = sp.cos(ell) * u_ + sp.sin(ell) * U_ + G * sp.sin(ell)
    th1 = -(sp.diff(u_, ell) + U_ + G)
    with_U = {sp.diff(U_, ell): u_}
    # kappa = Theta' + sin(Theta)/r - c_s, linearised
    kap1 = sp.diff(th1, ell) + (sp.cos(th_b) * th1 * r_b - sp.sin(th_b) * r1) / r_b**2
    kap1 = sp.simplify(kap1.subs(with_U))
    assert sp.simplify(kap1 - (-sp.diff(u_, ell, 2) + sp.tan(ell) * sp.diff(u_, ell)
                               - 2 * u_)) == 0, kap1
    # Theta at fixed r: Theta1 - (dTheta_b/dl) r1/(dr_b/dl)
    angle = sp.simplify(th1 - sp.diff(th_b, ell) * r1 / sp.diff(r_b, ell))
    assert sp.simplify(angle - (-sp.diff(u_, ell) + sp.cot(ell) * u_)) == 0, angle
    # first variations: area 2 pi int r1 dl, volume pi int (2 r sin Th r1 + r^2 cos Th Th1) dl,
    # each = 2 int cos(l) u dl + an exact derivative (zero at both ends) + an odd G term
    dA = r1
    dV = 2 * r_b * sp.sin(th_b) * r1 + r_b**2 * sp.cos(th_b) * th1
    for dens, exact, odd in ((dA, -sp.cos(ell) * U_, G * sp.sin(ell)),
                             (dV, sp.sin(ell) * sp.cos(ell)**2 * u_ - sp.cos(ell)**3 * U_,
                              3 * G * sp.sin(ell) * sp.cos(ell)**2)):
        left = sp.simplify((dens - 2 * sp.cos(ell) * u_ - sp.diff(exact, ell) - odd)
                           .subs(with_U))
        assert left == 0, left
    # near the touching point: l = -pi/2 + rho, x = sin(l) = -cos(rho)
    s = ns.sigma(constraint)
    a, d = sp.symbols("a d")
    xr = -sp.cos(rho)
    w = aw * sp.log((1 + xr) / 2) + bw
    u_near = a * w + d
    dudl = sp.diff(u_near, rho)  # d/dl = d/drho
    ang = sp.series((-dudl + sp.cot(-sp.pi / 2 + rho) * u_near), rho, 0, 1).removeO()
    ang_coef = sp.simplify(sp.limit(ang * rho, rho, 0))  # the 1/rho term
    assert sp.simplify(ang - ang_coef / rho) == 0, ang  # no constant term
    # int_{-1}^{1} (sigma w + 1) dx = lim_{x -> -1} (1 - x^2) w'  (Legendre's equation)
    xs = sp.Symbol("x")
    wx = aw * sp.log((1 + xs) / 2) + bw
    flux = sp.limit((1 - xs**2) * sp.diff(wx, xs), xs, -1)
    assert sp.simplify(flux - 2 * aw) == 0
    # -> int w dx = 2 (a_w - 1)/sigma = 2 m_w
    (a_sol,) = sp.solve(sp.Eq(ang_coef, 1), a)  # the catenoid's tail r0/r, eps = r0/R
    (d_sol,) = sp.solve(sp.Eq(a * 2 * mw + 2 * d, 0), d)  # int u dx = 0
    d_sol = d_sol.subs(a, a_sol)
    # kappa1 = a (sigma - 2) w + a - 2 d (Legendre's equation, w'' = tan w' - sigma w - 1)
    wl = sp.Function("w")(ell)
    kap_w = (-sp.diff(a * wl + d, ell, 2) + sp.tan(ell) * sp.diff(a * wl + d, ell)
             - 2 * (a * wl + d))
    kap_w = sp.expand(kap_w.subs(sp.diff(wl, ell, 2), sp.tan(ell) * sp.diff(wl, ell) - s * wl - 1))
    assert sp.simplify(kap_w - (a * (s - 2) * wl + a - 2 * d)) == 0
    # in r/R = sin(rho): ln((1 + x)/2) = ln(sin^2(rho/2)) = 2 ln(r/R) - 2 ln 2 + O(rho^2)
    kap_near = sp.expand((a * (s - 2) * (2 * aw * (sp.Symbol("Lr") - sp.log(2)) + bw)
                          + a - 2 * d).subs({a: a_sol, d: d_sol}))
    alpha_p = sp.simplify(kap_near.coeff(sp.Symbol("Lr")))
    beta_p = sp.simplify(kap_near.subs(sp.Symbol("Lr"), 0))
    # the multiplier: u = (a/sigma) P_nu + (d - a/sigma), the dilation part carries
    # lambda1 = (dilation_lambda1/c0) (d - a/sigma) (near_sphere.verify)
    lam_per_c0 = ns.verify(constraint)["dilation_lambda1"] / ns.c0
    lam1 = sp.simplify(sp.expand(lam_per_c0 * (d - a / s)).subs({a: a_sol, d: d_sol})
                       .subs(mw, (aw - 1) / s))
    return {"a": a_sol, "d": d_sol, "alpha_prime": alpha_p, "beta_prime": beta_p,
            "lambda1": lam1, "sigma": s}


@functools.cache
def results(constraint: str) -> dict:
    """The next-order coefficients, in c_s and P_nu's a_w, b_w, m_w at sigma(c_s R):
    f0/(4 pi) = F0 + F1L r0 ln r0 + F1 r0, h_B = h0 + h1 r0 + h2L r0^2 ln r0 + h2 r0^2,
    dotTheta_0 = -1/r0 + c_s + td1 r0, the multiplier = lambda0 + lambda1 r0."""
    mc = lim.max_constriction(constraint)
    R, k_q = mc["radius"], mc["k_q"]
    lam0 = mc["mu"] if constraint == "area" else mc["p"]
    m0 = mc["mu"]
    inner = inner_second_order()
    outer = outer_first_order(constraint)
    cprime = {cs: cs * R}
    alpha = sp.simplify(outer["alpha_prime"].subs(cprime) / R**2)
    beta = (outer["beta_prime"].subs(cprime) - outer["alpha_prime"].subs(cprime) * sp.log(R)) / R**2
    Cv = k_q - cs
    # check: the inner's own logarithm is the outer's
    assert sp.simplify(inner["alpha_in"].subs({C: Cv, mu0: m0}) - alpha) == 0
    J_fin = inner["J_fin"].subs({C: Cv, mu0: m0})
    F0, F1L, F1 = -Cv, -alpha, -(beta - J_fin)
    assert sp.simplify(inner["theta2_d2"] - inner["c_K"]) == 0  # Theta2''(0) = K2'(0)
    assert sp.simplify(inner["theta2_d1"] + mu0) == 0  # Theta2'(0) = K2(0) = -mu0
    # check: the outer's multiplier shift (unit sphere x R^-3 or R^-4, amplitude r0/R)
    # equals the O(r0) term of the scaling relation with h_B = h0 + F0 r0/2
    scale = R**3 if constraint == "area" else R**4
    lam1 = sp.simplify(outer["lambda1"].subs(cprime) / scale)
    h1 = F0 / 2
    k = sp.Rational(1, 2) if constraint == "area" else sp.Rational(1, 3)
    lam_l1 = k * h1 - k * cs * sp.diff(h1, cs)  # r0 f0/(8 pi) = h1 r0 + ...
    lam1_scaling = 2 * lam_l1 if constraint == "area" else -6 * lam_l1
    assert sp.simplify(lam1 - lam1_scaling) == 0, (lam1, lam1_scaling)
    ll = third_order_leading_log()
    G2 = sp.simplify(ll["G2"].subs({ll["alpha_symbol"]: alpha, C: Cv}))
    return {"F0": sp.simplify(F0), "F1L": F1L, "F1": sp.expand(F1), "F2LL": G2,
            # h_B = h0 + int_0^r0 f0/(8 pi): h2L = F1L/4, h2 = F1/4 - F1L/8
            "h0": mc["energy"], "h1": sp.simplify(h1), "h2L": F1L / 4,
            "h2": sp.expand(F1 / 4 - F1L / 8),
            "theta_dot0_r0": sp.simplify(-m0), "lambda0": lam0, "lambda1": lam1,
            "sigma": sp.simplify(outer["sigma"].subs(cprime)), "radius": R}

