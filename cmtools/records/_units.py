"""The fixed list of quantities, their SI units, and conversions from other units.

Every channel of a :class:`~cmtools.records.Record` stores its values in the SI unit of its
quantity (``QUANTITIES``); the one exception kept from the API-edge rule is ``speed``, stored
in rpm. Importers convert other units with :func:`to_si` and note the conversion.
"""

from __future__ import annotations

import math
import re
from types import MappingProxyType

import numpy as np

from cmtools.errors import InputError, field_error

__all__ = ["QUANTITIES", "UNIT_CONVERSIONS", "to_si", "canonical_unit", "quantity_for_unit"]

_QUANTITIES = {
    "acceleration": "m/s^2",
    "angular_acceleration": "rad/s^2",
    "velocity": "m/s",
    "angular_velocity": "rad/s",
    "displacement": "m",
    "angle": "rad",
    "torque": "N m",
    "internal_torque": "N m",
    "speed": "rpm",
    "force": "N",
    "stiffness": "N/m",
    "wind_speed": "m/s",
    "transmission_error": "m",
    "strain": "1",
    "pressure": "Pa",
    "temperature": "K",
    "voltage": "V",
    "current": "A",
    "power": "W",
    "frequency": "Hz",
    "dimensionless": "1",
    "pulse": "1",
}

#: quantity -> SI unit (``speed`` in rpm). Read-only.
QUANTITIES = MappingProxyType(_QUANTITIES)

_G = 9.80665  # standard gravity, m/s^2 (CGPM 1901)
_LBF = 4.4482216152605  # N
_DEG = math.pi / 180.0
_RPM = 2.0 * math.pi / 60.0  # rad/s per rpm

_LENGTH = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "micron": 1e-6, "nm": 1e-9,
           "cm": 1e-2, "in": 0.0254, "mil": 2.54e-5, "ft": 0.3048}
_SPEED = {"m/s": 1.0, "mm/s": 1e-3, "um/s": 1e-6, "µm/s": 1e-6, "cm/s": 1e-2, "in/s": 0.0254,
          "ips": 0.0254, "ft/s": 0.3048, "km/h": 1 / 3.6, "kn": 1852 / 3600, "knot": 1852 / 3600}
_ONE = {"1": 1.0, "": 1.0, "-": 1.0}

# quantity -> {unit spelling: factor to SI} (temperature offsets in _OFFSETS)
_CONV: dict[str, dict[str, float]] = {
    "acceleration": {"m/s^2": 1.0, "g": _G, "G": _G, "gn": _G, "g0": _G, "mm/s^2": 1e-3,
                     "cm/s^2": 1e-2, "in/s^2": 0.0254, "ft/s^2": 0.3048},
    "angular_acceleration": {"rad/s^2": 1.0, "deg/s^2": _DEG, "rpm/s": _RPM},
    "velocity": dict(_SPEED),
    "wind_speed": dict(_SPEED),
    "angular_velocity": {"rad/s": 1.0, "deg/s": _DEG, "rpm": _RPM, "rev/s": 2 * math.pi,
                         "r/min": _RPM, "1/min": _RPM},
    "speed": {"rpm": 1.0, "r/min": 1.0, "1/min": 1.0, "rev/min": 1.0, "rad/s": 1 / _RPM,
              "rev/s": 60.0, "Hz": 60.0},
    "displacement": dict(_LENGTH),
    "transmission_error": dict(_LENGTH),
    "angle": {"rad": 1.0, "mrad": 1e-3, "urad": 1e-6, "µrad": 1e-6, "deg": _DEG, "°": _DEG,
              "rev": 2 * math.pi},
    "torque": {"N m": 1.0, "kN m": 1e3, "MN m": 1e6, "lbf ft": 0.3048 * _LBF,
               "ft lbf": 0.3048 * _LBF, "lbf in": 0.0254 * _LBF, "in lbf": 0.0254 * _LBF},
    "force": {"N": 1.0, "kN": 1e3, "MN": 1e6, "lbf": _LBF},
    "stiffness": {"N/m": 1.0, "N/mm": 1e3, "kN/m": 1e3, "kN/mm": 1e6, "MN/m": 1e6},
    "strain": {**_ONE, "m/m": 1.0, "ustrain": 1e-6, "µstrain": 1e-6, "µε": 1e-6,
               "microstrain": 1e-6},
    "pressure": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "hPa": 1e2, "bar": 1e5, "mbar": 1e2,
                 "psi": 6894.757293168361},
    "temperature": {"K": 1.0, "degC": 1.0, "°C": 1.0, "C": 1.0, "degF": 5 / 9, "°F": 5 / 9,
                    "F": 5 / 9},
    "voltage": {"V": 1.0, "mV": 1e-3, "uV": 1e-6, "µV": 1e-6, "kV": 1e3},
    "current": {"A": 1.0, "mA": 1e-3, "uA": 1e-6, "µA": 1e-6, "kA": 1e3},
    "power": {"W": 1.0, "kW": 1e3, "MW": 1e6},
    "frequency": {"Hz": 1.0, "kHz": 1e3, "1/s": 1.0, "rpm": 1 / 60, "rad/s": 1 / (2 * math.pi)},
    "dimensionless": dict(_ONE),
    "pulse": dict(_ONE),
}
_CONV["internal_torque"] = dict(_CONV["torque"])
_OFFSETS = {("temperature", "degC"): 273.15, ("temperature", "°C"): 273.15,
            ("temperature", "C"): 273.15, ("temperature", "degF"): 459.67 * 5 / 9,
            ("temperature", "°F"): 459.67 * 5 / 9, ("temperature", "F"): 459.67 * 5 / 9}
