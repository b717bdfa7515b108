"""``cmtools identify``: which kinematic lines are in a record, and which peaks are unexplained."""

from __future__ import annotations


def register(sub) -> None:
    from cmtools.cli._common import add_drivetrain_argument

    p = sub.add_parser(
        "identify", help="match the peaks of a record's spectrum to the drivetrain's lines",
        description="Peaks of one channel's spectrum (fft, wavelet-packet node spectra, envelope "
                    "or order spectrum) matched to the kinematic frequency table of the drivetrain "
                    "at the record's speed; unexplained peaks and natural-frequency candidates.")
    p.add_argument("record", metavar="RECORD", help="record file (HDF5, CSV, WAV, MAT, TDMS, UFF)")
    add_drivetrain_argument(p)
    p.add_argument("--channel", help="channel name (default: the only / first acceleration channel)")
    p.add_argument("--speed", type=float, metavar="RPM",
                   help="speed of the reference shaft in rpm (default: the record's metadata, else "
                        "the mean of its speed channel)")
    p.add_argument("--method", choices=("fft", "wavelet", "envelope", "order"), default="fft")
    p.add_argument("--fs", type=float, metavar="HZ",
                   help="sample rate in Hz for files that do not store it (CSV without a time "
                        "column, CWRU .mat)")
    p.add_argument("--speed-tolerance", type=float, default=0.02, metavar="FRACTION",
                   help="relative speed uncertainty of a match (default 0.02)")
    p.add_argument("--min-snr", type=float, default=6.0, help="peak / local floor threshold (default 6)")
    p.add_argument("--threshold", type=float, default=0.5,
                   help="confidence from which a match is reported as explained (default 0.5)")
    p.add_argument("--max-peaks", type=int, default=100)
    p.add_argument("--envelope-band", metavar="LO:HI",
                   help="envelope method: demodulation band in Hz (default: the kurtogram's)")
    p.add_argument("--prewhiten", action="store_true",
                   help="envelope method: cepstral pre-whitening first (removes gear lines)")
    p.add_argument("--all", action="store_true", help="table: list every peak, not only explained "
                                                     "and the 20 strongest unexplained")
    p.add_argument("--format", choices=("table", "json"), default="table")
    p.set_defaults(func=run)


def run(args) -> int:
    import json
    import sys

    from cmtools.analysis.identify import identify
    from cmtools.cli._common import parse_band, print_frame
    from cmtools.records import read_record

    from cmtools.guard import check_number

    check_number(args.speed, "--speed", low=0, high=1e5, low_open=True, unit="rpm",
                 allow_none=True)
    check_number(args.fs, "--fs", low=0, high=1e7, low_open=True, unit="Hz", allow_none=True)
    check_number(args.speed_tolerance, "--speed-tolerance", low=0, high=0.5)
    check_number(args.min_snr, "--min-snr", low=0, high=1e6, low_open=True)
    check_number(args.threshold, "--threshold", low=0, high=1)
    check_number(args.max_peaks, "--max-peaks", low=1, high=100_000, integer=True)

    band = parse_band(args.envelope_band) or "kurtogram"
    options = {} if args.fs is None else {"fs_hz": args.fs}
    record = read_record(args.record, **options)
    res = identify(record, args.drivetrain, channel=args.channel, speed_rpm=args.speed,
                   method=args.method, speed_tolerance=args.speed_tolerance, min_snr=args.min_snr,
                   reporting_threshold=args.threshold, max_peaks=args.max_peaks,
                   envelope_band_hz=band, prewhiten=args.prewhiten)
    if args.format == "json":
        json.dump(res.to_dict(), sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0
    cols = ["frequency_hz", "amplitude", "snr", "match", "kind", "error_hz", "confidence"]
    est = res.details.get("speed_rpm_estimated", res.speed_rpm)
    print(f"# {args.record}: channel {res.channel}, method {res.method}, "
          f"resolution {res.spectrum.resolution_hz:.4g} Hz, speed {res.speed_rpm:.6g} rpm "
          f"(given {res.details.get('nominal_speed_rpm', est):.6g})")
    for w in res.warnings:
        print(f"# warning {w['code']}: {w['message']}")
    print(f"# explained peaks (confidence >= {res.reporting_threshold:g}): {len(res.matched)}")
    if len(res.matched):
        print_frame(res.matched[cols].sort_values("frequency_hz"), "table")
    un = res.unexplained if args.all else res.unexplained.head(20)
    print(f"# unexplained peaks: {len(res.unexplained)}" + ("" if args.all or len(un) == len(res.unexplained)
                                                           else " (20 strongest shown)"))
    if len(un):
        print_frame(un[["frequency_hz", "amplitude", "snr", "damping_ratio"]].sort_values("frequency_hz"), "table")
    if len(res.combinations):
        print(f"# unexplained peaks at sums/differences of explained lines: {len(res.combinations)}")
        print_frame(res.combinations, "table")
    if res.envelope is not None:
        print(f"# bearing path: {res.envelope.summary()}")
    nf = res.natural_frequency_candidates
    if len(nf):
        print(f"# natural-frequency candidates: {len(nf)}")
        print_frame(nf, "table")
    return 0
