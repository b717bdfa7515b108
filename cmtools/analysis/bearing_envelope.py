"""The bearing path's result: one channel's envelope spectrum and its bearing defect lines.

:func:`cmtools.analysis.identify` returns it as ``Identification.envelope`` for
``method="envelope"`` and, with ``bearing_envelope=True``, beside any other method (the
report asks for it on every vibration channel of a drivetrain with bearings). It is built
from what the envelope path computed (:func:`cmtools.analysis.envelope_spectrum` on the
kurtogram's band or the given one, the peaks matched to bearing, shaft and cage lines only,
one slip factor fitted per defect family), never from a second envelope.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from cmtools._json import clean

from ._plot import axes, unit_label
from .spectrum import _decimate_for_plot

__all__ = ["BearingEnvelope", "bearing_path", "LINE_COLUMNS"]

#: columns of :meth:`BearingEnvelope.to_frame`
LINE_COLUMNS = ["bearing", "family", "defect", "match", "kind", "harmonic",
                "nominal_frequency_hz", "line_frequency_hz", "found", "frequency_hz",
                "amplitude", "confidence", "slip"]

_DEFECTS = ("bpfo", "bpfi", "bsf", "ftf")


def _family_of(name: str, carriers: dict) -> str:
    """``de.bpfo.2x`` -> ``de.bpfo``; a sideband -> its carrier's family."""
    name = carriers.get(name, name)
    head, _, tail = name.rpartition(".")
    return head if tail.endswith("x") and tail[:-1].isdigit() else name


