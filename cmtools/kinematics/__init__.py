"""Kinematics: the speed of every shaft and every kinematic frequency line.

Planetary stages follow the Willis equation for any fixed member; the sun-planet and
ring-planet mesh frequency is ``Z_ring * |f_ring - f_carrier| = Z_sun * |f_sun - f_carrier|``
(with the ring fixed: ``Z_ring * f_carrier``). Bearing defect frequencies use the classical
closed forms with the race speed difference.

>>> from cmtools.drivetrain import load_drivetrain
>>> from cmtools.kinematics import frequency_table
>>> t = frequency_table(load_drivetrain("zhang2017-2mw"), 1790)
>>> round(float(t.set_index("name").loc["stage1.mesh.1x", "frequency_hz"]), 3)
24.851
"""

from cmtools.kinematics._table import KIND_ORDER, frequency_table, shaft_speeds

__all__ = ["frequency_table", "shaft_speeds", "KIND_ORDER"]
