"""Pseudo-arclength continuation in r0 or c_s, in double precision: the loop and the
paths the solver asks for.

The branch is followed in the plane of the shooting unknowns and the
continuation parameter eta: eta = ln r0 on the constricted side, where the
neck shrinks geometrically; eta = -ln(sqrt(2) - r0) for fixed area on the
stretched side, where the unknowns grow like powers of rho_D ~ sqrt(2) - r0;
eta = r0 for fixed volume on the stretched side (``tracker.Chart``).  One step
is ``tracker.Tracker``'s; ``Walk`` is the loop every curve runs on.  ``follow_to``
stops at the first passage through the requested r0 and hands the unknowns (and
the node layout) to the high-precision Newton; ``follow_cs`` continues in c_s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import newton as nt
from . import problem as pb
from . import shooting as sh
from .tracker import (  # noqa: F401  (the tracker's names, re-exported: the public face)
    BASE_FRACTIONS,
    DEFAULT_STEPS,
    MIN_TANGENT_COSINE,
    Chart,
    StepOptions,
    Tracker,
    eta_of_r0,
    fractions_for,
    r0_of_eta,
    relayout,
    relayout_wanted,
    sphere_start,
)


@dataclass
class ContinuationPoint:
    r0: float
    x: list
    layout: sh.Layout


@dataclass
class ContinuationOutcome:
    success: bool
    message: str
    point: ContinuationPoint | None
    folds: int  # folds passed before the first passage
    steps: int
    path: list  # (r0, x) of every accepted point
    layouts: list = None  # the node layout of each path point (x depends on it)

def follow_to(constraint, cs, r0_target, *, fractions=BASE_FRACTIONS,
              steps: StepOptions = DEFAULT_STEPS, progress=None) -> ContinuationOutcome:
    """Follow the branch from the sphere to the first passage through r0_target."""
    x, layout = sphere_start(constraint, cs, fractions)
    if r0_target == 1.0:
        return ContinuationOutcome(True, "sphere", ContinuationPoint(1.0, x, layout), 0, 0,
                                   [(1.0, x)], [layout])
    side = -1 if r0_target < 1.0 else (2 if constraint == "area" else 1)
    chart = Chart("r0", cs=cs, side=side)
    eta_t = chart.eta(r0_target)
    eta = chart.eta(1.0)
    tr = Tracker(constraint, chart, x, layout, eta, 1.0 if eta_t > eta else -1.0,
                 fractions=fractions, steps=steps)
    r_max = pb.SQRT2 if constraint == "area" else pb.MAX_R0_VOLUME

    def out_of_range(tr):
        if 0 < tr.value < r_max:
            return None
        # the branch left the range where shapes exist (fixed volume: past r0 = 3 the
        # profile self-intersects badly) without passing r0
        turned = turns(tr.fold_values)
        turned = "turns near r0 = " + turned if turned else "has no turn"
        return (f"the branch from the sphere {turned}"
                f" and leaves the range 0 < r0 < {r_max:g} without reaching r0 = "
                f"{r0_target:g}")

    return _follow(tr, r0_target, steps.max_steps, progress, out_of_range,
                   "continuation could not leave the sphere")


def turns(values) -> str:
    """The turns of a continuation as a message quotes them: the value at the step where
    the orientation flipped is within a step of the fold (measured: 2e-3 and 4e-3 off the
    refined folds at fixed area c_s = 3 and fixed volume c_s = 2.4), so two digits, and
    where the refined folds are."""
    if not values:
        return ""
    return (", ".join(f"{v:.2g}" for v in values) + " (the steps where the curve turned; "
            "`ringvesicle branches` refines the folds)")


# Below this c_s the curve through the sphere reaches r0 -> 0 without folds (the paper's
# Tables I and IV: folds appear above 2.7 for fixed area, above 2.25 for fixed volume).
CS_SIMPLE = 2.0


def follow_max_constriction(constraint, cs, r0, progress=None) -> ContinuationOutcome:
    """The curve that reaches r0 -> 0, at r0 (< 1): the sphere's curve at c_s =
    min(c_s, CS_SIMPLE), continued in c_s at fixed r0 to the requested c_s."""
    cs_lo = min(cs, CS_SIMPLE)
    out = follow_to(constraint, cs_lo, r0, progress=progress)
    if out.success and cs != cs_lo:
        out = follow_cs(constraint, r0, cs_lo, cs, out.point.x, out.point.layout)
    return out


def follow_cs(constraint, r0, cs_from, cs_to, x, layout, *, fractions=BASE_FRACTIONS,
              steps: StepOptions = DEFAULT_STEPS) -> ContinuationOutcome:
    """Continue a solution (x, layout) at fixed r0 in c_s, from cs_from to cs_to."""
    chart = Chart("cs", r0=r0)
    tr = Tracker(constraint, chart, x, layout, float(cs_from), 1.0 if cs_to > cs_from else -1.0,
                 fractions=fractions, steps=steps)

    def out_of_range(tr):
        return None if abs(tr.value) <= 50 else f"c_s left |c_s| <= 50 (turns at " \
            f"{tr.fold_values})"

    return _follow(tr, float(cs_to), steps.max_steps, None, out_of_range,
                   "continuation in c_s could not start")


@dataclass
class Ending:
    """Why a ``Walk`` stopped.

    ``kind``: "stalled" (the step fell below its minimum; ``rejected``: after a point
    the tracker refused, else after a corrector that failed), "error" (one of the
    exceptions the walk was told to catch, ``message`` its text), "steps" (the step
    limit) or "reached" (a proposal crossed the target, and ``x`` is the solution there).
    """

    kind: str
    message: str = ""
    rejected: bool = False
    x: list | None = None


class Walk:
    """The continuation loop: every curve followed in double precision runs on it (the
    sphere's curve to a requested r0, the continuation in c_s, the traced branches, the
    limit-shape families, the fold curves).

    The stepper (a ``Tracker``, or ``fold_curves.FoldTracker`` on the extended system)
    offers ``propose()`` (a corrected point or None), ``accept(point)`` (False: refused),
    ``shrink()`` (False: the step fell below its minimum; ``message`` says where) and
    ``maybe_relayout()``; with a ``target`` also ``y``, ``chart``, ``natural`` and ``ds``.

    Iterating yields the tracker after each accepted point (``tracker.y``); the nodes
    are moved (``Tracker.maybe_relayout``) when the next point is asked for, so a
    consumer sees each point on the layout it was computed on, and stops by leaving
    the loop (its own stop conditions, ``numerics.branches.stops``).  When the loop
    ends by itself, ``ending`` says why.  ``target``: a chart value; a proposal that
    crosses it ends the walk with the solution there (Newton at fixed parameter from
    the linear interpolant; if that fails the step is halved and the walk goes on).
    ``errors``: exception types that end the walk (kind "error") instead of
    propagating.  The design follows BifurcationKit's ``ContIterable`` (the iterator
    over continuation states, with events and stops outside the stepping).
    """

    def __init__(self, tracker: Tracker, max_steps: int, *, target=None, errors=()):
        self.tracker, self.max_steps, self.target = tracker, max_steps, target
        self.errors = tuple(errors)
        self.steps = 0
        self.ending = Ending("steps", f"{max_steps} steps taken")

    def _crosses(self, y_new, eta_t) -> bool:
        e0, e1 = self.tracker.y[-1], y_new[-1]
        return (e0 - eta_t) * (e1 - eta_t) <= 0

    def _turns_past(self, y_new, eta_t) -> str:
        """Why the step to y_new cannot be trusted with the target: "" if it can.

        A step that turns (passes a fold: the eta-slope at its end runs against the one
        at its start) went further between its ends than either, so a target beyond the
        start may have been crossed twice, unseen by the ends (fixed area c_s = 3: the
        step from r0 = 0.5586 to 0.5526 went round the fold at 0.55033 and stepped over
        r0 = 0.551).  The slope at the end is known from the secant when the step ran
        back, else computed (one linearisation) when the target is within the step's
        arclength of its end (eta moves by at most that: its weight is 1 in the unit
        tangent) or crossed -- not within its secant's eta, which is short when the step
        went round the fold and nearly back (fixed volume c_s = 2.5, r0 = 0.5001, the fold
        at 0.50008).  The excursion is estimated by the parabolas through the
        start's value and slope and the end's value or slope (the larger); the target
        counts as reached within twice that, and a passage inside a turning step is not
        solved either (Newton from the linear interpolant may land past the fold).
        Shorter steps resolve both."""
        tr = self.tracker
        if tr.tangent is None or tr.w is None:
            return ""
        e0, e1, t0 = tr.y[-1], y_new[-1], tr.tangent[-1]
        if t0 == 0 or (eta_t - e0) * t0 <= 0:  # the target is not ahead of the start
            return ""
        crosses = self._crosses(y_new, eta_t)
        length = float(np.linalg.norm(tr.w * (y_new - tr.y)))
        if not length > 0:
            return ""
        bend = abs(e1 - e0 - t0 * length)  # the parabola through the end: eta'' L^2 / 2
        excursions = []
        if (e1 - e0) * t0 < 0:  # ran back (then bend >= |t0| L > 0)
            excursions.append(t0 * t0 * length ** 2 / (4 * bend))
        elif crosses or abs(eta_t - e1) < length:  # |d eta/ds| <= 1: within reach
            t = tr.tangent_at(y_new)
            if t is None or t[-1] * t0 >= 0:
                return ""
            excursions.append(t0 * t0 * length / (2 * abs(t[-1] - t0)))
            if bend > 0:
                excursions.append(t0 * t0 * length ** 2 / (4 * bend))
        else:
            return ""
        if crosses:
            return "a turning step crosses the target"
        if abs(eta_t - e0) <= 2 * max(excursions):
            return "a turning step may pass the target twice"
        return ""

    def _solve_at(self, y_new, eta_t):
        """The solution at eta_t between the current point and y_new, or None."""
        tr = self.tracker
        guess = getattr(tr, "interpolate", None)
        guess = guess(y_new, eta_t) if guess is not None else None
        if guess is None:
            e0, e1 = tr.y[-1], y_new[-1]
            t = (eta_t - e0) / (e1 - e0) if e1 != e0 else 1.0
            guess = (1 - t) * tr.y[:-1] + t * y_new[:-1]
        out = tr.natural(list(guess), eta_t)
        return [float(v) for v in out.x] if out.converged else None

    def __iter__(self):
        tr = self.tracker
        eta_t = None if self.target is None else tr.chart.eta(self.target)
        while self.steps < self.max_steps:
            self.steps += 1
            try:
                y_new = tr.propose()
                if y_new is not None and eta_t is not None and \
                        self._turns_past(y_new, eta_t):
                    if not tr.shrink():
                        self.ending = Ending("stalled", tr.message + " (the target lies "
                                             "at a fold, closer than the step resolves)")
                        return
                    continue
                if y_new is not None and eta_t is not None and self._crosses(y_new, eta_t):
                    x = self._solve_at(y_new, eta_t)
                    if x is not None:
                        self.ending = Ending("reached", x=x)
                        return
                    tr.ds /= 2
                    continue
                accepted = y_new is not None and tr.accept(y_new)
            except self.errors as exc:
                self.ending = Ending("error", str(exc))
                return
            if not accepted:
                if not tr.shrink():
                    self.ending = Ending("stalled", tr.message, rejected=y_new is not None)
                    return
                continue
            yield tr
            tr.maybe_relayout()


def _fitted_layout(tr: Tracker, x, target):
    """(x, layout) at the target with the nodes the shape there wants: the walk moves
    the nodes after each accepted point, and the last step to the target can outrun
    them (fixed area, c_s = 0.5, r0 = 1.40 on the disc chart: 9 nodes where 13 were
    wanted, the double Jacobian 5x less accurate).  Moved and Newton at the target
    (double precision); unchanged where the layout fits or that fails."""
    if tr.chart.kind != "r0":
        return x, tr.layout
    want = relayout_wanted(tr.layout, x, tr.constraint, tr.fractions)
    if want is None:
        return x, tr.layout
    eta = tr.chart.eta(target)
    try:
        xn, layout = relayout(tr.system(eta), list(x), want)
        out = nt.newton(tr.system(eta, layout), xn, 12.0, max_iter=15)
    except (ArithmeticError, ValueError, np.linalg.LinAlgError):
        return x, tr.layout
    if not out.converged:
        return x, tr.layout
    return [float(v) for v in out.x], layout


def _follow(tr: Tracker, target, max_steps, progress, out_of_range, no_start):
    """Step ``tr`` to the first passage through chart value ``target``."""
    path = [(tr.value, [float(v) for v in tr.y[:-1]])]
    layouts = [tr.layout]
    walk = Walk(tr, max_steps, target=target)

    def outcome(success, message, point=None):
        return ContinuationOutcome(success, message, point, tr.folds, walk.steps, path,
                                   layouts)

    for _ in walk:
        path.append((tr.value, [float(v) for v in tr.y[:-1]]))
        layouts.append(tr.layout)
        if progress:
            progress(tr.value)
        why = out_of_range(tr)
        if why:
            return outcome(False, why)
    end = walk.ending
    if end.kind == "reached":
        x, layout = _fitted_layout(tr, end.x, target)
        path.append((target, x))
        layouts.append(layout)
        return outcome(True, "reached", ContinuationPoint(target, x, layout))
    if end.kind == "steps":
        return outcome(False, "branch did not reach the target (step limit)")
    if end.rejected:  # the corrector ran away: the point was rejected
        return outcome(False, "continuation diverged")
    msg = no_start if tr.tangent is None and len(path) == 1 else end.message
    if tr.fold_values:
        msg += ", after turning near " + turns(tr.fold_values)
    return outcome(False, msg)
