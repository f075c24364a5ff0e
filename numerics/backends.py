"""Number backends of the shooting: what a segment is integrated with.

A backend gives the arithmetic (``num``, ``sin``, ``cos``, ``pi``, ``q(n, d)`` for an
exact rational, ``zero``), ``integrate(y0, t0, t1, params, dense)`` -> (end state,
dense solution or None), the linear algebra Newton needs (``solve``, ``fd_step``,
``norm``, ``residual_scale``, ``cond``) and says what else it can do:

* ``variational``: the exact Jacobian (``integrate_variational``: the end state with
  its first-order sensitivities) is the one ``ShootingSystem.jacobian`` gives;
* ``batched``: ``integrate_interior`` (all interior segments in one compiled call).

Both backends have ``integrate_variational`` (the mp one by the tangent-linear Taylor
recurrences, docs/working_precision_jacobian.md), and the numbers the linearisation is
assembled in: ``vector``, ``zeros``, ``add_at``, ``from_triplets``.  The mp backend is
not ``variational``: its exact Jacobian costs about 13 residual integrations, and its
Newton takes chord steps with a double-precision one unless asked.

``Backend`` is that protocol (as scipy's ``OdeSolver`` base class is for its
integrators); ``MPBackend`` (mpmath on a private context, the Taylor integrator) and
``FloatBackend`` (double precision: the compiled DOP853, or scipy's solvers for the
benchmark's peers) implement it.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from . import _generated_shape as gen
from . import linear
from . import problem as pb
from .support.signals import held_interrupts


class Backend:
    """The protocol every backend implements (see the module docstring)."""

    variational = False
    batched = False
    digits: int

    def q(self, n, d):
        raise NotImplementedError

    def integrate(self, y0, t0, t1, params, dense=False):
        raise NotImplementedError

    def solve(self, J, F):
        raise NotImplementedError

    def fd_step(self, x):
        raise NotImplementedError

    def norm(self, v):
        return max(abs(t) for t in v) if len(v) else self.zero

    def residual_scale(self, x):
        raise NotImplementedError

    def cond(self, J):
        raise NotImplementedError

    def integrate_variational(self, y0, t0, t1, params):
        raise NotImplementedError

    # the numbers of the linearisation
    @staticmethod
    def vector(values):
        return np.array(values, dtype=float)

    @staticmethod
    def zeros(n):
        return np.zeros(n)

    @staticmethod
    def add_at(out, index, values):
        np.add.at(out, index, values)

    @staticmethod
    def from_triplets(rows, cols, vals, shape):
        return linear.from_triplets(rows, cols, vals, shape)


# The directions of the variational pass (``gen.JACOBIAN_VARIABLES``): the dynamic
# components at the segment's start, then the parameters mu, p, c_s.
VARIATIONAL_DIRECTIONS = tuple([("state", i) for i in pb.DYNAMIC] +
                               [("param", k) for k in range(len(gen.PARAM_NAMES))])


class MPBackend(Backend):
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
        # the integrators of the tangent tape and of the neck's tapes, built on first use
        self._tapes = {}

    @property
    def neck_variable(self) -> bool:
        """Whether the equator segment of a small neck may run in the neck's logarithmic
        variable (``integrate``'s ``neck``; ``shooting.ShootingSystem.neck`` decides
        where): on an integrator of the shape tape, not on another integrator behind
        the same interface (the benchmark's mpmath.odefun)."""
        return getattr(self.integrator, "tape", None) is not None

    def q(self, n, d):
        return self.ctx.mpf(n) / d

    def _integrator(self, neck: bool, tangent: bool):
        """The Taylor integrator of the shape tape, in the neck's variable or not, with
        the tangents of ``VARIATIONAL_DIRECTIONS`` or not (same order and step limit)."""
        if not (neck or tangent):
            return self.integrator
        key = (neck, tangent)
        if key not in self._tapes:
            from . import taylor

            tape = taylor.neck_tape(self.integrator.tape) if neck else self.integrator.tape
            if tangent:
                tape = taylor.tangent_tape(tape, VARIATIONAL_DIRECTIONS)
            self._tapes[key] = taylor.TaylorIntegrator(self.ctx, self.integrator.order,
                                                       self.integrator.max_steps, tape)
        return self._tapes[key]

    def _interval(self, y0, t0, t1, neck):
        """(start state, start, end) for the integrator: as given, or, for a neck of
        radius ``neck`` at t0, in the variable u = ln(L / neck) with L = neck + (ell - t0)
        appended to the state (``taylor.neck_tape``)."""
        ctx = self.ctx
        if neck is None:
            return list(y0), t0, t1
        scale0 = ctx.mpf(neck)
        return list(y0) + [scale0], ctx.zero, ctx.log1p((ctx.mpf(t1) - t0) / scale0)

    def integrate(self, y0, t0, t1, params, dense=False, neck=None):
        """End state at t1 and the dense solution (``dense``) or None.  ``neck``: the
        radius of a neck at t0 -- the integration then runs in the neck's logarithmic
        variable (``taylor.neck_tape``), the dense solution still called with ell."""
        Y0, u0, u1 = self._interval(y0, t0, t1, neck)
        y, seg, n = self._integrator(neck is not None, False).integrate(Y0, u0, u1, params,
                                                                         dense=dense)
        if neck is None:
            return y, seg
        if seg is not None:
            from . import taylor

            seg = taylor.NeckSegment(seg, self.ctx.mpf(t0), Y0[-1], len(y0))
        return y[: len(y0)], seg

    def integrate_variational(self, y0, t0, t1, params, neck=None):
        """End state and its sensitivities at the working precision: the state and its
        tangents in the seven directions of ``VARIATIONAL_DIRECTIONS`` integrated
        together (``taylor.tangent_tape``; its steps are chosen for the tangents too, so
        the end state agrees with ``integrate``'s to the working precision, not to the
        last bit).  ``neck`` as for ``integrate`` (the neck's L a constant of the
        sensitivities: it is a change of variable, not a moved start).  Returns (y1: 9
        mpf, S1: (9, 7) object ndarray of mpf), as ``FloatBackend.integrate_variational``."""
        ns = len(y0)
        Y0, u0, u1 = self._interval(y0, t0, t1, neck)
        nt = len(Y0)  # the components per direction (the neck's L too)
        one, zero = self.ctx.one, self.ctx.zero
        for kind, i in VARIATIONAL_DIRECTIONS:
            Y0 += [one if (kind == "state" and k == i) else zero for k in range(nt)]
        Y1, _seg, _n = self._integrator(neck is not None, True).integrate(Y0, u0, u1, params)
        S = np.empty((ns, len(VARIATIONAL_DIRECTIONS)), dtype=object)
        for j in range(len(VARIATIONAL_DIRECTIONS)):
            S[:, j] = Y1[nt * (1 + j): nt * (1 + j) + ns]
        return list(Y1[:ns]), S

    @staticmethod
    def vector(values):
        return np.array(list(values), dtype=object)

    def zeros(self, n):
        return np.array([self.ctx.zero] * n, dtype=object)

    @staticmethod
    def add_at(out, index, values):
        for i, v in zip(index, values):
            out[i] += v

    def from_triplets(self, rows, cols, vals, shape):
        """A dense (object) matrix of mpf, the linear algebra mpmath's; above
        ``linear.SPARSE_MIN`` unknowns a ``linear.ObjectSparse`` (as the float backend
        turns sparse there)."""
        if shape[0] > linear.SPARSE_MIN:
            return linear.ObjectSparse(rows, cols, vals, shape, self.ctx.zero)
        out = np.array([[self.ctx.zero] * shape[1] for _ in range(shape[0])], dtype=object)
        for r, c, v in zip(rows, cols, vals):
            out[r, c] += v
        return out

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


class FloatBackend(Backend):
    """Double precision on the generated right-hand side.

    ``method``: "DOP853" (default) the compiled Dormand-Prince 8(5,3) of
    ``numerics.dop853`` (dense output from scipy's); "scipy-DOP853" and "Radau"
    scipy's solvers stepped from Python (the benchmark's peers).
    """

    digits = 15
    variational = True
    METHODS = ("DOP853", "scipy-DOP853", "Radau")

    def __init__(self, rtol=1e-12, atol=1e-13, method="DOP853"):
        if method not in self.METHODS:
            raise ValueError(f"method: expected one of {self.METHODS}, got {method!r}")
        self.rtol, self.atol, self.method = rtol, atol, method
        # all interior segments in one compiled call: the compiled method only
        self.batched = method == "DOP853"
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
        with held_interrupts():  # numerics.support.signals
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
        return max(1.0, max(abs(float(v)) for v in x[:pb.N_HEAD]))

    def cond(self, J):
        return float(np.linalg.cond(linear.dense(J)))
