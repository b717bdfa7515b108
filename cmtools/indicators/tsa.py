"""Time-synchronous averaging (TSA) of one shaft, and its regular, residual and difference
signals.

The record is resampled to uniform angle of the monitored shaft (from a constant or varying
speed, a tacho channel, or a line tracked in the signal itself; see
:mod:`cmtools.analysis.orders`), cut into ``N`` whole revolutions and averaged sample by
sample. Every component locked to the shaft's angle survives; white noise not synchronous
with it drops by ``sqrt(N)`` in RMS; the spectrum of the average has one bin per shaft order
(per ``1/revolutions_per_average`` order).

The derived signals follow the semantics of MATLAB's Predictive Maintenance Toolbox
(``tsaregular``, ``tsaresidual``, ``tsadifference``) and of Zakrajsek (1993):

- **regular**: only the orders of ``orders`` and their harmonics ``1 .. n_harmonics`` (MATLAB
  ``orderList`` / ``NumHarmonics``); by default the mesh orders (tooth counts of the gears on
  the shaft) with every harmonic below the average's Nyquist order, plus the shaft orders
  ``1 .. shaft_harmonics`` (default 3: "the shaft frequency and its harmonics" of Zakrajsek;
  all shaft harmonics would be every bin);
- **residual**: TSA minus regular (the shaft and mesh harmonics removed);
- **difference**: residual minus the sidebands ``+-1 .. +-n_sidebands`` shaft orders around
  every mesh harmonic (what FM4, M6A and M8A read).

References
----------
J. J. Zakrajsek, D. P. Townsend, H. J. Decker, "An analysis of gear fault detection methods
as applied to pitting fatigue failure data", NASA TM-105950 (1993).
P. D. McFadden, "A revised model for the extraction of periodic waveforms by time domain
averaging", MSSP 1 (1987) 83-95.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft

from cmtools.analysis._checks import as_fs, as_signal
from cmtools.analysis._plot import axes, unit_label
from cmtools.errors import field_error

from ._angle import default_samples_per_rev, resample, shaft_angle

__all__ = ["SynchronousAverage", "time_synchronous_average", "regular_signal", "residual_signal",
           "difference_signal", "order_amplitudes"]


@dataclass(eq=False)
class SynchronousAverage:
    """The time-synchronous average of one shaft.

    Attributes
    ----------
    values : ndarray
        Averaged signal over ``revolutions_per_average`` revolutions, unit of the record.
    samples_per_rev : int
        Angular sample rate, samples per revolution.
    n_averages : int
        Number of segments averaged (``N``).
    revolutions_per_average : int
        Revolutions per averaged segment (MATLAB ``NumRotations``).
    shaft_speed_hz : float
        Mean speed of the monitored shaft over the averaged revolutions, Hz.
    angle_rms : float
        RMS of the angle-resampled signal that was averaged (mean removed), unit of the
        record: the noise reduction is ``rms(values - mean) / angle_rms``.
    shaft : str
        Name of the monitored shaft (free text).
    unit : str
    """

    values: np.ndarray
    samples_per_rev: int
    n_averages: int
    revolutions_per_average: int
    shaft_speed_hz: float
    angle_rms: float
    shaft: str = ""
    unit: str = ""

    @property
    def angle_rev(self) -> np.ndarray:
        """Shaft angle of each sample, revolutions."""
        return np.arange(len(self.values)) / self.samples_per_rev

    def order_spectrum(self) -> tuple[np.ndarray, np.ndarray]:
        """``(order, amplitude)``: peak amplitude of every order of the average (exact bins,
        no window: the average is periodic), unit of the record."""
        return order_amplitudes(self)

    def to_frame(self):
        """``pandas.DataFrame``: angle_rev, value."""
        import pandas as pd

        return pd.DataFrame({"angle_rev": self.angle_rev, "value": self.values})

    def plot(self, ax=None):
        """The average against shaft angle (revolutions)."""
        ax = axes(ax)
        ax.plot(self.angle_rev, self.values, lw=0.7,
                label=f"TSA {self.shaft}, {self.n_averages} averages")
        ax.set_xlabel("shaft angle [rev]")
        ax.set_ylabel(unit_label("amplitude", self.unit))
        ax.legend(loc="upper right")
        return ax


def time_synchronous_average(x, fs, *, speed_rpm=None, tacho=None, pulses_per_rev: int = 1,
                             track: dict | None = None, shaft_ratio: float = 1.0,
                             n_revolutions: int | None = None,
                             revolutions_per_average: int = 1,
                             samples_per_rev: int | None = None, shaft: str = "",
                             unit: str = "") -> SynchronousAverage:
    """Time-synchronous average of the shaft turning at ``shaft_ratio`` x the reference speed.

    Parameters
    ----------
    x : array_like
        Samples in ``unit`` (typically acceleration).
    fs : float
        Sample rate, Hz.
    speed_rpm : float, array_like, (time_s, speed_rpm) or SpeedProfile, optional
        Speed of the reference shaft, rpm.
    tacho : array_like, optional
        Tacho channel sampled with ``x`` (``pulses_per_rev`` per reference revolution).
    track : dict, optional
        Estimate the reference speed from ``x`` itself: keyword arguments of
        :func:`cmtools.analysis.speed_from_signal`. Exactly one of the three is given.
    shaft_ratio : float
        Speed of the monitored shaft / speed of the reference shaft (> 0).
    n_revolutions : int, optional
        Revolutions to average (default every whole revolution of the record).
    revolutions_per_average : int
        Revolutions per averaged segment (1: the average covers one revolution).
    samples_per_rev : int, optional
        Angular sample rate; default the power of two at or above the time-domain samples
        per revolution at the lowest speed.
    shaft : str
        Name of the monitored shaft (carried to the result and its indicator rows).
    unit : str
        Unit of ``x``.

    Returns
    -------
    SynchronousAverage
    """
    x = as_signal(x)
    fs = as_fs(fs)
    try:
        ratio = float(shaft_ratio)
    except (TypeError, ValueError):
        raise field_error("shaft_ratio", "must be a number > 0", shaft_ratio) from None
    if not np.isfinite(ratio) or ratio <= 0:
        raise field_error("shaft_ratio", "must be a number > 0", shaft_ratio)
    k = int(revolutions_per_average)
    if k < 1:
        raise field_error("revolutions_per_average", "must be a positive integer",
                          revolutions_per_average)
    theta, (i0, i1), _ = shaft_angle(x, fs, speed_rpm=speed_rpm, tacho=tacho,
                                     pulses_per_rev=pulses_per_rev, track=track, ratio=ratio)
    spr = default_samples_per_rev(theta) if samples_per_rev is None else int(samples_per_rev)
    if spr < 8:
        raise field_error("samples_per_rev", "must be at least 8", samples_per_rev)
    available = int(np.floor(theta[-1] + 1e-9)) // k
    n_avg = available if n_revolutions is None else int(n_revolutions) // k
    if n_revolutions is not None and (int(n_revolutions) < k or n_avg > available):
        raise field_error("n_revolutions", f"must be between {k} and {available * k} "
                          f"(the record's whole revolutions)", n_revolutions)
    if n_avg < 1:
        raise field_error("x", f"must cover at least {k} revolution(s) of the shaft",
                          f"{theta[-1]:.3g} revolutions")
    m = spr * k
    values, t = resample(x, fs, theta, i0, spr, n_avg * m)
    seg = values.reshape(n_avg, m)
    avg = seg.mean(axis=0)
    speed_hz = ((n_avg * m - 1) / spr) / (t[-1] - t[0])
    angle_rms = float(np.std(values))
    return SynchronousAverage(avg, spr, n_avg, k, float(speed_hz), angle_rms, shaft, unit)


def _spectrum(tsa: SynchronousAverage):
    v = np.asarray(tsa.values, dtype=np.float64)
    return scipy.fft.rfft(v), len(v)


def order_amplitudes(tsa: SynchronousAverage) -> tuple[np.ndarray, np.ndarray]:
    """Orders (cycles per revolution) and peak amplitudes of the average's bins."""
    spec, m = _spectrum(tsa)
    amp = 2.0 * np.abs(spec) / m
    amp[0] /= 2.0
    if m % 2 == 0:
        amp[-1] /= 2.0
    return np.arange(len(spec)) / tsa.revolutions_per_average, amp


