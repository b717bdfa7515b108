"""Real bearing records (../shared/datasets/real): envelope spectra find the documented
race faults at the nominal speed; the healthy record shows no bearing-fault line.

Bearing lines from the README geometry with the closed forms (outer race fixed, contact
angle 0): BPFO = n/2 fr (1 - d/D), BPFI = n/2 fr (1 + d/D). Acceptance: CWRU within 1 %,
MFPT within 1.5 % (its true shaft rate is 24.8 Hz against the nominal 25 Hz).
"""

import json

import numpy as np
import pytest
import scipy.io

from cmtools.analysis import envelope_spectrum, find_peaks

SEARCH = 0.03          # look for the line within +-3 % of the prediction ...
MIN_SNR_FAULT = 20.0   # ... and require it to stand 20x above the local median floor


def bearing_lines(b: dict, shaft_hz: float) -> dict:
    r = b["ball_diameter_in"] / b["pitch_diameter_in"] * np.cos(np.radians(b["contact_angle_deg"]))
    n = b["n_balls"]
    return {"BPFO": n / 2 * shaft_hz * (1 - r), "BPFI": n / 2 * shaft_hz * (1 + r)}


def cwru(shared_dir, record):
    base = shared_dir / "datasets" / "real" / "cwru_bearing"
    meta = json.loads((base / "metadata.json").read_text())
    rec = next(r for r in meta["records"] if r["file"] == record)
    m = scipy.io.loadmat(base / rec["file"])
    x = np.asarray(m[rec["channels"][rec["analyse"]["channel"]]], float).ravel()
    rpm = float(np.ravel(m[rec["rpm_key"]])[0])
    return x, float(rec["fs_hz"]), rpm, meta["bearings"][rec["analyse"]["bearing"]], rec


def mfpt(shared_dir, record):
    base = shared_dir / "datasets" / "real" / "mfpt_bearing"
    meta = json.loads((base / "metadata.json").read_text())
    rec = next(r for r in meta["records"] if r["file"] == record)
    s = scipy.io.loadmat(base / rec["file"], squeeze_me=True, struct_as_record=False)["bearing"]
    assert float(s.sr) == rec["fs_hz"]
    return (np.asarray(s.gs, float), float(s.sr), 60.0 * rec["shaft_hz_nominal"],
            meta["bearings"][rec["analyse"]["bearing"]], rec)


def fault_line_error(x, fs, rpm, bearing, line):
    es = envelope_spectrum(x, fs, fmax_hz=500.0)          # band by kurtogram
    pk = find_peaks(es.spectrum, band_hz=(5.0, 500.0))
    expected = bearing_lines(bearing, rpm / 60.0)[line]
    i = pk.nearest(expected, SEARCH * expected)
    return es, pk, expected, i


@pytest.mark.parametrize("record", ["12k_Drive_End_IR007_0_105.mat", "12k_Drive_End_OR007at6_0_130.mat",
                                    "12k_Fan_End_OR007at6_0_294.mat"])
def test_cwru_race_faults_within_1_percent(shared_dir, record):
    x, fs, rpm, bearing, rec = cwru(shared_dir, record)
    line = rec["analyse"]["fault_line"]
    es, pk, expected, i = fault_line_error(x, fs, rpm, bearing, line)
    assert i is not None, f"no {line} peak near {expected:.2f} Hz"
    assert abs(pk.frequency_hz[i] / expected - 1) < 0.01
    assert pk.snr[i] > MIN_SNR_FAULT
    # the 2nd harmonic is there too
    j = pk.nearest(2 * expected, SEARCH * 2 * expected)
    assert j is not None and abs(pk.frequency_hz[j] / (2 * expected) - 1) < 0.01


@pytest.mark.parametrize("record", ["InnerRaceFault_vload_1.mat", "InnerRaceFault_vload_7.mat",
                                    "OuterRaceFault_vload_1.mat", "OuterRaceFault_vload_7.mat"])
def test_mfpt_race_faults_within_1p5_percent_at_nominal_speed(shared_dir, record):
    x, fs, rpm, bearing, rec = mfpt(shared_dir, record)
    line = rec["analyse"]["fault_line"]
    es, pk, expected, i = fault_line_error(x, fs, rpm, bearing, line)
    assert i is not None, f"no {line} peak near {expected:.2f} Hz"
    assert abs(pk.frequency_hz[i] / expected - 1) < 0.015
    assert pk.snr[i] > MIN_SNR_FAULT


def test_cwru_healthy_record_has_no_bearing_fault_line(shared_dir):
    x, fs, rpm, bearing, rec = cwru(shared_dir, "normal_0_97.mat")
    assert rec["condition"] == "healthy" and fs == 48_000.0
    es = envelope_spectrum(x, fs, fmax_hz=500.0)
    pk = find_peaks(es.spectrum, band_hz=(5.0, 500.0))
    shaft = rpm / 60.0
    for name, f in bearing_lines(bearing, shaft).items():
        i = pk.nearest(f, SEARCH * f)
        assert i is None, f"healthy record shows {name} at {pk.frequency_hz[i]:.2f} Hz"
        # 2nd harmonics: nothing within the 1 % acceptance tolerance; the nearest peaks in
        # +-3 % are shaft harmonics (e.g. 7x shaft = 209.5 Hz near 2xBPFO = 214.6 Hz)
        assert pk.nearest(2 * f, 0.01 * 2 * f) is None
        j = pk.nearest(2 * f, SEARCH * 2 * f)
        if j is not None:
            k = round(pk.frequency_hz[j] / shaft)
            assert abs(pk.frequency_hz[j] / (k * shaft) - 1) < 2e-3
