"""``cmtools report`` on a long multi-channel record, against one rfft of every channel.

Record: 8 acceleration channels of 10 minutes at 25.6 kHz (15.36 M samples each, 983 MB in
all), noise plus the 1x-3x mesh lines of ``zhang2017-2mw`` at 1500 rpm (reference shaft)
with shaft sidebands, built in place. Yardstick: one plain ``scipy.fft.rfft`` of each
channel, in the same process. Goal (issue #16): ``build_report`` + ``write_report`` within
20x the yardstick. The steps' times come from the report's own progress lines; with
``--profile`` the 25 most expensive functions are printed too. Nothing is asserted.

Run: ``PYTHONPATH=. python benchmarks/bench_report.py [--quick] [--profile]`` (quick:
1-minute channels).
"""

from __future__ import annotations

import sys
import tempfile
import time

import numpy as np

FS = 25_600.0
SECONDS = 600.0
N_CHANNELS = 8
SPEED_RPM = 1500.0
GOAL = 20.0


def _record(seconds: float):
    from cmtools.drivetrain import load_drivetrain
    from cmtools.kinematics import frequency_table
    from cmtools.records import Channel, Record

    n = int(seconds * FS)
    table = frequency_table(load_drivetrain("zhang2017-2mw"), SPEED_RPM, kinds=["mesh"], mesh_harmonics=3,
                            sidebands=1)
    tones = table[(table["frequency_hz"] > 0) & (table["frequency_hz"] < FS / 2)]
    f = tones["frequency_hz"].to_numpy(float)
    amp = np.where(tones["kind"].to_numpy() == "sideband", 0.05, 0.3)
    chans = []
    for c in range(N_CHANNELS):
        rng = np.random.default_rng(c)
        x = rng.standard_normal(n) * 0.05
        chunk = 1 << 20
        for i in range(0, n, chunk):
            t = np.arange(i, min(n, i + chunk)) / FS
            x[i:i + len(t)] += np.sin(2 * np.pi * np.outer(t, f) + c).dot(amp)
        chans.append(Channel(f"gearbox{c // 3}/acceleration/{'xyz'[c % 3]}", x, "acceleration",
                             "m/s^2"))
    return Record(chans, FS, metadata={"speed_rpm": SPEED_RPM})


def run(quick: bool = False, profile: bool = False) -> list[dict]:
    import scipy.fft

    from cmtools.report import build_report, write_report

    seconds = 60.0 if quick else SECONDS
    rec = _record(seconds)
    scipy.fft.rfft(rec.channels[0].data[:1 << 16])        # plan warm-up
    t0 = time.perf_counter()
    for ch in rec.channels:
        scipy.fft.rfft(ch.data)
    yard = time.perf_counter() - t0

    steps = []
    t_start = time.perf_counter()

    def progress(line):
        steps.append((time.perf_counter() - t_start, line))

    prof = None
    if profile:
        import cProfile

        prof = cProfile.Profile()
        prof.enable()
    t0 = time.perf_counter()
    rep = build_report(rec, "zhang2017-2mw", progress=progress)
    t_build = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        t1 = time.perf_counter()
        write_report(rep, f"{tmp}/report")
        t_write = time.perf_counter() - t1
    if prof is not None:
        import pstats

        prof.disable()
        pstats.Stats(prof, stream=sys.stdout).sort_stats("cumulative").print_stats(25)
    rows = [{"case": "rfft of every channel (yardstick)", "time_s": yard, "ratio": 1.0}]
    prev = 0.0
    for (t, line), nxt in zip(steps, steps[1:] + [(t_build, "end of build_report")]):
        rows.append({"case": f"  {line}", "time_s": nxt[0] - t, "ratio": (nxt[0] - t) / yard})
        prev = nxt[0]
    rows += [{"case": "build_report", "time_s": t_build, "ratio": t_build / yard},
             {"case": "write_report (figures, pages, tables)", "time_s": t_write,
              "ratio": t_write / yard},
             {"case": f"report total ({N_CHANNELS} x {seconds:g} s at {FS:g} Hz)",
              "time_s": t_build + t_write, "ratio": (t_build + t_write) / yard,
              "goal": GOAL, "holds": bool((t_build + t_write) / yard <= GOAL)}]
    del prev
    return rows


if __name__ == "__main__":
    res = run(quick="--quick" in sys.argv, profile="--profile" in sys.argv)
    for r in res:
        extra = f"  goal <= {r['goal']:g}x: {'holds' if r['holds'] else 'NOT'}" if "goal" in r \
            else ""
        print(f"{r['case']:<60s} {r['time_s']:8.2f} s {r['ratio']:8.1f}x{extra}")
