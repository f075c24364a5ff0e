"""Folds, events and energy crossings of a traced branch, refined at the working precision.

The double-precision path of ``numerics.branches`` brackets each feature
between path points; here it is refined with Newton at wp = dps + guard
digits (``solver.guard_digits``) on the same multiple-shooting system:

* near a fold r0 is a bad parameter, so the branch is parametrised by the
  head unknown x_k that changes most between the bracketing points
  (``shooting.FixedUnknownSystem``: x_k held, r0 solved for).  The fold is the
  extremum of r0(x_k), found by successive parabolic interpolation.  r0 at
  the extremum is insensitive to the error d in its location (it moves by
  O(d^2)), so the fold r0 comes out to the working precision once d is
  below about 10^(-wp/2);
* an event (theta_dot0 = 0, z(l_p) = 0) is a zero of its function of x_k,
  found by the secant method from the bracket;
* an energy crossing is a zero of h_B(piece i) - h_B(piece j) at fixed r0
  (secant in r0; each value two solves at fixed r0, one per piece).

``digits`` of a result is -log10 of the last change of the refined r0 (an event: of
the next secant correction), capped at dps: a convergence estimate, not a
precision-doubling check (``derivations.tables --check`` is one).
"""

from __future__ import annotations

from .. import backends as bk
from .. import continuation as co
from .. import newton as nt
from .. import problem as pb
from .. import shooting as sh
from .. import solver as sv
from ..profile import Profile
from .points import BranchPoint, Kind, point_quantities

# quantities of the shape at a refined fold or event (at the working precision)
RESULT_KEYS = ("energy", "force", "theta_dot0", "theta_ddot0", "mu", "p", "ell_p", "area",
               "volume", "z_pole")


class RefineError(ArithmeticError):
    """A refinement step did not converge."""


def _head_index(a, b) -> int:
    """Head unknown that changes most (relative) from point a to point b."""
    best, k = -1.0, 0
    for i in range(sh.N_HEAD):
        d = abs(b.x[i] - a.x[i]) / max(1.0, abs(b.x[i]))
        if d > best:
            best, k = d, i
    return k


class _Parametrised:
    """Solves at fixed x_k (r0 free) at the working precision, on one node layout."""

    def __init__(self, constraint, cs, dps, seed_point, k):
        self.dps, self.k = dps, k
        self.wp = dps + sv.guard_digits(constraint, seed_point.r0)
        self.ctx, self.base = sv.mp_system(constraint, cs, seed_point.r0, seed_point.x,
                                            seed_point.layout.nodes, self.wp)
        self.layout = seed_point.layout
        self.J = None
        self.solved = []  # (v, r0, q, y)

    def y_of(self, point):
        y = list(point.x)
        y[self.k] = point.r0
        return y

    def solve(self, v, y_guess):
        ctx = self.ctx
        system = sh.FixedUnknownSystem(self.base, self.k, v)
        out = nt.newton(system, y_guess, self.dps + 2, self.J, max_iter=30)
        if not out.converged:
            raise RefineError(f"Newton at x_{self.k} = {float(v):.12g}: {out.status}")
        self.J = out.jacobian
        x, r0 = system.split(out.x)
        q = sv.shape_quantities(ctx, self.base.at_r0(r0), x, out.evaluation)
        self.solved.append((ctx.mpf(v), r0, q, list(out.x)))
        return r0, q, list(out.x)

    def split_head(self, solved):
        """Head unknowns (P0, Q0, lam, c_p, ell_p) of a solved entry."""
        v, _r0, _q, y = solved
        head = [float(t) for t in y[:sh.N_HEAD]]
        head[self.k] = float(v)
        return head

    def guess(self, v):
        """Linear interpolation in v between the two nearest solved points."""
        pts = sorted(self.solved, key=lambda s: abs(s[0] - v))[:2]
        if len(pts) == 1 or pts[0][0] == pts[1][0]:
            return list(pts[0][3])
        (v0, _r0, _q0, y0), (v1, _r1, _q1, y1) = pts
        t = (v - v0) / (v1 - v0)
        return [a + t * (b - a) for a, b in zip(y0, y1)]


