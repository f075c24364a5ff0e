"""Reliability: precision never leaks, failures are reported as failures, the CLI never crashes.

The long fuzz run is marked slow: ``python -m pytest -q -m slow tests/test_reliability.py``
(10,000 command lines; about 10 minutes).
"""

import contextlib
import io
import math

import mpmath
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from asymptotics import predict as P
from numerics import InputError, ShootingError, cli, solve

# -- 3. precision never leaks ------------------------------------------------------------


def _refined_self_contact(dps):
    from numerics import branches
    from numerics.branches import refine

    run = branches.trace_run("volume", 0.0, +1)
    ev = [e for e in branches.find_events(run.points, "volume", 0.01)
          if e["kind"] == "self_contact"]
    return refine.refine_event("volume", 0.0, dps, run.points, ev[0]["index"], "self_contact")


def _entry_points():
    yield "solve", lambda: solve("area", 0, "0.5", dps=20, check_digits=False)
    yield "solve(bad)", lambda: solve("area", 0, -1, dps=20)
    yield "solve(fails)", lambda: solve("area", 0, "0.5", dps=40, max_iter=1,
                                        check_digits=False)
    yield "predict", lambda: P.predict("neck", "area", 1, "1e-3", 50)
    yield "predict(bad)", lambda: P.predict("disc", "volume", 1, "1.3", 50)
    yield "neck_profile", lambda: P.neck_profile("volume", 1, "1e-3", 2, 40)
    yield "cli asymptotic", lambda: cli.main(["asymptotic", "--regime", "disc", "--constraint",
                                              "area", "--cs", "0", "--r0", "1.4", "--dps", "40"])
    yield "refine_event", lambda: _refined_self_contact(20)
    yield "branches(cli bad)", lambda: cli.main(["branches", "--constraint", "area", "--cs",
                                                 "0", "--dps", "2"])
    yield "figure shape", lambda: __import__("derivations.figure_data").figure_data \
        .shape_from_solve("area", 0, 0.9)
    yield "figure neck", lambda: __import__("derivations.figure_data").figure_data \
        .neck_curvature("volume", 1.0, 0.02, n=3)
    yield "cli solve(bad)", lambda: cli.main(["solve", "--constraint", "area", "--cs", "0",
                                              "--r0", "2", "--dps", "40"])


@pytest.mark.parametrize("name,call", list(_entry_points()), ids=[n for n, _ in _entry_points()])
def test_global_precision_restored_even_after_errors(name, call):
    old = mpmath.mp.dps
    mpmath.mp.dps = 23  # an unusual global precision must survive the call untouched
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            try:
                call()
            except (InputError, ShootingError):
                pass
        assert mpmath.mp.dps == 23 and mpmath.mp.prec == 80
    finally:
        mpmath.mp.dps = old


# -- 2. no false convergence -------------------------------------------------------------


@pytest.mark.parametrize("kwargs,status", [
    (dict(constraint="area", cs=0, r0="0.5", dps=40, max_iter=1), ("max_iterations",)),
    # no guard digits at a small neck: Newton cannot reach the digits asked (or, if
    # it does, the digit check catches the shortfall)
    (dict(constraint="area", cs=0, r0="1e-4", dps=15, guard=0),
     ("line_search_failed", "max_iterations", "digits_short", "residual_check_failed")),
    # past the turn of the branch: c_s = 2.5, fixed volume never reaches a small neck
    (dict(constraint="volume", cs=2.5, r0="0.01", dps=15), ("continuation_failed",)),
])
def test_forced_failures_are_reported_with_a_reason(kwargs, status):
    s = solve(**kwargs, throw=False)
    assert not s.success and s.status in status, (s.status, s.message)
    assert s.message and len(s.message) > 10
    if s.status == "continuation_failed":
        assert "turns near r0 = 0.5" in s.message
    if s.status in ("digits_short", "residual_check_failed"):
        assert s.correct_digits < 15 - 3 or any("failed checks" in n for n in s.notes)


def test_every_converged_result_satisfies_its_own_checks():
    for args in (("area", 0, "0.5"), ("volume", 1, "1.2"), ("area", 2, "0.2")):
        s = solve(*args, dps=25)
        assert s.success
        eps = 10.0 ** -25
        assert s.residuals["matching"] <= eps and s.residuals["constraint"] <= eps
        assert abs(s.force - s.force_scaling) <= 10 * eps * max(1, abs(s.force)) / float(args[2])
        assert s.correct_digits >= 22


# -- 1. fuzzing the command line ------------------------------------------------------------

