"""Public kinematic tables: :func:`frequency_table` and :func:`shaft_speeds`."""

from __future__ import annotations

import math
from typing import Iterable

import numpy as np
import pandas as pd

from cmtools.errors import InputError, field_error
from cmtools.kinematics._lines import lines_per_rpm, shaft_speeds_per_rpm

__all__ = ["frequency_table", "shaft_speeds", "KIND_ORDER"]

#: the kinds of line, in the order tables list them
KIND_ORDER = ("rotor", "shaft", "mesh", "planet", "bearing", "sideband")
COLUMNS = ["name", "kind", "source", "harmonic", "speed_rpm", "frequency_hz", "carrier",
           "modulation", "order", "alias"]


def _speeds(speed_rpm) -> np.ndarray:
    values = [speed_rpm] if np.ndim(speed_rpm) == 0 else list(speed_rpm)
    if not values:
        raise InputError("speed_rpm: must give at least one speed, got []")
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise field_error("speed_rpm", "must be a non-negative number", v)
        if not math.isfinite(float(v)) or float(v) < 0:
            raise field_error("speed_rpm", "must be a non-negative number", float(v))
        out.append(float(v))
    return np.asarray(out)


def shaft_speeds(drivetrain, speed_rpm, *, shaft: str | None = None) -> pd.DataFrame:
    """Speed of every shaft for a speed given on one shaft.

    Parameters
    ----------
    drivetrain : Drivetrain
    speed_rpm : float or sequence of float
        Speed(s) of ``shaft``. Units: rpm.
    shaft : str, optional
        The shaft the speed refers to (default: the drivetrain's reference shaft).

    Returns
    -------
    pandas.DataFrame
        Columns ``shaft`` (canonical key), ``name`` (display name), ``given_speed_rpm``,
        ``speed_rpm`` (signed: negative turns against the rotor), ``frequency_hz`` (|speed|/60).
    """
    speeds = _speeds(speed_rpm)
    per = shaft_speeds_per_rpm(drivetrain, shaft)
    rotor_sign = math.copysign(1.0, per["rotor"])
    rows = []
    for s in speeds:
        for sh in drivetrain.shafts:
            v = per[sh.key] * s * rotor_sign
            rows.append({"shaft": sh.key, "name": sh.name, "given_speed_rpm": s,
                         "speed_rpm": v, "frequency_hz": abs(v) / 60.0})
    return pd.DataFrame(rows)


def frequency_table(drivetrain, speed_rpm, *, shaft: str | None = None,
                    kinds: Iterable[str] | None = None, shaft_harmonics: int = 3,
                    mesh_harmonics: int = 3, sidebands: int = 2,
                    bearing_harmonics: int = 1) -> pd.DataFrame:
    """Every kinematic frequency line of a drivetrain at one or many speeds.

    Parameters
    ----------
    drivetrain : Drivetrain
    speed_rpm : float or sequence of float
        Speed(s) of the reference shaft (or of ``shaft``). Units: rpm.
    shaft : str, optional
        Shaft that ``speed_rpm`` refers to; default the drivetrain's reference shaft.
        The ``speed_rpm`` column always holds the speed that was given.
    kinds : iterable of str, optional
        Keep only these kinds (``rotor, shaft, mesh, planet, bearing, sideband``).
    shaft_harmonics, mesh_harmonics : int
        Number of shaft-order and mesh harmonics (1X, 2X, ...). Rotor lines are 1P, 2P,
        (blades)P and (2 x blades)P.
    sidebands : int
        Sidebands ``carrier +- k x modulation`` for k = 1..sidebands: every mesh harmonic
        +- the 1X of both its shafts (parallel stages) or +- the planet-pass frequency
        (planetary stages); BPFI +- shaft 1X; BSF +- FTF. 0 for none.
    bearing_harmonics : int
        Harmonics of BPFO, BPFI, FTF, BSF (2 x BSF is always listed).

    Returns
    -------
    pandas.DataFrame
        One row per line and speed with columns ``name, kind, source, harmonic, speed_rpm,
        frequency_hz, carrier, modulation, order, alias``. Frequencies in Hz.

    Notes
    -----
    Line names are systematic: ``rotor.3p``, ``shaft2.1x``, ``stage1.mesh.2x``,
    ``stage1.planet_pass``, ``stage1.planet.spin_rel``, ``stage2.mesh.hunting``,
    ``hss_de.bpfo``, ``stage2.mesh.1x+1*shaft1.1x``. ``alias`` holds the paper names a
    preset gives (e.g. ``mesh2_1p``).
    """
    for name, v in (("shaft_harmonics", shaft_harmonics), ("mesh_harmonics", mesh_harmonics),
                    ("sidebands", sidebands), ("bearing_harmonics", bearing_harmonics)):
        if isinstance(v, bool) or not isinstance(v, int) or v < (0 if name == "sidebands" else 1):
            raise field_error(name, "must be a " + ("non-negative" if name == "sidebands"
                                                     else "positive") + " integer", v)
    speeds = _speeds(speed_rpm)
    lines = lines_per_rpm(drivetrain, shaft=shaft, shaft_harmonics=shaft_harmonics,
                          mesh_harmonics=mesh_harmonics, sidebands=sidebands,
                          bearing_harmonics=bearing_harmonics)
    if kinds is not None:
        kinds = set(kinds)
        unknown = kinds - set(KIND_ORDER)
        if unknown:
            raise field_error("kinds", f"must be among {', '.join(KIND_ORDER)}", sorted(unknown))
        lines = [ln for ln in lines if ln.kind in kinds]
    aliases = {k: ", ".join(v) for k, v in drivetrain.aliases.items()}
    base = pd.DataFrame({
        "name": [ln.name for ln in lines],
        "kind": [ln.kind for ln in lines],
        "source": [ln.source for ln in lines],
        "harmonic": [ln.harmonic for ln in lines],
        "hz_per_rpm": [ln.hz_per_rpm for ln in lines],
        "carrier": [ln.carrier for ln in lines],
        "modulation": [ln.modulation for ln in lines],
        "order": pd.array([ln.order for ln in lines], dtype="Int64"),
        "alias": [aliases.get(ln.name) for ln in lines],
    })
    n = len(base)
    out = base.loc[np.tile(np.arange(n), len(speeds))].reset_index(drop=True)
    out["speed_rpm"] = np.repeat(speeds, n)
    out["frequency_hz"] = out["hz_per_rpm"].to_numpy() * out["speed_rpm"].to_numpy()
    return out[COLUMNS]
