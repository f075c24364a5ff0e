"""Physical units for the reduced results (issue 28, part 3): standard library only.

The reduced quantities of the package are measured in the bending rigidity kappa (the
paper's k_B, an energy) and the radius R_S of the sphere of the same area (fixed area) or
volume (fixed volume):

    force    f0 = R_S F / kappa          ->  F     = f0 kappa / R_S
    tension  mu = R_S^2 sigma / kappa    ->  sigma = mu kappa / R_S^2
    pressure p  = R_S^3 P / kappa        ->  P     = p kappa / R_S^3
    energy   h_B = H_B / (8 pi kappa)    ->  H_B   = 8 pi kappa h_B
    length   r0 = R_0 / R_S              ->  R_0   = r0 R_S

``Scale(kappa, radius, temperature)`` holds the two scales (SI, floats: a physical
conversion has the few digits the material constants have, never the solve's dps);
``parse_energy("20kT")``, ``parse_length("10um")``, ``parse_temperature("310K")`` read
the command line's forms.  Results are given in pN, mN/m, Pa, k_B T (and J), um.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

BOLTZMANN = 1.380649e-23  # J/K, exact (SI 2019)
ROOM_TEMPERATURE = 298.15  # K, the default of --temperature

_NUMBER = r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)"
_LENGTHS = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "μm": 1e-6, "micron": 1e-6,
            "nm": 1e-9}


class UnitError(ValueError):
    """A physical quantity that cannot be read; the message says what is expected."""


def _split(text, what, positive=True):
    m = re.fullmatch(r"\s*" + _NUMBER + r"\s*([^\s\d].*?)?\s*", str(text))
    if not m:
        raise UnitError(f"expected {what}, got {text!r}")
    value = float(m.group(1))
    if not math.isfinite(value) or (positive and value <= 0):
        raise UnitError(f"expected a positive {what}, got {text!r}")
    return value, (m.group(2) or "")


def parse_temperature(text) -> float:
    """Kelvin from '310K', '310 K', '37C' or a bare number (kelvin)."""
    value, unit = _split(text, "a temperature such as 310K or 37C", positive=False)
    if unit in ("", "K"):
        if value <= 0:
            raise UnitError(f"expected a temperature above absolute zero, got {text!r}")
        return value
    if unit in ("C", "°C", "degC"):
        if value + 273.15 <= 0:
            raise UnitError(f"expected a temperature above absolute zero, got {text!r}")
        return value + 273.15
    raise UnitError(f"expected a temperature in K or C, got {text!r}")


def parse_energy(text, temperature: float = ROOM_TEMPERATURE) -> float:
    """Joules from '20kT' (or 'kBT', multiples of k_B T at ``temperature``), '8e-20J',
    '80 pN nm' or 'zJ'."""
    value, unit = _split(text, "an energy such as 20kT or 8e-20J")
    u = unit.replace(" ", "").replace("*", "").replace("·", "")
    factors = {"kT": BOLTZMANN * temperature, "kBT": BOLTZMANN * temperature,
               "k_BT": BOLTZMANN * temperature, "J": 1.0, "zJ": 1e-21, "pNnm": 1e-21}
    if u not in factors:
        raise UnitError(f"expected an energy in kT, J, zJ or pN nm, got {text!r}")
    return value * factors[u]


def parse_length(text) -> float:
    """Metres from '10um' (also 'µm', 'micron'), '500nm', '0.01mm', '1e-5m'."""
    value, unit = _split(text, "a length such as 10um or 500nm")
    if unit not in _LENGTHS:
        raise UnitError(f"expected a length in m, mm, um or nm, got {text!r}")
    return value * _LENGTHS[unit]


@dataclass(frozen=True)
class Scale:
    """The bending rigidity (J), the radius R_S (m) and the temperature (K)."""

    kappa: float
    radius: float
    temperature: float = ROOM_TEMPERATURE

    @classmethod
    def parse(cls, kappa, radius, temperature=None) -> Scale:
        t = ROOM_TEMPERATURE if temperature is None else parse_temperature(temperature)
        return cls(parse_energy(kappa, t), parse_length(radius), t)

    @property
    def kT(self) -> float:
        return BOLTZMANN * self.temperature

    def convert(self, shape) -> dict:
        """The physical values of a result -- a ``Shape`` (its attributes) or a mapping
        with r0, force, mu, p, energy as numbers -- with their units in the keys (floats:
        callers print 4 significant digits, the material constants have no more)."""
        k, R = self.kappa, self.radius

        def g(key):  # a reduced value as a double
            return float(shape[key] if isinstance(shape, dict) else getattr(shape, key))
        return {
            "kappa_kT": k / self.kT, "radius_um": R * 1e6, "temperature_K": self.temperature,
            "ring_radius_um": g("r0") * R * 1e6,
            "force_pN": g("force") * k / R * 1e12,
            "tension_mN_per_m": g("mu") * k / R**2 * 1e3,
            "pressure_Pa": g("p") * k / R**3,
            "energy_kT": 8 * math.pi * g("energy") * k / self.kT,
            "energy_J": 8 * math.pi * g("energy") * k,
        }


# key of Scale.convert -> (what it is, its unit), for the text output
UNITS = {"kappa_kT": ("bending rigidity", "k_B T"), "radius_um": ("R_S", "um"),
         "temperature_K": ("temperature", "K"), "ring_radius_um": ("ring radius", "um"),
         "force_pN": ("ring force", "pN"), "tension_mN_per_m": ("tension", "mN/m"),
         "pressure_Pa": ("pressure difference", "Pa"),
         "energy_kT": ("bending energy", "k_B T"), "energy_J": ("bending energy", "J")}
