"""The problem's inputs (constraint, c_s, r0, dps): their ranges and validation.

The one statement of what a shape's inputs may be, shared by the expansions
(``asymptotics.predict``) and the numerics (``numerics.solve`` and everything
above it); standard library only, so either side imports it without pointing
up.  ``InputError`` names the argument and says expected versus got; the
command line turns it into one line and exit status 2 (``cli_line``).
"""

from __future__ import annotations

import math

CONSTRAINTS = ("area", "volume")
SQRT2 = math.sqrt(2.0)
MIN_DPS, MAX_DPS = 15, 1000
# The smallest ring radius the solver is measured to reach: at dps 30 both constraints
# converge down to r0 = 1e-16 (15 s and 25 s on the 2-core machine; guard digits
# 2 log10(1/r0)); at r0 = 1e-20 the double-precision continuation had not finished after
# 300 s (a neck far below double precision's resolution of a vesicle of size 1).
MIN_R0 = 1e-16
MAX_R0_VOLUME = 3.0  # fixed volume: beyond self-contact (r0 ~ 1.66) the profile self-intersects


class InputError(ValueError):
    """Bad input to a public entry point; the message names the argument."""

    def __init__(self, argument: str, expected: str, got):
        self.argument = argument
        self.expected = expected
        self.got = got
        super().__init__(f"{argument}: expected {expected}, got {got!r}")

    def cli_line(self, command: str) -> str:
        """The one line the command line prints for this error."""
        return (f"ringvesicle {command}: error: argument --{self.argument}: expected "
                f"{self.expected}, got {self.got!r}\n")


def _finite_real(name, value):
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(name, "a real number", value) from None
    if isinstance(value, bool) or not math.isfinite(x):
        raise InputError(name, "a finite real number", value)
    return x


def check_inputs(constraint, cs, r0, dps, min_r0: float = MIN_R0):
    """Validate the public inputs; returns them normalised (strings kept for r0, cs).
    ``min_r0``: the smallest r0 accepted (the solver's measured range by default; the
    expansions, which hold for any small r0, pass 0)."""
    if constraint not in CONSTRAINTS:
        raise InputError("constraint", "'area' or 'volume'", constraint)
    csf = _finite_real("cs", cs)
    r0f = _finite_real("r0", r0)
    if r0f <= 0:
        raise InputError("r0", "r0 > 0", r0)
    if r0f < min_r0:
        raise InputError("r0", f"r0 >= {min_r0:g} (the smallest ring radius the solver is "
                         "measured to reach; below it the neck expansion holds)", r0)
    if constraint == "area" and r0f >= SQRT2:
        raise InputError("r0", "r0 < sqrt(2) for fixed area (the disc limit)", r0)
    if constraint == "volume" and r0f > MAX_R0_VOLUME:
        raise InputError("r0", "r0 <= 3 for fixed volume (self-contact is near 1.66)", r0)
    if isinstance(dps, bool) or not isinstance(dps, int):
        raise InputError("dps", f"an integer in [{MIN_DPS}, {MAX_DPS}]", dps)
    if not MIN_DPS <= dps <= MAX_DPS:
        raise InputError("dps", f"an integer in [{MIN_DPS}, {MAX_DPS}]", dps)
    if abs(csf) > 50:
        raise InputError("cs", "|cs| <= 50", cs)
    return constraint, csf, r0f, dps
