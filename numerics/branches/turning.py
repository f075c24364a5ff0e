"""Turning points of the fold curves -- branch points and cusps -- at the working precision.

``fold_curves`` follows the folds in c_s in double precision and locates the turns of
c_s along them as vertices of parabolas (c_s to 7-9 digits, r0 at a branch point to 4-5).
Here each turn is the solution of its own minimally extended system (Govaerts,
*Numerical Methods for Bifurcations of Dynamical Equilibria*, SIAM 2000, sec. 4.3; the
same defining functions as AUTO-07p's and BifurcationKit's codimension-two points), in
z = (x, r0, c_s), n + 2 equations:

* F = 0 and g = 0 (the fold: g is the bordered test function of ``fold_curves``; with
  fixed bordering vectors b, c, [[F_x, b], [c^T, 0]] (v, g) = (0, 1) and the
  transposed system gives w);
* a **branch point** (the fold curve's tangent has no c_s component while r0 moves):
  phi = w^T F_r0 = 0 -- projecting the tangent equation F_x dx + F_r0 dr0 + F_cs dcs = 0
  on w gives phi dr0 + (w^T F_cs) dcs = 0, so dcs = 0 with dr0 != 0 is phi = 0;
* a **cusp** (the tangent is (v, 0, 0): both parameters stationary): g_x v = 0, i.e. the
  fold's quadratic coefficient kappa = w^T F_xx[v, v] = 0.

Residuals at the working precision wp = dps + guard digits: F, F_x, F_r0 and F_cs from
one pass of the tangent-linear Taylor recurrences (``MPBackend.integrate_variational``:
exact to wp, docs/working_precision_jacobian.md), the bordered solves in mpmath; kappa's
F_xx[v, v] is the central difference of two exact Jacobians along v at 3 wp / 2 + 5
digits with the step 10^-(wp/2 + 2) (truncation ~10^-(wp+4), rounding ~10^-(wp+3)).
The corrections are a chord: the Jacobian of the extended system in double precision
(central differences of the same residuals in double), refreshed once if the chord
gains too slowly; the residual is divided by a power of two before it becomes a
double (as in ``newton``).

Digits: the iteration's last correction says how far it converged; the claim is what
the refinements at dps and dps + 10 agree to (``refine_turning_points``), capped at dps.
"""

from __future__ import annotations

import math
import time

import mpmath
import numpy as np

from .. import backends as bk
from .. import linear
from .. import newton as nt
from .. import shooting as sh
from .. import solver as sv
from ..taylor import TaylorIntegrator

KINDS = ("branch point", "cusp")


class TurningPointError(ArithmeticError):
    """The extended system of a turning point did not converge."""


