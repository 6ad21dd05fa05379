"""The picture of an HTML report: the part and its top grasps as inline SVG, in part units.

The drawing's frame is kept: coordinates are written in part units with y up, and one
transform (``matrix(1 0 0 -1 0 0)``) flips the picture for the screen. Strokes do not scale
with the units (``vector-effect: non-scaling-stroke`` in the page's style). Every grasp is one
``<g class="grasp">`` with its fingers, friction cones, inward normals, fingertip disks or jaw
pads (at contact, and dashed where they come down: shown with the grasp's highlight) and
certified regions, and a ``<title>`` (the browser's own tooltip, without script).
"""

from __future__ import annotations

import math
from html import escape

import numpy as np

__all__ = ["Numbers", "grasp_svg", "nice_length", "union_view", "view_box"]


class Numbers:
    """Format lengths of one picture: a fixed number of decimals for its size, stable text.

    Parameters
    ----------
    size : float
        The picture's size (the part's diagonal); lengths are written to about 1e-4 of it.

    Examples
    --------
    >>> f = Numbers(100.0)
    >>> f(1.23456), f(-0.0001), f(20.0)
    ('1.23', '0', '20')
    """

    def __init__(self, size: float):
        size = float(size) if math.isfinite(size) and size > 0 else 1.0
        self.decimals = max(0, 4 - math.floor(math.log10(size)))

    def __call__(self, x) -> str:
        text = f"{float(x):.{self.decimals}f}"
        if "." in text:
            text = text.rstrip("0").rstrip(".")
        return "0" if text in ("-0", "") else text

    def pair(self, p) -> str:
        """Return ``"x,y"``."""
        return f"{self(p[0])},{self(p[1])}"


def nice_length(span: float) -> float:
    """Return a scale-bar length: 1, 2 or 5 times a power of ten, about a fifth of ``span``.

    Examples
    --------
    >>> nice_length(100.0), nice_length(7.0), nice_length(0.3)
    (20.0, 1.0, 0.05)
    """
    target = max(float(span), 1e-300) / 5
    power = 10.0 ** math.floor(math.log10(target))
    for step in (5, 2, 1):
        if step * power <= target:
            return float(round(step * power, 12))
    return float(power)


def _ring_path(coords, f: Numbers) -> str:
    pts = np.asarray(coords, dtype=float)
    if len(pts) > 1 and (pts[0] == pts[-1]).all():
        pts = pts[:-1]
    return "M" + "L".join(f.pair(p) for p in pts) + "Z"


def _part_path(shape, f: Numbers) -> str:
    rings = []
    for poly in shape.parts:
        rings.append(_ring_path(poly.exterior.coords, f))
        rings += [_ring_path(r.coords, f) for r in poly.interiors]
    return "".join(rings)


def _cone(p, n, mu, length, f: Numbers) -> str:
    """Return a friction cone as a wedge: two edges and the arc between them (ccw)."""
    alpha, beta = math.atan(mu), math.atan2(n[1], n[0])
    a = p + length * np.array([math.cos(beta - alpha), math.sin(beta - alpha)])
    b = p + length * np.array([math.cos(beta + alpha), math.sin(beta + alpha)])
    r = f(length)
    return f"M{f.pair(p)}L{f.pair(a)}A{r},{r} 0 0 1 {f.pair(b)}Z"


def _arrow(p, n, length, f: Numbers) -> tuple[str, str]:
    """Return the inward normal's shaft and small triangular head, as two paths."""
    tip = p + length * n
    t = np.array([-n[1], n[0]])
    back = tip - 0.3 * length * n
    head = f"M{f.pair(tip)}L{f.pair(back + 0.14 * length * t)}L{f.pair(back - 0.14 * length * t)}Z"
    return f"M{f.pair(p)}L{f.pair(back)}", head


def _label(p, text, size, f: Numbers, cls="num") -> str:
    """Upright text at ``p`` inside the flipped picture (the text flips back)."""
    return (
        f'<text class="{cls}" transform="matrix(1 0 0 -1 {f(p[0])} {f(p[1])})" '
        f'font-size="{f(size)}">{escape(text)}</text>'
    )


def _jaw_paths(plan, k, f: Numbers, opened: bool = False) -> list[str]:
    """Return the two jaws at contact (``opened``: where they come down) as paths."""
    return [_ring_path(poly.exterior.coords, f) for poly in _jaw_polygons(plan, k, opened)]


