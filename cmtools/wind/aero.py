"""Aerodynamic rotor torque ``T_R = rho pi R^2 u^3 Cp(lambda, beta) / (2 omega_R)`` (seed 003 eq 13).

The power coefficient (seed 003 eq 11, the classic empirical form of Anderson & Bose /
Heier) is ``Cp = 0.5 (lam - 0.022 beta^2 - 5.6) exp(-0.17 lam)``. Two readings of ``lam``:

``"mph"`` (default)
    ``lam = (3600/1609) * omega R / u`` -- the formula was fitted with the wind in mph
    against the tip speed in m/s. Cp peaks at 0.41 near u = 11.5 m/s at 18 rpm, stays
    positive up to 21.0 m/s and the Table 1 wind gives a torque from 4e4 N m (6 m/s) to
    about 8e5 N m at the gust peak (~17 m/s): the 1e6 N m scale of the paper's Fig. 5d.
``"si"``
    ``lam = omega R / u`` as eq 12 prints it: Cp < 0 above 9.28 m/s, so the Table 1 gust
    would drive the rotor backwards with about -3e6 N m; the paper's Fig. 5d shows a
    positive torque of order 1e6 N m, so this reading does not reproduce the paper.

Outside the formula's range (Cp < 0) the driving torque is clipped to 0 with a warning
(a stalled rotor does not motor the drivetrain); the clipped samples are flagged.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import RegularGridInterpolator

from cmtools.errors import field_error

__all__ = ["MPH_SCALE", "cp_empirical", "CpTable", "AeroTorque", "aero_torque",
           "tip_speed_ratio"]

#: m/s to mph factor of the legacy empirical Cp (3600 s/h / 1609 m/mile)
MPH_SCALE = 3600.0 / 1609.0


class CpWarning(UserWarning):
    """The power coefficient left its valid range; the torque was clipped."""


def tip_speed_ratio(wind_speed_m_s, rotor_speed_rpm, radius_m):
    """lambda = omega_R R / u (seed 003 eq 12), dimensionless; speed in rpm, R in m, u in m/s."""
    omega = 2.0 * math.pi * rotor_speed_rpm / 60.0
    return omega * radius_m / np.asarray(wind_speed_m_s, dtype=float)


def cp_empirical(tsr, pitch_deg, *, reading="mph"):
    """Empirical power coefficient of seed 003 eq 11 (raw: may be negative).

    Parameters
    ----------
    tsr : array_like
        Tip speed ratio omega R / u (eq 12), dimensionless.
    pitch_deg : float or array_like
        Pitch angle beta, degrees.
    reading : {"mph", "si"}
        ``"mph"`` multiplies ``tsr`` by 3600/1609 before eq 11 (see module notes).

    Returns
    -------
    numpy.ndarray
        Cp, dimensionless.
    """
    lam = np.asarray(tsr, dtype=float)
    if reading == "mph":
        lam = lam * MPH_SCALE
    elif reading != "si":
        raise field_error("cp.reading", "must be 'mph' or 'si'", reading)
    beta = np.asarray(pitch_deg, dtype=float)
    return 0.5 * (lam - 0.022 * beta**2 - 5.6) * np.exp(-0.17 * lam)


@dataclass(frozen=True)
class CpTable:
    """Tabulated Cp(lambda, beta), linearly interpolated.

    Parameters
    ----------
    tsr : numpy.ndarray
        Increasing tip speed ratios omega R / u, dimensionless.
    pitch_deg : numpy.ndarray
        Increasing pitch angles, degrees (a single value is allowed).
    cp : numpy.ndarray
        Values, shape ``(len(tsr), len(pitch_deg))``, dimensionless.

    Notes
    -----
    Queries outside the table are clamped to its edges with a :class:`CpWarning`.
    """

    tsr: np.ndarray
    pitch_deg: np.ndarray
    cp: np.ndarray

    def __post_init__(self):
        tsr = np.asarray(self.tsr, float)
        pitch = np.atleast_1d(np.asarray(self.pitch_deg, float))
        cp = np.asarray(self.cp, float).reshape(tsr.size, pitch.size)
        if tsr.size < 2 or np.any(np.diff(tsr) <= 0):
            raise field_error("cp_table.tsr", "must increase with at least 2 values", tsr)
        if np.any(np.diff(pitch) <= 0):
            raise field_error("cp_table.pitch_deg", "must increase", pitch)
        object.__setattr__(self, "tsr", tsr)
        object.__setattr__(self, "pitch_deg", pitch)
        object.__setattr__(self, "cp", cp)

    def __call__(self, tsr, pitch_deg):
        """Cp at ``tsr`` (dimensionless) and ``pitch_deg`` (degrees)."""
        lam = np.asarray(tsr, float)
        beta = np.broadcast_to(np.asarray(pitch_deg, float), lam.shape)
        lc = np.clip(lam, self.tsr[0], self.tsr[-1])
        if self.pitch_deg.size == 1:
            bc = beta
            out = np.interp(lc, self.tsr, self.cp[:, 0])
        else:
            bc = np.clip(beta, self.pitch_deg[0], self.pitch_deg[-1])
            f = RegularGridInterpolator((self.tsr, self.pitch_deg), self.cp)
            out = f(np.stack([lc.ravel(), bc.ravel()], axis=1)).reshape(lam.shape)
        if np.any(lc != lam) or (self.pitch_deg.size > 1 and np.any(bc != beta)):
            warnings.warn("Cp table queried outside its range; clamped to the edges",
                          CpWarning, stacklevel=2)
        return out

    @classmethod
    def from_empirical(cls, tsr, pitch_deg, *, reading="mph") -> "CpTable":
        """Tabulate :func:`cp_empirical` on a grid (tsr dimensionless, pitch in degrees)."""
        tsr = np.asarray(tsr, float)
        pitch = np.atleast_1d(np.asarray(pitch_deg, float))
        cp = cp_empirical(tsr[:, None], pitch[None, :], reading=reading)
        return cls(tsr, pitch, cp)


@dataclass
class AeroTorque:
    """Aerodynamic torque on the rotor.

    Attributes
    ----------
    torque_n_m : numpy.ndarray
        Driving torque T_R (>= 0), N m.
    power_w : numpy.ndarray
        Aerodynamic power, W.
    cp : numpy.ndarray
        Power coefficient used (after clipping at 0), dimensionless.
    tsr : numpy.ndarray
        Tip speed ratio omega R / u, dimensionless.
    clipped : numpy.ndarray
        Boolean mask of samples where the raw Cp was negative and the torque set to 0.
    """

    torque_n_m: np.ndarray
    power_w: np.ndarray
    cp: np.ndarray
    tsr: np.ndarray
    clipped: np.ndarray

    def to_frame(self):
        """pandas DataFrame with one column per attribute."""
        import pandas as pd

        return pd.DataFrame({"torque_n_m": self.torque_n_m, "power_w": self.power_w,
                             "cp": self.cp, "tsr": self.tsr, "clipped": self.clipped})

    def plot(self, t_s=None, ax=None):
        """Torque against time ``t_s`` (s; sample index without it), clipped samples marked."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(8, 3.5))
        x = np.arange(self.torque_n_m.size) if t_s is None else np.asarray(t_s)
        ax.plot(x, self.torque_n_m, lw=0.8, label="aerodynamic torque T_R")
        if np.any(self.clipped):
            ax.plot(x[self.clipped], self.torque_n_m[self.clipped], "rx", ms=3,
                    label="Cp < 0: clipped to 0")
        ax.set_xlabel("time (s)" if t_s is not None else "sample")
        ax.set_ylabel("torque (N m)")
        ax.legend(loc="upper left", fontsize=8)
        return ax


