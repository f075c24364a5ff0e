"""solve(): the sphere, consistency laws, precision agreement, the paper's printed values."""

import mpmath
import pytest

from numerics import InputError, ShootingError, solve
from numerics import _generated_shape as gen


def sphere_expectations(constraint, cs):
    """The sphere r0 = 1 from the equations themselves: kappa = 2 - c_s, P_R = 0 and
    H(equator) = 0 (generated Hamiltonian) fix the multiplier; h_B = kappa^2 a / 4."""
    ctx = mpmath.MPContext()
    ctx.dps = 60
    kappa = 2 - ctx.mpf(cs)
    q = lambda n, d: ctx.mpf(n) / d  # noqa: E731
    # H is linear in the multiplier: H = H(0) + lam * dH/dlam
    def H(lam):
        mu, p = (lam, 0) if constraint == "area" else (0, lam)
        return gen.hamiltonian(1, 0, ctx.pi / 2, kappa, 0, 0, 0, 0, 0, mu, p, ctx.mpf(cs),
                               ctx.sin, ctx.cos, q)[0]
    lam = -H(0) / (H(1) - H(0))
    return {"lam": lam, "energy": kappa**2 / 4, "ell_p": ctx.pi / 2}


@pytest.mark.parametrize("constraint", ["area", "volume"])
@pytest.mark.parametrize("cs", [-1, 0, 1, 2, 3])
def test_sphere_to_digits_asked(constraint, cs):
    dps = 30
    s = solve(constraint, cs, "1", dps=dps, check_digits=False)
    exp = sphere_expectations(constraint, cs)
    tol = mpmath.mpf(10) ** (-(dps - 1))
    lam = s.mu if constraint == "area" else s.p
    assert s.success and s.status == "converged"
    assert abs(s.theta_dot0 - 1) < tol
    assert abs(s.theta_ddot0) < tol
    assert abs(lam - exp["lam"]) < tol
    assert abs(s.energy - exp["energy"]) < tol
    assert abs(s.ell_p - exp["ell_p"]) < tol
    assert abs(s.area - 1) < tol and abs(s.volume - 1) < tol
    assert abs(s.z_pole - 1) < tol


def test_sphere_high_precision():
    s = solve("area", 1, "1", dps=100, check_digits=False)
    assert abs(s.theta_dot0 - 1) < mpmath.mpf(10) ** -99
    assert abs(s.energy - mpmath.mpf(1) / 4) < mpmath.mpf(10) ** -99


def test_dps30_and_dps60_agree():
    a = solve("area", 0, "0.5", dps=30, check_digits=False)
    b = solve("area", 0, "0.5", dps=60, check_digits=False)
    for k in ("theta_dot0", "theta_ddot0", "mu", "ell_p", "energy", "force", "volume"):
        x, y = getattr(a, k), getattr(b, k)
        assert abs(x - y) <= mpmath.mpf(10) ** -28 * max(1, abs(y)), k


@pytest.mark.parametrize("constraint,r0", [("area", "0.3"), ("area", "1.2"),
                                           ("volume", "0.4"), ("volume", "1.4")])
def test_two_force_expressions_agree(constraint, r0):
    """f0 = -4 pi r0 ddotTheta_0 (stress balance) equals the scaling relation (eq:phif0)."""
    s = solve(constraint, "0.5", r0, dps=30, check_digits=False)
    assert abs(s.force - s.force_scaling) < mpmath.mpf(10) ** -26 * max(1, abs(s.force))
    assert s.force != 0


def test_force_is_energy_derivative():
    """f0 = 8 pi dh_B/dr0, by a central difference with a Richardson step (error O(d^4))."""
    r0, d = mpmath.mpf("0.6"), mpmath.mpf("1e-4")
    h = {}
    for k in (-2, -1, 1, 2):
        h[k] = solve("area", 0, str(r0 + k * d), dps=30, check_digits=False).energy
    dh = (8 * (h[1] - h[-1]) - (h[2] - h[-2])) / (12 * d)
    f0 = solve("area", 0, str(r0), dps=30, check_digits=False).force
    assert abs(8 * mpmath.pi * dh - f0) < 1e-12 * abs(f0)


