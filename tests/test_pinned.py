"""A ring that lipids cannot pass (issue 26; docs/pinned_ring.md): the two-half system
with the area fraction alpha above the ring, Theta at the ring an unknown, one tension
per half.

Witnesses that know nothing of the two-half system's construction: the exact solution
(the unit sphere cut at the latitude z = 1 - 2 alpha, r0 = 2 sqrt(alpha (1 - alpha))),
the sliding ring's symmetric shape at alpha = 1/2 (``solve``, another system), the
mirror symmetry alpha <-> 1 - alpha (the other half carries the small side), and
f0 = 8 pi dh_B/dr0 (a central difference of energies: it sees a wrong force
expression or a wrong ring condition).
"""

from __future__ import annotations

import json
import subprocess
import sys

import mpmath
import pytest

import numerics as rv
from numerics import cli
from numerics.branches import pinned as pn

CTX = mpmath.MPContext()
CTX.dps = 40


def test_the_cut_sphere_is_the_pinned_shape_at_its_radius():
    """alpha = 1/10, r0 = 2 sqrt(0.09) = 0.6 exactly: the unit sphere with the ring at
    z = 0.8 above its centre, to the 20 digits asked."""
    cs = CTX.mpf("0.5")
    s = pn.solve_pinned("0.5", "0.6", "0.1", 20)
    assert s.success and s.correct_digits >= 19
    tol = CTX.mpf(10) ** -19
    assert abs(s.force) < tol
    assert abs(s.energy - (1 - cs / 2) ** 2) < tol
    mu = cs * (1 - cs / 2)
    assert abs(s.mu_up - mu) < tol and abs(s.mu_down - mu) < tol
    assert abs(s.theta_ring - (CTX.pi / 2 + CTX.asin(CTX.mpf("0.8")))) < tol
    assert abs(s.z_pole_up - CTX.mpf("0.2")) < tol
    assert abs(s.z_pole_down - CTX.mpf("1.8")) < tol
    assert abs(s.area_up - CTX.mpf("0.1")) < tol


def test_a_half_fraction_is_the_sliding_rings_symmetric_shape():
    """alpha = 1/2 reproduces ``solve`` (the mirror-symmetric system, the membrane sliding)
    to the working precision's 25 digits, with the tangent axial."""
    p = pn.solve_pinned("0.5", "0.7", "1/2", 25)
    s = rv.solve("area", "0.5", "0.7", 25)
    tol = CTX.mpf(10) ** -24
    for a, b in ((p.force, s.force), (p.energy, s.energy), (p.mu_up, s.mu),
                 (p.mu_down, s.mu), (p.z_pole_up, s.z_pole), (p.volume, s.volume)):
        assert abs(a - b) < tol * max(1, abs(b))
    assert abs(p.theta_ring - CTX.pi / 2) < tol


def test_mirror_symmetry_of_the_fraction():
    """alpha and 1 - alpha are one shape turned over: the same force and energy, the
    tensions and pole heights exchanged, Theta_ring -> pi - Theta_ring (two solves whose
    halves carry the small side in turn)."""
    a = pn.solve_pinned("0", "0.7", "0.3", 20, check_digits=False)
    b = pn.solve_pinned("0", "0.7", "0.7", 20, check_digits=False)
    tol = CTX.mpf(10) ** -18
    assert abs(a.force - b.force) < tol * abs(a.force)
    assert abs(a.energy - b.energy) < tol
    assert abs(a.mu_up - b.mu_down) < tol and abs(a.mu_down - b.mu_up) < tol
    assert abs(a.z_pole_up - b.z_pole_down) < tol
    assert abs(a.theta_ring + b.theta_ring - CTX.pi) < tol
    assert abs(a.mu_up - a.mu_down) > 0.1  # not trivially symmetric


