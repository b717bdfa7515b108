"""JSON helpers (private): numpy/pandas values and tables to strict-JSON Python values."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["clean", "frame_rows"]


def clean(value):
    """Recursively turn numpy/pandas values into strict-JSON Python values (NaN -> None)."""
    if value is None or value is pd.NA or value is pd.NaT:
        return None
    if isinstance(value, dict):
        return {str(k): clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return [clean(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, Path):
        return str(value)
    return str(value)


def frame_rows(frame: pd.DataFrame | None) -> list[dict]:
    """Rows of a DataFrame as JSON-ready dicts (NaN/NA -> None)."""
    if frame is None:
        return []
    return [clean(r) for r in frame.to_dict(orient="records")]
