"""The near-sphere regime r0 = 1 + eps: the sphere's linear response to the ring, derived.

Linearising this package's shape equations (``shape_equations.hamilton_equations``)
about the sphere of the constraint (r = cos l, z = sin l, Theta = pi/2 + l,
P_Theta = (2 - c_s) cos l, P_R = -p0 sin(2 l)/4, with 2 mu0 - p0 = c_s (2 - c_s):
fixed area mu0 = c_s (2 - c_s)/2, p0 = 0; fixed volume mu0 = 0, p0 = -c_s (2 - c_s))
gives four linear equations for (r1, Theta1, P_Theta1, P_R1) and the multiplier
shift lambda1 (mu1 or p1).  Eliminated, they are one fourth-order equation for
r1 (``radial_equation``).  What SymPy verifies (``verify``) and what follows:

* with x = sin l and u(l) a solution of Legendre's equation
  (1 - x^2) u_xx - 2 x u_x + sigma u = 0, U = int_0^l u, the profile
  r1 = cos(l) u + sin(l) U solves the homogeneous equation, where
  sigma = nu (nu + 1) = c_s (fixed area) or c_s (4 - c_s)/2 (fixed volume);
* r1 = sin l solves it too (a shift of the arclength origin, the "gauge" mode);
* r1 = c0 (cos l + l sin l) (a dilation) solves it with lambda1 = -c_s c0
  (fixed area) or lambda1 = c_s (4 - c_s) c0 (fixed volume).

Regularity at the pole (x = 1) keeps P_nu and drops Q_nu.  So u = A P_nu(x) + c0,
r1 = cos(l) u + sin(l) U + G sin(l), Theta1 = -(u' + U + G), and the ring
(r1(0) = 1, Theta1(0) = 0: r0 = 1 + eps and the mirror symmetry) with the
first-order constraint (a1 = 0 or v1 = 0; integrals reduced to the moments of
P_nu on [0, 1] by the Legendre equation) fix A, c0, G (``solve_first_order``).
Everything is a rational function of p0 = P_nu(0) and p1 = P_nu'(0), which
Gauss's second summation theorem gives in Gamma functions (``legendre_at_zero``):

    P_nu(0) = sqrt(pi) / (Gamma((1 - nu)/2) Gamma(1 + nu/2)),
    P_nu'(0) = sqrt(pi) nu (nu + 1) / (2 Gamma(1 - nu/2) Gamma((3 + nu)/2)).

Results (``results``): theta_dot0 = 1 + a eps, theta_ddot0 = -K eps/(4 pi),
f0 = K eps (the ring's stiffness K), lambda = lambda0 + lambda1 eps, and
h_B = (1 - c_s/2)^2 + K eps^2/(16 pi) (h_B does not change at first order: the
sphere is an equilibrium of the constrained energy and f0 = 8 pi dh_B/dr0).
"""

from __future__ import annotations

import functools

import sympy as sp

from . import shape_equations as se

ell = se.ell
x = sp.Symbol("x", real=True)
cs = se.cs
eps = sp.Symbol("epsilon", real=True)
lam1 = sp.Symbol("lambda_1", real=True)
p0, p1 = sp.symbols("p_0 p_1")  # P_nu(0), P_nu'(0)
A, c0, G = sp.symbols("A c_0 G")
CONSTRAINTS = ("area", "volume")


def sigma(constraint: str) -> sp.Expr:
    """nu (nu + 1) of the Legendre functions of the first-order shape (see ``verify``)."""
    return cs if constraint == "area" else cs * (4 - cs) / 2


def base_sphere(constraint: str) -> tuple[dict, dict]:
    """(the unit sphere's state as functions of ell, its multipliers mu0 and p0)."""
    lam0 = ({se.mu: cs * (2 - cs) / 2, se.p: 0} if constraint == "area"
            else {se.mu: 0, se.p: -cs * (2 - cs)})
    state = {se.r: sp.cos(ell), se.Theta: sp.pi / 2 + ell, se.P: (2 - cs) * sp.cos(ell),
             se.Q: -lam0[se.p] * sp.sin(2 * ell) / 4}
    return state, lam0


