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

Generator-torque control (``simulate(..., generator_torque=TorqueSchedule)``, e.g.
:func:`torque_ramp`): the generator torque follows the schedule and the rotor speed results
from the dynamics. The rigid-body equation ``J dw/dt = T_R(t, w) - |G| T_G(t)`` (``J`` the
drivetrain's inertia referred to the rotor, :func:`rigid_body`; ``T_R`` the aerodynamic
torque at the wind samples, which depends on the speed through the tip-speed ratio) is
integrated on the wind-sample grid by :func:`torque_controlled_speed`, and that speed is
then the profile above: a linear model's rigid-body motion is exactly separable from its
vibrations (the mean and time-varying stiffness and the damping do not act on it), and with
the profile's inertia load the generator load of the prescribed-profile path equals
``-T_G`` (within half the change of ``T_R / |G|`` over one wind step, from the profile's
piecewise-constant acceleration).
"""

from __future__ import annotations

import math

import numpy as np

from cmtools.errors import field_error

__all__ = ["ramp_profile", "step_profile", "reference_revolutions", "check_profile",
           "crossings", "TorqueSchedule", "torque_ramp", "rigid_body",
           "torque_controlled_speed"]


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


# --------------------------------------------------------------------------- torque control
class TorqueSchedule:
    """Generator torque over time for a torque-controlled run (``simulate(generator_torque=)``).

    The electrical torque the generator applies against its rotation, linearly interpolated
    between knots and held outside them; the rotor speed then follows from the dynamics
    (aerodynamic torque minus the generator torque referred to the rotor, over the
    drivetrain's total inertia), instead of being prescribed.

    Parameters
    ----------
    time_s : array_like
        Knot times, s (increasing).
    torque_n_m : array_like
        Generator torque at the knots, N m (>= 0 brakes; 0 = a free run-up driven by the
        aerodynamic torque alone).
    source : str
        How the schedule was made (``ramp``, ``given``).
    """

    def __init__(self, time_s, torque_n_m, source="given"):
        t = np.atleast_1d(np.asarray(time_s, float))
        q = np.atleast_1d(np.asarray(torque_n_m, float))
        if t.ndim != 1 or t.size < 1 or t.shape != q.shape or not np.all(np.isfinite(t)) \
                or np.any(np.diff(t) <= 0):
            raise field_error("generator_torque.time_s", "must be increasing times (s), one "
                              "per torque", list(t))
        if not np.all(np.isfinite(q)):
            raise field_error("generator_torque.torque_n_m", "must be finite torques (N m)",
                              list(q))
        self.time_s, self.torque_n_m, self.source = t, q, str(source)

    def __call__(self, t_s):
        """Generator torque (N m) at the times ``t_s`` (s)."""
        return np.interp(np.asarray(t_s, float), self.time_s, self.torque_n_m)

    def to_dict(self) -> dict:
        """Plain dict (metadata)."""
        return dict(time_s=[float(v) for v in self.time_s],
                    torque_n_m=[float(v) for v in self.torque_n_m], source=self.source)


def torque_ramp(start_n_m: float, stop_n_m: float, duration_s: float, *,
                start_s: float = 0.0) -> TorqueSchedule:
    """Generator torque ramp from ``start_n_m`` to ``stop_n_m`` over ``duration_s``.

    Parameters
    ----------
    start_n_m, stop_n_m : float
        Generator torque at the start and end of the ramp, N m (equal: a constant torque;
        0: no generator torque, the aerodynamic torque alone drives the run-up).
    duration_s : float
        Ramp duration, s.
    start_s : float
        Ramp start, s (the torque is held at ``start_n_m`` before it, ``stop_n_m`` after).
    """
    for nm, v in (("start_n_m", start_n_m), ("stop_n_m", stop_n_m)):
        if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v)):
            raise field_error(nm, "must be a finite torque (N m)", v)
    if isinstance(duration_s, bool) or not (isinstance(duration_s, (int, float))
                                            and math.isfinite(duration_s) and duration_s > 0):
        raise field_error("duration_s", "must be a positive number (s)", duration_s)
    t = [float(start_s), float(start_s) + float(duration_s)]
    q = [float(start_n_m), float(stop_n_m)]
    if start_s > 0:
        t, q = [0.0] + t, [q[0]] + q
    return TorqueSchedule(t, q, "ramp")


def rigid_body(model):
    """Rigid-body mode of a free drivetrain model: ``(ratios, J_total)``.

    ``ratios``: every coordinate's motion per unit rotor rotation (the kinematic ratios,
    signed); ``J_total = ratios^T M ratios``, kg m^2, the inertia referred to the rotor.
    None when the model has not exactly one rigid-body mode (a clamped generator).
    """
    import scipy.linalg

    w2, vecs = scipy.linalg.eigh(model.K, model.M)
    f = np.sqrt(np.clip(w2, 0.0, None))
    rigid = f < 1e-6 * f.max()
    if rigid.sum() != 1:
        return None
    i_rot = [i for i, (c, k) in enumerate(zip(model.dof_components, model.dof_kinds))
             if c == "rotor" and k == "rotation"]
    phi = vecs[:, np.nonzero(rigid)[0][0]]
    r = phi / phi[i_rot[0]]
    return r, float(r @ model.M @ r)


def torque_controlled_speed(t_knots_s, aero_fn, gear_ratio, j_total_kg_m2, schedule,
                            rotor_rpm0, *, iterations=50):
    """Rotor speed (rpm) at ``t_knots_s`` of the rigid body under aerodynamic and generator torque.

    ``J dw/dt = T_R(t, w) - |G| T_G(t)`` (rotor-referred), integrated by the trapezoidal rule
    on the knots (second order; exact for a torque linear in time and independent of the
    speed): ``w_{k+1} = w_k + h / (2 J) (T_net,k + T_net,k+1)``, the implicit speed
    dependence of ``T_R`` solved by fixed-point iteration. ``aero_fn(k, rotor_rpm)``: the
    aerodynamic torque (N m) at knot ``k`` and that rotor speed. The speed may not fall to
    zero: an InputError names the time it would.
    """
    from cmtools.errors import InputError

    t = np.asarray(t_knots_s, float)
    w = np.empty(t.size)
    w[0] = 2 * np.pi * float(rotor_rpm0) / 60.0
    g = abs(float(gear_ratio))
    tg = schedule(t)
    tr = float(aero_fn(0, rotor_rpm0))
    for k in range(t.size - 1):
        h = t[k + 1] - t[k]
        net0 = tr - g * tg[k]
        wn = w[k] + h * net0 / j_total_kg_m2
        for _ in range(iterations):
            if wn <= 0:
                raise InputError(f"generator_torque: must keep the rotor turning, got a "
                                 f"rotor speed <= 0 at t = {t[k + 1]:.4g} s")
            tr1 = float(aero_fn(k + 1, wn * 60 / (2 * np.pi)))
            new = w[k] + 0.5 * h * (net0 + tr1 - g * tg[k + 1]) / j_total_kg_m2
            done = abs(new - wn) <= 1e-14 * abs(new)
            wn = new
            if done:
                break
        if wn <= 0:
            raise InputError(f"generator_torque: must keep the rotor turning, got a rotor "
                             f"speed <= 0 at t = {t[k + 1]:.4g} s")
        w[k + 1] = wn
        tr = float(aero_fn(k + 1, wn * 60 / (2 * np.pi)))
    return w * 60 / (2 * np.pi)