def _jaw_region(plan, k, f: Numbers) -> str:
    """Return a jaw grasp's certified region: the offsets as a band, the angles' end lines.

    The band is the pads' centre line (along the closing axis, the opening long) slid
    sideways over the offset interval; the two lines are that centre line turned about the
    jaw's centre to the ends of the angle interval. Empty when the grasp has no region.
    """
    g = plan.grasps
    (o_lo, o_hi), (a_lo, a_hi) = g.regions[k]
    if np.isnan(o_lo):
        return ""
    c, th, h = g.jaw_center[k], float(g.jaw_theta[k]), float(g.jaw_opening[k]) / 2
    u, v = np.array([math.cos(th), math.sin(th)]), np.array([-math.sin(th), math.cos(th)])
    band = [c - h * u + o_lo * v, c + h * u + o_lo * v, c + h * u + o_hi * v, c - h * u + o_hi * v]
    lines = []
    for a in (a_lo, a_hi):
        w = np.array([math.cos(th + a), math.sin(th + a)])
        lines.append(f"M{f.pair(c - h * w)}L{f.pair(c + h * w)}")
    return (f'<path class="jaw-band" d="{_ring_path(band, f)}"/>'
            f'<path class="jaw-ray" d="{"".join(lines)}"/>')  # fmt: skip


def _region_paths(plan, k, f: Numbers) -> list[str]:
    """Certified contact regions of a fingered grasp: polylines along the outline."""
    from planargrasp.robust import boundary_point

    c, g = plan.contacts, plan.grasps
    out = []
    for j, (lo, hi) in enumerate(g.regions[k]):
        if np.isnan(lo) or c.ring is None:
            continue
        ring = int(c.ring[g.indices[k, j]])
        span = (hi - lo) % c.ring_length[ring]
        s = lo + np.linspace(0.0, span, 24)
        pts, _ = boundary_point(plan.shape, np.full(s.shape, ring), s)
        text = [f.pair(q) for q in pts]
        text = [t for j, t in enumerate(text) if j == 0 or t != text[j - 1]]
        out.append(f"M{text[0]}h0" if len(text) == 1 else "M" + "L".join(text))  # a point: a dot
    return out


def _grasp_group(plan, k, length, f: Numbers, title: str, prefix: str) -> str:
    """Return grasp ``k`` as one ``<g>``: pose, regions, cones, normals, fingers, numbers."""
    g, grip, mu = plan.grasps, plan.params.gripper, plan.params.mu
    p, n = g.points[k], g.normals[k]
    parts = [f"<title>{escape(title)}</title>"]
    if g.tip_centers is not None and grip is not None:
        r = f(grip.radius)
        parts += [f'<circle class="tip" cx="{f(x)}" cy="{f(y)}" r="{r}"/>'
                  for x, y in g.tip_centers[k]]  # fmt: skip
    if g.jaw_center is not None and grip is not None and plan.shape is not None:
        parts += [f'<path class="jaw" d="{d}"/>' for d in _jaw_paths(plan, k, f)]
        parts.append(f'<path class="jaw-open" d="{"".join(_jaw_paths(plan, k, f, True))}"/>')
    if g.regions is not None and g.jaw_center is not None:
        parts.append(_jaw_region(plan, k, f))
    if g.regions is not None and g.jaw_center is None and plan.shape is not None:
        parts += [f'<path class="region" d="{d}"/>' for d in _region_paths(plan, k, f)]
    cones = "".join(_cone(p[i], n[i], mu, length, f) for i in range(len(p)))
    parts.append(f'<path class="cone" d="{cones}"/>')
    arrows = [_arrow(p[i], n[i], 0.6 * length, f) for i in range(len(p))]
    parts.append(f'<path class="normal" d="{"".join(a for a, _ in arrows)}"/>')
    parts.append(f'<path class="head" d="{"".join(h for _, h in arrows)}"/>')
    dot = f(0.1 * length)
    parts += [f'<circle class="finger" cx="{f(x)}" cy="{f(y)}" r="{dot}"/>' for x, y in p]
    parts += [_label(p[i] - 0.3 * length * n[i], str(i + 1), 0.3 * length, f)
              for i in range(len(p))]  # fmt: skip
    best = " best" if k == 0 else ""
    return (f'<g class="grasp{best}" id="{prefix}g{k + 1}" data-rank="{k + 1}">'
            + "".join(parts) + "</g>")  # fmt: skip


def view_box(plan, n: int):
    """Return the view box ``(x0, y0, x1, y1)`` of a plan's picture with its best ``n`` grasps.

    Parameters
    ----------
    plan : Plan
    n : int
        Grasps drawn.

    Returns
    -------
    tuple of float
        The part, its contacts, the grasps' fingertips and jaws, a margin and room for the
        scale bar, in part units (y up).
    """
    return _view(plan, n, _size(plan) or 1.0)


def union_view(views):
    """Return the smallest view box holding every one of ``views`` (``(x0, y0, x1, y1)`` each).

    Parameters
    ----------
    views : iterable of tuple of float

    Returns
    -------
    tuple of float

    Examples
    --------
    >>> union_view([(0, 0, 2, 1), (-1, 0.5, 1, 3)])
    (-1, 0, 2, 3)
    """
    views = list(views)
    return (min(v[0] for v in views), min(v[1] for v in views),
            max(v[2] for v in views), max(v[3] for v in views))  # fmt: skip


