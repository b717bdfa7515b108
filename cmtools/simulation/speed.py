"""Prescribed speed profiles for ``simulate(..., speed_profile=...)``.

A profile is a :class:`cmtools.analysis.orders.SpeedProfile` (the same type the analysis
returns from a tacho or a speed channel, so a measured series can be replayed): the
reference shaft's speed at knots, linearly interpolated between them and held outside.
:func:`ramp_profile` and :func:`step_profile` build the usual ones.

In the simulation (see :func:`cmtools.simulation.simulate`) the shaft angles are the
exact integral of the profile (:func:`reference_revolutions`), every mesh phase follows
them (``cycles per revolution x revolutions - delay``), the model's coordinates are the
vibrations about the prescribed rigid rotation (its inertia load ``-M r alpha(t)`` applied,
with the generator torque taking the share ``J alpha / G`` that makes the drivetrain follow
the profile), and the record gets each shaft's speed and a once-per-revolution tacho of the
rotor (``rotor/pulse``).
"""

from __future__ import annotations

import math

import numpy as np

from cmtools.errors import field_error

__all__ = ["ramp_profile", "step_profile", "reference_revolutions", "check_profile",
           "crossings"]


def _profile(time_s, speed_rpm, source):
    from cmtools.analysis.orders import SpeedProfile

    return SpeedProfile(np.asarray(time_s, float), np.asarray(speed_rpm, float), source)


def ramp_profile(start_rpm: float, stop_rpm: float, duration_s: float, *,
                 start_s: float = 0.0):
    """Constant-acceleration run-up (or coast-down) of the reference shaft.

    Parameters
    ----------
    start_rpm, stop_rpm : float
        Speeds at the start and end of the ramp, rpm (positive).
    duration_s : float
        Ramp duration, s.
    start_s : float
        Ramp start, s (the speed is held at ``start_rpm`` before it and ``stop_rpm`` after).
    """
    for nm, v in (("start_rpm", start_rpm), ("stop_rpm", stop_rpm), ("duration_s", duration_s)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise field_error(nm, "must be a positive number", v)
    t = [0.0, float(start_s), float(start_s) + float(duration_s)]
    n = [float(start_rpm), float(start_rpm), float(stop_rpm)]
    if start_s <= 0:
        t, n = t[1:], n[1:]
    return _profile(t, n, "ramp")


def step_profile(times_s, speeds_rpm, *, ramp_s: float = 1.0):
    """Speed steps: ``speeds_rpm[i]`` from ``times_s[i]``, each change a linear ramp of ``ramp_s``.

    Parameters
    ----------
    times_s : sequence of float
        Start of each level, s (increasing, the first 0).
    speeds_rpm : sequence of float
        Levels, rpm.
    ramp_s : float
        Duration of each transition, s (> 0: the angle stays smooth).
    """
    t = np.asarray(times_s, float)
    n = np.asarray(speeds_rpm, float)
    if t.ndim != 1 or t.shape != n.shape or t.size < 1 or np.any(np.diff(t) <= ramp_s):
        raise field_error("times_s", f"must increase by more than ramp_s = {ramp_s} s, one per "
                          "speed", list(t))
    if not (ramp_s > 0):
        raise field_error("ramp_s", "must be positive", ramp_s)
    tk, nk = [t[0]], [n[0]]
    for i in range(1, t.size):
        tk += [t[i], t[i] + ramp_s]
        nk += [n[i - 1], n[i]]
    return _profile(tk, nk, "steps")


def check_profile(profile, duration_s):
    """The profile as (knot times s, knot speeds rpm) arrays, checked."""
    t = np.asarray(getattr(profile, "time_s", None), float)
    n = np.asarray(getattr(profile, "speed_rpm", None), float)
    if t.ndim != 1 or t.size < 1 or t.shape != n.shape or not np.all(np.isfinite(t)) \
            or np.any(np.diff(t) <= 0):
        raise field_error("speed_profile", "must be a SpeedProfile with increasing times",
                          type(profile).__name__)
    if not (np.all(np.isfinite(n)) and np.all(n > 0)):
        raise field_error("speed_profile.speed_rpm", "must be positive speeds (rpm)",
                          float(np.min(n)))
    return t, n


def reference_revolutions(time_knots_s, speed_knots_rpm, t_s) -> np.ndarray:
    """Revolutions of the reference shaft from t = 0 (exact integral of the profile)."""
    tk = np.asarray(time_knots_s, float)
    nk = np.asarray(speed_knots_rpm, float) / 60.0
    t = np.asarray(t_s, float)
    # extend with held ends so that every t lies in a segment
    lo, hi = min(0.0, t.min(initial=0.0), tk[0]) - 1.0, max(t.max(initial=0.0), tk[-1]) + 1.0
    T = np.concatenate([[lo], tk, [hi]])
    N = np.concatenate([[nk[0]], nk, [nk[-1]]])
    seg = np.diff(T) * 0.5 * (N[1:] + N[:-1])
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    i = np.clip(np.searchsorted(T, t, side="right") - 1, 0, T.size - 2)
    dt = t - T[i]
    slope = (N[i + 1] - N[i]) / (T[i + 1] - T[i])
    rev = cum[i] + N[i] * dt + 0.5 * slope * dt * dt
    # revolutions from t = 0
    i0 = int(np.clip(np.searchsorted(T, 0.0, side="right") - 1, 0, T.size - 2))
    d0 = -T[i0]
    r0 = cum[i0] + N[i0] * d0 + 0.5 * (N[i0 + 1] - N[i0]) / (T[i0 + 1] - T[i0]) * d0 * d0
    return rev - r0


def crossings(time_knots_s, speed_knots_rpm, duration_s, lines, natural_hz) -> list:
    """Crossings of the lines (name, slope Hz/rpm) with the modes inside the profile.

    Returns rows ``excitation, slope_hz_per_rpm, natural_frequency_hz, crossing_speed_rpm,
    time_s`` (the first time the profile passes that speed; None if it never does in
    ``[0, duration_s]``).
    """
    t = np.linspace(0.0, duration_s, 20001)
    n = np.interp(t, time_knots_s, speed_knots_rpm)
    lo, hi = float(n.min()), float(n.max())
    rows = []
    for name, slope in lines:
        for fn in natural_hz:
            ns = fn / slope
            if not (lo <= ns <= hi):
                continue
            d = n - ns
            idx = np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:]))
            ts = None
            if idx.size:
                i = idx[0]
                ts = float(t[i] + (t[i + 1] - t[i]) * d[i] / (d[i] - d[i + 1]))
            rows.append(dict(excitation=name, slope_hz_per_rpm=float(slope),
                             natural_frequency_hz=float(fn), crossing_speed_rpm=float(ns),
                             time_s=ts))
    return rows
