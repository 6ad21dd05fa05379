"""Plan reports: one A4 sheet per part (PDF, or one PNG per page), an appendix on request.

The sheet: the part with its top grasps drawn on it, the best three grasps one by one, and the
table of the top grasps with their pose (jaw centre, angle and opening; fingertip centres; or
the contact points) and, with a task, the force they need. With ``full=True`` an appendix
follows each sheet: the part page (samples, parameters, conventions, notes), the gallery of
the top grasps (12 per page), one page per top grasp with its central-axis figure and its
numbers, and the distributions (epsilon, least friction, contact usage). The same plan gives
the same bytes: no dates, no timings, seeded random central axes.
"""

from __future__ import annotations

import math
import os
import textwrap
from pathlib import Path
from typing import Literal

import numpy as np

from planargrasp import closure, plotting, robust
from planargrasp._checks import integer
from planargrasp._records import least_friction_text
from planargrasp._report_text import gripper_text, plan_unit, report_parameters, sheet_lines
from planargrasp.errors import InputError

# the text builders live in planargrasp._report_text; they are documented here
gripper_text.__module__ = sheet_lines.__module__ = __name__

__all__ = [
    "A4",
    "DISTRIBUTION_SAMPLE",
    "GALLERY_PER_PAGE",
    "gripper_text",
    "page_count",
    "report_format",
    "sheet_lines",
    "write_report",
]

#: A4 portrait in inches.
A4 = (8.27, 11.69)

#: Grasps per gallery page.
GALLERY_PER_PAGE = 12

_MONO = {"family": "monospace", "size": 7.2}


def page_count(n_grasps: int, *, full: bool = False) -> int:
    """Return the number of pages :func:`write_report` writes for one plan of ``n_grasps``.

    Parameters
    ----------
    n_grasps : int
        Grasps in the report (after ``top``).
    full : bool, default False
        Whether the appendix follows the sheet.

    Returns
    -------
    int
        ``1`` (the sheet); with ``full``, also ``1`` (part) + gallery pages (at least one)
        + ``n_grasps`` + ``1`` (distributions).

    Examples
    --------
    >>> page_count(10), page_count(0, full=True), page_count(3, full=True)
    (1, 4, 7)
    """
    if not full:
        return 1
    return 2 + max(1, math.ceil(n_grasps / GALLERY_PER_PAGE)) + n_grasps + 1


def report_format(path, format=None) -> str:
    """Return the report format: ``format`` if given, else from the suffix of ``path``.

    Raises
    ------
    InputError
        An unknown format, or a suffix that says neither PDF, PNG nor HTML.

    Examples
    --------
    >>> report_format("r.png"), report_format("r.pdf"), report_format("r.out", "pdf")
    ('png', 'pdf', 'pdf')
    >>> report_format("r.html"), report_format("r.HTM")
    ('html', 'html')
    """
    if format is not None:
        if format not in ("pdf", "png", "html"):
            raise InputError(f"format: expected 'pdf', 'png' or 'html', got {format!r}")
        return format
    suffix = Path(path).suffix.lower()
    if suffix in (".pdf", ".png"):
        return suffix[1:]
    if suffix in (".html", ".htm"):
        return "html"
    raise InputError(
        f"--out {path}: cannot tell the report format from {suffix or 'no suffix'!r}; "
        "name it .pdf, .png or .html (or give --format)"
    )


def _figure():
    from matplotlib.figure import Figure

    return Figure(figsize=A4, layout="constrained")


def _fmt(x):
    if isinstance(x, bool) or x is None:
        return str(x)
    if isinstance(x, float | np.floating):
        return f"{x:.6g}" if math.isfinite(x) else str(float(x))
    return str(x)


def _lines(title, items, width=112):
    out = [title]
    for key, value in items:
        text = f"  {key:<18} {_fmt(value)}"
        out += textwrap.wrap(text, width=width, subsequent_indent=" " * 21) or [text]
    return out