@functools.cache
def sphere_residuals(constraint: str) -> tuple:
    """Hamilton's equations minus the derivatives of the base sphere (all zero)."""
    eqs = se.hamilton_equations()
    state, lam0 = base_sphere(constraint)
    return tuple(sp.simplify(eqs[v].subs(lam0).subs(state) - sp.diff(state[v], ell))
                 for v in (se.r, se.Theta, se.P, se.Q))


@functools.cache
def linear_system(constraint: str):
    """(J, b): d/dl (r1, Theta1, P1, Q1) = J (r1, Theta1, P1, Q1) + b lambda1."""
    eqs = se.hamilton_equations()
    xs = (se.r, se.Theta, se.P, se.Q)
    F = sp.Matrix([eqs[v] for v in xs])
    state, lam0 = base_sphere(constraint)
    lam = se.mu if constraint == "area" else se.p
    J = sp.simplify(F.jacobian(xs).subs(lam0).subs(state))
    b = sp.simplify(sp.diff(F, lam).subs(lam0).subs(state))
    return J, b


@functools.cache
def radial_equation(constraint: str):
    """The linear system eliminated to one equation E[r1, lambda1] = 0 for r1(ell)."""
    J, b = linear_system(constraint)
    R = sp.Function("r_1")(ell)
    Ps, Qs = sp.symbols("P_1 Q_1")
    th = sp.diff(R, ell) / J[0, 1]  # r1' = J01 Theta1 (the other entries vanish)
    assert all(J[0, k] == 0 for k in (0, 2, 3)) and b[0] == 0 and b[1] == 0
    P1 = sp.solve(sp.Eq(sp.diff(th, ell), J[1, 0] * R + J[1, 1] * th + J[1, 2] * Ps), Ps)[0]
    Q1 = sp.solve(sp.Eq(sp.diff(P1, ell), J[2, 0] * R + J[2, 1] * th + J[2, 2] * P1
                        + J[2, 3] * Qs + b[2] * lam1), Qs)[0]
    eq = sp.diff(Q1, ell) - (J[3, 0] * R + J[3, 1] * th + J[3, 2] * P1 + J[3, 3] * Q1
                             + b[3] * lam1)
    return sp.simplify(eq), R


def _reduce_legendre(expr, Uf, s):
    """Replace U''' (and higher) by U''' = tan(l) U'' - s U' (Legendre's equation for
    u = U' in l, x = sin l)."""
    d = [sp.diff(Uf, ell, k) for k in range(8)]
    rule = sp.tan(ell) * d[2] - s * d[1]
    for _ in range(5):
        for k in (7, 6, 5, 4, 3):
            rk = rule
            for _j in range(k - 3):
                rk = sp.diff(rk, ell)
            expr = expr.subs(d[k], rk)
    return expr


@functools.cache
def verify(constraint: str) -> dict:
    """The residuals (SymPy, all zero) of the three kinds of solution in the module
    docstring, and lambda1 of the dilation."""
    eq, R = radial_equation(constraint)
    Uf = sp.Function("U")(ell)
    s = sigma(constraint)
    legendre = _reduce_legendre(
        eq.subs(lam1, 0).subs(R, sp.cos(ell) * sp.diff(Uf, ell) + sp.sin(ell) * Uf).doit(),
        Uf, s)
    gauge = eq.subs(lam1, 0).subs(R, sp.sin(ell)).doit()
    dil = eq.subs(R, c0 * (sp.cos(ell) + ell * sp.sin(ell))).doit()
    (lam_dil,) = sp.solve(sp.simplify(dil), lam1)
    return {"legendre": sp.simplify(legendre), "gauge": sp.simplify(gauge),
            "dilation_lambda1": sp.factor(lam_dil)}


def moments(s):
    """M_k = int_0^1 x^k P_nu(x) dx, k = 0..3, in p0, p1: the Legendre equation times x^k,
    integrated by parts twice, gives (s - k (k + 1)) M_k = -k (k - 1) M_{k-2} (k >= 2),
    (s - 2) M_1 = -p0 and s M_0 = p1."""
    M = {0: p1 / s, 1: -p0 / (s - 2)}
    for k in (2, 3):
        M[k] = -k * (k - 1) * M[k - 2] / (s - k * (k + 1))
    return M


