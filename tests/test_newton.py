"""The compiled double-precision integrator, the precision ladder and the digit check."""

import mpmath
import numpy as np
import pytest

from numerics import ShootingError, solve, solver
from numerics import backends as bk
from numerics import continuation as co
from numerics import newton as nt
from numerics import shooting as sh


@pytest.mark.parametrize("constraint, cs, r0", [("area", 0.0, 0.5), ("area", 0.5, 1.40),
                                                ("volume", 2.0, 0.3)])
def test_compiled_dop853_agrees_with_scipy(constraint, cs, r0):
    out = co.follow_to(constraint, cs, r0)
    x, layout = out.point.x, out.point.layout
    ours = sh.ShootingSystem(bk.FloatBackend(), constraint, cs, r0, layout).evaluate(x)
    scipy = sh.ShootingSystem(bk.FloatBackend(method="scipy-DOP853"), constraint, cs, r0,
                              layout).evaluate(x)
    for key in ours.ends:
        a, b = np.array(ours.ends[key]), np.array(scipy.ends[key])
        assert np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))) < 1e-10, key
    # and the residual of the converged point is double-precision small in both
    assert max(abs(v) for v in ours.residual) < 1e-10


def test_compiled_dop853_reports_failure():
    """A state that blows up is a failed integration (ArithmeticError), not NaNs."""
    b = bk.FloatBackend()
    y0 = [1e-300, 0, 1.0, 1e3, 1e3, 0, 0, 0, 0]
    with pytest.raises(ArithmeticError):
        b.integrate(y0, 0.0, 5.0, (1e6, 0.0, 0.0))


def test_ladder_agrees_with_a_direct_solve_at_working_precision(monkeypatch):
    laddered = solve("volume", 1, "0.6", dps=60, check_digits=False)

    def direct(make_system, x0, tol_digits, wp, J0, **kw):
        return nt.newton(make_system(wp), x0, tol_digits, J0, max_iter=kw.get("max_iter", 40))

    monkeypatch.setattr(nt, "newton_ladder", direct)
    plain = solve("volume", 1, "0.6", dps=60, check_digits=False)
    tol = mpmath.mpf(10) ** -58
    for k in ("theta_dot0", "theta_ddot0", "p", "ell_p", "energy", "force", "area"):
        x, y = getattr(laddered, k), getattr(plain, k)
        assert abs(x - y) <= tol * max(1, abs(y)), k


def test_a_wrong_check_makes_correct_digits_fail(monkeypatch):
    """The check at dps + 10 is an independent Newton solve that can disagree: given a
    problem that differs in the 20th digit (c_s + 1e-20) it converges elsewhere, and
    the solve reports too few correct digits instead of passing."""
    real = solver.mp_system
    dps = 30

    def spoiled(constraint, cs, r0, x, nodes, wp):
        ctx, system = real(constraint, cs, r0, x, nodes, wp)
        if wp >= dps + solver.guard_digits(constraint, 0.5) + solver.CHECK_EXTRA_DIGITS:
            system.params = type(system.params)(constraint, system.params.cs
                                                + ctx.mpf("1e-20"))
        return ctx, system

    monkeypatch.setattr(solver, "mp_system", spoiled)
    s = solve("area", 0, "0.5", dps=dps, throw=False)
    assert not s.success and s.status == "digits_short"
    assert s.correct_digits < dps - 3
    with pytest.raises(ShootingError):
        solve("area", 0, "0.5", dps=dps)


class _Chain:
    """F_i = x_i + x_{i+1}^2 / 10 - c_i (i < n - 1), F_{n-1} = x_{n-1} - c: 41 unknowns, so
    Newton solves its corrections in double (above DENSE_WP_LIMIT) at any precision."""

    def __init__(self, b, n=41):
        self.b, self.n = b, n
        self.c = [b.num(1) / (i + 3) for i in range(n)]

    def evaluate(self, x):
        n, c = self.n, self.c
        res = [x[i] + x[i + 1] ** 2 / 10 - c[i] for i in range(n - 1)] + [x[-1] - c[-1]]
        return sh.Evaluation(res, {})

    def jacobian(self, x, ev):
        n = self.n
        J = [[self.b.zero] * n for _ in range(n)]
        for i in range(n):
            J[i][i] = self.b.num(1)
            if i + 1 < n:
                J[i][i + 1] = x[i + 1] / 5
        return J


def test_newton_below_the_range_of_doubles():
    """At 420 digits the last residuals (1e-310 .. 1e-410) are scaled by a power of two
    before they become doubles: Newton reaches 410 digits, and its answer satisfies the
    system to 1e-410 (unscaled, they were denormals or 0 past 1e-308 and Newton could
    not get below ~1e-310)."""
    ctx = mpmath.MPContext()
    ctx.dps = 420
    b = bk.MPBackend(ctx, None)
    system = _Chain(b)
    x0 = [float(v) for v in system.c]
    for _ in range(8):  # the double-precision solution and its Jacobian: the chord's start
        J0 = np.array(system.jacobian(x0, None), dtype=float)
        F = np.array([float(f) for f in system.evaluate(x0).residual])
        x0 = list(np.array(x0) - np.linalg.solve(J0, F))
    out = nt.newton(system, x0, 410, J0=J0, max_iter=60)
    assert out.converged, out.status
    assert b.norm(system.evaluate(out.x).residual) < ctx.mpf(10) ** -410
    rhs, scale = nt._double_rhs(b, [ctx.mpf("3e-350"), ctx.mpf("-1e-360")])
    assert abs(-rhs[0] * scale - ctx.mpf("3e-350")) < ctx.mpf("1e-364")  # 52 bits kept


@pytest.mark.parametrize("constraint, cs", [("area", 0.5), ("volume", 1.0)])
def test_relayout_moves_nodes_onto_the_sphere_exactly(constraint, cs):
    """The sphere's node states are known in closed form: after moving the nodes to other
    fractions of ell_p (the compiled batch, and scipy's dense output for a backend without
    one) every new node state is the sphere's at its arclength, to 1e-11."""
    import math

    from numerics import problem as pb
    from numerics import shooting as sh
    from numerics import tracker as tk

    x, layout = tk.sphere_start(constraint, cs, tk.BASE_FRACTIONS)
    u = pb.sphere_unknowns(constraint, cs)
    p = u["lam"] if constraint == "volume" else 0.0
    fractions = (0.13, 0.37, 0.52, 0.81)
    for batched in (True, False):
        b = tk.bk.FloatBackend()
        b.batched = batched
        system = sh.ShootingSystem(b, constraint, cs, 1.0, layout)
        xn, lay = tk.relayout(system, x, fractions)
        assert len(lay.nodes) == len(fractions)
        for j, ell in enumerate(lay.nodes[:-1]):
            want = [math.cos(ell), ell + math.pi / 2, (2 - cs) * math.cos(ell),
                    -0.5 * p * math.cos(ell) * math.sin(ell)]
            got = xn[sh.N_HEAD + 4 * j: sh.N_HEAD + 4 * j + 4]
            assert max(abs(a - w) for a, w in zip(got, want)) < 1e-11, (batched, j, got, want)
