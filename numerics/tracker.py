"""The tracker of a double-precision pseudo-arclength continuation, one step at a time.

``Tracker`` follows one curve F(x, eta) = 0 of the shooting system in the plane of the
unknowns and the chart parameter eta (``Chart``: eta = ln r0, r0 or -ln(sqrt(2) - r0)
at fixed c_s, or eta = c_s at fixed r0): ``propose`` (secant predictor, chord corrector
on the system bordered with the arclength condition), ``accept`` (the checks against
jumping to another curve; folds counted), ``shrink``, ``maybe_relayout`` (the nodes at
their fractions of ell_p, more nodes on a stiff membrane).  The loop that drives it is
``continuation.Walk``; the sphere start and the node layouts are here too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import backends as bk
from . import linear
from . import newton as nt
from . import problem as pb
from . import shooting as sh


def eta_of_r0(r0: float, side: int) -> float:
    if side < 0:
        return math.log(r0)
    if side == 2:  # fixed area, stretched: the disc limit r0 -> sqrt(2)
        return -math.log(pb.SQRT2 - r0)
    return r0


def r0_of_eta(eta: float, side: int) -> float:
    if side < 0:
        return math.exp(eta)
    if side == 2:
        return pb.SQRT2 - math.exp(-eta)
    return eta

@dataclass(frozen=True)
class StepOptions:
    """Arclength steps of a continuation: the first, the largest, the smallest (below it
    the walk stalls) and the step limit."""

    ds0: float = 0.05
    ds_max: float = 0.3
    ds_min: float = 1e-7
    max_steps: int = 2000


DEFAULT_STEPS = StepOptions()
BASE_FRACTIONS = (0.4, 0.75)
# Consecutive secants (in the arclength weights) must not turn by more than ~45 degrees.
MIN_TANGENT_COSINE = 0.7
# The corrector's distance from the secant prediction per unit step (arclength weights):
# about curvature x step / 2 on a smooth curve; a point beyond this is rejected (shorter
# steps, the exact tangent): the corrector went far, perhaps to another curve (jumps near
# branch points are caught by the orientation, ``accept``).  Costs ordinary traces 15-40 %
# in refused steps; at 0.6, fixed area c_s = 3 did not finish in 10 minutes (not
# understood yet: a loop of refusals near the closing neck?).
MAX_CORRECTOR_DISTANCE = 0.35
# A change of orientation that persists down to this step is a branch point crossed.
BRANCH_POINT_DS = 1e-5
# The corrector keeps its Jacobian while each step shrinks the residual by this factor
# (a chord step costs one evaluation, a fresh exact Jacobian about three).
CHORD_CONTRACTION = 0.2
# A corrector whose residual exceeds this multiple of its smallest so far has diverged
# (the step is shortened).  Converging correctors never came near it on the traces
# measured: their residual falls, or rises at most ~10x for an iteration or two.
CORRECTOR_DIVERGED = 1e3
# Digits a segment may lose to the growth of perturbations in double precision.
FLOAT_GROWTH_DIGITS = 3.0


def default_layout(ell_p: float, s0: float, fractions=BASE_FRACTIONS) -> sh.Layout:
    return sh.Layout(tuple(f * ell_p for f in fractions), s0)


def fractions_for(x, constraint, base=BASE_FRACTIONS, digits=FLOAT_GROWTH_DIGITS):
    """Node fractions of ell_p for the current shape.

    On a stretched, tense membrane (fixed area, mu > 0) perturbations grow
    like exp(sqrt(mu) ell) across the flat discs (mu ~ 1/(2 rho_D^2) in the
    disc limit): nodes are spaced so each segment loses at most ``digits``.
    """
    ell_p = float(x[pb.X_ELL])
    lam = float(x[pb.X_LAM])
    rate = math.sqrt(lam) if (constraint == "area" and lam > 0) else 0.0
    growth = rate * ell_p / (digits * math.log(10.0))
    k = int(math.ceil(growth))
    if k + 1 <= len(base):
        return tuple(base)
    # grow the node count in jumps (a ladder of ratio ~1.5): every change of
    # layout restarts the secant, so it should happen rarely
    ladder = 2
    while ladder < k:
        ladder = int(math.ceil(ladder * 1.5))
    k = ladder
    return tuple((j + 1) / (k + 2) for j in range(k + 1))


# The nodes move when the last one is this far (relative) from its fraction of ell_p.
RELAYOUT_DRIFT = 0.08


def relayout_wanted(layout: sh.Layout, x, constraint, fractions=BASE_FRACTIONS):
    """The node fractions to move to (``relayout``), or None while ``layout`` still fits
    the shape x: the node count is right and the last node within RELAYOUT_DRIFT of
    its fraction of ell_p."""
    want = fractions_for(x, constraint, fractions)
    if len(want) != len(layout.nodes) or abs(
            layout.nodes[-1] / (want[-1] * float(x[pb.X_ELL])) - 1) > RELAYOUT_DRIFT:
        return want
    return None


def sphere_start(constraint, cs, fractions):
    """Unknowns and layout of the sphere r0 = 1 (exact)."""
    b = bk.FloatBackend()
    u = pb.sphere_unknowns(constraint, cs)
    par = pb.Params(constraint, cs)(u["lam"], 0.0)
    coefs = pb.pole_coefficients(u["c_p"], par, b.q)
    s0 = pb.pole_offset(coefs, 16, u["ell_p"], pb.pole_sensitivity_coefficients(u["c_p"], par))
    layout = default_layout(u["ell_p"], s0, fractions)
    x = [u["P0"], u["Q0"], u["lam"], u["c_p"], u["ell_p"]]
    kappa = 2.0 - cs
    p = u["lam"] if constraint == "volume" else 0.0
    for ell in layout.nodes[:-1]:  # sphere of radius 1: r = cos ell, Theta = ell + pi/2
        # Q on the sphere: -(p/2) r sin(ell) (not 0 unless p = 0: CHANGELOG.md)
        x.extend([math.cos(ell), ell + math.pi / 2, kappa * math.cos(ell),
                  -0.5 * p * math.cos(ell) * math.sin(ell)])
    system = sh.ShootingSystem(b, constraint, cs, 1.0, layout)
    res = b.norm(system.evaluate(x).residual)
    if not res < 1e-11:
        raise ArithmeticError(f"the sphere start is not a solution (residual {res:.2g})")
    return x, layout


def _states_at(system: sh.ShootingSystem, x, ells):
    """The states at arclengths ``ells`` on the shape x: each integrated from the start of
    the segment of the old layout that holds it (segment j covers [node j-1, node j], the
    equator's from 0, the pole's from ell_p - s0 back to the last node).  All in one
    compiled call where the backend has one (``batched``): at the disc extreme a
    relayout of ~1600 nodes took ~0.1 s so instead of ~2 s with scipy's dense output of
    every segment; else from each segment's dense output."""
    old = system.layout.nodes
    keys = system.segment_keys()
    bounds = [0.0, *old]

    def segment_of(ell):
        for j, key in enumerate(keys[:-1]):
            if bounds[j] <= ell <= bounds[j + 1]:
                return key
        return "pole"
    held = [segment_of(ell) for ell in ells]
    b = system.b
    if not b.batched:
        dense = {key: system.run_segment(key, x, dense=True)[1] for key in set(held)}
        return [list(dense[key](ell)) for key, ell in zip(held, ells)]
    starts = [system.segment_start(key, x) for key in held]
    out = [list(y0) if float(t0) == ell else None for (y0, t0, _), ell in zip(starts, ells)]
    todo = [i for i, v in enumerate(out) if v is None]
    if todo:
        ends, _ = b.integrate_interior([starts[i][0] for i in todo],
                                       np.array([float(starts[i][1]) for i in todo]),
                                       np.array([float(ells[i]) for i in todo]), system._par(x))
        for i, row in zip(todo, ends):
            out[i] = list(row)
    return out


