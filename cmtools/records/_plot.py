"""Time-trace figure of a record (matplotlib imported lazily)."""

from __future__ import annotations

import numpy as np

from cmtools.errors import InputError

__all__ = ["plot_record", "envelope_points"]


def envelope_points(t: np.ndarray, y: np.ndarray, max_points: int):
    """Thin (t, y) to about ``max_points`` points, keeping each bin's min and max."""
    n = y.shape[0]
    if n <= max_points:
        return t, y
    n_bins = max(1, max_points // 2)
    size = n // n_bins
    m = n_bins * size
    blocks = y[:m].reshape(n_bins, size)
    i_min = blocks.argmin(axis=1) + np.arange(n_bins) * size
    i_max = blocks.argmax(axis=1) + np.arange(n_bins) * size
    idx = np.sort(np.concatenate([i_min, i_max, np.arange(m, n)[-1:]]))
    return t[idx], y[idx]


def plot_record(record, ax, max_points: int):
    import matplotlib.pyplot as plt

    units: list[str] = []
    for ch in record.channels:
        if ch.unit not in units:
            units.append(ch.unit)
    if ax is None:
        fig, axes = plt.subplots(len(units), 1, sharex=True, squeeze=False,
                                 figsize=(9, 2.2 + 1.8 * len(units)))
        axes = list(axes[:, 0])
    else:
        axes = list(ax) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
        if len(axes) != len(units):
            raise InputError(f"ax: must be {len(units)} axes (one per unit: "
                             f"{', '.join(units)}), got {len(axes)}")
    t = record.time_s()
    for unit, a in zip(units, axes):
        quantities = []
        for ch in record.channels:
            if ch.unit != unit:
                continue
            tt, yy = envelope_points(t, ch.data, max_points)
            a.plot(tt, yy, lw=0.6, label=ch.name)
            if ch.quantity not in quantities:
                quantities.append(ch.quantity)
        label = ", ".join(q.replace("_", " ") for q in quantities)
        a.set_ylabel(f"{label} [{unit}]")
        a.legend(loc="upper right", fontsize="small", framealpha=0.8)
        a.grid(True, alpha=0.3)
    axes[-1].set_xlabel(f"time from {record.start_time} [s]")
    axes[0].set_title(f"{len(record.names)} channels, fs {record.fs_hz:g} Hz, "
                      f"{record.duration_s:.4g} s", fontsize="medium")
    return axes
