"""``build_report``: analyse one record into a :class:`Report` (no files written)."""

from __future__ import annotations

import math
import os
import platform
from pathlib import Path

import numpy as np
import pandas as pd

from cmtools import __version__
from cmtools._workers import fork_map, worker_count
from cmtools.errors import InputError, field_error
from cmtools.report._identify import (PEAK_COLUMNS, UNRESOLVED_BINS, compare_ground_truth,
                                     from_identification, ground_truth_coverage,
                                     family_lines, length_for_coverage, name_ground_truth, note_combinations,
                                     note_unresolved, score_identification)
from cmtools.report._jsonutil import clean, sha256_file
from cmtools.report._model import ChannelSpectrum, Report
from cmtools.report._overview import (channel_overview, record_warnings,
                                     speed_spread)
from cmtools.report._resonance import campbell_section
from cmtools.report._sections import wavelet_section

__all__ = ["build_report", "ANALYSED_QUANTITIES", "DEFAULTS"]

#: quantities whose spectra the report analyses by default
ANALYSED_QUANTITIES = ("acceleration", "angular_acceleration", "velocity", "angular_velocity",
                       "displacement", "torque", "internal_torque", "force",
                       "transmission_error", "strain", "pressure", "voltage", "current")
#: default settings (documented in build_report)
DEFAULTS = {"window": "hann", "min_snr": 6.0, "max_peaks": 200, "confidence_threshold": 0.5,
            "tolerance_bins": 2.0, "natural_tolerance_rel": 0.03,
            "ground_truth_tolerance_rel": 0.001, "ground_truth_line_tolerance_bins": 0.25,
            "wavelet": "sym8", "wavelet_level": None, "wavelet_bands_shown": 4,
            "max_channels": 12, "sidebands": 2, "mesh_harmonics": "auto",
            "speed_tolerance": 0.02, "combinations": True,
            "margin": 0.05, "envelope_band_hz": None, "prewhiten": False,
            "bearing_envelope": True, "oma": True}
#: quantities the bearing path (envelope spectrum) runs on: structural vibration
ENVELOPE_QUANTITIES = ("acceleration", "velocity", "displacement")


def is_internal(quantity: str, name: str) -> bool:
    """A simulator's internal-torque channel (quantity ``internal_torque``, or ``torque``
    with 'internal' in the name): not a vibration channel."""
    return quantity == "internal_torque" or (quantity == "torque" and "internal" in name)


def _is_internal(ch) -> bool:
    return is_internal(ch.quantity, ch.name)


def _load_record(record, read_options=None):
    from cmtools.records import Record, read_record

    if isinstance(record, Record):
        return record, None
    if isinstance(record, (str, os.PathLike)):
        path = Path(record)
        return read_record(path, **dict(read_options or {})), path
    raise field_error("record", "must be a cmtools.records.Record or a path to a record file",
                      type(record).__name__)


def _load_drivetrain(drivetrain):
    from cmtools.drivetrain import Drivetrain, load_drivetrain

    if isinstance(drivetrain, Drivetrain):
        return drivetrain, getattr(drivetrain, "name", "drivetrain")
    if isinstance(drivetrain, (str, os.PathLike)):
        return load_drivetrain(str(drivetrain)), str(drivetrain)
    raise field_error("drivetrain", "must be a Drivetrain, a preset name or a TOML path",
                      type(drivetrain).__name__)


