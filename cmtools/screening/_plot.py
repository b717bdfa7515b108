"""Drawing of :class:`CampbellResult` (matplotlib imported lazily by the caller's method)."""

from __future__ import annotations

import numpy as np

__all__ = ["plot_campbell", "spread"]

_KIND_COLOR = {"rotor": "tab:green", "shaft": "tab:blue", "mesh": "tab:purple",
               "planet": "tab:brown", "sideband": "0.55"}
_VERDICT_STYLE = {
    "risk": dict(marker="o", s=70, facecolor="red", edgecolor="darkred", zorder=6),
    "unassessed": dict(marker="o", s=38, facecolor="none", edgecolor="darkorange",
                       linewidths=1.6, zorder=5),
    "low": dict(marker="o", s=30, facecolor="tab:green", edgecolor="darkgreen", zorder=5),
    "clear": dict(marker=".", s=25, facecolor="0.4", edgecolor="0.4", zorder=4),
}
_DASHES = {1: "-", 2: "--", 3: ":"}
#: leader lines of margin labels: a plain line from the text's anchor (no clipping at the
#: text's box by bezier splitting, which was most of the figure's drawing time)
_LEADER = {"shrinkA": 2, "shrinkB": 0, "patchA": None}


def spread(positions, min_gap: float, lo: float = 0.0, hi: float = 1.0) -> np.ndarray:
    """Move 1-D label positions apart so that neighbours are at least ``min_gap`` apart.

    Keeps the order and stays inside ``[lo, hi]`` when there is room (else compresses).
    """
    pos = np.asarray(positions, dtype=float)
    if pos.size == 0:
        return pos
    order = np.argsort(pos)
    p = pos[order].copy()
    gap = min(min_gap, (hi - lo) / max(len(p) - 1, 1))
    for _ in range(50):
        for i in range(1, len(p)):                   # push up
            p[i] = max(p[i], p[i - 1] + gap)
        if p[-1] > hi:                               # pull back down from the top
            p[-1] = hi
            for i in range(len(p) - 2, -1, -1):
                p[i] = min(p[i], p[i + 1] - gap)
        if p[0] >= lo - 1e-12:
            break
        p[0] = lo
    out = np.empty_like(p)
    out[order] = p
    return out


def _short(r, width: int = 22) -> str:
    """Line name plus its first paper alias, the alias cut to ``width`` characters."""
    first = r.alias.split(",")[0].strip() if r.alias else ""
    if len(first) > width:
        first = first[:width - 1] + "\u2026"
    name = getattr(r, "excitation", None) or r.name
    return name + (f" ({first})" if first else "")


