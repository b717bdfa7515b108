"""``cmtools frequencies``: the kinematic frequency table of a drivetrain at given speeds."""

from __future__ import annotations

from cmtools.cli._common import add_drivetrain_argument


def register(sub) -> None:
    p = sub.add_parser(
        "frequencies", help="shaft, mesh, planet, bearing and sideband frequencies",
        description="Kinematic frequency table (Hz) of a drivetrain at one or more speeds of "
                    "its reference shaft (or of --shaft).")
    add_drivetrain_argument(p)
    p.add_argument("--speed", metavar="RPM[,RPM...]",
                   help="speed(s) in rpm; default: the drivetrain's cut-in, rated, cut-out")
    p.add_argument("--shaft", help="shaft the speed refers to (default: the reference shaft)")
    p.add_argument("--kinds", help="comma-separated kinds to keep "
                                   "(rotor,shaft,mesh,planet,bearing,sideband)")
    p.add_argument("--sidebands", type=int, default=2, metavar="K",
                   help="sidebands +-1..K around meshes and BPFI (0: none; default 2)")
    p.add_argument("--format", choices=("table", "csv", "json"), default="table")
    p.set_defaults(func=run)


def run(args) -> int:
    from cmtools.cli._common import parse_speeds, print_frame
    from cmtools.drivetrain import load_drivetrain
    from cmtools.errors import InputError
    from cmtools.kinematics import frequency_table

    from cmtools.guard import LIMITS, check_number

    check_number(args.sidebands, "--sidebands", low=0, high=LIMITS.sidebands, integer=True)
    dt = load_drivetrain(args.drivetrain)
    if args.speed is not None:
        speeds = parse_speeds(args.speed)
    elif dt.operating is not None:
        op = dt.operating
        speeds = sorted({op.cut_in_rpm, op.rated_rpm, op.cut_out_rpm})
    else:
        raise InputError("--speed: required (the drivetrain has no operating range)")
    kinds = args.kinds.split(",") if args.kinds else None
    table = frequency_table(dt, speeds, shaft=args.shaft, kinds=kinds, sidebands=args.sidebands)
    if args.format == "table":
        wide = table.pivot_table(index=["name", "kind", "source", "harmonic"], columns="speed_rpm",
                                 values="frequency_hz", sort=False).reset_index()
        wide.columns = [c if isinstance(c, str) else f"{c:g} rpm [Hz]" for c in wide.columns]
        alias = table.drop_duplicates("name").set_index("name")["alias"]
        wide["alias"] = wide["name"].map(alias)
        print(f"# {dt.name}: frequencies in Hz at {', '.join(f'{s:g}' for s in speeds)} rpm "
              f"of {dt.shaft(args.shaft or dt.reference).name}")
        print_frame(wide, "table", float_format="{:.4f}")
    else:
        print_frame(table, args.format)
    return 0
