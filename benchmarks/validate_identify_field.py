"""Identification on field-like records (issue 11): what a field system records, no more.

A 60 s, 2048 Hz ``srikanth2016`` simulation (seed 1) is stripped to its translational
acceleration channels (``*/acceleration/*``), the rotor speed and the generator torque: no
ground truth, no metadata, no angular accelerations, no internal channels. For each
acceleration channel the 30 strongest peaks (by identify's SNR) are counted as explained at
identify's reporting threshold, with

- the right drivetrain (``srikanth2016``);
- a wrong one: every gear one tooth more (sun 23, planet 32, ring 87 = sun + 2 planets,
  58/19 -> 59/20, 74/32 -> 75/33); the declared planet angles 0/118.87/241.13 deg cannot
  be assembled with 110 teeth (the parser refuses them), so the nearest allowed angles
  0/117.82/242.18 deg are declared;
- a chance control: 30 tones at random frequencies (20 Hz - 0.9 Nyquist, at the level of
  the channel's 15th-strongest peak) added to gear3/acceleration/y; how many of them are
  explained.

The shipped ``srikanth2016-geometric-table1`` record analysed with the printed-teeth preset
must warn ``drivetrain_mismatch`` and keep the speed within the rotor-speed channel's
mean +- 3 sd.
"""

from __future__ import annotations

import fnmatch
import tempfile
import warnings
from pathlib import Path

import numpy as np

WRONG_TEETH = (("sun = 22\nplanet = 31\nring = 84", "sun = 23\nplanet = 32\nring = 87"),
               ("gear = 58\npinion = 19", "gear = 59\npinion = 20"),
               ("gear = 74\npinion = 32", "gear = 75\npinion = 33"),
               ("[0.0, 118.8679245, 241.1320755]", "[0.0, 117.8181818, 242.1818182]"))


def field_like(record):
    """The channels a field system records: ``*/acceleration/*``, rotor speed, generator
    torque; no ground truth, no metadata."""
    from cmtools.records import Channel, Record

    keep = [c for c in record.channels if fnmatch.fnmatch(c.name, "*/acceleration/*")
            or c.name in ("rotor/speed", "generator/torque")]
    return Record([Channel(c.name, c.data, c.quantity, c.unit) for c in keep], record.fs_hz)


def wrong_drivetrain(folder: Path) -> Path:
    from cmtools.drivetrain._load import preset_path

    text = preset_path("srikanth2016").read_text()
    for old, new in WRONG_TEETH:
        assert old in text, old
        text = text.replace(old, new)
    path = folder / "srikanth2016-one-tooth-off.toml"
    path.write_text(text)
    return path


def explained_top(res, n=30) -> float:
    return float(res.peaks.nlargest(n, "snr")["explained"].mean())


def run() -> list[dict]:
    from cmtools.analysis.identify import identify
    from cmtools.records import Channel, Record, read_record
    from cmtools.simulation import simulate

    warnings.simplefilter("ignore")
    rec = field_like(simulate("srikanth2016", 60.0, 2048.0, 1))
    acc = [n for n in rec.names if "/acceleration/" in n]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        wrong = wrong_drivetrain(Path(tmp))
        right_f, wrong_f, mismatch = [], [], 0
        for ch in acc:
            r = identify(rec, "srikanth2016", channel=ch)
            w = identify(rec, wrong, channel=ch)
            right_f.append(explained_top(r))
            wrong_f.append(explained_top(w))
            mismatch += any(x["code"] == "drivetrain_mismatch" for x in w.warnings)
            rows.append({"figure": f"explained of 30 strongest, {ch}", "right": right_f[-1],
                         "wrong": wrong_f[-1], "goal": ">= 0.85 right",
                         "holds": right_f[-1] >= 0.85})
        rows.append({"figure": "explained of 30 strongest, mean over channels",
                     "right": float(np.mean(right_f)), "wrong": float(np.mean(wrong_f)),
                     "goal": "wrong <= right / 3",
                     "holds": float(np.mean(wrong_f)) <= float(np.mean(right_f)) / 3})
        rows.append({"figure": "wrong drivetrain: channels warning drivetrain_mismatch",
                     "value": mismatch, "goal": f"{len(acc)}", "holds": mismatch == len(acc)})
    # chance control: random tones in one channel
    ch = rec.channel("gear3/acceleration/y")
    base = identify(rec, "srikanth2016", channel=ch.name)
    level = float(base.peaks.nlargest(15, "snr")["amplitude"].iloc[-1])
    rng = np.random.default_rng(11)
    t = np.arange(rec.n_samples) / rec.fs_hz
    f_tones = np.sort(rng.uniform(20.0, 0.9 * rec.fs_hz / 2, 30))
    x = ch.data + sum(level * np.sin(2 * np.pi * f * t + rng.uniform(0, 6)) for f in f_tones)
    rec2 = Record([Channel(ch.name, x, ch.quantity, ch.unit), rec.channel("rotor/speed")], rec.fs_hz)
    res = identify(rec2, "srikanth2016", channel=ch.name, max_peaks=130)
    m = res.matched
    hit = sum(bool(np.any(np.abs(m["frequency_hz"] - f) < 2 * res.spectrum.resolution_hz))
              for f in f_tones)
    rows.append({"figure": "random tones explained (chance control, gear3/acceleration/y)",
                 "value": f"{hit} of 30", "goal": "<= 3", "holds": hit <= 3})
    # shipped geometric record with the printed-teeth preset
    geo = read_record("srikanth2016-geometric-table1")
    s = geo.channel("rotor/speed").data
    lo, hi = float(np.mean(s) - 3 * np.std(s)), float(np.mean(s) + 3 * np.std(s))
    for chn in ("gear3/acceleration/y", "sun/acceleration/y"):
        g = identify(geo, "srikanth2016", channel=chn)
        codes = [w["code"] for w in g.warnings]
        rows.append({"figure": f"geometric record, printed preset, {chn}",
                     "value": f"speed {g.speed_rpm:.5f} rpm in [{lo:.5f}, {hi:.5f}], {codes}",
                     "goal": "drivetrain_mismatch, speed within mean +- 3 sd",
                     "holds": "drivetrain_mismatch" in codes and lo <= g.speed_rpm <= hi})
    return rows