def _sheet_page(plan, fig, rows=10):
    """Draw a plan's one-page sheet: the part with its top grasps, the best three, the table.

    The axes are placed at fixed positions (no layout engine): the page is drawn once.
    """
    shape, g = plan.shape, plan.grasps
    name = shape.name if shape is not None else "contacts"
    head, table = sheet_lines(plan, rows)
    fig.text(0.5, 0.985, f"planargrasp report: {name}", ha="center", va="top", fontsize=14,
             fontweight="bold")  # fmt: skip
    fig.text(0.04, 0.955, "\n".join(head), va="top", ha="left", fontdict=_MONO)
    y = 0.955 - 0.0112 * len(head)  # the summary's last line (7.2 pt lines on A4)
    n = min(rows, len(g))
    ax = fig.add_axes((0.1, 0.5, 0.8, y - 0.54))
    plotting.plot_overview(plan, ax, top=n)
    ax.set_title(f"the top {n} grasps (ranks 1, 2, 3 in red, blue, green)" if n
                 else "no force-closure grasp found" if not len(g) else "the part",
                 fontsize="medium")  # fmt: skip
    for k in range(min(3, n)):
        a = fig.add_axes((0.07 + 0.315 * k, 0.245, 0.25, 0.165))
        least = least_friction_text(g.min_friction[k], g.points[k], g.normals[k], ".3g")
        plotting.plot_grasp(
            plan,
            k,
            a,
            compact=True,
            legend=False,
            title=f"#{k + 1}  ε = {g.epsilon[k]:.3g}, least μ = {least}",
        )
        a.set_xticks([])  # the drawing above has the scale; ticks cost most of the time
        a.set_yticks([])
        a.set_xlabel("")
        a.set_ylabel("")
        a.title.set_fontsize(8)
    flipped = shape is not None and str(shape.source or "").lower().endswith(".svg")
    conv = "normals point into the part; y axis up" + (
        " (the SVG's y axis, which points down, is flipped)" if flipped else ""
    )
    fig.text(0.04, 0.2, "\n".join([*table, "", conv]), va="top", ha="left",
             fontdict={"family": "monospace", "size": 7.6})  # fmt: skip


def _part_page(plan, fig):
    shape, st = plan.shape, plan.stats
    name = shape.name if shape is not None else "contacts"
    fig.suptitle(f"planargrasp report: {name}", fontsize=14, fontweight="bold")
    top, bottom = fig.subfigures(2, 1, height_ratios=[0.85, 1.3])
    ax = top.add_subplot()
    if shape is not None:
        plotting.plot_contacts(shape, plan.contacts, ax)
        if plan.grasps.jaw_center is not None:  # a jaw's contacts are where its pads touch
            ax.set_title(f"{name}: the part and the {len(plan.contacts)} ends of the jaw "
                         "contacts of its top grasps")  # fmt: skip
        else:
            ax.set_title(f"{name}: the part and its {len(plan.contacts)} sampled contacts")
    else:
        ax.scatter(plan.contacts.points[:, 0], plan.contacts.points[:, 1], s=10)
        ax.set_aspect("equal")
        ax.set_title(f"{len(plan.contacts)} contacts")
    text = []
    if shape is not None:
        x0, y0, x1, y1 = shape.bounds
        unit = shape.units or "unit not given"
        text += _lines(
            "Part",
            [
                ("name", shape.name),
                ("source", shape.source),
                ("units", unit),
                (
                    "mm per unit",
                    "unknown" if shape.mm_per_unit is None else _fmt(shape.mm_per_unit),
                ),
                ("size (w x h)", f"{x1 - x0:.6g} x {y1 - y0:.6g} {unit}"),
                ("bounds", f"x {x0:.6g} .. {x1:.6g}, y {y0:.6g} .. {y1:.6g}"),
                ("area", f"{shape.area:.6g} {unit}^2"),
                ("holes", sum(len(q.interiors) for q in shape.parts)),
            ],
        )
    text += _lines(
        "Torques",
        [
            ("reference point", "({:.6g}, {:.6g})".format(*plan.center)),
            ("torque scale rho", plan.torque_scale),
        ],
    )
    text += _lines("Parameters", report_parameters(plan))
    jaw = plan.grasps.jaw_center is not None
    search = [
        ("jaw placements" if jaw else "contact sets",
         f"{st.candidates:,}" + (f" (sample of {st.total_sets:,})" if st.sampled else "")),
        ("force-closure", f"{st.force_closure:,}"),
    ]  # fmt: skip
    if not jaw:
        search.append(("contacts", f"{st.contacts} ({st.usable_contacts} usable)"))
    if st.separated_out:
        search.append(("separated out", f"{st.separated_out:,} (min_separation)"))
    search += [("note", n) for n in st.notes]
    text += _lines("Search", search)
    text += _top_table(plan)
    text += _lines("Conventions", list(plan.conventions.items()))
    bottom.text(0.02, 0.98, "\n".join(text), va="top", ha="left", fontdict=_MONO)


