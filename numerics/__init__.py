"""High-precision shapes of fluid vesicles deformed by a rigid equatorial ring.

``solve`` is the entry point; it imports neither SymPy nor matplotlib (the
shape equations and pole series come from the generated module
``numerics._generated_shape``).  The layers below and above it:
``docs/design.md``.
"""

import importlib as _importlib
import warnings as _warnings

from .problem import InputError
from .result import MESSAGES, Shape, ShootingError
from .solver import guard_digits, solve
from .support.version import __version__

# Moved in 0.6.0 (issue 15: the layers as folders); the old names work for one release.
_MOVED = {"sweep": "numerics.tools.sweep", "bench": "numerics.tools.bench",
          "limit_checks": "numerics.tools.limit_checks", "refine": "numerics.branches.refine",
          "limit_shapes": "numerics.branches.limit_shapes"}


def __getattr__(name):
    if name in _MOVED:
        _warnings.warn(f"numerics.{name} has moved to {_MOVED[name]}; the old name goes in "
                      "0.7.0", DeprecationWarning, stacklevel=2)
        return _importlib.import_module(_MOVED[name])
    raise AttributeError(f"module 'numerics' has no attribute {name!r}")


__all__ = ["solve", "Shape", "ShootingError", "InputError", "MESSAGES", "guard_digits",
           "__version__"]
