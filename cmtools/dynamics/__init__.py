"""Dynamic models and modal analysis of wind-turbine drivetrains.

Build a model from a drivetrain description, then analyse it:

>>> from cmtools.drivetrain import load_drivetrain
>>> from cmtools.dynamics import torsional_model, modes
>>> res = modes(torsional_model(load_drivetrain("nrel5mw")))
>>> round(float(res.frequency_hz[1]), 4)
2.2227

* :func:`drivetrain_model` / :func:`torsional_model` / :func:`torsional_lateral_model`:
  :class:`LinearModel` (M, K, C, DOF labels, components, springs, mesh line-of-action vectors)
* :func:`modes`: :class:`ModalResult` (frequencies, damping, shapes, energy shares, labels)
* :mod:`cmtools.dynamics.nrel5mw`: seed 001 state-space family (1M-R1 ... 5M-R3)
* :mod:`cmtools.dynamics.powersplit`: seed 000 power-split drivetrain (9 states)
* :func:`gl2010_fundamental_frequency`: seed 002 eqs (5)-(8)
"""

from cmtools.dynamics.model import (
    Damper, Inertia, LinearModel, Spring, assemble, rayleigh_coefficients,
)
from cmtools.dynamics.assembly import (
    drivetrain_model, member_components, torsional_lateral_model, torsional_model,
)
from cmtools.dynamics.modal import ModalResult, modes
from cmtools.dynamics.statespace import StateSpaceModel, chain_state_space
from cmtools.dynamics.nrel5mw import Seed001Parameters, nrel5mw_model
from cmtools.dynamics.powersplit import PowerSplitParameters, power_split_model
from cmtools.dynamics.gl2010 import GL2010Check, gl2010_fundamental_frequency

__all__ = [
    "Inertia", "Spring", "Damper", "LinearModel", "assemble", "rayleigh_coefficients",
    "drivetrain_model", "torsional_model", "torsional_lateral_model", "member_components",
    "ModalResult", "modes",
    "StateSpaceModel", "chain_state_space", "Seed001Parameters", "nrel5mw_model",
    "PowerSplitParameters", "power_split_model", "GL2010Check", "gl2010_fundamental_frequency",
]