def _view(plan, n, size):
    """Return the view box ``(x0, y0, x1, y1)``: the part, the contacts, the tips, a margin."""
    g, grip = plan.grasps, plan.params.gripper
    pts = [plan.contacts.points.reshape(-1, 2)]
    if n:
        pts.append(g.points[:n].reshape(-1, 2))
    if n and g.tip_centers is not None and grip is not None:
        r = float(grip.radius)
        t = g.tip_centers[:n].reshape(-1, 2)
        pts += [t - r, t + r]
    if n and g.jaw_center is not None and grip is not None and plan.shape is not None:
        import shapely

        for k in range(n):
            for poly in (*_jaw_polygons(plan, k), *_jaw_polygons(plan, k, True)):
                pts.append(np.asarray(shapely.get_coordinates(poly)))
    every = np.concatenate(pts)
    x0, y0 = every.min(axis=0)
    x1, y1 = every.max(axis=0)
    if plan.shape is not None:
        bx0, by0, bx1, by1 = plan.shape.bounds
        x0, y0, x1, y1 = min(x0, bx0), min(y0, by0), max(x1, bx1), max(y1, by1)
    pad = 0.1 * size
    return x0 - pad, y0 - 1.8 * pad, x1 + pad, y1 + pad  # room for the scale bar below


def _jaw_polygons(plan, k, opened: bool = False):
    """Return the two jaws of grasp ``k`` at contact (``grippers.jaw_polygons``).

    ``opened``: the jaws where they come down, ``descent_opening`` apart (external grasps:
    the maximum opening; internal ones: closed), as the PDF report draws them dashed.
    """
    from planargrasp.grippers import jaw_polygons

    g, grip = plan.grasps, plan.params.gripper
    width = grip.descent_opening if opened else float(g.jaw_opening[k])
    return jaw_polygons(grip, g.jaw_center[k], float(g.jaw_theta[k]), width, swept=False,
                        size=plan.shape.size, draw=True)  # fmt: skip


def _size(plan) -> float:
    if plan.shape is not None:
        return float(plan.shape.size)
    p = plan.contacts.points
    return float(np.hypot(*np.ptp(p, axis=0))) if len(p) else 1.0


def grasp_svg(
    plan, n: int, titles, *, prefix: str = "", unit: str = "units", view=None, cls="picture"
) -> str:
    """Return the inline SVG of a plan: the part, its contacts and its first ``n`` grasps.

    Parameters
    ----------
    plan : Plan
    n : int
        Grasps drawn (the best ``n``), one ``<g class="grasp" id="{prefix}g{rank}">`` each.
    titles : sequence of str
        Each grasp's ``<title>`` (its numbers, for the browser's tooltip).
    prefix : str, default ""
        Prefix of the element ids (one per plan on a page).
    unit : str, default "units"
        The unit of the scale bar's label.
    view : tuple of float, optional
        The view box ``(x0, y0, x1, y1)`` (default :func:`view_box`): pictures given the same
        one are drawn at the same scale.
    cls : str, default "picture"
        The ``<svg>``'s class.

    Returns
    -------
    str
        One ``<svg>`` element; the picture's user units are the part's units.
    """
    size = _size(plan) or 1.0
    f = Numbers(size)
    x0, y0, x1, y1 = _view(plan, n, size) if view is None else view
    w, h = x1 - x0, y1 - y0
    body = []
    if plan.shape is not None:
        body.append(f'<path class="part" d="{_part_path(plan.shape, f)}"/>')
    if len(plan.contacts):
        dots = "".join(f"M{f.pair(q)}h0" for q in plan.contacts.points)
        body.append(f'<path class="sample" d="{dots}"/>')
    cx, cy = plan.center
    arm = 0.02 * size
    body.append(f'<path class="center" d="M{f(cx - arm)},{f(cy)}h{f(2 * arm)}'
                f'M{f(cx)},{f(cy - arm)}v{f(2 * arm)}"/>')  # fmt: skip
    length = 0.12 * size
    body.append('<g class="grasps">')
    body += [_grasp_group(plan, k, length, f, titles[k], prefix) for k in range(n)]
    body.append("</g>")
    body += [f'<use class="top" id="{prefix}top-{c}"/>' for c in ("sel", "hl")]  # script
    bar = nice_length(w)
    bx, by = x0 + 0.05 * w, y0 + 0.06 * h
    body.append(f'<path class="scale" d="M{f(bx)},{f(by)}h{f(bar)}'
                f'M{f(bx)},{f(by - 0.01 * h)}v{f(0.02 * h)}'
                f'M{f(bx + bar)},{f(by - 0.01 * h)}v{f(0.02 * h)}"/>')  # fmt: skip
    body.append(_label((bx + bar + 0.015 * w, by - 0.012 * h), f"{bar:g} {unit}", 0.035 * h, f,
                       "scale-label"))  # fmt: skip
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" class="{cls}" id="{prefix}svg" '
        f'viewBox="{f(x0)} {f(-y1)} {f(w)} {f(h)}" role="img" '
        f'aria-label="the part and its top grasps, in {escape(unit)}">'
        f'<g transform="matrix(1 0 0 -1 0 0)">{"".join(body)}</g></svg>'
    )
