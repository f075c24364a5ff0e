"""The peers of the benchmark: the same shooting problem solved by other integrators.

``run_odefun`` (mpmath.odefun in our Newton), ``run_scipy_shooting``
(scipy's DOP853 / Radau, or our compiled DOP853, in double precision),
``run_solve_bvp`` (scipy collocation with the pole series as boundary
condition), ``run_heyoka`` (when the optional package is installed).  Each
starts from the same double-precision continuation point (``start``).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_bvp

from ... import _generated_shape as gen
from ... import backends as bk
from ... import continuation as co
from ... import newton as nt
from ... import problem as pb
from ... import shooting as sh
from ...solver import exact_value, guard_digits, working_context

# Newton tolerance of the double-precision peers: below the continuation start's own
# accuracy (~1e-12), so each peer converges with its own integrator.
PEER_TOL_DIGITS = 13.5


def start_point(constraint, cs, r0):
    """The double-precision continuation point every method starts from."""
    cont = co.follow_to(constraint, cs, float(r0))
    if not cont.success:
        raise RuntimeError(cont.message)
    return cont.point


def _quantities_float(system, x, ev, constraint):
    r0 = system.r0
    cs = system.params.cs
    P0, Q0, lam = x[pb.X_P0], x[pb.X_Q0], x[pb.X_LAM]
    return {"constraint": constraint, "theta_dot0": (P0 - 1) / r0 + cs,
            "theta_ddot0": Q0 / r0, "mu": lam if constraint == "area" else 0.0,
            "p": lam if constraint == "volume" else 0.0, "energy": ev.totals[8],
            "force": -4 * math.pi * Q0}


def run_scipy_shooting(constraint, cs, r0, method, start):
    b = bk.FloatBackend(method=method)
    system = sh.ShootingSystem(b, constraint, float(cs), float(r0), start.layout)
    out = nt.newton(system, start.x, PEER_TOL_DIGITS, max_iter=30)
    if not out.converged:
        raise RuntimeError(f"{method} Newton: {out.status}")
    return _quantities_float(system, out.x, out.evaluation, constraint)


def run_solve_bvp(constraint, cs, r0, start, tol=1e-10):
    """Collocation (scipy.solve_bvp) on [0, l_p - s0]; pole series at the right end."""
    fb = bk.FloatBackend()
    r0f, csf = float(r0), float(cs)
    x0 = start.x
    s0 = 1e-2  # pole offset: the series is accurate to ~1e-2^13 there
    q = fb.q
    par_of = pb.Params(constraint, csf)
    # initial mesh and guess from the continuation point's shooting profile
    system = sh.ShootingSystem(fb, constraint, csf, r0f, start.layout)
    L0 = x0[4] - s0
    tau = np.linspace(0, 1, 200)
    ends, segs = {}, {}
    for key in system.segment_keys():
        ends[key], segs[key] = system.run_segment(key, x0, dense=True)
    bounds = [0.0, *start.layout.nodes]
    keys = system.segment_keys()

    def state_at(ell):
        for j, key in enumerate(keys[:-1]):
            if bounds[j] <= ell <= bounds[j + 1]:
                return np.array(segs[key](ell))
        return np.array(segs["pole"](min(ell, x0[4] - start.layout.s0)))

    # running integrals from the equator: segment offsets; on the pole segment
    # the dense integrals are relative to its start at l_p - s0
    offsets, acc = [], np.zeros(9)
    for key in keys[:-1]:
        offsets.append(acc.copy())
        acc = acc + np.array(ends[key])
    at_node_K = acc
    pole_at_K = np.array(ends["pole"])
    cols = []
    for t in tau:
        ell = t * L0
        y = state_at(ell)
        out = y.copy()
        if ell <= bounds[-1]:
            j = max(i for i in range(len(bounds) - 1) if bounds[i] <= ell)
            out[[1, 5, 6, 7, 8]] = y[[1, 5, 6, 7, 8]] + offsets[j][[1, 5, 6, 7, 8]]
        else:
            out[[1, 5, 6, 7, 8]] = at_node_K[[1, 5, 6, 7, 8]] + y[[1, 5, 6, 7, 8]] - \
                pole_at_K[[1, 5, 6, 7, 8]]
        cols.append(out)
    Y = np.array(cols).T

    def fun(t, y, p):
        lam, c_p, L = p
        mu, pp, c = par_of(lam, 0.0)
        dy = np.array(gen.rhs(*y, mu, pp, c, np.sin, np.cos, q), dtype=float)
        return dy * L

    def bc(ya, yb, p):
        lam, c_p, L = p
        par = par_of(lam, 0.0)
        coefs = pb.pole_coefficients(c_p, par, q)
        ys = pb.pole_state(coefs, s0, math.pi)
        # totals: integrals from the equator to l_p - s0 plus the pole cap (relative)
        tot = yb[pb.I_A if constraint == "area" else pb.I_V] - ys[
            pb.I_A if constraint == "area" else pb.I_V]
        return np.array([ya[0] - r0f, ya[1], ya[2] - math.pi / 2, ya[5], ya[6], ya[7], ya[8],
                         yb[0] - ys[0], yb[2] - ys[2], yb[3] - ys[3], yb[4] - ys[4],
                         tot - 1.0])

    sol = solve_bvp(fun, bc, tau, Y, p=np.array([x0[2], x0[3], L0]), tol=tol,
                    max_nodes=200000)
    if not sol.success:
        raise RuntimeError(f"solve_bvp: {sol.message}")
    y0 = sol.sol(0.0)
    lam, c_p, L = sol.p
    coefs = pb.pole_coefficients(c_p, par_of(lam, 0.0), q)
    ys = pb.pole_state(coefs, s0, math.pi)
    energy = sol.sol(1.0)[8] - ys[8]
    Q0 = y0[4]
    P0 = y0[3]
    return {"constraint": constraint, "theta_dot0": (P0 - 1) / r0f + csf,
            "theta_ddot0": Q0 / r0f, "mu": lam if constraint == "area" else 0.0,
            "p": lam if constraint == "volume" else 0.0, "energy": energy,
            "force": -4 * math.pi * Q0}


class OdefunIntegrator:
    """mpmath.odefun behind the TaylorIntegrator interface (the plain-mpmath baseline)."""

    def __init__(self, ctx):
        self.ctx = ctx

    def integrate(self, y0, t0, t1, params, dense=False):
        ctx = self.ctx
        q = lambda n, d: ctx.mpf(n) / d  # noqa: E731
        t0, t1 = ctx.mpf(t0), ctx.mpf(t1)
        sgn = 1 if t1 >= t0 else -1

        def f(s, y):  # s runs forward from 0 to |t1 - t0|
            dy = gen.rhs(*y, *params, ctx.sin, ctx.cos, q)
            return [sgn * v for v in dy]

        sol = ctx.odefun(f, 0, list(y0))
        y = sol(abs(t1 - t0))
        return list(y), None, 0


def run_odefun(constraint, cs, r0, dps, start):
    wp = dps + guard_digits(constraint, float(r0))
    ctx = working_context(wp)
    backend = bk.MPBackend(ctx, OdefunIntegrator(ctx))
    csm, r0m = exact_value(ctx, cs), exact_value(ctx, r0)
    par = pb.Params(constraint, csm)(ctx.mpf(start.x[pb.X_LAM]), ctx.zero)
    coefs = pb.pole_coefficients(ctx.mpf(start.x[pb.X_CP]), par, backend.q)
    s0 = pb.pole_offset(coefs, wp + 2, float(start.x[pb.X_ELL]))
    layout = sh.Layout(tuple(start.layout.nodes), s0)
    system = sh.ShootingSystem(backend, constraint, csm, r0m, layout)
    fsys = sh.ShootingSystem(bk.FloatBackend(), constraint, float(cs), float(r0), start.layout)
    J0 = fsys.jacobian(start.x, fsys.evaluate(start.x))
    out = nt.newton(system, start.x, dps + 2, J0, max_iter=40)
    if not out.converged:
        raise RuntimeError(f"odefun Newton: {out.status}")
    x, ev = out.x, out.evaluation
    P0, Q0, lam = x[pb.X_P0], x[pb.X_Q0], x[pb.X_LAM]
    vals = {"theta_dot0": (P0 - 1) / r0m + csm, "theta_ddot0": Q0 / r0m,
            "mu": lam if constraint == "area" else ctx.zero,
            "p": lam if constraint == "volume" else ctx.zero, "energy": ev.totals[pb.I_E],
            "force": -4 * ctx.pi * Q0}
    out_ctx = working_context(dps)  # rounded to the digits asked, as solve() rounds
    return {"constraint": constraint, **{k: out_ctx.mpf(v) for k, v in vals.items()}}


class HeyokaBackend:
    """Double-precision shooting with heyoka's Taylor integrator (optional peer).

    The ODE is built by calling the generated right-hand side on heyoka
    expressions (sin/cos/arithmetic), with mu, p, c_s as runtime parameters,
    so it is the same system the other methods integrate.  Compiled once.
    """

    def __init__(self):
        import heyoka as hy  # optional (not a dependency): imported when used

        self._fb = bk.FloatBackend()
        for name in ("num", "sin", "cos", "pi", "half_pi", "zero", "digits", "q", "solve",
                     "fd_step", "norm", "cond", "residual_scale"):
            setattr(self, name, getattr(self._fb, name))
        xs = hy.make_vars(*gen.STATE_NAMES)
        pars = [hy.par[0], hy.par[1], hy.par[2]]
        rhs = gen.rhs(*xs, *pars, hy.sin, hy.cos, lambda n, d: hy.expression(n / d))
        self._ta = hy.taylor_adaptive(list(zip(xs, rhs)), [0.0] * len(xs), pars=[0.0] * 3)

    def integrate(self, y0, t0, t1, params, dense=False):
        ta = self._ta
        ta.state[:] = [float(v) for v in y0]
        ta.time = float(t0)
        ta.pars[:] = [float(v) for v in params]
        out = ta.propagate_until(float(t1), max_steps=20000)
        if not np.all(np.isfinite(ta.state)) or "success" not in str(out[0]).lower() and \
                "time_limit" not in str(out[0]).lower():
            raise ArithmeticError(f"heyoka integration failed: {out[0]}")
        return list(ta.state), None


def run_heyoka(constraint, cs, r0, start):
    b = HeyokaBackend()
    system = sh.ShootingSystem(b, constraint, float(cs), float(r0), start.layout)
    out = nt.newton(system, start.x, PEER_TOL_DIGITS, max_iter=30)
    if not out.converged:
        raise RuntimeError(f"heyoka Newton: {out.status}")
    return _quantities_float(system, out.x, out.evaluation, constraint)


def heyoka_available() -> bool:
    try:
        import heyoka  # noqa: F401  (optional: is it installed?)
    except ImportError:
        return False
    return True
