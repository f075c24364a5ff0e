"""Shapes whose two halves differ (issue 26, part 2): the two-half shooting system and the
branches that leave the mirror-symmetric curve where its odd m = 0 eigenvalue vanishes.

Conditions at the ring (derived in docs/stability.md, "Shapes without mirror
symmetry"): the membrane slides through the ring, so the ring's force is normal to the
membrane; the vesicle is free, so the ring's total force has no axial component (it
vanishes on every equilibrium: the stresses of a closed membrane with a uniform
pressure integrate to zero).  Together: the tangent at the ring is axial (Theta = pi/2
on both sides) unless the force vanishes (the sphere with the ring at a latitude,
exact for r0 <= 1).  The ring exerts no torque, so the curvature is continuous there:
P_Theta = r0 kappa is shared.  Each half, mirrored into the upper half-space, is then a
meridian from the ring (r0, z = 0, Theta = pi/2, P0, Q0) to its own pole, as in the
symmetric system, with its own P_R(0) = Q0, pole curvature and arclength; the multiplier
is shared and the constraint is on the sum of the halves.

Unknowns: [P0, lam, Q_mean, c_p up, ell_p up, c_p down, ell_p down, r0] + the nodes of
each half, with the amplitude a = (Q0 up - Q0 down)/2 held: at a pitchfork r0 is not a
good parameter (r0 - r0* ~ a^2), a is.  Residual: the matching of both halves and the
constraint.  One matching condition of the lower half is implied by the others and is
left out (it is reported: ``dropped_residual``): H is conserved along each half, at the
ring H(r0, pi/2, P0, lam) does not contain P_R and is shared, and it vanishes (the
upper half's matching implies it); at the lower half's last node H is linear in P_R
with coefficient cos(Theta), nonzero near the pole (Theta ~ pi), so the P_R match
there follows from the other three.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import root

from .. import backends as bk
from .. import continuation as co
from .. import problem as pb
from .. import shooting as sh
from ..solver import solve

HEAD = 8  # P0, lam, Q_mean, c_p up, ell_p up, c_p down, ell_p down, r0
# the smallest singular value of the antisymmetric Jacobian relative to the largest above
# which there is no pitchfork (measured: ~5e-8 at the pitchforks, 0.03-0.06 at the
# zero-force crossings)
NOT_SINGULAR = 1e-4


@dataclass
class TwoHalves:
    constraint: str
    cs: float
    layout: sh.Layout
    amplitude: float

    def __post_init__(self):
        self.K = self.layout.n_interior
        self.n = HEAD + 8 * self.K

    def halves(self, y):
        """(r0, x of the upper half, x of the lower half) for the shooting system."""
        P0, lam, qm, cpu, lpu, cpl, lpl, r0 = y[:HEAD]
        a = self.amplitude
        nodes_u = list(y[HEAD:HEAD + 4 * self.K])
        nodes_l = list(y[HEAD + 4 * self.K:])
        xu = [P0, qm + a, lam, cpu, lpu] + nodes_u
        xl = [P0, qm - a, lam, cpl, lpl] + nodes_l
        return r0, xu, xl

    def system(self, r0):
        return sh.ShootingSystem(bk.FloatBackend(), self.constraint, self.cs, r0, self.layout)

    def evaluate(self, y):
        r0, xu, xl = self.halves(y)
        s = self.system(r0)
        eu, el = s.evaluate(xu), s.evaluate(xl)
        return eu, el

    def residual(self, y):
        eu, el = self.evaluate(y)
        ru, rl = eu.residual, el.residual
        return np.array(list(ru[:-1]) + list(rl[:-2]) + [(ru[-1] + rl[-1]) / 2])

    def start(self, x, r0):
        """y of the symmetric solution x at r0 (amplitude 0)."""
        x = [float(v) for v in x]
        nodes = x[sh.N_HEAD:]
        return np.array([x[pb.X_P0], x[pb.X_LAM], x[pb.X_Q0], x[pb.X_CP], x[pb.X_ELL],
                         x[pb.X_CP], x[pb.X_ELL], float(r0)] + nodes + nodes)

    def quantities(self, y):
        eu, el = self.evaluate(y)
        r0, xu, xl = self.halves(y)
        tu, tl = eu.totals, el.totals
        half = lambda i: (tu[i] + tl[i]) / 2  # noqa: E731  (each total is of a doubled half)
        return {"r0": r0, "energy": half(pb.I_E), "area": half(pb.I_A),
                "volume": half(pb.I_V), "area_up": tu[pb.I_A] / 2, "area_down": tl[pb.I_A] / 2,
                "Q0_up": xu[pb.X_Q0], "Q0_down": xl[pb.X_Q0],
                "dropped_residual": abs(el.residual[-2]),
                "residual": float(np.max(np.abs(self.residual(y))))}


def _full_residual(th, r0, z):
    """The residual at fixed r0 with both Q0 free: z = [P0, lam, Q0 up, c_p up, ell_p up,
    Q0 down, c_p down, ell_p down] + nodes up + nodes down (the mirror-symmetric shapes
    and the two-half ones alike)."""
    P0, lam, qu, cpu, lpu, ql, cpl, lpl = z[:8]
    y = np.concatenate([[P0, lam, (qu + ql) / 2, cpu, lpu, cpl, lpl, r0], z[8:]])
    th.amplitude = (qu - ql) / 2
    return th.residual(y)


def _null_direction(th, y_sym):
    """The direction in which the two-half shapes leave the symmetric one, and whether
    they do: the fixed-r0 Jacobian (forward differences) on the antisymmetric
    displacements (the halves' Q0, c_p, ell_p and nodes changed oppositely), its right
    singular vector of the smallest singular value as a change of y per unit amplitude
    (Q0 difference / 2 = 1), and that singular value relative to the largest: ~1e-8 at a
    pitchfork, O(0.01) elsewhere (where the symmetric shape's odd zero mode tilts the
    tangent at the ring, a zero-force crossing, there is none)."""
    r0 = y_sym[7]
    z0 = np.concatenate([y_sym[[0, 1, 2, 3, 4]], [y_sym[2]], y_sym[[5, 6]], y_sym[HEAD:]])
    f0 = _full_residual(th, r0, z0)
    K = th.K
    up = [2, 3, 4] + list(range(8, 8 + 4 * K))
    down = [5, 6, 7] + list(range(8 + 4 * K, 8 + 8 * K))
    J = np.empty((len(f0), len(up)))
    for j, (iu, il) in enumerate(zip(up, down)):
        h = 1e-7 * max(1.0, abs(z0[iu]))
        zp = z0.copy()
        zp[iu] += h
        zp[il] -= h
        J[:, j] = (_full_residual(th, r0, zp) - f0) / h
    _u, sv, vt = np.linalg.svd(J)
    v = vt[-1] / vt[-1][0]  # per unit Q0 difference / 2 (component 0 is Q0)
    dy = np.zeros(len(y_sym))
    dy[3], dy[4] = v[1], v[2]  # c_p, ell_p up
    dy[5], dy[6] = -v[1], -v[2]  # down
    dy[HEAD:HEAD + 4 * K] = v[3:]
    dy[HEAD + 4 * K:] = -v[3:]
    return dy, float(sv[-1] / sv[0])


def solve_two_halves(constraint, cs, layout, amplitude, y0, tol=1e-13):
    th = TwoHalves(constraint, float(cs), layout, float(amplitude))
    out = root(th.residual, y0, method="hybr", options={"xtol": tol})
    return th, out


def asymmetric_branch(constraint, cs, r0_star, amplitudes, *, compare=True,
                      progress=None) -> dict:
    """The branch of two-half shapes leaving the symmetric curve at r0_star (a zero of the
    odd m = 0 eigenvalue, e.g. from ``tools.stability_scan.sector_scan``), at the
    amplitudes a = (Q0 up - Q0 down)/2 given (increasing from near 0); each solved from
    the last, in double precision (MINPACK's hybrid method, forward-difference Jacobian):
    c_s, r0_star and the amplitudes enter as their double views, deliberately -- nothing
    here claims more than double precision (the crossing's digits come from the
    working-precision shapes of ``stability_scan``; this branch is its cross-check).

    Returns {"rows": [...], "r0_bifurcation": r0 extrapolated to a = 0 from the two
    smallest amplitudes (r0 - r0* ~ a^2 at a pitchfork)}; each row has r0, the energy,
    area and volume of the whole shape, the half areas, Q0 of each half, the residual and
    the left-out matching condition, and (``compare``) the symmetric shape's energy at
    the same r0 (``solve``, 15 digits)."""
    say = progress or (lambda text: None)
    cont = co.follow_to(constraint, float(cs), float(r0_star))
    if not cont.success:
        raise ArithmeticError(cont.message)
    layout = cont.point.layout
    th = TwoHalves(constraint, float(cs), layout, 0.0)
    y_sym = th.start(cont.point.x, r0_star)
    direction, smallest = _null_direction(th, y_sym)
    if smallest > NOT_SINGULAR:
        return {"constraint": constraint, "cs": str(cs), "r0_start": float(r0_star),
                "singular_value_ratio": smallest, "r0_bifurcation": None, "rows": [],
                "message": "the two-half system is regular here: no pitchfork onto shapes "
                "with the tangent axial at the ring (a zero-force crossing?)"}
    rows, solved = [], []  # solved: (a, y)
    for a in amplitudes:
        # the first step along the null direction from the symmetric shape (the predictor
        # of a pitchfork), the next ones by secant extrapolation of the last two
        if not solved:
            guess = y_sym + a * direction
        elif len(solved) == 1:
            guess = solved[0][1] + (a - solved[0][0]) * direction
        else:
            (a1, y1), (a2, y2) = solved[-2:]
            guess = y2 + (a - a2) / (a2 - a1) * (y2 - y1)
        th, out = solve_two_halves(constraint, cs, layout, a, guess)
        q = {k: float(v) for k, v in th.quantities(out.x).items()}
        # MINPACK's hybr may report "not making good progress" at the roundoff floor
        # (a residual of 1e-15, the start 1e-10 different: the relayout's integrator):
        # the residual decides there
        ok = q["residual"] < 1e-9 and (bool(out.success) or q["residual"] < 1e-12)
        q.update(amplitude=float(a), converged=ok)
        if q["converged"] and compare:
            sym = solve(constraint, repr(float(cs)), repr(q["r0"]), 15, check_digits=False,
                        throw=False)
            q["energy_symmetric"] = float(sym.energy) if sym.success else None
        rows.append(q)
        say(f"a = {a:.4g}: r0 = {q['r0']:.10g}, energy {q['energy']:.10g}")
        if not q["converged"]:
            break
        solved.append((a, out.x))
    good = [r for r in rows if r["converged"]]
    fit = None
    if len(good) >= 2:
        (a1, r1), (a2, r2) = ((r["amplitude"], r["r0"]) for r in good[:2])
        fit = r1 - (r2 - r1) * a1**2 / (a2**2 - a1**2)
    return {"constraint": constraint, "cs": str(cs), "r0_start": float(r0_star),
            "singular_value_ratio": smallest, "r0_bifurcation": fit, "rows": rows,
            "message": "traced" if len(good) == len(amplitudes) else
            f"stopped after {len(good)} of {len(amplitudes)} amplitudes (not converged)"}
