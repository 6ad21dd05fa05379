"""The report sheet's main drawing: the part with its top grasps, each marked by its rank."""

from __future__ import annotations

import numpy as np

from planargrasp.plotting._part import _centroid_marker, _draw_part
from planargrasp.plotting._style import FINGER, SAMPLE, _axes

__all__ = ["plot_overview"]

#: Colours of ranks 1, 2, 3 (the grasps the sheet also draws one by one); later ranks are grey.
_BEST = ("#b91c1c", "#1d4ed8", "#15803d")
_LATER = "#6b7280"


def plot_overview(plan, ax=None, *, top: int = 10):
    """Draw the part with its ``top`` best grasps on it, each labelled with its rank.

    A point-finger or fingertip grasp is drawn as its contacts joined by thin lines; a jaw
    grasp as its closing axis (from one jaw's contact to the other's) with the two pads
    across it. Ranks 1 to 3 are coloured (red, blue, green), later ranks grey and thinner.

    Parameters
    ----------
    plan : Plan
    ax : matplotlib.axes.Axes, optional
    top : int, default 10
        How many grasps (at most the plan's).

    Returns
    -------
    list of matplotlib.artist.Artist
        The part, the sampled contacts (not for a jaw: its contacts are where it touches),
        then per grasp its lines and its rank label; ``artists[0].axes`` is the axes.
    """
    ax = _axes(ax)
    shape, g = plan.shape, plan.grasps
    artists = list(_draw_part(ax, shape))
    jaw = g.jaw_center is not None
    if not jaw:
        p = plan.contacts.points
        artists.append(ax.scatter(p[:, 0], p[:, 1], s=4, color=SAMPLE, alpha=0.5, zorder=2))
    if shape is not None:
        artists.append(_centroid_marker(ax, shape))
    n = max(0, min(int(top), len(g)))
    for k in reversed(range(n)):  # the best on top
        color = _BEST[k] if k < len(_BEST) else _LATER
        width = 1.6 if k < len(_BEST) else 0.7
        z = 6 if k < len(_BEST) else 4
        if jaw:
            artists += _jaw_marks(ax, g.points[k], color, width, z)
            at = g.points[k][:2].mean(axis=0)
        else:
            pts = g.points[k]
            loop = np.vstack([pts, pts[:1]]) if len(pts) > 2 else pts
            artists += ax.plot(loop[:, 0], loop[:, 1], "-", color=color, lw=width, zorder=z)
            artists.append(ax.scatter(pts[:, 0], pts[:, 1], s=14 if k < 3 else 6,
                                      color=color if k < 3 else FINGER, zorder=z + 1))  # fmt: skip
            at = pts[0]
        artists.append(ax.annotate(
            str(k + 1), at, xytext=(3, 3), textcoords="offset points", fontsize=7,
            color=color, fontweight="bold" if k < 3 else "normal", zorder=z + 2,
        ))  # fmt: skip
    ax.set_aspect("equal")
    ax.autoscale_view()
    return artists


def _jaw_marks(ax, ends, color, width, z):
    """Draw one jaw grasp from its 4 contact ends: the two pads and the axis between them."""
    a, b = ends[:2].mean(axis=0), ends[2:].mean(axis=0)
    out = ax.plot([a[0], b[0]], [a[1], b[1]], "--", color=color, lw=0.8 * width, zorder=z)
    for pad in (ends[:2], ends[2:]):
        out += ax.plot(pad[:, 0], pad[:, 1], "-", color=color, lw=2.2 * width, zorder=z,
                       solid_capstyle="butt")  # fmt: skip
    return out
