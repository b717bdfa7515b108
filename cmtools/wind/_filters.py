"""Aerodynamic filters of seed 003: spatial H1(s) (eq 8) and rotational sampling H2(s) (eq 9).

Discretisation: the bilinear (Tustin) transform, pre-warped at a stated frequency.
Why bilinear and not ZOH: the filters act on a continuous, band-limited wind signal (not a
staircase), H2 is bi-proper (direct feed-through, high-frequency gain 1.024) which ZOH
turns into a half-sample delay, and Tustin maps the stable half-plane onto the unit disc
with the exact DC gain (1 here) and no aliasing of the frequency response. Pre-warping
makes the discrete response exact at the chosen frequency (H2: the rotor nP frequency
``omega_r``, where its resonance sits; H1: the spatial corner ``sqrt(2)/b``). At the wind
sample rates used (>= 20 Hz against a 0.9 Hz resonance) the remaining warping is < 0.1 %.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

__all__ = ["spatial_filter_ba", "rotational_sampling_ba", "bilinear_prewarped",
           "spatial_filter_response", "rotational_sampling_response"]


def spatial_filter_ba(b_s, a=0.55):
    """Continuous H1(s) = (sqrt2 + b s) / ((sqrt2 + sqrt(a) b s)(1 + b s / sqrt(a))).

    Parameters
    ----------
    b_s : float
        ``b = gamma R / U``, s.
    a : float
        Dimensionless filter constant (0.55 in seed 003).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Numerator and denominator polynomial coefficients in s (highest power first).
    """
    sa = np.sqrt(a)
    num = np.array([b_s, np.sqrt(2.0)])
    den = np.polymul([sa * b_s, np.sqrt(2.0)], [b_s / sa, 1.0])
    return num, den


def rotational_sampling_ba(omega_r_rad_s, omega_d_rad_s):
    """Continuous H2(s) = (wr^2 + wd^2)(s + wr)^2 / (wr^2 ((s + wd)^2 + wr^2)) (seed 003 eq 9).

    Parameters
    ----------
    omega_r_rad_s : float
        Rotational sampling frequency ``2 pi n N / 60`` (rotor nP), rad/s.
    omega_d_rad_s : float
        Rotor damping factor, rad/s.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Numerator and denominator coefficients in s.
    """
    wr, wd = omega_r_rad_s, omega_d_rad_s
    g = (wr**2 + wd**2) / wr**2
    num = g * np.polymul([1.0, wr], [1.0, wr])
    den = np.array([1.0, 2.0 * wd, wd**2 + wr**2])
    return num, den


def bilinear_prewarped(num, den, fs_hz, warp_rad_s):
    """Tustin transform of ``num/den`` exact at ``warp_rad_s`` (rad/s); returns (b, a) in z."""
    w = float(warp_rad_s)
    if w <= 0 or w * 0.5 / fs_hz >= np.pi / 2:
        return signal.bilinear(num, den, fs=fs_hz)
    fs_eff = w / (2.0 * np.tan(w / (2.0 * fs_hz)))
    return signal.bilinear(num, den, fs=fs_eff)


def _response(num, den, fs_hz, warp, frequency_hz):
    b, a = bilinear_prewarped(num, den, fs_hz, warp)
    _, h = signal.freqz(b, a, worN=np.asarray(frequency_hz, dtype=float), fs=fs_hz)
    return h


def spatial_filter_response(frequency_hz, fs_hz, b_s, a=0.55):
    """Complex response of the discretised H1 at ``frequency_hz`` (Hz) for sample rate ``fs_hz``."""
    num, den = spatial_filter_ba(b_s, a)
    return _response(num, den, fs_hz, np.sqrt(2.0) / b_s, frequency_hz)


def rotational_sampling_response(frequency_hz, fs_hz, omega_r_rad_s, omega_d_rad_s):
    """Complex response of the discretised H2 at ``frequency_hz`` (Hz) for sample rate ``fs_hz``."""
    num, den = rotational_sampling_ba(omega_r_rad_s, omega_d_rad_s)
    return _response(num, den, fs_hz, omega_r_rad_s, frequency_hz)


def apply_filter(num, den, fs_hz, warp_rad_s, x):
    """Filter ``x`` with the discretised filter, started in steady state at ``x[0]``."""
    b, a = bilinear_prewarped(num, den, fs_hz, warp_rad_s)
    zi = signal.lfilter_zi(b, a) * x[0]
    y, _ = signal.lfilter(b, a, x, zi=zi)
    return y
