"""Time-varying gear mesh stiffness waveforms and planet mesh phasing.

A waveform is a periodic function of the mesh phase ``p`` (in mesh periods, cycles), with
``k(t) = waveform(f_mesh t - delay)``. Two kinds:

* rectangular (from the contact ratio ``eps``, 1 < eps < 2): in each mesh period two tooth
  pairs carry load for the fraction ``eps - 1`` (phase ``0 <= p < eps - 1``, starting when a
  new pair enters) and one pair for the rest; ``ratio = k_double / k_single``; the mean over
  a period is the given mean stiffness;
* Fourier series: ``k(p) = k_mean + sum_h A_h cos(2 pi h p + phi_h)``.

Planet phasing (Parker & Lin 2004): planet ``i`` at carrier angle ``theta_i`` (rad, measured
from planet 1 in the direction of carrier rotation relative to the sun) meets the same
sun-planet mesh state ``gamma_s,i = frac(Z_sun theta_i / 2 pi)`` mesh periods after planet 1,
and the ring-planet state ``gamma_r,i = frac(Z_ring theta_i / 2 pi)`` periods after it:
``k_sp,i(t) = k_sp(f_m t - gamma_s,i)``. For the opposite rotation sense the delays become
``1 - gamma`` (i.e. advances). Equally spaced planets with ``Z / n_planets`` integer are in
phase (all delays 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cmtools.errors import field_error

__all__ = ["MeshStiffness", "rectangular_mesh_stiffness", "fourier_mesh_stiffness",
           "planet_mesh_phases"]


@dataclass(frozen=True)
class MeshStiffness:
    """Periodic mesh stiffness waveform.

    Parameters
    ----------
    mean_n_m : float
        Mean mesh stiffness over a period, N/m.
    kind : {"rectangular", "fourier", "constant"}
        Waveform type.
    duty : float
        Rectangular: fraction of the period with two pairs in contact (``eps - 1``).
    high_n_m, low_n_m : float
        Rectangular: double- and single-contact stiffness, N/m.
    amplitudes_n_m : numpy.ndarray
        Fourier: harmonic amplitudes ``A_1..A_H``, N/m.
    phases_rad : numpy.ndarray
        Fourier: harmonic phases ``phi_1..phi_H``, rad.
    contact_ratio : float or None
        Contact ratio used to build a rectangular wave (informational).
    """

    mean_n_m: float
    kind: str = "constant"
    duty: float = 0.0
    high_n_m: float = 0.0
    low_n_m: float = 0.0
    amplitudes_n_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    phases_rad: np.ndarray = field(default_factory=lambda: np.zeros(0))
    contact_ratio: float | None = None

    def __call__(self, phase_cycles):
        """Stiffness (N/m) at mesh phase ``phase_cycles`` (mesh periods; any real value)."""
        p = np.mod(np.asarray(phase_cycles, dtype=float), 1.0)
        if self.kind == "rectangular":
            return np.where(p < self.duty, self.high_n_m, self.low_n_m)
        out = np.full(p.shape, float(self.mean_n_m))
        for h, (a, ph) in enumerate(zip(self.amplitudes_n_m, self.phases_rad), start=1):
            out = out + a * np.cos(2.0 * np.pi * h * p + ph)
        return out

    def harmonic_amplitudes(self, n_max: int = 10) -> np.ndarray:
        """One-sided amplitudes |k_h| of harmonics 1..n_max of the waveform, N/m.

        Rectangular wave of duty ``d`` and step ``dk = high - low``:
        ``|k_h| = 2 dk |sin(pi h d)| / (pi h)``.
        """
        h = np.arange(1, n_max + 1)
        if self.kind == "rectangular":
            dk = self.high_n_m - self.low_n_m
            return 2.0 * abs(dk) * np.abs(np.sin(np.pi * h * self.duty)) / (np.pi * h)
        out = np.zeros(n_max)
        m = min(n_max, len(self.amplitudes_n_m))
        out[:m] = np.abs(self.amplitudes_n_m[:m])
        return out

    def significant_harmonics(self, n_max: int = 10, rel_threshold: float = 0.05):
        """Harmonic orders whose amplitude is at least ``rel_threshold`` of the largest.

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            Orders (1-based ints) and their amplitudes, N/m. Empty for a constant mesh.
        """
        amp = self.harmonic_amplitudes(n_max)
        if amp.size == 0 or amp.max() == 0:
            return np.zeros(0, int), np.zeros(0)
        keep = amp >= rel_threshold * amp.max()
        return np.nonzero(keep)[0] + 1, amp[keep]

    @property
    def peak_to_peak_n_m(self) -> float:
        """Peak-to-peak stiffness variation, N/m (sampled for Fourier series)."""
        if self.kind == "rectangular":
            return abs(self.high_n_m - self.low_n_m)
        k = self(np.linspace(0, 1, 4097))
        return float(k.max() - k.min())

    def truncated(self, n_harmonics: int) -> "MeshStiffness":
        """Fourier series of this waveform truncated to ``n_harmonics`` (same mean), smooth.

        A rectangle high on ``[0, d)`` has ``k_h = 2 dk sin(pi h d)/(pi h)`` at phase
        ``-pi h d``: ``k(p) = mean + sum_h k_h cos(2 pi h p - pi h d)``.
        """
        h = np.arange(1, n_harmonics + 1)
        if self.kind == "rectangular":
            dk = self.high_n_m - self.low_n_m
            amps = 2.0 * dk * np.sin(np.pi * h * self.duty) / (np.pi * h)
            phases = -np.pi * h * self.duty
        elif self.kind == "fourier":
            m = min(n_harmonics, len(self.amplitudes_n_m))
            amps, phases = self.amplitudes_n_m[:m], self.phases_rad[:m]
        else:
            return self
        return MeshStiffness(mean_n_m=self.mean_n_m, kind="fourier", amplitudes_n_m=amps,
                             phases_rad=phases, contact_ratio=self.contact_ratio)

    def table(self, n: int = 4096) -> np.ndarray:
        """``n`` samples of ``k - mean`` over one period at phases ``j/n``, N/m."""
        return self(np.arange(n) / n) - self.mean_n_m


def rectangular_mesh_stiffness(mean_n_m: float, contact_ratio: float,
                               stiffness_ratio: float = 1.5) -> MeshStiffness:
    """Rectangular wave from the contact ratio.

    Parameters
    ----------
    mean_n_m : float
        Mean mesh stiffness, N/m.
    contact_ratio : float
        Transverse contact ratio eps, 1 < eps < 2 (dimensionless).
    stiffness_ratio : float
        Double- over single-contact stiffness, >= 1 (dimensionless). 1.5 is typical of
        spur gears (the double-contact zone is near the tooth tips where pairs are softer).

    Returns
    -------
    MeshStiffness
        ``duty = eps - 1``, ``low = mean / (1 + duty (ratio - 1))``, ``high = ratio * low``.
    """
    if not mean_n_m > 0:
        raise field_error("mean_n_m", "must be positive", mean_n_m)
    if not 1.0 < contact_ratio < 2.0:
        raise field_error("contact_ratio", "must be in (1, 2)", contact_ratio)
    if not stiffness_ratio >= 1.0:
        raise field_error("stiffness_ratio", "must be >= 1", stiffness_ratio)
    d = contact_ratio - 1.0
    low = mean_n_m / (1.0 + d * (stiffness_ratio - 1.0))
    return MeshStiffness(mean_n_m=float(mean_n_m), kind="rectangular", duty=d,
                         high_n_m=stiffness_ratio * low, low_n_m=low,
                         contact_ratio=float(contact_ratio))


def fourier_mesh_stiffness(mean_n_m: float, amplitudes_n_m, phases_rad=None) -> MeshStiffness:
    """Fourier-series waveform ``k_mean + sum_h A_h cos(2 pi h p + phi_h)``.

    Parameters
    ----------
    mean_n_m : float
        Mean stiffness, N/m.
    amplitudes_n_m : array_like
        Harmonic amplitudes A_1..A_H, N/m. ``sum |A_h| < mean`` keeps k(t) > 0.
    phases_rad : array_like, optional
        Harmonic phases, rad (default 0).
    """
    a = np.atleast_1d(np.asarray(amplitudes_n_m, float))
    ph = np.zeros_like(a) if phases_rad is None else np.atleast_1d(np.asarray(phases_rad, float))
    if ph.shape != a.shape:
        raise field_error("phases_rad", f"must have {a.size} values", ph.size)
    if not mean_n_m > 0:
        raise field_error("mean_n_m", "must be positive", mean_n_m)
    if np.abs(a).sum() >= mean_n_m:
        raise field_error("amplitudes_n_m", "must sum (in magnitude) to less than the mean",
                          float(np.abs(a).sum()))
    return MeshStiffness(mean_n_m=float(mean_n_m), kind="fourier", amplitudes_n_m=a,
                         phases_rad=ph)


def planet_mesh_phases(z_sun: int, z_ring: int, planet_angles_rad):
    """Mesh delays of each planet relative to planet 1, in mesh periods (cycles in [0, 1)).

    Parameters
    ----------
    z_sun, z_ring : int
        Tooth numbers of sun and ring.
    planet_angles_rad : array_like or int
        Angular positions theta_i of the planets, rad (planet 1 at 0); an int ``n`` means
        ``n`` equally spaced planets.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``gamma_s = frac(Z_sun theta / 2 pi)`` and ``gamma_r = frac(Z_ring theta / 2 pi)``.
    """
    if np.ndim(planet_angles_rad) == 0:
        n = int(planet_angles_rad)
        theta = 2.0 * np.pi * np.arange(n) / n
    else:
        theta = np.asarray(planet_angles_rad, float)
    cyc = theta / (2.0 * np.pi)
    gs = np.mod(z_sun * cyc, 1.0)
    gr = np.mod(z_ring * cyc, 1.0)
    # snap values within 1e-12 of 1 (rounding of equally spaced angles) to 0
    gs[np.isclose(gs, 1.0, atol=1e-12) | np.isclose(gs, 0.0, atol=1e-12)] = 0.0
    gr[np.isclose(gr, 1.0, atol=1e-12) | np.isclose(gr, 0.0, atol=1e-12)] = 0.0
    return gs, gr
