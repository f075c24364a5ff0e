"""Multiple shooting over any number backend (``numerics.backends``): the residual
and the Jacobian.  Newton is ``numerics.newton``.

Segments: the equator segment [0, l_1] (forward), interior segments
[l_j, l_{j+1}] started from unknown states, and the pole segment started
from the pole series at l_p - s0 and integrated back to l_K.  The dynamic
variables (r, Theta, P_Theta, P_R) match at every node; the constraint
(area or volume = 1) closes the system.  With K = 1 this is two-sided
shooting; more nodes tame the exponential growth across flat discs and the
power-law growth away from a small neck.

Unknown vector: [P0, Q0, lam, c_p, ell_p] + [r, Theta, P_Theta, P_R] per
interior node.  The Jacobian is by forward differences with a step of
10^(-wp/2) at the working precision wp (dps + guard digits), segment by
segment: a change of one unknown re-integrates only the segments it enters.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np

from . import _generated_shape as gen
from . import linear
from . import problem as pb

N_HEAD = pb.N_HEAD  # P0, Q0, lam, c_p, ell_p (problem.X_*)
# The equator segment runs in the neck's logarithmic variable where its first node lies
# at least this many ring radii out (``ShootingSystem.neck``).
NECK_VARIABLE_MIN_RATIO = 20


@dataclass
class Layout:
    """Node positions (absolute arclengths) and the pole offset, fixed during a Newton solve."""

    nodes: tuple  # l_1 < ... < l_K
    s0: float

    @property
    def n_interior(self) -> int:
        return len(self.nodes) - 1


@dataclass
class Evaluation:
    residual: list
    ends: dict  # segment key -> end state
    totals: dict = field(default_factory=dict)


class ShootingSystem:
    """Residual and Jacobian of the multiple-shooting equations."""

    def __init__(self, backend, constraint, cs, r0, layout: Layout):
        self.b = backend
        self.constraint = constraint
        # an exact input (ExactReal) at the backend's precision, every digit (a float
        # backend takes its double view)
        at = getattr(backend, "ctx", None)
        self.params = pb.Params(constraint, cs.at(at) if at is not None and isinstance(
            cs, pb.ExactReal) else backend.num(cs))
        self.r0 = r0.at(at) if at is not None and isinstance(r0, pb.ExactReal) else \
            backend.num(r0)
        self.layout = layout
        self.i_constraint = pb.I_A if constraint == "area" else pb.I_V
        self.n = N_HEAD + 4 * layout.n_interior
        # Theta at the ring: None is pi/2 (the mirror-symmetric shapes); a number for the
        # halves of a pinned ring (``branches.pinned``), whose tangent there may tilt
        self.ring_angle = None

    # -- segments -----------------------------------------------------------------
    def _par(self, x):
        return self.params(x[pb.X_LAM], self.b.zero)

    def segment_start(self, key, x):
        """(y0, t0, t1) of a segment: the ring's state at 0 to the first node ("eq"), an
        interior node's state to the next (("in", j): node j+1 to node j+2), or the
        pole series at ell_p - s0 back to the last node ("pole")."""
        b = self.b
        nodes = self.layout.nodes
        if key == "eq":
            angle = b.half_pi if self.ring_angle is None else self.ring_angle
            y0 = pb.equator_state(b.num, self.r0, x[pb.X_P0], x[pb.X_Q0], angle)
            return y0, b.zero, b.num(nodes[0])
        if key == "pole":
            coefs = pb.pole_coefficients(x[pb.X_CP], self._par(x), b.q)
            s0 = b.num(self.layout.s0)
            return pb.pole_state(coefs, s0, b.pi), x[pb.X_ELL] - s0, b.num(nodes[-1])
        j = key[1]
        k = N_HEAD + 4 * j
        z = b.zero
        y0 = [x[k], z, x[k + 1], x[k + 2], x[k + 3], z, z, z, z]
        return y0, b.num(nodes[j]), b.num(nodes[j + 1])

    def segment_keys(self):
        return ["eq"] + [("in", j) for j in range(self.layout.n_interior)] + ["pole"]

    def run_segment(self, key, x, dense=False):
        """(end state, dense solution or None) of one segment."""
        y0, t0, t1 = self.segment_start(key, x)
        neck = self.neck(key)
        if neck is not None:
            return self.b.integrate(y0, t0, t1, self._par(x), dense, neck=neck)
        return self.b.integrate(y0, t0, t1, self._par(x), dense)

    def neck(self, key):
        """The ring radius where segment ``key`` runs in the neck's logarithmic variable
        (``taylor.neck_tape``), else None: the equator segment, on a backend that has
        it, where the first node lies at least ``NECK_VARIABLE_MIN_RATIO`` ring radii out
        (measured at 30 digits, c_s = 0: the equator segment 1.7x faster at r0 = 1e-2,
        1.9x at 1e-6; 0.98x at 0.1, 0.82x at 0.5)."""
        if key != "eq" or not getattr(self.b, "neck_variable", False):
            return None
        if not 0 < NECK_VARIABLE_MIN_RATIO * self.r0 <= self.layout.nodes[0]:
            return None
        return self.r0

    def at_r0(self, r0):
        """The same system at another ring radius (a shallow copy; r0 enters only the
        equator segment's start)."""
        other = copy.copy(self)
        other.r0 = r0
        return other

    def depends(self, i):
        """Segments that unknown i enters."""
        if i in (pb.X_P0, pb.X_Q0):
            return ["eq"]
        if i == pb.X_LAM:
            return self.segment_keys()
        if i in (pb.X_CP, pb.X_ELL):
            return ["pole"]
        return [("in", (i - N_HEAD) // 4)]

    # -- residual ---------------------------------------------------------------
    def assemble(self, x, ends):
        keys = self.segment_keys()
        res = []
        K = self.layout.n_interior
        for j in range(K):
            left = ends[keys[j]]
            k = N_HEAD + 4 * j
            node = (x[k], x[k + 1], x[k + 2], x[k + 3])
            res.extend(left[i] - v for i, v in zip(pb.DYNAMIC, node))
        left, pole = ends[keys[K]], ends["pole"]
        res.extend(left[i] - pole[i] for i in pb.DYNAMIC)
        totals = {}
        for comp in (pb.I_Z, pb.I_A, pb.I_V, pb.I_M, pb.I_E):
            totals[comp] = sum((ends[k][comp] for k in keys[:-1]), self.b.zero) - pole[comp]
        res.append(totals[self.i_constraint] - 1)
        return res, totals

    def evaluate(self, x):
        ends = {"eq": self.run_segment("eq", x)[0]}
        ends.update(self._interior_ends(x))
        ends["pole"] = self.run_segment("pole", x)[0]
        res, totals = self.assemble(x, ends)
        return Evaluation(res, ends, totals)

    def _batched(self) -> bool:
        """Interior segments in one compiled call (double precision, several nodes)."""
        return self.layout.n_interior > 1 and self.b.batched

    def _interior_ends(self, x):
        """End states of the interior segments: one compiled call for all of them where
        the backend batches, else one integration each."""
        K = self.layout.n_interior
        if self._batched():
            E, _S = self._interior_batch(x, False)
            return {("in", j): list(E[j]) for j in range(K)}
        return {("in", j): self.run_segment(("in", j), x)[0] for j in range(K)}

    def _interior_batch(self, x, variational):
        K = self.layout.n_interior
        lay = np.asarray(self.layout.nodes, dtype=float)
        nodes = np.asarray([float(v) for v in x[N_HEAD:N_HEAD + 4 * K]]).reshape(K, 4)
        y0 = np.zeros((K, pb.N_STATE))
        y0[:, list(pb.DYNAMIC)] = nodes
        return self.b.integrate_interior(y0, lay[:-1], lay[1:], self._par(x), variational)

    def column(self, x, base: Evaluation, i: int, h):
        """Residual after x[i] += h, re-integrating only the segments x[i] enters."""
        xp = list(x)
        xp[i] = x[i] + h
        ends = dict(base.ends)
        for key in self.depends(i):
            ends[key] = self.run_segment(key, xp)[0]
        return self.assemble(xp, ends)[0]

    def jacobian(self, x, base: Evaluation):
        """dF/dx at x: from the variational equations where the backend integrates
        them (double precision), else by forward differences."""
        if self.b.variational:
            return self.linearise(x)[1]
        return _fd_jacobian(self, x, base)

    def exact_jacobian(self, x):
        """dF/dx at x from the variational equations at the backend's precision (at the
        working precision: the tangent-linear Taylor tape, about 20-35 residuals' cost;
        ``newton`` asks for it when the chord stalls)."""
        return self.linearise(x)[1]

    def with_backend(self, backend):
        """The same system on another backend (another precision): c_s, r0 and the ring's
        angle as this system holds them, the same layout."""
        num = backend.num
        other = ShootingSystem(backend, self.constraint, num(self.params.cs), num(self.r0),
                               self.layout)
        other.ring_angle = None if self.ring_angle is None else num(self.ring_angle)
        return other

    def second_derivative(self, x, v, w):
        """F_xx[v, w] at x (n numbers at the backend's precision): the derivative along w
        of the exact Jacobian's product with v, by a central difference.  At the working
        precision (d digits) both Jacobians are the tangent tape's on this system at
        3 d / 2 + 5 digits (``with_backend``) with the step 10^-(d/2 + 2): truncation
        ~10^-(d+4), rounding ~10^-(d+3), so F_xx to about d digits; in double precision
        the variational Jacobians with the step 1e-4 max(1, |head unknowns|) (about 8
        digits).  ``turning`` takes w^T F_xx[v, v], a cusp's quadratic coefficient."""
        ctx = getattr(self.b, "ctx", None)
        n = self.n
        if ctx is None:
            system = self
            h = 1e-4 * max(1.0, float(np.max(np.abs(np.asarray(x[:N_HEAD], dtype=float)))))
            xx, vv, ww = (np.asarray(t, dtype=float) for t in (x, v, w))
        else:
            import mpmath  # noqa: PLC0415 (the working precision only)

            from . import backends as bk  # noqa: PLC0415
            from .taylor import TaylorIntegrator  # noqa: PLC0415

            ctx2 = mpmath.MPContext()
            ctx2.dps = ctx.dps + ctx.dps // 2 + 5
            system = self.with_backend(bk.MPBackend(ctx2, TaylorIntegrator(ctx2)))
            h = ctx2.mpf(10) ** -(ctx.dps // 2 + 2)
            xx, vv, ww = (np.array([ctx2.mpf(t) for t in u], dtype=object) for u in (x, v, w))
        ends = []
        for sign in (1, -1):
            J = system.linearise(list(xx[:n] + sign * h * ww[:n]))[1]
            if ctx is None:
                ends.append(linear.dense(J) @ vv)
            else:  # object arrays, or ``linear.ObjectSparse`` above SPARSE_MIN unknowns
                ends.append(J.dot(vv) if isinstance(J, linear.ObjectSparse) else np.dot(J, vv))
        d = (ends[0] - ends[1]) / (2 * h)
        return d if ctx is None else np.array([ctx.mpf(t) for t in d], dtype=object)

    # -- the exact (variational) Jacobian ---------------------------------------------
    def segment_sensitivities(self, x):
        """Per segment: (end state, {column: d end / d column}) in one variational pass.

        Columns are unknown indices, or "r0" and "cs" (the parameters a chart or a
        fixed-unknown system moves), or "ring_angle" (Theta at the ring's start).  Each
        value is a 9-vector (ndarray).
        """
        b = self.b
        par = self._par(x)
        i_lam = pb.lam_column(self.constraint)  # mu or p in JACOBIAN_VARIABLES
        ny = pb.N_STATE
        out = {}
        keys = self.segment_keys()
        if self._batched():
            E, S = self._interior_batch(x, True)
            out["interior"] = (E, S, i_lam)
            keys = ["eq", "pole"]
        for key in keys:
            y0, t0, t1 = self.segment_start(key, x)
            neck = self.neck(key)
            y1, S = (b.integrate_variational(y0, t0, t1, par) if neck is None else
                     b.integrate_variational(y0, t0, t1, par, neck=neck))
            if key == "pole":
                out[key] = y1, self._pole_columns(x, par, i_lam, y0, S)
                continue
            if key == "eq":
                # S columns: d / d(r, Theta, P_Theta, P_R at the start; mu, p, c_s)
                cols = {pb.X_P0: S[:, 2], pb.X_Q0: S[:, 3], "r0": S[:, 0],
                        "ring_angle": S[:, 1]}
            else:
                k = N_HEAD + 4 * key[1]
                cols = {k + m: S[:, m] for m in range(4)}
            cols[pb.X_LAM] = S[:, i_lam].copy()
            cols["cs"] = S[:, pb.S_CS].copy()
            out[key] = (y1, cols)
        assert all(len(out[k][0]) == ny for k in ("eq", "pole"))
        return out

    def _pole_columns(self, x, par, i_lam, y0, S):
        """The pole segment's columns: its start (the series at ell_p - s0) moves with
        c_p, the multiplier and c_s (derivatives of the series by a complex step: the
        coefficients are polynomials, so the step is exact to rounding), its start
        point with ell_p; ``S`` the sensitivities of the integration from that start."""
        b = self.b
        s0 = b.num(self.layout.s0)
        dyn = list(pb.DYNAMIC)

        ctx = getattr(b, "ctx", None)  # the mp backend's context (None: double)

        def phi(v):  # d y1 / d y0 applied to v (identity on z and the integrals)
            out = b.vector(v)
            out[dyn] = 0.0
            return out + S[:, :4] @ b.vector(v)[dyn]

        def dstart(wrt):  # d(start state)/d(c_p, mu, p, c_s)[wrt]
            coefs = pb.pole_coefficient_derivatives(x[pb.X_CP], par, wrt, ctx=ctx)
            return b.vector(pb.pole_state(coefs, s0, 0.0))

        d_cp, d_lam, d_cs = dstart(0), dstart(1 if self.constraint == "area" else 2), dstart(3)
        f0 = b.vector(gen.rhs(*y0, *par, b.sin, b.cos, b.q))
        return {pb.X_CP: phi(d_cp), pb.X_LAM: phi(d_lam) + S[:, i_lam],
                "cs": phi(d_cs) + S[:, pb.S_CS], pb.X_ELL: -phi(f0)}

    def linearise(self, x, extra=()):
        """(Evaluation, J, {name: dF/dname}) at x from one variational pass.

        ``extra`` names parameter columns wanted besides J ("r0", "cs", "ring_angle").  J is a
        dense ndarray, or sparse above ``linear.SPARSE_MIN`` unknowns.
        """
        segs = self.segment_sensitivities(x)
        block = segs.pop("interior", None)
        ends = {k: v[0] for k, v in segs.items()}
        if block is not None:
            ends.update({("in", j): list(block[0][j]) for j in range(len(block[0]))})
        res, totals = self.assemble(x, ends)
        n = self.n
        names = list(extra)
        index = {name: n + i for i, name in enumerate(names)}
        rows, cols, vals = [], [], []

        def add(row, col, value):
            rows.append(row)
            cols.append(col)
            vals.append(value)

        def add_rows(row0, key, comps, sign):
            if key not in segs:
                return  # an interior segment of the block (added below)
            for c, vec in segs[key][1].items():
                col = index.get(c, c) if not isinstance(c, str) else index.get(c)
                if col is None:
                    continue
                for m, comp in enumerate(comps):
                    if vec[comp] != 0:
                        add(row0 + m, col, sign * vec[comp])

        keys = self.segment_keys()
        K = self.layout.n_interior
        dyn = list(pb.DYNAMIC)
        for j in range(K):
            add_rows(4 * j, keys[j], dyn, 1.0)
            for m in range(4):
                add(4 * j + m, N_HEAD + 4 * j + m, -1.0)
        add_rows(4 * K, keys[K], dyn, 1.0)
        add_rows(4 * K, "pole", dyn, -1.0)
        ic = [self.i_constraint]
        for key in keys[:-1]:
            add_rows(4 * K + 4, key, ic, 1.0)
        add_rows(4 * K + 4, "pole", ic, -1.0)
        self.adjust_linearisation(x, add, index)
        rows, cols, vals = (np.array(v) for v in (rows, cols, vals))
        if block is not None:
            r2, c2, v2 = self._interior_triplets(block, index)
            rows, cols, vals = (np.concatenate(p) for p in ((rows, r2), (cols, c2),
                                                               (vals, v2)))
        main = cols < n
        J = self.b.from_triplets(rows[main], cols[main], vals[main], (n, n))
        out = {}
        for name in names:
            col = self.b.zeros(n)
            sel = cols == index[name]
            self.b.add_at(col, rows[sel], vals[sel])
            out[name] = col
        return Evaluation(res, ends, totals), J, out

    def _interior_triplets(self, block, index):
        """Triplets of the interior segments' sensitivities (vectorised): segment j
        ends at node j + 1 (rows 4(j+1) .. 4(j+1)+3) and adds to the constraint row."""
        _E, S, i_lam = block
        K = S.shape[0]
        j = np.arange(K)
        dyn = list(pb.DYNAMIC)
        # rows: the four matched components, then the constraint
        row_of = np.concatenate((4 * (j[:, None] + 1) + np.arange(4)[None, :],
                                 np.full((K, 1), 4 * K + 4)), axis=1)  # (K, 5)
        comps = dyn + [self.i_constraint]
        Sr = S[:, comps, :]  # (K, 5, 7)
        rows, cols, vals = [], [], []
        node_cols = N_HEAD + 4 * j[:, None] + np.arange(4)[None, :]  # (K, 4)
        rows.append(np.repeat(row_of[:, :, None], 4, axis=2).ravel())
        cols.append(np.repeat(node_cols[:, None, :], 5, axis=1).ravel())
        vals.append(Sr[:, :, :4].ravel())
        for name, c in ((pb.X_LAM, i_lam), ("cs", pb.S_CS)):
            col = index.get(name, name) if name == pb.X_LAM else index.get(name)
            if col is None:
                continue
            rows.append(row_of.ravel())
            cols.append(np.full(row_of.size, col))
            vals.append(Sr[:, :, c].ravel())
        return np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)

    def adjust_linearisation(self, x, add, index):
        """Hook for systems whose residual adds terms outside the segments:
        ``add(row, column, value)``; ``index`` maps names of extra columns."""


def _fd_jacobian(system, x, base: Evaluation):
    """Forward differences, one ``system.column`` per unknown."""
    n = system.n
    cols = []
    for i in range(n):
        h = system.b.fd_step(x[i])
        res = system.column(x, base, i, h)
        cols.append([(a - c) / h for a, c in zip(res, base.residual)])
    return [[cols[j][i] for j in range(n)] for i in range(n)]


class FixedUnknownSystem:
    """The shooting system with unknown ``k`` held at ``value`` and r0 solved for instead.

    Near a fold r0 is a bad parameter (the Jacobian of F(x; r0) is singular there);
    an unknown that moves monotonically through the fold is a good one.  The unknown
    vector keeps its layout: slot k carries r0.  r0 enters only the equator segment.
    """

    def __init__(self, base: ShootingSystem, k: int, value):
        if not 0 <= k < N_HEAD:
            raise ValueError(f"k: expected a head unknown 0..{N_HEAD - 1}, got {k}")
        self.base, self.k = base, k
        self.value = base.b.num(value)
        self.b, self.n, self.layout = base.b, base.n, base.layout

    def split(self, y):
        """(x with slot k = value, r0 = y[k])."""
        x = list(y)
        r0, x[self.k] = x[self.k], self.value
        return x, r0

    def evaluate(self, y):
        x, r0 = self.split(y)
        return self.base.at_r0(r0).evaluate(x)

    def column(self, y, ev: Evaluation, i: int, h):
        x, r0 = self.split(y)
        if i != self.k:
            return self.base.at_r0(r0).column(x, ev, i, h)
        moved = self.base.at_r0(r0 + h)
        ends = dict(ev.ends)
        ends["eq"] = moved.run_segment("eq", x)[0]
        return moved.assemble(x, ends)[0]

    def jacobian(self, y, ev: Evaluation):
        if self.b.variational:
            return self.exact_jacobian(y)
        return _fd_jacobian(self, y, ev)

    def exact_jacobian(self, y):
        """As ``ShootingSystem.exact_jacobian``, column k the derivative in r0."""
        x, r0 = self.split(y)
        _ev, J, extra = self.base.at_r0(r0).linearise(x, extra=("r0",))
        if isinstance(J, np.ndarray) and J.dtype == object:  # working precision, dense
            J = J.copy()
            J[:, self.k] = extra["r0"]
            return J
        if isinstance(J, linear.ObjectSparse):
            keep = J.cols != self.k
            nz = [i for i, v in enumerate(extra["r0"]) if v != 0]
            return linear.ObjectSparse(
                np.concatenate((J.rows[keep], np.array(nz, dtype=np.int64))),
                np.concatenate((J.cols[keep], np.full(len(nz), self.k, dtype=np.int64))),
                list(J.vals[keep]) + [extra["r0"][i] for i in nz], J.shape, J.zero)
        return linear.with_column(J, self.k, extra["r0"])