@functools.cache
def solve_first_order(constraint: str) -> dict:
    """A, c0, G and the results' first-order coefficients, in p0, p1 and c_s."""
    s = sigma(constraint)
    z = sp.Symbol("z")
    # P_nu(x) near x = 0 from the Legendre equation: P''(0) = -s p0, P'''(0) = (2 - s) p1
    p_series = p0 + p1 * z - s * p0 * z**2 / 2 + (2 - s) * p1 * z**3 / 6
    u = sp.series(A * p_series.subs(z, sp.sin(ell)) + c0, ell, 0, 4).removeO()
    U = sp.integrate(u, ell)
    r1 = sp.cos(ell) * u + sp.sin(ell) * U + G * sp.sin(ell)
    th1 = -(sp.diff(u, ell) + U + G)
    M = moments(s)

    def integral(poly):  # int_0^1 poly(x) u(x) dx
        out = 0
        for (k,), coef in sp.Poly(sp.expand(poly), x).terms():
            out += coef * (A * M[k] + c0 / (k + 1))
        return out
    if constraint == "area":
        # a1 = int_0^{pi/2} r1 dl = 2 int_0^1 u dx + G   (U(0) = 0; r(pi/2) = 0)
        cons = 2 * integral(1) + G
    else:
        # v1 = 3/2 int (2 cos^2 r1 - sin cos^2 Theta1) dl; by parts, with dl cos = dx:
        # int cos^2 r1 = int (1-x^2) u + (1/3) int (1-x^2) u + G/3,
        # int sin cos^2 Theta1 = int (1 - 3x^2) u - (1/3) int (1-x^2) u - G/3
        i_r = integral(1 - x**2) * sp.Rational(4, 3) + G / 3
        i_t = integral(1 - 3 * x**2) - integral(1 - x**2) / 3 - G / 3
        cons = sp.Rational(3, 2) * (2 * i_r - i_t)
    sol = sp.solve([r1.subs(ell, 0) - 1, th1.subs(ell, 0), cons], [A, c0, G], dict=True)
    (sol,) = sol
    lam_per_c0 = verify(constraint)["dilation_lambda1"] / c0
    a = sp.factor(sp.diff(th1, ell).subs(ell, 0).subs(sol))
    K = sp.factor(-4 * sp.pi * sp.diff(th1, ell, 2).subs(ell, 0).subs(sol))
    return {"A": sp.factor(sol[A]), "c0": sp.factor(sol[c0]), "G": sp.factor(sol[G]),
            "theta_dot0_slope": a, "stiffness": K,
            "lambda1": sp.factor(lam_per_c0 * sol[c0])}


def legendre_at_zero(nu):
    """(P_nu(0), P_nu'(0)) by Gauss's second summation theorem, 2F1(a, b; (a + b + 1)/2;
    1/2) = sqrt(pi) Gamma((a + b + 1)/2) / (Gamma((a + 1)/2) Gamma((b + 1)/2)), applied
    to P_nu(x) = 2F1(-nu, nu + 1; 1; (1 - x)/2) and its derivative."""
    g = sp.gamma
    P0 = sp.sqrt(sp.pi) / (g((1 - nu) / 2) * g(1 + nu / 2))
    dP0 = sp.sqrt(sp.pi) * nu * (nu + 1) / (2 * g(1 - nu / 2) * g((3 + nu) / 2))
    return P0, dP0


@functools.cache
def results(constraint: str) -> dict:
    """First order in eps = r0 - 1: every coefficient in p0, p1 (and c_s)."""
    sol = solve_first_order(constraint)
    K = sol["stiffness"]
    # z at the pole: z1(pi/2) = -int sin(l) Theta1 dl = u(pi/2) + G = A P_nu(1) + c0 + G
    # (by parts; P_nu(1) = 1); the pole moves by l1 = U(pi/2) + G, a quadrature of P_nu
    return {"sigma": sigma(constraint), "theta_dot0_slope": sol["theta_dot0_slope"],
            "z_pole_slope": sp.factor(sol["A"] + sol["c0"] + sol["G"]),
            "theta_ddot0_slope": sp.factor(-K / (4 * sp.pi)), "stiffness": K,
            "lambda1": sol["lambda1"], "energy_eps2": sp.factor(K / (16 * sp.pi)),
            "A": sol["A"], "c0": sol["c0"], "G": sol["G"]}


