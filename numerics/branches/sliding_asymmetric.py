"""The free shape with unequal halves at the working precision (issue 26, part 2): the
membrane slides through the ring, and the shape is not mirror-symmetric.

Such a shape is a pinned shape (``pinned``: the fraction alpha of the area above the
ring held) whose two tensions agree: dh_B/d alpha = (mu_down - mu_up)/2 at fixed r0
(derivations.pinned_ring), so the free shape is a critical point of h_B in alpha, and
mu_up = mu_down is the condition a sliding ring adds.  The system: the pinned ring's two
halves with alpha an unknown and the residual mu_up - mu_down beside theirs (square:
one unknown and one residual more).  alpha = 1/2 always solves it (the symmetric
shape); the unequal root is found by continuing the pinned shape in alpha from 1/2 in
double precision until (mu_up - mu_down)/(alpha - 1/2) changes sign, then Newton on
the extended system (double, then at the working precision with the digit check at
10 more digits).  What is not imposed and must come out (the witnesses): Theta at the
ring = pi/2 (the tangential balance f0 cos Theta_0 = 2 pi r0 (mu_down - mu_up) with
f0 != 0), f0 = the double-precision branch of ``asymmetric`` (amplitude held, r0 free)
at the same r0.  The scan's first root need not lie on the pitchfork's branch: far from
it (c_s = 1, r0 = 0.6) it is the other family of free shapes with unequal halves, the
unit sphere cut at a latitude (r0 = 2 sqrt(alpha (1 - alpha)) < 1, zero force, the
tangent not axial).  Fixed area only (the pinned system is; docs/pinned_ring.md).
"""

from __future__ import annotations

import math
import time

import mpmath
import numpy as np

from .. import linear
from .. import newton as nt
from .. import problem as pb
from .. import solver as sv
from . import pinned as pn

# the scan in alpha from 1/2 towards 0: its step, and where it gives up
SCAN_STEP = 0.02
SCAN_END = 0.05


class SlidingSystem:
    """The pinned two-half system with alpha the last unknown and mu_up - mu_down the
    last residual (``newton``'s system interface)."""

    def __init__(self, pinned):
        self.pinned = pinned
        self.b = pinned.b
        self.n = pinned.n + 1
        self.r0, self.cs = pinned.r0, pinned.cs
        self.halves = pinned.halves
        n_up = pinned.sizes[0]
        # each half's last residual is its area minus the target (2 alpha, 2 (1 - alpha))
        self.area_rows = (n_up - 1, n_up + pinned.sizes[1] - 1)
        self.mu_cols = tuple(o + 1 for o in pn.HALF_HEAD)

    def _set(self, y):
        self.pinned.alpha = y[-1]
        return list(y[:-1])

    def split(self, y):
        return self.pinned.split(y[:-1])

    def evaluate(self, y):
        ev = self.pinned.evaluate(self._set(y))
        ev.residual = list(ev.residual) + [y[self.mu_cols[0]] - y[self.mu_cols[1]]]
        return ev

    def jacobian(self, y, ev=None):
        J = self.pinned.jacobian(self._set(y))
        n = self.pinned.n
        col = [0] * n
        col[self.area_rows[0]], col[self.area_rows[1]] = -2, 2  # d(targets)/d alpha
        row = [0] * (n + 1)
        row[self.mu_cols[0]], row[self.mu_cols[1]] = 1, -1
        if linear.issparse(J):
            from scipy import sparse
            return sparse.bmat([[J, sparse.csr_matrix(np.array(col, float)[:, None])],
                                [sparse.csr_matrix(np.array(row, float)[None, :])]]).tocsr()
        b = self.b
        J = np.asarray(J, dtype=float if not hasattr(b, "ctx") else object)
        out = np.empty((n + 1, n + 1), dtype=J.dtype)
        out[:n, :n] = J
        out[:n, n] = [b.num(v) if J.dtype == object else v for v in col]
        out[n, :] = [b.num(v) if J.dtype == object else v for v in row]
        return out


