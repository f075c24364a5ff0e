"""The axisymmetric shape equations, derived with SymPy from the Lagrangian.

Nondimensional variables of the paper (Sec. "Nondimensional quantities"):
arclength ``ell`` from the equator, radius ``r``, height ``z``, tangent angle
``Theta``, and the momenta of Appendix B, ``P_Theta = r*kappa`` and ``P_R``
(``P_Z = 0`` for a closed surface).  Parameters: tension ``mu``, pressure
``p``, spontaneous curvature ``c_s``.

Nothing here is typed in from the paper's equations: the Hamiltonian and
Hamilton's equations come from the Lagrangian density of Appendix B
(Eq. def:Laxisim) by a Legendre transform; the quadrature densities from the
area element ``dA = 2 pi r d ell`` and the reduced definitions of a, v, m,
h_B; the pole series from the regularised equations by power matching.

This module imports SymPy; the numerics never import it (they use the
generated module ``numerics/_generated_shape.py``).
"""

from __future__ import annotations

import functools

import sympy as sp

# State, in the order used by every integrator of the package.
r, z, Theta, P, Q = sp.symbols("r z Theta P_Theta P_R", real=True)
# Running integrals (per half vesicle, reduced): area, volume, total mean
# curvature, bending energy.
A, V, M, E = sp.symbols("a v m h_B", real=True)
STATE = (r, z, Theta, P, Q, A, V, M, E)
STATE_NAMES = ("r", "z", "Theta", "P_Theta", "P_R", "area", "volume", "mean_curvature", "energy")
mu, p, cs = sp.symbols("mu p c_s", real=True)
PARAMS = (mu, p, cs)
ell = sp.Symbol("ell", real=True)
# What the right-hand side depends on: the dynamic state (z and the running
# integrals never feed back) and the parameters.  The variational equations of
# the shooting Jacobian differentiate with respect to these.
JACOBIAN_VARIABLES = (r, Theta, P, Q, mu, p, cs)


@functools.cache
def hamiltonian() -> sp.Expr:
    """Hamiltonian density (scaled by k_B, per 2 pi) from the Lagrangian.

    L = r kappa^2/2 + mu r - (p/2) r^2 sin(Theta)
        + lambda_r r (r' - cos Theta) + lambda_z r (z' - sin Theta),
    kappa = Theta' + sin(Theta)/r - c_s  (Appendix B, Eq. def:Laxisim).
    """
    dTheta, dr, dz, lam_r, lam_z, PZ = sp.symbols("dTheta dr dz lambda_r lambda_z P_Z")
    kappa = dTheta + sp.sin(Theta) / r - cs
    lag = (
        r * kappa**2 / 2
        + mu * r
        - p / 2 * r**2 * sp.sin(Theta)
        + lam_r * r * (dr - sp.cos(Theta))
        + lam_z * r * (dz - sp.sin(Theta))
    )
    # Momenta: P_Theta = dL/dTheta', P_R = dL/dr' = r lambda_r, P_Z = r lambda_z.
    dtheta_of_p = sp.solve(sp.Eq(sp.diff(lag, dTheta), P), dTheta)[0]
    ham = P * dTheta + Q * dr + PZ * dz - lag
    ham = ham.subs(dTheta, dtheta_of_p).subs({lam_r: Q / r, lam_z: PZ / r})
    ham = sp.expand(ham)
    # The constraint terms are linear in r', z': they cancel identically.
    assert not ham.has(dr) and not ham.has(dz)
    return ham


@functools.cache
def hamilton_equations() -> dict[sp.Symbol, sp.Expr]:
    """d/d ell of (r, z, Theta, P_Theta, P_R) from H, with P_Z = 0 (closed surface)."""
    ham = hamiltonian()
    PZ = sp.Symbol("P_Z")
    eqs = {
        r: sp.diff(ham, Q),
        z: sp.diff(ham, PZ),
        Theta: sp.diff(ham, P),
        P: -sp.diff(ham, Theta),
        Q: -sp.diff(ham, r),
    }
    return {k: sp.simplify(v.subs(PZ, 0)) for k, v in eqs.items()}


