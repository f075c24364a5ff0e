"""Compiled DOP853 for the shape equations in double precision (numba).

The double-precision path (continuation, branch tracing, the start of every
working-precision Newton) integrates the same nine equations thousands of
times; stepped from Python (scipy's ``DOP853``) each step costs ~0.2 ms of
interpreter overhead.  Here the generated right-hand side
(``_generated_shape.rhs``) and its generated Jacobian (``rhs_jacobian``, for
the variational equations S' = (df/dy) S + df/dparams) are compiled with
numba, together with a Dormand-Prince 8(5,3) stepper that follows
``scipy.integrate.DOP853`` (its coefficient tables, error norm, step-size
control and initial step: Hairer, Norsett & Wanner, Solving ODEs I, II.4 and
II.10), so results agree with scipy's to the tolerance.

Compiled code is cached on disk (numba ``cache=True``): the first process
compiles (about 10 s), later ones load it.  Dense output stays with scipy
(``backends.FloatBackend`` uses it for profiles and relayouts).
"""

from __future__ import annotations

import math

from .support.signals import held_interrupts

with held_interrupts():  # numba and scipy load their extension modules (support.signals)
    import numpy as np
    from numba import njit
    from scipy.integrate._ivp import dop853_coefficients as _dc

from . import _generated_shape as gen
from . import problem as pb

N_STAGES = _dc.N_STAGES
_A = np.ascontiguousarray(_dc.A[:N_STAGES, :N_STAGES])
_B = np.ascontiguousarray(_dc.B)
_C = np.ascontiguousarray(_dc.C[:N_STAGES])
_E3 = np.ascontiguousarray(_dc.E3)
_E5 = np.ascontiguousarray(_dc.E5)
N_VAR = len(gen.JACOBIAN_VARIABLES)
_NZ = np.array(gen.JACOBIAN_NONZERO, dtype=np.int64)
_DYN = np.array(pb.DYNAMIC, dtype=np.int64)

OK, FAILED, STEP_LIMIT, TOO_SMALL = 0, 1, 2, 3
STATUS = {FAILED: "the solution left the finite range",
          STEP_LIMIT: "integration took more than the step limit",
          TOO_SMALL: "the step size fell below the spacing of doubles"}


@njit(cache=True)
def _sin(x):
    return math.sin(x)


@njit(cache=True)
def _cos(x):
    return math.cos(x)


@njit(cache=True)
def _q(n, d):
    return n / d


_rhs_gen = njit(cache=True)(gen.rhs)
_jac_gen = njit(cache=True)(gen.rhs_jacobian)


@njit(cache=True)
def _fun(Y, mu, p, cs, variational, nz, dyn, out):
    """out = d/d ell of the state (and of S, 9 x N_VAR row-major after it)."""
    f = _rhs_gen(Y[0], Y[1], Y[2], Y[3], Y[4], Y[5], Y[6], Y[7], Y[8], mu, p, cs,
                 _sin, _cos, _q)
    for i in range(9):
        out[i] = f[i]
    if variational:
        jv = _jac_gen(Y[0], Y[1], Y[2], Y[3], Y[4], Y[5], Y[6], Y[7], Y[8], mu, p, cs,
                      _sin, _cos, _q)
        nv = 7
        for k in range(9, 9 + 9 * nv):
            out[k] = 0.0
        for e in range(nz.shape[0]):
            i, j, v = nz[e, 0], nz[e, 1], jv[e]
            base = 9 + nv * i
            if j < 4:  # a dynamic variable: (df/dy) S
                src = 9 + nv * dyn[j]
                for c in range(nv):
                    out[base + c] += v * Y[src + c]
            else:  # a parameter: the forcing df/dparams
                out[base + j] += v


@njit(cache=True)
def _rms(v, scale):
    acc = 0.0
    for i in range(v.shape[0]):
        acc += (v[i] / scale[i]) ** 2
    return math.sqrt(acc / v.shape[0])