# --- one order further: K2 by the stationarity of the Lagrangian (the 2n+1 rule) --------
#
# The half meridian as the tangent angle on s = l/l_p in [0, 1] (ring at s = 0, pole at
# s = 1): Theta(0) = pi/2 (mirror symmetry), Theta(1) = pi (the pole), r(s) = -int_s^1
# l_p cos(Theta) ds (so r(1) = 0), and
#
#   L = (l_p/4) int_0^1 r kappa^2 ds + lambda (C - 1) + f (r0 - r(0)),
#   kappa = Theta_s/l_p + sin(Theta)/r - c_s,
#
# h_B from the Lagrangian density of ``shape_equations.hamiltonian`` (r kappa^2/2 per
# 2 pi k_B, both halves, over 8 pi), C = a = l_p int r ds or v = (3/2) l_p int r^2
# sin(Theta) ds, lambda = mu/2 (fixed area) or -p/6 (fixed volume) -- the same
# density's mu r and -(p/2) r^2 sin(Theta) terms -- and f = dh_B/dr0 = f0/(8 pi) (the
# envelope theorem).  L is stationary in (Theta, l_p, lambda, f) at the equilibrium, so
# a trial that is right to O(eps) errs by O(eps^2) and L by O(eps^4): with the
# first-order solution, Theta = pi/2 + pi s/2 + eps T(s), T = s l1 + Theta1(pi s/2),
# l_p = pi/2 + eps l1, lambda = lambda0 + eps lambda1, f = eps K/(8 pi),
#
#   L(eps) = h_B(eps) + O(eps^4) = h0 + K eps^2/(16 pi) + K2 eps^3/(24 pi) + O(eps^4),
#
# K2 the second-order stiffness (f0 = K eps + K2 eps^2 + O(eps^3)).  The O(eps) and
# O(eps^2) coefficients must come out 0 and K/(16 pi): checks, not inputs.
s_sym = sp.Symbol("s", real=True)
T_sym, dT_sym, l1_sym = sp.symbols("T dT l_1", real=True)
R_syms = sp.symbols("R_0:4", real=True)  # r = R0 + eps R1 + eps^2 R2 + eps^3 R3


def _eps_coefficients(expr, order=3):
    ser = sp.expand(sp.series(expr, eps, 0, order + 1).removeO())
    return [sp.simplify(ser.coeff(eps, k)) for k in range(order + 1)]


def _truncate(expr, order=3):
    """A polynomial in eps cut after eps^order (expanded)."""
    poly = sp.Poly(sp.expand(expr), eps)
    return sum(c * eps**m for (m,), c in poly.terms() if m <= order)


def _series_of(f, base, dx, order=3):
    """f(base + dx) to eps^order, dx = O(eps) a polynomial in eps: Taylor's formula."""
    out, term = 0, 1
    for k in range(order + 1):
        out += sp.diff(f(sp.Symbol("y")), sp.Symbol("y"), k).subs(sp.Symbol("y"), base) \
            * term / sp.factorial(k)
        term = _truncate(term * dx, order)
    return _truncate(out, order)


@functools.cache
def trial_lagrangian(constraint: str) -> dict:
    """The eps-coefficients (0..3) of the trial's densities on s: ``dr`` (dr/ds = l_p
    cos(Theta), so R_k = -int_s^1 dr_k), ``energy`` ((l_p/4) r kappa^2), ``constraint``
    (l_p r or (3/2) l_p r^2 sin(Theta)), in s, T, dT = T', l1, R0..R3 and c_s."""
    # truncated power series in eps, term by term (Taylor's formula for sin, cos and the
    # reciprocals: what sp.series does, in a tenth of the time)
    lp = sp.pi / 2 + eps * l1_sym
    th0 = sp.pi / 2 + sp.pi * s_sym / 2
    sin_th = _series_of(sp.sin, th0, eps * T_sym)
    cos_th = _series_of(sp.cos, th0, eps * T_sym)
    r_series = sum(eps**k * R_syms[k] for k in range(4))
    inv_r = _series_of(lambda y: 1 / y, R_syms[0], r_series - R_syms[0])
    inv_lp = _series_of(lambda y: 1 / y, sp.pi / 2, eps * l1_sym)
    kappa = _truncate((sp.pi / 2 + eps * dT_sym) * inv_lp + sin_th * inv_r - cs)
    energy = _truncate(lp / 4 * _truncate(r_series * _truncate(kappa**2)))
    if constraint == "area":
        cons = lp * r_series
    else:
        cons = sp.Rational(3, 2) * lp * _truncate(_truncate(r_series**2) * sin_th)

    def coefficients(expr):
        poly = sp.Poly(_truncate(expr), eps)
        return [sp.simplify(poly.coeff_monomial(eps**k)) for k in range(4)]
    return {"dr": coefficients(lp * cos_th), "energy": coefficients(energy),
            "constraint": coefficients(cons)}


