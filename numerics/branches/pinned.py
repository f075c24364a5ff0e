"""A ring that lipids cannot pass (issue 26): the fraction ``alpha`` of the membrane area
above the ring is fixed, and the shape need not be mirror-symmetric (docs/pinned_ring.md).

Conditions at the ring, from L = E_bend + mu_up (A_up - alpha A0) + mu_down (A_down -
(1 - alpha) A0) with A0 the fixed total area (fixed area, p = 0): each half ends at its
own regular pole, so H = 0 and P_Z = 0 hold on each half (H with its own mu: no
condition between them); the surface is C^1 and the ring exerts no torque, so Theta and
the curvature (P_Theta = r kappa) are continuous.  The ring's force is radial (P_Z = 0
on both sides); its component along the membrane holds the tension difference:
f0 cos Theta_0 = 2 pi r0 (mu_down - mu_up) (H = 0 on both halves with the shared P0 and
the mirrored angles; a residual check that couples the halves).
Theta at the ring is an unknown: with mu_up != mu_down nothing forces it to pi/2.  At
fixed volume (mu = 0 on both sides) a pinned ring is the sliding one: fixed area only.

The lower half, traversed from the ring and mirrored (z -> -z), starts at the angle
pi - Theta_0 with the same P_Theta.  Each half is the half-meridian shooting system
(``shooting.ShootingSystem`` with ``ring_angle`` set) on its own layout.  Unknowns
y = [P0, Theta_0, (Q0, mu, c_p, ell_p) up, (Q0, mu, c_p, ell_p) down, nodes up, nodes
down]; residuals: each half's matching and its area (the doubled half's normalisation:
2 alpha and 2 (1 - alpha)).  Square: nothing implied, nothing dropped.

The ring's force is the jump of P_R, f0 = -2 pi (Q0_up + Q0_down) (= -4 pi Q0 on a
symmetric shape); the second expression, from a dilation (eq:phif0 with one multiplier
per half): f0 = (4 pi / r0) sum_h [(c_s^2 + 2 mu_h) a_h - 2 c_s m_h].
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import mpmath
import numpy as np

from .. import backends as bk
from .. import continuation as co
from .. import linear
from .. import newton as nt
from .. import problem as pb
from .. import shooting as sh
from .. import solver as sv
from .. import stability as st
from .. import tracker as tk
from ..profile import Profile
from ..result import format_number
from ..taylor import StepLimitError, TaylorIntegrator

Y_P0, Y_ANGLE = 0, 1
HEAD = 10  # P0, Theta_0, then per half (Q0, mu, c_p, ell_p)
HALF_HEAD = (2, 6)  # where each half's (Q0, mu, c_p, ell_p) start in y
HALVES = ("up", "down")
CONSTRAINT = "area"
# alpha is kept this far from 0 and 1: a half of area fraction 1e-3 is a cap of radius
# ~0.06 on the ring, far outside what the node layouts were tuned for
MIN_FRACTION = 1e-3


def check_fraction(alpha):
    """The area fraction as an exact real in (0, 1) (``InputError`` naming it)."""
    a = pb.exact_real("area_fraction", alpha)
    v = float(a)
    if not MIN_FRACTION <= v <= 1 - MIN_FRACTION:
        raise pb.InputError("area_fraction", f"a number in [{MIN_FRACTION}, "
                            f"{1 - MIN_FRACTION}] (the fraction of the area above the "
                            "ring; 1/2: the paper's symmetric shapes)", alpha)
    return a


def check_reach(r0, alpha) -> None:
    """``InputError`` unless r0 < 2 sqrt(min(alpha, 1 - alpha)): each side's area must
    exceed the flat disc that spans the ring (pi r0^2 of the 4 pi; sqrt 2 at 1/2, the
    paper's disc limit)."""
    side = min(alpha.fraction, 1 - alpha.fraction) if alpha.fraction is not None else \
        min(float(alpha), 1 - float(alpha))
    r2 = r0.fraction ** 2 if r0.fraction is not None else float(r0) ** 2
    if not r2 < 4 * side:
        raise pb.InputError("r0", "r0 < 2 sqrt(min(alpha, 1 - alpha)) for a pinned ring "
                            f"(= {2 * math.sqrt(float(side)):.6g} here: the smaller side's "
                            "area must exceed the disc spanning the ring)", r0)


def sphere_radius(alpha) -> float:
    """The ring radius 2 sqrt(alpha (1 - alpha)) at which the unit sphere, cut at the
    latitude z = 1 - 2 alpha, is the pinned shape (zero force)."""
    a = float(alpha)
    return 2 * math.sqrt(a * (1 - a))


class PinnedSystem:
    """The two-half shooting system of a pinned ring (``newton``'s system interface:
    ``b``, ``n``, ``evaluate``, ``jacobian``)."""

    def __init__(self, backend, cs, r0, alpha, layouts):
        self.b = backend
        ctx = getattr(backend, "ctx", None)
        self.alpha = alpha.at(ctx) if ctx is not None and isinstance(alpha, pb.ExactReal) \
            else backend.num(alpha)
        self.layouts = tuple(layouts)
        self.halves = [sh.ShootingSystem(backend, CONSTRAINT, cs, r0, lay) for lay in layouts]
        self.sizes = [h.n for h in self.halves]  # 5 + 4 K each
        self.n = HEAD + sum(s - sh.N_HEAD for s in self.sizes)
        self.r0 = self.halves[0].r0
        self.cs = self.halves[0].params.cs

    # -- the unknowns of each half -------------------------------------------------
    def node_offsets(self):
        ku = self.sizes[0] - sh.N_HEAD
        return (HEAD, HEAD + ku)

    def split(self, y):
        """[x_up, x_down]: each half's unknown vector, and sets each half's start angle."""
        out = []
        for (o, no), size in zip(zip(HALF_HEAD, self.node_offsets()), self.sizes):
            out.append([y[Y_P0], *y[o:o + 4], *y[no:no + size - sh.N_HEAD]])
        self.halves[0].ring_angle = y[Y_ANGLE]
        self.halves[1].ring_angle = self.b.pi - y[Y_ANGLE]
        return out

    @staticmethod
    def join(angle, x_up, x_down):
        """y from the two halves' unknowns (their P0 must agree; the upper one is used)."""
        return [x_up[0], angle, *x_up[1:5], *x_down[1:5], *x_up[5:], *x_down[5:]]

    def targets(self):
        """The doubled halves' areas: 2 alpha and 2 (1 - alpha)."""
        return (2 * self.alpha, 2 * (1 - self.alpha))

    def evaluate(self, y):
        xs = self.split(y)
        evs = [h.evaluate(x) for h, x in zip(self.halves, xs)]
        residual = []
        for ev, target in zip(evs, self.targets()):
            r = list(ev.residual)
            r[-1] = ev.totals[pb.I_A] - target  # in place of (area - 1)
            residual.extend(r)
        return sh.Evaluation(residual, dict(zip(HALVES, evs)))

    def jacobian(self, y, ev=None):
        """dF/dy from each half's linearisation (exact: variational equations in double,
        the tangent tape at the working precision) and its ring-angle column: in double
        a dense ndarray, or sparse above ``linear.SPARSE_MIN`` unknowns (a disc-like
        half has a thousand nodes); at the working precision a dense object array."""
        xs = self.split(y)
        rows, cols, vals = [], [], []
        row = 0
        for k, (h, x, o, no) in enumerate(zip(self.halves, xs, HALF_HEAD,
                                              self.node_offsets())):
            _ev, Jh, extra = h.linearise(x, extra=("ring_angle",))
            size = h.n
            where = np.array([Y_P0, o, o + 1, o + 2, o + 3] +
                             list(range(no, no + size - sh.N_HEAD)))
            if linear.issparse(Jh):
                coo = Jh.tocoo()
                r, c, v = coo.row, coo.col, coo.data
            else:
                Jh = np.asarray(Jh)
                r, c = (a.ravel() for a in np.indices(Jh.shape))
                v = Jh.ravel()
            rows.append(row + np.asarray(r))
            cols.append(where[np.asarray(c)])
            vals.append(np.asarray(v))
            sign = 1 if k == 0 else -1  # the lower half starts at pi - Theta_0
            rows.append(row + np.arange(size))
            cols.append(np.full(size, Y_ANGLE))
            vals.append(np.array([sign * t for t in extra["ring_angle"]], dtype=object))
            row += size
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        vals = np.concatenate([np.asarray(v, dtype=object) for v in vals])
        if not hasattr(self.b, "ctx"):
            return linear.from_triplets(rows, cols, vals.astype(float), (self.n, self.n))
        J = np.array([[self.b.zero] * self.n for _ in range(self.n)], dtype=object)
        for r, c, v in zip(rows, cols, vals):
            J[r, c] += v
        return J


# -- double precision: from the symmetric shape, continued in alpha ------------------------

def _double_system(cs, r0, alpha, layouts):
    return PinnedSystem(bk.FloatBackend(), cs, r0, alpha, layouts)


def symmetric_start(cs, r0, progress=None):
    """(y, layouts) of the mirror-symmetric shape at r0 (alpha = 1/2) on the sphere's
    curve (its first passage), as a pinned two-half solution."""
    out = co.follow_to(CONSTRAINT, float(cs), float(r0), progress=progress)
    if not out.success:
        raise ArithmeticError(f"the symmetric shape at r0 = {r0}: {out.message}")
    x = [float(v) for v in out.point.x]
    return PinnedSystem.join(math.pi / 2, x, x), (out.point.layout, out.point.layout)


def _relayout(system, y):
    """Each half's nodes moved to its current arclength where they drifted
    (``tracker.relayout_wanted``); returns (y, layouts), the same shape."""
    xs = system.split(y)
    layouts, new = [], []
    moved = False
    for h, x in zip(system.halves, xs):
        want = tk.relayout_wanted(h.layout, x, CONSTRAINT)
        if want is None:
            layouts.append(h.layout)
            new.append(x)
            continue
        xn, lay = tk.relayout(h, x, want)
        layouts.append(lay)
        new.append(xn)
        moved = True
    if not moved:
        return y, system.layouts, False
    return PinnedSystem.join(y[Y_ANGLE], *new), tuple(layouts), True


def _newton_double(system, y):
    out = nt.newton(system, y, 11.0, max_iter=15)
    return [float(v) for v in out.x] if out.converged else None


def continue_in_fraction(cs, r0, alpha_to, y, layouts, alpha_from=0.5, *, max_steps=400,
                         progress=None):
    """(y, layouts) at area fraction ``alpha_to`` by natural continuation in alpha (secant
    predictor, Newton with the exact double Jacobian, steps halved on a failure)."""
    say = progress or (lambda text: None)
    a, target = float(alpha_from), float(alpha_to)
    step = math.copysign(min(0.05, abs(target - a)), target - a) if target != a else 0.0
    prev = None
    steps = 0
    while a != target:
        steps += 1
        if steps > max_steps:
            raise ArithmeticError(f"area fraction: {max_steps} steps did not reach {target}")
        a_new = target if abs(target - a) <= abs(step) * 1.0000001 else a + step
        guess = list(y)
        if prev is not None and len(prev[1]) == len(y):
            t = (a_new - a) / (a - prev[0])
            guess = [v + t * (v - w) for v, w in zip(y, prev[1])]
        system = _double_system(cs, r0, a_new, layouts)
        y_new = _newton_double(system, guess)
        if y_new is None or not _same_kind(y, y_new):
            step /= 2
            if abs(step) < 1e-6:
                raise ArithmeticError(f"area fraction: the continuation stalled at alpha = "
                                      f"{a:.6g} (a fold in alpha, or the shape left the "
                                      "layout's reach)")
            continue
        prev = (a, y)
        a, y = a_new, y_new
        say(f"area fraction: alpha = {a:.6g}")
        y, layouts, moved = _relayout(_double_system(cs, r0, a, layouts), y)
        if moved:
            prev = None
        step = math.copysign(min(0.1, abs(step) * 1.5), step)
    return y, layouts


def _same_kind(y, y_new):
    """False for a Newton that jumped to another solution: the ring angle moved by 0.5 or
    more, or either half's arclength by 30 % or more."""
    return abs(y_new[Y_ANGLE] - y[Y_ANGLE]) < 0.5 and all(
        abs(y_new[o + 3] / y[o + 3] - 1) < 0.3 for o in HALF_HEAD)


def sphere_start(cs, alpha):
    """(y, layouts) of the exact pinned sphere at r0 = 2 sqrt(alpha (1 - alpha)): the unit
    sphere with the ring at the latitude beta, sin beta = 1 - 2 alpha.  On each half,
    ell from the ring: r = cos(b + ell), Theta = pi/2 + b + ell, P_Theta = (2 - c_s) r,
    P_R = 0 (p = 0), with b = beta above and -beta below (the mirrored lower half);
    mu = c_s (1 - c_s/2), c_p = 1, ell_p = pi/2 - b."""
    b = bk.FloatBackend()
    cs, a = float(cs), float(alpha)
    beta = math.asin(1 - 2 * a)
    r0 = math.cos(beta)
    u = pb.sphere_unknowns(CONSTRAINT, cs)
    halves, layouts = [], []
    for bh in (beta, -beta):
        ell_p = math.pi / 2 - bh
        par = pb.Params(CONSTRAINT, cs)(u["lam"], 0.0)
        coefs = pb.pole_coefficients(1.0, par, b.q)
        s0 = pb.pole_offset(coefs, 16, ell_p, pb.pole_sensitivity_coefficients(1.0, par))
        lay = tk.default_layout(ell_p, s0)
        x = [(2 - cs) * r0, 0.0, u["lam"], 1.0, ell_p]
        for ell in lay.nodes[:-1]:
            x.extend([math.cos(bh + ell), math.pi / 2 + bh + ell, (2 - cs) * math.cos(bh + ell),
                      0.0])
        halves.append(x)
        layouts.append(lay)
    y = PinnedSystem.join(math.pi / 2 + beta, *halves)
    res = b.norm(_double_system(cs, r0, a, layouts).evaluate(y).residual)
    if not res < 1e-11:
        raise ArithmeticError(f"the pinned sphere is not a solution (residual {res:.2g})")
    return y, tuple(layouts), r0


@dataclass
class TracedPoint:
    """A point of a traced pinned curve (double precision; ``residual`` its max)."""

    r0: float
    force: float
    force_scaling: float
    energy: float
    theta_ring: float
    mu_up: float
    mu_down: float
    residual: float

    def as_dict(self):
        return {k: getattr(self, k) for k in ("r0", "force", "force_scaling", "energy",
                                              "theta_ring", "mu_up", "mu_down", "residual")}


def _point(system, y):
    ev = system.evaluate(y)
    q, res = quantities(system, y, ev)
    return TracedPoint(float(system.r0), *(float(q[k]) for k in (
        "force", "force_scaling", "energy", "theta_ring", "mu_up", "mu_down")),
        max(float(v) for v in res.values() if v is not None and v == v))


# r0 is stepped in eta = ln r0 towards the neck and eta = -ln(r_max - r0) towards the
# flat side's disc (r_max = 2 sqrt(min(alpha, 1 - alpha))), as the symmetric chart does
TRACE_STEP, TRACE_MIN_STEP, TRACE_MAX_STEP = 0.05, 1e-4, 0.25


def trace(cs, alpha, r0_to, *, max_step=TRACE_MAX_STEP, max_steps=2000, progress=None):
    """The pinned curve at area fraction alpha from its exact sphere (r0 = 2 sqrt(alpha
    (1 - alpha))) to ``r0_to``, by natural continuation in eta (secant predictor, Newton
    with the exact double Jacobian, each half's nodes moved as it changes).  Returns
    (points, ending): the TracedPoints in order of r0 from the sphere, and "reached" or
    why it stopped (a fold in r0 stops a natural continuation; the text says where).
    ``max_step``: the largest step in eta (a figure wants its points closer)."""
    say = progress or (lambda text: None)
    a = check_fraction(alpha)
    _c, cs, _r, _d = pb.check_inputs(CONSTRAINT, cs, 1, 15)
    if isinstance(max_step, bool) or not isinstance(max_step, (int, float)) or \
            not 0 < max_step <= 1:
        raise pb.InputError("max_step", "a step in (0, 1]", max_step)
    target = float(pb.exact_real("r0_to", r0_to))
    y, layouts, r_s = sphere_start(cs, a)
    r_max = 2 * math.sqrt(min(float(a), 1 - float(a)))
    if not 0 < target < r_max:
        raise pb.InputError("r0_to", f"0 < r0 < {r_max:.6g} (2 sqrt(min(alpha, 1 - alpha)))",
                            r0_to)
    down = target < r_s
    eta = (lambda r: math.log(r)) if down else (lambda r: -math.log(r_max - r))
    r_of = (lambda e: math.exp(e)) if down else (lambda e: r_max - math.exp(-e))
    e, e_t = eta(r_s), eta(target)
    points = [_point(_double_system(cs, r_s, a, layouts), y)]
    step = math.copysign(min(TRACE_STEP, max_step), e_t - e)
    prev = None
    for _ in range(max_steps):
        if e == e_t:
            return points, "reached"
        e_new = e_t if abs(e_t - e) <= abs(step) else e + step
        guess = list(y)
        if prev is not None and len(prev[1]) == len(y):
            t = (e_new - e) / (e - prev[0])
            guess = [v + t * (v - w) for v, w in zip(y, prev[1])]
        system = _double_system(cs, r_of(e_new), a, layouts)
        y_new = _newton_double(system, guess)
        if y_new is None or not _same_kind(y, y_new):
            step /= 2
            if abs(step) < TRACE_MIN_STEP:
                return points, (f"stopped at r0 = {points[-1].r0:.8g}: the natural "
                                "continuation could not step on (a fold in r0, or the "
                                "shape left the layout's reach)")
            continue
        prev, e, y = (e, y), e_new, y_new
        points.append(_point(system, y))
        say(f"pinned ring, alpha = {float(a):.6g}: r0 = {points[-1].r0:.6g}")
        y, layouts, moved = _relayout(system, y)
        if moved:
            prev = None
        step = math.copysign(min(max_step, abs(step) * 1.3), step)
    return points, f"{max_steps} steps taken"


# -- working precision -------------------------------------------------------------

def mp_system(cs, r0, alpha, y, layouts, wp):
    """The two-half system at wp digits (each half's pole offset chosen for wp)."""
    ctx = sv.working_context(wp)
    b = bk.MPBackend(ctx, TaylorIntegrator(ctx))
    lays = []
    for o, lay in zip(HALF_HEAD, layouts):
        par = pb.Params(CONSTRAINT, sv.exact_value(ctx, cs))(ctx.mpf(y[o + 1]), ctx.zero)
        coefs = pb.pole_coefficients(ctx.mpf(y[o + 2]), par, b.q)
        s0 = pb.pole_offset(coefs, wp + 2, float(y[o + 3]))
        lays.append(sh.Layout(tuple(float(v) for v in lay.nodes), s0))
    return ctx, PinnedSystem(b, cs, r0, alpha, lays)  # exact inputs: every digit at wp


# Quantities of a pinned shape, in the order they are printed.
QUANTITY_KEYS = ("force", "force_scaling", "energy", "theta_ring", "mu_up", "mu_down",
                 "area_up", "area_down", "volume", "total_mean_curvature", "z_pole_up",
                 "z_pole_down", "kappa_ring", "Q0_up", "Q0_down")
QUANTITY_MEANING = {
    "force": "f0 = -2 pi (Q0_up + Q0_down): the ring's radial force (< 0 constricts)",
    "force_scaling": "f0 from a dilation (eq:phif0 with one tension per half); agrees",
    "energy": "h_B = H_B/(8 pi k_B); (1 - c_s/2)^2 for the sphere",
    "theta_ring": "Theta at the ring (pi/2: the tangent axial, as on symmetric shapes)",
    "mu_up": "tension of the membrane above the ring",
    "mu_down": "tension of the membrane below the ring",
    "area_up": "area above the ring / (4 pi R_S^2) = alpha",
    "area_down": "area below the ring / (4 pi R_S^2) = 1 - alpha",
    "volume": "v = V/(4 pi R_S^3/3)",
    "total_mean_curvature": "m = M/(8 pi R_S)",
    "z_pole_up": "height of the upper pole above the ring's plane",
    "z_pole_down": "depth of the lower pole below the ring's plane",
    "kappa_ring": "k - c_s at the ring (P_Theta / r0)",
    "Q0_up": "P_R at the ring, upper half",
    "Q0_down": "P_R at the ring, lower half (mirrored)",
}


def quantities(system, y, ev):
    """Everything a pinned shape reports, and its residuals, at the system's precision."""
    b = system.b
    r0, cs = system.r0, system.cs
    tu, tl = ev.ends["up"].totals, ev.ends["down"].totals
    o_u, o_d = HALF_HEAD
    mu = (y[o_u + 1], y[o_d + 1])
    half = lambda t, i: t[i] / 2  # noqa: E731  (each half's totals are of the doubled half)
    scaling = sum((cs ** 2 + 2 * m) * half(t, pb.I_A) - 2 * cs * half(t, pb.I_M)
                  for m, t in zip(mu, (tu, tl))) * 4 * b.pi / r0
    q = {"force": -2 * b.pi * (y[o_u] + y[o_d]), "force_scaling": scaling,
         "energy": half(tu, pb.I_E) + half(tl, pb.I_E), "theta_ring": y[Y_ANGLE],
         "mu_up": mu[0], "mu_down": mu[1], "area_up": half(tu, pb.I_A),
         "area_down": half(tl, pb.I_A), "volume": half(tu, pb.I_V) + half(tl, pb.I_V),
         "total_mean_curvature": half(tu, pb.I_M) + half(tl, pb.I_M),
         "z_pole_up": tu[pb.I_Z], "z_pole_down": tl[pb.I_Z], "kappa_ring": y[Y_P0] / r0,
         "Q0_up": y[o_u], "Q0_down": y[o_d]}
    xs = system.split(y)
    H = []  # H at the ring and at every segment end of each half (0 on a solution)
    for name, h, x, m in zip(HALVES, system.halves, xs, mu):
        par = (m, b.zero, cs)
        states = [h.segment_start("eq", x)[0], *ev.ends[name].ends.values()]
        H.extend(abs(sv.gen.hamiltonian(*st, *par, b.sin, b.cos, b.q)[0]) for st in states)
    # the ring's force along the membrane holds the tension difference (docstring): the
    # one check that couples the halves (the others hold for each half on its own)
    balance = q["force"] * b.cos(y[Y_ANGLE]) - 2 * b.pi * r0 * (mu[1] - mu[0])
    res = {"matching": max(abs(v) for v in ev.residual),
           "hamiltonian": max(H),
           "force_agreement": abs(q["force"] - q["force_scaling"]),
           "tangential_balance": abs(balance)}
    return q, res


_DIGIT_KEYS = ("force", "energy", "theta_ring", "mu_up", "mu_down", "volume", "z_pole_up",
               "z_pole_down")


def agreement_digits(q1, q2, cap):
    """The digits (relative to max(|value|, 1)) in which two solves agree, worst of
    ``_DIGIT_KEYS``, at most ``cap``."""
    worst = cap
    for k in _DIGIT_KEYS:
        d = abs(q1[k] - q2[k])
        if d:
            worst = min(worst, float(-mpmath.log10(d / max(abs(q2[k]), 1))))
    return max(0.0, worst)


@dataclass(frozen=True, eq=False)  # compared and hashed by identity (values is a dict)
class PinnedShape:
    """A shape with a pinned ring at area fraction ``alpha`` (fixed area)."""

    cs: object
    r0: object
    alpha: object
    dps: int
    working_dps: int
    values: dict
    residuals: dict
    correct_digits: float
    seconds: float
    status: str
    success: bool
    notes: tuple = ()
    unknowns: tuple = field(default=(), repr=False, compare=False)
    # each half's dense profile at the working precision (numerics.profile.Profile, the
    # lower half mirrored: z up from the ring), () when not converged
    profiles: tuple = field(default=(), repr=False, compare=False)

    def plot(self, ax=None, **kwargs):
        """Draw the shape (``numerics.drawing.draw_pinned``; needs matplotlib)."""
        from .. import drawing  # the layer above (plotting only when asked)

        return drawing.draw_pinned(self, ax, **kwargs)

    def __getattr__(self, name):
        values = object.__getattribute__(self, "values")
        if name in values:
            return values[name]
        raise AttributeError(name)

    def to_dict(self) -> dict:
        out = {"constraint": CONSTRAINT, "cs": str(self.cs), "r0": str(self.r0),
               "area_fraction": str(self.alpha), "dps": self.dps,
               "converged": bool(self.success), "status": self.status}
        out.update({k: format_number(self.values[k], self.dps) for k in QUANTITY_KEYS
                    if k in self.values})
        cd = self.correct_digits
        out["correct_digits"] = None if cd != cd else f"{cd:.1f}"
        out["working_dps"] = self.working_dps
        out["residuals"] = {k: f"{float(v):.3e}" for k, v in self.residuals.items()}
        out["seconds"] = f"{self.seconds:.3f}"
        out["notes"] = list(self.notes)
        return out


def _tolerances(ctx, q, dps, r0):
    eps = ctx.mpf(10) ** (-dps)
    scale = max(1, abs(q["mu_up"]), abs(q["mu_down"]))
    force_tol = eps * max(1, abs(q["force"])) * max(1, 1 / r0) * 10
    return {"matching": eps, "hamiltonian": eps * scale * 100,
            "force_agreement": force_tol, "tangential_balance": force_tol * scale}


def solve_pinned(cs=0, r0=0.5, alpha="0.5", dps: int = 30, *, check_digits: bool = True,
                 guard: int | None = None, progress=None, throw: bool = True) -> PinnedShape:
    """The shape at ring radius ``r0`` with the fraction ``alpha`` of its area above the
    ring (a ring that lipids cannot pass; fixed area), to ``dps`` digits.

    The start is the mirror-symmetric shape at r0 (first passage of the sphere's curve),
    continued in alpha from 1/2 in double precision; then Newton at the working
    precision and, with ``check_digits``, an independent Newton at 10 more digits.
    Raises ``InputError`` on bad input and ``PinnedError`` (an ``ArithmeticError``, with
    ``.result``) when a stage fails and ``throw``; else the result says so (``success``
    False, ``status``, ``notes``)."""
    t0 = time.perf_counter()
    _c, csx, r0x, dps = pb.check_inputs(CONSTRAINT, cs, r0, dps)
    a = check_fraction(alpha)
    check_reach(r0x, a)
    sv.check_options(40, guard)
    say = progress or (lambda text: None)
    wp = dps + (sv.guard_digits(CONSTRAINT, float(r0x)) if guard is None else guard)
    try:
        y, layouts = symmetric_start(csx, r0x,
                                     progress=lambda v: say(f"continuation: r0 = {v:.6g}"))
        y, layouts = continue_in_fraction(csx, r0x, a, y, layouts, progress=say)
        J0 = _double_system(csx, r0x, a, layouts).jacobian(y)
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
        return _fail(cs, r0, a, dps, wp, t0, "continuation_failed", str(exc), throw)
    systems = {}

    def system_at(digits):
        if digits not in systems:
            systems[digits] = mp_system(csx, r0x, a, y, layouts, digits)
        return systems[digits][1]

    try:
        out = nt.newton_ladder(system_at, y, dps + 2, wp, J0, progress=say)
    except StepLimitError as exc:
        return _fail(cs, r0, a, dps, wp, t0, "integration_failed", str(exc), throw)
    if not out.converged:
        return _fail(cs, r0, a, dps, wp, t0, out.status, sv.MESSAGES[out.status], throw)
    ctx, system = systems[wp]
    q, res = quantities(system, out.x, out.evaluation)
    notes = []
    correct = math.nan
    if check_digits:
        say(f"digit check: an independent Newton at {wp + sv.CHECK_EXTRA_DIGITS} digits")
        ctx2, system2 = mp_system(csx, r0x, a, y, layouts, wp + sv.CHECK_EXTRA_DIGITS)
        try:
            out2 = nt.newton(system2, out.x, dps + 2 + sv.CHECK_EXTRA_DIGITS, out.jacobian)
        except StepLimitError:
            out2 = nt.NewtonOutcome(out.x, None, False, 0, "integration_failed", None)
        if out2.converged:
            q2, _ = quantities(system2, out2.x, out2.evaluation)
            correct = agreement_digits(q, q2, float(dps))
        else:
            notes.append("the higher-precision check did not converge")
            correct = 0.0
    status = verdict(q, res, _tolerances(ctx, q, dps, r0x.at(ctx)), correct, dps,
                     check_digits, notes)
    rnd = sv._rounding(dps)
    profiles = profiles_of(ctx, system, out.x, out.evaluation, dps)
    result = PinnedShape(cs=pb.exact_real("cs", cs), r0=pb.exact_real("r0", r0), alpha=a,
                         dps=dps, working_dps=wp, values={k: rnd(v) for k, v in q.items()},
                         residuals={k: float(v) for k, v in res.items()},
                         correct_digits=correct, seconds=time.perf_counter() - t0,
                         status=status, success=status == "converged", notes=tuple(notes),
                         unknowns=tuple(out.x), profiles=profiles)
    if throw and not result.success:
        raise PinnedError(result)
    return result


def verdict(q, res, tol, correct, dps, check_digits, notes) -> str:
    """The status of a two-half solve from its residuals (each within its tolerance) and
    its digit check; appends to ``notes`` what failed and a pole beyond the ring's
    plane (shared by ``solve_pinned`` and ``sliding_asymmetric``)."""
    failed = [k for k in res if not res[k] <= tol[k]]
    status = "converged"
    if failed:
        status = "residual_check_failed"
        notes.append("failed checks: " + ", ".join(failed))
    elif check_digits and correct < dps - 3:
        status = "digits_short"
    if min(q["z_pole_up"], q["z_pole_down"]) < 0:
        notes.append("a pole lies beyond the ring's plane (z_pole < 0): look at the profile, "
                     "it may cross itself (self-contact is not checked)")
    return status


def profiles_of(ctx, system, y, evaluation, dps) -> tuple:
    """Each half's dense profile (``Profile``) of the converged two-half unknowns y."""
    xs = system.split(y)
    return tuple(Profile(ctx, h, x, dps, evaluation.ends[name].totals)
                 for name, h, x in zip(HALVES, system.halves, xs))


class PinnedError(ArithmeticError):
    """A pinned-ring solve that did not converge; ``.result`` holds the failed result."""

    def __init__(self, result):
        self.result = result
        super().__init__(f"{result.status}: " + "; ".join(result.notes))


def _fail(cs, r0, a, dps, wp, t0, status, message, throw):
    nan = mpmath.mpf("nan")
    result = PinnedShape(cs=pb.exact_real("cs", cs), r0=pb.exact_real("r0", r0), alpha=a,
                         dps=dps, working_dps=wp, values=dict.fromkeys(QUANTITY_KEYS, nan),
                         residuals={}, correct_digits=0.0, seconds=time.perf_counter() - t0,
                         status=status, success=False, notes=(message,))
    if throw:
        raise PinnedError(result)
    return result


# -- the second variation of a pinned shape (no mirror symmetry) -----------------------

class _TwoHalfSpectrum:
    """The second variation on both halves of a pinned shape, for ``stability._sector``:
    psi on each half a Legendre series (``stability.Discretisation``, each half's form
    with its own tension), coupled at the ring -- psi = 0 on both (the surface keeps
    passing through the ring) and psi' continuous along the whole meridian, psi_up'(0) +
    psi_down'(0) = 0 (the lower half's arclength runs the other way) -- each pole
    regular, and for m = 0 each half's area kept at first order (the ring lets no lipid
    through).  K and M are the sums of the halves' (``Discretisation.matrices`` on each
    half's rows of the null space)."""

    def __init__(self, halves, ring="pinned"):
        self.halves = halves
        self.ring = ring

    def constraints(self, m, degree):
        blocks, areas = [], []
        for d in self.halves:
            rows = d.constraints(m, "odd", degree)[1:]  # all but psi(0) = 0 (added below)
            if m == 0:  # the area change of this half, at first order
                dA, _dV = st.sg.constraint_coefficients(*d._args(0))
                areas.append(d.values(degree)[0].T @ (d.weights * d._column(dA)))
                if self.ring == "pinned":  # each half keeps its area (odd: not there yet)
                    rows = np.vstack([rows, areas[-1]])
            blocks.append(rows)
        nu, nl = blocks[0].shape[1], blocks[1].shape[1]
        out = [np.hstack([blocks[0], np.zeros((len(blocks[0]), nl))]),
               np.hstack([np.zeros((len(blocks[1]), nu)), blocks[1]])]
        if m == 0 and self.ring == "sliding":  # lipids pass the ring: the total area kept
            out.append(np.concatenate([areas[0], areas[1]])[None, :])
        ring = [d._end_row(degree, 0, -1.0, k) for d in self.halves for k in (0, 1)]
        out.append(np.concatenate([ring[0], np.zeros(nl)])[None, :])  # psi_up(0) = 0
        out.append(np.concatenate([np.zeros(nu), ring[2]])[None, :])  # psi_down(0) = 0
        out.append(np.concatenate([ring[1], ring[3]])[None, :])  # psi' continuous
        return np.vstack(out), nu

    def eigenvalues(self, m, _parity, degree):
        B, nu = self.constraints(m, degree)
        Z = st.linalg.null_space(B)
        K = np.zeros((Z.shape[1], Z.shape[1]))
        M = np.zeros_like(K)
        for d, Zh in zip(self.halves, (Z[:nu], Z[nu:])):
            Kh, Mh = d.matrices(m, Zh, degree)
            K += Kh
            M += Mh
        return st.linalg.eigh((K + K.T) / 2, (M + M.T) / 2, eigvals_only=True)


# the tensions of a shape whose stability with a sliding ring is asked agree this well
# (relative to max(1, |mu|)): the spectrum is computed in double precision
SLIDING_TENSIONS = 1e-10


def pinned_stability(shape, m_max: int = 2, *, max_degree: int = 96, count: int = 4,
                     ring: str = "pinned"):
    """The lowest ``count`` eigenvalues of the second variation of a shape without mirror
    symmetry (``PinnedShape``, converged) for m = 0..m_max: one sector per m (parity
    "none"), the degree ladder and error estimate of ``stability.stability``.  Each
    half's form has its own tension.  ``ring``: "pinned", each half keeps its area
    (m = 0: lipids cannot pass); "sliding", only the total area is kept -- for a shape
    whose tensions agree (``sliding_asymmetric.solve_sliding_asymmetric``, or alpha =
    1/2), ``InputError`` otherwise.  A ``stability.Stability``."""
    m_max = st._check_int("m_max", m_max, 0, 20)
    max_degree = st._check_int("max_degree", max_degree, 16, 400)
    count = st._check_int("count", count, 1, 50)
    if ring not in ("pinned", "sliding"):
        raise pb.InputError("ring", "'pinned' or 'sliding'", ring)
    if not getattr(shape, "success", False) or not getattr(shape, "profiles", None):
        raise pb.InputError("shape", "a converged PinnedShape from solve_pinned", shape)
    if ring == "sliding" and not abs(float(shape.mu_up - shape.mu_down)) <= \
            SLIDING_TENSIONS * max(1.0, abs(float(shape.mu_up))):
        raise pb.InputError("ring", "'pinned' for a shape whose halves' tensions differ "
                            f"(mu_up - mu_down = {float(shape.mu_up - shape.mu_down):.3g}: "
                            "it is not an equilibrium of a sliding ring)", ring)
    degrees = [d for d in st.DEGREES if d < max_degree] + [max_degree]
    n_quad = 2 * max_degree + 16
    halves = [st.Discretisation(st.BaseShape(p, mu, 0, CONSTRAINT), n_quad)
              for p, mu in zip(shape.profiles, (shape.mu_up, shape.mu_down))]
    notes = [f"the shape: {n}" for n in shape.notes]
    for name, d in zip(HALVES, halves):
        neck = st.thinnest_neck(d)
        if neck is not None and neck[0] < st.THIN_NECK:
            notes.append(f"a neck of radius {neck[0]:.3g} on the {name} half: one series "
                         "per half may miss a mode localised there (the errors say so)")
    disc = _TwoHalfSpectrum(halves, ring)
    sectors, total, undecided, used = [], 0, 0, 0
    for m in range(m_max + 1):
        lam, err, deg = st._sector(disc, m, "none", degrees, count)
        used = max(used, deg)
        neg, near = int(np.sum(lam < -err)), int(np.sum(np.abs(lam) <= err))
        sectors.append(st.Sector(m, "none", tuple(lam), tuple(err), neg, near))
        total += neg * (1 if m == 0 else 2)
        undecided += near
        if near:
            notes.append(f"m = {m}: an eigenvalue within its discretisation error of zero")
    return st.Stability(tuple(sectors), used, total, None if undecided else total == 0,
                        tuple(notes))
