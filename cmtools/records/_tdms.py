"""TDMS importer (npTDMS, optional extra ``cmtools[tdms]``)."""

from __future__ import annotations

import logging

import numpy as np

from cmtools.errors import InputError, field_error
from cmtools.records._channel import NAME_PATTERN
from cmtools.records._importing import (RecordBuilder, check_option_keys, check_path,
                                        component_from, option_for, optional_import)
from cmtools.records._units import QUANTITIES, quantity_for_unit

__all__ = ["from_tdms"]


def from_tdms(path, *, channels=None, fs_hz=None, quantity=None, unit=None, start_time=None,
              allow_truncated=False, metadata=None):
    """Read a TDMS file (NI LabVIEW / DAQmx) into a Record.

    Needs npTDMS (``pip install cmtools[tdms]``). The sample rate comes from each channel's
    ``wf_increment`` (s), the start time from ``wf_start_time``, the unit from
    ``unit_string`` (converted to SI, noted in the metadata). Channel names: a TDMS channel
    already named ``<component>/<quantity>[/<axis>]`` keeps its name; otherwise
    ``<channel>/<quantity>`` with the quantity from ``quantity`` or, failing that, guessed
    from the unit (``g`` -> acceleration, ``N m`` -> torque ...).

    Parameters
    ----------
    path : path-like
        The ``.tdms`` file.
    channels : list of str or dict, optional
        TDMS channels ``"group/channel"`` to read, or ``"group/channel"`` -> cmtools name.
        Default: every numeric channel (they must share length and rate).
    fs_hz : float, optional
        Sample rate, required when the channels have no ``wf_increment``. Unit: Hz.
    quantity, unit : str or dict, optional
        For every channel or per ``"group/channel"``; ``unit`` overrides ``unit_string``.
    start_time : str, optional
        Overrides ``wf_start_time`` (ISO-8601 UTC).
    allow_truncated : bool
        A file whose last segment is shorter than its header says (acquisition cut off) is
        an error unless True; then the samples present are read and
        ``metadata["tdms_truncated"]`` says so.
    metadata : dict, optional
        Merged over the importer's metadata.
    """
    nptdms = optional_import("nptdms", "tdms", "from_tdms")
    p = check_path(path)
    warned = _Warnings()
    log = logging.getLogger("nptdms")
    log.addHandler(warned)
    # npTDMS's own handlers print to stderr: silence them while reading (their messages
    # reach ``warned`` and go into the one error line)
    own = {name: (lg, lg.handlers[:]) for name, lg in logging.root.manager.loggerDict.items()
           if name.startswith("nptdms") and isinstance(lg, logging.Logger)}
    for lg, handlers in own.values():
        for h in handlers:
            if h is not warned:
                lg.removeHandler(h)
    try:
        f = nptdms.TdmsFile.read(p)
        found = {}
        for g in f.groups():
            for ch in g.channels():
                data = ch[:]
                if isinstance(data, np.ndarray) and data.dtype.kind in "biuf" and data.ndim == 1:
                    found[f"{g.name}/{ch.name}"] = (ch, np.asarray(data, dtype=np.float64))
        file_props = dict(f.properties)
    except InputError:
        raise
    except Exception as exc:
        msg = " ".join(str(exc).split())[:160] or type(exc).__name__
        raise InputError(f"path: must be a readable TDMS file ({msg}), got {str(p)!r}") from None
    finally:
        log.removeHandler(warned)
        for lg, handlers in own.values():
            for h in handlers:
                if h is not warned and h not in lg.handlers:
                    lg.addHandler(h)
    if warned.messages and not allow_truncated:
        raise InputError(f"path: must be a complete TDMS file ({warned.messages[0]}; pass "
                         f"allow_truncated=True to read what is there), got {str(p)!r}")
    if not found:
        raise field_error("path", "must hold at least one numeric TDMS channel", str(p))
    if channels is None:
        sel = {k: None for k in found}
    else:
        sel = channels if isinstance(channels, dict) else {c: None for c in
                                                           ([channels] if isinstance(channels, str) else channels)}
        unknown = [k for k in sel if k not in found]
        if unknown:
            raise field_error("channels", f"must be TDMS channels 'group/channel' of {p.name} "
                              f"({', '.join(found)})", unknown)
    check_option_keys(quantity, list(found), "quantity")
    check_option_keys(unit, list(found), "unit")
    b = RecordBuilder("tdms", p)
    rates = {}
    starts = []
    props_meta = {}
    for key, name in sel.items():
        ch, data = found[key]
        props = dict(ch.properties)
        inc = props.get("wf_increment")
        if inc is not None and float(inc) > 0:
            rates[key] = 1.0 / float(inc)
        if props.get("wf_start_time") is not None:
            starts.append(props["wf_start_time"])
        u = option_for(unit, (key,))
        if u is None:
            u = str(props.get("unit_string", "")).strip() or None
        q = option_for(quantity, (key,))
        if name is None:
            name = ch.name if NAME_PATTERN.match(ch.name) else None
        if name is not None:
            m = NAME_PATTERN.match(name)
            if q is None and m and m.group("quantity") in QUANTITIES:
                q = m.group("quantity")
        if q is None and u is not None:
            q = quantity_for_unit(u)
        if q is None:
            raise InputError(f"quantity: required for TDMS channel {key!r} (it has no "
                             f"unit_string; pass quantity=... or quantity={{{key!r}: ...}})")
        if name is None:
            name = f"{component_from(ch.name)}/{q}"
        b.add(name, data, q, u, origin=key)
        props_meta[name] = {k: _plain(v) for k, v in props.items() if _plain(v) is not None}
    distinct = sorted(set(rates.values()))
    if len(distinct) > 1 and (max(distinct) - min(distinct)) > 1e-9 * max(distinct):
        raise InputError("channels: must share one sample rate (select channels), got "
                         + ", ".join(f"{k} {v:g} Hz" for k, v in rates.items()))
    file_fs = distinct[0] if distinct else None
    if len(rates) < len(sel) and file_fs is None and fs_hz is None:
        raise InputError("fs_hz: required for TDMS channels without wf_increment")
    if fs_hz is not None and file_fs is not None and abs(float(fs_hz) - file_fs) > 1e-3 * file_fs:
        raise field_error("fs_hz", f"must agree with wf_increment ({file_fs:g} Hz)", fs_hz)
    fs = float(fs_hz) if fs_hz is not None else file_fs
    if start_time is None:
        start_time = starts[0] if starts else "1970-01-01T00:00:00Z"
    extra = {"tdms_truncated": warned.messages} if warned.messages else {}
    extra |= {"tdms_properties": {k: _plain(v) for k, v in file_props.items()
                                 if _plain(v) is not None},
             "tdms_channel_properties": props_meta}
    return b.build(fs, start_time, metadata, extra)


def _plain(v):
    """A TDMS property as a JSON value (datetimes as ISO strings), or None if impossible."""
    if isinstance(v, np.datetime64):
        return str(v.astype("datetime64[us]")) + "Z"
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not np.isfinite(v):
        return None
    if isinstance(v, (str, int, float, bool)):
        return v
    return None


class _Warnings(logging.Handler):
    """Collects npTDMS warnings (it logs, rather than raises, on a truncated last segment)."""

    def __init__(self):
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record):
        self.messages.append(" ".join(record.getMessage().split()))