def _top_table(plan, rows: int = 10) -> list[str]:
    """Return the best grasps as a small table (the gallery and grasp pages draw them)."""
    g = plan.grasps
    if not len(g):
        return ["Top grasps", "  none: no force-closure grasp found"]
    m = g.indices.shape[1]
    head = f"  {'rank':>4}  {'contacts':<{4 * m}} {'epsilon':>9} {'eps_linf':>9} {'min_mu':>9}"
    out = [f"Top grasps ({min(rows, len(g))} of {len(g)})", head]
    for k in range(min(rows, len(g))):
        idx = " ".join(f"{i:>3}" for i in g.indices[k])
        out.append(
            f"  {k + 1:>4}  {idx:<{4 * m}} {_fmt(float(g.epsilon[k])):>9} "
            f"{_fmt(float(g.epsilon_linf[k])):>9} {_fmt(float(g.min_friction[k])):>9}"
        )
    return out


def _gallery_page(plan, fig, start, count):
    fig.suptitle(
        f"Top grasps {start + 1} to {start + count} of {len(plan.grasps)} (best first)"
        if count
        else "Top grasps",
        fontsize=13,
    )
    fig.get_layout_engine().set(rect=(0, 0.02, 1, 0.98))  # room for the legend line below
    # Few grasps get larger cells: two columns up to six, three above (12 per page).
    plotting.plot_gallery(plan, top=count, start=start, ncols=2 if count <= 6 else 3, fig=fig)
    jaw = plan.grasps.jaw_center is not None
    fig.text(
        0.5,
        0.005,
        "Red dots: the ends of the jaw contacts (numbered); orange wedges: friction cones; "
        "arrows: inward normals; outlines: the jaws at contact and open."
        if jaw
        else "Red dots: fingers (numbered); orange wedges: friction cones; arrows: inward normals; "
        "grey dots: sampled contacts.",
        ha="center",
        va="bottom",
        fontsize=8,
    )


