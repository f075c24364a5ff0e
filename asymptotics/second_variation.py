"""The second variation of the constrained bending energy about an axisymmetric shape,
derived with SymPy (issue 26, part 1).

The functional is the one whose Euler-Lagrange equations are the shape equations of
``shape_equations`` (Appendix B, Eq. def:Laxisim; energies in k_B, lengths in R_S):

    L[X] = int (k - c_s)^2 / 2 dA + mu A - p V,

k the sum of the principal curvatures (2 on the unit sphere).  A shape near an
axisymmetric equilibrium X0 is written as a normal graph

    X = X0 + eps w(ell, phi) N,   w = psi(ell) cos(m phi),

with X0 = (r cos phi, r sin phi, z), r' = cos Theta, z' = sin Theta, and N the outward
normal, sin Theta e_r - cos Theta e_z.  Every surface near X0 that passes through the
ring circle is such a graph with psi(0) = 0 (the membrane slides through the ring: no
tangential condition).  Nothing is typed in from the literature: the metric and the
second fundamental form of X are computed here in the moving frame (e_r, e_phi, e_z),
the curvature, area element and swept volume expanded in eps, and the result averaged
over phi.  The quadratic form is the one the literature writes in covariant form
(Capovilla, Guven and Santiago, J. Phys. A 36, 6281 (2003); Ou-Yang and Helfrich, Phys.
Rev. A 39, 5280 (1989)); ``tests/test_stability.py`` checks it against the energy of
explicitly perturbed surfaces computed by quadrature, independently of this
derivation.

Results, per unit d ell (the phi average taken as (1/2 pi) int d phi with cos^2 and
sin^2 counted as 1, so that m = 0 and m > 0 share one normalisation):

* ``first_variation()``: the coefficients (a0, a1, a2) of eps^1 for m = 0,
  a0 psi + a1 psi' + a2 psi''; on an equilibrium a0 - a1' + a2'' = 0.
* ``quadratic_form()``: {(i, j): c_ij} with eps^2 term sum_{i<=j} c_ij psi^(i) psi^(j),
  i, j in 0, 1, 2 (derivatives of psi), a polynomial in m^2.
* ``constraint_gradients()``: the eps^1 coefficients of the area element and the
  swept volume for m = 0 (the first-order constraint the m = 0 modes keep).

The base shape enters through r, Theta, t1 = Theta', t2 = Theta'' and the parameters.
"""

from __future__ import annotations

import functools

import sympy as sp

r, Theta, t1, t2 = sp.symbols("r Theta t1 t2", real=True)
mu, p, cs = sp.symbols("mu p c_s", real=True)
m = sp.Symbol("m", integer=True, nonnegative=True)
eps = sp.Symbol("epsilon")
# the perturbation w(ell, phi) and its derivatives (l: ell, f: phi)
w, wl, wll, wf, wlf, wff = sp.symbols("w w_l w_ll w_f w_lf w_ff", real=True)
# psi and its derivatives in ell
psi0, psi1, psi2 = sp.symbols("psi0 psi1 psi2", real=True)
PSI = (psi0, psi1, psi2)
BASE = (r, Theta, t1, t2)
PARAMS = (mu, p, cs)

_D_ELL = {r: sp.cos(Theta), Theta: t1, t1: t2, w: wl, wl: wll, wf: wlf}
_D_PHI = {w: wf, wl: wlf, wf: wff}


def _d(expr, rules):
    return sum((sp.diff(expr, s) * ds for s, ds in rules.items()), sp.S(0))


def _d_ell(v):
    """d/d ell of a vector in the frame (e_r, e_phi, e_z): the frame does not turn
    along the meridian."""
    return tuple(_d(c, _D_ELL) for c in v)


def _d_phi(v):
    """d/d phi in the frame: d e_r/d phi = e_phi, d e_phi/d phi = -e_r."""
    a, b, c = v
    return (_d(a, _D_PHI) - b, _d(b, _D_PHI) + a, _d(c, _D_PHI))


