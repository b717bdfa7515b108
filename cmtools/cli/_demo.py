"""``cmtools demo``: the whole chain on shipped defaults, in about a minute.

1. the kinematic table of ``zhang2017-2mw`` at its rated speed (1790 rpm);
2. a simulated ``srikanth2016`` record (seed 003 Table 1 wind, 60 s at 1000 Hz) written
   under ``reports/demo/``. Seed 003 analyses 10 s; 60 s span 18 revolutions of the 18 rpm
   rotor, above identify's ``short_record`` limit of 10 (33 s), so rotor-order lines and
   their sidebands are resolved;
3. the automated frequency report on that record's :data:`DEMO_CHANNELS` (the four
   translational accelerations and four angular accelerations along the drivetrain; a
   CMS has no internal-torque channel), with the Campbell screening of the record's own
   drivetrain from its dynamic model (as ``cmtools campbell -d srikanth2016``).
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path


#: the channels the demo's report analyses: translational accelerations (what a condition-
#: monitoring system measures) and angular accelerations from the rotor to the generator
DEMO_CHANNELS = ("planets/acceleration/radial", "planets/acceleration/tangential",
                 "sun/acceleration/y", "sun/acceleration/z", "rotor/angular_acceleration",
                 "carrier/angular_acceleration", "gear3/angular_acceleration",
                 "generator/angular_acceleration")


def register(sub) -> None:
    p = sub.add_parser(
        "demo", help="simulate, analyse and report on shipped defaults",
        description="Run the main job on shipped defaults: the frequency table of "
                    "zhang2017-2mw at 1790 rpm, a simulated srikanth2016 record (seed 003 "
                    "Table 1 wind) and its automated frequency report with the Campbell "
                    "screening of srikanth2016 from its dynamic model.")
    p.add_argument("-o", "--output", default="reports/demo", metavar="DIR",
                   help="output folder (default reports/demo)")
    p.add_argument("--duration", type=float, default=60.0, metavar="S",
                   help="simulated record length in s (default 60; seed 003 analyses 10)")
    p.add_argument("--resimulate", action="store_true",
                   help="simulate again even when DIR/srikanth2016.h5 holds the same record "
                        "(same settings and simulator source)")
    p.set_defaults(func=run)


def _simulator_stamp(duration_s: float) -> dict:
    """What determines the demo record: its settings and the source of the simulator (a
    changed simulator, dynamic model, wind model or drivetrain preset simulates again)."""
    import hashlib

    import cmtools

    root = Path(cmtools.__file__).parent
    h = hashlib.sha256()
    for sub in ("simulation", "dynamics", "wind", "drivetrain"):
        for f in sorted((root / sub).rglob("*")):
            if f.suffix in (".py", ".toml") and f.is_file():
                h.update(f.relative_to(root).as_posix().encode())
                h.update(f.read_bytes())
    return {"drivetrain": "srikanth2016", "duration_s": float(duration_s), "fs_hz": 1000.0,
            "seed": 1, "wind": "srikanth2016", "source_sha256": h.hexdigest()}


def _cached(path: Path, stamp: dict):
    """The record at ``path`` when it was simulated with ``stamp``, else None."""
    from cmtools.errors import InputError
    from cmtools.records import Record

    if not path.is_file():
        return None
    try:
        rec = Record.load(path)
    except (InputError, OSError, ValueError, KeyError):
        return None
    return rec if rec.metadata.get("demo") == stamp else None


def _step(text: str) -> None:
    print(f"\n== {text}", flush=True)


def run(args) -> int:
    from types import SimpleNamespace

    from cmtools.cli import _frequencies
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
    stamp = _simulator_stamp(args.duration)
    record_path = out / "srikanth2016.h5"
    record = None if args.resimulate else _cached(record_path, stamp)
    if record is not None:
        print(f"reusing {record_path}: simulated earlier with the same settings and simulator "
              "source (--resimulate simulates again)")
    else:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            record = simulate("srikanth2016", args.duration, 1000.0, 1,
                              wind=WindSpec.srikanth2016())
        for w in caught:
            print(f"note: {w.message}")
        record.metadata["demo"] = stamp
        record_path = record.save(record_path, compression=None)
        md = record.metadata["simulator"]
        print(f"wrote {record_path}: {len(record.names)} channels, {md['steps']} Newmark steps "
              f"of {md['dt_s'] * 1e6:.3g} us in {time.perf_counter() - t0:.1f} s")

    _step("3/3 automated frequency report (+ Campbell screening of srikanth2016's model)")
    t0 = time.perf_counter()
    from cmtools.cli._common import progress_printer

    progress = progress_printer("demo")
    report = build_report(record, "srikanth2016", channels=list(DEMO_CHANNELS),
                          source_path=record_path, progress=progress, jobs="auto")
    folder = write_report(report, out / "report", jobs="auto", progress=progress)
    print(f"report built in {time.perf_counter() - t0:.1f} s")
    s = report.summary()
    gt = s.get("ground_truth") or {}
    print(f"speed {s['speed_rpm']:g} rpm; {s['n_peaks']} peaks in {len(report.spectra)} "
          f"channels: {s['n_matched']} explained (kinematic families and load skirts), "
          f"{s['n_natural_candidates']} natural-frequency candidates, "
          f"{s['n_unexplained']} unexplained")
    if gt:
        print(f"ground truth: {gt['found']} of {gt['lines_below_nyquist']} lines below Nyquist "
              f"found ({gt['mesh_found']} of {gt['mesh_lines']} mesh lines)")
    if report.campbell is not None:
        print(f"Campbell ({report.campbell.drivetrain}, {report.campbell.basis}): "
              f"{report.campbell.verdict}")
        for flag in s["risk_flags"]:
            print(f"  {flag}")
    print(f"\nreport: {(folder / 'report.html').resolve()}")
    print(f"        {(folder / 'report.md').resolve()}")
    print(f"        {(folder / 'report.json').resolve()}")
    print(f"demo finished in {time.perf_counter() - t_start:.1f} s", file=sys.stderr)
    return 0
