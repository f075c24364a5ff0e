"""Public entry point: ``solve`` -- one shape on the primary branch, to the digits asked.

Pipeline: double-precision pseudo-arclength continuation from the sphere
(r0 = 1) to the first passage through r0; Newton at the working precision
wp = dps + guard digits on the same multiple-shooting system (started with
the double-precision Jacobian, refreshed at working precision when it stops
gaining digits fast); a second Newton at higher precision to count the
correct digits; residual checks of everything the result claims.
"""

from __future__ import annotations

import math
import time

import mpmath

from . import _generated_shape as gen
from . import backends as bk
from . import continuation as co
from . import newton as nt
from . import problem as pb
from . import shooting as sh
from .profile import Profile
from .result import MESSAGES, QUANTITY_KEYS, Shape, ShootingError
from .taylor import StepLimitError, TaylorIntegrator

BRANCHES = ("sphere", "max_constriction")
GUARD_DIGITS = 10  # always kept beyond the requested digits
CHECK_EXTRA_DIGITS = 10  # the precision-doubling check runs this much higher


def guard_digits(constraint: str, r0: float) -> int:
    """Guard digits for a case: fixed ones plus what the conditioning eats.

    Near a small neck perturbations grow like powers of ell/r0 from the
    equator outwards; the scaling relation divides by r0.  Both cost about
    log10(1/r0) digits each.
    """
    g = GUARD_DIGITS
    if r0 < 1:
        g += int(math.ceil(2 * math.log10(1 / r0)))
    return g


def working_context(dps: int):
    """A private mpmath context at dps digits (every solve has its own)."""
    ctx = mpmath.MPContext()
    ctx.dps = dps
    return ctx


def exact_value(ctx, value):
    """A user number at the context's precision, with every digit it was given
    (``asymptotics.inputs.exact_real``: decimals, expressions, numpy scalars, Decimal,
    Fraction, mpf); an mpf of another context is rounded to this one."""
    if type(value).__name__ == "mpf" and getattr(value, "context", None) is ctx:
        return +value
    return pb.exact_real("value", value).at(ctx)


def mp_system(constraint, cs, r0, x, nodes, wp):
    """(context, shooting system) at wp digits on the Taylor backend, for unknowns x of a
    double-precision solve on ``nodes`` (the pole offset chosen for wp)."""
    ctx = working_context(wp)
    backend = bk.MPBackend(ctx, TaylorIntegrator(ctx))
    csm, r0m = exact_value(ctx, cs), exact_value(ctx, r0)
    par = pb.Params(constraint, csm)(ctx.mpf(x[pb.X_LAM]), ctx.zero)
    coefs = pb.pole_coefficients(ctx.mpf(x[pb.X_CP]), par, backend.q)
    s0 = pb.pole_offset(coefs, wp + 2, float(x[pb.X_ELL]))
    layout = sh.Layout(tuple(float(v) for v in nodes), s0)
    return ctx, sh.ShootingSystem(backend, constraint, csm, r0m, layout)


def shape_quantities(ctx, system, x, ev):
    """Everything the result reports, from converged unknowns."""
    r0 = system.r0
    cs = system.params.cs
    P0, Q0, lam, c_p, ell_p = x[:5]
    mu, p = (lam, ctx.zero) if system.constraint == "area" else (ctx.zero, lam)
    tot = ev.totals
    a, v, m, h = tot[pb.I_A], tot[pb.I_V], tot[pb.I_M], tot[pb.I_E]
    theta_dot0 = (P0 - 1) / r0 + cs  # Eq. Eq:k0dk0Theta0dTheta0 with kappa_0 = P0/r0
    theta_ddot0 = Q0 / r0  # P_R(0) = r0 ddotTheta_0 (Appendix B)
    force = -4 * ctx.pi * r0 * theta_ddot0  # Eq. def:Fext
    # Eq. eq:phif0, derived by a dilation (asymptotics.limits.scaling_relation; errata table)
    force_scaling = 4 * ctx.pi / r0 * ((cs**2 + 2 * mu) * a - p * v - 2 * cs * m)
    b = system.b
    H0 = pb.equator_hamiltonian(ctx.mpf, r0, P0, Q0, (mu, p, cs), ctx.pi / 2, ctx.sin, ctx.cos,
                                b.q)
    # H along the meridian: at every segment end (H = 0 on every solution)
    H_ends = max(abs(gen.hamiltonian(*y, mu, p, cs, ctx.sin, ctx.cos, b.q)[0])
                 for y in ev.ends.values())
    return {
        "H_nodes": H_ends,
        "theta_dot0": theta_dot0, "theta_ddot0": theta_ddot0, "mu": mu, "p": p,
        "ell_p": ell_p, "area": a, "volume": v, "total_mean_curvature": m, "energy": h,
        "force": force, "force_scaling": force_scaling, "z_pole": tot[pb.I_Z], "c_pole": c_p,
        "H0": H0,
        "constraint_residual": (a if system.constraint == "area" else v) - 1,
        "matching_residual": max(abs(t) for t in ev.residual[:-1]),
    }


