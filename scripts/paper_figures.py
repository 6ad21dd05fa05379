"""Recreate, in kind, the examples of Bounab, Sidobre and Zaatri (Fig. 3 to 11).

Each example is a grasp on a bundled shape (contacts picked from its evenly sampled boundary),
a friction angle, and the verdict the paper's figure shows. The script checks every verdict
with the exact test (``planargrasp.closure.force_closure(..., method="exact")``) and the
property the figure illustrates (a torque region, a blocked force direction), then writes one
PNG per example: (a) the grasp, (b) the central axes of random grasp wrenches with the exact
regions where a torque sense is impossible.

    python scripts/paper_figures.py [--out docs/figures] [--axes 400] [--dpi 130]

The grasps are not the paper's (its figures give no coordinates); they were chosen on the
bundled shapes to show the same situations. The paper's own test, eq. (23), is also run and
its verdict printed next to the exact one.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from planargrasp import closure, plotting  # noqa: E402
from planargrasp import wrenchspace as ws  # noqa: E402
from planargrasp.contacts import sample_contacts  # noqa: E402
from planargrasp.shape import load  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SAMPLES = 48  # contacts sampled evenly on each shape; the examples pick among them


@dataclass(frozen=True)
class Example:
    """One figure: a grasp, a friction angle, the verdict and what the figure shows."""

    name: str
    paper: str
    shape: str
    indices: tuple[int, ...]
    angle_deg: float
    force_closure: bool
    shows: str  # "sweep", "no_ccw", "no_cw", "both", "blocked_down"
    caption: str


EXAMPLES = (
    Example(
        "fig03_three_fingers_5deg",
        "Fig. 3",
        "ellipse.geojson",
        (11, 23, 45),
        5.0,
        False,
        "one",
        "Three fingers, friction angle 5°: not force-closure. The contacts can push in every "
        "direction, but about the shaded points they cannot make one of the two torque senses.",
    ),
    Example(
        "fig05_three_fingers_20deg",
        "Fig. 5",
        "ellipse.geojson",
        (11, 23, 45),
        20.0,
        True,
        "sweep",
        "The same three contacts at friction angle 20°: force-closure; the central axes sweep "
        "the whole plane.",
    ),
    Example(
        "fig04_five_fingers_10deg",
        "Fig. 4",
        "hexagon.geojson",
        (7, 23, 31, 38, 46),
        10.0,
        False,
        "one",
        "Five fingers, friction angle 10°: not force-closure; one torque sense is impossible "
        "about the shaded points.",
    ),
    Example(
        "fig06_three_fingers_15deg",
        "Fig. 6",
        "triangle.wkt",
        (16, 25, 35),
        15.0,
        True,
        "sweep",
        "Three fingers, friction angle 15°: force-closure.",
    ),
    Example(
        "fig07_three_fingers_20deg",
        "Fig. 7",
        "l-shape.wkt",
        (0, 14, 33),
        20.0,
        True,
        "sweep",
        "Three fingers, friction angle 20°: force-closure.",
    ),
    Example(
        "fig08_three_fingers_10deg_no_cw",
        "Fig. 8",
        "l-shape.wkt",
        (12, 32, 47),
        10.0,
        False,
        "no_cw",
        "Three fingers, friction angle 10°: not force-closure; no clockwise (negative) torque "
        "about the shaded points.",
    ),
    Example(
        "fig09_three_fingers_10deg_no_down",
        "Fig. 9",
        "plate-with-hole.wkt",
        (9, 17, 41),
        10.0,
        False,
        "blocked_down",
        "Three fingers, friction angle 10°: not force-closure; the fingers cannot push the part "
        "along -y, and each torque sense is impossible somewhere.",
    ),
    Example(
        "fig10_four_fingers_10deg",
        "Fig. 10",
        "star.wkt",
        (6, 19, 27, 37),
        10.0,
        True,
        "sweep",
        "Four fingers, friction angle 10°: force-closure.",
    ),
    Example(
        "fig11_five_fingers_25deg",
        "Fig. 11",
        "ellipse.geojson",
        (2, 9, 16, 23, 30),
        25.0,
        True,
        "sweep",
        "Five fingers, friction angle 25°: force-closure.",
    ),
)

#: The two figures for the README.
README_FIGURES = ("fig03_three_fingers_5deg", "fig05_three_fingers_20deg")


def grasp_of(example):
    """Return ``(shape, points (m, 2), normals (m, 2), mu)`` of an example."""
    shape = load(ROOT / "shapes" / example.shape)
    contacts = sample_contacts(shape, count=SAMPLES)
    idx = np.array(example.indices)
    mu = math.tan(math.radians(example.angle_deg))
    return shape, contacts.points[idx], contacts.normals[idx], mu


def check(example, shape, p, n, mu):
    """Assert the exact verdict and the property the figure shows; return the paper's verdict."""
    exact = bool(closure.force_closure(p, n, mu, method="exact"))
    assert exact == example.force_closure, (
        f"{example.name}: the exact test says force_closure={exact}, "
        f"expected {example.force_closure}"
    )
    box = ws.view_box(p, shape.bounds)
    area = (box[2] - box[0]) * (box[3] - box[1])
    pos, neg = (
        ws.polygon_area(ws.torque_region(p, n, mu, box, sense=s)) / area
        for s in ("positive", "negative")
    )
    arcs = ws.blocked_directions(n, mu)
    down = any(((-math.pi / 2 - a) % (2 * math.pi)) < b - a for a, b in arcs)
    shows = {
        "sweep": pos == 0 and neg == 0 and len(arcs) == 0,
        "one": (pos > 0) != (neg > 0) and len(arcs) == 0,
        "no_cw": neg > 0 and pos == 0 and len(arcs) == 0,
        "blocked_down": down and pos > 0 and neg > 0,
    }[example.shows]
    assert shows, f"{example.name}: the figure does not show {example.shows!r}"
    return bool(closure.force_closure(p, n, mu, method="paper"))