def illinois(f, a, b, fa, fb, done, max_iter):
    """Regula falsi, Illinois variant, on a bracket [a, b] (fa fb < 0): the end kept twice
    running has its value halved.  ``done(a, b, f_new)`` ends the iteration after each
    step.  Returns (the last point, its value, the other end, iterations); numbers of any
    kind (float, mpf).  Shared by the events here, ``_slope_zero`` and the limit-shape
    events (``limit_shapes._secant_root``)."""
    side, it = 0, 0
    for it in range(1, max_iter + 1):  # noqa: B007 (it is returned)
        if fb == fa:
            break
        c = (a * fb - b * fa) / (fb - fa)
        fc = f(c)
        if fc * fb < 0:
            a, fa, side = b, fb, 0
        else:
            fa = fa / 2 if side == 1 else fa
            side = 1
        b, fb = c, fc
        if done(a, b, fc):
            break
    return b, fb, a, it


def _check_on_branch(bracket, head):
    """The refined shape must lie on the traced branch between its bracketing points:
    each head unknown within their range, widened by half of it.  Near a fold, an
    unknown that is not monotone along the bracket can lead the parametrised Newton to
    another part of the curve (or another curve); that must not be reported."""
    for j in range(sh.N_HEAD):
        vals = [p.x[j] for p in bracket]
        lo, hi = min(vals), max(vals)
        margin = max(0.5 * (hi - lo), 1e-6 * max(1.0, abs(hi)))
        if not lo - margin <= head[j] <= hi + margin:
            raise RefineError(f"the refinement left the traced branch (unknown {j}: "
                              f"{head[j]:.6g} outside [{lo:.6g}, {hi:.6g}])")


def _on_layout_of(constraint, cs, pts, i, idx):
    """A copy of ``pts`` in which the points ``idx`` are re-expressed on point i's nodes
    (the same shapes; the node states read off their dense profiles)."""
    out = list(pts)
    lay = pts[i].layout
    for j in idx:
        p = pts[j]
        if p.layout != lay:
            system = sh.ShootingSystem(bk.FloatBackend(), constraint, cs, p.r0, p.layout)
            x, _ = co.relayout(system, list(p.x), nodes=lay.nodes)
            out[j] = BranchPoint(p.r0, x, sh.Layout(lay.nodes, lay.s0), p.q)
    return out


def refined_result(ctx, q, r0, dps, last_change, it, kind_extra=None):
    digits = float(dps) if last_change == 0 else min(float(dps), max(
        0.0, float(-ctx.log10(abs(last_change)))))
    # mpf values at the working precision; ``BranchSet.to_json`` prints dps digits
    out = {"r0": r0, "refined": True, "digits": round(digits, 1), "iterations": it}
    out.update({k: q[k] for k in RESULT_KEYS})
    if kind_extra:
        out.update(kind_extra)
    return out


