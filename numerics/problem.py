"""The shape problem: its unknowns, boundary data at the equator and at the pole.

Unknowns of the shooting (both precisions use this one definition):

    P0   = P_Theta(0) = r0 * kappa_0         (equator momentum)
    Q0   = P_R(0)     = r0 * ddotTheta_0     = -f0 / (4 pi)
    lam  = mu (fixed area, p = 0)  or  p (fixed volume, mu = 0)
    c_p  = dotTheta at the pole (its curvature; the free pole-series coefficient)
    ell_p = arclength of the pole

Equator (Sec. "Boundary conditions"): r = r0, z = 0, Theta = pi/2.  Pole:
r = 0, Theta = pi, regular (the series of ``_generated_shape``).  H = 0 holds
identically on the pole side; matching the four dynamic variables then
implies H(0) = 0, which ties lam to P0 -- we keep it as a residual check.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

from asymptotics.inputs import (  # noqa: F401  (the problem's inputs, re-exported)
    CONSTRAINTS,
    MAX_DPS,
    MAX_R0_VOLUME,
    MIN_DPS,
    SQRT2,
    ExactReal,
    InputError,
    check_inputs,
    exact_real,
)

from . import _generated_shape as gen

N_STATE = len(gen.STATE_NAMES)
I_R, I_Z, I_TH, I_P, I_Q, I_A, I_V, I_M, I_E = range(N_STATE)
DYNAMIC = (I_R, I_TH, I_P, I_Q)  # matched at interior nodes (z only adds up)
# The head of the shooting unknown vector (then r, Theta, P_Theta, P_R per interior node).
X_P0, X_Q0, X_LAM, X_CP, X_ELL = range(5)
N_HEAD = 5
# Columns of the variational equations' parameter sensitivities (JACOBIAN_VARIABLES).
S_MU, S_P, S_CS = (gen.JACOBIAN_VARIABLES.index(v) for v in ("mu", "p", "c_s"))


def lam_column(constraint: str) -> int:
    """The sensitivity column of the constraint's multiplier: mu (area) or p (volume)."""
    return S_MU if constraint == "area" else S_P


@dataclass(frozen=True)
class Params:
    """(mu, p, c_s) from the constraint's multiplier ``lam``."""

    constraint: str
    cs: object

    def __call__(self, lam, zero):
        if self.constraint == "area":
            return (lam, zero, self.cs)
        return (zero, lam, self.cs)


def equator_state(num, r0, P0, Q0, half_pi):
    z = num(0)
    return [num(r0), z, half_pi, P0, Q0, z, z, z, z]


def equator_hamiltonian(num, r0, P0, Q0, params, half_pi, sin, cos, q):
    y = equator_state(num, r0, P0, Q0, half_pi)
    return gen.hamiltonian(*y, *params, sin, cos, q)[0]


def pole_coefficients(c_p, params, q):
    flat = gen.pole_coefficients(c_p, *params, q)
    n = gen.POLE_ORDER + 1
    return [flat[i * n:(i + 1) * n] for i in range(N_STATE)]


def pole_offset(coefs, digits: float, ell_p: float, dcoefs=None) -> float:
    """Distance s0 from the pole at which the truncated series is good to 10^-digits.

    The tail is estimated as |c_N| s0^N + |c_{N-1}| s0^(N-1) with the last
    two nonzero coefficients of the dynamic components (a geometric tail).
    ``dcoefs`` (``pole_sensitivity_coefficients``): the series of d/dc_p too,
    for a Jacobian built on the series.  On a flat pole (c_p ~ 0: the disc
    limit) every coefficient is ~c_p and the value's tail says nothing, while
    the sensitivity grows like exp(sqrt(mu) s): bounding only the value put
    s0 outside the sensitivity's radius, and the c_p column of the Jacobian
    was wrong by a factor of 4 at rho_D = 0.01.
    """
    N = gen.POLE_ORDER
    s0 = 0.25 * float(ell_p)
    for series in (coefs,) if dcoefs is None else (coefs, dcoefs):
        for comp in (I_R, I_TH, I_P, I_Q):
            for k in (N, N - 1, N - 2):
                c = series[comp][k]
                ck = abs(float(c))
                if ck > 0:
                    s0 = min(s0, _series_radius(digits, c, ck, k))
    return s0


def _series_radius(digits, c, ck, k):
    """(10^-digits / |c|)^(1/k), the distance at which the term c s^k is 10^-digits: in
    double precision where 10^-digits / |c| is a normal double, else in logarithms --
    past 10^-308 the double underflowed (0.0 at 330 digits: the pole segment then
    started on the pole, r = 0, and the digit check of a dps-300 solve failed)."""
    ratio = 10.0 ** (-digits) / ck
    if ratio >= sys.float_info.min and math.isfinite(ratio):
        return ratio ** (1.0 / k)
    # |c| in logarithms: an mpf in its own context (its value may lie outside the
    # doubles' range; mpmath's global context is not read), else exactly
    log_c = float(c.context.log10(abs(c))) if hasattr(c, "context") else math.log10(abs(c))
    return 10.0 ** ((-digits - log_c) / k)


def pole_coefficient_derivatives(c_p, params, wrt: int = 0, ctx=None):
    """d(pole-series coefficients)/d(c_p, mu, p or c_s) by a complex step (the
    coefficients are polynomials: exact to rounding), in double precision, or at the
    precision of the mpmath context ``ctx`` (a step of 2^-(2 prec): its error, of
    relative size step^2, is far below the working precision).

    ``wrt``: 0 for c_p, 1, 2, 3 for mu, p, c_s.  Evaluate with ``pole_state(...,
    pi=0)`` for the derivative of the start state.
    """
    if ctx is not None:
        h = ctx.ldexp(ctx.one, -2 * ctx.prec)
        args = [ctx.mpf(c_p)] + [ctx.mpf(v) for v in params]
        args[wrt] = ctx.mpc(args[wrt], h)
        coefs = pole_coefficients(args[0], tuple(args[1:]), lambda n, d: ctx.mpf(n) / d)
        return [[ctx.mpc(c).imag / h for c in comp] for comp in coefs]
    h = 1e-30
    args = [float(c_p)] + [float(v) for v in params]
    args[wrt] = complex(args[wrt], h)
    coefs = pole_coefficients(args[0], tuple(args[1:]), lambda n, d: n / d)
    return [[complex(c).imag / h for c in comp] for comp in coefs]


def pole_sensitivity_coefficients(c_p, params):
    """Series coefficients of d(pole state)/d c_p (for ``pole_offset``)."""
    return pole_coefficient_derivatives(c_p, params, 0)


def pole_state(coefs, s0, pi):
    """State at ell = ell_p - s0 from the pole series (integrals relative to the pole)."""
    out = []
    for i, c in enumerate(coefs):
        acc = c[-1]
        for x in reversed(c[:-1]):
            acc = acc * s0 + x
        out.append(acc + pi if i == I_TH else acc)
    return out


def sphere_unknowns(constraint, cs):
    """Exact unknowns of the sphere r0 = 1 (Eq. sphericalsol): the start of every branch."""
    kappa = 2.0 - cs
    lam = cs * (1.0 - cs / 2.0) if constraint == "area" else cs * (cs - 2.0)
    return {"P0": kappa, "Q0": 0.0, "lam": lam, "c_p": 1.0, "ell_p": math.pi / 2}
