"""A task resolved on a part: the set of in-plane wrenches (and the weight out of the plane).

Everything is in SI units about the centre of mass: forces in N, torques in N m, lengths in
metres (``TaskSet.scale`` metres per drawing unit). The in-plane task set is the Minkowski sum

    T = fixed + disc(R) + [-tau, tau] + sum of arcs,

where ``fixed`` sums the loads of fixed direction (and the in-plane weight), the disc is the
inertial force ``-m a`` at the centre of mass for every ``|a| <= accel``, the interval is the
torque ``I alpha`` for ``|alpha| <= angular_accel``, and an arc is a load whose direction is any
within its cone. Its support function ``h_T(n) = max_{w in T} n . w`` is closed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from shapely.geometry.polygon import orient

from planargrasp.errors import InputError
from planargrasp.tasks._model import STANDARD_GRAVITY, Task


@dataclass(frozen=True, eq=False)
class TaskSet:
    """A :class:`Task` on one part, in SI units about the centre of mass.

    Attributes
    ----------
    task : Task
    mass : float
        kg (given, or density x area x thickness).
    center : (2,) float
        The centre of mass in the shape's units (the torque reference).
    scale : float
        Metres per drawing unit.
    inertia_per_kg : float
        Polar moment of inertia about the centre of mass per kg (m^2, uniform areal density).
    fixed_load, fixed_per_kg : (3,) float
        In-plane wrench of the fixed-direction loads, and of the in-plane weight per kg
        (``g d``), safety included.
    disc_per_kg, torque_per_kg : float
        Radius of the inertial force disc and half-width of the torque interval per kg
        (``safety accel`` and ``safety I/m alpha``).
    arcs : (A, 5) float
        ``(F, angle, half_angle, rx, ry)`` per load with a cone (radians, metres), safety in F.
    down_per_kg : float
        ``safety g`` for a top-down pick (the weight out of the plane, per kg), else 0.
    """

    task: Task
    mass: float
    center: np.ndarray
    scale: float
    inertia_per_kg: float
    fixed_load: np.ndarray
    fixed_per_kg: np.ndarray
    disc_per_kg: float
    torque_per_kg: float
    arcs: np.ndarray
    down_per_kg: float

    @property
    def top_down(self) -> bool:
        """bool : the weight is carried out of the plane."""
        return self.down_per_kg > 0

    @property
    def weight(self) -> float:
        """float : the weight out of the plane with the safety factor (N; 0 in the plane)."""
        return self.mass * self.down_per_kg

    def support_parts(self, n):
        """Return ``(h_loads(n), h_per_kg(n))`` for directions ``n (..., 3)``.

        ``h_T(n) = h_loads(n) + mass h_per_kg(n)`` for the task's own mass, and the same with
        another mass (the payload search): the loads do not scale with it, the rest does.
        """
        n = np.asarray(n, dtype=float)
        per_kg = (n @ self.fixed_per_kg + self.disc_per_kg * np.hypot(n[..., 0], n[..., 1])
                  + self.torque_per_kg * np.abs(n[..., 2]))  # fmt: skip
        loads = n @ self.fixed_load
        for f, ang, half, rx, ry in self.arcs:
            loads = loads + f * _arc_support(n[..., 0] - n[..., 2] * ry,
                                             n[..., 1] + n[..., 2] * rx, ang, half)  # fmt: skip
        return loads, per_kg

    def support(self, n, mass=None):
        """``h_T(n) = max_{w in T} n . w`` for ``n (..., 3)`` (``mass`` default the task's)."""
        loads, per_kg = self.support_parts(n)
        return loads + (self.mass if mass is None else mass) * per_kg

    def worst(self, n):
        """Return a wrench ``w (3,)`` of T with ``n . w = h_T(n)`` for one direction ``n (3,)``."""
        n = np.asarray(n, dtype=float)
        m = self.mass
        w = self.fixed_load + m * self.fixed_per_kg
        nf = math.hypot(n[0], n[1])
        if nf > 0:
            f = m * self.disc_per_kg * n[:2] / nf
            w = w + np.array([f[0], f[1], 0.0])
        w = w + np.array([0.0, 0.0, m * self.torque_per_kg * np.sign(n[2])])
        for f, ang, half, rx, ry in self.arcs:
            a = (n[0] - n[2] * ry, n[1] + n[2] * rx)
            phi = _arc_argmax(a, ang, half)
            u = np.array([math.cos(phi), math.sin(phi)]) * f
            w = w + np.array([u[0], u[1], rx * u[1] - ry * u[0]])
        return w

    def vertices(self, k: int, *, outer: bool):
        """In-plane polytopes inside (``outer=False``) or around (``outer=True``) the task set.

        Returns ``(loads (VL, 3), per_kg (VM, 3))``: every wrench ``l + mass x`` with ``l``
        and ``x`` from the two vertex sets makes the vertices of a polytope inside or around
        ``T`` (each disc and arc replaced by ``k``-gons inscribed in it or circumscribed about
        it). A convex function is largest over a polytope at one of its vertices.
        """
        loads = [self.fixed_load[None]]
        for f, ang, half, rx, ry in self.arcs:
            loads.append(_arc_points(f, ang, half, rx, ry, k, outer))
        per_kg = [self.fixed_per_kg[None]]
        if self.disc_per_kg > 0:
            phi = 2 * np.pi * np.arange(k) / k
            r = self.disc_per_kg / (math.cos(math.pi / k) if outer else 1.0)
            per_kg.append(np.column_stack([r * np.cos(phi), r * np.sin(phi), np.zeros(k)]))
        if self.torque_per_kg > 0:
            per_kg.append(np.array([[0.0, 0.0, self.torque_per_kg], [0, 0, -self.torque_per_kg]]))
        return _minkowski(loads), _minkowski(per_kg)


def _minkowski(parts):
    out = parts[0]
    for q in parts[1:]:
        out = (out[:, None, :] + q[None, :, :]).reshape(-1, 3)
    return out


def _arc_points(f, ang, half, rx, ry, k, outer):
    """Points whose hull is inside (on the arc) or around (tangents) the arc of a load."""
    j = max(2, int(math.ceil(k * half / math.pi)) + 1)
    phi = ang + np.linspace(-half, half, j)
    if outer:  # the ends, and where the tangents at consecutive points meet
        step = phi[1] - phi[0]
        mid = (phi[:-1] + phi[1:]) / 2
        r = f / math.cos(step / 2)
        ux = np.concatenate([f * np.cos(phi[[0, -1]]), r * np.cos(mid)])
        uy = np.concatenate([f * np.sin(phi[[0, -1]]), r * np.sin(mid)])
    else:
        ux, uy = f * np.cos(phi), f * np.sin(phi)
    return np.column_stack([ux, uy, rx * uy - ry * ux])


def _arc_support(ax, ay, ang, half):
    """``max over |phi - ang| <= half of (ax, ay) . (cos phi, sin phi)`` (broadcast)."""
    norm = np.hypot(ax, ay)
    off = np.angle(np.exp(1j * (np.arctan2(ay, ax) - ang)))  # in (-pi, pi]
    ends = np.maximum(ax * math.cos(ang - half) + ay * math.sin(ang - half),
                      ax * math.cos(ang + half) + ay * math.sin(ang + half))  # fmt: skip
    return np.where(np.abs(off) <= half, norm, ends)


def _arc_argmax(a, ang, half):
    off = math.remainder(math.atan2(a[1], a[0]) - ang, 2 * math.pi)
    if abs(off) <= half and (a[0] or a[1]):
        return ang + off
    lo, hi = ang - half, ang + half
    return lo if a[0] * math.cos(lo) + a[1] * math.sin(lo) >= (
        a[0] * math.cos(hi) + a[1] * math.sin(hi)) else hi  # fmt: skip


def metres_per_unit(shape, scale=None, *, what="task") -> float:
    """Metres per drawing unit of ``shape`` (or ``scale``), else a clear error."""
    if scale is not None:
        return float(scale)
    if shape is None or shape.mm_per_unit is None:
        name = "the contacts" if shape is None else shape.name
        raise InputError(
            f"{what}: forces and torques need lengths in metres, but {name} has no unit; "
            "state it with source_units= (--source-units)"
        )
    return shape.mm_per_unit / 1000.0


def _polar_moment(geometry, c):
    """Area (units^2) and polar second moment about ``c`` (units^4) of a (Multi)Polygon."""
    polys = getattr(geometry, "geoms", [geometry])
    area = j = 0.0
    for poly in polys:
        poly = orient(poly, 1.0)  # exterior counter-clockwise, holes clockwise
        for ring in [poly.exterior, *poly.interiors]:
            xy = np.asarray(ring.coords, dtype=float) - c
            x0, y0, x1, y1 = xy[:-1, 0], xy[:-1, 1], xy[1:, 0], xy[1:, 1]
            cr = x0 * y1 - x1 * y0
            area += cr.sum() / 2
            j += (cr * (x0 * x0 + x0 * x1 + x1 * x1 + y0 * y0 + y0 * y1 + y1 * y1)).sum() / 12
    return area, j


def resolve(task: Task, shape, *, scale=None) -> TaskSet:
    """Resolve ``task`` on ``shape``: the mass, centre of mass, inertia and wrench set in SI.

    Parameters
    ----------
    task : Task
    shape : Shape or None
        The part (its outline gives the area, centroid and inertia). None only for a task
        of loads alone, with ``scale`` and the centre of mass given.
    scale : float, optional
        Metres per drawing unit (default from the shape's units).
    """
    k = metres_per_unit(shape, scale)
    if shape is not None:
        com = np.asarray(task.center_of_mass or shape.centroid, dtype=float)
        area, polar = _polar_moment(shape.geometry, com)
    elif task.center_of_mass is not None and not (task.angular_accel or task.density):
        com, area, polar = np.asarray(task.center_of_mass, dtype=float), 0.0, 0.0
    else:
        raise InputError("task: needs the part's shape (its area, centroid and inertia)")
    if task.mass is not None:
        mass = task.mass
    elif task.density is not None:
        mass = task.density * area * k * k * task.thickness * k
    else:
        mass = 0.0
    s = task.safety
    g = STANDARD_GRAVITY
    fixed_per_kg = np.zeros(3)
    if isinstance(task.gravity, tuple):
        fixed_per_kg[:2] = s * g * np.asarray(task.gravity)
    fixed_load = np.zeros(3)
    arcs = []
    for load in task.loads:
        r = (np.asarray(load.point) - com) * k
        f = s * np.asarray(load.force)
        if load.cone == 0:
            fixed_load += [f[0], f[1], r[0] * f[1] - r[1] * f[0]]
        else:
            ang = math.atan2(f[1], f[0])
            arcs.append([s * load.magnitude, ang, math.radians(load.cone), r[0], r[1]])
    inertia = polar / area * k * k if area > 0 else 0.0
    return TaskSet(
        task=task,
        mass=float(mass),
        center=com,
        scale=k,
        inertia_per_kg=float(inertia),
        fixed_load=fixed_load,
        fixed_per_kg=fixed_per_kg,
        disc_per_kg=s * task.accel,
        torque_per_kg=s * inertia * task.angular_accel,
        arcs=np.asarray(arcs, dtype=float).reshape(-1, 5),
        down_per_kg=s * g if task.top_down else 0.0,
    )
