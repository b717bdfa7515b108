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
    p.add_argument("--channel", default="all",
                   help="vibration channel, or 'all' (default): every acceleration/velocity "
                   "channel, resonances merged across channels, each row naming the channel "
                   "where it stands highest over its floor")
    p.add_argument("--band", metavar="LOW:HIGH", help="band in Hz (default 1 : 0.4 fs)")
    p.add_argument("--window", type=float, metavar="S",
                   help="short-time window in s (default: from the sweep rate)")
    p.add_argument("--pulses-per-rev", type=int, default=1, help="tacho pulses per revolution")
    p.add_argument("--fs", type=float, metavar="HZ", help="sample rate for files without one")
    p.add_argument("--output", "-o", required=True, metavar="DIR", help="output folder")
    p.set_defaults(func=run)


def check_args(args) -> None:
    """Every option checked before the record is read (the output folder first)."""
    from cmtools.cli._oma import parse_band
    from cmtools.guard import check_number
    from cmtools.outputs import check_output_dir

    check_output_dir(args.output, "--output")
    check_number(args.window, "--window", low=0, high=1e4, low_open=True, unit="s",
                 allow_none=True)
    check_number(args.pulses_per_rev, "--pulses-per-rev", low=1, high=10_000, integer=True)
    check_number(args.fs, "--fs", low=0, high=1e7, low_open=True, unit="Hz", allow_none=True)
    parse_band(args.band)


def run(args) -> int:
    import json
    from pathlib import Path

    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from cmtools.cli._common import print_frame
    from cmtools.cli._oma import parse_band
    from cmtools.oma import runup
    from cmtools.outputs import OutputSet
    from cmtools.records import read_record

    check_args(args)
    band = parse_band(args.band)
    record = read_record(args.record, **({} if args.fs is None else {"fs_hz": args.fs}))
    res = runup(record, args.drivetrain, channel=args.channel, band_hz=band,
                window_s=args.window, pulses_per_rev=args.pulses_per_rev)
    out = Path(args.output)
    ax = res.plot()
    ax.figure.tight_layout()
    try:
        with OutputSet(out, option="--output", kind="cmtools-runup") as s:
            s.path("resonances.json").write_text(json.dumps(res.to_records(), indent=1) + "\n",
                                                 encoding="utf-8")
            res.to_frame().to_csv(s.path("resonances.csv"), index=False)
            ax.figure.savefig(s.path("campbell_measured.png"), dpi=120, format="png")
    finally:
        plt.close(ax.figure)
    df = res.to_frame()
    chans = sorted(set(df.channel.dropna())) if args.channel == "all" else [res.channel]
    print(f"# {args.record}: channel {', '.join(chans) or res.channel}, "
          f"{int((df.label == 'resonance').sum())} "
          f"resonance rows, {int((df.label == 'not observed').sum())} predicted crossings not "
          f"observed; " + "; ".join(res.notes))
    print_frame(df[["frequency_hz", "damping_ratio", "speed_rpm", "order", "excitation",
                    "model_mode", "predicted_speed_rpm", "label"]], "table",
                float_format="{:.5g}")
    print(f"wrote {out / 'campbell_measured.png'}, {out / 'resonances.csv'}, "
          f"{out / 'resonances.json'}")
    return 0