@functools.cache
def quadrature_densities() -> dict[sp.Symbol, sp.Expr]:
    """d/d ell of the reduced area, volume, total mean curvature and energy.

    a = A/(4 pi) over both halves: integrand 2*(2 pi r)/(4 pi) per half-length
    of mirror-symmetric surface; likewise v = V/(4 pi/3) with
    dV = pi r^2 dz on each half, m = M/(8 pi) with dM = k dA, and
    h_B = H_B/(8 pi) with dH_B = kappa^2/2 dA.  kappa = P_Theta/r (Appendix B).
    """
    dA_per_dell = 2 * (2 * sp.pi * r)  # both halves
    kappa = P / r
    k_mean = kappa + cs
    # Volume of the solid of revolution swept by both halves, pi r^2 dz each.
    dvol = 2 * sp.pi * r**2 * sp.sin(Theta)
    return {
        A: sp.simplify(dA_per_dell / (4 * sp.pi)),
        V: sp.simplify(dvol / (4 * sp.pi / 3)),
        M: sp.simplify(k_mean * dA_per_dell / (8 * sp.pi)),
        E: sp.simplify(kappa**2 / 2 * dA_per_dell / (8 * sp.pi)),
    }


@functools.cache
def full_rhs() -> tuple[sp.Expr, ...]:
    """Right-hand side for the nine components of STATE."""
    eqs = hamilton_equations()
    quad = quadrature_densities()
    return tuple(eqs[s] if s in eqs else quad[s] for s in STATE)


def hamiltonian_pz0() -> sp.Expr:
    return hamiltonian().subs(sp.Symbol("P_Z"), 0)


# ---------------------------------------------------------------------------
# Pole series.  With s = ell_p - ell, Theta = pi + u(s), the pole is the
# regular singular point s = 0 of the equations; multiply each equation by
# its denominator (a power of r) and match powers of s.  The equations are
# equivariant under s -> -s, (r, u, P, Q) -> -(r, u, P, Q), so the regular
# solution is odd in s; u_1 = -c_p (c_p = Theta'(ell_p), the curvature at the
# pole) is the one free coefficient (the resonance at first order).

c_pole = sp.Symbol("c_p", real=True)
s_pole = sp.Symbol("s", real=True)
_u = sp.Symbol("u", real=True)


def _mul(a, b, n):
    return [sp.expand(sum(a[i] * b[k - i] for i in range(k + 1))) for k in range(n + 1)]


def _sincos(a, n):
    if a[0] != 0:
        raise ValueError("series argument must vanish at s = 0")
    S = [sp.S(0)] * (n + 1)
    C = [sp.S(1)] + [sp.S(0)] * n
    for k in range(1, n + 1):
        S[k] = sp.expand(sum(j * a[j] * C[k - j] for j in range(1, k + 1)) / k)
        C[k] = sp.expand(-sum(j * a[j] * S[k - j] for j in range(1, k + 1)) / k)
    return S, C


def series_eval(expr: sp.Expr, env: dict, n: int) -> list:
    """Evaluate ``expr`` on truncated power series (coefficient lists)."""
    if expr in env:
        return env[expr]
    if expr.is_Number or expr.is_Symbol or expr.is_NumberSymbol:
        return [expr] + [sp.S(0)] * n
    if expr.is_Add:
        out = [sp.S(0)] * (n + 1)
        for arg in expr.args:
            out = [x + y for x, y in zip(out, series_eval(arg, env, n))]
        return out
    if expr.is_Mul:
        out = [sp.S(1)] + [sp.S(0)] * n
        for arg in expr.args:
            out = _mul(out, series_eval(arg, env, n), n)
        return out
    if expr.is_Pow and expr.exp.is_Integer and expr.exp > 0:
        base = series_eval(expr.base, env, n)
        out = [sp.S(1)] + [sp.S(0)] * n
        for _ in range(int(expr.exp)):
            out = _mul(out, base, n)
        return out
    if isinstance(expr, (sp.sin, sp.cos)):
        S, C = _sincos(series_eval(expr.args[0], env, n), n)
        return S if isinstance(expr, sp.sin) else C
    raise TypeError(f"cannot expand {expr!r} as a series")


