"""One named signal of a record: :class:`Channel`."""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from cmtools.errors import InputError, field_error
from cmtools.records._units import QUANTITIES, check_quantity, check_unit

__all__ = ["Channel", "check_channel_name", "NAME_PATTERN"]

#: ``<component>/<quantity>[/<axis>]``; component may hold dots (``stage2.mesh``)
NAME_PATTERN = re.compile(
    r"^(?P<component>[A-Za-z0-9_][A-Za-z0-9_.\-]*)/(?P<quantity>[a-z_]+)(?:/(?P<axis>[A-Za-z0-9_+\-]+))?$"
)


def check_channel_name(name: object, field: str = "name") -> tuple[str, str, str | None]:
    """Check a channel name and split it into ``(component, quantity, axis)``.

    Names are ``<component>/<quantity>[/<axis>]``: ``gear3/angular_acceleration``,
    ``gear3/acceleration/y``, ``stage2.mesh/internal_torque``, ``rotor/speed``. The component
    is letters, digits, ``_``, ``-`` and ``.``; the quantity is a key of ``QUANTITIES``; the
    axis (optional) is letters, digits, ``_``, ``+``, ``-``.
    """
    if not isinstance(name, str):
        raise field_error(field, "must be a string '<component>/<quantity>[/<axis>]'", name)
    m = NAME_PATTERN.match(name)
    if m is None:
        raise field_error(field, "must be '<component>/<quantity>[/<axis>]' (e.g. "
                          "'gear3/acceleration/y'; letters, digits, '_', '-', '.')", name)
    q = m.group("quantity")
    if q not in QUANTITIES:
        raise field_error(field, f"must have a quantity from cmtools.records.QUANTITIES as its "
                          f"second part ({', '.join(QUANTITIES)})", name)
    return m.group("component"), q, m.group("axis")


@dataclass(frozen=True, eq=False)
class Channel:
    """One sampled signal in the SI unit of its quantity.

    Parameters
    ----------
    name : str
        ``<component>/<quantity>[/<axis>]``, e.g. ``"gear3/acceleration/y"``. The second part
        must equal ``quantity``.
    data : array_like
        1-D finite samples, stored as a read-only float64 array (float32 or integer input is
        converted: one dtype everywhere keeps the analyses simple and exact round trips easy).
    quantity : str, optional
        A key of :data:`cmtools.records.QUANTITIES`; defaults to the name's second part.
    unit : str, optional
        Must be the quantity's unit (``QUANTITIES[quantity]``, spelling variants such as
        ``"m/s2"`` accepted and normalised). Convert other units first with
        :func:`cmtools.records.to_si` (importers do so).

    Notes
    -----
    ``data`` shares memory with a float64 input array but is a read-only view: derive new
    arrays (``ch.data - ch.data.mean()``) instead of changing a record in place.
    """

    name: str
    data: np.ndarray
    quantity: str | None = None
    unit: str | None = None

    def __post_init__(self):
        _, q_name, _ = check_channel_name(self.name)
        quantity = q_name if self.quantity is None else self.quantity
        check_quantity(quantity, f"{self.name}.quantity")
        if quantity != q_name:
            raise field_error(f"{self.name}.quantity", f"must equal the quantity in the name "
                              f"({q_name!r})", quantity)
        unit = check_unit(self.unit, quantity, f"{self.name}.unit")
        data = _as_samples(self.data, f"{self.name}.data")
        object.__setattr__(self, "quantity", quantity)
        object.__setattr__(self, "unit", unit)
        object.__setattr__(self, "data", data)

    @property
    def component(self) -> str:
        """The first part of the name (``gear3`` in ``gear3/acceleration/y``)."""
        return self.name.split("/")[0]

    @property
    def axis(self) -> str | None:
        """The third part of the name, or None."""
        parts = self.name.split("/")
        return parts[2] if len(parts) > 2 else None

    def __len__(self) -> int:
        return int(self.data.shape[0])

    def __eq__(self, other) -> bool:
        if not isinstance(other, Channel):
            return NotImplemented
        return (self.name == other.name and self.quantity == other.quantity
                and self.unit == other.unit and np.array_equal(self.data, other.data))

    __hash__ = None  # type: ignore[assignment]

    def __reduce__(self):  # pickling (process pools) re-validates and keeps data read-only
        return (Channel, (self.name, self.data, self.quantity, self.unit))

    def __repr__(self) -> str:
        return f"Channel({self.name!r}, {len(self)} samples, [{self.unit}])"


def _as_samples(data, field: str) -> np.ndarray:
    if isinstance(data, (str, bytes)):
        raise field_error(field, "must be a 1-D array of numbers", data)
    try:
        arr = np.asarray(data)
    except Exception as exc:  # ragged lists and the like
        raise InputError(f"{field}: must be a 1-D array of numbers ({exc})") from None
    if arr.dtype.kind == "c":
        raise InputError(f"{field}: must be real, got a complex array")
    if arr.dtype.kind not in "biuf":
        raise InputError(f"{field}: must be a 1-D array of numbers, got dtype {arr.dtype}")
    if arr.ndim != 1:
        raise InputError(f"{field}: must be 1-D, got shape {arr.shape}")
    if arr.shape[0] == 0:
        raise InputError(f"{field}: must have at least one sample, got 0")
    arr = np.asarray(arr, dtype=np.float64).view()
    with np.errstate(over="ignore", invalid="ignore"):
        total = np.add.reduce(arr)
    if not np.isfinite(total):  # NaN and inf propagate through a sum
        finite = np.isfinite(arr)
        if finite.all():  # the sum overflowed, the samples are fine
            arr.flags.writeable = False
            return arr
        i = int(np.argmin(finite))
        raise InputError(f"{field}: must be finite, got {arr[i]!r} at sample {i}")
    arr.flags.writeable = False
    return arr
