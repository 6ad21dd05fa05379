"""Measure planargrasp's SVG loader against librsvg on a real icon set.

Fetches an icon set from the npm registry (``npm pack``) into ``scripts/_cache/``, renders
every icon with ``rsvg-convert`` (Debian: ``apt-get install librsvg2-bin``) at 128x128,
thresholds the alpha channel (covered: alpha > 128/255, more than half the pixel),
rasterises the loaded geometry on the same grid (pixel centres with
``shapely.contains_xy``, the viewBox mapped as the renderer maps it: preserveAspectRatio
xMidYMid meet) and prints the intersection-over-union per icon. A pixel whose centre lies
exactly on an edge is half covered (alpha 128): it counts as uncovered on both sides.

The baseline, measured in the same run on the same grid, is trimesh's SVG loader
(``trimesh.load_path``, SVG coordinates taken as they come, y down), which needs
``lxml svg.path networkx rtree``; it is reported as missing when they cannot be imported.

An icon is *filled* when at least one of its shape elements (path, rect, circle, ellipse,
polygon, polyline, line) outside defs/symbol/clipPath/mask/pattern/marker has a computed
``fill`` other than ``none`` (inherited through groups, black by default). The others are
*stroke-only*; they are loaded with ``stroke=True`` and reported separately.

``--files A.svg B.svg ...`` measures local drawings instead, read as planargrasp reads them
(laser-cut sheets drawn with unfilled strokes load as outlines): the renderer draws only the
strokes, so the reference is what they enclose. The pixels librsvg paints (alpha > 0) are
the cuts; the unpainted pixels split into connected regions (4-connected, so that a region
does not leak through the corner between two stroke pixels), and two regions are
neighbours when one stroke (an 8-connected set of painted pixels) touches both. A region is
material when the fewest strokes crossed to reach it from the page border is odd: a loop
inside a loop is a hole, and pieces separated by cuts are all material. The IoU counts only
unpainted pixels (a stroke pixel belongs to both sides); it is printed per file with the
before figure of the same run when ``--before SRC`` names another source tree.

Usage::

    python scripts/svg_vs_librsvg.py [--set bootstrap-icons|simple-icons] [--limit N]
        [--size 128] [--only NAME ...] [--jobs 2] [--no-baseline]
    python scripts/svg_vs_librsvg.py --files A.svg ... [--size 1024] [--before SRC]
"""

from __future__ import annotations

import argparse
import io
import multiprocessing
import os
import statistics
import subprocess
import sys
import tarfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import shapely
from _bench import add_docs_table_option, run_main

HERE = Path(__file__).resolve().parent
CACHE = HERE / "_cache"
SIZE = 128
GOOD = 0.97

SHAPE_TAGS = {"path", "rect", "circle", "ellipse", "polygon", "polyline", "line"}
HIDDEN_TAGS = {"defs", "symbol", "clipPath", "mask", "pattern", "marker"}


def fetch(package: str) -> tuple[Path, str]:
    """Download and unpack ``package`` from npm into the cache; return its root and version."""
    CACHE.mkdir(exist_ok=True)
    tarballs = sorted(CACHE.glob(f"{package}-[0-9]*.tgz"))
    if not tarballs:
        subprocess.run(["npm", "pack", package, "--silent"], cwd=CACHE, check=True)
        tarballs = sorted(CACHE.glob(f"{package}-[0-9]*.tgz"))
    tarball = tarballs[-1]
    target = CACHE / tarball.name.removesuffix(".tgz")
    if not target.exists():
        with tarfile.open(tarball) as tar:
            tar.extractall(target, filter="data")
    root = target / "package" if (target / "package").exists() else target
    return root, target.name


def local(tag) -> str:
    return tag.rsplit("}", 1)[-1] if isinstance(tag, str) else ""


def style_value(element, name):
    value = element.get(name)
    for declaration in (element.get("style") or "").split(";"):
        key, _, val = declaration.partition(":")
        if key.strip() == name:
            value = val.strip()
    return value


def is_filled(root) -> bool:
    """Whether any rendered shape element has a computed fill other than none."""

    def visit(node, fill):
        own = style_value(node, "fill")
        fill = own.strip() if own is not None else fill
        name = local(node.tag)
        if name in HIDDEN_TAGS:
            return False
        if name in SHAPE_TAGS and fill != "none":
            return True
        return any(visit(child, fill) for child in node)

    return visit(root, "black")


