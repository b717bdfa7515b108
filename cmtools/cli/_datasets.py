"""``cmtools datasets``: list the shipped records (and regenerate them)."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser(
        "datasets", help="list the shipped records",
        description="List the records shipped in datasets/ (simulated with cmtools), with the "
                    "command that regenerates each. Any command that takes a record file also "
                    "takes a dataset's name.")
    p.add_argument("--format", choices=("table", "json"), default="table")
    p.add_argument("--regenerate", nargs="*", metavar="NAME",
                   help="simulate the datasets again from their catalogue settings, into "
                        "datasets/ (all when no NAME is given)")
    p.set_defaults(func=run)


def run(args) -> int:
    import sys
    import warnings

    import pandas as pd

    from cmtools.cli._common import print_frame
    from cmtools.datasets import dataset, datasets_dir, list_datasets, regenerate

    if args.regenerate is not None:
        names = args.regenerate or [d.name for d in list_datasets()]
        for name in names:
            dataset(name)                      # unknown names fail before any work
        for name in names:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                path = regenerate(name)
            for w in caught:
                print(f"cmtools datasets: {name}: warning: {w.message}", file=sys.stderr)
            print(f"wrote {path}")
        return 0
    rows = [{"name": d.name, "drivetrain": d.drivetrain,
             "size_mb": round(d.path.stat().st_size / 1e6, 2) if d.path.is_file() else None,
             "description": d.description, "command": d.command} for d in list_datasets()]
    frame = pd.DataFrame(rows, columns=["name", "drivetrain", "size_mb", "description", "command"])
    if args.format == "table":
        print(f"# datasets in {datasets_dir()}")
        for r in rows:
            print(f"{r['name']}  ({r['drivetrain']}, {r['size_mb']} MB)\n    {r['description']}\n"
                  f"    regenerate: {r['command']}")
        return 0
    print_frame(frame, "json")
    return 0
