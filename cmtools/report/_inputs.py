"""Reading report inputs from files (private): natural-frequency lists."""

from __future__ import annotations

import json
from pathlib import Path

from cmtools.errors import InputError, field_error

__all__ = ["read_natural_frequencies"]

_KEYS = ("natural_frequencies_hz", "frequencies_hz", "frequencies", "frequency_hz")


def _from_obj(obj, path):
    if isinstance(obj, dict):
        for k in _KEYS:
            if k in obj:
                return _from_obj(obj[k], path)
        for v in obj.values():          # e.g. a reference file {"table_7_...": {...}}
            if isinstance(v, dict) and any(k in v for k in _KEYS):
                return _from_obj(v, path)
        raise field_error("natural_frequencies", f"must hold one of the keys {', '.join(_KEYS)}",
                          str(path))
    if isinstance(obj, list):
        out = []
        for v in obj:
            if isinstance(v, dict):
                v = v.get("frequency_hz", v.get("value"))
            if isinstance(v, bool) or not isinstance(v, (int, float)) or v <= 0:
                raise field_error("natural_frequencies", "must be positive numbers (Hz)", v)
            out.append(float(v))
        if not out:
            raise field_error("natural_frequencies", "must hold at least one frequency", str(path))
        return out
    raise field_error("natural_frequencies", "must be a list of numbers (Hz)", type(obj).__name__)


def read_natural_frequencies(path) -> list[float]:
    """Natural frequencies (Hz) from a file.

    JSON: a list of numbers, or an object with a key ``natural_frequencies_hz``,
    ``frequencies_hz``, ``frequencies`` or ``frequency_hz`` (searched one level down too, as
    in the seed reference files). CSV: a ``frequency_hz`` column. Text: one number per line
    (``#`` comments allowed).

    Parameters
    ----------
    path : path-like

    Returns
    -------
    list of float
        Units: Hz.
    """
    p = Path(path)
    if not p.is_file():
        raise field_error("--natural-frequencies", "must be an existing file", str(path))
    text = p.read_text(encoding="utf-8")
    if p.suffix.lower() == ".json":
        try:
            return _from_obj(json.loads(text), p)
        except json.JSONDecodeError as exc:
            raise InputError(f"--natural-frequencies: must be valid JSON, got {exc}") from None
    if p.suffix.lower() == ".csv":
        import pandas as pd

        frame = pd.read_csv(p)
        if "frequency_hz" not in frame.columns:
            raise field_error("--natural-frequencies", "must have a frequency_hz column",
                              list(frame.columns))
        return _from_obj([float(v) for v in frame["frequency_hz"]], p)
    values = []
    for line in text.splitlines():
        line = line.split("#")[0].strip()
        if not line:
            continue
        try:
            values.append(float(line.split(",")[0]))
        except ValueError:
            raise field_error("--natural-frequencies", "must hold one number (Hz) per line",
                              line) from None
    return _from_obj(values, p)
