"""One grasp and many: :func:`draw_grasp`, :func:`plot_grasp` and :func:`plot_gallery`.

A grasp is drawn as its fingers (markers and numbers), their friction cones and inward
normals, on the part with every sampled contact; with a gripper, the fingertips or the jaws.
"""

from __future__ import annotations

import math

import numpy as np

from planargrasp import wrenchspace as ws
from planargrasp._checks import friction
from planargrasp._records import least_friction_text
from planargrasp.contacts import Contacts
from planargrasp.errors import InputError
from planargrasp.plotting._part import _draw_part
from planargrasp.plotting._style import (
    CONE_EDGE,
    CONE_FACE,
    FINGER,
    PART_EDGE,
    REACH,
    SAMPLE,
    TIP_EDGE,
    TIP_FACE,
    UNUSABLE,
    _axes,
    _legend_below,
    _margin_text,
    _no_handle,
    grasp_axes,
)
from planargrasp.shape import Shape

__all__ = ["draw_grasp", "plot_gallery", "plot_grasp"]


def _one_grasp(points, normals, mu):
    p = np.asarray(points, dtype=float)
    n = np.asarray(normals, dtype=float)
    if p.ndim == 3 and p.shape[0] == 1:
        p, n = p[0], n[0]
    if p.ndim != 2 or p.shape[1] != 2 or n.shape != p.shape:
        raise InputError(
            f"points, normals: expected two (m, 2) arrays for one grasp, got shapes "
            f"{p.shape} and {n.shape}"
        )
    mu = friction("mu", mu)
    n = n / np.hypot(n[:, 0], n[:, 1])[:, None]
    return p, n, float(mu)


def _scale(shape, points):
    if shape is not None:
        return shape.size
    p = np.asarray(points)
    return float(np.hypot(*np.ptp(p, axis=0))) or 1.0


def _draw_fingers(ax, p, n, mu, length, *, labels=True, marker_size=7.0, fontsize=9):
    """Cones as wedges, inward normals, finger markers and numbers; return the artists."""
    from matplotlib.collections import PolyCollection

    alpha = math.degrees(math.atan(mu))
    beta = np.degrees(np.arctan2(n[:, 1], n[:, 0]))
    artists = []
    wedges = []
    for i in range(len(p)):
        th = np.radians(np.linspace(beta[i] - alpha, beta[i] + alpha, 13))
        arc = p[i] + length * np.stack([np.cos(th), np.sin(th)], axis=1)
        wedges.append(np.vstack([p[i], arc]))
    artists.append(
        ax.add_collection(
            PolyCollection(
                wedges,
                facecolors=CONE_FACE,
                edgecolors=CONE_EDGE,
                alpha=0.6,
                linewidths=1.0,
                zorder=3,
                label=f"friction cone (half-angle {alpha:.3g}°)",
            )
        )
    )
    artists.append(
        ax.quiver(
            p[:, 0],
            p[:, 1],
            n[:, 0] * 0.6 * length,
            n[:, 1] * 0.6 * length,
            angles="xy",
            scale_units="xy",
            scale=1,
            color="#111827",
            width=0.005,
            headwidth=3.5,
            headlength=4.5,
            zorder=4,
            label="inward normal (finger push)",
        )
    )
    artists.append(
        ax.plot(
            p[:, 0],
            p[:, 1],
            linestyle="none",
            marker="o",
            markersize=marker_size,
            markerfacecolor=FINGER,
            markeredgecolor="white",
            markeredgewidth=1.2,
            zorder=5,
            label=f"{len(p)} fingers",
        )[0]
    )
    if labels:
        for i in range(len(p)):
            q = p[i] - 0.55 * length * n[i]
            artists.append(
                ax.text(
                    q[0],
                    q[1],
                    str(i + 1),
                    ha="center",
                    va="center",
                    fontsize=fontsize,
                    fontweight="bold",
                    color=FINGER,
                    zorder=6,
                )
            )
    return artists


def _verdict(p, n, mu, known):
    """Return the exact verdict: ``known`` when the caller has it (a plan's), else compute it."""
    if known is not None:
        return bool(known)
    from planargrasp.closure import force_closure

    return bool(force_closure(p, n, mu, method="exact"))


