"""Deterministic wind components: ramp (seed 003 eq 2) and 1 - cos gust (eq 3)."""

from __future__ import annotations

import numpy as np

__all__ = ["ramp", "gust"]


def ramp(t_s, amplitude_m_s, start_s, stop_s, *, hold=True):
    """Ramp component ``u_r(t)`` (seed 003 eq 2).

    Zero before ``start_s``, rising linearly to ``amplitude_m_s`` at ``stop_s``. Eq 2 as
    printed drops back to 0 after ``stop_s`` -- a step of ``-Ar`` in the wind, which no
    atmosphere produces and which the paper's Fig. 5a (ramp reaching 4 m/s) does not show.
    ``hold=True`` (default, the physically sound form, as in Anderson & Bose's ramp model)
    holds the amplitude after ``stop_s``; ``hold=False`` reproduces the printed equation.

    Parameters
    ----------
    t_s : array_like
        Times, s.
    amplitude_m_s : float
        Ramp amplitude Ar, m/s.
    start_s, stop_s : float
        Start Ti and stop Ts of the ramp, s.
    hold : bool
        Keep ``Ar`` after ``stop_s`` (True) or return to 0 (printed eq 2).

    Returns
    -------
    numpy.ndarray
        Ramp speed, m/s.
    """
    t = np.asarray(t_s, dtype=float)
    x = np.clip((t - start_s) / (stop_s - start_s), 0.0, 1.0) * amplitude_m_s
    if not hold:
        x = np.where(t > stop_s, 0.0, x)
    return x


def gust(t_s, amplitude_m_s, start_s, stop_s):
    """1 - cos gust ``u_g(t) = Ag/2 (1 - cos(2 pi (t - Ti)/(Ts - Ti)))`` on ``[Ti, Ts]`` (eq 3).

    Parameters
    ----------
    t_s : array_like
        Times, s.
    amplitude_m_s : float
        Gust amplitude Ag (peak of the gust), m/s.
    start_s, stop_s : float
        Gust start Ti and stop Ts, s. Gust frequency ``1/(Ts - Ti)`` Hz.

    Returns
    -------
    numpy.ndarray
        Gust speed, m/s (zero outside ``[Ti, Ts]``).
    """
    t = np.asarray(t_s, dtype=float)
    inside = (t >= start_s) & (t <= stop_s)
    g = 0.5 * amplitude_m_s * (1.0 - np.cos(2.0 * np.pi * (t - start_s) / (stop_s - start_s)))
    return np.where(inside, g, 0.0)