def plot_campbell(res, ax=None, *, yscale=None, label_lines=True, max_mode_labels=40):
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    if ax is None:
        fig, ax = plt.subplots(figsize=(12, 9))
        fig.subplots_adjust(left=0.19, right=0.80, top=0.93, bottom=0.24)
    fig = ax.figure
    f_n = res.modes.frequencies_hz
    lo, hi = res.speed_range_rpm
    width = hi - lo
    x0, x1 = max(0.0, lo - 0.08 * width), hi + 0.04 * width
    slopes = np.array([e.slope_hz_per_rpm for e in res.excitations])
    if yscale is None:
        yscale = "log" if f_n.max() / f_n.min() > 30 else "linear"
    if yscale == "log":
        x0 = max(x0, 0.02 * hi)
        y_top = max(f_n.max(), 1e-9) * 1.6
        ends = slopes * x1                           # let lines end inside when it costs
        y_top = max(y_top, min(ends.max() * 1.1, 3 * y_top))   # less than a factor 3
        y_bot = min(f_n.min(), (slopes * x1).min()) / 1.6
    else:
        y_top, y_bot = max(f_n.max() * 1.12, 1e-9), 0.0
    ax.set_yscale(yscale)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y_bot, y_top)

    # operating and margin ranges, rated speed
    op0, op1 = res.operating_range_rpm
    m0, m1 = res.margin_range_rpm
    ax.axvspan(m0, op0, color="tab:orange", alpha=0.12, lw=0, zorder=0)
    ax.axvspan(op1, m1, color="tab:orange", alpha=0.12, lw=0, zorder=0)
    ax.axvspan(op0, op1, color="tab:blue", alpha=0.12, lw=0, zorder=0)
    ax.axvline(res.rated_rpm, color="tab:blue", lw=1.0, ls="-.", zorder=1)

    def frac(y):
        if yscale == "log":
            return (np.log10(y) - np.log10(y_bot)) / (np.log10(y_top) - np.log10(y_bot))
        return (y - y_bot) / (y_top - y_bot)

    # natural frequencies: horizontal lines, labels in the left margin
    for f in f_n:
        ax.axhline(f, color="0.35", lw=0.7, ls=(0, (4, 3)), zorder=1)
    n_lab = min(len(f_n), max_mode_labels)
    fig_h_in = fig.get_size_inches()[1] * ax.get_position().height
    gap = 9.0 / 72 / fig_h_in
    ys = spread(frac(f_n[:n_lab]), gap, -0.02, 1.03)
    for j in range(n_lab):
        ax.annotate(f"{res.modes.mode_name(j)}  {f_n[j]:.4g} Hz", xy=(0, frac(f_n[j])),
                    xycoords="axes fraction", xytext=(-0.085, ys[j]),
                    textcoords="axes fraction", ha="right", va="center", fontsize=7,
                    color="0.25",
                    arrowprops=dict(arrowstyle="-", color="0.7", lw=0.5, **_LEADER))

    # excitation lines, labels in the right margin (or the top margin if they leave at the top)
    xs = np.linspace(x0, x1, 200)
    right, top = [], []
    for e in res.excitations:
        ls = _DASHES.get(int(e.harmonic), "-") if e.kind in ("shaft", "mesh") else "-"
        ax.plot(xs, e.slope_hz_per_rpm * xs, color=_KIND_COLOR.get(e.kind, "k"), lw=1.1,
                ls=ls, zorder=2)
        y_end = e.slope_hz_per_rpm * x1
        if y_end <= y_top:
            if y_end >= y_bot:
                right.append((e, frac(y_end)))
        else:
            x_exit = y_top / e.slope_hz_per_rpm
            if x_exit >= x0:
                top.append((e, (x_exit - x0) / (x1 - x0)))
    if label_lines:
        ys = spread([p for _, p in right], gap, -0.02, 1.0)
        for (e, p), y in zip(right, ys):
            ax.annotate(_short(e), xy=(1, p), xycoords="axes fraction", xytext=(1.015, y),
                        textcoords="axes fraction", ha="left", va="center", fontsize=7,
                        color=_KIND_COLOR.get(e.kind, "k"),
                        arrowprops=dict(arrowstyle="-", color="0.75", lw=0.5, **_LEADER))
        fig_w_in = fig.get_size_inches()[0] * ax.get_position().width
        widths = [len(_short(e)) * 0.55 * 6.5 / 72 / fig_w_in for e, _ in top]
        xs_top = spread([p for _, p in top], max(widths, default=0.1) + 0.01, 0.0, 0.999)
        for (e, p), x in zip(top, xs_top):          # inside, under the top edge
            ax.annotate(_short(e), xy=(p, 1), xycoords="axes fraction", xytext=(x, 0.985),
                        textcoords="axes fraction", ha="right", va="top", fontsize=6.5,
                        color=_KIND_COLOR.get(e.kind, "k"),
                        bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.8))

    # crossings by verdict; risks numbered and listed under the axes
    for verdict, style in _VERDICT_STYLE.items():
        pts = [(r.crossing_speed_rpm, r.natural_frequency_hz) for r in res.risks
               if r.verdict == verdict]
        if pts:
            ax.scatter(*zip(*pts), **style)
    risks = res.verdicts("risk")
    for k, r in enumerate(risks, 1):
        ax.annotate(f"R{k}", (r.crossing_speed_rpm, r.natural_frequency_hz),
                    xytext=(4, 4), textcoords="offset points", fontsize=7.5, color="darkred",
                    fontweight="bold", zorder=7)
    ref = getattr(res.drivetrain, "reference", "reference shaft")
    ax.set_xlabel(f"speed of the reference shaft ({ref}) (rpm)")
    ax.set_ylabel("frequency (Hz)")
    ax.yaxis.set_label_coords(-0.22, 0.5)
    if yscale == "log":
        from matplotlib.ticker import FuncFormatter
        ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    name = getattr(res.drivetrain, "name", "")
    counts = {v: len(res.verdicts(v)) for v in ("risk", "unassessed", "low", "clear")}
    ax.set_title(f"Campbell diagram: {name}\n" + ", ".join(f"{n} {v}" for v, n in
                                                          counts.items()), fontsize=10)

    handles = [Line2D([], [], color=c, lw=1.5, label=f"{k} lines") for k, c in
               _KIND_COLOR.items() if any(e.kind == k for e in res.excitations)]
    handles += [Line2D([], [], color="0.35", lw=0.8, ls=(0, (4, 3)),
                       label="natural frequencies"),
                Patch(color="tab:blue", alpha=0.25,
                      label=f"operating range {op0:g}-{op1:g} rpm"),
                Patch(color="tab:orange", alpha=0.18,
                      label=f"widened by {100 * res.margin:g} %: {m0:.0f}-{m1:.0f} rpm"),
                Line2D([], [], color="tab:blue", ls="-.", label=f"rated {res.rated_rpm:g} rpm")]
    for verdict, style in _VERDICT_STYLE.items():
        st = {k: v for k, v in style.items() if k in ("marker",)}
        handles.append(Line2D([], [], ls="", marker=st["marker"], markersize=7,
                              markerfacecolor=style["facecolor"],
                              markeredgecolor=style["edgecolor"],
                              label=f"crossing: {verdict} ({counts[verdict]})"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.0, -0.08), ncol=3,
              fontsize=7.5, frameon=False)
    if risks:
        shown = risks[:12]
        text = "\n".join(
            f"R{k}: {res.modes.mode_name(res.modes.orders.index(r.mode))} {r.natural_frequency_hz:.4g} Hz"
            f" x {_short(r)} at {r.crossing_speed_rpm:.4g} rpm, {r.metric.split('_')[0]} "
            f"{100 * r.value:.0f} % >= {100 * r.threshold:.0f} %"
            for k, r in enumerate(shown, 1))
        if len(risks) > len(shown):
            text += f"\n... {len(risks) - len(shown)} more in risks.csv"
        ax.text(0.0, -0.215, text, transform=ax.transAxes, va="top", ha="left", fontsize=7,
                color="darkred")
    ax.grid(True, which="major", color="0.9", lw=0.5, zorder=0)
    return ax
