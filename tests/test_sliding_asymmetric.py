"""The free shape with unequal halves at the working precision and its stability (issue
26, part 2; numerics.branches.sliding_asymmetric): the pinned shape whose two tensions
agree, the membrane sliding through the ring.

Witnesses outside its construction: the double-precision two-half branch of
``asymmetric`` (another system: Theta = pi/2 imposed, the amplitude held, r0 free, one
shared multiplier), which must land on the same r0, energy and force; Theta at the ring =
pi/2 (not imposed); the sliding spectrum at alpha = 1/2 against the one-half code's two
parities; at the asymmetric shape the inertia law against the pinned family (the pinned
ring adds one constraint, so the sliding index is the pinned one plus one exactly where
h_B(alpha) at fixed r0 has a maximum); and the pitchfork's normal form, whose branch
eigenvalue is -2 times the symmetric shape's odd one as r0 -> r0*.
"""

from __future__ import annotations

import json
import subprocess
import sys

import mpmath
import pytest

import numerics as rv
from numerics.branches import asymmetric as am
from numerics.branches import pinned as pn
from numerics.branches import sliding_asymmetric as sa
from numerics.problem import InputError

CTX = mpmath.MPContext()
CTX.dps = 30
R0_STAR = 0.401651722  # fixed area, c_s = 1: docs/symmetry_breaking.md (double precision)


@pytest.fixture(scope="module")
def shape():
    return sa.solve_sliding_asymmetric(1, "0.38", 20)


def test_the_tensions_agree_and_the_tangent_is_axial(shape):
    """Converged with the digit check, mu_up = mu_down and Theta_ring = pi/2 to the
    working precision, the smaller half above, every residual at the tolerance."""
    assert shape.success and shape.correct_digits >= 19
    tol = CTX.mpf(10) ** -19
    assert abs(shape.mu_up - shape.mu_down) < tol
    assert abs(shape.theta_ring - CTX.pi / 2) < tol
    assert 0.05 < float(shape.alpha) < 0.5
    assert abs(shape.area_up - CTX.mpf(shape.alpha.at(CTX))) < tol
    assert shape.residuals["tension_difference"] < 1e-19


def test_the_double_two_half_branch_lands_on_it(shape):
    """``asymmetric.asymmetric_branch`` at this shape's amplitude (Q0 up - Q0 down)/2
    solves for r0: it must find 0.38, and the same energy, force and area fraction."""
    a = float((shape.Q0_up - shape.Q0_down) / 2)
    br = am.asymmetric_branch("area", 1, R0_STAR, [a * k / 8 for k in range(1, 9)],
                              compare=False)
    row = br["rows"][-1]
    assert row["converged"]
    assert abs(row["r0"] - 0.38) < 1e-10
    assert abs(row["energy"] - float(shape.energy)) < 1e-10
    assert abs(row["area_up"] - float(shape.alpha)) < 1e-10
    force = -2 * float(CTX.pi) * (row["Q0_up"] + row["Q0_down"])
    assert abs(force - float(shape.force)) < 1e-9 * abs(force)


def test_sliding_spectrum_at_half_is_the_one_half_codes_two_parities():
    """At alpha = 1/2 the two-half form with only the total area kept has the
    eigenvalues of the one-half code's even and odd sectors together."""
    p = pn.solve_pinned("0.5", "0.7", "0.5", 20)
    two = pn.pinned_stability(p, 1, ring="sliding", count=6)
    one = rv.solve("area", "0.5", "0.7", 20).stability(m_max=1, count=6)
    for sec in two.sectors:
        both = sorted(v for s in one.sectors if s.m == sec.m for v in s.eigenvalues)[:4]
        for a, b in zip(sec.eigenvalues[:4], both):
            assert abs(a - b) < 1e-6 * max(1, abs(b))


def test_inertia_law_at_the_unequal_shape(shape):
    """index(sliding) = index(pinned) + [d2 h_B/d alpha2 < 0] with the second derivative
    from dh_B/d alpha = (mu_down - mu_up)/2 of two pinned solves at alpha* +- 1e-4: here
    h_B(alpha) has a maximum, the asymmetric shape is a saddle (index 1), pinned it is
    stable."""
    sliding = pn.pinned_stability(shape, 1, ring="sliding")
    pinned = pn.pinned_stability(shape, 1, ring="pinned")
    a = CTX.mpf(shape.alpha.at(CTX))
    d = CTX.mpf("1e-4")
    slope = []
    for x in (a - d, a + d):
        s = pn.solve_pinned(1, "0.38", x, 20, check_digits=False)
        slope.append((s.mu_down - s.mu_up) / 2)
    second = (slope[1] - slope[0]) / (2 * d)
    assert second < 0
    assert pinned.index == 0 and sliding.index == pinned.index + 1
    assert sliding.sectors[0].index == 1  # the m = 0 sector


@pytest.mark.parametrize("r0", ["0.4"])
def test_pitchfork_exchange_of_stability(r0):
    """Near r0* (r0* - r0 = 1.7e-3) the unequal shape's lowest m = 0 eigenvalue is -2
    times the symmetric shape's lowest odd one (the pitchfork's normal form
    x (e - x^2): f' = e on the symmetric branch, -2 e on the other), to 5 %: the
    symmetric shape is stable below r0*, the shapes with unequal halves are the saddles
    between it and the one past r0*."""
    s = sa.solve_sliding_asymmetric(1, r0, 20, check_digits=False)
    lam_asym = pn.pinned_stability(s, 0, ring="sliding").sectors[0].eigenvalues[0]
    sym = rv.solve("area", 1, r0, 20, check_digits=False).stability(m_max=0)
    lam_sym = next(sec for sec in sym.sectors if sec.parity == "odd").eigenvalues[0]
    assert lam_sym > 0 > lam_asym
    assert abs(lam_asym / lam_sym + 2) < 0.1


