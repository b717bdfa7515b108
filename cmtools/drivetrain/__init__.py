"""Drivetrain descriptions: dataclasses, TOML loading and validation, shipped presets.

>>> from cmtools.drivetrain import load_drivetrain, list_presets
>>> "zhang2017-2mw" in list_presets()
True
>>> round(load_drivetrain("zhang2017-2mw").ratio, 4)
115.2467
"""

from cmtools.drivetrain._load import list_presets, load_drivetrain, preset_path
from cmtools.drivetrain._parse import parse_drivetrain
from cmtools.drivetrain.model import (
    Bearing, Damping, Drivetrain, Generator, NaturalFrequencySet, Operating, ParallelStage,
    PlanetaryStage, RatioStage, Rotor, Shaft, Stage,
)

__all__ = [
    "load_drivetrain", "parse_drivetrain", "list_presets", "preset_path", "Drivetrain",
    "Rotor", "PlanetaryStage", "ParallelStage", "RatioStage", "Stage", "Shaft", "Generator",
    "Bearing", "Damping", "Operating", "NaturalFrequencySet",
]
