"""``cmtools campbell``: Campbell diagram, crossings and resonance-risk table of a drivetrain."""

from __future__ import annotations

from cmtools.cli._common import add_drivetrain_argument


def register(sub) -> None:
    p = sub.add_parser(
        "campbell", help="Campbell diagram, exact crossings and resonance-risk table",
        description="Every excitation line (rotor nP, shaft orders, mesh orders, planet pass) "
                    "against every natural frequency: exact crossing speeds, separation "
                    "margins and a risk verdict per crossing. Writes campbell.png, "
                    "crossings.csv/.json and risks.csv/.json into DIR.")
    add_drivetrain_argument(p)
    p.add_argument("--natural-frequencies", metavar="FILE",
                   help="CSV with a frequency_hz column, or a JSON list of numbers (Hz); "
                        "default: the modes of the drivetrain's dynamic model")
    p.add_argument("--model", help="dynamic model to use when no frequency file is given")
    p.add_argument("--speed-range", metavar="LOW:HIGH",
                   help="speeds searched for crossings, rpm of the reference shaft "
                        "(default: the operating range widened by the margin)")
    p.add_argument("--margin", default="0.05",
                   help="separation margin: a fraction (0.05 = 5 %%) or a preset "
                        "(gl2010, dnv, api684); default 0.05")
    p.add_argument("--strain-threshold", type=float, default=0.10, metavar="FRACTION",
                   help="mesh strain-energy share that makes a mesh crossing a risk "
                        "(default 0.10)")
    p.add_argument("--kinetic-threshold", type=float, default=0.10, metavar="FRACTION",
                   help="kinetic-energy share of the excited components that makes a rotor "
                        "or shaft crossing a risk (default 0.10)")
    p.add_argument("--kinds", default="rotor,shaft,mesh,planet",
                   help="comma-separated excitation kinds (rotor,shaft,mesh,planet,sideband)")
    p.add_argument("--sidebands", type=int, default=0, metavar="K",
                   help="mesh sidebands +-1..K when 'sideband' is in --kinds (default 0)")
    p.add_argument("--output", "-o", required=True, metavar="DIR", help="output folder")
    p.set_defaults(func=run)


def _margin(text: str):
    try:
        return float(text)
    except ValueError:
        return text


def _write(out, res) -> list:
    import json

    from cmtools.outputs import atomic_path, frame_rows

    written = []
    for table in ("crossings", "risks"):
        frame = res.to_frame(table)
        with atomic_path(out / f"{table}.csv") as tmp:
            frame.to_csv(tmp, index=False)
        with atomic_path(out / f"{table}.json") as tmp:
            tmp.write_text(json.dumps(frame_rows(frame), indent=1) + "\n", encoding="utf-8")
        written += [out / f"{table}.csv", out / f"{table}.json"]
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    ax = res.plot()
    with atomic_path(out / "campbell.png") as tmp:
        ax.figure.savefig(tmp, dpi=120, format="png")
    plt.close(ax.figure)
    return [out / "campbell.png"] + written


def run(args) -> int:
    from pathlib import Path

    from cmtools.drivetrain import load_drivetrain
    from cmtools.screening import campbell

    from cmtools.guard import LIMITS, check_number
    from cmtools.outputs import check_output_dir

    check_output_dir(args.output, "--output")
    check_number(args.sidebands, "--sidebands", low=0, high=LIMITS.sidebands, integer=True)
    check_number(args.strain_threshold, "--strain-threshold", low=0, high=1)
    check_number(args.kinetic_threshold, "--kinetic-threshold", low=0, high=1)
    dt = load_drivetrain(args.drivetrain)
    if args.natural_frequencies:
        from cmtools.cli._common import natural_frequency_file

        modes = natural_frequency_file(args.natural_frequencies)
    else:
        from cmtools.screening import model_modes
        modes = model_modes(dt, model=args.model)
    kinds = [k.strip() for k in args.kinds.split(",") if k.strip()]
    from cmtools.cli._common import option_names

    with option_names({"speed_range_rpm": "--speed-range", "margin": "--margin",
                       "kinds": "--kinds", "sidebands": "--sidebands",
                       "strain_threshold": "--strain-threshold",
                       "kinetic_threshold": "--kinetic-threshold"}):
        res = campbell(dt, modes, args.speed_range, _margin(args.margin), kinds=kinds,
                       sidebands=args.sidebands, strain_threshold=args.strain_threshold,
                       kinetic_threshold=args.kinetic_threshold)
    files = _write(Path(args.output), res)
    counts = {v: len(res.verdicts(v)) for v in ("risk", "unassessed", "low", "clear")}
    lo, hi = res.speed_range_rpm
    print(f"{dt.name}: {len(res.excitations)} excitation lines x {len(res.modes)} natural "
          f"frequencies, {len(res.crossings)} crossings in {lo:g}-{hi:g} rpm, "
          f"{sum(c.in_operating_range for c in res.crossings)} inside the operating range")
    print("verdicts: " + ", ".join(f"{n} {v}" for v, n in counts.items()))
    for r in res.verdicts("risk"):
        print(f"  RISK mode {r.mode} {r.natural_frequency_hz:.4g} Hz x {r.excitation} at "
              f"{r.crossing_speed_rpm:.0f} rpm: {r.reason.split('; ', 1)[-1]}")
    for n in res.notes:
        print(f"note: {n}")
    print("wrote " + ", ".join(str(f) for f in files))
    return 0