def _orders(tsa, mesh_orders, orders, n_harmonics, shaft_harmonics):
    """``[(order, harmonics or None)]`` to keep."""
    if orders is not None:
        base = [(o, n_harmonics) for o in np.atleast_1d(orders)]
    else:
        base = [(o, n_harmonics) for o in np.atleast_1d(mesh_orders)]
        if isinstance(shaft_harmonics, bool) or int(shaft_harmonics) < 0:
            raise field_error("shaft_harmonics", "must be a non-negative integer", shaft_harmonics)
        if int(shaft_harmonics) > 0:
            base.append((1.0, int(shaft_harmonics)))
    out = []
    for o, h in base:
        o = float(o)
        if not np.isfinite(o) or o <= 0:
            raise field_error("orders", "must be positive numbers (cycles per revolution)", o)
        out.append((o, h))
    return out


def _bins(tsa, base_orders, n_sidebands, sidebands_of):
    """Bin indices of every ``(order, harmonics)`` of ``base_orders`` (and their shaft-order
    sidebands when ``sidebands_of`` lists the carriers that get them)."""
    k = tsa.revolutions_per_average
    nbin = len(tsa.values) // 2 + 1
    top = (nbin - 1) / k
    keep = set()
    for o, n_harmonics in base_orders:
        hmax = int(np.floor(top / o + 1e-9)) if n_harmonics is None else int(n_harmonics)
        for h in range(1, hmax + 1):
            b = int(round(h * o * k))
            if b < nbin:
                keep.add(b)
            if o in sidebands_of:
                for s in range(1, n_sidebands + 1):
                    for sign in (-1, 1):
                        bs = b + sign * s * k
                        if 0 < bs < nbin:
                            keep.add(bs)
    return np.array(sorted(keep), dtype=np.int64)


