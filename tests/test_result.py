"""The result a user takes away (issue 14, points 4-8): repr, to_dict / to_json, the
labelled profile, samples and outline, the plot, the profile CSV and the CLI's text."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import mpmath
import numpy as np
import pytest

from numerics import solve
from numerics.profile import ProfileSample, ProfileState


@pytest.fixture(scope="module")
def shape():
    return solve("area", 0, "0.5", 20)


@pytest.fixture(scope="module")
def sphere():
    return solve("volume", "0.5", "1", 30, check_digits=False)


def test_repr_is_short_and_says_status_and_digits(shape):
    text = repr(shape)
    assert "\n" not in text and len(text) < 250
    assert "converged" in text and "20.0 digits checked" in text and "r0 = 0.5" in text
    html = shape._repr_html_()
    assert html.count("<tr>") >= 20 and "notes" in html and "force_agreement" in html
    failed = solve("volume", 2.5, "0.01", 15, throw=False, check_digits=False)
    assert "continuation_failed" in repr(failed) and len(repr(failed)) < 400


def test_to_json_is_the_command_line_json(shape):
    d = json.loads(shape.to_json())
    assert d == shape.to_dict()
    p = subprocess.run([sys.executable, "-m", "numerics.cli", "solve", "--constraint", "area",
                        "--cs", "0", "--r0", "0.5", "--dps", "20", "--json"],
                       capture_output=True, text=True, timeout=120)
    cli = json.loads(p.stdout)
    for k in set(d) | set(cli):
        if k != "seconds":
            assert cli[k] == d[k], k


def test_profile_is_labelled_and_exact_on_the_sphere(sphere):
    """The sphere r0 = 1: r = cos(ell), z = sin(ell), Theta = pi/2 + ell, kappa = 2 - c_s."""
    ctx = mpmath.MPContext()  # the reference at 40 digits (never the global precision)
    ctx.dps = 40
    for ell in ("0", "0.3", "1.2", "1.5"):
        y = sphere.profile(ell)
        assert isinstance(y, ProfileState) and y._fields[:3] == ("r", "z", "Theta")
        e = ctx.mpf(ell)
        assert abs(y.r - ctx.cos(e)) < 1e-28 and abs(y.z - ctx.sin(e)) < 1e-28
        assert abs(y.Theta - (ctx.pi / 2 + e)) < 1e-28
        q = sphere.profile.quantities(ell)
        assert abs(q["kappa"] - ctx.mpf("1.5")) < 1e-28 and abs(q["k"] - 2) < 1e-28
    # a float is read as the decimal it spells
    assert sphere.profile(0.1) == sphere.profile("0.1")
    with pytest.raises(ValueError, match="ell"):
        sphere.profile(2.0)


def test_sample_and_outline(sphere):
    s = sphere.profile.sample(50)
    assert isinstance(s, ProfileSample) and s.r.shape == (50,)
    assert s.ell[0] == 0 and abs(s.ell[-1] - np.pi / 2) < 1e-12
    assert np.allclose(s.r, np.cos(s.ell), atol=1e-12)
    assert np.allclose(s.energy_density, 1.5**2 / 2, atol=1e-12)
    # the ends are the boundary conditions, exact by construction (not computed values):
    # the ring r = r0, z = 0 and the pole r = 0, Theta = pi, for every n (n = 50 put the
    # pole at ell_p * 49 / 49, an ulp off: r = 2.3e-41 and an outline that did not close)
    for n in (2, 7, 50, 51, 200):
        t = sphere.profile.sample(n)
        assert t.ell[-1] == float(sphere.profile.ell_p) and t.r[-1] == 0.0, n
        assert t.Theta[-1] == float(mpmath.pi) and (t.r[0], t.z[0]) == (1.0, 0.0), n
    pole, ring = sphere.profile(sphere.profile.ell_p), sphere.profile(0)
    assert pole.r == 0 and pole.Theta == sphere.profile.ctx.pi and ring.z == 0 and ring.r == 1
    assert abs(pole.z - sphere.z_pole) < 1e-28
    x, y, e = sphere.profile.outline(50)
    assert x[0] == x[-1] == 0 and y[0] == y[-1]  # closed, through the poles on the axis
    assert np.allclose(x**2 + y**2, 1, atol=1e-12)  # the unit circle
    assert len(x) == 4 * 49 + 1 and np.isclose(x.min(), -1) and np.isclose(y.min(), -1)


def test_plot_draws_the_shape(shape):
    pytest.importorskip("matplotlib")
    ax = shape.plot(n=100)
    assert ax.get_aspect() == 1.0
    ring = [ln for ln in ax.lines if ln.get_marker() == "o"]
    assert ring and sorted(ring[0].get_xdata()) == [-0.5, 0.5]
    assert len(ax.collections) == 4  # the meridian in four quadrants, energy-coloured
    import matplotlib.pyplot as plt

    plt.close(ax.figure)


def _cli(*argv, timeout=120):
    return subprocess.run([sys.executable, "-m", "numerics.cli", *argv], capture_output=True,
                          text=True, timeout=timeout)


def test_profile_csv_round_trips(tmp_path, shape):
    out = tmp_path / "shape.csv"
    p = _cli("solve", "--constraint", "area", "--cs", "0", "--r0", "0.5", "--dps", "20",
             "--no-check", "--profile", str(out), "--samples", "30")
    assert p.returncode == 0, p.stderr
    rows = list(csv.DictReader(out.read_text().splitlines()))
    assert list(rows[0]) == list(ProfileSample._fields) and len(rows) == 30
    s = shape.profile.sample(30)
    for name in ProfileSample._fields:
        back = np.array([float(r[name]) for r in rows])
        assert np.allclose(back, getattr(s, name), rtol=1e-13, atol=1e-14), name
    assert float(rows[0]["r"]) == 0.5 and float(rows[0]["z"]) == 0.0  # the ring, by construction


@pytest.mark.parametrize("option, value, says", [
    ("--plot", "/nonexistent-dir/s.png", "does not exist"),
    ("--plot", "/proc/s.png", "not writable"),
    ("--plot", "shape.txt", ".png"),
    ("--profile", "shape.json", ".csv"),
    ("--profile", "/", "file name"),
])
def test_file_options_fail_before_computing(option, value, says):
    p = _cli("solve", "--constraint", "area", "--cs", "0", "--r0", "1e-4", "--dps", "200",
             option, value, timeout=20)  # a solve would take minutes: it must not start
    assert p.returncode == 2 and p.stderr.count("\n") == 1, p.stderr
    assert f"argument {option}" in p.stderr and says in p.stderr
    assert "Traceback" not in p.stderr and p.stdout == ""


def test_text_output_has_no_python_syntax_and_version():
    p = _cli("solve", "--constraint", "volume", "--cs", "0", "--r0", "1.7", "--dps", "15",
             "--no-check")
    assert p.returncode == 0, p.stderr
    for python in ("{'", "True", "False", "None", "[]"):
        assert python not in p.stdout, python
    assert "notes: z_pole < 0" in p.stdout and "residuals: matching" in p.stdout
    assert "h_B = H_B/(8 pi k_B)" in p.stdout  # the meaning beside each quantity
    v = _cli("--version")
    import numerics

    assert v.returncode == 0 and v.stdout.strip() == f"ringvesicle {numerics.__version__}"
    h = _cli("solve", "--help")
    assert "correct_digits" in h.stdout and "f0 = R_S F/k_B" in h.stdout


def test_progress_lines_on_request():
    p = _cli("solve", "--constraint", "area", "--cs", "0", "--r0", "0.3", "--dps", "30",
             "--progress")
    assert p.returncode == 0, p.stderr
    lines = p.stderr.splitlines()
    assert any("continuation" in ln for ln in lines)
    assert any("Newton: at the working precision" in ln for ln in lines)
    assert any("digit check" in ln for ln in lines)
    assert all(ln.startswith("ringvesicle solve: ") for ln in lines)
    quiet = _cli("solve", "--constraint", "area", "--cs", "0", "--r0", "0.3", "--dps", "15",
                 "--no-check")
    assert quiet.stderr == ""  # not a terminal: no progress unless asked


def test_input_the_solver_cannot_reach_is_refused_at_once():
    """Issue 14.3: r0 = 1e-300 ran 34 s, then failed; now one line, exit 2, at once."""
    p = _cli("solve", "--constraint", "area", "--cs", "0", "--r0", "1e-300", timeout=20)
    assert p.returncode == 2 and p.stderr.count("\n") == 1
    assert "argument --r0" in p.stderr and "1e-16" in p.stderr
    # the expansion itself holds there, with no warning
    a = _cli("asymptotic", "--regime", "neck", "--constraint", "area", "--cs", "0", "--r0",
             "1e-300", "--json")
    assert a.returncode == 0 and a.stderr == ""
    assert json.loads(a.stdout)["validity"]["inside"] is True


def test_an_expansion_outside_its_regime_says_so():
    p = _cli("asymptotic", "--regime", "neck", "--constraint", "area", "--cs", "0", "--r0",
             "0.9", "--json")
    assert p.returncode == 0
    v = json.loads(p.stdout)["validity"]
    assert v["inside"] is False and v["small_parameter"] == "r0"
    assert "warning" in p.stderr and "outside the neck regime" in p.stderr
    from asymptotics.predict import validity

    assert validity("neck", "area", 0, "1e-3")["inside"]  # estimate 9.5e-3
    assert not validity("neck", "area", 0, "0.01")["inside"]  # 6.2e-2 (measured 6.1e-2)
    assert validity("neck", "area", 0, "0.01", order=2)["inside"]  # 3.9e-3
    assert not validity("disc", "area", 0, "1.2")["inside"]  # rho_D = 0.26
    assert validity("disc", "area", 0, "1.40")["inside"]  # rho_D = 0.017


@pytest.mark.slow
@pytest.mark.parametrize("constraint", ["area", "volume"])
def test_the_smallest_supported_ring_converges(constraint):
    """The range stated by MIN_R0: r0 = 1e-16 converges to 30 checked digits."""
    from asymptotics.inputs import MIN_R0

    s = solve(constraint, 0, repr(MIN_R0), 30)
    assert s.success and s.correct_digits >= 27