_DIGIT_KEYS = ("theta_dot0", "theta_ddot0", "mu", "p", "ell_p", "energy", "force",
               "total_mean_curvature", "z_pole")


def _agreement_digits(q1, q2, cap):
    worst = cap
    for k in _DIGIT_KEYS:
        d = abs(q1[k] - q2[k])
        scale = max(abs(q2[k]), 1)
        digits = cap if d == 0 else float(-mpmath.log10(d / scale))
        worst = min(worst, digits)
    return max(0.0, worst)


def solve(constraint: str = "area", cs=0, r0=0.5, dps: int = 30, *, throw: bool = True,
          check_digits: bool = True, guard: int | None = None, max_iter: int = 40,
          progress=None, branch: str = "sphere") -> Shape:
    """Solve for the mirror-symmetric shape at ring radius ``r0``.

    Parameters
    ----------
    constraint : {"area", "volume"}
        Fixed area (a = 1, p = 0, mu found) or fixed volume (v = 1, mu = 0, p found).
    cs : real
        Reduced spontaneous curvature c_s = R_S C_s.
    r0 : real or str
        Reduced ring radius; a string or float is read as the decimal it spells.
    dps : int
        Decimal digits requested (15 to 1000).  The solve works at dps plus
        guard digits (``guard_digits``); results are rounded to dps.
    throw : bool
        If True (default) a failed solve raises ``ShootingError`` carrying the
        result; if False the failed result is returned (``success`` False).
    check_digits : bool
        Re-solve at ``CHECK_EXTRA_DIGITS`` more digits and report how many
        digits agree (``correct_digits``).  Off, ``correct_digits`` is NaN.
    progress : callable(str), optional
        Told what the solve is doing, one short line at a time (the continuation's r0,
        the Newton rungs, the digit check); the command line prints them on stderr.
    branch : str
        "sphere" (default): the first passage through r0 of the curve through the
        sphere r0 = 1.  "max_constriction": the curve that reaches r0 -> 0, found by
        continuing the sphere's curve at c_s = min(c_s, 2) (no folds there) in c_s at
        fixed r0 (use for r0 < 1 when the sphere's curve folds before r0 -> 0: fixed
        area c_s > 2.7, fixed volume c_s > 2.25).  Any other name is a piece of a
        traced curve -- ``sphere:K``, ``sphere:+K``, ``neck:K``, ``isola:J:K`` -- solved
        from the trace (``numerics.branches.named``; docs/branch_names.md); a name
        with no piece at r0 is an ``InputError`` listing the names that have one.

    Returns
    -------
    Shape

    Raises
    ------
    InputError
        Bad input; the message names the argument.
    ShootingError
        The solve did not converge (only with ``throw=True``).

    Examples
    --------
    >>> from numerics import solve
    >>> s = solve("area", 0, "1", dps=20, check_digits=False)
    >>> print(s.theta_dot0, s.energy)
    1.0 1.0
    """
    constraint, csf, r0f, dps = pb.check_inputs(constraint, cs, r0, dps)
    check_options(max_iter, guard)
    t_start = time.perf_counter()
    g = guard_digits(constraint, r0f) if guard is None else guard
    wp = dps + g
    notes = []

    if branch not in BRANCHES:  # the named pieces: numerics.solve (numerics.entry)
        raise pb.InputError("branch", "'sphere' or 'max_constriction' here (a piece by "
                            "name: numerics.solve)", branch)
    if branch == "max_constriction" and r0f >= 1:
        raise pb.InputError("r0", "r0 < 1 on the maximum-constriction curve", r0)
    say = progress or (lambda text: None)

    def along(value):
        say(f"continuation: {'r0' if branch == 'sphere' else 'r0 or c_s'} = {value:.6g}")

    if branch == "sphere":
        cont = co.follow_to(constraint, csf, r0f, progress=along)
    else:
        cont = co.follow_max_constriction(constraint, csf, r0f, progress=along)
        notes.append("on the curve that reaches r0 -> 0 (continued in c_s at fixed r0 from "
                     f"c_s = {csf if csf <= co.CS_SIMPLE else co.CS_SIMPLE})")
    if not cont.success:
        if branch == "sphere" and cont.folds and r0f < 1:
            cont.message += ("; the curve that reaches r0 -> 0: --branch "
                             "max_constriction; the pieces by name: `ringvesicle branches`")
        return _failed(constraint, cs, r0, dps, wp, "continuation_failed", cont.message,
                       t_start, throw, branch)
    if cont.folds and branch == "sphere":
        notes.append(f"the branch from the sphere turns {cont.folds} time(s) before r0; "
                     "this is its first passage through r0")
    return solve_from_start(constraint, cs, r0, dps, cont.point.x, cont.point.layout,
                            wp=wp, t_start=t_start, throw=throw, check_digits=check_digits,
                            max_iter=max_iter, progress=say, branch=branch, notes=notes,
                            first_passage=True, folds_before=cont.folds)


