"""High-precision shapes of fluid vesicles deformed by a rigid equatorial ring.

``solve`` is the entry point; it imports neither SymPy nor matplotlib (the
shape equations and pole series come from the generated module
``numerics._generated_shape``).  The layers below and above it:
``docs/design.md``.
"""

from .problem import InputError
from .result import MESSAGES, Shape, ShootingError
from .solver import guard_digits, solve
from .support.version import __version__

__all__ = ["solve", "Shape", "ShootingError", "InputError", "MESSAGES", "guard_digits",
           "__version__"]