def _dot(u, v):
    return sp.expand(sum(a * b for a, b in zip(u, v)))


def _cross(u, v):
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def _series(coeffs):
    """Truncate a polynomial in eps to its coefficients of eps^0..eps^2."""
    e = sp.expand(coeffs)
    return [e.coeff(eps, k) for k in range(3)]


def _mul(a, b):
    return [sp.expand(sum(a[i] * b[k - i] for i in range(k + 1))) for k in range(3)]


def _power(d, alpha, d0_power):
    """(d0 + eps d1 + eps^2 d2)^alpha to eps^2, with d0^alpha given."""
    d0, d1, d2 = d
    u1, u2 = d1 / d0, d2 / d0
    return [d0_power, d0_power * alpha * u1,
            d0_power * (alpha * u2 + alpha * (alpha - 1) / 2 * u1**2)]


@functools.cache
def densities():
    """eps-expansions (to eps^2) of the area element, the bending energy density and
    the swept volume per d ell d phi, in terms of w and its derivatives."""
    N = (sp.sin(Theta), sp.S(0), -sp.cos(Theta))
    # X0 in the frame: r e_r + z e_z; only derivatives of X enter the curvature
    zsym = sp.Symbol("z")
    X = (r + eps * w * N[0], sp.S(0), zsym - eps * w * sp.cos(Theta))
    rules = dict(_D_ELL)
    rules[zsym] = sp.sin(Theta)
    Xl = tuple(_d(c, rules) for c in X)
    Xf = _d_phi(X)
    Xll = _d_ell(Xl)
    Xlf = _d_ell(Xf)
    Xff = _d_phi(Xf)
    E, F, G = _dot(Xl, Xl), _dot(Xl, Xf), _dot(Xf, Xf)
    nu = _cross(Xf, Xl)  # outward: r N on X0
    detg = _series(E * G - F**2)
    assert sp.simplify(detg[0] - r**2) == 0
    L, M, Nn = _dot(Xll, nu), _dot(Xlf, nu), _dot(Xff, nu)
    # k = -g^{ij} b_ij with b_ij = X_ij . nu / |nu|, |nu| = sqrt(det g)
    S = _series(-(G * L - 2 * F * M + E * Nn))
    sqrt_g = _power(detg, sp.Rational(1, 2), r)
    inv_g32 = _power(detg, sp.Rational(-3, 2), 1 / r**3)
    k = _mul(S, inv_g32)
    kappa = [k[0] - cs, k[1], k[2]]
    energy = [c / 2 for c in _mul(_mul(kappa, kappa), sqrt_g)]
    # the volume swept by the normal graph: Y = X0 + t N, dY/d ell = (1 + t Theta') T,
    # dY/d phi = (r + t sin Theta) e_phi, dY/dt = N (outward, a positive frame):
    # int_0^{eps w} (1 + t t1)(r + t sin Theta) dt
    tt = sp.Symbol("t")
    vol = sp.integrate(sp.expand((1 + tt * t1) * (r + tt * sp.sin(Theta))), (tt, 0, eps * w))
    volume = _series(vol)
    return {"area": [sp.simplify(c) for c in sqrt_g], "k": k,
            "energy": energy, "volume": volume}


def _on_mode(expr, m_value=None):
    """expr (in w and its derivatives) on w = psi cos(m phi), averaged over phi with
    cos^2 = sin^2 = 1, cos sin = 0."""
    C, S = sp.symbols("C S")
    mm = m if m_value is None else m_value
    sub = {w: psi0 * C, wl: psi1 * C, wll: psi2 * C, wf: -mm * psi0 * S,
           wlf: -mm * psi1 * S, wff: -mm**2 * psi0 * C}
    e = sp.expand(expr.subs(sub, simultaneous=True))
    if m_value == 0:  # axisymmetric: no average (cos(0) = 1)
        return sp.expand(e.subs({C: 1, S: 0}))
    poly = sp.Poly(e, C, S)
    out = sp.S(0)
    for (ec, es), coeff in poly.terms():
        if ec % 2 == 0 and es % 2 == 0:
            out += coeff
    return sp.expand(out)


