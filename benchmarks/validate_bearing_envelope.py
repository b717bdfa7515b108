"""The bearing path's result (``Identification.envelope``) over many seeds (issue 11).

A one-stage gearbox described in TOML (61/23 teeth, generator at 1500 rpm, a 6205-geometry
bearing ``gen_de`` on the generator shaft). Records of 5 s at 12 kHz, built here, not by the
simulator: impacts of an outer- or inner-race defect (BPFI: amplitude modulated by the shaft
through the load zone) at a rate ``(1 - slip)`` times nominal, slip drawn uniformly in 1-2 %,
each interval jittered by 0.5 %, through a 3 kHz resonance (damping 4 %); the gear mesh tone
at 5x the bearing signal's RMS; white noise of the bearing signal's RMS. Healthy controls
ring the resonance with noise instead of impacts.

Figures: the fraction of faulty records whose envelope result names the right family with
its 1x and 2x (goal >= 0.9, the issue's "names BPFO (BPFI ...) and its 2x"), the fraction
whose fitted slip is within 0.4 % of the slip put in (goal >= 0.9), the fraction of faulty
records with another defect family claimed, and of healthy records with any (goal <= 0.05).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

FS, SECONDS, RPM = 12_000.0, 5.0, 1500.0
PINION, GEAR = 23, 61
BALLS, D_BALL, D_PITCH = 9, 7.94, 39.04
RESONANCE_HZ, ZETA = 3000.0, 0.04
N_SEEDS = 30
TOML = f"""
name = "one-stage validation gearbox"
reference = "generator"
blades = 3
[operating]
speed_rpm = {{ cut_in = 1000, rated = {RPM}, cut_out = 1600 }}
[[stages]]
type = "parallel"
gear = {GEAR}
pinion = {PINION}
[[bearings]]
name = "generator drive end"
key = "gen_de"
shaft = "generator"
rolling_elements = {BALLS}
element_diameter_mm = {D_BALL}
pitch_diameter_mm = {D_PITCH}
contact_angle_deg = 0
"""


def defect_hz(defect: str) -> float:
    """Closed forms, contact angle 0: BPFO/BPFI = n/2 (1 -+ d/D) f_r."""
    r, fr = D_BALL / D_PITCH, RPM / 60.0
    return BALLS / 2 * fr * ((1 - r) if defect == "bpfo" else (1 + r))


def record(defect: str | None, slip: float, seed: int):
    import scipy.signal

    from cmtools.records import Channel, Record

    rng = np.random.default_rng(seed)
    n = int(FS * SECONDS)
    t = np.arange(n) / FS
    w = 2 * np.pi * RESONANCE_HZ
    fr = RPM / 60.0
    if defect is None:
        r = np.exp(-ZETA * w / FS)
        x = scipy.signal.lfilter([1.0], [1, -2 * r * np.cos(w / FS), r * r], rng.standard_normal(n))
    else:
        rate = defect_hz(defect) * (1 - slip)
        times = np.cumsum(rng.normal(1.0, 0.005, int(SECONDS * rate) + 5) / rate)
        tb = np.arange(int(0.01 * FS)) / FS
        burst = np.exp(-ZETA * w * tb) * np.sin(w * np.sqrt(1 - ZETA ** 2) * tb)
        x = np.zeros(n)
        for t0 in times[times < SECONDS - 0.02]:
            i = int(round(t0 * FS))
            a = 1.0 + 0.8 * np.cos(2 * np.pi * fr * t0) if defect == "bpfi" else 1.0
            x[i:i + burst.size] += a * burst[:n - i]
    x /= np.sqrt(np.mean(x ** 2))
    x += 5.0 * np.sqrt(2) * np.sin(2 * np.pi * PINION * fr * t + rng.uniform(0, 2 * np.pi))
    x += rng.standard_normal(n)
    return Record([Channel("gen/acceleration/y", x, "acceleration", "m/s^2")], FS,
                  metadata={"speed_rpm": RPM})


def run() -> list[dict]:
    from cmtools.analysis import identify

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        dt = Path(tmp) / "gearbox.toml"
        dt.write_text(TOML)
        rng = np.random.default_rng(2026)
        for defect in ("bpfo", "bpfi"):
            named = slip_ok = other = 0
            errors = []
            for seed in range(N_SEEDS):
                slip = float(rng.uniform(0.01, 0.02))
                env = identify(record(defect, slip, seed), dt, method="envelope").envelope
                fam = f"gen_de.{defect}"
                found = env.found
                mine = found[found["family"] == fam]
                harm = set(mine.loc[mine["kind"] == "bearing", "harmonic"])
                named += {1, 2} <= harm
                if len(mine):
                    errors.append(abs(float(mine["slip"].iloc[0]) - slip))
                    slip_ok += errors[-1] <= 0.004
                other += bool(set(env.families["family"]) - {fam})
            rows += [
                {"figure": f"{defect}: right family with 1x and 2x", "value": named / N_SEEDS,
                 "goal": ">= 0.9", "holds": named / N_SEEDS >= 0.9},
                {"figure": f"{defect}: fitted slip within 0.4 % of the slip put in",
                 "value": slip_ok / N_SEEDS, "goal": ">= 0.9", "holds": slip_ok / N_SEEDS >= 0.9,
                 "median_error": float(np.median(errors)) if errors else None},
                {"figure": f"{defect}: another defect family claimed", "value": other / N_SEEDS,
                 "goal": "<= 0.05", "holds": other / N_SEEDS <= 0.05}]
        claims = 0
        for seed in range(N_SEEDS):
            env = identify(record(None, 0.0, 100 + seed), dt, method="envelope").envelope
            claims += bool(len(env.families))
        rows.append({"figure": "healthy: any bearing family claimed", "value": claims / N_SEEDS,
                     "goal": "<= 0.05", "holds": claims / N_SEEDS <= 0.05})
    return rows


if __name__ == "__main__":
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from run import _print_rows

    _print_rows(run())
