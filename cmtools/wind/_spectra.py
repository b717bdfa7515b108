"""Turbulence spectra (seed 003 eqs 4 and 6) and Shinozuka synthesis (eq 7).

Both spectra are one-sided in frequency (Hz): ``integral_0^inf S(f) df = sigma**2``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["kaimal_psd", "von_karman_psd", "turbulence_psd", "shinozuka"]


def kaimal_psd(frequency_hz, sigma_m_s, length_scale_m, mean_speed_m_s):
    """Kaimal one-sided PSD of the longitudinal wind speed (seed 003 eq 4).

    ``S(f) = sigma**2 * (4 L/U) / (1 + 6 f L/U)**(5/3)``

    Parameters
    ----------
    frequency_hz : array_like
        Frequencies, Hz (>= 0).
    sigma_m_s : float
        Standard deviation of the turbulence, m/s.
    length_scale_m : float
        Kaimal length scale L1, m.
    mean_speed_m_s : float
        Mean wind speed U, m/s.

    Returns
    -------
    numpy.ndarray
        PSD, (m/s)**2/Hz.
    """
    f = np.asarray(frequency_hz, dtype=float)
    tl = length_scale_m / mean_speed_m_s
    return sigma_m_s**2 * 4.0 * tl / (1.0 + 6.0 * f * tl) ** (5.0 / 3.0)


def von_karman_psd(frequency_hz, sigma_m_s, length_scale_m, mean_speed_m_s):
    """von Karman one-sided PSD of the longitudinal wind speed (seed 003 eq 6).

    ``S(f) = sigma**2 * (4 L/U) / (1 + 70.8 (f L/U)**2)**(5/6)``

    Parameters
    ----------
    frequency_hz : array_like
        Frequencies, Hz (>= 0).
    sigma_m_s : float
        Standard deviation of the turbulence, m/s.
    length_scale_m : float
        von Karman length scale L2, m.
    mean_speed_m_s : float
        Mean wind speed U, m/s.

    Returns
    -------
    numpy.ndarray
        PSD, (m/s)**2/Hz.
    """
    f = np.asarray(frequency_hz, dtype=float)
    tl = length_scale_m / mean_speed_m_s
    return sigma_m_s**2 * 4.0 * tl / (1.0 + 70.8 * (f * tl) ** 2) ** (5.0 / 6.0)


def turbulence_psd(spectrum, frequency_hz, sigma_m_s, length_scale_m, mean_speed_m_s):
    """Dispatch to :func:`von_karman_psd` or :func:`kaimal_psd` by name (Hz in, (m/s)^2/Hz out)."""
    if spectrum == "von_karman":
        return von_karman_psd(frequency_hz, sigma_m_s, length_scale_m, mean_speed_m_s)
    if spectrum == "kaimal":
        return kaimal_psd(frequency_hz, sigma_m_s, length_scale_m, mean_speed_m_s)
    raise ValueError(f"unknown spectrum {spectrum!r}")


def _bins(f_min_hz, f_max_hz, n, spacing):
    if spacing == "log":
        return np.geomspace(f_min_hz, f_max_hz, n + 1)
    return np.linspace(f_min_hz, f_max_hz, n + 1)


def shinozuka(psd, t_s, rng, *, f_min_hz, f_max_hz, n_components, spacing="log",
              block=2048):
    """Gaussian stationary process with one-sided PSD ``psd`` by the Shinozuka method.

    ``u(t) = sum_n sqrt(2 S(f_n) df_n) cos(2 pi f_n t + phi_n)`` (seed 003 eq 7), with
    ``phi_n ~ U(0, 2 pi)`` and each frequency ``f_n`` drawn uniformly inside its bin
    ``[f_lo, f_hi)`` of width ``df_n``. The frequency jitter keeps the sum from repeating
    with period ``1/df`` and makes the ensemble-average PSD equal to ``S(f)`` itself inside
    ``[f_min, f_max]`` (not a comb); the ensemble variance is ``sum S(f_n) df_n``.

    Parameters
    ----------
    psd : callable
        ``psd(f_hz) -> (m/s)**2/Hz``, one-sided.
    t_s : numpy.ndarray
        Times, s.
    rng : numpy.random.Generator
        Random source (phases first, then frequency jitter).
    f_min_hz, f_max_hz : float
        Frequency range of the components, Hz.
    n_components : int
        Number of cosines.
    spacing : {"log", "linear"}
        Bin spacing. ``"log"`` resolves five decades with few components.
    block : int
        Number of time samples evaluated at once (memory ``block * n_components`` floats).

    Returns
    -------
    numpy.ndarray
        The process at ``t_s``, m/s.
    """
    edges = _bins(f_min_hz, f_max_hz, n_components, spacing)
    df = np.diff(edges)
    phases = rng.uniform(0.0, 2.0 * np.pi, n_components)
    f = edges[:-1] + df * rng.uniform(0.0, 1.0, n_components)
    amp = np.sqrt(2.0 * psd(f) * df)
    w = 2.0 * np.pi * f
    t_s = np.asarray(t_s, dtype=float)
    out = np.empty(t_s.shape, dtype=float)
    flat_t, flat_o = t_s.reshape(-1), out.reshape(-1)
    for i in range(0, flat_t.size, block):
        tt = flat_t[i:i + block]
        flat_o[i:i + block] = np.cos(np.multiply.outer(tt, w) + phases) @ amp
    return out