def _grasp_page(plan, fig, k, *, count, rng):
    g = plan.grasps
    name = plan.shape.name if plan.shape is not None else "contacts"
    fig.suptitle(f"{name}: grasp #{k + 1} of {len(g)}", fontsize=13, fontweight="bold")
    unit = plotting.unit_label(plan.shape)
    tips = g.tip_centers
    pose = f"  {'tip x':>10} {'tip y':>10}" if tips is not None else ""
    who = "end" if g.jaw_center is not None else "finger"
    rows = [f"{who:>6}  {'contact':>7}  {'x':>10} {'y':>10}  {'n_x':>7} {'n_y':>7}{pose}  s"]
    c = plan.contacts
    for i, idx in enumerate(g.indices[k]):
        s = "" if c.s is None else f"{c.s[idx]:.5g} (ring {c.ring[idx]})"
        x, y = g.points[k, i]
        nx, ny = g.normals[k, i]
        tip = "" if tips is None else f"  {tips[k, i, 0]:>10.5g} {tips[k, i, 1]:>10.5g}"
        rows.append(f"{i + 1:>6}  {idx:>7}  {x:>10.5g} {y:>10.5g}  {nx:>7.3f} {ny:>7.3f}{tip}  {s}")
    grip = plan.params.gripper
    if grip is not None and grip.kind == "fingertips":
        rows.append(f"gripper: {gripper_text(grip, plan_unit(plan))}; tip x, y: fingertip "
                    "centres (the pose)")  # fmt: skip
    elif grip is not None and g.jaw_center is not None:
        c = g.jaw_center[k]
        rows.append(
            f"jaw pose: centre ({c[0]:.5g}, {c[1]:.5g}), closing axis "
            f"{math.degrees(g.jaw_theta[k]):.4g} deg from +x, opening {g.jaw_opening[k]:.5g}"
        )
        rows.append(gripper_text(grip, plan_unit(plan)))
        rows.append("ends 1-2: the ends of the first jaw's contact, 3-4: the second jaw's")
    rows.append(
        f"epsilon (L1) = {_fmt(float(g.epsilon[k]))}   epsilon (Linf) = "
        f"{_fmt(float(g.epsilon_linf[k]))}   least mu for closure = "
        f"{least_friction_text(g.min_friction[k], g.points[k], g.normals[k], '.6g')}   "
        f"plan mu = {_fmt(plan.params.mu)}"
    )
    if plan.params.mu_range is not None:
        lo, hi = plan.params.mu_range
        e_hi = float(closure.epsilon(g.points[k], g.normals[k], hi, center=plan.center,
                                     torque_scale=plan.torque_scale))  # fmt: skip
        rows.append(f"friction range [{lo:.4g}, {hi:.4g}]: force-closure over all of it; "
                    f"epsilon (L1) at {hi:.4g} = {_fmt(e_hi)}")  # fmt: skip
    if g.regions is not None:
        spans = "  ".join("-" if np.isnan(a) else f"[{a:.4g}, {b:.4g}]" for a, b in g.regions[k])
        rows.append(f"certified contact regions (arc length s, green): {spans}")
        rows.append(f"every placement inside them is force-closure; tolerance "
                    f"{g.tolerance[k]:.4g} (their common half-width)")  # fmt: skip
    if g.pfc is not None:
        q = plan.params
        rows.append(
            f"probability of closure {g.pfc[k]:.3f} (95 % interval {g.pfc_ci[k, 0]:.3f} to "
            f"{g.pfc_ci[k, 1]:.3f}, {q.pfc} samples; slip sigma {q.slip_sigma:g}, normal sigma "
            f"{q.normal_sigma:g} deg, mu sigma {q.mu_sigma or 0:g})"
        )
    if g.required_force is not None:
        rows += _task_rows(plan, k)
    tol = float(robust.normal_tolerance(g.min_friction[k], plan.params.mu))
    rows.append(
        f"tolerances: closure holds for every mu > {_fmt(float(g.min_friction[k]))} and for any "
        f"rotation of the normals below {tol:.3g} deg each (certified)"
    )
    rows.append(f"coordinates in [{unit}]; normals point into the part; s = arc length")
    rows = [w for r in rows for w in textwrap.wrap(r, 112, subsequent_indent="  ") or [r]]
    top, mid, low = fig.subfigures(3, 1, height_ratios=[1.0, 1.55, max(0.42, 0.045 * len(rows))])
    axes = [top.add_subplot(), mid.add_subplot()]
    plotting.plot_grasp(plan, k, axes[0], title="the grasp")
    plotting.plot_central_axes(plan, k, axes[1], count=count, rng=rng)
    if g.jaw_center is not None:
        for ax in axes:
            _name_jaw_contacts(ax)
    low.text(0.03, 0.95, "\n".join(rows), va="top", ha="left", fontdict=_MONO)


def _name_jaw_contacts(ax) -> None:
    """Say "jaw contact ends" in a jaw grasp's legend where the drawing says "fingers"."""
    legend = ax.get_legend()
    for t in [] if legend is None else legend.get_texts():
        if t.get_text().endswith(" fingers"):
            t.set_text(t.get_text().replace(" fingers", " jaw contact ends"))