def test_correct_digits_reported():
    s = solve("volume", 0, "1.2", dps=20)
    assert s.success and s.correct_digits >= 19
    assert s.working_dps > 20


def test_paper_cylindrical_equator_area():
    """Paper (printed, rounded): dotTheta_0 = 0 near r0 = 0.845 for a = 1, c_s = 0."""
    lo = solve("area", 0, "0.84", dps=15, check_digits=False).theta_dot0
    hi = solve("area", 0, "0.85", dps=15, check_digits=False).theta_dot0
    assert lo < 0 < hi


def test_paper_cylindrical_equator_volume():
    """Paper (printed, rounded): dotTheta_0 = 0 near r0 = 0.8625 for v = 1, c_s = 0."""
    lo = solve("volume", 0, "0.86", dps=15, check_digits=False).theta_dot0
    hi = solve("volume", 0, "0.865", dps=15, check_digits=False).theta_dot0
    assert lo < 0 < hi


@pytest.mark.parametrize("constraint,r0", [("area", "0.001"), ("volume", "0.001"),
                                           ("area", "1.35"), ("volume", "1.6")])
def test_converges_at_dps30(constraint, r0):
    s = solve(constraint, 0, r0, dps=30)
    assert s.success, s.message
    assert s.correct_digits >= 27
    assert all(v < 1e-25 for k, v in s.residuals.items() if k != "force_agreement")


def test_max_constriction_trend_area():
    """r0 -> 0 with a = 1: f0/(4 pi) tends to a finite limit, h_B to that of two spheres of
    area 1/2 each (the limit values are derived in asymptotics; here only the trend)."""
    s2 = solve("area", 0, "0.01", dps=20, check_digits=False)
    s3 = solve("area", 0, "0.001", dps=20, check_digits=False)
    e2, e3 = abs(s2.energy - 2), abs(s3.energy - 2)
    assert e3 < e2 / 5


def test_profile_closes_at_the_pole():
    s = solve("area", 0, "0.7", dps=25, check_digits=False)
    top = s.profile(s.ell_p)
    pi = mpmath.MPContext()
    pi.dps = 40
    assert abs(top[0]) < 1e-24 and abs(top[2] - pi.pi) < 1e-24
    assert abs(top[1] - s.z_pole) < 1e-24
    assert abs(top[5] - s.area) < 1e-24  # the area integrated from the equator
    mid = s.profile.quantities(s.ell_p / 2)
    assert mid["energy_density"] >= 0


@pytest.mark.parametrize("kwargs,name", [
    (dict(constraint="bad"), "constraint"),
    (dict(r0=0), "r0"), (dict(r0=-1), "r0"), (dict(r0=1.5), "r0"),
    (dict(r0=float("nan")), "r0"), (dict(r0="abc"), "r0"),
    (dict(cs=float("inf")), "cs"), (dict(dps=14), "dps"), (dict(dps=1001), "dps"),
    (dict(dps=30.0), "dps"), (dict(max_iter=0), "max_iter"),
])
def test_bad_input_names_argument(kwargs, name):
    args = dict(constraint="area", cs=0, r0=0.5, dps=15)
    args.update(kwargs)
    with pytest.raises(InputError) as exc:
        solve(**args)
    assert exc.value.argument == name and name in str(exc.value)


def test_failure_is_reported_not_hidden():
    s = solve("area", 0, "0.5", dps=40, max_iter=1, throw=False, check_digits=False)
    assert not s.success and s.status in ("max_iterations", "not_converged")
    assert s.message
    with pytest.raises(ShootingError) as exc:
        solve("area", 0, "0.5", dps=40, max_iter=1, check_digits=False)
    assert exc.value.result.success is False


def test_global_precision_restored_after_error():
    before = mpmath.mp.prec
    with pytest.raises(ShootingError):
        solve("area", 0, "0.5", dps=40, max_iter=1, check_digits=False)
    assert mpmath.mp.prec == before


