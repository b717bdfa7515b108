"""GL2010 drivetrain "fundamental frequency" check (seed 002 eqs. 5-8).

``f = sqrt(k / I) / (2 pi)`` with the drivetrain stiffness ``k = [(n k_b)^-1 + k_d^-1]^-1``
(``n`` blades of edgewise stiffness ``k_b`` in parallel, in series with the drivetrain
stiffness ``k_d`` measured at the hub with the generator held) and the reduced inertia of the
free-free two-mass system ``I = n I_b I_g u^2 / (I_g u^2 + n I_b)`` (eq. 8).

Seed 002's inputs (k_b = 1.64e8, k_d = 1.59e8 N m/rad, I = 1.02e6 kg m^2) give 1.7275 Hz and a
deviation of 5.33 % from the SIMPACK 1.64 Hz, not the printed 1.72 Hz and 4.8 % (which follow
only from truncating 1.7275 to 1.72): the "< 5 %" criterion is not met.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from cmtools.errors import InputError, field_error

__all__ = ["GL2010Check", "gl2010_fundamental_frequency"]


@dataclass(frozen=True)
class GL2010Check:
    """Result of :func:`gl2010_fundamental_frequency`.

    Attributes
    ----------
    frequency_hz : float
        GL2010 fundamental frequency. Units: Hz.
    stiffness_nm_per_rad : float
        Series stiffness ``k``. Units: N m/rad.
    inertia_kg_m2 : float
        Reduced inertia ``I``. Units: kg m^2.
    model_frequency_hz : float or None
        The model's first drivetrain frequency it is compared with. Units: Hz.
    deviation : float or None
        ``|model - f| / model`` (0.0533 = 5.33 %).
    tolerance : float
        GL2010 acceptance (0.05).
    passed : bool or None
        ``deviation < tolerance``.
    """

    frequency_hz: float
    stiffness_nm_per_rad: float
    inertia_kg_m2: float
    model_frequency_hz: float | None
    deviation: float | None
    tolerance: float
    passed: bool | None


def _pos(v, name):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise field_error(name, "must be a positive number", v)
    return float(v)


def gl2010_fundamental_frequency(*, blade_stiffness_nm_per_rad: float,
                                 drivetrain_stiffness_nm_per_rad: float,
                                 inertia_kg_m2: float | None = None,
                                 blade_inertia_kg_m2: float | None = None,
                                 generator_inertia_kg_m2: float | None = None,
                                 ratio: float | None = None, blades: int = 3,
                                 model_frequency_hz: float | None = None,
                                 tolerance: float = 0.05) -> GL2010Check:
    """GL2010 fundamental frequency of the drivetrain and its deviation from a model value.

    Parameters
    ----------
    blade_stiffness_nm_per_rad : float
        ``k_b``, edgewise (shimmy) torsional stiffness of one blade about the shaft. Units: N m/rad.
    drivetrain_stiffness_nm_per_rad : float
        ``k_d``, drivetrain stiffness without blades (hub torque / hub angle, generator held).
        Units: N m/rad.
    inertia_kg_m2 : float, optional
        Reduced inertia ``I`` directly; otherwise from the next three (eq. 8). Units: kg m^2.
    blade_inertia_kg_m2, generator_inertia_kg_m2 : float, optional
        ``I_b`` (one blade) and ``I_g`` (generator, on its own shaft). Units: kg m^2.
    ratio : float, optional
        ``u``, gearbox ratio (generator speed / rotor speed).
    blades : int
        Number of blades ``n``.
    model_frequency_hz : float, optional
        Frequency from the detailed model to compare with. Units: Hz.
    tolerance : float
        Allowed relative deviation (GL2010: 0.05).

    Returns
    -------
    GL2010Check
    """
    kb = _pos(blade_stiffness_nm_per_rad, "blade_stiffness_nm_per_rad")
    kd = _pos(drivetrain_stiffness_nm_per_rad, "drivetrain_stiffness_nm_per_rad")
    if isinstance(blades, bool) or not isinstance(blades, int) or blades <= 0:
        raise field_error("blades", "must be a positive integer", blades)
    if inertia_kg_m2 is not None:
        inertia = _pos(inertia_kg_m2, "inertia_kg_m2")
    else:
        if None in (blade_inertia_kg_m2, generator_inertia_kg_m2, ratio):
            raise InputError("inertia_kg_m2: required, or give blade_inertia_kg_m2, "
                             "generator_inertia_kg_m2 and ratio (eq. 8)")
        ib = _pos(blade_inertia_kg_m2, "blade_inertia_kg_m2")
        ig = _pos(generator_inertia_kg_m2, "generator_inertia_kg_m2")
        u = _pos(ratio, "ratio")
        inertia = blades * ib * ig * u ** 2 / (ig * u ** 2 + blades * ib)
    k = 1.0 / (1.0 / (blades * kb) + 1.0 / kd)
    f = math.sqrt(k / inertia) / (2 * math.pi)
    dev = passed = None
    if model_frequency_hz is not None:
        fm = _pos(model_frequency_hz, "model_frequency_hz")
        dev = abs(fm - f) / fm
        passed = dev < tolerance
    return GL2010Check(frequency_hz=f, stiffness_nm_per_rad=k, inertia_kg_m2=inertia,
                       model_frequency_hz=model_frequency_hz, deviation=dev,
                       tolerance=tolerance, passed=passed)
