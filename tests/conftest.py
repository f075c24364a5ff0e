import mpmath
import pytest


@pytest.fixture(autouse=True)
def global_precision_unchanged():
    """No public call may change mpmath's global precision (checked after every test)."""
    before = (mpmath.mp.prec, mpmath.mp.dps)
    yield
    assert (mpmath.mp.prec, mpmath.mp.dps) == before
