"""Label placement without overlaps (private).

Labels are tried at increasing offsets above their anchor point; a label whose box would
overlap one already placed (or leave the axes) is moved up a tier, and dropped when no tier
is free. Every label is data in the report's tables anyway; the figure shows those that fit.
Placement uses the renderer's real text extents, so the axes limits and the figure layout
must be final before calling :func:`place_labels`.
"""

from __future__ import annotations

__all__ = ["place_labels"]


def place_labels(ax, items, *, fontsize: float = 7.0, tiers: int = 5, step_pt: float = 11.0,
                 base_pt: float = 6.0, rotation: float = 0.0, avoid=()):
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
    rotation : float
        Text rotation, degrees.
    avoid : list of Bbox
        Display-space boxes that labels must not cover (e.g. the legend).
    """
    from matplotlib.text import Text
    from matplotlib.transforms import Bbox

    fig = ax.figure
    renderer = fig.canvas.get_renderer()
    axbox = ax.get_window_extent(renderer)
    placed = list(avoid)
    count = 0
    for x, y, text, color in items:
        done = False
        for tier in range(tiers):
            for ha, dx in (("center", 0), ("left", 0), ("right", 0), ("left", 18),
                           ("right", -18), ("left", 40), ("right", -40)):
                ann = ax.annotate(text, (x, y), xytext=(dx, base_pt + tier * step_pt),
                                  textcoords="offset points", ha=ha, va="bottom",
                                  fontsize=fontsize, color=color, rotation=rotation,
                                  arrowprops={"arrowstyle": "-", "lw": 0.4, "color": color,
                                              "shrinkA": 0, "shrinkB": 1},
                                  annotation_clip=True)
                ann.update_positions(renderer)
                bb = Text.get_window_extent(ann, renderer)       # the text, not the arrow
                pad = bb.expanded(1.06, 1.15)
                xa, ya = ax.transData.transform((x, y))
                xt = {"center": 0.5 * (bb.x0 + bb.x1), "left": bb.x0, "right": bb.x1}[ha]
                stem = Bbox([[min(xa, xt) - 1.0, ya + 2.0], [max(xa, xt) + 1.0, max(ya + 2.0, bb.y0)]])
                inside = (bb.x0 >= axbox.x0 and bb.x1 <= axbox.x1 and bb.y0 >= axbox.y0
                          and bb.y1 <= axbox.y1)
                if inside and not any(pad.overlaps(p) or stem.overlaps(p) for p in placed):
                    placed.extend([pad, stem])
                    count += 1
                    done = True
                    break
                ann.remove()
            if done:
                break
    return count
