import mpmath
import pytest


@pytest.fixture(autouse=True)
def global_precision_unchanged():
    """No public call may change mpmath's global precision (checked after every test)."""
    before = (mpmath.mp.prec, mpmath.mp.dps)
    yield
    assert (mpmath.mp.prec, mpmath.mp.dps) == before


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    """Each test's default cache is its own folder: the tests run in parallel
    (pytest-xdist) and none reads what another wrote."""
    monkeypatch.setenv("RINGVESICLE_CACHE", str(tmp_path / "default-cache"))
