"""The examples linked from the README and the guide run as a new user runs them, and
write what they say (issue 14.11)."""

from __future__ import annotations

import csv
import pathlib
import subprocess
import sys

import pytest

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"
pytest.importorskip("matplotlib")


def run(name, out, timeout=600):
    p = subprocess.run([sys.executable, str(EXAMPLES / name), "--out", str(out)],
                       capture_output=True, text=True, timeout=timeout, cwd=out.parent)
    assert p.returncode == 0, p.stderr[-2000:]
    return p.stdout


def test_one_shape(tmp_path):
    out = run("one_shape.py", tmp_path / "o")
    assert "30.0 digits checked" in out
    rows = list(csv.DictReader((tmp_path / "o" / "shape.csv").read_text().splitlines()))
    assert len(rows) == 400 and float(rows[0]["r"]) == 0.5
    assert (tmp_path / "o" / "shape.png").stat().st_size > 10_000


def test_sweep_plot(tmp_path):
    out = run("sweep_plot.py", tmp_path / "o")
    assert out.count(": converged") == 12 and (tmp_path / "o" / "sweep.png").is_file()


def test_asymptotic_vs_numeric(tmp_path):
    out = run("asymptotic_vs_numeric.py", tmp_path / "o")
    slopes = [float(line.rsplit("slope ", 1)[1]) for line in out.splitlines()
              if "slope " in line]
    # theta_dot0 relative O(r0^3); p and h_B relative O(r0)
    assert len(slopes) == 3 and abs(slopes[0] - 3) < 0.1
    assert all(abs(s - 1) < 0.1 for s in slopes[1:])


@pytest.mark.slow
def test_branch_diagram(tmp_path):
    out = run("branch_diagram.py", tmp_path / "o")
    assert out.count("fold (") == 4 and "15.0 digits" in out
    assert (tmp_path / "o" / "branches.png").is_file()