NUMBERS = st.one_of(
    st.sampled_from(["0", "-1", "nan", "inf", "-inf", "1e400", "", " ", "abc", "0x10", "1e-400",
                     "1.4142135623730951", "3.0000001", "1e308", "-0", "2**0.5", "1,5"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.text(max_size=8),
)
DPS = st.one_of(st.sampled_from(["14", "1001", "0", "-5", "30.5", "", "1e3", "abc"]),
                st.integers(-10**6, 10**6).map(str))


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = cli.main(argv)
        except SystemExit as exc:
            rc = exc.code
    return rc, err.getvalue()


def _check_bad_input(argv):
    rc, err = _run(argv)
    assert rc == 2, (argv, rc, err)
    assert err.count("\n") == 1 and "Traceback" not in err, (argv, err)


def _invalid_solve_argv(data):
    """solve/asymptotic command lines with at least one invalid argument."""
    cmd = data.draw(st.sampled_from(["solve", "asymptotic"]))
    r0 = data.draw(NUMBERS)
    cs = data.draw(NUMBERS)
    dps = data.draw(DPS)
    constraint = data.draw(st.sampled_from(["area", "volume", "", "AREA", "mass"]))
    argv = [cmd, "--constraint", constraint, "--cs", cs, "--r0", r0, "--dps", dps]
    if cmd == "asymptotic":
        argv += ["--regime", data.draw(st.sampled_from(["neck", "disc", "cusp", ""]))]
    return argv


def _is_valid(argv):
    """Would the command be accepted? (then it would solve: not a bad-input case)"""
    from numerics.problem import check_inputs

    a = dict(zip(argv[1::2], argv[2::2]))
    try:
        dps = int(a["--dps"])
        c, csf, r0f, dps = check_inputs(a["--constraint"], float(a["--cs"]), float(a["--r0"]),
                                        dps)
    except (InputError, ValueError, OverflowError):
        return False
    if argv[0] == "asymptotic":
        try:
            P.predict(a["--regime"], c, csf, r0f, dps)
        except (InputError, KeyError):
            return False
    return True


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_fuzz_cli_bad_input_is_one_line_exit_2(data):
    argv = _invalid_solve_argv(data)
    # a valid command line is covered by the solve tests (it would run a solve): not
    # drawn, rather than passed silently (hypothesis fails if most draws are so rejected)
    assume(not _is_valid(argv))
    _check_bad_input(argv)


@pytest.mark.slow
@settings(max_examples=10000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_fuzz_cli_long_run(data):
    argv = _invalid_solve_argv(data)
    assume(not _is_valid(argv))
    _check_bad_input(argv)


@settings(max_examples=25, deadline=None)
@given(r0=st.floats(1e-3, 1.4).filter(lambda x: x != 1.0), cs=st.floats(-2, 2),
       constraint=st.sampled_from(["area", "volume"]))
def test_fuzz_valid_asymptotic_inputs_give_a_result(r0, cs, constraint):
    regime = "neck" if r0 < 1 else "disc"
    if regime == "disc" and constraint == "volume":
        constraint = "area"
    rc, err = _run(["asymptotic", "--regime", regime, "--constraint", constraint,
                    "--cs", repr(cs), "--r0", repr(r0), "--dps", "15", "--json"])
    assert rc == 0, err
    assert math.isfinite(float(P.predict(regime, constraint, cs, r0, 15)["theta_dot0"]))


@pytest.mark.parametrize("argv", [
    ["bench", "--dps", "5"], ["bench", "--repeats", "0"], ["bench", "--scene", "nowhere"],
    ["solve"], ["frobnicate"], [],
    ["branches", "--constraint", "area", "--cs", "nan"],
    ["branches", "--constraint", "area", "--cs", "0", "--dps", "5"],
    ["branches", "--constraint", "area", "--cs", "0", "--neck-threshold", "-1"],
    ["branches", "--constraint", "area", "--cs", "0", "--search", "0"],
    ["branches", "--constraint", "area", "--cs", "0", "--search-r0", "0.5,1.5"],
    ["branches", "--constraint", "volume", "--cs", "0", "--search-r0", "-0.1"],
    ["branches", "--constraint", "area", "--cs", "0", "--cache", "/proc/no-cache-here"],
    ["solve", "--constraint", "area", "--cs", "0", "--r0", "0.5", "--branch", "other"],
    ["solve", "--constraint", "area", "--cs", "3", "--r0", "1.2", "--branch",
     "max_constriction"],
])
def test_other_subcommands_bad_input(argv):
    _check_bad_input(argv)


# -- valid solves, fuzzed: a result or a failure with a reason, never a crash -----------

VALID = st.tuples(st.sampled_from(["area", "volume"]),
                  st.floats(-1.0, 2.2, allow_nan=False),
                  st.floats(0.2, 1.3, allow_nan=False))


def _check_valid_solve(case):
    constraint, cs, r0 = case
    s = solve(constraint, round(cs, 3), repr(round(r0, 3)), dps=15, check_digits=False,
              throw=False)
    if s.success:
        assert all(v == v for v in s.residuals.values())  # never NaN when converged
        eps = 1e-15
        assert s.residuals["matching"] <= eps and s.residuals["constraint"] <= eps
        assert abs(s.force - s.force_scaling) <= 10 * eps * max(1, abs(s.force)) / r0
    else:
        assert s.status in MESSAGES_KEYS and len(s.message) > 10, (case, s.status)


MESSAGES_KEYS = set(__import__("numerics.result", fromlist=["MESSAGES"]).MESSAGES)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(VALID)
def test_fuzz_valid_solves(case):
    _check_valid_solve(case)


@pytest.mark.slow
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(VALID)
def test_fuzz_valid_solves_long_run(case):
    _check_valid_solve(case)


# -- the derivation commands (figures, reproduce, tables): bad input, one line, exit 2 -------

_BAD_ARGS = {
    "derivations.figures": [["--only", "fig5"], ["--only", "fig99", "fig01"], ["--only", ""],
                            ["--out", "/proc/nowhere/x"], ["--bogus"], []],
    "derivations.reproduce": [["--only", "tables", "nope"], ["--only", "fig05"],
                              ["--cache", "/proc/nowhere/c"], ["--quick", "--frob"], []],
    "derivations.tables": [["--dps", "3"], ["--dps", "abc"], ["--only", "table9"],
                           ["--out", "/proc/nowhere/x"]],
}


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_fuzz_derivation_commands_bad_input(tmp_path_factory, data):
    """Random bad option sets for the derivation commands: exit 2 with one line on stderr,
    before any computing (each case has one invalid element, the rest may be valid)."""
    import importlib

    module = data.draw(st.sampled_from(sorted(_BAD_ARGS)))
    bad = data.draw(st.sampled_from(_BAD_ARGS[module]))
    out = tmp_path_factory.mktemp("out")
    extra = data.draw(st.sampled_from([[], ["--quick"]])) if module != "derivations.tables" \
        else []
    argv = (["--out", str(out)] if "--out" not in bad and bad else []) + extra + bad
    main = importlib.import_module(module).main
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as exc:
            rc = exc.code
    assert rc == 2, (module, argv, err.getvalue())
    assert err.getvalue().count("\n") == 1, (module, argv, err.getvalue())
    assert "Traceback" not in err.getvalue()


def test_ctrl_c_inside_the_compiled_integrator_is_a_keyboard_interrupt():
    """Ctrl-C landing in numba's dispatcher surfaces as SystemError caused by
    KeyboardInterrupt (seen: `branches --search` interrupted printed a traceback, exit 1);
    the integrator's boundary gives it back as KeyboardInterrupt (the CLI then prints one
    line, exit 130), and leaves any other SystemError alone."""
    from numerics import dop853

    def interrupted():
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise SystemError("returned a result with an exception set") from exc

    with pytest.raises(KeyboardInterrupt):
        with dop853._CtrlC("test kernel"):
            interrupted()
    with pytest.raises(SystemError):
        with dop853._CtrlC("test kernel"):
            raise SystemError("something else")


@pytest.fixture
def python_sigint():
    """Python's own SIGINT handler for the test, as in a terminal (under CI or nohup
    SIGINT may be ignored, and then nothing is held, by design); the previous one after."""
    import signal

    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, before)


def test_ctrl_c_while_a_kernel_loads_is_held_not_lost(python_sigint):
    """A kernel's first call (numba compiles or reads it from its cache, through a ctypes
    callback that printed the KeyboardInterrupt as "Exception ignored" and dropped it)
    runs with Ctrl-C held: the call finishes and the interrupt is raised after it; once
    the kernel is loaded Ctrl-C interrupts at once."""
    import os
    import signal
    import time

    from numerics import dop853

    finished = []
    with pytest.raises(KeyboardInterrupt):
        with dop853._CtrlC("a kernel not loaded yet"):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            finished.append(True)
    assert finished == [True]
    dop853._LOADED.add("a loaded kernel")
    with pytest.raises(KeyboardInterrupt):
        with dop853._CtrlC("a loaded kernel"):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            finished.append(False)  # not reached
    assert finished == [True]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    # a held Ctrl-C wins over an ordinary error leaving the block (a sweep unit catching
    # Exception would lose it); a second one is raised at once
    from numerics.support.signals import held_interrupts

    with pytest.raises(KeyboardInterrupt):
        with held_interrupts():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            raise ZeroDivisionError
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with held_interrupts():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            reached.append(1)
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            reached.append(2)  # not reached
    assert reached == [1]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_nan_start_ends_the_compiled_integrator():
    """A state whose derivative is NaN used to give a NaN initial step, and the step loop
    (h < min_step is False for NaN) never ended: `solve --cs 1 --r0 1.41172828099886`
    (rho_D = 3e-3) hung inside the double-precision continuation.  Now the integrator
    returns FAILED at once; with a finite start the same call integrates normally."""
    import numpy as np

    from numerics import dop853

    y0 = np.zeros(9)
    y0[0], y0[1] = 1.0, math.pi / 2  # r = 1, Theta = pi/2 at the ring
    y, status, steps = dop853.run(y0, 0.0, 0.5, (0.0, 0.0, 0.0), 1e-10, 1e-12, 10_000)
    assert status == dop853.OK and steps > 0 and np.all(np.isfinite(y))
    y0[2] = math.nan
    y, status, steps = dop853.run(y0, 0.0, 0.5, (0.0, 0.0, 0.0), 1e-10, 1e-12, 10_000)
    assert status == dop853.FAILED and steps == 0
