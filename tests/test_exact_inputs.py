"""Real inputs keep every digit (asymptotics.inputs.ExactReal; issue 24): the grammar of
expressions, the Python number types, the double view, the cache key, the JSON echo, and
the errors that name the argument."""

import json
import pickle
import subprocess
import sys
from decimal import Decimal
from fractions import Fraction

import mpmath
import numpy as np
import pytest

from asymptotics.inputs import ExactReal, InputError, check_inputs, exact_real
from numerics import solve
from numerics.branches import store
from numerics.tools import sweep as sw


def _ctx(dps):
    ctx = mpmath.MPContext()
    ctx.dps = dps
    return ctx


@pytest.mark.parametrize("text, value", [
    ("2^(4/3)", lambda c: c.cbrt(16)), ("2**(4/3)", lambda c: c.cbrt(16)),
    ("2*sqrt(2)", lambda c: c.sqrt(8)), ("cbrt(16)", lambda c: c.cbrt(16)),
    ("pi/2", lambda c: c.pi / 2), ("-2^2", lambda c: c.mpf(-4)), ("2^-1", lambda c: c.mpf(0.5)),
    ("(1 - 4) / 2", lambda c: c.mpf(-1.5)), ("1E-25", lambda c: c.mpf(10) ** -25),
    ("2.73200000000000000001", lambda c: c.mpf(273200000000000000001) / 10**20),
])
def test_expressions_at_any_precision(text, value):
    """Each expression at 60 and 200 digits equals mpmath's own value to the last digit;
    its double view is the nearest double."""
    x = exact_real("cs", text)
    for dps in (60, 200):
        ctx = _ctx(dps + 20)
        want = value(ctx)
        got = x.at(_ctx(dps))
        assert abs(got - want) <= abs(want) * ctx.mpf(10) ** -(dps - 1)
    assert float(x) == float(value(_ctx(40)))


@pytest.mark.parametrize("value, text", [
    (np.float64(0.3), "0.3"), (np.float32(0.1), "0.1"), (np.array(0.25), "0.25"),
    (np.int64(4), "4"), (Decimal("1E-25"), "1E-25"), (Fraction(1, 3), "1/3"), (0.1, "0.1"),
    (3, "3"), (mpmath.mpf(0.5), "0.5"),
])
def test_python_numbers_read_as_what_they_print(value, text):
    """numpy scalars and 0-d arrays, Decimal, Fraction, float, int and mpf (its exact
    binary value) are accepted; 0.7.0 crashed on np.float64 in solve and raised
    TypeError on the others."""
    x = exact_real("r0", value)
    assert str(x) == text and x.key == exact_real("r0", text).key


def test_the_solve_takes_numpy_and_fractions():
    a = solve("area", np.float64(0.3), np.array(0.7), dps=15, check_digits=False)
    b = solve("area", Fraction(3, 10), Decimal("0.7"), dps=15, check_digits=False)
    assert a.to_dict()["energy"] == b.to_dict()["energy"] and a.to_dict()["r0"] == "0.7"


@pytest.mark.parametrize("bad, expected", [
    ("inf", "a finite real number"), ("1e400", "a finite real number"),
    ("2+", "expected more"), ("x", "unknown name"), ("sqrt(-1)", "negative"),
    ("1/0", "division by zero"), ("10^100000", "exponent"), ("__import__('os')", "unexpected"),
    (True, "a real number"), (np.array([1.0]), "a real number"), (1j, "a real number"),
    (None, "a real number"), ("(" * 80 + "1" + ")" * 80, "nested too deeply"),
])
def test_bad_inputs_name_the_argument(bad, expected):
    with pytest.raises(InputError) as err:
        exact_real("cs", bad)
    assert err.value.argument == "cs" and expected in str(err.value)


def test_equality_hash_and_pickling():
    a, b = exact_real("cs", "2.732"), exact_real("cs", "2.73200000000000000001")
    assert a == 2.732 and b == 2.732 and a != b  # with floats: the double view
    assert a == exact_real("cs", "2.7320") and a.key == "683/250"
    assert pickle.loads(pickle.dumps(b)).key == b.key  # Dask ships them whole
    assert isinstance(check_inputs("area", "2^(4/3)", "0.5", 30)[1], ExactReal)


def test_cache_keys_see_every_digit():
    """0.7.0 keyed a trace by repr(float(c_s)): a long c_s was served the double's."""
    def key(cs):
        return store.cache_key("area", cs, 30, True, store.TraceOptions(
            r_min=0.01, disc_gap=1e-3, neck_threshold=0.01))

    assert key("2.732") == key("2.7320") == key(2.732)
    assert key("2.73200000000000000001") != key("2.732")
    assert key("2^(4/3)") != key(2 ** (4 / 3))


def test_sweep_grid_is_exact():
    assert sw.grid("0.50000000000000000001234", "0.6", 3, 30) == [
        "0.50000000000000000001234", "0.55000000000000000000617", "0.6"]
    assert sw.grid("0.1", "0.2", 11, 15)[1:3] == ["0.11", "0.12"]
    thirds = sw.grid("0.1", "0.2", 4, 30)[1]
    assert thirds.startswith("0.1333333333") and len(thirds) >= 32  # dps + 10 digits


def test_command_line_expressions_and_their_echo():
    """`--cs "2^(4/3)"` is the exact constant; the JSON echoes the text; a bad expression
    is one line and exit status 2."""
    cmd = [sys.executable, "-m", "numerics.cli", "asymptotic", "--regime", "neck",
           "--constraint", "volume", "--r0", "0.01", "--dps", "30", "--json", "--cs"]
    out = subprocess.run(cmd + ["2^(4/3)"], capture_output=True, text=True, check=True)
    d = json.loads(out.stdout)
    assert d["cs"] == "2^(4/3)"
    # theta_dot0 = -1/r0 + c_s to 30 digits with the exact c_s
    ctx = _ctx(40)
    assert abs(ctx.mpf(d["theta_dot0"]) - (-100 + ctx.cbrt(16))) < ctx.mpf(10) ** -27
    bad = subprocess.run(cmd + ["2^(4/"], capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "--cs" in bad.stderr