def _task_rows(plan, k) -> list[str]:
    """Return the task lines of a grasp page: the required force, the verdict, the forces."""
    g = plan.grasps
    f, low = float(g.required_force[k]), float(g.required_low[k])
    limit = getattr(plan.params.gripper, "max_force", None)
    if not math.isfinite(f):
        rows = ["task: no force holds it (the part turns or slips whatever the grip)"]
    elif plan.params.task.top_down:
        rows = [f"task: required force {f:.4g} N per finger (certified: the exact force is in "
                f"[{low:.4g}, {f:.4g}])"]  # fmt: skip
    else:
        rows = [f"task: required force {f:.4g} N per finger (exact)"]
    if limit is not None and math.isfinite(f):
        verdict = "holds" if g.holds[k] else "does not hold"
        rows.append(f"max force {limit:g} N: {verdict}, margin {g.task_margin[k]:.3g}, "
                    f"max payload {g.max_payload[k]:.3g} kg")  # fmt: skip
    forces = g.contact_forces[k]
    if np.isfinite(forces).all():
        rows.append("contact forces at the worst load, N (normal, in-plane friction, vertical):")
        cells = [f"{i + 1}: ({a:.3g}, {b:.3g}, {c:.3g})" for i, (a, b, c) in enumerate(forces)]
        rows += ["  " + "  ".join(cells[j : j + 3]) for j in range(0, len(cells), 3)]
    return rows


#: Most force-closure grasps whose least friction ``planargrasp report`` asks the plan for
#: (``plan(..., distribution=DISTRIBUTION_SAMPLE)``: a seeded sample above it).
DISTRIBUTION_SAMPLE = 50_000


def _least_friction(plan):
    """Return the plan's least friction over its force-closure grasps (or a sample), a title."""
    if plan.fc_min_friction is not None:
        return plan.fc_min_friction, None
    d = plan.distribution
    if d is None:
        return None, None
    title = f"friction needed (sample of {len(d.indices):,} of {d.total:,})" if d.sampled else None
    return d.min_friction, title


#: Fewest distinct values (to 4 significant digits) a histogram is drawn for; fewer are
#: listed as text instead (a histogram of 3 bars says less, and its axis labels collide).
FEW_VALUES = 5


def _few_values(ax, values, what, counted=None) -> bool:
    """List ``values`` as text in ``ax`` when they have fewer than FEW_VALUES distinct ones."""
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v)]
    if counted is not None and int(np.sum(counted.counts)):
        return False  # exact counts over every force-closure grasp: a histogram
    distinct = sorted({f"{x:.4g}" for x in v}, key=float)
    if len(distinct) >= FEW_VALUES:
        return False
    ax.set_axis_off()
    listed = ", ".join(distinct) if distinct else "none"
    ax.text(0.5, 0.5, f"{what}: {len(v)} grasps, {len(distinct)} distinct values\n{listed}\n"
            f"(no histogram below {FEW_VALUES} distinct values)", ha="center", va="center",
            fontsize=8, wrap=True, transform=ax.transAxes)  # fmt: skip
    return True


def _distribution_page(plan, fig, fc_epsilon, fc_min_friction, fc_indices, mf_title=None):
    g = plan.grasps
    fig.suptitle("Distributions over the force-closure grasps", fontsize=13, fontweight="bold")
    top, mid, low = fig.subfigures(3, 1, height_ratios=[1.0, 0.8, 1.2])
    a1, a2 = top.subplots(1, 2)
    hist = plan.histogram if fc_epsilon is None else None
    eps = g.epsilon if fc_epsilon is None else fc_epsilon
    mins = g.min_friction if fc_min_friction is None else fc_min_friction
    idx = g.indices if fc_indices is None else fc_indices
    weights = None
    if fc_indices is None and plan.histogram is not None:  # exact counts, no list of grasps
        idx = np.arange(len(plan.contacts))[:, None]
        weights = plan.histogram.usage
    full = fc_epsilon is not None or hist is not None
    if not _few_values(a1, eps, "grasp margin ε", hist):
        plotting.plot_epsilon_histogram(eps, a1, marks=g.epsilon if full else None,
                                        histogram=hist)  # fmt: skip
        a1.ticklabel_format(axis="x", useOffset=False)
        if not full:
            a1.set_title("grasp margin ε (top grasps only)", fontsize="medium")
    if not _few_values(a2, mins, "friction needed"):
        plotting.plot_min_friction_histogram(
            mins,
            a2,
            mu=plan.params.mu,
            marks=g.min_friction if fc_min_friction is not None else None,
        )
        a2.ticklabel_format(axis="x", useOffset=False)
        if fc_min_friction is None:
            a2.set_title("friction needed (top grasps only)", fontsize="medium")
        elif mf_title:
            a2.set_title(mf_title, fontsize="medium")
    if g.jaw_center is not None and fc_indices is None:
        mid.text(0.5, 0.5, "contact usage: not drawn for a parallel jaw (its contacts are the "
                 "ends of the top grasps' jaw contacts, each used once)", ha="center",
                 va="center", fontsize=9)  # fmt: skip
        return
    what = "force-closure grasps" if fc_indices is not None or weights is not None else "top grasps"
    plotting.plot_contact_usage(plan.contacts, idx, mid.add_subplot(), shape=plan.shape,
                                weights=weights, what=what)  # fmt: skip
    if plan.shape is not None:
        plotting.plot_usage_on_shape(plan.shape, plan.contacts, idx, low.add_subplot(),
                                     weights=weights)  # fmt: skip


