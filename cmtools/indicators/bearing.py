"""Bearing indicators from the squared-envelope spectrum (SES).

The demodulation band is given or chosen by the fast kurtogram (Antoni 2007); the squared
envelope ``|c|^2`` of the band is the one :func:`cmtools.analysis.envelope_spectrum` computes
(the identification layer's envelope, one FFT of the record). The SES is the amplitude
spectrum of ``|c|^2`` (Hann window) divided by its mean ``mean(|c|^2)``: dimensionless, so
records of different gain and band power compare (Randall & Antoni 2011, Borghesani et al.
2013).

For every bearing and defect (BPFO, BPFI, BSF, FTF) the slip is fitted: the defect frequency
is scaled by ``s`` in ``1 +- slip_max`` to maximise the sum of the SES over its harmonics
``1 .. n_harmonics`` (rolling elements slip 1-2 %; the defect frequencies stay proportional
to each other). Per defect the indicator rows are

- ``envelope.<defect>``: sum over the harmonics of the SES line amplitude (the largest bin
  within one bin of ``h s f``) in excess of its local SES floor (the median of ``+- 10 %`` of
  the defect frequency around it), dimensionless: impacts that raise the whole SES (other
  defects, jitter) do not raise another defect's value;
- ``envelope.<defect>.snr_db``: ``20 log10`` of the sum of the line amplitudes over the sum
  of their local floors;
- ``envelope.<defect>.sidebands``: for BPFI the sum of the ``+- 1 x`` shaft sidebands of each
  harmonic, for BSF the ``+- FTF`` sidebands (inner-race and rolling-element modulation).

Per channel: ``envelope.band_kurtosis`` (spectral kurtosis of the band, 0 for Gaussian noise)
and ``envelope.rms`` (RMS of the envelope ``|c|``, unit of the record).

References
----------
J. Antoni, "Fast computation of the kurtogram for the detection of transient faults", MSSP 21
(2007) 108-124.
R. B. Randall, J. Antoni, "Rolling element bearing diagnostics - a tutorial", MSSP 25 (2011)
485-520.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cmtools.analysis import amplitude_spectrum
from cmtools.analysis._checks import as_fs
from cmtools.analysis._plot import envelope_plot
from cmtools.analysis.envelope import _squared_envelope
from cmtools.errors import field_error

__all__ = ["DEFECTS", "SquaredEnvelopeSpectrum", "squared_envelope_spectrum", "BearingIndicators",
           "bearing_indicators", "bearing_frequencies"]

#: the defect lines of a bearing, in the order rows list them
DEFECTS = ("bpfo", "bpfi", "bsf", "ftf")


@dataclass(eq=False)
class SquaredEnvelopeSpectrum:
    """Normalised squared-envelope spectrum.

    Attributes
    ----------
    frequency_hz : ndarray
        Hz.
    values : ndarray
        SES amplitude (peak) over ``mean(|c|^2)``, dimensionless.
    band_hz : (float, float)
        Demodulation band, Hz.
    band_kurtosis : float
        Spectral kurtosis ``E|c|^4 / (E|c|^2)^2 - 2`` of the band.
    envelope_rms : float
        RMS of ``|c|``, unit of the record.
    resolution_hz : float
    """

    frequency_hz: np.ndarray
    values: np.ndarray
    band_hz: tuple
    band_kurtosis: float
    envelope_rms: float
    resolution_hz: float

    def to_frame(self):
        """``pandas.DataFrame``: frequency_hz, ses."""
        import pandas as pd

        return pd.DataFrame({"frequency_hz": self.frequency_hz, "ses": self.values})

    def plot(self, ax=None, *, fmax_hz: float = 500.0, markers: dict | None = None):
        """SES up to ``fmax_hz`` with vertical ``markers`` ``{label: frequency_hz}``."""
        return envelope_plot(ax, self.frequency_hz, self.values, self.band_hz,
                             label="squared envelope", fmax_hz=fmax_hz, markers=markers,
                             ylabel="SES / mean squared envelope [-]")


def squared_envelope_spectrum(x, fs, *, band_hz="kurtogram", fmax_hz: float = 1000.0,
                              kurtogram_options: dict | None = None) -> SquaredEnvelopeSpectrum:
    """Normalised squared-envelope spectrum of a record.

    A thin wrapper over the identification layer's envelope: the squared envelope ``|c|^2``
    of :func:`cmtools.analysis.envelope_spectrum` (same band choice, kurtogram and
    demodulation), its Hann-windowed :func:`cmtools.analysis.amplitude_spectrum` divided by
    the mean squared envelope ``mean(|c|^2)`` so that it is dimensionless. It equals
    ``envelope_spectrum(x, fs, ..., squared=True, window="hann")`` over ``mean(|c|^2)`` but
    for the frequency grid: ``1 / duration`` here (the FFT unpadded), which the line and
    slip readings of :func:`bearing_indicators` are tuned on.

    Parameters
    ----------
    x : array_like
        Samples (typically acceleration).
    fs : float
        Sample rate, Hz.
    band_hz : (float, float) or "kurtogram"
        Demodulation band, Hz, or the fast kurtogram's best band.
    fmax_hz : float
        Highest SES frequency needed, Hz (the envelope's rate covers twice it; the spectrum
        ends there).

    Returns
    -------
    SquaredEnvelopeSpectrum
    """
    p, fs_env, band, kurt, _ = _squared_envelope(x, fs, band_hz, float(fmax_hz),
                                                 kurtogram_options)
    mean_p = float(np.mean(p))
    if not mean_p > 0:
        raise field_error("band_hz", "must hold signal power", band)
    # the SES on the envelope's own grid (1 / duration, no padding), as the indicators read it
    s = amplitude_spectrum(p, fs_env, window="hann", nfft=len(p))
    return SquaredEnvelopeSpectrum(s.frequency_hz, s.values / mean_p, tuple(band), kurt,
                                   float(np.sqrt(mean_p)), s.resolution_hz)


def _line(ses: SquaredEnvelopeSpectrum, f_hz: float) -> float:
    """Largest SES bin within one bin of ``f_hz`` (0 beyond the spectrum)."""
    df = ses.frequency_hz[1]
    k = int(round(f_hz / df))
    if k < 1 or k + 1 >= len(ses.values):
        return 0.0
    return float(np.max(ses.values[k - 1:k + 2]))


def _floor(ses, f_hz, half_width_hz):
    df = ses.frequency_hz[1]
    lo, hi = int(max(1, (f_hz - half_width_hz) / df)), int((f_hz + half_width_hz) / df) + 1
    seg = ses.values[lo:min(hi, len(ses.values))]
    return float(np.median(seg)) if len(seg) else float("nan")


def _fit_slip(ses, f0, n_harmonics, slip_max):
    df = ses.frequency_hz[1]
    top = n_harmonics * f0
    n = max(3, int(np.ceil(2 * slip_max * top / (0.5 * df))) + 1)
    scales = np.linspace(1 - slip_max, 1 + slip_max, n)
    f = ses.frequency_hz
    score = np.zeros(n)
    for h in range(1, n_harmonics + 1):
        score += np.interp(h * f0 * scales, f, ses.values, right=0.0)
    return float(scales[int(np.argmax(score))])


@dataclass(eq=False)
class BearingIndicators:
    """Envelope indicators of one channel for the bearings of a drivetrain.

    Attributes
    ----------
    rows : list of dict
        ``indicator, source (bearing), value, unit, band_hz``, and for defect lines
        ``frequency_hz`` (fitted fundamental), ``slip`` (fitted scale - 1), ``snr_db``.
    ses : SquaredEnvelopeSpectrum
    """

    rows: list
    ses: SquaredEnvelopeSpectrum

    def value(self, indicator: str, source: str | None = None) -> float:
        for r in self.rows:
            if r["indicator"] == indicator and (source is None or r["source"] == source):
                return r["value"]
        raise field_error("indicator", "must be a computed indicator", indicator)

    def leading_defect(self, source: str | None = None) -> str:
        """The defect (``bpfo``, ...) with the highest ``snr_db`` (of ``source``, or over every
        bearing as ``<bearing>.<defect>``)."""
        best, name = -np.inf, None
        for r in self.rows:
            if r["indicator"].endswith(".snr_db") and (source is None or r["source"] == source):
                if r["value"] > best:
                    d = r["indicator"].split(".")[1]
                    best, name = r["value"], d if source is not None else f"{r['source']}.{d}"
        return name

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame(self.rows)

    def plot(self, ax=None, *, fmax_hz: float | None = None):
        """SES with the fitted defect lines of every bearing marked."""
        marks = {f"{r['source']}.{r['indicator'].split('.')[1]}": r["frequency_hz"]
                 for r in self.rows if "frequency_hz" in r and r["indicator"].count(".") == 1}
        top = fmax_hz or 1.2 * max(list(marks.values()) or [500.0]) * 3
        return self.ses.plot(ax, fmax_hz=top, markers=marks)


def bearing_frequencies(drivetrain, speed_rpm: float) -> dict:
    """``{bearing key: {"bpfo", "bpfi", "bsf", "ftf", "shaft"}}`` in Hz at ``speed_rpm`` of the
    reference shaft (from :func:`cmtools.kinematics.frequency_table`; ``shaft`` is the speed
    of the rotating race relative to the other, ``(bpfo + bpfi) / Z``)."""
    from cmtools.kinematics import frequency_table

    t = frequency_table(drivetrain, float(speed_rpm), kinds=["bearing"], sidebands=0)
    f = dict(zip(t["name"], t["frequency_hz"]))
    out = {}
    for b in drivetrain.bearings:
        d = {k: float(f[f"{b.key}.{k}"]) for k in DEFECTS}
        d["shaft"] = (d["bpfo"] + d["bpfi"]) / b.rolling_elements
        out[b.key] = d
    return out


def bearing_indicators(x, fs, bearings: dict, *, band_hz="kurtogram", n_harmonics: int = 3,
                       slip_max: float = 0.02, kurtogram_options: dict | None = None,
                       ses: SquaredEnvelopeSpectrum | None = None, unit: str = "") -> BearingIndicators:
    """Squared-envelope indicators of every bearing defect.

    Parameters
    ----------
    x : array_like
        Samples (typically acceleration).
    fs : float
        Sample rate, Hz.
    bearings : dict
        ``{name: {"bpfo": Hz, "bpfi": Hz, "bsf": Hz, "ftf": Hz, "shaft": Hz}}`` (any subset of
        the defects; ``shaft`` for the BPFI sidebands), e.g. from :func:`bearing_frequencies`.
    band_hz : (float, float) or "kurtogram"
        Demodulation band, Hz; the kurtogram's candidates are at least ``n_harmonics`` x the
        highest defect frequency wide (at most ``fs / 8``) unless ``kurtogram_options`` says
        otherwise.
    n_harmonics : int
        Harmonics summed per defect.
    slip_max : float
        Largest relative slip fitted (0 for none).
    ses : SquaredEnvelopeSpectrum, optional
        A spectrum already computed for ``x`` (then ``band_hz`` is ignored).
    unit : str
        Unit of ``x`` (for the ``envelope.rms`` row).

    Returns
    -------
    BearingIndicators
    """
    if not isinstance(bearings, dict) or not bearings:
        raise field_error("bearings", "must be a non-empty dict name -> defect frequencies", bearings)
    if isinstance(n_harmonics, bool) or int(n_harmonics) < 1:
        raise field_error("n_harmonics", "must be a positive integer", n_harmonics)
    slip_max = float(slip_max)
    if not 0 <= slip_max < 0.2:
        raise field_error("slip_max", "must be between 0 and 0.2", slip_max)
    top = 0.0
    for name, d in bearings.items():
        for k, v in d.items():
            if k not in DEFECTS + ("shaft",):
                raise field_error(f"bearings[{name!r}]", f"must have keys among {DEFECTS + ('shaft',)}", k)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise field_error(f"bearings[{name!r}][{k!r}]", "must be a frequency > 0 (Hz)", v)
            top = max(top, float(v))
    if ses is None:
        # a kurtogram band narrower than the highest harmonic cannot show it in its envelope
        opts = {"min_band_width_hz": min(n_harmonics * top, as_fs(fs) / 8), **(kurtogram_options or {})}
        ses = squared_envelope_spectrum(x, fs, band_hz=band_hz,
                                        fmax_hz=1.2 * (n_harmonics + 1) * top,
                                        kurtogram_options=opts)
    band = [float(ses.band_hz[0]), float(ses.band_hz[1])]
    rows = [{"indicator": "envelope.band_kurtosis", "source": "band", "value": ses.band_kurtosis,
             "unit": "1", "band_hz": band},
            {"indicator": "envelope.rms", "source": "band", "value": ses.envelope_rms,
             "unit": unit, "band_hz": band}]
    for name, d in bearings.items():
        for defect in DEFECTS:
            if defect not in d:
                continue
            f0 = float(d[defect])
            s = _fit_slip(ses, f0, n_harmonics, slip_max) if slip_max > 0 else 1.0
            lines = [_line(ses, h * s * f0) for h in range(1, n_harmonics + 1)]
            floors = [_floor(ses, h * s * f0, 0.1 * f0) for h in range(1, n_harmonics + 1)]
            total = float(np.sum(np.maximum(np.subtract(lines, floors), 0.0)))
            snr = (20 * np.log10(np.sum(lines) / np.sum(floors))
                   if np.sum(floors) > 0 and np.sum(lines) > 0 else 0.0)
            common = {"source": name, "band_hz": band, "frequency_hz": s * f0, "slip": s - 1.0}
            rows.append({"indicator": f"envelope.{defect}", "value": total, "unit": "1", **common})
            rows.append({"indicator": f"envelope.{defect}.snr_db", "value": float(snr),
                         "unit": "dB", **common})
            mod = d.get("shaft") if defect == "bpfi" else (s * d["ftf"] if defect == "bsf" and "ftf" in d
                                                          else None)
            if mod:
                sb = sum(_line(ses, h * s * f0 + sign * mod) for h in range(1, n_harmonics + 1)
                         for sign in (-1, 1))
                rows.append({"indicator": f"envelope.{defect}.sidebands", "value": float(sb),
                             "unit": "1", **common})
    return BearingIndicators(rows, ses)
