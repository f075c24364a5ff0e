"""Asymptotic predictions as numbers, from the generated functions (no SymPy).

``predict(regime, constraint, cs, r0, dps)`` gives, with the keys of
``ringvesicle solve``, every quantity a regime predicts:

* ``neck`` (r0 -> 0, both constraints): theta_dot0 = -1/r0 + c_s and
  theta_ddot0 = (k_q - c_s)/r0 from the first-order catenoid perturbation
  (measured absolute errors O(r0^2) and O(ln r0): relative O(r0^3) and
  O(r0 ln r0)); force f0 = -4 pi (k_q - c_s), mu or p, energy, ell_p, area,
  volume, total_mean_curvature from the maximum-constriction limit (errors O(r0), up to logarithms).
* ``disc`` (fixed area, r0 -> sqrt 2): rho_D from r0 at first order, then the
  leading order theta_dot0 = 1/rho_D, theta_ddot0 = -1/(2 rho_D^2), mu,
  force, energy; ell_p and z_pole at first order in rho_D.

Also ``neck_profile(constraint, cs, r0, t, dps)``: r, z, Theta and the mean
curvature k at ell = r0 t, catenoid plus first order.

Numbers are mpmath mpf on a private context at ``dps`` digits (the global
precision is never read or changed), or numpy arrays with ``fn=NUMPY``.
"""

from __future__ import annotations

import functools
import math

from . import _generated_asymptotic as gen
from .inputs import InputError, check_inputs, exact_real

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


REMOVABLE_RADIUS, REMOVABLE_POINTS = 0.05, 48


def near_sphere(constraint: str, cs, dps: int = 30, ells=()) -> dict:
    """The near-sphere regime's coefficients at c_s (``asymptotics.near_sphere``): sigma,
    nu, the slopes of theta_dot0, theta_ddot0 and the multiplier, the stiffness K
    (f0 = K eps), the eps^2 coefficient of h_B, and P_nu(0), P_nu'(0).  Where the closed
    form is 0/0 (sigma = 0 or 2: c_s = 0, 2 and, at fixed volume, 4) its value is the
    mean of the function on a small circle around c_s (Cauchy's formula, ``removable``:
    True).  With ``ells``, also the first-order profile there (``r1``, ``z1``, ``Theta1``:
    lists; see ``sphere_profile``)."""
    fn = MPFunctions(dps + 10)
    ctx = fn.ctx
    f = gen.near_sphere_area if constraint == "area" else gen.near_sphere_volume
    names = gen.SPHERE_NAMES

    def legendre(c):
        s = c if constraint == "area" else c * (4 - c) / 2
        nu = (-1 + ctx.sqrt(1 + 4 * s)) / 2  # complex (Re nu = -1/2) when sigma < -1/4
        return (nu, *_legendre_at_zero(nu, ctx))

    def coefficients(c):
        nu, P0, dP0 = legendre(c)
        v = dict(zip(names, f(c, P0, dP0, fn)))
        # l_p moves by l1 = A int_0^{pi/2} P_nu(sin l) dl + c0 pi/2 + G; that integral is
        # evaluated by quadrature (no closed form derived)
        integral = ctx.quad(lambda t: ctx.legenp(nu, 0, ctx.sin(t)), [0, ctx.pi / 2])
        v["ell_p_slope"] = v["A"] * integral + v["c0"] * ctx.pi / 2 + v["G"]
        for i, e in enumerate(ells):  # r1 = cos u + sin U + G sin, z1 = sin u - cos U
            # + G (1 - cos), Theta1 = -(u' + U + G); u = A P_nu(sin l) + c0, U = int_0^l u
            sn, cn = ctx.sin(e), ctx.cos(e)
            u = v["A"] * ctx.legenp(nu, 0, sn) + v["c0"]
            du = v["A"] * cn * ctx.diff(lambda t: ctx.legenp(nu, 0, t), sn)
            U = v["A"] * ctx.quad(lambda t: ctx.legenp(nu, 0, ctx.sin(t)), [0, e]) \
                + v["c0"] * e
            v[f"r1@{i}"] = cn * u + sn * U + v["G"] * sn
            v[f"z1@{i}"] = sn * u - cn * U + v["G"] * (1 - cn)
            v[f"Theta1@{i}"] = -(du + U + v["G"])
        return [v[k] for k in keys]

    ells = [fn.num(e) for e in ells]
    keys = (*names, "ell_p_slope",
            *(f"{q}@{i}" for i in range(len(ells)) for q in ("r1", "z1", "Theta1")))

    csm = fn.num(cs)
    sig = csm if constraint == "area" else csm * (4 - csm) / 2
    removable = sig == 0 or sig == 2
    if removable:  # Cauchy: the mean over a circle around c_s (the functions are analytic
        # in c_s there: P_nu(0), P_nu'(0) are entire in nu (nu + 1)); the error falls like
        # (REMOVABLE_RADIUS / distance to the nearest pole)^REMOVABLE_POINTS
        ring = [coefficients(csm + REMOVABLE_RADIUS * ctx.expjpi(2 * ctx.mpf(j) / REMOVABLE_POINTS))
                for j in range(REMOVABLE_POINTS)]
        vals = [ctx.fsum(r[i] for r in ring) / REMOVABLE_POINTS for i in range(len(keys))]
    else:
        vals = coefficients(csm)
    vals = [ctx.re(v) for v in vals]
    nu, P0, dP0 = legendre(csm)
    out = dict(zip(keys, vals))
    for q in ("r1", "z1", "Theta1"):
        out[q] = [out.pop(f"{q}@{i}") for i in range(len(ells))]
    out.update(nu=nu, P_nu_0=P0, dP_nu_0=dP0, removable=removable)
    ctx_out = MPFunctions(dps).ctx

    def rounded(v):
        if isinstance(v, list):
            return [rounded(t) for t in v]
        return ctx_out.mpf(ctx.re(v)) if not isinstance(v, bool) and ctx.im(v) == 0 else v
    return {k: rounded(v) for k, v in out.items()}


