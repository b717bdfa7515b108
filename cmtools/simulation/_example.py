"""A representative 18-DOF system with four time-varying meshes (tests and benchmarks).

Natural frequencies log-spaced from 2 Hz to 1.3 kHz (the seed 003 model's range), masses
from 0.2 to 4e6 (mixed rotational inertias and translational masses), four rectangular-wave
meshes at 25, 25, 84 and 327 Hz whose mean terms are part of K, Rayleigh damping 5 % at
2 Hz and 1 kHz. Built from a seeded generator so every caller gets the same system.
"""

from __future__ import annotations

import numpy as np

from cmtools.simulation.mesh_stiffness import rectangular_mesh_stiffness
from cmtools.simulation.newmark import TimeVaryingMesh

__all__ = ["example_system", "rayleigh"]


def rayleigh(M, K, f1_hz, f2_hz, zeta=0.05):
    """Rayleigh damping ``alpha M + beta K`` with ratio ``zeta`` at ``f1_hz`` and ``f2_hz`` (Hz)."""
    w1, w2 = 2 * np.pi * f1_hz, 2 * np.pi * f2_hz
    alpha = 2 * zeta * w1 * w2 / (w1 + w2)
    beta = 2 * zeta / (w1 + w2)
    return alpha * M + beta * K


def example_system(seed=0, n=18, mesh_hz=(25.2, 25.2, 83.8, 326.5), contact_ratios=(
        1.9342, 1.6242, 1.6616, 1.5984), f_lo_hz=2.0, f_hi_hz=1300.0, mesh_share=0.3,
        stiffness_ratio=1.5):
    """Return ``(M, C, K_mean, meshes)`` of a random SPD system (SI units)."""
    rng = np.random.default_rng(seed)
    mass = np.exp(rng.uniform(np.log(0.2), np.log(4e6), n))
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    w = 2 * np.pi * np.geomspace(f_lo_hz, f_hi_hz, n)
    sq = np.sqrt(mass)
    Kfull = (sq[:, None] * (Q * w**2) @ Q.T) * sq[None, :]
    Kfull = 0.5 * (Kfull + Kfull.T)
    meshes = []
    Kmesh = np.zeros((n, n))
    for j, (f, eps) in enumerate(zip(mesh_hz, contact_ratios)):
        u = np.zeros(n)
        idx = rng.choice(n, 3, replace=False)
        u[idx] = rng.uniform(0.05, 0.3, 3) * rng.choice([-1, 1], 3)
        # mean stiffness: the mesh alone would put a mode at sqrt(share) * f_hi
        kmean = mesh_share * w[-1] ** 2 / (u @ (u / mass))
        Kmesh += kmean * np.outer(u, u)
        meshes.append(TimeVaryingMesh(vector=u, stiffness=rectangular_mesh_stiffness(
            kmean, eps, stiffness_ratio), frequency_hz=f, delay_cycles=0.1 * j,
            name=f"mesh{j}"))
    # K_mean = SPD base + mesh means; base keeps K(t) SPD for any dk >= -k_mean
    K = Kfull + Kmesh
    M = np.diag(mass)
    C = rayleigh(M, K, f_lo_hz, 1000.0)
    return M, C, K, meshes