def draw_grasp(
    shape: Shape | None,
    points,
    normals,
    mu: float,
    ax=None,
    *,
    samples: Contacts | None = None,
    margins: dict | None = None,
    title: str | None = None,
    legend: bool | str = True,
    cone_length: float | None = None,
    compact: bool = False,
    force_closure: bool | None = None,
    center=None,
    unusable=None,
    tips=None,
    tip_radius: float | None = None,
    approach: float | None = None,
    jaws=None,
    regions=None,
):
    """Draw one grasp: the part, the fingers, their friction cones and inward normals.

    Parameters
    ----------
    shape : Shape or None
        The part (filled, with its holes); ``None`` draws the fingers alone.
    points : (m, 2) float
        Finger contact points.
    normals : (m, 2) float
        Inward normals (the direction each finger pushes).
    mu : float
        Friction coefficient; the cones have half-angle ``atan(mu)``.
    ax : matplotlib.axes.Axes, optional
        By default a new figure's.
    samples : Contacts, optional
        Every sampled contact, drawn faintly.
    margins : dict, optional
        Numbers for the legend, e.g. ``{"epsilon": 0.12, "epsilon_linf": 0.3,
        "min_friction": 0.2}`` (any of them; NaN entries are skipped).
    title : str, optional
        Axes title (default: the verdict of the exact force-closure test).
    legend : {True, "right", "below", "inside", False}, default True
        Where the legend goes: outside the axes on the right (``True``), below them, inside
        them (also what ``compact`` does), or nowhere.
    cone_length : float, optional
        Drawn length of the cones (the normals are 60 % of it); default 12 % of the part's
        size.
    compact : bool, default False
        Small multiples: smaller markers, no legend box outside, short title.
    force_closure : bool, optional
        The grasp's exact verdict, when known (a plan's); default: the exact test decides.
    center : (2,) float, optional
        The torque reference point, marked with a cross (a plan's: the area centroid).
    unusable : (N,) bool, optional
        Samples the search could not use (the gripper's disk cuts the part, a hole with
        ``holes="exclude"``, no access): drawn as grey crosses, the others as dots.
    tips : (m, 2) float, optional
        Fingertip centres (the pose of a fingertip hand), drawn as disks of ``tip_radius``.
    tip_radius : float, optional
        Fingertip radius.
    approach : float, optional
        Length of each finger's body (a capsule of ``tip_radius`` from the fingertip outwards
        along the approach), drawn when given.
    jaws : tuple, optional
        ``(at_contact, open)``: a parallel jaw's two jaws at the grasp and as they come down
        (open, or closed for internal grasps), shapely polygons
        (:func:`planargrasp.grippers.jaw_polygons`).
    regions : list of (k, 2) float, optional
        Certified contact regions, one polyline along the outline per finger, drawn as thick
        segments.

    Returns
    -------
    list of matplotlib.artist.Artist
        The part patch (if any), the sample markers, the torque reference, the fingertips,
        the cones, the normals, the finger markers and labels, and the legend.
    """
    p, n, mu = _one_grasp(points, normals, mu)
    wide = legend is True or legend == "right"
    ax = _axes(ax, figsize=(8.5, 5.5) if wide and not compact else (6, 6))
    artists = _draw_part(ax, shape)
    length = 0.12 * _scale(shape, p) if cone_length is None else float(cone_length)
    if samples is not None and len(samples):
        artists += _draw_samples(ax, samples, unusable, compact)
    if tips is not None and tip_radius is not None:
        artists += _draw_tips(ax, np.asarray(tips, float), n, float(tip_radius), approach)
    if jaws is not None:
        artists += _draw_jaws(ax, *jaws)
    if regions is not None:
        artists += _draw_regions(ax, regions)
    if center is not None:
        cx, cy = np.asarray(center, dtype=float)
        artists.append(
            ax.scatter([cx], [cy], marker="+", s=40 if compact else 60, color=PART_EDGE,
                       zorder=4, label="torque reference")
        )  # fmt: skip
    artists += _draw_fingers(
        ax,
        p,
        n,
        mu,
        length,
        marker_size=6.0 if compact else 8.0,
        fontsize=7 if compact else 10,
    )
    _set_grasp_view(ax, shape, p, jaws, tips, tip_radius)
    fc = _verdict(p, n, mu, force_closure)
    if title is None:
        title = "force-closure" if fc else "not force-closure"
        if not compact:
            title += f" (exact test), {len(p)} fingers, μ = {mu:.3g}"
    ax.set_title(title, fontsize="small" if compact else "medium")
    if legend:
        artists.append(_grasp_legend(ax, margins, legend, compact))
    return artists


