"""Reading a user's natural-frequency file (CSV with a ``frequency_hz`` column, or JSON)."""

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


def read_natural_frequencies(path) -> pd.DataFrame:
    """Read natural frequencies from a CSV or JSON file.

    Parameters
    ----------
    path : path-like
        ``.csv``: a header row with a ``frequency_hz`` column (optional ``order`` and
        ``label`` columns). ``.json``: a list of numbers, a list of objects with
        ``frequency_hz``, or an object with a ``frequencies_hz`` list. Units: Hz.
        The JSON of ``cmtools oma`` and ``cmtools runup`` (rows with ``model_mode``) is
        read as measured modes: rows labelled ``harmonic`` or ``not observed`` are left
        out, the rest numbered in file order.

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
        if isinstance(data, dict):
            data = data.get("frequencies_hz", data.get("frequencies"))
        if not isinstance(data, list):
            raise field_error(str(p), "must hold a JSON list of frequencies in Hz",
                              type(data).__name__)
        measured = any(isinstance(it, dict) and "model_mode" in it for it in data)
        for i, item in enumerate(data):
            if isinstance(item, dict):
                if "frequency_hz" not in item:
                    raise field_error(f"{p}[{i}]", "must have a 'frequency_hz' key", item)
                if measured:      # `cmtools oma` / `cmtools runup` rows: harmonics left out
                    if item.get("label") in MEASURED_SKIPPED:
                        continue
                    f = _check(item["frequency_hz"], f"{p}[{i}]")
                    mm = item.get("model_mode")
                    rows.append({"order": len(rows) + 1, "frequency_hz": f,
                                 "label": f"measured {f:.4g} Hz" +
                                          (f" (model mode {mm})" if mm is not None else "")})
                    continue
                rows.append({"order": item.get("order", i + 1), "label": item.get("label", ""),
                             "frequency_hz": _check(item["frequency_hz"], f"{p}[{i}]")})
            else:
                rows.append({"order": i + 1, "label": "",
                             "frequency_hz": _check(item, f"{p}[{i}]")})
    else:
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
    if not rows:
        raise InputError(f"{p}: must list at least one natural frequency, got none")
    return pd.DataFrame(rows, columns=["order", "label", "frequency_hz"])
