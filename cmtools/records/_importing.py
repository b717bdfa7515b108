"""Helpers shared by the importers: per-channel options, unit conversion, notes."""

from __future__ import annotations

import re
from pathlib import Path

from cmtools.errors import InputError, field_error
from cmtools.records._channel import NAME_PATTERN, Channel
from cmtools.records._units import QUANTITIES, check_quantity, to_si

__all__ = ["option_for", "component_from", "RecordBuilder", "check_path", "optional_import"]


def check_path(path) -> Path:
    """``path`` as a Path; a missing file raises a one-line InputError."""
    p = Path(path)
    if not p.is_file():
        raise field_error("path", "must be an existing file", str(path))
    return p


def optional_import(module: str, extra: str, what: str):
    """Import an optional dependency or raise InputError naming the extra to install."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise InputError(f"{what}: needs the optional package {module!r}; install it with "
                         f"`pip install cmtools[{extra}]`") from None


def option_for(option, keys, default=None):
    """Value of a per-channel option: a single value, or a dict keyed by any of ``keys``."""
    if isinstance(option, dict):
        for k in keys:
            if k in option:
                return option[k]
        return default
    return default if option is None else option


def check_option_keys(option, known, field: str) -> None:
    """A dict option may only name known channels or variables."""
    if isinstance(option, dict):
        unknown = [k for k in option if k not in known]
        if unknown:
            raise field_error(field, f"must name channels of the file ({', '.join(map(str, known))})",
                              unknown)


def component_from(text: str) -> str:
    """A valid channel component from any label: ``"DE accel #1"`` -> ``"de_accel_1"``."""
    c = re.sub(r"[^A-Za-z0-9_.\-]+", "_", str(text).strip().lower()).strip("_.-")
    return c or "ch"


class RecordBuilder:
    """Collects channels (converting units, noting what was converted or assumed)."""

    def __init__(self, importer: str, path: Path):
        self.importer = importer
        self.path = path
        self.channels: list[Channel] = []
        self.conversions: dict[str, str] = {}
        self.assumed: dict[str, str] = {}
        self.origins: dict[str, str] = {}

    def add(self, name: str, values, quantity: str | None, unit: str | None, *, origin: str,
            unit_assumed: str | None = None) -> None:
        """Add a channel. ``unit=None``: SI assumed (noted); ``unit_assumed``: why."""
        if name in self.origins:
            raise field_error("names", "must be unique channel names", name)
        m = NAME_PATTERN.match(name) if isinstance(name, str) else None
        if quantity is None and m is not None and m.group("quantity") in QUANTITIES:
            quantity = m.group("quantity")
        if quantity is None:
            raise InputError(f"quantity: required for {self.importer} channel {origin!r} (the "
                             f"file does not say what it measures; one of {', '.join(QUANTITIES)})")
        check_quantity(quantity, f"quantity[{origin!r}]")
        if m is None:
            name = f"{component_from(name)}/{quantity}"
        try:
            data, note = to_si(values, unit, quantity, f"unit[{origin!r}]")
        except (TypeError, ValueError) as exc:
            if isinstance(exc, InputError):
                raise
            raise InputError(f"{origin}: must be numbers ({exc})") from None
        self.channels.append(Channel(name, data, quantity))
        self.origins[name] = origin
        if note:
            self.conversions[name] = note
        if unit is None and (unit_assumed or QUANTITIES[quantity] != "1"):
            self.assumed[name] = unit_assumed or f"no unit in the file: {QUANTITIES[quantity]} assumed"
        elif unit_assumed:
            self.assumed[name] = unit_assumed

    def build(self, fs_hz, start_time, metadata, extra=None):
        from cmtools.records._record import Record

        if not self.channels:
            raise field_error("path", f"must hold at least one signal for the {self.importer} "
                              "importer", str(self.path))
        n = {len(c) for c in self.channels}
        if len(n) > 1:
            sizes = ", ".join(f"{self.origins[c.name]} {len(c)}" for c in self.channels)
            raise InputError(f"channels: must all have the same length (select some with the "
                             f"importer's channel option), got {sizes}")
        meta = {"importer": self.importer, "file": self.path.name}
        meta.update(extra or {})
        meta["channel_sources"] = dict(self.origins)
        if self.conversions:
            meta["unit_conversions"] = dict(self.conversions)
        if self.assumed:
            meta["units_assumed"] = dict(self.assumed)
        meta.update(metadata or {})
        return Record(self.channels, fs_hz, start_time, meta)