def refine_fold(constraint, cs, dps, pts, i, max_iter=25) -> dict:
    """The fold bracketed by path points i-1, i, i+1, at the working precision."""
    cs = pb.exact_real("cs", cs)  # every digit to the working precision
    idx = [i - 1, i, i + 1]
    pts = _on_layout_of(constraint, cs, pts, i, idx)
    k = _head_index(pts[i - 1], pts[i + 1])
    par = _Parametrised(constraint, cs, dps, pts[i], k)
    ctx = par.ctx
    try:
        for j in idx:
            par.solve(pts[j].x[k], par.y_of(pts[j]))
        tol_v = ctx.mpf(10) ** (-(par.wp // 2 + 1))
        last = None
        for it in range(1, max_iter + 1):  # noqa: B007 (it is reported)
            three = sorted(par.solved, key=lambda s: s[1], reverse=pts[i].r0 > pts[i - 1].r0)
            (v0, r0a, _, _), (v1, r0b, _, _), (v2, r0c, _, _) = sorted(three[:3])
            # vertex of the parabola through (v, r0) at the three best points
            num = (v1 - v0) ** 2 * (r0b - r0c) - (v1 - v2) ** 2 * (r0b - r0a)
            den = (v1 - v0) * (r0b - r0c) - (v1 - v2) * (r0b - r0a)
            if den == 0:
                break
            v_star = v1 - num / (2 * den)
            r_star, q_star, _ = par.solve(v_star, par.guess(v_star))
            change = r_star - (last if last is not None else r0b)
            last = r_star
            spread = max(abs(v0 - v_star), abs(v2 - v_star))
            if abs(change) < ctx.mpf(10) ** (-(dps + 2)) or spread < tol_v:
                break
        best = par.solved[-1]  # the last vertex: the converged estimate
        extreme = max(par.solved, key=lambda s: s[1]) if pts[i].r0 > pts[i - 1].r0 else min(
            par.solved, key=lambda s: s[1])
        if abs(float(best[1]) - float(extreme[1])) > 1e-9 * max(1.0, abs(float(best[1]))):
            raise RefineError("the parabolic iteration converged to a stationary point of "
                              "r0 that is not the fold (it is not the extreme of the "
                              "solutions around it)")
        _check_on_branch([pts[j] for j in idx], par.split_head(best))
        # the extremum property: a fold is beyond every path point around it (a false
        # stationary point -- where x_k itself turns -- is not)
        near = [pts[j].r0 for j in idx]
        is_max = pts[i].r0 > pts[i - 1].r0
        r_best = float(best[1])
        slack = 1e-9 * max(1.0, r_best)
        if (is_max and r_best < max(near) - slack) or (not is_max and
                                                       r_best > min(near) + slack):
            raise RefineError(f"the refined r0 = {r_best:.10g} is not an extremum beyond the "
                              f"path points {', '.join(f'{v:.8g}' for v in near)}")
        sides = {(s_[0] > best[0]) - (s_[0] < best[0]) for s_ in par.solved}
        if not {-1, 1} <= sides:
            raise RefineError("the refinement found no solutions on both sides of the fold")
        return refined_result(ctx, best[2], best[1], dps, change, it, {"parameter": k})
    except (RefineError, ArithmeticError, ValueError, ZeroDivisionError) as exc:
        return {"refined": False, "why": str(exc)}


_EVENT_VALUE = {Kind.THETA_DOT0_ZERO: "theta_dot0", Kind.SELF_CONTACT: "z_pole"}


def refine_event(constraint, cs, dps, pts, i, kind, max_iter=25) -> dict:
    """A zero of the event function between path points i and i+1."""
    cs = pb.exact_real("cs", cs)  # every digit to the working precision
    key = _EVENT_VALUE[kind]
    pts = _on_layout_of(constraint, cs, pts, i, [i, i + 1])
    k = _head_index(pts[i], pts[i + 1])
    par = _Parametrised(constraint, cs, dps, pts[i], k)
    ctx = par.ctx
    tol = ctx.mpf(10) ** (-(dps + 2))
    try:
        a = (ctx.mpf(pts[i].x[k]),) + par.solve(pts[i].x[k], par.y_of(pts[i]))[:2]
        b = (ctx.mpf(pts[i + 1].x[k]),) + par.solve(pts[i + 1].x[k], par.y_of(pts[i + 1]))[:2]
        fa, fb = a[2][key], b[2][key]
        if fa * fb > 0:
            return {"refined": False, "why": "no sign change at the working precision"}
        seen = [(a[1], fa), (b[1], fb)]  # (r0, f) in the order evaluated
        last = {}

        def event(v):
            r0, q, _ = par.solve(v, par.guess(v))
            seen.append((r0, q[key]))
            last.update(r0=r0, q=q)
            return q[key]

        _v, f, _other, it = illinois(event, a[0], b[0], fa, fb,
                                     lambda _a, _b, fc: abs(fc) < tol, max_iter)
        if not last:
            raise RefineError("no regula falsi step (equal values at the bracket)")
        r0, q = last["r0"], last["q"]
        # the error of this r0: the next secant correction, f / (df/dr0) from the last
        # two evaluations (the last step would be the error of the previous iterate: at
        # dps 30 it claimed 18-24 digits where dps 40 agrees to 30)
        (r_p, f_p), (r_l, f_l) = seen[-2:]
        change = f_l * (r_l - r_p) / (f_l - f_p) if f_l != f_p else r_l - r_p
        _check_on_branch([pts[i], pts[i + 1]], par.split_head(par.solved[-1]))
        return refined_result(ctx, q, r0, dps, change, it, {"parameter": k, "residual": f})
    except (RefineError, ArithmeticError, ValueError, ZeroDivisionError) as exc:
        return {"refined": False, "why": str(exc)}


def _seed(pts, piece, r0, cache):
    i0, i1 = piece
    seed = pts[min(range(i0, i1 + 1), key=lambda t: abs(pts[t].r0 - r0))]
    # the last solution on this piece is the better start, if it has the same nodes
    last = cache.get("x") if cache.get("nodes") == seed.layout.nodes else None
    return seed, last


def _solve_double(constraint, cs, pts, piece, r0, cache):
    """Double-precision solve at fixed r0 on a piece: (energy, x, nodes, Jacobian)."""
    seed, last = _seed(pts, piece, r0, cache)
    system = sh.ShootingSystem(bk.FloatBackend(), constraint, cs, float(r0), seed.layout)
    out = nt.newton(system, last or seed.x, 11.0, max_iter=20)
    if not out.converged:
        raise RefineError(f"double-precision Newton at r0 = {float(r0):.10g}: {out.status}")
    x = [float(v) for v in out.x]
    cache.update(x=x, nodes=seed.layout.nodes, J=out.jacobian)
    return float(out.evaluation.totals[pb.I_E])


def solve_at(constraint, cs, dps, pts, piece, r0, cache):
    """Working-precision solve at fixed r0 on a piece, from the last solution there."""
    seed, last = _seed(pts, piece, r0, cache)
    wp = dps + sv.guard_digits(constraint, float(r0))
    ctx, system = sv.mp_system(constraint, cs, float(r0), seed.x, seed.layout.nodes, wp)
    system.r0 = ctx.mpf(r0)
    out = nt.newton(system, last or seed.x, dps + 2, cache.get("J"), max_iter=30)
    if not out.converged:
        raise RefineError(f"Newton at r0 = {float(r0):.10g}: {out.status}")
    cache.update(x=list(out.x), nodes=seed.layout.nodes, J=out.jacobian)
    return ctx, sv.shape_quantities(ctx, system, out.x, out.evaluation)


def secant(f, a, b, tol, max_iter):
    """Secant iteration on f from a, b; returns (root, last change, iterations, value)."""
    fa, fb = f(a), f(b)
    change, it = b - a, 0
    for it in range(1, max_iter + 1):  # noqa: B007 (it is returned)
        if fb == fa:
            break
        c = b - fb * (b - a) / (fb - fa)
        a, fa, b, fb = b, fb, c, f(c)
        change = b - a
        if abs(change) < tol or fb == 0:
            break
    return b, change, it, fb


def refine_crossing(constraint, cs, dps, pts, crossing, max_iter=20) -> dict:
    """h_B equal on two pieces: the secant method in r0 on the energy difference, first
    on double-precision solves, then on working-precision solves from there."""
    cs = pb.exact_real("cs", cs)  # every digit to the working precision
    if crossing.get("in_gap"):
        return {"refined": False, "why": "inside a vanishing-neck gap (no smooth shapes)"}
    p1, p2 = crossing["piece_ranges"]
    c1, c2 = {}, {}
    try:
        r = crossing["r0"]
        r_d, _chg, _it, _f = secant(
            lambda t: _solve_double(constraint, cs, pts, p1, t, c1)
            - _solve_double(constraint, cs, pts, p2, t, c2),
            r * (1 - 2e-3), r * (1 + 2e-3), 1e-10, max_iter)
        last = {}

        def diff(t):
            ctx, q1 = solve_at(constraint, cs, dps, pts, p1, t, c1)
            _, q2 = solve_at(constraint, cs, dps, pts, p2, t, c2)
            last.update(ctx=ctx, q=q1)
            return q1["energy"] - q2["energy"]

        ctx0 = sv.working_context(dps + sv.guard_digits(constraint, r_d))
        a = ctx0.mpf(repr(r_d))
        root, change, it, _f = secant(diff, a * (1 - ctx0.mpf("1e-7")), a,
                                       ctx0.mpf(10) ** (-(dps + 1)), max_iter)
        return refined_result(last["ctx"], last["q"], root, dps, change, it)
    except (RefineError, ArithmeticError, ValueError, ZeroDivisionError) as exc:
        return {"refined": False, "why": str(exc)}


def _contact_double(constraint, cs, pts, i, max_iter=30):
    """The central self-contact between path points i and i+1 in double precision: the
    secant method in r0 on the lowest sampled interior minimum of z (good to about 1e-7
    in r0; the start of the working-precision refinement).  (r0, x, layout, q)."""
    pts = _on_layout_of(constraint, cs, pts, i, [i, i + 1])
    a, b = pts[i], pts[i + 1]
    lay = a.layout
    backend = bk.FloatBackend()
    solved = [(a.r0, list(a.x)), (b.r0, list(b.x))]
    last = {}

    def contact(r0):
        (r1, x1), (r2, x2) = solved[-2:]
        t = (r0 - r1) / (r2 - r1) if r2 != r1 else 0.0
        guess = [u + t * (v - u) for u, v in zip(x1, x2)]
        out = nt.newton(sh.ShootingSystem(backend, constraint, cs, r0, lay), guess, 11.0,
                        max_iter=20)
        if not out.converged:
            raise RefineError(f"Newton at r0 = {r0:.10g}: {out.status}")
        x = [float(v) for v in out.x]
        solved.append((r0, x))
        last.update(q=point_quantities(constraint, cs, r0, x, lay), x=x)
        return last["q"]["z_contact"]

    r, _change, _it, _f = secant(contact, a.r0, b.r0, 1e-11, max_iter)
    return r, last["x"], lay, last["q"]


def _lowest_minimum(profile, samples=400):
    """(ell, z) of the lowest interior minimum of z on a working-precision profile
    (``numerics.profile.Profile``): bracketed where dz/dl = sin Theta turns from negative
    to positive on ``samples`` points, then the secant method on sin Theta.  None if z
    has no interior minimum."""
    ctx = profile.ctx
    ells = [profile.ell_p * k / samples for k in range(1, samples)]
    states = [profile(e) for e in ells]
    best = None
    for k in range(len(ells) - 1):
        s1, s2 = ctx.sin(states[k].Theta), ctx.sin(states[k + 1].Theta)
        if s1 < 0 <= s2 and (best is None or min(states[k].z, states[k + 1].z) < best[1]):
            best = (k, min(states[k].z, states[k + 1].z))
    if best is None:
        return None
    k = best[0]
    return _slope_zero(profile, ells[k], ells[k + 1])


def _slope_zero(profile, a, b, max_iter=60):
    """(ell, z, sin Theta) where dz/dl = sin Theta = 0 between a and b (secant, Illinois
    safeguard while bracketed): the interior extremum of z, to the working precision."""
    ctx = profile.ctx

    def slope(e):
        return ctx.sin(profile(e).Theta)

    tol = ctx.mpf(10) ** (-(profile.dps + 4))
    b, fb, _a, _it = illinois(slope, a, b, slope(a), slope(b),
                              lambda a_, b_, fc: abs(b_ - a_) < tol or fc == 0, max_iter)
    return b, profile(b).z, fb


def refine_contact(constraint, cs, dps, pts, i, max_iter=30) -> dict:
    """Self-contact of the central region between path points i and i+1, at the working
    precision: the two equations z(l_c) = 0 and dz/dl(l_c) = sin Theta(l_c) = 0 in the
    two unknowns r0 and l_c (the contact point, an interior minimum of z), solved by
    elimination -- for each r0 the shape at the working precision and l_c from
    sin Theta = 0 on its dense profile (``_slope_zero``), then the secant method in r0
    on z(l_c(r0)) (smooth: at a non-degenerate minimum dz_min/dr0 = dz/dr0 at fixed l).
    The start is the double-precision contact (``_contact_double``).

    ``digits``: -log10 of the last change of r0, capped at dps; ``z_contact`` and
    ``slope`` are the residuals of the two contact equations at the result.
    """
    cs = pb.exact_real("cs", cs)  # every digit to the working precision
    try:
        r_d, x_d, lay, _q = _contact_double(constraint, cs, pts, i)
        wp = dps + sv.guard_digits(constraint, r_d)
        ctx, system = sv.mp_system(constraint, cs, r_d, x_d, lay.nodes, wp)
        state = {"x": x_d, "J": None, "ell": None}

        def contact(r0):
            system.r0 = r0
            out = nt.newton(system, state["x"], dps + 2, state["J"], max_iter=30)
            if not out.converged:
                raise RefineError(f"Newton at r0 = {float(r0):.12g}: {out.status}")
            prof = Profile(ctx, system, out.x, wp, out.evaluation.totals)
            if state["ell"] is None:
                found = _lowest_minimum(prof)
                if found is None:
                    raise RefineError("no interior minimum of z at the working precision")
            else:  # the contact moves little between secant steps: bracket around it
                h = ctx.mpf(10) ** -4
                found = _slope_zero(prof, state["ell"] - h, state["ell"] + h)
            state.update(x=list(out.x), J=out.jacobian, ell=found[0], z=found[1],
                         slope=found[2], ev=out.evaluation)
            return found[1]

        a = ctx.mpf(repr(r_d))
        root, change, it, z = secant(contact, a * (1 - ctx.mpf("1e-8")), a,
                                      ctx.mpf(10) ** (-(dps + 1)), max_iter)
        if ctx.mpf(root) != system.r0:
            z = contact(root)
        if abs(z) > ctx.mpf(10) ** (-(dps - 2)):
            raise RefineError(f"the contact height did not vanish (z = {ctx.nstr(z, 3)})")
        q = sv.shape_quantities(ctx, system, state["x"], state["ev"])
        return refined_result(ctx, q, root, dps, change, it, {
            "z_contact": z, "slope": state["slope"], "ell_contact": state["ell"],
            "precision": "working"})
    except (RefineError, ArithmeticError, ValueError, ZeroDivisionError) as exc:
        return {"refined": False, "why": str(exc)}