def relayout(system: sh.ShootingSystem, x, fractions=None, nodes=None):
    """Move the nodes to fixed fractions of the current ell_p (after a large change), or
    to the given absolute ``nodes``; returns (x, layout) of the same shape."""
    b = system.b
    ell_p = float(x[pb.X_ELL])
    new_nodes = tuple(nodes) if nodes is not None else tuple(f * ell_p for f in fractions)
    xn = list(x[:sh.N_HEAD])
    for st in _states_at(system, x, new_nodes[:-1]):
        xn.extend(st[i] for i in pb.DYNAMIC)
    coefs = pb.pole_coefficients(x[pb.X_CP], system._par(x), b.q)
    s0 = pb.pole_offset(coefs, b.digits + 1, ell_p,
                        pb.pole_sensitivity_coefficients(x[pb.X_CP], system._par(x)))
    return xn, sh.Layout(new_nodes, s0)


class Chart:
    """The continuation parameter eta and the (r0, c_s) it stands for.

    kind "r0": eta is a function of r0 (``side``: -1 ln r0, 1 r0, 2 -ln(sqrt2 - r0)),
    c_s fixed; kind "cs": eta = c_s, r0 fixed.
    """

    def __init__(self, kind: str, *, r0: float = 1.0, cs: float = 0.0, side: int = -1):
        if kind not in ("r0", "cs"):
            raise ValueError(f"kind: expected 'r0' or 'cs', got {kind!r}")
        self.kind, self.r0, self.cs, self.side = kind, r0, cs, side

    def params(self, eta: float) -> tuple[float, float]:
        if self.kind == "r0":
            return r0_of_eta(eta, self.side), self.cs
        return self.r0, eta

    def eta(self, value: float) -> float:
        return eta_of_r0(value, self.side) if self.kind == "r0" else value

    def value(self, eta: float) -> float:
        return self.params(eta)[0 if self.kind == "r0" else 1]

    def dvalue_deta(self, eta: float) -> float:
        """d r0 / d eta (kind "r0") or d c_s / d eta (= 1)."""
        if self.kind == "cs" or self.side == 1:
            return 1.0
        return math.exp(eta) if self.side < 0 else math.exp(-eta)


