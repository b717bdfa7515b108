"""Universal File Format importer: type 58 time responses (pyuff, extra ``cmtools[uff]``)."""

from __future__ import annotations

import numpy as np

from cmtools.errors import InputError, field_error
from cmtools.records._importing import RecordBuilder, check_path, optional_import
from cmtools.records._units import quantity_for_unit

__all__ = ["from_uff"]

# UFF 58 "specific data type" of the ordinate -> quantity
_SPEC_TYPES = {2: "pressure", 3: "strain", 5: "temperature", 8: "displacement", 9: "force",
               11: "velocity", 12: "acceleration", 13: "force", 15: "pressure", 19: "speed"}
_DIRS = {0: None, 1: "x", 2: "y", 3: "z", 4: "rx", 5: "ry", 6: "rz",
         -1: "-x", -2: "-y", -3: "-z", -4: "-rx", -5: "-ry", -6: "-rz"}
_ROTATIONAL = {"displacement": "angle", "velocity": "angular_velocity",
               "acceleration": "angular_acceleration", "force": "torque"}


def from_uff(path, *, names=None, quantity=None, unit=None, start_time="1970-01-01T00:00:00Z",
             metadata=None):
    """Read the type-58 time-response sets of a UFF file (``.uff``/``.unv``) into a Record.

    Needs pyuff (``pip install cmtools[uff]``). The sample rate is ``1 / abscissa_inc``; the
    quantity comes from the ordinate's specific data type (12 acceleration, 11 velocity,
    8 displacement, 9/13 force ...; rotational directions give the angular quantity), the
    unit from the ordinate axis label when it has one (converted to SI and noted), else SI
    (noted). Channel names are ``node<N>/<quantity>/<direction>``.

    Parameters
    ----------
    path : path-like
        The UFF file (ASCII or binary 58 sets).
    names : list of str, optional
        One channel name per type-58 set, in file order.
    quantity, unit : str, optional
        Override the quantity / unit of every set.
    start_time : str, optional
        ISO-8601 UTC time of the first sample (UFF 58 stores none).
    metadata : dict, optional
        Merged over the importer's metadata.
    """
    pyuff = optional_import("pyuff", "uff", "from_uff")
    p = check_path(path)
    try:
        uff = pyuff.UFF(str(p))
        types = list(uff.get_set_types())
        idx = [i for i, t in enumerate(types) if int(t) == 58]
        sets = [uff.read_sets(i) for i in idx]
    except InputError:
        raise
    except Exception as exc:
        msg = " ".join(str(exc).split())[:160] or type(exc).__name__
        raise InputError(f"path: must be a readable UFF file ({msg}), got {str(p)!r}") from None
    if not sets:
        raise field_error("path", "must hold at least one complete UFF type-58 data set "
                          "(each set ends with a line '    -1'; is the file truncated?)", str(p))
    sets = [s for s in sets if int(s.get("func_type", 0)) == 1]
    if not sets:
        raise InputError(f"path: must hold type-58 time responses (function type 1), got none "
                         f"in {str(p)!r}")
    if names is not None and len(names) != len(sets):
        raise InputError(f"names: must be {len(sets)} names (one per time-response set), "
                         f"got {len(names)}")
    b = RecordBuilder("uff", p)
    incs = []
    descr = {}
    for k, s in enumerate(sets):
        data = np.asarray(s["data"])
        n_pts = int(s.get("num_pts", data.shape[0]) or data.shape[0])
        if data.ndim != 1 or data.shape[0] != n_pts:
            raise InputError(f"set {k}: must hold the {n_pts} points its header announces, got "
                             f"{data.shape[0]} (truncated?) in {str(p)!r}")
        if data.dtype.kind == "c":
            raise InputError(f"set {k}: must be real (a time response), got complex data")
        inc = float(s.get("abscissa_inc", 0) or 0)
        if not inc > 0:
            x = np.asarray(s.get("x", []), dtype=float)
            inc = float((x[-1] - x[0]) / (len(x) - 1)) if len(x) > 1 else 0.0
        incs.append(inc)
        lab = str(s.get("ordinate_axis_units_lab", "") or "").strip()
        u = unit if unit is not None else (lab or None)
        direction = int(s.get("rsp_dir", 0) or 0)
        q = quantity
        if q is None:
            q = _SPEC_TYPES.get(int(s.get("ordinate_spec_data_type", 0) or 0))
            if q in _ROTATIONAL and abs(direction) >= 4:
                q = _ROTATIONAL[q]
        if q is None and u is not None:
            q = quantity_for_unit(u)
        if q is None:
            raise InputError(f"quantity: required for UFF set {k} (its data type says nothing; "
                             "pass quantity=...)")
        if names is not None:
            name = names[k]
        else:
            axis = _DIRS.get(direction)
            name = f"node{int(s.get('rsp_node', k))}/{q}" + (f"/{axis}" if axis else "")
            while name in b.origins:
                name = name.replace("/", "_b/", 1)
        b.add(name, data, q, u, origin=f"set {k}")
        descr[name] = str(s.get("id1", "")).strip()
    if not incs[0] > 0 or any(abs(i - incs[0]) > 1e-9 * incs[0] for i in incs):
        raise InputError(f"abscissa_inc: must be one positive step for every set, got "
                         f"{sorted(set(incs))}")
    extra = {"uff_descriptions": descr}
    fs = 1.0 / incs[0]
    # ASCII UFF prints the step with 6 digits (1/2048 s -> 4.88281e-04 -> 2048.001 Hz): snap a
    # rate within that precision of a whole number of Hz, and say so
    if abs(fs - round(fs)) <= 5e-6 * fs and fs != round(fs):
        extra["uff_fs_hz_printed"] = fs
        fs = float(round(fs))
    return b.build(fs, start_time, metadata, extra)
