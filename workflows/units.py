"""Quantities in study files: a bare number in the field's SI unit, or "<number> <unit>".

Only the handful of units an engineer writes in a study are known; anything else is
refused with the unit that was expected, so that "dp: 2 s" or "dp: 2 inch" cannot slip
through as 2 m. (A general unit library would be overkill for a dozen physical
dimensions, and none is among the pinned dependencies.)
"""

from __future__ import annotations

import math
import re

# SI unit of each dimension -> accepted spellings and their factor to SI.
UNITS: dict[str, dict[str, float]] = {
    "m": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "km": 1e3},
    "s": {"s": 1.0, "ms": 1e-3, "min": 60.0, "h": 3600.0},
    "m/s": {"m/s": 1.0, "cm/s": 1e-2, "mm/s": 1e-3, "km/h": 1 / 3.6},
    "m/s2": {"m/s2": 1.0, "m/s^2": 1.0, "m/s**2": 1.0},
    "m2/s": {"m2/s": 1.0, "m^2/s": 1.0, "mm2/s": 1e-6, "mm^2/s": 1e-6},
    "m3/s": {"m3/s": 1.0, "m^3/s": 1.0, "l/s": 1e-3, "L/s": 1e-3},
    "kg/m3": {"kg/m3": 1.0, "kg/m^3": 1.0, "g/cm3": 1e3, "g/cm^3": 1e3},
    "Pa": {"Pa": 1.0, "kPa": 1e3, "hPa": 1e2, "bar": 1e5},
    "N": {"N": 1.0, "kN": 1e3},
    "deg": {"deg": 1.0},
    "1": {"1": 1.0, "": 1.0, "%": 1e-2},
    "Hz": {"Hz": 1.0, "kHz": 1e3},
}

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(\S*)\s*$")


def known_unit(unit: str) -> bool:
    return unit in UNITS


def to_si(value: object, unit: str) -> float:
    """Convert ``value`` (number or "<number> <unit>") to a float in ``unit``.

    Raises ValueError with the expected unit when the value is not a number, has another
    dimension, or is not finite.
    """
    if unit not in UNITS:
        raise ValueError(f"unknown unit {unit!r}; expected one of {', '.join(UNITS)}")
    if isinstance(value, bool):
        raise ValueError(f"expected a number in {unit}, got {value!r}")
    if isinstance(value, int | float):
        x = float(value)
    elif isinstance(value, str):
        m = _QUANTITY.match(value)
        if not m:
            raise ValueError(f"expected a number in {unit} or '<number> <unit>', got {value!r}")
        number, spelled = m.groups()
        factors = UNITS[unit]
        if spelled not in factors:
            accepted = ", ".join(repr(u) for u in factors if u)
            raise ValueError(
                f"wrong unit {spelled!r} in {value!r}; expected {unit} (accepted: {accepted})"
            )
        x = float(number) * factors[spelled]
    else:
        raise ValueError(f"expected a number in {unit}, got {type(value).__name__} {value!r}")
    if not math.isfinite(x):
        raise ValueError(f"expected a finite number in {unit}, got {value!r}")
    return x