def _speed(record, drivetrain, speed_rpm):
    """(reference-shaft speed in rpm, where it came from)."""
    if speed_rpm is not None:
        if isinstance(speed_rpm, bool) or not isinstance(speed_rpm, (int, float, np.number)) \
                or not math.isfinite(float(speed_rpm)) or float(speed_rpm) <= 0:
            raise field_error("speed_rpm", "must be a finite number > 0 (rpm)", speed_rpm)
        return float(speed_rpm), "argument"
    if record.speed_rpm is not None and record.speed_rpm > 0:
        return float(record.speed_rpm), "record metadata speed_rpm"
    for ch in record.channels:
        if ch.quantity == "speed":
            mean = float(np.mean(ch.data))
            if mean <= 0:
                continue
            comp = ch.component
            try:
                from cmtools.kinematics import shaft_speeds

                sp = shaft_speeds(drivetrain, mean, shaft=comp)
                ref = sp[sp["shaft"] == drivetrain.reference]["speed_rpm"].abs()
                return float(ref.iloc[0]), f"mean of channel {ch.name} ({comp} shaft)"
            except (InputError, IndexError, KeyError):
                return mean, f"mean of channel {ch.name} (taken as the reference shaft)"
    raise InputError("speed_rpm: must be given (--speed RPM): the record has no speed_rpm "
                     "metadata and no speed channel, got None")


def _select_channels(record, channels, max_channels, notes):
    """Default: vibration-like channels (at most ``max_channels``) plus the internal-torque
    channels, one per stage (the first of each ``stageN`` component), at most 4."""
    if channels is None:
        vib = [ch for ch in record.channels
               if ch.quantity in ANALYSED_QUANTITIES and not _is_internal(ch)]
        internal, stages = [], set()
        for ch in record.channels:
            if _is_internal(ch):
                stage = ch.component.split(".")[0]
                if stage not in stages and len(internal) < 4:
                    stages.add(stage)
                    internal.append(ch)
        if not vib and not internal:
            raise field_error("channels", "must name channels to analyse (the record has none "
                              f"of the quantities {', '.join(ANALYSED_QUANTITIES)})",
                              list(record.names))
        if len(vib) > max_channels:
            notes.append(f"{len(vib)} vibration channels could be analysed; the first "
                         f"{max_channels} were (pass channels= to choose)")
            vib = vib[:max_channels]
        n_int = sum(_is_internal(ch) for ch in record.channels)
        if n_int > len(internal):
            notes.append(f"{n_int} internal-torque channels; one per stage analysed: "
                         + ", ".join(ch.name for ch in internal))
        return vib + internal
    if isinstance(channels, str):
        channels = [channels]
    return [record.channel(n) for n in channels]


def _natural(natural_frequencies_hz):
    if natural_frequencies_hz is None:
        return None
    try:
        arr = np.asarray(natural_frequencies_hz, dtype=float).ravel()
    except (TypeError, ValueError):
        raise field_error("natural_frequencies_hz", "must be a list of numbers (Hz)",
                          natural_frequencies_hz) from None
    if arr.size == 0 or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise field_error("natural_frequencies_hz", "must be positive finite numbers (Hz)",
                          arr.tolist()[:8])
    return [float(v) for v in arr]


def _mesh_harmonics(value, dt, speed, nyq) -> int:
    if value != "auto":
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise field_error("mesh_harmonics", "must be 'auto' or a positive integer", value)
        return value
    from cmtools.kinematics import frequency_table

    t = frequency_table(dt, speed, kinds=["mesh"], mesh_harmonics=1, sidebands=0)
    if t.empty:                         # no gear stage (a bearing rig)
        return 3
    first = t[t["name"].str.endswith(".mesh.1x") & (t["frequency_hz"] > 0)]["frequency_hz"]
    if not len(first):
        return 3
    return int(min(60, max(3, math.ceil(nyq / float(first.min())))))


def _envelope_band(band):
    """The ``envelope_band_hz`` setting as identify takes it: "kurtogram" for None."""
    if band is None:
        return "kurtogram"
    if isinstance(band, str) or len(band) != 2 or not 0 <= float(band[0]) < float(band[1]):
        raise field_error("envelope_band_hz", "must be None or (low_hz, high_hz) with "
                          "0 <= low < high", band)
    return (float(band[0]), float(band[1]))


