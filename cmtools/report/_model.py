"""The :class:`Report` dataclass and its sections: every number the report shows."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from cmtools.report._jsonutil import clean, frame_rows

__all__ = ["Report", "ChannelSpectrum", "WaveletSection", "CampbellSection", "SCHEMA_VERSION"]

#: version of the report.json layout (``cmtools/schemas/report.schema.json``)
SCHEMA_VERSION = "2.1"


@dataclass(eq=False)
class ChannelSpectrum:
    """The amplitude spectrum of one channel and the peaks identified in it.

    Attributes
    ----------
    channel, quantity, unit : str
        The channel and the unit of its samples (spectrum amplitude is peak, in ``unit``).
    spectrum : cmtools.analysis.Spectrum
        Frequencies in Hz, amplitude (peak) in ``unit``.
    peaks : pandas.DataFrame
        This channel's rows of the identified-frequency table.
    internal : bool
        True for an internal-torque channel (its own report section).
    envelope : cmtools.analysis.BearingEnvelope or None
        The bearing path's result on this channel (identify's ``envelope``): band,
        pre-whitening, envelope spectrum, per bearing the fitted slip and the defect lines
        found. Drawn in the channel's section; ``to_dict`` carries its compact summary.
    """

    channel: str
    quantity: str
    unit: str
    spectrum: object
    peaks: pd.DataFrame
    internal: bool = False
    envelope: object = None

    def to_dict(self) -> dict:
        s = self.spectrum
        return clean({"channel": self.channel, "quantity": self.quantity, "unit": self.unit,
                      "window": s.window, "resolution_hz": s.resolution_hz,
                      "n_samples": s.n_samples, "fmax_hz": float(s.frequency_hz[-1]),
                      "n_peaks": len(self.peaks), "internal": self.internal,
                      "envelope": None if self.envelope is None else self.envelope.to_dict()})


@dataclass(eq=False)
class WaveletSection:
    """Wavelet-packet band energies of one channel and the band spectra looked at.

    Attributes
    ----------
    channel, unit : str
    wavelet : str
    level : int
    band_width_hz : float
        Nominal band width, Hz.
    bands : pandas.DataFrame
        One row per node in frequency order: node, path, nominal and effective band edges
        (Hz), energy (unit^2, mean square), energy_fraction, lines (kinematic lines inside
        the nominal band).
    energy_map : ndarray
        ``(n_nodes, n_times)`` mean square of the node coefficients per time bin, unit^2.
    map_time_s : ndarray
        Centres of the time bins, s.
    selected : list of int
        The nodes (frequency positions) whose band spectra are shown: the most energetic.
    node_spectra : cmtools.analysis.NodeSpectra
    band_peaks : pandas.DataFrame
        Peaks of the selected band spectra: node, frequency_hz, amplitude, match.
    """

    channel: str
    unit: str
    wavelet: str
    level: int
    band_width_hz: float
    bands: pd.DataFrame
    energy_map: np.ndarray
    map_time_s: np.ndarray
    selected: list
    node_spectra: object
    band_peaks: pd.DataFrame

    def to_dict(self) -> dict:
        return clean({"channel": self.channel, "unit": self.unit, "wavelet": self.wavelet,
                      "level": self.level, "band_width_hz": self.band_width_hz,
                      "bands": frame_rows(self.bands), "selected_nodes": list(self.selected),
                      "band_peaks": frame_rows(self.band_peaks)})


@dataclass(eq=False)
class CampbellSection:
    """Campbell screening of a drivetrain: crossings and risk verdicts.

    Attributes
    ----------
    drivetrain : str
        Name of the drivetrain screened (may differ from the record's).
    natural_frequencies_hz : list of float
        Units: Hz.
    margin : float
        Separation margin, fraction.
    operating_range_rpm, speed_range_rpm : (float, float)
        Units: rpm of the reference shaft.
    rated_rpm : float
    crossings, risks : pandas.DataFrame
        Tables of :class:`cmtools.screening.CampbellResult` (or the report's own screening).
    result : object
        The screening result, kept to draw the diagram.
    method : str
        ``cmtools.screening.campbell`` or the fallback used.
    notes : list of str
    basis : str
        What was screened: the model's modes, published or given natural frequencies.
    own_drivetrain : bool
        True when ``drivetrain`` is the record's; False for another one, on request.
    record_drivetrain : str
        The record's drivetrain.
    """

    drivetrain: str
    natural_frequencies_hz: list
    margin: float
    operating_range_rpm: tuple
    speed_range_rpm: tuple
    rated_rpm: float
    crossings: pd.DataFrame
    risks: pd.DataFrame
    result: object = None
    method: str = "cmtools.screening.campbell"
    notes: list = field(default_factory=list)
    basis: str = ""
    own_drivetrain: bool = True
    record_drivetrain: str = ""

    def _flags(self, verdicts) -> list[str]:
        out = []
        r = self.risks
        if r is None or not len(r):
            return out
        for row in r.itertuples(index=False):
            verdict = getattr(row, "verdict", "risk")
            if bool(getattr(row, "in_margin_range", True)) and verdict in verdicts:
                out.append(f"{row.excitation} x mode {row.mode} ({row.natural_frequency_hz:.4g} Hz)"
                           f" at {row.crossing_speed_rpm:.4g} rpm: {verdict}")
        return out

    @property
    def risk_flags(self) -> list[str]:
        """``"excitation x mode N (f Hz) at n rpm: risk"`` for every crossing inside the
        margin range whose verdict is ``risk`` (the mode couples to the excitation)."""
        return self._flags(("risk",))

    @property
    def to_check(self) -> list[str]:
        """Crossings inside the margin range that could not be assessed (no mode shapes):
        potential resonances to check."""
        return self._flags(("unassessed",))

    def counts(self) -> dict:
        """Verdicts of the crossings inside the margin range: ``{verdict: count}``."""
        r = self.risks
        out = {v: 0 for v in ("risk", "unassessed", "low")}
        if r is None or not len(r) or "verdict" not in r.columns:
            return out
        inside = r[r["in_margin_range"].astype(bool)] if "in_margin_range" in r.columns else r
        for v, n in inside["verdict"].value_counts().items():
            out[str(v)] = int(n)
        return out

    @property
    def verdict(self) -> str:
        """One line: the screening's verdict on the operating range (widened by the margin)."""
        c = self.counts()
        if c["risk"]:
            head = f"RISK: {c['risk']} crossing(s) with a coupled mode"
        elif c["unassessed"]:
            head = f"CHECK: {c['unassessed']} crossing(s) unassessed (no mode shapes)"
        else:
            head = "clear: no crossing with a coupled mode"
        return (f"{head} in {self.margin_range_rpm[0]:.4g}-{self.margin_range_rpm[1]:.4g} rpm "
                f"({c['low']} with low coupling)")

    @property
    def margin_range_rpm(self) -> tuple:
        """The operating range widened by the margin. Units: rpm."""
        lo, hi = self.operating_range_rpm
        return ((1 - self.margin) * lo, (1 + self.margin) * hi)

    def to_dict(self) -> dict:
        return clean({"drivetrain": self.drivetrain, "method": self.method,
                      "basis": self.basis, "own_drivetrain": self.own_drivetrain,
                      "record_drivetrain": self.record_drivetrain, "verdict": self.verdict,
                      "verdict_counts": self.counts(),
                      "natural_frequencies_hz": list(self.natural_frequencies_hz),
                      "margin": self.margin, "operating_range_rpm": list(self.operating_range_rpm),
                      "speed_range_rpm": list(self.speed_range_rpm), "rated_rpm": self.rated_rpm,
                      "crossings": frame_rows(self.crossings), "risks": frame_rows(self.risks),
                      "risk_flags": self.risk_flags, "to_check": self.to_check,
                      "notes": list(self.notes)})


@dataclass(eq=False)
class Report:
    """Everything an automated frequency report shows, as data (see ``SCHEMA.md``).

    Build with :func:`cmtools.report.build_report`, write with
    :func:`cmtools.report.write_report`.

    Attributes
    ----------
    title : str
    record : dict
        Record summary: file, sha256, start_time, fs_hz (Hz), n_samples, duration_s (s),
        source, drivetrain metadata.
    channels : pandas.DataFrame
        One row per channel of the record: name, quantity, unit, mean, rms, min, max, analysed.
    drivetrain : dict
        name, source, reference shaft, overall ratio.
    speed_rpm : float
        Reference-shaft speed used. Units: rpm.
    speed_source : str
        Where the speed came from (argument, metadata, channel name).
    kinematics : pandas.DataFrame
        The kinematic table at ``speed_rpm`` (lines below Nyquist flagged).
    spectra : list of ChannelSpectrum
        One per analysed channel (internal-torque channels flagged).
    identified : pandas.DataFrame
        Every peak of every analysed channel: category ``matched``, ``natural_candidate``
        or ``unexplained``, match, error and confidence.
    wavelet : WaveletSection or None
    ground_truth : pandas.DataFrame or None
        For a simulated record: each ground-truth line, found or not, and the error.
    campbell : CampbellSection or None
    settings : dict
        The parameters the report was built with.
    provenance : dict
        cmtools version, library versions, input SHA-256, identification method.
    notes : list of str
        Remarks (sections skipped and why).
    warnings : list of dict
        ``{"code", "message"}``: what the engineer must see first: identify's warnings
        (codes in :data:`cmtools.analysis.WARNING_CODES`, with the ``channels`` that raised
        them), then the record's own (speed variation, drivetrain named in the metadata,
        short record, channels left out).
    identification_score : dict or None
        For a record with a ground truth: precision, recall and chance rate of the
        identification against it (it scores, it never names a peak).
    overview : pandas.DataFrame
        One row per analysed vibration channel: confident-peak counts, the strongest lines
        (``lines``: name, frequency_hz, amplitude, category) and for translational
        accelerations ``velocity_rms_mm_s`` over 10-1000 Hz (mm/s) and its ``zone``.
    speed_spread : dict or None
        Speed over the record from a speed channel (mean, std, min, max in rpm of the
        reference shaft; ``spread`` = std / mean).
    record_modes : dict or None
        Natural frequencies identified from the record itself (operational modal analysis,
        :mod:`cmtools.report._record_modes`): ``computed``, ``rule``, ``note``, ``modes``
        (frequency_hz, damping_ratio, their standard errors, mpc, mac_to_model, model_mode,
        model_frequency_hz, label, line), written as ``natural_frequencies_from_record``.
    """

    title: str
    record: dict
    channels: pd.DataFrame
    drivetrain: dict
    speed_rpm: float
    speed_source: str
    kinematics: pd.DataFrame
    spectra: list
    identified: pd.DataFrame
    wavelet: WaveletSection | None
    ground_truth: pd.DataFrame | None
    campbell: CampbellSection | None
    settings: dict
    provenance: dict
    notes: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    identification_score: dict | None = None
    overview: pd.DataFrame | None = None
    speed_spread: dict | None = None
    record_modes: dict | None = None
    baseline: dict | None = None

    @property
    def envelopes(self) -> list:
        """The bearing path's results (:class:`cmtools.analysis.BearingEnvelope`), one per
        channel that has one, in channel order."""
        return [s.envelope for s in self.spectra if s.envelope is not None]

    # ---- views -------------------------------------------------------------------------
    @property
    def confidence_threshold(self) -> float:
        """Confidence at or above which a peak counts (0-1)."""
        return float(self.settings["confidence_threshold"])

    def _category(self, name: str, strong: bool = True) -> pd.DataFrame:
        t = self.identified
        m = t["category"] == name
        if strong:
            m &= t["confidence"] >= self.confidence_threshold
        return t[m].reset_index(drop=True)

    @property
    def matched(self) -> pd.DataFrame:
        """Peaks identify explains (kinematic lines, their families, load skirts), at or above the confidence threshold."""
        return self._category("matched")

    @property
    def unexplained(self) -> pd.DataFrame:
        """Peaks that no kinematic line or natural frequency explains, above the threshold."""
        return self._category("unexplained")

    @property
    def natural_candidates(self) -> pd.DataFrame:
        """Unmatched peaks near a natural frequency or resolvably damped, above the threshold."""
        return self._category("natural_candidate")

    def summary(self) -> dict:
        """Headline numbers: speed, counts per category, matched lines, risk flags, GT score."""
        matched = self.matched
        lines = {}
        for row in matched.sort_values("amplitude", ascending=False).itertuples(index=False):
            key = f"{row.match}@{row.channel}"
            lines.setdefault(key, {"line": row.match, "channel": row.channel,
                                   "frequency_hz": row.frequency_hz,
                                   "amplitude": row.amplitude, "unit": row.unit})
        gt = self.ground_truth
        gt_summary = None
        if gt is not None:
            use = gt[gt["below_nyquist"] & gt["excited"]]
            gt_summary = {"lines_below_nyquist": int(len(use)), "found": int(use["found"].sum()),
                          "mesh_lines": int((use["kind"] == "mesh").sum()),
                          "mesh_found": int(use.loc[use["kind"] == "mesh", "found"].sum())}
        return clean({
            "speed_rpm": self.speed_rpm, "n_peaks": len(self.identified),
            "n_matched": len(matched), "n_unexplained": len(self.unexplained),
            "n_natural_candidates": len(self.natural_candidates),
            "confidence_threshold": self.confidence_threshold,
            "matched_lines": list(lines.values()),
            "risk_flags": self.campbell.risk_flags if self.campbell is not None else [],
            "crossings_to_check": len(self.campbell.to_check) if self.campbell is not None else 0,
            "ground_truth": gt_summary,
        })

    def to_dict(self) -> dict:
        """The report as strict-JSON data (``report.json`` without the figure list)."""
        kin = self.kinematics
        return clean({
            "schema": "cmtools-report", "schema_version": SCHEMA_VERSION,
            "title": self.title, "record": self.record,
            "channels": frame_rows(self.channels), "drivetrain": self.drivetrain,
            "speed_rpm": self.speed_rpm, "speed_source": self.speed_source,
            "summary": self.summary(),
            "kinematics": frame_rows(kin),
            "spectra": [s.to_dict() for s in self.spectra],
            "identified": frame_rows(self.identified),
            "wavelet_packets": self.wavelet.to_dict() if self.wavelet is not None else None,
            "ground_truth": frame_rows(self.ground_truth) if self.ground_truth is not None else None,
            "campbell": self.campbell.to_dict() if self.campbell is not None else None,
            "settings": self.settings, "provenance": self.provenance, "notes": list(self.notes),
            "warnings": [dict(w) for w in self.warnings],
            "identification_score": self.identification_score,
            "speed_spread": self.speed_spread,
            "overview": (frame_rows(self.overview) if self.overview is not None else []),
            "natural_frequencies_from_record": self.record_modes,
            "baseline": self.baseline,
        })
