"""The :class:`Record`: named channels sampled together, with metadata and ground truth."""

from __future__ import annotations

import math
import os
from pathlib import Path
from collections.abc import Mapping
from typing import Iterable, Sequence

import numpy as np
import pandas as pd

from cmtools.errors import InputError, field_error
from cmtools.records._channel import Channel, check_channel_name
from cmtools.records._meta import check_ground_truth, check_metadata
from cmtools.records._time import normalise_start_time, shift_start_time

__all__ = ["Record"]


def _check_fs(fs_hz) -> float:
    if isinstance(fs_hz, bool) or not isinstance(fs_hz, (int, float, np.integer, np.floating)):
        raise field_error("fs_hz", "must be a finite number > 0 (Hz)", fs_hz)
    fs = float(fs_hz)
    if not math.isfinite(fs) or fs <= 0:
        raise field_error("fs_hz", "must be a finite number > 0 (Hz)", fs_hz)
    return fs


class Record:
    """Channels sampled together at one rate, with a start time, metadata and ground truth.

    Parameters
    ----------
    channels : sequence of Channel, or mapping name -> Channel
        At least one; unique names; all the same length.
    fs_hz : float
        Sample rate of every channel. Unit: Hz.
    start_time : str, datetime or numpy.datetime64, optional
        Time of the first sample, ISO-8601 with ``Z`` or an offset; stored in UTC as
        ``YYYY-MM-DDTHH:MM:SS[.ffffff]Z``. Default ``"1970-01-01T00:00:00Z"`` (unknown).
    metadata : dict, optional
        Free JSON-serialisable data. Conventional keys: ``speed_rpm`` (operating speed of the
        drivetrain's reference shaft, rpm), ``drivetrain`` (preset name or file), ``source``
        (``"field"`` or ``"simulated"``), ``simulation`` (settings), ``unit_conversions``
        (channel -> conversion done by an importer), ``importer``, ``file``.
    ground_truth : pandas.DataFrame, optional
        What a simulator put in: at least ``name``, ``kind``, ``frequency_hz`` (Hz) and
        ``below_nyquist`` (computed from ``fs_hz`` when absent); other columns are kept.

    Examples
    --------
    >>> import numpy as np
    >>> from cmtools.records import Channel, Record
    >>> t = np.arange(1000) / 1000.0
    >>> rec = Record([Channel("hss/acceleration/y", np.sin(2 * np.pi * 50 * t), "acceleration",
    ...                       "m/s^2")], fs_hz=1000.0, metadata={"speed_rpm": 1790.0})
    >>> rec.duration_s
    1.0
    """

    __slots__ = ("_channels", "_index", "fs_hz", "start_time", "metadata", "ground_truth")

    def __init__(self, channels, fs_hz, start_time="1970-01-01T00:00:00Z", metadata=None,
                 ground_truth=None):
        if isinstance(channels, Channel):
            channels = [channels]
        elif isinstance(channels, Mapping):
            for key, ch in channels.items():
                if isinstance(ch, Channel) and key != ch.name:
                    raise field_error(f"channels[{key!r}]", "must be the channel of that name",
                                      ch.name)
            channels = list(channels.values())
        if not isinstance(channels, Iterable) or isinstance(channels, (str, bytes)):
            raise field_error("channels", "must be a list of Channel", type(channels).__name__)
        channels = tuple(channels)
        if not channels:
            raise field_error("channels", "must hold at least one Channel", [])
        for i, ch in enumerate(channels):
            if not isinstance(ch, Channel):
                raise field_error(f"channels[{i}]", "must be a cmtools.records.Channel",
                                  type(ch).__name__)
        index: dict[str, int] = {}
        for i, ch in enumerate(channels):
            if ch.name in index:
                raise field_error(f"channels[{i}].name", "must be unique", ch.name)
            index[ch.name] = i
        n = len(channels[0])
        for ch in channels[1:]:
            if len(ch) != n:
                raise InputError(f"channels: must all have the same length, got {len(ch)} "
                                 f"samples in {ch.name!r} and {n} in {channels[0].name!r}")
        self._channels = channels
        self._index = index
        self.fs_hz = _check_fs(fs_hz)
        self.start_time = normalise_start_time(start_time)
        self.metadata = check_metadata(metadata)
        self.ground_truth = check_ground_truth(ground_truth, self.fs_hz)

    # ---- construction helpers -------------------------------------------------------------
    @classmethod
    def from_arrays(cls, arrays: Mapping[str, object], fs_hz: float, *, units=None, **kwargs):
        """Build a record from ``{name: samples}``; each quantity comes from its name.

        Parameters
        ----------
        arrays : mapping str -> array_like
            Channel name -> samples, e.g. ``{"generator/torque": torque_n_m}``.
        fs_hz : float
            Sample rate. Unit: Hz.
        units : mapping str -> str, optional
            Units other than SI, per channel; converted with :func:`to_si` and noted in
            ``metadata["unit_conversions"]``.
        **kwargs
            ``start_time``, ``metadata``, ``ground_truth`` as for :class:`Record`.
        """
        from cmtools.records._units import to_si

        units = dict(units or {})
        unknown = set(units) - set(arrays)
        if unknown:
            raise field_error("units", f"must name channels of the record ({', '.join(arrays)})",
                              sorted(unknown))
        notes = {}
        chans = []
        for name, data in arrays.items():
            _, quantity, _ = check_channel_name(name)
            values, note = to_si(data, units.get(name), quantity, f"units[{name!r}]") \
                if name in units else (data, None)
            if note:
                notes[name] = note
            chans.append(Channel(name, values, quantity))
        meta = dict(kwargs.pop("metadata", None) or {})
        if notes:
            meta.setdefault("unit_conversions", {}).update(notes)
        return cls(chans, fs_hz, metadata=meta, **kwargs)

    # ---- access ---------------------------------------------------------------------------
    @property
    def channels(self) -> tuple[Channel, ...]:
        """The channels, in order."""
        return self._channels

    @property
    def names(self) -> tuple[str, ...]:
        """Channel names, in order."""
        return tuple(ch.name for ch in self._channels)

    @property
    def n_samples(self) -> int:
        """Samples per channel."""
        return len(self._channels[0])

    @property
    def duration_s(self) -> float:
        """``n_samples / fs_hz``. Unit: s."""
        return self.n_samples / self.fs_hz

    @property
    def speed_rpm(self) -> float | None:
        """``metadata["speed_rpm"]`` (reference-shaft speed, rpm) or None."""
        v = self.metadata.get("speed_rpm")
        return None if v is None else float(v)

    def channel(self, name: str) -> Channel:
        """The channel called ``name``; an unknown name raises InputError listing the names."""
        try:
            return self._channels[self._index[name]]
        except (KeyError, TypeError):
            raise field_error("channel", f"must be one of {', '.join(self.names)}",
                              name) from None

    def __getitem__(self, name: str) -> np.ndarray:
        """``record[name]`` is ``record.channel(name).data``."""
        return self.channel(name).data

    def __contains__(self, name) -> bool:
        return name in self._index

    def __iter__(self):
        return iter(self._channels)

    def __len__(self) -> int:
        return len(self._channels)

    def time_s(self) -> np.ndarray:
        """Sample times from the first sample, ``arange(n_samples) / fs_hz``. Unit: s."""
        return np.arange(self.n_samples, dtype=np.float64) / self.fs_hz

    def _replace(self, channels, start_time=None) -> "Record":
        return Record(channels, self.fs_hz, start_time or self.start_time, self.metadata,
                      self.ground_truth)

    def select(self, names: str | Sequence[str]) -> "Record":
        """A record with only the channels ``names`` (in that order); same metadata."""
        if isinstance(names, str):
            names = [names]
        return self._replace([self.channel(n) for n in names])

    def segment(self, start_s: float = 0.0, stop_s: float | None = None) -> "Record":
        """The samples with ``start_s <= t < stop_s`` (a view, no copy); start time moved.

        Parameters
        ----------
        start_s, stop_s : float
            Times from the first sample. Unit: s. ``stop_s=None`` means the end.
        """
        i0 = max(0, int(math.ceil(float(start_s) * self.fs_hz - 1e-9)))
        i1 = self.n_samples if stop_s is None else min(
            self.n_samples, int(math.ceil(float(stop_s) * self.fs_hz - 1e-9)))
        if i1 <= i0:
            raise InputError(f"segment: must hold at least one sample, got start_s={start_s!r}, "
                             f"stop_s={stop_s!r} in a {self.duration_s:g} s record")
        chans = [Channel(c.name, c.data[i0:i1], c.quantity, c.unit) for c in self._channels]
        return self._replace(chans, shift_start_time(self.start_time, i0 / self.fs_hz))

    # ---- tables and figures ---------------------------------------------------------------
    def to_frame(self) -> pd.DataFrame:
        """Time-indexed table: index ``time_s`` (s), one column per channel (SI units).

        Units are in ``frame.attrs["units"]`` (name -> unit).
        """
        frame = pd.DataFrame({ch.name: ch.data for ch in self._channels},
                             index=pd.Index(self.time_s(), name="time_s"))
        frame.attrs["units"] = {ch.name: ch.unit for ch in self._channels}
        frame.attrs["fs_hz"] = self.fs_hz
        frame.attrs["start_time"] = self.start_time
        return frame

    def summary(self) -> pd.DataFrame:
        """One row per channel: name, quantity, unit, mean, rms, min, max (SI units)."""
        rows = []
        for ch in self._channels:
            d = ch.data
            rows.append({"name": ch.name, "quantity": ch.quantity, "unit": ch.unit,
                         "mean": float(d.mean()), "rms": float(np.sqrt(np.mean(d * d))),
                         "min": float(d.min()), "max": float(d.max())})
        return pd.DataFrame(rows)

    def plot(self, ax=None, *, max_points: int = 20000):
        """Time traces, one axes per unit (channels sharing a unit share an axes).

        Parameters
        ----------
        ax : matplotlib Axes or sequence of Axes, optional
            One axes per distinct unit, in order of first appearance; created when None.
        max_points : int
            Long channels are drawn as their min/max envelope over about this many points,
            so peaks stay visible.

        Returns
        -------
        list of matplotlib Axes
        """
        from cmtools.records._plot import plot_record

        return plot_record(self, ax, max_points)

    # ---- files ----------------------------------------------------------------------------
    def save(self, path: str | os.PathLike, compression: str | None = "lzf"):
        """Write the record to a cmtools HDF5 file, atomically (see ``FORMAT.md``).

        Parameters
        ----------
        path : path-like
            Target file, conventionally ``.h5``.
        compression : {"lzf", None, "gzip"}
            Per-channel filter. ``"lzf"`` (default) is lossless and about as fast as the disk
            for vibration data; ``None`` is fastest; ``"gzip"`` is smallest but writes
            10-20x slower.

        Returns
        -------
        pathlib.Path
        """
        from cmtools.records._hdf5 import save_record

        return save_record(self, path, compression=compression)

    def to_csv(self, path: str | os.PathLike, *, float_format: str = "%.17g"):
        """Write ``time_s`` and one ``<name> [<unit>]`` column per channel, atomically.

        :func:`cmtools.records.from_csv` reads it back (``%.17g`` round-trips float64
        exactly). The metadata and ground truth are not written: use :meth:`save` for those.

        Returns
        -------
        pathlib.Path
        """
        from cmtools._atomic import atomic_path

        frame = self.to_frame()
        frame.columns = [f"{ch.name} [{ch.unit}]" for ch in self._channels]
        with atomic_path(path) as tmp:
            frame.to_csv(tmp, index=True, index_label="time_s", float_format=float_format)
        return Path(path)

    @classmethod
    def load(cls, path: str | os.PathLike, names: Sequence[str] | None = None) -> "Record":
        """Read a cmtools HDF5 record (``names``: only these channels)."""
        from cmtools.records._hdf5 import load_record

        return load_record(path, names=names)

    # ---- comparison and display -----------------------------------------------------------
    def __eq__(self, other) -> bool:
        if not isinstance(other, Record):
            return NotImplemented
        if (self.names != other.names or self.fs_hz != other.fs_hz
                or self.start_time != other.start_time or self.metadata != other.metadata):
            return False
        if not all(a == b for a, b in zip(self._channels, other._channels)):
            return False
        a, b = self.ground_truth, other.ground_truth
        if a is None or b is None:
            return a is None and b is None
        try:
            pd.testing.assert_frame_equal(a, b, check_dtype=False, check_column_type=False,
                                          check_index_type=False)
        except AssertionError:
            return False
        return True

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        head = (f"Record({len(self._channels)} channel{'s' if len(self._channels) != 1 else ''}"
                f" x {self.n_samples} samples, fs {self.fs_hz:g} Hz, {self.duration_s:.6g} s, "
                f"start {self.start_time}")
        for key in ("source", "speed_rpm", "drivetrain"):
            if key in self.metadata:
                head += f", {key} {self.metadata[key]}"
        if self.ground_truth is not None:
            head += f", ground truth {len(self.ground_truth)} lines"
        width = max(len(n) for n in self.names)
        lines = [f"  {ch.name:<{width}}  {ch.quantity} [{ch.unit}]" for ch in self._channels]
        return head + ")\n" + "\n".join(lines)