def _search_band(n_samples: int, fs_hz: float):
    """Search band for identify that leaves out a tiny last running-median block near fs/2
    (find_peaks' floor: blocks of about 64 resolution bins; a block of 1-3 bins, e.g. the
    halved Nyquist bin alone, would pull the interpolated floor down near fs/2 and let noise
    through): None when the spectrum length has no such block."""
    import scipy.fft

    nfft = scipy.fft.next_fast_len(n_samples, real=True)
    nbins = nfft // 2 + 1
    p = nfft / n_samples
    w = max(16, int(round(64 * p)))
    r = nbins % w
    if r == 0 or r >= w // 4:
        return None
    return (0.0, (nbins - r - w) * fs_hz / nfft)


#: the report notes a ground truth this likely to "explain" a random frequency
GROUND_TRUTH_CHANCE_WARN = 0.3


def _identify_analysis(rec, dt, ch, speed, opts, nat):
    """identify() on one channel -- the report's only matcher: its explained peaks, names and
    confidences are the report's; the report adds natural-frequency candidates among the
    rest and notes."""
    from cmtools.analysis.identify import identify

    res = identify(rec, dt, channel=ch.name, speed_rpm=speed, method="fft",
                   speed_tolerance=float(opts["speed_tolerance"]), min_snr=float(opts["min_snr"]),
                   max_peaks=int(opts["max_peaks"]), window=opts["window"],
                   reporting_threshold=float(opts["confidence_threshold"]),
                   band_hz=_search_band(rec.n_samples, rec.fs_hz),
                   bearing_envelope=bool(opts["bearing_envelope"])
                   and ch.quantity in ENVELOPE_QUANTITIES and not _is_internal(ch),
                   envelope_band_hz=_envelope_band(opts["envelope_band_hz"]),
                   prewhiten=bool(opts["prewhiten"]))
    ident = from_identification(res, channel=ch.name, unit=ch.unit,
                                natural_frequencies_hz=nat or (),
                                natural_tolerance_rel=float(opts["natural_tolerance_rel"]))
    if opts["combinations"]:
        ident = note_combinations(ident, res.combinations)
    det = {k: v for k, v in res.details.items() if isinstance(v, (int, float, str))}
    if res.envelope is not None:
        det["_envelope"] = res.envelope
    det["speed_rpm_used"] = float(res.speed_rpm)
    det["combinations"] = int(len(res.combinations))
    det["method_used"] = res.method
    warns = [{**w, "channel": ch.name} for w in res.warnings]
    return res.spectrum, ident, det, warns


def _versions() -> dict:
    import matplotlib
    import pywt
    import scipy

    return {"cmtools": __version__, "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "pandas": pd.__version__,
            "matplotlib": matplotlib.__version__, "pywavelets": pywt.__version__}


