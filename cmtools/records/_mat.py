"""MATLAB importer: v5 (scipy.io) and v7.3 (h5py), with the CWRU and MFPT layouts recognised."""

from __future__ import annotations

import re
from collections import Counter

import numpy as np

from cmtools.errors import InputError, field_error
from cmtools.records._importing import (RecordBuilder, check_option_keys, check_path,
                                        component_from, option_for)
from cmtools.records._matread import read_mat_variables

__all__ = ["from_mat"]

_CWRU = re.compile(r"^X(?P<num>\d+)_(?P<pos>DE|FE|BA)_time$")
_CWRU_RPM = re.compile(r"^X(?P<num>\d+)RPM$")
_FS_NAMES = ("fs", "fs_hz", "sr", "samplerate", "sample_rate", "sampling_rate", "samplingrate",
             "sampling_frequency", "fsamp")
_TIME_NAMES = ("t", "time", "time_s")
_CWRU_POS = {"DE": "drive end", "FE": "fan end", "BA": "base plate"}


def from_mat(path, *, variables=None, fs_hz=None, quantity=None, unit=None,
             start_time="1970-01-01T00:00:00Z", metadata=None):
    """Read a MATLAB ``.mat`` file (v4/v5/v7 or v7.3, detected) into a Record.

    Signals are the 1-D numeric variables (struct fields as ``struct.field``). Two published
    bearing-rig layouts are recognised:

    - CWRU Bearing Data Center (``X097_DE_time``, ``X097_FE_time``, ``X097_BA_time``,
      ``X097RPM``): channels ``de/acceleration``, ``fe/acceleration``, ``ba/acceleration``,
      taken as g (CWRU does not state the unit; the literature uses g; noted in the
      metadata), converted to m/s^2; ``speed_rpm`` from ``X097RPM``. The files hold no sample
      rate: pass ``fs_hz`` (12000 for the 12k files, 48000 for the 48k and normal-baseline
      files).
    - MFPT bearing data (struct ``bearing`` with ``gs``, ``sr``, ``rate``, ``load``): channel
      ``bearing/acceleration`` from ``gs`` in g, ``fs_hz`` from ``sr``, ``speed_rpm`` =
      60 x ``rate`` (nominal), ``load_lbs`` from ``load``.

    Otherwise the sample rate comes from ``fs_hz``, or from a scalar variable named ``fs``,
    ``fs_hz``, ``sr``, ``sample_rate``... or from a time vector ``t``/``time``/``time_s`` (s);
    ``quantity`` must be given (a MAT file does not say what it measures).

    Parameters
    ----------
    path : path-like
        The ``.mat`` file.
    variables : list of str or dict, optional
        Variables to read (``["X097_DE_time"]``, ``["bearing.gs"]``), or variable -> channel
        name. Default: every 1-D signal of the most common length (others are listed in
        ``metadata["mat_skipped"]``).
    fs_hz : float, optional
        Sample rate. Unit: Hz. Overrides the file (a disagreement over 0.1 % is an error).
    quantity : str or dict, optional
        Quantity of every signal, or per variable.
    unit : str or dict, optional
        Unit of the stored values (per variable with a dict); converted to SI and noted.
    start_time : str, optional
        ISO-8601 UTC time of the first sample.
    metadata : dict, optional
        Merged over the importer's metadata (scalars of the file are in
        ``metadata["mat_scalars"]``).
    """
    p = check_path(path)
    values, skipped, version = read_mat_variables(p)
    signals = {k: v for k, v in values.items() if isinstance(v, np.ndarray)}
    scalars = {k: v for k, v in values.items() if not isinstance(v, np.ndarray)}
    if not signals:
        raise field_error("path", "must hold at least one 1-D numeric MATLAB variable (a signal)",
                          str(p))
    layout = _detect_layout(signals, scalars)
    extra: dict = {"mat_version": version, "mat_layout": layout}
    if layout in ("cwru", "mfpt"):
        extra["source"] = "field"  # published measurements of bearing test rigs
    default_names: dict[str, str] = {}
    default_unit: dict[str, tuple[str, str]] = {}
    file_fs = None
    if layout == "cwru":
        for k in signals:
            m = _CWRU.match(k)
            if m:
                default_names[k] = f"{m.group('pos').lower()}/acceleration"
                default_unit[k] = ("g", "CWRU states no unit; g assumed as in the literature")
        rpm = [v for k, v in scalars.items() if _CWRU_RPM.match(k)]
        if rpm:
            extra["speed_rpm"] = float(rpm[0])
        nums = {m.group("num") for k in signals if (m := _CWRU.match(k))}
        extra["cwru_record"] = int(sorted(nums)[0])
        extra["cwru_positions"] = {default_names[k].split("/")[0]: _CWRU_POS[_CWRU.match(k).group("pos")]
                                   for k in default_names}
    elif layout == "mfpt":
        st = next(k[:-3] for k in signals if k.endswith(".gs"))
        default_names[f"{st}.gs"] = f"{component_from(st)}/acceleration"
        default_unit[f"{st}.gs"] = ("g", "")
        file_fs = _number(scalars.get(f"{st}.sr"), f"{st}.sr")
        rate = scalars.get(f"{st}.rate")
        if rate is not None:
            extra["shaft_hz_nominal"] = _number(rate, f"{st}.rate")
            extra["speed_rpm"] = 60.0 * extra["shaft_hz_nominal"]
        if f"{st}.load" in scalars:
            try:
                extra["load_lbs"] = float(scalars[f"{st}.load"])
            except (TypeError, ValueError):
                extra["load"] = str(scalars[f"{st}.load"])
    else:
        for k, v in scalars.items():
            if k.split(".")[-1].lower() in _FS_NAMES and isinstance(v, (int, float)) \
                    and not isinstance(v, bool):
                file_fs = float(v)
                extra["fs_variable"] = k
                break
    # time vector
    time_var = next((k for k in signals if k.split(".")[-1].lower() in _TIME_NAMES), None)
    if time_var is not None and (variables is None or time_var not in variables):
        t = signals.pop(time_var)
        if file_fs is None and t.shape[0] > 1:
            step = (t[-1] - t[0]) / (t.shape[0] - 1)
            if step > 0:
                file_fs = 1.0 / step
                extra["fs_variable"] = time_var
    # selection
    if variables is None:
        lengths = Counter(v.shape[0] for v in signals.values())
        n = max(lengths, key=lambda L: (lengths[L], L))
        chosen = {k: default_names.get(k, k) for k, v in signals.items() if v.shape[0] == n}
        skipped += [k for k, v in signals.items() if v.shape[0] != n]
    else:
        sel = variables if isinstance(variables, dict) else {v: None for v in
                                                             ([variables] if isinstance(variables, str) else variables)}
        unknown = [k for k in sel if k not in signals]
        if unknown:
            raise field_error("variables", f"must be signals of {p.name} ({', '.join(signals)})",
                              unknown)
        chosen = {k: (nm or default_names.get(k, k)) for k, nm in sel.items()}
    check_option_keys(quantity, list(signals) + list(chosen.values()), "quantity")
    check_option_keys(unit, list(signals) + list(chosen.values()), "unit")
    # sample rate
    if fs_hz is None:
        fs_hz = file_fs
    elif file_fs is not None and abs(float(fs_hz) - file_fs) > 1e-3 * file_fs:
        raise field_error("fs_hz", f"must agree with the file's sample rate ({file_fs:g} Hz)", fs_hz)
    if fs_hz is None:
        hint = (" (CWRU files store no rate: 12000 Hz for the 12k files, 48000 Hz for the 48k "
                "and normal-baseline files)") if layout == "cwru" else ""
        raise InputError(f"fs_hz: required for {p.name}: no variable holds the sample rate{hint}")
    b = RecordBuilder("mat", p)
    for var, name in chosen.items():
        q = option_for(quantity, (var, name))
        if q is None and layout in ("cwru", "mfpt") and var in default_names:
            q = "acceleration"
        u = option_for(unit, (var, name))
        why = None
        if u is None and var in default_unit:
            u, why = default_unit[var]
        b.add(name, signals[var], q, u, origin=var, unit_assumed=why or None)
    extra["mat_scalars"] = {k: v for k, v in scalars.items() if _jsonable_scalar(v)}
    if skipped:
        extra["mat_skipped"] = sorted(set(skipped))
    return b.build(fs_hz, start_time, metadata, extra)


def _detect_layout(signals, scalars) -> str:
    if any(_CWRU.match(k) for k in signals):
        return "cwru"
    for k in signals:
        if k.endswith(".gs") and f"{k[:-3]}.sr" in scalars:
            return "mfpt"
    return "generic"


def _number(v, field):
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise field_error(field, "must be a number", v) from None
    return x


def _jsonable_scalar(v) -> bool:
    return isinstance(v, (bool, int, str)) or (isinstance(v, float) and np.isfinite(v))
