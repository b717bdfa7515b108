"""TSA plus every gear indicator of one shaft on a 10-minute 25.6 kHz channel (15.36 M
samples), against one ``scipy.fft.rfft`` of the same channel measured in the same process.

Cases: the generator shaft of the 2 MW preset (1790 rpm, 29.8 Hz, 17 900 revolutions,
pinion mesh order 21) at constant speed, and with a varying speed given per sample (+-5 %
sinusoidal, so the angle comes from integrating the speed and the resampling interpolates
a non-uniform time grid). Goal (issue #15): within 5x one rfft. Nothing is asserted.

Run: ``python benchmarks/bench_indicators.py [--quick]`` (quick: a 1-minute channel).
"""

from __future__ import annotations

import sys
import time

import numpy as np

FS = 25_600.0
SECONDS = 600.0
F_SHAFT = 1790.0 / 60.0


def _channel(n: int) -> np.ndarray:
    rng = np.random.default_rng(0)
    x = 0.1 * rng.standard_normal(n)
    chunk = 1 << 20
    for i in range(0, n, chunk):
        t = np.arange(i, min(n, i + chunk)) / FS
        x[i:i + len(t)] += np.sin(2 * np.pi * 21 * F_SHAFT * t) + 0.2 * np.sin(2 * np.pi * F_SHAFT * t)
    return x


def _indicators(x, speed):
    from cmtools.indicators import gear_indicators, time_synchronous_average

    tsa = time_synchronous_average(x, FS, speed_rpm=speed, shaft="generator")
    return gear_indicators(tsa, {"stage3.mesh": 21})


def _best(f, repeat=2):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def run(quick: bool = False) -> list[dict]:
    import scipy.fft

    n = int(FS * (60.0 if quick else SECONDS))
    x = _channel(n)
    _indicators(x[: 1 << 16], 1790.0)                       # imports
    ref = _best(lambda: scipy.fft.rfft(x))
    t = np.arange(n) / FS
    varying = 1790.0 * (1 + 0.05 * np.sin(2 * np.pi * t / 60.0))
    del t
    rows = [{"case": "rfft (yardstick)", "n_samples": n, "time_s": ref, "ratio_to_rfft": 1.0,
             "goal": "yardstick"}]
    for case, speed in (("tsa+gear, constant speed", 1790.0), ("tsa+gear, speed per sample", varying)):
        dt = _best(lambda: _indicators(x, speed))
        g = _indicators(x, speed)
        rows.append({"case": case, "n_samples": n, "time_s": dt, "ratio_to_rfft": dt / ref,
                     "n_averages": g.tsa.n_averages, "fm4": g.value("fm4"),
                     "goal": "<= 5x rfft", "holds": dt / ref <= 5.0})
    return rows


if __name__ == "__main__":
    from run import _print_rows

    _print_rows(run(quick="--quick" in sys.argv))
