"""CSV importer: header row of channel names, optional ``time_s`` column."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd

from cmtools.errors import InputError, field_error
from cmtools.records._importing import RecordBuilder, check_option_keys, check_path, option_for
from cmtools.records._time import shift_start_time

__all__ = ["from_csv"]

_HEADER = re.compile(r"^\s*(?P<name>.*?)\s*(?:\[(?P<unit>[^\]]*)\])?\s*$")
_TIME_NAMES = ("time_s", "time", "t")
_TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "min": 60.0}


def from_csv(path, *, fs_hz=None, time_column="time_s", units=None, quantity=None,
             names=None, delimiter=",", start_time="1970-01-01T00:00:00Z", metadata=None):
    """Read a CSV file of channels into a :class:`~cmtools.records.Record`.

    The first non-comment line (comments start with ``#``) names the columns. A header is
    ``<channel name>`` or ``<channel name> [<unit>]``, e.g. ``hss/acceleration/y [g]``; units
    other than SI are converted (noted in ``metadata["unit_conversions"]``); a header without
    a unit is taken as SI (noted in ``metadata["units_assumed"]``).

    Parameters
    ----------
    path : path-like
        The CSV file.
    fs_hz : float, optional
        Sample rate. Unit: Hz. Required when there is no time column; checked against it
        (0.1 %) otherwise.
    time_column : str or None
        Header of the time column (``time_s``; ``time`` and ``t`` also recognised, unit s
        unless the header says ``[ms]``); None: no time column. Its first value shifts
        ``start_time``.
    units : str or dict, optional
        Unit for every column, or per column (header name -> unit); overrides header units.
    quantity : str or dict, optional
        Quantity of columns whose header is not a channel name (``"DE"`` with
        ``quantity="acceleration"`` becomes ``de/acceleration``).
    names : dict, optional
        Header -> channel name, to rename columns.
    delimiter : str
        Field separator.
    start_time : str, optional
        ISO-8601 UTC time of ``t = 0``.
    metadata : dict, optional
        Merged over the importer's metadata.
    """
    p = check_path(path)
    opts = dict(sep=delimiter, comment="#", skipinitialspace=True, engine="c")
    try:
        frame = pd.read_csv(p, dtype=np.float64, **opts)  # fast path: all cells numbers
        if frame.isna().to_numpy().any():
            raise ValueError("missing cells")
        fast = True
    except (ValueError, TypeError):
        fast = False
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError):
        fast = False
    try:
        if not fast:  # slow path: strings, to say which cell is bad
            frame = pd.read_csv(p, dtype=str, keep_default_na=False, **opts)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, ValueError) as exc:
        msg = " ".join(str(exc).split())[:160]
        raise InputError(f"path: must be a CSV file with a header row ({msg}), got {str(p)!r}") from None
    if frame.shape[0] == 0:
        raise field_error("path", "must hold at least one data row after the header", str(p))
    headers = [str(c) for c in frame.columns]
    parsed = []
    for h in headers:
        m = _HEADER.match(h)
        parsed.append((m.group("name"), (m.group("unit") or "").strip() or None))
    bases = [b for b, _ in parsed]
    check_option_keys(units, bases + headers, "units")
    check_option_keys(quantity, bases + headers, "quantity")
    check_option_keys(names, bases + headers, "names")
    time_idx = None
    for i, (b, _) in enumerate(parsed):
        if b == time_column or (time_column == "time_s" and b in _TIME_NAMES):
            time_idx = i
            break
    values = {}
    for i, h in enumerate(headers):
        values[i] = (frame.iloc[:, i].to_numpy(dtype=np.float64) if fast
                     else _numeric_column(frame.iloc[:, i], h))
    builder = RecordBuilder("csv", p)
    t0 = 0.0
    if time_idx is not None:
        tb, tu = parsed[time_idx]
        scale = _TIME_UNITS.get(tu or "s")
        if scale is None:
            raise field_error(f"{headers[time_idx]}.unit", f"must be one of {', '.join(_TIME_UNITS)}", tu)
        t = values[time_idx] * scale
        fs_from_t = _rate_from_times(t, headers[time_idx])
        if fs_hz is not None and fs_from_t is not None and abs(fs_hz - fs_from_t) > 1e-3 * fs_from_t:
            raise field_error("fs_hz", f"must agree with the time column ({fs_from_t:.6g} Hz)", fs_hz)
        fs_hz = fs_hz if fs_hz is not None else fs_from_t
        t0 = float(t[0])
    if fs_hz is None:
        raise InputError("fs_hz: required for CSV without a time column (or with a single row); "
                         "pass fs_hz=... or add a 'time_s' column")
    for i, (base, unit_h) in enumerate(parsed):
        if i == time_idx:
            continue
        name = option_for(names, (headers[i], base), base)
        unit = option_for(units, (headers[i], base), unit_h)
        q = option_for(quantity, (headers[i], base))
        builder.add(name, values[i], q, unit, origin=headers[i])
    if t0:
        start_time = shift_start_time(_norm(start_time), t0)
    return builder.build(fs_hz, start_time, metadata)


def _norm(start_time):
    from cmtools.records._time import normalise_start_time

    return normalise_start_time(start_time)


def _numeric_column(col: pd.Series, header: str) -> np.ndarray:
    num = pd.to_numeric(col.str.strip(), errors="coerce")
    bad = num.isna().to_numpy()
    if bad.any():
        row = int(np.argmax(bad))
        raise InputError(f"{header}: must be numbers in every row, got {col.iloc[row]!r} in data "
                         f"row {row + 1}")
    return num.to_numpy(dtype=np.float64)


def _rate_from_times(t: np.ndarray, header: str):
    if t.shape[0] < 2:
        return None
    dt = np.diff(t)
    mean = (t[-1] - t[0]) / (t.shape[0] - 1)
    if not mean > 0:
        raise field_error(header, "must increase", f"{t[0]}..{t[-1]}")
    worst = float(np.max(np.abs(dt - mean)))
    if worst > 0.01 * mean:
        i = int(np.argmax(np.abs(dt - mean)))
        raise InputError(f"{header}: must be uniformly sampled (step {mean:.6g} s), got a step of "
                         f"{dt[i]:.6g} s after row {i + 1}")
    return 1.0 / mean
