"""Generate the bundled CAD parts: shapes/flange.dxf (ezdxf) and shapes/bracket.stl (trimesh).

Both files are written deterministically (same bytes on every run):

    python scripts/make_cad_shapes.py [--out shapes]

flange.dxf: a 120 x 70 mm mounting flange, 8 mm corner radii (LWPOLYLINE bulges), a 26 mm
bore and four 8.5 mm bolt holes (CIRCLE), a 28 x 8 mm slot drawn as loose LINE and ARC
pieces, centre lines on their own layer, a dimension and a title; $INSUNITS = 4 (mm).

bracket.stl: a 6 mm thick flat L-bracket (legs 80 and 60 mm, 20 mm wide, 5 mm outer
corner radii, 6 mm inner fillet) with two 8 mm through-holes, as a closed binary STL mesh
whose z-silhouette is the non-convex L outline with two holes.
"""

import argparse
import math
import os
import sys
from pathlib import Path

import ezdxf
import numpy as np
import shapely
import trimesh

ROOT = Path(__file__).resolve().parent.parent


def corner_bulge(angle_deg=90.0):
    """Bulge of a ccw circular arc sweeping angle_deg."""
    return math.tan(math.radians(angle_deg) / 4.0)


def rounded_rectangle_xyb(w, h, r):
    """(x, y, bulge) rows of a w x h rectangle centred at 0 with corner radius r, ccw."""
    x, y = w / 2, h / 2
    b = corner_bulge(90.0)
    return [
        (-x + r, -y, 0.0),
        (x - r, -y, b),
        (x, -y + r, 0.0),
        (x, y - r, b),
        (x - r, y, 0.0),
        (-x + r, y, b),
        (-x, y - r, 0.0),
        (-x, -y + r, b),
    ]


def make_flange(path):
    ezdxf.options.write_fixed_meta_data_for_testing = True  # fixed GUIDs and dates
    doc = ezdxf.new("R2010", setup=True)
    doc.header["$INSUNITS"] = 4  # millimetres
    doc.header["$MEASUREMENT"] = 1  # metric
    for name, color, linetype in [
        ("OUTLINE", 7, "CONTINUOUS"),
        ("HOLES", 3, "CONTINUOUS"),
        ("CENTER", 1, "CENTER"),
        ("NOTES", 8, "CONTINUOUS"),
    ]:
        doc.layers.add(name, color=color, linetype=linetype)
    msp = doc.modelspace()

    msp.add_lwpolyline(
        rounded_rectangle_xyb(120.0, 70.0, 8.0),
        format="xyb",
        close=True,
        dxfattribs={"layer": "OUTLINE"},
    )
    bore = (-15.0, 0.0)
    msp.add_circle(bore, 13.0, dxfattribs={"layer": "HOLES"})
    bolts = [(sx * 50.0, sy * 25.0) for sx in (-1, 1) for sy in (-1, 1)]
    for c in bolts:
        msp.add_circle(c, 4.25, dxfattribs={"layer": "HOLES"})
    # slot from x = 20 to 40 (centres of its ends), 8 wide: two lines and two half arcs
    attribs = {"layer": "HOLES"}
    msp.add_line((20.0, -4.0), (40.0, -4.0), dxfattribs=attribs)
    msp.add_arc((40.0, 0.0), 4.0, -90.0, 90.0, dxfattribs=attribs)
    msp.add_line((40.0, 4.0), (20.0, 4.0), dxfattribs=attribs)
    msp.add_arc((20.0, 0.0), 4.0, 90.0, 270.0, dxfattribs=attribs)

    center = {"layer": "CENTER"}
    for cx, cy, half in [(*bore, 17.0)] + [(x, y, 7.0) for x, y in bolts]:
        msp.add_line((cx - half, cy), (cx + half, cy), dxfattribs=center)
        msp.add_line((cx, cy - half), (cx, cy + half), dxfattribs=center)
    msp.add_line((14.0, 0.0), (46.0, 0.0), dxfattribs=center)

    dim = msp.add_linear_dim(
        base=(0.0, -45.0), p1=(-60.0, -35.0), p2=(60.0, -35.0), dxfattribs={"layer": "NOTES"}
    )
    dim.render()
    msp.add_text(
        "FLANGE 120x70 t=8  S235  (generated, CC0)",
        height=3.5,
        dxfattribs={"layer": "NOTES", "insert": (-60.0, 42.0)},
    )
    doc.saveas(path)


def bracket_outline():
    """The L-bracket plan outline (mm) with rounded corners and two through-holes."""
    plate = shapely.box(0.0, 0.0, 80.0, 20.0).union(shapely.box(0.0, 0.0, 20.0, 60.0))
    plate = plate.buffer(6.0, quad_segs=8, join_style="round").buffer(-6.0, quad_segs=8)
    plate = plate.buffer(-5.0, quad_segs=8).buffer(5.0, quad_segs=8)
    holes = [shapely.Point(68.0, 10.0).buffer(4.0, quad_segs=12)]
    holes.append(shapely.Point(10.0, 48.0).buffer(4.0, quad_segs=12))
    plate = plate.difference(shapely.union_all(holes))
    plate = shapely.set_precision(plate, 1e-6)
    return shapely.orient_polygons(plate.simplify(0.0))


def prism(polygon, thickness):
    """A closed, outward-wound triangle mesh extruding a polygon (with holes) along z."""
    rings = [np.asarray(polygon.exterior.coords)[:-1]]
    rings += [np.asarray(r.coords)[:-1] for r in polygon.interiors]
    flat = np.concatenate(rings)
    index = {tuple(p): i for i, p in enumerate(flat)}
    n = len(flat)
    vertices = np.vstack(
        [np.column_stack([flat, np.zeros(n)]), np.column_stack([flat, np.full(n, thickness)])]
    )
    faces = []
    start = 0
    for ring in rings:  # exterior ccw, holes cw: the material is on the left of each edge
        k = len(ring)
        for i in range(k):
            a, b = start + i, start + (i + 1) % k
            faces += [(a, b, b + n), (a, b + n, a + n)]
        start += k
    for tri in shapely.get_parts(shapely.constrained_delaunay_triangles(polygon)):
        corners = np.asarray(shapely.orient_polygons(tri).exterior.coords)[:3]
        i, j, k = (index[tuple(p)] for p in corners)
        faces += [(i + n, j + n, k + n), (k, j, i)]
    return trimesh.Trimesh(vertices=vertices, faces=np.asarray(faces), process=False)


def make_bracket(path):
    mesh = prism(bracket_outline(), 6.0)
    if not (mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0):
        raise SystemExit("bracket mesh is not a closed outward-wound solid")
    mesh.export(path, file_type="stl")
    return mesh


def main(argv=None):
    if os.environ.get("PYTHONHASHSEED") != "0":
        # ezdxf orders some OBJECTS entries by set iteration: fix the hash seed so that the
        # DXF bytes do not change between runs
        env = dict(os.environ, PYTHONHASHSEED="0")
        os.execve(sys.executable, [sys.executable, __file__, *(argv or sys.argv[1:])], env)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "shapes", help="output folder")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    flange = args.out / "flange.dxf"
    bracket = args.out / "bracket.stl"
    make_flange(flange)
    mesh = make_bracket(bracket)
    print(f"{flange}: {flange.stat().st_size} bytes")
    print(
        f"{bracket}: {bracket.stat().st_size} bytes, {len(mesh.faces)} triangles, "
        f"volume {mesh.volume:.1f} mm^3"
    )


if __name__ == "__main__":
    main()
