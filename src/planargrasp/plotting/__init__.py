"""Figures: the only package that imports matplotlib. Functions draw on ``ax`` and return artists.

Nothing here opens a window or touches pyplot state: a function given ``ax=None`` draws on a
new :class:`matplotlib.figure.Figure` (reach it as ``artists[0].axes.figure``). The geometry
of the central-axis figures (torque regions, axes, blocked force directions) is computed in
:mod:`planargrasp.wrenchspace`; this package only draws it.

Two levels: ``plot_*`` functions take a :class:`~planargrasp.plan.Plan` and a grasp rank ``k``;
``draw_*`` functions take a shape and one grasp's ``points (m, 2)``, ``normals (m, 2)`` and
``mu``, for grasps that do not come from a plan (the paper's examples).

Where things are (private modules, imported from here):

- ``_style``: colours, new axes, axis labels and :func:`unit_label`, legends;
- ``_part``: the part and its sampled contacts (:func:`plot_shape`, :func:`plot_contacts`);
- ``_grasp``: one grasp and many (:func:`draw_grasp`, :func:`plot_grasp`,
  :func:`plot_gallery`);
- ``_overview``: the report sheet's drawing of the part with its top grasps
  (:func:`plot_overview`);
- ``_central_axes``: the paper's central-axis figures (:func:`draw_central_axes`,
  :func:`plot_central_axes`);
- ``_stats``: histograms of the margins and the friction needed, contact usage;
- ``_save``: :func:`save_figure`.
"""

from planargrasp.plotting._central_axes import draw_central_axes, plot_central_axes
from planargrasp.plotting._grasp import draw_grasp, plot_gallery, plot_grasp
from planargrasp.plotting._overview import plot_overview
from planargrasp.plotting._part import plot_contacts, plot_shape
from planargrasp.plotting._save import save_figure
from planargrasp.plotting._stats import (
    plot_contact_usage,
    plot_epsilon_histogram,
    plot_min_friction_histogram,
    plot_usage_on_shape,
)
from planargrasp.plotting._style import unit_label

__all__ = [
    "draw_central_axes",
    "draw_grasp",
    "plot_central_axes",
    "plot_contact_usage",
    "plot_contacts",
    "plot_epsilon_histogram",
    "plot_gallery",
    "plot_grasp",
    "plot_min_friction_histogram",
    "plot_overview",
    "plot_shape",
    "plot_usage_on_shape",
    "save_figure",
    "unit_label",
]
