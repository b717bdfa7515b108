"""Shift-invariant (maximal-overlap / stationary) wavelet packets.

Every node keeps the full record length: the packet filters of level ``j`` are the
analysis filters up-sampled by ``2^(j-1)`` (a trous) and divided by sqrt 2, applied
circularly (here in the frequency domain, one FFT of the record and one inverse FFT per
node). Energy is conserved (``sum of node mean squares = record mean square``) and
``sum over nodes of node_signal = record``. With ``align=True`` each node is shifted by the
centre of energy of its equivalent filter so that features line up in time with the record.
Bands (nominal and effective) are those of the decimated packets: same filter paths.

Memory: ``2^level x n`` coefficients; for long records at high levels use the decimated
:func:`cmtools.analysis.wavelet_packet`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft

from cmtools.errors import field_error

from . import _wpfilters as wf
from ._plot import axes, unit_label
from .wavelet import WaveletPacket, _prepare, _wavelet, nominal_bands

__all__ = ["StationaryWaveletPacket", "stationary_wavelet_packet"]

_MAX_VALUES = 1 << 27  # 1 GiB of float64 coefficients


@dataclass(eq=False)
class StationaryWaveletPacket:
    """Undecimated wavelet packets of one record.

    Attributes
    ----------
    coefficients : ndarray
        ``(2^level, nfft)`` node coefficients in **frequency order**, ``unit``; the record
        was zero-padded to ``nfft`` (a fast FFT length) samples, and filtering is circular.
    fs_hz : float
        Sample rate, Hz (every node keeps it).
    level : int
    wavelet : str
    n_samples : int
    aligned : bool
        Whether each node was shifted by its filter's centre of energy.
    """

    coefficients: np.ndarray
    fs_hz: float
    level: int
    wavelet: str
    n_samples: int
    nfft: int
    aligned: bool
    unit: str = ""
    quantity: str = ""

    @property
    def n_nodes(self) -> int:
        return 1 << self.level

    @property
    def nominal_bands_hz(self) -> np.ndarray:
        """``(n_nodes, 2)`` nominal band edges, Hz, frequency order."""
        return nominal_bands(self.fs_hz, self.level)

    @property
    def energy(self) -> np.ndarray:
        """Mean square of each node's coefficients, ``unit^2`` (sum = record mean square)."""
        return np.einsum("ij,ij->i", self.coefficients, self.coefficients) / self.n_samples

    def node_signal(self, b: int) -> np.ndarray:
        """Synthesis of node ``b`` alone (length ``n_samples``); the nodes sum to the record."""
        if not 0 <= int(b) < self.n_nodes:
            raise field_error("node", f"must be a frequency position 0..{self.n_nodes - 1}", b)
        filters = wf.complex_responses(_wavelet(self.wavelet), self.nfft)
        resp = _node_response(filters, self.level, self.nfft, self.aligned, int(b))
        spec = scipy.fft.rfft(self.coefficients[b]) * np.conj(resp)
        return scipy.fft.irfft(spec, self.nfft)[: self.n_samples]

    def reconstruct(self) -> np.ndarray:
        """Sum of all node syntheses (perfect reconstruction), length ``n_samples``."""
        return np.sum([self.node_signal(b) for b in range(self.n_nodes)], axis=0)

    def effective_bands(self, fraction: float = 0.9):
        """Effective bands of the node filters (same as the decimated packets), DataFrame."""
        dummy = WaveletPacket(np.zeros((self.n_nodes, 1)), self.fs_hz, self.level, self.wavelet,
                              self.n_samples, self.n_samples)
        return dummy.effective_bands(fraction)

    def to_frame(self):
        """Node table: position, nominal band (Hz), mean square (``unit^2``), fraction."""
        import pandas as pd

        nb = self.nominal_bands_hz
        e = self.energy
        return pd.DataFrame({"node": np.arange(self.n_nodes), "nominal_low_hz": nb[:, 0],
                             "nominal_high_hz": nb[:, 1], "energy": e,
                             "energy_fraction": e / e.sum()})

    def plot(self, ax=None, *, db: bool = True):
        """Time-frequency map of the node coefficients' magnitude (s, Hz)."""
        ax = axes(ax)
        t = np.arange(self.n_samples) / self.fs_hz
        step = max(1, self.n_samples // 2000)
        z = np.abs(self.coefficients[:, : self.n_samples:step])
        z = 20 * np.log10(np.maximum(z, 1e-12 * z.max())) if db else z
        nb = self.nominal_bands_hz
        mesh = ax.pcolormesh(t[::step], np.r_[nb[:, 0], nb[-1, 1]], z[:, :-1] if z.shape[1] > 1 else z,
                             shading="flat")
        cb = ax.figure.colorbar(mesh, ax=ax)
        cb.set_label(f"|coefficient| [dB re 1 {self.unit}]" if db else unit_label("|coefficient|", self.unit))
        ax.set_xlabel("time [s]")
        ax.set_ylabel("frequency [Hz]")
        return ax


def _node_response(filters, level, nfft, aligned, b):
    """Filter-path response of node ``b`` (rfft bins); ``filters`` from
    :func:`._wpfilters.complex_responses` (computed once per transform length)."""
    hl, hh, tl, th = filters
    r = int(wf.natural_index(b, level))
    k = np.arange(nfft // 2 + 1)
    resp = np.ones(len(k), dtype=complex)
    delay = 0.0
    for j, bit in enumerate(wf.path_bits(r, level)):
        m = (k << j) % nfft
        h = hh if bit else hl
        fold = m > nfft // 2
        val = h[np.where(fold, nfft - m, m)]
        resp *= np.where(fold, np.conj(val), val)
        delay += (1 << j) * (th if bit else tl)
    if aligned:
        resp *= np.exp(2j * np.pi * k * round(delay) / nfft)
    return resp


def stationary_wavelet_packet(x, fs, *, level: int | None = None, wavelet="sym8",
                              band_width_hz: float | None = None, align: bool = True,
                              unit: str = "", quantity: str = "") -> StationaryWaveletPacket:
    """Maximal-overlap (stationary, shift-invariant) wavelet-packet transform.

    Parameters
    ----------
    x : array_like
        Samples in ``unit``.
    fs : float
        Sample rate, Hz.
    level : int, optional
        Level (default :func:`cmtools.analysis.default_level`).
    wavelet : str
        Orthogonal wavelet, default ``"sym8"``.
    band_width_hz : float, optional
        Wanted node width, Hz (chooses the level).
    align : bool
        Shift each node by its equivalent filter's centre of energy (zero-phase-like
        alignment in time).

    Returns
    -------
    StationaryWaveletPacket
        Coefficients ``(2^level, nfft)`` in frequency order. Circular (periodic) filtering
        of the record zero-padded to a fast FFT length ``nfft``.
    """
    x, fs, w, level = _prepare(x, fs, wavelet, level, band_width_hz)
    n = len(x)
    if (n << level) > _MAX_VALUES:
        raise field_error("level", f"gives {(n << level):,} coefficients (limit {_MAX_VALUES:,}); "
                          "use wavelet_packet for long records", level)
    nfft = scipy.fft.next_fast_len(n, real=True)
    spec = scipy.fft.rfft(x.astype(np.float64), nfft)
    filters = wf.complex_responses(w, nfft)
    out = np.empty((1 << level, nfft))
    for b in range(1 << level):
        out[b] = scipy.fft.irfft(spec * _node_response(filters, level, nfft, align, b), nfft)
    return StationaryWaveletPacket(out, fs, level, w.name, n, nfft, align, unit, quantity)

