"""``cmtools presets``: list the shipped drivetrain presets."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("presets", help="list the shipped drivetrain presets",
                       description="List the drivetrain presets shipped with cmtools.")
    p.add_argument("--format", choices=("table", "json"), default="table")
    p.set_defaults(func=run)


def run(args) -> int:
    import pandas as pd

    from cmtools.cli._common import print_frame
    from cmtools.drivetrain import list_presets, load_drivetrain

    rows = []
    for name in list_presets():
        dt = load_drivetrain(name)
        stages = "+".join(s.type for s in dt.stages) or "no gear stages"
        op = dt.operating
        rows.append({"preset": name, "description": dt.name, "stages": stages,
                     "ratio": round(dt.ratio, 4), "reference": dt.shaft(dt.reference).name,
                     "rated_rpm": op.rated_rpm if op else None, "source": dt.source})
    frame = pd.DataFrame(rows)
    if args.format == "table":
        frame = frame.drop(columns=["source"])
    print_frame(frame, args.format)
    return 0
