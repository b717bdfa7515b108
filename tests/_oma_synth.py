"""Broadband-driven structures with known modes, built without cmtools (test helper).

Modal superposition: each mode ``r`` is a digital resonator with poles exactly at
``exp(s_r / fs)``, ``s_r = -zeta_r w_r +- i w_r sqrt(1 - zeta_r^2)`` (impulse invariance of
``q'' + 2 zeta w q' + w^2 q = p``), driven by the modal projection of independent white-noise
forces at the DOFs; outputs ``y = Phi q`` plus sinusoids (mesh-like tones) and sensor noise.
"""

from __future__ import annotations

import numpy as np
import scipy.signal


def structure(frequency_hz, damping_ratio, n_channels, seed):
    """Random real mode shapes (n_channels x n_modes), columns scaled to unit norm."""
    rng = np.random.default_rng(seed)
    phi = rng.normal(size=(n_channels, len(frequency_hz)))
    return phi / np.linalg.norm(phi, axis=0)


def response(frequency_hz, damping_ratio, shapes, fs_hz, duration_s, seed, *, tones_hz=(),
             tone_rms=(), noise=0.02):
    """(n_channels, n) responses: white-noise-driven modes + sinusoids + sensor noise."""
    rng = np.random.default_rng(seed + 1)
    n = int(round(duration_s * fs_hz))
    l = shapes.shape[0]
    forces = rng.normal(size=(l, n))
    T = 1.0 / fs_hz
    y = np.zeros((l, n))
    for r, (f, z) in enumerate(zip(frequency_hz, damping_ratio)):
        w = 2 * np.pi * f
        wd = w * np.sqrt(1 - z ** 2)
        a = np.exp(-z * w * T)
        b = [0.0, T * a * np.sin(wd * T) / wd]
        den = [1.0, -2 * a * np.cos(wd * T), a * a]
        p = shapes[:, r] @ forces
        q = scipy.signal.lfilter(b, den, p)
        q *= w ** 2              # acceleration-like scaling: equal level per mode
        y += np.outer(shapes[:, r], q)
    rms = y.std(axis=1, keepdims=True)
    t = np.arange(n) / fs_hz
    for f, a in zip(tones_hz, tone_rms):
        gains = rng.uniform(0.5, 1.5, size=(l, 1))
        y += gains * a * rms * np.sqrt(2) * np.sin(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi))
    y += noise * rms * rng.normal(size=(l, n))
    return y


def mesh_line_record(fs_hz: float = 500.0):
    """4 channels, 240 s: a 1 % mode exactly on srikanth2016's stage-2 mesh line at 18 rpm
    (83.836364 Hz), a 1.5 % mode off every line (120 Hz), and a tone at stage 1's 2x
    (50.4 Hz); the record's metadata gives the speed."""
    from cmtools.records import Record

    f = np.array([83.836364, 120.0])
    z = np.array([0.01, 0.015])
    phi = structure(f, z, 4, 21)
    y = response(f, z, phi, fs_hz, 240.0, 21, tones_hz=(50.4,), tone_rms=(1.0,))
    return Record.from_arrays({f"b{k}/acceleration/y": y[k] for k in range(4)}, fs_hz,
                              metadata={"speed_rpm": 18.0})
