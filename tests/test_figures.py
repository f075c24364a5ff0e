"""Figures and the reproduction (issue 6): the data come from the package, the files exist,
the images are real, an interrupted reproduction resumes without recomputing."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from derivations import figure_data as fd  # noqa: E402
from derivations import figures  # noqa: E402
from numerics import branches  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _env(cache):
    return {**os.environ, "RINGVESICLE_CACHE": str(cache), "PYTHONPATH": ROOT}


def test_sphere_profile_is_the_unit_sphere():
    """r0 = 1 is the sphere: the drawn profile lies on r^2 + z^2 = 1 and its energy
    density is (k - c_s)^2 / 2 with k = 2 (exact solution)."""
    d = fd.shape_from_solve("area", 0.5, 1.0)
    assert d["computed"]
    r, z = np.array(d["r"]), np.array(d["z"])
    assert np.max(np.abs(r**2 + z**2 - 1)) < 1e-9
    assert np.allclose(d["k"], 2.0, atol=1e-8)
    assert np.allclose(d["energy_density"], (2.0 - 0.5) ** 2 / 2, atol=1e-8)
    assert d["z_pole"] == pytest.approx(1.0, abs=1e-10)


def test_figure_data_change_with_the_input():
    """A figure's numbers are computed: another r0 or c_s gives other data."""
    spec = dict(figures.FIGURES["fig06"], panels=figures._panels(*figures._r(0.5)))
    a = figures.compute("fig06", spec, figures.Context(use_cache=False))
    spec["panels"] = figures._panels(*figures._r(0.6))
    b = figures.compute("fig06", spec, figures.Context(use_cache=False))
    pa, pb_ = a["panels"][0], b["panels"][0]
    assert pa["computed"] and pb_["computed"]
    assert pa["r"][0] == pytest.approx(0.5) and pb_["r"][0] == pytest.approx(0.6)
    assert abs(pa["z_pole"] - pb_["z_pole"]) > 1e-3
    # the neck curvature: k at the ring is c_s (kissing condition, to O(r0))
    k0 = fd.neck_curvature("area", 0.0, 0.01, n=5)
    k1 = fd.neck_curvature("area", 1.0, 0.01, n=5)
    assert abs(k0["k_numerics"][0] - 0.0) < 0.01 and abs(k1["k_numerics"][0] - 1.0) < 0.01
    assert k0["k_numerics"] != k1["k_numerics"] and k0["k_theory"] != k1["k_theory"]


def test_deformed_catenoid_reduces_to_the_catenoid():
    d0 = fd.deformed_catenoid("area", 0.0, 0.05, amplify=0.0)
    assert d0["r"] == d0["r_catenoid"] and d0["z"] == d0["z_catenoid"]
    d1 = fd.deformed_catenoid("area", 0.0, 0.05, amplify=1.0)
    assert max(abs(u - v) for u, v in zip(d1["r"], d1["r_catenoid"])) > 1e-4


def test_monotone_pieces_and_an_r0_off_the_piece():
    pts = [{"r0": v} for v in (1.0, 0.8, 0.5, 0.6, 0.9, 0.7)]
    pieces = branches.monotone_pieces(pts)
    assert [[p["r0"] for p in q] for q in pieces] == [[1.0, 0.8, 0.5], [0.5, 0.6, 0.9],
                                                      [0.9, 0.7]]
    tr = {"branches": [{"start": "sphere", "direction": -1, "points": pts}]}
    d = fd.shape_on_piece("area", 0.0, tr, "sphere -", 2, 0.95)
    assert not d["computed"] and "outside piece 2" in d["why"] and "0.9000" in d["why"]
    d = fd.shape_on_piece("area", 0.0, tr, "sphere -", 5, 0.95)
    assert not d["computed"] and "3 pieces" in d["why"]


def _png_ok(path):
    import matplotlib.image as mpimg

    with open(path, "rb") as fh:
        assert fh.read(8) == b"\x89PNG\r\n\x1a\n", path
    img = mpimg.imread(path)
    assert img.shape[0] > 100 and img.shape[1] > 100
    assert float(np.std(img[..., :3])) > 0.01, f"{path} is blank"