@dataclass(eq=False)
class BearingEnvelope:
    """Envelope spectrum of one channel with the bearing defect lines looked for and found.

    Attributes
    ----------
    channel : str
    spectrum : cmtools.analysis.Spectrum
        The envelope amplitude spectrum identify searched (Hz; channel unit, or its square
        for a squared envelope, relative units when pre-whitened).
    band_hz : (float, float)
        Demodulation band, Hz.
    band_source : str
        ``"kurtogram"`` (maximum spectral kurtosis, bands at least ``min_band_hz`` wide) or
        ``"given"``.
    band_kurtosis : float
        Spectral kurtosis of the band's complex envelope.
    min_band_hz : float or None
        Narrowest band the kurtogram was allowed (carries the defect family), Hz.
    prewhitened, squared : bool
        Cepstral pre-whitening before demodulation; spectrum of the squared envelope.
    speed_rpm : float
        Reference-shaft speed of the lines (envelope peaks never move it), rpm.
    reporting_threshold : float
        Confidence from which a line counts as found.
    lines : pandas.DataFrame
        One row per defect line of every bearing (1x-3x of BPFO, BPFI, BSF, FTF) and per
        found sideband of a found family (one with an explained defect line, as in
        ``families``; identify may explain a sideband whose carrier stays tentative, which
        names no family here) (:data:`LINE_COLUMNS`): ``nominal_frequency_hz``
        (no slip), ``line_frequency_hz`` (at the family's fitted slip when it has one),
        ``found`` (identify explains a peak with it), the peak's ``frequency_hz``,
        ``amplitude`` and ``confidence``, and the family's ``slip`` (fraction, positive:
        below nominal).
    families : pandas.DataFrame
        Per defect family with an explained line (``Identification.bearing_families``):
        ``bearing, defect, family, harmonics, sidebands, frequency_hz, confidence, slip``.
    """

    channel: str
    spectrum: object
    band_hz: tuple
    band_source: str
    band_kurtosis: float
    min_band_hz: float | None
    prewhitened: bool
    squared: bool
    speed_rpm: float
    reporting_threshold: float
    lines: pd.DataFrame
    families: pd.DataFrame

    @classmethod
    def from_identification(cls, peaks: pd.DataFrame, lines: pd.DataFrame, families: pd.DataFrame,
                            es, *, channel: str, speed_rpm: float, reporting_threshold: float,
                            band_source: str, min_band_hz, nominal: pd.DataFrame):
        """Assemble from the envelope path of identify: its peaks table, the (slip-fitted)
        envelope lines, ``bearing_families``, the :class:`EnvelopeSpectrum` and the kinematic
        table without slip (``nominal``)."""
        nom = dict(zip(nominal["name"].astype(str), nominal["frequency_hz"].astype(float)))
        carriers = {str(n): str(c) for n, c, k in zip(lines["name"], lines.get("carrier", [None] * len(lines)),
                                                      lines["kind"]) if k == "sideband" and isinstance(c, str)}
        slips = dict(zip(families["family"], families["slip"])) if len(families) else {}
        ex = peaks[peaks["explained"].astype(bool)] if len(peaks) else peaks
        found = {str(r.match): r for r in ex.itertuples(index=False)
                 if r.kind in ("bearing", "sideband") and isinstance(r.match, str)}
        rows = []
        bl = lines[lines["kind"] == "bearing"]
        for r in bl.itertuples(index=False):
            name = str(r.name)
            fam = _family_of(name, carriers)
            p = found.pop(name, None)
            rows.append(_row(name, "bearing", int(r.harmonic), fam, nom.get(name, np.nan),
                             float(r.frequency_hz) if p is None else float(p.line_frequency_hz),
                             p, slips.get(fam)))
        for name, p in found.items():           # the found sidebands of found families
            if p.kind != "sideband" or name not in carriers or carriers[name] not in nom:
                continue
            fam = _family_of(name, carriers)
            if fam not in slips:     # a family is found by its defect line, not a sideband
                continue
            rows.append(_row(name, "sideband", p.harmonic, fam, nom.get(name, np.nan),
                             float(p.line_frequency_hz), p, slips.get(fam)))
        table = pd.DataFrame(rows, columns=LINE_COLUMNS)
        return cls(channel, es.spectrum, tuple(float(v) for v in es.band_hz), band_source,
                   float(es.band_kurtosis), None if min_band_hz is None else float(min_band_hz),
                   bool(es.spectrum.metadata.get("prewhitened", False)),
                   bool(es.spectrum.metadata.get("squared", False)), float(speed_rpm),
                   float(reporting_threshold), table, families.reset_index(drop=True))

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.spectrum.frequency_hz

    @property
    def amplitude(self) -> np.ndarray:
        return self.spectrum.values

    @property
    def found(self) -> pd.DataFrame:
        """The defect lines and sidebands found (explained peaks)."""
        return self.lines[self.lines["found"]].reset_index(drop=True)

    def summary(self) -> str:
        """One line: the band, how it was chosen, and each family found with its harmonics,
        sidebands and slip, e.g. ``band 2000-4000 Hz (kurtogram), found de.bpfo 1x, 2x,
        slip 1.5 %``."""
        lo, hi = self.band_hz
        found = []
        for r in self.families.itertuples(index=False):
            nsb = len(r.sidebands)
            found.append(f"{r.family} {', '.join(f'{int(h)}x' for h in r.harmonics)}"
                         + (f" + {nsb} sidebands" if nsb else "")
                         + f", slip {100 * float(r.slip):.2g} %")
        return (f"band {lo:.0f}-{hi:.0f} Hz ({self.band_source}"
                + (", pre-whitened" if self.prewhitened else "") + "), "
                + (f"found {'; '.join(found)}" if found else "no bearing line found"))

    def to_frame(self) -> pd.DataFrame:
        """The lines table (:attr:`lines`): every defect line looked for, found or not."""
        return self.lines.copy()

    def to_dict(self) -> dict:
        """Compact JSON-ready summary (no spectrum arrays): band, pre-whitening and per
        bearing its nominal defect frequencies and the families found with their slip and
        lines (frequency, amplitude, confidence)."""
        bearings = []
        for b in pd.unique(self.lines["bearing"]):
            g = self.lines[self.lines["bearing"] == b]
            first = g[(g["kind"] == "bearing") & (g["harmonic"] == 1)]
            fams = []
            for fam, h in g[g["found"]].groupby("family", sort=False):
                fams.append({"family": fam, "defect": fam.rpartition(".")[2],
                             "slip": h["slip"].iloc[0], "lines": [
                                 {"match": r.match, "kind": r.kind, "harmonic": r.harmonic,
                                  "frequency_hz": r.frequency_hz,
                                  "line_frequency_hz": r.line_frequency_hz,
                                  "amplitude": r.amplitude, "confidence": r.confidence}
                                 for r in h.itertuples(index=False)]})
            bearings.append({"bearing": b, "defect_frequencies_hz": {
                str(r.defect): float(r.nominal_frequency_hz) for r in first.itertuples(index=False)},
                "families": fams})
        return clean({"channel": self.channel, "band_hz": list(self.band_hz),
                      "band_source": self.band_source, "band_kurtosis": self.band_kurtosis,
                      "min_band_hz": self.min_band_hz, "prewhitened": self.prewhitened,
                      "squared": self.squared, "resolution_hz": float(self.spectrum.resolution_hz),
                      "speed_rpm": self.speed_rpm, "n_lines_found": int(self.lines["found"].sum()),
                      "bearings": bearings})

    def plot(self, ax=None, *, fmax_hz: float | None = None):
        """Envelope spectrum with every bearing's nominal defect 1x lines (dashed, one colour
        per defect family) and the lines found marked and labelled (triangles, the family's
        colour; legend: family, harmonics, fitted slip).

        Parameters
        ----------
        fmax_hz : float, optional
            Highest frequency shown, Hz (default: 3.5 x the highest nominal 1x defect line,
            within the spectrum).
        """
        ax = axes(ax)
        s = self.spectrum
        first = self.lines[(self.lines["kind"] == "bearing") & (self.lines["harmonic"] == 1)]
        top = float(s.frequency_hz[-1])
        if fmax_hz is None and len(first):
            fmax_hz = min(top, 3.5 * float(first["nominal_frequency_hz"].max()))
        fmax_hz = top if fmax_hz is None else float(fmax_hz)
        m = (s.frequency_hz > 0) & (s.frequency_hz <= fmax_hz)
        lo, hi = self.band_hz
        how = ("kurtogram" if self.band_source == "kurtogram" else "given") + \
            (", pre-whitened" if self.prewhitened else "")
        # at most 1500 points, 2 per pixel of the axes (the maximum of each run of bins:
        # every line keeps its height)
        f_plot, v_plot = _decimate_for_plot(s.frequency_hz[m], s.values[m], 1500)
        ax.plot(f_plot, v_plot, lw=0.6, color="0.35",
                label=f"{'squared ' if self.squared else ''}envelope spectrum, band "
                      f"{lo:.0f}-{hi:.0f} Hz ({how})")
        shown = first[first["nominal_frequency_hz"] <= fmax_hz]
        # one legend entry per defect line, or, with more lines than a legend column holds
        # (a gearbox with six bearings has 24), one per bearing: colour by bearing, line
        # style by defect
        grouped = len(shown) > LEGEND_ROWS
        if grouped:
            bearings = list(pd.unique(shown["bearing"]))
            colour = {fam: f"C{bearings.index(b) % 10}"
                      for fam, b in zip(first["family"], first["bearing"]) if b in bearings}
            by_bearing = {b: ", ".join(f"{g.defect} {g.nominal_frequency_hz:.4g}"
                                       for g in shown[shown["bearing"] == b].itertuples())
                          for b in bearings}
        else:
            colour = {fam: f"C{i % 10}" for i, fam in enumerate(pd.unique(first["family"]))}
        labelled = set()
        for r in shown.itertuples(index=False):
            if grouped:
                style = _DEFECT_STYLE.get(r.defect, "--")
                label = "_nolegend_" if r.bearing in labelled else \
                    f"{r.bearing}: {by_bearing[r.bearing]} Hz"
                labelled.add(r.bearing)
            else:
                style, label = "--", f"{r.family} {r.nominal_frequency_hz:.4g} Hz"
            ax.axvline(r.nominal_frequency_hz, ls=style, lw=0.7, color=colour[r.family],
                       alpha=0.8, label=label)
        found = self.found
        found = found[found["frequency_hz"] <= fmax_hz]
        for fam, g in found.groupby("family", sort=False):
            harm = ", ".join(f"{int(h)}x" for h in g.loc[g["kind"] == "bearing", "harmonic"])
            nsb = int((g["kind"] == "sideband").sum())
            slip = g["slip"].iloc[0]
            text = f"found {fam}: {harm}" + (f" + {nsb} sidebands" if nsb else "") + \
                (f", slip {100 * slip:.2g} %" if slip is not None and np.isfinite(slip) else "")
            c = colour.get(fam, "C3")
            ax.plot(g["frequency_hz"], g["amplitude"] * 1.15, "v", ms=5, color=c, label=text)
            for r in g.itertuples(index=False):
                tag = f"{int(r.harmonic)}x" if r.kind == "bearing" else r.match.replace(fam, "")
                ax.annotate(tag, (r.frequency_hz, r.amplitude * 1.15), xytext=(0, 4),
                            textcoords="offset points", ha="center", fontsize=6, color=c)
        ax.set_xlim(0, fmax_hz)
        shown = s.values[m]
        if shown.size:             # room above the strongest line for its marker and label
            ax.set_ylim(min(0.0, float(shown.min())), 1.4 * float(shown.max()))
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(unit_label("envelope amplitude (peak)", s.unit))
        key = ("nominal 1x lines: bpfo --, bpfi -., ftf :, bsf fine dots" if grouped
               else "dashed: nominal 1x defect lines")
        ax.set_title(f"{self.channel}: {int(self.lines['found'].sum())} bearing lines found "
                     f"(confidence >= {self.reporting_threshold:g}), {self.speed_rpm:.6g} rpm; "
                     f"{key}", fontsize=8, loc="left")
        ax.grid(True, lw=0.3, alpha=0.6)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=6.5, frameon=False)
        return ax