def _draw_samples(ax, samples, unusable, compact):
    """Draw every sampled contact faintly: usable ones as dots, unusable ones as crosses."""
    sp = samples.points
    bad = np.zeros(len(sp), bool) if unusable is None else np.asarray(unusable, bool)
    artists = [
        ax.scatter(
            sp[~bad, 0],
            sp[~bad, 1],
            s=6 if compact else 8,
            color=SAMPLE,
            alpha=0.55,
            linewidths=0,
            zorder=2,
            label=f"{int((~bad).sum())} usable contacts"
            if bad.any()
            else f"{len(sp)} sampled contacts",
        )
    ]
    if bad.any():
        artists.append(
            ax.scatter(sp[bad, 0], sp[bad, 1], s=12 if compact else 18, marker="x",
                       color=UNUSABLE, linewidths=0.8, zorder=2,
                       label=f"{int(bad.sum())} contacts the gripper cannot use")
        )  # fmt: skip
    return artists


def _draw_regions(ax, regions):
    """Draw the certified contact regions as thick segments along the outline."""
    artists = []
    for j, line in enumerate(regions):
        if line is None or len(line) < 2:
            continue
        (h,) = ax.plot(line[:, 0], line[:, 1], color=REACH, lw=5.0, alpha=0.55,
                       solid_capstyle="butt", zorder=3,
                       label="certified contact regions" if j == 0 else None)  # fmt: skip
        artists.append(h)
    return artists


def _set_grasp_view(ax, shape, p, jaws, tips, tip_radius):
    """Set the view to the part and the fingers, with the jaws and the fingertips in it."""
    x0, y0, x1, y1 = ws.view_box(p, None if shape is None else shape.bounds, pad=0.12)
    if jaws is not None:  # keep the jaws in view, open ones included
        import shapely

        bx0, by0, bx1, by1 = shapely.total_bounds(np.concatenate([jaws[0], jaws[1]]))
        pad = 0.04 * max(bx1 - bx0, by1 - by0)
        x0, y0, x1, y1 = (
            min(x0, bx0 - pad),
            min(y0, by0 - pad),
            max(x1, bx1 + pad),
            max(y1, by1 + pad),
        )
    if tips is not None and tip_radius is not None:  # keep the fingertips in view
        t = np.asarray(tips, float)
        r = 1.15 * float(tip_radius)
        x0, y0 = min(x0, t[:, 0].min() - r), min(y0, t[:, 1].min() - r)
        x1, y1 = max(x1, t[:, 0].max() + r), max(y1, t[:, 1].max() + r)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)


def _grasp_legend(ax, margins, legend, compact):
    """Add the legend of a grasp figure, the margins as text lines; return it."""
    handles, labels = ax.get_legend_handles_labels()
    for name, value in (margins or {}).items():
        if value is None or (isinstance(value, float) and math.isnan(value)):
            continue
        handles.append(_no_handle())
        labels.append(_margin_text(name, value))
    if compact or legend == "inside":
        return ax.legend(handles, labels, loc="best", fontsize="x-small", framealpha=0.85)
    if legend == "below":
        return _legend_below(ax, handles, labels)
    return ax.legend(
        handles,
        labels,
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),
        fontsize="small",
        framealpha=0.95,
        borderaxespad=0.0,
    )


def _draw_tips(ax, tips, normals, radius, approach):
    """Fingertip disks at their centres and, with ``approach``, the finger bodies behind."""
    from matplotlib.patches import Circle, Polygon

    out = []
    for j, (c, nj) in enumerate(zip(tips, normals, strict=True)):
        nj = nj / np.hypot(*nj)
        if approach:
            side = np.array([-nj[1], nj[0]]) * radius
            far = c - approach * nj
            body = Polygon([c + side, far + side, far - side, c - side], closed=True,
                           facecolor=TIP_FACE, edgecolor="none", alpha=0.35, zorder=3,
                           label="finger bodies (approach)" if j == 0 else None)  # fmt: skip
            out.append(ax.add_patch(body))
            out.append(ax.add_patch(Circle(far, radius, facecolor=TIP_FACE, edgecolor="none",
                                           alpha=0.35, zorder=3)))  # fmt: skip
        disk = Circle(
            c,
            radius,
            facecolor=TIP_FACE,
            edgecolor=TIP_EDGE,
            lw=1.0,
            alpha=0.8,
            zorder=3,
            label=f"fingertips (r = {radius:g})" if j == 0 else None,
        )
        out.append(ax.add_patch(disk))
    return out


