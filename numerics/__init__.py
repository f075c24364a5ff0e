"""High-precision shapes of fluid vesicles deformed by a rigid equatorial ring.

``solve`` is the entry point; it imports neither SymPy nor matplotlib (the
shape equations and pole series come from the generated module
``numerics._generated_shape``).  The layers below and above it:
``docs/design.md``.

The names below load their modules on first use (PEP 562): ``import numerics`` itself
costs nothing, so that the command line can catch a Ctrl-C during its imports
(``numerics.cli.main``) instead of printing a traceback.
"""

from __future__ import annotations

import importlib

from .support.signals import held_interrupts
from .support.version import __version__

__all__ = ["solve", "Shape", "ShootingError", "InputError", "MESSAGES", "guard_digits",
           "__version__"]

_FROM = {"solve": "entry", "guard_digits": "solver", "Shape": "result",
         "ShootingError": "result", "MESSAGES": "result", "InputError": "problem"}


def __getattr__(name):
    # every lazy import of the package comes here (``from . import dop853`` too): with
    # Ctrl-C held while numpy, scipy, numba, mpmath load (numerics.support.signals)
    if name in _FROM:
        with held_interrupts():
            value = getattr(importlib.import_module(f".{_FROM[name]}", __name__), name)
        globals()[name] = value  # once: later lookups do not come here
        return value
    try:  # a submodule not imported yet: numerics.solver, numerics.branches, ...
        with held_interrupts():
            return importlib.import_module(f".{name}", __name__)
    except ModuleNotFoundError as exc:
        if exc.name != f"{__name__}.{name}":
            raise
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None


def __dir__():
    return sorted(set(globals()) | set(_FROM))
