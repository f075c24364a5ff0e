"""Multiple shooting with Newton, over either number backend.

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

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from . import _generated_shape as gen
from . import linear
from . import problem as pb

N_HEAD = 5  # P0, Q0, lam, c_p, ell_p


class MPBackend:
    """mpmath numbers on a private context, Taylor integrator."""

    def __init__(self, ctx, integrator):
        self.ctx = ctx
        self.integrator = integrator
        self.num = ctx.mpf
        self.sin, self.cos = ctx.sin, ctx.cos
        self.pi = ctx.pi
        self.half_pi = ctx.pi / 2
        self.zero = ctx.zero
        self.digits = ctx.dps

    def q(self, n, d):
        return self.ctx.mpf(n) / d

    def integrate(self, y0, t0, t1, params, dense=False):
        y, seg, n = self.integrator.integrate(y0, t0, t1, params, dense=dense)
        return y, seg

    def solve(self, J, F):
        ctx = self.ctx
        return list(ctx.lu_solve(ctx.matrix(J), ctx.matrix(F)))

    def fd_step(self, x):
        return self.ctx.mpf(10) ** (-(self.ctx.dps // 2)) * max(1, abs(x))

    def norm(self, v):
        return max(abs(t) for t in v) if len(v) else self.zero

    @staticmethod
    def residual_scale(x):
        """1: the guard digits absorb the unknowns' magnitude, and the solver's
        residual checks are absolute."""
        return 1

    def cond(self, J):
        ctx = self.ctx
        try:
            return float(ctx.mnorm(ctx.matrix(J), 1) * ctx.mnorm(ctx.inverse(ctx.matrix(J)), 1))
        except ZeroDivisionError:
            return math.inf


def _sensitivity_start(m):
    """(m, 9, 7) initial sensitivities: unit vectors of the dynamic components, zero
    for the parameters."""
    S0 = np.zeros((m, pb.N_STATE, len(gen.JACOBIAN_VARIABLES)))
    for j, i in enumerate(pb.DYNAMIC):
        S0[:, i, j] = 1.0
    return S0


class FloatBackend:
    """Double precision on the generated right-hand side.

    ``method``: "DOP853" (default) the compiled Dormand-Prince 8(5,3) of
    ``numerics.dop853`` (dense output from scipy's); "scipy-DOP853" and "Radau"
    scipy's solvers stepped from Python (the benchmark's peers).
    """

    digits = 15
    METHODS = ("DOP853", "scipy-DOP853", "Radau")

    def __init__(self, rtol=1e-12, atol=1e-13, method="DOP853"):
        if method not in self.METHODS:
            raise ValueError(f"method: expected one of {self.METHODS}, got {method!r}")
        self.rtol, self.atol, self.method = rtol, atol, method
        self.num = float
        self.sin, self.cos = math.sin, math.cos
        self.pi = math.pi
        self.half_pi = math.pi / 2
        self.zero = 0.0

    @staticmethod
    def q(n, d):
        return n / d

    # A trial state far from the solution can make DOP853 creep with ever
    # smaller steps long before anything overflows; past this many steps the
    # trial integration counts as failed (a converged segment takes < 2000).
    MAX_STEPS = 20000

    def integrate(self, y0, t0, t1, params, dense=False):
        if self.method == "DOP853" and not dense:
            return list(self._compiled(y0, t0, t1, params, False)), None
        sin, cos = math.sin, math.cos

        def f(t, y):
            return gen.rhs(*y, *params, sin, cos, self.q)

        if t0 == t1:
            return list(y0), None
        y1, sol = self._run(f, t0, t1, np.array([float(v) for v in y0]), dense)
        return list(y1), sol

    def _run(self, f, t0, t1, Y0, dense):
        """Step scipy's solver from t0 to t1; (end state, OdeSolution or None)."""
        # scipy's integrators only for the scipy methods (import numerics stays light)
        from scipy.integrate import DOP853, OdeSolution, Radau

        if t0 == t1:
            return Y0, None
        ts, interps = [float(t0)], []
        # overflow in a trial step is a failed integration (checked below), not a warning
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            cls = Radau if self.method == "Radau" else DOP853
            solver = cls(f, float(t0), Y0, float(t1), rtol=self.rtol, atol=self.atol)
            for _ in range(self.MAX_STEPS):
                msg = solver.step()
                if solver.status == "failed" or not np.all(np.isfinite(solver.y)):
                    raise ArithmeticError(f"scipy integration failed: {msg}")
                if dense:
                    ts.append(solver.t)
                    interps.append(solver.dense_output())
                if solver.status == "finished":
                    break
            else:
                raise ArithmeticError(f"integration took more than {self.MAX_STEPS} steps")
        return solver.y, (OdeSolution(ts, interps) if dense else None)

    def integrate_variational(self, y0, t0, t1, params):
        """End state and its first-order sensitivities, in one DOP853 pass.

        Integrates y' = f(y) together with the variational equations
        S' = (df/dy) S + df/dparams (``gen.rhs_jacobian``, generated by SymPy),
        S(t0) = [unit vectors of the dynamic components | 0].

        Returns
        -------
        y1 : list of 9 floats
        S1 : ndarray (9, 7)
            d y1 / d (r, Theta, P_Theta, P_R at t0; mu, p, c_s).  z and the
            running integrals never feed back, so d y1 / d y0 over them is the
            identity (not stored).
        """
        sin, cos, q = math.sin, math.cos, self.q
        nv = len(gen.JACOBIAN_VARIABLES)
        dyn = list(pb.DYNAMIC)
        ny = pb.N_STATE

        rows, cols = np.array(gen.JACOBIAN_NONZERO).T

        def f(t, Y):
            y = Y[:ny]
            fy = gen.rhs(*y, *params, sin, cos, q)
            Jf = np.zeros((ny, nv))
            Jf[rows, cols] = gen.rhs_jacobian(*y, *params, sin, cos, q)
            S = Y[ny:].reshape(ny, nv)
            dS = Jf[:, :4] @ S[dyn, :]
            dS[:, 4:] += Jf[:, 4:]
            return np.concatenate((fy, dS.ravel()))

        Y0 = np.concatenate((np.array([float(v) for v in y0]), _sensitivity_start(1)[0].ravel()))
        if self.method == "DOP853":
            Y1 = self._compiled(Y0, t0, t1, params, True)
        else:
            Y1 = self._run(f, t0, t1, Y0, False)[0]
        return list(Y1[:ny]), Y1[ny:].reshape(ny, nv)

    def integrate_interior(self, y0s, t0s, t1s, params, variational=False):
        """All interior segments in one compiled call (the DOP853 method only).

        Returns (ends (m, 9), S (m, 9, 7) or None); raises ArithmeticError if any
        segment failed.
        """
        from . import dop853  # numba is imported on first use (import numerics stays light)

        ny, nv = pb.N_STATE, len(gen.JACOBIAN_VARIABLES)
        Y0 = np.asarray(y0s, dtype=float)
        if variational:
            S0 = _sensitivity_start(Y0.shape[0])
            Y0 = np.concatenate((Y0, S0.reshape(Y0.shape[0], -1)), axis=1)
        Y1, status = dop853.run_many(Y0, t0s, t1s, params, self.rtol, self.atol,
                                     self.MAX_STEPS, variational)
        bad = np.flatnonzero(status != dop853.OK)
        if bad.size:
            raise ArithmeticError("DOP853 integration failed: "
                                  f"{dop853.STATUS[int(status[bad[0]])]}")
        if not variational:
            return Y1, None
        return Y1[:, :ny], Y1[:, ny:].reshape(-1, ny, nv)

    def _compiled(self, Y0, t0, t1, params, variational):
        """The compiled DOP853 (``numerics.dop853``): same method, no interpreter in
        the loop."""
        from . import dop853  # numba is imported (and the kernel loaded) on first use

        y1, status, _steps = dop853.run(Y0, t0, t1, params, self.rtol, self.atol,
                                        self.MAX_STEPS, variational)
        if status != dop853.OK:
            raise ArithmeticError(f"DOP853 integration failed: {dop853.STATUS[status]}")
        return y1

    def solve(self, J, F):
        return list(linear.solve(J, np.array(F, dtype=float)))

    def fd_step(self, x):
        return 2e-6 * max(1.0, abs(x))

    def norm(self, v):
        return max(abs(t) for t in v) if len(v) else 0.0

    @staticmethod
    def residual_scale(x):
        """The largest head unknown, at least 1: the residual of an exact solution is
        that times the rounding error (at the disc limit mu ~ 1/rho_D^2)."""
        return max(1.0, max(abs(float(v)) for v in x[:N_HEAD]))

    def cond(self, J):
        return float(np.linalg.cond(linear.dense(J)))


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

    # -- segments -----------------------------------------------------------------
    def _par(self, x):
        return self.params(x[2], self.b.zero)

    def seg_equator(self, x, dense=False):
        b = self.b
        y0 = pb.equator_state(b.num, self.r0, x[0], x[1], b.half_pi)
        return b.integrate(y0, b.zero, b.num(self.layout.nodes[0]), self._par(x), dense)

    def seg_interior(self, x, j, dense=False):
        """Segment from node j+1 to node j+2 (j = 0 .. n_interior-1)."""
        b = self.b
        k = N_HEAD + 4 * j
        z = b.zero
        y0 = [x[k], z, x[k + 1], x[k + 2], x[k + 3], z, z, z, z]
        lay = self.layout.nodes
        return b.integrate(y0, b.num(lay[j]), b.num(lay[j + 1]), self._par(x), dense)

    def seg_pole(self, x, dense=False):
        b = self.b
        coefs = pb.pole_coefficients(x[3], self._par(x), b.q)
        s0 = b.num(self.layout.s0)
        y0 = pb.pole_state(coefs, s0, b.pi)
        return b.integrate(y0, x[4] - s0, b.num(self.layout.nodes[-1]), self._par(x), dense)

    def segment_keys(self):
        return ["eq"] + [("in", j) for j in range(self.layout.n_interior)] + ["pole"]

    def run_segment(self, key, x, dense=False):
        if key == "eq":
            return self.seg_equator(x, dense)
        if key == "pole":
            return self.seg_pole(x, dense)
        return self.seg_interior(x, key[1], dense)

    def depends(self, i):
        """Segments that unknown i enters."""
        if i in (0, 1):
            return ["eq"]
        if i == 2:
            return self.segment_keys()
        if i in (3, 4):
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
        if self._batched():
            ends = {"eq": self.seg_equator(x)[0]}
            E, _S = self._interior_batch(x, False)
            ends.update({("in", j): list(E[j]) for j in range(len(E))})
            ends["pole"] = self.seg_pole(x)[0]
        else:
            ends = {k: self.run_segment(k, x)[0] for k in self.segment_keys()}
        res, totals = self.assemble(x, ends)
        return Evaluation(res, ends, totals)

    def _batched(self) -> bool:
        """Interior segments in one compiled call (double precision, several nodes)."""
        return self.layout.n_interior > 1 and getattr(self.b, "method", None) == "DOP853"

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
        if hasattr(self.b, "integrate_variational"):
            return self.linearise(x)[1]
        return _fd_jacobian(self, x, base)

    # -- the exact (variational) Jacobian ---------------------------------------------
    def segment_sensitivities(self, x):
        """Per segment: (end state, {column: d end / d column}) in one variational pass.

        Columns are unknown indices, or "r0" and "cs" (the parameters a chart or a
        fixed-unknown system moves).  Each value is a 9-vector (ndarray).
        """
        b = self.b
        par = self._par(x)
        i_lam = 4 if self.constraint == "area" else 5  # mu or p in JACOBIAN_VARIABLES
        ny = pb.N_STATE
        out = {}
        keys = self.segment_keys()
        if self._batched():
            E, S = self._interior_batch(x, True)
            out["interior"] = (E, S, i_lam)
            keys = ["eq", "pole"]
        for key in keys:
            if key == "pole":
                out[key] = self._pole_sensitivities(x, par, i_lam)
                continue
            if key == "eq":
                y0 = pb.equator_state(b.num, self.r0, x[0], x[1], b.half_pi)
                t0, t1 = b.zero, b.num(self.layout.nodes[0])
                y1, S = b.integrate_variational(y0, t0, t1, par)
                cols = {0: S[:, 2], 1: S[:, 3], "r0": S[:, 0]}
            else:
                j = key[1]
                k = N_HEAD + 4 * j
                z = b.zero
                y0 = [x[k], z, x[k + 1], x[k + 2], x[k + 3], z, z, z, z]
                lay = self.layout.nodes
                y1, S = b.integrate_variational(y0, b.num(lay[j]), b.num(lay[j + 1]), par)
                cols = {k + m: S[:, m] for m in range(4)}
            cols[2] = S[:, i_lam].copy()
            cols["cs"] = S[:, 6].copy()
            out[key] = (y1, cols)
        assert all(len(out[k][0]) == ny for k in ("eq", "pole"))
        return out

    def _pole_sensitivities(self, x, par, i_lam):
        """The pole segment: its start (the series at ell_p - s0) moves with c_p, the
        multiplier and c_s (derivatives of the series by a complex step: the
        coefficients are polynomials, so the step is exact to rounding), its start
        point with ell_p."""
        b = self.b
        s0 = b.num(self.layout.s0)
        t0, t1 = x[4] - s0, b.num(self.layout.nodes[-1])
        y0 = pb.pole_state(pb.pole_coefficients(x[3], par, b.q), s0, b.pi)
        y1, S = b.integrate_variational(y0, t0, t1, par)
        dyn = list(pb.DYNAMIC)

        def phi(v):  # d y1 / d y0 applied to v (identity on z and the integrals)
            out = np.array(v, dtype=float)
            out[dyn] = 0.0
            return out + S[:, :4] @ np.asarray(v, dtype=float)[dyn]

        def dstart(wrt):  # d(start state)/d(c_p, mu, p, c_s)[wrt]
            coefs = pb.pole_coefficient_derivatives(x[3], par, wrt)
            return np.array(pb.pole_state(coefs, float(s0), 0.0), dtype=float)

        d_cp, d_lam, d_cs = dstart(0), dstart(1 if self.constraint == "area" else 2), dstart(3)
        f0 = np.array(gen.rhs(*y0, *par, math.sin, math.cos, b.q), dtype=float)
        cols = {3: phi(d_cp), 2: phi(d_lam) + S[:, i_lam], "cs": phi(d_cs) + S[:, 6],
                4: -phi(f0)}
        return y1, cols

    def linearise(self, x, extra=()):
        """(Evaluation, J, {name: dF/dname}) at x from one variational pass.

        ``extra`` names parameter columns wanted besides J ("r0", "cs").  J is a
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
        J = linear.from_triplets(rows[main], cols[main], vals[main], (n, n))
        out = {}
        for name in names:
            col = np.zeros(n)
            sel = cols == index[name]
            np.add.at(col, rows[sel], vals[sel])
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
        for name, c in ((2, i_lam), ("cs", 6)):
            col = index.get(name, name) if name == 2 else index.get(name)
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


@dataclass
class NewtonOutcome:
    x: list
    evaluation: Evaluation | None
    converged: bool
    iterations: int
    status: str
    step_norm: object
    jacobian: list | None = None


# Above this many unknowns a working-precision Jacobian is factored in double
# precision (an O(n^3) LU in mpmath would dominate); the residual stays at wp,
# so this is iterative refinement gaining ~(16 - log10 cond) digits a step.
DENSE_WP_LIMIT = 40


def _size(J) -> int:
    return J.shape[0] if hasattr(J, "shape") else len(J)


def _double_lu(J):
    """LU in double of a Jacobian at any precision (dense list of rows, ndarray or
    sparse)."""
    if linear.issparse(J) or isinstance(J, np.ndarray):
        return linear.Factor(J)
    return linear.Factor(np.array([[float(v) for v in row] for row in J]))


def newton(system: ShootingSystem, x0, tol_digits: float, J0=None,
                 max_iter: int = 40) -> NewtonOutcome:
    """Newton with Jacobian reuse.

    Starts from ``J0`` (the double-precision Jacobian, factored once in
    double precision: each step then costs one residual at working precision)
    and switches to a working-precision Jacobian whenever a step gains fewer
    than two digits; falls back to a damped step if the residual grows.
    """
    b = system.b
    tol = b.num(10) ** (-tol_digits)
    x = [b.num(v) for v in x0]
    try:
        ev = system.evaluate(x)
    except (ArithmeticError, ValueError, OverflowError):
        return NewtonOutcome(x, None, False, 0, "integration_failed", None)
    fnorm = b.norm(ev.residual)
    # A double-precision Jacobian is used in double precision (mixed-precision
    # iterative refinement: residual at wp, correction from an LU in double);
    # a working-precision Jacobian is used at wp.
    lu = None
    if J0 is not None:
        lu = _double_lu(J0)
        J = J0
        fresh = False
    else:
        J = system.jacobian(x, ev)
        lu = _double_lu(J) if _size(J) > DENSE_WP_LIMIT else None
        fresh = True
    step = None
    for it in range(1, max_iter + 1):
        try:
            if lu is not None:
                rhs = np.array([float(-f) for f in ev.residual])
                dx = [b.num(float(v)) for v in lu.solve(rhs)]
            else:
                dx = b.solve(J, [-f for f in ev.residual])
        except (ArithmeticError, ValueError, ZeroDivisionError):
            return NewtonOutcome(x, ev, False, it, "singular_jacobian", step, J)
        # the Newton step estimates the error of x: below tol, x is the answer and
        # its evaluation is in hand (no further residual needed)
        size = b.norm([d / max(1, abs(xi)) for d, xi in zip(dx, x)])
        if size <= tol and fnorm <= tol * b.residual_scale(x):
            return NewtonOutcome(x, ev, True, it, "converged", size, J)
        t = b.num(1)
        accepted = False
        for _ in range(12):
            xt = [xi + t * di for xi, di in zip(x, dx)]
            try:
                evt = system.evaluate(xt)
                ft = b.norm(evt.residual)
            except (ArithmeticError, ValueError, OverflowError):
                ft = None
            if ft is not None and (ft < fnorm or ft <= tol):
                accepted = True
                break
            if not fresh:
                break  # a stale Jacobian: refresh it before damping
            t = t / 2
        if not accepted:
            if fresh:
                return NewtonOutcome(x, ev, False, it, "line_search_failed", step, J)
            J = system.jacobian(x, ev)
            lu = _double_lu(J) if _size(J) > DENSE_WP_LIMIT else None
            fresh = True
            continue
        step = b.norm([t * d / max(1, abs(xi)) for d, xi in zip(dx, x)])
        gain = ft / fnorm if fnorm > 0 else 0
        x, ev, fnorm = xt, evt, ft
        if step <= tol and fnorm <= tol * 1000 * b.residual_scale(x):
            return NewtonOutcome(x, ev, True, it, "converged", step, J)
        # refresh the Jacobian when the chord gains too slowly: fewer than two
        # digits a step, or more than five steps still to go at this rate
        to_go = (math.log10(float(fnorm / tol)) / -math.log10(float(gain))
                 if 0 < gain < 1 and fnorm > tol else 0.0)
        # (a working-precision Jacobian of more than DENSE_WP_LIMIT unknowns would be
        # factored in double, no better than the exact double J0: the chord goes on)
        refresh_pays = system.n <= DENSE_WP_LIMIT or hasattr(b, "integrate_variational")
        if (gain > 1e-2 or to_go > 5) and not fresh and refresh_pays:
            J = system.jacobian(x, ev)
            lu = _double_lu(J) if _size(J) > DENSE_WP_LIMIT else None
            fresh = True
        else:
            fresh = False
    return NewtonOutcome(x, ev, False, max_iter, "max_iterations", step, J)


# Digits a chord step with the double-precision Jacobian is assumed to gain before
# one has been measured (the exact Jacobian is good to ~1e-13; cond ~1e2 is common).
CHORD_GAIN_DIGITS = 10.0
# Digits the residual of a rung is computed beyond the digits the step should reach.
RUNG_GUARD_DIGITS = 6


def newton_ladder(make_system, x0, tol_digits: float, wp: int, J0, *,
                  start_digits: float = 12.0, max_iter: int = 40,
                  progress=None) -> NewtonOutcome:
    """Newton climbing in precision: chord steps with the double-precision ``J0``
    whose residuals are computed at only the digits the step can reach, then
    ``newton`` at the working precision ``wp`` for the last digits.

    ``make_system(dps)`` builds the shooting system at ``dps`` digits.  A chord step
    from x with d correct digits reaches about d + g (g measured from successive
    steps), so its residual is computed at d + g + RUNG_GUARD_DIGITS: the early
    rungs cost a fraction of a working-precision pass (the Taylor order and the
    integer sizes both shrink with the digits).  ``progress(text)``, if given, hears of
    each rung.
    """
    say = progress or (lambda text: None)
    x = list(x0)
    digits = start_digits
    gain = CHORD_GAIN_DIGITS
    lu = _double_lu(J0) if J0 is not None else None
    last_size = None
    rungs = 0
    while lu is not None and rungs < max_iter:
        p = int(math.ceil(digits + gain + RUNG_GUARD_DIGITS))
        if digits + gain + 2 >= tol_digits or p >= wp:
            break
        say(f"Newton: chord step with the residual at {p} digits")
        system = make_system(p)
        b = system.b
        xs = [b.num(v) for v in x]
        try:
            ev = system.evaluate(xs)
        except (ArithmeticError, ValueError, OverflowError):
            break
        rhs = np.array([float(-f) for f in ev.residual])
        try:
            dx = lu.solve(rhs)
        except np.linalg.LinAlgError:
            break
        size = float(np.max(np.abs(dx) / np.maximum(1.0, np.abs(np.array(
            [float(v) for v in xs])))))
        if not np.isfinite(size) or size > 1e-4:
            break  # not in the chord's basin: leave it to the full Newton
        if last_size is not None:
            if size >= last_size * 1e-2:
                break  # the chord gains too little here (ill-conditioned)
            gain = -math.log10(size / last_size)
        rungs += 1
        x = [xi + b.num(float(d)) for xi, d in zip(xs, dx)]
        last_size = size
        digits = (-math.log10(size) if size > 0 else digits) + gain
    say(f"Newton: at the working precision, {wp} digits")
    out = newton(make_system(wp), x, tol_digits, J0, max_iter=max_iter)
    out.iterations += rungs
    return out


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
        x, self.base.r0 = self.split(y)
        return self.base.evaluate(x)

    def column(self, y, ev: Evaluation, i: int, h):
        base = self.base
        x, r0 = self.split(y)
        if i != self.k:
            base.r0 = r0
            return base.column(x, ev, i, h)
        base.r0 = r0 + h
        ends = dict(ev.ends)
        ends["eq"] = base.seg_equator(x)[0]
        res = base.assemble(x, ends)[0]
        base.r0 = r0
        return res

    def jacobian(self, y, ev: Evaluation):
        if hasattr(self.b, "integrate_variational"):
            x, self.base.r0 = self.split(y)
            _ev, J, extra = self.base.linearise(x, extra=("r0",))
            return linear.with_column(J, self.k, extra["r0"])
        return _fd_jacobian(self, y, ev)
