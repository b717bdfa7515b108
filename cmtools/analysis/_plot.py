"""Plot helpers (private): lazy matplotlib import and unit labels."""

from __future__ import annotations


def axes(ax=None):
    """Return ``ax`` or a new Axes (matplotlib imported here, never at module import)."""
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(9, 4))
    return ax


def unit_label(quantity: str, unit: str, default: str = "amplitude") -> str:
    """``'acceleration [m/s^2]'`` style label; ``unit`` may be empty."""
    q = quantity or default
    return f"{q} [{unit}]" if unit else q