class _Extended:
    """The residual of a turning point's extended system at one precision.

    ``ctx`` None: double precision (FloatBackend); else an mpmath context."""

    def __init__(self, constraint, kind, layout, n, b_vec, c_vec, ctx=None):
        self.constraint, self.kind, self.layout, self.n = constraint, kind, layout, n
        self.ctx = ctx
        if ctx is None:
            self.backend = bk.FloatBackend()
            self.b_vec, self.c_vec = np.asarray(b_vec, float), np.asarray(c_vec, float)
        else:
            self.backend = bk.MPBackend(ctx, TaylorIntegrator(ctx))
            self.b_vec = np.array([ctx.mpf(float(t)) for t in b_vec], dtype=object)
            self.c_vec = np.array([ctx.mpf(float(t)) for t in c_vec], dtype=object)

    def _linearise(self, backend, z):
        n = self.n
        system = sh.ShootingSystem(backend, self.constraint, z[n + 1], z[n], self.layout)
        ev, J, extra = system.linearise(list(z[:n]), extra=("r0", "cs"))
        Jx = linear.dense(J) if self.ctx is None else J
        return ev, Jx, extra

    def _solve(self, M, rhs):
        if self.ctx is None:
            return np.linalg.solve(M, rhs)
        ctx = self.ctx
        return np.array(list(ctx.lu_solve(ctx.matrix(M.tolist()), ctx.matrix(list(rhs)))),
                        dtype=object)

    def residual(self, z) -> list:
        """(F, g, phi or kappa) at z = (x, r0, c_s), n + 2 numbers."""
        n = self.n
        ev, Jx, extra = self._linearise(self.backend, z)
        zero, one = (0.0, 1.0) if self.ctx is None else (self.ctx.zero, self.ctx.one)
        M = np.empty((n + 1, n + 1), dtype=float if self.ctx is None else object)
        M[:n, :n], M[:n, n], M[n, :n], M[n, n] = Jx, self.b_vec, self.c_vec, zero
        e = np.array([zero] * n + [one], dtype=M.dtype)
        sol, solT = self._solve(M, e), self._solve(M.T.copy(), e)
        v, g, w = sol[:n], sol[n], solT[:n]
        out = list(ev.residual) + [g]
        if self.kind == "branch point":
            out.append(np.dot(w, extra["r0"]))
        else:
            out.append(np.dot(w, self._fxx(z, v)))
        return out

    def _fxx(self, z, v):
        """F_xx[v, v] at z (``ShootingSystem.second_derivative``: the central difference of
        F_x v along v, at 3 wp / 2 + 5 digits at the working precision)."""
        n = self.n
        system = sh.ShootingSystem(self.backend, self.constraint, z[n + 1], z[n], self.layout)
        return system.second_derivative(list(z[:n]), v, v)


def _double_jacobian(ext: _Extended, z) -> np.ndarray:
    """d(residual)/dz of the double-precision extended system, central differences."""
    cols = []
    for i in range(len(z)):
        h = (1e-4 if ext.kind == "cusp" else 1e-6) * max(1.0, abs(z[i]))
        zp, zm = z.copy(), z.copy()
        zp[i] += h
        zm[i] -= h
        cols.append((np.array(ext.residual(zp)) - np.array(ext.residual(zm))) / (2 * h))
    return np.column_stack(cols)


def _bordering(constraint, layout, z, n):
    system = sh.ShootingSystem(bk.FloatBackend(), constraint, float(z[n + 1]), float(z[n]),
                               layout)
    Jx = linear.dense(system.linearise(list(z[:n]))[1])
    u, _s, vt = np.linalg.svd(Jx)
    return u[:, -1], vt[-1]


def _relative(dz, z) -> float:
    return max(abs(float(a)) / max(1.0, abs(float(b))) for a, b in zip(dz, z))


def locate_double(constraint, kind, seed, max_iter=12):
    """Newton (differenced Jacobian) on the double-precision extended system from a
    ``fold_curves.FoldPoint`` near the turn: (z, b, c, residual, Jacobian)."""
    if kind not in KINDS:
        raise ValueError(f"kind: expected one of {KINDS}, got {kind!r}")
    n = len(seed.x)
    z = np.array(list(seed.x) + [seed.r0, seed.cs], dtype=float)
    b_vec, c_vec = _bordering(constraint, seed.layout, z, n)
    ext = _Extended(constraint, kind, seed.layout, n, b_vec, c_vec)
    res = math.inf
    for _ in range(max_iter):
        G = np.array(ext.residual(z))
        res = float(np.max(np.abs(G)))
        D = _double_jacobian(ext, z)
        dz = np.linalg.solve(D, -G)
        z = z + dz
        if _relative(dz, z) < 1e-11:
            G = np.array(ext.residual(z))
            return z, b_vec, c_vec, float(np.max(np.abs(G))), _double_jacobian(ext, z)
    raise TurningPointError(f"the {kind} near c_s = {seed.cs:.8g}, r0 = {seed.r0:.6g} did "
                            f"not converge in double precision (residual {res:.2g})")