def aero_torque(wind_speed_m_s, rotor_speed_rpm, *, radius_m, pitch_deg=2.0,
                air_density_kg_m3=1.225, cp="mph") -> AeroTorque:
    """Aerodynamic rotor torque T_R = rho pi R^2 u^3 Cp / (2 omega_R) (seed 003 eq 13).

    Parameters
    ----------
    wind_speed_m_s : array_like
        Effective rotor wind speed u (> 0), m/s.
    rotor_speed_rpm : float or array_like
        Rotor speed, rpm (one value, or one per wind sample for a varying speed).
    radius_m : float
        Rotor radius R, m.
    pitch_deg : float
        Pitch angle beta, degrees.
    air_density_kg_m3 : float
        Air density rho, kg/m^3 (not given in seed 003; ISA sea level assumed).
    cp : {"mph", "si"} or CpTable or callable
        Power coefficient: eq 11 with either reading of lambda, a :class:`CpTable`, or any
        ``cp(tsr, pitch_deg)``.

    Returns
    -------
    AeroTorque
        Negative Cp values are clipped to 0 with a :class:`CpWarning`.
    """
    u = np.asarray(wind_speed_m_s, dtype=float)
    if np.any(~np.isfinite(u)) or np.any(u <= 0):
        raise field_error("wind_speed_m_s", "must be finite and positive",
                          float(np.min(u)) if u.size else u)
    rs = np.asarray(rotor_speed_rpm, dtype=float)
    if not (rs.size and np.all(rs > 0)):
        raise field_error("rotor_speed_rpm", "must be positive", rotor_speed_rpm)
    omega = 2.0 * math.pi * (float(rs) if rs.ndim == 0 else rs) / 60.0
    lam = omega * radius_m / u
    if isinstance(cp, str):
        raw = cp_empirical(lam, pitch_deg, reading=cp)
    else:
        raw = np.asarray(cp(lam, pitch_deg), dtype=float)
    clipped = raw < 0
    if np.any(clipped):
        warnings.warn(f"Cp < 0 (outside the formula's range) for {int(clipped.sum())} of "
                      f"{clipped.size} samples (u up to {u[clipped].max():.3g} m/s); driving "
                      "torque clipped to 0", CpWarning, stacklevel=2)
    c = np.where(clipped, 0.0, raw)
    power = 0.5 * math.pi * air_density_kg_m3 * radius_m**2 * u**3 * c
    return AeroTorque(torque_n_m=power / omega, power_w=power, cp=c, tsr=lam,
                      clipped=clipped)
