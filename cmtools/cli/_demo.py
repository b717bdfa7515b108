"""``cmtools demo``: the whole chain on shipped defaults, in about a minute.

1. the kinematic table of ``zhang2017-2mw`` at its rated speed (1790 rpm);
2. a simulated ``srikanth2016`` record (seed 003 Table 1 wind, 60 s at 1000 Hz) written
   under ``reports/demo/``. Seed 003 analyses 10 s; the demo takes a minute because the
   record's ground truth is dense (5-9 lines per Hz): at 1/60 Hz resolution a random
   frequency falls on one of its lines about 7 % of the time, against 42 % at 1/10 Hz, so the
   report's ground-truth matches mean something;
3. the automated frequency report on that record, with the Campbell screening of
   ``zhang2017-2mw`` against seed 002 Table 7's natural frequencies.
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser(
        "demo", help="simulate, analyse and report on shipped defaults",
        description="Run the main job on shipped defaults: the frequency table of "
                    "zhang2017-2mw at 1790 rpm, a simulated srikanth2016 record (seed 003 "
                    "Table 1 wind) and its automated frequency report with the Campbell "
                    "screening of zhang2017-2mw (seed 002 Table 7).")
    p.add_argument("-o", "--output", default="reports/demo", metavar="DIR",
                   help="output folder (default reports/demo)")
    p.add_argument("--duration", type=float, default=60.0, metavar="S",
                   help="simulated record length in s (default 60; seed 003 analyses 10)")
    p.set_defaults(func=run)


def _step(text: str) -> None:
    print(f"\n== {text}", flush=True)


def run(args) -> int:
    from types import SimpleNamespace

    from cmtools.cli import _frequencies
    from cmtools.drivetrain import load_drivetrain
    from cmtools.errors import InputError
    from cmtools.report import build_report, write_report
    from cmtools.simulation import simulate
    from cmtools.wind import WindSpec

    from cmtools.guard import check_number
    from cmtools.outputs import check_output_dir

    if not args.duration > 0:
        raise InputError(f"--duration: must be positive (s), got {args.duration!r}")
    check_number(args.duration, "--duration", low=0, high=600, low_open=True, unit="s")
    check_output_dir(args.output, "--output")
    t_start = time.perf_counter()
    out = Path(args.output)

    _step("1/3 kinematic frequencies of zhang2017-2mw at its rated speed (1790 rpm)")
    _frequencies.run(SimpleNamespace(drivetrain="zhang2017-2mw", speed="1790", shaft=None,
                                     kinds="rotor,shaft,mesh,planet,bearing", sidebands=0,
                                     format="table"))

    _step(f"2/3 simulating srikanth2016: seed 003 Table 1 wind, {args.duration:g} s at 1000 Hz")
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        record = simulate("srikanth2016", args.duration, 1000.0, 1,
                          wind=WindSpec.srikanth2016())
    for w in caught:
        print(f"note: {w.message}")
    record_path = record.save(out / "srikanth2016.h5", compression=None)
    md = record.metadata["simulator"]
    print(f"wrote {record_path}: {len(record.names)} channels, {md['steps']} Newmark steps of "
          f"{md['dt_s'] * 1e6:.3g} us in {time.perf_counter() - t0:.1f} s")

    _step("3/3 automated frequency report (+ Campbell screening of zhang2017-2mw, seed 002 Table 7)")
    t0 = time.perf_counter()
    zhang = load_drivetrain("zhang2017-2mw")
    table7 = zhang.natural_frequency_set("zhang2017-table7")
    report = build_report(record, "srikanth2016", source_path=record_path,
                          campbell={"drivetrain": zhang,
                                    "natural_frequencies_hz": list(table7.frequencies_hz)})
    folder = write_report(report, out / "report")
    print(f"report built in {time.perf_counter() - t0:.1f} s")
    s = report.summary()
    gt = s.get("ground_truth") or {}
    print(f"speed {s['speed_rpm']:g} rpm; {s['n_peaks']} peaks in {len(report.spectra)} "
          f"channels: {s['n_matched']} explained (kinematic table, ground truth, load skirts), "
          f"{s['n_natural_candidates']} natural-frequency candidates, "
          f"{s['n_unexplained']} unexplained")
    if gt:
        print(f"ground truth: {gt['found']} of {gt['lines_below_nyquist']} lines below Nyquist "
              f"found ({gt['mesh_found']} of {gt['mesh_lines']} mesh lines)")
    print(f"Campbell (zhang2017-2mw, seed 002 Table 7): {s['crossings_to_check']} crossings "
          f"to check in the widened operating range, {len(s['risk_flags'])} risk flags")
    print(f"\nreport: {(folder / 'report.html').resolve()}")
    print(f"        {(folder / 'report.md').resolve()}")
    print(f"        {(folder / 'report.json').resolve()}")
    print(f"demo finished in {time.perf_counter() - t_start:.1f} s", file=sys.stderr)
    return 0