def check_options(max_iter, guard) -> None:
    """InputError unless max_iter is a positive integer and guard None or in [0, 500]."""
    if isinstance(max_iter, bool) or not isinstance(max_iter, int) or max_iter < 1:
        raise pb.InputError("max_iter", "a positive integer", max_iter)
    if guard is not None and (isinstance(guard, bool) or not isinstance(guard, int) or
                              not 0 <= guard <= 500):
        raise pb.InputError("guard", "an integer in [0, 500]", guard)


def solve_from_start(constraint, cs, r0, dps, xf, layout, *, wp, t_start, throw=True,
                     check_digits=True, max_iter=40, progress=None, branch="sphere",
                     notes=(), first_passage=False, folds_before=0) -> Shape:
    """The working-precision part of ``solve``: Newton at ``wp`` digits from the
    double-precision start ``xf`` on ``layout`` (a converged double-precision solution
    at r0), the residual checks and the digit check.  ``solve`` calls it after its
    continuation; the branches by name (``branches.named``) after a trace.  Inputs
    checked by the caller (``problem.check_inputs``); every digit of the result is the
    working-precision Newton's."""
    csf, r0f = pb.exact_real("cs", cs), pb.exact_real("r0", r0)  # as ``check_inputs``
    notes = list(notes)
    say = progress or (lambda text: None)
    # Double-precision Jacobian at the double-precision solution: Newton's start.
    fsys = sh.ShootingSystem(bk.FloatBackend(), constraint, csf, r0f, layout)
    try:
        J0 = fsys.jacobian(xf, fsys.evaluate(xf))
    except (ArithmeticError, ValueError):
        J0 = None

    ctx, system = mp_system(constraint, cs, r0, xf, layout.nodes, wp)
    systems = {wp: system}

    def system_at(digits):
        if digits not in systems:
            systems[digits] = mp_system(constraint, cs, r0, xf, layout.nodes, digits)[1]
        return systems[digits]

    try:
        say(f"continuation reached r0 with {len(layout.nodes)} interior nodes")
        out = nt.newton_ladder(system_at, xf, dps + 2, wp, J0, max_iter=max_iter,
                               progress=say)
    except StepLimitError as exc:
        return _failed(constraint, cs, r0, dps, wp, "integration_failed", str(exc), t_start,
                       throw, branch)
    if not out.converged:
        return _failed(constraint, cs, r0, dps, wp, out.status, MESSAGES[out.status], t_start,
                       throw, branch)
    q = shape_quantities(ctx, system, out.x, out.evaluation)
    if out.exact_jacobians:
        notes.append(f"the chord stalled: Newton took {out.exact_jacobians} exact "
                     "working-precision Jacobian(s) (tangent-linear Taylor tape)")

    correct = math.nan
    if check_digits:
        correct = _digit_check(constraint, cs, r0, dps, wp, q, out, layout, max_iter, say,
                               notes)

    status, success = "converged", True
    residuals = _residual_checks(ctx, q, dps, wp, r0f)
    failed_checks = [k for k, (val, tol) in residuals.items() if not val <= tol]
    if failed_checks:
        status, success = "residual_check_failed", False
        notes.append("failed checks: " + ", ".join(failed_checks))
    elif check_digits and correct < dps - 3:
        status, success = "digits_short", False
    message = MESSAGES[status]
    if q["z_pole"] < 0:
        notes.append("z_pole < 0: the poles have crossed (past self-contact); the profile "
                     "self-intersects and is not a physical vesicle")
    profile = Profile(ctx, system, out.x, dps, out.evaluation.totals)

    rnd = _rounding(dps)
    res = _shape(
        constraint, cs, r0, dps, wp, t_start, branch,
        **{k: rnd(q[k]) for k in QUANTITY_KEYS},
        residuals={k: float(v) for k, (v, _tol) in residuals.items()},
        correct_digits=correct, status=status, message=message, success=success,
        first_passage=first_passage, folds_before=folds_before, n_nodes=len(layout.nodes),
        unknowns=tuple(out.x), profile=profile, notes=tuple(notes))
    if not success and throw:
        raise ShootingError(res)
    return res


