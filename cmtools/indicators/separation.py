"""Vibration separation of the planets of a planetary stage (McFadden's windowing).

A sensor fixed on the ring (or its housing) hears mostly the planet that is passing it. For a
stage with the ring fixed, planet ``p`` sits at carrier angle ``theta_c + psi_p`` (revolutions)
and has turned ``phi = (Z_ring / Z_planet) theta_c`` revolutions relative to the carrier, so
the planet tooth in mesh with the ring is known at every sample. The record is resampled to
uniform carrier angle, weighted by a Hann window centred on each passage of planet ``p``
under the sensor (width ``window_rev`` carrier revolutions, default ``1 / planets``) and
accumulated over the planet's own revolution (``Z_planet`` teeth): a weighted average of all
passages, one per planet. A local planet-tooth fault shows in the average of its planet only.

References
----------
P. D. McFadden, "A technique for calculating the time domain averages of the vibration of the
individual planet gears and the sun gear in an epicyclic gearbox", J. Sound Vib. 144 (1991)
163-172.
P. D. McFadden, I. M. Howard, "The detection of seeded faults in an epicyclic gearbox by
signal averaging of the vibration", ARL Propulsion Report 183 (1990).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cmtools.analysis._checks import as_fs, as_signal
from cmtools.errors import field_error

from ._angle import default_samples_per_rev, resample, shaft_angle
from .gear import gear_indicators
from .tsa import SynchronousAverage

__all__ = ["PlanetSeparation", "vibration_separation"]


@dataclass(eq=False)
class PlanetSeparation:
    """Per-planet averages of a planetary stage.

    Attributes
    ----------
    averages : list of SynchronousAverage
        One per planet, over one planet revolution relative to the carrier (mesh order =
        planet teeth).
    coverage : ndarray
        Fraction of each planet's angle bins that received data.
    planet_teeth : int
    rows : list of dict
        Gear indicators per planet (``source`` = ``<stage>.planet<k>``).
    """

    averages: list
    coverage: np.ndarray
    planet_teeth: int
    rows: list
    stage: str = "stage"

    def values(self, indicator: str = "fm4") -> np.ndarray:
        """One indicator for every planet."""
        return np.array([next(r["value"] for r in self.rows if r["indicator"] == indicator
                              and r["source"] == f"{self.stage}.planet{k + 1}")
                         for k in range(len(self.averages))])

    def located_planet(self, indicator: str = "fm4") -> int:
        """Index (1-based) of the planet with the largest ``indicator``."""
        return int(np.argmax(self.values(indicator))) + 1

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame(self.rows)

    def plot(self, ax=None):
        """Each planet's average against planet angle."""
        from cmtools.analysis._plot import axes, unit_label

        ax = axes(ax)
        fm4 = self.values("fm4")
        step = 4 * max(float(np.std(a.values)) for a in self.averages)
        for k, a in enumerate(self.averages):
            ax.plot(a.angle_rev, a.values - k * step, lw=0.6,
                    label=f"planet {k + 1} (FM4 {fm4[k]:.2f}), offset {-k * step:.3g}")
        ax.set_xlabel("planet angle relative to carrier [rev]")
        ax.set_ylabel(unit_label("separated average (offset per planet)", self.averages[0].unit))
        ax.legend(loc="upper right")
        return ax


