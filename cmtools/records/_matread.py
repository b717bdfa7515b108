"""Read the variables of a MATLAB file (v4/v5/v7 via scipy.io, v7.3 via h5py) into a flat dict.

Struct fields become dotted names (``bearing.gs``). Values are 1-D float arrays (signals),
Python numbers or strings (scalars); anything else (cells, objects, matrices) is skipped and
listed.
"""

from __future__ import annotations

import numpy as np

from cmtools.errors import InputError

__all__ = ["read_mat_variables"]

_NUMERIC_CLASSES = {"double", "single", "int8", "uint8", "int16", "uint16", "int32", "uint32",
                    "int64", "uint64", "logical"}


def read_mat_variables(path) -> tuple[dict, list[str], str]:
    """Return ``(variables, skipped, version)`` with version ``"5"`` or ``"7.3"``."""
    import h5py

    if h5py.is_hdf5(path):
        return _read_v73(path) + ("7.3",)
    return _read_v5(path) + ("5",)


def _short(exc) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text[:160]


def _read_v5(path):
    import scipy.io

    try:
        raw = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False, mat_dtype=False)
    except Exception as exc:  # noqa: BLE001 - scipy raises many types for a bad file
        # (ValueError, TypeError, OSError, zlib.error; a v7.3 file whose HDF5 part is damaged
        # reaches here as scipy's "not implemented" error): all mean "unreadable"
        raise InputError(f"path: must be a readable MATLAB file ({_short(exc)}), got {str(path)!r}") from None
    out: dict = {}
    skipped: list[str] = []
    for key, value in raw.items():
        if key.startswith("__"):
            continue
        _flatten_v5(key, value, out, skipped, 0)
    return out, skipped


def _flatten_v5(name, value, out, skipped, depth):
    from scipy.io.matlab import mat_struct

    if isinstance(value, mat_struct):
        if depth >= 4:
            skipped.append(name)
            return
        for field in value._fieldnames:
            _flatten_v5(f"{name}.{field}", getattr(value, field), out, skipped, depth + 1)
        return
    if isinstance(value, str):
        out[name] = value
        return
    if isinstance(value, (int, float, np.generic)) and not isinstance(value, np.ndarray):
        _store_numeric(name, np.asarray(value), out, skipped)
        return
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "biuf":
            _store_numeric(name, value, out, skipped)
            return
        if value.dtype.kind == "U":
            out[name] = str(value) if value.ndim == 0 else " ".join(map(str, value.ravel()))
            return
    skipped.append(name)


def _store_numeric(name, arr, out, skipped):
    arr = np.squeeze(arr)
    if arr.ndim == 0:
        v = arr.item()
        out[name] = bool(v) if arr.dtype.kind == "b" else v
    elif arr.ndim == 1:
        out[name] = np.asarray(arr, dtype=np.float64)
    else:
        skipped.append(name)


def _read_v73(path):
    import h5py

    out: dict = {}
    skipped: list[str] = []
    try:
        with h5py.File(path, "r") as f:
            for key in f:
                if key.startswith("#"):
                    continue
                _flatten_h5(key, f[key], out, skipped, 0)
    except InputError:
        raise
    except Exception as exc:
        raise InputError(f"path: must be a readable MATLAB v7.3 file ({_short(exc)}), got "
                         f"{str(path)!r}") from None
    return out, skipped


def _cls(obj) -> str:
    c = obj.attrs.get("MATLAB_class", b"")
    return c.decode() if isinstance(c, bytes) else str(c)


def _flatten_h5(name, obj, out, skipped, depth):
    import h5py

    cls = _cls(obj)
    if isinstance(obj, h5py.Group):
        if depth >= 4 or (cls and cls != "struct"):
            skipped.append(name)
            return
        for key in obj:
            _flatten_h5(f"{name}.{key}", obj[key], out, skipped, depth + 1)
        return
    if obj.attrs.get("MATLAB_empty", 0):
        skipped.append(name)
        return
    if cls == "char":
        codes = np.asarray(obj[()]).ravel(order="F")
        out[name] = "".join(chr(int(c)) for c in codes)
        return
    if cls and cls not in _NUMERIC_CLASSES:
        skipped.append(name)
        return
    data = obj[()]
    if not isinstance(data, np.ndarray) or data.dtype.kind not in "biuf":
        skipped.append(name)  # complex (compound real/imag), references, ...
        return
    _store_numeric(name, data, out, skipped)
