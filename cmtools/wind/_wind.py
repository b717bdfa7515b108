"""Hub wind time series: ``wind_speed(spec, t, seed) -> WindResult`` (seed 003 eqs 1-9)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cmtools.errors import field_error
from cmtools.wind import _filters
from cmtools.wind._deterministic import gust, ramp
from cmtools.wind._spec import WindSpec
from cmtools.wind._spectra import shinozuka, turbulence_psd

__all__ = ["WindResult", "wind_speed", "time_grid"]


@dataclass
class WindResult:
    """Wind speed at the hub and its components, all in m/s on ``t_s`` (s).

    Attributes
    ----------
    t_s : numpy.ndarray
        Times, s (uniform).
    mean, ramp, gust, turbulence : numpy.ndarray
        Components of eq 1 at the hub (``mean`` is constant U), m/s.
    turbulence_filtered : numpy.ndarray
        Turbulence after the spatial H1 and rotational sampling H2 filters, m/s.
    speed : numpy.ndarray
        Effective rotor wind speed used for the aerodynamic torque, m/s.
    spec : WindSpec
        The settings.
    seed : int
        Seed of the random phases and frequencies.
    f_max_hz : float
        Highest Shinozuka frequency actually used, Hz.
    """

    t_s: np.ndarray
    mean: np.ndarray
    ramp: np.ndarray
    gust: np.ndarray
    turbulence: np.ndarray
    turbulence_filtered: np.ndarray
    speed: np.ndarray
    spec: WindSpec
    seed: int
    f_max_hz: float

    @property
    def hub_speed(self) -> np.ndarray:
        """Unfiltered hub wind ``U + u_r + u_g + u_t`` (eq 1), m/s."""
        return self.mean + self.ramp + self.gust + self.turbulence

    def to_frame(self):
        """pandas DataFrame indexed by time (s) with one column per component (m/s)."""
        import pandas as pd

        return pd.DataFrame({"ramp_m_s": self.ramp, "gust_m_s": self.gust,
                             "turbulence_m_s": self.turbulence,
                             "turbulence_filtered_m_s": self.turbulence_filtered,
                             "hub_speed_m_s": self.hub_speed, "speed_m_s": self.speed},
                            index=pd.Index(self.t_s, name="time_s"))

    def plot(self, ax=None):
        """Plot hub and effective wind speed with the ramp and gust components."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(8, 3.5))
        ax.plot(self.t_s, self.hub_speed, lw=0.8, label="hub wind (eq 1)")
        ax.plot(self.t_s, self.speed, lw=1.0, label="effective (after H1, H2)")
        ax.plot(self.t_s, self.mean + self.ramp, "--", lw=0.8, label="mean + ramp")
        ax.plot(self.t_s, self.mean + self.gust, ":", lw=0.8, label="mean + gust")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("wind speed (m/s)")
        ax.legend(loc="upper left", fontsize=8)
        return ax


def time_grid(duration_s: float, fs_hz: float) -> np.ndarray:
    """Uniform times ``k / fs`` for ``0 <= k < round(duration * fs)``, s."""
    if not duration_s > 0:
        raise field_error("duration_s", "must be positive", duration_s)
    if not fs_hz > 0:
        raise field_error("fs_hz", "must be positive", fs_hz)
    return np.arange(int(round(duration_s * fs_hz))) / fs_hz


def wind_speed(spec: WindSpec, t, seed: int) -> WindResult:
    """Wind speed at the hub and the effective rotor wind (seed 003 eqs 1-9).

    ``u = U + u_r + u_g + H2(H1(u_t))``: the turbulence ``u_t`` (Shinozuka, eq 7) goes
    through the spatial filter H1 (eq 8) and the rotational-sampling filter H2 (eq 9), both
    discretised by the pre-warped bilinear transform and started in steady state. The ramp
    and gust are coherent over the rotor and are not filtered unless
    ``spec.filter_deterministic`` (then the whole ``U + u_r + u_g + u_t`` is filtered, the
    paper's literal order).

    Parameters
    ----------
    spec : WindSpec
        Wind settings.
    t : array_like
        Uniform times, s (at least 2 samples; the sample rate sets the filters' discretisation).
    seed : int
        Seed of ``numpy.random.default_rng``; the same seed gives bit-identical output.

    Returns
    -------
    WindResult
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise field_error("t", "must be a 1-D array of at least 2 times", t.shape)
    dt = np.diff(t)
    if not (dt.min() > 0 and np.allclose(dt, dt[0], rtol=1e-9, atol=0)):
        raise field_error("t", "must be uniformly spaced and increasing",
                          f"steps {dt.min()}..{dt.max()}")
    fs = 1.0 / dt[0]
    rng = np.random.default_rng(seed)
    mean = np.full_like(t, spec.mean_speed_m_s)
    u_r = ramp(t, spec.ramp_amplitude_m_s, spec.ramp_start_s, spec.ramp_stop_s,
               hold=spec.ramp_hold)
    u_g = gust(t, spec.gust_amplitude_m_s, spec.gust_start_s, spec.gust_stop_s)
    f_max = min(spec.f_max_hz, 0.45 * fs)
    if spec.spectrum == "none" or spec.turbulence_intensity == 0:
        u_t = np.zeros_like(t)
    else:
        sigma, L, U = spec.sigma_m_s, spec.length_scale_m, spec.mean_speed_m_s

        def psd(f):
            return turbulence_psd(spec.spectrum, f, sigma, L, U)

        u_t = shinozuka(psd, t, rng, f_min_hz=spec.f_min_hz, f_max_hz=f_max,
                        n_components=spec.n_components, spacing=spec.spacing)
    h1 = _filters.spatial_filter_ba(spec.spatial_b_s, spec.spatial_a)
    h2 = _filters.rotational_sampling_ba(spec.omega_r_rad_s, spec.rotor_damping_rad_s)

    def filt(x):
        x = _filters.apply_filter(*h1, fs, np.sqrt(2.0) / spec.spatial_b_s, x)
        return _filters.apply_filter(*h2, fs, spec.omega_r_rad_s, x)

    if spec.filter_deterministic:
        speed = filt(mean + u_r + u_g + u_t)
        u_tf = speed - mean - u_r - u_g
    else:
        u_tf = filt(u_t)
        speed = mean + u_r + u_g + u_tf
    return WindResult(t_s=t, mean=mean, ramp=u_r, gust=u_g, turbulence=u_t,
                      turbulence_filtered=u_tf, speed=speed, spec=spec, seed=seed,
                      f_max_hz=f_max)
