"""``cmtools report``: the automated frequency report of one record."""

from __future__ import annotations

from cmtools.cli._common import add_drivetrain_argument


def register(sub) -> None:
    p = sub.add_parser(
        "report", help="automated frequency report of a record (HTML, Markdown, JSON, PNG)",
        description="Analyse a record and write DIR/report.html (self-contained), "
                    "DIR/report.md, DIR/report.json and DIR/figures/*.png.")
    p.add_argument("record", metavar="RECORD", help="record file (.h5, .csv, .wav, .mat, ...)")
    add_drivetrain_argument(p)
    p.add_argument("--speed", type=float, metavar="RPM",
                   help="reference-shaft speed in rpm (default: from the record)")
    p.add_argument("--natural-frequencies", metavar="FILE",
                   help="natural frequencies in Hz (JSON list or object with "
                        "'natural_frequencies_hz'/'frequencies', CSV with a frequency_hz "
                        "column, or one number per line): Campbell screening and "
                        "natural-frequency candidates")
    p.add_argument("--campbell-drivetrain", metavar="NAME_OR_FILE",
                   help="screen another drivetrain instead of --drivetrain (e.g. "
                        "zhang2017-2mw), with --natural-frequencies or else its own model "
                        "or published natural frequencies; labelled as another drivetrain")
    p.add_argument("--channels", metavar="NAME[,NAME...]", help="channels to analyse")
    p.add_argument("--fs", type=float, metavar="HZ",
                   help="sample rate for files that do not carry it (CSV without time column, "
                        "some MAT files)")
    p.add_argument("--threshold", "--confidence-threshold", dest="confidence_threshold",
                   type=float, default=None, metavar="C",
                   help="confidence (0-1) from which peaks are reported, as cmtools identify's "
                        "--threshold (default 0.5)")
    p.add_argument("--max-peaks", type=int, default=None, metavar="N",
                   help="strongest peaks kept per channel (default 200)")
    p.add_argument("--envelope-band", metavar="LO:HI",
                   help="bearing path: demodulation band in Hz (default: the kurtogram's); "
                        "the envelope section is then drawn for every vibration channel, also "
                        "of a drivetrain without bearings")
    p.add_argument("--prewhiten", action="store_true",
                   help="bearing path: cepstral pre-whitening before the envelope")
    fig = p.add_mutually_exclusive_group()
    fig.add_argument("--link-figures", action="store_true",
                     help="link figures/*.png from report.html instead of embedding them "
                          "(a lighter page for records with many channels)")
    fig.add_argument("--no-figures", action="store_true",
                     help="draw no figures (most of a small record's report time): "
                          "summary, tables and report.json only")
    p.add_argument("--baseline", metavar="ALARMS_JSON_OR_DIR",
                   help="a cmtools batch's alarms.json (or its output folder): list the record's "
                        "indicators against its turbine's baseline and alert thresholds")
    p.add_argument("--turbine", metavar="ID",
                   help="the record's turbine for --baseline (default: its metadata, else its "
                        "folder's name)")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="processes analysing the channels and drawing the figures (default: "
                        "one per core, at most 4)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="report folder")
    p.set_defaults(func=run)


def run(args) -> int:
    from cmtools.cli._common import campbell_options, parse_band, progress_printer
    from cmtools.report import build_report, write_report

    from cmtools.guard import check_number
    from cmtools.outputs import check_output_dir

    check_output_dir(args.output, "--output")
    check_number(args.speed, "--speed", low=0, high=1e5, low_open=True, unit="rpm",
                 allow_none=True)
    check_number(args.fs, "--fs", low=0, high=1e7, low_open=True, unit="Hz", allow_none=True)
    check_number(args.jobs, "--jobs", low=1, high=256, integer=True, allow_none=True)
    check_number(args.confidence_threshold, "--confidence-threshold", low=0, high=1,
                 allow_none=True)
    band = parse_band(args.envelope_band)
    campbell, nat_for_report = campbell_options(args)
    settings = {}
    if band is not None:
        settings["envelope_band_hz"] = band
    if args.prewhiten:
        settings["prewhiten"] = True
    if args.confidence_threshold is not None:
        settings["confidence_threshold"] = args.confidence_threshold
    if args.max_peaks is not None:
        settings["max_peaks"] = args.max_peaks
    channels = args.channels.split(",") if args.channels else None
    progress = None if args.quiet else progress_printer("report")
    jobs = "auto" if args.jobs is None else args.jobs
    report = build_report(args.record, args.drivetrain, speed_rpm=args.speed, channels=channels,
                          campbell=campbell, natural_frequencies_hz=nat_for_report,
                          read_options={"fs_hz": args.fs} if args.fs else None,
                          progress=progress, jobs=jobs, baseline=args.baseline,
                          turbine=args.turbine, **settings)
    out = write_report(report, args.output, embed_figures=not args.link_figures,
                       figures=not args.no_figures,
                       jobs=jobs, progress=progress)
    s = report.summary()
    print(f"report: {out / 'report.html'}")
    print(f"  {s['n_matched']} matched, {s['n_natural_candidates']} natural-frequency "
          f"candidates, {s['n_unexplained']} unexplained, {len(s['risk_flags'])} risk flags")
    for w in report.warnings:
        print(f"  warning {w['code']} ({', '.join(w['channels'])}): {w['message']}")
    return 0
