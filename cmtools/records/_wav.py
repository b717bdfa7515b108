"""WAV importer (scipy.io.wavfile): the rate is in the file, the unit is not."""

from __future__ import annotations

import warnings

import numpy as np

from cmtools.errors import InputError
from cmtools.records._importing import RecordBuilder, check_path

__all__ = ["from_wav"]

_FULL_SCALE = {np.dtype("uint8"): 128.0, np.dtype("int16"): 32768.0,
               np.dtype("int32"): 2147483648.0, np.dtype("int64"): 9223372036854775808.0}


def from_wav(path, *, names=None, quantity="dimensionless", unit=None, scale=1.0,
             start_time="1970-01-01T00:00:00Z", metadata=None):
    """Read a WAV file into a :class:`~cmtools.records.Record`.

    Integer PCM is normalised to full scale (-1 to 1; 8-bit is offset binary) and multiplied
    by ``scale``; float WAVs are taken as they are, times ``scale``. WAV has no units: say
    what full scale means with ``quantity``, ``scale`` and ``unit``, e.g. an accelerometer
    recorder with 50 g full scale: ``quantity="acceleration", scale=50, unit="g"``.

    Parameters
    ----------
    path : path-like
        The WAV file. Its sample rate is used.
    names : list of str, optional
        Channel names, one per WAV channel; default ``ch0/<quantity>``, ``ch1/<quantity>``...
    quantity : str
        Quantity of every channel (a key of ``QUANTITIES``).
    unit : str, optional
        Unit of ``scale`` (converted to SI, noted); default the quantity's SI unit.
    scale : float
        Value of digital full scale, in ``unit``.
    start_time : str, optional
        ISO-8601 UTC time of the first sample.
    metadata : dict, optional
        Merged over the importer's metadata.
    """
    from scipy.io import wavfile

    p = check_path(path)
    _check_riff_size(p)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", wavfile.WavFileWarning)
            rate, data = wavfile.read(p)
    except Exception as exc:  # scipy raises ValueError, struct.error, EOFError ...
        msg = " ".join(str(exc).split())[:160] or type(exc).__name__
        raise InputError(f"path: must be a readable WAV file ({msg}), got {str(p)!r}") from None
    if data.ndim == 1:
        data = data[:, None]
    if data.shape[0] == 0:
        raise InputError(f"path: must hold at least one sample, got an empty WAV {str(p)!r}")
    n_ch = data.shape[1]
    if names is None:
        names = [f"ch{i}/{quantity}" for i in range(n_ch)]
    elif isinstance(names, str):
        names = [names]
    if len(names) != n_ch:
        raise InputError(f"names: must be {n_ch} names (one per WAV channel), got {len(names)}")
    fs = _FULL_SCALE.get(data.dtype)
    b = RecordBuilder("wav", p)
    for i, name in enumerate(names):
        x = data[:, i]
        if data.dtype == np.uint8:
            x = (x.astype(np.float64) - 128.0) / 128.0
        elif fs is not None:
            x = x.astype(np.float64) / fs
        else:
            x = x.astype(np.float64)
        if scale != 1.0:
            x = x * float(scale)
        b.add(name, x, quantity, unit, origin=f"channel {i}",
              unit_assumed=None if unit is not None or quantity in ("dimensionless",) else
              f"WAV has no unit: full scale = {scale} {unit or 'SI'} assumed")
    extra = {"wav_dtype": str(data.dtype), "wav_full_scale": float(scale)}
    return b.build(float(rate), start_time, metadata, extra)


def _check_riff_size(p) -> None:
    """A WAV file shorter than its RIFF header says is truncated (scipy would read less)."""
    with open(p, "rb") as f:
        head = f.read(12)
    if len(head) < 12 or head[:4] not in (b"RIFF", b"RF64") or head[8:12] != b"WAVE":
        raise InputError(f"path: must be a WAV file (RIFF/WAVE header), got {str(p)!r}")
    declared = int.from_bytes(head[4:8], "little") + 8
    actual = p.stat().st_size
    if head[:4] == b"RIFF" and actual < declared:
        raise InputError(f"path: must be a complete WAV file (the header says {declared} bytes, "
                         f"the file has {actual}: truncated), got {str(p)!r}")
