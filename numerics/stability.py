"""Stability of a computed shape: the spectrum of the second variation (issue 26, part 1).

The second variation of L = E_bend + mu A - p V about the mirror-symmetric equilibrium,
for normal displacements w = psi(ell) cos(m phi), is derived in
``asymptotics/second_variation.py`` and generated into ``_generated_stability``: a
quadratic form Q_m[psi] = int sum c_ij psi^(i) psi^(j) d ell over the half meridian
0 <= ell <= ell_p.  Displacements even or odd about the ring's plane are independent
sectors; on the half meridian they differ only at the ring:

* the ring: psi(0) = 0 (the surface keeps passing through the ring; the membrane
  slides through it); even modes also psi'(0) = 0 (no kink at the ring);
* the pole (regularity of psi(ell) cos(m phi)): m = 0 psi'(ell_p) = 0; m = 1
  psi(ell_p) = 0; m >= 2 psi = psi' = 0;
* the global constraint (fixed area or volume) at first order: int k psi dA = 0 or
  int psi dA = 0 for the even m = 0 modes (odd ones keep it by antisymmetry; no
  constraint on each half: the halves exchange membrane and volume through the ring);
  at second order it is in L's multiplier term, so Q is the Hessian of L on the
  constraint's tangent space.

Discretisation: psi a Legendre series of degree ``degree`` in ell (the endpoints
cluster the resolution at the ring and the pole, where the disc's rim and the neck's
catenoid live), the boundary and constraint conditions as a null space, Gauss-Legendre
quadrature, and the generalised symmetric eigenproblem K a = lambda M a with M the
L2(dA) metric.  Eigenvalues are those of the Hessian d^2 L/d eps^2 in that metric
(units k_B / R_S^4: lambda ||w||^2 / 2 is the energy of the displacement eps w).  The
base shape is evaluated at the working precision (Theta' and Theta'' from the state,
no cancellation in double near the pole) and the spectrum in double; the discretisation
error is estimated by the change from degree n to 3n/2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.polynomial import legendre as leg
from scipy import linalg

from . import _generated_shape as gen
from . import _generated_stability as sg
from . import problem as pb

PARITIES = ("even", "odd")


def with_error(value, error) -> str:
    """``value`` to the significant digits its ``error`` leaves, plus one guard digit
    (at least two digits; 0 within its error is still printed with its magnitude)."""
    value, error = float(value), float(error)
    if value == 0 or not math.isfinite(value):
        return repr(value)
    digits = math.floor(math.log10(abs(value))) - math.floor(math.log10(max(error, 1e-300)))
    return f"{value:.{max(2, min(17, digits + 2))}g}"


@dataclass(frozen=True)
class Sector:
    """The lowest eigenvalues of the second variation for one (m, parity).

    ``eigenvalues``: ascending (double precision); ``errors``: their discretisation
    error estimates (change from degree n to 3n/2); ``index``: how many are negative
    beyond their error; ``uncertain``: how many lie within their error of zero."""

    m: int
    parity: str
    eigenvalues: tuple
    errors: tuple
    index: int
    uncertain: int

    def to_dict(self) -> dict:
        """Eigenvalues as decimal strings with the digits their error supports and one
        guard digit; errors with two digits."""
        return {"m": self.m, "parity": self.parity, "index": self.index,
                "uncertain": self.uncertain,
                "eigenvalues": [with_error(v, e) for v, e in zip(self.eigenvalues,
                                                                  self.errors)],
                "errors": [f"{float(v):.1e}" for v in self.errors]}


@dataclass(frozen=True)
class Stability:
    """The spectrum of a shape per (m, parity).  ``index``: the number of unstable
    directions (an m > 0 sector counts twice: cos(m phi) and sin(m phi)); ``stable``:
    index 0 and no eigenvalue within its error of zero (else None: undecided)."""

    sectors: tuple
    degree: int
    index: int
    stable: bool | None
    notes: tuple = field(default=())

    def sector(self, m: int, parity: str) -> Sector:
        for s in self.sectors:
            if s.m == m and s.parity == parity:
                return s
        raise KeyError((m, parity))

    def to_dict(self) -> dict:
        return {"index": self.index, "stable": self.stable, "degree": self.degree,
                "sectors": [s.to_dict() for s in self.sectors], "notes": list(self.notes)}


class BaseShape:
    """The base shape's r, Theta, Theta', Theta'' at points of the half meridian (floats
    computed from the working-precision profile) and its parameters."""

    def __init__(self, profile, mu, p, constraint):
        self.profile = profile
        self.ctx = profile.ctx
        self.ell_p = profile.ell_p
        self.mu, self.p, self.cs = float(mu), float(p), float(profile.cs)
        self._mp_par = (self.ctx.mpf(mu), self.ctx.mpf(p), profile.cs)
        self.constraint = constraint

    def at(self, ells):
        """(r, Theta, t1, t2) as float arrays at the arclengths ``ells`` (mpf, interior
        points: r > 0)."""
        ctx = self.ctx
        mu, p, cs = self._mp_par
        q = lambda a, b: ctx.mpf(a) / b  # noqa: E731
        out = np.empty((4, len(ells)))
        for k, ell in enumerate(ells):
            y = self.profile(ell)
            r, th, P = y.r, y.Theta, y.P_Theta
            s, c = ctx.sin(th), ctx.cos(th)
            t1 = (P - s) / r + cs  # kappa = P_Theta / r = Theta' + sin(Theta)/r - c_s
            dP = gen.rhs(*y, mu, p, cs, ctx.sin, ctx.cos, q)[3]
            # t2 = d/d ell ((P - sin Theta)/r), r' = cos Theta
            t2 = (dP - c * t1) / r - (P - s) * c / r**2
            out[:, k] = [float(r), float(th), float(t1), float(t2)]
        return out


def _legendre_values(x, degree, scale):
    """Values and first two ell-derivatives of P_0..P_degree at x in [-1, 1]
    (d x / d ell = scale)."""
    eye = np.eye(degree + 1)
    V = [leg.legval(x, eye).T]
    V.append(leg.legval(x, leg.legder(eye, 1)).T * scale)
    V.append(leg.legval(x, leg.legder(eye, 2)).T * scale**2)
    return V


class Discretisation:
    """Quadrature nodes on [0, ell_p] and the base shape there, shared by every sector
    and degree (the profile is evaluated once).

    ``breaks``: interior arclengths that split the meridian into elements, each with its
    own Legendre series of the degree asked and its own Gauss nodes, joined with psi and
    psi' continuous (the form needs psi in H^2): a neck much thinner than the vesicle
    gets an element of its own.  Without breaks, one series over [0, ell_p]."""

    def __init__(self, base: BaseShape, n_quad: int, breaks=(), pinned: bool = False):
        self.base = base
        # a ring that lipids cannot pass (fixed area): each half keeps its own area, so
        # the odd m = 0 modes are held to int_half k psi dA = 0 too (docs/stability.md)
        self.pinned = pinned
        ctx = base.ctx
        x, wq = leg.leggauss(n_quad)
        self.ell_p = float(base.ell_p)
        ends = [ctx.zero] + [ctx.mpf(v) for v in breaks] + [base.ell_p]
        self.elements = []  # (x nodes, d x / d ell, slice of the global nodes)
        ells, weights = [], []
        for lo, hi in zip(ends, ends[1:]):
            half = (hi - lo) / 2
            # nodes at the working precision (x from doubles is exact as a double)
            ells += [lo + half * (1 + ctx.mpf(float(v))) for v in x]
            weights.append(wq * float(half))
            k = len(self.elements)
            self.elements.append((x, 1 / float(half), slice(k * n_quad, (k + 1) * n_quad)))
        self.ells = ells
        self.breaks = tuple(float(v) for v in breaks)
        # one element: the attributes as they always were
        self.x, self.wq = x, wq
        self.scale = self.elements[0][1]
        self.weights = np.concatenate(weights)
        self.r, self.Theta, self.t1, self.t2 = base.at(self.ells)

    def values(self, degree):
        """[V0, V1, V2]: psi, psi', psi'' of every basis function (P_0..P_degree on each
        element, element after element) at every node; block diagonal."""
        if len(self.elements) == 1:
            return _legendre_values(self.x, degree, self.scale)
        n, nb = len(self.weights), degree + 1
        out = [np.zeros((n, nb * len(self.elements))) for _ in range(3)]
        for k, (x, scale, sl) in enumerate(self.elements):
            for V, Ve in zip(out, _legendre_values(x, degree, scale)):
                V[sl, k * nb:(k + 1) * nb] = Ve
        return out

    def _end_row(self, degree, element, x, order):
        """The row of psi^(order) at x = -1 or 1 of ``element`` in the global basis."""
        eye = np.eye(degree + 1)
        nb = degree + 1
        scale = self.elements[element][1]
        row = np.zeros(nb * len(self.elements))
        row[element * nb:(element + 1) * nb] = leg.legval(
            x, leg.legder(eye, order) if order else eye) * scale**order
        return row

    def _args(self, m):
        b = self.base
        return (self.r, self.Theta, self.t1, self.t2, b.mu, b.p, b.cs, float(m), np.sin,
                np.cos, lambda n, d: n / d)

    def _column(self, value):
        return np.broadcast_to(np.asarray(value, dtype=float), self.weights.shape)

    def first_variation(self):
        return [self._column(a) for a in sg.first_variation_coefficients(*self._args(0))]

    def matrices(self, m, Z, degree):
        """(K, M) on the span of the columns of Z (coefficients of P_0..P_degree): the
        Hessian d^2 L/d eps^2 = 2 Q and the L2(dA) metric, per d ell of the half
        meridian (the factor of the phi average and of the two halves is common to
        both).  Q = r (delta k)^2 / 2 + R: delta k is formed on the constrained basis
        (where the pole's 1/r^2 terms cancel) before it is squared."""
        V = [Vi @ Z for Vi in self.values(degree)]
        w = self.weights
        dk = sum(self._column(d)[:, None] * Vi
                 for d, Vi in zip(sg.curvature_change_coefficients(*self._args(m)), V))
        K = dk.T @ ((w * self.r / 2)[:, None] * dk)
        for (i, j), rij in zip(sg.PAIRS, sg.remainder_coefficients(*self._args(m))):
            rij = self._column(rij)
            if not rij.any():
                continue
            A = V[i].T @ ((w * rij)[:, None] * V[j])
            K += A if i == j else (A + A.T) / 2
        M = V[0].T @ ((w * self.r)[:, None] * V[0])
        return 2 * K, M

    def constraints(self, m, parity, degree):
        """Rows B with B a = 0: the ring, the pole's regularity, the joins of the
        elements and (even m = 0; with a pinned ring odd m = 0 too: each half's area) the
        first-order area or volume constraint."""
        last = len(self.elements) - 1
        ring = lambda k: self._end_row(degree, 0, -1.0, k)  # noqa: E731
        pole = lambda k: self._end_row(degree, last, 1.0, k)  # noqa: E731
        rows = [ring(0)]  # psi(0) = 0
        if parity == "even":
            rows.append(ring(1))  # psi'(0) = 0
        if m == 0:
            rows.append(pole(1))
        elif m == 1:
            rows.append(pole(0))
        else:
            rows += [pole(0), pole(1)]
        for e in range(last):  # psi and psi' continuous where two elements meet
            for k in (0, 1):
                rows.append(self._end_row(degree, e, 1.0, k) -
                            self._end_row(degree, e + 1, -1.0, k))
        if m == 0 and (parity == "even" or self.pinned):
            dA, dV = sg.constraint_coefficients(*self._args(0))
            g = self._column(dA if self.base.constraint == "area" else dV)
            rows.append(self.values(degree)[0].T @ (self.weights * g))
        return np.array(rows)

    def eigenvalues(self, m, parity, degree):
        Z = linalg.null_space(self.constraints(m, parity, degree))
        K, M = self.matrices(m, Z, degree)
        return linalg.eigh((K + K.T) / 2, (M + M.T) / 2, eigvals_only=True)


def _check_int(name, value, lo, hi):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not \
            lo <= value <= hi:
        raise pb.InputError(name, f"an integer in [{lo}, {hi}]", value)
    return int(value)


DEGREES = (12, 16, 24, 32, 48, 64, 96, 128, 192, 256)


def _sector(disc, m, parity, degrees, count):
    """(eigenvalues, errors, degree) of one sector.  Every degree of the ladder is
    solved; the error at degree d_k is the largest of its change from d_(k-1) and its
    changes to every higher degree beyond their roundoff floors (two or three
    under-resolved degrees can agree while a mode localised at a thin neck only appears
    at a higher one; at the top degree twice the change from below), plus its own
    roundoff floor, 64 ulps of the pencil's largest eigenvalue (it grows like degree^8:
    high degrees lose digits); the degree with the smallest error is kept."""
    lams, floors = [], []
    for d in degrees:
        spectrum = disc.eigenvalues(m, parity, d)
        lams.append(spectrum[:count])
        floors.append(64 * np.finfo(float).eps * abs(spectrum[-1]))
    k = min(len(v) for v in lams)
    lams = [v[:k] for v in lams]
    best = None
    for j in range(1, len(lams)):
        below = np.abs(lams[j] - lams[j - 1])
        if j == len(lams) - 1:
            err = 2 * below
        else:
            above = np.max([np.maximum(np.abs(lams[i] - lams[j]) - floors[i], 0)
                            for i in range(j + 1, len(lams))], axis=0)
            err = np.maximum(below, above)
        err = err + floors[j]
        size = float(np.max(err / np.maximum(1.0, np.abs(lams[j]))))
        if best is None or size < best[0]:
            best = (size, lams[j], err, degrees[j])
    return best[1], best[2], best[3]


def thinnest_neck(disc):
    """(radius, arclength) of the smallest interior local minimum of r on the quadrature
    nodes (a neck), or None."""
    r = disc.r
    inner = [i for i in range(1, len(r) - 1) if r[i] < r[i - 1] and r[i] <= r[i + 1]]
    if not inner:
        return None
    i = min(inner, key=lambda k: r[k])
    return float(r[i]), disc.ells[i]


# A neck narrower than this gets an element of its own, ell_neck +- NECK_WIDTHS radii: one
# Legendre series over the meridian misses a mode localised there (fixed area c_s = 3,
# r0 = 1.17, radius 0.07: the negative eigenvalues appear at degree 128 with one series,
# at 32 with the split)
THIN_NECK = 0.1
NECK_WIDTHS = 3


RINGS = ("sliding", "pinned")


def stability(shape, m_max: int = 2, *, max_degree: int = 96, count: int = 4,
              ring: str = "sliding") -> Stability:
    """The lowest ``count`` eigenvalues of the second variation of ``shape`` (a converged
    ``Shape`` from ``solve``) for m = 0..m_max, even and odd about the ring's plane.

    Each sector is solved at the Legendre degrees 12, 16, 24, ... up to ``max_degree``
    and keeps the degree where the eigenvalues change least (``_sector``); that change
    is the error estimate.  An eigenvalue counts as negative (unstable) only
    beyond its error; one within its error of zero makes ``stable`` None (undecided,
    said in ``notes``).

    ``ring``: "sliding" (the paper's: the membrane slides through the ring, the halves
    exchange membrane) or "pinned" (fixed area: a ring that lipids cannot pass, each
    half keeps its area -- the symmetric shape at area fraction 1/2; one more constraint
    on the odd m = 0 modes, so their eigenvalues can only rise)."""
    if ring not in RINGS:
        raise pb.InputError("ring", "'sliding' or 'pinned'", ring)
    m_max = _check_int("m_max", m_max, 0, 20)
    max_degree = _check_int("max_degree", max_degree, 16, 400)
    count = _check_int("count", count, 1, 50)
    if not getattr(shape, "success", False) or shape.profile is None:
        raise pb.InputError("shape", "a converged Shape from solve", shape)
    if ring == "pinned" and shape.constraint != "area":
        raise pb.InputError("ring", "'sliding' at fixed volume (the area is free there: a "
                            "pinned ring holds no more than a sliding one)", ring)
    pinned = ring == "pinned"
    base = BaseShape(shape.profile, shape.mu, shape.p, shape.constraint)
    degrees = [d for d in DEGREES if d < max_degree] + [max_degree]
    n_quad = 2 * max_degree + 16
    disc = Discretisation(base, n_quad, pinned=pinned)
    sectors, total, undecided, used = [], 0, 0, 0
    # what the shape's reader must know stays with its spectrum (e.g. past self-contact
    # the profile self-intersects: a spectrum of an unphysical shape)
    notes = [f"the shape: {n}" for n in getattr(shape, "notes", ()) or ()]
    neck = thinnest_neck(disc)
    if neck is not None and neck[0] < THIN_NECK:
        rho, at = neck
        ell_p = float(base.ell_p)
        lo, hi = max(float(at) - NECK_WIDTHS * rho, 0.02 * ell_p), min(
            float(at) + NECK_WIDTHS * rho, 0.98 * ell_p)
        disc = Discretisation(base, n_quad, breaks=(lo, hi), pinned=pinned)
        notes.append(f"a neck of radius {rho:.3g} at ell = {float(at):.4g}: the meridian "
                     f"is split there ([{lo:.4g}, {hi:.4g}] an element of its own); necks "
                     "much thinner lose digits to roundoff (the errors say how many)")
    for m in range(m_max + 1):
        for parity in PARITIES:
            lam, err, d = _sector(disc, m, parity, degrees, count)
            used = max(used, d)
            neg = int(np.sum(lam < -err))
            near = int(np.sum(np.abs(lam) <= err))
            sectors.append(Sector(m, parity, tuple(lam), tuple(err), neg, near))
            total += neg * (1 if m == 0 else 2)
            undecided += near
            if near:
                notes.append(f"m = {m} {parity}: an eigenvalue within its discretisation "
                             "error of zero (a marginal mode)")
    stable = None if undecided else total == 0
    return Stability(tuple(sectors), used, total, stable, tuple(notes))


def first_variation_residual(shape, degree: int = 24) -> float:
    """max over test functions psi (Legendre P_k(ell) with psi(0) = psi'(0) = 0 and
    psi'(ell_p) = 0, normalised in L2(dA)) of |int (a0 psi + a1 psi' + a2 psi'') d ell|:
    zero on an equilibrium up to the quadrature's and the shape's errors (a check of
    the derivation's conventions against the shape equations)."""
    base = BaseShape(shape.profile, shape.mu, shape.p, shape.constraint)
    disc = Discretisation(base, 2 * degree + 16)
    V = _legendre_values(disc.x, degree, disc.scale)
    g = sum(ai @ (disc.weights[:, None] * Vi) for ai, Vi in zip(disc.first_variation(), V))
    eye = np.eye(degree + 1)
    B = np.array([leg.legval(-1.0, eye), leg.legval(-1.0, leg.legder(eye)),
                  leg.legval(1.0, leg.legder(eye))])
    Z = linalg.null_space(B)
    M = V[0].T @ ((disc.weights * disc.r)[:, None] * V[0])
    # the test functions orthonormal in L2(dA): the residual's size per unit norm
    L = np.linalg.cholesky(Z.T @ M @ Z)
    coeffs = np.linalg.solve(L, Z.T @ g)
    return float(np.max(np.abs(coeffs)))


__all__ = ["Sector", "Stability", "stability", "first_variation_residual"]