def _tension_ratio(alpha, y):
    """(mu_up - mu_down)/(alpha - 1/2) of the double pinned solution y at alpha."""
    o_u, o_d = pn.HALF_HEAD
    return (y[o_u + 1] - y[o_d + 1]) / (alpha - 0.5)


def double_start(cs, r0, progress=None):
    """(y extended with alpha, layouts) of the sliding shape with unequal halves at r0 in
    double precision, the smaller half above (alpha < 1/2): ``ArithmeticError`` if the
    scan from 1/2 to ``SCAN_END`` finds none (no such shape at this r0, or beyond the
    scan)."""
    say = progress or (lambda text: None)
    y, layouts = pn.symmetric_start(cs, r0, progress=lambda v: say(f"continuation: r0 = {v:.6g}"))
    a = 0.5 - SCAN_STEP / 4  # the ratio's limit at 1/2 from a point close by
    y, layouts = pn.continue_in_fraction(cs, r0, a, y, layouts, progress=say)
    g_prev, a_prev, y_prev, lay_prev = _tension_ratio(a, y), a, y, layouts
    while a > SCAN_END:
        a = round(a - SCAN_STEP, 10)
        y, layouts = pn.continue_in_fraction(cs, r0, a, y, layouts, alpha_from=a + SCAN_STEP,
                                             progress=say)
        g = _tension_ratio(a, y)
        say(f"sliding shape: (mu_up - mu_down)/(alpha - 1/2) = {g:.3g} at alpha = {a:.4g}")
        if g * g_prev <= 0:
            t = g_prev / (g_prev - g)  # linear interpolation between the two
            a_guess = a_prev + t * (a - a_prev)
            if tuple(lay_prev) == tuple(layouts):  # both points on the same nodes
                guess, lays = [u + t * (v - u) for u, v in zip(y_prev, y)], layouts
            else:  # the nodes moved between them: the nearer one as it is
                guess, lays = (list(y), layouts) if t > 0.5 else (list(y_prev), lay_prev)
            system = SlidingSystem(pn._double_system(cs, r0, a_guess, lays))
            out = nt.newton(system, guess + [a_guess], 11.0, max_iter=20)
            x = [float(v) for v in out.x]
            if not out.converged or abs(x[-1] - 0.5) < SCAN_STEP / 8:
                raise ArithmeticError(f"the sliding shape with unequal halves at r0 = {r0}: "
                                      f"Newton from alpha = {a_guess:.6g} did not converge "
                                      "to an unequal root")
            return x, lays
        g_prev, a_prev, y_prev, lay_prev = g, a, y, layouts
    raise ArithmeticError(f"no sliding shape with unequal halves at r0 = {float(r0):.6g} "
                          f"with alpha in [{SCAN_END}, 1/2) (the tensions differ all along)")