def multiplier_of_lagrangian(constraint: str, lam) -> sp.Expr:
    """lambda of the Lagrangian from the package's multiplier (mu or p)."""
    return lam / 2 if constraint == "area" else -lam / 6


@functools.cache
def second_order_results(constraint: str) -> dict:
    """The second-order coefficients from K, K' = dK/dc_s and K2 (symbols), by two exact
    relations of the package's equations:

    * scaling: a shape of area a (volume v) at ring r0 and c_s is the unit one at
      r0/sqrt(a) and c_s sqrt(a) (r0/v^(1/3), c_s v^(1/3)), scaled; with dh_B/dC0 =
      -lambda and dh_B/dr0 = f0/(8 pi): lambda = (r0/2) f0/(8 pi) - (c_s/2) dh_B/dc_s
      (area; 1/3 for volume), h_B = (1 - c_s/2)^2 + K eps^2/(16 pi) + ...;
    * H = 0 at the ring (Theta = pi/2 drops P_R): r0 kappa0^2/2 + (r0 c_s - 1) kappa0 -
      mu r0 + p r0^2/2 = 0, kappa0 = theta_dot0 + 1/r0 - c_s, solved order by order;
    * theta_ddot0 = -f0/(4 pi r0) (def:Fext).

    Returns the multiplier's eps and eps^2 coefficients (``lambda1``, ``lambda2``: of
    mu or p), theta_dot0's (``theta_dot0_slope``, ``theta_dot0_eps2``),
    theta_ddot0's eps^2 coefficient, h_B's eps^3 coefficient and f0's eps^2 one (= K2).
    """
    K, dK, K2 = sp.symbols("K dK K_2")
    r0 = 1 + eps
    f0 = K * eps + K2 * eps**2
    dh_dcs = sp.diff((1 - cs / 2) ** 2, cs) + dK * eps**2 / (16 * sp.pi)
    k = sp.Rational(1, 2) if constraint == "area" else sp.Rational(1, 3)
    lam_l = k * r0 * f0 / (8 * sp.pi) - k * cs * dh_dcs
    lam = 2 * lam_l if constraint == "area" else -6 * lam_l
    mu_ = lam if constraint == "area" else 0
    p_ = 0 if constraint == "area" else lam
    a1, a2 = sp.symbols("a_1 a_2")
    td = 1 + a1 * eps + a2 * eps**2
    kap = td + 1 / r0 - cs
    H0 = r0 * kap**2 / 2 + (r0 * cs - 1) * kap - mu_ * r0 + p_ * r0**2 / 2
    h = _eps_coefficients(H0, 2)
    assert sp.simplify(h[0]) == 0  # the sphere
    s1 = sp.solve(h[1], a1)[0]
    s2 = sp.solve(h[2].subs(a1, s1), a2)[0]
    tdd = _eps_coefficients(-f0 / (4 * sp.pi * r0), 2)
    lam_c = _eps_coefficients(lam, 2)
    return {"lambda1": sp.factor(lam_c[1]), "lambda2": sp.factor(lam_c[2]),
            "theta_dot0_slope": sp.factor(s1), "theta_dot0_eps2": sp.factor(s2),
            "theta_ddot0_eps2": sp.factor(tdd[2]), "energy_eps3": K2 / (24 * sp.pi),
            "force_eps2": K2, "symbols": (K, dK, K2)}