def _keep(tsa, bins):
    spec, m = _spectrum(tsa)
    out = np.zeros_like(spec)
    out[bins] = spec[bins]
    return scipy.fft.irfft(out, m)


def _check_harmonics(n_harmonics, n_sidebands):
    if n_harmonics is not None and (isinstance(n_harmonics, bool) or int(n_harmonics) < 1):
        raise field_error("n_harmonics", "must be a positive integer or None (all)", n_harmonics)
    if isinstance(n_sidebands, bool) or int(n_sidebands) < 0:
        raise field_error("n_sidebands", "must be a non-negative integer", n_sidebands)


def regular_signal(tsa: SynchronousAverage, mesh_orders=(), *, orders=None,
                   n_harmonics: int | None = None, shaft_harmonics: int = 3) -> np.ndarray:
    """Regular signal: the average's components at ``orders`` and their harmonics only.

    Parameters
    ----------
    tsa : SynchronousAverage
    mesh_orders : sequence of float
        Mesh orders on this shaft (tooth counts of its gears), cycles per revolution.
    orders : sequence of float, optional
        Orders to keep with their harmonics (MATLAB ``orderList``); default
        ``[1] + mesh_orders`` (shaft order and meshes).
    n_harmonics : int, optional
        Harmonics ``1 .. n_harmonics`` of each order; default every harmonic below the
        average's Nyquist order.
    shaft_harmonics : int
        With ``orders`` not given: shaft orders ``1 .. shaft_harmonics`` are kept too.

    Returns
    -------
    ndarray
        Same length and unit as ``tsa.values``.
    """
    _check_harmonics(n_harmonics, 0)
    base = _orders(tsa, mesh_orders, orders, n_harmonics, shaft_harmonics)
    return _keep(tsa, _bins(tsa, base, 0, ()))


def residual_signal(tsa: SynchronousAverage, mesh_orders=(), *, orders=None,
                    n_harmonics: int | None = None, shaft_harmonics: int = 3) -> np.ndarray:
    """Residual signal: the average minus its regular signal (and its mean); same parameters
    as :func:`regular_signal`."""
    _check_harmonics(n_harmonics, 0)
    base = _orders(tsa, mesh_orders, orders, n_harmonics, shaft_harmonics)
    bins = np.r_[0, _bins(tsa, base, 0, ())]
    return np.asarray(tsa.values, dtype=np.float64) - _keep(tsa, bins)


def difference_signal(tsa: SynchronousAverage, mesh_orders=(), *, orders=None,
                      n_harmonics: int | None = None, shaft_harmonics: int = 3,
                      n_sidebands: int = 1) -> np.ndarray:
    """Difference signal: the residual minus the sidebands ``+-1 .. +-n_sidebands`` shaft
    orders around every harmonic of every mesh order (MATLAB ``NumSidebands``, default 1);
    other parameters as :func:`regular_signal`."""
    _check_harmonics(n_harmonics, n_sidebands)
    base = _orders(tsa, mesh_orders, orders, n_harmonics, shaft_harmonics)
    meshes = ({float(o) for o in np.atleast_1d(mesh_orders)} if orders is None
              else {o for o, _ in base})
    bins = np.r_[0, _bins(tsa, base, int(n_sidebands), meshes)]
    return np.asarray(tsa.values, dtype=np.float64) - _keep(tsa, bins)