class Tracker:
    """Pseudo-arclength continuation in double precision along one curve F(x, eta) = 0.

    ``propose()`` returns the next point (secant predictor, Newton corrector on the
    system augmented with the arclength condition; natural continuation for the first
    step and after every change of node layout) or None when the step has fallen
    below ``ds_min`` (``message`` says where); ``accept(y)`` takes it, adapts the
    step, counts folds (sign changes of d eta/ds) and moves or adds nodes.
    A rejected proposal is followed by ``shrink()``.
    """

    def __init__(self, constraint, chart: Chart, x, layout, eta, direction, *,
                 fractions=BASE_FRACTIONS, steps: StepOptions = DEFAULT_STEPS):
        self.b = bk.FloatBackend()
        self.constraint, self.chart, self.fractions = constraint, chart, fractions
        self.layout = layout
        self.y = np.array(list(x) + [eta])
        self.direction = direction
        self.ds, self.ds_max, self.ds_min = steps.ds0, steps.ds_max, steps.ds_min
        self.tangent = None
        self.w = None
        self.folds = 0
        self.fold_values = []  # chart value (r0 or c_s) at each fold, from the step before
        self.message = ""
        self.last_iterations = 0
        self.y_predicted = None  # the last secant prediction (the corrector's start)
        self.tangent_is_exact = False
        self.jumps_avoided = 0  # steps rejected for a corrector far from its prediction
        self.corrector_orientation = 0  # sign of the last converged corrector's det
        self.orientation = 0  # of the last accepted step (0: none yet, or a new layout)
        self.branch_points = []  # chart values where the orientation changed at ds_min

    def system(self, eta, layout=None):
        r0, cs = self.chart.params(eta)
        return sh.ShootingSystem(self.b, self.constraint, cs, r0, layout or self.layout)

    @property
    def value(self) -> float:
        return self.chart.value(self.y[-1])

    def _corrector(self, y_pred, max_iter=12):
        """Newton on F(x, eta) = 0 and (w tangent) . (w (y - y_pred)) = 0."""
        tangent, w = self.tangent, self.w
        y = np.array(y_pred, dtype=float)
        n = len(y) - 1
        J = None
        last = first = np.inf
        for it in range(1, max_iter + 1):
            try:
                system = self.system(y[n])
                ev = system.evaluate(list(y[:n]))
                F = np.array(ev.residual + [float(np.dot(w * tangent, w * (y - y_pred)))])
                if not np.all(np.isfinite(F)):
                    return None, it
                fn = np.max(np.abs(F))
                if fn > CORRECTOR_DIVERGED * first:
                    # diverging: the next linearisation, at a state far off the curve,
                    # would cost up to 100 converging ones (DOP853 on a blowing-up
                    # trajectory; measured 15 s of a 64 s continuation at the disc)
                    return None, it
                first = min(first, fn)
                if fn < 1e-10 * max(1.0, float(np.max(np.abs(y)))):
                    self.corrector_orientation = J.det_sign() if J is not None else 0
                    return y, it
                # chord: keep the Jacobian while it contracts the residual well
                if J is None or fn > CHORD_CONTRACTION * last:
                    Jx, Jeta = self.linearisation(system, y)
                    J = linear.Factor(linear.bordered(Jx, Jeta, w * w * tangent))
                last = fn
                dy = J.solve(-F)
            except (ArithmeticError, ValueError, OverflowError, np.linalg.LinAlgError):
                return None, it
            y = y + dy
            if np.max(np.abs(dy) / np.maximum(1.0, np.abs(y))) < 1e-11:
                self.corrector_orientation = J.det_sign()
                return y, it
        return None, max_iter

    def linearisation(self, system, y):
        """(dF/dx, dF/d eta) at y = (x, eta), from the variational equations."""
        name = "r0" if self.chart.kind == "r0" else "cs"
        _ev, J, extra = system.linearise(list(y[:-1]), extra=(name,))
        return J, extra[name] * self.chart.dvalue_deta(y[-1])

    def natural(self, x, eta, max_iter=15):
        """Newton at fixed eta (double precision)."""
        return nt.newton(self.system(eta), list(x), 10.5, max_iter=max_iter)

    def exact_tangent(self):
        """The tangent at the current point: the null vector of [F_x, F_eta] (bordered with
        the current tangent, which also orients it), in the arclength weights; the
        current tangent if the linearisation fails."""
        t = self.tangent_at(self.y)
        return self.tangent if t is None else t

    def tangent_at(self, y):
        """The unit tangent (arclength weights) at a point y of the curve, oriented along
        the current tangent (bordered with it); None if the linearisation fails."""
        try:
            system = self.system(y[-1])
            Jx, Jeta = self.linearisation(system, y)
            w = self.w
            rhs = np.zeros(len(y))
            rhs[-1] = 1.0
            t = linear.Factor(linear.bordered(Jx, Jeta, w * w * self.tangent)).solve(rhs)
            t = np.asarray(t, dtype=float) / np.linalg.norm(w * t)
        except (ArithmeticError, ValueError, OverflowError, np.linalg.LinAlgError):
            return None
        if not np.all(np.isfinite(t)):
            return None
        return t if float(np.dot(w * t, w * self.tangent)) >= 0 else -t

    def _use_exact_tangent(self):
        """Replace the secant by the exact tangent at the current point (once per point).
        Where the two point different ways in eta the point lies just past a fold that
        the secant stepped over: it is counted here."""
        if self.tangent_is_exact:
            return
        t = self.exact_tangent()
        if np.sign(t[-1]) != np.sign(self.tangent[-1]) and self.tangent[-1] != 0:
            self.folds += 1
            self.fold_values.append(self.value)
        self.tangent, self.tangent_is_exact = t, True

    def shrink(self) -> bool:
        self.ds /= 2
        if self.ds < self.ds_min:
            self.message = (f"continuation step fell below {self.ds_min:g} at "
                            f"{self.chart.kind} = {self.value:.6g}")
            return False
        return True

    def propose(self):
        """The next point, or None after a failed try (then call ``shrink``)."""
        self.y_predicted = None
        if self.tangent is None:
            eta_try = self.y[-1] + self.direction * self.ds
            out = self.natural(self.y[:-1], eta_try)
            if not out.converged:
                return None
            self.last_iterations = out.iterations
            return np.array([float(v) for v in out.x] + [eta_try])
        # arclength in relative units: unknowns that grow (mu ~ 1/rho_D^2 in
        # the disc limit) must not stall the step in r0
        self.y_predicted = self._quadratic_prediction()
        if self.y_predicted is None:
            self.y_predicted = self.y + self.ds * self.tangent
        y_new, its = self._corrector(self.y_predicted)
        self.last_iterations = its
        return y_new

    def _quadratic_prediction(self):
        """On the disc chart (fixed area, stretched: the unknowns grow like powers of
        rho_D, exponentially in eta), the parabola through the last three points on this
        layout, at the step ds past the current one (in the arclength weights); None
        elsewhere or without three points.  The secant's error there is O(curvature
        ds^2) with a curvature that grows towards the disc: the corrector's first
        residual reached 1e3-1e4 and took 6-8 iterations a step."""
        if self.chart.side != 2 or self.chart.kind != "r0":
            return None
        back = getattr(self, "_back", ())
        if len(back) < 2 or any(len(p) != len(self.y) for p in back):
            return None
        p0, p1, p2 = back[-2], back[-1], self.y
        w = self.w
        d1 = float(np.linalg.norm(w * (p1 - p0)))
        d2 = float(np.linalg.norm(w * (p2 - p1)))
        if not (d1 > 0 and d2 > 0):
            return None
        s0, s1, s = -(d1 + d2), -d2, self.ds  # p2 at 0
        l0 = (s - s1) * s / ((s0 - s1) * s0)
        l1 = (s - s0) * s / ((s1 - s0) * s1)
        l2 = (s - s0) * (s - s1) / (s0 * s1)
        return l0 * p0 + l1 * p1 + l2 * p2

    def interpolate(self, y_new, eta_t):
        """The start for Newton at eta_t between the current point and the proposal
        y_new: on the disc chart the parabola in eta through the point before, the
        current one and y_new (the linear interpolant took 15 Newton iterations at rho_D
        = 1e-4, 3.7 s); None elsewhere (the walk interpolates linearly)."""
        if self.chart.side != 2 or self.chart.kind != "r0":
            return None
        back = getattr(self, "_back", ())
        if not back or len(back[-1]) != len(self.y) or len(y_new) != len(self.y):
            return None
        p0, p1, p2 = back[-1], self.y, y_new
        e0, e1, e2 = p0[-1], p1[-1], p2[-1]
        if not (e0 != e1 and e1 != e2 and e0 != e2):
            return None
        l0 = (eta_t - e1) * (eta_t - e2) / ((e0 - e1) * (e0 - e2))
        l1 = (eta_t - e0) * (eta_t - e2) / ((e1 - e0) * (e1 - e2))
        l2 = (eta_t - e0) * (eta_t - e1) / ((e2 - e0) * (e2 - e1))
        return (l0 * p0 + l1 * p1 + l2 * p2)[:-1]

    def accept(self, y_new) -> bool:
        """Take the point; False if it is rejected (the corrector ran away)."""
        # arclength weights: relative change of the five head unknowns and eta;
        # node states (boundary-layer tails that change exponentially) get none
        w = np.zeros(len(y_new))
        w[:sh.N_HEAD] = 1.0 / np.maximum(1.0, np.abs(y_new[:sh.N_HEAD]))
        w[-1] = 1.0
        new_tangent = y_new - self.y
        with np.errstate(all="ignore"):
            new_tangent /= np.linalg.norm(w * new_tangent)
        if not np.all(np.isfinite(new_tangent)):
            return False
        if self.tangent is not None and self.y_predicted is not None:
            # the corrector's distance from the predictor, per unit step: the secant
            # predictor's error is O(curvature ds^2); far more means the corrector went to
            # another curve (near a branch point the curves pass within less than a step)
            dist = float(np.linalg.norm(w * (y_new - self.y_predicted))) / self.ds
            self.y_predicted = None
            if dist > MAX_CORRECTOR_DISTANCE:
                # shorter steps; and the secant, which may itself be off by that angle
                # where the curve bends sharply (dist/ds then stays at the angle however
                # short the step), is replaced by the exact tangent at the point
                self._use_exact_tangent()
                self.jumps_avoided += 1
                return False
        # the orientation det [F_x F_eta; t] keeps its sign along a smooth curve (through
        # folds too) and changes it where the path crosses a branch point -- or jumps
        # between the two curves that pass close to one (Allgower and Georg, Introduction
        # to Numerical Continuation Methods, Sec. 8.1): shorter steps, until the step is
        # so short that the crossing is real
        orientation = self.corrector_orientation
        self.corrector_orientation = 0
        if orientation and self.orientation and orientation != self.orientation:
            if self.ds > BRANCH_POINT_DS:
                self._use_exact_tangent()
                self.jumps_avoided += 1
                return False
        if self.tangent is not None and float(np.dot(w * new_tangent, w * self.tangent)) < \
                MIN_TANGENT_COSINE:
            # the secant turned sharply: the corrector jumped (onto the far side of a
            # fold and back along the curve, or to another curve) -- shorter step
            return False
        if orientation and self.orientation and orientation != self.orientation:
            self.branch_points.append(self.chart.value(y_new[-1]))
        if orientation:
            self.orientation = orientation
        self.w = w
        self.folded = (self.tangent is not None
                       and np.sign(new_tangent[-1]) != np.sign(self.tangent[-1]))
        if self.folded:
            self.folds += 1
            self.fold_values.append(self.value)
        self.tangent = new_tangent
        self.tangent_is_exact = False
        self.y_before = self.y
        back = [p for p in getattr(self, "_back", ()) if len(p) == len(self.y)]
        self._back = (back + [self.y])[-2:]  # the points before y_new, on this layout
        self.y = y_new
        its = self.last_iterations
        if its <= 5:
            self.ds = min(self.ds * 1.6, self.ds_max)
        elif its >= 9:
            self.ds /= 1.5
        return True

    def maybe_relayout(self):
        """Keep the nodes at their fractions of ell_p when ell_p has moved, and add
        nodes when the membrane gets stiff (restarts with a natural step)."""
        want = relayout_wanted(self.layout, self.y[:-1], self.constraint, self.fractions)
        if want is not None:
            old = self.layout
            xn, self.layout = relayout(self.system(self.y[-1], old), list(self.y[:-1]), want)
            self._back = ()  # points on the old nodes: no parabola through them
            self.direction = float(np.sign(self.tangent[-1])) or self.direction
            y_new = np.array(xn + [self.y[-1]])
            self.tangent = None
            self.orientation = 0  # another system: its determinant is not comparable
            # keep the secant: the previous point re-expressed on the new nodes (a restart
            # with a natural step would lose the direction along the curve, e.g. right
            # after the secant stepped across a fold; and at the disc, where nodes are
            # added every ~20 steps, a natural step took 9-15 Newton iterations)
            w = np.zeros(len(y_new))  # the weights: head unknowns and eta only
            w[:sh.N_HEAD], w[-1] = self.w[:sh.N_HEAD], self.w[-1]
            try:
                xp, _ = relayout(self.system(self.y_before[-1], old),
                                  list(self.y_before[:-1]), nodes=self.layout.nodes)
                t = y_new - np.array(xp + [self.y_before[-1]])
                t /= np.linalg.norm(w * t)
                if np.all(np.isfinite(t)):
                    self.tangent, self.w = t, w
            except (ArithmeticError, ValueError):
                pass
            self.y = y_new