def view_box(root):
    """``(x, y, w, h)``: the viewBox, or without one the page in user units (CSS px)."""
    box = root.get("viewBox")
    if box:
        vx, vy, vw, vh = (float(v) for v in box.replace(",", " ").split())
        return vx, vy, vw, vh
    px = {"": 1.0, "px": 1.0, "mm": 96 / 25.4, "cm": 96 / 2.54, "in": 96.0, "pt": 96 / 72,
          "pc": 16.0}  # fmt: skip

    def length(text):
        number = text.rstrip("abcdefghijklmnopqrstuvwxyz%")
        return float(number) * px[text[len(number) :]]

    return 0.0, 0.0, length(root.get("width") or "100"), length(root.get("height") or "100")


def grid_points(root, size):
    """User-unit (y up) coordinates of the pixel centres, as rsvg maps the viewBox."""
    vx, vy, vw, vh = view_box(root)
    scale = min(size / vw, size / vh)
    tx = (size - vw * scale) / 2
    ty = (size - vh * scale) / 2
    centres = np.arange(size) + 0.5
    px, py = np.meshgrid(centres, centres)  # row index = y down
    ux = (px - tx) / scale + vx
    uy = (py - ty) / scale + vy
    return ux, uy


def render(path: Path, size: int) -> np.ndarray:
    png = subprocess.run(
        ["rsvg-convert", "-w", str(size), "-h", str(size), "-f", "png", str(path)],
        check=True,
        capture_output=True,
    ).stdout
    from PIL import Image

    image = Image.open(io.BytesIO(png)).convert("RGBA")
    # more than half covered; a pixel whose centre lies exactly on an edge is half covered
    # (alpha 128) and counts as uncovered, as it does for shapely.contains_xy
    return np.asarray(image)[..., 3] > 128


def iou(a: np.ndarray, b: np.ndarray) -> float:
    union = np.logical_or(a, b).sum()
    if union == 0:
        return 1.0
    return float(np.logical_and(a, b).sum() / union)


def trimesh_mask(path: Path, ux, uy):
    import trimesh

    loaded = trimesh.load_path(str(path))
    polygons = list(loaded.polygons_full)
    if not polygons:
        return np.zeros(ux.shape, dtype=bool)
    # trimesh keeps SVG user coordinates with y down
    return shapely.contains_xy(shapely.union_all(polygons), ux, uy)


def measure(args):
    path, with_baseline, size = args
    from planargrasp.io._svg import read_svg

    out = {"name": path.stem, "error": None, "baseline": None, "baseline_error": None}
    try:
        root = ET.parse(path).getroot()
        out["filled"] = is_filled(root)
        ux, uy = grid_points(root, size)
        reference = render(path, size)
    except Exception as exc:  # a file the renderer or XML parser refuses: skip it
        out["filled"] = None
        out["error"] = f"reference failed: {exc}"
        return out
    out["reference_pixels"] = int(reference.sum())
    try:
        geometry, _unit, _mm = read_svg(path, stroke=not out["filled"])
        ours = shapely.contains_xy(geometry, ux, -uy)
        out["valid"] = bool(geometry.is_valid)
    except Exception as exc:
        ours = np.zeros(reference.shape, dtype=bool)
        out["error"] = f"{type(exc).__name__}: {exc}"
        out["valid"] = None
    out["iou"] = iou(ours, reference)
    if with_baseline:
        try:
            out["baseline"] = iou(trimesh_mask(path, ux, uy), reference)
        except Exception as exc:
            out["baseline"] = 0.0
            out["baseline_error"] = f"{type(exc).__name__}: {exc}"
    return out


