"""Wavelet packets with frequency bands in Hz: nominal and effective (measured from the
actual filter cascade), band energies, node signals and node spectra.

Built on PyWavelets' ``"periodization"`` mode (an orthogonal transform: energy is conserved
and reconstruction is perfect): its filters and ``idwt``; the forward levels use an
equivalent vectorised kernel (:mod:`._dwt`, same convention, equal to rounding). Nodes are listed in **frequency
order** (Gray code, PyWavelets' ``order="freq"``): node ``b`` at level ``L`` has the nominal
band ``[b, b + 1] * fs / 2^(L + 1)`` Hz.

Real filters leak: the *effective band* of a node is computed from its equivalent filter
(the cascade of the up-sampled analysis filters of its path), as the band holding a stated
fraction of the response energy and as the -3 dB edges. :meth:`WaveletPacket.tone_split`
tells which fraction of a tone's power each node receives.

The record is zero-padded to ``2^L * M`` samples with ``M`` a fast FFT length, so node
spectra come from one FFT per node of its ``M`` coefficients with the node's filter-path
response applied (no full-length reconstruction); they equal the FFT of the reconstructed
node signal to rounding inside the node's band.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import pywt
import scipy.fft

from cmtools.errors import field_error

from . import _wpfilters as wf
from ._checks import as_fs, as_positive, as_signal
from ._dwt import dwt_periodized
from ._plot import axes, unit_label
from ._windows import apply_window, window_info
from .spectrum import Spectrum, _decimate_for_plot

__all__ = ["WaveletPacket", "NodeSpectra", "wavelet_packet", "node_spectra", "default_level",
           "nominal_bands"]

_MAX_DEFAULT_LEVEL = 8


def _wavelet(wavelet) -> pywt.Wavelet:
    try:
        w = wavelet if isinstance(wavelet, pywt.Wavelet) else pywt.Wavelet(wavelet)
    except ValueError:
        raise field_error("wavelet", "must be a discrete PyWavelets wavelet name such as 'sym8'",
                          wavelet) from None
    if not w.orthogonal:
        raise field_error("wavelet", "must be orthogonal (e.g. 'db', 'sym', 'coif' families)", wavelet)
    return w


def default_level(n_samples: int, fs: float, wavelet="sym8", band_width_hz: float | None = None) -> int:
    """Decomposition level: the smallest giving nodes no wider than ``band_width_hz``, or
    ``min(8, max level)`` when no band width is asked; never beyond the level the record
    length allows (``pywt.dwt_max_level``).

    Parameters
    ----------
    n_samples : int
        Record length, samples.
    fs : float
        Sample rate, Hz.
    band_width_hz : float, optional
        Wanted node band width, Hz.
    """
    w = _wavelet(wavelet)
    max_level = pywt.dwt_max_level(int(n_samples), w.dec_len)
    if band_width_hz is None:
        return max(1, min(_MAX_DEFAULT_LEVEL, max_level))
    bw = as_positive(band_width_hz, "band_width_hz")
    level = max(1, int(np.ceil(np.log2(fs / 2 / bw) - 1e-12)))
    if level > max_level:
        raise field_error("band_width_hz", f"needs level {level} but a record of {n_samples} samples "
                          f"allows at most level {max_level} with {w.name}", band_width_hz)
    return level


def _check_level(level, n: int, w: pywt.Wavelet) -> int:
    max_level = pywt.dwt_max_level(n, w.dec_len)
    try:
        level = int(level)
    except (TypeError, ValueError):
        raise field_error("level", "must be a positive integer", level) from None
    if level < 1 or level > max_level:
        raise field_error("level", f"must be between 1 and {max_level} for a record of {n} samples "
                          f"with {w.name} (filter length {w.dec_len})", level)
    return level


def nominal_bands(fs: float, level: int) -> np.ndarray:
    """``(2^level, 2)`` nominal band edges in Hz, frequency order."""
    width = fs / 2 / (1 << level)
    b = np.arange(1 << level)
    return np.stack([b * width, (b + 1) * width], axis=1)


def _prepare(x, fs, wavelet, level, band_width_hz):
    """Checked record, sample rate, wavelet and level (given, or :func:`default_level`)."""
    x = as_signal(x)
    fs = as_fs(fs)
    w = _wavelet(wavelet)
    n = len(x)
    return x, fs, w, default_level(n, fs, w, band_width_hz) if level is None \
        else _check_level(level, n, w)


def _padded_length(n: int, level: int) -> tuple[int, int]:
    m = scipy.fft.next_fast_len(-(-n // (1 << level)), real=True)
    return m, m << level


def _decompose(xp: list, level: int, w: pywt.Wavelet, dtype) -> np.ndarray:
    """Level-by-level periodized DWT of ``xp[0]`` (consumed) -> ``(2^L, M)`` natural order
    (PyWavelets' periodization convention, :func:`._dwt.dwt_periodized`)."""
    rows = xp
    for j in range(1, level + 1):
        last = j == level
        m = len(rows[0]) // 2
        out = np.empty((1 << j, m), dtype=dtype) if last else []
        for r in range(len(rows)):
            if last:
                dwt_periodized(rows[r], w, out[2 * r], out[2 * r + 1])
            else:
                out += list(dwt_periodized(rows[r], w))
            rows[r] = None
        rows = out
    return rows


@dataclass(eq=False)
class WaveletPacket:
    """A wavelet-packet decomposition of one record.

    Attributes
    ----------
    coefficients : ndarray
        ``(2^level, M)`` node coefficients in natural (filter-bank) order; use
        :meth:`node_coefficients` for frequency order.
    fs_hz : float
        Sample rate of the record, Hz.
    level : int
        Decomposition level.
    wavelet : str
        Wavelet name.
    n_samples : int
        Record length; the transform used ``n_padded = 2^level * M`` samples (zeros appended).
    unit : str
        Unit of the record.
    """

    coefficients: np.ndarray
    fs_hz: float
    level: int
    wavelet: str
    n_samples: int
    n_padded: int
    unit: str = ""
    quantity: str = ""

    @property
    def n_nodes(self) -> int:
        return 1 << self.level

    @property
    def band_width_hz(self) -> float:
        """Nominal band width of every node, Hz."""
        return self.fs_hz / 2 / self.n_nodes

    @property
    def nominal_bands_hz(self) -> np.ndarray:
        """``(n_nodes, 2)`` nominal band edges, Hz, frequency order."""
        return nominal_bands(self.fs_hz, self.level)

    def _natural(self, node) -> int:
        """Natural index of ``node`` given as frequency position (int) or path string."""
        if isinstance(node, str):
            if len(node) != self.level or set(node) - {"a", "d"}:
                raise field_error("node", f"must be a path of {self.level} letters 'a'/'d'", node)
            return int(node.replace("a", "0").replace("d", "1"), 2)
        b = int(node)
        if not 0 <= b < self.n_nodes:
            raise field_error("node", f"must be a frequency position 0..{self.n_nodes - 1}", node)
        return int(wf.natural_index(b, self.level))

    def path(self, b: int) -> str:
        """PyWavelets path of the node at frequency position ``b``."""
        return wf.path_of(self._natural(b), self.level)

    def node_coefficients(self, node) -> np.ndarray:
        """Coefficients of one node (frequency position or path)."""
        return self.coefficients[self._natural(node)]

    @cached_property
    def energy(self) -> np.ndarray:
        """Mean-square contribution of each node (frequency order), ``unit^2``; sums to the
        record's mean square (Parseval, orthogonal transform)."""
        e = np.einsum("ij,ij->i", self.coefficients, self.coefficients, dtype=np.float64)
        return e[wf.natural_index(np.arange(self.n_nodes), self.level)] / self.n_samples

    def node_signal(self, node) -> np.ndarray:
        """Reconstruct one node's signal (length ``n_samples``), ``unit``; the sum over all
        nodes is the record."""
        w = _wavelet(self.wavelet)
        r = self._natural(node)
        y = self.coefficients[r]
        for j, bit in enumerate(wf.path_bits(r, self.level)[::-1]):
            y = pywt.idwt(None, y, w, mode="periodization") if bit else pywt.idwt(y, None, w, mode="periodization")
        return y[: self.n_samples]

    def reconstruct(self) -> np.ndarray:
        """Inverse transform of all nodes (perfect reconstruction), length ``n_samples``."""
        w = _wavelet(self.wavelet)
        rows = list(self.coefficients)
        while len(rows) > 1:
            rows = [pywt.idwt(rows[i], rows[i + 1], w, mode="periodization") for i in range(0, len(rows), 2)]
        return rows[0][: self.n_samples]

    # -- effective bands ---------------------------------------------------------------
    def _grid(self) -> int:
        return 64 << self.level

    def power_gain(self, nodes=None, n_grid: int | None = None):
        """Normalised power gain of each node's filter path over 0..fs/2.

        Returns ``(frequency_hz, gain)`` with ``gain`` of shape ``(len(nodes), n_grid + 1)``;
        at every frequency the gains of all nodes sum to 1 (fraction of a tone's power).
        """
        n_grid = self._grid() if n_grid is None else int(n_grid)
        nodes = range(self.n_nodes) if nodes is None else nodes
        nat = [self._natural(b) for b in nodes]
        g = wf.power_gain_grid(_wavelet(self.wavelet), self.level, nat, n_grid)
        return np.arange(n_grid + 1) * (self.fs_hz / 2 / n_grid), g

    def tone_split(self, frequency_hz: float) -> np.ndarray:
        """Fraction of the power of a tone at ``frequency_hz`` (Hz) received by each node
        (frequency order; sums to 1). Exact from the filter responses."""
        f = float(frequency_hz)
        w = _wavelet(self.wavelet)
        lo, hi = np.asarray(w.dec_lo), np.asarray(w.dec_hi)
        omega = 2 * np.pi * f / self.fs_hz
        t = np.arange(len(lo))
        out = np.empty(self.n_nodes)
        for b in range(self.n_nodes):
            g = 1.0
            for j, bit in enumerate(wf.path_bits(self._natural(b), self.level)):
                h = hi if bit else lo
                g *= abs(np.sum(h * np.exp(-1j * omega * (1 << j) * t))) ** 2 / 2.0
            out[b] = g
        return out

    def effective_bands(self, fraction: float = 0.9):
        """Per node: nominal band, effective band, -3 dB edges, frequency of maximum gain
        (all Hz) and the share of the response energy inside the nominal band.

        The effective band is the hull of the highest-gain frequencies holding ``fraction``
        of the node's response energy; ``edge_gain`` is the power gain at its edges: every
        tone that puts more than ``edge_gain`` of its power into the node lies inside the
        effective band (see :meth:`tone_split`). Where a response has separate lobes, the
        hull also spans the low-gain gap between them. Returns a ``pandas.DataFrame`` in
        frequency order.
        """
        import pandas as pd

        if not 0 < fraction < 1:
            raise field_error("fraction", "must be between 0 and 1", fraction)
        rows = []
        nb = self.nominal_bands_hz
        for start in range(0, self.n_nodes, 64):
            nodes = range(start, min(self.n_nodes, start + 64))
            f, g = self.power_gain(nodes)
            for q, b in enumerate(nodes):
                lo, hi, thr, lo3, hi3, fpk = wf.effective_band(f, g[q], fraction)
                inside = (f >= nb[b, 0]) & (f <= nb[b, 1])
                share = float(np.trapezoid(g[q][inside], f[inside]) / np.trapezoid(g[q], f))
                rows.append({"node": b, "path": self.path(b),
                             "nominal_low_hz": nb[b, 0], "nominal_high_hz": nb[b, 1],
                             "effective_low_hz": lo, "effective_high_hz": hi, "edge_gain": thr,
                             "low_3db_hz": lo3, "high_3db_hz": hi3, "peak_gain_hz": fpk,
                             "energy_in_nominal": share})
        df = pd.DataFrame(rows)
        df.attrs["fraction"] = fraction
        return df

    def to_frame(self, fraction: float = 0.9):
        """Node table: frequency position, path, nominal and effective bands (Hz), energy
        (``unit^2``) and energy fraction."""
        df = self.effective_bands(fraction)
        df["energy"] = self.energy
        total = float(np.sum(self.energy))
        df["energy_fraction"] = self.energy / total if total > 0 else np.nan
        return df

    def spectra(self) -> "NodeSpectra":
        """Node spectra of this decomposition (rectangular window: each equals the FFT of
        the reconstructed node signal)."""
        return _spectra([self.coefficients], self.fs_hz, self.level, _wavelet(self.wavelet),
                        self.n_samples, float(self.n_samples), "rect", self.unit, self.quantity)

    def plot(self, ax=None, *, db: bool = False):
        """Bar chart of node energy over the nominal bands (Hz)."""
        ax = axes(ax)
        nb = self.nominal_bands_hz
        e = self.energy
        y = 10 * np.log10(np.maximum(e, 1e-300)) if db else e
        ax.bar(nb[:, 0], y, width=nb[:, 1] - nb[:, 0], align="edge", edgecolor="k", lw=0.3,
               label=f"{self.wavelet} level {self.level}, {self.band_width_hz:.4g} Hz bands")
        ax.set_xlabel("frequency [Hz]")
        u = f"({self.unit})^2" if self.unit else ""
        ax.set_ylabel(f"node mean square [dB re 1 {u}]" if db else unit_label("node mean square", u))
        ax.legend(loc="upper right")
        return ax


def wavelet_packet(x, fs, *, level: int | None = None, wavelet="sym8",
                   band_width_hz: float | None = None, unit: str = "",
                   quantity: str = "") -> WaveletPacket:
    """Wavelet-packet decomposition of a record to one level.

    Parameters
    ----------
    x : array_like
        Samples in ``unit`` (float32 kept as float32).
    fs : float
        Sample rate, Hz.
    level : int, optional
        Decomposition level (nodes ``fs / 2^(level+1)`` Hz wide). Default from
        ``band_width_hz`` and the record length (:func:`default_level`).
    wavelet : str
        Orthogonal PyWavelets wavelet, default ``"sym8"``.
    band_width_hz : float, optional
        Wanted node band width, Hz (used when ``level`` is not given).

    Returns
    -------
    WaveletPacket
    """
    x, fs, w, level = _prepare(x, fs, wavelet, level, band_width_hz)
    n = len(x)
    m, npad = _padded_length(n, level)
    rows = [np.zeros(npad, dtype=x.dtype)]
    rows[0][:n] = x
    coef = _decompose(rows, level, w, x.dtype)  # consumes rows: the padded copy is freed early
    return WaveletPacket(coef, fs, level, w.name, n, npad, unit, quantity)


@dataclass(eq=False)
class NodeSpectra:
    """Amplitude spectra of all nodes, each over its own nominal band.

    ``amplitude[k]`` at ``frequency_hz[k]`` is the spectrum of the node whose nominal band
    holds bin ``k`` (nodes in frequency order, contiguous): the record's spectrum seen
    through that node's filter path (out-of-band content suppressed by the node filter).
    A tone of amplitude ``A`` at ``f`` reads ``A * g(f)``, with ``g`` the node's power gain
    (:meth:`WaveletPacket.tone_split`; analysis then synthesis through the path), about 0.5
    at a nominal band edge. The decimated packets also leave mirror images of strong lines
    about the node edges (aliasing cancelled only when all nodes are summed).

    Attributes
    ----------
    frequency_hz : ndarray
        Bin frequencies 0..fs/2, Hz (grid ``fs / n_padded``).
    amplitude : ndarray
        Peak amplitude in ``unit`` (window coherent gain divided out).
    node_start : ndarray
        First bin of each node (frequency order); node ``b`` spans
        ``node_start[b] : node_start[b + 1]``.
    level, wavelet, window, fs_hz, n_samples, n_padded, unit
        Settings.
    """

    frequency_hz: np.ndarray
    amplitude: np.ndarray
    node_start: np.ndarray
    level: int
    wavelet: str
    window: str
    fs_hz: float
    n_samples: int
    n_padded: int
    unit: str = ""
    quantity: str = ""
    metadata: dict = field(default_factory=dict)

    @property
    def resolution_hz(self) -> float:
        """Frequency resolution ``fs / n_samples``, Hz."""
        return self.fs_hz / self.n_samples

    def node(self, b: int):
        """``(frequency_hz, amplitude)`` of node ``b`` (frequency order) over its band."""
        sl = slice(self.node_start[b], self.node_start[b + 1])
        return self.frequency_hz[sl], self.amplitude[sl]

    def node_of_frequency(self, frequency_hz):
        """Frequency position of the node whose nominal band holds ``frequency_hz``."""
        width = self.fs_hz / 2 / (1 << self.level)
        return np.minimum((np.asarray(frequency_hz) // width).astype(int), (1 << self.level) - 1)

    def as_spectrum(self) -> Spectrum:
        """The node spectra as one :class:`Spectrum` (for :func:`find_peaks`)."""
        info = window_info(self.window, self.n_samples)
        return Spectrum(self.frequency_hz, self.amplitude, "amplitude", self.unit, self.quantity,
                        self.window, self.fs_hz, self.n_samples, self.n_padded,
                        self.fs_hz / self.n_samples, self.fs_hz / self.n_padded,
                        info.enbw_bins * self.fs_hz / self.n_samples,
                        metadata={"wavelet": self.wavelet, "level": self.level})

    def to_frame(self):
        """``pandas.DataFrame``: frequency_hz, amplitude, node (frequency position)."""
        import pandas as pd

        node = np.repeat(np.arange(len(self.node_start) - 1), np.diff(self.node_start))
        return pd.DataFrame({"frequency_hz": self.frequency_hz, "amplitude": self.amplitude,
                             "node": node})

    def plot(self, ax=None, *, fmax_hz: float | None = None, max_points: int = 200_000):
        """Plot the node spectra with node boundaries (Hz)."""
        ax = axes(ax)
        m = slice(None) if fmax_hz is None else self.frequency_hz <= fmax_hz
        f, a = _decimate_for_plot(self.frequency_hz[m], self.amplitude[m], max_points)
        ax.plot(f, a, lw=0.7, label=f"{self.wavelet} level {self.level} node spectra ({self.window})")
        width = self.fs_hz / 2 / (1 << self.level)
        top = f[-1] if len(f) else self.fs_hz / 2
        edges = np.arange(1, int(top // width) + 1) * width
        if len(edges) <= 64:
            for e in edges:
                ax.axvline(e, color="0.8", lw=0.5, zorder=0)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(unit_label("amplitude (peak)", self.unit))
        ax.legend(loc="upper right")
        return ax


def _spectra(holder: list, fs, level, w, n, s1, window, unit, quantity) -> NodeSpectra:
    """Node spectra from the coefficients in ``holder[0]`` (the list is emptied, so the
    caller's only reference can be released before the frequency axis is built)."""
    coef = holder.pop()
    n_nodes, m = coef.shape
    npad = m * n_nodes
    nbins = npad // 2 + 1
    table = wf.lo_power_table(w, npad)
    starts = np.array([-(-b * m // 2) for b in range(n_nodes)] + [nbins], dtype=np.int64)
    amp = np.empty(nbins)
    scale = 2.0 / s1
    pos = wf.freq_positions(level)
    for r in range(n_nodes):
        b = int(pos[r])
        k0, k1 = int(starts[b]), int(starts[b + 1])
        c_abs = np.abs(scipy.fft.rfft(coef[r].astype(np.float64, copy=False)))
        wf.node_amplitude_gain(table, npad, wf.path_bits(r, level), k0, k1, c_abs, m, scale,
                               amp[k0:k1])
    del coef, table
    amp[0] /= 2.0
    if npad % 2 == 0:
        amp[-1] /= 2.0
    freq = np.arange(nbins, dtype=np.float64)
    freq *= fs / npad
    return NodeSpectra(freq, amp, starts, level, w.name, window, fs, n, npad, unit, quantity)


def node_spectra(x, fs, *, level: int | None = None, wavelet="sym8", window: str = "hann",
                 band_width_hz: float | None = None, unit: str = "", quantity: str = "") -> NodeSpectra:
    """Amplitude spectra of all wavelet-packet nodes of a windowed record, from the node
    coefficients (one FFT of ``M`` coefficients per node, no full-length reconstruction).

    The record (mean removed) is multiplied by ``window`` before the decomposition, so each
    node spectrum is the FFT of the node signal of the windowed record, scaled to read tone
    amplitudes (coherent gain divided out). The decomposition is not kept.

    Parameters
    ----------
    x : array_like
        Samples in ``unit``.
    fs : float
        Sample rate, Hz.
    level : int, optional
        Level (default :func:`default_level`).
    wavelet : str
        Orthogonal wavelet, default ``"sym8"``.
    window : str
        Window applied before decomposing (default ``"hann"``; ``"rect"`` for none).
    band_width_hz : float, optional
        Wanted node width, Hz (chooses the level).

    Returns
    -------
    NodeSpectra
    """
    x, fs, w, level = _prepare(x, fs, wavelet, level, band_width_hz)
    n = len(x)
    m, npad = _padded_length(n, level)
    info = window_info(window, n)
    rows = [np.zeros(npad, dtype=x.dtype)]
    apply_window(x, info, rows[0], subtract=float(np.mean(x, dtype=np.float64)))
    holder = [_decompose(rows, level, w, x.dtype)]  # consumes rows: windowed copy freed early
    return _spectra(holder, fs, level, w, n, info.s1, info.name, unit, quantity)
