"""Property test: any valid record survives the HDF5 file exactly."""

from __future__ import annotations

import numpy as np
import pandas as pd
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cmtools.records import QUANTITIES, Channel, Record

_finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
_json = st.recursive(st.none() | st.booleans() | st.integers(-2**53, 2**53) | _finite | st.text(max_size=8),
                     lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=5), c, max_size=3),
                     max_leaves=8)


@st.composite
def records(draw):
    n = draw(st.integers(1, 300))
    n_ch = draw(st.integers(1, 4))
    chans = []
    for i in range(n_ch):
        q = draw(st.sampled_from(sorted(QUANTITIES)))
        axis = draw(st.sampled_from(["", "/x", "/y", "/-z"]))
        data = draw(st.lists(_finite, min_size=n, max_size=n))
        chans.append(Channel(f"c{i}.part-{i}/{q}{axis}", data, q, QUANTITIES[q]))
    fs = draw(st.floats(1e-3, 1e7, allow_nan=False))
    meta = draw(st.dictionaries(st.text(min_size=1, max_size=6), _json, max_size=4))
    gt = None
    if draw(st.booleans()):
        k = draw(st.integers(0, 5))
        gt = pd.DataFrame({"name": [f"l{j}" for j in range(k)], "kind": ["mesh"] * k,
                           "frequency_hz": draw(st.lists(st.floats(0, 1e5), min_size=k, max_size=k)),
                           "harmonic": list(range(k))})
    start = draw(st.datetimes(min_value=pd.Timestamp("1900-01-01").to_pydatetime(),
                              max_value=pd.Timestamp("2200-01-01").to_pydatetime()))
    return Record(chans, fs, start.isoformat() + "Z", meta, gt)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                  HealthCheck.too_slow])
@given(rec=records(), compression=st.sampled_from(["lzf", None]))
def test_hdf5_round_trip_is_exact(tmp_path, rec, compression):
    path = rec.save(tmp_path / "r.h5", compression=compression)
    back = Record.load(path)
    assert back == rec
    for a, b in zip(back.channels, rec.channels):
        assert np.array_equal(a.data, b.data) and a.data.dtype == np.float64
    assert Record.load(rec.save(tmp_path / "s.h5", compression=compression)) == back
    assert (tmp_path / "r.h5").read_bytes() == (tmp_path / "s.h5").read_bytes()
