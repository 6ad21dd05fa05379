"""The figures' look: colours, new axes, axis labels and units, legends, margin texts.

Every drawing module of :mod:`planargrasp.plotting` takes its colours and its shared helpers
from here, so that the figures of a plan, a report and the paper look the same.
"""

from __future__ import annotations

import functools
import warnings

from planargrasp.shape import Shape

PART_FACE = "#d9dee6"
PART_EDGE = "#2b3a4f"
FINGER = "#b91c1c"
CONE_FACE = "#f59e0b"
CONE_EDGE = "#b45309"
SAMPLE = "#6b7280"
AXIS_LINE = "#1d4ed8"
NO_POS = "#dc2626"  # region without counter-clockwise torque
NO_NEG = "#7c3aed"  # region without clockwise torque
REACH = "#16a34a"
TIP_FACE = "#93c5fd"  # fingertip disks and finger bodies
TIP_EDGE = "#1e40af"
UNUSABLE = "#9ca3af"  # contacts the gripper (or the filters) cannot use


def _axes(ax, figsize=(6, 6)):
    """Return ``ax``, or a new figure's axes (never a window) when it is ``None``."""
    if ax is None:
        from matplotlib.figure import Figure

        ax = Figure(figsize=figsize, layout="constrained").add_subplot()
    return ax


@functools.cache
def _grasp_figure_class():
    """Return the Figure class of :func:`plot_grasp` (matplotlib imported on first use)."""
    from matplotlib.figure import Figure

    class GraspFigure(Figure):
        """A Figure that still indexes as the list of artists ``plot_grasp`` returned (0.5)."""

        grasp_artists: list = []

        def __getitem__(self, i):
            warnings.warn(
                "plot_grasp returns the Figure now: use fig.axes[0] for the axes, "
                "fig.grasp_artists for the artists",
                FutureWarning,
                stacklevel=2,
            )
            return self.grasp_artists[i]

    return GraspFigure


def grasp_axes(ax, figsize=(6, 6)):
    """Return ``ax``, or the axes of a new :func:`_grasp_figure_class` figure."""
    if ax is None:
        ax = _grasp_figure_class()(figsize=figsize, layout="constrained").add_subplot()
    return ax


def unit_label(shape: Shape | None) -> str:
    """Return the length unit of a shape as the figures label their axes.

    Parameters
    ----------
    shape : Shape or None
        The part; ``None`` for fingers drawn without one.

    Returns
    -------
    str
        ``shape.units``, or ``"unit not given"`` when there is no shape or the file did not
        say its unit.

    Examples
    --------
    >>> unit_label(None)
    'unit not given'
    """
    if shape is None or not shape.units:
        return "unit not given"
    return shape.units


def _set_xy_labels(ax, shape):
    unit = unit_label(shape)
    ax.set_xlabel(f"x [{unit}]")
    ax.set_ylabel(f"y [{unit}]")


def _no_handle():
    """Return an invisible legend handle, for a legend line that is text only."""
    from matplotlib.lines import Line2D

    return Line2D([], [], linestyle="none", marker="none")


def _legend_below(ax, handles, labels, *, gap=36.0):
    """Put a legend centred under the axes, ``gap`` points below them (clear of the labels)."""
    from matplotlib.transforms import ScaledTranslation

    fig = ax.get_figure(root=True) if hasattr(ax, "get_figure") else ax.figure
    shift = ScaledTranslation(0, -gap / 72.0, fig.dpi_scale_trans)
    return ax.legend(
        handles,
        labels,
        loc="upper center",
        bbox_to_anchor=(0.5, 0.0),
        bbox_transform=ax.transAxes + shift,
        borderaxespad=0.0,
        fontsize="x-small",
        framealpha=0.95,
    )


_MARGIN_NAMES = {
    "epsilon": "ε (L1 margin) = {:.4g}",
    "epsilon_linf": "ε∞ (L∞ margin) = {:.4g}",
    "min_friction": "least μ for closure = {:.4g}",
    "required": "required force: {:.4g}",
    "holds": "holds at max force: {:.4g}",
}


def _margin_text(name, value):
    """Return the legend text of one margin of a grasp (``epsilon``, ...)."""
    fmt = _MARGIN_NAMES.get(name, name + " = {:.4g}")
    if isinstance(value, str):  # already text (a least friction of "0+")
        return fmt.replace("{:.4g}", "{}").format(value)
    return fmt.format(float(value))