@functools.cache
def pole_series(order: int) -> dict[str, list[sp.Expr]]:
    """Coefficients in s = ell_p - ell of the regular solution at the pole.

    Returns a dict mapping each STATE name to the list of coefficients of
    s^0 .. s^order, exact polynomials in (c_p, mu, p, c_s).  Theta's list is
    for Theta - pi; the integrals (z, a, v, m, h_B) are measured from the
    pole, so that e.g. ``z(ell) = z_p + sum z_k s^k`` and
    ``a(ell) = a(ell_p) + sum a_k s^k``.
    """
    eqs = hamilton_equations()
    dyn = (r, _u, P, Q)
    rhs = {
        r: eqs[r].subs(Theta, sp.pi + _u),
        _u: eqs[Theta].subs(Theta, sp.pi + _u),
        P: eqs[P].subs(Theta, sp.pi + _u),
        Q: eqs[Q].subs(Theta, sp.pi + _u),
    }
    frac = {v: sp.fraction(sp.together(rhs[v])) for v in dyn}
    coef = {
        v: [sp.Symbol(f"{v.name}_{k}") if k % 2 else sp.S(0) for k in range(order + 5)]
        for v in dyn
    }
    coef[_u][1] = -c_pole
    unknown = {c for v in dyn for c in coef[v] if isinstance(c, sp.Symbol)}
    known: dict = {}

    def current(v, length):
        return [sp.expand(c.subs(known)) if c in known else c for c in coef[v][:length]]

    # Equation orders reach one beyond the unknowns they fix (r' = cos Theta
    # fixes r_{n+1} at order n; s^2 P_R' fixes P_R_{n-1} at order n).
    for n in range(order + 3):
        length = n + 2
        env = {v: current(v, length) for v in dyn}
        m = length - 1
        system = []
        for v in dyn:
            num, den = frac[v]
            dv = [(k + 1) * env[v][k + 1] for k in range(m)] + [sp.S(0)]
            # d/d ell = -d/ds:  den * (-dv/ds) - num = 0
            lhs = _mul(series_eval(den, env, m), [-x for x in dv], m)
            system.append(sp.expand(lhs[n] - series_eval(num, env, m)[n]))
        system = [e for e in system if e != 0]
        unk = sorted({s for e in system for s in e.free_symbols} & (unknown - set(known)), key=str)
        if not system:
            continue
        if not unk:
            raise ArithmeticError(f"pole series inconsistent at order {n}: {system}")
        sol = sp.solve(system, unk, dict=True)
        if len(sol) != 1:
            raise ArithmeticError(f"pole series not unique at order {n}")
        sol = {k: sp.expand(v) for k, v in sol[0].items()}
        if any(x in unknown for v in sol.values() for x in v.free_symbols):
            raise ArithmeticError(f"pole series underdetermined at order {n}")
        known.update(sol)
    nn = order + 1  # series are kept to s^(order+1), output to s^order
    series = {v: current(v, nn + 1) for v in dyn}
    if any(c.free_symbols & unknown for v in dyn for c in series[v]):
        raise ArithmeticError("pole series left coefficients undetermined")
    # Integrals measured from the pole: d/ds X = -density.
    env = {r: series[r], P: series[P], Q: series[Q]}
    # sin(pi + u) = -sin u, cos(pi + u) = -cos u
    sin_th, cos_th = ([-c for c in x] for x in _sincos(series[_u], nn))
    out = {"r": series[r][: order + 1], "Theta": series[_u][: order + 1],
           "P_Theta": series[P][: order + 1], "P_R": series[Q][: order + 1]}
    densities = {"z": eqs[z]}
    densities.update({name: quadrature_densities()[sym]
                      for name, sym in zip(STATE_NAMES[5:], STATE[5:])})
    for name, dens in densities.items():
        numd, dend = sp.fraction(sp.together(dens.subs({sp.sin(Theta): sp.Symbol("_S"),
                                                        sp.cos(Theta): sp.Symbol("_C")})))
        env2 = dict(env)
        env2[sp.Symbol("_S")] = sin_th
        env2[sp.Symbol("_C")] = cos_th
        num_s = series_eval(sp.expand(numd), env2, nn)
        const, rpow = sp.S(1) / dend.subs(r, 1), sp.degree(dend, r)
        if rpow == 0:
            dens_s = [sp.expand(const * c) for c in num_s[:order]]
        elif rpow == 1:
            # divide by r (r_0 = 0, r_1 = 1): shift both series by one
            num1, r1 = num_s[1:], series[r][1:]
            dens_s = []
            for k in range(order):
                acc = num1[k] - sum(r1[i] * dens_s[k - i] for i in range(1, k + 1))
                dens_s.append(sp.expand(acc / r1[0]))
            dens_s = [sp.expand(const * c) for c in dens_s]
        else:
            raise TypeError(f"unexpected denominator {dend}")
        # X(s) = -int_0^s density ds
        out[name] = [sp.S(0)] + [sp.expand(-dens_s[k] / (k + 1)) for k in range(order)]
    return out
