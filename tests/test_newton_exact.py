"""Newton with the exact working-precision Jacobian where the chord stalls (issue 29,
part 2): the decision from the chord's measured contraction, the structured solve
(mpmath's LU up to DENSE_WP_LIMIT unknowns, a double factor refined at the working
precision above, ``linear.ObjectSparse`` above SPARSE_MIN), and quadratic convergence.

The stall is made on purpose: with the Jacobian doubled, a chord step is half the
Newton step and the error halves each pass (contraction 1/2, measured by Newton as
the residual's ratio) -- a chord that would need ~100 passes for 30 digits."""

import mpmath
import numpy as np
import pytest

from numerics import backends as bk
from numerics import continuation as co
from numerics import linear
from numerics import newton as nt
from numerics import shooting as sh
from numerics import solver as sv
from numerics import tracker as tk

WP = 40


def _start(interior):
    """(double solution, layout, exact double J0) at fixed area, c_s = 0, r0 = 0.5, on
    ``interior`` + 1 equally spaced nodes (n = 5 + 4 interior unknowns)."""
    pt = co.follow_to("area", 0.0, 0.5).point
    x, layout = pt.x, pt.layout
    fsys = sh.ShootingSystem(bk.FloatBackend(), "area", 0.0, 0.5, layout)
    if interior > 1:
        ell = float(x[sh.pb.X_ELL])
        x, layout = tk.relayout(fsys, x, nodes=tuple(np.linspace(0, 0.75 * ell,
                                                                 interior + 2)[1:]))
        fsys = sh.ShootingSystem(bk.FloatBackend(), "area", 0.0, 0.5, layout)
        x = nt.newton(fsys, x, 12.0).x
    J0 = linear.dense(fsys.jacobian(x, fsys.evaluate(x)))
    return x, layout, J0


def _residual_log(system):
    """Wrap ``system.evaluate`` to record each residual's size."""
    log = []
    evaluate = system.evaluate

    def recorded(y):
        ev = evaluate(y)
        log.append(float(system.b.norm(ev.residual)))
        return ev

    system.evaluate = recorded
    return log


@pytest.mark.parametrize("interior", [12, pytest.param(100, marks=pytest.mark.slow)])  # 16 s
def test_a_stalled_chord_takes_the_exact_jacobian_and_converges_quadratically(interior):
    """Above DENSE_WP_LIMIT (n = 53, a double factor refined at wp) and above SPARSE_MIN
    (n = 405, ObjectSparse): contraction 1/2 would need > EXACT_JACOBIAN_COST passes, so
    after one measured chord step Newton takes one exact Jacobian; from there the
    residual falls quadratically (the exponent at least doubles minus the conditioning)
    and the answer is the one the good chord finds."""
    x, layout, J0 = _start(interior)
    _ctx, system = sv.mp_system("area", "0", "0.5", x, layout.nodes, WP)
    good = nt.newton(system, x, 32, J0)
    assert good.converged and good.exact_jacobians == 0
    log = _residual_log(system)
    out = nt.newton(system, x, 32, 2 * J0)
    assert system.n == 5 + 4 * interior
    assert out.converged and out.exact_jacobians == 1
    # the chord's one step halved the residual (the measured contraction) ...
    assert 0.4 < log[1] / log[0] < 0.6
    # ... the exact step then squared it (1e-13 -> < 1e-24), and Newton was done in two more
    assert log[2] < 1e3 * log[1] ** 2 and len(log) <= 4
    assert max(abs(a - b) for a, b in zip(out.x, good.x)) < 1e-33


def test_where_differences_stall_too_the_exact_jacobian_follows():
    """Up to DENSE_WP_LIMIT unknowns the first refresh is by differences (n columns); if
    the chord with it still stalls (here: differences doubled), the exact Jacobian."""
    x, layout, J0 = _start(1)
    _ctx, system = sv.mp_system("area", "0", "0.5", x, layout.nodes, WP)
    good = nt.newton(system, x, 32, J0)
    fd = system.jacobian
    system.jacobian = lambda y, ev: [[2 * v for v in row] for row in fd(y, ev)]
    out = nt.newton(system, x, 32, 2 * J0)
    assert out.converged and out.exact_jacobians == 1
    assert max(abs(a - b) for a, b in zip(out.x, good.x)) < 1e-33


def test_exact_solve_refines_an_ill_conditioned_system_to_the_working_precision():
    """The double factor's refinement at wp against mpmath's LU, cond ~1e10 at 50 digits:
    each correction gains ~6 digits, the answer agrees to the working precision."""
    ctx = mpmath.MPContext()
    ctx.dps = 50
    b = bk.MPBackend(ctx, None)
    rng = np.random.default_rng(3)
    n = nt.DENSE_WP_LIMIT + 5
    U, _ = np.linalg.qr(rng.standard_normal((n, n)))
    V, _ = np.linalg.qr(rng.standard_normal((n, n)))
    A = (U * np.logspace(0, -10, n)) @ V.T
    J = np.array([[ctx.mpf(v) + ctx.mpf(10) ** -30 * k for k, v in enumerate(row)]
                  for row in A], dtype=object)  # not a matrix of doubles
    rhs = [ctx.mpf(1) / (k + 3) for k in range(n)]
    solver = nt._ExactSolve(b, J)
    got = solver.solve(rhs, ctx.mpf(10) ** -48)
    want = ctx.lu_solve(ctx.matrix(J.tolist()), ctx.matrix(rhs))
    scale = max(abs(w) for w in want)
    assert max(abs(g - w) for g, w in zip(got, want)) / scale < ctx.mpf(10) ** -38
    assert 3 <= solver.inner_steps <= 12


def test_object_sparse_sums_duplicates_and_multiplies_at_the_working_precision():
    ctx = mpmath.MPContext()
    ctx.dps = 40
    third = ctx.mpf(1) / 3
    M = linear.ObjectSparse([0, 0, 1, 2, 0], [0, 2, 1, 0, 0], [third, 2, 5, 7, third],
                            (3, 3), ctx.zero)
    v = [ctx.mpf(1), ctx.mpf(10) ** -35, ctx.mpf(2)]
    got = M.dot(v)
    assert got[0] == 2 * third + 4 and got[1] == 5 * v[1] and got[2] == 7
    assert np.allclose(M.to_double().toarray(), [[2 / 3, 0, 2], [0, 5, 0], [7, 0, 0]])


def test_fixed_unknown_exact_jacobian_matches_its_differences():
    """FixedUnknownSystem.exact_jacobian (slot k the derivative in r0) against its own
    forward differences at wp 40 (half the digits: agreement to ~1e-15)."""
    x, layout, _J0 = _start(1)
    _ctx, base = sv.mp_system("area", "0", "0.5", x, layout.nodes, WP)
    fixed = sh.FixedUnknownSystem(base, 0, base.b.num(x[0]))
    y = list(base.b.num(v) for v in x)
    y[0] = base.r0
    exact = fixed.exact_jacobian(y)
    fd = fixed.jacobian(y, fixed.evaluate(y))
    scale = max(abs(v) for row in exact for v in row)
    assert max(abs(a - c) for ra, rc in zip(exact, fd) for a, c in zip(ra, rc)) / scale < 1e-14
    assert abs(exact[0][0]) > 0  # the r0 column is there
