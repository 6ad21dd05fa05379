"""Write the simple bundled outlines in shapes/ (triangle, square, L, hexagon, bar, disk, ...).

Deterministic: running it again rewrites the same bytes. Units are millimetres.
Usage: python scripts/make_basic_shapes.py
"""

import json
import math
from pathlib import Path

OUT = Path(__file__).resolve().parent.parent / "shapes"


def ring(points):
    pts = [(round(x, 9) + 0.0, round(y, 9) + 0.0) for x, y in points]
    return pts + [pts[0]]


def wkt(rings):
    body = ", ".join("(" + ", ".join(f"{x:.10g} {y:.10g}" for x, y in r) + ")" for r in rings)
    return f"POLYGON ({body})\n"


def geojson(rings, name):
    feature = {
        "type": "Feature",
        "id": name,
        "properties": {"name": name, "units": "mm"},
        "geometry": {"type": "Polygon", "coordinates": [[list(p) for p in r] for r in rings]},
    }
    return json.dumps({"type": "FeatureCollection", "features": [feature]}, indent=1) + "\n"


def circle(cx, cy, r, n):
    return [
        (cx + r * math.cos(2 * math.pi * k / n), cy + r * math.sin(2 * math.pi * k / n))
        for k in range(n)
    ]


def main():
    shapes = {
        "triangle.wkt": [ring([(0, 0), (60, 0), (20, 45)])],
        "square.geojson": [ring([(0, 0), (40, 0), (40, 40), (0, 40)])],
        "l-shape.wkt": [ring([(0, 0), (60, 0), (60, 20), (20, 20), (20, 50), (0, 50)])],
        "hexagon.geojson": [ring(circle(0, 0, 25, 6))],
        "thin-bar.wkt": [ring([(0, 0), (100, 0), (100, 8), (0, 8)])],
        # 256 chords: chord deviation 30 * (1 - cos(pi / 256)) = 2.3e-3 mm, 3.5e-5 of the size.
        "disk.wkt": [ring(circle(0, 0, 30, 256))],
        "ellipse.geojson": [
            ring(
                [
                    (40 * math.cos(t), 20 * math.sin(t))
                    for t in (2 * math.pi * k / 256 for k in range(256))
                ]
            )
        ],
        "star.wkt": [
            ring(
                [
                    (
                        (30 if k % 2 == 0 else 12) * math.cos(math.pi / 2 + math.pi * k / 5),
                        (30 if k % 2 == 0 else 12) * math.sin(math.pi / 2 + math.pi * k / 5),
                    )
                    for k in range(10)
                ]
            )
        ],
        "plate-with-hole.wkt": [
            ring([(0, 0), (50, 0), (50, 30), (0, 30)]),
            ring(circle(25, 15, 8, 128)[::-1]),
        ],
    }
    for fname, rings in shapes.items():
        text = wkt(rings) if fname.endswith(".wkt") else geojson(rings, Path(fname).stem)
        (OUT / fname).write_text(text)
        print("wrote", OUT / fname)


if __name__ == "__main__":
    main()
