"""Label placement without overlaps (private).

Labels are tried at increasing offsets above their anchor point (centred, then shifted
left or right); a position whose text box or leader line would overlap a label already
placed (or leave the axes), or whose text box would cover a marker, is rejected, and a label
with no free position is dropped. Text sits on a translucent white box, so the curve under
it does not cross the letters.
Every label is data in the report's tables anyway; the figure shows those that fit.
Text sizes come from the renderer (one measurement per label, then pure geometry), so the
axes limits and the figure layout must be final before calling :func:`place_labels`.
"""

from __future__ import annotations

__all__ = ["place_labels"]

_SHIFTS = (("center", 0), ("left", 0), ("right", 0), ("left", 18), ("right", -18),
           ("left", 40), ("right", -40))


def place_labels(ax, items, *, fontsize: float = 7.0, tiers: int = 5, step_pt: float = 11.0,
                 base_pt: float = 6.0, avoid=(), markers=(), marker_pt: float = 3.5):
    """Annotate ``items`` = [(x, y, text, color), ...] (data coordinates), most important
    first, without overlaps. Returns the number of labels placed.

    Parameters
    ----------
    ax : matplotlib Axes
    items : list of (float, float, str, color)
    fontsize : float
        Points.
    tiers : int
        Vertical positions tried per label.
    step_pt, base_pt : float
        Offset of the first tier and between tiers, points.
    avoid : list of Bbox
        Display-space boxes that labels must not cover (e.g. the legend).
    markers : list of (float, float)
        Data coordinates of markers that the text must not cover (leader lines may cross
        them: a label's own marker is one of them).
    marker_pt : float
        Half size of a marker, points.
    """
    from matplotlib.transforms import Bbox

    fig = ax.figure
    renderer = fig.canvas.get_renderer()
    axbox = ax.get_window_extent(renderer)
    pt = fig.dpi / 72.0
    placed = list(avoid)
    r = marker_pt * pt
    dots = [Bbox([[u - r, v - r], [u + r, v + r]])
            for u, v in (ax.transData.transform(m) for m in markers)]
    count = 0
    probe = ax.text(0, 0, "", fontsize=fontsize, transform=None)
    for x, y, text, color in items:
        probe.set_text(text)
        tb = probe.get_window_extent(renderer)
        w, h = tb.width, tb.height
        xa, ya = ax.transData.transform((x, y))
        choice = None
        for tier in range(tiers):
            y0 = ya + (base_pt + tier * step_pt) * pt
            for ha, dx in _SHIFTS:
                xt = xa + dx * pt
                x0 = {"center": xt - w / 2, "left": xt, "right": xt - w}[ha]
                bb = Bbox([[x0, y0], [x0 + w, y0 + h]])
                if bb.x0 < axbox.x0 or bb.x1 > axbox.x1 or bb.y1 > axbox.y1:
                    continue
                pad = bb.expanded(1.06, 1.15)
                stem = Bbox([[min(xa, xt) - 1.0, ya + 2.0], [max(xa, xt) + 1.0, y0]])
                if any(pad.overlaps(p) or stem.overlaps(p) for p in placed) \
                        or any(pad.overlaps(d) for d in dots):
                    continue
                choice = (ha, dx, base_pt + tier * step_pt, pad, stem)
                break
            if choice:
                break
        if choice is None:
            continue
        ha, dx, dy, pad, stem = choice
        ax.annotate(text, (x, y), xytext=(dx, dy), textcoords="offset points", ha=ha,
                    va="bottom", fontsize=fontsize, color=color,
                    bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.75},
                    arrowprops={"arrowstyle": "-", "lw": 0.4, "color": color, "shrinkA": 0,
                                "shrinkB": 0, "patchA": None})   # a plain leader line: no
        # clipping at the text box (the box is opaque anyway), which cost most of the drawing
        placed.extend([pad, stem])
        count += 1
    probe.remove()
    return count
