"""The dense profile of a solved shape: the state at any arclength, samples, outline.

``Shape.profile(ell)`` is the state at arclength ``ell`` from the equator
(0 <= ell <= ell_p), at the working precision, as a ``ProfileState`` (named
fields r, z, Theta, P_Theta, P_R, area, volume, mean_curvature, energy: the
integrals run from the equator).  ``quantities(ell)`` adds the curvatures and
the energy density; ``sample(n)`` gives numpy arrays over [0, ell_p];
``outline(n)`` the closed outline (the meridian mirrored about the equator
and the axis) for plotting.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _generated_shape as gen
from . import problem as pb

STATE_FIELDS = gen.STATE_NAMES  # r, z, Theta, P_Theta, P_R, area, volume, mean_curvature, energy


class ProfileState(NamedTuple):
    """The state at one arclength (mpmath numbers at the working precision).

    r, z: the meridian (z from the equatorial plane); Theta: the tangent angle;
    P_Theta = r kappa and P_R: the Hamiltonian momenta (App. B); area, volume,
    mean_curvature, energy: the integrals a, v, m, h_B from the equator to ell
    (for the whole vesicle at ell = ell_p; the sphere has 1 for each).
    """

    r: object
    z: object
    Theta: object
    P_Theta: object
    P_R: object
    area: object
    volume: object
    mean_curvature: object
    energy: object


assert ProfileState._fields == STATE_FIELDS


class ProfileSample(NamedTuple):
    """Samples over [0, ell_p] (numpy float arrays, double precision).

    kappa = k - c_s (the curvature measured from the spontaneous curvature; the
    energy density is kappa^2 / 2, bending energy per area in units of k_B / R_S^2),
    k = the mean curvature (sum of the principal curvatures; the sphere has k = 2).
    """

    ell: np.ndarray
    r: np.ndarray
    z: np.ndarray
    Theta: np.ndarray
    kappa: np.ndarray
    k: np.ndarray
    energy_density: np.ndarray


class Profile:
    """Dense profile: the state (integrals from the equator) at any ell in [0, ell_p]."""

    def __init__(self, ctx, system, x, dps, totals):
        # the dense integrations run on first use (a solve that is only printed needs
        # none of them: 0.25 s of a 1.8 s profiled 30-digit solve)
        self.ctx, self.dps = ctx, dps
        self.system = system
        self.x = x
        self.cs = system.params.cs
        self.r0 = system.r0
        self.ell_p = x[pb.X_ELL]
        self.s0 = ctx.mpf(system.layout.s0)
        self.ell_K = ctx.mpf(system.layout.nodes[-1])
        # integrals at the pole (from the converged evaluation, not recomputed)
        self.pole_totals = [totals.get(i, ctx.zero) for i in range(len(STATE_FIELDS))]
        self._dense = None

    def _segments(self):
        """(interior segments [(lo, hi, dense, offsets)], the pole segment's dense
        solution, the pole series' coefficients), integrated once."""
        if self._dense is None:
            ctx, system, x = self.ctx, self.system, self.x
            segments = []
            offset = [ctx.zero] * len(STATE_FIELDS)
            bounds = [ctx.zero] + [ctx.mpf(v) for v in system.layout.nodes]
            for j, key in enumerate(system.segment_keys()[:-1]):
                y, seg = system.run_segment(key, x, dense=True)
                segments.append((bounds[j], bounds[j + 1], seg, list(offset)))
                offset = [o + y[i] if i not in pb.DYNAMIC else 0 for i, o in enumerate(offset)]
            _y, pole_seg = system.run_segment("pole", x, dense=True)
            coefs = pb.pole_coefficients(x[pb.X_CP], system._par(x), system.b.q)
            self._dense = (segments, pole_seg, coefs)
        return self._dense

    def _ell(self, ell):
        """ell as a number of the working precision: a float or a string is read as the
        decimal it spells (0.1 is 1/10, not the nearest double)."""
        ctx = self.ctx
        if type(ell).__name__ == "mpf":
            v = ctx.mpf(ell)
        else:  # every digit given (asymptotics.inputs.exact_real: decimals, numpy, ...)
            try:
                v = pb.exact_real("ell", ell).at(ctx)
            except pb.InputError:
                raise ValueError(f"ell: expected a real number, got {ell!r}") from None
        slack = ctx.mpf(10) ** (-self.dps) * 10  # ell_p as printed is rounded to dps
        if not (-slack <= v <= self.ell_p + slack):
            raise ValueError(f"ell: expected 0 <= ell <= ell_p = {ctx.nstr(self.ell_p, 8)}, "
                             f"got {ell!r}")
        return min(max(v, ctx.zero), self.ell_p)

    def __call__(self, ell) -> ProfileState:
        ell = self._ell(ell)
        if ell == 0:  # the ring: its boundary values, not an interpolant's (r = r0, z = 0)
            angle = getattr(self.system, "ring_angle", None)  # a pinned ring's half: tilted
            y = pb.equator_state(self.ctx.mpf, self.r0, self.x[pb.X_P0], self.x[pb.X_Q0],
                                 self.ctx.pi / 2 if angle is None else angle)
            return ProfileState(*y)
        segments, pole_seg, coefs = self._segments()
        for lo, hi, seg, off in segments:
            if lo <= ell <= hi:
                y = seg(ell)
                return ProfileState(*[y[i] + off[i] if i not in pb.DYNAMIC else y[i]
                                      for i in range(len(y))])
        # pole side: integrals relative to the pole, shift by the totals; at ell = ell_p
        # the series' constant terms, the boundary values r = 0, Theta = pi exactly
        if ell >= self.ell_p - self.s0:
            y = pb.pole_state(coefs, self.ell_p - ell, self.ctx.pi)
        else:
            y = pole_seg(ell)
        tot = self.pole_totals
        return ProfileState(*[y[i] + tot[i] if i not in pb.DYNAMIC else y[i]
                              for i in range(len(y))])

    def quantities(self, ell) -> dict:
        """The state's r, z, Theta with kappa = k - c_s, the mean curvature k, the energy
        density kappa^2 / 2 (per area) and kappa^2 r / 4 (d h_B / d ell) at ell."""
        v = self._ell(ell)
        y = self(v)
        r = y.r
        kappa = 2 * self.x[pb.X_CP] - self.cs if r == 0 else y.P_Theta / r  # the pole: 2 c_p - c_s
        return {"ell": v, "r": r, "z": y.z, "Theta": y.Theta, "kappa": kappa,
                "k": kappa + self.cs, "energy_density": kappa**2 / 2,
                "energy_per_length": kappa**2 * r / 4}

    def sample(self, n: int = 200) -> ProfileSample:
        """n points evenly spaced in ell over [0, ell_p] (both ends included), as floats."""
        if isinstance(n, bool) or not isinstance(n, int) or n < 2:
            raise ValueError(f"n: expected an integer >= 2, got {n!r}")
        # the last point is ell_p itself, not ell_p * (n-1) / (n-1), which can be an ulp
        # off and put the pole at r = +-1e-41 (an outline that does not close)
        ells = [self.ell_p * i / (n - 1) for i in range(n - 1)] + [self.ell_p]
        cols = {k: [] for k in ProfileSample._fields}
        for e in ells:
            q = self.quantities(e)
            for k in ProfileSample._fields:
                cols[k].append(float(q[k]))
        return ProfileSample(**{k: np.array(v) for k, v in cols.items()})

    def outline(self, n: int = 200):
        """(x, y, energy_density): the closed outline through both poles, the meridian
        (r, z) mirrored about the equator (z -> -z) and the axis (r -> -r); x = +-r,
        y = +-z, and the energy density at each point (for colouring)."""
        s = self.sample(n)
        # from the upper pole down the right side to the lower pole, then up the left side
        right_x = np.concatenate([s.r[::-1], s.r[1:]])
        right_y = np.concatenate([s.z[::-1], -s.z[1:]])
        right_e = np.concatenate([s.energy_density[::-1], s.energy_density[1:]])
        x = np.concatenate([right_x, -right_x[::-1][1:]])
        y = np.concatenate([right_y, right_y[::-1][1:]])
        e = np.concatenate([right_e, right_e[::-1][1:]])
        return x, y, e
