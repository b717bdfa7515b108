"""Signal analysis on a 10-minute 25.6 kHz channel (15.36 M samples, 123 MB float64).

Cases (each in a fresh subprocess, so the peak-memory figures are not masked by earlier
cases; numba kernels are compiled on a small record first):

- yardstick: one plain ``scipy.fft.rfft`` of the channel;
- the analysis chain: flat-top amplitude spectrum + peaks, and sym8 level-8 wavelet-packet
  node spectra (256 nodes, from the coefficients) + peaks;
- ``identify`` with ``method="fft"`` and then ``method="wavelet"`` (level 8) on a Record of
  that channel with the 2 MW preset (peaks, speed refinement, matching, natural-frequency
  search), both results kept;
- the parts alone, and the chain on float32.

Each row gives the time, its ratio to the yardstick measured in the same run (goal: the
chain within 10x, about 4 s) and the rise of the process's peak resident memory during the
call (Linux VmHWM reset through /proc/self/clear_refs; fallback ru_maxrss) as a multiple of
the channel's size (goal: at most 4x). Nothing is asserted.

Run: ``python benchmarks/bench_analysis.py [--quick]`` (quick: a 1-minute channel).
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time

import numpy as np

FS = 25_600.0
SECONDS = 600.0
CASES = ("rfft", "chain", "identify_fft+wavelet8", "spectrum+peaks", "wavelet8+peaks", "chain_float32")


def _channel(n: int, dtype=np.float64) -> np.ndarray:
    """Noise plus a few mesh-like tones, built in place (no full-size temporaries)."""
    rng = np.random.default_rng(0)
    x = rng.standard_normal(n, dtype=np.float64 if dtype == np.float64 else np.float32)
    x *= 0.05
    chunk = 1 << 20
    for i in range(0, n, chunk):
        t = np.arange(i, min(n, i + chunk)) / FS
        x[i:i + len(t)] += (np.sin(2 * np.pi * 327.1 * t) + 0.3 * np.sin(2 * np.pi * 83.8 * t)
                            + 0.1 * np.sin(2 * np.pi * 4211.3 * t)).astype(x.dtype)
    return x


def _reset_peak() -> bool:
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


def _rss_kb(field: str) -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field):
                return int(line.split()[1])
    raise KeyError(field)


def _chain(x):
    from cmtools.analysis import amplitude_spectrum, find_peaks, node_spectra

    s = amplitude_spectrum(x, FS, window="flattop")
    p1 = find_peaks(s)
    del s
    ns = node_spectra(x, FS, level=8, window="hann")
    p2 = find_peaks(ns.as_spectrum())
    return len(p1) + len(p2)


def _identify_both(rec):
    from cmtools.analysis import identify

    a = identify(rec, "zhang2017-2mw", method="fft")
    b = identify(rec, "zhang2017-2mw", method="wavelet", level=8)
    return len(a.matched) + len(b.matched)


def _measure(case: str, seconds: float) -> dict:
    import scipy.fft

    from cmtools.analysis import amplitude_spectrum, find_peaks, node_spectra

    dtype = np.float32 if case.endswith("float32") else np.float64
    warm = _channel(1 << 16, dtype)
    _chain(warm)  # imports, numba compilation
    x = _channel(int(FS * seconds), dtype)
    rec = None
    if case.startswith("identify"):
        from cmtools.records import Channel, Record

        _identify_both(Record([Channel("hss/acceleration/y", warm, "acceleration", "m/s^2")], fs_hz=FS,
                              metadata={"speed_rpm": 1790.0}))
        rec = Record([Channel("hss/acceleration/y", x, "acceleration", "m/s^2")], fs_hz=FS,
                     metadata={"speed_rpm": 1790.0})
        x = rec.channel("hss/acceleration/y").data
    funcs = {
        "rfft": lambda: scipy.fft.rfft(x),
        "chain": lambda: _chain(x),
        "chain_float32": lambda: _chain(x),
        "spectrum+peaks": lambda: len(find_peaks(amplitude_spectrum(x, FS, window="flattop"))),
        "wavelet8+peaks": lambda: len(find_peaks(node_spectra(x, FS, level=8).as_spectrum())),
        "identify_fft+wavelet8": lambda: _identify_both(rec),
    }
    hwm = _reset_peak()
    base = _rss_kb("VmRSS:")
    base_max = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    out = funcs[case]()
    dt = time.perf_counter() - t0
    peak = _rss_kb("VmHWM:") if hwm else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    rise_kb = peak - (base if hwm else base_max)
    del out
    return {"case": case, "n_samples": len(x), "dtype": np.dtype(dtype).name, "time_s": dt,
            "peak_rss_rise_mb": rise_kb / 1024, "channel_mb": x.nbytes / 2 ** 20,
            "memory_method": "VmHWM reset" if hwm else "ru_maxrss"}


def run(quick: bool = False) -> list[dict]:
    """Measure every case in its own subprocess; return the rows."""
    seconds = 60.0 if quick else SECONDS
    rows = []
    for case in CASES:
        res = subprocess.run([sys.executable, __file__, "--case", case, "--seconds", str(seconds)],
                             capture_output=True, text=True, timeout=900)
        if res.returncode != 0:
            rows.append({"case": case, "error": res.stderr.strip().splitlines()[-1:]})
            continue
        rows.append(json.loads(res.stdout.strip().splitlines()[-1]))
    ref = next((r["time_s"] for r in rows if r.get("case") == "rfft" and "time_s" in r), None)
    for r in rows:
        if "time_s" in r and ref:
            r["ratio_to_rfft"] = r["time_s"] / ref
            r["memory_x_channel"] = r["peak_rss_rise_mb"] / r["channel_mb"]
            r["goal"] = ("yardstick" if r["case"] == "rfft"
                         else "chain <= 10x rfft, memory rise <= 4x channel")
    return rows


def _print(rows):
    keys = ["case", "dtype", "time_s", "ratio_to_rfft", "peak_rss_rise_mb", "memory_x_channel", "goal"]
    print("  ".join(f"{k:>16}" for k in keys))
    for r in rows:
        print("  ".join(f"{r.get(k, ''):>16.4g}" if isinstance(r.get(k), float) else f"{str(r.get(k, '')):>16}"
                        for k in keys))


if __name__ == "__main__":
    if "--case" in sys.argv:
        case = sys.argv[sys.argv.index("--case") + 1]
        secs = float(sys.argv[sys.argv.index("--seconds") + 1])
        print(json.dumps(_measure(case, secs)))
    else:
        _print(run(quick="--quick" in sys.argv))
