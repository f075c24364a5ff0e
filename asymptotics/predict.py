"""Asymptotic predictions as numbers, from the generated functions (no SymPy).

``predict(regime, constraint, cs, r0, dps)`` gives, with the keys of
``ringvesicle solve``, every quantity a regime predicts:

* ``neck`` (r0 -> 0, both constraints): theta_dot0 = -1/r0 + c_s and
  theta_ddot0 = (k_q - c_s)/r0 from the first-order catenoid perturbation
  (measured absolute errors O(r0^2) and O(ln r0): relative O(r0^3) and
  O(r0 ln r0)); force f0 = -4 pi (k_q - c_s), mu or p, energy, ell_p, area,
  volume, total_mean_curvature from the maximum-constriction limit (errors O(r0), up to logarithms).
* ``disc`` (fixed area, r0 -> sqrt 2): rho_D from r0 through O((r0 - sqrt2)^3),
  theta_dot0 = 1/rho_D, then theta_ddot0, mu and the force through O(1) (relative
  errors O(rho_D^3)), the energy through O(rho_D) (``disc_limit.second_order_results``);
  ell_p and z_pole at first order in rho_D.  Two constants of that order are
  quadratures the derivation evaluates to 120 digits (``DISC_DERIVED_DIGITS``).

Also ``neck_profile(constraint, cs, r0, t, dps)``: r, z, Theta and the mean
curvature k at ell = r0 t, catenoid plus first order.

Numbers are mpmath mpf on a private context at ``dps`` digits (the global
precision is never read or changed), or numpy arrays with ``fn=NUMPY``.  Each is right
to ``dps`` digits as an evaluation of its formula: computed from the exact inputs at
more digits until two precisions agree, then rounded (``_settled``); the near-sphere
closed forms, 0/0 at their removable points, are interpolated around them
(``near_sphere``).
"""

from __future__ import annotations

import functools
import math

from . import _generated_asymptotic as gen
from .inputs import InputError, check_inputs, exact_real
from .spectral import Chebyshev, NumpyChebyshev, legendre_series, legendre_series_numpy

REGIMES = ("neck", "disc", "sphere")
# the near-sphere regime is offered for |r0 - 1| below this (its errors are O(eps^2))
SPHERE_MAX_EPS = 0.5


class MPFunctions:
    """The namespace the generated functions use, on a private mpmath context."""

    def __init__(self, dps: int):
        import mpmath  # one namespace needs mpmath, the other numpy: each loads its own

        self.ctx = ctx = mpmath.MPContext()
        ctx.dps = dps
        self.pi = ctx.pi
        for name in ("sqrt", "asinh", "atan", "log", "exp", "sin", "cos", "tanh", "cosh",
                     "asin", "atanh", "sech", "power"):
            setattr(self, name, getattr(ctx, name))

    def q(self, n, d):
        return self.ctx.mpf(n) / d

    def num(self, x):
        """A number at this precision; user inputs keep every digit (``exact_real``)."""
        if type(x).__name__ in ("mpf", "mpc") and getattr(x, "context", None) is self.ctx:
            return x
        if type(x).__name__ == "mpc":
            return self.ctx.mpc(x)
        return exact_real("value", x).at(self.ctx)


class NumpyFunctions:
    """The same namespace on numpy (double precision, arrays)."""

    def __init__(self):
        import numpy as np  # see MPFunctions: each namespace loads its own library

        self.pi = np.pi
        self.sqrt, self.asinh, self.atan, self.log, self.exp = (
            np.sqrt, np.arcsinh, np.arctan, np.log, np.exp)
        self.sin, self.cos, self.tanh, self.cosh = np.sin, np.cos, np.tanh, np.cosh
        self.asin, self.atanh, self.power = np.arcsin, np.arctanh, np.power
        self.sech = lambda x: 1 / np.cosh(x)

    @staticmethod
    def q(n, d):
        return n / d

    @staticmethod
    def num(x):
        return float(x)


def _check(regime, constraint, cs, r0, dps):
    if regime not in REGIMES:
        raise InputError("regime", "'neck', 'disc' or 'sphere'", regime)
    constraint, csf, r0f, dps = check_inputs(constraint, cs, r0, dps, min_r0=0.0)
    if regime == "disc" and constraint != "area":
        raise InputError("constraint", "'area' (the disc limit exists for fixed area only)",
                         constraint)
    if regime == "neck" and not r0f < 1:
        raise InputError("r0", "0 < r0 < 1 for the neck regime (r0 -> 0)", r0)
    if regime == "sphere" and not abs(r0f - 1) < SPHERE_MAX_EPS:
        raise InputError("r0", f"|r0 - 1| < {SPHERE_MAX_EPS} for the near-sphere regime "
                         "(r0 -> 1)", r0)
    if regime == "disc" and not r0f > 1:
        raise InputError("r0", "1 < r0 < sqrt(2) for the disc regime (r0 -> sqrt(2))", r0)
    return constraint, dps


def _mc(constraint, cs, fn):
    f = gen.max_constriction_area if constraint == "area" else gen.max_constriction_volume
    return dict(zip(gen.MC_NAMES, f(cs, fn)))


def _legendre_at_zero(nu, ctx):
    """(P_nu(0), P_nu'(0)) by Gauss's second summation theorem (asymptotics.near_sphere)."""
    rg, rp = ctx.rgamma, ctx.sqrt(ctx.pi)  # 1/Gamma: 0 at the poles (e.g. P_2'(0) = 0)
    return rp * rg((1 - nu) / 2) * rg(1 + nu / 2), \
        rp * nu * (nu + 1) / 2 * rg(1 - nu / 2) * rg((3 + nu) / 2)


# --- exact inputs, settled digits ----------------------------------------------------
# Every formula is evaluated from the exact inputs (``_exact``) at dps + SETTLE_GUARD
# digits and again SETTLE_STEP digits higher; where the two differ beyond dps + 3
# digits, the digits lost are added and both evaluated again (``_settled``); the
# result is rounded to dps.  The extra evaluation costs little (the near-sphere
# coefficients are shared by the first pair).
SETTLE_GUARD, SETTLE_STEP = 20, 10
SETTLE_MAX_EXTRA = 400  # beyond dps + this, what still moves like 10^-w is an exact zero
LOG10_2 = math.log10(2)


def _rational(x):
    """x as a Fraction when it is exactly one (``asymptotics.inputs.exact_real``: ints,
    Fractions, Decimals, numpy numbers, floats by their shortest decimal, decimal and
    rational expressions); else None (irrational expressions, mpf)."""
    try:
        return exact_real("value", x).fraction
    except InputError:
        return None


def _exact(x, fn):
    """The real input x as an mpf of ``fn``'s context, not rounded to its precision but
    carrying the bits that make x - n (n the nearest integer) right to it: each
    operation rounds its exact result, so r0 - 1, c_s - 2, 4 - c_s lose nothing however
    close the input is.  Exact for mpf, int, float, Fraction, Decimal and decimal
    strings; anything else is read by ``MPFunctions.num`` at the precision it needs."""
    ctx = fn.ctx
    raw = getattr(x, "_mpf_", None)
    if raw is not None:
        return ctx.make_mpf(raw)
    from mpmath import libmp

    q = _rational(x)
    if q is not None:
        n = round(q)
        if q == n:
            return ctx.make_mpf(libmp.from_int(n))
        r = abs(q) / abs(q - n)
        extra = max(0, r.numerator.bit_length() - r.denominator.bit_length() + 1)
        return ctx.make_mpf(libmp.mpf_div(libmp.from_int(q.numerator),
                                          libmp.from_int(q.denominator),
                                          ctx.prec + extra + 8, libmp.round_nearest))
    w = ctx.dps + 10
    for _ in range(6):
        v = MPFunctions(w).num(x)
        vctx = v.context
        d = v - vctx.nint(v)
        if d == 0:  # an integer, or an offset below these digits
            w *= 2
            continue
        need = ctx.dps + 10 + int(max(0, vctx.mag(v) - vctx.mag(d)) * LOG10_2)
        if need <= w:
            break
        w = need
    return ctx.make_mpf(v._mpf_)


