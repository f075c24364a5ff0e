"""The architecture of docs/design.md ("The layers"), enforced: the import-linter
contracts of pyproject.toml hold on the tree, and break when an import points up."""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = ("asymptotics", "numerics", "derivations")


def lint(tree: pathlib.Path) -> subprocess.CompletedProcess:
    """import-linter on the packages under ``tree`` (first on the path; the editable
    install's finder comes after the path), with the contracts of ``tree/pyproject.toml``."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    code = ("import sys; from importlinter.cli import lint_imports; "
            "sys.exit(lint_imports(config_filename='pyproject.toml', no_cache=True, "
            "no_logo=True))")
    return subprocess.run([sys.executable, "-c", code], cwd=tree, env=env,
                          capture_output=True, text=True, timeout=300)


def scratch_tree(tmp_path) -> pathlib.Path:
    tree = tmp_path / "tree"
    tree.mkdir()
    shutil.copy(ROOT / "pyproject.toml", tree / "pyproject.toml")
    for p in PACKAGES:
        shutil.copytree(ROOT / p, tree / p, ignore=shutil.ignore_patterns("__pycache__"))
    return tree


def test_contracts_hold_on_the_tree(tmp_path):
    out = lint(scratch_tree(tmp_path))
    assert out.returncode == 0, out.stdout + out.stderr
    assert "0 broken" in out.stdout
    assert out.stdout.count("KEPT") >= 9  # every contract was checked


BREAKS = [
    # (file, the line appended, the contract it breaks)
    ("asymptotics/predict.py", "from numerics import problem as _pb  # noqa",
     "Packages point down"),
    ("numerics/shooting.py", "from . import solver as _sv  # noqa",
     "The layers of numerics point down"),
    ("numerics/branches/points.py", "from . import trace as _tr  # noqa",
     "Within the branch studies"),
    ("numerics/branches/trace.py", "from . import deflation as _df  # noqa",
     "Within the branch studies"),
    ("numerics/tools/sweep.py", "from ..cli import main as _main  # noqa",
     "The layers of numerics point down"),
    ("numerics/support/cache.py", "import numpy as _np  # noqa",
     "need only the standard library"),
    ("numerics/solver.py", "import sympy as _sp  # noqa", "numerics never imports SymPy"),
    ("numerics/tools/sweep.py", "import distributed as _d  # noqa",
     "Only the parallel executor imports Dask"),
]


@pytest.mark.parametrize("where, line, contract", BREAKS, ids=[b[0] for b in BREAKS])
def test_a_wrong_way_import_breaks_a_contract(tmp_path, where, line, contract):
    """A scratch copy of the tree with one import pointing up: the lint fails and names
    the broken contract."""
    tree = scratch_tree(tmp_path)
    f = tree / where
    f.write_text(f.read_text() + "\n\ndef _wrong():\n    " + line + "\n")
    out = lint(tree)
    assert out.returncode != 0
    broken = [ln for ln in out.stdout.splitlines() if " BROKEN" in ln]
    assert any(contract in ln for ln in broken), out.stdout
