"""Long checks (pytest -m slow): the ranges of the solver issue at dps 30."""

import mpmath
import pytest

from numerics import solve


@pytest.mark.slow
@pytest.mark.parametrize("r0", ["0.001", "0.01", "0.1", "0.3", "0.6", "0.95", "1.05", "1.2",
                                "1.3", "1.38", "1.41"])
def test_fixed_area_range_dps30(r0):
    s = solve("area", 0, r0, dps=30)
    assert s.success and s.correct_digits >= 27, (s.status, s.correct_digits)


@pytest.mark.slow
@pytest.mark.parametrize("r0", ["0.001", "0.01", "0.1", "0.5", "0.95", "1.2", "1.5", "1.6",
                                "1.66"])
def test_fixed_volume_range_dps30(r0):
    s = solve("volume", 0, r0, dps=30)
    assert s.success and s.correct_digits >= 27, (s.status, s.correct_digits)
    assert s.z_pole > 0


@pytest.mark.slow
def test_self_contact_bracket_volume():
    """Paper (printed, rounded): self-contact near r0 = 1.66 for v = 1, c_s = 0."""
    a = solve("volume", 0, "1.66", dps=20, check_digits=False)
    b = solve("volume", 0, "1.665", dps=20, check_digits=False)
    assert a.z_pole > 0 > b.z_pole
    assert any("self-contact" in n for n in b.notes)


@pytest.mark.slow
def test_extreme_neck_area():
    s = solve("area", 0, "1e-5", dps=30)
    assert s.success
    assert abs(s.force / (4 * mpmath.pi) + 2 * mpmath.sqrt(2)) < 1e-3


@pytest.mark.slow
def test_dps200_sphere_neighbourhood():
    s = solve("area", 0, "0.9", dps=200, check_digits=False)
    assert s.success
    assert s.residuals["matching"] < 1e-195


@pytest.mark.slow
def test_disc_extreme_sqrt2_minus_1e_3():
    """Fixed area, r0 = sqrt(2) - 1e-3 (rho_D = 1.2e-3): converges at dps 30 (~5 min, 141 nodes)."""
    import math

    from asymptotics.predict import predict

    r0 = repr(math.sqrt(2) - 1e-3)
    s = solve("area", 0, r0, dps=30)
    assert s.success and s.correct_digits >= 27
    pred = predict("disc", "area", 0, r0, dps=30)
    rho = 1 / s.theta_dot0
    assert abs(s.mu / pred["mu"] - 1) < 2 * rho  # leading order, relative O(rho_D)


@pytest.mark.slow
def test_table_column_at_dps_30_is_checked_to_25_digits():
    """`derivations.tables --dps 30 --check` on one column (Table III, c_s = 2: the pole
    self-contact and the maximum-constriction closed forms): every cell agrees with the
    same column computed at dps 40 to at least 25 digits."""
    from derivations import tables

    col = tables.checked_column(tables.column_table3("2", 30), tables.column_table3("2", 40),
                                30)
    cells = {k: c for k, c in col.items() if isinstance(c, dict) and c["value"] is not None}
    assert len(cells) == 11
    for k, c in cells.items():
        assert c["digits_checked"] >= 25 and c["digits"] >= 25, (k, c)
