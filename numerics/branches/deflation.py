"""Deflation: a search at fixed (c_s, r0) for shapes on none of the traced curves.

Newton from a known solution converges back to it.  Deflation (Farrell, Birkisson
and Funke, "Deflation techniques for finding distinct solutions of nonlinear partial
differential equations", SIAM J. Sci. Comput. 37 (2015) A2026) multiplies the
residual by

    m(x) = prod_i ( |h(x) - h(x_i)|^-p + sigma )      (p = 2, sigma = 1 here)

which is infinite at each known solution x_i and tends to 1 far from them, so that
the known solutions are no longer roots of G = m F, while every other root of F
still is.  Newton on G needs no new linear solve: with the Newton step d_F of F,
the step of G is d_F / (1 - grad(ln m) . d_F) (their Sec. 3, by the Sherman-Morrison
formula).

Here the distance is taken on the head unknowns h = (P0, Q0, lam, c_p, ell_p) of the
shooting system (``shooting``): they fix the shape (the equator state and the
multiplier determine the whole profile), and they do not depend on the interior
node layout, so solutions solved on different layouts can be compared.  The search
(``search``) starts Newton next to every known solution at each r0 of a list (its
head moved by 1 % and 10 % both ways) and from the new roots of the previous r0 (as
in deflated continuation), with all the known ones deflated, and repeats from every
new root until no start gives a new one.  Double precision; a new root is reported
with its energy and whether it is physical (free of self-contact) -- and "nothing else
found" is a result of this method and these starts, not a proof.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import backends as bk
from .. import continuation as co
from .. import newton as nt
from .. import shooting as sh
from . import refine as rf
from .points import ISOLA_RUN, Kind, json_value, point_quantities, solve_between
from .trace import came_back, fold_estimates, pieces, trace_run, until_closed

POWER = 2.0  # p of the deflation operator (Farrell et al. use 2 for Newton's method)
SHIFT = 1.0  # sigma: m -> 1 far from the known solutions
# a root closer than this (head unknowns, max norm) to a known one is that one
SAME_ROOT = 1e-6
# the starts next to a known root: its head moved by these (relative).  Measured at
# fixed volume, c_s = 2.4, r0 = 0.275: the +-1 % starts alone find nothing, +-10 % find
# the two shapes of the four-bead curve
NUDGES = (1e-2, -1e-2, 1e-1, -1e-1)


@dataclass
class Root:
    """A converged solution at (c_s, r0): unknowns, their layout and quantities."""

    r0: float
    x: list
    layout: sh.Layout
    q: dict
    origin: str  # "traced: <curve> piece <k>" or "deflation from <origin of its start>"
    curve: int = -1  # index of the curve it was solved on (traced roots)

    @property
    def head(self):
        return np.array(self.x[:sh.N_HEAD], dtype=float)


def _grad_log_m(head, known):
    """grad of ln m(x) with respect to the head unknowns (zero elsewhere)."""
    g = np.zeros(len(head))
    for k in known:
        d = head - k
        r2 = float(d @ d)
        if r2 == 0.0:
            raise ArithmeticError("at a deflated root")
        rp = r2 ** (-POWER / 2)
        # d/dx ln(|d|^-p + s) = -p |d|^(-p-2) d / (|d|^-p + s)
        g += -POWER * rp / r2 * d / (rp + SHIFT)
    return g


def _log_m(head, known):
    return sum(math.log(float(np.dot(head - k, head - k)) ** (-POWER / 2) + SHIFT)
               for k in known)


def deflated_newton(system, x0, known, *, tol=1e-11, max_iter=60):
    """Newton on m F from x0 with the head vectors ``known`` deflated (double precision,
    exact Jacobians).  Returns (x, status): status "converged", or why not."""
    b = system.b
    x = [float(v) for v in x0]
    try:
        ev = system.evaluate(x)
    except (ArithmeticError, ValueError, OverflowError):
        return x, "integration_failed"
    for _ in range(max_iter):
        F = np.array([float(f) for f in ev.residual])
        fnorm = float(np.max(np.abs(F)))
        try:
            dF = np.array(b.solve(system.jacobian(x, ev), list(-F)))
            head = np.array(x[:sh.N_HEAD])
            alpha = float(_grad_log_m(head, known) @ dF[:sh.N_HEAD])
        except (ArithmeticError, ValueError, np.linalg.LinAlgError):
            return x, "singular_jacobian"
        d = dF / (1.0 - alpha) if abs(1.0 - alpha) > 1e-12 else dF
        size = float(np.max(np.abs(d) / np.maximum(1.0, np.abs(x))))
        if fnorm <= tol * b.residual_scale(x) and size <= 1e3 * tol:
            return x, "converged"
        # backtracking on the deflated residual |m F| (in logs: m can be huge)
        merit = math.log(max(fnorm, 1e-300)) + _log_m(head, known)
        t = 1.0
        for _ in range(20):
            xt = [xi + t * di for xi, di in zip(x, d)]
            try:
                evt = system.evaluate(xt)
                ft = float(np.max(np.abs([float(f) for f in evt.residual])))
                ok = math.isfinite(ft) and (
                    math.log(max(ft, 1e-300)) + _log_m(np.array(xt[:sh.N_HEAD]), known)
                    < merit or ft <= tol)
            except (ArithmeticError, ValueError, OverflowError):
                ok = False
            if ok:
                break
            t /= 2
        else:
            return x, "line_search_failed"
        x, ev = xt, evt
    return x, "max_iterations"


def traced_roots(bs, r0, failures=None) -> list:
    """The solutions at r0 on the traced curves of a ``BranchSet``: one per monotone piece
    that spans r0 (double-precision Newton from the bracketing trace points).  A piece
    whose solve fails is named in ``failures`` (a list), if given: its shape is then not
    deflated, and the search could report it as new."""
    out = []
    for ci, curve in enumerate(bs.curves):
        for k, (i0, i1) in enumerate(pieces(curve)):
            seg = curve[i0:i1 + 1]
            rs = [p.r0 for p in seg]
            if not (len(seg) >= 2 and min(rs) <= r0 <= max(rs)):
                continue
            if rs[0] > rs[-1]:
                seg = seg[::-1]

            def system_of(r, layout):
                return sh.ShootingSystem(bk.FloatBackend(), bs.constraint, bs.cs, r, layout)
            try:
                x, lay = solve_between(system_of, seg, r0)
            except ArithmeticError:
                if failures is not None:
                    failures.append(f"curve {ci} piece {k}")
                continue
            out.append(Root(r0, x, lay, point_quantities(bs.constraint, bs.cs, r0, x, lay),
                            f"traced: curve {ci} piece {k}", ci))
    return _distinct(out)


def on_standard_nodes(constraint, cs, root: Root) -> Root:
    """The root with its nodes at the standard fractions of ell_p
    (``continuation.fractions_for``), re-solved; the root itself if that fails.  A traced
    shape's nodes are where the continuation last moved them, and deflated Newton from
    nudged starts depends on the layout (fixed area, c_s = 3, r0 = 0.7: from one trace's
    layouts one of the two missing shapes is found, from another's both); the search
    starts from both layouts."""
    system = sh.ShootingSystem(bk.FloatBackend(), constraint, cs, root.r0, root.layout)
    try:
        x, lay = co.relayout(system, list(root.x), co.fractions_for(root.x, constraint))
        out = nt.newton(sh.ShootingSystem(bk.FloatBackend(), constraint, cs, root.r0, lay),
                        x, 11.0)
    except (ArithmeticError, ValueError):
        return root
    if not out.converged:
        return root
    return Root(root.r0, [float(v) for v in out.x], lay, root.q, root.origin, root.curve)


def starts_around(constraint, cs, roots) -> list:
    """Starts next to each root (``NUDGES``), on its own nodes and on the standard ones."""
    both = list(roots) + [on_standard_nodes(constraint, cs, r) for r in roots]
    return [nudged(r, size) for r in both for size in NUDGES]


def _distinct(roots) -> list:
    out = []
    for r in roots:
        if all(np.max(np.abs(r.head - s.head)) > SAME_ROOT for s in out):
            out.append(r)
    return out


def nudged(root: Root, size=1e-2) -> Root:
    """A start next to a known root (m is infinite on it): the head unknowns moved by
    ``size`` relative, alternating in sign."""
    x = list(root.x)
    for i in range(sh.N_HEAD):
        x[i] += (-1) ** i * size * max(1.0, abs(x[i]))
    return Root(root.r0, x, root.layout, root.q, root.origin)


def search_at(constraint, cs, r0, known: list, *, starts=None, max_rounds=4) -> list:
    """New roots at r0: deflated Newton from each start (default: each known root, nudged
    off it by ``NUDGES``), all known and found roots deflated; repeated with the new roots
    (nudged) as further starts until a round finds nothing (at most ``max_rounds``).
    Returns the new ``Root``s only."""
    found: list = []

    def around(roots):
        return starts_around(constraint, cs, roots)

    frontier = around(known) if starts is None else list(starts)
    for _ in range(max_rounds):
        new = []
        for s in frontier:
            heads = [k.head for k in known + found + new]
            system = sh.ShootingSystem(bk.FloatBackend(), constraint, cs, r0, s.layout)
            x, status = deflated_newton(system, s.x, heads)
            if status != "converged":
                continue
            head = np.array(x[:sh.N_HEAD])
            if any(np.max(np.abs(head - h)) <= SAME_ROOT for h in heads):
                continue
            try:
                q = point_quantities(constraint, cs, r0, x, s.layout)
            except ArithmeticError:
                continue
            new.append(Root(r0, x, s.layout, q, f"deflation from {s.origin}"))
        if not new:
            break
        found += new
        frontier = around(new)
    return found


def _root_json(r: Root) -> dict:
    q = r.q
    keys = ("energy", "force", "mu", "p", "theta_dot0", "neck_radius", "z_contact")
    return {"r0": r.r0, "origin": r.origin, **{k: float(q[k]) for k in keys},
            "physical": bool(q["z_contact"] >= 0 and math.isfinite(q["energy"])),
            "head": [float(v) for v in r.x[:sh.N_HEAD]]}


class _Curves:
    """Curves traced through found roots, in the shape ``traced_roots`` reads."""

    def __init__(self, constraint, cs):
        self.constraint, self.cs, self.curves, self.info = constraint, cs, [], []


def _trace_through(constraint, cs, root: Root) -> tuple:
    """(points, description) of the curve through a found root: continued both ways in
    r0 (``trace_run`` from the root; a run round a closed curve stops where it comes
    back), joined into one curve."""
    def run(d):
        return trace_run(constraint, cs, d, start=(root.r0, root.x, root.layout),
                         label="found", options=ISOLA_RUN, closed=came_back)
    runs = [run(-1)]
    loop, closed = until_closed(runs[0].points)
    if closed and runs[0].end["kind"] == Kind.CLOSED_CURVE:
        pts = loop[::-1]  # the whole closed curve, once (the other way would go round again)
    else:
        runs.append(run(+1))
        pts = runs[0].points[::-1] + runs[1].points[1:]
    rs = [p.r0 for p in pts]
    # located on the parabola through the extremal point (the point itself would put the
    # four-bead curve's fold at 0.32222, where two shapes exist at 0.32235)
    folds = [{"r0": f["r0"], "energy": f["energy"], "digits": f["digits"], "kind": f["kind"],
              "index": f["index"]} for f in fold_estimates(pts)]
    energies = [float(p.q["energy"]) for p in pts]
    info = {"r0_range": [min(rs), max(rs)], "folds": folds,
            "ends": [{"kind": r.end["kind"], "r0": r.end["r0"], "message": r.end["message"]}
                     for r in runs],
            "energy_range": [min(energies), max(energies)],
            "self_touching_points": sum(1 for p in pts if p.q["z_contact"] < 0),
            "n_points": len(pts), "precision": "double"}
    return pts, info


def _joins(bs, pts, every=4, tol=1e-5):
    """r0 where a found curve passes through a traced shape (it is then a traced curve
    continued past the point where its trace stopped, e.g. at self-contact), or None."""
    for p in pts[::every]:
        head = np.array(p.x[:sh.N_HEAD])
        if any(np.max(np.abs(k.head - head)) < tol for k in traced_roots(bs, p.r0)):
            return p.r0
    return None


def refine_folds(constraint, cs, pts, info, dps) -> None:
    """The folds of a found curve (``_trace_through``'s ``info``) refined at ``dps``
    digits plus guard digits, in place (``refine.refine_fold``, as for the traced
    curves); a fold that does not refine keeps its estimate and says why."""
    for f in info["folds"]:
        try:
            got = rf.refine_fold(constraint, cs, dps, pts, f["index"])
        except (rf.RefineError, ArithmeticError, ValueError) as exc:
            f.update(refined=False, why=str(exc))
            continue
        f.update({k: json_value(v, dps) for k, v in got.items()})
    info["precision"] = f"double; folds at {dps} digits"


def search(constraint, cs, bs, r0s, progress=None, trace_found=True, keep=None,
           refine_dps=None) -> dict:
    """The deflation search at each r0 of ``r0s``, the traced roots of ``bs`` (a
    ``BranchSet`` at this c_s) deflated: JSON-ready, with a one-line summary.  With
    ``trace_found`` each new root that lies on no curve found so far is continued both
    ways in r0 (``curves``: r0 range, folds, ends, energies), and every new root names
    its curve; ``keep`` (a list), if given, receives the points (``BranchPoint``) of
    each of those curves, in the order of ``curves``.  With ``refine_dps`` the curves'
    folds are refined at that many digits (``refine_folds``)."""
    rows, new_total = [], 0
    found = _Curves(constraint, cs)
    carried: list = []  # new roots of the previous r0: starts here (deflated continuation)
    for r0 in r0s:
        unsolved: list = []
        known = traced_roots(bs, r0, unsolved)
        starts = starts_around(constraint, cs, known) + carried
        new = search_at(constraint, cs, r0, known, starts=starts)
        carried = new
        new_total += len(new)
        listed = []
        for r in new:
            d = _root_json(r)
            if trace_found:
                on = [c for c in traced_roots(found, r0)
                      if np.max(np.abs(c.head - r.head)) < 1e-6]
                if on:
                    d["curve"] = on[0].curve
                else:
                    pts, info = _trace_through(constraint, cs, r)
                    info["joins_traced_at"] = _joins(bs, pts)
                    if refine_dps is not None:
                        if progress:
                            progress(f"refining the folds of curve {len(found.curves)} at "
                                     f"{refine_dps} digits")
                        refine_folds(constraint, cs, pts, info, refine_dps)
                    found.curves.append(pts)
                    found.info.append(dict(info, found_at=r0))
                    d["curve"] = len(found.curves) - 1
            listed.append(d)
        rows.append({"r0": r0, "traced": len(known), "traced_unsolved": unsolved,
                     "traced_energies": [float(k.q["energy"]) for k in known],
                     "new": listed})
        if progress:
            progress(f"deflation at r0 = {r0:.4g}: {len(known)} traced, {len(new)} new")
    for info in found.info:  # the folds' place in the curve's points: not for the reader
        for f in info["folds"]:
            f.pop("index", None)
    if keep is not None:
        keep.extend(found.curves)
    physical = sum(1 for row in rows for n in row["new"] if n["physical"])
    joined = sum(1 for c in found.info if c.get("joins_traced_at") is not None)
    unsolved = sum(len(r["traced_unsolved"]) for r in rows)
    summary = (f"nothing else found at {len(rows)} values of r0 in "
               f"[{min(r0s):.4g}, {max(r0s):.4g}] by deflated Newton from the traced shapes"
               if new_total == 0 else
               f"{new_total} shape(s) on none of the traced curves ({physical} free of "
               f"self-contact) at {sum(1 for r in rows if r['new'])} of {len(rows)} r0"
               + (f", on {len(found.curves)} curve(s)" if trace_found else "")
               + (f" ({joined} of them a traced curve continued past its trace's end)"
                  if joined else "")) + (
        f"; {unsolved} traced shape(s) could not be re-solved (not deflated)" if unsolved
        else "")
    return {"method": "deflated Newton (Farrell, Birkisson and Funke 2015), p = "
                      f"{POWER:g}, sigma = {SHIFT:g}, on (P0, Q0, lam, c_p, ell_p); starts: "
                      "the traced shapes at each r0, then every new root",
            "constraint": constraint, "cs": json_value(cs, 17), "rows": rows, "summary": summary,
            "curves": found.info, "precision": "double"}


__all__ = ["Root", "deflated_newton", "traced_roots", "nudged", "on_standard_nodes",
           "starts_around", "search_at", "search"]