@njit(cache=True)
def integrate(y0, t0, t1, mu, p, cs, rtol, atol, max_steps, variational,
              A, B, C, E3, E5, nz, dyn):
    """DOP853 from t0 to t1 (either direction); returns (y1, status, steps)."""
    n = y0.shape[0]
    y = y0.copy()
    if t1 == t0:
        return y, 0, 0
    direction = 1.0 if t1 > t0 else -1.0
    K = np.empty((N_STAGES + 1, n))
    f = np.empty(n)
    _fun(y, mu, p, cs, variational, nz, dyn, f)
    for i in range(n):
        if not (math.isfinite(y[i]) and math.isfinite(f[i])):
            return y, 1, 0  # (a NaN start made the step size NaN: the loop never ended)
    tmp = np.empty(n)
    # initial step (scipy's select_initial_step, error estimator order 7)
    scale = atol + np.abs(y) * rtol
    d0, d1 = _rms(y, scale), _rms(f, scale)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    length = abs(t1 - t0)
    h0 = min(h0, length)
    f1 = np.empty(n)
    for i in range(n):
        tmp[i] = y[i] + h0 * direction * f[i]
    _fun(tmp, mu, p, cs, variational, nz, dyn, f1)
    d2 = _rms(f1 - f, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    h_abs = min(100 * h0, h1, length)
    t = t0
    y_new = np.empty(n)
    f_new = np.empty(n)
    steps = 0
    while direction * (t1 - t) > 0:
        if steps >= max_steps:
            return y, 2, steps
        min_step = 10 * abs(np.nextafter(t, direction * np.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
        rejected = False
        while True:
            if not h_abs >= min_step:  # a NaN step size ends here too
                return y, 3, steps
            h = h_abs * direction
            t_new = t + h
            if direction * (t_new - t1) > 0:
                t_new = t1
            h = t_new - t
            h_abs = abs(h)
            # one Runge-Kutta step (scipy's rk_step)
            for i in range(n):
                K[0, i] = f[i]
            for s in range(1, N_STAGES):
                for i in range(n):
                    acc = 0.0
                    for m in range(s):
                        acc += K[m, i] * A[s, m]
                    tmp[i] = y[i] + acc * h
                _fun(tmp, mu, p, cs, variational, nz, dyn, K[s])
            for i in range(n):
                acc = 0.0
                for m in range(N_STAGES):
                    acc += K[m, i] * B[m]
                y_new[i] = y[i] + h * acc
            _fun(y_new, mu, p, cs, variational, nz, dyn, f_new)
            for i in range(n):
                K[N_STAGES, i] = f_new[i]
            finite = True
            for i in range(n):
                if not math.isfinite(y_new[i]):
                    finite = False
            if not finite:
                error_norm = math.inf
            else:
                # scipy's DOP853._estimate_error_norm
                e5n, e3n = 0.0, 0.0
                for i in range(n):
                    sc = atol + max(abs(y[i]), abs(y_new[i])) * rtol
                    a5, a3 = 0.0, 0.0
                    for m in range(N_STAGES + 1):
                        a5 += K[m, i] * E5[m]
                        a3 += K[m, i] * E3[m]
                    e5n += (a5 / sc) ** 2
                    e3n += (a3 / sc) ** 2
                if e5n == 0 and e3n == 0:
                    error_norm = 0.0
                else:
                    error_norm = h_abs * e5n / math.sqrt((e5n + 0.01 * e3n) * n)
            if error_norm < 1:
                if error_norm == 0:
                    factor = 10.0
                else:
                    factor = min(10.0, 0.9 * error_norm ** (-1.0 / 8.0))
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            if not math.isfinite(error_norm):
                h_abs *= 0.2
            else:
                h_abs *= max(0.2, 0.9 * error_norm ** (-1.0 / 8.0))
            rejected = True
        t = t_new
        for i in range(n):
            y[i] = y_new[i]
            f[i] = f_new[i]
        steps += 1
    for i in range(n):
        if not math.isfinite(y[i]):
            return y, 1, steps
    return y, 0, steps


_LOADED = set()  # the kernels called once in this process (their machine code loaded)


class _CtrlC:
    """Ctrl-C that lands in numba's dispatcher (while it unpickles a cached kernel's
    constants) comes out as ``SystemError`` caused by ``KeyboardInterrupt``: give it back
    as the ``KeyboardInterrupt`` it is, so that every caller's Ctrl-C handling applies.
    And while a kernel is loaded (its first call in a process: compiled, or read from
    numba's cache) Ctrl-C is held (``support.signals.held_interrupts``) and raised when
    the call returns: landing in llvmlite's object-cache callback, the KeyboardInterrupt
    was printed as "Exception ignored" and lost -- the solve ran on to its end (1 run
    in 50, Ctrl-C at 0.9 s)."""

    def __init__(self, kernel):
        self.kernel = kernel
        self.hold = held_interrupts() if kernel not in _LOADED else None

    def __enter__(self):
        if self.hold is not None:
            self.hold.__enter__()
        return self

    def __exit__(self, kind, exc, tb):
        if kind is None:
            _LOADED.add(self.kernel)
        if kind is SystemError and (isinstance(exc.__cause__, KeyboardInterrupt)
                                    or isinstance(exc.__context__, KeyboardInterrupt)):
            if self.hold is not None:
                self.hold.__exit__(None, None, None)  # restores; raises if one was held
            raise KeyboardInterrupt from None
        if self.hold is not None:
            self.hold.__exit__(kind, exc, tb)
        return False


def run(y0, t0, t1, params, rtol, atol, max_steps, variational=False):
    """(y1 ndarray, status, steps); y0 of length 9, or 9 + 9 * N_VAR with S."""
    mu, p, cs = (float(v) for v in params)
    with _CtrlC("integrate"):
        return integrate(np.asarray(y0, dtype=np.float64), float(t0), float(t1), mu, p, cs,
                         float(rtol), float(atol), int(max_steps), bool(variational),
                         _A, _B, _C, _E3, _E5, _NZ, _DYN)


@njit(cache=True)
def integrate_many(Y0, t0, t1, mu, p, cs, rtol, atol, max_steps, variational,
                   A, B, C, E3, E5, nz, dyn):
    """``integrate`` for each row of Y0 over [t0[i], t1[i]]: (Y1, statuses)."""
    m = Y0.shape[0]
    out = np.empty_like(Y0)
    status = np.zeros(m, dtype=np.int64)
    for i in range(m):
        y, st, _steps = integrate(Y0[i], t0[i], t1[i], mu, p, cs, rtol, atol, max_steps,
                                  variational, A, B, C, E3, E5, nz, dyn)
        out[i] = y
        status[i] = st
    return out, status


def run_many(Y0, t0, t1, params, rtol, atol, max_steps, variational=False):
    """Many segments in one compiled call (the interior segments of a layout)."""
    mu, p, cs = (float(v) for v in params)
    with _CtrlC("integrate_many"):
        return integrate_many(np.ascontiguousarray(Y0, dtype=np.float64),
                              np.asarray(t0, dtype=np.float64),
                              np.asarray(t1, dtype=np.float64), mu, p, cs, float(rtol),
                              float(atol), int(max_steps), bool(variational),
                              _A, _B, _C, _E3, _E5, _NZ, _DYN)