@functools.cache
def lagrangian_density():
    """[L0, L1, L2]: eps-expansion of the density of L = E_bend + mu A - p V per d ell
    d phi."""
    d = densities()
    return [sp.expand(d["energy"][k] + mu * d["area"][k] - p * d["volume"][k])
            for k in range(3)]


_SIN, _COS = sp.symbols("sin_Theta cos_Theta")


def _trig_reduced(expr):
    """expr with sin^2 Theta + cos^2 Theta = 1 used to leave cos Theta at most linear
    (a canonical form: a coefficient that vanishes identically becomes 0)."""
    e = sp.together(sp.expand(expr).subs({sp.sin(Theta): _SIN, sp.cos(Theta): _COS}))
    num, den = sp.fraction(e)
    num, den = (sp.reduced(sp.expand(x), [_COS**2 + _SIN**2 - 1], _COS, _SIN)[1]
                for x in (num, den))
    return sp.factor_terms((num / den).subs({_SIN: sp.sin(Theta), _COS: sp.cos(Theta)}))


def _coefficients(expr, quadratic):
    out = {}
    if quadratic:
        for i in range(3):
            for j in range(i, 3):
                c = sp.diff(expr, PSI[i], PSI[j]) / (2 if i == j else 1)
                c = _trig_reduced(c)
                if c != 0:
                    out[(i, j)] = c
    else:
        for i in range(3):
            c = _trig_reduced(sp.diff(expr, PSI[i]))
            if c != 0:
                out[i] = c
    return out


@functools.cache
def first_variation():
    """{i: a_i}: the eps^1 term of the Lagrangian density for m = 0, sum a_i psi^(i)."""
    return _coefficients(_on_mode(lagrangian_density()[1], 0), False)


@functools.cache
def quadratic_form():
    """{(i, j): c_ij(r, Theta, t1, t2, mu, p, c_s, m)}: the eps^2 term, averaged over
    phi, sum_{i <= j} c_ij psi^(i) psi^(j)."""
    return _coefficients(_on_mode(lagrangian_density()[2]), True)


@functools.cache
def curvature_change():
    """{i: d_i}: the eps^1 term of the curvature k on w = psi cos(m phi) is
    cos(m phi) sum d_i psi^(i) (the Jacobi operator's leading part)."""
    C = sp.Symbol("C")
    k1 = densities()["k"][1]
    e = sp.expand(k1.subs({w: psi0 * C, wl: psi1 * C, wll: psi2 * C, wf: 0, wlf: 0,
                           wff: -m**2 * psi0 * C}, simultaneous=True))
    assert not k1.has(wf) and not k1.has(wlf)  # k1 is even in phi -> -phi
    return _coefficients(e.coeff(C, 1), False)


@functools.cache
def remainder_form():
    """{(i, j): R_ij}: the quadratic form less the bending part r (delta k)^2 / 2.

    Written so, the form is evaluated without the cancellation of its 1/r^3 terms at
    the pole: r (delta k)^2 / 2 is the square of a quantity that stays finite on
    regular displacements, and R has at most 1/r terms (on psi^2, which vanishes
    like s^(2m) at the pole for m > 0)."""
    q = quadratic_form()
    d = curvature_change()
    total = sum(c * PSI[i] * PSI[j] for (i, j), c in q.items())
    dk = sum(c * PSI[i] for i, c in d.items())
    return _coefficients(sp.expand(total - r / 2 * dk**2), True)


@functools.cache
def constraint_gradients():
    """{"area": {i: coeff}, "volume": {i: coeff}}: eps^1 of the area element and of the
    swept volume for m = 0."""
    d = densities()
    return {name: _coefficients(_on_mode(d[name][1], 0), False)
            for name in ("area", "volume")}
