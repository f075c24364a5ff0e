"""The on-disk cache (numerics.support.cache): keys carry the code digest, writes are
atomic, reads never fail on a missing or damaged entry; the version has one home."""

from __future__ import annotations

import pathlib
import re
import shutil

import numerics
from numerics.support import cache

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_version_has_one_home():
    text = (ROOT / "pyproject.toml").read_text()
    (version,) = re.findall(r'(?m)^version = "([^"]+)"$', text)
    assert numerics.__version__ == version
    # the citation file names the same version and the licence matches pyproject's
    cff = (ROOT / "CITATION.cff").read_text()
    assert re.findall(r"(?m)^version: (\S+)$", cff) == [version]
    assert "arXiv:2412.17940" in cff
    assert 'license = "MIT"' in text and "license: MIT" in cff
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")


def _digest_of(tree, monkeypatch):
    monkeypatch.setattr(cache, "_PACKAGE_ROOT", tree)
    return cache.code_digest.__wrapped__()


def test_an_edit_to_the_solver_changes_every_key(tmp_path, monkeypatch):
    """A code change without a version bump must not reuse cached results."""
    tree = tmp_path / "tree"
    for p in ("numerics", "asymptotics"):
        shutil.copytree(ROOT / p, tree / p, ignore=shutil.ignore_patterns("__pycache__"))
    before = _digest_of(tree, monkeypatch)
    assert before == _digest_of(tree, monkeypatch)  # deterministic
    assert before == cache.code_digest()  # the copy digests like the tree it came from
    f = tree / "numerics" / "shooting.py"
    f.write_text(f.read_text() + "\n# an edit\n")
    assert _digest_of(tree, monkeypatch) != before
    # the command line's text is not computing code: editing it keeps the keys
    f.write_text(f.read_text().replace("\n# an edit\n", ""))
    g = tree / "numerics" / "cli" / "parser.py"
    g.write_text(g.read_text() + "\n# help text edited\n")
    assert _digest_of(tree, monkeypatch) == before


def test_key_depends_on_every_input_and_the_sources(tmp_path):
    k = cache.key("x", {"r0": "0.5", "dps": 30})
    assert k == cache.key("x", {"dps": 30, "r0": "0.5"})  # field order does not matter
    assert k != cache.key("x", {"r0": "0.50", "dps": 30})  # reals are kept as their text
    assert k != cache.key("y", {"r0": "0.5", "dps": 30})
    src = tmp_path / "script.py"
    src.write_text("a = 1\n")
    k1 = cache.key("x", {}, sources=(src,))
    src.write_text("a = 2\n")
    assert cache.key("x", {}, sources=(src,)) != k1


def test_atomic_write_and_reads(tmp_path):
    f = tmp_path / "entry.json"
    assert cache.read_json(f) is None  # missing
    cache.atomic_write(f, '{"a": 1}')
    assert cache.read_json(f) == {"a": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["entry.json"]  # no temporary left
    f.write_text('{"a": ')  # damaged (not written by atomic_write): read as missing
    assert cache.read_json(f) is None


def test_prepare_refuses_a_directory_that_cannot_be_written(tmp_path):
    assert cache.prepare(tmp_path / "new" / "dir").is_dir()
    blocker = tmp_path / "file"
    blocker.write_text("")
    for bad in (blocker, blocker / "sub", pathlib.Path("/proc/ringvesicle-cache")):
        try:
            cache.prepare(bad)
        except OSError:
            continue
        raise AssertionError(f"prepare({bad}) accepted a path that cannot hold files")
