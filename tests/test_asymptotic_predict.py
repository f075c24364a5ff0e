"""Generated asymptotic functions: provenance, both number backends, no SymPy at run time."""

import subprocess
import sys

import mpmath
import numpy as np
import pytest

from asymptotics import _generated_asymptotic as gen
from asymptotics import predict as P


def test_generated_header_names_its_origin():
    assert "do not edit" in gen.__doc__
    assert "python -m derivations.generate_asymptotic" in gen.__doc__ and "SymPy" in gen.__doc__


@pytest.mark.slow  # ~5.5 min: SymPy regenerates the module (3 min of it the disc's third order)
def test_regenerate_and_compare():
    from derivations import generate_asymptotic

    with open(gen.__file__) as fh:
        assert fh.read() == generate_asymptotic.render()


def test_mpmath_and_numpy_agree_and_precision_is_honoured():
    t = np.array([0.0, 0.3, 2.0, 7.5])
    vals_np = gen.neck(t, 1.7, 0.4, P.numpy_functions())
    fn = P.MPFunctions(40)
    for i, tv in enumerate(t):
        vals_mp = gen.neck(fn.num(float(tv)), fn.num("1.7"), fn.num("0.4"), fn)
        for a, b in zip(vals_np, vals_mp):
            assert abs(float(a[i]) - float(b)) <= 1e-13 * max(1.0, abs(float(b)))
    # 40 digits really carried: the catenoid R0(2) = sqrt(5)
    r0_2 = gen.neck(fn.num(2), fn.num(1), fn.num(0), fn)[0]
    assert abs(r0_2 - fn.ctx.sqrt(5)) < fn.ctx.mpf(10) ** -39
    assert mpmath.mp.dps == 15


def test_max_constriction_values():
    fn = P.MPFunctions(30)
    area = dict(zip(gen.MC_NAMES, gen.max_constriction_area(fn.num(0), fn)))
    assert abs(area["energy"] - 2) < fn.ctx.mpf(10) ** -28  # two unit-energy spheres
    vol = dict(zip(gen.MC_NAMES, gen.max_constriction_volume(fn.num(0), fn)))
    assert abs(vol["radius"] ** 3 * 2 - 1) < fn.ctx.mpf(10) ** -28


def test_predict_inputs():
    from numerics import InputError

    with pytest.raises(InputError, match="regime"):
        P.predict("cusp", "area", 0, 0.1)
    with pytest.raises(InputError, match="constraint"):
        P.predict("disc", "volume", 0, 1.2)
    with pytest.raises(InputError, match="r0"):
        P.predict("neck", "area", 0, 1.5)
    with pytest.raises(InputError, match="r0"):
        P.predict("disc", "area", 0, 0.5)


def test_prediction_and_solve_load_no_sympy_or_matplotlib():
    code = ("import sys; from asymptotics.predict import predict; import numerics;"
            "predict('neck', 'area', 0, 0.01, 20); predict('disc', 'area', 0, 1.4, 20);"
            "from numerics import cli; cli.main(['asymptotic', '--regime', 'neck',"
            "'--constraint', 'area', '--cs', '0', '--r0', '0.01']);"
            "print('sympy' in sys.modules, 'matplotlib' in sys.modules)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip().splitlines()[-1] == "False False"


def test_printed_powers_after_a_division():
    """Regression: q/rho**2 was printed as q/(rho)*(rho) (= q)."""
    import sympy as sp

    from asymptotics import codegen

    rho = sp.Symbol("rho")
    src = codegen.namespace_function("f", "rho", [sp.Rational(1, 2) / rho**2], "test")
    ns = {}
    exec(src, ns)  # noqa: S102 -- generated from our own expression
    assert ns["f"](2.0, P.numpy_functions())[0] == 0.125