def enclosed_by_strokes(painted: np.ndarray) -> np.ndarray:
    """Pixels a stroke-only drawing encloses: odd stroke-crossing depth from the border."""
    from scipy import ndimage
    from scipy.sparse import coo_array
    from scipy.sparse.csgraph import shortest_path

    free, n_free = ndimage.label(~painted)  # 4-connected
    cuts, n_cuts = ndimage.label(painted, structure=np.ones((3, 3)))
    # a free pixel next to a cut pixel: its region touches that cut
    pairs = set()
    for dy, dx in ((0, 1), (1, 0), (0, -1), (-1, 0)):
        shifted = np.roll(cuts, (dy, dx), axis=(0, 1))
        touch = (free > 0) & (shifted > 0)
        pairs.update(zip(free[touch].tolist(), shifted[touch].tolist(), strict=True))
    border = set(np.unique(np.r_[free[0], free[-1], free[:, 0], free[:, -1]]).tolist()) - {0}
    # nodes: 0 the outside, 1..n_free the regions, n_free+1.. the cuts (a crossing = 2 steps)
    rows = [0] * len(border) + [r for r, _ in pairs]
    cols = list(border) + [n_free + c for _, c in pairs]
    weights = [0.5] * len(border) + [0.5] * len(pairs)
    graph = coo_array((weights, (rows, cols)), shape=(n_free + n_cuts + 1,) * 2).tocsr()
    depth = shortest_path(graph, directed=False, indices=0)[1 : n_free + 1]
    crossings = np.where(np.isfinite(depth), np.round(depth - 0.5), 0).astype(int)
    material = np.r_[False, crossings % 2 == 1]
    return material[free]


def render_without_text(path: Path, size: int):
    """Render a drawing with its text left out, at its own aspect ratio (longer side ``size``).

    Returns the painted pixels (alpha > 0) and the user-unit coordinates (y down) of the
    pixel centres. Text is engraving or labels on a cut sheet, and planargrasp does not draw
    it.
    """
    import tempfile

    tree = ET.parse(path)
    root = tree.getroot()
    for parent in list(root.iter()):
        for child in list(parent):
            if local(child.tag) == "text":
                parent.remove(child)
    vx, vy, vw, vh = view_box(root)
    scale = size / max(vw, vh)
    width, height = max(round(vw * scale), 1), max(round(vh * scale), 1)
    with tempfile.TemporaryDirectory() as folder:
        stripped = Path(folder) / "drawing.svg"
        tree.write(stripped)
        png = subprocess.run(
            ["rsvg-convert", "-w", str(width), "-h", str(height), "-f", "png", str(stripped)],
            check=True,
            capture_output=True,
        ).stdout
    from PIL import Image

    painted = np.asarray(Image.open(io.BytesIO(png)).convert("RGBA"))[..., 3] > 0
    px, py = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    return painted, px * vw / width + vx, py * vh / height + vy


def measure_file(path: Path, size: int, source: str | None = None) -> dict:
    """IoU of a local drawing as loaded against what its strokes enclose when rendered."""
    code = (
        "import sys, warnings, shapely\n"
        "warnings.simplefilter('ignore')\n"
        "from planargrasp.io._svg import read_svg\n"
        "g = read_svg(sys.argv[1])[0]\n"
        "print(shapely.to_wkb(g, hex=True))\n"
    )
    env = dict(os.environ)
    if source is not None:
        env["PYTHONPATH"] = source
    done = subprocess.run(
        [sys.executable, "-c", code, str(path)], capture_output=True, text=True, env=env
    )
    painted, ux, uy = render_without_text(path, size)
    reference = enclosed_by_strokes(painted)
    if done.returncode != 0:
        return {"name": path.name, "iou": 0.0, "error": done.stderr.strip().splitlines()[-1]}
    geometry = shapely.from_wkb(done.stdout.strip())
    ours = shapely.contains_xy(geometry, ux, -uy)
    keep = ~painted
    parts = len(getattr(geometry, "geoms", [geometry]))
    return {"name": path.name, "iou": iou(ours & keep, reference & keep), "error": None,
            "parts": parts, "area": geometry.area}  # fmt: skip


def files_main(args) -> int:
    """Print the IoU of each local file (and of the ``--before`` source tree, same run)."""
    size = args.size if args.size != SIZE else 1024
    print(f"local drawings, rendered with librsvg, {size} px on the longer side, text left out;")
    print(
        "reference: what the painted strokes enclose (odd stroke-crossing depth from the "
        "border); IoU on unpainted pixels"
    )
    for name in args.files:
        path = Path(name)
        now = measure_file(path, size)
        line = f"  {path.name}: IoU {now['iou']:.4f}"
        if now["error"]:
            line += f" (load failed: {now['error']})"
        else:
            line += f", {now['parts']} part(s), area {now['area']:.1f}"
        if args.before:
            then = measure_file(path, size, args.before)
            line += f"; before ({args.before}): IoU {then['iou']:.4f}"
            line += f" (load failed: {then['error']})" if then["error"] else (
                f", {then['parts']} part(s), area {then['area']:.1f}"
            )  # fmt: skip
        print(line)
    return 0


