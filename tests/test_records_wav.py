"""WAV importer: rate from the file, full scale and unit from the caller."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.io import wavfile

from cmtools.errors import InputError
from cmtools.records import from_wav, read_record


@pytest.mark.parametrize("dtype, full_scale", [(np.int16, 32768.0), (np.int32, 2147483648.0),
                                               (np.float32, 1.0)])
def test_round_trip(tmp_path, dtype, full_scale):
    rng = np.random.default_rng(5)
    if np.dtype(dtype).kind == "f":
        raw = rng.uniform(-1, 1, size=(3000, 2)).astype(dtype)
    else:
        raw = rng.integers(np.iinfo(dtype).min, np.iinfo(dtype).max, size=(3000, 2), dtype=dtype)
    path = tmp_path / "r.wav"
    wavfile.write(path, 25600, raw)
    r = read_record(path, names=["hss/acceleration/x", "hss/acceleration/y"], quantity="acceleration",
                    scale=50.0, unit="g")
    assert r.fs_hz == 25600.0 and r.n_samples == 3000
    expected = raw[:, 1].astype(np.float64) / full_scale * 50.0 * 9.80665
    np.testing.assert_allclose(r["hss/acceleration/y"], expected, rtol=1e-14, atol=1e-12)
    assert r.channel("hss/acceleration/x").unit == "m/s^2"
    assert r.metadata["unit_conversions"]["hss/acceleration/x"] == "g -> m/s^2 (x 9.80665)"


def test_uint8_is_offset_binary_and_default_names(tmp_path):
    path = tmp_path / "r.wav"
    wavfile.write(path, 8000, np.array([0, 128, 255], dtype=np.uint8))
    r = from_wav(path)
    assert r.names == ("ch0/dimensionless",)
    assert r["ch0/dimensionless"].tolist() == [-1.0, 0.0, 127 / 128]


def test_wrong_number_of_names(tmp_path):
    path = tmp_path / "r.wav"
    wavfile.write(path, 8000, np.zeros((10, 2), dtype=np.int16))
    with pytest.raises(InputError) as e:
        from_wav(path, names=["a/voltage"])
    assert str(e.value) == "names: must be 2 names (one per WAV channel), got 1"


@pytest.mark.parametrize("keep", [10, 30, 44, 1001])
def test_truncated_or_corrupt(tmp_path, keep):
    path = tmp_path / "r.wav"
    wavfile.write(path, 8000, np.zeros(1000, dtype=np.int16))
    bad = tmp_path / "bad.wav"
    bad.write_bytes(path.read_bytes()[:keep])
    with pytest.raises(InputError) as e:
        from_wav(bad)
    assert str(e.value).startswith("path: must be") and "\n" not in str(e.value)


def test_not_a_wav(tmp_path):
    bad = tmp_path / "bad.wav"
    bad.write_bytes(b"RIFX" + b"\0" * 100)
    with pytest.raises(InputError):
        from_wav(bad)
