"""Natural-frequency candidates of identify (private): broad peaks of a smoothed spectrum
that no kinematic line explains."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .peaks import find_peaks
from .spectrum import Spectrum, psd

def natural_frequency_candidates(x, fs, lines: pd.DataFrame, peaks_table: pd.DataFrame | None = None, *,
                                 speed_tolerance: float = 0.02, resolution_hz: float | None = None,
                                 min_snr: float = 3.0, band_hz=None) -> pd.DataFrame:
    """Broad peaks of the smoothed spectrum that no kinematic line explains.

    The square root of a Welch PSD (``resolution_hz``; default: the resolution that gives
    about 64 averages) is searched against a wide running-median floor (``fs / 20``); peaks shaped
    like the window kernel of a pure tone are dropped (they are lines, listed by the main
    peak table), so are narrow peaks within the tolerance of a kinematic line and humps
    holding an explained peak of ``peaks_table`` within their half-power band. Each remaining peak
    has its half-power damping ratio where resolvable.

    Returns
    -------
    pandas.DataFrame
        ``frequency_hz`` (Hz), ``psd_peak`` (unit^2/Hz), ``half_power_bandwidth_hz`` (Hz),
        ``damping_ratio`` (-), ``snr`` (amplitude ratio to the floor).
    """
    n = len(x)
    if resolution_hz is None:  # about 64 averages: ~12 % ripple on the hump
        nper = 1 << int(np.floor(np.log2(max(n / 32, 256))))
    else:
        nper = 1 << int(np.round(np.log2(fs / resolution_hz)))
    nper = int(min(nper, n, 1 << int(np.ceil(np.log2(fs / 0.5)))))  # resolution >= ~0.5 Hz
    p = psd(x, fs, nperseg=nper, window="hann", overlap=0.0)
    amp = Spectrum(p.frequency_hz, np.sqrt(p.values), "amplitude", p.unit, p.quantity, "hann", fs, nper, nper,
                   p.resolution_hz, p.bin_width_hz, p.enbw_hz)
    lo = 5 * p.resolution_hz if band_hz is None else max(band_hz[0], 5 * p.resolution_hz)
    hi = fs / 2 * 0.95 if band_hz is None else band_hz[1]
    pk = find_peaks(amp, min_snr=min_snr, floor_width_hz=fs / 20, band_hz=(lo, hi), max_peaks=50)
    cols = ["frequency_hz", "psd_peak", "half_power_bandwidth_hz", "damping_ratio", "snr"]
    lf = lines["frequency_hz"].to_numpy(float)
    explained_hz = (peaks_table.loc[peaks_table["explained"], "frequency_hz"].to_numpy(float)
                    if peaks_table is not None and len(peaks_table) else np.zeros(0))
    rows = []
    for i in range(len(pk)):
        f = pk.frequency_hz[i]
        if pk.tone_like[i] and not np.isfinite(pk.damping_ratio[i]):
            continue
        tol = np.hypot(2 * p.resolution_hz, speed_tolerance * lf)
        if np.any(np.abs(f - lf) <= tol) and not np.isfinite(pk.damping_ratio[i]):
            continue
        bw = pk.half_power_bandwidth_hz[i]
        if explained_hz.size and np.isfinite(bw) and np.any(np.abs(explained_hz - f) <= max(bw, 2 * p.resolution_hz)):
            continue  # a hump made of explained lines (e.g. a mesh with its sidebands)
        # ripples of a stronger hump are the same resonance (peaks are strongest first)
        if any(abs(f - r["frequency_hz"]) <= max(r["half_power_bandwidth_hz"], 3 * p.resolution_hz)
               for r in rows if np.isfinite(r["half_power_bandwidth_hz"])):
            continue
        rows.append({"frequency_hz": f, "psd_peak": pk.amplitude[i] ** 2, "half_power_bandwidth_hz": bw,
                     "damping_ratio": pk.damping_ratio[i], "snr": pk.snr[i]})
    return pd.DataFrame(rows, columns=cols)