def _into(ctx, v):
    """An mpf or mpc of another context as one of ``ctx``, unrounded (mixed contexts
    would compute at the left operand's precision)."""
    if hasattr(v, "_mpc_"):
        return ctx.make_mpc(v._mpc_)
    return ctx.make_mpf(v._mpf_)


def _pairs(a, b):
    """The numbers of two evaluations, pairwise (lists elementwise; bools skipped)."""
    if isinstance(a, (list, tuple)):
        for x, y in zip(a, b):
            yield from _pairs(x, y)
    elif not isinstance(a, bool):
        yield a, b


def _digits_lost(lo, hi, w, dps):
    """0 when ``lo`` (w digits) and ``hi`` (more) agree to dps + 3 digits, else the
    digits ``lo`` lost (all of them when one is zero and the other not)."""
    if lo == hi:
        return 0
    if lo == 0 or hi == 0:
        return 2 * w  # no digit right: double the precision
    ctx = hi.context
    rel = abs(ctx.mpf(lo) - hi) / abs(hi)
    if rel <= ctx.mpf(10) ** -(dps + 3):
        return 0
    return max(0, int(ctx.ceil(w + ctx.log10(rel)))) + 1 if rel < 1 else 2 * w


def _rounded(v, dps, noise=None):
    """v rounded to dps digits (lists elementwise, bools kept); with ``noise`` (the
    same value SETTLE_STEP digits less precise), exact zero when v shrank like 10^-w."""
    import mpmath

    if isinstance(v, (list, tuple)):
        return [_rounded(x, dps, None if noise is None else y) for x, y in
                zip(v, v if noise is None else noise)]
    if isinstance(v, bool) or not hasattr(v, "context"):
        return v
    ctx = mpmath.MPContext()
    ctx.dps = dps
    if noise is not None and v != noise and noise != 0 and \
            abs(v) <= abs(noise) * v.context.mpf(10) ** (3 - SETTLE_STEP):
        return ctx.zero
    return ctx.mpc(v) if hasattr(v, "_mpc_") else ctx.mpf(v)


def _settled(evaluate, dps: int) -> dict:
    """``evaluate(w)`` (a dict of numbers at w digits, or lists of them) right to dps
    digits as an evaluation of its formula: see SETTLE_GUARD."""
    w = dps + SETTLE_GUARD
    while True:
        try:
            lo, hi = evaluate(w), evaluate(w + SETTLE_STEP)
        except ZeroDivisionError:  # an input rounded onto a pole at this precision
            if w > dps + SETTLE_MAX_EXTRA:
                raise
            w *= 2
            continue
        lost = max((_digits_lost(a, b, w, dps) for k in hi for a, b in _pairs(lo[k], hi[k])),
                   default=0)
        if lost == 0:
            return {k: _rounded(v, dps) for k, v in hi.items()}
        if dps + SETTLE_GUARD + lost > dps + SETTLE_MAX_EXTRA:
            return {k: _rounded(v, dps, lo[k]) for k, v in hi.items()}
        w = max(w + SETTLE_STEP, dps + SETTLE_GUARD + lost)


# --- the near-sphere coefficients ----------------------------------------------------
# The closed forms are 0/0 at the removable points (sigma = 0 or 2), where the regular
# coefficients (all but A, c0, G, which have poles there) are analytic: within
# REMOVABLE_RADIUS/2 of one they are interpolated from their values on the circle of
# radius REMOVABLE_RADIUS about it (Cauchy's formula, the trapezoidal rule: error
# ~ (REMOVABLE_RADIUS/POLE_DISTANCE)^N with N points, N chosen from the precision),
# farther out evaluated directly (cancelling at most ~4 log10(2/REMOVABLE_RADIUS)
# digits of NEAR_SPHERE_GUARD).  POLE_DISTANCE: no pole of a regular coefficient
# within it of a removable point (the argument principle on the denominator).
REMOVABLE = {"area": (0, 2), "volume": (0, 2, 4)}
REMOVABLE_RADIUS, POLE_DISTANCE = 0.05, 3
NEAR_SPHERE_GUARD, CIRCLE_GUARD = 20, 10
MODEL_STEP = 30  # circles are made at a multiple of this many digits (nearby dps share one)
POLE_MAX_EXTRA = 3000  # A, c0, G closer to their pole than ~10^-(this/2): nan
_IRREGULAR = ("A", "c0", "G")
_MODELS: dict = {}  # (constraint, point, ells key) -> (digits, circle)


def _sigma_minus(constraint, c, m):
    """sigma - m, without cancellation where it vanishes for real c_s (sigma = c_s at
    fixed area, c_s (4 - c_s)/2 <= 2 at fixed volume)."""
    if constraint == "area":
        return c - m
    if m == 2:
        return -(c - 2) ** 2 / 2
    return c * (4 - c) / 2 - m


def _rgamma_near(ctx, m, h):
    """1/Gamma(m + h), m an integer, h small: for m <= 0 by the recurrence, so that
    m + h is never formed (its rounding would lose the digits of h near the zero)."""
    if m >= 1:
        return ctx.rgamma(m + h)
    out = ctx.rgamma(1 + h)
    for i in range(-m + 1):
        out *= h - i
    return out


