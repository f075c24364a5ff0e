"""Physical units (issue 28, part 3): the parsers, and the conversions on the sphere,
whose reduced values are known in closed form (Eq. sphericalsol)."""

import json
import math

import pytest

import numerics as rv
from numerics.support import units as u

KT = u.BOLTZMANN * u.ROOM_TEMPERATURE


@pytest.mark.parametrize("text, joules", [
    ("20kT", 20 * KT), ("20 kBT", 20 * KT), ("8e-20J", 8e-20), ("80pNnm", 80e-21),
    ("80 pN nm", 80e-21), ("3zJ", 3e-21)])
def test_energies(text, joules):
    assert u.parse_energy(text) == pytest.approx(joules, rel=1e-15)


@pytest.mark.parametrize("text, metres", [
    ("10um", 1e-5), ("10 µm", 1e-5), ("10micron", 1e-5), ("500nm", 5e-7), ("0.01mm", 1e-5),
    ("1e-5m", 1e-5)])
def test_lengths(text, metres):
    assert u.parse_length(text) == pytest.approx(metres, rel=1e-15)


def test_temperatures():
    assert u.parse_temperature("310K") == 310
    assert u.parse_temperature("37C") == pytest.approx(310.15)
    assert u.parse_energy("1kT", temperature=310) == pytest.approx(u.BOLTZMANN * 310)


@pytest.mark.parametrize("parse, text, word", [
    (u.parse_energy, "20kJ", "kT, J"), (u.parse_energy, "-1kT", "positive"),
    (u.parse_length, "10 furlongs", "m, mm, um"), (u.parse_length, "um", "a length"),
    (u.parse_temperature, "-300C", "absolute zero"), (u.parse_temperature, "300F", "K or C")])
def test_bad_quantities(parse, text, word):
    with pytest.raises(u.UnitError, match=word):
        parse(text)


@pytest.mark.parametrize("constraint, cs", [("area", "1"), ("volume", "1"), ("area", "0")])
def test_the_sphere_in_physical_units(constraint, cs):
    """r0 = 1: no force; tension mu = c_s (1 - c_s/2) kappa / R^2 (fixed area) or pressure
    p = c_s (c_s - 2) kappa / R^3 (fixed volume); bending energy 8 pi (1 - c_s/2)^2 kappa
    -- 8 pi kappa = 502.65 k_B T at c_s = 0, kappa = 20 k_B T (the Helfrich sphere)."""
    c = float(cs)
    s = rv.solve(constraint, cs, "1", dps=15, check_digits=False)
    scale = u.Scale.parse("20kT", "10um")
    phys = scale.convert(s)
    kappa, R = 20 * KT, 1e-5
    assert abs(phys["force_pN"]) < 1e-12
    if constraint == "area":
        assert phys["tension_mN_per_m"] == pytest.approx(c * (1 - c / 2) * kappa / R**2 * 1e3,
                                                         rel=1e-12, abs=1e-20)
        assert phys["pressure_Pa"] == 0
    else:
        assert phys["pressure_Pa"] == pytest.approx(c * (c - 2) * kappa / R**3, rel=1e-12)
        assert phys["tension_mN_per_m"] == 0
    assert phys["energy_kT"] == pytest.approx(8 * math.pi * (1 - c / 2) ** 2 * 20, rel=1e-12)
    assert phys["ring_radius_um"] == pytest.approx(10)


def test_solve_command_line_units(capsys):
    from numerics.cli import main

    args = ["solve", "--constraint", "area", "--cs", "0", "--r0", "0.5", "--dps", "15",
            "--no-check"]
    assert main(args + ["--kappa", "20kT", "--radius", "10um", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    # f0 kappa / R_S in pN, to the 4 digits printed
    want = float(d["force"]) * 20 * KT / 1e-5 * 1e12
    assert d["physical"]["force_pN"] == pytest.approx(want, rel=1e-3)
    assert main(args) == 0
    assert "physical" not in capsys.readouterr().out  # the default output stays reduced
    for extra, word in ((["--kappa", "20kT"], "--radius"), (["--radius", "1um"], "--kappa"),
                        (["--kappa", "20kT", "--radius", "1 parsec"], "--radius"),
                        (["--temperature", "300K"], "--temperature")):
        assert main(args + extra) == 2
        err = capsys.readouterr().err
        assert word in err and len(err.strip().splitlines()) == 1


def test_sweep_command_line_units(capsys, tmp_path):
    """sweep --kappa --radius: every converged row gets the physical values (also for an
    r0 given as an expression), the CSV a column each; the cache keeps reduced rows."""
    from numerics.cli import main

    args = ["sweep", "--constraint", "volume", "--cs", "0", "--r0", "1,1.2", "--dps", "15",
            "--no-check", "--quiet", "--cache", str(tmp_path / "c"), "--kappa", "10kT",
            "--radius", "2um"]
    assert main(args) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    for row in rows:
        want = u.Scale.parse("10kT", "2um").convert(
            {k: float(row[k]) for k in ("r0", "force", "mu", "p", "energy")})
        for k, v in row["physical"].items():
            assert v == pytest.approx(want[k], rel=1e-3)
    assert rows[0]["physical"]["energy_kT"] == pytest.approx(8 * math.pi * 10, rel=1e-3)
    assert main(args + ["--out", str(tmp_path / "s.csv")]) == 0
    head = (tmp_path / "s.csv").read_text().splitlines()[0].split(",")
    assert "physical_pressure_Pa" in head and "force" in head
    for cached in (tmp_path / "c").rglob("*.json"):
        assert "physical" not in cached.read_text()