#: nominal defect lines :meth:`BearingEnvelope.plot` lists one by one in its legend (more:
#: one entry per bearing, the defect told by the line style)
LEGEND_ROWS = 12
_DEFECT_STYLE = {"bpfo": "--", "bpfi": "-.", "ftf": ":", "bsf": (0, (1, 1))}


def _row(name, kind, harmonic, fam, nominal_hz, line_hz, p, slip):
    bearing, _, defect = fam.rpartition(".")
    if p is None and slip is not None and np.isfinite(slip):
        line_hz = (1.0 - float(slip)) * float(nominal_hz)    # where the fitted family puts it
    return {"bearing": bearing, "family": fam, "defect": defect, "match": name, "kind": kind,
            "harmonic": None if harmonic is None or pd.isna(harmonic) else int(harmonic),
            "nominal_frequency_hz": float(nominal_hz), "line_frequency_hz": float(line_hz),
            "found": p is not None,
            "frequency_hz": np.nan if p is None else float(p.frequency_hz),
            "amplitude": np.nan if p is None else float(p.amplitude),
            "confidence": np.nan if p is None else float(p.confidence),
            "slip": np.nan if slip is None else float(slip)}


def bearing_path(record, drivetrain, *, channel: str, speed_rpm: float,
                 envelope_band_hz="kurtogram", **options) -> BearingEnvelope | None:
    """The bearing path on one channel: ``identify(method="envelope")`` at ``speed_rpm``
    (rpm; envelope peaks never move it) and its :class:`BearingEnvelope`, or None when the
    drivetrain has no bearing lines and no band is given (nothing to look for).
    ``options`` go to :func:`cmtools.analysis.identify` (``prewhiten``, ``min_snr``, ...)."""
    from cmtools.kinematics import frequency_table

    from .identify import identify

    if isinstance(envelope_band_hz, str):
        kinds = frequency_table(drivetrain, speed_rpm)["kind"]
        if not (kinds == "bearing").any():
            return None
    res = identify(record, drivetrain, channel=channel, speed_rpm=speed_rpm, method="envelope",
                   envelope_band_hz=envelope_band_hz, **options)
    return res.envelope
