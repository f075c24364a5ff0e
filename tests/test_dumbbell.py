"""The dumbbell question (issue 26): the symmetric two-sphere limit and membrane transfer.

``asymptotics.dumbbell`` predicts the transfer mode's Rayleigh quotient lambda_transfer
= 3 sqrt2 c_s - 9 sqrt2 r0 (fixed area) and 6 c_s - 3 2^(2/3) c_s^2/4 - 6 2^(2/3) r0
(fixed volume); at c_s = 0 it is the lowest odd m = 0 eigenvalue's leading term.  The
witness is the second variation computed on the solved shapes (``numerics.stability``:
a different method, the whole meridian, no asymptotics).
"""

from __future__ import annotations

import math

import pytest
import sympy as sp

import numerics as rv
from asymptotics import dumbbell as db
from numerics import stability as st


def _odd(constraint, cs, r0):
    shape = rv.solve(constraint, cs, r0, dps=20, check_digits=False)
    sec = st.stability(shape, m_max=0, count=1).sector(0, "odd")
    return sec.eigenvalues[0], sec.errors[0]


def test_the_derived_transfer_quotients():
    """The closed forms (SymPy): the pair's O(1) curvature and the neck's O(r0) one."""
    a, v = db.transfer("area"), db.transfer("volume")
    c, r = db.cs, db.r0
    assert sp.simplify(a["lambda_transfer"] - (3 * sp.sqrt(2) * c - 9 * sp.sqrt(2) * r)) == 0
    two23 = sp.Integer(2) ** sp.Rational(2, 3)
    assert sp.simplify(v["lambda_transfer"] - (6 * c - 3 * two23 * c**2 / 4 - 6 * two23 * r)) == 0


@pytest.mark.parametrize("constraint", ["area", "volume"])
def test_the_symmetric_dumbbell_is_unstable_at_cs0(constraint):
    """c_s = 0: the lowest odd eigenvalue over r0 tends to the derived -9 sqrt2 (fixed
    area) or -6 2^(2/3) (fixed volume).  Measured lambda/r0 at r0 = 2e-3 and 1e-3, the
    next term fitted as c r0 ln r0 (the residuals fall like it: 0.95, 0.57, 0.28, 0.16 at
    r0 = 1e-2, 5e-3, 2e-3, 1e-3, fixed area), extrapolated: within 0.3 %."""
    pts = [(r, _odd(constraint, 0, str(r))) for r in (2e-3, 1e-3)]
    for _r, (lam, err) in pts:
        assert lam < -50 * err  # negative beyond its discretisation error: unstable
    (r1, (l1, _)), (r2, (l2, _)) = pts
    g1, g2 = r1 * math.log(r1), r2 * math.log(r2)
    slope = (l1 / r1 - l2 / r2) / (g1 - g2)
    limit = l2 / r2 - slope * g2
    want = float(db.transfer(constraint)["lambda_cs0_per_r0"])
    assert limit == pytest.approx(want, rel=3e-3), (limit, want)


@pytest.mark.parametrize("constraint, cs", [("area", "1"), ("area", "-1"), ("volume", "1"),
                                            ("volume", "-1")])
def test_the_transfer_quotient_bounds_the_odd_eigenvalue(constraint, cs):
    """c_s != 0: the pair's energy depends on the split at O(1): stable for c_s > 0,
    unstable for c_s < 0 (the sign of lambda_transfer is the sign of the eigenvalue), and
    lambda_transfer is an upper bound (a trial mode; the shapes relax below it)."""
    lam, err = _odd(constraint, cs, "0.01")
    bound = float(db.transfer(constraint)["lambda_transfer"].subs({db.cs: sp.Rational(cs),
                                                                    db.r0: sp.Rational(1, 100)}))
    assert math.copysign(1, lam) == math.copysign(1, bound) == math.copysign(1, float(cs))
    assert lam < bound and abs(lam - bound) < 0.15 * abs(bound), (lam, bound)


@pytest.mark.parametrize("constraint", ["area", "volume"])
def test_the_stability_boundary_near_the_origin(constraint):
    """The transfer quotient vanishes at c_s* = 3 r0 (fixed area), 2^(2/3) r0 (fixed
    volume): at r0 = 5e-3 the odd eigenvalue changes sign between 0.9 c_s* and 1.1 c_s*
    (measured zero 4.3 % and 3.6 % below c_s*; 7 % and 6 % at r0 = 1e-2)."""
    k = float(db.transfer(constraint)["critical_cs_per_r0"])
    assert k == pytest.approx(3 if constraint == "area" else 2 ** (2 / 3))
    r0 = 5e-3
    lo, _ = _odd(constraint, repr(0.9 * k * r0), str(r0))
    hi, _ = _odd(constraint, repr(1.1 * k * r0), str(r0))
    assert lo < 0 < hi, (lo, hi)
