"""The site of a grasp database: an index page of every part, and a page per part.

``index.html`` lists every stored part (a tiny inline SVG of its outline and its best grasp,
its name, units, area, the best margin of each stored parameter set, its failures) in a table
that a small inline script sorts and filters; each part links to ``parts/<safe-name>.html``,
an HTML report (as ``planargrasp report``) with a section per stored parameter set. Links are
relative, so the folder works from the file system. Every page is written atomically; the
part pages an earlier site wrote for parts no longer stored are removed (nothing else); the
database is only read.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from html import escape
from pathlib import Path

import numpy as np

from planargrasp.errors import InputError
from planargrasp.report_html._files import write_atomic
from planargrasp.report_html._filter import hand_text, kind_attrs, plans_filter_html
from planargrasp.report_html._page import document, page_html
from planargrasp.report_html._script import INDEX_SCRIPT, INDEX_STYLE, PLANS_SCRIPT, STYLE
from planargrasp.report_html._table import _g4, value_text

__all__ = ["PartEntry", "index_html", "page_names", "thumbnail_svg", "write_site"]

#: The thumbnail's box (SVG user units) and the outline's simplification (of its size).
THUMB, SIMPLIFY = 100, 0.01


@dataclass(frozen=True)
class PartEntry:
    """One row of a database's index: a part, its best margins, its failures.

    Parameters
    ----------
    name : str
        The part's name.
    key : str
        Its content key (a load failure: its source file).
    units : str or None
    area : float
        In ``units`` squared (NaN: not loaded).
    page : str or None
        Its page, relative to the index (``parts/NAME.html``); None for a part that failed
        to load.
    shape : Shape or None
        The outline of the thumbnail (None: no thumbnail).
    best : (m, 2) array or None
        The contact points of the grasp drawn on the thumbnail.
    margins : dict
        ``{paramset_id: best epsilon}`` of each stored result (NaN: no grasp found).
    failed : dict
        ``{paramset_id: "Error: message"}`` of each failed result (``0``: the load).
    """

    name: str
    key: str
    units: str | None
    area: float
    page: str | None
    shape: object = None
    best: object = None
    margins: dict = field(default_factory=dict)
    failed: dict = field(default_factory=dict)


def _safe(name: str) -> str:
    stem = re.sub(r"[^A-Za-z0-9._-]+", "_", name).lstrip(".")
    return stem or "part"


def page_names(parts) -> list[str]:
    """Return each part's page, ``parts/<safe-name>.html``, its key added where names clash.

    Parameters
    ----------
    parts : list of dict
        With ``name`` and ``key``.

    Returns
    -------
    list of str
        Relative paths; two names that differ only in case clash too (some file systems
        do not tell them apart).

    Examples
    --------
    >>> page_names([{"name": "gear 1", "key": "ab" * 16}, {"name": "a/b", "key": "cd" * 16}])
    ['parts/gear_1.html', 'parts/a_b.html']
    """
    keys: dict[str, set] = {}
    for p in parts:
        keys.setdefault(_safe(p["name"]).lower(), set()).add(p["key"])
    out = []
    for p in parts:
        stem = _safe(p["name"])
        if len(keys[stem.lower()]) > 1:
            stem = f"{stem}-{p['key'][:12]}"
        out.append(f"parts/{stem}.html")
    return out


def _ring(coords, scale, x0, y1) -> str:
    pts = [(round((x - x0) * scale), round((y1 - y) * scale)) for x, y in coords[:-1]]
    pts = [p for k, p in enumerate(pts) if k == 0 or p != pts[k - 1]]
    return "M" + "L".join(f"{x} {y}" for x, y in pts) + "Z" if len(pts) > 2 else ""


def thumbnail_svg(shape, best=None) -> str:
    """Return a tiny SVG of an outline (simplified, integer coordinates) and a grasp's points.

    Parameters
    ----------
    shape : Shape or None
    best : (m, 2) array, optional
        Contact points drawn as dots.

    Returns
    -------
    str
        ``<svg class="thumb">`` in a 100 x 100 box (the part's aspect kept, y up), a few
        hundred bytes; an empty box without a shape.
    """
    head = f'<svg class="thumb" viewBox="0 0 {THUMB} {THUMB}" aria-hidden="true">'
    if shape is None:
        return head + "</svg>"
    x0, y0, x1, y1 = shape.bounds
    span = max(x1 - x0, y1 - y0) or 1.0
    scale = (THUMB - 8) / span
    dx, dy = (THUMB - (x1 - x0) * scale) / 2, (THUMB - (y1 - y0) * scale) / 2
    simple = shape.geometry.simplify(SIMPLIFY * span, preserve_topology=True)
    polys = getattr(simple, "geoms", [simple])
    rings = [r for q in polys for r in (q.exterior, *q.interiors)]
    d = "".join(_ring(list(r.coords), scale, x0 - dx / scale, y1 + dy / scale) for r in rings)
    body = [f'<path class="thumb-part" d="{d}"/>']
    if best is not None:
        for x, y in np.asarray(best, float):
            cx, cy = round((x - x0) * scale + dx), round((y1 - y) * scale + dy)
            body.append(f'<circle class="thumb-finger" cx="{cx}" cy="{cy}" r="4"/>')
    return head + "".join(body) + "</svg>"


def _margin_cell(entry: PartEntry, psid: int) -> str:
    if psid in entry.failed:
        why = escape(entry.failed[psid])
        return f'<td class="failed" data-v="NaN" title="{why}">failed</td>'
    if psid not in entry.margins:
        return '<td data-v="NaN">-</td>'
    m = float(entry.margins[psid])
    text = "none" if math.isnan(m) else _g4(m)
    if entry.page:  # the set's section on the part's page
        j = sorted(entry.margins).index(psid)
        text = f'<a href="{escape(entry.page)}#p{j + 1}-plan">{text}</a>'
    return f'<td data-v="{value_text(m)}">{text}</td>'


def _row(entry: PartEntry, paramsets) -> str:
    name = escape(entry.name)
    link = f'<a href="{escape(entry.page)}">{name}</a>' if entry.page else name
    failures = len(entry.failed)
    status = f"failed ({failures})" if failures else "ok"
    title = "; ".join(f"set {k}: {v}" if k else v for k, v in sorted(entry.failed.items()))
    area = "-" if math.isnan(entry.area) else f"{entry.area:.6g}"
    cells = [
        f'<td class="thumb">{thumbnail_svg(entry.shape, entry.best)}</td>',
        f'<td class="name" data-v="{name}">{link}</td>',
        f'<td data-v="{escape(entry.units or "")}">{escape(entry.units or "-")}</td>',
        f'<td data-v="{value_text(entry.area)}">{area}</td>',
        *(_margin_cell(entry, p["paramset_id"]) for p in paramsets),
        f'<td data-v="{failures}"' + (f' class="failed" title="{escape(title)}"' if failures
                                      else "") + f">{status}</td>",
    ]  # fmt: skip
    return (f'<tr data-key="{escape(entry.key)}" data-failed="{int(bool(failures))}">'
            + "".join(cells) + "</tr>")  # fmt: skip


def index_html(entries, paramsets, *, title: str = "grasp database") -> str:
    """Return the index page of a database's parts.

    Parameters
    ----------
    entries : list of PartEntry
        One row each, in this order.
    paramsets : list of dict
        The stored parameter sets, ``paramset_id``, ``options``, ``fingers`` and optionally
        ``params`` (its gripper; as ``GraspDatabase.stats()["paramsets"]``): one margin
        column each, which the fingers and gripper filter shows or hides.
    title : str
        The page's title (the database's name).

    Returns
    -------
    str
        One self-contained HTML document (no request of any kind).
    """
    heads = ['<th scope="col" data-key="thumb" data-type="none">part</th>',
             '<th scope="col" data-key="name" data-type="text">name</th>',
             '<th scope="col" data-key="units" data-type="text">units</th>',
             '<th scope="col" data-key="area" data-type="num">area</th>']  # fmt: skip
    legend, kinds = [], []
    for p in paramsets:
        k, options = p["paramset_id"], escape(p["options"])
        kinds.append((p["fingers"], hand_text((p.get("params") or {}).get("gripper"))))
        heads.append(f'<th scope="col" data-key="set-{k}" data-type="num" title="{options}"'
                     f'{kind_attrs(*kinds[-1])}>set {k} <span class="unit">[epsilon]</span>'
                     "</th>")  # fmt: skip
        legend.append(f"<dt>set {k}</dt><dd>{options}</dd>")
    heads.append('<th scope="col" data-key="status" data-type="num">status</th>')
    choose = plans_filter_html(kinds, "parameter sets")
    failed = sum(1 for e in entries if e.failed and e.page)
    unread = sum(1 for e in entries if not e.page)
    rows = "".join(_row(e, paramsets) for e in entries)
    body = [
        f"<h1>planargrasp database: {escape(title)}</h1>",
        f'<p id="index-summary">{len(entries) - unread} part(s), {len(paramsets)} parameter '
        f"set(s), {failed} part(s) with a failed plan, {unread} file(s) that failed to load. "
        "Each margin is the best grasp's epsilon (L1) of that set (none: no "
        "force-closure grasp found); a name links to the part's page. The dots on a "
        "thumbnail are the best of its grasps.</p>",
        f'<details open><summary>Parameter sets</summary><dl class="facts">{"".join(legend)}'
        "</dl></details>",
        '<form class="filters" id="index-filters" hidden>'
        '<label>name contains <input type="search" id="index-filter"></label>'
        '<label>show <select id="index-show"><option value="all">every part</option>'
        '<option value="ok">without failures</option><option value="failed">with failures'
        "</option></select></label>"
        '<label>a best margin at least <input type="number" id="index-min" step="any" '
        'placeholder="any"></label><button type="reset">clear</button>'
        '<output id="index-count"></output></form>',
        choose,
        f'<table class="grasps index" id="index-table"><thead><tr>{"".join(heads)}</tr>'
        f"</thead><tbody>{rows}</tbody></table>",
    ]
    script = INDEX_SCRIPT + PLANS_SCRIPT if choose.startswith("<form") else INDEX_SCRIPT
    return document(f"planargrasp database: {title}", body, STYLE + INDEX_STYLE, script)


def _part_page(entry: PartEntry, plans, psids, labels) -> str:
    """Return a part's page: its stored plans, one section each, and its failures."""
    units = entry.units or "no unit"
    sets = ", ".join(f'<a href="#p{j + 1}-plan">set {k}</a>' for j, k in enumerate(psids))
    nav = [
        '<nav><a href="../index.html">&larr; every part</a></nav>',
        f'<header class="part" id="part" data-key="{escape(entry.key)}">'
        f"<h1>{escape(entry.name)}</h1><p>units {escape(units)}, area "
        f"{entry.area:.6g}, key {escape(entry.key[:12])}; {len(psids)} stored plan(s)"
        + (f": {sets}" if sets else "")
        + f", {len(entry.failed)} failure(s)</p></header>",
    ]
    if entry.failed:
        items = "".join(f"<li>set {k}: {escape(v)}</li>" if k else f"<li>{escape(v)}</li>"
                        for k, v in sorted(entry.failed.items()))  # fmt: skip
        nav.append(f'<h2>Failures</h2><ul class="failures" id="failures">{items}</ul>')
    titles = [f"{entry.name}: parameter set {k} ({labels[k]})" for k in psids]
    return page_html(plans, None, header="\n".join(nav), titles=titles,
                     title=f"planargrasp database: {entry.name}")  # fmt: skip