def _legendre_values(constraint, c, ctx):
    """(sigma, nu, P_nu(0), P_nu'(0)) at c_s = c, each to the working precision near its
    zeros too: nu = 2 sigma/(1 + sqrt(1 + 4 sigma)) and nu - n = (sigma - n (n + 1))/
    (nu + n + 1) for the nearest integer n >= 0 feed 1/Gamma where it vanishes."""
    s = _sigma_minus(constraint, c, 0)
    nu = 2 * s / (1 + ctx.sqrt(1 + 4 * s))  # complex (Re nu = -1/2) when sigma < -1/4
    n = max(0, int(ctx.nint(ctx.re(nu))))
    h = -_sigma_minus(constraint, c, n * (n + 1)) / (nu + n + 1) / 2  # (n - nu)/2
    if n % 2:  # 1/Gamma((1 - nu)/2) = 0 at odd nu
        g0, g1 = _rgamma_near(ctx, (1 - n) // 2, h), ctx.rgamma(1 - nu / 2)
    else:  # 1/Gamma(1 - nu/2) = 0 at even nu >= 2
        g0, g1 = ctx.rgamma((1 - nu) / 2), _rgamma_near(ctx, (2 - n) // 2, h)
    rp = ctx.sqrt(ctx.pi)
    return s, nu, rp * g0 * ctx.rgamma(1 + nu / 2), rp * s / 2 * g1 * ctx.rgamma((3 + nu) / 2)


def _legendre_integral(s, ctx):
    """int_0^{pi/2} P_nu(sin l) dl at sigma = nu (nu + 1) = s (real or complex): P_nu(x) =
    2F1(-nu, nu + 1; 1; (1 - x)/2) term by term, with (-nu)_k (nu + 1)_k =
    prod_{j<k} (j (j + 1) - s) and J_k = int_0^{pi/2} ((1 - sin l)/2)^k dl =
    B_{1/2}(k + 1/2, 1/2): J_0 = pi/2, J_{k+1} = (2k + 1)/(2k + 2) J_k - 2^{-k-1}/(k + 1)
    (the incomplete beta's recurrence), J_k <= 2^-k pi/2; the terms fall like 2^-k once
    k (k + 1) > |s|.  (Agrees with mpmath's quadrature: ``tests/test_asymptotic_digits.py``.)"""
    c, J, total = ctx.one, ctx.pi / 2, ctx.pi / 2
    tail, k = ctx.mpf(2) ** -(ctx.prec + 10), 0
    while k * (k + 1) <= abs(s) + 2 or abs(c) * ctx.ldexp(ctx.pi, -k) > tail:
        c = c * (k * (k + 1) - s) / (k + 1) ** 2
        J = (2 * k + 1) * J / (2 * k + 2) - ctx.ldexp(ctx.one, -k - 1) / (k + 1)
        k += 1
        total += c * J
    return total


def _coefficients(constraint, c, fn, ells=(), quadrature=True, second=False) -> dict:
    """Every coefficient by its closed form at c_s = c (real or complex, at fn's
    precision); with ``quadrature`` also ell_p_slope and the profile at ``ells`` (its
    integrals of P_nu by mpmath's quadrature)."""
    ctx = fn.ctx
    s, nu, P0, dP0 = _legendre_values(constraint, c, ctx)
    f = gen.near_sphere_area if constraint == "area" else gen.near_sphere_volume
    v = dict(zip(gen.SPHERE_NAMES, f(c, P0, dP0, fn)))
    v.update(sigma=s, nu=nu, P_nu_0=P0, dP_nu_0=dP0)
    if not quadrature:
        return v

    def P(t):
        return ctx.legenp(nu, 0, ctx.sin(t))
    # l_p moves by l1 = A int_0^{pi/2} P_nu(sin l) dl + c0 pi/2 + G
    v["ell_p_slope"] = v["A"] * _legendre_integral(s, ctx) + v["c0"] * ctx.pi / 2 + v["G"]
    for i, e in enumerate(ells):  # r1 = cos u + sin U + G sin, z1 = sin u - cos U
        # + G (1 - cos), Theta1 = -(u' + U + G); u = A P_nu(sin l) + c0, U = int_0^l u
        sn, cn = ctx.sin(e), ctx.cos(e)
        u = v["A"] * ctx.legenp(nu, 0, sn) + v["c0"]
        du = v["A"] * cn * ctx.diff(lambda t: ctx.legenp(nu, 0, t), sn)
        U = v["A"] * ctx.quad(P, [0, e]) + v["c0"] * e
        v[f"r1@{i}"] = cn * u + sn * U + v["G"] * sn
        v[f"z1@{i}"] = sn * u - cn * U + v["G"] * (1 - cn)
        v[f"Theta1@{i}"] = -(du + U + v["G"])
    if second:
        v.update(_second_order(constraint, c, fn, v))
    return v


# --- one order further: K2 from the first-order trial (asymptotics.near_sphere) --------
SECOND_KEYS = ("stiffness2", *gen.SPHERE_SECOND_NAMES, "trial_eps1", "trial_eps2")
# Chebyshev nodes on [0, 1] per digit: the first-order fields hold P_nu(sin(pi s/2)),
# singular at s = -1 and 3 only, so the Bernstein ellipse's rho = 3 + sqrt 8 (0.77 digits a
# node; measured ~0.8 at 50 digits: 60 nodes gave 48 digits, 48 gave 38).
SPECTRAL_NODES_PER_DIGIT, SPECTRAL_EXTRA_NODES = 1.0, 12


def _multiplier_of_lagrangian(constraint, lam):
    return lam / 2 if constraint == "area" else -lam / 6  # near_sphere.multiplier_of_lagrangian


def _second_order(constraint, c, fn, v) -> dict:
    """K2 (f0 = K eps + K2 eps^2 + O(eps^3)) as 24 pi times the eps^3 coefficient of the
    Lagrangian at the first-order trial (``near_sphere.trial_lagrangian``: stationarity
    makes it right to O(eps^4)), by Chebyshev quadrature on s = l/l_p; then the second
    order of the multiplier, theta_dot0, theta_ddot0 and h_B (``second_order_results``).
    ``trial_eps1`` and ``trial_eps2``: the trial's eps and eps^2 coefficients minus 0 and
    K/(16 pi), relative to (|K| + 1)/(16 pi) -- checks, zero to the working precision."""
    ctx = fn.ctx
    cheb = Chebyshev(ctx, int(SPECTRAL_NODES_PER_DIGIT * ctx.dps) + SPECTRAL_EXTRA_NODES)
    sig, A, c0, G, l1 = (v[k] for k in ("sigma", "A", "c0", "G", "ell_p_slope"))
    K = v["stiffness"]
    half_pi = ctx.pi / 2
    ls = [half_pi * s for s in cheb.s]
    xs = [ctx.sin(e) for e in ls]
    leg = [legendre_series(ctx, sig, x) for x in xs]
    u = [A * P + c0 for P, _ in leg]
    U = [half_pi * w for w in cheb.antiderivative(u, 0)]  # int_0^l u dl
    T = [s * l1 - (A * ctx.cos(e) * dP + Uj + G)  # s l1 + Theta1, Theta1 = -(u' + U + G)
         for s, e, (_, dP), Uj in zip(cheb.s, ls, leg, U)]
    # Theta1' = -(u'' + u), u'' = A (x P' - sigma P) by Legendre's equation
    dT = [l1 - half_pi * (A * ((1 - sig) * P + x * dP) + c0) for x, (P, dP) in zip(xs, leg)]
    trial = gen.near_sphere_trial_area if constraint == "area" else gen.near_sphere_trial_volume
    R0 = [ctx.cos(e) for e in ls]
    dr = [gen.near_sphere_trial_dr(s, t, l1, fn) for s, t in zip(cheb.s, T)]
    R = [cheb.antiderivative([row[k] for row in dr], 1) for k in (1, 2, 3)]  # r(1) = 0
    dens = [trial(s, t, d, l1, r, a, b, e, c, fn)
            for s, t, d, r, a, b, e in zip(cheb.s, T, dT, R0, *R)]
    E = [cheb.integral([row[4 + k] for row in dens]) for k in range(4)]
    C = [cheb.integral([row[8 + k] for row in dens]) for k in range(4)]
    ring = [-cheb.integral([row[k] for row in dr]) for k in range(3)]  # r_k(0)
    # dK/dc_s: a central difference at twice the digits (step 10^-w: error 10^-2w)
    fine = MPFunctions(2 * ctx.dps)
    h = fine.ctx.mpf(10) ** -ctx.dps
    cf = _into(fine.ctx, c)
    Kp, Km = (_coefficients(constraint, cf + t, fine, quadrature=False)["stiffness"]
              for t in (h, -h))
    dK = _into(ctx, (Kp - Km) / (2 * h))
    return _second_from_integrals(constraint, c, fn, K, dK, v["lambda1"], E, C, ring)


def _second_from_integrals(constraint, c, fn, K, dK, lambda1, E, C, ring) -> dict:
    """The trial Lagrangian's eps-coefficients from the integrals of its densities
    (E: energy, C: constraint, ring: r_k(0)), K2, and the second order; see
    ``_second_order``.  Any numeric namespace."""
    mu0, p0 = (c * (2 - c) / 2, 0) if constraint == "area" else (0, -c * (2 - c))
    lam0 = _multiplier_of_lagrangian(constraint, mu0 if constraint == "area" else p0)
    lam1 = _multiplier_of_lagrangian(constraint, lambda1)
    f1 = K / (8 * fn.pi)
    L1 = E[1] + lam0 * C[1] + lam1 * (C[0] - 1)
    L2 = E[2] + lam0 * C[2] + lam1 * C[1] + f1 * (1 - ring[1])
    L3 = E[3] + lam0 * C[3] + lam1 * C[2] - f1 * ring[2]
    K2 = 24 * fn.pi * L3
    second = gen.near_sphere_second_area if constraint == "area" else \
        gen.near_sphere_second_volume
    out = dict(zip(gen.SPHERE_SECOND_NAMES, second(c, K, dK, K2, fn)))
    scale = (abs(K) + 1) / (16 * fn.pi)  # K = 0 at fixed area c_s = 6, 20, 42
    out.update(stiffness2=K2, trial_eps1=L1 / scale,
               trial_eps2=(L2 - K / (16 * fn.pi)) / scale)
    return out


DOUBLE_NODES = 40  # the double path's Chebyshev nodes (enough for 1e-16: see above)


def near_sphere_second_double(constraint: str, cs) -> dict:
    """The near-sphere second order in double precision (numpy, scipy's Gamma): what
    ``near_sphere(..., second=True)`` gives, ~100 times faster (2-4 ms) and good to
    ~1e-10 relative (K2 ~1e-13) away from the removable points (c_s = 0, 2, 4 at fixed
    volume; there the closed form's 0/0 loses the digits the distance to them has: nan
    within 1e-3).
    Compared with the mpmath path in ``tests/test_near_sphere.py``."""
    import numpy as np
    from scipy import special

    constraint, csx, _r0, _dps = check_inputs(constraint, cs, 1, 15)
    c = float(csx)  # the double path: c_s as the nearest double, by design
    fn = numpy_functions()
    p = min(REMOVABLE[constraint], key=lambda q: abs(c - q))
    if abs(c - p) < 1e-3:
        return dict.fromkeys(("stiffness", "lambda1", "theta_dot0_slope", *SECOND_KEYS),
                             float("nan"))

    def first(cc):
        s = cc if constraint == "area" else cc * (4 - cc) / 2
        nu = (-1 + np.sqrt(complex(1 + 4 * s))) / 2
        rp = np.sqrt(np.pi)
        P0 = (rp * special.rgamma((1 - nu) / 2) * special.rgamma(1 + nu / 2)).real
        dP0 = (rp * s / 2 * special.rgamma(1 - nu / 2) * special.rgamma((3 + nu) / 2)).real
        f = gen.near_sphere_area if constraint == "area" else gen.near_sphere_volume
        return dict(zip(gen.SPHERE_NAMES, f(cc, P0, dP0, fn)))
    v = first(c)
    def central(h):
        return (first(c + h)["stiffness"] - first(c - h)["stiffness"]) / (2 * h)
    h = 1e-3  # one Richardson step: error ~h^4 + 1e-16/h (K's poles, fixed area c_s =
    # 17.28, 39.38: worse next to them, 2e-8 at c_s = 17)
    dK = (4 * central(h / 2) - central(h)) / 3
    cheb = NumpyChebyshev(DOUBLE_NODES)
    sig, A, c0, G, K = (v[k] for k in ("sigma", "A", "c0", "G", "stiffness"))
    ls = np.pi / 2 * cheb.s
    x = np.sin(ls)
    P, dP = legendre_series_numpy(sig, x)
    l1 = A * np.pi / 2 * cheb.integral(P) + c0 * np.pi / 2 + G  # the pole's shift
    u = A * P + c0
    U = np.pi / 2 * cheb.antiderivative(u, 0)
    T = cheb.s * l1 - (A * np.cos(ls) * dP + U + G)
    dT = l1 - np.pi / 2 * (A * ((1 - sig) * P + x * dP) + c0)
    trial = gen.near_sphere_trial_area if constraint == "area" else gen.near_sphere_trial_volume
    R0 = np.cos(ls)
    dr = gen.near_sphere_trial_dr(cheb.s, T, l1, fn)
    R = [cheb.antiderivative(dr[k], 1) for k in (1, 2, 3)]
    dens = trial(cheb.s, T, dT, l1, R0, *R, c, fn)
    E = [cheb.integral(dens[4 + k]) for k in range(4)]
    C = [cheb.integral(np.broadcast_to(dens[8 + k], ls.shape)) for k in range(4)]
    ring = [-cheb.integral(np.broadcast_to(dr[k], ls.shape)) for k in range(3)]
    out = _second_from_integrals(constraint, c, fn, K, dK, v["lambda1"], E, C, ring)
    out.update(stiffness=K, lambda1=v["lambda1"], theta_dot0_slope=v["theta_dot0_slope"])
    return {k: float(val) for k, val in out.items()}


def _regular_keys(n_ells, second=False):
    return (*(k for k in gen.SPHERE_NAMES if k not in _IRREGULAR and k != "sigma"),
            "ell_p_slope", *(SECOND_KEYS if second else ()),
            *(f"{q}@{i}" for i in range(n_ells) for q in ("r1", "z1", "Theta1")))


def _circle_points(digits) -> int:
    """Trapezoidal points (even) for ``digits`` on the circle: (rho/R)^N <= 10^-digits."""
    return 2 * math.ceil((digits + 5) / (2 * math.log10(POLE_DISTANCE / REMOVABLE_RADIUS)))


def _input_key(x):
    q = _rational(x)
    return ("q", q) if q is not None else ("mpf", x._mpf_) if hasattr(x, "_mpf_") \
        else ("repr", repr(x))


def _circle(constraint, p, digits, ells, ells_key, second=False):
    """The regular coefficients on the circle of radius REMOVABLE_RADIUS about the
    removable point p (the lower half by conjugation), for ``_interpolate``."""
    wm = MODEL_STEP * math.ceil(digits / MODEL_STEP)
    key = (constraint, p, ells_key, second)
    have = _MODELS.get(key)
    if have is not None and have[0] >= wm:
        return have[1]
    fn = MPFunctions(wm + CIRCLE_GUARD)
    ctx = fn.ctx
    n = _circle_points(wm)
    rho = ctx.mpf(REMOVABLE_RADIUS)
    omega = [ctx.expjpi(ctx.mpf(2 * k) / n) for k in range(n)]
    keys = _regular_keys(len(ells), second)
    ls = [_exact(e, fn) for e in ells]
    half = [_coefficients(constraint, p + rho * omega[k], fn, ls, second=second)
            for k in range(n // 2 + 1)]
    values = {q: [half[k][q] if k <= n // 2 else ctx.conj(half[n - k][q]) for k in range(n)]
              for q in keys}
    circle = (ctx, rho, omega, values)
    if len(_MODELS) > 32:
        _MODELS.pop(next(iter(_MODELS)))
    _MODELS[key] = (wm, circle)
    return circle


def _interpolate(circle, d) -> dict:
    """The regular coefficients at p + d, |d| < rho: the trapezoidal Cauchy formula
    (1/N) sum_k f(z_k) (1 - (d/rho)^N)/(1 - d/z_k), z_k = rho omega^k."""
    ctx, rho, omega, values = circle
    n = len(omega)
    d = _into(ctx, d)
    t = d / rho
    tn = t**n
    weights = [(1 - tn) / (1 - t / om) / n for om in omega]
    return {q: ctx.re(ctx.fdot(weights, vals)) for q, vals in values.items()}


def _pole_coefficients(constraint, cs, d, dps) -> dict:
    """A, c0, G within REMOVABLE_RADIUS/2 of a removable point, where they have poles
    (simple or double): the closed form at the precision its cancellation needs (the
    denominator vanishes like d^2); nan at the point itself."""
    import mpmath

    if d == 0:
        return dict.fromkeys(_IRREGULAR, mpmath.mpf("nan"))
    ctx = d.context
    lost = 2 * (max(0, int((ctx.mag(REMOVABLE_RADIUS) - ctx.mag(d)) * LOG10_2)) + 1)
    if lost > POLE_MAX_EXTRA:
        return dict.fromkeys(_IRREGULAR, mpmath.mpf("nan"))
    fn = MPFunctions(dps + lost + NEAR_SPHERE_GUARD)
    v = _coefficients(constraint, _exact(cs, fn), fn, quadrature=False)
    return {k: v[k] for k in _IRREGULAR}


def near_sphere(constraint: str, cs, dps: int = 30, ells=(), second=False) -> dict:
    """The near-sphere regime's coefficients at c_s (``asymptotics.near_sphere``): sigma,
    nu, the slopes of theta_dot0, theta_ddot0 and the multiplier, the stiffness K
    (f0 = K eps), the eps^2 coefficient of h_B, A, c0, G, and P_nu(0), P_nu'(0), each
    right to ``dps`` digits.  The closed forms are 0/0 at sigma = 0 or 2 (c_s = 0, 2 and,
    at fixed volume, 4; ``removable``: True at one exactly); near one the coefficients
    are interpolated from a circle around it (Cauchy's formula; see REMOVABLE_RADIUS).
    A, c0, G have poles there (the profile's combinations of them do not): nan at the
    point.  With ``ells``, also the first-order profile there (``r1``, ``z1``,
    ``Theta1``: lists; see ``sphere_profile``).  With ``second``, also the second order
    (``SECOND_KEYS``: K2 = ``stiffness2``, ``lambda2`` of mu or p, ``theta_dot0_eps2``,
    ``theta_ddot0_eps2``, ``energy_eps3`` and the trial's checks; see ``_second_order``:
    0.4-0.8 s at 30 digits, ~15 s near a removable point, whose circle it needs)."""
    w = dps + NEAR_SPHERE_GUARD
    fn = MPFunctions(w)
    ctx = fn.ctx
    c = _exact(cs, fn)
    ls = [_exact(e, fn) for e in ells]
    p = min(REMOVABLE[constraint], key=lambda q: abs(c - q))
    d = c - p
    if abs(d) >= REMOVABLE_RADIUS / 2:
        v = _coefficients(constraint, c, fn, ls, second=second)
    else:
        s, nu, P0, dP0 = _legendre_values(constraint, c, ctx)
        v = dict(sigma=s, nu=nu, P_nu_0=P0, dP_nu_0=dP0)
        v.update(_interpolate(_circle(constraint, p, w, ls,
                                      tuple(_input_key(e) for e in ells), second), d))
        v.update(_pole_coefficients(constraint, cs, d, w))
    ctx_out = MPFunctions(dps).ctx

    def rounded(x, real=True):
        if ctx.isnan(x):
            return ctx_out.nan
        if real or ctx.im(x) == 0:
            return ctx_out.mpf(ctx.re(x))
        return ctx_out.mpc(x)
    out = {k: rounded(v[k]) for k in (*gen.SPHERE_NAMES, "ell_p_slope",
                                      *(SECOND_KEYS if second else ()))}
    for q in ("r1", "z1", "Theta1"):
        out[q] = [rounded(v[f"{q}@{i}"]) for i in range(len(ells))]
    out.update(nu=rounded(v["nu"], real=False), P_nu_0=rounded(v["P_nu_0"]),
               dP_nu_0=rounded(v["dP_nu_0"]), removable=bool(d == 0))
    return out


def sphere_profile(constraint: str, cs, r0, ells, dps: int = 30) -> dict:
    """The near-sphere profile at arclengths ``ells`` (0 <= l < pi/2): r = cos l + eps r1,
    z = sin l + eps z1, Theta = pi/2 + l + eps Theta1 (first order; the integral of P_nu
    in r1 by quadrature)."""
    constraint, dps = _check("sphere", constraint, cs, r0, dps)
    coefficients = _near_sphere_memo(constraint, cs, dps, ells)

    def evaluate(w):
        c = coefficients(w)
        fn = MPFunctions(w)
        e = _exact(r0, fn) - 1
        ls = [_exact(t, fn) for t in ells]
        return {"r": [fn.cos(t) + e * _into(fn.ctx, v) for t, v in zip(ls, c["r1"])],
                "z": [fn.sin(t) + e * _into(fn.ctx, v) for t, v in zip(ls, c["z1"])],
                "Theta": [fn.pi / 2 + t + e * _into(fn.ctx, v)
                          for t, v in zip(ls, c["Theta1"])]}
    return _settled(evaluate, dps)


def _near_sphere_memo(constraint, cs, dps, ells=(), second=False):
    """near_sphere at the precision ``_settled`` asks for: its first pair shares one
    evaluation at dps + SETTLE_GUARD (the assemblies differ, the coefficients need not)."""
    memo = {}

    def coefficients(w):
        wc = dps + SETTLE_GUARD if w <= dps + SETTLE_GUARD + SETTLE_STEP else w
        if wc not in memo:
            memo[wc] = near_sphere(constraint, cs, wc, ells, second)
        return memo[wc]
    return coefficients


def predict(regime: str, constraint: str, cs, r0, dps: int = 30, order: int = 1) -> dict:
    """Asymptotic values of the solve keys at (cs, r0); see the module docstring.  Each is
    right to ``dps`` digits as an evaluation of its formula (``_settled``); what is zero
    in exact arithmetic (the force at r0 = 1, p at fixed area) is exactly zero.
    ``order``: 2 adds, near the sphere, the eps^2 terms of theta_dot0, theta_ddot0, mu or
    p and f0 and the eps^3 term of h_B (``near_sphere(..., second=True)``; z_pole and
    ell_p stay first order); at the neck the r0 ln r0 and r0 terms of f0 and
    theta_ddot0, h_B through r0^2, mu or p and theta_dot0 one order further
    (``_neck_second``; ell_p, a, v, m stay at leading order); ``order`` 3 at the neck adds
    the next order's leading logarithm (f0's r0^2 ln^2 r0 term F2LL, h_B's r0^3 ln^2 r0,
    and through them mu or p, theta_dot0, theta_ddot0): what is left out is then
    O(r0^2 ln r0) relative, the next order's other terms, not derived."""
    constraint, dps = _check(regime, constraint, cs, r0, dps)
    if order not in (1, 2, 3) or (order >= 2 and regime == "disc") or (
            order == 3 and regime == "sphere"):
        raise InputError("order", "1 in the disc regime; 1 or 2 near the sphere; 1, 2 or 3 "
                         "at the neck", order)
    if regime == "neck" and order >= 2:
        return _settled(lambda w: _neck_second(constraint, cs, r0, MPFunctions(w),
                                               leading_log=order == 3), dps)
    if regime == "sphere":
        coefficients = _near_sphere_memo(constraint, cs, dps, second=order == 2)

        def evaluate(w):
            fn = MPFunctions(w)
            ctx = fn.ctx
            c = {k: _into(ctx, v) for k, v in coefficients(w).items()
                 if k in ("theta_dot0_slope", "theta_ddot0_slope", "lambda1", "energy_eps2",
                          "stiffness", "z_pole_slope", "ell_p_slope")}
            csm, e = _exact(cs, fn), _exact(r0, fn) - 1
            lam0 = csm * (2 - csm) / 2 if constraint == "area" else -csm * (2 - csm)
            lam = lam0 + c["lambda1"] * e
            q = dict.fromkeys(("lambda2", "theta_dot0_eps2", "theta_ddot0_eps2",
                               "energy_eps3", "stiffness2"), ctx.zero)
            if order == 2:
                q = {k: _into(ctx, coefficients(w)[k]) for k in q}
            lam += q["lambda2"] * e**2
            return {"theta_dot0": 1 + c["theta_dot0_slope"] * e + q["theta_dot0_eps2"] * e**2,
                    "theta_ddot0": c["theta_ddot0_slope"] * e + q["theta_ddot0_eps2"] * e**2,
                    "mu": lam if constraint == "area" else ctx.zero,
                    "p": lam if constraint == "volume" else ctx.zero,
                    "energy": (1 - csm / 2) ** 2 + c["energy_eps2"] * e**2
                    + q["energy_eps3"] * e**3,
                    "force": c["stiffness"] * e + q["stiffness2"] * e**2,
                    ("area" if constraint == "area" else "volume"): ctx.one,
                    "z_pole": 1 + c["z_pole_slope"] * e,
                    "ell_p": fn.pi / 2 + c["ell_p_slope"] * e,
                    "stiffness": c["stiffness"],
                    **({"stiffness2": q["stiffness2"]} if order == 2 else {})}
        return _settled(evaluate, dps)

    def evaluate(w):
        fn = MPFunctions(w)
        ctx = fn.ctx
        csm, r0m = _exact(cs, fn), _exact(r0, fn)
        four_pi = 4 * fn.pi
        if regime == "neck":
            mc = _mc(constraint, csm, fn)
            return {
                "theta_dot0": -1 / r0m + csm,
                "theta_ddot0": (mc["k_q"] - csm) / r0m,
                "mu": ctx.mpf(mc["mu"]), "p": ctx.mpf(mc["p"]),
                "energy": mc["energy"], "force": four_pi * mc["force_over_4pi"],
                "ell_p": mc["ell_p"], "area": ctx.mpf(mc["area"]),
                "volume": ctx.mpf(mc["volume"]),
                "total_mean_curvature": mc["total_mean_curvature"],
            }
        d = dict(zip(gen.DISC_NAMES, gen.disc(r0m, fn)))
        (rho,) = gen.disc_rho(r0m, csm, fn)
        s = dict(zip(gen.DISC_SECOND_NAMES, gen.disc_second(rho, csm, fn)))
        return {
            "theta_dot0": 1 / rho, "theta_ddot0": s["theta_ddot0"],
            "mu": s["mu"], "p": ctx.zero, "energy": s["energy"],
            "force": four_pi * s["force_over_4pi"], "ell_p": d["ell_p"],
            "area": ctx.one, "z_pole": d["z_far"], "rho_D": rho,
        }
    return _settled(evaluate, dps)


# --- the neck one order further (asymptotics.neck_next) ------------------------------

def _neck_log_constants(sigma, ctx):
    """(a_w, b_w, m_w) of w = (P_nu - 1)/sigma at sigma = nu (nu + 1) (asymptotics.neck_next):
    a_w = 1/(Gamma(2 + nu) Gamma(1 - nu)), b_w = [(sin(pi nu)/pi)(2 gamma + 2 psi(1 + nu))
    - 2 sin^2(pi nu/2)]/sigma, m_w = (a_w - 1)/sigma.  b_w and m_w are 0/0 at sigma = 0
    (gamma + psi(1 + nu) and a_w - 1 cancel log10(1/|sigma|) digits): near it they are
    evaluated with those digits added, at sigma = 0 exactly their limits (1, 0, -1;
    tests/test_neck_next.py checks the approach).  Real for real sigma (nu complex below
    sigma = -1/4)."""
    if sigma == 0:
        return ctx.one, ctx.zero, -ctx.one
    fine = MPFunctions(ctx.dps + 5 + max(0, int(-ctx.mag(sigma) * LOG10_2))).ctx
    s = _into(fine, sigma)
    nu = (fine.sqrt(1 + 4 * fine.mpc(s)) - 1) / 2
    a = fine.rgamma(2 + nu) * fine.rgamma(1 - nu)
    b = (fine.sinpi(nu) / fine.pi * (2 * fine.euler + 2 * fine.digamma(1 + nu))
         - 2 * fine.sinpi(nu / 2) ** 2) / s
    m = (a - 1) / s
    return tuple(_into(ctx, fine.re(v)) for v in (a, b, m))


def _neck_coefficients(constraint, c, fn) -> dict:
    """neck_next.results as numbers at c_s = c (an mpf of fn's context).  The generated
    forms divide by a_w, which vanishes at sigma = 2 with their numerators (no logarithm
    there: the coefficients are regular): near it they are evaluated with the digits
    log10(1/|sigma - 2|) the cancellation costs added, at sigma = 2 exactly as the mean
    of c_s +- 10^-(w/2 + 4) (error ~10^-(w + 8))."""
    ctx = fn.ctx
    second = gen.neck_second_area if constraint == "area" else gen.neck_second_volume
    sigma = second(c, 1, 0, -1, fn)[0]  # sigma does not depend on the constants
    extra = 5 + (max(0, int(-ctx.mag(sigma - 2) * LOG10_2)) if sigma != 2 else 0)
    f = MPFunctions(ctx.dps + extra)
    cf = _into(f.ctx, c)
    sf = second(cf, 1, 0, -1, f)[0]  # a_w, b_w, m_w at the sigma the forms use
    constants = _neck_log_constants(sf, f.ctx)
    if constants[0] == 0:  # a_w = 0: nu an integer >= 1 at these digits
        if abs(sf - 2) < 1:  # nu = 1: regular, the mean of the neighbours
            d = f.ctx.mpf(10) ** -(ctx.dps // 2 + 4)
            sides = [_neck_coefficients(constraint, cf + h, f) for h in (d, -d)]
            return {k: _into(ctx, (sides[0][k] + sides[1][k]) / 2) for k in sides[0]}
        raise InputError("cs", "c_s away from the neck's second-order poles, sigma = n (n + 1) "
                         "with n >= 2 (P_n has no logarithm: fixed area c_s = 6 sqrt2, "
                         "12 sqrt2, ...)", c)
    out = dict(zip(gen.NECK_SECOND_NAMES, second(cf, *constants, f)))
    mc = _mc(constraint, cf, f)
    out.update(F0=mc["force_over_4pi"], h0=mc["energy"], h1=mc["force_over_4pi"] / 2)
    return {k: _into(ctx, v) if hasattr(v, "_mpf_") else ctx.mpf(v) for k, v in out.items()}


def _neck_energy(k, r0, leading_log=False):
    h = k["h0"] + k["h1"] * r0 + (k["h2L"] * k["log_r0"] + k["h2"]) * r0 * r0
    if leading_log:  # h_B = int f0/(8 pi) dr0: F2LL r0^2 ln^2 r0/2 gives (F2LL/6) r0^3 ln^2
        h += k["F2LL"] / 6 * r0**3 * k["log_r0"] ** 2  # r0 (the rest is O(r0^3 ln r0))
    return h


def _neck_second(constraint, cs, r0, fn, leading_log=False) -> dict:
    """The neck through O(r0 ln r0) and O(r0) relative (asymptotics.neck_next): f0 and
    ddotTheta_0 = -f0/(4 pi r0); h_B through r0^2 (``leading_log``: with the next order's
    leading logarithm, f0's F2LL r0^2 ln^2 r0 and h_B's r0^3 ln^2 r0 term, and the
    multiplier and dotTheta_0 through them); mu or p from the scaling relation
    (lambda = (r0/2) f0/(8 pi) - (c_s/2) dh_B/dc_s, 1/3 at fixed volume; dh_B/dc_s a
    central difference at twice the digits, step 10^-w); dotTheta_0 from H = 0 at the ring
    (its small root, without cancellation).  ell_p, a, v, m stay at leading order."""
    ctx = fn.ctx
    csm, r0m = _exact(cs, fn), _exact(r0, fn)
    k = _neck_coefficients(constraint, csm, fn)
    k["log_r0"] = L = ctx.log(r0m)
    f_over_4pi = k["F0"] + (k["F1L"] * L + k["F1"]) * r0m
    if leading_log:
        f_over_4pi += k["F2LL"] * (r0m * L) ** 2
    fine = MPFunctions(2 * ctx.dps)
    h = fine.ctx.mpf(10) ** -ctx.dps
    r0f, cf = _into(fine.ctx, r0m), _into(fine.ctx, csm)
    ends = []
    for step in (h, -h):
        kk = _neck_coefficients(constraint, cf + step, fine)
        kk["log_r0"] = fine.ctx.log(r0f)
        ends.append(_neck_energy(kk, r0f, leading_log))
    dh_dcs = _into(ctx, (ends[0] - ends[1]) / (2 * h))
    lam_l = r0m * f_over_4pi / 2 - csm * dh_dcs  # (r0 f0/(8 pi) - c_s dh_B/dc_s)
    mu = lam_l if constraint == "area" else ctx.zero
    p = -2 * lam_l if constraint == "volume" else ctx.zero
    # H = 0 at the ring: (r0/2) kappa0^2 + (r0 c_s - 1) kappa0 - mu r0 + p r0^2/2 = 0
    # the root that vanishes with qc (the regime's), in the form without cancellation;
    # with no real root (far outside the regime: validity says so) the double root's
    qa, qb, qc = r0m / 2, r0m * csm - 1, -mu * r0m + p * r0m**2 / 2
    disc = qb * qb - 4 * qa * qc
    root = ctx.sqrt(disc) if disc > 0 else ctx.zero
    den = -qb + root if qb < 0 else -qb - root
    kappa0 = 2 * qc / den if den != 0 else -qb / (2 * qa)
    mc = _mc(constraint, csm, fn)
    return {
        "theta_dot0": kappa0 - 1 / r0m + csm,
        "theta_ddot0": -f_over_4pi / r0m,
        "mu": mu, "p": p, "energy": _neck_energy(k, r0m, leading_log),
        "force": 4 * fn.pi * f_over_4pi,
        "ell_p": mc["ell_p"], "area": ctx.mpf(mc["area"]), "volume": ctx.mpf(mc["volume"]),
        "total_mean_curvature": mc["total_mean_curvature"],
    }


def neck_coefficients(constraint: str, cs, dps: int = 30) -> dict:
    """The neck's expansion coefficients at c_s (asymptotics.neck_next): f0/(4 pi) = F0 +
    F1L r0 ln r0 + F1 r0 + F2LL r0^2 ln^2 r0 + O(r0^2 ln r0) (F2LL: the next order's
    leading logarithm, in ``predict`` at order 3), h_B = h0 + h1 r0 + h2L r0^2 ln r0 + h2 r0^2,
    the multiplier's r0 term ``lambda1`` (of mu or p), dotTheta_0's r0 term and sigma.
    Right to ``dps`` digits (``_settled``)."""
    constraint, _cs, _r0, dps = check_inputs(constraint, cs, 0.5, dps)

    def evaluate(w):
        fn = MPFunctions(w)
        return _neck_coefficients(constraint, _exact(cs, fn), fn)
    return _settled(evaluate, dps)


# Above this estimated relative size of the first neglected term an expansion is
# reported as used outside its regime (issue 27: "warns when it exceeds 1e-2"; the
# estimates are the derived next terms in each regime).
OUTSIDE_REGIME = 1e-2
DISC_NEXT_ORDER_KEYS = ("force_over_4pi", "mu", "theta_ddot0", "energy")


def _disc_next_order(cs, r0):
    """(estimated relative size of the first terms the disc's prediction leaves out, what
    it is), from the derived third order (``disc_limit.third_order_results``): the
    prediction as ``predict`` makes it (rho_D from r0 through (r0 - sqrt2)^3, the second
    order) against the same one order further (rho_D through (r0 - sqrt2)^4, the third
    order), the largest relative difference over dotTheta_0 = 1/rho_D, f0, mu, ddotTheta_0
    and h_B.  That holds
    both what the second order leaves out at a given rho_D and what the reversion
    r0 -> rho_D leaves out (the larger part: rho_D's error O(rho_D^4) moves f0 ~ 1/rho_D^2
    by O(rho_D^3) relative).  At 20 digits (the generated forms cancel little here)."""
    fn = MPFunctions(20)
    csm, r0m = _exact(cs, fn), _exact(r0, fn)
    (rho2,) = gen.disc_rho(r0m, csm, fn)
    (rho3,) = gen.disc_rho_third(r0m, csm, fn)
    second = dict(zip(gen.DISC_SECOND_NAMES, gen.disc_second(rho2, csm, fn)))
    third = dict(zip(gen.DISC_SECOND_NAMES, gen.disc_third(rho3, csm, fn)))
    size = max([float(abs(third[k] / second[k] - 1)) if second[k] != 0 else math.inf
                for k in DISC_NEXT_ORDER_KEYS] + [float(abs(rho2 / rho3 - 1))])
    return size, ("the derived third order against the second (dotTheta_0, f0, mu, "
                  "ddotTheta_0, h_B: the largest relative difference)")


def _sphere_next_order(constraint, cs, eps, order):
    """(estimated relative size of the first term the sphere's prediction leaves out, what
    it is).  First order: the derived second-order terms over the first-order ones
    (f0: |K2 eps/K|; theta_ddot0: |(K2 - K) eps/K|; the multiplier and theta_dot0 relative
    to their values), the largest, from the double path (``near_sphere_second_double``).
    Second order: the next terms are not derived; the square of those ratios (a
    geometric estimate: measured 1.1e-3 and 7.7e-4 against estimates 1.5e-3 and 8.2e-4
    for f0 and theta_ddot0 at eps = 1e-2, fixed area c_s = 0.5).  Within 1e-3 of a
    removable point (no double value) the mean of the values at c_s +- 2e-3.  Where K = 0
    (f0 starts at eps^2) the first order has no relative accuracy (inf), the second |eps|."""
    c = float(exact_real("cs", cs))
    d = near_sphere_second_double(constraint, c)
    e = abs(eps)
    if math.isnan(d["stiffness2"]):  # the coefficients are analytic: their mean either side
        sides = [near_sphere_second_double(constraint, c + h) for h in (2e-3, -2e-3)]
        d = {k: (sides[0][k] + sides[1][k]) / 2 for k in d}
    K, K2 = d["stiffness"], d["stiffness2"]
    lam0 = c * (2 - c) / 2 if constraint == "area" else -c * (2 - c)
    lam = abs(lam0 + d["lambda1"] * eps)
    td = abs(1 + d["theta_dot0_slope"] * eps)
    if K == 0:
        return (math.inf, "K = 0: f0 starts at K2 eps^2") if order == 1 else \
            (e, "|eps| (K = 0: f0 = K2 eps^2 + O(eps^3))")
    ratios = [abs(K2 / K) * e, abs((K2 - K) / K) * e,
              abs(d["lambda2"]) * e * e / lam if lam > 0 else 0.0,
              abs(d["theta_dot0_eps2"]) * e * e / td]
    if order == 1:
        return max(ratios), "the derived eps^2 terms over the first order's (the largest)"
    return max(ratios) ** 2, "the square of the eps^2 terms' ratio to the first order's"


def _neck_next_order(constraint, cs, r0, order):
    """(estimated relative size of the first term the neck's prediction leaves out, what it
    is), from derived terms.  First order: the larger of the force's
    |F1L r0 ln r0 + F1 r0|/|F0| and the energy's |h1 r0|/h0 (``neck_coefficients``; the
    multiplier, 0 at leading order for c_s = 0 at fixed area, is left out).  Second
    order: the larger of the next order's leading logarithm, |F2LL| r0^2 ln^2 r0/|F0|
    (``neck_next.third_order_leading_log``), and the square of the first order's ratio --
    the latter where the leading logarithm says too little: near C = 0 (c_s = k_q, where
    F2LL vanishes with F0 but the terms beside it do not) and near the poles of F1
    (sigma = n (n + 1), n >= 2).  Measured, the actual error is 0.8 .. 1.3 times the
    estimate at r0 = 1e-3 and 0.86 .. 1.13 at 1e-5 (six cases, tested).  ln^2 r0 is
    taken at least 1 (towards r0 = 1 the logarithm vanishes, the expansion does not hold),
    and the first order's estimate is at least the second's.  Third order (the leading
    logarithm included): the same over |ln r0|, the order of the r0^2 ln r0 term left out
    (its coefficient is not derived)."""
    k = neck_coefficients(constraint, cs, 15)
    F0, F1L, F1, h0, h1, F2LL = (float(k[n]) for n in ("F0", "F1L", "F1", "h0", "h1", "F2LL"))
    L = math.log(r0)
    force = abs(F1L * r0 * L + F1 * r0) / abs(F0) if F0 != 0 else math.inf
    # ln^2 r0 at least 1: towards r0 = 1 the logarithm vanishes, the terms beside it not
    lead_log = abs(F2LL) * r0 * r0 * max(1.0, L * L) / abs(F0) if F0 != 0 else math.inf
    if order == 1:
        energy = abs(h1 * r0) / abs(h0) if h0 != 0 else math.inf
        return max(force, energy, lead_log), ("the derived next terms over the leading ones "
                                              "(the larger)")
    if order == 2:
        return max(lead_log, force**2), ("the next order's leading logarithm, |F2LL| r0^2 "
                                         "ln^2 r0 / |F0| (derived), or the square of the "
                                         "first order's ratio if larger")
    # order 3 holds the leading logarithm: left out is O(r0^2 ln r0), its coefficient not
    # derived -- estimated as that term over |ln r0| (the actual error is 0.35 .. 1.64
    # times it over r0 = 1e-3 .. 1e-5, six cases; tests/test_neck_next.py)
    per_log = max(1.0, abs(L))
    return max(lead_log, force**2) / per_log, ("the next order's leading logarithm over "
                                               "|ln r0|, |F2LL| r0^2 |ln r0| / |F0| (the "
                                               "order of the terms left out)")


def validity(regime: str, constraint: str, cs, r0, rho_D=None, order: int = 1) -> dict:
    """How far (cs, r0) is inside the regime: the small parameter and the estimated
    relative size of the first neglected term.

    neck: from the derived next order (``_neck_next_order``);
    disc: from the derived third order (``_disc_next_order``), with rho_D = 1/dotTheta_0
    as the small parameter shown.
    ``inside`` is False when the estimate exceeds OUTSIDE_REGIME, with a ``warning``.
    ``rho_D``: the disc prediction's own, when the caller has it (else computed).
    sphere: from the derived second order (``_sphere_next_order``).
    ``order``: of the neck's or the sphere's prediction (``predict``).
    """
    constraint, _dps = _check(regime, constraint, cs, r0, 15)
    r0f = float(r0)
    if regime == "neck":
        name, value = "r0", r0f
        size, what = _neck_next_order(constraint, cs, r0f, order)
    elif regime == "sphere":
        name, value = "eps", r0f - 1
        size, what = _sphere_next_order(constraint, cs, value, order)
    else:
        if rho_D is None:
            rho_D = predict("disc", constraint, cs, r0, 15)["rho_D"]
        name, value = "rho_D", float(rho_D)
        size, what = _disc_next_order(cs, r0)
    out = {"small_parameter": name, "value": value, "next_order": size,
           "next_order_is": what, "inside": size <= OUTSIDE_REGIME}
    if not out["inside"]:
        share = "of the same size as" if math.isinf(size) else f"at {100 * size:.0f}% of"
        out["warning"] = (f"{name} = {value:.3g} is outside the {regime} regime: the first "
                          f"neglected term is estimated {share} the leading one ({what}; "
                          "--compare shows the difference from the numerics)")
    return out


def neck_profile(constraint: str, cs, r0, t, dps: int = 30, fn=None) -> dict:
    """Neck at ell = r0 t: catenoid plus first order (r, z, Theta, k) and the catenoid alone.
    With ``fn`` (e.g. ``numpy_functions()`` for arrays t) at its precision; without, for a
    real t, right to ``dps`` digits (``_settled``)."""
    constraint, dps = _check("neck", constraint, cs, r0, dps)
    if fn is None and (_rational(t) is not None or hasattr(t, "_mpf_")):
        def evaluate(w):
            f = MPFunctions(w)
            return _neck_profile(constraint, _exact(cs, f), _exact(r0, f), _exact(t, f), f)
        return _settled(evaluate, dps)
    fn = MPFunctions(dps) if fn is None else fn
    tm = t if not isinstance(t, (int, float, str)) else fn.num(t)
    return _neck_profile(constraint, fn.num(cs), fn.num(r0), tm, fn)


def _neck_profile(constraint, csm, r0m, tm, fn):
    k_q = _mc(constraint, csm, fn)["k_q"]
    v = dict(zip(gen.NECK_NAMES, gen.neck(tm, k_q - csm, csm, fn)))
    return {
        "r": r0m * (v["R0"] + r0m * v["R1"]), "z": r0m * (v["Z0"] + r0m * v["Z1"]),
        "Theta": v["Theta0"] + r0m * v["Theta1"], "k": v["K1"] + csm,
        "r_catenoid": r0m * v["R0"], "z_catenoid": r0m * v["Z0"],
    }


@functools.cache
def numpy_functions() -> NumpyFunctions:
    """The numpy namespace (made once; numpy is imported only when asked for)."""
    return NumpyFunctions()


def disc_at_rho(rho_D, cs=0, dps: int = 30) -> dict:
    """Disc limit at a given rho_D = 1/dotTheta_0: {quantity: (leading, next, second)}.

    Leading order: mu = 1/(2 rho^2), ddotTheta_0 = -1/(2 rho^2), f0/(4 pi) =
    sqrt2/(2 rho^2), h_B = (2 - sqrt2)/(2 rho); the next order adds the
    1/rho terms (and the O(1) term of h_B) of ``disc_limit.next_order``; the second the
    O(1) terms (h_B's O(rho_D), r0 through O(rho_D^3)) of
    ``disc_limit.second_order_results``.  ``r0``: the ring radius of that rho_D.  Right to
    ``dps`` digits (``_settled``).
    """
    def evaluate(w):
        fn = MPFunctions(w)
        rho, csm = _exact(rho_D, fn), _exact(cs, fn)
        nxt = dict(zip(gen.DISC_NEXT_NAMES, gen.disc_next(rho, csm, fn)))
        sec = dict(zip(gen.DISC_SECOND_NAMES, gen.disc_second(rho, csm, fn)))
        two = fn.sqrt(2)
        lead = {"mu": 1 / (2 * rho**2), "theta_ddot0": -1 / (2 * rho**2),
                "force_over_4pi": two / (2 * rho**2), "energy": (2 - two) / (2 * rho),
                "r0": two}
        nxt["r0"] = two + (2 - 2 * two) * rho
        return {k: (lead[k], nxt[k], sec[k]) for k in lead}
    return {k: tuple(v) for k, v in _settled(evaluate, dps).items()}
