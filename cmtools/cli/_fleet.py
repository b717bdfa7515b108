"""``cmtools fleet``: simulate a fleet of records per turbine (turbine id and start time in
each record's metadata; optional growing faults) for fleet and trend tests."""

from __future__ import annotations

from cmtools.cli._common import add_drivetrain_argument


def register(sub) -> None:
    p = sub.add_parser(
        "fleet", help="simulate records per turbine (field-like, CMS sensors, growing faults)",
        description="Write OUT/<turbine>/<turbine>_<k>.h5: records_per_turbine simulated "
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


def run(args) -> int:
    from cmtools.errors import InputError
    from cmtools.simulation import Fault
    from cmtools.simulation.fleet import simulate_fleet

    faults = {}
    for item in args.fault:
        tid, sep, spec = item.partition("=")
        if not sep:
            raise InputError(f"--fault: must be TURBINE=KIND:LOCATION[:...], got {item!r}")
        faults.setdefault(tid, []).append(Fault.parse(spec))
    import sys
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = simulate_fleet(args.drivetrain, args.output, turbines=args.turbines,
                             records_per_turbine=args.records, duration_s=args.duration,
                             fs_hz=args.fs, seed=args.seed, start_time=args.start,
                             interval_h=args.interval_h, faults=faults)
    for msg in dict.fromkeys(str(w.message) for w in caught):
        print(f"cmtools fleet: warning: {msg}", file=sys.stderr)
    df = res.to_frame()
    print(f"wrote {len(df)} records of {df['turbine_id'].nunique()} turbines to {args.output}")
    return 0