def draw(example, shape, p, n, mu, *, axes, paper_verdict):
    """Return a two-panel figure: (a) the grasp, (b) its central axes."""
    fig = Figure(figsize=(12, 7.6), layout="constrained")
    a, b = fig.subplots(1, 2)
    verdict = "force-closure" if example.force_closure else "not force-closure"
    margins = None
    if example.force_closure:
        margins = {
            "epsilon": float(
                closure.epsilon(
                    p, n, mu, center=shape.centroid, torque_scale=shape.radius, norm="l1"
                )
            )
        }
    plotting.draw_grasp(
        shape,
        p,
        n,
        mu,
        a,
        margins=margins,
        legend="below",
        title=f"(a) {len(p)} fingers, friction angle α = {example.angle_deg:g}°: {verdict}",
    )
    plotting.draw_central_axes(shape, p, n, mu, b, count=axes, rng=0)
    b.set_title("(b) " + b.get_title())
    fig.suptitle(
        f"In kind of {example.paper} of Bounab et al. — exact test: {verdict}; "
        f"the paper's eq. (23): {'force-closure' if paper_verdict else 'not force-closure'}",
        fontsize=11,
    )
    return fig


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "figures")
    parser.add_argument("--axes", type=int, default=400, help="random central axes per figure")
    parser.add_argument("--dpi", type=int, default=100)
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for ex in EXAMPLES:
        shape, p, n, mu = grasp_of(ex)
        paper = check(ex, shape, p, n, mu)
        fig = draw(ex, shape, p, n, mu, axes=args.axes, paper_verdict=paper)
        path = args.out / f"{ex.name}.png"
        plotting.save_figure(fig, path, dpi=args.dpi, tight=True)
        verdict = "FC    " if ex.force_closure else "not FC"
        print(
            f"{ex.paper:<8} {ex.shape:<20} m={len(p)} alpha={ex.angle_deg:>4g} deg  "
            f"exact: {verdict}  eq.(23): {'FC' if paper else 'not FC'}  -> {path}"
        )
    print("README figures: " + ", ".join(f"{args.out / n}.png" for n in README_FIGURES))


if __name__ == "__main__":
    main()