def _out_folder(out) -> Path:
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: a file, not a folder (give a folder for the site)")
    (out / "parts").mkdir(parents=True, exist_ok=True)
    return out


#: What marks a part's page this module wrote (near its start: after the style).
PART_MARK, MARK_BYTES = b'<header class="part" id="part"', 32_768


def _stale_pages(out: Path, pages) -> list[Path]:
    """Return the part pages in ``out/parts`` that an older site wrote and ``pages`` do not.

    Only a file this module names and writes: ``parts/<safe-name>.html`` (a regular file, a
    safe stem), a planargrasp page with a part's header near its start. Anything else in
    the folder is left alone.
    """
    keep = {Path(p).name for p in pages}
    stale = []
    for path in sorted((out / "parts").glob("*.html")):
        if path.name in keep or path.is_symlink() or not path.is_file():
            continue
        if _safe(path.stem) != path.stem:
            continue
        with path.open("rb") as fh:
            head = fh.read(MARK_BYTES)
        if head.startswith(b"<!DOCTYPE html>") and b'content="planargrasp ' in head and \
                PART_MARK in head:  # fmt: skip
            stale.append(path)
    return stale


def write_site(db, out) -> list[Path]:
    """Write the site of a grasp database: ``index.html`` and ``parts/<name>.html`` per part.

    Parameters
    ----------
    db : GraspDatabase
        An open database (only read).
    out : str or os.PathLike
        The folder (created if missing; the files it already has of the same names are
        replaced, and the part pages an earlier site wrote there for parts no longer stored
        are removed, nothing else; a file there is refused).

    Returns
    -------
    list of pathlib.Path
        The pages written, the index first.
    """
    out = _out_folder(out)
    stats = db.stats()
    paramsets = stats["paramsets"]
    labels = {p["paramset_id"]: p["options"] for p in paramsets}
    parts = db.parts()
    plans: dict[str, list] = {p["key"]: [] for p in parts}
    for part, psid, _ in db.results():
        plans[part["key"]].append((psid, db.stored(part, psid)))
    failed: dict[str, dict] = {p["key"]: {} for p in parts}
    for f in stats["plan_failures"]:
        failed[f["key"]][f["paramset_id"]] = f"{f['error']}: {f['message']}"
    entries, written = [], []
    for part, page in zip(parts, page_names(parts), strict=True):
        stored = plans[part["key"]]
        shape = stored[0][1].shape if stored else None
        margins = {k: float(p.grasps.epsilon[0]) if len(p.grasps) else math.nan
                   for k, p in stored}  # fmt: skip
        best = max(((p.grasps.epsilon[0], -k, p) for k, p in stored if len(p.grasps)),
                   default=None, key=lambda t: t[:2])  # fmt: skip
        entry = PartEntry(part["name"], part["key"], part["units"], part["area"], page, shape,
                          None if best is None else best[2].grasps.points[0], margins,
                          failed[part["key"]])  # fmt: skip
        entries.append(entry)
        text = _part_page(entry, [p for _, p in stored], [k for k, _ in stored], labels)
        written.append(write_atomic(out / page, text.encode("utf-8")))
    for f in stats["load_failures"]:
        entries.append(
            PartEntry(
                Path(f["source"]).name,
                f["source"],
                None,
                math.nan,
                None,
                failed={0: f"load failed: {f['error']}: {f['message']}"},
            )
        )
    index = index_html(entries, paramsets, title=Path(stats["path"]).name)
    first = write_atomic(out / "index.html", index.encode("utf-8"))
    for path in _stale_pages(out, [e.page for e in entries if e.page]):
        path.unlink()
    return [first, *written]
