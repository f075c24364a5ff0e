"""The branch from the sphere through its folds: turning points and energy crossings.

``trace(constraint, cs, r_stop)`` follows the branch connected to the sphere
(double-precision pseudo-arclength continuation, ``numerics.continuation``)
until it passes r_stop, evaluates h_B and f0 at every point, and locates

* folds: turning points of r0 along the arclength, by a quadratic fit of
  r0(s) through the three points around the turn (double precision, about
  five digits; refinement to the working precision is not done yet);
* energy crossings: r0 where two monotone pieces of the branch have equal
  h_B (the paper's r^a_04), by linear interpolation of both pieces.  The
  pieces are sampled only at the continuation's own steps (up to ~0.2 in r0
  on the second branch at c_s = 3), so the crossing is coarse: 0.827 at c_s
  = 3 against the paper's printed 0.85, NOT yet verified by solves at fixed
  r0 on both branches (tracing with ds_max = 0.03 fails at r0 = 0.928: the
  corrector stalls on short steps -- see the issue notes).

What this does not do yet (issue 4): branches not connected to the sphere,
events (self-contact, vanishing necks, dotTheta_0 = 0), refinement at the
working precision, and ``ringvesicle branches``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class BranchPoint:
    r0: float
    energy: float
    force: float
    theta_dot0: float


@dataclass
class Branch:
    constraint: str
    cs: float
    points: list
    folds: list = field(default_factory=list)  # dicts r0, energy, force, kind
    crossings: list = field(default_factory=list)  # dicts r0, energy


def _evaluate(constraint, cs, r0, x, layout):
    from . import problem as pb
    from . import shooting as sh

    system = sh.ShootingSystem(sh.FloatBackend(), constraint, cs, r0, layout)
    ev = system.evaluate(x)
    return BranchPoint(r0, float(ev.totals[pb.I_E]), float(-4 * math.pi * x[1]),
                       float((x[0] - 1) / r0 + cs))


def trace(constraint: str, cs: float, r_stop: float, ds_max: float = 0.3) -> Branch:
    from . import continuation as co

    out = co.follow_to(constraint, cs, r_stop, ds_max=ds_max)
    if not out.success:
        raise RuntimeError(out.message)
    pts = [_evaluate(constraint, cs, r0, x, lay) for (r0, x), lay in zip(out.path, out.layouts)]
    br = Branch(constraint, cs, pts)
    br.folds = _folds(out.path, pts)
    br.crossings = _crossings(pts)
    return br


def _arclength(path):
    s = [0.0]
    for (r_a, x_a), (r_b, x_b) in zip(path, path[1:]):
        d = [(b - a) / max(1.0, abs(b)) for a, b in zip(x_a[:5], x_b[:5])]
        s.append(s[-1] + math.sqrt(sum(v * v for v in d) + (r_b - r_a) ** 2))
    return s


def _folds(path, pts):
    rs = [p.r0 for p in pts]
    s = _arclength(path)
    folds = []
    for i in range(1, len(rs) - 1):
        if (rs[i] - rs[i - 1]) * (rs[i + 1] - rs[i]) < 0:
            a, b, c = np.polyfit(s[i - 1:i + 2], rs[i - 1:i + 2], 2)
            s_star = -b / (2 * a)
            r_star = float(np.polyval([a, b, c], s_star))
            e = np.polyfit(s[i - 1:i + 2], [p.energy for p in pts[i - 1:i + 2]], 2)
            f = np.polyfit(s[i - 1:i + 2], [p.force for p in pts[i - 1:i + 2]], 2)
            folds.append({"r0": r_star, "energy": float(np.polyval(e, s_star)),
                          "force": float(np.polyval(f, s_star)),
                          "kind": "minimum of r0" if a > 0 else "maximum of r0"})
    return folds


def _pieces(pts):
    """Split into pieces on which r0 is monotone."""
    pieces, cur = [], [pts[0]]
    for p in pts[1:]:
        if len(cur) >= 2 and (p.r0 - cur[-1].r0) * (cur[-1].r0 - cur[-2].r0) < 0:
            pieces.append(cur)
            cur = [cur[-1]]
        cur.append(p)
    pieces.append(cur)
    return pieces


def _interp(piece, r0):
    rs = [p.r0 for p in piece]
    es = [p.energy for p in piece]
    if rs[0] > rs[-1]:
        rs, es = rs[::-1], es[::-1]
    if not rs[0] <= r0 <= rs[-1]:
        return None
    return float(np.interp(r0, rs, es))


def _crossings(pts):
    pieces = _pieces(pts)
    out = []
    for i in range(len(pieces)):
        for j in range(i + 2, len(pieces)):  # adjacent pieces meet at a fold, not a crossing
            lo = max(min(p.r0 for p in pieces[i]), min(p.r0 for p in pieces[j]))
            hi = min(max(p.r0 for p in pieces[i]), max(p.r0 for p in pieces[j]))
            if not lo < hi:
                continue
            grid = np.linspace(lo, hi, 400)
            d = [(_interp(pieces[i], g) or 0) - (_interp(pieces[j], g) or 0) for g in grid]
            for k in range(len(grid) - 1):
                if d[k] == 0 or d[k] * d[k + 1] < 0:
                    t = d[k] / (d[k] - d[k + 1]) if d[k] != d[k + 1] else 0.0
                    r = float(grid[k] + t * (grid[k + 1] - grid[k]))
                    out.append({"r0": r, "energy": _interp(pieces[i], r)})
    return out
