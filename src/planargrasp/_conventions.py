"""The conventions every record states: what its normals, wrenches, margins and frames mean.

One definition, written into plan records (``conventions``), database files and exports, and
documented in :mod:`planargrasp._records`.
"""

from __future__ import annotations

__all__ = ["CONVENTIONS"]

#: The conventions every output states (see the README, "Conventions").
CONVENTIONS = {
    "normals": "unit, pointing into the material (the direction a finger pushes)",
    "tangent": "t = rot90(n) = (-n_y, n_x)",
    "cone_edges": "f = n +- mu t (unit normal component)",
    "wrench": "w = (f_x, f_y, ((p - center) x f) / torque_scale)",
    "force_closure": "strict: the origin is interior to the convex hull of the 2m "
    "primitive wrenches (marginal grasps are not force-closure)",
    "epsilon": "Ferrari-Canny L1: distance from the origin to the nearest facet of the hull "
    "of the primitive wrenches; 0 if not force-closure",
    "epsilon_linf": "the same on the Minkowski sum over contacts of {0, f_i1, f_i2}",
    "min_friction": "infimum of mu at which the contacts are force-closure (inf if never)",
    "orientation": "exteriors counter-clockwise, holes clockwise, y axis up",
    "frame": "the drawing's own coordinates in shape.units (converted only when units were "
    "asked), y up: an SVG is flipped (y = -y_svg, its user units scaled to the unit); DXF, WKT "
    "and GeoJSON as drawn; a mesh seen along shape.loader.options.axis in the frame of "
    "planargrasp.io.projection_frame (u, v, axis right-handed)",
    "source": "shape.source is the file, shape.loader how it was read: format, part (an index "
    "in order of decreasing area, 'largest', or a feature id), fill, repair and the reader's "
    "options with their defaults; shape.name is '<stem>#<part>' for one part of a sheet",
    "jaw": "center: the jaws' centre at contact (midway between the pads along the closing "
    "axis, at the pads' lateral offset), part frame and units; theta_deg: the closing axis "
    "u = (cos theta, sin theta), counter-clockwise from +x (theta and theta + 180 are the same "
    "grasp); jaw A closes along +u, jaw B along -u (internal grasps: they open); opening: "
    "the pads' distance at contact",
    "s": "arc length along the contact's ring from its first vertex, in the ring's direction",
}
