"""Resonance screening: Campbell diagram, exact crossings and a risk table that explains itself.

>>> from cmtools.screening import campbell
>>> res = campbell("zhang2017-2mw", [1.64, 184.18])
>>> c = res.to_frame().set_index("excitation").loc["stage2.mesh.2x"]
>>> round(float(c.crossing_speed_rpm), 1), bool(c.in_operating_range)
(1178.3, True)
>>> res.to_frame("risks").verdict.unique().tolist()
['unassessed']
"""

from cmtools.screening._excitations import DEFAULT_KINDS, Excitation, excitation_lines
from cmtools.screening._io import read_natural_frequencies
from cmtools.screening._margins import MARGIN_PRESETS, MarginPreset, resolve_margin
from cmtools.screening._modes import ModeSet, as_mode_set
from cmtools.screening._risk import VERDICTS, Risk
from cmtools.screening._campbell import CampbellResult, Crossing, campbell, parse_speed_range
from cmtools.screening._model import model_modes

__all__ = [
    "model_modes",
    "campbell", "CampbellResult", "Crossing", "Risk", "VERDICTS", "Excitation",
    "excitation_lines", "DEFAULT_KINDS", "ModeSet", "as_mode_set", "MARGIN_PRESETS",
    "MarginPreset", "resolve_margin", "read_natural_frequencies", "parse_speed_range",
]
