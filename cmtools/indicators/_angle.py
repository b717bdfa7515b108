"""Shaft angle of every sample and fast resampling to uniform angle (private).

The angle comes from :mod:`cmtools.analysis.orders` (speed integration, tacho pulses with
PCHIP, or a tracked line); the resampling here is local cubic convolution (Keys 1981,
``a = -0.5``) instead of a global cubic spline, so a 10-minute 25.6 kHz channel resamples
in a few passes over memory (the spline solve was 5x one FFT of the record).
"""

from __future__ import annotations

import numpy as np

from cmtools.analysis.orders import _angle_of_time, speed_from_signal
from cmtools.errors import field_error

_CHUNK = 1 << 20


def shaft_angle(x, fs, *, speed_rpm=None, tacho=None, pulses_per_rev=1, track=None,
                ratio: float = 1.0):
    """Angle of the monitored shaft (revolutions) at every sample, its usable sample range
    ``(i0, i1)`` and the reference shaft's :class:`SpeedProfile`."""
    given = sum(v is not None for v in (speed_rpm, tacho, track))
    if given != 1:
        raise field_error("speed_rpm", "give exactly one of speed_rpm, tacho and track",
                          f"{given} given")
    if tacho is not None and np.shape(tacho) != np.shape(x):
        raise field_error("tacho", f"must have the record's length {len(x)}", np.shape(tacho))
    if track is not None:
        speed_rpm = speed_from_signal(x, fs, **track)
    theta, (i0, i1), prof = _angle_of_time(len(x), fs, speed_rpm, tacho, pulses_per_rev)
    th = theta[i0:i1] * float(ratio)
    if np.any(np.diff(th) <= 0):
        raise field_error("speed_rpm", "must give a strictly increasing shaft angle",
                          "a stop or reversal")
    return th - th[0], (i0, i1), prof


def cubic_at(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Keys cubic-convolution interpolation of ``x`` at fractional sample positions ``u``
    (ends held)."""
    n = len(x)
    xp = np.empty(n + 3)
    xp[1:n + 1] = x
    xp[0], xp[n + 1], xp[n + 2] = x[0], x[-1], x[-1]
    out = np.empty(len(u))
    for s0 in range(0, len(u), _CHUNK):
        uu = np.clip(u[s0:s0 + _CHUNK], 0.0, n - 1.0)
        i = uu.astype(np.int64)             # floor (uu >= 0); xp[i + 1] is x[i]
        s = uu - i
        s2 = s * s
        s3 = s2 * s
        acc = xp[i] * (s2 - 0.5 * (s3 + s))
        acc += xp[i + 1] * (1.5 * s3 - 2.5 * s2 + 1.0)
        acc += xp[i + 2] * (2.0 * s2 + 0.5 * s - 1.5 * s3)
        acc += xp[i + 3] * (0.5 * (s3 - s2))
        out[s0:s0 + _CHUNK] = acc
    return out


def resample(x: np.ndarray, fs: float, theta_rev: np.ndarray, i0: int, samples_per_rev: int,
             n_samples: int) -> tuple[np.ndarray, np.ndarray]:
    """``n_samples`` samples of ``x`` at uniform angle steps ``1/samples_per_rev`` rev from the
    angle's start; returns ``(values, time_s)``."""
    grid = np.arange(n_samples) / samples_per_rev
    d = np.diff(theta_rev)
    if np.allclose(d, d[0], rtol=1e-12, atol=0):      # constant speed: angle is linear
        pos = i0 + grid / d[0]
    else:
        pos = i0 + np.interp(grid, theta_rev, np.arange(len(theta_rev), dtype=np.float64))
    return cubic_at(x, pos), pos / fs


def default_samples_per_rev(theta_rev: np.ndarray) -> int:
    """Power of two at or above the time-domain samples per revolution at the lowest speed
    (no content below the record's Nyquist frequency is lost)."""
    per = 1.0 / np.min(np.diff(theta_rev))
    return int(2 ** np.ceil(np.log2(max(per, 4.0))))
