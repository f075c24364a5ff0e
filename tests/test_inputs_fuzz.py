"""Input validation under random and adversarial values (no solves: validation only)."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from asymptotics.inputs import MIN_R0
from numerics import InputError
from numerics.problem import CONSTRAINTS, MAX_DPS, MIN_DPS, SQRT2, check_inputs

values = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(),
                   st.text(max_size=8), st.none(), st.booleans())


@settings(max_examples=400, deadline=None)
@given(constraint=st.one_of(st.sampled_from(CONSTRAINTS), st.text(max_size=6)), cs=values,
       r0=values, dps=st.one_of(st.integers(-5, 2000), st.floats(), st.text(max_size=3)))
def test_validation_accepts_exactly_the_documented_domain(constraint, cs, r0, dps):
    try:
        c, csf, r0f, d = check_inputs(constraint, cs, r0, dps)
    except InputError as exc:
        assert exc.argument in ("constraint", "cs", "r0", "dps")
        assert exc.argument in str(exc)
        return
    assert c in CONSTRAINTS
    assert math.isfinite(csf) and math.isfinite(r0f) and r0f >= MIN_R0
    assert c != "area" or r0f < SQRT2
    assert isinstance(d, int) and MIN_DPS <= d <= MAX_DPS
