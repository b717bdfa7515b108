"""read_record: dispatch on the suffix, unknown suffixes and options."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from cmtools.errors import InputError
from cmtools.records import SUFFIXES, Channel, Record, read_record


def test_suffixes_cover_the_formats():
    assert set(SUFFIXES) == {".h5", ".hdf5", ".csv", ".wav", ".mat", ".tdms", ".uff", ".unv"}


def test_dispatch_hdf5_and_upper_case_suffix(tmp_path):
    r = Record([Channel("a/torque", np.arange(4.0))], 10.0)
    r.save(tmp_path / "r.HDF5")
    assert read_record(tmp_path / "r.HDF5") == r
    assert read_record(str(tmp_path / "r.HDF5"), names=["a/torque"]) == r


def test_unknown_suffix_missing_file_and_bad_option(tmp_path):
    p = tmp_path / "r.xyz"
    p.write_text("x")
    with pytest.raises(InputError) as e:
        read_record(p)
    assert str(e.value).startswith("path: must end in one of .h5, .hdf5, .csv")
    with pytest.raises(InputError) as e:
        read_record(tmp_path / "none.csv")
    assert str(e.value).startswith("path: must be an existing file")
    c = tmp_path / "r.csv"
    c.write_text("a/torque\n1\n")
    with pytest.raises(InputError) as e:
        read_record(c, fs=10)
    assert str(e.value).startswith("options: must be options of the csv importer") and "fs_hz" in str(e.value)


@pytest.mark.parametrize("suffix, module, extra", [(".tdms", "nptdms", "tdms"), (".uff", "pyuff", "uff"),
                                                   (".unv", "pyuff", "uff")])
def test_missing_optional_library_names_the_extra(tmp_path, monkeypatch, suffix, module, extra):
    path = tmp_path / f"r{suffix}"
    path.write_bytes(b"anything")
    monkeypatch.setitem(sys.modules, module, None)  # makes `import module` raise ImportError
    with pytest.raises(InputError) as e:
        read_record(path)
    assert f"pip install cmtools[{extra}]" in str(e.value) and "\n" not in str(e.value)