@pytest.mark.slow  # 88 s; test_parallel runs the quick reproduction too
def test_quick_reproduction_writes_every_file_of_its_index(tmp_path):
    """The CI form of the reproduction: every file the index names exists, every PNG
    is a real image, the disc-rim data agree with the disc-limit theory, and a rerun
    keeps every finished step."""
    out, cache = tmp_path / "paper", tmp_path / "cache"
    cmd = [sys.executable, "-m", "derivations.reproduce", "--out", str(out), "--quick",
           "--cache", str(cache)]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=900, env=_env(cache))
    assert run.returncode == 0, run.stderr[-3000:]
    index = (out / "index.md").read_text()
    linked = set(re.findall(r"\]\(([^)]+)\)", index))
    assert linked, index[:500]
    for name in linked:
        assert (out / name).is_file(), name
        assert (out / name).stat().st_size > 0, name
    for name in figures.names(quick=True):
        assert f"{name}.png" in linked and f"{name}.pdf" in linked
        _png_ok(out / f"{name}.png")
        assert (out / f"{name}.pdf").read_bytes()[:5] == b"%PDF-"
    for tex in ("catenoid.tex", "disc.tex", "limits.tex", "errata.tex", "table2.tex"):
        assert tex in linked
    assert "Fig. 5: left out" in index and "Table II" in index
    for macro in ("\\medbullet", "\\Diamondblack", "\\bfe", "\\bm{", "\\mrmp", "\\ref{"):
        assert macro not in index, macro  # the paper's macros: no Markdown viewer knows them
    rim = json.loads((out / "fig18.json").read_text())
    assert abs(rim["rho_D"] - rim["rho_D_theory"]) < 0.03 * rim["rho_D"]
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=_env(cache))
    assert again.returncode == 0, again.stderr[-2000:]
    n_steps = len(re.findall(r"^\[\d+/\d+\]", again.stderr, re.M))
    assert again.stderr.count("done before, kept") == n_steps > 8


def test_figures_command_line_errors(tmp_path):
    run = subprocess.run([sys.executable, "-m", "derivations.figures", "--out",
                          str(tmp_path), "--only", "fig99"], capture_output=True, text=True,
                         env=_env(tmp_path / "c"))
    assert run.returncode == 2
    assert run.stderr.count("\n") == 1 and "--only" in run.stderr and "fig99" in run.stderr
    run = subprocess.run([sys.executable, "-m", "derivations.reproduce", "--out",
                          str(tmp_path), "--only", "nope"], capture_output=True, text=True,
                         env=_env(tmp_path / "c"))
    assert run.returncode == 2 and run.stderr.count("\n") == 1 and "nope" in run.stderr


@pytest.mark.slow
def test_closed_neck_panel_is_a_limit_shape(tmp_path):
    """Fig. 4(e) (c_s = 3, r0 = 0.85) lies between the closing necks: it is drawn as the
    limit shape there (central part plus two free spheres), whose energy lies on the
    limit-shape family; the other panels are smooth shapes on the second branch at
    c_s = 2 sqrt 2."""
    from numerics.branches import limit_shapes as ls

    data = figures.figure_data("fig04", cache_dir=tmp_path)
    panels = data["panels"]
    assert all(p["computed"] and not p.get("limit") for p in panels[:4])
    e = panels[4]
    assert e["computed"] and e["limit"] and e["r0"] == 0.85
    tr = fd.trace("area", 3.0, cache_dir=tmp_path)
    fam = ls.families(tr)[0]
    assert e["energy"] == pytest.approx(ls.family_at(fam, 0.85)["energy"], abs=1e-9)
    assert e["z_neck"] + 2 * e["sphere_radius"] > e["z_neck"] > 0
    assert math.isfinite(panels[0]["z_pole"])


def test_the_neck_is_narrower_than_the_catenoid_at_the_same_height():
    """Fig. 17: at a given height z the first-order neck lies inside the catenoid
    r0 cosh(z/r0), and so does the numerical neck (r0 = 0.003, c_s = 0), by the same
    amount to 5% at z = 1.5 r0.  The paper's caption text calls the deformed neck
    "slightly wider"; at equal height it is narrower (docs/figures.md)."""
    r0 = 0.003
    theory = fd.deformed_catenoid("area", 0.0, r0, amplify=1.0, t_max=3.0, n=1201)
    numer = fd.neck_shape("area", 0.0, r0, t_max=3.0, n=601)
    z = np.array([1.0, 1.25, 1.5]) * r0
    r_cat = r0 * np.cosh(z / r0)
    zt, rt = np.array(theory["z"]), np.array(theory["r"])
    up = zt > 0
    d_theory = np.interp(z, zt[up], rt[up]) - r_cat
    d_numer = np.interp(z, np.array(numer["z"]), np.array(numer["r"])) - r_cat
    assert np.all(d_theory < 0) and np.all(d_numer < 0)
    assert d_numer[-1] / d_theory[-1] == pytest.approx(1.0, abs=0.05)


@pytest.mark.parametrize("name", ["fig17", "fig18"])
def test_colour_bar_is_as_tall_as_its_axes(tmp_path, name):
    """Issue 14.10: the colour bar of an equal-aspect panel was much taller than it."""
    data = figures.figure_data(name, quick=True, cache_dir=tmp_path)
    fig, plt = figures.draw(name, data, figures.spec_of(name, True))
    fig.canvas.draw()
    main, bar = fig.axes[0], fig.axes[1]
    h_main = main.get_window_extent().height
    assert abs(bar.get_window_extent().height - h_main) < 0.02 * h_main
    plt.close(fig)


