"""The second variation and the stability spectrum (issue 26, part 1).

Witnesses independent of the derivation: the energy of explicitly perturbed surfaces
computed by quadrature (curvature from numerically differentiated coordinates, volume
from the divergence theorem), the sphere's spectrum in closed form (Legendre modes, and
the secular equation of the modes that the ring's constraint mixes), and the
conventions checked by the first variation vanishing on computed equilibria.
"""

from math import exp, lgamma, log

import numpy as np
import pytest
from numpy.polynomial import legendre as leg
from scipy.optimize import brentq

import numerics as rv
from numerics import _generated_stability as sg
from numerics import problem as pb
from numerics import stability as st


@pytest.fixture(scope="module")
def shapes():
    cases = {"sphere": ("area", 0, "1"), "area": ("area", "0.5", "0.7"),
             "volume": ("volume", 1, "1.2"), "neck": ("area", 0, "0.5")}
    return {k: rv.solve(*v, dps=20, check_digits=False) for k, v in cases.items()}


# -- the explicitly perturbed surface ---------------------------------------------------
def _surface_lagrangian(shape, psi, m, eps, n_ell=64, n_phi=None):
    """L = E_bend + mu A - p V of the half surface X0 + eps psi(ell) cos(m phi) N, by
    quadrature: Gauss-Legendre in ell (coordinates differentiated as their Legendre
    interpolant), the trapezoid rule in phi (differentiated by FFT); the volume is
    (1/3) int X . nu (the boundary, the ring, stays in the plane z = 0)."""
    n_phi = n_phi or 4 * m + 8
    prof = shape.profile
    ctx = prof.ctx
    x, wq = leg.leggauss(n_ell)
    ell_p = float(prof.ell_p)
    ells = [prof.ell_p / 2 * (1 + ctx.mpf(float(v))) for v in x]
    states = [prof(e) for e in ells]
    r = np.array([float(y.r) for y in states])
    z = np.array([float(y.z) for y in states])
    th = np.array([float(y.Theta) for y in states])
    ell = (x + 1) * ell_p / 2
    w = psi(ell)
    phi = 2 * np.pi * np.arange(n_phi) / n_phi
    cw = np.cos(m * phi)
    # the displacement eps psi cos(m phi) along N = sin(Theta) e_r - cos(Theta) e_z
    R = r[:, None] + eps * (w * np.sin(th))[:, None] * cw[None, :]
    Zc = z[:, None] - eps * (w * np.cos(th))[:, None] * cw[None, :]
    X = np.stack([R * np.cos(phi)[None, :], R * np.sin(phi)[None, :], Zc], axis=-1)

    V = leg.legvander(x, n_ell - 1)
    coef = np.linalg.solve(V, X.reshape(n_ell, -1))
    d1 = leg.legval(x, leg.legder(coef, 1)).T * (2 / ell_p)
    d2 = leg.legval(x, leg.legder(coef, 2)).T * (2 / ell_p) ** 2
    Xl, Xll = d1.reshape(X.shape), d2.reshape(X.shape)
    k = np.fft.fftfreq(n_phi, 1 / n_phi)
    if n_phi % 2 == 0:
        k[n_phi // 2] = 0
    dphi = lambda A: np.real(np.fft.ifft(1j * k[None, :, None] * np.fft.fft(A, axis=1),  # noqa: E731
                                         axis=1))
    Xf, Xlf = dphi(X), dphi(Xl)
    Xff = dphi(Xf)
    E, F, G = (np.sum(a * b, axis=-1) for a, b in ((Xl, Xl), (Xl, Xf), (Xf, Xf)))
    nu = np.cross(Xf, Xl)
    g = E * G - F**2
    Lb, Mb, Nb = (np.sum(a * nu, axis=-1) for a in (Xll, Xlf, Xff))
    kk = -(G * Lb - 2 * F * Mb + E * Nb) / g**1.5
    cs, mu, p = float(prof.cs), float(shape.mu), float(shape.p)
    dens = 0.5 * (kk - cs) ** 2 * np.sqrt(g) + mu * np.sqrt(g) - p * np.sum(X * nu, -1) / 3
    weights = wq[:, None] * (ell_p / 2) * (2 * np.pi / n_phi)
    return float(np.sum(weights * dens))


def _richardson(D, eps):
    """D(0) from D(eps), D(2 eps), D(4 eps) for D even in eps (two Richardson levels:
    the eps^2 and eps^4 terms removed)."""
    d1, d2, d4 = D(eps), D(2 * eps), D(4 * eps)
    r1, r2 = (4 * d1 - d2) / 3, (4 * d2 - d4) / 3
    return (16 * r1 - r2) / 15


def _form(shape, psi, dpsi, ddpsi, m, n=200):
    """2 pi int Q_m[psi] d ell over the half meridian, from the generated coefficients
    (the full form and the split form r (delta k)^2 / 2 + R)."""
    base = st.BaseShape(shape.profile, shape.mu, shape.p, shape.constraint)
    disc = st.Discretisation(base, n)
    ell = (disc.x + 1) * disc.ell_p / 2
    der = (psi(ell), dpsi(ell), ddpsi(ell))
    args = disc._args(m)
    full = sum(np.asarray(c) * der[i] * der[j]
               for (i, j), c in zip(sg.PAIRS, sg.quadratic_coefficients(*args)))
    dk = sum(np.asarray(d) * der[i] for i, d in enumerate(sg.curvature_change_coefficients(*args)))
    split = disc.r / 2 * dk**2 + sum(np.asarray(c) * der[i] * der[j] for (i, j), c in
                                     zip(sg.PAIRS, sg.remainder_coefficients(*args)))
    return (2 * np.pi * float(np.sum(disc.weights * full)),
            2 * np.pi * float(np.sum(disc.weights * split)))


def _test_functions(ell_p):
    """(name, psi, psi', psi''): psi(0) = 0 (the ring), psi = psi' = 0 at the pole (any
    m); 'even' also psi'(0) = 0."""
    P = np.polynomial.Polynomial
    t = P([0, 1])
    polys = {"even": t**2 * (ell_p - t) ** 2 * (1 + t),
             "odd": t * (ell_p - t) ** 2 * (1 - t / 3)}
    return [(name, p, p.deriv(), p.deriv(2)) for name, p in polys.items()]


@pytest.mark.parametrize("case", ["area", "volume"])
@pytest.mark.parametrize("m", [0, 1, 2])
def test_quadratic_form_is_the_energy_of_perturbed_surfaces(shapes, case, m):
    """d^2 L/d eps^2 / 2 of X0 + eps psi cos(m phi) N by quadrature (Richardson over eps,
    2 eps) agrees with the quadratic form to 1e-7 relative; the phi average of cos^2 is
    1/2 for m > 0."""
    shape = shapes[case]
    avg = 1.0 if m == 0 else 0.5
    for name, f, df, ddf in _test_functions(float(shape.profile.ell_p)):
        full, split = _form(shape, f, df, ddf, m)
        assert split == pytest.approx(full, rel=1e-10)
        L0 = _surface_lagrangian(shape, f, m, 0.0)

        def second(eps, f=f, L0=L0):
            return (_surface_lagrangian(shape, f, m, eps) +
                    _surface_lagrangian(shape, f, m, -eps) - 2 * L0) / (2 * eps**2)
        # roundoff of the difference ~1e-16 / eps^2
        witness = _richardson(second, 5e-3)
        assert witness == pytest.approx(avg * full, rel=1e-7, abs=1e-9), (name, m)


def test_first_order_energy_of_perturbed_surfaces_vanishes(shapes):
    """The witness's first-order term, (L(eps) - L(-eps)) / (2 eps) for m = 0 and an even
    test function, is zero on an equilibrium; and with the tension off by 1e-3 it is
    not (so the check can fail)."""
    shape = shapes["area"]
    _, f, _, _ = _test_functions(float(shape.profile.ell_p))[0]
    def first(s, eps):
        return (_surface_lagrangian(s, f, 0, eps) - _surface_lagrangian(s, f, 0, -eps)) / (
            2 * eps)

    def richardson(s):
        return _richardson(lambda eps: first(s, eps), 2.5e-3)

    assert abs(richardson(shape)) < 1e-8

    class Off:
        profile, p, constraint = shape.profile, shape.p, shape.constraint
        mu = shape.mu + 1e-4
    assert abs(richardson(Off)) > 1e-6


def test_first_variation_vanishes_on_equilibria(shapes):
    """The derived first variation (a0 - a1' + a2'' = the normal shape equation) is zero
    on every computed shape, for every admissible m = 0 test function."""
    for shape in shapes.values():
        assert st.first_variation_residual(shape) < 1e-9


# -- the sphere in closed form -----------------------------------------------------------
def _legendre_lambda(l):  # noqa: E741
    """Hessian eigenvalue of Y_lm on the unit sphere, c_s = 0, mu = p = 0 (Helfrich,
    Z. Naturforsch. 28c, 693 (1973)): (l - 1) l (l + 1) (l + 2)."""
    return (l - 1) * l * (l + 1) * (l + 2)


def _secular_root(m, lmin):
    """Lowest eigenvalue of the sphere's modes even about the equator (l - m even) with
    the ring's constraint psi(equator) = 0 (and l = 0 removed: the area): the root of
    sum_l P_l^m(0)^2 / (N_l (lambda_l - x)) = 0 between lambda_lmin and lambda_lmin+2."""
    def weight(l):  # noqa: E741  P_l^m(0)^2 / int (P_l^m)^2, l - m even
        lp = lgamma(l + m + 1) - l * log(2) - lgamma((l + m) // 2 + 1) - lgamma((l - m) // 2 + 1)
        ln = log(2) + lgamma(l + m + 1) - log(2 * l + 1) - lgamma(l - m + 1)
        return exp(2 * lp - ln)
    ls = np.arange(lmin, 400000, 2)
    wts = np.array([weight(int(v)) for v in ls[:2000]])
    # the tail: weight_l -> 2/(pi l) (2 l + 1)/2 / ... summed in closed form is below 1e-12
    lam = _legendre_lambda(ls[:2000].astype(float))
    f = lambda x: float(np.sum(wts / (lam - x)))  # noqa: E731
    return brentq(f, _legendre_lambda(lmin) + 1e-9, _legendre_lambda(lmin + 2) - 1e-9,
                  xtol=1e-13)


def test_sphere_odd_sectors_are_the_legendre_modes(shapes):
    """Modes odd about the equator (l - m odd) vanish on the ring: the spectrum is
    (l - 1) l (l + 1) (l + 2); the m = 0 zero mode is the translation along the axis
    (the ring exerts no force on the sphere), so the sphere is marginal (stable None)."""
    s = st.stability(shapes["sphere"], m_max=3)
    for m in range(4):
        got = s.sector(m, "odd").eigenvalues[:3]
        want = [_legendre_lambda(deg) for deg in range(m + 1, m + 7, 2)]
        assert np.allclose(got, want, rtol=1e-7, atol=1e-6), (m, got, want)
    assert s.sector(0, "odd").uncertain == 1 and s.stable is None


def test_sphere_even_sectors_solve_the_secular_equation(shapes):
    s = st.stability(shapes["sphere"], m_max=3)
    for m in range(4):
        lmin = 2 if m == 0 else m
        want = _secular_root(m, lmin)
        got = s.sector(m, "even").eigenvalues[0]
        assert got == pytest.approx(want, rel=1e-8), m


# -- the constricted shapes ---------------------------------------------------------------
def test_constricted_shape_is_unstable_to_sliding_through_the_ring(shapes):
    """At fixed area, c_s = 0, r0 = 0.5 the mirror-symmetric shape has one negative
    eigenvalue, odd about the ring's plane with m = 0: the vesicle slides through the
    ring (towards the undeformed sphere with the ring at a latitude of radius r0, which
    is an equilibrium with zero force).  Every other sector is positive."""
    s = st.stability(shapes["neck"], m_max=2)
    assert s.sector(0, "odd").index == 1 and s.index == 1 and s.stable is False
    assert s.sector(0, "odd").eigenvalues[0] == pytest.approx(-4.6109110, rel=1e-6)
    for sec in s.sectors:
        if (sec.m, sec.parity) != (0, "odd"):
            assert sec.index == 0 and sec.eigenvalues[0] > 1


def test_stability_inputs(shapes):
    with pytest.raises(pb.InputError, match="m_max"):
        st.stability(shapes["sphere"], m_max=-1)
    with pytest.raises(pb.InputError, match="max_degree"):
        st.stability(shapes["sphere"], max_degree=4)
    with pytest.raises(pb.InputError, match="shape"):
        st.stability(object())


@pytest.mark.slow
def test_regenerate_and_compare():
    from derivations import generate_stability

    with open(sg.__file__) as fh:
        assert fh.read() == generate_stability.render()


# -- the command line ----------------------------------------------------------------------
def test_stability_command(capsys):
    import json

    from numerics.cli import main

    assert main(["stability", "--constraint", "area", "--cs", "0", "--r0", "0.5", "--m-max",
                 "1", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["stability"]["index"] == 1 and d["stability"]["stable"] is False
    odd = [s for s in d["stability"]["sectors"] if (s["m"], s["parity"]) == (0, "odd")][0]
    assert odd["index"] == 1 and float(odd["eigenvalues"][0]) == pytest.approx(-4.6109110,
                                                                              rel=1e-6)
    # digits as the error allows (+ one guard), not every digit of a double
    assert len(odd["eigenvalues"][0].lstrip("-").replace(".", "")) <= 9
    assert main(["stability", "--constraint", "area", "--cs", "0", "--r0", "1.2"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("fixed area, c_s = 0, r0 = 1.2, branch sphere: stable, index 0")
    assert "m = 2 odd" in out


@pytest.mark.parametrize("argv, word", [
    (["--m-max", "21"], "--m-max"), (["--count", "0"], "--count"),
    (["--max-degree", "8"], "--max-degree"), (["--cs", "x"], "--cs")])
def test_stability_command_bad_input(capsys, argv, word):
    from numerics.cli import main

    base = {"--constraint": "area", "--cs": "0", "--r0": "0.5"}
    args = ["stability"]
    for k, v in base.items():
        if k not in argv:
            args += [k, v]
    try:
        code = main(args + argv)
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and word in err and len(err.strip().splitlines()) == 1


# -- folds ------------------------------------------------------------------------------------
def _lowest_even_axisymmetric(par, v, max_degree=64):
    """The lowest even m = 0 eigenvalue of the shape at x_k = v (r0 free) and its r0."""
    from numerics import shooting as sh
    from numerics.profile import Profile

    r0, _q, y = par.solve(v, par.guess(v))
    system = par.base.at_r0(r0)
    x, _ = sh.FixedUnknownSystem(par.base, par.k, v).split(y)
    ev = system.evaluate(x)
    prof = Profile(par.ctx, system, x, par.wp, ev.totals)
    lam = x[pb.X_LAM]
    mu, p = (lam, 0) if system.constraint == "area" else (0, lam)
    base = st.BaseShape(prof, mu, p, system.constraint)
    disc = st.Discretisation(base, 2 * max_degree + 16)
    degrees = [d for d in st.DEGREES if d <= max_degree]
    values, errors, _d = st._sector(disc, 0, "even", degrees, 1)
    return float(values[0]), float(errors[0]), r0


@pytest.mark.slow  # 20 s: a continuation run and a secant of working-precision shapes
def test_even_axisymmetric_eigenvalue_vanishes_at_the_fold():
    """Fixed area, c_s = 3: on the sphere's curve the lowest even m = 0 eigenvalue is
    positive at the sphere and crosses zero where the curve turns (its minimum of r0,
    0.5503291081...): at a fold the linearised problem at fixed r0 has a solution, the
    Jacobi field.  The zero of the eigenvalue along the curve (secant in the head
    unknown x_k, r0 free) is where dr0/dx_k = 0, to 1e-7 in x_k (the eigenvalue's error
    is ~1e-9)."""
    from numerics.branches import refine, trace

    run = trace.trace_run("area", 3.0, -1)
    r = [q.r0 for q in run.points]
    i = next(j for j in range(1, len(r) - 1) if r[j] < r[j - 1] and r[j] < r[j + 1])
    k = refine._head_index(run.points[i - 1], run.points[i + 1])
    par = refine._Parametrised("area", 3, 20, run.points[i], k)
    for j in (i - 1, i, i + 1):
        par.solve(par.ctx.mpf(run.points[j].x[k]), par.y_of(run.points[j]))
    a, b = (par.ctx.mpf(run.points[j].x[k]) for j in (i - 1, i + 1))
    la, _, _ = _lowest_even_axisymmetric(par, a)
    lb, _, _ = _lowest_even_axisymmetric(par, b)
    assert la * lb < 0  # the eigenvalue changes sign across the fold
    for _ in range(8):  # secant on lambda(v)
        c = b - (b - a) * lb / (lb - la)
        lc, err, r_c = _lowest_even_axisymmetric(par, c)
        a, la, b, lb = b, lb, c, lc
        if abs(lc) < 10 * err:
            break
    assert abs(lc) < 1e-7
    h = par.ctx.mpf("1e-5")
    r_m = _lowest_even_axisymmetric(par, c - h)[2]
    r_p = _lowest_even_axisymmetric(par, c + h)[2]
    slope, curv = (r_p - r_m) / (2 * h), (r_p - 2 * r_c + r_m) / h**2
    assert abs(float(slope / curv)) < 1e-7  # the distance from c to the fold in x_k
    assert float(r_c) == pytest.approx(0.5503291081335, abs=1e-12)  # branches' fold


def test_sphere_at_fixed_area_softens_at_cs_six(shapes):
    """The odd sectors of the sphere at fixed area, c_s = 2 and 6, are (l - 1)(l + 2)
    (l (l + 1) - c_s) (the form printed by Ou-Yang and Helfrich, Phys. Rev. A 39, 5280
    (1989), for the area-constrained sphere): the l = 2 mode softens at c_s = 6, where
    the near-sphere stiffness K, derived independently in asymptotics.near_sphere,
    vanishes too (the critical force of Solis-Cuevas and Vazquez-Montejo 2026)."""
    from asymptotics.predict import near_sphere

    for cs in (2, 6):
        s = st.stability(rv.solve("area", cs, "1", dps=20, check_digits=False), m_max=2)
        for m in range(3):
            got = s.sector(m, "odd").eigenvalues[:3]
            want = [(deg - 1) * (deg + 2) * (deg * (deg + 1) - cs)
                    for deg in range(m + 1, m + 7, 2)]
            assert np.allclose(got, want, rtol=1e-7, atol=1e-6), (cs, m, got)
    assert abs(float(near_sphere("area", "6", 15)["stiffness"])) < 1e-10


@pytest.mark.slow  # 10 s: a Brent iteration of solves and spectra
def test_odd_eigenvalue_vanishes_at_the_sphere():
    """Along the branch the lowest odd m = 0 eigenvalue changes sign at the sphere itself
    (r0 = 1, exactly: the translation along the axis), negative below (a constricting
    ring: the vesicle slides towards the sphere with the ring at a latitude), positive
    above; the refined crossing is 1 to the digits it claims."""
    from numerics.tools.stability_scan import sector_scan

    d = sector_scan("area", 0, ["0.98", "1.02"])
    (c,) = d["crossings"]
    assert c["refined"] and c["digits"] >= 6
    assert abs(c["r0"] - 1) < 10 ** -c["digits"]
    assert d["rows"][0]["eigenvalue"] < 0 < d["rows"][1]["eigenvalue"]


@pytest.mark.slow
def test_symmetry_breaking_crossing_is_resolved():
    """Fixed volume, c_s = 1: the odd eigenvalue is positive again at small r0; its zero
    between 0.5 and 0.6 is the same with the Legendre degree capped at 64 or at 128 and
    the shape at 20 or 30 digits, to the digits claimed."""
    from numerics.tools.stability_scan import sector_scan

    a = sector_scan("volume", 1, ["0.5", "0.6"], max_degree=64)["crossings"][0]
    b = sector_scan("volume", 1, ["0.5", "0.6"], max_degree=128, dps=30)["crossings"][0]
    digits = min(a["digits"], b["digits"])
    assert digits >= 6 and abs(a["r0"] - b["r0"]) < 2 * 10 ** -digits


def test_branch_spectra_mark_the_pieces(tmp_path):
    """``branches --stability``: on the curve through the sphere at fixed area, c_s = 0,
    every sampled point below r0 = 1 has index 1 (the odd m = 0 mode), every one above
    index 0; the sphere itself is unresolved (its marginal translation).  The branch
    diagram draws the points below 1 dashed (unstable), above solid."""
    from numerics.branches.spectra import branch_spectra
    from numerics.branches.store import traced_json

    data = traced_json("area", 0, refine=False, use_cache=False)
    out = branch_spectra(data, m_max=1, every=40)
    seen = 0
    for run in out["runs"]:
        for mk in run["marks"]:
            if abs(mk["r0"] - 1) < 1e-9:
                assert mk["index"] is None and "marginal" in mk["why"]
                continue
            assert mk["index"] == (1 if mk["r0"] < 1 else 0), mk
            assert mk["negative"] == (["m = 0 odd"] if mk["r0"] < 1 else [])
            seen += 1
        assert all(pc["index"] in (0, 1) for pc in run["pieces"])
    assert seen >= 4
    pytest.importorskip("matplotlib")
    from numerics import drawing

    data["stability"] = out
    path = tmp_path / "branches.png"
    drawing.draw_branch_diagram(data, path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for b, run in zip(data["branches"], out["runs"]):
        styles = drawing._point_styles(len(b["points"]), run["marks"])
        drawn = [(p["r0"], what) for p, what in zip(b["points"], styles)
                 if what is not None]  # None: nearest to the sphere's unresolved mark
        assert len(drawn) > len(styles) // 2
        assert all(what == ("unstable" if r0 < 1 else "stable") for r0, what in drawn)


# -- shapes without mirror symmetry ---------------------------------------------------------
def test_asymmetric_branch_leaves_where_the_odd_eigenvalue_vanishes():
    """Fixed volume, c_s = 1: the two-half shapes (tangent axial at the ring on both
    sides, curvature continuous, multiplier shared; numerics/branches/asymmetric.py)
    leave the symmetric curve exactly where the stability analysis puts the zero of the
    odd m = 0 eigenvalue -- two independent computations -- and the branch is a
    subcritical pitchfork: r0 - r0* ~ -a^2 (on the side where the symmetric shape is
    stable against odd modes), the energy above the symmetric shape's at the same r0 by
    ~a^4 (fitted slope), the membrane shared unequally between the halves."""
    from numerics.branches.asymmetric import asymmetric_branch
    from numerics.tools.stability_scan import _lowest

    amps = [1e-3, 2e-3, 4e-3, 8e-3, 1.6e-2, 3.2e-2, 6.4e-2]
    br = asymmetric_branch("volume", 1, "0.53766", amps)  # near the zero (docs/stability.md)
    r_star = br["r0_bifurcation"]
    assert br["singular_value_ratio"] < 1e-5 and br["message"] == "traced"

    def odd(r0):
        sec, _ = _lowest("volume", 1, repr(r0), 0, "odd", 20, "sphere", 96)
        return sec.eigenvalues[0], sec.errors[0]
    lam, err = odd(r_star)
    assert abs(lam) < 3 * err  # the odd eigenvalue vanishes where the branch leaves
    below, above = odd(r_star - 1e-6)[0], odd(r_star + 1e-6)[0]
    assert below > 3 * err and above < -3 * err  # and changes sign there
    cross = {"r0": r_star}
    rows = br["rows"]
    assert all(r["converged"] and r["dropped_residual"] < 1e-11 for r in rows)
    assert all(abs(r["volume"] - 1) < 1e-12 and r["r0"] < cross["r0"] for r in rows)
    assert all(r["area_down"] - r["area_up"] > 0.5 * r["amplitude"] for r in rows)
    a = np.array([r["amplitude"] for r in rows if r["amplitude"] >= 8e-3])
    gap = np.array([r["energy"] - r["energy_symmetric"] for r in rows
                    if r["amplitude"] >= 8e-3])
    assert np.all(gap > 0)
    slope = np.polyfit(np.log(a), np.log(gap), 1)[0]
    assert slope == pytest.approx(4, abs=0.1)


def test_odd_eigenvalue_vanishes_where_the_force_does():
    """Fixed area, c_s = 2: the ring's force vanishes on the branch near r0 = 0.4432 (a
    free shape that passes through the ring), and there the odd m = 0 eigenvalue
    vanishes too, with the odd m = 1 one (the tilts) -- its zero mode tilts the tangent
    at the ring (the free shape slides through it), so the two-half system with the
    tangent axial has no bifurcation there (its antisymmetric Jacobian is regular),
    unlike at a pitchfork."""
    from scipy.optimize import brentq

    from numerics.tools.stability_scan import _lowest

    def force(r0):
        return float(rv.solve("area", 2, repr(r0), 15, check_digits=False).force)
    r_f = brentq(force, 0.44, 0.45, xtol=1e-14)

    def odd(r0):
        sec, _ = _lowest("area", 2, repr(r0), 0, "odd", 20, "sphere", 96)
        return sec.eigenvalues[0], sec.errors[0]
    lam, err = odd(r_f)
    assert abs(lam) < 3 * err
    below, above = odd(r_f - 1e-5)[0], odd(r_f + 1e-5)[0]
    assert below * above < 0 and min(abs(below), abs(above)) > 3 * err
    from numerics.branches.asymmetric import asymmetric_branch

    br = asymmetric_branch("area", 2, r_f, [1e-3])
    assert br["singular_value_ratio"] > 1e-3 and br["rows"] == []
    # the tilts (odd m = 1) are zero modes with the translation where the force vanishes
    shape = rv.solve("area", 2, repr(r_f), dps=20, check_digits=False)
    tilt = st.stability(shape, 1, count=1).sector(1, "odd")
    assert abs(tilt.eigenvalues[0]) < 3 * tilt.errors[0] and tilt.errors[0] < 1e-5


def test_eigenvalues_converge_exponentially_with_the_degree(shapes):
    """The rate the method promises: on an analytic shape (fixed area, c_s = 0, r0 = 0.5)
    the Legendre-Galerkin eigenvalues converge exponentially -- the error against degree
    40 falls by a factor > e^0.8 per degree over 6..16 (fitted; measured ~e^1.1, five
    decades in ten degrees), where an algebraic rate would flatten."""
    s = shapes["neck"]
    disc = st.Discretisation(st.BaseShape(s.profile, s.mu, s.p, s.constraint), 160)
    degrees = np.arange(6, 17, 2)
    for m, parity in ((0, "odd"), (0, "even"), (1, "odd"), (2, "even")):
        ref = disc.eigenvalues(m, parity, 40)[0]
        err = [abs(disc.eigenvalues(m, parity, int(d))[0] - ref) for d in degrees]
        slope = np.polyfit(degrees, np.log(err), 1)[0]
        assert slope < -0.8, (m, parity, slope)
        assert err[-1] < 1e-6 * abs(ref)


@pytest.mark.slow  # 15 s: a continuation run and spectra at degree 192
def test_a_thin_neck_gets_an_element_of_its_own():
    """Fixed area, c_s = 3, on the sphere's curve just before its maximum of r0 (neck
    radius ~0.07): with the meridian split at the neck, degrees <= 64 give the lowest
    even and odd m = 0 eigenvalues that one Legendre series reaches only at degree 192
    (-23.3 and -263.6), within the errors claimed; one series capped at 64 does not."""
    from numerics.branches import trace
    from numerics.branches.spectra import point_shape

    run = trace.trace_run("area", 3.0, -1)
    r = [p.r0 for p in run.points]
    i = max(range(1, len(r) - 1), key=lambda k: r[k] if r[k] > 1.1 else 0)  # the fold
    p = run.points[i - 1]
    shape = point_shape("area", 3, {"r0": p.r0, "x": p.x, "nodes": list(p.layout.nodes),
                                    "s0": p.layout.s0})
    split = st.stability(shape, 0, max_degree=64, count=1)
    assert any("split" in n for n in split.notes)
    base = st.BaseShape(shape.profile, shape.mu, shape.p, "area")
    one = st.Discretisation(base, 2 * 192 + 16)
    for parity in ("even", "odd"):
        lam, err, _d = st._sector(one, 0, parity, [96, 128, 192], 1)
        sec = split.sector(0, parity)
        assert lam[0] < 0 and sec.eigenvalues[0] < 0
        assert abs(sec.eigenvalues[0] - lam[0]) < sec.errors[0] + err[0]
    capped = st.Discretisation(base, 2 * 64 + 16)
    lam, err, _d = st._sector(capped, 0, "even", [12, 16, 24, 32, 48, 64], 1)
    assert not lam[0] < -err[0]  # one series at <= 64 does not see the negative mode