def _digit_check(constraint, cs, r0, dps, wp, q, out, layout, max_iter, say, notes):
    """Correct digits: the agreement of ``q`` with an independent Newton at
    CHECK_EXTRA_DIGITS more digits from the converged unknowns (0 and a note if that
    does not converge)."""
    wp2 = wp + CHECK_EXTRA_DIGITS
    say(f"digit check: an independent Newton at {wp2} digits")
    ctx2, system2 = mp_system(constraint, cs, r0, out.x, layout.nodes, wp2)
    out2 = nt.newton(system2, out.x, dps + 2 + CHECK_EXTRA_DIGITS, out.jacobian,
                     max_iter=max_iter)
    if not out2.converged:
        notes.append("the higher-precision check did not converge")
        return 0.0
    q2 = shape_quantities(ctx2, system2, out2.x, out2.evaluation)
    return _agreement_digits(q, q2, float(dps))


def _rounding(dps):
    """Rounding to the requested digits: a value below the absolute accuracy of an O(1)
    quantity, 10^-dps, is zero at these digits (at r0 = 1 the force is 0, not the 1e-39
    of the working precision)."""
    ctx_out = working_context(dps)
    below = ctx_out.mpf(10) ** -dps

    def rnd(v):
        v = ctx_out.mpf(v)
        return ctx_out.zero if abs(v) < below else v
    return rnd


def _residual_checks(ctx, q, dps, wp, r0):
    """(value, tolerance) of every check a converged result must pass."""
    eps = ctx.mpf(10) ** (-dps)
    fscale = max(1, abs(q["force"]))
    # the scaling relation divides global quantities by r0
    f_tol = eps * fscale * max(1, 1 / exact_value(ctx, r0)) * 10
    return {
        "matching": (abs(q["matching_residual"]), eps),
        "constraint": (abs(q["constraint_residual"]), eps),
        "hamiltonian_equator": (abs(q["H0"]), eps * max(1, abs(q["mu"]), abs(q["p"]))),
        "hamiltonian_nodes": (abs(q["H_nodes"]), eps * max(1, abs(q["mu"]), abs(q["p"])) * 100),
        "force_agreement": (abs(q["force"] - q["force_scaling"]), f_tol),
    }


def _shape(constraint, cs, r0, dps, wp, t_start, branch, **fields) -> Shape:
    """A ``Shape`` with the inputs as given (every digit), its precisions and run time."""
    return Shape(constraint=constraint, cs=pb.exact_real("cs", cs),
                 r0=pb.exact_real("r0", r0), dps=dps, working_dps=wp,
                 seconds=time.perf_counter() - t_start, branch=branch, **fields)


def failed_shape(constraint, cs, r0, dps, status, message, branch="sphere") -> Shape:
    """A failed ``Shape`` (NaN quantities, ``success`` False) with this status and
    message: for a caller that stops before a solve (a sweep point off a named piece)."""
    return _failed(constraint, cs, r0, dps, dps, status, message, time.perf_counter(),
                   False, branch)


def _failed(constraint, cs, r0, dps, wp, status, message, t_start, throw, branch="sphere"):
    nan = mpmath.mpf("nan")
    res = _shape(
        constraint, cs, r0, dps, wp, t_start, branch, **dict.fromkeys(QUANTITY_KEYS, nan),
        residuals={}, correct_digits=0.0, status=status,
        message=message if message else MESSAGES[status], success=False,
        first_passage=False, folds_before=0, n_nodes=0, unknowns=(), profile=None)
    if throw:
        raise ShootingError(res)
    return res
