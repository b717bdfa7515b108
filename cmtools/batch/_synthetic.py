"""Small synthetic records with a ground truth (private): tests, benchmarks, examples.

Tones at the kinematic mesh frequencies of a drivetrain (and a shaft line), white noise,
an internal-torque channel; the ground truth lists every tone put in. This is not the
physical simulator (:mod:`cmtools.simulation`): it is a fast, exactly known signal.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["synthetic_record", "synthetic_fleet"]

#: (line name, amplitude in m/s^2) of the acceleration tones
TONES = (("stage1.mesh.1x", 1.0), ("stage2.mesh.1x", 0.5), ("stage3.mesh.1x", 0.3),
         ("stage1.mesh.2x", 0.2), ("shaft3.1x", 0.05))


def synthetic_record(speed_rpm: float = 18.0, *, drivetrain="srikanth2016",
                     duration_s: float = 8.0, fs_hz: float = 2048.0, noise: float = 0.02,
                     seed: int = 0, start_time: str = "2026-01-01T00:00:00Z",
                     growth: float = 1.0, internal_torque: bool = True):
    """A record with tones at the drivetrain's kinematic lines (see :data:`TONES`).

    Parameters
    ----------
    speed_rpm : float
        Reference-shaft speed. Units: rpm.
    drivetrain : str or Drivetrain
    duration_s, fs_hz : float
        Units: s, Hz.
    noise : float
        Standard deviation of the white noise. Units: m/s^2.
    seed : int
    start_time : str
    growth : float
        Factor on the stage-2 mesh amplitude (a trend across a fleet).
    internal_torque : bool
        Add ``stage2.mesh/internal_torque`` (stage-2 mesh tone, N m).
    """
    from cmtools.drivetrain import load_drivetrain
    from cmtools.kinematics import frequency_table
    from cmtools.records import Channel, Record

    dt = load_drivetrain(drivetrain) if isinstance(drivetrain, str) else drivetrain
    table = frequency_table(dt, speed_rpm, sidebands=0).set_index("name")
    rng = np.random.default_rng(seed)
    n = int(round(duration_s * fs_hz))
    t = np.arange(n) / fs_hz
    x = rng.normal(0.0, noise, n)
    gt = []
    for k, (name, amp) in enumerate(TONES):
        f = float(table.loc[name, "frequency_hz"])
        a = amp * (growth if name == "stage2.mesh.1x" else 1.0)
        x += a * np.sin(2 * np.pi * f * t + 0.7 * k)
        gt.append({"name": name, "kind": str(table.loc[name, "kind"]), "frequency_hz": f,
                   "amplitude": a, "channel": "gearbox/acceleration/y"})
    chans = [Channel("gearbox/acceleration/y", x, "acceleration")]
    if internal_torque:
        f2 = float(table.loc["stage2.mesh.1x", "frequency_hz"])
        tq = 2.0e3 * np.sin(2 * np.pi * f2 * t) + rng.normal(0.0, 20.0, n)
        chans.append(Channel("stage2.mesh/internal_torque", tq, "internal_torque"))
    meta = {"speed_rpm": float(speed_rpm), "source": "simulated",
            "drivetrain": drivetrain if isinstance(drivetrain, str) else dt.name,
            "generator": "cmtools.batch._synthetic"}
    return Record(chans, fs_hz, start_time=start_time, metadata=meta,
                  ground_truth=pd.DataFrame(gt))


def synthetic_fleet(folder, n: int = 20, *, corrupt: int = 0, duration_s: float = 4.0,
                    fs_hz: float = 1024.0, drivetrain="srikanth2016",
                    internal_torque: bool = True) -> list[Path]:
    """Write ``n`` synthetic records (HDF5), one a day, speeds 15-20 rpm, the stage-2 mesh
    growing; the last ``corrupt`` files are truncated garbage. Returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for i in range(n):
        p = folder / f"turbine01_{i:03d}.h5"
        if i >= n - corrupt:
            p.write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(range(256)) * 3)
        else:
            rec = synthetic_record(15.0 + 5.0 * ((i * 7) % n) / max(n - 1, 1),
                                   drivetrain=drivetrain, duration_s=duration_s, fs_hz=fs_hz,
                                   seed=i, start_time=f"2026-01-{1 + i % 28:02d}T{i // 28:02d}:00:00Z",
                                   growth=1.0 + 0.05 * i, internal_torque=internal_torque)
            rec.save(p)
        paths.append(p)
    return paths
