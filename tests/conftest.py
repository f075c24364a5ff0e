import contextlib
import hashlib
import os

import mpmath
import pytest


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config):
    """On every core when pytest-xdist is installed (as ``-n auto --dist loadfile``),
    unless the command line says otherwise (``-n 0``, ``-p no:xdist``); serially
    without it.  (``-n auto`` in addopts made plain ``pytest`` fail where xdist was
    missing.)"""
    if not config.pluginmanager.hasplugin("xdist") or hasattr(config, "workerinput"):
        return  # no xdist, or a worker (its options come from the controller)
    if config.option.numprocesses is None:
        config.option.numprocesses = "auto"
        if config.option.dist == "no":
            config.option.dist = "loadfile"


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


@pytest.fixture(scope="session")
def shared_cache(tmp_path_factory):
    """One cache directory for the whole run, shared by every pytest-xdist worker: the
    traces the tests share (area c_s = 3 in six files) are traced once and read back
    (the run cache is keyed by the inputs and the code digest, like any user's)."""
    base = tmp_path_factory.getbasetemp()
    root = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    path = root / "shared-cache"
    path.mkdir(exist_ok=True)
    return path


@contextlib.contextmanager
def _locked(path):
    """An exclusive lock on ``path`` (another worker asking for the same trace waits for
    it, then reads it from the cache); no lock where fcntl is missing."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover  (not Linux/macOS)
        yield
        return
    with open(path, "w") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


@pytest.fixture(scope="session")
def shared_trace(shared_cache):
    """``trace(constraint, cs, refine=False, dps=15)``: ``branches.trace_branches`` with
    its continuation runs from the session's shared cache (a fresh ``BranchSet`` each
    call; with ``refine`` the refinements are computed each time)."""
    from numerics import branches
    from numerics import problem as pb

    def trace(constraint, cs, refine=False, dps=15):
        name = hashlib.sha256(f"{constraint} {pb.exact_real('cs', cs).key}".encode())
        with _locked(shared_cache / f"{name.hexdigest()[:16]}.lock"):
            return branches.trace_branches(
                constraint, cs, dps=dps, refine=refine,
                runs_cache=branches.shared_runs(constraint, cs, shared_cache))
    return trace
