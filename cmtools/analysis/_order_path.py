"""The order method of identify (private): the record's speed or tacho channel, else one
tracked shaft or mesh line, gives the angle; the order spectrum is returned in Hz at the
mean speed, with the tracking quality when no speed channel was there."""

from __future__ import annotations

import numpy as np

from cmtools.errors import field_error

from ._consistency import _tracking_quality
from ._speed import TRACKING_GOOD_FRACTION, speed_evidence, warning
from .orders import order_spectrum
from .spectrum import Spectrum, amplitude_spectrum


def _speed_channel(record):
    for n in record.names:
        c = record.channel(n)
        if c.quantity == "speed":
            return "speed", c
        if c.quantity == "pulse":
            return "tacho", c
    return None, None


def _order_method(record, x, fs, dt, lines, speed_rpm, tol, details, warns):
    kind, ch = _speed_channel(record)
    if kind == "speed":
        ev = speed_evidence(record, dt)
        factor = ev.to_reference if ev is not None and ev.channel == ch.name else 1.0
        o = order_spectrum(x, fs, speed_rpm=np.abs(np.asarray(ch.data, float)) * factor)
        details["speed_source"] = f"channel {ch.name}"
    elif kind == "tacho":
        o = order_spectrum(x, fs, tacho=np.asarray(ch.data, float))
        details["speed_source"] = f"tacho channel {ch.name}"
    else:
        cand = lines[lines["kind"].isin(["mesh", "shaft", "rotor"]) & (lines["harmonic"] == 1)
                     & (lines["frequency_hz"] < fs / 2.5)]
        if not len(cand):
            raise field_error("method", "'order' needs a speed or pulse channel, or a shaft/mesh line "
                              "to track", "order")
        s = amplitude_spectrum(x, fs, window="hann")
        best, best_amp = None, -1.0
        for _, ln in cand.iterrows():
            m = np.abs(s.frequency_hz - ln["frequency_hz"]) <= 3 * tol * ln["frequency_hz"] + 2 * s.resolution_hz
            a = float(np.max(s.values[m])) if np.any(m) else 0.0
            if a > best_amp:
                best, best_amp = ln, a
        order = best["frequency_hz"] / (speed_rpm / 60.0)
        o = order_spectrum(x, fs, track={"order": order, "speed_range_rpm":
                                         (speed_rpm * (1 - 3 * tol), speed_rpm * (1 + 3 * tol))})
        details["speed_source"] = f"tracked line {best['name']} (order {order:.6g})"
        quality = _tracking_quality(x, fs, best["frequency_hz"], 3 * tol)
        details["speed_tracking_quality"] = quality
        if quality < TRACKING_GOOD_FRACTION:
            warns.append(warning("speed_tracking_poor", f"the tracked line {best['name']} is "
                                 f"unambiguous over {100 * quality:.0f} % of the record (less than "
                                 f"{100 * TRACKING_GOOD_FRACTION:.0f} %): the order spectrum may "
                                 "follow another line; give a speed or tacho channel"))
    mean_rpm = float(o.angle_signal.n_revolutions * 60.0 / (o.angle_signal.time_s[-1] - o.angle_signal.time_s[0]))
    details["mean_speed_rpm"] = mean_rpm
    s = o.spectrum
    hz = Spectrum(s.frequency_hz * mean_rpm / 60.0, s.values, "amplitude", s.unit, s.quantity, s.window,
                  s.fs_hz * mean_rpm / 60.0, s.n_samples, s.nfft, s.resolution_hz * mean_rpm / 60.0,
                  s.bin_width_hz * mean_rpm / 60.0, s.enbw_hz * mean_rpm / 60.0,
                  metadata={"from_orders": True})
    return hz, mean_rpm