def write_report(
    plan,
    path,
    *,
    format: Literal["pdf", "png", "html"] | None = None,
    top: int | None = None,
    full: bool = False,
    axes: int = 300,
    rng=0,
    dpi: int = 110,
    fc_epsilon=None,
    fc_min_friction=None,
    fc_indices=None,
    progress: bool | None = False,
) -> list[Path]:
    """Write a plan's report.

    Parameters
    ----------
    plan : Plan or list of Plan
        The result of :func:`planargrasp.plan`; a list (the parts of a sheet) gives one sheet
        per part (each followed by its appendix with ``full``).
    path : str or os.PathLike
        The PDF to write; for ``format="png"`` the pages go to ``<stem>-01.png``,
        ``<stem>-02.png``, ... next to it; for ``format="html"`` one self-contained page
        (:func:`planargrasp.report_html.write_html_report`: the picture and the table of the
        top grasps; ``axes``, ``rng``, ``dpi``, the ``fc_*`` arrays and ``progress`` do not
        apply).
    format : {"pdf", "png", "html"}, optional
        Default: from the suffix of ``path`` (``.pdf``, ``.png``, ``.html`` or ``.htm``).
    top : int, optional
        Grasps in the sheet's table and drawing (default all of the plan's, at most 10)
        and, with ``full``, in the gallery and with a page each (default all of them).
    full : bool, default False
        Follow each sheet with its appendix: the part page (samples, parameters,
        conventions, notes), the gallery, a page per grasp with its central axes, and the
        distributions (``planargrasp report --full``).
    axes : int, default 300
        Random central axes per grasp page (``full`` only).
    rng : int, default 0
        Seed of the random central axes (the same seed gives the same bytes).
    dpi : int, default 110
        Resolution of PNG pages.
    fc_epsilon : (F,) float, optional
        Epsilon of every force-closure grasp of the search, for the histogram; default the
        plan's ``fc_epsilon`` if it has them, else the top grasps only (said on the
        page).
    fc_min_friction : (F,) float, optional
        Least friction of every force-closure grasp (default the plan's ``fc_min_friction``,
        or its :attr:`~planargrasp.Plan.distribution` sample, which ``planargrasp report``
        asks for; else the top grasps only).
    fc_indices : (F, m) int, optional
        Contact indices of every force-closure grasp, for the contact-usage view (default as
        above, ``fc_indices``).
    progress : bool or None, default False
        A progress line over the pages when writing takes more than a second; None shows it
        only when stderr is a terminal (the command line).

    Returns
    -------
    list of pathlib.Path
        The files written (one PDF, or one PNG per page); :func:`page_count` pages per plan.

    Raises
    ------
    InputError
        On an unknown format, a bad ``top``, ``fc_*`` arrays without ``full``, or a ``path``
        whose folder does not exist.

    Examples
    --------
    What ``planargrasp report SHAPE --out report.pdf`` does, and with ``--full``::

        write_report(plan(shape), "report.pdf")
        write_report(plan(shape, distribution=DISTRIBUTION_SAMPLE), "report.pdf", full=True)
    """
    format = report_format(path, format)
    if top is not None:
        top = integer("top", top, low=0)
    folder = Path(path).parent
    if not folder.is_dir():  # before planning pages (matplotlib would say FileNotFoundError)
        what = "is not a folder" if folder.exists() else "does not exist"
        raise InputError(f"path {path}: the folder {folder} {what}; create it first")
    if format == "html":
        from planargrasp.report_html import write_html_report

        return write_html_report(plan, path, top=top)
    path = Path(path)
    plans = list(plan) if isinstance(plan, list | tuple) else [plan]
    if len(plans) > 1 and any(a is not None for a in (fc_epsilon, fc_min_friction, fc_indices)):
        raise InputError("fc_epsilon, fc_min_friction, fc_indices: for one plan only")
    if not full and any(a is not None for a in (fc_epsilon, fc_min_friction, fc_indices)):
        raise InputError(
            "fc_epsilon, fc_min_friction, fc_indices: they draw the appendix's "
            "distributions; give full=True"
        )

    def pages():  # one plan after the other (a sheet of parts: one each)
        fc = (fc_epsilon, fc_min_friction, fc_indices)
        every = (fig for one in plans
                 for fig in _pages(one, top=top, full=full, axes=axes, rng=rng, fc=fc))  # fmt: skip
        if progress is False:
            yield from every
            return
        from tqdm import tqdm

        yield from tqdm(every, desc="report pages", unit="pages", delay=1.0, leave=False,
                        disable=None if progress is None else not progress)  # fmt: skip

    return _write_pages(pages(), path, format, dpi)


