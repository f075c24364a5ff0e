"""Fold curves in the (c_s, r0) plane: two-parameter continuation of the folds.

A fold of the curve of shapes at fixed c_s is a point where the Jacobian F_x of the
multiple-shooting system F(x; r0, c_s) = 0 is singular.  Following it as c_s changes
is continuing the solutions of the minimally extended system (Govaerts, *Numerical
Methods for Bifurcations of Dynamical Equilibria*, SIAM 2000, ch. 4; the "minimally
augmented" formulation of pde2path and BifurcationKit):

    F(x; r0, c_s) = 0,    g(x; r0, c_s) = 0,

where g is the last component of the solution of the bordered system

    [F_x  b] [v]   [0]
    [c^T  0] [g] = [1],

zero exactly where F_x is singular (b, c approximate its left and right null vectors
and are renewed at every accepted point).  The gradient is g_z = -w^T (F_x)_z v, with
w from the transposed system; (F_x)_z v is the derivative of the full Jacobian
[F_x F_r0 F_cs] in the direction v, a central difference of two exact Jacobians (the
variational equations, ``ShootingSystem.linearise``).  The curve z = (x, r0, c_s) is
followed by pseudo-arclength (the tangent, the null vector of DG, as predictor; Newton
corrector), in double precision, on the loop of every continuation (``FoldTracker``
stepped by ``continuation.Walk``).

A **cusp**, where two folds are born or die together, is a turning point of c_s along
the fold curve (the projected curve has a cusp there: c_s - c_s* ~ s^2, r0 - r0* ~
s^3).  It is located by restarting the continuation before the turn with ever shorter
steps; c_s at the turn is stationary, so it comes out to about the square of the last
step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import backends as bk
from .. import continuation as co
from .. import linear
from .. import newton as nt
from .. import shooting as sh


class FoldCurveError(ArithmeticError):
    """The extended system did not converge at the start."""


@dataclass
class FoldPoint:
    cs: float
    r0: float
    x: list
    layout: sh.Layout
    residual: float  # max |F| and |g| at the point


@dataclass
class FoldCurve:
    """One fold curve, in the order traced (from the start, in one direction of c_s)."""

    constraint: str
    points: list = field(default_factory=list)
    cusps: list = field(default_factory=list)  # {cs, r0, digits, index}
    end: str = ""
    # per turning point in ``cusps``, the accepted point just before it (the seed of
    # its working-precision refinement, ``turning``); not in the JSON
    seeds: list = field(default_factory=list)

    def to_json(self) -> dict:
        return {"constraint": self.constraint, "end": self.end, "cusps": self.cusps,
                "cs": [p.cs for p in self.points], "r0": [p.r0 for p in self.points],
                "residual": [p.residual for p in self.points]}


class _Extended:
    """F = 0 and g = 0 on one node layout; unknowns z = (x, r0, c_s)."""

    def __init__(self, constraint, layout, n):
        self.constraint, self.layout, self.n = constraint, layout, n
        self.b_vec = self.c_vec = None
        self.backend = bk.FloatBackend()

    def _parts(self, z):
        n = self.n
        system = sh.ShootingSystem(self.backend, self.constraint, float(z[n + 1]),
                                   float(z[n]), self.layout)
        ev, J, extra = system.linearise(list(z[:n]), extra=("r0", "cs"))
        Jx = linear.dense(J)
        return (np.array(ev.residual, dtype=float), Jx,
                np.column_stack([Jx, extra["r0"], extra["cs"]]))

    def border(self, Jx):
        """Bordering vectors: the singular vectors of the smallest singular value."""
        u, _s, vt = np.linalg.svd(Jx)
        self.b_vec, self.c_vec = u[:, -1], vt[-1]

    def evaluate(self, z):
        """(G, DG, v): G = (F, g), DG its Jacobian in z, v the null vector of F_x."""
        n = self.n
        F, Jx, Jfull = self._parts(z)
        if self.b_vec is None:
            self.border(Jx)
        M = np.zeros((n + 1, n + 1))
        M[:n, :n], M[:n, n], M[n, :n] = Jx, self.b_vec, self.c_vec
        e = np.zeros(n + 1)
        e[n] = 1.0
        sol, solT = np.linalg.solve(M, e), np.linalg.solve(M.T, e)
        v, g, w = sol[:n], sol[n], solT[:n]
        nv = float(np.linalg.norm(v))
        h = 1e-5 * max(1.0, float(np.max(np.abs(z[:sh.N_HEAD]))))
        u = np.zeros(n + 2)
        u[:n] = v / nv
        d_dir = (self._parts(z + h * u)[2] - self._parts(z - h * u)[2]) / (2 * h)
        grad = -nv * (w @ d_dir)
        return np.append(F, g), np.vstack([Jfull, grad]), v


def fold_sides(constraint, cs, r0, x, layout, eps=0.02, delta=1e-5) -> list:
    """Two solutions just off a fold, one on each side: (r0', x', direction of r0 away
    from the fold).  Each is Newton at r0 -/+ delta from the fold's state moved by
    -/+ eps along the null vector of F_x (the two sides are the two signs); a trace
    started from the fold itself would follow one side only."""
    n = len(x)
    ext = _Extended(constraint, layout, n)
    _G, _DG, v = ext.evaluate(np.array(list(x) + [r0, cs], dtype=float))
    head = np.abs(v[:sh.N_HEAD]) / np.maximum(1.0, np.abs(np.array(x[:sh.N_HEAD])))
    v = v / float(np.max(head))
    out = []
    for sign in (1.0, -1.0):
        for dr in (delta, -delta):
            system = sh.ShootingSystem(bk.FloatBackend(), constraint, cs, r0 + dr, layout)
            res = nt.newton(system, list(np.array(x) + sign * eps * v), 10.5, max_iter=20)
            if res.converged:
                out.append((r0 + dr, [float(t) for t in res.x], 1 if dr > 0 else -1))
                break
    return out


def _weights(z, n):
    """Arclength weights: the head unknowns relative, r0 and c_s; node states none."""
    w = np.zeros(n + 2)
    w[:sh.N_HEAD] = 1.0 / np.maximum(1.0, np.abs(z[:sh.N_HEAD]))
    w[n], w[n + 1] = 1.0, 1.0
    return w


def locate_fold(constraint, cs, point, max_iter=20) -> FoldPoint:
    """The fold at fixed c_s nearest to ``point`` (a ``BranchPoint`` near it): Newton
    on F = 0, g = 0 in (x, r0)."""
    n = len(point.x)
    ext = _Extended(constraint, point.layout, n)
    z = np.array(list(point.x) + [point.r0, cs], dtype=float)
    for _ in range(max_iter):
        G, DG, _v = ext.evaluate(z)
        res = float(np.max(np.abs(G)))
        dz = np.linalg.solve(DG[:, :n + 1], -G)
        z[:n + 1] += dz
        if np.max(np.abs(dz) / np.maximum(1.0, np.abs(z[:n + 1]))) < 1e-12 or res < 1e-13:
            G, _DG, _v = ext.evaluate(z)
            return FoldPoint(cs, float(z[n]), list(z[:n]), point.layout,
                             float(np.max(np.abs(G))))
    raise FoldCurveError(f"no fold near r0 = {point.r0:.6g} at c_s = {cs:g} "
                         f"(residual {res:.2g} after {max_iter} Newton steps)")


class FoldTracker:
    """One step at a time along a fold curve, for ``continuation.Walk`` (the loop every
    curve runs on): the pseudo-arclength step of the extended system (the null
    vector of DG as the predictor's direction, Newton on G = 0 and the arclength condition as
    corrector), the checks, the cusps and the node layout.

    ``propose`` corrects from the tangent prediction (None: the corrector failed);
    ``accept`` refuses a point where the tangent turned sharply (the corrector jumped)
    and, at a turn of c_s, goes back ``cusp_steps`` times with a tenth of the step
    before the cusp is located (``_cusp``) -- ``shrink`` then keeps that step;
    ``maybe_relayout`` keeps the nodes at their fractions of ell_p.  ``points`` are the
    accepted ``FoldPoint`` (the start first), ``cusps`` the turning points found."""

    def __init__(self, constraint, start: FoldPoint, direction: float, *, ds0, ds_max,
                 ds_min, cusp_steps):
        self.constraint, self.layout = constraint, start.layout
        self.n = n = len(start.x)
        self.ext = _Extended(constraint, self.layout, n)
        self.z = np.array(list(start.x) + [start.r0, start.cs])
        _G, DG, _v = self.ext.evaluate(self.z)
        self.tangent = _null_direction(DG, None, self.z, n)
        if self.tangent[n + 1] * direction < 0:
            self.tangent = -self.tangent
        self.ds, self.ds_max, self.ds_min = ds0, ds_max, ds_min
        self.cusp_steps = cusp_steps
        self.points, self.cusps, self.seeds = [start], [], []
        self.refining, self.since_turn = 0, None
        self.message = ""
        self._why = ""  # why the last proposal was refused ("", "sharp turn", "cusp")
        self._residual = self._iterations = None

    @property
    def cs(self) -> float:
        return float(self.z[self.n + 1])

    @property
    def r0(self) -> float:
        return float(self.z[self.n])

    def propose(self):
        n, z = self.n, self.z
        self._why = ""
        z_new, self._residual, self._iterations = _correct(
            self.ext, z + self.ds * self.tangent, self.tangent, _weights(z, n), n)
        return z_new

    def accept(self, z_new) -> bool:
        n, z, tangent = self.n, self.z, self.tangent
        _G, DG, _v = self.ext.evaluate(z_new)
        t_new = _null_direction(DG, tangent, z_new, n)
        w = _weights(z, n)
        if float(np.dot(w * t_new, w * tangent)) < co.MIN_TANGENT_COSINE:
            self._why = "sharp turn"  # the corrector jumped to another part of the curve
            return False
        if t_new[n + 1] * tangent[n + 1] < 0:  # c_s turns: a cusp between z and z_new
            if self.refining < self.cusp_steps:
                self.refining += 1
                self.since_turn = (z.copy(), tangent.copy(), self.ds)
                self.ds /= 10  # go again from z with a tenth of the step
                self._why = "cusp"
                return False
            before = self.points[-2] if len(self.points) > 1 else self.points[-1]
            self.cusps.append(_cusp(before, z_new, z, n, self.ds))
            self.seeds.append(FoldPoint(float(z[n + 1]), float(z[n]), list(z[:n]),
                                        self.layout, self._residual))
            self.refining = 0
            if self.since_turn is not None:
                self.ds = self.since_turn[2]
        self.z, self.tangent = z_new, t_new
        self.ext.border(DG[:n, :n])
        self.points.append(FoldPoint(self.cs, self.r0, list(z_new[:n]), self.layout,
                                     self._residual))
        if self.refining == 0:
            self.ds = min(self.ds_max, self.ds * (1.5 if self._iterations <= 3 else 1.0))
        return True

    def shrink(self) -> bool:
        if self._why == "cusp":
            return True  # the step is already a tenth of the one that turned
        self.ds /= 2
        if self.ds < self.ds_min:
            where = f"c_s = {self.cs:.6g}" + (
                " (sharp turn)" if self._why else f", r0 = {self.r0:.6g}")
            self.message = f"step below {self.ds_min:g} at {where}"
            return False
        return True

    def maybe_relayout(self):
        """Keep the nodes at their fractions of ell_p (a fold curve can go far)."""
        n, z = self.n, self.z
        want = co.relayout_wanted(self.layout, z[:n], self.constraint)
        if want is None:
            return
        system = sh.ShootingSystem(self.ext.backend, self.constraint, self.cs, self.r0,
                                   self.layout)
        xn, self.layout = co.relayout(system, list(z[:n]), want)
        n_old, n = n, len(xn)
        self.n = n
        self.z = z = np.array(list(xn) + [z[n_old], z[n_old + 1]])
        self.ext = _Extended(self.constraint, self.layout, n)
        _G, DG, _v = self.ext.evaluate(z)
        old = self.tangent
        tangent = _null_direction(DG, None, z, n)
        # same sense along the curve: by the head unknowns, r0 and c_s
        keep = np.r_[np.arange(sh.N_HEAD), [n_old, n_old + 1]]
        mine = np.r_[np.arange(sh.N_HEAD), [n, n + 1]]
        self.tangent = -tangent if float(np.dot(tangent[mine], old[keep])) < 0 else tangent


def follow_fold(constraint, start: FoldPoint, direction: float, *, cs_min=-2.0, cs_max=6.0,
                r_min=0.02, r_max=1.41, ds0=0.02, ds_max=0.1, ds_min=1e-6, max_steps=400,
                cusp_steps=3, progress=None) -> FoldCurve:
    """Continue the fold ``start`` in c_s (``direction`` +1: c_s increasing at the start)
    until c_s or r0 leaves its range, the step falls below ``ds_min`` or after
    ``max_steps`` (``continuation.Walk`` over a ``FoldTracker``).  Every turn of c_s is
    a cusp, located to about the square of the step after ``cusp_steps`` restarts with
    a tenth of the step each."""
    tracker = FoldTracker(constraint, start, direction, ds0=ds0, ds_max=ds_max,
                          ds_min=ds_min, cusp_steps=cusp_steps)
    curve = FoldCurve(constraint, points=tracker.points, cusps=tracker.cusps,
                      seeds=tracker.seeds)
    walk = co.Walk(tracker, max_steps)
    for tr in walk:
        if progress:
            progress(tr.points[-1])
        if not (cs_min <= tr.cs <= cs_max and r_min <= tr.r0 <= r_max):
            curve.end = f"left the range at c_s = {tr.cs:.6g}, r0 = {tr.r0:.6g}"
            return curve
    curve.end = walk.ending.message
    return curve


def _null_direction(DG, previous, z, n):
    """The unit tangent (weighted norm) of the curve DG dz = 0, in the sense of
    ``previous`` (or as the SVD gives it)."""
    if previous is None:
        t = np.linalg.svd(DG)[2][-1]
    else:
        A = np.vstack([DG, previous])
        rhs = np.zeros(len(previous))
        rhs[-1] = 1.0
        t = np.linalg.solve(A, rhs)
    w = _weights(z, n)
    return t / np.linalg.norm(w * t)


def _correct(ext, z_pred, tangent, w, n, max_iter=8):
    """Newton on G(z) = 0 and the arclength condition; (z, residual, iterations)."""
    z = z_pred.copy()
    for it in range(1, max_iter + 1):
        try:
            G, DG, _v = ext.evaluate(z)
        except (ArithmeticError, ValueError, np.linalg.LinAlgError):
            return None, math.inf, it
        res = float(np.max(np.abs(G)))
        if not math.isfinite(res):
            return None, res, it
        A = np.vstack([DG, w * w * tangent])
        rhs = -np.append(G, float(np.dot(w * w * tangent, z - z_pred)))
        try:
            dz = np.linalg.solve(A, rhs)
        except np.linalg.LinAlgError:
            return None, res, it
        z = z + dz
        if np.max(np.abs(dz[:sh.N_HEAD]) / np.maximum(1.0, np.abs(z[:sh.N_HEAD]))) < 1e-11 \
                and res < 1e-9:
            G, _DG, _v = ext.evaluate(z)
            return z, float(np.max(np.abs(G))), it
    return None, res, max_iter


def _cusp(before: FoldPoint, after_z, at_z, n, ds) -> dict:
    """The turning point of c_s between the last two points: the vertex of the parabola
    c_s(s) through the last three (s: distance along the curve in the head unknowns,
    r0 and c_s), and its kind.

    * ``cusp``: r0 is stationary there too (r0 - r0* ~ s^3): two folds of one solution
      curve meet and vanish;
    * ``branch point``: r0 moves through the turn (the projection has a vertical
      tangent).  There F_x is singular and F_r0 lies in its range: two solution curves
      at fixed c_s touch (an isola is born or merges with another curve) and a pair of
      folds appears on the curve(s) beyond."""
    a = np.array(list(before.x[:sh.N_HEAD]) + [before.r0, before.cs])
    b = np.r_[at_z[:sh.N_HEAD], at_z[n], at_z[n + 1]]
    c = np.r_[after_z[:sh.N_HEAD], after_z[n], after_z[n + 1]]
    s1 = float(np.linalg.norm(b - a))
    s = np.array([-s1, 0.0, float(np.linalg.norm(c - b))])  # centred on the middle point
    cs = np.array([a[-1], b[-1], c[-1]])
    r0 = np.array([a[-2], b[-2], c[-2]])
    V = np.vander(s, 3)  # the parabola through the three points (exact interpolation)
    k_cs = np.linalg.solve(V, cs)
    s_star = -k_cs[1] / (2 * k_cs[0]) if k_cs[0] != 0 else 0.0
    cs_star = float(np.polyval(k_cs, s_star))
    k_r0 = np.linalg.solve(V, r0)
    r0_star = float(np.polyval(k_r0, s_star))
    r0_slope = float(np.polyval(np.polyder(k_r0), s_star))  # d r0/ds at the turn
    # c_s is stationary at the turn: its error is about the curvature times the spacing^2
    spacing = float(max(s1, s[2]))
    digits = round(min(12.0, -math.log10(max(1e-15, abs(k_cs[0]) * spacing ** 2 + 1e-13))), 1)
    kind = "branch point" if abs(r0_slope) > 1e-3 else "cusp"
    # r0 at the turn: off by about d r0/ds times the spacing (branch point) or the
    # spacing squared (cusp, where r0 is stationary too)
    r0_error = abs(r0_slope) * spacing + spacing ** 2
    r0_digits = round(min(12.0, -math.log10(max(1e-15, r0_error))), 1)
    return {"kind": kind, "cs": cs_star, "r0": r0_star, "digits": digits,
            "r0_digits": r0_digits, "dr0_ds": r0_slope, "step": ds}


def turning_points(curves, tol=1e-6, seeds=None) -> list:
    """The turning points of c_s on ``curves``, each once (runs from different folds
    find the same point; their spread says how well it is located).  ``seeds``: a list
    that receives, per turning point returned, the ``FoldPoint`` before it (on the curve
    that found it first), for ``turning.refine``."""
    out, first = [], []
    for c in curves:
        for k, t in enumerate(c.cusps):
            same = [o for o in out if o["kind"] == t["kind"] and abs(o["cs"] - t["cs"]) < 1e-4
                    and abs(o["r0"] - t["r0"]) < 1e-2]
            if same:
                same[0]["found"].append(t["cs"])
            else:
                out.append({**t, "found": [t["cs"]]})
                first.append(c.seeds[k] if k < len(c.seeds) else None)
    for o in out:
        spread = max(o["found"]) - min(o["found"])
        o["agreement"] = spread  # between the runs that found it (0: found once)
    order = sorted(range(len(out)), key=lambda i: out[i]["cs"])
    if seeds is not None:
        seeds.extend(first[i] for i in order)
    return [out[i] for i in order]

