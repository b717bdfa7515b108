"""Validation of a record's metadata (free JSON) and ground-truth table."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd

from cmtools.errors import InputError, field_error

__all__ = ["check_metadata", "check_ground_truth", "GROUND_TRUTH_COLUMNS", "SOURCES"]

#: columns every ground-truth table has (more are kept)
GROUND_TRUTH_COLUMNS = ("name", "kind", "frequency_hz", "below_nyquist")
#: allowed values of ``metadata["source"]``
SOURCES = ("field", "simulated")


def _jsonable(obj):
    """``json.dumps`` default: numpy scalars and arrays to Python values."""
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(type(obj).__name__)


def check_metadata(metadata) -> dict:
    """Return a JSON-normalised deep copy of ``metadata`` (tuples -> lists, numpy -> Python).

    Known keys are checked: ``speed_rpm`` (finite number >= 0), ``source`` (``"field"`` or
    ``"simulated"``), ``drivetrain`` (string). Values must be strict JSON (no NaN or inf).
    """
    if metadata is None:
        return {}
    if not isinstance(metadata, dict):
        raise field_error("metadata", "must be a dict", type(metadata).__name__)
    for key in metadata:
        if not isinstance(key, str):
            raise field_error("metadata", "must have string keys", key)
    try:
        text = json.dumps(metadata, default=_jsonable, allow_nan=False, sort_keys=False)
    except (TypeError, ValueError) as exc:
        bad = _find_bad(metadata)
        raise InputError(f"metadata{bad}: must be JSON-serialisable (str, number, bool, None, "
                         f"list, dict; no NaN or inf), {exc}") from None
    meta = json.loads(text)
    if "speed_rpm" in meta and meta["speed_rpm"] is not None:
        v = meta["speed_rpm"]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise field_error("metadata.speed_rpm", "must be a finite number >= 0 (rpm)", v)
    if "source" in meta and meta["source"] not in SOURCES:
        raise field_error("metadata.source", "must be 'field' or 'simulated'", meta["source"])
    if "drivetrain" in meta and meta["drivetrain"] is not None and not isinstance(meta["drivetrain"], str):
        raise field_error("metadata.drivetrain", "must be a string (preset name or file)",
                          meta["drivetrain"])
    return meta


def _find_bad(obj, path: str = "") -> str:
    """Path of the first value json cannot take, e.g. ``.settings.dt`` (best effort)."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            sub = _find_bad(v, f"{path}.{k}")
            if sub != "":
                return sub
            try:
                json.dumps(v, default=_jsonable, allow_nan=False)
            except (TypeError, ValueError):
                return f"{path}.{k}"
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            try:
                json.dumps(v, default=_jsonable, allow_nan=False)
            except (TypeError, ValueError):
                return _find_bad(v, f"{path}[{i}]") or f"{path}[{i}]"
    return ""


def check_ground_truth(table, fs_hz: float) -> pd.DataFrame | None:
    """Return a copy of the ground-truth table with a fresh 0..n-1 index, or raise.

    Needs the columns ``name``, ``kind``, ``frequency_hz``; ``below_nyquist`` is computed
    (``frequency_hz < fs_hz / 2``) when absent. Any other columns are kept.
    """
    if table is None:
        return None
    if not isinstance(table, pd.DataFrame):
        raise field_error("ground_truth", "must be a pandas DataFrame or None",
                          type(table).__name__)
    missing = [c for c in GROUND_TRUTH_COLUMNS[:3] if c not in table.columns]
    if missing:
        raise field_error("ground_truth", f"must have the columns {', '.join(GROUND_TRUTH_COLUMNS)}"
                          f" (missing {', '.join(missing)})", list(map(str, table.columns)))
    if not all(isinstance(c, str) for c in table.columns):
        raise field_error("ground_truth", "must have string column names",
                          list(table.columns))
    if table.columns.duplicated().any():
        raise field_error("ground_truth", "must have unique column names", list(table.columns))
    out = table.reset_index(drop=True).copy()
    try:
        freq = pd.to_numeric(out["frequency_hz"]).to_numpy(dtype=float)
    except (TypeError, ValueError):
        raise field_error("ground_truth.frequency_hz", "must be numbers (Hz)",
                          out["frequency_hz"].tolist()[:5]) from None
    if np.any(freq < 0):
        raise field_error("ground_truth.frequency_hz", "must be >= 0 (Hz)",
                          float(freq[freq < 0][0]))
    out["frequency_hz"] = freq
    if "below_nyquist" not in out.columns:
        out["below_nyquist"] = freq < fs_hz / 2.0
    return out
