"""Chebyshev quadrature on [0, 1] at any mpmath precision, and the Legendre function
P_nu of any degree by its hypergeometric series: the numeric tools of the near-sphere
second order (``asymptotics.predict``).  No SymPy, no numpy: mpmath numbers of one
context (or Python floats).

A smooth f on [0, 1] is sampled at the n Chebyshev points of the first kind (interior
points: the densities there are 0/0 at the pole s = 1 itself), its Chebyshev
coefficients are the discrete cosine transform of the samples, and integrals follow
from the coefficients (Trefethen, *Approximation Theory and Approximation Practice*,
chs. 3 and 19): the error falls like rho^-n for f analytic inside the Bernstein ellipse
of parameter rho.
"""

from __future__ import annotations


class Chebyshev:
    """The n Chebyshev points of the first kind on [0, 1] (``s``, decreasing) and the
    integrals of a function sampled there."""

    def __init__(self, ctx, n: int):
        self.ctx, self.n = ctx, n
        theta = [ctx.pi * (j + ctx.mpf(1) / 2) / n for j in range(n)]
        c1 = [ctx.cos(t) for t in theta]
        self.s = [(1 + x) / 2 for x in c1]
        # cos(k theta_j), k = 0..n, by the three-term recurrence
        table = [[ctx.one] * n, c1]
        for _k in range(2, n + 1):
            table.append([2 * a * b - c for a, b, c in zip(c1, table[-1], table[-2])])
        self._cos = table

    def coefficients(self, f):
        """a_k with f(s) = sum_k a_k T_k(2 s - 1) at the nodes (k < n)."""
        ctx, n = self.ctx, self.n
        a = [2 * ctx.fdot(f, self._cos[k]) / n for k in range(n)]
        a[0] /= 2
        return a

    def integral(self, f):
        """int_0^1 f(s) ds."""
        a = self.coefficients(f)
        return self.ctx.fsum(a[k] / (1 - k * k) for k in range(0, self.n, 2))

    def antiderivative(self, f, anchor: int):
        """F(s) = int_anchor^s f at the nodes (anchor 0 or 1)."""
        ctx, n = self.ctx, self.n
        a = self.coefficients(f) + [ctx.zero, ctx.zero]
        b = [ctx.zero] * (n + 1)
        for k in range(1, n + 1):  # T_k' relations, with dx = 2 ds
            prev = 2 * a[0] if k == 1 else a[k - 1]
            b[k] = (prev - a[k + 1]) / (4 * k)
        at_end = ctx.fsum(b[k] * (1 if anchor == 1 else (-1) ** k) for k in range(1, n + 1))
        return [ctx.fdot(b[1:], [row[j] for row in self._cos[1:]]) - at_end
                for j in range(n)]


def legendre_series(ctx, sigma, x):
    """(P_nu(x), P_nu'(x)) for 0 <= x <= 1, nu (nu + 1) = sigma (real or complex):
    P_nu(x) = 2F1(-nu, nu + 1; 1; t), t = (1 - x)/2 <= 1/2, term by term, with
    (-nu)_k (nu + 1)_k = prod_{j<k} (j (j + 1) - sigma); the terms fall like 2^-k once
    k (k + 1) > |sigma|."""
    t = (1 - x) / 2
    tiny = ctx.mpf(2) ** -(ctx.prec + 10)
    c, k, tk1 = ctx.one, 0, ctx.one  # c_k, and t^(k-1) for the derivative
    value, slope = ctx.one, ctx.zero
    while True:
        c = c * (k * (k + 1) - sigma) / (k + 1) ** 2
        k += 1
        slope -= k * c * tk1 / 2
        tk1 *= t
        value += c * tk1
        if k * (k + 1) > abs(sigma) + 2 and abs(c) * (k + 1) * tk1 < tiny * (1 + abs(value)):
            return value, slope


class NumpyChebyshev:
    """``Chebyshev`` in double precision on numpy arrays (the same points and rules)."""

    def __init__(self, n: int):
        import numpy as np  # only the double path needs numpy

        self.np, self.n = np, n
        theta = np.pi * (np.arange(n) + 0.5) / n
        self.s = (1 + np.cos(theta)) / 2
        self._cos = np.cos(np.outer(np.arange(n + 1), theta))  # cos(k theta_j)

    def coefficients(self, f):
        a = 2 * (self._cos[: self.n] @ f) / self.n
        a[0] /= 2
        return a

    def integral(self, f):
        a = self.coefficients(f)
        k = self.np.arange(0, self.n, 2)
        return float(self.np.sum(a[k] / (1 - k * k)))

    def antiderivative(self, f, anchor: int):
        np, n = self.np, self.n
        a = np.concatenate([self.coefficients(f), [0.0, 0.0]])
        k = np.arange(1, n + 1)
        prev = a[k - 1].copy()
        prev[0] = 2 * a[0]
        b = (prev - a[k + 1]) / (4 * k)
        at_end = np.sum(b) if anchor == 1 else np.sum(b * (-1.0) ** k)
        return b @ self._cos[1:] - at_end


def legendre_series_numpy(sigma: float, x):
    """``legendre_series`` on a numpy array x in [0, 1], in double precision."""
    import numpy as np

    t = (1 - np.asarray(x, dtype=float)) / 2
    c, k = 1.0, 0
    tk1 = np.ones_like(t)
    value, slope = np.ones_like(t), np.zeros_like(t)
    while True:
        c = c * (k * (k + 1) - sigma) / (k + 1) ** 2
        k += 1
        slope -= k * c * tk1 / 2
        tk1 = tk1 * t
        value += c * tk1
        if k * (k + 1) > abs(sigma) + 2 and \
                np.max(np.abs(c) * (k + 1) * tk1) < 1e-18 * (1 + np.max(np.abs(value))):
            return value, slope
