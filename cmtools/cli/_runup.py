"""``cmtools runup``: measured Campbell diagram and resonances of a run-up or coast-down record."""

from __future__ import annotations


def register(sub) -> None:
    from cmtools.cli._common import add_drivetrain_argument

    p = sub.add_parser(
        "runup", help="measured Campbell diagram and resonances of a run-up record",
        description="Short-time spectrum against speed (from the record's tacho or speed "
                    "channel), order tracks of the drivetrain's excitation lines, resonances "
                    "(order-track peaks: frequency, half-power damping, speed, order, paired "
                    "model mode) and the predicted crossings the record does not show. Writes "
                    "campbell_measured.png, resonances.csv and resonances.json into DIR.")
    p.add_argument("record", metavar="RECORD", help="record file (HDF5, CSV, WAV, MAT, TDMS, UFF)")
    add_drivetrain_argument(p)
    p.add_argument("--channel", help="vibration channel (default: the first acceleration channel)")
    p.add_argument("--band", metavar="LOW:HIGH", help="band in Hz (default 1 : 0.4 fs)")
    p.add_argument("--window", type=float, metavar="S",
                   help="short-time window in s (default: from the sweep rate)")
    p.add_argument("--pulses-per-rev", type=int, default=1, help="tacho pulses per revolution")
    p.add_argument("--fs", type=float, metavar="HZ", help="sample rate for files without one")
    p.add_argument("--output", "-o", required=True, metavar="DIR", help="output folder")
    p.set_defaults(func=run)


def run(args) -> int:
    import json
    from pathlib import Path

    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from cmtools._atomic import atomic_path
    from cmtools.cli._common import print_frame
    from cmtools.cli._oma import parse_band
    from cmtools.oma import runup
    from cmtools.records import read_record

    record = read_record(args.record, **({} if args.fs is None else {"fs_hz": args.fs}))
    res = runup(record, args.drivetrain, channel=args.channel, band_hz=parse_band(args.band),
                window_s=args.window, pulses_per_rev=args.pulses_per_rev)
    out = Path(args.output)
    with atomic_path(out / "resonances.json") as tmp:
        tmp.write_text(json.dumps(res.to_records(), indent=1) + "\n", encoding="utf-8")
    with atomic_path(out / "resonances.csv") as tmp:
        res.to_frame().to_csv(tmp, index=False)
    ax = res.plot()
    ax.figure.tight_layout()
    with atomic_path(out / "campbell_measured.png") as tmp:
        ax.figure.savefig(tmp, dpi=120, format="png")
    plt.close(ax.figure)
    df = res.to_frame()
    print(f"# {args.record}: channel {res.channel}, {int((df.label == 'resonance').sum())} "
          f"resonance rows, {int((df.label == 'not observed').sum())} predicted crossings not "
          f"observed; " + "; ".join(res.notes))
    print_frame(df[["frequency_hz", "damping_ratio", "speed_rpm", "order", "excitation",
                    "model_mode", "predicted_speed_rpm", "label"]], "table",
                float_format="{:.5g}")
    print(f"wrote {out / 'campbell_measured.png'}, {out / 'resonances.csv'}, "
          f"{out / 'resonances.json'}")
    return 0