def _region_lines(plan, k):
    """Polylines along the outline of grasp ``k``'s certified regions (None where empty)."""
    from planargrasp.robust import boundary_point

    c = plan.contacts
    lengths = c.ring_length
    out = []
    for j, (lo, hi) in enumerate(plan.grasps.regions[k]):
        if np.isnan(lo):
            out.append(None)
            continue
        ring = int(c.ring[plan.grasps.indices[k, j]])
        span = (hi - lo) % lengths[ring]
        s = lo + np.linspace(0.0, span, 64)
        pts, _ = boundary_point(plan.shape, np.full(s.shape, ring), s)
        out.append(pts)
    return out


def _draw_jaws(ax, at_contact, opened):
    """Draw a parallel jaw: the jaws at the grasp (filled) and at their open width (dashed)."""
    from matplotlib.patches import Polygon

    out = []
    for j, poly in enumerate(at_contact):
        patch = Polygon(np.asarray(poly.exterior.coords), closed=True, facecolor=TIP_FACE,
                        edgecolor=TIP_EDGE, lw=1.0, alpha=0.85, zorder=3,
                        label="jaws at the grasp" if j == 0 else None)  # fmt: skip
        out.append(ax.add_patch(patch))
    for j, poly in enumerate(opened):
        patch = Polygon(np.asarray(poly.exterior.coords), closed=True, fill=False,
                        edgecolor=TIP_EDGE, lw=0.8, ls="--", zorder=3,
                        label="jaws coming down" if j == 0 else None)  # fmt: skip
        out.append(ax.add_patch(patch))
    return out


def _plan_grasp(plan, k):
    g = plan.grasps
    if isinstance(k, bool) or not isinstance(k, int | np.integer):
        raise InputError(f"k: expected a grasp rank index (int), got {k!r}")
    if not -len(g) <= k < len(g):
        raise InputError(f"k: grasp {k} does not exist; the plan has {len(g)} grasps")
    k = int(k) % len(g)
    margins = {
        "epsilon": float(g.epsilon[k]),
        "epsilon_linf": float(g.epsilon_linf[k]),
        "min_friction": least_friction_text(g.min_friction[k], g.points[k], g.normals[k]),
    }
    return k, g.points[k], g.normals[k], plan.params.mu, margins, bool(g.force_closure[k])


def plot_grasp(plan, k: int = 0, ax=None, **options):
    """Draw grasp ``k`` of a plan (0 is the best) with every sampled contact and its margins.

    Parameters
    ----------
    plan : Plan
    k : int, default 0
        Rank of the grasp (0-based, best first).
    ax : matplotlib.axes.Axes, optional
    **options
        Passed to :func:`draw_grasp` (``title``, ``legend``, ``cone_length``, ``compact``).

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on (``ax.figure`` when ``ax`` is given; a notebook displays it), with
        the artists of :func:`draw_grasp` as ``fig.grasp_artists``. Until 0.5 this returned
        the list of artists: indexing the figure still gives them, with a FutureWarning.

    Examples
    --------
    Save the best grasp of a plan (what ``planargrasp plan ... --plot best.png`` does)::

        fig = plot_grasp(result, 0)
        save_figure(fig.axes[0], "best.png")
    """
    k, p, n, mu, margins, fc = _plan_grasp(plan, k)
    options.setdefault("title", None)
    jaw = plan.grasps.jaw_center is not None
    if options["title"] is None and not options.get("compact"):
        name = plan.shape.name if plan.shape is not None else "contacts"
        what = "parallel jaw (4 contact ends)" if jaw else f"{len(p)} fingers"
        options["title"] = f"{name}: grasp #{k + 1}, {what}, μ = {mu:.3g}"
    options.setdefault("center", plan.center)
    if plan.usable is not None:
        options.setdefault("unusable", ~plan.usable)
    g, grip = plan.grasps, plan.params.gripper
    if g.regions is not None and plan.shape is not None:
        options.setdefault("regions", _region_lines(plan, k))
    if g.jaw_center is not None and grip is not None and plan.shape is not None:
        from planargrasp.grippers import jaw_polygons

        size = plan.shape.size
        c, th, w = g.jaw_center[k], float(g.jaw_theta[k]), float(g.jaw_opening[k])
        options.setdefault(
            "jaws",
            (jaw_polygons(grip, c, th, w, swept=False, size=size, draw=True),
             jaw_polygons(grip, c, th, grip.descent_opening, swept=False, size=size,
                          draw=True)),
        )  # fmt: skip
    if g.tip_centers is not None and grip is not None:
        options.setdefault("tips", g.tip_centers[k])
        options.setdefault("tip_radius", grip.radius)
        if plan.params.check_access and plan.shape is not None:
            length = plan.params.approach_length or 0.1 * plan.shape.size
            options.setdefault("approach", length)
    if g.required_force is not None:
        f = float(g.required_force[k])
        margins["required"] = f"{f:.4g} N per finger" if math.isfinite(f) else "never"
        if g.holds is not None:
            margins["holds"] = "yes" if g.holds[k] else "no"
    artists = draw_grasp(
        plan.shape, p, n, mu, grasp_axes(ax), samples=None if jaw else plan.contacts,
        margins=margins, force_closure=fc, **options,
    )  # fmt: skip
    if g.required_force is not None and plan.shape is not None:
        from planargrasp.plotting._task import draw_task

        axes = artists[0].axes
        length = options.get("cone_length") or 0.12 * _scale(plan.shape, p)
        artists += draw_task(axes, plan, k, length)
        legend = options.get("legend", True)
        if legend:  # again, with the task's entries
            if axes.get_legend() is not None:
                axes.get_legend().remove()
            artists.append(_grasp_legend(axes, margins, legend, options.get("compact", False)))
    _mark_refined(plan, k, artists, options)
    fig = artists[0].axes.figure
    fig.grasp_artists = artists
    return fig


