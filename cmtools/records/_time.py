"""ISO-8601 UTC start times: parse, validate and normalise."""

from __future__ import annotations

import datetime as _dt

import numpy as np

from cmtools.errors import field_error

__all__ = ["normalise_start_time", "shift_start_time"]

_UTC = _dt.timezone.utc


def _format(t: _dt.datetime) -> str:
    t = t.astimezone(_UTC)
    s = t.strftime("%Y-%m-%dT%H:%M:%S")
    if t.microsecond:
        s += f".{t.microsecond:06d}"
    return s + "Z"


def parse_start_time(value, field: str = "start_time") -> _dt.datetime:
    """Parse an ISO-8601 string with ``Z`` or an offset, an aware datetime or a datetime64."""
    if isinstance(value, np.datetime64):  # numpy datetimes carry no zone: UTC by convention
        us = value.astype("datetime64[us]").astype(np.int64)
        return _dt.datetime(1970, 1, 1, tzinfo=_UTC) + _dt.timedelta(microseconds=int(us))
    if isinstance(value, _dt.datetime):
        t = value
    elif isinstance(value, str):
        text = value.strip()
        if "T" not in text and " " not in text:
            raise field_error(field, "must be an ISO-8601 date and time in UTC, e.g. "
                              "'2024-05-01T12:00:00Z'", value)
        try:
            t = _dt.datetime.fromisoformat(text.replace("z", "Z"))
        except ValueError:
            raise field_error(field, "must be an ISO-8601 date and time in UTC, e.g. "
                              "'2024-05-01T12:00:00Z'", value) from None
    else:
        raise field_error(field, "must be an ISO-8601 string such as '2024-05-01T12:00:00Z'",
                          value)
    if t.tzinfo is None or t.utcoffset() is None:
        raise field_error(field, "must state its time zone ('Z' for UTC or an offset such "
                          "as '+02:00')", value)
    return t.astimezone(_UTC)


def normalise_start_time(value, field: str = "start_time") -> str:
    """Return ``value`` as ``YYYY-MM-DDTHH:MM:SS[.ffffff]Z`` (UTC), or raise InputError.

    Parameters
    ----------
    value : str, datetime.datetime or numpy.datetime64
        ISO-8601 with ``Z`` or a UTC offset (converted to UTC); an aware datetime; a numpy
        datetime64 (taken as UTC). Times without a zone are refused.
    """
    return _format(parse_start_time(value, field))


def shift_start_time(start_time: str, seconds: float) -> str:
    """Start time ``seconds`` later (microsecond resolution)."""
    t = parse_start_time(start_time) + _dt.timedelta(microseconds=round(seconds * 1e6))
    return _format(t)