def build_report(record, drivetrain, speed_rpm: float | None = None, channels=None, *,
                 campbell="auto", natural_frequencies_hz=None, title: str | None = None,
                 source_path=None, source_sha256: str | None = None,
                 read_options: dict | None = None, progress=None, jobs: int | str = 1,
                 baseline=None, turbine: str | None = None, **settings) -> Report:
    """Analyse a record into an automated frequency report (data only; see write_report).

    Parameters
    ----------
    record : Record or path-like
        The record, or a file :func:`cmtools.records.read_record` reads (its SHA-256 goes
        into the provenance).
    drivetrain : Drivetrain, str or path-like
        The machine the record was taken on (preset name or TOML file).
    speed_rpm : float, optional
        Reference-shaft speed. Units: rpm. Default: ``record.metadata["speed_rpm"]``, else the
        mean of a ``speed`` channel (converted to the reference shaft).
    channels : str or list of str, optional
        Channels to analyse. Default: every channel of a vibration-like quantity
        (:data:`ANALYSED_QUANTITIES`), at most ``max_channels``.
    campbell : "auto", None, dict or CampbellResult
        Resonance screening. ``"auto"`` (default) screens the record's own ``drivetrain``:
        with ``natural_frequencies_hz`` when given (mode shapes from its dynamic model where
        every given frequency pairs with a model mode within 10 %, so verdicts can be
        reached), else the modes of its dynamic model (the same verdicts as ``cmtools
        campbell -d NAME``), else its published natural frequencies; with none of these a
        note says so. A dict ``{"drivetrain": ..., "natural_frequencies_hz": [...],
        "margin": 0.05}`` screens the drivetrain named (another one is labelled as such; without
        frequencies its own model or published set); a ready
        :class:`cmtools.screening.CampbellResult` is used as is; None skips.
    natural_frequencies_hz : sequence of float, optional
        Natural frequencies of ``drivetrain``. Units: Hz. They explain unmatched peaks
        (natural-frequency candidates) and feed the Campbell screening.
    title : str, optional
        Report title (default from the record file name or the drivetrain).
    source_path : path-like, optional
        The file the record was read from, when ``record`` is a Record (for the hash).
    source_sha256 : str, optional
        That file's SHA-256 when the caller has it already (a batch hashes every input to
        skip finished records): the file is then not read a second time.
    read_options : dict, optional
        Importer options for a path (e.g. ``{"fs_hz": 12000}`` for a CSV without a time
        column), see :func:`cmtools.records.read_record`.
    progress : callable, optional
        Called with one line of text per step (each channel, then the sections), e.g.
        ``lambda line: print(line, file=sys.stderr)``.
    baseline : path-like, dict or pandas.DataFrame, optional
        A fleet baseline: a batch's ``alarms.json`` (or its output folder), its parsed dict,
        or :attr:`cmtools.indicators.fleet.FleetAlarms.thresholds`. The report then lists the
        record's indicators (:func:`cmtools.indicators.record_indicators` of the analysed
        acceleration channels) against its turbine's baseline and alert thresholds in the
        operating bin of its speed (:func:`cmtools.indicators.fleet.baseline_comparison`).
    turbine : str, optional
        The record's turbine (default: ``metadata["turbine"]`` / ``["turbine_id"]``, else the
        record file's folder name, as ``cmtools batch`` does).
    jobs : int or "auto"
        Processes that analyse the channels (``"auto"``: one per core, at most 4), forked
        from this one where that is safe (no other Python thread running; else one
        process, see :mod:`cmtools._workers`). The report is the same either way.
    **settings
        Override :data:`DEFAULTS`: ``window`` (spectrum window, "hann"), ``min_snr`` (peak
        detection threshold over the local median floor, 6), ``max_peaks`` per channel (200),
        ``confidence_threshold`` (0.5), ``tolerance_bins`` (2 resolution bins) and
        ``ground_truth_tolerance_rel`` (0.001: a simulated record's lines are where the
        ground truth says, so the comparison is tight) of the ground-truth comparison,
        ``natural_tolerance_rel`` (0.03),
        ``wavelet`` ("sym8"), ``wavelet_level`` (default
        min(6, allowed)), ``wavelet_bands_shown`` (4), ``max_channels`` (12), ``sidebands`` (2),
        ``mesh_harmonics`` of the kinematic table ("auto": enough for the lowest mesh to
        reach Nyquist, 3 to 60; gear meshes with rectangular stiffness excite them all),
        ``margin`` (Campbell separation margin, fraction or preset name, 0.05),
        ``speed_tolerance`` (relative speed uncertainty given to
        :func:`cmtools.analysis.identify`, the only matcher, 0.02; it refines the speed from
        the peaks), ``combinations`` (True: note identify's sum/difference products of
        explained lines, ``Identification.combinations``, on the peaks as tentative),
        ``ground_truth_line_tolerance_bins`` (0.25: a peak this close to an excited line of
        a simulated record's ground truth is explained by it), ``envelope_band_hz``
        (None: the kurtogram's band; ``(low_hz, high_hz)``: the bearing path's demodulation
        band, then run on every vibration channel even without bearings) and ``prewhiten``
        (False: cepstral pre-whitening before the envelope), ``bearing_envelope`` (True: the
        bearing path, :func:`cmtools.analysis.identify` with ``bearing_envelope=True``, on
        every acceleration, velocity or displacement channel of a drivetrain with bearings;
        about 0.9 s per 60 s channel at 25.6 kHz and one small figure), ``oma`` (True: the
        natural frequencies identified from the record, ``natural_frequencies_from_record``,
        on records of at least 120 s with at least 2 vibration channels; about 30-90 s for
        600 s of 18 channels at 2048 Hz; False: a note instead).

    Returns
    -------
    Report

    Raises
    ------
    InputError
        Unknown setting, bad speed, unknown channel, unreadable record.
    """
    from cmtools.kinematics import frequency_table

    unknown = set(settings) - set(DEFAULTS)
    if unknown:
        raise field_error("settings", f"must be among {', '.join(DEFAULTS)}", sorted(unknown))
    opts = {**DEFAULTS, **settings}
    _envelope_band(opts["envelope_band_hz"])           # checked before any work
    worker_count(jobs)
    base_th = _load_baseline(baseline) if baseline is not None else None
    rec, path = _load_record(record, read_options)
    path = path or (Path(source_path) if source_path is not None else None)
    dt, dt_label = _load_drivetrain(drivetrain)
    speed, speed_source = _speed(rec, dt, speed_rpm)
    nat = _natural(natural_frequencies_hz)
    notes: list[str] = []
    chans = _select_channels(rec, channels, int(opts["max_channels"]), notes)
    nyq = rec.fs_hz / 2
    table = frequency_table(dt, speed, sidebands=int(opts["sidebands"]),
                            mesh_harmonics=_mesh_harmonics(opts["mesh_harmonics"], dt, speed, nyq))
    table = table.assign(below_nyquist=table["frequency_hz"] < nyq)
    positive = table["frequency_hz"][table["frequency_hz"] > 0]
    if len(positive) and not (positive < nyq).any():
        raise field_error("fs_hz", f"must exceed twice the lowest kinematic line "
                          f"({positive.min():.4g} Hz at {speed:g} rpm) for a report; every "
                          f"line is above the record's Nyquist frequency {nyq:g} Hz", rec.fs_hz)

    say = progress if callable(progress) else (lambda line: None)
    analysed = fork_map(lambda k: _identify_analysis(rec, dt, chans[k], speed_rpm, opts, nat),
                        len(chans), jobs,
                        before=lambda k: say(f"channel {k + 1}/{len(chans)}: {chans[k].name}"),
                        on_done=lambda k: say(f"channel {k + 1}/{len(chans)}: "
                                              f"{chans[k].name} (done)"))
    spectra, frames, details, warns = [], [], {}, []
    for ch, (spec, ident, det, w) in zip(chans, analysed):
        envelope = det.pop("_envelope", None)
        # the ground truth only scores: it names no peak and changes no confidence
        ident = name_ground_truth(
            ident, rec.ground_truth, resolution_hz=spec.resolution_hz,
            line_tolerance_bins=float(opts["ground_truth_line_tolerance_bins"]),
            natural_tolerance_rel=float(opts["natural_tolerance_rel"]))
        note_unresolved(ident, rec.ground_truth, resolution_hz=spec.resolution_hz)
        details[ch.name] = det
        warns.extend(w)
        frames.append(ident)
        spectra.append(ChannelSpectrum(ch.name, ch.quantity, ch.unit, spec, ident,
                                       _is_internal(ch), envelope))
    identified = (pd.concat(frames, ignore_index=True) if frames
                  else pd.DataFrame(columns=PEAK_COLUMNS))
    resolution = min(s.spectrum.resolution_hz for s in spectra)

    gt, score = None, None
    if rec.ground_truth is not None:
        bins = float(opts["ground_truth_line_tolerance_bins"])
        chance = ground_truth_coverage(rec.ground_truth, f_max_hz=nyq,
                                       tolerance_hz=bins * resolution)
        if chance > GROUND_TRUTH_CHANCE_WARN:
            need_s = length_for_coverage(rec.ground_truth, f_max_hz=nyq, tolerance_bins=bins,
                                         coverage=GROUND_TRUTH_CHANCE_WARN)
            notes.append(
                f"the ground truth is dense for this record's resolution ({resolution:.4g} Hz): "
                f"a frequency picked at random lies within {bins:g} bin of one of its lines "
                f"{chance:.0%} of the time, so a ground-truth match is weak evidence and lines "
                f"closer than {UNRESOLVED_BINS:g} bins show as one peak; "
                f"{need_s:.0f} s or more of record "
                f"would bring that under {GROUND_TRUTH_CHANCE_WARN:.0%}")
        gt = compare_ground_truth(rec.ground_truth, identified, resolution_hz=resolution,
                                  tolerance_bins=float(opts["tolerance_bins"]),
                                  tolerance_rel=float(opts["ground_truth_tolerance_rel"]))
        score = score_identification(
            identified, gt, chance_rate=chance, threshold=float(opts["confidence_threshold"]),
            families=family_lines(rec.ground_truth, f_max_hz=nyq),
            tolerance_hz=bins * resolution, f_max_hz=nyq)

    say("wavelet packets, resonance screening")
    wavelet = None
    vib = [c for c in chans if not _is_internal(c)] or chans
    try:
        wavelet = wavelet_section(vib[0], rec.fs_hz, table, wavelet=opts["wavelet"],
                                  level=opts["wavelet_level"],
                                  n_selected=int(opts["wavelet_bands_shown"]),
                                  min_snr=float(opts["min_snr"]),
                                  identified=identified[identified["channel"] == vib[0].name],
                                  window=opts["window"])
    except InputError as exc:
        notes.append(f"wavelet-packet section skipped: {exc}")

    from cmtools.report._record_modes import measured_mode_set, record_modes_section

    say("natural frequencies from the record")
    record_modes = record_modes_section(rec, dt, vib, speed, enabled=bool(opts["oma"]))
    # identified natural frequencies decide the verdict for the model modes they pair with
    # (the record's own drivetrain screened with its model; not when the user gives any)
    measured, n_measured = (measured_mode_set(dt, record_modes)
                            if campbell == "auto" and nat is None else (None, 0))
    camp = campbell_section(campbell, dt, measured if measured is not None else nat,
                            opts["margin"], notes, record_label=dt_label)
    if camp is not None and measured is not None:
        camp.basis = (f"modes of the dynamic model of {dt_label}, {n_measured} of them at "
                      "the natural frequencies identified from this record (model shapes)")
        record_modes["n_in_verdict"] = n_measured
    if camp is None and campbell in (None, False):
        notes.append("resonance not screened (campbell=None)")

    if not any(s.internal for s in spectra):
        notes.append("no internal-torque channel in the record (quantity internal_torque, or "
                     "torque with 'internal' in the name)")

    spread = speed_spread(rec, dt, speed)
    warnings = record_warnings(rec, dt, dt_label, speed, spread, notes,
                               _unique_warnings(warns))
    from cmtools.indicators import channel_component

    overview = channel_overview(spectra, float(opts["confidence_threshold"]),
                                components={c.name: channel_component(rec, c.name)
                                            for c in chans}, record=rec)
    summary_rows = rec.summary()
    summary_rows["analysed"] = summary_rows["name"].isin([c.name for c in chans])
    record_info = {
        "file": str(path) if path is not None else None,
        "file_name": path.name if path is not None else None,
        "sha256": source_sha256 or (sha256_file(path) if path is not None and path.is_file()
                                    else None),
        "start_time": rec.start_time, "fs_hz": rec.fs_hz, "nyquist_hz": nyq,
        "n_samples": rec.n_samples, "duration_s": rec.duration_s,
        "n_channels": len(rec.names), "source": rec.metadata.get("source"),
        "drivetrain_metadata": rec.metadata.get("drivetrain"),
        "has_ground_truth": rec.ground_truth is not None,
    }
    dt_info = {"name": dt.name, "given_as": dt_label, "reference_shaft": dt.reference,
               "ratio": float(getattr(dt, "ratio", float("nan")))}
    if title is None:
        title = f"Frequency report: {path.name if path is not None else dt.name}"
    settings_out = clean({**opts, "speed_rpm": speed, "channels": [c.name for c in chans],
                          "read_options": dict(read_options or {}),
                          "natural_frequencies_hz": nat,
                          "campbell": _describe_campbell(campbell)})
    provenance = {"versions": _versions(), "input_sha256": record_info["sha256"],
                  "input_file": record_info["file"],
                  "identification": "cmtools.analysis.identify",
                  "identification_details": details,
                  "campbell": camp.method if camp is not None else None}
    base = (_baseline_section(rec, dt, path, speed, chans, base_th, turbine, notes)
            if base_th is not None else None)
    return Report(title=title, record=clean(record_info), channels=summary_rows,
                  drivetrain=clean(dt_info), speed_rpm=speed, speed_source=speed_source,
                  kinematics=table, spectra=spectra, identified=identified, wavelet=wavelet,
                  ground_truth=gt, campbell=camp, settings=settings_out,
                  provenance=clean(provenance), notes=notes, warnings=warnings,
                  overview=overview, speed_spread=clean(spread) if spread else None,
                  identification_score=clean(score) if score is not None else None,
                  record_modes=clean(record_modes),
                  baseline=clean(base) if base is not None else None)


