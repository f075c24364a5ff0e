"""Every entry point that returns working-precision numbers sees every digit of its real
inputs (issue 24): each input perturbed at ~10^-(dps-5) relative, below the resolution of
its double view, moves each output by the finite-difference sensitivity times the
perturbation (``tests/leaks.py``).  An input rounded to a double on the way, or a
cancellation, fails here; a re-solve at more digits through the same code would not see
either.  The branch studies (folds, events, crossings, the contact, limit shapes) and the
tables' cells are checked in ``tests/test_leaks_branches.py``."""

import pytest
from leaks import check_moves, perturbed

from asymptotics import predict as pr
from asymptotics.inputs import exact_real
from numerics import solve
from numerics.tools import sweep as sw

DPS = 25
SOLVE_KEYS = ("theta_dot0", "theta_ddot0", "ell_p", "energy", "force", "z_pole", "c_pole")


def test_perturbed_inputs_are_exact():
    assert perturbed("0.5", 1, 25) == "0.5" + "0" * 24 + "5"  # 0.5 + 5e-26
    assert perturbed("2.732", 2, 20) == "2.73200000000000000005464"
    assert perturbed("2^(4/3)", 1, 20) == "(2^(4/3))*(1+1e-20)"
    # the double view does not see the perturbation; the exact value does
    assert float(exact_real("x", perturbed("0.5", 1, 25))) == 0.5
    assert exact_real("x", perturbed("0.5", 1, 25)).fraction != exact_real("x", "0.5").fraction


def _solve(constraint, cs, r0, dps=DPS):
    s = solve(constraint, cs, r0, dps, check_digits=False)
    d = s.to_dict()
    d["lam"] = d["mu"] if constraint == "area" else d["p"]
    return d


@pytest.mark.parametrize("constraint, cs, r0", [
    ("area", "0.3", "0.7"), ("volume", "1.5", "1.2"), ("area", "2^(4/3)", "0.9")])
@pytest.mark.parametrize("name", ["cs", "r0"])
def test_solve_sees_every_digit(constraint, cs, r0, name):
    check_moves(lambda cs, r0: _solve(constraint, cs, r0), {"cs": cs, "r0": r0}, name,
                SOLVE_KEYS + ("lam",), DPS)


def test_solve_sees_every_digit_of_a_numpy_or_fraction_input():
    """A Fraction r0 and a numpy c_s reach the working precision exactly: the solve at
    Fraction(7, 10) equals the solve at "0.7" to the last digit, and np.float64(0.3) is 0.3
    (the decimal it prints), not its binary value."""
    from fractions import Fraction

    import numpy as np

    a = _solve("area", np.float64(0.3), Fraction(7, 10))
    b = _solve("area", "0.3", "0.7")
    assert all(a[k] == b[k] for k in SOLVE_KEYS)


def _predict(regime, constraint, cs, r0, dps=DPS):
    return pr.predict(regime, constraint, cs, r0, dps)


@pytest.mark.parametrize("regime, constraint, cs, r0, keys", [
    ("neck", "area", "0.7", "0.01", ("theta_dot0", "theta_ddot0", "energy", "force", "mu")),
    ("neck", "volume", "0.7", "0.01", ("theta_dot0", "theta_ddot0", "energy", "force", "p")),
    ("disc", "area", "0.4", "1.41", ("theta_dot0", "theta_ddot0", "energy", "force", "mu",
                                     "rho_D", "z_pole")),  # ell_p = sqrt 2 at this order
    ("sphere", "area", "0.7", "1.01", ("theta_dot0", "theta_ddot0", "energy", "force", "mu",
                                       "ell_p", "z_pole")),
    ("sphere", "volume", "0.7", "0.99", ("theta_dot0", "theta_ddot0", "energy", "force", "p",
                                         "ell_p", "z_pole")),
])
def test_asymptotic_predictions_see_every_digit(regime, constraint, cs, r0, keys):
    for name in ("r0", "cs"):
        ks = [k for k in keys if not (name == "r0" and regime == "neck" and k in (
            "energy", "force", "mu", "p", "ell_p"))  # the neck's leading order: r0-free
              # z_pole: first order, c_s-free; theta_dot0 = 1/rho_D, rho_D(r0): c_s enters
              # at (r0 - sqrt2)^3 only, below this test's resolution
              and not (name == "cs" and regime == "disc" and k in (
                  "z_pole", "theta_dot0", "rho_D"))]
        # c_s enters the disc limit at its second order: seen at r0 = 1.3 (relative
        # sensitivities ~1e-2), not at 1.41 (~1e-5 for mu)
        at = "1.3" if (name, regime) == ("cs", "disc") else r0
        check_moves(lambda cs, r0: _predict(regime, constraint, cs, r0),
                    {"cs": cs, "r0": at}, name, ks, DPS)


def test_near_sphere_coefficients_see_every_digit():
    keys = ("stiffness", "theta_dot0_slope", "theta_ddot0_slope", "lambda1", "energy_eps2")
    for constraint in ("area", "volume"):
        check_moves(lambda cs, c=constraint: pr.near_sphere(c, cs, DPS), {"cs": "0.7"}, "cs", keys,
                    DPS)


def test_asymptotic_profiles_see_every_digit():
    def neck(cs, r0):
        return pr.neck_profile("area", cs, r0, "1.5", DPS)

    for name in ("cs", "r0"):
        check_moves(neck, {"cs": "0.7", "r0": "0.02"}, name, ("r", "z", "Theta"), DPS)

    def sphere(cs, r0):
        p = pr.sphere_profile("volume", cs, r0, ["0.6"], DPS)
        return {k: v[0] for k, v in p.items()}

    for name in ("cs", "r0"):
        check_moves(sphere, {"cs": "0.7", "r0": "1.02"}, name, ("r", "z", "Theta"), DPS)


def test_the_dense_profile_sees_every_digit_of_r0_and_ell():
    def at(r0, ell="0.8"):
        s = solve("area", "0.3", r0, DPS, check_digits=False)
        q = s.profile(ell)
        return {"r": q.r, "z": q.z, "Theta": q.Theta}

    check_moves(at, {"r0": "0.7"}, "r0", ("r", "z", "Theta"), DPS)
    check_moves(at, {"r0": "0.7", "ell": "0.8"}, "ell", ("r", "z", "Theta"), DPS)


def test_sweep_rows_see_every_digit_of_their_ends():
    """The sweep's ends are solved at the r0 given, every digit (they were formatted with
    12 digits); the row echoes it."""
    def rows(r_from, r_to="0.75"):
        out = sw.sweep("area", "0.3", r_from, r_to, 2, DPS, check_digits=False,
                       cache_dir=None)
        return out[0]

    got = rows("0.50000000000000000001234")
    assert got["r0"] == "0.50000000000000000001234"
    check_moves(rows, {"r_from": "0.5"}, "r_from", SOLVE_KEYS, DPS)


def test_the_check_fails_on_an_input_rounded_to_a_double(monkeypatch):
    """The check can fail: with the solver's exact input conversion replaced by one that
    goes through float() (the leak of 0.7.0), the solve does not move with r0."""
    from numerics import solver as sv

    exact = sv.exact_value
    monkeypatch.setattr(sv, "exact_value", lambda ctx, v: exact(ctx, float(v)))
    with pytest.raises(AssertionError, match="did not move"):
        check_moves(lambda cs, r0: _solve("area", cs, r0), {"cs": "0.3", "r0": "0.7"}, "r0",
                    ("energy",), DPS)
