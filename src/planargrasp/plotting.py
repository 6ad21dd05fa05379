"""Figures: the only module that imports matplotlib. Functions draw on ``ax`` and return artists."""

from __future__ import annotations

import numpy as np

from planargrasp.contacts import Contacts
from planargrasp.shape import Shape

__all__ = ["plot_shape", "plot_contacts", "save_figure"]

PART_FACE = "#d9dee6"
PART_EDGE = "#2b3a4f"


def _axes(ax):
    if ax is None:
        from matplotlib.figure import Figure

        ax = Figure(figsize=(6, 6), layout="constrained").add_subplot()
    return ax


def _unit_label(shape: Shape) -> str:
    return shape.units or "units"


def plot_shape(shape: Shape, ax=None, *, face=PART_FACE, edge=PART_EDGE):
    """Draw the part filled, with its holes.

    Parameters
    ----------
    shape : Shape
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; by default a new figure's (never a window).

    Returns
    -------
    list of matplotlib.artist.Artist
        The filled path patch.
    """
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MplPath

    ax = _axes(ax)
    verts, codes = [], []
    for poly in shape.parts:
        for ring in (poly.exterior, *poly.interiors):
            xy = np.asarray(ring.coords)
            verts.append(xy)
            codes.append([MplPath.MOVETO] + [MplPath.LINETO] * (len(xy) - 2) + [MplPath.CLOSEPOLY])
    path = MplPath(np.concatenate(verts), np.concatenate(codes))
    patch = ax.add_patch(PathPatch(path, facecolor=face, edgecolor=edge, lw=1.2, zorder=1))
    ax.set_aspect("equal")
    ax.autoscale_view()
    unit = _unit_label(shape)
    ax.set_xlabel(f"x [{unit}]")
    ax.set_ylabel(f"y [{unit}]")
    return [patch]


def plot_contacts(
    shape: Shape, contacts: Contacts, ax=None, *, normal_length=None, color="#c2410c"
):
    """Draw the part, the sampled contact points and their inward normals.

    Parameters
    ----------
    shape : Shape
    contacts : Contacts
        ``N`` contacts.
    ax : matplotlib.axes.Axes, optional
    normal_length : float, optional
        Drawn length of the normals; default 4 % of the shape's size.

    Returns
    -------
    list of matplotlib.artist.Artist
        The part patch, the point markers and the normal arrows.
    """
    ax = _axes(ax)
    artists = plot_shape(shape, ax)
    length = 0.04 * shape.size if normal_length is None else normal_length
    p, n = contacts.points, contacts.normals
    artists.append(
        ax.quiver(
            p[:, 0],
            p[:, 1],
            n[:, 0] * length,
            n[:, 1] * length,
            angles="xy",
            scale_units="xy",
            scale=1,
            color=color,
            width=0.003,
            zorder=3,
            label="inward normal",
        )
    )
    artists.append(
        ax.scatter(p[:, 0], p[:, 1], s=10, color=color, zorder=4, label=f"{len(p)} contacts")
    )
    ax.set_title(f"{shape.name}: {len(p)} sampled contacts")
    ax.legend(loc="best", fontsize="small", framealpha=0.9)
    return artists


def save_figure(ax, path, *, dpi=150):
    """Save the figure holding ``ax`` to ``path`` (format from the suffix)."""
    ax.figure.savefig(path, dpi=dpi)
