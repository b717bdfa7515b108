"""The bearing path of identify (method="envelope"), on impulse trains built here, not by the
simulator: outer- and inner-race faults with rolling slip through a housing resonance next to
a mesh tone 5x stronger in RMS, white noise of the bearing signal's RMS; healthy controls.

The rig is ``cwru-rig`` at 1797 rpm (shaft 29.95 Hz; drive-end BPFO 107.36 Hz, BPFI
162.19 Hz); the kurtogram chooses the band (tapered record, ends excluded, bands at least
3 x BPFI + shaft = 516 Hz wide)."""

from __future__ import annotations

import numpy as np
import pytest

from cmtools.analysis.identify import REPORTING_THRESHOLD, identify
from cmtools.kinematics import frequency_table
from cmtools.drivetrain import load_drivetrain
from cmtools.records import Channel, Record

FS = 12_000.0
SECONDS = 10.0
RPM = 1797.0
SLIP = 0.015                 # the rolling elements lag: defect rate 1.5 % under the nominal
RESONANCE_HZ, ZETA = 3000.0, 0.04
MESH_HZ = 700.0              # a strong stationary tone ("mesh")


def _lines():
    t = frequency_table(load_drivetrain("cwru-rig"), RPM).set_index("name")["frequency_hz"]
    return t


def _burst(rng_len):
    tb = np.arange(rng_len) / FS
    w = 2 * np.pi * RESONANCE_HZ
    return np.exp(-ZETA * w * tb) * np.sin(w * np.sqrt(1 - ZETA ** 2) * tb)


def _record(defect: str | None, seed: int = 0):
    """Impulse train of the defect (or none), through the resonance, + mesh tone (5x the
    bearing RMS) + white noise (the bearing RMS)."""
    rng = np.random.default_rng(seed)
    n = int(FS * SECONDS)
    t = np.arange(n) / FS
    fr = RPM / 60.0
    x = np.zeros(n)
    if defect is not None:
        rate = _lines()[f"de.{defect}"] * (1 - SLIP)
        # impact times: mean period 1 / rate, 0.5 % random jitter of each interval (slip
        # varies), so the family has one slip factor but no exact periodicity
        times = np.cumsum(rng.normal(1.0, 0.005, int(SECONDS * rate) + 5) / rate)
        times = times[times < SECONDS - 0.02]
        burst = _burst(int(0.01 * FS))
        for t0 in times:
            a = 1.0
            if defect == "bpfi":       # the load zone: amplitude follows the shaft angle
                a = 1.0 + 0.8 * np.cos(2 * np.pi * fr * t0)
            i = int(round(t0 * FS))
            x[i:i + burst.size] += a * burst[:n - i]
    else:   # healthy: the resonance rung by broadband noise instead of impacts
        import scipy.signal

        r = np.exp(-ZETA * 2 * np.pi * RESONANCE_HZ / FS)
        th = 2 * np.pi * RESONANCE_HZ / FS
        x = scipy.signal.lfilter([1.0], [1, -2 * r * np.cos(th), r * r], rng.standard_normal(n))
    rms = float(np.sqrt(np.mean(x ** 2)))
    x = x / rms                                      # bearing (or resonance) signal RMS 1
    x += 5.0 * np.sqrt(2) * np.sin(2 * np.pi * MESH_HZ * t)     # RMS 5
    x += rng.standard_normal(n)                      # white noise, RMS 1
    return Record([Channel("de/acceleration", x, "acceleration", "m/s^2")], FS,
                  metadata={"speed_rpm": RPM})


@pytest.mark.parametrize("defect", ["bpfo", "bpfi"])
def test_race_faults_are_named_with_their_2x(defect):
    res = identify(_record(defect), "cwru-rig", method="envelope")
    lo, hi = res.details["envelope_band_hz"]
    assert lo <= RESONANCE_HZ <= hi and hi - lo >= res.details["envelope_min_band_hz"]
    m = res.matched.set_index("match")
    line = f"de.{defect}"
    assert {line, f"{line}.2x"} <= set(m.index), sorted(m.index)
    assert m.loc[line, "confidence"] >= REPORTING_THRESHOLD      # named, not tentative
    # the slip shows as the family's one slip factor (the speed is not moved)
    fam = res.bearing_families.set_index("family")
    assert fam.loc[line, "slip"] == pytest.approx(SLIP, abs=0.004)
    assert res.speed_rpm == RPM
    if defect == "bpfi":       # the load zone's shaft-rate sidebands
        assert any(s.startswith("de.bpfi") and "motor.1x" in s for s in fam.loc[line, "sidebands"])
    # no other defect family claimed
    others = res.matched[(res.matched["kind"] == "bearing") & (res.matched["family"] != line)]
    assert others.empty, others[["frequency_hz", "match", "confidence"]]


