"""The task carriers: :class:`Task` (what the grasp must hold) and :class:`Load` (a push)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from planargrasp._checks import is_real
from planargrasp.errors import InputError

#: Standard gravity (m/s^2), ISO 80000-3.
STANDARD_GRAVITY = 9.80665


def _number(name, value, *, low=0.0, strict=False, optional=False, high=math.inf):
    if value is None and optional:
        return None
    if not is_real(value) or not math.isfinite(float(value)):
        raise InputError(f"{name}: expected a finite number, got {value!r}")
    value = float(value)
    if value < low or (strict and value == low) or value > high:
        bound = f"> {low:g}" if strict else f">= {low:g}"
        extra = "" if high == math.inf else f" and <= {high:g}"
        raise InputError(f"{name}: expected a number {bound}{extra}, got {value!r}")
    return value


def _pair(name, value, *, optional=False):
    if value is None and optional:
        return None
    try:
        x, y = value
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected two numbers (x, y), got {value!r}") from None
    return (_number(f"{name} x", x, low=-math.inf), _number(f"{name} y", y, low=-math.inf))


@dataclass(frozen=True)
class Load:
    """An external load on the part: a force at a point, optionally any direction in a cone.

    Parameters
    ----------
    point : (x, y)
        Where the force acts, in the shape's units (drawing frame).
    force : (fx, fy)
        The force on the part in newtons (drawing frame): its direction and magnitude.
    cone : float, default 0
        Half-angle in degrees (``0 <= cone < 180``): the force may take any direction within
        ``cone`` of ``force``, with the same magnitude (an insertion that is not quite
        straight, a push whose angle is not known).

    Examples
    --------
    >>> Load((10, 0), (0, -5), cone=10)
    Load(point=(10.0, 0.0), force=(0.0, -5.0), cone=10.0)
    """

    point: tuple
    force: tuple
    cone: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "point", _pair("load point", self.point))
        object.__setattr__(self, "force", _pair("load force", self.force))
        cone = _number("load cone", self.cone, high=180.0)
        if cone >= 180.0:
            raise InputError(f"load cone: expected a half-angle below 180 deg, got {cone!r}")
        object.__setattr__(self, "cone", cone)

    @property
    def magnitude(self) -> float:
        """float : ``|force|`` in newtons."""
        return math.hypot(*self.force)

    def to_json(self) -> dict:
        """Return the JSON form ``{"point", "force", "cone"}``."""
        return {"point": list(self.point), "force": list(self.force), "cone": self.cone}


@dataclass(frozen=True)
class Task:
    """What a grasp must hold: the part's weight and inertia, the arm's motion, external loads.

    Forces are in newtons, masses in kilograms, accelerations in m/s^2 and rad/s^2; points
    and the thickness are in the shape's units (converted to metres for torques, so a part
    with no stated unit needs ``source_units``). Every load acts in the drawing plane, at
    the contacts' height (a thin part).

    Parameters
    ----------
    mass : float, optional
        The part's mass (kg). Or give ``density`` and ``thickness``.
    density : float, optional
        kg/m^3; with ``thickness`` (shape units), mass = density x area x thickness.
    thickness : float, optional
        The part's thickness in the shape's units (only with ``density``).
    center_of_mass : (x, y), optional
        In the shape's units; default the outline's centroid.
    gravity : None, "down" or (gx, gy)
        ``"down"``: a top-down pick, the weight perpendicular to the drawing plane, carried
        by friction on the contacts out of the plane (3-D contact forces, one Coulomb cone
        each). ``(gx, gy)``: the part held in a vertical plane, gravity along that direction
        of the drawing (normalised). None: no weight.
    accel : float, default 0
        Bound on the in-plane linear acceleration of the arm (m/s^2, any direction).
    angular_accel : float, default 0
        Bound on the angular acceleration about the plane's normal (rad/s^2, either sense);
        the part's inertia comes from the outline (uniform areal density).
    loads : tuple of Load
        External loads.
    safety : float, default 1
        Every load is multiplied by this factor (>= 1).

    Examples
    --------
    >>> Task(mass=0.2, gravity="down", accel=2.0).weight
    1.96133
    """

    mass: float | None = None
    density: float | None = None
    thickness: float | None = None
    center_of_mass: tuple | None = None
    gravity: object = None
    accel: float = 0.0
    angular_accel: float = 0.0
    loads: tuple = field(default=())
    safety: float = 1.0

    def __post_init__(self):
        s = object.__setattr__
        s(self, "mass", _number("mass", self.mass, strict=True, optional=True))
        s(self, "density", _number("density", self.density, strict=True, optional=True))
        s(self, "thickness", _number("thickness", self.thickness, strict=True, optional=True))
        if (self.density is None) != (self.thickness is None):
            raise InputError("density: give density and thickness together (mass = density "
                             "x area x thickness), or give mass")  # fmt: skip
        if self.mass is not None and self.density is not None:
            raise InputError("mass: give mass or density with thickness, not both")
        s(self, "center_of_mass", _pair("center_of_mass", self.center_of_mass, optional=True))
        s(self, "gravity", _gravity(self.gravity))
        s(self, "accel", _number("accel", self.accel))
        s(self, "angular_accel", _number("angular_accel", self.angular_accel))
        loads = self.loads
        if isinstance(loads, Load) or not isinstance(loads, tuple | list):
            raise InputError(f"loads: expected a sequence of Load, got {loads!r}")
        loads = tuple(x if isinstance(x, Load) else _load_from(x) for x in loads)
        s(self, "loads", loads)
        s(self, "safety", _number("safety", self.safety, low=1.0))
        needs_mass = self.gravity is not None or self.accel > 0 or self.angular_accel > 0
        if needs_mass and self.mass is None and self.density is None:
            raise InputError("mass: gravity and accelerations need the part's mass (mass=, "
                             "or density= with thickness=)")  # fmt: skip
        if not needs_mass and not self.loads:
            raise InputError("task: nothing to hold (give gravity, accel, angular_accel or "
                             "loads)")  # fmt: skip

    @property
    def weight(self) -> float | None:
        """float : ``mass x g`` in newtons (None when the mass comes from a density)."""
        return None if self.mass is None else self.mass * STANDARD_GRAVITY

    @property
    def top_down(self) -> bool:
        """bool : the weight is out of the plane (``gravity="down"``)."""
        return self.gravity == "down"

    def to_json(self) -> dict:
        """Return the JSON form (every field; ``Task.from_json`` reads it back).

        Examples
        --------
        >>> t = Task(mass=1.0, gravity=(0, -1), loads=[Load((0, 0), (1, 0))])
        >>> Task.from_json(t.to_json()) == t
        True
        """
        return {
            "mass": self.mass,
            "density": self.density,
            "thickness": self.thickness,
            "center_of_mass": None if self.center_of_mass is None else list(self.center_of_mass),
            "gravity": self.gravity if not isinstance(self.gravity, tuple) else list(self.gravity),
            "accel": self.accel,
            "angular_accel": self.angular_accel,
            "loads": [x.to_json() for x in self.loads],
            "safety": self.safety,
        }

    @classmethod
    def from_json(cls, data) -> Task:
        """Read the JSON form of :meth:`to_json` (unknown keys are refused)."""
        if not isinstance(data, dict):
            raise InputError(f"task: expected a JSON object, got {type(data).__name__}")
        known = {f for f in cls.__dataclass_fields__}
        unknown = sorted(set(data) - known)
        if unknown:
            names = ", ".join(sorted(known))
            raise InputError(f"task: unknown field {unknown[0]!r} (known: {names})")
        kw = dict(data)
        kw["loads"] = tuple(_load_from(x) for x in kw.get("loads", ()))
        return cls(**kw)


def _load_from(x) -> Load:
    if isinstance(x, Load):
        return x
    if isinstance(x, dict):
        try:
            return Load(x["point"], x["force"], x.get("cone", 0.0))
        except KeyError as exc:
            raise InputError(f"loads: a load needs {exc.args[0]!r}") from None
    raise InputError(f"loads: expected Load or {{point, force, cone}}, got {x!r}")


def _gravity(g):
    if g is None or g == "down":
        return g
    if isinstance(g, str):
        raise InputError(f"gravity: expected 'down', a direction (gx, gy) or None, got {g!r}")
    gx, gy = _pair("gravity", g)
    n = math.hypot(gx, gy)
    if n == 0:
        raise InputError("gravity: the direction (gx, gy) must not be zero")
    return (gx / n, gy / n)