def sphere_profile(constraint: str, cs, r0, ells, dps: int = 30) -> dict:
    """The near-sphere profile at arclengths ``ells`` (0 <= l < pi/2): r = cos l + eps r1,
    z = sin l + eps z1, Theta = pi/2 + l + eps Theta1 (first order; the integral of P_nu
    in r1 by quadrature)."""
    constraint, dps = _check("sphere", constraint, cs, r0, dps)
    c = near_sphere(constraint, cs, dps, ells)
    fn = MPFunctions(dps)
    e = fn.num(r0) - 1
    ls = [fn.num(t) for t in ells]
    return {"r": [fn.cos(t) + e * v for t, v in zip(ls, c["r1"])],
            "z": [fn.sin(t) + e * v for t, v in zip(ls, c["z1"])],
            "Theta": [fn.pi / 2 + t + e * v for t, v in zip(ls, c["Theta1"])]}


def predict(regime: str, constraint: str, cs, r0, dps: int = 30) -> dict:
    """Asymptotic values of the solve keys at (cs, r0); see the module docstring."""
    constraint, dps = _check(regime, constraint, cs, r0, dps)
    fn = MPFunctions(dps)
    csm, r0m = fn.num(cs), fn.num(r0)
    four_pi = 4 * fn.pi
    if regime == "sphere":
        c = near_sphere(constraint, cs, dps)
        e = r0m - 1
        lam0 = csm * (2 - csm) / 2 if constraint == "area" else -csm * (2 - csm)
        lam = lam0 + c["lambda1"] * e
        return {"theta_dot0": 1 + c["theta_dot0_slope"] * e,
                "theta_ddot0": c["theta_ddot0_slope"] * e,
                "mu": lam if constraint == "area" else fn.num(0),
                "p": lam if constraint == "volume" else fn.num(0),
                "energy": (1 - csm / 2) ** 2 + c["energy_eps2"] * e**2,
                "force": c["stiffness"] * e,
                ("area" if constraint == "area" else "volume"): fn.num(1),
                "z_pole": 1 + c["z_pole_slope"] * e,
                "ell_p": fn.pi / 2 + c["ell_p_slope"] * e,
                "stiffness": c["stiffness"]}
    if regime == "neck":
        mc = _mc(constraint, csm, fn)
        k_q = mc["k_q"]
        out = {
            "theta_dot0": -1 / r0m + csm,
            "theta_ddot0": (k_q - csm) / r0m,
            "mu": fn.num(mc["mu"]), "p": fn.num(mc["p"]),
            "energy": mc["energy"], "force": four_pi * mc["force_over_4pi"],
            "ell_p": mc["ell_p"], "area": fn.num(mc["area"]), "volume": fn.num(mc["volume"]),
            "total_mean_curvature": mc["total_mean_curvature"],
        }
    else:
        d = dict(zip(gen.DISC_NAMES, gen.disc(r0m, fn)))
        out = {
            "theta_dot0": d["theta_dot0"], "theta_ddot0": d["theta_ddot0"],
            "mu": d["mu"], "p": fn.num(0), "energy": d["energy"],
            "force": four_pi * d["force_over_4pi"], "ell_p": d["ell_p"],
            "area": fn.num(1), "z_pole": d["z_far"], "rho_D": d["rho_D"],
        }
    return out