def test_healthy_control_claims_no_bearing_line():
    res = identify(_record(None), "cwru-rig", method="envelope")
    claimed = res.matched[res.matched["kind"].isin(["bearing", "sideband"])]
    assert claimed.empty, claimed[["frequency_hz", "match", "confidence"]]
    assert res.bearing_families.empty


def test_healthy_gearbox_with_am_pm_and_intermodulation_claims_no_bearing_line():
    """Two meshes of zhang2017-2mw, each amplitude- and phase-modulated by its shafts, and
    their intermodulation products: no bearing-defect line is claimed, neither in the plain
    spectrum nor in the envelope."""
    dt = load_drivetrain("zhang2017-2mw")
    rpm = 1790.0
    tab = frequency_table(dt, rpm).set_index("name")["frequency_hz"]
    fs, n = 5000.0, int(5000.0 * 20)
    t = np.arange(n) / fs
    rng = np.random.default_rng(3)
    f2, f3 = tab["stage2.mesh.1x"], tab["stage3.mesh.1x"]
    s2, s3 = tab["shaft2.1x"], tab["shaft3.1x"]
    am2 = 1 + 0.4 * np.cos(2 * np.pi * s2 * t)
    am3 = 1 + 0.3 * np.cos(2 * np.pi * s3 * t) + 0.2 * np.cos(2 * np.pi * s2 * t)
    pm2 = 0.5 * np.sin(2 * np.pi * s2 * t)
    pm3 = 0.4 * np.sin(2 * np.pi * s3 * t)
    m2 = am2 * np.sin(2 * np.pi * f2 * t + pm2)
    m3 = am3 * np.sin(2 * np.pi * f3 * t + pm3)
    x = m2 + 0.8 * m3 + 0.3 * m2 * m3 + 0.02 * rng.standard_normal(n)   # the product: AM x PM
    rec = Record([Channel("hss/acceleration/y", x, "acceleration", "m/s^2")], fs,
                 metadata={"speed_rpm": rpm})
    for method in ("fft", "envelope"):
        res = identify(rec, dt, method=method)
        claimed = res.matched[res.matched["kind"] == "bearing"]
        assert claimed.empty, (method, claimed[["frequency_hz", "match", "confidence"]])
    assert {"stage2.mesh.1x", "stage3.mesh.1x"} <= set(identify(rec, dt).matched["match"])


@pytest.mark.parametrize("drivetrain, speed_rpm", [("srikanth2016", None), ("zhang2017-2mw", 1790.0)])
def test_simulated_gearbox_bearing_claims_weighed_by_chance(drivetrain, speed_rpm):
    """Simulated CMS records (field excitation, housing sensors) of a gearbox whose preset
    declares rolling bearings: at the HSS bearing sensor the healthy record's envelope is
    full of mesh-harmonic differences, some of which fall on a bearing family at a fitted
    slip (before the chance weighing, srikanth2016's healthy record claimed hss.bpfo with
    p = 0.8); with an outer-race defect on that bearing the family is claimed, with a chance
    probability orders of magnitude under BEARING_CHANCE_MAX (measured 1e-6 and 3e-6 on 5 s
    records)."""
    from cmtools.analysis._bearing import BEARING_CHANCE_MAX
    from cmtools.simulation import Excitation, Fault, simulate

    kw = {"speed_rpm": speed_rpm} if speed_rpm else {}
    out = {}
    for faults in ([], [Fault("outer_race", "gear3", 1.0)]):
        rec = simulate(drivetrain, 3.0, 25600.0, 1, excitation=Excitation.field(), sensors="cms",
                       faults=faults, **kw)
        ch = next(n for n in rec.names if n.startswith("hss_bearing/"))
        res = identify(rec, drivetrain, channel=ch, method="envelope")
        out[bool(faults)] = res
    healthy, fault = out[False], out[True]
    assert healthy.bearing_families.empty, healthy.details["bearing_chance"]
    fam = next(iter(k for k in fault.bearing_families["family"] if k.endswith(".bpfo")))
    assert fam.startswith("hss") and len(fault.bearing_families) == 1
    assert fault.details["bearing_chance"][fam] < BEARING_CHANCE_MAX / 100