def solve_sliding_asymmetric(cs=0, r0=0.5, dps: int = 30, *, check_digits: bool = True,
                             guard: int | None = None, progress=None, throw: bool = True):
    """The free shape with unequal halves at ring radius ``r0`` (fixed area; the smaller
    half above), to ``dps`` digits: a ``pinned.PinnedShape`` whose ``alpha`` is the
    computed area fraction (rounded to dps digits), with mu_up = mu_down.  Residuals as
    for a pinned shape plus ``tension_difference``, abs(mu_up - mu_down).  Raises
    ``InputError`` on bad input, ``pinned.PinnedError`` when a stage fails and ``throw``."""
    t0 = time.perf_counter()
    _c, csx, r0x, dps = pb.check_inputs(pn.CONSTRAINT, cs, r0, dps)
    pn.check_reach(r0x, pb.exact_real("area_fraction", "0.5"))
    sv.check_options(40, guard)
    say = progress or (lambda text: None)
    wp = dps + (sv.guard_digits(pn.CONSTRAINT, float(r0x)) if guard is None else guard)
    half = pb.exact_real("area_fraction", "0.5")
    try:
        y, layouts = double_start(csx, r0x, progress=say)
        J0 = SlidingSystem(pn._double_system(csx, r0x, y[-1], layouts)).jacobian(y)
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
        return pn._fail(cs, r0, half, dps, wp, t0, "continuation_failed", str(exc), throw)
    systems = {}

    def system_at(digits):
        if digits not in systems:
            ctx, p = pn.mp_system(csx, r0x, y[-1], y, layouts, digits)
            systems[digits] = ctx, SlidingSystem(p)
        return systems[digits][1]

    try:
        out = nt.newton_ladder(system_at, y, dps + 2, wp, J0, progress=say)
    except pn.StepLimitError as exc:
        return pn._fail(cs, r0, half, dps, wp, t0, "integration_failed", str(exc), throw)
    if not out.converged:
        return pn._fail(cs, r0, half, dps, wp, t0, out.status, sv.MESSAGES[out.status], throw)
    ctx, system = systems[wp]
    q, res = pn.quantities(system.pinned, out.x[:-1], out.evaluation)
    q["area_fraction"] = out.x[-1]
    res["tension_difference"] = abs(q["mu_up"] - q["mu_down"])
    notes, correct = [], math.nan
    if check_digits:
        say(f"digit check: an independent Newton at {wp + sv.CHECK_EXTRA_DIGITS} digits")
        ctx2, p2 = pn.mp_system(csx, r0x, y[-1], y, layouts, wp + sv.CHECK_EXTRA_DIGITS)
        system2 = SlidingSystem(p2)
        try:
            out2 = nt.newton(system2, out.x, dps + 2 + sv.CHECK_EXTRA_DIGITS, out.jacobian)
        except pn.StepLimitError:
            out2 = nt.NewtonOutcome(out.x, None, False, 0, "integration_failed", None)
        if out2.converged:
            q2, _ = pn.quantities(system2.pinned, out2.x[:-1], out2.evaluation)
            q2["area_fraction"] = out2.x[-1]
            correct = min(pn.agreement_digits(q, q2, float(dps)),
                          _digits(q["area_fraction"], q2["area_fraction"], float(dps)))
        else:
            notes.append("the higher-precision check did not converge")
            correct = 0.0
    tol = pn._tolerances(ctx, q, dps, r0x.at(ctx))
    tol["tension_difference"] = ctx.mpf(10) ** (-dps) * max(1, abs(q["mu_up"]))
    status = pn.verdict(q, res, tol, correct, dps, check_digits, notes)
    rnd = sv._rounding(dps)
    alpha = pb.exact_real("area_fraction", mpmath.nstr(q.pop("area_fraction"), dps))
    profiles = pn.profiles_of(ctx, system.pinned, out.x[:-1], out.evaluation, dps)
    notes.append(f"the sliding shape with unequal halves: area fraction above the ring "
                 f"{mpmath.nstr(alpha.at(ctx), min(dps, 15))} (computed; mu_up = mu_down)")
    if abs(q["force"]) < ctx.mpf(10) ** (2 - dps):
        notes.append("the ring exerts no force: this is the unit sphere cut at a latitude "
                     "(r0 = 2 sqrt(alpha (1 - alpha))), not a pitchfork's branch")
    result = pn.PinnedShape(cs=pb.exact_real("cs", cs), r0=pb.exact_real("r0", r0),
                            alpha=alpha, dps=dps, working_dps=wp,
                            values={k: rnd(v) for k, v in q.items()},
                            residuals={k: float(v) for k, v in res.items()},
                            correct_digits=correct, seconds=time.perf_counter() - t0,
                            status=status, success=status == "converged",
                            notes=tuple(notes), unknowns=tuple(out.x[:-1]),
                            profiles=profiles)
    if throw and not result.success:
        raise pn.PinnedError(result)
    return result


def _digits(a, b, cap):
    d = abs(a - b)
    return cap if not d else max(0.0, min(cap, float(-mpmath.log10(d / max(abs(b), 1)))))
