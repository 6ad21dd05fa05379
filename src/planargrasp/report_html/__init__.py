"""HTML reports: one self-contained page of a plan, its picture and its table of grasps.

``planargrasp report SHAPE ... --out report.html`` (or ``write_report(plan, "r.html")``) writes
one file that opens offline and makes no request of any kind: the part and its top grasps as
inline SVG in the part's units (y up), a sortable table with named, unit-bearing columns,
filters by friction and by margins, highlights, tooltips and a copy of a grasp's record. The
picture and the table are written here, server side; the small inline script only enhances
them. The same plan gives the same bytes (no dates, stable number formatting, sorted keys).

With ``compare=True`` (``report ... --compare SPEC``) two to four plans of one part come side
by side at one scale; :func:`write_site` (``planargrasp db report DB --out DIR``) writes a
database as an index page and a page per part.

What the pages promise to scripts and browser tests (kept stable):

- a plan's section: ``section.plan#{p}plan[data-prefix="{p}"][data-fingers][data-gripper]``
  with ``p`` = ``p1-``, ``p2-``, ...; its picture ``svg.picture#{p}svg``, each grasp
  ``g.grasp#{p}g{rank}[data-rank]`` (``.best`` the first, ``.hl`` hovered, ``.sel`` selected,
  ``.off`` filtered out; ``path.jaw`` its pads; shown with ``.hl``/``.sel``: ``path.jaw-open``
  where they come down, ``path.jaw-band`` and ``path.jaw-ray`` a jaw's certified region),
  ``use#{p}top-sel`` and ``use#{p}top-hl`` (the marked grasps drawn on top,
  ``href="#{p}g{rank}"``); its table ``table.grasps#{p}table``, headers
  ``th[data-key][data-type]``, rows ``tr#{p}r{rank}[data-rank]``, cells ``td[data-v]`` (the
  exact value); the filters ``form#{p}filters`` (``#{p}mu-slider``, ``#{p}mu``,
  ``input[data-key][data-op]``, ``#{p}status``), ``#{p}copy``, ``#{p}copied``, ``#{p}detail``,
  ``#{p}tip`` and the records ``script#{p}data``;
- the compare view: ``section.compare#compare[data-plans]``, its panels
  ``figure.panel#c{k}-panel[data-plan="p{k}-"][data-fingers][data-gripper]`` each holding
  ``svg.picture.panel#c{k}-svg`` (grasps ``g.grasp#c{k}-g{rank}``), every ``svg`` of the page
  with the same ``viewBox``, and
  ``table#compare-table`` with rows ``tr#c{k}-row[data-plan][data-fingers][data-gripper]``
  and ``td[data-v]``;
- on a page of several plans (the compare view, a part's page, the index's parameter sets):
  ``form#plans-filter`` with ``select#plans-fingers`` and ``select#plans-gripper`` (value
  ``""``: any) where the plans differ and ``output#plans-count``, or ``p.plans`` when they do
  not;
- a database's index: ``table#index-table`` with headers ``th[data-key]`` (``thumb``,
  ``name``, ``units``, ``area``, ``set-{id}`` per parameter set (``[data-fingers]
  [data-gripper]``), ``status``;
  ``data-type`` ``text``, ``num`` or ``none``: not sortable), rows ``tr[data-key]
  [data-failed="0"|"1"]`` (``td[data-v]``; ``td.failed`` a failure), thumbnails
  ``svg.thumb`` (``path.thumb-part``, ``circle.thumb-finger``), the filters
  ``form#index-filters`` (``#index-filter`` name text, ``#index-show`` ``all|ok|failed``,
  ``#index-min`` a best margin at least) and the count ``output#index-count``; a part's page
  ``header#part[data-key]``, ``ul#failures`` and one plan section per stored parameter set.

Modules: ``_svg`` (the picture), ``_table`` (the columns, rows and records), ``_script`` (the
style and the scripts), ``_page`` (the document), ``_compare`` (the compare view), ``_filter``
(the fingers and gripper filter), ``_site`` (a database's pages), ``_files`` (atomic writes).
"""

from __future__ import annotations

from pathlib import Path

from planargrasp._checks import integer
from planargrasp.errors import InputError
from planargrasp.report_html._compare import check_comparable, plan_labels
from planargrasp.report_html._files import write_atomic
from planargrasp.report_html._page import page_html
from planargrasp.report_html._site import PartEntry, index_html, write_site

PartEntry.__module__ = __name__

__all__ = [
    "PartEntry",
    "check_comparable",
    "html_report",
    "index_html",
    "plan_labels",
    "site_server",
    "write_html_report",
    "write_site",
]


def html_report(plan, *, top: int | None = None, compare: bool = False) -> str:
    """Return the HTML report of a plan (or of a list of plans, one section each).

    Parameters
    ----------
    plan : Plan or list of Plan
    top : int, optional
        Grasps drawn and listed per plan (default all of the plan's).
    compare : bool, default False
        ``plan`` is two to four plans of one part (other grippers, friction, finger counts):
        the page opens with them side by side, and every picture on it has the same view
        box, so the same scale. Plans of other parts (or in other units) are refused.

    Returns
    -------
    str
        The whole document.

    Examples
    --------
    >>> import planargrasp as pg
    >>> sq = pg.load([(0, 0), (4, 0), (4, 4), (0, 4)], name="square")
    >>> page = html_report(pg.plan(sq, count=12, mu=0.5, top=2))
    >>> page.startswith("<!DOCTYPE html>"), page.count('id="p1-g')
    (True, 2)
    """
    if top is not None:
        top = integer("top", top, low=0)
    plans = list(plan) if isinstance(plan, list | tuple) else [plan]
    return page_html(plans, top, compare=bool(compare))


def write_html_report(plan, path, *, top: int | None = None, compare: bool = False) -> list[Path]:
    """Write the HTML report of a plan (or plans) to ``path``, atomically.

    The page is written under a temporary name next to ``path`` and renamed into place: an
    error never leaves a partial file.

    Parameters
    ----------
    plan : Plan or list of Plan
    path : str or os.PathLike
        The ``.html`` file to write.
    top : int, optional
        Grasps per plan (default all).
    compare : bool, default False
        Side by side at one scale (see :func:`html_report`).

    Returns
    -------
    list of pathlib.Path
        ``[path]``.
    """
    data = html_report(plan, top=top, compare=compare).encode("utf-8")
    return [write_atomic(path, data)]


def site_server(folder, port: int = 8000):
    """Return an HTTP server of ``folder`` on 127.0.0.1 (Python's own ``http.server``).

    Nothing is served until ``serve_forever()`` is called; ``shutdown()`` (from another
    thread) stops it and ``server_close()`` frees the port.

    Parameters
    ----------
    folder : str or os.PathLike
        The site's folder.
    port : int, default 8000
        The port (0: any free one; ``server.server_port`` says which).

    Returns
    -------
    http.server.ThreadingHTTPServer
    """
    import functools
    import http.server

    port = integer("port", port, low=0)
    if port > 65535:
        raise InputError(f"port: expected 0 to 65535, got {port}")
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(folder))
    return http.server.ThreadingHTTPServer(("127.0.0.1", port), handler)