def _pages(one, *, top, full, axes, rng, fc):
    """Yield the figures of one plan's pages: its sheet, then with ``full`` its appendix."""
    from matplotlib.figure import Figure

    fc_epsilon, fc_min_friction, fc_indices = fc
    fig = Figure(figsize=A4)
    _sheet_page(one, fig, rows=10 if top is None else min(top, 10))
    yield fig
    if not full:
        return
    n = len(one.grasps) if top is None else min(top, len(one.grasps))
    eps = one.fc_epsilon if fc_epsilon is None else fc_epsilon
    idx = one.fc_indices if fc_indices is None else fc_indices
    mins, mf_title = (fc_min_friction, None)
    if mins is None:
        mins, mf_title = _least_friction(one)
    fig = _figure()
    _part_page(one, fig)
    yield fig
    for start in range(0, max(n, 1), GALLERY_PER_PAGE):
        fig = _figure()
        _gallery_page(one, fig, start, min(GALLERY_PER_PAGE, n - start))
        yield fig
    for k in range(n):
        fig = _figure()
        _grasp_page(one, fig, k, count=axes, rng=np.random.default_rng([rng, k]))
        yield fig
    fig = _figure()
    _distribution_page(one, fig, eps, mins, idx, mf_title)
    yield fig


def _write_pages(pages, path: Path, format: str, dpi: int) -> list[Path]:
    """Write the figures ``pages`` as one PDF or numbered PNGs; return the files written."""
    # Every page is written under a temporary name, and renamed into place only once all of
    # them are: an error or an interruption never leaves a partial report.
    final = [path] if format == "pdf" else []
    temps = []
    try:
        if format == "pdf":
            from matplotlib.backends.backend_pdf import PdfPages

            temps.append(_temporary(path))
            with PdfPages(temps[0], metadata={"CreationDate": None, "ModDate": None}) as pdf:
                for fig in pages:
                    pdf.savefig(fig)
        else:
            stem = path.with_suffix("")
            for i, fig in enumerate(pages, start=1):
                final.append(Path(f"{stem}-{i:02d}.png"))
                temps.append(_temporary(final[-1]))
                fig.savefig(temps[-1], dpi=dpi, format="png")
        for tmp, out in zip(temps, final, strict=True):
            os.replace(tmp, out)
    finally:
        for tmp in temps:
            tmp.unlink(missing_ok=True)
    return final


def _temporary(path: Path) -> Path:
    return path.with_name(f".{path.name}.tmp")
