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


def envelope_plot(ax, frequency_hz, values, band_hz, *, label: str, ylabel: str,
                  fmax_hz=None, markers=None):
    """An envelope spectrum up to ``fmax_hz`` (all of it when None), its line labelled
    ``"<label>, band lo-hi Hz"``, with vertical dashed ``markers`` ``{label: frequency_hz}``
    (e.g. the expected BPFO); returns the Axes."""
    ax = axes(ax)
    m = slice(None) if fmax_hz is None else frequency_hz <= fmax_hz
    lo, hi = band_hz
    ax.plot(frequency_hz[m], values[m], lw=0.8, label=f"{label}, band {lo:.0f}-{hi:.0f} Hz")
    for i, (name, f) in enumerate((markers or {}).items()):
        ax.axvline(f, color=f"C{i + 1}", ls="--", lw=0.8, label=f"{name} {f:.2f} Hz")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(ylabel)
    ax.legend(loc="upper right")
    return ax