# Above this estimated relative size of the first neglected term an expansion is
# reported as used outside its regime.
OUTSIDE_REGIME = 0.1


def validity(regime: str, constraint: str, cs, r0, rho_D=None) -> dict:
    """How far (cs, r0) is inside the regime: the small parameter and the estimated
    relative size of the first neglected term.

    neck: r0 |ln r0| (the force and r0 ddotTheta_0 converge like r0 ln r0, the other
    quantities like r0: fitted slopes of ``tests/test_asymptotics_vs_numerics.py``);
    disc: rho_D = 1/dotTheta_0 (relative errors at leading order fall like rho_D).
    ``inside`` is False when the estimate exceeds OUTSIDE_REGIME, with a ``warning``.
    ``rho_D``: the disc prediction's own, when the caller has it (else computed).
    """
    constraint, _dps = _check(regime, constraint, cs, r0, 15)
    r0f = float(r0)
    if regime == "neck":
        name, value = "r0", r0f
        size = r0f * max(1.0, abs(math.log(r0f)))
        what = "r0 |ln r0|"
    elif regime == "sphere":  # first order: relative errors O(eps) (fitted slopes 2 absolute)
        name, value = "eps", r0f - 1
        size, what = abs(value), "|eps| = |r0 - 1|"
    else:
        if rho_D is None:
            rho_D = predict("disc", constraint, cs, r0, 15)["rho_D"]
        name, value = "rho_D", float(rho_D)
        size, what = value, "rho_D"
    out = {"small_parameter": name, "value": value, "next_order": size,
           "next_order_is": what, "inside": size <= OUTSIDE_REGIME}
    if not out["inside"]:
        out["warning"] = (f"{name} = {value:.3g} is outside the {regime} regime: the first "
                          f"neglected term is estimated at {100 * size:.0f}% ({what}) of the "
                          "leading one (--compare shows the difference from the numerics)")
    return out


def neck_profile(constraint: str, cs, r0, t, dps: int = 30, fn=None) -> dict:
    """Neck at ell = r0 t: catenoid plus first order (r, z, Theta, k) and the catenoid alone."""
    constraint, dps = _check("neck", constraint, cs, r0, dps)
    fn = MPFunctions(dps) if fn is None else fn
    csm, r0m = fn.num(cs), fn.num(r0)
    tm = t if not isinstance(t, (int, float, str)) else fn.num(t)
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
    """Disc limit at a given rho_D = 1/dotTheta_0: {quantity: (leading, through next order)}.

    Leading order: mu = 1/(2 rho^2), ddotTheta_0 = -1/(2 rho^2), f0/(4 pi) =
    sqrt2/(2 rho^2), h_B = (2 - sqrt2)/(2 rho); the next order adds the
    1/rho terms (and the O(1) term of h_B) of ``disc_limit.next_order``.
    """
    fn = MPFunctions(dps)
    rho, csm = fn.num(rho_D), fn.num(cs)
    nxt = dict(zip(gen.DISC_NEXT_NAMES, gen.disc_next(rho, csm, fn)))
    two = fn.sqrt(2)
    lead = {"mu": 1 / (2 * rho**2), "theta_ddot0": -1 / (2 * rho**2),
            "force_over_4pi": two / (2 * rho**2), "energy": (2 - two) / (2 * rho)}
    return {k: (lead[k], nxt[k]) for k in lead}