def test_folded_branch_and_the_curve_to_max_constriction():
    """c_s = 3, a = 1: the branch from the sphere folds twice (paper, printed and
    rounded: near r0 = 0.55 and 1.17, Table I) and then ends where its neck pinches off
    (r0 -> 0.928), so it never passes r0 = 0.4: the solve fails and says where it
    turned and which curve does reach r0 = 0.4.  That curve (branch="max_constriction")
    converges there."""
    from numerics import continuation as co

    path = co.follow_to("area", 3.0, 0.4)
    assert not path.success and path.folds == 2
    r_max = max(p[0] for p in path.path)
    assert 1.16 < r_max < 1.18  # sampled, not refined: the fold lies just above
    assert "after turning near 0.55, 1.2 (the steps where" in path.message
    s = solve("area", 3, "0.4", dps=20, check_digits=False, throw=False)
    assert not s.success and s.status == "continuation_failed"
    assert "--branch max_constriction" in s.message  # the form a CLI user types
    s = solve("area", 3, "0.4", dps=20, check_digits=False, branch="max_constriction")
    assert s.success and s.residuals["force_agreement"] < 1e-18


def test_first_passage_just_above_a_fold_is_not_stepped_over():
    """c_s = 3, a = 1: the sphere's curve turns at r0 = 0.550329 (refined by `branches`).
    A target a little above it was stepped over: one step went from 0.5586 round the
    fold to 0.5526 (both ends above r0 = 0.551), the walk missed the target and ran on
    to the closing neck.  Now a turning step near the target is shortened: each target
    is reached before the fold (no fold counted), the head unknown approaches its fold
    value monotonically (a solution past the fold would lie on the other side), and a
    target 3e-5 below the fold has no first passage.  Fixed volume alike."""
    from numerics import continuation as co

    heads = []
    for r0 in (0.552, 0.551, 0.5504, 0.55034):
        out = co.follow_to("area", 3.0, r0)
        assert out.success and out.folds == 0, (r0, out.message)
        heads.append(out.point.x[0])
    assert all(b > a for a, b in zip(heads, heads[1:])), heads
    out = co.follow_to("area", 3.0, 0.5503)
    assert not out.success and out.folds == 2
    # fixed volume, c_s = 2.5 (fold at 0.5000815): a step went round the fold and nearly
    # back (0.500481 -> 0.500418), its secant short in eta: the end's slope decides
    heads = []
    for r0 in (0.5005, 0.5001, 0.50009):
        out = co.follow_to("volume", 2.5, r0)
        assert out.success and out.folds == 0, (r0, out.message)
        heads.append(out.point.x[0])
    assert all(b > a for a, b in zip(heads, heads[1:])), heads


@pytest.mark.parametrize("constraint", ["area", "volume"])
def test_zero_quantities_of_the_sphere_print_as_zero(constraint):
    """At r0 = 1 the shape is the sphere: theta_ddot0 and the force are 0.  The solve's
    working precision leaves ~1e-39 there; printed at dps 30 that was 30 digits of noise
    (0.7.0: force 2.63081983509927975468611535744e-39).  Below the absolute accuracy
    10^-dps a value is zero at the digits asked for; the multiplier is not touched."""
    s = solve(constraint, "0.5", "1", dps=30, check_digits=False)
    d = s.to_dict()
    assert d["theta_ddot0"] == d["force"] == d["force_scaling"] == "0.0"
    lam = d["mu"] if constraint == "area" else d["p"]
    assert lam == ("0.375000000000000000000000000000" if constraint == "area"
                   else "-0.750000000000000000000000000000")  # c_s (2 - c_s)/2, -c_s (2 - c_s)


def test_force_scaling_is_the_derived_scaling_relation():
    """The solver's second force expression is eq:phif0, which the package derives by a
    dilation (asymptotics.limits.scaling_relation; verified against the printed form in
    the errata table): the derived expression at a solved shape's global quantities gives
    the solver's force_scaling, and the force."""
    sp = pytest.importorskip("sympy")
    from asymptotics import limits as lim

    s = solve("volume", "1.5", "0.7", 20, check_digits=False)
    lhs = lim.scaling_relation_lhs(*(sp.Float(str(q), 25) for q in (
        s.area, s.volume, s.total_mean_curvature, s.mu, s.p)), sp.Rational(3, 2))
    f0 = 4 * sp.pi * lhs / sp.Rational(7, 10)
    assert abs(float(f0 - sp.Float(str(s.force_scaling), 25))) < 1e-17
    assert abs(float(f0 - sp.Float(str(s.force), 25))) < 1e-15