def _mark_refined(plan, k, artists, options):
    """Mark the refined grasp that started from grasp ``k``, if any (in the legend too)."""
    r = getattr(plan, "refined", None)
    if r is None or not len(r) or k not in r.rank.tolist():
        return
    j = r.rank.tolist().index(k)  # the refined grasp that started from this one
    axes = artists[0].axes
    mark = axes.scatter(
        r.points[j][:, 0], r.points[j][:, 1], s=90, marker="D", facecolors="none",
        edgecolors="#059669", linewidths=1.8, zorder=6,
        label=f"refined: ε = {r.value[j]:.4g} ({r.gain[j]:+.3g})",
    )  # fmt: skip
    artists.append(mark)
    old = axes.get_legend()
    if old is not None:  # the same legend with the refined grasp added at the end
        handles = [*old.legend_handles, mark]
        labels = [t.get_text() for t in old.get_texts()] + [mark.get_label()]
        kw = {"loc": old._loc, "fontsize": old.get_texts()[0].get_fontsize()}
        anchor = old.get_bbox_to_anchor()
        if options.get("legend", True) is True and not options.get("compact"):
            kw.update(bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, loc="upper left")
        elif anchor is not None:
            kw["bbox_to_anchor"] = anchor
        old.remove()
        artists.append(axes.legend(handles, labels, framealpha=0.95, **kw))


def plot_gallery(
    plan,
    *,
    top: int | None = None,
    start: int = 0,
    ncols: int = 3,
    nrows: int | None = None,
    fig=None,
):
    """Draw ``top`` grasps of a plan, from rank ``start`` on, as small multiples on a grid.

    Parameters
    ----------
    plan : Plan
    top : int, optional
        How many grasps (default all, at most 12 per call).
    start : int, default 0
        Rank of the first grasp drawn.
    ncols : int, default 3
        Grid columns.
    nrows : int, optional
        Grid rows (default just enough); a fixed grid keeps every cell the same size.
    fig : matplotlib.figure.Figure or SubFigure, optional
        Where to draw; default a new figure.

    Returns
    -------
    list of matplotlib.axes.Axes
        One axes per grasp drawn (the unused grid cells are switched off).
    """
    from matplotlib.figure import Figure

    g = len(plan.grasps)
    count = g - start if top is None else min(top, g - start)
    count = max(0, min(count, 12))
    nrows = max(1, math.ceil(count / ncols)) if nrows is None else max(1, int(nrows))
    count = min(count, nrows * ncols)
    if fig is None:
        fig = Figure(figsize=(3 * ncols, 3 * nrows), layout="constrained")
    axs = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()
    out = []
    for i, ax in enumerate(axs):
        if i >= count:
            ax.set_axis_off()
            continue
        k = start + i
        gr = plan.grasps
        least = least_friction_text(gr.min_friction[k], gr.points[k], gr.normals[k], ".3g")
        title = f"#{k + 1}  ε = {gr.epsilon[k]:.3g}, least μ = {least}"
        plot_grasp(plan, k, ax, compact=True, legend=False, title=title)
        ax.tick_params(labelsize=6)
        ax.xaxis.label.set_fontsize(7)
        ax.yaxis.label.set_fontsize(7)
        out.append(ax)
    if count == 0:
        axs[0].text(
            0.5,
            0.5,
            "no force-closure grasp found",
            ha="center",
            va="center",
            transform=axs[0].transAxes,
        )
    return out
