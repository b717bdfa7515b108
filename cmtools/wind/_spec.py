"""WindSpec: the parameters of the hub wind model (seed 003 Table 1 and eqs 1-9)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from cmtools.errors import field_error

__all__ = ["WindSpec"]

_SPECTRA = ("von_karman", "kaimal", "none")


@dataclass(frozen=True)
class WindSpec:
    """Hub wind: mean + ramp + gust + turbulence, then the aerodynamic filters.

    Parameters
    ----------
    mean_speed_m_s : float
        Mean wind speed U, m/s.
    turbulence_intensity : float
        I = sigma/U, dimensionless, in [0, 1).
    spectrum : {"von_karman", "kaimal", "none"}
        Turbulence PSD (seed 003 eqs 6 and 4).
    length_scale_m : float
        Length scale (L2 for von Karman, L1 for Kaimal), m. Both PSDs have the same
        low-frequency level 4 sigma^2 L/U for equal L, i.e. the same integral time scale.
    ramp_amplitude_m_s, gust_amplitude_m_s : float
        Ar and Ag, m/s.
    ramp_start_s, ramp_stop_s, gust_start_s, gust_stop_s : float
        Ti and Ts of the ramp and of the gust, s.
    ramp_hold : bool
        Hold the ramp at Ar after Ts (physical; default) instead of the printed drop to 0.
    rotor_radius_m : float
        R, m.
    rotor_speed_rpm : float
        Rotor speed n, rpm (fixed-speed turbine).
    n_blades : int
        N; the rotational sampling frequency is ``omega_r = 2 pi n N / 60`` rad/s.
    rotor_damping_rad_s : float
        omega_d of H2, rad/s.
    decay_factor : float
        Disc decay factor gamma of H1 (``b = gamma R / U``), dimensionless.
    spatial_a : float
        Constant ``a`` of H1, dimensionless.
    f_min_hz, f_max_hz : float
        Frequency range of the Shinozuka components, Hz. ``f_max`` is lowered to 0.45 times
        the wind sample rate when needed. The defaults lose < 1.5 % of sigma^2 for Table 1.
    n_components : int
        Number of Shinozuka cosines.
    spacing : {"log", "linear"}
        Spacing of the component frequencies.
    filter_deterministic : bool
        Pass the ramp and gust through H1 and H2 too (False by default: a coherent gust is
        not averaged out over the disc; with True the Table 1 gust of 7 m/s is cut to a
        2.1 m/s peak by H1 and H2, which contradicts the paper's Fig. 5c).
    """

    mean_speed_m_s: float = 6.0
    turbulence_intensity: float = 0.1
    spectrum: str = "von_karman"
    length_scale_m: float = 64.5
    ramp_amplitude_m_s: float = 0.0
    gust_amplitude_m_s: float = 0.0
    ramp_start_s: float = 2.5
    ramp_stop_s: float = 7.5
    gust_start_s: float = 2.5
    gust_stop_s: float = 7.5
    ramp_hold: bool = True
    rotor_radius_m: float = 28.0
    rotor_speed_rpm: float = 18.0
    n_blades: int = 3
    rotor_damping_rad_s: float = 0.8765
    decay_factor: float = 1.3
    spatial_a: float = 0.55
    f_min_hz: float = 1e-4
    f_max_hz: float = 10.0
    n_components: int = 2000
    spacing: str = "log"
    filter_deterministic: bool = False

    def __post_init__(self):
        self.validate()

    @classmethod
    def srikanth2016(cls, **changes) -> "WindSpec":
        """Seed 003 Table 1: U 6 m/s, I 0.1, L2 64.5 m, Ar 4 m/s, Ag 7 m/s, Ti 2.5 s, Ts 7.5 s,
        omega_d 0.8765 rad/s, R 28 m, 18 rpm, 3 blades; ``changes`` override fields."""
        base = dict(mean_speed_m_s=6.0, turbulence_intensity=0.10, spectrum="von_karman",
                    length_scale_m=64.5, ramp_amplitude_m_s=4.0, gust_amplitude_m_s=7.0,
                    ramp_start_s=2.5, ramp_stop_s=7.5, gust_start_s=2.5, gust_stop_s=7.5,
                    rotor_damping_rad_s=0.8765, rotor_radius_m=28.0, rotor_speed_rpm=18.0,
                    n_blades=3)
        base.update(changes)
        return cls(**base)

    # ---------------------------------------------------------------- derived values
    @property
    def sigma_m_s(self) -> float:
        """Turbulence standard deviation I*U, m/s."""
        return self.turbulence_intensity * self.mean_speed_m_s

    @property
    def spatial_b_s(self) -> float:
        """b = gamma R / U of H1, s."""
        return self.decay_factor * self.rotor_radius_m / self.mean_speed_m_s

    @property
    def omega_r_rad_s(self) -> float:
        """Rotational sampling frequency 2 pi n N / 60 (rotor nP), rad/s."""
        return 2.0 * math.pi * self.rotor_speed_rpm * self.n_blades / 60.0

    @property
    def gust_frequency_hz(self) -> float:
        """1/(Ts - Ti) of the gust, Hz (0 without a gust)."""
        if self.gust_amplitude_m_s == 0:
            return 0.0
        return 1.0 / (self.gust_stop_s - self.gust_start_s)

    def to_dict(self) -> dict:
        """All fields as a plain dict (for record metadata)."""
        return asdict(self)

    # ---------------------------------------------------------------- validation
    def validate(self) -> None:
        """Raise :class:`cmtools.errors.InputError` on the first bad field."""
        def positive(name):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise field_error(f"wind.{name}", "must be a positive number", v)

        for name in ("mean_speed_m_s", "length_scale_m", "rotor_radius_m", "rotor_speed_rpm",
                     "rotor_damping_rad_s", "decay_factor", "spatial_a", "f_min_hz",
                     "f_max_hz"):
            positive(name)
        ti = self.turbulence_intensity
        if not (isinstance(ti, (int, float)) and 0.0 <= ti < 1.0):
            raise field_error("wind.turbulence_intensity", "must be in [0, 1)", ti)
        if self.spectrum not in _SPECTRA:
            raise field_error("wind.spectrum", f"must be one of {', '.join(_SPECTRA)}",
                              self.spectrum)
        if self.spacing not in ("log", "linear"):
            raise field_error("wind.spacing", "must be 'log' or 'linear'", self.spacing)
        if not (isinstance(self.n_components, int) and self.n_components >= 1):
            raise field_error("wind.n_components", "must be a positive integer",
                              self.n_components)
        if not (isinstance(self.n_blades, int) and self.n_blades >= 1):
            raise field_error("wind.n_blades", "must be a positive integer", self.n_blades)
        if self.f_max_hz <= self.f_min_hz:
            raise field_error("wind.f_max_hz", f"must exceed f_min_hz={self.f_min_hz}",
                              self.f_max_hz)
        for kind in ("ramp", "gust"):
            t0, t1 = getattr(self, f"{kind}_start_s"), getattr(self, f"{kind}_stop_s")
            if not t1 > t0:
                raise field_error(f"wind.{kind}_stop_s", f"must exceed {kind}_start_s={t0}", t1)
