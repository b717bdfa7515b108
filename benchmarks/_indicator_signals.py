"""Gear, bearing and planetary vibration built from their definitions, independent of the
cmtools simulator (used by validate_indicators.py; private).

Gear: the static transmission error of a mesh ``TE = F / k(theta)`` with the mesh stiffness
``k = k0 (1 + 0.3 cos(Z theta) + 0.1 cos(2 Z theta)) (1 - c w(theta))``, where ``w`` is a
raised-cosine window over one tooth's mesh period (the cracked tooth) and ``c`` the local
stiffness loss; seen at the housing through a 2.5 kHz resonance (Q 8). Bearing: an outer-race
impulse train at BPFO (0.5 % jitter) ringing a 4 kHz resonance. Noise: white Gaussian.
"""

from __future__ import annotations

import numpy as np
import scipy.signal

Z_HSS = 21            # pinion of the 2 MW preset's stage 3, on the generator shaft
Z_IMS_GEAR = 103      # stage-3 gear on shaft 2
BPFO_PER_HZ = 9 / 2 * (1 - 7.94 / 39.04)      # hss_de: 9 balls, 7.94 / 39.04 mm


def _resonance(x, fs, f0, q):
    b, a = scipy.signal.iirpeak(f0, q, fs)
    return scipy.signal.lfilter(b, a, x)


def gear_te(theta_rev, crack: float, tooth: int = 7, z: int = Z_HSS):
    """Normalised transmission error ``k0 / k(theta) - mean`` of a pinion with ``z`` teeth."""
    k = 1 + 0.3 * np.cos(2 * np.pi * z * theta_rev) + 0.1 * np.cos(4 * np.pi * z * theta_rev)
    if crack:
        u = (np.mod(theta_rev, 1.0) * z - tooth)          # tooth pitches from the cracked tooth
        w = np.where((u > -0.25) & (u < 1.25),
                     0.5 * (1 - np.cos(2 * np.pi * np.clip((u + 0.25) / 1.5, 0, 1))), 0.0)
        k = k * (1 - crack * w)
    te = 1.0 / k
    return te - te.mean()


def bearing_train(n, fs, rate_hz, amplitude, rng, f0=4000.0):
    x = np.zeros(n)
    if amplitude <= 0:
        return x
    tt = np.arange(int(0.008 * fs)) / fs
    h = np.exp(-2 * np.pi * f0 * 0.04 * tt) * np.sin(2 * np.pi * f0 * tt)
    tk = np.arange(0, n / fs, 1 / rate_hz)
    tk = tk + rng.normal(0, 0.005 / rate_hz, len(tk))
    for ti in tk:
        i = int(ti * fs)
        if 0 <= i and i + len(h) < n:
            x[i:i + len(h)] += amplitude * h
    return x


def turbine_record(seed: int, *, speed_rpm: float, load: float, crack: float = 0.0,
                   bearing: float = 0.0, seconds: float = 4.0, fs: float = 12_800.0,
                   noise: float = 0.5):
    """``(acceleration m/s^2, speed per sample rpm, fs)`` of a gearbox HSS housing sensor:
    stage-3 pinion mesh (load-proportional) with an optional cracked tooth, the stage-3 gear
    on shaft 2, an optional BPFO train, white noise; speed varies +-1 % within the record."""
    rng = np.random.default_rng(seed)
    n = int(seconds * fs)
    t = np.arange(n) / fs
    rpm = speed_rpm * (1 + 0.01 * np.sin(2 * np.pi * t / seconds + rng.uniform(0, 2 * np.pi)))
    theta = np.cumsum(rpm / 60.0) / fs + rng.uniform()
    healthy = _resonance(gear_te(theta, 0.0), fs, 2500.0, 8.0)
    scale = load * 2.0 / np.std(healthy)          # healthy mesh vibration: 2 m/s^2 RMS at full load
    x = scale * (_resonance(gear_te(theta, crack), fs, 2500.0, 8.0) if crack else healthy)
    x += 0.3 * load * np.sin(2 * np.pi * Z_IMS_GEAR * (Z_HSS / Z_IMS_GEAR) * theta + rng.uniform(0, 6))
    x += bearing_train(n, fs, BPFO_PER_HZ * speed_rpm / 60.0, bearing, rng)
    x += noise * rng.normal(size=n)
    return x, rpm, fs


def planetary_record(seed: int, faulty: int | None, planets: int = 3, *, ring: int = 96,
                     planet: int = 37, fs: float = 10_000.0, carrier_hz: float = 0.5,
                     seconds: float = 60.0, fault: float = 0.5, noise: float = 0.3):
    """Ring-sensor signal of a ring-fixed planetary stage: each planet's ring mesh heard
    through a Gaussian window (0.07 rev) of its distance to the sensor; the faulty planet's
    tooth 5 adds a bump each time it meets the ring."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * fs)) / fs
    th = carrier_hz * t
    mesh = np.cos(2 * np.pi * ring * th) + 0.3 * np.cos(2 * np.pi * 2 * ring * th)
    x = np.zeros(len(t))
    for k in range(planets):
        d = (th + k / planets + 0.5) % 1 - 0.5
        sig = mesh.copy()
        if k == faulty:
            dd = ((ring / planet) * th + rng.uniform() - 5 / planet + 0.5) % 1 - 0.5
            sig += fault * np.exp(-0.5 * (dd / (0.15 / planet)) ** 2)
        x += np.exp(-0.5 * (d / 0.07) ** 2) * sig
    return x + noise * rng.normal(size=len(t)), fs, carrier_hz
