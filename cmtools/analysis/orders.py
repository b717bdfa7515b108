"""Order tracking: resample a record to uniform shaft angle and take its order spectrum.

The shaft angle comes from one of

- a speed: constant rpm, one rpm value per sample, or a profile ``(time_s, speed_rpm)``
  (:class:`SpeedProfile`), integrated (trapezoid) to the angle;
- a tacho channel: threshold crossings (rising, interpolated between samples) at
  ``pulses_per_rev`` per revolution, angle interpolated monotonically (PCHIP) between pulses;
- the signal itself: a line of known order (e.g. a gear mesh) tracked in a spectrogram
  (:func:`speed_from_signal`).

On the uniform angle grid every line proportional to speed becomes one order line,
however the speed varied; orders are cycles per revolution of the reference shaft.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.interpolate

from cmtools.errors import field_error

from ._checks import as_fs, as_positive, as_signal
from ._plot import axes, unit_label
from .spectrum import Spectrum, amplitude_spectrum
from .timefreq import spectrogram

__all__ = ["SpeedProfile", "AngleSignal", "OrderSpectrum", "speed_from_tacho",
           "speed_from_signal", "resample_to_angle", "order_spectrum"]


@dataclass(eq=False)
class SpeedProfile:
    """Shaft speed over time.

    Attributes
    ----------
    time_s : ndarray
        Times, s (increasing).
    speed_rpm : ndarray
        Speed of the reference shaft at those times, rpm.
    source : str
        ``"given"``, ``"tacho"`` or ``"tracked"``.
    """

    time_s: np.ndarray
    speed_rpm: np.ndarray
    source: str = "given"

    def at(self, time_s) -> np.ndarray:
        """Speed at the given times (linear interpolation, ends held), rpm."""
        return np.interp(time_s, self.time_s, self.speed_rpm)

    def to_frame(self):
        """``pandas.DataFrame``: time_s, speed_rpm."""
        import pandas as pd

        return pd.DataFrame({"time_s": self.time_s, "speed_rpm": self.speed_rpm})

    def plot(self, ax=None):
        """Speed against time (rpm, s)."""
        ax = axes(ax)
        ax.plot(self.time_s, self.speed_rpm, label=f"speed ({self.source})")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("speed [rpm]")
        ax.legend(loc="best")
        return ax


@dataclass(eq=False)
class AngleSignal:
    """A record resampled to uniform shaft angle.

    Attributes
    ----------
    angle_rev : ndarray
        Shaft angle of each sample, revolutions (from the first usable sample).
    values : ndarray
        Resampled signal, unit of the record.
    samples_per_rev : int
        Angular sample rate, samples per revolution.
    time_s : ndarray
        Time of each angle sample, s.
    """

    angle_rev: np.ndarray
    values: np.ndarray
    samples_per_rev: int
    time_s: np.ndarray
    unit: str = ""

    @property
    def n_revolutions(self) -> float:
        return len(self.values) / self.samples_per_rev

    def to_frame(self):
        """``pandas.DataFrame``: angle_rev, time_s, value."""
        import pandas as pd

        return pd.DataFrame({"angle_rev": self.angle_rev, "time_s": self.time_s, "value": self.values})

    def plot(self, ax=None):
        """Signal against shaft angle (revolutions)."""
        ax = axes(ax)
        ax.plot(self.angle_rev, self.values, lw=0.6, label="angle-domain signal")
        ax.set_xlabel("shaft angle [rev]")
        ax.set_ylabel(unit_label("amplitude", self.unit))
        ax.legend(loc="upper right")
        return ax


@dataclass(eq=False)
class OrderSpectrum:
    """Amplitude spectrum over shaft orders.

    Attributes
    ----------
    spectrum : Spectrum
        Its ``frequency_hz`` axis holds **orders** (cycles per revolution) and its
        ``fs_hz`` the samples per revolution; use :func:`find_peaks` on it directly.
    angle_signal : AngleSignal
    speed : SpeedProfile
    """

    spectrum: Spectrum
    angle_signal: AngleSignal
    speed: SpeedProfile

    @property
    def order(self) -> np.ndarray:
        """Orders of the bins (cycles per revolution)."""
        return self.spectrum.frequency_hz

    @property
    def amplitude(self) -> np.ndarray:
        """Peak amplitude per bin, unit of the record."""
        return self.spectrum.values

    @property
    def resolution_orders(self) -> float:
        """Order resolution, 1 / revolutions analysed."""
        return self.spectrum.resolution_hz

    def to_frame(self):
        """``pandas.DataFrame``: order, amplitude."""
        import pandas as pd

        return pd.DataFrame({"order": self.order, "amplitude": self.amplitude})

    def plot(self, ax=None, *, max_order: float | None = None):
        """Order spectrum (amplitude against order)."""
        ax = axes(ax)
        m = slice(None) if max_order is None else self.order <= max_order
        ax.plot(self.order[m], self.amplitude[m], lw=0.8,
                label=f"order spectrum, {self.angle_signal.n_revolutions:.1f} rev, "
                      f"d(order) = {self.resolution_orders:.3g}")
        ax.set_xlabel("order [cycles/rev]")
        ax.set_ylabel(unit_label("amplitude (peak)", self.spectrum.unit))
        ax.legend(loc="upper right")
        return ax


def speed_from_tacho(pulses, fs, *, pulses_per_rev: int = 1, threshold: float | None = None) -> SpeedProfile:
    """Speed from a tacho (once- or n-per-revolution pulse) channel.

    Parameters
    ----------
    pulses : array_like
        Tacho samples (any unit).
    fs : float
        Sample rate, Hz.
    pulses_per_rev : int
        Pulses per revolution of the reference shaft.
    threshold : float, optional
        Crossing level; default midway between the 1st and 99th percentiles.

    Returns
    -------
    SpeedProfile
        ``source="tacho"``; times are pulse midpoints, the profile's ``metadata`` is the
        pulse times (attribute ``pulse_times_s``).
    """
    p = as_signal(pulses, "tacho")
    fs = as_fs(fs)
    ppr = int(pulses_per_rev)
    if ppr < 1:
        raise field_error("pulses_per_rev", "must be a positive integer", pulses_per_rev)
    if threshold is None:
        lo, hi = np.percentile(p, [1, 99])
        threshold = 0.5 * (lo + hi)
    above = p >= threshold
    idx = np.flatnonzero(~above[:-1] & above[1:])
    if len(idx) < 3:
        raise field_error("tacho", "must contain at least 3 pulses (rising crossings)", f"{len(idx)} found")
    frac = (threshold - p[idx]) / (p[idx + 1] - p[idx])
    t_pulse = (idx + frac) / fs
    dt = np.diff(t_pulse)
    prof = SpeedProfile(0.5 * (t_pulse[1:] + t_pulse[:-1]), 60.0 / (dt * ppr), "tacho")
    prof.pulse_times_s = t_pulse
    prof.pulses_per_rev = ppr
    return prof


def speed_from_signal(x, fs, *, order: float, speed_range_rpm: tuple[float, float],
                      nperseg: int | None = None, overlap: float = 0.75) -> SpeedProfile:
    """Estimate the shaft speed by tracking a line of known order in a spectrogram.

    Parameters
    ----------
    x : array_like
        Samples (any unit), e.g. gearbox vibration with a strong mesh line.
    fs : float
        Sample rate, Hz.
    order : float
        Order of the tracked line (e.g. the number of teeth of the mesh on the reference
        shaft), cycles per revolution.
    speed_range_rpm : (float, float)
        Range of possible speeds, rpm: the line is searched in
        ``order * speed_range_rpm / 60`` Hz.
    nperseg : int, optional
        Spectrogram frame length, samples (default about 0.5 s, a power of two).
    overlap : float
        Frame overlap fraction.

    Returns
    -------
    SpeedProfile
        ``source="tracked"``, one point per frame (frame centre times).
    """
    x = as_signal(x)
    fs = as_fs(fs)
    order = as_positive(order, "order")
    try:
        lo_rpm, hi_rpm = (float(v) for v in speed_range_rpm)
    except (TypeError, ValueError):
        raise field_error("speed_range_rpm", "must be a pair (low_rpm, high_rpm)", speed_range_rpm) from None
    if not 0 < lo_rpm < hi_rpm:
        raise field_error("speed_range_rpm", "must satisfy 0 < low < high", speed_range_rpm)
    if nperseg is None:
        nperseg = int(min(len(x) // 4, 1 << int(np.round(np.log2(fs / 2)))))
    sg = spectrogram(x, fs, nperseg=nperseg, overlap=overlap, window="hann", nfft=4 * nperseg)
    f = sg.frequency_hz
    band = (f >= order * lo_rpm / 60) & (f <= order * hi_rpm / 60)
    if np.count_nonzero(band) < 3:
        raise field_error("speed_range_rpm", f"gives a search band narrower than 3 bins "
                          f"({sg.frequency_hz[1]:.3g} Hz each)", speed_range_rpm)
    ib = np.flatnonzero(band)
    a = np.log(np.maximum(sg.amplitude[:, ib], 1e-300))
    k = np.clip(np.argmax(a, axis=1), 1, len(ib) - 2)
    rows = np.arange(a.shape[0])
    y0, y1, y2 = a[rows, k - 1], a[rows, k], a[rows, k + 1]
    den = y0 - 2 * y1 + y2
    delta = np.where(den < 0, 0.5 * (y0 - y2) / np.where(den < 0, den, -1), 0.0)
    f_line = f[ib[k]] + delta * (f[1] - f[0])
    if len(f_line) >= 3:  # remove isolated outliers
        padded = np.r_[f_line[0], f_line, f_line[-1]]
        f_line = np.median(np.stack([padded[:-2], padded[1:-1], padded[2:]]), axis=0)
    return SpeedProfile(sg.time_s, f_line / order * 60.0, "tracked")


def _angle_of_time(n: int, fs: float, speed, tacho, pulses_per_rev):
    """Angle in revolutions at every sample time, and the usable sample range."""
    t = np.arange(n) / fs
    if tacho is not None:
        prof = speed_from_tacho(tacho, fs, pulses_per_rev=pulses_per_rev)
        tp = prof.pulse_times_s
        theta_p = np.arange(len(tp)) / prof.pulses_per_rev
        interp = scipy.interpolate.PchipInterpolator(tp, theta_p, extrapolate=False)
        i0, i1 = int(np.ceil(tp[0] * fs)), int(np.floor(tp[-1] * fs)) + 1
        theta = np.full(n, np.nan)
        theta[i0:i1] = interp(t[i0:i1])
        return theta, (i0, i1), prof
    if isinstance(speed, SpeedProfile):
        prof = speed
    elif np.ndim(speed) == 0:
        v = as_positive(speed, "speed_rpm")
        prof = SpeedProfile(np.array([0.0, (n - 1) / fs]), np.array([v, v]))
    elif isinstance(speed, tuple) and len(speed) == 2:
        prof = SpeedProfile(np.asarray(speed[0], float), np.asarray(speed[1], float))
    else:
        s = np.asarray(speed, float)
        if s.shape != (n,):
            raise field_error("speed_rpm", f"must be a scalar, one value per sample ({n}), "
                              "a (time_s, speed_rpm) pair or a SpeedProfile", f"shape {s.shape}")
        prof = SpeedProfile(t, s)
    if np.any(~np.isfinite(prof.speed_rpm)) or np.any(prof.speed_rpm <= 0):
        raise field_error("speed_rpm", "must be positive and finite everywhere", "a non-positive value")
    rate = prof.at(t) / 60.0
    theta = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) / fs)])
    return theta, (0, n), prof


def resample_to_angle(x, fs, *, speed_rpm=None, tacho=None, pulses_per_rev: int = 1,
                      samples_per_rev: int | None = None, unit: str = "") -> tuple[AngleSignal, SpeedProfile]:
    """Resample a record to uniform shaft angle (cubic interpolation in time).

    Parameters
    ----------
    x : array_like
        Samples in ``unit``.
    fs : float
        Sample rate, Hz.
    speed_rpm : float, array_like, (time_s, speed_rpm) or SpeedProfile
        Speed of the reference shaft, rpm (exactly one of ``speed_rpm`` and ``tacho``).
    tacho : array_like
        Tacho pulse channel sampled with ``x``.
    pulses_per_rev : int
        Tacho pulses per revolution.
    samples_per_rev : int, optional
        Angular sample rate; default keeps the time-domain rate at the lowest speed
        (no order content of the record is lost), rounded up to an even number.

    Returns
    -------
    (AngleSignal, SpeedProfile)
    """
    x = as_signal(x)
    fs = as_fs(fs)
    if (speed_rpm is None) == (tacho is None):
        raise field_error("speed_rpm", "give exactly one of speed_rpm and tacho", "both or neither")
    if tacho is not None and np.shape(tacho) != x.shape:
        raise field_error("tacho", f"must have the record's length {len(x)}", f"{np.shape(tacho)}")
    n = len(x)
    theta, (i0, i1), prof = _angle_of_time(n, fs, speed_rpm, tacho, pulses_per_rev)
    th = theta[i0:i1]
    if np.any(np.diff(th) <= 0):
        raise field_error("speed_rpm", "must give a strictly increasing shaft angle", "a stop or reversal")
    if samples_per_rev is None:
        # revolutions per sample at the lowest speed -> samples per revolution there
        samples_per_rev = int(2 * np.ceil(0.5 / np.min(np.diff(th))))
    samples_per_rev = int(samples_per_rev)
    if samples_per_rev < 4:
        raise field_error("samples_per_rev", "must be at least 4", samples_per_rev)
    n_rev = th[-1] - th[0]
    m = int(np.floor(n_rev * samples_per_rev)) + 1
    if m < 16:
        raise field_error("x", "must cover at least 16 angle samples (record too short for this speed)",
                          f"{n_rev:.3g} revolutions")
    angle = th[0] + np.arange(m) / samples_per_rev
    t_u = np.interp(angle, th, np.arange(i0, i1) / fs)
    spline = scipy.interpolate.CubicSpline(np.arange(i0, i1) / fs, x[i0:i1])
    values = spline(t_u)
    return AngleSignal(angle - th[0], values, samples_per_rev, t_u, unit), prof


def order_spectrum(x, fs, *, speed_rpm=None, tacho=None, pulses_per_rev: int = 1,
                   track: dict | None = None, samples_per_rev: int | None = None,
                   window: str = "flattop", max_order: float | None = None,
                   unit: str = "", quantity: str = "") -> OrderSpectrum:
    """Order spectrum of a record with varying speed.

    Parameters
    ----------
    x : array_like
        Samples in ``unit``.
    fs : float
        Sample rate, Hz.
    speed_rpm : float, array_like, (time_s, speed_rpm) or SpeedProfile, optional
        Speed of the reference shaft, rpm.
    tacho : array_like, optional
        Tacho channel (with ``pulses_per_rev``).
    track : dict, optional
        Estimate the speed from ``x`` itself: keyword arguments of
        :func:`speed_from_signal` (``order``, ``speed_range_rpm``, ...).
    samples_per_rev : int, optional
        Angular sample rate (see :func:`resample_to_angle`).
    window : str
        Window of the angle-domain spectrum (flat-top: amplitudes read directly).
    max_order : float, optional
        Keep orders up to this.

    Returns
    -------
    OrderSpectrum
        Exactly one of ``speed_rpm``, ``tacho``, ``track`` must be given.
    """
    given = sum(v is not None for v in (speed_rpm, tacho, track))
    if given != 1:
        raise field_error("speed_rpm", "give exactly one of speed_rpm, tacho and track", f"{given} given")
    if track is not None:
        speed_rpm = speed_from_signal(x, fs, **track)
    ang, prof = resample_to_angle(x, fs, speed_rpm=speed_rpm, tacho=tacho, pulses_per_rev=pulses_per_rev,
                                  samples_per_rev=samples_per_rev, unit=unit)
    spec = amplitude_spectrum(ang.values, ang.samples_per_rev, window=window, unit=unit, quantity=quantity)
    spec.metadata["axis"] = "order"
    if max_order is not None:
        keep = spec.frequency_hz <= max_order
        spec.frequency_hz, spec.values = spec.frequency_hz[keep], spec.values[keep]
    return OrderSpectrum(spec, ang, prof)
