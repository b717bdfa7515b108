"""Excitation lines for the Campbell diagram, taken from the kinematics.

Every kinematic line is proportional to the reference-shaft speed, so an excitation is fully
described by its slope in Hz per rpm (:func:`cmtools.kinematics.frequency_table` at 1 rpm).
"""

from __future__ import annotations

import fnmatch
import re
from dataclasses import dataclass
from typing import Iterable

import pandas as pd

from cmtools.errors import InputError, field_error
from cmtools.kinematics import frequency_table

__all__ = ["Excitation", "excitation_lines", "DEFAULT_KINDS"]

#: kinds of excitation screened by default (bearing defect lines are fault signatures, not
#: design excitations; sidebands are off by default)
DEFAULT_KINDS = ("rotor", "shaft", "mesh", "planet")
_HARMONIC_MESH = re.compile(r"^stage\d+\.mesh\.\d+x$")


@dataclass(frozen=True)
class Excitation:
    """One excitation line ``f = slope_hz_per_rpm * n``.

    Attributes
    ----------
    name : str
        Systematic kinematic name, e.g. ``stage2.mesh.2x``.
    alias : str
        Paper names the preset gives (comma-separated), or ``""``.
    kind : str
        ``rotor``, ``shaft``, ``mesh``, ``planet`` or ``sideband``.
    source : str
        Shaft key (``rotor``, ``shaft1`` ...) or stage (``stage2``) the line comes from.
    harmonic : float
        Order of the line on its source (1X, 2X, ... or nP).
    slope_hz_per_rpm : float
        Frequency per rpm of the reference shaft. Units: Hz/rpm.
    """

    name: str
    alias: str
    kind: str
    source: str
    harmonic: float
    slope_hz_per_rpm: float

    def frequency_hz(self, speed_rpm):
        """Frequency of the line at ``speed_rpm`` (rpm of the reference shaft). Units: Hz."""
        return self.slope_hz_per_rpm * speed_rpm

    @property
    def label(self) -> str:
        """Name plus the first paper alias, e.g. ``stage2.mesh.2x (mesh2_2p)``."""
        first = self.alias.split(",")[0].strip() if self.alias else ""
        return f"{self.name} ({first})" if first else self.name


def _matches(ex_name: str, alias: str, patterns: Iterable[str]) -> bool:
    names = [ex_name] + [a.strip() for a in alias.split(",") if a.strip()]
    return any(fnmatch.fnmatchcase(n.lower(), p.lower()) for p in patterns for n in names)


def excitation_lines(drivetrain, *, kinds: Iterable[str] = DEFAULT_KINDS,
                     shaft_harmonics: int = 3, mesh_harmonics: int = 3, sidebands: int = 0,
                     detail_lines: bool = False, include: Iterable[str] | None = None,
                     exclude: Iterable[str] | None = None) -> list[Excitation]:
    """The excitation lines of a drivetrain, as slopes per rpm of the reference shaft.

    Parameters
    ----------
    drivetrain : Drivetrain
    kinds : iterable of str
        Kinds of line to keep: ``rotor`` (1P, 2P, bladesP, 2 x bladesP), ``shaft`` (1X ... of
        every shaft), ``mesh`` (1X ... of every stage), ``planet`` (planet-pass),
        ``sideband``. Default: rotor, shaft, mesh, planet.
    shaft_harmonics, mesh_harmonics : int
        Number of shaft-order and mesh harmonics.
    sidebands : int
        Mesh sidebands ``k = 1..sidebands`` (only if ``"sideband"`` is in ``kinds``; 0: none).
    detail_lines : bool
        Also keep hunting-tooth and assembly lines, planet spin and sun-fault lines (off by
        default: they carry little energy as design excitations).
    include, exclude : iterable of str, optional
        Shell patterns (``fnmatch``, case-insensitive) matched against the name and every
        alias; ``include`` keeps only matching lines, ``exclude`` drops matching lines.

    Returns
    -------
    list of Excitation
        In kinematic-table order.
    """
    kinds = tuple(kinds)
    if not kinds:
        raise field_error("kinds", "must name at least one kind of excitation", list(kinds))
    want_sidebands = "sideband" in kinds
    table = frequency_table(drivetrain, 1.0, kinds=kinds, shaft_harmonics=shaft_harmonics,
                            mesh_harmonics=mesh_harmonics,
                            sidebands=sidebands if want_sidebands else 0)
    out: list[Excitation] = []
    for row in table.itertuples(index=False):
        alias = row.alias if isinstance(row.alias, str) else ""
        if not detail_lines:
            if row.kind == "mesh" and not _HARMONIC_MESH.match(row.name):
                continue
            if row.kind == "planet" and not row.name.endswith(".planet_pass"):
                continue
        if include is not None and not _matches(row.name, alias, include):
            continue
        if exclude is not None and _matches(row.name, alias, exclude):
            continue
        if not row.frequency_hz > 0:
            continue
        out.append(Excitation(row.name, alias, row.kind, row.source, float(row.harmonic),
                              float(row.frequency_hz)))
    if not out:
        raise InputError("excitations: no excitation line left after the kind/include/exclude "
                         f"selection, got kinds={list(kinds)!r}")
    return out


def excitations_frame(excitations: list[Excitation]) -> pd.DataFrame:
    """The excitations as a table (one row per line)."""
    return pd.DataFrame([{"excitation": e.name, "alias": e.alias, "kind": e.kind,
                          "source": e.source, "harmonic": e.harmonic,
                          "slope_hz_per_rpm": e.slope_hz_per_rpm} for e in excitations])
