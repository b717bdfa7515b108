"""Reading a user's natural-frequency file (JSON, CSV with a ``frequency_hz`` column, or one
number a line): the one reader of every command."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pandas as pd

from cmtools.errors import InputError, field_error

__all__ = ["read_natural_frequencies", "MEASURED_SKIPPED"]

#: labels of measured rows (``cmtools oma`` / ``cmtools runup`` JSON) that are not modes
MEASURED_SKIPPED = ("harmonic", "not observed")


def _check(value, where: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise field_error(where, "must be a positive number in Hz", value) from None
    if isinstance(value, bool) or not math.isfinite(x) or x <= 0:
        raise field_error(where, "must be a positive number in Hz", value)
    return x


#: keys of a JSON object that hold the list (searched one level down too, as in the seed
#: reference files ``{"table_7_...": {"frequencies_hz": [...]}}``)
_KEYS = ("natural_frequencies_hz", "frequencies_hz", "frequencies", "frequency_hz")


def _json_list(data, p):
    if isinstance(data, dict):
        for k in _KEYS:
            if k in data:
                return _json_list(data[k], p)
        for v in data.values():
            if isinstance(v, dict) and any(k in v for k in _KEYS):
                return _json_list(v, p)
        raise field_error(str(p), f"must hold a list of frequencies in Hz (or one of the keys "
                          f"{', '.join(_KEYS)})", sorted(data)[:6])
    if not isinstance(data, list):
        raise field_error(str(p), "must hold a JSON list of frequencies in Hz",
                          type(data).__name__)
    return data


def read_natural_frequencies(path) -> pd.DataFrame:
    """Read natural frequencies from a JSON, CSV or text file (the one reader of
    ``cmtools campbell``, ``cmtools report`` and ``cmtools batch``).

    Parameters
    ----------
    path : path-like
        ``.json``: a list of numbers, a list of objects with ``frequency_hz`` (or ``value``),
        or an object with a ``natural_frequencies_hz``, ``frequencies_hz``, ``frequencies``
        or ``frequency_hz`` list (searched one level down too, as in the seed reference
        files). The JSON of ``cmtools oma`` and ``cmtools runup`` (rows with ``model_mode``)
        is read as measured modes: rows labelled ``harmonic`` or ``not observed`` are left
        out, the rest numbered in file order. ``.csv``: a header row with a
        ``frequency_hz`` column (optional ``order`` and ``label`` columns). Any other file:
        one number per line (``#`` comments; the first comma-separated field). Units: Hz.

    Returns
    -------
    pandas.DataFrame
        Columns ``order, label, frequency_hz`` (ready for :func:`campbell`).

    Raises
    ------
    InputError
        Missing file, unknown format, no ``frequency_hz`` column, or a value that is not a
        positive number (the message names the file and the row).
    """
    p = Path(path)
    if not p.is_file():
        raise field_error("natural_frequencies", "must be an existing file", str(p))
    text = p.read_text(encoding="utf-8-sig")
    rows: list[dict] = []
    if p.suffix.lower() == ".json" or text.lstrip().startswith(("[", "{")):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise field_error(str(p), "must be valid JSON", f"{exc.msg} at line {exc.lineno}") \
                from None
        data = _json_list(data, p)
        measured = any(isinstance(it, dict) and "model_mode" in it for it in data)
        for i, item in enumerate(data):
            if isinstance(item, dict):
                if "frequency_hz" not in item and "value" not in item:
                    raise field_error(f"{p}[{i}]", "must have a 'frequency_hz' key", item)
                value = item.get("frequency_hz", item.get("value"))
                if measured:      # `cmtools oma` / `cmtools runup` rows: harmonics left out
                    if item.get("label") in MEASURED_SKIPPED:
                        continue
                    f = _check(value, f"{p}[{i}]")
                    mm = item.get("model_mode")
                    rows.append({"order": len(rows) + 1, "frequency_hz": f,
                                 "label": f"measured {f:.4g} Hz" +
                                          (f" (model mode {mm})" if mm is not None else "")})
                    continue
                rows.append({"order": item.get("order", i + 1), "label": item.get("label", ""),
                             "frequency_hz": _check(value, f"{p}[{i}]")})
            else:
                rows.append({"order": i + 1, "label": "",
                             "frequency_hz": _check(item, f"{p}[{i}]")})
    elif p.suffix.lower() == ".csv":
        reader = csv.DictReader(text.splitlines())
        fields = [f.strip() for f in (reader.fieldnames or [])]
        if "frequency_hz" not in fields:
            raise field_error(str(p), "must be a CSV with a 'frequency_hz' column", fields)
        for i, row in enumerate(reader, start=2):
            row = {(k or "").strip(): (v.strip() if isinstance(v, str) else v)
                   for k, v in row.items()}
            if not any(row.values()):
                continue
            order = row.get("order") or len(rows) + 1
            try:
                order = int(float(order))
            except ValueError:
                raise field_error(f"{p}:{i}.order", "must be an integer", order) from None
            rows.append({"order": order, "label": row.get("label") or "",
                         "frequency_hz": _check(row.get("frequency_hz"), f"{p}:{i}.frequency_hz")})
    else:
        for i, line in enumerate(text.splitlines(), start=1):
            line = line.split("#")[0].strip()
            if line:
                rows.append({"order": len(rows) + 1, "label": "",
                             "frequency_hz": _check(line.split(",")[0].strip(), f"{p}:{i}")})
    if not rows:
        raise InputError(f"{p}: must list at least one natural frequency, got none")
    return pd.DataFrame(rows, columns=["order", "label", "frequency_hz"])