def refine(constraint, kind, seed, dps, max_iter=40, progress=None) -> dict:
    """One turning point at dps digits (wp = dps + guard digits), from a double seed
    (``fold_curves.FoldPoint`` near it).  Returns the turn's c_s and r0 as mpf, the
    residual of the extended system, the last relative correction and its digits."""
    t0 = time.perf_counter()
    z, b_vec, c_vec, res_double, D = locate_double(constraint, kind, seed)
    n = len(seed.x)
    wp = dps + sv.guard_digits(constraint, float(z[n]))
    ctx, _system = sv.mp_system(constraint, float(z[n + 1]), float(z[n]), list(z[:n]),
                                seed.layout.nodes, wp)
    layout = _system.layout  # the seed's nodes, the pole offset chosen for wp
    ext = _Extended(constraint, kind, layout, n, b_vec, c_vec, ctx)
    lu = linear.Factor(D)
    zm = np.array([ctx.mpf(t) for t in z], dtype=object)
    tol = 10.0 ** -(dps + 2)
    last, change, it, refreshed = None, math.inf, 0, False
    for it in range(1, max_iter + 1):  # noqa: B007 (it is reported)
        G = ext.residual(zm)
        rhs, scale = nt._double_rhs(ext.backend, G)
        dz = [ctx.mpf(float(t)) * scale for t in lu.solve(rhs)]
        zm = zm + np.array(dz, dtype=object)
        change = _relative(dz, zm)
        if progress:
            progress(f"{kind}: pass {it}, relative correction {change:.1e}")
        if change < tol or change == 0:
            break
        if last is not None and change > 0.3 * last:
            if refreshed:
                raise TurningPointError(f"the chord of the {kind} stalls at a correction "
                                        f"of {change:.1e} (pass {it})")
            # the chord gains too slowly: its matrix again, at the current point
            lu = linear.Factor(_double_jacobian(_Extended(constraint, kind, seed.layout, n,
                                                      b_vec, c_vec),
                                            np.array([float(t) for t in zm])))
            refreshed = True
        last = change
    else:
        raise TurningPointError(f"the {kind} did not converge at dps {dps} in {max_iter} "
                                f"passes (last correction {change:.1e})")
    G = ext.residual(zm)
    residual = max(abs(t) for t in G)
    digits = float(dps) if change == 0 else min(float(dps), -math.log10(change))
    return {"kind": kind, "cs": zm[n + 1], "r0": zm[n], "z": zm, "layout": layout,
            "dps": dps, "wp": wp,
            "residual": residual, "last_correction": change,
            "converged_digits": round(digits, 1), "passes": it,
            "double_residual": res_double, "seconds": round(time.perf_counter() - t0, 2)}


def agreement_digits(a, b, cap) -> float:
    """Digits to which two refinements agree (relative, capped)."""
    d = abs(a - b)
    if d == 0:
        return float(cap)
    return round(min(float(cap), float(-mpmath.log10(d / max(1, abs(a))))), 1)


def refine_checked(constraint, kind, seed, dps, progress=None) -> dict:
    """The turn at dps and at dps + 10: the claim is the digits they agree to (each of c_s
    and r0), capped at dps.  Values are the dps + 10 refinement's, as strings of dps + 10
    digits (JSON-ready: every digit computed; the claim is ``cs_digits``, ``r0_digits``)."""
    lo = refine(constraint, kind, seed, dps, progress=progress)
    hi = refine(constraint, kind, seed, dps + 10, progress=progress)
    out = {"refined": True, "kind": kind, "dps": dps}
    for key in ("cs", "r0"):
        out[key] = _digits_str(hi[key], dps + 10)
        out[f"{key}_digits"] = agreement_digits(lo[key], hi[key], dps)
    out["residual"] = _digits_str(hi["residual"], 2)
    out["seconds"] = round(lo["seconds"] + hi["seconds"], 1)
    out["passes"] = [lo["passes"], hi["passes"]]
    return out


def _digits_str(value, digits) -> str:
    return mpmath.nstr(value, int(digits), strip_zeros=False)
