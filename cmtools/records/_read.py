"""``read_record``: pick the importer from the file's suffix."""

from __future__ import annotations

from pathlib import Path

from cmtools.errors import field_error
from cmtools.records._importing import check_path

__all__ = ["read_record", "SUFFIXES"]

#: suffix -> importer name
SUFFIXES = {".h5": "hdf5", ".hdf5": "hdf5", ".csv": "csv", ".wav": "wav", ".mat": "mat",
            ".tdms": "tdms", ".uff": "uff", ".unv": "uff"}


def read_record(path, **options):
    """Read any supported record file; the suffix picks the importer.

    ``.h5``/``.hdf5`` cmtools HDF5 (:meth:`Record.load`; option ``names``), ``.csv``
    (:func:`from_csv`), ``.wav`` (:func:`from_wav`), ``.mat`` v5 or v7.3 (:func:`from_mat`),
    ``.tdms`` (:func:`from_tdms`, extra ``cmtools[tdms]``), ``.uff``/``.unv``
    (:func:`from_uff`, extra ``cmtools[uff]``). ``options`` go to the importer; an option it
    does not take raises InputError.

    Parameters
    ----------
    path : path-like
        The record file, or the name of a shipped dataset (``cmtools datasets``).
    **options
        Importer options, e.g. ``fs_hz=12000`` (Hz) for a CWRU ``.mat`` file.
    """
    import inspect

    from cmtools.records import _csv, _hdf5, _mat, _tdms, _uff, _wav

    from cmtools.datasets import resolve_record_path

    p = check_path(resolve_record_path(path))
    kind = SUFFIXES.get(p.suffix.lower())
    if kind is None:
        raise field_error("path", f"must end in one of {', '.join(SUFFIXES)}", str(path))
    func = {"hdf5": _hdf5.load_record, "csv": _csv.from_csv, "wav": _wav.from_wav,
            "mat": _mat.from_mat, "tdms": _tdms.from_tdms, "uff": _uff.from_uff}[kind]
    accepted = [n for n, prm in inspect.signature(func).parameters.items()
                if prm.kind == prm.KEYWORD_ONLY or (n != "path" and prm.default is not prm.empty)]
    bad = [k for k in options if k not in accepted]
    if bad:
        raise field_error("options", f"must be options of the {kind} importer "
                          f"({', '.join(accepted)})", bad)
    return func(Path(p), **options)