def test_sliding_refused_for_unequal_tensions():
    p = pn.solve_pinned(1, "0.38", "0.3", 15, check_digits=False)
    with pytest.raises(InputError, match="ring"):
        pn.pinned_stability(p, 0, ring="sliding")
    with pytest.raises(InputError, match="ring"):
        pn.pinned_stability(p, 0, ring="free")


def test_far_from_the_pitchfork_it_finds_the_cut_sphere():
    """At r0 = 0.6 (c_s = 1; r0* = 0.40) the scan's root is the other family of free
    shapes with unequal halves: the unit sphere cut at the latitude z = 0.8, alpha =
    1/10 (r0 = 2 sqrt(alpha (1 - alpha))), with zero force and the tangent not axial --
    to the 20 digits asked (an exact solution the solver does not know)."""
    s = sa.solve_sliding_asymmetric(1, "0.6", 20)
    tol = CTX.mpf(10) ** -19
    assert s.success and s.correct_digits >= 19
    assert abs(s.alpha.at(CTX) - CTX.mpf("0.1")) < tol
    assert abs(s.force) < tol and abs(s.energy - CTX.mpf("0.25")) < tol
    assert abs(s.theta_ring - (CTX.pi / 2 + CTX.asin(CTX.mpf("0.8")))) < tol
    assert any("cut at a latitude" in n for n in s.notes)


def test_none_in_the_scan_says_so(monkeypatch):
    """With the scan stopped at alpha = 0.3 there is no root at r0 = 0.6: an error that
    says so, not the symmetric shape passed off as unequal."""
    monkeypatch.setattr(sa, "SCAN_END", 0.3)
    r = sa.solve_sliding_asymmetric(1, "0.6", 15, check_digits=False, throw=False)
    assert not r.success and r.status == "continuation_failed"
    assert "no sliding shape with unequal halves" in r.notes[0]


def test_cli_solve_and_stability_of_unequal_halves(capsys):
    """``--branch unequal_halves``: the JSON says which ring, the shape's computed
    fraction, and the spectrum with the membrane sliding (index 1 here)."""
    from numerics import cli

    rc = cli.main(["solve", "--constraint", "area", "--cs", "1", "--r0", "0.38", "--branch",
                   "unequal_halves", "--dps", "16", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["converged"] and d["ring"] == "sliding ring, unequal halves"
    assert abs(float(d["area_fraction"]) - 0.365559992742) < 1e-11
    rc = cli.main(["stability", "--constraint", "area", "--cs", "1", "--r0", "0.38",
                   "--branch", "unequal_halves", "--m-max", "0", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["ring"] == "sliding" and d["stability"]["index"] == 1


@pytest.mark.parametrize("extra", [
    ["--constraint", "volume"],
    ["--constraint", "area", "--area-fraction", "0.3"],
    ["--constraint", "area", "--kappa", "20kT", "--radius", "10um"],
])
def test_cli_bad_input_one_line_exit_2(extra):
    p = subprocess.run([sys.executable, "-m", "numerics.cli", "solve", "--cs", "1", "--r0",
                        "0.38", "--branch", "unequal_halves", *extra], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 2, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr


def test_the_extended_jacobian_is_the_residuals_derivative():
    """The alpha column (the area targets) and the tension row against central
    differences of the extended residual, double and working precision."""
    import numpy as np
    from jacobians import central_jacobian

    from asymptotics.inputs import exact_real
    from numerics import linear

    y, lays = sa.double_start(1.0, 0.38)
    system = sa.SlidingSystem(pn._double_system(1.0, 0.38, y[-1], lays))
    J = linear.dense(system.jacobian(y))
    assert J.shape == (len(y), len(y))
    Jfd = central_jacobian(system, y)
    assert np.max(np.abs(J - Jfd)) < 1e-7 * np.max(np.abs(J))
    ctx, p = pn.mp_system(exact_real("cs", 1), exact_real("r0", "0.38"), y[-1], y, lays, 20)
    Jw = np.array([[float(v) for v in row] for row in
                   sa.SlidingSystem(p).jacobian([ctx.mpf(v) for v in y])])
    assert np.max(np.abs(J - Jw)) < 1e-11 * np.max(np.abs(J))


@pytest.mark.parametrize("name", ["cs", "r0"])
def test_every_digit_of_the_inputs_is_used(name):
    """c_s and r0 perturbed by 1e-20 relative (invisible to their double views) at 30
    digits: force, energy and the computed area fraction move linearly (tests/leaks.py)."""
    from leaks import check_moves

    def f(cs, r0):
        s = sa.solve_sliding_asymmetric(cs, r0, 30, check_digits=False)
        return {"force": s.force, "energy": s.energy, "alpha": s.alpha.at(CTX)}

    check_moves(f, {"cs": "1", "r0": "0.38"}, name, ("force", "energy", "alpha"), 30,
                e=20, digits=26)
