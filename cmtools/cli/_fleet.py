"""``cmtools fleet``: simulate a fleet of records per turbine (turbine id and start time in
each record's metadata; optional growing faults) for fleet and trend tests."""

from __future__ import annotations

from cmtools.cli._common import add_drivetrain_argument


def register(sub) -> None:
    p = sub.add_parser(
        "fleet", help="simulate records per turbine (field-like, CMS sensors, growing faults)",
        description="Write OUT/<turbine>/<turbine>_<k>.h5 (with OUT/fleet.csv and "
                    "manifest.json, put in place as one unit): records_per_turbine simulated "
                    "records per turbine at drawn speeds and mean winds, interval-h hours "
                    "apart, with field-like excitation and CMS housing sensors. --fault "
                    "TURBINE=KIND:LOCATION[:severity=S][:tooth=N] gives that turbine a fault "
                    "growing from severity 0 to S over its records.")
    add_drivetrain_argument(p)
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder")
    p.add_argument("--turbines", type=int, default=3, help="number of turbines (default 3)")
    p.add_argument("--records", type=int, default=4, help="records per turbine (default 4)")
    p.add_argument("--duration", type=float, default=10.0, metavar="S",
                   help="record length in s (default 10)")
    p.add_argument("--fs", type=float, default=2048.0, metavar="HZ",
                   help="sample rate in Hz (default 2048)")
    p.add_argument("--seed", type=int, default=0, help="base seed (default 0)")
    p.add_argument("--start", default="2026-01-01T00:00:00Z", metavar="UTC",
                   help="start time of every turbine's first record (ISO 8601)")
    p.add_argument("--interval-h", type=float, default=24.0, metavar="H",
                   help="hours between a turbine's records (default 24)")
    p.add_argument("--fault", action="append", default=[], metavar="TURBINE=KIND:LOCATION",
                   help="growing fault of a turbine, e.g. T02=outer_race:gear3:severity=1 "
                        "(repeatable)")
    p.set_defaults(func=run)


def _planned(args) -> list:
    """Relative paths the fleet writes (turbine stems via :func:`cmtools.outputs.safe_stem`)."""
    from cmtools.simulation.fleet import fleet_paths

    ids = [f"T{i + 1:02d}" for i in range(args.turbines)]
    return ["fleet.csv"] + [p.as_posix() for p in fleet_paths(ids, args.records)]


def check_args(args) -> dict:
    """Every option and the output folder checked before any simulation; returns the
    parsed faults per turbine id."""
    import datetime as dt

    from cmtools.cli._simulate import BYTES_PER_SAMPLE
    from cmtools.errors import InputError, field_error
    from cmtools.guard import check_allocation, check_number
    from cmtools.outputs import check_output_dir, read_manifest
    from cmtools.simulation import Fault

    out = check_output_dir(args.output, "--output")
    check_number(args.turbines, "--turbines", low=1, high=1000, integer=True)
    check_number(args.records, "--records", low=1, high=100_000, integer=True)
    check_number(args.duration, "--duration", low=0, high=1e6, low_open=True, unit="s")
    check_number(args.fs, "--fs", low=0, high=1e6, low_open=True, unit="Hz")
    check_number(args.seed, "--seed", low=0, high=2**62, integer=True)
    check_number(args.interval_h, "--interval-h", low=0, high=1e6, low_open=True, unit="h")
    try:
        when = dt.datetime.fromisoformat(str(args.start).replace("Z", "+00:00"))
    except ValueError:
        raise field_error("--start", "must be an ISO 8601 time with a zone", args.start) from None
    if when.tzinfo is None:
        raise field_error("--start", "must be an ISO 8601 time with a zone", args.start)
    n_out = args.duration * args.fs
    check_allocation(n_out * BYTES_PER_SAMPLE, "--duration",
                     f"each record ({n_out:.3g} samples per channel at --fs {args.fs:g})",
                     value=args.duration)
    ids = [f"T{i + 1:02d}" for i in range(args.turbines)]
    faults = {}
    for item in args.fault:
        tid, sep, spec = item.partition("=")
        if not sep:
            raise InputError(f"--fault: must be TURBINE=KIND:LOCATION[:...], got {item!r}")
        if tid not in ids:
            raise InputError(f"--fault: must name a turbine {ids[0]}..{ids[-1]}, got {tid!r}")
        faults.setdefault(tid, []).append(Fault.parse(spec))
    # never overwrite a file cmtools did not write: every planned file must be absent or
    # listed in the folder's manifest
    if out.is_dir():
        listed = set((read_manifest(out) or {}).get("files", {}))
        for rel in _planned(args):
            if (out / rel).exists() and rel not in listed:
                raise InputError(f"--output: must not hold files cmtools did not write, got "
                                 f"{str(out)!r} ({rel} exists)")
    return faults


def run(args) -> int:
    import sys
    import warnings
    from pathlib import Path

    from cmtools.outputs import OutputSet
    from cmtools.simulation.fleet import simulate_fleet

    faults = check_args(args)
    out = Path(args.output)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with OutputSet(out, option="--output", kind="cmtools-fleet") as s:
            index = s.path("fleet.csv")
            stage = index.parent
            res = simulate_fleet(args.drivetrain, stage, turbines=args.turbines,
                                 records_per_turbine=args.records, duration_s=args.duration,
                                 fs_hz=args.fs, seed=args.seed, start_time=args.start,
                                 interval_h=args.interval_h, faults=faults)
            df = res.to_frame()
            df["path"] = [str(out / Path(p).relative_to(stage)) for p in df["path"]]
            df.to_csv(index, index=False)
    for msg in dict.fromkeys(str(w.message) for w in caught):
        print(f"cmtools fleet: warning: {msg}", file=sys.stderr)
    print(f"wrote {len(df)} records of {df['turbine_id'].nunique()} turbines to {args.output} "
          f"(index fleet.csv, manifest.json)")
    return 0
