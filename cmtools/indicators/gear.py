"""Gear condition indicators of a time-synchronous average.

Every indicator is a plain function of a signal; :func:`gear_indicators` computes all of them
for one shaft and its meshes. With ``x`` the TSA, ``r`` the residual and ``d`` the difference
signal (see :mod:`cmtools.indicators.tsa`), ``N`` samples, bars for means:

=========================  =====================================================================
``rms``                    ``sqrt(mean(x^2))``
``crest_factor``           ``max|x| / rms(x)``
``kurtosis``               Pearson: ``N sum (x - x̄)^4 / (sum (x - x̄)^2)^2`` (3 for Gaussian
                           noise, 1.5 for a sine; not the spectral kurtosis, which keeps the
                           name ``spectral_kurtosis``)
``fm0``                    ``(max x - min x) / sum_h A(h f_mesh)`` over the mesh harmonics
                           (Stewart 1977, in Zakrajsek 1993)
``fm4``                    kurtosis of ``d`` (Stewart 1977)
``m6a``                    ``N^2 sum (d - d̄)^6 / (sum (d - d̄)^2)^3`` (Martin 1989)
``m8a``                    ``N^3 sum (d - d̄)^8 / (sum (d - d̄)^2)^4`` (Martin 1989)
``energy_ratio``           ``rms(d) / rms(regular)`` (Swansson 1980)
``sideband_level_factor``  ``(A(f_mesh - 1) + A(f_mesh + 1)) / std(x)`` per mesh
``sideband_index``         ``(A(f_mesh - 1) + A(f_mesh + 1)) / 2`` per mesh (record unit)
``na4``                    ``m4(r_j) / ((1/j) sum_{i=1..j} m2(r_i))^2`` over the run ensemble
                           (Zakrajsek 1993), ``m`` central moments: record ``j``'s residual 4th
                           moment over the squared mean variance of the turbine's records
                           ``1 .. j``
``nb4``                    the same with the envelope of the TSA band-passed around the mesh
                           fundamental (Zakrajsek, Handschuh, Decker 1994)
=========================  =====================================================================

``A(o)`` is the peak amplitude of order ``o`` in the average (sidebands one shaft order from
the mesh fundamental).

References
----------
J. J. Zakrajsek, D. P. Townsend, H. J. Decker, "An analysis of gear fault detection methods
as applied to pitting fatigue failure data", NASA TM-105950 (1993).
J. J. Zakrajsek, R. F. Handschuh, H. J. Decker, "Application of fault detection techniques to
spiral bevel gear fatigue data", NASA TM-106467 (1994).
H. J. Decker, D. G. Lewicki, "Spiral bevel pinion crack detection in a helicopter gearbox",
NASA TM-2003-212327 (2003).
P. D. Samuel, D. J. Pines, "A review of vibration-based techniques for helicopter transmission
diagnostics", J. Sound Vib. 282 (2005) 475-508.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.fft

from cmtools.errors import field_error

from .tsa import SynchronousAverage, difference_signal, order_amplitudes, regular_signal, residual_signal

__all__ = ["rms", "crest_factor", "kurtosis", "normalised_moment", "fm0", "fm4", "m6a", "m8a",
           "energy_ratio", "sideband_level_factor", "sideband_index", "mesh_envelope",
           "ensemble_normalised_kurtosis", "na4", "nb4", "GearIndicators", "gear_indicators"]


def _arr(x, name="x"):
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 1 or len(a) < 2 or not np.all(np.isfinite(a)):
        raise field_error(name, "must be a 1-D finite array of at least 2 samples",
                          f"shape {a.shape}")
    return a


def rms(x) -> float:
    """Root mean square ``sqrt(mean(x^2))``, unit of ``x``."""
    a = _arr(x)
    return float(np.sqrt(np.mean(a * a)))


def crest_factor(x) -> float:
    """Peak over RMS ``max|x| / rms(x)`` (dimensionless; sqrt 2 for a sine)."""
    a = _arr(x)
    r = rms(a)
    return float(np.max(np.abs(a)) / r) if r > 0 else float("nan")


def normalised_moment(x, order: int) -> float:
    """``N^(k/2-1) sum (x - x̄)^k / (sum (x - x̄)^2)^(k/2)`` for even ``k = order``
    (= ``m_k / m_2^(k/2)`` with central moments ``m``): 3 (k=4), 15 (6), 105 (8) for Gaussian
    noise."""
    a = _arr(x)
    c = a - a.mean()
    m2 = np.mean(c * c)
    if m2 <= 0:
        return float("nan")
    return float(np.mean(c ** order) / m2 ** (order / 2))


def kurtosis(x) -> float:
    """Pearson kurtosis ``m4 / m2^2`` (3 for Gaussian noise, 1.5 for a sine)."""
    return normalised_moment(x, 4)


def fm4(difference) -> float:
    """FM4: Pearson kurtosis of the difference signal (about 3 for a healthy gear)."""
    return normalised_moment(difference, 4)


def m6a(difference) -> float:
    """M6A: ``m6 / m2^3`` of the difference signal (15 for Gaussian)."""
    return normalised_moment(difference, 6)


def m8a(difference) -> float:
    """M8A: ``m8 / m2^4`` of the difference signal (105 for Gaussian)."""
    return normalised_moment(difference, 8)


def energy_ratio(difference, regular) -> float:
    """Energy ratio ``rms(d) / rms(regular)`` (dimensionless)."""
    r = rms(regular)
    return rms(difference) / r if r > 0 else float("nan")


def _amp(tsa, order):
    orders, amp = order_amplitudes(tsa)
    b = int(round(order * tsa.revolutions_per_average))
    return float(amp[b]) if 0 <= b < len(amp) else 0.0


def fm0(tsa: SynchronousAverage, mesh_order: float, n_harmonics: int | None = None) -> float:
    """FM0: peak-to-peak of the average over the sum of the mesh harmonics' amplitudes
    (every harmonic below the average's Nyquist order by default)."""
    orders, amp = order_amplitudes(tsa)
    k = tsa.revolutions_per_average
    top = orders[-1]
    hmax = int(np.floor(top / mesh_order + 1e-9)) if n_harmonics is None else int(n_harmonics)
    s = sum(amp[int(round(h * mesh_order * k))] for h in range(1, hmax + 1)
            if int(round(h * mesh_order * k)) < len(amp))
    v = np.asarray(tsa.values)
    return float((v.max() - v.min()) / s) if s > 0 else float("nan")


def sideband_index(tsa: SynchronousAverage, mesh_order: float) -> float:
    """Sideband index: mean of the amplitudes one shaft order below and above the mesh
    fundamental, unit of the record."""
    return 0.5 * (_amp(tsa, mesh_order - 1) + _amp(tsa, mesh_order + 1))


def sideband_level_factor(tsa: SynchronousAverage, mesh_order: float) -> float:
    """Sideband level factor: sum of the first-order sideband amplitudes about the mesh
    fundamental over the standard deviation of the average (dimensionless)."""
    sd = float(np.std(tsa.values))
    return (_amp(tsa, mesh_order - 1) + _amp(tsa, mesh_order + 1)) / sd if sd > 0 else float("nan")


def mesh_envelope(tsa: SynchronousAverage, mesh_order: float, *,
                  half_band_orders: float | None = None) -> np.ndarray:
    """Envelope of the average band-passed around the mesh fundamental (the NB4 signal).

    The band is ``mesh_order +- half_band_orders`` (default ``mesh_order / 2``, at most up to
    the next harmonic's lower half) with the mesh line itself kept; the envelope is the
    magnitude of the analytic band signal, unit of the record.
    """
    m = len(tsa.values)
    k = tsa.revolutions_per_average
    spec = scipy.fft.fft(np.asarray(tsa.values, dtype=np.float64))
    hb = 0.5 * mesh_order if half_band_orders is None else float(half_band_orders)
    lo = max(1, int(np.ceil((mesh_order - hb) * k)))
    hi = min(m // 2 - 1, int(np.floor((mesh_order + hb) * k)))
    if hi < lo:
        raise field_error("mesh_order", "must lie below the average's Nyquist order", mesh_order)
    a = np.zeros(m, dtype=complex)
    a[lo:hi + 1] = 2.0 * spec[lo:hi + 1]
    return np.abs(scipy.fft.ifft(a))


def ensemble_normalised_kurtosis(signals) -> np.ndarray:
    """``N sum (s_j - s̄_j)^4 / ((1/j) sum_{i<=j} sum (s_i - s̄_i)^2)^2`` for every record ``j``
    of a run, in time order (the NA4 / NB4 normalisation; all signals the same length ``N``).

    Parameters
    ----------
    signals : sequence of 1-D arrays, or a 2-D array (records x samples)

    Returns
    -------
    ndarray
        One value per record: its 4th central moment over the squared mean variance of the
        run up to and including it (the first record's value is its own kurtosis).
    """
    s = np.asarray(signals, dtype=np.float64)
    if s.ndim != 2 or s.shape[1] < 2:
        raise field_error("signals", "must be a list of equal-length 1-D signals", f"shape {s.shape}")
    c = s - s.mean(axis=1, keepdims=True)
    m4 = np.mean(c ** 4, axis=1)
    var = np.mean(c * c, axis=1)
    return ensemble_from_moments(m4, var)


def ensemble_from_moments(m4, var) -> np.ndarray:
    """NA4 / NB4 from per-record 4th central moments and variances (time order)."""
    m4 = np.asarray(m4, dtype=np.float64)
    var = np.asarray(var, dtype=np.float64)
    running = np.cumsum(var) / np.arange(1, len(var) + 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return m4 / running ** 2


def na4(residuals) -> np.ndarray:
    """NA4 of every record of a run (residual signals in time order); see
    :func:`ensemble_normalised_kurtosis`. 3 for Gaussian residuals of constant variance;
    grows as damage grows because the variance reference is the run's past."""
    return ensemble_normalised_kurtosis(residuals)


def nb4(envelopes) -> np.ndarray:
    """NB4 of every record of a run (mesh envelopes, :func:`mesh_envelope`, in time order)."""
    return ensemble_normalised_kurtosis(envelopes)


@dataclass(eq=False)
class GearIndicators:
    """Gear indicators of one shaft.

    Attributes
    ----------
    rows : list of dict
        ``indicator, source, value, unit`` (``source`` the shaft for shaft-wide values, the
        mesh for per-mesh values); ``residual.moment4`` / ``residual.variance`` and per mesh
        ``mesh_envelope.moment4`` / ``mesh_envelope.variance`` are the central moments NA4
        and NB4 need over a record history (:func:`ensemble_from_moments`).
    tsa : SynchronousAverage
    regular, residual, difference : ndarray
        The derived signals (unit of the record).
    moments : dict
        ``residual_m4``, ``residual_var`` and per mesh ``<mesh>.envelope_m4/var``: what NA4
        and NB4 of a record history need (:func:`ensemble_from_moments`).
    """

    rows: list
    tsa: SynchronousAverage
    regular: np.ndarray
    residual: np.ndarray
    difference: np.ndarray
    moments: dict = field(default_factory=dict)

    def value(self, indicator: str, source: str | None = None) -> float:
        """The value of one indicator (first row of that name, or of that source)."""
        for r in self.rows:
            if r["indicator"] == indicator and (source is None or r["source"] == source):
                return r["value"]
        raise field_error("indicator", f"must be one of {sorted({r['indicator'] for r in self.rows})}",
                          indicator)

    def to_frame(self):
        """``pandas.DataFrame`` with one row per indicator."""
        import pandas as pd

        return pd.DataFrame(self.rows)

    def plot(self, ax=None):
        """The TSA and its difference signal against shaft angle."""
        from cmtools.analysis._plot import axes, unit_label

        ax = axes(ax)
        a = self.tsa.angle_rev
        ax.plot(a, self.tsa.values, lw=0.7, label="TSA")
        ax.plot(a, self.difference, lw=0.7,
                label=f"difference signal (FM4 {self.value('fm4'):.2f})")
        ax.set_xlabel("shaft angle [rev]")
        ax.set_ylabel(unit_label("amplitude", self.tsa.unit))
        ax.legend(loc="upper right")
        return ax


def gear_indicators(tsa: SynchronousAverage, meshes, *, n_harmonics: int | None = None,
                    n_sidebands: int = 1) -> GearIndicators:
    """Every gear indicator of one shaft's average.

    Parameters
    ----------
    tsa : SynchronousAverage
    meshes : mapping name -> mesh order, or sequence of mesh orders
        Meshes of the gears on this shaft with their orders (tooth counts), e.g.
        ``{"stage2.mesh": 97}``.
    n_harmonics, n_sidebands : int
        As for :func:`cmtools.indicators.difference_signal`.

    Returns
    -------
    GearIndicators
    """
    if not isinstance(meshes, dict):
        meshes = {f"mesh{i + 1}": o for i, o in enumerate(np.atleast_1d(meshes))}
    orders = [float(o) for o in meshes.values()]
    nyq = (len(tsa.values) // 2) / tsa.revolutions_per_average
    for name, o in meshes.items():
        if not 1 < float(o) < nyq:
            raise field_error(f"meshes[{name!r}]", f"must be an order between 1 and the "
                              f"average's Nyquist order {nyq:g}", o)
    reg = regular_signal(tsa, orders, n_harmonics=n_harmonics)
    res = residual_signal(tsa, orders, n_harmonics=n_harmonics)
    dif = difference_signal(tsa, orders, n_harmonics=n_harmonics, n_sidebands=n_sidebands)
    unit = tsa.unit
    src = tsa.shaft
    rows = [
        {"indicator": "rms", "source": src, "value": rms(tsa.values), "unit": unit},
        {"indicator": "crest_factor", "source": src, "value": crest_factor(tsa.values), "unit": "1"},
        {"indicator": "kurtosis", "source": src, "value": kurtosis(tsa.values), "unit": "1"},
        {"indicator": "residual.rms", "source": src, "value": rms(res), "unit": unit},
        {"indicator": "residual.kurtosis", "source": src, "value": kurtosis(res), "unit": "1"},
        {"indicator": "fm4", "source": src, "value": fm4(dif), "unit": "1"},
        {"indicator": "m6a", "source": src, "value": m6a(dif), "unit": "1"},
        {"indicator": "m8a", "source": src, "value": m8a(dif), "unit": "1"},
        {"indicator": "energy_ratio", "source": src, "value": energy_ratio(dif, reg), "unit": "1"},
    ]
    c = res - res.mean()
    moments = {"residual_m4": float(np.mean(c ** 4)), "residual_var": float(np.mean(c * c))}
    rows += [{"indicator": "residual.moment4", "source": src, "value": moments["residual_m4"],
              "unit": f"({unit})^4" if unit else ""},
             {"indicator": "residual.variance", "source": src, "value": moments["residual_var"],
              "unit": f"({unit})^2" if unit else ""}]
    for name, o in meshes.items():
        o = float(o)
        rows += [
            {"indicator": "fm0", "source": name, "value": fm0(tsa, o, n_harmonics), "unit": "1"},
            {"indicator": "sideband_level_factor", "source": name,
             "value": sideband_level_factor(tsa, o), "unit": "1"},
            {"indicator": "sideband_index", "source": name, "value": sideband_index(tsa, o),
             "unit": unit},
        ]
        env = mesh_envelope(tsa, o)
        ce = env - env.mean()
        moments[f"{name}.envelope_m4"] = float(np.mean(ce ** 4))
        moments[f"{name}.envelope_var"] = float(np.mean(ce * ce))
        rows += [{"indicator": "mesh_envelope.moment4", "source": name,
                  "value": moments[f"{name}.envelope_m4"], "unit": f"({unit})^4" if unit else ""},
                 {"indicator": "mesh_envelope.variance", "source": name,
                  "value": moments[f"{name}.envelope_var"], "unit": f"({unit})^2" if unit else ""}]
    return GearIndicators(rows, tsa, reg, res, dif, moments)
