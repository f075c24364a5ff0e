"""The command-line contract of ../shared/design.md."""

import json
import math
import subprocess
import sys

import pytest
from processes import sigint_as_in_a_terminal

from numerics import cli

KEYS = ["constraint", "cs", "r0", "dps", "converged", "theta_dot0", "theta_ddot0", "mu", "p",
        "ell_p", "area", "volume", "total_mean_curvature", "energy", "force", "force_scaling",
        "z_pole", "seconds"]


def test_solve_json_contract(capsys):
    rc = cli.main(["solve", "--constraint", "area", "--cs", "0", "--r0", "0.5", "--dps", "30",
                   "--json"])
    data = json.loads(capsys.readouterr().out)
    assert rc == 0
    for k in KEYS:
        assert k in data, k
    assert data["converged"] is True and data["dps"] == 30
    for k in KEYS[5:]:
        assert isinstance(data[k], str)
    # every digit computed: 30 significant digits
    assert len(data["theta_dot0"].lstrip("-").replace(".", "").lstrip("0")) >= 30
    assert data["force"] == data["force_scaling"]


@pytest.mark.parametrize("argv", [
    ["solve", "--constraint", "area", "--cs", "0", "--r0", "-1"],
    ["solve", "--constraint", "area", "--cs", "0", "--r0", "2"],
    ["solve", "--constraint", "torus", "--cs", "0", "--r0", "1"],
    ["solve", "--constraint", "area", "--cs", "inf", "--r0", "1"],
    ["solve", "--constraint", "area", "--cs", "0", "--r0", "1", "--dps", "3"],
    ["solve", "--constraint", "area", "--cs", "0", "--r0", "x"],
    ["solve", "--constraint", "area", "--cs", "0"],
    ["solve", "--constraint", "area", "--cs", "0", "--r0", "0.5", "--branch", "sphere:x"],
    ["sweep", "--constraint", "area", "--cs", "0", "--r0", "0.5", "--plot", "out.txt"],
    ["nosuchcommand"],
])
def test_bad_input_one_line_exit_2(argv):
    p = subprocess.run([sys.executable, "-m", "numerics.cli", *argv], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 2
    assert len(p.stderr.strip().splitlines()) == 1
    assert "Traceback" not in p.stderr


def test_not_converged_exit_1(monkeypatch, capsys):
    from numerics.cli import commands

    real = commands.solve

    def failing(*a, **k):
        k["max_iter"] = 1
        return real(*a, **k)

    monkeypatch.setattr(commands, "solve", failing)  # the solve the command calls
    rc = cli.main(["solve", "--constraint", "area", "--cs", "0", "--r0", "0.5", "--dps", "40",
                   "--json", "--no-check"])
    data = json.loads(capsys.readouterr().out)
    assert rc == 1 and data["converged"] is False and data["message"]


def test_import_and_solve_stay_lean():
    """`import numerics` and a solve load neither SymPy nor matplotlib nor Dask (the
    command line's parser neither: Dask is imported only for a parallel run)."""
    code = ("import sys, numerics, numerics.cli.parser; "
            "numerics.solve('area', 0, '0.9', dps=15, check_digits=False);"
            "print('sympy' in sys.modules, 'matplotlib' in sys.modules, "
            "'distributed' in sys.modules)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.stdout.split() == ["False", "False", "False"], p.stderr


def test_help_lists_every_option():
    p = subprocess.run([sys.executable, "-m", "numerics.cli", "solve", "--help"],
                       capture_output=True, text=True, timeout=60)
    for opt in ("--constraint", "--cs", "--r0", "--dps", "--json"):
        assert opt in p.stdout


def test_asymptotic_json_uses_the_solve_keys(capsys):
    rc = cli.main(["asymptotic", "--regime", "neck", "--constraint", "volume", "--cs", "1",
                   "--r0", "1e-3", "--dps", "20", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert rc == 0
    for k in ("theta_dot0", "theta_ddot0", "mu", "p", "energy", "force", "ell_p"):
        assert isinstance(data[k], str), k
    # f0/(4 pi) = -(2^(4/3) - c_s) at maximum constriction, fixed volume
    assert abs(float(data["force"]) / (4 * math.pi) + (2 ** (4 / 3) - 1)) < 1e-12


def test_asymptotic_compare_prints_differences(capsys):
    rc = cli.main(["asymptotic", "--regime", "disc", "--constraint", "area", "--cs", "0",
                   "--r0", "1.38", "--dps", "15", "--json", "--compare"])
    data = json.loads(capsys.readouterr().out)
    assert rc == 0 and data["converged"] is True
    for k in ("theta_dot0", "mu", "force", "energy", "ell_p"):
        num, pred, diff = (float(data["numeric"][k]), float(data[k]),
                           float(data["difference"][k]))
        assert abs(num - pred - diff) <= 1e-5 * max(1, abs(num))
        assert abs(diff) < 0.2 * abs(num)
    # the relative differences stand beside validity's estimate of the first term left
    # out (the derived third order against the second, 1.6e-4 here): the second order's
    # are of its size or below, ell_p's (first order) is not bound by it
    bound = float(data["validity"]["next_order"])
    for k in ("theta_dot0", "theta_ddot0", "mu", "force", "energy"):
        rel, num = float(data["relative_difference"][k]), float(data["numeric"][k])
        assert abs(rel - (num - float(data[k])) / num) < 1e-2 * abs(rel)  # 3 digits printed
        assert abs(rel) < 1.4 * bound, (k, rel, bound)


@pytest.mark.parametrize("argv", [
    ["--regime", "disc", "--constraint", "volume", "--cs", "0", "--r0", "1.3"],
    ["--regime", "neck", "--constraint", "area", "--cs", "0", "--r0", "1.2"],
    ["--regime", "neck", "--constraint", "area", "--cs", "nan", "--r0", "0.1"],
    ["--regime", "cusp", "--constraint", "area", "--cs", "0", "--r0", "0.1"],
    ["--regime", "neck", "--constraint", "area", "--cs", "0", "--r0", "0.1", "--dps", "9"],
])
def test_asymptotic_bad_input_one_line_exit_2(argv):
    p = subprocess.run([sys.executable, "-m", "numerics.cli", "asymptotic", *argv],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    assert p.stderr.count("\n") == 1 and "Traceback" not in p.stderr
    assert "argument --" in p.stderr


def test_negative_exponent_numbers_are_values(capsys):
    """`--cs -1e-3` is a number, not an option (argparse alone rejects it)."""
    rc = cli.main(["asymptotic", "--regime", "neck", "--constraint", "area", "--cs", "-1e-3",
                   "--r0", "1e-2", "--dps", "15", "--json"])
    assert rc == 0 and json.loads(capsys.readouterr().out)["cs"] == "-1e-3"


def test_ctrl_c_ends_with_one_line_and_status_130(tmp_path):
    """SIGINT during a long solve: one line on stderr, exit status 130, no traceback."""
    import signal
    import subprocess
    import sys
    import time

    p = subprocess.Popen([sys.executable, "-m", "numerics.cli", "solve", "--constraint",
                          "area", "--cs", "0", "--r0", "0.9", "--dps", "300"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         cwd=tmp_path, preexec_fn=sigint_as_in_a_terminal)
    time.sleep(4)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert err.count("\n") == 1 and "interrupted" in err and "Traceback" not in err


def test_sweep_plot_writes_the_figure(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "f.png"
    p = subprocess.run([sys.executable, "-m", "numerics.cli", "sweep", "--constraint", "area",
                        "--cs", "0", "--r0", "0.5,0.7", "--dps", "15", "--no-check",
                        "--quiet", "--cache", str(tmp_path / "c"), "--plot", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert out.stat().st_size > 10_000 and f"wrote {out}" in p.stderr
    assert len(json.loads(p.stdout)["rows"]) == 2


@pytest.mark.parametrize("delay", [0.15, 0.3, 0.45, 0.6, 0.75])
def test_ctrl_c_during_the_imports_is_one_line_too(delay):
    """Ctrl-C in the first second, while the library imports numpy, scipy, mpmath and the
    compiled integrator: before, a traceback, an ImportError ("initialization failed"
    from scipy's _highspy), nothing (an import with a bare except swallowed it), or the
    one line and then death by SIGINT (exit -2: CPython's unhandled-interrupt flag, set
    inside pybind11 code).  The signal is now held until the imports are done.  Only the
    interpreter's own start-up (the first ~50 ms) is out of the package's reach."""
    import signal
    import time

    p = subprocess.Popen([sys.executable, "-m", "numerics.cli", "solve", "--constraint",
                          "area", "--cs", "0", "--r0", "0.9", "--dps", "100"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=sigint_as_in_a_terminal)
    time.sleep(delay)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 130, (p.returncode, err[-500:])
    assert err.count("\n") == 1 and "interrupted" in err and out == ""


def test_run_exits_130_by_os_exit_after_an_interrupt(monkeypatch):
    """The process entry: status 130 from main, or a KeyboardInterrupt escaping it (a
    second Ctrl-C while the first one's line is written), ends by os._exit(130) -- not by
    the interpreter's exit, which may kill itself with SIGINT (status -2) when the
    interrupt passed through extension code; other statuses by sys.exit."""
    from numerics import cli

    exits = []

    def fake_exit(code):
        exits.append(code)
        raise SystemExit(code)
    monkeypatch.setattr(cli.os, "_exit", fake_exit)
    for behaviour in (lambda: 130, lambda: (_ for _ in ()).throw(KeyboardInterrupt)):
        monkeypatch.setattr(cli, "main", behaviour)
        with pytest.raises(SystemExit):
            cli.run()
    assert exits == [130, 130]
    monkeypatch.setattr(cli, "main", lambda: 0)
    with pytest.raises(SystemExit) as info:
        cli.run()
    assert info.value.code == 0 and exits == [130, 130]