def test_force_is_the_energy_derivative():
    """f0 = 8 pi dh_B/dr0 at fixed alpha (fixed area), by a central difference of three
    30-digit solves (step 1e-8: truncation ~1e-16, rounding ~1e-22)."""
    h = CTX.mpf("1e-8")
    r0 = CTX.mpf("0.7")
    energies = [pn.solve_pinned("0.5", CTX.nstr(r0 + k * h, 30), "0.3", 30,
                                check_digits=False).energy for k in (-1, 1)]
    f0 = pn.solve_pinned("0.5", "0.7", "0.3", 30, check_digits=False).force
    derivative = 8 * CTX.pi * (energies[1] - energies[0]) / (2 * h)
    assert abs(derivative - f0) < 1e-12 * abs(f0)


def test_trace_from_the_cut_sphere_agrees_with_a_solve():
    """The trace at fixed alpha starts at the exact sphere and reaches r0 = 0.3 (double
    precision, residuals < 1e-9); a point of it agrees with ``solve_pinned`` (a different
    path: the symmetric shape at that r0 continued in alpha) to 1e-9."""
    points, ending = pn.trace("0", "0.3", "0.3")
    assert ending == "reached"
    assert abs(points[0].r0 - pn.sphere_radius(0.3)) < 1e-15 and abs(points[0].force) < 1e-9
    assert all(p.residual < 1e-9 for p in points)
    assert all(abs(p.force - p.force_scaling) < 1e-7 * max(1, abs(p.force)) for p in points)
    mid = points[len(points) // 2]
    s = pn.solve_pinned("0", repr(mid.r0), "0.3", 15, check_digits=False)
    for k in ("force", "energy", "theta_ring", "mu_up", "mu_down"):
        assert abs(float(getattr(s, k)) - getattr(mid, k)) < 1e-9 * max(1, abs(getattr(mid, k)))


def test_inputs_checked():
    with pytest.raises(rv.InputError, match="area_fraction"):
        pn.solve_pinned("0", "0.5", "0", 15)
    with pytest.raises(rv.InputError, match="r0"):
        pn.solve_pinned("0", "0.9", "0.2", 15)  # 2 sqrt(0.2) = 0.894 < 0.9
    with pytest.raises(rv.InputError, match="r0_to"):
        pn.trace("0", "0.2", "0.95")


@pytest.mark.parametrize("extra", [
    ["--constraint", "volume", "--area-fraction", "0.3"],
    ["--constraint", "area", "--area-fraction", "1.5"],
    ["--constraint", "area", "--area-fraction", "x"],
    ["--constraint", "area", "--area-fraction", "0.3", "--branch", "sphere:1"],
])
def test_cli_bad_input_one_line_exit_2(extra):
    p = subprocess.run([sys.executable, "-m", "numerics.cli", "solve", "--cs", "0", "--r0",
                        "0.5", *extra], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr


def test_cli_json(capsys, tmp_path):
    out = tmp_path / "pinned.png"
    rc = cli.main(["solve", "--constraint", "area", "--cs", "0", "--r0", "0.6",
                   "--area-fraction", "0.1", "--dps", "16", "--json", "--plot", str(out)])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["converged"] and d["area_fraction"] == "0.1"
    assert CTX.mpf(d["energy"]) == 1 and float(d["correct_digits"]) >= 15
    assert d["force"] == "0.0" and out.stat().st_size > 10000


def test_every_digit_of_the_fraction_is_used():
    """The area fraction is read exactly: moving it by 1e-31 from the cut sphere's 0.1
    moves the force linearly (its response per unit alpha is that of a 1e-25 move to
    1e-5) -- a fraction rounded to a double would give a force of ~1e-14 or none."""
    f = {}
    for d in ("1e-31", "1e-25"):
        a = CTX.nstr(CTX.mpf("0.1") + CTX.mpf(d), 40)
        f[d] = pn.solve_pinned("0", "0.6", a, 40, check_digits=False).force / CTX.mpf(d)
    assert abs(f["1e-31"] / f["1e-25"] - 1) < 1e-5 and abs(f["1e-31"]) > 100


def test_the_halves_are_coupled_tension_law_and_tangential_balance():
    """Two laws that couple the halves (the dilation's force expression and H = 0 hold for
    each half on its own): dh_B/d alpha = (mu_down - mu_up)/2 (the envelope of the two
    area constraints; a central difference of 30-digit energies) and f0 cos Theta_ring =
    2 pi r0 (mu_down - mu_up) (the ring's force along the membrane holds the tension
    difference), at c_s = 0.5, r0 = 0.7, alpha = 0.3."""
    h = CTX.mpf("1e-8")
    e = [pn.solve_pinned("0.5", "0.7", CTX.nstr(CTX.mpf("0.3") + k * h, 30), 30,
                         check_digits=False).energy for k in (-1, 1)]
    s = pn.solve_pinned("0.5", "0.7", "0.3", 30, check_digits=False)
    law = (s.mu_down - s.mu_up) / 2
    assert abs((e[1] - e[0]) / (2 * h) - law) < 1e-12 * abs(law)
    balance = s.force * CTX.cos(s.theta_ring) - 2 * CTX.pi * CTX.mpf("0.7") * (
        s.mu_down - s.mu_up)
    assert abs(balance) < 1e-27 and abs(s.mu_down - s.mu_up) > 0.5
    assert s.residuals["tangential_balance"] < 1e-28


def test_the_two_half_jacobian_is_the_residuals_derivative():
    """The assembled Jacobian (each half's variational columns, the shared P0 and the
    ring angle, + for the upper half and - for the mirrored lower one) against central
    differences of the residual, and the working-precision one against the double."""
    import numpy as np
    from jacobians import central_jacobian

    from asymptotics.inputs import exact_real
    from numerics import linear

    y, lays = pn.symmetric_start(0.5, 0.7)
    y, lays = pn.continue_in_fraction(0.5, 0.7, 0.3, y, lays)
    system = pn._double_system(0.5, 0.7, 0.3, lays)
    J = linear.dense(system.jacobian(y))
    Jfd = central_jacobian(system, y)
    assert np.max(np.abs(J - Jfd)) < 1e-7 * np.max(np.abs(J))
    ctx, wp_system = pn.mp_system(*(exact_real(n, v) for n, v in (
        ("cs", "0.5"), ("r0", "0.7"), ("area_fraction", "0.3"))), y, lays, 20)
    Jw = np.array([[float(v) for v in row] for row in
                   wp_system.jacobian([ctx.mpf(v) for v in y])])
    assert np.max(np.abs(J - Jw)) < 1e-11 * np.max(np.abs(J))


def test_a_pinned_sweep(tmp_path):
    """``sweep --area-fraction``: each row is the pinned solve's (its own columns in CSV),
    cached and read back, drawn; a fixed-volume or out-of-reach sweep is one line."""
    from numerics.tools import sweep as sw

    rows = sw.sweep("area", "0", "0.6", "0.8", 2, 16, area_fraction="0.3",
                    cache_dir=tmp_path / "c", check_digits=False)
    s = pn.solve_pinned("0", "0.8", "0.3", 16, check_digits=False)
    assert [r["r0"] for r in rows] == ["0.6", "0.8"]
    assert rows[1]["force"] == s.to_dict()["force"] and rows[1]["area_fraction"] == "0.3"
    text = sw.render(rows, "csv")
    assert text.splitlines()[0].split(",")[:6] == ["constraint", "cs", "r0", "area_fraction",
                                                   "dps", "converged"]
    assert "tangential_balance" in text.splitlines()[0]
    cached = []
    again = sw.sweep("area", "0", "0.6", "0.8", 2, 16, area_fraction="0.3",
                     cache_dir=tmp_path / "c", check_digits=False,
                     progress=lambda i, n, r0, row, c: cached.append(c))
    assert again == rows and cached == [True, True]
    assert list(sw.table(rows)["force"]) == [float(r["force"]) for r in rows]
    for argv in (["--constraint", "volume", "--from", "0.5", "--to", "0.6"],
                 ["--constraint", "area", "--from", "0.5", "--to", "0.95"]):
        p = subprocess.run([sys.executable, "-m", "numerics.cli", "sweep", "--cs", "0",
                            "--area-fraction", "0.2", *argv, "--cache", str(tmp_path)],
                           capture_output=True, text=True, timeout=120)
        assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr


@pytest.mark.parametrize("cs,r0", [("0", "0.5"), ("1", "0.35"), ("1", "0.45")])
def test_pinned_spectrum_and_the_pinned_family_agree(cs, r0):
    """Two computations that share nothing but the shape: the second variation with each
    half's area held (``stability(..., ring="pinned")``, one more constraint on the odd
    m = 0 modes) and the pinned family's d^2 h_B / d alpha^2 at alpha = 1/2 (from
    mu_down - mu_up at alpha = 1/2 + 1e-6, ``solve_pinned``).  The sliding problem is the
    pinned one plus the transfer direction, so its odd m = 0 index is the pinned one plus
    one where d^2 h_B / d alpha^2 < 0 (Haynsworth's inertia additivity of the Schur
    complement), and one constraint interlaces the eigenvalues (Cauchy):
    sliding_1 <= pinned_1 <= sliding_2."""
    from numerics import stability as st

    shape = rv.solve("area", cs, r0, 20, check_digits=False)
    sliding = st.stability(shape, 0, count=2).sector(0, "odd")
    pinned = st.stability(shape, 0, count=2, ring="pinned").sector(0, "odd")
    assert sliding.eigenvalues[0] <= pinned.eigenvalues[0] <= sliding.eigenvalues[1]
    assert st.stability(shape, 0, count=2, ring="pinned").sector(0, "even").eigenvalues == \
        st.stability(shape, 0, count=2).sector(0, "even").eigenvalues
    near = pn.solve_pinned(cs, r0, "0.500001", 20, check_digits=False)
    curvature = (near.mu_down - near.mu_up) / CTX.mpf("1e-6")  # 2 d^2 h_B / d alpha^2
    assert abs(curvature) > 0.1
    assert sliding.index == pinned.index + (1 if curvature < 0 else 0)


def test_two_half_spectrum_of_the_symmetric_pinned_shape_is_both_parities():
    """The second variation on both halves (``pinned_stability``: the halves coupled at
    the ring by psi = 0 and psi' continuous, each half's area kept) knows no parity; on
    the symmetric shape (alpha = 1/2) its spectrum must be the union of the mirror-
    symmetric code's even and odd sectors with the pinned constraint (another
    discretisation: one half, parity conditions at the ring), m = 0 and 1."""
    import numpy as np

    from numerics import stability as st

    two = pn.pinned_stability(pn.solve_pinned("0", "0.5", "1/2", 20, check_digits=False),
                              1, count=4)
    one = st.stability(rv.solve("area", "0", "0.5", 20, check_digits=False), 1, count=4,
                       ring="pinned")
    for m in (0, 1):
        union = sorted(one.sector(m, "even").eigenvalues + one.sector(m, "odd").eigenvalues)
        got = np.array(two.sector(m, "none").eigenvalues)
        assert np.all(np.abs(got - union[:4]) < 1e-6 * np.abs(got)), (m, got, union)
    assert two.stable is True


def test_asymmetric_pinned_spectrum_converges():
    """alpha = 0.3, r0 = 0.5, c_s = 0: the two-half spectrum converges with the degree
    (errors < 1e-5 relative) and the shape is stable (m <= 1): the ring holds it."""
    s = pn.pinned_stability(pn.solve_pinned("0", "0.5", "0.3", 20, check_digits=False), 1,
                            count=3)
    for sec in s.sectors:
        assert all(e < 1e-5 * max(1, abs(v)) for v, e in zip(sec.eigenvalues, sec.errors))
    assert s.stable is True and s.sector(0, "none").eigenvalues[0] > 1


def test_cli_stability_of_a_pinned_shape(capsys):
    """``stability --area-fraction``: the two-half spectrum as JSON, one sector per m."""
    rc = cli.main(["stability", "--constraint", "area", "--cs", "0", "--r0", "0.5",
                   "--area-fraction", "0.3", "--m-max", "1", "--count", "2", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["ring"] == "pinned" and d["shape"]["area_fraction"] == "0.3"
    assert [s["parity"] for s in d["stability"]["sectors"]] == ["none", "none"]
    assert d["stability"]["stable"] is True