def vibration_separation(x, fs, *, ring_teeth: int, planet_teeth: int, planets: int,
                         carrier_ratio: float = 1.0, speed_rpm=None, tacho=None,
                         pulses_per_rev: int = 1, track: dict | None = None,
                         planet_angles_rev=None, sensor_angle_rev: float = 0.0,
                         window_rev: float | None = None, samples_per_tooth: int = 32,
                         stage: str = "stage", unit: str = "",
                         n_sidebands: int = 1) -> PlanetSeparation:
    """Separate the vibration of each planet of a ring-fixed planetary stage.

    Parameters
    ----------
    x : array_like
        Samples of a ring-mounted sensor in ``unit``.
    fs : float
        Sample rate, Hz.
    ring_teeth, planet_teeth, planets : int
        Tooth counts and number of planets.
    carrier_ratio : float
        Carrier speed / reference speed.
    speed_rpm, tacho, pulses_per_rev, track
        Reference-shaft speed, as for :func:`cmtools.indicators.time_synchronous_average`.
    planet_angles_rev : sequence of float, optional
        Planet positions on the carrier, revolutions (default equally spaced from 0).
    sensor_angle_rev : float
        Sensor position in the carrier's angle frame at the record's start, revolutions.
    window_rev : float, optional
        Total width of the Hann window, carrier revolutions (default ``1 / planets``).
    samples_per_tooth : int
        Angular samples per planet tooth of each average.

    Returns
    -------
    PlanetSeparation
        Gear indicators per planet with mesh order ``planet_teeth``.
    """
    x = as_signal(x)
    fs = as_fs(fs)
    for name, v in (("ring_teeth", ring_teeth), ("planet_teeth", planet_teeth), ("planets", planets),
                    ("samples_per_tooth", samples_per_tooth)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise field_error(name, "must be a positive integer", v)
    psi = (np.arange(planets) / planets if planet_angles_rev is None
           else np.asarray(planet_angles_rev, dtype=np.float64))
    if psi.shape != (planets,):
        raise field_error("planet_angles_rev", f"must give {planets} angles", planet_angles_rev)
    w_rev = 1.0 / planets if window_rev is None else float(window_rev)
    if not 0 < w_rev <= 1:
        raise field_error("window_rev", "must be in (0, 1] carrier revolutions", window_rev)
    theta, (i0, _), _ = shaft_angle(x, fs, speed_rpm=speed_rpm, tacho=tacho,
                                    pulses_per_rev=pulses_per_rev, track=track,
                                    ratio=carrier_ratio)
    spr = default_samples_per_rev(theta)
    n = int(np.floor(theta[-1] * spr))
    if theta[-1] < 2:
        raise field_error("x", "must cover at least 2 carrier revolutions", f"{theta[-1]:.3g}")
    values, _ = resample(x, fs, theta, i0, spr, n)
    th = np.arange(n) / spr
    phi = (ring_teeth / planet_teeth) * th              # planet revolutions rel. to the carrier
    m = planet_teeth * samples_per_tooth
    averages, coverage, rows = [], [], []
    for k in range(planets):
        d = (th + psi[k] - sensor_angle_rev + 0.5) % 1.0 - 0.5
        inside = np.abs(d) < w_rev / 2
        w = 0.5 * (1 + np.cos(2 * np.pi * d[inside] / w_rev))
        idx = np.floor((phi[inside] % 1.0) * m).astype(np.int64) % m
        ws = np.bincount(idx, weights=w, minlength=m)
        s = np.bincount(idx, weights=w * values[inside], minlength=m)
        ok = ws > 0
        avg = np.zeros(m)
        avg[ok] = s[ok] / ws[ok]
        if not ok.all():        # fill gaps by periodic linear interpolation
            j = np.flatnonzero(ok)
            avg[~ok] = np.interp(np.flatnonzero(~ok), j, avg[ok], period=m)
        coverage.append(ok.mean())
        passes = int(np.count_nonzero(np.diff(inside.astype(np.int8)) == 1))
        sa = SynchronousAverage(avg, m, max(passes, 1), 1, float("nan"), float(np.std(values)),
                                f"{stage}.planet{k + 1}", unit)
        averages.append(sa)
        g = gear_indicators(sa, {f"{stage}.planet{k + 1}.ring_mesh": planet_teeth},
                            n_sidebands=n_sidebands)
        for r in g.rows:
            rows.append({**r, "source": f"{stage}.planet{k + 1}"})
    return PlanetSeparation(averages, np.asarray(coverage), planet_teeth, rows, stage)