def test_the_sphere_curve_is_sampled_finely_at_the_sphere(shared_trace):
    """Issue 28.4: the trace steps 0.05 from r0 = 1, and figs 14 and 15 showed a false
    kink there.  The figure's curve has NEAR_SPHERE_EXTRA solved shapes on each side, and
    they are shapes, not interpolations: f0 = 8 pi dh_B/dr0 holds between neighbours."""
    tr = shared_trace("area", 3).to_json(points=True)
    c = fd.quantity_curves(tr)["curves"][0]
    r, h, f = (np.array(c[k], dtype=float) for k in ("r0", "energy", "force"))
    i = int(np.flatnonzero(r == 1.0)[0])  # the sphere; the curve passes r0 ~ 1 again later
    near = slice(i - fd.NEAR_SPHERE_EXTRA - 1, i + fd.NEAR_SPHERE_EXTRA + 2)
    rn, hn, fn = r[near], h[near], f[near]
    assert len(rn) == 2 * fd.NEAR_SPHERE_EXTRA + 3 and rn[0] < 0.96 and rn[-1] > 1.04
    assert np.all(np.diff(rn) > 0) and np.max(np.diff(rn)) < 0.01
    slope = np.diff(hn) / np.diff(rn)
    mid = (fn[1:] + fn[:-1]) / 2 / (8 * math.pi)
    assert np.max(np.abs(slope - mid)) < 1e-3 * max(1.0, np.max(np.abs(mid)))


def test_curves_figure_has_no_footer_and_says_where_curves_leave_the_frame():
    """Issue 28.4: no text inside the image but the title and the notes on the axes; the
    legend below the panels; a curve cut by the y-limits is said to go on."""
    r = np.linspace(0.01, 1.38, 300)
    flat = {"r0": list(r), "energy": list(1 + 0.1 * r), "neck_radius": [math.inf] * 300}
    steep = {"r0": list(r), "energy": list(1 + 0.1 * r + np.where(r > 1.37, 50.0, 0.0)),
             "neck_radius": [math.inf] * 300}
    data = {"figure": "fig14", "kind": "curves", "constraint": "area", "series": [
        {"cs": c, "curves": [curve], "markers": [], "self_contacts": []}
        for c, curve in ((0.0, flat), (1.0, steep))]}
    fig, plt = figures.draw("fig14", data, {"kind": "curves", "constraint": "area",
                                           "panels": [("energy", "$h_B$")]})
    assert [t.get_text() for t in fig.texts] == ["fixed area, $a = 1$"]  # no footer
    notes = [t.get_text() for t in fig.axes[0].texts]
    assert any(n.startswith("\u2191 to 51.1") for n in notes), notes
    fig.canvas.draw()  # the legend below the panels: it hides no curve
    assert fig.legends[0].get_window_extent().y1 <= fig.axes[0].get_window_extent().y0
    plt.close(fig)


def test_shape_panels_share_one_scale():
    """Issue 28.4 (figs 6, 22): panels of whole shapes on one scale, so that their sizes
    compare; a magnified neck keeps its own."""
    t = np.linspace(0, math.pi / 2, 50)
    panels = [{"label": f"({k})", "cs": 0.0, "r0": R, "computed": True,
               "r": list(R * np.cos(t)), "z": list(R * np.sin(t)),
               "energy_density": [0.5] * 50} for k, R in (("a", 0.5), ("b", 2.0))]
    fig, plt = figures.draw("fig06", {"kind": "shapes", "constraint": "area",
                                      "panels": panels}, {})
    a, b = fig.axes[0], fig.axes[1]
    assert a.get_xlim() == b.get_xlim() == pytest.approx((-2.16, 2.16))
    assert a.get_ylim() == b.get_ylim()
    plt.close(fig)


def test_sweep_plot_marks_self_contact_and_failures(tmp_path):
    """Issue 28.4: the force-extension plot of a sweep marks where the poles touch
    (z_pole = 0 between two rows, interpolated) and the rows that did not converge."""
    from numerics import drawing

    rows = [{"constraint": "volume", "cs": "0", "r0": f"{r:.3f}", "converged": True,
             "force": 60 - 10 * r, "energy": 2 + r, "z_pole": 1.66 - r,
             "correct_digits": "15.0"} for r in (1.5, 1.6, 1.65, 1.7, 1.75)]
    rows.append({"constraint": "volume", "cs": "0", "r0": "1.8", "converged": False,
                 "status": "continuation_failed"})
    contacts = drawing.draw_sweep(rows, tmp_path / "sweep.png")
    assert contacts == [pytest.approx(1.66)]
    _png_ok(tmp_path / "sweep.png")


def test_shape_plot_keeps_its_labels_inside_a_plain_savefig(tmp_path):
    """Issue 28.4: ``Shape.plot()`` then ``savefig`` without bbox_inches: the z label fell
    off the left edge."""
    from numerics import solve

    ax = solve("area", 0, "0.5", 15, check_digits=False).plot()
    fig = ax.figure
    fig.savefig(tmp_path / "s.png")
    box = fig.bbox
    for text in (ax.xaxis.label, ax.yaxis.label, ax.title):
        e = text.get_window_extent()
        assert box.x0 <= e.x0 and e.x1 <= box.x1 and box.y0 <= e.y0 and e.y1 <= box.y1
