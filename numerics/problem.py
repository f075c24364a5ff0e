"""The shape problem: inputs, boundary data at the equator and at the pole.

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
from dataclasses import dataclass

from . import _generated_shape as gen

CONSTRAINTS = ("area", "volume")
SQRT2 = math.sqrt(2.0)
MIN_DPS, MAX_DPS = 15, 1000
MAX_R0_VOLUME = 3.0  # fixed volume: beyond self-contact (r0 ~ 1.66) the profile self-intersects
N_STATE = len(gen.STATE_NAMES)
I_R, I_Z, I_TH, I_P, I_Q, I_A, I_V, I_M, I_E = range(N_STATE)
DYNAMIC = (I_R, I_TH, I_P, I_Q)  # matched at interior nodes (z only adds up)


class InputError(ValueError):
    """Bad input to a public entry point; the message names the argument."""

    def __init__(self, argument: str, expected: str, got):
        self.argument = argument
        self.expected = expected
        self.got = got
        super().__init__(f"{argument}: expected {expected}, got {got!r}")

    def cli_line(self, command: str) -> str:
        """The one line the command line prints for this error."""
        return (f"ringvesicle {command}: error: argument --{self.argument}: expected "
                f"{self.expected}, got {self.got!r}\n")


def _finite_real(name, value):
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(name, "a real number", value) from None
    if isinstance(value, bool) or not math.isfinite(x):
        raise InputError(name, "a finite real number", value)
    return x


def check_inputs(constraint, cs, r0, dps):
    """Validate the public inputs; returns them normalised (strings kept for r0, cs)."""
    if constraint not in CONSTRAINTS:
        raise InputError("constraint", "'area' or 'volume'", constraint)
    csf = _finite_real("cs", cs)
    r0f = _finite_real("r0", r0)
    if r0f <= 0:
        raise InputError("r0", "r0 > 0", r0)
    if constraint == "area" and r0f >= SQRT2:
        raise InputError("r0", "r0 < sqrt(2) for fixed area (the disc limit)", r0)
    if constraint == "volume" and r0f > MAX_R0_VOLUME:
        raise InputError("r0", "r0 <= 3 for fixed volume (self-contact is near 1.66)", r0)
    if isinstance(dps, bool) or not isinstance(dps, int):
        raise InputError("dps", f"an integer in [{MIN_DPS}, {MAX_DPS}]", dps)
    if not MIN_DPS <= dps <= MAX_DPS:
        raise InputError("dps", f"an integer in [{MIN_DPS}, {MAX_DPS}]", dps)
    if abs(csf) > 50:
        raise InputError("cs", "|cs| <= 50", cs)
    return constraint, csf, r0f, dps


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
                ck = abs(float(series[comp][k]))
                if ck > 0:
                    s0 = min(s0, (10.0 ** (-digits) / ck) ** (1.0 / k))
    return s0


def pole_coefficient_derivatives(c_p, params, wrt: int = 0):
    """d(pole-series coefficients)/d(c_p, mu, p or c_s) in double precision, by a
    complex step (the coefficients are polynomials: exact to rounding).

    ``wrt``: 0 for c_p, 1, 2, 3 for mu, p, c_s.  Evaluate with ``pole_state(...,
    pi=0)`` for the derivative of the start state.
    """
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
