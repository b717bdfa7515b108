"""Peak detection against a local noise floor, with window-aware interpolation.

A peak is a local maximum of an amplitude spectrum that stands ``min_snr`` times above the
local noise floor (a running median). Its frequency and amplitude are refined by fitting
the known spectral kernel of the window used (its tabulated ``|W(nu)|``) to the bins around
the maximum: exact for an isolated tone up to the noise, for every window (flat-top, Hann,
rectangular, ...) and any zero padding. Sidelobes of stronger peaks are not reported.

Half-power (-3 dB) bandwidths give a damping estimate ``zeta = (f2 - f1) / (2 f0)`` where
the peak is clearly wider than the window's own main lobe; elsewhere it is NaN
(not resolvable at this resolution).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cmtools.errors import field_error

from ._checks import as_positive
from ._plot import axes, unit_label
from ._windows import window_kernel
from .spectrum import Spectrum

__all__ = ["Peaks", "noise_floor", "find_peaks"]

#: default detection threshold: peak / local median floor. For Gaussian noise the median of a
#: Rayleigh-distributed bin is 1.18 sigma, so 6x is 7.1 sigma: about 1e-11 false alarms per bin.
DEFAULT_MIN_SNR = 6.0
#: relative RMS residual of the window-kernel fit above which a peak is not "tone-like"
TONE_FIT_TOLERANCE = 0.05


@dataclass(eq=False)
class Peaks:
    """Peaks of a spectrum, strongest first.

    Attributes
    ----------
    frequency_hz : ndarray
        Interpolated peak frequencies, Hz.
    amplitude : ndarray
        Interpolated peak values in the spectrum's unit (peak amplitude for an amplitude
        spectrum).
    floor : ndarray
        Local noise floor (running median) at the peak, same unit.
    snr : ndarray
        ``amplitude / floor`` (linear).
    bin_index : ndarray
        Index of the maximum bin in the spectrum.
    half_power_bandwidth_hz : ndarray
        -3 dB width, Hz (NaN where the crossing was not found).
    damping_ratio : ndarray
        ``half-power width / (2 f)`` where resolvable, else NaN (dimensionless).
    tone_like : ndarray of bool
        The bins around the peak match the window kernel of a single tone (relative fit
        residual <= 5 %); False for resonances and merged lines (their amplitude is then
        the maximum bin, their frequency from a parabola through the log amplitudes).
    resolution_hz : float
        Resolution of the spectrum, Hz.
    unit : str
        Unit of ``amplitude``.
    """

    frequency_hz: np.ndarray
    amplitude: np.ndarray
    floor: np.ndarray
    snr: np.ndarray
    bin_index: np.ndarray
    half_power_bandwidth_hz: np.ndarray
    damping_ratio: np.ndarray
    tone_like: np.ndarray
    resolution_hz: float = 0.0
    unit: str = ""
    spectrum: Spectrum | None = field(default=None, repr=False)

    def __len__(self) -> int:
        return len(self.frequency_hz)

    def to_frame(self):
        """``pandas.DataFrame``: frequency_hz, amplitude, floor, snr, snr_db, bandwidth, damping."""
        import pandas as pd

        return pd.DataFrame({
            "frequency_hz": self.frequency_hz, "amplitude": self.amplitude, "floor": self.floor,
            "snr": self.snr, "snr_db": 20 * np.log10(self.snr),
            "half_power_bandwidth_hz": self.half_power_bandwidth_hz,
            "damping_ratio": self.damping_ratio, "tone_like": self.tone_like,
            "bin_index": self.bin_index})

    def nearest(self, frequency_hz: float, tolerance_hz: float):
        """Index of the strongest peak within ``tolerance_hz`` of ``frequency_hz``, or None."""
        m = np.flatnonzero(np.abs(self.frequency_hz - frequency_hz) <= tolerance_hz)
        return None if m.size == 0 else int(m[np.argmax(self.amplitude[m])])

    def plot(self, ax=None, *, annotate: int = 10, fmax_hz: float | None = None):
        """Spectrum (when kept), floor and the peaks; the ``annotate`` strongest labelled."""
        ax = axes(ax)
        if self.spectrum is not None:
            s = self.spectrum
            m = slice(None) if fmax_hz is None else s.frequency_hz <= fmax_hz
            ax.plot(s.frequency_hz[m], s.values[m], lw=0.7, color="0.4", label="spectrum")
        keep = slice(None) if fmax_hz is None else self.frequency_hz <= fmax_hz
        ax.plot(self.frequency_hz[keep], self.amplitude[keep], "v", color="C3", ms=5,
                label=f"peaks (snr >= threshold), n = {len(self)}")
        order = np.argsort(-self.amplitude)
        shown = [i for i in order if fmax_hz is None or self.frequency_hz[i] <= fmax_hz][:annotate]
        for rank, i in enumerate(sorted(shown, key=lambda j: self.frequency_hz[j])):
            ax.annotate(f"{self.frequency_hz[i]:.4g} Hz", (self.frequency_hz[i], self.amplitude[i]),
                        xytext=(0, 8 + 10 * (rank % 3)), textcoords="offset points",
                        ha="center", fontsize=7, arrowprops={"arrowstyle": "-", "lw": 0.5})
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(unit_label("amplitude", self.unit))
        ax.legend(loc="upper right")
        return ax


def noise_floor(values, width_bins: int) -> np.ndarray:
    """Running-median noise floor of a spectrum.

    Medians of consecutive blocks of ``width_bins`` bins (a remainder shorter than a quarter
    block joins the last block), smoothed by a 3-block median and interpolated linearly to
    every bin: O(n), robust to peaks narrower than half a block.

    Parameters
    ----------
    values : ndarray
        Spectrum values (any unit); the floor has the same unit.
    width_bins : int
        Block width, bins (>= 3).
    """
    v = np.asarray(values)
    n = len(v)
    w = int(max(3, min(width_bins, n)))
    nb = n // w
    if nb < 2:
        return np.full(n, float(np.median(v)))
    blocks = v[: nb * w].reshape(nb, w)
    step = max(1, (1 << 20) // w)  # a few MB of temporaries at a time
    med = np.concatenate([np.median(blocks[i:i + step], axis=1) for i in range(0, nb, step)])
    rest = n - nb * w
    if rest >= max(w // 4, 1):   # a partial last block large enough for its own median
        med = np.append(med, np.median(v[nb * w:]))
        centres = np.append(np.arange(nb) * w + (w - 1) / 2, (nb * w + n - 1) / 2)
    elif rest:                   # a tiny remainder joins the last block
        med[-1] = np.median(v[(nb - 1) * w:])
        centres = np.arange(nb) * w + (w - 1) / 2
        centres[-1] = ((nb - 1) * w + n - 1) / 2
    else:
        centres = np.arange(nb) * w + (w - 1) / 2
    if len(med) >= 3:
        padded = np.concatenate([med[:1], med, med[-1:]])
        med = np.median(np.stack([padded[:-2], padded[1:-1], padded[2:]]), axis=0)
    out = np.empty(n)
    for a in range(0, n, 1 << 20):
        b = min(n, a + (1 << 20))
        out[a:b] = np.interp(np.arange(a, b, dtype=np.float64), centres, med)
    return out


def _kernel_fit(values, idx, p, nu_k, k_k):
    """Fit a * K(nu - delta) to the bins around each peak; return (delta_bins, a)."""
    h = max(1, int(round(p)))
    offs = np.arange(-h, h + 1)
    j = np.clip(idx[:, None] + offs[None, :], 0, len(values) - 1)
    a_obs = values[j].astype(np.float64)                                  # (P, J)
    nu = offs / p                                                         # natural bins
    deltas = np.linspace(-0.75 / p, 0.75 / p, 61)                         # (D,)
    kk = np.interp(nu[None, :] - deltas[:, None], nu_k, k_k)              # (D, J)
    num = a_obs @ kk.T                                                    # (P, D)
    den = np.sum(kk * kk, axis=1)                                         # (D,)
    resid = np.sum(a_obs ** 2, axis=1)[:, None] - num ** 2 / den[None, :]
    best = np.argmin(resid, axis=1)
    # parabolic refinement of the residual minimum, then the exact amplitude at delta
    b = np.clip(best, 1, len(deltas) - 2)
    r0, r1, r2 = (resid[np.arange(len(b)), b + s] for s in (-1, 0, 1))
    denom = r0 - 2 * r1 + r2
    shift = np.where(denom > 0, 0.5 * (r0 - r2) / np.where(denom > 0, denom, 1), 0.0)
    step = deltas[1] - deltas[0]
    delta = np.clip(deltas[b] + np.clip(shift, -1, 1) * step, deltas[0], deltas[-1])
    kd = np.interp(nu[None, :] - delta[:, None], nu_k, k_k)
    amp = np.sum(a_obs * kd, axis=1) / np.sum(kd * kd, axis=1)
    # peaks that are not shaped like the window (resonances, merged lines): keep the
    # maximum bin and refine the frequency by a parabola through the log amplitudes
    rel = np.sqrt(np.maximum(np.sum((a_obs - amp[:, None] * kd) ** 2, axis=1), 0)
                  / np.maximum(np.sum(a_obs ** 2, axis=1), 1e-300))
    bad = rel > TONE_FIT_TOLERANCE
    if np.any(bad):
        c = h
        la = np.log(np.maximum(a_obs[bad][:, c - 1:c + 2], 1e-300))
        den = la[:, 0] - 2 * la[:, 1] + la[:, 2]
        d = np.where(den < 0, 0.5 * (la[:, 0] - la[:, 2]) / np.where(den < 0, den, -1), 0.0)
        delta[bad] = np.clip(d, -0.5, 0.5) / p
        amp[bad] = a_obs[bad][:, c]
    return delta, amp, ~bad


def _half_power(values, freq, idx, amp, span):
    n = len(values)
    f1 = np.full(len(idx), np.nan)
    f2 = np.full(len(idx), np.nan)
    for q, (i, a) in enumerate(zip(idx, amp)):
        level = a / np.sqrt(2.0)
        lo = max(0, i - span)
        left = values[lo:i + 1][::-1]
        below = np.flatnonzero(left < level)
        if below.size:
            k = below[0]
            ia, ib = i - k, i - k + 1
            f1[q] = np.interp(level, [values[ia], values[ib]], [freq[ia], freq[ib]])
        right = values[i:min(n, i + span + 1)]
        below = np.flatnonzero(right < level)
        if below.size:
            k = below[0]
            ia, ib = i + k - 1, i + k
            f2[q] = np.interp(level, [values[ib], values[ia]], [freq[ib], freq[ia]])
    return f2 - f1


def find_peaks(spectrum: Spectrum, *, min_snr: float = DEFAULT_MIN_SNR,
               floor_width_hz: float | None = None, max_peaks: int | None = 200,
               band_hz: tuple[float, float] | None = None, interpolate: bool = True,
               min_amplitude: float = 0.0) -> Peaks:
    """Peaks of an amplitude (or RMS) spectrum above a local noise floor.

    Parameters
    ----------
    spectrum : Spectrum
        Amplitude or RMS spectrum (``scaling`` "amplitude" or "rms"); a PSD works too but
        its interpolated values are then densities, unit^2/Hz.
    min_snr : float
        Detection threshold, peak / local median floor (linear). Default 6 (15.6 dB).
    floor_width_hz : float, optional
        Width of the running-median window, Hz. Default 64 resolution bins (at least
        16 window main lobes).
    max_peaks : int or None
        Keep at most this many (strongest).
    band_hz : (float, float), optional
        Search only inside this band, Hz.
    interpolate : bool
        Refine frequency and amplitude by fitting the window kernel (default True).
    min_amplitude : float
        Absolute lower bound on peak value (spectrum unit).

    Returns
    -------
    Peaks
        Sorted by decreasing amplitude.
    """
    if not isinstance(spectrum, Spectrum):
        raise field_error("spectrum", "must be a cmtools.analysis.Spectrum", type(spectrum).__name__)
    min_snr = as_positive(min_snr, "min_snr")
    v = spectrum.values
    f = spectrum.frequency_hz
    n = len(v)
    p = spectrum.resolution_hz / spectrum.bin_width_hz if spectrum.bin_width_hz else 1.0
    if floor_width_hz is None:
        width = int(round(64 * p))
    else:
        width = int(round(as_positive(floor_width_hz, "floor_width_hz") / spectrum.bin_width_hz))
    floor = noise_floor(v, max(width, 16))
    np.maximum(floor, np.finfo(np.float64).tiny, out=floor)
    name = spectrum.window if spectrum.window not in ("custom",) else "hann"
    try:
        nu_k, k_k = window_kernel(name)
    except Exception:  # noqa: BLE001 - unknown window shape: fall back to Hann's kernel
        nu_k, k_k = window_kernel("hann")
    lobe = _main_lobe_half_width(nu_k, k_k)
    # a maximum inside the main lobe of 0 Hz is the record's mean or slow trend (a ramp, a
    # transient), not a line the window resolves
    lo_i, hi_i = max(1, int(np.ceil(lobe * p))), n - 1
    if band_hz is not None:
        lo_i = max(lo_i, int(np.searchsorted(f, band_hz[0])))
        hi_i = min(n - 1, int(np.searchsorted(f, band_hz[1], side="right")))
    found = []
    for a in range(lo_i, hi_i, 1 << 20):  # chunks: temporaries of a few MB
        b = min(hi_i, a + (1 << 20))
        core = v[a:b]
        found.append(np.flatnonzero((core > v[a - 1:b - 1]) & (core >= v[a + 1:b + 1])
                                    & (core > min_snr * floor[a:b]) & (core > min_amplitude)) + a)
    cand = np.concatenate(found) if found else np.zeros(0, dtype=np.int64)
    # non-maximum suppression: main lobe and sidelobes of stronger peaks
    order = cand[np.argsort(-v[cand])]
    kept = _suppress(order, v, p, lobe, nu_k, k_k,
                     None if max_peaks is None else 4 * max_peaks)
    idx = np.asarray(kept, dtype=np.int64)
    if interpolate and idx.size:
        delta, amp, tone = _kernel_fit(v, idx, p, nu_k, k_k)
        freq = f[idx] + delta * spectrum.resolution_hz
    else:
        freq, amp = f[idx].astype(np.float64), v[idx].astype(np.float64)
        tone = np.ones(len(idx), dtype=bool)
    order = np.argsort(-amp)
    if max_peaks is not None:
        order = order[:max_peaks]
    idx, freq, amp, tone = idx[order], freq[order], amp[order], tone[order]
    span = int(max(8 * p, 1000))
    bw = _half_power(v, f, idx, amp, span)
    lobe3 = 2 * _level_half_width(nu_k, k_k, 1 / np.sqrt(2)) * spectrum.resolution_hz
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(bw > 3 * lobe3, bw / (2 * freq), np.nan)
    fl = floor[idx]
    return Peaks(freq, amp, fl, amp / fl, idx, bw, zeta, tone, spectrum.resolution_hz,
                 spectrum.value_unit, spectrum)


def _suppress(order, v, p, lobe, nu_k, k_k, limit):
    """Non-maximum suppression: candidates ``order`` (strongest first) kept unless inside
    the main lobe (``d <= lobe`` natural bins) of a stronger kept peak, or not above twice
    that peak's sidelobe level at their distance (``d < nu_k[-1] - 1``). Only kept peaks
    within that reach can reject a candidate, so they are looked up in a sorted list."""
    import bisect

    side_reach = float(nu_k[-1]) - 1.0
    reach_bins = max(lobe, side_reach) * p + 1.0      # a superset; the tests below decide
    near_sorted: list[int] = []
    kept: list[int] = []
    for i in order:
        i = int(i)
        a = v[i]
        ok = True
        lo = bisect.bisect_left(near_sorted, i - reach_bins)
        hi = bisect.bisect_right(near_sorted, i + reach_bins)
        for j in near_sorted[lo:hi]:
            d = abs(i - j) / p          # natural bins
            if d <= lobe:
                ok = False
                break
            if d < side_reach:
                side = np.max(np.interp([d - 0.6, d, d + 0.6], nu_k, k_k)) * v[j]
                if a <= 2.0 * side:
                    ok = False
                    break
        if ok:
            kept.append(i)
            bisect.insort(near_sorted, i)
            if limit is not None and len(kept) >= limit:
                break
    return kept


def _level_half_width(nu, k, level):
    right = nu >= 0
    below = np.flatnonzero(k[right] < level)
    return float(nu[right][below[0]]) if below.size else float(nu[-1])


def _main_lobe_half_width(nu, k):
    """Offset of the first null / minimum of the kernel, natural bins."""
    right = np.flatnonzero(nu >= 0)
    kr = k[right]
    mins = np.flatnonzero((kr[1:-1] <= kr[:-2]) & (kr[1:-1] <= kr[2:])) + 1
    return float(nu[right][mins[0]]) if mins.size else 2.0
