"""Figures of the OMA results (private; matplotlib imported lazily)."""

from __future__ import annotations

import numpy as np

__all__ = ["stabilisation_diagram", "singular_value_plot"]

_LABEL_STYLE = {"mode": ("tab:red", "mode"), "harmonic": ("tab:orange", "harmonic"),
                None: ("tab:red", "mode (cluster)")}


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(10, 5.5))
    return ax


def stabilisation_diagram(res, ax=None, labels=None):
    ax = _axes(ax)
    P = res.poles
    f, o, st, cl = P["frequency_hz"], P["order"], P["stable"], P["cluster"]
    ax.scatter(f[~st], o[~st], s=4, c="0.75", marker=".", label="unstable pole")
    ax.scatter(f[st & (cl < 0)], o[st & (cl < 0)], s=8, c="tab:blue", marker="x",
               linewidths=0.6, label="stable pole, no cluster")
    shown = set()
    for j in range(res.n_modes):
        lab = labels[j] if labels is not None else None
        colour, text = _LABEL_STYLE.get(lab, ("tab:purple", str(lab)))
        sel = cl == j
        ax.scatter(f[sel], o[sel], s=14, facecolors="none", edgecolors=colour, linewidths=0.8,
                   label=None if text in shown else f"clustered pole: {text}")
        ax.axvline(res.frequency_hz[j], color=colour, lw=0.6, alpha=0.6)
        shown.add(text)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("model order")
    lo, hi = res.settings.get("band_hz", (f.min() if f.size else 0, f.max() if f.size else 1))
    if lo > 0 and hi / lo > 20:
        ax.set_xscale("log")
    ax.set_xlim(max(lo, 1e-3) if ax.get_xscale() == "log" else lo, hi)
    if res.spectrum_hz is not None:
        ax2 = ax.twinx()
        sel = (res.spectrum_hz >= lo) & (res.spectrum_hz <= hi) & (res.spectrum_hz > 0)
        ax2.plot(res.spectrum_hz[sel], 10 * np.log10(res.spectrum_sv[sel]), color="k", lw=0.7,
                 alpha=0.6, label="1st singular value of the CSD")
        ax2.set_ylabel("1st singular value [dB re 1 unit$^2$/Hz]")
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, loc="upper left", fontsize=8, framealpha=0.85)
    else:
        ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"SSI-cov stabilisation diagram: {res.n_modes} clustered modes")
    return ax


def singular_value_plot(res, ax=None):
    ax = _axes(ax)
    f = res.spectrum_hz
    for k in range(min(3, res.singular_values.shape[1])):
        ax.plot(f, 10 * np.log10(res.singular_values[:, k]), lw=0.8 if k == 0 else 0.6,
                label=f"singular value {k + 1}")
    if res.n_modes:
        i = np.searchsorted(f, res.peak_frequency_hz)
        ax.plot(res.peak_frequency_hz, 10 * np.log10(res.singular_values[i, 0]), "rv",
                label="picked peak")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("singular value [dB re 1 unit$^2$/Hz]")
    ax.legend(loc="best", fontsize=8)
    ax.set_title("FDD: singular values of the cross-spectral matrix")
    return ax
