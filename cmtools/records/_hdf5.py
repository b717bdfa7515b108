"""cmtools HDF5 record files: writer and reader (layout in ``FORMAT.md``)."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pandas as pd

from cmtools import __version__
from cmtools._atomic import atomic_path
from cmtools.errors import InputError, field_error
from cmtools.records._channel import Channel

__all__ = ["save_record", "load_record", "FORMAT_NAME", "FORMAT_VERSION", "is_cmtools_hdf5"]

FORMAT_NAME = "cmtools-record"
FORMAT_VERSION = 1
CHUNK_SAMPLES = 1 << 17  # 1 MiB of float64 per chunk
_COMPRESSIONS = ("lzf", "gzip", None)


def _dataset_name(channel_name: str) -> str:
    return channel_name.replace("/", ":")


def _gcpl():
    """Group creation property list without modification times (deterministic bytes)."""
    pl = h5py.h5p.create(h5py.h5p.GROUP_CREATE)
    pl.set_obj_track_times(False)
    return pl


def _group(parent: h5py.Group, name: str) -> h5py.Group:
    gid = h5py.h5g.create(parent.id, name.encode(), gcpl=_gcpl())
    return h5py.Group(gid)


def _check_compression(compression):
    if isinstance(compression, str) and compression.lower() == "none":
        compression = None
    if compression not in _COMPRESSIONS:
        raise field_error("compression", "must be 'lzf', 'gzip' or None", compression)
    return compression


def save_record(record, path, compression="lzf") -> Path:
    """Write ``record`` to ``path`` (cmtools HDF5, format version 1), atomically."""
    compression = _check_compression(compression)
    path = Path(path)
    if path.suffix.lower() not in (".h5", ".hdf5"):
        raise field_error("path", "must end in .h5 or .hdf5 (Record.save writes cmtools HDF5; "
                          "use Record.to_csv for CSV)", str(path))
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w", libver=("earliest", "v110"), track_order=False) as f:
            _write(f, record, compression)
    return path


def _write(f: h5py.File, record, compression) -> None:
    f.attrs["cmtools_format"] = FORMAT_NAME
    f.attrs["format_version"] = np.int64(FORMAT_VERSION)
    f.attrs["writer"] = f"cmtools {__version__}"
    f.attrs["fs_hz"] = np.float64(record.fs_hz)
    f.attrs["n_samples"] = np.int64(record.n_samples)
    f.attrs["start_time"] = record.start_time
    f.attrs["channels"] = json.dumps(list(record.names))
    f.attrs["metadata"] = json.dumps(record.metadata, ensure_ascii=False, allow_nan=False)
    grp = _group(f, "channels")
    n = record.n_samples
    for ch in record.channels:
        write_channel(grp, ch, n, compression)
    if record.ground_truth is not None:
        _write_table(_group(f, "ground_truth"), record.ground_truth)


def write_channel(grp: h5py.Group, ch: Channel, n: int, compression) -> None:
    """Write one channel dataset (chunked, optional filter, no timestamps)."""
    n_chunks = -(-n // CHUNK_SAMPLES)
    chunk = -(-n // n_chunks)  # equal chunks of at most 1 MiB: no padded tail chunk
    ds = grp.create_dataset(
        _dataset_name(ch.name), data=ch.data, dtype="<f8", chunks=(chunk,),
        compression=compression, compression_opts=(4 if compression == "gzip" else None),
        shuffle=False, track_times=False,
    )
    ds.attrs["name"] = ch.name
    ds.attrs["quantity"] = ch.quantity
    ds.attrs["unit"] = ch.unit


def _column_kind(series: pd.Series) -> str:
    if pd.api.types.is_bool_dtype(series.dtype):
        return "bool"
    if pd.api.types.is_integer_dtype(series.dtype) and not series.isna().any():
        return "int"
    if pd.api.types.is_numeric_dtype(series.dtype):
        return "float"
    if all(isinstance(v, str) for v in series.tolist()):
        return "str"
    return "json"


def _json_cell(v):
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and v != v:
        return None
    return v


def _fixed_utf8(cells) -> np.ndarray:
    """Text cells as fixed-length UTF-8 (gzip-compressed on write): a ground truth's names
    and notes repeat a few words, so 20 k names take about 50 kB where variable-length
    strings took 1.3 MB (tests/test_records_hdf5.py); a 60 s simulated record drops from
    27.2 to 22.2 MB."""
    raw = [str(c).encode("utf-8") for c in cells]
    width = max([1] + [len(b) for b in raw])
    return np.array(raw, dtype=h5py.string_dtype("utf-8", width))


def _write_table(grp: h5py.Group, table: pd.DataFrame) -> None:
    grp.attrs["columns"] = json.dumps([str(c) for c in table.columns])
    grp.attrs["n_rows"] = np.int64(len(table))
    for i, col in enumerate(table.columns):
        s = table[col]
        kind = _column_kind(s)
        if kind == "bool":
            data = s.to_numpy(dtype=np.uint8)
        elif kind == "int":
            data = s.to_numpy(dtype=np.int64)
        elif kind == "float":
            data = s.to_numpy(dtype=np.float64, na_value=np.nan)
        else:
            cells = (s.tolist() if kind == "str"
                     else [json.dumps(_json_cell(v), default=str) for v in s.tolist()])
            data = _fixed_utf8(cells)
        packed = data.dtype.kind == "S" and len(data) > 0
        ds = grp.create_dataset(f"{i:04d}", data=data, track_times=False,
                                compression="gzip" if packed else None,
                                compression_opts=9 if packed else None)
        ds.attrs["name"] = str(col)
        ds.attrs["kind"] = kind


def _read_table(grp: h5py.Group) -> pd.DataFrame:
    columns = json.loads(grp.attrs["columns"])
    data = {}
    for i, col in enumerate(columns):
        ds = grp[f"{i:04d}"]
        kind = ds.attrs["kind"]
        if kind == "bool":
            data[col] = ds[()].astype(bool)
        elif kind in ("int", "float"):
            data[col] = ds[()]
        elif kind == "str":
            data[col] = [v.decode("utf-8") for v in ds[()]]
        else:
            data[col] = [json.loads(v) for v in ds[()]]
    n = int(grp.attrs["n_rows"])
    return pd.DataFrame(data, index=pd.RangeIndex(n), columns=columns)


def is_cmtools_hdf5(path) -> bool:
    """True when ``path`` is an HDF5 file with ``cmtools_format = "cmtools-record"``."""
    try:
        with h5py.File(path, "r") as f:
            return _attr_str(f.attrs.get("cmtools_format")) == FORMAT_NAME
    except (OSError, ValueError):
        return False


def _attr_str(v):
    return v.decode() if isinstance(v, bytes) else v


def load_record(path, names=None):
    """Read a cmtools HDF5 record; a file that is not one raises a one-line InputError."""
    from cmtools.records._record import Record

    path = Path(path)
    if not path.is_file():
        raise field_error("path", "must be an existing file", str(path))
    try:
        f = h5py.File(path, "r")
    except (OSError, ValueError) as exc:
        raise InputError(f"path: must be a readable HDF5 file ({_short(exc)}), got "
                         f"{str(path)!r}") from None
    try:
        with f:
            fmt = _attr_str(f.attrs.get("cmtools_format"))
            if fmt != FORMAT_NAME:
                raise InputError(f"path: must be a cmtools record file (root attribute "
                                 f"cmtools_format = {FORMAT_NAME!r}; use read_record for other "
                                 f"formats), got {str(path)!r} with cmtools_format={fmt!r}")
            version = int(f.attrs.get("format_version", -1))
            if version > FORMAT_VERSION:
                raise InputError(f"format_version: must be <= {FORMAT_VERSION} (this cmtools "
                                 f"{__version__} reads up to version {FORMAT_VERSION}; upgrade "
                                 f"cmtools), got {version} in {str(path)!r}")
            if version < 1:
                raise field_error("format_version", "must be a positive integer", version)
            order = json.loads(f.attrs["channels"])
            if names is not None:
                names = [names] if isinstance(names, str) else list(names)
                unknown = [n for n in names if n not in order]
                if unknown:
                    raise field_error("names", f"must be channels of {path.name} "
                                      f"({', '.join(order)})", unknown)
                order = names
            grp = f["channels"]
            _check_shapes(f, grp, order, path)
            chans = []
            for name in order:
                ds = grp[_dataset_name(name)]
                chans.append(Channel(name, ds[()], _attr_str(ds.attrs["quantity"]),
                                     _attr_str(ds.attrs["unit"])))
            truth = _read_table(f["ground_truth"]) if "ground_truth" in f else None
            return Record(chans, float(f.attrs["fs_hz"]), _attr_str(f.attrs["start_time"]),
                          json.loads(f.attrs["metadata"]), truth)
    except InputError:
        raise
    except (OSError, KeyError, ValueError, TypeError, RuntimeError) as exc:
        raise InputError(f"path: must be an intact cmtools record file ({_short(exc)}), got "
                         f"{str(path)!r}") from None


def _check_shapes(f, grp, order, path) -> None:
    """Every channel 1-D, of the declared ``n_samples``, and all of them fitting in memory,
    checked from the header before any data is read."""
    from cmtools.guard import check_allocation

    declared = f.attrs.get("n_samples")
    total = 0
    for name in order:
        ds = grp[_dataset_name(name)]
        if ds.ndim != 1:
            raise field_error(f"channels/{name}", "must be a 1-D dataset", ds.shape)
        if ds.dtype.kind not in "fiu":
            raise field_error(f"channels/{name}", "must hold numbers", str(ds.dtype))
        if declared is not None and int(ds.shape[0]) != int(declared):
            raise InputError(f"n_samples: must equal the length of every channel, got "
                             f"{int(declared)} with {ds.shape[0]} samples in {name!r} of "
                             f"{path.name}")
        total += int(ds.shape[0]) * 8
    check_allocation(total, "path", f"the channels of {path.name} ({len(order)} channels)",
                     yes=True, value=str(path))


def _short(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) < 160 else text[:157] + "..."
