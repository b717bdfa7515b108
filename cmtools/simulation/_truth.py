"""Ground-truth table of a simulated record: the lines the simulation actually excites."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

__all__ = ["ground_truth_table", "kinematics_for_metadata"]

TRUTH_COLUMNS = ["name", "kind", "frequency_hz", "below_nyquist", "in_passband", "excited",
                 "source", "harmonic", "amplitude", "note"]


def ground_truth_table(*, mesh_lines, rotor_np_hz, n_blades, gust_hz, gust_in_record,
                       natural_hz, fs_hz, passband_hz) -> pd.DataFrame:
    """Rows for mesh harmonics, rotor nP, the gust and the natural frequencies.

    Parameters
    ----------
    mesh_lines : list of dict
        ``{"stage": "stage2", "frequency_hz": f, "harmonic": h, "amplitude": rel}`` for every
        harmonic the stiffness waveform carries (relative amplitude to the fundamental).
    rotor_np_hz : float
        Rotational-sampling frequency N * rotor speed, Hz.
    n_blades : int
        N (names the line ``rotor.<N>p``).
    gust_hz : float
        1/(Ts - Ti), Hz (0: no gust).
    gust_in_record : bool
        Whether the gust happens inside the record.
    natural_hz : array_like
        Elastic natural frequencies of the mean model, Hz.
    fs_hz, passband_hz : float
        Output sample rate and upper edge of the anti-alias filter's flat band, Hz.
    """
    rows = []
    for ln in mesh_lines:
        h = int(ln["harmonic"])
        rows.append(dict(name=f"{ln['stage']}.mesh.{h}x", kind="mesh",
                         frequency_hz=float(ln["frequency_hz"]) * h, excited=True,
                         source="time-varying mesh stiffness", harmonic=h,
                         amplitude=float(ln["amplitude"]),
                         note="relative amplitude of the stiffness harmonic"))
    if rotor_np_hz > 0:
        rows.append(dict(name=f"rotor.{n_blades}p", kind="rotor", frequency_hz=rotor_np_hz,
                         excited=True, source="rotational sampling filter H2", harmonic=n_blades,
                         amplitude=math.nan, note="turbulence amplified around N x rotor speed"))
    if gust_hz > 0:
        rows.append(dict(name="wind.gust", kind="gust", frequency_hz=gust_hz,
                         excited=bool(gust_in_record), source="1 - cos gust (seed 003 eq 3)",
                         harmonic=1, amplitude=math.nan,
                         note="" if gust_in_record else "gust outside the record"))
    for i, f in enumerate(np.asarray(natural_hz, float), start=1):
        rows.append(dict(name=f"mode{i}", kind="natural", frequency_hz=float(f), excited=True,
                         source="natural frequency of the mean model", harmonic=1,
                         amplitude=math.nan, note=""))
    df = pd.DataFrame(rows)
    df["below_nyquist"] = df["frequency_hz"] < fs_hz / 2.0
    df["in_passband"] = df["frequency_hz"] <= passband_hz
    return df[TRUTH_COLUMNS]


def kinematics_for_metadata(table: pd.DataFrame) -> list:
    """The kinematic table as JSON-safe records (NaN and NA become None)."""
    out = []
    for row in table.to_dict(orient="records"):
        clean = {}
        for k, v in row.items():
            if v is None or (isinstance(v, float) and math.isnan(v)) or v is pd.NA:
                clean[k] = None
            elif isinstance(v, (np.integer,)):
                clean[k] = int(v)
            elif isinstance(v, (np.floating,)):
                clean[k] = float(v)
            else:
                try:
                    clean[k] = None if pd.isna(v) else v
                except (TypeError, ValueError):
                    clean[k] = v
        out.append(clean)
    return out