def _load_baseline(baseline):
    """``(thresholds, file)`` of a baseline argument (see :func:`build_report`)."""
    import json

    import pandas as pd

    if isinstance(baseline, pd.DataFrame):
        return baseline, None
    if isinstance(baseline, dict):
        return pd.DataFrame(baseline.get("thresholds") or []), None
    p = Path(baseline)
    if p.is_dir():
        p = p / "alarms.json"
    if not p.is_file():
        raise field_error("baseline", "must be a batch's alarms.json or its output folder", str(baseline))
    try:
        doc = json.loads(p.read_text())
    except (OSError, ValueError) as exc:
        raise field_error("baseline", "must be a readable alarms.json", f"{p} ({exc})") from None
    if not isinstance(doc, dict) or doc.get("schema") != "cmtools-fleet-alarms":
        raise field_error("baseline", "must be a cmtools-fleet-alarms file (alarms.json)", str(p))
    return pd.DataFrame(doc.get("thresholds") or []), str(p)


def _baseline_section(rec, dt, path, speed, chans, loaded, turbine, notes):
    """The record's indicators against its turbine's baseline (``report.baseline``)."""
    from cmtools.indicators import record_indicators
    from cmtools.indicators.fleet import baseline_comparison, turbine_of

    th, file = loaded
    turb = turbine or turbine_of(rec.metadata, path)
    if not turb:
        notes.append("baseline given but the record's turbine is unknown (give turbine=)")
        return None
    acc = [c.name for c in chans if c.quantity == "acceleration"]
    if not acc:
        notes.append("baseline given but no analysed acceleration channel")
        return None
    tab = record_indicators(rec, dt, speed_rpm=speed, channel=acc)
    rows = baseline_comparison(tab, th, str(turb), speed)
    if not rows:
        notes.append(f"turbine {turb!r} has no baseline for these channels in the baseline given")
    return {"file": file, "turbine": str(turb), "rows": rows}


def _unique_warnings(warns: list) -> list:
    """One row per warning code and message (``channels``: where identify raised it)."""
    out: dict = {}
    for w in warns:
        key = (w["code"], w["message"])
        out.setdefault(key, {"code": w["code"], "message": w["message"], "channels": []})
        out[key]["channels"].append(w["channel"])
    return list(out.values())


def _describe_campbell(spec):
    if spec is None or spec is False or spec == "auto":
        return spec if spec == "auto" else None
    if isinstance(spec, dict):
        d = dict(spec)
        dt = d.get("drivetrain")
        if dt is not None and not isinstance(dt, (str, os.PathLike)):
            d["drivetrain"] = getattr(dt, "name", str(dt))
        if "modes" in d:
            d["modes"] = "given"
        return d
    return type(spec).__name__
