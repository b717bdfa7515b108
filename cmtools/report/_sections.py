"""Report sections that call other parts of cmtools (private): wavelet packets (the
Campbell section is in ``_resonance``)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from cmtools.report._model import WaveletSection
from cmtools.report._resonance import campbell_section  # noqa: F401 - re-exported

__all__ = ["wavelet_section", "campbell_section"]

#: time bins of the band-energy map
MAP_TIME_BINS = 160


def wavelet_section(channel, fs_hz: float, table: pd.DataFrame, *, wavelet: str, level,
                    n_selected: int, min_snr: float, identified: pd.DataFrame,
                    window: str = "hann") -> WaveletSection:
    """Wavelet-packet band energies, a band-energy-over-time map and the band spectra of the
    ``n_selected`` most energetic nodes of one channel (:mod:`cmtools.analysis.wavelet`)."""
    from cmtools.analysis import find_peaks
    from cmtools.analysis.wavelet import default_level, node_spectra, wavelet_packet

    x = channel.data - channel.data.mean()
    n = len(x)
    if level is None:
        level = min(6, default_level(n, fs_hz, wavelet))
    wp = wavelet_packet(x, fs_hz, level=int(level), wavelet=wavelet,
                        unit=channel.unit, quantity=channel.quantity)
    bands = wp.to_frame()
    lines = table[(table["kind"] != "sideband") & (table["frequency_hz"] > 0)]
    names = []
    for row in bands.itertuples(index=False):
        inside = lines[(lines["frequency_hz"] >= row.nominal_low_hz)
                       & (lines["frequency_hz"] < row.nominal_high_hz)]
        names.append(", ".join(inside["name"].head(4)) + (" ..." if len(inside) > 4 else ""))
    bands["lines"] = names
    # energy map: node coefficients squared, averaged in time bins (frequency order)
    valid = max(1, int(np.ceil(n / wp.n_nodes)))        # coefficients covering real samples
    nb = min(MAP_TIME_BINS, valid)
    edges = np.linspace(0, valid, nb + 1).astype(int)
    coef = np.stack([wp.node_coefficients(b)[:valid] for b in range(wp.n_nodes)])
    sq = coef.astype(np.float64) ** 2
    emap = np.add.reduceat(sq, edges[:-1], axis=1) / np.maximum(np.diff(edges), 1)[None, :]
    emap /= wp.n_nodes          # mean square per node and time bin, unit^2 (sums over nodes)
    t = (edges[:-1] + edges[1:]) / 2 * wp.n_nodes / fs_hz
    order = np.argsort(-bands["energy"].to_numpy())
    selected = sorted(int(b) for b in order[:n_selected])
    ns = node_spectra(x, fs_hz, level=int(level), wavelet=wavelet, window=window,
                      unit=channel.unit, quantity=channel.quantity)
    rows = []
    spec = ns.as_spectrum()
    for b in selected:
        lo, hi = bands.loc[b, "nominal_low_hz"], bands.loc[b, "nominal_high_hz"]
        pk = find_peaks(spec, min_snr=min_snr, band_hz=(max(lo, spec.resolution_hz), hi),
                        max_peaks=5)
        for f, a in zip(pk.frequency_hz, pk.amplitude):
            match = None
            if len(identified):
                d = np.abs(identified["frequency_hz"].to_numpy(float) - f)
                j = int(np.argmin(d))
                if d[j] <= identified["tolerance_hz"].iloc[j]:
                    match = identified["match"].iloc[j]
            rows.append({"node": b, "frequency_hz": float(f), "amplitude": float(a),
                         "match": match})
    band_peaks = pd.DataFrame(rows, columns=["node", "frequency_hz", "amplitude", "match"])
    return WaveletSection(channel.name, channel.unit, wp.wavelet, wp.level, wp.band_width_hz,
                          bands, emap, t, selected, ns, band_peaks)