def summarise(label, values, names, worst=8):
    if not values:
        print(f"  {label}: no icons")
        return
    values = np.asarray(values)
    good = int((values >= GOOD).sum())
    print(
        f"  {label}: IoU >= {GOOD}: {good}/{len(values)} = {100 * good / len(values):.2f} %,"
        f" median {statistics.median(values):.4f}, mean {values.mean():.4f},"
        f" min {values.min():.4f}"
    )
    order = np.argsort(values)[:worst]
    print("    worst: " + ", ".join(f"{names[i]} {values[i]:.3f}" for i in order))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--set", default="bootstrap-icons", choices=["bootstrap-icons", "simple-icons"]
    )
    parser.add_argument("--limit", type=int, default=None, help="only the first N icons (sorted)")
    parser.add_argument("--size", type=int, default=SIZE, help="grid size in pixels (128)")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="only these icons (file stems)")
    parser.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--no-baseline", action="store_true", help="skip trimesh's loader")
    parser.add_argument("--files", nargs="+", metavar="SVG", help="measure these local files")
    parser.add_argument(
        "--before", metavar="SRC", help="with --files: also load with this source tree (src/)"
    )
    add_docs_table_option(parser)
    args = parser.parse_args(argv)
    if args.files:
        return files_main(args)

    package_root, version = fetch(args.set)
    folder = package_root / "icons"
    files = sorted(folder.glob("*.svg"))
    if args.only:
        files = [f for f in files if f.stem in set(args.only)]
    if args.limit is not None:
        files = files[: args.limit]
    with_baseline = not args.no_baseline
    if with_baseline:
        try:
            import lxml  # noqa: F401
            import networkx  # noqa: F401
            import rtree  # noqa: F401
            import svg.path  # noqa: F401
            import trimesh  # noqa: F401
        except ImportError as exc:
            print(
                f"baseline: trimesh's SVG loader unavailable ({exc}); pip install lxml svg.path"
                " networkx rtree to measure it"
            )
            with_baseline = False

    start = time.perf_counter()
    with multiprocessing.Pool(args.jobs) as pool:
        tasks = [(f, with_baseline, args.size) for f in files]
        results = pool.map(measure, tasks, chunksize=8)
    elapsed = time.perf_counter() - start

    skipped = [r for r in results if r["filled"] is None]
    filled = [r for r in results if r["filled"]]
    strokes = [r for r in results if r["filled"] is False]
    print(
        f"icon set: {version} ({folder}), rendered with librsvg at {args.size}x{args.size},"
        f" alpha > 128/255, {elapsed:.0f} s on {args.jobs} processes"
    )
    print(
        f"icons: {len(results)}; filled: {len(filled)}; stroke-only: {len(strokes)};"
        f" not rendered by librsvg: {len(skipped)}"
    )
    print("planargrasp (svgelements + winding-number fill):")
    summarise("filled", [r["iou"] for r in filled], [r["name"] for r in filled])
    summarise("stroke-only, stroke=True", [r["iou"] for r in strokes], [r["name"] for r in strokes])
    errors = [r for r in filled + strokes if r["error"]]
    print(
        f"  load errors: {len(errors)}"
        + "".join(f"\n    {r['name']}: {r['error']}" for r in errors[:10])
    )
    invalid = [r["name"] for r in filled + strokes if r.get("valid") is False]
    print(f"  invalid geometries: {len(invalid)} {invalid[:10]}")
    if with_baseline:
        print("baseline, trimesh.load_path (same grid, same run):")
        summarise("filled", [r["baseline"] for r in filled], [r["name"] for r in filled])
        failed = [r for r in filled if r["baseline_error"]]
        print(f"  load errors: {len(failed)}")
    for r in skipped[:10]:
        print(f"  skipped {r['name']}: {r['error']}")
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
