"""The command-line contract of ../shared/design.md."""

import json
import subprocess
import sys

import pytest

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
    ["nosuchcommand"],
])
def test_bad_input_one_line_exit_2(argv):
    p = subprocess.run([sys.executable, "-m", "numerics.cli", *argv], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 2
    assert len(p.stderr.strip().splitlines()) == 1
    assert "Traceback" not in p.stderr


def test_not_converged_exit_1(monkeypatch, capsys):
    import numerics

    real = numerics.solve

    def failing(*a, **k):
        k["max_iter"] = 1
        return real(*a, **k)

    monkeypatch.setattr(numerics, "solve", failing)
    rc = cli.main(["solve", "--constraint", "area", "--cs", "0", "--r0", "0.5", "--dps", "40",
                   "--json", "--no-check"])
    data = json.loads(capsys.readouterr().out)
    assert rc == 1 and data["converged"] is False and data["message"]


def test_import_and_solve_stay_lean():
    """`import numerics` and a solve load neither SymPy nor matplotlib."""
    code = ("import sys, numerics; numerics.solve('area', 0, '0.9', dps=15, check_digits=False);"
            "print('sympy' in sys.modules, 'matplotlib' in sys.modules)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.stdout.split() == ["False", "False"], p.stderr


def test_help_lists_every_option():
    p = subprocess.run([sys.executable, "-m", "numerics.cli", "solve", "--help"],
                       capture_output=True, text=True, timeout=60)
    for opt in ("--constraint", "--cs", "--r0", "--dps", "--json"):
        assert opt in p.stdout