# temperature in °F: K = (F + 459.67) * 5/9 = F * 5/9 + 459.67 * 5/9

#: quantity -> {accepted unit: factor to the SI unit}. Read-only view.
UNIT_CONVERSIONS = MappingProxyType({q: MappingProxyType(c) for q, c in _CONV.items()})


def canonical_unit(unit: str) -> str:
    """Normalise the spelling of a unit: ``"m/s²"``, ``"m/s2"``, ``"m s^-2"`` -> ``"m/s^2"``.

    Only spelling changes (superscripts, ``Nm``/``N.m``/``N*m`` -> ``N m``, ``deg C`` ->
    ``degC``, ``micro`` signs, surrounding brackets); never a change of scale.
    """
    u = str(unit).strip().strip("[]()").strip()
    u = u.replace("²", "^2").replace("³", "^3").replace("·", " ").replace("*", " ")
    u = u.replace("μ", "µ")  # Greek mu -> micro sign
    u = re.sub(r"\s+", " ", u)
    u = re.sub(r"/s2$", "/s^2", u)
    u = re.sub(r"^(\S+) s\^-2$", r"\1/s^2", u)
    u = re.sub(r"^(\S+) s\^-1$", r"\1/s", u)
    u = re.sub(r"^([kM]?N)\.?\s?m$", r"\1 m", u)  # Nm, N.m, kNm -> N m, kN m
    u = re.sub(r"^deg ?([CF])$", r"deg\1", u)
    u = re.sub(r"^° ([CF])$", r"°\1", u)
    aliases = {"rad/s/s": "rad/s^2", "m/s/s": "m/s^2", "rev/min": "rpm", "RPM": "rpm",
               "Hz": "Hz", "hz": "Hz", "volt": "V", "Volts": "V", "volts": "V", "degrees": "deg",
               "radians": "rad", "inch": "in", "ms^-2": "m/s^2", "ms-2": "m/s^2"}
    return aliases.get(u, u)


def quantity_for_unit(unit: str) -> str | None:
    """The quantity a unit most likely measures, or None when the unit says nothing.

    Used by importers for formats that carry a unit but no quantity (TDMS, UFF).
    Ambiguous units resolve to the common case: ``m/s`` -> velocity, ``m`` -> displacement,
    ``N m`` -> torque, ``Hz`` -> frequency, ``rpm`` -> speed, ``1`` -> None.
    """
    u = canonical_unit(unit)
    if u in _ONE:
        return None
    for q in ("acceleration", "angular_acceleration", "velocity", "speed", "angular_velocity",
              "displacement", "angle", "torque", "force", "stiffness", "strain", "pressure",
              "temperature", "voltage", "current", "power", "frequency"):
        if u in _CONV[q]:
            return q
    return None


def check_quantity(quantity: object, field: str = "quantity") -> str:
    """Return ``quantity`` if it is in ``QUANTITIES``, else raise a one-line InputError."""
    if not isinstance(quantity, str) or quantity not in _QUANTITIES:
        raise field_error(field, f"must be one of {', '.join(_QUANTITIES)}", quantity)
    return quantity


def to_si(values, unit: str | None, quantity: str, field: str = "unit"):
    """Convert values given in ``unit`` to the SI unit of ``quantity``.

    Parameters
    ----------
    values : array_like
        The values, in ``unit``.
    unit : str or None
        Their unit (any spelling in ``UNIT_CONVERSIONS[quantity]``); None means the SI unit.
    quantity : str
        A key of ``QUANTITIES``.
    field : str
        Field name used in the error message.

    Returns
    -------
    values : numpy.ndarray
        float64 values in ``QUANTITIES[quantity]``.
    note : str or None
        The conversion done, e.g. ``"g -> m/s^2 (x 9.80665)"``; None when none was needed.
    """
    check_quantity(quantity)
    si = _QUANTITIES[quantity]
    arr = np.asarray(values, dtype=np.float64)
    if unit is None:
        return arr, None
    u = canonical_unit(unit)
    table = _CONV[quantity]
    if u not in table:
        raise field_error(field, f"must be a unit of {quantity} ({', '.join(k for k in table if k)})",
                          unit)
    factor = table[u]
    offset = _OFFSETS.get((quantity, u), 0.0)
    if factor == 1.0 and offset == 0.0:
        return arr, None
    out = arr * factor
    if offset:
        out += offset
        return out, f"{u} -> {si} (x {factor:.10g} + {offset:.10g})"
    return out, f"{u} -> {si} (x {factor:.10g})"


def check_unit(unit: object, quantity: str, field: str = "unit") -> str:
    """Return the SI unit of ``quantity`` if ``unit`` is a spelling of it, else raise."""
    si = _QUANTITIES[quantity]
    if unit is None:
        return si
    if not isinstance(unit, str):
        raise field_error(field, f"must be the string {si!r} (the SI unit of {quantity})", unit)
    u = canonical_unit(unit)
    if u == si or (si == "1" and u in _ONE):
        return si
    if u in _CONV[quantity]:
        raise InputError(f"{field}: must be {si!r} (the unit of {quantity}; convert "
                         f"{unit!r} with cmtools.records.to_si), got {unit!r}")
    raise field_error(field, f"must be {si!r} (the unit of {quantity})", unit)
