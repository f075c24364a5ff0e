"""Taylor-series integrator by automatic differentiation of the generated tape.

At each step the Taylor coefficients y_0 .. y_N of the solution are computed
exactly (to working precision) by running the tape of elementary operations
order by order (y_{k+1} = f_k / (k+1), with the usual recurrences for
products, quotients and sin/cos).  Order and step follow Jorba & Zou (2005):
N = ceil(-ln(eps)/2) + 1 and h = rho/e^2, rho estimated from the last two
coefficients, so the local error is about eps at every precision.

The integrator is bound to one mpmath context (a private ``MPContext``
whose precision is the caller's), never to the global ``mpmath.mp``.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass

from . import _generated_shape as gen

try:  # GMP integers: the kernel's dot products run 1.6-4x faster than on Python ints
    from gmpy2 import mpz as _fixed_int
except ImportError:  # pragma: no cover - gmpy2 is a dependency; plain ints still work
    _fixed_int = int


@dataclass(frozen=True)
class TaylorSegment:
    """Dense output of one integration: piecewise Taylor polynomials."""

    ctx: object
    starts: tuple  # step start points (mpf)
    steps: tuple  # signed step lengths taken (mpf)
    scales: tuple  # signed scale each step's coefficients refer to (mpf)
    coefs: tuple  # per step: per-component coefficients y_k scale^k, fixed point
    fbits: int

    def __call__(self, t):
        """State at ``t`` (within the integrated interval), as mpf."""
        ctx = self.ctx
        t = ctx.mpf(t)
        j = self._locate(t)
        F = self.fbits
        T = _fixed_int(int(ctx.ldexp((t - self.starts[j]) / self.scales[j], F)))
        return [ctx.ldexp(ctx.mpf(int(_horner_fix(c, T, F))), -F) for c in self.coefs[j]]

    def _locate(self, t):
        """Index of the step containing t (steps run in one direction)."""
        sign = 1 if self.steps[0] > 0 else -1
        lo, hi = 0, len(self.starts) - 1
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if (t - self.starts[mid]) * sign >= 0:
                lo = mid
            else:
                hi = mid - 1
        return lo

    @property
    def n_steps(self) -> int:
        return len(self.steps)


def _horner(c, tau):
    acc = c[-1]
    for x in reversed(c[:-1]):
        acc = acc * tau + x
    return acc


class TaylorIntegrator:
    """High-order Taylor integrator for the shape equations at one precision.

    Parameters
    ----------
    ctx : mpmath context
        A private context (``mpmath.MPContext()``) set to the working precision.
    order : int, optional
        Taylor order; default from the context's precision (Jorba & Zou).
    """

    name = "taylor"

    def __init__(self, ctx, order: int | None = None, max_steps: int = 200000):
        self.ctx = ctx
        eps_ln = ctx.prec * math.log(2.0)
        self.order = order if order is not None else int(math.ceil(eps_ln / 2.0)) + 1
        self.max_steps = max_steps
        nin = len(gen.STATE_NAMES) + len(gen.PARAM_NAMES)
        self._nin = nin
        # Fixed-point fraction bits: the working precision plus guard bits
        # for the partial sums of a Taylor step.
        self.fbits = ctx.prec + 64
        self._const_vals = {k: ctx.mpf(p) / q for k, (p, q) in gen.TAPE_CONSTS}
        with ctx.workprec(self.fbits + 10):
            self._const_fix = {k: _fixed_int(int(ctx.ldexp(ctx.mpf(p) / q, self.fbits)))
                               for k, (p, q) in gen.TAPE_CONSTS}
        # Slots that never change along a step: parameters, constants and
        # every result computed from them only.
        const = set(range(len(gen.STATE_NAMES), nin)) | set(self._const_vals)
        prog = []
        for op in gen.TAPE_OPS:
            kind = op[0]
            if kind == "sincos":
                _, so, co, a = op
                if a in const:
                    const |= {so, co}
                prog.append((kind, so, co, a, a in const))
                continue
            _, out, *args = op
            if all(a in const for a in args):
                const.add(out)
            prog.append((kind, out, *args, *(a in const for a in args)))
        self._prog = prog
        self._const = frozenset(const)

    # -- Taylor coefficients (fixed point) ---------------------------------------
    def _to_fix(self, x):
        return _fixed_int(int(self.ctx.ldexp(x, self.fbits)))

    def _from_fix(self, n):
        return self.ctx.ldexp(self.ctx.mpf(int(n)), -self.fbits)

    def coefficients_fixed(self, y0, params, scale, order):
        """Scaled Taylor coefficients y_k * scale^k of the nine components.

        Every number is an integer holding value * 2^F (F = self.fbits): a
        convolution then costs one exact integer dot product and one shift,
        instead of a rounded mpf operation per term.
        """
        F = self.fbits
        ctx = self.ctx
        N = order
        ns = len(gen.STATE_NAMES)
        slots = [None] * gen.TAPE_SLOTS
        for i in range(ns):
            slots[i] = [y0[i]]
        for j, val in enumerate(params):
            slots[ns + j] = [val]
        for k, val in self._const_fix.items():
            slots[k] = [val]
        Hfix = self._to_fix(scale)
        outs = gen.TAPE_OUTPUTS
        const = self._const
        mul = operator.mul
        for k in range(N):
            for ins in self._prog:
                kind = ins[0]
                if kind == "sincos":
                    _, so, co, a, ca = ins
                    if k == 0:
                        with ctx.workprec(F + 10):
                            x = self._from_fix(slots[a][0])
                            slots[so] = [self._to_fix(ctx.sin(x))]
                            slots[co] = [self._to_fix(ctx.cos(x))]
                    elif not ca:
                        av, sv, cv = slots[a], slots[so], slots[co]
                        ja = [j * av[j] for j in range(1, k + 1)]
                        ss = sum(map(mul, ja, reversed(cv[:k])))
                        cc = sum(map(mul, ja, reversed(sv[:k])))
                        sv.append((ss >> F) // k)
                        cv.append(-((cc >> F) // k))
                    continue
                out = ins[1]
                if k > 0 and out in const:
                    continue
                if kind == "mul":
                    _, _, a, b, ca, cb = ins
                    av, bv = slots[a], slots[b]
                    if k == 0:
                        slots[out] = [(av[0] * bv[0]) >> F]
                    elif ca:
                        slots[out].append((av[0] * bv[k]) >> F)
                    elif cb:
                        slots[out].append((av[k] * bv[0]) >> F)
                    else:
                        slots[out].append(sum(map(mul, av[: k + 1], reversed(bv[: k + 1]))) >> F)
                elif kind == "add" or kind == "sub":
                    _, _, a, b, ca, cb = ins
                    x = 0 if (ca and k) else slots[a][k]
                    y = 0 if (cb and k) else slots[b][k]
                    val = x + y if kind == "add" else x - y
                    if k == 0:
                        slots[out] = [val]
                    else:
                        slots[out].append(val)
                elif kind == "div":
                    _, _, a, b, ca, cb = ins
                    av, bv = slots[a], slots[b]
                    if k == 0:
                        if bv[0] == 0:
                            raise StepLimitError("division by zero (the solution reached r = 0)")
                        slots[out] = [(av[0] << F) // bv[0]]
                    elif cb:
                        slots[out].append((av[k] << F) // bv[0])
                    else:
                        cv = slots[out]
                        acc = 0 if ca else (av[k] << F)
                        acc -= sum(map(mul, bv[1: k + 1], reversed(cv[:k])))
                        cv.append(acc // bv[0])
                elif kind == "neg":
                    _, _, a, ca = ins
                    val = 0 if (ca and k) else -slots[a][k]
                    if k == 0:
                        slots[out] = [val]
                    else:
                        slots[out].append(val)
                else:  # pragma: no cover - the generator emits only these
                    raise ValueError(kind)
            for i in range(ns):
                o = outs[i]
                fk = 0 if (k and o in const) else slots[o][k]
                slots[i].append(((fk * Hfix) >> F) // (k + 1))
        return [slots[i] for i in range(ns)]

    def coefficients(self, y0, params, order=None):
        """Unscaled Taylor coefficients (mpf) of all nine components (for checks)."""
        N = self.order if order is None else order
        y = [self._to_fix(self.ctx.mpf(v)) for v in y0]
        par = [self._to_fix(self.ctx.mpf(v)) for v in params]
        c = self.coefficients_fixed(y, par, 1, N)
        return [[self._from_fix(v) for v in comp] for comp in c]

    # -- stepping ---------------------------------------------------------------
    def _radius(self, coefs, N, scale):
        """Convergence radius estimated from the last two scaled coefficients."""
        F = self.fbits
        rho = math.inf
        for k in (N - 1, N):
            m = max(abs(c[k]) for c in coefs)
            if m > 0:
                # |y_k| scale^k = m 2^-F  ->  (1/|y_k|)^(1/k) = scale (2^F/m)^(1/k)
                log2m = m.bit_length() - F
                rho = min(rho, scale * 2.0 ** (-log2m / k))
        return rho

    def integrate(self, y0, t0, t1, params, dense: bool = False, h0=None, fixed_step=None):
        """Integrate from t0 to t1 (either direction); returns (y1, segment|None, nsteps).

        ``fixed_step`` switches the step control off (for convergence-order
        tests): every step has that length, the last one what remains.
        """
        ctx = self.ctx
        F = self.fbits
        t0, t1 = ctx.mpf(t0), ctx.mpf(t1)
        direction = 1 if t1 >= t0 else -1
        length = float(abs(t1 - t0))
        y = [self._to_fix(ctx.mpf(v)) for v in y0]
        par = [self._to_fix(ctx.mpf(v)) for v in params]
        t = t0
        starts, steps, scales, allc = [], [], [], []
        N = self.order
        fac = math.exp(-2.0)
        nsteps = 0
        # scale: the step the coefficients are scaled to; a step never exceeds it
        scale = h0 if h0 is not None else length
        while (t1 - t) * direction > 0:
            if nsteps >= self.max_steps:
                raise StepLimitError(f"more than {self.max_steps} Taylor steps")
            rem = (t1 - t) * direction
            H = min(scale if fixed_step is None else float(fixed_step), float(rem))
            c = self.coefficients_fixed(y, par, H * direction, N)
            h = min(self._radius(c, N, H) * fac, H) if fixed_step is None else H
            if not h > 0:
                raise StepLimitError("non-finite Taylor step")
            last = h >= float(rem) * (1 - 1e-12)
            # tau = h/H <= 1: the scaled coefficients' round-off is never amplified
            tau = rem / H if last else ctx.mpf(h) / H
            T = self._to_fix(tau)
            ynew = [_horner_fix(ci, T, F) for ci in c]
            if dense:
                starts.append(t)
                scales.append(ctx.mpf(H) * direction)
                steps.append((rem if last else ctx.mpf(h)) * direction)
                allc.append(tuple(c))
            t = t1 if last else t + ctx.mpf(h) * direction
            y = ynew
            nsteps += 1
            if max(abs(v) for v in y).bit_length() > F + 400:
                raise StepLimitError("the solution left the finite range")
            scale = 2.0 * h
        out = [self._from_fix(v) for v in y]
        seg = (TaylorSegment(ctx, tuple(starts), tuple(steps), tuple(scales), tuple(allc), F)
               if dense else None)
        return out, seg, nsteps


def _horner_fix(c, T, F):
    acc = c[-1]
    for x in reversed(c[:-1]):
        acc = ((acc * T) >> F) + x
    return acc


class StepLimitError(ArithmeticError):
    """The integration could not proceed (step limit, overflow, singularity)."""
